//! The episode runner: the simulated robot driving one route of a world, closed through our
//! crates: beobot-loc (the Kalman odometry of wheels and IMU, Monte-Carlo localization on the
//! topological map with gist and late landmark matches), beobot-map (the local grid inside the
//! navigator) and beobot-nav (the [`Navigator`](beobot_nav::navigator::Navigator)).
//!
//! Each 10 Hz step: pedestrians walk; the sensors read the true state; the odometry filter and
//! the localizer update; the navigator turns the estimate, the road observation, the scan and
//! the odometry into BeoPilot commands; the motor model (the inverse of the command
//! conversion, with the DWA's acceleration limits) moves the robot, in two sub-steps checked
//! for footprint collisions. A collision, or the robot not moving 0.5 m in 10 s, is an
//! *intervention*: an operator puts the robot back on the road center (a meter further when
//! stuck), facing along it, and the episode goes on.
//!
//! The step is split between a [`WorldStepper`] (the true world: pedestrians, the motor
//! model and motion, the sensors, collisions, interventions, the records) and a
//! [`RobotStepper`] (odometry, localization and the navigator: a [`SensorFrame`] in, a
//! [`RobotCommand`] out), which exchange plain serde data; [`run_episode`] is the loop over
//! the two, and the same loop over a bus between processes gives the same episode.
//!
//! In camera mode ([`EpisodeConfig::camera`]) the road observation comes from the rendered
//! view read by the beobot-vision Hough road recognizer ([`crate::camera::CameraSensor`])
//! instead of the abstract road sensor.

use beobot_nav::heading::LateralParams;
use beobot_nav::navigator::{LateralTarget, NavigatorParams};
use serde::{Deserialize, Serialize};

use crate::SimError;
use crate::camera::RenderParams;
use crate::sensors::SensorParams;
use crate::world::World;

mod body;
mod frames;
mod robot_step;
mod route;
mod stream;
mod world_step;

pub use robot_step::{Localization, RobotCommand, RobotStepper};
pub use world_step::{GroundTruth, RoadFrame, SensorFrame, StepOutcome, WorldStepper, move_body};

/// The simulated body's half extents, meters: Beobot 2.0 is 60 cm long and 57 cm wide
/// (Table 3.1); the planners model it as a 60 cm square.
pub const BODY_HALF_EXTENTS_M: [f32; 2] = [0.30, 0.285];
/// The robot moves this far before the scene around it is cut out anew, meters.
pub(crate) const LOCAL_REBUILD_M: f32 = 5.0;
/// Seconds without moving 0.5 m that count as stuck (an intervention).
pub const STUCK_S: f64 = 10.0;

/// A robot this close to its route's goal when it stops there has reached it, meters.
pub const ARRIVAL_RADIUS_M: f32 = 2.0;

/// Below this speed (m/s, and rad/s for turning) a planner outside the episode has
/// commanded the robot to stop ([`WorldStepper::apply_velocity`]).
pub const STOPPED_SPEED: f32 = 0.05;
/// Everything an episode is run with.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeConfig {
    /// Route name in the world.
    pub route: String,
    /// RNG seed: the same seed gives the same episode.
    pub seed: u64,
    /// Crowd level, `"low"` or `"high"`.
    pub crowd: String,
    /// Control period, seconds (0.1: 10 Hz).
    pub dt_s: f64,
    /// Sensor noise.
    pub sensors: SensorParams,
    /// The navigator. `Default` holds the robot on the road center
    /// ([`LateralTarget::Offset`]`(0)`), the lateral-deviation figure's reference.
    pub navigator: NavigatorParams,
    /// σ of eq. 5.4's landmark likelihood, meters (converted to the map-diagonal fraction
    /// [`MclParams::landmark_sigma_fraction`](beobot_loc::mcl::MclParams::landmark_sigma_fraction)).
    pub landmark_sigma_m: f64,
    /// Particles.
    pub particles: usize,
    /// Keep per-step records.
    pub record_steps: bool,
    /// Give up after this many simulated seconds (`None`: 120 s plus the route at 0.2 m/s).
    pub max_time_s: Option<f64>,
    /// Camera mode: render the robot's view with these parameters each step and steer by
    /// the beobot-vision Hough road recognizer run on it ([`crate::camera::CameraSensor`])
    /// instead of the abstract road sensor. `None` (the default): the abstract sensor.
    /// Needs the `camera` feature.
    #[serde(default)]
    pub camera: Option<RenderParams>,
}

impl EpisodeConfig {
    /// The defaults for `route`, `seed` and `crowd`.
    #[must_use]
    pub fn new(route: &str, seed: u64, crowd: &str) -> Self {
        Self {
            route: route.to_string(),
            seed,
            crowd: crowd.to_string(),
            dt_s: 0.1,
            sensors: SensorParams::default(),
            navigator: NavigatorParams {
                lateral_target: LateralTarget::Offset(0.0),
                // The Beobot's 5 mm per update at the road recognizer's 50 Hz (5.2.2.1) is
                // 25 cm/s; at this 10 Hz step that is 2.5 cm per update.
                lateral: LateralParams {
                    max_step_m: 0.025,
                    ..LateralParams::default()
                },
                ..NavigatorParams::default()
            },
            landmark_sigma_m: 4.0,
            particles: 100,
            record_steps: false,
            max_time_s: None,
            camera: None,
        }
    }
}

/// One step's record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepRecord {
    /// Simulated time, seconds.
    pub t: f64,
    /// True pose `[x, y, heading]`, meters and radians.
    pub pose: [f32; 3],
    /// Estimated position `[x, y]`.
    pub estimate: [f32; 2],
    /// Localization error, meters.
    pub loc_error_m: f32,
    /// Distance from the road center line, meters.
    pub lateral_m: f32,
    /// Commanded `[v, w]`.
    pub command: [f32; 2],
    /// BeoPilot `[translation, rotation]` commands.
    pub motor: [f32; 2],
    /// The velocity the body executed this step `[v, w]` (the motor model's output).
    #[serde(default)]
    pub velocity: [f32; 2],
    /// The nearest pedestrian, robot frame: `[x, y, vx, vy]` (position of its center at the
    /// start of the step, meters, and its velocity over the step, m/s), for diagnosing
    /// who moved into whom.
    #[serde(default)]
    pub nearest_pedestrian: Option<[f32; 4]>,
    /// The navigator's mode.
    pub mode: String,
    /// Events this step (collision, intervention, landmark, wrong landmark, arrived).
    pub events: Vec<String>,
}

/// An episode's summary (the `beobot simulate` line).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeSummary {
    /// World name.
    pub world: String,
    /// Route name.
    pub route: String,
    /// Seed.
    pub seed: u64,
    /// Crowd level.
    pub crowd: String,
    /// Whether the robot stopped within 2 m of the destination.
    pub reached: bool,
    /// Footprint collisions.
    pub collisions: u32,
    /// Interventions (collisions and 10 s stuck).
    pub interventions: u32,
    /// Distance driven, meters.
    pub distance_m: f64,
    /// Median localization error, meters.
    pub loc_error_median_m: Option<f64>,
    /// 95th percentile of the localization error, meters.
    pub loc_error_p95_m: Option<f64>,
    /// Median distance from the road center line, meters.
    pub lateral_median_m: Option<f64>,
    /// Simulated seconds.
    pub sim_s: f64,
    /// Wall-clock seconds the episode took.
    pub wall_s: f64,
}

/// An episode's result.
#[derive(Debug, Clone, PartialEq)]
pub struct Episode {
    /// The summary.
    pub summary: EpisodeSummary,
    /// Per-step records (when asked for) .
    pub steps: Vec<StepRecord>,
    /// The true trajectory with its localization error, `(x, y, error)` per step (always
    /// kept, for the trajectory picture).
    pub trajectory: Vec<[f32; 3]>,
}

pub(crate) fn percentile(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let i = ((sorted.len() - 1) as f64 * q).round() as usize;
    Some(sorted[i.min(sorted.len() - 1)])
}

/// Runs one episode of `config` in `world`: the loop over a [`WorldStepper`] and a
/// [`RobotStepper`].
///
/// # Errors
/// [`SimError::UnknownRoute`], [`SimError::InvalidParameter`] for a bad crowd name or
/// period, and errors of the localizer or navigator (not expected on a valid world).
///
/// ```
/// use beobot_sim::builtin;
/// use beobot_sim::episode::{EpisodeConfig, run_episode};
/// let world = builtin::short_world();
/// let mut config = EpisodeConfig::new("short", 1, "low");
/// config.max_time_s = Some(2.0);
/// let episode = run_episode(&world, &config)?;
/// assert_eq!(episode.trajectory.len(), 20);
/// # Ok::<(), beobot_sim::SimError>(())
/// ```
pub fn run_episode(world: &World, config: &EpisodeConfig) -> Result<Episode, SimError> {
    let mut sim = WorldStepper::new(world, config)?;
    let mut robot = RobotStepper::new(world, config)?;
    while let Some(frame) = sim.sense()? {
        let localization = robot.localize(&frame)?;
        let road = sim.observe_road(&localization)?;
        let command = robot.navigate(&frame, &localization, &road)?;
        if sim.apply(&command)? == StepOutcome::Arrived {
            break;
        }
    }
    Ok(sim.finish())
}
