//! The world stepper: the true world of an episode (pedestrians, the motor model and the
//! body's motion, collisions, interventions) and the sensors read from it, one control step
//! at a time.

use beobot_loc::mcl::LandmarkObservation;
use beobot_loc::odometry::WHEEL_SEPARATION_M;
use beobot_map::grid::LaserScan;
use beobot_nav::dwa::Velocity;
use beobot_nav::navigator::{NavMode, RoadObservation};
use beobot_nav::robot::{MotorCommand, motor_to_velocity};
use nalgebra::{Isometry2, Point2};
use rand::{Rng, RngExt};
use rand_distr::StandardNormal;

pub use super::body::move_body;
use super::body::{edge_of, facing_projection, motor_pair, nearest_pedestrian};
pub use super::frames::{GroundTruth, RoadFrame, SensorFrame, StepOutcome};
use super::robot_step::{Localization, RobotCommand};
use super::route::{Projection, RoutePath};
use super::stream::{Stream, StreamPosition};
use super::{
    ARRIVAL_RADIUS_M, BODY_HALF_EXTENTS_M, Episode, EpisodeConfig, EpisodeSummary, LOCAL_REBUILD_M,
    STUCK_S, StepRecord, percentile,
};
use crate::SimError;
use crate::crowd::Crowd;
use crate::geometry::{Scene, wrap};
use crate::sensors::SensorParams;
use crate::world::World;

mod external;

/// Mixed into the seed for the camera's image noise, a stream of its own: the other sensors
/// read the same noise in camera mode as with the abstract road sensor.
#[cfg(feature = "camera")]
const CAMERA_SEED_SALT: u64 = 0xCA3E_2A00_5EED_0001;

/// The phase a [`WorldStepper`] waits in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    Sense,
    Road,
    Apply,
    Done,
}

/// The truth of one step, between its phases.
#[derive(Debug, Clone)]
struct StepState {
    here: Point2<f32>,
    heading: f32,
    proj: Projection,
    events: Vec<String>,
    nearest_pedestrian: Option<[f32; 4]>,
    estimate: [f32; 2],
    loc_error: f32,
}

fn gauss<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    rng.sample(StandardNormal)
}

/// The world of one episode, stepped by its sensor frames and the robot's commands.
///
/// Each control step has three phases, in this order: [`sense`](Self::sense) moves the
/// pedestrians and reads the laser, encoders, IMU, gist and landmark matches into a
/// [`SensorFrame`]; [`observe_road`](Self::observe_road) takes the robot's [`Localization`]
/// of that frame and reads the road camera into a [`RoadFrame`]; [`apply`](Self::apply)
/// runs the robot's [`RobotCommand`] through the motor model, moves the body in two
/// sub-steps checked for collisions, and makes the interventions of the module docs.
/// [`run_episode`](super::run_episode) is the loop over this and a
/// [`RobotStepper`](super::RobotStepper).
pub struct WorldStepper<'w> {
    world: &'w World,
    config: EpisodeConfig,
    sp: SensorParams,
    rng: Stream,
    #[cfg(feature = "camera")]
    camera: Option<crate::camera::CameraSensor>,
    scene: Scene,
    local: Option<(Point2<f32>, Scene)>,
    local_radius: f32,
    route: RoutePath,
    crowd: Crowd,
    angles: Vec<f32>,
    step_angle: f32,
    max_time: f64,
    goal: Point2<f32>,
    started: std::time::Instant,
    // The state of the world.
    pose: Isometry2<f32>,
    vel: Velocity,
    t: f64,
    step: u64,
    true_leg: usize,
    imu_bias: f64,
    pending: Vec<(f64, LandmarkObservation)>,
    next_gist: f64,
    next_landmark: f64,
    wheels: (f64, f64),
    anchor: (f64, Point2<f32>),
    in_contact: bool,
    restart: Option<usize>,
    // The records.
    collisions: u32,
    interventions: u32,
    distance: f64,
    reached: bool,
    loc_errors: Vec<f64>,
    laterals: Vec<f64>,
    steps: Vec<StepRecord>,
    trajectory: Vec<[f32; 3]>,
    phase: Phase,
    current: Option<StepState>,
}

impl<'w> WorldStepper<'w> {
    /// The world of `config` in `world`, the robot at the route's start.
    ///
    /// # Errors
    /// [`SimError::UnknownRoute`], [`SimError::InvalidParameter`] for a bad crowd name or
    /// period, or camera mode without the `camera` feature.
    pub fn new(world: &'w World, config: &EpisodeConfig) -> Result<Self, SimError> {
        let started = std::time::Instant::now();
        let spec = world.route(&config.route)?;
        let legs = world.route_legs(spec).map_err(|reason| SimError::World {
            field: "routes".into(),
            reason,
        })?;
        let level = world.crowd_level(&config.crowd)?;
        if !(config.dt_s.is_finite() && config.dt_s > 0.0 && config.dt_s <= 1.0) {
            return Err(SimError::InvalidParameter {
                name: "dt_s",
                reason: "must lie in (0, 1]",
            });
        }
        let sp = config.sensors;
        #[cfg(feature = "camera")]
        let camera = config
            .camera
            .map(|p| crate::camera::CameraSensor::new(p, config.seed ^ CAMERA_SEED_SALT))
            .transpose()?;
        #[cfg(not(feature = "camera"))]
        if config.camera.is_some() {
            return Err(SimError::InvalidParameter {
                name: "camera",
                reason: "beobot-sim was built without its camera feature",
            });
        }
        let mut rng = Stream::seeded(config.seed);
        let scene = Scene::new(world);
        // The laser and landmark sight lines are cast against the scene within reach of the
        // robot, rebuilt whenever it has moved LOCAL_REBUILD_M from the last center.
        let reach = sp.laser_max_m.max(sp.landmark_range_m[1]);
        let local_radius = reach + LOCAL_REBUILD_M + 1.0;
        let route = RoutePath::new(world, &legs);
        let mut crowd = Crowd::new(world, level, &mut rng);
        let (start, heading0) = route.at(0, 0.0);
        let pose = Isometry2::new(start.coords, heading0);
        let h = BODY_HALF_EXTENTS_M;
        crowd.keep_clear_of(
            start,
            h[0].hypot(h[1]) + crate::geometry::PEDESTRIAN_RADIUS_M + 0.1,
        );
        let angles = sp.laser_angles();
        let step_angle = if angles.len() > 1 {
            angles[1] - angles[0]
        } else {
            0.0
        };
        let max_time = config
            .max_time_s
            .unwrap_or(120.0 + f64::from(route.length) / 0.2);
        let goal = route.at(route.leg_count() - 1, f32::INFINITY).0;
        Ok(Self {
            world,
            config: config.clone(),
            sp,
            rng,
            #[cfg(feature = "camera")]
            camera,
            scene,
            local: None,
            local_radius,
            route,
            crowd,
            angles,
            step_angle,
            max_time,
            goal,
            started,
            pose,
            vel: Velocity::default(),
            t: 0.0,
            step: 0,
            true_leg: 0,
            imu_bias: 0.0,
            pending: Vec::new(),
            next_gist: 0.0,
            next_landmark: 0.0,
            wheels: (0.0, 0.0),
            anchor: (0.0, start),
            in_contact: false,
            restart: None,
            collisions: 0,
            interventions: 0,
            distance: 0.0,
            reached: false,
            loc_errors: Vec::new(),
            laterals: Vec::new(),
            steps: Vec::new(),
            trajectory: Vec::new(),
            phase: Phase::Sense,
            current: None,
        })
    }

    /// The robot's true pose, world frame.
    #[must_use]
    pub fn pose(&self) -> Isometry2<f32> {
        self.pose
    }

    /// The step records so far (when [`EpisodeConfig::record_steps`]).
    #[must_use]
    pub fn steps(&self) -> &[StepRecord] {
        &self.steps
    }

    fn expect(&self, phase: Phase, what: &'static str) -> Result<(), SimError> {
        if self.phase == phase {
            Ok(())
        } else {
            Err(SimError::InvalidParameter {
                name: what,
                reason: "called out of order (each step is sense, observe_road, apply)",
            })
        }
    }

    /// Starts the next step: the pedestrians walk and the sensors are read. `None` once the
    /// robot arrived or the episode's time is up.
    ///
    /// # Errors
    /// [`SimError::InvalidParameter`] when the previous step was not completed.
    pub fn sense(&mut self) -> Result<Option<SensorFrame>, SimError> {
        if self.phase == Phase::Done || self.t >= self.max_time {
            self.phase = Phase::Done;
            return Ok(None);
        }
        self.expect(Phase::Sense, "sense")?;
        let dt = self.config.dt_s;
        let sp = self.sp;
        self.t += dt;
        self.step += 1;
        let t = self.t;
        let mut events: Vec<String> = Vec::new();
        let before = self
            .config
            .record_steps
            .then(|| self.crowd.positions().to_vec());
        self.crowd
            .step(dt as f32, &self.pose, BODY_HALF_EXTENTS_M, self.vel.v_mps);
        let nearest_pedestrian =
            before.and_then(|b| nearest_pedestrian(&self.pose, &b, self.crowd.positions(), dt));
        let here = Point2::from(self.pose.translation.vector);
        let heading = self.pose.rotation.angle();
        let route = &self.route;
        let proj = route.project(
            here,
            self.true_leg.saturating_sub(1),
            (self.true_leg + 1).min(route.leg_count() - 1),
        );
        self.true_leg = proj.leg;

        // Laser.
        if self
            .local
            .as_ref()
            .is_none_or(|(c, _)| (here - c).norm() > LOCAL_REBUILD_M)
        {
            self.local = Some((here, self.scene.near(here, self.local_radius)));
        }
        let near = self.local.as_ref().map_or(&self.scene, |(_, s)| s);
        let rng = &mut self.rng;
        let mut ranges = near.scan(
            &self.pose,
            &self.angles,
            sp.laser_max_m,
            self.crowd.positions(),
        );
        for r in &mut ranges {
            if rng.random::<f64>() < sp.laser_dropout {
                *r = f32::INFINITY;
            } else if r.is_finite() {
                *r = (*r + sp.laser_sigma_m * gauss(rng) as f32).max(0.0);
            }
        }
        let scan = LaserScan::evenly_spaced(
            ranges,
            self.angles.first().copied().unwrap_or(0.0),
            self.step_angle,
            0.03,
            sp.laser_max_m,
        );

        // Encoders (the previous step's wheel travel, with slip) and IMU.
        let slip = |w: f64, rng: &mut Stream| w * (1.0 + sp.wheel_slip_sigma * gauss(rng));
        let (l, r) = (slip(self.wheels.0, rng), slip(self.wheels.1, rng));
        self.imu_bias += sp.imu_bias_walk_rad * dt.sqrt() * gauss(rng);
        let yaw = f64::from(heading) + self.imu_bias + sp.imu_sigma_rad * gauss(rng);

        // Gist, once a second.
        let map = &self.world.map;
        let mut phi = None;
        if t >= self.next_gist {
            self.next_gist += sp.gist_period_s;
            let row = self.world.gist_row(route.leg_segment(self.true_leg));
            let mut u = rng.random::<f64>();
            let mut k = row.len() - 1;
            for (j, p) in row.iter().enumerate() {
                if u < *p {
                    k = j;
                    break;
                }
                u -= p;
            }
            phi = Some(
                (0..map.segment_count())
                    .map(|j| self.world.gist_row(j)[k].max(1e-6))
                    .collect::<Vec<f64>>(),
            );
        }

        // Landmark queries, once a second, answered 1-3 s later.
        if t >= self.next_landmark {
            self.next_landmark += sp.landmark_period_s;
            let visible = self.world.landmarks.iter().any(|lm| {
                let d = lm - here;
                let dist = d.norm();
                let bearing = wrap(d.y.atan2(d.x) - heading);
                dist >= sp.landmark_range_m[0]
                    && dist <= sp.landmark_range_m[1]
                    && bearing.abs() <= 60f32.to_radians()
                    && near
                        .cast(here, d.y.atan2(d.x), dist)
                        .is_none_or(|h| h >= dist - 0.3)
            });
            if visible && rng.random::<f64>() < sp.landmark_success {
                let mut d =
                    f64::from(route.route_distance(&proj)) + sp.landmark_sigma_m * gauss(rng);
                let wrong = rng.random::<f64>() < sp.landmark_wrong;
                if wrong {
                    let k = rng.random_range(1..=3) as f64 * 8.0;
                    d += if rng.random::<bool>() { k } else { -k };
                    events.push("wrong_landmark".into());
                }
                let lat = sp.landmark_latency_s[0]
                    + (sp.landmark_latency_s[1] - sp.landmark_latency_s[0]) * rng.random::<f64>();
                self.pending.push((
                    t + lat,
                    LandmarkObservation {
                        frame_time_s: t,
                        location: route.location_at_distance(d as f32),
                    },
                ));
            }
        }
        let due: Vec<LandmarkObservation> = self
            .pending
            .iter()
            .filter(|(at, _)| *at <= t)
            .map(|(_, o)| *o)
            .collect();
        self.pending.retain(|(at, _)| *at > t);
        if !due.is_empty() {
            events.push("landmark".into());
        }
        self.current = Some(StepState {
            here,
            heading,
            proj,
            events,
            nearest_pedestrian,
            estimate: [f32::NAN; 2],
            loc_error: f32::NAN,
        });
        self.phase = Phase::Road;
        Ok(Some(SensorFrame {
            step: self.step,
            time_s: t,
            dt_s: dt,
            scan,
            wheels_m: [l, r],
            imu_yaw_rad: beobot_loc::odometry::wrap_angle_rad(yaw),
            gist_likelihood: phi,
            landmarks: due,
            restarted_at_leg: self.restart.take(),
            rng_position: Some(self.rng.position()),
        }))
    }

    /// The road camera's observation of this step, after the localizer's `localization` of
    /// its frame (whose estimate the step's record keeps, and whose stream position the
    /// world's draws go on from).
    ///
    /// # Errors
    /// [`SimError::InvalidParameter`] out of order or for another step's localization;
    /// [`SimError::Camera`] from the camera mode's recognizer.
    pub fn observe_road(&mut self, localization: &Localization) -> Result<RoadFrame, SimError> {
        self.expect(Phase::Road, "observe_road")?;
        if localization.step != self.step {
            return Err(SimError::InvalidParameter {
                name: "localization",
                reason: "of another step than the last sensor frame",
            });
        }
        self.rng.set_position(localization.rng_position);
        if let Some(cur) = self.current.as_mut() {
            let point = localization.estimate.point;
            cur.estimate = [point.x, point.y];
            cur.loc_error = (point - cur.proj.point).norm();
        }
        self.read_road()
    }

    fn read_road(&mut self) -> Result<RoadFrame, SimError> {
        let sp = self.sp;
        let Some(cur) = self.current.as_mut() else {
            return Err(SimError::InvalidParameter {
                name: "observe_road",
                reason: "no step in progress",
            });
        };
        let (here, heading) = (cur.here, cur.heading);
        // Road observation: of the road the camera faces.
        let road_proj = facing_projection(&self.route, &cur.proj, here, heading);
        let corridor =
            edge_of(self.world, &self.route, &road_proj).and_then(|e| self.world.corridor(e));
        let rng = &mut self.rng;
        let road = corridor.and_then(|c| {
            let f = if c.open {
                sp.road_open_noise_factor
            } else {
                1.0
            };
            let drop = if c.open {
                sp.road_dropout_open
            } else {
                sp.road_dropout
            };
            if rng.random::<f64>() < drop {
                return None;
            }
            let mut h = wrap(road_proj.heading - heading)
                + f * sp.road_heading_sigma_rad * gauss(rng) as f32;
            let mut lat = road_proj.lateral + f * sp.road_lateral_sigma_m * gauss(rng) as f32;
            if rng.random::<f64>() < sp.road_wrong {
                h += (rng.random::<f32>() * 2.0 - 1.0) * 15f32.to_radians();
                lat += rng.random::<f32>() * 2.0 - 1.0;
            }
            Some(RoadObservation {
                heading_rad: h,
                lateral_m: lat,
            })
        });
        // Camera mode: the road recognizer on the rendered view replaces the abstract
        // observation (drawn anyway, so that the other sensors' noise stays the same); a
        // frame without an estimate is a drop-out, as the abstract sensor's.
        #[cfg(feature = "camera")]
        let road = match self.camera.as_mut() {
            Some(c) => {
                let o = c.observe(self.world, &self.pose, self.crowd.positions())?;
                if o.is_none() {
                    cur.events.push("camera:no_road".into());
                }
                o
            }
            None => road,
        };
        self.phase = Phase::Apply;
        Ok(RoadFrame {
            step: self.step,
            road,
        })
    }

    /// Ends the step: the robot's `command` through the motor model, the motion, collisions
    /// and interventions, and the step's record.
    ///
    /// # Errors
    /// [`SimError::InvalidParameter`] out of order or for another step's command.
    pub fn apply(&mut self, command: &RobotCommand) -> Result<StepOutcome, SimError> {
        self.expect(Phase::Apply, "apply")?;
        if command.step != self.step {
            return Err(SimError::InvalidParameter {
                name: "command",
                reason: "of another step than the last sensor frame",
            });
        }
        let out = &command.nav;
        self.drive(out.motor, out.velocity, Some(out.mode), command.arrived)
    }

    /// The motor command through the motor model and the motion; `mode` is the navigator's
    /// (`None`: a planner outside the episode).
    fn drive(
        &mut self,
        motor: MotorCommand,
        velocity: Velocity,
        mode: Option<NavMode>,
        arrived: bool,
    ) -> Result<StepOutcome, SimError> {
        let Some(mut cur) = self.current.take() else {
            return Err(SimError::InvalidParameter {
                name: "apply",
                reason: "no step in progress",
            });
        };
        let dt = self.config.dt_s;
        let t = self.t;
        let here = cur.here;
        // Motor model and motion, in two checked sub-steps.
        let target = motor_to_velocity(motor, &self.config.navigator.caps);
        let dwa = &self.config.navigator.plan.dwa;
        let dv = dwa.accel_mps2 * dt as f32;
        let dw = dwa.yaw_accel_radps2 * dt as f32;
        let vel = self.vel;
        self.vel = Velocity::new(
            vel.v_mps + (target.v_mps - vel.v_mps).clamp(-dv, dv),
            vel.w_radps + (target.w_radps - vel.w_radps).clamp(-dw, dw),
        );
        let (moved, contact) = move_body(
            &self.scene,
            &self.pose,
            self.vel,
            dt as f32,
            self.crowd.positions(),
        );
        let b = WHEEL_SEPARATION_M;
        let step_m = (Point2::from(moved.translation.vector) - here).norm();
        self.wheels = if contact.is_some() {
            (0.0, 0.0)
        } else {
            let (v, w) = (f64::from(self.vel.v_mps), f64::from(self.vel.w_radps));
            ((v - w * b / 2.0) * dt, (v + w * b / 2.0) * dt)
        };
        self.distance += f64::from(step_m);
        self.pose = moved;
        if let Some(c) = contact {
            if !self.in_contact {
                self.collisions += 1;
                cur.events.push(format!("collision:{c:?}").to_lowercase());
            }
            self.in_contact = true;
            self.vel = Velocity::default();
        } else {
            self.in_contact = false;
        }
        let now = Point2::from(self.pose.translation.vector);
        if (now - self.anchor.1).norm() >= 0.5 {
            self.anchor = (t, now);
        }
        let stuck = t - self.anchor.0 >= STUCK_S;
        if (contact.is_some() || stuck) && !arrived {
            self.intervene(stuck, now, &mut cur.events);
        }

        let lateral = cur.proj.lateral.abs();
        if cur.loc_error.is_finite() {
            self.loc_errors.push(f64::from(cur.loc_error));
        }
        if !matches!(mode, Some(NavMode::Turning { .. })) {
            self.laterals.push(f64::from(lateral));
        }
        self.trajectory.push([here.x, here.y, cur.loc_error]);
        // An intervention happens only before arrival, and the navigator's restart (with
        // the next frame) leaves it following.
        if arrived {
            self.reached = (now - self.goal).norm() <= ARRIVAL_RADIUS_M;
            cur.events.push("arrived".into());
        }
        if self.config.record_steps {
            // `now`, not the pose after an intervention: where this step's motion ended.
            self.steps.push(StepRecord {
                t,
                pose: [now.x, now.y, self.pose.rotation.angle()],
                estimate: cur.estimate,
                loc_error_m: cur.loc_error,
                lateral_m: lateral,
                command: [velocity.v_mps, velocity.w_radps],
                motor: motor_pair(motor),
                velocity: [self.vel.v_mps, self.vel.w_radps],
                nearest_pedestrian: cur.nearest_pedestrian,
                mode: mode.map_or_else(|| "External".into(), |m| format!("{m:?}")),
                events: cur.events,
            });
        }
        if arrived {
            self.phase = Phase::Done;
            Ok(StepOutcome::Arrived)
        } else {
            self.phase = Phase::Sense;
            Ok(StepOutcome::Running)
        }
    }

    /// An operator puts the robot back on the road center line (a meter further when stuck),
    /// at the first free spot, facing along the road; the next frame restarts the navigator.
    fn intervene(&mut self, stuck: bool, now: Point2<f32>, events: &mut Vec<String>) {
        self.interventions += 1;
        events.push(
            if stuck {
                "intervention:stuck"
            } else {
                "intervention:collision"
            }
            .into(),
        );
        let route = &self.route;
        let p = route.project(now, self.true_leg, self.true_leg);
        let ahead = if stuck { 1.0 } else { 0.0 };
        // The first free spot on the center line from there, half a meter at a time
        // (into the next leg past a leg's end).
        let d0 = route.route_distance(&p) + ahead;
        let (mut reset_leg, mut c, mut h) = route.at_distance(d0);
        for k in 0..20 {
            let (l, q, hq) = route.at_distance(d0 + 0.5 * k as f32);
            let candidate = Isometry2::new(q.coords, hq);
            if self
                .scene
                .footprint_contact(&candidate, BODY_HALF_EXTENTS_M, self.crowd.positions())
                .is_none()
            {
                (reset_leg, c, h) = (l, q, hq);
                break;
            }
        }
        self.pose = Isometry2::new(c.coords, h);
        self.vel = Velocity::default();
        self.wheels = (0.0, 0.0);
        self.restart = Some(reset_leg);
        #[cfg(feature = "camera")]
        if let Some(c) = self.camera.as_mut() {
            c.reset();
        }
        self.anchor = (self.t, c);
        self.in_contact = false;
    }

    /// The episode's result.
    #[must_use]
    pub fn finish(mut self) -> Episode {
        self.loc_errors.sort_by(f64::total_cmp);
        self.laterals.sort_by(f64::total_cmp);
        Episode {
            summary: EpisodeSummary {
                world: self.world.name.clone(),
                route: self.config.route.clone(),
                seed: self.config.seed,
                crowd: self.config.crowd.clone(),
                reached: self.reached,
                collisions: self.collisions,
                interventions: self.interventions,
                distance_m: self.distance,
                loc_error_median_m: percentile(&self.loc_errors, 0.5),
                loc_error_p95_m: percentile(&self.loc_errors, 0.95),
                lateral_median_m: percentile(&self.laterals, 0.5),
                sim_s: self.t,
                wall_s: self.started.elapsed().as_secs_f64(),
            },
            steps: self.steps,
            trajectory: self.trajectory,
        }
    }
}

impl std::fmt::Debug for WorldStepper<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("WorldStepper")
            .field("world", &self.world.name)
            .field("route", &self.config.route)
            .field("step", &self.step)
            .field("time_s", &self.t)
            .field("pose", &self.pose)
            .finish_non_exhaustive()
    }
}
