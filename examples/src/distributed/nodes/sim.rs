//! The closed loop over the bus: the `sim` node runs a beobot-sim world
//! (`WorldStepper`), the `localizer` and `navigator` nodes run the two halves of the robot
//! (`RobotStepper::localize` and `RobotStepper::navigate`), in lockstep on the `sim/…` keys.
//!
//! Each step: the sim publishes frame `k` on `sim/frame` and waits for the localization of
//! `k` on `sim/pose`; then it publishes the road observation of `k` on `sim/road` and waits
//! for the navigator's command for `k` on `sim/cmd`, which it applies before the next frame.
//! When an answer does not come within `--retry-ms` the step's messages are published again
//! (the frame with the road, for a navigator that joined late; the robot nodes answer a
//! repeated step from their cache, so nothing is computed twice), and an answer that does
//! not come within `--timeout-ms` ends the run with an error naming the silent node. The
//! episode over the bus is therefore the in-process `run_episode`, step for step.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use beobot_sim::episode::{
    EpisodeConfig, Localization, RobotCommand, RobotStepper, StepOutcome, WorldStepper,
};
use beobot_sim::world::World;
use serde_json::json;

use super::super::bus::{Bus, BusArgs, Mode, Subscriber};
use super::super::msg::{
    self, Header, LaserScan, Message, SimCommand, SimFrame, SimPose, SimRoad, Twist, WheelOdometry,
};
use super::print;
use crate::common::{CliError, JsonLines};
use crate::params::ParamsArg;

/// The episode a `sim`, `localizer` or `navigator` node runs (the same flags on each).
#[derive(Debug, Clone, Default, clap::Args)]
pub(crate) struct EpisodeArgs {
    /// A world file (JSON, beobot-sim's format).
    #[arg(long, conflicts_with = "builtin")]
    pub(crate) world: Option<PathBuf>,
    /// A built-in world: `library`, `professional`, `athletic`, or `short` (the 60 m test
    /// world).
    #[arg(long)]
    pub(crate) builtin: Option<String>,
    /// The route (default: the world's first).
    #[arg(long)]
    pub(crate) route: Option<String>,
    /// The episode's seed.
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
    /// Crowd level.
    #[arg(long, default_value = "low")]
    pub(crate) crowd: String,
    /// The episode's parameters (the file of `beobot params simulate`).
    #[arg(long = "episode-params", value_name = "FILE.json")]
    pub(crate) episode_params: Option<PathBuf>,
    /// Camera mode: the sim renders the robot's 320x240 view each step and the road comes
    /// from the beobot-vision recognizer on it (the renderer of `--episode-params`'s
    /// `camera`).
    #[arg(long)]
    pub(crate) camera: bool,
    /// How the world is driven: `lockstep` (our `localizer` and `navigator` nodes on the
    /// `sim/…` keys, step for step the in-process episode) or `cmd-vel` (any planner's
    /// `cmd_vel`, in real time; the navigator node then runs on the ROS-shaped topics).
    #[arg(long, value_enum, default_value = "lockstep")]
    pub(crate) drive: Drive,
}

/// How a `sim` node's world is driven.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum Drive {
    /// Our robot nodes in lockstep on the `sim/…` keys.
    #[default]
    Lockstep,
    /// The newest `cmd_vel` of any planner, applied at a fixed rate.
    CmdVel,
}

impl EpisodeArgs {
    /// Whether a world was named (the lockstep mode of the robot nodes).
    pub(crate) fn given(&self) -> bool {
        self.world.is_some() || self.builtin.is_some()
    }

    /// The world and the episode configuration.
    pub(crate) fn load(&self) -> Result<(World, EpisodeConfig), CliError> {
        let world = match (&self.world, self.builtin.as_deref()) {
            (Some(p), _) => World::from_json_str(&crate::input::read_text(p)?)
                .map_err(|e| CliError::at(p, e))?,
            (None, Some("short")) => beobot_sim::builtin::short_world(),
            (None, Some(name)) => beobot_sim::builtin::world(name).ok_or_else(|| {
                CliError::plain(format!(
                    "unknown built-in world {name:?}; the built-in worlds are {:?} and \"short\"",
                    beobot_sim::builtin::names()
                ))
            })?,
            (None, None) => return Err(CliError::plain("--world or --builtin: the episode")),
        };
        let route = match &self.route {
            Some(r) => {
                world.route(r).map_err(CliError::plain)?;
                r.clone()
            }
            None => world
                .routes
                .first()
                .map(|r| r.name.clone())
                .ok_or_else(|| CliError::plain("the world has no route"))?,
        };
        let params = ParamsArg {
            params: self.episode_params.clone(),
        }
        .load(crate::cmd::simulate::Params::default())?;
        let mut config = params.config(&route, self.seed, &self.crowd);
        config.camera = self.camera.then_some(params.camera);
        world.crowd_level(&config.crowd).map_err(CliError::plain)?;
        config.record_steps = true;
        Ok((world, config))
    }
}

/// Lockstep timing of the `sim` node.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Lockstep {
    /// Publish a message again after this long without an answer.
    pub(crate) retry: Duration,
    /// Fail after this long without an answer.
    pub(crate) timeout: Duration,
}

/// Waits for the answer to step `step` on `sub`, calling `again` (which publishes the step's
/// messages anew) each `retry`.
fn await_step<A: Message>(
    sub: &Subscriber<A>,
    step_of: impl Fn(&A) -> u64,
    step: u64,
    again: impl Fn() -> Result<(), CliError>,
    timing: Lockstep,
    who: &str,
) -> Result<A, CliError> {
    let start = Instant::now();
    let mut last_put = Instant::now();
    loop {
        let left = timing.timeout.saturating_sub(start.elapsed());
        if left.is_zero() {
            return Err(CliError::plain(format!(
                "sim: no answer from the {who} node for step {step} within {} ms (is it \
                 running, on the same --robot and episode?)",
                timing.timeout.as_millis()
            )));
        }
        match sub.recv_timeout(left.min(Duration::from_millis(10))) {
            Some(Ok(a)) if step_of(&a) == step => return Ok(a),
            Some(Ok(_)) => {}
            Some(Err(e)) => return Err(CliError::plain(format!("sim: from the {who}: {e}"))),
            None => {}
        }
        if last_put.elapsed() >= timing.retry {
            again()?;
            last_put = Instant::now();
        }
    }
}

fn header(frame_id: &str) -> Header {
    Header::now(frame_id)
}

/// `sim --world/--builtin`: runs the episode's world against the robot nodes, in lockstep.
/// Prints one JSON line per step (`record`: beobot-sim's `StepRecord`) and the summary.
pub(crate) fn sim_world(
    bus: &BusArgs,
    episode: &EpisodeArgs,
    timing: Lockstep,
) -> Result<(), CliError> {
    let (world, config) = episode.load()?;
    let mut sim = WorldStepper::new(&world, &config).map_err(CliError::plain)?;
    let b = Bus::open(bus, Mode::Client)?;
    let frames = b.publisher::<SimFrame>()?;
    let roads = b.publisher::<SimRoad>()?;
    let scans = b.publisher::<LaserScan>()?;
    let odom = b.publisher::<WheelOdometry>()?;
    let road_out = b.publisher::<msg::Road>()?;
    let poses = b.subscriber::<SimPose>()?;
    let cmds = b.subscriber::<SimCommand>()?;
    let mut out = JsonLines::open(None)?;
    let started = Instant::now();
    let scan_time = config.dt_s as f32;
    while let Some(frame) = sim.sense().map_err(CliError::plain)? {
        let step = frame.step;
        let stamp = msg::Time::from_secs(frame.time_s);
        let h = Header {
            stamp,
            frame_id: "base_link".into(),
        };
        // The ROS-shaped readings, for other nodes and viewers.
        scans.put(&ros_scan(h.clone(), &frame.scan, scan_time))?;
        odom.put(&wheel_odometry(h.clone(), &frame))?;
        let f = SimFrame {
            header: h.clone(),
            frame: Some(frame),
        };
        frames.put(&f)?;
        let pose = await_step(
            &poses,
            |p| p.localization.step,
            step,
            || frames.put(&f),
            timing,
            "localizer",
        )?;
        let road = sim
            .observe_road(&pose.localization)
            .map_err(CliError::plain)?;
        road_out.put(&ros_road(h.clone(), &road))?;
        let r = SimRoad {
            header: h.clone(),
            road,
        };
        roads.put(&r)?;
        let cmd = await_step(
            &cmds,
            |c| c.command.step,
            step,
            // The frame too: a navigator that joined late has not seen it (the localizer
            // answers a repeated frame from its cache, with the pose the navigator needs).
            || {
                frames.put(&f)?;
                roads.put(&r)
            },
            timing,
            "navigator",
        )?;
        let outcome = sim.apply(&cmd.command).map_err(CliError::plain)?;
        if let Some(rec) = sim.steps().last() {
            print(
                &mut out,
                json!({"node": "sim", "step": step, "record": rec}),
            )?;
        }
        if outcome == StepOutcome::Arrived {
            break;
        }
    }
    // The end of the episode: the robot nodes stop.
    frames.put(&SimFrame {
        header: header("sim"),
        frame: None,
    })?;
    let wall = started.elapsed().as_secs_f64();
    let ep = sim.finish();
    print(
        &mut out,
        json!({"node": "sim", "summary": ep.summary, "bus_wall_s": wall}),
    )?;
    std::thread::sleep(Duration::from_millis(100));
    b.close();
    Ok(())
}

/// `sim --drive cmd-vel`: the episode's world for a planner that knows only the ROS-shaped
/// topics. Each step, `rate` steps per wall-clock second, it publishes the step's `scan`,
/// `odometry` and `road` (and with `ground_truth` the robot's true place on `pose`, as
/// simulators publish a ground-truth pose), then applies the newest `cmd_vel` received
/// before the step ends, held from step to step as a motor board holds its last command
/// (standing still until the first). No `cmd_vel` within `timeout` of the first step is an
/// error naming the topic; so is a non-finite one. Message timing makes the run differ from
/// the lockstep one (a command computed on a step's scan applies only if it arrives within
/// the step). Prints each step's record and the summary; `count` ends the episode early.
pub(crate) fn sim_cmd_vel(
    bus: &BusArgs,
    episode: &EpisodeArgs,
    rate: f64,
    count: Option<u64>,
    ground_truth: bool,
    timeout: Duration,
) -> Result<(), CliError> {
    use beobot_nav::dwa::Velocity;
    if !(rate.is_finite() && rate > 0.0 && rate <= 10_000.0) {
        return Err(CliError::plain(format!(
            "--rate {rate}: steps per second in (0, 10000]"
        )));
    }
    let (world, config) = episode.load()?;
    let mut sim = WorldStepper::new(&world, &config).map_err(CliError::plain)?;
    let b = Bus::open(bus, Mode::Client)?;
    let scans = b.publisher::<LaserScan>()?;
    let odom = b.publisher::<WheelOdometry>()?;
    let road_out = b.publisher::<msg::Road>()?;
    let pose_out = b.publisher::<msg::LocPose>()?;
    let cmds = b.subscriber::<Twist>()?;
    let mut out = JsonLines::open(None)?;
    let period = Duration::from_secs_f64(1.0 / rate);
    let started = Instant::now();
    let mut tick = started;
    let mut held: Option<Velocity> = None;
    let (mut received, mut steps) = (0u64, 0u64);
    while let Some(frame) = sim.sense().map_err(CliError::plain)? {
        let step = frame.step;
        let h = Header {
            stamp: msg::Time::from_secs(frame.time_s),
            frame_id: "base_link".into(),
        };
        let road = sim.observe_road_unlocalized().map_err(CliError::plain)?;
        odom.put(&wheel_odometry(h.clone(), &frame))?;
        if ground_truth && let Some(g) = sim.ground_truth() {
            let p = sim.pose();
            pose_out.put(&msg::LocPose {
                header: Header {
                    stamp: h.stamp,
                    frame_id: "map".into(),
                },
                segment: g.location.segment as u32,
                fraction: g.location.fraction,
                pose: msg::Pose2D {
                    x: f64::from(p.translation.x),
                    y: f64::from(p.translation.y),
                    theta: f64::from(g.heading_rad),
                },
                landmark_matches: 0,
            })?;
        }
        road_out.put(&ros_road(h.clone(), &road))?;
        // The scan last: a planner stepping on scans has this step's pose and road by then.
        scans.put(&ros_scan(h.clone(), &frame.scan, config.dt_s as f32))?;
        // The step lasts one period of wall time (from now, if the sim fell behind); every
        // command in it counts, the newest wins.
        tick = (tick + period).max(Instant::now());
        loop {
            let left = tick.saturating_duration_since(Instant::now());
            match cmds.recv_timeout(left) {
                Some(Ok(t)) => {
                    received += 1;
                    held = Some(Velocity::new(t.linear.x as f32, t.angular.z as f32));
                }
                Some(Err(e)) => return Err(CliError::plain(format!("sim: cmd_vel: {e}"))),
                None if left.is_zero() || Instant::now() >= tick => break,
                None => {}
            }
        }
        if held.is_none() && started.elapsed() >= timeout {
            return Err(CliError::plain(format!(
                "sim: no cmd_vel within {} ms of the first step (is a planner running, on \
                 the same --robot?)",
                timeout.as_millis()
            )));
        }
        let outcome = sim
            .apply_velocity(held.unwrap_or_default())
            .map_err(|e| CliError::plain(format!("sim: step {step}: {e}")))?;
        if let Some(rec) = sim.steps().last() {
            print(
                &mut out,
                json!({"node": "sim", "step": step, "record": rec}),
            )?;
        }
        steps += 1;
        if outcome == StepOutcome::Arrived || count.is_some_and(|c| steps >= c) {
            break;
        }
    }
    let wall = started.elapsed().as_secs_f64();
    let ep = sim.finish();
    print(
        &mut out,
        json!({"node": "sim", "summary": ep.summary, "drive": "cmd_vel",
               "cmd_vel_received": received, "bus_wall_s": wall}),
    )?;
    std::thread::sleep(Duration::from_millis(100));
    b.close();
    Ok(())
}

/// The ROS-shaped road message of a step's road observation (confidence 1, or 0 for a
/// drop-out).
fn ros_road(header: Header, road: &beobot_sim::episode::RoadFrame) -> msg::Road {
    msg::Road {
        header,
        heading_rad: road.road.map(|r| f64::from(r.heading_rad)),
        lateral_m: road.road.map(|r| f64::from(r.lateral_m)),
        vp: None,
        confidence: if road.road.is_some() { 1.0 } else { 0.0 },
    }
}

/// The odometry message of a step's wheel travel and IMU yaw.
fn wheel_odometry(header: Header, frame: &beobot_sim::episode::SensorFrame) -> WheelOdometry {
    WheelOdometry {
        header,
        left_m: frame.wheels_m[0],
        right_m: frame.wheels_m[1],
        imu_yaw_rad: Some(frame.imu_yaw_rad),
    }
}

fn ros_scan(header: Header, s: &beobot_map::grid::LaserScan, scan_time: f32) -> LaserScan {
    let n = s.angles.len();
    let first = s.angles.first().copied().unwrap_or(0.0);
    let inc = if n > 1 { s.angles[1] - first } else { 0.0 };
    LaserScan {
        header,
        angle_min: first,
        angle_max: s.angles.last().copied().unwrap_or(0.0),
        angle_increment: inc,
        time_increment: 0.0,
        scan_time,
        range_min: s.min_range,
        range_max: s.max_range,
        ranges: s.ranges.clone(),
        intensities: vec![],
    }
}

/// `localizer --world/--builtin`: the localizer half of the robot stepper on each frame.
pub(crate) fn localizer_sim(bus: &BusArgs, episode: &EpisodeArgs) -> Result<(), CliError> {
    let (world, config) = episode.load()?;
    let mut robot = RobotStepper::new(&world, &config).map_err(CliError::plain)?;
    let b = Bus::open(bus, Mode::Client)?;
    let frames = b.subscriber::<SimFrame>()?;
    let out_sim = b.publisher::<SimPose>()?;
    let out_pose = b.publisher::<msg::LocPose>()?;
    let mut out = JsonLines::open(None)?;
    let mut last: Option<SimPose> = None;
    loop {
        let Some(m) = frames.recv_timeout(super::POLL) else {
            continue;
        };
        let m = m.map_err(|e| CliError::plain(format!("localizer: {e}")))?;
        let Some(frame) = m.frame else {
            break;
        };
        let done = last.as_ref().map_or(0, |p| p.localization.step);
        if frame.step == done {
            // The sim asked again: the same answer.
            if let Some(p) = &last {
                out_sim.put(p)?;
            }
            continue;
        }
        if frame.step != done + 1 {
            return Err(CliError::plain(format!(
                "localizer: frame {} after frame {done}: the sim and this node are out of step",
                frame.step
            )));
        }
        let l: Localization = robot.localize(&frame).map_err(CliError::plain)?;
        let p = SimPose {
            header: m.header.clone(),
            localization: l,
        };
        out_sim.put(&p)?;
        out_pose.put(&super::planning::loc_pose(
            m.header.stamp,
            &l.estimate,
            l.heading_rad,
            frame.landmarks.len() as u32,
        ))?;
        print(
            &mut out,
            json!({"node": "localizer", "step": frame.step, "segment": l.estimate.location.segment,
                   "fraction": l.estimate.location.fraction}),
        )?;
        last = Some(p);
    }
    b.close();
    Ok(())
}

/// `navigator --world/--builtin`: the chapter-5 navigator half of the robot stepper, on each
/// step's frame, localization and road observation.
pub(crate) fn navigator_sim(bus: &BusArgs, episode: &EpisodeArgs) -> Result<(), CliError> {
    let (world, config) = episode.load()?;
    let mut robot = RobotStepper::new(&world, &config).map_err(CliError::plain)?;
    let b = Bus::open(bus, Mode::Client)?;
    let frames = b.subscriber::<SimFrame>()?;
    let poses = b.subscriber::<SimPose>()?;
    let roads = b.subscriber::<SimRoad>()?;
    let out_sim = b.publisher::<SimCommand>()?;
    let out_twist = b.publisher::<Twist>()?;
    let mut out = JsonLines::open(None)?;
    let mut frame: Option<(Header, beobot_sim::episode::SensorFrame)> = None;
    let mut pose: Option<Localization> = None;
    let mut last: Option<SimCommand> = None;
    let poll = super::MULTI_INPUT_POLL;
    'run: loop {
        while let Some(m) = frames.recv_timeout(Duration::ZERO) {
            let m = m.map_err(|e| CliError::plain(format!("navigator: {e}")))?;
            match m.frame {
                None => break 'run,
                Some(f) => frame = Some((m.header, f)),
            }
        }
        while let Some(p) = poses.recv_timeout(Duration::ZERO) {
            pose = Some(
                p.map_err(|e| CliError::plain(format!("navigator: {e}")))?
                    .localization,
            );
        }
        let Some(r) = roads.recv_timeout(poll) else {
            continue;
        };
        let r = r.map_err(|e| CliError::plain(format!("navigator: {e}")))?;
        let step = r.road.step;
        let done = last.as_ref().map_or(0, |c| c.command.step);
        if step == done {
            if let Some(c) = &last {
                out_sim.put(c)?;
            }
            continue;
        }
        // The road comes after the frame and the pose of its step; wait for them briefly if
        // they travel slower.
        let deadline = Instant::now() + Duration::from_millis(500);
        while frame.as_ref().is_none_or(|(_, f)| f.step != step)
            || pose.is_none_or(|p| p.step != step)
        {
            if Instant::now() > deadline {
                // The sim sends the road again; the frame and pose may come by then.
                continue 'run;
            }
            if let Some(Ok(m)) = frames.recv_timeout(Duration::from_millis(1)) {
                match m.frame {
                    None => break 'run,
                    Some(f) => frame = Some((m.header, f)),
                }
            }
            if let Some(Ok(p)) = poses.recv_timeout(Duration::ZERO) {
                pose = Some(p.localization);
            }
        }
        let (Some((h, f)), Some(p)) = (frame.as_ref(), pose.as_ref()) else {
            continue;
        };
        if step != done + 1 {
            return Err(CliError::plain(format!(
                "navigator: step {step} after step {done}: the sim and this node are out of step"
            )));
        }
        let c: RobotCommand = robot.navigate(f, p, &r.road).map_err(CliError::plain)?;
        let v = c.nav.velocity;
        let m = SimCommand {
            header: h.clone(),
            command: c,
        };
        out_sim.put(&m)?;
        out_twist.put(&Twist::planar(v))?;
        print(
            &mut out,
            json!({"node": "navigator", "step": step, "v_mps": v.v_mps, "w_radps": v.w_radps,
                   "mode": m.command.nav.mode}),
        )?;
        last = Some(m);
    }
    b.close();
    Ok(())
}
