//! How much memory and time a lift solve will take, estimated before any large allocation, and
//! the guard that refuses a problem beyond a memory bound.
//!
//! The entry point here is [`SizeEstimate::of`]. It transcribes the problem with one and two
//! intervals to count the constraint Jacobian's nonzeros per interval (exact), and scales them by
//! per-nonzero costs measured on our problems (below); [`SizeEstimate::check`] refuses an estimate
//! above a bound. [`solve_problem`](super::solve_problem) runs both before transcribing (bound
//! [`super::SolveOptions::max_memory`], default [`DEFAULT_MAX_MEMORY`]).
//!
//! Calibration (peak RSS slopes from `/usr/bin/time -f %M sqp-solve solve P --intervals N
//! --max-iter 1`, N = 200 to 4000 on the hybrid arm, 60 to 240 on RH5; bytes per interval divided
//! by the Jacobian nonzeros per interval): hybrid arm tree 550, full 356 (sparse QP path 577), RH5
//! tree 512, full 346. [`BYTES_PER_NONZERO`] takes the largest, so the estimate errs high (by up
//! to 1.6x on the full models). Time per SQP iteration: 0.5 to 3 µs per nonzero with the
//! structured QP (RH5 full N = 120: 0.209 s per iteration; hybrid arm N = 1000: 1.2 s), 36 to
//! 92 µs with the sparse QP path (hybrid arm N = 200, 1000).

use super::problem::LiftProblem;
use super::transcription::EulerTranscription;
use crate::nlp::Nlp;
use crate::Error;

/// Heap bytes per constraint-Jacobian nonzero and interval (see the module documentation).
pub const BYTES_PER_NONZERO: f64 = 600.0;
/// Fixed part of the memory use: the binary, the model and the solver's setup (bytes).
pub const BASE_BYTES: f64 = 16e6;
/// Seconds per Jacobian nonzero and SQP iteration with the structured QP.
pub const SECONDS_PER_NONZERO_STRUCTURED: f64 = 1.5e-6;
/// Seconds per Jacobian nonzero and SQP iteration with the sparse QP path.
pub const SECONDS_PER_NONZERO_SPARSE: f64 = 6e-5;
/// Default memory bound of a solve: 4 GB.
pub const DEFAULT_MAX_MEMORY: f64 = 4e9;
/// A solve estimated to need more memory than this (bytes), or more time per SQP iteration than
/// [`LARGE_ITERATION_SECONDS`], is large: its estimate is printed before it starts.
pub const LARGE_BYTES: f64 = 1e9;
/// See [`LARGE_BYTES`] (s).
pub const LARGE_ITERATION_SECONDS: f64 = 2.0;

/// A problem refused because its estimated memory exceeds the bound.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error(
    "problem `{problem}` is too large: N = {intervals} intervals need an estimated {:.1} GB of \
     memory ({:.0} kB per interval), more than the bound of {:.1} GB; use fewer intervals, or \
     raise the bound (`--max-memory GB` on the command line, `SolveOptions::max_memory` in the \
     library) if the machine has the memory",
    .bytes / 1e9, .bytes_per_interval / 1e3, .bound / 1e9
)]
pub struct TooLarge {
    /// Problem name.
    pub problem: String,
    /// Intervals N.
    pub intervals: usize,
    /// Estimated bytes.
    pub bytes: f64,
    /// Estimated bytes per interval.
    pub bytes_per_interval: f64,
    /// The bound (bytes).
    pub bound: f64,
}

/// Estimated memory and time of a solve.
#[derive(Clone, Debug, PartialEq)]
pub struct SizeEstimate {
    /// Problem name.
    pub problem: String,
    /// Intervals N.
    pub intervals: usize,
    /// Constraint-Jacobian nonzeros per interval (exact).
    pub nonzeros_per_interval: usize,
    /// Estimated memory per interval (bytes).
    pub bytes_per_interval: f64,
    /// Estimated peak memory (bytes).
    pub bytes: f64,
    /// Estimated time per SQP iteration (s).
    pub seconds_per_iteration: f64,
}

impl SizeEstimate {
    /// Estimates the solve of `problem` (with the structured QP or the sparse QP path).
    pub fn of(problem: &LiftProblem, structured_qp: bool) -> Result<Self, Error> {
        let nonzeros = |n: usize| -> Result<usize, Error> {
            let mut small = problem.clone();
            small.intervals = n;
            Ok(EulerTranscription::new(small, None)?.jacobian_pattern().len())
        };
        let per = nonzeros(2)?.saturating_sub(nonzeros(1)?);
        let n = problem.intervals as f64;
        let bytes_per_interval = BYTES_PER_NONZERO * per as f64;
        let per_nonzero =
            if structured_qp { SECONDS_PER_NONZERO_STRUCTURED } else { SECONDS_PER_NONZERO_SPARSE };
        Ok(SizeEstimate {
            problem: problem.name.clone(),
            intervals: problem.intervals,
            nonzeros_per_interval: per,
            bytes_per_interval,
            bytes: BASE_BYTES + n * bytes_per_interval,
            seconds_per_iteration: n * per as f64 * per_nonzero,
        })
    }

    /// Whether the estimate is worth printing before the solve ([`LARGE_BYTES`]).
    pub fn is_large(&self) -> bool {
        self.bytes > LARGE_BYTES || self.seconds_per_iteration > LARGE_ITERATION_SECONDS
    }

    /// Refuses an estimate above `bound` bytes (`f64::INFINITY`: no bound).
    pub fn check(&self, bound: f64) -> Result<(), TooLarge> {
        if self.bytes <= bound {
            return Ok(());
        }
        Err(TooLarge {
            problem: self.problem.clone(),
            intervals: self.intervals,
            bytes: self.bytes,
            bytes_per_interval: self.bytes_per_interval,
            bound,
        })
    }
}

impl std::fmt::Display for SizeEstimate {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "size estimate: N = {} intervals, about {:.2} GB of memory and {:.1} s per SQP \
             iteration (typically 7 to 30 iterations)",
            self.intervals,
            self.bytes / 1e9,
            self.seconds_per_iteration
        )
    }
}
