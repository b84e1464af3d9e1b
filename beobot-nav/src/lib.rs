//! Local navigation for the Beobot 2.0 service robot (dissertation 5.2.2.3 and 2.5.1): A* on
//! grids, the no-path fallback, elastic band, dynamic window approach, nearness diagram and
//! heading control, the robot's motor model, and the navigation behavior that combines them.
//!
//! Every parameter that sizes memory or a loop has a documented bound, and NaN, infinite or
//! out-of-range values are typed errors ([`NavError`], [`astar::AstarError`]); the README's
//! "Input limits" table lists them all.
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
