//! Siagian-Itti gist (PAMI 2007) as INVT computes it for Beobot (dissertation 5.2.1), and its
//! PCA + ICA reduction.
//!
//! 34 sub-channel maps, each split into a 4x4 grid whose cell means are the features
//! (row-major): orientation 4 angles x 4 oriented-pyramid levels (raw oriented energy, no
//! center-surround; index `level * 4 + angle`), then the 6 raw center-surround maps of RG, BY
//! and intensity (sub-channel offsets 16, 22 and 28) — 34 x 16 = 544 values. With `n`
//! orientations the length is `(4 n + 18) * 16`.
//!
//! The gist reuses the pyramids and center-surround maps of the saliency computation
//! ([`gist_from_maps`]), as the dissertation stresses. The 544 values are reduced to 80 by
//! PCA followed by ICA ([`PcaIca`]: FastICA of Hyvärinen & Oja 2000 on the whitened PCA
//! output), the reduction Siagian & Itti 2007 feed to the segment classifier.

use image::RgbImage;

use crate::VisionError;
use crate::pyramid::FloatImage;
use crate::saliency::{SaliencyMaps, SaliencyParams, SubChannel, saliency_maps};

/// Gist length with the default 4 orientations.
pub const GIST_LEN: usize = 544;

/// Means of the map over a `4 x 4` grid, row-major. Cell `i` along an axis of length `n` spans
/// `floor(i n / 4) .. max(floor((i + 1) n / 4), floor(i n / 4) + 1)` (at least one pixel, so
/// maps smaller than 4 px repeat cells).
///
/// # Example
/// ```
/// use beobot_vision::gist::grid_means;
/// let m = beobot_vision::pyramid::FloatImage::from_fn(8, 4, |x, _| image::Luma([x as f32]));
/// let g = grid_means(&m);
/// assert_eq!(&g[..4], &[0.5, 2.5, 4.5, 6.5]);
/// ```
#[must_use]
pub fn grid_means(map: &FloatImage) -> [f32; 16] {
    let (w, h) = (map.width() as usize, map.height() as usize);
    let mut out = [0.0f32; 16];
    if w == 0 || h == 0 {
        return out;
    }
    let span = |i: usize, n: usize| {
        let a = i * n / 4;
        let b = ((i + 1) * n / 4).max(a + 1).min(n);
        (a.min(n - 1), b)
    };
    let data = map.as_raw();
    for gy in 0..4 {
        let (y0, y1) = span(gy, h);
        for gx in 0..4 {
            let (x0, x1) = span(gx, w);
            let mut s = 0.0f64;
            for y in y0..y1 {
                // f32 within a row (eight lanes, vectorises), f64 across rows.
                s += f64::from(lane_sum(&data[y * w + x0..y * w + x1]));
            }
            out[gy * 4 + gx] = (s / ((y1 - y0) * (x1 - x0)) as f64) as f32;
        }
    }
    out
}

/// Sum of a slice in eight independent lanes (a sequential f32 sum is bound by the add
/// latency; this one vectorises).
fn lane_sum(v: &[f32]) -> f32 {
    let mut acc = [0.0f32; 8];
    let chunks = v.chunks_exact(8);
    let tail: f32 = chunks.remainder().iter().sum();
    for c in chunks {
        for i in 0..8 {
            acc[i] += c[i];
        }
    }
    acc.iter().sum::<f32>() + tail
}

/// The gist vector from already computed saliency maps (no extra filtering).
#[must_use]
pub fn gist_from_maps(maps: &SaliencyMaps) -> Vec<f32> {
    let n_or = maps.gist_orientation.first().map_or(0, Vec::len);
    let mut out = Vec::with_capacity((4 * n_or + 18) * 16);
    for level in &maps.gist_orientation {
        for m in level {
            out.extend_from_slice(&grid_means(m));
        }
    }
    for want in [
        SubChannel::RedGreen,
        SubChannel::BlueYellow,
        SubChannel::Intensity,
    ] {
        if let Some(c) = maps.channels.iter().find(|c| c.channel == want) {
            for m in &c.raw_cs {
                out.extend_from_slice(&grid_means(m));
            }
        }
    }
    out
}

/// Computes the saliency maps of `img` and returns its gist.
///
/// # Errors
/// As [`saliency_maps`].
///
/// # Example
/// ```
/// use beobot_vision::gist::{gist, GIST_LEN};
/// use beobot_vision::saliency::SaliencyParams;
/// let img = image::RgbImage::from_pixel(160, 120, image::Rgb([200, 10, 10]));
/// let g = gist(&img, &SaliencyParams::default()).unwrap();
/// assert_eq!(g.len(), GIST_LEN);
/// ```
pub fn gist(img: &RgbImage, params: &SaliencyParams) -> Result<Vec<f32>, VisionError> {
    Ok(gist_from_maps(&saliency_maps(img, params)?))
}

/// Largest sample dimension [`Pca::fit`] accepts: its covariance is `d × d` f64 values (128 MiB
/// at this bound; the gist vector has 544 entries).
pub const MAX_DIMENSION: usize = 4096;

/// A PCA projection fitted on training gists (the first step of the PCA + ICA reduction,
/// [`PcaIca`]).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Pca {
    /// Mean of the training vectors.
    pub mean: Vec<f64>,
    /// Principal axes, one row of `mean.len()` values each, by decreasing variance.
    pub components: Vec<Vec<f64>>,
    /// Variance along each axis.
    pub variances: Vec<f64>,
}

impl Pca {
    /// Fits `k` components on `samples` (all the same length) via the eigen-decomposition of
    /// their covariance (faer).
    ///
    /// # Errors
    /// [`VisionError::InvalidParameter`] for fewer than 2 samples, `k == 0`, `k` above the
    /// dimension, a dimension above [`MAX_DIMENSION`] or a failed decomposition; [`VisionError::SizeMismatch`] for ragged samples;
    /// [`VisionError::NonFinite`].
    ///
    /// # Example
    /// ```
    /// use beobot_vision::gist::Pca;
    /// // Points on the line y = 2x: one component carries all variance.
    /// let s: Vec<Vec<f32>> = (0..5).map(|i| vec![i as f32, 2.0 * i as f32]).collect();
    /// let pca = Pca::fit(&s, 1).unwrap();
    /// let axis = &pca.components[0];
    /// assert!((axis[1] / axis[0] - 2.0).abs() < 1e-9);
    /// assert!((pca.transform(&[2.0, 4.0]).unwrap()[0]).abs() < 1e-6); // the mean
    /// ```
    pub fn fit(samples: &[Vec<f32>], k: usize) -> Result<Self, VisionError> {
        let bad = |reason: String| VisionError::InvalidParameter {
            name: "samples",
            reason,
        };
        if samples.len() < 2 {
            return Err(bad("need at least 2 samples".into()));
        }
        let d = samples[0].len();
        if d > MAX_DIMENSION {
            return Err(bad(format!(
                "dimension {d} above {MAX_DIMENSION} (the covariance is d x d)"
            )));
        }
        if k == 0 || k > d {
            return Err(VisionError::InvalidParameter {
                name: "k",
                reason: format!("need 1 <= k <= {d}, got {k}"),
            });
        }
        check_samples(samples, d)?;
        let n = samples.len() as f64;
        let mut mean = vec![0.0f64; d];
        for s in samples {
            for (m, &v) in mean.iter_mut().zip(s) {
                *m += f64::from(v) / n;
            }
        }
        let x =
            faer::Mat::<f64>::from_fn(samples.len(), d, |i, j| f64::from(samples[i][j]) - mean[j]);
        let cov = x.transpose() * &x * faer::Scale(1.0 / (n - 1.0));
        let eig = cov
            .self_adjoint_eigen(faer::Side::Lower)
            .map_err(|e| bad(format!("eigen-decomposition failed: {e:?}")))?;
        let u = eig.U();
        let s = eig.S().column_vector();
        // Eigenvalues ascend: take the last k, largest first.
        let (mut components, mut variances) = (Vec::with_capacity(k), Vec::with_capacity(k));
        for c in (d - k..d).rev() {
            let mut axis: Vec<f64> = (0..d).map(|r| u[(r, c)]).collect();
            // Sign convention: largest-magnitude entry positive, for reproducible output.
            let big = axis
                .iter()
                .copied()
                .fold(0.0f64, |a, v| if v.abs() > a.abs() { v } else { a });
            if big < 0.0 {
                axis.iter_mut().for_each(|v| *v = -*v);
            }
            components.push(axis);
            variances.push(s[c].max(0.0));
        }
        Ok(Self {
            mean,
            components,
            variances,
        })
    }

    /// Projects `v` onto the components: `(v - mean) . axis_i`.
    ///
    /// # Errors
    /// [`VisionError::SizeMismatch`] when `v` has the wrong length.
    pub fn transform(&self, v: &[f32]) -> Result<Vec<f32>, VisionError> {
        if v.len() != self.mean.len() {
            return Err(VisionError::SizeMismatch {
                expected: (self.mean.len() as u32, 1),
                actual: (v.len() as u32, 1),
            });
        }
        Ok(self
            .components
            .iter()
            .map(|a| {
                a.iter()
                    .zip(v.iter().zip(&self.mean))
                    .map(|(a, (&x, m))| a * (f64::from(x) - m))
                    .sum::<f64>() as f32
            })
            .collect())
    }
}

/// Parameters of the FastICA step of [`PcaIca::fit`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct IcaParams {
    /// Most fixed-point iterations (1..=[`MAX_ICA_ITERATIONS`]). Default 400.
    pub max_iterations: usize,
    /// Convergence: stop once every unmixing row turns by less than this,
    /// `max_i (1 - |w_i . w_i_old|) < tolerance` (finite, in `(0, 1)`). Default 1e-7.
    pub tolerance: f64,
    /// Seed of the random initial unmixing matrix.
    pub seed: u64,
}

/// Largest accepted [`IcaParams::max_iterations`].
pub const MAX_ICA_ITERATIONS: usize = 100_000;

impl Default for IcaParams {
    fn default() -> Self {
        Self {
            max_iterations: 400,
            tolerance: 1e-7,
            seed: 0,
        }
    }
}

/// PCA to `k` dimensions, whitening, then symmetric FastICA (Hyvärinen & Oja 2000,
/// non-linearity `tanh`, the log-cosh contrast) on the whitened values: the PCA + ICA
/// reduction of the gist (Siagian & Itti 2007; INVT `setupPcaIcaMatrix`, 544 to 80). The
/// result is one `k x d` matrix applied to `v - mean`, as the toolkit stores it.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PcaIca {
    /// The PCA step (its components are the whitening axes).
    pub pca: Pca,
    /// Combined matrix `W diag(1 / sqrt(variance)) P`, `k` rows of `d` values.
    pub matrix: Vec<Vec<f64>>,
    /// Fixed-point iterations run.
    pub iterations: usize,
    /// Whether FastICA converged within `max_iterations`.
    pub converged: bool,
}

impl PcaIca {
    /// Fits PCA to `k` components, whitens, and runs FastICA on the result.
    ///
    /// # Errors
    /// As [`Pca::fit`]; [`VisionError::InvalidParameter`] when a kept component has no
    /// variance (`k` above the rank of the samples) or for parameters out of range.
    ///
    /// # Example
    /// ```
    /// use beobot_vision::gist::{IcaParams, PcaIca};
    /// // Two independent uniform-like sources, mixed.
    /// let s: Vec<Vec<f32>> = (0..400)
    ///     .map(|i| {
    ///         let (a, b) = ((i % 17) as f32 - 8.0, ((i * 7) % 23) as f32 - 11.0);
    ///         vec![a + 0.5 * b, 0.3 * a - b]
    ///     })
    ///     .collect();
    /// let ica = PcaIca::fit(&s, 2, &IcaParams::default()).unwrap();
    /// assert!(ica.converged);
    /// assert_eq!(ica.transform(&s[0]).unwrap().len(), 2);
    /// ```
    pub fn fit(samples: &[Vec<f32>], k: usize, params: &IcaParams) -> Result<Self, VisionError> {
        crate::numeric::count_in(
            "max_iterations",
            params.max_iterations,
            1,
            MAX_ICA_ITERATIONS,
        )?;
        crate::numeric::in_range("tolerance", params.tolerance, 1e-15, 0.999)?;
        let pca = Pca::fit(samples, k)?;
        let top = pca.variances[0];
        if pca
            .variances
            .iter()
            .any(|&v| v.is_nan() || v <= 1e-12 * top.max(1e-300))
        {
            return Err(VisionError::InvalidParameter {
                name: "k",
                reason: format!("{k} components exceed the rank of the samples"),
            });
        }
        let n = samples.len();
        // Whitened PCA output, n x k.
        let z = faer::Mat::<f64>::from_fn(n, k, |i, j| {
            let a = &pca.components[j];
            let p: f64 = a
                .iter()
                .zip(samples[i].iter().zip(&pca.mean))
                .map(|(a, (&x, m))| a * (f64::from(x) - m))
                .sum();
            p / pca.variances[j].sqrt()
        });
        let (w, iterations, converged) = fast_ica(&z, params)?;
        let d = pca.mean.len();
        let matrix = (0..k)
            .map(|r| {
                (0..d)
                    .map(|c| {
                        (0..k)
                            .map(|j| w[(r, j)] * pca.components[j][c] / pca.variances[j].sqrt())
                            .sum()
                    })
                    .collect()
            })
            .collect();
        Ok(Self {
            pca,
            matrix,
            iterations,
            converged,
        })
    }

    /// The `k` independent components of `v`: `matrix (v - mean)`.
    ///
    /// # Errors
    /// [`VisionError::SizeMismatch`] when `v` has the wrong length.
    pub fn transform(&self, v: &[f32]) -> Result<Vec<f32>, VisionError> {
        if v.len() != self.pca.mean.len() {
            return Err(VisionError::SizeMismatch {
                expected: (self.pca.mean.len() as u32, 1),
                actual: (v.len() as u32, 1),
            });
        }
        Ok(self
            .matrix
            .iter()
            .map(|row| {
                row.iter()
                    .zip(v.iter().zip(&self.pca.mean))
                    .map(|(a, (&x, m))| a * (f64::from(x) - m))
                    .sum::<f64>() as f32
            })
            .collect())
    }
}

/// `(W W^T)^(-1/2) W` (symmetric decorrelation).
fn sym_decorrelate(w: &faer::Mat<f64>) -> Result<faer::Mat<f64>, VisionError> {
    let wwt = w * w.transpose();
    let eig =
        wwt.self_adjoint_eigen(faer::Side::Lower)
            .map_err(|e| VisionError::InvalidParameter {
                name: "samples",
                reason: format!("eigen-decomposition failed: {e:?}"),
            })?;
    let (u, s) = (eig.U(), eig.S().column_vector());
    let k = w.nrows();
    let inv_sqrt = faer::Mat::<f64>::from_fn(k, k, |i, j| {
        (0..k)
            .map(|c| u[(i, c)] * u[(j, c)] / s[c].max(1e-300).sqrt())
            .sum()
    });
    Ok(&inv_sqrt * w)
}

/// Symmetric FastICA on whitened data `z` (n x k); returns the unmixing matrix (rows are
/// the components), the iterations run and whether it converged.
fn fast_ica(
    z: &faer::Mat<f64>,
    params: &IcaParams,
) -> Result<(faer::Mat<f64>, usize, bool), VisionError> {
    use rand::{RngExt, SeedableRng};
    let (n, k) = (z.nrows(), z.ncols());
    let mut rng = rand::rngs::StdRng::seed_from_u64(params.seed);
    let w0 = faer::Mat::<f64>::from_fn(k, k, |_, _| rng.random_range(-1.0..1.0));
    let mut w = sym_decorrelate(&w0)?;
    for it in 1..=params.max_iterations {
        let y = z * w.transpose(); // n x k
        let g = faer::Mat::<f64>::from_fn(n, k, |i, j| y[(i, j)].tanh());
        let gz = g.transpose() * z; // k x k
        let mean_dg: Vec<f64> = (0..k)
            .map(|j| (0..n).map(|i| 1.0 - g[(i, j)] * g[(i, j)]).sum::<f64>() / n as f64)
            .collect();
        let next =
            faer::Mat::<f64>::from_fn(k, k, |i, j| gz[(i, j)] / n as f64 - mean_dg[i] * w[(i, j)]);
        let next = sym_decorrelate(&next)?;
        let change = (0..k)
            .map(|i| {
                let dot: f64 = (0..k).map(|j| next[(i, j)] * w[(i, j)]).sum();
                1.0 - dot.abs()
            })
            .fold(0.0f64, f64::max);
        w = next;
        if change < params.tolerance {
            return Ok((w, it, true));
        }
    }
    Ok((w, params.max_iterations, false))
}

/// Every training sample has `d` values, all finite (the inputs of the gist PCA and of the
/// segment classifier).
pub(crate) fn check_samples(samples: &[Vec<f32>], d: usize) -> Result<(), VisionError> {
    for s in samples {
        if s.len() != d {
            return Err(VisionError::SizeMismatch {
                expected: (d as u32, 1),
                actual: (s.len() as u32, 1),
            });
        }
        if s.iter().any(|v| !v.is_finite()) {
            return Err(VisionError::NonFinite);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgb;

    #[test]
    fn constant_image_gist() {
        // A flat image: Gabor energy is exactly DC-free, every center-surround map is 0, so
        // the gist is 0 everywhere (to rounding).
        let img = RgbImage::from_pixel(160, 120, Rgb([120, 60, 30]));
        let g = gist(&img, &SaliencyParams::default()).unwrap();
        assert_eq!(g.len(), GIST_LEN);
        assert!(
            g.iter().all(|v| v.abs() < 1e-3),
            "{:?}",
            g.iter().fold(0.0f32, |a, v| a.max(v.abs()))
        );
    }

    #[test]
    fn layout_puts_intensity_last() {
        // Left half black, right half white: intensity CS maps are non-zero only near the
        // edge (columns 1 and 2 of the grid), the color blocks stay 0 (grey has no color).
        let img = RgbImage::from_fn(160, 120, |x, _| {
            if x < 80 {
                Rgb([0, 0, 0])
            } else {
                Rgb([200, 200, 200])
            }
        });
        let g = gist(&img, &SaliencyParams::default()).unwrap();
        assert!(g[16 * 16..28 * 16].iter().all(|&v| v == 0.0), "color block");
        let i0 = &g[28 * 16..29 * 16]; // intensity, c = 0, delta = 3
        assert!(i0[1] > 1.0 && i0[2] > 1.0);
        assert!(i0[1] > 4.0 * i0[0]);
    }

    #[test]
    fn grid_means_small_maps() {
        let m = FloatImage::from_raw(2, 1, vec![1.0, 3.0]).unwrap();
        assert_eq!(
            grid_means(&m),
            [
                1.0, 1.0, 3.0, 3.0, 1.0, 1.0, 3.0, 3.0, 1.0, 1.0, 3.0, 3.0, 1.0, 1.0, 3.0, 3.0
            ]
        );
    }

    #[test]
    fn pca_roundtrip_and_errors() {
        let s: Vec<Vec<f32>> = (0..20)
            .map(|i| vec![i as f32, (i % 3) as f32, 1.0])
            .collect();
        let p = Pca::fit(&s, 2).unwrap();
        assert!(p.variances[0] >= p.variances[1]);
        assert_eq!(p.transform(&s[0]).unwrap().len(), 2);
        assert!(p.transform(&[1.0]).is_err());
        assert!(Pca::fit(&s[..1], 1).is_err());
        assert!(Pca::fit(&s, 4).is_err());
        #[cfg(feature = "serde")]
        {
            let j = serde_json::to_string(&p).unwrap();
            assert_eq!(serde_json::from_str::<Pca>(&j).unwrap(), p);
        }
    }
}

#[cfg(test)]
mod ica_tests {
    use super::*;

    fn corr(a: &[f64], b: &[f64]) -> f64 {
        let n = a.len() as f64;
        let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
        let (mut ab, mut aa, mut bb) = (0.0, 0.0, 0.0);
        for (x, y) in a.iter().zip(b) {
            ab += (x - ma) * (y - mb);
            aa += (x - ma).powi(2);
            bb += (y - mb).powi(2);
        }
        ab / (aa * bb).sqrt()
    }

    /// Three known non-Gaussian sources (sine, square wave, sawtooth), mixed into `d`
    /// observations by a fixed matrix; FastICA must recover each source up to sign and order.
    fn recovers(d: usize, mixing: &[[f64; 3]]) {
        let n = 2000;
        let src: Vec<[f64; 3]> = (0..n)
            .map(|i| {
                let t = i as f64;
                [
                    (t * 0.031).sin(),
                    if (t * 0.013).sin() >= 0.0 { 1.0 } else { -1.0 },
                    ((t * 0.0071) % 1.0) * 2.0 - 1.0,
                ]
            })
            .collect();
        let obs: Vec<Vec<f32>> = src
            .iter()
            .map(|s| {
                (0..d)
                    .map(|r| (0..3).map(|c| mixing[r][c] * s[c]).sum::<f64>() as f32)
                    .collect()
            })
            .collect();
        let ica = PcaIca::fit(&obs, 3, &IcaParams::default()).unwrap();
        assert!(ica.converged, "{} iterations", ica.iterations);
        let out: Vec<Vec<f32>> = obs.iter().map(|o| ica.transform(o).unwrap()).collect();
        let mut used = [false; 3];
        for c in 0..3 {
            let s: Vec<f64> = src.iter().map(|v| v[c]).collect();
            let (best, r) = (0..3)
                .map(|j| {
                    let y: Vec<f64> = out.iter().map(|v| f64::from(v[j])).collect();
                    (j, corr(&s, &y).abs())
                })
                .fold((0, 0.0), |b, x| if x.1 > b.1 { x } else { b });
            assert!(r > 0.98, "source {c}: best |corr| {r}");
            assert!(!used[best], "two sources map to component {best}");
            used[best] = true;
        }
        // Whitened components: unit variance.
        for j in 0..3 {
            let y: Vec<f64> = out.iter().map(|v| f64::from(v[j])).collect();
            let m = y.iter().sum::<f64>() / n as f64;
            let var = y.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1) as f64;
            assert!((var - 1.0).abs() < 1e-3, "{var}");
        }
    }

    #[test]
    fn fast_ica_recovers_mixed_sources_up_to_sign_and_order() {
        recovers(3, &[[1.0, 0.6, -0.4], [0.3, 1.0, 0.8], [-0.7, 0.2, 1.0]]);
        // More observations than sources: PCA drops the empty directions first.
        recovers(
            5,
            &[
                [1.0, 0.6, -0.4],
                [0.3, 1.0, 0.8],
                [-0.7, 0.2, 1.0],
                [0.5, 0.5, 0.5],
                [0.2, -0.9, 0.1],
            ],
        );
    }

    #[test]
    fn ica_errors_are_typed() {
        // Rank 1 data cannot give 2 independent components.
        let s: Vec<Vec<f32>> = (0..50).map(|i| vec![i as f32, 2.0 * i as f32]).collect();
        assert!(matches!(
            PcaIca::fit(&s, 2, &IcaParams::default()),
            Err(VisionError::InvalidParameter { .. })
        ));
        let bad = IcaParams {
            max_iterations: 0,
            ..IcaParams::default()
        };
        assert!(PcaIca::fit(&s, 1, &bad).is_err());
        let ok = PcaIca::fit(&s, 1, &IcaParams::default()).unwrap();
        assert!(ok.transform(&[1.0]).is_err());
    }
}

#[cfg(test)]
mod proptests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(16))]
        #[test]
        fn gist_length_always_544(w in 64u32..100, h in 64u32..100, seed in any::<u32>()) {
            let img = RgbImage::from_fn(w, h, |x, y| {
                let v = (x.wrapping_mul(2654435761) ^ y.wrapping_mul(40503) ^ seed) as u8;
                image::Rgb([v, v.wrapping_mul(3), v.wrapping_add(77)])
            });
            let g = gist(&img, &SaliencyParams::default()).unwrap();
            prop_assert_eq!(g.len(), GIST_LEN);
            prop_assert!(g.iter().all(|v| v.is_finite()));
        }
    }
}
