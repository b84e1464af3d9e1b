//! Robot vision for the Beobot 2.0 service robot: saliency, gist, SIFT keypoints, vanishing
//! points, road lines and graph segmentation (dissertation chapters 3, 4 and 5), and the
//! chapter-5 per-frame perception that combines them.
//!
//! # Quick start
//!
//! ```
//! # #[cfg(all(feature = "saliency", feature = "road"))] {
//! use beobot_vision::pipeline::{Pipeline, PipelineParams};
//! let frame = image::RgbImage::from_fn(320, 240, |x, y| {
//!     image::Rgb([(x % 256) as u8, (y % 256) as u8, 90])
//! });
//! let mut pipeline = Pipeline::new(PipelineParams::default()).unwrap();
//! let r = pipeline.step(&frame).unwrap();
//! // Gist for localization, salient regions for landmarks, the road for steering; every
//! // coordinate in the input frame's pixels.
//! assert_eq!(r.gist.len(), 544);
//! assert_eq!(r.points.len(), r.regions.len());
//! # }
//! ```
//!
//! # Modules
//!
//! | module | what | feature | source |
//! |---|---|---|---|
//! | [`pipeline`] | the per-frame perception of chapter 5 | `saliency` + `road` | dissertation 5.2 |
//! | `frontend`, `saliency`, `normalize`, `oriented`, `attention` | saliency map, winners, salient regions | `saliency` | Itti, Koch & Niebur 1998; dissertation 5.2.1 |
//! | `gist`, `gist_classifier` | gist vector, PCA/ICA, segment classifier | `saliency` | Siagian & Itti 2007 |
//! | `salient_features`, `tracker`, `saliency_metrics` | region feature vectors (eqs. 5.2, 5.3), region tracker (3.2.1.1), fixation metrics | `saliency` | Siagian & Itti 2009 |
//! | `sift`, `matching`, `ransac`, `landmark`, `steering` | SIFT, kd-forest matching, affine/homography RANSAC, landmark matching, the chapter-3 steering vote | `sift` | Lowe 2004; Muja & Lowe 2009 |
//! | `road`, `edges`, `segmentation` | Canny/Hough road lines, Gabor VP, road region, Kalman fusion; graph segmentation | `road` | dissertation 4.2, 5.2.2.1; Kong, Audibert & Ponce 2009; Felzenszwalb & Huttenlocher 2004 |
//! | [`imageops`], [`pyramid`], [`channels`], [`gabor`] | resizing and the work-to-input pixel map, pyramids, color channels, Gabor filters | always | |
//!
//! # Features
//!
//! All on by default: `saliency`, `sift`, `road` (each builds and tests alone; `pipeline`
//! needs `saliency` and `road`), `parallel` (rayon behind the `…_parallel` entry points, which
//! run serially without it and give the same results), `serde` (derives on parameters and
//! results).
//!
//! # Checked on
//!
//! MIT1003 (saliency against human fixations), CamVid (gist segment recognition, road
//! center), the York Urban Database (road vanishing points), the Oxford graf sequence (SIFT
//! repeatability and matching); the workspace README's Figures table gives the numbers.
//!
//! # Conventions
//!
//! Pixel centers on integers; boxes `[x0, y0, x1, y1]`, end exclusive; a work-image point
//! maps to input pixels by `x_in = (x_work + 0.5)·W_in/W_work − 0.5` ([`imageops::PixelMap`]).
//!
//! # Input limits
//!
//! Every entry point returns [`VisionError`] for bad input instead of panicking, hanging or
//! returning a silently wrong answer:
//!
//! - **Images.** Empty images give [`VisionError::EmptyImage`], images below an algorithm's
//!   minimum [`VisionError::TooSmall`] (SIFT 12 px per side, saliency 32 px per side by default, [`saliency::SaliencyParams::min_size`], the
//!   Gabor VP `2^(scales−1)`). Size arithmetic is checked: buffers whose element count
//!   overflows or exceeds `isize::MAX` bytes give [`VisionError::TooLarge`], as do resampling
//!   targets above [`pyramid::MAX_UPSAMPLED_PIXELS`] that are larger than their input, and
//!   segmentation above 2^30 − 1 pixels. The library allocates in proportion to the image
//!   (SIFT about `4·(octave_layers + 3)·4/3` f32 per input pixel with upsampling,
//!   segmentation about 40 bytes per pixel, saliency a few f32 maps per pixel), so a caller
//!   facing untrusted files bounds the pixel count before decoding (the CLI checks a budget
//!   from the file header).
//! - **Parameters that size memory or loops** are bounded, each bound stated on its field:
//!   kernel sigmas ([`segmentation::MAX_SIGMA`], [`sift::MAX_SIGMA`]), Gabor half size (64)
//!   and orientations ([`gabor::MAX_ORIENTATIONS`]), pyramid levels (32; saliency 24; Gabor
//!   VP scales 16), N(.) iterations ([`normalize::MAX_ITERATIONS`]), RANSAC iterations
//!   ([`ransac::MAX_ITERATIONS`]), kd-forest trees ([`matching::MAX_TREES`]), classifier
//!   layers and epochs ([`gist_classifier::MAX_LAYER`], [`gist_classifier::MAX_EPOCHS`]),
//!   PCA dimension ([`gist::MAX_DIMENSION`]), heading-filter capacity and bins, tracker
//!   template and search radius, road-line tracking range
//!   ([`road::lines::MAX_TRACK_RANGE`]), work images (Gabor VP 640 px wide and
//!   at most [`road::gabor_vp::MAX_WORK_PIXELS`], narrower for tall frames;
//!   road region 1024 per side), Hough accumulators.
//! - **Float parameters** (thresholds, sigmas, weights, ratios, probabilities) must be finite
//!   and inside their documented range: NaN or ±inf is [`VisionError::InvalidParameter`],
//!   never a NaN result. Lowe's ratio must be in (0, 1], RANSAC's confidence in (0, 1).
//! - **No answer is an answer.** A uniform or featureless frame has no Gabor vanishing point
//!   ([`road::gabor_vp::GaborVpParams::min_response`] is an absolute floor on the filter energy);
//!   road centers are `None` rather than outside the image; VPs are finite (they may lie
//!   outside the image: the road estimators search camera directions).
//! - **Stateful estimators across frame sizes.** [`road::hough::HoughRoadTracker`] refuses a
//!   frame of another size ([`VisionError::FrameSizeChanged`]: its parameters are sized for
//!   the first); [`road::gabor_boundary::GaborRoadTracker`] and [`road::fusion::FusedRoadEstimator`]
//!   reset their state; [`tracker::RegionTrack`] restarts at the rescaled position
//!   ([`tracker::TrackStatus::Reset`]); [`road::region::RoadRegionEstimator`] and
//!   [`road::heading::HeadingFilter`] hold size-independent state;
//!   [`frontend::FrontEnd`] and [`saliency::SaliencyWorkspace`] drop the buffers they keep
//!   for the next frame and start afresh.
#![deny(missing_docs)]
#![cfg_attr(docsrs, feature(doc_cfg))]

#[cfg(feature = "saliency")]
pub mod attention;
pub mod channels;
#[cfg(feature = "road")]
pub mod edges;
pub mod error;
#[cfg(feature = "saliency")]
pub mod frontend;
pub mod gabor;
#[cfg(feature = "saliency")]
pub mod gist;
#[cfg(feature = "saliency")]
pub mod gist_classifier;
pub mod imageops;
#[cfg(feature = "sift")]
pub mod landmark;
#[cfg(feature = "sift")]
pub mod matching;
#[cfg(feature = "saliency")]
pub mod normalize;
mod numeric;
#[cfg(feature = "saliency")]
pub mod oriented;
mod par;
#[cfg(all(feature = "saliency", feature = "road"))]
pub mod pipeline;
#[cfg(feature = "saliency")]
mod pool;
pub mod pyramid;
#[cfg(feature = "sift")]
pub mod ransac;
#[cfg(feature = "road")]
pub mod road;
#[cfg(feature = "saliency")]
pub mod saliency;
#[cfg(feature = "saliency")]
pub mod saliency_metrics;
#[cfg(any(feature = "saliency", feature = "sift"))]
pub mod salient_features;
#[cfg(feature = "road")]
pub mod segmentation;
#[cfg(feature = "sift")]
pub mod sift;
#[cfg(feature = "sift")]
pub mod steering;
#[cfg(feature = "saliency")]
pub mod tracker;

pub use error::VisionError;

// The road modules' paths before they moved into `road` (kept for one release).
#[cfg(feature = "road")]
#[doc(hidden)]
pub use road::{
    fusion as road_fusion, gabor_boundary as road_boundary, gabor_vp, heading as heading_filter,
    hough as road_tracker, hough_vp as vanishing_point, lines as road_lines, region as road_region,
};
