//! Rigid-body algorithms.
