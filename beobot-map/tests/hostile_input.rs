//! Regression tests for hostile input (issue 18): sizes taken from input are bounded and
//! checked before allocating, readers name the right line and field, and motion along the
//! topological map takes time independent of the distance.

use std::time::{Duration, Instant};

use beobot_map::blur::{BlurParams, MAX_N_SIZE, blurred};
use beobot_map::grid::{GridError, LaserScan, MAX_CELLS, OccupancyGrid, UNKNOWN};
use beobot_map::local_grid::{LocalGrid, LocalGridParams};
use beobot_map::movingai::{MovingAiErrorKind, MovingAiMap, Tile, parse_scenarios};
use beobot_map::topological::{
    EdgeLocation, Location, MAX_BRANCH_CHOICES, TopologicalMap, TopologicalMapError,
};
use nalgebra::{Isometry2, Point2};
use rand::SeedableRng;
use rand::rngs::StdRng;

fn p(x: f32, y: f32) -> Point2<f32> {
    Point2::new(x, y)
}

/// A square ring of four 10 m segments, one edge each, every node with one continuation.
fn ring() -> TopologicalMap {
    TopologicalMap::new(
        vec![p(0.0, 0.0), p(10.0, 0.0), p(10.0, 10.0), p(0.0, 10.0)],
        vec![[0, 1], [1, 2], [2, 3], [3, 0]],
        vec![vec![0], vec![1], vec![2], vec![3]],
    )
    .unwrap()
}

/// Two 20 m loops through node 0 (a figure eight): every pass through node 0 is a choice.
fn figure_eight() -> TopologicalMap {
    TopologicalMap::new(
        vec![
            p(0.0, 0.0),
            p(5.0, 5.0),
            p(10.0, 0.0),
            p(-5.0, 5.0),
            p(-10.0, 0.0),
        ],
        vec![[0, 1], [1, 2], [2, 0], [0, 3], [3, 4], [4, 0]],
        vec![vec![0, 1, 2], vec![3, 4, 5]],
    )
    .unwrap()
}

fn prompt(start: Instant) {
    assert!(
        start.elapsed() < Duration::from_secs(2),
        "took {:?}",
        start.elapsed()
    );
}

#[test]
fn movingai_header_of_1e8_by_1e8_is_an_error_before_allocating() {
    let e = MovingAiMap::parse("type octile\nheight 100000000\nwidth 100000000\nmap\n..\n")
        .unwrap_err();
    assert_eq!(e.line, 2);
    assert!(matches!(
        e.kind,
        MovingAiErrorKind::TooLarge {
            width: 100_000_000,
            height: 100_000_000,
            ..
        }
    ));
    // width × height overflows usize.
    let e = MovingAiMap::parse(&format!(
        "type octile\nheight {}\nwidth 3\nmap\n...\n",
        usize::MAX
    ))
    .unwrap_err();
    assert!(matches!(e.kind, MovingAiErrorKind::TooLarge { .. }));
    // Within the limit but the rows never come: no allocation of the declared size, a
    // row-count error on the last line.
    let e = MovingAiMap::parse("type octile\nheight 10000\nwidth 10000\nmap\n").unwrap_err();
    assert_eq!(e.line, 4);
    assert!(matches!(
        e.kind,
        MovingAiErrorKind::RowCount {
            expected: 10000,
            actual: 0
        }
    ));
    // The limit is settable.
    let text = "type octile\nheight 2\nwidth 3\nmap\n...\n...\n";
    assert!(MovingAiMap::parse_with_limit(text, 6).is_ok());
    let e = MovingAiMap::parse_with_limit(text, 5).unwrap_err();
    assert!(matches!(
        e.kind,
        MovingAiErrorKind::TooLarge { max_cells: 5, .. }
    ));
}

#[test]
fn movingai_errors_carry_one_based_lines() {
    // A header missing at the end of the file: the line after the last one, never 0.
    let e = MovingAiMap::parse("").unwrap_err();
    assert_eq!((e.line, e.kind), (1, MovingAiErrorKind::Header("type")));
    let e = MovingAiMap::parse("type octile\nheight 2\n").unwrap_err();
    assert_eq!((e.line, e.kind), (3, MovingAiErrorKind::Header("width")));
    let e = MovingAiMap::parse("type octile\nheight x\nwidth 3\nmap\n").unwrap_err();
    assert_eq!((e.line, e.kind), (2, MovingAiErrorKind::Header("height N")));
    let e = MovingAiMap::parse("type octile\nheight 1\nwidth 0\nmap\n").unwrap_err();
    assert_eq!(e.line, 3);
    // A row far too long is reported with its true length.
    let long = ".".repeat(100_000);
    let e =
        MovingAiMap::parse(&format!("type octile\nheight 1\nwidth 2\nmap\n{long}\n")).unwrap_err();
    assert_eq!(
        (e.line, e.kind),
        (
            5,
            MovingAiErrorKind::RowLength {
                expected: 2,
                actual: 100_000
            }
        )
    );
}

#[test]
fn scenarios_without_a_version_line_know_their_lines() {
    let text = "0\tm.map\t4\t4\t0\t1\t2\t3\t2.8\n\n1\tm.map\t4\t4\t1\t1\t2\t2\t1.4\n";
    let s = parse_scenarios(text).unwrap();
    assert_eq!(s.iter().map(|s| s.line).collect::<Vec<_>>(), vec![1, 3]);
    let with_version = format!("version 1\n{text}");
    let s = parse_scenarios(&with_version).unwrap();
    assert_eq!(s.iter().map(|s| s.line).collect::<Vec<_>>(), vec![2, 4]);
    // Errors name the line and the field.
    let e =
        parse_scenarios("0\tm\t4\t4\t0\t1\t2\t3\t2.8\n0\tm\t4\t4\tx\t1\t2\t3\t2.8\n").unwrap_err();
    assert_eq!((e.line, e.kind), (2, MovingAiErrorKind::Field("start x")));
    let e = parse_scenarios("\n\n0\tm\t4\t4\t0\t1\t2\t3\tnan\n").unwrap_err();
    assert_eq!(
        (e.line, e.kind),
        (3, MovingAiErrorKind::Field("optimal length"))
    );
    let e = parse_scenarios(&format!("0{}\n", "\t".repeat(1_000_000))).unwrap_err();
    assert!(e.to_string().starts_with("line 1: "));
    assert_eq!(
        (e.line, e.kind),
        (1, MovingAiErrorKind::FieldCount { found: 1_000_001 })
    );
}

#[test]
fn occupancy_grid_of_2_32_by_2_32_is_an_error() {
    let big = 1usize << 32;
    assert_eq!(
        OccupancyGrid::new(big, big, 1.0, Point2::origin()),
        Err(GridError::TooLarge {
            width: big,
            height: big,
            max_cells: MAX_CELLS
        })
    );
    assert!(matches!(
        OccupancyGrid::new(usize::MAX, 2, 1.0, Point2::origin()),
        Err(GridError::TooLarge { .. })
    ));
    assert!(matches!(
        OccupancyGrid::from_cells(usize::MAX, 2, 1.0, Point2::origin(), vec![0.0; 2]),
        Err(GridError::TooLarge { .. })
    ));
    assert!(matches!(
        OccupancyGrid::new(MAX_CELLS + 1, 1, 1.0, Point2::origin()),
        Err(GridError::TooLarge { .. })
    ));
    assert!(matches!(
        LocalGrid::new(&LocalGridParams {
            width: usize::MAX,
            ..LocalGridParams::default()
        }),
        Err(GridError::TooLarge { .. })
    ));
    // Resolutions and origins that would make cell coordinates overflow.
    for res in [1e-30, 1e30, f32::MAX, f32::MIN_POSITIVE, -1.0, f32::NAN] {
        assert!(matches!(
            OccupancyGrid::new(2, 2, res, Point2::origin()),
            Err(GridError::BadResolution(_))
        ));
    }
    assert!(matches!(
        OccupancyGrid::new(2, 2, 1.0, p(1e30, 0.0)),
        Err(GridError::OutOfRange {
            name: "origin x",
            ..
        })
    ));
    assert!(matches!(
        OccupancyGrid::from_cells(1, 1, 1.0, Point2::origin(), vec![f32::NAN]),
        Err(GridError::NonFinite("cell value"))
    ));
}

#[test]
fn decoded_grids_are_validated() {
    // Once Ok with 0 cells for a 5x5 grid, then a panic on `get`.
    let bad = r#"{"width":5,"height":5,"resolution":1.0,"origin":[0.0,0.0],"cells":[]}"#;
    assert!(serde_json::from_str::<OccupancyGrid>(bad).is_err());
    let good = r#"{"width":1,"height":1,"resolution":1.0,"origin":[0.0,0.0],"cells":[-1.0]}"#;
    let g: OccupancyGrid = serde_json::from_str(good).unwrap();
    assert_eq!(g.get(0, 0), Some(UNKNOWN));
    let map = r#"{"width":4,"height":4,"tiles":["Ground"]}"#;
    assert!(serde_json::from_str::<MovingAiMap>(map).is_err());
    let mut lg =
        serde_json::to_value(LocalGrid::new(&LocalGridParams::default()).unwrap()).unwrap();
    lg["robot_col"] = serde_json::json!(1000);
    assert!(serde_json::from_value::<LocalGrid>(lg).is_err());
    // A hand-built map whose fields disagree gives None and an error, no panic.
    let m = MovingAiMap {
        width: usize::MAX,
        height: 2,
        tiles: vec![Tile::Ground],
    };
    assert_eq!(m.tile(5, 1), None);
    assert!(m.to_occupancy_grid(1.0).is_err());
}

#[test]
fn blur_neighbourhood_is_bounded() {
    let g = OccupancyGrid::from_cells(2, 1, 1.0, Point2::origin(), vec![1.0, 0.0]).unwrap();
    for n_size in [MAX_N_SIZE + 1, 1 << 40, usize::MAX] {
        let params = BlurParams {
            n_size,
            ..BlurParams::default()
        };
        assert!(matches!(
            blurred(&g, &params),
            Err(GridError::OutOfRange { name: "n_size", .. })
        ));
    }
    let params = BlurParams {
        unknown_value: f32::NAN,
        ..BlurParams::default()
    };
    assert!(blurred(&g, &params).is_err());
    let params = BlurParams {
        n_size: MAX_N_SIZE,
        ..BlurParams::default()
    };
    assert_eq!(blurred(&g, &params).unwrap().get(0, 0), Some(1.0));
    // A grid too large for the neighbourhood: bounded time, typed error.
    let big = OccupancyGrid::new(1 << 10, 1 << 12, 1.0, Point2::origin()).unwrap();
    assert!(matches!(
        blurred(&big, &params),
        Err(GridError::OutOfRange {
            name: "blur work",
            ..
        })
    ));
}

#[test]
fn scans_with_nan_ranges_and_absurd_limits() {
    let mut g = OccupancyGrid::new(4, 1, 1.0, Point2::origin()).unwrap();
    // NaN range: a no-return, traced free up to no_return_distance.
    let scan = LaserScan::evenly_spaced(vec![f32::NAN], 0.0, 0.0, 0.0, 2.0);
    g.integrate_scan(&scan, &Isometry2::translation(0.5, 0.5))
        .unwrap();
    assert_eq!(g.cells(), &[0.0, 0.0, 0.0, UNKNOWN]);
    for (min, max) in [(-1.0, 5.0), (0.0, -5.0), (0.0, 1e30)] {
        let scan = LaserScan::evenly_spaced(vec![1.0], 0.0, 0.0, min, max);
        assert!(matches!(
            g.integrate_scan(&scan, &Isometry2::identity()),
            Err(GridError::OutOfRange { .. })
        ));
    }
    let scan = LaserScan::evenly_spaced(vec![1.0], 0.0, 0.0, 0.0, 5.0);
    assert!(matches!(
        g.integrate_scan(&scan, &Isometry2::translation(1e30, 0.0)),
        Err(GridError::OutOfRange {
            name: "sensor x",
            ..
        })
    ));
}

#[test]
fn local_grid_advance_and_rotate_reject_non_finite_and_survive_huge() {
    let mut g = LocalGrid::new(&LocalGridParams::default()).unwrap();
    assert!(g.advance(f32::NAN).is_err());
    assert!(g.rotate(f32::INFINITY).is_err());
    assert!(g.advance(3e38).unwrap() > 64);
    // Found by the properties: i64::MIN rows once overflowed `abs`.
    assert_eq!(g.advance(-1e30).unwrap(), i32::MIN);
    // The remainder after a huge move is below one row: a small move shifts nothing.
    g.discrete_mut().set(5, 5, 1.0);
    assert_eq!(g.advance(0.01).unwrap(), 0);
    assert_eq!(g.discrete().get(5, 5), Some(1.0));
    assert!(g.rotate(1e30).is_ok());
    // A ratio just below 1 keeps the robot inside the grid.
    let g = LocalGrid::new(&LocalGridParams {
        width: 1 << 20,
        height: 1,
        robot_col_ratio: 0.999_999_94,
        robot_row_ratio: 0.0,
        resolution: 0.15,
    })
    .unwrap();
    assert!(g.robot_cell().0 < g.width());
    let _ = g.cell_center(i32::MIN, i32::MAX);
}

#[test]
fn topological_map_bounds_coordinates_and_edges() {
    // 6e38 m edge: once accepted, later NaN.
    let e = TopologicalMap::new(
        vec![p(-3e38, 0.0), p(3e38, 0.0)],
        vec![[0, 1]],
        vec![vec![0]],
    )
    .unwrap_err();
    assert!(matches!(e, TopologicalMapError::NodeOutOfRange { node: 0 }));
    let e = TopologicalMap::new(vec![p(-6e6, 0.0), p(6e6, 0.0)], vec![[0, 1]], vec![vec![0]])
        .unwrap_err();
    assert!(matches!(
        e,
        TopologicalMapError::EdgeTooLong { edge: 0, .. }
    ));
    let json = r#"{"nodes":[[0,0],[1e38,0]],"edges":[{"from":0,"to":1}],"segments":[[0]]}"#;
    assert!(matches!(
        TopologicalMap::from_json_str(json),
        Err(TopologicalMapError::NodeOutOfRange { node: 1 })
    ));
    let ok =
        TopologicalMap::new(vec![p(-5e6, 0.0), p(5e6, 0.0)], vec![[0, 1]], vec![vec![0]]).unwrap();
    assert_eq!(ok.segment_length_m(0), Some(1e7));
}

#[test]
fn map_accessors_do_not_panic_on_unknown_indices() {
    let map = ring();
    assert_eq!(map.edge_length_m(usize::MAX), None);
    assert_eq!(map.segment_length_m(4), None);
    assert_eq!(map.segment_nodes(usize::MAX), None);
    assert_eq!(map.segments_of_edge(9), None);
    assert_eq!(map.segments_starting_at(usize::MAX), None);
    assert_eq!(map.segments_ending_at(4), None);
    let field = map.distance_field(Location::new(0, 0.5)).unwrap();
    let bad = EdgeLocation {
        edge: usize::MAX,
        offset_m: 0.0,
    };
    assert!(field.to_edge_location(&map, bad).is_err());
    // A field used with a map with fewer nodes.
    let small =
        TopologicalMap::new(vec![p(0.0, 0.0), p(1.0, 0.0)], vec![[1, 0]], vec![vec![0]]).unwrap();
    let far = ring()
        .distance_field(Location::new(2, 0.5))
        .unwrap()
        .to_edge_location(
            &small,
            EdgeLocation {
                edge: 0,
                offset_m: 0.5,
            },
        );
    assert!(far.is_ok());
}

#[test]
fn advance_of_1e12_m_round_a_ring_is_prompt_and_exact() {
    let map = ring();
    let mut rng = StdRng::seed_from_u64(1);
    let t = Instant::now();
    // 1e12 + 5 m from the start of segment 0: 25e9 laps of 40 m and 5 m.
    let l = map
        .advance(Location::new(0, 0.0), 1e12 + 5.0, &mut rng)
        .unwrap();
    assert_eq!(l.segment, 0);
    assert!((l.fraction - 0.5).abs() < 1e-3, "{l:?}");
    let l = map
        .advance(Location::new(1, 0.5), -(1e12 + 10.0), &mut rng)
        .unwrap();
    assert_eq!(l.segment, 0);
    assert!((l.fraction - 0.5).abs() < 1e-3, "{l:?}");
    for d in [f64::MAX, -f64::MAX, 1e300, -1e15] {
        let l = map.advance(Location::new(2, 0.3), d, &mut rng).unwrap();
        assert!(map.validate(l).is_ok());
    }
    for d in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert!(matches!(
            map.advance(Location::new(0, 0.0), d, &mut rng),
            Err(TopologicalMapError::NonFiniteDistance { .. })
        ));
    }
    prompt(t);
}

#[test]
fn advance_round_branching_loops_is_bounded() {
    let map = figure_eight();
    let mut rng = StdRng::seed_from_u64(2);
    let t = Instant::now();
    for d in [1e12, f64::MAX, -1e12] {
        assert!(matches!(
            map.advance(Location::new(0, 0.0), d, &mut rng),
            Err(TopologicalMapError::TooManyBranches {
                limit: MAX_BRANCH_CHOICES
            })
        ));
    }
    // 100 passes through the junction are fine.
    let per_loop = map.segment_length_m(0).unwrap();
    let l = map
        .advance(Location::new(0, 0.0), 100.0 * per_loop + 1.0, &mut rng)
        .unwrap();
    assert!(map.validate(l).is_ok());
    // A chooser returning nonsense is an error, not a panic.
    assert!(matches!(
        map.advance_with(Location::new(0, 0.9), 10.0, |_| usize::MAX),
        Err(TopologicalMapError::BadChoice { .. })
    ));
    prompt(t);
}

#[test]
fn map_element_counts_and_json_length_are_bounded() {
    use beobot_map::topological::{MAX_JSON_BYTES, MAX_MAP_ELEMENTS};
    let e = TopologicalMap::new(
        vec![p(0.0, 0.0), p(1.0, 0.0)],
        vec![[0, 1]],
        vec![vec![0]; MAX_MAP_ELEMENTS + 1],
    )
    .unwrap_err();
    assert!(matches!(
        e,
        TopologicalMapError::TooLarge {
            what: "segments",
            ..
        }
    ));
    let long = format!("{}{{}}", " ".repeat(MAX_JSON_BYTES));
    assert!(matches!(
        TopologicalMap::from_json_str(&long),
        Err(TopologicalMapError::TooLarge {
            what: "JSON bytes",
            ..
        })
    ));
    assert!(matches!(
        TopologicalMap::from_json_reader(long.as_bytes()),
        Err(TopologicalMapError::TooLarge {
            what: "JSON bytes",
            ..
        })
    ));
    let ok = r#"{"nodes":[[0,0],[4,3]],"edges":[{"from":0,"to":1}],"segments":[[0]]}"#;
    assert!(TopologicalMap::from_json_reader(ok.as_bytes()).is_ok());
}

#[test]
fn many_segments_sharing_an_edge_build_in_linear_time() {
    let t = Instant::now();
    let map = TopologicalMap::new(
        vec![p(0.0, 0.0), p(1.0, 0.0)],
        vec![[0, 1]],
        vec![vec![0]; 200_000],
    )
    .unwrap();
    assert_eq!(map.segments_of_edge(0).map(<[usize]>::len), Some(200_000));
    prompt(t);
}
