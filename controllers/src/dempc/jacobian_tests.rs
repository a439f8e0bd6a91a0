//! The fast agents' stage Jacobians, computed through their own units only
//! ([`plant_model::Plant::derivatives_of`], [`PlantSubsystem::grid_power`]), against the
//! whole-plant evaluation they replace and against central differences.

use decomposition::{Decomposition, NodeKind};
use mpc::derivatives::{jacobian_of, VectorFn};
use mpc::problem::{ContinuousDynamics, DiscreteDynamics, Objective};
use mpc::Rk4;
use mpc::Scalar;
use nalgebra::DMatrix;
use plant_model::index::y::P_SL;
use plant_model::{OperatingPoint, Plant};

use super::fast::{fast_ocp, fast_subsystems, FastObjective};
use super::settings::DempcSettings;
use crate::prediction::{PlantSubsystem, PowerObjective};
use crate::shared::paper_decomposition;

/// A subsystem's right-hand side through the whole plant's evaluation (the path before
/// `derivatives_of`).
struct WholePlant(PlantSubsystem);

impl ContinuousDynamics for WholePlant {
    fn nx(&self) -> usize {
        self.0.states().len()
    }
    fn nu(&self) -> usize {
        self.0.inputs().len()
    }
    fn np(&self) -> usize {
        self.0.np()
    }
    fn rhs<T: Scalar>(&self, x: &[T], u: &[T], p: &[f64], dx: &mut [T]) {
        let ev = self.0.evaluate(x, u, p);
        for (d, &i) in dx.iter_mut().zip(self.0.states()) {
            *d = ev.dx[i];
        }
    }
}

/// `[F(x, u); r(x, u); e(x, u)]` of one stage as a function of `v = [x; u]`: the dynamics, the
/// objective's residuals and its economic term.
struct Stage<'a, D> {
    dynamics: &'a D,
    objective: &'a FastObjective,
    p: &'a [f64],
    nx: usize,
}

impl<D: DiscreteDynamics> VectorFn for Stage<'_, D> {
    fn eval<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        let (x, u) = v.split_at(self.nx);
        let (f, rest) = out.split_at_mut(self.nx);
        self.dynamics.step(x, u, self.p, f);
        let nr = self.objective.n_residuals();
        self.objective.residuals(0, x, u, self.p, &mut rest[..nr]);
        rest[nr] = self.objective.economic(0, x, u, self.p);
    }
}

/// The power objective's `P_sl` through the whole plant's evaluation.
fn whole_plant_power<T: Scalar>(o: &PowerObjective, x: &[T], u: &[T], p: &[f64]) -> T {
    o.model.evaluate(x, u, p).y[P_SL]
}

/// A stage away from the nominal point: the held plant moved, the battery discharging, some
/// storage flow, and the agent's own variables perturbed.
fn stage_point(sub: &PlantSubsystem, op: &OperatingPoint, n_extra: usize) -> (Vec<f64>, Vec<f64>) {
    let (mut x, mut u) = (op.x, op.u);
    u[5] = 0.3;
    u[6] = 5.0;
    x[21] += 0.4;
    x[9] += 0.2;
    x[0] *= 1.01;
    let extra: Vec<f64> = (0..n_extra).map(|i| 0.1 + 0.01 * i as f64).collect();
    let p = sub.stage_params(&x, &u, &op.z, &op.w, &extra).unwrap();
    let mut v: Vec<f64> = sub.own_states(&x);
    v.extend(sub.own_inputs(&u));
    for (i, e) in v.iter_mut().enumerate() {
        *e *= 1.0 + 1e-3 * (i as f64 + 1.0);
    }
    (v, p)
}

fn jacobian(g: &impl VectorFn, v: &[f64], nout: usize) -> (Vec<f64>, DMatrix<f64>) {
    let mut value = vec![0.0; nout];
    let mut jac = DMatrix::zeros(nout, v.len());
    jacobian_of(v, nout, g, &mut value, &mut jac);
    (value, jac)
}

/// The plant, its nominal point, the DEMPC's default settings and the paper's decomposition.
fn paper_dempc() -> (Plant, OperatingPoint, DempcSettings, Decomposition) {
    let plant = Plant::default();
    let op = plant.nominal().unwrap();
    let d = paper_decomposition(&plant).unwrap();
    (plant, op, DempcSettings::default(), d)
}

#[test]
fn fast_agents_jacobians_equal_the_whole_plant_path_and_finite_differences() {
    let (plant, op, settings, d) = paper_dempc();
    let subs = fast_subsystems(&d, &settings).unwrap();
    assert_eq!(subs.len(), 3);
    for sub in &subs {
        let ocp = fast_ocp(&plant, &op, &settings, sub).unwrap();
        let rk4 = &ocp.dynamics;
        let model = rk4.model();
        let whole = Rk4::new(WholePlant(model.clone()), rk4.dt(), rk4.substeps()).unwrap();
        let obj = &ocp.objective;
        let nx = model.states().len();
        let nr = obj.n_residuals();
        let nout = nx + nr + 1;
        let n_extra = model.np() - crate::prediction::P_EXTRA;
        let (v, p) = stage_point(model, &op, n_extra);
        let stage = Stage {
            dynamics: rk4,
            objective: obj,
            p: &p,
            nx,
        };
        let stage_old = Stage {
            dynamics: &whole,
            objective: obj,
            p: &p,
            nx,
        };
        let (value, jac) = jacobian(&stage, &v, nout);
        let (value_old, jac_old) = jacobian(&stage_old, &v, nout);
        // The dynamics through the agent's own units: the whole plant's numbers.
        let scale = jac_old.iter().fold(0.0f64, |m, a| m.max(a.abs()));
        for r in 0..nx {
            assert!((value[r] - value_old[r]).abs() <= 1e-10 * value_old[r].abs().max(1.0));
            for c in 0..v.len() {
                let (a, b) = (jac[(r, c)], jac_old[(r, c)]);
                assert!(
                    (a - b).abs() <= 1e-10 * scale,
                    "{} dF{r}/dv{c}: {a} vs {b}",
                    sub.name
                );
            }
        }
        // The objective's P_sl from the unit powers: the whole plant's, values and gradient.
        let x: Vec<num_dual::DualSVec64<16>> = (0..v.len())
            .map(|i| num_dual::DualSVec64::from_re(v[i]).derivative(i))
            .collect();
        let (xd, ud) = x.split_at(nx);
        let new = obj.power.model.grid_power(xd, ud, &p);
        let old = whole_plant_power(&obj.power, xd, ud, &p);
        assert_eq!(new.re, old.re, "{}", sub.name);
        assert_eq!(new.eps, old.eps, "{}", sub.name);
        // Central differences of every output.
        let mut out_p = vec![0.0; nout];
        let mut out_m = vec![0.0; nout];
        let typical: Vec<f64> = ocp.x_scale.iter().chain(&ocp.u_scale).copied().collect();
        for c in 0..v.len() {
            let h = 1e-6 * typical[c];
            let (mut vp, mut vm) = (v.clone(), v.clone());
            vp[c] += h;
            vm[c] -= h;
            stage.eval(&vp, &mut out_p);
            stage.eval(&vm, &mut out_m);
            for r in 0..nout {
                let fd = (out_p[r] - out_m[r]) / (2.0 * h);
                let row_scale = jac.row(r).iter().fold(1e-8f64, |m, a| m.max(a.abs()));
                assert!(
                    (fd - jac[(r, c)]).abs() <= 1e-5 * row_scale,
                    "{} output {r} by v{c}: AD {} vs FD {fd}",
                    sub.name,
                    jac[(r, c)]
                );
            }
        }
    }
}

/// `stage_terms` (one evaluation for both terms) equals `residuals` and `economic` apart, in
/// numbers and in dual numbers, for `obj` at `(x, u)` (the first `nx` entries of `v`).
fn assert_stage_terms_equal_the_parts<O: Objective>(obj: &O, v: &[f64], nx: usize, p: &[f64]) {
    let nr = obj.n_residuals();
    let vd: Vec<num_dual::DualSVec64<16>> = (0..v.len())
        .map(|i| num_dual::DualSVec64::from_re(v[i]).derivative(i))
        .collect();
    let (x, u) = vd.split_at(nx);
    let mut r_apart = vec![num_dual::DualSVec64::from_re(0.0); nr];
    obj.residuals(0, x, u, p, &mut r_apart);
    let e_apart = obj.economic(0, x, u, p);
    let mut r = r_apart.clone();
    let e = obj.stage_terms(0, x, u, p, &mut r);
    assert_eq!(r, r_apart);
    assert_eq!((e.re, e.eps), (e_apart.re, e_apart.eps));
    let (x, u) = v.split_at(nx);
    let mut r0 = vec![0.0; nr];
    let e0 = obj.stage_terms(0, x, u, p, &mut r0);
    let mut r1 = vec![0.0; nr];
    obj.residuals(0, x, u, p, &mut r1);
    assert_eq!((r0, e0), (r1, obj.economic(0, x, u, p)));
}

#[test]
fn stage_terms_equal_residuals_and_economic_apart() {
    let (plant, op, settings, d) = paper_dempc();
    for sub in &fast_subsystems(&d, &settings).unwrap() {
        let ocp = fast_ocp(&plant, &op, &settings, sub).unwrap();
        let model = ocp.dynamics.model();
        let n_extra = model.np() - crate::prediction::P_EXTRA;
        let (v, p) = stage_point(model, &op, n_extra);
        assert_stage_terms_equal_the_parts(&ocp.objective, &v, model.states().len(), &p);
    }
    // The slow EMPC's objective, whose terms share a steady state of the fast states.
    use super::slow::{slow_ocp, slow_stage_params, SLOW_DATA};
    let slow_states = crate::shared::plant_indices(&d, &d.slow_subsystem().states, NodeKind::State);
    let ocp = slow_ocp(&plant, &op, &slow_states, &settings).unwrap();
    let data: [f64; SLOW_DATA] = std::array::from_fn(|i| 0.05 * i as f64 + 0.1);
    let p = slow_stage_params(&op.x, &op.z, &op.w, &data);
    let mut v: Vec<f64> = slow_states.iter().map(|&i| op.x[i]).collect();
    v.extend(op.u);
    v[slow_states.len() + 6] = 5.0;
    v.push(op.x[22]);
    assert_stage_terms_equal_the_parts(&ocp.objective, &v, slow_states.len(), &p);
}
