//! The map normalization operator N(.) of the saliency model, in both forms: the
//! local-maxima rule of Itti, Koch & Niebur 1998 (INVT `maxNormalizeStd`) and the iterative
//! difference-of-Gaussians of Itti & Koch 2001 (INVT `maxNormalizeFancy`). Beobot's front end
//! uses the local-maxima form (INVT `BeobotBrainMT`: `VCXNORM_MAXNORM`).

use crate::VisionError;
use crate::pyramid::{FloatImage, check_image, separable_filter_raw, separable_filter_rows_raw};

/// Which N(.) to apply.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Normalization {
    /// Itti 1998: multiply by `(M - mean of local maxima)^2`.
    LocalMax,
    /// Itti & Koch 2001: `iterations` rounds of DoG self-excitation and inhibition.
    Iterative {
        /// Number of iterations (the toolkit's real-time front ends: 1; Itti & Koch 2001 and
        /// SaliencyToolbox: 3), at most [`MAX_ITERATIONS`].
        iterations: usize,
    },
    /// No normalization (plain sum), for comparisons.
    None,
}

impl Default for Normalization {
    /// The local-maxima form, which Beobot's front end ran (INVT `VCXNORM_MAXNORM` in
    /// `BeobotBrainMT`); it also predicts fixations better than one iteration of the
    /// iterative form (see [`crate::saliency::SaliencyParams::iterative`]).
    fn default() -> Self {
        Self::LocalMax
    }
}

/// Most iterations of [`Normalization::Iterative`] accepted: each is two blurs of the map,
/// and the map has converged to its peaks long before (SaliencyToolbox uses 3).
pub const MAX_ITERATIONS: usize = 1000;

/// Largest accepted `rescale_to` of [`normalize`]: the local-max rule multiplies by up to
/// `M²`, so `M³` must stay finite in f32 with room to spare.
pub const MAX_RESCALE: f32 = 1e6;

/// Upper end of the range feature maps are rescaled to before N(.): `[0, 10]`
/// (INVT MAXNORMMIN..MAXNORMMAX).
pub const MAXNORM_MAX: f32 = 10.0;

/// Maps whose value range is at most this are treated as flat (all zero) before rescaling:
/// far below one grey level for maps on the 0-255 pixel scale the front end uses.
pub const FLAT_RANGE: f32 = 1e-2;

/// Applies N(.) to a map. `rescale_to`: `Some(M)` rescales the (clamped) map to `[0, M]`
/// first (feature maps, `M = 10`); `None` keeps its values (combined maps, INVT range
/// `[0, 0]`).
///
/// # Errors
/// [`VisionError::EmptyImage`], [`VisionError::NonFinite`],
/// [`VisionError::InvalidParameter`] for a `rescale_to` outside (0, [`MAX_RESCALE`]] or more than
/// [`MAX_ITERATIONS`] iterations.
///
/// # Example
/// ```
/// use beobot_vision::normalize::{normalize, Normalization};
/// use beobot_vision::pyramid::FloatImage;
/// // One peak: rescaled to 10 and multiplied by 10^2.
/// let mut m = FloatImage::new(5, 5);
/// m.put_pixel(2, 2, image::Luma([3.0]));
/// let n = normalize(&m, Normalization::LocalMax, Some(10.0)).unwrap();
/// assert_eq!(n.get_pixel(2, 2)[0], 1000.0);
/// ```
pub fn normalize(
    map: &FloatImage,
    kind: Normalization,
    rescale_to: Option<f32>,
) -> Result<FloatImage, VisionError> {
    check_image(map)?;
    if let Some(m) = rescale_to
        && !(m.is_finite() && m > 0.0 && m <= MAX_RESCALE)
    {
        return Err(VisionError::InvalidParameter {
            name: "rescale_to",
            reason: format!("must be finite and in (0, {MAX_RESCALE}], got {m}"),
        });
    }
    if let Normalization::Iterative { iterations } = kind {
        crate::numeric::count_in("iterations", iterations, 0, MAX_ITERATIONS)?;
    }
    let mut data = map.as_raw().clone();
    normalize_raw(
        &mut data,
        map.width() as usize,
        map.height() as usize,
        kind,
        rescale_to,
    );
    Ok(FloatImage::from_raw(map.width(), map.height(), data).expect("size"))
}

/// In-place N(.) on a validated raw map.
pub(crate) fn normalize_raw(
    data: &mut [f32],
    w: usize,
    h: usize,
    kind: Normalization,
    rescale_to: Option<f32>,
) {
    normalize_raw_with(data, w, h, kind, rescale_to, None);
}

/// [`normalize_raw`] reusing the iterative form's kernels when they fit the map size.
pub(crate) fn normalize_raw_with(
    data: &mut [f32],
    w: usize,
    h: usize,
    kind: Normalization,
    rescale_to: Option<f32>,
    kernels: Option<&IterativeKernels>,
) {
    for v in data.iter_mut() {
        *v = v.max(0.0);
    }
    let mut range = None;
    if let Some(m) = rescale_to {
        let (lo, hi) = min_max(data);
        // Differences at rounding level (a flat input through the pyramid and Gabor filters)
        // count as flat, or the rescale would blow float noise up to full range.
        if hi - lo > FLAT_RANGE {
            let s = m / (hi - lo);
            data.iter_mut().for_each(|v| *v = (*v - lo) * s);
            // Rounding is monotonic, so the rescaled extremes are those of the extremes.
            range = Some((0.0, (hi - lo) * s));
        } else {
            // A flat map carries no information.
            data.fill(0.0);
            return;
        }
    }
    match kind {
        Normalization::None => {}
        Normalization::LocalMax => local_max(data, w, h, rescale_to, range),
        Normalization::Iterative { iterations } => match kernels {
            Some(k) if (k.w, k.h) == (w, h) => iterative_with(data, iterations, k),
            _ => iterative(data, w, h, iterations),
        },
    }
}

fn min_max(data: &[f32]) -> (f32, f32) {
    // Eight independent lanes so the reduction vectorises; min and max are exact, so the
    // result does not depend on the order.
    let mut lo = [f32::INFINITY; 8];
    let mut hi = [f32::NEG_INFINITY; 8];
    let chunks = data.chunks_exact(8);
    let tail = chunks.remainder();
    for c in chunks {
        for i in 0..8 {
            lo[i] = lo[i].min(c[i]);
            hi[i] = hi[i].max(c[i]);
        }
    }
    let init = (
        lo.iter().copied().fold(f32::INFINITY, f32::min),
        hi.iter().copied().fold(f32::NEG_INFINITY, f32::max),
    );
    tail.iter().fold(init, |(a, b), &v| (a.min(v), b.max(v)))
}

fn local_max(
    data: &mut [f32],
    w: usize,
    h: usize,
    rescale_to: Option<f32>,
    range: Option<(f32, f32)>,
) {
    let (lo, hi) = range.unwrap_or_else(|| min_max(data));
    let m = rescale_to.unwrap_or(hi);
    if hi <= 0.0 || w < 3 || h < 3 {
        return;
    }
    let thresh = lo + (hi - lo) / 10.0;
    // Every summand is an `f32` in `[thresh, hi]` with `hi < 10.001 thresh` (`lo >= 0`), so
    // all are whole multiples of the spacing `q` of `f32` at `thresh`, each below `2^28 q`:
    // below 2^25 of them the `f64` sum is exact in any order, and eight lanes give the
    // sequential loop's sum bit for bit.
    let lanes = w * h < 1 << 25;
    let (mut n, mut sum) = (0usize, 0.0f64);
    let (mut ln, mut lsum) = ([0usize; 8], [0.0f64; 8]);
    for y in 1..h - 1 {
        // Row slices aligned on x: no bounds checks in the scan.
        let (up, mid, down) = (
            &data[(y - 1) * w + 1..y * w - 1],
            &data[y * w..(y + 1) * w],
            &data[(y + 1) * w + 1..(y + 2) * w - 1],
        );
        let (c, left, right) = (&mid[1..w - 1], &mid[..w - 2], &mid[2..]);
        // Non-short-circuit `&`: no data-dependent branches in the scan.
        let peak = |v: f32, l: f32, r: f32, u: f32, d: f32| {
            (v >= thresh) & (v >= l) & (v >= r) & (v >= u) & (v >= d)
        };
        let mut start = 0;
        if lanes {
            let it = c
                .chunks_exact(8)
                .zip(left.chunks_exact(8))
                .zip(right.chunks_exact(8))
                .zip(up.chunks_exact(8).zip(down.chunks_exact(8)));
            for (((cv, lv), rv), (uv, dv)) in it {
                for i in 0..8 {
                    let is_max = peak(cv[i], lv[i], rv[i], uv[i], dv[i]);
                    ln[i] += usize::from(is_max);
                    lsum[i] += if is_max { f64::from(cv[i]) } else { 0.0 };
                }
            }
            start = c.len() / 8 * 8;
        }
        for i in start..c.len() {
            let is_max = peak(c[i], left[i], right[i], up[i], down[i]);
            n += usize::from(is_max);
            sum += if is_max { f64::from(c[i]) } else { 0.0 };
        }
    }
    n += ln.iter().sum::<usize>();
    sum += lsum.iter().sum::<f64>();
    let f = match n {
        0 => return,
        1 => m * m,
        _ => {
            let d = m - (sum / n as f64) as f32;
            d * d
        }
    };
    data.iter_mut().for_each(|v| *v *= f);
}

/// 1-D Gaussian (sum 1) with half-width `min(ceil(3 sigma), limit)`.
fn gaussian_1d(sigma: f32, limit: usize) -> Vec<f32> {
    let half = ((3.0 * sigma).ceil() as usize).min(limit);
    let s2 = 2.0 * sigma * sigma;
    let k: Vec<f32> = (-(half as i32)..=half as i32)
        .map(|i| (-((i * i) as f32) / s2).exp())
        .collect();
    let s: f32 = k.iter().sum();
    k.into_iter().map(|v| v / s).collect()
}

/// Largest kernel half-width blurred exactly; wider Gaussians use three box passes
/// (Wells 1986), which keeps N(.) linear in the map size on 4000x4000 inputs.
const EXACT_HALF_LIMIT: usize = 16;

/// [`gaussian_blur_raw`] of a non-negative map that is zero outside the rows `rows` (a
/// region's mask): the same result, without filtering the zero rows when the kernel is
/// exact (the box passes blur everything).
pub(crate) fn gaussian_blur_rows_raw(
    src: &[f32],
    (w, h): (usize, usize),
    sigma: f32,
    limit: usize,
    rows: std::ops::Range<usize>,
    out: &mut [f32],
) {
    let half = ((3.0 * sigma).ceil() as usize).min(limit);
    if half <= EXACT_HALF_LIMIT {
        separable_filter_rows_raw(src, (w, h), &gaussian_1d(sigma, limit), rows, out);
    } else {
        gaussian_blur_raw(src, w, h, sigma, limit, out);
    }
}

/// Same-size Gaussian blur (weights renormalized at borders), `sigma` in pixels, kernel
/// half-width capped at `limit`.
pub(crate) fn gaussian_blur_raw(
    src: &[f32],
    w: usize,
    h: usize,
    sigma: f32,
    limit: usize,
    out: &mut [f32],
) {
    let half = ((3.0 * sigma).ceil() as usize).min(limit);
    if half <= EXACT_HALF_LIMIT {
        separable_filter_raw(src, w, h, &gaussian_1d(sigma, limit), out);
        return;
    }
    // Three boxes of radius r have variance 3 * ((2r+1)^2 - 1) / 12 = sigma^2.
    let r = (((4.0 * sigma * sigma + 1.0).sqrt() - 1.0) / 2.0)
        .round()
        .max(1.0) as usize;
    let r = r.min(limit.max(1));
    out.copy_from_slice(src);
    let mut tmp = vec![0.0f32; w.max(h)];
    for _ in 0..3 {
        for y in 0..h {
            box_line(&mut out[y * w..(y + 1) * w], 1, r, &mut tmp);
        }
        let mut col = vec![0.0f32; h];
        for x in 0..w {
            for y in 0..h {
                col[y] = out[y * w + x];
            }
            box_line(&mut col, 1, r, &mut tmp);
            for y in 0..h {
                out[y * w + x] = col[y];
            }
        }
    }
}

/// Banded weights of a 1-D "clean" filter of length `n` (taps outside dropped, the rest
/// renormalized, as [`separable_filter_raw`]): the weight of input `j` in output `i` is at
/// `j * (2r + 1) + (i + r - j)` for `|i - j| <= r`.
pub(crate) struct CleanBand {
    r: usize,
    n: usize,
    band: Vec<f32>,
}

impl CleanBand {
    fn new(k: &[f32], n: usize) -> Self {
        let r = k.len() / 2;
        let width = 2 * r + 1;
        let mut band = vec![0.0f32; n * width];
        for i in 0..n {
            let (lo, hi) = (i.saturating_sub(r), (i + r).min(n - 1));
            let norm: f32 = (lo..=hi).map(|j| k[j + r - i]).sum();
            for j in lo..=hi {
                band[j * width + (i + r - j)] = k[j + r - i] / norm;
            }
        }
        Self { r, n, band }
    }

    #[inline]
    fn weight(&self, input: usize, output: usize) -> f32 {
        self.band[input * (2 * self.r + 1) + (output + self.r - input)]
    }
}

/// One banded pass along y: output row `y` is `sum_sy w(sy -> y) src_row(sy)`, whole-row
/// multiply-adds that vectorise.
fn banded_rows_pass(src: &[f32], w: usize, b: &CleanBand, out: &mut [f32]) {
    let (h, r) = (b.n, b.r);
    for y in 0..h {
        let (lo, hi) = (y.saturating_sub(r), (y + r).min(h - 1));
        let orow = &mut out[y * w..(y + 1) * w];
        orow.fill(0.0);
        for sy in lo..=hi {
            let c = b.weight(sy, y);
            for (o, &v) in orow.iter_mut().zip(&src[sy * w..(sy + 1) * w]) {
                *o += c * v;
            }
        }
    }
}

fn transpose(src: &[f32], w: usize, h: usize, out: &mut [f32]) {
    for (y, row) in src.chunks_exact(w).enumerate().take(h) {
        for (x, &v) in row.iter().enumerate() {
            out[x * h + y] = v;
        }
    }
}

/// [`separable_filter_raw`] for wide kernels on small maps: both passes as banded sums of
/// whole rows (the x pass on the transposed map), where the tap-major line filter spends
/// most of a 40-px row in its renormalized border taps. `tmp` holds `2 w h` values, `out`
/// `w h`.
fn banded_blur(src: &[f32], bx: &CleanBand, by: &CleanBand, tmp: &mut [f32], out: &mut [f32]) {
    let (w, h) = (bx.n, by.n);
    let (a, b) = tmp.split_at_mut(w * h);
    banded_rows_pass(src, w, by, a);
    transpose(a, w, h, b);
    banded_rows_pass(b, h, bx, a);
    transpose(a, h, w, out);
}

/// Largest map side blurred with [`banded_blur`].
const BANDED_MAX_SIDE: usize = 512;

/// Everything the iterative N(.) needs for one map size, built once and shared by all the
/// maps of that size in a frame.
pub(crate) struct IterativeKernels {
    w: usize,
    h: usize,
    limit: usize,
    s_ex: f32,
    s_inh: f32,
    a_ex: f32,
    a_inh: f32,
    /// Banded weights (x, y) of the excitatory and inhibitory blurs, when they are exact
    /// Gaussians on a small map.
    ex: Option<(CleanBand, CleanBand)>,
    inh: Option<(CleanBand, CleanBand)>,
}

impl IterativeKernels {
    pub(crate) fn new(w: usize, h: usize) -> Self {
        let size = w.max(h) as f32;
        let limit = (w.min(h) / 2).saturating_sub(1);
        let (s_ex, s_inh) = ((SIGMA_EX_FRAC * size).max(1e-3), SIGMA_INH_FRAC * size);
        let bands = |sigma: f32| {
            let half = ((3.0 * sigma).ceil() as usize).min(limit);
            (half <= EXACT_HALF_LIMIT && w.max(h) <= BANDED_MAX_SIDE && w > 0 && h > 0).then(|| {
                let k = gaussian_1d(sigma, limit);
                (CleanBand::new(&k, w), CleanBand::new(&k, h))
            })
        };
        // The toolkit's 1-D kernels are `c / (sigma sqrt(2 pi)) exp(-i^2 / (2 sigma^2))`
        // truncated at the half-width limit and not renormalized, so the 2-D kernel sums are
        // `(c * truncated mass)^2`: on a 40x30 map the inhibitory one is 1.64, not 2.25.
        Self {
            w,
            h,
            limit,
            s_ex,
            s_inh,
            a_ex: (C_EX * truncated_mass(s_ex, limit)).powi(2),
            a_inh: (C_INH * truncated_mass(s_inh, limit)).powi(2),
            ex: bands(s_ex),
            inh: bands(s_inh),
        }
    }

    fn blur(&self, which: bool, src: &[f32], tmp: &mut [f32], out: &mut [f32]) {
        let (bands, sigma) = if which {
            (&self.ex, self.s_ex)
        } else {
            (&self.inh, self.s_inh)
        };
        match bands {
            Some((bx, by)) => banded_blur(src, bx, by, tmp, out),
            None => gaussian_blur_raw(src, self.w, self.h, sigma, self.limit, out),
        }
    }
}

/// Running-mean box filter of radius `r` over a line, averaging only the samples inside.
fn box_line(line: &mut [f32], _stride: usize, r: usize, tmp: &mut [f32]) {
    let n = line.len();
    let tmp = &mut tmp[..n];
    let mut acc = 0.0f64;
    let mut lo = 0usize;
    let mut hi = 0usize; // window is [lo, hi)
    for (i, t) in tmp.iter_mut().enumerate() {
        let want_hi = (i + r + 1).min(n);
        while hi < want_hi {
            acc += f64::from(line[hi]);
            hi += 1;
        }
        let want_lo = i.saturating_sub(r);
        while lo < want_lo {
            acc -= f64::from(line[lo]);
            lo += 1;
        }
        *t = (acc / (hi - lo) as f64) as f32;
    }
    line.copy_from_slice(tmp);
}

/// Itti & Koch 2001 constants (sigmas as fractions of the larger map side).
const SIGMA_EX_FRAC: f32 = 0.02;
const SIGMA_INH_FRAC: f32 = 0.25;
const C_EX: f32 = 0.5;
const C_INH: f32 = 1.5;
const C_INH_GLOBAL: f32 = 2.0;

/// Mass of the unit-area Gaussian of `sigma` sampled at integers within
/// `min(ceil(3 sigma), limit)` of the center.
fn truncated_mass(sigma: f32, limit: usize) -> f32 {
    let half = ((3.0 * sigma).ceil() as usize).min(limit) as i32;
    let c = 1.0 / (sigma * (2.0 * std::f32::consts::PI).sqrt());
    (-half..=half)
        .map(|i| c * (-((i * i) as f32) / (2.0 * sigma * sigma)).exp())
        .sum::<f32>()
        .min(1.0)
}

fn iterative(data: &mut [f32], w: usize, h: usize, iterations: usize) {
    iterative_with(data, iterations, &IterativeKernels::new(w, h));
}

/// The iterative N(.) with kernels built once for the map size.
pub(crate) fn iterative_with(data: &mut [f32], iterations: usize, k: &IterativeKernels) {
    let n = k.w * k.h;
    let (mut ex, mut inh, mut tmp) = (vec![0.0f32; n], vec![0.0f32; n], vec![0.0f32; 2 * n]);
    for _ in 0..iterations {
        let (_, max) = min_max(data);
        if max <= 0.0 {
            return;
        }
        k.blur(true, data, &mut tmp, &mut ex);
        k.blur(false, data, &mut tmp, &mut inh);
        let glob = 0.01 * C_INH_GLOBAL * max;
        let (a_ex, a_inh) = (k.a_ex, k.a_inh);
        for ((v, e), i) in data.iter_mut().zip(&ex).zip(&inh) {
            *v = (*v + a_ex * e - a_inh * i - glob).max(0.0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Luma;

    fn peaks(w: u32, h: u32, at: &[(u32, u32, f32)]) -> FloatImage {
        let mut m = FloatImage::new(w, h);
        for &(x, y, v) in at {
            m.put_pixel(x, y, Luma([v]));
        }
        m
    }

    /// The local-max N(.) as a plain sequential loop: clamp, rescale, extremes found again,
    /// one `f64` sum over the maxima in scan order.
    fn local_max_reference(data: &mut [f32], w: usize, h: usize, m: f32) {
        data.iter_mut().for_each(|v| *v = v.max(0.0));
        let (lo, hi) = min_max(data);
        if hi - lo <= FLAT_RANGE {
            data.fill(0.0);
            return;
        }
        let s = m / (hi - lo);
        data.iter_mut().for_each(|v| *v = (*v - lo) * s);
        let (lo, hi) = min_max(data);
        if hi <= 0.0 || w < 3 || h < 3 {
            return;
        }
        let thresh = lo + (hi - lo) / 10.0;
        let (mut n, mut sum) = (0usize, 0.0f64);
        for y in 1..h - 1 {
            for x in 1..w - 1 {
                let v = data[y * w + x];
                let nb = [
                    data[y * w + x - 1],
                    data[y * w + x + 1],
                    data[(y - 1) * w + x],
                    data[(y + 1) * w + x],
                ];
                if v >= thresh && nb.iter().all(|&u| v >= u) {
                    n += 1;
                    sum += f64::from(v);
                }
            }
        }
        let f = match n {
            0 => return,
            1 => m * m,
            _ => (m - (sum / n as f64) as f32).powi(2),
        };
        data.iter_mut().for_each(|v| *v *= f);
    }

    #[test]
    fn local_max_equals_the_sequential_loop_bitwise() {
        // Rows shorter and longer than the eight lanes, many maxima and few, values over
        // several binades (the lanes' sums are exact only if every summand is a multiple of
        // the threshold's spacing).
        let mut s = 7u32;
        for (w, h) in [
            (3usize, 3usize),
            (9, 4),
            (10, 7),
            (17, 5),
            (40, 30),
            (160, 120),
        ] {
            for spread in [1.0f32, 1e3, 1e-3] {
                let mut a: Vec<f32> = (0..w * h)
                    .map(|_| {
                        s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                        ((s >> 8) as f32 / (1u32 << 24) as f32 - 0.2) * spread
                    })
                    .collect();
                let mut b = a.clone();
                normalize_raw(&mut a, w, h, Normalization::LocalMax, Some(10.0));
                local_max_reference(&mut b, w, h, 10.0);
                let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&a), bits(&b), "{w}x{h} spread {spread}");
            }
        }
    }

    #[test]
    fn local_max_one_vs_many_peaks() {
        let one = normalize(
            &peaks(7, 7, &[(3, 3, 2.0)]),
            Normalization::LocalMax,
            Some(10.0),
        )
        .unwrap();
        assert_eq!(one.get_pixel(3, 3)[0], 1000.0);
        // Two equal peaks: mean of maxima = 10 = M, factor 0: everything suppressed.
        let two = normalize(
            &peaks(7, 7, &[(1, 1, 2.0), (5, 5, 2.0)]),
            Normalization::LocalMax,
            Some(10.0),
        )
        .unwrap();
        assert!(two.as_raw().iter().all(|&v| v == 0.0));
        // Peaks 4 and 2 -> rescaled 10 and 5, mean 7.5, factor 2.5^2 = 6.25.
        let uneven = normalize(
            &peaks(7, 7, &[(1, 1, 4.0), (5, 5, 2.0)]),
            Normalization::LocalMax,
            Some(10.0),
        )
        .unwrap();
        assert_eq!(uneven.get_pixel(1, 1)[0], 62.5);
        assert_eq!(uneven.get_pixel(5, 5)[0], 31.25);
    }

    #[test]
    fn iterative_uniform_vanishes_peak_survives() {
        // Uniform c: c + 0.25c - 2.25c - 0.02 max < 0 -> 0 everywhere.
        let flat = FloatImage::from_pixel(20, 20, Luma([5.0]));
        let n = normalize(&flat, Normalization::Iterative { iterations: 1 }, None).unwrap();
        assert!(n.as_raw().iter().all(|&v| v == 0.0));
        let five = Normalization::Iterative { iterations: 5 };
        let one = normalize(&peaks(40, 30, &[(20, 15, 1.0)]), five, Some(10.0)).unwrap();
        let many: Vec<_> = (0..8)
            .flat_map(|i| (0..6).map(move |j| (2 + 5 * i, 2 + 5 * j, 1.0)))
            .collect();
        let many = normalize(&peaks(40, 30, &many), five, Some(10.0)).unwrap();
        let mx = |m: &FloatImage| m.as_raw().iter().copied().fold(0.0f32, f32::max);
        // An isolated peak grows, a crowd of equal peaks shrinks.
        assert!(mx(&one) > 10.0, "{}", mx(&one));
        assert!(mx(&many) < 10.0, "{}", mx(&many));
        // Measured 9.26 vs 12.14 with the toolkit's truncated kernels.
        assert!(mx(&many) < 0.8 * mx(&one), "{} vs {}", mx(&many), mx(&one));
    }

    #[test]
    fn truncated_kernel_mass_hand_value() {
        // 40x30 map: sigma_inh = 10, half-width limit 14 (1.4 sigma): mass close to
        // erf(1.45 / sqrt 2) = 0.853, so the inhibitory 2-D sum is (1.5 * 0.853)^2 = 1.64,
        // not 2.25; a wide limit gives the full mass.
        let m = truncated_mass(10.0, 14);
        assert!((m - 0.853).abs() < 0.01, "{m}");
        assert!((truncated_mass(10.0, 100) - 0.997).abs() < 0.01);
    }

    #[test]
    fn banded_blur_equals_the_line_filter() {
        for (w, h, sigma) in [(40usize, 30usize, 10.0f32), (13, 9, 3.0), (64, 48, 0.8)] {
            let src: Vec<f32> = (0..w * h).map(|i| ((i * 37) % 101) as f32).collect();
            let k = gaussian_1d(sigma, (w.min(h) / 2).saturating_sub(1));
            let (mut a, mut b, mut t) = (vec![0.0; w * h], vec![0.0; w * h], vec![0.0; 2 * w * h]);
            banded_blur(
                &src,
                &CleanBand::new(&k, w),
                &CleanBand::new(&k, h),
                &mut t,
                &mut a,
            );
            separable_filter_raw(&src, w, h, &k, &mut b);
            for (x, y) in a.iter().zip(&b) {
                assert!((x - y).abs() < 1e-3, "{x} vs {y}");
            }
        }
    }

    #[test]
    fn box_blur_matches_gaussian_roughly() {
        let w = 101;
        let mut src = vec![0.0f32; w * w];
        src[50 * w + 50] = 1.0;
        let mut a = vec![0.0; w * w];
        let mut b = vec![0.0; w * w];
        gaussian_blur_raw(&src, w, w, 8.0, 49, &mut a); // box path (half 24 > 16)
        separable_filter_raw(&src, w, w, &gaussian_1d(8.0, 49), &mut b);
        let err: f32 = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).sum();
        assert!(err < 0.2, "L1 error {err}");
    }

    #[test]
    fn errors() {
        assert!(normalize(&FloatImage::new(0, 0), Normalization::LocalMax, None).is_err());
        assert!(normalize(&FloatImage::new(2, 2), Normalization::LocalMax, Some(0.0)).is_err());
    }
}
