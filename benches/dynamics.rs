//! Dynamics benchmark: RNEA, CRBA and the RNEA derivatives on RH5v2 (and the own models), next to
//! Pinocchio timed in the same run by `python_ref/bench_pinocchio.py`.
//!
//! `cargo bench --bench dynamics` prints per algorithm our time per call, Pinocchio's (raw and
//! corrected for the Python call overhead) and the ratio ours / Pinocchio (corrected), and writes
//! the rows to `target/dynamics_bench.json`.
//!
//! Environment: `RH5V2_DIR` (default `../shared/models/rh5v2`), `PYTHON` (default
//! `python_ref/.venv/bin/python`, then `python3`).

use hybrid_trajopt::algorithms::{compute_rnea_derivatives, crba, rnea};
use hybrid_trajopt::model::sample::random_state;
use hybrid_trajopt::model::Model;
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// Best over `repeats` of the mean time per call (µs) over `iters` calls.
fn time_us(iters: usize, repeats: usize, mut f: impl FnMut()) -> f64 {
    for _ in 0..iters / 10 {
        f();
    }
    let mut best = f64::INFINITY;
    for _ in 0..repeats {
        let t = Instant::now();
        for _ in 0..iters {
            f();
        }
        best = best.min(t.elapsed().as_secs_f64() * 1e6 / iters as f64);
    }
    best
}

fn python() -> PathBuf {
    if let Ok(p) = std::env::var("PYTHON") {
        return PathBuf::from(p);
    }
    let venv = Path::new("python_ref/.venv/bin/python");
    if venv.exists() {
        venv.to_path_buf()
    } else {
        PathBuf::from("python3")
    }
}

fn pinocchio_times(urdf: &Path) -> Option<serde_json::Value> {
    let out = Command::new(python())
        .args(["python_ref/bench_pinocchio.py", "--urdf"])
        .arg(urdf)
        .arg("--json")
        .output()
        .ok()?;
    if !out.status.success() {
        eprintln!("bench_pinocchio.py failed: {}", String::from_utf8_lossy(&out.stderr));
        return None;
    }
    let text = String::from_utf8_lossy(&out.stdout);
    serde_json::from_str(text.lines().last()?).ok()
}

fn main() {
    let rh5 = std::env::var("RH5V2_DIR").unwrap_or_else(|_| "../shared/models/rh5v2".into());
    let mut models: Vec<(String, PathBuf)> =
        vec![("rh5v2".into(), Path::new(&rh5).join("RH5v2.urdf"))];
    for own in ["hybrid_arm", "four_bar"] {
        let p = PathBuf::from(format!("models/{own}.urdf"));
        if p.exists() {
            models.push((own.into(), p));
        }
    }
    let mut rows = Vec::new();
    println!(
        "{:<12} {:<18} {:>10} {:>14} {:>14} {:>8}",
        "model", "algorithm", "ours (us)", "pin raw (us)", "pin corr (us)", "ratio"
    );
    for (name, urdf) in models {
        let model = match Model::from_urdf(&urdf) {
            Ok(m) => m,
            Err(e) => {
                eprintln!("skipping {name}: {e}");
                continue;
            }
        };
        let mut data = model.create_data();
        let (q, v, a) = random_state(&model, 42);
        let (q, v, a) = (q.as_slice(), v.as_slice(), a.as_slice());
        let iters = 20_000;
        let ours = [
            (
                "rnea",
                time_us(iters, 7, || {
                    black_box(rnea(&model, &mut data, q, v, a).map(|t| t[0]).ok());
                }),
            ),
            (
                "crba",
                time_us(iters, 7, || {
                    black_box(crba(&model, &mut data, q).map(|m| m[(0, 0)]).ok());
                }),
            ),
            (
                "rnea_derivatives",
                time_us(iters / 4, 7, || {
                    black_box(compute_rnea_derivatives(&model, &mut data, q, v, a).ok());
                }),
            ),
        ];
        let pin = pinocchio_times(&urdf);
        for (algo, t) in ours {
            let raw = pin.as_ref().and_then(|p| p[format!("{algo}_us_raw")].as_f64());
            let corr = pin.as_ref().and_then(|p| p[format!("{algo}_us")].as_f64());
            let ratio = corr.map(|c| t / c);
            let fmt = |x: Option<f64>| x.map_or("n/a".to_string(), |x| format!("{x:.3}"));
            println!(
                "{:<12} {:<18} {:>10.3} {:>14} {:>14} {:>8}",
                name,
                algo,
                t,
                fmt(raw),
                fmt(corr),
                fmt(ratio)
            );
            rows.push(serde_json::json!({
                "model": name, "algorithm": algo, "ours_us": t,
                "pinocchio_raw_us": raw, "pinocchio_us": corr, "ratio": ratio,
                "nv": model.nv(),
            }));
        }
    }
    let _ = std::fs::create_dir_all("target");
    if let Ok(text) = serde_json::to_string_pretty(&rows) {
        let _ = std::fs::write("target/dynamics_bench.json", text);
    }
}
