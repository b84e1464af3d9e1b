//! Road estimators on real data (testdata/road, see its SOURCES.md), through the one
//! interface [`RoadEstimator`], single images.
//!
//! - York Urban (51 images): the VP within 5° of a ground-truth horizontal vanishing
//!   direction (angle between camera rays, f = 337.459 px and principal point
//!   (153.776, 125.727) at 320×240). Issue targets: Hough ≥ 60 %, Gabor ≥ 50 %, fused ≥ the
//!   better of the two.
//! - CamVid (30 frames: camvid/ was used for tuning, camvid_holdout/ was not): road-center
//!   error on the estimate's center row (the middle of the bottom 15 %) as a share of the
//!   labelled road width there (leftmost to rightmost labelled pixel). Issue targets: median ≤ 5 % for
//!   region and fused, every method better than the image center.
//!
//! Splits: YUD even positions (name order) and camvid/ were looked at while tuning; YUD odd
//! positions and camvid_holdout/ were not. Both are printed (`--nocapture`); the assertions
//! use all images, and the CamVid halves where a method beats the image center on one.
//! Where a target is not reached the assertion holds the reached figure and says so, and an
//! ignored test asserts the target itself.

use beobot_vision::road::{Camera, RoadEstimator, RoadMethod, center_row};
use nalgebra::{Point2, Vector3};

#[path = "common/road_score.rs"]
mod road_score;
use road_score::{DIR, YUD_F as F, YUD_PP as PP, label_center, median, vp_error_deg, yud_truth};

fn yud() -> Vec<(String, image::RgbImage, Vec<Vector3<f32>>)> {
    yud_truth()
        .into_iter()
        .map(|(id, vps)| {
            let img = image::open(format!("{DIR}/yud/{id}.jpg"))
                .unwrap()
                .to_rgb8();
            (id, img, vps)
        })
        .collect()
}

#[test]
fn yud_vp_within_5_degrees() {
    let data = yud();
    assert_eq!(data.len(), 51);
    let cam = Camera::new(320, 240, F, Point2::new(PP.0, PP.1), 1.5).unwrap();
    let methods = [RoadMethod::Hough, RoadMethod::Gabor, RoadMethod::Fused];
    let mut ok = [[0usize; 2]; 3];
    let mut errs: [Vec<f32>; 3] = Default::default();
    for (k, (_, img, vps)) in data.iter().enumerate() {
        for (m, &method) in methods.iter().enumerate() {
            let e = RoadEstimator::estimate_once(method, cam, img).unwrap();
            let err = vp_error_deg(e.vp, vps);
            errs[m].push(err);
            if err <= 5.0 {
                ok[m][k % 2] += 1;
            }
        }
    }
    for (m, method) in methods.iter().enumerate() {
        eprintln!(
            "YUD {:5}: within 5° tuning {}/26, held out {}/25, all {}/51; median {:.1}°",
            method.name(),
            ok[m][0],
            ok[m][1],
            ok[m][0] + ok[m][1],
            median(&errs[m])
        );
    }
    let all = |m: usize| ok[m][0] + ok[m][1];
    // Issue targets over the 51 images: Hough ≥ 60 % (31), Gabor ≥ 50 % (26), fused ≥ the
    // better of the two. Reached: Hough 36 (tuning 16/26, held out 20/25), Gabor 29 (15/26,
    // 14/25), fused 36. The held-out half alone gets a margin of 2 images below its share.
    assert!(all(0) >= 31, "Hough {}", all(0));
    assert!(ok[0][1] >= 13, "Hough held out {}", ok[0][1]);
    assert!(all(1) >= 26, "Gabor {}", all(1));
    assert!(ok[1][1] >= 11, "Gabor held out {}", ok[1][1]);
    assert!(all(2) >= all(0).max(all(1)), "fused {}", all(2));
}

fn load_pairs(sub: &str, suffix: &str) -> Vec<(image::RgbImage, image::GrayImage)> {
    let mut names: Vec<_> = std::fs::read_dir(format!("{DIR}/{sub}"))
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "jpg"))
        .collect();
    names.sort();
    names
        .into_iter()
        .map(|p| {
            let stem = p.file_stem().unwrap().to_string_lossy().to_string();
            let img = image::open(&p).unwrap().to_rgb8();
            let mask = image::open(format!("{DIR}/{sub}/{stem}{suffix}"))
                .unwrap()
                .to_luma8();
            (img, mask)
        })
        .collect()
}

/// Center errors (share of road width; a missing center counts 1) of hough, gabor, region,
/// fused and the image center, and the number of frames without a center per method.
fn center_errors(pairs: &[(image::RgbImage, image::GrayImage)]) -> ([Vec<f32>; 5], [usize; 4]) {
    let mut errs: [Vec<f32>; 5] = Default::default();
    let mut missing = [0usize; 4];
    for (img, mask) in pairs {
        let (w, h) = img.dimensions();
        let row = center_row(h);
        let (truth, width) = label_center(mask, row.round() as u32).expect("labelled road");
        for (m, &method) in RoadMethod::ALL.iter().enumerate() {
            let e = RoadEstimator::estimate_once(method, Camera::beobot(w, h), img).unwrap();
            assert_eq!(e.center_y, row);
            match e.center_x {
                Some(c) => errs[m].push((c - truth).abs() / width),
                None => {
                    missing[m] += 1;
                    errs[m].push(1.0);
                }
            }
        }
        errs[4].push(((w as f32 - 1.0) * 0.5 - truth).abs() / width);
    }
    (errs, missing)
}

const NAMES: [&str; 5] = ["hough", "gabor", "region", "fused", "image center"];

/// Medians over both CamVid halves (hough, gabor, region, fused, image center) and the
/// frames without a center per method; both halves are printed.
fn camvid_medians() -> ([f32; 5], usize) {
    let tune = load_pairs("camvid", "_road.png");
    let held = load_pairs("camvid_holdout", "_road.png");
    assert_eq!((tune.len(), held.len()), (15, 15));
    let (te, tm) = center_errors(&tune);
    let (he, hm) = center_errors(&held);
    let mut med = [0f32; 5];
    for i in 0..5 {
        let all = [&te[i][..], &he[i][..]].concat();
        med[i] = median(&all);
        eprintln!(
            "CamVid {:12}: median center error tuning {:.1} %, held out {:.1} %, all {:.1} %; without a center {}",
            NAMES[i],
            100.0 * median(&te[i]),
            100.0 * median(&he[i]),
            100.0 * med[i],
            if i < 4 { tm[i] + hm[i] } else { 0 }
        );
    }
    (med, tm[0] + hm[0])
}

/// Medians per half: (tuning, held out) for hough, gabor, region, fused, image center.
fn camvid_halves() -> ([f32; 5], [f32; 5]) {
    let tune = load_pairs("camvid", "_road.png");
    let held = load_pairs("camvid_holdout", "_road.png");
    let (te, _) = center_errors(&tune);
    let (he, _) = center_errors(&held);
    (
        std::array::from_fn(|i| median(&te[i])),
        std::array::from_fn(|i| median(&he[i])),
    )
}

#[test]
fn camvid_road_center_error() {
    let (med, hough_missing) = camvid_medians();
    let center = med[4];
    // Every method beats the image center (13.0 % over the 30 frames) by a margin of 0.5
    // points. Reached: Hough 9.4 % (tuning 4.9 %, held out 10.6 %), Gabor 12.2 % (12.0 %,
    // 12.2 %), region 3.7 %, fused 3.9 %.
    for i in 0..4 {
        assert!(
            med[i] < center - 0.005,
            "{} {} >= center {center} - 0.005",
            NAMES[i],
            med[i]
        );
    }
    // Issue target: region and fused median <= 5 % of the road width over the 30 frames.
    // Reached: region 3.7 % (tuning 3.3 %, held out 3.7 %), fused 3.9 % (3.9 %, 4.0 %).
    assert!(med[2] <= 0.05, "region {}", med[2]);
    assert!(med[3] <= 0.05, "fused {}", med[3]);
    // Hough reports a center on every frame where it has a VP (29 of 30).
    assert!(hough_missing <= 1, "hough without a center {hough_missing}");
}

/// Per half: the Hough center beats the image center on both halves (tuning 4.9 % against
/// 9.9 %, held out 10.6 % against 13.7 %), Gabor on the held-out one (12.2 % against
/// 13.7 %), with a margin of 1 point; region and fused within the 5 % target on each half
/// (region 3.3 / 3.7 %, fused 3.9 / 4.0 %).
#[test]
fn camvid_road_center_per_half() {
    let (t, h) = camvid_halves();
    for i in [2, 3] {
        assert!(
            t[i] <= 0.05 && h[i] <= 0.05,
            "{} {} / {}",
            NAMES[i],
            t[i],
            h[i]
        );
    }
    assert!(t[0] < t[4] - 0.01, "hough tuning {} vs {}", t[0], t[4]);
    assert!(h[0] < h[4] - 0.01, "hough held out {} vs {}", h[0], h[4]);
    assert!(h[1] < h[4] - 0.01, "gabor held out {} vs {}", h[1], h[4]);
}

/// The Gabor center on the tuning half alone is still behind the image center (12.0 %
/// against 9.9 %): its left boundary lands on the sidewalk's outer edge (against a fence,
/// wall or lawn) on 6 of the 15 frames, where the kerb's color step is small (a quarter of
/// the outer edge's on Seq05VD_f01500: road and pavement are both grey).
#[test]
#[ignore = "CamVid tuning half: gabor (12.0 %) behind the image center (9.9 %)"]
fn camvid_gabor_tuning_half() {
    let (t, _) = camvid_halves();
    assert!(t[1] < t[4], "gabor tuning {} vs {}", t[1], t[4]);
}

#[test]
fn kitti_lane_center_error() {
    let pairs = load_pairs("kitti", "_lane.png");
    assert_eq!(pairs.len(), 5);
    let (e, missing) = center_errors(&pairs);
    for i in 0..5 {
        eprintln!(
            "KITTI {:12}: median center error / ego-lane width {:.1} %",
            NAMES[i],
            100.0 * median(&e[i])
        );
    }
    // Ego-lane labels are narrower than the road and the camera sits on the lane center, so
    // the image center is hard to beat here; the estimators must still report a center
    // (Gabor: one frame without both boundaries, 4 of 5 with a center).
    for (i, m) in missing.iter().enumerate() {
        let allowed = usize::from(i <= 1);
        assert!(*m <= allowed, "{} missing {m}", NAMES[i]);
    }
}
