//! `beobot simulate [--world FILE | --builtin NAME] [--route NAME] [--seed N] [--crowd low|high]
//! [--camera] [--steps FILE] [--plot FILE]`: drives the simulated robot along a route of a
//! world (beobot-sim) and prints one JSON summary per episode; `--list` prints the built-in
//! worlds, `--nd` runs the nearness-diagram test of Table 2.6.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use beobot_nav::navigator::NavigatorParams;
use beobot_sim::builtin;
use beobot_sim::camera::RenderParams;
use beobot_sim::episode::{EpisodeConfig, run_episode};
use beobot_sim::sensors::SensorParams;
use beobot_sim::world::World;
use serde::{Deserialize, Serialize};

use crate::common::{CliError, JsonLines};
use crate::input::read_text;
use crate::params::ParamsArg;

/// Arguments of `beobot simulate`.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Worlds: a JSON world file (format in beobot-sim's README) or a built-in one (--list names them). Without --route every route of the world is driven. Output: one JSON line per episode {world, route, seed, crowd, reached, collisions, interventions, distance_m, loc_error_median_m, loc_error_p95_m, lateral_median_m, sim_s, wall_s}."
)]
pub(crate) struct Args {
    /// A world file (JSON).
    #[arg(long, conflicts_with = "builtin")]
    world: Option<PathBuf>,
    /// A built-in world (default: the first one).
    #[arg(long)]
    builtin: Option<String>,
    /// The route to drive (default: every route of the world).
    #[arg(long)]
    route: Option<String>,
    /// RNG seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Crowd level.
    #[arg(long, default_value = "low", value_parser = ["low", "high"])]
    crowd: String,
    /// Camera mode: render the robot's 320x240 view each step and steer by the beobot-vision
    /// Hough road recognizer run on it instead of the abstract road sensor.
    #[arg(long)]
    camera: bool,
    /// Write the per-step records (JSON Lines) here.
    #[arg(long)]
    steps: Option<PathBuf>,
    /// Write the trajectory colored by localization error here (SVG).
    #[arg(long)]
    plot: Option<PathBuf>,
    /// List the built-in worlds and their routes.
    #[arg(long, conflicts_with_all = ["world", "nd"])]
    list: bool,
    /// Run the nearness-diagram test (9 configurations x 10 speeds).
    #[arg(long, conflicts_with = "world")]
    nd: bool,
    #[command(flatten)]
    params: ParamsArg,
}

/// The parameters `beobot params simulate` prints and `--params` reads: everything an
/// episode runs with but the route, seed and crowd (flags).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub(crate) struct Params {
    /// Control period, seconds (0.1: 10 Hz).
    pub(crate) dt_s: f64,
    /// Sensor noise.
    pub(crate) sensors: SensorParams,
    /// The navigator.
    pub(crate) navigator: NavigatorParams,
    /// σ of eq. 5.4's landmark likelihood, meters.
    pub(crate) landmark_sigma_m: f64,
    /// Particles.
    pub(crate) particles: usize,
    /// Give up after this many simulated seconds (`null`: 120 s plus the route at 0.2 m/s).
    pub(crate) max_time_s: Option<f64>,
    /// The rendered camera of `--camera` (size, field of view, height).
    pub(crate) camera: RenderParams,
}

impl Default for Params {
    fn default() -> Self {
        let c = EpisodeConfig::new("", 0, "low");
        Self {
            dt_s: c.dt_s,
            sensors: c.sensors,
            navigator: c.navigator,
            landmark_sigma_m: c.landmark_sigma_m,
            particles: c.particles,
            max_time_s: c.max_time_s,
            camera: RenderParams::default(),
        }
    }
}

impl Params {
    /// The episode configuration of `route` with these parameters.
    pub(crate) fn config(&self, route: &str, seed: u64, crowd: &str) -> EpisodeConfig {
        EpisodeConfig {
            dt_s: self.dt_s,
            sensors: self.sensors,
            navigator: self.navigator.clone(),
            landmark_sigma_m: self.landmark_sigma_m,
            particles: self.particles,
            max_time_s: self.max_time_s,
            ..EpisodeConfig::new(route, seed, crowd)
        }
    }
}

fn load(args: &Args) -> Result<World, CliError> {
    if let Some(path) = &args.world {
        let text = read_text(path)?;
        return World::from_json_str(&text).map_err(|e| CliError::at(path, e));
    }
    let name = args
        .builtin
        .clone()
        .unwrap_or_else(|| builtin::names()[0].to_string());
    builtin::world(&name).ok_or_else(|| {
        CliError::plain(format!(
            "unknown built-in world {name:?}; the built-in worlds are {:?}",
            builtin::names()
        ))
    })
}

/// Runs the subcommand.
pub(crate) fn run(args: Args) -> Result<ExitCode, CliError> {
    let mut out = JsonLines::open(None)?;
    if args.list {
        for name in builtin::names() {
            let w = builtin::world(name).ok_or_else(|| CliError::plain("built-in world"))?;
            let routes: Vec<&str> = w.routes.iter().map(|r| r.name.as_str()).collect();
            out.write(&serde_json::json!({ "world": name, "routes": routes }))?;
        }
        out.finish()?;
        return Ok(ExitCode::SUCCESS);
    }
    if args.nd {
        let runs = beobot_sim::nd_test::run_all().map_err(CliError::plain)?;
        for r in &runs {
            out.write(r)?;
        }
        let success = runs.iter().filter(|r| r.success).count();
        let collisions: u32 = runs.iter().map(|r| r.collisions).sum();
        out.write(&serde_json::json!({ "summary": {
            "runs": runs.len(), "success": success, "collisions": collisions
        }}))?;
        out.finish()?;
        return Ok(ExitCode::SUCCESS);
    }
    let world = load(&args)?;
    let routes: Vec<String> = match &args.route {
        Some(r) => {
            world.route(r).map_err(CliError::plain)?;
            vec![r.clone()]
        }
        None => world.routes.iter().map(|r| r.name.clone()).collect(),
    };
    let mut steps_out = match &args.steps {
        Some(p) => Some(std::io::BufWriter::new(
            std::fs::File::create(p).map_err(|e| CliError::output(Some(p), e))?,
        )),
        None => None,
    };
    let params = args.params.load(Params::default())?;
    let mut trajectories = Vec::new();
    for route in &routes {
        let mut cfg = params.config(route, args.seed, &args.crowd);
        cfg.record_steps = steps_out.is_some();
        cfg.camera = args.camera.then_some(params.camera);
        let ep = run_episode(&world, &cfg).map_err(CliError::plain)?;
        if let (Some(w), Some(p)) = (steps_out.as_mut(), args.steps.as_deref()) {
            for s in &ep.steps {
                serde_json::to_writer(&mut *w, s).map_err(|e| CliError::output(Some(p), e))?;
                w.write_all(b"\n")
                    .map_err(|e| CliError::output(Some(p), e))?;
            }
        }
        out.write(&ep.summary)?;
        trajectories.extend(ep.trajectory);
    }
    if let (Some(w), Some(p)) = (steps_out.as_mut(), args.steps.as_deref()) {
        w.flush().map_err(|e| CliError::output(Some(p), e))?;
    }
    if let Some(p) = &args.plot {
        std::fs::write(p, beobot_sim::plot::trajectory_svg(&world, &trajectories))
            .map_err(|e| CliError::output(Some(p), e))?;
    }
    out.finish()?;
    Ok(ExitCode::SUCCESS)
}
