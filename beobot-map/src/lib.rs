//! Maps for the Beobot 2.0 service robot: occupancy grids (with MovingAI, ROS `map_server`
//! and CARMEN log readers), the robot-centric local grid of dissertation 5.2.2, and the
//! topological map of 5.2.1.
#![deny(missing_docs)]
#![cfg_attr(docsrs, feature(doc_cfg))]

pub mod blur;
pub mod carmen;
pub mod grid;
pub mod local_grid;
pub mod movingai;
pub mod ros;
pub mod topological;

/// The README example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
