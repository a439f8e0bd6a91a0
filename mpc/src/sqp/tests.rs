use super::linearize::StepOf;
use super::*;
use crate::derivatives;
use crate::problem::{Constraints, ContinuousDynamics, RateLimit, Rk4, StateBound};
use crate::qp::{ClarabelQp, QpStatus};
use crate::Scalar;
use nalgebra::DMatrix;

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
    Sqp::new(ocp, SqpSettings::default())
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
    let mut sqp = Sqp::new(ocp, SqpSettings::default());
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

// ---------------------------------------------------------------------------------------------
// A nonlinear economic test problem: an isothermal reactor A -> B with second-order kinetics,
// dilution rate u; cost = tracking of the reactant, minus the price-weighted product outflow, plus
// an input penalty; the product concentration has a soft upper bound; the price is a per-stage
// parameter. tests/mpc/casadi_reference.py writes the same NLP for CasADi + IPOPT.

#[derive(Clone, Copy)]
pub(super) struct Reactor {
    k1: f64,
}

impl ContinuousDynamics for Reactor {
    fn nx(&self) -> usize {
        2
    }
    fn nu(&self) -> usize {
        1
    }
    fn np(&self) -> usize {
        1
    }
    fn rhs<T: Scalar>(&self, x: &[T], u: &[T], _p: &[f64], dx: &mut [T]) {
        let r = x[0] * x[0] * self.k1;
        dx[0] = u[0] * (-x[0] + 1.0) - r;
        dx[1] = -u[0] * x[1] + r;
    }
}

#[derive(Clone, Copy)]
pub(super) struct ReactorCost {
    w_track: f64,
    x1_ref: f64,
    w_u: f64,
}

impl Objective for ReactorCost {
    fn n_residuals(&self) -> usize {
        1
    }
    fn residuals<T: Scalar>(&self, _k: usize, x: &[T], _u: &[T], _p: &[f64], r: &mut [T]) {
        r[0] = (x[0] - self.x1_ref) * self.w_track.sqrt();
    }
    fn economic<T: Scalar>(&self, _k: usize, x: &[T], u: &[T], p: &[f64]) -> T {
        -(u[0] * x[1]) * p[0] + u[0] * u[0] * self.w_u
    }
    fn n_terminal_residuals(&self) -> usize {
        1
    }
    fn terminal_residuals<T: Scalar>(&self, x: &[T], _p: &[f64], r: &mut [T]) {
        r[0] = (x[0] - self.x1_ref) * self.w_track.sqrt();
    }
}

pub(super) struct ReactorCase {
    pub dt: f64,
    pub substeps: usize,
    pub horizon: usize,
    pub x0: Vec<f64>,
    pub u_prev: f64,
    pub u_min: f64,
    pub u_max: f64,
    pub du: f64,
    pub x2_max: f64,
    pub rho: f64,
    pub reactor: Reactor,
    pub cost: ReactorCost,
}

impl ReactorCase {
    pub(super) fn standard() -> Self {
        Self {
            dt: 0.5,
            substeps: 4,
            horizon: 10,
            x0: vec![0.3, 0.1],
            u_prev: 0.8,
            u_min: 0.2,
            u_max: 2.5,
            du: 0.3,
            x2_max: 0.35,
            rho: 20.0,
            reactor: Reactor { k1: 2.0 },
            cost: ReactorCost {
                w_track: 1.0,
                x1_ref: 0.45,
                w_u: 0.3,
            },
        }
    }

    fn price(k: usize) -> f64 {
        1.0 + 0.5 * (k as f64).sin()
    }

    pub(super) fn ocp(&self) -> Ocp<Rk4<Reactor>, ReactorCost> {
        let constraints = Constraints {
            u_min: vec![self.u_min],
            u_max: vec![self.u_max],
            rate_limits: vec![RateLimit {
                index: 0,
                min: -self.du,
                max: self.du,
            }],
            state_bounds: vec![StateBound {
                index: 1,
                min: f64::NEG_INFINITY,
                max: self.x2_max,
            }],
            slack_weight: self.rho,
        };
        let dyn_ = Rk4::new(self.reactor, self.dt, self.substeps).unwrap();
        Ocp::new(dyn_, self.cost, self.horizon, constraints).unwrap()
    }

    pub(super) fn input(&self, x0: &[f64], u_prev: f64, t0: usize) -> StageInput {
        let params = (0..=self.horizon)
            .map(|k| vec![Self::price(t0 + k)])
            .collect();
        StageInput::new(x0.to_vec(), vec![u_prev], params)
    }

    fn json(&self) -> serde_json::Value {
        serde_json::json!({
            "dt": self.dt, "substeps": self.substeps, "N": self.horizon,
            "x0": self.x0, "u_prev": self.u_prev, "u_min": self.u_min, "u_max": self.u_max,
            "du": self.du, "x2_max": self.x2_max, "rho": self.rho, "k1": self.reactor.k1,
            "w_track": self.cost.w_track, "x1_ref": self.cost.x1_ref, "w_u": self.cost.w_u,
            "price": (0..=self.horizon).map(Self::price).collect::<Vec<_>>(),
        })
    }
}

pub(super) fn converged_settings(dynamics_exact: bool) -> SqpSettings {
    SqpSettings {
        tol_step: 1e-10,
        tol_feas: 1e-10,
        max_iter: 100,
        hessian: HessianOptions {
            dynamics_exact,
            ..HessianOptions::default()
        },
        ..SqpSettings::default()
    }
}

#[test]
fn reactor_sensitivities_match_central_differences() {
    let case = ReactorCase::standard();
    let ocp = case.ocp();
    let v = [0.37, 0.21, 1.3];
    let mut f = [0.0; 2];
    let mut j = DMatrix::zeros(2, 3);
    let step = StepOf {
        dynm: &ocp.dynamics,
        p: &[1.0],
        nx: 2,
    };
    derivatives::jacobian_of(&v, 2, &step, &mut f, &mut j);
    for c in 0..3 {
        let h = 1e-6;
        let (mut vp, mut vm) = (v, v);
        vp[c] += h;
        vm[c] -= h;
        let (mut fp, mut fm) = ([0.0; 2], [0.0; 2]);
        ocp.dynamics.step(&vp[..2], &vp[2..], &[1.0], &mut fp);
        ocp.dynamics.step(&vm[..2], &vm[2..], &[1.0], &mut fm);
        for r in 0..2 {
            let fd = (fp[r] - fm[r]) / (2.0 * h);
            assert!(
                (j[(r, c)] - fd).abs() < 1e-8,
                "({r},{c}): AD {} FD {fd}",
                j[(r, c)]
            );
        }
    }
}

#[test]
fn reactor_converges_with_monotone_merit_and_both_hessians_agree() {
    let case = ReactorCase::standard();
    let input = case.input(&case.x0, case.u_prev, 0);
    let mut costs = Vec::new();
    for exact in [false, true] {
        let mut sqp = Sqp::new(case.ocp(), converged_settings(exact));
        let rep = sqp.solve(&input).unwrap();
        assert_eq!(
            rep.status,
            SolveStatus::Converged,
            "exact={exact}: {:?}",
            rep.stats
        );
        assert!(rep.plan.defect < 1e-9);
        for (a, b) in &rep.stats.merit_steps {
            assert!(b <= a, "merit grew: {a} -> {b}");
        }
        costs.push((rep.plan.cost, rep.stats.sqp_iterations));
    }
    let (c0, c1) = (costs[0].0, costs[1].0);
    assert!(((c0 - c1) / c1).abs() < 1e-9, "{costs:?}");
}

#[test]
fn typical_magnitudes_change_the_path_not_the_optimum() {
    // The reactor in its states' and input's typical magnitudes: the same converged plan, and
    // the merit still decreases at every step.
    let case = ReactorCase::standard();
    let input = case.input(&case.x0, case.u_prev, 0);
    let plain = Sqp::new(case.ocp(), converged_settings(false))
        .solve(&input)
        .unwrap();
    let scaled_ocp = case.ocp().with_scaling(vec![0.4, 0.3], vec![1.5]).unwrap();
    let scaled = Sqp::new(scaled_ocp, converged_settings(false))
        .solve(&input)
        .unwrap();
    for rep in [&plain, &scaled] {
        assert_eq!(rep.status, SolveStatus::Converged, "{:?}", rep.stats);
        for (a, b) in &rep.stats.merit_steps {
            assert!(b <= a, "merit grew: {a} -> {b}");
        }
    }
    assert!(((plain.plan.cost - scaled.plan.cost) / plain.plan.cost).abs() < 1e-9);
    for (a, b) in plain.plan.u.iter().zip(&scaled.plan.u) {
        assert!((a[0] - b[0]).abs() < 1e-6, "{a:?} vs {b:?}");
    }
    assert!(case.ocp().with_scaling(vec![1.0, 0.0], vec![1.0]).is_err());
    assert!(case.ocp().with_scaling(vec![1.0], vec![1.0]).is_err());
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
    let scaled = Sqp::new(ocp, SqpSettings::default());
    assert!((scaled.largest_multiplier(&input, &y) - 2.5).abs() < 1e-9);
}

/// The Python interpreter of the test environment (tests/run-all.sh exports IES_PYTHON).
fn python() -> std::path::PathBuf {
    std::env::var_os("IES_PYTHON").map_or_else(
        || std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../.venv/bin/python"),
        std::path::PathBuf::from,
    )
}

#[test]
fn reactor_optimum_agrees_with_casadi_ipopt() {
    use std::io::Write;
    let case = ReactorCase::standard();
    let mut sqp = Sqp::new(case.ocp(), converged_settings(true));
    let rep = sqp.solve(&case.input(&case.x0, case.u_prev, 0)).unwrap();
    assert_eq!(rep.status, SolveStatus::Converged);

    let script =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/mpc/casadi_reference.py");
    let mut child = std::process::Command::new(python())
        .arg(&script)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("the test venv python (bash tests/run-all.sh creates it; or set IES_PYTHON)");
    child
        .stdin
        .take()
        .unwrap()
        .write_all(case.json().to_string().as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "casadi_reference.py failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let last = stdout
        .lines()
        .rev()
        .find(|l| !l.trim().is_empty())
        .unwrap_or_default();
    let reference: serde_json::Value = serde_json::from_str(last).unwrap();
    assert_eq!(reference["status"], "Solve_Succeeded", "{reference}");
    let ref_cost = reference["cost"].as_f64().unwrap();
    let rel = ((rep.plan.cost - ref_cost) / ref_cost).abs();
    eprintln!(
        "engine cost {:.12} (sqp iterations {}), IPOPT cost {ref_cost:.12}, relative difference {rel:.2e}",
        rep.plan.cost, rep.stats.sqp_iterations
    );
    assert!(
        rel < 1e-6,
        "engine {} vs IPOPT {ref_cost}: relative {rel:e}",
        rep.plan.cost
    );
    let ref_u: Vec<f64> = reference["u"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    for (k, (a, b)) in rep.plan.u.iter().zip(&ref_u).enumerate() {
        assert!((a[0] - b).abs() < 1e-4, "u[{k}]: engine {} IPOPT {b}", a[0]);
    }
    // The constraints the test is meant to exercise are active at the optimum.
    let du0 = rep.plan.u[0][0] - case.u_prev;
    let x2_peak = rep.plan.x.iter().fold(0.0f64, |m, x| m.max(x[1]));
    assert!(
        (du0.abs() - case.du).abs() < 1e-6,
        "rate limit active at k = 0: du0 = {du0}"
    );
    assert!(
        x2_peak >= case.x2_max - 1e-6,
        "soft bound reached: x2 peak {x2_peak}"
    );
}

/// Closed loop on the reactor itself (the model is the plant): sum of stage costs incurred.
fn closed_loop(mode: Mode, steps: usize, dynamics_exact: bool) -> (f64, Vec<SolveStats>, usize) {
    closed_loop_on(
        mode,
        steps,
        dynamics_exact,
        SqpSettings::default().condensed,
    )
}

/// The reactor's closed loop on the condensed path (`condensed`) or on clarabel alone.
pub(super) fn closed_loop_on(
    mode: Mode,
    steps: usize,
    dynamics_exact: bool,
    condensed: bool,
) -> (f64, Vec<SolveStats>, usize) {
    let case = ReactorCase::standard();
    let ocp = case.ocp();
    let settings = SqpSettings {
        mode,
        condensed,
        ..converged_settings(dynamics_exact)
    };
    let mut sqp = Sqp::new(case.ocp(), settings);
    let (mut x, mut u_prev) = (case.x0.clone(), case.u_prev);
    let mut cost = 0.0;
    let mut stats = Vec::new();
    let mut r = [0.0];
    for t in 0..steps {
        let rep = sqp.solve(&case.input(&x, u_prev, t)).unwrap();
        assert!(!rep.is_fallback(), "step {t}: {:?}", rep.status);
        let u = rep.u0().to_vec();
        ocp.objective
            .residuals(0, &x, &u, &[ReactorCase::price(t)], &mut r);
        cost += r[0] * r[0] + ocp.objective.economic(0, &x, &u, &[ReactorCase::price(t)]);
        let mut xn = vec![0.0; 2];
        ocp.dynamics.step(&x, &u, &[ReactorCase::price(t)], &mut xn);
        x = xn;
        u_prev = u[0];
        stats.push(rep.stats);
    }
    (cost, stats, sqp.fallbacks())
}

#[test]
fn closed_loop_real_time_iteration_matches_converged() {
    let steps = 40;
    let (c_conv, s_conv, f_conv) = closed_loop(Mode::Converged, steps, false);
    let (c_rti, s_rti, f_rti) = closed_loop(Mode::RealTime, steps, false);
    // With the curvature of the dynamics in the Hessian (clipped per stage block).
    let (c_conv_x, _, _) = closed_loop(Mode::Converged, steps, true);
    let (c_rti_x, _, _) = closed_loop(Mode::RealTime, steps, true);
    eprintln!(
        "with dynamics curvature: converged {c_conv_x:.10}, RTI {c_rti_x:.10}, relative difference {:.2e}",
        ((c_rti_x - c_conv_x) / c_conv_x).abs()
    );
    assert!(
        ((c_conv_x - c_conv) / c_conv).abs() < 1e-8,
        "converged loops differ: {c_conv} vs {c_conv_x}"
    );
    let iters: usize = s_conv.iter().map(|s| s.sqp_iterations).sum();
    let t_conv: f64 = s_conv.iter().map(|s| s.total_time).sum::<f64>() / steps as f64;
    let t_rti: f64 = s_rti.iter().map(|s| s.total_time).sum::<f64>() / steps as f64;
    let rel = ((c_rti - c_conv) / c_conv).abs();
    eprintln!(
        "closed loop over {steps} samples: converged cost {c_conv:.10} ({:.2} SQP it./sample, {:.3} ms/sample), \
         RTI cost {c_rti:.10} ({:.3} ms/sample), relative difference {rel:.2e}",
        iters as f64 / steps as f64,
        1e3 * t_conv,
        1e3 * t_rti
    );
    assert_eq!((f_conv, f_rti), (0, 0));
    // The first RTI call has no plan to warm start from and converges; every later one is one step.
    assert!(s_rti[1..].iter().all(|s| s.sqp_iterations == 1));
    assert!(rel < 1e-5, "converged {c_conv} vs RTI {c_rti}");
}

#[test]
fn infeasible_solve_falls_back_to_the_shifted_plan_and_bypass_releases_rate_limit() {
    let case = ReactorCase::standard();
    let mut sqp = Sqp::new(case.ocp(), converged_settings(false));
    let first = sqp.solve(&case.input(&case.x0, case.u_prev, 0)).unwrap();
    assert_eq!(first.status, SolveStatus::Converged);
    // The integer input switches a unit to a range the rate limit cannot reach from u_prev:
    // u in [2.2, 2.5] at every stage while u_prev = 0.8 and |du| <= 0.3.
    let mut input = case.input(&first.plan.x[1], first.plan.u[0][0], 1);
    input.u_min = Some(vec![vec![2.2]; case.horizon]);
    let rep = sqp.solve(&input).unwrap();
    assert!(
        matches!(
            rep.status,
            SolveStatus::Fallback(FailureKind::Qp(QpStatus::PrimalInfeasible))
        ),
        "{:?}",
        rep.status
    );
    assert_eq!(sqp.fallbacks(), 1);
    // The fallback is the previous plan shifted by one sample, clamped into the new bounds, and
    // re-simulated from the measurement.
    for k in 0..case.horizon {
        let shifted = first.plan.u[(k + 1).min(case.horizon - 1)][0].clamp(2.2, 2.5);
        assert!((rep.plan.u[k][0] - shifted).abs() < 1e-12);
    }
    assert!(rep.plan.defect < 1e-12);
    // With V_r (the switch happens at step 0) the same problem is feasible.
    input.bypass_rate[0] = true;
    let rep = sqp.solve(&input).unwrap();
    assert_eq!(rep.status, SolveStatus::Converged, "{:?}", rep.stats);
    assert!(rep.plan.u.iter().all(|u| u[0] >= 2.2 - 1e-7));
    assert_eq!(sqp.fallbacks(), 1);
    assert_eq!(sqp.calls(), 3);
}

#[test]
fn malformed_input_is_an_error_not_a_fallback() {
    let case = ReactorCase::standard();
    let mut sqp = Sqp::new(case.ocp(), SqpSettings::default());
    let mut input = case.input(&case.x0, case.u_prev, 0);
    input.x0.push(1.0);
    assert!(matches!(
        sqp.solve(&input),
        Err(ProblemError::Dimension { what: "x0", .. })
    ));
    assert_eq!(sqp.calls(), 0);
}

#[test]
fn the_warm_start_handed_to_a_fresh_solver_starts_the_same_solve() {
    // A closed loop's second call: `warm_start` is the shifted plan, and a fresh solver set to
    // that point (`set_initial_point`) takes the same path as the loop's own solver.
    let case = ReactorCase::standard();
    let settings = converged_settings(false);
    let mut looped = Sqp::new(case.ocp(), settings);
    let first = looped.solve(&case.input(&case.x0, case.u_prev, 0)).unwrap();
    assert_eq!(first.status, SolveStatus::Converged);
    let x1 = first.plan.x[1].clone();
    let input = case.input(&x1, first.u0()[0], 1);
    let warm = looped.warm_start(&input).unwrap();
    assert_eq!(warm.x[0], x1);
    for k in 0..case.horizon - 1 {
        assert_eq!(warm.u[k], first.plan.u[k + 1], "stage {k}");
        assert_eq!(warm.x[k + 1], first.plan.x[k + 2], "stage {}", k + 1);
    }
    assert_eq!(warm.u[case.horizon - 1], first.plan.u[case.horizon - 1]);
    // The shifted plan is not the cold guess (inputs held at u_prev).
    assert!(warm.u.iter().any(|u| (u[0] - first.u0()[0]).abs() > 1e-3));

    let mut fresh = Sqp::new(case.ocp(), settings);
    fresh.set_initial_point(&warm).unwrap();
    assert_eq!(fresh.warm_start(&input).unwrap(), warm);
    let from_fresh = fresh.solve(&input).unwrap();
    let from_loop = looped.solve(&input).unwrap();
    assert_eq!(from_fresh.status, SolveStatus::Converged);
    assert_eq!(from_loop.status, SolveStatus::Converged);
    // Same start and the same optimum; only the loop's shifted multipliers differ.
    assert_eq!(from_fresh.stats.merit.0, from_loop.stats.merit.0);
    let rel = ((from_fresh.plan.cost - from_loop.plan.cost) / from_loop.plan.cost).abs();
    assert!(
        rel < 1e-9,
        "{} vs {}",
        from_fresh.plan.cost,
        from_loop.plan.cost
    );
    // Used once: the next call of the fresh solver warm starts from its own plan.
    assert_ne!(fresh.warm_start(&input).unwrap(), warm);

    let mut short = warm.clone();
    short.u.pop();
    assert!(matches!(
        fresh.set_initial_point(&short),
        Err(ProblemError::Dimension { .. })
    ));
}
