//! The Hessian's regularization per squared typical magnitude
//! ([`HessianOptions::scaled_regularization`]) on the reactor written in units 1e5 times smaller
//! (its concentrations near 3e4, as the plant's heat contents are near 3e5): the regularization
//! each variable gets, and the same plans as per unit squared.

use super::super::*;
use super::reactor::{converged_settings, Reactor, ReactorCase, ReactorCost};
use crate::problem::ContinuousDynamics;
use crate::Rk4;
use crate::Scalar;

/// Units of the concentrations: 1e5 per unit of the reactor's own.
const UNITS: f64 = 1e5;

/// The reactor's dynamics in [`UNITS`].
#[derive(Clone, Copy)]
struct InUnits(Reactor);

impl ContinuousDynamics for InUnits {
    fn nx(&self) -> usize {
        2
    }
    fn nu(&self) -> usize {
        1
    }
    fn np(&self) -> usize {
        1
    }
    fn rhs<T: Scalar>(&self, x: &[T], u: &[T], p: &[f64], dx: &mut [T]) {
        let own = [x[0] * (1.0 / UNITS), x[1] * (1.0 / UNITS)];
        self.0.rhs(&own, u, p, dx);
        dx.iter_mut().for_each(|d| *d *= UNITS);
    }
}

/// The reactor's costs of the states in [`UNITS`].
#[derive(Clone, Copy)]
struct CostInUnits(ReactorCost);

fn own<T: Scalar>(x: &[T]) -> [T; 2] {
    [x[0] * (1.0 / UNITS), x[1] * (1.0 / UNITS)]
}

impl Objective for CostInUnits {
    fn n_residuals(&self) -> usize {
        1
    }
    fn residuals<T: Scalar>(&self, k: usize, x: &[T], u: &[T], p: &[f64], r: &mut [T]) {
        self.0.residuals(k, &own(x), u, p, r);
    }
    fn economic<T: Scalar>(&self, k: usize, x: &[T], u: &[T], p: &[f64]) -> T {
        self.0.economic(k, &own(x), u, p)
    }
    fn n_terminal_residuals(&self) -> usize {
        1
    }
    fn terminal_residuals<T: Scalar>(&self, x: &[T], p: &[f64], r: &mut [T]) {
        self.0.terminal_residuals(&own(x), p, r);
    }
}

/// The reactor's problem in [`UNITS`], in its typical magnitudes.
fn ocp_in_units(case: &ReactorCase) -> Ocp<Rk4<InUnits>, CostInUnits> {
    let mut constraints = case.ocp().constraints.clone();
    constraints.state_bounds[0].max *= UNITS;
    // A slack in the same units costs the same.
    constraints.slack_weight /= UNITS;
    Ocp::new(
        Rk4::new(InUnits(case.reactor), case.dt, case.substeps).unwrap(),
        CostInUnits(case.cost),
        case.horizon,
        constraints,
    )
    .unwrap()
    .with_scaling(X_SCALE.map(|s| s * UNITS).to_vec(), vec![U_SCALE])
    .unwrap()
}

/// Typical magnitudes of the reactor's states (in its own units) and input.
const X_SCALE: [f64; 2] = [0.4, 0.3];
const U_SCALE: f64 = 1.5;

/// The converged settings with the regularization per unit squared or per squared magnitude.
fn settings(scaled: bool) -> SqpSettings {
    let base = converged_settings(false);
    SqpSettings {
        hessian: HessianOptions {
            scaled_regularization: scaled,
            ..base.hessian
        },
        ..base
    }
}

/// The reactor's closed loop of `steps` samples in [`UNITS`] (the model is the plant): the
/// first plan's cost, the inputs applied, and the SQP iterations of every sample.
fn closed_loop_in_units(scaled: bool, steps: usize) -> (f64, Vec<f64>, Vec<usize>) {
    let case = ReactorCase::standard();
    let ocp = ocp_in_units(&case);
    let mut sqp = Sqp::new(ocp.clone(), settings(scaled)).unwrap();
    let mut x: Vec<f64> = case.x0.iter().map(|x| x * UNITS).collect();
    let mut u_prev = case.u_prev;
    let (mut first_cost, mut inputs, mut iterations) = (0.0, Vec::new(), Vec::new());
    for t in 0..steps {
        let rep = sqp.solve(&case.input(&x, u_prev, t)).unwrap();
        assert_eq!(
            rep.status,
            SolveStatus::Converged,
            "step {t}: {:?}",
            rep.stats
        );
        if t == 0 {
            first_cost = rep.plan.cost;
        }
        iterations.push(rep.stats.sqp_iterations);
        let u = rep.u0().to_vec();
        inputs.push(u[0]);
        let mut xn = vec![0.0; 2];
        ocp.dynamics.step(&x, &u, &[ReactorCase::price(t)], &mut xn);
        x = xn;
        u_prev = u[0];
    }
    (first_cost, inputs, iterations)
}

#[test]
fn the_regularization_per_squared_magnitude_is_its_value_over_each_scale_squared() {
    // The first QP of the same call, with either regularization: the Hessians differ on the
    // diagonal of the states and inputs by `reg - reg / s^2`, nowhere else.
    let case = ReactorCase::standard();
    let x0: Vec<f64> = case.x0.iter().map(|x| x * UNITS).collect();
    let input = case.input(&x0, case.u_prev, 0);
    let first_qp = |scaled: bool| {
        let once = SqpSettings {
            max_iter: 1,
            ..settings(scaled)
        };
        let mut sqp = Sqp::new(ocp_in_units(&case), once).unwrap();
        sqp.solve(&input).unwrap();
        sqp.last_qp().expect("a QP was assembled").p.to_dense()
    };
    let (per_unit, per_magnitude) = (first_qp(false), first_qp(true));
    let reg = HessianOptions::default().regularization;
    let scales: Vec<f64> = X_SCALE.iter().map(|s| s * UNITS).chain([U_SCALE]).collect();
    let n_states_inputs = case.horizon * 3 + 2;
    for (i, (a, b)) in per_unit.iter().zip(&per_magnitude).enumerate() {
        for (j, (pa, pb)) in a.iter().zip(b).enumerate() {
            let want = if i == j && i < n_states_inputs {
                let s = scales[i % 3];
                reg - reg / (s * s)
            } else {
                0.0
            };
            assert!(
                (pa - pb - want).abs() <= 1e-12 * (1.0 + pa.abs()),
                "P[{i}][{j}]: {pa} - {pb} != {want}"
            );
        }
    }
}

#[test]
fn the_regularization_per_squared_magnitude_reaches_the_same_plans() {
    let steps = 20;
    let (cost_unit, u_unit, it_unit) = closed_loop_in_units(false, steps);
    let (cost_scaled, u_scaled, it_scaled) = closed_loop_in_units(true, steps);
    let case = ReactorCase::standard();
    let own = Sqp::new(case.ocp(), converged_settings(false))
        .unwrap()
        .solve(&case.input(&case.x0, case.u_prev, 0))
        .unwrap();
    // On the reactor the proximal term of 1e-8 per unit squared (1e2 per squared magnitude on
    // the states, above the tracking's curvature) helps: the SQP iterations are figures here,
    // not a claim (the upper layer's are in the commit that made the setting).
    eprintln!("iterations per unit squared {it_unit:?}, per squared magnitude {it_scaled:?}");
    for cost in [cost_unit, cost_scaled] {
        let rel = ((cost - own.plan.cost) / own.plan.cost).abs();
        assert!(rel < 1e-8, "{cost} vs {}", own.plan.cost);
    }
    for (a, b) in u_unit.iter().zip(&u_scaled) {
        assert!((a - b).abs() < 1e-6, "{a} vs {b}");
    }
}
