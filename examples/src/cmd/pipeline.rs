//! `beobot pipeline [--overlay DIR] [--out FILE.jsonl] INPUT...`: `beobot_vision::pipeline`
//! (the per-frame perception of dissertation chapter 5) on a frame sequence, inputs in
//! file-name order. Each record carries the per-stage timings; `--overlay` draws everything
//! on the frame.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use beobot_vision::pipeline::{Pipeline, PipelineParams};
use image::{Rgb, RgbImage};
use imageproc::drawing::{draw_cross_mut, draw_hollow_rect_mut, draw_line_segment_mut};
use imageproc::rect::Rect;
use serde::Serialize;

use crate::common::{CliError, JsonLines, for_each_file, millis_since};
use crate::input::{IMAGE_EXTENSIONS, SHRINKING_MAX_PIXELS, collect_inputs, load_image};
use crate::params::ParamsArg;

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
    #[command(flatten)]
    params: ParamsArg,
    /// Frame files or folders (frames run in file-name order).
    #[arg(required = true)]
    inputs: Vec<PathBuf>,
}

/// The parameters `beobot params pipeline` prints and `--params` reads.
pub(crate) type Params = PipelineParams;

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

/// The library's per-frame pipeline on one named frame; `overlay` receives the drawn frame
/// when given.
pub(crate) fn frame(
    pipeline: &mut Pipeline,
    name: &str,
    input: &RgbImage,
    overlay: Option<&Path>,
) -> Result<Record, CliError> {
    let start = Instant::now();
    let r = pipeline
        .step(input)
        .map_err(|e| CliError::at(Path::new(name), e))?;
    let pt = |p: nalgebra::Point2<f32>| [p.x, p.y];
    let seg = |s: [nalgebra::Point2<f32>; 2]| [pt(s[0]), pt(s[1])];
    let t = r.timings_ms;
    let mut rec = Record {
        image: name.to_string(),
        width: r.width,
        height: r.height,
        points: r.points.iter().map(|p| [p.x, p.y, p.value]).collect(),
        regions: r.regions.clone(),
        gist: r.gist.clone(),
        vp: r.road.vp.map(pt),
        left: r.road.left.map(seg),
        right: r.road.right.map(seg),
        center_x: r.road.center_x,
        heading_deg: r.road.heading_deg,
        fused_center_x: r.fused.as_ref().and_then(|f| f.center_x),
        timings_ms: Timings {
            resize: t.resize,
            front_end: t.front_end,
            road_hough: t.road_hough,
            road_fused: t.road_fused,
            overlay: 0.0,
        },
        millis: 0.0,
    };
    if let Some(dest) = overlay {
        let s = Instant::now();
        draw(input, &rec, dest)?;
        rec.timings_ms.overlay = millis_since(s);
    }
    rec.millis = millis_since(start);
    Ok(rec)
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
    let mut params = args.params.load(Params::default())?;
    params.fused &= !args.no_fused;
    let mut pipeline = Pipeline::new(params).map_err(CliError::plain)?;
    let code = for_each_file(&files, errors, |path| {
        let img = load_image(path, args.max_pixels)?.into_rgb8();
        let dest = args.overlay.as_ref().map(|d| {
            let stem = path
                .file_stem()
                .map_or_else(|| "frame".into(), |s| s.to_string_lossy());
            d.join(format!("{stem}_pipeline.png"))
        });
        let rec = frame(
            &mut pipeline,
            &path.display().to_string(),
            &img,
            dest.as_deref(),
        )?;
        out.write(&rec)
    })?;
    out.finish()?;
    Ok(code)
}
