//! Same-size separable filtering (the Gabor bank's Gaussian passes, N(.)'s blurs): row and
//! column passes with the pyramid's border rule, register-blocked for the common kernel
//! lengths.

use super::{BorderTap, FloatImage, border_norm, border_taps, check_image, normalized_kernel};
use crate::VisionError;

/// Same-size separable filter with the same kernel along x and y (normalized internally),
/// borders renormalized as in the pyramid.
///
/// # Errors
/// [`VisionError::EmptyImage`], [`VisionError::NonFinite`], [`VisionError::InvalidParameter`].
///
/// # Example
/// ```
/// use beobot_vision::pyramid::{separable_filter, FloatImage};
/// let img = FloatImage::from_pixel(3, 3, image::Luma([2.0]));
/// let out = separable_filter(&img, &[1.0, 2.0, 1.0]).unwrap();
/// assert!((out.get_pixel(0, 0)[0] - 2.0).abs() < 1e-6);
/// ```
pub fn separable_filter(img: &FloatImage, kernel: &[f32]) -> Result<FloatImage, VisionError> {
    let kernel = normalized_kernel(kernel)?;
    check_image(img)?;
    let (w, h) = (img.width() as usize, img.height() as usize);
    let mut out = vec![0.0f32; w * h];
    separable_filter_raw(img.as_raw(), w, h, &kernel, &mut out);
    Ok(FloatImage::from_raw(w as u32, h as u32, out).expect("buffer size matches"))
}

/// One line of a same-size filter: the interior tap-major so it vectorises along x, the
/// `r` samples at each end with renormalized weights.
/// `borders` comes from [`border_taps`] for this kernel and line length.
#[inline]
fn filter_line(row: &[f32], k: &[f32], borders: &[BorderTap], out: &mut [f32]) {
    let (w, r) = (row.len(), k.len() / 2);
    if w > 2 * r {
        let n = w - 2 * r;
        let o = &mut out[r..w - r];
        o.fill(0.0);
        for (t, &kk) in k.iter().enumerate() {
            for (oo, &ss) in o.iter_mut().zip(&row[t..t + n]) {
                *oo += kk * ss;
            }
        }
    }
    for b in borders {
        out[b.at] = b.apply(k, row);
    }
}

/// Raw-slice version of [`separable_filter`] (kernel already normalized); `out` has `w*h`:
/// the row pass into a temporary plane, then the column pass.
pub(crate) fn separable_filter_raw(src: &[f32], w: usize, h: usize, k: &[f32], out: &mut [f32]) {
    let mut tmp = vec![0.0f32; w * h];
    separable_rows(src, w, h, k, &mut tmp);
    separable_cols(&tmp, w, h, k, out);
}

/// [`separable_filter_raw`] of an image that is zero outside the rows `rows`: those rows'
/// row pass and their terms in the column pass are skipped. Each skipped term would add
/// `k * 0 = +0` to a sum that starts at `+0`, so for input without negative zeros the
/// result is the whole-image filter's, bit for bit.
#[cfg_attr(not(feature = "saliency"), allow(dead_code))]
pub(crate) fn separable_filter_rows_raw(
    src: &[f32],
    (w, h): (usize, usize),
    k: &[f32],
    rows: std::ops::Range<usize>,
    out: &mut [f32],
) {
    let rows = rows.start.min(h)..rows.end.min(h);
    let mut tmp = vec![0.0f32; w * h];
    if !rows.is_empty() {
        let band = rows.start * w..rows.end * w;
        separable_rows(&src[band.clone()], w, rows.len(), k, &mut tmp[band]);
    }
    let r = k.len() / 2;
    for (y, orow) in out.chunks_exact_mut(w.max(1)).enumerate().take(h) {
        let (lo, hi, norm) = border_norm(k, y, h);
        orow.fill(0.0);
        for sy in lo.max(rows.start)..=hi.min(rows.end.saturating_sub(1)) {
            let kt = k[sy + r - y] * norm;
            for (o, &s) in orow.iter_mut().zip(&tmp[sy * w..(sy + 1) * w]) {
                *o += kt * s;
            }
        }
    }
}

/// The horizontal pass of [`separable_filter_raw`] (`out` has `w*h`).
pub(crate) fn separable_rows(src: &[f32], w: usize, h: usize, k: &[f32], out: &mut [f32]) {
    match k.len() {
        5 => rows_fixed::<5>(src, w, h, k, out),
        7 => rows_fixed::<7>(src, w, h, k, out),
        9 => rows_fixed::<9>(src, w, h, k, out),
        _ => rows_generic(src, w, h, k, out),
    }
}

/// Any kernel length: one [`filter_line`] per row.
fn rows_generic(src: &[f32], w: usize, h: usize, k: &[f32], out: &mut [f32]) {
    let borders = border_taps(k, w);
    for (row, orow) in src.chunks_exact(w).zip(out.chunks_exact_mut(w)).take(h) {
        filter_line(row, k, &borders, orow);
    }
}

/// The vertical pass of [`separable_filter_raw`] (`out` has `w*h`).
pub(crate) fn separable_cols(src: &[f32], w: usize, h: usize, k: &[f32], out: &mut [f32]) {
    match k.len() {
        5 => cols_fixed::<5>(src, w, h, k, out),
        7 => cols_fixed::<7>(src, w, h, k, out),
        9 => cols_fixed::<9>(src, w, h, k, out),
        _ => cols_generic(src, w, h, k, out),
    }
}

/// Any kernel length: tap-major passes over whole rows.
fn cols_generic(src: &[f32], w: usize, h: usize, k: &[f32], out: &mut [f32]) {
    for y in 0..h {
        col_taps(src, w, h, k, y, &mut out[y * w..(y + 1) * w]);
    }
}

/// Output row `y` of the vertical pass, tap-major over whole rows (the generic rule).
fn col_taps(src: &[f32], w: usize, h: usize, k: &[f32], y: usize, orow: &mut [f32]) {
    let r = k.len() / 2;
    let (lo, hi, norm) = border_norm(k, y, h);
    orow.fill(0.0);
    for sy in lo..=hi {
        let kt = k[sy + r - y] * norm;
        for (o, &s) in orow.iter_mut().zip(&src[sy * w..(sy + 1) * w]) {
            *o += kt * s;
        }
    }
}

/// Lanes of the register-blocked inner loops.
const LANES: usize = 8;

/// The wide blocks of [`weighted_rows`]: four 8-lane registers of sums.
const WIDE: usize = 32;

crate::numeric::avx2_dispatch! {
    /// `out[i] = sum_t kk[t] * rows[t][i]`, accumulated from 0 in tap order (the same order,
    /// hence the same rounding, as the tap-major passes of the generic path), blocks of 32
    /// and then 8 outputs held in registers instead of `K` read-modify-write passes over
    /// memory.
    ///
    /// On x86-64 CPUs with AVX2 (detected at run time) the same loop is compiled for 8-lane
    /// vectors, half the registers per block of SSE2's 4-lane ones: the same multiplications
    /// and additions in the same order (no fused multiply-add), so bit for bit the same
    /// result, in about 40 % fewer instructions.
    #[inline]
    fn weighted_rows[const K: usize](kk: &[f32; K], rows: [&[f32]; K], out: &mut [f32])
        => weighted_rows_body[K];
}

#[inline(always)]
pub(super) fn weighted_rows_body<const K: usize>(
    kk: &[f32; K],
    rows: [&[f32]; K],
    out: &mut [f32],
) {
    // Wide blocks first: each row's bounds are checked once per block, so the checks cost
    // less the wider the block; every output still gets `0 + k0 s0 + k1 s1 + ...`. Single
    // outputs take what is left.
    let x = weighted_blocks::<K, WIDE>(kk, &rows, out, 0);
    let x = weighted_blocks::<K, LANES>(kk, &rows, out, x);
    weighted_blocks::<K, 1>(kk, &rows, out, x);
}

/// Outputs from `x` on in blocks of `B` while a whole block fits; returns where it stopped.
#[inline(always)]
fn weighted_blocks<const K: usize, const B: usize>(
    kk: &[f32; K],
    rows: &[&[f32]; K],
    out: &mut [f32],
    mut x: usize,
) -> usize {
    while x + B <= out.len() {
        let mut acc = [0.0f32; B];
        for t in 0..K {
            let src = &rows[t][x..x + B];
            for i in 0..B {
                acc[i] += kk[t] * src[i];
            }
        }
        out[x..x + B].copy_from_slice(&acc);
        x += B;
    }
    x
}

/// [`separable_rows`] for a kernel of length `K`: interior samples through
/// [`weighted_rows`], borders as in the generic path; bitwise the same result.
fn rows_fixed<const K: usize>(src: &[f32], w: usize, h: usize, k: &[f32], out: &mut [f32]) {
    let r = K / 2;
    let kk: [f32; K] = k.try_into().expect("length K");
    let borders = border_taps(k, w);
    for (row, orow) in src.chunks_exact(w).zip(out.chunks_exact_mut(w)).take(h) {
        if w > 2 * r {
            let n = w - 2 * r;
            let rows: [&[f32]; K] = std::array::from_fn(|t| &row[t..t + n]);
            weighted_rows(&kk, rows, &mut orow[r..w - r]);
            // The generic border rule.
            for b in &borders {
                orow[b.at] = b.apply(k, row);
            }
        } else {
            filter_line(row, k, &borders, orow);
        }
    }
}

/// [`separable_cols`] for a kernel of length `K`; bitwise the same result.
fn cols_fixed<const K: usize>(src: &[f32], w: usize, h: usize, k: &[f32], out: &mut [f32]) {
    for y in 0..h {
        let (lo, hi, norm) = border_norm(k, y, h);
        let orow = &mut out[y * w..(y + 1) * w];
        if hi - lo + 1 == K {
            let kt: [f32; K] = std::array::from_fn(|t| k[t] * norm);
            let rows: [&[f32]; K] = std::array::from_fn(|t| &src[(lo + t) * w..(lo + t + 1) * w]);
            weighted_rows(&kt, rows, orow);
        } else {
            col_taps(src, w, h, k, y, orow);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_length_filters_equal_the_generic_path_bitwise() {
        for (w, h) in [(1, 1), (3, 2), (8, 9), (17, 11), (40, 23)] {
            let src: Vec<f32> = (0..w * h).map(|i| ((i * 37) % 101) as f32 * 0.37).collect();
            for len in [5usize, 7, 9] {
                let k = normalized_kernel(
                    &(1..=len)
                        .map(|i| (i * (len + 1 - i)) as f32)
                        .collect::<Vec<_>>(),
                )
                .unwrap();
                let (mut a, mut b, mut t) = (vec![0.0; w * h], vec![0.0; w * h], vec![0.0; w * h]);
                separable_filter_raw(&src, w, h, &k, &mut a);
                rows_generic(&src, w, h, &k, &mut t);
                cols_generic(&t, w, h, &k, &mut b);
                assert_eq!(a, b, "{w}x{h} len {len}");
            }
        }
    }

    #[test]
    fn a_filter_skipping_zero_rows_equals_the_whole_filter_bitwise() {
        for (w, h) in [(1usize, 1usize), (5, 3), (40, 30), (17, 29)] {
            for len in [5usize, 9, 25] {
                let k = normalized_kernel(
                    &(0..len)
                        .map(|i| (-((i as f32 - (len / 2) as f32) / 4.0).powi(2)).exp())
                        .collect::<Vec<_>>(),
                )
                .unwrap();
                for rows in [0..0, 0..1, 2..3, 1..h, 0..h, h / 2..h + 5] {
                    let src: Vec<f32> = (0..w * h)
                        .map(|i| {
                            let y = i / w;
                            if rows.contains(&y) && (i * 7) % 3 != 0 {
                                1.0
                            } else {
                                0.0
                            }
                        })
                        .collect();
                    let (mut a, mut b) = (vec![0.0; w * h], vec![9.0; w * h]);
                    separable_filter_raw(&src, w, h, &k, &mut a);
                    separable_filter_rows_raw(&src, (w, h), &k, rows.clone(), &mut b);
                    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    assert_eq!(bits(&a), bits(&b), "{w}x{h} len {len} rows {rows:?}");
                }
            }
        }
    }

    #[test]
    fn the_dispatched_weighted_rows_equal_the_plain_loop_bitwise() {
        // On an AVX2 machine `weighted_rows` takes the 8-lane build; the plain loop is what
        // every other CPU runs. Odd values and lengths, blocks and tail both.
        for n in [0usize, 1, 7, 8, 9, 31, 32, 33, 40, 47, 152, 160] {
            let rows: Vec<Vec<f32>> = (0..9)
                .map(|t| {
                    (0..n)
                        .map(|i| ((i * 131 + t * 17) % 997) as f32 * 0.731 - 300.0)
                        .collect()
                })
                .collect();
            let r: [&[f32]; 9] = std::array::from_fn(|t| rows[t].as_slice());
            let kk: [f32; 9] = std::array::from_fn(|t| (t as f32 + 0.3).recip());
            let (mut a, mut b) = (vec![0.0; n], vec![1.0; n]);
            weighted_rows(&kk, r, &mut a);
            weighted_rows_body(&kk, r, &mut b);
            // And both equal one output at a time, taps in order.
            let c: Vec<f32> = (0..n)
                .map(|i| (0..9).fold(0.0f32, |s, t| s + kk[t] * rows[t][i]))
                .collect();
            let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&a), bits(&b), "n {n}");
            assert_eq!(bits(&a), bits(&c), "n {n}");
        }
    }
}
