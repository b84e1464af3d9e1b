//! Image operations shared by the algorithms and the per-frame pipeline: resizing to a work
//! size, the mapping of work-image coordinates back to input pixels, and gray/float
//! conversions.
//!
//! Pixel centers lie on integer coordinates. A work image of `W_work` columns made from an
//! input of `W_in` columns covers the same field of view, so a work-image point maps back by
//! `x_in = (x_work + 0.5)·W_in/W_work − 0.5` (and likewise for rows); a box edge, which lies
//! between pixels, maps by `x_in = x_work·W_in/W_work` ([`PixelMap`]).
//!
//! ```
//! use beobot_vision::imageops::{PixelMap, fit_rgb, size_for_width};
//! let frame = image::RgbImage::new(640, 480);
//! let (w, h) = size_for_width(640, 480, 320);
//! let work = fit_rgb(&frame, w, h).unwrap(); // 2×2 block means
//! let map = PixelMap::new((w, h), frame.dimensions()).unwrap();
//! assert_eq!(work.dimensions(), (320, 240));
//! assert_eq!(map.x(0.0), 0.5); // work pixel 0 covers input pixels 0 and 1
//! assert_eq!(map.bbox([10, 20, 30, 40]), [20.0, 40.0, 60.0, 80.0]);
//! ```

use image::RgbImage;
use nalgebra::Point2;

use crate::VisionError;

pub use crate::channels::intensity_u8;
pub use crate::pyramid::{float_to_gray_scaled, gray_to_float, resize_bilinear};

/// Area-average reduction of an RGB image to `w`×`h` (each output pixel averages the input
/// pixels whose centers fall in its footprint; at least one).
///
/// # Errors
/// [`VisionError::EmptyImage`] for an empty input or a zero target size;
/// [`VisionError::TooLarge`] for a target with more pixels than both the input and 2^28.
pub fn downsample_rgb(image: &RgbImage, w: u32, h: u32) -> Result<RgbImage, VisionError> {
    let (iw, ih) = image.dimensions();
    if iw == 0 || ih == 0 || w == 0 || h == 0 {
        return Err(VisionError::EmptyImage {
            width: iw.min(w),
            height: ih.min(h),
        });
    }
    let bounds = |o: u32, n: u32, big: u32| {
        let a = (u64::from(o) * u64::from(big) / u64::from(n)) as u32;
        let b = ((u64::from(o + 1) * u64::from(big)).div_ceil(u64::from(n)) as u32).max(a + 1);
        (a as usize, b.min(big) as usize)
    };
    if (u64::from(iw), u64::from(ih)) == (2 * u64::from(w), 2 * u64::from(h)) {
        return Ok(halve_rgb(image));
    }
    crate::numeric::check_target(iw, ih, w, h)?;
    crate::numeric::checked_len(w, h, 3, 1, "downsampled image")?;
    let (w, h, iw) = (w as usize, h as usize, iw as usize);
    let xb: Vec<(usize, usize)> = (0..w as u32)
        .map(|x| bounds(x, w as u32, iw as u32))
        .collect();
    let src = image.as_raw();
    let mut out = vec![0u8; w * h * 3];
    // u64: a footprint of more than 2^24 pixels (a huge input reduced to a tiny work image)
    // would overflow u32 sums.
    let mut acc = vec![0u64; w * 3];
    for (y, orow) in out.chunks_exact_mut(w * 3).enumerate() {
        let (y0, y1) = bounds(y as u32, h as u32, ih);
        acc.fill(0);
        for row in src[y0 * iw * 3..y1 * iw * 3].chunks_exact(iw * 3) {
            for (a, &(x0, x1)) in acc.chunks_exact_mut(3).zip(&xb) {
                for p in row[x0 * 3..x1 * 3].chunks_exact(3) {
                    a[0] += u64::from(p[0]);
                    a[1] += u64::from(p[1]);
                    a[2] += u64::from(p[2]);
                }
            }
        }
        for ((o, a), &(x0, x1)) in orow.chunks_exact_mut(3).zip(acc.chunks_exact(3)).zip(&xb) {
            let n = ((x1 - x0) * (y1 - y0)) as u64;
            for c in 0..3 {
                o[c] = ((a[c] + n / 2) / n) as u8;
            }
        }
    }
    Ok(RgbImage::from_raw(w as u32, h as u32, out).expect("buffer size matches"))
}

/// [`downsample_rgb`] to exactly half size: the rounded mean of each 2×2 block.
fn halve_rgb(image: &RgbImage) -> RgbImage {
    let (iw, ih) = (image.width() as usize, image.height() as usize);
    let (w, h) = (iw / 2, ih / 2);
    let mut out = vec![0u8; w * h * 3];
    let src = image.as_raw();
    for (orow, rows) in out.chunks_exact_mut(w * 3).zip(src.chunks_exact(iw * 6)) {
        let (top, bottom) = rows.split_at(iw * 3);
        for ((o, t), b) in orow
            .chunks_exact_mut(3)
            .zip(top.chunks_exact(6))
            .zip(bottom.chunks_exact(6))
        {
            for c in 0..3 {
                let s =
                    u16::from(t[c]) + u16::from(t[c + 3]) + u16::from(b[c]) + u16::from(b[c + 3]);
                o[c] = ((s + 2) / 4) as u8;
            }
        }
    }
    RgbImage::from_raw(w as u32, h as u32, out).expect("buffer size matches")
}

/// `image` resized to `w`×`h` for a working resolution: a copy when the size already
/// matches, an area average ([`downsample_rgb`]) when shrinking (the 2×2 mean for the common
/// 320×240 → 160×120; several times cheaper than a triangle filter and as free of aliasing),
/// a triangle filter when enlarging or when one side grows and the other shrinks.
///
/// # Errors
/// [`VisionError::EmptyImage`] for an empty input or a zero target size (never a black
/// image); [`VisionError::TooLarge`] for a target with more pixels than both the input and
/// [`crate::pyramid::MAX_UPSAMPLED_PIXELS`].
///
/// # Example
/// ```
/// use beobot_vision::imageops::fit_rgb;
/// let img = image::RgbImage::from_pixel(64, 48, image::Rgb([10, 20, 30]));
/// assert_eq!(fit_rgb(&img, 32, 24).unwrap().get_pixel(5, 5).0, [10, 20, 30]);
/// assert!(fit_rgb(&img, 0, 24).is_err());
/// ```
pub fn fit_rgb(image: &RgbImage, w: u32, h: u32) -> Result<RgbImage, VisionError> {
    let (iw, ih) = image.dimensions();
    if iw == 0 || ih == 0 || w == 0 || h == 0 {
        return Err(VisionError::EmptyImage {
            width: iw.min(w),
            height: ih.min(h),
        });
    }
    if (iw, ih) == (w, h) {
        Ok(image.clone())
    } else if w <= iw && h <= ih {
        downsample_rgb(image, w, h)
    } else {
        crate::numeric::check_target(iw, ih, w, h)?;
        crate::numeric::checked_len(w, h, 3, 1, "resized image")?;
        Ok(image::imageops::resize(
            image,
            w,
            h,
            image::imageops::FilterType::Triangle,
        ))
    }
}

/// Work size of a `w`×`h` input scaled to `width` columns, aspect ratio kept (rows rounded
/// to the nearest integer, at least 1). A zero `w` gives `(width, 1)`.
#[must_use]
pub fn size_for_width(w: u32, h: u32, width: u32) -> (u32, u32) {
    if w == 0 {
        return (width, 1);
    }
    let rows = (f64::from(width) * f64::from(h) / f64::from(w)).round();
    (width, (rows.min(f64::from(u32::MAX)) as u32).max(1))
}

/// Work size of a `w`×`h` input with its longer side at most `max_side` (aspect ratio kept,
/// each side rounded and at least 1); inputs already within it keep their size.
#[must_use]
pub fn fit_within(w: u32, h: u32, max_side: u32) -> (u32, u32) {
    let m = w.max(h);
    if m <= max_side {
        return (w, h);
    }
    let s = f64::from(max_side) / f64::from(m);
    (
        ((f64::from(w) * s).round() as u32).max(1),
        ((f64::from(h) * s).round() as u32).max(1),
    )
}

/// Maps coordinates in a work image back to the input image it was resized from (both cover
/// the same field of view): points by pixel centers, `x_in = (x + 0.5)·sx − 0.5`, box edges
/// by plain scaling, `x_in = x·sx`, with `sx = W_in / W_work` (rows likewise).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PixelMap {
    /// Input columns per work column.
    pub sx: f32,
    /// Input rows per work row.
    pub sy: f32,
}

impl PixelMap {
    /// The map from a `work` (width, height) image to an `input` one.
    ///
    /// # Errors
    /// [`VisionError::EmptyImage`] when either size has a zero side.
    pub fn new(work: (u32, u32), input: (u32, u32)) -> Result<Self, VisionError> {
        if work.0 == 0 || work.1 == 0 || input.0 == 0 || input.1 == 0 {
            return Err(VisionError::EmptyImage {
                width: work.0.min(input.0),
                height: work.1.min(input.1),
            });
        }
        Ok(Self {
            sx: input.0 as f32 / work.0 as f32,
            sy: input.1 as f32 / work.1 as f32,
        })
    }

    /// The identity map (work image = input image).
    #[must_use]
    pub fn identity() -> Self {
        Self { sx: 1.0, sy: 1.0 }
    }

    /// A work-image column (pixel-center coordinate) in input pixels.
    #[must_use]
    pub fn x(&self, x: f32) -> f32 {
        (x + 0.5) * self.sx - 0.5
    }

    /// A work-image row (pixel-center coordinate) in input pixels.
    #[must_use]
    pub fn y(&self, y: f32) -> f32 {
        (y + 0.5) * self.sy - 0.5
    }

    /// A work-image point in input pixels.
    #[must_use]
    pub fn point(&self, p: Point2<f32>) -> Point2<f32> {
        Point2::new(self.x(p.x), self.y(p.y))
    }

    /// An end-exclusive box `[x0, y0, x1, y1]` of work pixels as the input-pixel box covering
    /// the same area (its edges scaled; not rounded).
    #[must_use]
    pub fn bbox(&self, b: [u32; 4]) -> [f32; 4] {
        [
            b[0] as f32 * self.sx,
            b[1] as f32 * self.sy,
            b[2] as f32 * self.sx,
            b[3] as f32 * self.sy,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgb;

    #[test]
    fn downsample_rounds_large_footprints_exactly() {
        // 600x600 -> 1x1: n = 360,000 pixels summing to 254.5 n - 1, so the rounded mean is
        // 254 (an f32 division of the sums rounds it up to 255).
        let mut img = RgbImage::from_pixel(600, 600, image::Rgb([255, 255, 255]));
        for i in 0..705 {
            img.put_pixel(i % 600, i / 600, image::Rgb([0, 0, 0]));
        }
        img.put_pixel(105, 1, image::Rgb([29, 29, 29]));
        let sum: u64 = img.as_raw().iter().step_by(3).map(|&v| u64::from(v)).sum();
        assert_eq!(sum, 254 * 360_000 + 180_000 - 1);
        assert_eq!(downsample_rgb(&img, 1, 1).unwrap().get_pixel(0, 0)[0], 254);
    }
    #[test]
    fn downsample_averages_blocks() {
        let img = RgbImage::from_fn(4, 2, |x, _| Rgb([(x * 10) as u8, 0, 0]));
        let s = downsample_rgb(&img, 2, 1).unwrap();
        assert_eq!(s.get_pixel(0, 0)[0], 5);
        assert_eq!(s.get_pixel(1, 0)[0], 25);
    }

    #[test]
    fn fit_copies_shrinks_by_area_and_enlarges() {
        let img = RgbImage::from_fn(64, 48, |x, y| {
            Rgb([(x * 4) as u8, (y * 5) as u8, ((x * y) % 251) as u8])
        });
        assert_eq!(fit_rgb(&img, 64, 48).unwrap(), img);
        let half = fit_rgb(&img, 32, 24).unwrap();
        // Pixel (3, 2) averages input (6..8, 4..6): red 24, 28 → 26; green 20, 25 → 22.5 → 23.
        assert_eq!(half.get_pixel(3, 2)[0], 26);
        assert_eq!(half.get_pixel(3, 2)[1], 23);
        assert_eq!(fit_rgb(&img, 128, 96).unwrap().dimensions(), (128, 96));
        // Mixed: wider, shorter.
        assert_eq!(fit_rgb(&img, 80, 40).unwrap().dimensions(), (80, 40));
        // A zero-size target or input is an error, not a black image.
        assert!(matches!(
            fit_rgb(&img, 0, 24),
            Err(VisionError::EmptyImage { .. })
        ));
        assert!(fit_rgb(&img, 0, 96).is_err());
        assert!(fit_rgb(&RgbImage::new(0, 0), 10, 10).is_err());
        // An enlargement past the pixel budget is refused before allocating.
        assert!(matches!(
            fit_rgb(&img, 1 << 16, 1 << 16),
            Err(VisionError::TooLarge { .. })
        ));
    }

    #[test]
    fn work_sizes() {
        assert_eq!(size_for_width(640, 480, 320), (320, 240));
        // 320·333/500 = 213.12 → 213.
        assert_eq!(size_for_width(500, 333, 320), (320, 213));
        assert_eq!(size_for_width(10_000, 1, 320), (320, 1));
        assert_eq!(size_for_width(0, 5, 320), (320, 1));
        assert_eq!(fit_within(1024, 768, 256), (256, 192));
        assert_eq!(fit_within(100, 50, 256), (100, 50));
        assert_eq!(fit_within(3000, 1, 256), (256, 1));
    }

    #[test]
    fn pixel_map_by_centers_and_edges() {
        let m = PixelMap::new((160, 120), (640, 480)).unwrap();
        // Work pixel 0 covers input 0..4, whose center is 1.5; the last covers 636..640.
        assert_eq!(m.x(0.0), 1.5);
        assert_eq!(m.x(159.0), 637.5);
        assert_eq!(m.y(119.0), 477.5);
        assert_eq!(m.point(Point2::new(0.0, 0.0)), Point2::new(1.5, 1.5));
        // A box covering the whole work image covers the whole input.
        assert_eq!(m.bbox([0, 0, 160, 120]), [0.0, 0.0, 640.0, 480.0]);
        assert_eq!(PixelMap::identity().x(7.0), 7.0);
        assert!(PixelMap::new((0, 120), (640, 480)).is_err());
    }
}

#[cfg(test)]
mod proptests {
    use super::*;
    use proptest::prelude::*;

    /// The per-pixel definition: integer mean of the footprint, rounded half up.
    fn reference(image: &RgbImage, w: u32, h: u32) -> RgbImage {
        let (iw, ih) = image.dimensions();
        let bounds = |o: u32, n: u32, big: u32| {
            let a = o * big / n;
            ((a), ((o + 1) * big).div_ceil(n).max(a + 1).min(big))
        };
        RgbImage::from_fn(w, h, |x, y| {
            let ((x0, x1), (y0, y1)) = (bounds(x, w, iw), bounds(y, h, ih));
            let mut s = [0u32; 3];
            for yy in y0..y1 {
                for xx in x0..x1 {
                    for (c, v) in s.iter_mut().enumerate() {
                        *v += u32::from(image.get_pixel(xx, yy)[c]);
                    }
                }
            }
            let n = (x1 - x0) * (y1 - y0);
            image::Rgb(s.map(|v| ((v + n / 2) / n) as u8))
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn pixel_map_round_trips(w in 1u32..2000, h in 1u32..2000, iw in 1u32..5000, ih in 1u32..5000, x in -10.0f32..2000.0) {
            // Mapping work → input and input → work by the inverse map gives the point back.
            let m = PixelMap::new((w, h), (iw, ih)).unwrap();
            let back = PixelMap::new((iw, ih), (w, h)).unwrap();
            prop_assert!((back.x(m.x(x)) - x).abs() <= 1e-3 * (1.0 + x.abs()));
            // Pixel centers stay inside the input: the first and last work pixel map into
            // [-0.5, iw - 0.5].
            prop_assert!(m.x(0.0) >= -0.5 && m.x(w as f32 - 1.0) <= iw as f32 - 0.5 + 1e-3);
        }

        #[test]
        fn fit_is_an_error_or_the_asked_size(iw in 0u32..40, ih in 0u32..40, w in 0u32..80, h in 0u32..80) {
            let img = RgbImage::new(iw, ih);
            match fit_rgb(&img, w, h) {
                Ok(out) => prop_assert_eq!(out.dimensions(), (w, h)),
                Err(e) => {
                    let empty = matches!(e, VisionError::EmptyImage { .. });
                    prop_assert!(empty);
                }
            }
        }

        #[test]
        fn downsample_matches_the_definition(
            iw in 1u32..40, ih in 1u32..40, w in 1u32..50, h in 1u32..50, seed in any::<u32>(),
        ) {
            let img = RgbImage::from_fn(iw, ih, |x, y| {
                let v = (x.wrapping_mul(2_654_435_761) ^ y.wrapping_mul(40_503) ^ seed) >> 3;
                image::Rgb([v as u8, (v >> 8) as u8, if v & 1 == 0 { 255 } else { 0 }])
            });
            prop_assert_eq!(downsample_rgb(&img, w, h).unwrap(), reference(&img, w, h));
            // The 2×2 fast path, on the largest even-sized crop.
            let (hw, hh) = (iw / 2, ih / 2);
            if hw > 0 && hh > 0 {
                let even = image::imageops::crop_imm(&img, 0, 0, 2 * hw, 2 * hh).to_image();
                prop_assert_eq!(downsample_rgb(&even, hw, hh).unwrap(), reference(&even, hw, hh));
            }
        }
    }
}
