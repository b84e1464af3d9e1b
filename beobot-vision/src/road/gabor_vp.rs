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

use image::{GrayImage, Luma};
use nalgebra::Point2;

use crate::VisionError;
use crate::gabor::{GaborParams, gabor_pyramid};
use crate::pyramid::{FloatImage, PyramidParams, resize_bilinear};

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

/// Per-pixel texture orientation and confidence on the work image.
#[derive(Debug, Clone, PartialEq)]
pub struct OrientationField {
    /// Width (pixels).
    pub width: u32,
    /// Height (pixels).
    pub height: u32,
    /// Edge (texture) direction in radians in [0, π), row-major: the direction along the
    /// stripes, perpendicular to the winning filter's wave vector.
    pub direction: Vec<f32>,
    /// Normalized confidence in [0, 1] (eq. 4.2, min-max normalized).
    pub confidence: Vec<f32>,
    /// Index of the largest orientation response.
    pub argmax: Vec<u8>,
    /// Averaged response of the largest orientation (0..255 scale).
    pub strength: Vec<f32>,
}

/// Min-max stretch to [0, 255]; a map whose largest response is at most `floor` is flat
/// (all zero), see [`GaborVpParams::min_response`].
impl OrientationField {
    /// True when the field is non-empty and every per-pixel vector holds `width × height`
    /// entries. The voting functions treat any other field (built by hand) as having no VP.
    #[must_use]
    pub fn is_consistent(&self) -> bool {
        let n = self.width as usize * self.height as usize;
        n > 0
            && self.direction.len() == n
            && self.confidence.len() == n
            && self.argmax.len() == n
            && self.strength.len() == n
    }
}

fn level_range(level: &[FloatImage]) -> (f32, f32) {
    level
        .iter()
        .flat_map(|m| m.as_raw().iter())
        .fold((f32::MAX, f32::MIN), |(lo, hi), &v| (lo.min(v), hi.max(v)))
}

fn normalize_255(img: &mut FloatImage, floor: f32) {
    let (lo, hi) = level_range(std::slice::from_ref(img));
    stretch_255(img, lo, hi, floor);
}

fn stretch_255(img: &mut FloatImage, lo: f32, hi: f32, floor: f32) {
    let s = if hi > lo && hi > floor {
        255.0 / (hi - lo)
    } else {
        0.0
    };
    for v in img.iter_mut() {
        *v = (*v - lo) * s;
    }
}

/// Eqs. 4.1 and 4.2 on a grey work image.
///
/// # Errors
/// [`VisionError::TooSmall`] when the image cannot hold `scales` pyramid levels;
/// [`VisionError::InvalidParameter`] for parameters outside their documented ranges
/// ([`GaborVpParams::validate`]) or fewer than 2 orientations.
pub fn orientation_field(
    gray: &GrayImage,
    params: &GaborVpParams,
) -> Result<OrientationField, VisionError> {
    let (w, h) = gray.dimensions();
    if w == 0 || h == 0 {
        return Err(VisionError::EmptyImage {
            width: w,
            height: h,
        });
    }
    params.validate()?;
    let img = FloatImage::from_fn(w, h, |x, y| Luma([f32::from(gray.get_pixel(x, y)[0])]));
    let pyr = gabor_pyramid(
        &img,
        &PyramidParams::binomial5(params.scales),
        &params.gabor,
    )?;
    let no = pyr.angles_rad.len();
    let n = crate::numeric::checked_len(w, h, 1, 4, "orientation field")?;
    let mut avg = vec![vec![0f32; n]; no];
    for level in &pyr.levels {
        // One stretch for all orientations of the level keeps their ratios (eq. 4.2 and the
        // orientation read-out compare them); per map, each is stretched by its own maximum.
        let joint = match params.normalization {
            GaborNormalization::PerScale => Some(level_range(level)),
            GaborNormalization::PerMap => None,
        };
        for (k, map) in level.iter().enumerate() {
            let mut m = map.clone();
            match joint {
                Some((lo, hi)) => stretch_255(&mut m, lo, hi, params.min_response),
                None => normalize_255(&mut m, params.min_response),
            }
            let full = if m.dimensions() == (w, h) {
                m
            } else {
                resize_bilinear(&m, w, h)?
            };
            let axis = params.halve_axis_orientations && (k == 0 || 2 * k == no);
            let scale = if axis { 0.5 } else { 1.0 } / pyr.levels.len() as f32;
            for (a, &v) in avg[k].iter_mut().zip(full.as_raw()) {
                *a += v * scale;
            }
        }
    }
    let mut direction = vec![0f32; n];
    let mut conf = vec![0f32; n];
    let mut argmax = vec![0u8; n];
    let mut strength = vec![0f32; n];
    let (cs, sn): (Vec<f32>, Vec<f32>) = pyr
        .angles_rad
        .iter()
        .map(|a| ((2.0 * a).cos(), (2.0 * a).sin()))
        .unzip();
    for i in 0..n {
        let (mut b1, mut b2, mut k1) = (f32::MIN, f32::MIN, 0usize);
        let (mut sc, mut ss) = (0f32, 0f32);
        for k in 0..no {
            let r = avg[k][i];
            sc += r * cs[k];
            ss += r * sn[k];
            if r > b1 {
                b2 = b1;
                b1 = r;
                k1 = k;
            } else if r > b2 {
                b2 = r;
            }
        }
        conf[i] = if b1 > 0.0 { 1.0 - b2 / b1 } else { 0.0 };
        argmax[i] = k1 as u8;
        strength[i] = b1;
        let wave = match params.orientation {
            OrientationEstimate::Interpolated => 0.5 * ss.atan2(sc),
            OrientationEstimate::Argmax => pyr.angles_rad[k1],
        };
        direction[i] = (wave + std::f32::consts::FRAC_PI_2).rem_euclid(std::f32::consts::PI);
    }
    let (lo, hi) = conf
        .iter()
        .fold((f32::MAX, f32::MIN), |(a, b), &v| (a.min(v), b.max(v)));
    let s = if hi > lo { 1.0 / (hi - lo) } else { 0.0 };
    conf.iter_mut().for_each(|c| *c = (*c - lo) * s);
    Ok(OrientationField {
        width: w,
        height: h,
        direction,
        confidence: conf,
        argmax,
        strength,
    })
}

/// A voter: position and unit edge direction.
#[derive(Debug, Clone, Copy)]
struct Voter {
    x: f32,
    y: f32,
    ux: f32,
    uy: f32,
}

fn voters(field: &OrientationField, params: &GaborVpParams) -> Vec<Voter> {
    let step = params.voter_step.max(1) as usize;
    // |cos| of the direction's angle from vertical below which a voter is near vertical.
    let min_dx = params.near_vertical_deg.to_radians().sin();
    let mut v = Vec::new();
    for y in (0..field.height as usize).step_by(step) {
        for x in (0..field.width as usize).step_by(step) {
            let i = y * field.width as usize + x;
            if field.confidence[i] > params.min_confidence {
                let (s, c) = field.direction[i].sin_cos();
                if c.abs() < min_dx {
                    continue;
                }
                v.push(Voter {
                    x: x as f32,
                    y: y as f32,
                    ux: c,
                    uy: s,
                });
            }
        }
    }
    v
}

/// Total vote of all voters for candidate (vx, vy).
fn vote_at(vx: f32, vy: f32, voters: &[Voter], diag: f32, params: &GaborVpParams) -> f32 {
    let r = params.radius_fraction * diag;
    let r2 = r * r;
    let cos_max = params.max_gamma_deg.to_radians().cos();
    let mut total = 0.0f32;
    for p in voters {
        let (dx, dy) = (p.x - vx, p.y - vy);
        let d2 = dx * dx + dy * dy;
        if params.half_disk && (dy <= 0.0 || d2 > r2) || d2 < 1.0 {
            continue;
        }
        let dist = d2.sqrt();
        let c = (dx * p.ux + dy * p.uy).abs() / dist;
        let d = dist / diag;
        match params.rule {
            VoteRule::Eq43 => {
                if c >= cos_max {
                    let g = c.min(1.0).acos().to_degrees();
                    total += 1.0 / (1.0 + g * d);
                }
            }
            VoteRule::Kong => {
                let g = c.min(1.0).acos().to_degrees();
                if g <= 5.0 / (1.0 + 2.0 * d) {
                    total += 1.0 / (1.0 + (g * d).powi(2));
                }
            }
        }
    }
    total
}

/// A voted vanishing point (work-image pixels).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct GaborVp {
    /// VP position (work-image pixels).
    pub point: Point2<f32>,
    /// Vote total.
    pub score: f32,
    /// Candidates evaluated.
    pub candidates: usize,
}

/// The best of the given candidates (work pixels); `None` when nothing votes, when the
/// field is not [consistent](OrientationField::is_consistent) or the parameters are invalid.
/// Candidates outside the field are skipped.
#[must_use]
pub fn vote_candidates(
    field: &OrientationField,
    candidates: &[(u32, u32)],
    params: &GaborVpParams,
) -> Option<GaborVp> {
    if !field.is_consistent() || params.validate().is_err() {
        return None;
    }
    let vs = voters(field, params);
    best_of(&vs, field, candidates, params)
}

fn best_of(
    vs: &[Voter],
    field: &OrientationField,
    candidates: &[(u32, u32)],
    params: &GaborVpParams,
) -> Option<GaborVp> {
    let (w, h) = (u64::from(field.width), u64::from(field.height));
    let diag = ((w * w + h * h) as f32).sqrt();
    let mut best: Option<GaborVp> = None;
    for &(x, y) in candidates {
        if x >= field.width || y >= field.height {
            continue;
        }
        let s = vote_at(x as f32, y as f32, vs, diag, params);
        if s > 0.0 && best.is_none_or(|b| s > b.score) {
            best = Some(GaborVp {
                point: Point2::new(x as f32, y as f32),
                score: s,
                candidates: candidates.len(),
            });
        }
    }
    best
}

fn candidate_box(field: &OrientationField, params: &GaborVpParams) -> (u32, u32, u32, u32) {
    let (w, h) = (field.width as f32, field.height as f32);
    // Clamped so even unchecked fractions give a box inside a non-empty field.
    let x0 = ((params.candidate_x.0 * w).floor().max(0.0) as u32).min(field.width - 1);
    let x1 = ((params.candidate_x.1 * w).ceil() as u32)
        .min(field.width)
        .max(x0 + 1);
    let y0 = ((params.candidate_y.0 * h).floor().max(0.0) as u32).min(field.height - 1);
    let y1 = ((params.candidate_y.1 * h).ceil() as u32)
        .min(field.height)
        .max(y0 + 1);
    (x0, x1, y0, y1)
}

/// Single-image VP: coarse grid over the candidate region, then every pixel within one coarse
/// step of the best coarse cell. `None` as for [`vote_candidates`].
#[must_use]
pub fn detect_vanishing_point(field: &OrientationField, params: &GaborVpParams) -> Option<GaborVp> {
    if !field.is_consistent() || params.validate().is_err() {
        return None;
    }
    let vs = voters(field, params);
    if let GaborCandidates::Camera { .. } = params.candidates {
        return detect_on_camera_grid(&vs, field, params);
    }
    let (x0, x1, y0, y1) = candidate_box(field, params);
    let step = params.coarse_step.max(1);
    let coarse: Vec<(u32, u32)> = (y0..y1)
        .step_by(step as usize)
        .flat_map(|y| (x0..x1).step_by(step as usize).map(move |x| (x, y)))
        .collect();
    let c = best_of(&vs, field, &coarse, params)?;
    let (cx, cy) = (c.point.x as u32, c.point.y as u32);
    let fine: Vec<(u32, u32)> = (cy.saturating_sub(step)
        ..cy.saturating_add(step).saturating_add(1).min(y1))
        .flat_map(|y| {
            (cx.saturating_sub(step)..cx.saturating_add(step).saturating_add(1).min(x1))
                .map(move |x| (x, y))
        })
        .collect();
    let f = best_of(&vs, field, &fine, params).unwrap_or(c);
    Some(GaborVp {
        candidates: coarse.len() + fine.len(),
        ..f
    })
}

/// The camera-direction search of [`GaborCandidates::Camera`] (work pixels).
fn detect_on_camera_grid(
    vs: &[Voter],
    field: &OrientationField,
    params: &GaborVpParams,
) -> Option<GaborVp> {
    let GaborCandidates::Camera {
        focal_per_width,
        principal_x,
        horizon_y,
        max_azimuth_deg,
        max_pitch_deg,
        coarse_deg,
        fine_deg,
    } = params.candidates
    else {
        return None;
    };
    let (w, h) = (field.width as f32, field.height as f32);
    let diag = (w * w + h * h).sqrt();
    let f = focal_per_width * w;
    let (cx, cy) = (principal_x * w - 0.5, horizon_y * h - 0.5);
    let at =
        |a: f32, b: f32| Point2::new(cx + f * a.to_radians().tan(), cy + f * b.to_radians().tan());
    let steps = |r: f32, s: f32| (r / s).floor() as i32;
    let (na, nb) = (
        steps(max_azimuth_deg, coarse_deg),
        steps(max_pitch_deg, coarse_deg),
    );
    let mut best: Option<(f32, f32, f32)> = None;
    let mut count = 0usize;
    let mut consider = |a: f32, b: f32, best: &mut Option<(f32, f32, f32)>| {
        let p = at(a, b);
        count += 1;
        let s = vote_at(p.x, p.y, vs, diag, params);
        if s > 0.0 && best.is_none_or(|(_, _, bs)| s > bs) {
            *best = Some((a, b, s));
        }
    };
    for j in -nb..=nb {
        for i in -na..=na {
            consider(i as f32 * coarse_deg, j as f32 * coarse_deg, &mut best);
        }
    }
    let (a0, b0, _) = best?;
    let nf = steps(coarse_deg, fine_deg);
    for j in -nf..=nf {
        for i in -nf..=nf {
            let (a, b) = (a0 + i as f32 * fine_deg, b0 + j as f32 * fine_deg);
            if a.abs() <= max_azimuth_deg + coarse_deg && b.abs() <= max_pitch_deg + coarse_deg {
                consider(a, b, &mut best);
            }
        }
    }
    let (a, b, score) = best?;
    Some(GaborVp {
        point: at(a, b),
        score,
        candidates: count,
    })
}

/// Sequence candidates (the non-uniform sampling of 4.2.2): dense windows of (w/10 × h/10) around each remembered VP plus
/// the sparse grid of `coarse_step` × 2 over the candidate region; deduplicated. Empty for
/// a field that is not [consistent](OrientationField::is_consistent) or invalid parameters.
#[must_use]
pub fn tracking_candidates(
    field: &OrientationField,
    memory: &[Point2<f32>],
    params: &GaborVpParams,
) -> Vec<(u32, u32)> {
    if !field.is_consistent() || params.validate().is_err() {
        return Vec::new();
    }
    let (x0, x1, y0, y1) = candidate_box(field, params);
    let (w, h) = (field.width as usize, field.height as usize);
    let mut mark = vec![false; w * h];
    let sparse = params.coarse_step.max(1).saturating_mul(2) as usize;
    for y in (y0 as usize..y1 as usize).step_by(sparse) {
        for x in (x0 as usize..x1 as usize).step_by(sparse) {
            mark[y * w + x] = true;
        }
    }
    let (hw, hh) = ((w / 20) as i64, (h / 20) as i64);
    for p in memory {
        if !(p.x.is_finite() && p.y.is_finite()) {
            continue;
        }
        let (px, py) = (p.x.round() as i64, p.y.round() as i64);
        // Saturating: a remembered point at ±3e38 casts to i64::MAX.
        for y in
            py.saturating_sub(hh).max(i64::from(y0))..=py.saturating_add(hh).min(i64::from(y1) - 1)
        {
            for x in px.saturating_sub(hw).max(i64::from(x0))
                ..=px.saturating_add(hw).min(i64::from(x1) - 1)
            {
                mark[y as usize * w + x as usize] = true;
            }
        }
    }
    mark.iter()
        .enumerate()
        .filter(|(_, m)| **m)
        .map(|(i, _)| ((i % w) as u32, (i / w) as u32))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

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
