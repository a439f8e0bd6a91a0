//! The curvature of the economic terms as it is ([`Convexity::Condensed`]) against clipped per
//! stage ([`Convexity::ClipPerStage`]), on a scalar problem whose stage cost is a saddle
//! (`c x u`) that the dynamics make convex over the horizon, and on one that stays concave; the
//! sparse path, which cannot tell a non-convex QP, goes without it.

use super::super::*;
use crate::problem::Constraints;
use crate::Scalar;

/// x+ = a x + b u_0 (with `inputs` inputs; the others enter no state).
struct Scalar1 {
    a: f64,
    b: f64,
    inputs: usize,
}

impl DiscreteDynamics for Scalar1 {
    fn nx(&self) -> usize {
        1
    }
    fn nu(&self) -> usize {
        self.inputs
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

/// One solve of `cost` over 6 stages of `dynamics` from x = 1.5, the inputs in `[lo, hi]`
/// starting at `u_prev`, on `qp_path` with `hessian`.
fn solve_with<O: Objective>(
    dynamics: Scalar1,
    cost: O,
    (lo, hi): (Vec<f64>, Vec<f64>),
    u_prev: Vec<f64>,
    qp_path: QpPath,
    hessian: HessianOptions,
) -> SolveReport {
    let n = 6;
    let ocp = Ocp::new(dynamics, cost, n, Constraints::boxes(lo, hi)).unwrap();
    let settings = SqpSettings {
        max_iter: 100,
        qp_path,
        hessian,
        ..SqpSettings::default()
    };
    let mut sqp = Sqp::new(ocp, settings).unwrap();
    let input = StageInput::new(vec![1.5], u_prev, vec![Vec::new(); n + 1]);
    sqp.solve(&input).unwrap()
}

/// x+ = x / 10 + u.
const ONE_INPUT: Scalar1 = Scalar1 {
    a: 0.1,
    b: 1.0,
    inputs: 1,
};

fn solve(cost: Saddle, convexity: Convexity, qp_path: QpPath, economic_exact: bool) -> SolveReport {
    let hessian = HessianOptions {
        economic_exact,
        convexity,
        ..HessianOptions::default()
    };
    let bounds = (vec![-2.0], vec![2.0]);
    solve_with(ONE_INPUT, cost, bounds, vec![0.0], qp_path, hessian)
}

/// `a`'s cost equals `b`'s to `tol` relative.
fn assert_same_cost(a: &SolveReport, b: &SolveReport, tol: f64) {
    let rel = (a.plan.cost - b.plan.cost).abs() / b.plan.cost.abs();
    assert!(rel < tol, "{} against {}", a.plan.cost, b.plan.cost);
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
    assert_same_cost(&exact, &clipped, 1e-8);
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

/// `(u_0 - 1)^2 / 10` as a residual; `x^2 + u_0^4 / 2 + x u_1 - u_1^2 / 2 - u_1` as the
/// economic term: concave in `u_1`, which its linear term holds on its upper bound, and a
/// saddle between `x` and `u_1`.
struct OnItsBound;

impl Objective for OnItsBound {
    fn n_residuals(&self) -> usize {
        1
    }
    fn residuals<T: Scalar>(&self, _k: usize, _x: &[T], u: &[T], _p: &[f64], r: &mut [T]) {
        r[0] = (u[0] - 1.0) * 0.1f64.sqrt();
    }
    fn economic<T: Scalar>(&self, _k: usize, x: &[T], u: &[T], _p: &[f64]) -> T {
        x[0] * x[0] + u[0].powi(4) * 0.5 + x[0] * u[1] - u[1] * u[1] * 0.5 - u[1]
    }
}

fn solve_on_bound(bound_curvature: f64) -> SolveReport {
    let dynamics = Scalar1 {
        a: 0.5,
        b: 1.0,
        inputs: 2,
    };
    let hessian = HessianOptions {
        convexity: Convexity::Condensed,
        bound_curvature,
        ..HessianOptions::default()
    };
    let bounds = (vec![-2.0, 0.0], vec![2.0, 1.0]);
    let u_prev = vec![0.3, 1.0];
    solve_with(
        dynamics,
        OnItsBound,
        bounds,
        u_prev,
        QpPath::Condensed,
        hessian,
    )
}

#[test]
fn the_bound_curvature_keeps_the_curvature_of_a_saddle_along_an_input_on_its_bound() {
    // u_1's curvature is -1: the condensed QPs with the curvature as it is are not convex,
    // and the solve goes on without it; with curvature 2 on u_1 (on its bound from the start
    // to the end), added once the first QP was refused, they are, their steps unchanged along
    // the bound. Measured: converged in 5 iterations with it, stalled after 29 without (full
    // steps refused), the same cost to 2e-13.
    let with = solve_on_bound(2.0);
    let without = solve_on_bound(0.0);
    assert_eq!(with.status, SolveStatus::Converged, "{:?}", with.stats);
    assert_eq!(
        with.stats.indefinite_qps, 1,
        "the first QP refused without the bound curvature, the rest convex with it"
    );
    assert!(with.stats.sqp_iterations <= 6, "{:?}", with.stats);
    assert_eq!(without.stats.indefinite_qps, 1);
    assert!(
        without.status != SolveStatus::Converged
            || 4 * with.stats.sqp_iterations <= without.stats.sqp_iterations,
        "without: {:?} after {} iterations",
        without.status,
        without.stats.sqp_iterations
    );
    for r in [&with, &without] {
        assert!(
            r.plan.u.iter().all(|u| (u[1] - 1.0).abs() < 1e-12),
            "{:?}",
            r.plan.u
        );
    }
    assert_same_cost(&with, &without, 1e-10);
}

#[test]
fn the_proximal_curvature_is_raised_until_the_condensed_qp_is_convex() {
    // Concave in x (curvature -6 per stage, no input on a bound at the start): proximal
    // curvature 1e-2, 1e-1 and 1 are refused, 10 is convex; each later iteration tries a
    // tenth of the last one first. Measured: 16 iterations (18 QPs refused) to the cost of
    // the solve without the curvature (3 iterations: its solution is a vertex), to 1e-16.
    let concave = || Saddle {
        wr: 0.1,
        c: 0.0,
        d: -3.0,
        q: 0.0,
    };
    let hessian = HessianOptions {
        convexity: Convexity::Condensed,
        bound_curvature: 1.0,
        proximal_curvature: 1e-2,
        ..HessianOptions::default()
    };
    let bounds = (vec![-2.0], vec![2.0]);
    let prox = solve_with(
        ONE_INPUT,
        concave(),
        bounds,
        vec![0.0],
        QpPath::Condensed,
        hessian,
    );
    let without = solve(concave(), Convexity::Condensed, QpPath::Condensed, false);
    assert_eq!(prox.status, SolveStatus::Converged, "{:?}", prox.stats);
    assert!(
        prox.stats.indefinite_qps > PROXIMAL_ESCALATIONS as usize,
        "the first QP refused as it is and at 1e-2, 1e-1, 1: {:?}",
        prox.stats
    );
    assert_eq!(prox.stats.qp_fallbacks, 0);
    assert_same_cost(&prox, &without, 1e-8);
}
