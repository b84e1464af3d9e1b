//! Closed-loop simulation of the localization back end (issue 6): a 540 m street grid with
//! intersections, a robot driven along a route with noisy, slipping wheel encoders and a
//! biased IMU fused by the Kalman filter, gist likelihoods drawn from a confusion matrix,
//! and landmark matches arriving 1–3 s late about every 3 s. Run with `--nocapture` to see
//! the error distribution.

use beobot_loc::LocError;
use beobot_loc::mcl::{EstimateKind, LandmarkObservation, MclParams, MonteCarloLocalizer};
use beobot_loc::odometry::{OdometryKalman, OdometryParams, wrap_angle_rad};
use beobot_map::topological::{Location, TopologicalMap};
use nalgebra::Point2;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, Normal};

const DT: f64 = 1.0 / 15.0; // fused odometry rate (5.2.1)

/// 3 × 3 grid of intersections, blocks 50 m (east–west) by 40 m (north–south), twelve
/// one-block directed segments (540 m of road). Diagonal 128 m, so the eq. 5.4 σ = 6.4 m.
fn grid_map() -> TopologicalMap {
    let nodes: Vec<Point2<f32>> = (0..3)
        .flat_map(|j| (0..3).map(move |i| Point2::new(50.0 * i as f32, 40.0 * j as f32)))
        .collect();
    let n = |i: usize, j: usize| j * 3 + i;
    let edges = vec![
        [n(0, 0), n(1, 0)], // 0 A  east
        [n(1, 0), n(2, 0)], // 1 B  east
        [n(2, 0), n(2, 1)], // 2 C  north
        [n(2, 1), n(2, 2)], // 3 D  north
        [n(2, 2), n(1, 2)], // 4 E  west
        [n(1, 2), n(0, 2)], // 5 F  west
        [n(0, 2), n(0, 1)], // 6 G  south
        [n(0, 1), n(0, 0)], // 7 H  south
        [n(1, 0), n(1, 1)], // 8 I  north
        [n(1, 1), n(1, 2)], // 9 J  north
        [n(0, 1), n(1, 1)], // 10 K east
        [n(1, 1), n(2, 1)], // 11 L east
    ];
    let segments = (0..edges.len()).map(|e| vec![e]).collect();
    TopologicalMap::new(nodes, edges, segments).unwrap()
}

/// A 540 m route with four turns at intersections: A I L D E F G K J F G H.
const ROUTE: [usize; 12] = [0, 8, 11, 3, 4, 5, 6, 10, 9, 5, 6, 7];

fn segment_heading(map: &TopologicalMap, seg: usize) -> f64 {
    let nodes = map.segment_nodes(seg).unwrap();
    let (a, b) = (map.nodes()[nodes[0]], map.nodes()[nodes[nodes.len() - 1]]);
    f64::from(b.y - a.y).atan2(f64::from(b.x - a.x))
}

/// Confusion-matrix gist classifier: the true segment is reported with probability 0.7,
/// any other with 0.3/11; the likelihood handed to the filter is φ_j = P(report | j),
/// floored at 0.05 (a soft classifier never reports exact zeros).
fn gist_likelihoods(nseg: usize, truth: usize, rng: &mut StdRng) -> Vec<f64> {
    let p_correct = 0.7;
    let p_other = (1.0 - p_correct) / (nseg - 1) as f64;
    let reported = if rng.random::<f64>() < p_correct {
        truth
    } else {
        let k = rng.random_range(0..nseg - 1);
        if k >= truth { k + 1 } else { k }
    };
    (0..nseg)
        .map(|j| 0.05 + if j == reported { p_correct } else { p_other })
        .collect()
}

/// The simulated robot: where it is on the route and what its sensors say.
struct Robot {
    leg: usize,
    along_m: f64,
    turn_left_rad: f64,
    heading_rad: f64,
    slip_steps: u32,
}

#[derive(Debug, Default)]
struct Stats {
    errors_best: Vec<f64>,
    errors_mean: Vec<f64>,
    /// Dead reckoning: |Σ u − distance driven| per step (before any kidnapping).
    errors_odometry: Vec<f64>,
    /// (distance driven m, error of the best particle m) per step.
    trace: Vec<(f64, f64)>,
}

fn percentile(v: &[f64], p: f64) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s[((s.len() - 1) as f64 * p).round() as usize]
}

/// Drives the whole route; `kidnap_at_m` teleports the robot 200 m further along the route
/// (without telling the filter) once it has driven that far.
fn simulate(seed: u64, kidnap_at_m: Option<f64>) -> Stats {
    let map = grid_map();
    let nseg = map.segment_count();
    let mut rng = StdRng::seed_from_u64(seed);
    let odo_params = OdometryParams::default();
    let b = odo_params.track_width_m;
    let mut kf = OdometryKalman::new(0.0, odo_params);
    let mut mcl =
        MonteCarloLocalizer::new_at(&map, Location::new(ROUTE[0], 0.0), MclParams::default())
            .unwrap();
    let mut robot = Robot {
        leg: 0,
        along_m: 0.0,
        turn_left_rad: 0.0,
        heading_rad: 0.0,
        slip_steps: 0,
    };
    let wheel_noise = Normal::new(0.0, 0.02).unwrap();
    let imu_noise = Normal::new(0.3f64.to_radians(), 0.5f64.to_radians()).unwrap(); // biased
    let road_noise = Normal::new(0.0, 1.5f64.to_radians()).unwrap();
    let landmark_noise = Normal::new(0.0, 0.3).unwrap();
    let mut pending: Vec<(f64, LandmarkObservation)> = Vec::new();
    let mut next_frame_s = 2.0;
    let mut driven_m = 0.0;
    let mut kidnapped = false;
    let mut stats = Stats::default();
    let mut t = 0.0;
    let mut sum_u = 0.0;
    loop {
        t += DT;
        let seg = ROUTE[robot.leg];
        let len = map.segment_length_m(seg).unwrap();
        // --- True motion and wheel distances.
        let (l, r): (f64, f64);
        if robot.turn_left_rad.abs() > 1e-9 {
            let step = robot.turn_left_rad.signum()
                * (45f64.to_radians() * DT).min(robot.turn_left_rad.abs());
            robot.turn_left_rad -= step;
            robot.heading_rad = wrap_angle_rad(robot.heading_rad + step);
            (l, r) = (-step * b / 2.0, step * b / 2.0);
            if robot.turn_left_rad.abs() <= 1e-9 {
                robot.leg += 1;
                robot.along_m = 0.0;
            }
        } else {
            let v = 0.8 + 0.1 * (t / 7.0).sin();
            let ds = (v * DT).min(len - robot.along_m);
            robot.along_m += ds;
            driven_m += ds;
            (l, r) = (ds, ds);
            if robot.along_m >= len - 1e-9 {
                if robot.leg + 1 == ROUTE.len() {
                    break;
                }
                let turn =
                    wrap_angle_rad(segment_heading(&map, ROUTE[robot.leg + 1]) - robot.heading_rad);
                if turn.abs() > 1e-9 {
                    robot.turn_left_rad = turn;
                } else {
                    robot.leg += 1;
                    robot.along_m = 0.0;
                }
            }
        }
        if let Some(k) = kidnap_at_m
            && !kidnapped
            && driven_m >= k
        {
            // Jump 200 m along the route; the heading jumps with it.
            kidnapped = true;
            let mut skip = 200.0;
            while skip > 0.0 {
                let rest = map.segment_length_m(ROUTE[robot.leg]).unwrap() - robot.along_m;
                if skip < rest {
                    robot.along_m += skip;
                    skip = 0.0;
                } else {
                    skip -= rest;
                    robot.leg += 1;
                    robot.along_m = 0.0;
                }
            }
            robot.turn_left_rad = 0.0;
            robot.heading_rad = segment_heading(&map, ROUTE[robot.leg]);
        }
        let seg = ROUTE[robot.leg];
        let truth = Location::new(
            seg,
            (robot.along_m / map.segment_length_m(seg).unwrap()).clamp(0.0, 1.0),
        );
        // --- Sensors: encoders with noise and slip events (wheels spin, over-reading 25 %).
        if robot.slip_steps == 0 && rng.random::<f64>() < 0.002 {
            robot.slip_steps = 15;
        }
        let slip = if robot.slip_steps > 0 {
            robot.slip_steps -= 1;
            1.25
        } else {
            1.0
        };
        let lm = l * slip * (1.0 + wheel_noise.sample(&mut rng));
        let rm = r * slip * (1.0 + wheel_noise.sample(&mut rng));
        kf.predict_wheels(lm, rm).unwrap();
        kf.update_imu_heading(robot.heading_rad + imu_noise.sample(&mut rng))
            .unwrap();
        let road = segment_heading(&map, seg) + road_noise.sample(&mut rng);
        let u = kf.take_longitudinal_m(road).unwrap();
        sum_u += u;
        if !kidnapped {
            stats.errors_odometry.push((sum_u - driven_m).abs());
        }
        // --- Landmark frames: one about every 3 s, 1–3 matched regions recorded near the
        // robot's position at that frame, delivered 1–3 s later.
        if t >= next_frame_s {
            next_frame_s = t + rng.random_range(2.0..4.0);
            if rng.random::<f64>() < 0.85 {
                let delay = rng.random_range(1.0..3.0);
                for _ in 0..rng.random_range(1..=3) {
                    let len = map.segment_length_m(seg).unwrap();
                    let at = (robot.along_m + landmark_noise.sample(&mut rng)).clamp(0.0, len);
                    let obs = LandmarkObservation {
                        frame_time_s: t,
                        location: Location::new(seg, at / len),
                    };
                    pending.push((t + delay, obs));
                }
            }
        }
        let arrived: Vec<LandmarkObservation> = pending
            .iter()
            .filter(|(due, _)| *due <= t)
            .map(|(_, o)| *o)
            .collect();
        pending.retain(|(due, _)| *due > t);
        // --- Filter.
        mcl.predict(&map, t, u, &mut rng).unwrap();
        let phi = gist_likelihoods(nseg, seg, &mut rng);
        match mcl.update_gist(&map, &phi) {
            Ok(()) | Err(LocError::ZeroLikelihood) => {}
            Err(e) => panic!("{e}"),
        }
        match mcl.update_landmarks(&map, &arrived) {
            Ok(()) | Err(LocError::ZeroLikelihood) => {}
            Err(e) => panic!("{e}"),
        }
        let best = mcl.estimate(&map, EstimateKind::Best).unwrap();
        let mean = mcl.estimate(&map, EstimateKind::ClusterMean).unwrap();
        mcl.resample_if_needed(&map, &mut rng).unwrap();
        let err = |l: Location| map.distance_m(l, truth).unwrap();
        let eb = err(best.location);
        stats.errors_best.push(eb);
        stats.errors_mean.push(err(mean.location));
        stats.trace.push((driven_m, eb));
    }
    stats
}

fn report(name: &str, v: &[f64]) {
    println!(
        "{name}: n={} median={:.3} m p25={:.3} p75={:.3} p90={:.3} p99={:.3} max={:.3} m",
        v.len(),
        percentile(v, 0.5),
        percentile(v, 0.25),
        percentile(v, 0.75),
        percentile(v, 0.9),
        percentile(v, 0.99),
        percentile(v, 1.0),
    );
}

#[test]
fn median_longitudinal_error_below_half_a_meter() {
    let mut medians = Vec::new();
    for seed in [1, 2, 3] {
        let stats = simulate(seed, None);
        report(&format!("seed {seed} best particle"), &stats.errors_best);
        report(&format!("seed {seed} cluster mean "), &stats.errors_mean);
        report(
            &format!("seed {seed} odometry only"),
            &stats.errors_odometry,
        );
        medians.push(percentile(&stats.errors_best, 0.5));
        // The landmarks must beat dead reckoning, which drifts with the slip events.
        assert!(percentile(&stats.errors_best, 0.5) < percentile(&stats.errors_odometry, 0.5));
        assert!(percentile(&stats.errors_mean, 0.5) < 0.5);
    }
    for m in medians {
        assert!(m < 0.5, "median error {m} m");
    }
}

#[test]
fn kidnapped_robot_recovers() {
    // Kidnapped after 100 m: measure how far the robot drives until the best particle is
    // within 2 m of the truth for 2 s in a row.
    for seed in [4, 5, 6] {
        let stats = simulate(seed, Some(100.0));
        let start = stats.trace.iter().position(|&(d, _)| d >= 100.0).unwrap();
        let kidnap_err = stats.trace[start + 1].1;
        let mut run = 0;
        let mut recovered_at = None;
        for &(d, e) in &stats.trace[start + 1..] {
            run = if e < 2.0 { run + 1 } else { 0 };
            if run == 30 {
                recovered_at = Some(d);
                break;
            }
        }
        let recovered_at = recovered_at.expect("filter never re-converged");
        // The odometry distance does not include the 200 m jump.
        let travelled = recovered_at - 100.0;
        println!(
            "seed {seed}: error right after the kidnapping {kidnap_err:.1} m; re-converged after {travelled:.1} m of driving"
        );
        assert!(kidnap_err > 20.0);
        assert!(travelled < 150.0, "{travelled} m");
    }
}
