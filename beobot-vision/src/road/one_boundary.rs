//! The Hough recognizer's road center when only one boundary is found: the road width
//! measured on the frames with both, carried over (dissertation 5.2.2.1 tracks the road
//! lines through frames; a boundary leaving through the image side while the robot turns or
//! dodges is the common single-line case on narrow roads between building faces).

use super::{Camera, hough};

/// Frames a road width measured with both boundaries stays in use for frames with one
/// (5 s at the Beobot's 10 Hz: roads change width at intersections and plazas).
pub(super) const ROAD_WIDTH_FRAMES: u32 = 50;
/// Weight of a new width measurement in its running mean.
pub(super) const ROAD_WIDTH_WEIGHT: f32 = 0.2;

/// Where the Hough method's road center came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum CenterFrom {
    /// The midpoint of the two boundaries.
    Boundaries,
    /// One boundary and the road width measured earlier.
    OneBoundary,
    /// One boundary and no measured width: the visible road, from the boundary to the
    /// image side across the VP. Not a measured center either: no lateral offset.
    ImageSide,
    /// Assumed (the robot centered on the road): no lateral offset may be read from it.
    Assumed,
}

/// The Hough method's road center x on row `cy`, and where it came from. The center is
/// that of the road visible on the row, as the region estimator (4.2.1) and a labelled
/// frame measure it: a boundary's crossing of the row is clamped to the image, so a
/// boundary leaving through the image side counts the image edge as the road's visible edge.
///
/// With both boundaries: the middle of their clamped crossings, and the road width across
/// the road is measured (their lateral positions on the ground at that row, times the
/// cosine of the road's angle to the optical axis) into `width`. With one boundary and a
/// width measured within [`ROAD_WIDTH_FRAMES`]: the boundary's ground line shifted by half
/// the width towards the VP side (a boundary leaving through the image side while the robot
/// turns or dodges, 5.2.2.1's single-line case). With one boundary and no width (a single
/// image): the middle of the road visible between the boundary and the image side beyond
/// the VP. Without boundaries: the center of a road the robot drives centered on, whose
/// image through a level camera is the vertical x = VP.x (a ground line at zero lateral
/// offset), so a single image still gets a center (not a measured one).
pub(super) fn hough_center(
    r: &hough::HoughRoad,
    cam: &Camera,
    cy: f32,
    width: &mut Option<(f32, u32)>,
) -> (Option<f32>, CenterFrom) {
    let Some(vp) = r.vp else {
        return (None, CenterFrom::Assumed);
    };
    let cos_psi = ((cam.principal.x - vp.x) / cam.focal_px).atan().cos();
    let ground = |x: f32| cam.lateral_m(x, cy, vp.y);
    let right_edge = cam.width.saturating_sub(1) as f32;
    let visible = |x: f32| x.clamp(0.0, right_edge);
    if let Some((_, age)) = width.as_mut() {
        *age = age.saturating_add(1);
    }
    if width.is_some_and(|(_, age)| age > ROAD_WIDTH_FRAMES) {
        *width = None;
    }
    match (&r.left, &r.right) {
        (Some(l), Some(rt)) => {
            let (xl, xr) = (l.x_at(cy), rt.x_at(cy));
            if let (Some(gl), Some(gr)) = (ground(xl), ground(xr)) {
                let w = (gr - gl) * cos_psi;
                if w.is_finite() && w > 0.0 {
                    let mean = width.map_or(w, |(m, _)| m + ROAD_WIDTH_WEIGHT * (w - m));
                    *width = Some((mean, 0));
                }
            }
            let (vl, vr) = (visible(xl), visible(xr));
            if vl <= vr {
                (Some(0.5 * (vl + vr)), CenterFrom::Boundaries)
            } else {
                // Crossed above the row: no road between them there.
                (Some(vp.x), CenterFrom::Assumed)
            }
        }
        (Some(b), None) | (None, Some(b)) => {
            let measured = width.and_then(|(w, _)| {
                let side = if r.left.is_some() { 1.0 } else { -1.0 };
                let g = ground(b.x_at(cy))? + side * 0.5 * w / cos_psi;
                let dy = cy - vp.y;
                let x = cam.principal.x + g * dy / cam.height_m;
                x.is_finite().then_some(x)
            });
            if let Some(x) = measured {
                return (Some(x), CenterFrom::OneBoundary);
            }
            let x = visible(b.x_at(cy));
            let c = if r.left.is_some() {
                0.5 * (x + right_edge)
            } else {
                0.5 * x
            };
            if c.is_finite() {
                (Some(c), CenterFrom::ImageSide)
            } else {
                (Some(vp.x), CenterFrom::Assumed)
            }
        }
        (None, None) => (Some(vp.x), CenterFrom::Assumed),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::road::lines::{RoadLine, RoadLineParams};
    use nalgebra::Point2;

    fn road(vp: Point2<f32>, left: Option<RoadLine>, right: Option<RoadLine>) -> hough::HoughRoad {
        hough::HoughRoad {
            vp: Some(vp),
            left,
            right,
            lines: Vec::new(),
            center_x: None,
            heading_deg: None,
            segments: 0,
        }
    }

    fn line(vp: Point2<f32>, bottom: Point2<f32>) -> RoadLine {
        let p = RoadLineParams {
            horizon_y: vp.y,
            support_y: vp.y + 20.0,
            ..RoadLineParams::default()
        };
        RoadLine::through(vp, bottom, 320, 240, &p).unwrap()
    }

    #[test]
    fn one_boundary_and_the_measured_width_give_the_center() {
        // f = 300 px, principal point (160, 120), camera 1 m high; the VP straight ahead
        // on row 120. Row 220 is 100 px below it: 1 px there is 1 cm on the ground.
        let cam = Camera::new(320, 240, 300.0, Point2::new(160.0, 120.0), 1.0).unwrap();
        let vp = Point2::new(160.0, 120.0);
        let cy = 220.0;
        // Boundaries 1.5 m left and 2.5 m right: a 4 m road whose center is 0.5 m right.
        let l = line(vp, Point2::new(10.0, 220.0));
        let r = line(vp, Point2::new(410.0, 220.0));
        let mut width = None;
        // The right one crosses the row off the image (x = 410): the visible road is
        // 10 ..= 319, its middle 164.5; the width is measured on the ground.
        let (c, from) = hough_center(&road(vp, Some(l), Some(r)), &cam, cy, &mut width);
        assert_eq!(from, CenterFrom::Boundaries);
        assert!((c.unwrap() - 164.5).abs() < 1e-3);
        assert!((width.unwrap().0 - 4.0).abs() < 1e-4, "{width:?}");
        // The right boundary lost: the center is 2 m right of the left one, as before.
        let (c, from) = hough_center(&road(vp, Some(l), None), &cam, cy, &mut width);
        assert_eq!(from, CenterFrom::OneBoundary);
        assert!((c.unwrap() - 210.0).abs() < 1e-3, "{c:?}");
        // The left one lost instead: 2 m left of the right one.
        let (c, _) = hough_center(&road(vp, None, Some(r)), &cam, cy, &mut width);
        assert!((c.unwrap() - 210.0).abs() < 1e-3, "{c:?}");
        // Without a width (or one older than 5 s of frames) the center is that of the road
        // seen between the boundary and the image side beyond the VP: (10 + 319) / 2 with
        // the left one, (0 + 300) / 2 with a right one crossing row 220 at x = 300.
        let mut none = None;
        let (c, from) = hough_center(&road(vp, Some(l), None), &cam, cy, &mut none);
        assert_eq!(from, CenterFrom::ImageSide);
        assert!((c.unwrap() - 164.5).abs() < 1e-3, "{c:?}");
        let r300 = line(vp, Point2::new(300.0, 220.0));
        let (c, _) = hough_center(&road(vp, None, Some(r300)), &cam, cy, &mut none);
        assert!((c.unwrap() - 150.0).abs() < 1e-3, "{c:?}");
        assert_eq!(none, None);
        for _ in 0..ROAD_WIDTH_FRAMES {
            hough_center(&road(vp, Some(l), None), &cam, cy, &mut width);
        }
        assert_eq!(width, None);
        // Boundaries crossed above the row, or none: the VP's column.
        let (c, from) = hough_center(&road(vp, Some(r300), Some(l)), &cam, cy, &mut none);
        assert_eq!((c, from), (Some(160.0), CenterFrom::Assumed));
        // No boundary: the VP's column.
        let (c, from) = hough_center(&road(vp, None, None), &cam, cy, &mut none);
        assert_eq!((c, from), (Some(160.0), CenterFrom::Assumed));
    }
}
