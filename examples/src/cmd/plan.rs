//! `beobot plan --map FILE.map [--scen FILE.scen] [--out FILE.jsonl]`: A* (no corner cutting)
//! on a MovingAI map, one JSON record per scenario, then a summary record.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use beobot_map::movingai::{MovingAiErrorKind, MovingAiMap, Scenario, parse_scenarios};
use beobot_nav::astar::{AstarError, AstarParams, AstarSearch, DEFAULT_MAX_CELLS, GridPath};
use serde::Serialize;

use crate::common::{CliError, JsonLines};
use crate::input::read_text;
use crate::params::ParamsArg;

/// Arguments of `beobot plan`.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Input limits: regular map and scenario files of at most 256 MiB; maps of at most --max-cells cells; every scenario point inside the map (errors name the line)."
)]
pub(crate) struct Args {
    /// MovingAI `.map` file.
    #[arg(long)]
    map: PathBuf,
    /// MovingAI `.scen` file (default: the map's path with `.scen` appended, if it exists).
    #[arg(long)]
    scen: Option<PathBuf>,
    /// Write JSON Lines here instead of stdout.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Allow diagonal steps past blocked corners (the benchmarks' optimal lengths assume not);
    /// sets `corner_cutting: true` over the params.
    #[arg(long)]
    corner_cutting: bool,
    #[command(flatten)]
    params: ParamsArg,
    /// Refuse maps with more cells than this (width x height, checked from the header; A*
    /// keeps about 32 bytes a cell, and a full search of 2048x2048 takes seconds).
    #[arg(long = "max-cells", default_value_t = DEFAULT_MAX_CELLS, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=u64::from(u32::MAX - 1)))]
    max_cells: usize,
}

/// The parameters `beobot params plan` prints and `--params` reads.
pub(crate) type Params = AstarParams;

#[derive(Serialize)]
struct Record {
    start: [usize; 2],
    goal: [usize; 2],
    length: Option<f64>,
    expanded: usize,
    micros: f64,
    /// Why no path was found (A*'s error: start or goal blocked, unreachable, ...).
    #[serde(skip_serializing_if = "Option::is_none")]
    reason: Option<String>,
}

#[derive(Serialize)]
struct Summary {
    scenarios: usize,
    solved: usize,
    total_micros: f64,
}

/// Reads a MovingAI map of at most `max_cells` tiles (refused from its header).
pub(crate) fn read_map(path: &Path, max_cells: usize) -> Result<MovingAiMap, CliError> {
    let text = read_text(path)?;
    MovingAiMap::parse_with_limit(&text, max_cells).map_err(|e| {
        let hint = if matches!(e.kind, MovingAiErrorKind::TooLarge { .. }) {
            " (raise --max-cells)"
        } else {
            ""
        };
        CliError::at(path, format!("{e}{hint}"))
    })
}

pub(crate) fn read_scenarios(path: &Path) -> Result<Vec<Scenario>, CliError> {
    let text = read_text(path)?;
    parse_scenarios(&text).map_err(|e| CliError::at(path, e))
}

/// Solves one scenario, timing the search alone.
pub(crate) fn solve(
    search: &mut AstarSearch,
    map: &MovingAiMap,
    start: (usize, usize),
    goal: (usize, usize),
    params: &AstarParams,
) -> (Result<GridPath, AstarError>, f64) {
    let t = Instant::now();
    let r = search.find(map, start, goal, params);
    (r, t.elapsed().as_secs_f64() * 1e6)
}

/// Runs the subcommand.
pub(crate) fn run(args: Args) -> Result<ExitCode, CliError> {
    let map = read_map(&args.map, args.max_cells)?;
    let scen_path = args.scen.clone().or_else(|| {
        let p = PathBuf::from(format!("{}.scen", args.map.display()));
        p.exists().then_some(p)
    });
    let Some(scen_path) = scen_path else {
        return Err(CliError::at(
            &args.map,
            "no scenario file: pass --scen FILE.scen",
        ));
    };
    let scenarios = read_scenarios(&scen_path)?;
    for (i, s) in scenarios.iter().enumerate() {
        for (x, y) in [s.start, s.goal] {
            if x >= map.width || y >= map.height {
                return Err(CliError::at(
                    &scen_path,
                    format!(
                        "scenario {} (line {}): point ({x}, {y}) outside the {}x{} map",
                        i + 1,
                        s.line,
                        map.width,
                        map.height
                    ),
                ));
            }
        }
    }
    let mut params = args.params.load(Params::default())?;
    params.corner_cutting |= args.corner_cutting;
    let mut out = JsonLines::open(args.out.as_deref())?;
    let mut search = AstarSearch::with_max_cells(args.max_cells);
    let (mut solved, mut total) = (0, 0.0);
    for s in &scenarios {
        let (result, micros) = solve(&mut search, &map, s.start, s.goal, &params);
        total += micros;
        let (length, expanded, reason) = match result {
            Ok(p) => {
                solved += 1;
                (Some(p.cost), p.expanded, None)
            }
            Err(e) => {
                let expanded = match e {
                    AstarError::Unreachable { expanded } => expanded,
                    _ => 0,
                };
                (None, expanded, Some(e.to_string()))
            }
        };
        out.write(&Record {
            start: [s.start.0, s.start.1],
            goal: [s.goal.0, s.goal.1],
            length,
            expanded,
            micros,
            reason,
        })?;
    }
    out.write(&serde_json::json!({ "summary": Summary {
        scenarios: scenarios.len(),
        solved,
        total_micros: total,
    }}))?;
    out.finish()?;
    Ok(ExitCode::SUCCESS)
}
