//! `cargo bench --bench outputs [--features rerun]`: what the outputs of a solve cost next to the
//! solve itself, on the RH5 15 kg lift (problems/rh5_lift_15kg.toml, full model, N = 120; model
//! from `../shared/models/rh5v2` or `$RH5V2_DIR`), all in one run:
//!
//! - the solve (`solve_problem`, default options);
//! - the static figures a solve writes: `actuator_efforts.svg`, `actuator_speeds.svg`,
//!   `tracking.svg`, `loop_residual.svg` and `poses.svg` (the plan in actuator space, then the
//!   SVG text, then the files), for the full plan and for the tree-upper plan (whose poses need
//!   every knot assembled on the full model);
//! - `elbow_forces.svg` of `compare` (from the full and tree-upper plans);
//! - with the feature `rerun`: the recording `plan.rrd` of the full plan.
//!
//! Each output is the fastest of `OUTPUTS_BENCH_REPEATS` runs (default 5), the solve the fastest
//! of 3. Printed: each time, and the ratios to the solve time (the budgets: recording at
//! most 10 % of the solve, static figures at most 100 ms).

use hybrid_trajopt::io::plots::{write_compare_plots, write_plots, write_poses};
use hybrid_trajopt::io::problem_file::{ProblemFile, ProblemOptions, VariantKind};
use hybrid_trajopt::model::TreeLimitSet;
use hybrid_trajopt::ocp::{actuator_plan, solve_problem, LiftProblem, OcpResult, SolveOptions};
use std::path::{Path, PathBuf};
use std::time::Instant;

fn fastest(repeats: usize, mut f: impl FnMut()) -> f64 {
    (0..repeats.max(1))
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn load(file: &ProblemFile, variant: VariantKind) -> LiftProblem {
    let options = ProblemOptions {
        variant: Some(variant),
        tree_limits: Some(TreeLimitSet::Upper),
        model_dir: Some(
            std::env::var_os("RH5V2_DIR")
                .map_or_else(|| format!("{ROOT}/../shared/models/rh5v2").into(), PathBuf::from),
        ),
        intervals: None,
    };
    LiftProblem::from_file(file, &options).expect("problem loads")
}

/// The static figures of a solve, as `write_solution` writes them.
fn static_figures(dir: &Path, problem: &LiftProblem, r: &OcpResult) {
    write_plots(dir, problem, &r.trajectory).expect("plots");
    let plan = actuator_plan(problem, &r.trajectory).expect("plan");
    write_poses(dir, problem, &r.trajectory, &plan).expect("poses");
}

fn main() {
    let repeats: usize = match std::env::var("OUTPUTS_BENCH_REPEATS") {
        Ok(v) => v.parse().expect("OUTPUTS_BENCH_REPEATS is a count"),
        Err(_) => 5,
    };
    let root = env!("CARGO_MANIFEST_DIR");
    let file = ProblemFile::from_file(format!("{root}/problems/rh5_lift_15kg.toml"))
        .expect("problem file");
    let full = load(&file, VariantKind::Full);
    let tree = load(&file, VariantKind::Tree);
    let mut result = None;
    let solve = fastest(3, || {
        result = Some(solve_problem(full.clone(), SolveOptions::default()).expect("solve"))
    });
    let r = result.expect("solved");
    let rt = solve_problem(tree.clone(), SolveOptions::default()).expect("tree solve");
    let dir = std::env::temp_dir().join(format!("ht_outputs_bench_{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let figures = fastest(repeats, || static_figures(&dir, &full, &r));
    let figures_tree = fastest(repeats, || static_figures(&dir, &tree, &rt));
    let plans = [
        actuator_plan(&full, &r.trajectory).expect("plan"),
        actuator_plan(&tree, &rt.trajectory).expect("tree plan"),
    ];
    let elbow =
        fastest(repeats, || write_compare_plots(&dir, &full, &plans).expect("elbow figure"));
    println!(
        "RH5 15 kg lift, full model, N = {}: solve {:.3} s ({} SQP iterations)",
        full.intervals(),
        solve,
        r.summary.iterations
    );
    println!(
        "static figures of a solve (full plan):       {:7.1} ms = {:5.2} % of the solve",
        1e3 * figures,
        100.0 * figures / solve
    );
    println!("static figures of a solve (tree-upper plan): {:7.1} ms", 1e3 * figures_tree);
    println!("elbow_forces.svg (full + tree-upper):        {:7.1} ms", 1e3 * elbow);
    #[cfg(feature = "rerun")]
    {
        let rrd = dir.join("plan.rrd");
        let plan = &plans[..1];
        let recording = fastest(repeats, || {
            hybrid_trajopt::io::recording::write_recording(&rrd, &full, plan).expect("recording")
        });
        let size = std::fs::metadata(&rrd).map(|m| m.len()).unwrap_or(0);
        println!(
            "plan.rrd of the full plan:                   {:7.1} ms = {:5.2} % of the solve ({:.1} MB)",
            1e3 * recording,
            100.0 * recording / solve,
            size as f64 / 1e6
        );
    }
    #[cfg(not(feature = "rerun"))]
    println!("(the recording is measured with --features rerun)");
    let _ = std::fs::remove_dir_all(&dir);
}
