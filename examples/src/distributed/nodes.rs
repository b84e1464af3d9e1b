//! One function per node role. Each joins the bus, subscribes to its inputs, publishes its
//! outputs and prints one JSON line per output on stdout (with the latency since the input's
//! header stamp), until `--count` outputs were produced or, without `--count`, until killed.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use serde_json::json;

use super::bus::{Bus, BusArgs, Mode};
use super::landmarks::{DbArgs, DistributedSearch, SyntheticDb, run_worker, served_shards};
use super::msg::{
    self, Gist, Header, Image, Landmarks, LaserScan, Road, Time, Twist, Vector3, WheelOdometry,
};
use crate::common::{CliError, JsonLines};
use crate::input::{IMAGE_EXTENSIONS, SHRINKING_MAX_PIXELS, collect_inputs, load_image};
use beobot_vision::imageops::fit_rgb;

/// How long a node waits for an input before looking again (and noticing `--count`).
const POLL: Duration = Duration::from_millis(50);

fn age_ms(stamp: Time) -> f64 {
    (Time::now().secs() - stamp.secs()) * 1000.0
}

fn print(out: &mut JsonLines, v: serde_json::Value) -> Result<(), CliError> {
    out.write(&v)?;
    out.flush()
}

/// `router`: routes between the nodes that connect to it.
pub(crate) fn router(bus: &BusArgs, seconds: Option<f64>) -> Result<(), CliError> {
    let mut args = bus.clone();
    if args.listen.is_empty() {
        args.listen.push("tcp/127.0.0.1:7447".into());
    }
    let b = Bus::open(&args, Mode::Router)?;
    eprintln!("router: listening on {:?}", args.listen);
    sleep_or_forever(seconds);
    b.close();
    Ok(())
}

fn sleep_or_forever(seconds: Option<f64>) {
    match seconds {
        Some(s) if s.is_finite() && s >= 0.0 => std::thread::sleep(Duration::from_secs_f64(s)),
        _ => loop {
            std::thread::sleep(Duration::from_secs(3600));
        },
    }
}

/// `camera`: replays image files as frames at `rate` Hz.
pub(crate) fn camera(
    bus: &BusArgs,
    frames: &[PathBuf],
    rate: f64,
    repeat: bool,
    count: Option<u64>,
) -> Result<(), CliError> {
    if !(rate.is_finite() && rate > 0.0 && rate <= 1000.0) {
        return Err(CliError::plain("--rate: a frame rate in (0, 1000] Hz"));
    }
    let (files, errors) = collect_inputs(frames, IMAGE_EXTENSIONS);
    if let Some(e) = errors.into_iter().next() {
        return Err(e);
    }
    if files.is_empty() {
        return Err(CliError::plain("camera: no image files in the given paths"));
    }
    // Frames are decoded once, before publishing starts, so the rate holds.
    let images = files
        .iter()
        .map(|f| load_image(f, SHRINKING_MAX_PIXELS).map(|i| i.to_rgb8()))
        .collect::<Result<Vec<_>, _>>()?;
    let b = Bus::open(bus, Mode::Client)?;
    let publisher = b.publisher::<Image>()?;
    let mut out = JsonLines::open(None)?;
    let period = Duration::from_secs_f64(1.0 / rate);
    let mut next = Instant::now();
    let mut sent = 0u64;
    'outer: loop {
        for (file, img) in files.iter().zip(&images) {
            if count.is_some_and(|c| sent >= c) {
                break 'outer;
            }
            std::thread::sleep(next.saturating_duration_since(Instant::now()));
            next += period;
            let frame = Image::from_rgb(Header::now("camera"), img);
            publisher.put(&frame)?;
            sent += 1;
            print(
                &mut out,
                json!({"node": "camera", "frame": sent, "image": file.display().to_string()}),
            )?;
        }
        if !repeat {
            break;
        }
    }
    // Let the last frame leave before the session closes.
    std::thread::sleep(Duration::from_millis(100));
    b.close();
    Ok(())
}

/// `frontend`: saliency, gist and salient regions of each frame (dissertation 5.2.1).
pub(crate) fn frontend(bus: &BusArgs, count: Option<u64>) -> Result<(), CliError> {
    let b = Bus::open(bus, Mode::Client)?;
    let frames = b.subscriber::<Image>()?;
    let gist_out = b.publisher::<Gist>()?;
    let lm_out = b.publisher::<Landmarks>()?;
    let mut out = JsonLines::open(None)?;
    let params = beobot_vision::frontend::FrontEndParams::default();
    let mut done = 0u64;
    while count.is_none_or(|c| done < c) {
        let Some(frame) = frames.recv_timeout(POLL) else {
            continue;
        };
        let frame = match frame {
            Ok(f) => f,
            Err(e) => {
                eprintln!("frontend: refused a frame: {e}");
                continue;
            }
        };
        let Some(rgb) = frame.to_rgb() else {
            eprintln!("frontend: refused a frame that is not consistent rgb8");
            continue;
        };
        let start = Instant::now();
        let small = fit_rgb(&rgb, 160, 120).map_err(CliError::plain)?;
        let fe = beobot_vision::frontend::front_end(&small, &params).map_err(CliError::plain)?;
        // Outputs keep the frame's stamp, so latency is measured from the camera.
        let header = Header {
            stamp: frame.header.stamp,
            frame_id: "camera".into(),
        };
        gist_out.put(&Gist {
            header: header.clone(),
            values: fe.gist.clone(),
        })?;
        lm_out.put(&Landmarks {
            header,
            boxes: fe.regions.iter().map(|r| r.bbox).collect(),
            features: fe.features,
        })?;
        done += 1;
        print(
            &mut out,
            json!({"node": "frontend", "frame": done, "regions": fe.regions.len(),
                   "compute_ms": start.elapsed().as_secs_f64() * 1e3,
                   "latency_ms": age_ms(frame.header.stamp)}),
        )?;
    }
    b.close();
    Ok(())
}

/// `road`: the Hough road recognizer with its line tracker (5.2.2.1) on each frame.
pub(crate) fn road(bus: &BusArgs, count: Option<u64>) -> Result<(), CliError> {
    let b = Bus::open(bus, Mode::Client)?;
    let frames = b.subscriber::<Image>()?;
    let road_out = b.publisher::<Road>()?;
    let mut out = JsonLines::open(None)?;
    let mut estimator = super::road_estimator::RoadNode::default();
    let mut done = 0u64;
    while count.is_none_or(|c| done < c) {
        let Some(Ok(frame)) = frames.recv_timeout(POLL) else {
            continue;
        };
        let Some(rgb) = frame.to_rgb() else {
            continue;
        };
        let start = Instant::now();
        let r = estimator.frame(&rgb)?;
        road_out.put(&Road {
            header: Header {
                stamp: frame.header.stamp,
                frame_id: "camera".into(),
            },
            ..r.clone()
        })?;
        done += 1;
        print(
            &mut out,
            json!({"node": "road", "frame": done, "heading_rad": r.heading_rad,
                   "compute_ms": start.elapsed().as_secs_f64() * 1e3,
                   "latency_ms": age_ms(frame.header.stamp)}),
        )?;
    }
    b.close();
    Ok(())
}

/// `landmarks`: a worker serving shards of the landmark database.
pub(crate) fn landmarks(
    bus: &BusArgs,
    db: &DbArgs,
    shards: usize,
    serve: &str,
    name: &str,
) -> Result<(), CliError> {
    let served = served_shards(serve, shards)?;
    let database = SyntheticDb::new(db)?;
    let b = Bus::open(bus, Mode::Client)?;
    run_worker(&b, &database, &served, shards, name)
}

/// `search`: runs `searches` landmark searches over the workers, each compared with the
/// single-process search.
pub(crate) fn search(
    bus: &BusArgs,
    db: &DbArgs,
    shards: usize,
    searches: u64,
    timeout_ms: u64,
    block: usize,
) -> Result<bool, CliError> {
    let database = SyntheticDb::new(db)?;
    let meta = database.meta()?;
    let b = Bus::open(bus, Mode::Client)?;
    let ds = DistributedSearch {
        bus: &b,
        shards,
        timeout: Duration::from_millis(timeout_ms.max(1)),
        block,
    };
    // Give the router time to propagate the workers' queryables.
    std::thread::sleep(Duration::from_millis(300));
    let params = beobot_loc::landmark_search::SearchParams::default();
    let mut out = JsonLines::open(None)?;
    let (mut equal, mut failed, mut times) = (0u64, 0u64, Vec::new());
    for i in 0..searches {
        let (phi, belief, queries) = database.search_case(i);
        let queue = beobot_loc::landmark_search::prioritize(&database.map, &meta, &phi, belief)
            .map_err(CliError::plain)?;
        let start = Instant::now();
        let got = ds.search(&meta, &queue, &queries, &params, i);
        let ms = start.elapsed().as_secs_f64() * 1e3;
        let t_local = Instant::now();
        let local = database.local_search(i, &params)?;
        let local_ms = t_local.elapsed().as_secs_f64() * 1e3;
        match got {
            Ok(r) => {
                let same = r == local;
                equal += u64::from(same);
                times.push(ms);
                print(
                    &mut out,
                    json!({"search": i, "millis": ms, "local_ms": local_ms, "matches": r.matches.len(),
                           "processed": r.processed, "queue_len": r.queue_len,
                           "equal_to_local": same}),
                )?;
            }
            Err(e) => {
                failed += 1;
                print(
                    &mut out,
                    json!({"search": i, "millis": ms, "error": e.to_string()}),
                )?;
            }
        }
    }
    times.sort_by(f64::total_cmp);
    let median = times.get(times.len() / 2).copied();
    print(
        &mut out,
        json!({"summary": {"searches": searches, "equal_to_local": equal, "failed": failed,
                            "shards": shards, "median_ms": median}}),
    )?;
    b.close();
    Ok(failed == 0 && equal == searches)
}

/// `motor`: turns each velocity command into the Sabertooth packets the BeoPilot board
/// forwards to the two wheel motors, and appends them to `out` (a serial device or a file).
pub(crate) fn motor(
    bus: &BusArgs,
    dest: Option<&std::path::Path>,
    count: Option<u64>,
) -> Result<(), CliError> {
    use beobot_hw::sabertooth::{SabertoothCommand, encode_packet};
    use std::io::Write;
    let b = Bus::open(bus, Mode::Client)?;
    let cmds = b.subscriber::<Twist>()?;
    let mut sink: Option<std::fs::File> = match dest {
        Some(p) => Some(
            std::fs::OpenOptions::new()
                .create(true)
                .append(true)
                .open(p)
                .map_err(|e| CliError::at(p, e))?,
        ),
        None => None,
    };
    let mut out = JsonLines::open(None)?;
    let robot = beobot_nav::dwa::DwaParams::default();
    let mut done = 0u64;
    while count.is_none_or(|c| done < c) {
        let Some(Ok(t)) = cmds.recv_timeout(POLL) else {
            continue;
        };
        // Differential drive: wheel speeds from (v, w), as fractions of the top speed.
        let half = 0.5 * beobot_hw::odometry::WheelOdometryParams::default().wheel_base_m;
        let vmax = f64::from(robot.max_speed_mps.max(0.1));
        let left = ((t.linear.x - t.angular.z * half) / vmax).clamp(-1.0, 1.0);
        let right = ((t.linear.x + t.angular.z * half) / vmax).clamp(-1.0, 1.0);
        let mut bytes = Vec::with_capacity(8);
        for p in [
            encode_packet(
                128,
                SabertoothCommand::motor1_speed(left as f32).map_err(CliError::plain)?,
            ),
            encode_packet(
                128,
                SabertoothCommand::motor2_speed(right as f32).map_err(CliError::plain)?,
            ),
        ] {
            bytes.extend(p.map_err(CliError::plain)?);
        }
        if let (Some(f), Some(p)) = (sink.as_mut(), dest) {
            f.write_all(&bytes)
                .map_err(|e| CliError::output(Some(p), e))?;
        }
        done += 1;
        print(
            &mut out,
            json!({"node": "motor", "command": done, "v_mps": t.linear.x, "w_radps": t.angular.z,
                   "left": left, "right": right, "bytes": bytes.len()}),
        )?;
    }
    b.close();
    Ok(())
}

/// `sim` (until the simulator node exists): replays a CARMEN laser log, publishing each
/// scan and the odometry between scans at `rate` Hz.
pub(crate) fn sim_replay(
    bus: &BusArgs,
    log: &std::path::Path,
    rate: f64,
    count: Option<u64>,
) -> Result<(), CliError> {
    use beobot_map::carmen::{CarmenReader, CarmenRecord};
    if !(rate.is_finite() && rate > 0.0 && rate <= 1000.0) {
        return Err(CliError::plain("--rate: a scan rate in (0, 1000] Hz"));
    }
    let file = std::fs::File::open(log).map_err(|e| CliError::at(log, e))?;
    let reader: Box<dyn std::io::BufRead> = if log.extension().is_some_and(|e| e == "gz") {
        Box::new(std::io::BufReader::new(flate2::read::GzDecoder::new(file)))
    } else {
        Box::new(std::io::BufReader::new(file))
    };
    let b = Bus::open(bus, Mode::Client)?;
    let scans = b.publisher::<LaserScan>()?;
    let odom = b.publisher::<WheelOdometry>()?;
    let mut out = JsonLines::open(None)?;
    let period = Duration::from_secs_f64(1.0 / rate);
    let mut next = Instant::now();
    let mut last_pose: Option<beobot_map::carmen::CarmenPose> = None;
    let mut sent = 0u64;
    let half = 0.5 * beobot_hw::odometry::WheelOdometryParams::default().wheel_base_m;
    for rec in CarmenReader::new(reader) {
        if count.is_some_and(|c| sent >= c) {
            break;
        }
        let rec = match rec {
            Ok(r) => r,
            Err(e) => {
                eprintln!("sim: {e}");
                continue;
            }
        };
        let CarmenRecord::Laser(l) = rec else {
            continue;
        };
        std::thread::sleep(next.saturating_duration_since(Instant::now()));
        next += period;
        let header = Header::now("laser");
        if let Some(p) = last_pose {
            // Wheel distances of the motion between the two logged poses.
            let (dx, dy) = (l.robot_pose.x - p.x, l.robot_pose.y - p.y);
            let d = (dx * dx + dy * dy).sqrt() * (dx * p.theta.cos() + dy * p.theta.sin()).signum();
            let dth = beobot_loc::odometry::wrap_angle_rad(l.robot_pose.theta - p.theta);
            odom.put(&WheelOdometry {
                header: header.clone(),
                left_m: d - dth * half,
                right_m: d + dth * half,
                imu_yaw_rad: Some(l.robot_pose.theta),
            })?;
        }
        last_pose = Some(l.robot_pose);
        let n = l.ranges.len();
        scans.put(&LaserScan {
            header,
            angle_min: l.start_angle as f32,
            angle_max: (l.start_angle + l.angular_resolution * n.saturating_sub(1) as f64) as f32,
            angle_increment: l.angular_resolution as f32,
            time_increment: 0.0,
            scan_time: period.as_secs_f32(),
            range_min: 0.03,
            range_max: l.max_range.unwrap_or(50.0),
            ranges: l.ranges,
            intensities: vec![],
        })?;
        sent += 1;
        print(&mut out, json!({"node": "sim", "scan": sent}))?;
    }
    std::thread::sleep(Duration::from_millis(100));
    b.close();
    Ok(())
}

/// `navigator`: the local grid and the per-frame local planner of 5.2.2.2–5.2.2.3 on each
/// scan, steering along the latest road heading; publishes `cmd_vel` and the grid.
pub(crate) fn navigator(bus: &BusArgs, count: Option<u64>) -> Result<(), CliError> {
    use beobot_map::local_grid::{LocalGrid, LocalGridParams};
    use beobot_nav::dwa::Velocity;
    use beobot_nav::local_planning::{LocalCommand, LocalPlanInput, LocalPlanParams, plan_local};
    let b = Bus::open(bus, Mode::Client)?;
    let scans = b.subscriber::<LaserScan>()?;
    let roads = b.subscriber::<Road>()?;
    let poses = b.subscriber::<msg::LocPose>()?;
    let mut last_scan: Option<beobot_map::grid::LaserScan> = None;
    let cmd_out = b.publisher::<Twist>()?;
    let grid_out = b.publisher::<msg::OccupancyGrid>()?;
    let path_out = b.publisher::<msg::Path>()?;
    let mut out = JsonLines::open(None)?;
    let mut grid = LocalGrid::new(&LocalGridParams::default()).map_err(CliError::plain)?;
    let params = LocalPlanParams::default();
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
        } else if let Some(Ok(scan)) = scans.recv_timeout(POLL) {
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
            &params,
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

/// What `ping` sends.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub(crate) enum PingPayload {
    /// A 320×240 RGB frame (230 kB).
    Frame,
    /// A 1081-beam laser scan (4.4 kB).
    Scan,
    /// A 64×64 occupancy grid (4.2 kB).
    Grid,
}

fn bench_key(robot: &str, which: &str) -> String {
    format!("beobot/{robot}/bench/{which}")
}

/// `pong`: echoes every `bench/ping` payload to `bench/pong` after decoding it.
pub(crate) fn pong(bus: &BusArgs) -> Result<(), CliError> {
    use zenoh::Wait;
    let b = Bus::open(bus, Mode::Client)?;
    let sub = b
        .session
        .declare_subscriber(bench_key(&b.robot, "ping"))
        .wait()
        .map_err(CliError::plain)?;
    let publ = b
        .session
        .declare_publisher(bench_key(&b.robot, "pong"))
        .wait()
        .map_err(CliError::plain)?;
    loop {
        let Ok(s) = sub.recv() else { break };
        let bytes = s.payload().to_bytes().into_owned();
        // A node decodes what it receives; the echo pays for it like any hop.
        let ok = msg::decode::<Image>(&bytes).is_ok()
            || msg::decode::<LaserScan>(&bytes).is_ok()
            || msg::decode::<msg::OccupancyGrid>(&bytes).is_ok();
        if ok {
            publ.put(bytes).wait().map_err(CliError::plain)?;
        }
    }
    Ok(())
}

/// `ping`: sends `count` payloads at `rate` Hz to `pong` and reports the round trips.
pub(crate) fn ping(
    bus: &BusArgs,
    payload: PingPayload,
    count: u64,
    rate: f64,
) -> Result<(), CliError> {
    use zenoh::Wait;
    let b = Bus::open(bus, Mode::Client)?;
    let sub = b
        .session
        .declare_subscriber(bench_key(&b.robot, "pong"))
        .wait()
        .map_err(CliError::plain)?;
    let publ = b
        .session
        .declare_publisher(bench_key(&b.robot, "ping"))
        .wait()
        .map_err(CliError::plain)?;
    std::thread::sleep(Duration::from_millis(300));
    let bytes = match payload {
        PingPayload::Frame => {
            let img = image::RgbImage::from_fn(320, 240, |x, y| image::Rgb([x as u8, y as u8, 9]));
            msg::encode(&Image::from_rgb(Header::now("camera"), &img))
        }
        PingPayload::Scan => msg::encode(&LaserScan {
            header: Header::now("laser"),
            angle_min: -2.356,
            angle_max: 2.356,
            angle_increment: 0.004_363,
            time_increment: 0.0,
            scan_time: 0.025,
            range_min: 0.023,
            range_max: 30.0,
            ranges: (0..1081).map(|i| 1.0 + (i % 97) as f32 * 0.1).collect(),
            intensities: vec![],
        }),
        PingPayload::Grid => {
            let g = beobot_map::grid::OccupancyGrid::new(64, 64, 0.15, nalgebra::Point2::origin())
                .map_err(CliError::plain)?;
            let r = beobot_map::ros::RosOccupancyGrid::from_grid(&g).map_err(CliError::plain)?;
            msg::encode(&msg::OccupancyGrid {
                header: Header::now("base_link"),
                info: r.info,
                data: r.data,
            })
        }
    }
    .map_err(CliError::plain)?;
    let period = Duration::from_secs_f64(1.0 / rate.clamp(0.01, 100_000.0));
    let mut rtts = Vec::new();
    let mut lost = 0u64;
    let total = Instant::now();
    for _ in 0..count {
        let t0 = Instant::now();
        publ.put(bytes.clone()).wait().map_err(CliError::plain)?;
        match sub.recv_timeout(Duration::from_secs(2)) {
            Ok(Some(_)) => rtts.push(t0.elapsed().as_secs_f64() * 1e3),
            _ => lost += 1,
        }
        std::thread::sleep(period.saturating_sub(t0.elapsed()));
    }
    let elapsed = total.elapsed().as_secs_f64();
    rtts.sort_by(f64::total_cmp);
    let pct = |p: f64| {
        rtts.get(((rtts.len() as f64 - 1.0) * p).round() as usize)
            .copied()
    };
    let mut out = JsonLines::open(None)?;
    print(
        &mut out,
        json!({"summary": {"payload": format!("{payload:?}").to_lowercase(), "bytes": bytes.len(),
               "count": count, "lost": lost,
               "rtt_p50_ms": pct(0.5), "rtt_p99_ms": pct(0.99),
               "hop_p50_ms": pct(0.5).map(|x| x / 2.0), "hop_p99_ms": pct(0.99).map(|x| x / 2.0),
               "throughput_mb_s": (rtts.len() as f64 * bytes.len() as f64 * 2.0) / elapsed / 1e6}}),
    )?;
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
    count: Option<u64>,
) -> Result<(), CliError> {
    use beobot_loc::mcl::{EstimateKind, MclParams, MonteCarloLocalizer};
    use beobot_loc::odometry::{OdometryKalman, OdometryParams};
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
    let mut mcl =
        MonteCarloLocalizer::new_at(&map, Location::new(start.0, start.1), MclParams::default())
            .map_err(at)?;
    let mut kf = OdometryKalman::new(0.0, OdometryParams::default());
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
        let Some(Ok(o)) = odom.recv_timeout(Duration::from_millis(5)) else {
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
