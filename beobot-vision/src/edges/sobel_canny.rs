//! OpenCV-semantics Canny (algorithms.md V6, A25): integer Sobel of aperture 3, 5 or 7 with
//! replicated borders, L1 (default) or L2 magnitude, non-maximum suppression quantised with
//! the fixed-point tan(22.5°) test, and 8-connected hysteresis. This is what BeoRoadFinder
//! runs (aperture 7, thresholds 19600 / 7840, unscaled Sobel).

use image::GrayImage;

use crate::VisionError;

/// Parameters of [`canny_sobel`]; defaults are BeoRoadFinder's `getCannyEdge`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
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

/// Reusable buffers of [`canny_sobel_with`] (about 1.3 MB at 320×240): a frame loop that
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
            .field("pixels", &self.dx.len())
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
    // Constant kernels per aperture let the compiler turn the taps into shifts and adds.
    match params.aperture {
        3 => sobel::<3>(src, w, h, [-1, 0, 1], [1, 2, 1], sc),
        5 => sobel::<5>(src, w, h, [-1, -2, 0, 2, 1], [1, 4, 6, 4, 1], sc),
        _ => sobel::<7>(
            src,
            w,
            h,
            [-1, -4, -5, 0, 5, 4, 1],
            [1, 6, 15, 20, 15, 6, 1],
            sc,
        ),
    }
    let (dx, dy) = (&sc.dx[..], &sc.dy[..]);
    let out = if params.l2 {
        // Squared magnitudes reach 2.1e11 at aperture 7: i64.
        let l = f64::from(low.min(32767.0));
        let hg = f64::from(high.min(32767.0));
        magnitudes(dx, dy, w, h, &mut sc.mag64, |a, b| {
            i64::from(a) * i64::from(a) + i64::from(b) * i64::from(b)
        });
        let t = ((l * l).floor() as i64, (hg * hg).floor() as i64);
        suppress_and_link(&sc.mag64, dx, dy, w, h, t, &mut sc.map, &mut sc.stack)
    } else {
        // |dx| + |dy| ≤ 2 · 255 · 20 · 64 at aperture 7: i32 is plenty.
        magnitudes(dx, dy, w, h, &mut sc.mag32, |a, b| a.abs() + b.abs());
        let clamp = |t: f32| t.floor().min(i32::MAX as f32) as i32;
        let t = (clamp(low), clamp(high));
        suppress_and_link(&sc.mag32, dx, dy, w, h, t, &mut sc.map, &mut sc.stack)
    };
    Ok(GrayImage::from_raw(wu, hu, out).expect("buffer size matches"))
}

/// Separable Sobel derivatives into `sc.dx`, `sc.dy` with replicated borders. The horizontal
/// pass runs in i16: |d ⊗ row| ≤ 255 · 20 and |s ⊗ row| ≤ 255 · 64 at aperture 7. Every
/// output is assigned by its first tap, so reused buffers need no clearing.
#[inline(always)]
fn sobel<const N: usize>(
    src: &[u8],
    w: usize,
    h: usize,
    d: [i16; N],
    s: [i16; N],
    sc: &mut CannyScratch,
) {
    let r = N / 2;
    let n = w * h;
    for buf in [&mut sc.hd, &mut sc.hs] {
        buf.resize(n, 0);
    }
    sc.padded.resize(w + 2 * r, 0);
    let padded = &mut sc.padded[..w + 2 * r];
    for y in 0..h {
        let row = &src[y * w..(y + 1) * w];
        for (i, p) in padded.iter_mut().enumerate() {
            *p = i16::from(row[(i as isize - r as isize).clamp(0, w as isize - 1) as usize]);
        }
        let (od, os) = (
            &mut sc.hd[y * w..(y + 1) * w],
            &mut sc.hs[y * w..(y + 1) * w],
        );
        // Tap-outer loops vectorise.
        for ((a, b), &v) in od.iter_mut().zip(os.iter_mut()).zip(&padded[..w]) {
            *a = d[0] * v;
            *b = s[0] * v;
        }
        for k in 1..N {
            let (dk, sk) = (d[k], s[k]);
            let win = &padded[k..k + w];
            for ((a, b), &v) in od.iter_mut().zip(os.iter_mut()).zip(win) {
                *a += dk * v;
                *b += sk * v;
            }
        }
    }
    for buf in [&mut sc.dx, &mut sc.dy] {
        buf.resize(n, 0);
    }
    let row_of = |y: usize, k: usize| {
        let yy = (y as isize + k as isize - r as isize).clamp(0, h as isize - 1) as usize;
        yy * w..(yy + 1) * w
    };
    for y in 0..h {
        let (gx, gy) = (
            &mut sc.dx[y * w..(y + 1) * w],
            &mut sc.dy[y * w..(y + 1) * w],
        );
        let (s0, d0) = (i32::from(s[0]), i32::from(d[0]));
        let rr = row_of(y, 0);
        for (((a, b), &u), &v) in gx
            .iter_mut()
            .zip(gy.iter_mut())
            .zip(&sc.hd[rr.clone()])
            .zip(&sc.hs[rr])
        {
            *a = s0 * i32::from(u);
            *b = d0 * i32::from(v);
        }
        for k in 1..N {
            let rr = row_of(y, k);
            let (rd, rs) = (&sc.hd[rr.clone()], &sc.hs[rr]);
            let (sk, dk) = (i32::from(s[k]), i32::from(d[k]));
            for (((a, b), &u), &v) in gx.iter_mut().zip(gy.iter_mut()).zip(rd).zip(rs) {
                *a += sk * i32::from(u);
                *b += dk * i32::from(v);
            }
        }
    }
}

/// Gradient magnitudes into `mag`, padded by one zero pixel on every side for the
/// suppression.
fn magnitudes<M: Copy + Default>(
    dx: &[i32],
    dy: &[i32],
    w: usize,
    h: usize,
    mag: &mut Vec<M>,
    f: impl Fn(i32, i32) -> M,
) {
    let pw = w + 2;
    mag.resize(pw * (h + 2), M::default());
    // Only the padding ring needs zeros; the interior is overwritten.
    mag[..pw].fill(M::default());
    mag[(h + 1) * pw..].fill(M::default());
    for y in 0..h {
        let prow = &mut mag[(y + 1) * pw..(y + 2) * pw];
        prow[0] = M::default();
        prow[pw - 1] = M::default();
        for ((m, &a), &b) in prow[1..=w].iter_mut().zip(&dx[y * w..]).zip(&dy[y * w..]) {
            *m = f(a, b);
        }
    }
}

/// Non-maximum suppression with OpenCV's fixed-point sector test, then 8-connected
/// hysteresis from the pixels above `hi`. Returns the 255/0 edge bytes.
#[allow(clippy::too_many_arguments)]
fn suppress_and_link<M: Copy + PartialOrd>(
    mag: &[M],
    dx: &[i32],
    dy: &[i32],
    w: usize,
    h: usize,
    (lo, hi): (M, M),
    map: &mut Vec<u8>,
    stack: &mut Vec<usize>,
) -> Vec<u8> {
    let pw = w + 2;
    // 0 = weak candidate, 1 = not an edge, 2 = strong edge; padded like mag.
    map.clear();
    map.resize(pw * (h + 2), 1);
    stack.clear();
    const TG22: i64 = 13573; // tan(22.5°)·2^15
    for y in 0..h {
        let mrow = &mag[(y + 1) * pw + 1..(y + 1) * pw + 1 + w];
        for (x, &m) in mrow.iter().enumerate() {
            if m <= lo {
                continue;
            }
            let c = (y + 1) * pw + x + 1;
            let (gx, gy) = (i64::from(dx[y * w + x]), i64::from(dy[y * w + x]));
            let xs = gx.abs();
            let ys = gy.abs() << 15;
            let tg22x = xs * TG22;
            let keep = if ys < tg22x {
                m > mag[c - 1] && m >= mag[c + 1]
            } else {
                let tg67x = tg22x + (xs << 16);
                if ys > tg67x {
                    m > mag[c - pw] && m >= mag[c + pw]
                } else {
                    let sgn: isize = if (gx ^ gy) < 0 { -1 } else { 1 };
                    m > mag[(c as isize - pw as isize - sgn) as usize]
                        && m > mag[(c as isize + pw as isize + sgn) as usize]
                }
            };
            if keep {
                if m > hi {
                    map[c] = 2;
                    stack.push(c);
                } else {
                    map[c] = 0;
                }
            }
        }
    }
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
