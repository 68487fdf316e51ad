//! `cargo bench --bench mpc`: the receding-horizon controller on issue 18's acceptance case, the
//! RH5 15 kg lift (`problems/rh5_lift_15kg.toml`, model read from `../shared/models/rh5v2` or
//! `$RH5V2_DIR`) in closed loop at 100 Hz against the plant simulator with 20 % more payload
//! and a 30 N push on the left hand for 0.1 s, with the file's `[mpc]` table at its horizon
//! (N = 4, the acceptance run's) and at N = 10, 20, 30 and 50 (`MPC_BENCH_HORIZONS=4,10`
//! changes the list), and at the file's horizon with a pool of 2 threads (`threads = 2`).
//!
//! Per case, printed and written to `target/mpc_bench.json`: the controller's time per tick
//! (median, p99, max; the first tick, which runs `[mpc] initial_iterations` real-time
//! iterations from the plan, is reported apart), interior-point iterations per tick, the
//! Riccati recursion's flops per interior-point iteration (counted on the stage dimensions,
//! [`hybrid_trajopt::qp::RiccatiCounters`]) and its GFLOP/s over the whole run, the share of the
//! tick time spent in it, and the closed-loop tracking (each hand's final distance to its target,
//! the largest and mean distance to the plan).
//!
//! The reference measured in the same run: a sequential dense matrix product (faer, 128 × 128,
//! the best of 50, before and after the cases) as this machine's attainable floating-point rate
//! on one core; the Riccati rate is given as a fraction of it, both averaged over the run (which
//! includes time lost to other jobs on a loaded machine) and for the fastest factorization (the
//! least disturbed one, comparable with the best-of reference). On a shared machine the times vary with the
//! load; the ratios are the figures to compare between runs.

use faer::{Accum, Mat, Par};
use hybrid_trajopt::io::problem_file::ProblemFile;
use hybrid_trajopt::mpc::{run_closed_loop, Mpc, MpcSettings, RtiTiming};
use hybrid_trajopt::ocp::static_efforts;
use hybrid_trajopt::ocp::{solve_problem, LiftProblem, SolveOptions, Trajectory};
use hybrid_trajopt::sim::{payload_scaled_model, Plant, PlantSettings, Push};
use hybrid_trajopt::ProblemOptions;
use nalgebra::Vector3;
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;

/// GFLOP/s of a sequential n × n matrix product (faer), the best of `repeats`.
fn gemm_gflops(n: usize, repeats: usize) -> f64 {
    let a = Mat::<f64>::from_fn(n, n, |i, j| ((i * 7 + j * 3) % 11) as f64 * 0.1);
    let b = Mat::<f64>::from_fn(n, n, |i, j| ((i * 5 + j) % 13) as f64 * 0.1);
    let mut c = Mat::<f64>::zeros(n, n);
    let mut best = f64::INFINITY;
    for _ in 0..repeats {
        let t = Instant::now();
        faer::linalg::matmul::matmul(
            c.as_mut(),
            Accum::Replace,
            a.as_ref(),
            b.as_ref(),
            1.0,
            Par::Seq,
        );
        best = best.min(t.elapsed().as_secs_f64());
    }
    std::hint::black_box(&c);
    2.0 * (n * n * n) as f64 / best / 1e9
}

/// The plant of the acceptance case.
fn plant(problem: &LiftProblem) -> Plant {
    let model = payload_scaled_model(problem.model(), 1.2).expect("payload scales");
    let (u0, _) = static_efforts(problem).expect("static efforts");
    let frame = model.frame_index("GLBase_Link").expect("left hand frame");
    let mut p = Plant::new(model, problem.q0(), problem.v0(), &u0, PlantSettings::default())
        .expect("plant builds");
    let push = Push { frame, force: Vector3::new(0.0, 0.0, -30.0), start: 0.5, duration: 0.1 };
    p.add_push(push).expect("push");
    p
}

fn case(problem: &LiftProblem, plan: &Trajectory, settings: MpcSettings) -> serde_json::Value {
    let horizon = settings.horizon;
    let ticks =
        ((plan.t.last().copied().unwrap_or(0.0) + settings.hold) * settings.rate).round() as usize;
    let mut mpc = Mpc::new(problem, plan, settings.clone()).expect("controller builds");
    let mut p = plant(problem);
    // The ticks run in the controller's own pool, whose threads keep their own counters.
    mpc.reset_riccati_counters();
    let t = Instant::now();
    let run = run_closed_loop(&mut mpc, &mut p, problem, ticks).expect("closed loop runs");
    let wall = t.elapsed().as_secs_f64();
    let c = mpc.riccati_counters();
    let s = run.summary(problem);
    let controller: f64 = run.ticks.iter().map(|t| t.solve_time).sum();
    let ipm_iterations: u32 = run.ticks.iter().map(|t| t.qp_iterations).sum();
    let per_factorization = c.factorization_flops / c.factorizations.max(1) as f64;
    let per_solve = c.solve_flops / c.solves.max(1) as f64;
    let solves_per_iteration = c.solves as f64 / c.factorizations.max(1) as f64;
    let gflops = c.flops_per_second() / 1e9;
    let riccati_time = c.factorization_time + c.solve_time;
    let final_mm: Vec<f64> = s.final_target_error.iter().map(|(_, e)| e * 1e3).collect();
    // Mean time per tick by part, the first tick (several real-time iterations) apart.
    let later = &run.ticks[run.ticks.len().min(1)..];
    let sum = later.iter().fold(RtiTiming::default(), |a, t| a.add(&t.timing));
    let per = |x: f64| x / later.len().max(1) as f64;
    let mean_tick = per(later.iter().map(|t| t.solve_time).sum::<f64>());
    let parts = json!({
        "evaluation": per(sum.evaluation), "assembly": per(sum.assembly),
        "reduction": per(sum.reduction), "ipm": per(sum.ipm), "recovery": per(sum.recovery),
        "rest": mean_tick - per(sum.evaluation + sum.assembly + sum.reduction + sum.ipm + sum.recovery),
    });
    println!(
        "N = {horizon:3}: mean tick {:.2} ms = evaluation {:.2} + assembly {:.2} + reduction {:.2} \
         + interior point {:.2} + recovery {:.2} + rest {:.2} ms",
        mean_tick * 1e3,
        per(sum.evaluation) * 1e3,
        per(sum.assembly) * 1e3,
        per(sum.reduction) * 1e3,
        per(sum.ipm) * 1e3,
        per(sum.recovery) * 1e3,
        parts["rest"].as_f64().unwrap_or(0.0) * 1e3
    );
    println!(
        "N = {horizon:3}: tick median {:6.2} ms, p99 {:6.2} ms, max {:6.2} ms (first {:.0} ms); \
         IPM it/tick median {:.0}, max {:.0}; Riccati {:.1} Mflop/factorization + {:.2} solves \
         x {:.2} Mflop, {:.2} GFLOP/s, {:.0} % of the controller time; hands {:.3?} mm from the \
         targets, max {:.2} mm from the plan; run {:.1} s",
        s.solve_time.median * 1e3,
        s.solve_time.p99 * 1e3,
        s.solve_time.max * 1e3,
        s.first_tick_time * 1e3,
        s.qp_iterations.median,
        s.qp_iterations.max,
        per_factorization / 1e6,
        solves_per_iteration,
        per_solve / 1e6,
        gflops,
        100.0 * riccati_time / controller.max(f64::MIN_POSITIVE),
        final_mm,
        s.max_reference_error * 1e3,
        wall
    );
    println!(
        "N = {horizon:3}: processor time per tick median {:6.2} ms, p99 {:6.2} ms, max {:6.2} ms; \
         wall p99 over every tick (the first included) {:6.2} ms",
        s.cpu_time.median * 1e3,
        s.cpu_time.p99 * 1e3,
        s.cpu_time.max * 1e3,
        s.solve_time_all.p99 * 1e3
    );
    json!({
        "horizon": horizon,
        "rate_hz": settings.rate,
        "ticks": ticks,
        "tick_time_s": {"median": s.solve_time.median, "p99": s.solve_time.p99,
                        "max": s.solve_time.max, "mean": s.solve_time.mean,
                        "first_tick": s.first_tick_time,
                        "p99_every_tick": s.solve_time_all.p99},
        "tick_processor_time_s": {"median": s.cpu_time.median, "p99": s.cpu_time.p99,
                                  "max": s.cpu_time.max, "mean": s.cpu_time.mean},
        "ipm_iterations_per_tick": {"median": s.qp_iterations.median, "p99": s.qp_iterations.p99,
                                    "max": s.qp_iterations.max, "mean": s.qp_iterations.mean},
        "ipm_iterations_total": ipm_iterations,
        "qp_status": s.qp_status,
        "riccati": {
            "factorizations": c.factorizations,
            "solves": c.solves,
            "flops_per_factorization": per_factorization,
            "flops_per_solve": per_solve,
            "solves_per_factorization": solves_per_iteration,
            "flops_per_ipm_iteration": per_factorization + solves_per_iteration * per_solve,
            "factorization_time_s": c.factorization_time,
            "solve_time_s": c.solve_time,
            "gflops": gflops,
            "fastest_factorization_gflops": c.fastest_factorization_rate / 1e9,
            "share_of_controller_time": riccati_time / controller.max(f64::MIN_POSITIVE),
        },
        "tracking": {
            "final_target_error_m": s.final_target_error,
            "max_reference_error_m": s.max_reference_error,
            "mean_reference_error_m": s.mean_reference_error,
            "max_loop_residual_m": s.max_loop_residual,
            "max_limit_excess": s.max_limit_excess,
        },
        "controller_time_s": controller,
        "mean_tick_parts_s": parts,
        "threads": settings.threads,
        "run_wall_s": wall,
    })
}

fn main() {
    let root = env!("CARGO_MANIFEST_DIR");
    let file = ProblemFile::from_file(format!("{root}/problems/rh5_lift_15kg.toml"))
        .expect("problem file reads");
    let options = ProblemOptions {
        model_dir: Some(
            std::env::var_os("RH5V2_DIR")
                .map_or_else(|| format!("{root}/../shared/models/rh5v2").into(), PathBuf::from),
        ),
        ..ProblemOptions::default()
    };
    let problem = LiftProblem::from_file(&file, &options).expect("problem loads");
    // The file's `[mpc]` table (its horizon is the acceptance run's) is the base of every case.
    let base = file.mpc_settings().expect("[mpc] table");
    let horizons: Vec<usize> = std::env::var("MPC_BENCH_HORIZONS")
        .ok()
        .map(|s| {
            s.split(',').map(|n| n.trim().parse().expect("MPC_BENCH_HORIZONS: N,N,...")).collect()
        })
        .unwrap_or_else(|| vec![base.horizon, 10, 20, 30, 50]);
    let load_before = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    let gemm_before = gemm_gflops(128, 50);
    println!("reference: dense 128 x 128 matrix product, one core: {gemm_before:.2} GFLOP/s");
    let t = Instant::now();
    let plan =
        solve_problem(problem.clone(), SolveOptions { log: false, ..SolveOptions::default() })
            .expect("plan solves");
    let plan_wall = t.elapsed().as_secs_f64();
    assert!(plan.success(), "the offline plan did not converge");
    println!(
        "offline plan (N = 120): {} SQP iterations, {plan_wall:.2} s",
        plan.summary.iterations
    );
    // Before and after in one run: the defaults before the relinearization and the looser
    // tolerance (N = 20, every knot relinearized each tick, tolerance 1e-8), then the current
    // defaults at each horizon.
    let before =
        MpcSettings { horizon: 20, qp_tolerance: 1e-8, relinearize: usize::MAX, ..base.clone() };
    println!("previous defaults (N = 20, every knot relinearized, tolerance 1e-8):");
    let mut cases = vec![case(&problem, &plan.trajectory, before)];
    cases[0]["label"] = json!("previous defaults: N = 20, relinearize all, qp_tolerance 1e-8");
    println!("the file's [mpc] table (N = {}) at each horizon:", base.horizon);
    for &n in &horizons {
        let mut c = case(&problem, &plan.trajectory, MpcSettings { horizon: n, ..base.clone() });
        c["label"] = json!("problem file's [mpc]");
        cases.push(c);
    }
    // The file's horizon with a pool of 2 threads (the stage loops in parallel): on a quiet
    // 2-core machine the second core takes part of the per-knot work; under load it waits.
    println!("the file's [mpc] table, a pool of 2 threads:");
    let two = MpcSettings { threads: 2, ..base.clone() };
    let mut c = case(&problem, &plan.trajectory, two);
    c["label"] = json!("problem file's [mpc], threads = 2");
    cases.push(c);
    let gemm_after = gemm_gflops(128, 50);
    let gemm = gemm_before.max(gemm_after);
    println!("reference again: {gemm_after:.2} GFLOP/s");
    for c in &cases {
        let r = c["riccati"]["gflops"].as_f64().unwrap_or(0.0);
        let f = c["riccati"]["fastest_factorization_gflops"].as_f64().unwrap_or(0.0);
        println!(
            "N = {:3}: Riccati at {:.1} % of the dense product's rate over the run, its fastest \
             factorization {f:.2} GFLOP/s ({:.1} %)",
            c["horizon"],
            100.0 * r / gemm,
            100.0 * f / gemm
        );
    }
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| s.lines().find(|l| l.starts_with("model name")).map(|l| l.to_string()))
        .unwrap_or_default();
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    let out = json!({
        "problem": "rh5_lift_15kg",
        "plant": {"payload_factor": 1.2, "push": ["GLBase_Link", [0.0, 0.0, -30.0], 0.5, 0.1],
                  "dt": PlantSettings::default().dt},
        "machine": {"cpu": cpu.trim(), "threads": std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1),
                    "loadavg": load.trim(), "loadavg_before": load_before.trim()},
        "reference_gemm_gflops": {"before": gemm_before, "after": gemm_after},
        "plan": {"iterations": plan.summary.iterations, "wall_s": plan_wall},
        "cases": cases.iter().map(|c| {
            let mut c = c.clone();
            let r = c["riccati"]["gflops"].as_f64().unwrap_or(0.0);
            let f = c["riccati"]["fastest_factorization_gflops"].as_f64().unwrap_or(0.0);
            c["riccati"]["fraction_of_gemm"] = json!(r / gemm);
            c["riccati"]["fastest_factorization_fraction_of_gemm"] = json!(f / gemm);
            c
        }).collect::<Vec<_>>(),
    });
    let path = format!("{root}/target/mpc_bench.json");
    std::fs::write(&path, serde_json::to_string_pretty(&out).expect("json")).expect("write json");
    println!("wrote {path}");
}
