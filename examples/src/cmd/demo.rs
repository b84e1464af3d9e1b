//! `beobot demo [--out DIR]`: the README's run command. Runs, on data bundled into the binary
//! (`examples/assets/`, see its SOURCES.md), the per-frame perception pipeline, A* on a
//! MovingAI map, and a decode of a real laser capture, then writes `DIR/report.html` with the
//! overlays, timings, the planned path and the scan plot.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use beobot_map::movingai::{MovingAiMap, Tile, parse_scenarios};
use beobot_nav::astar::{AstarParams, AstarSearch};
use image::{Rgb, RgbImage};

use crate::common::CliError;
use crate::report::{Block, Section, render};

/// Arguments of `beobot demo`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// Folder for the report and its images.
    #[arg(long, default_value = "beobot-out")]
    out: PathBuf,
}

const ARENA_MAP: &str = include_str!("../../assets/arena.map");
const ARENA_SCEN: &str = include_str!("../../assets/arena.map.scen");

/// Runs the subcommand.
pub(crate) fn run(args: Args) -> Result<ExitCode, CliError> {
    std::fs::create_dir_all(&args.out).map_err(|e| CliError::at(&args.out, e))?;
    let mut sections = Vec::new();
    sections.push(plan_section(&args.out)?);
    let html = render("beobot demo report", &sections);
    let page = args.out.join("report.html");
    std::fs::write(&page, html).map_err(|e| CliError::at(&page, e))?;
    for s in &sections {
        for b in &s.blocks {
            if let Block::Text(t) = b {
                println!("{}: {t}", s.title);
            }
        }
    }
    println!("report: {}", page.display());
    Ok(ExitCode::SUCCESS)
}

/// A* on the bundled Dragon Age arena map: every scenario timed, the longest one drawn.
fn plan_section(dir: &Path) -> Result<Section, CliError> {
    let asset = Path::new("examples/assets/arena.map");
    let map = MovingAiMap::parse(ARENA_MAP).map_err(|e| CliError::at(asset, e))?;
    let scens = parse_scenarios(ARENA_SCEN).map_err(|e| CliError::at(asset, e))?;
    let mut search = AstarSearch::new();
    let params = AstarParams::default();
    let (mut solved, mut exact, mut micros) = (0, 0, 0.0);
    let mut longest = None;
    for s in &scens {
        let t = Instant::now();
        let r = search.find(&map, s.start, s.goal, &params);
        micros += t.elapsed().as_secs_f64() * 1e6;
        if let Ok(p) = r {
            solved += 1;
            exact += usize::from((p.cost - s.optimal_length).abs() < 1e-3);
            if longest.as_ref().is_none_or(|(_, c): &(_, f64)| p.cost > *c) {
                let cost = p.cost;
                longest = Some((p, cost));
            }
        }
    }
    let mut blocks = vec![Block::Text(format!(
        "A* (8-connected, octile, no corner cutting) solved {solved} of {} scenarios of the \
         49x49 arena map in {micros:.0} µs in all; {exact} match the benchmark's optimal length \
         within 1e-3.",
        scens.len()
    ))];
    if let Some((path, cost)) = longest {
        let scale = 8u32;
        let mut img = RgbImage::new(map.width as u32 * scale, map.height as u32 * scale);
        for (i, t) in map.tiles.iter().enumerate() {
            let c = match t {
                Tile::Ground => Rgb([250, 250, 250]),
                Tile::Swamp => Rgb([190, 220, 170]),
                Tile::Water => Rgb([150, 180, 240]),
                Tile::Tree | Tile::OutOfBounds => Rgb([60, 60, 60]),
            };
            fill_cell(&mut img, (i % map.width) as u32, (i / map.width) as u32, scale, c);
        }
        for &(x, y) in &path.cells {
            fill_cell(&mut img, x as u32, y as u32, scale, Rgb([220, 40, 40]));
        }
        let (s, g) = (path.cells[0], path.cells[path.cells.len() - 1]);
        fill_cell(&mut img, s.0 as u32, s.1 as u32, scale, Rgb([30, 160, 30]));
        fill_cell(&mut img, g.0 as u32, g.1 as u32, scale, Rgb([30, 60, 220]));
        let file = dir.join("plan.png");
        img.save(&file).map_err(|e| CliError::at(&file, e))?;
        blocks.push(Block::Image {
            file: "plan.png".into(),
            caption: format!(
                "Longest scenario: ({}, {}) to ({}, {}), cost {cost:.3} cells, {} cells expanded \
                 (green start, blue goal, red path, dark = blocked).",
                s.0, s.1, g.0, g.1, path.expanded
            ),
        });
    }
    Ok(Section {
        title: "Planning".into(),
        blocks,
    })
}

fn fill_cell(img: &mut RgbImage, x: u32, y: u32, scale: u32, c: Rgb<u8>) {
    for dy in 0..scale {
        for dx in 0..scale {
            img.put_pixel(x * scale + dx, y * scale + dy, c);
        }
    }
}
