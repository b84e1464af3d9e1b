//! Robot vision for the Beobot 2.0 service robot: saliency, gist, SIFT keypoints, vanishing
//! points, road lines and graph segmentation (dissertation chapters 3, 4 and 5).
#![deny(missing_docs)]

pub mod attention;
pub mod channels;
pub mod edges;
pub mod error;
pub mod frontend;
pub mod gabor;
pub mod gabor_vp;
pub mod gist;
pub mod gist_classifier;
pub mod heading_filter;
pub mod landmark;
pub mod matching;
pub mod normalize;
mod numeric;
pub mod pyramid;
pub mod ransac;
pub mod road_boundary;
pub mod road_fusion;
pub mod road_lines;
pub mod road_region;
pub mod road_tracker;
pub mod saliency;
pub mod salient_features;
pub mod segmentation;
pub mod sift;
pub mod steering;
pub mod tracker;
pub mod vanishing_point;

pub use error::VisionError;
