//! SIFT extraction and descriptor matching (issue 5; dissertation Table 2.8).
//!
//! * `sift_extract`: 640x480 (img1 of the graf testdata cropped at (80, 80)) on one thread,
//!   and 1920x1080 (img1 resized, bilinear) on one thread and with `sift_parallel`. OpenCV's
//!   times on the same inputs come from `benches/sift_opencv.py`.
//! * `brute_force`: 1000 queries x 100,000 database descriptors (serial and parallel).
//! * `kd_forest`: 1000 queries against 1,000,000 database descriptors at several check budgets. The index
//!   build time and the fraction of exact nearest neighbours each budget finds are printed
//!   once before the timings.
//!
//! The 1,000,000-descriptor database: the real SIFT descriptors of graf img1..img4 (about
//! 13,000), each also repeated with uniform noise of +-12 per byte (saturating) until there are
//! 1,000,000, a stand-in for a large landmark database of many similar views. The queries are
//! real descriptors of images not in it (img1 rotated by 90 degrees and img3 resized to 1.25x),
//! so their nearest neighbours are genuine near matches, as in recognition.

use std::hint::black_box;
use std::time::Instant;

use beobot_vision::matching::{
    KdForest, KdForestParams, brute_force_knn2, brute_force_knn2_parallel,
};
use beobot_vision::sift::{Descriptor, SiftParams, sift, sift_parallel};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use image::GrayImage;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

const DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../testdata/keypoints/");

fn load(i: usize) -> GrayImage {
    image::open(format!("{DIR}img{i}.png"))
        .expect("testdata")
        .to_luma8()
}

fn inputs() -> (GrayImage, GrayImage) {
    let img1 = load(1);
    let vga = image::imageops::crop_imm(&img1, 80, 80, 640, 480).to_image();
    let hd = image::imageops::resize(&img1, 1920, 1080, image::imageops::FilterType::Triangle);
    (vga, hd)
}

/// On-CPU time of the calling thread, nanoseconds (Linux `/proc/thread-self/schedstat`).
/// The bench machine is shared, so wall time includes waiting for a core; CPU time is the
/// fairer side-by-side figure (benches/sift_opencv.py reports `time.thread_time()`).
fn thread_cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}

fn report_cpu_time(name: &str, img: &GrayImage, p: &SiftParams, runs: usize) {
    let mut best = u64::MAX;
    let mut n = 0;
    for _ in 0..runs {
        let Some(t0) = thread_cpu_ns() else { return };
        n = sift(img, p).unwrap().keypoints.len();
        let Some(t1) = thread_cpu_ns() else { return };
        best = best.min(t1 - t0);
    }
    eprintln!(
        "sift serial {name}: {:.1} ms thread CPU time (best of {runs}), {n} keypoints",
        best as f64 / 1e6
    );
}

fn bench_extract(c: &mut Criterion) {
    if !wanted("sift_extract") {
        return;
    }
    let (vga, hd) = inputs();
    let p = SiftParams::default();
    report_cpu_time("640x480", &vga, &p, 10);
    report_cpu_time("1920x1080", &hd, &p, 3);
    let mut g = c.benchmark_group("sift_extract");
    g.sample_size(10);
    for (name, img) in [("640x480", &vga), ("1920x1080", &hd)] {
        g.throughput(Throughput::Elements(u64::from(img.width() * img.height())));
        g.bench_with_input(BenchmarkId::new("serial", name), img, |b, img| {
            b.iter(|| sift(black_box(img), &p).unwrap())
        });
        g.bench_with_input(BenchmarkId::new("parallel", name), img, |b, img| {
            b.iter(|| sift_parallel(black_box(img), &p).unwrap())
        });
    }
    g.finish();
}

fn real_descriptors(imgs: &[GrayImage]) -> Vec<Descriptor> {
    imgs.iter()
        .flat_map(|i| {
            sift_parallel(i, &SiftParams::default())
                .unwrap()
                .descriptors
        })
        .collect()
}

fn database(n: usize) -> Vec<Descriptor> {
    let base = real_descriptors(&[load(1), load(2), load(3), load(4)]);
    let mut rng = StdRng::seed_from_u64(1);
    let mut db = base.clone();
    let mut k = 0;
    while db.len() < n {
        let d = &base[k % base.len()];
        db.push(std::array::from_fn(|i| {
            (i32::from(d[i]) + rng.random_range(-12..=12)).clamp(0, 255) as u8
        }));
        k += 1;
    }
    db
}

fn queries(n: usize) -> Vec<Descriptor> {
    let rot = image::imageops::rotate90(&load(1));
    let i3 = load(3);
    let big = image::imageops::resize(&i3, 1000, 800, image::imageops::FilterType::Triangle);
    let mut q = real_descriptors(&[rot, big]);
    // Spread the picks over the whole set.
    let step = (q.len() / n).max(1);
    q = q.into_iter().step_by(step).take(n).collect();
    q
}

/// Whether a criterion name filter on the command line selects `group` (no filter: all).
/// The 1,000,000-descriptor setup takes minutes, so it is skipped when not wanted.
fn wanted(group: &str) -> bool {
    let filters: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with('-') && a.parse::<f64>().is_err())
        .collect();
    filters.is_empty() || filters.iter().any(|f| group.contains(f.as_str()))
}

fn bench_brute_force(c: &mut Criterion) {
    if !wanted("brute_force") {
        return;
    }
    let db = database(100_000);
    let qs = queries(1000);
    if let Some(t0) = thread_cpu_ns() {
        let _ = black_box(brute_force_knn2(&qs, &db));
        if let Some(t1) = thread_cpu_ns() {
            eprintln!(
                "brute force serial 1000 x 100,000: {:.0} ms thread CPU time",
                (t1 - t0) as f64 / 1e6
            );
        }
    }
    let mut g = c.benchmark_group("brute_force");
    g.sample_size(10);
    g.throughput(Throughput::Elements(qs.len() as u64));
    g.bench_function("serial/1000x100000", |b| {
        b.iter(|| brute_force_knn2(black_box(&qs), &db))
    });
    g.bench_function("parallel/1000x100000", |b| {
        b.iter(|| brute_force_knn2_parallel(black_box(&qs), &db))
    });
    g.finish();
}

fn bench_kd_forest(c: &mut Criterion) {
    if !wanted("kd_forest") {
        return;
    }
    let db = database(1_000_000);
    let qs = queries(1000);
    let mut g = c.benchmark_group("kd_forest");
    g.sample_size(10);
    g.throughput(Throughput::Elements(qs.len() as u64));
    let t = Instant::now();
    let exact = brute_force_knn2_parallel(&qs, &db);
    let exact_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let forest = KdForest::build_parallel(db, KdForestParams::default()).unwrap();
    let build_s = t.elapsed().as_secs_f64();
    eprintln!(
        "kd-forest: {} trees, leaf {}, build {:.2} s (parallel) over 1,000,000; exact brute force \
         1000 x 1,000,000 took {:.1} s (parallel)",
        forest.params().trees,
        forest.params().leaf_size,
        build_s,
        exact_s
    );
    let checks = [256usize, 512, 1024, 2048, 4096];
    for &m in &checks {
        let t0 = thread_cpu_ns().unwrap_or(0);
        let approx = forest.knn2_batch(&qs, m);
        let cpu_ms = thread_cpu_ns().map_or(f64::NAN, |t1| (t1 - t0) as f64 / 1e6);
        let found = approx
            .iter()
            .zip(&exact)
            .filter(|(a, e)| a.map(|a| a.best_distance2) == e.map(|e| e.best_distance2))
            .count();
        eprintln!(
            "kd-forest checks {m}: {found}/{} exact nearest neighbours found, serial search \
             {cpu_ms:.0} ms thread CPU time",
            qs.len()
        );
    }
    for &m in &checks {
        g.bench_with_input(BenchmarkId::new("serial/1000x1000000", m), &m, |b, &m| {
            b.iter(|| forest.knn2_batch(black_box(&qs), m))
        });
        g.bench_with_input(BenchmarkId::new("parallel/1000x1000000", m), &m, |b, &m| {
            b.iter(|| forest.knn2_batch_parallel(black_box(&qs), m))
        });
    }
    g.finish();
}

criterion_group!(benches, bench_extract, bench_brute_force, bench_kd_forest);
criterion_main!(benches);
