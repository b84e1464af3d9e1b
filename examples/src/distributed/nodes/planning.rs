//! The localizer and navigator nodes: the robot's pose on the topological map, and the local
//! grid and planner that turn scans into velocity commands.

use std::time::Instant;

use serde_json::json;

use super::super::bus::{Bus, BusArgs, Mode};
use super::super::landmarks::{DbArgs, SyntheticDb};
use super::super::msg::{self, Gist, Header, LaserScan, Road, Time, Twist, Vector3, WheelOdometry};
use super::super::node_params::{LocalizerParams, NavigatorParams};
use super::{MULTI_INPUT_POLL, age_ms, print};
use crate::common::{CliError, JsonLines};

/// `navigator`: the local grid and the per-frame local planner of 5.2.2.2–5.2.2.3 on each
/// scan, steering along the latest road heading; publishes `cmd_vel` and the grid.
pub(crate) fn navigator(
    bus: &BusArgs,
    node_params: &NavigatorParams,
    count: Option<u64>,
) -> Result<(), CliError> {
    use beobot_map::local_grid::LocalGrid;
    use beobot_nav::dwa::Velocity;
    use beobot_nav::local_planning::{LocalCommand, LocalPlanInput, plan_local};
    let mut grid = LocalGrid::new(&node_params.grid).map_err(CliError::plain)?;
    let params = &node_params.plan;
    let b = Bus::open(bus, Mode::Client)?;
    let scans = b.subscriber::<LaserScan>()?;
    let roads = b.subscriber::<Road>()?;
    let poses = b.subscriber::<msg::LocPose>()?;
    let mut last_scan: Option<beobot_map::grid::LaserScan> = None;
    let cmd_out = b.publisher::<Twist>()?;
    let grid_out = b.publisher::<msg::OccupancyGrid>()?;
    let path_out = b.publisher::<msg::Path>()?;
    let mut out = JsonLines::open(None)?;
    let mut search = beobot_nav::astar::AstarSearch::new();
    let mut previous: Vec<(usize, usize)> = Vec::new();
    let mut velocity = Velocity::default();
    let mut road_heading = 0.0f32;
    let mut done = 0u64;
    while count.is_none_or(|c| done < c) {
        if let Some(Ok(Road {
            heading_rad: Some(h),
            ..
        })) = roads.latest()
        {
            road_heading = h as f32;
        }
        // Plan on every scan (after adding it to the grid) and on every pose update with
        // the last scan; the outputs carry the stamp of what triggered them.
        let start = Instant::now();
        let (stamp, trigger) = if let (Some(Ok(p)), true) = (poses.latest(), last_scan.is_some()) {
            (p.header.stamp, "pose")
        } else if let Some(Ok(scan)) = scans.recv_timeout(MULTI_INPUT_POLL) {
            let s = scan.to_grid_scan();
            grid.update_from_scan(&s, &nalgebra::Isometry2::identity())
                .map_err(CliError::plain)?;
            let stamp = scan.header.stamp;
            last_scan = Some(s);
            (stamp, "scan")
        } else {
            continue;
        };
        let Some(s) = last_scan.as_ref() else {
            continue;
        };
        let obstacles = s.points();
        let goal = grid.border_goal(road_heading);
        let plan = plan_local(
            &LocalPlanInput {
                grid: &grid,
                obstacles: &obstacles,
                goal,
                previous_path: &previous,
                velocity,
                // Steering along the road heading only: this node has no lateral lock.
                heading_offset_rad: 0.0,
            },
            params,
            &mut search,
        )
        .map_err(CliError::plain)?;
        previous = plan.path_cells.clone();
        let (v, w) = match &plan.command {
            LocalCommand::Dwa(c) => (c.velocity.v_mps, c.velocity.w_radps),
            LocalCommand::Fallback(beobot_nav::fallback::Fallback::Straight { .. }) => (0.3, 0.0),
            LocalCommand::Fallback(beobot_nav::fallback::Fallback::Spin) => (0.0, 0.5),
        };
        velocity = Velocity {
            v_mps: v,
            w_radps: w,
        };
        let header = Header {
            stamp,
            frame_id: "base_link".into(),
        };
        cmd_out.put(&Twist {
            linear: Vector3 {
                x: f64::from(v),
                ..Default::default()
            },
            angular: Vector3 {
                z: f64::from(w),
                ..Default::default()
            },
        })?;
        let ros = beobot_map::ros::RosOccupancyGrid::from_grid(grid.discrete())
            .map_err(CliError::plain)?;
        grid_out.put(&msg::OccupancyGrid {
            header: header.clone(),
            info: ros.info,
            data: ros.data,
        })?;
        // The elastic-band path, robot frame.
        path_out.put(&msg::Path {
            header: header.clone(),
            poses: plan
                .band_m
                .iter()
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
            json!({"node": "navigator", "plan": done, "trigger": trigger, "v_mps": v, "w_radps": w,
                   "compute_ms": start.elapsed().as_secs_f64() * 1e3,
                   "latency_ms": age_ms(stamp)}),
        )?;
    }
    b.close();
    Ok(())
}

/// `localizer`: the Kalman fusion of wheel odometry and IMU yaw and Monte-Carlo localization
/// on the topological map (dissertation 5.2.1), publishing the pose at each odometry message.
/// `map` is a topological-map JSON file; without one, the 400 m loop of the synthetic
/// landmark database.
pub(crate) fn localizer(
    bus: &BusArgs,
    map: Option<&std::path::Path>,
    start: (usize, f64),
    params: &LocalizerParams,
    count: Option<u64>,
) -> Result<(), CliError> {
    use beobot_loc::mcl::{EstimateKind, MonteCarloLocalizer};
    use beobot_loc::odometry::OdometryKalman;
    use beobot_map::topological::{Location, TopologicalMap};
    use rand::SeedableRng;
    let map = match map {
        Some(p) => TopologicalMap::from_json_str(&crate::input::read_text(p)?)
            .map_err(|e| CliError::at(p, e))?,
        None => {
            SyntheticDb::new(&DbArgs {
                entries: 1,
                seed: 0,
                dims: 1,
                match_distance: 0.0,
                work_us: 0,
            })?
            .map
        }
    };
    let at = |e: beobot_loc::LocError| CliError::plain(format!("localizer: {e}"));
    let mut mcl = MonteCarloLocalizer::new_at(&map, Location::new(start.0, start.1), params.mcl)
        .map_err(at)?;
    let mut kf = OdometryKalman::new(0.0, params.odometry);
    let mut rng = rand::rngs::StdRng::seed_from_u64(7);
    let b = Bus::open(bus, Mode::Client)?;
    let odom = b.subscriber::<WheelOdometry>()?;
    let gists = b.subscriber::<Gist>()?;
    let pose_out = b.publisher::<msg::LocPose>()?;
    let mut out = JsonLines::open(None)?;
    let t0 = Instant::now();
    let mut done = 0u64;
    while count.is_none_or(|c| done < c) {
        // A gist observation re-publishes the estimate under the camera frame's stamp, so the
        // navigator replans on it and the chain from the camera can be timed. (Its gist
        // likelihood needs a segment classifier trained for the map; none is loaded here.)
        while let Some(Ok(g)) = gists.latest() {
            let e = mcl.estimate(&map, EstimateKind::ClusterMean).map_err(at)?;
            pose_out.put(&loc_pose(g.header.stamp, &e, kf.heading_rad()))?;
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
        pose_out.put(&loc_pose(o.header.stamp, &e, kf.heading_rad()))?;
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
fn loc_pose(stamp: Time, e: &beobot_loc::mcl::Estimate, heading_rad: f64) -> msg::LocPose {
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
        landmark_matches: 0,
    }
}
