//! `beobot road`: road vanishing point, boundaries, center and heading of images, through
//! `beobot_vision::road::RoadEstimator` (Hough 5.2.2.1, region 4.2.1, Gabor 4.2.2, fused
//! 4.2.3) with the Beobot camera at the work size.
//!
//! Frames are reduced to `--work-width` columns (320 by default, the resolution the
//! dissertation's constants are tuned for) by `beobot_vision::imageops::fit_rgb`, and the
//! results map back to input pixels by pixel centers (`beobot_vision::pipeline::road_to_input`).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use beobot_vision::imageops::{PixelMap, fit_rgb, size_for_width};
use beobot_vision::pipeline::road_to_input;
use beobot_vision::road::region::RoadRegion;
use beobot_vision::road::{
    BEOBOT_CAMERA_HEIGHT_M, BEOBOT_HALF_HFOV_DEG, Camera, RoadEstimate, RoadEstimator, RoadMethod,
    RoadParams,
};
use image::{Rgb, RgbImage};
use serde::{Deserialize, Serialize};

use crate::common::{CliError, JsonLines, for_each_file, millis_since};
use crate::input::{IMAGE_EXTENSIONS, SHRINKING_MAX_PIXELS, collect_inputs, load_image};
use crate::params::{ParamsArg, read_value};

/// Which recognizer to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum Method {
    /// Canny edges, Hough segments, VP vote over camera directions, road lines (5.2.2.1).
    Hough,
    /// Road region from graph segmentation (4.2.1).
    Region,
    /// Gabor vanishing point and GRVS x CD boundaries (4.2.2).
    Gabor,
    /// Region and Gabor boundary fused by the Kalman filter (4.2.3), Hough VP.
    Fused,
}

impl From<Method> for RoadMethod {
    fn from(m: Method) -> Self {
        match m {
            Method::Hough => RoadMethod::Hough,
            Method::Region => RoadMethod::Region,
            Method::Gabor => RoadMethod::Gabor,
            Method::Fused => RoadMethod::Fused,
        }
    }
}

/// Arguments of `beobot road`.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Input limits: images of at most --max-pixels pixels (checked from the header before decoding), processed at --work-width 16..=4096; truncated JPEGs are refused; folders are walked once per real file, skipping what is not a regular file."
)]
pub(crate) struct Args {
    /// Recognizer.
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
    #[command(flatten)]
    params: ParamsArg,
    /// Image files or folders.
    #[arg(required = true)]
    inputs: Vec<PathBuf>,
}

/// The camera behind the degrees and meters `road` reports.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub(crate) struct CameraParams {
    /// Horizontal field of view, degrees, in (0, 180) (Beobot 2.0: 54).
    pub(crate) hfov_deg: f32,
    /// Height of the camera above the ground, meters (Beobot 2.0: 1.13).
    pub(crate) height_m: f32,
}

impl Default for CameraParams {
    fn default() -> Self {
        Self {
            hfov_deg: 2.0 * BEOBOT_HALF_HFOV_DEG,
            height_m: BEOBOT_CAMERA_HEIGHT_M,
        }
    }
}

impl CameraParams {
    /// The level pinhole camera at the work size.
    fn at(&self, width: u32, height: u32) -> Result<Camera, String> {
        Camera::from_hfov(width, height, self.hfov_deg, self.height_m).map_err(|e| e.to_string())
    }
}

/// The parameters `beobot params road` prints and `--params` reads: the camera and the
/// method's `RoadParams`. The method's defaults depend on the work size (the Hough VP
/// candidates come from the focal length), so a file is laid over the defaults of each work
/// size the inputs give; a field it sets stays fixed across sizes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct Params {
    /// The camera.
    pub(crate) camera: CameraParams,
    /// The recognizer's parameters (one variant, the `--method`'s).
    pub(crate) method: RoadParams,
}

impl Params {
    /// The defaults of `method` for the default camera at `width`×`height`.
    pub(crate) fn defaults(
        method: Method,
        camera: CameraParams,
        width: u32,
        height: u32,
    ) -> Result<Self, String> {
        let cam = camera.at(width, height)?;
        Ok(Self {
            camera,
            method: RoadParams::defaults(method.into(), &cam),
        })
    }
}

/// What `beobot params road` prints for `method`. With a work size, every field at that size
/// (a file of it pins them all). Without one, the fields derived from the camera and the work
/// size (the Hough VP candidates' focal length, principal point and horizon row, the road-line
/// rows, the degrees and millimeters per pixel, the Gabor candidates' camera) are left out, so
/// the file, edited or not, works at any frame size and lens: `--params` derives what it lacks
/// for each work size and for the file's `camera`.
pub(crate) fn params_dump(
    method: Method,
    size: Option<(u32, u32)>,
) -> Result<serde_json::Value, String> {
    let at = |camera: CameraParams, (w, h): (u32, u32)| -> Result<serde_json::Value, String> {
        // Through text, so that an f32 prints as written (1.13, not 1.1299999952316284).
        let text = serde_json::to_string(&Params::defaults(method, camera, w, h)?);
        serde_json::from_str(&text.map_err(|e| e.to_string())?).map_err(|e| e.to_string())
    };
    if let Some(size) = size {
        return at(CameraParams::default(), size);
    }
    let mut dump = at(CameraParams::default(), (320, 240))?;
    // A field is derived when it changes with another lens, camera height and aspect ratio.
    let other = CameraParams {
        hfov_deg: 80.0,
        height_m: 0.5,
    };
    let other = at(other, (640, 360))?;
    if let (Some(method), Some(other)) = (dump.get_mut("method"), other.get("method")) {
        keep_common(method, other);
    }
    Ok(dump)
}

/// Keeps in `value` what equals `other`'s, recursing into objects and into arrays of objects
/// of the same length (an enum's tuple variant); false when `value` differs or is an object
/// left empty, so its parent drops it.
fn keep_common(value: &mut serde_json::Value, other: &serde_json::Value) -> bool {
    use serde_json::Value;
    match (value, other) {
        (Value::Object(map), Value::Object(other)) => {
            map.retain(|key, v| other.get(key).is_none_or(|o| keep_common(v, o)));
            !map.is_empty()
        }
        (Value::Array(items), Value::Array(other))
            if items.len() == other.len() && items.iter().all(Value::is_object) =>
        {
            for (v, o) in items.iter_mut().zip(other) {
                keep_common(v, o);
            }
            true
        }
        (v, o) => v == o,
    }
}

/// The `--params` file laid over the defaults at `width`×`height`: the camera and the
/// method's parameters.
pub(crate) fn params_at(
    user: Option<&serde_json::Value>,
    method: Method,
    width: u32,
    height: u32,
) -> Result<(Camera, RoadParams), String> {
    // The camera first: the method's defaults depend on it.
    let camera = match user.and_then(|u| u.get("camera")) {
        Some(c) => crate::params::overlay_value_at(c, CameraParams::default(), "camera")?,
        None => CameraParams::default(),
    };
    let base = Params::defaults(method, camera, width, height)?;
    let p = match user {
        Some(u) => crate::params::overlay_value(u, base)?,
        None => base,
    };
    Ok((p.camera.at(width, height)?, p.method))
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
    /// Row of `center_x` (input pixels).
    center_y: f32,
    heading_deg: Option<f32>,
    lateral_offset_m: Option<f32>,
    confidence: f32,
    /// Why an output is null (`null` when every output the method gives is present).
    reason: Option<&'static str>,
    millis: f64,
}

fn draw_overlay(
    frame: &RgbImage,
    r: &Record<'_>,
    region: Option<&RoadRegion>,
    dest: &Path,
) -> Result<(), CliError> {
    let mut img = frame.clone();
    if let Some(reg) = region {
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
        imageproc::drawing::draw_line_segment_mut(
            &mut img,
            (c, r.center_y + 10.0),
            (c, r.center_y - 10.0),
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

/// Runs the chosen recognizer on every input and prints one record per image.
pub(crate) fn run(args: Args) -> Result<ExitCode, CliError> {
    if let Some(dir) = &args.overlay {
        std::fs::create_dir_all(dir).map_err(|e| CliError::output(Some(dir), e))?;
    }
    let (mut files, errors) = collect_inputs(&args.inputs, IMAGE_EXTENSIONS);
    if args.sequence {
        files.sort_by(|a, b| a.file_name().cmp(&b.file_name()));
    }
    let user = args.params.params.as_deref().map(read_value).transpose()?;
    // A bad file is refused before any input is read (checked at the default work size).
    if let (Some(path), Some(u)) = (&args.params.params, &user) {
        params_at(Some(u), args.method, 320, 240).map_err(|e| CliError::at(path, e))?;
    }
    let mut out = JsonLines::open(args.out.as_deref())?;
    let mut state: Option<RoadEstimator> = None;
    let code = for_each_file(&files, errors, |path| {
        let input = load_image(path, args.max_pixels)?.into_rgb8();
        let (w, h) = input.dimensions();
        if w == 0 || h == 0 {
            return Err(CliError::at(path, "empty image"));
        }
        let start = Instant::now();
        // Never upscale: narrower inputs run at their own width.
        let (ww, wh) = size_for_width(w, h, args.work_width.min(w));
        let frame = fit_rgb(&input, ww, wh).map_err(|e| CliError::at(path, e))?;
        let fresh = state.as_ref().is_none_or(|s| {
            let c = s.camera();
            (c.width, c.height) != (ww, wh)
        });
        if fresh {
            let (camera, params) =
                params_at(user.as_ref(), args.method, ww, wh).map_err(|e| CliError::at(path, e))?;
            let est =
                RoadEstimator::with_params(params, camera).map_err(|e| CliError::at(path, e))?;
            state = Some(est);
        }
        let est = state.as_mut().expect("state was just set");
        if !args.sequence {
            est.reset();
        }
        let r: RoadEstimate = est.step(&frame).map_err(|e| CliError::at(path, e))?;
        let millis = millis_since(start);
        let map = PixelMap::new((ww, wh), (w, h)).map_err(|e| CliError::at(path, e))?;
        let r = road_to_input(&r, &map);
        let px = |p: nalgebra::Point2<f32>| [p.x, p.y];
        let rec = Record {
            image: &path.to_string_lossy(),
            width: w,
            height: h,
            vp: r.vp.map(px),
            left: r.left.map(|s| [px(s[0]), px(s[1])]),
            right: r.right.map(|s| [px(s[0]), px(s[1])]),
            center_x: r.center_x,
            center_y: r.center_y,
            heading_deg: r.heading_deg,
            lateral_offset_m: r.lateral_offset_m,
            confidence: r.confidence,
            reason: r.reason.map(|x| x.describe()),
            millis,
        };
        if let Some(dir) = &args.overlay {
            let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("image");
            draw_overlay(
                &input,
                &rec,
                est.region(),
                &dir.join(format!("{stem}_road.png")),
            )?;
        }
        out.write(&rec)
    })?;
    out.finish()?;
    Ok(code)
}
