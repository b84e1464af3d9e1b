//! Real-data check of SIFT + matching + RANSAC on the Oxford "graf" viewpoint sequence
//! (testdata/keypoints, img1 -> img2..img4 with ground-truth homographies).
//!
//! The figures (and OpenCV 4's on the same images, from benches/sift_opencv.py) are in the
//! regression guards below; a drop in any of them is a regression.

use beobot_vision::matching::{LOWE_RATIO, brute_force_knn2_parallel, ratio_test};
use beobot_vision::ransac::{RansacParams, apply, ransac_homography};
use beobot_vision::sift::{SiftFeatures, SiftParams, sift_parallel};
use nalgebra::{Matrix3, Point2};
use rand::SeedableRng;

const DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../testdata/keypoints/");
const TOL_PX: f64 = 2.5;

fn load(i: usize) -> image::GrayImage {
    image::open(format!("{DIR}img{i}.png"))
        .expect("testdata image")
        .to_luma8()
}

fn homography(i: usize) -> Matrix3<f64> {
    let text = std::fs::read_to_string(format!("{DIR}H1to{i}p")).expect("testdata H");
    let v: Vec<f64> = text
        .split_whitespace()
        .map(|t| t.parse().expect("number"))
        .collect();
    Matrix3::from_row_slice(&v)
}

struct Figures {
    keypoints: usize,
    repeatability: f64,
    matching_score: f64,
    inliers: usize,
    homography_error_px: f64,
}

fn evaluate(a: &SiftFeatures, b: &SiftFeatures, h: &Matrix3<f64>, w: f64, hgt: f64) -> Figures {
    let inside = |p: &Point2<f64>| p.x >= 0.0 && p.y >= 0.0 && p.x <= w - 1.0 && p.y <= hgt - 1.0;
    // Keypoints of img1 whose projection lies in imgN (img1 and imgN are the same size).
    let common: Vec<(usize, Point2<f64>)> = a
        .keypoints
        .iter()
        .enumerate()
        .filter_map(|(i, k)| {
            apply(h, Point2::new(k.x, k.y))
                .filter(inside)
                .map(|p| (i, p))
        })
        .collect();
    let repeated = common
        .iter()
        .filter(|(_, p)| {
            b.keypoints
                .iter()
                .any(|q| (f64::from(q.x) - p.x).hypot(f64::from(q.y) - p.y) <= TOL_PX)
        })
        .count();
    let nn = brute_force_knn2_parallel(&a.descriptors, &b.descriptors);
    let matches = ratio_test(&nn, LOWE_RATIO).unwrap();
    let correct = matches
        .iter()
        .filter(|m| {
            let k = &a.keypoints[m.query];
            let q = &b.keypoints[m.database];
            apply(h, Point2::new(k.x, k.y))
                .is_some_and(|p| (f64::from(q.x) - p.x).hypot(f64::from(q.y) - p.y) <= TOL_PX)
        })
        .count();
    let src: Vec<Point2<f32>> = matches
        .iter()
        .map(|m| Point2::new(a.keypoints[m.query].x, a.keypoints[m.query].y))
        .collect();
    let dst: Vec<Point2<f32>> = matches
        .iter()
        .map(|m| Point2::new(b.keypoints[m.database].x, b.keypoints[m.database].y))
        .collect();
    let mut rng = rand::rngs::StdRng::seed_from_u64(0);
    let fit = ransac_homography(&src, &dst, &RansacParams::default(), &mut rng)
        .unwrap()
        .expect("a homography");
    let corners = [
        (0.0, 0.0),
        (w - 1.0, 0.0),
        (0.0, hgt - 1.0),
        (w - 1.0, hgt - 1.0),
    ];
    let err = corners
        .iter()
        .map(|&(x, y)| {
            let p = Point2::new(x as f32, y as f32);
            (apply(&fit.matrix, p).unwrap() - apply(h, p).unwrap()).norm()
        })
        .sum::<f64>()
        / 4.0;
    Figures {
        keypoints: a.keypoints.len(),
        repeatability: repeated as f64 / common.len() as f64,
        matching_score: correct as f64 / common.len() as f64,
        inliers: fit.inliers.len(),
        homography_error_px: err,
    }
}

#[test]
fn graf_repeatability_matching_score_and_homography_error() {
    let p = SiftParams::default();
    let img1 = load(1);
    let (w, h) = (f64::from(img1.width()), f64::from(img1.height()));
    let f1 = sift_parallel(&img1, &p).unwrap();
    // Guards a little below our measured figures. Measured (ours | OpenCV 5.1 SIFT defaults,
    // benches/sift_opencv.py): repeatability, matching score, inliers, H corner error px
    // 1-2: 0.528 0.376 1052 1.02 | 0.530 0.384 1036 1.05
    // 1-3: 0.425 0.135  378 1.07 | 0.420 0.144  447 4.34
    // 1-4: 0.348 0.031   81 1.60 | 0.345 0.030   77 2.07
    // (before the symmetric-kernel blur of issue 5's speed work: 1-2 0.528 0.376 1054 1.06,
    // 1-3 0.425 0.136 382 0.89, 1-4 0.349 0.031 83 1.94; img1 2779 -> 2777 keypoints)
    // (pair, min repeatability, min matching score, max homography error px, min inliers)
    let guards = [
        (2, 0.50, 0.35, 2.0, 900),
        (3, 0.40, 0.12, 6.0, 350),
        (4, 0.32, 0.025, 4.0, 60),
    ];
    for (i, min_rep, min_ms, max_err, min_inl) in guards {
        let fi = sift_parallel(&load(i), &p).unwrap();
        let f = evaluate(&f1, &fi, &homography(i), w, h);
        println!(
            "graf 1-{i}: keypoints {} / {}, repeatability {:.3}, matching score {:.3}, inliers {}, H error {:.2} px",
            f.keypoints,
            fi.keypoints.len(),
            f.repeatability,
            f.matching_score,
            f.inliers,
            f.homography_error_px
        );
        assert!(
            f.repeatability >= min_rep,
            "1-{i} repeatability {}",
            f.repeatability
        );
        assert!(
            f.matching_score >= min_ms,
            "1-{i} matching score {}",
            f.matching_score
        );
        assert!(
            f.homography_error_px <= max_err,
            "1-{i} H error {}",
            f.homography_error_px
        );
        assert!(f.inliers >= min_inl, "1-{i} inliers {}", f.inliers);
    }
}
