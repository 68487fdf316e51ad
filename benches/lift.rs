//! `cargo bench --bench lift`: the RH5 15 kg lift (problems/rh5_lift_15kg.toml, model read from
//! `../shared/models/rh5v2` or `$RH5V2_DIR`) solved end to end with the default solver
//! (structured QP backend).
//!
//! Rows: the full model at N = 30, 60, 120, 240 intervals (same 1.2 s duration, so dt = 1.2/N),
//! then the tree variants (lower, middle, upper limits) at the same N. Printed per row: status, wall
//! time of the solve, SQP iterations, QP solve time per iteration and its share of the wall time,
//! derivative (evaluation + Hessian) time per iteration. The rows also go to
//! `target/lift_bench.json`. The scaling lines compare N = 240 with N = 30 per variant (linear
//! growth: ratio ≤ 8) for the time per SQP iteration, per QP solve and per interior-point
//! iteration.
//!
//! Each row is the fastest of `LIFT_BENCH_REPEATS` rounds of solves (default 3; the machine is
//! shared, and the minimum is the least disturbed measurement); a round solves a case
//! `max(1, 120 / N)` times (4 at N = 30, 2 at N = 60), so that the short solves, whose times vary
//! the most in relative terms, are sampled as long as the N = 120 ones. The JSON rows also carry
//! every solve's wall time (`wall_s_all`).
//!
//! The Crocoddyl figures printed at the end are cited, not measured here: the reference paper
//! (`../shared/reference/paper.md`) reports 412 ms per iteration and about 1.5 h in total for the
//! full hybrid model, 31 ms per iteration and 3.9 s for the tree model (i7-10750H); the project's
//! own runs of the Crocoddyl reference on this machine class took about 42 s (full) and
//! 0.2–0.8 s (tree).

use hybrid_trajopt::io::problem_file::{ProblemFile, VariantKind};
use hybrid_trajopt::model::TreeLimitSet;
use hybrid_trajopt::ocp::{solve_problem, LiftProblem, SolveOptions};
use hybrid_trajopt::ProblemOptions;
use std::path::PathBuf;
use std::time::Instant;

struct Row {
    variant: String,
    n: usize,
    status: String,
    wall: f64,
    iterations: usize,
    qp: f64,
    qp_iterations: usize,
    qp_solves: usize,
    wall_all: Vec<f64>,
    derivatives: f64,
    /// QP assembly and setup (Jacobian/Hessian scatter, scaling, backend setup).
    assembly: f64,
}

fn run(file: &ProblemFile, variant: VariantKind, limits: Option<TreeLimitSet>, n: usize) -> Row {
    let options = ProblemOptions {
        variant: Some(variant),
        tree_limits: limits,
        model_dir: Some(
            std::env::var_os("RH5V2_DIR")
                .map_or_else(|| "../shared/models/rh5v2".into(), PathBuf::from),
        ),
        intervals: Some(n),
    };
    let problem = LiftProblem::from_file(file, &options).expect("problem loads");
    let t = Instant::now();
    let result = solve_problem(problem, SolveOptions::default()).expect("solve runs");
    let wall = t.elapsed().as_secs_f64();
    let sqp = result.sqp.as_ref().expect("the lift bench runs the SQP");
    let name = match (variant, limits) {
        (VariantKind::Full, _) => "full".to_string(),
        (VariantKind::Tree, Some(l)) => format!("tree-{l:?}").to_lowercase(),
        (VariantKind::Tree, None) => "tree".to_string(),
    };
    Row {
        variant: name,
        n,
        status: sqp.status.name().to_string(),
        wall,
        iterations: sqp.iterations,
        qp: sqp.timing.qp_solve,
        qp_iterations: sqp.stats.iter().map(|s| s.qp_iterations as usize).sum(),
        qp_solves: sqp.counts.qp_solves,
        wall_all: vec![wall],
        derivatives: sqp.timing.evaluation + sqp.timing.hessian,
        assembly: sqp.timing.qp_assembly + sqp.timing.qp_setup,
    }
}

fn main() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    // The problem file resolves `${RH5V2_DIR}` relative to the working directory.
    std::env::set_current_dir(&root).expect("repository root");
    let file = ProblemFile::from_file(root.join("problems/rh5_lift_15kg.toml"))
        .expect("problems/rh5_lift_15kg.toml");
    let repeats: usize = match std::env::var("LIFT_BENCH_REPEATS") {
        Err(_) => 3,
        Ok(v) => match v.parse() {
            Ok(r) if r >= 1 => r,
            _ => panic!("LIFT_BENCH_REPEATS: expected a positive integer, found `{v}`"),
        },
    };
    let mut cases = Vec::new();
    for n in [30, 60, 120, 240] {
        cases.push((VariantKind::Full, None, n));
    }
    for l in [TreeLimitSet::Lower, TreeLimitSet::Middle, TreeLimitSet::Upper] {
        for n in [30, 60, 120, 240] {
            cases.push((VariantKind::Tree, Some(l), n));
        }
    }
    // Repeats interleaved over the cases (a slow phase of the machine does not hit one case only);
    // per case the fastest repeat is kept.
    let mut best: Vec<Option<Row>> = cases.iter().map(|_| None).collect();
    for _ in 0..repeats {
        for (i, &(variant, limits, n)) in cases.iter().enumerate() {
            for _ in 0..(120 / n).max(1) {
                let r = run(&file, variant, limits, n);
                best[i] = Some(match best[i].take() {
                    None => r,
                    Some(mut b) => {
                        let mut all = std::mem::take(&mut b.wall_all);
                        all.push(r.wall);
                        let mut keep = if r.wall < b.wall { r } else { b };
                        keep.wall_all = all;
                        keep
                    }
                });
            }
        }
    }
    let rows: Vec<Row> = best.into_iter().flatten().collect();
    println!("(fastest of {repeats} rounds per row; a round solves a case max(1, 120 / N) times)");
    println!("RH5 lift 15 kg, structured QP backend (measured)");
    println!(
        "{:<12} {:>4} {:<10} {:>8} {:>4} {:>9} {:>6} {:>9} {:>9} {:>7} {:>11}",
        "variant",
        "N",
        "status",
        "wall[s]",
        "its",
        "qp/it[s]",
        "qp%",
        "deriv/it",
        "asm/it",
        "ipm its",
        "ms/ipm it"
    );
    for r in &rows {
        let it = r.iterations.max(1) as f64;
        println!(
            "{:<12} {:>4} {:<10} {:>8.3} {:>4} {:>9.4} {:>5.1}% {:>9.4} {:>9.4} {:>7} {:>11.2}",
            r.variant,
            r.n,
            r.status,
            r.wall,
            r.iterations,
            r.qp / it,
            100.0 * r.qp / r.wall.max(1e-12),
            r.derivatives / it,
            r.assembly / it,
            r.qp_iterations,
            1e3 * r.qp / r.qp_iterations.max(1) as f64
        );
    }
    let find = |v: &str, n: usize| rows.iter().find(|r| r.variant == v && r.n == n);
    for v in ["full", "tree-lower", "tree-middle", "tree-upper"] {
        if let (Some(a), Some(b)) = (find(v, 30), find(v, 240)) {
            let per = |count: usize, t: f64| t / count.max(1) as f64;
            println!(
                "scaling {v} N=240 / N=30 (linear growth: <= 8): per SQP iteration {:.2}, per QP \
                 solve {:.2}, per interior-point iteration {:.2} (QP solves {} / {}, \
                 interior-point iterations per QP {:.1} / {:.1})",
                per(b.iterations, b.wall) / per(a.iterations, a.wall),
                per(b.qp_solves, b.wall) / per(a.qp_solves, a.wall),
                per(b.qp_iterations, b.qp) / per(a.qp_iterations, a.qp),
                a.qp_solves,
                b.qp_solves,
                a.qp_iterations as f64 / a.qp_solves.max(1) as f64,
                b.qp_iterations as f64 / b.qp_solves.max(1) as f64,
            );
        }
    }
    let full120 = rows.iter().find(|r| r.variant == "full" && r.n == 120);
    if let Some(r) = full120 {
        println!(
            "full N=120: {:.3} s, {:.1} ms per SQP iteration",
            r.wall,
            1e3 * r.wall / r.iterations.max(1) as f64
        );
    }
    println!("Crocoddyl reference (cited, not measured here):");
    println!("  paper (i7-10750H): full 412 ms per iteration, about 1.5 h total; tree 31 ms per iteration, 3.86 s");
    println!("  reference runs on this machine class: about 42 s full, 0.2-0.8 s tree");
    let json: Vec<serde_json::Value> = rows
        .iter()
        .map(|r| {
            serde_json::json!({
                "problem": "rh5_lift_15kg",
                "variant": r.variant,
                "N": r.n,
                "status": r.status,
                "wall_s": r.wall,
                "iterations": r.iterations,
                "qp_s": r.qp,
                "derivatives_s": r.derivatives,
                "assembly_s": r.assembly,
                "qp_iterations": r.qp_iterations,
                "qp_solves": r.qp_solves,
                "wall_s_all": r.wall_all,
            })
        })
        .collect();
    let out = root.join("target/lift_bench.json");
    std::fs::write(&out, serde_json::to_string_pretty(&json).expect("json")).expect("write json");
    println!("wrote {}", out.display());
}
