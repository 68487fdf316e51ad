//! Running the HS suite with one backend and comparing with IPOPT (shared by the test and the
//! `hs_suite` bench).

#![allow(dead_code)]

use super::hs::{problems, HsNlp};
use super::reference::{IpoptResult, Reference};
use hybrid_trajopt::qp::QpBackend;
use hybrid_trajopt::sqp::{Solver, SqpResult, SqpSettings};
use std::time::Instant;

/// Problems where the SQP, from IPOPT's starting point, ends at a different local optimum with a
/// lower objective than IPOPT's. Each must still end `Solved`/`AcceptableSolved` and feasible;
/// the reason says why the two local solvers part ways.
pub const BETTER_LOCAL_OPTIMA: &[(&str, &str)] = &[];

/// Relative objective tolerance of the comparison: `|f − f_ipopt| ≤ 1e-6 · max(1, |f_ipopt|)`.
pub const REL_TOL: f64 = 1e-6;

/// One row of the comparison.
#[derive(Debug, Clone)]
pub struct Row {
    pub name: &'static str,
    pub backend: QpBackend,
    pub result: SqpResult,
    pub time_s: f64,
    pub ipopt: IpoptResult,
    /// `Ok(note)` if the row passes the comparison, `Err(reason)` otherwise.
    pub verdict: Result<&'static str, String>,
}

/// Settings used for the suite (library defaults, chosen backend).
pub fn settings(backend: QpBackend) -> SqpSettings {
    SqpSettings { backend, ..SqpSettings::default() }
}

/// Solves problem `nlp` with `backend`; returns the result and the wall time of the solve
/// (solver construction included).
pub fn solve(nlp: &mut HsNlp, backend: QpBackend) -> (SqpResult, f64) {
    let t = Instant::now();
    let mut solver = Solver::new(nlp, settings(backend)).expect("solver setup");
    let r = solver.solve(nlp).expect("solve input");
    (r, t.elapsed().as_secs_f64())
}

/// Compares one result with IPOPT's.
pub fn verdict(name: &str, r: &SqpResult, ip: &IpoptResult) -> Result<&'static str, String> {
    if !r.status.is_success() {
        return Err(format!("status {}", r.status.name()));
    }
    let scale = ip.objective.abs().max(1.0);
    let diff = r.objective - ip.objective;
    if diff.abs() <= REL_TOL * scale {
        return Ok("");
    }
    let documented = BETTER_LOCAL_OPTIMA.iter().find(|(n, _)| *n == name);
    match documented {
        Some((_, why)) if diff < 0.0 && r.constraint_violation <= 1e-6 => Ok(why),
        Some(_) => Err(format!(
            "documented as a better local optimum but f = {:.10e} vs IPOPT {:.10e}, violation {:.1e}",
            r.objective, ip.objective, r.constraint_violation
        )),
        None => Err(format!(
            "f = {:.10e} vs IPOPT {:.10e} (rel. diff {:.1e}, violation {:.1e})",
            r.objective,
            ip.objective,
            diff.abs() / scale,
            r.constraint_violation
        )),
    }
}

/// Runs every problem with `backend`.
pub fn run(backend: QpBackend, reference: &Reference) -> Vec<Row> {
    problems()
        .into_iter()
        .map(|p| {
            let name = p.name;
            let ipopt = reference
                .problems
                .get(name)
                .unwrap_or_else(|| panic!("{name} missing from hs_ipopt.json"))
                .clone();
            let mut nlp = HsNlp::new(p);
            let (result, time_s) = solve(&mut nlp, backend);
            let verdict = verdict(name, &result, &ipopt);
            Row { name, backend, result, time_s, ipopt, verdict }
        })
        .collect()
}

/// Human-readable table of rows.
pub fn table(rows: &[Row]) -> String {
    let mut s = format!(
        "{:<10} {:<8} {:<18} {:>17} {:>5} {:>9} | {:>17} {:>5}  verdict\n",
        "problem", "backend", "status", "objective", "iter", "time[s]", "IPOPT objective", "iter"
    );
    for r in rows {
        let v = match &r.verdict {
            Ok("") => "ok".to_string(),
            Ok(note) => format!("ok (better local optimum: {note})"),
            Err(e) => format!("FAIL: {e}"),
        };
        s.push_str(&format!(
            "{:<10} {:<8} {:<18} {:>17.10e} {:>5} {:>9.5} | {:>17.10e} {:>5}  {v}\n",
            r.name,
            r.backend.name(),
            r.result.status.name(),
            r.result.objective,
            r.result.iterations,
            r.time_s,
            r.ipopt.objective,
            r.ipopt.iterations
        ));
    }
    s
}
