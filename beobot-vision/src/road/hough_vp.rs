//! Vanishing point vote from Hough segments (dissertation 5.2.2.1, eqs. 5.5 and 5.6), with
//! candidates placed by the camera.
//!
//! The dissertation votes on one horizon row fixed for the Beobot camera. Here the candidates
//! are the directions of a band of camera pitch around that row: azimuths within
//! `±max_azimuth_deg` and pitches within `±max_pitch_deg`, both in steps of `step_deg`,
//! mapped to pixels through the focal length (`x = cx + f·tan(azimuth)`,
//! `y = horizon_y + f·tan(pitch)`), so the same parameters cover VPs outside the image and
//! other cameras. Each segment s votes for candidate p with eq. 5.5 in angular form,
//! `score(s,p) = (1 − γ / γ_max) · |s|`, γ the angle between s and the ray from its midpoint
//! to p; the posterior multiplies the temporal prior of eq. 5.6,
//! `max(floor, 1 − ∠(p, p_{t−1}) / prior_width)`. The winning cell is refined to the
//! length-weighted least-squares intersection of its supporting segments.

use nalgebra::{Matrix2, Point2, Vector2};

use crate::VisionError;
use crate::edges::LineSegment;
use crate::numeric::atan_small;

/// Parameters of the VP vote. The defaults are the Beobot 2.0 camera at 320×240 (focal
/// length 314 px, a 54° field; the Beobot 2.0 horizon row 130); build them for another
/// camera with [`HoughVpParams::for_camera`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct HoughVpParams {
    /// Focal length (pixels, finite, in `[0.001, 10^6]`). Default 314.0.
    pub focal_px: f32,
    /// Column of the principal point (pixels, finite, within ±10^6). Default 159.5.
    pub principal_x: f32,
    /// Row of the horizon of a level camera (pixels, finite, within ±10^6). Default 130.
    pub horizon_y: f32,
    /// Candidate pitches are within this many degrees of the horizon (finite, in `[0, 60]`).
    /// Default 20.
    pub max_pitch_deg: f32,
    /// Candidate azimuths are within this many degrees of the optical axis (finite, in
    /// `[0, 85]`). Default 60.
    pub max_azimuth_deg: f32,
    /// Spacing of the candidate directions (degrees, finite, in `[0.1, 10]`). Default 1.
    pub step_deg: f32,
    /// Largest angle between a segment and the ray to a candidate it votes for (degrees,
    /// finite, in `(0, 20]`): the angular form of eq. 5.5's mu. Default 2.
    pub max_gamma_deg: f32,
    /// Width of the temporal prior of eq. 5.6 (degrees, finite, positive). Default 15 (W/4
    /// at the Beobot camera).
    pub prior_width_deg: f32,
    /// Floor of the temporal prior (and its value with no previous VP). Default 0.1.
    pub prior_floor: f32,
    /// Segments of this length or less are dropped (pixels). Default 10.
    pub min_segment_length: f32,
    /// Segments within this many degrees of vertical are dropped: they point at the
    /// vertical vanishing point. Default 10.
    pub near_vertical_deg: f32,
    /// Weight of the votes of segments not wholly below the candidate (finite, in `[0, 1]`).
    /// The dissertation keeps only segments below the horizon (road edges); with the
    /// horizon unknown (pitch), segments above a candidate vote with this weight, so
    /// building edges still find a VP when the road shows none. Default 1 (YUD within 5°:
    /// 36 of 51 at 1, 32 at 0.5, 25 at 0.25).
    pub above_weight: f32,
}

impl Default for HoughVpParams {
    fn default() -> Self {
        Self {
            focal_px: 314.0,
            principal_x: 159.5,
            horizon_y: 130.0,
            max_pitch_deg: 20.0,
            max_azimuth_deg: 60.0,
            step_deg: 1.0,
            max_gamma_deg: 2.0,
            prior_width_deg: 15.0,
            prior_floor: 0.1,
            min_segment_length: 10.0,
            near_vertical_deg: 10.0,
            above_weight: 1.0,
        }
    }
}

impl HoughVpParams {
    /// The defaults for `camera`: its focal length and principal point, and the horizon row
    /// at the principal row plus the Beobot 2.0 10-row offset (of 240) below it.
    #[must_use]
    pub fn for_camera(camera: &super::Camera) -> Self {
        Self {
            focal_px: camera.focal_px,
            principal_x: camera.principal.x,
            horizon_y: camera.principal.y + 10.5 * camera.height as f32 / 240.0,
            min_segment_length: 10.0 * camera.width as f32 / 320.0,
            ..Self::default()
        }
    }

    /// The Beobot camera at `width`×`height` ([`HoughVpParams::for_camera`]).
    #[must_use]
    pub fn for_size(width: u32, height: u32) -> Self {
        Self::for_camera(&super::Camera::beobot(width, height))
    }

    /// Checks every field against the range its doc states.
    ///
    /// # Errors
    /// [`VisionError::InvalidParameter`] naming the first field out of range.
    pub fn validate(&self) -> Result<(), VisionError> {
        use crate::numeric::in_range;
        in_range("focal_px", self.focal_px, 1e-3, 1e6)?;
        in_range("principal_x", self.principal_x, -1e6, 1e6)?;
        in_range("horizon_y", self.horizon_y, -1e6, 1e6)?;
        in_range("max_pitch_deg", self.max_pitch_deg, 0.0, 60.0)?;
        in_range("max_azimuth_deg", self.max_azimuth_deg, 0.0, 85.0)?;
        in_range("step_deg", self.step_deg, 0.1, 10.0)?;
        in_range("max_gamma_deg", self.max_gamma_deg, 1e-3, 20.0)?;
        in_range(
            "prior_width_deg",
            self.prior_width_deg,
            f32::MIN_POSITIVE,
            f32::MAX,
        )?;
        in_range("prior_floor", self.prior_floor, 0.0, 1.0)?;
        in_range(
            "min_segment_length",
            self.min_segment_length,
            f32::MIN,
            f32::MAX,
        )?;
        in_range("near_vertical_deg", self.near_vertical_deg, 0.0, 90.0)?;
        in_range("above_weight", self.above_weight, 0.0, 1.0)?;
        Ok(())
    }

    fn grid(&self) -> (usize, usize) {
        let n = |r: f32| (r / self.step_deg).floor() as usize * 2 + 1;
        (n(self.max_azimuth_deg), n(self.max_pitch_deg))
    }

    fn candidate(&self, i: usize, j: usize) -> Point2<f32> {
        let (na, np) = self.grid();
        let a = (i as f32 - (na / 2) as f32) * self.step_deg;
        let b = (j as f32 - (np / 2) as f32) * self.step_deg;
        Point2::new(
            self.principal_x + self.focal_px * a.to_radians().tan(),
            self.horizon_y + self.focal_px * b.to_radians().tan(),
        )
    }

    /// The unit camera ray of pixel `p`.
    fn ray(&self, p: Point2<f32>) -> nalgebra::Vector3<f32> {
        nalgebra::Vector3::new(p.x - self.principal_x, p.y - self.horizon_y, self.focal_px)
            .normalize()
    }

    fn ray_angle_deg(&self, p: Point2<f32>, q: Point2<f32>) -> f32 {
        self.ray(p)
            .dot(&self.ray(q))
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees()
    }
}

/// Keeps the segments that can point at a horizontal vanishing point: longer than
/// `min_segment_length`, finite, and not within `near_vertical_deg` of vertical.
///
/// # Example
/// ```
/// use beobot_vision::edges::LineSegment;
/// use beobot_vision::road::hough_vp::{filter_segments, HoughVpParams};
/// let segs = [
///     LineSegment::new(100.0, 230.0, 140.0, 160.0), // kept
///     LineSegment::new(100.0, 230.0, 101.0, 160.0), // near vertical
///     LineSegment::new(100.0, 230.0, 103.0, 231.0), // too short
/// ];
/// assert_eq!(filter_segments(&segs, &HoughVpParams::default()).len(), 1);
/// ```
#[must_use]
pub fn filter_segments(segments: &[LineSegment], params: &HoughVpParams) -> Vec<LineSegment> {
    segments
        .iter()
        .copied()
        .filter(|s| {
            let len = s.length();
            if !len.is_finite() || len <= params.min_segment_length {
                return false;
            }
            let a = s.angle_deg().abs(); // 0..180
            (a - 90.0).abs() >= params.near_vertical_deg
        })
        .collect()
}

/// Eq. 5.5 in angular form: the vote of `segment` for the point `p`,
/// `(1 − γ/γ_max)·|s|` for γ < γ_max, γ the angle between the segment and the line from its
/// midpoint to `p`; 0 for a point on the segment or within 2 px + 10 % of its length past
/// an end (a segment says nothing about where it ends).
///
/// # Example
/// ```
/// use beobot_vision::edges::LineSegment;
/// use beobot_vision::road::hough_vp::{segment_vote, HoughVpParams};
/// use nalgebra::Point2;
/// let s = LineSegment::new(60.0, 230.0, 140.0, 150.0); // points at (160, 130)
/// let p = HoughVpParams::default();
/// assert!((segment_vote(&s, Point2::new(160.0, 130.0), &p) - s.length()).abs() < 1e-3);
/// assert_eq!(segment_vote(&s, Point2::new(200.0, 130.0), &p), 0.0);
/// ```
#[must_use]
pub fn segment_vote(segment: &LineSegment, p: Point2<f32>, params: &HoughVpParams) -> f32 {
    let g = gamma_deg(segment, p);
    if g < params.max_gamma_deg {
        (1.0 - g / params.max_gamma_deg) * segment.length()
    } else {
        0.0
    }
}

fn gamma_deg(segment: &LineSegment, p: Point2<f32>) -> f32 {
    let m = Point2::from((segment.p0.coords + segment.p1.coords) * 0.5);
    let d = segment.p1 - segment.p0;
    let v = p - m;
    let (ld, lv) = (d.norm(), v.norm());
    if !(ld > 0.0 && lv > 0.6 * ld + 2.0 && lv.is_finite()) {
        return f32::INFINITY;
    }
    let s = ((d.x * v.y - d.y * v.x).abs() / (ld * lv)).min(1.0);
    s.asin().to_degrees()
}

/// The winner of the vote.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct HorizonVp {
    /// VP x (pixels; may lie outside the image).
    pub x: f32,
    /// VP y (pixels).
    pub y: f32,
    /// Posterior score of the winning cell: sum_s score(s,p) · prior (eq. 5.6).
    pub score: f32,
    /// Indices (into the segment slice given) of the segments voting for the VP.
    pub support: Vec<usize>,
}

/// Eq. 5.6: the candidate with the largest prior-weighted vote sum, refined to the
/// least-squares intersection of its supporting segments. `previous` is the last frame's VP
/// (None on the first frame or without tracking). `Ok(None)` when no segment votes.
///
/// # Errors
/// [`VisionError::InvalidParameter`] for parameters out of range
/// ([`HoughVpParams::validate`]).
///
/// # Example
/// ```
/// use beobot_vision::edges::LineSegment;
/// use beobot_vision::road::hough_vp::{vote_vanishing_point, HoughVpParams};
/// // Two road edges meeting at (160, 130).
/// let segs = [LineSegment::new(60.0, 230.0, 140.0, 150.0), LineSegment::new(260.0, 230.0, 180.0, 150.0)];
/// let vp = vote_vanishing_point(&segs, None, &HoughVpParams::default()).unwrap().unwrap();
/// assert!((vp.x - 160.0).abs() < 0.01 && (vp.y - 130.0).abs() < 0.01);
/// assert_eq!(vp.support, vec![0, 1]);
/// ```
pub fn vote_vanishing_point(
    segments: &[LineSegment],
    previous: Option<Point2<f32>>,
    params: &HoughVpParams,
) -> Result<Option<HorizonVp>, VisionError> {
    params.validate()?;
    let (na, np) = params.grid();
    let mut acc = vec![0.0f32; na * np];
    let cols: Vec<f32> = (0..na).map(|i| params.candidate(i, 0).x).collect();
    let rows: Vec<f32> = (0..np).map(|j| params.candidate(0, j).y).collect();
    let tan_g = params.max_gamma_deg.to_radians().tan();
    // Cell sizes in pixels (spacing of neighboring candidates): a segment may pass anywhere
    // in a cell, so its angle is measured to the cell's nearest part and the vote does not
    // depend on where the grid happens to fall.
    let spacing = |v: &[f32], i: usize| {
        let n = v.len();
        if n < 2 {
            return 0.0;
        }
        let (a, b) = (v[i.saturating_sub(1)], v[(i + 1).min(n - 1)]);
        (b - a).abs() / (((i + 1).min(n - 1) - i.saturating_sub(1)) as f32)
    };
    let col_sp: Vec<f32> = (0..na).map(|i| spacing(&cols, i)).collect();
    let row_sp: Vec<f32> = (0..np).map(|j| spacing(&rows, j)).collect();
    let max_row_sp = row_sp.iter().copied().fold(0.0f32, f32::max);
    // A ray steeper than this (tangent of the angle to the segment) is surely at γ ≥ γ_max:
    // the margin of 10^-3 dwarfs the rounding of the arc tangent, so the vote skips it
    // without changing any total.
    let tan_reject = (f64::from(params.max_gamma_deg).to_radians().tan() * 1.001) as f32;
    for s in segments {
        let d = s.p1 - s.p0;
        let len = d.norm();
        if !(len > 0.0 && len.is_finite()) || d.x.abs() < 1e-6 {
            continue;
        }
        let u = d / len;
        let m = Point2::from((s.p0.coords + s.p1.coords) * 0.5);
        // The row ranges move little from one column to the next: walked from the last ones.
        let (mut lo, mut hi) = (0, 0);
        for (i, &cx) in cols.iter().enumerate() {
            let along = (cx - m.x) / u.x; // signed distance along the segment's line
            if along.abs() <= 0.5 * len {
                continue;
            }
            let yl = m.y + along * u.y;
            let dy = (along.abs() * tan_g + 0.5 * col_sp[i].max(max_row_sp)) / u.x.abs() + 1e-3;
            lo = partition_from(&rows, lo, |r| r < yl - dy);
            hi = partition_from(&rows, hi.max(lo), |r| r <= yl + dy);
            for (j, &ry) in rows.iter().enumerate().take(hi).skip(lo) {
                let slack = 0.5 * col_sp[i].max(row_sp[j]);
                // gamma_with_slack(s, (cx, ry), slack) with the segment's terms computed once.
                let v = Point2::new(cx, ry) - m;
                let lv = v.norm();
                if !(lv > 0.6 * len + 2.0 && lv.is_finite()) {
                    continue;
                }
                let t = ((d.x * v.y - d.y * v.x).abs() / len - slack).max(0.0) / lv;
                if t > tan_reject {
                    continue;
                }
                // t ≤ tan_reject < 0.4375: the inlined arc tangent (no libm call per ray).
                let g = atan_small(t).to_degrees();
                if g < params.max_gamma_deg {
                    let w = if s.p0.y > ry && s.p1.y > ry {
                        1.0
                    } else {
                        params.above_weight
                    };
                    acc[j * na + i] += w * (1.0 - g / params.max_gamma_deg) * len;
                }
            }
        }
    }
    let ray_prev = previous
        .filter(|q| q.x.is_finite() && q.y.is_finite())
        .map(|q| params.ray(q));
    let mut best: Option<(usize, f32)> = None;
    for (j, &ry) in rows.iter().enumerate() {
        for (i, &cx) in cols.iter().enumerate() {
            let sum = acc[j * na + i];
            // The prior is at most 1, so a sum at or below the best posterior cannot win.
            if sum <= 0.0 || best.is_some_and(|(_, b)| sum <= b) {
                continue;
            }
            let prior = match ray_prev {
                Some(rq) => (1.0
                    - params
                        .ray(Point2::new(cx, ry))
                        .dot(&rq)
                        .clamp(-1.0, 1.0)
                        .acos()
                        .to_degrees()
                        / params.prior_width_deg)
                    .max(params.prior_floor),
                None => params.prior_floor,
            };
            let post = sum * prior;
            if best.is_none_or(|(_, b)| post > b) {
                best = Some((j * na + i, post));
            }
        }
    }
    let Some((k, score)) = best else {
        return Ok(None);
    };
    let (ci, cj) = (k % na, k / na);
    let cell = params.candidate(ci, cj);
    let slack = 0.5 * col_sp[ci].max(row_sp[cj]);
    // The segments voting for the cell (its extent included) or for the point `p` itself.
    let support_at = |p: Point2<f32>| -> Vec<usize> {
        segments
            .iter()
            .enumerate()
            .filter(|(_, s)| {
                gamma_deg(s, p) < params.max_gamma_deg
                    || gamma_with_slack(s, cell, slack) < params.max_gamma_deg
            })
            .map(|(i, _)| i)
            .collect()
    };
    let cell_support = support_at(cell);
    // Refine within the cell's neighborhood: the intersection of the supporting lines.
    let p = intersect(segments, &cell_support)
        .filter(|p| params.ray_angle_deg(*p, cell) <= 2.0 * params.step_deg)
        .unwrap_or(cell);
    Ok(Some(HorizonVp {
        x: p.x,
        y: p.y,
        score,
        support: support_at(p),
    }))
}

/// `rows.partition_point(pred)` for a `pred` true on a prefix of `rows`, walked from `start`:
/// a few steps when the boundary moved little.
fn partition_from(rows: &[f32], start: usize, pred: impl Fn(f32) -> bool) -> usize {
    let mut k = start.min(rows.len());
    while k > 0 && !pred(rows[k - 1]) {
        k -= 1;
    }
    while k < rows.len() && pred(rows[k]) {
        k += 1;
    }
    k
}

/// γ of `segment` to the nearest point of a disc of radius `slack` around `p` (degrees).
fn gamma_with_slack(segment: &LineSegment, p: Point2<f32>, slack: f32) -> f32 {
    let m = Point2::from((segment.p0.coords + segment.p1.coords) * 0.5);
    let d = segment.p1 - segment.p0;
    let v = p - m;
    let (ld, lv) = (d.norm(), v.norm());
    if !(ld > 0.0 && lv > 0.6 * ld + 2.0 && lv.is_finite()) {
        return f32::INFINITY;
    }
    let perp = ((d.x * v.y - d.y * v.x).abs() / ld - slack).max(0.0);
    (perp / lv).atan().to_degrees()
}

/// Length-weighted least-squares intersection of the lines of `segments[idx]`.
fn intersect(segments: &[LineSegment], idx: &[usize]) -> Option<Point2<f32>> {
    let (mut a, mut b) = (Matrix2::<f64>::zeros(), Vector2::<f64>::zeros());
    for &i in idx {
        let s = segments[i];
        let d = (s.p1 - s.p0).cast::<f64>();
        let len = d.norm();
        if len <= 0.0 {
            continue;
        }
        let n = Vector2::new(-d.y, d.x) / len;
        let c = n.dot(&s.p0.coords.cast::<f64>());
        a += n * n.transpose() * len;
        b += n * c * len;
    }
    let p = a.try_inverse()? * b;
    (p.x.is_finite() && p.y.is_finite()).then(|| Point2::new(p.x as f32, p.y as f32))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq_5_5_angular_hand_values() {
        let p = HoughVpParams::default();
        // Horizontal segment centerd at (100, 100), length 20; a point 100 px along the line
        // and 1.745 px off it is 1° away: half the 2° tolerance.
        let s = LineSegment::new(90.0, 100.0, 110.0, 100.0);
        let off = 100.0 * 1f32.to_radians().tan();
        let v = segment_vote(&s, Point2::new(200.0, 100.0 + off), &p);
        assert!((v - 10.0).abs() < 0.05, "{v}");
        assert!((segment_vote(&s, Point2::new(0.0, 100.0), &p) - 20.0).abs() < 1e-4);
        assert_eq!(segment_vote(&s, Point2::new(200.0, 110.0), &p), 0.0);
        // A point on the segment itself or just past its end gets no vote.
        assert_eq!(segment_vote(&s, Point2::new(100.0, 100.0), &p), 0.0);
        assert_eq!(segment_vote(&s, Point2::new(113.0, 100.0), &p), 0.0);
    }

    #[test]
    fn finds_vp_outside_the_image() {
        let p = HoughVpParams::default();
        // Three lines meeting at (500, 120): 55° off axis at f = 314.
        let vp = Point2::new(500.0f32, 120.0);
        let segs: Vec<LineSegment> = [(50.0, 20.0), (60.0, 230.0), (150.0, 180.0)]
            .iter()
            .map(|&(x, y)| {
                let d = (vp - Point2::new(x, y)).normalize() * 60.0;
                LineSegment::new(x, y, x + d.x, y + d.y)
            })
            .collect();
        let r = vote_vanishing_point(&segs, None, &p).unwrap().unwrap();
        assert!(
            (r.x - 500.0).abs() < 0.5 && (r.y - 120.0).abs() < 0.5,
            "{r:?}"
        );
        assert_eq!(r.support, vec![0, 1, 2]);
    }

    #[test]
    fn prior_pulls_towards_previous() {
        let p = HoughVpParams::default();
        // One pair of lines meets at (60, 130), another equally long pair at (260, 130).
        let pair = |x: f32| {
            [
                LineSegment::new(x - 60.0, 190.0, x - 30.0, 160.0),
                LineSegment::new(x + 60.0, 190.0, x + 30.0, 160.0),
            ]
        };
        let segs: Vec<LineSegment> = pair(60.0).into_iter().chain(pair(260.0)).collect();
        let a = vote_vanishing_point(&segs, Some(Point2::new(60.0, 130.0)), &p)
            .unwrap()
            .unwrap();
        let b = vote_vanishing_point(&segs, Some(Point2::new(260.0, 130.0)), &p)
            .unwrap()
            .unwrap();
        assert!((a.x - 60.0).abs() < 0.5, "{a:?}");
        assert!((b.x - 260.0).abs() < 0.5, "{b:?}");
    }

    #[test]
    fn no_votes_no_vp() {
        let p = HoughVpParams::default();
        assert_eq!(vote_vanishing_point(&[], None, &p).unwrap(), None);
        let bad = HoughVpParams { step_deg: 0.0, ..p };
        assert!(vote_vanishing_point(&[], None, &bad).is_err());
    }

    #[test]
    fn camera_params() {
        let p = HoughVpParams::for_size(640, 480);
        assert!((p.focal_px - 628.05).abs() < 0.1, "{}", p.focal_px);
        assert_eq!((p.principal_x, p.horizon_y), (319.5, 260.5));
    }
}

#[cfg(test)]
mod proptests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn vp_finite_and_supported(segs in prop::collection::vec((-50f32..400.0, 0f32..260.0, -50f32..400.0, 0f32..260.0), 0..30), prev in prop::option::of((-100f32..420.0, 0f32..240.0))) {
            let p = HoughVpParams::default();
            let segs: Vec<LineSegment> = segs.into_iter().map(|(a, b, c, d)| LineSegment::new(a, b, c, d)).collect();
            let kept = filter_segments(&segs, &p);
            let prev = prev.map(|(x, y)| Point2::new(x, y));
            if let Some(vp) = vote_vanishing_point(&kept, prev, &p).unwrap() {
                prop_assert!(vp.x.is_finite() && vp.y.is_finite() && vp.score > 0.0);
                prop_assert!(!vp.support.is_empty());
            }
        }
    }
}
