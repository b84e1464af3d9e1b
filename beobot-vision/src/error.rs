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
    /// The buffers an algorithm needs for this image size (pixels × channels × working
    /// copies) cannot be addressed: their size overflows `usize` or exceeds `isize::MAX`
    /// bytes. Bound the input size before calling (the CLI checks a pixel budget from the
    /// file header).
    #[error("image {width}x{height} is too large: {reason}")]
    TooLarge {
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
        /// Which buffer overflowed.
        reason: &'static str,
    },
    /// The image's height/width ratio is outside what the algorithm supports (the per-frame
    /// pipeline takes 1:4 ..= 2:1). Crop the frame first.
    #[error(
        "image {width}x{height}: height/width outside the 1:4 to 2:1 the per-frame pipeline supports"
    )]
    UnsupportedAspect {
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
    },
    /// A stateful estimator received a frame of another size than its state was built for,
    /// and its parameters are tied to the frame size (for example [`HoughRoadTracker`]'s
    /// rows scaled by [`HoughRoadParams::for_size`]). Build a new estimator for the new size.
    ///
    /// [`HoughRoadTracker`]: crate::road::hough::HoughRoadTracker
    /// [`HoughRoadParams::for_size`]: crate::road::hough::HoughRoadParams::for_size
    #[error("frame size changed from {expected:?} to {actual:?}; build a new estimator")]
    FrameSizeChanged {
        /// (width, height) of the frames the state belongs to.
        expected: (u32, u32),
        /// (width, height) of the new frame.
        actual: (u32, u32),
    },
}
