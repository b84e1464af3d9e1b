use super::*;
use nalgebra::Point2;
use std::f32::consts::FRAC_PI_2;

/// East 20 m, then north 20 m.
fn l_map() -> TopologicalMap {
    TopologicalMap::new(
        vec![
            Point2::new(0.0, 0.0),
            Point2::new(20.0, 0.0),
            Point2::new(20.0, 20.0),
        ],
        vec![[0, 1], [1, 2]],
        vec![vec![0], vec![1]],
    )
    .unwrap()
}

/// A 270° scan of walls `half_width` either side (robot frame, heading along them).
fn corridor(half_width: f32) -> LaserScan {
    closed_corridor(half_width, f32::INFINITY)
}

/// [`corridor`] closed by a wall across it `end_m` ahead.
fn closed_corridor(half_width: f32, end_m: f32) -> LaserScan {
    let n = 271;
    let step = 1f32.to_radians();
    let first = -135f32.to_radians();
    let ranges = (0..n)
        .map(|i| {
            let a = first + step * i as f32;
            let side = if a.sin().abs() > 1e-3 {
                half_width / a.sin().abs()
            } else {
                f32::INFINITY
            };
            let end = if a.cos() > 1e-3 {
                end_m / a.cos()
            } else {
                f32::INFINITY
            };
            side.min(end).min(30.0)
        })
        .collect();
    LaserScan::evenly_spaced(ranges, first, step, 0.03, 30.0)
}

/// The mode at each 10 Hz step `ks` of `i` (its time set per step).
fn modes_at(nav: &mut Navigator, i: &mut NavInput<'_>, ks: std::ops::Range<i32>) -> Vec<NavMode> {
    ks.map(|k| {
        i.time_s = 0.1 * f64::from(k);
        nav.step(i).unwrap().mode
    })
    .collect()
}

fn input<'a>(
    t: f64,
    segment: usize,
    fraction: f64,
    heading: f32,
    road: Option<RoadObservation>,
    scan: &'a LaserScan,
) -> NavInput<'a> {
    NavInput {
        time_s: t,
        pose: PoseEstimate {
            segment,
            fraction,
            heading_rad: heading,
        },
        road,
        scan,
        odometry: Odometry {
            velocity: Velocity::new(0.5, 0.0),
            travelled_m: 0.05,
            turned_rad: 0.0,
        },
        since_match_s: None,
    }
}

/// The defaults, with a leg's end taken on the first estimate there whatever the odometry.
fn at_once() -> NavigatorParams {
    NavigatorParams {
        leg_end_confirm_s: 0.0,
        ..estimate_only()
    }
}

/// The defaults, without the odometry check of a leg's end.
fn estimate_only() -> NavigatorParams {
    NavigatorParams {
        leg_odometry_slack_m: f32::INFINITY,
        ..NavigatorParams::default()
    }
}

fn centerd() -> NavigatorParams {
    NavigatorParams {
        lateral_target: LateralTarget::Offset(0.0),
        ..NavigatorParams::default()
    }
}

#[test]
fn follows_a_corridor_straight() {
    let mut nav = Navigator::new(&l_map(), &[0, 1], NavigatorParams::default()).unwrap();
    let scan = corridor(2.0);
    let road = RoadObservation {
        heading_rad: 0.0,
        lateral_m: 0.0,
    };
    let out = nav
        .step(&input(0.0, 0, 0.2, 0.0, Some(road), &scan))
        .unwrap();
    assert_eq!(out.mode, NavMode::Following);
    assert!(out.velocity.v_mps >= 0.6, "{out:?}");
    assert_eq!(out.velocity.w_radps, 0.0);
    assert_eq!(out.leg, 0);
    assert_eq!(out.road_heading_rad, Some(0.0));
}

#[test]
fn lateral_lock_turns_back_to_the_center() {
    // The robot is 0.5 m left of the center; held at the center, the filtered deviation
    // grows by 5 mm a step and the 2.5x eq. 5.7 term steers right (w < 0).
    let mut nav = Navigator::new(&l_map(), &[0, 1], centerd()).unwrap();
    let scan = corridor(2.0);
    let road = RoadObservation {
        heading_rad: 0.0,
        lateral_m: 0.5,
    };
    let mut last = None;
    for k in 0..60 {
        last = Some(
            nav.step(&input(k as f64 * 0.1, 0, 0.2, 0.0, Some(road), &scan))
                .unwrap(),
        );
    }
    let out = last.take().unwrap();
    assert!((out.lateral_deviation_m + 0.3).abs() < 1e-4, "{out:?}");
    assert!(out.velocity.w_radps < 0.0, "{out:?}");
    // Locked (the default), the same offset is where the robot stays: no correction.
    let mut nav = Navigator::new(&l_map(), &[0, 1], NavigatorParams::default()).unwrap();
    for k in 0..60 {
        last = Some(
            nav.step(&input(k as f64 * 0.1, 0, 0.2, 0.0, Some(road), &scan))
                .unwrap(),
        );
    }
    assert_eq!(last.unwrap().lateral_deviation_m, 0.0);
}

#[test]
fn turns_at_the_intersection_then_follows_the_next_leg() {
    let mut nav = Navigator::new(&l_map(), &[0, 1], at_once()).unwrap();
    let scan = corridor(3.0);
    // 0.2 m before the end of the 20 m leg: turn left to the north segment's heading.
    let out = nav.step(&input(0.0, 0, 0.99, 0.0, None, &scan)).unwrap();
    assert_eq!(
        out.mode,
        NavMode::Turning {
            target_rad: FRAC_PI_2
        }
    );
    assert_eq!(out.velocity.v_mps, 0.0);
    assert!(out.velocity.w_radps > 0.9);
    // Counter-clockwise: a negative BeoPilot rotation command.
    assert!(out.motor.rotation < 0.0);
    // Integrate the PID's command: within 5 deg in under 2 s (5.2.2.3: "less than two seconds").
    let mut heading = 0.0f32;
    let mut t = 0.0f64;
    let mut w = out.velocity.w_radps;
    while nav.leg() == 0 {
        heading += w * 0.1;
        t += 0.1;
        assert!(t < 2.0, "turn took too long (heading {heading})");
        let o = nav.step(&input(t, 0, 0.99, heading, None, &scan)).unwrap();
        w = o.velocity.w_radps;
    }
    assert!((heading - FRAC_PI_2).abs() <= 5f32.to_radians());
    let out = nav
        .step(&input(3.0, 1, 0.01, heading, None, &scan))
        .unwrap();
    assert_eq!(out.mode, NavMode::Following);
    assert_eq!(out.leg, 1);
}

#[test]
fn after_a_turn_a_lagging_estimate_does_not_turn_the_robot_back() {
    // The turn is done (leg 1, heading north) but the estimate is still at the end of the
    // east segment, as when a late landmark match held it back. Without a road observation
    // the robot keeps to the new leg's direction, not the east segment's (a right turn
    // back into the road it has left).
    let mut nav = Navigator::new(&l_map(), &[0, 1], estimate_only()).unwrap();
    let scan = corridor(3.0);
    let mut heading = 0.0f32;
    let mut t = 0.0f64;
    while nav.leg() == 0 {
        let o = nav.step(&input(t, 0, 0.99, heading, None, &scan)).unwrap();
        heading += o.velocity.w_radps * 0.1;
        t += 0.1;
        assert!(t < 3.0, "no turn");
    }
    for k in 0..10 {
        let out = nav
            .step(&input(
                t + 0.1 * f64::from(k),
                0,
                0.99,
                heading,
                None,
                &scan,
            ))
            .unwrap();
        assert_eq!(out.leg, 1);
        assert_eq!(out.mode, NavMode::Following);
        let rel = out.road_heading_rad.unwrap();
        assert!((rel - wrap(FRAC_PI_2 - heading)).abs() < 1e-4, "{out:?}");
        assert!(rel.abs() <= 5f32.to_radians(), "{out:?}");
    }
    // Back on the leg's segment, the map's direction there.
    let out = nav
        .step(&input(t + 2.0, 1, 0.5, heading, None, &scan))
        .unwrap();
    assert!((out.road_heading_rad.unwrap() - wrap(FRAC_PI_2 - heading)).abs() < 1e-3);
}

#[test]
fn straight_continuations_need_no_turn() {
    let map = TopologicalMap::new(
        vec![
            Point2::new(0.0, 0.0),
            Point2::new(10.0, 0.0),
            Point2::new(20.0, 0.5),
        ],
        vec![[0, 1], [1, 2]],
        vec![vec![0], vec![1]],
    )
    .unwrap();
    let mut nav = Navigator::new(&map, &[0, 1], at_once()).unwrap();
    let scan = corridor(3.0);
    let out = nav.step(&input(0.0, 0, 0.99, 0.0, None, &scan)).unwrap();
    assert_eq!(out.mode, NavMode::Following);
    assert_eq!(out.leg, 1);
}

#[test]
fn stops_at_the_destination() {
    let mut nav = Navigator::new(&l_map(), &[0, 1], at_once()).unwrap();
    nav.restart_at(1).unwrap();
    let scan = corridor(3.0);
    let out = nav
        .step(&input(0.0, 1, 0.98, FRAC_PI_2, None, &scan))
        .unwrap();
    assert_eq!(out.mode, NavMode::Arrived);
    assert_eq!(out.velocity, Velocity::default());
    assert_eq!(out.motor, MotorCommand::default());
    assert!(nav.arrived());
    // It stays stopped.
    let out = nav.step(&input(0.1, 1, 0.5, 0.0, None, &scan)).unwrap();
    assert_eq!(out.mode, NavMode::Arrived);
}

#[test]
fn no_landmark_match_for_five_seconds_spins_once() {
    let mut nav = Navigator::new(&l_map(), &[0, 1], NavigatorParams::default()).unwrap();
    let scan = corridor(3.0);
    let mut i = input(0.0, 0, 0.2, 0.0, None, &scan);
    i.since_match_s = Some(4.9);
    assert_eq!(nav.step(&i).unwrap().mode, NavMode::Following);
    i.time_s = 0.1;
    i.since_match_s = Some(5.0);
    let out = nav.step(&i).unwrap();
    assert_eq!(out.mode, NavMode::Spinning(SpinReason::NoMatch));
    assert_eq!(out.velocity.v_mps, 0.0);
    // 360 degrees later it follows again, and does not spin again until a new match.
    i.time_s = 0.2;
    i.odometry.turned_rad = TAU;
    i.since_match_s = Some(9.0);
    assert_eq!(nav.step(&i).unwrap().mode, NavMode::Following);
    i.odometry.turned_rad = 0.0;
    i.time_s = 0.3;
    assert_eq!(nav.step(&i).unwrap().mode, NavMode::Following);
}

#[test]
fn boxed_in_robot_spins() {
    let mut nav = Navigator::new(&l_map(), &[0, 1], NavigatorParams::default()).unwrap();
    // Walls 0.7 m away all round: no path, and less than two robot lengths ahead.
    let n = 1081;
    let step = 0.25f32.to_radians();
    let first = -135f32.to_radians();
    let ranges = (0..n)
        .map(|i| {
            let a = first + step * i as f32;
            0.7 / a.cos().abs().max(a.sin().abs())
        })
        .collect();
    let scan = LaserScan::evenly_spaced(ranges, first, step, 0.03, 30.0);
    let mut i = input(0.0, 0, 0.2, 0.0, None, &scan);
    i.odometry = Odometry::default();
    // First it waits for the way to clear ...
    let out = nav.step(&i).unwrap();
    assert_eq!(out.mode, NavMode::Blocked);
    assert_eq!(out.velocity, Velocity::default());
    // ... then, 2 s later, it is truly stuck and spins.
    i.time_s = 2.1;
    let out = nav.step(&i).unwrap();
    assert_eq!(out.mode, NavMode::Spinning(SpinReason::DeadEnd), "{out:?}");
    assert_eq!(out.velocity.v_mps, 0.0);
    assert!(out.velocity.w_radps > 0.0);
}

#[test]
fn bad_routes_and_inputs_are_errors() {
    let map = l_map();
    assert!(matches!(
        Navigator::new(&map, &[], NavigatorParams::default()),
        Err(NavError::EmptyInput { .. })
    ));
    assert!(Navigator::new(&map, &[1, 0], NavigatorParams::default()).is_err());
    assert!(Navigator::new(&map, &[7], NavigatorParams::default()).is_err());
    let bad = NavigatorParams {
        obstacle_stride: 0,
        ..NavigatorParams::default()
    };
    assert!(Navigator::new(&map, &[0], bad).is_err());
    let mut nav = Navigator::new(&map, &[0, 1], NavigatorParams::default()).unwrap();
    let scan = corridor(2.0);
    assert!(
        nav.step(&input(0.0, 0, 0.2, f32::NAN, None, &scan))
            .is_err()
    );
    assert!(nav.step(&input(0.0, 5, 0.2, 0.0, None, &scan)).is_err());
    assert!(nav.step(&input(0.0, 0, 1.5, 0.0, None, &scan)).is_err());
    nav.step(&input(1.0, 0, 0.2, 0.0, None, &scan)).unwrap();
    assert!(nav.step(&input(0.5, 0, 0.2, 0.0, None, &scan)).is_err());
}

#[test]
fn the_lateral_correction_stops_when_the_offsets_stop() {
    // 0.5 m left of the center for 6 s: the correction steers right. Then the road
    // recognizer drops out (an open plaza): after road_timeout_s the robot follows the
    // map's road straight instead of turning by the held correction all the way across.
    let mut nav = Navigator::new(&l_map(), &[0, 1], centerd()).unwrap();
    let scan = corridor(2.0);
    let road = RoadObservation {
        heading_rad: 0.0,
        lateral_m: 0.5,
    };
    for k in 0..60 {
        nav.step(&input(k as f64 * 0.1, 0, 0.2, 0.0, Some(road), &scan))
            .unwrap();
    }
    let held = nav.step(&input(6.1, 0, 0.2, 0.0, None, &scan)).unwrap();
    assert!(held.velocity.w_radps < 0.0, "within the timeout: {held:?}");
    let stale = nav.step(&input(6.8, 0, 0.2, 0.0, None, &scan)).unwrap();
    assert_eq!(stale.velocity.w_radps, 0.0, "{stale:?}");
    assert!(
        stale.lateral_deviation_m < -0.2,
        "the filter keeps its state: {stale:?}"
    );
}

#[test]
fn an_estimate_on_a_side_road_at_the_legs_end_starts_the_turn() {
    // East 20 m, then north; a 12 m side road continues east from the corner. The
    // localizer puts the robot on the side road: the leg's end is past, the turn starts.
    let map = TopologicalMap::new(
        vec![
            Point2::new(0.0, 0.0),
            Point2::new(20.0, 0.0),
            Point2::new(20.0, 20.0),
            Point2::new(32.0, 0.0),
        ],
        vec![[0, 1], [1, 2], [1, 3]],
        vec![vec![0], vec![1], vec![2]],
    )
    .unwrap();
    let mut nav = Navigator::new(&map, &[0, 1], at_once()).unwrap();
    let scan = corridor(2.0);
    let out = nav.step(&input(0.0, 2, 0.1, 0.0, None, &scan)).unwrap();
    assert!(
        matches!(out.mode, NavMode::Turning { target_rad } if (target_rad - FRAC_PI_2).abs() < 1e-4),
        "{out:?}"
    );
}

#[test]
fn an_estimate_that_jumps_to_the_next_leg_for_a_frame_starts_no_turn() {
    // 8 m into the 20 m east leg, the estimate jumps onto the north segment for two
    // frames and back (the cluster mean flipping to another particle cluster): the robot
    // follows on. An estimate that stays at the leg's end starts the turn on its fourth
    // frame (0.25 s).
    let mut nav = Navigator::new(&l_map(), &[0, 1], estimate_only()).unwrap();
    let scan = corridor(3.0);
    let road = Some(RoadObservation {
        heading_rad: 0.0,
        lateral_m: 0.0,
    });
    let track = [(0, 0.4), (1, 0.3), (1, 0.3), (0, 0.41), (0, 0.42)];
    for (k, &(segment, fraction)) in track.iter().enumerate() {
        let out = nav
            .step(&input(0.1 * k as f64, segment, fraction, 0.0, road, &scan))
            .unwrap();
        assert_eq!(out.mode, NavMode::Following, "frame {k}: {out:?}");
        assert_eq!(out.leg, 0);
        assert!(out.velocity.v_mps > 0.0, "frame {k}: {out:?}");
    }
    let modes: Vec<NavMode> = (5..9)
        .map(|k| {
            nav.step(&input(0.1 * f64::from(k), 0, 0.995, 0.0, road, &scan))
                .unwrap()
                .mode
        })
        .collect();
    assert!(
        modes[..3].iter().all(|m| *m == NavMode::Following),
        "{modes:?}"
    );
    assert_eq!(
        modes[3],
        NavMode::Turning {
            target_rad: FRAC_PI_2
        }
    );
}

#[test]
fn an_estimate_ahead_of_the_odometry_ends_no_leg() {
    // The estimate puts the robot at the end of the 20 m north leg (the destination) after
    // 5 m of travel on it, as when the cluster mean jumps onto the particles piled up at a
    // dead end: the robot drives on. With the leg's length less 1 m and 1 % driven, it
    // stops.
    let mut nav = Navigator::new(&l_map(), &[1], NavigatorParams::default()).unwrap();
    let scan = corridor(3.0);
    let road = Some(RoadObservation {
        heading_rad: 0.0,
        lateral_m: 0.0,
    });
    let mut i = input(0.0, 0, 0.5, FRAC_PI_2, road, &scan);
    i.pose.segment = 1;
    i.odometry.travelled_m = 5.0;
    for k in 0..10 {
        i.time_s = 0.1 * f64::from(k);
        i.pose.fraction = if k == 0 { 0.25 } else { 0.99 };
        let out = nav.step(&i).unwrap();
        assert_eq!(out.mode, NavMode::Following, "step {k}: {out:?}");
        i.odometry.travelled_m = 0.05;
    }
    // 5.45 m so far; 20 − 0.2 − 1 = 18.8 m needed.
    i.odometry.travelled_m = 13.3;
    i.time_s = 1.0;
    assert_eq!(nav.step(&i).unwrap().mode, NavMode::Following);
    i.odometry.travelled_m = 0.05;
    let modes = modes_at(&mut nav, &mut i, 11..16);
    assert_eq!(modes[0], NavMode::Following, "{modes:?}");
    assert_eq!(*modes.last().unwrap(), NavMode::Arrived, "{modes:?}");
    // After an operator moved the robot the leg's travel is unknown: the estimate counts.
    let mut nav = Navigator::new(&l_map(), &[0, 1], NavigatorParams::default()).unwrap();
    nav.restart_at(1).unwrap();
    let mut i = input(0.0, 1, 0.99, FRAC_PI_2, road, &scan);
    let mut last = NavMode::Following;
    for k in 0..4 {
        i.time_s = 0.1 * f64::from(k);
        last = nav.step(&i).unwrap().mode;
    }
    assert_eq!(last, NavMode::Arrived);
}

#[test]
fn a_spin_on_the_way_keeps_the_legs_travel() {
    // 19 m driven on the 20 m north leg, then the 5 s no-match spin (which re-locks the
    // lateral position): the travel still counts, and the robot stops at the destination.
    let mut nav = Navigator::new(&l_map(), &[1], NavigatorParams::default()).unwrap();
    let scan = corridor(3.0);
    let mut i = input(0.0, 1, 0.5, FRAC_PI_2, None, &scan);
    i.odometry.travelled_m = 19.0;
    i.since_match_s = Some(1.0);
    assert_eq!(nav.step(&i).unwrap().mode, NavMode::Following);
    i.odometry.travelled_m = 0.0;
    i.time_s = 0.1;
    i.since_match_s = Some(5.0);
    assert_eq!(
        nav.step(&i).unwrap().mode,
        NavMode::Spinning(SpinReason::NoMatch)
    );
    i.time_s = 0.2;
    i.odometry.turned_rad = TAU;
    assert_eq!(nav.step(&i).unwrap().mode, NavMode::Following);
    i.odometry.turned_rad = 0.0;
    i.pose.fraction = 0.99;
    let modes = modes_at(&mut nav, &mut i, 3..7);
    assert_eq!(modes[3], NavMode::Arrived, "{modes:?}");
}

#[test]
fn odometry_past_the_last_legs_end_stops_a_robot_whose_estimate_lags() {
    // 20.5 m driven on the 20 m north leg while the estimate still says 5 m to go: the
    // robot stops (after the 0.25 s confirmation); 10 m to go is beyond the 8 m lag, and
    // with no lag allowed it drives on.
    let scan = corridor(3.0);
    let run = |fraction: f64, params: NavigatorParams| {
        let mut nav = Navigator::new(&l_map(), &[1], params).unwrap();
        let mut i = input(0.0, 1, fraction, FRAC_PI_2, None, &scan);
        i.odometry.travelled_m = 20.5;
        (0..5)
            .map(|k| {
                i.time_s = 0.1 * f64::from(k);
                let mode = nav.step(&i).unwrap().mode;
                i.odometry.travelled_m = 0.0;
                mode
            })
            .collect::<Vec<NavMode>>()
    };
    let modes = run(0.75, NavigatorParams::default());
    assert_eq!(modes[0], NavMode::Following, "{modes:?}");
    assert_eq!(*modes.last().unwrap(), NavMode::Arrived, "{modes:?}");
    let far = run(0.5, NavigatorParams::default());
    assert!(far.iter().all(|m| *m == NavMode::Following), "{far:?}");
    let no_lag = run(
        0.75,
        NavigatorParams {
            arrival_lag_m: 0.0,
            ..NavigatorParams::default()
        },
    );
    assert!(
        no_lag.iter().all(|m| *m == NavMode::Following),
        "{no_lag:?}"
    );
}

#[test]
fn the_last_meters_aim_at_the_destination_not_past_the_roads_end() {
    // 3 m before the destination, with the road closed 3 m beyond it: the ring goal
    // (7.35 m ahead) lies behind the closing wall, 6 m ahead. The path ends at the
    // destination instead, 3 m (20 cells) ahead, and the robot drives straight on.
    let scan = closed_corridor(3.0, 6.0);
    let run = |final_goal_min_m: f32, fraction: f64| {
        let params = NavigatorParams {
            final_goal_min_m,
            ..estimate_only()
        };
        let mut nav = Navigator::new(&l_map(), &[0, 1], params).unwrap();
        nav.restart_at(1).unwrap();
        let out = nav
            .step(&input(0.0, 1, fraction, FRAC_PI_2, None, &scan))
            .unwrap();
        (out, nav.path_cells().last().copied())
    };
    let (out, end) = run(NavigatorParams::default().final_goal_min_m, 0.85);
    assert_eq!(out.mode, NavMode::Following, "{out:?}");
    assert!(
        out.velocity.v_mps > 0.3 && out.velocity.w_radps.abs() < 0.2,
        "{out:?}"
    );
    assert_eq!(end, Some((32, 28)), "the path ends 3 m ahead");
    // 0.5 m before it, the goal stays the minimum 1.5 m (10 cells) ahead.
    assert_eq!(run(1.5, 0.975).1, Some((32, 38)));
    // A minimum beyond the ring keeps the goal there (the dissertation's): the path heads
    // for the ring, not the destination.
    let (_, end) = run(10.0, 0.85);
    assert_ne!(end, Some((32, 28)));
}
