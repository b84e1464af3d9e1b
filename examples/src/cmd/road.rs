//! `beobot road`: road vanishing point, boundaries, centre and heading of images
//! (beobot_vision: `road_tracker` for the Canny/Hough recogniser of dissertation 5.2.2.1,
//! `road_region` for the graph-segmentation road region of 4.2.1, `road_boundary` for the
//! Gabor vanishing point and boundaries of 4.2.2, `road_fusion` for their Kalman fusion, 4.2.3).
//!
//! Frames are reduced to `--work-width` columns (320 by default, the resolution the
//! dissertation's constants are tuned for) and the results are scaled back to input pixels.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use beobot_vision::channels::intensity_u8;
use beobot_vision::road::fusion::FusedRoadEstimator;
use beobot_vision::road::gabor_boundary::{BoundaryParams, GaborRoad, GaborRoadTracker};
use beobot_vision::road::gabor_vp::GaborVpParams;
use beobot_vision::road::heading::{RoadGeometryParams, vp_heading_deg};
use beobot_vision::road::hough::{HoughRoadParams, HoughRoadTracker, recognize_road};
use beobot_vision::road::region::{RoadRegion, RoadRegionEstimator, RoadRegionParams};
use image::{Rgb, RgbImage};
use serde::Serialize;

use crate::common::{CliError, JsonLines, fit_rgb, for_each_file, millis_since};
use crate::input::{IMAGE_EXTENSIONS, SHRINKING_MAX_PIXELS, collect_inputs, load_image};

/// Which recogniser to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum Method {
    /// Canny edges, Hough segments, horizon VP vote, road lines (5.2.2.1).
    Hough,
    /// Road region from graph segmentation (4.2.1).
    Region,
    /// Gabor vanishing point and GRVS x CD boundaries (4.2.2).
    Gabor,
    /// Region and Gabor boundary fused by the Kalman filter (4.2.3).
    Fused,
}

/// Arguments of `beobot road`.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Input limits: images of at most --max-pixels pixels (checked from the header before decoding), processed at --work-width 16..=4096; truncated JPEGs are refused; folders are walked once per real file, skipping what is not a regular file."
)]
pub(crate) struct Args {
    /// Recogniser.
    #[arg(long, value_enum, default_value_t = Method::Hough)]
    method: Method,
    /// Treat the inputs as frames in file-name order and run the trackers.
    #[arg(long)]
    sequence: bool,
    /// Write a PNG per input with the VP, road lines and region drawn into this folder.
    #[arg(long)]
    overlay: Option<PathBuf>,
    /// Width the frames are processed at (pixels, 16 to 4096; aspect ratio kept; narrower
    /// inputs run at their own width).
    #[arg(long = "work-width", default_value_t = 320, value_parser = clap::value_parser!(u32).range(16..=4096))]
    work_width: u32,
    /// Refuse images with more pixels than this (width x height, read from the file header
    /// before decoding); frames are shrunk to --work-width first, about 6 bytes of memory a pixel.
    #[arg(long = "max-pixels", default_value_t = SHRINKING_MAX_PIXELS, value_parser = clap::value_parser!(u64).range(1..))]
    max_pixels: u64,

    /// Write JSON Lines here instead of stdout.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Image files or folders.
    #[arg(required = true)]
    inputs: Vec<PathBuf>,
}

type Pt = [f32; 2];

#[derive(Serialize)]
struct Record<'a> {
    image: &'a str,
    width: u32,
    height: u32,
    vp: Option<Pt>,
    left: Option<[Pt; 2]>,
    right: Option<[Pt; 2]>,
    center_x: Option<f32>,
    heading_deg: Option<f32>,
    millis: f64,
}

/// One frame's output in work-image pixels, plus what the overlay needs.
struct FrameResult {
    vp: Option<Pt>,
    left: Option<[Pt; 2]>,
    right: Option<[Pt; 2]>,
    center_x: Option<f32>,
    heading_deg: Option<f32>,
    region: Option<RoadRegion>,
}

enum State {
    Hough(HoughRoadTracker),
    Region(RoadRegionEstimator),
    Gabor(GaborRoadTracker),
    Fused(Box<FusedRoadEstimator>),
}

fn fresh(method: Method, w: u32, h: u32) -> State {
    match method {
        Method::Hough => State::Hough(HoughRoadTracker::new(HoughRoadParams::for_size(w, h))),
        Method::Region => State::Region(RoadRegionEstimator::new(RoadRegionParams::default())),
        Method::Gabor => State::Gabor(GaborRoadTracker::new(
            GaborVpParams::default(),
            BoundaryParams::default(),
        )),
        Method::Fused => State::Fused(Box::new(
            FusedRoadEstimator::with_defaults().expect("default parameters are valid"),
        )),
    }
}

fn heading(vp: Option<Pt>, width: u32) -> Option<f32> {
    let mut g = RoadGeometryParams::default();
    g.deg_per_px *= 320.0 / width.max(1) as f32;
    vp.map(|v| vp_heading_deg(v[0], width, &g))
}

fn gabor_fields(r: &GaborRoad) -> (Option<Pt>, Option<[Pt; 2]>, Option<[Pt; 2]>) {
    let seg = |s: &[nalgebra::Point2<f32>; 2]| [[s[0].x, s[0].y], [s[1].x, s[1].y]];
    (
        r.vp.map(|p| [p.x, p.y]),
        r.left.as_ref().map(seg),
        r.right.as_ref().map(seg),
    )
}

fn process(
    state: &mut State,
    sequence: bool,
    frame: &RgbImage,
) -> Result<FrameResult, beobot_vision::VisionError> {
    match state {
        State::Hough(t) => {
            let gray = intensity_u8(frame);
            let (w, h) = frame.dimensions();
            let r = if sequence {
                t.update(&gray)?
            } else {
                recognize_road(&gray, &HoughRoadParams::for_size(w, h))?
            };
            let seg = |l: &beobot_vision::road::lines::RoadLine| {
                [
                    [l.bottom_point.x, l.bottom_point.y],
                    [l.horizon_point.x, l.horizon_point.y],
                ]
            };
            Ok(FrameResult {
                vp: r.vp.map(|p| [p.x, p.y]),
                left: r.left.as_ref().map(seg),
                right: r.right.as_ref().map(seg),
                center_x: r.center_x,
                heading_deg: r.heading_deg,
                region: None,
            })
        }
        State::Region(e) => {
            if !sequence {
                *e = RoadRegionEstimator::new(RoadRegionParams::default());
            }
            let r = e.update(frame)?;
            Ok(FrameResult {
                vp: None,
                left: None,
                right: None,
                center_x: r.center_x,
                heading_deg: None,
                region: Some(r),
            })
        }
        State::Gabor(t) => {
            if !sequence {
                *t = GaborRoadTracker::new(GaborVpParams::default(), BoundaryParams::default());
            }
            let r = t.update(frame)?;
            let (vp, left, right) = gabor_fields(&r);
            Ok(FrameResult {
                heading_deg: heading(vp, frame.width()),
                vp,
                left,
                right,
                center_x: r.center_x,
                region: None,
            })
        }
        State::Fused(f) => {
            if !sequence {
                **f = FusedRoadEstimator::with_defaults()?;
            }
            let r = f.update(frame)?;
            let (vp, left, right) = gabor_fields(&r.boundary);
            Ok(FrameResult {
                heading_deg: heading(vp, frame.width()),
                vp,
                left,
                right,
                center_x: r.fused.map(|x| x.center_x),
                region: Some(r.region),
            })
        }
    }
}

fn draw_overlay(frame: &RgbImage, r: &FrameResult, dest: &Path) -> Result<(), CliError> {
    let mut img = frame.clone();
    if let Some(reg) = &r.region {
        let (sx, sy) = (
            reg.work_width as f32 / img.width() as f32,
            reg.work_height as f32 / img.height() as f32,
        );
        for (x, y, p) in img.enumerate_pixels_mut() {
            let (wx, wy) = ((x as f32 * sx) as u32, (y as f32 * sy) as u32);
            if reg.mask[(wy * reg.work_width + wx) as usize] {
                p.0 = [p.0[0] / 2, p.0[1] / 2 + 127, p.0[2] / 2];
            }
        }
    }
    let red = Rgb([255, 0, 0]);
    for l in [r.left, r.right].into_iter().flatten() {
        imageproc::drawing::draw_line_segment_mut(
            &mut img,
            (l[0][0], l[0][1]),
            (l[1][0], l[1][1]),
            red,
        );
    }
    if let Some(c) = r.center_x {
        let h = img.height() as f32;
        imageproc::drawing::draw_line_segment_mut(
            &mut img,
            (c, h - 1.0),
            (c, h - 20.0),
            Rgb([255, 255, 0]),
        );
    }
    if let Some(v) = r.vp {
        imageproc::drawing::draw_cross_mut(
            &mut img,
            Rgb([0, 255, 255]),
            v[0].round() as i32,
            v[1].round() as i32,
        );
    }
    img.save(dest).map_err(|e| CliError::output(Some(dest), e))
}

/// Runs the chosen recogniser on every input and prints one record per image.
pub(crate) fn run(args: Args) -> Result<ExitCode, CliError> {
    if let Some(dir) = &args.overlay {
        std::fs::create_dir_all(dir).map_err(|e| CliError::output(Some(dir), e))?;
    }
    let (mut files, errors) = collect_inputs(&args.inputs, IMAGE_EXTENSIONS);
    if args.sequence {
        files.sort_by(|a, b| a.file_name().cmp(&b.file_name()));
    }
    let mut out = JsonLines::open(args.out.as_deref())?;
    let mut state: Option<(State, (u32, u32))> = None;
    let code = for_each_file(&files, errors, |path| {
        let input = load_image(path, args.max_pixels)?.into_rgb8();
        let (w, h) = input.dimensions();
        if w == 0 || h == 0 {
            return Err(CliError::at(path, "empty image"));
        }
        let start = Instant::now();
        // Never upscale: narrower inputs run at their own width.
        let ww = args.work_width.min(w);
        let wh = ((u64::from(h) * u64::from(ww) / u64::from(w)) as u32).max(1);
        let frame = fit_rgb(&input, ww, wh).map_err(|e| CliError::at(path, e))?;
        if state.as_ref().is_none_or(|(_, size)| *size != (ww, wh)) {
            state = Some((fresh(args.method, ww, wh), (ww, wh)));
        }
        let (st, _) = state.as_mut().expect("state was just set");
        let r = process(st, args.sequence, &frame).map_err(|e| CliError::at(path, e))?;
        let millis = millis_since(start);
        let (sx, sy) = (w as f32 / ww as f32, h as f32 / wh as f32);
        // Pixel centres map as (x + 0.5)·s − 0.5.
        let px = |p: Pt| [(p[0] + 0.5) * sx - 0.5, (p[1] + 0.5) * sy - 0.5];
        let scaled = FrameResult {
            vp: r.vp.map(px),
            left: r.left.map(|s| [px(s[0]), px(s[1])]),
            right: r.right.map(|s| [px(s[0]), px(s[1])]),
            center_x: r.center_x.map(|c| (c + 0.5) * sx - 0.5),
            heading_deg: r.heading_deg,
            region: r.region,
        };
        if let Some(dir) = &args.overlay {
            let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("image");
            draw_overlay(&input, &scaled, &dir.join(format!("{stem}_road.png")))?;
        }
        out.write(&Record {
            image: &path.to_string_lossy(),
            width: w,
            height: h,
            vp: scaled.vp,
            left: scaled.left,
            right: scaled.right,
            center_x: scaled.center_x,
            heading_deg: scaled.heading_deg,
            millis,
        })
    })?;
    out.finish()?;
    Ok(code)
}
