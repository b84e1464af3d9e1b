//! Local planners of beobot-nav on a real laser scan (Intel lab log, testdata/nav): the
//! elastic band (dissertation: 1.8 ms), the DWA (5 ms) and the nearness diagram.

use beobot_nav::dwa::{DwaGoal, DwaParams, Velocity, dwa_command};
use beobot_nav::elastic_band::{ElasticBandParams, elastic_band};
use beobot_nav::footprint::Footprint;
use beobot_nav::nearness_diagram::{NearnessParams, nearness_diagram};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::Point2;
use std::hint::black_box;

const LOG: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../testdata/nav/intel-flaser-every45.log"
);

/// (ranges, angles) of scan `k` of the test log: 180 beams over 180 deg.
fn scan(k: usize) -> (Vec<f32>, Vec<f32>) {
    let text = std::fs::read_to_string(LOG).expect("testdata/nav log");
    let line = text.lines().nth(k).expect("scan index");
    let f: Vec<&str> = line.split_whitespace().collect();
    let n: usize = f[1].parse().expect("beam count");
    let ranges = f[2..2 + n]
        .iter()
        .map(|v| v.parse().expect("range"))
        .collect();
    let angles = (0..n)
        .map(|i| (-90.0 + 180.0 * i as f32 / n as f32).to_radians())
        .collect();
    (ranges, angles)
}

fn points(ranges: &[f32], angles: &[f32]) -> Vec<Point2<f32>> {
    ranges
        .iter()
        .zip(angles)
        .filter(|(r, _)| **r < 40.0)
        .map(|(r, a)| Point2::new(r * a.cos(), r * a.sin()))
        .collect()
}

fn bench_nav(c: &mut Criterion) {
    // Scan 1: a corridor with walls 0.6-3 m away, 180 returns.
    let (ranges, angles) = scan(1);
    let pts = points(&ranges, &angles);
    let fp = Footprint::default();

    let mut g = c.benchmark_group("elastic_band");
    // 48 points = the 7.2 m look-ahead of the 64x64 local map at 0.15 m per step.
    for n in [24usize, 48, 96] {
        let path: Vec<_> = (0..n).map(|i| Point2::new(0.15 * i as f32, 0.0)).collect();
        g.throughput(Throughput::Elements(n as u64));
        g.bench_with_input(
            BenchmarkId::new("intel_scan_180pts", n),
            &path,
            |b, path| {
                b.iter(|| {
                    elastic_band(
                        black_box(path),
                        black_box(&pts),
                        &fp,
                        &ElasticBandParams::default(),
                    )
                })
            },
        );
    }
    g.finish();

    let mut g = c.benchmark_group("dwa");
    let defaults = DwaParams::default();
    // Default window: 7 speeds x 41 rotation speeds; the finer one: 0.05 steps (13 x 80).
    for (name, params) in [
        ("default_287_arcs", defaults),
        (
            "fine_step_0.05",
            DwaParams {
                speed_step_mps: 0.05,
                yaw_rate_step_radps: 0.05,
                ..defaults
            },
        ),
    ] {
        g.bench_function(BenchmarkId::new("intel_scan_180pts", name), |b| {
            b.iter(|| {
                dwa_command(
                    Velocity::new(0.5, 0.0),
                    DwaGoal::Heading(black_box(0.3)),
                    black_box(&pts),
                    &fp,
                    &params,
                )
            })
        });
    }
    g.finish();

    let mut g = c.benchmark_group("nearness_diagram");
    g.throughput(Throughput::Elements(ranges.len() as u64));
    g.bench_function("intel_scan_180_beams", |b| {
        b.iter(|| {
            nearness_diagram(
                black_box(&ranges),
                black_box(&angles),
                Point2::new(5.0, 0.0),
                0.3,
                &NearnessParams::default(),
            )
        })
    });
    g.finish();
}

criterion_group!(benches, bench_nav);
criterion_main!(benches);
