//! Unit tests of the road-region estimator.
use super::*;

use image::Rgb;

#[test]
fn center_of_a_slanted_road() {
    // Road pixels x in [y−20, y−10] on rows 34..=54 of an 80×60 mask: mid = y − 15;
    // center row 55 → 40.
    let (w, h) = (80u32, 60u32);
    let mask: Vec<bool> = (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as i64, (i / w) as i64);
            x >= y - 20 && x <= y - 10
        })
        .collect();
    let c = road_center(&mask, w, h, &RoadRegionParams::default()).unwrap();
    assert!((c - 40.0).abs() < 1e-4, "{c}");
}

#[test]
fn row_middle_bisects_the_region_past_a_hole() {
    // Rows 34..=54 hold road on x 10..=69 with a car (no road) on x 20..=49: the extent's
    // middle is 39.5 on every row; the mean of the remaining pixels is
    // (sum 10..=19 + sum 50..=69) / 30 = (145 + 1190) / 30 = 44.5.
    let (w, h) = (80u32, 60u32);
    let mask: Vec<bool> = (0..w * h)
        .map(|i| {
            let x = i % w;
            (10..=69).contains(&x) && !(20..=49).contains(&x)
        })
        .collect();
    let p = RoadRegionParams::default();
    let c = road_center(&mask, w, h, &p).unwrap();
    assert!((c - 39.5).abs() < 1e-4, "{c}");
    let mean = RoadRegionParams {
        row_middle: RowMiddle::MeanX,
        ..p
    };
    let c = road_center(&mask, w, h, &mean).unwrap();
    assert!((c - 44.5).abs() < 1e-4, "{c}");
}

#[test]
fn only_the_bottom_share_is_segmented() {
    // A road-colored band across the top third joins the central road in the full frame;
    // with the default share (bottom 18 of 60 rows) the mask holds no pixel above them.
    let img = RgbImage::from_fn(320, 240, |x, y| {
        if y < 80 || (x as f32 - 160.0).abs() < 60.0 {
            Rgb([120, 120, 120])
        } else {
            Rgb([40, 140, 40])
        }
    });
    let p = RoadRegionParams::default();
    let r = RoadRegionEstimator::new(p).update(&img).unwrap();
    let top_rows = (60 - 18) * 80;
    assert!(r.mask[..top_rows].iter().all(|&m| !m));
    assert!(r.mask[top_rows..].iter().any(|&m| m));
    assert!(
        (r.center_x.unwrap() - 159.5).abs() < 2.0,
        "{:?}",
        r.center_x
    );
    let whole = RoadRegionParams {
        segment_share: 1.0,
        ..p
    };
    let r = RoadRegionEstimator::new(whole).update(&img).unwrap();
    assert!(r.mask[..80].iter().all(|&m| m));
    for bad in [0.0, -0.1, 1.5, f32::NAN] {
        let q = RoadRegionParams {
            segment_share: bad,
            ..p
        };
        assert!(q.validate().is_err(), "{bad}");
    }
}

#[test]
fn selection_rules() {
    let p = RoadRegionParams::default();
    let means = [
        [100.0, 100.0, 100.0],
        [110.0, 160.0, 100.0],
        [0.0, 200.0, 0.0],
    ];
    let sizes = [500, 300, 50];
    // No color: most frequent candidate.
    assert_eq!(
        select_road_segment(&[(1, 9), (0, 3)], &means, &sizes, None, &p),
        Some((1, means[1], false))
    );
    // Closest color among regions ≥ 100 px: label 0 (label 2 is too small).
    let road = Some([95.0, 95.0, 95.0]);
    assert_eq!(
        select_road_segment(&[(2, 9), (1, 5), (0, 3)], &means, &sizes, road, &p),
        Some((0, means[0], false))
    );
    // Single candidate with low green: blended 80/20 and rejected.
    let r = select_road_segment(&[(0, 9)], &means, &sizes, road, &p).unwrap();
    assert_eq!(r.0, 0);
    assert!(r.2);
    assert!((r.1[0] - 96.0).abs() < 1e-4);
    // Single candidate, close and green > 150: accepted.
    let r =
        select_road_segment(&[(1, 9)], &means, &sizes, Some([100.0, 150.0, 100.0]), &p).unwrap();
    assert_eq!(r, (1, means[1], false));
}

#[test]
fn estimator_finds_a_central_road() {
    // Grey trapezoid road on green, 320×240.
    let img = RgbImage::from_fn(320, 240, |x, y| {
        let half = 20.0 + (y as f32 - 100.0).max(0.0) * 0.8;
        if y > 100 && (x as f32 - 160.0).abs() < half {
            Rgb([120, 120, 120])
        } else {
            Rgb([40, 140, 40])
        }
    });
    let mut est = RoadRegionEstimator::new(RoadRegionParams::default());
    let r = est.update(&img).unwrap();
    assert!(
        (r.center_x.unwrap() - 159.5).abs() < 2.0,
        "{:?}",
        r.center_x
    );
    assert!((r.region_color[1] - 120.0).abs() < 5.0);
    assert_eq!(r.window, WindowMode::Fixed);
    assert!(est.update(&RgbImage::new(0, 0)).is_err());
}
