//! Issue 13: bad input never panics, hangs or passes silently. One test per numbered case of the
//! issue, run through the real `sqp-solve` binary as the issue reproduces it: in a scratch copy of
//! `problems/` and `models/` (`mkdir -p scratch && cp -r problems models scratch && cd scratch`).
//! Each test checks the exit code (0 solved, 2 not solved, 1 input or I/O error) and the message.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_sqp-solve");

/// A scratch directory holding copies of `problems/` and `models/`.
struct Scratch {
    dir: PathBuf,
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        if e.file_type().unwrap().is_file() {
            std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
        }
    }
}

/// What a run printed and how it ended.
struct Run {
    code: Option<i32>,
    stdout: String,
    stderr: String,
}

impl Run {
    fn from(out: Output) -> Self {
        let r = Run {
            code: out.status.code(),
            stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
            stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
        };
        assert!(!r.stderr.contains("panicked"), "panic: {}", r.stderr);
        r
    }

    /// Asserts exit code `code` and that stderr contains every one of `words`.
    fn expect(&self, code: i32, words: &[&str]) {
        assert_eq!(self.code, Some(code), "exit code; stderr:\n{}", self.stderr);
        for w in words {
            assert!(self.stderr.contains(w), "`{w}` missing from stderr:\n{}", self.stderr);
        }
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

impl Scratch {
    fn new(tag: &str) -> Self {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let dir = std::env::temp_dir().join(format!("issue13_{tag}_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        copy_dir(&root.join("problems"), &dir.join("problems"));
        copy_dir(&root.join("models"), &dir.join("models"));
        Scratch { dir }
    }

    fn path(&self, rel: &str) -> PathBuf {
        self.dir.join(rel)
    }

    fn run(&self, args: &[&str]) -> Run {
        Run::from(Command::new(BIN).args(args).current_dir(&self.dir).output().unwrap())
    }

    /// Replaces `from` by `to` in file `rel` (which must contain `from`).
    fn edit(&self, rel: &str, from: &str, to: &str) {
        let p = self.path(rel);
        let text = std::fs::read_to_string(&p).unwrap();
        assert!(text.contains(from), "{rel} has no `{from}`");
        std::fs::write(&p, text.replace(from, to)).unwrap();
    }

    fn json(&self, rel: &str) -> Value {
        let p = self.path(rel);
        let text = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        serde_json::from_str(&text).unwrap()
    }

    fn write_json(&self, rel: &str, v: &Value) {
        std::fs::write(self.path(rel), serde_json::to_string(v).unwrap()).unwrap();
    }
}

const ARM: &str = "problems/hybrid_arm_lift.toml";

/// Case 1: a warm start whose `u`, `q` or `lambda` rows are shorter than their name lists is an
/// error naming the field, the row and the name list (was: index out of bounds in guess.rs), for
/// `solve` and `compare`.
#[test]
fn case01_short_warm_start_rows_are_rejected() {
    let s = Scratch::new("case01");
    s.run(&["solve", ARM, "--quiet", "--max-iter", "0", "--out", "out/t"]);
    let t = s.json("out/t/trajectory.json");
    for (field, names) in
        [("u", "actuator_names"), ("q", "joint_names"), ("lambda", "constraint_names")]
    {
        let mut bad = t.clone();
        for row in bad[field].as_array_mut().unwrap() {
            row.as_array_mut().unwrap().truncate(3);
        }
        s.write_json("bad.json", &bad);
        let r = s.run(&["solve", ARM, "--quiet", "--warm-start", "bad.json", "--out", "out/b"]);
        r.expect(1, &["bad.json", &format!("`{field}` has 3 values"), names]);
        let r = s.run(&["compare", ARM, "--quiet", "--warm-start", "bad.json", "--out", "out/c"]);
        r.expect(1, &["bad.json", &format!("`{field}` has 3 values"), names]);
    }
    // Rows missing at the end, and a bad `dt`.
    let mut bad = t.clone();
    bad["v"].as_array_mut().unwrap().pop();
    s.write_json("bad.json", &bad);
    let r = s.run(&["solve", ARM, "--quiet", "--warm-start", "bad.json", "--out", "out/b"]);
    r.expect(1, &["bad.json", "`v` has 50 rows", "one row per knot"]);
    let mut bad = t.clone();
    bad["dt"] = serde_json::json!(0.0);
    s.write_json("bad.json", &bad);
    let r = s.run(&["solve", ARM, "--quiet", "--warm-start", "bad.json", "--out", "out/b"]);
    r.expect(1, &["bad.json", "`dt` = 0 s"]);
}

/// Case 2: writing into a closed pipe (`sqp-solve model ... --sweep ... | head -1`) ends the
/// process quietly (default SIGPIPE action, as any Unix tool), without a panic.
#[test]
fn case02_closed_pipe_ends_quietly() {
    use std::io::BufRead;
    let s = Scratch::new("case02");
    let mut child = Command::new(BIN)
        .args(["model", "--urdf", "models/hybrid_arm.urdf", "--loops"])
        .args(["models/hybrid_arm.loops.toml", "--sweep", "elbow:-1.8:0:400"])
        .current_dir(&s.dir)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = String::new();
    std::io::BufReader::new(child.stdout.take().unwrap()).read_line(&mut first).unwrap();
    assert_eq!(first.trim(), "{");
    // The reader is dropped here: the pipe is closed while sqp-solve still writes.
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked") && err.is_empty(), "{err}");
    #[cfg(unix)]
    {
        use std::os::unix::process::ExitStatusExt;
        assert!(out.status.success() || out.status.signal() == Some(13), "{:?}", out.status);
    }
}

/// Case 3: assembly from an absurd value is refused at once, naming the joint and its limits
/// (was: |q| / 0.05 continuation steps, 17 s for 1e5 rad), from a problem file and from
/// `model --assemble`.
#[test]
fn case03_absurd_start_is_refused_at_once() {
    let s = Scratch::new("case03");
    s.edit(ARM, "elbow = -0.5", "elbow = -1e9");
    let t = std::time::Instant::now();
    let r = s.run(&["solve", ARM, "--quiet", "--out", "out/t"]);
    r.expect(1, &["[start] independent: `elbow` = -1e9 rad", "[-1.8, 0]"]);
    for value in ["1e308", "-1e5", "1e9"] {
        let r = s.run(&[
            "model",
            "--urdf",
            "models/hybrid_arm.urdf",
            "--loops",
            "models/hybrid_arm.loops.toml",
            "--assemble",
            &format!("{{\"elbow\": {value}}}"),
        ]);
        r.expect(1, &["`elbow`", "outside its position limits [-1.8, 0] rad"]);
    }
    assert!(t.elapsed().as_secs_f64() < 10.0, "{:?}", t.elapsed());
}

/// Case 3, the bound on the work where no limit applies (limits check off, or a continuous
/// joint): a target farther than `max_continuation_steps` steps is refused before any step.
#[test]
fn case03_continuation_work_is_bounded() {
    use hybrid_trajopt::algorithms::{assemble, AssemblySettings};
    use hybrid_trajopt::model::{Model, ModelOptions};
    let root = env!("CARGO_MANIFEST_DIR");
    let m = Model::from_files(
        format!("{root}/models/hybrid_arm.urdf"),
        Some(format!("{root}/models/hybrid_arm.loops.toml").as_ref()),
        ModelOptions::default(),
    )
    .unwrap();
    let k = m.independent_joints().iter().position(|&j| m.joints()[j].name == "elbow").unwrap();
    let mut qi = vec![0.0; m.independent_joints().len()];
    qi[k] = -1e5;
    let settings = AssemblySettings::default(); // no limits check
    let t = std::time::Instant::now();
    let e = assemble(&m, &mut m.create_data(), &qi, None, &settings).unwrap_err().to_string();
    assert!(e.contains("`elbow` = -100000") && e.contains("max_continuation_steps"), "{e}");
    assert!(t.elapsed().as_secs_f64() < 0.5, "{:?}", t.elapsed());
    // Within the bound, the same settings still assemble (elbow at its limit).
    qi[k] = -1.8;
    let a = assemble(&m, &mut m.create_data(), &qi, None, &settings).unwrap();
    assert!(a.residual < 1e-10);
}

/// Case 4: a sweep of a billion steps is refused, naming the bound (was: allocation failure).
#[test]
fn case04_huge_sweep_is_refused() {
    let s = Scratch::new("case04");
    let r = s.run(&[
        "model",
        "--urdf",
        "models/hybrid_arm.urdf",
        "--loops",
        "models/hybrid_arm.loops.toml",
        "--sweep",
        "elbow:-1.8:0:1000000000",
    ]);
    r.expect(1, &["STEPS = 1000000000", "100000 intervals"]);
}

/// Case 5 and the size guard: `--intervals 100000` is refused before any allocation with the
/// estimate, the bound and how to raise it (was: 15 GB used before anything was said); a large
/// solve prints its estimate first; `--max-memory` raises the bound.
#[test]
fn case05_size_guard_refuses_and_estimates() {
    let s = Scratch::new("case05");
    let t = std::time::Instant::now();
    let r = s.run(&["solve", ARM, "--quiet", "--intervals", "100000", "--out", "out/t"]);
    r.expect(1, &["too large", "N = 100000", "GB", "bound of 4.0 GB", "--max-memory"]);
    assert!(t.elapsed().as_secs_f64() < 5.0, "{:?}", t.elapsed());
    assert!(!s.path("out/t").exists());
    // The sparse QP path is slow per interval: N = 200 already prints the estimate first.
    let r = s.run(&["solve", ARM, "--qp", "sparse", "--intervals", "200", "--max-iter", "0"]);
    assert!(r.stderr.starts_with("size estimate: N = 200 intervals, about"), "{}", r.stderr);
    assert!(r.stderr.contains("s per SQP iteration"), "{}", r.stderr);
    // A bound below the estimate refuses a small problem too.
    let r = s.run(&["solve", ARM, "--quiet", "--max-memory", "0.01", "--out", "out/t"]);
    r.expect(1, &["bound of 0.0 GB", "--max-memory"]);
    let r = s.run(&["solve", ARM, "--quiet", "--max-memory=-1", "--out", "out/t"]);
    r.expect(1, &["--max-memory"]);
}

/// Case 6: an empty loop file, or one truncated before a linear actuator's loop, is an error
/// naming the file or the actuator (was: solved, the actuators free motors without limits).
#[test]
fn case06_empty_or_truncated_loop_file_is_rejected() {
    let s = Scratch::new("case06");
    let loops = "models/hybrid_arm.loops.toml";
    let text = std::fs::read_to_string(s.path(loops)).unwrap();
    std::fs::write(s.path(loops), "").unwrap();
    let r = s.run(&["solve", ARM, "--quiet", "--out", "out/t"]);
    r.expect(1, &["hybrid_arm.loops.toml", "defines no submechanism"]);
    // Truncated after the torso: the elbow actuator has no loop.
    let cut: String = text.lines().take(32).map(|l| format!("{l}\n")).collect();
    std::fs::write(s.path(loops), cut).unwrap();
    let r = s.run(&["solve", ARM, "--quiet", "--out", "out/t"]);
    r.expect(1, &["linear actuator `elbow_act` is in no closed loop", "hybrid_arm.loops.toml"]);
    assert!(!s.path("out/t").exists());
}

/// Case 7: a start in degrees (`elbow = -30.0`) is outside the URDF limits: an error naming the
/// joint, the limits and the degrees reading (was: solved at -30 rad).
#[test]
fn case07_start_in_degrees_is_rejected() {
    let s = Scratch::new("case07");
    s.edit(ARM, "elbow = -0.5", "elbow = -30.0");
    let r = s.run(&["solve", ARM, "--quiet", "--out", "out/t"]);
    let msg = ["[start] independent: `elbow` = -30 rad", "[-1.8, 0]", "-30° = -0.5236 rad"];
    r.expect(1, &msg);
    // The tree variant too, also without its position bounds.
    let r = s.run(&["solve", ARM, "--quiet", "--variant", "tree", "--out", "out/t"]);
    r.expect(1, &msg);
    s.edit(ARM, "tree_positions = true", "tree_positions = false");
    let r = s.run(&["solve", ARM, "--quiet", "--variant", "tree", "--out", "out/t"]);
    r.expect(1, &msg);
}

/// Case 8: `joint_position_limits` naming a joint the URDF does not have is an error naming the
/// file and the joint (was: ignored).
#[test]
fn case08_position_limits_of_unknown_joints_are_rejected() {
    let s = Scratch::new("case08");
    std::fs::write(s.path("problems/positions.toml"), "[positions]\nelbw = [-1.0, 0.0]\n").unwrap();
    let limits = "limits = \"hybrid_arm_limits.toml\"";
    s.edit(ARM, limits, &format!("{limits}\njoint_position_limits = \"positions.toml\""));
    let r = s.run(&["solve", ARM, "--quiet", "--out", "out/t"]);
    r.expect(1, &["positions.toml", "`elbw`", "not a movable joint"]);
    assert!(!s.path("out/t").exists());
    // A known joint is accepted and bounds the solve.
    std::fs::write(s.path("problems/positions.toml"), "[positions]\nelbow = [-1.0, 0.0]\n")
        .unwrap();
    let r = s.run(&["solve", ARM, "--quiet", "--max-iter", "0", "--out", "out/t"]);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
}

/// The URDF with every `<inertial>` element removed.
fn massless(urdf: &str) -> String {
    let mut out = String::new();
    let mut rest = urdf;
    while let Some(start) = rest.find("<inertial>") {
        out.push_str(&rest[..start]);
        let end = rest[start..].find("</inertial>").unwrap() + start + "</inertial>".len();
        rest = &rest[end..];
    }
    out.push_str(rest);
    out
}

/// Case 11: each of these had the wrong cause ("the limits at their bounds say which constraints
/// conflict"), some after minutes. Now each gets its own message at once: NaN in the file, a
/// massless URDF (singular mass matrix), gravity of -1e6 m/s² or a 1e6 kg payload (the start
/// cannot be held), and `--max-iter 0` (no iteration ran).
#[test]
fn case11_wrong_causes_get_their_own_message() {
    let s = Scratch::new("case11");
    s.edit(ARM, "linear_scale = 0.05", "linear_scale = nan");
    let r = s.run(&["solve", ARM, "--quiet", "--out", "out/t"]);
    r.expect(1, &["hybrid_arm_lift.toml", "[cost.control] linear_scale", "NaN"]);
    s.edit(ARM, "linear_scale = nan", "linear_scale = 0.05");

    let urdf = std::fs::read_to_string(s.path("models/hybrid_arm.urdf")).unwrap();
    std::fs::write(s.path("models/massless.urdf"), massless(&urdf)).unwrap();
    s.edit(ARM, "models/hybrid_arm.urdf", "models/massless.urdf");
    let r = s.run(&["solve", ARM, "--quiet", "--out", "out/t"]);
    r.expect(1, &["mass matrix at the start is singular", "massless.urdf"]);
    s.edit(ARM, "mass = 3.0", "mass = 0.0");
    let r = s.run(&["solve", ARM, "--quiet", "--out", "out/t"]);
    r.expect(1, &["mass matrix at the start is zero", "massless.urdf", "<inertial>"]);
    s.edit(ARM, "mass = 0.0", "mass = 3.0");
    s.edit(ARM, "models/massless.urdf", "models/hybrid_arm.urdf");

    let t = std::time::Instant::now();
    s.edit(ARM, "gravity = [0.0, 0.0, -9.81]", "gravity = [0.0, 0.0, -1e6]");
    let r = s.run(&["solve", ARM, "--quiet", "--out", "out/t"]);
    r.expect(1, &["cannot be held against gravity", "`shoulder_pitch`", "-1000000"]);
    s.edit(ARM, "gravity = [0.0, 0.0, -1e6]", "gravity = [0.0, 0.0, -9.81]");
    s.edit(ARM, "mass = 3.0", "mass = 1e6");
    let r = s.run(&["solve", ARM, "--quiet", "--out", "out/t"]);
    r.expect(1, &["cannot be held against gravity", "1000000 kg on hand"]);
    s.edit(ARM, "mass = 1e6", "mass = 3.0");
    assert!(t.elapsed().as_secs() < 20, "no early verdict: {:?}", t.elapsed());
    assert!(!s.path("out/t").exists());

    let r = s.run(&["solve", ARM, "--quiet", "--max-iter", "0", "--out", "out/t"]);
    r.expect(2, &["NOT SOLVED (max_iterations)", "the iteration limit is 0", "initial guess"]);
    assert!(!r.stderr.contains("Gauss-Newton"), "{}", r.stderr);
    assert_eq!(s.json("out/t/summary.json")["status"], "max_iterations");
}

/// Case 12, the other parts: an inverted tree `range` and a negative `tree_default_torque` are
/// errors naming the culprit (were: blamed on the start; "variable 8 has bounds [400, -400]"),
/// and RH5 without its model directory names `--model-dir` and RH5V2_DIR.
#[test]
fn case12_inverted_ranges_negative_torque_and_missing_model_dir() {
    let s = Scratch::new("case12b");
    let limits = "problems/hybrid_arm_limits.toml";
    let text = std::fs::read_to_string(s.path(limits)).unwrap();
    let group = "[[tree]]\njoints = [\"elbow\"]\nrange = [0.0, -1.8]\ntorque = [20.0, 30.0]\n\
                 speed = [1.0, 2.0]\n";
    std::fs::write(s.path(limits), format!("{text}\n{group}")).unwrap();
    let r = s.run(&["solve", ARM, "--quiet", "--variant", "tree", "--out", "out/t"]);
    r.expect(1, &["hybrid_arm_limits.toml", "[\"elbow\"]", "range [0, -1.8]", "lower below upper"]);
    std::fs::write(s.path(limits), text).unwrap();

    s.edit(ARM, "tree_default_torque = 400.0", "tree_default_torque = -400.0");
    let r = s.run(&["solve", ARM, "--quiet", "--variant", "tree", "--out", "out/t"]);
    r.expect(1, &["hybrid_arm_lift.toml", "tree_default_torque", "-400", "> 0"]);

    let r = Run::from(
        Command::new(BIN)
            .args(["solve", "problems/rh5_lift_15kg.toml", "--quiet", "--out", "out/rh5"])
            .env_remove("RH5V2_DIR")
            .current_dir(&s.dir)
            .output()
            .unwrap(),
    );
    r.expect(1, &["RH5v2.urdf", "--model-dir", "RH5V2_DIR"]);
}

/// Case 9: a solve that is optimal but misses the target says so in the log and in
/// summary.json (default tolerance 5 mm, `--target-tolerance` changes it).
#[test]
fn case09_target_not_reached_is_warned() {
    let s = Scratch::new("case09");
    s.edit(ARM, "duration = 1.0", "duration = 1e-6");
    let r = s.run(&["solve", ARM, "--quiet", "--out", "out/t"]);
    let summary = s.json("out/t/summary.json");
    assert_eq!(summary["status"], "solved", "{}", r.stderr);
    r.expect(0, &["WARNING: target not reached: `hand` ends", "tolerance 5.0 mm"]);
    let w = summary["warnings"].as_array().unwrap();
    assert!(w.len() == 1 && w[0].as_str().unwrap().starts_with("target not reached"), "{w:?}");
    assert_eq!(summary["target_tolerance"], 0.005);
    let r = s.run(&["solve", ARM, "--quiet", "--target-tolerance", "1.0", "--out", "out/t"]);
    assert!(!r.stderr.contains("WARNING"), "{}", r.stderr);
    assert!(s.json("out/t/summary.json")["warnings"].as_array().unwrap().is_empty());
    // The unmodified problem reaches its target: no warning.
    let s = Scratch::new("case09b");
    let r = s.run(&["solve", ARM, "--quiet", "--out", "out/t"]);
    assert!(r.code == Some(0) && !r.stderr.contains("WARNING"), "{}", r.stderr);
}

/// Case 10: the tree variant bounds the serial motors by their own limits (40 N m for
/// `shoulder_pitch`, not `tree_default_torque` = 400 N m), so `compare` finds every tree plan
/// within the motors' limits and no longer blames the shoulder for exceeding them.
#[test]
fn case10_tree_plans_respect_the_serial_motors() {
    let s = Scratch::new("case10");
    let r = s.run(&["compare", ARM, "--quiet", "--out", "out/c"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let c = s.json("out/c/compare.json");
    for row in c["rows"].as_array().unwrap() {
        let ratio = row["max_force_ratio"].as_f64().unwrap();
        assert!(ratio <= 1.0 + 1e-6, "{} exceeds a force limit: {row}", row["variant"]);
        assert_eq!(row["executable"], true, "{row}");
    }
}

/// Case 12, first part: `acceptable_solved` exits 0 and says what it is (was: "NOT SOLVED").
#[test]
fn case12_acceptable_solved_is_reported_as_such() {
    let s = Scratch::new("case12");
    let text = std::fs::read_to_string(s.path(ARM)).unwrap();
    // No iterate meets a dual tolerance of 1e-30; the first acceptable one ends the solve.
    let text = format!("{text}\n[solver]\ntol_dual = 1e-30\nacceptable_iter = 1\n");
    std::fs::write(s.path(ARM), text).unwrap();
    let r = s.run(&["solve", ARM, "--quiet", "--out", "out/t"]);
    assert_eq!(s.json("out/t/summary.json")["status"], "acceptable_solved", "{}", r.stderr);
    r.expect(0, &["ACCEPTABLE (acceptable_solved)", "acceptable tolerances"]);
    assert!(!r.stderr.contains("NOT SOLVED"), "{}", r.stderr);
}

/// Case 13: an output directory holding something sqp-solve does not write (here a directory
/// named like a plot) is refused before the solve; no summary is written (was: "solved" in
/// summary.json and exit code 1).
#[test]
fn case13_unwritable_output_is_refused_before_the_solve() {
    let s = Scratch::new("case13");
    std::fs::create_dir_all(s.path("out/t/tracking.svg")).unwrap();
    let r = s.run(&["solve", ARM, "--out", "out/t"]);
    r.expect(1, &["out/t", "`tracking.svg`", "not an output of sqp-solve"]);
    assert!(!r.stdout.contains("SQP:"), "no solve may start: {}", r.stdout);
    assert!(!s.path("out/t/summary.json").exists());
}

/// Cases 14 and the SIGKILL acceptance point: a rerun killed during its solve leaves no
/// summary.json at all, so none can claim success (was: the previous run's "solved" summary).
#[test]
fn case14_killed_rerun_leaves_no_success_summary() {
    use std::io::BufRead;
    let s = Scratch::new("case14");
    let r = s.run(&["solve", ARM, "--quiet", "--out", "out/k"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert_eq!(s.json("out/k/summary.json")["status"], "solved");
    // The rerun: about 10 s at N = 1500; killed after its first SQP iteration.
    let mut child = Command::new(BIN)
        .args(["solve", ARM, "--intervals", "1500", "--out", "out/k"])
        .current_dir(&s.dir)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let mut log = std::io::BufReader::new(child.stdout.take().unwrap());
    let mut line = String::new();
    loop {
        line.clear();
        assert!(log.read_line(&mut line).unwrap() > 0, "the solve ended before iteration 1");
        if line.trim_start().starts_with("1 ") {
            break;
        }
    }
    child.kill().unwrap(); // SIGKILL
    assert!(!child.wait().unwrap().success());
    let summary = s.path("out/k/summary.json");
    assert!(!summary.exists(), "a killed run left {}", summary.display());
    // The next run cleans up and writes normally.
    let r = s.run(&["solve", ARM, "--quiet", "--out", "out/k"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert_eq!(s.json("out/k/summary.json")["status"], "solved");
    let hidden: Vec<_> = std::fs::read_dir(s.path("out"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(hidden, vec!["k".to_string()]);
}

/// Case 15: `--out` is checked before the solve: a path that cannot be created fails at once.
#[test]
fn case15_output_dir_is_checked_before_the_solve() {
    let s = Scratch::new("case15");
    std::fs::write(s.path("blocker"), "a file").unwrap();
    let r = s.run(&["solve", ARM, "--out", "blocker/out"]);
    r.expect(1, &["blocker"]);
    assert!(!r.stdout.contains("SQP:"), "no solve may start: {}", r.stdout);
}

/// Case 16: a problem name with path separators stays inside `out/`.
#[test]
fn case16_problem_name_cannot_escape_the_output_root() {
    let s = Scratch::new("case16");
    std::fs::create_dir_all(s.path("a/b")).unwrap();
    s.edit(ARM, "name = \"hybrid_arm_lift\"", "name = \"../../escape\"");
    let r = Run::from(
        Command::new(BIN)
            .args(["solve", "../../problems/hybrid_arm_lift.toml", "--quiet"])
            .current_dir(s.path("a/b"))
            .output()
            .unwrap(),
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(s.path("a/b/out/_.._escape-full/summary.json").is_file(), "{}", r.stderr);
    assert!(!s.path("escape-full").exists() && !s.path("a/escape-full").exists());
}

/// Case 17: trajectory.json carries the status, and both files a `units` map.
#[test]
fn case17_outputs_carry_status_and_units() {
    let s = Scratch::new("case17");
    let r = s.run(&["solve", ARM, "--quiet", "--max-iter", "2", "--out", "out/t"]);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    let t = s.json("out/t/trajectory.json");
    assert_eq!(t["status"], "max_iterations");
    for (k, unit) in [("t", "s"), ("loop_residual", "m"), ("model.payloads.mass", "kg")] {
        assert_eq!(t["units"][k], unit, "{k}");
    }
    for k in ["q", "v", "a", "u", "lambda", "dt"] {
        assert!(t["units"][k].is_string(), "trajectory.json: no unit for {k}");
    }
    let sm = s.json("out/t/summary.json");
    assert_eq!(sm["status"], "max_iterations");
    assert_eq!(sm["units"]["tracking_error"], "m");
    for k in ["wall_time_s", "constraint_violation.dynamics", "actuators.max_effort"] {
        assert!(sm["units"][k].is_string(), "summary.json: no unit for {k}");
    }
}

/// Found by the mutation fuzz test (`tests/fuzz_inputs.rs`): a limits-file stroke that excludes the
/// start was reported under the problem file's name only. The message now names the limits file
/// and the actuator as well.
#[test]
fn regression_start_outside_a_stroke_names_the_limits_file() {
    let s = Scratch::new("stroke_source");
    s.edit("problems/hybrid_arm_limits.toml", "stroke = [0.178, 0.307]", "stroke = [0.178, 0.180]");
    let r = s.run(&["solve", ARM, "--quiet", "--out", "out/t"]);
    r.expect(
        1,
        &["hybrid_arm_limits.toml", "elbow_act", "actuator strokes", "start configuration"],
    );
    assert!(!s.path("out/t").exists());
}
