//! beobot-hw (filled by its issue).
#![deny(missing_docs)]
