//! `beobot keypoints [--out FILE.jsonl] [--no-upsample] INPUT...`: SIFT keypoints of images
//! (OpenCV defaults, beobot_vision::sift), one JSON record per image:
//! `{"image":path,"keypoints":[[x,y,scale,angle],...],"millis":f}` with x, y in pixels,
//! scale the blob sigma in pixels and angle in radians (atan2 with y down).

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use beobot_vision::sift::{SiftParams, sift_parallel};
use serde::Serialize;

use crate::common::{CliError, JsonLines, for_each_file, millis_since};
use crate::input::{IMAGE_EXTENSIONS, SIFT_MAX_PIXELS, collect_inputs, load_image};
use crate::params::ParamsArg;

/// Arguments of `beobot keypoints`.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Input limits: images of at most --max-pixels pixels (checked from the header before decoding; SIFT doubles the image, about 170 bytes a pixel); truncated JPEGs are refused; folders are walked once per real file, skipping what is not a regular file."
)]
pub(crate) struct Args {
    /// Image files or folders (walked recursively).
    #[arg(required = true)]
    inputs: Vec<PathBuf>,
    /// Write JSON Lines here instead of stdout.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Skip the initial doubling of the image (faster, fewer small keypoints); sets
    /// `upsample: false` over the params.
    #[arg(long)]
    no_upsample: bool,
    #[command(flatten)]
    params: ParamsArg,
    /// Refuse images with more pixels than this (width x height, read from the file header
    /// before decoding); SIFT doubles the image first, about 170 bytes of memory a pixel.
    #[arg(long = "max-pixels", default_value_t = SIFT_MAX_PIXELS, value_parser = clap::value_parser!(u64).range(1..))]
    max_pixels: u64,
}

#[derive(Serialize)]
struct Record {
    image: String,
    keypoints: Vec<[f32; 4]>,
    millis: f64,
}

/// The parameters `beobot params keypoints` prints and `--params` reads.
pub(crate) type Params = SiftParams;

/// Runs SIFT on every input image; `millis` covers the extraction only (not decoding).
pub(crate) fn run(args: Args) -> Result<ExitCode, CliError> {
    let (files, errors) = collect_inputs(&args.inputs, IMAGE_EXTENSIONS);
    let mut params = args.params.load(Params::default())?;
    if args.no_upsample {
        params.upsample = false;
    }
    let mut out = JsonLines::open(args.out.as_deref())?;
    let code = for_each_file(&files, errors, |path| {
        let img = load_image(path, args.max_pixels)?.into_luma8();
        let start = Instant::now();
        let f = sift_parallel(&img, &params).map_err(|e| CliError::at(path, e))?;
        let millis = millis_since(start);
        out.write(&Record {
            image: path.display().to_string(),
            keypoints: f
                .keypoints
                .iter()
                .map(|k| [k.x, k.y, k.scale, k.angle])
                .collect(),
            millis,
        })
    })?;
    out.finish()?;
    Ok(code)
}
