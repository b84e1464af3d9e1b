//! `beobot saliency`: saliency map, salient points and regions of images (beobot-vision
//! `frontend`), on a copy of at most `--max-side` pixels made by
//! `beobot_vision::imageops::fit_rgb`; points map back to input pixels by pixel centers and
//! box edges by scaling (`beobot_vision::imageops::PixelMap`).

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use beobot_vision::frontend::{FrontEnd, FrontEndParams};
use beobot_vision::imageops::{
    PixelMap, fit_rgb, fit_within, float_to_gray_scaled, resize_bilinear,
};
use serde::Serialize;

use crate::common::{CliError, JsonLines, for_each_file, millis_since};
use crate::input::{IMAGE_EXTENSIONS, SHRINKING_MAX_PIXELS, collect_inputs, load_image};
use crate::params::ParamsArg;

/// Arguments of `beobot saliency`.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Input limits: images of at most --max-pixels pixels (checked from the header before decoding), processed at --max-side 1..=2048; truncated JPEGs are refused; folders are walked once per real file, skipping what is not a regular file."
)]
pub(crate) struct Args {
    /// Write JSON Lines here instead of stdout.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Write each saliency map as an 8-bit PNG at the input size into this folder.
    #[arg(long)]
    maps: Option<PathBuf>,
    /// Images are processed at most this large (longer side, pixels, 1 to 2048; aspect
    /// kept) — the robot ran at 160x120; points and regions are reported in input pixels.
    #[arg(long, default_value_t = 256, value_parser = clap::value_parser!(u32).range(1..=2048))]
    max_side: u32,
    /// Refuse images with more pixels than this (width x height, read from the file header
    /// before decoding); about 6 bytes of memory a pixel.
    #[arg(long = "max-pixels", default_value_t = SHRINKING_MAX_PIXELS, value_parser = clap::value_parser!(u64).range(1..))]
    max_pixels: u64,
    #[command(flatten)]
    params: ParamsArg,
    /// Image files or folders of images.
    #[arg(required = true)]
    inputs: Vec<PathBuf>,
}

/// The parameters `beobot params saliency` prints and `--params` reads.
pub(crate) type Params = FrontEndParams;

#[derive(Serialize)]
struct Record {
    image: String,
    width: u32,
    height: u32,
    points: Vec<[f32; 3]>,
    regions: Vec<[u32; 4]>,
    millis: f64,
}

/// Runs the front end on every input and prints one record per image.
pub(crate) fn run(args: Args) -> Result<ExitCode, CliError> {
    let (files, errors) = collect_inputs(&args.inputs, IMAGE_EXTENSIONS);
    if let Some(d) = &args.maps {
        std::fs::create_dir_all(d).map_err(|e| CliError::output(Some(d), e))?;
    }
    let mut out = JsonLines::open(args.out.as_deref())?;
    let params = args.params.load(Params::default())?;
    // Frames of one size reuse the previous frame's buffers.
    let mut front_end = FrontEnd::new(params);
    let code = for_each_file(&files, errors, |path| {
        let img = load_image(path, args.max_pixels)?.into_rgb8();
        let start = Instant::now();
        let (w, h) = img.dimensions();
        let (ww, wh) = fit_within(w, h, args.max_side);
        let work = fit_rgb(&img, ww, wh).map_err(|e| CliError::at(path, e))?;
        let r = front_end.run(&work).map_err(|e| CliError::at(path, e))?;
        let map = PixelMap::new((ww, wh), (w, h)).map_err(|e| CliError::at(path, e))?;
        // Box edges scaled to input pixels, rounded to whole pixels inside the image.
        let edge = |v: f32, max: u32| (v.round().max(0.0) as u32).min(max);
        let record = Record {
            image: path.display().to_string(),
            width: w,
            height: h,
            points: r
                .points
                .iter()
                .map(|p| [map.x(p.x), map.y(p.y), p.value])
                .collect(),
            regions: r
                .regions
                .iter()
                .map(|g| {
                    let b = map.bbox(g.bbox);
                    [edge(b[0], w), edge(b[1], h), edge(b[2], w), edge(b[3], h)]
                })
                .collect(),
            millis: millis_since(start),
        };
        if let Some(d) = &args.maps {
            let up = resize_bilinear(&r.saliency, w, h).map_err(|e| CliError::at(path, e))?;
            let stem = path
                .file_stem()
                .map_or_else(|| "map".into(), |s| s.to_string_lossy());
            let dst = d.join(format!("{stem}.png"));
            float_to_gray_scaled(&up)
                .save(&dst)
                .map_err(|e| CliError::output(Some(&dst), e))?;
        }
        out.write(&record)
    })?;
    out.finish()?;
    Ok(code)
}
