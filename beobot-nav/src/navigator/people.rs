//! Telling people from walls in the laser scan: a return that lies farther than a tolerance
//! from every return of the previous scan (brought into the current robot frame by the
//! odometry) has moved. The dissertation's robot (5.2.2.3) has no such test and spins at
//! every blockage; in a crowd the blocker is nearly always a person who will walk on.

use beobot_map::grid::LaserScan;
use nalgebra::{Point2, Rotation2, Vector2};

use super::{NavigatorParams, Odometry};

/// The previous scan's returns near the robot and when something last moved ahead.
#[derive(Debug, Clone, Default)]
pub(super) struct MotionDetector {
    previous: Vec<Point2<f32>>,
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
        let previous: Vec<Point2<f32>> = self
            .previous
            .iter()
            .map(|p| back * (p - shift))
            .filter(|p| p.coords.norm() <= reach)
            .collect();
        let current: Vec<Point2<f32>> = scan
            .ranges
            .iter()
            .zip(&scan.angles)
            .step_by(stride.max(1))
            .filter(|(r, a)| scan.is_return(**r) && **r <= reach && a.is_finite())
            .map(|(r, a)| Point2::new(r * a.cos(), r * a.sin()))
            .collect();
        let tol2 = tolerance_m * tolerance_m;
        let moved = if self.previous.is_empty() {
            0
        } else {
            current
                .iter()
                .filter(|q| q.x > 0.0 && q.y.abs() <= lane_m && q.coords.norm() <= range_m)
                .filter(|q| previous.iter().all(|p| (*p - **q).norm_squared() > tol2))
                .count()
        };
        if moved >= 2 {
            self.last_motion_s = Some(time_s);
        }
        self.previous = current;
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
        self.last_motion_s = None;
    }
}
