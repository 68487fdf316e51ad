//! Mutation fuzzing of the inputs (issue 13): the example problem (`hybrid_arm_lift.toml`), its
//! loop, limits and URDF files and a warm start (the problem's own solution) are mutated at
//! random: lines deleted or duplicated, numbers flipped to NaN, ±inf, 0, −x, 1e300 or read as
//! degrees (×180/π), keys and names renamed, files truncated. Every stage a solve runs is run up
//! to and including the first SQP iteration: reading the problem file, building the model
//! (URDF, loops, limits, assembly of the start), reading and checking the warm start, the
//! checks at the start, the size guard, transcription and one iteration of the SQP (or, in one
//! case in four, of the interior-point solver).
//!
//! Required of every case: no panic, no hang (each case runs on its own thread and must end
//! within [`CASE_LIMIT`]) and a message for every rejection. The cases are seeded
//! ([`Config::rng_seed`] fixed, ChaCha): a run is reproducible, and a failure prints the
//! shrunk case. A case that once failed is kept below as a regression test (`regression_*`).
//!
//! Two tests of [`CASES`] cases each (they run in parallel, one per core): 5000 cases per run.

use hybrid_trajopt::io::problem_file::ProblemFile;
use hybrid_trajopt::ipm::IpmSettings;
use hybrid_trajopt::ocp::check_warm_start;
use hybrid_trajopt::ocp::{
    problem_settings, solve_problem, LiftProblem, NlpSolver, SolveOptions, Trajectory,
};
use hybrid_trajopt::ProblemOptions;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, RngSeed, TestCaseError, TestRunner};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc::{channel, RecvTimeoutError};
use std::time::{Duration, Instant};

/// Cases per test (two tests).
const CASES: u32 = 2500;

/// A case that has not ended after this long is a hang (a normal one takes about 0.05 s).
const CASE_LIMIT: Duration = Duration::from_secs(30);

/// The files mutated, relative to a scratch directory laid out like the repository. The problem
/// file names the others by relative paths; the warm start is written by [`Scratch::new`].
const FILES: [&str; 5] = [
    "problems/hybrid_arm_lift.toml",
    "models/hybrid_arm.loops.toml",
    "problems/hybrid_arm_limits.toml",
    "models/hybrid_arm.urdf",
    "warm_start.json",
];

/// Index of the warm start in [`FILES`].
const WARM: usize = 4;

/// What a number becomes.
#[derive(Clone, Copy, Debug)]
enum Flip {
    Nan,
    Inf,
    NegInf,
    Zero,
    Negate,
    Huge,
    Degrees,
}

/// One mutation of a file's text; indices are taken modulo the number of lines, numbers, keys,
/// names or bytes there are.
#[derive(Clone, Debug)]
enum Mutation {
    DeleteLine(usize),
    DuplicateLine(usize),
    Number(usize, Flip),
    RenameKey(usize),
    RenameName(usize),
    Truncate(usize),
}

/// A test case: which file, its mutations in order, whether the solve starts from the warm
/// start (always when the warm start is the file mutated), and whether the interior-point solver
/// runs its first iteration instead of the SQP.
#[derive(Clone, Debug)]
struct Case {
    file: usize,
    mutations: Vec<Mutation>,
    warm_start: bool,
    ipm: bool,
}

fn flip() -> impl Strategy<Value = Flip> {
    prop_oneof![
        Just(Flip::Nan),
        Just(Flip::Inf),
        Just(Flip::NegInf),
        Just(Flip::Zero),
        Just(Flip::Negate),
        Just(Flip::Huge),
        Just(Flip::Degrees),
    ]
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        1 => any::<usize>().prop_map(Mutation::DeleteLine),
        1 => any::<usize>().prop_map(Mutation::DuplicateLine),
        5 => (any::<usize>(), flip()).prop_map(|(i, f)| Mutation::Number(i, f)),
        1 => any::<usize>().prop_map(Mutation::RenameKey),
        1 => any::<usize>().prop_map(Mutation::RenameName),
        1 => any::<usize>().prop_map(Mutation::Truncate),
    ]
}

fn case() -> impl Strategy<Value = Case> {
    let files = (0..FILES.len(), prop::collection::vec(mutation(), 1..=3));
    (files, any::<bool>(), 0..4u8).prop_map(|((file, mutations), warm, solver)| Case {
        file,
        mutations,
        warm_start: warm || file == WARM,
        ipm: solver == 0,
    })
}

/// Byte spans of the numbers in `text` (not parts of names such as `RH5v2` or `x1`).
fn numbers(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let name_char = |c: u8| c.is_ascii_alphanumeric() || c == b'_' || c == b'.';
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = b[i].is_ascii_digit() && (i == 0 || !name_char(b[i - 1]));
        if !starts {
            i += 1;
            continue;
        }
        let start = if i > 0 && b[i - 1] == b'-' { i - 1 } else { i };
        let mut j = i;
        while j < b.len() && (b[j].is_ascii_digit() || b[j] == b'.') {
            j += 1;
        }
        if j < b.len() && (b[j] == b'e' || b[j] == b'E') {
            let mut k = j + 1;
            if k < b.len() && (b[k] == b'-' || b[k] == b'+') {
                k += 1;
            }
            if k < b.len() && b[k].is_ascii_digit() {
                j = k;
                while j < b.len() && b[j].is_ascii_digit() {
                    j += 1;
                }
            }
        }
        if j >= b.len() || !(b[j].is_ascii_alphabetic() || b[j] == b'_') {
            out.push((start, j));
        }
        i = j;
    }
    out
}

/// The text a number becomes, in the syntax of the file's format (`json` for the warm start).
fn flipped(number: &str, flip: Flip, json: bool) -> String {
    let x: f64 = number.parse().unwrap_or(1.0);
    let integer = !number.contains(['.', 'e', 'E']);
    match (flip, json) {
        (Flip::Nan, false) => "nan".into(),
        (Flip::Nan, true) => "NaN".into(),
        (Flip::Inf, false) => "inf".into(),
        (Flip::Inf, true) => "1e999".into(),
        (Flip::NegInf, false) => "-inf".into(),
        (Flip::NegInf, true) => "-1e999".into(),
        (Flip::Zero, _) if integer => "0".into(),
        (Flip::Zero, _) => "0.0".into(),
        (Flip::Negate, _) => match number.strip_prefix('-') {
            Some(rest) => rest.into(),
            None => format!("-{number}"),
        },
        (Flip::Huge, _) => "1e300".into(),
        (Flip::Degrees, _) if integer => format!("{}", x.to_degrees().round() as i64),
        (Flip::Degrees, _) => format!("{:?}", x.to_degrees()),
    }
}

/// `at` moved down to a character boundary of `text`.
fn boundary(text: &str, mut at: usize) -> usize {
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    at
}

/// Byte offsets where a key ends (just before `=` in TOML and XML attributes, before `":` in
/// JSON), one per line that has one.
fn key_ends(text: &str) -> Vec<usize> {
    let mut out = Vec::new();
    let mut offset = 0;
    for line in text.split_inclusive('\n') {
        let sep = match (line.find('='), line.find("\":")) {
            (Some(e), Some(j)) => Some(e.min(j)),
            (e, j) => e.or(j),
        };
        if let Some(s) = sep {
            let end = line[..s].trim_end().len();
            if end > 0 {
                out.push(offset + end);
            }
        }
        offset += line.len();
    }
    out
}

/// Byte offsets of the closing quotes of quoted names (`"elbow"`, `"hand"`).
fn name_ends(text: &str) -> Vec<usize> {
    let mut out = Vec::new();
    let mut open: Option<usize> = None;
    for (i, c) in text.char_indices() {
        match (c, open) {
            ('"', None) => open = Some(i),
            ('"', Some(o)) => {
                if i > o + 1 {
                    out.push(i);
                }
                open = None;
            }
            ('\n', _) => open = None,
            _ => {}
        }
    }
    out
}

/// `text` after mutation `m`.
fn apply(text: &str, m: &Mutation, json: bool) -> String {
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    let pick = |n: usize, i: usize| if n == 0 { None } else { Some(i % n) };
    match *m {
        Mutation::DeleteLine(i) => match pick(lines.len(), i) {
            Some(k) => lines.iter().enumerate().filter(|(j, _)| *j != k).map(|(_, l)| *l).collect(),
            None => text.into(),
        },
        Mutation::DuplicateLine(i) => match pick(lines.len(), i) {
            Some(k) => {
                let mut out: Vec<&str> = lines.clone();
                out.insert(k, lines[k]);
                out.concat()
            }
            None => text.into(),
        },
        Mutation::Number(i, f) => {
            let spans = numbers(text);
            match pick(spans.len(), i) {
                Some(k) => {
                    let (s, e) = spans[k];
                    format!("{}{}{}", &text[..s], flipped(&text[s..e], f, json), &text[e..])
                }
                None => text.into(),
            }
        }
        Mutation::RenameKey(i) | Mutation::RenameName(i) => {
            let at =
                if matches!(m, Mutation::RenameKey(_)) { key_ends(text) } else { name_ends(text) };
            match pick(at.len(), i) {
                Some(k) => {
                    let p = at[k];
                    // A JSON key ends at its closing quote: rename inside it.
                    let p = if json && p > 0 && text.as_bytes()[p - 1] == b'"' { p - 1 } else { p };
                    format!("{}x{}", &text[..p], &text[p..])
                }
                None => text.into(),
            }
        }
        Mutation::Truncate(i) => text[..boundary(text, i % (text.len() + 1))].into(),
    }
}

/// A scratch directory laid out like the repository, holding the unmutated files.
struct Scratch {
    dir: PathBuf,
    base: Vec<String>,
}

impl Scratch {
    fn new(tag: &str) -> Self {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let dir = std::env::temp_dir().join(format!("fuzz_inputs_{tag}_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("problems")).unwrap();
        std::fs::create_dir_all(dir.join("models")).unwrap();
        let mut base = Vec::new();
        for f in &FILES[..WARM] {
            let text = std::fs::read_to_string(root.join(f)).unwrap();
            std::fs::write(dir.join(f), &text).unwrap();
            base.push(text);
        }
        // The warm start: the example's own solution, as `sqp-solve solve` writes it.
        let file = ProblemFile::from_file(dir.join(FILES[0])).unwrap();
        let problem = LiftProblem::from_file(&file, &ProblemOptions::default()).unwrap();
        let result = solve_problem(problem, SolveOptions::default()).unwrap();
        assert!(result.success(), "{}", result.summary.status);
        let warm = serde_json::to_string_pretty(&result.trajectory).unwrap();
        std::fs::write(dir.join(FILES[WARM]), &warm).unwrap();
        base.push(warm);
        Scratch { dir, base }
    }

    /// Writes `case`'s mutated file over the base one; returns the mutated text.
    fn write_case(&self, case: &Case) -> String {
        let mut text = self.base[case.file].clone();
        for m in &case.mutations {
            text = apply(&text, m, case.file == WARM);
        }
        std::fs::write(self.dir.join(FILES[case.file]), &text).unwrap();
        text
    }

    fn restore(&self, case: &Case) {
        std::fs::write(self.dir.join(FILES[case.file]), &self.base[case.file]).unwrap();
    }
}

/// How far a case got.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Reached {
    /// Rejected with this stage's message.
    Rejected(Stage),
    /// One SQP iteration ran.
    Iterated,
}

/// The stages of a solve, in order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Stage {
    ProblemFile,
    Problem,
    WarmStart,
    Solve,
}

/// Runs every stage up to the first SQP iteration on the files in `dir`. `Err` holds the stage
/// that rejected the input and its message.
fn run_stages(dir: &Path, warm_start: bool, ipm: bool) -> Result<(), (Stage, String)> {
    let at = |stage: Stage| move |e: &dyn std::fmt::Display| (stage, e.to_string());
    let file =
        ProblemFile::from_file(dir.join(FILES[0])).map_err(|e| at(Stage::ProblemFile)(&e))?;
    let problem = LiftProblem::from_file(&file, &ProblemOptions::default())
        .map_err(|e| at(Stage::Problem)(&e))?;
    let mut settings = problem_settings(&problem).map_err(|e| at(Stage::Problem)(&e))?;
    settings.max_iter = 1;
    settings.print_level = 0;
    let warm = if warm_start {
        let path = dir.join(FILES[WARM]);
        let text = std::fs::read_to_string(&path).map_err(|e| at(Stage::WarmStart)(&e))?;
        let t: Trajectory = serde_json::from_str(&text).map_err(|e| at(Stage::WarmStart)(&e))?;
        check_warm_start(&t).map_err(|e| at(Stage::WarmStart)(&e))?;
        Some(t)
    } else {
        None
    };
    let mut options = SolveOptions {
        settings: Some(settings),
        warm_start: warm,
        log: false,
        ..Default::default()
    };
    if ipm {
        options.solver = NlpSolver::Ipm;
        options.ipm_settings =
            Some(IpmSettings { max_iter: 1, print_level: 0, ..Default::default() });
    }
    solve_problem(problem, options).map_err(|e| at(Stage::Solve)(&e))?;
    Ok(())
}

/// The text of a panic's payload.
fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    match (p.downcast_ref::<&str>(), p.downcast_ref::<String>()) {
        (Some(s), _) => s.to_string(),
        (_, Some(s)) => s.clone(),
        _ => "(no message)".into(),
    }
}

/// Runs `case` on its own thread with a time limit; a failure names the case and what it did.
fn check(scratch: &Scratch, case: &Case) -> Result<Reached, TestCaseError> {
    let text = scratch.write_case(case);
    let (tx, rx) = channel();
    let (dir, warm, ipm) = (scratch.dir.clone(), case.warm_start, case.ipm);
    let start = Instant::now();
    std::thread::spawn(move || {
        let r = std::panic::catch_unwind(|| run_stages(&dir, warm, ipm));
        let _ = tx.send(r.map_err(|p| panic_text(p.as_ref())));
    });
    let outcome = rx.recv_timeout(CASE_LIMIT);
    let what =
        || format!("{} mutated by {:?} (ipm: {})", FILES[case.file], case.mutations, case.ipm);
    let reached = match outcome {
        Err(RecvTimeoutError::Timeout) => {
            // The thread still runs; the scratch directory is not restored for it.
            return Err(TestCaseError::fail(format!(
                "hang: {} not done after {CASE_LIMIT:?}",
                what()
            )));
        }
        Err(RecvTimeoutError::Disconnected) => {
            return Err(TestCaseError::fail(format!("{}: the case's thread died", what())))
        }
        Ok(Err(panic)) => {
            scratch.restore(case);
            let tail: String =
                text.chars().rev().take(300).collect::<Vec<_>>().into_iter().rev().collect();
            return Err(TestCaseError::fail(format!(
                "panic `{panic}`: {}; the file ends:\n{tail}",
                what()
            )));
        }
        Ok(Ok(Err((stage, msg)))) => {
            if msg.trim().len() < 10 {
                scratch.restore(case);
                return Err(TestCaseError::fail(format!(
                    "{}: rejected at {stage:?} without a message (`{msg}`)",
                    what()
                )));
            }
            Reached::Rejected(stage)
        }
        Ok(Ok(Ok(()))) => Reached::Iterated,
    };
    scratch.restore(case);
    let _ = start;
    Ok(reached)
}

/// Runs [`CASES`] seeded cases; prints how far they got, and requires that a fair share reach the
/// SQP iteration (so that the fuzzer tests more than the file readers).
fn fuzz(tag: &str, seed: u64) {
    let scratch = Scratch::new(tag);
    let config = Config {
        cases: CASES,
        failure_persistence: None,
        rng_algorithm: RngAlgorithm::ChaCha,
        rng_seed: RngSeed::Fixed(seed),
        max_shrink_iters: 200,
        max_shrink_time: 120_000,
        ..Config::default()
    };
    let counts: [AtomicUsize; 5] = Default::default();
    let started = Instant::now();
    let mut runner = TestRunner::new(config);
    let result = runner.run(&case(), |c| {
        let slot = match check(&scratch, &c)? {
            Reached::Rejected(Stage::ProblemFile) => 0,
            Reached::Rejected(Stage::Problem) => 1,
            Reached::Rejected(Stage::WarmStart) => 2,
            Reached::Rejected(Stage::Solve) => 3,
            Reached::Iterated => 4,
        };
        counts[slot].fetch_add(1, Ordering::Relaxed);
        Ok(())
    });
    let n: Vec<usize> = counts.iter().map(|c| c.load(Ordering::Relaxed)).collect();
    eprintln!(
        "fuzz {tag} (seed {seed}): {} cases in {:.1} s; rejected reading the problem file {}, \
         building the problem {}, reading the warm start {}, at the start or in the solve {}; \
         one iteration (SQP, or IPM in one case in four) run {}",
        n.iter().sum::<usize>(),
        started.elapsed().as_secs_f64(),
        n[0],
        n[1],
        n[2],
        n[3],
        n[4]
    );
    let _ = std::fs::remove_dir_all(&scratch.dir);
    if let Err(e) = result {
        panic!("fuzz {tag} (seed {seed}): {e}");
    }
    assert!(
        n[4] * 5 >= n.iter().sum::<usize>(),
        "fewer than 1 in 5 cases reach an iteration: {n:?}"
    );
}

#[test]
fn fuzz_inputs_a() {
    fuzz("a", 0x5eed_0013);
}

#[test]
fn fuzz_inputs_b() {
    fuzz("b", 0x5eed_1013);
}

/// The stages' verdict on the example with `from` replaced by `to` once in file `file` of
/// [`FILES`] (a regression test of a fuzzer finding, written out so that it does not depend on
/// the files' line and number counts).
fn verdict_with(tag: &str, file: usize, from: &str, to: &str) -> Result<(), (Stage, String)> {
    let scratch = Scratch::new(tag);
    let text = &scratch.base[file];
    assert!(text.contains(from), "{} has no `{from}`", FILES[file]);
    std::fs::write(scratch.dir.join(FILES[file]), text.replacen(from, to, 1)).unwrap();
    let verdict = run_stages(&scratch.dir, file == WARM, false);
    let _ = std::fs::remove_dir_all(&scratch.dir);
    verdict
}

/// Found by the fuzzer: NaN or inf in a link's inertial origin reached the dynamics and was
/// reported as "the mass matrix at the start is singular: joint `torso_pitch` moves no mass"
/// (pivot NaN). Now the URDF reader names the link and the origin.
#[test]
fn regression_non_finite_inertial_origin() {
    let inertial = "<link name=\"torso_cross\">\n    <inertial>\n      <origin xyz=\"0 0 0\"";
    for bad in ["nan", "inf", "-inf"] {
        let to = inertial.replace("xyz=\"0 0 0\"", &format!("xyz=\"0 {bad} 0\""));
        let (stage, msg) = verdict_with("inertial", 3, inertial, &to).unwrap_err();
        assert_eq!(stage, Stage::Problem, "{msg}");
        assert!(msg.contains("`torso_cross`") && msg.contains("inertial origin"), "{msg}");
    }
}

/// Found by the fuzzer: 1e300 for a length in the URDF or a payload offset overflowed the
/// mass matrix (inf or NaN entries, or pivots below 1e-10 of a 1e297 diagonal) and was blamed on
/// joints that "move no mass". Now the message says the values are absurdly large.
#[test]
fn regression_absurd_lengths_are_named_as_such() {
    let joint = "<origin xyz=\"0 0.19 0.36\"";
    let (stage, msg) =
        verdict_with("lengths", 3, joint, "<origin xyz=\"0 1e300 0.36\"").unwrap_err();
    assert_eq!(stage, Stage::Solve, "{msg}");
    assert!(msg.contains("so large") || msg.contains("absurdly large"), "{msg}");
    let offset = "offset = [0.0, 0.0, 0.0]";
    let (stage, msg) = verdict_with("offset", 0, offset, "offset = [1e300, 0.0, 0.0]").unwrap_err();
    assert_eq!(stage, Stage::Solve, "{msg}");
    assert!(msg.contains("payload"), "{msg}");
}
