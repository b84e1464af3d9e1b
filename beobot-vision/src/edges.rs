//! Canny edge maps and probabilistic Hough line segments, the first two stages of the
//! contour-based road recognizer (dissertation 5.2.2.1).
//!
//! [`canny_sobel`] is our OpenCV-semantics Canny (aperture 7, L1 thresholds 19600 / 7840 as
//! in BeoRoadFinder), used by the road pipeline; it is several times faster than imageproc's.
//! [`canny`] wraps `imageproc::edges::canny` (Gaussian sigma 1.4, 3×3 Sobel, L2 magnitude) and
//! turns the inputs on which imageproc 0.27 panics (0×0 image, low > high) into typed errors.
//! [`hough_segments`] is our own port of OpenCV's `HoughLinesP` (Matas et al. 2000), which
//! imageproc does not offer: random point order from a fixed seed, votes over all angles, a
//! walk along the winning line with a gap tolerance, and un-voting of accepted pixels.
//!
//! Coordinates: x to the right, y down, pixel centers at integer coordinates.

use image::GrayImage;
use nalgebra::Point2;

use crate::VisionError;

mod hough;
mod sobel_canny;
#[cfg(test)]
use hough::splitmix;
pub use hough::{HoughScratch, HoughSegmentParams, hough_segments, hough_segments_with};
pub use sobel_canny::{CannyScratch, SobelCannyParams, canny_sobel, canny_sobel_with};

/// Parameters of [`canny`].
///
/// The Beobot code runs OpenCV's Canny with a 7×7 aperture and L1 thresholds 19600 / 7840
/// (dissertation 5.2.2.1; OpenCV's Sobel). A 7×7 OpenCV Sobel gives 640·h on an unblurred step of height h, so
/// those thresholds accept steps of h ≥ 30.6 (seed) and h ≥ 12.3 (hysteresis). imageproc
/// first blurs with sigma 1.4 (peak slope h / (√(2π)·1.4) = 0.285·h per pixel) and its 3×3
/// Sobel has gain 8, i.e. 2.28·h: the same steps give the defaults 70 / 28.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct CannyParams {
    /// Hysteresis low threshold (imageproc gradient units, 0 ..= 1140.4). Default 28
    /// (= 0.4 × high, as in BeoRoadFinder).
    pub low: f32,
    /// Hysteresis high threshold (seed pixels). Default 70 (see the type docs).
    pub high: f32,
}

impl Default for CannyParams {
    fn default() -> Self {
        Self {
            low: 28.0,
            high: 70.0,
        }
    }
}

/// Canny edge map (255 = edge, 0 = background) of a grey image.
///
/// # Errors
/// [`VisionError::EmptyImage`] for a zero-sized image; [`VisionError::InvalidParameter`] when a
/// threshold is negative or not finite, or `low > high`. Thresholds of 0 act as the smallest
/// positive value (a pixel of zero gradient is never an edge).
///
/// # Example
/// ```
/// use beobot_vision::edges::{canny, CannyParams};
/// let img = image::GrayImage::from_fn(32, 32, |x, _| image::Luma([if x < 16 { 0 } else { 200 }]));
/// let e = canny(&img, &CannyParams::default()).unwrap();
/// assert!(e.get_pixel(15, 16)[0] == 255 || e.get_pixel(16, 16)[0] == 255);
/// assert_eq!(e.get_pixel(4, 16)[0], 0);
/// ```
pub fn canny(image: &GrayImage, params: &CannyParams) -> Result<GrayImage, VisionError> {
    let (w, h) = image.dimensions();
    if w == 0 || h == 0 {
        return Err(VisionError::EmptyImage {
            width: w,
            height: h,
        });
    }
    if !(params.low.is_finite() && params.high.is_finite()) || params.low < 0.0 {
        return Err(VisionError::InvalidParameter {
            name: "low",
            reason: "thresholds must be finite and non-negative".into(),
        });
    }
    if params.low > params.high {
        return Err(VisionError::InvalidParameter {
            name: "low",
            reason: format!("low {} exceeds high {}", params.low, params.high),
        });
    }
    if w < 3 || h < 3 {
        // Non-maximum suppression needs a 3×3 neighbourhood: nothing can be an edge.
        return Ok(GrayImage::new(w, h));
    }
    // imageproc's hysteresis follows neighbours down to the border pixels (magnitude 0) when
    // low is 0 and then steps off the image (a panic); a zero magnitude is no edge anyway.
    let low = params.low.max(f32::MIN_POSITIVE);
    let high = params.high.max(low);
    Ok(imageproc::edges::canny(image, low, high))
}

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
    fn canny_rejects_degenerate_input() {
        let img = GrayImage::new(0, 0);
        assert!(matches!(
            canny(&img, &CannyParams::default()),
            Err(VisionError::EmptyImage { .. })
        ));
        let img = GrayImage::new(8, 8);
        let p = CannyParams {
            low: 10.0,
            high: 5.0,
        };
        assert!(matches!(
            canny(&img, &p),
            Err(VisionError::InvalidParameter { .. })
        ));
        assert_eq!(
            canny(&GrayImage::new(2, 9), &CannyParams::default()).unwrap(),
            GrayImage::new(2, 9)
        );
    }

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
            let e = match canny(&img, &CannyParams::default()) {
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
