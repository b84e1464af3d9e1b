#![doc = include_str!("../README.md")]
#![deny(missing_docs)]
#![cfg_attr(docsrs, feature(doc_cfg))]

pub mod beopilot;
mod error;
pub mod gx2;
#[cfg(feature = "io")]
pub mod io;
pub mod nmea;
pub mod odometry;
pub mod pni;
pub mod sabertooth;
pub mod scip;
pub mod stream;

pub use error::HwError;

/// The README example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
