//! Separable Gaussian blur, bilinear 2x upsampling and 2x subsampling of f32 planes for the
//! SIFT scale space. Borders reflect without repeating the edge pixel (OpenCV's
//! `BORDER_REFLECT_101`), so results follow `cv::GaussianBlur` closely.

use rayon::prelude::*;

/// A single-channel f32 image stored row-major.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Plane {
    pub(crate) width: usize,
    pub(crate) height: usize,
    pub(crate) data: Vec<f32>,
}

impl Plane {
    pub(crate) fn new(width: usize, height: usize) -> Self {
        Self {
            width,
            height,
            data: vec![0.0; width * height],
        }
    }

    #[inline]
    pub(crate) fn at(&self, x: usize, y: usize) -> f32 {
        self.data[y * self.width + x]
    }

    #[inline]
    pub(crate) fn row(&self, y: usize) -> &[f32] {
        &self.data[y * self.width..(y + 1) * self.width]
    }
}

/// Reflect-101 index: -1 -> 1, n -> n - 2. Works for offsets up to any size by folding.
#[inline]
fn reflect101(i: isize, n: usize) -> usize {
    if n == 1 {
        return 0;
    }
    let n = n as isize;
    let period = 2 * (n - 1);
    let mut m = i.rem_euclid(period);
    if m >= n {
        m = period - m;
    }
    m as usize
}

/// Normalised Gaussian kernel with OpenCV's size rule for f32 images: radius = round(4 sigma).
pub(crate) fn gaussian_kernel(sigma: f32) -> Vec<f32> {
    let radius = ((sigma * 4.0).round() as usize).max(1);
    let s2 = 2.0 * f64::from(sigma) * f64::from(sigma);
    let mut k: Vec<f64> = (0..=2 * radius)
        .map(|i| {
            let d = i as f64 - radius as f64;
            (-d * d / s2).exp()
        })
        .collect();
    let sum: f64 = k.iter().sum();
    k.iter_mut().for_each(|v| *v /= sum);
    k.into_iter().map(|v| v as f32).collect()
}

/// Lanes of the register-blocked convolution loops (four SSE registers of accumulators).
const LANES: usize = 16;

/// `out[x] = k[r] * rows[r][x] + sum_{t=1..=r} k[r + t] * (rows[r - t][x] + rows[r + t][x])`
/// for a symmetric kernel of `2 r + 1` taps: folding the mirrored taps halves the multiplies.
/// Sixteen outputs are held in registers at a time (one store per output instead of a
/// read-modify-write pass over the row per tap); the f32 lanes vectorise on baseline SSE2.
#[inline]
fn symmetric_rows(kernel: &[f32], rows: &[&[f32]], out: &mut [f32]) {
    let r = kernel.len() / 2;
    let n = out.len();
    let blocks = n / LANES * LANES;
    let (centre, side) = (kernel[r], &kernel[r + 1..]);
    let (below, above) = (&rows[..r], &rows[r + 1..]);
    let mid = rows[r];
    for (x, o) in (0..blocks)
        .step_by(LANES)
        .zip(out[..blocks].chunks_exact_mut(LANES))
    {
        let m: &[f32; LANES] = mid[x..x + LANES].try_into().expect("LANES long");
        let mut acc: [f32; LANES] = std::array::from_fn(|i| centre * m[i]);
        // below[r - t] and above[t - 1] are the rows t taps before and after the centre.
        for ((&kt, lo), hi) in side.iter().zip(below.iter().rev()).zip(above) {
            let lo: &[f32; LANES] = lo[x..x + LANES].try_into().expect("LANES long");
            let hi: &[f32; LANES] = hi[x..x + LANES].try_into().expect("LANES long");
            for i in 0..LANES {
                acc[i] += kt * (lo[i] + hi[i]);
            }
        }
        o.copy_from_slice(&acc);
    }
    for (x, o) in out.iter_mut().enumerate().skip(blocks) {
        let mut a = centre * mid[x];
        for ((&kt, lo), hi) in side.iter().zip(below.iter().rev()).zip(above) {
            a += kt * (lo[x] + hi[x]);
        }
        *o = a;
    }
}

/// Horizontal pass of one row: `padded` holds the row with `radius` reflected pixels each side.
#[inline]
fn convolve_row(padded: &[f32], kernel: &[f32], out: &mut [f32]) {
    let w = out.len();
    let rows: Vec<&[f32]> = (0..kernel.len()).map(|j| &padded[j..j + w]).collect();
    symmetric_rows(kernel, &rows, out);
}

fn pad_row(row: &[f32], radius: usize, padded: &mut Vec<f32>) {
    let w = row.len();
    padded.clear();
    for i in 0..radius {
        padded.push(row[reflect101(i as isize - radius as isize, w)]);
    }
    padded.extend_from_slice(row);
    for i in 0..radius {
        padded.push(row[reflect101((w + i) as isize, w)]);
    }
}

/// Blurs `src` with a Gaussian of standard deviation `sigma` (pixels), separably.
/// `parallel` splits the rows over rayon's pool.
pub(crate) fn gaussian_blur(src: &Plane, sigma: f32, parallel: bool) -> Plane {
    let kernel = gaussian_kernel(sigma);
    let radius = kernel.len() / 2;
    let (w, h) = (src.width, src.height);
    let mut tmp = Plane::new(w, h);
    // Horizontal pass.
    let hpass = |(y, out): (usize, &mut [f32]), padded: &mut Vec<f32>| {
        pad_row(src.row(y), radius, padded);
        convolve_row(padded, &kernel, out);
    };
    if parallel {
        tmp.data
            .par_chunks_mut(w)
            .enumerate()
            .for_each_init(Vec::new, |p, a| hpass(a, p));
    } else {
        let mut padded = Vec::new();
        tmp.data
            .chunks_mut(w)
            .enumerate()
            .for_each(|a| hpass(a, &mut padded));
    }
    // Vertical pass: each output row is a weighted sum of whole input rows.
    let mut out = Plane::new(w, h);
    let vpass = |(y, orow): (usize, &mut [f32])| {
        let rows: Vec<&[f32]> = (0..kernel.len())
            .map(|j| tmp.row(reflect101(y as isize + j as isize - radius as isize, h)))
            .collect();
        symmetric_rows(&kernel, &rows, orow);
    };
    if parallel {
        out.data.par_chunks_mut(w).enumerate().for_each(vpass);
    } else {
        out.data.chunks_mut(w).enumerate().for_each(vpass);
    }
    out
}

/// Bilinear 2x upsampling with OpenCV's pixel-centre convention: output pixel `x` samples the
/// input at `(x + 0.5) / 2 - 0.5`, so input pixel `i` sits at output `2 i + 0.5`.
pub(crate) fn upsample2(src: &Plane) -> Plane {
    let (w, h) = (src.width, src.height);
    let mut out = Plane::new(2 * w, 2 * h);
    let coord = |x: usize, n: usize| -> (usize, usize, f32) {
        let f = (x as f32 + 0.5) * 0.5 - 0.5;
        let f = f.max(0.0);
        let i0 = (f.floor() as usize).min(n - 1);
        let i1 = (i0 + 1).min(n - 1);
        (i0, i1, f - i0 as f32)
    };
    let xs: Vec<(usize, usize, f32)> = (0..2 * w).map(|x| coord(x, w)).collect();
    for y in 0..2 * h {
        let (y0, y1, fy) = coord(y, h);
        let (r0, r1) = (src.row(y0), src.row(y1));
        let orow = &mut out.data[y * 2 * w..(y + 1) * 2 * w];
        for (o, &(x0, x1, fx)) in orow.iter_mut().zip(&xs) {
            let top = r0[x0] + (r0[x1] - r0[x0]) * fx;
            let bot = r1[x0] + (r1[x1] - r1[x0]) * fx;
            *o = top + (bot - top) * fy;
        }
    }
    out
}

/// Takes every second pixel (nearest-neighbour 2x subsampling, as OpenCV's SIFT does).
pub(crate) fn subsample2(src: &Plane) -> Plane {
    let (w, h) = (src.width.div_ceil(2), src.height.div_ceil(2));
    let mut out = Plane::new(w, h);
    for y in 0..h {
        let srow = src.row(2 * y);
        for x in 0..w {
            out.data[y * w + x] = srow[2 * x];
        }
    }
    out
}

/// `a - b` pixelwise.
pub(crate) fn difference(a: &Plane, b: &Plane) -> Plane {
    Plane {
        width: a.width,
        height: a.height,
        data: a.data.iter().zip(&b.data).map(|(x, y)| x - y).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reflect101_folds_like_opencv() {
        assert_eq!(reflect101(-1, 5), 1);
        assert_eq!(reflect101(-2, 5), 2);
        assert_eq!(reflect101(5, 5), 3);
        assert_eq!(reflect101(6, 5), 2);
        assert_eq!(reflect101(-9, 5), 1);
        assert_eq!(reflect101(3, 1), 0);
    }

    #[test]
    fn kernel_is_normalised_and_sized_by_four_sigma() {
        let k = gaussian_kernel(1.6);
        assert_eq!(k.len(), 2 * 6 + 1);
        assert!((k.iter().sum::<f32>() - 1.0).abs() < 1e-6);
        assert!(k[6] > k[5] && (k[5] - k[7]).abs() < 1e-9);
    }

    #[test]
    fn blur_keeps_constant_and_impulse_sums() {
        let mut p = Plane::new(9, 7);
        p.data.fill(3.0);
        let b = gaussian_blur(&p, 1.2, false);
        assert!(b.data.iter().all(|v| (v - 3.0).abs() < 1e-5));
        let mut q = Plane::new(31, 31);
        q.data[15 * 31 + 15] = 1.0;
        let s = gaussian_blur(&q, 2.0, false);
        let sp = gaussian_blur(&q, 2.0, true);
        assert_eq!(s, sp);
        assert!((s.data.iter().sum::<f32>() - 1.0).abs() < 1e-5);
        // Separable: the centre is the product of the 1-D centre taps.
        let k = gaussian_kernel(2.0);
        assert!((s.at(15, 15) - k[8] * k[8]).abs() < 1e-7);
    }

    #[test]
    fn upsample_and_subsample_sizes_and_values() {
        let p = Plane {
            width: 2,
            height: 1,
            data: vec![0.0, 4.0],
        };
        let u = upsample2(&p);
        assert_eq!((u.width, u.height), (4, 2));
        // Samples at -0.25 (clamped 0), 0.25, 0.75, 1.25 (clamped to the last pixel).
        assert_eq!(u.row(0), &[0.0, 1.0, 3.0, 4.0]);
        let s = subsample2(&u);
        assert_eq!((s.width, s.height), (2, 1));
        assert_eq!(s.row(0), &[0.0, 3.0]);
    }
}
