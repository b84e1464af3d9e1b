//! SIFT keypoints and descriptors (Lowe 2004), the signature of salient landmarks in the
//! dissertation's section 5.2.1 and the workload of the distributed SIFT benchmark of 2.5.2.1
//! (Table 2.8).
//!
//! The pipeline follows OpenCV's `SIFT_Impl` defaults (Lowe 2004): the grey image is
//! doubled (bilinear), blurred to sigma 1.6 assuming a camera blur of 0.5, and split into
//! octaves of 3 layers (k = 2^(1/3), 6 Gaussian and 5 difference-of-Gaussian images each).
//! Extrema of the DoG stack in 3x3x3 neighborhoods are refined by up to 5 Newton steps, then
//! rejected for low contrast (|D| * 3 < 0.04 on a [0, 1] intensity scale) and for edge-like
//! curvature (tr(H)^2 * r >= (r + 1)^2 det(H), r = 10). Each survivor gets one keypoint per
//! orientation peak (36-bin histogram, peaks >= 0.8 of the maximum) and a 4x4x8 descriptor,
//! clamped at 0.2, renormalized and stored as 128 bytes.
//!
//! Coordinates: pixel centers of the input image, x right, y down. [`Keypoint::scale`] is the
//! blob's Gaussian sigma in input pixels (OpenCV's `size` is twice this) and
//! [`Keypoint::angle`] is the dominant gradient direction in radians, `atan2(dy, dx)` with y
//! down, in [0, 2 pi): it equals OpenCV's `angle` converted from degrees.

mod blur;
mod descriptor;

use crate::par::prelude::*;
use image::GrayImage;

use crate::VisionError;
use blur::{Plane, difference, gaussian_blur_with, subsample2, upsample2_with};
pub use descriptor::DESCRIPTOR_LEN;
use descriptor::{
    Samples, dominant_orientations, float_descriptor_with, orientation_histogram, quantise,
};

/// A SIFT descriptor quantised to bytes (the float descriptor x 512, saturated).
pub type Descriptor = [u8; DESCRIPTOR_LEN];

/// Parameters of [`sift`]. `Default` is OpenCV's `SIFT::create()` (Lowe 2004), which
/// the dissertation's "suggested parameters" of Lowe's recognizer correspond to (5.2.1).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct SiftParams {
    /// Layers per octave (Lowe's s; default 3; `1..=16`).
    pub octave_layers: usize,
    /// Blur of the first layer of each octave, pixels of that octave (default 1.6; in
    /// `(0, `[`MAX_SIGMA`]`]`: the widest layer blur is below 8σ and its kernel has
    /// 2·round(4·blur) + 1 taps, so the bound keeps kernels under 1025 taps).
    pub sigma: f32,
    /// Blur the camera is assumed to have applied already, input pixels (default 0.5; in
    /// `[0, `[`MAX_SIGMA`]`]`).
    pub initial_blur: f32,
    /// Contrast threshold on a [0, 1] intensity scale, divided by `octave_layers` as in
    /// OpenCV (default 0.04; Lowe's paper value 0.03 corresponds to 0.09 here).
    pub contrast_threshold: f32,
    /// Edge rejection ratio r of principal curvatures (default 10).
    pub edge_threshold: f32,
    /// Double the image before building the scale space (octave -1; default true).
    pub upsample: bool,
    /// Secondary orientation peaks at least this fraction of the highest get their own
    /// keypoint (default 0.8).
    pub orientation_peak_ratio: f32,
    /// Keep only the strongest this many keypoints by response; 0 keeps all (default 0).
    pub max_features: usize,
}

impl Default for SiftParams {
    fn default() -> Self {
        Self {
            octave_layers: 3,
            sigma: 1.6,
            initial_blur: 0.5,
            contrast_threshold: 0.04,
            edge_threshold: 10.0,
            upsample: true,
            orientation_peak_ratio: 0.8,
            max_features: 0,
        }
    }
}

impl SiftParams {
    /// Default parameters without the initial doubling (faster, fewer small keypoints).
    #[must_use]
    pub fn without_upsampling() -> Self {
        Self {
            upsample: false,
            ..Self::default()
        }
    }

    fn validate(&self) -> Result<(), VisionError> {
        let bad = |name, reason: &str| {
            Err(VisionError::InvalidParameter {
                name,
                reason: reason.to_string(),
            })
        };
        if !(1..=16).contains(&self.octave_layers) {
            return bad("octave_layers", "must be in 1..=16");
        }
        if !(self.sigma.is_finite() && self.sigma > 0.0 && self.sigma <= MAX_SIGMA) {
            return bad("sigma", "must be finite and in (0, 16]");
        }
        if !(self.initial_blur.is_finite()
            && self.initial_blur >= 0.0
            && self.initial_blur <= MAX_SIGMA)
        {
            return bad("initial_blur", "must be finite and in [0, 16]");
        }
        if !(self.contrast_threshold.is_finite() && self.contrast_threshold >= 0.0) {
            return bad("contrast_threshold", "must be finite and >= 0");
        }
        if !(self.edge_threshold.is_finite() && self.edge_threshold > 0.0) {
            return bad("edge_threshold", "must be finite and > 0");
        }
        if !(self.orientation_peak_ratio.is_finite()
            && self.orientation_peak_ratio > 0.0
            && self.orientation_peak_ratio <= 1.0)
        {
            return bad("orientation_peak_ratio", "must be in (0, 1]");
        }
        Ok(())
    }
}

/// A SIFT keypoint in input-image pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Keypoint {
    /// Column of the blob center, pixels (x right).
    pub x: f32,
    /// Row of the blob center, pixels (y down).
    pub y: f32,
    /// Gaussian sigma of the blob, input pixels.
    pub scale: f32,
    /// Dominant gradient direction, radians in [0, 2 pi), `atan2(dy, dx)` with y down.
    pub angle: f32,
    /// |D(x^)|, the interpolated DoG contrast on a [0, 1] intensity scale.
    pub response: f32,
    /// Octave the keypoint was found in: -1 is the doubled image, 0 the input resolution.
    pub octave: i32,
}

/// Keypoints and their descriptors, index-aligned.
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SiftFeatures {
    /// The keypoints.
    pub keypoints: Vec<Keypoint>,
    /// `descriptors[i]` describes `keypoints[i]`.
    #[cfg_attr(feature = "serde", serde(with = "descriptor_serde"))]
    pub descriptors: Vec<Descriptor>,
}

#[cfg(feature = "serde")]
mod descriptor_serde {
    use super::{DESCRIPTOR_LEN, Descriptor};
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub(super) fn serialize<S: Serializer>(d: &[Descriptor], s: S) -> Result<S::Ok, S::Error> {
        let v: Vec<&[u8]> = d.iter().map(|x| &x[..]).collect();
        v.serialize(s)
    }

    pub(super) fn deserialize<'de, De: Deserializer<'de>>(
        de: De,
    ) -> Result<Vec<Descriptor>, De::Error> {
        let v: Vec<Vec<u8>> = Vec::deserialize(de)?;
        v.into_iter()
            .map(|x| {
                <[u8; DESCRIPTOR_LEN]>::try_from(x.as_slice())
                    .map_err(|_| serde::de::Error::custom("descriptor must have 128 bytes"))
            })
            .collect()
    }
}

/// Largest accepted [`SiftParams::sigma`] and [`SiftParams::initial_blur`], pixels: ten
/// times OpenCV's 1.6. Wider blurs only smear the octave, and a kernel radius of 4σ taken
/// from an unbounded sigma would allocate and loop without bound.
pub const MAX_SIGMA: f32 = 16.0;

/// Smallest accepted side, pixels: one octave must keep pixels inside its 5-pixel border.
pub const MIN_SIDE: u32 = 12;
/// Border of each octave where no extremum is searched (`SIFT_IMG_BORDER`).
const BORDER: usize = 5;
/// Newton refinement steps (`SIFT_MAX_INTERP_STEPS`).
const MAX_INTERP_STEPS: usize = 5;
/// Orientation window radius and sigma in units of the keypoint sigma.
const ORI_RADIUS: f32 = 3.0 * 1.5;
const ORI_SIG_FCTR: f32 = 1.5;
const ORI_HIST_BINS: usize = 36;
/// Rows per extremum-search task.
const EXTREMA_BAND: usize = 64;

/// Detects SIFT keypoints of a grey image and describes them, on the calling thread.
///
/// Errors: [`VisionError::EmptyImage`] for a 0-pixel side, [`VisionError::TooSmall`] when a
/// side is under [`MIN_SIDE`], [`VisionError::InvalidParameter`] for bad params,
/// [`VisionError::TooLarge`] when the scale space's planes (the doubled image when
/// `upsample`, `octave_layers + 3` f32 planes per octave) cannot be addressed. A flat image
/// gives no keypoints. Memory is about `4 · (octave_layers + 3) · 4/3 · pixels` f32 values
/// with upsampling (a quarter without), so bound the input size before calling.
///
/// # Example
/// ```
/// use beobot_vision::sift::{sift, SiftParams};
/// // A dark disc on a bright background: one blob of radius ~6 px.
/// let img = image::GrayImage::from_fn(64, 64, |x, y| {
///     let d2 = (x as f32 - 32.0).powi(2) + (y as f32 - 32.0).powi(2);
///     image::Luma([(200.0 - 150.0 * (-d2 / 72.0).exp()) as u8])
/// });
/// let f = sift(&img, &SiftParams::default()).unwrap();
/// assert!(f.keypoints.iter().any(|k| (k.x - 32.0).abs() < 1.0 && (k.y - 32.0).abs() < 1.0));
/// assert_eq!(f.keypoints.len(), f.descriptors.len());
/// ```
pub fn sift(image: &GrayImage, params: &SiftParams) -> Result<SiftFeatures, VisionError> {
    extract_quantised(image, params, false)
}

/// [`sift`] with the blurs, the extremum search and the descriptors spread over rayon's
/// thread pool. Gives exactly the same keypoints, in the same order.
pub fn sift_parallel(image: &GrayImage, params: &SiftParams) -> Result<SiftFeatures, VisionError> {
    extract_quantised(image, params, true)
}

fn extract_quantised(
    image: &GrayImage,
    params: &SiftParams,
    parallel: bool,
) -> Result<SiftFeatures, VisionError> {
    let (keypoints, floats) = extract(image, params, parallel)?;
    let descriptors = floats.iter().map(quantise).collect();
    Ok(SiftFeatures {
        keypoints,
        descriptors,
    })
}

/// A refined extremum: octave, layer and sub-pixel position in that octave's pixels.
#[derive(Debug, Clone, Copy)]
struct Extremum {
    octave: usize,
    layer: usize,
    /// Integer pixel the fit converged at.
    c: usize,
    r: usize,
    x: f32,
    y: f32,
    /// Sub-layer offset of the fit.
    xi: f32,
    response: f32,
}

struct ScaleSpace {
    gauss: Vec<Vec<Plane>>,
    dog: Vec<Vec<Plane>>,
}

/// Keypoints with their normalized float descriptors (before quantisation).
pub(crate) fn extract(
    image: &GrayImage,
    params: &SiftParams,
    parallel: bool,
) -> Result<(Vec<Keypoint>, Vec<[f32; DESCRIPTOR_LEN]>), VisionError> {
    params.validate()?;
    let (w, h) = image.dimensions();
    if w == 0 || h == 0 {
        return Err(VisionError::EmptyImage {
            width: w,
            height: h,
        });
    }
    if w < MIN_SIDE || h < MIN_SIDE {
        return Err(VisionError::TooSmall {
            width: w,
            height: h,
            min_width: MIN_SIDE,
            min_height: MIN_SIDE,
        });
    }
    // The largest plane is the doubled image; one octave holds octave_layers + 3 of them.
    let side = if params.upsample { 2 } else { 1 };
    let per_pixel = side * side * (params.octave_layers + 3);
    crate::numeric::checked_len(w, h, per_pixel, 4, "SIFT scale space")?;
    let input = Plane {
        width: w as usize,
        height: h as usize,
        data: image.as_raw().iter().map(|&v| f32::from(v)).collect(),
    };
    let space = build_scale_space(&input, params, parallel);
    let layers = params.octave_layers;
    // Candidates per (octave, layer) in a fixed order so both entry points agree.
    // Row bands of EXTREMA_BAND rows, so that the large first octave splits evenly.
    let jobs: Vec<(usize, usize, usize)> = (0..space.dog.len())
        .flat_map(|o| {
            let bands = space.dog[o][0].height.div_ceil(EXTREMA_BAND);
            (1..=layers).flat_map(move |l| (0..bands).map(move |b| (o, l, b * EXTREMA_BAND)))
        })
        .collect();
    let find = |&(o, l, r0): &(usize, usize, usize)| {
        find_extrema(&space, o, l, r0..r0 + EXTREMA_BAND, params)
    };
    let extrema: Vec<Extremum> = if parallel {
        jobs.par_iter().flat_map_iter(find).collect()
    } else {
        jobs.iter().flat_map(find).collect()
    };
    let describe = |s: &mut Samples, e: &Extremum| describe_extremum(s, &space, e, params);
    let described: Vec<(Keypoint, [f32; DESCRIPTOR_LEN])> = if parallel {
        extrema
            .par_iter()
            .map_init(Samples::default, describe)
            .flatten_iter()
            .collect()
    } else {
        let mut s = Samples::default();
        extrema.iter().flat_map(|e| describe(&mut s, e)).collect()
    };
    let mut described = described;
    if params.max_features > 0 && described.len() > params.max_features {
        // Stable: ties keep detection order.
        described.sort_by(|a, b| b.0.response.total_cmp(&a.0.response));
        described.truncate(params.max_features);
    }
    Ok(described.into_iter().unzip())
}

fn build_scale_space(input: &Plane, params: &SiftParams, parallel: bool) -> ScaleSpace {
    let layers = params.octave_layers;
    let sigma = params.sigma;
    let (base_src, init) = if params.upsample {
        (upsample2_with(input, parallel), 2.0 * params.initial_blur)
    } else {
        (input.clone(), params.initial_blur)
    };
    let sig_diff = (sigma * sigma - init * init).max(0.01).sqrt();
    let mut base = Some(gaussian_blur_with(&base_src, sig_diff, parallel));
    drop(base_src);
    // OpenCV: round(log2(min side)) - 2 octaves above the input resolution.
    let min_side = input.width.min(input.height) as f32;
    let first = i32::from(params.upsample);
    let n_octaves = ((min_side.log2().round() as i32 - 2 + first).max(1)) as usize;
    // Incremental blurs between adjacent layers: sqrt(s_i^2 - s_{i-1}^2).
    let k = 2f32.powf(1.0 / layers as f32);
    let sig: Vec<f32> = (0..layers + 3)
        .map(|i| {
            if i == 0 {
                sigma
            } else {
                let prev = k.powi(i as i32 - 1) * sigma;
                ((prev * k).powi(2) - prev * prev).sqrt()
            }
        })
        .collect();
    let mut gauss: Vec<Vec<Plane>> = Vec::with_capacity(n_octaves);
    for o in 0..n_octaves {
        let first_layer = if o == 0 {
            base.take().expect("octave 0 takes the base")
        } else {
            let prev: &Plane = &gauss[o - 1][layers];
            if prev.width < 2 * BORDER + 4 || prev.height < 2 * BORDER + 4 {
                break;
            }
            subsample2(prev)
        };
        let mut oct = Vec::with_capacity(layers + 3);
        oct.push(first_layer);
        for s in &sig[1..] {
            let next = gaussian_blur_with(oct.last().expect("layer 0 pushed"), *s, parallel);
            oct.push(next);
        }
        gauss.push(oct);
    }
    let dog = gauss
        .iter_mut()
        .map(|oct| octave_dog(oct, layers, parallel))
        .collect();
    ScaleSpace { gauss, dog }
}

/// The difference-of-Gaussian layers `D_i = G_{i+1} - G_i` of one octave. Only the Gaussian
/// layers `1..=layers` are read later (by the descriptors), so `D_0` is written over `G_0`
/// and the last two over `G_{layers+1}` and `G_{layers+2}` (left empty): three fewer
/// full-size planes to allocate and fault in. The same values as fresh differences.
fn octave_dog(oct: &mut [Plane], layers: usize, parallel: bool) -> Vec<Plane> {
    let n = oct.len();
    let take = |p: &mut Plane| std::mem::replace(p, Plane::new(0, 0));
    // D_0 = G_1 - G_0 into G_0.
    let mut d0 = take(&mut oct[0]);
    sub_into(&mut d0, &oct[1], true, parallel);
    // D_{n-2} = G_{n-1} - G_{n-2} into G_{n-1}, then D_{n-3} = G_{n-2} - G_{n-3} into G_{n-2}
    // (in that order: G_{n-2} is read by both).
    let mut last = take(&mut oct[n - 1]);
    sub_into(&mut last, &oct[n - 2], false, parallel);
    let mut second_last = take(&mut oct[n - 2]);
    sub_into(&mut second_last, &oct[n - 3], false, parallel);
    let middle = |i: usize| difference(&oct[i + 1], &oct[i]);
    let mut dogs = Vec::with_capacity(n - 1);
    dogs.push(d0);
    if parallel {
        dogs.par_extend((1..layers).into_par_iter().map(middle));
    } else {
        dogs.extend((1..layers).map(middle));
    }
    dogs.push(second_last);
    dogs.push(last);
    dogs
}

/// `dst = other - dst` when `reversed`, else `dst = dst - other`, pixelwise.
fn sub_into(dst: &mut Plane, other: &Plane, reversed: bool, parallel: bool) {
    let op = |(d, o): (&mut [f32], &[f32])| {
        for (d, &o) in d.iter_mut().zip(o) {
            *d = if reversed { o - *d } else { *d - o };
        }
    };
    const CHUNK: usize = 1 << 15;
    if parallel {
        dst.data
            .par_chunks_mut(CHUNK)
            .zip(other.data.par_chunks(CHUNK))
            .for_each(op);
    } else {
        dst.data
            .chunks_mut(CHUNK)
            .zip(other.data.chunks(CHUNK))
            .for_each(op);
    }
}

/// Extrema of DoG layer `layer` of octave `o` whose row is in `band` (and inside the border).
fn find_extrema(
    space: &ScaleSpace,
    o: usize,
    layer: usize,
    band: std::ops::Range<usize>,
    params: &SiftParams,
) -> Vec<Extremum> {
    let dogs = &space.dog[o];
    let (prev, cur, next) = (&dogs[layer - 1], &dogs[layer], &dogs[layer + 1]);
    let (w, h) = (cur.width, cur.height);
    let mut out = Vec::new();
    if w <= 2 * BORDER || h <= 2 * BORDER {
        return out;
    }
    let threshold = (0.5 * params.contrast_threshold / params.octave_layers as f32 * 255.0).floor();
    for r in band.start.max(BORDER)..band.end.min(h - BORDER) {
        let rows = [
            (prev.row(r - 1), prev.row(r), prev.row(r + 1)),
            (cur.row(r - 1), cur.row(r), cur.row(r + 1)),
            (next.row(r - 1), next.row(r), next.row(r + 1)),
        ];
        let crow = rows[1].1;
        // The exact test: above the threshold and >= (<=) all 26 neighbors.
        let mut check = |c: usize| {
            let v = crow[c];
            if v.abs() <= threshold {
                return;
            }
            // Current layer first: most pixels fail against their own neighbors, and
            // checking those before the adjacent scales saves most of the 26 comparisons.
            let (cu, cm, cd) = rows[1];
            let is_ext = if v > 0.0 {
                let ge = |r: &[f32]| v >= r[c - 1] && v >= r[c] && v >= r[c + 1];
                v >= cm[c - 1]
                    && v >= cm[c + 1]
                    && ge(cu)
                    && ge(cd)
                    && [rows[0], rows[2]]
                        .iter()
                        .all(|(a, m, d)| ge(a) && ge(m) && ge(d))
            } else {
                let le = |r: &[f32]| v <= r[c - 1] && v <= r[c] && v <= r[c + 1];
                v <= cm[c - 1]
                    && v <= cm[c + 1]
                    && le(cu)
                    && le(cd)
                    && [rows[0], rows[2]]
                        .iter()
                        .all(|(a, m, d)| le(a) && le(m) && le(d))
            };
            if is_ext && let Some(e) = refine(space, o, layer, c, r, params) {
                out.push(e);
            }
        };
        let mut c = BORDER;
        while c + 16 <= w - BORDER {
            // Branch-free pre-screen of 16 pixels: above the threshold and an extremum
            // against its left and right neighbors (a necessary condition); the exact test
            // runs only on the pixels that pass, in column order.
            let (l, m, rr): (&[f32; 16], &[f32; 16], &[f32; 16]) = (
                crow[c - 1..c + 15].try_into().expect("16"),
                crow[c..c + 16].try_into().expect("16"),
                crow[c + 1..c + 17].try_into().expect("16"),
            );
            let mut mask = 0u32;
            for i in 0..16 {
                let v = m[i];
                let hi = (v > threshold) & (v >= l[i]) & (v >= rr[i]);
                let lo = (v < -threshold) & (v <= l[i]) & (v <= rr[i]);
                mask |= u32::from(hi | lo) << i;
            }
            while mask != 0 {
                check(c + mask.trailing_zeros() as usize);
                mask &= mask - 1;
            }
            c += 16;
        }
        for c in c..w - BORDER {
            check(c);
        }
    }
    out
}

/// Newton refinement, contrast and edge tests (OpenCV `adjustLocalExtrema`).
fn refine(
    space: &ScaleSpace,
    o: usize,
    mut layer: usize,
    mut c: usize,
    mut r: usize,
    params: &SiftParams,
) -> Option<Extremum> {
    let dogs = &space.dog[o];
    let layers = params.octave_layers;
    let img_scale = 1.0 / 255.0;
    let ds = img_scale * 0.5;
    let sds = img_scale;
    let cds = img_scale * 0.25;
    let (w, h) = (dogs[0].width, dogs[0].height);
    let (mut xi, mut xr, mut xc) = (0.0f32, 0.0f32, 0.0f32);
    let mut converged = false;
    for _ in 0..MAX_INTERP_STEPS {
        let (p, m, n) = (&dogs[layer - 1], &dogs[layer], &dogs[layer + 1]);
        let g = [
            (m.at(c + 1, r) - m.at(c - 1, r)) * ds,
            (m.at(c, r + 1) - m.at(c, r - 1)) * ds,
            (n.at(c, r) - p.at(c, r)) * ds,
        ];
        let hess = hessian(p, m, n, c, r, sds, cds);
        let x = solve3(&hess, &g)?;
        (xc, xr, xi) = (-x[0], -x[1], -x[2]);
        if xi.abs() < 0.5 && xr.abs() < 0.5 && xc.abs() < 0.5 {
            converged = true;
            break;
        }
        let big = (i32::MAX / 3) as f32;
        if xi.abs() > big || xr.abs() > big || xc.abs() > big {
            return None;
        }
        let nc = c as i64 + xc.round() as i64;
        let nr = r as i64 + xr.round() as i64;
        let nl = layer as i64 + xi.round() as i64;
        if nl < 1
            || nl > layers as i64
            || nc < BORDER as i64
            || nc >= (w - BORDER) as i64
            || nr < BORDER as i64
            || nr >= (h - BORDER) as i64
        {
            return None;
        }
        (c, r, layer) = (nc as usize, nr as usize, nl as usize);
    }
    if !converged {
        return None;
    }
    let (p, m, n) = (&dogs[layer - 1], &dogs[layer], &dogs[layer + 1]);
    let g = [
        (m.at(c + 1, r) - m.at(c - 1, r)) * ds,
        (m.at(c, r + 1) - m.at(c, r - 1)) * ds,
        (n.at(c, r) - p.at(c, r)) * ds,
    ];
    let t = g[0] * xc + g[1] * xr + g[2] * xi;
    let contr = m.at(c, r) * img_scale + t * 0.5;
    if contr.abs() * (layers as f32) < params.contrast_threshold {
        return None;
    }
    let hess = hessian(p, m, n, c, r, sds, cds);
    let (dxx, dyy, dxy) = (hess[0][0], hess[1][1], hess[0][1]);
    let tr = dxx + dyy;
    let det = dxx * dyy - dxy * dxy;
    let e = params.edge_threshold;
    if det <= 0.0 || tr * tr * e >= (e + 1.0) * (e + 1.0) * det {
        return None;
    }
    Some(Extremum {
        octave: o,
        layer,
        c,
        r,
        x: c as f32 + xc,
        y: r as f32 + xr,
        xi,
        response: contr.abs(),
    })
}

fn hessian(
    p: &Plane,
    m: &Plane,
    n: &Plane,
    c: usize,
    r: usize,
    sds: f32,
    cds: f32,
) -> [[f32; 3]; 3] {
    let v2 = m.at(c, r) * 2.0;
    let dxx = (m.at(c + 1, r) + m.at(c - 1, r) - v2) * sds;
    let dyy = (m.at(c, r + 1) + m.at(c, r - 1) - v2) * sds;
    let dss = (n.at(c, r) + p.at(c, r) - v2) * sds;
    let dxy =
        (m.at(c + 1, r + 1) - m.at(c - 1, r + 1) - m.at(c + 1, r - 1) + m.at(c - 1, r - 1)) * cds;
    let dxs = (n.at(c + 1, r) - n.at(c - 1, r) - p.at(c + 1, r) + p.at(c - 1, r)) * cds;
    let dys = (n.at(c, r + 1) - n.at(c, r - 1) - p.at(c, r + 1) + p.at(c, r - 1)) * cds;
    [[dxx, dxy, dxs], [dxy, dyy, dys], [dxs, dys, dss]]
}

/// Solves the 3x3 system by Cramer's rule in f64; `None` when singular.
fn solve3(a: &[[f32; 3]; 3], b: &[f32; 3]) -> Option<[f32; 3]> {
    let m = nalgebra::Matrix3::from_fn(|i, j| f64::from(a[i][j]));
    let v = nalgebra::Vector3::new(f64::from(b[0]), f64::from(b[1]), f64::from(b[2]));
    let x = m.lu().solve(&v)?;
    if x.iter().all(|t| t.is_finite()) {
        Some([x[0] as f32, x[1] as f32, x[2] as f32])
    } else {
        None
    }
}

/// Orientations and descriptors of one refined extremum, mapped to input pixels.
fn describe_extremum(
    s: &mut Samples,
    space: &ScaleSpace,
    e: &Extremum,
    params: &SiftParams,
) -> Vec<(Keypoint, [f32; DESCRIPTOR_LEN])> {
    let img = &space.gauss[e.octave][e.layer];
    let layers = params.octave_layers as f32;
    // Sigma in this octave's pixels.
    let scl_oct = params.sigma * 2f32.powf((e.layer as f32 + e.xi) / layers);
    let radius = (ORI_RADIUS * scl_oct).round() as isize;
    let hist = orientation_histogram(
        s,
        img,
        e.c,
        e.r,
        radius,
        ORI_SIG_FCTR * scl_oct,
        ORI_HIST_BINS,
    );
    let step = 2f32.powi(e.octave as i32);
    let (mut x, mut y, mut scale) = (e.x * step, e.y * step, scl_oct * step);
    if params.upsample {
        // Undo the doubling: input pixel i sits at 2 i + 0.5 in the doubled image.
        x = x * 0.5 - 0.25;
        y = y * 0.5 - 0.25;
        scale *= 0.5;
    }
    let octave = e.octave as i32 - i32::from(params.upsample);
    dominant_orientations(&hist, params.orientation_peak_ratio)
        .into_iter()
        .map(|ori| {
            let desc = float_descriptor_with(s, img, e.x, e.y, ori, scl_oct);
            // Counter-clockwise with y up -> clockwise with y down, in [0, 2 pi).
            let mut angle = (360.0 - ori).to_radians();
            if angle >= std::f32::consts::TAU - 1e-6 {
                angle = 0.0;
            }
            let kp = Keypoint {
                x,
                y,
                scale,
                angle,
                response: e.response,
                octave,
            };
            (kp, desc)
        })
        .collect()
}

#[cfg(test)]
mod tests;
