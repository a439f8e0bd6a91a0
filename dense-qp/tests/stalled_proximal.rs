//! A QP whose dual active-set solve cycles with its own proximal weights, solved by
//! escalating them ([`Settings::prox_escalations`]): a lower tracker's condensed QP of a 24 h
//! P2 (`tests/data/lower_tracker_cycling.txt`), one of the 176 the condensed path sent to
//! clarabel.
//!
//! Its slacks have no curvature, linear costs up to 24000 and proximal weight 1e-2: the
//! unconstrained minimizer is -2.4e6 where the solution is 1e-5, every constraint's bound in the
//! transformed variables carries that shift, and at the degenerate vertex of the solution
//! (many slacks at zero with their rows active) the working set cycles with period 11, each
//! constraint brought in along a null direction pushing out another.

mod common;

use common::{assert_kkt, assert_objective, clarabel, rel_diff, Problem};
use dense_qp::{ActiveConstraint, Constraint, Settings, Side, Solver, Status, WarmStart};
use nalgebra::DMatrix;

/// The problem, its proximal weights and the working set it was warm started from.
fn load() -> (Problem, Vec<f64>, Vec<ActiveConstraint>) {
    let text = include_str!("data/lower_tracker_cycling.txt");
    let numbers = |rest: &[&str]| -> Vec<f64> { rest.iter().map(|v| v.parse().unwrap()).collect() };
    let (mut n, mut m) = (0, 0);
    let mut h = DMatrix::zeros(0, 0);
    let mut a = DMatrix::zeros(0, 0);
    let mut vectors = std::collections::HashMap::new();
    let mut warm = Vec::new();
    for line in text.lines().filter(|l| !l.starts_with('#')) {
        let words: Vec<&str> = line.split_whitespace().collect();
        match words[0] {
            "dims" => {
                (n, m) = (words[1].parse().unwrap(), words[2].parse().unwrap());
                h = DMatrix::zeros(n, n);
                a = DMatrix::zeros(m, n);
            }
            "h" | "a" => {
                let (i, j): (usize, usize) = (words[1].parse().unwrap(), words[2].parse().unwrap());
                let v: f64 = words[3].parse().unwrap();
                if words[0] == "h" {
                    h[(i, j)] = v;
                    h[(j, i)] = v;
                } else {
                    a[(i, j)] = v;
                }
            }
            "warm" => {
                for entry in &words[1..] {
                    let (c, side) = entry.split_once(':').unwrap();
                    let (kind, index) = c.trim_end_matches(')').split_once('(').unwrap();
                    let index = index.parse().unwrap();
                    warm.push(ActiveConstraint {
                        constraint: match kind {
                            "Bound" => Constraint::Bound(index),
                            _ => Constraint::Row(index),
                        },
                        side: match side {
                            "Upper" => Side::Upper,
                            _ => Side::Lower,
                        },
                    });
                }
            }
            name => {
                vectors.insert(name.to_string(), numbers(&words[1..]));
            }
        }
    }
    let mut take = |name: &str| vectors.remove(name).unwrap();
    let p = Problem {
        h,
        a,
        f: take("f"),
        row_lower: take("row_lower"),
        row_upper: take("row_upper"),
        lower: take("lower"),
        upper: take("upper"),
    };
    assert_eq!((p.n(), p.m()), (n, m));
    (p, take("prox"), warm)
}

/// The settings of the engine's condensed path, with `escalations` escalations.
fn solve(
    p: &Problem,
    prox: &[f64],
    warm: &[ActiveConstraint],
    escalations: usize,
) -> dense_qp::Solution {
    let settings = Settings {
        primal_tol: 1e-12,
        proximal_tol: 1e-14,
        prox_escalations: escalations,
        ..Settings::default()
    };
    let mut solver = Solver::new(settings).unwrap();
    solver.set_matrices_proximal(&p.h, &p.a, prox).unwrap();
    solver
        .solve(&p.vectors(), WarmStart::ActiveSet(warm))
        .unwrap()
}

#[test]
fn a_cycling_lower_tracker_qp_is_solved_with_escalated_proximal_weights() {
    let (p, prox, warm) = load();
    // With its own weights the solve cycles until the iteration limit, cold or warm.
    assert_eq!(solve(&p, &prox, &warm, 0).status, Status::IterationLimit);
    assert_eq!(solve(&p, &prox, &[], 0).status, Status::IterationLimit);
    // Escalated once (weights 1), it ends at clarabel's optimum.
    let s = solve(&p, &prox, &warm, 2);
    assert_eq!(s.status, Status::Optimal);
    let o = clarabel(&p);
    assert_eq!(o.status, Status::Optimal);
    assert_kkt(&p, &s, 1e-7, "escalated");
    let dx = rel_diff(&s.x, &o.x);
    assert!(dx < 1e-7, "x differs from clarabel's by {dx:e}");
    assert_objective(&s, &o, 1e-6, "escalated");
    // The escalation happens after the first attempt's iteration limit, within the next one.
    let limit = Settings::default().max_iter;
    assert!(
        s.iterations > limit && s.iterations < 2 * limit,
        "{} iterations",
        s.iterations
    );
}
