//! The error type of beobot-loc.

use beobot_map::topological::TopologicalMapError;

/// Errors of the localization back end.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LocError {
    /// A map query failed (invalid location, unreachable part of the map, ...).
    #[error(transparent)]
    Map(#[from] TopologicalMapError),
    /// The map has no segments, so no particle can be placed on it.
    #[error("the map has no segments")]
    EmptyMap,
    /// A parameter is out of its valid range (NaN, infinite, or beyond the bound documented
    /// on its field); the message names it.
    #[error("invalid parameter {name} = {value}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A measurement is NaN or infinite.
    #[error("non-finite measurement {name} = {value}")]
    NonFiniteInput {
        /// Which measurement.
        name: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A finite measurement is beyond its documented bound (an odometry step longer than
    /// [`MAX_STEP_M`](crate::latency::MAX_STEP_M), a wheel travel longer than
    /// [`MAX_WHEEL_STEP_M`](crate::odometry::MAX_WHEEL_STEP_M), ...).
    #[error("measurement {name} = {value} is beyond its limit {limit}")]
    InputOutOfRange {
        /// Which measurement.
        name: &'static str,
        /// The offending value.
        value: f64,
        /// The largest accepted magnitude.
        limit: f64,
    },
    /// The gist likelihood vector has the wrong length (one value per segment expected).
    #[error("gist likelihoods: {got} values for {segments} segments")]
    LikelihoodLength {
        /// Values given.
        got: usize,
        /// Segments in the map.
        segments: usize,
    },
    /// A gist likelihood is negative or not finite.
    #[error("gist likelihood {index} = {value} is not a finite non-negative number")]
    BadLikelihood {
        /// Segment index.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// Every particle got likelihood zero: the observation contradicts the whole belief.
    /// The weights are left unchanged; the caller may re-seed the filter.
    #[error("the observation has zero likelihood at every particle")]
    ZeroLikelihood,
    /// An observation's frame time lies before the kept odometry history (or is not
    /// finite), so its latency cannot be compensated.
    #[error("observation at t = {time_s} s is older than the odometry history (from {oldest_s} s)")]
    ObservationTooOld {
        /// The observation's frame time in seconds.
        time_s: f64,
        /// Oldest time still in the history.
        oldest_s: f64,
    },
    /// Odometry time stamps went backwards.
    #[error("time went backwards: {time_s} s after {last_s} s")]
    TimeNotMonotonic {
        /// The new time stamp.
        time_s: f64,
        /// The previous time stamp.
        last_s: f64,
    },
}
