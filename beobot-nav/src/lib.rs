//! beobot-nav (filled by its issue).
#![deny(missing_docs)]

pub mod dwa;
pub mod elastic_band;
pub mod error;
pub mod footprint;
pub mod heading;
pub mod nearness_diagram;

pub use error::NavError;
