//! The per-frame perception of the complete system (dissertation chapter 5, figure 5.1): on
//! each camera frame, the localization front end (saliency, gist, salient regions and their
//! feature vectors, 5.2.1) on a small copy, the contour road recognizer with its line
//! tracker (5.2.2.1) on a wider copy, and optionally the chapter-4 fused road estimator
//! (graph-segmentation road region and Gabor boundary, Kalman fusion, 4.2.3).
//!
//! Every coordinate in a [`FramePerception`] is in input-image pixels: points map back from
//! the work images by pixel centers, `x_in = (x_work + 0.5)·W_in/W_work − 0.5`, and box edges
//! by plain scaling ([`PixelMap`]). The work images are made by [`fit_rgb`] (area average
//! when shrinking).
//!
//! # Example
//! ```
//! use beobot_vision::pipeline::{Pipeline, PipelineParams};
//! // A gray road narrowing towards a horizon, on green verges, at 640x480.
//! let frame = image::RgbImage::from_fn(640, 480, |x, y| {
//!     let half = (y as f32 - 200.0).max(0.0) * 1.2;
//!     if y > 200 && (x as f32 - 320.0).abs() < half { image::Rgb([120, 120, 120]) }
//!     else { image::Rgb([40, 140, 40]) }
//! });
//! let mut pipeline = Pipeline::new(PipelineParams { fused: false, ..Default::default() }).unwrap();
//! let r = pipeline.step(&frame).unwrap();
//! assert_eq!((r.width, r.height, r.gist.len()), (640, 480, 544));
//! // Points and boxes are in the 640x480 input's pixels.
//! assert!(r.points.iter().all(|p| p.x >= 0.0 && p.x < 640.0 && p.y >= 0.0 && p.y < 480.0));
//! assert!(r.regions.iter().all(|b| b[0] < b[2] && b[2] <= 640.0 && b[3] <= 480.0));
//! assert!(r.fused.is_none());
//! ```

use std::time::Instant;

use image::RgbImage;

use crate::VisionError;
use crate::attention::SalientPoint;
use crate::frontend::{FrontEnd, FrontEndParams, FrontEndResult};
use crate::imageops::{PixelMap, fit_rgb, size_for_width};
use crate::road::{Camera, RoadEstimate, RoadEstimator, RoadMethod};

/// Parameters of [`Pipeline`]. The defaults are the robot's: the front end on 160×120
/// (dissertation 5.2.1, section 5.3's timing), the road on 320 columns (5.2.2.1), both road
/// estimators.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct PipelineParams {
    /// Width of the front end's work image (pixels, 64 ..= 4096). Default 160.
    pub front_end_width: u32,
    /// Height of the front end's work image (pixels, 64 ..= 4096). Default 120. The front
    /// end takes this fixed size whatever the input's aspect, as on the robot, so its gist
    /// and feature vectors compare across cameras.
    pub front_end_height: u32,
    /// Width of the road stage's work image (pixels, 16 ..= 4096; rows follow the input's
    /// aspect). Default 320, the size the road constants are tuned for.
    pub road_width: u32,
    /// Run the chapter-4 fused road estimator too (the slowest stage). Default true.
    pub fused: bool,
    /// Saliency and attention parameters of the front end.
    pub front_end: FrontEndParams,
}

impl Default for PipelineParams {
    fn default() -> Self {
        Self {
            front_end_width: 160,
            front_end_height: 120,
            road_width: 320,
            fused: true,
            front_end: FrontEndParams::default(),
        }
    }
}

impl PipelineParams {
    /// Checks the work sizes.
    ///
    /// # Errors
    /// [`VisionError::InvalidParameter`] naming the field out of range.
    pub fn validate(&self) -> Result<(), VisionError> {
        let check = |name: &'static str, v: u32, lo: u32| {
            if (lo..=4096).contains(&v) {
                Ok(())
            } else {
                Err(VisionError::InvalidParameter {
                    name,
                    reason: format!("{v} is outside {lo}..=4096"),
                })
            }
        };
        check("front_end_width", self.front_end_width, 64)?;
        check("front_end_height", self.front_end_height, 64)?;
        check("road_width", self.road_width, 16)?;
        self.front_end.attention.validate()
    }
}

/// Smallest frame [`Pipeline::step`] accepts (width, height).
pub const MIN_FRAME: (u32, u32) = (64, 48);

/// Wall-clock milliseconds of each stage of one frame.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct StageTimings {
    /// Making both work images.
    pub resize: f64,
    /// Saliency, gist, regions and their feature vectors.
    pub front_end: f64,
    /// The contour (Hough) road recognizer.
    pub road_hough: f64,
    /// The fused road estimator (0 when it is off).
    pub road_fused: f64,
}

/// One frame's perception, every coordinate in input-image pixels.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct FramePerception {
    /// Input width (pixels).
    pub width: u32,
    /// Input height (pixels).
    pub height: u32,
    /// Salient points, most salient first: `x`, `y` in input pixels (`map_x`, `map_y` stay
    /// saliency-map cells).
    pub points: Vec<SalientPoint>,
    /// The salient regions' boxes `[x0, y0, x1, y1]`, end exclusive, in input pixels (edges
    /// scaled from the work image, not rounded), same order as `points`.
    pub regions: Vec<[f32; 4]>,
    /// The gist vector (544 values with the default parameters).
    pub gist: Vec<f32>,
    /// Salient feature vector of each region (1050 values by default), same order.
    pub features: Vec<Vec<f32>>,
    /// The contour road recognizer's estimate (points in input pixels; heading and lateral
    /// offset unchanged: they are angles and meters).
    pub road: RoadEstimate,
    /// The fused road estimator's estimate, when [`PipelineParams::fused`] is on.
    pub fused: Option<RoadEstimate>,
    /// Stage timings.
    pub timings_ms: StageTimings,
}

/// The per-frame pipeline with the trackers that carry state from frame to frame.
#[derive(Debug, Clone)]
pub struct Pipeline {
    params: PipelineParams,
    /// The road-frame size the trackers were started for; a frame of another size starts
    /// them afresh (their lines and filters are in that frame's pixels).
    road_size: Option<(u32, u32)>,
    hough: Option<RoadEstimator>,
    fused: Option<RoadEstimator>,
    /// The front end with its buffers kept from frame to frame.
    front_end: FrontEnd,
    last_front_end: Option<FrontEndResult>,
}

impl Pipeline {
    /// A pipeline with no history.
    ///
    /// # Errors
    /// [`VisionError::InvalidParameter`] from [`PipelineParams::validate`].
    pub fn new(params: PipelineParams) -> Result<Self, VisionError> {
        params.validate()?;
        Ok(Self {
            front_end: FrontEnd::new(params.front_end.clone()),
            params,
            road_size: None,
            hough: None,
            fused: None,
            last_front_end: None,
        })
    }

    /// The parameters.
    #[must_use]
    pub fn params(&self) -> &PipelineParams {
        &self.params
    }

    /// The last frame's front-end result in its work image's pixels (saliency and
    /// conspicuity maps, for the region tracker and the localizer).
    #[must_use]
    pub fn last_front_end(&self) -> Option<&FrontEndResult> {
        self.last_front_end.as_ref()
    }

    /// The road estimators (contour, fused), for their internal state such as the road
    /// region.
    #[must_use]
    pub fn road_estimators(&self) -> (Option<&RoadEstimator>, Option<&RoadEstimator>) {
        (self.hough.as_ref(), self.fused.as_ref())
    }

    /// Forgets every earlier frame.
    pub fn reset(&mut self) {
        self.road_size = None;
        self.hough = None;
        self.fused = None;
        self.last_front_end = None;
    }

    /// Runs every stage on the next frame.
    ///
    /// # Errors
    /// [`VisionError::EmptyImage`]; [`VisionError::TooSmall`] below [`MIN_FRAME`];
    /// [`VisionError::UnsupportedAspect`] for a height/width outside 1:4 ..= 2:1 (the road
    /// stage works on a `road_width`-wide copy, which would become needle-thin or very
    /// tall); the stages' own errors.
    pub fn step(&mut self, frame: &RgbImage) -> Result<FramePerception, VisionError> {
        let (w, h) = frame.dimensions();
        if w == 0 || h == 0 {
            return Err(VisionError::EmptyImage {
                width: w,
                height: h,
            });
        }
        if w < MIN_FRAME.0 || h < MIN_FRAME.1 {
            return Err(VisionError::TooSmall {
                width: w,
                height: h,
                min_width: MIN_FRAME.0,
                min_height: MIN_FRAME.1,
            });
        }
        if u64::from(h) * 4 < u64::from(w) || u64::from(h) > u64::from(w) * 2 {
            return Err(VisionError::UnsupportedAspect {
                width: w,
                height: h,
            });
        }
        let p = &self.params;
        let mut t = StageTimings::default();

        let s = Instant::now();
        let (rw, rh) = size_for_width(w, h, p.road_width);
        if self.road_size != Some((rw, rh)) {
            self.road_size = Some((rw, rh));
            self.hough = None;
            self.fused = None;
        }
        let road_frame = fit_rgb(frame, rw, rh)?;
        let (fw, fh) = (p.front_end_width, p.front_end_height);
        let small = fit_rgb(frame, fw, fh)?;
        t.resize = millis_since(s);

        let s = Instant::now();
        let fe = self.front_end.run(&small)?;
        t.front_end = millis_since(s);

        let camera = Camera::beobot(rw, rh);
        let step = |slot: &mut Option<RoadEstimator>, m: RoadMethod| {
            if slot.is_none() {
                *slot = Some(RoadEstimator::new(m, camera)?);
            }
            slot.as_mut().expect("just set").step(&road_frame)
        };
        let s = Instant::now();
        let road = step(&mut self.hough, RoadMethod::Hough)?;
        t.road_hough = millis_since(s);
        let fused = if p.fused {
            let s = Instant::now();
            let est = step(&mut self.fused, RoadMethod::Fused)?;
            t.road_fused = millis_since(s);
            Some(est)
        } else {
            None
        };

        let fe_map = PixelMap::new((fw, fh), (w, h))?;
        let road_map = PixelMap::new((rw, rh), (w, h))?;
        let out = FramePerception {
            width: w,
            height: h,
            points: fe
                .points
                .iter()
                .map(|q| SalientPoint {
                    x: fe_map.x(q.x),
                    y: fe_map.y(q.y),
                    ..*q
                })
                .collect(),
            regions: fe.regions.iter().map(|r| fe_map.bbox(r.bbox)).collect(),
            gist: fe.gist.clone(),
            features: fe.features.clone(),
            road: road_to_input(&road, &road_map),
            fused: fused.map(|f| road_to_input(&f, &road_map)),
            timings_ms: t,
        };
        self.last_front_end = Some(fe);
        Ok(out)
    }
}

/// A road estimate made on a work image, with its points in input pixels (heading, lateral
/// offset and confidence are size-free and stay as they are).
#[must_use]
pub fn road_to_input(r: &RoadEstimate, map: &PixelMap) -> RoadEstimate {
    RoadEstimate {
        vp: r.vp.map(|p| map.point(p)),
        left: r.left.map(|s| [map.point(s[0]), map.point(s[1])]),
        right: r.right.map(|s| [map.point(s[0]), map.point(s[1])]),
        center_x: r.center_x.map(|c| map.x(c)),
        center_y: map.y(r.center_y),
        ..r.clone()
    }
}

fn millis_since(start: Instant) -> f64 {
    start.elapsed().as_secs_f64() * 1e3
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Point2;

    fn road_frame(w: u32, h: u32) -> RgbImage {
        let (cx, hy) = (w as f32 / 2.0, h as f32 * 0.42);
        RgbImage::from_fn(w, h, |x, y| {
            let half = (y as f32 - hy).max(0.0) * 1.2 * w as f32 / 640.0;
            if y as f32 > hy && (x as f32 - cx).abs() < half {
                image::Rgb([120, 120, 120])
            } else {
                image::Rgb([40, 140, 40])
            }
        })
    }

    fn camvid() -> RgbImage {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../testdata/road/camvid/0001TP_008550.jpg"
        );
        image::open(path).expect("testdata frame").to_rgb8()
    }

    #[test]
    fn results_are_in_input_pixels() {
        // A real 320x240 CamVid frame, and the same frame at 640x480 by pixel replication:
        // its work images (2x2 and 4x4 block means) are exactly those of the small frame, so
        // every result must be the small frame's mapped by x_in = (x + 0.5)·2 − 0.5.
        let small_frame = camvid();
        assert_eq!(small_frame.dimensions(), (320, 240));
        let big_frame = RgbImage::from_fn(640, 480, |x, y| *small_frame.get_pixel(x / 2, y / 2));
        let params = PipelineParams::default();
        let small = Pipeline::new(params.clone())
            .unwrap()
            .step(&small_frame)
            .unwrap();
        let big = Pipeline::new(params).unwrap().step(&big_frame).unwrap();
        let m = PixelMap::new((320, 240), (640, 480)).unwrap();
        assert_eq!((big.width, big.height), (640, 480));
        assert!(small.road.vp.is_some(), "{:?}", small.road);
        assert_eq!(big.road, road_to_input(&small.road, &m));
        assert_eq!(
            big.fused,
            small.fused.as_ref().map(|f| road_to_input(f, &m))
        );
        assert_eq!(big.gist, small.gist);
        assert_eq!(big.points.len(), small.points.len());
        for (b, s) in big.points.iter().zip(&small.points) {
            assert_eq!((b.x, b.y), (m.x(s.x), m.y(s.y)));
        }
        for (b, s) in big.regions.iter().zip(&small.regions) {
            assert_eq!(*b, s.map(|v| v * 2.0));
        }
        // The mapped points stay inside the input image.
        for p in &big.points {
            assert!((0.0..640.0).contains(&p.x) && (0.0..480.0).contains(&p.y));
        }
        assert_eq!(small.points.len(), small.features.len());
    }

    #[test]
    fn road_mapping_by_pixel_centers() {
        let est = RoadEstimate {
            method: RoadMethod::Hough,
            vp: Some(Point2::new(0.0, 10.0)),
            left: None,
            right: None,
            center_x: Some(159.0),
            center_y: 0.0,
            heading_deg: Some(3.0),
            lateral_offset_m: Some(0.5),
            confidence: 1.0,
            reason: None,
        };
        let m = PixelMap::new((320, 240), (640, 480)).unwrap();
        let r = road_to_input(&est, &m);
        assert_eq!(r.vp, Some(Point2::new(0.5, 20.5)));
        assert_eq!(r.center_x, Some(318.5));
        assert_eq!(r.center_y, 0.5);
        assert_eq!((r.heading_deg, r.lateral_offset_m), (Some(3.0), Some(0.5)));
    }

    #[test]
    fn bad_frames_and_params_are_typed_errors() {
        let mut p = Pipeline::new(PipelineParams::default()).unwrap();
        assert!(matches!(
            p.step(&RgbImage::new(0, 0)),
            Err(VisionError::EmptyImage { .. })
        ));
        assert!(matches!(
            p.step(&RgbImage::new(63, 48)),
            Err(VisionError::TooSmall { .. })
        ));
        assert!(matches!(
            p.step(&RgbImage::new(400, 64)),
            Err(VisionError::UnsupportedAspect { .. })
        ));
        assert!(matches!(
            p.step(&RgbImage::new(64, 129)),
            Err(VisionError::UnsupportedAspect { .. })
        ));
        let bad = PipelineParams {
            road_width: 8,
            ..Default::default()
        };
        assert!(matches!(
            Pipeline::new(bad),
            Err(VisionError::InvalidParameter {
                name: "road_width",
                ..
            })
        ));
    }

    #[test]
    fn a_new_frame_size_restarts_the_trackers() {
        let mut p = Pipeline::new(PipelineParams {
            fused: false,
            ..Default::default()
        })
        .unwrap();
        p.step(&road_frame(320, 240)).unwrap();
        let r = p.step(&road_frame(400, 300)).unwrap();
        assert_eq!((r.width, r.height), (400, 300));
        assert_eq!(
            p.road_estimators().0.unwrap().camera().height,
            240,
            "road stage at 320x240 for a 4:3 frame"
        );
        assert!(p.last_front_end().is_some());
        p.reset();
        assert!(p.last_front_end().is_none());
    }
}
