//! The [`NavigatorParams`]: the dissertation's values where it gives them (5.2.2, 5.3.2,
//! 3.2.1), ours (with the reason) where it does not.

use crate::NavError;
use crate::error::{check_finite, check_non_negative, check_positive};
use crate::footprint::Footprint;
use crate::heading::{LateralParams, PidParams};
use crate::local_planning::LocalPlanParams;
use crate::robot::{MotorCaps, MotorCommand, motor_to_velocity};
use beobot_map::local_grid::LocalGridParams;

use super::LateralTarget;

/// Parameters of the [`Navigator`](super::Navigator); `Default` is the dissertation's set-up (cited per field).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct NavigatorParams {
    /// The per-frame planner (eqs. 5.8–5.12 and the DWA; the DWA's rotation speeds limited
    /// to what the motor commands of [`Self::caps`] drive, 0.98 rad/s; the footprint the
    /// 0.6 m square of 5.2.2.3 plus a 5 cm margin).
    pub plan: LocalPlanParams,
    /// The local grid (5.2.2: 64 × 64 cells of 15 cm).
    pub grid: LocalGridParams,
    /// The eq. 5.7 lateral filter (`long(g)` = 7.2 m, 5 mm per update).
    pub lateral: LateralParams,
    /// Gain of the eq. 5.7 lateral angle in the DWA goal heading (ours: 5; the Beobot 2.0
    /// code's 2.5 brings the robot back from a dodge with a time constant of about 4 s at
    /// 0.7 m/s, and in the high crowds of Table 5.1, a dodge every few seconds, keeps it a
    /// median 0.5 m off the road center in our simulator; 5 halves both). The same gain
    /// steers beobot-sim's camera mode, the road recognizer on rendered views, within
    /// 0.05 m median of the center. The correction applies only on a recent offset
    /// ([`Self::road_timeout_s`]).
    pub lateral_gain: f32,
    /// Where the robot is held laterally (default [`LateralTarget::Locked`], 5.2.2.1).
    pub lateral_target: LateralTarget,
    /// The heading PID used for turning in place and for straight dead-end driving. The
    /// dissertation (4.2.3) gives no gains; the default `kp = 2 /s, ki = 0.1 /s², kd = 0.05`,
    /// output limited to the DWA's largest rotation speed, turns 90° in about 1.5 s without
    /// overshoot beyond the 5° tolerance in this crate's tests.
    pub heading_pid: PidParams,
    /// The remote control's caps for the motor conversion (0.33, 0.1).
    pub caps: MotorCaps,
    /// The turn starts when the estimate is this close to the end of a leg, meters (0.3).
    pub turn_start_m: f32,
    /// A turn ends when the heading is within this of the new segment's, radians (5°).
    pub turn_tolerance_rad: f32,
    /// Below this change of direction an intersection is passed straight, radians (10°).
    pub straight_tolerance_rad: f32,
    /// The robot stops when the estimate is this close to the destination, meters (0.5).
    pub arrival_m: f32,
    /// A leg's end (a turn, a straight continuation, the arrival) is taken only once the
    /// estimate has put the robot within [`Self::turn_start_m`] (or [`Self::arrival_m`])
    /// of it for this long, seconds (ours: 0.25, four estimates at 10 Hz, 0.18 m at
    /// 0.7 m/s). The Monte-Carlo estimate's cluster mean can jump for a frame or two to
    /// another cluster, on the next leg or on a side road at the leg's far end; a turn
    /// started on such a jump left the road 20 m before the intersection in beobot-sim's
    /// camera mode.
    pub leg_end_confirm_s: f32,
    /// A leg's end also needs the odometry: the forward travel since the leg began (the
    /// navigator's start or the previous leg's end) must be at least the leg's length less
    /// this slack, meters, plus [`Self::leg_odometry_slack_fraction`] of the length (ours:
    /// 1 m; wheel slip, and where on the node the previous turn ended). The Monte-Carlo
    /// estimate can jump ahead to the particles piled up at the route's dead end (they stay
    /// there, 5.2.1): beobot-sim's robot stopped 17 m short of the destination on one.
    /// Travel cannot fall short of progress along the road (dodges only add to it). After
    /// [`super::Navigator::restart_at`] the leg's travel is unknown and the estimate
    /// alone counts. `f32::INFINITY` disables the check.
    pub leg_odometry_slack_m: f32,
    /// The slack's share of the leg's length (ours: 0.01, a 1 % wheel-radius error).
    pub leg_odometry_slack_fraction: f32,
    /// On the last leg the odometry may also end the route: once the forward travel has
    /// covered the leg's length while the estimate is within this many meters of the
    /// destination, the robot stops there (ours: 8 m). The estimate lags the robot by a few
    /// meters where landmarks are scarce, and beobot-sim's robot drove past its goal into
    /// the road's end on such a lag.
    pub arrival_lag_m: f32,
    /// On the last leg, once the destination is nearer than the local grid's ring, the
    /// intermediate goal is the cell at the destination's distance along the road, but at
    /// least this far ahead, meters (ours: 1.5, beyond the footprint's front; the
    /// dissertation's goal is always on the ring, 5.2.2.3, which at a road's end lies in
    /// whatever closes the road).
    pub final_goal_min_m: f32,
    /// A road observation older than this is not followed (the map's heading is), and the
    /// eq. 5.7 lateral correction is not applied without a lateral offset this recent,
    /// seconds (0.5).
    pub road_timeout_s: f32,
    /// No landmark match for this long stops the robot and spins it 360° (3.2.1: 5 s);
    /// `f32::INFINITY` disables it.
    pub no_match_spin_s: f32,
    /// Rotation speed of the 360° spins, rad/s (the largest the motor commands reach,
    /// 0.98 rad/s; the Beobot's −0.8 recovery command asked for more than the motors give).
    pub spin_rate_radps: f32,
    /// A dead end ahead is driven into while this much is free, meters (Beobot 2.0 code:
    /// 10 cells of 15 cm).
    pub dead_end_free_m: f32,
    /// Fraction of the largest speed driven straight into a near dead end (0.4, the DWA's
    /// desired speed at a dead end).
    pub dead_end_speed_fraction: f32,
    /// When the planner finds no path or no admissible arc, the robot first stops and waits
    /// this long for the way to clear before it takes the dead-end measures, seconds (2;
    /// ours: the dissertation's robot reacts at once, which in a crowd spins it needlessly).
    pub no_path_wait_s: f32,
    /// A laser return farther than this from every return of the previous scan (moved into
    /// this frame by the odometry) has moved, meters (ours: 0.08, twice the UTM-30LX's 1°
    /// beam spacing at 2.5 m plus its noise; a person walking at 1.4 m/s moves 0.14 m in
    /// a 10 Hz step).
    pub motion_tolerance_m: f32,
    /// Neighboring returns (adjacent sampled beams) at most this far apart are taken to lie
    /// on one surface, and a return on the straight piece between two of the previous scan's
    /// has not moved, meters (ours: 1; a wall seen at a grazing angle is hit this far apart
    /// by beams 1° apart at 1.4 m, and rotating in place put new returns between the old
    /// ones, which read as people).
    pub motion_surface_gap_m: f32,
    /// Moved returns ahead of the robot within this range mean people are in the way,
    /// meters (ours: 2.5) ...
    pub people_range_m: f32,
    /// ... and no farther to either side of the footprint than this, meters (ours: 0.7:
    /// the lane a person would block; people passing beside it do not).
    pub people_lane_margin_m: f32,
    /// A blockage with motion ahead within this many seconds is taken for people, who walk
    /// on: the robot waits (and backs off when one stands close) instead of taking the
    /// dead-end measures, seconds (ours: 4). A blockage that stays still that long is a
    /// real dead end (5.2.2.3).
    pub people_memory_s: f32,
    /// Having waited this long for people, the robot backs off when a return lies within
    /// [`Self::back_off_gap_m`] of its front, seconds (ours: 1; the dissertation names
    /// moving backwards as the recovery it lacked, 5.2.2.3).
    pub back_off_after_s: f32,
    /// The clearance to the footprint's front the robot restores by backing off, meters
    /// (ours: 0.4).
    pub back_off_gap_m: f32,
    /// Backing-off speed, m/s (ours: 0.2, braked within 4 cm by the motor model's
    /// acceleration).
    pub back_off_speed_mps: f32,
    /// The most the robot backs off per blockage, meters (ours: 0.6). It backs off only
    /// into a rear lane that the scan covers and shows free and that the local grid knows
    /// to be free: a lane in the laser's blind sector (behind the UTM-30LX's 270°) may hold
    /// a person who walked in unseen while the robot waited, so the robot with the Beobot's
    /// laser never backs off.
    pub back_off_max_m: f32,
    /// A spin in place (dead end, no landmark match) starts only when no return lies within
    /// the circle the footprint sweeps plus this, meters (ours: 0.05); the no-match spin
    /// also waits while people are in the way.
    pub spin_clearance_m: f32,
    /// A robot blocked by a still obstacle while facing more than this away from the road
    /// first turns in place towards the road before it takes the dead-end measures,
    /// radians (ours: 30°).
    pub align_tolerance_rad: f32,
    /// Every `obstacle_stride`-th laser return is given to the band and the DWA (4: 1° for
    /// the UTM-30LX, 3.5 cm apart at 2 m and three beams on a person at 10 m; the DWA's
    /// contact test was a quarter of a simulated step at 0.5°).
    pub obstacle_stride: usize,
    /// Every `grid_stride`-th laser return is written into the local grid, and a beam
    /// without a return is traced as free only to the grid's corner (4: 1° for the
    /// UTM-30LX, 12 cm apart at the grid's 6.8 m corner, less than its 15 cm cells; the
    /// ray tracing was a fifth of a simulated step at every beam).
    pub grid_stride: usize,
}

impl Default for NavigatorParams {
    fn default() -> Self {
        let mut plan = LocalPlanParams::default();
        let caps = MotorCaps::default();
        // The Beobot code's window reaches v(rot_cap) 4 / 0.51, but its command conversion
        // (5.2.2.3) turns at most v(rot_cap) 2 / 0.51 at a full rotation command: arcs
        // beyond that are promised by the DWA and not driven, and cut corners into people.
        let turn_max = motor_to_velocity(
            MotorCommand {
                translation: 0.0,
                rotation: 1.0,
            },
            &caps,
        )
        .w_radps
        .abs();
        plan.dwa.max_yaw_rate_radps = plan.dwa.max_yaw_rate_radps.min(turn_max);
        // The 0.6 m square body plus 5 cm all round: the DWA's contact test and the band
        // have no margin of their own, and a person standing by the robot may be as close
        // as 5 cm to the circle it sweeps.
        plan.footprint = Footprint {
            half_length_m: 0.35,
            half_width_m: 0.35,
        };
        let w_max = plan.dwa.max_yaw_rate_radps;
        Self {
            heading_pid: PidParams::new(2.0, 0.1, 0.05)
                .with_output_limit(w_max)
                .with_integral_limit(1.0),
            spin_rate_radps: w_max,
            plan,
            grid: LocalGridParams::default(),
            lateral: LateralParams::default(),
            lateral_gain: 5.0,
            lateral_target: LateralTarget::Locked,
            caps: MotorCaps::default(),
            turn_start_m: 0.3,
            turn_tolerance_rad: 5f32.to_radians(),
            straight_tolerance_rad: 10f32.to_radians(),
            arrival_m: 0.5,
            leg_end_confirm_s: 0.25,
            leg_odometry_slack_m: 1.0,
            leg_odometry_slack_fraction: 0.01,
            arrival_lag_m: 8.0,
            final_goal_min_m: 1.5,
            road_timeout_s: 0.5,
            no_match_spin_s: 5.0,
            dead_end_free_m: 1.5,
            dead_end_speed_fraction: 0.4,
            no_path_wait_s: 2.0,
            motion_tolerance_m: 0.08,
            motion_surface_gap_m: 1.0,
            people_range_m: 2.5,
            people_lane_margin_m: 0.7,
            people_memory_s: 4.0,
            back_off_after_s: 1.0,
            back_off_gap_m: 0.4,
            back_off_speed_mps: 0.2,
            back_off_max_m: 0.6,
            spin_clearance_m: 0.05,
            align_tolerance_rad: 30f32.to_radians(),
            obstacle_stride: 4,
            grid_stride: 4,
        }
    }
}

impl NavigatorParams {
    pub(super) fn validate(&self) -> Result<(), NavError> {
        self.caps.validate()?;
        check_non_negative("lateral_gain", self.lateral_gain)?;
        if let LateralTarget::Offset(o) = self.lateral_target {
            check_finite("lateral_target", o)?;
        }
        check_non_negative("turn_start_m", self.turn_start_m)?;
        check_positive("turn_tolerance_rad", self.turn_tolerance_rad)?;
        check_non_negative("straight_tolerance_rad", self.straight_tolerance_rad)?;
        check_non_negative("arrival_m", self.arrival_m)?;
        check_non_negative("arrival_lag_m", self.arrival_lag_m)?;
        check_non_negative("final_goal_min_m", self.final_goal_min_m)?;
        check_non_negative("leg_end_confirm_s", self.leg_end_confirm_s)?;
        if self.leg_odometry_slack_m.is_nan() || self.leg_odometry_slack_m < 0.0 {
            return Err(NavError::InvalidParameter {
                name: "leg_odometry_slack_m",
                reason: "must be >= 0 (infinity disables the check)",
            });
        }
        crate::error::check_range(
            "leg_odometry_slack_fraction",
            self.leg_odometry_slack_fraction,
            0.0,
            1.0,
            "must lie in [0, 1]",
        )?;
        check_non_negative("road_timeout_s", self.road_timeout_s)?;
        if self.no_match_spin_s.is_nan() || self.no_match_spin_s <= 0.0 {
            return Err(NavError::InvalidParameter {
                name: "no_match_spin_s",
                reason: "must be > 0 (infinity disables the spin)",
            });
        }
        check_positive("spin_rate_radps", self.spin_rate_radps)?;
        check_non_negative("dead_end_free_m", self.dead_end_free_m)?;
        check_non_negative("no_path_wait_s", self.no_path_wait_s)?;
        check_positive("motion_tolerance_m", self.motion_tolerance_m)?;
        check_non_negative("motion_surface_gap_m", self.motion_surface_gap_m)?;
        check_non_negative("people_range_m", self.people_range_m)?;
        check_non_negative("people_lane_margin_m", self.people_lane_margin_m)?;
        check_non_negative("people_memory_s", self.people_memory_s)?;
        check_non_negative("back_off_after_s", self.back_off_after_s)?;
        check_non_negative("back_off_gap_m", self.back_off_gap_m)?;
        check_non_negative("back_off_speed_mps", self.back_off_speed_mps)?;
        check_non_negative("back_off_max_m", self.back_off_max_m)?;
        check_non_negative("spin_clearance_m", self.spin_clearance_m)?;
        check_positive("align_tolerance_rad", self.align_tolerance_rad)?;
        crate::error::check_range(
            "dead_end_speed_fraction",
            self.dead_end_speed_fraction,
            0.0,
            1.0,
            "must lie in [0, 1]",
        )?;
        if self.obstacle_stride == 0 {
            return Err(NavError::InvalidParameter {
                name: "obstacle_stride",
                reason: "must be >= 1",
            });
        }
        if self.grid_stride == 0 {
            return Err(NavError::InvalidParameter {
                name: "grid_stride",
                reason: "must be >= 1",
            });
        }
        self.plan.dwa.validate()?;
        self.plan.footprint.validate()
    }
}
