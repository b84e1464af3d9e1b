//! Property tests over the whole road recognizers: no panic on any image size or content
//! (typed errors only), and a VP, when present, is finite.

use beobot_vision::VisionError;
use beobot_vision::road::fusion::FusedRoadEstimator;
use beobot_vision::road::gabor_boundary::{BoundaryParams, detect_gabor_road};
use beobot_vision::road::gabor_vp::GaborVpParams;
use beobot_vision::road::hough::{HoughRoadParams, HoughRoadTracker, recognize_road};
use beobot_vision::road::region::{RoadRegionEstimator, RoadRegionParams};
use proptest::prelude::*;

fn image(w: u32, h: u32, data: &[u8], blocky: bool) -> image::RgbImage {
    image::RgbImage::from_fn(w, h, |x, y| {
        let (x, y) = if blocky { (x / 5, y / 5) } else { (x, y) };
        let i = ((y * 31 + x) * 3) as usize;
        image::Rgb([
            data[i % data.len()],
            data[(i + 1) % data.len()],
            data[(i + 2) % data.len()],
        ])
    })
}

fn typed(e: &VisionError) -> bool {
    matches!(
        e,
        VisionError::EmptyImage { .. } | VisionError::TooSmall { .. }
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn hough_pipeline_never_panics(w in 0u32..70, h in 0u32..70, data in prop::collection::vec(any::<u8>(), 1..500), blocky in any::<bool>()) {
        let img = image(w, h, &data, blocky);
        let gray = image::DynamicImage::ImageRgb8(img).to_luma8();
        match recognize_road(&gray, &HoughRoadParams::for_size(w.max(1), h.max(1))) {
            Ok(r) => {
                if let Some(vp) = r.vp { prop_assert!(vp.x.is_finite() && vp.y.is_finite()); }
                if let Some(c) = r.center_x { prop_assert!(c.is_finite()); }
            }
            Err(e) => prop_assert!(typed(&e), "{e}"),
        }
        let mut t = HoughRoadTracker::new(HoughRoadParams::for_size(w.max(1), h.max(1)));
        for _ in 0..2 {
            if let Ok(r) = t.update(&gray)
                && let Some(vp) = r.vp
            {
                prop_assert!(vp.x.is_finite());
            }
        }
    }

    #[test]
    fn gabor_region_fused_never_panic(w in 0u32..60, h in 0u32..60, data in prop::collection::vec(any::<u8>(), 1..500), blocky in any::<bool>()) {
        let img = image(w, h, &data, blocky);
        match detect_gabor_road(&img, &GaborVpParams::default(), &BoundaryParams::default()) {
            Ok(r) => if let Some(vp) = r.vp { prop_assert!(vp.x.is_finite() && vp.y.is_finite()); },
            Err(e) => prop_assert!(typed(&e), "{e}"),
        }
        match RoadRegionEstimator::new(RoadRegionParams::default()).update(&img) {
            Ok(r) => {
                prop_assert_eq!(r.mask.len(), 80 * 60);
                if let Some(c) = r.center_x { prop_assert!(c.is_finite()); }
            }
            Err(e) => prop_assert!(typed(&e), "{e}"),
        }
        let mut f = FusedRoadEstimator::with_defaults().unwrap();
        for _ in 0..2 {
            match f.update(&img) {
                Ok(o) => if let Some(x) = o.fused { prop_assert!(x.center_x.is_finite()); },
                Err(e) => prop_assert!(typed(&e), "{e}"),
            }
        }
    }
}
