use super::*;
use proptest::prelude::*;
use rand::SeedableRng;
use rand::rngs::StdRng;

/// A straight 100 m road (diagonal 100 m, so the eq. 5.4 σ is 5 m) split in two 50 m
/// segments.
fn line() -> TopologicalMap {
    TopologicalMap::new(
        vec![
            Point2::new(0.0, 0.0),
            Point2::new(50.0, 0.0),
            Point2::new(100.0, 0.0),
        ],
        vec![[0, 1], [1, 2]],
        vec![vec![0], vec![1]],
    )
    .unwrap()
}

/// Meters along the line for a particle.
fn along(p: Location) -> f64 {
    (p.segment as f64 + p.fraction) * 50.0
}

fn at(m: f64) -> Location {
    if m < 50.0 {
        Location::new(0, m / 50.0)
    } else {
        Location::new(1, (m - 50.0) / 50.0)
    }
}

fn with_particles(
    map: &TopologicalMap,
    locs: &[Location],
    params: MclParams,
) -> MonteCarloLocalizer {
    let mut m =
        MonteCarloLocalizer::new_at(map, locs[0], params.with_particles(locs.len())).unwrap();
    m.particles = locs.to_vec();
    m
}

#[test]
fn a_particle_stopped_at_a_dead_end_loses_weight() {
    // Hand-worked, no motion noise: two particles 0.1 m and 5 m before the line's end
    // (a dead end), one 0.5 m move. The first is stopped 0.4 m short: weight ratio
    // exp(-0.4² / (2·0.1²)) = exp(-8).
    let map = line();
    let params = MclParams {
        motion_sigma_m: 0.0,
        dead_end_sigma_m: 0.1,
        ..MclParams::default()
    };
    let mut rng = StdRng::seed_from_u64(0);
    let mut m = with_particles(&map, &[at(99.9), at(95.0)], params);
    m.predict(&map, 0.1, 0.5, &mut rng).unwrap();
    assert_eq!(m.particles()[0], Location::new(1, 1.0));
    let ratio = m.weights()[0] / m.weights()[1];
    assert!((ratio - (-8.0f64).exp()).abs() < 1e-12, "{:?}", m.weights());
    assert!((m.weights().iter().sum::<f64>() - 1.0).abs() < 1e-12);
    // Disabled (0): both keep their weight, as the plain intersection rule has it.
    let mut m = with_particles(
        &map,
        &[at(99.9), at(95.0)],
        MclParams {
            dead_end_sigma_m: 0.0,
            ..params
        },
    );
    m.predict(&map, 0.1, 0.5, &mut rng).unwrap();
    assert_eq!(m.weights(), &[0.5, 0.5]);
}

#[test]
fn the_estimate_does_not_run_ahead_onto_a_dead_end_pile() {
    // The robot drives 1 m/s, 10 Hz, from 96 m towards the line's end (a dead end). A
    // fifth of the particles already waits at the end, each with more weight than one at
    // the robot (an earlier observation favored it). Driving on is evidence against the
    // pile: with the dead-end weight the best particle is with the robot after one step;
    // with the plain rule (0) the pile stays best, 4 m ahead.
    let map = line();
    let run = |dead_end_sigma_m: f64| {
        let params = MclParams {
            dead_end_sigma_m,
            ..MclParams::default()
        };
        let locs: Vec<Location> = (0..100)
            .map(|i| at(if i % 5 == 0 { 100.0 } else { 96.0 }))
            .collect();
        let mut m = with_particles(&map, &locs, params);
        for (i, w) in m.weights.iter_mut().enumerate() {
            *w = if i % 5 == 0 { 0.02 } else { 0.0075 };
        }
        let mut rng = StdRng::seed_from_u64(3);
        let mut ahead = Vec::new();
        for k in 1..=10 {
            m.predict(&map, 0.1 * f64::from(k), 0.1, &mut rng).unwrap();
            let est = m.estimate(&map, EstimateKind::Best).unwrap();
            ahead.push(along(est.location) - (96.0 + 0.1 * f64::from(k)));
        }
        ahead
    };
    let with = run(0.03);
    assert!(with.iter().all(|a| a.abs() < 0.2), "{with:.2?}");
    let without = run(0.0);
    assert!(without.iter().all(|a| *a > 2.9), "{without:.2?}");
}

#[test]
fn gist_update_matches_eq_5_1() {
    let map = line();
    let mut m = with_particles(
        &map,
        &[at(10.0), at(20.0), at(60.0), at(70.0)],
        MclParams::default(),
    );
    // (0.8/1.2)·0.8 = 0.5333 and (0.4/1.2)·0.4 = 0.1333: normalized 0.4 and 0.1.
    m.update_gist(&map, &[0.8, 0.4]).unwrap();
    for (w, e) in m.weights().iter().zip([0.4, 0.4, 0.1, 0.1]) {
        assert!((w - e).abs() < 1e-12, "{:?}", m.weights());
    }
    // A second identical observation multiplies again: 0.4² : 0.1²·... → 16:1 per pair.
    m.update_gist(&map, &[0.8, 0.4]).unwrap();
    assert!((m.weights()[0] / m.weights()[2] - 16.0).abs() < 1e-9);
}

#[test]
fn landmark_update_matches_eq_5_4() {
    let map = line();
    let mut m = with_particles(&map, &[at(50.0), at(55.0), at(60.0)], MclParams::default());
    let mut rng = StdRng::seed_from_u64(0);
    m.predict(&map, 0.0, 0.0, &mut rng).unwrap();
    m.particles = vec![at(50.0), at(55.0), at(60.0)];
    let obs = LandmarkObservation {
        frame_time_s: 0.0,
        location: at(50.0),
    };
    m.update_landmarks(&map, &[obs]).unwrap();
    // 1 : erfc(1/√2) : erfc(√2), normalized.
    let expect = [0.7337775872648007, 0.2328353388734177, 0.03338707386178159];
    for (w, e) in m.weights().iter().zip(expect) {
        assert!((w - e).abs() < 1e-6, "{:?}", m.weights());
    }
}

#[test]
fn late_landmark_is_moved_by_the_odometry_since_its_frame() {
    let map = line();
    let params = MclParams {
        motion_sigma_m: 0.0,
        ..MclParams::default()
    };
    let mut m = with_particles(&map, &[at(47.0), at(50.0)], params);
    let mut rng = StdRng::seed_from_u64(0);
    // 3 m driven in 3 steps after the frame at t = 1 s.
    for (t, u) in [(1.0, 0.0), (2.0, 1.0), (3.0, 1.0), (4.0, 1.0)] {
        m.predict(&map, t, u, &mut rng).unwrap();
    }
    assert!((along(m.particles()[0]) - 50.0).abs() < 1e-9);
    assert!((along(m.particles()[1]) - 53.0).abs() < 1e-9);
    // The region matched in the frame of t = 1 s was recorded at 50 m: the robot is now
    // at 53 m, so particle 1 must get the full factor 1 and particle 0 erfc(3/(5√2)).
    m.update_landmarks(
        &map,
        &[LandmarkObservation {
            frame_time_s: 1.0,
            location: at(50.0),
        }],
    )
    .unwrap();
    let f = ln_erfc(3.0 / (5.0 * std::f64::consts::SQRT_2)).exp();
    assert!((m.weights()[1] - 1.0 / (1.0 + f)).abs() < 1e-6);
    // Too old for the 10 s history once time has moved on.
    m.predict(&map, 20.0, 0.0, &mut rng).unwrap();
    assert!(matches!(
        m.update_landmarks(
            &map,
            &[LandmarkObservation {
                frame_time_s: 1.0,
                location: at(50.0)
            }]
        ),
        Err(LocError::ObservationTooOld { .. })
    ));
}

#[test]
fn motion_noise_has_the_configured_sigma() {
    let map = line();
    let params = MclParams::default().with_particles(20_000);
    let mut m = MonteCarloLocalizer::new_at(&map, at(20.0), params).unwrap();
    let mut rng = StdRng::seed_from_u64(3);
    m.predict(&map, 0.0, 1.5, &mut rng).unwrap();
    let d: Vec<f64> = m.particles().iter().map(|p| along(*p) - 21.5).collect();
    let mean = d.iter().sum::<f64>() / d.len() as f64;
    let sd = (d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / d.len() as f64).sqrt();
    // Standard errors at n = 20000: mean 0.0002 m, sd 0.00015 m.
    assert!(mean.abs() < 0.001, "{mean}");
    assert!((sd - 0.03).abs() < 0.001, "{sd}");
}

#[test]
fn systematic_resampling_counts_are_exact() {
    let map = line();
    let params = MclParams {
        keep_fraction: 1.0,
        ..MclParams::default()
    };
    let mut m = with_particles(&map, &[at(10.0), at(30.0), at(60.0), at(80.0)], params);
    m.weights = vec![0.5, 0.25, 0.25, 0.0];
    let mut rng = StdRng::seed_from_u64(9);
    m.resample(&map, &mut rng).unwrap();
    let count = |x: f64| {
        m.particles()
            .iter()
            .filter(|p| (along(**p) - x).abs() < 1e-9)
            .count()
    };
    assert_eq!(
        [count(10.0), count(30.0), count(60.0), count(80.0)],
        [2, 1, 1, 0]
    );
    assert!(m.weights().iter().all(|&w| w == 0.25));
}

#[test]
fn resampling_rule_collapse_and_uniform_share() {
    let map = line();
    let mut rng = StdRng::seed_from_u64(5);
    // All 100 particles at one place: collapsed, so it resamples; 95 stay, 5 are uniform.
    let mut m = MonteCarloLocalizer::new_at(&map, at(25.0), MclParams::default()).unwrap();
    assert!(m.resample_if_needed(&map, &mut rng).unwrap());
    let stayed = m
        .particles()
        .iter()
        .filter(|p| (along(**p) - 25.0).abs() < 1e-12)
        .count();
    assert_eq!(stayed, 95);
    // Spread out with equal weights: neither collapsed nor degenerate, no resampling.
    let spread: Vec<Location> = (0..100).map(|i| at(f64::from(i))).collect();
    let mut m = with_particles(&map, &spread, MclParams::default());
    assert!(!m.resample_if_needed(&map, &mut rng).unwrap());
    // Literal dissertation rule: weights concentrated but not collapsed → no resampling.
    let literal = MclParams {
        min_effective_fraction: 0.0,
        ..MclParams::default()
    };
    let mut m = with_particles(&map, &spread, literal);
    m.weights.fill(0.0);
    m.weights[3] = 1.0;
    assert!(!m.resample_if_needed(&map, &mut rng).unwrap());
    // With the effective-size rule (default) the same population resamples.
    m.params.min_effective_fraction = 0.5;
    assert!(m.resample_if_needed(&map, &mut rng).unwrap());
    assert_eq!(
        m.particles()
            .iter()
            .filter(|p| (along(**p) - 3.0).abs() < 1e-12)
            .count(),
        95
    );
}

#[test]
fn estimates() {
    let map = line();
    let mut m = with_particles(
        &map,
        &[at(50.2), at(49.9), at(50.0), at(70.0)],
        MclParams::default(),
    );
    m.weights = vec![0.25, 0.25, 0.5, 0.0];
    let best = m.estimate(&map, EstimateKind::Best).unwrap();
    assert!((along(best.location) - 50.0).abs() < 1e-9);
    assert_eq!(best.best_weight, 0.5);
    assert_eq!(best.cluster_fraction, 0.75);
    // Weighted mean of the cluster: 50 + (0.25·0.2 − 0.25·0.1) = 50.025 m.
    let mean = m.estimate(&map, EstimateKind::ClusterMean).unwrap();
    assert!((along(mean.location) - 50.025).abs() < 1e-5, "{mean:?}");
    assert!((mean.point.x - 50.025).abs() < 1e-4);
}

#[test]
fn bad_observations_are_errors() {
    let map = line();
    let mut m = MonteCarloLocalizer::new_at(&map, at(10.0), MclParams::default()).unwrap();
    assert!(matches!(
        m.update_gist(&map, &[1.0]),
        Err(LocError::LikelihoodLength {
            got: 1,
            segments: 2
        })
    ));
    assert!(matches!(
        m.update_gist(&map, &[1.0, -0.1]),
        Err(LocError::BadLikelihood { index: 1, .. })
    ));
    assert!(matches!(
        m.update_gist(&map, &[f64::NAN, 0.1]),
        Err(LocError::BadLikelihood { index: 0, .. })
    ));
    let before = m.weights().to_vec();
    assert!(matches!(
        m.update_gist(&map, &[0.0, 1.0]),
        Err(LocError::ZeroLikelihood)
    ));
    assert_eq!(m.weights(), &before[..]);
    assert!(
        MonteCarloLocalizer::new_at(&map, Location::new(5, 0.0), MclParams::default()).is_err()
    );
    assert!(matches!(
        MonteCarloLocalizer::new_at(&map, at(1.0), MclParams::default().with_particles(0)),
        Err(LocError::InvalidParameter {
            name: "num_particles",
            ..
        })
    ));
    let mut rng = StdRng::seed_from_u64(0);
    assert!(m.predict(&map, 0.0, f64::NAN, &mut rng).is_err());
}

#[test]
fn ln_erfc_values() {
    assert!(ln_erfc(0.0).abs() < 2e-7);
    assert!((ln_erfc(1.0) - 0.157_299_207_050_285_13f64.ln()).abs() < 2e-7);
    assert!((ln_erfc(3.0) - (-10.720_363_041_981_113)).abs() < 2e-7);
    // erfc(30) ≈ 1e-393 underflows f64; its log does not.
    assert!((ln_erfc(30.0) - (-903.974_117_108_080_3)).abs() < 1e-5);
    assert!((ln_erfc(-1.0).exp() - (2.0 - 0.157_299_207_050_285_13)).abs() < 1e-6);
    assert_eq!(ln_erfc(f64::INFINITY), f64::NEG_INFINITY);
}

fn t_map() -> TopologicalMap {
    TopologicalMap::new(
        vec![
            Point2::new(-30.0, 0.0),
            Point2::new(0.0, 0.0),
            Point2::new(0.0, 20.0),
            Point2::new(0.0, -20.0),
            Point2::new(25.0, 20.0),
        ],
        vec![[0, 1], [1, 2], [1, 3], [2, 4]],
        vec![vec![0], vec![1, 3], vec![2]],
    )
    .unwrap()
}

#[derive(Debug, Clone)]
enum Op {
    Move(f64),
    Gist(Vec<f64>),
    Landmark(usize, f64, f64),
    Resample,
}

fn arb_op() -> impl Strategy<Value = Op> {
    prop_oneof![
        (-5.0f64..8.0).prop_map(Op::Move),
        prop::collection::vec(0.0f64..1.0, 3).prop_map(Op::Gist),
        (0usize..3, 0.0f64..=1.0, 0.0f64..2.0).prop_map(|(s, f, late)| Op::Landmark(s, f, late)),
        Just(Op::Resample),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn weights_stay_normalized_and_particles_on_the_map(
        ops in prop::collection::vec(arb_op(), 1..40),
        seed in any::<u64>(),
        n in 1usize..60,
    ) {
        let map = t_map();
        let mut rng = StdRng::seed_from_u64(seed);
        let mut m = MonteCarloLocalizer::new_uniform(&map, MclParams::default().with_particles(n), &mut rng).unwrap();
        let mut t = 0.0;
        for op in ops {
            match op {
                Op::Move(u) => {
                    t += 0.1;
                    m.predict(&map, t, u, &mut rng).unwrap();
                }
                Op::Gist(phi) => match m.update_gist(&map, &phi) {
                    Ok(()) | Err(LocError::ZeroLikelihood) => {}
                    Err(e) => panic!("{e}"),
                },
                Op::Landmark(s, f, late) => {
                    let obs = LandmarkObservation { frame_time_s: (t - late).max(0.0), location: Location::new(s, f) };
                    match m.update_landmarks(&map, &[obs, obs]) {
                        Ok(()) | Err(LocError::ZeroLikelihood) | Err(LocError::ObservationTooOld { .. }) => {}
                        Err(e) => panic!("{e}"),
                    }
                }
                Op::Resample => {
                    m.resample_if_needed(&map, &mut rng).unwrap();
                }
            }
            let total: f64 = m.weights().iter().sum();
            prop_assert!((total - 1.0).abs() < 1e-9, "sum {}", total);
            prop_assert!(m.weights().iter().all(|w| w.is_finite() && *w >= 0.0));
            prop_assert_eq!(m.particles().len(), n);
            for p in m.particles() {
                prop_assert!(map.validate(*p).is_ok(), "{:?}", p);
            }
        }
        let est = m.estimate(&map, EstimateKind::ClusterMean).unwrap();
        prop_assert!(map.validate(est.location).is_ok());
    }
}
