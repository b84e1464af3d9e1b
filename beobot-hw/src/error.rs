//! The crate's error type.

/// Why a frame, reply or command could not be decoded or built.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum HwError {
    /// The input ended before the frame did: push more bytes, or treat as cut off.
    #[error("truncated: need {needed} bytes, have {got}")]
    Truncated {
        /// Bytes the frame needs.
        needed: usize,
        /// Bytes available.
        got: usize,
    },
    /// A checksum or CRC did not match; the frame is corrupt.
    #[error("bad checksum: computed {computed:#x}, frame says {received:#x}")]
    BadChecksum {
        /// Checksum computed over the received bytes.
        computed: u32,
        /// Checksum carried by the frame.
        received: u32,
    },
    /// A field is missing or not in the protocol's format.
    #[error("malformed {what}")]
    Malformed {
        /// Which field or part of the frame.
        what: &'static str,
    },
    /// A frame or command identifier this codec does not know.
    #[error("unknown identifier {id:#x}")]
    Unknown {
        /// The identifier (command byte, frame id).
        id: u32,
    },
    /// A command parameter outside its valid range.
    #[error("{what} out of range: {value}")]
    OutOfRange {
        /// Which parameter.
        what: &'static str,
        /// The offending value.
        value: i64,
    },
    /// The device answered with an error status (raw status characters or code).
    #[error("device status {status}")]
    Status {
        /// The status as the device sent it (e.g. SCIP `"0D"`).
        status: String,
    },
}

/// Shorthand for a malformed-field error.
pub(crate) fn malformed(what: &'static str) -> HwError {
    HwError::Malformed { what }
}
