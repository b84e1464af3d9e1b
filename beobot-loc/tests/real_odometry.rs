//! Real-data test of the odometry Kalman filter on the Intel Research Lab log (see
//! testdata/loc/SOURCES.md): the robot's real motion (≈ 560 m, 14,541 odometry poses) is
//! turned into left/right wheel distances, with the wheel geometry mis-calibrated by 4 %
//! (a realistic encoder error that makes the wheel-only heading drift); the laser poses'
//! headings (910, scan-matched) play the absolute IMU heading. The fused heading must stay
//! close to the true heading while the wheel-only heading drifts far away, and the fused
//! distance must equal the logged path length.

use beobot_loc::odometry::{OdometryKalman, OdometryParams, wrap_angle_rad};

const DATA: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../testdata/loc/intel-odometry.txt"
));

#[test]
fn fused_heading_tracks_the_intel_log() {
    let mut odo = Vec::new();
    let mut laser = Vec::new();
    for line in DATA.lines().filter(|l| !l.starts_with('#')) {
        let f: Vec<&str> = line.split_whitespace().collect();
        let v: Vec<f64> = f[1..].iter().map(|x| x.parse().unwrap()).collect();
        match f[0] {
            "O" => odo.push((v[0], v[1], v[2], v[3])),
            "L" => laser.push((v[0], v[3])),
            k => panic!("unknown record {k}"),
        }
    }
    assert_eq!((odo.len(), laser.len()), (14_541, 910));
    let params = OdometryParams::default();
    let b = params.track_width_m;
    let mut fused = OdometryKalman::new(0.0, params);
    let mut wheels_only = OdometryKalman::new(0.0, params);
    let mut path_m = 0.0;
    let mut next_laser = 0;
    let mut fused_err = Vec::new();
    let mut wheel_err = Vec::new();
    for w in odo.windows(2) {
        let ((_, x0, y0, t0), (ts, x1, y1, t1)) = (w[0], w[1]);
        let dtheta = wrap_angle_rad(t1 - t0);
        // Signed travel along the heading (the robot also backs up in this log).
        let ds = (x1 - x0) * t0.cos() + (y1 - y0) * t0.sin();
        path_m += ds;
        // Encoders that over-read the heading change by 4 % (track width mis-calibrated).
        let turn = 1.04 * dtheta * b / 2.0;
        for kf in [&mut fused, &mut wheels_only] {
            kf.predict_wheels(ds - turn, ds + turn).unwrap();
        }
        while next_laser < laser.len() && laser[next_laser].0 <= ts {
            let (_, heading) = laser[next_laser];
            fused.update_imu_heading(heading).unwrap();
            fused_err.push(
                wrap_angle_rad(fused.heading_rad() - heading)
                    .abs()
                    .to_degrees(),
            );
            wheel_err.push(
                wrap_angle_rad(wheels_only.heading_rad() - heading)
                    .abs()
                    .to_degrees(),
            );
            next_laser += 1;
        }
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let mut sorted = fused_err.clone();
    sorted.sort_by(f64::total_cmp);
    let p95 = sorted[sorted.len() * 95 / 100];
    let d_err = (fused.distance_m() - path_m).abs();
    println!(
        "path {path_m:.1} m (fused {:.1} m); fused heading error mean {:.2}°, p95 {p95:.2}°, max {:.2}°; wheel-only mean {:.1}°, at the end {:.1}°",
        fused.distance_m(),
        mean(&fused_err),
        sorted[sorted.len() - 1],
        mean(&wheel_err),
        wheel_err[wheel_err.len() - 1],
    );
    assert!(fused_err.len() > 900);
    // The IMU corrections move d slightly through the θ–d cross covariance.
    assert!(d_err < 0.01 * path_m, "{d_err}");
    assert!(mean(&fused_err) < 3.0);
    // Residual peaks come from fast turns between the ~3 s laser poses.
    assert!(p95 < 8.0, "{p95}");
    assert!(mean(&wheel_err) > 10.0 * mean(&fused_err));
}
