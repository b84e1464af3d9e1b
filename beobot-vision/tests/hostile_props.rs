//! Issue 18: no public entry point of beobot-vision panics, hangs or allocates without bound on
//! extreme but representable parameters (0, negative, NaN, ±inf, 1e30, `usize::MAX`,
//! `u32::MAX`) or degenerate images (0×0, 1×1, 1×N, N×1, uniform); each returns a result or
//! the crate's typed error, and float results are finite. Images stay small so the suite is
//! fast.

use beobot_vision::VisionError;
use beobot_vision::attention::{AttentionParams, saliency_at_input_size, salient_regions};
use beobot_vision::channels::{flicker, intensity, rgby_opponency};
use beobot_vision::edges::{
    HoughSegmentParams, LineSegment, SobelCannyParams, canny_sobel, hough_segments,
};
use beobot_vision::frontend::{FrontEndParams, front_end};
use beobot_vision::gabor::{GaborParams, gabor_kernel, gabor_pyramid, gabor_response};
use beobot_vision::gist::Pca;
use beobot_vision::gist_classifier::{ClassifierParams, SegmentClassifier};
use beobot_vision::imageops::downsample_rgb;
use beobot_vision::landmark::{LandmarkMatchParams, LandmarkRegion, match_regions};
use beobot_vision::matching::{KdForest, KdForestParams, brute_force_knn2, ratio_test};
use beobot_vision::normalize::{Normalization, normalize};
use beobot_vision::pyramid::{
    FloatImage, PyramidParams, blur_decimate, gaussian_pyramid, resize_bilinear, separable_filter,
};
use beobot_vision::ransac::{AcceptanceParams, RansacParams, ransac_affine, ransac_homography};
use beobot_vision::road::fusion::{FusedRoadEstimator, RoadFusionParams};
use beobot_vision::road::gabor_boundary::{
    BoundaryParams, GaborRoadTracker, find_boundaries, grvs,
};
use beobot_vision::road::gabor_vp::{
    GaborVpParams, detect_vanishing_point, orientation_field, tracking_candidates, vote_candidates,
};
use beobot_vision::road::heading::{HeadingFilter, HeadingFilterParams};
use beobot_vision::road::hough::{HoughRoadParams, HoughRoadTracker, recognize_road};
use beobot_vision::road::hough_vp::{HoughVpParams, vote_vanishing_point};
use beobot_vision::road::lines::{RoadLineParams, extract_road_lines, track_line};
use beobot_vision::road::region::{RoadRegionEstimator, RoadRegionParams};
use beobot_vision::saliency::{SaliencyParams, saliency_maps};
use beobot_vision::salient_features::{sf_prox, sf_sim};
use beobot_vision::segmentation::{SegmentationParams, segment_image};
use beobot_vision::sift::{SiftFeatures, SiftParams, sift};
use beobot_vision::steering::{SteeringParams, steering_vote};
use beobot_vision::tracker::{RegionTrack, TrackerParams};
use image::{GrayImage, Luma, Rgb, RgbImage};
use nalgebra::Point2;
use proptest::prelude::*;
use rand::SeedableRng;

/// Extreme and ordinary floats.
fn xf() -> impl Strategy<Value = f32> {
    prop_oneof![
        Just(0.0f32),
        Just(-1.0),
        Just(f32::NAN),
        Just(f32::INFINITY),
        Just(f32::NEG_INFINITY),
        Just(1e30),
        Just(-1e30),
        Just(1e-30),
        Just(f32::MAX),
        -10.0f32..10.0,
    ]
}

fn xf64() -> impl Strategy<Value = f64> {
    xf().prop_map(f64::from)
}

/// Extreme and ordinary counts.
fn xu() -> impl Strategy<Value = usize> {
    prop_oneof![
        Just(0usize),
        Just(1),
        Just(usize::MAX),
        Just(u32::MAX as usize),
        Just(1usize << 40),
        0usize..12,
    ]
}

fn xu32() -> impl Strategy<Value = u32> {
    prop_oneof![Just(0u32), Just(1), Just(u32::MAX), Just(1 << 31), 0u32..12]
}

fn xi32() -> impl Strategy<Value = i32> {
    prop_oneof![
        Just(0i32),
        Just(-1),
        Just(i32::MAX),
        Just(i32::MIN),
        -12i32..12
    ]
}

/// Small images of every degenerate shape: 0×0, 1×1, 1×N, N×1, uniform, noise.
fn small_rgb(max: u32) -> impl Strategy<Value = RgbImage> {
    (0..=max, 0..=max, any::<u32>(), any::<bool>()).prop_map(|(w, h, seed, uniform)| {
        RgbImage::from_fn(w, h, |x, y| {
            if uniform {
                Rgb([seed as u8; 3])
            } else {
                let v = (x.wrapping_mul(2_654_435_761) ^ y.wrapping_mul(40_503) ^ seed) >> 5;
                Rgb([v as u8, (v >> 8) as u8, (v >> 16) as u8])
            }
        })
    })
}

fn gray_of(img: &RgbImage) -> GrayImage {
    image::DynamicImage::ImageRgb8(img.clone()).to_luma8()
}

fn float_of(img: &RgbImage) -> FloatImage {
    let g = gray_of(img);
    FloatImage::from_fn(g.width(), g.height(), |x, y| {
        Luma([f32::from(g.get_pixel(x, y)[0])])
    })
}

fn finite_img(m: &FloatImage) -> bool {
    m.as_raw().iter().all(|v| v.is_finite())
}

/// `$strategy`'s values in `$field` of `$d`, every other field as `$d` has it.
macro_rules! edit {
    ($strategy:expr, $ty:ident { $field:ident }, $d:expr) => {
        $strategy.prop_map(move |v| $ty { $field: v, ..$d }).boxed()
    };
}

fn gabor_params() -> impl Strategy<Value = GaborParams> {
    (xf(), xf(), xf(), xu(), xu()).prop_map(|(period_px, sigma_px, elongation, half, n)| {
        GaborParams {
            period_px,
            sigma_px,
            elongation,
            half_size: half,
            orientations: n,
        }
    })
}

fn vp_params() -> impl Strategy<Value = GaborVpParams> {
    let d = GaborVpParams::default;
    let g = |f: fn(&mut GaborParams, f32)| {
        xf().prop_map(move |v| {
            let mut p = GaborVpParams::default();
            f(&mut p.gabor, v);
            p
        })
    };
    one_of(vec![
        edit!(xu32(), GaborVpParams { work_width }, d()),
        edit!(xu(), GaborVpParams { scales }, d()),
        edit!(xf(), GaborVpParams { min_confidence }, d()),
        edit!(xf(), GaborVpParams { min_response }, d()),
        edit!(xf(), GaborVpParams { radius_fraction }, d()),
        edit!(xf(), GaborVpParams { max_gamma_deg }, d()),
        edit!(xu32(), GaborVpParams { voter_step }, d()),
        (xf(), xf())
            .prop_map(move |v| GaborVpParams {
                candidate_x: v,
                ..d()
            })
            .boxed(),
        (xf(), xf())
            .prop_map(move |v| GaborVpParams {
                candidate_y: v,
                ..d()
            })
            .boxed(),
        edit!(xu32(), GaborVpParams { coarse_step }, d()),
        edit!(xu(), GaborVpParams { memory }, d()),
        g(|p, v| p.period_px = v).boxed(),
        g(|p, v| p.sigma_px = v).boxed(),
        g(|p, v| p.elongation = v).boxed(),
        xu().prop_map(move |v| {
            let mut p = d();
            p.gabor.orientations = v;
            p
        })
        .boxed(),
        xu().prop_map(move |v| {
            let mut p = d();
            p.gabor.half_size = v;
            p
        })
        .boxed(),
        gabor_params()
            .prop_map(move |gabor| GaborVpParams { gabor, ..d() })
            .boxed(),
    ])
}

/// One field of a default parameter set replaced by an extreme value: the realistic attack
/// (a params file with one bad entry) and it keeps every other stage on its normal path.
fn one_of<T: std::fmt::Debug>(edits: Vec<BoxedStrategy<T>>) -> impl Strategy<Value = T> {
    proptest::strategy::Union::new(edits)
}

fn boundary_params() -> impl Strategy<Value = BoundaryParams> {
    let d = BoundaryParams::default();
    one_of(vec![
        edit!(xf(), BoundaryParams { min_angle_deg }, d),
        edit!(xf(), BoundaryParams { max_angle_deg }, d),
        edit!(xf(), BoundaryParams { step_deg }, d),
        edit!(xf(), BoundaryParams { fan_deg }, d),
        edit!(xf(), BoundaryParams { road_color_weight }, d),
        edit!(xf(), BoundaryParams { std_epsilon }, d),
        edit!(xf(), BoundaryParams { seed_fan_deg }, d),
        edit!(xf(), BoundaryParams { first_edge_share }, d),
    ])
}

fn region_params() -> impl Strategy<Value = RoadRegionParams> {
    let d = RoadRegionParams::default();
    one_of(vec![
        edit!(xu32(), RoadRegionParams { work_width }, d),
        edit!(xu32(), RoadRegionParams { work_height }, d),
        edit!(xu32(), RoadRegionParams { window_half_width }, d),
        edit!(xu32(), RoadRegionParams { window_row_low }, d),
        edit!(xu32(), RoadRegionParams { window_row_high }, d),
        edit!(xu(), RoadRegionParams { min_region_px }, d),
        edit!(xf(), RoadRegionParams { color_accept }, d),
        edit!(xf(), RoadRegionParams { blend }, d),
        edit!(xf(), RoadRegionParams { change_pixels }, d),
        edit!(xf(), RoadRegionParams { overlap_back }, d),
        edit!(xu32(), RoadRegionParams { fit_rows_top }, d),
        edit!(xu32(), RoadRegionParams { fit_rows_bottom }, d),
        edit!(xu32(), RoadRegionParams { center_row }, d),
        edit!(xf(), RoadRegionParams { segment_share }, d),
        (xf(), xf(), xu())
            .prop_map(move |(sigma, k, min_size)| RoadRegionParams {
                segmentation: SegmentationParams { sigma, k, min_size },
                ..d
            })
            .boxed(),
    ])
}

fn hough_params() -> impl Strategy<Value = HoughRoadParams> {
    let d = HoughRoadParams::for_size(24, 18);
    one_of(vec![
        (xu32(), xf(), xf(), any::<bool>())
            .prop_map(move |(aperture, low, high, l2)| {
                let mut p = d;
                p.canny = SobelCannyParams {
                    aperture,
                    low,
                    high,
                    l2,
                };
                p
            })
            .boxed(),
        (xf(), xf(), xu32(), xu32(), xu32())
            .prop_map(move |(rho, theta, t, len, gap)| {
                let mut p = d;
                p.hough = HoughSegmentParams {
                    rho,
                    theta,
                    threshold: t,
                    min_line_length: len,
                    max_line_gap: gap,
                    seed: 1,
                };
                p
            })
            .boxed(),
        (xf(), xf(), xf(), xf(), xf(), xf())
            .prop_map(move |(hy, f, px, st, g, pf)| {
                let mut p = d;
                p.vp = HoughVpParams {
                    horizon_y: hy,
                    focal_px: f,
                    principal_x: px,
                    step_deg: st,
                    max_gamma_deg: g,
                    prior_floor: pf,
                    ..d.vp
                };
                p
            })
            .boxed(),
        (xf(), xf(), xu(), xu(), xi32(), xi32(), xi32())
            .prop_map(move |(hy, ad, me, mr, ts, tr, st)| {
                let mut p = d;
                p.lines = RoadLineParams {
                    horizon_y: hy,
                    absorb_dist: ad,
                    min_edgels: me,
                    min_run: mr,
                    texture_shift: ts,
                    track_range: tr,
                    track_step: st,
                    ..d.lines
                };
                p
            })
            .boxed(),
        edit!(xu(), HoughRoadParams { detection_interval }, d),
        (xf(), xf())
            .prop_map(move |(a, b)| {
                let mut p = d;
                p.geometry.deg_per_px = a;
                p.geometry.mm_per_px = b;
                p
            })
            .boxed(),
    ])
}

fn sift_params() -> impl Strategy<Value = SiftParams> {
    let d = SiftParams::default;
    one_of(vec![
        edit!(xu(), SiftParams { octave_layers }, d()),
        edit!(xf(), SiftParams { sigma }, d()),
        edit!(xf(), SiftParams { initial_blur }, d()),
        edit!(xf(), SiftParams { contrast_threshold }, d()),
        edit!(xf(), SiftParams { edge_threshold }, d()),
        edit!(
            xf(),
            SiftParams {
                orientation_peak_ratio
            },
            d()
        ),
        (xu(), any::<bool>())
            .prop_map(move |(v, upsample)| SiftParams {
                max_features: v,
                upsample,
                ..d()
            })
            .boxed(),
    ])
}

fn ok_or_typed<T>(r: &Result<T, VisionError>) -> bool {
    // Every error is one of the crate's variants by construction; the property is that the
    // call returned at all (no panic, no hang) — and for `Ok`, the checks at the call site.
    let _ = r;
    true
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn segmentation_never_panics(img in small_rgb(12), sigma in xf(), k in xf(), min_size in xu()) {
        let r = segment_image(&img, &SegmentationParams { sigma, k, min_size });
        prop_assert!(ok_or_typed(&r));
        if let Ok(s) = r {
            prop_assert_eq!(s.labels.len(), (img.width() * img.height()) as usize);
            prop_assert!(s.labels.iter().all(|&l| (l as usize) < s.count));
        }
    }

    #[test]
    fn sift_never_panics(img in small_rgb(20), p in sift_params()) {
        if let Ok(f) = sift(&gray_of(&img), &p) {
            prop_assert_eq!(f.keypoints.len(), f.descriptors.len());
            prop_assert!(f.keypoints.iter().all(|k| k.x.is_finite() && k.y.is_finite() && k.scale.is_finite()));
        }
    }

    #[test]
    fn gabor_never_panics(img in small_rgb(12), p in gabor_params(), theta in xf(), levels in xu()) {
        if let Ok(k) = gabor_kernel(theta, &p) {
            prop_assert!(k.even.iter().chain(&k.odd).all(|v| v.is_finite()));
        }
        let f = float_of(&img);
        if let Ok(r) = gabor_response(&f, theta, &p) {
            prop_assert!(finite_img(&r.even) && finite_img(&r.odd));
        }
        if let Ok(op) = gabor_pyramid(&f, &PyramidParams::binomial5(levels), &p) {
            prop_assert!(op.levels.iter().flatten().all(finite_img));
        }
    }

    #[test]
    fn pyramid_and_normalize_never_panic(img in small_rgb(12), levels in xu(), k in prop::collection::vec(xf(), 0..6), it in xu(), m in xf(), tw in prop_oneof![Just(0u32), Just(1), Just(u32::MAX), 1u32..30]) {
        let f = float_of(&img);
        let _ = gaussian_pyramid(&f, &PyramidParams { kernel: k.clone(), levels });
        let _ = blur_decimate(&f, &k);
        let _ = separable_filter(&f, &k);
        // u32::MAX only paired with itself: (u32::MAX, 1) is a valid 16 GiB request.
        let th = if tw == u32::MAX { u32::MAX } else { tw.min(29) };
        if let Ok(r) = resize_bilinear(&f, tw, th) {
            prop_assert!(finite_img(&r));
        }
        for kind in [Normalization::LocalMax, Normalization::Iterative { iterations: it.min(1 << 40) }, Normalization::None] {
            if let Ok(n) = normalize(&f, kind, Some(m)) {
                prop_assert!(finite_img(&n));
            }
            let _ = normalize(&f, kind, None);
        }
    }

    #[test]
    fn gabor_vp_and_boundary_never_panic(img in small_rgb(40), p in vp_params(), b in boundary_params(), vx in xf(), vy in xf()) {
        let g = gray_of(&img);
        match orientation_field(&g, &p) {
            Ok(field) => {
                prop_assert!(field.confidence.iter().all(|c| c.is_finite()));
                let _ = detect_vanishing_point(&field, &p);
                let c = tracking_candidates(&field, &[Point2::new(vx, vy)], &p);
                let _ = vote_candidates(&field, &c, &p);
                let _ = grvs(&field, Point2::new(vx, vy), vx, &b);
                let _ = find_boundaries(&field, &img, Point2::new(vx, vy), Some([vx; 3]), &b);
            }
            Err(e) => prop_assert!(ok_or_typed::<()>(&Err(e))),
        }
        let mut t = GaborRoadTracker::new(p, b);
        t.set_road_color([vx, vy, 0.0]);
        for _ in 0..2 {
            if let Ok(r) = t.update(&img) {
                if let Some(v) = r.vp {
                    prop_assert!(v.x.is_finite() && v.y.is_finite()); // VPs may lie outside the image
                }
                if let Some(c) = r.center_x {
                    prop_assert!((0.0..img.width() as f32).contains(&c));
                }
            }
        }
    }

    #[test]
    fn region_and_fusion_never_panic(img in small_rgb(24), rp in region_params(), sd in xf64(), which in 0usize..7) {
        let mut e = RoadRegionEstimator::new(rp);
        for _ in 0..2 {
            if let Ok(r) = e.update(&img) {
                prop_assert_eq!(r.mask.len(), (r.work_width * r.work_height) as usize);
                if let Some(c) = r.center_x {
                    prop_assert!((0.0..img.width() as f32).contains(&c));
                }
            }
        }
        let _ = downsample_rgb(&img, rp.work_width, rp.work_height);
        let mut fp = RoadFusionParams::default();
        match which {
            0 => fp.process_color_sd = sd,
            1 => fp.process_x_sd = sd,
            2 => fp.region_color_sd = sd,
            3 => fp.region_x_sd = sd,
            4 => fp.boundary_color_sd = sd,
            5 => fp.gate_sd = sd,
            _ => fp.boundary_x_sd = sd,
        }
        if let Ok(mut f) = FusedRoadEstimator::new(rp, GaborVpParams::default(), BoundaryParams::default(), fp) {
            for _ in 0..2 {
                if let Ok(out) = f.update(&img) && let Some(c) = out.fused {
                    prop_assert!((0.0..img.width() as f32).contains(&c.center_x));
                }
            }
        }
    }

    #[test]
    fn hough_road_never_panics(img in small_rgb(24), p in hough_params()) {
        let g = gray_of(&img);
        if let Ok(r) = recognize_road(&g, &p) {
            if let Some(c) = r.center_x {
                prop_assert!((0.0..img.width() as f32).contains(&c));
            }
            if let Some(v) = r.vp { prop_assert!(v.x.is_finite() && v.y.is_finite()); }
        }
        let mut t = HoughRoadTracker::new(p);
        let _ = t.update(&g);
        let _ = t.update(&g);
        if let Ok(e) = canny_sobel(&g, &p.canny)
            && let Ok(segs) = hough_segments(&e, &p.hough)
        {
            let _ = vote_vanishing_point(&segs, Some(nalgebra::Point2::new(p.vp.principal_x, p.vp.horizon_y)), &p.vp);
            let lines = extract_road_lines(&e, &segs, &p.lines);
            for l in &lines {
                let _ = track_line(&e, l, &p.lines);
            }
        }
        let seg = [LineSegment::new(p.vp.principal_x, p.vp.horizon_y, p.vp.step_deg, p.vp.focal_px)];
        let _ = vote_vanishing_point(&seg, Some(nalgebra::Point2::new(f32::NAN, 0.0)), &p.vp);
        let _ = extract_road_lines(&GrayImage::new(img.width(), img.height()), &seg, &p.lines);
    }

    #[test]
    fn saliency_front_end_never_panics(side in prop_oneof![Just(0u32), Just(1), Just(64)], seed in any::<u8>(), levels in xu(), it in xu(), w in xf(), n in xu(), a in xf(), maxr in xu()) {
        let img = RgbImage::from_fn(side, side, |x, y| Rgb([seed ^ (x as u8), (y as u8).wrapping_mul(3), seed]));
        let mut sp = SaliencyParams { map_level: levels, ..Default::default() };
        sp.intensity_weight = w;
        sp.gabor.orientations = n;
        sp.normalization = Normalization::Iterative { iterations: it };
        let _ = saliency_maps(&img, &sp);
        let ap = AttentionParams { stop_fraction: a, ior_sigma_px: a, segment_threshold: a, max_regions: maxr, ..Default::default() };
        let _ = front_end(&img, &FrontEndParams { saliency: SaliencyParams::default(), attention: ap.clone() });
        if let Ok(maps) = saliency_maps(&img, &SaliencyParams::default()) {
            let regions = salient_regions(&maps, &ap);
            prop_assert!(regions.len() <= maxr);
            let full = saliency_at_input_size(&maps);
            prop_assert!(finite_img(&full));
        }
        let _ = rgby_opponency(&img, a);
        if let Ok(i) = intensity(&img) {
            let _ = flicker(&i, &FloatImage::new(side, side / 2));
        }
    }

    #[test]
    fn trackers_and_filters_never_panic(w in 1u32..12, h in 1u32..12, th in xu32(), r in xu32(), ds in xf(), ur in xf(), mc in xf(), ms in xu32(), cap in xu(), bins in xu(), wb in xu(), frac in xf64(), rej in xf64(), heading in xf64(), x in xu32()) {
        let p = TrackerParams { template_half: th, search_radius_px: r, distance_scale_px: ds, update_rate: ur, max_relative_change: mc, max_skips: ms };
        let m = FloatImage::from_fn(w, h, |a, b| Luma([(a * 7 + b * 3) as f32]));
        if let Ok(mut t) = RegionTrack::new(std::slice::from_ref(&m), x % w, x % h, &p) {
            let m2 = FloatImage::from_fn(h, w, |a, b| Luma([(a + b) as f32]));
            if t.update(&[m2], &p).is_ok() {
                prop_assert!(t.x < h && t.y < w);
            }
            prop_assert!(t.update(&[m], &p).is_ok());
        }
        let hp = HeadingFilterParams { capacity: cap, bins, window_bins: wb, min_fraction: frac, reject_deg: rej };
        if let Ok(mut f) = HeadingFilter::new(hp) {
            for _ in 0..3 {
                if let Some(e) = f.update(heading) { prop_assert!(e.is_finite()); }
            }
        }
        let _ = steering_vote(&[(ds, ur), (1.0, 2.0)], x, &SteeringParams { full_turn_fraction: mc });
        let _ = sf_sim(&[ds, ur], &[mc, 1.0]);
        let _ = sf_prox((ds, ur), (mc, 0.0), ur);
    }

    #[test]
    fn matching_and_ransac_never_panic(n in 0usize..12, ratio in xf(), trees in xu(), leaf in xu(), checks in xu(), thr in xf(), it in xu(), conf in xf64(), bad in xf(), acc in xf64(), seed in any::<u64>()) {
        let db: Vec<[u8; 128]> = (0..n).map(|i| [(i * 37 % 251) as u8; 128]).collect();
        let nn = brute_force_knn2(&db, &db);
        if let Ok(m) = ratio_test(&nn, ratio) { prop_assert!(m.len() <= n); }
        let kp = KdForestParams { trees, leaf_size: leaf, max_checks: checks, seed };
        if let Ok(f) = KdForest::build(db.clone(), kp) {
            let _ = f.knn2_batch(&db, checks);
        }
        let mut pts: Vec<Point2<f32>> = (0..n).map(|i| Point2::new(i as f32, (i * i % 7) as f32)).collect();
        if n > 0 { pts[0].x = bad; }
        let rp = RansacParams { threshold_px: thr, max_iterations: it, confidence: conf };
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        let _ = ransac_affine(&pts, &pts, &rp, &mut rng);
        let _ = ransac_homography(&pts, &pts, &rp, &mut rng);
        let region = |kps: usize| {
            let feats = sift(&GrayImage::new(16, 16), &SiftParams::default()).unwrap_or_default();
            let mut features = SiftFeatures { keypoints: feats.keypoints, descriptors: db.clone() };
            features.keypoints.truncate(kps);
            LandmarkRegion {
                bbox: [0.0, 0.0, 16.0, 16.0],
                salient_point: Point2::new(bad, 1.0),
                features,
                feature_vector: vec![1.0, bad],
            }
        };
        let mp = LandmarkMatchParams {
            ratio,
            ransac: rp,
            acceptance: AcceptanceParams { max_scale: acc, ..Default::default() },
            min_sf_sim: acc,
            min_sf_prox: conf,
        };
        let _ = match_regions(&region(n), &region(n), thr, &mp, &mut rng);
        let _ = match_regions(&region(0), &region(n), 100.0, &LandmarkMatchParams::default(), &mut rng);
    }

    #[test]
    fn learning_never_panics(n in 0usize..6, d in 0usize..4, k in xu(), h0 in xu(), lr in xf(), ep in xu(), te in xf64(), v in xf()) {
        let samples: Vec<Vec<f32>> = (0..n).map(|i| (0..d).map(|j| if i == 0 && j == 0 { v } else { (i * 3 + j) as f32 }).collect()).collect();
        if let Ok(p) = Pca::fit(&samples, k) {
            let _ = p.transform(&vec![0.0; d]);
        }
        let labels: Vec<usize> = (0..n).map(|i| i % 2).collect();
        let cp = ClassifierParams { hidden: [h0.min(1 << 40), 3], learning_rate: lr, max_epochs: ep.min(1 << 40), target_error: te, margin: 0.0 };
        // Epoch counts that pass validation are capped so the test stays fast.
        let cp = ClassifierParams { max_epochs: if cp.max_epochs > 20 && cp.max_epochs <= 1_000_000 { 20 } else { cp.max_epochs }, hidden: [if (1..=4096).contains(&cp.hidden[0]) { cp.hidden[0].min(8) } else { cp.hidden[0] }, 3], ..cp };
        if let Ok((net, _)) = SegmentClassifier::train(&samples, &labels, 2, &cp, 1) {
            let _ = net.classify(&vec![v; d]);
        }
    }
}
