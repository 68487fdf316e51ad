//! Sparse nonlinear programs: the interface the SQP solver works on.
