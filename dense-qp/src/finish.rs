//! The end of the proximal iterations: the QP itself solved on their working set.
//!
//! With proximal weights on variables without curvature (exact-penalty slacks), the proximal
//! iterations converge linearly, at a rate close to one when other directions of `H` are nearly
//! flat too (an input with curvature from a regularization only). Once their working set has
//! settled, the QP's own optimum on that working set is the solution of one KKT system
//!
//! ```text
//! [ H    A_W^T ] [x]   [-f ]
//! [ A_W  0     ] [y] = [b_W]
//! ```
//!
//! (`H` without the proximal weights), and it is the QP's optimum when every constraint holds
//! and every inequality multiplier has its side's sign: that is checked before it is accepted.

use nalgebra::{DMatrix, DVector};

use crate::factor::Factorization;
use crate::solution::{ActiveConstraint, Constraint, Solution};
use crate::vectors::Vectors;

/// The QP's optimum on the working set `set` if it is one (to `tol`, see
/// [`crate::Settings::finish_tol`]); `iterations` is carried into the solution.
pub(crate) fn on_working_set(
    fz: &Factorization,
    v: &Vectors<'_>,
    set: &[ActiveConstraint],
    tol: f64,
    iterations: usize,
) -> Option<Solution> {
    let (n, m, k) = (fz.n, fz.m, set.len());
    let mut kkt = DMatrix::<f64>::zeros(n + k, n + k);
    let h = fz.hessian();
    for j in 0..n {
        for i in j..n {
            kkt[(i, j)] = h[(i, j)];
            kkt[(j, i)] = h[(i, j)];
        }
    }
    let mut rhs = DVector::<f64>::zeros(n + k);
    for (r, f) in rhs.iter_mut().zip(v.f) {
        *r = -f;
    }
    let mut equality = Vec::with_capacity(k);
    for (p, a) in set.iter().enumerate() {
        let (c, b, eq) = v.held(a, n, m)?;
        equality.push(eq);
        rhs[n + p] = b;
        if c < n {
            kkt[(n + p, c)] = 1.0;
            kkt[(c, n + p)] = 1.0;
        } else {
            for (j, val) in fz.row(c - n) {
                kkt[(n + p, j)] = val;
                kkt[(j, n + p)] = val;
            }
        }
    }
    let sol = kkt.lu().solve(&rhs)?;
    if sol.iter().any(|s| !s.is_finite()) {
        return None;
    }
    let x: Vec<f64> = sol.rows(0, n).iter().copied().collect();
    let y = sol.rows(n, k);
    // Multipliers of the right sign: `y >= 0` on an upper side, `<= 0` on a lower one.
    let y_tol = tol * (1.0 + y.amax());
    for ((a, &yi), &eq) in set.iter().zip(y.iter()).zip(&equality) {
        if !eq && a.side.sign() * yi < -y_tol {
            return None;
        }
    }
    // Every constraint within its bounds.
    let mut values = vec![0.0; n + m];
    fz.values(&x, &mut values);
    for (c, &val) in values.iter().enumerate() {
        let (lo, up) = v.bounds_of(c);
        let scale = 1.0 + val.abs();
        if val - up > tol * scale || lo - val > tol * scale {
            return None;
        }
    }
    let mut bound_multipliers = vec![0.0; n];
    let mut row_multipliers = vec![0.0; m];
    for ((a, &yi), &eq) in set.iter().zip(y.iter()).zip(&equality) {
        let yi = if eq {
            yi
        } else {
            a.side.sign() * (a.side.sign() * yi).max(0.0)
        };
        match a.constraint {
            Constraint::Bound(j) => bound_multipliers[j] = yi,
            Constraint::Row(r) => row_multipliers[r] = yi,
        }
    }
    let objective = fz.objective(&x, v.f);
    Some(Solution::optimal(
        x,
        row_multipliers,
        bound_multipliers,
        set,
        objective,
        iterations,
    ))
}

#[cfg(test)]
mod tests {
    use crate::{Settings, Solver, Status, Vectors, WarmStart};
    use nalgebra::DMatrix;

    /// `min 1/2 x^2 - 3 x + s` s.t. `x - s <= 1`, `s >= 0` (`s` without curvature): optimum
    /// `x = 2, s = 1`, row multiplier 1. The first proximal iteration (weight 1 on `s`, centre 0)
    /// stops at `x = 1.5, s = 0.5`, on the optimum's working set.
    fn solve(max_proximal: usize) -> crate::Solution {
        let mut solver = Solver::new(Settings {
            max_proximal,
            ..Settings::default()
        })
        .unwrap();
        let h = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 0.0]);
        let a = DMatrix::from_row_slice(1, 2, &[1.0, -1.0]);
        solver.set_matrices_proximal(&h, &a, &[0.0, 1.0]).unwrap();
        let inf = f64::INFINITY;
        let v = Vectors {
            f: &[-3.0, 1.0],
            row_lower: &[-inf],
            row_upper: &[1.0],
            lower: &[-inf, 0.0],
            upper: &[inf, inf],
        };
        solver.solve(&v, WarmStart::Cold).unwrap()
    }

    #[test]
    fn the_kkt_system_on_the_settled_working_set_ends_the_proximal_iterations_exactly() {
        // A limit of one proximal iteration: the finishing step at the limit gives the optimum.
        // Default limit: the working set settles at the second iteration and is finished there.
        for limit in [1, 200] {
            let s = solve(limit);
            assert_eq!(s.status, Status::Optimal, "limit {limit}");
            assert!(
                (s.x[0] - 2.0).abs() < 1e-13 && (s.x[1] - 1.0).abs() < 1e-13,
                "{s:?}"
            );
            assert!((s.row_multipliers[0] - 1.0).abs() < 1e-13, "{s:?}");
            assert_eq!(s.bound_multipliers, [0.0, 0.0]);
            assert!((s.objective - (2.0 - 6.0 + 1.0)).abs() < 1e-13);
        }
    }
}
