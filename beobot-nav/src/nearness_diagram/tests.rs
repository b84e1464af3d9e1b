use super::*;
use proptest::prelude::*;

const R: f32 = 0.3;

/// A full 360-deg scan, one reading per 2-deg sector, all at `base` meters.
fn ring(base: f32) -> (Vec<f32>, Vec<f32>) {
    let angles = (0..180)
        .map(|i| (-180.0 + 2.0 * i as f32).to_radians())
        .collect();
    (vec![base; 180], angles)
}

/// Sets the reading at `deg` (a multiple of 2) to `range`.
fn set(ranges: &mut [f32], deg: i32, range: f32) {
    ranges[((deg + 180) / 2) as usize] = range;
}

fn params() -> NearnessParams {
    NearnessParams::default()
}

#[test]
fn free_space_drives_at_the_goal() {
    let (ranges, angles) = ring(f32::INFINITY);
    let nd = nearness_diagram(&ranges, &angles, Point2::new(1.0, 1.0), R, &params()).unwrap();
    assert_eq!(nd.situation, NdSituation::HighSafetyGoalInRegion);
    assert!((nd.direction_rad - std::f32::consts::FRAC_PI_4).abs() < 1e-6);
    let p = params();
    let s = std::f32::consts::FRAC_1_SQRT_2;
    assert!((nd.velocity.v_mps - p.max_speed_mps * s).abs() < 1e-6);
    assert!((nd.velocity.w_radps - p.max_yaw_rate_radps * s).abs() < 1e-6);
}

#[test]
fn one_obstacle_in_the_zone_is_low_safety_1() {
    // One reading 0.45 m away at 20 deg left; zone = 0.6 m, c = (0.45 - 0.3) / 0.3 = 0.5.
    let (mut ranges, angles) = ring(f32::INFINITY);
    set(&mut ranges, 20, 0.45);
    let nd = nearness_diagram(&ranges, &angles, Point2::new(2.0, 0.0), R, &params()).unwrap();
    assert_eq!(nd.situation, NdSituation::LowSafety1);
    assert_eq!(nd.closest_left_m, Some(0.45));
    // theta_p = 0 (goal); away = 20 - 180 = -160 deg; theta = 0 + 0.5 * -160 = -80 deg.
    assert!((nd.direction_rad.to_degrees() + 80.0).abs() < 1e-3);
    // k = 0.5: v = 0.5 v_max cos 80, w = 0.5 w_max sin(-80).
    let p = params();
    let t = (-80f32).to_radians();
    assert!((nd.velocity.v_mps - 0.5 * p.max_speed_mps * t.cos()).abs() < 1e-5);
    assert!((nd.velocity.w_radps - 0.5 * p.max_yaw_rate_radps * t.sin()).abs() < 1e-5);
}

#[test]
fn obstacles_on_both_sides_are_low_safety_2() {
    // Left at +40 deg, 0.45 m (c_l = 0.5); right at -40 deg, 0.55 m (c_r = 0.8333). The
    // points are 0.647 m apart, wider than the robot, so the valley between them holds the
    // goal: theta_p = 0 and theta = (0.5 - 0.8333) / 1.3333 * pi/2 = -22.5 deg.
    let (mut ranges, angles) = ring(f32::INFINITY);
    set(&mut ranges, 40, 0.45);
    set(&mut ranges, -40, 0.55);
    let nd = nearness_diagram(&ranges, &angles, Point2::new(2.0, 0.0), R, &params()).unwrap();
    assert_eq!(nd.situation, NdSituation::LowSafety2);
    assert!(
        (nd.direction_rad.to_degrees() + 22.5).abs() < 1e-3,
        "{}",
        nd.direction_rad.to_degrees()
    );
    let p = params();
    let t = (-22.5f32).to_radians();
    assert!((nd.velocity.v_mps - 0.5 * p.max_speed_mps * t.cos()).abs() < 1e-5);
    assert!((nd.velocity.w_radps - 0.5 * p.max_yaw_rate_radps * t.sin()).abs() < 1e-5);
}

#[test]
fn narrow_opening_away_from_the_goal_is_hsnr_along_its_bisector() {
    // Walls at 3 m all round, an opening at 6 m from 20 to 40 deg (11 sectors, 22 deg:
    // narrow); the flanking points at 18 and 42 deg are 2 * 3 * sin 12 = 1.25 m apart.
    let (mut ranges, angles) = ring(3.0);
    for deg in (20..=40).step_by(2) {
        set(&mut ranges, deg, 6.0);
    }
    let nd = nearness_diagram(&ranges, &angles, Point2::new(0.0, 5.0), R, &params()).unwrap();
    assert_eq!(nd.situation, NdSituation::HighSafetyNarrowRegion);
    assert_eq!(nd.valley, (100, 110));
    assert!((nd.direction_rad.to_degrees() - 30.0).abs() < 1e-3);
    let p = params();
    let t = 30f32.to_radians();
    assert!((nd.velocity.v_mps - p.max_speed_mps * t.cos()).abs() < 1e-5);
    assert!((nd.velocity.w_radps - p.max_yaw_rate_radps * t.sin()).abs() < 1e-5);
}

#[test]
fn wide_opening_away_from_the_goal_is_hswr_past_its_nearest_gap() {
    // Walls at 3 m, an opening at 8 m from 0 to 120 deg (61 sectors > 45: wide); goal at
    // -90 deg. The gap nearest the goal is at 0 deg, its obstacle at -2 deg, 3 m:
    // theta = -2 deg + atan(0.6 / 3) = 0.162490 rad.
    let (mut ranges, angles) = ring(3.0);
    for deg in (0..=120).step_by(2) {
        set(&mut ranges, deg, 8.0);
    }
    let nd = nearness_diagram(&ranges, &angles, Point2::new(0.0, -5.0), R, &params()).unwrap();
    assert_eq!(nd.situation, NdSituation::HighSafetyWideRegion);
    assert!(
        (nd.direction_rad - 0.162_490).abs() < 1e-5,
        "{}",
        nd.direction_rad
    );
}

#[test]
fn goal_inside_the_opening_is_hsgr() {
    let (mut ranges, angles) = ring(3.0);
    for deg in (20..=40).step_by(2) {
        set(&mut ranges, deg, 6.0);
    }
    let goal = Point2::new(30f32.to_radians().cos(), 30f32.to_radians().sin()) * 5.0;
    let nd = nearness_diagram(&ranges, &angles, goal, R, &params()).unwrap();
    assert_eq!(nd.situation, NdSituation::HighSafetyGoalInRegion);
    assert!((nd.direction_rad - 30f32.to_radians()).abs() < 1e-5);
}

#[test]
fn a_gap_narrower_than_the_robot_is_not_navigable() {
    // Walls at 1 m with a one-sector hole: its flanks are 2 sin 2 deg = 0.07 m apart.
    let (mut ranges, angles) = ring(1.0);
    set(&mut ranges, 30, 5.0);
    let r = nearness_diagram(&ranges, &angles, Point2::new(2.0, 0.0), R, &params());
    assert_eq!(r, Err(NavError::NoNavigableRegion { regions: 2 }));
}

#[test]
fn a_room_without_gaps_keeps_the_goal_direction() {
    let (ranges, angles) = ring(2.0);
    let nd = nearness_diagram(&ranges, &angles, Point2::new(0.0, 1.0), R, &params()).unwrap();
    assert_eq!(nd.situation, NdSituation::HighSafetyGoalInRegion);
    assert!((nd.direction_rad - std::f32::consts::FRAC_PI_2).abs() < 1e-6);
}

#[test]
fn bad_input_is_a_typed_error() {
    let p = params();
    let g = Point2::new(1.0, 0.0);
    assert_eq!(
        nearness_diagram(&[], &[], g, R, &p),
        Err(NavError::EmptyInput { what: "ranges_m" })
    );
    assert_eq!(
        nearness_diagram(&[1.0], &[0.0, 1.0], g, R, &p),
        Err(NavError::LengthMismatch {
            expected: 1,
            actual: 2
        })
    );
    assert_eq!(
        nearness_diagram(&[1.0, f32::NAN], &[0.0, 1.0], g, R, &p),
        Err(NavError::NonFinite {
            what: "ranges_m",
            index: 1
        })
    );
    assert_eq!(
        nearness_diagram(&[1.0], &[f32::INFINITY], g, R, &p),
        Err(NavError::NonFinite {
            what: "angles_rad",
            index: 0
        })
    );
    assert!(nearness_diagram(&[1.0], &[0.0], Point2::new(f32::NAN, 0.0), R, &p).is_err());
    assert!(nearness_diagram(&[1.0], &[0.0], g, 0.0, &p).is_err());
    let bad = NearnessParams { sectors: 2, ..p };
    assert!(matches!(
        nearness_diagram(&[1.0], &[0.0], g, R, &bad),
        Err(NavError::InvalidParameter {
            name: "sectors",
            ..
        })
    ));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn never_panics_and_commands_are_bounded(
        ranges in prop::collection::vec(prop_oneof![0.0f32..12.0, Just(f32::INFINITY), Just(-1.0f32)], 1..400),
        offset in -10.0f32..10.0,
        spacing in 0.001f32..0.1,
        gx in -5.0f32..5.0, gy in -5.0f32..5.0,
        radius in 0.05f32..1.0,
    ) {
        let angles: Vec<f32> = (0..ranges.len()).map(|i| offset + spacing * i as f32).collect();
        let p = params();
        match nearness_diagram(&ranges, &angles, Point2::new(gx, gy), radius, &p) {
            Ok(nd) => {
                prop_assert!(nd.direction_rad.is_finite());
                prop_assert!(nd.velocity.v_mps >= 0.0 && nd.velocity.v_mps <= p.max_speed_mps + 1e-6, "{:?}", nd);
                prop_assert!(nd.velocity.w_radps.abs() <= p.max_yaw_rate_radps + 1e-6);
                // Without zone obstacles the situation is a high-safety one, and conversely.
                let low = matches!(nd.situation, NdSituation::LowSafety1 | NdSituation::LowSafety2);
                prop_assert_eq!(low, nd.closest_left_m.is_some() || nd.closest_right_m.is_some());
            }
            Err(e) => {
                let expected = matches!(e, NavError::NoNavigableRegion { .. });
                prop_assert!(expected, "{:?}", e);
            }
        }
    }
}

#[test]
fn goal_in_free_space_of_a_closed_room_is_driven_to() {
    // A 270-degree scan of a room: walls 3 m either side and 6 m ahead, nothing unseen but
    // the rear. The front region has no rising gap, yet the goal 5 m ahead is in free space.
    let angles: Vec<f32> = (0..=270).map(|i| (i as f32 - 135.0).to_radians()).collect();
    let ranges: Vec<f32> = angles
        .iter()
        .map(|a| {
            let (c, s) = (a.cos(), a.sin());
            let tx = if c > 1e-6 { 6.0 / c } else { f32::INFINITY };
            let ty = if s.abs() > 1e-6 {
                3.0 / s.abs()
            } else {
                f32::INFINITY
            };
            tx.min(ty)
        })
        .collect();
    let nd = nearness_diagram(
        &ranges,
        &angles,
        Point2::new(5.0, 0.0),
        0.3,
        &NearnessParams::default(),
    )
    .unwrap();
    assert_eq!(nd.situation, NdSituation::HighSafetyGoalInRegion);
    assert_eq!(nd.direction_rad, 0.0);
    assert!(nd.velocity.v_mps > 0.0);
}
