//! Step 1-2 of the Gabor VP: the per-pixel texture orientation and its confidence
//! (dissertation 4.2.2, eqs. 4.1-4.2).

use image::{GrayImage, Luma};

use super::{GaborNormalization, GaborVpParams, OrientationEstimate};
use crate::VisionError;
use crate::gabor::gabor_pyramid;
use crate::pyramid::{FloatImage, PyramidParams, resize_bilinear};

/// Per-pixel texture orientation and confidence on the work image.
#[derive(Debug, Clone, PartialEq)]
pub struct OrientationField {
    /// Width (pixels).
    pub width: u32,
    /// Height (pixels).
    pub height: u32,
    /// Edge (texture) direction in radians in [0, π), row-major: the direction along the
    /// stripes, perpendicular to the winning filter's wave vector.
    pub direction: Vec<f32>,
    /// Normalized confidence in [0, 1] (eq. 4.2, min-max normalized).
    pub confidence: Vec<f32>,
    /// Index of the largest orientation response.
    pub argmax: Vec<u8>,
    /// Averaged response of the largest orientation (0..255 scale).
    pub strength: Vec<f32>,
}

/// Min-max stretch to [0, 255]; a map whose largest response is at most `floor` is flat
/// (all zero), see [`GaborVpParams::min_response`].
impl OrientationField {
    /// True when the field is non-empty and every per-pixel vector holds `width × height`
    /// entries. The voting functions treat any other field (built by hand) as having no VP.
    #[must_use]
    pub fn is_consistent(&self) -> bool {
        let n = self.width as usize * self.height as usize;
        n > 0
            && self.direction.len() == n
            && self.confidence.len() == n
            && self.argmax.len() == n
            && self.strength.len() == n
    }
}

fn level_range(level: &[FloatImage]) -> (f32, f32) {
    level
        .iter()
        .flat_map(|m| m.as_raw().iter())
        .fold((f32::MAX, f32::MIN), |(lo, hi), &v| (lo.min(v), hi.max(v)))
}

fn normalize_255(img: &mut FloatImage, floor: f32) {
    let (lo, hi) = level_range(std::slice::from_ref(img));
    stretch_255(img, lo, hi, floor);
}

fn stretch_255(img: &mut FloatImage, lo: f32, hi: f32, floor: f32) {
    let s = if hi > lo && hi > floor {
        255.0 / (hi - lo)
    } else {
        0.0
    };
    for v in img.iter_mut() {
        *v = (*v - lo) * s;
    }
}

/// Eqs. 4.1 and 4.2 on a grey work image.
///
/// # Errors
/// [`VisionError::TooSmall`] when the image cannot hold `scales` pyramid levels;
/// [`VisionError::InvalidParameter`] for parameters outside their documented ranges
/// ([`GaborVpParams::validate`]) or fewer than 2 orientations.
pub fn orientation_field(
    gray: &GrayImage,
    params: &GaborVpParams,
) -> Result<OrientationField, VisionError> {
    let (w, h) = gray.dimensions();
    if w == 0 || h == 0 {
        return Err(VisionError::EmptyImage {
            width: w,
            height: h,
        });
    }
    params.validate()?;
    let img = FloatImage::from_fn(w, h, |x, y| Luma([f32::from(gray.get_pixel(x, y)[0])]));
    let pyr = gabor_pyramid(
        &img,
        &PyramidParams::binomial5(params.scales),
        &params.gabor,
    )?;
    let no = pyr.angles_rad.len();
    let n = crate::numeric::checked_len(w, h, 1, 4, "orientation field")?;
    let mut avg = vec![vec![0f32; n]; no];
    for level in &pyr.levels {
        // One stretch for all orientations of the level keeps their ratios (eq. 4.2 and the
        // orientation read-out compare them); per map, each is stretched by its own maximum.
        let joint = match params.normalization {
            GaborNormalization::PerScale => Some(level_range(level)),
            GaborNormalization::PerMap => None,
        };
        for (k, map) in level.iter().enumerate() {
            let mut m = map.clone();
            match joint {
                Some((lo, hi)) => stretch_255(&mut m, lo, hi, params.min_response),
                None => normalize_255(&mut m, params.min_response),
            }
            let full = if m.dimensions() == (w, h) {
                m
            } else {
                resize_bilinear(&m, w, h)?
            };
            let axis = params.halve_axis_orientations && (k == 0 || 2 * k == no);
            let scale = if axis { 0.5 } else { 1.0 } / pyr.levels.len() as f32;
            for (a, &v) in avg[k].iter_mut().zip(full.as_raw()) {
                *a += v * scale;
            }
        }
    }
    let mut direction = vec![0f32; n];
    let mut conf = vec![0f32; n];
    let mut argmax = vec![0u8; n];
    let mut strength = vec![0f32; n];
    let (cs, sn): (Vec<f32>, Vec<f32>) = pyr
        .angles_rad
        .iter()
        .map(|a| ((2.0 * a).cos(), (2.0 * a).sin()))
        .unzip();
    for i in 0..n {
        let (mut b1, mut b2, mut k1) = (f32::MIN, f32::MIN, 0usize);
        let (mut sc, mut ss) = (0f32, 0f32);
        for k in 0..no {
            let r = avg[k][i];
            sc += r * cs[k];
            ss += r * sn[k];
            if r > b1 {
                b2 = b1;
                b1 = r;
                k1 = k;
            } else if r > b2 {
                b2 = r;
            }
        }
        conf[i] = if b1 > 0.0 { 1.0 - b2 / b1 } else { 0.0 };
        argmax[i] = k1 as u8;
        strength[i] = b1;
        let wave = match params.orientation {
            OrientationEstimate::Interpolated => 0.5 * ss.atan2(sc),
            OrientationEstimate::Argmax => pyr.angles_rad[k1],
        };
        direction[i] = (wave + std::f32::consts::FRAC_PI_2).rem_euclid(std::f32::consts::PI);
    }
    let (lo, hi) = conf
        .iter()
        .fold((f32::MAX, f32::MIN), |(a, b), &v| (a.min(v), b.max(v)));
    let s = if hi > lo { 1.0 / (hi - lo) } else { 0.0 };
    conf.iter_mut().for_each(|c| *c = (*c - lo) * s);
    Ok(OrientationField {
        width: w,
        height: h,
        direction,
        confidence: conf,
        argmax,
        strength,
    })
}
