//! `Solver::solve_on_guess`: a guessed working set checked by one reduced KKT system, against
//! the dual active-set solve of the same QP.

mod common;

use common::{assert_kkt, random_feasible, rel_diff};
use dense_qp::{ActiveConstraint, Constraint, Side, Solver, Status, WarmStart};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[test]
fn the_optimal_working_set_gives_the_dual_solvers_optimum() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut bounds_held = 0;
    for case in 0..200 {
        let n = rng.random_range(1..30);
        let m = rng.random_range(0..50);
        let p = random_feasible(&mut rng, n, m, case % 3 == 0);
        let s = p.solve(WarmStart::Cold);
        assert_eq!(s.status, Status::Optimal, "case {case}");
        let solver = Solver::new(Default::default()).unwrap();
        let g = solver
            .solve_on_guess(&p.h, &p.a, &p.vectors(), &s.active_set)
            .unwrap()
            .unwrap_or_else(|| panic!("case {case}: the optimal set refused"));
        assert_eq!(g.status, Status::Optimal);
        assert_eq!(g.active_set, s.active_set);
        assert!(rel_diff(&g.x, &s.x) < 1e-9, "case {case}: x");
        assert!(rel_diff(&g.row_multipliers, &s.row_multipliers) < 1e-8);
        assert!(rel_diff(&g.bound_multipliers, &s.bound_multipliers) < 1e-8);
        assert!((g.objective - s.objective).abs() < 1e-9 * (1.0 + s.objective.abs()));
        assert_kkt(&p, &g, 1e-8, &format!("case {case}"));
        bounds_held += s
            .active_set
            .iter()
            .filter(|a| matches!(a.constraint, Constraint::Bound(_)))
            .count();
    }
    // The cases fix variables by their bounds, the guess's reduction.
    assert!(bounds_held > 200, "only {bounds_held} bounds held");
}

#[test]
fn a_wrong_guess_is_refused() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (mut refused, mut tried) = (0, 0);
    for case in 0..200 {
        let n = rng.random_range(2..20);
        let m = rng.random_range(1..30);
        let p = random_feasible(&mut rng, n, m, false);
        let s = p.solve(WarmStart::Cold);
        if s.active_set.is_empty() {
            continue;
        }
        // The optimal set without one of its constraints, or with one more.
        let mut wrong = s.active_set.clone();
        let drop = rng.random_range(0..wrong.len());
        wrong.remove(drop);
        let solver = Solver::new(Default::default()).unwrap();
        tried += 1;
        match solver
            .solve_on_guess(&p.h, &p.a, &p.vectors(), &wrong)
            .unwrap()
        {
            None => refused += 1,
            // A constraint whose multiplier is zero may be left out: then it is the optimum.
            Some(g) => assert!(
                rel_diff(&g.x, &s.x) < 1e-9,
                "case {case}: accepted a wrong set"
            ),
        }
        let outside = (0..n + m)
            .map(|c| {
                if c < n {
                    Constraint::Bound(c)
                } else {
                    Constraint::Row(c - n)
                }
            })
            .find(|c| s.active_set.iter().all(|a| a.constraint != *c));
        if let Some(c) = outside {
            let mut more = s.active_set.clone();
            more.push(ActiveConstraint {
                constraint: c,
                side: Side::Upper,
            });
            if let Some(g) = solver
                .solve_on_guess(&p.h, &p.a, &p.vectors(), &more)
                .unwrap()
            {
                assert!(
                    rel_diff(&g.x, &s.x) < 1e-9,
                    "case {case}: accepted a wrong set"
                );
            }
        }
    }
    assert!(refused * 2 > tried, "refused {refused} of {tried}");
}
