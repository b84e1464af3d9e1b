//! Properties for hostile input (issue 18): the readers never panic on arbitrary bytes or on
//! strings built from their own token vocabulary and answer quickly; no public function
//! panics on extreme but representable parameters (0, negative, NaN, ±∞, 1e30, usize::MAX).

use std::time::{Duration, Instant};

use beobot_map::blur::{BlurParams, blurred};
use beobot_map::grid::{LaserScan, MAX_CELLS, OccupancyGrid};
use beobot_map::local_grid::{LocalGrid, LocalGridParams};
use beobot_map::movingai::{MovingAiMap, Tile, parse_scenarios};
use beobot_map::topological::{EdgeLocation, Location, TopologicalMap};
use nalgebra::{Isometry2, Point2, Vector2};
use proptest::prelude::*;
use proptest::sample::select;
use rand::SeedableRng;
use rand::rngs::StdRng;

const F32S: [f32; 16] = [
    0.0,
    -0.0,
    -1.0,
    1.0,
    0.15,
    0.5,
    3.0,
    f32::NAN,
    f32::INFINITY,
    f32::NEG_INFINITY,
    1e30,
    -1e30,
    f32::MAX,
    f32::MIN,
    f32::MIN_POSITIVE,
    1e-45,
];
const F64S: [f64; 15] = [
    0.0,
    -0.0,
    -1.0,
    0.5,
    1.0,
    7.5,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    1e30,
    -1e30,
    1e12,
    f64::MAX,
    f64::MIN,
    f64::MIN_POSITIVE,
];
// Products are either at most 64 × 64 or beyond MAX_CELLS: nothing big gets allocated.
const SIZES: [usize; 9] = [0, 1, 2, 3, 64, usize::MAX, 1 << 32, MAX_CELLS + 1, 1 << 40];
const INDICES: [usize; 8] = [0, 1, 2, 3, 4, 63, 64, usize::MAX];
const I32S: [i32; 6] = [0, -1, 1, 64, i32::MIN, i32::MAX];

// Ordinary values often enough that the valid paths are reached too.
fn f32x() -> impl Strategy<Value = f32> {
    prop_oneof![3 => select(&F32S[..]), 1 => any::<f32>(), 3 => -10.0f32..10.0]
}

fn f64x() -> impl Strategy<Value = f64> {
    prop_oneof![3 => select(&F64S[..]), 1 => any::<f64>(), 3 => -50.0f64..50.0]
}

fn size() -> impl Strategy<Value = usize> {
    prop_oneof![select(&SIZES[..]), 1usize..9]
}

fn positive_res() -> impl Strategy<Value = f32> {
    prop_oneof![f32x(), 0.01f32..2.0]
}

const NUMS: &[&str] = &[
    "0",
    "1",
    "2",
    "3",
    "10",
    "-3.5",
    "0.15",
    "1e7",
    "1e39",
    "-1e38",
    "NaN",
    "1e-300",
    "18446744073709551615",
    "-1",
    "4294967296",
    "null",
    "\"1\"",
];

/// JSON of the given shape from extreme number tokens, then cut or spliced with a token.
fn json_doc(
    shape: fn(&[&str]) -> String,
    cut: usize,
    splice: &'static str,
    mode: u8,
    nums: &[&str],
) -> String {
    let mut t = shape(nums);
    let at = cut % (t.len() + 1);
    let at = (0..=at).rev().find(|&i| t.is_char_boundary(i)).unwrap_or(0);
    match mode % 4 {
        0 => t.truncate(at),
        1 => t.insert_str(at, splice),
        _ => {}
    }
    t
}

// Tokens 0..6 are coordinates, 6.. indices (see `nums`).
fn topo_shape(n: &[&str]) -> String {
    let g = |i: usize| n[i % n.len()];
    format!(
        r#"{{"nodes":[[{},{}],[{},{}],[{},{}]],"edges":[{{"from":{},"to":{}}},{{"from":{},"to":{}}}],"segments":[[{}],[{},{}]]}}"#,
        g(0),
        g(1),
        g(2),
        g(3),
        g(4),
        g(5),
        g(6),
        g(7),
        g(8),
        g(9),
        g(10),
        g(11),
        g(12)
    )
}

fn grid_shape(n: &[&str]) -> String {
    let g = |i: usize| n[i % n.len()];
    format!(
        r#"{{"width":{},"height":{},"resolution":{},"origin":[{},{}],"cells":[{},{},{},{}]}}"#,
        g(7),
        g(8),
        g(0),
        g(1),
        g(2),
        g(3),
        g(4),
        g(5),
        g(6)
    )
}

fn movingai_shape(n: &[&str]) -> String {
    let g = |i: usize| n[i % n.len()];
    format!(
        r#"{{"width":{},"height":{},"tiles":["Ground","Water"]}}"#,
        g(0),
        g(1)
    )
}

/// Six coordinate tokens, then seven index tokens: mostly ordinary values, sometimes
/// extreme ones.
fn nums() -> impl Strategy<Value = Vec<&'static str>> {
    let coord = prop_oneof![
        6 => select(&["0", "1", "2", "10", "0.5", "-4", "7.25"][..]),
        1 => select(NUMS)
    ];
    let index = prop_oneof![6 => select(&["0", "1", "2"][..]), 1 => select(NUMS)];
    (
        prop::collection::vec(coord, 6),
        prop::collection::vec(index, 7),
    )
        .prop_map(|(mut c, i)| {
            c.extend(i);
            c
        })
}

fn quick<T>(f: impl FnOnce() -> T) -> T {
    let t = Instant::now();
    let r = f();
    assert!(
        t.elapsed() < Duration::from_secs(2),
        "took {:?}",
        t.elapsed()
    );
    r
}

fn text(tokens: &'static [&'static str], max: usize) -> impl Strategy<Value = String> {
    prop::collection::vec(select(tokens), 0..max).prop_map(|v| v.concat())
}

fn bytes() -> impl Strategy<Value = String> {
    prop::collection::vec(any::<u8>(), 0..400)
        .prop_map(|b| String::from_utf8_lossy(&b).into_owned())
}

const MAP_TOKENS: &[&str] = &[
    "type",
    " octile",
    "height",
    "width",
    " ",
    "map",
    "\n",
    "\r\n",
    "\t",
    " 2",
    " 3",
    " 0",
    " 100000000",
    " 18446744073709551615",
    " 99999999999999999999",
    " -1",
    " 1e3",
    ".",
    "..",
    "...",
    "@",
    "T",
    "S",
    "W",
    "G",
    "O",
    "x",
    "é",
    "version 1",
];
const SCEN_TOKENS: &[&str] = &[
    "version 1",
    "version",
    "\n",
    "\r\n",
    "\t",
    "0",
    "1",
    "3",
    "4",
    "m.map",
    "-1",
    "nan",
    "inf",
    "1e308",
    "2.5",
    "18446744073709551615",
    "4294967296",
    " ",
    "",
    "\t\t\t\t",
];
const JSON_TOKENS: &[&str] = &[
    "{",
    "}",
    "[",
    "]",
    ",",
    ":",
    "\"nodes\"",
    "\"edges\"",
    "\"segments\"",
    "\"from\"",
    "\"to\"",
    "0",
    "1",
    "2",
    "-1",
    "1e39",
    "1e7",
    "3.5",
    "null",
    "true",
    "\"x\"",
    "18446744073709551615",
    "[0,0]",
    "[10,0]",
    "[1e38,0]",
    "{\"from\":0,\"to\":1}",
    "[[0]]",
    "[0,1]",
    "\"width\"",
    "\"height\"",
    "\"cells\"",
    "\"tiles\"",
    "\"resolution\"",
    "\"origin\"",
    "\"Ground\"",
    "NaN",
];
const MAP_PREFIX: &str =
    r#"{"nodes":[[0,0],[10,0],[10,10]],"edges":[{"from":0,"to":1},{"from":1,"to":2}],"segments":"#;

fn check_map_text(t: &str) {
    let r = quick(|| MovingAiMap::parse(t));
    if let Ok(m) = r {
        assert_eq!(m.tiles.len(), m.width * m.height);
        assert!(m.tiles.len() <= MAX_CELLS);
    }
    let _ = quick(|| parse_scenarios(t));
}

fn exercise_topo(map: &TopologicalMap) {
    let mut rng = StdRng::seed_from_u64(0);
    let json = map.to_json_string().unwrap();
    assert_eq!(&TopologicalMap::from_json_str(&json).unwrap(), map);
    for d in [1e12, -1e12, f64::MAX, f64::NAN, 3.0] {
        for seg in 0..map.segment_count().min(3) {
            let r = quick(|| map.advance(Location::new(seg, 0.5), d, &mut rng));
            if let Ok(l) = r {
                assert!(map.validate(l).is_ok());
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn movingai_readers_never_panic_on_tokens(t in text(MAP_TOKENS, 60)) {
        check_map_text(&t);
    }

    #[test]
    fn movingai_readers_never_panic_on_bytes(t in bytes()) {
        check_map_text(&t);
    }

    #[test]
    fn scenario_reader_never_panics_on_tokens(t in text(SCEN_TOKENS, 60)) {
        if let Ok(s) = quick(|| parse_scenarios(&t)) {
            let lines = t.lines().count();
            for sc in s {
                prop_assert!(sc.line >= 1 && sc.line <= lines);
                prop_assert!(sc.start.0 < sc.map_width && sc.goal.1 < sc.map_height);
            }
        }
    }

    #[test]
    fn json_readers_never_panic(t in prop_oneof![text(JSON_TOKENS, 40), bytes()],
                                segs in text(JSON_TOKENS, 12),
                                n in nums(), cut in any::<usize>(), mode in any::<u8>(),
                                splice in select(JSON_TOKENS)) {
        // Structured documents with extreme numbers, cut short or spliced, reach the
        // validation code; free token soup and bytes reach the parser's error paths.
        let topo = json_doc(topo_shape, cut, splice, mode, &n);
        let grid = json_doc(grid_shape, cut, splice, mode, &n);
        let tiles = json_doc(movingai_shape, cut, splice, mode, &n);
        let tail = format!("{MAP_PREFIX}{segs}");
        for doc in [&t, &topo, &tail] {
            if let Ok(map) = quick(|| TopologicalMap::from_json_str(doc)) {
                exercise_topo(&map);
            }
        }
        for doc in [&t, &grid] {
            if let Ok(g) = serde_json::from_str::<OccupancyGrid>(doc) {
                prop_assert_eq!(g.cells().len(), g.width() * g.height());
                let _ = g.get(g.width() - 1, g.height() - 1);
                let _ = blurred(&g, &BlurParams::default());
            }
        }
        if let Ok(m) = serde_json::from_str::<MovingAiMap>(&tiles) {
            prop_assert_eq!(m.tiles.len(), m.width * m.height);
        }
        if let Ok(g) = serde_json::from_str::<OccupancyGrid>(&t) {
            prop_assert_eq!(g.cells().len(), g.width() * g.height());
            let _ = g.get(g.width() - 1, g.height() - 1);
        }
        let _ = serde_json::from_str::<LocalGrid>(&t);
    }

    #[test]
    fn grid_functions_never_panic(
        w in size(), h in size(), res in positive_res(),
        ox in f32x(), oy in f32x(),
        col in select(&INDICES[..]), row in select(&INDICES[..]),
        x in f32x(), y in f32x(), range in f32x(), angle in f32x(),
        min in f32x(), max in f32x(), nrd in f32x(),
        th in f32x(), n_size in select(&INDICES[..]), unknown in f32x(),
    ) {
        let origin = Point2::new(ox, oy);
        let cells = w.checked_mul(h).filter(|&n| n <= 4096).unwrap_or(1);
        let from = OccupancyGrid::from_cells(w, h, res, origin, vec![x; cells]);
        if let Ok(mut g) = OccupancyGrid::new(w, h, res, origin) {
            let _ = g.get(col, row);
            let _ = g.set(col, row, x);
            let _ = g.cell_of(Point2::new(x, y));
            let _ = g.cell_center(col as i64, row as i64);
            let _ = g.cell_center(i64::MIN, i64::MAX);
            let _ = g.to_cell_coords(Point2::new(x, y));
            let scan = LaserScan {
                ranges: vec![range; 3],
                angles: vec![angle, 0.0, x],
                min_range: min,
                max_range: max,
                no_return_distance: nrd,
            };
            let pose = Isometry2::new(Vector2::new(x, y), th);
            let _ = scan.validate();
            let _ = scan.points();
            let _ = quick(|| g.integrate_scan(&scan, &pose));
            let _ = g.visit_scan(&scan, &pose, |_, _| {});
            let _ = LaserScan::evenly_spaced(vec![range], angle, x, min, max);
            let params = BlurParams { n_size, unknown_value: unknown };
            if let Ok(b) = quick(|| blurred(&g, &params)) {
                prop_assert!(b.cells().iter().all(|v| v.is_finite()));
            }
        }
        if let Ok(g) = from {
            let _ = blurred(&g, &BlurParams::default());
        }
    }

    #[test]
    fn local_grid_functions_never_panic(
        w in size(), h in size(), res in positive_res(),
        rc in prop_oneof![f32x(), 0.0f32..1.0], rr in prop_oneof![f32x(), 0.0f32..1.0], meters in f32x(), angle in f32x(),
        c in select(&I32S[..]), r in select(&I32S[..]), x in f32x(), y in f32x(),
        range in f32x(),
    ) {
        let params = LocalGridParams {
            width: w, height: h, resolution: res, robot_col_ratio: rc, robot_row_ratio: rr,
        };
        if let Ok(mut g) = LocalGrid::new(&params) {
            let (col, row) = g.robot_cell();
            prop_assert!(col < g.width() && row < g.height());
            let _ = g.cell_center(c, r);
            let _ = g.cell_of(Point2::new(x, y));
            let _ = g.cell_coords_of(Point2::new(x, y));
            let _ = g.border_goal(angle);
            let scan = LaserScan::evenly_spaced(vec![range, 1.0], angle, 0.1, 0.03, 30.0);
            let _ = g.update_from_scan(&scan, &Isometry2::new(Vector2::new(x, y), angle));
            let _ = g.advance(meters);
            let _ = g.advance(0.01);
            let _ = g.rotate(angle);
            let _ = g.blurred(&BlurParams::default());
        }
    }

    #[test]
    fn movingai_map_functions_never_panic(
        w in size(), h in size(), n in 0usize..20,
        x in select(&INDICES[..]), y in select(&INDICES[..]), res in f32x(),
    ) {
        let m = MovingAiMap { width: w, height: h, tiles: vec![Tile::Water; n] };
        let _ = m.tile(x, y);
        let _ = m.to_occupancy_grid(res);
    }

    #[test]
    fn topological_functions_never_panic(
        xs in prop::collection::vec(f32x(), 4), ys in prop::collection::vec(f32x(), 4),
        e in select(&INDICES[..]), seg in select(&INDICES[..]), frac in f64x(),
        d in f64x(), off in f64x(), choice in select(&INDICES[..]), fwd in any::<bool>(),
    ) {
        let nodes: Vec<_> = xs.iter().zip(&ys).map(|(&x, &y)| Point2::new(x, y)).collect();
        let _ = TopologicalMap::new(nodes, vec![[0, 1], [1, 2], [2, e]], vec![vec![0, 1], vec![2]]);
        // A valid ring with a spur, queried with extreme values.
        let map = TopologicalMap::new(
            vec![Point2::new(0.0, 0.0), Point2::new(10.0, 0.0), Point2::new(10.0, 10.0),
                 Point2::new(0.0, 10.0), Point2::new(-5.0, 0.0)],
            vec![[0, 1], [1, 2], [2, 3], [3, 0], [0, 4]],
            vec![vec![0], vec![1], vec![2], vec![3], vec![4]],
        ).unwrap();
        let mut rng = StdRng::seed_from_u64(3);
        let loc = Location::new(seg, frac);
        let el = EdgeLocation { edge: e, offset_m: off };
        let _ = map.validate(loc);
        let _ = map.along_m(loc);
        let _ = map.edge_location(loc);
        let _ = map.point(loc);
        let _ = map.point_on_edge(el);
        let _ = map.location_on_segment(seg, el);
        let _ = map.edge_length_m(e);
        let _ = map.segment_length_m(seg);
        let _ = map.segment_nodes(seg);
        let _ = map.segments_of_edge(e);
        let _ = map.segments_starting_at(e);
        let _ = map.segments_ending_at(e);
        let _ = map.start_move(loc, d);
        let _ = quick(|| map.walk(seg, fwd, d));
        let ok = Location::new(seg % 5, 0.5);
        for l in [loc, ok] {
            if let Ok(m) = quick(|| map.advance(l, d, &mut rng)) {
                prop_assert!(map.validate(m).is_ok());
            }
            let _ = quick(|| map.advance_with(l, d, |_| choice));
            let _ = map.distance_m(l, ok);
            let _ = map.shortest_route(ok, l);
            if let Ok(f) = map.distance_field(l) {
                let _ = f.to_edge_location(&map, el);
                let _ = f.to_location(&map, loc);
            }
        }
    }
}
