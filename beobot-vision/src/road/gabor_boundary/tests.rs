//! Unit tests of the Gabor boundaries and the Gabor road recognizer.
use super::*;

/// The work image keeps `work_width` where it fits the pixel cap, and is narrowed (not
/// refused) where a square or portrait frame at 640 columns would not: 640x640 holds
/// 409,600 > 307,200 pixels, so a square frame runs at 554x554.
#[test]
fn work_size_narrows_to_the_pixel_cap() {
    assert_eq!(work_size(320, 240, 160), (160, 120));
    assert_eq!(work_size(100, 80, 160), (100, 80));
    assert_eq!(work_size(1280, 960, 640), (640, 480));
    assert_eq!(work_size(1000, 1000, 640), (554, 554));
    let (ww, wh) = work_size(1000, 4000, 640);
    assert!(u64::from(ww) * u64::from(wh) <= crate::road::gabor_vp::MAX_WORK_PIXELS as u64);
    assert!(ww >= 270 && wh == ww * 4, "{ww}x{wh}");
    let mut t = GaborRoadTracker::new(
        GaborVpParams {
            work_width: 640,
            ..GaborVpParams::default()
        },
        BoundaryParams::default(),
    );
    let square = RgbImage::from_fn(700, 700, |x, y| {
        image::Rgb([(x % 256) as u8, (y % 256) as u8, 60])
    });
    assert!(t.update(&square).is_ok());
}

#[test]
fn visible_center_clamps_the_boundaries_to_the_image() {
    let vp = Point2::new(160.0, 100.0);
    let road = |l: Point2<f32>, r: Point2<f32>| GaborRoad {
        vp: Some(vp),
        left: Some([vp, l]),
        right: Some([vp, r]),
        center_x: None,
        road_color: None,
    };
    // Left boundary reaches x = −140 at row 200 (off the image), right x = 260: the
    // extrapolated middle is 60, the visible road 0..=260 has its middle at 130.
    let r = road(Point2::new(-140.0, 200.0), Point2::new(260.0, 200.0));
    assert!((r.center_at(200.0).unwrap() - 60.0).abs() < 1e-4);
    assert!((r.visible_center_at(200.0, 320).unwrap() - 130.0).abs() < 1e-4);
    // Inside the image both agree; a boundary missing or crossed above the row: none.
    let r = road(Point2::new(100.0, 200.0), Point2::new(240.0, 200.0));
    assert!((r.visible_center_at(200.0, 320).unwrap() - 170.0).abs() < 1e-4);
    let crossed = road(Point2::new(200.0, 200.0), Point2::new(120.0, 200.0));
    assert_eq!(crossed.visible_center_at(200.0, 320), None);
    assert_eq!(r.visible_center_at(200.0, 0), None);
    let one = GaborRoad { right: None, ..r };
    assert_eq!(one.visible_center_at(200.0, 320), None);
}

#[test]
fn ray_geometry() {
    let vp = Point2::new(80.0, 40.0);
    let e = ray_end(vp, 90.0, 160.0, 120.0);
    assert!((e.x - 80.0).abs() < 1e-4 && (e.y - 119.0).abs() < 1e-4);
    // 135°: down-left at slope 1 → reaches x = 0 at y = 120 > 119, so the bottom row first
    // at x = 80 − 79 = 1.
    let e = ray_end(vp, 135.0, 160.0, 120.0);
    assert!((e.x - 1.0).abs() < 1e-3 && (e.y - 119.0).abs() < 1e-3);
    let r = BoundaryRay {
        angle_deg: 45.0,
        grvs: 0.0,
        cd: 0.0,
        end: e,
    };
    assert!((r.x_at(vp, 50.0) - 90.0).abs() < 1e-4);
}

/// Eq. 4.5's road term with the seeded road color: road (100,100,100) in 70°..110°, a
/// strip A = (160,100,100) in 110°..130° on the left and B = (160,100,190) beyond. On a
/// flat field the score order is CD's. Without a road term the A|B edge at 130° wins
/// (diff 90 against 60); with the road color of the fan below the VP, CD(130°) =
/// 90 − diff(road, A) = 30 < CD(110°) = 60 − 0, so the road's own edge at 110° wins.
/// A flat orientation field (GRVS equal for all rays): only the colors decide.
fn flat_field(w: u32, h: u32) -> OrientationField {
    let n = (w * h) as usize;
    OrientationField {
        width: w,
        height: h,
        direction: vec![0.0; n],
        confidence: vec![1.0; n],
        argmax: vec![0; n],
        strength: vec![10.0; n],
    }
}

/// Three colors in wedges around `vp`: `colors[0]` below the angle `at[0]` (degrees from
/// the +x axis, y down), `colors[1]` up to `at[1]`, `colors[2]` beyond.
fn three_wedges(w: u32, h: u32, vp: Point2<f32>, at: [f32; 2], colors: [[u8; 3]; 3]) -> RgbImage {
    RgbImage::from_fn(w, h, |x, y| {
        let a = (y as f32 - vp.y).atan2(x as f32 - vp.x).to_degrees();
        let k = usize::from(a >= at[0]) + usize::from(a >= at[1]);
        image::Rgb(colors[k])
    })
}

#[test]
fn seeded_road_color_prefers_the_road_edge() {
    let (w, h) = (160u32, 120u32);
    let vp = Point2::new(80.0, 20.0);
    let rgb = three_wedges(
        w,
        h,
        vp,
        [110.0, 130.0],
        [[100, 100, 100], [160, 100, 100], [160, 100, 190]],
    );
    let field = flat_field(w, h);
    let none = BoundaryParams {
        seed_fan_deg: 0.0,
        ..BoundaryParams::default()
    };
    let b = find_boundaries(&field, &rgb, vp, None, &none);
    assert_eq!(b.left.unwrap().angle_deg, 130.0);
    let b = find_boundaries(&field, &rgb, vp, None, &BoundaryParams::default());
    assert_eq!(b.left.unwrap().angle_deg, 110.0);
    assert!((b.left.unwrap().cd - 60.0).abs() < 0.5, "{:?}", b.left);
    // A known road color replaces the seed.
    let b = find_boundaries(&field, &rgb, vp, Some([160.0, 100.0, 100.0]), &none);
    assert_eq!(b.left.unwrap().angle_deg, 130.0);
}

/// A street's left side: road (100 grey) up to the kerb at 115°, a sidewalk almost as
/// grey (112) up to 140°, a brown wall beyond. On a flat field CD alone decides. The
/// kerb's CD is diff(road, sidewalk) = 12·√3 ≈ 20.8; the sidewalk's outer edge has the
/// larger step, diff(sidewalk, wall) ≈ 80.9, less the road term diff(road, sidewalk) ≈
/// 20.8 (the sidewalk is nearly road-colored), CD ≈ 60: the best ray is the outer edge.
/// With `first_edge_share` 0.3 the kerb (20.8 ≥ 0.3 × 60, a local maximum, the first
/// going out from the vertical) is the boundary.
#[test]
fn first_edge_share_takes_the_kerb_before_the_sidewalk_edge() {
    let (w, h) = (160u32, 120u32);
    let vp = Point2::new(80.0, 20.0);
    let rgb = three_wedges(
        w,
        h,
        vp,
        [115.0, 140.0],
        [[100, 100, 100], [112, 112, 112], [170, 90, 60]],
    );
    let field = flat_field(w, h);
    let strongest = find_boundaries(&field, &rgb, vp, None, &BoundaryParams::default());
    let l = strongest.left.unwrap();
    assert_eq!(l.angle_deg, 140.0, "{l:?}");
    assert!((l.cd - 60.1).abs() < 2.0, "{l:?}");
    let first = BoundaryParams {
        first_edge_share: 0.3,
        ..BoundaryParams::default()
    };
    let l = find_boundaries(&field, &rgb, vp, None, &first)
        .left
        .unwrap();
    assert_eq!(l.angle_deg, 115.0, "{l:?}");
    assert!((l.cd - 20.8).abs() < 1.0, "{l:?}");
    // Half the best is more than the kerb's step: the outer edge again.
    let half = BoundaryParams {
        first_edge_share: 0.5,
        ..BoundaryParams::default()
    };
    let l = find_boundaries(&field, &rgb, vp, None, &half).left.unwrap();
    assert_eq!(l.angle_deg, 140.0, "{l:?}");
}

/// The first-edge choice: the nearest local maximum above the share, the best without a
/// positive score, nothing without rays.
#[test]
fn pick_boundary_rules() {
    let ray = |a: f32| BoundaryRay {
        angle_deg: a,
        grvs: 1.0,
        cd: 0.0,
        end: Point2::new(0.0, 0.0),
    };
    let rays: Vec<(f32, BoundaryRay)> = [(1.0, 95.0), (3.0, 100.0), (2.0, 105.0), (9.0, 110.0)]
        .iter()
        .map(|&(s, a)| (s, ray(a)))
        .collect();
    assert_eq!(pick_boundary(&rays, 1.0).unwrap().angle_deg, 110.0);
    assert_eq!(pick_boundary(&rays, 0.3).unwrap().angle_deg, 100.0);
    assert_eq!(pick_boundary(&rays, 0.4).unwrap().angle_deg, 110.0);
    assert_eq!(pick_boundary(&rays, 0.0).unwrap().angle_deg, 100.0);
    let negative: Vec<(f32, BoundaryRay)> = [(-3.0, 95.0), (-1.0, 100.0)]
        .iter()
        .map(|&(s, a)| (s, ray(a)))
        .collect();
    assert_eq!(pick_boundary(&negative, 0.3).unwrap().angle_deg, 100.0);
    assert!(pick_boundary(&[], 0.3).is_none());
}

#[test]
fn color_difference_picks_the_color_edge() {
    // Flat field (GRVS equal for all rays) and a grey wedge between 60° and 120°.
    let (w, h) = (160u32, 120u32);
    let vp = Point2::new(80.0, 20.0);
    let rgb = RgbImage::from_fn(w, h, |x, y| {
        let a = (y as f32 - vp.y).atan2(x as f32 - vp.x).to_degrees();
        if y as f32 > vp.y && (60.0..120.0).contains(&a) {
            image::Rgb([120, 120, 120])
        } else {
            image::Rgb([40, 110, 30])
        }
    });
    let field = flat_field(w, h);
    let b = find_boundaries(&field, &rgb, vp, None, &BoundaryParams::default());
    assert_eq!(b.left.unwrap().angle_deg, 120.0);
    assert_eq!(b.right.unwrap().angle_deg, 60.0);
    let c = b.road_color.unwrap();
    assert!((c[0] - 120.0).abs() < 1.0);
}
