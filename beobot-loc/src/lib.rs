//! beobot-loc (filled by its issue).
#![deny(missing_docs)]
