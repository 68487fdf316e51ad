//! Which knots of a receding horizon a real-time iteration linearizes anew; the others keep the
//! derivatives of an earlier tick, shifted one knot per tick with the iterate.
//!
//! The entry point here is [`Relinearization`]. A receding horizon's knot k at one tick is knot
//! k + 1 of the previous tick (the same time, one tick closer): its derivatives at the previous
//! iterate are a good approximation of those at the shifted one. Keeping them, shifted, leaves
//! the QP of a real-time iteration an exact linearization in its right-hand sides (the
//! constraint residuals and the cost gradient are evaluated at every knot, every tick) with
//! Jacobians of earlier ticks at the knots not relinearized: a real-time iteration with an
//! inexact Jacobian, whose fixed point satisfies the constraints exactly. The derivative work,
//! the loop null spaces and the elimination of all but a few knots are then done once per
//! knot and reused ([`crate::ocp::EulerTranscription::shift_knots`],
//! [`crate::ocp::OcpQpSolver::shift`]).

/// The knots `0..=N` whose derivatives a real-time iteration computes anew, in two parts: the
/// dynamics rows of stage k (knot k's inverse-dynamics derivatives, k < N) and the loop rows of
/// knot k (its loop Jacobian and null space, k ≥ 1; with them the tracked frames' Jacobians).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Relinearization {
    /// Per knot: the dynamics rows' derivatives are new.
    pub dynamics: Vec<bool>,
    /// Per knot: the loop rows' derivatives are new.
    pub loops: Vec<bool>,
}

impl Relinearization {
    /// Every knot anew (a full linearization), horizon `n`.
    pub fn all(n: usize) -> Self {
        Self { dynamics: vec![true; n + 1], loops: vec![true; n + 1] }
    }

    /// The knots a tick must linearize after a shift, plus `count` more in turn: the first
    /// knot's dynamics (the measured state moves them), the dynamics of knot N − 1 (the
    /// repeated last stage has none yet) and the loops of knot N (its shifted slot is empty),
    /// then knots `1..N−1` in turn from the `tick`-th on, so that each is at most
    /// `⌈(N − 1) / count⌉` ticks old (`count = 0`: only the first and the last ones;
    /// `count ≥ N − 1`: [`Relinearization::all`]).
    pub fn shifted(n: usize, tick: usize, count: usize) -> Self {
        let inner = n.saturating_sub(1); // knots 1..=n−1
        if count >= inner {
            return Self::all(n);
        }
        let mut r = Self { dynamics: vec![false; n + 1], loops: vec![false; n + 1] };
        r.dynamics[0] = true;
        if n >= 1 {
            r.dynamics[n - 1] = true;
            r.loops[n] = true;
        }
        for i in 0..count {
            let k = 1 + (tick * count + i) % inner;
            r.dynamics[k] = true;
            r.loops[k] = true;
        }
        r
    }

    /// Horizon N.
    pub fn horizon(&self) -> usize {
        self.dynamics.len().saturating_sub(1)
    }

    /// Whether knot k is evaluated with derivatives.
    pub fn derivatives(&self, k: usize) -> bool {
        self.dynamics.get(k).copied().unwrap_or(true) || self.loops.get(k).copied().unwrap_or(true)
    }

    /// Whether knot k's elimination changes: its own dynamics rows, or the null space of knot
    /// k − 1, k or k + 1 (the elimination of knot k uses those three).
    pub fn elimination(&self, k: usize) -> bool {
        let loops = |j: usize| self.loops.get(j).copied().unwrap_or(false);
        self.dynamics.get(k).copied().unwrap_or(true)
            || (k >= 1 && loops(k - 1))
            || loops(k)
            || loops(k + 1)
    }

    /// Whether every knot is anew.
    pub fn is_all(&self) -> bool {
        self.dynamics.iter().chain(&self.loops).all(|&b| b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shifted plan covers the first and last knots every tick and every inner knot in
    /// turn; the elimination follows the null spaces' neighbours.
    #[test]
    fn shifted_plan_visits_every_inner_knot() {
        let n = 10;
        let mut age = vec![0usize; n + 1];
        for tick in 0..40 {
            let r = Relinearization::shifted(n, tick, 2);
            assert!(r.dynamics[0] && r.dynamics[n - 1] && r.loops[n], "tick {tick}");
            // Two in turn, plus knots 0 and N − 1 (one of the two may be N − 1).
            let fresh = r.dynamics.iter().filter(|&&b| b).count();
            assert!((3..=4).contains(&fresh), "tick {tick}: {fresh}");
            for (k, a) in age.iter_mut().enumerate().take(n).skip(1) {
                *a = if r.dynamics[k] && r.loops[k] { 0 } else { *a + 1 };
                assert!(*a < 5, "knot {k} is {a} ticks old at tick {tick}");
            }
            for k in 0..=n {
                let neighbour =
                    (k >= 1 && r.loops[k - 1]) || r.loops[k] || r.loops.get(k + 1) == Some(&true);
                assert_eq!(r.elimination(k), r.dynamics[k] || neighbour);
            }
        }
        assert!(Relinearization::shifted(n, 3, n - 1).is_all());
        assert!(Relinearization::all(n).is_all());
    }
}
