//! Properties: no public function of beobot-nav panics, hangs or returns a non-finite answer on
//! extreme but representable parameters (0, negative, NaN, +-inf, 1e30, `usize::MAX`); each
//! returns a finite result or the crate's typed error.

use beobot_map::grid::{OCCUPIED, OccupancyGrid};
use beobot_map::local_grid::{LocalGrid, LocalGridParams, RingCell};
use beobot_nav::NavError;
use beobot_nav::astar::{
    AstarParams, AstarSearch, CostMap, PathBiasParams, astar, path_consistency_costs,
};
use beobot_nav::dwa::{DwaGoal, DwaParams, Velocity, arc_pose, dwa_command};
use beobot_nav::elastic_band::{ElasticBandParams, elastic_band};
use beobot_nav::fallback::{Fallback, straight_ahead};
use beobot_nav::footprint::Footprint;
use beobot_nav::heading::{LateralFilter, LateralParams, Pid, PidParams, road_heading};
use beobot_nav::local_planning::{LocalCommand, LocalPlanInput, LocalPlanParams, plan_local};
use beobot_nav::nearness_diagram::{NearnessParams, nearness_diagram};
use nalgebra::Point2;
use proptest::prelude::*;

/// A float that is usually `normal` and otherwise one of the extremes.
fn f32_or(normal: f32) -> impl Strategy<Value = f32> {
    prop_oneof![
        10 => Just(normal),
        1 => prop::sample::select(vec![
            0.0,
            -0.0,
            -1.0,
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            1e30,
            -1e30,
            f32::MAX,
            f32::MIN,
            1e-30,
            f32::MIN_POSITIVE,
            1e-45,
        ]),
        1 => -10.0f32..10.0,
    ]
}

fn f64_or(normal: f64) -> impl Strategy<Value = f64> {
    prop_oneof![
        10 => Just(normal),
        1 => prop::sample::select(vec![
            0.0,
            -1.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1e30,
            1e308,
            f64::MAX,
        ]),
    ]
}

fn usize_or(normal: usize) -> impl Strategy<Value = usize> {
    prop_oneof![
        10 => Just(normal),
        1 => prop::sample::select(vec![0, 1, 2, 3, 1 << 20, 1 << 40, usize::MAX - 1, usize::MAX]),
    ]
}

fn point() -> impl Strategy<Value = Point2<f32>> {
    (f32_or(1.0), f32_or(0.5)).prop_map(|(x, y)| Point2::new(x, y))
}

fn footprint() -> impl Strategy<Value = Footprint> {
    (f32_or(0.3), f32_or(0.3)).prop_map(|(l, w)| Footprint {
        half_length_m: l,
        half_width_m: w,
    })
}

fn velocity() -> impl Strategy<Value = Velocity> {
    (f32_or(0.5), f32_or(0.1)).prop_map(|(v, w)| Velocity::new(v, w))
}

prop_compose! {
    fn dwa_params()(
        a in (f32_or(0.894), f32_or(0.3), f32_or(1.96), f32_or(5.3), f32_or(9.0)),
        b in (f32_or(0.8), f32_or(0.05), f32_or(0.1), f32_or(0.1)),
        c in (f64_or(0.97), f64_or(0.02), f64_or(0.01), f32_or(0.8), f32_or(9.6)),
        arc_samples in usize_or(8),
    ) -> DwaParams {
        DwaParams {
            max_speed_mps: a.0, min_speed_mps: a.1, max_yaw_rate_radps: a.2, accel_mps2: a.3,
            yaw_accel_radps2: a.4, sim_time_s: b.0, command_delay_s: b.1, speed_step_mps: b.2,
            yaw_rate_step_radps: b.3, heading_weight: c.0, clearance_weight: c.1,
            speed_weight: c.2, desired_speed_fraction: c.3, max_clearance_m: c.4, arc_samples,
        }
    }
}

prop_compose! {
    fn band_params()(
        iterations in prop_oneof![3 => Just(20u32), 1 => prop::sample::select(vec![0u32, 1, 1000, 1001, u32::MAX])],
        a in (f32_or(0.2), f32_or(5.0), f32_or(0.15)),
        b in (f32_or(2.0), f32_or(1.0 / 3.0), f32_or(2.0 / 3.0)),
    ) -> ElasticBandParams {
        ElasticBandParams {
            iterations, initial_weight: a.0, influence_cells: a.1, cell_size_m: a.2,
            max_repulsion_cells: b.0, attraction_share: b.1, repulsion_share: b.2,
        }
    }
}

prop_compose! {
    fn nd_params()(
        sectors in usize_or(180),
        a in (f32_or(2.0), f32_or(1.05), f32_or(10.0), f32_or(0.894), f32_or(1.96)),
    ) -> NearnessParams {
        NearnessParams {
            sectors, security_factor: a.0, obstacle_cone_rad: a.1, max_range_m: a.2,
            max_speed_mps: a.3, max_yaw_rate_radps: a.4,
        }
    }
}

fn finite(v: Velocity) -> bool {
    v.v_mps.is_finite() && v.w_radps.is_finite()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn dwa_never_panics_or_returns_nan(
        current in velocity(),
        heading in f32_or(0.2),
        goal_point in prop::option::of(point()),
        obstacles in prop::collection::vec(point(), 0..8),
        fp in footprint(),
        params in dwa_params(),
    ) {
        let goal = goal_point.map_or(DwaGoal::Heading(heading), DwaGoal::Point);
        if let Ok(cmd) = dwa_command(current, goal, &obstacles, &fp, &params) {
            prop_assert!(finite(cmd.velocity));
            prop_assert!(cmd.cost.is_finite() && cmd.obstacle_distance_m.is_finite());
            prop_assert!(cmd.arc.iter().all(|p| p.translation.vector.iter().all(|c| c.is_finite())));
            prop_assert_eq!(cmd.arc.len(), params.arc_samples + 2);
        }
        let _ = arc_pose(current, heading);
    }

    #[test]
    fn elastic_band_never_panics_or_returns_nan(
        path in prop::collection::vec(point(), 0..8),
        obstacles in prop::collection::vec(point(), 0..8),
        fp in footprint(),
        params in band_params(),
    ) {
        match elastic_band(&path, &obstacles, &fp, &params) {
            Ok(band) => {
                prop_assert_eq!(band.path.len(), path.len());
                prop_assert!(band.path.iter().all(|p| p.x.is_finite() && p.y.is_finite()));
                prop_assert_eq!(band.path.first(), path.first());
                prop_assert_eq!(band.path.last(), path.last());
            }
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
    }

    #[test]
    fn nearness_diagram_never_panics_or_returns_nan(
        ranges in prop::collection::vec(f32_or(2.0), 1..40),
        angle0 in f32_or(-1.5),
        goal in point(),
        radius in f32_or(0.3),
        params in nd_params(),
    ) {
        let angles: Vec<f32> = (0..ranges.len()).map(|i| angle0 + 0.08 * i as f32).collect();
        if let Ok(nd) = nearness_diagram(&ranges, &angles, goal, radius, &params) {
            prop_assert!(nd.direction_rad.is_finite() && finite(nd.velocity));
            prop_assert!(nd.valley.0 < params.sectors && nd.valley.1 < params.sectors);
        }
    }

    #[test]
    fn astar_never_panics_on_odd_grids(
        width in usize_or(5),
        height in usize_or(4),
        costs in prop_oneof![
            4 => prop::collection::vec(f32_or(0.5), 20),
            1 => prop::collection::vec(f32_or(0.5), 0..30),
        ],
        start in (usize_or(0), usize_or(0)),
        goal in (usize_or(4), usize_or(3)),
        corner_cutting in any::<bool>(),
        max_cells in usize_or(1 << 24),
    ) {
        let g = CostMap { width, height, costs };
        let params = AstarParams { corner_cutting };
        let _ = astar(&g, start, goal, &params);
        if let Ok(p) = AstarSearch::with_max_cells(max_cells).find(&g, start, goal, &params) {
            prop_assert!(p.cost.is_finite());
            prop_assert_eq!(p.cells.first(), Some(&start));
            prop_assert_eq!(p.cells.last(), Some(&goal));
        }
    }

    #[test]
    fn path_bias_never_panics(
        cap in f32_or(0.99),
        radius in f32_or(2.0),
        occupied in prop::collection::vec((0usize..12, 0usize..9), 0..10),
        previous in prop::collection::vec((usize_or(3), usize_or(4)), 0..5),
    ) {
        let mut cells = vec![0.0f32; 12 * 9];
        for &(c, r) in &occupied {
            cells[r * 12 + c] = OCCUPIED;
        }
        let d = OccupancyGrid::from_cells(12, 9, 0.15, Point2::origin(), cells).unwrap();
        let b = beobot_map::blur::blurred(&d, &beobot_map::blur::BlurParams::default()).unwrap();
        let params = PathBiasParams { cap, obstacle_clearance_cells: radius };
        match path_consistency_costs(&d, &b, &previous, &params) {
            Ok(f) => {
                prop_assert_eq!(f.costs.len(), 12 * 9);
                prop_assert!(f.costs.iter().all(|c| *c >= 0.0 && (c.is_finite() || *c == f32::INFINITY)));
            }
            Err(e) => {
                let expected = matches!(e, NavError::InvalidParameter { .. });
                prop_assert!(expected, "{e:?}");
            }
        }
    }

    #[test]
    fn pid_and_lateral_filter_stay_finite(
        gains in (f32_or(1.0), f32_or(0.1), f32_or(0.05), f32_or(10.0), f32_or(1.0)),
        inputs in prop::collection::vec((f32_or(0.3), f32_or(0.05)), 1..6),
        lateral in (f32_or(0.009_525), f32_or(7.2), f32_or(0.005), f32_or(4.8)),
    ) {
        let p = PidParams { kp: gains.0, ki: gains.1, kd: gains.2, integral_limit: gains.3, output_limit: gains.4 };
        if let Ok(mut pid) = Pid::new(p) {
            for &(e, dt) in &inputs {
                if let Ok(u) = pid.update(e, dt) {
                    prop_assert!(u.is_finite(), "u = {u} for {p:?}, e = {e}, dt = {dt}");
                }
                prop_assert!(pid.integral().is_finite());
            }
        }
        let lp = LateralParams {
            meters_per_pixel: lateral.0, goal_longitudinal_m: lateral.1,
            max_step_m: lateral.2, max_deviation_m: lateral.3,
        };
        if let Ok(mut f) = LateralFilter::new(lp) {
            for &(e, theta) in &inputs {
                if let Ok(d) = f.update_pixels(e * 100.0) {
                    prop_assert!(d.is_finite());
                }
                prop_assert!(f.deviation_m().is_finite());
                if theta.is_finite() {
                    prop_assert!(f.road_heading(theta).is_finite());
                }
            }
        }
        if let Ok(h) = road_heading(inputs[0].0, inputs[0].1, lateral.1) {
            prop_assert!(h.is_finite());
        }
    }

    #[test]
    fn footprint_queries_never_panic(fp in footprint(), p in point(), margin in f32_or(0.1)) {
        let _ = (fp.contains(p), fp.distance_to(p), fp.circumradius(), fp.inflated(margin));
        let _ = (Footprint::rectangle(fp.half_length_m, fp.half_width_m), Footprint::square(margin));
        if fp.validate().is_ok() {
            prop_assert!(fp.distance_to(p) >= 0.0 || p.x.is_nan() || p.y.is_nan());
        }
    }
}

proptest! {
    // The local planner runs blur, bias, A*, band and DWA: fewer cases keep it quick.
    #![proptest_config(ProptestConfig::with_cases(32))]

    #[test]
    fn local_planning_never_panics(
        n_size in usize_or(4),
        unknown_value in f32_or(0.99),
        bias in (f32_or(0.99), f32_or(2.0)),
        max_cells in usize_or(1 << 24),
        band in band_params(),
        dwa in dwa_params(),
        fp in footprint(),
        velocity in velocity(),
        obstacles in prop::collection::vec(point(), 0..6),
        goal in prop_oneof![4 => (-1i32..=64, -1i32..=64), 1 => (-3i32..70, -3i32..70)],
        wall in any::<bool>(),
        previous in prop::collection::vec((usize_or(32), usize_or(20)), 0..4),
    ) {
        let mut grid = LocalGrid::new(&LocalGridParams::default()).unwrap();
        if wall {
            for c in 0..64 {
                grid.discrete_mut().set(c, 40, OCCUPIED);
            }
        }
        let mut params = LocalPlanParams::default();
        params.blur.n_size = n_size;
        params.blur.unknown_value = unknown_value;
        params.bias = PathBiasParams { cap: bias.0, obstacle_clearance_cells: bias.1 };
        params.band = band;
        params.dwa = dwa;
        params.footprint = fp;
        let input = LocalPlanInput {
            grid: &grid,
            obstacles: &obstacles,
            goal: RingCell { col: goal.0, row: goal.1 },
            previous_path: &previous,
            velocity,
            heading_offset_rad: 0.0,
        };
        match plan_local(&input, &params, &mut AstarSearch::with_max_cells(max_cells)) {
            Ok(plan) => match plan.command {
                LocalCommand::Dwa(cmd) => prop_assert!(finite(cmd.velocity)),
                LocalCommand::Fallback(Fallback::Straight { free_meters }) => {
                    prop_assert!(free_meters.is_finite() && free_meters > 0.0);
                }
                LocalCommand::Fallback(Fallback::Spin) => {}
            },
            Err(e) => prop_assert!(!matches!(e, NavError::EmptyInput { .. }), "{e}"),
        }
        let _ = straight_ahead(&grid, fp.half_width_m, fp.half_length_m);
    }
}
