//! The error type shared by beobot-vision's algorithms.

/// What can go wrong in a vision algorithm. Every function documents which variants it returns.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum VisionError {
    /// The image has zero width or height. Pass a non-empty image.
    #[error("image is empty ({width}x{height})")]
    EmptyImage {
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
    },
    /// The image is smaller than the algorithm needs (for example fewer pyramid levels than
    /// requested). Upsample the input or lower the level count.
    #[error("image {width}x{height} is too small: need at least {min_width}x{min_height}")]
    TooSmall {
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
        /// Smallest accepted width.
        min_width: u32,
        /// Smallest accepted height.
        min_height: u32,
    },
    /// A parameter is outside its valid range.
    #[error("invalid parameter `{name}`: {reason}")]
    InvalidParameter {
        /// The parameter's field name.
        name: &'static str,
        /// Why it was rejected.
        reason: String,
    },
    /// Two inputs that must agree in size do not.
    #[error("size mismatch: expected {expected:?}, got {actual:?}")]
    SizeMismatch {
        /// Expected (width, height) or length.
        expected: (u32, u32),
        /// Actual (width, height) or length.
        actual: (u32, u32),
    },
    /// Input contains NaN or infinite values.
    #[error("input contains non-finite values")]
    NonFinite,
}
