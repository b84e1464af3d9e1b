//! Topological map of dissertation 5.2.1 (being built).
