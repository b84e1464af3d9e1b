//! The salient feature vector of a salient region and its comparison (dissertation 5.2.1,
//! eqs. 5.2 and 5.3; Siagian & Itti 2009; the min-max scaling per map is our reading of INVT's BeobotBrainMT).
//!
//! For each of the 7 sub-channels, each of its 6 raw center-surround maps (at the map level)
//! and each cell of the 5x5 window centerd on the salient point's map cell (clamped at the
//! borders): `(v - min) / (max - min)` of that map, or 0 when `max - min < 1` — 1050 values
//! with the default parameters. Layout: sub-channel major, then center-surround map, then the
//! window row-major.

use crate::VisionError;
#[cfg(feature = "saliency")]
use crate::saliency::SaliencyMaps;

/// Length of the salient feature vector with the default 7 sub-channels x 6 maps x 5x5.
pub const SALIENT_FEATURE_LEN: usize = 1050;

/// Half-width of the window (5x5).
#[cfg(feature = "saliency")]
const HALF: i64 = 2;

#[cfg(feature = "saliency")]
#[cfg_attr(docsrs, doc(cfg(feature = "saliency")))]
/// Salient feature vectors at several map cells `(map_x, map_y)`, sharing the per-map
/// min/max pass.
///
/// # Example
/// ```
/// use beobot_vision::saliency::{saliency_maps, SaliencyParams};
/// use beobot_vision::salient_features::{salient_feature_vectors, SALIENT_FEATURE_LEN};
/// let img = image::RgbImage::from_fn(160, 120, |x, y| image::Rgb([(x * 3) as u8, (y * 2) as u8, 50]));
/// let maps = saliency_maps(&img, &SaliencyParams::default()).unwrap();
/// let f = salient_feature_vectors(&maps, &[(10, 10), (39, 29)]);
/// assert_eq!(f[0].len(), SALIENT_FEATURE_LEN);
/// assert!(f[1].iter().all(|v| (0.0..=1.0).contains(v)));
/// ```
#[must_use]
pub fn salient_feature_vectors(maps: &SaliencyMaps, cells: &[(u32, u32)]) -> Vec<Vec<f32>> {
    let ranges: Vec<Vec<(f32, f32)>> = maps
        .channels
        .iter()
        .map(|c| {
            c.cs_at_map
                .iter()
                .map(|m| {
                    m.as_raw()
                        .iter()
                        .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &v| {
                            (a.min(v), b.max(v))
                        })
                })
                .collect()
        })
        .collect();
    cells
        .iter()
        .map(|&(cx, cy)| {
            let mut out = Vec::with_capacity(SALIENT_FEATURE_LEN);
            for (c, r) in maps.channels.iter().zip(&ranges) {
                for (m, &(lo, hi)) in c.cs_at_map.iter().zip(r) {
                    let (w, h) = (i64::from(m.width()), i64::from(m.height()));
                    let d = hi - lo;
                    for dy in -HALF..=HALF {
                        for dx in -HALF..=HALF {
                            if d < 1.0 {
                                out.push(0.0);
                                continue;
                            }
                            let x = (i64::from(cx) + dx).clamp(0, w - 1);
                            let y = (i64::from(cy) + dy).clamp(0, h - 1);
                            let v = m.as_raw()[(y * w + x) as usize];
                            out.push((v - lo) / d);
                        }
                    }
                }
            }
            out
        })
        .collect()
}

/// Feature similarity, eq. 5.2: `1 - sqrt(sum (a_i - b_i)^2 / N)`. A match needs > 0.75.
///
/// # Errors
/// [`VisionError::SizeMismatch`] for vectors of different length, [`VisionError::EmptyImage`]
/// (0 x 0) for empty vectors, [`VisionError::NonFinite`].
///
/// # Example
/// ```
/// use beobot_vision::salient_features::sf_sim;
/// assert_eq!(sf_sim(&[0.2, 0.4], &[0.2, 0.4]).unwrap(), 1.0);
/// assert!((sf_sim(&[0.0, 0.0], &[1.0, 0.0]).unwrap() - (1.0 - 0.5f64.sqrt())).abs() < 1e-12);
/// ```
pub fn sf_sim(a: &[f32], b: &[f32]) -> Result<f64, VisionError> {
    if a.len() != b.len() {
        return Err(VisionError::SizeMismatch {
            expected: (a.len() as u32, 1),
            actual: (b.len() as u32, 1),
        });
    }
    if a.is_empty() {
        return Err(VisionError::EmptyImage {
            width: 0,
            height: 0,
        });
    }
    if a.iter().chain(b).any(|v| !v.is_finite()) {
        return Err(VisionError::NonFinite);
    }
    let s: f64 = a
        .iter()
        .zip(b)
        .map(|(x, y)| {
            let d = f64::from(*x) - f64::from(*y);
            d * d
        })
        .sum();
    Ok(1.0 - (s / a.len() as f64).sqrt())
}

/// Location proximity, eq. 5.3: `1 - dist(p1, p2) / diagonal`, points and diagonal in pixels
/// (after aligning the regions). A match needs >= 0.95.
///
/// # Errors
/// [`VisionError::InvalidParameter`] for a non-positive diagonal; [`VisionError::NonFinite`].
///
/// # Example
/// ```
/// use beobot_vision::salient_features::sf_prox;
/// // 160x120 image: diagonal 200; points 10 px apart -> 0.95.
/// assert!((sf_prox((0.0, 0.0), (6.0, 8.0), 200.0).unwrap() - 0.95).abs() < 1e-12);
/// ```
pub fn sf_prox(p1: (f32, f32), p2: (f32, f32), diagonal_px: f32) -> Result<f64, VisionError> {
    if [p1.0, p1.1, p2.0, p2.1, diagonal_px]
        .iter()
        .any(|v| !v.is_finite())
    {
        return Err(VisionError::NonFinite);
    }
    if diagonal_px <= 0.0 {
        return Err(VisionError::InvalidParameter {
            name: "diagonal_px",
            reason: format!("must be > 0, got {diagonal_px}"),
        });
    }
    let dx = f64::from(p1.0) - f64::from(p2.0);
    let dy = f64::from(p1.1) - f64::from(p2.1);
    Ok(1.0 - (dx * dx + dy * dy).sqrt() / f64::from(diagonal_px))
}

#[cfg(all(test, feature = "saliency"))]
mod tests {
    use super::*;
    use crate::saliency::{SaliencyParams, saliency_maps};
    use image::{Rgb, RgbImage};

    #[test]
    fn identical_vectors_have_similarity_one() {
        let v: Vec<f32> = (0..SALIENT_FEATURE_LEN)
            .map(|i| (i % 7) as f32 / 7.0)
            .collect();
        assert_eq!(sf_sim(&v, &v).unwrap(), 1.0);
        // All-zero vs all-one over N: 1 - sqrt(N / N) = 0.
        assert_eq!(sf_sim(&[0.0; 4], &[1.0; 4]).unwrap(), 0.0);
        assert!(sf_sim(&[1.0], &[1.0, 2.0]).is_err());
        assert!(sf_sim(&[], &[]).is_err());
        assert!(sf_prox((0.0, 0.0), (1.0, 1.0), 0.0).is_err());
    }

    #[test]
    fn window_layout_and_flat_maps() {
        // Constant image: every CS map is flat -> all 1050 values 0.
        let img = RgbImage::from_pixel(160, 120, Rgb([50, 90, 200]));
        let maps = saliency_maps(&img, &SaliencyParams::default()).unwrap();
        let f = salient_feature_vectors(&maps, &[(20, 15)]);
        assert_eq!(f[0].len(), SALIENT_FEATURE_LEN);
        assert!(f[0].iter().all(|&v| v == 0.0));
        // A gradient image: the value at window offset (dx, dy) of map k is that map's
        // normalized value at (x + dx, y + dy).
        let img = RgbImage::from_fn(160, 120, |x, y| {
            Rgb([((x * 7 + y * 3) % 256) as u8, 40, 90])
        });
        let maps = saliency_maps(&img, &SaliencyParams::default()).unwrap();
        let f = &salient_feature_vectors(&maps, &[(20, 15)])[0];
        let m = &maps.channels[2].cs_at_map[1];
        let (lo, hi) = m
            .as_raw()
            .iter()
            .fold((f32::MAX, f32::MIN), |(a, b), &v| (a.min(v), b.max(v)));
        // Intensity = channel 2, map 1, offset (dx +1, dy -2) = window row 0, column 3: index 3.
        let want = (m.get_pixel(21, 13)[0] - lo) / (hi - lo);
        assert!((f[(2 * 6 + 1) * 25 + 3] - want).abs() < 1e-6);
    }
}
