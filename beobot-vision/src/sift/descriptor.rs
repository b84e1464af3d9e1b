//! SIFT orientation assignment (36-bin histogram, peaks >= 0.8 of the maximum) and the
//! 4x4x8 descriptor with trilinear interpolation, the 0.2 clamp and u8 quantisation
//! (Lowe 2004 sections 5-6; OpenCV `calcOrientationHist` / `calcSIFTDescriptor`).
//!
//! Internally angles follow OpenCV: gradients use `dy = I(y-1) - I(y+1)` (up is positive) and
//! the histogram angle is counter-clockwise on screen. The public keypoint angle is the
//! clockwise-on-screen one (`atan2` of the gradient with y pointing down), in radians.

use super::blur::Plane;
use crate::numeric::round_i32;

/// Descriptor length: 4 x 4 spatial cells x 8 orientation bins.
pub const DESCRIPTOR_LEN: usize = 128;
const D: usize = 4;
const N: usize = 8;
/// Strides of the guarded (D + 2) x (D + 2) x (N + 2) histogram: one cell, one cell row.
const CELL_STRIDE: usize = N + 2;
const ROW_STRIDE: usize = (D + 2) * CELL_STRIDE;
/// Cell width in units of the keypoint sigma (`SIFT_DESCR_SCL_FCTR`).
const DESCR_SCL_FCTR: f32 = 3.0;
/// Clamp of normalized entries (Lowe 2004 section 6.1).
pub(crate) const DESCR_MAG_THR: f32 = 0.2;
/// Scale of the float descriptor before rounding to u8.
const INT_DESCR_FCTR: f32 = 512.0;

/// OpenCV's `fastAtan2` (a 7th-order polynomial, max error about 0.01 degrees): degrees in
/// [0, 360). SIFT spends most of its descriptor time in atan2, and OpenCV's SIFT uses this one.
#[inline]
pub(crate) fn fast_atan2_deg(y: f32, x: f32) -> f32 {
    const K: f32 = 180.0 / std::f32::consts::PI;
    const P1: f32 = 0.999_787_84 * K;
    const P3: f32 = -0.325_808_4 * K;
    const P5: f32 = 0.155_578_65 * K;
    const P7: f32 = -0.044_326_556 * K;
    let (ax, ay) = (x.abs(), y.abs());
    // Selects rather than branches, so loops over gradient arrays vectorise; the same
    // operations on the same values as the two-branch form.
    let ge = ax >= ay;
    let (num, den) = if ge { (ay, ax) } else { (ax, ay) };
    let c = num / (den + f32::EPSILON);
    let c2 = c * c;
    let p = (((P7 * c2 + P5) * c2 + P3) * c2 + P1) * c;
    let a = if ge { p } else { 90.0 - p };
    let a = if x < 0.0 { 180.0 - a } else { a };
    if y < 0.0 { 360.0 - a } else { a }
}

/// Gradient magnitudes times window weights and OpenCV angles (degrees) of gathered samples,
/// in one pass without branches (vectorises: sqrt, div and the atan2 polynomial).
fn magnitudes_and_angles(dx: &[f32], dy: &[f32], weight: &mut [f32], ori: &mut [f32]) {
    for (((&x, &y), w), o) in dx.iter().zip(dy).zip(weight.iter_mut()).zip(ori.iter_mut()) {
        *w *= (x * x + y * y).sqrt();
        *o = fast_atan2_deg(y, x);
    }
}

/// Gradient samples of a window, gathered before the vectorised magnitude/angle pass. The
/// buffers are reused from keypoint to keypoint; only the first `n` entries are live.
#[derive(Debug, Default)]
pub(crate) struct Samples {
    dx: Vec<f32>,
    dy: Vec<f32>,
    /// Window weight, then weight x magnitude.
    weight: Vec<f32>,
    ori: Vec<f32>,
    /// Descriptor row and column bins (unused by the orientation histogram).
    rbin: Vec<f32>,
    cbin: Vec<f32>,
    /// First histogram entry of each descriptor sample's trilinear spread (an integer).
    first: Vec<f32>,
    n: usize,
}

impl Samples {
    /// Empties the set and makes room for `cap` samples.
    fn reset(&mut self, cap: usize) {
        self.n = 0;
        if self.dx.len() < cap {
            for v in [
                &mut self.dx,
                &mut self.dy,
                &mut self.weight,
                &mut self.ori,
                &mut self.rbin,
                &mut self.cbin,
                &mut self.first,
            ] {
                v.resize(cap, 0.0);
            }
        }
    }

    /// Stores the central-difference gradients (OpenCV signs: dy is up) of row `r` at
    /// columns `c0..c0 + n` as `n` new samples, leaving their weights to the caller; returns
    /// the index of the first. Contiguous slices, so the differences vectorise.
    #[inline]
    fn push_row(&mut self, img: &Plane, r: usize, c0: usize, n: usize) -> usize {
        let k = self.n;
        let (up, row, down) = (img.row(r - 1), img.row(r), img.row(r + 1));
        let dx = &mut self.dx[k..k + n];
        for ((d, &a), &b) in dx
            .iter_mut()
            .zip(&row[c0 + 1..c0 + 1 + n])
            .zip(&row[c0 - 1..])
        {
            *d = a - b;
        }
        let dy = &mut self.dy[k..k + n];
        for ((d, &a), &b) in dy.iter_mut().zip(&up[c0..c0 + n]).zip(&down[c0..]) {
            *d = a - b;
        }
        self.n = k + n;
        k
    }

    fn finish(&mut self) {
        let n = self.n;
        magnitudes_and_angles(
            &self.dx[..n],
            &self.dy[..n],
            &mut self.weight[..n],
            &mut self.ori[..n],
        );
    }
}

/// `floor(x)` for `0 <= x < 2^22` without a float-to-int conversion (vectorises on SSE2):
/// adding and removing 2^23 rounds to the nearest integer, which is then corrected down.
#[inline(always)]
fn floor_non_negative(x: f32) -> f32 {
    const MAGIC: f32 = 8_388_608.0;
    let t = (x + MAGIC) - MAGIC;
    if t > x { t - 1.0 } else { t }
}

/// `a.min(b)` for non-NaN values, as a plain select.
#[inline(always)]
fn select_min(a: f32, b: f32) -> f32 {
    if a < b { a } else { b }
}

/// Inclusive range of integer `j` in `[lo, hi]` where `a j + b` may lie in the open interval
/// `(min, max)`, widened by one step each side so that rounding cannot drop a sample; the
/// exact test still runs on every sample in it.
fn linear_range(a: f32, b: f32, min: f32, max: f32, lo: isize, hi: isize) -> (isize, isize) {
    if a.abs() < 1e-6 {
        return (lo, hi);
    }
    let (t0, t1) = ((min - b) / a, (max - b) / a);
    let (t0, t1) = if a > 0.0 { (t0, t1) } else { (t1, t0) };
    let from = (t0.floor() as isize - 1).max(lo);
    let to = (t1.ceil() as isize + 1).min(hi);
    (from, to)
}

/// `exp(k^2 * s)` (s < 0) for k in -radius..=radius: Gaussian window weights factor into rows and
/// columns, so two lookups and a product replace an `exp` per pixel.
fn gaussian_row(radius: isize, s: f32) -> Vec<f32> {
    (-radius..=radius)
        .map(|k| ((k * k) as f32 * s).exp())
        .collect()
}

/// 36-bin orientation histogram around (x, y) with Gaussian weight `sigma` (octave pixels),
/// smoothed with the circular [1 4 6 4 1]/16 filter. Returns the smoothed histogram.
pub(crate) fn orientation_histogram(
    s: &mut Samples,
    img: &Plane,
    x: usize,
    y: usize,
    radius: isize,
    sigma: f32,
    bins: usize,
) -> Vec<f32> {
    let expf_scale = -1.0 / (2.0 * sigma * sigma);
    let g = gaussian_row(radius, expf_scale);
    let mut raw = vec![0.0f32; bins];
    let (w, h) = (img.width as isize, img.height as isize);
    let (x, y) = (x as isize, y as isize);
    // The window clipped to pixels with both neighbors (1..w-1, 1..h-1), row-major as before.
    let (i0, i1) = ((1 - y).max(-radius), (h - 2 - y).min(radius));
    let (j0, j1) = ((1 - x).max(-radius), (w - 2 - x).min(radius));
    if i0 > i1 || j0 > j1 {
        return vec![0.0; bins];
    }
    s.reset(((i1 - i0 + 1) * (j1 - j0 + 1)) as usize);
    let n = (j1 - j0 + 1) as usize;
    let gj = &g[(j0 + radius) as usize..(j1 + radius) as usize + 1];
    for i in i0..=i1 {
        let gi = g[(i + radius) as usize];
        let k = s.push_row(img, (y + i) as usize, (x + j0) as usize, n);
        for (wt, &g) in s.weight[k..k + n].iter_mut().zip(gj) {
            *wt = gi * g;
        }
    }
    s.finish();
    for (&ori, &m) in s.ori[..s.n].iter().zip(&s.weight[..s.n]) {
        let mut bin = round_i32(ori * bins as f32 / 360.0) as isize;
        if bin >= bins as isize {
            bin -= bins as isize;
        }
        if bin < 0 {
            bin += bins as isize;
        }
        raw[bin as usize] += m;
    }
    let n = bins as isize;
    let at = |k: isize| raw[k.rem_euclid(n) as usize];
    (0..n)
        .map(|k| {
            (at(k - 2) + at(k + 2)) * (1.0 / 16.0)
                + (at(k - 1) + at(k + 1)) * (4.0 / 16.0)
                + at(k) * (6.0 / 16.0)
        })
        .collect()
}

/// Dominant orientations (degrees, counter-clockwise on screen, [0, 360)) of a smoothed
/// histogram: every local peak at least `peak_ratio` times the maximum, parabola-refined.
pub(crate) fn dominant_orientations(hist: &[f32], peak_ratio: f32) -> Vec<f32> {
    let n = hist.len();
    let max = hist.iter().copied().fold(0.0f32, f32::max);
    if max <= 0.0 {
        return Vec::new();
    }
    let thr = max * peak_ratio;
    let mut out = Vec::new();
    for j in 0..n {
        let l = if j > 0 { j - 1 } else { n - 1 };
        let r = if j + 1 < n { j + 1 } else { 0 };
        if hist[j] > hist[l] && hist[j] > hist[r] && hist[j] >= thr {
            let denom = hist[l] - 2.0 * hist[j] + hist[r];
            let mut bin = j as f32 + 0.5 * (hist[l] - hist[r]) / denom;
            if bin < 0.0 {
                bin += n as f32;
            } else if bin >= n as f32 {
                bin -= n as f32;
            }
            out.push(bin * 360.0 / n as f32);
        }
    }
    out
}

/// The normalized float descriptor (unit L2 norm after the 0.2 clamp, or all zeros where the
/// patch has no gradient) at (x, y) in octave pixels, orientation `ori_deg` (counter-clockwise
/// on screen) and keypoint sigma `scl` in octave pixels.
#[cfg(test)]
pub(crate) fn float_descriptor(
    img: &Plane,
    x: f32,
    y: f32,
    ori_deg: f32,
    scl: f32,
) -> [f32; DESCRIPTOR_LEN] {
    float_descriptor_with(&mut Samples::default(), img, x, y, ori_deg, scl)
}

/// [`float_descriptor`] gathering its samples in `s` (reused between keypoints).
pub(crate) fn float_descriptor_with(
    s: &mut Samples,
    img: &Plane,
    x: f32,
    y: f32,
    ori_deg: f32,
    scl: f32,
) -> [f32; DESCRIPTOR_LEN] {
    let (cx, cy) = (x.round() as isize, y.round() as isize);
    let (cos_t, sin_t) = (ori_deg.to_radians().cos(), ori_deg.to_radians().sin());
    let bins_per_deg = N as f32 / 360.0;
    let exp_scale = -1.0 / (D as f32 * D as f32 * 0.5);
    let hist_width = DESCR_SCL_FCTR * scl;
    let (w, h) = (img.width as isize, img.height as isize);
    let max_radius = ((w * w + h * h) as f32).sqrt();
    let radius = (hist_width * std::f32::consts::SQRT_2 * (D as f32 + 1.0) * 0.5)
        .round()
        .min(max_radius) as isize;
    let (cos_t, sin_t) = (cos_t / hist_width, sin_t / hist_width);
    // The rotation keeps c_rot^2 + r_rot^2 = (i^2 + j^2) / hist_width^2, so the window weight
    // is separable in (i, j).
    let g = gaussian_row(radius, exp_scale / (hist_width * hist_width));
    // (D + 2) x (D + 2) x (N + 2) with a guard cell on each side for trilinear spill-over.
    let mut hist = [0.0f32; (D + 2) * (D + 2) * (N + 2)];
    let half = D as f32 / 2.0 - 0.5;
    let dmax = D as f32;
    // Gather the samples inside the rotated D x D cell grid. Per row, the columns where the
    // rotated bins can be in (-1, D) are an interval (both bins are linear in j); the exact
    // test below still decides, so the set and order of samples are those of the full scan.
    let (ri0, ri1) = ((1 - cy).max(-radius), (h - 2 - cy).min(radius));
    let (cj0, cj1) = ((1 - cx).max(-radius), (w - 2 - cx).min(radius));
    let side = (2 * radius + 1) as usize;
    s.reset(side * side);
    for i in ri0..=ri1 {
        let r = (cy + i) as usize;
        let fi = i as f32;
        let (a0, a1) = linear_range(sin_t, fi * cos_t + half, -1.0, dmax, cj0, cj1);
        let (b0, b1) = linear_range(cos_t, -fi * sin_t + half, -1.0, dmax, a0, a1);
        if b0 > b1 {
            continue;
        }
        let gi = g[(i + radius) as usize];
        let n = (b1 - b0 + 1) as usize;
        let k = s.push_row(img, r, (cx + b0) as usize, n);
        let gj = &g[(b0 + radius) as usize..(b1 + radius) as usize + 1];
        // Samples outside the grid keep a zero weight (hence magnitude), which the spread
        // below skips: the same contributions as leaving them out, in a loop that vectorises.
        let row = s.weight[k..k + n]
            .iter_mut()
            .zip(&mut s.rbin[k..k + n])
            .zip(&mut s.cbin[k..k + n])
            .zip(gj)
            .zip(b0 as i32..);
        for ((((wt, rb), cb), &gjv), j) in row {
            let c_rot = j as f32 * cos_t - fi * sin_t;
            let r_rot = j as f32 * sin_t + fi * cos_t;
            let rbin = r_rot + half;
            let cbin = c_rot + half;
            let outside = (rbin <= -1.0) | (rbin >= dmax) | (cbin <= -1.0) | (cbin >= dmax);
            *wt = if outside { 0.0 } else { gi * gjv };
            (*rb, *cb) = (rbin, cbin);
        }
    }
    s.finish();
    let live = s.n;
    // Bin floors and fractions of all samples in one branch-free pass (vectorises); the
    // fractions replace the bins in place and `first` is the first histogram entry of each.
    let (df, nf) = (D as f32, N as f32);
    let bins = s.ori[..live]
        .iter_mut()
        .zip(&mut s.rbin[..live])
        .zip(&mut s.cbin[..live])
        .zip(&mut s.first[..live]);
    for (((ori, rbin), cbin), first) in bins {
        let obin = (*ori - ori_deg) * bins_per_deg;
        // Floors of shifted values (rbin, cbin > -1 and obin > -N here), exact in f32.
        // The min matters: for rbin just under D, rbin + 1 rounds up to D + 1 in f32.
        let r0 = select_min(floor_non_negative(*rbin + 1.0) - 1.0, df - 1.0);
        let c0 = select_min(floor_non_negative(*cbin + 1.0) - 1.0, df - 1.0);
        let o0 = floor_non_negative(obin + nf) - nf;
        (*rbin, *cbin, *ori) = (*rbin - r0, *cbin - c0, obin - o0);
        let o0 = if o0 < 0.0 { o0 + nf } else { o0 };
        let o0 = if o0 >= nf { o0 - nf } else { o0 };
        // A small integer, exact in f32.
        *first = ((r0 + 1.0) * (df + 2.0) + c0 + 1.0) * (nf + 2.0) + o0;
    }
    let samples = s.weight[..live]
        .iter()
        .zip(&s.first[..live])
        .zip(&s.rbin[..live])
        .zip(&s.cbin[..live])
        .zip(&s.ori[..live]);
    for ((((&mag, &first), &fr), &fc), &fo) in samples {
        if mag == 0.0 {
            continue;
        }
        // The four cells (r0 + dr, c0 + dc) and two orientation bins o0, o0 + 1 of the
        // trilinear spread, at fixed offsets from the first: one bounds check per sample.
        let first = first as usize;
        let cells = &mut hist[first..first + ROW_STRIDE + CELL_STRIDE + 2];
        for (dr, wr) in [(0, 1.0 - fr), (1, fr)] {
            for (dc, wc) in [(0, 1.0 - fc), (1, fc)] {
                let at = dr * ROW_STRIDE + dc * CELL_STRIDE;
                let v = mag * wr * wc;
                cells[at] += v * (1.0 - fo);
                cells[at + 1] += v * fo;
            }
        }
    }
    let mut dst = [0.0f32; DESCRIPTOR_LEN];
    for i in 0..D {
        for j in 0..D {
            let base = ((i + 1) * (D + 2) + j + 1) * (N + 2);
            // Fold the wrap-around orientation bins back.
            hist[base] += hist[base + N];
            hist[base + 1] += hist[base + N + 1];
            for k in 0..N {
                dst[(i * D + j) * N + k] = hist[base + k];
            }
        }
    }
    normalize_clamp(&mut dst);
    dst
}

/// L2-normalize, clamp entries at 0.2 and renormalize (Lowe 2004 section 6.1). An all-zero
/// vector stays zero.
pub(crate) fn normalize_clamp(v: &mut [f32; DESCRIPTOR_LEN]) {
    let norm = v.iter().map(|x| x * x).sum::<f32>().sqrt();
    if norm <= f32::EPSILON {
        v.fill(0.0);
        return;
    }
    let thr = norm * DESCR_MAG_THR;
    v.iter_mut().for_each(|x| *x = x.min(thr));
    let norm2 = v
        .iter()
        .map(|x| x * x)
        .sum::<f32>()
        .sqrt()
        .max(f32::EPSILON);
    v.iter_mut().for_each(|x| *x /= norm2);
}

/// Rounds a normalized descriptor to bytes (x512, saturating), as OpenCV and the Beobot
/// database store it.
pub(crate) fn quantise(v: &[f32; DESCRIPTOR_LEN]) -> [u8; DESCRIPTOR_LEN] {
    let mut out = [0u8; DESCRIPTOR_LEN];
    for (o, &x) in out.iter_mut().zip(v) {
        // Clamping first gives the same bytes.
        *o = round_i32((x * INT_DESCR_FCTR).clamp(0.0, 255.0)) as u8;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_atan2_is_within_a_hundredth_of_a_degree() {
        for k in 0..3600 {
            let a = (k as f32 * 0.1).to_radians();
            let (y, x) = (a.sin() * 3.0, a.cos() * 3.0);
            let exact = y.atan2(x).to_degrees().rem_euclid(360.0);
            let d = (fast_atan2_deg(y, x) - exact).abs();
            assert!(d.min(360.0 - d) < 0.01, "{k}: {d}");
        }
        assert_eq!(fast_atan2_deg(0.0, 0.0), 0.0);
    }

    #[test]
    fn inline_floor_matches_std() {
        let mut x = 0.0f32;
        while x < 40.0 {
            for v in [x, f32::from_bits(x.to_bits() + 1), (x - 1e-6).max(0.0)] {
                assert_eq!(floor_non_negative(v), v.floor(), "{v}");
            }
            x += 0.125;
        }
    }

    #[test]
    fn single_peak_histogram_gives_one_refined_orientation() {
        let mut h = vec![0.0f32; 36];
        h[10] = 10.0;
        h[9] = 5.0;
        h[11] = 5.0;
        assert_eq!(dominant_orientations(&h, 0.8), vec![100.0]);
        // Asymmetric neighbors shift the parabola vertex toward the larger one:
        // 10 + 0.5 * (8 - 2) / (8 - 20 + 2) = 9.7 bins = 97 degrees.
        h[9] = 8.0;
        h[11] = 2.0;
        let o = dominant_orientations(&h, 0.8);
        assert_eq!(o.len(), 1);
        assert!((o[0] - 97.0).abs() < 1e-4, "{o:?}");
    }

    #[test]
    fn secondary_peak_above_ratio_is_kept() {
        let mut h = vec![0.0f32; 36];
        h[3] = 10.0;
        h[20] = 8.5;
        h[30] = 7.9;
        let o = dominant_orientations(&h, 0.8);
        assert_eq!(o, vec![30.0, 200.0]);
        assert!(dominant_orientations(&[0.0; 36], 0.8).is_empty());
    }

    #[test]
    fn clamp_keeps_unit_norm() {
        let mut v = [0.0f32; DESCRIPTOR_LEN];
        v[0] = 10.0;
        v[1] = 1.0;
        normalize_clamp(&mut v);
        let n: f32 = v.iter().map(|x| x * x).sum::<f32>().sqrt();
        assert!((n - 1.0).abs() < 1e-5);
        // 10 is clamped to 0.2 * sqrt(101) = 2.00998, then both renormalized.
        let c = 0.2 * 101f32.sqrt();
        assert!((v[0] - c / (c * c + 1.0).sqrt()).abs() < 1e-5);
        assert_eq!(
            quantise(&v)[1],
            (512.0 / (c * c + 1.0).sqrt()).round() as u8
        );
    }
}
