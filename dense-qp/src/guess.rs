//! A working set guessed in advance (the previous SQP iteration's, or a plan shifted by a
//! stage), checked by one KKT solve before any factorization of `H`.
//!
//! The active simple bounds of the guess fix their variables, so the KKT system of the QP on
//! the guess shrinks to the free variables `F` and the guess's rows `R`:
//!
//! ```text
//! [ H_FF   A_RF^T ] [x_F]   [ -f_F - H_FB x_B ]
//! [ A_RF   0      ] [y_R] = [  b_R - A_RB x_B ]
//! ```
//!
//! and the bounds' multipliers follow from stationarity, `z_B = -(H x + f + A^T y)_B`. A
//! model predictive control QP near its solution holds most of its inputs at bounds (the slow
//! EMPC: 94 bounds and 2 rows active of 120 variables), so that system is a small fraction of
//! the `n x n` Cholesky factorization and of bringing the guess into a dual working set one
//! constraint at a time. When every constraint holds and every multiplier has its side's sign,
//! the point is a KKT point of the QP, and for a convex QP (the caller's promise) its optimum.

use nalgebra::{DMatrix, DVector};

use crate::factor::dot;
use crate::settings::Settings;
use crate::solution::{ActiveConstraint, Constraint, Solution};
use crate::vectors::Vectors;

/// Constraint `c`'s value `a_c^T x` is accepted within its bounds up to `primal_tol` plus this
/// many roundings of its terms (`eps |a_c|_1 |x|_inf`, and of the bound itself).
const ROUNDINGS: f64 = 64.0;

/// The optimum of the QP `(h, a, v)` if the working set `set` is optimal for it (to the
/// settings' tolerances); `None` when it is not, or when its KKT system is singular.
///
/// `h` must be positive semidefinite (its lower triangle is read), which is not checked.
pub(crate) fn on_guess(
    h: &DMatrix<f64>,
    a: &DMatrix<f64>,
    v: &Vectors<'_>,
    set: &[ActiveConstraint],
    settings: &Settings,
) -> Option<Solution> {
    let (n, m) = (h.nrows(), a.nrows());
    // The guess: fixed variables and held rows, each with its bound.
    let mut fixed: Vec<Option<f64>> = vec![None; n];
    let mut rows: Vec<(usize, f64)> = Vec::new();
    let mut equality = Vec::with_capacity(set.len());
    for act in set {
        let (_, b, eq) = v.held(act, n, m)?;
        equality.push(eq);
        match act.constraint {
            Constraint::Bound(j) => {
                if fixed[j].replace(b).is_some() {
                    return None;
                }
            }
            Constraint::Row(r) => {
                if rows.iter().any(|&(q, _)| q == r) {
                    return None;
                }
                rows.push((r, b));
            }
        }
    }
    let free: Vec<usize> = (0..n).filter(|&j| fixed[j].is_none()).collect();
    let (nf, nr) = (free.len(), rows.len());
    let hl = |i: usize, j: usize| if i >= j { h[(i, j)] } else { h[(j, i)] };
    let mut x: Vec<f64> = fixed.iter().map(|b| b.unwrap_or(0.0)).collect();

    // The reduced KKT system, its right-hand side less the fixed variables' part.
    let hx_fixed = symmetric_times(h, &x);
    let ax_fixed = times(a, &x);
    let dim = nf + nr;
    let mut kkt = DMatrix::<f64>::zeros(dim, dim);
    let mut rhs = DVector::<f64>::zeros(dim);
    for (p, &i) in free.iter().enumerate() {
        for (q, &j) in free.iter().enumerate() {
            kkt[(p, q)] = hl(i, j);
        }
        rhs[p] = -v.f[i] - hx_fixed[i];
    }
    for (p, &(r, b)) in rows.iter().enumerate() {
        for (q, &j) in free.iter().enumerate() {
            kkt[(nf + p, q)] = a[(r, j)];
            kkt[(q, nf + p)] = a[(r, j)];
        }
        rhs[nf + p] = b - ax_fixed[r];
    }
    let sol = if dim == 0 {
        DVector::zeros(0)
    } else {
        kkt.clone().lu().solve(&rhs)?
    };
    if sol.iter().any(|s| !s.is_finite()) {
        return None;
    }
    // A singular system solved by LU leaves a residual (or huge entries, which the checks
    // below refuse).
    let residual = (&kkt * &sol - &rhs).amax();
    if residual > 1e-9 * (1.0 + rhs.amax()) {
        return None;
    }
    for (p, &j) in free.iter().enumerate() {
        x[j] = sol[p];
    }
    let mut row_multipliers = vec![0.0; m];
    for (p, &(r, _)) in rows.iter().enumerate() {
        row_multipliers[r] = sol[nf + p];
    }
    // The bounds' multipliers: z = -(H x + f + A^T y) on the fixed variables.
    let hx = symmetric_times(h, &x);
    let mut bound_multipliers = vec![0.0; n];
    for j in (0..n).filter(|&j| fixed[j].is_some()) {
        let col = a.column(j);
        let ay: f64 = rows.iter().map(|&(r, _)| col[r] * row_multipliers[r]).sum();
        bound_multipliers[j] = -(hx[j] + v.f[j] + ay);
    }
    // Multipliers of the right sign: `>= 0` on an upper side, `<= 0` on a lower one.
    let y_max = row_multipliers
        .iter()
        .chain(&bound_multipliers)
        .fold(0.0f64, |acc, y| acc.max(y.abs()));
    let y_tol = settings.dual_tol * (1.0 + y_max);
    for (act, &eq) in set.iter().zip(&equality) {
        let y = match act.constraint {
            Constraint::Bound(j) => bound_multipliers[j],
            Constraint::Row(r) => row_multipliers[r],
        };
        if !eq && act.side.sign() * y < -y_tol {
            return None;
        }
    }
    // Every constraint within its bounds.
    let x_max = x.iter().fold(0.0f64, |acc, v| acc.max(v.abs()));
    for (j, &xj) in x.iter().enumerate() {
        if fixed[j].is_none() && !within(xj, v.lower[j], v.upper[j], x_max, settings) {
            return None;
        }
    }
    let mut in_guess = vec![false; m];
    for &(r, _) in &rows {
        in_guess[r] = true;
    }
    let values = times(a, &x);
    let mut norm1 = vec![0.0; m];
    for col in a.column_iter() {
        for (s, c) in norm1.iter_mut().zip(col.iter()) {
            *s += c.abs();
        }
    }
    for r in (0..m).filter(|&r| !in_guess[r]) {
        let (lo, up) = (v.row_lower[r], v.row_upper[r]);
        if !within(values[r], lo, up, norm1[r] * x_max, settings) {
            return None;
        }
    }
    let objective = 0.5 * dot(&x, &hx) + dot(&x, v.f);
    Some(Solution::optimal(
        x,
        row_multipliers,
        bound_multipliers,
        set,
        objective,
        0,
    ))
}

/// `lo <= value <= up` up to the primal tolerance and the rounding of a sum whose terms reach
/// `scale`.
fn within(value: f64, lo: f64, up: f64, scale: f64, settings: &Settings) -> bool {
    let floor = |b: f64| settings.primal_tol + ROUNDINGS * f64::EPSILON * (scale + b.abs());
    value - up <= floor(up) && lo - value <= floor(lo)
}

/// `H x` from the lower triangle of the symmetric `H`, by columns.
fn symmetric_times(h: &DMatrix<f64>, x: &[f64]) -> Vec<f64> {
    let n = h.nrows();
    let mut y = vec![0.0; n];
    for (j, col) in h.column_iter().enumerate() {
        let col = &col.as_slice()[j..];
        y[j] += col[0] * x[j];
        let (mut acc, xj) = (0.0, x[j]);
        for ((yi, xi), c) in y[j + 1..].iter_mut().zip(&x[j + 1..]).zip(&col[1..]) {
            *yi += c * xj;
            acc += c * xi;
        }
        y[j] += acc;
    }
    y
}

/// `A x`, by columns.
fn times(a: &DMatrix<f64>, x: &[f64]) -> Vec<f64> {
    let mut y = vec![0.0; a.nrows()];
    for (col, &xj) in a.column_iter().zip(x) {
        if xj != 0.0 {
            for (yi, c) in y.iter_mut().zip(col.iter()) {
                *yi += c * xj;
            }
        }
    }
    y
}
