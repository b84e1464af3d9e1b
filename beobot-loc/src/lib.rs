//! Localization back end of the Beobot 2.0 service robot (dissertation 5.2.1, 2.5.2.3):
//! Kalman fusion of wheel encoders and IMU ([`odometry`]), Monte-Carlo localization over
//! (segment, fraction) particles on beobot-map's topological map ([`mcl`]), latency
//! compensation of late observations ([`latency`]) and the prioritized, deterministic
//! parallel landmark database search ([`landmark_search`]).
//!
//! Observations come in as plain data (per-segment gist likelihoods, matched database
//! locations); landmark matching itself is a function the caller passes in, so this crate
//! does not depend on any vision code.
#![deny(missing_docs)]
#![cfg_attr(docsrs, feature(doc_cfg))]

mod error;
pub mod landmark_search;
pub mod latency;
pub mod mcl;
pub mod odometry;

pub use error::LocError;

/// The README example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
