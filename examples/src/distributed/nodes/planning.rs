//! The localizer and navigator nodes: the robot's pose on the topological map, and the local
//! grid and planner that turn scans into velocity commands.

use std::time::{Duration, Instant};

use serde_json::json;

use super::super::bus::{Bus, BusArgs, Mode};
use super::super::landmarks::{DbArgs, SyntheticDb};
use super::super::msg::{self, Gist, Header, LaserScan, Road, Time, Twist, WheelOdometry};
use super::super::node_params::{LocalizerParams, NavigatorParams};
use super::{MULTI_INPUT_POLL, age_ms, print};
use crate::common::{CliError, JsonLines};

/// What steps the `navigator` node.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Trigger {
    /// Every scan and every pose update (a localizer publishing at its own rate).
    ScanAndPose,
    /// Every scan only, with the newest pose (a sim publishing both each step).
    Scan,
}

/// `navigator`: the chapter-5 navigator (dissertation 5.2.2 / 5.3.2: local grid, A*, elastic
/// band and DWA with the eq. 5.7 lateral lock, turns at intersections, arrival, dead-end and
/// people behaviors) on the route `legs` of `map`, stepped as `trigger` says with the latest
/// pose (`pose`), road observation (`road`) and the wheel travel since the previous step
/// (`odometry`); publishes `cmd_vel`, the grid and the band. It waits for the first pose and
/// the first scan.
pub(crate) fn navigator(
    bus: &BusArgs,
    map: &beobot_map::topological::TopologicalMap,
    legs: &[usize],
    params: &NavigatorParams,
    count: Option<u64>,
    trigger: Trigger,
) -> Result<(), CliError> {
    use beobot_nav::dwa::Velocity;
    use beobot_nav::navigator::{NavInput, Navigator, Odometry, PoseEstimate, RoadObservation};
    use beobot_nav::robot::WHEEL_SEPARATION_M;
    let at = |e: beobot_nav::NavError| CliError::plain(format!("navigator: {e}"));
    let mut nav = Navigator::new(map, legs, params.clone()).map_err(at)?;
    let b = Bus::open(bus, Mode::Client)?;
    let scans = b.subscriber::<LaserScan>()?;
    let roads = b.subscriber::<Road>()?;
    let poses = b.subscriber::<msg::LocPose>()?;
    let odom = b.subscriber::<WheelOdometry>()?;
    let cmd_out = b.publisher::<Twist>()?;
    let grid_out = b.publisher::<msg::OccupancyGrid>()?;
    let path_out = b.publisher::<msg::Path>()?;
    let mut out = JsonLines::open(None)?;
    let mut last_scan: Option<beobot_map::grid::LaserScan> = None;
    let mut pose: Option<PoseEstimate> = None;
    let mut road: Option<RoadObservation> = None;
    // The IMU yaw of the last odometry message, and the travel since the previous step.
    let mut last_yaw: Option<f64> = None;
    let (mut travelled, mut turned) = (0.0f64, 0.0f64);
    let mut velocity = Velocity::default();
    let mut last_time: Option<f64> = None;
    let mut done = 0u64;
    while count.is_none_or(|c| done < c) {
        // Each message holds the wheel travel since the one before, so every one counts.
        while let Some(Ok(o)) = odom.recv_timeout(Duration::ZERO) {
            travelled += 0.5 * (o.left_m + o.right_m);
            turned += match (last_yaw, o.imu_yaw_rad) {
                (Some(a), Some(b)) => beobot_loc::odometry::wrap_angle_rad(b - a),
                _ => (o.right_m - o.left_m) / f64::from(WHEEL_SEPARATION_M),
            };
            last_yaw = o.imu_yaw_rad;
        }
        if let Some(Ok(r)) = roads.latest()
            && let (Some(h), Some(l)) = (r.heading_rad, r.lateral_m)
        {
            road = Some(RoadObservation {
                heading_rad: h as f32,
                lateral_m: l as f32,
            });
        }
        // Step on every scan (after adding it) and, with `Trigger::ScanAndPose`, on every pose
        // update with the last scan; the outputs carry the stamp of what triggered them.
        let start = Instant::now();
        let newest_pose = poses.latest();
        if let Some(Ok(p)) = &newest_pose {
            pose = Some(PoseEstimate {
                segment: p.segment as usize,
                fraction: p.fraction.clamp(0.0, 1.0),
                heading_rad: p.pose.theta as f32,
            });
        }
        let (stamp, cause) = if let Some(Ok(p)) = newest_pose
            && trigger == Trigger::ScanAndPose
        {
            (p.header.stamp, "pose")
        } else if let Some(Ok(scan)) = scans.recv_timeout(MULTI_INPUT_POLL) {
            last_scan = Some(scan.to_grid_scan());
            (scan.header.stamp, "scan")
        } else {
            continue;
        };
        let (Some(scan), Some(pose)) = (last_scan.as_ref(), pose) else {
            continue;
        };
        // The navigator needs increasing times; stamps from two sources may interleave.
        let t = stamp.secs();
        let time_s = last_time.map_or(t, |l| t.max(l));
        last_time = Some(time_s);
        let step = nav
            .step(&NavInput {
                time_s,
                pose,
                road: road.take(),
                scan,
                odometry: Odometry {
                    velocity,
                    travelled_m: travelled as f32,
                    turned_rad: turned as f32,
                },
                since_match_s: None,
            })
            .map_err(at)?;
        (travelled, turned) = (0.0, 0.0);
        velocity = step.velocity;
        let (v, w) = (velocity.v_mps, velocity.w_radps);
        let header = Header {
            stamp,
            frame_id: "base_link".into(),
        };
        cmd_out.put(&Twist::planar(velocity))?;
        let ros = beobot_map::ros::RosOccupancyGrid::from_grid(nav.grid().discrete())
            .map_err(CliError::plain)?;
        grid_out.put(&msg::OccupancyGrid {
            header: header.clone(),
            info: ros.info,
            data: ros.data,
        })?;
        // The A* path, robot frame.
        path_out.put(&msg::Path {
            header: header.clone(),
            poses: nav
                .path_cells()
                .iter()
                .map(|&(c, r)| nav.grid().cell_center(c as i32, r as i32))
                .map(|p| msg::PoseStamped {
                    header: header.clone(),
                    pose: beobot_map::ros::RosPose {
                        position: beobot_map::ros::RosPoint {
                            x: f64::from(p.x),
                            y: f64::from(p.y),
                            z: 0.0,
                        },
                        orientation: Default::default(),
                    },
                })
                .collect(),
        })?;
        done += 1;
        print(
            &mut out,
            json!({"node": "navigator", "plan": done, "trigger": cause, "v_mps": v, "w_radps": w,
                   "mode": step.mode, "leg": step.leg, "arrived": nav.arrived(),
                   "compute_ms": start.elapsed().as_secs_f64() * 1e3,
                   "latency_ms": age_ms(stamp)}),
        )?;
    }
    b.close();
    Ok(())
}

/// The map of `map` (JSON; the synthetic database's 400 m loop without one) and the route
/// `legs` on it (`0,1,2`; every segment in order without it).
pub(crate) fn route_of(
    map: Option<&std::path::Path>,
    legs: Option<&str>,
) -> Result<(beobot_map::topological::TopologicalMap, Vec<usize>), CliError> {
    let map = topological_map(map)?;
    let legs = match legs {
        Some(s) => parse_legs(s)?,
        None => (0..map.segment_count()).collect(),
    };
    Ok((map, legs))
}

/// Segment indices `0,1,2`.
fn parse_legs(s: &str) -> Result<Vec<usize>, CliError> {
    s.split(',')
        .map(|x| x.trim().parse::<usize>())
        .collect::<Result<_, _>>()
        .map_err(|_| CliError::plain(format!("--legs {s:?}: segment numbers like 0,1,2")))
}

/// The topological map of `path` (JSON), or without one the 400 m loop of the synthetic
/// landmark database.
fn topological_map(
    path: Option<&std::path::Path>,
) -> Result<beobot_map::topological::TopologicalMap, CliError> {
    use beobot_map::topological::TopologicalMap;
    match path {
        Some(p) => TopologicalMap::from_json_str(&crate::input::read_text(p)?)
            .map_err(|e| CliError::at(p, e)),
        None => Ok(SyntheticDb::new(&DbArgs {
            entries: 1,
            seed: 0,
            dims: 1,
            match_distance: 0.0,
            work_us: 0,
        })?
        .map),
    }
}

/// The landmark-database workers a `localizer` node queries: the synthetic database the
/// `landmarks` workers were started with (`--entries`, `--seed`, `--dims` there).
#[derive(Debug, Clone, clap::Args)]
pub(crate) struct LandmarkWorkers {
    /// Query the `landmarks` workers of this many shards with the regions of each
    /// `landmarks` message (dissertation 2.5.2.1); needs the synthetic database's map (no
    /// `--map`).
    #[arg(long = "landmark-shards")]
    pub(crate) landmark_shards: Option<usize>,
    /// The workers' `--entries`.
    #[arg(long = "db-entries", default_value_t = 100_000)]
    pub(crate) db_entries: usize,
    /// The workers' `--seed`.
    #[arg(long = "db-seed", default_value_t = 1)]
    pub(crate) db_seed: u64,
    /// The workers' `--dims`.
    #[arg(long = "db-dims", default_value_t = 16)]
    pub(crate) db_dims: usize,
    /// How long to wait for a shard's answer before asking again (then reporting the shard
    /// missing for this frame).
    #[arg(long = "landmark-timeout-ms", default_value_t = 2000)]
    pub(crate) landmark_timeout_ms: u64,
    /// Queue positions per round of queries.
    #[arg(long = "landmark-block", default_value_t = 4096)]
    pub(crate) landmark_block: usize,
}

/// `localizer`: the Kalman fusion of wheel odometry and IMU yaw and Monte-Carlo localization
/// on the topological map (dissertation 5.2.1), publishing the pose at each odometry message.
/// `map` is a topological-map JSON file; without one, the 400 m loop of the synthetic
/// landmark database. With `workers.landmark_shards`, each `landmarks` message's regions
/// are searched for in the database over the workers, in the priority order of the estimate
/// (dissertation 2.5.2.3; uniform gist likelihoods, no segment classifier is loaded), and
/// the matches update the particles as late observations of the frame (eq. 5.4); a search a
/// shard did not answer is reported and leaves the particles alone.
pub(crate) fn localizer(
    bus: &BusArgs,
    map: Option<&std::path::Path>,
    start: (usize, f64),
    params: &LocalizerParams,
    count: Option<u64>,
    workers: &LandmarkWorkers,
) -> Result<(), CliError> {
    use beobot_loc::mcl::{EstimateKind, MonteCarloLocalizer};
    use beobot_loc::odometry::OdometryKalman;
    use beobot_map::topological::Location;
    use rand::SeedableRng;
    let database = match workers.landmark_shards {
        None => None,
        Some(_) if map.is_some() => {
            return Err(CliError::plain(
                "localizer: --landmark-shards searches the synthetic database, on its own map: \
                 leave out --map",
            ));
        }
        Some(0) => return Err(CliError::plain("--landmark-shards 0: at least one shard")),
        Some(_) => Some(
            SyntheticDb::new(&DbArgs {
                entries: workers.db_entries,
                seed: workers.db_seed,
                dims: workers.db_dims,
                match_distance: 0.0,
                work_us: 0,
            })?
            .meta()?,
        ),
    };
    let map = topological_map(map)?;
    let at = |e: beobot_loc::LocError| CliError::plain(format!("localizer: {e}"));
    let mut mcl = MonteCarloLocalizer::new_at(&map, Location::new(start.0, start.1), params.mcl)
        .map_err(at)?;
    let mut kf = OdometryKalman::new(0.0, params.odometry);
    let mut rng = rand::rngs::StdRng::seed_from_u64(7);
    let b = Bus::open(bus, Mode::Client)?;
    let odom = b.subscriber::<WheelOdometry>()?;
    let gists = b.subscriber::<Gist>()?;
    let regions = b.subscriber::<msg::Landmarks>()?;
    let pose_out = b.publisher::<msg::LocPose>()?;
    let mut out = JsonLines::open(None)?;
    let t0 = Instant::now();
    let mut done = 0u64;
    let mut searches = 0u64;
    let mut matched = 0u32;
    while count.is_none_or(|c| done < c) {
        if let Some(meta) = &database {
            while let Some(Ok(l)) = regions.recv_timeout(Duration::ZERO) {
                if l.features.is_empty() {
                    continue;
                }
                let ds = super::super::landmarks::DistributedSearch {
                    bus: &b,
                    shards: workers.landmark_shards.unwrap_or(1),
                    timeout: Duration::from_millis(workers.landmark_timeout_ms.max(1)),
                    block: workers.landmark_block.max(1),
                };
                let e = mcl.estimate(&map, EstimateKind::ClusterMean).map_err(at)?;
                let phi = vec![1.0; map.segment_count()];
                let queue = beobot_loc::landmark_search::prioritize(&map, meta, &phi, e.location)
                    .map_err(at)?;
                // The frame's time on the particle filter's clock.
                let frame_s = t0.elapsed().as_secs_f64() - age_ms(l.header.stamp) / 1e3;
                let start = Instant::now();
                let line = match ds.search(meta, &queue, &l.features, &params.search, searches) {
                    Ok(r) => {
                        let obs = r.observations(frame_s);
                        match mcl.update_landmarks(&map, &obs) {
                            Ok(()) | Err(beobot_loc::LocError::ZeroLikelihood) => {}
                            // Older than the filter's odometry history: nothing to place.
                            Err(beobot_loc::LocError::ObservationTooOld { .. }) => {}
                            Err(e) => return Err(at(e)),
                        }
                        matched = obs.len() as u32;
                        json!({"node": "localizer", "landmark_search": searches,
                               "regions": l.features.len(), "matches": obs.len(),
                               "processed": r.processed, "queue_len": r.queue_len,
                               "millis": start.elapsed().as_secs_f64() * 1e3})
                    }
                    Err(err) => json!({"node": "localizer", "landmark_search": searches,
                                       "regions": l.features.len(), "error": err.to_string(),
                                       "millis": start.elapsed().as_secs_f64() * 1e3}),
                };
                print(&mut out, line)?;
                searches += 1;
            }
        }
        // A gist observation re-publishes the estimate under the camera frame's stamp, so the
        // navigator replans on it and the chain from the camera can be timed. (Its gist
        // likelihood needs a segment classifier trained for the map; none is loaded here.)
        while let Some(Ok(g)) = gists.latest() {
            let e = mcl.estimate(&map, EstimateKind::ClusterMean).map_err(at)?;
            pose_out.put(&loc_pose(g.header.stamp, &e, kf.heading_rad(), 0))?;
            print(
                &mut out,
                json!({"node": "localizer", "gist": true, "latency_ms": age_ms(g.header.stamp)}),
            )?;
        }
        let Some(Ok(o)) = odom.recv_timeout(MULTI_INPUT_POLL) else {
            continue;
        };
        kf.predict_wheels(o.left_m, o.right_m).map_err(at)?;
        if let Some(yaw) = o.imu_yaw_rad {
            kf.update_imu_heading(yaw).map_err(at)?;
        }
        // Along the segment the robot drives, all travel is progress (no road heading here).
        let u = kf.take_longitudinal_m(kf.heading_rad()).map_err(at)?;
        mcl.predict(&map, t0.elapsed().as_secs_f64(), u, &mut rng)
            .map_err(at)?;
        let e = mcl.estimate(&map, EstimateKind::ClusterMean).map_err(at)?;
        pose_out.put(&loc_pose(o.header.stamp, &e, kf.heading_rad(), matched))?;
        matched = 0;
        done += 1;
        print(
            &mut out,
            json!({"node": "localizer", "odometry": done, "segment": e.location.segment,
                   "fraction": e.location.fraction, "x": e.point.x, "y": e.point.y,
                   "latency_ms": age_ms(o.header.stamp)}),
        )?;
    }
    b.close();
    Ok(())
}

/// The pose message of an estimate, under the stamp of the input that produced it.
pub(super) fn loc_pose(
    stamp: Time,
    e: &beobot_loc::mcl::Estimate,
    heading_rad: f64,
    landmark_matches: u32,
) -> msg::LocPose {
    msg::LocPose {
        header: Header {
            stamp,
            frame_id: "map".into(),
        },
        segment: e.location.segment as u32,
        fraction: e.location.fraction,
        pose: msg::Pose2D {
            x: f64::from(e.point.x),
            y: f64::from(e.point.y),
            theta: heading_rad,
        },
        landmark_matches,
    }
}
