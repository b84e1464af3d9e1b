//! The episode runner: the simulated robot driving one route of a world, closed through our
//! crates: beobot-loc (the Kalman odometry of wheels and IMU, Monte-Carlo localization on the
//! topological map with gist and late landmark matches), beobot-map (the local grid inside the
//! navigator) and beobot-nav (the [`Navigator`]).
//!
//! Each 10 Hz step: pedestrians walk; the sensors read the true state; the odometry filter and
//! the localizer update; the navigator turns the estimate, the road observation, the scan and
//! the odometry into BeoPilot commands; the motor model (the inverse of the command
//! conversion, with the DWA's acceleration limits) moves the robot, in two sub-steps checked
//! for footprint collisions. A collision, or the robot not moving 0.5 m in 10 s, is an
//! *intervention*: an operator puts the robot back on the road center (a meter further when
//! stuck), facing along it, and the episode goes on.
//!
//! In camera mode ([`EpisodeConfig::camera`]) the road observation comes from the rendered
//! view read by the beobot-vision Hough road recognizer ([`crate::camera::CameraSensor`])
//! instead of the abstract road sensor.

use beobot_loc::mcl::{EstimateKind, LandmarkObservation, MclParams, MonteCarloLocalizer};
use beobot_loc::odometry::{OdometryKalman, OdometryParams, WHEEL_SEPARATION_M};
use beobot_map::grid::LaserScan;
use beobot_map::topological::Location;
use beobot_nav::dwa::{Velocity, arc_pose};
use beobot_nav::heading::LateralParams;
use beobot_nav::navigator::{
    LateralTarget, NavInput, NavMode, Navigator, NavigatorParams, Odometry, PoseEstimate,
    RoadObservation,
};
use beobot_nav::robot::{MotorCommand, motor_to_velocity};
use nalgebra::{Isometry2, Point2, Vector2};
use rand::rngs::StdRng;
use rand::{Rng, RngExt, SeedableRng};
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::SimError;
use crate::camera::RenderParams;
use crate::crowd::Crowd;
use crate::geometry::{Contact, Scene, wrap};
use crate::sensors::SensorParams;
use crate::world::World;

/// The simulated body's half extents, meters: Beobot 2.0 is 60 cm long and 57 cm wide
/// (Table 3.1); the planners model it as a 60 cm square.
pub const BODY_HALF_EXTENTS_M: [f32; 2] = [0.30, 0.285];
/// The robot moves this far before the scene around it is cut out anew, meters.
const LOCAL_REBUILD_M: f32 = 5.0;
/// Seconds without moving 0.5 m that count as stuck (an intervention).
pub const STUCK_S: f64 = 10.0;
/// Mixed into the seed for the camera's image noise, a stream of its own: the other sensors
/// read the same noise in camera mode as with the abstract road sensor.
#[cfg(feature = "camera")]
const CAMERA_SEED_SALT: u64 = 0xCA3E_2A00_5EED_0001;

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
    /// [`MclParams::landmark_sigma_fraction`]).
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

/// The route as a polyline through its legs' nodes, for projections.
#[derive(Debug, Clone)]
pub(crate) struct RoutePath {
    /// Per leg: segment, its node points and cumulative lengths.
    legs: Vec<(usize, Vec<Point2<f32>>, Vec<f32>)>,
    start: Vec<f32>,
    pub(crate) length: f32,
}

/// A point's projection on the route.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Projection {
    pub(crate) leg: usize,
    /// Meters along the leg.
    pub(crate) along: f32,
    /// Signed offset, positive left.
    pub(crate) lateral: f32,
    /// Direction of the road there.
    pub(crate) heading: f32,
    /// Index of the piece (edge) within the leg.
    pub(crate) piece: usize,
    pub(crate) point: Point2<f32>,
}

impl RoutePath {
    pub(crate) fn new(world: &World, legs: &[usize]) -> Self {
        let mut out = Vec::new();
        let mut start = Vec::new();
        let mut total = 0.0;
        for &s in legs {
            let pts: Vec<Point2<f32>> = world
                .map
                .segment_nodes(s)
                .unwrap_or(&[])
                .iter()
                .map(|&n| world.map.nodes()[n])
                .collect();
            let mut cum = vec![0.0];
            for w in pts.windows(2) {
                let l = cum.last().copied().unwrap_or(0.0) + (w[1] - w[0]).norm();
                cum.push(l);
            }
            start.push(total);
            total += cum.last().copied().unwrap_or(0.0);
            out.push((s, pts, cum));
        }
        Self {
            legs: out,
            start,
            length: total,
        }
    }

    pub(crate) fn leg_count(&self) -> usize {
        self.legs.len()
    }

    pub(crate) fn leg_segment(&self, leg: usize) -> usize {
        self.legs[leg].0
    }

    pub(crate) fn leg_length(&self, leg: usize) -> f32 {
        self.legs[leg].2.last().copied().unwrap_or(0.0)
    }

    pub(crate) fn route_distance(&self, p: &Projection) -> f32 {
        self.start[p.leg] + p.along
    }

    /// Projection on legs `lo..=hi`, the nearest piece.
    pub(crate) fn project(&self, q: Point2<f32>, lo: usize, hi: usize) -> Projection {
        let mut best: Option<(f32, Projection)> = None;
        for leg in lo..=hi.min(self.legs.len() - 1) {
            let (_, pts, cum) = &self.legs[leg];
            for i in 0..pts.len() - 1 {
                let (a, b) = (pts[i], pts[i + 1]);
                let ab = b - a;
                let len = ab.norm();
                let u = ab / len;
                let t = (q - a).dot(&u).clamp(0.0, len);
                let foot = a + u * t;
                let d = (q - foot).norm();
                let lateral = u.x * (q.y - a.y) - u.y * (q.x - a.x);
                let p = Projection {
                    leg,
                    along: cum[i] + t,
                    lateral,
                    heading: u.y.atan2(u.x),
                    piece: i,
                    point: foot,
                };
                if best.is_none_or(|(bd, _)| d < bd - 1e-4) {
                    best = Some((d, p));
                }
            }
        }
        best.map(|(_, p)| p).unwrap_or(Projection {
            leg: 0,
            along: 0.0,
            lateral: 0.0,
            heading: 0.0,
            piece: 0,
            point: q,
        })
    }

    /// The point and road heading `along` meters into `leg`.
    pub(crate) fn at(&self, leg: usize, along: f32) -> (Point2<f32>, f32) {
        let (_, pts, cum) = &self.legs[leg];
        let along = along.clamp(0.0, cum.last().copied().unwrap_or(0.0));
        for i in 0..pts.len() - 1 {
            if along <= cum[i + 1] || i + 2 == pts.len() {
                let u = (pts[i + 1] - pts[i]).normalize();
                return (pts[i] + u * (along - cum[i]), u.y.atan2(u.x));
            }
        }
        (pts[0], 0.0)
    }

    /// The leg, point and road heading `d` meters along the whole route.
    pub(crate) fn at_distance(&self, d: f32) -> (usize, Point2<f32>, f32) {
        let d = d.clamp(0.0, self.length);
        let mut leg = 0;
        while leg + 1 < self.legs.len() && self.start[leg + 1] <= d {
            leg += 1;
        }
        let (q, h) = self.at(leg, d - self.start[leg]);
        (leg, q, h)
    }

    /// The map location `along` meters into `leg`.
    pub(crate) fn location(&self, leg: usize, along: f32) -> Location {
        let len = self.leg_length(leg).max(1e-6);
        Location::new(self.legs[leg].0, f64::from((along / len).clamp(0.0, 1.0)))
    }

    /// The location `d` meters along the whole route.
    pub(crate) fn location_at_distance(&self, d: f32) -> Location {
        let d = d.clamp(0.0, self.length);
        let mut leg = 0;
        while leg + 1 < self.legs.len() && self.start[leg + 1] <= d {
            leg += 1;
        }
        self.location(leg, d - self.start[leg])
    }
}

fn gauss<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    rng.sample(StandardNormal)
}

fn percentile(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let i = ((sorted.len() - 1) as f64 * q).round() as usize;
    Some(sorted[i.min(sorted.len() - 1)])
}

/// Runs one episode of `config` in `world`.
///
/// # Errors
/// [`SimError::UnknownRoute`], [`SimError::InvalidParameter`] for a bad crowd name or
/// period, and errors of the localizer or navigator (not expected on a valid world).
pub fn run_episode(world: &World, config: &EpisodeConfig) -> Result<Episode, SimError> {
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
    let dt = config.dt_s;
    let sp = config.sensors;
    #[cfg(feature = "camera")]
    let mut camera = config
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
    let mut rng = StdRng::seed_from_u64(config.seed);
    let scene = Scene::new(world);
    // The laser and landmark sight lines are cast against the scene within reach of the
    // robot, rebuilt whenever it has moved LOCAL_REBUILD_M from the last center.
    let reach = sp.laser_max_m.max(sp.landmark_range_m[1]);
    let local_radius = reach + LOCAL_REBUILD_M + 1.0;
    let mut local: Option<(Point2<f32>, Scene)> = None;
    let route = RoutePath::new(world, &legs);
    let mut crowd = Crowd::new(world, level, &mut rng);
    let map = &world.map;

    let (start, heading0) = route.at(0, 0.0);
    let mut pose = Isometry2::new(start.coords, heading0);
    let h = BODY_HALF_EXTENTS_M;
    crowd.keep_clear_of(
        start,
        h[0].hypot(h[1]) + crate::geometry::PEDESTRIAN_RADIUS_M + 0.1,
    );
    let mut vel = Velocity::default();
    let mut odo = OdometryKalman::new(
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
    let mut mcl = MonteCarloLocalizer::new_at(map, route.location(0, 0.0), mcl_params)?;
    let mut nav = Navigator::new(map, &legs, config.navigator.clone())?;
    let angles = sp.laser_angles();
    let step_angle = if angles.len() > 1 {
        angles[1] - angles[0]
    } else {
        0.0
    };

    let max_time = config
        .max_time_s
        .unwrap_or(120.0 + f64::from(route.length) / 0.2);
    let mut t = 0.0f64;
    let mut true_leg = 0usize;
    let mut imu_bias = 0.0f64;
    let mut pending: Vec<(f64, LandmarkObservation)> = Vec::new();
    let mut last_match_t = 0.0f64;
    let mut next_gist = 0.0f64;
    let mut next_landmark = 0.0f64;
    let mut last_heading = f64::from(heading0);
    let mut wheels = (0.0f64, 0.0f64);
    let mut collisions = 0u32;
    let mut interventions = 0u32;
    let mut distance = 0.0f64;
    let mut loc_errors = Vec::new();
    let mut laterals = Vec::new();
    let mut steps = Vec::new();
    let mut trajectory = Vec::new();
    let mut anchor = (t, Point2::from(pose.translation.vector));
    let mut in_contact = false;
    let mut reached = false;
    let goal = route.at(route.leg_count() - 1, f32::INFINITY).0;

    while t < max_time {
        t += dt;
        let mut events: Vec<String> = Vec::new();
        let before = config.record_steps.then(|| crowd.positions().to_vec());
        crowd.step(dt as f32, &pose, BODY_HALF_EXTENTS_M, vel.v_mps);
        let nearest_pedestrian =
            before.map(|b| nearest_pedestrian(&pose, &b, crowd.positions(), dt));
        let here = Point2::from(pose.translation.vector);
        let heading = pose.rotation.angle();
        let proj = route.project(
            here,
            true_leg.saturating_sub(1),
            (true_leg + 1).min(route.leg_count() - 1),
        );
        true_leg = proj.leg;

        // Laser.
        if local
            .as_ref()
            .is_none_or(|(c, _)| (here - c).norm() > LOCAL_REBUILD_M)
        {
            local = Some((here, scene.near(here, local_radius)));
        }
        let near = local.as_ref().map_or(&scene, |(_, s)| s);
        let mut ranges = near.scan(&pose, &angles, sp.laser_max_m, crowd.positions());
        for r in &mut ranges {
            if rng.random::<f64>() < sp.laser_dropout {
                *r = f32::INFINITY;
            } else if r.is_finite() {
                *r = (*r + sp.laser_sigma_m * gauss(&mut rng) as f32).max(0.0);
            }
        }
        let scan = LaserScan::evenly_spaced(
            ranges,
            angles.first().copied().unwrap_or(0.0),
            step_angle,
            0.03,
            sp.laser_max_m,
        );

        // Encoders (the previous step's wheel travel, with slip) and IMU.
        let slip = |w: f64, rng: &mut StdRng| w * (1.0 + sp.wheel_slip_sigma * gauss(rng));
        let (l, r) = (slip(wheels.0, &mut rng), slip(wheels.1, &mut rng));
        odo.predict_wheels(l, r)?;
        imu_bias += sp.imu_bias_walk_rad * dt.sqrt() * gauss(&mut rng);
        let yaw = f64::from(heading) + imu_bias + sp.imu_sigma_rad * gauss(&mut rng);
        odo.update_imu_heading(beobot_loc::odometry::wrap_angle_rad(yaw))?;
        let est_heading = odo.heading_rad();
        let turned = beobot_loc::odometry::wrap_angle_rad(est_heading - last_heading);
        last_heading = est_heading;

        // Gist, once a second.
        let mut phi = None;
        if t >= next_gist {
            next_gist += sp.gist_period_s;
            let row = world.gist_row(route.leg_segment(true_leg));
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
                    .map(|j| world.gist_row(j)[k].max(1e-6))
                    .collect::<Vec<f64>>(),
            );
        }

        // Landmark queries, once a second, answered 1-3 s later.
        if t >= next_landmark {
            next_landmark += sp.landmark_period_s;
            let visible = world.landmarks.iter().any(|lm| {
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
                    f64::from(route.route_distance(&proj)) + sp.landmark_sigma_m * gauss(&mut rng);
                let wrong = rng.random::<f64>() < sp.landmark_wrong;
                if wrong {
                    let k = rng.random_range(1..=3) as f64 * 8.0;
                    d += if rng.random::<bool>() { k } else { -k };
                    events.push("wrong_landmark".into());
                }
                let lat = sp.landmark_latency_s[0]
                    + (sp.landmark_latency_s[1] - sp.landmark_latency_s[0]) * rng.random::<f64>();
                pending.push((
                    t + lat,
                    LandmarkObservation {
                        frame_time_s: t,
                        location: route.location_at_distance(d as f32),
                    },
                ));
            }
        }
        let due: Vec<LandmarkObservation> = pending
            .iter()
            .filter(|(at, _)| *at <= t)
            .map(|(_, o)| *o)
            .collect();
        pending.retain(|(at, _)| *at > t);
        if !due.is_empty() {
            last_match_t = t;
            events.push("landmark".into());
        }

        // Localization.
        let est = odo.take_longitudinal_m(f64::from(
            nav_heading_estimate(&route, &mcl, map).unwrap_or(proj.heading),
        ))?;
        let outcome = mcl.step(
            map,
            t,
            est,
            phi.as_deref(),
            &due,
            EstimateKind::ClusterMean,
            &mut rng,
        )?;
        let estimate = outcome.estimate;
        let loc_error = (estimate.point - proj.point).norm();

        // Road observation: of the road the camera faces.
        let road_proj = facing_projection(&route, &proj, here, heading);
        let corridor = edge_of(world, &route, &road_proj).and_then(|e| world.corridor(e));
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
                + f * sp.road_heading_sigma_rad * gauss(&mut rng) as f32;
            let mut lat = road_proj.lateral + f * sp.road_lateral_sigma_m * gauss(&mut rng) as f32;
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
        let road = match camera.as_mut() {
            Some(c) => {
                let o = c.observe(world, &pose, crowd.positions())?;
                if o.is_none() {
                    events.push("camera:no_road".into());
                }
                o
            }
            None => road,
        };

        // Navigation.
        let travelled = ((l + r) / 2.0) as f32;
        let measured = Velocity::new(
            (travelled as f64 / dt) as f32,
            ((r - l) / WHEEL_SEPARATION_M / dt) as f32,
        );
        let out = nav.step(&NavInput {
            time_s: t,
            pose: PoseEstimate {
                segment: estimate.location.segment,
                fraction: estimate.location.fraction,
                heading_rad: est_heading as f32,
            },
            road,
            scan: &scan,
            odometry: Odometry {
                velocity: Velocity::new(
                    measured.v_mps.clamp(-10.0, 10.0),
                    measured.w_radps.clamp(-10.0, 10.0),
                ),
                travelled_m: travelled,
                turned_rad: turned as f32,
            },
            since_match_s: Some(t - last_match_t),
        })?;

        // Motor model and motion, in two checked sub-steps.
        let target = motor_to_velocity(out.motor, &config.navigator.caps);
        let dwa = &config.navigator.plan.dwa;
        let dv = dwa.accel_mps2 * dt as f32;
        let dw = dwa.yaw_accel_radps2 * dt as f32;
        vel = Velocity::new(
            vel.v_mps + (target.v_mps - vel.v_mps).clamp(-dv, dv),
            vel.w_radps + (target.w_radps - vel.w_radps).clamp(-dw, dw),
        );
        let (moved, contact) = move_body(&scene, &pose, vel, dt as f32, crowd.positions());
        let b = WHEEL_SEPARATION_M;
        let step_m = (Point2::from(moved.translation.vector) - here).norm();
        wheels = if contact.is_some() {
            (0.0, 0.0)
        } else {
            let (v, w) = (f64::from(vel.v_mps), f64::from(vel.w_radps));
            ((v - w * b / 2.0) * dt, (v + w * b / 2.0) * dt)
        };
        distance += f64::from(step_m);
        pose = moved;
        if let Some(c) = contact {
            if !in_contact {
                collisions += 1;
                events.push(format!("collision:{c:?}").to_lowercase());
            }
            in_contact = true;
            vel = Velocity::default();
        } else {
            in_contact = false;
        }
        let now = Point2::from(pose.translation.vector);
        if (now - anchor.1).norm() >= 0.5 {
            anchor = (t, now);
        }
        let stuck = t - anchor.0 >= STUCK_S;
        if (contact.is_some() || stuck) && !nav.arrived() {
            interventions += 1;
            events.push(
                if stuck {
                    "intervention:stuck"
                } else {
                    "intervention:collision"
                }
                .into(),
            );
            let p = route.project(now, true_leg, true_leg);
            let ahead = if stuck { 1.0 } else { 0.0 };
            // The first free spot on the center line from there, half a meter at a time
            // (into the next leg past a leg's end).
            let d0 = route.route_distance(&p) + ahead;
            let (mut reset_leg, mut c, mut h) = route.at_distance(d0);
            for k in 0..20 {
                let (l, q, hq) = route.at_distance(d0 + 0.5 * k as f32);
                let candidate = Isometry2::new(q.coords, hq);
                if scene
                    .footprint_contact(&candidate, BODY_HALF_EXTENTS_M, crowd.positions())
                    .is_none()
                {
                    (reset_leg, c, h) = (l, q, hq);
                    break;
                }
            }
            pose = Isometry2::new(c.coords, h);
            vel = Velocity::default();
            wheels = (0.0, 0.0);
            nav.restart_at(reset_leg)?;
            #[cfg(feature = "camera")]
            if let Some(c) = camera.as_mut() {
                c.reset();
            }
            anchor = (t, c);
            in_contact = false;
        }

        let lateral = proj.lateral.abs();
        loc_errors.push(f64::from(loc_error));
        if !matches!(out.mode, NavMode::Turning { .. }) {
            laterals.push(f64::from(lateral));
        }
        trajectory.push([here.x, here.y, loc_error]);
        if nav.arrived() {
            reached = (now - goal).norm() <= 2.0;
            events.push("arrived".into());
        }
        if config.record_steps {
            steps.push(StepRecord {
                t,
                pose: [now.x, now.y, pose.rotation.angle()],
                estimate: [estimate.point.x, estimate.point.y],
                loc_error_m: loc_error,
                lateral_m: lateral,
                command: [out.velocity.v_mps, out.velocity.w_radps],
                motor: motor_pair(out.motor),
                velocity: [vel.v_mps, vel.w_radps],
                nearest_pedestrian: nearest_pedestrian.flatten(),
                mode: format!("{:?}", out.mode),
                events,
            });
        }
        if nav.arrived() {
            break;
        }
    }
    loc_errors.sort_by(f64::total_cmp);
    laterals.sort_by(f64::total_cmp);
    Ok(Episode {
        summary: EpisodeSummary {
            world: world.name.clone(),
            route: config.route.clone(),
            seed: config.seed,
            crowd: config.crowd.clone(),
            reached,
            collisions,
            interventions,
            distance_m: distance,
            loc_error_median_m: percentile(&loc_errors, 0.5),
            loc_error_p95_m: percentile(&loc_errors, 0.95),
            lateral_median_m: percentile(&laterals, 0.5),
            sim_s: t,
            wall_s: started.elapsed().as_secs_f64(),
        },
        steps,
        trajectory,
    })
}

/// Moves the body from `pose` at `velocity` for `dt_s` in two sub-steps, each checked for a
/// footprint contact and for the center crossing a wall; the body stops before the first
/// sub-step that would touch something, and the contact is returned. The simulated robot
/// therefore never passes through a wall.
#[must_use]
pub fn move_body(
    scene: &Scene,
    pose: &Isometry2<f32>,
    velocity: Velocity,
    dt_s: f32,
    pedestrians: &[Point2<f32>],
) -> (Isometry2<f32>, Option<Contact>) {
    let mut moved = *pose;
    for _ in 0..2 {
        let next = moved * arc_pose(velocity, dt_s / 2.0);
        let a = Point2::from(moved.translation.vector);
        let b = Point2::from(next.translation.vector);
        let contact = scene.footprint_contact(&next, BODY_HALF_EXTENTS_M, pedestrians);
        if contact.is_some() || scene.crosses_wall(a, b) {
            return (moved, contact.or(Some(Contact::Wall)));
        }
        moved = next;
    }
    (moved, None)
}

/// The nearest pedestrian in the robot frame, `[x, y, vx, vy]`, from the crowd's positions
/// before and after a step.
fn nearest_pedestrian(
    pose: &Isometry2<f32>,
    before: &[Point2<f32>],
    after: &[Point2<f32>],
    dt: f64,
) -> Option<[f32; 4]> {
    let inv = pose.inverse();
    let (b, a) = before.iter().zip(after).min_by(|(p, _), (q, _)| {
        (inv * **p)
            .coords
            .norm()
            .total_cmp(&(inv * **q).coords.norm())
    })?;
    let local = inv * *b;
    let v = inv.rotation * ((a - b) / dt as f32);
    Some([local.x, local.y, v.x, v.y])
}

fn motor_pair(m: MotorCommand) -> [f32; 2] {
    [m.translation, m.rotation]
}

/// The road the camera sees at an intersection: of the nearest leg and the next, the one
/// whose direction is nearest the robot's heading among those within 2 m of the nearest
/// (after turning at a corner the robot faces the next road while it is still nearer the
/// last one).
fn facing_projection(
    route: &RoutePath,
    nearest: &Projection,
    here: Point2<f32>,
    heading: f32,
) -> Projection {
    let d0 = (here - nearest.point).norm();
    let mut best = *nearest;
    let mut best_turn = wrap(nearest.heading - heading).abs();
    for leg in nearest.leg..=(nearest.leg + 1).min(route.leg_count() - 1) {
        let p = route.project(here, leg, leg);
        let turn = wrap(p.heading - heading).abs();
        if (here - p.point).norm() <= d0 + 2.0 && turn < best_turn {
            (best, best_turn) = (p, turn);
        }
    }
    best
}

/// The map edge under a projection.
fn edge_of(world: &World, route: &RoutePath, p: &Projection) -> Option<usize> {
    let seg = route.leg_segment(p.leg);
    world.map.segments().get(seg)?.get(p.piece).copied()
}

/// The road direction at the localizer's current estimate (for the longitudinal motion).
fn nav_heading_estimate(
    _route: &RoutePath,
    mcl: &MonteCarloLocalizer,
    map: &beobot_map::topological::TopologicalMap,
) -> Option<f32> {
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
