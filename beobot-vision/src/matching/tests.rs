use super::*;
use proptest::prelude::*;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

/// Clustered random descriptors: `centers` random centers, each point a center plus noise,
/// roughly how real SIFT descriptors crowd (uniform noise would make every point equidistant).
fn clustered(n: usize, centers: usize, seed: u64) -> Vec<Descriptor> {
    let mut rng = StdRng::seed_from_u64(seed);
    let cs: Vec<Descriptor> = (0..centers)
        .map(|_| std::array::from_fn(|_| rng.random_range(0..120u8)))
        .collect();
    (0..n)
        .map(|i| {
            let c = &cs[i % centers];
            std::array::from_fn(|k| {
                (i32::from(c[k]) + rng.random_range(-20..=20)).clamp(0, 255) as u8
            })
        })
        .collect()
}

fn naive2(q: &Descriptor, db: &[Descriptor]) -> (usize, u32, u32) {
    let mut d: Vec<(u32, usize)> = db
        .iter()
        .enumerate()
        .map(|(i, x)| {
            let s: u32 = q
                .iter()
                .zip(x)
                .map(|(a, b)| (i32::from(*a) - i32::from(*b)).pow(2) as u32)
                .sum();
            (s, i)
        })
        .collect();
    d.sort();
    (d[0].1, d[0].0, d.get(1).map_or(u32::MAX, |x| x.0))
}

#[test]
fn distance_is_exact_at_the_extremes() {
    assert_eq!(distance2(&[0; 128], &[255; 128]), 128 * 255 * 255);
    assert_eq!(distance2(&[7; 128], &[7; 128]), 0);
}

#[test]
fn brute_force_agrees_with_a_sorted_scan() {
    let db = clustered(500, 20, 1);
    let qs = clustered(50, 20, 2);
    let nn = brute_force_knn2(&qs, &db);
    assert_eq!(nn, brute_force_knn2_parallel(&qs, &db));
    for (q, n) in qs.iter().zip(&nn) {
        let n = n.unwrap();
        let (i, d1, d2) = naive2(q, &db);
        assert_eq!((n.best_distance2, n.second_distance2), (d1, d2));
        assert_eq!(distance2(q, &db[i]), n.best_distance2);
    }
    assert_eq!(brute_force_knn2(&qs[..1], &[]), vec![None]);
    let one = brute_force_knn2(&qs[..1], &db[..1])[0].unwrap();
    assert_eq!((one.best, one.second), (0, None));
    assert_eq!(ratio_test(&[Some(one)], 0.8).unwrap().len(), 1);
}

#[test]
fn ratio_test_threshold_is_on_distances_not_squares() {
    // d1 = 0.79 * d2 passes, 0.81 fails: squared 0.6241 and 0.6561 against 0.64.
    let mk = |d1: u32, d2: u32| Neighbors {
        best: 0,
        best_distance2: d1,
        second: Some(1),
        second_distance2: d2,
    };
    assert_eq!(ratio_test(&[Some(mk(6241, 10000))], 0.8).unwrap().len(), 1);
    assert_eq!(ratio_test(&[Some(mk(6561, 10000))], 0.8).unwrap().len(), 0);
    assert_eq!(ratio_test(&[None], 0.8).unwrap().len(), 0);
}

#[test]
fn kd_forest_with_unbounded_checks_is_exact() {
    let db = clustered(3000, 30, 3);
    let qs = clustered(100, 30, 4);
    let exact = brute_force_knn2(&qs, &db);
    let f = KdForest::build(
        db,
        KdForestParams {
            max_checks: usize::MAX,
            ..KdForestParams::default()
        },
    )
    .unwrap();
    let approx = f.knn2_batch(&qs, usize::MAX);
    for (a, e) in approx.iter().zip(&exact) {
        assert_eq!(a.unwrap().best_distance2, e.unwrap().best_distance2);
        assert_eq!(a.unwrap().second_distance2, e.unwrap().second_distance2);
    }
}

#[test]
fn kd_forest_finds_most_neighbors_with_a_small_budget() {
    // Queries are re-observations of database entries (small noise), as when a robot revisits
    // a landmark; the exact nearest neighbor is then well separated.
    let db = clustered(20000, 200, 5);
    let mut rng = StdRng::seed_from_u64(6);
    let qs: Vec<Descriptor> = (0..200)
        .map(|i| {
            let d = &db[(i * 97) % db.len()];
            std::array::from_fn(|k| {
                (i32::from(d[k]) + rng.random_range(-6..=6)).clamp(0, 255) as u8
            })
        })
        .collect();
    let exact = brute_force_knn2(&qs, &db);
    let f = KdForest::build_parallel(db, KdForestParams::default()).unwrap();
    let approx = f.knn2_batch_parallel(&qs, 256);
    assert_eq!(approx, f.knn2_batch(&qs, 256));
    let hits = approx
        .iter()
        .zip(&exact)
        .filter(|(a, e)| a.unwrap().best_distance2 == e.unwrap().best_distance2)
        .count();
    assert!(hits >= 180, "{hits}/200");
}

#[test]
fn kd_forest_rejects_bad_params_and_handles_empty_and_constant_sets() {
    assert!(
        KdForest::build(
            vec![],
            KdForestParams {
                trees: 0,
                ..KdForestParams::default()
            }
        )
        .is_err()
    );
    assert!(
        KdForest::build(
            vec![],
            KdForestParams {
                leaf_size: 0,
                ..KdForestParams::default()
            }
        )
        .is_err()
    );
    let empty = KdForest::build(vec![], KdForestParams::default()).unwrap();
    assert_eq!(empty.knn2(&[0; 128]), None);
    // All-equal points force the halving split.
    let same = KdForest::build(vec![[9u8; 128]; 100], KdForestParams::default()).unwrap();
    let n = same.knn2(&[9; 128]).unwrap();
    assert_eq!((n.best_distance2, n.second_distance2), (0, 0));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    #[test]
    fn matching_a_set_against_itself_is_the_identity(seed in any::<u64>(), n in 1usize..300) {
        // Distinct descriptors: each differs from all others in at least one byte.
        let mut db = clustered(n, 7, seed);
        for (i, d) in db.iter_mut().enumerate() {
            d[0] = (i % 256) as u8;
            d[1] = (i / 256) as u8;
        }
        let nn = brute_force_knn2_parallel(&db, &db);
        let f = KdForest::build(db.clone(), KdForestParams { seed, ..KdForestParams::default() }).unwrap();
        let approx = f.knn2_batch(&db, 64);
        for i in 0..n {
            prop_assert_eq!(nn[i].unwrap().best, i);
            prop_assert_eq!(nn[i].unwrap().best_distance2, 0);
            // The query's own leaf is checked first in every tree, so the index finds it too.
            prop_assert_eq!(approx[i].unwrap().best, i);
        }
        let m = ratio_test(&nn, LOWE_RATIO).unwrap();
        prop_assert_eq!(m.len(), n);
        prop_assert!(m.iter().all(|x| x.query == x.database));
    }
}
