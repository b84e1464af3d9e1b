//! Road recognition at 320×240 (dissertation 5.2.2.1 and ch. 4): Canny, Hough segments, VP
//! vote, line extraction, the full Hough pipeline, tracking alone, graph segmentation and the
//! road region, and every method through `RoadEstimator`. Input: a CamVid frame from
//! testdata/road (320×240).

use std::hint::black_box;

use beobot_benches::{CannyParams, canny};
use beobot_vision::edges::{HoughSegmentParams, SobelCannyParams, canny_sobel, hough_segments};
use beobot_vision::imageops::downsample_rgb;
use beobot_vision::road::fusion::FusedRoadEstimator;
use beobot_vision::road::gabor_boundary::{BoundaryParams, GaborRoadTracker, detect_gabor_road};
use beobot_vision::road::gabor_vp::{GaborVpParams, detect_vanishing_point, orientation_field};
use beobot_vision::road::hough::{HoughRoadParams, HoughRoadTracker, recognize_road};
use beobot_vision::road::hough_vp::{HoughVpParams, filter_segments, vote_vanishing_point};
use beobot_vision::road::lines::{RoadLineParams, extract_road_lines};
use beobot_vision::road::region::{RoadRegionEstimator, RoadRegionParams};
use beobot_vision::segmentation::{SegmentationParams, segment_image};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};

const FRAME: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../testdata/road/camvid/0001TP_008550.jpg"
);

fn frame() -> image::RgbImage {
    image::open(FRAME).expect("testdata frame").to_rgb8()
}

fn synthetic_road() -> image::GrayImage {
    image::GrayImage::from_fn(320, 240, |x, y| {
        let n = ((x.wrapping_mul(2_654_435_761) ^ y.wrapping_mul(40_503)) >> 7) % 17;
        let (xf, yf) = (x as f32, y as f32);
        let half = if yf > 130.0 { (yf - 130.0) * 1.3 } else { -1.0 };
        let v = if yf <= 130.0 {
            190
        } else if (xf - 160.0).abs() < half {
            130
        } else {
            80
        };
        image::Luma([(v + n) as u8])
    })
}

fn hough_pipeline(c: &mut Criterion) {
    let rgb = frame();
    let gray = image::DynamicImage::ImageRgb8(rgb.clone()).to_luma8();
    let mut g = c.benchmark_group("road_hough_320x240");
    g.throughput(Throughput::Elements(1));
    let cp = CannyParams::default();
    let hp = HoughSegmentParams::default();
    let vp = HoughVpParams::default();
    let lp = RoadLineParams::default();
    g.bench_function("canny_imageproc", |b| {
        b.iter(|| canny(black_box(&gray), &cp).unwrap())
    });
    let sp = SobelCannyParams::default();
    g.bench_function("canny_sobel7_ours", |b| {
        b.iter(|| canny_sobel(black_box(&gray), &sp).unwrap())
    });
    let edges = canny_sobel(&gray, &sp).unwrap();
    g.bench_function("hough_segments", |b| {
        b.iter(|| hough_segments(black_box(&edges), &hp).unwrap())
    });
    let segs = filter_segments(&hough_segments(&edges, &hp).unwrap(), &vp);
    g.bench_function("vp_vote", |b| {
        b.iter(|| {
            vote_vanishing_point(
                black_box(&segs),
                Some(nalgebra::Point2::new(160.0, 130.0)),
                &vp,
            )
            .unwrap()
        })
    });
    let vote = vote_vanishing_point(&segs, None, &vp)
        .unwrap()
        .expect("a VP on the test frame");
    let support: Vec<_> = vote.support.iter().map(|&i| segs[i]).collect();
    g.bench_function("extract_lines", |b| {
        b.iter(|| extract_road_lines(black_box(&edges), &support, &lp))
    });
    let params = HoughRoadParams::default();
    g.bench_function("full_single_frame", |b| {
        b.iter(|| recognize_road(black_box(&gray), &params).unwrap())
    });
    // Tracking needs road lines: a plain synthetic road (two boundaries through (160, 130)
    // on a noisy background) stands in for a road frame.
    let road = synthetic_road();
    let road_edges = canny_sobel(&road, &sp).unwrap();
    let mut t = HoughRoadTracker::new(params);
    for _ in 0..8 {
        t.update(&road).unwrap();
    }
    eprintln!("tracked lines: {}", t.lines().len());
    g.bench_function("full_single_frame_synthetic_road", |b| {
        b.iter(|| recognize_road(black_box(&road), &params).unwrap())
    });
    // The demo's bundled frames in sequence (about 10k edge pixels each, against 6.3k on the
    // testdata frame above): what `beobot pipeline` runs per frame.
    let assets: Vec<image::GrayImage> = ["03420", "03900", "04380", "04860"]
        .iter()
        .map(|n| {
            let path = format!(
                "{}/../examples/assets/frames/Seq05VD_f{n}.jpg",
                env!("CARGO_MANIFEST_DIR")
            );
            image::open(path).expect("bundled frame").to_luma8()
        })
        .collect();
    g.bench_function("tracker_update_bundled_frames", |b| {
        let mut t = HoughRoadTracker::new(params);
        let mut k = 0;
        b.iter(|| {
            k = (k + 1) % assets.len();
            t.update(black_box(&assets[k])).unwrap()
        })
    });
    // Tracking on a real frame: lines settled by eight updates on the first bundled frame
    // (the testdata frame above yields a VP but no road lines), then tracked onto its edge
    // map shifted 2 px right (the camera moved between frames).
    let mut real = HoughRoadTracker::new(params);
    for _ in 0..8 {
        real.update(&assets[0]).unwrap();
    }
    let shifted = image::GrayImage::from_fn(320, 240, |x, y| {
        *assets[0].get_pixel(x.saturating_sub(2), y)
    });
    let shifted_edges = canny_sobel(&shifted, &sp).unwrap();
    eprintln!("lines tracked on the real frame: {}", real.lines().len());
    g.bench_function("tracking_only_real_frame", |b| {
        b.iter_batched(
            || real.clone(),
            |mut t| {
                t.track(black_box(&shifted_edges)).unwrap();
                t
            },
            criterion::BatchSize::SmallInput,
        )
    });
    // The camera moving over the first bundled frame (shifted 0..8 px right, one pixel per
    // frame, then back): the full recognition on every frame against one frame in three, the
    // others only tracked (`detection_interval`, dissertation 5.2.2.1). Per frame, amortized.
    let moving: Vec<image::GrayImage> = (0..8)
        .chain((1..7).rev())
        .map(|d| {
            image::GrayImage::from_fn(320, 240, |x, y| {
                *assets[0].get_pixel(x.saturating_sub(d), y)
            })
        })
        .collect();
    for interval in [1, 3] {
        let mut t = HoughRoadTracker::new(HoughRoadParams {
            detection_interval: interval,
            ..params
        });
        for f in &moving {
            t.update(f).unwrap();
        }
        let tracked = moving
            .iter()
            .filter(|f| t.update(f).unwrap().segments == 0)
            .count();
        eprintln!(
            "interval {interval}: {tracked} of {} moving frames tracked only",
            moving.len()
        );
        let mut k = 0;
        g.bench_function(format!("tracker_moving_frame_interval_{interval}"), |b| {
            b.iter(|| {
                k = (k + 1) % moving.len();
                t.update(black_box(&moving[k])).unwrap()
            })
        });
    }
    g.bench_function("tracking_only_synthetic_road", |b| {
        b.iter_batched(
            || t.clone(),
            |mut t| {
                t.track(black_box(&road_edges)).unwrap();
                t
            },
            criterion::BatchSize::SmallInput,
        )
    });
    g.finish();
}

fn segmentation(c: &mut Criterion) {
    let rgb = frame();
    let mut g = c.benchmark_group("segmentation");
    g.throughput(Throughput::Elements(u64::from(rgb.width() * rgb.height())));
    let p = SegmentationParams::default();
    g.bench_function("fh_320x240_k400", |b| {
        b.iter(|| segment_image(black_box(&rgb), &p).unwrap())
    });
    let small = downsample_rgb(&rgb, 80, 60).unwrap();
    g.bench_function("fh_80x60_k400", |b| {
        b.iter(|| segment_image(black_box(&small), &p).unwrap())
    });
    g.bench_function("road_region_frame", |b| {
        let mut e = RoadRegionEstimator::new(RoadRegionParams::default());
        b.iter(|| e.update(black_box(&rgb)).unwrap())
    });
    g.finish();
}

fn gabor(c: &mut Criterion) {
    let rgb = frame();
    let mut g = c.benchmark_group("road_gabor_320x240");
    g.throughput(Throughput::Elements(1));
    let vp = GaborVpParams::default();
    let bp = BoundaryParams::default();
    let small = image::imageops::resize(&rgb, 160, 120, image::imageops::FilterType::Triangle);
    let gray = image::DynamicImage::ImageRgb8(small).to_luma8();
    g.bench_function("orientation_field_160x120", |b| {
        b.iter(|| orientation_field(black_box(&gray), &vp).unwrap())
    });
    let field = orientation_field(&gray, &vp).unwrap();
    g.bench_function("vp_vote_single_image", |b| {
        b.iter(|| detect_vanishing_point(black_box(&field), &vp))
    });
    // The variant the road estimator runs (one scale, one stretch per scale).
    let steer = GaborVpParams::steerable(&beobot_vision::road::Camera::beobot(320, 240));
    g.bench_function("orientation_field_steerable_160x120", |b| {
        b.iter(|| orientation_field(black_box(&gray), &steer).unwrap())
    });
    let sfield = orientation_field(&gray, &steer).unwrap();
    g.bench_function("vp_vote_steerable_single_image", |b| {
        b.iter(|| detect_vanishing_point(black_box(&sfield), &steer))
    });
    g.bench_function("gabor_road_single_image", |b| {
        b.iter(|| detect_gabor_road(black_box(&rgb), &vp, &bp).unwrap())
    });
    g.bench_function("gabor_road_tracking_frame", |b| {
        let mut t = GaborRoadTracker::new(vp.clone(), bp);
        t.update(&rgb).unwrap();
        b.iter(|| t.update(black_box(&rgb)).unwrap())
    });
    g.bench_function("fused_frame", |b| {
        let mut f = FusedRoadEstimator::with_defaults().unwrap();
        b.iter(|| f.update(black_box(&rgb)).unwrap())
    });
    g.finish();
}

/// One frame through the single interface, per method (single image: state reset first).
fn estimator(c: &mut Criterion) {
    use beobot_vision::road::{Camera, RoadEstimator, RoadMethod};
    let rgb = frame();
    let mut g = c.benchmark_group("road_estimator_320x240");
    g.throughput(Throughput::Elements(1));
    for m in RoadMethod::ALL {
        let mut e = RoadEstimator::new(m, Camera::beobot(320, 240)).unwrap();
        g.bench_function(m.name(), |b| {
            b.iter(|| {
                e.reset();
                e.step(black_box(&rgb)).unwrap()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, hough_pipeline, segmentation, gabor, estimator);
criterion_main!(benches);
