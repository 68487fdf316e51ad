//! Where each variable, constraint and residual of the transcription lives, and the structural
//! sparsity of the per-knot derivative blocks.
//!
//! The entry point here is [`Layout`]. Variables are ordered by stage: for k = 0..N−1,
//! `[a_k, u_k, λ_k, q_{k+1}, v_{k+1}]` (q_0, v_0 are fixed by the start and are not variables).
//! Constraints are ordered by stage too: for k = 0..N−1, dynamics (nv), velocity integration
//! (nv), position integration (nv), loop closure at k+1 (n_c).

use crate::model::Model;

/// Index arithmetic of the transcription.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Layout {
    /// Joints (nq = nv).
    pub nv: usize,
    /// Actuators.
    pub na: usize,
    /// Loop rows.
    pub nc: usize,
    /// Intervals N.
    pub n: usize,
    /// Variables per stage: `nv + na + nc + 2 nv`.
    pub stage_vars: usize,
    /// Constraints per stage: `3 nv + nc`.
    pub stage_rows: usize,
}

impl Layout {
    /// The layout for a model and N intervals.
    pub fn new(model: &Model, n: usize) -> Self {
        let nv = model.nv();
        let na = model.active_joints().len();
        let nc = model.n_loop_rows();
        Self { nv, na, nc, n, stage_vars: 3 * nv + na + nc, stage_rows: 3 * nv + nc }
    }

    /// Number of variables.
    pub fn num_variables(&self) -> usize {
        self.n * self.stage_vars
    }

    /// Number of constraints.
    pub fn num_constraints(&self) -> usize {
        self.n * self.stage_rows
    }

    /// First index of `a_k` (k < N).
    #[inline]
    pub fn a(&self, k: usize) -> usize {
        k * self.stage_vars
    }

    /// First index of `u_k` (k < N).
    #[inline]
    pub fn u(&self, k: usize) -> usize {
        k * self.stage_vars + self.nv
    }

    /// First index of `λ_k` (k < N).
    #[inline]
    pub fn lambda(&self, k: usize) -> usize {
        k * self.stage_vars + self.nv + self.na
    }

    /// First index of `q_k` (1 ≤ k ≤ N).
    #[inline]
    pub fn q(&self, k: usize) -> usize {
        (k - 1) * self.stage_vars + self.nv + self.na + self.nc
    }

    /// First index of `v_k` (1 ≤ k ≤ N).
    #[inline]
    pub fn v(&self, k: usize) -> usize {
        self.q(k) + self.nv
    }

    /// First dynamics row of stage k.
    #[inline]
    pub fn dyn_row(&self, k: usize) -> usize {
        k * self.stage_rows
    }
}

/// Structural sparsity of the per-knot blocks, from the kinematic tree and the loops.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BlockPatterns {
    /// `(i, j)` with joint i an ancestor of j or j of i: the pattern of M(q) and ∂τ/∂v.
    pub ancestor: Vec<(usize, usize)>,
    /// `ancestor` ∪ the pattern of ∂(J_cᵀλ)/∂q: the pattern of ∂(dynamics)/∂q.
    pub dq: Vec<(usize, usize)>,
    /// `(row, joint)` entries of J_c.
    pub jc: Vec<(usize, usize)>,
}

impl BlockPatterns {
    /// Patterns of `model`.
    pub fn new(model: &Model) -> Self {
        let n = model.nv();
        let mut dense = vec![false; n * n];
        let mut ancestor = Vec::new();
        for j in 0..n {
            for i in 0..n {
                if model.supports(i, j) || model.supports(j, i) {
                    ancestor.push((i, j));
                    dense[i * n + j] = true;
                }
            }
        }
        let mut jc = Vec::new();
        let mut extra = Vec::new();
        for l in model.loops() {
            let path = |start: Option<usize>| {
                let mut v = Vec::new();
                let mut k = start;
                while let Some(j) = k {
                    v.push(j);
                    k = model.joints()[j].parent;
                }
                v
            };
            let p = path(model.frames()[l.point_frame].parent);
            let r = path(model.frames()[l.reference_frame].parent);
            let mut moving: Vec<usize> =
                p.iter().chain(&r).copied().filter(|j| p.contains(j) != r.contains(j)).collect();
            moving.sort_unstable();
            moving.dedup();
            for row in l.row_offset..l.row_offset + l.axes.len() {
                for &j in &moving {
                    jc.push((row, j));
                }
            }
            for &i in &moving {
                for &j in &moving {
                    if !dense[i * n + j] {
                        dense[i * n + j] = true;
                        extra.push((i, j));
                    }
                }
            }
        }
        let mut dq = ancestor.clone();
        dq.extend(extra);
        dq.sort_unstable_by_key(|&(i, j)| (j, i));
        Self { ancestor, dq, jc }
    }
}
