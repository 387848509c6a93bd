//! The projection onto the null space of sparse rows, by the normal equations.
//!
//! For rows B (m × n, sparse), P v = v − Bᵀ (B Bᵀ)⁺ B v is the orthogonal projection onto
//! {v : B v = 0}. B's rows are scaled to unit length (P does not change; B Bᵀ gets a unit
//! diagonal), and B Bᵀ is factored once as L D Lᵀ by clarabel's QDLDL (AMD ordering; rows
//! denser than 10√m are ordered last, so a global row such as a torus' pressure or a fixed
//! total force costs one dense row of L). A pivot below [`DROP_PIVOT`] means the row depends
//! on the rows before it (a torus' force balances sum to zero): it is replaced by 10³⁰, which
//! removes the row (its multiplier becomes 0 and it feeds nothing into later pivots); the
//! rank is m minus the rows removed. A projection costs O(nnz B + nnz L); the factor
//! O(Σ_j (nnz of column j of L)²). In the normal equations the rank test sees the square of
//! the rows' angles, so rows independent to about 10⁻⁵·⁵ are the finest it separates; the
//! walk compares its rank with the QR's where both are computed.
//! Reference: T. A. Davis, "Algorithm 849: a concise sparse Cholesky factorization package",
//! ACM TOMS 31, 587 (2005) (the up-looking LDLᵀ that QDLDL implements).

use clarabel::algebra::CscMatrix;
use clarabel::qdldl::{QDLDLFactorisation, QDLDLSettingsBuilder};

/// Pivot (of the unit-diagonal B Bᵀ) below which a row is taken as dependent on the rows
/// before it.
pub const DROP_PIVOT: f64 = 1e-11;

/// The factored normal equations of sparse rows.
#[derive(Clone, Debug)]
pub struct NormalFactor {
    n: usize,
    /// B (rows scaled to unit length): by rows and by columns; the scale of each row.
    row_ptr: Vec<usize>,
    row_col: Vec<usize>,
    row_val: Vec<f64>,
    col_ptr: Vec<usize>,
    col_row: Vec<usize>,
    col_val: Vec<f64>,
    pub row_scale: Vec<f64>,
    /// L (unit lower, by columns), D⁻¹, the permutation.
    l_ptr: Vec<usize>,
    l_row: Vec<usize>,
    l_val: Vec<f64>,
    dinv: Vec<f64>,
    perm: Vec<usize>,
    /// Rows removed as dependent; the smallest pivot kept; nonzeros of L.
    pub dropped: usize,
    pub min_pivot: f64,
    pub factor_nnz: usize,
}

/// Scratch vectors of one user (a chain).
#[derive(Clone, Debug, Default)]
pub struct Work {
    pub rhs: Vec<f64>,
    pub tmp: Vec<f64>,
    pub p: Vec<f64>,
}

impl NormalFactor {
    /// The factor of the rows given as (row, column, value) triplets (duplicates summed).
    pub fn new(m: usize, n: usize, mut trip: Vec<(usize, usize, f64)>) -> Result<Self, String> {
        trip.sort_by_key(|a| (a.0, a.1));
        let mut merged: Vec<(usize, usize, f64)> = Vec::with_capacity(trip.len());
        for e in trip {
            match merged.last_mut() {
                Some(l) if l.0 == e.0 && l.1 == e.1 => l.2 += e.2,
                _ => merged.push(e),
            }
        }
        merged.retain(|e| e.2 != 0.0);
        let mut norm = vec![0.0f64; m];
        for &(r, _, v) in &merged {
            norm[r] += v * v;
        }
        let row_scale: Vec<f64> = norm
            .iter()
            .map(|v| if *v > 0.0 { 1.0 / v.sqrt() } else { 0.0 })
            .collect();
        let mut row_ptr = vec![0usize; m + 1];
        for &(r, _, _) in &merged {
            row_ptr[r + 1] += 1;
        }
        for r in 0..m {
            row_ptr[r + 1] += row_ptr[r];
        }
        let row_col: Vec<usize> = merged.iter().map(|e| e.1).collect();
        let row_val: Vec<f64> = merged.iter().map(|e| e.2 * row_scale[e.0]).collect();
        let mut col_ptr = vec![0usize; n + 1];
        for &j in &row_col {
            col_ptr[j + 1] += 1;
        }
        for j in 0..n {
            col_ptr[j + 1] += col_ptr[j];
        }
        let mut fill = col_ptr.clone();
        let mut col_row = vec![0usize; row_col.len()];
        let mut col_val = vec![0.0f64; row_col.len()];
        for r in 0..m {
            for e in row_ptr[r]..row_ptr[r + 1] {
                let j = row_col[e];
                col_row[fill[j]] = r;
                col_val[fill[j]] = row_val[e];
                fill[j] += 1;
            }
        }
        // B Bᵀ, upper triangle, by columns (the rows of a column of B are increasing).
        let mut pairs: Vec<(usize, usize, f64)> = Vec::new();
        for j in 0..n {
            let (lo, hi) = (col_ptr[j], col_ptr[j + 1]);
            for a in lo..hi {
                for b in a..hi {
                    pairs.push((col_row[b], col_row[a], col_val[a] * col_val[b]));
                }
            }
        }
        for (r, sc) in row_scale.iter().enumerate() {
            if *sc == 0.0 {
                // An empty row: a zero pivot, removed like a dependent row.
                pairs.push((r, r, 0.0));
            }
        }
        pairs.sort_by_key(|a| (a.0, a.1));
        let mut cp = vec![0usize; m + 1];
        let mut rv: Vec<usize> = Vec::with_capacity(pairs.len());
        let mut nz: Vec<f64> = Vec::with_capacity(pairs.len());
        let mut last: Option<(usize, usize)> = None;
        for (c, r, v) in pairs {
            if last == Some((c, r)) {
                *nz.last_mut().expect("an entry") += v;
            } else {
                cp[c + 1] += 1;
                rv.push(r);
                nz.push(v);
                last = Some((c, r));
            }
        }
        for c in 0..m {
            cp[c + 1] += cp[c];
        }
        let mm = CscMatrix::new(m, m, cp, rv, nz);
        let settings = QDLDLSettingsBuilder::default()
            .regularize_enable(true)
            .regularize_eps(DROP_PIVOT)
            .regularize_delta(1e30)
            .build()
            .map_err(|e| e.to_string())?;
        let f = QDLDLFactorisation::new(&mm, Some(settings)).map_err(|e| e.to_string())?;
        let min_pivot =
            f.D.iter()
                .filter(|d| **d < 1e29)
                .fold(f64::INFINITY, |a, b| a.min(*b));
        Ok(NormalFactor {
            n,
            row_ptr,
            row_col,
            row_val,
            col_ptr,
            col_row,
            col_val,
            row_scale,
            factor_nnz: f.L.nzval.len(),
            dropped: f.regularize_count(),
            min_pivot,
            l_ptr: f.L.colptr.clone(),
            l_row: f.L.rowval.clone(),
            l_val: f.L.nzval.clone(),
            dinv: f.Dinv.clone(),
            perm: f.perm.clone(),
        })
    }

    /// Rows of B.
    pub fn rows(&self) -> usize {
        self.dinv.len()
    }

    /// Rows counted as independent.
    pub fn rank(&self) -> usize {
        self.dinv.len() - self.dropped
    }

    pub fn work(&self) -> Work {
        let m = self.dinv.len();
        Work {
            rhs: vec![0.0; m],
            tmp: vec![0.0; m],
            p: vec![0.0; self.n],
        }
    }

    /// rhs ← (B Bᵀ)⁺ rhs (removed rows give 0).
    pub fn solve(&self, rhs: &mut [f64], tmp: &mut [f64]) {
        let m = self.dinv.len();
        for i in 0..m {
            tmp[i] = rhs[self.perm[i]];
        }
        for j in 0..m {
            let xj = tmp[j];
            if xj != 0.0 {
                for e in self.l_ptr[j]..self.l_ptr[j + 1] {
                    tmp[self.l_row[e]] -= self.l_val[e] * xj;
                }
            }
        }
        for (x, d) in tmp.iter_mut().zip(&self.dinv) {
            *x *= d;
        }
        for j in (0..m).rev() {
            let mut s = tmp[j];
            for e in self.l_ptr[j]..self.l_ptr[j + 1] {
                s -= self.l_val[e] * tmp[self.l_row[e]];
            }
            tmp[j] = s;
        }
        for i in 0..m {
            rhs[self.perm[i]] = tmp[i];
        }
    }

    /// B v (scaled rows).
    pub fn apply(&self, v: &[f64], out: &mut [f64]) {
        for (r, o) in out.iter_mut().enumerate() {
            *o = (self.row_ptr[r]..self.row_ptr[r + 1])
                .map(|e| self.row_val[e] * v[self.row_col[e]])
                .sum();
        }
    }

    /// v ← v − Bᵀ y.
    pub fn sub_transpose(&self, y: &[f64], v: &mut [f64]) {
        for (r, &yr) in y.iter().enumerate() {
            if yr != 0.0 {
                for e in self.row_ptr[r]..self.row_ptr[r + 1] {
                    v[self.row_col[e]] -= self.row_val[e] * yr;
                }
            }
        }
    }

    /// v ← P v.
    pub fn project(&self, v: &mut [f64], w: &mut Work) {
        self.apply(v, &mut w.rhs);
        self.solve(&mut w.rhs, &mut w.tmp);
        self.sub_transpose(&w.rhs, v);
    }

    /// w.p ← P a for a sparse a, given as (column, value) pairs.
    pub fn project_sparse(&self, a: impl Iterator<Item = (usize, f64)>, w: &mut Work) {
        w.p.fill(0.0);
        w.rhs.fill(0.0);
        for (j, v) in a {
            w.p[j] += v;
            for e in self.col_ptr[j]..self.col_ptr[j + 1] {
                w.rhs[self.col_row[e]] += self.col_val[e] * v;
            }
        }
        self.solve(&mut w.rhs, &mut w.tmp);
        let y = std::mem::take(&mut w.rhs);
        let mut p = std::mem::take(&mut w.p);
        self.sub_transpose(&y, &mut p);
        w.rhs = y;
        w.p = p;
    }
}
