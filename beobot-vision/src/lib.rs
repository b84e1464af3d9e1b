//! Robot vision for the Beobot 2.0 service robot: saliency, gist, SIFT keypoints, vanishing
//! points, road lines and graph segmentation (dissertation chapters 3, 4 and 5).
#![deny(missing_docs)]

pub mod attention;
pub mod channels;
pub mod error;
pub mod frontend;
pub mod gabor;
pub mod gist;
pub mod gist_classifier;
pub mod normalize;
pub mod pyramid;
pub mod saliency;
pub mod salient_features;
pub mod tracker;

pub use error::VisionError;
