use super::*;
use crate::sift::{SiftParams, sift};
use image::GrayImage;
use rand::SeedableRng;
use rand::rngs::StdRng;

fn graf1() -> GrayImage {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../testdata/keypoints/img1.png"
    );
    image::open(path).expect("testdata img1").to_luma8()
}

fn crop(img: &GrayImage, x: u32, y: u32, w: u32, h: u32) -> GrayImage {
    image::imageops::crop_imm(img, x, y, w, h).to_image()
}

/// A feature vector of 1050 values in [0, 1] and a copy with noise of amplitude `noise`.
fn vectors(noise: f32) -> (Vec<f32>, Vec<f32>) {
    let a: Vec<f32> = (0..1050)
        .map(|i| 0.3 + 0.4 * ((i * 37) % 101) as f32 / 100.0)
        .collect();
    let b = a
        .iter()
        .enumerate()
        .map(|(i, v)| (v + if i % 2 == 0 { noise } else { -noise }).clamp(0.0, 1.0))
        .collect();
    (a, b)
}

struct Pair {
    input: LandmarkRegion,
    db: LandmarkRegion,
}

/// The same patch of graf img1 seen in two frames 15 px right and 5 px down of each other:
/// the database frame starts at (115, 105), the input frame at (100, 100).
fn pair(noise: f32) -> Pair {
    let g = graf1();
    let (fa, fb) = (crop(&g, 100, 100, 320, 240), crop(&g, 115, 105, 320, 240));
    let p = SiftParams::default();
    let (sa, sb) = (sift(&fa, &p).unwrap(), sift(&fb, &p).unwrap());
    let (va, vb) = vectors(noise);
    let boxa = [60.0, 40.0, 260.0, 200.0];
    let boxb = [45.0, 35.0, 245.0, 195.0];
    Pair {
        input: LandmarkRegion::from_image_features(boxa, Point2::new(160.0, 120.0), &sa, va),
        db: LandmarkRegion::from_image_features(boxb, Point2::new(145.0, 115.0), &sb, vb),
    }
}

#[test]
fn a_shifted_region_matches_with_its_offset() {
    let p = pair(0.05);
    assert!(
        p.input
            .features
            .keypoints
            .iter()
            .all(|k| box_contains(&p.input.bbox, k.x, k.y))
    );
    let diag = (320f32 * 320.0 + 240.0 * 240.0).sqrt();
    let mut rng = StdRng::seed_from_u64(1);
    let m = match_regions(
        &p.input,
        &p.db,
        diag,
        &LandmarkMatchParams::default(),
        &mut rng,
    )
    .unwrap()
    .expect("the same patch must match");
    assert!(m.inliers.len() >= 20, "{}", m.inliers.len());
    // Shifted crop: a scene point at input x sits at x - 15 in the database frame.
    assert!(
        (m.offset.x + 15.0).abs() < 0.3 && (m.offset.y + 5.0).abs() < 0.3,
        "{:?}",
        m.offset
    );
    assert!((m.sf_sim - 0.95).abs() < 1e-5, "{}", m.sf_sim);
    assert!(m.sf_prox > 0.999);
    assert_eq!(m.inliers.len(), m.inlier_points.len());
}

#[test]
fn each_test_of_figure_5_3_can_reject() {
    let diag = 400.0;
    let params = LandmarkMatchParams::default();
    let mut rng = StdRng::seed_from_u64(2);
    // sfSim: RMS difference 0.3 -> similarity 0.7 < 0.75.
    let p = pair(0.3);
    assert!(
        match_regions(&p.input, &p.db, diag, &params, &mut rng)
            .unwrap()
            .is_none()
    );
    // sfProx: the database's salient point 30 px off (7.5 % of the diagonal).
    let mut p = pair(0.0);
    p.db.salient_point.x += 30.0;
    assert!(
        match_regions(&p.input, &p.db, diag, &params, &mut rng)
            .unwrap()
            .is_none()
    );
    // Keypoints: a region of a different part of the image has no consistent matches.
    let g = graf1();
    let other = sift(&crop(&g, 450, 350, 320, 240), &SiftParams::default()).unwrap();
    let p = pair(0.0);
    let far = LandmarkRegion::from_image_features(
        p.db.bbox,
        p.db.salient_point,
        &other,
        p.db.feature_vector.clone(),
    );
    assert!(
        match_regions(&p.input, &far, diag, &params, &mut rng)
            .unwrap()
            .is_none()
    );
    // Bad inputs.
    assert!(match_regions(&p.input, &p.db, 0.0, &params, &mut rng).is_err());
    assert!(sf_sim(&[0.1], &[0.1, 0.2]).is_err());
    assert!(sf_sim(&[f32::NAN], &[0.1]).is_err());
}
