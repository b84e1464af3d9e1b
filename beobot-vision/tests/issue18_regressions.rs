//! Regression tests of issue 18 (hostile input): one test per defect class found in
//! beobot-vision. Each input here used to hang, allocate without bound, panic, or return a
//! silently wrong answer.

use beobot_vision::VisionError;
use beobot_vision::gabor::{GaborParams, gabor_kernel, gabor_pyramid};
use beobot_vision::gist::Pca;
use beobot_vision::gist_classifier::{ClassifierParams, SegmentClassifier};
use beobot_vision::imageops::downsample_rgb;
use beobot_vision::matching::{KdForest, KdForestParams, Neighbors, ratio_test};
use beobot_vision::normalize::{Normalization, normalize};
use beobot_vision::pyramid::{FloatImage, PyramidParams, resize_bilinear};
use beobot_vision::ransac::{RansacParams, ransac_affine};
use beobot_vision::road::fusion::FusedRoadEstimator;
use beobot_vision::road::gabor_boundary::{BoundaryParams, GaborRoadTracker, detect_gabor_road};
use beobot_vision::road::gabor_vp::{GaborVpParams, detect_vanishing_point, orientation_field};
use beobot_vision::road::heading::{HeadingFilter, HeadingFilterParams};
use beobot_vision::road::hough::{HoughRoadParams, HoughRoadTracker, recognize_road};
use beobot_vision::road::region::{RoadRegionEstimator, RoadRegionParams};
use beobot_vision::saliency::{SaliencyParams, saliency_maps};
use beobot_vision::segmentation::{SegmentationParams, segment_image};
use beobot_vision::sift::{SiftParams, sift};
use beobot_vision::tracker::{RegionTrack, TrackStatus, TrackerParams};
use image::{GrayImage, Luma, Rgb, RgbImage};
use nalgebra::Point2;
use rand::SeedableRng;

fn invalid(r: Result<impl std::fmt::Debug, VisionError>) -> bool {
    matches!(r, Err(VisionError::InvalidParameter { .. }))
}

/// A road-like frame: grey trapezoid on green with darker lane edges.
fn road(w: u32, h: u32) -> RgbImage {
    RgbImage::from_fn(w, h, |x, y| {
        let (xf, yf) = (x as f32 / w as f32, y as f32 / h as f32);
        let half = 0.05 + (yf - 0.4).max(0.0) * 0.8;
        if yf > 0.4 && (xf - 0.5).abs() < half {
            Rgb([120, 120, 120])
        } else {
            Rgb([40, 140, 40])
        }
    })
}

#[test]
fn issue18_kernel_radius_from_huge_sigma_is_refused() {
    let img = RgbImage::from_pixel(8, 8, Rgb([9, 9, 9]));
    for sigma in [1e9, 51.0, f32::INFINITY, f32::NAN, -1.0] {
        let p = SegmentationParams {
            sigma,
            ..Default::default()
        };
        assert!(
            invalid(segment_image(&img, &p)),
            "segmentation sigma {sigma}"
        );
    }
    for k in [f32::NAN, f32::INFINITY, -1.0] {
        let p = SegmentationParams {
            k,
            ..Default::default()
        };
        assert!(invalid(segment_image(&img, &p)), "segmentation k {k}");
    }
    let gray = GrayImage::from_pixel(32, 32, Luma([9]));
    for sigma in [1e9, 16.5, f32::NAN] {
        let p = SiftParams {
            sigma,
            ..Default::default()
        };
        assert!(invalid(sift(&gray, &p)), "SIFT sigma {sigma}");
        let p = SiftParams {
            initial_blur: sigma,
            ..Default::default()
        };
        assert!(invalid(sift(&gray, &p)), "SIFT initial blur {sigma}");
    }
    // The bounds themselves are accepted.
    let p = SegmentationParams {
        sigma: 50.0,
        ..Default::default()
    };
    assert!(segment_image(&img, &p).is_ok());
}

#[test]
fn issue18_counts_that_size_memory_are_bounded() {
    let gp = GaborParams::default().with_orientations(usize::MAX);
    assert!(gp.angles_rad().len() <= beobot_vision::gabor::MAX_ORIENTATIONS);
    assert!(invalid(gabor_kernel(0.0, &gp)));
    let img = FloatImage::from_pixel(16, 16, Luma([1.0]));
    assert!(invalid(gabor_pyramid(
        &img,
        &PyramidParams::binomial5(1),
        &gp
    )));
    for sigma_px in [1e-30, f32::NAN] {
        let p = GaborParams {
            sigma_px,
            ..Default::default()
        };
        assert!(invalid(gabor_kernel(0.0, &p)), "gabor sigma {sigma_px}");
    }
    let mut sp = SaliencyParams {
        center_levels: vec![usize::MAX],
        ..Default::default()
    };
    let frame = RgbImage::from_pixel(64, 64, Rgb([9, 9, 9]));
    assert!(invalid(saliency_maps(&frame, &sp)));
    sp = SaliencyParams {
        normalization: Normalization::Iterative {
            iterations: usize::MAX,
        },
        ..Default::default()
    };
    assert!(invalid(saliency_maps(&frame, &sp)));
    let m = FloatImage::from_pixel(4, 4, Luma([1.0]));
    let it = Normalization::Iterative {
        iterations: usize::MAX,
    };
    assert!(invalid(normalize(&m, it, None)));
    for (capacity, bins) in [(usize::MAX, 72), (100, usize::MAX), (0, 72)] {
        let p = HeadingFilterParams {
            capacity,
            bins,
            ..Default::default()
        };
        assert!(invalid(HeadingFilter::new(p)), "{capacity} {bins}");
    }
    let kd = KdForestParams {
        trees: usize::MAX,
        ..Default::default()
    };
    assert!(invalid(KdForest::build(vec![[0u8; 128]; 4], kd)));
    let samples = vec![vec![0.0f32, 1.0], vec![1.0, 0.0]];
    for p in [
        ClassifierParams {
            hidden: [usize::MAX, 4],
            ..Default::default()
        },
        ClassifierParams {
            max_epochs: usize::MAX,
            ..Default::default()
        },
        ClassifierParams {
            target_error: f64::NAN,
            ..Default::default()
        },
    ] {
        assert!(invalid(SegmentClassifier::train(
            &samples,
            &[0, 1],
            2,
            &p,
            0
        )));
    }
    assert!(invalid(SegmentClassifier::train(
        &samples,
        &[0, 1],
        usize::MAX,
        &ClassifierParams::default(),
        0
    )));
    let wide = vec![vec![0.0f32; 5000], vec![1.0f32; 5000]];
    assert!(invalid(Pca::fit(&wide, 1)));
    for tp in [
        TrackerParams {
            template_half: u32::MAX,
            ..Default::default()
        },
        TrackerParams {
            search_radius_px: u32::MAX,
            ..Default::default()
        },
        TrackerParams {
            distance_scale_px: f32::NAN,
            ..Default::default()
        },
    ] {
        assert!(invalid(RegionTrack::new(
            std::slice::from_ref(&m),
            1,
            1,
            &tp
        )));
    }
    let mut hp = HoughRoadParams::default();
    hp.lines.track_range = i32::MAX;
    assert!(invalid(recognize_road(&GrayImage::new(32, 24), &hp)));
    let rp = RoadRegionParams {
        work_width: u32::MAX,
        ..Default::default()
    };
    assert!(invalid(RoadRegionEstimator::new(rp).update(&road(80, 60))));
    // Window and fit rows far above the image are skipped, not looped over.
    let rp = RoadRegionParams {
        window_row_high: u32::MAX,
        fit_rows_top: u32::MAX,
        window_half_width: u32::MAX,
        ..Default::default()
    };
    assert!(RoadRegionEstimator::new(rp).update(&road(80, 60)).is_ok());
}

#[test]
fn issue18_size_arithmetic_is_checked() {
    let one = FloatImage::from_pixel(1, 1, Luma([1.0]));
    assert!(matches!(
        resize_bilinear(&one, u32::MAX, u32::MAX),
        Err(VisionError::TooLarge { .. })
    ));
    // Sums over a footprint of 4100² pixels overflowed u32.
    let white = RgbImage::from_pixel(4100, 4100, Rgb([255, 255, 255]));
    assert_eq!(
        downsample_rgb(&white, 1, 1).unwrap().get_pixel(0, 0)[0],
        255
    );
    // Degenerate sizes give typed errors or results, never a panic.
    for (w, h) in [(0, 0), (1, 1), (1, 9), (9, 1), (65535, 1), (1, 65535)] {
        let rgb = RgbImage::new(w, h);
        let gray = GrayImage::new(w, h);
        let _ = segment_image(&rgb, &SegmentationParams::default());
        let _ = sift(&gray, &SiftParams::default());
        let _ = detect_gabor_road(&rgb, &GaborVpParams::default(), &BoundaryParams::default());
        let _ = RoadRegionEstimator::new(RoadRegionParams::default()).update(&rgb);
        let _ = recognize_road(&gray, &HoughRoadParams::default());
        let _ = saliency_maps(&rgb, &SaliencyParams::default());
    }
}

#[test]
fn issue18_uniform_frame_has_no_gabor_vp() {
    // Used to give a confident VP at (176.5, 40.5) and a road center at x = 439.8 on a
    // 320-wide frame: float rounding stretched to full range.
    for v in [0u8, 1, 90, 128, 200, 255] {
        let frame = RgbImage::from_pixel(320, 240, Rgb([v, v, v]));
        let r = detect_gabor_road(
            &frame,
            &GaborVpParams::default(),
            &BoundaryParams::default(),
        )
        .unwrap();
        assert_eq!(r.vp, None, "grey {v}");
        assert_eq!(r.center_x, None, "grey {v}");
        let gray = GrayImage::from_pixel(160, 120, Luma([v]));
        let field = orientation_field(&gray, &GaborVpParams::default()).unwrap();
        assert!(field.confidence.iter().all(|&c| c == 0.0), "grey {v}");
        assert!(detect_vanishing_point(&field, &GaborVpParams::default()).is_none());
        let mut f = FusedRoadEstimator::with_defaults().unwrap();
        let out = f.update(&frame).unwrap();
        assert!(out.boundary.vp.is_none());
        if let Some(c) = out.fused {
            assert!((0.0..=319.0).contains(&c.center_x), "{c:?}");
        }
        let h = recognize_road(&gray, &HoughRoadParams::for_size(160, 120)).unwrap();
        assert!(h.vp.is_none() && h.center_x.is_none());
    }
    // A real road still has one.
    let r = detect_gabor_road(
        &road(320, 240),
        &GaborVpParams::default(),
        &BoundaryParams::default(),
    )
    .unwrap();
    assert!(r.vp.is_some());
    // A NaN floor is refused.
    let p = GaborVpParams {
        min_response: f32::NAN,
        ..Default::default()
    };
    assert!(invalid(detect_gabor_road(
        &road(64, 48),
        &p,
        &BoundaryParams::default()
    )));
}

#[test]
fn issue18_road_centers_stay_inside_the_image() {
    let mut seed = 7u32;
    let mut noise = |w: u32, h: u32| {
        RgbImage::from_fn(w, h, |_, _| {
            seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            Rgb([(seed >> 24) as u8, (seed >> 16) as u8, (seed >> 8) as u8])
        })
    };
    for (w, h) in [(320, 240), (96, 72), (64, 200)] {
        for frame in [noise(w, h), road(w, h)] {
            let inside = |c: f32| (0.0..=(w - 1) as f32).contains(&c);
            let g = detect_gabor_road(
                &frame,
                &GaborVpParams::default(),
                &BoundaryParams::default(),
            )
            .unwrap();
            // VPs may lie outside the image (camera-direction candidates); they are finite.
            if let Some(vp) = g.vp {
                assert!(vp.x.is_finite() && vp.y.is_finite(), "{vp:?}");
            }
            assert!(g.center_x.is_none_or(inside), "{:?}", g.center_x);
            let r = RoadRegionEstimator::new(RoadRegionParams::default())
                .update(&frame)
                .unwrap();
            assert!(r.center_x.is_none_or(inside), "{:?}", r.center_x);
            let mut f = FusedRoadEstimator::with_defaults().unwrap();
            for _ in 0..3 {
                let out = f.update(&frame).unwrap();
                assert!(
                    out.fused.is_none_or(|c| inside(c.center_x)),
                    "{:?}",
                    out.fused
                );
            }
            let gray = image::DynamicImage::ImageRgb8(frame).to_luma8();
            let hr = recognize_road(&gray, &HoughRoadParams::for_size(w, h)).unwrap();
            assert!(hr.center_x.is_none_or(inside), "{:?}", hr.center_x);
        }
    }
}

#[test]
fn issue18_trackers_across_frame_sizes() {
    let (a, b) = (road(320, 240), road(160, 200));
    let (ga, gb) = (
        image::DynamicImage::ImageRgb8(a.clone()).to_luma8(),
        image::DynamicImage::ImageRgb8(b.clone()).to_luma8(),
    );
    // Hough: its parameters are sized for the first frame, so another size is an error.
    let mut t = HoughRoadTracker::new(HoughRoadParams::for_size(320, 240));
    t.update(&ga).unwrap();
    assert_eq!(
        t.update(&gb).unwrap_err(),
        VisionError::FrameSizeChanged {
            expected: (320, 240),
            actual: (160, 200)
        }
    );
    t.update(&ga).unwrap();
    // Tracking alone on an edge map of another size is refused too (it was ignored
    // silently), and leaves the lines as they were.
    let before = t.lines().len();
    let small_edges = image::GrayImage::new(160, 200);
    assert!(matches!(
        t.track(&small_edges),
        Err(VisionError::FrameSizeChanged { .. })
    ));
    assert_eq!(t.lines().len(), before);
    t.reset();
    assert!(t.update(&gb).is_ok());
    // Gabor tracker and the fused estimator: a new size starts a new sequence, so the frame
    // gets exactly what a fresh estimator gives.
    let mut g = GaborRoadTracker::new(GaborVpParams::default(), BoundaryParams::default());
    g.update(&a).unwrap();
    g.update(&a).unwrap();
    let fresh = GaborRoadTracker::new(GaborVpParams::default(), BoundaryParams::default())
        .update(&b)
        .unwrap();
    assert_eq!(g.update(&b).unwrap(), fresh);
    let mut f = FusedRoadEstimator::with_defaults().unwrap();
    f.update(&a).unwrap();
    f.update(&a).unwrap();
    let fresh = FusedRoadEstimator::with_defaults()
        .unwrap()
        .update(&b)
        .unwrap();
    assert_eq!(f.update(&b).unwrap(), fresh);
    // Region tracker: the track restarts at the rescaled position.
    let p = TrackerParams::default();
    let blob = |w: u32, h: u32, cx: f32, cy: f32| {
        FloatImage::from_fn(w, h, |x, y| {
            let d = (x as f32 - cx).powi(2) + (y as f32 - cy).powi(2);
            Luma([100.0 * (-d / 8.0).exp()])
        })
    };
    let mut r = RegionTrack::new(&[blob(40, 30, 20.0, 15.0)], 20, 15, &p).unwrap();
    assert_eq!(
        r.update(&[blob(80, 60, 40.0, 30.0)], &p).unwrap(),
        TrackStatus::Reset
    );
    assert_eq!((r.x, r.y), (41, 31));
    assert_eq!(
        r.update(&[blob(80, 60, 41.0, 31.0)], &p).unwrap(),
        TrackStatus::Tracked
    );
}

#[test]
fn issue18_extreme_values_in_geometry_and_maps() {
    use beobot_vision::edges::LineSegment;
    use beobot_vision::road::lines::{RoadLineParams, edgels_along, extract_road_lines};
    // A segment at 1e30 rounded to i32::MAX and overflowed the probes one pixel aside.
    let e = GrayImage::from_pixel(16, 16, Luma([255]));
    for s in [
        LineSegment::new(1e30, 0.0, 1e30, 5.0),
        LineSegment::new(0.0, 1e30, 5.0, 1e30),
        LineSegment::new(-1e30, 3.0, 1e30, 4.0),
    ] {
        let _ = edgels_along(&e, &s);
        let _ = extract_road_lines(&e, &[s], &RoadLineParams::default());
    }
    // rescale_to = 1e30 made the local-max rule overflow to inf.
    let mut m = FloatImage::new(5, 5);
    m.put_pixel(2, 2, Luma([3.0]));
    assert!(invalid(normalize(&m, Normalization::LocalMax, Some(1e30))));
    assert!(
        normalize(&m, Normalization::LocalMax, Some(1e6))
            .is_ok_and(|n| n.iter().all(|v| v.is_finite()))
    );
}

#[test]
fn issue18_found_by_the_no_panic_properties() {
    use beobot_vision::edges::LineSegment;
    use beobot_vision::road::gabor_boundary::grvs;
    use beobot_vision::road::gabor_vp::tracking_candidates;
    use beobot_vision::road::hough_vp::{HoughVpParams, vote_vanishing_point};
    use beobot_vision::road::lines::{RoadLineParams, extract_road_lines};
    // (imageproc's Canny with a zero low threshold: tested in beobot-benches, which holds it.)
    // A remembered VP at f32::MAX overflowed the window arithmetic.
    let g = GrayImage::from_fn(40, 30, |x, y| Luma([((x * 7 + y * 13) % 255) as u8]));
    let p = GaborVpParams::default();
    let field = orientation_field(&g, &p).unwrap();
    let far = [Point2::new(f32::MAX, f32::MAX), Point2::new(-f32::MAX, 3.0)];
    assert!(!tracking_candidates(&field, &far, &p).is_empty());
    // A VP at -1e30 walked a ray of 1e30 steps.
    assert_eq!(
        grvs(
            &field,
            Point2::new(-1e30, 5.0),
            45.0,
            &BoundaryParams::default()
        ),
        0.0
    );
    // A 2^31 target width overflowed the half-size test.
    assert!(downsample_rgb(&road(4, 4), 1 << 31, 2).is_err());
    // The candidate grid is bounded by its angular range: the finest step over the widest
    // range is a valid vote; a huge principal point is refused.
    let vp = HoughVpParams {
        step_deg: 0.1,
        max_azimuth_deg: 85.0,
        max_pitch_deg: 60.0,
        ..Default::default()
    };
    assert!(vote_vanishing_point(&[], None, &vp).is_ok());
    let far = HoughVpParams {
        principal_x: 3e38,
        ..Default::default()
    };
    assert!(vote_vanishing_point(&[], None, &far).is_err());
    // A 64×60000 frame made a 64×60000 Gabor work image: a vote of ~1e11 steps. Its work
    // image is now narrowed to the pixel cap (18×16875), and a uniform frame has no road.
    let tall = RgbImage::from_pixel(64, 60000, Rgb([9, 9, 9]));
    let r = detect_gabor_road(&tall, &GaborVpParams::default(), &BoundaryParams::default());
    assert!(r.is_ok_and(|r| r.vp.is_none()));
    // texture_shift = i32::MIN overflowed its negation.
    let lp = RoadLineParams {
        texture_shift: i32::MIN,
        min_edgels: 2,
        min_line_length: 1.0,
        ..Default::default()
    };
    let e = GrayImage::from_fn(64, 64, |x, y| Luma([if x == y { 255 } else { 0 }]));
    let s = LineSegment::new(10.0, 10.0, 60.0, 60.0);
    let _ = extract_road_lines(&e, &[s], &lp);
}

#[test]
fn issue18_ratio_and_ransac_ranges() {
    let n = Neighbors {
        best: 0,
        best_distance2: 10,
        second: Some(1),
        second_distance2: 11,
    };
    for ratio in [2.0, -1.0, 0.0, 1.0001, f32::NAN, f32::INFINITY] {
        assert!(invalid(ratio_test(&[Some(n)], ratio)), "ratio {ratio}");
    }
    assert_eq!(ratio_test(&[Some(n)], 1.0).unwrap().len(), 1);
    let pts: Vec<Point2<f32>> = (0..10)
        .map(|i| Point2::new(i as f32, (i * i) as f32))
        .collect();
    let mut rng = rand::rngs::StdRng::seed_from_u64(1);
    for p in [
        RansacParams {
            threshold_px: f32::NAN,
            ..Default::default()
        },
        RansacParams {
            threshold_px: -3.0,
            ..Default::default()
        },
        RansacParams {
            confidence: 1.5,
            ..Default::default()
        },
        RansacParams {
            confidence: f64::NAN,
            ..Default::default()
        },
        RansacParams {
            max_iterations: usize::MAX,
            ..Default::default()
        },
    ] {
        assert!(invalid(ransac_affine(&pts, &pts, &p, &mut rng)), "{p:?}");
    }
}
