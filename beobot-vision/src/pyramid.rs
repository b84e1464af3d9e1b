//! Dyadic Gaussian pyramids (Burt & Adelson; Itti, Koch & Niebur 1998, as used by the
//! saliency and gist front end of dissertation 5.2.1 and 3.2.1.1).
//!
//! Level 0 is the input; level `k + 1` is level `k` low-passed with a separable kernel and
//! subsampled by 2 in each direction (`floor(w / 2) x floor(h / 2)`), output pixel `(x, y)`
//! sitting on input pixel `(2x, 2y)`. The default kernel is the 5-tap binomial
//! `[1 4 6 4 1] / 16` that INVT's `Gaussian5` pyramid (and hence Beobot's `BeobotBrainMT`)
//! uses (Itti, Koch & Niebur 1998). Filtering and subsampling happen in one pass: only the kept rows
//! and columns are computed.
//!
//! Borders: taps falling outside the image are dropped and the remaining weights renormalized
//! to sum 1 (INVT's "clean" border convention), so a constant image stays exactly constant at
//! every level.
//!
//! Besides the pyramid itself this module holds the few map operations every front-end module
//! shares: [`separable_filter`] (same-size blur), [`resize_bilinear`] and conversions from
//! 8-bit images.

use image::{GrayImage, ImageBuffer, Luma};

use crate::VisionError;

mod decimate;
mod separable;

pub use separable::separable_filter;

/// Most pixels [`resize_bilinear`] (and [`crate::imageops::downsample_rgb`]) create beyond
/// the input's own count: 2^28, 1 GiB of f32.
pub const MAX_UPSAMPLED_PIXELS: usize = crate::numeric::MAX_UPSAMPLED_PIXELS;
pub(crate) use decimate::blur_decimate_unchecked;
#[cfg(feature = "saliency")]
pub(crate) use decimate::{blur_decimate_band, blur_decimate_parallel, blur_decimate_pooled};
#[cfg(feature = "saliency")]
pub(crate) use separable::separable_filter_rows_raw;
pub(crate) use separable::{separable_cols, separable_filter_raw, separable_rows};

/// A single-channel `f32` image: the map type used throughout the front end.
pub type FloatImage = ImageBuffer<Luma<f32>, Vec<f32>>;

/// Parameters of [`gaussian_pyramid`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct PyramidParams {
    /// Separable low-pass kernel (odd length, non-negative sum). Default: 5-tap binomial
    /// `[1 4 6 4 1] / 16` (INVT `Gaussian5`; Burt & Adelson 1983). Need not be normalized: it is
    /// divided by its sum.
    pub kernel: Vec<f32>,
    /// Number of levels including level 0. Default 9 (scales 0..8, Itti et al. 1998). The
    /// Beobot front end at 160x120 uses 7 ([`PyramidParams::beobot`]).
    pub levels: usize,
}

impl Default for PyramidParams {
    fn default() -> Self {
        Self {
            kernel: binomial5().to_vec(),
            levels: 9,
        }
    }
}

impl PyramidParams {
    /// The 5-tap binomial kernel with `levels` levels.
    #[must_use]
    pub fn binomial5(levels: usize) -> Self {
        Self {
            kernel: binomial5().to_vec(),
            levels,
        }
    }

    /// The 9-tap binomial kernel `[1 8 28 56 70 56 28 8 1] / 256` (INVT `Gaussian9`).
    #[must_use]
    pub fn binomial9(levels: usize) -> Self {
        Self {
            kernel: [1.0, 8.0, 28.0, 56.0, 70.0, 56.0, 28.0, 8.0, 1.0]
                .iter()
                .map(|v| v / 256.0)
                .collect(),
            levels,
        }
    }

    /// Beobot's localisation front end: 5-tap binomial, 7 levels (center levels 0..2 plus
    /// deltas up to 4, BeobotBrainMT `maxdepth`; Itti, Koch & Niebur 1998).
    #[must_use]
    pub fn beobot() -> Self {
        Self::binomial5(7)
    }

    /// Same kernel, another level count.
    #[must_use]
    pub fn with_levels(mut self, levels: usize) -> Self {
        self.levels = levels;
        self
    }
}

/// The 5-tap binomial kernel `[1 4 6 4 1] / 16`.
#[must_use]
pub fn binomial5() -> [f32; 5] {
    [1.0 / 16.0, 4.0 / 16.0, 6.0 / 16.0, 4.0 / 16.0, 1.0 / 16.0]
}

/// A dyadic pyramid: `levels[0]` is the input, each next level half the size.
#[derive(Debug, Clone, PartialEq)]
pub struct Pyramid {
    /// The levels, finest first.
    pub levels: Vec<FloatImage>,
}

impl Pyramid {
    /// Level `k` (0 = input resolution). Panics if `k >= self.len()`.
    #[must_use]
    pub fn level(&self, k: usize) -> &FloatImage {
        &self.levels[k]
    }

    /// Number of levels.
    #[must_use]
    pub fn len(&self) -> usize {
        self.levels.len()
    }

    /// True when there are no levels (never for a pyramid built by [`gaussian_pyramid`]).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.levels.is_empty()
    }
}

/// Smallest (width, height) an image needs for a pyramid of `levels` levels: `2^(levels-1)`.
#[must_use]
pub fn min_size_for_levels(levels: usize) -> u32 {
    1u32 << levels.saturating_sub(1).min(31)
}

/// Checks a kernel and returns it normalized to sum 1.
pub(crate) fn normalized_kernel(kernel: &[f32]) -> Result<Vec<f32>, VisionError> {
    if kernel.is_empty() || kernel.len().is_multiple_of(2) {
        return Err(VisionError::InvalidParameter {
            name: "kernel",
            reason: format!("length must be odd and non-zero, got {}", kernel.len()),
        });
    }
    if kernel.iter().any(|v| !v.is_finite()) {
        return Err(VisionError::NonFinite);
    }
    let sum: f32 = kernel.iter().sum();
    if sum <= 0.0 || kernel.iter().any(|&v| v < 0.0) {
        return Err(VisionError::InvalidParameter {
            name: "kernel",
            reason: "taps must be non-negative with a positive sum".into(),
        });
    }
    Ok(kernel.iter().map(|v| v / sum).collect())
}

pub(crate) fn check_image(img: &FloatImage) -> Result<(), VisionError> {
    let (w, h) = img.dimensions();
    if w == 0 || h == 0 {
        return Err(VisionError::EmptyImage {
            width: w,
            height: h,
        });
    }
    if img.as_raw().iter().any(|v| !v.is_finite()) {
        return Err(VisionError::NonFinite);
    }
    Ok(())
}

/// Builds a dyadic Gaussian pyramid.
///
/// # Errors
/// [`VisionError::EmptyImage`] for a 0-size image, [`VisionError::TooSmall`] when a side is
/// below [`min_size_for_levels`], [`VisionError::NonFinite`] for NaN/inf pixels,
/// [`VisionError::InvalidParameter`] for `levels == 0` or a bad kernel.
///
/// # Example
/// ```
/// use beobot_vision::pyramid::{gaussian_pyramid, FloatImage, PyramidParams};
/// let img = FloatImage::from_pixel(8, 4, image::Luma([3.0]));
/// let pyr = gaussian_pyramid(&img, &PyramidParams::binomial5(3)).unwrap();
/// assert_eq!(pyr.level(2).dimensions(), (2, 1));
/// assert!((pyr.level(2).get_pixel(1, 0)[0] - 3.0).abs() < 1e-6);
/// ```
pub fn gaussian_pyramid(img: &FloatImage, params: &PyramidParams) -> Result<Pyramid, VisionError> {
    if params.levels == 0 {
        return Err(VisionError::InvalidParameter {
            name: "levels",
            reason: "need at least one level".into(),
        });
    }
    let kernel = normalized_kernel(&params.kernel)?;
    check_image(img)?;
    let (w, h) = img.dimensions();
    let min = min_size_for_levels(params.levels);
    if params.levels > 32 || w < min || h < min {
        return Err(VisionError::TooSmall {
            width: w,
            height: h,
            min_width: min,
            min_height: min,
        });
    }
    let mut levels = Vec::with_capacity(params.levels);
    levels.push(img.clone());
    for _ in 1..params.levels {
        let next = blur_decimate_unchecked(levels.last().expect("non-empty"), &kernel);
        levels.push(next);
    }
    Ok(Pyramid { levels })
}

/// One pyramid step: low-pass with `kernel` (normalized internally) and keep every second
/// row and column. The output is `floor(w/2) x floor(h/2)`.
///
/// # Errors
/// As [`gaussian_pyramid`]; [`VisionError::TooSmall`] when a side is below 2.
pub fn blur_decimate(img: &FloatImage, kernel: &[f32]) -> Result<FloatImage, VisionError> {
    let kernel = normalized_kernel(kernel)?;
    check_image(img)?;
    let (w, h) = img.dimensions();
    if w < 2 || h < 2 {
        return Err(VisionError::TooSmall {
            width: w,
            height: h,
            min_width: 2,
            min_height: 2,
        });
    }
    Ok(blur_decimate_unchecked(img, &kernel))
}

/// Weights for output position `c` of a line of `n` samples with a normalized kernel of
/// radius `r`: returns (first source index, weight renormalization).
#[inline]
fn border_norm(kernel: &[f32], c: usize, n: usize) -> (usize, usize, f32) {
    let r = kernel.len() / 2;
    let lo = c.saturating_sub(r);
    let hi = (c + r).min(n - 1);
    let mut s = 0.0;
    for i in lo..=hi {
        s += kernel[i + r - c];
    }
    (lo, hi, 1.0 / s)
}

/// One output position of a same-size filter near a border, as [`border_norm`] gives it:
/// the in-range taps `kernel[k0..k0 + len]` over samples `lo..lo + len`, scaled by `norm`.
/// Computed once per line length instead of once per row.
#[derive(Debug, Clone, Copy)]
struct BorderTap {
    /// Output position.
    at: usize,
    lo: usize,
    k0: usize,
    len: usize,
    norm: f32,
}

impl BorderTap {
    fn new(kernel: &[f32], c: usize, n: usize) -> Self {
        let (lo, hi, norm) = border_norm(kernel, c, n);
        Self {
            at: c,
            lo,
            k0: lo + kernel.len() / 2 - c,
            len: hi - lo + 1,
            norm,
        }
    }

    /// The border rule's sum, in tap order (the same rounding as summing `kernel[sx + r -
    /// c] * line[sx]` for `sx` in `lo..=hi`).
    #[inline]
    fn apply(&self, kernel: &[f32], line: &[f32]) -> f32 {
        let mut s = 0.0;
        for (k, v) in kernel[self.k0..self.k0 + self.len]
            .iter()
            .zip(&line[self.lo..self.lo + self.len])
        {
            s += k * v;
        }
        s * self.norm
    }
}

/// The border positions of a same-size filter of `kernel` over lines of length `n`: the `r`
/// at each end, or every position when `n <= 2r`.
fn border_taps(kernel: &[f32], n: usize) -> Vec<BorderTap> {
    let r = kernel.len() / 2;
    if n > 2 * r {
        (0..r)
            .chain(n - r..n)
            .map(|c| BorderTap::new(kernel, c, n))
            .collect()
    } else {
        (0..n).map(|c| BorderTap::new(kernel, c, n)).collect()
    }
}

/// Bilinear resize with pixel-center alignment (`src = (x + 0.5) * sw / dw - 0.5`, clamped):
/// used to bring surround levels to the center size and maps to the conspicuity or input
/// size.
///
/// # Errors
/// [`VisionError::EmptyImage`] if the input or the target size is empty;
/// [`VisionError::TooLarge`] when the target has more pixels than both the input and 2^28
/// (an upscale that large is a hostile size, not a resolution).
///
/// # Example
/// ```
/// use beobot_vision::pyramid::{resize_bilinear, FloatImage};
/// let img = FloatImage::from_raw(2, 1, vec![0.0, 4.0]).unwrap();
/// let up = resize_bilinear(&img, 4, 1).unwrap();
/// assert_eq!(up.into_raw(), vec![0.0, 1.0, 3.0, 4.0]);
/// ```
pub fn resize_bilinear(
    img: &FloatImage,
    width: u32,
    height: u32,
) -> Result<FloatImage, VisionError> {
    let (w, h) = img.dimensions();
    if w == 0 || h == 0 || width == 0 || height == 0 {
        return Err(VisionError::EmptyImage {
            width: if w == 0 || h == 0 { w } else { width },
            height: if w == 0 || h == 0 { h } else { height },
        });
    }
    crate::numeric::check_target(w, h, width, height)?;
    let n = crate::numeric::checked_len(width, height, 1, 4, "resized image")?;
    let mut out = vec![0.0f32; n];
    resize_bilinear_raw(
        img.as_raw(),
        w as usize,
        h as usize,
        width as usize,
        height as usize,
        &mut out,
    );
    Ok(FloatImage::from_raw(width, height, out).expect("buffer size matches"))
}

pub(crate) fn axis_taps(n_src: usize, n_dst: usize) -> Vec<(usize, usize, f32)> {
    let scale = n_src as f32 / n_dst as f32;
    (0..n_dst)
        .map(|d| {
            let s = ((d as f32 + 0.5) * scale - 0.5).clamp(0.0, (n_src - 1) as f32);
            let i0 = s.floor() as usize;
            let i1 = (i0 + 1).min(n_src - 1);
            (i0, i1, s - i0 as f32)
        })
        .collect()
}

pub(crate) fn resize_bilinear_raw(
    src: &[f32],
    w: usize,
    h: usize,
    dw: usize,
    dh: usize,
    out: &mut [f32],
) {
    if w == dw && h == dh {
        out.copy_from_slice(src);
        return;
    }
    let xt = axis_taps(w, dw);
    let yt = axis_taps(h, dh);
    match paired_taps(&xt, w, dw) {
        Some((2, fx)) => shrink_paired::<2>(src, w, &yt, fx, dw, out),
        Some((4, fx)) => shrink_paired::<4>(src, w, &yt, fx, dw, out),
        _ => resize_taps(src, w, &xt, &yt, out),
    }
}

/// The general bilinear resize: each output row's vertical blend over the whole row, then
/// the horizontal blend of each output column.
fn resize_taps(
    src: &[f32],
    w: usize,
    xt: &[(usize, usize, f32)],
    yt: &[(usize, usize, f32)],
    out: &mut [f32],
) {
    let dw = xt.len();
    let mut row = vec![0.0f32; w];
    for (dy, &(y0, y1, fy)) in yt.iter().enumerate() {
        let r0 = &src[y0 * w..(y0 + 1) * w];
        let r1 = &src[y1 * w..(y1 + 1) * w];
        for ((o, &a), &b) in row.iter_mut().zip(r0).zip(r1) {
            *o = a + fy * (b - a);
        }
        let orow = &mut out[dy * dw..(dy + 1) * dw];
        for (o, &(x0, x1, fx)) in orow.iter_mut().zip(xt) {
            *o = row[x0] + fx * (row[x1] - row[x0]);
        }
    }
}

/// `Some((f, fx))` when `w = f dw` and every output column blends the two middle samples
/// of its block of `f` with the same weight `fx` (an even shrink: `fx = 0.5`).
fn paired_taps(xt: &[(usize, usize, f32)], w: usize, dw: usize) -> Option<(usize, f32)> {
    let f = w / dw.max(1);
    let fx = xt.first()?.2;
    let paired = f >= 2
        && f.is_multiple_of(2)
        && w == f * dw
        && xt
            .iter()
            .enumerate()
            .all(|(d, &(x0, x1, t))| x0 == f * d + f / 2 - 1 && x1 == x0 + 1 && t == fx);
    paired.then_some((f, fx))
}

/// [`resize_bilinear_raw`] for [`paired_taps`]' shrink by `F`: each output blends only the
/// two samples it reads of each of its two rows, with the general path's arithmetic (the
/// vertical blend of both columns, then the horizontal one), so bit for bit its result.
fn shrink_paired<const F: usize>(
    src: &[f32],
    w: usize,
    yt: &[(usize, usize, f32)],
    fx: f32,
    dw: usize,
    out: &mut [f32],
) {
    let i = F / 2 - 1;
    for (orow, &(y0, y1, fy)) in out.chunks_exact_mut(dw).zip(yt) {
        let r0 = &src[y0 * w..(y0 + 1) * w];
        let r1 = &src[y1 * w..(y1 + 1) * w];
        for ((o, c0), c1) in orow
            .iter_mut()
            .zip(r0.chunks_exact(F))
            .zip(r1.chunks_exact(F))
        {
            let a = c0[i] + fy * (c1[i] - c0[i]);
            let b = c0[i + 1] + fy * (c1[i + 1] - c0[i + 1]);
            *o = a + fx * (b - a);
        }
    }
}

/// Converts an 8-bit grey image to `f32` in `[0, 255]`.
#[must_use]
pub fn gray_to_float(img: &GrayImage) -> FloatImage {
    let data = img.as_raw().iter().map(|&v| f32::from(v)).collect();
    FloatImage::from_raw(img.width(), img.height(), data).expect("buffer size matches")
}

/// Converts an `f32` map to 8 bits, mapping `[0, max]` linearly to `[0, 255]` (all-zero maps
/// stay black). Negative and non-finite values become 0.
#[must_use]
pub fn float_to_gray_scaled(img: &FloatImage) -> GrayImage {
    let max = img
        .as_raw()
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .fold(0.0f32, f32::max);
    let s = if max > 0.0 { 255.0 / max } else { 0.0 };
    let data = img
        .as_raw()
        .iter()
        .map(|&v| {
            if v.is_finite() {
                (v * s).clamp(0.0, 255.0).round() as u8
            } else {
                0
            }
        })
        .collect();
    GrayImage::from_raw(img.width(), img.height(), data).expect("buffer size matches")
}

#[cfg(test)]
mod tests {
    #[test]
    fn an_even_shrink_equals_the_general_resize_bitwise() {
        // Shrinks by 2 and 4 (the center-surround maps to the map level) take the paired
        // path; the others (odd factor, uneven sides, enlargement) the general one.
        for ((w, h), (dw, dh)) in [
            ((160, 120), (40, 30)),
            ((80, 60), (40, 30)),
            ((8, 2), (4, 1)),
            ((40, 30), (20, 29)),
            ((30, 9), (10, 3)),
            ((41, 30), (20, 15)),
            ((10, 6), (20, 12)),
        ] {
            let src: Vec<f32> = (0..w * h)
                .map(|i| ((i * 131) % 997) as f32 * 0.731 - 300.0)
                .collect();
            let (mut a, mut b) = (vec![0.0; dw * dh], vec![0.0; dw * dh]);
            resize_bilinear_raw(&src, w, h, dw, dh, &mut a);
            resize_taps(&src, w, &axis_taps(w, dw), &axis_taps(h, dh), &mut b);
            let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&a), bits(&b), "{w}x{h} -> {dw}x{dh}");
        }
        let paired = |w, dw| paired_taps(&axis_taps(w, dw), w, dw).map(|p| p.0);
        assert_eq!(
            (paired(160, 40), paired(80, 40), paired(30, 10)),
            (Some(4), Some(2), None)
        );
    }

    #[test]
    fn thin_levels_stop_at_one_pixel() {
        let k = normalized_kernel(&binomial5()).unwrap();
        // 5x1: along x the 5-tap blur renormalized at the borders, every second sample;
        // along y the single row stays (its kernel renormalizes to the identity).
        let row = FloatImage::from_raw(5, 1, vec![0.0, 0.0, 16.0, 0.0, 0.0]).unwrap();
        let d = blur_decimate_unchecked(&row, &k);
        assert_eq!(d.dimensions(), (2, 1));
        // x = 0: taps 6, 4, 1 over samples 0..3 -> 16 * 1 / 11; x = 2: 16 * 6 / 16.
        assert!((d.get_pixel(0, 0)[0] - 16.0 / 11.0).abs() < 1e-5, "{d:?}");
        assert!((d.get_pixel(1, 0)[0] - 6.0).abs() < 1e-5, "{d:?}");
        let one = FloatImage::from_raw(1, 1, vec![3.0]).unwrap();
        assert_eq!(blur_decimate_unchecked(&one, &k), one);
        let col = FloatImage::from_raw(1, 3, vec![1.0, 1.0, 1.0]).unwrap();
        assert_eq!(blur_decimate_unchecked(&col, &k).dimensions(), (1, 1));
    }

    use super::*;

    #[test]
    fn binomial_pyramid_of_an_impulse() {
        // 8x8 zero image with 16 at (4, 4): level 1 (4x4) pixel (2, 2) sits on (4, 4) and gets
        // 16 * (6/16) * (6/16) = 2.25; (1, 2) sits on (2, 4): 16 * (1/16) * (6/16) = 0.375.
        let mut img = FloatImage::new(8, 8);
        img.put_pixel(4, 4, Luma([16.0]));
        let pyr = gaussian_pyramid(&img, &PyramidParams::binomial5(2)).unwrap();
        let l1 = pyr.level(1);
        assert_eq!(l1.dimensions(), (4, 4));
        assert!((l1.get_pixel(2, 2)[0] - 2.25).abs() < 1e-6);
        assert!((l1.get_pixel(1, 2)[0] - 0.375).abs() < 1e-6);
        assert!((l1.get_pixel(0, 0)[0]).abs() < 1e-6);
    }

    #[test]
    fn border_renormalizes() {
        // Row [a b c d], kernel [1 4 6 4 1]/16 at x = 0 keeps taps 6,4,1 -> (6a + 4b + c)/11.
        let img =
            FloatImage::from_raw(4, 2, vec![11.0, 0.0, 0.0, 0.0, 11.0, 0.0, 0.0, 0.0]).unwrap();
        let l1 = blur_decimate(&img, &binomial5()).unwrap();
        assert_eq!(l1.dimensions(), (2, 1));
        assert!((l1.get_pixel(0, 0)[0] - 6.0).abs() < 1e-5);
        // x = 2 keeps taps 1,4,6,4 of [a b c d] = (a*1 + ...)/15 -> 11/15.
        assert!((l1.get_pixel(1, 0)[0] - 11.0 / 15.0).abs() < 1e-5);
    }

    #[test]
    fn level_sizes_and_errors() {
        let img = FloatImage::new(160, 120);
        let pyr = gaussian_pyramid(&img, &PyramidParams::beobot()).unwrap();
        let sizes: Vec<_> = pyr.levels.iter().map(|l| l.dimensions()).collect();
        assert_eq!(
            sizes,
            vec![
                (160, 120),
                (80, 60),
                (40, 30),
                (20, 15),
                (10, 7),
                (5, 3),
                (2, 1)
            ]
        );
        let tiny = FloatImage::new(32, 63);
        assert!(matches!(
            gaussian_pyramid(&tiny, &PyramidParams::beobot()),
            Err(VisionError::TooSmall { .. })
        ));
        let mut nan = FloatImage::new(4, 4);
        nan.put_pixel(1, 1, Luma([f32::NAN]));
        assert_eq!(
            gaussian_pyramid(&nan, &PyramidParams::binomial5(2)),
            Err(VisionError::NonFinite)
        );
        assert!(matches!(
            gaussian_pyramid(&FloatImage::new(0, 0), &PyramidParams::default()),
            Err(VisionError::EmptyImage { .. })
        ));
        assert!(blur_decimate(&img, &[1.0, 1.0]).is_err());
    }

    #[test]
    fn separable_filter_hand_values() {
        // [0 0 4 0 0] with [1 2 1]/4 -> [0 1 2 1 0] along x; one row so y is identity.
        let img = FloatImage::from_raw(5, 1, vec![0.0, 0.0, 4.0, 0.0, 0.0]).unwrap();
        let out = separable_filter(&img, &[1.0, 2.0, 1.0]).unwrap();
        assert_eq!(out.into_raw(), vec![0.0, 1.0, 2.0, 1.0, 0.0]);
    }

    #[test]
    fn resize_identity_and_down() {
        let img = FloatImage::from_raw(4, 1, vec![0.0, 2.0, 4.0, 6.0]).unwrap();
        assert_eq!(resize_bilinear(&img, 4, 1).unwrap(), img);
        // Down by 2: centers at 0.5 and 2.5 -> 1 and 5.
        assert_eq!(
            resize_bilinear(&img, 2, 1).unwrap().into_raw(),
            vec![1.0, 5.0]
        );
    }
}

#[cfg(test)]
mod proptests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn pyramid_never_panics(w in 0u32..40, h in 0u32..40, levels in 0usize..8, v in -10f32..10.0) {
            let img = FloatImage::from_pixel(w, h, Luma([v]));
            match gaussian_pyramid(&img, &PyramidParams::binomial5(levels)) {
                Ok(p) => {
                    prop_assert_eq!(p.len(), levels);
                    // Constant in, constant out (renormalized borders).
                    for l in &p.levels {
                        for px in l.as_raw() { prop_assert!((px - v).abs() < 1e-4); }
                    }
                }
                Err(e) => { let ok = matches!(e, VisionError::TooSmall{..} | VisionError::EmptyImage{..} | VisionError::InvalidParameter{..}); prop_assert!(ok); }
            }
        }

        #[test]
        fn resize_stays_in_range(w in 1u32..20, h in 1u32..20, dw in 1u32..30, dh in 1u32..30, seed in any::<u64>()) {
            let data: Vec<f32> = (0..w * h).map(|i| ((i as u64).wrapping_mul(seed | 1) % 97) as f32).collect();
            let img = FloatImage::from_raw(w, h, data.clone()).unwrap();
            let out = resize_bilinear(&img, dw, dh).unwrap();
            let (lo, hi) = data.iter().fold((f32::MAX, f32::MIN), |a, &v| (a.0.min(v), a.1.max(v)));
            for &v in out.as_raw() { prop_assert!(v >= lo - 1e-3 && v <= hi + 1e-3); }
        }
    }
}
