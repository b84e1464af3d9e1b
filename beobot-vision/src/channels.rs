//! Low-level channels of the INVT saliency model (Itti, Koch & Niebur 1998; the iLab Neuromorphic Vision Toolkit): intensity,
//! red-green / blue-yellow opponency (INVT `getRGBY`, what Beobot ran; our choice over the 1998 paper's formula) and
//! flicker.

use image::{GrayImage, RgbImage};

use crate::VisionError;
use crate::pyramid::FloatImage;

/// Luminance threshold of [`rgby_opponency`] used by Beobot: 25.5, 10% of 255
/// (the Beobot's BeobotBrainMT module).
pub const BEOBOT_LUMINANCE_THRESHOLD: f32 = 25.5;

fn check_rgb(img: &RgbImage) -> Result<(), VisionError> {
    if img.width() == 0 || img.height() == 0 {
        return Err(VisionError::EmptyImage {
            width: img.width(),
            height: img.height(),
        });
    }
    Ok(())
}

/// Intensity `(r + g + b) / 3` in `[0, 255]` (INVT `luminance`, Itti et al. 1998).
///
/// # Errors
/// [`VisionError::EmptyImage`] for a 0-size image.
///
/// # Example
/// ```
/// let img = image::RgbImage::from_pixel(1, 1, image::Rgb([30, 60, 90]));
/// let i = beobot_vision::channels::intensity(&img).unwrap();
/// assert_eq!(i.get_pixel(0, 0)[0], 60.0);
/// ```
pub fn intensity(img: &RgbImage) -> Result<FloatImage, VisionError> {
    check_rgb(img)?;
    let data = img
        .as_raw()
        .chunks_exact(3)
        .map(|p| (f32::from(p[0]) + f32::from(p[1]) + f32::from(p[2])) / 3.0)
        .collect();
    Ok(FloatImage::from_raw(img.width(), img.height(), data).expect("size"))
}

/// Intensity `(r + g + b) / 3` rounded to a byte: the "luminance of the 320×240 image" that
/// BeoRoadFinder hands to Canny (dissertation 5.2.2.1), for the grey-image entry points such as
/// [`recognize_road`](crate::road_tracker::recognize_road). An empty image gives an empty one.
///
/// # Example
/// ```
/// let img = image::RgbImage::from_pixel(1, 1, image::Rgb([30, 60, 91]));
/// assert_eq!(beobot_vision::channels::intensity_u8(&img).get_pixel(0, 0)[0], 60);
/// ```
#[must_use]
pub fn intensity_u8(img: &RgbImage) -> GrayImage {
    let data = img
        .as_raw()
        .chunks_exact(3)
        .map(|p| ((u16::from(p[0]) + u16::from(p[1]) + u16::from(p[2]) + 1) / 3) as u8)
        .collect();
    GrayImage::from_raw(img.width(), img.height(), data).expect("size")
}

/// Red-green and blue-yellow opponency maps `(RG, BY)` of INVT `getRGBY`
/// (Itti, Koch & Niebur 1998): with `lum = r + g + b`, pixels with `lum < 3 * threshold` give 0;
/// otherwise r, g, b are scaled by `255 / lum`, `red = r - (g + b)/2`, `green = g - (r + b)/2`,
/// `blue = b - (r + g)/2`, `yellow = -2 (blue + |r - g|)`, each clamped to `[0, 255]`, and
/// `RG = red - green`, `BY = blue - yellow`.
///
/// # Errors
/// [`VisionError::EmptyImage`]; [`VisionError::InvalidParameter`] for a negative or
/// non-finite threshold.
///
/// # Example
/// ```
/// use beobot_vision::channels::{rgby_opponency, BEOBOT_LUMINANCE_THRESHOLD};
/// let red = image::RgbImage::from_pixel(1, 1, image::Rgb([255, 0, 0]));
/// let (rg, by) = rgby_opponency(&red, BEOBOT_LUMINANCE_THRESHOLD).unwrap();
/// assert_eq!((rg.get_pixel(0, 0)[0], by.get_pixel(0, 0)[0]), (255.0, 0.0));
/// ```
pub fn rgby_opponency(
    img: &RgbImage,
    threshold: f32,
) -> Result<(FloatImage, FloatImage), VisionError> {
    check_rgb(img)?;
    if !(threshold.is_finite() && threshold >= 0.0) {
        return Err(VisionError::InvalidParameter {
            name: "threshold",
            reason: format!("must be finite and >= 0, got {threshold}"),
        });
    }
    let n = img.width() as usize * img.height() as usize;
    let (mut rg, mut by) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for p in img.as_raw().chunks_exact(3) {
        let (a, b) = rgby_pixel(f32::from(p[0]), f32::from(p[1]), f32::from(p[2]), threshold);
        rg.push(a);
        by.push(b);
    }
    let mk = |d| FloatImage::from_raw(img.width(), img.height(), d).expect("size");
    Ok((mk(rg), mk(by)))
}

#[inline]
pub(crate) fn rgby_pixel(r: f32, g: f32, b: f32, threshold: f32) -> (f32, f32) {
    let lum = r + g + b;
    // Computed for every pixel and discarded for dark ones (where `255 / lum` may be
    // infinite): no branch, so the pixel loops vectorise.
    let s = 255.0 / lum;
    let (r, g, b) = (r * s, g * s, b * s);
    let red = (r - (g + b) * 0.5).clamp(0.0, 255.0);
    let green = (g - (r + b) * 0.5).clamp(0.0, 255.0);
    let blue0 = b - (r + g) * 0.5;
    let yellow = (-2.0 * (blue0 + (r - g).abs())).clamp(0.0, 255.0);
    let blue = blue0.clamp(0.0, 255.0);
    let dark = (lum < 3.0 * threshold) | (lum <= 0.0);
    if dark {
        (0.0, 0.0)
    } else {
        (red - green, blue - yellow)
    }
}

/// Flicker: `|current - previous|` of two consecutive intensity frames (INVT flicker
/// channel, the 16th sub-channel of the distributed benchmark, dissertation 2.5.2.2).
///
/// # Errors
/// [`VisionError::SizeMismatch`] when the frames differ in size, [`VisionError::EmptyImage`].
///
/// # Example
/// ```
/// use beobot_vision::pyramid::FloatImage;
/// let a = FloatImage::from_raw(2, 1, vec![10.0, 5.0]).unwrap();
/// let b = FloatImage::from_raw(2, 1, vec![4.0, 9.0]).unwrap();
/// assert_eq!(beobot_vision::channels::flicker(&a, &b).unwrap().into_raw(), vec![6.0, 4.0]);
/// ```
pub fn flicker(previous: &FloatImage, current: &FloatImage) -> Result<FloatImage, VisionError> {
    if previous.dimensions() != current.dimensions() {
        return Err(VisionError::SizeMismatch {
            expected: previous.dimensions(),
            actual: current.dimensions(),
        });
    }
    if current.width() == 0 || current.height() == 0 {
        return Err(VisionError::EmptyImage {
            width: current.width(),
            height: current.height(),
        });
    }
    let data = previous
        .as_raw()
        .iter()
        .zip(current.as_raw())
        .map(|(a, b)| (b - a).abs())
        .collect();
    Ok(FloatImage::from_raw(current.width(), current.height(), data).expect("size"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgb;

    #[test]
    fn intensity_u8_rounds_the_mean() {
        for (r, g, b) in [
            (0u8, 0u8, 0u8),
            (255, 255, 255),
            (1, 0, 0),
            (1, 1, 0),
            (255, 255, 254),
        ] {
            let img = RgbImage::from_pixel(2, 1, Rgb([r, g, b]));
            let mean = (f32::from(r) + f32::from(g) + f32::from(b)) / 3.0;
            assert_eq!(
                f32::from(intensity_u8(&img).get_pixel(1, 0)[0]),
                mean.round()
            );
        }
        assert_eq!(intensity_u8(&RgbImage::new(0, 3)).dimensions(), (0, 3));
    }

    fn px(r: u8, g: u8, b: u8) -> (f32, f32) {
        let img = RgbImage::from_pixel(1, 1, Rgb([r, g, b]));
        let (rg, by) = rgby_opponency(&img, BEOBOT_LUMINANCE_THRESHOLD).unwrap();
        (rg.get_pixel(0, 0)[0], by.get_pixel(0, 0)[0])
    }

    #[test]
    fn pure_colors() {
        // Red: r = 255 -> red 255, green 0 (clamped -255), blue 0 (clamped), yellow
        // -2(-127.5 + 255) < 0 -> 0: RG = 255, BY = 0.
        assert_eq!(px(255, 0, 0), (255.0, 0.0));
        // Green: RG = 0 - 255 = -255, BY = 0 - 0.
        assert_eq!(px(0, 255, 0), (-255.0, 0.0));
        // Blue: blue = 255, yellow = -2(255 + 0) -> 0: BY = 255, RG = 0.
        assert_eq!(px(0, 0, 255), (0.0, 255.0));
        // Yellow (255,255,0): scaled to (127.5,127.5,0); red = green = 63.75 -> RG 0;
        // blue0 = -127.5, yellow = -2(-127.5 + 0) = 255: BY = 0 - 255.
        assert_eq!(px(255, 255, 0), (0.0, -255.0));
        // Grey: all terms 0.
        assert_eq!(px(128, 128, 128), (0.0, 0.0));
        // Black with no threshold: lum = 0, where 255 / lum is infinite: still zero.
        let black = RgbImage::from_pixel(1, 1, Rgb([0, 0, 0]));
        let (rg, by) = rgby_opponency(&black, 0.0).unwrap();
        assert_eq!((rg.get_pixel(0, 0)[0], by.get_pixel(0, 0)[0]), (0.0, 0.0));
        // Too dark: lum = 75 < 76.5 -> zero even though it is pure red.
        assert_eq!(px(75, 0, 0), (0.0, 0.0));
        assert_eq!(px(77, 0, 0), (255.0, 0.0));
    }

    #[test]
    fn errors() {
        let e = RgbImage::new(0, 5);
        assert!(matches!(intensity(&e), Err(VisionError::EmptyImage { .. })));
        assert!(rgby_opponency(&RgbImage::new(1, 1), f32::NAN).is_err());
        assert!(matches!(
            flicker(&FloatImage::new(2, 2), &FloatImage::new(2, 3)),
            Err(VisionError::SizeMismatch { .. })
        ));
    }
}
