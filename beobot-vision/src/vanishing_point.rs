//! Vanishing point voting on the horizon line from Hough segments (dissertation 5.2.2.1, eqs. 5.5 and
//! 5.6; INVT `BeoRoadFinder`; algorithms.md V9 items 2–4).
//!
//! Segments are filtered (too short, above the horizon, near vertical, near horizontal), then
//! every candidate point p on the horizon line (spacing W/16) collects
//! eq. 5.5 `score(s,p) = (1 − |hintercept(s) − p| / mu) · |s|` from segments that point at it,
//! weighted by the temporal prior of eq. 5.6 in the code's form
//! `max(floor, 1 − |p − psi_{t−1}| / (W/4))` (A15).

use crate::VisionError;
use crate::edges::LineSegment;

/// Parameters of the horizon-line VP vote. Pixel values are for a 320×240 image (BeoRoadFinder
/// constants, algorithms.md V9); [`HoughVpParams::for_size`] scales them to another size.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct HoughVpParams {
    /// Row of the horizon line (pixels). Default 130.
    pub horizon_y: f32,
    /// Row of the horizon-support line (pixels). Default 150.
    pub support_y: f32,
    /// Spacing of VP candidates along the horizon (pixels). Default 20 (= W/16).
    pub spacing: f32,
    /// First candidate x (pixels). Default −80 (= −W/4).
    pub x_min: f32,
    /// Last candidate x (pixels). Default 400 (= W + W/4).
    pub x_max: f32,
    /// mu of eq. 5.5 (pixels). Default 40 (= W/8).
    pub mu: f32,
    /// Width of the temporal prior of eq. 5.6 (pixels). Default 80 (= W/4, code form, A15).
    pub prior_width: f32,
    /// Floor of the temporal prior (and its value with no previous VP). Default 0.1.
    pub prior_floor: f32,
    /// Segments of this length or less are dropped (pixels). Default 5.
    pub min_segment_length: f32,
    /// Slack of the code's direction test (pixels): a segment rising to the right may vote
    /// only for p ≥ intercept − slack, one rising to the left only for p ≤ intercept + slack.
    /// Default 10.
    pub direction_slack: f32,
    /// Segments within this many degrees of vertical are dropped. Default 10 (the code's
    /// (80, 100) band).
    pub near_vertical_deg: f32,
    /// Segments within this many degrees of horizontal are dropped (dissertation names the filter; the
    /// code has none, a small band keeps eq. 5.5 well conditioned). Default 5.
    pub near_horizontal_deg: f32,
}

impl Default for HoughVpParams {
    fn default() -> Self {
        Self {
            horizon_y: 130.0,
            support_y: 150.0,
            spacing: 20.0,
            x_min: -80.0,
            x_max: 400.0,
            mu: 40.0,
            prior_width: 80.0,
            prior_floor: 0.1,
            min_segment_length: 5.0,
            direction_slack: 10.0,
            near_vertical_deg: 10.0,
            near_horizontal_deg: 5.0,
        }
    }
}

impl HoughVpParams {
    /// The defaults scaled from 320×240 to `width`×`height` (lengths in x by width/320,
    /// rows by height/240).
    #[must_use]
    pub fn for_size(width: u32, height: u32) -> Self {
        let d = Self::default();
        let sx = width as f32 / 320.0;
        let sy = height as f32 / 240.0;
        Self {
            horizon_y: d.horizon_y * sy,
            support_y: d.support_y * sy,
            spacing: d.spacing * sx,
            x_min: d.x_min * sx,
            x_max: d.x_max * sx,
            mu: d.mu * sx,
            prior_width: d.prior_width * sx,
            direction_slack: d.direction_slack * sx,
            ..d
        }
    }

    /// Checks the fields: spacing, mu and prior width positive and finite, a finite
    /// candidate range with `x_max ≥ x_min` (at most 100,000 candidates are voted), finite
    /// rows, and the other fields finite.
    ///
    /// # Errors
    /// [`VisionError::InvalidParameter`] naming the first field out of range.
    pub fn validate(&self) -> Result<(), VisionError> {
        for (v, n) in [
            (self.prior_floor, "prior_floor"),
            (self.min_segment_length, "min_segment_length"),
            (self.direction_slack, "direction_slack"),
            (self.near_vertical_deg, "near_vertical_deg"),
            (self.near_horizontal_deg, "near_horizontal_deg"),
        ] {
            crate::numeric::in_range(n, v, f32::MIN, f32::MAX)?;
        }
        let bad = |name: &'static str| VisionError::InvalidParameter {
            name,
            reason: "must be positive and finite".into(),
        };
        for (v, n) in [
            (self.spacing, "spacing"),
            (self.mu, "mu"),
            (self.prior_width, "prior_width"),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(n));
            }
        }
        if !(self.x_min.is_finite() && self.x_max.is_finite() && self.x_max >= self.x_min) {
            return Err(VisionError::InvalidParameter {
                name: "x_max",
                reason: "candidate range must be finite with x_max >= x_min".into(),
            });
        }
        if !(self.horizon_y.is_finite() && self.support_y.is_finite()) {
            return Err(bad("horizon_y"));
        }
        Ok(())
    }
}

/// Keeps the segments that can belong to a road boundary (algorithms.md V9 item 2): longer
/// than `min_segment_length`, both end points below the horizon, at least one below the
/// support line, neither near vertical nor near horizontal.
///
/// # Example
/// ```
/// use beobot_vision::edges::LineSegment;
/// use beobot_vision::vanishing_point::{filter_segments, HoughVpParams};
/// let segs = [
///     LineSegment::new(100.0, 230.0, 140.0, 160.0), // kept
///     LineSegment::new(100.0, 120.0, 140.0, 60.0),  // above the horizon
///     LineSegment::new(100.0, 230.0, 101.0, 160.0), // near vertical
/// ];
/// assert_eq!(filter_segments(&segs, &HoughVpParams::default()).len(), 1);
/// ```
#[must_use]
pub fn filter_segments(segments: &[LineSegment], params: &HoughVpParams) -> Vec<LineSegment> {
    segments
        .iter()
        .copied()
        .filter(|s| {
            if s.length().is_nan() || s.length() <= params.min_segment_length {
                return false;
            }
            let (lo, hi) = s.lower_first();
            if !(hi.y > params.horizon_y && lo.y > params.support_y) {
                return false;
            }
            let a = s.angle_deg().abs(); // 0..180
            let from_vertical = (a - 90.0).abs();
            let from_horizontal = a.min(180.0 - a);
            from_vertical >= params.near_vertical_deg
                && from_horizontal >= params.near_horizontal_deg
        })
        .collect()
}

/// Eq. 5.5 vote of one segment for candidate x `p` on the horizon; 0 unless the segment's
/// horizon intercept lies within mu of p and the segment points towards p (BeoRoadFinder's
/// order test `p1.x <= p2.x <= intercept <= p.x + slack`, p1 the lower end point, or its
/// mirror image).
#[must_use]
pub fn segment_vote(segment: &LineSegment, p: f32, params: &HoughVpParams) -> f32 {
    let Some(ic) = segment.x_at_y(params.horizon_y) else {
        return 0.0;
    };
    let dist = (ic - p).abs();
    if dist.is_nan() || dist >= params.mu {
        return 0.0;
    }
    let (lo, hi) = segment.lower_first();
    let slack = params.direction_slack;
    let towards = (lo.x <= hi.x && hi.x <= ic && ic <= p + slack)
        || (lo.x >= hi.x && hi.x >= ic && ic >= p - slack);
    if !towards {
        return 0.0;
    }
    (1.0 - dist / params.mu) * segment.length()
}

/// The winner of the horizon-line vote.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct HorizonVp {
    /// VP x (pixels).
    pub x: f32,
    /// VP y = the horizon row (pixels).
    pub y: f32,
    /// Posterior score sum_s score(s,p) · prior (eq. 5.6).
    pub score: f32,
    /// Indices (into the segment slice given) of the segments with a positive vote.
    pub support: Vec<usize>,
}

/// Eq. 5.6: the candidate with the largest prior-weighted vote sum. `previous_x` is psi_{t−1}
/// (None on the first frame or without tracking). Returns `Ok(None)` when no segment votes.
///
/// # Errors
/// [`VisionError::InvalidParameter`] for a non-positive spacing, mu or prior width, or an
/// inverted candidate range.
///
/// # Example
/// ```
/// use beobot_vision::edges::LineSegment;
/// use beobot_vision::vanishing_point::{vote_vanishing_point, HoughVpParams};
/// // Two road edges meeting at (160, 130).
/// let segs = [LineSegment::new(60.0, 230.0, 140.0, 150.0), LineSegment::new(260.0, 230.0, 180.0, 150.0)];
/// let vp = vote_vanishing_point(&segs, None, &HoughVpParams::default()).unwrap().unwrap();
/// assert_eq!((vp.x, vp.y), (160.0, 130.0));
/// assert_eq!(vp.support, vec![0, 1]);
/// ```
pub fn vote_vanishing_point(
    segments: &[LineSegment],
    previous_x: Option<f32>,
    params: &HoughVpParams,
) -> Result<Option<HorizonVp>, VisionError> {
    params.validate()?;
    // Saturating: x_max − x_min may overflow to inf; at most 100,000 candidates are voted.
    let n = (((params.x_max - params.x_min) / params.spacing).floor() as usize).saturating_add(1);
    let mut best: Option<(f32, f32)> = None;
    for i in 0..n.min(100_000) {
        let p = params.x_min + i as f32 * params.spacing;
        let sum: f32 = segments.iter().map(|s| segment_vote(s, p, params)).sum();
        if sum <= 0.0 {
            continue;
        }
        let prior = match previous_x {
            Some(q) if q.is_finite() => {
                (1.0 - (p - q).abs() / params.prior_width).max(params.prior_floor)
            }
            _ => params.prior_floor,
        };
        let post = sum * prior;
        if best.is_none_or(|(_, b)| post > b) {
            best = Some((p, post));
        }
    }
    Ok(best.map(|(x, score)| HorizonVp {
        x,
        y: params.horizon_y,
        score,
        support: segments
            .iter()
            .enumerate()
            .filter(|(_, s)| segment_vote(s, x, params) > 0.0)
            .map(|(i, _)| i)
            .collect(),
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq_5_5_hand_values() {
        let p = HoughVpParams::default();
        // Intercept at x = 150 (line through (70,210) and (150,130)), length of the part given.
        let s = LineSegment::new(70.0, 210.0, 130.0, 150.0);
        assert_eq!(s.x_at_y(130.0), Some(150.0));
        let len = s.length();
        assert!((segment_vote(&s, 160.0, &p) - 0.75 * len).abs() < 1e-4);
        assert!((segment_vote(&s, 150.0, &p) - len).abs() < 1e-4);
        assert_eq!(segment_vote(&s, 190.0, &p), 0.0);
        // Rising to the right with its intercept 15 px right of p: beyond the 10 px slack.
        assert_eq!(segment_vote(&s, 135.0, &p), 0.0);
        assert!(segment_vote(&s, 141.0, &p) > 0.0);
        // The mirrored case.
        let r = LineSegment::new(250.0, 210.0, 190.0, 150.0);
        assert_eq!(r.x_at_y(130.0), Some(170.0));
        assert_eq!(segment_vote(&r, 185.0, &p), 0.0);
        assert!((segment_vote(&r, 160.0, &p) - 0.75 * r.length()).abs() < 1e-4);
    }

    #[test]
    fn prior_pulls_towards_previous() {
        let p = HoughVpParams::default();
        // Equal evidence at x = 100 and x = 220.
        let segs = [
            LineSegment::new(0.0, 230.0, 64.0, 166.0),
            LineSegment::new(320.0, 230.0, 256.0, 166.0),
        ];
        let a = vote_vanishing_point(&segs, Some(100.0), &p)
            .unwrap()
            .unwrap();
        let b = vote_vanishing_point(&segs, Some(220.0), &p)
            .unwrap()
            .unwrap();
        assert_eq!(a.x, 100.0);
        assert_eq!(b.x, 220.0);
        // Prior 1 at the previous VP vs floor 0.1 on the first frame.
        assert!(
            (a.score
                / vote_vanishing_point(&segs, None, &p)
                    .unwrap()
                    .unwrap()
                    .score
                - 10.0)
                .abs()
                < 1e-3
        );
    }

    #[test]
    fn no_votes_no_vp() {
        let p = HoughVpParams::default();
        assert_eq!(vote_vanishing_point(&[], None, &p).unwrap(), None);
        let bad = HoughVpParams { spacing: 0.0, ..p };
        assert!(vote_vanishing_point(&[], None, &bad).is_err());
    }

    #[test]
    fn scaled_params() {
        let p = HoughVpParams::for_size(640, 480);
        assert_eq!(
            (p.horizon_y, p.spacing, p.mu, p.x_min),
            (260.0, 40.0, 80.0, -160.0)
        );
    }
}

#[cfg(test)]
mod proptests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn vp_finite_and_on_grid(segs in prop::collection::vec((-50f32..400.0, 0f32..260.0, -50f32..400.0, 0f32..260.0), 0..30), prev in prop::option::of(-100f32..420.0)) {
            let p = HoughVpParams::default();
            let segs: Vec<LineSegment> = segs.into_iter().map(|(a, b, c, d)| LineSegment::new(a, b, c, d)).collect();
            let kept = filter_segments(&segs, &p);
            if let Some(vp) = vote_vanishing_point(&kept, prev, &p).unwrap() {
                prop_assert!(vp.x.is_finite() && vp.score > 0.0);
                prop_assert!(((vp.x - p.x_min) / p.spacing).fract().abs() < 1e-3);
                prop_assert!(!vp.support.is_empty());
            }
        }
    }
}
