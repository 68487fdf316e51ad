//! How a lift solve ended, whichever NLP solver ran it, and what it measured.
//!
//! The entry point here is [`SolveStatus`] (the `status` of `summary.json` and
//! `trajectory.json`); [`SolverStats`] is the `solver` entry of `summary.json`.

use crate::ipm::{IpmStatus, IpmTiming};
use crate::sqp::{SqpStatus, Timing};
use serde::{Deserialize, Serialize};
use std::fmt;

/// How a solve ended: the statuses of both NLP solvers ([`SqpStatus`], [`IpmStatus`]) in one
/// enum, serialized as their snake-case names (`solved`, `acceptable_solved`, ...).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SolveStatus {
    /// Converged to the strict tolerances (either solver).
    Solved,
    /// SQP: converged to the acceptable tolerances ([`SqpStatus::AcceptableSolved`]).
    AcceptableSolved,
    /// IPM: converged to the acceptable tolerance ([`IpmStatus::Acceptable`]).
    Acceptable,
    /// The iteration limit was reached (either solver).
    MaxIterations,
    /// The wall-time limit was reached (either solver: [`SqpStatus::TimeLimit`],
    /// [`IpmStatus::TimeLimit`]).
    TimeLimit,
    /// No feasible point nearby: the constraint violation is stationary but positive (either
    /// solver).
    LocallyInfeasible,
    /// IPM: the restoration phase found no point acceptable to the filter.
    RestorationFailed,
    /// A callback or the linear algebra failed (either solver).
    NumericalError,
    /// SQP: no step length satisfied the line search.
    LineSearchFailed,
    /// SQP: a QP subproblem could not be solved.
    QpFailed,
    /// SQP: the progress callback requested the stop.
    UserStop,
}

impl SolveStatus {
    /// True when the solve converged: [`SolveStatus::Solved`], [`SolveStatus::AcceptableSolved`]
    /// or [`SolveStatus::Acceptable`].
    pub fn is_success(self) -> bool {
        matches!(self, Self::Solved | Self::AcceptableSolved | Self::Acceptable)
    }

    /// Snake-case name (as serialized).
    pub fn name(self) -> &'static str {
        match self {
            Self::Solved => "solved",
            Self::AcceptableSolved => "acceptable_solved",
            Self::Acceptable => "acceptable",
            Self::MaxIterations => "max_iterations",
            Self::TimeLimit => "time_limit",
            Self::LocallyInfeasible => "locally_infeasible",
            Self::RestorationFailed => "restoration_failed",
            Self::NumericalError => "numerical_error",
            Self::LineSearchFailed => "line_search_failed",
            Self::QpFailed => "qp_failed",
            Self::UserStop => "user_stop",
        }
    }
}

impl fmt::Display for SolveStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl From<SqpStatus> for SolveStatus {
    fn from(s: SqpStatus) -> Self {
        match s {
            SqpStatus::Solved => Self::Solved,
            SqpStatus::AcceptableSolved => Self::AcceptableSolved,
            SqpStatus::MaxIterations => Self::MaxIterations,
            SqpStatus::TimeLimit => Self::TimeLimit,
            SqpStatus::LocallyInfeasible => Self::LocallyInfeasible,
            SqpStatus::NumericalError => Self::NumericalError,
            SqpStatus::LineSearchFailed => Self::LineSearchFailed,
            SqpStatus::QpFailed => Self::QpFailed,
            SqpStatus::UserStop => Self::UserStop,
        }
    }
}

impl From<IpmStatus> for SolveStatus {
    fn from(s: IpmStatus) -> Self {
        match s {
            IpmStatus::Solved => Self::Solved,
            IpmStatus::Acceptable => Self::Acceptable,
            IpmStatus::MaxIterations => Self::MaxIterations,
            IpmStatus::TimeLimit => Self::TimeLimit,
            IpmStatus::LocallyInfeasible => Self::LocallyInfeasible,
            IpmStatus::RestorationFailed => Self::RestorationFailed,
            IpmStatus::NumericalError => Self::NumericalError,
        }
    }
}

/// The `solver` entry of `summary.json`: what the solver measured, common to both solvers,
/// plus each solver's own counts and timing split ([`SolverDetail`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SolverStats {
    /// Scaled primal infeasibility at the returned iterate.
    pub inf_pr: f64,
    /// Scaled dual infeasibility at the returned iterate.
    pub inf_du: f64,
    /// NLP variables.
    pub variables: usize,
    /// NLP constraints.
    pub constraints: usize,
    /// The longest single linear solve (s): the longest QP solve of the SQP, the longest
    /// factorizations-plus-solve of one IPM step.
    pub longest_linear_solve_s: f64,
    /// Why the solve ended, when the solver says more than the status (always for the IPM; for
    /// the SQP on a structured QP failure).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub message: Option<String>,
    /// The payload continuation's first stage, when the solve ran one
    /// ([`super::continuation`]); the counts above and the summary's iterations and wall time
    /// include it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub continuation: Option<super::continuation::ContinuationRecord>,
    /// For a `locally_infeasible` solve: what the solver proved, the unmet constraints and the
    /// limits at their bounds, by name ([`super::infeasibility`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub infeasibility: Option<super::infeasibility::InfeasibilityVerdict>,
    /// Every NLP solver run of the solve, in order (one, or with [`super::NlpSolver::Auto`]
    /// the SQP and then the interior point; the continuation's first stage has its own, in
    /// `continuation.light_runs`). The counts above and the summary's iterations and wall
    /// time include them all.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub runs: Vec<super::auto::SolverRun>,
    /// The solver and its own statistics (`solver`: `sqp` or `ipm`).
    #[serde(flatten)]
    pub detail: SolverDetail,
}

/// Per-solver statistics of [`SolverStats`], tagged by `solver`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "solver", rename_all = "snake_case")]
pub enum SolverDetail {
    /// The SQP ([`crate::sqp`]).
    Sqp {
        /// Wall-time split (s).
        timing_s: Timing,
        /// QP solves (including elastic and second-order-correction QPs).
        qp_solves: usize,
        /// QP iterations over all QP solves.
        qp_iterations: usize,
    },
    /// The interior point ([`crate::ipm`]).
    Ipm {
        /// Wall-time split (s).
        timing_s: IpmTimingSplit,
        /// Factorizations (including inertia-correction retries).
        factorizations: usize,
        /// KKT back-substitutions.
        kkt_solves: usize,
        /// Iterations spent in the restoration phase.
        restoration_iterations: usize,
    },
}

/// The interior point's wall-time split (s): the solver's ([`IpmTiming`]) and the structured
/// KKT backend's ([`super::KktTiming`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct IpmTimingSplit {
    /// The solver's split.
    #[serde(flatten)]
    pub solver: IpmTiming,
    /// Exact Hessian ([`super::KktTiming::hessian`]).
    pub exact_hessian: f64,
    /// Elimination: null spaces, dynamics factors, maps ([`super::KktTiming::elimination`]).
    pub elimination: f64,
    /// Reduced Hessians and metrics ([`super::KktTiming::reduction`]).
    pub reduction: f64,
    /// Stage matrices and Riccati factorizations ([`super::KktTiming::factorization`]).
    pub riccati_factorization: f64,
    /// Right-hand sides, Riccati solves, recovery ([`super::KktTiming::solve`]).
    pub kkt_solve: f64,
    /// `exact_hessian` per iteration.
    pub exact_hessian_per_iteration: f64,
    /// `exact_hessian` as a share of the solver's total (0..1).
    pub exact_hessian_share: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each solver status maps to the status of the same name, which serializes to that name and
    /// back.
    #[test]
    fn statuses_keep_the_solvers_names() {
        use IpmStatus as I;
        use SqpStatus as S;
        let sqp = [
            S::Solved,
            S::AcceptableSolved,
            S::MaxIterations,
            S::TimeLimit,
            S::LocallyInfeasible,
            S::NumericalError,
            S::LineSearchFailed,
            S::QpFailed,
            S::UserStop,
        ];
        let ipm = [
            I::Solved,
            I::Acceptable,
            I::MaxIterations,
            I::TimeLimit,
            I::LocallyInfeasible,
            I::RestorationFailed,
            I::NumericalError,
        ];
        let pairs = sqp
            .iter()
            .map(|&s| (SolveStatus::from(s), s.name(), s.is_success()))
            .chain(ipm.iter().map(|&s| (SolveStatus::from(s), s.name(), s.is_success())));
        for (status, name, success) in pairs {
            assert_eq!(status.name(), name);
            assert_eq!(status.is_success(), success, "{name}");
            let json = serde_json::to_string(&status).unwrap();
            assert_eq!(json, format!("\"{name}\""));
            assert_eq!(serde_json::from_str::<SolveStatus>(&json).unwrap(), status);
        }
        // A wall-time stop has one name whichever solver ran (issue 12).
        assert_eq!(SolveStatus::from(S::TimeLimit), SolveStatus::from(I::TimeLimit));
        assert_eq!(SolveStatus::from(S::TimeLimit).name(), "time_limit");
    }

    /// `SolverStats` writes the keys the `json!` value before it wrote (`solver` tag,
    /// flattened timing), and reads them back.
    #[test]
    fn stats_keep_their_keys_and_read_back() {
        let keys = |v: &serde_json::Value| -> Vec<String> {
            let mut k: Vec<String> = v.as_object().unwrap().keys().cloned().collect();
            k.sort();
            k
        };
        let common = SolverStats {
            inf_pr: 1e-9,
            inf_du: 2e-7,
            variables: 10,
            constraints: 8,
            longest_linear_solve_s: 0.01,
            message: None,
            continuation: None,
            infeasibility: None,
            runs: Vec::new(),
            detail: SolverDetail::Sqp {
                timing_s: Timing::default(),
                qp_solves: 3,
                qp_iterations: 40,
            },
        };
        let ipm = SolverStats {
            message: Some("solved".into()),
            detail: SolverDetail::Ipm {
                timing_s: IpmTimingSplit {
                    solver: IpmTiming::default(),
                    exact_hessian: 0.1,
                    elimination: 0.2,
                    reduction: 0.3,
                    riccati_factorization: 0.4,
                    kkt_solve: 0.5,
                    exact_hessian_per_iteration: 0.01,
                    exact_hessian_share: 0.1,
                },
                factorizations: 12,
                kkt_solves: 14,
                restoration_iterations: 0,
            },
            ..common.clone()
        };
        let top = ["constraints", "inf_du", "inf_pr", "longest_linear_solve_s", "variables"];
        let sqp_keys = ["qp_iterations", "qp_solves", "solver", "timing_s"];
        let ipm_keys = [
            "factorizations",
            "kkt_solves",
            "message",
            "restoration_iterations",
            "solver",
            "timing_s",
        ];
        for (stats, own, tag, timing) in
            [(&common, &sqp_keys[..], "sqp", 8), (&ipm, &ipm_keys[..], "ipm", 13)]
        {
            let v = serde_json::to_value(stats).unwrap();
            let mut want: Vec<String> = top.iter().chain(own).map(|k| k.to_string()).collect();
            want.sort();
            assert_eq!(keys(&v), want);
            assert_eq!(v["solver"], tag);
            assert_eq!(keys(&v["timing_s"]).len(), timing);
            assert_eq!(&serde_json::from_value::<SolverStats>(v).unwrap(), stats);
        }
    }
}
