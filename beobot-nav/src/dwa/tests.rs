use super::*;
use proptest::prelude::*;

fn p(x: f32, y: f32) -> Point2<f32> {
    Point2::new(x, y)
}

/// Obstacles in `first_contact`'s layout, sorted by range.
fn obs(points: &[[f64; 2]]) -> Sorted {
    let mut v: Vec<_> = points
        .iter()
        .map(|p| [p[0], p[1], p[0].hypot(p[1])])
        .collect();
    v.sort_by(|a, b| a[2].total_cmp(&b[2]));
    Sorted::new(v)
}

#[test]
fn arc_pose_by_hand() {
    let s = arc_pose(Velocity::new(0.5, 0.0), 0.8);
    assert_eq!(
        (s.translation.x, s.translation.y, s.rotation.angle()),
        (0.4, 0.0, 0.0)
    );
    // v = 1, w = 1 for pi/2 s: r = 1, ends at (1, 1) facing +y.
    let q = arc_pose(Velocity::new(1.0, 1.0), std::f32::consts::FRAC_PI_2);
    assert!((q.translation.x - 1.0).abs() < 1e-6);
    assert!((q.translation.y - 1.0).abs() < 1e-6);
    assert!((q.rotation.angle() - std::f32::consts::FRAC_PI_2).abs() < 1e-6);
    // Turning right mirrors it.
    let m = arc_pose(Velocity::new(1.0, -1.0), std::f32::consts::FRAC_PI_2);
    assert!((m.translation.y + 1.0).abs() < 1e-6);
}

#[test]
fn window_samples_ends_and_step_multiples() {
    let w = window(0.5, 4.0, 0.3, 0.9, 0.1);
    let expect = [0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9];
    assert_eq!(w.len(), expect.len());
    for (a, b) in w.iter().zip(expect) {
        assert!((a - b).abs() < 1e-6, "{w:?}");
    }
    // Acceleration-limited: 0.0 +- 0.25 gives -0.25, -0.2, ..., 0.2, 0.25.
    let r = window(0.0, 0.25, -2.0, 2.0, 0.1);
    assert_eq!(r.len(), 7);
    assert!((r[0] + 0.25).abs() < 1e-6 && (r[6] - 0.25).abs() < 1e-6);
    assert!(r[3].abs() < 1e-9);
    // Stopped robot that cannot reach the minimum speed: collapses to the minimum.
    assert_eq!(window(0.0, 0.1, 0.3, 0.9, 0.1), vec![0.30000001192092896]);
}

#[test]
fn first_contact_straight_and_turning_by_hand() {
    let body = Body { hx: 0.3, hy: 0.2 };
    // Straight at 0.5 m/s towards a point 2 m ahead: the front edge reaches it after 1.7 m.
    let t = first_contact(&obs(&[[2.0, 0.1]]), &body, 0.5, 0.0, 9.6);
    assert!((t - 3.4).abs() < 1e-12);
    // Beside the swept band or behind: never.
    assert!(first_contact(&obs(&[[2.0, 0.25], [-1.0, 0.0]]), &body, 0.5, 0.0, 9.6).is_infinite());
    // Beyond the look-ahead: ignored.
    assert!(first_contact(&obs(&[[2.0, 0.0]]), &body, 0.5, 0.0, 1.0).is_infinite());
    // v = w = 1 (center (0, 1)), obstacle at (1, 1), a 0.1 m square body: in the body frame
    // the obstacle moves as (cos t, 1 - sin t) and enters through x = 0.05 at t = acos(0.05).
    let small = Body { hx: 0.05, hy: 0.05 };
    let t = first_contact(&obs(&[[1.0, 1.0]]), &small, 1.0, 1.0, 9.6);
    assert!((t - 0.05f64.acos()).abs() < 1e-9, "{t}");
    // Turning right circles (0, -1) instead; (1, 1) is sqrt(5) from it, outside the annulus
    // the body sweeps.
    assert!(first_contact(&obs(&[[1.0, 1.0]]), &small, 1.0, -1.0, 9.6).is_infinite());
    // Rotating right in place with a 0.6 x 0.4 body: the point (0.32, 0) moves as
    // 0.32 (cos t, sin t) in the body frame and enters through x = 0.3 at t = acos(0.3/0.32),
    // where y = 0.111 < 0.2.
    let t = first_contact(&obs(&[[0.32, 0.0]]), &body, 0.0, -1.0, 9.6);
    assert!((t - (0.3f64 / 0.32).acos()).abs() < 1e-9, "{t}");
    // Inside at the start: contact at once.
    assert_eq!(
        first_contact(&obs(&[[0.1, 0.1]]), &body, 0.5, 0.7, 9.6),
        0.0
    );
}

#[test]
fn free_space_goal_ahead_picks_straight_at_the_desired_speed() {
    let params = DwaParams::default();
    let cmd = dwa_command(
        Velocity::new(0.5, 0.0),
        DwaGoal::Heading(0.0),
        &[],
        &Footprint::default(),
        &params,
    )
    .unwrap();
    // v_max = 2.8 * 0.33 - 0.02964 = 0.89436; v_des = 0.8 v_max = 0.715488. Samples 0.3, 0.4,
    // ..., 0.8, 0.89436: 0.7 is closest, cost = 0.01 * 0.015488 / 0.89436 = 1.7317e-4.
    assert_eq!(cmd.velocity.w_radps, 0.0);
    assert!((cmd.velocity.v_mps - 0.7).abs() < 1e-6);
    assert!((cmd.cost - 1.7317e-4).abs() < 1e-7, "{}", cmd.cost);
    assert_eq!(cmd.obstacle_distance_m, 9.6);
    // Arc: origin, delay pose (0.5 m/s for 0.05 s), then 8 samples up to 0.025 + 0.7 * 0.8.
    assert_eq!(cmd.arc.len(), 10);
    assert!((cmd.arc[1].translation.x - 0.025).abs() < 1e-6);
    assert!((cmd.end_pose.translation.x - 0.585).abs() < 1e-6);
    // w_max = (2.8 * 0.1 - 0.02964) * 4 / 0.51 = 1.96369; 7 speeds x 41 rotation speeds.
    assert!((params.max_yaw_rate_radps - 1.963_69).abs() < 1e-4);
    assert_eq!(cmd.evaluated, 7 * 41);
    assert_eq!(cmd.admissible, cmd.evaluated);
}

#[test]
fn goal_heading_to_the_left_is_reached_by_the_matching_turn_rate() {
    // Goal 0.8 rad left, no delay: w dt = 0.8 for w = 1.0 gives zero heading error.
    let params = DwaParams {
        command_delay_s: 0.0,
        ..DwaParams::default()
    };
    let cmd = dwa_command(
        Velocity::new(0.5, 0.0),
        DwaGoal::Heading(0.8),
        &[],
        &Footprint::default(),
        &params,
    )
    .unwrap();
    assert!((cmd.velocity.w_radps - 1.0).abs() < 1e-6);
    assert!((cmd.end_pose.rotation.angle() - 0.8).abs() < 1e-6);
}

#[test]
fn an_obstacle_within_reach_of_the_fast_straight_arc_rules_it_out() {
    // Points 0.8 m ahead across the corridor: at 0.7 m/s the front edge (0.3 m) would reach
    // them after (0.8 - 0.301 - 0.025) / 0.7 = 0.68 s < dt, so that command is out; a slower
    // or turning arc is chosen, and it must be free.
    let wall: Vec<_> = (-6..=6).map(|i| p(0.8, i as f32 * 0.05)).collect();
    let fp = Footprint::default();
    let params = DwaParams::default();
    let cmd = dwa_command(
        Velocity::new(0.5, 0.0),
        DwaGoal::Point(p(3.0, 0.0)),
        &wall,
        &fp,
        &params,
    )
    .unwrap();
    assert_ne!(cmd.velocity, Velocity::new(0.7, 0.0));
    assert!(cmd.admissible < cmd.evaluated);
    let local: Vec<_> = wall.iter().map(|o| cmd.arc[1].inverse() * o).collect();
    assert!(!sampled_hit(
        &local,
        &fp,
        cmd.velocity.v_mps,
        cmd.velocity.w_radps,
        0.8,
        400
    ));
}

#[test]
fn surrounded_robot_gets_no_admissible_command() {
    let ring: Vec<_> = (0..72)
        .map(|i| {
            let a = i as f32 * 5f32.to_radians();
            p(0.45 * a.cos(), 0.45 * a.sin())
        })
        .collect();
    let r = dwa_command(
        Velocity::new(0.5, 0.0),
        DwaGoal::Heading(0.0),
        &ring,
        &Footprint::default(),
        &DwaParams::default(),
    );
    assert_eq!(r, Err(NavError::NoAdmissibleCommand { evaluated: 7 * 41 }));
}

#[test]
fn bad_input_is_a_typed_error() {
    let fp = Footprint::default();
    let params = DwaParams::default();
    let v = Velocity::new(0.5, 0.0);
    assert_eq!(
        dwa_command(v, DwaGoal::Heading(f32::NAN), &[], &fp, &params),
        Err(NavError::NonFinite {
            what: "goal",
            index: 0
        })
    );
    assert_eq!(
        dwa_command(v, DwaGoal::Heading(0.0), &[p(1.0, f32::NAN)], &fp, &params),
        Err(NavError::NonFinite {
            what: "obstacles",
            index: 0
        })
    );
    assert_eq!(
        dwa_command(
            Velocity::new(f32::INFINITY, 0.0),
            DwaGoal::Heading(0.0),
            &[],
            &fp,
            &params
        ),
        Err(NavError::NonFinite {
            what: "current",
            index: 0
        })
    );
    let bad = DwaParams {
        speed_step_mps: 0.0,
        ..params
    };
    assert!(matches!(
        dwa_command(v, DwaGoal::Heading(0.0), &[], &fp, &bad),
        Err(NavError::InvalidParameter {
            name: "speed_step_mps",
            ..
        })
    ));
}

/// Whether the exact footprint hits any obstacle on the arc sampled every `dt / n`.
fn sampled_hit(
    obstacles: &[Point2<f32>],
    fp: &Footprint,
    v: f32,
    w: f32,
    dt: f32,
    n: usize,
) -> bool {
    (0..=n).any(|i| {
        let pose = arc_pose(Velocity::new(v, w), dt * i as f32 / n as f32);
        obstacles.iter().any(|o| fp.contains_at(&pose, *o))
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn chosen_arc_never_collides(
        obstacles in prop::collection::vec((-4.0f32..4.0, -4.0f32..4.0), 0..60),
        v0 in 0.0f32..1.0,
        w0 in -2.0f32..2.0,
        goal in -3.0f32..3.0,
        side in 0.2f32..0.8,
    ) {
        let obstacles: Vec<_> = obstacles.into_iter().map(|(x, y)| p(x, y)).collect();
        let fp = Footprint::square(side).unwrap();
        let params = DwaParams::default();
        match dwa_command(Velocity::new(v0, w0), DwaGoal::Heading(goal), &obstacles, &fp, &params) {
            Ok(cmd) => {
                // Re-simulate from the delay pose, 400 samples over dt, exact footprint.
                let delay = cmd.arc[1];
                let local: Vec<_> = obstacles.iter().map(|o| delay.inverse() * o).collect();
                prop_assert!(!sampled_hit(&local, &fp, cmd.velocity.v_mps, cmd.velocity.w_radps,
                    params.sim_time_s, 400));
                let brake = cmd.velocity.v_mps.powi(2) / (2.0 * params.accel_mps2);
                prop_assert!(cmd.obstacle_distance_m >= brake);
                prop_assert!(cmd.cost.is_finite() && cmd.cost >= 0.0);
            }
            Err(e) => {
                let expected = matches!(e, NavError::NoAdmissibleCommand { .. });
                prop_assert!(expected, "{:?}", e);
            }
        }
    }

    #[test]
    fn early_exit_gives_the_minimum_over_single_obstacles(
        points in prop::collection::vec((-5.0f64..5.0, -5.0f64..5.0), 0..40),
        v in 0.0f64..1.0, w in -2.0f64..2.0,
    ) {
        let body = Body { hx: 0.3, hy: 0.25 };
        let all: Vec<[f64; 2]> = points.iter().map(|&(x, y)| [x, y]).collect();
        let joint = first_contact(&obs(&all), &body, v, w, 9.6);
        let single = all
            .iter()
            .map(|p| first_contact(&obs(&[*p]), &body, v, w, 9.6))
            .fold(f64::INFINITY, f64::min);
        prop_assert_eq!(joint, single);
    }

    #[test]
    fn first_contact_matches_dense_sampling(
        ox in -3.0f64..3.0, oy in -3.0f64..3.0,
        v in 0.0f64..1.0, w in -2.0f64..2.0,
    ) {
        let body = Body { hx: 0.3, hy: 0.25 };
        let t = first_contact(&obs(&[[ox, oy]]), &body, v, w, 9.6);
        let fp = Footprint { half_length_m: 0.3, half_width_m: 0.25 };
        let o = [p(ox as f32, oy as f32)];
        if t == 0.0 {
            prop_assert!(fp.inflated(1e-3).contains(o[0]));
            return Ok(());
        }
        let horizon = if t.is_finite() { t } else { 3.0 };
        // Never inside before the predicted contact (up to rounding).
        let before = (horizon - 1e-4).max(0.0) as f32;
        prop_assert!(!sampled_hit(&o, &fp.inflated(-1e-4), v as f32, w as f32, before, 2000));
        if t.is_finite() {
            // At the contact the point lies on the footprint's boundary.
            let pose = arc_pose(Velocity::new(v as f32, w as f32), t as f32);
            let local = pose.inverse() * o[0];
            prop_assert!(fp.distance_to(local) < 1e-3, "t={t} local={local:?}");
        }
    }
}
