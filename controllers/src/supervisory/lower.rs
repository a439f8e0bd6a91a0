//! The lower layer of the supervisory MPC: one decentralized tracking MPC per subsystem
//! (paper section 5.1, Figure 9), each minimizing
//!
//! ```text
//! sum_k ||x_sb,k - x_sb^r(t_k)||^2_Q + ||u_sb,k - u_sb^r(t_k)||^2_R  +  ||x_sb,N - x_sb^r(t_N)||^2_Q
//! ```
//!
//! with `Q`, `R` diagonal, `1 / m_i^2` for the typical magnitude `m_i` of each variable, subject
//! to its own input bounds (`z_r`-scaled, eq. 11f), rate limits (with the `V_r` bypass) and
//! state bounds. The agents do not communicate: the other subsystems' states and inputs in each
//! agent's prediction model are the upper layer's plan, not the other agents' decisions.

use plant_model::variables::INPUTS;
use plant_model::{OperatingPoint, Plant, NU, NW, NX, NZ};

use super::config::SubsystemSpec;
use super::upper::UpperPlan;
use crate::prediction::{rate_limits, PlantSubsystem, TrackingData};
use crate::shared::{input_bounds, own_state_bounds, SLACK_WEIGHT};
use mpc::{Constraints, Objective, Ocp, ProblemError, Rk4, Scalar, StageInput};

/// Least-squares tracking of the subsystem's own states and inputs; stage data: a
/// [`TrackingData`].
#[derive(Debug, Clone)]
pub struct TrackingObjective {
    /// The subsystem's prediction model (for its dimensions and data layout).
    pub model: PlantSubsystem,
    /// Diagonal of `Q`.
    pub q_x: Vec<f64>,
    /// Diagonal of `R`.
    pub q_u: Vec<f64>,
}

impl Objective for TrackingObjective {
    fn n_residuals(&self) -> usize {
        self.q_x.len() + self.q_u.len()
    }
    fn residuals<T: Scalar>(&self, _k: usize, x: &[T], u: &[T], p: &[f64], r: &mut [T]) {
        let nx = self.q_x.len();
        let e = TrackingData::unpack(self.model.extra(p), nx);
        for (i, q) in self.q_x.iter().enumerate() {
            r[i] = (x[i] - e.x_ref[i]) * q.sqrt();
        }
        for (j, q) in self.q_u.iter().enumerate() {
            r[nx + j] = (u[j] - e.u_ref[j]) * q.sqrt();
        }
    }
    fn has_economic(&self) -> bool {
        false
    }
    fn n_terminal_residuals(&self) -> usize {
        self.q_x.len()
    }
    fn terminal_residuals<T: Scalar>(&self, x: &[T], p: &[f64], r: &mut [T]) {
        let e = TrackingData::unpack(self.model.extra(p), self.q_x.len());
        for (i, q) in self.q_x.iter().enumerate() {
            r[i] = (x[i] - e.x_ref[i]) * q.sqrt();
        }
    }
}

/// Settings shared by the lower MPCs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LowerSettings {
    /// Sample time, s (paper: 5).
    pub dt: f64,
    /// Rate limit per sample as a fraction of each input's range.
    pub rate_fraction: f64,
    /// RK4 substeps as a multiple of the subsystem's stability minimum at the nominal point.
    pub substep_factor: usize,
}

impl Default for LowerSettings {
    fn default() -> Self {
        Self {
            dt: 5.0,
            rate_fraction: 0.1,
            substep_factor: 2,
        }
    }
}

/// A lower MPC's problem.
pub type LowerOcp = Ocp<Rk4<PlantSubsystem>, TrackingObjective>;

/// Builds the tracking MPC of one subsystem.
pub fn lower_ocp(
    plant: &Plant,
    op: &OperatingPoint,
    spec: &SubsystemSpec,
    s: &LowerSettings,
) -> Result<LowerOcp, ProblemError> {
    let (nx, nu) = (spec.states.len(), spec.inputs.len());
    let sub = PlantSubsystem::new(
        plant.clone(),
        spec.states.clone(),
        spec.inputs.clone(),
        nx + nu,
    )?;
    let substeps = s.substep_factor.max(1) * sub.rk4_substeps(op, s.dt);
    let mag = plant.typical_magnitudes(op);
    let objective = TrackingObjective {
        model: sub.clone(),
        q_x: spec
            .states
            .iter()
            .map(|&i| 1.0 / (mag[i] * mag[i]))
            .collect(),
        q_u: spec
            .inputs
            .iter()
            .map(|&i| 1.0 / (mag[NX + i] * mag[NX + i]))
            .collect(),
    };
    let u_min: Vec<f64> = spec
        .inputs
        .iter()
        .map(|&i| INPUTS[i].min.min(0.0))
        .collect();
    let u_max: Vec<f64> = spec.inputs.iter().map(|&i| INPUTS[i].max).collect();
    // Own states with table bounds, re-indexed into the subsystem.
    let state_bounds = own_state_bounds(&spec.states, &[]);
    let constraints = Constraints {
        u_min,
        u_max,
        rate_limits: rate_limits(&spec.inputs, s.rate_fraction),
        state_bounds,
        slack_weight: SLACK_WEIGHT,
    };
    sub.into_ocp(s.dt, substeps, objective, spec.horizon, constraints, &mag)
}

/// References and held variables of one lower solve at time `t`: stage `k` at `t + k dt`
/// reads the upper layer's plan (its own prediction at the lower instants, inputs held), the
/// schedule's modes `z_at` and the disturbance forecast `w_at`. The other subsystems' states
/// are held at the measurement `x0` at stage 0 and at the plan after it.
pub fn lower_input(
    ocp: &LowerOcp,
    plan: &UpperPlan,
    t: f64,
    x0: &[f64; NX],
    u_prev: &[f64; NU],
    z_prev: Option<[i32; NZ]>,
    z_at: &dyn Fn(f64) -> [i32; NZ],
    w_at: &dyn Fn(f64) -> [f64; NW],
) -> Result<StageInput, ProblemError> {
    let sub = &ocp.objective.model;
    let dt = ocp.dynamics.dt();
    let n = ocp.horizon;
    let mut params = Vec::with_capacity(n + 1);
    let mut zs = Vec::with_capacity(n + 1);
    for k in 0..=n {
        let tk = t + k as f64 * dt;
        let (x_ref, u_ref, z) = (plan.x_at(tk), plan.u_at(tk), z_at(tk));
        let extra = TrackingData {
            x_ref: &sub.own_states(&x_ref),
            u_ref: &sub.own_inputs(&u_ref),
        }
        .pack();
        let held = if k == 0 { x0 } else { &x_ref };
        params.push(sub.stage_params(held, &u_ref, &z, &w_at(tk), &extra)?);
        zs.push(z);
    }
    let mut input = StageInput::new(sub.own_states(x0), sub.own_inputs(u_prev), params);
    let mut lo = Vec::with_capacity(n);
    let mut hi = Vec::with_capacity(n);
    for k in 0..n {
        let b = input_bounds(&zs[k]);
        lo.push(sub.inputs().iter().map(|&i| b[i][0]).collect());
        hi.push(sub.inputs().iter().map(|&i| b[i][1]).collect());
        let before = if k == 0 { z_prev } else { Some(zs[k - 1]) };
        input.bypass_rate[k] = before != Some(zs[k]);
    }
    input.u_min = Some(lo);
    input.u_max = Some(hi);
    Ok(input)
}

/// Scaled tracking error of a subsystem at one instant: `sqrt(sum ((v - v_ref) / m)^2)` over
/// its own states and inputs, with `m` the typical magnitudes.
pub fn tracking_error(
    spec: &SubsystemSpec,
    mag: &[f64],
    x: &[f64; NX],
    u: &[f64; NU],
    x_ref: &[f64; NX],
    u_ref: &[f64; NU],
) -> f64 {
    let sx = spec
        .states
        .iter()
        .map(|&i| ((x[i] - x_ref[i]) / mag[i]).powi(2));
    let su = spec
        .inputs
        .iter()
        .map(|&i| ((u[i] - u_ref[i]) / mag[NX + i]).powi(2));
    sx.chain(su).sum::<f64>().sqrt()
}
