//! `beobot segment`: Felzenszwalb–Huttenlocher graph segmentation of images
//! (beobot_vision::segmentation).

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use beobot_vision::segmentation::{SegmentationParams, segment_image};
use image::{ImageBuffer, Luma};
use serde::Serialize;

use crate::common::{CliError, JsonLines, for_each_file, millis_since};
use crate::input::{IMAGE_EXTENSIONS, SEGMENT_MAX_PIXELS, collect_inputs, load_image};
use crate::params::ParamsArg;

/// Arguments of `beobot segment`.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Input limits: images of at most --max-pixels pixels (checked from the header before decoding; segmentation works at full resolution, about 100 bytes a pixel); parameters outside the documented ranges of SegmentationParams are refused; truncated JPEGs are refused."
)]
pub(crate) struct Args {
    /// Scale constant k of tau(C) = k/|C| [default: SegmentationParams's, 400 (dissertation 4.2.1)].
    #[arg(long)]
    k: Option<f32>,
    /// Gaussian pre-smoothing sigma in pixels [default: SegmentationParams's, 0.5].
    #[arg(long)]
    sigma: Option<f32>,
    /// Minimum segment size in pixels [default: SegmentationParams's, 100].
    #[arg(long = "min-size")]
    min_size: Option<usize>,
    #[command(flatten)]
    params: ParamsArg,
    /// Refuse images with more pixels than this (width x height, read from the file header
    /// before decoding); segmentation works at full resolution, about 100 bytes of memory a pixel.
    #[arg(long = "max-pixels", default_value_t = SEGMENT_MAX_PIXELS, value_parser = clap::value_parser!(u64).range(1..))]
    max_pixels: u64,
    /// Write a 16-bit PNG label image per input into this folder (`<stem>_labels.png`).
    #[arg(long)]
    labels: Option<PathBuf>,
    /// Write JSON Lines here instead of stdout.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Image files or folders.
    #[arg(required = true)]
    inputs: Vec<PathBuf>,
}

#[derive(Serialize)]
struct Record<'a> {
    image: &'a str,
    segments: usize,
    millis: f64,
}

/// The parameters `beobot params segment` prints and `--params` reads.
pub(crate) type Params = SegmentationParams;

/// The file's parameters (or the defaults) with the flags laid over them.
fn params(args: &Args) -> Result<Params, CliError> {
    let mut p = args.params.load(Params::default())?;
    if let Some(k) = args.k {
        p.k = k;
    }
    if let Some(sigma) = args.sigma {
        p.sigma = sigma;
    }
    if let Some(min_size) = args.min_size {
        p.min_size = min_size;
    }
    Ok(p)
}

/// Segments every input and prints one record per image.
pub(crate) fn run(args: Args) -> Result<ExitCode, CliError> {
    let params = params(&args)?;
    if let Some(dir) = &args.labels {
        std::fs::create_dir_all(dir).map_err(|e| CliError::output(Some(dir), e))?;
    }
    let (files, errors) = collect_inputs(&args.inputs, IMAGE_EXTENSIONS);
    let mut out = JsonLines::open(args.out.as_deref())?;
    let code = for_each_file(&files, errors, |path| {
        let rgb = load_image(path, args.max_pixels)?.into_rgb8();
        let start = Instant::now();
        let seg = segment_image(&rgb, &params).map_err(|e| CliError::at(path, e))?;
        let millis = millis_since(start);
        if let Some(dir) = &args.labels {
            if seg.count > usize::from(u16::MAX) + 1 {
                return Err(CliError::at(
                    path,
                    format!("{} segments do not fit a 16-bit label image", seg.count),
                ));
            }
            let img: ImageBuffer<Luma<u16>, Vec<u16>> = ImageBuffer::from_raw(
                seg.width,
                seg.height,
                seg.labels.iter().map(|&l| l as u16).collect(),
            )
            .ok_or_else(|| CliError::at(path, "label buffer size"))?;
            let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("image");
            let dest = dir.join(format!("{stem}_labels.png"));
            img.save(&dest)
                .map_err(|e| CliError::output(Some(&dest), e))?;
        }
        out.write(&Record {
            image: &path.to_string_lossy(),
            segments: seg.count,
            millis,
        })
    })?;
    out.finish()?;
    Ok(code)
}
