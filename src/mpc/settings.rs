//! Settings of the receding-horizon controller: the `[mpc]` table of a problem file (read by
//! `ProblemFile::mpc_settings` in the file layer).

use crate::model::ModelError;
use serde::{Deserialize, Serialize};

/// The `[mpc]` table (every key optional; unknown keys are errors). Weights follow the problem
/// file's convention: every term is `weight · ½ ‖r‖²`, running terms times the interval length.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MpcSettings {
    /// Intervals N of the receding horizon (its length is N / rate). Default 10 (a 0.1 s
    /// horizon at 100 Hz: on the RH5 lift it tracks within 0.5 mm at half the time per tick of
    /// N = 20, see README, MPC).
    pub horizon: usize,
    /// Control rate (Hz): one tick per 1/rate s, which is also the horizon's interval.
    /// Default 100.
    pub rate: f64,
    /// Interior-point iterations of the QP per tick: the real-time iteration's fixed budget.
    /// Default 20.
    pub qp_iterations: usize,
    /// Relative KKT tolerance of the interior point within a tick ([`IpmSettings::tol`] of the
    /// QP): a real-time iteration's QP need not be solved further than the next tick's
    /// linearization error. Default 1e-5 (the offline solves use 1e-12; on the RH5 lift 1e-5
    /// takes 3 interior-point iterations per tick where 1e-8 took 5, the hands at the same
    /// distances from the targets).
    ///
    /// [`IpmSettings::tol`]: crate::qp::ocp_ipm::IpmSettings::tol
    pub qp_tolerance: f64,
    /// Knots relinearized per tick in turn, besides the first and the last ones: the other
    /// knots keep the derivatives and elimination of the tick they were last relinearized at,
    /// shifted with the iterate (see [`crate::ocp::relinearization`]); each is at most
    /// ⌈(N − 1) / relinearize⌉ ticks old. `relinearize ≥ N − 1` relinearizes every knot.
    /// Default 2.
    pub relinearize: usize,
    /// Real-time iterations on the first horizon before the first command (the robot is at rest
    /// at its start). Default 10.
    pub initial_iterations: usize,
    /// How long the closed loop runs past the plan's nominal duration, holding its final state
    /// (s). Default 0.5.
    pub hold: f64,
    /// Running weight of each tracked frame's position toward the plan's (1/m²/s). Default 1e4.
    pub frame: f64,
    /// Weight of the frame positions at the horizon's last knot. Default 1e4.
    pub frame_terminal: f64,
    /// Running weight of the independent joints toward the plan's positions (times the problem's
    /// posture factors). Default 10.
    pub posture: f64,
    /// Terminal posture weight. Default 10.
    pub posture_terminal: f64,
    /// Running weight of the independent joints' velocities toward the plan's. Default 1.
    pub velocity: f64,
    /// Terminal velocity weight. Default 1.
    pub velocity_terminal: f64,
    /// Weight of the actuator efforts' deviation from the plan's, `W (u − u*)` with the
    /// problem's control scales `W`. Default 1e-3.
    pub control: f64,
    /// Gain of the disturbance observer in [0, 1]: the fraction of each tick's new estimate of
    /// the generalized effort the model lacks that enters the running estimate (0: no observer).
    /// Default 0.3.
    pub observer_gain: f64,
    /// Whole ticks between a command and its effect on the robot (an actuator delay the
    /// controller knows). With d > 0 each tick predicts the measured state d ticks ahead through
    /// the commands still in flight (the controller's model, without the disturbance estimate)
    /// and plans from there; the commands in flight at the start are the static holding efforts
    /// of the start state. Default 0.
    pub delay: usize,
    /// Threads of the controller's own pool, in which each tick's real-time iterations run
    /// (their per-stage loops are rayon parallel loops). Default 1: on 2 loaded cores a
    /// sequential tick took less time than one spread over the global pool (see README, MPC).
    pub threads: usize,
}

impl Default for MpcSettings {
    fn default() -> Self {
        Self {
            horizon: 10,
            rate: 100.0,
            qp_iterations: 20,
            qp_tolerance: 1e-5,
            relinearize: 2,
            initial_iterations: 10,
            hold: 0.5,
            frame: 1e4,
            frame_terminal: 1e4,
            posture: 10.0,
            posture_terminal: 10.0,
            velocity: 1.0,
            velocity_terminal: 1.0,
            control: 1e-3,
            observer_gain: 0.3,
            delay: 0,
            threads: 1,
        }
    }
}

impl MpcSettings {
    /// Checks every field; the error names it.
    pub fn validate(&self) -> Result<(), ModelError> {
        let bad = |field: &str, why: &str| {
            Err(ModelError::InvalidOption { reason: format!("[mpc] {field} {why}") })
        };
        if self.horizon == 0 {
            return bad("horizon", "must be >= 1");
        }
        if !(self.rate.is_finite() && self.rate > 0.0) {
            return bad("rate", "must be a positive number of Hz");
        }
        if self.qp_iterations == 0 {
            return bad("qp_iterations", "must be >= 1");
        }
        if !(self.qp_tolerance.is_finite() && self.qp_tolerance > 0.0) {
            return bad("qp_tolerance", "must be a positive number");
        }
        if !(self.hold.is_finite() && self.hold >= 0.0) {
            return bad("hold", "must be finite and >= 0");
        }
        let weights = [
            ("frame", self.frame),
            ("frame_terminal", self.frame_terminal),
            ("posture", self.posture),
            ("posture_terminal", self.posture_terminal),
            ("velocity", self.velocity),
            ("velocity_terminal", self.velocity_terminal),
            ("control", self.control),
        ];
        for (name, w) in weights {
            if !(w.is_finite() && w >= 0.0) {
                return bad(name, "must be finite and >= 0");
            }
        }
        if self.control <= 0.0 {
            return bad("control", "must be > 0 (the QP needs curvature in every effort)");
        }
        if self.threads == 0 {
            return bad("threads", "must be >= 1");
        }
        if self.delay > self.horizon {
            return bad("delay", "must not exceed the horizon");
        }
        if !(0.0..=1.0).contains(&self.observer_gain) {
            return bad("observer_gain", "must lie in [0, 1]");
        }
        Ok(())
    }

    /// The tick (and horizon interval) length 1/rate (s).
    pub fn tick(&self) -> f64 {
        1.0 / self.rate
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The `[mpc]` table as `ProblemFile::mpc_settings` reads it: deserialized, then checked.
    fn read(text: &str) -> Result<MpcSettings, String> {
        let s: MpcSettings = toml::from_str(text).map_err(|e| e.to_string())?;
        s.validate().map_err(|e| e.to_string())?;
        Ok(s)
    }

    /// A partial table keeps the other defaults; a typo and a bad value are errors naming them.
    #[test]
    fn table_overrides_defaults_and_rejects_typos() {
        let s = read("horizon = 30\nframe = 5.0").unwrap();
        assert_eq!((s.horizon, s.frame, s.rate), (30, 5.0, 100.0));
        let e = read("horizn = 30").unwrap_err();
        assert!(e.contains("horizn"), "{e}");
        let e = read("observer_gain = 2.0").unwrap_err();
        assert!(e.contains("observer_gain"), "{e}");
        let e = read("horizon = 5\ndelay = 6").unwrap_err();
        assert!(e.contains("delay"), "{e}");
    }
}
