//! beobot-vision (filled by its issue).
#![deny(missing_docs)]
