//! The robot stepper: the robot's side of an episode, from a sensor frame to a motor
//! command — the Kalman fusion of wheel odometry and IMU yaw, Monte-Carlo localization on
//! the topological map with the gist likelihood and the landmark matches (dissertation 5.2.1,
//! eqs. 5.1–5.5), and the chapter-5 [`Navigator`] (5.2.2).

use beobot_loc::mcl::{Estimate, EstimateKind, MclParams, MonteCarloLocalizer};
use beobot_loc::odometry::{OdometryKalman, OdometryParams, WHEEL_SEPARATION_M};
use beobot_map::topological::{Location, TopologicalMap};
use beobot_nav::dwa::Velocity;
use beobot_nav::navigator::{NavInput, NavOutput, Navigator, Odometry, PoseEstimate};
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use super::EpisodeConfig;
use super::frames::{RoadFrame, SensorFrame};
use super::stream::{Stream, StreamPosition};
use crate::SimError;
use crate::world::World;

/// The localizer's answer to one [`SensorFrame`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Localization {
    /// Step number of the frame.
    pub step: u64,
    /// The particle filter's estimate (cluster mean), map frame.
    pub estimate: Estimate,
    /// The odometry filter's heading, world frame, radians.
    pub heading_rad: f64,
    /// Heading change since the previous frame, radians (counter-clockwise positive).
    pub turned_rad: f64,
    /// Seconds since the last landmark match arrived (or since the start).
    pub since_match_s: f64,
    /// Position of the shared random stream after the particle filter's draws.
    pub rng_position: u64,
}

/// The robot's answer to one step: the navigator's output and whether it has arrived.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobotCommand {
    /// Step number of the frame.
    pub step: u64,
    /// The navigator's output: the velocity, the BeoPilot motor commands, the behavior.
    pub nav: NavOutput,
    /// The navigator stopped at the destination.
    pub arrived: bool,
}

/// The robot of one episode: a [`SensorFrame`] in, a [`RobotCommand`] out, in two calls per
/// step — [`localize`](Self::localize) on the frame, then [`navigate`](Self::navigate)
/// with the road observation the world makes after it (the order in which the episode's
/// random numbers are drawn). The two halves share no state: each call reads only what the
/// frame and its arguments carry, so the localizer and the navigator may run in two
/// processes, each with its own `RobotStepper`, and still give the single-process results.
pub struct RobotStepper<'w> {
    map: &'w TopologicalMap,
    // The localizer.
    odo: OdometryKalman,
    mcl: MonteCarloLocalizer,
    rng: Stream,
    last_heading: f64,
    last_match_t: f64,
    // The navigator.
    nav: Navigator,
}

impl<'w> RobotStepper<'w> {
    /// The robot of `config` at the start of its route in `world`, as the
    /// [`WorldStepper`](super::WorldStepper) of the same configuration places it.
    ///
    /// # Errors
    /// [`SimError::UnknownRoute`], and errors of the localizer or navigator parameters.
    pub fn new(world: &'w World, config: &EpisodeConfig) -> Result<Self, SimError> {
        let spec = world.route(&config.route)?;
        let legs = world.route_legs(spec).map_err(|reason| SimError::World {
            field: "routes".into(),
            reason,
        })?;
        let route = super::route::RoutePath::new(world, &legs);
        let (_, heading0) = route.at(0, 0.0);
        let map = &world.map;
        let sp = config.sensors;
        // The filter knows its sensors' noise.
        let odo = OdometryKalman::new(
            f64::from(heading0),
            OdometryParams {
                wheel_slip_fraction: sp.wheel_slip_sigma,
                imu_heading_sigma_rad: sp.imu_sigma_rad.max(1e-6),
                initial_heading_sigma_rad: 1f64.to_radians(),
                ..OdometryParams::default()
            },
        );
        let mcl_params = MclParams {
            landmark_sigma_fraction: (config.landmark_sigma_m / map.diagonal_m().max(1.0))
                .clamp(1e-6, 100.0),
            ..MclParams::default().with_particles(config.particles.max(1))
        };
        let mcl = MonteCarloLocalizer::new_at(map, route.location(0, 0.0), mcl_params)?;
        let nav = Navigator::new(map, &legs, config.navigator.clone())?;
        Ok(Self {
            map,
            odo,
            mcl,
            rng: Stream::seeded(config.seed),
            last_heading: f64::from(heading0),
            last_match_t: 0.0,
            nav,
        })
    }

    /// The localizer's half of a step: odometry fusion and the particle filter's predict,
    /// gist and landmark updates and resampling.
    ///
    /// # Errors
    /// Errors of the odometry filter or the localizer (a non-finite reading, say).
    pub fn localize(&mut self, frame: &SensorFrame) -> Result<Localization, SimError> {
        if let Some(p) = frame.rng_position {
            self.rng.set_position(p);
        }
        let t = frame.time_s;
        let [l, r] = frame.wheels_m;
        self.odo.predict_wheels(l, r)?;
        self.odo.update_imu_heading(frame.imu_yaw_rad)?;
        let heading = self.odo.heading_rad();
        let turned = beobot_loc::odometry::wrap_angle_rad(heading - self.last_heading);
        self.last_heading = heading;
        if !frame.landmarks.is_empty() {
            self.last_match_t = t;
        }
        // Along the road at the estimate: the travel that is progress on the segment.
        let road = road_heading_at_estimate(&self.mcl, self.map).unwrap_or(heading as f32);
        let u = self.odo.take_longitudinal_m(f64::from(road))?;
        let outcome = self.mcl.step(
            self.map,
            t,
            u,
            frame.gist_likelihood.as_deref(),
            &frame.landmarks,
            EstimateKind::ClusterMean,
            &mut self.rng,
        )?;
        Ok(Localization {
            step: frame.step,
            estimate: outcome.estimate,
            heading_rad: heading,
            turned_rad: turned,
            since_match_s: t - self.last_match_t,
            rng_position: self.rng.position(),
        })
    }

    /// The navigator's half of a step: the chapter-5 navigator on the localization, the
    /// road observation, the scan and the wheel odometry of the frame.
    ///
    /// # Errors
    /// [`SimError::InvalidParameter`] for a road frame of another step; the navigator's
    /// errors.
    pub fn navigate(
        &mut self,
        frame: &SensorFrame,
        localization: &Localization,
        road: &RoadFrame,
    ) -> Result<RobotCommand, SimError> {
        if road.step != frame.step || localization.step != frame.step {
            return Err(SimError::InvalidParameter {
                name: "navigate",
                reason: "frame, localization and road of different steps",
            });
        }
        if let Some(leg) = frame.restarted_at_leg {
            self.nav.restart_at(leg)?;
        }
        let dt = frame.dt_s;
        let [l, r] = frame.wheels_m;
        let travelled = ((l + r) / 2.0) as f32;
        let measured = Velocity::new(
            (travelled as f64 / dt) as f32,
            ((r - l) / WHEEL_SEPARATION_M / dt) as f32,
        );
        let e = &localization.estimate;
        let nav = self.nav.step(&NavInput {
            time_s: frame.time_s,
            pose: PoseEstimate {
                segment: e.location.segment,
                fraction: e.location.fraction,
                heading_rad: localization.heading_rad as f32,
            },
            road: road.road,
            scan: &frame.scan,
            odometry: Odometry {
                velocity: Velocity::new(
                    measured.v_mps.clamp(-10.0, 10.0),
                    measured.w_radps.clamp(-10.0, 10.0),
                ),
                travelled_m: travelled,
                turned_rad: localization.turned_rad as f32,
            },
            since_match_s: Some(localization.since_match_s),
        })?;
        Ok(RobotCommand {
            step: frame.step,
            nav,
            arrived: self.nav.arrived(),
        })
    }
}

/// The road direction at the localizer's current estimate (for the longitudinal motion).
fn road_heading_at_estimate(mcl: &MonteCarloLocalizer, map: &TopologicalMap) -> Option<f32> {
    let est = mcl.estimate(map, EstimateKind::Best).ok()?;
    let len = map.segment_length_m(est.location.segment)?;
    let step = (0.5 / len).min(0.5);
    let a = map
        .point(Location::new(
            est.location.segment,
            (est.location.fraction - step).max(0.0),
        ))
        .ok()?;
    let b = map
        .point(Location::new(
            est.location.segment,
            (est.location.fraction + step).min(1.0),
        ))
        .ok()?;
    let d: Vector2<f32> = b - a;
    Some(d.y.atan2(d.x))
}

impl std::fmt::Debug for RobotStepper<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RobotStepper")
            .field("heading_rad", &self.last_heading)
            .field("last_match_s", &self.last_match_t)
            .field("arrived", &self.nav.arrived())
            .finish_non_exhaustive()
    }
}
