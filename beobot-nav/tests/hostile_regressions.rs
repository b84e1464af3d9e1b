//! Regressions for hostile parameters and inputs (issue 18): each call here used to allocate
//! without bound, hang, panic, or return a silently wrong (NaN or truncated) answer.

use beobot_map::grid::OCCUPIED;
use beobot_map::local_grid::{LocalGrid, LocalGridParams};
use beobot_map::movingai::MovingAiMap;
use beobot_nav::NavError;
use beobot_nav::astar::{
    AstarError, AstarParams, AstarSearch, CostGrid, CostMap, PathBiasParams, astar,
    path_consistency_costs,
};
use beobot_nav::dwa::{DwaGoal, DwaParams, Velocity, dwa_command};
use beobot_nav::elastic_band::{ElasticBandParams, elastic_band};
use beobot_nav::fallback::straight_ahead;
use beobot_nav::footprint::Footprint;
use beobot_nav::heading::{Pid, PidParams};
use beobot_nav::local_planning::{LocalPlanInput, LocalPlanParams, plan_local};
use beobot_nav::nearness_diagram::{NearnessParams, nearness_diagram};
use nalgebra::Point2;

fn invalid(r: Result<impl std::fmt::Debug, NavError>, field: &str) {
    match r {
        Err(NavError::InvalidParameter { name, .. }) => assert_eq!(name, field),
        other => panic!("expected InvalidParameter({field}), got {other:?}"),
    }
}

fn scan180() -> (Vec<f32>, Vec<f32>) {
    let angles: Vec<f32> = (0..181).map(|i| (i as f32 - 90.0).to_radians()).collect();
    (vec![f32::INFINITY; 181], angles)
}

#[test]
fn nearness_sectors_are_bounded() {
    let (r, a) = scan180();
    let g = Point2::new(3.0, 0.0);
    // 2^40 sectors used to allocate 4 TiB; usize::MAX overflowed.
    for sectors in [1usize << 40, usize::MAX, (1 << 16) + 1] {
        let p = NearnessParams {
            sectors,
            ..NearnessParams::default()
        };
        invalid(nearness_diagram(&r, &a, g, 0.3, &p), "sectors");
    }
    let p = NearnessParams {
        sectors: 1 << 16,
        ..NearnessParams::default()
    };
    assert!(nearness_diagram(&r, &a, g, 0.3, &p).is_ok());
}

#[test]
fn nearness_rejects_absurd_angles_speeds_and_radii() {
    let (r, mut a) = scan180();
    let g = Point2::new(3.0, 0.0);
    let d = NearnessParams::default();
    // An angle of 1e30 rad has no meaningful sector; it used to land in one silently.
    a[3] = 1e30;
    invalid(nearness_diagram(&r, &a, g, 0.3, &d), "angles_rad");
    let (r, a) = scan180();
    invalid(nearness_diagram(&r, &a, g, 1e30, &d), "robot_radius_m");
    let fast = NearnessParams {
        max_speed_mps: f32::MAX,
        ..d
    };
    invalid(nearness_diagram(&r, &a, g, 0.3, &fast), "max_speed_mps");
    let wide = NearnessParams {
        security_factor: f32::INFINITY,
        ..d
    };
    invalid(nearness_diagram(&r, &a, g, 0.3, &wide), "security_factor");
}

fn dwa(params: &DwaParams, current: Velocity) -> Result<beobot_nav::dwa::DwaCommand, NavError> {
    dwa_command(
        current,
        DwaGoal::Heading(0.0),
        &[Point2::new(2.0, 0.0)],
        &Footprint::default(),
        params,
    )
}

#[test]
fn dwa_sample_counts_are_bounded() {
    let d = DwaParams::default();
    let v = Velocity::new(0.5, 0.0);
    // A tiny step used to be silently truncated to 4096 samples (the window's far end lost).
    let fine = DwaParams {
        speed_step_mps: 1e-30,
        ..d
    };
    invalid(dwa(&fine, v), "speed_step_mps");
    let fine = DwaParams {
        yaw_rate_step_radps: 1e-6,
        ..d
    };
    invalid(dwa(&fine, v), "yaw_rate_step_radps");
    // usize::MAX arc samples overflowed the arc's capacity (panic).
    let long = DwaParams {
        arc_samples: usize::MAX,
        ..d
    };
    invalid(dwa(&long, v), "arc_samples");
    // The largest accepted sampling still answers.
    let ok = DwaParams {
        arc_samples: beobot_nav::dwa::MAX_ARC_SAMPLES,
        ..d
    };
    assert_eq!(dwa(&ok, v).unwrap().arc.len(), ok.arc_samples + 2);
}

#[test]
fn dwa_rejects_huge_speeds_times_and_weights() {
    let d = DwaParams::default();
    let v = Velocity::new(0.5, 0.0);
    for (p, field) in [
        (
            DwaParams {
                max_speed_mps: 1e30,
                ..d
            },
            "max_speed_mps",
        ),
        (
            DwaParams {
                command_delay_s: 1e30,
                ..d
            },
            "command_delay_s",
        ),
        (
            DwaParams {
                sim_time_s: f32::MAX,
                ..d
            },
            "sim_time_s",
        ),
        (
            DwaParams {
                heading_weight: 1e308,
                ..d
            },
            "heading_weight",
        ),
        (
            DwaParams {
                desired_speed_fraction: f32::NAN,
                ..d
            },
            "desired_speed_fraction",
        ),
    ] {
        invalid(dwa(&p, v), field);
    }
    // A current velocity of 1e30 m/s put the delay pose at infinity and dropped every
    // obstacle (NaN distances) without a word.
    invalid(dwa(&d, Velocity::new(1e30, 0.0)), "current");
    let huge_fp = Footprint {
        half_length_m: 1e30,
        half_width_m: 0.3,
    };
    invalid(
        dwa_command(v, DwaGoal::Heading(0.0), &[], &huge_fp, &d),
        "footprint.half_length_m",
    );
}

#[test]
fn elastic_band_loops_and_weights_are_bounded() {
    let path: Vec<Point2<f32>> = (0..10).map(|i| Point2::new(i as f32 * 0.15, 0.1)).collect();
    let fp = Footprint::default();
    // u32::MAX rounds used to run for hours.
    let long = ElasticBandParams::default().with_iterations(u32::MAX);
    invalid(elastic_band(&path, &[], &fp, &long), "iterations");
    // A weight of 1e30 used to be accepted: on a kinked path each step overshoots the
    // neighbours' midpoint 1e30-fold.
    let wild = ElasticBandParams {
        initial_weight: 1e30,
        ..ElasticBandParams::default()
    };
    invalid(elastic_band(&path, &[], &fp, &wild), "initial_weight");
    let wild = ElasticBandParams {
        max_repulsion_cells: f32::MAX,
        ..ElasticBandParams::default()
    };
    invalid(elastic_band(&path, &[], &fp, &wild), "max_repulsion_cells");
    // Path coordinates near f32::MAX overflow the neighbour sum of eq. 5.10 (3e38 + 3e38).
    let far = [
        Point2::new(3e38, 0.0),
        Point2::new(0.0, 3e38),
        Point2::new(3e38, 0.0),
    ];
    invalid(
        elastic_band(&far, &[], &fp, &ElasticBandParams::default()),
        "path",
    );
    // Too many updates for one call: a typed error, not minutes of work.
    let big: Vec<Point2<f32>> = (0..60_000).map(|i| Point2::new(i as f32, 0.0)).collect();
    let r = elastic_band(
        &big,
        &[],
        &fp,
        &ElasticBandParams::default().with_iterations(1000),
    );
    assert!(
        matches!(r, Err(NavError::TooLarge { what: "path", .. })),
        "{r:?}"
    );
}

/// A grid that declares a size it does not have.
struct Huge;

impl CostGrid for Huge {
    fn width(&self) -> usize {
        1 << 32
    }
    fn height(&self) -> usize {
        1 << 32
    }
    fn entry_cost(&self, _: usize, _: usize) -> Option<f64> {
        Some(0.0)
    }
}

#[test]
fn astar_grid_size_is_bounded() {
    // 2^64 cells: w * h overflowed (panic) or allocated without bound.
    let e = astar(&Huge, (0, 0), (1, 1), &AstarParams::default()).unwrap_err();
    assert!(matches!(e, AstarError::GridTooLarge { .. }), "{e:?}");
    assert!(e.to_string().contains("exceeds the A* limit"), "{e}");
    // A CostMap whose costs do not cover its size used to panic on indexing.
    let short = CostMap {
        width: 100,
        height: 100,
        costs: vec![0.0; 10],
    };
    let e = astar(&short, (0, 0), (99, 99), &AstarParams::default()).unwrap_err();
    assert_eq!(
        e,
        AstarError::CellCountMismatch {
            expected: 10_000,
            actual: 10
        }
    );
    assert_eq!(short.entry_cost(50, 50), None);
    // The limit is the caller's to set.
    let open = CostMap {
        width: 10,
        height: 10,
        costs: vec![0.0; 100],
    };
    let mut tight = AstarSearch::with_max_cells(99);
    assert!(matches!(
        tight.find(&open, (0, 0), (9, 9), &AstarParams::default()),
        Err(AstarError::GridTooLarge { max_cells: 99, .. })
    ));
    assert!(
        AstarSearch::with_max_cells(100)
            .find(&open, (0, 0), (9, 9), &AstarParams::default())
            .is_ok()
    );
}

#[test]
fn astar_reports_each_reason() {
    let map =
        MovingAiMap::parse("type octile\nheight 3\nwidth 4\nmap\n@...\n.@@.\n....\n").unwrap();
    let p = AstarParams::default();
    // A start on a wall used to be searched from as if it were free.
    let e = astar(&map, (0, 0), (3, 2), &p).unwrap_err();
    assert_eq!(e, AstarError::StartBlocked(0, 0));
    assert_eq!(e.to_string(), "start (0, 0) is blocked");
    let e = astar(&map, (0, 1), (1, 1), &p).unwrap_err();
    assert_eq!(e.to_string(), "goal (1, 1) is blocked");
    let e = astar(&map, (0, 1), (4, 1), &p).unwrap_err();
    assert_eq!(e.to_string(), "goal (4, 1) is outside the 4x3 grid");
    let e = astar(&map, (9, 1), (3, 1), &p).unwrap_err();
    assert_eq!(e.to_string(), "start (9, 1) is outside the 4x3 grid");
    let walled = MovingAiMap::parse("type octile\nheight 1\nwidth 3\nmap\n.@.\n").unwrap();
    let e = astar(&walled, (0, 0), (2, 0), &p).unwrap_err();
    assert!(e.to_string().starts_with("goal unreachable"), "{e}");
    // The local planner's cost grids still let a robot leave a blocked cell.
    let g = CostMap {
        width: 2,
        height: 1,
        costs: vec![f32::INFINITY, 0.0],
    };
    assert!(astar(&g, (0, 0), (1, 0), &p).is_ok());
}

#[test]
fn astar_costs_beyond_exact_ordering_are_an_error() {
    // Two routes, both past 2^40: the open list's keys saturate and cannot order them; the
    // search used to return the 3e12 route through the bottom row instead of the 2e12 one.
    let g = CostMap {
        width: 3,
        height: 2,
        costs: vec![0.0, 2e12, 0.0, 0.0, 3e12, 0.0],
    };
    let e = AstarSearch::new()
        .find(&g, (0, 0), (2, 0), &AstarParams::default())
        .unwrap_err();
    assert!(matches!(e, AstarError::CostOverflow { .. }), "{e:?}");
}

#[test]
fn path_bias_radius_is_bounded_and_checked() {
    let mut g = LocalGrid::new(&LocalGridParams::default()).unwrap();
    g.discrete_mut().set(10, 10, OCCUPIED);
    let d = g.discrete();
    let b = beobot_map::blur::blurred(d, &beobot_map::blur::BlurParams::default()).unwrap();
    let path = [(32usize, 48usize), (32, 0)];
    // A radius of 1e30 cells used to loop over 2e30 x 2e30 offsets per occupied cell.
    let huge = PathBiasParams {
        obstacle_clearance_cells: 1e30,
        ..PathBiasParams::default()
    };
    let whole = PathBiasParams {
        obstacle_clearance_cells: 200.0,
        ..PathBiasParams::default()
    };
    let f = path_consistency_costs(d, &b, &path, &huge).unwrap();
    assert_eq!(f, path_consistency_costs(d, &b, &path, &whole).unwrap());
    // NaN or infinite parameters used to be ignored silently (f32::min skips NaN).
    for bad in [f32::NAN, f32::INFINITY, -1.0] {
        let p = PathBiasParams {
            cap: bad,
            ..PathBiasParams::default()
        };
        invalid(path_consistency_costs(d, &b, &path, &p), "cap");
        let p = PathBiasParams {
            obstacle_clearance_cells: bad,
            ..PathBiasParams::default()
        };
        invalid(
            path_consistency_costs(d, &b, &path, &p),
            "obstacle_clearance_cells",
        );
    }
}

#[test]
fn local_planning_checks_its_parameters_up_front() {
    let mut grid = LocalGrid::new(&LocalGridParams::default()).unwrap();
    for c in 0..64 {
        grid.discrete_mut().set(c, 40, OCCUPIED);
    }
    let input = LocalPlanInput {
        grid: &grid,
        obstacles: &[],
        goal: grid.border_goal(0.0),
        previous_path: &[],
        velocity: Velocity::default(),
        heading_offset_rad: 0.0,
    };
    let mut search = AstarSearch::new();
    // n_size = usize::MAX wrapped the blur's kernel size (panic).
    let mut p = LocalPlanParams::default();
    p.blur.n_size = usize::MAX;
    invalid(plan_local(&input, &p, &mut search), "blur.n_size");
    // The walled-in robot falls back; a NaN footprint used to go unnoticed on that branch.
    let mut p = LocalPlanParams::default();
    p.footprint.half_length_m = f32::NAN;
    invalid(
        plan_local(&input, &p, &mut search),
        "footprint.half_length_m",
    );
    let mut p = LocalPlanParams::default();
    p.band.iterations = u32::MAX;
    invalid(plan_local(&input, &p, &mut search), "iterations");
    assert!(matches!(
        plan_local(
            &input,
            &LocalPlanParams::default(),
            &mut AstarSearch::with_max_cells(100)
        ),
        Err(NavError::Search(AstarError::GridTooLarge { .. }))
    ));
    let nan = [Point2::new(f32::NAN, 0.0)];
    let bad = LocalPlanInput {
        obstacles: &nan,
        ..input
    };
    assert!(matches!(
        plan_local(&bad, &LocalPlanParams::default(), &mut search),
        Err(NavError::NonFinite {
            what: "obstacles",
            ..
        })
    ));
}

#[test]
fn fallback_rejects_nonsense_sizes() {
    let g = LocalGrid::new(&LocalGridParams::default()).unwrap();
    // A NaN length used to count as 0 and an infinite width as a one-cell lane.
    invalid(straight_ahead(&g, 0.6, f32::NAN), "robot_length_m");
    invalid(straight_ahead(&g, f32::INFINITY, 0.6), "robot_width_m");
    invalid(straight_ahead(&g, -1.0, 0.6), "robot_width_m");
    // Widths beyond the map used to overflow `rc + half`.
    assert!(straight_ahead(&g, 200.0, 0.6).is_ok());
}

#[test]
fn pid_output_is_finite_when_terms_overflow() {
    let mut pid = Pid::new(PidParams::new(f32::MAX, 0.0, -f32::MAX)).unwrap();
    pid.update(-f32::MAX, 1.0).unwrap();
    // In f32, kp e = +inf and kd de/dt = -inf: the sum was NaN. Exactly, the derivative term
    // dominates, so the output saturates low.
    let u = pid.update(f32::MAX, 1e-30).unwrap();
    assert_eq!(u, -f32::MAX);
    // An infinite integral limit with ki = 0 used to give 0 * inf = NaN.
    let p = PidParams::new(1.0, 0.0, 0.0).with_integral_limit(f32::INFINITY);
    let mut pid = Pid::new(p).unwrap();
    pid.update(f32::MAX, f32::MAX).unwrap();
    assert_eq!(pid.update(1.0, 1.0).unwrap(), 1.0);
}
