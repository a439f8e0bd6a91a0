//! The curvature of the economic terms as it is ([`Convexity::Condensed`]) against clipped per
//! stage ([`Convexity::ClipPerStage`]), on a scalar problem whose stage cost is a saddle
//! (`c x u`) that the dynamics make convex over the horizon, and on one that stays concave; the
//! sparse path, which cannot tell a non-convex QP, goes without it.

use super::super::*;
use crate::problem::Constraints;
use crate::Scalar;

/// x+ = a x + b u.
struct Scalar1 {
    a: f64,
    b: f64,
}

impl DiscreteDynamics for Scalar1 {
    fn nx(&self) -> usize {
        1
    }
    fn nu(&self) -> usize {
        1
    }
    fn np(&self) -> usize {
        0
    }
    fn step<T: Scalar>(&self, x: &[T], u: &[T], _p: &[f64], x_next: &mut [T]) {
        x_next[0] = x[0] * self.a + u[0] * self.b;
    }
}

/// `wr (u - 1)^2` as a residual, `c x u + d x^2 + q u^4` as the economic term, `d x_N^2` at the
/// end (a residual, for `d >= 0`).
struct Saddle {
    wr: f64,
    c: f64,
    d: f64,
    q: f64,
}

impl Objective for Saddle {
    fn n_residuals(&self) -> usize {
        1
    }
    fn residuals<T: Scalar>(&self, _k: usize, _x: &[T], u: &[T], _p: &[f64], r: &mut [T]) {
        r[0] = (u[0] - 1.0) * self.wr.sqrt();
    }
    fn economic<T: Scalar>(&self, _k: usize, x: &[T], u: &[T], _p: &[f64]) -> T {
        x[0] * u[0] * self.c + x[0] * x[0] * self.d + u[0].powi(4) * self.q
    }
    fn n_terminal_residuals(&self) -> usize {
        1
    }
    fn terminal_residuals<T: Scalar>(&self, x: &[T], _p: &[f64], r: &mut [T]) {
        r[0] = x[0] * self.d.max(0.0).sqrt();
    }
}

fn solve(cost: Saddle, convexity: Convexity, qp_path: QpPath, economic_exact: bool) -> SolveReport {
    let n = 6;
    let ocp = Ocp::new(
        Scalar1 { a: 0.1, b: 1.0 },
        cost,
        n,
        Constraints::boxes(vec![-2.0], vec![2.0]),
    )
    .unwrap();
    let settings = SqpSettings {
        max_iter: 100,
        qp_path,
        hessian: HessianOptions {
            economic_exact,
            convexity,
            ..HessianOptions::default()
        },
        ..SqpSettings::default()
    };
    let mut sqp = Sqp::new(ocp, settings).unwrap();
    let input = StageInput::new(vec![1.5], vec![0.0], vec![Vec::new(); n + 1]);
    sqp.solve(&input).unwrap()
}

fn saddle() -> Saddle {
    Saddle {
        wr: 0.1,
        c: 0.9,
        d: 1.0,
        q: 0.02,
    }
}

#[test]
fn the_curvature_as_it_is_converges_where_the_clipped_one_crawls() {
    // Each stage's Hessian [[2 d, c], [c, 2 wr + 12 q u^2]] has a negative eigenvalue for
    // |u| < 0.9; over the horizon (x_k follows u_(k-1)) the problem is convex. Measured: 4
    // iterations as it is, 26 clipped, the same cost to 3e-15.
    let exact = solve(saddle(), Convexity::Condensed, QpPath::Condensed, true);
    let clipped = solve(saddle(), Convexity::ClipPerStage, QpPath::Condensed, true);
    for r in [&exact, &clipped] {
        assert_eq!(r.status, SolveStatus::Converged, "{:?}", r.stats);
    }
    assert_eq!(
        exact.stats.indefinite_qps, 0,
        "the condensed QPs are convex"
    );
    assert!(
        exact.stats.sqp_iterations <= 6
            && 3 * exact.stats.sqp_iterations <= clipped.stats.sqp_iterations,
        "as it is {} iterations, clipped {}",
        exact.stats.sqp_iterations,
        clipped.stats.sqp_iterations
    );
    let rel = (exact.plan.cost - clipped.plan.cost).abs() / clipped.plan.cost.abs();
    assert!(
        rel < 1e-8,
        "{} against {}",
        exact.plan.cost,
        clipped.plan.cost
    );
    for (a, b) in exact.plan.u.iter().zip(&clipped.plan.u) {
        assert!((a[0] - b[0]).abs() < 1e-5, "{a:?} against {b:?}");
    }
}

#[test]
fn a_condensed_qp_that_is_not_convex_is_solved_without_the_curvature() {
    // Concave in x: the condensed Hessian with the curvature is not positive definite, and
    // the solve goes on as one without the economic curvature.
    let concave = || Saddle {
        wr: 0.1,
        c: 0.0,
        d: -3.0,
        q: 0.0,
    };
    let exact = solve(concave(), Convexity::Condensed, QpPath::Condensed, true);
    let without = solve(concave(), Convexity::Condensed, QpPath::Condensed, false);
    assert_eq!(exact.stats.indefinite_qps, 1);
    assert_eq!(without.stats.indefinite_qps, 0);
    assert_eq!(
        exact.stats.qp_fallbacks, 0,
        "not sent to the sparse backend"
    );
    assert_eq!(exact.status, without.status);
    assert_eq!(exact.plan, without.plan);
    assert_eq!(exact.stats.sqp_iterations, without.stats.sqp_iterations);
}

#[test]
fn the_sparse_path_goes_without_the_curvature() {
    let a = solve(saddle(), Convexity::Condensed, QpPath::Sparse, true);
    let b = solve(saddle(), Convexity::Condensed, QpPath::Sparse, false);
    let clipped = solve(saddle(), Convexity::ClipPerStage, QpPath::Sparse, true);
    assert_ne!(a.plan, clipped.plan);
    assert_eq!(a.plan, b.plan);
    assert_eq!(a.stats.sqp_iterations, b.stats.sqp_iterations);
    assert_eq!(a.stats.indefinite_qps, 0);
}
