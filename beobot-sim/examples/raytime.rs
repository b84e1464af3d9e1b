//! Quick wall-clock timing of the laser ray casts (parry2d BVH vs the 5 cm grid tracer) over
//! the library world; the criterion bench `benches/benches/sim.rs` is the reference.
use beobot_sim::builtin;
use beobot_sim::geometry::{GridTracer, Scene};
use nalgebra::Point2;
use std::time::Instant;

fn main() {
    let world = builtin::world("library").expect("library");
    let scene = Scene::new(&world);
    let tracer = GridTracer::new(
        &world,
        Point2::new(-40.0, -40.0),
        Point2::new(460.0, 140.0),
        0.05,
    );
    let angles = beobot_sim::sensors::SensorParams::default().laser_angles();
    let origins = [
        Point2::new(60.0f32, 0.5),
        Point2::new(140.0, 50.0),
        Point2::new(220.0, 95.0),
    ];
    let n = 200;
    let t = Instant::now();
    let mut s = 0.0f32;
    for _ in 0..n {
        for o in &origins {
            for a in &angles {
                s += scene.cast(*o, *a, 30.0).unwrap_or(30.0);
            }
        }
    }
    let parry = t.elapsed().as_secs_f64();
    let t = Instant::now();
    for _ in 0..n {
        for o in &origins {
            for a in &angles {
                s += tracer.cast(*o, *a, 30.0).unwrap_or(30.0);
            }
        }
    }
    let grid = t.elapsed().as_secs_f64();
    let rays = (n * origins.len() * angles.len()) as f64;
    println!(
        "rays {rays} parry2d {:.2} Mrays/s grid {:.2} Mrays/s (checksum {s})",
        rays / parry / 1e6,
        rays / grid / 1e6
    );
}
