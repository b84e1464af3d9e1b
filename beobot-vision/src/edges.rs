//! Canny edge maps and probabilistic Hough line segments, the first two stages of the
//! contour-based road recognizer (dissertation 5.2.2.1).
//!
//! [`canny_sobel`] is our OpenCV-semantics Canny (aperture 7, thresholds 19600 / 7840 on the L1-norm gradient as
//! in INVT's BeoRoadFinder), used by the road pipeline; it is several times faster than imageproc's.
//! [`hough_segments`] is our own port of OpenCV's `HoughLinesP` (Matas et al. 2000), which
//! imageproc does not offer: random point order from a fixed seed, votes over all angles, a
//! walk along the winning line with a gap tolerance, and un-voting of accepted pixels.
//!
//! Coordinates: x to the right, y down, pixel centers at integer coordinates.
//!
//! ```
//! use beobot_vision::edges::{HoughSegmentParams, SobelCannyParams, canny_sobel, hough_segments};
//! use image::GrayImage;
//!
//! // A dark left half and a bright right half: one vertical edge at x = 40.
//! let img = GrayImage::from_fn(80, 60, |x, _| image::Luma([if x < 40 { 30 } else { 200 }]));
//! let edges = canny_sobel(&img, &SobelCannyParams::default())?;
//! let segments = hough_segments(&edges, &HoughSegmentParams::default())?;
//! let s = segments.first().expect("the edge is a segment");
//! assert!((s.p0.x - s.p1.x).abs() <= 1.0 && (s.p0.y - s.p1.y).abs() > 30.0, "{s:?}");
//! assert!((s.p0.x - 39.5).abs() <= 1.0, "{s:?}");
//! # Ok::<(), beobot_vision::VisionError>(())
//! ```

use nalgebra::Point2;

mod hough;
mod sobel_canny;
#[cfg(test)]
use hough::splitmix;
pub use hough::{HoughScratch, HoughSegmentParams, hough_segments, hough_segments_with};
pub use sobel_canny::{CannyScratch, SobelCannyParams, canny_sobel, canny_sobel_with};

/// A line segment between two image points (pixels).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LineSegment {
    /// First end point (pixels).
    pub p0: Point2<f32>,
    /// Second end point (pixels).
    pub p1: Point2<f32>,
}

impl LineSegment {
    /// Segment from end-point coordinates in pixels.
    #[must_use]
    pub fn new(x0: f32, y0: f32, x1: f32, y1: f32) -> Self {
        Self {
            p0: Point2::new(x0, y0),
            p1: Point2::new(x1, y1),
        }
    }

    /// Euclidean length in pixels.
    #[must_use]
    pub fn length(&self) -> f32 {
        (self.p1 - self.p0).norm()
    }

    /// Direction angle in degrees in (-180, 180], measured from +x towards +y (image down).
    #[must_use]
    pub fn angle_deg(&self) -> f32 {
        let d = self.p1 - self.p0;
        d.y.atan2(d.x).to_degrees()
    }

    /// The end point with the larger y (lower in the image) first.
    #[must_use]
    pub fn lower_first(&self) -> (Point2<f32>, Point2<f32>) {
        if self.p0.y >= self.p1.y {
            (self.p0, self.p1)
        } else {
            (self.p1, self.p0)
        }
    }

    /// x where the segment's supporting line crosses the row `y`; `None` for a horizontal
    /// segment.
    #[must_use]
    pub fn x_at_y(&self, y: f32) -> Option<f32> {
        let d = self.p1 - self.p0;
        if d.y.abs() < 1e-6 {
            return None;
        }
        Some(self.p0.x + (y - self.p0.y) * d.x / d.y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segment_geometry() {
        let s = LineSegment::new(0.0, 10.0, 10.0, 0.0);
        assert_eq!(s.x_at_y(5.0), Some(5.0));
        assert_eq!(s.angle_deg(), -45.0);
        assert_eq!(LineSegment::new(0.0, 1.0, 5.0, 1.0).x_at_y(3.0), None);
    }
}

#[cfg(test)]
mod proptests {
    use super::*;
    use crate::VisionError;
    use image::GrayImage;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        /// Scratch buffers reused across images of changing size and parameters never leak
        /// state: every call equals a fresh one.
        #[test]
        fn reused_scratch_matches_fresh(
            frames in proptest::collection::vec((1u32..40, 1u32..40, 0usize..3, any::<bool>(), any::<u64>()), 1..5),
        ) {
            let (mut cs, mut hs) = (CannyScratch::default(), HoughScratch::default());
            for (w, h, ap, l2, seed) in frames {
                let mut s = seed;
                let img = GrayImage::from_fn(w, h, |x, _| image::Luma([if x < w / 2 { 20 } else { 200 } ^ (splitmix(&mut s) & 31) as u8]));
                let cp = SobelCannyParams { aperture: [3, 5, 7][ap], l2, low: 100.0, high: 300.0 };
                let e = canny_sobel_with(&img, &cp, &mut cs).unwrap();
                prop_assert_eq!(&e, &canny_sobel(&img, &cp).unwrap());
                let hp = HoughSegmentParams { threshold: 3, theta: if l2 { 0.05 } else { 0.02 }, ..Default::default() };
                prop_assert_eq!(hough_segments_with(&e, &hp, &mut hs).unwrap(), hough_segments(&e, &hp).unwrap());
            }
        }

        #[test]
        fn no_panic_any_size(w in 0u32..24, h in 0u32..24, seed in any::<u64>()) {
            let mut s = seed;
            let img = GrayImage::from_fn(w, h, |_, _| image::Luma([(splitmix(&mut s) & 255) as u8]));
            let e = match canny_sobel(&img, &SobelCannyParams::default()) {
                Ok(e) => e,
                Err(VisionError::EmptyImage { .. }) => { prop_assert!(w == 0 || h == 0); img.clone() }
                Err(e) => return Err(TestCaseError::fail(e.to_string())),
            };
            prop_assert_eq!(e.dimensions(), (w, h));
            let segs = hough_segments(&e, &HoughSegmentParams::default()).unwrap();
            for sg in segs {
                prop_assert!(sg.p0.x >= 0.0 && sg.p0.x < w as f32 && sg.p1.y < h as f32);
            }
        }
    }
}
