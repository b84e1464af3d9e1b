use super::*;
use proptest::prelude::*;
use rand::SeedableRng;
use rand::rngs::StdRng;

fn h_true() -> Matrix3<f64> {
    // The Oxford graf H1to2p, a real perspective map with a strong projective part.
    Matrix3::new(
        0.879_769_64,
        0.312_454_38,
        -39.430_589,
        -0.183_894_18,
        0.938_471_98,
        153.157_84,
        1.964_142_5e-4,
        -1.601_527_5e-5,
        1.0,
    )
}

fn corner_error(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    let corners = [(0.0, 0.0), (800.0, 0.0), (0.0, 640.0), (800.0, 640.0)];
    corners
        .iter()
        .map(|&(x, y)| {
            let p = Point2::new(x as f32, y as f32);
            let (u, v) = (apply(a, p).unwrap(), apply(b, p).unwrap());
            (u - v).norm()
        })
        .sum::<f64>()
        / 4.0
}

#[test]
fn homography_is_recovered_with_half_outliers() {
    let mut rng = StdRng::seed_from_u64(7);
    let h = h_true();
    let mut src = Vec::new();
    let mut dst = Vec::new();
    for i in 0..200 {
        let p = Point2::new(
            rng.random_range(0.0..800.0f32),
            rng.random_range(0.0..640.0f32),
        );
        src.push(p);
        if i % 2 == 0 {
            let q = apply(&h, p).unwrap();
            // Half a pixel of detector noise.
            dst.push(Point2::new(
                q.x as f32 + rng.random_range(-0.5..0.5f32),
                q.y as f32 + rng.random_range(-0.5..0.5f32),
            ));
        } else {
            dst.push(Point2::new(
                rng.random_range(0.0..800.0f32),
                rng.random_range(0.0..640.0f32),
            ));
        }
    }
    let fit = ransac_homography(&src, &dst, &RansacParams::default(), &mut rng)
        .unwrap()
        .unwrap();
    let truth: Vec<usize> = (0..200).step_by(2).collect();
    let hits = fit.inliers.iter().filter(|i| *i % 2 == 0).count();
    assert_eq!(hits, 100, "all true matches are inliers");
    // A random outlier falls within 3 px of its prediction with probability ~3e-5 each.
    assert!(
        fit.inliers.len() <= 101,
        "{:?} vs {:?}",
        fit.inliers.len(),
        truth.len()
    );
    let e = corner_error(&fit.matrix, &h);
    assert!(e < 1.0, "mean corner error {e} px");
}

#[test]
fn exact_homography_from_four_points() {
    let h = h_true();
    let src = [
        Point2::new(0.0, 0.0),
        Point2::new(100.0, 0.0),
        Point2::new(0.0, 100.0),
        Point2::new(120.0, 90.0),
    ];
    let dst: Vec<Point2<f32>> = src
        .iter()
        .map(|&p| {
            let q = apply(&h, p).unwrap();
            Point2::new(q.x as f32, q.y as f32)
        })
        .collect();
    let m = fit_homography(&src, &dst).unwrap();
    assert!(corner_error(&m, &h) < 0.05);
    // Collinear points have no homography.
    let line = [
        Point2::new(0.0, 0.0),
        Point2::new(1.0, 1.0),
        Point2::new(2.0, 2.0),
        Point2::new(3.0, 3.0),
    ];
    assert!(
        ransac_homography(
            &line,
            &line,
            &RansacParams::default(),
            &mut StdRng::seed_from_u64(0)
        )
        .unwrap()
        .is_none()
    );
}

#[test]
fn affine_with_outliers_and_acceptance_rule() {
    let mut rng = StdRng::seed_from_u64(3);
    // Rotation by 30 degrees, scale 1.2, shift (40, -7).
    let (c, s) = (
        1.2 * 30f64.to_radians().cos(),
        1.2 * 30f64.to_radians().sin(),
    );
    let m = Matrix3::new(c, -s, 40.0, s, c, -7.0, 0.0, 0.0, 1.0);
    let mut src = Vec::new();
    let mut dst = Vec::new();
    for i in 0..40 {
        let p = Point2::new(
            rng.random_range(0.0..100.0f32),
            rng.random_range(0.0..100.0f32),
        );
        src.push(p);
        let q = apply(&m, p).unwrap();
        dst.push(if i < 20 {
            Point2::new(q.x as f32, q.y as f32)
        } else {
            Point2::new(
                rng.random_range(0.0..200.0f32),
                rng.random_range(0.0..200.0f32),
            )
        });
    }
    let fit = ransac_affine(&src, &dst, &RansacParams::default(), &mut rng)
        .unwrap()
        .unwrap();
    assert_eq!(fit.inliers, (0..20).collect::<Vec<_>>());
    assert!((fit.matrix - m).abs().max() < 1e-4);
    assert!(is_proper_affine(&fit, &src, &AcceptanceParams::default()));
    // Mirror images are not a proper configuration.
    let mirror = TransformFit {
        matrix: Matrix3::new(-1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        inliers: (0..20).collect(),
    };
    assert!(!is_proper_affine(
        &mirror,
        &src,
        &AcceptanceParams::default()
    ));
    // Two inliers are too few, and collinear inliers do not count.
    let few = TransformFit {
        matrix: Matrix3::identity(),
        inliers: vec![0, 1],
    };
    assert!(!is_proper_affine(&few, &src, &AcceptanceParams::default()));
    let line: Vec<Point2<f32>> = (0..5)
        .map(|i| Point2::new(i as f32 * 10.0, i as f32 * 5.0))
        .collect();
    let on_line = TransformFit {
        matrix: Matrix3::identity(),
        inliers: (0..5).collect(),
    };
    assert!(!is_proper_affine(
        &on_line,
        &line,
        &AcceptanceParams::default()
    ));
    // A 10x zoom is outside the scale bound.
    let zoom = TransformFit {
        matrix: Matrix3::new(10.0, 0.0, 0.0, 0.0, 10.0, 0.0, 0.0, 0.0, 1.0),
        inliers: (0..20).collect(),
    };
    assert!(!is_proper_affine(&zoom, &src, &AcceptanceParams::default()));
}

#[test]
fn bad_inputs_are_typed_errors() {
    let mut rng = StdRng::seed_from_u64(0);
    let p = [Point2::new(0.0f32, 0.0); 4];
    assert!(matches!(
        ransac_affine(&p, &p[..3], &RansacParams::default(), &mut rng),
        Err(VisionError::SizeMismatch { .. })
    ));
    let nan = [Point2::new(f32::NAN, 0.0); 4];
    assert_eq!(
        ransac_affine(&nan, &nan, &RansacParams::default(), &mut rng),
        Err(VisionError::NonFinite)
    );
    let bad = RansacParams {
        threshold_px: 0.0,
        ..RansacParams::default()
    };
    assert!(matches!(
        ransac_affine(&p, &p, &bad, &mut rng),
        Err(VisionError::InvalidParameter { .. })
    ));
    assert_eq!(
        ransac_affine(&p[..2], &p[..2], &RansacParams::default(), &mut rng),
        Ok(None)
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn ransac_never_panics(pts in proptest::collection::vec((-1e4f32..1e4, -1e4f32..1e4, -1e4f32..1e4, -1e4f32..1e4), 0..30), seed in any::<u64>()) {
        let src: Vec<Point2<f32>> = pts.iter().map(|p| Point2::new(p.0, p.1)).collect();
        let dst: Vec<Point2<f32>> = pts.iter().map(|p| Point2::new(p.2, p.3)).collect();
        let mut rng = StdRng::seed_from_u64(seed);
        let params = RansacParams { max_iterations: 100, ..RansacParams::default() };
        for fit in [ransac_affine(&src, &dst, &params, &mut rng).unwrap(), ransac_homography(&src, &dst, &params, &mut rng).unwrap()].into_iter().flatten() {
            prop_assert!(fit.inliers.windows(2).all(|w| w[0] < w[1]));
            prop_assert!(fit.inliers.iter().all(|&i| i < src.len()));
        }
    }
}
