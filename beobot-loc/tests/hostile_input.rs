//! Hostile input (issue 18): bounded parameters, motion updates whose time does not grow with
//! the distance, no NaN out of finite input, and no panic on extreme values.

use std::time::{Duration, Instant};

use beobot_loc::LocError;
use beobot_loc::landmark_search::{
    DatabaseEntry, LandmarkDatabase, SearchParams, prioritize, search, search_parallel,
};
use beobot_loc::latency::{MAX_HISTORY_ENTRIES, MAX_STEP_M, OdometryHistory, advance_all_branches};
use beobot_loc::mcl::{
    EstimateKind, LandmarkObservation, MAX_PARTICLES, MclParams, MonteCarloLocalizer,
};
use beobot_loc::odometry::{OdometryKalman, OdometryParams, wrap_angle_rad};
use beobot_map::topological::{Location, TopologicalMap, TopologicalMapError};
use nalgebra::Point2;
use proptest::prelude::*;
use proptest::sample::select;
use rand::SeedableRng;
use rand::rngs::StdRng;

fn p(x: f32, y: f32) -> Point2<f32> {
    Point2::new(x, y)
}

/// A square ring of four 10 m segments: every node has exactly one continuation.
fn ring() -> TopologicalMap {
    TopologicalMap::new(
        vec![p(0.0, 0.0), p(10.0, 0.0), p(10.0, 10.0), p(0.0, 10.0)],
        vec![[0, 1], [1, 2], [2, 3], [3, 0]],
        vec![vec![0], vec![1], vec![2], vec![3]],
    )
    .unwrap()
}

/// Two loops through node 0: every pass through it is a choice.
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

fn quick<T>(f: impl FnOnce() -> T) -> T {
    let t = Instant::now();
    let r = f();
    assert!(
        t.elapsed() < Duration::from_secs(2),
        "took {:?}",
        t.elapsed()
    );
    r
}

#[test]
fn predict_with_1e12_m_returns_promptly_and_changes_nothing() {
    let map = ring();
    let mut rng = StdRng::seed_from_u64(1);
    let mut mcl =
        MonteCarloLocalizer::new_at(&map, Location::new(0, 0.5), MclParams::default()).unwrap();
    let before = mcl.clone();
    for u in [1e12, f64::MAX, -1e12] {
        let r = quick(|| mcl.predict(&map, 1.0, u, &mut rng));
        assert!(matches!(
            r,
            Err(LocError::InputOutOfRange {
                name: "delta_m",
                ..
            })
        ));
    }
    let r = mcl.predict(&map, 1.0, f64::NAN, &mut rng);
    assert!(matches!(r, Err(LocError::NonFiniteInput { .. })));
    assert_eq!(mcl, before);
    // The largest accepted step round the ring is still prompt: 250 000 laps per particle.
    quick(|| mcl.predict(&map, 1.0, MAX_STEP_M, &mut rng)).unwrap();
    assert!(mcl.particles().iter().all(|p| map.validate(*p).is_ok()));
    // Round branching loops the move is bounded by the intersection limit, and the filter
    // is left as it was.
    let map8 = figure_eight();
    let mut mcl =
        MonteCarloLocalizer::new_at(&map8, Location::new(0, 0.5), MclParams::default()).unwrap();
    let before = mcl.clone();
    let r = quick(|| mcl.predict(&map8, 1.0, MAX_STEP_M, &mut rng));
    assert!(matches!(
        r,
        Err(LocError::Map(TopologicalMapError::TooManyBranches { .. }))
    ));
    assert_eq!(mcl, before);
}

#[test]
fn late_landmark_branches_take_bounded_time() {
    let t = Instant::now();
    let got = advance_all_branches(&ring(), Location::new(0, 0.0), 1e12 + 5.0, 8).unwrap();
    assert_eq!(got.len(), 1);
    assert_eq!(got[0].segment, 0);
    assert!((got[0].fraction - 0.5).abs() < 1e-3);
    let r = advance_all_branches(&figure_eight(), Location::new(0, 0.0), 1e12, 8);
    assert!(matches!(
        r,
        Err(LocError::Map(TopologicalMapError::TooManyBranches { .. }))
    ));
    assert!(advance_all_branches(&ring(), Location::new(0, 0.0), f64::NAN, 8).is_err());
    assert!(t.elapsed() < Duration::from_secs(2));
}

#[test]
fn parameters_that_size_memory_are_bounded() {
    let map = ring();
    let bad = [
        MclParams::default().with_particles(usize::MAX),
        MclParams::default().with_particles(MAX_PARTICLES + 1),
        MclParams::default().with_particles(0),
        MclParams {
            max_branches: usize::MAX,
            ..MclParams::default()
        },
        MclParams {
            history_s: 1e300,
            ..MclParams::default()
        },
        MclParams {
            motion_sigma_m: f64::NAN,
            ..MclParams::default()
        },
        MclParams {
            landmark_sigma_fraction: f64::MAX,
            ..MclParams::default()
        },
        MclParams {
            robot_width_m: 1e30,
            ..MclParams::default()
        },
    ];
    for params in bad {
        assert!(
            matches!(
                MonteCarloLocalizer::new_at(&map, Location::new(0, 0.5), params),
                Err(LocError::InvalidParameter { .. })
            ),
            "{params:?}"
        );
    }
}

#[test]
fn odometry_history_is_bounded_and_stays_finite() {
    let mut h = OdometryHistory::new(10.0);
    for _ in 0..MAX_HISTORY_ENTRIES + 10 {
        h.push(5.0, 0.5).unwrap();
    }
    assert_eq!(h.len(), MAX_HISTORY_ENTRIES);
    let mut h = OdometryHistory::new(10.0);
    h.push(0.0, 1.0).unwrap();
    assert!(matches!(
        h.push(1.0, f64::MAX),
        Err(LocError::InputOutOfRange { .. })
    ));
    h.push(1.0, MAX_STEP_M).unwrap();
    assert!(h.distance_since(0.5).unwrap().is_finite());
    // NaN horizon: pruned by the entry bound only.
    let mut h = OdometryHistory::new(f64::NAN);
    h.push(0.0, 1.0).unwrap();
    h.push(1.0, 1.0).unwrap();
    assert_eq!(h.distance_since(0.0).unwrap(), 1.0);
}

#[test]
fn kalman_never_turns_finite_input_into_nan() {
    // Once NaN: track width 1e-300 made (r − l)/b infinite.
    let params = OdometryParams {
        track_width_m: 1e-300,
        ..OdometryParams::default()
    };
    let mut kf = OdometryKalman::new(0.0, params);
    assert!(matches!(
        kf.predict_wheels(0.1, 0.2),
        Err(LocError::InvalidParameter {
            name: "track_width_m",
            ..
        })
    ));
    // Once NaN: no heading uncertainty and a vanishing IMU σ gave a 0/0 gain.
    let params = OdometryParams {
        imu_heading_sigma_rad: 1e-300,
        initial_heading_sigma_rad: 0.0,
        wheel_slip_fraction: 0.0,
        wheel_noise_m: 0.0,
        ..OdometryParams::default()
    };
    let mut kf = OdometryKalman::new(0.0, params);
    assert!(kf.update_imu_heading(0.1).is_err());
    // A NaN initial heading is reported, not propagated.
    let mut kf = OdometryKalman::new(f64::NAN, OdometryParams::default());
    assert!(matches!(
        kf.update_imu_heading(0.0),
        Err(LocError::NonFiniteInput { .. })
    ));
    assert!(kf.take_longitudinal_m(0.0).is_err());
    assert!(kf.longitudinal_m(0.0).is_err());
    // Wheel travel that would overflow.
    let mut kf = OdometryKalman::new(0.0, OdometryParams::default());
    assert!(matches!(
        kf.predict_wheels(f64::MAX, f64::MAX),
        Err(LocError::InputOutOfRange { .. })
    ));
    // Huge finite angles wrap into (−π, π] (once left at ±1e284).
    for a in [1e300, -1e300, 1e17, f64::MAX] {
        let w = wrap_angle_rad(a);
        assert!(
            w > -std::f64::consts::PI && w <= std::f64::consts::PI,
            "{a} -> {w}"
        );
    }
    kf.update_imu_heading(1e300).unwrap();
    assert!(kf.heading_rad().abs() <= std::f64::consts::PI);
}

#[test]
fn huge_gist_likelihoods_update_instead_of_failing() {
    // Σφ = ∞ once made every factor 0 and the update a ZeroLikelihood error.
    let map = ring();
    let mut mcl = MonteCarloLocalizer::new_at(
        &map,
        Location::new(2, 0.5),
        MclParams::default().with_particles(2),
    )
    .unwrap();
    let phi = [f64::MAX, f64::MAX, f64::MAX / 2.0, 0.0];
    mcl.update_gist(&map, &phi).unwrap();
    assert_eq!(mcl.weights(), &[0.5, 0.5]);
    assert!(matches!(
        mcl.update_gist(&map, &[f64::NAN, 1.0, 1.0, 1.0]),
        Err(LocError::BadLikelihood { index: 0, .. })
    ));
}

#[test]
fn landmark_search_block_and_foreign_database() {
    let map = ring();
    let db = LandmarkDatabase::new(
        &map,
        (0..40)
            .map(|i| DatabaseEntry {
                data: i,
                location: Location::new(i % 4, 0.5),
                training_order: i as u64,
            })
            .collect(),
    )
    .unwrap();
    let queue = prioritize(&map, &db, &[0.1, 0.2, 0.3, 0.4], Location::new(0, 0.5)).unwrap();
    let params = SearchParams {
        block: usize::MAX,
        ..SearchParams::default()
    };
    // Once `start + block` overflowed.
    let par = search_parallel(&db, &queue, &[7, 9], |q, d| q == d, &params);
    assert_eq!(par, search(&db, &queue, &[7, 9], |q, d| q == d, &params));
    for bad in [f64::NAN, -0.1, 2.0] {
        let p = SearchParams {
            after_one: bad,
            ..SearchParams::default()
        };
        assert!(p.validate().is_err());
        let _ = search(&db, &queue, &[7], |q, d| q == d, &p);
    }
    // A database validated on another (smaller) map: an error, not an index panic.
    let small =
        TopologicalMap::new(vec![p(0.0, 0.0), p(1.0, 0.0)], vec![[0, 1]], vec![vec![0]]).unwrap();
    let small_db = LandmarkDatabase::new(
        &small,
        vec![DatabaseEntry {
            data: 0,
            location: Location::new(0, 0.5),
            training_order: 0,
        }],
    )
    .unwrap();
    let _ = prioritize(
        &map,
        &small_db,
        &[0.1, 0.2, 0.3, 0.4],
        Location::new(0, 0.5),
    );
}

const F64S: [f64; 14] = [
    0.0,
    -0.0,
    -1.0,
    0.5,
    1.0,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    1e30,
    -1e30,
    1e12,
    f64::MAX,
    f64::MIN,
    f64::MIN_POSITIVE,
];
const USIZES: [usize; 8] = [0, 1, 2, 3, 5, 100, usize::MAX, MAX_PARTICLES + 1];

fn f64x() -> impl Strategy<Value = f64> {
    prop_oneof![3 => select(&F64S[..]), 1 => any::<f64>(), 3 => -20.0f64..20.0]
}

fn frac() -> impl Strategy<Value = f64> {
    prop_oneof![f64x(), 0.0f64..1.0]
}

fn usize_x() -> impl Strategy<Value = usize> {
    prop_oneof![select(&USIZES[..]), 1usize..8]
}

/// Mostly the default, sometimes an extreme value: so that the filter is built often enough
/// for the later calls to run.
fn or_default<T: Clone + std::fmt::Debug + 'static>(
    s: impl Strategy<Value = T> + 'static,
    default: T,
) -> BoxedStrategy<T> {
    prop_oneof![3 => Just(default), 1 => s].boxed()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn mcl_functions_never_panic(
        n in or_default(usize_x(), 50), sigma in or_default(f64x(), 0.03),
        lsf in or_default(f64x(), 0.05), width in or_default(f64x(), 0.6),
        collapse in or_default(frac(), 0.75), keep in or_default(frac(), 0.95),
        eff in or_default(frac(), 0.5), hist in or_default(f64x(), 10.0),
        branches in or_default(usize_x(), 8), seg in usize_x(), fr in frac(), t in f64x(), u in f64x(),
        phi in prop::collection::vec(f64x(), 0..6), obs_t in f64x(), obs_seg in usize_x(),
        obs_fr in frac(), dead_end in or_default(f64x(), 0.03),
    ) {
        let map = ring();
        let mut rng = StdRng::seed_from_u64(4);
        let params = MclParams {
            num_particles: n.min(MAX_PARTICLES + 1),
            motion_sigma_m: sigma,
            landmark_sigma_fraction: lsf,
            robot_width_m: width,
            collapse_fraction: collapse,
            keep_fraction: keep,
            min_effective_fraction: eff,
            history_s: hist,
            max_branches: branches,
            dead_end_sigma_m: dead_end,
        };
        let _ = MonteCarloLocalizer::new_uniform(&map, params, &mut rng);
        if let Ok(mut m) = MonteCarloLocalizer::new_at(&map, Location::new(seg, fr), params) {
            let _ = quick(|| m.predict(&map, t, u, &mut rng));
            let _ = m.predict(&map, t + 1.0, 1.0, &mut rng);
            let _ = m.update_gist(&map, &phi);
            let obs = [LandmarkObservation { frame_time_s: obs_t, location: Location::new(obs_seg, obs_fr) }];
            let _ = quick(|| m.update_landmarks(&map, &obs));
            for kind in [EstimateKind::Best, EstimateKind::ClusterMean] {
                if let Ok(e) = m.estimate(&map, kind) {
                    prop_assert!(map.validate(e.location).is_ok());
                }
                let _ = quick(|| m.step(&map, t + 2.0, u, Some(&phi), &obs, kind, &mut rng));
            }
            let _ = m.resample_if_needed(&map, &mut rng);
            let _ = m.resample(&map, &mut rng);
            let w = m.weights();
            prop_assert!(w.iter().all(|w| w.is_finite() && *w >= 0.0));
            prop_assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-9);
            prop_assert!(m.effective_sample_size().is_finite());
            prop_assert!(m.particles().iter().all(|p| map.validate(*p).is_ok()));
        }
    }

    #[test]
    fn odometry_functions_never_panic(
        b in or_default(f64x(), 0.52), slip in or_default(f64x(), 0.05),
        noise in or_default(f64x(), 1e-4), imu in or_default(f64x(), 0.02),
        init in or_default(f64x(), 0.2),
        heading in f64x(), l in f64x(), r in f64x(), yaw in f64x(), road in f64x(),
    ) {
        let params = OdometryParams {
            track_width_m: b,
            wheel_slip_fraction: slip,
            wheel_noise_m: noise,
            imu_heading_sigma_rad: imu,
            initial_heading_sigma_rad: init,
        };
        let mut kf = OdometryKalman::new(heading, params);
        let ok = [kf.predict_wheels(l, r).is_ok(), kf.update_imu_heading(yaw).is_ok()];
        let u = kf.take_longitudinal_m(road);
        let _ = kf.longitudinal_m(road);
        if ok[0] || ok[1] {
            prop_assert!(kf.heading_rad().is_finite() && kf.distance_m().is_finite());
            prop_assert!(kf.covariance().iter().all(|v| v.is_finite()));
        }
        if let Ok(u) = u {
            prop_assert!(u.is_finite());
        }
        let w = wrap_angle_rad(heading);
        prop_assert!(w.is_nan() || (w > -std::f64::consts::PI && w <= std::f64::consts::PI));
    }

    #[test]
    fn history_and_branches_never_panic(
        horizon in f64x(), steps in prop::collection::vec((f64x(), f64x()), 0..8),
        since in f64x(), seg in usize_x(), fr in frac(), d in f64x(), branches in usize_x(),
    ) {
        let mut h = OdometryHistory::new(horizon);
        for (t, dm) in steps {
            let _ = h.push(t, dm);
        }
        if let Ok(x) = h.distance_since(since) {
            prop_assert!(x.is_finite());
        }
        let _ = h.oldest_s();
        for map in [ring(), figure_eight()] {
            if let Ok(v) = quick(|| advance_all_branches(&map, Location::new(seg, fr), d, branches)) {
                prop_assert!(!v.is_empty() && v.iter().all(|l| map.validate(*l).is_ok()));
            }
        }
    }

    #[test]
    fn landmark_search_never_panics(
        phi in prop::collection::vec(f64x(), 0..6), seg in usize_x(), fr in frac(),
        max_matches in usize_x(), a2 in f64x(), a1 in f64x(), a0 in f64x(), block in usize_x(),
        queue in prop::collection::vec(usize_x(), 0..10),
    ) {
        let map = ring();
        let db = LandmarkDatabase::new(
            &map,
            (0..12).map(|i| DatabaseEntry { data: i, location: Location::new(i % 4, 0.25), training_order: i as u64 }).collect(),
        ).unwrap();
        if let Ok(q) = prioritize(&map, &db, &phi, Location::new(seg, fr)) {
            prop_assert_eq!(q.len(), 12);
        }
        let p = SearchParams { max_matches, after_two: a2, after_one: a1, after_none: a0, block };
        let _ = p.validate();
        let s = search(&db, &queue, &[1, 3, 5], |q, d| q == d, &p);
        prop_assert_eq!(s, search_parallel(&db, &queue, &[1, 3, 5], |q, d| q == d, &p));
    }
}
