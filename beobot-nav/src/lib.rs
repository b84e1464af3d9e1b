//! beobot-nav (filled by its issue).
#![deny(missing_docs)]
