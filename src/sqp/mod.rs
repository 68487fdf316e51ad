//! The SQP solver.
