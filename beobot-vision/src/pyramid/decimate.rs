//! One pyramid step, blur and decimation in one pass (the module's functions, unchecked):
//! the kept rows' vertical pass, then the kept columns' horizontal pass, borders
//! renormalized.

use super::{BorderTap, FloatImage, border_norm, separable};

/// Blur + decimate for validated input (w, h >= 2, kernel normalized).
pub(crate) fn blur_decimate_unchecked(img: &FloatImage, kernel: &[f32]) -> FloatImage {
    let (w, h) = (img.width() as usize, img.height() as usize);
    if w < 2 || h < 2 {
        return blur_decimate_thin(img, kernel);
    }
    let (w2, h2) = (w / 2, h / 2);
    let mut out = vec![0.0f32; w2 * h2];
    let mut tmp = Vec::new();
    blur_decimate_band(img.as_raw(), 0, w, h, kernel, 0..h2, &mut out, &mut tmp);
    FloatImage::from_raw(w2 as u32, h2 as u32, out).expect("buffer size matches")
}

/// [`blur_decimate_unchecked`] into a buffer of `pool`, `tmp` the band scratch.
#[cfg(feature = "saliency")]
pub(crate) fn blur_decimate_pooled(
    img: &FloatImage,
    kernel: &[f32],
    pool: &mut crate::pool::Pool,
    tmp: &mut Vec<f32>,
) -> FloatImage {
    let (w, h) = (img.width() as usize, img.height() as usize);
    if w < 2 || h < 2 {
        return blur_decimate_thin(img, kernel);
    }
    let (w2, h2) = (w / 2, h / 2);
    // The band writes every output pixel.
    let mut out = pool.overwritten(w2 * h2);
    blur_decimate_band(img.as_raw(), 0, w, h, kernel, 0..h2, &mut out, tmp);
    FloatImage::from_raw(w2 as u32, h2 as u32, out).expect("buffer size matches")
}

/// One pyramid step of a map with a side of 1 pixel: that side stays 1 (the toolkit's
/// pyramids never go below 1x1), the other is blurred and decimated as usual.
fn blur_decimate_thin(img: &FloatImage, kernel: &[f32]) -> FloatImage {
    let (w, h) = (img.width() as usize, img.height() as usize);
    let step = |n: usize| if n < 2 { 1 } else { n / 2 };
    let (w2, h2) = (step(w), step(h));
    let mut blurred = vec![0.0f32; w * h];
    // Along a 1-pixel side the border-renormalized kernel is the identity.
    separable::separable_filter_raw(img.as_raw(), w, h, kernel, &mut blurred);
    let (sx, sy) = (usize::from(w >= 2) + 1, usize::from(h >= 2) + 1);
    let out = (0..h2)
        .flat_map(|y| (0..w2).map(move |x| (x, y)))
        .map(|(x, y)| blurred[y * sy * w + x * sx])
        .collect();
    FloatImage::from_raw(w2 as u32, h2 as u32, out).expect("buffer size matches")
}

crate::numeric::avx2_dispatch! {
    /// Output rows `y2s` of [`blur_decimate_unchecked`] of a `w x h` image of which `src` holds
    /// rows `src_row0..` (at least the rows the band's taps reach). Every output pixel gets the
    /// same arithmetic as in the whole-image call, so bands can be computed independently (in
    /// parallel, or from rows generated on the fly) with identical results. `out` holds
    /// `y2s.len()` rows of `w / 2`; `tmp` is scratch.
    ///
    /// With AVX2 (detected at run time) the same loops run compiled for 8-lane vectors: the same
    /// operations in the same order, bit for bit the same result.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn blur_decimate_band[](
        src: &[f32],
        src_row0: usize,
        w: usize,
        h: usize,
        kernel: &[f32],
        y2s: std::ops::Range<usize>,
        out: &mut [f32],
        tmp: &mut Vec<f32>,
    ) => blur_decimate_band_body[];
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn blur_decimate_band_body(
    src: &[f32],
    src_row0: usize,
    w: usize,
    h: usize,
    kernel: &[f32],
    y2s: std::ops::Range<usize>,
    out: &mut [f32],
    tmp: &mut Vec<f32>,
) {
    // The kernel lengths the separable passes build for, as they do.
    match kernel.len() {
        5 => band::<5>(src, src_row0, (w, h), kernel, y2s, out, tmp),
        7 => band::<7>(src, src_row0, (w, h), kernel, y2s, out, tmp),
        9 => band::<9>(src, src_row0, (w, h), kernel, y2s, out, tmp),
        _ => band::<0>(src, src_row0, (w, h), kernel, y2s, out, tmp),
    }
}

/// [`blur_decimate_band`] for a kernel of `K` taps through the register-blocked sums
/// (`K = 0`: any length, plain tap-major loops). Every output is `0 + k0 s0 + k1 s1 + ...`
/// in tap order either way, so the result is the same bit for bit.
#[inline(always)]
fn band<const K: usize>(
    src: &[f32],
    src_row0: usize,
    (w, h): (usize, usize),
    kernel: &[f32],
    y2s: std::ops::Range<usize>,
    out: &mut [f32],
    tmp: &mut Vec<f32>,
) {
    let w2 = w / 2;
    let r = kernel.len() / 2;
    let rows = y2s.len();
    // `rows` kept rows of the vertical pass, then one row's even and odd samples; each row
    // is written whole below (the border rows zeroed first), so old contents may stay.
    tmp.resize(rows * w + w, 0.0);
    let (vert, split) = tmp.split_at_mut(rows * w);
    // Vertical pass for the kept rows only: each is a weighted sum of whole input rows.
    for (i, y2) in y2s.enumerate() {
        let cy = 2 * y2;
        let row = &mut vert[i * w..(i + 1) * w];
        let (lo, hi, norm) = border_norm(kernel, cy, h);
        let srow = |sy: usize| &src[(sy - src_row0) * w..(sy - src_row0 + 1) * w];
        if K > 0 && hi - lo + 1 == K {
            let kt: [f32; K] = std::array::from_fn(|t| kernel[t] * norm);
            separable::weighted_rows_body(&kt, std::array::from_fn(|t| srow(lo + t)), row);
        } else {
            row.fill(0.0);
            for sy in lo..=hi {
                let k = kernel[sy + r - cy] * norm;
                for (o, &s) in row.iter_mut().zip(srow(sy)) {
                    *o += k * s;
                }
            }
        }
    }
    // Horizontal pass for the kept columns.
    let borders: Vec<BorderTap> = (0..w2)
        .map(|x2| 2 * x2)
        .filter(|&cx| !(cx >= r && cx + r < w))
        .map(|cx| BorderTap::new(kernel, cx, w))
        .collect();
    for i in 0..rows {
        let row = &vert[i * w..(i + 1) * w];
        let orow = &mut out[i * w2..(i + 1) * w2];
        if K > 0 {
            interior::<K>(row, kernel, split, orow);
        } else {
            for (x2, o) in orow.iter_mut().enumerate() {
                let cx = 2 * x2;
                if cx >= r && cx + r < w {
                    let mut s = 0.0;
                    for (k, &v) in kernel.iter().zip(&row[cx - r..=cx + r]) {
                        s += k * v;
                    }
                    *o = s;
                }
            }
        }
        for b in &borders {
            orow[b.at / 2] = b.apply(kernel, row);
        }
    }
}

/// The interior outputs `orow[x2] = sum_t k_t row[2 x2 - r + t]` (those whose `K` taps all
/// fall inside the row, `r = K / 2`) of the horizontal pass: the row split into its even
/// and odd samples, so each tap reads a contiguous run and the sums vectorise along x.
/// `split` holds at least `row.len()`.
#[inline(always)]
fn interior<const K: usize>(row: &[f32], kernel: &[f32], split: &mut [f32], orow: &mut [f32]) {
    let (w, r) = (row.len(), K / 2);
    // Interior: 2 x2 >= r and 2 x2 + r < w.
    let (a, b) = (r.div_ceil(2), (w + 1).saturating_sub(r) / 2);
    if b <= a {
        return;
    }
    let (even, rest) = split.split_at_mut(w.div_ceil(2));
    let odd = &mut rest[..w / 2];
    for (e, &v) in even.iter_mut().zip(row.iter().step_by(2)) {
        *e = v;
    }
    for (o, &v) in odd.iter_mut().zip(row.iter().skip(1).step_by(2)) {
        *o = v;
    }
    let n = b - a;
    // Tap `t` of output `a` reads sample `s = 2 a + t - r`: even sample `s / 2` or odd
    // sample `(s - 1) / 2`, and the later outputs the ones after it.
    let taps: [&[f32]; K] = std::array::from_fn(|t| {
        let s = 2 * a + t - r;
        let samples = if s % 2 == 0 { &*even } else { &*odd };
        &samples[s / 2..s / 2 + n]
    });
    let kk: [f32; K] = std::array::from_fn(|t| kernel[t]);
    separable::weighted_rows_body(&kk, taps, &mut orow[a..b]);
}

/// [`blur_decimate_unchecked`] with bands of output rows spread over rayon's pool (large
/// levels only); identical result.
#[cfg_attr(not(feature = "saliency"), allow(dead_code))]
pub(crate) fn blur_decimate_parallel(img: &FloatImage, kernel: &[f32]) -> FloatImage {
    use crate::par::prelude::*;
    let (w, h) = (img.width() as usize, img.height() as usize);
    if w * h < 1 << 18 {
        return blur_decimate_unchecked(img, kernel);
    }
    let (w2, h2) = (w / 2, h / 2);
    const BAND: usize = 32;
    let mut out = vec![0.0f32; w2 * h2];
    out.par_chunks_mut(BAND * w2.max(1))
        .enumerate()
        .for_each_init(Vec::new, |tmp, (b, chunk)| {
            let a = b * BAND;
            let rows = chunk.len() / w2.max(1);
            blur_decimate_band(img.as_raw(), 0, w, h, kernel, a..a + rows, chunk, tmp);
        });
    FloatImage::from_raw(w2 as u32, h2 as u32, out).expect("buffer size matches")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pyramid::binomial5;

    /// The band as plain tap-major loops for any kernel: each kept row summed from 0 in tap
    /// order, then each kept column.
    fn band_reference(src: &[f32], w: usize, h: usize, kernel: &[f32]) -> Vec<f32> {
        let (w2, h2, r) = (w / 2, h / 2, kernel.len() / 2);
        let mut out = vec![0.0; w2 * h2];
        for y2 in 0..h2 {
            let (lo, hi, norm) = border_norm(kernel, 2 * y2, h);
            let mut row = vec![0.0f32; w];
            for sy in lo..=hi {
                let k = kernel[sy + r - 2 * y2] * norm;
                for (o, &s) in row.iter_mut().zip(&src[sy * w..(sy + 1) * w]) {
                    *o += k * s;
                }
            }
            for x2 in 0..w2 {
                let cx = 2 * x2;
                out[y2 * w2 + x2] = if cx >= r && cx + r < w {
                    let mut s = 0.0;
                    for (k, &v) in kernel.iter().zip(&row[cx - r..=cx + r]) {
                        s += k * v;
                    }
                    s
                } else {
                    BorderTap::new(kernel, cx, w).apply(kernel, &row)
                };
            }
        }
        out
    }

    #[test]
    fn the_fixed_length_band_equals_the_plain_loops_bitwise() {
        // The fixed-length paths (whole-row vertical sums, even/odd split; 5, 7 and 9 taps)
        // and the generic one (3 taps), odd and even sides, borders on both ends, reused
        // scratch.
        let mut tmp = Vec::new();
        let seven = [
            1.0 / 64.0,
            6.0 / 64.0,
            15.0 / 64.0,
            20.0 / 64.0,
            15.0 / 64.0,
            6.0 / 64.0,
            1.0 / 64.0,
        ];
        for (w, h) in [
            (2usize, 2usize),
            (4, 3),
            (5, 5),
            (6, 9),
            (9, 5),
            (33, 17),
            (160, 120),
        ] {
            let src: Vec<f32> = (0..w * h)
                .map(|i| ((i * 131) % 997) as f32 * 0.731 - 300.0)
                .collect();
            let nine = [1.0, 8.0, 28.0, 56.0, 70.0, 56.0, 28.0, 8.0, 1.0].map(|v| v / 256.0);
            for k in [
                &binomial5()[..],
                &[0.1, 0.2, 0.4, 0.2, 0.1],
                &seven,
                &nine,
                &[0.25, 0.5, 0.25],
            ] {
                let (w2, h2) = (w / 2, h / 2);
                let mut a = vec![7.0; w2 * h2];
                blur_decimate_band(&src, 0, w, h, k, 0..h2, &mut a, &mut tmp);
                let b = band_reference(&src, w, h, k);
                let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&a), bits(&b), "{w}x{h} kernel {k:?}");
            }
        }
    }

    #[test]
    fn the_dispatched_band_equals_the_plain_loops_bitwise() {
        // On an AVX2 machine `blur_decimate_band` takes the 8-lane build; the plain loops
        // are what every other CPU runs.
        for (w, h) in [(2usize, 2usize), (9, 5), (33, 17), (160, 120)] {
            let src: Vec<f32> = (0..w * h)
                .map(|i| ((i * 131) % 997) as f32 * 0.731 - 300.0)
                .collect();
            let k = binomial5();
            let (w2, h2) = (w / 2, h / 2);
            let (mut a, mut b) = (vec![0.0; w2 * h2], vec![1.0; w2 * h2]);
            let (mut ta, mut tb) = (Vec::new(), Vec::new());
            blur_decimate_band(&src, 0, w, h, &k, 0..h2, &mut a, &mut ta);
            blur_decimate_band_body(&src, 0, w, h, &k, 0..h2, &mut b, &mut tb);
            let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&a), bits(&b), "{w}x{h}");
        }
    }
}
