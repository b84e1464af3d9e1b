//! The plain data a [`super::WorldStepper`] and a [`super::RobotStepper`] exchange each step.

use beobot_loc::mcl::LandmarkObservation;
use beobot_map::grid::LaserScan;
use beobot_map::topological::Location;
use beobot_nav::navigator::RoadObservation;
use serde::{Deserialize, Serialize};

/// What the robot's sensors read at one step, except the road camera (see [`RoadFrame`]):
/// the input of [`super::RobotStepper::localize`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SensorFrame {
    /// Step number, from 1.
    pub step: u64,
    /// Simulated time, seconds.
    pub time_s: f64,
    /// The control period, seconds.
    pub dt_s: f64,
    /// The planar laser's scan, robot frame (a no-return beam is infinite).
    pub scan: LaserScan,
    /// Wheel-encoder travel `[left, right]` since the previous frame, meters.
    pub wheels_m: [f64; 2],
    /// The IMU's yaw, world frame, radians in (−π, π].
    pub imu_yaw_rad: f64,
    /// The gist classifier's likelihood of each map segment (eq. 5.3), when a gist
    /// observation was made this step (once a second).
    pub gist_likelihood: Option<Vec<f64>>,
    /// Landmark matches arriving this step (each 1–3 s after its frame was taken).
    pub landmarks: Vec<LandmarkObservation>,
    /// An operator put the robot back on the road center at the end of the previous step,
    /// at the start of this route leg: the navigator restarts there.
    pub restarted_at_leg: Option<usize>,
    /// Position of the episode's random stream after the world's draws this step. The
    /// localizer's particle filter draws from the same stream (as the single-process runner
    /// always did), so a [`super::RobotStepper`] in another process draws the very numbers an
    /// in-process one would. `None`: the localizer keeps its own stream.
    pub rng_position: Option<u64>,
}

/// The road observation of one step, made after the localizer's draws from the shared
/// stream: the rest of the input of [`super::RobotStepper::navigate`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RoadFrame {
    /// Step number of the [`SensorFrame`] it completes.
    pub step: u64,
    /// The road recognizer's output, `None` for a drop-out.
    pub road: Option<RoadObservation>,
}

/// The robot's true place at one step ([`WorldStepper::ground_truth`](super::WorldStepper::ground_truth)).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GroundTruth {
    /// The true pose's projection on the route, as a place on the topological map.
    pub location: Location,
    /// The true heading, world frame, radians.
    pub heading_rad: f32,
    /// The signed offset from the route's center line, meters, positive left.
    pub lateral_m: f32,
}

/// What [`WorldStepper::apply`](super::WorldStepper::apply) did with a command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum StepOutcome {
    /// The episode goes on.
    Running,
    /// The robot arrived (the navigator stopped at the destination).
    Arrived,
}
