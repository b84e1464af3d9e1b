#![doc = include_str!("../README.md")]
#![deny(missing_docs)]
#![cfg_attr(docsrs, feature(doc_cfg))]

pub mod astar;
pub mod dwa;
pub mod elastic_band;
pub mod error;
pub mod fallback;
pub mod footprint;
pub mod heading;
pub mod local_planning;
pub mod navigator;
pub mod nearness_diagram;
pub mod robot;

pub use error::NavError;

/// Most laser points the dynamic window approach, the elastic band and the local planner
/// accept in one call (2¹⁶; a 2-D laser gives about a thousand): their time grows with the
/// number of points times the candidates or path points examined.
pub const MAX_OBSTACLES: usize = 1 << 16;

/// The README example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
