use super::*;
use proptest::prelude::*;

#[test]
fn pid_by_hand() {
    let mut pid = Pid::new(PidParams::new(2.0, 0.5, 0.1)).unwrap();
    // e = 1: 2 + 0.5 * 0.1 = 2.05.
    assert!((pid.update(1.0, 0.1).unwrap() - 2.05).abs() < 1e-6);
    // e = 0.5: 1 + 0.5 * 0.15 + 0.1 * (0.5 - 1) / 0.1 = 0.575.
    assert!((pid.update(0.5, 0.1).unwrap() - 0.575).abs() < 1e-6);
    assert!((pid.integral() - 0.15).abs() < 1e-7);
    pid.reset();
    assert!((pid.update(1.0, 0.1).unwrap() - 2.05).abs() < 1e-6);
}

#[test]
fn pid_limits_clamp_integral_and_output() {
    let params = PidParams::new(1.0, 1.0, 0.0)
        .with_integral_limit(0.2)
        .with_output_limit(1.0);
    let mut pid = Pid::new(params).unwrap();
    for _ in 0..10 {
        pid.update(0.5, 0.1).unwrap();
    }
    assert!((pid.integral() - 0.2).abs() < 1e-7);
    // 0.5 + 0.2 = 0.7, inside the output limit.
    assert!((pid.update(0.5, 0.1).unwrap() - 0.7).abs() < 1e-6);
    assert_eq!(pid.update(5.0, 0.1).unwrap(), 1.0);
    assert_eq!(pid.update(-5.0, 0.1).unwrap(), -1.0);
}

#[test]
fn pid_rejects_bad_input_and_keeps_state() {
    let mut pid = Pid::new(PidParams::new(1.0, 1.0, 1.0)).unwrap();
    pid.update(1.0, 0.1).unwrap();
    assert!(matches!(
        pid.update(f32::NAN, 0.1),
        Err(NavError::NonFinite { .. })
    ));
    assert!(matches!(
        pid.update(1.0, 0.0),
        Err(NavError::InvalidParameter { .. })
    ));
    assert!((pid.integral() - 0.1).abs() < 1e-7);
    assert!(Pid::new(PidParams::new(f32::NAN, 0.0, 0.0)).is_err());
    assert!(Pid::new(PidParams::new(1.0, 0.0, 0.0).with_output_limit(-1.0)).is_err());
}

#[test]
fn eq_5_7_matches_figure_5_8() {
    // 22.8 px x 9.525 mm = 0.21717 m; atan(0.21717 / 7.2) = 1.7277 deg.
    let h = road_heading(0.0, 22.8 * 0.009_525, 7.2).unwrap();
    assert!((h.to_degrees() - 1.7277).abs() < 1e-3, "{}", h.to_degrees());
    // Added to the filtered heading, negative to the right.
    let g = road_heading(0.5, -1.0, 2.0).unwrap();
    assert!((g - (0.5 - 0.5f32.atan())).abs() < 1e-7);
    assert!(road_heading(0.0, 0.1, 0.0).is_err());
    assert!(road_heading(f32::NAN, 0.1, 1.0).is_err());
}

#[test]
fn lateral_filter_rate_limits_and_clamps() {
    let params = LateralParams {
        max_deviation_m: 0.012,
        ..LateralParams::default()
    };
    let mut f = LateralFilter::new(params).unwrap();
    assert!((f.update(1.0).unwrap() - 0.005).abs() < 1e-7);
    assert!((f.update(1.0).unwrap() - 0.010).abs() < 1e-7);
    assert!((f.update(1.0).unwrap() - 0.012).abs() < 1e-7);
    // Smaller changes pass through whole.
    assert!((f.update(0.009).unwrap() - 0.009).abs() < 1e-7);
    // eq. 5.7 with long(g) = 7.2 m.
    assert!((f.road_heading(0.1) - (0.1 + (0.009f32 / 7.2).atan())).abs() < 1e-7);
    assert!(f.update(f32::INFINITY).is_err());
    assert!((f.deviation_m() - 0.009).abs() < 1e-7);
    f.reset();
    assert_eq!(f.deviation_m(), 0.0);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]


    #[test]
    fn pid_output_is_bounded(errors in prop::collection::vec(-1e3f32..1e3, 1..50), dt in 1e-3f32..1.0) {
        let mut pid = Pid::new(PidParams::new(3.0, 1.0, 0.5).with_output_limit(2.0).with_integral_limit(1.0)).unwrap();
        for e in errors {
            let u = pid.update(e, dt).unwrap();
            prop_assert!(u.abs() <= 2.0);
            prop_assert!(pid.integral().abs() <= 1.0);
        }
    }
}
