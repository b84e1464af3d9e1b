//! Road recognizers on `testdata/road`, image by image: per-image errors as CSV and overlay
//! PNGs, and a summary per method and split.
//!
//! ```text
//! cargo run --release -p beobot-examples --example road_eval -- [OUT_DIR] [--no-overlays]
//! ```
//!
//! - York Urban (yud/, 51 images): the VP's angle to the nearer of the two ground-truth
//!   horizontal vanishing directions (camera rays with the data set's f = 337.459 px and
//!   principal point), within 5° counted. Split: even positions in name order = tuning,
//!   odd = held out.
//! - CamVid (camvid/ = tuning, camvid_holdout/ = held out) and KITTI (ego lane): road-center
//!   error on the estimate's center row as a share of the labelled road width on that row;
//!   the image center is the trivial baseline.
//!
//! Overlays: Canny edges (grey), Hough segments kept by the VP filter (blue), road region
//! (green tint), boundaries (red), VP (cyan cross), ground-truth VPs (green crosses) or the
//! labelled center (magenta tick), estimated center (yellow tick). The scoring is
//! `beobot-vision/tests/common/road_score.rs`, shared with the real-data tests.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use beobot_vision::channels::intensity_u8;
use beobot_vision::edges::{HoughSegmentParams, SobelCannyParams, canny_sobel, hough_segments};
use beobot_vision::road::hough_vp::{HoughVpParams, filter_segments};
use beobot_vision::road::{Camera, RoadEstimate, RoadEstimator, RoadMethod, RoadParams};
use image::{Rgb, RgbImage};
use imageproc::drawing::{draw_cross_mut, draw_line_segment_mut};
use nalgebra::Point2;

#[path = "../../beobot-vision/tests/common/road_score.rs"]
mod road_score;
use road_score::{DIR, YUD_F, YUD_PP, label_center, median, vp_error_deg, yud_truth};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let overlays = !args.iter().any(|a| a == "--no-overlays");
    let out = PathBuf::from(
        args.iter()
            .find(|a| !a.starts_with("--"))
            .cloned()
            .unwrap_or_else(|| "target/road_eval".into()),
    );
    std::fs::create_dir_all(&out).expect("create output folder");
    let mut csv = String::from(
        "dataset,split,image,method,vp_x,vp_y,center_x,error,ok,left_x,right_x,truth_x,width\n",
    );
    let mut summary = String::new();
    let only = std::env::var("ROAD_ONLY").unwrap_or_default();
    if only.is_empty() || only == "yud" {
        yud(&out, overlays, &mut csv, &mut summary);
    }
    for (sub, suffix, split) in [
        ("camvid", "_road.png", "tune"),
        ("camvid_holdout", "_road.png", "held-out"),
        ("kitti", "_lane.png", "all"),
    ] {
        if !(only.is_empty() || sub.starts_with(only.as_str())) {
            continue;
        }
        labelled(&out, overlays, sub, suffix, split, &mut csv, &mut summary);
    }
    std::fs::write(out.join("per_image.csv"), csv).expect("write csv");
    print!("{summary}");
    std::fs::write(out.join("summary.txt"), summary).expect("write summary");
}

fn yud_camera() -> Camera {
    Camera::new(320, 240, YUD_F, Point2::new(YUD_PP.0, YUD_PP.1), 1.5).expect("camera")
}

fn yud(out: &Path, overlays: bool, csv: &mut String, summary: &mut String) {
    let data = yud_truth();
    let methods: Vec<RoadMethod> = if env("ROAD_GABOR_ONLY").is_some() {
        vec![RoadMethod::Gabor]
    } else {
        vec![RoadMethod::Hough, RoadMethod::Gabor, RoadMethod::Fused]
    };
    // [method][split] -> angle errors (NaN = no VP)
    let mut errs = vec![[Vec::new(), Vec::new()]; methods.len()];
    for (k, (id, gts)) in data.iter().enumerate() {
        let split = k % 2;
        let img = image::open(format!("{DIR}/yud/{id}.jpg"))
            .expect("image")
            .to_rgb8();
        for (mi, &m) in methods.iter().enumerate() {
            let cam = yud_camera();
            let e = RoadEstimator::with_params(tuned(m, &cam), cam)
                .and_then(|mut est| est.step(&img))
                .expect("estimate");
            let err = if e.vp.is_some() {
                vp_error_deg(e.vp, gts)
            } else {
                f32::NAN
            };
            errs[mi][split].push(err);
            let _ = writeln!(
                csv,
                "yud,{},{id},{},{},{},,{err:.3},{},,,,",
                ["tune", "held-out"][split],
                m.name(),
                e.vp.map_or(String::new(), |v| format!("{:.2}", v.x)),
                e.vp.map_or(String::new(), |v| format!("{:.2}", v.y)),
                err <= 5.0
            );
            if overlays {
                let gt_px: Vec<Point2<f32>> = gts
                    .iter()
                    .filter(|g| g.z.abs() > 1e-3)
                    .map(|g| {
                        Point2::new(YUD_F * g.x / g.z + YUD_PP.0, YUD_F * g.y / g.z + YUD_PP.1)
                    })
                    .collect();
                draw(
                    &img,
                    &e,
                    None,
                    &gt_px,
                    None,
                    &out.join(format!("yud_{id}_{}.png", m.name())),
                    m == RoadMethod::Hough,
                );
            }
        }
    }
    for (mi, m) in methods.iter().enumerate() {
        for (split, name) in ["tune", "held-out"].iter().enumerate() {
            let v = &errs[mi][split];
            let ok = v.iter().filter(|e| **e <= 5.0).count();
            let med = median(
                &v.iter()
                    .map(|e| if e.is_nan() { 90.0 } else { *e })
                    .collect::<Vec<_>>(),
            );
            let _ = writeln!(
                summary,
                "YUD {name:8} {:6}: within 5° {ok}/{} ({:.0} %), median {med:.1}°, no VP {}",
                m.name(),
                v.len(),
                100.0 * ok as f32 / v.len() as f32,
                v.iter().filter(|e| e.is_nan()).count()
            );
        }
    }
}

fn labelled(
    out: &Path,
    overlays: bool,
    sub: &str,
    suffix: &str,
    split: &str,
    csv: &mut String,
    summary: &mut String,
) {
    let mut names: Vec<PathBuf> = std::fs::read_dir(format!("{DIR}/{sub}"))
        .expect("folder")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "jpg"))
        .collect();
    names.sort();
    let mut errs: Vec<Vec<f32>> = vec![Vec::new(); 5];
    for p in &names {
        let stem = p.file_stem().expect("stem").to_string_lossy().to_string();
        let img = image::open(p).expect("image").to_rgb8();
        let mask = image::open(format!("{DIR}/{sub}/{stem}{suffix}"))
            .expect("mask")
            .to_luma8();
        let (w, h) = img.dimensions();
        let cam = Camera::beobot(w, h);
        let row = beobot_vision::road::center_row(h);
        let Some((truth, width)) = label_center(&mask, row.round() as u32) else {
            continue;
        };
        let base = (w as f32 - 1.0) * 0.5;
        errs[4].push((base - truth).abs() / width);
        for (mi, &m) in RoadMethod::ALL.iter().enumerate() {
            if !wanted(m) {
                errs[mi].push(f32::NAN);
                continue;
            }
            let mut est = RoadEstimator::with_params(tuned(m, &cam), cam).expect("estimator");
            let e = est.step(&img).expect("estimate");
            let err = e.center_x.map_or(f32::NAN, |c| (c - truth).abs() / width);
            errs[mi].push(err);
            // Each boundary's crossing of the center row, extrapolated along it.
            let cross = |s: Option<[Point2<f32>; 2]>| {
                s.and_then(|s| {
                    let d = s[1] - s[0];
                    (d.y.abs() > 1e-6).then(|| s[0].x + (row - s[0].y) * d.x / d.y)
                })
                .map_or(String::new(), |x| format!("{x:.1}"))
            };
            let _ = writeln!(
                csv,
                "{sub},{split},{stem},{},{},{},{},{err:.4},,{},{},{truth:.1},{width:.1}",
                m.name(),
                e.vp.map_or(String::new(), |v| format!("{:.2}", v.x)),
                e.vp.map_or(String::new(), |v| format!("{:.2}", v.y)),
                e.center_x.map_or(String::new(), |c| format!("{c:.2}")),
                cross(e.left),
                cross(e.right),
            );
            if overlays {
                draw(
                    &img,
                    &e,
                    est.region()
                        .map(|r| (r.work_width, r.work_height, &r.mask[..])),
                    &[],
                    Some((truth, row)),
                    &out.join(format!("{sub}_{stem}_{}.png", m.name())),
                    m == RoadMethod::Hough,
                );
            }
        }
    }
    for (mi, name) in ["hough", "gabor", "region", "fused", "center"]
        .iter()
        .enumerate()
    {
        let v = &errs[mi];
        let found: Vec<f32> = v.iter().copied().filter(|e| !e.is_nan()).collect();
        // A missing center counts as a full road width off for the median.
        let with_missing: Vec<f32> = v
            .iter()
            .map(|e| if e.is_nan() { 1.0 } else { *e })
            .collect();
        let _ = writeln!(
            summary,
            "{sub:14} {split:8} {name:6}: center error median {:.1} % of road width (found only {:.1} %), {} of {} without a center",
            100.0 * median(&with_missing),
            100.0 * median(&found),
            v.len() - found.len(),
            v.len()
        );
    }
}

/// `ROAD_METHODS` (comma-separated method names) limits the labelled sets to those
/// methods; the others score as missing.
fn wanted(m: RoadMethod) -> bool {
    std::env::var("ROAD_METHODS").map_or(true, |v| v.split(',').any(|n| n == m.name()))
}

fn env(name: &str) -> Option<f32> {
    std::env::var(name).ok().and_then(|v| v.parse().ok())
}

/// `field` from the environment variable `name` when it is set.
fn set(name: &str, field: &mut f32) {
    if let Some(k) = env(name) {
        *field = k;
    }
}

/// Defaults, with overrides from the environment for tuning sweeps: region ROAD_K,
/// ROAD_KF (k factor), ROAD_MIN_SIZE, ROAD_SIGMA, ROAD_MERGE, ROAD_STRETCH, ROAD_MEANX (row
/// middle), ROAD_FT/ROAD_FB (fit rows), ROAD_SHARE (segmented share), ROAD_RW/ROAD_RH (work
/// size); fusion ROAD_BSD/ROAD_RSD (center sd), ROAD_GATE; Gabor ROAD_GAMMA, ROAD_CONF,
/// ROAD_KONG, ROAD_HALVE, ROAD_STEP; Gabor boundaries ROAD_SEED (road-color fan), ROAD_RCW
/// (its weight), ROAD_FAN, ROAD_FIRST (first-edge share), ROAD_RSTEP (ray spacing),
/// ROAD_MINA/ROAD_MAXA (ray angle range); Hough ROAD_ABOVE, ROAD_VPSTEP (VP candidate
/// spacing, degrees), ROAD_THETA (Hough angle step, degrees), ROAD_MIN_EDGELS, ROAD_MIN_FIT.
fn tuned(m: RoadMethod, cam: &Camera) -> RoadParams {
    let mut p = RoadParams::defaults(m, cam);
    let boundary = match &mut p {
        RoadParams::Gabor(_, b) => Some(b),
        RoadParams::Fused(f) => Some(&mut f.boundary),
        _ => None,
    };
    if let Some(b) = boundary {
        set("ROAD_RSTEP", &mut b.step_deg);
        set("ROAD_MINA", &mut b.min_angle_deg);
        set("ROAD_MAXA", &mut b.max_angle_deg);
        set("ROAD_FIRST", &mut b.first_edge_share);
        set("ROAD_SEED", &mut b.seed_fan_deg);
        set("ROAD_RCW", &mut b.road_color_weight);
        set("ROAD_FAN", &mut b.fan_deg);
    }
    let gabor = match &mut p {
        RoadParams::Gabor(g, _) => Some(g),
        RoadParams::Fused(f) => Some(&mut f.gabor),
        _ => None,
    };
    if let Some(g) = gabor {
        set("ROAD_GAMMA", &mut g.max_gamma_deg);
        set("ROAD_CONF", &mut g.min_confidence);
        if env("ROAD_KONG").is_some_and(|k| k > 0.0) {
            g.rule = beobot_vision::road::gabor_vp::VoteRule::Kong;
        }
        if let Some(k) = env("ROAD_HALVE") {
            g.halve_axis_orientations = k > 0.0;
        }
        if let Some(k) = env("ROAD_STEP") {
            g.voter_step = k as u32;
        }
        if let Some(k) = env("ROAD_WW") {
            g.work_width = k as u32;
        }
        set("ROAD_PERIOD", &mut g.gabor.period_px);
        set("ROAD_GSIGMA", &mut g.gabor.sigma_px);
        if let Some(k) = env("ROAD_GHALF") {
            g.gabor.half_size = k as usize;
        }
        set("ROAD_ELONG", &mut g.gabor.elongation);
        if let Some(k) = env("ROAD_SCALES") {
            g.scales = k as usize;
        }
        set("ROAD_NV", &mut g.near_vertical_deg);
        if env("ROAD_PERMAP").is_some_and(|k| k > 0.0) {
            g.normalization = beobot_vision::road::gabor_vp::GaborNormalization::PerMap;
        }
        if env("ROAD_PERSCALE").is_some_and(|k| k > 0.0) {
            g.normalization = beobot_vision::road::gabor_vp::GaborNormalization::PerScale;
        }
        if env("ROAD_ARGMAX").is_some_and(|k| k > 0.0) {
            g.orientation = beobot_vision::road::gabor_vp::OrientationEstimate::Argmax;
        }
        if let beobot_vision::road::gabor_vp::GaborCandidates::Camera {
            max_azimuth_deg,
            max_pitch_deg,
            coarse_deg,
            ..
        } = &mut g.candidates
        {
            set("ROAD_AZ", max_azimuth_deg);
            set("ROAD_PITCH", max_pitch_deg);
            set("ROAD_COARSE", coarse_deg);
        }
    }
    let hough = match &mut p {
        RoadParams::Hough(h) => Some(h),
        RoadParams::Fused(f) => Some(&mut f.hough),
        _ => None,
    };
    if let Some(h) = hough {
        set("ROAD_ABOVE", &mut h.vp.above_weight);
        set("ROAD_VPSTEP", &mut h.vp.step_deg);
        if let Some(k) = env("ROAD_THETA") {
            h.hough.theta = k.to_radians();
        }
    }
    if let RoadParams::Hough(h) = &mut p {
        if let Some(k) = env("ROAD_MIN_EDGELS") {
            h.lines.min_edgels = k as usize;
        }
        set("ROAD_MIN_FIT", &mut h.lines.min_fitness);
    }
    if let RoadParams::Fused(f) = &mut p {
        if let Some(k) = env("ROAD_BSD") {
            f.fusion.boundary_x_sd = f64::from(k);
        }
        if let Some(k) = env("ROAD_GATE") {
            f.fusion.gate_sd = f64::from(k);
        }
        if let Some(k) = env("ROAD_RSD") {
            f.fusion.region_x_sd = f64::from(k);
        }
    }
    let region = match &mut p {
        RoadParams::Region(r) => Some(r),
        RoadParams::Fused(f) => Some(&mut f.region),
        _ => None,
    };
    if let Some(r) = region {
        if let Some(k) = env("ROAD_KF") {
            r.segmentation.k *= k;
        }
        set("ROAD_K", &mut r.segmentation.k);
        if let Some(k) = env("ROAD_MIN_SIZE") {
            r.segmentation.min_size = k as usize;
        }
        set("ROAD_MERGE", &mut r.merge_color);
        if let Some(k) = env("ROAD_STRETCH") {
            r.stretch_contrast = k > 0.0;
        }
        set("ROAD_SIGMA", &mut r.segmentation.sigma);
        if env("ROAD_MEANX").is_some_and(|k| k > 0.0) {
            r.row_middle = beobot_vision::road::region::RowMiddle::MeanX;
        }
        if let Some(k) = env("ROAD_FT") {
            r.fit_rows_top = k as u32;
        }
        if let Some(k) = env("ROAD_FB") {
            r.fit_rows_bottom = k as u32;
        }
        set("ROAD_SHARE", &mut r.segment_share);
        if let Some(k) = env("ROAD_RW") {
            r.work_width = k as u32;
        }
        if let Some(k) = env("ROAD_RH") {
            r.work_height = k as u32;
        }
    }
    p
}

fn draw(
    img: &RgbImage,
    e: &RoadEstimate,
    region: Option<(u32, u32, &[bool])>,
    gt_vps: &[Point2<f32>],
    truth: Option<(f32, f32)>,
    dest: &Path,
    edges: bool,
) {
    let (w, h) = img.dimensions();
    // A 100-px margin on each side so VPs outside the image show.
    let m = 100u32;
    let mut canvas = RgbImage::from_pixel(w + 2 * m, h + 2 * m, Rgb([40, 40, 40]));
    image::imageops::replace(&mut canvas, img, i64::from(m), i64::from(m));
    let o = m as f32;
    if edges {
        let gray = intensity_u8(img);
        if let Ok(ed) = canny_sobel(&gray, &SobelCannyParams::default()) {
            for (x, y, p) in ed.enumerate_pixels() {
                if p[0] > 0 {
                    canvas.put_pixel(x + m, y + m, Rgb([200, 200, 200]));
                }
            }
            if let Ok(segs) = hough_segments(&ed, &HoughSegmentParams::default()) {
                let vp = HoughVpParams::for_size(w, h);
                for s in filter_segments(&segs, &vp) {
                    draw_line_segment_mut(
                        &mut canvas,
                        (s.p0.x + o, s.p0.y + o),
                        (s.p1.x + o, s.p1.y + o),
                        Rgb([60, 60, 255]),
                    );
                }
            }
        }
    }
    if let Some((rw, rh, mask)) = region {
        for y in 0..h {
            for x in 0..w {
                let (wx, wy) = (x * rw / w, y * rh / h);
                if mask[(wy * rw + wx) as usize] {
                    let p = canvas.get_pixel_mut(x + m, y + m);
                    p.0 = [p.0[0] / 2, p.0[1] / 2 + 100, p.0[2] / 2];
                }
            }
        }
    }
    for s in [e.left, e.right].into_iter().flatten() {
        draw_line_segment_mut(
            &mut canvas,
            (s[0].x + o, s[0].y + o),
            (s[1].x + o, s[1].y + o),
            Rgb([255, 0, 0]),
        );
    }
    let clampi = |v: f32, hi: u32| (v + o).clamp(0.0, hi as f32 - 1.0).round() as i32;
    for g in gt_vps {
        draw_cross_mut(
            &mut canvas,
            Rgb([0, 255, 0]),
            clampi(g.x, w + 2 * m),
            clampi(g.y, h + 2 * m),
        );
    }
    if let Some(v) = e.vp {
        let (x, y) = (clampi(v.x, w + 2 * m), clampi(v.y, h + 2 * m));
        for d in -1..=1 {
            draw_cross_mut(&mut canvas, Rgb([0, 255, 255]), x + d, y);
        }
    }
    if let Some((t, row)) = truth {
        draw_line_segment_mut(
            &mut canvas,
            (t + o, row + o - 12.0),
            (t + o, row + o + 12.0),
            Rgb([255, 0, 255]),
        );
    }
    if let Some(c) = e.center_x {
        draw_line_segment_mut(
            &mut canvas,
            (c + o, e.center_y + o - 8.0),
            (c + o, e.center_y + o + 8.0),
            Rgb([255, 255, 0]),
        );
    }
    canvas.save(dest).expect("write overlay");
}
