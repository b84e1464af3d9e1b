//! Robot vision for the Beobot 2.0 service robot: saliency, gist, SIFT keypoints, vanishing
//! points, road lines and graph segmentation (dissertation chapters 3, 4 and 5).
//!
//! # Input limits
//!
//! Every entry point returns [`VisionError`] for bad input instead of panicking, hanging or
//! returning a silently wrong answer:
//!
//! - **Images.** Empty images give [`VisionError::EmptyImage`], images below an algorithm's
//!   minimum [`VisionError::TooSmall`] (SIFT 12 px per side, saliency `2^(levels−1)`, the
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
//!   [`road::heading::HeadingFilter`] hold size-independent state.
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
