//! The per-step behavior: the route phases (turns, spins, arrival), road following with
//! the local planner, and the handling of blockages: people are waited for (and backed off
//! from), still obstacles get the dead-end measures of 5.2.2.3.

use beobot_map::grid::{FREE, LaserScan};
use beobot_map::local_grid::RingCell;
use beobot_map::topological::Location;
use nalgebra::Point2;
use std::f32::consts::TAU;

use super::{
    LateralTarget, NavInput, NavMode, Navigator, Phase, PoseEstimate, SpinReason, clamp_velocity,
    wrap,
};
use crate::NavError;
use crate::dwa::Velocity;
use crate::fallback::{Fallback, straight_ahead};
use crate::heading::Pid;
use crate::local_planning::{LocalCommand, LocalPlanInput, plan_local};

impl Navigator {
    /// The behavior's choice of velocity; updates the phase.
    pub(super) fn decide(&mut self, input: &NavInput<'_>, dt: f32) -> Result<Velocity, NavError> {
        let p = &self.params;
        let heading = input.pose.heading_rad;
        self.road_heading = None;
        self.follow_mode = NavMode::Following;
        let pose = input.pose;
        if self.map.segment_length_m(pose.segment).is_none()
            || !(0.0..=1.0).contains(&pose.fraction)
        {
            return Err(NavError::InvalidParameter {
                name: "pose",
                reason: "segment not in the map or fraction outside [0, 1]",
            });
        }
        if input
            .since_match_s
            .is_some_and(|since| since < f64::from(p.no_match_spin_s))
        {
            self.match_spin_armed = true;
        }
        match self.phase.clone() {
            Phase::Arrived => return Ok(Velocity::default()),
            Phase::Turn { target } => {
                let err = wrap(target - heading);
                if err.abs() <= p.turn_tolerance_rad {
                    self.leg += 1;
                    self.leg_travel_m = 0.0;
                    self.phase = Phase::Follow;
                    self.relock();
                } else {
                    let w = self.pid.update(err, dt)?;
                    return Ok(Velocity::new(0.0, w));
                }
            }
            Phase::Align { target } => {
                let err = wrap(target - heading);
                if err.abs() <= p.turn_tolerance_rad {
                    self.phase = Phase::Follow;
                    self.blocked_since = None;
                } else {
                    let w = self.pid.update(err, dt)?;
                    return Ok(Velocity::new(0.0, w));
                }
            }
            Phase::Spin { reason, left } => {
                let left = left - input.odometry.turned_rad.abs();
                if left <= 0.0 {
                    self.phase = Phase::Follow;
                    self.relock();
                } else {
                    self.phase = Phase::Spin { reason, left };
                    return Ok(Velocity::new(0.0, p.spin_rate_radps));
                }
            }
            Phase::Follow => {}
        }
        let p = &self.params;
        // Route progress: meters left on the current leg, when the estimate is on it.
        let leg = self.legs[self.leg];
        let next = self.legs.get(self.leg + 1).copied();
        // An estimate on the next leg, or on a side road leaving the leg's end node (the
        // localizer took the wrong branch there), is past the leg's end: without this the
        // robot follows the side road to its end.
        let end_node = self
            .map
            .segment_nodes(leg.segment)
            .and_then(|n| n.last().copied());
        let past_end = pose.segment != leg.segment
            && self
                .map
                .segment_nodes(pose.segment)
                .is_some_and(|n| n.first() == end_node.as_ref() || n.last() == end_node.as_ref());
        let remaining = if pose.segment == leg.segment {
            Some((1.0 - pose.fraction as f32) * leg.length_m)
        } else if past_end || next.is_some_and(|n| n.segment == pose.segment) {
            Some(0.0)
        } else {
            None
        };
        // The leg's end is taken only once the estimate has stayed there for
        // `leg_end_confirm_s`, and the odometry has covered the leg: the localizer's
        // cluster mean can jump to another cluster (onto the next leg, onto a side road at
        // this leg's far end, onto the particles piled up at the route's dead end), and a
        // turn or a stop there leaves the road or ends the route meters short.
        let driven = self.leg_travel_m
            >= leg.length_m * (1.0 - p.leg_odometry_slack_fraction) - p.leg_odometry_slack_m;
        // On the last leg, odometry over the leg's whole length with the estimate lagging
        // close behind ends the route too.
        let overshot = next.is_none()
            && self.leg_travel_m >= leg.length_m
            && remaining.is_some_and(|rem| rem <= p.arrival_lag_m);
        let at_end = overshot
            || driven
                && remaining.is_some_and(|rem| {
                    rem <= if next.is_some() {
                        p.turn_start_m
                    } else {
                        p.arrival_m
                    }
                });
        let confirmed = at_end && {
            let since = *self.leg_end_since.get_or_insert(input.time_s);
            input.time_s - since >= f64::from(p.leg_end_confirm_s) - 1e-6
        };
        if !at_end {
            self.leg_end_since = None;
        }
        // On the last leg, the meters the estimate leaves to the destination.
        let to_destination = remaining.filter(|_| next.is_none());
        if let Some(rem) = remaining.filter(|_| confirmed) {
            if next.is_none() && (rem <= p.arrival_m || overshot) {
                self.phase = Phase::Arrived;
                return Ok(Velocity::default());
            }
            if let Some(n) = next
                && rem <= p.turn_start_m
            {
                let turn = wrap(n.start_heading - leg.end_heading);
                if turn.abs() <= p.straight_tolerance_rad {
                    self.leg += 1;
                    self.leg_travel_m = 0.0;
                    self.relock();
                } else {
                    self.phase = Phase::Turn {
                        target: n.start_heading,
                    };
                    self.pid = Pid::new(p.heading_pid)?;
                    let w = self.pid.update(wrap(n.start_heading - heading), dt)?;
                    return Ok(Velocity::new(0.0, w));
                }
            }
        }
        let p = &self.params;
        if self.match_spin_armed
            && input
                .since_match_s
                .is_some_and(|s| s >= f64::from(p.no_match_spin_s))
            && !self.people.recent(input.time_s, p.people_memory_s)
            && self.spin_is_clear(input.scan)
        {
            self.match_spin_armed = false;
            self.phase = Phase::Spin {
                reason: SpinReason::NoMatch,
                left: TAU,
            };
            return Ok(Velocity::new(0.0, p.spin_rate_radps));
        }
        self.follow(input, heading, to_destination)
    }

    /// Road following with the local planner, and the dead-end handling.
    fn follow(
        &mut self,
        input: &NavInput<'_>,
        heading: f32,
        to_destination: Option<f32>,
    ) -> Result<Velocity, NavError> {
        let p = &self.params;
        let fresh = self
            .last_road_time
            .is_some_and(|t| input.time_s - t <= f64::from(p.road_timeout_s));
        let (road_rel, measured) = match (fresh, self.last_road) {
            (true, Some(r)) => (r.heading_rad, Some(r.lateral_m)),
            _ => (wrap(self.route_heading(input.pose)? - heading), None),
        };
        if let Some(offset) = measured {
            let target = match p.lateral_target {
                LateralTarget::Locked => *self.locked.get_or_insert(offset),
                LateralTarget::Offset(o) => o,
            };
            self.lateral.update(target - offset)?;
            self.last_lateral_time = Some(input.time_s);
        }
        // The lateral correction steers only on a recent measurement: held through a long
        // drop-out (an open plaza, a camera that lost the road) it would turn the robot by
        // the same angle all the way across and off the road.
        let lateral_fresh = self
            .last_lateral_time
            .is_some_and(|t| input.time_s - t <= f64::from(p.road_timeout_s));
        let lateral_angle = if lateral_fresh {
            (self.lateral.deviation_m() / p.lateral.goal_longitudinal_m).atan()
        } else {
            0.0
        };
        self.road_heading = Some(road_rel);
        let obstacles: Vec<Point2<f32>> = input
            .scan
            .ranges
            .iter()
            .zip(&input.scan.angles)
            .step_by(p.obstacle_stride)
            .filter(|(r, a)| input.scan.is_return(**r) && a.is_finite())
            .map(|(r, a)| Point2::new(r * a.cos(), r * a.sin()))
            .collect();
        let plan_input = LocalPlanInput {
            grid: &self.grid,
            obstacles: &obstacles,
            goal: self.goal(road_rel, to_destination),
            previous_path: &self.previous_path,
            velocity: clamp_velocity(input.odometry.velocity, &p.plan.dwa),
            heading_offset_rad: p.lateral_gain * lateral_angle,
        };
        let plan = match plan_local(&plan_input, &p.plan, &mut self.search) {
            Ok(plan) => plan,
            Err(NavError::NoAdmissibleCommand { .. }) => {
                self.previous_path.clear();
                return self.blocked(input, road_rel, None);
            }
            Err(e) => return Err(e),
        };
        self.previous_path = plan.path_cells.clone();
        // "Moving back": the path's first step leads behind the robot (5.2.2.3, Beobot code).
        let moving_back = plan
            .band_m
            .get(1)
            .is_some_and(|q| q.x - plan.band_m[0].x < 0.0 && plan.band_m[0].coords.norm() < 1.0);
        match plan.command {
            LocalCommand::Dwa(cmd) if !moving_back => {
                self.blocked_since = None;
                self.backed_m = 0.0;
                Ok(cmd.velocity)
            }
            LocalCommand::Dwa(_) => self.blocked(input, road_rel, None),
            LocalCommand::Fallback(f) => self.blocked(input, road_rel, Some(f)),
        }
    }

    /// The intermediate goal: the ring cell in the road's direction (5.2.2.3), or, once the
    /// destination (`to_destination` meters ahead on the last leg) lies nearer than the ring, the cell that far along the road (at least
    /// [`super::NavigatorParams::final_goal_min_m`] ahead). A route usually ends where its
    /// road does: the ring goal would then lie beyond the road's end, in or behind what
    /// closes it, and the planner would steer the robot aside on its last meters.
    fn goal(&self, road_rel: f32, to_destination: Option<f32>) -> RingCell {
        let ring = self.grid.border_goal(road_rel);
        let Some(rem) = to_destination else {
            return ring;
        };
        let reach = self.grid.cell_center(ring.col, ring.row).coords.norm();
        let d = rem.max(self.params.final_goal_min_m);
        if d.is_nan() || d >= reach {
            return ring;
        }
        let p = Point2::new(d * road_rel.cos(), d * road_rel.sin());
        self.grid.cell_of(p).map_or(ring, |(col, row)| RingCell {
            col: col as i32,
            row: row as i32,
        })
    }

    /// No admissible arc (`fallback` `None`), a path leading back, or no path (`Some`):
    /// waits for people, backs off from one standing close, and takes the dead-end measures
    /// only for a blockage that has stayed still.
    fn blocked(
        &mut self,
        input: &NavInput<'_>,
        road_rel: f32,
        fallback: Option<Fallback>,
    ) -> Result<Velocity, NavError> {
        let p = &self.params;
        if input.odometry.travelled_m < 0.0 {
            self.backed_m -= input.odometry.travelled_m;
        }
        // No path to the goal but a free lane ahead: straight on (5.2.2.3), people or not
        // (they keep clear of a robot that comes towards them).
        if let Some(Fallback::Straight { free_meters }) = fallback
            && free_meters >= p.dead_end_free_m
        {
            self.follow_mode = NavMode::DeadEndStraight;
            return Ok(Velocity::new(
                p.dead_end_speed_fraction * p.plan.dwa.max_speed_mps,
                0.0,
            ));
        }
        let since = *self.blocked_since.get_or_insert(input.time_s);
        let waited = (input.time_s - since) as f32;
        let facing_away = road_rel.abs() > p.align_tolerance_rad && self.spin_is_clear(input.scan);
        if self.people.recent(input.time_s, p.people_memory_s) {
            // Facing across the road, the people walking along it would cross the lane
            // ahead without end: turn to the road first (in place, the swept circle free).
            if facing_away {
                return self.align(input, road_rel);
            }
            self.follow_mode = NavMode::Waiting;
            if waited >= p.back_off_after_s
                && self.backed_m < p.back_off_max_m
                && self.front_gap(input.scan) < p.back_off_gap_m
                && self.rear_is_free(input.scan)
            {
                self.follow_mode = NavMode::BackingOff;
                return Ok(Velocity::new(-p.back_off_speed_mps, 0.0));
            }
            return Ok(Velocity::default());
        }
        if waited < p.no_path_wait_s {
            self.follow_mode = NavMode::Blocked;
            return Ok(Velocity::default());
        }
        // A still blockage: face the road first, then the dead-end measures.
        if facing_away {
            return self.align(input, road_rel);
        }
        match fallback {
            Some(_) => self.spin_dead_end(input.scan),
            None => self.dead_end(input.scan),
        }
    }

    /// Starts turning in place to face the road.
    fn align(&mut self, input: &NavInput<'_>, road_rel: f32) -> Result<Velocity, NavError> {
        let target = wrap(input.pose.heading_rad + road_rel);
        self.phase = Phase::Align { target };
        self.pid = Pid::new(self.params.heading_pid)?;
        let w = self.pid.update(road_rel, 0.1)?;
        Ok(Velocity::new(0.0, w))
    }

    fn dead_end(&mut self, scan: &LaserScan) -> Result<Velocity, NavError> {
        let p = &self.params;
        let fp = p.plan.footprint;
        match straight_ahead(&self.grid, 2.0 * fp.half_width_m, 2.0 * fp.half_length_m)? {
            Fallback::Straight { free_meters } if free_meters >= p.dead_end_free_m => {
                self.follow_mode = NavMode::DeadEndStraight;
                Ok(Velocity::new(
                    p.dead_end_speed_fraction * p.plan.dwa.max_speed_mps,
                    0.0,
                ))
            }
            _ => self.spin_dead_end(scan),
        }
    }

    fn spin_dead_end(&mut self, scan: &LaserScan) -> Result<Velocity, NavError> {
        if !self.spin_is_clear(scan) {
            self.follow_mode = NavMode::Blocked;
            return Ok(Velocity::default());
        }
        self.blocked_since = None;
        self.phase = Phase::Spin {
            reason: SpinReason::DeadEnd,
            left: TAU,
        };
        Ok(Velocity::new(0.0, self.params.spin_rate_radps))
    }

    /// Whether no return lies within the footprint's circumscribed circle plus
    /// [`super::NavigatorParams::spin_clearance_m`] (a spin in place sweeps that circle).
    pub(super) fn spin_is_clear(&self, scan: &LaserScan) -> bool {
        let fp = self.params.plan.footprint;
        let r = fp.half_length_m.hypot(fp.half_width_m) + self.params.spin_clearance_m;
        !scan.ranges.iter().any(|d| scan.is_return(*d) && *d < r)
    }

    /// The free distance from the footprint's front edge to the nearest return in the
    /// footprint's lane ahead, meters (infinite when none).
    fn front_gap(&self, scan: &LaserScan) -> f32 {
        let fp = self.params.plan.footprint;
        scan.ranges
            .iter()
            .zip(&scan.angles)
            .filter(|(r, _)| scan.is_return(**r))
            .map(|(r, a)| Point2::new(r * a.cos(), r * a.sin()))
            .filter(|q| q.x > 0.0 && q.y.abs() <= fp.half_width_m + 0.1)
            .map(|q| q.x - fp.half_length_m)
            .fold(f32::INFINITY, f32::min)
    }

    /// Whether the lane behind the robot, one back-off plus a margin deep, is free: the scan
    /// covers all of it (no part in the laser's blind sector, where a person may have walked
    /// in unseen) and shows no return in it, and the local grid knows each of its cells to
    /// be free (not merely not occupied).
    fn rear_is_free(&self, scan: &LaserScan) -> bool {
        let p = &self.params;
        let fp = p.plan.footprint;
        let depth = fp.half_length_m + p.back_off_max_m + 0.2;
        let lane = fp.half_width_m + 0.1;
        // The lane's bearings: from its near corners round to straight behind.
        if !covers_rear(scan, lane.atan2(-fp.half_length_m)) {
            return false;
        }
        let scan_free = !scan
            .ranges
            .iter()
            .zip(&scan.angles)
            .filter(|(r, _)| scan.is_return(**r))
            .map(|(r, a)| Point2::new(r * a.cos(), r * a.sin()))
            .any(|q| q.x < 0.0 && q.x > -depth && q.y.abs() <= lane);
        let g = &self.grid;
        let (rc, rr) = g.robot_cell();
        let res = g.resolution();
        let half = (lane / res).ceil() as usize;
        let rows = (depth / res).ceil() as usize;
        let c0 = rc.saturating_sub(half);
        let c1 = (rc + half).min(g.width().saturating_sub(1));
        let grid_free = (rr + 1..=(rr + rows).min(g.height().saturating_sub(1)))
            .all(|row| (c0..=c1).all(|c| g.discrete().get(c, row).is_some_and(|v| v == FREE)));
        scan_free && grid_free
    }

    /// The scan the local grid is updated from: every [`NavigatorParams::grid_stride`]-th
    /// beam, no-return beams traced only to the grid's corner (`None`: the scan itself).
    pub(super) fn grid_scan(&self, scan: &LaserScan) -> Option<LaserScan> {
        let k = self.params.grid_stride;
        let g = &self.params.grid;
        let far = |n: usize, ratio: f32| n as f32 * g.resolution * ratio.max(1.0 - ratio);
        let corner =
            far(g.width, g.robot_col_ratio).hypot(far(g.height, g.robot_row_ratio)) + g.resolution;
        if k <= 1 && scan.no_return_distance <= corner {
            return None;
        }
        Some(LaserScan {
            ranges: scan.ranges.iter().step_by(k).copied().collect(),
            angles: scan.angles.iter().step_by(k).copied().collect(),
            min_range: scan.min_range,
            max_range: scan.max_range,
            no_return_distance: scan.no_return_distance.min(corner),
        })
    }

    /// The direction followed without a road observation: the map's at the estimate while
    /// the estimate is on the current leg, the leg's start direction while it is not. After
    /// a turn the estimate may lag behind on the previous segment for meters (a landmark
    /// match that came late); the previous segment's direction there would turn the robot
    /// back into the road it has just left at every road drop-out.
    fn route_heading(&self, pose: PoseEstimate) -> Result<f32, NavError> {
        let leg = self.legs[self.leg];
        if pose.segment == leg.segment {
            self.map_heading(pose)
        } else {
            Ok(leg.start_heading)
        }
    }

    /// The map's direction at the estimate (the segment's local direction).
    fn map_heading(&self, pose: PoseEstimate) -> Result<f32, NavError> {
        let len = self
            .map
            .segment_length_m(pose.segment)
            .unwrap_or(1.0)
            .max(1e-6);
        let step = (0.5 / len).min(0.5);
        let at = |f: f64| {
            self.map
                .point(Location::new(pose.segment, f.clamp(0.0, 1.0)))
                .map_err(|_| NavError::InvalidParameter {
                    name: "pose",
                    reason: "not a location on the map",
                })
        };
        let d = at(pose.fraction + step)? - at(pose.fraction - step)?;
        Ok(d.y.atan2(d.x))
    }
}

/// Whether the scan's beams cover every bearing of magnitude at least `from` (radians, in
/// `(0, pi]`: the sector behind the robot), no two neighboring beams there more than 1°
/// apart.
fn covers_rear(scan: &LaserScan, from: f32) -> bool {
    let mut behind: Vec<f32> = scan
        .angles
        .iter()
        .map(|a| wrap(*a).rem_euclid(TAU))
        .filter(|a| (from - 0.02..=TAU - from + 0.02).contains(a))
        .collect();
    behind.sort_by(f32::total_cmp);
    let gap = 1f32.to_radians();
    match (behind.first(), behind.last()) {
        (Some(lo), Some(hi)) => {
            *lo <= from + gap
                && *hi >= TAU - from - gap
                && behind.windows(2).all(|w| w[1] - w[0] <= gap)
        }
        _ => false,
    }
}
