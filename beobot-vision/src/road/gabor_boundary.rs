//! Road boundaries from the Gabor vanishing point (dissertation 4.2.2, fig. 4.5,
//! eqs. 4.4 and 4.5; Kong, Audibert & Ponce 2009), and the stateful Gabor
//! road recognizer.
//!
//! Rays leave the VP downwards at 20°..160° in 5° steps (29 rays; angle from +x towards +y, so
//! 90° is straight down, > 90° goes down-left). Each ray is scored by
//! GRVS × CD: eq. 4.4 `GRVS = (|B_max| / |l|)² / std(B_max)` (ray pixels binned by their
//! dominant orientation, std of the Gabor strength in the fullest bin, as the Beobot 2.0 implementation does) and eq. 4.5
//! `CD = diff(R1, R2) − diff(R_road, R1)` (mean RGB of the 20° fans inside and outside the
//! ray; until a road color is known, the mean of the fan straight down from the VP, the
//! road under the robot, stands in for R_road). The left boundary is the best ray
//! left of the vertical, the right one the best of the others
//! ([`BoundaryParams::first_edge_share`] optionally takes the first strong ray going out
//! from the vertical instead). The road middle is the middle of the bottom-row segment
//! between the boundaries.

use image::{GrayImage, RgbImage, imageops::FilterType};
use nalgebra::Point2;

use crate::VisionError;
use crate::road::gabor_vp::{
    GaborVpParams, OrientationField, detect_vanishing_point, orientation_field,
    tracking_candidates, vote_candidates,
};

/// Most boundary rays scored per frame (a ray spacing of 0.25 degrees over 180 degrees).
pub const MAX_RAYS: usize = 721;

/// The Gabor work size of a `w`×`h` frame: `work_width` columns at most (never more than
/// the frame), aspect kept, and narrowed so that it holds at most
/// [`crate::road::gabor_vp::MAX_WORK_PIXELS`] pixels.
fn work_size(w: u32, h: u32, work_width: u32) -> (u32, u32) {
    let height_at = |ww: u32| (u64::from(h) * u64::from(ww) / u64::from(w)).max(1);
    let mut ww = work_width.max(1).min(w);
    let max = crate::road::gabor_vp::MAX_WORK_PIXELS as u64;
    if height_at(ww) * u64::from(ww) > max {
        // ww * (h ww / w) <= max  <=>  ww <= sqrt(max w / h).
        ww = ((max as f64 * f64::from(w) / f64::from(h)).sqrt() as u32).clamp(1, ww);
        while ww > 1 && height_at(ww) * u64::from(ww) > max {
            ww -= 1;
        }
    }
    (ww, height_at(ww) as u32)
}

/// Parameters of the boundary search.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct BoundaryParams {
    /// Smallest ray angle (degrees, in `[0, 180]`). Default 20.
    pub min_angle_deg: f32,
    /// Largest ray angle (degrees, in `[min_angle_deg, 180]`). Default 160.
    pub max_angle_deg: f32,
    /// Ray spacing (degrees, in `[0.1, 180]`; at most [`MAX_RAYS`] rays are scored). Default 5.
    pub step_deg: f32,
    /// Fan width on each side of a ray (degrees, in `[0, 180]`). Default 20.
    pub fan_deg: f32,
    /// Weight of the road-color term of eq. 4.5 (finite, in `[0, 1e6]`). Default 1.
    pub road_color_weight: f32,
    /// Added to std(B_max) in eq. 4.4 so a flat bin does not divide by zero (finite, in
    /// `(0, 1e6]`). Default 1.
    pub std_epsilon: f32,
    /// Half-width (degrees, in `[0, 90]`) of the fan straight down from the VP whose mean
    /// color stands in for the road color of eq. 4.5 until one is known (a single image,
    /// or the first frame): the road under the robot, where the region estimator's search
    /// window looks too (4.2.1). 0 leaves eq. 4.5 without its road term then. Default 10.
    pub seed_fan_deg: f32,
    /// Which ray of a side is its boundary (finite, in `[0, 1]`). 1 keeps the dissertation's
    /// choice, the best GRVS × CD score. Below 1, the rays scoring at least this share of
    /// the side's best are candidates, and the one nearest the vertical (the road under the
    /// robot) that is a local maximum of the score wins: going out from the road, its
    /// boundary is the first strong edge, not the strongest, which on a street is often the
    /// outer edge of a sidewalk as grey as the road (eq. 4.5 cannot tell them apart).
    /// Without a positive score the best ray is taken. Default 1: on the CamVid tuning
    /// frames the first edge is as often a lane marking as a kerb.
    pub first_edge_share: f32,
}

impl Default for BoundaryParams {
    fn default() -> Self {
        Self {
            min_angle_deg: 20.0,
            max_angle_deg: 160.0,
            step_deg: 5.0,
            fan_deg: 20.0,
            road_color_weight: 1.0,
            std_epsilon: 1.0,
            seed_fan_deg: 10.0,
            first_edge_share: 1.0,
        }
    }
}

impl BoundaryParams {
    /// Checks every field against the range its doc states.
    ///
    /// # Errors
    /// [`VisionError::InvalidParameter`] naming the first field out of range.
    pub fn validate(&self) -> Result<(), VisionError> {
        use crate::numeric::in_range;
        in_range("min_angle_deg", self.min_angle_deg, 0.0, 180.0)?;
        in_range(
            "max_angle_deg",
            self.max_angle_deg,
            self.min_angle_deg,
            180.0,
        )?;
        in_range("step_deg", self.step_deg, 0.1, 180.0)?;
        in_range("fan_deg", self.fan_deg, 0.0, 180.0)?;
        in_range("road_color_weight", self.road_color_weight, 0.0, 1e6)?;
        in_range("std_epsilon", self.std_epsilon, f32::MIN_POSITIVE, 1e6)?;
        in_range("seed_fan_deg", self.seed_fan_deg, 0.0, 90.0)?;
        in_range("first_edge_share", self.first_edge_share, 0.0, 1.0)?;
        Ok(())
    }
}

/// One road boundary ray (work-image pixels).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct BoundaryRay {
    /// Ray angle (degrees, 90 = straight down).
    pub angle_deg: f32,
    /// Eq. 4.4 score.
    pub grvs: f32,
    /// Eq. 4.5 score.
    pub cd: f32,
    /// Where the ray leaves the image (bottom row or side).
    pub end: Point2<f32>,
}

impl BoundaryRay {
    /// x of the ray at row `y`, extrapolated (from its VP `vp`).
    #[must_use]
    pub fn x_at(&self, vp: Point2<f32>, y: f32) -> f32 {
        let a = self.angle_deg.to_radians();
        vp.x + (y - vp.y) * a.cos() / a.sin()
    }
}

fn ray_end(vp: Point2<f32>, angle: f32, w: f32, h: f32) -> Point2<f32> {
    let (s, c) = angle.to_radians().sin_cos();
    let mut t = (h - 1.0 - vp.y) / s;
    if c < -1e-6 {
        t = t.min((0.0 - vp.x) / c);
    } else if c > 1e-6 {
        t = t.min((w - 1.0 - vp.x) / c);
    }
    Point2::new(vp.x + t.max(0.0) * c, vp.y + t.max(0.0) * s)
}

/// Eq. 4.4 for the ray from `vp` at `angle_deg`; 0 for a field that is not
/// [consistent](OrientationField::is_consistent), a non-finite angle, or a VP outside the
/// field (the detectors' VPs are always inside; a far-off one would make the walk unbounded).
#[must_use]
pub fn grvs(
    field: &OrientationField,
    vp: Point2<f32>,
    angle_deg: f32,
    params: &BoundaryParams,
) -> f32 {
    if !(field.is_consistent() && vp.x.is_finite() && vp.y.is_finite() && angle_deg.is_finite()) {
        return 0.0;
    }
    let (w, h) = (field.width as f32, field.height as f32);
    if !((0.0..=w - 1.0).contains(&vp.x) && (0.0..=h - 1.0).contains(&vp.y)) {
        return 0.0;
    }
    let end = ray_end(vp, angle_deg, w, h);
    let len = (end - vp).norm();
    let n = len.floor() as usize;
    if n < 2 {
        return 0.0;
    }
    let (s, c) = angle_deg.to_radians().sin_cos();
    let mut bins: [Vec<f32>; 8] = Default::default();
    let mut total = 0usize;
    for i in 0..=n {
        let (x, y) = ((vp.x + i as f32 * c).round(), (vp.y + i as f32 * s).round());
        if x < 0.0 || y < 0.0 || x >= w || y >= h {
            continue;
        }
        let idx = y as usize * field.width as usize + x as usize;
        total += 1;
        bins[usize::from(field.argmax[idx]).min(7)].push(field.strength[idx]);
    }
    let Some(b) = bins.iter().max_by_key(|b| b.len()) else {
        return 0.0;
    };
    if total == 0 || b.len() < 2 {
        return 0.0;
    }
    let m = b.iter().sum::<f32>() / b.len() as f32;
    let sd = (b.iter().map(|v| (v - m).powi(2)).sum::<f32>() / b.len() as f32).sqrt();
    (b.len() as f32 / total as f32).powi(2) / (sd + params.std_epsilon)
}

/// Mean RGB of the pixels below the VP per 1° angle bin (0..180), for the fans of eq. 4.5.
struct AngleBins {
    sum: Vec<[f64; 3]>,
    n: Vec<usize>,
}

impl AngleBins {
    fn new(rgb: &RgbImage, vp: Point2<f32>) -> Self {
        let mut sum = vec![[0f64; 3]; 180];
        let mut n = vec![0usize; 180];
        let y0 = (vp.y.floor() + 1.0).max(0.0) as u32;
        for y in y0..rgb.height() {
            for x in 0..rgb.width() {
                let a = (y as f32 - vp.y).atan2(x as f32 - vp.x).to_degrees();
                let b = (a.floor() as i64).clamp(0, 179) as usize;
                let p = rgb.get_pixel(x, y);
                for k in 0..3 {
                    sum[b][k] += f64::from(p[k]);
                }
                n[b] += 1;
            }
        }
        Self { sum, n }
    }

    fn mean(&self, a0: f32, a1: f32) -> Option<[f32; 3]> {
        let (lo, hi) = (
            a0.max(0.0).round() as usize,
            (a1.min(180.0).round() as usize).min(180),
        );
        let (mut s, mut n) = ([0f64; 3], 0usize);
        for b in lo..hi {
            for (acc, v) in s.iter_mut().zip(self.sum[b]) {
                *acc += v;
            }
            n += self.n[b];
        }
        (n > 0).then(|| {
            [
                (s[0] / n as f64) as f32,
                (s[1] / n as f64) as f32,
                (s[2] / n as f64) as f32,
            ]
        })
    }
}

fn dist(a: [f32; 3], b: [f32; 3]) -> f32 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Both boundaries and the road color between them (work-image pixels).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RoadBoundaries {
    /// Left boundary (angle > 90°).
    pub left: Option<BoundaryRay>,
    /// Right boundary (angle ≤ 90°).
    pub right: Option<BoundaryRay>,
    /// Mean color of the fan between the two boundaries.
    pub road_color: Option<[f32; 3]>,
}

/// Scores all rays from `vp` by GRVS × CD and keeps the best on each side. No boundaries
/// for invalid parameters ([`BoundaryParams::validate`]), a non-finite VP, or a field that is
/// not [consistent](OrientationField::is_consistent).
#[must_use]
pub fn find_boundaries(
    field: &OrientationField,
    rgb: &RgbImage,
    vp: Point2<f32>,
    road_color: Option<[f32; 3]>,
    params: &BoundaryParams,
) -> RoadBoundaries {
    if params.validate().is_err()
        || !(field.is_consistent() && vp.x.is_finite() && vp.y.is_finite())
    {
        return RoadBoundaries {
            left: None,
            right: None,
            road_color: None,
        };
    }
    let bins = AngleBins::new(rgb, vp);
    let (w, h) = (field.width as f32, field.height as f32);
    let road_color = road_color.or_else(|| {
        (params.seed_fan_deg > 0.0)
            .then(|| bins.mean(90.0 - params.seed_fan_deg, 90.0 + params.seed_fan_deg))
            .flatten()
    });
    // Per side (left, right), the scored rays in order from the vertical outwards.
    let mut sides: [Vec<(f32, BoundaryRay)>; 2] = [Vec::new(), Vec::new()];
    let steps =
        ((params.max_angle_deg - params.min_angle_deg) / params.step_deg.max(0.1)).floor() as usize;
    for i in 0..=steps.min(MAX_RAYS - 1) {
        let a = params.min_angle_deg + i as f32 * params.step_deg;
        let left = a > 90.0;
        // Road side: towards the vertical.
        let (inner, outer) = if left {
            (
                bins.mean(a - params.fan_deg, a),
                bins.mean(a, a + params.fan_deg),
            )
        } else {
            (
                bins.mean(a, a + params.fan_deg),
                bins.mean(a - params.fan_deg, a),
            )
        };
        let (Some(r1), Some(r2)) = (inner, outer) else {
            continue;
        };
        let mut cd = dist(r1, r2);
        if let Some(rc) = road_color {
            cd -= params.road_color_weight * dist(rc, r1);
        }
        let g = grvs(field, vp, a, params);
        sides[usize::from(!left)].push((
            g * cd,
            BoundaryRay {
                angle_deg: a,
                grvs: g,
                cd,
                end: ray_end(vp, a, w, h),
            },
        ));
    }
    // Left rays were scored from the vertical out (rising angle), right ones towards it.
    sides[1].reverse();
    let best = [
        pick_boundary(&sides[0], params.first_edge_share),
        pick_boundary(&sides[1], params.first_edge_share),
    ];
    let [left, right] = best;
    let road_color = match (left, right) {
        (Some(l), Some(r)) => bins.mean(r.angle_deg, l.angle_deg),
        _ => None,
    };
    RoadBoundaries {
        left,
        right,
        road_color,
    }
}

/// The boundary among one side's `rays` (score, ray), ordered from the vertical outwards:
/// the best score, or with `share < 1` the first local maximum scoring at least `share`
/// of the best ([`BoundaryParams::first_edge_share`]).
fn pick_boundary(rays: &[(f32, BoundaryRay)], share: f32) -> Option<BoundaryRay> {
    let best = rays
        .iter()
        .copied()
        .reduce(|a, b| if b.0 > a.0 { b } else { a })?;
    if share >= 1.0 || best.0.is_nan() || best.0 <= 0.0 {
        return Some(best.1);
    }
    let floor = share * best.0;
    let score = |i: usize| rays.get(i).map_or(f32::NEG_INFINITY, |r| r.0);
    (0..rays.len())
        .find(|&i| {
            let s = rays[i].0;
            s >= floor && s >= score(i + 1) && (i == 0 || s >= score(i - 1))
        })
        .map(|i| rays[i].1)
}

/// The Gabor recognizer's output in input-image pixels.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct GaborRoad {
    /// Vanishing point.
    pub vp: Option<Point2<f32>>,
    /// Left boundary as (VP, exit point).
    pub left: Option<[Point2<f32>; 2]>,
    /// Right boundary as (VP, exit point).
    pub right: Option<[Point2<f32>; 2]>,
    /// Road middle on the bottom row (between the two boundaries, extrapolated along them);
    /// `None` when it falls outside the image (`0 ..= width − 1`): boundaries that cross
    /// before the bottom row are no road.
    pub center_x: Option<f32>,
    /// Mean road color between the boundaries.
    pub road_color: Option<[f32; 3]>,
}

impl GaborRoad {
    /// Middle of the two boundaries at row `y` (input pixels, extrapolated along the rays, so
    /// it may lie outside the image for a row far from the boundaries' exit points; the
    /// fusion drops such values); `None` when it is not finite.
    #[must_use]
    pub fn center_at(&self, y: f32) -> Option<f32> {
        let x = |s: &[Point2<f32>; 2]| {
            let d = s[1] - s[0];
            (d.y.abs() > 1e-6).then(|| s[0].x + (y - s[0].y) * d.x / d.y)
        };
        Some(0.5 * (x(self.left.as_ref()?)? + x(self.right.as_ref()?)?)).filter(|c| c.is_finite())
    }

    /// Middle of the visible road at row `y` of an image `width` pixels wide: each boundary's
    /// crossing of the row is clamped to the image (`0 ..= width − 1`) first, so a boundary
    /// leaving the image at the side counts the image edge as the road's visible edge. This
    /// is what the region estimator measures (its mask ends at the image edge), so the two
    /// measurements the Kalman fusion (dissertation 4.2.3) combines are of the same quantity;
    /// extrapolated along the rays, a wide road's middle can land far off the image. `None`
    /// when a boundary is missing or parallel to the row, or when the clamped crossings are
    /// in the wrong order (the boundaries cross above the row).
    #[must_use]
    pub fn visible_center_at(&self, y: f32, width: u32) -> Option<f32> {
        let hi = width.checked_sub(1)? as f32;
        let x = |s: &[Point2<f32>; 2]| {
            let d = s[1] - s[0];
            (d.y.abs() > 1e-6)
                .then(|| s[0].x + (y - s[0].y) * d.x / d.y)
                .filter(|v| v.is_finite())
                .map(|v| v.clamp(0.0, hi))
        };
        let (l, r) = (x(self.left.as_ref()?)?, x(self.right.as_ref()?)?);
        (l <= r).then_some(0.5 * (l + r))
    }
}

/// Stateful Gabor road recognizer: VP memory for the candidate windows (dense around the last VPs, dissertation 4.2.2) and the road
/// color of eq. 4.5 (its own, or fed back by the Kalman fusion).
///
/// Frame size: the memory holds work-image positions of one frame size. A frame of another
/// size than the previous one starts a new sequence: the VP memory and the road color are
/// cleared first (its parameters do not depend on the frame size, so no error is needed).
#[derive(Debug, Clone)]
pub struct GaborRoadTracker {
    vp: GaborVpParams,
    boundary: BoundaryParams,
    memory: Vec<Point2<f32>>,
    road_color: Option<[f32; 3]>,
    frames: usize,
    frame_size: Option<(u32, u32)>,
}

impl GaborRoadTracker {
    /// A tracker with no memory.
    #[must_use]
    pub fn new(vp: GaborVpParams, boundary: BoundaryParams) -> Self {
        Self {
            vp,
            boundary,
            memory: Vec::new(),
            road_color: None,
            frames: 0,
            frame_size: None,
        }
    }

    /// Forgets the VP memory and the road color (as a frame of a new size does).
    pub fn reset(&mut self) {
        self.memory.clear();
        self.road_color = None;
        self.frames = 0;
        self.frame_size = None;
    }

    /// R_road of eq. 4.5 as the tracker holds it (`None` until a frame or the Kalman
    /// feedback sets it).
    #[must_use]
    pub fn road_color(&self) -> Option<[f32; 3]> {
        self.road_color
    }

    /// Replaces R_road of eq. 4.5 (Kalman feedback, dissertation 4.2.3).
    pub fn set_road_color(&mut self, color: [f32; 3]) {
        if color.iter().all(|c| c.is_finite()) {
            self.road_color = Some(color);
        }
    }

    /// One frame. Without memory (first frame, or the first of a new size) the single-image
    /// search is used.
    ///
    /// # Errors
    /// As [`orientation_field`]; [`VisionError::EmptyImage`] for an empty frame;
    /// [`VisionError::InvalidParameter`] for parameters outside their documented ranges
    /// ([`GaborVpParams::validate`], [`BoundaryParams::validate`]);
    /// (The work image, the frame scaled to `work_width`, is narrowed further where it would
    /// exceed [`crate::road::gabor_vp::MAX_WORK_PIXELS`], so a tall frame is not refused.)
    pub fn update(&mut self, frame: &RgbImage) -> Result<GaborRoad, VisionError> {
        let (w, h) = frame.dimensions();
        if w == 0 || h == 0 {
            return Err(VisionError::EmptyImage {
                width: w,
                height: h,
            });
        }
        self.vp.validate()?;
        self.boundary.validate()?;
        if self.frame_size.is_some_and(|s| s != (w, h)) {
            self.reset();
        }
        self.frame_size = Some((w, h));
        // Never upscale: a narrow input is processed at its own width; a tall one at the
        // width that keeps the work image within MAX_WORK_PIXELS.
        let (ww, wh) = work_size(w, h, self.vp.work_width);
        let small = if (w, h) == (ww, wh) {
            frame.clone()
        } else {
            image::imageops::resize(frame, ww, wh, FilterType::Triangle)
        };
        let gray: GrayImage = image::DynamicImage::ImageRgb8(small.clone()).to_luma8();
        let field = orientation_field(&gray, &self.vp)?;
        let camera_grid = matches!(
            self.vp.candidates,
            crate::road::gabor_vp::GaborCandidates::Camera { .. }
        );
        let vp = if self.memory.is_empty() || camera_grid {
            detect_vanishing_point(&field, &self.vp)
        } else {
            let c = tracking_candidates(&field, &self.memory, &self.vp);
            vote_candidates(&field, &c, &self.vp)
        };
        self.frames += 1;
        let Some(vp) = vp else {
            return Ok(GaborRoad {
                vp: None,
                left: None,
                right: None,
                center_x: None,
                road_color: None,
            });
        };
        self.memory.push(vp.point);
        if self.memory.len() > self.vp.memory {
            self.memory.remove(0);
        }
        let b = find_boundaries(&field, &small, vp.point, self.road_color, &self.boundary);
        if let Some(c) = b.road_color {
            self.road_color = Some(c);
        }
        let (sx, sy) = (w as f32 / ww as f32, h as f32 / wh as f32);
        let up = |p: Point2<f32>| Point2::new((p.x + 0.5) * sx - 0.5, (p.y + 0.5) * sy - 0.5);
        let yb = wh as f32 - 1.0;
        let center_x = match (b.left, b.right) {
            (Some(l), Some(r)) => {
                Some((0.5 * (l.x_at(vp.point, yb) + r.x_at(vp.point, yb)) + 0.5) * sx - 0.5)
            }
            _ => None,
        }
        .filter(|&c| (0.0..=(w - 1) as f32).contains(&c));
        Ok(GaborRoad {
            vp: Some(up(vp.point)),
            left: b.left.map(|l| [up(vp.point), up(l.end)]),
            right: b.right.map(|r| [up(vp.point), up(r.end)]),
            center_x,
            road_color: b.road_color,
        })
    }
}

/// Single-image Gabor road recognition (no memory, no road-color prior).
///
/// # Errors
/// As [`GaborRoadTracker::update`].
///
/// # Example
/// ```
/// use beobot_vision::road::gabor_vp::GaborVpParams;
/// use beobot_vision::road::gabor_boundary::{detect_gabor_road, BoundaryParams};
/// let img = image::RgbImage::from_pixel(160, 120, image::Rgb([90, 90, 90]));
/// let r = detect_gabor_road(&img, &GaborVpParams::default(), &BoundaryParams::default()).unwrap();
/// assert!(r.vp.is_none() || r.vp.unwrap().x.is_finite());
/// ```
pub fn detect_gabor_road(
    frame: &RgbImage,
    vp: &GaborVpParams,
    boundary: &BoundaryParams,
) -> Result<GaborRoad, VisionError> {
    GaborRoadTracker::new(vp.clone(), *boundary).update(frame)
}

#[cfg(test)]
mod tests;
