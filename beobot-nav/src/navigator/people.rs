//! Telling people from walls in the laser scan: a return that lies farther than a tolerance
//! from the surface the previous scan saw (its returns and the straight pieces between
//! neighboring returns, brought into the current robot frame by the odometry) has moved.
//! The pieces matter for walls seen at a grazing angle: there neighboring beams hit the wall
//! far apart, and a small turn or step of the robot puts the new returns between the old
//! ones. The dissertation's robot (5.2.2.3) has no such test and spins at every blockage;
//! in a crowd the blocker is nearly always a person who will walk on.

use beobot_map::grid::LaserScan;
use nalgebra::{Point2, Rotation2, Vector2};

use super::{NavigatorParams, Odometry};

/// The previous scan's returns near the robot and when something last moved ahead.
#[derive(Debug, Clone, Default)]
pub(super) struct MotionDetector {
    previous: Vec<Point2<f32>>,
    /// Whether `previous[i]` and `previous[i + 1]` lie on one surface (neighboring beams,
    /// at most [`NavigatorParams::motion_surface_gap_m`] apart).
    joined: Vec<bool>,
    last_motion_s: Option<f64>,
}

impl MotionDetector {
    /// Compares this scan's returns within [`NavigatorParams::people_range_m`] with the
    /// previous scan's, after the robot moved by `odometry`; returns the number of moved
    /// returns in the lane ahead of the robot (`x > 0`, within
    /// [`NavigatorParams::people_lane_margin_m`] of the footprint's sides) and records the
    /// time when there are at least two.
    pub(super) fn update(
        &mut self,
        time_s: f64,
        scan: &LaserScan,
        odometry: Odometry,
        params: &NavigatorParams,
    ) -> usize {
        let (travelled_m, turned_rad) = (odometry.travelled_m, odometry.turned_rad);
        let range_m = params.people_range_m;
        let lane_m = params.plan.footprint.half_width_m + params.people_lane_margin_m;
        let tolerance_m = params.motion_tolerance_m;
        let stride = params.obstacle_stride;
        // Previous frame -> this frame: undo the translation along the mid-step heading,
        // then the rotation.
        let shift = Vector2::new(
            travelled_m * (turned_rad / 2.0).cos(),
            travelled_m * (turned_rad / 2.0).sin(),
        );
        let back = Rotation2::new(-turned_rad);
        let reach = range_m + tolerance_m + travelled_m.abs();
        let moved_prev: Vec<Point2<f32>> =
            self.previous.iter().map(|p| back * (p - shift)).collect();
        // The previous surface near enough to matter: returns, and pieces between joined
        // neighbors, within reach.
        let near = |p: &Point2<f32>| p.coords.norm() <= reach;
        let points: Vec<Point2<f32>> = moved_prev.iter().copied().filter(near).collect();
        let pieces: Vec<(Point2<f32>, Point2<f32>)> = moved_prev
            .windows(2)
            .zip(&self.joined)
            .filter(|(w, j)| **j && (near(&w[0]) || near(&w[1])))
            .map(|(w, _)| (w[0], w[1]))
            .collect();
        let mut current = Vec::new();
        let mut joined = Vec::new();
        let mut last: Option<(usize, Point2<f32>)> = None;
        for (i, (r, a)) in scan
            .ranges
            .iter()
            .zip(&scan.angles)
            .enumerate()
            .step_by(stride.max(1))
        {
            if !(scan.is_return(*r) && *r <= reach && a.is_finite()) {
                continue;
            }
            let q = Point2::new(r * a.cos(), r * a.sin());
            if let Some((j, p)) = last {
                joined
                    .push(i - j == stride.max(1) && (q - p).norm() <= params.motion_surface_gap_m);
            }
            last = Some((i, q));
            current.push(q);
        }
        let tol2 = tolerance_m * tolerance_m;
        let moved = if self.previous.is_empty() {
            0
        } else {
            current
                .iter()
                .filter(|q| q.x > 0.0 && q.y.abs() <= lane_m && q.coords.norm() <= range_m)
                .filter(|q| points.iter().all(|p| (*p - **q).norm_squared() > tol2))
                .filter(|q| {
                    pieces
                        .iter()
                        .all(|(a, b)| segment_distance2(**q, *a, *b) > tol2)
                })
                .count()
        };
        if moved >= 2 {
            self.last_motion_s = Some(time_s);
        }
        self.previous = current;
        self.joined = joined;
        moved
    }

    /// Whether something moved ahead within the last `memory_s` seconds.
    pub(super) fn recent(&self, time_s: f64, memory_s: f32) -> bool {
        self.last_motion_s
            .is_some_and(|t| time_s - t <= f64::from(memory_s))
    }

    /// Forgets the previous scan and the motion (after the robot was moved by hand).
    pub(super) fn reset(&mut self) {
        self.previous.clear();
        self.joined.clear();
        self.last_motion_s = None;
    }
}

/// Squared distance from `q` to the segment `a`–`b`.
fn segment_distance2(q: Point2<f32>, a: Point2<f32>, b: Point2<f32>) -> f32 {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let t = if len2 > 0.0 {
        ((q - a).dot(&ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (q - (a + ab * t)).norm_squared()
}
