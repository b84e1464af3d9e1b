//! The navigation behavior of dissertation 5.2.2 and 5.3.2: per step, from the localizer's
//! pose estimate, the road recognizer's heading and lateral offset, the laser scan and the
//! odometry, to the two BeoPilot motor commands.
//!
//! Each step the [`Navigator`]:
//! 1. keeps its local grid (5.2.2.2) in the robot frame: shifts it by the odometry's travel,
//!    rotates it by the odometry's turn and writes the scan in;
//! 2. follows its route, a chain of topological-map segments: when the estimate comes within
//!    [`NavigatorParams::turn_start_m`] of a leg's end it starts the turn procedure of
//!    5.2.2.3 (the road heading is no longer followed, the robot turns in place under the
//!    heading PID to the next segment's heading from the map, within 5° — 10° for a
//!    straight continuation — and then re-locks its lateral position on the new road), and on
//!    the last leg it stops within [`NavigatorParams::arrival_m`] of the destination;
//! 3. otherwise aims at the road: the intermediate goal is the local grid's ring cell in the
//!    road's direction (5.2.2.3), and the eq. 5.7 lateral correction `atan(δ / long(g))`
//!    is added to the dynamic window's goal heading with the Beobot's gain of 2.5;
//! 4. handles the failures of 5.2.2.3 and 3.2.1: a path that leads back behind the robot
//!    ("moving back") or no path at all drives straight on while at least
//!    [`NavigatorParams::dead_end_free_m`] is free ahead, else spins 360° to explore (when
//!    there is no path it first waits [`NavigatorParams::no_path_wait_s`] for people to walk
//!    on); no
//!    landmark match for 5 s stops the robot and spins it 360° to scan its surroundings; no
//!    admissible DWA arc (a pedestrian in the way) stops it;
//! 5. converts `(v, w)` into the BeoPilot commands with the low-speed rotation compensation
//!    ([`crate::robot::velocity_to_motor`]).
//!
//! Angles are radians, counter-clockwise positive; headings are absolute in the map frame
//! (the topological map's x/y axes), lateral offsets positive to the robot's left.

use beobot_map::grid::LaserScan;
use beobot_map::local_grid::{LocalGrid, LocalGridParams};
use beobot_map::topological::{Location, TopologicalMap};
use nalgebra::{Isometry2, Point2};
use std::f32::consts::{PI, TAU};

use crate::NavError;
use crate::astar::AstarSearch;
use crate::dwa::Velocity;
use crate::error::{check_finite, check_non_negative, check_positive};
use crate::fallback::{Fallback, straight_ahead};
use crate::heading::{LateralFilter, LateralParams, Pid, PidParams};
use crate::local_planning::{LocalCommand, LocalPlanInput, LocalPlanParams, plan_local};
use crate::robot::{MotorCaps, MotorCommand, velocity_to_motor};

/// Where the lateral lock of 5.2.2.1 holds the robot on the road.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum LateralTarget {
    /// The lateral offset of the first road observation on each leg (the Beobot: it keeps
    /// the lateral position it had when it started following the road).
    Locked,
    /// A fixed offset from the road center, meters, positive left (0: the center line).
    Offset(f32),
}

/// Parameters of the [`Navigator`]; `Default` is the dissertation's set-up (cited per field).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct NavigatorParams {
    /// The per-frame planner (eqs. 5.8–5.12 and the DWA).
    pub plan: LocalPlanParams,
    /// The local grid (5.2.2: 64 × 64 cells of 15 cm).
    pub grid: LocalGridParams,
    /// The eq. 5.7 lateral filter (`long(g)` = 7.2 m, 5 mm per update).
    pub lateral: LateralParams,
    /// Gain of the eq. 5.7 lateral angle in the DWA goal heading (Beobot 2.0 code: 2.5).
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
    /// A road observation older than this is not followed (the map's heading is), seconds
    /// (0.5).
    pub road_timeout_s: f32,
    /// No landmark match for this long stops the robot and spins it 360° (3.2.1: 5 s);
    /// `f32::INFINITY` disables it.
    pub no_match_spin_s: f32,
    /// Rotation speed of the 360° spins, rad/s (0.8 of the DWA's largest, as the Beobot's
    /// −0.8 recovery command).
    pub spin_rate_radps: f32,
    /// A dead end ahead is driven into while this much is free, meters (Beobot 2.0 code:
    /// 10 cells of 15 cm).
    pub dead_end_free_m: f32,
    /// Fraction of the largest speed driven straight into a near dead end (0.4, the DWA's
    /// desired speed at a dead end).
    pub dead_end_speed_fraction: f32,
    /// When the planner finds no path, the robot first stops and waits this long for the
    /// way to clear (people walk on) before it takes the dead-end measures, seconds (2; the
    /// dissertation's robot reacts at once, which in a crowd spins it needlessly).
    pub no_path_wait_s: f32,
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
        let plan = LocalPlanParams::default();
        let w_max = plan.dwa.max_yaw_rate_radps;
        Self {
            heading_pid: PidParams::new(2.0, 0.1, 0.05)
                .with_output_limit(w_max)
                .with_integral_limit(1.0),
            spin_rate_radps: 0.8 * w_max,
            plan,
            grid: LocalGridParams::default(),
            lateral: LateralParams::default(),
            lateral_gain: 2.5,
            lateral_target: LateralTarget::Locked,
            caps: MotorCaps::default(),
            turn_start_m: 0.3,
            turn_tolerance_rad: 5f32.to_radians(),
            straight_tolerance_rad: 10f32.to_radians(),
            arrival_m: 0.5,
            road_timeout_s: 0.5,
            no_match_spin_s: 5.0,
            dead_end_free_m: 1.5,
            dead_end_speed_fraction: 0.4,
            no_path_wait_s: 2.0,
            obstacle_stride: 4,
            grid_stride: 4,
        }
    }
}

impl NavigatorParams {
    fn validate(&self) -> Result<(), NavError> {
        self.caps.validate()?;
        check_non_negative("lateral_gain", self.lateral_gain)?;
        if let LateralTarget::Offset(o) = self.lateral_target {
            check_finite("lateral_target", o)?;
        }
        check_non_negative("turn_start_m", self.turn_start_m)?;
        check_positive("turn_tolerance_rad", self.turn_tolerance_rad)?;
        check_non_negative("straight_tolerance_rad", self.straight_tolerance_rad)?;
        check_non_negative("arrival_m", self.arrival_m)?;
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

/// The localizer's estimate, as plain numbers.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PoseEstimate {
    /// Topological-map segment.
    pub segment: usize,
    /// Fraction along it, `[0, 1]`.
    pub fraction: f64,
    /// Absolute heading (odometry + IMU), radians, map frame.
    pub heading_rad: f32,
}

/// The road recognizer's output (5.2.2.1), as plain numbers.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RoadObservation {
    /// The road direction relative to the robot's heading, radians (the filtered
    /// vanishing-point heading θψ minus the robot heading).
    pub heading_rad: f32,
    /// The robot's offset from the road center, meters, positive when the robot is left of
    /// the center.
    pub lateral_m: f32,
}

/// Motion since the previous step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Odometry {
    /// The velocity the robot is executing now.
    pub velocity: Velocity,
    /// Forward travel since the previous step, meters.
    pub travelled_m: f32,
    /// Rotation since the previous step, radians.
    pub turned_rad: f32,
}

/// One step's input.
#[derive(Debug, Clone, Copy)]
pub struct NavInput<'a> {
    /// Time, seconds (increasing).
    pub time_s: f64,
    /// The localizer's estimate.
    pub pose: PoseEstimate,
    /// This step's road observation, if the recognizer reported one.
    pub road: Option<RoadObservation>,
    /// The laser scan, robot frame (sensor at the robot's reference point).
    pub scan: &'a LaserScan,
    /// Motion since the previous step.
    pub odometry: Odometry,
    /// Seconds since the last landmark match; `None` when landmarks are not used (the
    /// no-match spin of 3.2.1 is then off).
    pub since_match_s: Option<f64>,
}

/// Why the robot spins in place.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum SpinReason {
    /// Truly stuck at a dead end (5.2.2.3).
    DeadEnd,
    /// No landmark recognized for [`NavigatorParams::no_match_spin_s`] (3.2.1).
    NoMatch,
}

/// What the navigator is doing this step.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum NavMode {
    /// Following the road with the local planner.
    Following,
    /// Turning in place at an intersection towards this absolute heading.
    Turning {
        /// Target heading, radians, map frame.
        target_rad: f32,
    },
    /// Driving straight into a near dead end.
    DeadEndStraight,
    /// Spinning 360° in place.
    Spinning(SpinReason),
    /// Every DWA arc collides: stopped until the way clears.
    Blocked,
    /// At the destination: stopped.
    Arrived,
}

/// One step's output.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct NavOutput {
    /// The commanded velocity.
    pub velocity: Velocity,
    /// The same as the two BeoPilot commands.
    pub motor: MotorCommand,
    /// The behavior that produced it.
    pub mode: NavMode,
    /// Index of the current leg in the route.
    pub leg: usize,
    /// The filtered lateral deviation δ of eq. 5.7, meters.
    pub lateral_deviation_m: f32,
    /// The road direction aimed at, robot frame, radians (when following).
    pub road_heading_rad: Option<f32>,
}

#[derive(Debug, Clone, PartialEq)]
enum Phase {
    Follow,
    Turn { target: f32 },
    Spin { reason: SpinReason, left: f32 },
    Arrived,
}

/// A leg's length and its start and end headings.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Leg {
    segment: usize,
    length_m: f32,
    start_heading: f32,
    end_heading: f32,
}

/// The navigation behavior of 5.2.2 / 5.3.2 over a route of topological-map segments.
///
/// # Example
/// ```
/// use beobot_map::grid::LaserScan;
/// use beobot_map::topological::TopologicalMap;
/// use beobot_nav::navigator::{NavInput, NavMode, Navigator, NavigatorParams, Odometry,
///     PoseEstimate, RoadObservation};
/// use nalgebra::Point2;
/// // One 20 m segment east; the robot 1 m in, facing the road, nothing in range.
/// let map = TopologicalMap::new(vec![Point2::new(0.0, 0.0), Point2::new(20.0, 0.0)],
///     vec![[0, 1]], vec![vec![0]])?;
/// let mut nav = Navigator::new(&map, &[0], NavigatorParams::default())?;
/// let scan = LaserScan::evenly_spaced(vec![f32::INFINITY; 271], -2.356, 0.01745, 0.03, 30.0);
/// let out = nav.step(&NavInput {
///     time_s: 0.0,
///     pose: PoseEstimate { segment: 0, fraction: 0.05, heading_rad: 0.0 },
///     road: Some(RoadObservation { heading_rad: 0.0, lateral_m: 0.0 }),
///     scan: &scan, odometry: Odometry::default(), since_match_s: None,
/// })?;
/// assert_eq!(out.mode, NavMode::Following);
/// assert!(out.velocity.v_mps > 0.0 && out.motor.translation > 0.0);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct Navigator {
    params: NavigatorParams,
    map: TopologicalMap,
    legs: Vec<Leg>,
    leg: usize,
    grid: LocalGrid,
    search: AstarSearch,
    lateral: LateralFilter,
    locked: Option<f32>,
    pid: Pid,
    phase: Phase,
    last_time: Option<f64>,
    last_road_time: Option<f64>,
    last_road: Option<RoadObservation>,
    previous_path: Vec<(usize, usize)>,
    match_spin_armed: bool,
    follow_mode: NavMode,
    road_heading: Option<f32>,
    no_path_since: Option<f64>,
}

impl Navigator {
    /// A navigator for the route `legs` (segment indices of `map`, each starting at the node
    /// where the previous one ends).
    ///
    /// # Errors
    /// [`NavError::EmptyInput`] for no legs, [`NavError::InvalidParameter`] for an unknown
    /// segment, legs that do not chain, or parameters out of range.
    pub fn new(
        map: &TopologicalMap,
        legs: &[usize],
        params: NavigatorParams,
    ) -> Result<Self, NavError> {
        if legs.is_empty() {
            return Err(NavError::EmptyInput { what: "legs" });
        }
        params.validate()?;
        let bad = |reason| NavError::InvalidParameter {
            name: "legs",
            reason,
        };
        let mut out = Vec::with_capacity(legs.len());
        for (i, &s) in legs.iter().enumerate() {
            let nodes = map
                .segment_nodes(s)
                .ok_or(bad("names a segment the map does not have"))?;
            if i > 0 {
                let prev = map.segment_nodes(legs[i - 1]).unwrap_or(&[]);
                if prev.last() != nodes.first() {
                    return Err(bad("a leg must start where the previous one ends"));
                }
            }
            let p = map.nodes();
            let dir = |a: usize, b: usize| {
                let d = p[nodes[b]] - p[nodes[a]];
                d.y.atan2(d.x)
            };
            let n = nodes.len();
            out.push(Leg {
                segment: s,
                length_m: map.segment_length_m(s).unwrap_or(0.0) as f32,
                start_heading: dir(0, 1),
                end_heading: dir(n - 2, n - 1),
            });
        }
        let grid = LocalGrid::new(&params.grid)?;
        Ok(Self {
            lateral: LateralFilter::new(params.lateral)?,
            pid: Pid::new(params.heading_pid)?,
            map: map.clone(),
            legs: out,
            leg: 0,
            grid,
            search: AstarSearch::new(),
            locked: None,
            phase: Phase::Follow,
            last_time: None,
            last_road_time: None,
            last_road: None,
            previous_path: Vec::new(),
            match_spin_armed: true,
            follow_mode: NavMode::Following,
            road_heading: None,
            no_path_since: None,
            params,
        })
    }

    /// The index of the current leg.
    #[must_use]
    pub fn leg(&self) -> usize {
        self.leg
    }

    /// Whether the robot has stopped at the destination.
    #[must_use]
    pub fn arrived(&self) -> bool {
        self.phase == Phase::Arrived
    }

    /// The local grid as of the last step (robot frame).
    #[must_use]
    pub fn grid(&self) -> &LocalGrid {
        &self.grid
    }

    /// Restarts the route from leg `leg` in the following state (after an operator
    /// intervention moved the robot). The local grid is cleared.
    ///
    /// # Errors
    /// [`NavError::InvalidParameter`] for a leg beyond the route.
    pub fn restart_at(&mut self, leg: usize) -> Result<(), NavError> {
        if leg >= self.legs.len() {
            return Err(NavError::InvalidParameter {
                name: "leg",
                reason: "beyond the route",
            });
        }
        self.leg = leg;
        self.phase = Phase::Follow;
        self.grid = LocalGrid::new(&self.params.grid)?;
        self.previous_path.clear();
        self.relock();
        Ok(())
    }

    fn relock(&mut self) {
        self.lateral.reset();
        self.locked = None;
        self.pid = Pid::new(self.params.heading_pid).unwrap_or_else(|_| self.pid.clone());
    }

    /// One control step.
    ///
    /// # Errors
    /// [`NavError::NonFinite`] for a non-finite input, [`NavError::InvalidParameter`] for a
    /// pose on a segment the map does not have or a time that goes backwards, and the
    /// planner's errors other than "no admissible arc" (which stops the robot).
    pub fn step(&mut self, input: &NavInput<'_>) -> Result<NavOutput, NavError> {
        check_input(input)?;
        let dt = match self.last_time {
            Some(t) if input.time_s < t => {
                return Err(NavError::InvalidParameter {
                    name: "time_s",
                    reason: "must not go backwards",
                });
            }
            Some(t) => ((input.time_s - t) as f32).max(1e-3),
            None => 0.1,
        };
        self.last_time = Some(input.time_s);
        let odo = input.odometry;
        self.grid.advance(odo.travelled_m)?;
        self.grid.rotate(odo.turned_rad)?;
        let grid_scan = self.grid_scan(input.scan);
        self.grid.update_from_scan(
            grid_scan.as_ref().unwrap_or(input.scan),
            &Isometry2::identity(),
        )?;
        if let Some(r) = input.road {
            self.last_road = Some(r);
            self.last_road_time = Some(input.time_s);
        }

        let velocity = self.decide(input, dt)?;
        let motor = velocity_to_motor(velocity, &self.params.caps)?;
        let mode = match self.phase {
            Phase::Follow => self.follow_mode,
            Phase::Turn { target } => NavMode::Turning { target_rad: target },
            Phase::Spin { reason, .. } => NavMode::Spinning(reason),
            Phase::Arrived => NavMode::Arrived,
        };
        Ok(NavOutput {
            velocity,
            motor,
            mode,
            leg: self.leg,
            lateral_deviation_m: self.lateral.deviation_m(),
            road_heading_rad: self.road_heading,
        })
    }
}

impl Navigator {
    /// The behavior's choice of velocity; updates the phase.
    fn decide(&mut self, input: &NavInput<'_>, dt: f32) -> Result<Velocity, NavError> {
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
                    self.phase = Phase::Follow;
                    self.relock();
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
        let remaining = if pose.segment == leg.segment {
            Some((1.0 - pose.fraction as f32) * leg.length_m)
        } else if next.is_some_and(|n| n.segment == pose.segment) {
            Some(0.0)
        } else {
            None
        };
        if let Some(rem) = remaining {
            if next.is_none() && rem <= p.arrival_m {
                self.phase = Phase::Arrived;
                return Ok(Velocity::default());
            }
            if let Some(n) = next
                && rem <= p.turn_start_m
            {
                let turn = wrap(n.start_heading - leg.end_heading);
                if turn.abs() <= p.straight_tolerance_rad {
                    self.leg += 1;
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
        {
            self.match_spin_armed = false;
            self.phase = Phase::Spin {
                reason: SpinReason::NoMatch,
                left: TAU,
            };
            return Ok(Velocity::new(0.0, p.spin_rate_radps));
        }
        self.follow(input, heading)
    }

    /// Road following with the local planner, and the dead-end handling.
    fn follow(&mut self, input: &NavInput<'_>, heading: f32) -> Result<Velocity, NavError> {
        let p = &self.params;
        let fresh = self
            .last_road_time
            .is_some_and(|t| input.time_s - t <= f64::from(p.road_timeout_s));
        let (road_rel, measured) = match (fresh, self.last_road) {
            (true, Some(r)) => (r.heading_rad, Some(r.lateral_m)),
            _ => (wrap(self.map_heading(input.pose)? - heading), None),
        };
        if let Some(offset) = measured {
            let target = match p.lateral_target {
                LateralTarget::Locked => *self.locked.get_or_insert(offset),
                LateralTarget::Offset(o) => o,
            };
            self.lateral.update(target - offset)?;
        }
        let lateral_angle = (self.lateral.deviation_m() / p.lateral.goal_longitudinal_m).atan();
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
            goal: self.grid.border_goal(road_rel),
            previous_path: &self.previous_path,
            velocity: clamp_velocity(input.odometry.velocity, &p.plan.dwa),
            heading_offset_rad: p.lateral_gain * lateral_angle,
        };
        let plan = match plan_local(&plan_input, &p.plan, &mut self.search) {
            Ok(plan) => plan,
            Err(NavError::NoAdmissibleCommand { .. }) => {
                self.follow_mode = NavMode::Blocked;
                self.previous_path.clear();
                return Ok(Velocity::default());
            }
            Err(e) => return Err(e),
        };
        self.previous_path = plan.path_cells.clone();
        // "Moving back": the path's first step leads behind the robot (5.2.2.3, Beobot code).
        let moving_back = plan
            .band_m
            .get(1)
            .is_some_and(|q| q.x - plan.band_m[0].x < 0.0 && plan.band_m[0].coords.norm() < 1.0);
        let no_path = moving_back || matches!(plan.command, LocalCommand::Fallback(_));
        if !no_path {
            self.no_path_since = None;
        } else {
            let since = *self.no_path_since.get_or_insert(input.time_s);
            if input.time_s - since < f64::from(p.no_path_wait_s) {
                self.follow_mode = NavMode::Blocked;
                return Ok(Velocity::default());
            }
        }
        match plan.command {
            LocalCommand::Dwa(cmd) if !moving_back => Ok(cmd.velocity),
            LocalCommand::Dwa(_) => self.dead_end(),
            LocalCommand::Fallback(Fallback::Straight { free_meters })
                if free_meters >= p.dead_end_free_m =>
            {
                self.follow_mode = NavMode::DeadEndStraight;
                Ok(Velocity::new(
                    p.dead_end_speed_fraction * p.plan.dwa.max_speed_mps,
                    0.0,
                ))
            }
            LocalCommand::Fallback(_) => self.spin_dead_end(),
        }
    }

    fn dead_end(&mut self) -> Result<Velocity, NavError> {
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
            _ => self.spin_dead_end(),
        }
    }

    fn spin_dead_end(&mut self) -> Result<Velocity, NavError> {
        self.no_path_since = None;
        self.phase = Phase::Spin {
            reason: SpinReason::DeadEnd,
            left: TAU,
        };
        Ok(Velocity::new(0.0, self.params.spin_rate_radps))
    }

    /// The scan the local grid is updated from: every [`NavigatorParams::grid_stride`]-th
    /// beam, no-return beams traced only to the grid's corner (`None`: the scan itself).
    fn grid_scan(&self, scan: &LaserScan) -> Option<LaserScan> {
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

fn clamp_velocity(v: Velocity, dwa: &crate::dwa::DwaParams) -> Velocity {
    Velocity::new(
        v.v_mps.clamp(0.0, dwa.max_speed_mps),
        v.w_radps
            .clamp(-dwa.max_yaw_rate_radps, dwa.max_yaw_rate_radps),
    )
}

fn check_input(input: &NavInput<'_>) -> Result<(), NavError> {
    if !input.time_s.is_finite() {
        return Err(NavError::NonFinite {
            what: "time_s",
            index: 0,
        });
    }
    check_finite("pose.heading_rad", input.pose.heading_rad)?;
    if !input.pose.fraction.is_finite() {
        return Err(NavError::NonFinite {
            what: "pose.fraction",
            index: 0,
        });
    }
    if let Some(r) = input.road {
        check_finite("road.heading_rad", r.heading_rad)?;
        check_finite("road.lateral_m", r.lateral_m)?;
    }
    let o = input.odometry;
    crate::dwa::check_velocity("odometry.velocity", o.velocity)?;
    check_finite("odometry.travelled_m", o.travelled_m)?;
    check_finite("odometry.turned_rad", o.turned_rad)?;
    if input.since_match_s.is_some_and(f64::is_nan) {
        return Err(NavError::NonFinite {
            what: "since_match_s",
            index: 0,
        });
    }
    Ok(())
}

/// Wraps an angle into (-pi, pi].
fn wrap(a: f32) -> f32 {
    let r = a.rem_euclid(TAU);
    if r > PI { r - TAU } else { r }
}

#[cfg(test)]
mod tests;
