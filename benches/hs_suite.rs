//! `cargo bench --bench hs_suite`: the Hock-Schittkowski suite with every compiled-in QP
//! backend, side by side with IPOPT's results from the same start (tests/data/hs_ipopt.json).
//! Prints one row per problem and backend and writes the rows to `target/hs_suite.json`.
//! Times are wall times of one solve (solver construction included), the best of `REPEATS`.

#[path = "../tests/common/mod.rs"]
mod common;

use common::hs::{problems, HsNlp};
use common::reference::load;
use common::suite::{solve, verdict};
use hybrid_trajopt::qp::QpBackend;
use serde::Serialize;

const REPEATS: usize = 5;

#[derive(Serialize)]
struct Row {
    name: String,
    backend: String,
    status: String,
    objective: f64,
    ipopt_objective: f64,
    iterations: usize,
    ipopt_iterations: usize,
    time_s: f64,
    matches_ipopt: bool,
}

fn main() {
    let reference = load();
    let mut backends = vec![QpBackend::Clarabel];
    if QpBackend::Osqp.is_available() {
        backends.push(QpBackend::Osqp);
    }
    println!(
        "IPOPT reference: CasADi {}, IPOPT {} (tests/data/hs_ipopt.json)",
        reference.casadi_version, reference.ipopt_version
    );
    println!(
        "{:<10} {:<8} {:<18} {:>18} {:>5} {:>10} | {:>18} {:>5}  vs IPOPT",
        "problem", "backend", "status", "objective", "iter", "time[s]", "IPOPT objective", "iter",
    );
    let mut rows = Vec::new();
    for backend in &backends {
        let mut total = 0.0;
        for p in problems() {
            let name = p.name;
            let ip = &reference.problems[name];
            let mut best = f64::INFINITY;
            let mut last = None;
            for _ in 0..REPEATS {
                let mut nlp = HsNlp::new(p.clone());
                let (r, t) = solve(&mut nlp, *backend);
                best = best.min(t);
                last = Some(r);
            }
            let r = last.expect("at least one repeat");
            total += best;
            let v = verdict(name, &r, ip);
            let tag = match &v {
                Ok("") => "match".to_string(),
                Ok(_) => "documented difference".to_string(),
                Err(e) => format!("MISMATCH: {e}"),
            };
            println!(
                "{:<10} {:<8} {:<18} {:>18.10e} {:>5} {:>10.6} | {:>18.10e} {:>5}  {}",
                name,
                backend.name(),
                r.status.name(),
                r.objective,
                r.iterations,
                best,
                ip.objective,
                ip.iterations,
                tag
            );
            rows.push(Row {
                name: name.to_string(),
                backend: backend.name().to_string(),
                status: r.status.name().to_string(),
                objective: r.objective,
                ipopt_objective: ip.objective,
                iterations: r.iterations,
                ipopt_iterations: ip.iterations,
                time_s: best,
                matches_ipopt: matches!(v, Ok("")),
            });
        }
        let n = rows.iter().filter(|r| r.backend == backend.name()).count();
        let ok = rows.iter().filter(|r| r.backend == backend.name() && r.matches_ipopt).count();
        let iters: usize =
            rows.iter().filter(|r| r.backend == backend.name()).map(|r| r.iterations).sum();
        let ip_iters: usize =
            rows.iter().filter(|r| r.backend == backend.name()).map(|r| r.ipopt_iterations).sum();
        println!(
            "{}: {ok}/{n} match IPOPT within 1e-6; {iters} SQP iterations in total (IPOPT {ip_iters}); \
             {total:.4} s in total",
            backend.name()
        );
    }
    let dir = std::env::var("CARGO_TARGET_DIR")
        .unwrap_or_else(|_| concat!(env!("CARGO_MANIFEST_DIR"), "/target").to_string());
    let path = format!("{dir}/hs_suite.json");
    match serde_json::to_string_pretty(&rows) {
        Ok(text) => match std::fs::write(&path, text) {
            Ok(()) => println!("wrote {path} ({} rows)", rows.len()),
            Err(e) => eprintln!("cannot write {path}: {e}"),
        },
        Err(e) => eprintln!("cannot serialize rows: {e}"),
    }
}
