//! Siagian-Itti gist (PAMI 2007) as INVT computes it for Beobot (dissertation 5.2.1;
//! algorithms.md V3, ambiguity A6), and its PCA reduction.
//!
//! 34 sub-channel maps, each split into a 4x4 grid whose cell means are the features
//! (row-major): orientation 4 angles x 4 oriented-pyramid levels (raw Gabor energy, no
//! centre-surround; index `level * 4 + angle`), then the 6 raw centre-surround maps of RG, BY
//! and intensity (sub-channel offsets 16, 22 and 28) — 34 x 16 = 544 values. With `n`
//! orientations the length is `(4 n + 18) * 16`.
//!
//! The gist reuses the pyramids and centre-surround maps of the saliency computation
//! ([`gist_from_maps`]), as the dissertation stresses.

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

/// A PCA projection fitted on training gists (INVT uses PCA then ICA to 80 dimensions; the
/// ICA step is not done here).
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
        // A flat image: Gabor energy is exactly DC-free, every centre-surround map is 0, so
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
        // edge (columns 1 and 2 of the grid), the colour blocks stay 0 (grey has no colour).
        let img = RgbImage::from_fn(160, 120, |x, _| {
            if x < 80 {
                Rgb([0, 0, 0])
            } else {
                Rgb([200, 200, 200])
            }
        });
        let g = gist(&img, &SaliencyParams::default()).unwrap();
        assert!(
            g[16 * 16..28 * 16].iter().all(|&v| v == 0.0),
            "colour block"
        );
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
