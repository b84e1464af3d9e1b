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
//!    the last leg it stops within [`NavigatorParams::arrival_m`] of the destination; a
//!    leg's end counts once the estimate has stayed there for
//!    [`NavigatorParams::leg_end_confirm_s`] and the odometry has covered the leg's length
//!    within [`NavigatorParams::leg_odometry_slack_m`];
//! 3. otherwise aims at the road: the intermediate goal is the local grid's ring cell in the
//!    road's direction (5.2.2.3), and the eq. 5.7 lateral correction `atan(δ / long(g))`
//!    is added to the dynamic window's goal heading with [`NavigatorParams::lateral_gain`]
//!    while the last lateral offset is at most [`NavigatorParams::road_timeout_s`] old;
//! 4. handles the failures of 5.2.2.3 and 3.2.1, telling people from walls: a laser return
//!    that lies off the surface the previous scan saw (after the odometry) in the lane
//!    ahead marks people in the way. No path to the goal with the lane ahead free drives
//!    straight on (5.2.2.3); a blockage (no admissible DWA arc, a path leading back behind
//!    the robot, or no path and no free lane) with people in it is waited out, and a person
//!    standing within [`NavigatorParams::back_off_gap_m`] of the front is backed off from,
//!    into a rear the scan covers and shows free and the local grid knows free (the moving
//!    backwards the dissertation names as the missing recovery; never into the blind
//!    sector behind a 270° laser); a blockage that has stayed still for
//!    [`NavigatorParams::no_path_wait_s`] is a dead end: the robot turns to face the road,
//!    drives straight while [`NavigatorParams::dead_end_free_m`] is free ahead, else spins
//!    360° to explore. No landmark match for 5 s spins it 360° to scan its surroundings
//!    (3.2.1), once nobody is in the way. Spins start only with the swept circle free;
//! 5. converts `(v, w)` into the BeoPilot commands with the low-speed rotation compensation
//!    ([`crate::robot::velocity_to_motor`]).
//!
//! Angles are radians, counter-clockwise positive; headings are absolute in the map frame
//! (the topological map's x/y axes), lateral offsets positive to the robot's left.

use beobot_map::grid::LaserScan;
use beobot_map::local_grid::LocalGrid;
use beobot_map::topological::TopologicalMap;
use nalgebra::Isometry2;
use std::f32::consts::{PI, TAU};

use crate::NavError;
use crate::astar::AstarSearch;
use crate::dwa::Velocity;
use crate::error::check_finite;
use crate::heading::{LateralFilter, Pid};
use crate::robot::{MotorCommand, velocity_to_motor};

mod behavior;
mod params;
mod people;

pub use params::NavigatorParams;
use people::MotionDetector;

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
    /// Every DWA arc collides or no path leads on, and nothing moved there lately:
    /// stopped, for [`NavigatorParams::no_path_wait_s`], before the dead-end measures.
    Blocked,
    /// Blocked by people (returns ahead that moved within
    /// [`NavigatorParams::people_memory_s`]): stopped until they walk on.
    Waiting,
    /// Blocked by people, one of them within [`NavigatorParams::back_off_gap_m`] of the
    /// front: backing off slowly into a free rear.
    BackingOff,
    /// Blocked by a still obstacle while facing away from the road: turning in place
    /// towards the road before the dead-end measures.
    Aligning {
        /// Target heading, radians, map frame.
        target_rad: f32,
    },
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
    Align { target: f32 },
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
    /// When the lateral filter last took a road observation.
    last_lateral_time: Option<f64>,
    last_road: Option<RoadObservation>,
    previous_path: Vec<(usize, usize)>,
    match_spin_armed: bool,
    follow_mode: NavMode,
    road_heading: Option<f32>,
    blocked_since: Option<f64>,
    backed_m: f32,
    people: MotionDetector,
    /// Since when the estimate has put the robot at the current leg's end.
    leg_end_since: Option<f64>,
    /// Forward odometry travel since the current leg began (`INFINITY`: unknown); not
    /// reset by a spin's re-lock.
    leg_travel_m: f32,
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
            last_lateral_time: None,
            last_road: None,
            previous_path: Vec::new(),
            match_spin_armed: true,
            follow_mode: NavMode::Following,
            road_heading: None,
            blocked_since: None,
            backed_m: 0.0,
            people: MotionDetector::default(),
            leg_end_since: None,
            leg_travel_m: 0.0,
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

    /// The last local plan's A* path as (column, row) cells of [`Self::grid`] (empty while
    /// turning, spinning or without a plan).
    #[must_use]
    pub fn path_cells(&self) -> &[(usize, usize)] {
        &self.previous_path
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
        self.blocked_since = None;
        self.backed_m = 0.0;
        self.people.reset();
        self.relock();
        // Where on the leg the operator put the robot is not known: the estimate alone
        // says when the leg ends.
        self.leg_travel_m = f32::INFINITY;
        Ok(())
    }

    fn relock(&mut self) {
        self.leg_end_since = None;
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
        self.leg_travel_m += odo.travelled_m;
        self.grid.advance(odo.travelled_m)?;
        self.grid.rotate(odo.turned_rad)?;
        let grid_scan = self.grid_scan(input.scan);
        self.grid.update_from_scan(
            grid_scan.as_ref().unwrap_or(input.scan),
            &Isometry2::identity(),
        )?;
        self.people
            .update(input.time_s, input.scan, odo, &self.params);
        if let Some(r) = input.road {
            self.last_road = Some(r);
            self.last_road_time = Some(input.time_s);
        }

        let velocity = self.decide(input, dt)?;
        let motor = velocity_to_motor(velocity, &self.params.caps)?;
        let mode = match self.phase {
            Phase::Follow => self.follow_mode,
            Phase::Turn { target } => NavMode::Turning { target_rad: target },
            Phase::Align { target } => NavMode::Aligning { target_rad: target },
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
#[cfg(test)]
mod tests_crowd;
