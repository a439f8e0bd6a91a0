//! The factorization of one `(H, A)`: the Cholesky factor `H = L L^T`, from which a
//! constraint's normal in the transformed variables `u = L^T x + L^{-1} f`, `n_c = L^{-1} a_c`,
//! is found when the constraint is first needed ([`crate::normals::Normals`]).

use nalgebra::{Cholesky, DMatrix, DVector};

use crate::error::QpError;

/// Everything of a problem that depends on `H` and `A` only, computed once and reused by every
/// solve with the same matrices.
#[derive(Debug, Clone)]
pub(crate) struct Factorization {
    /// Variables.
    pub n: usize,
    /// Rows of `A`.
    pub m: usize,
    /// `H` as given (without the proximal weights).
    h: DMatrix<f64>,
    /// Proximal weight of every variable (`L L^T = H + diag(prox)`), if any is non-zero.
    pub prox: Option<Vec<f64>>,
    l: DMatrix<f64>,
    /// The last row of each column of `L` that holds a non-zero below the diagonal.
    last: Vec<usize>,
    /// `|a_c|_1` for every constraint (one for a bound): with `|x|_inf` it bounds the terms
    /// of the sum `a_c^T x`, and so the rounding of a constraint's value.
    pub norm1: Vec<f64>,
    /// The non-zeros of `A` by rows (`row_start[r]..row_start[r + 1]` index `cols`, `vals`):
    /// constraint values `a_r^T x` cost one pass over them.
    row_start: Vec<usize>,
    cols: Vec<usize>,
    vals: Vec<f64>,
}

fn check_finite(what: &'static str, m: &DMatrix<f64>) -> Result<(), QpError> {
    match m.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        Some((index, &value)) => Err(QpError::NotFinite { what, index, value }),
        None => Ok(()),
    }
}

/// The variables `n` of a QP whose `H` is `n x n` and whose `A` has `n` columns.
pub(crate) fn check_shapes(h: &DMatrix<f64>, a: &DMatrix<f64>) -> Result<usize, QpError> {
    let n = h.nrows();
    if h.ncols() != n {
        return Err(QpError::Shape {
            what: "H",
            rows: h.nrows(),
            cols: h.ncols(),
            expected_rows: n,
            expected_cols: n,
        });
    }
    if a.ncols() != n {
        return Err(QpError::Shape {
            what: "A",
            rows: a.nrows(),
            cols: a.ncols(),
            expected_rows: a.nrows(),
            expected_cols: n,
        });
    }
    Ok(n)
}

impl Factorization {
    /// Factors `H + diag(prox)` (the lower triangle of `H` is read) and transforms the rows of
    /// `A`.
    pub fn new(h: &DMatrix<f64>, a: &DMatrix<f64>, prox: &[f64]) -> Result<Self, QpError> {
        let n = check_shapes(h, a)?;
        check_finite("H", h)?;
        check_finite("A", a)?;
        if prox.len() != n {
            return Err(QpError::Length {
                what: "prox",
                got: prox.len(),
                expected: n,
            });
        }
        if let Some((index, &value)) = prox
            .iter()
            .enumerate()
            .find(|(_, p)| !(p.is_finite() && **p >= 0.0))
        {
            return Err(QpError::NotFinite {
                what: "prox",
                index,
                value,
            });
        }
        let m = a.nrows();
        let mut regularized = h.clone();
        for (j, p) in prox.iter().enumerate() {
            regularized[(j, j)] += p;
        }
        let chol = Cholesky::new(regularized).ok_or(QpError::NotPositiveDefinite)?;
        let l = chol.unpack();
        if l.diagonal().iter().any(|d| !(d.is_finite() && *d > 0.0)) {
            return Err(QpError::NotPositiveDefinite);
        }
        let last = last_nonzeros(&l);
        let mut row_start = vec![0];
        let (mut cols, mut vals) = (Vec::new(), Vec::new());
        let mut norm1 = vec![1.0; n + m];
        for r in 0..m {
            for (j, &v) in a.row(r).iter().enumerate() {
                if v != 0.0 {
                    cols.push(j);
                    vals.push(v);
                }
            }
            row_start.push(cols.len());
            norm1[n + r] = vals[row_start[r]..].iter().map(|v| v.abs()).sum();
        }
        Ok(Self {
            row_start,
            cols,
            vals,
            n,
            m,
            h: h.clone(),
            prox: prox.iter().any(|&p| p > 0.0).then(|| prox.to_vec()),
            l,
            last,
            norm1,
        })
    }
    /// The same `H` and `A` with every proximal weight `factor` times stronger: a
    /// better-conditioned transformed problem for a solve that stalled (with weights far below
    /// a variable's linear cost, the unconstrained minimizer and every constraint's shift in the
    /// transformed variables are that many times the solution's scale, and the working-set
    /// tests lose as many digits).
    pub fn with_stronger_prox(&self, factor: f64) -> Result<Self, QpError> {
        let prox: Vec<f64> = match &self.prox {
            Some(p) => p.iter().map(|w| w * factor).collect(),
            None => vec![0.0; self.n],
        };
        let mut a = DMatrix::zeros(self.m, self.n);
        for r in 0..self.m {
            for (j, v) in self.row(r) {
                a[(r, j)] = v;
            }
        }
        Self::new(&self.h, &a, &prox)
    }

    /// `H` as given (without the proximal weights; its lower triangle is the one read).
    pub fn hessian(&self) -> &DMatrix<f64> {
        &self.h
    }

    /// The normal `n_c = L^{-1} a_c` of constraint `c` (bounds `0..n`, then rows) into `out`
    /// (`n` entries; for a bound on `x_j`, zero above entry `j`).
    pub fn normal_into(&self, c: usize, out: &mut [f64]) {
        out.fill(0.0);
        if c < self.n {
            out[c] = 1.0;
        } else {
            for (j, v) in self.row(c - self.n) {
                out[j] = v;
            }
        }
        forward_substitute(&self.l, &self.last, out);
    }

    /// The non-zeros `(column, value)` of row `r` of `A`.
    pub fn row(&self, r: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let span = self.row_start[r]..self.row_start[r + 1];
        self.cols[span.clone()]
            .iter()
            .copied()
            .zip(self.vals[span].iter().copied())
    }

    /// First entry of constraint `c`'s normal that can be non-zero.
    pub fn start(&self, c: usize) -> usize {
        if c < self.n {
            c
        } else {
            0
        }
    }

    /// `a_c^T x` of every constraint `c` (bounds, then rows) into `out`.
    pub fn values(&self, x: &[f64], out: &mut [f64]) {
        out[..self.n].copy_from_slice(x);
        for (r, o) in out[self.n..].iter_mut().enumerate() {
            let span = self.row_start[r]..self.row_start[r + 1];
            *o = self.cols[span.clone()]
                .iter()
                .zip(&self.vals[span])
                .map(|(&j, v)| v * x[j])
                .sum();
        }
    }

    /// `L^{-T} u` into `out` (`a_c^T L^{-T} u = n_c^T u`).
    pub fn back(&self, u: &[f64], out: &mut DVector<f64>) {
        out.as_mut_slice().copy_from_slice(u);
        self.l.tr_solve_lower_triangular_mut(out);
    }

    /// `L^{-1} f`.
    pub fn forward(&self, f: &[f64]) -> DVector<f64> {
        let mut w = DVector::from_column_slice(f);
        // L has a positive diagonal (checked in `new`), so the solve succeeds.
        self.l.solve_lower_triangular_mut(&mut w);
        w
    }

    /// The primal point `x = L^{-T} (u - w)` of a transformed point `u` (`w = L^{-1} f`).
    pub fn primal(&self, u: &[f64], w: &DVector<f64>) -> Vec<f64> {
        let mut x = DVector::from_column_slice(u) - w;
        self.l.tr_solve_lower_triangular_mut(&mut x);
        x.as_slice().to_vec()
    }

    /// `1/2 x^T H x + f^T x`.
    pub fn objective(&self, x: &[f64], f: &[f64]) -> f64 {
        let x = DVector::from_column_slice(x);
        0.5 * x.dot(&(&self.h * &x)) + dot(x.as_slice(), f)
    }
}

/// The last row of each column of `L` that holds a non-zero below the diagonal (the diagonal's
/// own row when none does).
fn last_nonzeros(l: &DMatrix<f64>) -> Vec<usize> {
    let n = l.nrows();
    let ls = l.as_slice();
    (0..n)
        .map(|i| {
            let col = &ls[i * n..(i + 1) * n];
            (i + 1..n).rev().find(|&r| col[r] != 0.0).unwrap_or(i)
        })
        .collect()
}

/// `x <- L^{-1} x` for a lower-triangular `L` with a positive diagonal, with the same operations
/// as nalgebra's `solve_lower_triangular_mut` but none on zeros: an entry of `x` that is zero
/// when its turn comes (an identity column above its one, the inputs that a constraint does not
/// reach) and the zeros of `L` below `last` of each of its columns (a condensed MPC's `L` is
/// block diagonal: the slacks' columns hold their diagonal only) are skipped. The result is the
/// same up to the sign of zeros.
fn forward_substitute(l: &DMatrix<f64>, last: &[usize], x: &mut [f64]) {
    let n = l.nrows();
    let ls = l.as_slice();
    for i in 0..n {
        if x[i] == 0.0 {
            continue;
        }
        let col = &ls[i * n..(i + 1) * n];
        let coeff = x[i] / col[i];
        x[i] = coeff;
        for r in i + 1..=last[i] {
            x[r] += -coeff * col[r];
        }
    }
}

/// `a^T b` with four accumulators (lets the compiler vectorize; the order of the sum is fixed,
/// so results are deterministic).
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0; 4];
    let chunks = n / 4;
    for i in 0..chunks {
        for (k, s) in acc.iter_mut().enumerate() {
            *s += a[4 * i + k] * b[4 * i + k];
        }
    }
    let mut tail = 0.0;
    for i in 4 * chunks..n {
        tail += a[i] * b[i];
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normals_and_transformed_point_reproduce_the_original_problem() {
        let h = DMatrix::from_row_slice(3, 3, &[4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0]);
        let a = DMatrix::from_row_slice(2, 3, &[1.0, -2.0, 0.5, 0.3, 0.0, 1.0]);
        let fz = Factorization::new(&h, &a, &[0.0; 3]).unwrap();
        let f = [0.3, -1.0, 2.0];
        let x = [0.7, -0.2, 1.1];
        // u = L^T x + L^{-1} f maps back to x.
        let w = fz.forward(&f);
        let u = fz.l.transpose() * DVector::from_column_slice(&x) + &w;
        let back = fz.primal(u.as_slice(), &w);
        for (p, q) in back.iter().zip(&x) {
            assert!((p - q).abs() < 1e-12);
        }
        // a_c^T x = n_c^T (u - w) for bounds and rows.
        for c in 0..5 {
            let ax = if c < 3 {
                x[c]
            } else {
                (0..3).map(|j| a[(c - 3, j)] * x[j]).sum()
            };
            let mut n_c = [0.0; 3];
            fz.normal_into(c, &mut n_c);
            let nu = dot(&n_c, u.as_slice()) - dot(&n_c, w.as_slice());
            assert!((ax - nu).abs() < 1e-12, "constraint {c}: {ax} vs {nu}");
        }
        // The objective through u: 1/2 |u|^2 - 1/2 |w|^2.
        let via_u = 0.5 * u.norm_squared() - 0.5 * w.norm_squared();
        assert!((fz.objective(&x, &f) - via_u).abs() < 1e-12);
    }

    #[test]
    fn rejects_indefinite_and_malformed_matrices() {
        let h = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        let a = DMatrix::<f64>::zeros(0, 2);
        assert_eq!(
            Factorization::new(&h, &a, &[0.0; 2]).unwrap_err(),
            QpError::NotPositiveDefinite
        );
        let h = DMatrix::<f64>::identity(2, 2);
        let a = DMatrix::<f64>::zeros(1, 3);
        assert!(matches!(
            Factorization::new(&h, &a, &[0.0; 2]),
            Err(QpError::Shape { what: "A", .. })
        ));
        let mut h = DMatrix::<f64>::identity(2, 2);
        h[(1, 0)] = f64::NAN;
        assert!(matches!(
            Factorization::new(&h, &DMatrix::zeros(0, 2), &[0.0; 2]),
            Err(QpError::NotFinite {
                what: "H",
                index: 1,
                ..
            })
        ));
    }

    #[test]
    fn forward_substitution_equals_nalgebras_on_a_block_diagonal_factor() {
        // H = [[dense 3x3, 0], [0, diag]] with B holding identity columns and sparse rows.
        let mut h = DMatrix::<f64>::zeros(5, 5);
        let dense = [4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0];
        for (k, v) in dense.iter().enumerate() {
            h[(k / 3, k % 3)] = *v;
        }
        h[(3, 3)] = 0.01;
        h[(4, 4)] = 0.02;
        let l = Cholesky::new(h.clone()).unwrap().unpack();
        let rows = [
            [1.0, -2.0, 0.0, 1.0, 0.0],
            [0.0, 0.3, 0.0, 0.0, -1.0],
            [0.0; 5],
        ];
        let a = DMatrix::from_fn(3, 5, |r, j| rows[r][j]);
        let fz = Factorization::new(&h, &a, &[0.0; 5]).unwrap();
        let mut b = DMatrix::<f64>::zeros(5, 8);
        b.columns_mut(0, 5).fill_with_identity();
        b.columns_mut(5, 3).copy_from(&a.transpose());
        assert!(l.solve_lower_triangular_mut(&mut b));
        let mut ours = [0.0; 5];
        for c in 0..8 {
            fz.normal_into(c, &mut ours);
            for (p, q) in ours.iter().zip(b.column(c).iter()) {
                assert_eq!(p, q, "constraint {c}");
            }
        }
    }

    #[test]
    fn dot_matches_the_plain_sum() {
        let a: Vec<f64> = (0..11).map(|i| i as f64 * 0.5 - 2.0).collect();
        let b: Vec<f64> = (0..11).map(|i| 1.0 / (i as f64 + 1.0)).collect();
        let plain: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
        assert!((dot(&a, &b) - plain).abs() < 1e-14);
    }
}
