//! Local navigation for the Beobot 2.0 service robot (dissertation 5.2.2.3 and 2.5.1): A* on
//! grids, the no-path fallback, elastic band, dynamic window approach, nearness diagram and
//! heading control.
#![deny(missing_docs)]

pub mod astar;
pub mod dwa;
pub mod elastic_band;
pub mod error;
pub mod fallback;
pub mod footprint;
pub mod heading;
pub mod local_planning;
pub mod nearness_diagram;

pub use error::NavError;
