//! `beobot demo [--out DIR] [--assets DIR] [--params FILE.json]`: the README's run command. Runs, on the sample
//! data in `examples/assets/` (see its SOURCES.md), the per-frame perception pipeline, A* on a
//! MovingAI map, and a decode of a real laser capture, plus one simulated route, then writes
//! `DIR/report.html` with the overlays, timings, the planned path and the scan plot.
//!
//! The samples are read at run time, never compiled into the binary: some are for research
//! use only (CamVid, the MovingAI maps) and one is LGPL (the HokuyoAIST capture), so an
//! installed `beobot` carries none of them. Without them a section says what is missing and
//! how to get it, and the rest of the report is still written.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use beobot_map::movingai::{MovingAiMap, Tile, parse_scenarios};
use beobot_nav::astar::AstarSearch;
use image::{Rgb, RgbImage};

use beobot_hw::scip::{Range, ReplyBody, ScanGeometry, ScipFramer};
use beobot_hw::stream::decode_all;

use crate::cmd::pipeline::{Timings, frame};
use crate::cmd::{plan, simulate};
use crate::common::CliError;
use crate::params::ParamsArg;
use crate::report::{Block, Section, render, svg_points};
use beobot_vision::pipeline::{Pipeline, PipelineParams};

/// Arguments of `beobot demo`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// Folder for the report and its images.
    #[arg(long, default_value = "beobot-out")]
    out: PathBuf,
    /// Folder of the sample data (default: `examples/assets` of the checkout).
    #[arg(long)]
    assets: Option<PathBuf>,
    #[command(flatten)]
    params: ParamsArg,
}

/// The parameters of the demo's sections (`beobot params demo`): the same objects
/// `beobot params pipeline`, `plan` and `simulate` print, so a file tuned for one of those
/// subcommands can be pasted in.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub(crate) struct Params {
    /// The perception section.
    pub(crate) pipeline: PipelineParams,
    /// The planning section.
    pub(crate) plan: plan::Params,
    /// The simulated route.
    pub(crate) simulate: simulate::Params,
}

/// Frames in the steady-state timing loop of the pipeline section (the first pass is dropped).
const STEADY_FRAMES: usize = 40;
/// Four CamVid frames in sequence order (`frames/NAME.jpg` under the assets folder).
const FRAMES: [&str; 4] = [
    "Seq05VD_f03420",
    "Seq05VD_f03900",
    "Seq05VD_f04380",
    "Seq05VD_f04860",
];

/// The assets folder: `--assets`, else `examples/assets` under the working directory (a
/// checkout), else the one next to the sources this binary was built from, if still there.
fn assets_dir(arg: Option<&Path>) -> PathBuf {
    if let Some(a) = arg {
        return a.to_path_buf();
    }
    let local = PathBuf::from("examples/assets");
    if local.is_dir() {
        return local;
    }
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets")
}

/// Reads one sample file, or says what is missing (the section is then skipped).
fn read_asset(assets: &Path, name: &str) -> Result<Vec<u8>, String> {
    let path = assets.join(name);
    std::fs::read(&path).map_err(|e| {
        format!(
            "skipped: sample data {} not readable ({e}). The samples are not installed with \
             `beobot` (their licences do not allow it); run the demo from a checkout of the \
             repository or pass `--assets <checkout>/examples/assets`.",
            path.display()
        )
    })
}

/// A section that only says why it was skipped.
fn skipped(title: &str, why: String) -> Section {
    eprintln!("demo: {title}: {why}");
    Section {
        title: title.into(),
        blocks: vec![Block::Text(why)],
    }
}

/// Runs the subcommand.
pub(crate) fn run(args: Args) -> Result<ExitCode, CliError> {
    std::fs::create_dir_all(&args.out).map_err(|e| CliError::at(&args.out, e))?;
    let assets = assets_dir(args.assets.as_deref());
    let params = args.params.load(Params::default())?;
    let sections = vec![
        pipeline_section(&args.out, &assets, &params.pipeline)?,
        plan_section(&args.out, &assets, &params.plan)?,
        laser_section(&assets)?,
        simulation_section(&params.simulate)?,
    ];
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

/// The chapter-5 perception on the bundled frames: overlays and per-stage timings.
fn pipeline_section(
    dir: &Path,
    assets: &Path,
    params: &PipelineParams,
) -> Result<Section, CliError> {
    const TITLE: &str = "Perception pipeline";
    let mut bytes = Vec::new();
    for name in FRAMES {
        match read_asset(assets, &format!("frames/{name}.jpg")) {
            Ok(b) => bytes.push(b),
            Err(why) => return Ok(skipped(TITLE, why)),
        }
    }
    let frames_dir = dir.join("frames");
    std::fs::create_dir_all(&frames_dir).map_err(|e| CliError::at(&frames_dir, e))?;
    let mut pipeline = Pipeline::new(params.clone()).map_err(CliError::plain)?;
    let mut blocks = vec![Block::Text(
        "Per frame: the localisation front end (saliency, gist, salient regions; green boxes, \
         yellow points, the most salient boxed) on a 160x120 copy, the Canny/Hough road \
         recognizer with its line tracker (red boundaries, cyan VP, yellow center tick) on the \
         320x240 frame, and the chapter-4 fused road estimator (magenta center tick)."
            .into(),
    )];
    let mut rows = Vec::new();
    let mut sum = Timings::default();
    let ms = |v: f64| format!("{v:.2}");
    // Decoded once: the cold pass and the steady-state loop below share them.
    let decoded: Vec<RgbImage> = FRAMES
        .iter()
        .zip(&bytes)
        .map(|(name, bytes)| {
            let asset = assets.join(format!("frames/{name}.jpg"));
            image::load_from_memory(bytes)
                .map(|i| i.to_rgb8())
                .map_err(|e| CliError::at(&asset, e))
        })
        .collect::<Result<_, _>>()?;
    for (name, img) in FRAMES.iter().zip(&decoded) {
        let file = format!("frames/{name}.png");
        let rec = frame(&mut pipeline, name, img, Some(&dir.join(&file)))?;
        let t = rec.timings_ms;
        for (acc, v) in [
            (&mut sum.resize, t.resize),
            (&mut sum.front_end, t.front_end),
            (&mut sum.road_hough, t.road_hough),
            (&mut sum.road_fused, t.road_fused),
            (&mut sum.overlay, t.overlay),
        ] {
            *acc += v;
        }
        rows.push(vec![
            name.to_string(),
            ms(t.resize),
            ms(t.front_end),
            ms(t.road_hough),
            ms(t.front_end + t.road_hough),
            ms(t.road_fused),
            ms(rec.millis),
        ]);
        blocks.push(Block::Image {
            file,
            caption: format!(
                "{name}: {} salient regions, VP {}, heading {}",
                rec.regions.len(),
                rec.vp
                    .map_or("none".into(), |v| format!("({:.0}, {:.0})", v[0], v[1])),
                rec.heading_deg
                    .map_or("none".into(), |h| format!("{h:.1}°"))
            ),
        });
    }
    let n = FRAMES.len() as f64;
    rows.push(vec![
        "mean".into(),
        ms(sum.resize / n),
        ms(sum.front_end / n),
        ms(sum.road_hough / n),
        ms((sum.front_end + sum.road_hough) / n),
        ms(sum.road_fused / n),
        ms((sum.resize + sum.front_end + sum.road_hough + sum.road_fused + sum.overlay) / n),
    ]);
    blocks.push(Block::Table(
        [
            "frame",
            "resize ms",
            "front end ms",
            "Hough road ms",
            "front end + Hough ms",
            "fused road (ch. 4) ms",
            "total ms",
        ]
        .map(String::from)
        .to_vec(),
        rows,
    ));
    // The table above is one cold pass (first-touch allocations, empty caches, a fresh
    // tracker). Steady state: the frames again as a 40-frame sequence, without overlays.
    let mut warm = Pipeline::new(PipelineParams {
        fused: false,
        ..params.clone()
    })
    .map_err(CliError::plain)?;
    let mut per_frame = Vec::new();
    for k in 0..STEADY_FRAMES {
        let name = FRAMES[k % FRAMES.len()];
        let rec = frame(&mut warm, name, &decoded[k % FRAMES.len()], None)?;
        if k >= FRAMES.len() {
            per_frame.push(rec.timings_ms.front_end + rec.timings_ms.road_hough);
        }
    }
    per_frame.sort_by(f64::total_cmp);
    let mean = per_frame.iter().sum::<f64>() / per_frame.len().max(1) as f64;
    let median = per_frame
        .get(per_frame.len() / 2)
        .copied()
        .unwrap_or(f64::NAN);
    blocks.push(Block::Text(format!(
        "Saliency + gist + Hough road recognition: {:.2} ms per frame in the cold pass above; \
         steady state over frames {}-{} of a {STEADY_FRAMES}-frame loop of the same four \
         frames: mean {mean:.2} ms, median {median:.2} ms (one core).",
        (sum.front_end + sum.road_hough) / n,
        FRAMES.len() + 1,
        STEADY_FRAMES,
    )));
    Ok(Section {
        title: TITLE.into(),
        blocks,
    })
}

/// Decodes the bundled UTM-30LX session and plots its scan.
fn laser_section(assets: &Path) -> Result<Section, CliError> {
    const NAME: &str = "example_utm_30lx.rx.bin";
    let capture = match read_asset(assets, NAME) {
        Ok(b) => b,
        Err(why) => return Ok(skipped("Device decoding", why)),
    };
    let asset = assets.join(NAME);
    let asset = asset.as_path();
    let (replies, stats) = decode_all(ScipFramer::default(), &capture);
    let geometry = replies
        .iter()
        .find(|r| r.echo == "PP")
        .and_then(|r| ScanGeometry::from_reply(r).ok())
        .unwrap_or(ScanGeometry::UTM_30LX);
    let scan = replies.iter().find_map(|r| match &r.body {
        ReplyBody::Scan(s) => Some(s),
        _ => None,
    });
    let Some(scan) = scan else {
        return Err(CliError::at(asset, "no scan in the bundled capture"));
    };
    let readings = scan
        .readings(&geometry)
        .map_err(|e| CliError::at(asset, e))?;
    let points: Vec<(f64, f64)> = readings
        .iter()
        .filter_map(|r| match r.range {
            Range::Meters(m) => Some((
                f64::from(m) * f64::from(r.angle_rad).cos(),
                f64::from(m) * f64::from(r.angle_rad).sin(),
            )),
            _ => None,
        })
        .collect();
    let errors = readings.len() - points.len();
    Ok(Section {
        title: "Device decoding".into(),
        blocks: vec![
            Block::Text(format!(
                "Hokuyo UTM-30LX capture ({} bytes): {} SCIP replies, {} bad checksums, {} \
                 truncated, {} bytes skipped; the scan has {} steps, {} valid ranges and {} \
                 error codes.",
                capture.len(),
                stats.messages,
                stats.bad_checksum,
                stats.truncated,
                stats.skipped_bytes,
                readings.len(),
                points.len(),
                errors
            )),
            Block::Svg {
                svg: svg_points(&points, 420.0, false),
                caption: "The decoded scan in the sensor frame, meters: forward (x) to the \
                          right, left (y) up; blue dot = sensor."
                    .into(),
            },
        ],
    })
}

/// One simulated route (beobot-sim's short test world, low crowd): the trajectory colored
/// by localization error and the episode's figures.
fn simulation_section(params: &simulate::Params) -> Result<Section, CliError> {
    let world = beobot_sim::builtin::short_world();
    let cfg = params.config("short", 1, "low");
    let ep = beobot_sim::episode::run_episode(&world, &cfg).map_err(CliError::plain)?;
    let s = &ep.summary;
    let f = |v: Option<f64>| v.map_or_else(|| "-".to_string(), |x| format!("{x:.2}"));
    Ok(Section {
        title: "Simulated route".into(),
        blocks: vec![
            Block::Text(format!(
                "beobot-sim, world {} route {} (seed {}, {} crowd): reached {}, {} collisions, \
                 {} interventions, {:.1} m in {:.1} s simulated ({:.2} s wall).",
                s.world,
                s.route,
                s.seed,
                s.crowd,
                s.reached,
                s.collisions,
                s.interventions,
                s.distance_m,
                s.sim_s,
                s.wall_s
            )),
            Block::Table(
                vec![
                    "loc. error median (m)".into(),
                    "loc. error p95 (m)".into(),
                    "lateral deviation median (m)".into(),
                ],
                vec![vec![
                    f(s.loc_error_median_m),
                    f(s.loc_error_p95_m),
                    f(s.lateral_median_m),
                ]],
            ),
            Block::Svg {
                svg: beobot_sim::plot::trajectory_svg(&world, &ep.trajectory),
                caption: "The driven path colored by localization error (as Fig. 5.18): green \
                          0 m, yellow 1 m, red 2 m or more; grey walls, blue map edges."
                    .into(),
            },
        ],
    })
}

/// A* on the bundled Dragon Age arena map: every scenario timed, the longest one drawn.
fn plan_section(dir: &Path, assets: &Path, params: &plan::Params) -> Result<Section, CliError> {
    const TITLE: &str = "Planning";
    let text =
        |name: &str| read_asset(assets, name).map(|b| String::from_utf8_lossy(&b).into_owned());
    let (map_text, scen_text) = match (text("arena.map"), text("arena.map.scen")) {
        (Ok(m), Ok(s)) => (m, s),
        (Err(why), _) | (_, Err(why)) => return Ok(skipped(TITLE, why)),
    };
    let asset = assets.join("arena.map");
    let asset = asset.as_path();
    let map = MovingAiMap::parse(&map_text).map_err(|e| CliError::at(asset, e))?;
    let scens = parse_scenarios(&scen_text).map_err(|e| CliError::at(asset, e))?;
    let mut search = AstarSearch::new();
    let (mut solved, mut exact, mut micros) = (0, 0, 0.0);
    let mut longest = None;
    for s in &scens {
        let t = Instant::now();
        let r = search.find(&map, s.start, s.goal, params);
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
            fill_cell(
                &mut img,
                (i % map.width) as u32,
                (i / map.width) as u32,
                scale,
                c,
            );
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
        title: TITLE.into(),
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
