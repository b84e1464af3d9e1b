//! `beobot node ROLE` and `beobot launch FILE` (feature `distributed`): the robot's modules as
//! separate processes over a [Zenoh](https://zenoh.io) bus, as Beobot 2.0 ran them on its
//! eight-computer cluster (dissertation 2.4 and 2.5.2). The messages, their key expressions
//! and their versioned encoding are in [`msg`]; the distributed landmark search of Table 2.8
//! is in [`landmarks`].

use std::path::PathBuf;
use std::process::ExitCode;

use crate::common::CliError;

pub(crate) mod bus;
pub(crate) mod landmarks;
pub(crate) mod launch;
pub(crate) mod msg;
pub(crate) mod node_params;
mod nodes;
mod road_estimator;

use bus::BusArgs;
use landmarks::DbArgs;

use crate::params::{ParamsArg, read_value};

/// Arguments of `beobot node`.
#[derive(Debug, clap::Args)]
pub(crate) struct NodeArgs {
    #[command(subcommand)]
    role: Role,
}

/// The node roles.
#[derive(Debug, clap::Subcommand)]
enum Role {
    /// Routes messages between the nodes that connect to it (start it first).
    Router {
        #[command(flatten)]
        bus: BusArgs,
        /// Stop after this many seconds (default: run until killed).
        #[arg(long)]
        seconds: Option<f64>,
    },
    /// Replays image files as camera frames (`camera/frame`).
    Camera {
        #[command(flatten)]
        bus: BusArgs,
        /// Image files or folders (frames in file-name order).
        #[arg(long = "frames", required = true, num_args = 1..)]
        frames: Vec<PathBuf>,
        /// Frames per second.
        #[arg(long, default_value_t = 10.0)]
        rate: f64,
        /// Start again after the last frame.
        #[arg(long = "loop")]
        repeat: bool,
        /// Stop after this many frames.
        #[arg(long)]
        count: Option<u64>,
    },
    /// Saliency, gist and salient regions of each frame (`gist`, `landmarks`).
    Frontend {
        #[command(flatten)]
        bus: BusArgs,
        /// Stop after this many frames.
        #[arg(long)]
        count: Option<u64>,
        #[command(flatten)]
        params: ParamsArg,
    },
    /// The Hough road recognizer on each frame (`road`).
    Road {
        #[command(flatten)]
        bus: BusArgs,
        /// Stop after this many frames.
        #[arg(long)]
        count: Option<u64>,
        #[command(flatten)]
        params: ParamsArg,
    },
    /// A landmark-database worker serving one or more shards (`landmarks/shard/<k>`).
    Landmarks {
        #[command(flatten)]
        bus: BusArgs,
        #[command(flatten)]
        db: DbArgs,
        /// Number of shards the database is split into.
        #[arg(long)]
        shards: usize,
        /// The shards this worker serves, e.g. `0` or `0,1`.
        #[arg(long)]
        serve: String,
        /// Name in replies and logs.
        #[arg(long, default_value = "worker")]
        name: String,
        #[command(flatten)]
        params: ParamsArg,
    },
    /// Runs landmark searches over the workers and checks each against the local search.
    Search {
        #[command(flatten)]
        bus: BusArgs,
        #[command(flatten)]
        db: DbArgs,
        /// Number of shards the workers split the database into.
        #[arg(long)]
        shards: usize,
        /// Searches to run.
        #[arg(long, default_value_t = 10)]
        searches: u64,
        /// How long to wait for a shard's answer before asking again (then failing).
        #[arg(long, default_value_t = 2000)]
        timeout_ms: u64,
        /// Queue positions per round of queries.
        #[arg(long, default_value_t = 4096)]
        block: usize,
        #[command(flatten)]
        params: ParamsArg,
    },
    /// Odometry fusion and Monte-Carlo localization on the topological map (`pose`).
    Localizer {
        #[command(flatten)]
        bus: BusArgs,
        /// Topological map (JSON); default: the synthetic database's 400 m loop.
        #[arg(long)]
        map: Option<PathBuf>,
        /// Start location `SEGMENT,FRACTION`.
        #[arg(long, default_value = "0,0", value_parser = parse_location)]
        start: (usize, f64),
        /// Stop after this many odometry messages.
        #[arg(long)]
        count: Option<u64>,
        #[command(flatten)]
        params: ParamsArg,
        /// With `--world` or `--builtin`: the localizer of a `sim` node's episode, in
        /// lockstep on `sim/frame` → `sim/pose`.
        #[command(flatten)]
        episode: nodes::EpisodeArgs,
        #[command(flatten)]
        workers: nodes::LandmarkWorkers,
    },
    /// The local grid and local planner on each scan (`cmd_vel`, `grid`, `path`); with
    /// `--world` or `--builtin`, the chapter-5 navigator of a `sim` node's episode, in
    /// lockstep on `sim/frame`, `sim/pose`, `sim/road` → `sim/cmd`.
    Navigator {
        #[command(flatten)]
        bus: BusArgs,
        /// Topological map (JSON) of the route; default: the synthetic database's 400 m loop
        /// (the localizer's default).
        #[arg(long)]
        map: Option<PathBuf>,
        /// The route: segment indices of the map, each starting where the previous ends
        /// (default: every segment in order).
        #[arg(long)]
        legs: Option<String>,
        /// Stop after this many steps.
        #[arg(long)]
        count: Option<u64>,
        #[command(flatten)]
        params: ParamsArg,
        #[command(flatten)]
        episode: nodes::EpisodeArgs,
    },
    /// The BeoPilot motor board's commands (or Sabertooth packets) from each `cmd_vel`.
    Motor {
        #[command(flatten)]
        bus: BusArgs,
        /// Append the frames to this file or serial device.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Stop after this many commands.
        #[arg(long)]
        count: Option<u64>,
        #[command(flatten)]
        params: ParamsArg,
    },
    /// Runs a beobot-sim world (`--builtin NAME` or `--world FILE`) against the `localizer`
    /// and `navigator` nodes in lockstep (`sim/…` keys, also `scan`, `odometry`, `road`), or
    /// with `--drive cmd-vel` for any planner (`scan`, `odometry`, `road` out, `cmd_vel` in,
    /// in real time), printing each step's record and the summary; or replays a CARMEN
    /// laser log (`--log`) as `scan` and `odometry`.
    Sim {
        #[command(flatten)]
        bus: BusArgs,
        #[command(flatten)]
        episode: nodes::EpisodeArgs,
        /// Replay this CARMEN log (`.log` or `.log.gz`) instead of running a world.
        #[arg(long, conflicts_with_all = ["world", "builtin"])]
        log: Option<PathBuf>,
        /// Scans per second of a replayed log, or steps per wall-clock second of a
        /// `--drive cmd-vel` world (10: real time).
        #[arg(long, default_value_t = 10.0)]
        rate: f64,
        /// Stop a replay after this many scans, a `--drive cmd-vel` world after this many
        /// steps.
        #[arg(long)]
        count: Option<u64>,
        /// With `--drive cmd-vel`: publish the robot's true place on `pose` each step, for a
        /// planner without a localizer.
        #[arg(long)]
        ground_truth: bool,
        /// Publish a step's message again after this long without an answer.
        #[arg(long, default_value_t = 200)]
        retry_ms: u64,
        /// Fail when a robot node does not answer a step within this long (with `--drive
        /// cmd-vel`: when no `cmd_vel` has come this long after the first step).
        #[arg(long, default_value_t = 5000)]
        timeout_ms: u64,
    },
    /// A distributed-saliency worker: the conspicuity maps of its sub-channels of every
    /// frame (`saliency/frame` → `saliency/part`).
    SaliencyWorker {
        #[command(flatten)]
        bus: BusArgs,
        /// Sub-channel indices, in the order red-green, blue-yellow, intensity, then the
        /// orientations (`0..7` with the default four): e.g. `0,3,6`.
        #[arg(long)]
        channels: String,
        /// Name in replies and logs.
        #[arg(long, default_value = "worker")]
        name: String,
        /// Stop after this many frames.
        #[arg(long)]
        count: Option<u64>,
        /// `SaliencyParams` (JSON; the same file on the master and every worker).
        #[command(flatten)]
        params: ParamsArg,
    },
    /// The distributed-saliency master: sends frames to the workers, combines their
    /// sub-channels and checks each map against the single-process one.
    Saliency {
        #[command(flatten)]
        bus: BusArgs,
        /// Image files or folders.
        #[arg(long = "frames", required = true, num_args = 1..)]
        frames: Vec<PathBuf>,
        /// Send each frame this many times (for timing).
        #[arg(long, default_value_t = 1)]
        repeat: u64,
        /// Send a frame again after this long without every sub-channel.
        #[arg(long, default_value_t = 500)]
        retry_ms: u64,
        /// Fail when a sub-channel has not come after this long.
        #[arg(long, default_value_t = 10000)]
        timeout_ms: u64,
        /// `SaliencyParams` (JSON; the same file on the master and every worker).
        #[command(flatten)]
        params: ParamsArg,
    },
    /// Echoes benchmark payloads (for `ping`).
    Pong {
        #[command(flatten)]
        bus: BusArgs,
    },
    /// Measures per-hop latency and throughput against a `pong` node.
    Ping {
        #[command(flatten)]
        bus: BusArgs,
        /// What to send.
        #[arg(long, value_enum, default_value = "scan")]
        payload: nodes::PingPayload,
        /// Messages to send.
        #[arg(long, default_value_t = 200)]
        count: u64,
        /// Messages per second.
        #[arg(long, default_value_t = 100.0)]
        rate: f64,
    },
}

/// Runs one node until it finishes or is killed.
pub(crate) fn run_node(args: NodeArgs) -> Result<ExitCode, CliError> {
    let ok = |()| ExitCode::SUCCESS;
    match args.role {
        Role::Router { bus, seconds } => nodes::router(&bus, seconds).map(ok),
        Role::Camera {
            bus,
            frames,
            rate,
            repeat,
            count,
        } => nodes::camera(&bus, &frames, rate, repeat, count).map(ok),
        Role::Frontend { bus, count, params } => {
            let p = params.load(beobot_vision::pipeline::PipelineParams::default())?;
            p.validate().map_err(CliError::plain)?;
            nodes::frontend(&bus, &p, count).map(ok)
        }
        Role::Road { bus, count, params } => {
            let user = params.params.as_deref().map(read_value).transpose()?;
            nodes::road(&bus, user, count).map(ok)
        }
        Role::Landmarks {
            bus,
            db,
            shards,
            serve,
            name,
            params,
        } => {
            // Read so that a bad file stops the worker before it joins the bus, and so that
            // one file serves the whole search; the early-exit rules run on the searcher.
            node_params::search_params(&params)?;
            nodes::landmarks(&bus, &db, shards, &serve, &name).map(ok)
        }
        Role::Search {
            bus,
            db,
            shards,
            searches,
            timeout_ms,
            block,
            params,
        } => {
            let p = node_params::search_params(&params)?;
            nodes::search(&bus, &db, shards, searches, timeout_ms, block, &p).map(|all_equal| {
                if all_equal {
                    ExitCode::SUCCESS
                } else {
                    ExitCode::FAILURE
                }
            })
        }
        Role::Localizer {
            bus,
            map,
            start,
            count,
            params,
            episode,
            workers,
        } => {
            if episode.given() {
                if episode.drive == nodes::Drive::CmdVel {
                    return Err(CliError::plain(
                        "localizer: with --drive cmd-vel the sim gives the planner its ground \
                         truth on `pose` (sim --ground-truth); our localizer runs in the lockstep \
                         drive",
                    ));
                }
                no_node_params(&params, "localizer")?;
                if workers.landmark_shards.is_some() {
                    return Err(CliError::plain(
                        "localizer: a sim's episode brings its own landmark matches: no \
                         --landmark-shards with --world/--builtin",
                    ));
                }
                return nodes::localizer_sim(&bus, &episode).map(ok);
            }
            let p = params.load(node_params::LocalizerParams::default())?;
            nodes::localizer(&bus, map.as_deref(), start, &p, count, &workers).map(ok)
        }
        Role::Navigator {
            bus,
            map,
            legs,
            count,
            params,
            episode,
        } => {
            if episode.given() && episode.drive == nodes::Drive::CmdVel {
                // A sim's world on the ROS-shaped topics: its map, route and navigator
                // parameters, stepped on each scan.
                let (world, config) = episode.load()?;
                let spec = world.route(&config.route).map_err(CliError::plain)?;
                let legs = world.route_legs(spec).map_err(CliError::plain)?;
                let p = params.load(config.navigator.clone())?;
                return nodes::navigator(&bus, &world.map, &legs, &p, count, nodes::Trigger::Scan)
                    .map(ok);
            }
            if episode.given() {
                no_node_params(&params, "navigator")?;
                return nodes::navigator_sim(&bus, &episode).map(ok);
            }
            let p = params.load(node_params::NavigatorParams::default())?;
            let (map, legs) = nodes::route_of(map.as_deref(), legs.as_deref())?;
            nodes::navigator(&bus, &map, &legs, &p, count, nodes::Trigger::ScanAndPose).map(ok)
        }
        Role::Motor {
            bus,
            out,
            count,
            params,
        } => {
            let p = params.load(node_params::MotorParams::default())?;
            p.validate()?;
            nodes::motor(&bus, out.as_deref(), &p, count).map(ok)
        }
        Role::Sim {
            bus,
            episode,
            log,
            rate,
            count,
            retry_ms,
            timeout_ms,
            ground_truth,
        } => match log {
            Some(log) => nodes::sim_replay(&bus, &log, rate, count).map(ok),
            None if episode.given() && episode.drive == nodes::Drive::CmdVel => nodes::sim_cmd_vel(
                &bus,
                &episode,
                rate,
                count,
                ground_truth,
                std::time::Duration::from_millis(timeout_ms.max(1)),
            )
            .map(ok),
            None if episode.given() => nodes::sim_world(
                &bus,
                &episode,
                nodes::Lockstep {
                    retry: std::time::Duration::from_millis(retry_ms.max(1)),
                    timeout: std::time::Duration::from_millis(timeout_ms.max(1)),
                },
            )
            .map(ok),
            None => Err(CliError::plain(
                "sim: --builtin NAME or --world FILE (a beobot-sim world), or --log FILE",
            )),
        },
        Role::SaliencyWorker {
            bus,
            channels,
            name,
            count,
            params,
        } => {
            let p = node_params::saliency_params(&params)?;
            let list = nodes::saliency::parse_channels(&channels, &p)?;
            nodes::saliency::worker(&bus, &p, &list, &name, count).map(ok)
        }
        Role::Saliency {
            bus,
            frames,
            repeat,
            retry_ms,
            timeout_ms,
            params,
        } => {
            let p = node_params::saliency_params(&params)?;
            let ms = |v: u64| std::time::Duration::from_millis(v.max(1));
            nodes::saliency::master(&bus, &p, &frames, repeat, ms(retry_ms), ms(timeout_ms)).map(
                |all_equal| {
                    if all_equal {
                        ExitCode::SUCCESS
                    } else {
                        ExitCode::FAILURE
                    }
                },
            )
        }
        Role::Pong { bus } => nodes::pong(&bus).map(ok),
        Role::Ping {
            bus,
            payload,
            count,
            rate,
        } => nodes::ping(&bus, payload, count, rate).map(ok),
    }
}

/// In lockstep mode the episode's parameters (`--episode-params`) configure the robot.
fn no_node_params(params: &ParamsArg, role: &str) -> Result<(), CliError> {
    match &params.params {
        Some(_) => Err(CliError::plain(format!(
            "{role}: --params does not apply with --world/--builtin; the episode's \
             --episode-params (the file of `beobot params simulate`) sets the robot's parameters"
        ))),
        None => Ok(()),
    }
}

fn parse_location(s: &str) -> Result<(usize, f64), String> {
    let (a, b) = s
        .split_once(',')
        .ok_or_else(|| format!("{s:?}: expected SEGMENT,FRACTION"))?;
    let seg = a
        .trim()
        .parse()
        .map_err(|_| format!("{a:?}: not a segment number"))?;
    let frac: f64 = b
        .trim()
        .parse()
        .map_err(|_| format!("{b:?}: not a fraction"))?;
    if !(0.0..=1.0).contains(&frac) {
        return Err(format!("fraction {frac} is not within [0, 1]"));
    }
    Ok((seg, frac))
}
