//! Renders camera views along a built-in route and writes them with the Hough road
//! recognizer's lines drawn in (`cargo run -p beobot-sim --example camera_view -- OUT_DIR`).

use beobot_sim::builtin;
use beobot_sim::camera::{RenderParams, render_view};
use beobot_vision::road::{RoadEstimator, RoadMethod};
use image::Rgb;
use nalgebra::Isometry2;
use rand::SeedableRng;

fn line(img: &mut image::RgbImage, a: [f32; 2], b: [f32; 2], c: Rgb<u8>) {
    let n = ((b[0] - a[0]).abs().max((b[1] - a[1]).abs()) as usize).max(1);
    for k in 0..=n {
        let s = k as f32 / n as f32;
        let (x, y) = (a[0] + (b[0] - a[0]) * s, a[1] + (b[1] - a[1]) * s);
        if x >= 0.0 && y >= 0.0 && (x as u32) < img.width() && (y as u32) < img.height() {
            img.put_pixel(x as u32, y as u32, c);
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let out = args.get(1).cloned().unwrap_or_else(|| "/tmp".into());
    let world = args.get(2).map_or_else(builtin::short_world, |n| {
        builtin::world(n).unwrap_or_else(builtin::short_world)
    });
    let p = RenderParams::default();
    let mut rng = rand::rngs::StdRng::seed_from_u64(3);
    // Poses as x,y,heading triples after the world name, or these.
    let given: Vec<(f32, f32, f32)> = args
        .iter()
        .skip(3)
        .filter(|a| a.contains(','))
        .map(|a| {
            let v: Vec<f32> = a.split(',').map(|t| t.parse().unwrap()).collect();
            (v[0], v[1], v[2])
        })
        .collect();
    let default_poses = [
        (10.0, 0.0, 0.0),
        (10.0, 1.0, 0.0),
        (10.0, 0.0, 0.15),
        (10.0, -1.0, -0.15),
        (60.0, 0.0, 0.0),
        (135.0, 0.0, 0.6),
    ];
    if args.get(3).is_some_and(|a| a == "seq") {
        // A straight drive at 0.7 m/s, 10 Hz, one estimator: the frames without a road.
        let mut est = RoadEstimator::new(RoadMethod::Hough, p.camera().unwrap()).unwrap();
        let mut fails = 0;
        let mut errors: [Vec<f32>; 2] = [Vec::new(), Vec::new()];
        let replay: Vec<(f32, f32, f32)> = std::env::var("POSES_IN")
            .map(|p| {
                std::fs::read_to_string(p)
                    .unwrap()
                    .lines()
                    .map(|l| {
                        let v: Vec<f32> = l.split(',').map(|t| t.parse().unwrap()).collect();
                        (v[0], v[1], v[2])
                    })
                    .collect()
            })
            .unwrap_or_default();
        let n = if replay.is_empty() { 300 } else { replay.len() };
        let n: usize = std::env::var("N").map_or(n, |v| v.parse::<usize>().unwrap().min(n));
        for k in 0..n {
            let (x, y, a) = replay.get(k).copied().unwrap_or((
                2.0 + 0.07 * k as f32,
                0.2 + 0.1 * (k as f32 * 0.05).sin(),
                0.02 * (k as f32 * 0.1).sin(),
            ));
            let pose = Isometry2::new([x, y].into(), a);
            let img = render_view(&world, &pose, &[], &p, &mut rng).unwrap();
            if std::env::var("RESET").is_ok() {
                est.reset();
            }
            let mut r = est.step(&img).unwrap();
            if r.lateral_offset_m.is_none() && std::env::var("RETRY").is_ok() {
                est.reset();
                r = est.step(&img).unwrap();
            }
            // On a first leg along the x axis (the built-in routes' start at the origin
            // heading east or north), the robot's true offset is its y (or −x): the error of
            // the road observation, split by one or two boundaries.
            if let Some(o) =
                beobot_sim::camera::road_observation(&r, &p.camera().unwrap(), p.forward_m)
                && x > 3.0
                && x < std::env::var("LEG_END").map_or(85.0, |v| v.parse().unwrap())
            {
                let both = r.left.is_some() && r.right.is_some();
                errors[usize::from(both)].push(o.lateral_m - y);
            }
            // PRINT=k0,k1: every frame's observation in that window against the first
            // leg's truth (lateral y, road heading -a); SAVE=1 also writes every fifth frame
            // of it with the estimate drawn in.
            if let Ok(w) = std::env::var("PRINT") {
                let v: Vec<usize> = w.split(',').map(|t| t.parse().unwrap()).collect();
                if (v[0]..=v[1]).contains(&k) {
                    if std::env::var("SAVE").is_ok() && k % 5 == 0 {
                        let mut img = img.clone();
                        draw(&mut img, &r);
                        img.save(format!("{out}/frame{k}.png")).unwrap();
                    }
                    let o =
                        beobot_sim::camera::road_observation(&r, &p.camera().unwrap(), p.forward_m);
                    println!(
                        "{k} pose ({x:.2},{y:.2},{a:.2}) true (h {:.2}, lat {y:.2}) obs {:?} sides {}{} conf {:.2} {:?}",
                        -a,
                        o.map(|o| (
                            (o.heading_rad * 100.0).round() / 100.0,
                            (o.lateral_m * 100.0).round() / 100.0
                        )),
                        if r.left.is_some() { "L" } else { "-" },
                        if r.right.is_some() { "R" } else { "-" },
                        r.confidence,
                        r.reason
                    );
                }
            }
            if r.lateral_offset_m.is_none() {
                fails += 1;
                if fails % 40 == 1 {
                    let mut img = img.clone();
                    draw(&mut img, &r);
                    img.save(format!("{out}/fail{k}.png")).unwrap();
                    println!("{k}: {:?} {:?} {:?} {:?}", r.vp, r.left, r.right, r.reason);
                }
            }
        }
        println!("fails {fails} of {n}");
        for (k, e) in errors.iter_mut().enumerate() {
            e.sort_by(f32::total_cmp);
            let rms = (e.iter().map(|v| v * v).sum::<f32>() / e.len().max(1) as f32).sqrt();
            let mad = e.get(e.len() / 2).copied().unwrap_or(f32::NAN);
            let mut abs: Vec<f32> = e.iter().map(|v| v.abs()).collect();
            abs.sort_by(f32::total_cmp);
            println!(
                "{} boundaries: {} frames, lateral error rms {rms:.3} m, median {mad:.3} m, median |error| {:.3} m",
                k + 1,
                e.len(),
                abs.get(abs.len() / 2).copied().unwrap_or(f32::NAN)
            );
        }
        return;
    }
    let poses = if given.is_empty() {
        default_poses.to_vec()
    } else {
        given
    };
    for (k, &(x, y, a)) in poses.iter().enumerate() {
        let pose = Isometry2::new([x, y].into(), a);
        let t = std::time::Instant::now();
        let mut img = render_view(&world, &pose, &[], &p, &mut rng).unwrap();
        let dt = t.elapsed();
        let mut est = RoadEstimator::new(RoadMethod::Hough, p.camera().unwrap()).unwrap();
        let t = std::time::Instant::now();
        let mut r = est.step(&img).unwrap();
        for _ in 0..4 {
            r = est.step(&img).unwrap();
        }
        let de = t.elapsed() / 5;
        println!(
            "{k}: pose ({x},{y},{a}) render {dt:?} hough {de:?} heading {:?} lateral {:?} conf {} reason {:?}",
            r.heading_deg, r.lateral_offset_m, r.confidence, r.reason
        );
        draw(&mut img, &r);
        img.save(format!("{out}/view{k}.png")).unwrap();
    }
}

/// Draws the estimate: left boundary red, right blue, the VP yellow, the center green.
fn draw(img: &mut image::RgbImage, r: &beobot_vision::road::RoadEstimate) {
    for (s, c) in [(r.left, Rgb([255, 0, 0])), (r.right, Rgb([0, 0, 255]))] {
        if let Some(s) = s {
            line(img, [s[0].x, s[0].y], [s[1].x, s[1].y], c);
        }
    }
    if let Some(v) = r.vp {
        line(img, [v.x - 4.0, v.y], [v.x + 4.0, v.y], Rgb([255, 255, 0]));
        line(img, [v.x, v.y - 4.0], [v.x, v.y + 4.0], Rgb([255, 255, 0]));
    }
    if let Some(c) = r.center_x {
        line(
            img,
            [c, r.center_y - 3.0],
            [c, r.center_y + 3.0],
            Rgb([0, 255, 0]),
        );
    }
}
