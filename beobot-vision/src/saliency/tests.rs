//! Unit tests and properties of the saliency module.

use super::maps::{center_surround, resample, rescale_bilinear};
use super::pyramids::{base_channels, fused_level1};
use super::*;
use crate::channels::BEOBOT_LUMINANCE_THRESHOLD;
use crate::pool::Pool;
use crate::pyramid::{binomial5, blur_decimate_parallel, blur_decimate_unchecked};
use image::{Luma, Rgb};

#[test]
fn center_surround_hand_values() {
    let c = FloatImage::from_raw(4, 2, vec![5.0, 5.0, 1.0, 1.0, 5.0, 5.0, 1.0, 1.0]).unwrap();
    let s = FloatImage::from_raw(2, 1, vec![2.0, 2.0]).unwrap();
    for mode in [SurroundResampling::Replicate, SurroundResampling::Bilinear] {
        assert_eq!(
            center_surround(&c, &s, mode, &mut Pool::default()).into_raw(),
            vec![3.0, 3.0, 1.0, 1.0, 3.0, 3.0, 1.0, 1.0]
        );
    }
    // Replication (the toolkit's): surround pixel x / 2 under center pixel x; bilinear
    // interpolates between the two surround pixels instead.
    let c = FloatImage::from_raw(4, 1, vec![0.0; 4]).unwrap();
    let s = FloatImage::from_raw(2, 1, vec![2.0, 6.0]).unwrap();
    let rep =
        center_surround(&c, &s, SurroundResampling::Replicate, &mut Pool::default()).into_raw();
    assert_eq!(rep, vec![2.0, 2.0, 6.0, 6.0]);
    let bil =
        center_surround(&c, &s, SurroundResampling::Bilinear, &mut Pool::default()).into_raw();
    assert_eq!(bil, vec![2.0, 3.0, 5.0, 6.0]);
    // A width that is no multiple of the surround's: the last surround pixel covers the rest
    // (5 / 2 = 2 center pixels per surround pixel, the fifth falls on the second).
    let c = FloatImage::from_raw(5, 1, vec![0.0; 5]).unwrap();
    let rep =
        center_surround(&c, &s, SurroundResampling::Replicate, &mut Pool::default()).into_raw();
    assert_eq!(rep, vec![2.0, 2.0, 6.0, 6.0, 6.0]);
    // Block averaging for an exact factor.
    let m = FloatImage::from_raw(4, 2, vec![1.0, 3.0, 5.0, 7.0, 1.0, 3.0, 5.0, 7.0]).unwrap();
    assert_eq!(resample(&m, 2, 1).into_raw(), vec![2.0, 6.0]);
    let _ = Luma([0.0f32]);
}

#[test]
fn center_surround_maps_reach_the_map_level_bilinearly() {
    // The toolkit's `rescale`: shrinking 8x4 to 2x1 samples at x = 1.5 and 5.5, y = 1.5, the
    // mean of the middle 2x2 pixels of each 4x4 block (not of all 16).
    let m = FloatImage::from_fn(8, 4, |x, y| Luma([(x + 10 * y) as f32]));
    assert_eq!(
        rescale_bilinear(&m, 2, 1, &mut Pool::default()).into_raw(),
        vec![16.5, 20.5]
    );
    // Halving averages each 2x2 block, as block averaging does.
    let h = FloatImage::from_raw(4, 2, vec![1.0, 3.0, 5.0, 7.0, 1.0, 3.0, 5.0, 7.0]).unwrap();
    assert_eq!(
        rescale_bilinear(&h, 2, 1, &mut Pool::default()).into_raw(),
        vec![2.0, 6.0]
    );
    // The same size is a copy; a coarser map is interpolated up (x = 0.25, 0.75 -> clamped,
    // then between the two pixels).
    assert_eq!(rescale_bilinear(&h, 4, 2, &mut Pool::default()), h);
    let s = FloatImage::from_raw(2, 1, vec![2.0, 6.0]).unwrap();
    assert_eq!(
        rescale_bilinear(&s, 4, 1, &mut Pool::default()).into_raw(),
        vec![2.0, 3.0, 5.0, 6.0]
    );
}

#[test]
fn constant_image_has_zero_saliency() {
    let img = RgbImage::from_pixel(160, 120, Rgb([90, 120, 30]));
    let m = saliency_maps(&img, &SaliencyParams::default()).unwrap();
    assert_eq!(m.channels.len(), 7);
    assert!(m.saliency.as_raw().iter().all(|&v| v == 0.0));
    assert_eq!(m.gist_orientation.len(), 4);
    assert_eq!(m.channels[0].raw_cs.len(), 6);
    assert_eq!(m.channels[0].raw_cs[0].dimensions(), (160, 120));
    let m = saliency_maps(&img, &SaliencyParams::brain_mt_levels()).unwrap();
    // Centers 1..3: the first center-surround map is at level 1.
    assert_eq!(m.channels[0].raw_cs[0].dimensions(), (80, 60));
    assert_eq!(m.gist_orientation[0][0].dimensions(), (160, 120));
}

#[test]
fn parallel_equals_serial() {
    let img = RgbImage::from_fn(128, 96, |x, y| {
        Rgb([(x * 2) as u8, (y * 3) as u8, ((x * y) % 251) as u8])
    });
    let p = SaliencyParams::default();
    let a = saliency_maps(&img, &p).unwrap();
    let b = saliency_maps_parallel(&img, &p).unwrap();
    assert_eq!(a, b);
}

#[test]
fn fused_level1_equals_blur_decimate_of_base_channels() {
    // Odd sizes so the last band is partial and the borders are uneven.
    let img = RgbImage::from_fn(75, 69, |x, y| {
        Rgb([(x * 3) as u8, (y * 5) as u8, ((x * y) % 253) as u8])
    });
    let k = normalized_kernel(&binomial5()).unwrap();
    let base = base_channels(&img, BEOBOT_LUMINANCE_THRESHOLD, &mut Pool::default());
    for parallel in [false, true] {
        let fused = fused_level1(
            &img,
            BEOBOT_LUMINANCE_THRESHOLD,
            &k,
            parallel,
            &mut Pool::default(),
        );
        for (f, b) in fused.iter().zip(&base) {
            assert_eq!(f, &blur_decimate_unchecked(b, &k));
            assert_eq!(f, &blur_decimate_parallel(b, &k));
        }
    }
    let big = FloatImage::from_fn(530, 517, |x, y| Luma([((x * 7 + y * 13) % 31) as f32]));
    assert_eq!(
        blur_decimate_parallel(&big, &k),
        blur_decimate_unchecked(&big, &k)
    );
}

#[test]
fn parallel_equals_serial_itti_levels() {
    // Centers from level 2: the fused path that never builds level 0.
    let img = RgbImage::from_fn(270, 260, |x, y| {
        Rgb([(x * 2) as u8, (y * 3) as u8, ((x * y) % 251) as u8])
    });
    let p = SaliencyParams::itti();
    let a = saliency_maps(&img, &p).unwrap();
    let b = saliency_maps_parallel(&img, &p).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.saliency.dimensions(), (16, 16));
}

#[test]
fn smoothing_spreads_the_peak_and_bad_widths_are_refused() {
    let mut img = RgbImage::from_pixel(160, 120, Rgb([40, 40, 40]));
    // 4x4 pixels: one map pixel, a peak narrower than the blur.
    for y in 58..62 {
        for x in 78..82 {
            img.put_pixel(x, y, Rgb([250, 250, 250]));
        }
    }
    let raw = saliency_maps(&img, &SaliencyParams::default()).unwrap();
    let smooth = saliency_maps(&img, &SaliencyParams::fixation_prediction()).unwrap();
    let max = |m: &FloatImage| m.as_raw().iter().copied().fold(0.0f32, f32::max);
    let sum = |m: &FloatImage| m.as_raw().iter().sum::<f32>();
    // Sigma 0.05 * 40 = 2 map pixels: the peak drops, the mass stays (nothing near the
    // border to renormalize), the channels are untouched.
    assert!(max(&smooth.saliency) < 0.5 * max(&raw.saliency));
    let (a, b) = (sum(&raw.saliency), sum(&smooth.saliency));
    assert!((a - b).abs() < 0.02 * a, "{a} vs {b}");
    assert_eq!(raw.channels, smooth.channels);
    for bad in [0.0, -0.1, 1.5, f32::NAN, f32::INFINITY] {
        let p = SaliencyParams::default().with_smoothing(bad);
        assert!(
            matches!(
                saliency_maps(&img, &p),
                Err(VisionError::InvalidParameter {
                    name: "smoothing",
                    ..
                })
            ),
            "{bad}"
        );
    }
}

#[test]
fn too_small_is_typed() {
    // Default: the gist's last orientation level (3) must be 4x4, so 2^5 = 32 px.
    let img = RgbImage::new(31, 200);
    assert!(matches!(
        saliency_maps(&img, &SaliencyParams::default()),
        Err(VisionError::TooSmall { min_width: 32, .. })
    ));
    // At the minimum the surround levels shrink to 1x1 and everything stays finite.
    let img = RgbImage::from_fn(32, 33, |x, y| Rgb([(x * 8) as u8, (y * 7) as u8, 40]));
    let m = saliency_maps(&img, &SaliencyParams::default()).unwrap();
    assert_eq!(m.saliency.dimensions(), (8, 8));
    assert!(
        m.saliency
            .as_raw()
            .iter()
            .all(|v| v.is_finite() && *v >= 0.0)
    );
}

mod proptests {
    use super::super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]
        #[test]
        fn saliency_finite_nonnegative_and_parallel_equal(w in 64u32..130, h in 64u32..130, seed in any::<u64>(), flat in any::<bool>(), smooth in any::<bool>()) {
            let img = RgbImage::from_fn(w, h, |x, y| {
                if flat { return image::Rgb([seed as u8, (seed >> 8) as u8, (seed >> 16) as u8]); }
                let v = (u64::from(x) * 0x9E37_79B9) ^ (u64::from(y) * 0x85EB_CA6B) ^ seed;
                image::Rgb([v as u8, (v >> 11) as u8, (v >> 23) as u8])
            });
            let p = if smooth { SaliencyParams::fixation_prediction() } else { SaliencyParams::default() };
            let a = saliency_maps(&img, &p).unwrap();
            prop_assert!(a.saliency.as_raw().iter().all(|v| v.is_finite() && *v >= 0.0));
            for c in &a.channels {
                prop_assert!(c.conspicuity.as_raw().iter().all(|v| v.is_finite() && *v >= 0.0));
            }
            let b = saliency_maps_parallel(&img, &p).unwrap();
            prop_assert_eq!(a, b);
        }
    }
}
