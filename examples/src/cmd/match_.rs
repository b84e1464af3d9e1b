//! `beobot match IMAGE_A IMAGE_B [--out FILE.json]`: SIFT keypoints of both images, exact
//! nearest neighbors with Lowe's ratio test (0.8), and a RANSAC homography (3 px) mapping A
//! to B. One JSON record:
//! `{"matches":[[xa,ya,xb,yb],...],"homography":[h11,...,h33]|null,"inliers":n,"millis":f}`;
//! `matches` are the ratio-test matches (inliers first when a homography was found) and the
//! homography is row-major, normalized to h33 = 1.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use beobot_vision::matching::{LOWE_RATIO, brute_force_knn2_parallel, ratio_test};
use beobot_vision::ransac::{RansacParams, ransac_homography};
use beobot_vision::sift::{SiftParams, sift_parallel};
use nalgebra::Point2;
use rand::SeedableRng;
use serde::Serialize;

use crate::common::{CliError, JsonLines, millis_since};
use crate::input::{SIFT_MAX_PIXELS, load_image};
use crate::params::ParamsArg;

/// Arguments of `beobot match`.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Input limits: each image of at most --max-pixels pixels (checked from the header before decoding); --ratio in (0, 1], --threshold positive; truncated JPEGs are refused."
)]
pub(crate) struct Args {
    /// The source image (the homography maps its pixels to IMAGE_B's).
    image_a: PathBuf,
    /// The destination image.
    image_b: PathBuf,
    /// Write the JSON record here instead of stdout.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Lowe's ratio: keep a match when its nearest distance is below this share of the
    /// second nearest (0 < ratio <= 1) [default: 0.8, Lowe 2004].
    #[arg(long, value_parser = parse_ratio)]
    ratio: Option<f32>,
    /// RANSAC inlier threshold, pixels (positive, finite) [default: RansacParams's].
    #[arg(long, value_parser = parse_threshold)]
    threshold: Option<f32>,
    #[command(flatten)]
    params: ParamsArg,
    /// RANSAC seed (the result is deterministic for a given seed).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Refuse images with more pixels than this (width x height, read from the file header
    /// before decoding) (each image); SIFT doubles the image first, about 170 bytes of memory a pixel.
    #[arg(long = "max-pixels", default_value_t = SIFT_MAX_PIXELS, value_parser = clap::value_parser!(u64).range(1..))]
    max_pixels: u64,
}

fn check_ratio(r: f32) -> Result<f32, String> {
    if r > 0.0 && r <= 1.0 {
        Ok(r)
    } else {
        Err(format!("{r} is not in (0, 1]"))
    }
}

fn check_threshold(t: f32) -> Result<f32, String> {
    if t.is_finite() && t > 0.0 {
        Ok(t)
    } else {
        Err(format!("{t} is not a positive, finite number of pixels"))
    }
}

fn parse_ratio(s: &str) -> Result<f32, String> {
    check_ratio(s.parse().map_err(|e| format!("{e}"))?)
}

fn parse_threshold(s: &str) -> Result<f32, String> {
    check_threshold(s.parse().map_err(|e| format!("{e}"))?)
}

/// The parameters `beobot params match` prints and `--params` reads: the three stages.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub(crate) struct Params {
    /// SIFT on both images.
    pub(crate) sift: SiftParams,
    /// Lowe's ratio test, in (0, 1].
    pub(crate) ratio: f32,
    /// The homography fit.
    pub(crate) ransac: RansacParams,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            sift: SiftParams::default(),
            ratio: LOWE_RATIO,
            ransac: RansacParams::default(),
        }
    }
}

/// The file's parameters (or the defaults) with the flags laid over them, checked.
fn params(args: &Args) -> Result<Params, CliError> {
    let mut p = args.params.load(Params::default())?;
    if let Some(r) = args.ratio {
        p.ratio = r;
    }
    if let Some(t) = args.threshold {
        p.ransac.threshold_px = t;
    }
    check_ratio(p.ratio).map_err(|e| CliError::plain(format!("ratio: {e}")))?;
    check_threshold(p.ransac.threshold_px)
        .map_err(|e| CliError::plain(format!("ransac.threshold_px: {e}")))?;
    Ok(p)
}

#[derive(Serialize)]
struct Record {
    matches: Vec<[f32; 4]>,
    homography: Option<[f64; 9]>,
    inliers: usize,
    millis: f64,
}

/// Extracts, matches and fits; `millis` covers all three (not image decoding).
pub(crate) fn run(args: Args) -> Result<ExitCode, CliError> {
    let a = load_image(&args.image_a, args.max_pixels)?.into_luma8();
    let b = load_image(&args.image_b, args.max_pixels)?.into_luma8();
    let p = params(&args)?;
    let start = Instant::now();
    let params = p.sift;
    let fa = sift_parallel(&a, &params).map_err(|e| CliError::at(&args.image_a, e))?;
    let fb = sift_parallel(&b, &params).map_err(|e| CliError::at(&args.image_b, e))?;
    let nn = brute_force_knn2_parallel(&fa.descriptors, &fb.descriptors);
    let good = ratio_test(&nn, p.ratio).map_err(CliError::plain)?;
    let pa: Vec<Point2<f32>> = good
        .iter()
        .map(|m| Point2::new(fa.keypoints[m.query].x, fa.keypoints[m.query].y))
        .collect();
    let pb: Vec<Point2<f32>> = good
        .iter()
        .map(|m| Point2::new(fb.keypoints[m.database].x, fb.keypoints[m.database].y))
        .collect();
    let ransac = p.ransac;
    let mut rng = rand::rngs::StdRng::seed_from_u64(args.seed);
    let fit = ransac_homography(&pa, &pb, &ransac, &mut rng).map_err(CliError::plain)?;
    // Inliers first, then the other ratio-test matches.
    let mut order: Vec<usize> = (0..good.len()).collect();
    let mut is_inlier = vec![false; good.len()];
    if let Some(f) = &fit {
        f.inliers.iter().for_each(|&i| is_inlier[i] = true);
        order.sort_by_key(|&i| !is_inlier[i]);
    }
    let millis = millis_since(start);
    let record = Record {
        matches: order
            .iter()
            .map(|&i| [pa[i].x, pa[i].y, pb[i].x, pb[i].y])
            .collect(),
        homography: fit.as_ref().map(|f| {
            let m = f.matrix;
            [
                m[(0, 0)],
                m[(0, 1)],
                m[(0, 2)],
                m[(1, 0)],
                m[(1, 1)],
                m[(1, 2)],
                m[(2, 0)],
                m[(2, 1)],
                m[(2, 2)],
            ]
        }),
        inliers: fit.as_ref().map_or(0, |f| f.inliers.len()),
        millis,
    };
    let mut out = JsonLines::open(args.out.as_deref())?;
    out.write(&record)?;
    out.finish()?;
    Ok(ExitCode::SUCCESS)
}
