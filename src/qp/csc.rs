//! Compressed sparse column matrices with a fixed pattern and value maps.
//!
//! The entry point here is [`CscMatrix::from_triplets`]: it turns a list of `(row, col)` entries
//! into a CSC pattern and returns, for every input entry, the index of the stored value it lands
//! in (duplicates land in the same slot and are summed when values are scattered). Every sparse
//! matrix of the SQP is built this way once, at setup; iterations only scatter values through the
//! map ([`CscMatrix::scatter`]), which is `O(nnz)` and allocation-free.

use super::QpError;

/// A sparse matrix in compressed sparse column (CSC) format, 0-based.
///
/// Invariants (checked by [`CscMatrix::check`]): `colptr.len() == ncols + 1`, `colptr[0] == 0`,
/// `colptr` non-decreasing, `colptr[ncols] == rowval.len() == nzval.len()`, and within each column
/// the row indices are strictly increasing and `< nrows`.
#[derive(Debug, Clone, PartialEq)]
pub struct CscMatrix {
    /// Number of rows.
    pub nrows: usize,
    /// Number of columns.
    pub ncols: usize,
    /// Column pointers (length `ncols + 1`): column `j` holds entries `colptr[j]..colptr[j+1]`.
    pub colptr: Vec<usize>,
    /// Row index of each stored entry.
    pub rowval: Vec<usize>,
    /// Value of each stored entry.
    pub nzval: Vec<f64>,
}

impl CscMatrix {
    /// An `nrows × ncols` matrix without stored entries.
    pub fn empty(nrows: usize, ncols: usize) -> Self {
        Self { nrows, ncols, colptr: vec![0; ncols + 1], rowval: Vec::new(), nzval: Vec::new() }
    }

    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.rowval.len()
    }

    /// Builds the pattern of an `nrows × ncols` matrix from entries `(rows[k], cols[k])`.
    ///
    /// Returns the matrix (values zero) and `map` with `map[k]` = index in `nzval` of entry `k`.
    /// Duplicate entries share one slot. Fails if an index is out of range or the slices differ in
    /// length.
    pub fn from_triplets(
        nrows: usize,
        ncols: usize,
        rows: &[usize],
        cols: &[usize],
    ) -> Result<(Self, Vec<usize>), QpError> {
        if rows.len() != cols.len() {
            return Err(QpError::Invalid {
                what: "triplets",
                detail: format!("{} row indices but {} column indices", rows.len(), cols.len()),
            });
        }
        for (k, (&r, &c)) in rows.iter().zip(cols).enumerate() {
            if r >= nrows || c >= ncols {
                return Err(QpError::Invalid {
                    what: "triplets",
                    detail: format!("entry {k} at ({r}, {c}) outside a {nrows} x {ncols} matrix"),
                });
            }
        }
        // Counting sort by column, then sort each column by row and merge duplicates.
        let mut count = vec![0usize; ncols + 1];
        for &c in cols {
            count[c + 1] += 1;
        }
        for j in 0..ncols {
            count[j + 1] += count[j];
        }
        let mut order = vec![0usize; rows.len()];
        let mut next = count.clone();
        for (k, &c) in cols.iter().enumerate() {
            order[next[c]] = k;
            next[c] += 1;
        }
        let mut colptr = vec![0usize; ncols + 1];
        let mut rowval = Vec::with_capacity(rows.len());
        let mut map = vec![0usize; rows.len()];
        for j in 0..ncols {
            let seg = &mut order[count[j]..count[j + 1]];
            seg.sort_unstable_by_key(|&k| rows[k]);
            let mut last: Option<usize> = None;
            for &k in seg.iter() {
                if last != Some(rows[k]) {
                    rowval.push(rows[k]);
                    last = Some(rows[k]);
                }
                map[k] = rowval.len() - 1;
            }
            colptr[j + 1] = rowval.len();
        }
        let nzval = vec![0.0; rowval.len()];
        Ok((Self { nrows, ncols, colptr, rowval, nzval }, map))
    }

    /// Builds the upper triangle of a symmetric `n × n` matrix from entries `(rows[k], cols[k])`.
    ///
    /// Entries below the diagonal are mirrored into the upper triangle (`(i, j)` with `i > j` is
    /// stored at `(j, i)`), so a caller may give either triangle or both halves of a symmetric
    /// pattern; values of entries that land in the same slot are summed. With
    /// `with_diagonal`, every diagonal entry is present in the pattern (needed for
    /// regularization); `diag[j]` is then the index of entry `(j, j)`.
    pub fn upper_from_triplets(
        n: usize,
        rows: &[usize],
        cols: &[usize],
        with_diagonal: bool,
    ) -> Result<(Self, Vec<usize>, Vec<usize>), QpError> {
        let extra = if with_diagonal { n } else { 0 };
        let mut r = Vec::with_capacity(rows.len() + extra);
        let mut c = Vec::with_capacity(rows.len() + extra);
        for (&i, &j) in rows.iter().zip(cols) {
            r.push(i.min(j));
            c.push(i.max(j));
        }
        if with_diagonal {
            r.extend(0..n);
            c.extend(0..n);
        }
        let (m, mut map) = Self::from_triplets(n, n, &r, &c)?;
        let diag = if with_diagonal { map.split_off(rows.len()) } else { Vec::new() };
        map.truncate(rows.len());
        Ok((m, map, diag))
    }

    /// Sets `nzval` to zero, then adds `values[k]` to `nzval[map[k]]` for every `k`.
    pub fn scatter(&mut self, map: &[usize], values: &[f64]) {
        self.nzval.fill(0.0);
        for (&slot, &v) in map.iter().zip(values) {
            self.nzval[slot] += v;
        }
    }

    /// Index in `nzval` of entry `(row, col)`, if it is in the pattern.
    pub fn find(&self, row: usize, col: usize) -> Option<usize> {
        if col >= self.ncols {
            return None;
        }
        let range = self.colptr[col]..self.colptr[col + 1];
        self.rowval[range.clone()].binary_search(&row).ok().map(|p| range.start + p)
    }

    /// Checks the CSC invariants listed in the type documentation.
    pub fn check(&self, what: &'static str) -> Result<(), QpError> {
        let bad = |detail: String| Err(QpError::Invalid { what, detail });
        if self.colptr.len() != self.ncols + 1 || self.colptr[0] != 0 {
            return bad(format!(
                "colptr has length {} (expected {}) or does not start at 0",
                self.colptr.len(),
                self.ncols + 1
            ));
        }
        if self.colptr[self.ncols] != self.rowval.len() || self.rowval.len() != self.nzval.len() {
            return bad(format!(
                "colptr ends at {}, rowval has {} entries, nzval has {}",
                self.colptr[self.ncols],
                self.rowval.len(),
                self.nzval.len()
            ));
        }
        for j in 0..self.ncols {
            if self.colptr[j] > self.colptr[j + 1] {
                return bad(format!("colptr decreases at column {j}"));
            }
            let col = &self.rowval[self.colptr[j]..self.colptr[j + 1]];
            for w in col.windows(2) {
                if w[0] >= w[1] {
                    return bad(format!("rows of column {j} not strictly increasing"));
                }
            }
            if let Some(&r) = col.last() {
                if r >= self.nrows {
                    return bad(format!("row {r} in column {j} >= nrows = {}", self.nrows));
                }
            }
        }
        Ok(())
    }

    /// True if every stored entry `(i, j)` has `i <= j`.
    pub fn is_upper_triangular(&self) -> bool {
        (0..self.ncols)
            .all(|j| self.rowval[self.colptr[j]..self.colptr[j + 1]].iter().all(|&i| i <= j))
    }

    /// `y += A x` (`x` of length `ncols`, `y` of length `nrows`).
    pub fn mul_add(&self, x: &[f64], y: &mut [f64]) {
        for (j, &xj) in x.iter().enumerate().take(self.ncols) {
            for p in self.colptr[j]..self.colptr[j + 1] {
                y[self.rowval[p]] += self.nzval[p] * xj;
            }
        }
    }

    /// `y += Aᵀ x` (`x` of length `nrows`, `y` of length `ncols`).
    pub fn mul_t_add(&self, x: &[f64], y: &mut [f64]) {
        for (j, yj) in y.iter_mut().enumerate().take(self.ncols) {
            let mut s = 0.0;
            for p in self.colptr[j]..self.colptr[j + 1] {
                s += self.nzval[p] * x[self.rowval[p]];
            }
            *yj += s;
        }
    }

    /// `y += S x` where `self` stores the upper triangle of the symmetric matrix `S`.
    pub fn sym_upper_mul_add(&self, x: &[f64], y: &mut [f64]) {
        for j in 0..self.ncols {
            for p in self.colptr[j]..self.colptr[j + 1] {
                let i = self.rowval[p];
                let v = self.nzval[p];
                y[i] += v * x[j];
                if i != j {
                    y[j] += v * x[i];
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn triplets_merge_duplicates_and_sort_rows() {
        let rows = [2, 0, 2, 1, 0];
        let cols = [0, 0, 0, 2, 2];
        let (m, map) = CscMatrix::from_triplets(3, 3, &rows, &cols).unwrap();
        m.check("m").unwrap();
        assert_eq!(m.colptr, vec![0, 2, 2, 4]);
        assert_eq!(m.rowval, vec![0, 2, 0, 1]);
        assert_eq!(map[0], map[2]);
        let mut m = m;
        m.scatter(&map, &[1.0, 2.0, 3.0, 4.0, 5.0]);
        assert_eq!(m.nzval, vec![2.0, 4.0, 5.0, 4.0]);
        assert_eq!(m.find(1, 2), Some(3));
        assert_eq!(m.find(1, 0), None);
    }

    #[test]
    fn out_of_range_triplet_is_an_error() {
        assert!(CscMatrix::from_triplets(2, 2, &[2], &[0]).is_err());
        assert!(CscMatrix::from_triplets(2, 2, &[0, 1], &[0]).is_err());
    }

    #[test]
    fn upper_triangle_mirrors_and_adds_diagonal() {
        let (m, map, diag) = CscMatrix::upper_from_triplets(3, &[1, 0], &[0, 2], true).unwrap();
        assert!(m.is_upper_triangular());
        assert_eq!(diag.len(), 3);
        assert_eq!(m.find(0, 1), Some(map[0]));
        assert_eq!(m.find(0, 2), Some(map[1]));
        for (j, &d) in diag.iter().enumerate() {
            assert_eq!(m.find(j, j), Some(d));
        }
    }

    #[test]
    fn products_match_dense() {
        // S = [[2, 1, 0], [1, 3, 4], [0, 4, 5]] stored as upper triangle.
        let (mut s, map, _) =
            CscMatrix::upper_from_triplets(3, &[0, 0, 1, 1, 2], &[0, 1, 1, 2, 2], false).unwrap();
        s.scatter(&map, &[2.0, 1.0, 3.0, 4.0, 5.0]);
        let x = [1.0, -2.0, 0.5];
        let mut y = [0.0; 3];
        s.sym_upper_mul_add(&x, &mut y);
        assert_eq!(y, [0.0, -3.0, -5.5]);
        let mut yt = [0.0; 3];
        s.mul_t_add(&x, &mut yt);
        let mut ya = [0.0; 3];
        s.mul_add(&x, &mut ya);
        // Upper triangle U: U x and Uᵀ x computed by hand.
        assert_eq!(ya, [0.0, -4.0, 2.5]);
        assert_eq!(yt, [2.0, -5.0, -5.5]);
    }
}
