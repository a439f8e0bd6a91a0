//! Prediction models for subsystems of the plant, evaluated through
//! [`plant_model::Plant::evaluate`] (the physics is never copied here).
//!
//! A [`PlantSubsystem`] takes a subset of the plant's states and continuous inputs as its own
//! (the agent's `x_fj`, `u_fj` of eq. 9) and reads every other variable from the stage
//! parameters: the full state and input vectors (whose subsystem entries are ignored), the integer
//! inputs and the disturbances. That is how the held slow variables `x_s, u_s`, the other agents'
//! latest trajectories `x_bar, u_bar` and the forecasts `omega` enter eq. (13b).
//!
//! The layout of one stage's parameters `p`, and the structs that pack and unpack them, are in
//! [`stage_data`]. The PV power `p[P_PV]` is [`Plant::pv_power`] of the stage's disturbances,
//! found once when the stage is built rather than at every evaluation of the integrator and
//! its sensitivities.

pub mod example;
pub mod stage_data;

use nalgebra::DMatrix;
use plant_model::{Evaluation, OperatingPoint, Plant, Units, NU, NW, NX, NZ};

use plant_model::index::u::{G_FF, G_FM};
use plant_model::variables::INPUTS;

use mpc::problem::{
    bad_index, Constraints, ContinuousDynamics, Objective, Ocp, ProblemError, RateLimit,
};
use mpc::Rk4;
use mpc::Scalar;

pub use stage_data::{
    EconomicData, HeldPlant, PowerData, PowerStage, TrackingData, HELD_LEN, P_EXTRA, P_PV, P_U,
    P_W, P_X, P_Z,
};

/// The dynamics of a subset of the plant's states under a subset of its inputs.
#[derive(Debug, Clone)]
pub struct PlantSubsystem {
    plant: Plant,
    states: Vec<usize>,
    inputs: Vec<usize>,
    n_extra: usize,
    /// The units that own `states`: the only ones [`ContinuousDynamics::rhs`] evaluates.
    units: Units,
}

impl PlantSubsystem {
    /// A subsystem with the given (0-based) state and input indices of the plant, and `n_extra`
    /// objective parameters appended to each stage's parameters.
    pub fn new(
        plant: Plant,
        states: Vec<usize>,
        inputs: Vec<usize>,
        n_extra: usize,
    ) -> Result<Self, ProblemError> {
        if states.is_empty() || bad_index(states.iter().copied(), NX).is_some() {
            return Err(ProblemError::Invalid {
                what: "subsystem states",
                why: format!("need distinct indices below {NX}, got {states:?}"),
            });
        }
        if inputs.is_empty() || bad_index(inputs.iter().copied(), NU).is_some() {
            return Err(ProblemError::Invalid {
                what: "subsystem inputs",
                why: format!("need distinct indices below {NU}, got {inputs:?}"),
            });
        }
        let units = Units::owning(&states);
        Ok(Self {
            plant,
            states,
            inputs,
            n_extra,
            units,
        })
    }

    /// The multiple-shooting problem of this subsystem under RK4 (`substeps` per sample of
    /// `dt` s) over `horizon` samples, in the typical magnitudes `mag` of its own states and
    /// inputs (`mag` as [`Plant::typical_magnitudes`]: the plant's states, then its inputs).
    ///
    /// # Errors
    /// What [`Rk4::new`], [`Ocp::new`] and [`Ocp::with_scaling`] refuse.
    pub fn into_ocp<O: Objective>(
        self,
        dt: f64,
        substeps: usize,
        objective: O,
        horizon: usize,
        constraints: Constraints,
        mag: &[f64],
    ) -> Result<Ocp<Rk4<PlantSubsystem>, O>, ProblemError> {
        let x_scale = self.states.iter().map(|&i| mag[i]).collect();
        let u_scale = self.inputs.iter().map(|&i| mag[NX + i]).collect();
        Ocp::new(
            Rk4::new(self, dt, substeps)?,
            objective,
            horizon,
            constraints,
        )?
        .with_scaling(x_scale, u_scale)
    }

    /// The plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }
    /// Plant indices of the subsystem's states.
    pub fn states(&self) -> &[usize] {
        &self.states
    }
    /// Plant indices of the subsystem's inputs.
    pub fn inputs(&self) -> &[usize] {
        &self.inputs
    }

    /// Builds one stage's parameters from full plant vectors and the objective data.
    pub fn stage_params(
        &self,
        x: &[f64; NX],
        u: &[f64; NU],
        z: &[i32; NZ],
        w: &[f64; NW],
        extra: &[f64],
    ) -> Result<Vec<f64>, ProblemError> {
        self.stage_params_with_pv(x, u, z, w, self.plant.pv_power(w), extra)
    }

    /// [`Self::stage_params`] with the PV power of `w` already known (`p_pv` must be
    /// [`Plant::pv_power`]`(w)`): for a caller that builds many stages under the same
    /// disturbances.
    pub fn stage_params_with_pv(
        &self,
        x: &[f64; NX],
        u: &[f64; NU],
        z: &[i32; NZ],
        w: &[f64; NW],
        p_pv: f64,
        extra: &[f64],
    ) -> Result<Vec<f64>, ProblemError> {
        if extra.len() != self.n_extra {
            return Err(ProblemError::Dimension {
                what: "subsystem objective parameters",
                expected: self.n_extra,
                got: extra.len(),
            });
        }
        let mut p = Vec::with_capacity(P_EXTRA + self.n_extra);
        HeldPlant::pack(x, u, z, w, &mut p);
        p.push(p_pv);
        p.extend_from_slice(extra);
        Ok(p)
    }

    /// The subsystem's part of a full vector.
    pub fn own_states(&self, x: &[f64; NX]) -> Vec<f64> {
        self.states.iter().map(|&i| x[i]).collect()
    }
    /// The subsystem's part of a full input vector.
    pub fn own_inputs(&self, u: &[f64; NU]) -> Vec<f64> {
        self.inputs.iter().map(|&i| u[i]).collect()
    }

    /// The full state and input vectors with the subsystem's variables taken from `x`, `u` and
    /// all others from `p`.
    fn full<T: Scalar>(&self, x: &[T], u: &[T], p: &[f64]) -> ([T; NX], [T; NU]) {
        let held = HeldPlant::of(p);
        let (x_held, u_held) = (held.x(), held.u());
        let mut xf: [T; NX] = std::array::from_fn(|i| T::from(x_held[i]));
        for (&i, &v) in self.states.iter().zip(x) {
            xf[i] = v;
        }
        let mut uf: [T; NU] = std::array::from_fn(|i| T::from(u_held[i]));
        for (&i, &v) in self.inputs.iter().zip(u) {
            uf[i] = v;
        }
        (xf, uf)
    }

    /// Evaluates the whole plant with the subsystem's variables taken from `x`, `u` and all
    /// others from `p`.
    pub fn evaluate<T: Scalar>(&self, x: &[T], u: &[T], p: &[f64]) -> Evaluation<T> {
        let (xf, uf) = self.full(x, u, p);
        let held = HeldPlant::of(p);
        self.plant
            .evaluate_with_pv(&xf, &uf, &held.z(), &held.w(), p[P_PV])
    }

    /// The grid power `P_sl` (kW) at the subsystem's `x`, `u` and the others' values from `p`:
    /// [`Self::evaluate`]'s `y[P_SL]`, from the unit powers alone.
    pub fn grid_power<T: Scalar>(&self, x: &[T], u: &[T], p: &[f64]) -> T {
        let (xf, uf) = self.full(x, u, p);
        let held = HeldPlant::of(p);
        self.plant
            .grid_power(&xf, &uf, &held.z(), &held.w(), p[P_PV])
    }

    /// The objective data of a stage.
    pub fn extra<'a>(&self, p: &'a [f64]) -> &'a [f64] {
        &p[P_EXTRA..]
    }

    /// Substeps that keep fixed-step RK4 stable over `dt` for the subsystem linearized at `op`:
    /// `h |lambda|_max <= 2.5` (the real-axis stability limit of RK4 is 2.785).
    pub fn rk4_substeps(&self, op: &OperatingPoint, dt: f64) -> usize {
        let j = self.plant.jacobians(op);
        let n = self.states.len();
        let a = DMatrix::from_fn(n, n, |r, c| j.a[(self.states[r], self.states[c])]);
        let rate = a
            .complex_eigenvalues()
            .iter()
            .fold(0.0f64, |m, l| m.max(l.norm()));
        ((dt * rate / 2.5).ceil() as usize).max(1)
    }
}

impl ContinuousDynamics for PlantSubsystem {
    fn nx(&self) -> usize {
        self.states.len()
    }
    fn nu(&self) -> usize {
        self.inputs.len()
    }
    fn np(&self) -> usize {
        P_EXTRA + self.n_extra
    }
    fn rhs<T: Scalar>(&self, x: &[T], u: &[T], p: &[f64], dx: &mut [T]) {
        // Only the subsystem's own units: their derivatives are the whole plant's.
        let (xf, uf) = self.full(x, u, p);
        let held = HeldPlant::of(p);
        let f = self
            .plant
            .derivatives_of(&xf, &uf, &held.z(), &held.w(), self.units);
        for (d, &i) in dx.iter_mut().zip(&self.states) {
            *d = f[i];
        }
    }
}

/// The fast agents' objective of eq. (12) on a [`PlantSubsystem`] (`J_1`, `J_2`, `J_3`; the
/// slack term `J_4` of eq. 12d and the constraints 13g to 13i belong to the coordinator).
///
/// Per stage, with `y_1 = P_sl` (kW) from the plant's output map:
///
/// ```text
/// J_1 = alpha_1 (y_1 - P_target)^2
/// J_2 = -alpha_2 (p_mg w_3 + p_se y_1 + c_cm - p_f (G_ff + G_fm) - p_pn (y_1 - P_target)^2)
/// J_3 = ||x - x_ref||^2_{R_x} + ||u - u_ref||^2_{R_u}
/// ```
///
/// Money terms are in CAD/h: prices in CAD/MWh times kW / 1000, gas in CAD/kg times kg/s * 3600.
/// Objective data per stage: a [`PowerData`] (`P_target = (1 + xi) y_e^b` and
/// `c_cm = p_cm xi_as y_e^b`, CAD/h, constant in the decisions).
#[derive(Debug, Clone)]
pub struct PowerObjective {
    /// The prediction model whose outputs the objective reads.
    pub model: PlantSubsystem,
    /// Weight of the power tracking `alpha_1`, 1/kW^2.
    pub alpha_1: f64,
    /// Weight of the profit `alpha_2`, h/CAD.
    pub alpha_2: f64,
    /// Diagonal of `R_x` (one per subsystem state).
    pub r_x: Vec<f64>,
    /// Diagonal of `R_u` (one per subsystem input).
    pub r_u: Vec<f64>,
}

impl PowerObjective {
    /// Number of objective parameters per stage for `model`.
    pub fn n_extra(nx: usize, nu: usize) -> usize {
        PowerData::len(nx, nu)
    }

    /// The objective data of the stage parameters `p`.
    pub fn data<'a>(&self, p: &'a [f64]) -> PowerData<'a> {
        PowerData::unpack(self.model.extra(p), self.model.states.len())
    }

    fn gas<T: Scalar>(&self, u: &[T], p: &[f64]) -> T {
        // G_ff and G_fm, kg/s: from the decisions where the subsystem owns them.
        let held = HeldPlant::of(p).u();
        let pick =
            |plant_index: usize| match self.model.inputs.iter().position(|&i| i == plant_index) {
                Some(j) => u[j],
                None => T::from(held[plant_index]),
            };
        pick(G_FF) + pick(G_FM)
    }
}

impl PowerObjective {
    /// The residuals at the grid power `y1` (kW) of the stage.
    fn residuals_at<T: Scalar>(&self, y1: T, x: &[T], u: &[T], p: &[f64], r: &mut [T]) {
        let d = self.data(p);
        // alpha_1 (y - P)^2 + alpha_2 p_pn / 1000 (y - P)^2: one residual.
        let weight = self.alpha_1 + self.alpha_2 * d.stage.p_pn / 1000.0;
        r[0] = (y1 - d.stage.p_target) * weight.max(0.0).sqrt();
        let (nx, nu) = (x.len(), u.len());
        for i in 0..nx {
            r[1 + i] = (x[i] - d.x_ref[i]) * self.r_x[i].sqrt();
        }
        for i in 0..nu {
            r[1 + nx + i] = (u[i] - d.u_ref[i]) * self.r_u[i].sqrt();
        }
    }

    /// The economic term at the grid power `y1` (kW) of the stage.
    fn economic_at<T: Scalar>(&self, y1: T, u: &[T], p: &[f64]) -> T {
        let s = self.data(p).stage;
        let p_d = HeldPlant::of(p).p_d();
        let revenue = (y1 * s.p_se + s.p_mg * p_d) / 1000.0 + s.c_cm;
        let fuel = self.gas(u, p) * (s.p_f * 3600.0);
        -(revenue - fuel) * self.alpha_2
    }
}

impl Objective for PowerObjective {
    fn n_residuals(&self) -> usize {
        1 + self.model.states.len() + self.model.inputs.len()
    }
    fn residuals<T: Scalar>(&self, _k: usize, x: &[T], u: &[T], p: &[f64], r: &mut [T]) {
        let y1 = self.model.grid_power(x, u, p);
        self.residuals_at(y1, x, u, p, r);
    }
    fn economic<T: Scalar>(&self, _k: usize, x: &[T], u: &[T], p: &[f64]) -> T {
        let y1 = self.model.grid_power(x, u, p);
        self.economic_at(y1, u, p)
    }
    fn stage_terms<T: Scalar>(&self, _k: usize, x: &[T], u: &[T], p: &[f64], r: &mut [T]) -> T {
        // Both terms read P_sl: one evaluation of the unit powers.
        let y1 = self.model.grid_power(x, u, p);
        self.residuals_at(y1, x, u, p, r);
        self.economic_at(y1, u, p)
    }
}

impl PowerObjective {
    /// The objective data of one stage: prices and instruction, then the references `x_ref`,
    /// `u_ref` of the subsystem's own states and inputs (eq. 12c).
    pub fn stage_data(stage: &PowerStage, x_ref: &[f64], u_ref: &[f64]) -> Vec<f64> {
        PowerData {
            stage: *stage,
            x_ref,
            u_ref,
        }
        .pack()
    }
}

/// What distinguishes one power agent on the plant from another.
#[derive(Debug, Clone, PartialEq)]
pub struct PowerAgentSpec {
    /// Plant indices of the agent's states (from the decomposition).
    pub states: Vec<usize>,
    /// Plant indices of the agent's inputs.
    pub inputs: Vec<usize>,
    /// Sample time, s.
    pub dt: f64,
    /// Horizon `N`.
    pub horizon: usize,
    /// Weight of the power tracking, 1/kW^2.
    pub alpha_1: f64,
    /// Weight of the profit, h/CAD.
    pub alpha_2: f64,
    /// Reference weights relative to the squared typical magnitude of each state and input.
    pub r_x: f64,
    /// As `r_x`, for the inputs.
    pub r_u: f64,
    /// Rate limit per sample as a fraction of each input's range.
    pub rate_fraction: f64,
    /// RK4 substeps per sample as a multiple of the stability minimum at the operating point.
    pub substep_factor: usize,
}

/// Rate limits `|u_j,k - u_j,k-1| <= fraction (u_max - u_min)` (eq. 11g) for the plant inputs
/// `inputs`, indexed by their position in that list.
pub fn rate_limits(inputs: &[usize], fraction: f64) -> Vec<RateLimit> {
    inputs
        .iter()
        .enumerate()
        .map(|(j, &i)| {
            let span = fraction * (INPUTS[i].max - INPUTS[i].min);
            RateLimit {
                index: j,
                min: -span,
                max: span,
            }
        })
        .collect()
}

/// Builds the optimal control problem of a power agent: the subsystem's prediction model
/// (RK4 over `dt`), the objective of eq. (12), the input bounds of the plant's variable table
/// (eq. 13d), rate limits (eq. 13e); weights scaled by the typical magnitudes at `op`.
pub fn power_agent(
    plant: &Plant,
    op: &OperatingPoint,
    spec: &PowerAgentSpec,
) -> Result<Ocp<Rk4<PlantSubsystem>, PowerObjective>, ProblemError> {
    let (nx, nu) = (spec.states.len(), spec.inputs.len());
    let sub = PlantSubsystem::new(
        plant.clone(),
        spec.states.clone(),
        spec.inputs.clone(),
        PowerObjective::n_extra(nx, nu),
    )?;
    let substeps = spec.substep_factor.max(1) * sub.rk4_substeps(op, spec.dt);
    let mag = plant.typical_magnitudes(op);
    let objective = PowerObjective {
        model: sub.clone(),
        alpha_1: spec.alpha_1,
        alpha_2: spec.alpha_2,
        r_x: spec
            .states
            .iter()
            .map(|&i| spec.r_x / (mag[i] * mag[i]))
            .collect(),
        r_u: spec
            .inputs
            .iter()
            .map(|&i| spec.r_u / (mag[NX + i] * mag[NX + i]))
            .collect(),
    };
    let u_min: Vec<f64> = spec.inputs.iter().map(|&i| INPUTS[i].min).collect();
    let u_max: Vec<f64> = spec.inputs.iter().map(|&i| INPUTS[i].max).collect();
    let rate_limits = rate_limits(&spec.inputs, spec.rate_fraction);
    let constraints = Constraints {
        u_min,
        u_max,
        rate_limits,
        state_bounds: Vec::new(),
        slack_weight: crate::shared::SLACK_WEIGHT,
    };
    sub.into_ocp(
        spec.dt,
        substeps,
        objective,
        spec.horizon,
        constraints,
        &mag,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use mpc::problem::StageInput;
    use mpc::sqp::{SolveStatus, Sqp, SqpSettings};
    use mpc::Rk4;

    use example::{INPUTS as F1_INPUTS, STATES as F1_STATES};

    #[test]
    fn subsystem_right_hand_side_is_the_plants() {
        let plant = Plant::default();
        let op = plant.nominal().unwrap();
        let sub =
            PlantSubsystem::new(plant.clone(), F1_STATES.to_vec(), F1_INPUTS.to_vec(), 0).unwrap();
        // Perturb the subsystem's own variables and some of the others (held in the parameters).
        let mut x = op.x;
        let mut u = op.u;
        x[0] *= 1.01;
        x[17] += 0.5;
        x[9] += 0.3; // not in the subsystem: enters through the parameters
        u[6] = 5.0;
        u[3] *= 0.9;
        let p = sub.stage_params(&x, &u, &op.z, &op.w, &[]).unwrap();
        let mut dx = vec![0.0; 7];
        sub.rhs(&sub.own_states(&x), &sub.own_inputs(&u), &p, &mut dx);
        let full = plant.derivatives(&x, &u, &op.z, &op.w).unwrap();
        for (j, &i) in F1_STATES.iter().enumerate() {
            assert_eq!(dx[j], full[i], "state {i}");
        }
        assert!(PlantSubsystem::new(plant, vec![0, 0], vec![0], 0).is_err());
    }

    fn fast_agent_1(n: usize) -> (Sqp<Rk4<PlantSubsystem>, PowerObjective>, StageInput, f64) {
        let plant = Plant::default();
        let op = plant.nominal().unwrap();
        let ocp = power_agent(&plant, &op, &example::spec(n)).unwrap();
        let sub = &ocp.objective.model;
        let stage = example::power_step(&plant, &op, 0.0).unwrap();
        let p = example::stage_params(sub, &op, &stage).unwrap();
        let input = StageInput::new(sub.own_states(&op.x), sub.own_inputs(&op.u), vec![p; n + 1]);
        (
            Sqp::new(ocp, SqpSettings::default()).unwrap(),
            input,
            stage.p_target,
        )
    }

    #[test]
    fn fast_agent_on_the_plant_tracks_a_power_step() {
        let (mut sqp, input, target) = fast_agent_1(10);
        let rep = sqp.solve(&input).unwrap();
        eprintln!(
            "fast agent 1 (7 states, 2 inputs, N = 10): {:?}, {} SQP iterations, {} QP iterations, \
             {:.2} ms total ({:.2} ms QP, {:.2} ms linearization)",
            rep.status,
            rep.stats.sqp_iterations,
            rep.stats.qp_iterations,
            1e3 * rep.stats.total_time,
            1e3 * rep.stats.qp_time,
            1e3 * rep.stats.linearize_time
        );
        assert_eq!(rep.status, SolveStatus::Converged, "{:?}", rep.stats);
        for (a, b) in &rep.stats.merit_steps {
            assert!(b <= a);
        }
        // The planned power reaches the new instruction within 1 % by the end of the horizon.
        let obj = &sqp.ocp().objective;
        let n = sqp.ocp().horizon;
        let y_end = obj
            .model
            .evaluate(&rep.plan.x[n - 1], &rep.plan.u[n - 1], &input.params[n - 1])
            .y[0];
        assert!(
            (y_end - target).abs() < 0.01 * target,
            "P_sl {y_end} vs target {target}"
        );
    }
}
