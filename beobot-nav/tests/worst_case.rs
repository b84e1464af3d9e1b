//! The largest inputs the limits allow finish (about a second each in the worst layouts), and
//! one step past a limit is a typed error rather than more work.

use beobot_nav::NavError;
use beobot_nav::dwa::{self, DwaGoal, DwaParams, Velocity, dwa_command};
use beobot_nav::elastic_band::{self, ElasticBandParams, elastic_band};
use beobot_nav::footprint::Footprint;
use nalgebra::Point2;

/// `n` laser points packed into a 0.26 m square beside the robot's path.
fn cluster(n: usize, x: f32, y: f32) -> Vec<Point2<f32>> {
    (0..n)
        .map(|i| Point2::new(x + (i % 128) as f32 * 2e-3, y + (i / 128) as f32 * 2e-3))
        .collect()
}

#[test]
fn dwa_at_its_work_limit() {
    // Windows of 127 x 126 samples: the widest the sample limit allows.
    let p = DwaParams {
        max_speed_mps: 100.0,
        min_speed_mps: 0.0,
        accel_mps2: 1000.0,
        max_yaw_rate_radps: 100.0,
        yaw_accel_radps2: 1000.0,
        speed_step_mps: 0.8,
        yaw_rate_step_radps: 1.6,
        ..DwaParams::default()
    };
    let fp = Footprint::default();
    let v = Velocity::new(50.0, 0.0);
    let arcs = dwa_command(v, DwaGoal::Heading(0.0), &[], &fp, &p)
        .unwrap()
        .evaluated as u64;
    assert!(arcs > 15_000, "{arcs}");
    let most = (dwa::MAX_WORK / arcs) as usize;
    let obstacles = cluster(most, 3.0, 2.0);
    let cmd = dwa_command(v, DwaGoal::Heading(0.0), &obstacles, &fp, &p).unwrap();
    assert!(cmd.velocity.v_mps.is_finite());
    let obstacles = cluster(most + 1, 3.0, 2.0);
    assert!(matches!(
        dwa_command(v, DwaGoal::Heading(0.0), &obstacles, &fp, &p),
        Err(NavError::TooLarge { what: "obstacles", max, .. }) if max == most
    ));
}

#[test]
fn elastic_band_at_its_work_limit() {
    let fp = Footprint::default();
    let params = ElasticBandParams::default().with_iterations(64);
    // 2^20 updates against 2^8 crowded points: MAX_WORK exactly.
    let path: Vec<Point2<f32>> = (0..1 << 14)
        .map(|i| Point2::new(i as f32 * 1e-5, 0.0))
        .collect();
    let obstacles = cluster(256, 0.3, 0.2);
    assert_eq!(
        64 * path.len() as u64 * 256,
        elastic_band::MAX_WORK,
        "the test sits on the limit"
    );
    let band = elastic_band(&path, &obstacles, &fp, &params).unwrap();
    assert!(band.path.iter().all(|p| p.x.is_finite() && p.y.is_finite()));
    let obstacles = cluster(257, 0.3, 0.2);
    assert!(matches!(
        elastic_band(&path, &obstacles, &fp, &params),
        Err(NavError::TooLarge { what: "path", .. })
    ));
}
