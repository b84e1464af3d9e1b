//! A* on the MovingAI street map (all scenarios of Berlin_0_256) against the `pathfinding`
//! crate's A* with the same 8-connected, no-corner-cutting step rule, and the per-frame local
//! planning of dissertation 5.2.2.3 on the 64x64 local map.

use beobot_map::grid::LaserScan;
use beobot_map::local_grid::{LocalGrid, LocalGridParams};
use beobot_map::movingai::{MovingAiMap, Scenario, parse_scenarios};
use beobot_nav::astar::{AstarParams, AstarSearch};
use beobot_nav::dwa::Velocity;
use beobot_nav::local_planning::{LocalPlanInput, LocalPlanParams, plan_local};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::Isometry2;
use std::hint::black_box;

fn street_map() -> (MovingAiMap, Vec<Scenario>) {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../testdata/planning/");
    let map = MovingAiMap::parse(
        &std::fs::read_to_string(format!("{dir}Berlin_0_256.map")).expect("map"),
    )
    .expect("parse map");
    let scens = parse_scenarios(
        &std::fs::read_to_string(format!("{dir}Berlin_0_256.map.scen")).expect("scen"),
    )
    .expect("parse scen");
    (map, scens)
}

/// `pathfinding`'s A* with integer octile costs (1 = 10 000, √2 ≈ 14 142) and the MovingAI
/// corner rule, written as a user of that crate would.
fn pathfinding_astar(map: &MovingAiMap, s: (usize, usize), g: (usize, usize)) -> Option<u64> {
    let (w, h) = (map.width as i64, map.height as i64);
    let free = |x: i64, y: i64| {
        x >= 0 && y >= 0 && x < w && y < h && map.tiles[(y * w + x) as usize].is_passable()
    };
    pathfinding::prelude::astar(
        &(s.0 as i64, s.1 as i64),
        |&(x, y)| {
            let mut v = Vec::with_capacity(8);
            for dy in -1..=1i64 {
                for dx in -1..=1i64 {
                    if (dx, dy) == (0, 0) || !free(x + dx, y + dy) {
                        continue;
                    }
                    if dx != 0 && dy != 0 {
                        if free(x + dx, y) && free(x, y + dy) {
                            v.push(((x + dx, y + dy), 14_142u64));
                        }
                    } else {
                        v.push(((x + dx, y + dy), 10_000u64));
                    }
                }
            }
            v
        },
        |&(x, y)| {
            let dx = (x - g.0 as i64).unsigned_abs();
            let dy = (y - g.1 as i64).unsigned_abs();
            10_000 * dx.max(dy) + 4_142 * dx.min(dy)
        },
        |&(x, y)| (x as usize, y as usize) == g,
    )
    .map(|(_, c)| c)
}

fn astar_street(c: &mut Criterion) {
    let (map, scens) = street_map();
    let mut group = c.benchmark_group("astar_berlin_256_all_scenarios");
    group.throughput(Throughput::Elements(scens.len() as u64));
    group.sample_size(10);
    group.bench_function("beobot", |b| {
        let mut search = AstarSearch::new();
        let params = AstarParams::default();
        b.iter(|| {
            let mut total = 0.0;
            for s in &scens {
                total += search
                    .find(&map, s.start, s.goal, &params)
                    .map_or(0.0, |p| p.cost);
            }
            black_box(total)
        });
    });
    group.bench_function("pathfinding", |b| {
        b.iter(|| {
            let mut total = 0u64;
            for s in &scens {
                total += pathfinding_astar(&map, s.start, s.goal).unwrap_or(0);
            }
            black_box(total)
        });
    });
    group.finish();
}

/// A 181-beam scan of a corridor with walls `half_width` meters either side and a box of
/// 0.6 m side 3 m ahead, slightly left of center.
fn corridor_with_box(half_width: f32) -> LaserScan {
    let ranges: Vec<f32> = (0..181)
        .map(|i| {
            let a = (i as f32 - 90.0).to_radians();
            let wall = if a.sin().abs() > 1e-3 {
                (half_width / a.sin().abs()).min(30.0)
            } else {
                30.0
            };
            // Box face at x = 3.0 m spanning y in [-0.1, 0.5].
            let (c, s) = (a.cos(), a.sin());
            let box_hit = if c > 1e-3 {
                let t = 3.0 / c;
                let y = t * s;
                ((-0.1..=0.5).contains(&y)).then_some(t)
            } else {
                None
            };
            box_hit.map_or(wall, |t| t.min(wall))
        })
        .collect();
    LaserScan::evenly_spaced(
        ranges,
        -std::f32::consts::FRAC_PI_2,
        1f32.to_radians(),
        0.03,
        30.0,
    )
}

fn local_plan(c: &mut Criterion) {
    let scan = corridor_with_box(1.5);
    let obstacles = scan.points();
    let params = LocalPlanParams::default();
    let mut group = c.benchmark_group("local_plan_64x64");
    // Previous frame's path, for the eq. 5.9 bias.
    let mut grid = LocalGrid::new(&LocalGridParams::default()).expect("grid");
    grid.update_from_scan(&scan, &Isometry2::identity())
        .expect("scan");
    let mut search = AstarSearch::new();
    let first = plan_local(
        &LocalPlanInput {
            grid: &grid,
            obstacles: &obstacles,
            goal: grid.border_goal(0.0),
            previous_path: &[],
            velocity: Velocity::new(0.5, 0.0),
            heading_offset_rad: 0.0,
        },
        &params,
        &mut search,
    )
    .expect("plan");
    group.bench_function("grid_update_from_scan", |b| {
        b.iter(|| {
            let mut g = LocalGrid::new(&LocalGridParams::default()).expect("grid");
            g.update_from_scan(black_box(&scan), &Isometry2::identity())
                .expect("scan");
            black_box(g)
        });
    });
    group.bench_function("blur_astar_band_dwa", |b| {
        b.iter(|| {
            let input = LocalPlanInput {
                grid: &grid,
                obstacles: &obstacles,
                goal: grid.border_goal(0.0),
                previous_path: &first.path_cells,
                velocity: Velocity::new(0.5, 0.0),
                heading_offset_rad: 0.0,
            };
            black_box(plan_local(&input, &params, &mut search).expect("plan"))
        });
    });
    group.finish();
}

criterion_group!(benches, astar_street, local_plan);
criterion_main!(benches);
