//! The Hough road tracker for profiling and for checking that a speed change keeps every result.
//!
//! ```text
//! cargo run --release -p beobot-examples --example hough_profile -- [PASSES]
//! cargo run --release -p beobot-examples --example hough_profile -- --digest > digest.txt
//! ```
//!
//! Without `--digest` it runs `HoughRoadTracker::update` on the demo's four bundled CamVid
//! frames in sequence, `PASSES` times (default 5): the workload of `beobot pipeline`, small
//! enough for `valgrind --tool=callgrind`. With `--digest` it prints, for every frame of
//! `testdata/road` and the bundled frames, the Canny edge count, every Hough segment, the VP
//! vote with and without a prior, the single-image result and the tracker's result and lines
//! over each folder in name order (exact `f32` Debug output): two builds with the same digest
//! give the same results bit for bit. `ROAD_VPSTEP` (VP candidate spacing, degrees) and
//! `ROAD_THETA` (Hough angle step, degrees) override the defaults, as in `road_eval`, for the
//! accuracy / time trade-off. With `--time` it prints the fastest and the median of
//! 200 rounds over the bundled frames, per frame, for each stage and the whole update: a
//! noisy shared host slows some rounds, rarely all of them (criterion's means are in
//! `cargo bench -p beobot-benches --bench road`).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use beobot_vision::edges::{canny_sobel, hough_segments};
use beobot_vision::road::hough::{HoughRoadParams, HoughRoadTracker, recognize_road};
use beobot_vision::road::hough_vp::{filter_segments, vote_vanishing_point};
use nalgebra::Point2;

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/..");

fn frames(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("frame folder")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "jpg"))
        .collect();
    v.sort();
    v
}

/// The parameters for a `width`×`height` frame with the environment's overrides.
fn params(width: u32, height: u32) -> HoughRoadParams {
    let mut p = HoughRoadParams::for_size(width, height);
    let env = |name: &str| std::env::var(name).ok().and_then(|v| v.parse::<f32>().ok());
    if let Some(k) = env("ROAD_VPSTEP") {
        p.vp.step_deg = k;
    }
    if let Some(k) = env("ROAD_THETA") {
        p.hough.theta = k.to_radians();
    }
    p
}

fn gray(path: &Path) -> image::GrayImage {
    image::open(path).expect("frame").to_luma8()
}

fn digest() -> String {
    let mut out = String::new();
    for sub in [
        "examples/assets/frames",
        "testdata/road/camvid",
        "testdata/road/camvid_holdout",
        "testdata/road/kitti",
        "testdata/road/yud",
    ] {
        let paths = frames(&Path::new(ROOT).join(sub));
        let mut tracker: Option<HoughRoadTracker> = None;
        for path in &paths {
            let g = gray(path);
            let (w, h) = g.dimensions();
            let p = params(w, h);
            let name = path.file_name().unwrap_or_default().to_string_lossy();
            let edges = canny_sobel(&g, &p.canny).expect("canny");
            let n_edges = edges.as_raw().iter().filter(|&&v| v != 0).count();
            let segs = hough_segments(&edges, &p.hough).expect("hough");
            let kept = filter_segments(&segs, &p.vp);
            let _ = writeln!(out, "# {sub}/{name} {w}x{h} edges {n_edges}");
            let _ = writeln!(out, "segments {segs:?}");
            let prior = Some(Point2::new(0.5 * w as f32, 0.55 * h as f32));
            for prev in [None, prior] {
                let vote = vote_vanishing_point(&kept, prev, &p.vp).expect("vote");
                let _ = writeln!(out, "vote {prev:?} {vote:?}");
            }
            let single = recognize_road(&g, &p).expect("single");
            let _ = writeln!(out, "single {single:?}");
            let t = tracker.get_or_insert_with(|| HoughRoadTracker::new(p));
            let r = t.update(&g).expect("update");
            let _ = writeln!(out, "tracked {r:?}");
            let _ = writeln!(out, "lines {:?}", t.lines());
            let _ = writeln!(out, "offset {:?}", t.lateral_offset_px());
        }
    }
    out
}

/// Fastest and median per-frame time (microseconds) of `f` over `rounds` rounds of `n` frames.
fn timed(rounds: usize, n: usize, mut f: impl FnMut(usize)) -> (f64, f64) {
    let mut per: Vec<f64> = (0..rounds)
        .map(|_| {
            let t0 = std::time::Instant::now();
            for k in 0..n {
                f(k);
            }
            t0.elapsed().as_secs_f64() * 1e6 / n as f64
        })
        .collect();
    per.sort_by(f64::total_cmp);
    (per[0], per[rounds / 2])
}

fn time_stages(assets: &[image::GrayImage]) {
    use std::hint::black_box;
    let (w, h) = assets[0].dimensions();
    let p = params(w, h);
    let n = assets.len();
    let edges: Vec<_> = assets
        .iter()
        .map(|g| canny_sobel(g, &p.canny).expect("canny"))
        .collect();
    let kept: Vec<_> = edges
        .iter()
        .map(|e| filter_segments(&hough_segments(e, &p.hough).expect("hough"), &p.vp))
        .collect();
    let rounds = 200;
    let report = |name: &str, (best, median): (f64, f64)| {
        println!("{name:<8} fastest {best:8.1} us  median {median:8.1} us per frame");
    };
    report(
        "canny",
        timed(rounds, n, |k| {
            black_box(canny_sobel(&assets[k], &p.canny).expect("canny"));
        }),
    );
    report(
        "hough",
        timed(rounds, n, |k| {
            black_box(hough_segments(&edges[k], &p.hough).expect("hough"));
        }),
    );
    let prior = Some(Point2::new(160.0, 130.0));
    report(
        "vote",
        timed(rounds, n, |k| {
            black_box(vote_vanishing_point(&kept[k], prior, &p.vp).expect("vote"));
        }),
    );
    let mut t = HoughRoadTracker::new(p);
    report(
        "update",
        timed(rounds, n, |k| {
            black_box(t.update(&assets[k]).expect("update"));
        }),
    );
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.iter().any(|a| a == "--digest") {
        print!("{}", digest());
        return;
    }
    let assets: Vec<image::GrayImage> = frames(&Path::new(ROOT).join("examples/assets/frames"))
        .iter()
        .map(|p| gray(p))
        .collect();
    if args.iter().any(|a| a == "--time") {
        time_stages(&assets);
        return;
    }
    let passes: usize = args.first().and_then(|a| a.parse().ok()).unwrap_or(5);
    let (w, h) = assets[0].dimensions();
    let mut t = HoughRoadTracker::new(params(w, h));
    let mut lines = 0;
    for _ in 0..passes {
        for g in &assets {
            lines += t.update(g).expect("update").lines.len();
        }
    }
    println!(
        "{} frames, {lines} road lines in all",
        passes * assets.len()
    );
}
