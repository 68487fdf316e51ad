//! Gauss-Newton Hessian `σ Jᵣᵀ W Jᵣ` from a residual Jacobian with a fixed pattern.
//!
//! The entry point here is [`GaussNewtonPlan::new`]. The pattern of the upper triangle of the
//! product is computed once (symbolic sparse product); [`GaussNewtonPlan::values`] then computes
//! the values column by column with a dense accumulator (Gustavson's algorithm), in
//! `O(flops of the product)` time and without allocating.

use crate::nlp::{LeastSquaresPattern, NlpError, SparsityPattern};
use crate::qp::CscMatrix;

/// Precomputed structure of `Jᵣᵀ W Jᵣ` (upper triangle).
#[derive(Debug, Clone)]
pub struct GaussNewtonPlan {
    n: usize,
    /// The residual Jacobian in CSC (values refreshed by [`GaussNewtonPlan::values`]).
    jac: CscMatrix,
    /// Map from the residual pattern entries to `jac.nzval`.
    jac_map: Vec<usize>,
    /// Row-wise view of `jac`: for residual `r`, entries `row_ptr[r]..row_ptr[r+1]` of
    /// `(row_col, row_slot)` give column and `jac.nzval` index.
    row_ptr: Vec<usize>,
    row_col: Vec<usize>,
    row_slot: Vec<usize>,
    /// Upper-triangle pattern of the product in CSC.
    hess: CscMatrix,
    acc: Vec<f64>,
}

impl GaussNewtonPlan {
    /// Builds the product structure for residuals with pattern `ls` over `n` variables.
    pub fn new(ls: &LeastSquaresPattern, n: usize) -> Result<Self, NlpError> {
        ls.jacobian.check("least-squares Jacobian", ls.n_residuals, n)?;
        let (jac, jac_map) =
            CscMatrix::from_triplets(ls.n_residuals, n, &ls.jacobian.rows, &ls.jacobian.cols)
                .map_err(|e| NlpError::Pattern {
                    what: "least-squares Jacobian",
                    detail: e.to_string(),
                })?;
        let nr = ls.n_residuals;
        let mut row_ptr = vec![0usize; nr + 1];
        for &r in &jac.rowval {
            row_ptr[r + 1] += 1;
        }
        for r in 0..nr {
            row_ptr[r + 1] += row_ptr[r];
        }
        let mut next = row_ptr.clone();
        let mut row_col = vec![0usize; jac.nnz()];
        let mut row_slot = vec![0usize; jac.nnz()];
        for c in 0..n {
            for p in jac.colptr[c]..jac.colptr[c + 1] {
                let r = jac.rowval[p];
                row_col[next[r]] = c;
                row_slot[next[r]] = p;
                next[r] += 1;
            }
        }
        // Symbolic product, column by column (entries i <= j).
        let mut mark = vec![usize::MAX; n];
        let mut colptr = vec![0usize; n + 1];
        let mut rowval = Vec::new();
        let mut col_rows = Vec::new();
        for j in 0..n {
            col_rows.clear();
            for p in jac.colptr[j]..jac.colptr[j + 1] {
                let r = jac.rowval[p];
                for &i in &row_col[row_ptr[r]..row_ptr[r + 1]] {
                    if i <= j && mark[i] != j {
                        mark[i] = j;
                        col_rows.push(i);
                    }
                }
            }
            col_rows.sort_unstable();
            rowval.extend_from_slice(&col_rows);
            colptr[j + 1] = rowval.len();
        }
        let nnz = rowval.len();
        let hess = CscMatrix { nrows: n, ncols: n, colptr, rowval, nzval: vec![0.0; nnz] };
        Ok(Self { n, jac, jac_map, row_ptr, row_col, row_slot, hess, acc: vec![0.0; n] })
    }

    /// Pattern of the upper triangle of the product, in the order of [`GaussNewtonPlan::values`].
    pub fn pattern(&self) -> SparsityPattern {
        SparsityPattern::from_csc(&self.hess.colptr, &self.hess.rowval)
    }

    /// Number of entries of [`GaussNewtonPlan::pattern`].
    pub fn nnz(&self) -> usize {
        self.hess.nnz()
    }

    /// Writes `factor · Jᵣᵀ diag(weights) Jᵣ` (upper triangle, order of
    /// [`GaussNewtonPlan::pattern`]) into `out`, with `jac_values` in the order of the residual
    /// pattern.
    #[allow(clippy::needless_range_loop)]
    pub fn values(&mut self, factor: f64, weights: &[f64], jac_values: &[f64], out: &mut [f64]) {
        self.jac.scatter(&self.jac_map, jac_values);
        let jac = &self.jac;
        for j in 0..self.n {
            for p in jac.colptr[j]..jac.colptr[j + 1] {
                let r = jac.rowval[p];
                let wv = factor * weights[r] * jac.nzval[p];
                if wv == 0.0 {
                    continue;
                }
                for q in self.row_ptr[r]..self.row_ptr[r + 1] {
                    let i = self.row_col[q];
                    if i <= j {
                        self.acc[i] += wv * jac.nzval[self.row_slot[q]];
                    }
                }
            }
            for p in self.hess.colptr[j]..self.hess.colptr[j + 1] {
                let i = self.hess.rowval[p];
                out[p] = self.acc[i];
                self.acc[i] = 0.0;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn product_matches_dense_reference() {
        // 4 residuals over 3 variables, with a duplicated entry (2, 1) whose values add.
        let mut pat = SparsityPattern::new();
        let entries = [(0, 0), (0, 2), (1, 1), (2, 0), (2, 1), (2, 1), (3, 2)];
        for &(r, c) in &entries {
            pat.push(r, c);
        }
        let vals = [1.0, 2.0, -1.0, 3.0, 0.5, 1.5, 4.0];
        let w = [1.0, 2.0, 0.5, 3.0];
        let ls = LeastSquaresPattern { n_residuals: 4, jacobian: pat };
        let mut plan = GaussNewtonPlan::new(&ls, 3).unwrap();
        let mut out = vec![0.0; plan.nnz()];
        plan.values(2.0, &w, &vals, &mut out);
        let mut jd = [[0.0; 3]; 4];
        for (k, &(r, c)) in entries.iter().enumerate() {
            jd[r][c] += vals[k];
        }
        let p = plan.pattern();
        for (k, (&i, &j)) in p.rows.iter().zip(&p.cols).enumerate() {
            assert!(i <= j);
            let expect: f64 = (0..4).map(|r| 2.0 * w[r] * jd[r][i] * jd[r][j]).sum();
            assert!((out[k] - expect).abs() < 1e-14, "({i},{j}): {} vs {expect}", out[k]);
        }
        // Every structurally nonzero upper entry is present: (0,0),(0,1),(0,2),(1,1),(2,2).
        assert_eq!(p.len(), 5);
    }
}
