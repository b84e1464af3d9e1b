//! Salient-region matching (dissertation 5.2.1, Figure 5.3; Siagian & Itti 2009): two regions
//! match when their salient feature vectors are similar (eq. 5.2, sfSim > 0.75), their SIFT
//! keypoints inside the region boxes agree on a proper affine map (>= 3 inliers), and after
//! aligning the regions by that map their salient points are close (eq. 5.3, sfProx >= 0.95,
//! i.e. within 5 % of the image diagonal).
//!
//! The salient feature vector (1050 values: 7 sub-channels x 6 maps x 5x5 window around the
//! salient point) is a plain `Vec<f32>`, as
//! [`crate::salient_features::salient_feature_vectors`] produces it; sfSim and sfProx are that
//! module's [`sf_sim`] and [`sf_prox`]. Values are expected in [0, 1], as eq. 5.2's bound of 1
//! presumes.
//!
//! The match also returns the image offset between the regions (database minus input, the
//! mean over inlier pairs), which the lateral-difference estimation of 3.2.1.2 (see
//! [`crate::steering`]) and the forward projection need.
//!
//! ```
//! use beobot_vision::landmark::{LandmarkMatchParams, LandmarkRegion, match_regions};
//! use beobot_vision::sift::{SiftParams, sift};
//! use image::GrayImage;
//! use nalgebra::Point2;
//! use rand::SeedableRng;
//!
//! // One textured scene seen in two frames, the second 6 px further right and 4 px lower.
//! let scene = GrayImage::from_fn(220, 170, |x, y| {
//!     let h = (x / 6).wrapping_mul(73_856_093) ^ (y / 6).wrapping_mul(19_349_663);
//!     image::Luma([(h % 251) as u8])
//! });
//! let frame = |x0, y0| image::imageops::crop_imm(&scene, x0, y0, 160, 120).to_image();
//! let p = SiftParams::default();
//! let (input, db) = (sift(&frame(20, 20), &p)?, sift(&frame(26, 24), &p)?);
//! // The same salient feature vector (eq. 5.2) for both: sfSim = 1.
//! let rho = vec![0.5_f32; 1050];
//! let a = LandmarkRegion::from_image_features([20.0, 20.0, 140.0, 100.0], Point2::new(80.0, 60.0), &input, rho.clone());
//! let b = LandmarkRegion::from_image_features([14.0, 16.0, 134.0, 96.0], Point2::new(74.0, 56.0), &db, rho);
//! let mut rng = rand::rngs::StdRng::seed_from_u64(1);
//! let diagonal = (160.0_f32).hypot(120.0);
//! let m = match_regions(&a, &b, diagonal, &LandmarkMatchParams::default(), &mut rng)?
//!     .expect("the same patch matches");
//! // Database minus input: the scene moved 6 px left and 4 px up in the database frame.
//! assert!((m.offset.x + 6.0).abs() < 0.5 && (m.offset.y + 4.0).abs() < 0.5, "{:?}", m.offset);
//! # Ok::<(), beobot_vision::VisionError>(())
//! ```

use nalgebra::{Matrix3, Point2, Vector2};
use rand::Rng;

use crate::VisionError;
use crate::matching::{LOWE_RATIO, brute_force_knn2, ratio_test};
use crate::ransac::{AcceptanceParams, RansacParams, apply, is_proper_affine, ransac_affine};
use crate::salient_features::{sf_prox, sf_sim};
use crate::sift::{Descriptor, Keypoint, SiftFeatures};

/// True when the point (x, y) lies in the end-exclusive box `[x0, y0, x1, y1]`
/// (`x0 <= x < x1`, `y0 <= y < y1`), the workspace's box convention.
#[must_use]
pub fn box_contains(b: &[f32; 4], x: f32, y: f32) -> bool {
    x >= b[0] && x < b[2] && y >= b[1] && y < b[3]
}

/// The signature of one salient region: its box, salient point, the SIFT keypoints inside the
/// box and the salient feature vector.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LandmarkRegion {
    /// The region's bounding box `[x0, y0, x1, y1]`, image pixels, end exclusive.
    pub bbox: [f32; 4],
    /// The salient point, image pixels.
    pub salient_point: Point2<f32>,
    /// Keypoints inside `bbox` with their descriptors.
    pub features: SiftFeatures,
    /// The salient feature vector (eq. 5.2's rho), values in [0, 1].
    pub feature_vector: Vec<f32>,
}

impl LandmarkRegion {
    /// Builds a region from a whole image's SIFT features, keeping those inside `bbox`.
    #[must_use]
    pub fn from_image_features(
        bbox: [f32; 4],
        salient_point: Point2<f32>,
        image_features: &SiftFeatures,
        feature_vector: Vec<f32>,
    ) -> Self {
        let (keypoints, descriptors): (Vec<Keypoint>, Vec<Descriptor>) = image_features
            .keypoints
            .iter()
            .zip(&image_features.descriptors)
            .filter(|(k, _)| box_contains(&bbox, k.x, k.y))
            .map(|(k, d)| (*k, *d))
            .unzip();
        Self {
            bbox,
            salient_point,
            features: SiftFeatures {
                keypoints,
                descriptors,
            },
            feature_vector,
        }
    }
}

/// Parameters of [`match_regions`]; `Default` is the dissertation's 5.2.1 values.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct LandmarkMatchParams {
    /// Lowe's ratio (0.8).
    pub ratio: f32,
    /// RANSAC for the affine map (3 px, 2000 iterations, 0.995).
    pub ransac: RansacParams,
    /// The ">= 3 keypoints in a proper affine configuration" rule.
    pub acceptance: AcceptanceParams,
    /// Smallest sfSim (eq. 5.2) for a match (0.75).
    pub min_sf_sim: f64,
    /// Smallest sfProx (eq. 5.3) for a match (0.95: within 5 % of the diagonal).
    pub min_sf_prox: f64,
}

impl Default for LandmarkMatchParams {
    fn default() -> Self {
        Self {
            ratio: LOWE_RATIO,
            ransac: RansacParams::default(),
            acceptance: AcceptanceParams::default(),
            min_sf_sim: 0.75,
            min_sf_prox: 0.95,
        }
    }
}

impl LandmarkMatchParams {
    /// The checks that do not wait for RANSAC: acceptance bounds and finite thresholds.
    fn ransac_check(&self) -> Result<(), VisionError> {
        crate::ransac::check_params(&self.ransac)?;
        self.acceptance.validate()?;
        crate::numeric::in_range("min_sf_sim", self.min_sf_sim, f64::MIN, f64::MAX)?;
        crate::numeric::in_range("min_sf_prox", self.min_sf_prox, f64::MIN, f64::MAX)?;
        Ok(())
    }
}

/// A confirmed match of an input region to a database region.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LandmarkMatch {
    /// Affine map from input-image to database-image pixels.
    pub affine: Matrix3<f64>,
    /// Inlier keypoint pairs: (index in the input region, index in the database region).
    pub inliers: Vec<(usize, usize)>,
    /// The inlier pairs' positions: (input, database), pixels.
    pub inlier_points: Vec<(Point2<f32>, Point2<f32>)>,
    /// Mean database-minus-input displacement of the inliers, pixels.
    pub offset: Vector2<f32>,
    /// Eq. 5.2 feature similarity.
    pub sf_sim: f64,
    /// Eq. 5.3 salient-point proximity after alignment.
    pub sf_prox: f64,
}

/// Matches an input region against a database region (5.2.1, Figure 5.3). `Ok(None)` when
/// any test fails: sfSim, too few keypoint matches, no proper affine configuration, or sfProx.
/// `image_diagonal_px` is eta of eq. 5.3; the RNG drives RANSAC.
///
/// sfSim and sfProx are [`crate::salient_features`]' eqs. 5.2 and 5.3.
///
/// Errors: those of [`sf_sim`] for unequal or empty feature vectors, [`VisionError::InvalidParameter`]
/// for a non-positive diagonal, a ratio outside (0, 1] ([`ratio_test`]), acceptance bounds
/// that fail [`AcceptanceParams::validate`], non-finite sfSim / sfProx thresholds, and
/// RANSAC's parameter errors; [`VisionError::SizeMismatch`] when a region's keypoints and
/// descriptors differ in number.
pub fn match_regions<R: Rng + ?Sized>(
    input: &LandmarkRegion,
    database: &LandmarkRegion,
    image_diagonal_px: f32,
    params: &LandmarkMatchParams,
    rng: &mut R,
) -> Result<Option<LandmarkMatch>, VisionError> {
    if !(image_diagonal_px.is_finite() && image_diagonal_px > 0.0) {
        return Err(VisionError::InvalidParameter {
            name: "image_diagonal_px",
            reason: "must be finite and > 0".to_string(),
        });
    }
    crate::matching::check_ratio(params.ratio)?;
    params.ransac_check()?;
    for r in [input, database] {
        let (k, d) = (r.features.keypoints.len(), r.features.descriptors.len());
        if k != d {
            let n = |v: usize| u32::try_from(v).unwrap_or(u32::MAX);
            return Err(VisionError::SizeMismatch {
                expected: (n(k), 1),
                actual: (n(d), 1),
            });
        }
    }
    // The cheap test first: most database regions fail here.
    let sim = sf_sim(&input.feature_vector, &database.feature_vector)?;
    if sim <= params.min_sf_sim {
        return Ok(None);
    }
    let (fa, fb) = (&input.features, &database.features);
    let nn = brute_force_knn2(&fa.descriptors, &fb.descriptors);
    let matches = ratio_test(&nn, params.ratio)?;
    if matches.len() < params.acceptance.min_inliers.max(3) {
        return Ok(None);
    }
    let src: Vec<Point2<f32>> = matches
        .iter()
        .map(|m| Point2::new(fa.keypoints[m.query].x, fa.keypoints[m.query].y))
        .collect();
    let dst: Vec<Point2<f32>> = matches
        .iter()
        .map(|m| Point2::new(fb.keypoints[m.database].x, fb.keypoints[m.database].y))
        .collect();
    let Some(fit) = ransac_affine(&src, &dst, &params.ransac, rng)? else {
        return Ok(None);
    };
    if !is_proper_affine(&fit, &src, &params.acceptance) {
        return Ok(None);
    }
    let Some(mapped) = apply(&fit.matrix, input.salient_point) else {
        return Ok(None);
    };
    let sp = database.salient_point;
    let prox = sf_prox(
        (mapped.x as f32, mapped.y as f32),
        (sp.x, sp.y),
        image_diagonal_px,
    )?;
    if prox < params.min_sf_prox {
        return Ok(None);
    }
    let inliers: Vec<(usize, usize)> = fit
        .inliers
        .iter()
        .map(|&i| (matches[i].query, matches[i].database))
        .collect();
    let inlier_points: Vec<(Point2<f32>, Point2<f32>)> =
        fit.inliers.iter().map(|&i| (src[i], dst[i])).collect();
    let n = inlier_points.len() as f32;
    let offset = inlier_points
        .iter()
        .fold(Vector2::zeros(), |acc: Vector2<f32>, (a, b)| acc + (b - a))
        / n;
    Ok(Some(LandmarkMatch {
        affine: fit.matrix,
        inliers,
        inlier_points,
        offset,
        sf_sim: sim,
        sf_prox: prox,
    }))
}

#[cfg(test)]
#[path = "landmark_tests.rs"]
mod tests;
