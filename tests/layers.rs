//! The layers import downward only (house style, `../shared/design/style.md` §3):
//!
//! ```text
//! spatial, numdiff → model → algorithms → nlp, qp, sim → sqp, ipm → ocp → study, mpc → io → cli
//! ```
//!
//! This test reads every file under `src/` and lists each reference from a module to a module of
//! a higher layer: `crate::NAME` and `hybrid_trajopt::NAME` paths (imports, paths in code and doc
//! links alike, grouped imports `crate::{a, b}` included) and `super::` chains that climb to the
//! crate root. It fails on any. Not checked: `src/lib.rs` and `src/main.rs` (the crate root and
//! the binary) and `src/error.rs`, the crate-wide [`Error`](hybrid_trajopt::Error) that
//! aggregates every module's error type so that `?` works across modules: it is reachable from
//! every layer by design, and imports nothing but the error types.

use std::path::{Path, PathBuf};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// The layer of each top-level module (higher is further up).
const LAYERS: &[(&str, u32)] = &[
    ("spatial", 0),
    ("numdiff", 0),
    ("model", 1),
    ("algorithms", 2),
    ("nlp", 3),
    ("qp", 3),
    ("sim", 3),
    ("sqp", 4),
    ("ipm", 4),
    ("ocp", 5),
    ("study", 6),
    ("mpc", 6),
    ("io", 7),
    ("cli", 8),
];

fn layer(module: &str) -> Option<u32> {
    LAYERS.iter().find(|(m, _)| *m == module).map(|&(_, l)| l)
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// The module path of a file under `src/` (`ocp/mod.rs` → `["ocp"]`, `ocp/solve.rs` →
/// `["ocp", "solve"]`).
fn module_path(rel: &Path) -> Vec<String> {
    let mut parts: Vec<String> = rel.iter().map(|c| c.to_string_lossy().into_owned()).collect();
    let last = parts.pop().unwrap_or_default();
    let stem = last.trim_end_matches(".rs");
    if stem != "mod" {
        parts.push(stem.to_string());
    }
    parts
}

fn ident_at(s: &str) -> &str {
    let end = s.find(|c: char| !(c.is_ascii_alphanumeric() || c == '_')).unwrap_or(s.len());
    &s[..end]
}

/// The first path segments after `crate::` (or `hybrid_trajopt::`) in `rest`: one name, or the
/// names of a group `{a::x, b}` (nested groups are only scanned for their first segments).
fn first_segments(rest: &str) -> Vec<String> {
    let Some(group) = rest.strip_prefix('{') else {
        return vec![ident_at(rest).to_string()];
    };
    let mut names = Vec::new();
    let (mut depth, mut start) = (0usize, true);
    for (i, c) in group.char_indices() {
        match c {
            '{' => depth += 1,
            '}' if depth == 0 => break,
            '}' => depth -= 1,
            ',' if depth == 0 => start = true,
            c if start && (c.is_ascii_alphabetic() || c == '_') => {
                names.push(ident_at(&group[i..]).to_string());
                start = false;
            }
            _ => {}
        }
    }
    names
}

/// The top-level modules `line` refers to, seen from a file whose module path has `depth`
/// segments.
fn references(line: &str, depth: usize) -> Vec<String> {
    let mut out = Vec::new();
    for prefix in ["crate::", "hybrid_trajopt::"] {
        let mut from = 0;
        while let Some(i) = line[from..].find(prefix) {
            let at = from + i;
            let boundary = line[..at]
                .chars()
                .next_back()
                .is_none_or(|c| !(c.is_ascii_alphanumeric() || c == '_'));
            if boundary {
                out.extend(first_segments(&line[at + prefix.len()..]));
            }
            from = at + prefix.len();
        }
    }
    // `super::super::NAME` climbing exactly to the crate root.
    let mut from = 0;
    while let Some(i) = line[from..].find("super::") {
        let at = from + i;
        let mut rest = &line[at..];
        let mut climbs = 0;
        while let Some(r) = rest.strip_prefix("super::") {
            climbs += 1;
            rest = r;
        }
        if climbs == depth {
            out.extend(first_segments(rest));
        }
        from = at + climbs * "super::".len();
    }
    out
}

#[test]
fn every_reference_points_down_the_layers() {
    let src = Path::new(ROOT).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut upward = Vec::new();
    let mut scanned = 0;
    for file in &files {
        let rel = file.strip_prefix(&src).unwrap();
        let path = module_path(rel);
        let Some(own) = path.first().and_then(|m| layer(m)) else {
            // lib.rs, main.rs, error.rs (see the module documentation).
            assert!(
                ["lib", "main", "error"].contains(&path[0].as_str()),
                "{}: a top-level module with no layer: add it to LAYERS",
                rel.display()
            );
            continue;
        };
        scanned += 1;
        let text = std::fs::read_to_string(file).unwrap();
        for (n, line) in text.lines().enumerate() {
            for target in references(line, path.len()) {
                if layer(&target).is_some_and(|l| l > own) {
                    upward.push(format!(
                        "src/{}:{}: {} -> {}: {}",
                        rel.display(),
                        n + 1,
                        path[0],
                        target,
                        line.trim()
                    ));
                }
            }
        }
    }
    assert!(scanned > 100, "only {scanned} files scanned under {}", src.display());
    assert!(upward.is_empty(), "{} upward references:\n{}", upward.len(), upward.join("\n"));
}

/// The scanner itself finds what it must: plain paths, groups, doc links and `super::` chains.
#[test]
fn the_scanner_finds_every_form_of_reference() {
    assert_eq!(references("use crate::io::problem_file::ProblemFile;", 2), ["io"]);
    assert_eq!(
        references("use crate::{io::IoError, ocp::{A, B}, Error};", 2),
        ["io", "ocp", "Error"]
    );
    assert_eq!(
        references("/// see [`crate::io::plots`] and hybrid_trajopt::cli", 1),
        ["io", "cli"]
    );
    assert_eq!(references("use super::super::io::X;", 2), ["io"]);
    assert_eq!(references("use super::kkt::violation;", 2), Vec::<String>::new());
    assert_eq!(references("let x = mycrate::io::f();", 1), Vec::<String>::new());
    assert_eq!(module_path(Path::new("ocp/mod.rs")), ["ocp"]);
    assert_eq!(module_path(Path::new("io/plots/mod.rs")), ["io", "plots"]);
}
