//! `beobot gist`: the 544-value gist vector of images (beobot-vision `gist`).

use std::path::PathBuf;
use std::process::ExitCode;

use beobot_vision::gist::gist_from_maps;
use beobot_vision::saliency::{SaliencyParams, SaliencyWorkspace};
use serde::Serialize;

use crate::common::{CliError, JsonLines, for_each_file};
use crate::input::{IMAGE_EXTENSIONS, SHRINKING_MAX_PIXELS, collect_inputs, load_image};
use crate::params::ParamsArg;
use beobot_vision::imageops::{fit_rgb, fit_within};

/// Arguments of `beobot gist`.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Input limits: images of at most --max-pixels pixels (checked from the header before decoding); truncated JPEGs are refused; folders are walked once per real file, skipping what is not a regular file."
)]
pub(crate) struct Args {
    /// Write JSON Lines here instead of stdout.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Images are processed at most this large (longer side, pixels, 1 to 2048; aspect
    /// kept). Default 160, the robot's 160x120 front-end frames.
    #[arg(long, default_value_t = 160, value_parser = clap::value_parser!(u32).range(1..=2048))]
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

/// The parameters `beobot params gist` prints and `--params` reads (the gist is computed from
/// the saliency pyramids' channels).
pub(crate) type Params = SaliencyParams;

#[derive(Serialize)]
struct Record {
    image: String,
    gist: Vec<f32>,
}

/// Prints one gist record per image.
pub(crate) fn run(args: Args) -> Result<ExitCode, CliError> {
    let (files, errors) = collect_inputs(&args.inputs, IMAGE_EXTENSIONS);
    let mut out = JsonLines::open(args.out.as_deref())?;
    let params = args.params.load(Params::default())?;
    // Frames of one size reuse the previous frame's buffers.
    let mut workspace = SaliencyWorkspace::new();
    let code = for_each_file(&files, errors, |path| {
        let img = load_image(path, args.max_pixels)?.into_rgb8();
        let (w, h) = img.dimensions();
        let (ww, wh) = fit_within(w, h, args.max_side);
        let work = fit_rgb(&img, ww, wh).map_err(|e| CliError::at(path, e))?;
        let maps = workspace
            .saliency_maps(&work, &params)
            .map_err(|e| CliError::at(path, e))?;
        let g = gist_from_maps(&maps);
        workspace.recycle(maps);
        out.write(&Record {
            image: path.display().to_string(),
            gist: g,
        })
    })?;
    out.finish()?;
    Ok(code)
}
