//! Output directories that are never half-written: every file of a run goes into a staging
//! directory beside the destination, which takes the destination's place only once all files are
//! written. A failed run leaves the destination as it was; a killed run leaves no destination at
//! all (its previous contents wait in `.<name>.previous`), so no `summary.json` can claim a success
//! the run did not have.
//!
//! The entry point here is [`OutputDir::prepare`]: called before the solve, it checks that the
//! destination can be written (so a long solve cannot end in "cannot create"), and moves a
//! previous output aside. [`write_solve_outputs`] and [`write_compare_outputs`] then write and
//! commit. [`default_dir`] makes a default destination from a problem name that may hold any
//! characters (`../../escape` stays inside `out/`).

use super::multipliers::MultipliersFile;
use super::IoError;
use std::path::{Path, PathBuf};

/// Files an output directory may hold for [`OutputDir::prepare`] to replace it: the outputs of
/// `solve`, `compare` and `capacity` and figures (the directory is replaced as a whole, so
/// anything else in it would be lost); a `capacity` output also holds plan subdirectories.
fn is_output_file(name: &str) -> bool {
    let ext = Path::new(name).extension().and_then(|e| e.to_str()).unwrap_or("");
    !name.starts_with('.') && matches!(ext, "json" | "svg" | "md" | "rrd" | "png" | "html")
}

/// An output directory being written: files go into [`OutputDir::staging`]; [`OutputDir::commit`]
/// puts them in place. Dropped without a commit, it removes the staging directory and puts the
/// previous output back.
#[derive(Debug)]
pub struct OutputDir {
    dest: PathBuf,
    staging: PathBuf,
    previous: Option<PathBuf>,
    committed: bool,
}

fn file_err(path: &Path, what: &str, e: std::io::Error) -> IoError {
    IoError::File { path: path.display().to_string(), reason: format!("{what}: {e}") }
}

impl OutputDir {
    /// Checks that `dest` can be written and moves a previous output there aside (to
    /// `.<name>.previous` beside it).
    ///
    /// Refused, before any change: a `dest` that is a file, that has no name (`.`, `/`), or that
    /// holds anything but regular files `sqp-solve` writes (`*.json`, `*.svg`, `*.md`, `*.rrd`,
    /// `*.png`, `*.html`, including at least a `summary.json` or `compare.json`), since the whole
    /// directory is replaced; and a parent in which no directory can be created.
    pub fn prepare(dest: impl AsRef<Path>) -> Result<Self, IoError> {
        let dest = dest.as_ref().to_path_buf();
        let refuse = |reason: String| IoError::File { path: dest.display().to_string(), reason };
        let name = match dest.file_name().and_then(|n| n.to_str()) {
            Some(n) if n != "." && n != ".." => n.to_string(),
            _ => return Err(refuse("an output directory must end in a directory name".into())),
        };
        if dest.exists() {
            check_replaceable(&dest).map_err(refuse)?;
        }
        let parent = match dest.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&parent)
            .map_err(|e| file_err(&parent, "cannot create the output directory's parent", e))?;
        let staging = parent.join(format!(".{name}.partial"));
        if staging.exists() {
            // Left by a killed run.
            std::fs::remove_dir_all(&staging)
                .map_err(|e| file_err(&staging, "cannot remove a stale staging directory", e))?;
        }
        std::fs::create_dir(&staging)
            .map_err(|e| file_err(&staging, "cannot create the staging directory", e))?;
        let mut out = OutputDir { dest, staging, previous: None, committed: false };
        let probe = out.staging.join("write-test.json");
        std::fs::write(&probe, b"{}")
            .and_then(|()| std::fs::remove_file(&probe))
            .map_err(|e| file_err(&out.staging, "cannot write into the output directory", e))?;
        let previous = parent.join(format!(".{name}.previous"));
        if previous.exists() {
            // Left by a killed run (whose destination is gone): older than any output now.
            std::fs::remove_dir_all(&previous)
                .map_err(|e| file_err(&previous, "cannot remove an old previous output", e))?;
        }
        if out.dest.exists() {
            std::fs::rename(&out.dest, &previous)
                .map_err(|e| file_err(&out.dest, "cannot move the previous output aside", e))?;
            out.previous = Some(previous);
        }
        Ok(out)
    }

    /// Where the files go until [`OutputDir::commit`].
    pub fn staging(&self) -> &Path {
        &self.staging
    }

    /// The destination.
    pub fn dest(&self) -> &Path {
        &self.dest
    }

    /// Puts the staged files in place (one rename) and removes the previous output. Returns the
    /// destination.
    pub fn commit(mut self) -> Result<PathBuf, IoError> {
        std::fs::rename(&self.staging, &self.dest)
            .map_err(|e| file_err(&self.dest, "cannot move the outputs into place", e))?;
        self.committed = true;
        if let Some(p) = self.previous.take() {
            // The new outputs are in place; a leftover copy of the old ones is harmless.
            let _ = std::fs::remove_dir_all(p);
        }
        Ok(self.dest.clone())
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        if self.committed {
            return;
        }
        let _ = std::fs::remove_dir_all(&self.staging);
        if let Some(p) = self.previous.take() {
            let _ = std::fs::rename(p, &self.dest);
        }
    }
}

/// Why an existing `dest` may not be replaced, if so.
fn check_replaceable(dest: &Path) -> Result<(), String> {
    if !dest.is_dir() {
        return Err("exists and is not a directory".into());
    }
    let entries = std::fs::read_dir(dest).map_err(|e| format!("cannot list it: {e}"))?;
    let mut ours = false;
    for e in entries {
        let e = e.map_err(|e| format!("cannot list it: {e}"))?;
        let name = e.file_name().to_string_lossy().into_owned();
        let is_file = e.file_type().is_ok_and(|t| t.is_file());
        // A capacity study's plans: subdirectories that are solve outputs themselves.
        let is_plan = e.file_type().is_ok_and(|t| t.is_dir())
            && !name.starts_with('.')
            && e.path().join("summary.json").is_file()
            && check_replaceable(&e.path()).is_ok();
        if is_plan {
            continue;
        }
        if !is_file || !is_output_file(&name) {
            return Err(format!(
                "holds `{name}`, which is not an output of sqp-solve; an output directory is \
                 replaced as a whole, so choose a new or empty directory (or remove `{name}`)"
            ));
        }
        ours |= name == "summary.json" || name == "compare.json" || name == "capacity.json";
    }
    // An empty directory is fine; a non-empty one must be an earlier output.
    let empty = std::fs::read_dir(dest).map(|mut d| d.next().is_none()).unwrap_or(false);
    if !ours && !empty {
        return Err("holds files but no summary.json or compare.json, so it is not an output of \
                    sqp-solve; an output directory is replaced as a whole, so choose a new or \
                    empty directory"
            .into());
    }
    Ok(())
}

/// A file name made of the letters, digits, `-`, `_` and `.` of `name` (others become `_`; no
/// leading `.`), so that a problem name can never leave the directory it is joined to.
pub fn safe_file_name(name: &str) -> String {
    let mapped: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.') { c } else { '_' })
        .collect();
    let trimmed = mapped.trim_start_matches('.');
    if trimmed.is_empty() {
        "problem".into()
    } else {
        trimmed.into()
    }
}

/// The default output directory `out/<name>-<tag>`, `name` made safe by [`safe_file_name`].
pub fn default_dir(name: &str, tag: &str) -> PathBuf {
    Path::new("out").join(safe_file_name(&format!("{name}-{tag}")))
}

fn write_file(dir: &Path, name: &str, contents: &[u8]) -> Result<(), IoError> {
    let path = dir.join(name);
    std::fs::write(&path, contents).map_err(|e| file_err(&path, "cannot write", e))
}

/// Writes a solve's outputs ([`super::write_solution`]: `trajectory.json`, `summary.json`, the
/// plots) into `out`'s staging directory and commits it. Returns the destination.
pub fn write_solve_outputs(
    out: OutputDir,
    problem: &crate::ocp::LiftProblem,
    result: &crate::ocp::OcpResult,
) -> Result<PathBuf, IoError> {
    super::write_solution(out.staging(), problem, &result.trajectory, &result.summary)?;
    out.commit()
}

/// Writes `capacity.json`, `capacity.md`, `capacity.svg` and the plans of a capacity study (one
/// subdirectory per plan, see [`super::capacity_report`]) into `out`'s staging directory and
/// commits it. Returns the destination.
pub fn write_capacity_outputs(
    out: OutputDir,
    report: &crate::study::CapacityReport,
) -> Result<PathBuf, IoError> {
    let dir = out.staging().to_path_buf();
    let text = serde_json::to_vec_pretty(report)
        .map_err(|e| IoError::Format { path: "capacity.json".into(), reason: e.to_string() })?;
    write_file(&dir, "capacity.json", &text)?;
    write_file(&dir, "capacity.md", super::capacity_report::capacity_markdown(report).as_bytes())?;
    write_file(&dir, "capacity.svg", super::capacity_figure::capacity_svg(report).as_bytes())?;
    for (name, plan) in super::capacity_report::plans(report) {
        let sub = dir.join(&name);
        super::write_solution(&sub, &plan.problem, &plan.trajectory, &plan.summary)?;
        if let Some(d) = &plan.duals {
            let f = MultipliersFile::new(&plan.record.solver, Some(plan.record.mass_kg), d);
            let text = serde_json::to_vec(&f).map_err(|e| IoError::Format {
                path: "multipliers.json".into(),
                reason: e.to_string(),
            })?;
            write_file(&sub, "multipliers.json", &text)?;
        }
    }
    out.commit()
}

/// Writes `compare.json`, `compare.md` and the comparison's figures
/// ([`super::plots::write_compare_plots`]) into `out`'s staging directory and commits it.
/// Returns the destination.
pub fn write_compare_outputs(
    out: OutputDir,
    plans: &crate::ocp::ComparisonPlans,
) -> Result<PathBuf, IoError> {
    let dir = out.staging().to_path_buf();
    let c = &plans.comparison;
    let text = serde_json::to_vec_pretty(c)
        .map_err(|e| IoError::Format { path: "compare.json".into(), reason: e.to_string() })?;
    write_file(&dir, "compare.json", &text)?;
    write_file(&dir, "compare.md", c.markdown().as_bytes())?;
    super::plots::write_compare_plots(&dir, &plans.full_problem, &plans.plans)
        .map_err(|e| file_err(out.dest(), "cannot write the comparison's figures", e))?;
    out.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("output_dir_{tag}_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn names_cannot_escape() {
        assert_eq!(safe_file_name("../../escape"), "_.._escape");
        assert_eq!(safe_file_name("a/b\\c d"), "a_b_c_d");
        assert_eq!(safe_file_name(".."), "problem");
        assert_eq!(default_dir("../../escape", "full"), Path::new("out/_.._escape-full"));
    }

    #[test]
    fn commit_replaces_and_drop_restores() {
        let d = scratch("commit");
        let dest = d.join("run");
        std::fs::create_dir(&dest).unwrap();
        std::fs::write(dest.join("summary.json"), "old").unwrap();
        // Dropped without commit: the previous output comes back, the staging goes.
        let out = OutputDir::prepare(&dest).unwrap();
        assert!(!dest.exists(), "the previous output is moved aside while the run lasts");
        std::fs::write(out.staging().join("summary.json"), "new").unwrap();
        drop(out);
        assert_eq!(std::fs::read_to_string(dest.join("summary.json")).unwrap(), "old");
        assert!(!d.join(".run.partial").exists());
        // Committed: the new output replaces the old one, nothing is left beside it.
        let out = OutputDir::prepare(&dest).unwrap();
        std::fs::write(out.staging().join("summary.json"), "new").unwrap();
        out.commit().unwrap();
        assert_eq!(std::fs::read_to_string(dest.join("summary.json")).unwrap(), "new");
        let left: Vec<_> = std::fs::read_dir(&d).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(left, vec![std::ffi::OsString::from("run")]);
    }

    #[test]
    fn foreign_contents_and_files_are_refused() {
        let d = scratch("foreign");
        let dest = d.join("home");
        std::fs::create_dir(&dest).unwrap();
        std::fs::write(dest.join("notes.txt"), "mine").unwrap();
        let e = OutputDir::prepare(&dest).unwrap_err().to_string();
        assert!(e.contains("notes.txt"), "{e}");
        std::fs::remove_file(dest.join("notes.txt")).unwrap();
        std::fs::create_dir(dest.join("tracking.svg")).unwrap();
        let e = OutputDir::prepare(&dest).unwrap_err().to_string();
        assert!(e.contains("tracking.svg"), "{e}");
        std::fs::write(d.join("file"), "x").unwrap();
        let e = OutputDir::prepare(d.join("file")).unwrap_err().to_string();
        assert!(e.contains("not a directory"), "{e}");
        let e = OutputDir::prepare(".").unwrap_err().to_string();
        assert!(e.contains("directory name"), "{e}");
        assert!(std::fs::read_dir(&d).unwrap().all(|e| !e
            .unwrap()
            .file_name()
            .to_string_lossy()
            .starts_with('.')));
    }
}
