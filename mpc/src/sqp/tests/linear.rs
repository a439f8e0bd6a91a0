//! The SQP on a linear scalar problem whose QP can be written by hand: assembly, scaling and
//! the one-step convergence.

use super::super::*;
use crate::problem::{Constraints, RateLimit, StateBound};
use crate::qp::{ClarabelQp, QpStatus};
use crate::Scalar;

// ---------------------------------------------------------------------------------------------
// A linear scalar test problem whose QP can be written by hand.

/// x+ = a x + b u + p_0.
struct LinearDisc {
    a: f64,
    b: f64,
}

impl DiscreteDynamics for LinearDisc {
    fn nx(&self) -> usize {
        1
    }
    fn nu(&self) -> usize {
        1
    }
    fn np(&self) -> usize {
        1
    }
    fn step<T: Scalar>(&self, x: &[T], u: &[T], p: &[f64], x_next: &mut [T]) {
        x_next[0] = x[0] * self.a + u[0] * self.b + p[0];
    }
}

/// ||sqrt(wq)(x - 1)||^2 + ||sqrt(wr) u||^2 + c u per stage, ||sqrt(wf)(x - 1)||^2 at the end.
struct LinearCost {
    wq: f64,
    wr: f64,
    c: f64,
    wf: f64,
}

impl Objective for LinearCost {
    fn n_residuals(&self) -> usize {
        2
    }
    fn residuals<T: Scalar>(&self, _k: usize, x: &[T], u: &[T], _p: &[f64], r: &mut [T]) {
        r[0] = (x[0] - 1.0) * self.wq.sqrt();
        r[1] = u[0] * self.wr.sqrt();
    }
    fn economic<T: Scalar>(&self, _k: usize, _x: &[T], u: &[T], _p: &[f64]) -> T {
        u[0] * self.c
    }
    fn n_terminal_residuals(&self) -> usize {
        1
    }
    fn terminal_residuals<T: Scalar>(&self, x: &[T], _p: &[f64], r: &mut [T]) {
        r[0] = (x[0] - 1.0) * self.wf.sqrt();
    }
}

const REG: f64 = 1e-8;

fn linear_sqp(n: usize) -> Sqp<LinearDisc, LinearCost> {
    let constraints = Constraints {
        u_min: vec![-1.0],
        u_max: vec![2.0],
        rate_limits: vec![RateLimit {
            index: 0,
            min: -0.5,
            max: 0.5,
        }],
        state_bounds: vec![StateBound {
            index: 0,
            min: f64::NEG_INFINITY,
            max: 3.0,
        }],
        slack_weight: 10.0,
    };
    let ocp = Ocp::new(
        LinearDisc { a: 0.9, b: 0.5 },
        LinearCost {
            wq: 2.0,
            wr: 0.5,
            c: 0.3,
            wf: 4.0,
        },
        n,
        constraints,
    )
    .unwrap();
    Sqp::new(ocp, SqpSettings::default()).unwrap()
}

fn assemble_at(sqp: &mut Sqp<LinearDisc, LinearCost>, w: &[f64], input: &StageInput) -> QpData {
    let lam = vec![0.0; sqp.ocp.horizon];
    let lin = sqp.linearize(w, input, &lam).unwrap();
    sqp.assemble(w, input, &lin);
    sqp.last_qp().unwrap().clone()
}

fn assert_dense(got: &[Vec<f64>], want: &[Vec<f64>], what: &str) {
    assert_eq!(got.len(), want.len(), "{what}: rows");
    for (r, (g, w)) in got.iter().zip(want).enumerate() {
        for (c, (a, b)) in g.iter().zip(w).enumerate() {
            assert!((a - b).abs() < 1e-12, "{what}[{r}][{c}]: got {a}, want {b}");
        }
    }
}

fn assert_vec(got: &[f64], want: &[f64], what: &str) {
    assert_eq!(got.len(), want.len(), "{what}: length");
    for (i, (a, b)) in got.iter().zip(want).enumerate() {
        assert!((a - b).abs() < 1e-12, "{what}[{i}]: got {a}, want {b}");
    }
}

#[test]
fn qp_assembly_n1_matches_hand_written_matrices() {
    let mut sqp = linear_sqp(1);
    // w = [x0, u0, x1, s1].
    let w = [0.5, 0.2, 0.7, 0.0];
    let input = StageInput::new(vec![0.4], vec![0.1], vec![vec![0.05], vec![0.05]]);
    let qp = assemble_at(&mut sqp, &w, &input);
    let (wq, wr, c, wf, rho) = (2.0, 0.5, 0.3, 4.0, 10.0);
    // P: 2 J^T J of the residuals + regularization on states and inputs, upper triangle.
    let p = vec![
        vec![2.0 * wq + REG, 0.0, 0.0, 0.0],
        vec![0.0, 2.0 * wr + REG, 0.0, 0.0],
        vec![0.0, 0.0, 2.0 * wf + REG, 0.0],
        vec![0.0, 0.0, 0.0, 0.0],
    ];
    assert_dense(&qp.p.to_dense(), &p, "P");
    let q = [
        2.0 * wq * (0.5 - 1.0),
        2.0 * wr * 0.2 + c,
        2.0 * wf * (0.7 - 1.0),
        rho,
    ];
    assert_vec(&qp.q, &q, "q");
    assert_eq!(qp.n_eq, 2);
    let a = vec![
        vec![1.0, 0.0, 0.0, 0.0],  // d_x0 = x_hat - x0
        vec![0.9, 0.5, -1.0, 0.0], // dynamics
        vec![0.0, 1.0, 0.0, 0.0],  // u <= 2
        vec![0.0, -1.0, 0.0, 0.0], // u >= -1
        vec![0.0, 1.0, 0.0, 0.0],  // u0 - u_prev <= 0.5
        vec![0.0, -1.0, 0.0, 0.0], // u0 - u_prev >= -0.5
        vec![0.0, 0.0, 1.0, -1.0], // x1 - s1 <= 3
        vec![0.0, 0.0, 0.0, -1.0], // s1 >= 0
    ];
    assert_dense(&qp.a.to_dense(), &a, "A");
    let f = 0.9 * 0.5 + 0.5 * 0.2 + 0.05;
    let b = [
        0.4 - 0.5,
        -(f - 0.7),
        2.0 - 0.2,
        0.2 + 1.0,
        0.5 + 0.1 - 0.2,
        0.5 - 0.1 + 0.2,
        3.0 - 0.7,
        0.0,
    ];
    assert_vec(&qp.b, &b, "b");
}

#[test]
fn qp_assembly_n2_matches_hand_written_matrices_with_bypass() {
    let mut sqp = linear_sqp(2);
    // w = [x0, u0, x1, u1, x2, s1, s2].
    let w = [0.5, 0.2, 0.7, -0.4, 3.4, 0.0, 0.4];
    let mut input = StageInput::new(
        vec![0.5],
        vec![0.1],
        vec![vec![0.05], vec![-0.1], vec![0.0]],
    );
    input.bypass_rate[1] = true;
    let qp = assemble_at(&mut sqp, &w, &input);
    let (wq, wr, c, wf, rho) = (2.0, 0.5, 0.3, 4.0, 10.0);
    let mut p = vec![vec![0.0; 7]; 7];
    p[0][0] = 2.0 * wq + REG;
    p[1][1] = 2.0 * wr + REG;
    p[2][2] = 2.0 * wq + REG;
    p[3][3] = 2.0 * wr + REG;
    p[4][4] = 2.0 * wf + REG;
    assert_dense(&qp.p.to_dense(), &p, "P");
    let q = [
        2.0 * wq * (0.5 - 1.0),
        2.0 * wr * 0.2 + c,
        2.0 * wq * (0.7 - 1.0),
        2.0 * wr * -0.4 + c,
        2.0 * wf * (3.4 - 1.0),
        rho,
        rho,
    ];
    assert_vec(&qp.q, &q, "q");
    assert_eq!(qp.n_eq, 3);
    let row = |e: &[(usize, f64)]| {
        let mut r = vec![0.0; 7];
        for &(c, v) in e {
            r[c] = v;
        }
        r
    };
    let a = vec![
        row(&[(0, 1.0)]),
        row(&[(0, 0.9), (1, 0.5), (2, -1.0)]),
        row(&[(2, 0.9), (3, 0.5), (4, -1.0)]),
        // stage 0: bounds, rate against u_prev
        row(&[(1, 1.0)]),
        row(&[(1, -1.0)]),
        row(&[(1, 1.0)]),
        row(&[(1, -1.0)]),
        // stage 1: bounds, rate u1 - u0 (bypassed)
        row(&[(3, 1.0)]),
        row(&[(3, -1.0)]),
        row(&[(3, 1.0), (1, -1.0)]),
        row(&[(3, -1.0), (1, 1.0)]),
        // stage 1 and 2 state bounds and slack signs
        row(&[(2, 1.0), (5, -1.0)]),
        row(&[(5, -1.0)]),
        row(&[(4, 1.0), (6, -1.0)]),
        row(&[(6, -1.0)]),
    ];
    assert_dense(&qp.a.to_dense(), &a, "A");
    let f0 = 0.9 * 0.5 + 0.5 * 0.2 + 0.05;
    let f1 = 0.9 * 0.7 + 0.5 * -0.4 - 0.1;
    // Bypass constant: span of the bounds of both stages + span of the rate limit + 1.
    let v = (2.0 - -1.0) + (0.5 - -0.5) + 1.0;
    let b = [
        0.0,
        -(f0 - 0.7),
        -(f1 - 3.4),
        2.0 - 0.2,
        0.2 + 1.0,
        0.5 + 0.1 - 0.2,
        0.5 - 0.1 + 0.2,
        2.0 + 0.4,
        -0.4 + 1.0,
        0.5 + v - (-0.4 - 0.2),
        v + 0.5 + (-0.4 - 0.2),
        3.0 - 0.7 + 0.0,
        0.0,
        3.0 - 3.4 + 0.4,
        0.4,
    ];
    assert_vec(&qp.b, &b, "b");
}

#[test]
fn the_qp_in_typical_magnitudes_has_the_same_solution_and_multipliers() {
    // Scales other than 1: the backend solves the scaled QP, and mapped back its step and
    // multipliers are those of the QP as assembled.
    let base = linear_sqp(3);
    let ocp = base.ocp.with_scaling(vec![3.0], vec![0.5]).unwrap();
    let mut sqp = Sqp::new(ocp, SqpSettings::default()).unwrap();
    let w = [0.5, 0.2, 0.7, -0.4, 3.4, 0.1, 2.9, 0.0, 0.4, 0.0];
    let input = StageInput::new(
        vec![0.5],
        vec![0.1],
        vec![vec![0.05], vec![-0.1], vec![0.0], vec![0.02]],
    );
    let qp = assemble_at(&mut sqp, &w, &input);
    let mut plain = ClarabelQp::new();
    plain.setup(&qp).unwrap();
    let want = plain.solve().unwrap();
    assert_eq!(want.status, QpStatus::Solved);
    let got = sqp.solve_qp().unwrap();
    assert_eq!(got.status, QpStatus::Solved);
    // Both are interior-point solutions at the engine's tolerance 1e-9.
    for (i, (a, b)) in got.x.iter().zip(&want.x).enumerate() {
        assert!(
            (a - b).abs() <= 1e-6 * (1.0 + b.abs()),
            "step[{i}]: {a} vs {b}"
        );
    }
    let y_max = want.y.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    for (r, (a, b)) in got.y.iter().zip(&want.y).enumerate() {
        assert!(
            (a - b).abs() <= 1e-6 * y_max,
            "multiplier of row {r}: {a} vs {b}"
        );
    }
    assert!(
        want.y.iter().any(|v| v.abs() > 1e-3),
        "no active row: {:?}",
        want.y
    );
    // The backend saw other numbers than the assembled QP.
    let handed = sqp.scaled.as_ref().unwrap();
    assert_ne!(handed.q, qp.q);
    assert_ne!(handed.a.nzval, qp.a.nzval);
    assert_eq!(sqp.last_qp().unwrap(), &qp);
}

#[test]
fn linear_problem_converges_in_one_full_step_and_matches_kkt() {
    // A convex QP-like NLP: the first SQP step solves it exactly; the second confirms.
    let mut sqp = linear_sqp(3);
    let input = StageInput::new(vec![0.0], vec![0.0], vec![vec![0.0]; 4]);
    let rep = sqp.solve(&input).unwrap();
    assert_eq!(rep.status, SolveStatus::Converged);
    assert!(rep.stats.sqp_iterations <= 3, "{:?}", rep.stats);
    assert!(rep.plan.defect < 1e-9);
    // Rate limit 0.5 from u_prev = 0 binds at the first step (the tracking wants x -> 1 fast).
    assert!((rep.plan.u[0][0] - 0.5).abs() < 1e-6, "{:?}", rep.plan.u);
    for (a, b) in rep.stats.merit_steps.iter() {
        assert!(b <= a, "merit grew: {a} -> {b}");
    }
}

#[test]
fn a_pinned_input_counts_once_in_the_penalty_parameter() {
    // N = 1, rows after x_0 and the dynamics (2 rows): input upper/lower, rate upper/lower,
    // the state bound, the slack sign. An input pinned by 0 <= u <= 0 has both bound rows
    // active with equal, arbitrarily large multipliers: only their difference is a multiplier.
    let sqp = linear_sqp(1);
    let mut input = StageInput::new(vec![0.4], vec![0.0], vec![vec![0.05], vec![0.05]]);
    input.u_min = Some(vec![vec![0.0]]);
    input.u_max = Some(vec![vec![0.0]]);
    let y = [0.2, -0.1, 1e6 + 0.25, 1e6, 0.05, 0.0, 0.15, 0.1];
    assert!((sqp.largest_multiplier(&input, &y) - 0.25).abs() < 1e-9);
    // In typical magnitudes: |y_i| s_i, the pair's difference on the input's scale.
    let ocp = linear_sqp(1)
        .ocp
        .with_scaling(vec![2.0], vec![10.0])
        .unwrap();
    let scaled = Sqp::new(ocp, SqpSettings::default()).unwrap();
    assert!((scaled.largest_multiplier(&input, &y) - 2.5).abs() < 1e-9);
}
