//! Writing Rerun recordings from the command line (`solve --rerun`, `compare --rerun`, `view`):
//! available when `sqp-solve` is built with the cargo feature `rerun`, a clear error otherwise.

use anyhow::Result;
use hybrid_trajopt::ocp::{ActuatorPlan, LiftProblem};
use std::path::Path;

/// The error without the feature: how to get it.
#[cfg(not(feature = "rerun"))]
const NOT_BUILT: &str = "this sqp-solve was built without Rerun recording: build it with \
    `cargo build --release --features rerun` (see README, \"See the plan\")";

/// Fails early, before a solve, when recordings cannot be written.
pub fn check_available() -> Result<()> {
    #[cfg(not(feature = "rerun"))]
    anyhow::bail!(NOT_BUILT);
    #[cfg(feature = "rerun")]
    Ok(())
}

/// Writes `plans` (on `problem.full_model`) to the recording `path`.
pub fn write_plan_recording(
    path: &Path,
    problem: &LiftProblem,
    plans: &[ActuatorPlan],
) -> Result<()> {
    #[cfg(feature = "rerun")]
    {
        hybrid_trajopt::io::recording::write_recording(path, problem, plans)?;
        Ok(())
    }
    #[cfg(not(feature = "rerun"))]
    {
        let _ = (path, problem, plans);
        anyhow::bail!(NOT_BUILT)
    }
}
