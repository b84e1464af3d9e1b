//! Shared helpers for the beobot benchmarks.

use beobot_vision::VisionError;
use image::GrayImage;

/// Parameters of [`canny`], imageproc's Canny that the road benchmark compares our
/// OpenCV-semantics `canny_sobel` against.
///
/// The Beobot code runs OpenCV's Canny with a 7×7 aperture and L1-norm gradient thresholds 19600 / 7840
/// (dissertation 5.2.2.1; OpenCV's Sobel). A 7×7 OpenCV Sobel gives 640·h on an unblurred step of height h, so
/// those thresholds accept steps of h ≥ 30.6 (seed) and h ≥ 12.3 (hysteresis). imageproc
/// first blurs with sigma 1.4 (peak slope h / (√(2π)·1.4) = 0.285·h per pixel) and its 3×3
/// Sobel has gain 8, i.e. 2.28·h: the same steps give the defaults 70 / 28.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CannyParams {
    /// Hysteresis low threshold (imageproc gradient units, 0 ..= 1140.4). Default 28
    /// (= 0.4 × high, as in INVT's BeoRoadFinder).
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
/// use beobot_benches::{canny, CannyParams};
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
    fn zero_low_threshold_does_not_walk_off_the_image() {
        // imageproc's hysteresis walked off the image with a zero low threshold.
        let step = GrayImage::from_fn(12, 12, |x, _| image::Luma([if x < 6 { 0 } else { 200 }]));
        let p = CannyParams {
            low: 0.0,
            high: 0.0,
        };
        assert!(canny(&step, &p).is_ok());
    }
}
