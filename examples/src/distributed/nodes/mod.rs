//! One function per node role. Each joins the bus, subscribes to its inputs, publishes its
//! outputs and prints one JSON line per output on stdout (with the latency since the input's
//! header stamp), until `--count` outputs were produced or, without `--count`, until killed.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use serde_json::json;

use super::bus::{Bus, BusArgs, Mode};
use super::landmarks::{DbArgs, DistributedSearch, SyntheticDb, run_worker, served_shards};
use super::msg::{Gist, Header, Image, Landmarks, LaserScan, Road, Time, Twist, WheelOdometry};
use crate::common::{CliError, JsonLines};
use crate::input::{IMAGE_EXTENSIONS, SHRINKING_MAX_PIXELS, collect_inputs, load_image};
use beobot_vision::frontend::FrontEnd;
use beobot_vision::imageops::{PixelMap, fit_rgb};
use beobot_vision::pipeline::PipelineParams;

mod bench;
mod planning;
pub(crate) mod saliency;
mod sim;

pub(crate) use bench::{PingPayload, ping, pong};
pub(crate) use planning::{LandmarkWorkers, Trigger, localizer, navigator, route_of};
pub(crate) use sim::{
    Drive, EpisodeArgs, Lockstep, localizer_sim, navigator_sim, sim_cmd_vel, sim_world,
};

/// How long a node waits for an input before looking again (and noticing `--count`).
const POLL: Duration = Duration::from_millis(50);
/// How long a node with two inputs waits on one before looking at the other: the latency it
/// can add to the second (a wait of [`POLL`] on scans added 25 ms on average to the
/// camera → command chain).
const MULTI_INPUT_POLL: Duration = Duration::from_millis(2);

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
pub(crate) fn frontend(
    bus: &BusArgs,
    params: &PipelineParams,
    count: Option<u64>,
) -> Result<(), CliError> {
    let b = Bus::open(bus, Mode::Client)?;
    let frames = b.subscriber::<Image>()?;
    let gist_out = b.publisher::<Gist>()?;
    let lm_out = b.publisher::<Landmarks>()?;
    let mut out = JsonLines::open(None)?;
    // Keeps the frame's buffers from one frame to the next.
    let mut front_end = FrontEnd::new(params.front_end.clone());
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
        let work = (params.front_end_width, params.front_end_height);
        let small = fit_rgb(&rgb, work.0, work.1).map_err(CliError::plain)?;
        let fe = front_end.run(&small).map_err(CliError::plain)?;
        // Boxes in the camera frame's pixels, as the library's pipeline reports them.
        let to_input = PixelMap::new(work, rgb.dimensions()).map_err(CliError::plain)?;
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
            boxes: fe.regions.iter().map(|r| to_input.bbox(r.bbox)).collect(),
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
pub(crate) fn road(
    bus: &BusArgs,
    params: Option<serde_json::Value>,
    count: Option<u64>,
) -> Result<(), CliError> {
    // A bad file is refused before the node joins the bus.
    let mut estimator = super::road_estimator::RoadNode::new(params)?;
    let b = Bus::open(bus, Mode::Client)?;
    let frames = b.subscriber::<Image>()?;
    let road_out = b.publisher::<Road>()?;
    let mut out = JsonLines::open(None)?;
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
    params: &beobot_loc::landmark_search::SearchParams,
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
    let mut out = JsonLines::open(None)?;
    let (mut equal, mut failed, mut times) = (0u64, 0u64, Vec::new());
    for i in 0..searches {
        let (phi, belief, queries) = database.search_case(i);
        let queue = beobot_loc::landmark_search::prioritize(&database.map, &meta, &phi, belief)
            .map_err(CliError::plain)?;
        let start = Instant::now();
        let got = ds.search(&meta, &queue, &queries, params, i);
        let ms = start.elapsed().as_secs_f64() * 1e3;
        let t_local = Instant::now();
        let local = database.local_search(i, params)?;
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

/// `motor`: turns each velocity command into the BeoPilot motor board's translation and
/// rotation commands (or, with `protocol: sabertooth`, the packets of a Sabertooth driven
/// directly) and appends them to `out`: a file, or the board's serial device once its port
/// is configured (baud rate, `stty raw`).
pub(crate) fn motor(
    bus: &BusArgs,
    dest: Option<&std::path::Path>,
    params: &super::node_params::MotorParams,
    count: Option<u64>,
) -> Result<(), CliError> {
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
    let mut done = 0u64;
    while count.is_none_or(|c| done < c) {
        let Some(Ok(t)) = cmds.recv_timeout(POLL) else {
            continue;
        };
        let (bytes, motors) = params.frames(t.linear.x, t.angular.z)?;
        if let (Some(f), Some(p)) = (sink.as_mut(), dest) {
            f.write_all(&bytes)
                .map_err(|e| CliError::output(Some(p), e))?;
        }
        done += 1;
        print(
            &mut out,
            json!({"node": "motor", "command": done, "v_mps": t.linear.x, "w_radps": t.angular.z,
                   "protocol": params.protocol, "motors": motors, "bytes": bytes.len()}),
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
