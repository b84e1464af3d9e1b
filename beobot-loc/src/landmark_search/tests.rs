use super::*;
use nalgebra::Point2;
use proptest::prelude::*;

/// Three 10 m segments in a row.
fn map3() -> TopologicalMap {
    TopologicalMap::new(
        (0..4).map(|i| Point2::new(10.0 * i as f32, 0.0)).collect(),
        vec![[0, 1], [1, 2], [2, 3]],
        vec![vec![0], vec![1], vec![2]],
    )
    .unwrap()
}

fn entry(seg: usize, frac: f64, order: u64, data: u32) -> DatabaseEntry<u32> {
    DatabaseEntry {
        data,
        location: Location::new(seg, frac),
        training_order: order,
    }
}

#[test]
fn priority_order_is_gist_then_distance_then_training_order() {
    let map = map3();
    let db = LandmarkDatabase::new(
        &map,
        vec![
            entry(0, 0.5, 0, 0), // φ 0.1
            entry(2, 0.9, 0, 1), // φ 0.6, 14 m from the belief at 15 m
            entry(2, 0.1, 5, 2), // φ 0.6, 6 m
            entry(2, 0.1, 2, 3), // φ 0.6, 6 m, trained earlier
            entry(1, 0.5, 0, 4), // φ 0.3, 0 m
        ],
    )
    .unwrap();
    let q = prioritize(&map, &db, &[0.1, 0.3, 0.6], Location::new(1, 0.5)).unwrap();
    assert_eq!(q, vec![3, 2, 1, 4, 0]);
    assert!(matches!(
        prioritize(&map, &db, &[0.1, 0.3], Location::new(1, 0.5)),
        Err(LocError::LikelihoodLength { .. })
    ));
    assert!(LandmarkDatabase::new(&map, vec![entry(7, 0.5, 0, 0)]).is_err());
}

/// Database of `n` entries whose data is their index; the match function is equality.
fn db_of(map: &TopologicalMap, n: usize) -> LandmarkDatabase<u32> {
    LandmarkDatabase::new(
        map,
        (0..n)
            .map(|i| entry(i % 3, 0.5, i as u64, i as u32))
            .collect(),
    )
    .unwrap()
}

#[test]
fn early_exit_rules() {
    let map = map3();
    let db = db_of(&map, 100);
    let queue: Vec<usize> = (0..100).collect();
    let p = SearchParams::default();
    let eq = |q: &u32, d: &u32| q == d;
    // No match at all: stops after 30 % of the queue.
    let r = search(&db, &queue, &[1000u32, 1001], eq, &p);
    assert_eq!(
        (r.processed, r.stop, r.comparisons),
        (30, StopReason::EarlyExit, 60)
    );
    // One match at position 20: then 10 % (10 entries) without another → stop at 31.
    let r = search(&db, &queue, &[20u32, 1001], eq, &p);
    assert_eq!((r.processed, r.stop), (31, StopReason::EarlyExit));
    assert_eq!(r.matches[0].queue_position, 20);
    // One match at 3 and nothing in the next 10 %: position 40 is never reached.
    let r = search(&db, &queue, &[40u32, 3, 1000], eq, &p);
    assert_eq!(
        (r.matches.len(), r.processed, r.stop),
        (1, 14, StopReason::EarlyExit)
    );
    // Two matches (positions 3 and 10): 5 % after the second → stop at 16.
    let r = search(&db, &queue, &[10u32, 3, 1000], eq, &p);
    assert_eq!((r.processed, r.stop), (16, StopReason::EarlyExit));
    assert_eq!(
        r.matches.iter().map(|m| m.query).collect::<Vec<_>>(),
        vec![1, 0]
    );
    // A second match found in time resets the window: matches at 5 and 14 (< 6 + 10);
    // 60 is too late (5 entries after the second, 20 processed, end it).
    let r = search(&db, &queue, &[5u32, 14, 60, 1000], eq, &p);
    assert_eq!((r.matches.len(), r.processed), (2, 20));
    // Three matches end the search at once.
    let r = search(&db, &queue, &[2u32, 4, 6, 8], eq, &p);
    assert_eq!(
        (r.matches.len(), r.processed, r.stop),
        (3, 7, StopReason::EnoughMatches)
    );
    // Every region matched (only two).
    let r = search(&db, &queue, &[2u32, 4], eq, &p);
    assert_eq!((r.processed, r.stop), (5, StopReason::AllQueriesMatched));
    // The first match ends a region's search: a region matching several entries keeps
    // only the first in queue order.
    let r = search(
        &db,
        &queue,
        &[7u32],
        |q, d| d.is_multiple_of(7) && *d >= *q,
        &p,
    );
    assert_eq!(r.matches[0].entry, 7);
    // Without early exit the whole queue is read.
    let all = SearchParams {
        after_none: 2.0,
        ..p
    };
    let r = search(&db, &queue, &[1000u32], eq, &all);
    assert_eq!((r.processed, r.stop), (100, StopReason::QueueExhausted));
    let empty = search(&db, &[], &[1u32], eq, &p);
    assert_eq!(
        (empty.processed, empty.stop),
        (0, StopReason::QueueExhausted)
    );
}

fn pool(n: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .unwrap()
}

#[test]
fn parallel_equals_sequential_on_a_fixed_case() {
    let map = map3();
    let db = db_of(&map, 500);
    let queue = prioritize(&map, &db, &[0.2, 0.5, 0.3], Location::new(1, 0.2)).unwrap();
    let queries = [17u32, 301, 44, 2000];
    let m = |q: &u32, d: &u32| d % 97 == q % 97;
    let reference = search(&db, &queue, &queries, m, &SearchParams::default());
    for threads in [1, 2, 8] {
        for block in [0, 1, 3, 64] {
            let p = SearchParams {
                block,
                ..SearchParams::default()
            };
            let par = pool(threads).install(|| search_parallel(&db, &queue, &queries, m, &p));
            assert_eq!(par, reference, "threads {threads} block {block}");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn parallel_search_equals_sequential_for_1_2_8_threads(
        n in 0usize..400,
        queries in prop::collection::vec(0u32..50, 0..6),
        modulus in 1u32..60,
        phi in prop::collection::vec(0.0f64..1.0, 3),
        belief in (0usize..3, 0.0f64..=1.0),
        block in 0usize..20,
    ) {
        let map = map3();
        let db = db_of(&map, n);
        let queue = prioritize(&map, &db, &phi, Location::new(belief.0, belief.1)).unwrap();
        // A queue is a permutation of the database.
        let mut sorted = queue.clone();
        sorted.sort_unstable();
        prop_assert_eq!(sorted, (0..n).collect::<Vec<_>>());
        let m = |q: &u32, d: &u32| d % modulus == q % modulus && d.is_multiple_of(3);
        let p = SearchParams { block, ..SearchParams::default() };
        let reference = search(&db, &queue, &queries, m, &p);
        prop_assert!(reference.matches.len() <= 3);
        for threads in [1, 2, 8] {
            let par = pool(threads).install(|| search_parallel(&db, &queue, &queries, m, &p));
            prop_assert_eq!(&par, &reference);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// The radix-sorted queue equals a comparison sort on (φ desc, distance asc at f32
    /// precision, training order, index).
    #[test]
    fn queue_equals_comparison_sort(
        entries in prop::collection::vec((0usize..3, 0.0f64..=1.0, 0u64..5), 0..300),
        phi in prop::collection::vec(prop_oneof![Just(0.5f64), 0.0f64..1.0], 3),
        belief in (0usize..3, 0.0f64..=1.0),
    ) {
        let map = map3();
        let db = LandmarkDatabase::new(
            &map,
            entries.iter().enumerate().map(|(i, &(s, f, o))| entry(s, f, o, i as u32)).collect(),
        ).unwrap();
        let b = Location::new(belief.0, belief.1);
        let q = prioritize(&map, &db, &phi, b).unwrap();
        let field = map.distance_field(b).unwrap();
        let mut reference: Vec<usize> = (0..entries.len()).collect();
        let key = |i: usize| {
            let e = &db.entries()[i];
            let d = field.to_location(&map, e.location).unwrap() as f32;
            (phi[e.location.segment], d, e.training_order)
        };
        reference.sort_by(|&a, &b| {
            let (ka, kb) = (key(a), key(b));
            kb.0.total_cmp(&ka.0)
                .then(ka.1.total_cmp(&kb.1))
                .then(ka.2.cmp(&kb.2))
                .then(a.cmp(&b))
        });
        prop_assert_eq!(q, reference);
    }
}

#[test]
fn block_search_reports_comparison_errors_and_bad_shapes() {
    let map = map3();
    let db = db_of(&map, 40);
    let queue: Vec<usize> = (0..40).collect();
    let p = SearchParams::default();
    let failing = search_by_blocks(
        &db,
        &queue,
        2,
        8,
        |_, _| Err::<Vec<Vec<bool>>, _>("down"),
        &p,
    );
    assert_eq!(failing, Err(BlockSearchError::Compare("down")));
    let short = search_by_blocks(
        &db,
        &queue,
        2,
        8,
        |e, _| Ok::<_, ()>(vec![vec![false; 2]; e.len() - 1]),
        &p,
    );
    assert_eq!(
        short,
        Err(BlockSearchError::Shape {
            entries: 8,
            outcomes: 7
        })
    );
    let narrow = search_by_blocks(
        &db,
        &queue,
        2,
        8,
        |e, _| Ok::<_, ()>(vec![vec![false; 1]; e.len()]),
        &p,
    );
    assert!(matches!(narrow, Err(BlockSearchError::Shape { .. })));
}

proptest! {
    #[test]
    fn block_search_equals_sequential_for_any_block(
        n in 1usize..200,
        block in 0usize..70,
        queries in prop::collection::vec(0u32..300, 0..6),
        modulus in 1u32..400,
    ) {
        let map = map3();
        let db = db_of(&map, n);
        let queue = prioritize(&map, &db, &[0.5, 0.3, 0.2], Location::new(0, 0.5)).unwrap();
        let is_match = |q: &u32, d: &u32| d % modulus == *q % modulus;
        let p = SearchParams::default();
        let seq = search(&db, &queue, &queries, is_match, &p);
        // Only the locations travel with the queue; the data is compared "remotely".
        let meta = LandmarkDatabase::new(
            &map,
            db.entries().iter().map(|e| DatabaseEntry { data: (), location: e.location, training_order: e.training_order }).collect(),
        ).unwrap();
        let blocks = search_by_blocks(&meta, &queue, queries.len(), block, |entries, open| {
            Ok::<_, ()>(entries.iter().map(|&i| {
                queries.iter().enumerate().map(|(q, qd)| open[q] && is_match(qd, &db.entries()[i].data)).collect()
            }).collect())
        }, &p).unwrap();
        prop_assert_eq!(blocks, seq);
    }
}
