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
    },
    /// The local grid and local planner on each scan (`cmd_vel`, `grid`, `path`).
    Navigator {
        #[command(flatten)]
        bus: BusArgs,
        /// Stop after this many scans.
        #[arg(long)]
        count: Option<u64>,
        #[command(flatten)]
        params: ParamsArg,
    },
    /// Sabertooth packets for the BeoPilot's two motors from each `cmd_vel`.
    Motor {
        #[command(flatten)]
        bus: BusArgs,
        /// Append the packets to this file or serial device.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Stop after this many commands.
        #[arg(long)]
        count: Option<u64>,
    },
    /// Replays a CARMEN laser log as `scan` and `odometry`.
    Sim {
        #[command(flatten)]
        bus: BusArgs,
        /// The log (`.log` or `.log.gz`).
        #[arg(long)]
        log: PathBuf,
        /// Scans per second.
        #[arg(long, default_value_t = 10.0)]
        rate: f64,
        /// Stop after this many scans.
        #[arg(long)]
        count: Option<u64>,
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
        } => nodes::landmarks(&bus, &db, shards, &serve, &name).map(ok),
        Role::Search {
            bus,
            db,
            shards,
            searches,
            timeout_ms,
            block,
        } => nodes::search(&bus, &db, shards, searches, timeout_ms, block).map(|all_equal| {
            if all_equal {
                ExitCode::SUCCESS
            } else {
                ExitCode::FAILURE
            }
        }),
        Role::Localizer {
            bus,
            map,
            start,
            count,
            params,
        } => {
            let p = params.load(node_params::LocalizerParams::default())?;
            nodes::localizer(&bus, map.as_deref(), start, &p, count).map(ok)
        }
        Role::Navigator { bus, count, params } => {
            let p = params.load(node_params::NavigatorParams::default())?;
            nodes::navigator(&bus, &p, count).map(ok)
        }
        Role::Motor { bus, out, count } => nodes::motor(&bus, out.as_deref(), count).map(ok),
        Role::Sim {
            bus,
            log,
            rate,
            count,
        } => nodes::sim_replay(&bus, &log, rate, count).map(ok),
        Role::Pong { bus } => nodes::pong(&bus).map(ok),
        Role::Ping {
            bus,
            payload,
            count,
            rate,
        } => nodes::ping(&bus, payload, count, rate).map(ok),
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
