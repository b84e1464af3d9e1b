//! Gabor vanishing point of dissertation 4.2.2 (after Kong, Audibert & Ponce
//! 2009, "Vanishing point detection for road detection", CVPR).
//!
//! 1. Dyadic Gabor pyramids G_{α,s} (4 orientations × 3 scales, crate `gabor`), each scale
//!    min-max normalized to [0, 255], resized to the work image and averaged (eq. 4.1).
//! 2. Per pixel, the dominant texture orientation and the confidence of eq. 4.2,
//!    `1 − Ḡ_{SA(2)} / Ḡ_{SA(1)}`, min-max normalized to [0, 1]; voters need confidence > 0.3.
//! 3. Voting: every candidate V collects from voters p in the half-disk below it (radius
//!    0.35 × diagonal) eq. 4.3, `1 / (1 + γ·d)` for γ ≤ 8° (γ in degrees, d = |Vp| / diagonal),
//!    or Kong's rule `1 / (1 + (γ·d)²)` for γ ≤ 5° / (1 + 2d) ([`VoteRule`]).
//! 4. Candidates: a coarse grid refined densely around its best cell for a single image; in a
//!    sequence, dense windows (image / 10) around the last 10 VPs plus a sparse grid (the non-uniform sampling of 4.2.2).
//!
//! Orientation: with only four filters the argmax orientation is quantised to 45°, which
//! cannot meet the 8° test for most road edges. By default the orientation is interpolated
//! from the four responses (θ = ½·atan2(Σ r_k sin 2θ_k, Σ r_k cos 2θ_k), the steerable
//! estimate); [`OrientationEstimate::Argmax`] gives the code's quantised form.
//! Coordinates are in work-image pixels (default 160 px wide) unless stated otherwise.
//!
//! # Cost
//! The vote costs candidates × voters. On a single image the camera-direction grid
//! ([`GaborCandidates::Camera`], 61 × 21 coarse directions) is voted voter by voter: a
//! voter's line meets a candidate row within eq. 4.3's γ only on an interval of columns, so
//! each voter visits those (with a margin) and the exact test still decides; every total is
//! the one the candidate-by-candidate vote gives, to the bit. On a CamVid frame at 320×240
//! (1608 voters) this is 46.6 M instructions against 76.0 M, a third of them the arc cosines
//! of the votes actually cast.

use crate::VisionError;
use crate::gabor::GaborParams;

mod orientation;
mod vote;
pub use orientation::{OrientationField, orientation_field};
pub use vote::{GaborVp, detect_vanishing_point, tracking_candidates, vote_candidates};

/// Voting rule (Kong, Audibert & Ponce 2009, or the dissertation's variant of eq. 4.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum VoteRule {
    /// Eq. 4.3 as printed: 1/(1 + γ·d) if γ ≤ 8°.
    Eq43,
    /// Kong et al. / Chang's code: 1/(1 + (γ·d)²) if γ ≤ 5°/(1 + 2d).
    Kong,
}

/// How the dominant orientation is read from the four filter responses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum OrientationEstimate {
    /// Continuous (steerable) estimate from all four responses (default).
    Interpolated,
    /// The orientation of the largest response (the code; multiples of 45°).
    Argmax,
}

/// How each pyramid level's Gabor maps are stretched to [0, 255] before eq. 4.1.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum GaborNormalization {
    /// One min-max range over all orientations of a level: the responses keep their ratios,
    /// which eq. 4.2 and the orientation read-out compare.
    PerScale,
    /// Every (scale, orientation) map by its own range (the Beobot 2.0 implementation): a weak
    /// orientation is stretched as far as the strongest, which biases the read-out by up to
    /// 15° on a grating.
    PerMap,
}

/// Parameters of the Gabor vanishing point.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct GaborVpParams {
    /// Work-image width (pixels, `1..=640`; the height keeps the aspect ratio; narrower
    /// inputs are used at their own size). The vote costs candidates × voters, which grows
    /// with the square of the work image's pixel count, so the road trackers narrow the work
    /// image further where it would exceed [`MAX_WORK_PIXELS`] (a 64×60000 frame runs at
    /// 18×16875). Default 160.
    pub work_width: u32,
    /// Gabor bank (4 orientations). Default period 4 px, sigma 1.5 px, 9×9: at the 160-px
    /// work image this is the 8-px period at 320 px (a 2.2 px period at level 0 would be
    /// below the Nyquist limit here).
    pub gabor: GaborParams,
    /// Pyramid scales (eq. 4.1), `1..=16`. Default 3 (dissertation 4.2.2).
    pub scales: usize,
    /// Divide the 0° and 90° maps by 2 as the Beobot 2.0 implementation does (an option). Default false: on the
    /// YUD fixture `true` raises the within-5° count from 3 to 5 of 51 (building edges are
    /// horizontal and vertical) but moves the VP of steep synthetic road edges by ~10 px.
    pub halve_axis_orientations: bool,
    /// Orientation read-out. Default interpolated.
    pub orientation: OrientationEstimate,
    /// How the Gabor maps are stretched to [0, 255] before eq. 4.1 averages them. Default
    /// per map (the Beobot 2.0 implementation); [`GaborVpParams::steerable`] stretches per scale.
    pub normalization: GaborNormalization,
    /// Voters need a normalized confidence above this (finite, in `[0, 1]`). Default 0.3.
    pub min_confidence: f32,
    /// Absolute floor of the Gabor energy, grey levels of the 0..255 work image (finite, in
    /// `[0, 255]`). A (scale, orientation) map whose largest response is at most this is flat:
    /// it contributes zero instead of being min-max stretched to [0, 255] (eq. 4.1), which
    /// would turn float rounding on a uniform frame into confident orientations. When every
    /// map is flat the confidence is zero everywhere and no VP is reported. Default 1 (a road
    /// edge of 20 grey levels gives responses above 5; a uniform frame below 1e-3).
    pub min_response: f32,
    /// Voting half-disk radius as a fraction of the image diagonal (finite, in `(0, 2]`).
    /// Default 0.35.
    pub radius_fraction: f32,
    /// Vote rule. Default eq. 4.3.
    pub rule: VoteRule,
    /// Largest γ of eq. 4.3 (degrees, finite, in `[0, 90]`). Default 8.
    pub max_gamma_deg: f32,
    /// Voter subsampling step (pixels; 1 = every voter). Default 2.
    pub voter_step: u32,
    /// Candidate region, as fractions of width (x) and height (y): x in [0.1, 0.9), y in
    /// [0.2, 0.6) (code). Both ends finite, in `[0, 1]`, first ≤ second: the reported VP is
    /// always inside the image.
    pub candidate_x: (f32, f32),
    /// See `candidate_x`.
    pub candidate_y: (f32, f32),
    /// Coarse / sparse candidate grid step (pixels). Default 4.
    pub coarse_step: u32,
    /// VPs remembered for the dense windows, at most 1000. Default 10 (dissertation).
    pub memory: usize,
    /// Where the candidates lie. Default [`GaborCandidates::Camera`] for the Beobot camera.
    pub candidates: GaborCandidates,
    /// Only voters below the candidate and within `radius_fraction` of it vote (the
    /// half-disk of 4.2.2, which assumes the VP is a road's, seen from the road). Default
    /// false: every confident voter votes, so VPs outside the image and ones of building
    /// edges above the horizon are found.
    pub half_disk: bool,
    /// Voters whose edge direction is within this many degrees of vertical do not vote
    /// (finite, in `[0, 90]`): they point at the vertical vanishing point, never at a road's.
    /// Default 10 (as the Hough VP's segment filter).
    pub near_vertical_deg: f32,
}

/// The VP candidates of the Gabor vote.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum GaborCandidates {
    /// The box `candidate_x` × `candidate_y` inside the image on a `coarse_step` grid,
    /// refined per pixel (the code's candidates).
    ImageBox,
    /// Directions through a pinhole camera: azimuths within `±max_azimuth_deg` and pitches
    /// within `±max_pitch_deg` of the level horizon on a `coarse_deg` grid, refined on a
    /// `fine_deg` grid within one coarse step of the best.
    Camera {
        /// Focal length as a fraction of the image width (finite, in `(0, 100]`). Beobot:
        /// 0.981 (a 54° field).
        focal_per_width: f32,
        /// Principal column as a fraction of the width (finite, in `[-10, 10]`).
        principal_x: f32,
        /// Level-horizon row as a fraction of the height (finite, in `[-10, 10]`).
        horizon_y: f32,
        /// Largest azimuth (degrees, finite, in `[0, 85]`).
        max_azimuth_deg: f32,
        /// Largest pitch (degrees, finite, in `[0, 60]`).
        max_pitch_deg: f32,
        /// Coarse grid step (degrees, finite, in `[0.25, 20]`).
        coarse_deg: f32,
        /// Fine grid step (degrees, finite, in `[0.05, coarse_deg]`).
        fine_deg: f32,
    },
}

impl GaborCandidates {
    /// Candidate directions for `camera` (see [`GaborCandidates::Camera`]): ±60° azimuth,
    /// ±20° pitch, 2° then 0.5° steps.
    #[must_use]
    pub fn for_camera(camera: &super::Camera) -> Self {
        let (w, h) = (camera.width.max(1) as f32, camera.height.max(1) as f32);
        Self::Camera {
            focal_per_width: camera.focal_px / w,
            principal_x: (camera.principal.x + 0.5) / w,
            horizon_y: (camera.principal.y + 0.5) / h,
            max_azimuth_deg: 60.0,
            max_pitch_deg: 20.0,
            coarse_deg: 2.0,
            fine_deg: 0.5,
        }
    }
}

/// Most pixels of the Gabor road trackers' work image (640×480): the vote then takes well
/// under a second.
pub const MAX_WORK_PIXELS: usize = 640 * 480;

impl GaborVpParams {
    /// The defaults with candidates for `camera` ([`GaborCandidates::for_camera`]).
    #[must_use]
    pub fn for_camera(camera: &super::Camera) -> Self {
        Self {
            candidates: GaborCandidates::for_camera(camera),
            ..Self::default()
        }
    }

    /// The variant the road estimators use ([`super::RoadParams::defaults`]): candidates for
    /// `camera`, one scale and one [`GaborNormalization::PerScale`] stretch instead of 3
    /// scales each stretched per map.
    ///
    /// Per-map stretching distorts the ratios of the four responses that the interpolated
    /// orientation reads (up to 15° off on a synthetic grating, 1.2° with one stretch per
    /// scale), and the coarser scales blur building and road edges together. York Urban
    /// (51 images at 320×240, single images): within 5° of a true horizontal VP, the
    /// defaults 15/26 tuning and 7/25 held out, this variant 15/26 tuning and 14/25 held
    /// out (the held-out half was not used to choose; tuning-half alternatives: 3 scales
    /// with one stretch per scale 10/26, 2 scales 12/26, the arg-max orientation 4/26).
    #[must_use]
    pub fn steerable(camera: &super::Camera) -> Self {
        Self {
            scales: 1,
            normalization: GaborNormalization::PerScale,
            ..Self::for_camera(camera)
        }
    }

    /// Checks every field against the range its doc states.
    ///
    /// # Errors
    /// [`VisionError::InvalidParameter`] naming the first field out of range.
    pub fn validate(&self) -> Result<(), VisionError> {
        use crate::numeric::{count_in, in_range};
        count_in("work_width", self.work_width as usize, 1, 640)?;
        self.gabor.validate()?;
        if self.gabor.orientations < 2 {
            return Err(VisionError::InvalidParameter {
                name: "gabor.orientations",
                reason: "need at least 2 orientations".into(),
            });
        }
        count_in("scales", self.scales, 1, 16)?;
        in_range("min_confidence", self.min_confidence, 0.0, 1.0)?;
        in_range("min_response", self.min_response, 0.0, 255.0)?;
        in_range(
            "radius_fraction",
            self.radius_fraction,
            f32::MIN_POSITIVE,
            2.0,
        )?;
        in_range("max_gamma_deg", self.max_gamma_deg, 0.0, 90.0)?;
        for (name, (a, b)) in [
            ("candidate_x", self.candidate_x),
            ("candidate_y", self.candidate_y),
        ] {
            in_range(name, a, 0.0, 1.0)?;
            in_range(name, b, a, 1.0)?;
        }
        count_in("memory", self.memory, 0, 1000)?;
        in_range("near_vertical_deg", self.near_vertical_deg, 0.0, 90.0)?;
        if let GaborCandidates::Camera {
            focal_per_width,
            principal_x,
            horizon_y,
            max_azimuth_deg,
            max_pitch_deg,
            coarse_deg,
            fine_deg,
        } = self.candidates
        {
            in_range("candidates.focal_per_width", focal_per_width, 1e-3, 100.0)?;
            in_range("candidates.principal_x", principal_x, -10.0, 10.0)?;
            in_range("candidates.horizon_y", horizon_y, -10.0, 10.0)?;
            in_range("candidates.max_azimuth_deg", max_azimuth_deg, 0.0, 85.0)?;
            in_range("candidates.max_pitch_deg", max_pitch_deg, 0.0, 60.0)?;
            in_range("candidates.coarse_deg", coarse_deg, 0.25, 20.0)?;
            in_range("candidates.fine_deg", fine_deg, 0.05, coarse_deg)?;
        }
        Ok(())
    }
}

impl Default for GaborVpParams {
    fn default() -> Self {
        Self {
            work_width: 160,
            gabor: GaborParams {
                period_px: 4.0,
                sigma_px: 1.5,
                elongation: 1.0,
                half_size: 4,
                orientations: 4,
            },
            scales: 3,
            halve_axis_orientations: false,
            orientation: OrientationEstimate::Interpolated,
            normalization: GaborNormalization::PerMap,
            min_confidence: 0.3,
            min_response: 1.0,
            radius_fraction: 0.35,
            rule: VoteRule::Eq43,
            max_gamma_deg: 8.0,
            voter_step: 2,
            candidate_x: (0.1, 0.9),
            candidate_y: (0.2, 0.6),
            coarse_step: 4,
            memory: 10,
            candidates: GaborCandidates::for_camera(&super::Camera::beobot(320, 240)),
            half_disk: false,
            near_vertical_deg: 10.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::vote::{Voter, vote_at, vote_grid};
    use super::*;
    use image::{GrayImage, Luma};
    use nalgebra::Point2;

    /// Lines through (80, 40) on a 160×120 image, drawn as dark 2-px stripes.
    fn rays(vx: f32, vy: f32) -> GrayImage {
        GrayImage::from_fn(160, 120, |x, y| {
            let (dx, dy) = (x as f32 - vx, y as f32 - vy);
            if dy <= 2.0 {
                return Luma([128]);
            }
            let ang = dy.atan2(dx).to_degrees();
            let on = (ang / 12.0).fract() < 0.25;
            Luma([if on { 40 } else { 200 }])
        })
    }

    #[test]
    fn vote_rules_hand_values() {
        let p = GaborVpParams {
            near_vertical_deg: 0.0,
            ..GaborVpParams::default()
        };
        let field = OrientationField {
            width: 100,
            height: 100,
            direction: vec![std::f32::consts::FRAC_PI_2; 10_000],
            confidence: vec![1.0; 10_000],
            argmax: vec![0; 10_000],
            strength: vec![1.0; 10_000],
        };
        // One voter at (50, 60) pointing straight up at (50, 50): γ = 0 → vote 1.
        let v = [Voter {
            x: 50.0,
            y: 60.0,
            ux: 0.0,
            uy: 1.0,
        }];
        let diag = (2.0f32).sqrt() * 100.0;
        assert!((vote_at(50.0, 50.0, &v, diag, &p) - 1.0).abs() < 1e-6);
        // V at (51, 50): γ = atan(1/10) = 5.71°, d = √101/141.42 → 1/(1 + γ d).
        let g = (0.1f32).atan().to_degrees();
        let d = (101.0f32).sqrt() / diag;
        assert!((vote_at(51.0, 50.0, &v, diag, &p) - 1.0 / (1.0 + g * d)).abs() < 1e-4);
        // Kong: γ = 5.71° > 5/(1 + 2d) = 4.66°: no vote.
        let k = GaborVpParams {
            rule: VoteRule::Kong,
            ..p.clone()
        };
        assert_eq!(vote_at(51.0, 50.0, &v, diag, &k), 0.0);
        // Above the candidate: a vote from every side by default, none in the half-disk.
        assert!((vote_at(50.0, 70.0, &v, diag, &p) - 1.0 / (1.0 + 10.0 / diag * 0.0)).abs() < 1e-6);
        let half = GaborVpParams {
            half_disk: true,
            ..p.clone()
        };
        assert_eq!(vote_at(50.0, 70.0, &v, diag, &half), 0.0);
        assert!(vote_candidates(&field, &[(50, 10)], &p).is_some());
    }

    /// The voter-by-voter grid vote gives every candidate the total of the candidate-by-
    /// candidate one to the bit: 3000 voters of every direction (horizontal and vertical
    /// ones included) against a grid reaching past the image, for both rules, with and
    /// without the half-disk and at a wide vote angle.
    #[test]
    fn grid_vote_is_the_candidate_vote_to_the_bit() {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut rnd = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 40) as f32 / (1u64 << 24) as f32
        };
        let mut voters: Vec<Voter> = (0..3000)
            .map(|_| {
                let a = rnd() * std::f32::consts::PI;
                Voter {
                    x: (rnd() * 160.0).floor(),
                    y: (rnd() * 120.0).floor(),
                    ux: a.cos(),
                    uy: a.sin(),
                }
            })
            .collect();
        voters.push(Voter {
            x: 10.0,
            y: 10.0,
            ux: 1.0,
            uy: 0.0,
        });
        voters.push(Voter {
            x: 20.0,
            y: 30.0,
            ux: 0.0,
            uy: -1.0,
        });
        let xs: Vec<f32> = (-30..=30)
            .map(|i| 80.0 + 157.0 * (i as f32 * 0.035).tan())
            .collect();
        let ys: Vec<f32> = (-10..=10)
            .map(|j| 60.0 + 157.0 * (j as f32 * 0.035).tan())
            .collect();
        let diag = 200.0;
        let base = GaborVpParams::default();
        for p in [
            base.clone(),
            GaborVpParams {
                rule: VoteRule::Kong,
                ..base.clone()
            },
            GaborVpParams {
                half_disk: true,
                ..base.clone()
            },
            GaborVpParams {
                max_gamma_deg: 40.0,
                ..base.clone()
            },
            GaborVpParams {
                max_gamma_deg: 75.0,
                ..base.clone()
            },
        ] {
            let mut totals = Vec::new();
            vote_grid(&xs, &ys, &voters, diag, &p, &mut totals);
            let mut voted = 0;
            for (j, &y) in ys.iter().enumerate() {
                for (i, &x) in xs.iter().enumerate() {
                    let t = vote_at(x, y, &voters, diag, &p);
                    assert_eq!(
                        totals[j * xs.len() + i].to_bits(),
                        t.to_bits(),
                        "{x} {y} {p:?}"
                    );
                    voted += usize::from(t > 0.0);
                }
            }
            assert!(voted > 500, "{voted}");
        }
    }

    #[test]
    fn finds_the_center_of_a_ray_fan() {
        let p = GaborVpParams::default();
        let f = orientation_field(&rays(80.0, 40.0), &p).unwrap();
        let vp = detect_vanishing_point(&f, &p).unwrap();
        assert!(
            (vp.point.x - 80.0).abs() <= 3.0 && (vp.point.y - 40.0).abs() <= 3.0,
            "{vp:?}"
        );
        let c = tracking_candidates(&f, &[Point2::new(80.0, 40.0)], &p);
        assert!(c.contains(&(80, 40)) && c.len() < 600);
    }

    #[test]
    fn errors_on_degenerate_input() {
        let p = GaborVpParams::default();
        assert!(orientation_field(&GrayImage::new(0, 0), &p).is_err());
        assert!(orientation_field(&GrayImage::new(2, 2), &p).is_err());
    }
}
