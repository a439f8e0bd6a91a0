//! The solver against clarabel on random feasible, infeasible and degenerate QPs, and warm
//! starts against cold ones.

mod common;

use common::{
    assert_agrees, assert_kkt, assert_objective, clarabel, random_feasible, rel_diff, Problem, INF,
};
use dense_qp::{ActiveConstraint, Constraint, QpError, Side, Solver, Status, Vectors, WarmStart};
use nalgebra::DMatrix;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[test]
fn random_feasible_qps_agree_with_clarabel() {
    let mut rng = ChaCha8Rng::seed_from_u64(18);
    let mut active = 0;
    for case in 0..300 {
        let n = rng.random_range(1..25);
        let m = rng.random_range(0..50);
        let p = random_feasible(&mut rng, n, m, case % 3 == 0);
        let s = p.solve(WarmStart::Cold);
        let o = clarabel(&p);
        // Many equalities in few variables are redundant, and their multipliers not unique.
        let equalities = (0..m).filter(|&r| p.row_lower[r] == p.row_upper[r]).count()
            + (0..n).filter(|&j| p.lower[j] == p.upper[j]).count();
        let unique = 2 * equalities <= n;
        assert_agrees(
            &p,
            &s,
            &o,
            1e-6,
            unique,
            &format!("case {case} (n {n}, m {m})"),
        );
        active += s.active_set.len();
    }
    // The cases exercise the active-set machinery, not just unconstrained minima.
    assert!(
        active > 300 * 3,
        "only {active} active constraints over all cases"
    );
}

/// Feasible problems made infeasible in the ways a QP can be: parallel rows with disjoint
/// bounds, a row beyond what the box allows, inconsistent equalities, crossed bounds.
#[test]
fn infeasible_qps_are_detected_like_clarabel() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for case in 0..120 {
        let n = rng.random_range(2..15);
        let m = rng.random_range(1..20);
        let mut p = random_feasible(&mut rng, n, m, false);
        match case % 4 {
            0 => {
                // Row r twice, the copy scaled, with disjoint bounds.
                let r = rng.random_range(0..m);
                let row: Vec<f64> = p.a.row(r).iter().map(|v| 2.0 * v).collect();
                p.a = p.a.insert_row(m, 0.0);
                p.a.row_mut(m).copy_from_slice(&row);
                p.row_lower[r] = -INF;
                p.row_upper[r] = 0.5;
                p.row_lower.push(2.0 * 0.5 + 0.1);
                p.row_upper.push(INF);
            }
            1 => {
                // x in [-1, 1]^n and sum |a_j| x_j >= sum |a_j| + 0.5.
                for j in 0..n {
                    p.lower[j] = -1.0;
                    p.upper[j] = 1.0;
                }
                let row: Vec<f64> = (0..n).map(|_| rng.random_range(0.1..1.0)).collect();
                let total: f64 = row.iter().sum();
                p.a = p.a.insert_row(m, 0.0);
                for (j, v) in row.iter().enumerate() {
                    p.a[(m, j)] = if j % 2 == 0 { *v } else { -*v };
                }
                p.row_lower.push(total + 0.5);
                p.row_upper.push(INF);
            }
            2 => {
                // n + 1 random equalities in n unknowns.
                p.a = DMatrix::from_fn(n + 1, n, |_, _| rng.random_range(-1.0..1.0));
                p.row_lower = (0..=n).map(|_| rng.random_range(-1.0..1.0)).collect();
                p.row_upper = p.row_lower.clone();
            }
            _ => {
                let j = rng.random_range(0..n);
                p.lower[j] = 1.0;
                p.upper[j] = 0.5;
            }
        }
        let s = p.solve(WarmStart::Cold);
        assert_eq!(s.status, Status::PrimalInfeasible, "case {case}");
        let o = clarabel(&p);
        assert_eq!(o.status, Status::PrimalInfeasible, "case {case}: clarabel");
    }
}

#[test]
fn warm_started_solves_equal_cold_ones() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let (mut warm_iters, mut cold_iters) = (0, 0);
    for case in 0..100 {
        let n = rng.random_range(2..30);
        let m = rng.random_range(0..60);
        let p = random_feasible(&mut rng, n, m, case % 2 == 0);
        let mut solver = Solver::new(Default::default()).unwrap();
        solver.set_matrices(&p.h, &p.a).unwrap();
        let first = solver.solve(&p.vectors(), WarmStart::Cold).unwrap();
        // A nearby problem: same matrices, perturbed cost (bounds kept, so it stays feasible).
        let mut q = p.clone();
        for v in q.f.iter_mut() {
            *v += rng.random_range(-0.3..0.3);
        }
        let cold = solver.solve(&q.vectors(), WarmStart::Cold).unwrap();
        let warm = solver
            .solve(&q.vectors(), WarmStart::ActiveSet(&first.active_set))
            .unwrap();
        assert_eq!(cold.status, Status::Optimal);
        assert_eq!(warm.status, Status::Optimal);
        assert!(rel_diff(&cold.x, &warm.x) < 1e-9, "case {case}: x");
        assert!(rel_diff(&cold.row_multipliers, &warm.row_multipliers) < 1e-8);
        assert!(rel_diff(&cold.bound_multipliers, &warm.bound_multipliers) < 1e-8);
        // `Previous` is the warm solve's own set: one iteration to confirm it.
        let again = solver.solve(&q.vectors(), WarmStart::Previous).unwrap();
        assert!(rel_diff(&again.x, &warm.x) < 1e-9);
        assert_eq!(again.iterations, 1, "case {case}");
        warm_iters += warm.iterations;
        cold_iters += cold.iterations;
        // A start set of arbitrary constraints and sides still ends at the same optimum.
        let mut junk = Vec::new();
        for c in 0..n + m {
            if rng.random_bool(0.3) {
                junk.push(ActiveConstraint {
                    constraint: if c < n {
                        Constraint::Bound(c)
                    } else {
                        Constraint::Row(c - n)
                    },
                    side: if rng.random_bool(0.5) {
                        Side::Upper
                    } else {
                        Side::Lower
                    },
                });
            }
        }
        let odd = solver
            .solve(&q.vectors(), WarmStart::ActiveSet(&junk))
            .unwrap();
        assert_eq!(odd.status, Status::Optimal);
        assert!(rel_diff(&odd.x, &cold.x) < 1e-9, "case {case}: junk start");
    }
    assert!(
        warm_iters * 2 < cold_iters,
        "warm {warm_iters} vs cold {cold_iters} iterations"
    );
}

/// Degenerate vertices: more active constraints than variables, duplicated rows, redundant
/// equalities. The multipliers are not unique there, so the check is clarabel's primal point and
/// objective plus the KKT conditions of ours.
#[test]
fn degenerate_problems_reach_the_optimum() {
    // min 1/2 |x - (2, 2)|^2 s.t. x0 <= 1, x1 <= 1, x0 + x1 <= 2 (three lines through (1, 1)),
    // the last row twice, and x0 - x1 = 0 twice as rows and once more through the bounds' sum.
    let p = Problem {
        h: DMatrix::identity(2, 2),
        a: DMatrix::from_row_slice(5, 2, &[1.0, 1.0, 1.0, 1.0, 1.0, -1.0, 2.0, -2.0, 1.0, 0.0]),
        f: vec![-2.0, -2.0],
        row_lower: vec![-INF, -INF, 0.0, 0.0, -INF],
        row_upper: vec![2.0, 2.0, 0.0, 0.0, 1.0],
        lower: vec![-INF, -INF],
        upper: vec![1.0, 1.0],
    };
    let s = p.solve(WarmStart::Cold);
    assert_eq!(s.status, Status::Optimal);
    assert!(
        (s.x[0] - 1.0).abs() < 1e-12 && (s.x[1] - 1.0).abs() < 1e-12,
        "{:?}",
        s.x
    );
    assert_kkt(&p, &s, 1e-9, "vertex");
    let o = clarabel(&p);
    assert!(rel_diff(&s.x, &o.x) < 1e-7);

    // Random degenerate problems: every row duplicated, and rows through the optimum of a
    // first solve added until more constraints are active than there are variables.
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for case in 0..60 {
        let n = rng.random_range(2..10);
        let m = rng.random_range(1..12);
        let mut p = random_feasible(&mut rng, n, m, false);
        let s = p.solve(WarmStart::Cold);
        let x = nalgebra::DVector::from_column_slice(&s.x);
        let extra = n + rng.random_range(1..4);
        let rows = DMatrix::from_fn(extra, n, |_, _| rng.random_range(-1.0..1.0));
        let at = &rows * &x;
        let mut a = p.a.clone().resize_vertically(2 * m + extra, 0.0);
        for r in 0..m {
            a.row_mut(m + r).copy_from(&p.a.row(r));
        }
        for r in 0..extra {
            a.row_mut(2 * m + r).copy_from(&rows.row(r));
        }
        p.a = a;
        p.row_lower.extend_from_within(..m);
        p.row_upper.extend_from_within(..m);
        for r in 0..extra {
            // Upper bound through x (active or not, depending on the cost's pull).
            p.row_lower.push(-INF);
            p.row_upper.push(at[r]);
        }
        let d = p.solve(WarmStart::Cold);
        assert_eq!(d.status, Status::Optimal, "case {case}");
        assert_kkt(&p, &d, 1e-7, &format!("degenerate case {case}"));
        let o = clarabel(&p);
        assert!(
            rel_diff(&d.x, &o.x) < 1e-6,
            "case {case}: {:?} vs {:?}",
            d.x,
            o.x
        );
    }
}

/// Degenerate vertices of nearly flat QPs: `H` of order 1e-6 with a linear cost of order one,
/// so the unconstrained minimizer lies 1e5 to 1e6 out and every constraint's value in the
/// solver's transformed variables is a difference of numbers that large (the supervisory upper
/// layer's condensed QPs: inputs with curvature from the regularization only). The optimum is
/// the vertex of the upper bounds with more rows through it than there are variables, their
/// bounds consistent to rounding only. Cold and warm solves reach it in a few iterations per
/// constraint: no two dependent constraints trade places in the working set on rounding noise.
#[test]
fn degenerate_vertices_of_nearly_flat_qps_are_reached_without_cycling() {
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    for case in 0..40 {
        let n = rng.random_range(3..16);
        let b = DMatrix::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
        let h = (b.transpose() * &b + DMatrix::identity(n, n)) * 1e-6;
        let upper: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
        let vertex = nalgebra::DVector::from_column_slice(&upper);
        let m = n + rng.random_range(1..6);
        let a = DMatrix::from_fn(m, n, |_, _| rng.random_range(-1.0..1.0));
        let through = &a * &vertex;
        let mut p = Problem {
            h,
            a,
            f: (0..n).map(|_| -rng.random_range(0.1..1.0)).collect(),
            row_lower: vec![-INF; m],
            row_upper: through.iter().copied().collect(),
            lower: vec![-INF; n],
            upper,
        };
        let mut solver = Solver::new(Default::default()).unwrap();
        solver.set_matrices(&p.h, &p.a).unwrap();
        let limit = 4 * (n + m);
        let cold = solver.solve(&p.vectors(), WarmStart::Cold).unwrap();
        assert_eq!(cold.status, Status::Optimal, "case {case}: cold");
        assert!(
            cold.iterations <= limit,
            "case {case}: cold {} iterations",
            cold.iterations
        );
        assert!(
            rel_diff(&cold.x, &p.upper) < 1e-8,
            "case {case}: cold x {:?}",
            cold.x
        );
        // The next problem: the cost moved a little, started from the last working set.
        for v in p.f.iter_mut() {
            *v *= rng.random_range(0.9..1.1);
        }
        let warm = solver
            .solve(&p.vectors(), WarmStart::ActiveSet(&cold.active_set))
            .unwrap();
        let again = solver.solve(&p.vectors(), WarmStart::Cold).unwrap();
        assert_eq!(warm.status, Status::Optimal, "case {case}: warm");
        assert!(
            warm.iterations <= again.iterations.max(n),
            "case {case}: warm {} against cold {} iterations",
            warm.iterations,
            again.iterations
        );
        assert!(
            rel_diff(&warm.x, &p.upper) < 1e-8,
            "case {case}: warm x {:?}",
            warm.x
        );
        assert_kkt(&p, &warm, 1e-7, &format!("case {case}: warm"));
    }
}

#[test]
fn iteration_limit_and_bad_input_are_reported() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let p = random_feasible(&mut rng, 20, 40, false);
    let full = p.solve(WarmStart::Cold);
    assert!(full.iterations > 3);
    let mut s = Solver::new(dense_qp::Settings {
        max_iter: 2,
        ..Default::default()
    })
    .unwrap();
    assert!(matches!(
        s.solve(&p.vectors(), WarmStart::Cold),
        Err(QpError::NotSetUp)
    ));
    s.set_matrices(&p.h, &p.a).unwrap();
    assert_eq!(
        s.solve(&p.vectors(), WarmStart::Cold).unwrap().status,
        Status::IterationLimit
    );
    let short = [0.0; 3];
    let v = Vectors {
        f: &short,
        ..p.vectors()
    };
    assert!(matches!(
        s.solve(&v, WarmStart::Cold),
        Err(QpError::Length { what: "f", .. })
    ));
    let mut nan = p.row_upper.clone();
    nan[3] = f64::NAN;
    let v = Vectors {
        row_upper: &nan,
        ..p.vectors()
    };
    assert!(matches!(
        s.solve(&v, WarmStart::Cold),
        Err(QpError::NotFinite {
            what: "row_upper",
            index: 3,
            ..
        })
    ));
    let bad = [ActiveConstraint {
        constraint: Constraint::Row(40),
        side: Side::Upper,
    }];
    assert!(matches!(
        s.solve(&p.vectors(), WarmStart::ActiveSet(&bad)),
        Err(QpError::UnknownConstraint { .. })
    ));
    assert!(matches!(
        Solver::new(dense_qp::Settings {
            primal_tol: 0.0,
            ..Default::default()
        }),
        Err(QpError::Settings(_))
    ));
}

/// Positive semidefinite `H` (some variables without curvature, as the slacks of an exact
/// penalty): solved by proximal-point iterations on those variables, equal to clarabel's.
#[test]
fn semidefinite_qps_with_proximal_weights_agree_with_clarabel() {
    let mut rng = ChaCha8Rng::seed_from_u64(23);
    for case in 0..100 {
        let n = rng.random_range(2..16);
        let m = rng.random_range(1..30);
        let mut p = random_feasible(&mut rng, n, m, false);
        let flat = rng.random_range(1..=n.div_ceil(2));
        for j in 0..flat {
            p.h.row_mut(j).fill(0.0);
            p.h.column_mut(j).fill(0.0);
            // Bounded on both sides: a linear cost alone must not make the QP unbounded.
            if !p.lower[j].is_finite() {
                p.lower[j] = p.upper[j].min(0.0) - 3.0;
            }
            if !p.upper[j].is_finite() {
                p.upper[j] = p.lower[j].max(0.0) + 3.0;
            }
        }
        let prox: Vec<f64> = (0..n).map(|j| if j < flat { 1.0 } else { 0.0 }).collect();
        let mut solver = Solver::new(Default::default()).unwrap();
        assert_eq!(
            solver.set_matrices(&p.h, &p.a),
            Err(QpError::NotPositiveDefinite)
        );
        solver.set_matrices_proximal(&p.h, &p.a, &prox).unwrap();
        let s = solver.solve(&p.vectors(), WarmStart::Cold).unwrap();
        let o = clarabel(&p);
        // The linear part may have a face of optima: compare objective and KKT, x only when
        // clarabel's point has the same objective to the digits it reports.
        assert_eq!(s.status, o.status, "case {case}");
        if s.status == Status::Optimal {
            assert_objective(&s, &o, 1e-8, &format!("case {case}"));
            assert_kkt(&p, &s, 1e-7, &format!("semidefinite case {case}"));
        }
    }
}
