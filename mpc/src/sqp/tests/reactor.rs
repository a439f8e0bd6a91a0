//! The SQP on a nonlinear economic problem, the reactor: sensitivities, convergence, scaling,
//! and the optimum against CasADi + IPOPT.

use super::super::*;
use crate::derivatives;
use crate::problem::StepOf;
use crate::problem::{Constraints, ContinuousDynamics, RateLimit, StateBound};
use crate::Rk4;
use crate::Scalar;
use nalgebra::DMatrix;

// ---------------------------------------------------------------------------------------------
// A nonlinear economic test problem: an isothermal reactor A -> B with second-order kinetics,
// dilution rate u; cost = tracking of the reactant, minus the price-weighted product outflow, plus
// an input penalty; the product concentration has a soft upper bound; the price is a per-stage
// parameter. tests/mpc/casadi_reference.py writes the same NLP for CasADi + IPOPT.

#[derive(Clone, Copy)]
pub(in crate::sqp) struct Reactor {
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
pub(in crate::sqp) struct ReactorCost {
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

pub(in crate::sqp) struct ReactorCase {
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
    pub(in crate::sqp) fn standard() -> Self {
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

    pub(in crate::sqp) fn price(k: usize) -> f64 {
        1.0 + 0.5 * (k as f64).sin()
    }

    pub(in crate::sqp) fn ocp(&self) -> Ocp<Rk4<Reactor>, ReactorCost> {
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

    pub(in crate::sqp) fn input(&self, x0: &[f64], u_prev: f64, t0: usize) -> StageInput {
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

pub(in crate::sqp) fn converged_settings(dynamics_exact: bool) -> SqpSettings {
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
        let mut sqp = Sqp::new(case.ocp(), converged_settings(exact)).unwrap();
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
        .unwrap()
        .solve(&input)
        .unwrap();
    let scaled_ocp = case.ocp().with_scaling(vec![0.4, 0.3], vec![1.5]).unwrap();
    let scaled = Sqp::new(scaled_ocp, converged_settings(false))
        .unwrap()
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
    let mut sqp = Sqp::new(case.ocp(), converged_settings(true)).unwrap();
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
