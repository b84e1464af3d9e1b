//! The error type shared by beobot-nav's planners.

/// What can go wrong in a local planner. Every function lists the variants it returns.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum NavError {
    /// An input that must hold at least one element is empty (for example the path given to
    /// the elastic band). Pass a non-empty slice.
    #[error("`{what}` is empty")]
    EmptyInput {
        /// Which argument was empty.
        what: &'static str,
    },
    /// An input holds NaN or an infinite value. Filter invalid sensor readings first.
    #[error("`{what}` contains a non-finite value at index {index}")]
    NonFinite {
        /// Which argument held the value.
        what: &'static str,
        /// Index of the first offending element (0 for a scalar argument).
        index: usize,
    },
    /// A parameter is outside its valid range.
    #[error("invalid parameter `{name}`: {reason}")]
    InvalidParameter {
        /// The parameter's field name.
        name: &'static str,
        /// Why it was rejected.
        reason: &'static str,
    },
    /// Two inputs that must have the same length do not (for example scan ranges and angles).
    #[error("length mismatch: {expected} vs {actual}")]
    LengthMismatch {
        /// Length of the first input.
        expected: usize,
        /// Length of the second input.
        actual: usize,
    },
    /// Every candidate command of the dynamic window collides or cannot brake in time. The
    /// Beobot then rotates in place (dissertation 5.2.2.3).
    #[error("no admissible command among {evaluated} candidates")]
    NoAdmissibleCommand {
        /// How many (v, w) pairs were simulated.
        evaluated: usize,
    },
    /// The nearness diagram found no region wide enough for the robot (`regions` were
    /// examined). Stop, or rotate in place to look for one.
    #[error("no navigable region among {regions}")]
    NoNavigableRegion {
        /// Number of regions between discontinuities.
        regions: usize,
    },
    /// An input slice is longer than the documented limit of the function it was given to
    /// (for example more laser points than [`crate::MAX_OBSTACLES`]). Thin
    /// or crop the input first.
    #[error("`{what}` holds {len} elements, more than the limit of {max}")]
    TooLarge {
        /// Which argument was too long.
        what: &'static str,
        /// Its length.
        len: usize,
        /// The limit.
        max: usize,
    },
    /// A* failed for a reason other than "no path" (the grid exceeds the search's cell
    /// limit, its cell count does not match its size, or the path cost overflows the
    /// search's ordering); the local planner reports it rather than falling back.
    #[error("A* search failed: {0}")]
    Search(#[from] crate::astar::AstarError),
    /// A grid operation of beobot-map refused its input (for example the blur of a grid too
    /// large for its neighbourhood).
    #[error("grid: {0}")]
    Grid(#[from] beobot_map::grid::GridError),
}

/// Returns [`NavError::NonFinite`] for the first non-finite coordinate of `points`.
pub(crate) fn check_points(
    what: &'static str,
    points: &[nalgebra::Point2<f32>],
) -> Result<(), NavError> {
    match points
        .iter()
        .position(|p| !(p.x.is_finite() && p.y.is_finite()))
    {
        Some(index) => Err(NavError::NonFinite { what, index }),
        None => Ok(()),
    }
}

/// Returns [`NavError::NonFinite`] if `value` is NaN or infinite.
pub(crate) fn check_finite(what: &'static str, value: f32) -> Result<(), NavError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(NavError::NonFinite { what, index: 0 })
    }
}

/// Returns [`NavError::InvalidParameter`] unless `value` is finite and strictly positive.
pub(crate) fn check_positive(name: &'static str, value: f32) -> Result<(), NavError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(NavError::InvalidParameter {
            name,
            reason: "must be finite and > 0",
        })
    }
}

/// Returns [`NavError::InvalidParameter`] with `reason` unless `lo <= value <= hi` (so NaN
/// fails too).
pub(crate) fn check_range(
    name: &'static str,
    value: f32,
    lo: f32,
    hi: f32,
    reason: &'static str,
) -> Result<(), NavError> {
    if value >= lo && value <= hi {
        Ok(())
    } else {
        Err(NavError::InvalidParameter { name, reason })
    }
}

/// Returns [`NavError::TooLarge`] if `len > max`.
pub(crate) fn check_len(what: &'static str, len: usize, max: usize) -> Result<(), NavError> {
    if len > max {
        Err(NavError::TooLarge { what, len, max })
    } else {
        Ok(())
    }
}

/// Returns [`NavError::InvalidParameter`] unless `value` is finite and non-negative.
pub(crate) fn check_non_negative(name: &'static str, value: f32) -> Result<(), NavError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(NavError::InvalidParameter {
            name,
            reason: "must be finite and >= 0",
        })
    }
}
