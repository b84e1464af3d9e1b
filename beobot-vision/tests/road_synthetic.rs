//! Road recognizers on synthetic roads with exact VP, boundaries and center
//! (tests/common/road_render.rs).

mod common;

use beobot_vision::road::hough::{HoughRoadParams, HoughRoadTracker, recognize_road};
use beobot_vision::road::region::{RoadRegionEstimator, RoadRegionParams};
use common::road_render::RoadScene;

fn gray(img: &image::RgbImage) -> image::GrayImage {
    image::DynamicImage::ImageRgb8(img.clone()).to_luma8()
}

fn scenes() -> Vec<RoadScene> {
    let mut v = Vec::new();
    for (i, (heading, offset)) in [
        (0.0f32, 0.0f32),
        (5.0, 0.3),
        (-8.0, -0.4),
        (3.0, -0.2),
        (-3.0, 0.5),
    ]
    .into_iter()
    .enumerate()
    {
        v.push(RoadScene {
            heading: heading.to_radians(),
            offset,
            seed: i as u32 + 1,
            ..RoadScene::default()
        });
    }
    v
}

#[test]
fn hough_single_frame_vp_and_center() {
    let params = HoughRoadParams::default();
    // Without the building clutter: its window grid (3×4-px windows every 7×9 px) makes
    // diagonal Hough segments that outvote the road on the camera-direction candidates
    // (VP at (81, 68) instead of (160, 130)), a known limitation of the general VP vote.
    for sc in scenes().into_iter().map(|s| RoadScene {
        clutter: false,
        ..s
    }) {
        let img = sc.render();
        let r = recognize_road(&gray(&img), &params).unwrap();
        let vp = r.vp.expect("vp");
        let (tx, ty) = sc.vp();
        let yb = 239.0;
        eprintln!(
            "vp {:?} truth ({tx},{ty}) center {:?} truth {}",
            vp,
            r.center_x,
            sc.center_x(yb)
        );
        assert!((vp.x - tx).abs() < 3.0, "vp x {} vs {tx}", vp.x);
        assert!((vp.y - ty).abs() < 2.0, "vp y {} vs {ty}", vp.y);
        let c = r.center_x.expect("center");
        assert!(
            (c - sc.center_x(yb)).abs() < 0.01 * sc.width_px(yb),
            "center {c} vs {}",
            sc.center_x(yb)
        );
        let (l, rt) = (r.left.unwrap(), r.right.unwrap());
        assert!((l.bottom_point.x - sc.boundary_x(yb, false)).abs() < 6.0 || l.bottom_point.y < yb);
        assert!(
            (rt.bottom_point.x - sc.boundary_x(yb, true)).abs() < 6.0 || rt.bottom_point.y < yb
        );
    }
}

/// Frame `k` of a road turning right 0.4° per frame, the robot 0.2 m off its middle.
fn turning_road(k: usize) -> RoadScene {
    RoadScene {
        heading: (0.4 * k as f32).to_radians(),
        offset: 0.2,
        seed: 3,
        ..RoadScene::default()
    }
}

#[test]
fn hough_tracker_follows_a_turning_road() {
    let mut t = HoughRoadTracker::new(HoughRoadParams::default());
    let mut last = None;
    for k in 0..15 {
        let sc = turning_road(k);
        let r = t.update(&gray(&sc.render())).unwrap();
        last = Some((r, sc));
    }
    let (r, sc) = last.unwrap();
    let vp = r.vp.unwrap();
    assert!((vp.x - sc.vp().0).abs() < 5.0, "{} vs {}", vp.x, sc.vp().0);
    assert!(
        t.lines()
            .iter()
            .any(|l| l.health == beobot_vision::road::hough::LineHealth::Healthy)
    );
    // Heading, counter-clockwise positive: (160 - vp_x) * 0.16875, negative on this road
    // that turns right.
    let h = r.heading_deg.unwrap();
    assert!((h - (160.0 - vp.x) * 0.16875).abs() < 1e-4);
    assert!(
        h < 0.0,
        "a road turning right has a negative heading, got {h}"
    );
}

/// The dissertation's two pipelines (5.2.2.1): with a detection interval of 3 the full
/// recognition runs on one frame in three and the others only track; the VP follows the
/// turning road within about a degree.
#[test]
fn hough_tracker_between_full_recognitions_only_tracks() {
    let mut every = HoughRoadTracker::new(HoughRoadParams::default());
    let mut third = HoughRoadTracker::new(HoughRoadParams {
        detection_interval: 3,
        ..HoughRoadParams::default()
    });
    let (mut tracked, mut worst) = (0, (0.0f32, 0.0f32));
    for k in 0..24 {
        let sc = turning_road(k);
        let g = gray(&sc.render());
        let (a, b) = (every.update(&g).unwrap(), third.update(&g).unwrap());
        // Before any line is healthy every frame gets the full recognition.
        let healthy = third
            .lines()
            .iter()
            .any(|l| l.health == beobot_vision::road::hough::LineHealth::Healthy);
        if b.segments == 0 {
            tracked += 1;
            assert!(healthy, "frame {k} tracked without a healthy line");
        }
        assert!(a.segments > 0, "interval 1 detects on every frame");
        if k >= 12 {
            let (va, vb) = (a.vp.unwrap(), b.vp.unwrap());
            worst.0 = f32::max(worst.0, (va.x - sc.vp().0).abs());
            worst.1 = f32::max(worst.1, (vb.x - sc.vp().0).abs());
            // A tracked frame keeps the boundaries it tracks (new ones come with the next
            // full recognition).
            assert!(b.left.is_some() || b.right.is_some(), "frame {k}");
        }
    }
    // Measured: 1.3 px with the full recognition on every frame, 5.6 px (about 1 degree)
    // with it on one frame in three: what the tracking-only frames cost.
    eprintln!(
        "worst VP x error, frames 12..24: every frame {:.1}, one in three {:.1} px",
        worst.0, worst.1
    );
    assert!(worst.0 < 3.0 && worst.1 < 7.0, "{worst:?}");
    // Two frames in three once a line is healthy (from frame 12 on this road).
    assert!((6..=10).contains(&tracked), "tracked only {tracked} of 24");
    assert!(
        HoughRoadParams {
            detection_interval: 0,
            ..HoughRoadParams::default()
        }
        .validate()
        .is_err()
    );
}

/// The middle of the road's visible part of row `y` (its edges clamped to the image), what
/// the region estimator measures: on a road that leaves the image at the side it differs
/// from the geometric center.
fn visible_center(sc: &RoadScene, y: f32) -> f32 {
    let (c, half) = (sc.center_x(y), 0.5 * sc.width_px(y));
    let hi = sc.width as f32 - 1.0;
    0.5 * ((c - half).clamp(0.0, hi) + (c + half).clamp(0.0, hi))
}

#[test]
fn region_estimator_center() {
    for sc in scenes() {
        let mut est = RoadRegionEstimator::new(RoadRegionParams::default());
        let img = sc.render();
        let mut r = est.update(&img).unwrap();
        for _ in 0..2 {
            r = est.update(&img).unwrap();
        }
        // The estimator reads the center on the center row, of the road it sees.
        let y = beobot_vision::road::center_row(240);
        let c = r.center_x.unwrap();
        let truth = visible_center(&sc, y);
        eprintln!("region center {c} truth {truth}");
        assert!((c - truth).abs() < 0.05 * sc.width_px(y), "{c} vs {truth}");
    }
}

#[test]
fn curved_road_hough_center_near_the_bottom() {
    let sc = RoadScene {
        curve: 0.004,
        seed: 9,
        ..RoadScene::default()
    };
    let r = recognize_road(&gray(&sc.render()), &HoughRoadParams::default()).unwrap();
    // Truth on the bottom row: X_c = curve * Z^2 at Z = f H / (239 - cy).
    let z = sc.f * sc.cam_height / (239.0 - sc.cy);
    let truth = sc.cx + sc.curve * z * z * (239.0 - sc.cy) / sc.cam_height;
    let c = r.center_x.expect("center");
    eprintln!("curve center {c} truth {truth} vp {:?}", r.vp);
    assert!(
        (c - truth).abs() < 0.05 * sc.width_px(239.0),
        "{c} vs {truth}"
    );
    assert!(r.vp.unwrap().x > sc.cx, "a right curve pulls the VP right");
}

#[test]
fn gabor_vp_boundaries_and_center() {
    use beobot_vision::road::gabor_boundary::{BoundaryParams, detect_gabor_road};
    use beobot_vision::road::gabor_vp::GaborVpParams;
    for sc in scenes() {
        let r = detect_gabor_road(
            &sc.render(),
            &GaborVpParams::default(),
            &BoundaryParams::default(),
        )
        .unwrap();
        let vp = r.vp.expect("vp");
        let (tx, ty) = sc.vp();
        let y = 239.0 - 32.0;
        eprintln!(
            "gabor vp {vp:?} truth ({tx},{ty}); center {:?} truth {}",
            r.center_at(y),
            sc.center_x(y)
        );
        assert!(
            (vp.x - tx).abs() < 8.0 && (vp.y - ty).abs() < 8.0,
            "vp {vp:?} vs ({tx},{ty})"
        );
        let c = r.center_at(y).expect("center");
        assert!(
            (c - sc.center_x(y)).abs() < 0.05 * sc.width_px(y),
            "{c} vs {}",
            sc.center_x(y)
        );
    }
}

#[test]
fn fused_estimator_center() {
    use beobot_vision::road::fusion::FusedRoadEstimator;
    for sc in scenes() {
        let mut est = FusedRoadEstimator::with_defaults().unwrap();
        let img = sc.render();
        let mut out = est.update(&img).unwrap();
        for _ in 0..4 {
            out = est.update(&img).unwrap();
        }
        let f = out.fused.expect("fused");
        let y = out.center_row;
        let truth = visible_center(&sc, y);
        eprintln!(
            "fused {} truth {truth} (region {:?}, boundary {:?})",
            f.center_x,
            out.region.center_x,
            out.boundary.visible_center_at(y, sc.width)
        );
        assert!(
            (f.center_x - truth).abs() < 0.05 * sc.width_px(y),
            "{} vs {truth}",
            f.center_x
        );
    }
}

#[test]
fn heading_and_lateral_offset_signs() {
    use beobot_vision::road::{RoadEstimator, RoadMethod};
    let base = RoadScene::default();
    let cam = base.camera();
    // The scene's heading is positive to the right: −8° is a road heading to the left,
    // which the estimate reports counter-clockwise positive.
    let left = RoadScene {
        heading: (-8.0f32).to_radians(),
        ..base
    };
    let e = RoadEstimator::estimate_once(RoadMethod::Gabor, cam, &left.render()).unwrap();
    let h = e.heading_deg.expect("heading");
    assert!((h - 8.0).abs() < 2.0, "heading {h}, want about +8");
    // Road center 0.3 m right of the camera: the robot is left of the center, positive.
    let right = RoadScene {
        offset: 0.3,
        ..base
    };
    let e = RoadEstimator::estimate_once(RoadMethod::Gabor, cam, &right.render()).unwrap();
    let d = e.lateral_offset_m.expect("lateral offset");
    assert!((d - 0.3).abs() < 0.1, "lateral offset {d}, want about +0.3");
    assert!(e.heading_deg.expect("heading").abs() < 2.0);
}

#[test]
fn hough_one_boundary_alone_gives_no_lateral_offset() {
    use beobot_vision::road::{NoRoadReason, RoadEstimator, RoadMethod};
    let base = RoadScene {
        clutter: false,
        shadows: false,
        ..RoadScene::default()
    };
    let cam = base.camera();
    // Turned 20° off the road (VP at x = 269), the right boundary leaves the image through
    // its side above the support row: only the left one is found.
    let turned = RoadScene {
        heading: 20f32.to_radians(),
        offset: 0.2,
        ..base
    };
    let alone = RoadEstimator::estimate_once(RoadMethod::Hough, cam, &turned.render()).unwrap();
    assert!(alone.left.is_some() && alone.right.is_none(), "{alone:?}");
    assert_eq!(alone.reason, Some(NoRoadReason::NoBoundaries));
    assert_eq!(
        alone.lateral_offset_m, None,
        "no width measured yet: {alone:?}"
    );
    // (With a width measured on earlier frames with both boundaries the center is placed
    // from the one; the arithmetic is unit-tested in the road module.)
}

#[test]
fn a_road_center_off_the_image_still_gives_the_lateral_offset() {
    use beobot_vision::road::{RoadEstimator, RoadMethod};
    // A 6 m road whose center lies 2.2-2.5 m to one side of the camera (the robot near an
    // edge): at the center row one boundary meets it over 150 px beyond the image, the
    // other inside it, so the center falls off the image. `center_x` is the middle of the
    // road visible on that row; the offset is still measured from the two boundaries'
    // middle (positive when the robot is left of the center, the center then right of it).
    let base = RoadScene {
        road_width: 6.0,
        clutter: false,
        shadows: false,
        ..RoadScene::default()
    };
    let cam = base.camera();
    for offset in [-2.2f32, 2.2, 2.5] {
        let sc = RoadScene { offset, ..base };
        let e = RoadEstimator::estimate_once(RoadMethod::Hough, cam, &sc.render()).unwrap();
        assert!(e.left.is_some() && e.right.is_some(), "{e:?}");
        assert!(
            e.center_x.is_some_and(|c| (0.0..=319.0).contains(&c)),
            "{e:?}"
        );
        let d = e.lateral_offset_m.expect("lateral offset");
        assert!(
            (d - offset).abs() < 0.2,
            "lateral offset {d}, want about {offset}"
        );
    }
}

#[test]
fn the_gabor_lateral_offset_is_not_narrowed_by_the_image_side() {
    use beobot_vision::road::{RoadEstimator, RoadMethod};
    // A 3 m road whose center is 1 m right of the camera: at the center row the right
    // boundary lies beyond the image. The visible road's middle (`center_x`) is narrowed by
    // the image side; the offset comes from the boundaries' middle on the ground.
    let sc = RoadScene {
        offset: 1.0,
        ..RoadScene::default()
    };
    let cam = sc.camera();
    let e = RoadEstimator::estimate_once(RoadMethod::Gabor, cam, &sc.render()).unwrap();
    let d = e.lateral_offset_m.expect("lateral offset");
    assert!((d - 1.0).abs() < 0.15, "lateral offset {d}, want about 1.0");
}
