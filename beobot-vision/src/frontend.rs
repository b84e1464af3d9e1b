//! One-frame entry point of the localisation front end (dissertation 5.2.1): from one RGB
//! frame, the saliency map, the salient points and regions, each region's salient feature
//! vector, the gist and the conspicuity maps the region tracker needs — all from one set of
//! pyramids and center-surround maps.
//!
//! What one 160x120 frame costs on one core, by configuration (the `frontend` bench frame;
//! instructions counted with callgrind, which does not depend on the host's load; wall time
//! the fastest and the median of 50 batches of 20 frames, three series at 14:42 on
//! 2026-12-18, and criterion's mean at 14:43-14:46, on the shared 2-core host at load
//! average about 1), beside the MIT1003 held-out NSS of the saliency map
//! (`tests/mit1003_saliency.rs`). "Reused" is [`FrontEnd::run`], which keeps the frame's
//! buffers (and the oriented pyramid's phase tables) for the next frame; "fresh" is
//! [`front_end`], which allocates them each time. The separable passes and the pyramid
//! decimation run an AVX2 build of their loops where the CPU has it (this host does), with
//! the same results:
//!
//! | configuration | instructions, reused / fresh | batches, reused: fastest, median | criterion, reused / fresh | NSS |
//! |---|---|---|---|---|
//! | default (Beobot) | 10.8 / 12.4 M | 1.15, 1.19-1.21 ms | 1.20 / 1.30 ms | 1.026 |
//! | [`SaliencyParams::brain_mt_levels`] | 10.7 / 11.9 M | 1.13, 1.18 ms | - / 1.29 ms | 0.964 |
//! | [`SaliencyParams::gabor_local_max`] | 12.2 / 12.7 M | 1.24-1.30, 1.27-1.34 ms | - / 1.36 ms | 0.674 |
//! | surround interpolated | 11.9 / 13.6 M | 1.24-1.26, 1.26-1.50 ms | - / 1.43 ms | 1.008 |
//! | [`SaliencyParams::iterative`] | 25.4 / 27.0 M | 2.29-2.37, 2.40-2.45 ms | - / 2.55 ms | 0.884 |
//!
//! At that speed every configuration but the iterative N(.) stays within the 1.5 ms budget.
//! The host alternates between phases of different speed: at 15:36-15:41 criterion
//! measured the default at 1.57-2.16 ms reused and 1.72-2.92 ms fresh, with batches of the
//! same binary ranging 1.6-3.1 ms, so wall times depend on the phase they fall in and the
//! instruction counts do not.
//! Without the reuse, a frame's maps (2.6 MB at the peak) were freed at its end, glibc
//! handed the top of the heap back to the kernel and the next frame faulted about 250 pages
//! in again; `FrontEnd` takes no page fault after its first frame and allocates 224 KB per
//! frame (the result it hands back and the salient regions' small maps) where a fresh frame
//! allocates 2.9 MB.

use image::RgbImage;

use crate::VisionError;
use crate::attention::{AttentionParams, SalientPoint, SalientRegion, salient_regions};
use crate::gist::gist_from_maps;
use crate::pyramid::FloatImage;
use crate::saliency::{
    SaliencyMaps, SaliencyParams, SaliencyWorkspace, saliency_maps, saliency_maps_parallel,
};
use crate::salient_features::salient_feature_vectors;

/// Parameters of [`front_end`].
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct FrontEndParams {
    /// Channels, pyramids, normalization.
    pub saliency: SaliencyParams,
    /// Winner-take-all, inhibition of return, region shapes.
    pub attention: AttentionParams,
}

/// Everything the localiser needs from one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FrontEndResult {
    /// Input size in pixels.
    pub input_size: (u32, u32),
    /// The gist vector (544 values by default).
    pub gist: Vec<f32>,
    /// Saliency map at the map level (40x30 for 160x120).
    pub saliency: FloatImage,
    /// Salient points in input pixels, most salient first (one per region).
    pub points: Vec<SalientPoint>,
    /// Salient regions, same order as `points`.
    pub regions: Vec<SalientRegion>,
    /// Salient feature vector of each region (1050 values by default), same order.
    pub features: Vec<Vec<f32>>,
    /// The sub-channels' conspicuity maps (RG, BY, intensity, orientations), for the tracker.
    pub conspicuity: Vec<FloatImage>,
}

fn finish(maps: &SaliencyMaps, params: &FrontEndParams) -> FrontEndResult {
    let regions = salient_regions(maps, &params.attention);
    let cells: Vec<(u32, u32)> = regions
        .iter()
        .map(|r| (r.point.map_x, r.point.map_y))
        .collect();
    FrontEndResult {
        input_size: maps.input_size,
        gist: gist_from_maps(maps),
        saliency: maps.saliency.clone(),
        points: regions.iter().map(|r| r.point).collect(),
        features: salient_feature_vectors(maps, &cells),
        conspicuity: maps
            .channels
            .iter()
            .map(|c| c.conspicuity.clone())
            .collect(),
        regions,
    }
}

/// Runs the whole front end on one frame (serial, one core).
///
/// # Errors
/// [`VisionError::EmptyImage`], [`VisionError::TooSmall`] (below 64x64 with the default
/// levels), [`VisionError::InvalidParameter`] (saliency parameters, or attention parameters
/// failing [`AttentionParams::validate`](crate::attention::AttentionParams::validate)).
///
/// # Example
/// ```
/// use beobot_vision::frontend::{front_end, FrontEndParams};
/// let mut img = image::RgbImage::from_pixel(160, 120, image::Rgb([50, 50, 50]));
/// for y in 40..60 { for x in 70..90 { img.put_pixel(x, y, image::Rgb([240, 200, 20])); } }
/// let r = front_end(&img, &FrontEndParams::default()).unwrap();
/// assert_eq!((r.gist.len(), r.saliency.dimensions(), r.conspicuity.len()), (544, (40, 30), 7));
/// assert!(!r.regions.is_empty() && r.features[0].len() == 1050);
/// ```
pub fn front_end(img: &RgbImage, params: &FrontEndParams) -> Result<FrontEndResult, VisionError> {
    params.attention.validate()?;
    Ok(finish(&saliency_maps(img, &params.saliency)?, params))
}

/// [`front_end`] over a sequence of frames, keeping its buffers from one frame to the next
/// (a [`SaliencyWorkspace`]): the same results, without allocating and faulting in the
/// frame's maps afresh each time (see the module's table for what that costs).
///
/// # Example
/// ```
/// use beobot_vision::frontend::{front_end, FrontEnd, FrontEndParams};
/// let mut fe = FrontEnd::new(FrontEndParams::default());
/// for x0 in [30u32, 60, 90] {
///     let mut img = image::RgbImage::from_pixel(160, 120, image::Rgb([50, 50, 50]));
///     for y in 40..60 { for x in x0..x0 + 20 { img.put_pixel(x, y, image::Rgb([240, 200, 20])); } }
///     let r = fe.run(&img).unwrap();
///     assert_eq!(r, front_end(&img, fe.params()).unwrap());
/// }
/// ```
#[derive(Debug, Clone)]
pub struct FrontEnd {
    params: FrontEndParams,
    workspace: SaliencyWorkspace,
}

impl FrontEnd {
    /// A front end with these parameters and no buffers yet. The parameters are checked on
    /// each frame, as [`front_end`] checks them.
    #[must_use]
    pub fn new(params: FrontEndParams) -> Self {
        Self {
            params,
            workspace: SaliencyWorkspace::new(),
        }
    }

    /// The parameters.
    #[must_use]
    pub fn params(&self) -> &FrontEndParams {
        &self.params
    }

    /// [`front_end`] on one frame.
    ///
    /// # Errors
    /// As [`front_end`].
    pub fn run(&mut self, img: &RgbImage) -> Result<FrontEndResult, VisionError> {
        self.params.attention.validate()?;
        let maps = self.workspace.saliency_maps(img, &self.params.saliency)?;
        let out = finish(&maps, &self.params);
        self.workspace.recycle(maps);
        Ok(out)
    }

    /// Bytes of the buffers kept for the next frame.
    #[must_use]
    pub fn held_bytes(&self) -> usize {
        self.workspace.held_bytes()
    }
}

/// [`front_end`] with the channel work spread over rayon's pool (large images); same result.
///
/// # Errors
/// As [`front_end`].
pub fn front_end_parallel(
    img: &RgbImage,
    params: &FrontEndParams,
) -> Result<FrontEndResult, VisionError> {
    params.attention.validate()?;
    Ok(finish(
        &saliency_maps_parallel(img, &params.saliency)?,
        params,
    ))
}

#[cfg(test)]
mod proptests {
    use super::*;
    use proptest::prelude::*;

    fn arb_image() -> impl Strategy<Value = RgbImage> {
        arb_image_in(0..90)
    }

    fn arb_image_in(side: std::ops::Range<u32>) -> impl Strategy<Value = RgbImage> {
        (side.clone(), side, any::<u64>()).prop_map(|(w, h, seed)| {
            RgbImage::from_fn(w, h, |x, y| {
                let v = ((u64::from(x) * 0x9E37_79B9) ^ (u64::from(y) * 0x85EB_CA6B) ^ seed) as u32;
                image::Rgb([v as u8, (v >> 8) as u8, (v >> 16) as u8])
            })
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn typed_error_or_finite_nonnegative(img in arb_image()) {
            match front_end(&img, &FrontEndParams::default()) {
                Ok(r) => {
                    prop_assert!(r.saliency.as_raw().iter().all(|v| v.is_finite() && *v >= 0.0));
                    prop_assert_eq!(r.gist.len(), 544);
                    for p in &r.points {
                        prop_assert!(p.x >= 0.0 && p.x < img.width() as f32 && p.y >= 0.0 && p.y < img.height() as f32);
                    }
                }
                Err(e) => {
                    let ok = matches!(e, VisionError::EmptyImage { .. } | VisionError::TooSmall { .. });
                    prop_assert!(ok);
                }
            }
        }

        #[test]
        fn thin_images_are_typed_errors(len in 0u32..300, thin in 0u32..4, vertical in any::<bool>()) {
            let (w, h) = if vertical { (thin, len) } else { (len, thin) };
            let img = RgbImage::new(w, h);
            let e = front_end(&img, &FrontEndParams::default()).unwrap_err();
            let ok = matches!(e, VisionError::EmptyImage { .. } | VisionError::TooSmall { .. });
            prop_assert!(ok);
        }
    }

    fn arb_params() -> impl Strategy<Value = FrontEndParams> {
        prop_oneof![
            Just(SaliencyParams::default()),
            Just(SaliencyParams::brain_mt_levels()),
            Just(SaliencyParams::gabor_local_max()),
            Just(SaliencyParams::iterative()),
        ]
        .prop_map(|saliency| FrontEndParams {
            saliency,
            ..FrontEndParams::default()
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]
        /// Frames of changing sizes (errors among them) through one `FrontEnd` give what
        /// `front_end` gives each alone: a reused buffer never leaks a stale value.
        #[test]
        fn reused_buffers_change_nothing(
            params in arb_params(),
            frames in proptest::collection::vec(arb_image_in(60..100), 1..5),
            repeat in 1usize..3,
        ) {
            let mut fe = FrontEnd::new(params.clone());
            for img in frames.iter().flat_map(|f| std::iter::repeat_n(f, repeat)) {
                let fresh = front_end(img, &params);
                let reused = fe.run(img);
                prop_assert_eq!(fresh, reused);
            }
        }
    }

    #[test]
    fn the_workspace_keeps_one_frames_buffers() {
        let img = RgbImage::from_fn(160, 120, |x, y| {
            image::Rgb([(x * 3) as u8, (y * 5) as u8, ((x ^ y) * 7) as u8])
        });
        let mut fe = FrontEnd::new(FrontEndParams::default());
        assert_eq!(fe.held_bytes(), 0);
        fe.run(&img).unwrap();
        let one = fe.held_bytes();
        // A 160x120 frame's maps and pyramids: well over a megabyte...
        assert!(one > 1_500_000, "{one}");
        // ...and the same buffers again on every later frame of that size, not more.
        for _ in 0..4 {
            fe.run(&img).unwrap();
            assert_eq!(fe.held_bytes(), one);
        }
        // A frame of another size starts afresh; an error leaves the buffers alone.
        let small = RgbImage::from_pixel(80, 64, image::Rgb([9, 90, 200]));
        fe.run(&small).unwrap();
        assert!(fe.held_bytes() < one / 2, "{}", fe.held_bytes());
        assert!(fe.run(&RgbImage::new(10, 10)).is_err());
        // A clone starts without buffers.
        assert_eq!(fe.clone().held_bytes(), 0);
    }

    #[test]
    fn zero_and_one_pixel() {
        for (w, h) in [(0, 0), (1, 1), (0, 5)] {
            assert!(front_end(&RgbImage::new(w, h), &FrontEndParams::default()).is_err());
            assert!(front_end_parallel(&RgbImage::new(w, h), &FrontEndParams::default()).is_err());
        }
    }
}
