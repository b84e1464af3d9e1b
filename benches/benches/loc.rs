//! Localization benches (issue 6): one full MCL update (motion + gist + landmark +
//! estimate + resampling check) for N = 100 … 100,000 particles, the landmark priority
//! queue for databases of up to 100,000 entries, and the landmark search sequential vs
//! parallel.
#![allow(missing_docs)]

use std::hint::black_box;

use beobot_loc::landmark_search::{
    DatabaseEntry, LandmarkDatabase, SearchParams, prioritize, search, search_parallel,
};
use beobot_loc::mcl::{EstimateKind, LandmarkObservation, MclParams, MonteCarloLocalizer};
use beobot_map::topological::{Location, TopologicalMap};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::Point2;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

/// The 540 m, twelve-segment street grid of the simulation test.
fn grid_map() -> TopologicalMap {
    let nodes: Vec<Point2<f32>> = (0..3)
        .flat_map(|j| (0..3).map(move |i| Point2::new(50.0 * i as f32, 40.0 * j as f32)))
        .collect();
    let n = |i: usize, j: usize| j * 3 + i;
    let edges = vec![
        [n(0, 0), n(1, 0)],
        [n(1, 0), n(2, 0)],
        [n(2, 0), n(2, 1)],
        [n(2, 1), n(2, 2)],
        [n(2, 2), n(1, 2)],
        [n(1, 2), n(0, 2)],
        [n(0, 2), n(0, 1)],
        [n(0, 1), n(0, 0)],
        [n(1, 0), n(1, 1)],
        [n(1, 1), n(1, 2)],
        [n(0, 1), n(1, 1)],
        [n(1, 1), n(2, 1)],
    ];
    let segments = (0..edges.len()).map(|e| vec![e]).collect();
    TopologicalMap::new(nodes, edges, segments).unwrap()
}

fn bench_mcl(c: &mut Criterion) {
    let map = grid_map();
    let mut group = c.benchmark_group("mcl_full_update");
    for n in [100usize, 1_000, 10_000, 100_000] {
        group.throughput(Throughput::Elements(n as u64));
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, &n| {
            let mut rng = StdRng::seed_from_u64(1);
            let params = MclParams::default().with_particles(n);
            let mut mcl = MonteCarloLocalizer::new_at(&map, Location::new(0, 0.1), params).unwrap();
            let mut phi = vec![0.02; map.segment_count()];
            phi[0] = 0.7;
            // Three seconds of odometry history before the first late observation.
            let mut t = 0.0;
            for _ in 0..45 {
                t += 1.0 / 15.0;
                mcl.predict(&map, t, 0.0, &mut rng).unwrap();
            }
            b.iter(|| {
                t += 1.0 / 15.0;
                // One landmark match from the frame 2 s ago, as in the dissertation's timeline.
                let obs = [LandmarkObservation {
                    frame_time_s: t - 2.0,
                    location: Location::new(0, 0.3),
                }];
                let out = mcl
                    .step(&map, t, 0.0, Some(&phi), &obs, EstimateKind::Best, &mut rng)
                    .unwrap();
                black_box(out)
            });
        });
    }
    group.finish();
}

fn database(map: &TopologicalMap, n: usize, rng: &mut StdRng) -> LandmarkDatabase<u64> {
    let nseg = map.segment_count();
    let entries = (0..n)
        .map(|i| DatabaseEntry {
            data: i as u64,
            location: Location::new(rng.random_range(0..nseg), rng.random::<f64>()),
            training_order: rng.random_range(0..20),
        })
        .collect();
    LandmarkDatabase::new(map, entries).unwrap()
}

fn bench_queue(c: &mut Criterion) {
    let map = grid_map();
    let mut rng = StdRng::seed_from_u64(2);
    let phi: Vec<f64> = (0..map.segment_count())
        .map(|_| rng.random::<f64>())
        .collect();
    let mut group = c.benchmark_group("landmark_priority_queue");
    for n in [1_000usize, 10_000, 100_000] {
        let db = database(&map, n, &mut rng);
        group.throughput(Throughput::Elements(n as u64));
        group.bench_with_input(BenchmarkId::from_parameter(n), &db, |b, db| {
            b.iter(|| black_box(prioritize(&map, db, &phi, Location::new(4, 0.5)).unwrap()));
        });
    }
    group.finish();
}

/// A deliberately costly match (about 2 µs of work) so that thread counts matter.
fn costly_match(q: &u64, d: &u64) -> bool {
    let mut h = q ^ d;
    for _ in 0..2_000 {
        h = h
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
    }
    black_box(h);
    *q == *d
}

fn bench_search(c: &mut Criterion) {
    let map = grid_map();
    let mut rng = StdRng::seed_from_u64(3);
    let db = database(&map, 20_000, &mut rng);
    let phi = vec![1.0; map.segment_count()];
    let queue = prioritize(&map, &db, &phi, Location::new(0, 0.5)).unwrap();
    // Five query regions, one of which matches late in the queue.
    let queries = [queue[3_000] as u64, 1 << 40, 1 << 41, 1 << 42, 1 << 43];
    let p = SearchParams::default();
    let mut group = c.benchmark_group("landmark_search_20000");
    group.sample_size(10);
    group.bench_function("sequential", |b| {
        b.iter(|| black_box(search(&db, &queue, &queries, costly_match, &p)));
    });
    for threads in [1usize, 2, 4] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        group.bench_function(BenchmarkId::new("parallel", threads), |b| {
            b.iter(|| {
                pool.install(|| black_box(search_parallel(&db, &queue, &queries, costly_match, &p)))
            });
        });
    }
    group.finish();
}

criterion_group!(benches, bench_mcl, bench_queue, bench_search);
criterion_main!(benches);
