//! OpenCV-semantics Canny (Canny 1986, with OpenCV's integer conventions): integer Sobel of aperture 3, 5 or 7 with
//! replicated borders, L1 (default) or L2 magnitude, non-maximum suppression quantised with
//! the fixed-point tan(22.5°) test, and 8-connected hysteresis. This is what INVT's BeoRoadFinder
//! runs (aperture 7, thresholds 19600 / 7840, unscaled Sobel).

use image::GrayImage;

use crate::VisionError;

/// Parameters of [`canny_sobel`]; defaults are INVT BeoRoadFinder's `getCannyEdge`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct SobelCannyParams {
    /// Sobel aperture: 3, 5 or 7. Default 7.
    pub aperture: u32,
    /// Hysteresis low threshold on the unscaled Sobel magnitude. Default 7840 (= 0.4 × high).
    pub low: f32,
    /// Hysteresis high threshold. Default 19600 (= 400 · 7 · 7).
    pub high: f32,
    /// Use sqrt(dx² + dy²) instead of |dx| + |dy|. Default false (OpenCV's default).
    pub l2: bool,
}

impl Default for SobelCannyParams {
    fn default() -> Self {
        Self {
            aperture: 7,
            low: 7840.0,
            high: 19600.0,
            l2: false,
        }
    }
}

/// Canny edge map (255 = edge) with OpenCV's semantics; thresholds are swapped when
/// `low > high`, as OpenCV does.
///
/// # Errors
/// [`VisionError::EmptyImage`] for a zero-sized image; [`VisionError::InvalidParameter`] for an
/// aperture other than 3, 5, 7 or a negative / non-finite threshold.
///
/// # Example
/// ```
/// use beobot_vision::edges::{canny_sobel, SobelCannyParams};
/// let img = image::GrayImage::from_fn(32, 32, |x, _| image::Luma([if x < 16 { 0 } else { 200 }]));
/// let e = canny_sobel(&img, &SobelCannyParams::default()).unwrap();
/// // The step between columns 15 and 16 gives one edge column.
/// assert_eq!((0..32).filter(|&x| e.get_pixel(x, 10)[0] == 255).count(), 1);
/// ```
pub fn canny_sobel(image: &GrayImage, params: &SobelCannyParams) -> Result<GrayImage, VisionError> {
    canny_sobel_with(image, params, &mut CannyScratch::default())
}

/// Reusable buffers of [`canny_sobel_with`]: row rings for the Sobel passes and the
/// magnitudes, plus the full-size hysteresis map (about 0.1 MB at 320×240). A frame loop that
/// keeps one skips the allocation, zeroing and page faults of every call.
#[derive(Clone, Default)]
pub struct CannyScratch {
    hd: Vec<i16>,
    hs: Vec<i16>,
    padded: Vec<i16>,
    dx: Vec<i32>,
    dy: Vec<i32>,
    mag32: Vec<i32>,
    mag64: Vec<i64>,
    map: Vec<u8>,
    stack: Vec<usize>,
}

impl std::fmt::Debug for CannyScratch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CannyScratch")
            .field("width", &(self.dx.len() / 2))
            .finish_non_exhaustive()
    }
}

/// [`canny_sobel`] with caller-owned buffers; the same result.
///
/// # Errors
/// As [`canny_sobel`].
///
/// # Example
/// ```
/// use beobot_vision::edges::{canny_sobel, canny_sobel_with, CannyScratch, SobelCannyParams};
/// let img = image::GrayImage::from_fn(32, 32, |x, _| image::Luma([if x < 16 { 0 } else { 200 }]));
/// let p = SobelCannyParams::default();
/// let mut scratch = CannyScratch::default();
/// let a = canny_sobel_with(&img, &p, &mut scratch).unwrap();
/// assert_eq!(a, canny_sobel_with(&img, &p, &mut scratch).unwrap());
/// assert_eq!(a, canny_sobel(&img, &p).unwrap());
/// ```
pub fn canny_sobel_with(
    image: &GrayImage,
    params: &SobelCannyParams,
    scratch: &mut CannyScratch,
) -> Result<GrayImage, VisionError> {
    let (wu, hu) = image.dimensions();
    if wu == 0 || hu == 0 {
        return Err(VisionError::EmptyImage {
            width: wu,
            height: hu,
        });
    }
    if !matches!(params.aperture, 3 | 5 | 7) {
        return Err(VisionError::InvalidParameter {
            name: "aperture",
            reason: format!("must be 3, 5 or 7, got {}", params.aperture),
        });
    }
    if !(params.low.is_finite()
        && params.high.is_finite()
        && params.low >= 0.0
        && params.high >= 0.0)
    {
        return Err(VisionError::InvalidParameter {
            name: "low",
            reason: "thresholds must be finite and non-negative".into(),
        });
    }
    let (mut low, mut high) = (params.low, params.high);
    if low > high {
        std::mem::swap(&mut low, &mut high);
    }
    let (w, h) = (wu as usize, hu as usize);
    let src = image.as_raw();
    let sc = scratch;
    let out = if params.l2 {
        // Squared magnitudes reach 2.1e11 at aperture 7: i64.
        let l = f64::from(low.min(32767.0));
        let hg = f64::from(high.min(32767.0));
        let t = ((l * l).floor() as i64, (hg * hg).floor() as i64);
        let mut mag = std::mem::take(&mut sc.mag64);
        let out = run_aperture(src, w, h, params.aperture, t, sc, &mut mag, |a, b| {
            i64::from(a) * i64::from(a) + i64::from(b) * i64::from(b)
        });
        sc.mag64 = mag;
        out
    } else {
        // |dx| + |dy| ≤ 2 · 255 · 20 · 64 at aperture 7: i32 is plenty.
        let clamp = |t: f32| t.floor().min(i32::MAX as f32) as i32;
        let t = (clamp(low), clamp(high));
        let mut mag = std::mem::take(&mut sc.mag32);
        let out = run_aperture(src, w, h, params.aperture, t, sc, &mut mag, |a, b| {
            a.abs() + b.abs()
        });
        sc.mag32 = mag;
        out
    };
    Ok(GrayImage::from_raw(wu, hu, out).expect("buffer size matches"))
}

/// Dispatches on the aperture: constant kernels let the compiler turn the taps into shifts
/// and adds.
#[allow(clippy::too_many_arguments)]
fn run_aperture<M: Copy + Default + PartialOrd>(
    src: &[u8],
    w: usize,
    h: usize,
    aperture: u32,
    thresholds: (M, M),
    sc: &mut CannyScratch,
    mag: &mut Vec<M>,
    f: impl Fn(i32, i32) -> M,
) -> Vec<u8> {
    match aperture {
        3 => stream::<3, M>(src, w, h, [-1, 0, 1], [1, 2, 1], thresholds, sc, mag, f),
        5 => stream::<5, M>(
            src,
            w,
            h,
            [-1, -2, 0, 2, 1],
            [1, 4, 6, 4, 1],
            thresholds,
            sc,
            mag,
            f,
        ),
        _ => stream::<7, M>(
            src,
            w,
            h,
            [-1, -4, -5, 0, 5, 4, 1],
            [1, 6, 15, 20, 15, 6, 1],
            thresholds,
            sc,
            mag,
            f,
        ),
    }
}

/// One sweep down the image: horizontal Sobel rows into an N-row ring (i16: |d ⊗ row| ≤
/// 255 · 20 and |s ⊗ row| ≤ 255 · 64 at aperture 7), vertical pass and magnitude of row y
/// into 2- and 3-row rings, and non-maximum suppression of row y − 1 as soon as row y exists.
/// Replicated borders; every ring slot is fully assigned before it is read, so reused buffers
/// need no clearing. Then hysteresis.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn stream<const N: usize, M: Copy + Default + PartialOrd>(
    src: &[u8],
    w: usize,
    h: usize,
    d: [i16; N],
    s: [i16; N],
    (lo, hi): (M, M),
    sc: &mut CannyScratch,
    mag: &mut Vec<M>,
    f: impl Fn(i32, i32) -> M,
) -> Vec<u8> {
    let r = N / 2;
    // The folded taps below rely on the Sobel pair's symmetry.
    debug_assert!((0..N).all(|k| d[k] == -d[N - 1 - k] && s[k] == s[N - 1 - k]));
    let pw = w + 2;
    sc.hd.resize(N * w, 0);
    sc.hs.resize(N * w, 0);
    sc.padded.resize(w + 2 * r, 0);
    sc.dx.resize(2 * w, 0);
    sc.dy.resize(2 * w, 0);
    // Three magnitude rows plus one zero row for y = −1 and y = h, each with a zero pad.
    mag.clear();
    mag.resize(4 * pw, M::default());
    // 0 = weak candidate, 1 = not an edge, 2 = strong edge; padded by one pixel.
    sc.map.clear();
    sc.map.resize(pw * (h + 2), 1);
    sc.stack.clear();
    let mut next_h = 0usize;
    for y in 0..=h {
        if y < h {
            // Horizontal rows up to y + r (clamped), each into slot row % N.
            while next_h <= (y + r).min(h - 1) {
                let row = &src[next_h * w..(next_h + 1) * w];
                let padded = &mut sc.padded[..];
                for (i, p) in padded.iter_mut().enumerate() {
                    *p =
                        i16::from(row[(i as isize - r as isize).clamp(0, w as isize - 1) as usize]);
                }
                let slot = next_h % N;
                let od = &mut sc.hd[slot * w..(slot + 1) * w];
                let os = &mut sc.hs[slot * w..(slot + 1) * w];
                // Tap-outer loops vectorise. Mirrored taps are folded (d is odd, s even):
                // r + 1 passes instead of N, exact in integers.
                for ((a, b), &v) in od.iter_mut().zip(os.iter_mut()).zip(&padded[r..r + w]) {
                    *a = d[r] * v;
                    *b = s[r] * v;
                }
                for k in 0..r {
                    let (dk, sk, m) = (d[k], s[k], N - 1 - k);
                    let taps = padded[k..k + w].iter().zip(&padded[m..m + w]);
                    for ((a, b), (&u, &v)) in od.iter_mut().zip(os.iter_mut()).zip(taps) {
                        *a += dk * (u - v);
                        *b += sk * (u + v);
                    }
                }
                next_h += 1;
            }
            let slot_of = |k: usize| {
                let yy = (y as isize + k as isize - r as isize).clamp(0, h as isize - 1) as usize;
                (yy % N) * w..(yy % N + 1) * w
            };
            let g = (y % 2) * w..(y % 2 + 1) * w;
            let (gx, gy) = (&mut sc.dx[g.clone()], &mut sc.dy[g]);
            let (sr, dr) = (i32::from(s[r]), i32::from(d[r]));
            let rr = slot_of(r);
            for (((a, b), &u), &v) in gx
                .iter_mut()
                .zip(gy.iter_mut())
                .zip(&sc.hd[rr.clone()])
                .zip(&sc.hs[rr])
            {
                *a = sr * i32::from(u);
                *b = dr * i32::from(v);
            }
            for k in 0..r {
                let (rk, rm) = (slot_of(k), slot_of(N - 1 - k));
                let (sk, dk) = (i32::from(s[k]), i32::from(d[k]));
                let hd = sc.hd[rk.clone()].iter().zip(&sc.hd[rm.clone()]);
                let hs = sc.hs[rk].iter().zip(&sc.hs[rm]);
                for ((a, b), ((&u0, &u1), (&v0, &v1))) in
                    gx.iter_mut().zip(gy.iter_mut()).zip(hd.zip(hs))
                {
                    *a += sk * (i32::from(u0) + i32::from(u1));
                    *b += dk * (i32::from(v0) - i32::from(v1));
                }
            }
            let m = &mut mag[(y % 3) * pw..(y % 3 + 1) * pw];
            m[0] = M::default();
            m[pw - 1] = M::default();
            for ((o, &a), &b) in m[1..=w].iter_mut().zip(gx.iter()).zip(gy.iter()) {
                *o = f(a, b);
            }
        }
        if y >= 1 {
            let row = y - 1;
            let at = |yy: isize| {
                if yy < 0 || yy >= h as isize {
                    3 * pw..4 * pw
                } else {
                    (yy as usize % 3) * pw..(yy as usize % 3 + 1) * pw
                }
            };
            let (up, mid, down) = (
                &mag[at(row as isize - 1)],
                &mag[at(row as isize)],
                &mag[at(row as isize + 1)],
            );
            let g = (row % 2) * w..(row % 2 + 1) * w;
            suppress_row(
                (up, mid, down),
                (&sc.dx[g.clone()], &sc.dy[g]),
                (lo, hi),
                (row + 1) * pw,
                &mut sc.map,
                &mut sc.stack,
            );
        }
    }
    link(w, h, &mut sc.map, &mut sc.stack)
}

/// Non-maximum suppression of one row with OpenCV's fixed-point sector test; `base` is the
/// row's offset in the padded map. Strong pixels are pushed as hysteresis seeds.
fn suppress_row<M: Copy + PartialOrd>(
    (up, mid, down): (&[M], &[M], &[M]),
    (dx, dy): (&[i32], &[i32]),
    (lo, hi): (M, M),
    base: usize,
    map: &mut [u8],
    stack: &mut Vec<usize>,
) {
    const TG22: i64 = 13573; // tan(22.5°)·2^15
    let w = dx.len();
    for x in 0..w {
        let m = mid[x + 1];
        if m <= lo {
            continue;
        }
        let (gx, gy) = (i64::from(dx[x]), i64::from(dy[x]));
        let xs = gx.abs();
        let ys = gy.abs() << 15;
        let tg22x = xs * TG22;
        let keep = if ys < tg22x {
            m > mid[x] && m >= mid[x + 2]
        } else {
            let tg67x = tg22x + (xs << 16);
            if ys > tg67x {
                m > up[x + 1] && m >= down[x + 1]
            } else {
                let sgn: isize = if (gx ^ gy) < 0 { -1 } else { 1 };
                m > up[(x as isize + 1 - sgn) as usize] && m > down[(x as isize + 1 + sgn) as usize]
            }
        };
        if keep {
            let c = base + x + 1;
            if m > hi {
                map[c] = 2;
                stack.push(c);
            } else {
                map[c] = 0;
            }
        }
    }
}

/// 8-connected hysteresis from the seeds on `stack`; returns the 255/0 edge bytes.
fn link(w: usize, h: usize, map: &mut [u8], stack: &mut Vec<usize>) -> Vec<u8> {
    let pw = w + 2;
    while let Some(c) = stack.pop() {
        for off in [
            -(pw as isize) - 1,
            -(pw as isize),
            -(pw as isize) + 1,
            -1,
            1,
            pw as isize - 1,
            pw as isize,
            pw as isize + 1,
        ] {
            let n = (c as isize + off) as usize;
            if map[n] == 0 {
                map[n] = 2;
                stack.push(n);
            }
        }
    }
    let mut out = Vec::with_capacity(w * h);
    for mrow in map[pw..].chunks_exact(pw).take(h) {
        out.extend(mrow[1..=w].iter().map(|&m| if m == 2 { 255 } else { 0 }));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Luma;

    #[test]
    fn sobel7_gain_and_thresholds() {
        // A vertical step of height h gives |dx| = 640 h (positive taps 10, smoothing 64):
        // h = 30 → 19200 < 19600: no seed, no edge; h = 31 → 19840: edge.
        for (hgt, expect) in [(30u8, 0usize), (31, 32)] {
            let img =
                GrayImage::from_fn(32, 32, |x, _| Luma([if x < 16 { 100 } else { 100 + hgt }]));
            let e = canny_sobel(&img, &SobelCannyParams::default()).unwrap();
            assert_eq!(
                e.pixels().filter(|p| p[0] == 255).count(),
                expect,
                "step {hgt}"
            );
        }
    }

    #[test]
    fn aperture3_diagonal_and_errors() {
        let img = GrayImage::from_fn(20, 20, |x, y| Luma([if x + y < 20 { 0 } else { 255 }]));
        let p = SobelCannyParams {
            aperture: 3,
            low: 100.0,
            high: 300.0,
            l2: false,
        };
        let e = canny_sobel(&img, &p).unwrap();
        // Away from the borders each row has one or two edge pixels, all on the boundary
        // x + y = 19 or 20 (the staircase between the two regions).
        for y in 3..17u32 {
            let xs: Vec<u32> = (0..20).filter(|&x| e.get_pixel(x, y)[0] == 255).collect();
            assert!((1..=2).contains(&xs.len()), "row {y}: {xs:?}");
            assert!(
                xs.iter().all(|&x| x + y == 19 || x + y == 20),
                "row {y}: {xs:?}"
            );
        }
        assert!(canny_sobel(&GrayImage::new(0, 1), &p).is_err());
        assert!(canny_sobel(&img, &SobelCannyParams { aperture: 4, ..p }).is_err());
        // Swapped thresholds behave like the ordered pair.
        let sw = SobelCannyParams {
            low: 300.0,
            high: 100.0,
            ..p
        };
        assert_eq!(canny_sobel(&img, &sw).unwrap(), e);
    }
}
