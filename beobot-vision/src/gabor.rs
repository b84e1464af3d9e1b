//! Gabor kernels and oriented Gabor pyramids (Itti et al. 1998
//! orientation channel; the Gabor vanishing point of dissertation 4.2.2, eq. 4.1).
//!
//! Kernel, for a pixel offset `(x, y)` (x right, y **down**) and orientation `theta`:
//!
//! ```text
//! u = x cos(theta) + y sin(theta)          (along the wave vector)
//! v = -x sin(theta) + y cos(theta)         (along the stripes)
//! env(x, y) = exp(-u^2 / (2 sigma^2) - v^2 / (2 (sigma * elongation)^2)) / Z   (sum 1)
//! g(x, y) = env(x, y) * (exp(i omega u) - kappa),   omega = 2 pi / period
//! ```
//!
//! `kappa = sum(env * exp(i omega u))` makes the complex kernel zero-mean (the DC correction of
//! Kong et al. 2009), so flat regions give exactly 0. The even (real) part is the 0-degree
//! phase, the odd (imaginary) part the 90-degree phase; the response magnitude
//! `sqrt(even^2 + odd^2)` is the Gabor energy used by the orientation channel and the
//! vanishing-point voting. `theta` is the direction of the wave vector, measured from the +x
//! axis towards +y (clockwise on screen, since y points down): `theta = 0` responds to
//! vertical stripes/edges, `theta = pi/2` to horizontal ones. Orientation `k` of `n` is
//! `theta_k = k * pi / n` ([`GaborParams::angles_rad`]).
//!
//! Speed: with `elongation == 1` the envelope is separable, and `I * g = e^{-i omega u}
//! [G * (I e^{i omega u})] - kappa (G * I)` holds exactly, so the response costs three
//! separable blurs instead of one dense 2-D convolution; `G * I` is shared by all
//! orientations of a level. The carrier factorises as `e^{i omega x cos} e^{i omega y sin}`
//! and the second factor is constant along a row, so the row pass of the modulated image is
//! that factor times the row passes of `I cos` and `I sin` of the x carrier alone: `theta =
//! pi/2` reuses the row pass of `I` itself, and mirrored orientations (`k` and `n - k`, whose
//! x carriers are conjugate) share theirs (5 row passes per level instead of 9 for 4
//! orientations). Other elongations use the direct 2-D correlation. Both paths
//! treat borders the same way: taps outside the image are dropped, the envelope renormalized
//! over the remaining taps and `kappa` recomputed over them, so a constant image gives exactly
//! zero everywhere, borders included (in the separable path the border `kappa` factorises
//! into an x table times a y table).

mod separable;

#[cfg_attr(not(feature = "saliency"), allow(unused_imports))]
pub(crate) use separable::{Scratch, SeparableBank, carrier_groups};

use crate::VisionError;
use crate::pyramid::{
    FloatImage, Pyramid, PyramidParams, check_image, gaussian_pyramid, separable_filter_raw,
};

/// Parameters of the Gabor filter bank.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct GaborParams {
    /// Wavelength in pixels (of the level the filter runs on), in `[0.01, 1e6]`. Default 7
    /// (SaliencyToolbox `defaultGaborParams`, Walther & Koch 2006).
    pub period_px: f32,
    /// Envelope standard deviation across the stripes, pixels, in `[0.01, 1e6]` (below that
    /// `2σ²` underflows and the envelope turns NaN). Default 7/3 = 2.333.
    pub sigma_px: f32,
    /// Envelope elongation along the stripes (sigma_v / sigma_u), in `[0.01, 100]`. Default 1
    /// (fast separable path); Kong et al.'s vanishing-point kernel uses 2.
    pub elongation: f32,
    /// Kernel half-width in pixels (kernel is `2*half_size + 1` square), at most 64.
    /// Default 4 (9x9).
    pub half_size: usize,
    /// Number of orientations, evenly spaced over 180 degrees, in `1..=`
    /// [`MAX_ORIENTATIONS`] (each one is a full-size map per level). Default 4 (0, 45, 90,
    /// 135 degrees); the distributed benchmark of dissertation 2.5.2.2 uses 12.
    pub orientations: usize,
}

/// Largest accepted [`GaborParams::orientations`].
pub const MAX_ORIENTATIONS: usize = 64;

impl Default for GaborParams {
    fn default() -> Self {
        Self {
            period_px: 7.0,
            sigma_px: 7.0 / 3.0,
            elongation: 1.0,
            half_size: 4,
            orientations: 4,
        }
    }
}

impl GaborParams {
    /// The default bank with `n` orientations.
    #[must_use]
    pub fn with_orientations(mut self, n: usize) -> Self {
        self.orientations = n;
        self
    }

    /// Orientation angles `k * pi / n`, radians. At most [`MAX_ORIENTATIONS`] of them (the
    /// filters refuse larger counts, so this never allocates for an unchecked one).
    #[must_use]
    pub fn angles_rad(&self) -> Vec<f32> {
        (0..self.orientations.min(MAX_ORIENTATIONS))
            .map(|k| k as f32 * std::f32::consts::PI / self.orientations as f32)
            .collect()
    }

    /// Checks every field against the range its doc states.
    pub(crate) fn validate(&self) -> Result<(), VisionError> {
        use crate::numeric::{count_in, in_range};
        in_range("period_px", self.period_px, 0.01, 1e6)?;
        in_range("sigma_px", self.sigma_px, 0.01, 1e6)?;
        in_range("elongation", self.elongation, 0.01, 100.0)?;
        count_in("half_size", self.half_size, 0, 64)?;
        count_in("orientations", self.orientations, 1, MAX_ORIENTATIONS)?;
        Ok(())
    }

    fn omega(&self) -> f32 {
        2.0 * std::f32::consts::PI / self.period_px
    }

    /// The 1-D envelope (sum 1) used by the separable path.
    fn envelope_1d(&self) -> Vec<f32> {
        let r = self.half_size as i32;
        let s2 = 2.0 * self.sigma_px * self.sigma_px;
        let g: Vec<f32> = (-r..=r).map(|i| (-(i * i) as f32 / s2).exp()).collect();
        let sum: f32 = g.iter().sum();
        g.into_iter().map(|v| v / sum).collect()
    }
}

/// A sampled complex Gabor kernel (row-major, `size x size`, center at `(size/2, size/2)`).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct GaborKernel {
    /// Side length, `2 * half_size + 1`.
    pub size: usize,
    /// Orientation, radians.
    pub theta_rad: f32,
    /// Real part (even, cosine phase), zero-mean.
    pub even: Vec<f32>,
    /// Imaginary part (odd, sine phase), zero-mean.
    pub odd: Vec<f32>,
    /// Envelope (sum 1), kept for border renormalization.
    pub envelope: Vec<f32>,
    /// The DC correction `kappa` (real, imaginary) subtracted in `even`/`odd`.
    pub kappa: [f32; 2],
}

/// Samples the zero-mean complex Gabor kernel of the module docs.
///
/// # Errors
/// [`VisionError::InvalidParameter`] for a period, sigma, elongation, half size or
/// orientation count outside the ranges of [`GaborParams`].
///
/// # Example
/// ```
/// use beobot_vision::gabor::{gabor_kernel, GaborParams};
/// let k = gabor_kernel(0.0, &GaborParams::default()).unwrap();
/// assert_eq!(k.size, 9);
/// assert!(k.even.iter().sum::<f32>().abs() < 1e-6);
/// ```
pub fn gabor_kernel(theta_rad: f32, params: &GaborParams) -> Result<GaborKernel, VisionError> {
    params.validate()?;
    if !theta_rad.is_finite() {
        return Err(VisionError::NonFinite);
    }
    let r = params.half_size as i32;
    let size = 2 * params.half_size + 1;
    let (st, ct) = theta_rad.sin_cos();
    let su = 2.0 * params.sigma_px * params.sigma_px;
    let sv = su * params.elongation * params.elongation;
    let omega = params.omega();
    let mut env = Vec::with_capacity(size * size);
    let mut phase = Vec::with_capacity(size * size);
    for y in -r..=r {
        for x in -r..=r {
            let (x, y) = (x as f32, y as f32);
            let u = x * ct + y * st;
            let v = -x * st + y * ct;
            env.push((-u * u / su - v * v / sv).exp());
            phase.push(omega * u);
        }
    }
    let z: f32 = env.iter().sum();
    env.iter_mut().for_each(|e| *e /= z);
    let kr: f32 = env.iter().zip(&phase).map(|(e, p)| e * p.cos()).sum();
    let ki: f32 = env.iter().zip(&phase).map(|(e, p)| e * p.sin()).sum();
    let even = env
        .iter()
        .zip(&phase)
        .map(|(e, p)| e * (p.cos() - kr))
        .collect();
    let odd = env
        .iter()
        .zip(&phase)
        .map(|(e, p)| e * (p.sin() - ki))
        .collect();
    Ok(GaborKernel {
        size,
        theta_rad,
        even,
        odd,
        envelope: env,
        kappa: [kr, ki],
    })
}

/// Even and odd responses of one Gabor filter, same size as the input.
#[derive(Debug, Clone, PartialEq)]
pub struct GaborResponse {
    /// Real (cosine-phase) response.
    pub even: FloatImage,
    /// Imaginary (sine-phase) response.
    pub odd: FloatImage,
}

impl GaborResponse {
    /// `sqrt(even^2 + odd^2)` per pixel.
    #[must_use]
    pub fn magnitude(&self) -> FloatImage {
        let data = self
            .even
            .as_raw()
            .iter()
            .zip(self.odd.as_raw())
            .map(|(a, b)| (a * a + b * b).sqrt())
            .collect();
        FloatImage::from_raw(self.even.width(), self.even.height(), data).expect("same size")
    }
}

/// Complex Gabor response of `img` at orientation `theta_rad` (correlation with
/// [`gabor_kernel`]). Uses the separable path when `elongation == 1`.
///
/// # Errors
/// [`VisionError::EmptyImage`], [`VisionError::NonFinite`], [`VisionError::InvalidParameter`].
///
/// # Example
/// ```
/// use beobot_vision::gabor::{gabor_response, GaborParams};
/// use beobot_vision::pyramid::FloatImage;
/// // Vertical stripes of period 7 excite theta = 0 much more than theta = pi/2.
/// let img = FloatImage::from_fn(32, 32, |x, _| image::Luma([(x as f32 * 6.2832 / 7.0).cos()]));
/// let p = GaborParams::default();
/// let a = gabor_response(&img, 0.0, &p).unwrap().magnitude().get_pixel(16, 16)[0];
/// let b = gabor_response(&img, std::f32::consts::FRAC_PI_2, &p).unwrap().magnitude().get_pixel(16, 16)[0];
/// assert!(a > 10.0 * b);
/// ```
pub fn gabor_response(
    img: &FloatImage,
    theta_rad: f32,
    params: &GaborParams,
) -> Result<GaborResponse, VisionError> {
    params.validate()?;
    check_image(img)?;
    if !theta_rad.is_finite() {
        return Err(VisionError::NonFinite);
    }
    let (w, h) = (img.width() as usize, img.height() as usize);
    let (mut even, mut odd) = (vec![0.0; w * h], vec![0.0; w * h]);
    if params.elongation == 1.0 {
        let bank = SeparableBank::new(params);
        let mut scratch = Scratch::default();
        let mut blur_i = vec![0.0; w * h];
        separable_filter_raw(img.as_raw(), w, h, &bank.g1, &mut blur_i);
        bank.response(
            img.as_raw(),
            &blur_i,
            w,
            h,
            theta_rad,
            &mut scratch,
            &mut even,
            &mut odd,
        );
    } else {
        let k = gabor_kernel(theta_rad, params)?;
        direct_response(img.as_raw(), w, h, &k, &mut even, &mut odd);
    }
    let mk = |d| FloatImage::from_raw(w as u32, h as u32, d).expect("size");
    Ok(GaborResponse {
        even: mk(even),
        odd: mk(odd),
    })
}

/// Gabor energy (response magnitude) of `img` at `theta_rad`.
///
/// # Errors
/// As [`gabor_response`].
pub fn gabor_magnitude(
    img: &FloatImage,
    theta_rad: f32,
    params: &GaborParams,
) -> Result<FloatImage, VisionError> {
    Ok(gabor_response(img, theta_rad, params)?.magnitude())
}

/// Direct correlation with a dense kernel; envelope and `kappa` recomputed over the taps
/// inside the image.
fn direct_response(
    src: &[f32],
    w: usize,
    h: usize,
    k: &GaborKernel,
    even: &mut [f32],
    odd: &mut [f32],
) {
    let r = (k.size / 2) as isize;
    // env * cos and env * sin (the kernel before the DC correction).
    let ec: Vec<f32> = k
        .even
        .iter()
        .zip(&k.envelope)
        .map(|(e, v)| e + k.kappa[0] * v)
        .collect();
    let es: Vec<f32> = k
        .odd
        .iter()
        .zip(&k.envelope)
        .map(|(o, v)| o + k.kappa[1] * v)
        .collect();
    for y in 0..h as isize {
        for x in 0..w as isize {
            let (mut sc, mut ss, mut sv, mut kc, mut ks, mut wsum) =
                (0.0f32, 0.0, 0.0, 0.0, 0.0, 0.0);
            for dy in -r..=r {
                let sy = y + dy;
                if sy < 0 || sy >= h as isize {
                    continue;
                }
                for dx in -r..=r {
                    let sx = x + dx;
                    if sx < 0 || sx >= w as isize {
                        continue;
                    }
                    let ki = ((dy + r) as usize) * k.size + (dx + r) as usize;
                    let v = src[sy as usize * w + sx as usize];
                    sc += ec[ki] * v;
                    ss += es[ki] * v;
                    sv += k.envelope[ki] * v;
                    kc += ec[ki];
                    ks += es[ki];
                    wsum += k.envelope[ki];
                }
            }
            let i = y as usize * w + x as usize;
            let (kc, ks, sv) = (kc / wsum, ks / wsum, sv / wsum);
            even[i] = sc / wsum - kc * sv;
            odd[i] = ss / wsum - ks * sv;
        }
    }
}

/// Oriented Gabor pyramid: `levels[l][k]` is the Gabor energy of pyramid level `l` at
/// orientation `angles_rad[k]`.
#[derive(Debug, Clone, PartialEq)]
pub struct OrientedPyramid {
    /// Orientation angles, radians (`k * pi / n`).
    pub angles_rad: Vec<f32>,
    /// Maps per level, then per orientation.
    pub levels: Vec<Vec<FloatImage>>,
}

impl OrientedPyramid {
    /// The map of level `level` at orientation index `orientation`. Panics when out of range.
    #[must_use]
    pub fn map(&self, level: usize, orientation: usize) -> &FloatImage {
        &self.levels[level][orientation]
    }
}

/// Applies the Gabor bank to every level of an existing Gaussian pyramid (the SaliencyToolbox
/// construction: the filter has the same size in pixels at every level, so its spatial
/// frequency halves with each level).
///
/// # Errors
/// [`VisionError::InvalidParameter`] for bad Gabor parameters; [`VisionError::NonFinite`].
///
/// # Example
/// ```
/// use beobot_vision::gabor::{oriented_pyramid, GaborParams};
/// use beobot_vision::pyramid::{gaussian_pyramid, FloatImage, PyramidParams};
/// let img = FloatImage::from_fn(64, 48, |x, y| image::Luma([((x / 4 + y / 4) % 2) as f32]));
/// let pyr = gaussian_pyramid(&img, &PyramidParams::binomial5(3)).unwrap();
/// let opyr = oriented_pyramid(&pyr, &GaborParams::default()).unwrap();
/// assert_eq!((opyr.levels.len(), opyr.levels[0].len()), (3, 4));
/// assert_eq!(opyr.map(2, 3).dimensions(), (16, 12));
/// ```
pub fn oriented_pyramid(
    pyr: &Pyramid,
    params: &GaborParams,
) -> Result<OrientedPyramid, VisionError> {
    params.validate()?;
    let angles = params.angles_rad();
    let mut levels = Vec::with_capacity(pyr.len());
    if params.elongation == 1.0 {
        let bank = SeparableBank::new(params);
        let mut s = Scratch::default();
        for l in &pyr.levels {
            check_image(l)?;
            let (w, h) = (l.width() as usize, l.height() as usize);
            let maps = bank.magnitudes(l.as_raw(), w, h, angles.len(), &mut s);
            levels.push(
                maps.into_iter()
                    .map(|m| FloatImage::from_raw(w as u32, h as u32, m).expect("size"))
                    .collect(),
            );
        }
    } else {
        for l in &pyr.levels {
            let mut per = Vec::with_capacity(angles.len());
            for &t in &angles {
                per.push(gabor_magnitude(l, t, params)?);
            }
            levels.push(per);
        }
    }
    Ok(OrientedPyramid {
        angles_rad: angles,
        levels,
    })
}

/// Builds the Gaussian pyramid of `img` and its oriented Gabor pyramid in one call (e.g. the
/// 4 orientations x 3 scales of the Gabor vanishing point, eq. 4.1:
/// `gabor_pyramid(&gray, &PyramidParams::binomial5(3), &GaborParams::default())`).
///
/// # Errors
/// As [`gaussian_pyramid`] and [`oriented_pyramid`].
pub fn gabor_pyramid(
    img: &FloatImage,
    pyramid: &PyramidParams,
    params: &GaborParams,
) -> Result<OrientedPyramid, VisionError> {
    params.validate()?;
    let pyr = gaussian_pyramid(img, pyramid)?;
    oriented_pyramid(&pyr, params)
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Luma;
    use std::f32::consts::PI;

    fn stripes(w: u32, h: u32, theta: f32, period: f32) -> FloatImage {
        let (s, c) = theta.sin_cos();
        FloatImage::from_fn(w, h, |x, y| {
            Luma([100.0 + 50.0 * (2.0 * PI / period * (x as f32 * c + y as f32 * s)).cos()])
        })
    }

    #[test]
    fn kernel_is_zero_mean_and_symmetric() {
        let p = GaborParams::default();
        for t in p.angles_rad() {
            let k = gabor_kernel(t, &p).unwrap();
            assert!(k.even.iter().sum::<f32>().abs() < 1e-6);
            assert!(k.odd.iter().sum::<f32>().abs() < 1e-6);
            // Even part symmetric, odd part antisymmetric about the center.
            let n = k.size * k.size;
            for i in 0..n {
                assert!((k.even[i] - k.even[n - 1 - i]).abs() < 1e-6);
                assert!((k.odd[i] + k.odd[n - 1 - i]).abs() < 1e-6);
            }
        }
        // theta = 0: the center row's odd part follows sin(omega x) * env: zero at x = 0.
        let k = gabor_kernel(0.0, &p).unwrap();
        assert!(k.odd[4 * 9 + 4].abs() < 1e-7);
    }

    #[test]
    fn constant_image_gives_zero() {
        let img = FloatImage::from_pixel(20, 20, Luma([77.0]));
        let m = gabor_magnitude(&img, PI / 4.0, &GaborParams::default()).unwrap();
        // Zero everywhere, borders included (only rounding).
        assert!(m.as_raw().iter().all(|&v| v < 1e-3));
        let p = GaborParams {
            elongation: 2.0,
            ..GaborParams::default()
        };
        let m = gabor_magnitude(&img, 0.7, &p).unwrap();
        assert!(m.as_raw().iter().all(|&v| v < 1e-3));
    }

    #[test]
    fn separable_path_matches_direct() {
        let img = FloatImage::from_fn(30, 24, |x, y| Luma([((x * 7 + y * 13) % 17) as f32]));
        let p = GaborParams::default();
        for t in [0.0, PI / 4.0, 0.3] {
            let fast = gabor_response(&img, t, &p).unwrap();
            let k = gabor_kernel(t, &p).unwrap();
            let (mut e, mut o) = (vec![0.0; 30 * 24], vec![0.0; 30 * 24]);
            direct_response(img.as_raw(), 30, 24, &k, &mut e, &mut o);
            for y in 0..24 {
                for x in 0..30 {
                    let i = y * 30 + x;
                    assert!(
                        (fast.even.as_raw()[i] - e[i]).abs() < 1e-3,
                        "even at {x},{y}"
                    );
                    assert!((fast.odd.as_raw()[i] - o[i]).abs() < 1e-3, "odd at {x},{y}");
                }
            }
        }
    }

    #[test]
    fn prefers_matching_orientation() {
        let p = GaborParams::default().with_orientations(8);
        for (k, &t) in p.angles_rad().iter().enumerate() {
            let img = stripes(40, 40, t, 7.0);
            let pyr = Pyramid { levels: vec![img] };
            let op = oriented_pyramid(&pyr, &p).unwrap();
            let best = (0..8)
                .max_by(|&a, &b| {
                    op.map(0, a).get_pixel(20, 20)[0].total_cmp(&op.map(0, b).get_pixel(20, 20)[0])
                })
                .unwrap();
            assert_eq!(best, k);
        }
    }

    #[test]
    fn elongated_kernel_uses_direct_path() {
        let p = GaborParams {
            elongation: 2.0,
            ..GaborParams::default()
        };
        let img = stripes(24, 24, PI / 2.0, 7.0);
        let a = gabor_magnitude(&img, PI / 2.0, &p)
            .unwrap()
            .get_pixel(12, 12)[0];
        let b = gabor_magnitude(&img, 0.0, &p).unwrap().get_pixel(12, 12)[0];
        assert!(a > 10.0 * b, "{a} vs {b}");
    }

    #[test]
    fn bad_params() {
        let img = FloatImage::new(4, 4);
        let p = GaborParams {
            period_px: 0.0,
            ..GaborParams::default()
        };
        assert!(matches!(
            gabor_magnitude(&img, 0.0, &p),
            Err(VisionError::InvalidParameter { .. })
        ));
        let p = GaborParams::default().with_orientations(0);
        assert!(gabor_pyramid(&img, &PyramidParams::binomial5(1), &p).is_err());
        assert!(matches!(
            gabor_magnitude(&FloatImage::new(0, 3), 0.0, &GaborParams::default()),
            Err(VisionError::EmptyImage { .. })
        ));
    }
}

#[cfg(test)]
mod proptests {
    use super::*;
    use image::Luma;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn magnitude_finite_nonnegative(w in 0u32..24, h in 0u32..24, n in 1usize..13, seed in any::<u32>()) {
            let img = FloatImage::from_fn(w, h, |x, y| Luma([((x * 31 + y * 17 + seed) % 255) as f32]));
            let p = GaborParams::default().with_orientations(n);
            for t in p.angles_rad() {
                match gabor_magnitude(&img, t, &p) {
                    Ok(m) => for &v in m.as_raw() { prop_assert!(v.is_finite() && v >= 0.0); },
                    Err(e) => { let ok = matches!(e, VisionError::EmptyImage { .. }); prop_assert!(ok); }
                }
            }
        }
    }
}
