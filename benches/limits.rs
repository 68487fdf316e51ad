//! `cargo bench --bench limits`: the lifts at the actuator limits (issue 12), solved by the
//! default solver (`auto`: the SQP, the interior point when it stalls or converges linearly),
//! the Gauss-Newton SQP alone (`--solver sqp`, "before"), optionally the interior-point method
//! alone (`--solver ipm`), and IPOPT on the same transcription (`python_ref/solve_ipopt.py`),
//! one after the other in one run; the rows go to `target/limits_bench.json`.
//!
//! Cases:
//! - the hybrid arm with the elbow actuator's force limit at 450, 200, 150, 100 and 30 N (the
//!   README's "Where the Gauss-Newton SQP is weak" table; copies of `problems/hybrid_arm_lift.toml`
//!   with `force = 450.0` of the elbow changed in a copy of its limits file);
//! - RH5 tree, lower limit set (`problems/rh5_lift_15kg.toml --variant tree --tree-limits lower`);
//! - RH5 full, N = 120, payload per hand 7.5 kg (the 15 kg lift), 12.5, 20, 25 and 30 kg (copies of
//!   the problem file with both masses changed).
//!
//! Per case and solver: status, iterations, wall time of the solve, objective and the longest
//! single linear solve (a QP for the SQP, a KKT factorization and solve for the IPM); for IPOPT
//! its status, iterations and solve time (`summary.json`'s `wall_time_s`, without building the
//! CasADi functions) and the ratio IPOPT / default solver of the wall times (`> X` when IPOPT
//! stopped at its wall-time limit: the ratio is then a lower bound); per case the machine's load
//! averages when it ended (`load_average`). RH5 runs read the model from
//! `../shared/models/rh5v2` (or `$RH5V2_DIR`). `cargo bench --profile release --bench limits`
//! runs the same code with the release build's debug info, so a built `target/release` is
//! reused instead of building every dependency again for the bench profile.
//!
//! Environment (for the bench only): `LIMITS_BENCH_CASES` (comma-separated substrings of case
//! names to run, default all), `LIMITS_BENCH_SOLVERS` (comma-separated of `auto`, `sqp`,
//! `ipm`, default `auto,sqp`: the interior point alone needs minutes on the heavy RH5 payloads), `LIMITS_BENCH_MAX_TIME` (wall-time limit per solve of ours, s,
//! default 300), `LIMITS_BENCH_IPOPT` (`0`: skip IPOPT), `LIMITS_BENCH_IPOPT_MAX_TIME` (IPOPT's
//! `max_wall_time`; default 10x the default solver's wall time on the case, within 60-600 s:
//! enough to show a 5x ratio, else IPOPT's time is reported as "> limit", with
//! `ipopt_time_limited`), `PYTHON` (default
//! `/work/venv/bin/python` if present, else `python3`). IPOPT uses the exact Hessian on the arm and the tree, and on the full RH5 model a
//! Gauss-Newton phase first (`--hessian gn-exact`: from the start the exact Hessian does not
//! converge in 25 min there, README).

use hybrid_trajopt::io::problem_file::{ProblemFile, VariantKind};
use hybrid_trajopt::model::TreeLimitSet;
use hybrid_trajopt::ocp::{solve_problem, LiftProblem, NlpSolver, SolveOptions};
use hybrid_trajopt::ProblemOptions;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// One bench case: a problem file (written by [`write_cases`]) and its variant.
struct Case {
    name: String,
    file: PathBuf,
    variant: VariantKind,
    tree_limits: Option<TreeLimitSet>,
    /// IPOPT's `--hessian` option.
    ipopt_hessian: &'static str,
}

/// Writes the problem copies into `dir` and returns the cases.
fn write_cases(dir: &Path) -> Vec<Case> {
    std::fs::create_dir_all(dir).expect("bench directory");
    let read = |p: &str| std::fs::read_to_string(format!("{ROOT}/{p}")).expect("problem file");
    let mut cases = Vec::new();
    let arm = read("problems/hybrid_arm_lift.toml");
    let arm_limits = read("problems/hybrid_arm_limits.toml");
    for f in [450, 200, 150, 100, 30] {
        let limits = arm_limits.replace("force = 450.0", &format!("force = {f}.0"));
        std::fs::write(dir.join(format!("arm_limits_{f}.toml")), limits).expect("write");
        let text = arm
            .replace("hybrid_arm_limits.toml", &format!("arm_limits_{f}.toml"))
            .replace("../models/", &format!("{ROOT}/models/"))
            .replace("name = \"hybrid_arm_lift\"", &format!("name = \"arm_elbow_{f}N\""));
        let file = dir.join(format!("arm_elbow_{f}N.toml"));
        std::fs::write(&file, text).expect("write");
        cases.push(Case {
            name: format!("arm_elbow_{f}N"),
            file,
            variant: VariantKind::Full,
            tree_limits: None,
            ipopt_hessian: "exact",
        });
    }
    let rh5 = read("problems/rh5_lift_15kg.toml")
        .replace("\"rh5v2_limits.toml\"", &format!("\"{ROOT}/problems/rh5v2_limits.toml\""));
    cases.push(Case {
        name: "rh5_tree_lower".into(),
        file: PathBuf::from(format!("{ROOT}/problems/rh5_lift_15kg.toml")),
        variant: VariantKind::Tree,
        tree_limits: Some(TreeLimitSet::Lower),
        ipopt_hessian: "exact",
    });
    for m in ["7.5", "12.5", "20", "25", "30"] {
        let name = format!("rh5_full_{m}kg_per_hand");
        let text = rh5
            .replace("mass = 7.5", &format!("mass = {m}"))
            .replace("name = \"rh5_lift_15kg\"", &format!("name = \"{name}\""));
        let file = dir.join(format!("{name}.toml"));
        std::fs::write(&file, text).expect("write");
        cases.push(Case {
            name,
            file,
            variant: VariantKind::Full,
            tree_limits: None,
            ipopt_hessian: "gn-exact",
        });
    }
    cases
}

fn env_f64(name: &str, default: f64) -> f64 {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

/// Solves `case` with `solver` (our code, in this process).
fn ours(case: &Case, solver: NlpSolver, max_time: f64) -> Value {
    let options = ProblemOptions {
        variant: Some(case.variant),
        tree_limits: case.tree_limits,
        model_dir: Some(
            std::env::var_os("RH5V2_DIR")
                .map_or_else(|| format!("{ROOT}/../shared/models/rh5v2").into(), PathBuf::from),
        ),
        intervals: None,
    };
    let file = ProblemFile::from_file(&case.file).expect("problem file");
    let problem = LiftProblem::from_file(&file, &options).expect("problem");
    let t = Instant::now();
    let r = solve_problem(
        problem,
        SolveOptions { solver, max_time: Some(max_time), ..Default::default() },
    )
    .expect("solve runs");
    let wall = t.elapsed().as_secs_f64();
    json!({
        "solver": solver.name(),
        "runs": r.summary.solver.runs,
        "status": r.summary.status,
        "iterations": r.summary.iterations,
        "wall_s": wall,
        "objective": r.summary.objective,
        "longest_linear_solve_s": r.summary.solver.longest_linear_solve_s,
    })
}

/// Solves `case` with IPOPT (`python_ref/solve_ipopt.py`, a child process).
fn ipopt(case: &Case, out: &Path, max_time: f64) -> Value {
    let python = std::env::var("PYTHON").unwrap_or_else(|_| {
        if Path::new("/work/venv/bin/python").exists() {
            "/work/venv/bin/python".into()
        } else {
            "python3".into()
        }
    });
    let mut cmd = Command::new(python);
    cmd.current_dir(ROOT)
        .arg("python_ref/solve_ipopt.py")
        .arg(&case.file)
        .arg("--out")
        .arg(out)
        .args(["--hessian", case.ipopt_hessian, "--print-level", "0"])
        .args(["--ipopt", &format!("max_wall_time={max_time}")]);
    cmd.args(["--variant", if case.variant == VariantKind::Tree { "tree" } else { "full" }]);
    if let Some(l) = case.tree_limits {
        cmd.args(["--tree-limits", &format!("{l:?}").to_lowercase()]);
    }
    let t = Instant::now();
    let run = cmd.output();
    let process = t.elapsed().as_secs_f64();
    let summary: Option<Value> = std::fs::read_to_string(out.join("summary.json"))
        .ok()
        .and_then(|s| serde_json::from_str(&s).ok());
    match (run, summary) {
        (Ok(_), Some(s)) => json!({
            "status": s["status"],
            "iterations": s["iterations"],
            "wall_s": s["wall_time_s"],
            "objective": s["objective"],
            "hessian": case.ipopt_hessian,
            "process_s": process,
        }),
        (run, _) => {
            let why = match run {
                Ok(o) => String::from_utf8_lossy(&o.stderr)
                    .chars()
                    .rev()
                    .take(600)
                    .collect::<String>()
                    .chars()
                    .rev()
                    .collect(),
                Err(e) => e.to_string(),
            };
            json!({ "status": "not_run", "error": why })
        }
    }
}

fn main() {
    let dir = PathBuf::from(format!("{ROOT}/target/limits_bench"));
    let cases = write_cases(&dir.join("problems"));
    let filter: Vec<String> = std::env::var("LIMITS_BENCH_CASES")
        .map(|s| s.split(',').map(str::to_string).collect())
        .unwrap_or_default();
    let max_time = env_f64("LIMITS_BENCH_MAX_TIME", 300.0);
    // IPOPT's wall-time limit per case: the variable's value, else 10x the default solver's
    // wall time on the case, within [60, 600] s (enough to show the 5x of issue 12, or to report
    // "> X s").
    let ipopt_time_fixed =
        std::env::var("LIMITS_BENCH_IPOPT_MAX_TIME").ok().and_then(|v| v.parse::<f64>().ok());
    let with_ipopt = std::env::var("LIMITS_BENCH_IPOPT").map_or(true, |v| v != "0");
    let kinds: Vec<NlpSolver> = std::env::var("LIMITS_BENCH_SOLVERS")
        .unwrap_or_else(|_| "auto,sqp".into())
        .split(',')
        .filter_map(|k| match k.trim() {
            "auto" => Some(NlpSolver::Auto),
            "sqp" => Some(NlpSolver::Sqp),
            "ipm" => Some(NlpSolver::Ipm),
            _ => None,
        })
        .collect();
    let mut rows = Vec::new();
    println!(
        "{:<24} {:<4} {:<18} {:>5} {:>9} {:>13} {:>9}",
        "case", "", "status", "iter", "wall s", "objective", "longest"
    );
    for case in &cases {
        if !filter.is_empty() && !filter.iter().any(|f| case.name.contains(f.as_str())) {
            continue;
        }
        let mut solvers = Vec::new();
        for solver in kinds.iter().copied() {
            let r = ours(case, solver, max_time);
            println!(
                "{:<24} {:<4} {:<18} {:>5} {:>9.3} {:>13.7e} {:>9.3}",
                case.name,
                r["solver"].as_str().unwrap_or(""),
                r["status"].as_str().unwrap_or(""),
                r["iterations"],
                r["wall_s"].as_f64().unwrap_or(f64::NAN),
                r["objective"].as_f64().unwrap_or(f64::NAN),
                r["longest_linear_solve_s"].as_f64().unwrap_or(f64::NAN),
            );
            solvers.push(r);
        }
        let ip = if with_ipopt {
            let reference = kinds
                .iter()
                .position(|&k| k == NlpSolver::Auto)
                .and_then(|i| solvers[i]["wall_s"].as_f64());
            let ours = reference.unwrap_or_else(|| {
                solvers.iter().filter_map(|r| r["wall_s"].as_f64()).fold(0.0f64, f64::max)
            });
            let limit = ipopt_time_fixed.unwrap_or((10.0 * ours).clamp(60.0, 600.0));
            let mut r = ipopt(case, &dir.join("ipopt").join(&case.name), limit);
            r["max_wall_time_s"] = json!(limit);
            println!(
                "{:<24} {:<4} {:<18} {:>5} {:>9.3} {:>13.7e}",
                case.name,
                "ipopt",
                r["status"].as_str().unwrap_or(""),
                r["iterations"],
                r["wall_s"].as_f64().unwrap_or(f64::NAN),
                r["objective"].as_f64().unwrap_or(f64::NAN),
            );
            r
        } else {
            json!({ "status": "skipped" })
        };
        let mut row = json!({ "case": case.name, "ipopt": ip, "load_average": load_average() });
        for (kind, r) in kinds.iter().zip(&solvers) {
            let wall = r["wall_s"].as_f64().unwrap_or(f64::NAN);
            row[kind.name()] = r.clone();
            row[format!("ipopt_over_{}_wall", kind.name())] =
                json!(ip["wall_s"].as_f64().map(|w| w / wall));
        }
        // IPOPT stopped by its wall-time limit: its time, and so the ratio, is a lower bound.
        row["ipopt_time_limited"] = json!(
            ip["status"] == "time_limit"
                || ip["status"].as_str().is_some_and(|s| s.contains("time"))
        );
        rows.push(row);
        // Written after every case: a long run stopped early keeps the rows it has.
        write_rows(&rows, max_time);
    }
    println!("wrote {ROOT}/target/limits_bench.json");
}

/// The machine's load averages over 1, 5 and 15 min (`/proc/loadavg`), if readable: the
/// timings of a row are comparable within the row only when the machine is shared.
fn load_average() -> Value {
    let text = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    let loads: Vec<f64> = text.split_whitespace().take(3).filter_map(|v| v.parse().ok()).collect();
    json!(loads)
}

/// Writes `target/limits_bench.json`.
fn write_rows(rows: &[Value], max_time: f64) {
    let out = json!({ "max_time_s": max_time, "cases": rows });
    let path = format!("{ROOT}/target/limits_bench.json");
    if !matches!(serde_json::to_string_pretty(&out).map(|s| std::fs::write(&path, s)), Ok(Ok(()))) {
        eprintln!("cannot write {path}");
    }
}
