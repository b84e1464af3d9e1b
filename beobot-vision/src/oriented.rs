//! The oriented pyramid of the iLab Neuromorphic Vision Toolkit (INVT `buildPyrOriented`, the
//! orientation channel and the 16 orientation values of the gist that Beobot computed,
//! dissertation 5.2.1; Siagian & Itti 2007; Greenspan et al. 1994 for the construction).
//!
//! Each level of a Laplacian pyramid (9-tap binomial low-pass) is demodulated at the carrier
//! frequency `k` (2.6 rad/px for the 9-tap filter) along the direction `theta + 90 deg`:
//! `re = g L cos(kx x + ky y)`, `im = g L sin(kx x + ky y)` with the gain `g` (10), the phase
//! origin at the level's center; both are low-passed with the same 9-tap kernel and the output
//! is the quadrature energy `sqrt(re^2 + im^2)`. The outer `border` pixels (5), which the
//! truncated filters overestimate, are attenuated linearly (`k / (border + 1)` for the `k`-th
//! row or column from the edge).
//!
//! The carrier factorises, `cos(kx x + ky y) = cos(kx x) cos(ky y) - sin(kx x) sin(ky y)`,
//! and the y factors are constant along a row, so the row passes of `g L cos(kx x)` and
//! `g L sin(kx x)` are shared by every angle with the same `kx` (45 and 135 degrees; 0
//! degrees needs only the first): 5 row passes per level instead of 8 for four angles.
//!
//! `theta = 0` responds to horizontal structure (the carrier runs along y), as the toolkit's
//! 0-degree orientation does; in image coordinates (x right, y down) the carrier direction is
//! `(cos(theta + 90 deg), sin(theta + 90 deg))`.

use crate::VisionError;
use crate::pool::Pool;
use crate::pyramid::{
    FloatImage, check_image, min_size_for_levels, separable_cols, separable_rows,
};

/// The 9-tap binomial low-pass `[1 8 28 56 70 56 28 8 1] / 256` (INVT `lowPass9`).
pub const LOWPASS9: [f32; 9] = [
    1.0 / 256.0,
    8.0 / 256.0,
    28.0 / 256.0,
    56.0 / 256.0,
    70.0 / 256.0,
    56.0 / 256.0,
    28.0 / 256.0,
    8.0 / 256.0,
    1.0 / 256.0,
];

/// Parameters of the oriented pyramid.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct OrientedParams {
    /// Carrier frequency of the demodulation, radians per pixel (finite, in `(0, pi]`).
    /// Default 2.6, the toolkit's value for its 9-tap filters.
    pub carrier: f32,
    /// Gain applied to the Laplacian before demodulation (finite, >= 0). Default 10 (the
    /// "intensity" BeobotBrainMT passes).
    pub gain: f32,
    /// Border width attenuated on every level, pixels (at most [`MAX_BORDER`]). Default 5.
    pub border: usize,
}

/// Largest accepted [`OrientedParams::border`].
pub const MAX_BORDER: usize = 1024;

impl Default for OrientedParams {
    fn default() -> Self {
        Self {
            carrier: 2.6,
            gain: 10.0,
            border: 5,
        }
    }
}

impl OrientedParams {
    /// Checks the fields against the ranges their docs state.
    ///
    /// # Errors
    /// [`VisionError::InvalidParameter`] naming the first field out of range.
    pub fn validate(&self) -> Result<(), VisionError> {
        use crate::numeric::{count_in, in_range};
        in_range("oriented.carrier", self.carrier, 1e-6, std::f32::consts::PI)?;
        in_range("oriented.gain", self.gain, 0.0, 1e6)?;
        count_in("oriented.border", self.border, 0, MAX_BORDER)?;
        Ok(())
    }
}

/// Linear border attenuation over `b` pixels (clamped to half of each side).
pub(crate) fn attenuate_border_px(m: &mut [f32], w: usize, h: usize, b: usize) {
    let b = b.min(w / 2).min(h / 2);
    for k in 0..b {
        let f = (k + 1) as f32 / (b + 1) as f32;
        for x in 0..w {
            m[k * w + x] *= f;
            m[(h - 1 - k) * w + x] *= f;
        }
        for y in 0..h {
            m[y * w + k] *= f;
            m[y * w + w - 1 - k] *= f;
        }
    }
}

/// Every second sample of every second row (`floor(w/2) x floor(h/2)`).
fn decimate(src: &[f32], w: usize, h: usize, pool: &mut Pool) -> (Vec<f32>, usize, usize) {
    // A 1-pixel side stays 1 (the toolkit's pyramids never go below 1x1).
    let (w2, h2) = ((w / 2).max(1), (h / 2).max(1));
    let mut out = pool.empty(w2 * h2);
    for y in 0..h2 {
        let row = &src[2 * y * w..2 * y * w + w];
        out.extend(row.iter().step_by(2).take(w2));
    }
    (out, w2, h2)
}

/// The carrier `(kx, ky)` of angle `theta` (radians per pixel along x and y), each rounded
/// to `f32` and set to exactly 0 below 1e-6: a carrier then depends on its own angle only,
/// and angles whose x components agree to `f32` precision (45 and 135 degrees) share their
/// row passes exactly, whichever set of angles is filtered.
fn carrier(theta: f32, k: f32) -> (f32, f32) {
    let dir = f64::from(theta) + std::f64::consts::FRAC_PI_2;
    let k = f64::from(k);
    let snap = |v: f64| if v.abs() < 1e-6 { 0.0 } else { v as f32 };
    (snap(k * dir.cos()), snap(k * dir.sin()))
}

/// `(cos, sin)` of `kf * (i - n / 2)` for `i` in `0..n` (phase origin at the center).
fn phase_table(kf: f32, n: usize) -> Vec<(f32, f32)> {
    let (k, c) = (f64::from(kf), (n / 2) as f64);
    (0..n)
        .map(|i| {
            let a = k * (i as f64 - c);
            (a.cos() as f32, a.sin() as f32)
        })
        .collect()
}

/// The row (x) passes of one level for the x carrier `kx`: `R[g L cos(kx x)]` and, unless
/// `kx` is 0, `R[g L sin(kx x)]`. The carrier factorises, `cos(kx x + ky y) = cos(kx x)
/// cos(ky y) - sin(kx x) sin(ky y)`, and the y factors are constant along a row, so these two
/// passes serve every angle with this `kx` ([`energy_from_rows`]).
struct RowPasses {
    rc: Vec<f32>,
    rs: Option<Vec<f32>>,
}

fn row_passes(
    src: &[f32],
    w: usize,
    h: usize,
    kx: f32,
    gain: f32,
    sc: &mut Scratch,
    pool: &mut Pool,
) -> RowPasses {
    let key = (kx.to_bits(), w);
    let col = pool.take_table(key, || phase_table(kx, w));
    let tmp = &mut sc.tmp;
    let mut pass = |sine: bool| {
        tmp.clear();
        for row in src.chunks_exact(w) {
            if sine {
                tmp.extend(row.iter().zip(&col).map(|(&v, &(_, s))| gain * v * s));
            } else {
                tmp.extend(row.iter().zip(&col).map(|(&v, &(c, _))| gain * v * c));
            }
        }
        // The row pass writes every sample.
        let mut out = pool.overwritten(w * h);
        separable_rows(tmp, w, h, &LOWPASS9, &mut out);
        out
    };
    let rc = pass(false);
    let rs = (kx != 0.0).then(|| pass(true));
    pool.give_table(key, col);
    RowPasses { rc, rs }
}

/// Buffers of the oriented filter, reused across the angles and levels of a frame.
#[derive(Default)]
pub(crate) struct Scratch {
    tmp: Vec<f32>,
    planes: Planes,
}

impl Scratch {
    /// Scratch for levels of at most `n` pixels, its buffers from `pool`.
    fn from_pool(pool: &mut Pool, n: usize) -> Self {
        Self {
            tmp: pool.empty(n),
            planes: Planes {
                re: pool.empty(n),
                im: pool.empty(n),
                // The column passes write every sample of these two.
                lr: pool.overwritten(n),
                li: pool.overwritten(n),
            },
        }
    }

    fn into_pool(self, pool: &mut Pool) {
        let Planes { re, im, lr, li } = self.planes;
        for v in [self.tmp, re, im, lr, li] {
            pool.give(v);
        }
    }
}

/// Scratch planes of [`energy_from_rows`], reused across the angles and levels of a frame.
#[derive(Default)]
struct Planes {
    re: Vec<f32>,
    im: Vec<f32>,
    lr: Vec<f32>,
    li: Vec<f32>,
}

/// The oriented energy for the y carrier `ky` from the row passes of its `kx`:
/// `re = cos(ky y) Rc - sin(ky y) Rs`, `im = sin(ky y) Rc + cos(ky y) Rs`, both column-passed,
/// `sqrt(re^2 + im^2)`, borders attenuated.
fn energy_from_rows(
    rows: &RowPasses,
    w: usize,
    h: usize,
    ky: f32,
    params: &OrientedParams,
    p: &mut Planes,
    pool: &mut Pool,
) -> Vec<f32> {
    let key = (ky.to_bits(), h);
    let tab = pool.take_table(key, || phase_table(ky, h));
    p.re.clear();
    p.im.clear();
    for (j, &(cy, sy)) in tab.iter().enumerate() {
        let c = &rows.rc[j * w..(j + 1) * w];
        match &rows.rs {
            Some(rs) => {
                let s = &rs[j * w..(j + 1) * w];
                p.re.extend(c.iter().zip(s).map(|(&a, &b)| cy * a - sy * b));
                p.im.extend(c.iter().zip(s).map(|(&a, &b)| sy * a + cy * b));
            }
            None => {
                p.re.extend(c.iter().map(|&a| cy * a));
                p.im.extend(c.iter().map(|&a| sy * a));
            }
        }
    }
    p.lr.resize(w * h, 0.0);
    p.li.resize(w * h, 0.0);
    separable_cols(&p.re, w, h, &LOWPASS9, &mut p.lr);
    separable_cols(&p.im, w, h, &LOWPASS9, &mut p.li);
    let mut out = pool.empty(w * h);
    out.extend(
        p.lr.iter()
            .zip(&p.li)
            .map(|(&a, &b)| (a * a + b * b).sqrt()),
    );
    attenuate_border_px(&mut out, w, h, params.border);
    pool.give_table(key, tab);
    out
}

/// Oriented energy of one (Laplacian) level at angle `theta` (radians), raw slices.
pub(crate) fn oriented_filter_raw(
    src: &[f32],
    w: usize,
    h: usize,
    theta: f32,
    params: &OrientedParams,
) -> Vec<f32> {
    let mut pool = Pool::default();
    oriented_angles_raw(
        src,
        w,
        h,
        &[theta],
        params,
        &mut Scratch::default(),
        &mut pool,
    )
    .pop()
    .expect("one angle")
}

/// Oriented energies of one level at each of `angles`, the row passes computed once per
/// distinct x carrier (5 row passes instead of 8 for the four orientations); every map is
/// bit for bit what [`oriented_filter_raw`] gives for its angle alone.
pub(crate) fn oriented_angles_raw(
    src: &[f32],
    w: usize,
    h: usize,
    angles: &[f32],
    params: &OrientedParams,
    sc: &mut Scratch,
    pool: &mut Pool,
) -> Vec<Vec<f32>> {
    let mut cache: Vec<(u32, RowPasses)> = Vec::new();
    let out = angles
        .iter()
        .map(|&t| {
            let (kx, ky) = carrier(t, params.carrier);
            let i = match cache.iter().position(|(b, _)| *b == kx.to_bits()) {
                Some(i) => i,
                None => {
                    let rows = row_passes(src, w, h, kx, params.gain, sc, pool);
                    cache.push((kx.to_bits(), rows));
                    cache.len() - 1
                }
            };
            energy_from_rows(&cache[i].1, w, h, ky, params, &mut sc.planes, pool)
        })
        .collect();
    for (_, r) in cache {
        pool.give(r.rc);
        if let Some(rs) = r.rs {
            pool.give(rs);
        }
    }
    out
}

/// Oriented energy of one map at angle `theta_rad` (see the module doc).
///
/// # Errors
/// [`VisionError::EmptyImage`], [`VisionError::NonFinite`], [`VisionError::InvalidParameter`].
///
/// # Example
/// ```
/// use beobot_vision::oriented::{oriented_filter, OrientedParams};
/// use beobot_vision::pyramid::FloatImage;
/// // Horizontal stripes of period 2.4 px (frequency 2.6 rad/px along y): strong at 0 deg,
/// // weak at 90 deg.
/// let img = FloatImage::from_fn(40, 40, |_, y| image::Luma([(2.6 * y as f32).cos()]));
/// let p = OrientedParams::default();
/// let h = oriented_filter(&img, 0.0, &p).unwrap();
/// let v = oriented_filter(&img, std::f32::consts::FRAC_PI_2, &p).unwrap();
/// assert!(h.get_pixel(20, 20)[0] > 10.0 * v.get_pixel(20, 20)[0]);
/// ```
pub fn oriented_filter(
    src: &FloatImage,
    theta_rad: f32,
    params: &OrientedParams,
) -> Result<FloatImage, VisionError> {
    check_image(src)?;
    params.validate()?;
    if !theta_rad.is_finite() {
        return Err(VisionError::InvalidParameter {
            name: "theta_rad",
            reason: "must be finite".into(),
        });
    }
    let (w, h) = (src.width() as usize, src.height() as usize);
    let out = oriented_filter_raw(src.as_raw(), w, h, theta_rad, params);
    Ok(FloatImage::from_raw(w as u32, h as u32, out).expect("size"))
}

/// Laplacian levels `from..levels` of `img` (9-tap binomial; INVT `buildPyrLaplacian`):
/// `G_0 = img`, `L_l = G_l - lowpass(G_l)`, `G_{l+1}` = every second sample of
/// `lowpass(G_l)`. Entries below `from` are `None`.
pub(crate) fn laplacian_levels(
    img: &[f32],
    w: usize,
    h: usize,
    from: usize,
    levels: usize,
    pool: &mut Pool,
) -> Vec<Option<FloatImage>> {
    let mut out = Vec::with_capacity(levels);
    let (mut g, mut gw, mut gh) = (pool.copy_of(img), w, h);
    for l in 0..levels {
        // Both passes write every sample.
        let mut lp = pool.overwritten(gw * gh);
        let mut rows = pool.overwritten(gw * gh);
        separable_rows(&g, gw, gh, &LOWPASS9, &mut rows);
        separable_cols(&rows, gw, gh, &LOWPASS9, &mut lp);
        pool.give(rows);
        if l >= from {
            let mut lap = pool.empty(gw * gh);
            lap.extend(g.iter().zip(&lp).map(|(a, b)| a - b));
            out.push(Some(
                FloatImage::from_raw(gw as u32, gh as u32, lap).expect("size"),
            ));
        } else {
            out.push(None);
        }
        if l + 1 < levels {
            let (next, nw, nh) = decimate(&lp, gw, gh, pool);
            pool.give(std::mem::replace(&mut g, next));
            (gw, gh) = (nw, nh);
        }
        pool.give(lp);
    }
    pool.give(g);
    out
}

/// The Laplacian pyramid of `img` with `levels` levels (9-tap binomial, see
/// [`oriented_pyramid_levels`]).
///
/// # Errors
/// [`VisionError::EmptyImage`], [`VisionError::NonFinite`]; [`VisionError::TooSmall`] when a
/// side is below `2^(levels - 1)`; [`VisionError::InvalidParameter`] for 0 or more than 24
/// levels.
///
/// # Example
/// ```
/// use beobot_vision::oriented::laplacian_pyramid;
/// use beobot_vision::pyramid::FloatImage;
/// // A constant image has no band-pass content at any level.
/// let img = FloatImage::from_pixel(32, 16, image::Luma([7.0]));
/// let l = laplacian_pyramid(&img, 3).unwrap();
/// assert_eq!(l[2].dimensions(), (8, 4));
/// assert!(l.iter().all(|m| m.as_raw().iter().all(|v| v.abs() < 1e-5)));
/// ```
pub fn laplacian_pyramid(img: &FloatImage, levels: usize) -> Result<Vec<FloatImage>, VisionError> {
    check_levels(img, levels)?;
    let (w, h) = (img.width() as usize, img.height() as usize);
    Ok(
        laplacian_levels(img.as_raw(), w, h, 0, levels, &mut Pool::default())
            .into_iter()
            .map(|l| l.expect("from 0"))
            .collect(),
    )
}

fn check_levels(img: &FloatImage, levels: usize) -> Result<(), VisionError> {
    check_image(img)?;
    crate::numeric::count_in("levels", levels, 1, 24)?;
    let m = min_size_for_levels(levels);
    if img.width() < m || img.height() < m {
        return Err(VisionError::TooSmall {
            width: img.width(),
            height: img.height(),
            min_width: m,
            min_height: m,
        });
    }
    Ok(())
}

/// Oriented energies of the levels `levels` (`from..end`; `None` below `from`) at the given
/// angles.
pub(crate) fn oriented_levels_raw(
    intensity: &[f32],
    (w, h): (usize, usize),
    levels: std::ops::Range<usize>,
    angles: &[f32],
    params: &OrientedParams,
    pool: &mut Pool,
) -> Vec<Option<Vec<FloatImage>>> {
    let mut sc = Scratch::from_pool(pool, w * h);
    let out = laplacian_levels(intensity, w, h, levels.start, levels.end, pool)
        .into_iter()
        .map(|lap| {
            lap.map(|l| {
                let (lw, lh) = (l.width() as usize, l.height() as usize);
                let maps = oriented_angles_raw(l.as_raw(), lw, lh, angles, params, &mut sc, pool)
                    .into_iter()
                    .map(|m| FloatImage::from_raw(lw as u32, lh as u32, m).expect("size"))
                    .collect();
                pool.give_image(l);
                maps
            })
        })
        .collect();
    sc.into_pool(pool);
    out
}

/// [`oriented_levels_raw`] with one rayon job per (level, angle); same results.
pub(crate) fn oriented_levels_par(
    intensity: &[f32],
    w: usize,
    h: usize,
    from: usize,
    levels: usize,
    angles: &[f32],
    params: &OrientedParams,
) -> Vec<Option<Vec<FloatImage>>> {
    use crate::par::prelude::*;
    let laps = laplacian_levels(intensity, w, h, from, levels, &mut Pool::default());
    let jobs: Vec<(usize, usize)> = laps
        .iter()
        .enumerate()
        .filter(|(_, l)| l.is_some())
        .flat_map(|(l, _)| (0..angles.len()).map(move |k| (l, k)))
        .collect();
    let maps: Vec<FloatImage> = jobs
        .par_iter()
        .map(|&(l, k)| {
            let lap = laps[l].as_ref().expect("filtered");
            let (lw, lh) = (lap.width() as usize, lap.height() as usize);
            let m = oriented_filter_raw(lap.as_raw(), lw, lh, angles[k], params);
            FloatImage::from_raw(lw as u32, lh as u32, m).expect("size")
        })
        .collect();
    let mut out: Vec<Option<Vec<FloatImage>>> = laps
        .iter()
        .map(|l| l.as_ref().map(|_| Vec::with_capacity(angles.len())))
        .collect();
    for ((l, _), m) in jobs.into_iter().zip(maps) {
        out[l].as_mut().expect("filtered").push(m);
    }
    out
}

/// The toolkit's oriented pyramid: `out[l][k]` is the oriented energy of Laplacian level `l`
/// at angle `k * pi / orientations`.
///
/// # Errors
/// As [`laplacian_pyramid`]; [`VisionError::InvalidParameter`] for bad parameters or
/// `orientations` outside `1..=64`.
///
/// # Example
/// ```
/// use beobot_vision::oriented::{oriented_pyramid_levels, OrientedParams};
/// use beobot_vision::pyramid::FloatImage;
/// let img = FloatImage::from_fn(64, 48, |x, _| image::Luma([(2.6 * x as f32).cos()]));
/// let o = oriented_pyramid_levels(&img, 3, 4, &OrientedParams::default()).unwrap();
/// assert_eq!((o.len(), o[0].len(), o[2][0].dimensions()), (3, 4, (16, 12)));
/// // Vertical stripes: the 90-degree map wins at level 0.
/// assert!(o[0][2].get_pixel(32, 24)[0] > 10.0 * o[0][0].get_pixel(32, 24)[0]);
/// ```
pub fn oriented_pyramid_levels(
    img: &FloatImage,
    levels: usize,
    orientations: usize,
    params: &OrientedParams,
) -> Result<Vec<Vec<FloatImage>>, VisionError> {
    check_levels(img, levels)?;
    params.validate()?;
    crate::numeric::count_in("orientations", orientations, 1, 64)?;
    let angles: Vec<f32> = (0..orientations)
        .map(|k| k as f32 * std::f32::consts::PI / orientations as f32)
        .collect();
    let (w, h) = (img.width() as usize, img.height() as usize);
    Ok(oriented_levels_raw(
        img.as_raw(),
        (w, h),
        0..levels,
        &angles,
        params,
        &mut Pool::default(),
    )
    .into_iter()
    .map(|l| l.expect("from 0"))
    .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Luma;

    #[test]
    fn lowpass9_sums_to_one_and_laplacian_of_constant_is_zero() {
        assert!((LOWPASS9.iter().sum::<f32>() - 1.0).abs() < 1e-7);
        let img = FloatImage::from_pixel(40, 30, Luma([3.0]));
        for l in laplacian_pyramid(&img, 3).unwrap() {
            assert!(l.as_raw().iter().all(|v| v.abs() < 1e-5));
        }
    }

    #[test]
    fn laplacian_of_impulse_is_hand_value() {
        // Impulse of 256 in the middle: lowpass gives 70*70/256 at the center, so the
        // Laplacian there is 256 - 19.140625.
        let mut img = FloatImage::new(21, 21);
        img.put_pixel(10, 10, Luma([256.0]));
        let l = laplacian_pyramid(&img, 1).unwrap();
        assert!((l[0].get_pixel(10, 10)[0] - (256.0 - 4900.0 / 256.0)).abs() < 1e-3);
    }

    #[test]
    fn carrier_frequency_selectivity() {
        let p = OrientedParams::default();
        // Stripes cos(k y) at the carrier: demodulation gives 1/2 at DC plus 1/2 at 2k
        // (aliased to 2k - 2 pi = -1.08 rad/px, passed by the low-pass with gain
        // cos(0.54)^8 = 0.29), so the energy is gain * |0.5 + 0.145 e^(i phi)|, in 3.55..6.45.
        let img = FloatImage::from_fn(48, 48, |_, y| Luma([(2.6 * y as f32).cos()]));
        let o = oriented_filter(&img, 0.0, &p).unwrap();
        let c = o.get_pixel(24, 24)[0];
        assert!((3.4..6.6).contains(&c), "{c}");
        // Far off the carrier (slow stripes) the energy is small.
        let slow = FloatImage::from_fn(48, 48, |_, y| Luma([(0.3 * y as f32).cos()]));
        let s = oriented_filter(&slow, 0.0, &p).unwrap().get_pixel(24, 24)[0];
        assert!(s < 0.1 * c, "{s} vs {c}");
        // Border attenuated: the corner is scaled by (1/6)^2.
        assert!(o.get_pixel(0, 0)[0] < 0.1 * c);
    }

    #[test]
    fn errors_are_typed() {
        let p = OrientedParams::default();
        assert!(oriented_filter(&FloatImage::new(0, 0), 0.0, &p).is_err());
        assert!(oriented_filter(&FloatImage::new(4, 4), f32::NAN, &p).is_err());
        let bad = OrientedParams {
            carrier: 0.0,
            ..OrientedParams::default()
        };
        assert!(oriented_filter(&FloatImage::new(4, 4), 0.0, &bad).is_err());
        assert!(matches!(
            laplacian_pyramid(&FloatImage::new(7, 64), 4),
            Err(VisionError::TooSmall { .. })
        ));
        assert!(oriented_pyramid_levels(&FloatImage::new(8, 8), 1, 0, &p).is_err());
    }
}

#[cfg(test)]
mod proptests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(32))]
        #[test]
        fn finite_nonnegative_and_scale_linear(w in 8u32..48, h in 8u32..48, seed in any::<u32>(), theta in 0.0f32..3.2) {
            let img = FloatImage::from_fn(w, h, |x, y| {
                let v = x.wrapping_mul(2_654_435_761) ^ y.wrapping_mul(40_503) ^ seed;
                image::Luma([(v % 256) as f32])
            });
            let p = OrientedParams::default();
            let a = oriented_filter(&img, theta, &p).unwrap();
            prop_assert!(a.as_raw().iter().all(|v| v.is_finite() && *v >= 0.0));
            // Energy is linear in the input: doubling the image doubles the output.
            let img2 = FloatImage::from_fn(w, h, |x, y| image::Luma([2.0 * img.get_pixel(x, y)[0]]));
            let b = oriented_filter(&img2, theta, &p).unwrap();
            for (x, y) in a.as_raw().iter().zip(b.as_raw()) {
                prop_assert!((2.0 * x - y).abs() <= 1e-3 * (1.0 + y.abs()));
            }
        }
    }
}
