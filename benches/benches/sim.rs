//! beobot-sim: one simulated 10 Hz step (from the first 30 s of the library route), the whole
//! library route and the short test route, and laser ray casting with parry2d's BVH against the hand-written grid ray
//! tracer (5 cm cells) over the library world; the camera mode's rendered 320×240 view, alone
//! and with the Hough road recognizer on it.
use beobot_sim::builtin;
use beobot_sim::camera::{CameraSensor, RenderParams, render_view};
use beobot_sim::crowd::Crowd;
use beobot_sim::episode::{EpisodeConfig, run_episode};
use beobot_sim::geometry::{GridTracer, Scene};
use beobot_sim::sensors::SensorParams;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::{Isometry2, Point2};
use rand::SeedableRng;
use std::hint::black_box;

fn episodes(c: &mut Criterion) {
    let library = builtin::world("library").unwrap();
    let mut g = c.benchmark_group("sim_episode");
    g.sample_size(10);
    // 300 steps (30 s) of the library route at high crowd, setup included; criterion's
    // figure divided by 300 is one 10 Hz step.
    let mut cfg = EpisodeConfig::new("library", 1, "high");
    cfg.max_time_s = Some(30.0);
    g.throughput(Throughput::Elements(300));
    g.bench_function("library_high_300_steps", |b| {
        b.iter(|| run_episode(black_box(&library), &cfg).unwrap())
    });
    // A whole built-in route (the library route at low crowd, about 1000 simulated
    // seconds): criterion's time against the summary's `sim_s` is the real-time factor.
    let cfg = EpisodeConfig::new("library", 1, "low");
    g.throughput(Throughput::Elements(1));
    g.bench_function("library_low_whole_route", |b| {
        b.iter(|| run_episode(black_box(&library), &cfg).unwrap())
    });
    let short = builtin::short_world();
    let cfg = EpisodeConfig::new("short", 1, "low");
    g.throughput(Throughput::Elements(1));
    g.bench_function("short_route_whole", |b| {
        b.iter(|| run_episode(black_box(&short), &cfg).unwrap())
    });
    g.finish();
}

fn ray_casts(c: &mut Criterion) {
    let world = builtin::world("library").unwrap();
    let scene = Scene::new(&world);
    let tracer = GridTracer::new(
        &world,
        Point2::new(-40.0, -40.0),
        Point2::new(460.0, 140.0),
        0.05,
    );
    let angles = SensorParams::default().laser_angles();
    let origins = [
        Point2::new(60.0f32, 0.5),
        Point2::new(140.0, 50.0),
        Point2::new(220.0, 95.0),
    ];
    let mut g = c.benchmark_group("sim_ray_casts");
    g.throughput(Throughput::Elements((angles.len() * origins.len()) as u64));
    g.bench_function("parry2d_bvh", |b| {
        b.iter(|| {
            let mut s = 0.0f32;
            for o in &origins {
                for a in &angles {
                    s += scene.cast(*o, *a, 30.0).unwrap_or(30.0);
                }
            }
            black_box(s)
        })
    });
    g.bench_function("grid_tracer_5cm", |b| {
        b.iter(|| {
            let mut s = 0.0f32;
            for o in &origins {
                for a in &angles {
                    s += tracer.cast(*o, *a, 30.0).unwrap_or(30.0);
                }
            }
            black_box(s)
        })
    });
    g.finish();
}

fn camera(c: &mut Criterion) {
    let library = builtin::world("library").unwrap();
    let mut rng = rand::rngs::StdRng::seed_from_u64(1);
    // The high crowd's pedestrians, 30 m into the first leg, looking down the road.
    let crowd = Crowd::new(&library, library.crowd.high, &mut rng);
    let pose = Isometry2::new([30.0, 0.2].into(), 0.03);
    let p = RenderParams::default();
    let mut g = c.benchmark_group("sim_camera");
    g.sample_size(20);
    g.throughput(Throughput::Elements(1));
    g.bench_function("render_320x240_library_high", |b| {
        b.iter(|| render_view(black_box(&library), &pose, crowd.positions(), &p, &mut rng).unwrap())
    });
    // One camera-mode step's sensing: the render plus the Hough recognizer's tracked frame.
    let mut sensor = CameraSensor::new(p, 1).unwrap();
    g.bench_function("render_and_recognize_320x240", |b| {
        b.iter(|| {
            sensor
                .observe(black_box(&library), &pose, crowd.positions())
                .unwrap()
        })
    });
    // 300 camera-mode steps (30 s) of the library route at low crowd, setup included.
    let mut cfg = EpisodeConfig::new("library", 1, "low");
    cfg.max_time_s = Some(30.0);
    cfg.camera = Some(p);
    g.sample_size(10);
    g.throughput(Throughput::Elements(300));
    g.bench_function("library_low_camera_300_steps", |b| {
        b.iter(|| run_episode(black_box(&library), &cfg).unwrap())
    });
    g.finish();
}

criterion_group!(benches, episodes, ray_casts, camera);
criterion_main!(benches);
