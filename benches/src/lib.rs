//! Shared helpers for the beobot benchmarks.
