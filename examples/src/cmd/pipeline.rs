//! `beobot pipeline [--overlay DIR] [--out FILE.jsonl] INPUT...`: the per-frame perception of
//! dissertation chapter 5 on a frame sequence (inputs in file-name order): the localisation
//! front end (saliency, gist, salient regions and their feature vectors) on a 160x120 copy, the
//! Canny/Hough road recognizer with its line tracker (5.2.2.1) on a 320-wide copy, and the
//! chapter-4 fused road estimator (graph-segmentation region + Gabor boundary, Kalman fusion).
//! Each record carries the per-stage timings; `--overlay` draws everything on the frame.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use beobot_vision::frontend::{FrontEndParams, FrontEndResult, front_end};
use beobot_vision::road::{Camera, RoadEstimate, RoadEstimator, RoadMethod};
use image::{Rgb, RgbImage};
use imageproc::drawing::{draw_cross_mut, draw_hollow_rect_mut, draw_line_segment_mut};
use imageproc::rect::Rect;
use serde::Serialize;

use crate::common::{CliError, JsonLines, fit_rgb, for_each_file, millis_since};
use crate::input::{IMAGE_EXTENSIONS, SHRINKING_MAX_PIXELS, collect_inputs, load_image};

/// Arguments of `beobot pipeline`.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Input limits: frames of at most --max-pixels pixels (checked from the header before decoding), at least 64x48, height/width between 1:4 and 2:1; the trackers restart when the frame size changes; truncated JPEGs are refused; folders are walked once per real file."
)]
pub(crate) struct Args {
    /// Write a PNG per frame with saliency, regions, road lines, VP and road center drawn.
    #[arg(long)]
    overlay: Option<PathBuf>,
    /// Write JSON Lines here instead of stdout.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Skip the chapter-4 fused road estimator (Gabor VP + region), the slowest stage.
    #[arg(long)]
    no_fused: bool,
    /// Refuse images with more pixels than this (width x height, read from the file header
    /// before decoding); frames are shrunk to 320 columns first, about 6 bytes of memory a pixel.
    #[arg(long = "max-pixels", default_value_t = SHRINKING_MAX_PIXELS, value_parser = clap::value_parser!(u64).range(1..))]
    max_pixels: u64,
    /// Frame files or folders (frames run in file-name order).
    #[arg(required = true)]
    inputs: Vec<PathBuf>,
}

/// Milliseconds per stage of one frame.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub(crate) struct Timings {
    pub(crate) resize: f64,
    pub(crate) front_end: f64,
    pub(crate) road_hough: f64,
    pub(crate) road_fused: f64,
    pub(crate) overlay: f64,
}

type Pt = [f32; 2];

/// The JSON record of one frame (coordinates in input pixels).
#[derive(Debug, Clone, Serialize)]
pub(crate) struct Record {
    pub(crate) image: String,
    pub(crate) width: u32,
    pub(crate) height: u32,
    pub(crate) points: Vec<[f32; 3]>,
    pub(crate) regions: Vec<[f32; 4]>,
    pub(crate) gist: Vec<f32>,
    pub(crate) vp: Option<Pt>,
    pub(crate) left: Option<[Pt; 2]>,
    pub(crate) right: Option<[Pt; 2]>,
    pub(crate) center_x: Option<f32>,
    pub(crate) heading_deg: Option<f32>,
    pub(crate) fused_center_x: Option<f32>,
    pub(crate) timings_ms: Timings,
    pub(crate) millis: f64,
}

/// The trackers that carry state from frame to frame.
pub(crate) struct Pipeline {
    /// The road-frame size the trackers were started for; a frame of another size starts
    /// them afresh (their lines and filters are in that frame's pixels).
    road_size: Option<(u32, u32)>,
    hough: Option<RoadEstimator>,
    fused: Option<RoadEstimator>,
    with_fused: bool,
    front: FrontEndParams,
}

impl Pipeline {
    pub(crate) fn new(with_fused: bool) -> Self {
        Self {
            road_size: None,
            hough: None,
            fused: None,
            with_fused,
            front: FrontEndParams::default(),
        }
    }

    /// Runs every stage on one frame; `overlay` receives the drawn frame when given.
    pub(crate) fn frame(
        &mut self,
        name: &str,
        input: &RgbImage,
        overlay: Option<&Path>,
    ) -> Result<Record, CliError> {
        let start = Instant::now();
        let mut t = Timings::default();
        let (w, h) = input.dimensions();
        if w < 64 || h < 48 {
            return Err(CliError::at(
                Path::new(name),
                format!("frame {w}x{h} is smaller than 64x48"),
            ));
        }
        // The road stage runs on a 320-wide copy; a frame much taller or wider than the
        // camera's 4:3 would become a needle-thin or 300,000-row road frame.
        if u64::from(h) * 4 < u64::from(w) || u64::from(h) > u64::from(w) * 2 {
            return Err(CliError::at(
                Path::new(name),
                format!(
                    "frame {w}x{h}: height/width outside the 1:4 to 2:1 the pipeline supports \
                     (its road stage works on a 320-wide copy)"
                ),
            ));
        }
        let s = Instant::now();
        let (rw, rh) = (320, ((320.0 * h as f64 / w as f64).round() as u32).max(1));
        if self.road_size != Some((rw, rh)) {
            self.road_size = Some((rw, rh));
            self.hough = None;
            self.fused = None;
        }
        let at = |e: beobot_vision::VisionError| CliError::at(Path::new(name), e);
        let road_frame = fit_rgb(input, rw, rh).map_err(at)?;
        let small = fit_rgb(input, 160, 120).map_err(at)?;
        t.resize = millis_since(s);

        let s = Instant::now();
        let fe = front_end(&small, &self.front).map_err(|e| CliError::at(Path::new(name), e))?;
        t.front_end = millis_since(s);

        let s = Instant::now();
        let camera = Camera::beobot(rw, rh);
        let estimator = |slot: &mut Option<RoadEstimator>, m: RoadMethod| {
            if slot.is_none() {
                *slot = Some(RoadEstimator::new(m, camera)?);
            }
            slot.as_mut().expect("just set").step(&road_frame)
        };
        let road = estimator(&mut self.hough, RoadMethod::Hough).map_err(at)?;
        t.road_hough = millis_since(s);

        let fused = if self.with_fused {
            let s = Instant::now();
            let est = estimator(&mut self.fused, RoadMethod::Fused).map_err(at)?;
            t.road_fused = millis_since(s);
            Some(est)
        } else {
            None
        };

        let (sx, sy) = (w as f32 / 160.0, h as f32 / 120.0);
        let (rx, ry) = (w as f32 / rw as f32, h as f32 / rh as f32);
        let rec = record(name, (w, h), &fe, (sx, sy), &road, fused.as_ref(), (rx, ry));
        if let Some(dest) = overlay {
            let s = Instant::now();
            draw(input, &rec, dest)?;
            t.overlay = millis_since(s);
        }
        Ok(Record {
            timings_ms: t,
            millis: millis_since(start),
            ..rec
        })
    }
}

fn record(
    name: &str,
    (w, h): (u32, u32),
    fe: &FrontEndResult,
    (sx, sy): (f32, f32),
    road: &RoadEstimate,
    fused: Option<&RoadEstimate>,
    (rx, ry): (f32, f32),
) -> Record {
    let seg =
        |l: &[nalgebra::Point2<f32>; 2]| [[l[0].x * rx, l[0].y * ry], [l[1].x * rx, l[1].y * ry]];
    Record {
        image: name.to_string(),
        width: w,
        height: h,
        points: fe
            .points
            .iter()
            .map(|p| [p.x * sx, p.y * sy, p.value])
            .collect(),
        regions: fe
            .regions
            .iter()
            .map(|r| {
                [
                    r.bbox[0] as f32 * sx,
                    r.bbox[1] as f32 * sy,
                    r.bbox[2] as f32 * sx,
                    r.bbox[3] as f32 * sy,
                ]
            })
            .collect(),
        gist: fe.gist.clone(),
        vp: road.vp.map(|p| [p.x * rx, p.y * ry]),
        left: road.left.as_ref().map(seg),
        right: road.right.as_ref().map(seg),
        center_x: road.center_x.map(|c| c * rx),
        heading_deg: road.heading_deg,
        fused_center_x: fused.and_then(|f| f.center_x).map(|c| c * rx),
        timings_ms: Timings::default(),
        millis: 0.0,
    }
}

/// Draws a record onto its frame: regions (green boxes), salient points (yellow crosses, the
/// first larger), road boundaries (red), VP (cyan), Hough road center (yellow tick) and fused
/// center (magenta tick).
fn draw(frame: &RgbImage, r: &Record, dest: &Path) -> Result<(), CliError> {
    let mut img = frame.clone();
    let green = Rgb([40, 220, 40]);
    for b in &r.regions {
        let (x0, y0) = (b[0].max(0.0) as i32, b[1].max(0.0) as i32);
        let (bw, bh) = ((b[2] - b[0]).max(1.0) as u32, (b[3] - b[1]).max(1.0) as u32);
        draw_hollow_rect_mut(&mut img, Rect::at(x0, y0).of_size(bw, bh), green);
    }
    for (i, p) in r.points.iter().enumerate() {
        let c = Rgb([255, 230, 0]);
        let (x, y) = (p[0].round() as i32, p[1].round() as i32);
        draw_cross_mut(&mut img, c, x, y);
        if i == 0 {
            draw_hollow_rect_mut(&mut img, Rect::at(x - 4, y - 4).of_size(9, 9), c);
        }
    }
    for l in [r.left, r.right].into_iter().flatten() {
        draw_line_segment_mut(
            &mut img,
            (l[0][0], l[0][1]),
            (l[1][0], l[1][1]),
            Rgb([255, 0, 0]),
        );
    }
    let h = img.height() as f32;
    for (c, color) in [
        (r.center_x, Rgb([255, 255, 0])),
        (r.fused_center_x, Rgb([255, 0, 255])),
    ] {
        if let Some(c) = c {
            draw_line_segment_mut(&mut img, (c, h - 1.0), (c, h - 25.0), color);
        }
    }
    if let Some(v) = r.vp {
        let (x, y) = (v[0].round() as i32, v[1].round() as i32);
        draw_cross_mut(&mut img, Rgb([0, 255, 255]), x, y);
        draw_hollow_rect_mut(
            &mut img,
            Rect::at(x - 3, y - 3).of_size(7, 7),
            Rgb([0, 255, 255]),
        );
    }
    img.save(dest).map_err(|e| CliError::output(Some(dest), e))
}

/// Runs the subcommand.
pub(crate) fn run(args: Args) -> Result<ExitCode, CliError> {
    let (files, errors) = collect_inputs(&args.inputs, IMAGE_EXTENSIONS);
    if let Some(d) = &args.overlay {
        std::fs::create_dir_all(d).map_err(|e| CliError::output(Some(d), e))?;
    }
    let mut out = JsonLines::open(args.out.as_deref())?;
    let mut pipeline = Pipeline::new(!args.no_fused);
    let code = for_each_file(&files, errors, |path| {
        let img = load_image(path, args.max_pixels)?.into_rgb8();
        let dest = args.overlay.as_ref().map(|d| {
            let stem = path
                .file_stem()
                .map_or_else(|| "frame".into(), |s| s.to_string_lossy());
            d.join(format!("{stem}_pipeline.png"))
        });
        let rec = pipeline.frame(&path.display().to_string(), &img, dest.as_deref())?;
        out.write(&rec)
    })?;
    out.finish()?;
    Ok(code)
}
