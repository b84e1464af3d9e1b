//! Robot vision for the Beobot 2.0 service robot: saliency, gist, SIFT keypoints, vanishing
//! points, road lines and graph segmentation (dissertation chapters 3, 4 and 5).
#![deny(missing_docs)]

pub mod error;
pub mod matching;
pub mod ransac;
pub mod sift;

pub use error::VisionError;
