//! Separable Gaussian blur, bilinear 2x upsampling and 2x subsampling of f32 planes for the
//! SIFT scale space. Borders reflect without repeating the edge pixel (OpenCV's
//! `BORDER_REFLECT_101`), so results follow `cv::GaussianBlur` closely.

use crate::par::prelude::*;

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

/// Normalized Gaussian kernel with OpenCV's size rule for f32 images: radius = round(4 sigma).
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

/// `k[r] * rows[r][x..x + L] + sum_{t=1..=r} k[r + t] * (rows[r - t][..] + rows[r + t][..])`
/// for a symmetric kernel of `2 r + 1` taps (`below[r - t]`, `above[t - 1]` are the rows `t`
/// taps before and after the center). Folding the mirrored taps halves the multiplies; the
/// `L` sums stay in registers over all taps and the f32 lanes vectorise on baseline SSE2.
#[inline(always)]
fn symmetric_block<const L: usize>(
    x: usize,
    center: f32,
    side: &[f32],
    mid: &[f32],
    below: &[&[f32]],
    above: &[&[f32]],
) -> [f32; L] {
    let m: &[f32; L] = mid[x..x + L].try_into().expect("L long");
    let mut acc: [f32; L] = std::array::from_fn(|i| center * m[i]);
    for ((&kt, lo), hi) in side.iter().zip(below.iter().rev()).zip(above) {
        let lo: &[f32; L] = lo[x..x + L].try_into().expect("L long");
        let hi: &[f32; L] = hi[x..x + L].try_into().expect("L long");
        for i in 0..L {
            acc[i] += kt * (lo[i] + hi[i]);
        }
    }
    acc
}

/// The symmetric convolution of `rows` (the `2 r + 1` source rows of each tap, `n` long) at
/// `0..n`, handed to `emit` block by block in order: 32 outputs at a time (eight SSE
/// registers of sums), then 8, then single pixels.
#[inline]
fn symmetric_rows(kernel: &[f32], rows: &[&[f32]], n: usize, mut emit: impl FnMut(&[f32])) {
    let r = kernel.len() / 2;
    let (center, side) = (kernel[r], &kernel[r + 1..]);
    let (below, above) = (&rows[..r], &rows[r + 1..]);
    let mid = rows[r];
    let mut x = 0;
    while x + 32 <= n {
        emit(&symmetric_block::<32>(x, center, side, mid, below, above));
        x += 32;
    }
    while x + 8 <= n {
        emit(&symmetric_block::<8>(x, center, side, mid, below, above));
        x += 8;
    }
    while x < n {
        emit(&symmetric_block::<1>(x, center, side, mid, below, above));
        x += 1;
    }
}

/// Writes the blocks of [`symmetric_rows`] into `out`.
#[inline]
fn symmetric_rows_into(kernel: &[f32], rows: &[&[f32]], out: &mut [f32]) {
    let mut at = 0;
    symmetric_rows(kernel, rows, out.len(), |b| {
        out[at..at + b.len()].copy_from_slice(b);
        at += b.len();
    });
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

/// Horizontal pass of one row into `out`, via `padded` (scratch).
fn horizontal_row(row: &[f32], kernel: &[f32], padded: &mut Vec<f32>, out: &mut [f32]) {
    let radius = kernel.len() / 2;
    let w = out.len();
    pad_row(row, radius, padded);
    let rows: Vec<&[f32]> = (0..kernel.len()).map(|j| &padded[j..j + w]).collect();
    symmetric_rows_into(kernel, &rows, out);
}

/// Output rows `rows` of the separable blur of `src`, handed to `emit` block by block in
/// order. The horizontal pass streams through a ring of the `2 r + 1` rows the vertical taps
/// need (each computed once per band), so the only full-size memory traffic is reading `src`
/// and writing the output: the 3840x2160 first octave no longer round-trips through a
/// full-size intermediate plane. The same arithmetic, in the same order, as a horizontal
/// pass over the whole plane followed by the vertical one.
fn blur_rows(
    src: &Plane,
    kernel: &[f32],
    rows: std::ops::Range<usize>,
    ring: &mut Vec<f32>,
    padded: &mut Vec<f32>,
    mut emit: impl FnMut(&[f32]),
) {
    let taps = kernel.len();
    let r = taps / 2;
    let (w, h) = (src.width, src.height);
    // Planes no taller than the kernel keep every row (reflection can reach any of them);
    // otherwise each output row reads only rows y - r ..= y + r, reflected once.
    let slots = if h <= taps { h } else { taps };
    ring.resize(slots * w, 0.0);
    let mut next = if slots == h {
        0
    } else {
        rows.start.saturating_sub(r)
    };
    for y in rows {
        let last = if slots == h {
            h - 1
        } else {
            (y + r).min(h - 1)
        };
        while next <= last {
            let slot = next % slots;
            horizontal_row(
                src.row(next),
                kernel,
                padded,
                &mut ring[slot * w..(slot + 1) * w],
            );
            next += 1;
        }
        let tr: Vec<&[f32]> = (0..taps)
            .map(|j| {
                let slot = reflect101(y as isize + j as isize - r as isize, h) % slots;
                &ring[slot * w..(slot + 1) * w]
            })
            .collect();
        symmetric_rows(kernel, &tr, w, &mut emit);
    }
}

/// Output rows per parallel band of [`gaussian_blur_with`]: a few bands per thread, tall
/// enough that recomputing each band's `2 r` halo rows costs little.
fn band_rows(h: usize) -> usize {
    h.div_ceil(4 * crate::par::current_num_threads()).max(64)
}

/// Blurs `src` with a Gaussian of standard deviation `sigma` (pixels), separably (OpenCV's
/// row then column filter, reflect-101 borders). `parallel` splits the rows over rayon's
/// pool in bands.
pub(crate) fn gaussian_blur_with(src: &Plane, sigma: f32, parallel: bool) -> Plane {
    let kernel = gaussian_kernel(sigma);
    let (w, h) = (src.width, src.height);
    let data = if parallel {
        // Zero-filled in parallel (the rows need initialized memory to be split).
        let mut data = Vec::with_capacity(w * h);
        data.par_extend(crate::par::repeat_n(0.0f32, w * h));
        let band = band_rows(h);
        data.par_chunks_mut(band * w).enumerate().for_each_init(
            || (Vec::new(), Vec::new()),
            |(ring, padded), (b, out)| {
                let y0 = b * band;
                let mut at = 0;
                blur_rows(src, &kernel, y0..y0 + out.len() / w, ring, padded, |blk| {
                    out[at..at + blk.len()].copy_from_slice(blk);
                    at += blk.len();
                });
            },
        );
        data
    } else {
        let mut data = Vec::with_capacity(w * h);
        let (mut ring, mut padded) = (Vec::new(), Vec::new());
        blur_rows(src, &kernel, 0..h, &mut ring, &mut padded, |blk| {
            data.extend_from_slice(blk);
        });
        data
    };
    Plane {
        width: w,
        height: h,
        data,
    }
}

/// [`gaussian_blur_with`] under its test name.
#[cfg(test)]
pub(crate) fn gaussian_blur(src: &Plane, sigma: f32, parallel: bool) -> Plane {
    gaussian_blur_with(src, sigma, parallel)
}

/// Bilinear 2x upsampling with OpenCV's pixel-center convention: output pixel `x` samples the
/// input at `(x + 0.5) / 2 - 0.5`, so input pixel `i` sits at output `2 i + 0.5`.
#[cfg(test)]
pub(crate) fn upsample2(src: &Plane) -> Plane {
    upsample2_with(src, false)
}

/// [`upsample2`], rows spread over rayon's pool when `parallel`. Each input row is
/// interpolated horizontally once; output rows are then blends of two of those (the same
/// operations as interpolating each output pixel from its four neighbors).
pub(crate) fn upsample2_with(src: &Plane, parallel: bool) -> Plane {
    let (w, h) = (src.width, src.height);
    let coord = |x: usize, n: usize| -> (usize, usize, f32) {
        let f = (x as f32 + 0.5) * 0.5 - 0.5;
        let f = f.max(0.0);
        let i0 = (f.floor() as usize).min(n - 1);
        let i1 = (i0 + 1).min(n - 1);
        (i0, i1, f - i0 as f32)
    };
    let xs: Vec<(usize, usize, f32)> = (0..2 * w).map(|x| coord(x, w)).collect();
    let hrow = |y: usize, out: &mut [f32]| {
        let r = src.row(y);
        for (o, &(x0, x1, fx)) in out.iter_mut().zip(&xs) {
            *o = r[x0] + (r[x1] - r[x0]) * fx;
        }
    };
    let vrow = |y: usize, hp: &[f32], out: &mut [f32]| {
        let (y0, y1, fy) = coord(y, h);
        let (top, bot) = (
            &hp[y0 * 2 * w..(y0 + 1) * 2 * w],
            &hp[y1 * 2 * w..(y1 + 1) * 2 * w],
        );
        for ((o, &t), &b) in out.iter_mut().zip(top).zip(bot) {
            *o = t + (b - t) * fy;
        }
    };
    let mut hp = vec![0.0f32; 2 * w * h];
    let mut out = Plane::new(2 * w, 2 * h);
    if parallel {
        hp.par_chunks_mut(2 * w)
            .enumerate()
            .for_each(|(y, o)| hrow(y, o));
        out.data
            .par_chunks_mut(2 * w)
            .enumerate()
            .for_each(|(y, o)| vrow(y, &hp, o));
    } else {
        hp.chunks_mut(2 * w)
            .enumerate()
            .for_each(|(y, o)| hrow(y, o));
        out.data
            .chunks_mut(2 * w)
            .enumerate()
            .for_each(|(y, o)| vrow(y, &hp, o));
    }
    out
}

/// Takes every second pixel (nearest-neighbor 2x subsampling, as OpenCV's SIFT does).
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
    fn kernel_is_normalized_and_sized_by_four_sigma() {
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
        // Separable: the center is the product of the 1-D center taps.
        let k = gaussian_kernel(2.0);
        assert!((s.at(15, 15) - k[8] * k[8]).abs() < 1e-7);
    }

    /// The row-streaming blur (serial, and in parallel bands with their halos) equals a
    /// whole-plane horizontal pass followed by the vertical one, bitwise, including planes
    /// shorter than the kernel and band edges.
    #[test]
    fn streamed_blur_equals_two_full_passes() {
        for (w, h, sigma) in [
            (7, 3, 1.6),
            (5, 13, 2.5),
            (40, 200, 1.2),
            (33, 131, 3.1),
            (1, 1, 1.0),
        ] {
            let mut p = Plane::new(w, h);
            for (i, v) in p.data.iter_mut().enumerate() {
                *v = ((i * 7919) % 251) as f32;
            }
            let k = gaussian_kernel(sigma);
            let r = k.len() / 2;
            let mut tmp = vec![0.0; w * h];
            let mut padded = Vec::new();
            for y in 0..h {
                horizontal_row(p.row(y), &k, &mut padded, &mut tmp[y * w..(y + 1) * w]);
            }
            let mut want = Vec::new();
            for y in 0..h {
                let tr: Vec<&[f32]> = (0..k.len())
                    .map(|j| {
                        let sy = reflect101(y as isize + j as isize - r as isize, h);
                        &tmp[sy * w..(sy + 1) * w]
                    })
                    .collect();
                symmetric_rows(&k, &tr, w, |b| want.extend_from_slice(b));
            }
            assert_eq!(gaussian_blur(&p, sigma, false).data, want, "{w}x{h} serial");
            assert_eq!(
                gaussian_blur(&p, sigma, true).data,
                want,
                "{w}x{h} parallel"
            );
        }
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
