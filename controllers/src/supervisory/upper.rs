//! The upper layer of the supervisory MPC: a real-time economic MPC over the whole plant
//! (paper section 5.1, Figure 9), minimizing the global objective of eq. (5) with the day-ahead
//! storage references (the `J_4` of eq. 10d), as P1's slow EMPC sees them.
//!
//! Decisions per stage: the 7 continuous inputs and the building set-point `y_sp,t` (degC),
//! bounded by the comfort band (eq. 11i); the integer inputs `z` come from the day-ahead
//! schedule. The prediction model is the whole plant ([`PlantSubsystem`] over all 23 states and
//! 7 inputs) under RK4. Per stage `k` (sample `dt`, 60 s):
//!
//! ```text
//! J_1 = alpha_1 (P_sl - (1 + xi) y_e^b)^2                                 (eq. 5a)
//! J_2 = alpha_2 (t_br - y_sp,t)^2                                         (eq. 5b)
//! J_3 = -alpha_3 (p_mg w_3 + p_se P_sl + p_cm |xi| y_e^b - p_f (G_ff + G_fm)
//!                 - p_pn (P_sl - (1 + xi) y_e^b)^2)                       (eq. 5c, CAD/h)
//! J_4 = w_soc (C_soc - C_soc^d)^2 + w_sot (C_sot - C_sot^d)^2             (eq. 10d)
//! J_5 = sum_i r_u,i (u_i - u_i^d)^2                                       (regularization)
//! ```
//!
//! `J_5` is a small pull toward the day-ahead plan's inputs `u^d` that the paper does not write:
//! without it, inputs that the economic terms do not price (flows that only shift where the
//! cooling comes from) are undetermined and the real-time iteration wanders. Its weight is
//! 1e-3 per squared typical magnitude, far below the other terms.

use plant_model::index::x::{C_SOC, C_SOT, T_BR};
use plant_model::variables::INPUTS;
use plant_model::{Integrator, ModelError, OperatingPoint, Plant, NU, NW, NX, NZ};

use scenario::Scenario;

use crate::prediction::{rate_limits, EconomicData, HeldPlant, PlantSubsystem};
use crate::shared::{bounded_states, input_bounds, power_stage, ECONOMIC_WEIGHTS, SLACK_WEIGHT};
use mpc::{Constraints, ContinuousDynamics, Objective, Ocp, ProblemError, Rk4, Scalar, StageInput};
use schedule::Schedule;

/// Index of the set-point decision `y_sp,t` in the upper layer's input vector.
pub const Y_SP: usize = NU;

/// The whole plant with the building set-point as an eighth decision (it enters only the
/// objective, not the dynamics).
#[derive(Debug, Clone)]
pub struct UpperModel {
    /// The whole-plant prediction model.
    pub plant: PlantSubsystem,
}

impl UpperModel {
    /// All states and inputs of `plant`, with the upper layer's objective data per stage.
    pub fn new(plant: Plant) -> Result<Self, ProblemError> {
        Ok(Self {
            plant: PlantSubsystem::new(
                plant,
                (0..NX).collect(),
                (0..NU).collect(),
                EconomicData::LEN,
            )?,
        })
    }
}

impl ContinuousDynamics for UpperModel {
    fn nx(&self) -> usize {
        NX
    }
    fn nu(&self) -> usize {
        NU + 1
    }
    fn np(&self) -> usize {
        self.plant.np()
    }
    fn rhs<T: Scalar>(&self, x: &[T], u: &[T], p: &[f64], dx: &mut [T]) {
        self.plant.rhs(x, &u[..NU], p, dx);
    }
    /// The plant's ([`plant_model::pattern::derivative_pattern`]); the set-point enters no
    /// derivative. Its 12 groups of columns take three passes of four where the 31 columns
    /// take eight ([`mpc::Rk4::compresses`]).
    fn jacobian_pattern(&self) -> Option<Vec<Vec<usize>>> {
        Some(plant_model::pattern::derivative_pattern())
    }
}

/// Weights of the upper layer's objective.
#[derive(Debug, Clone, PartialEq)]
pub struct UpperWeights {
    /// `alpha_1`, 1/kW^2.
    pub alpha_1: f64,
    /// `alpha_2`, 1/K^2.
    pub alpha_2: f64,
    /// `alpha_3`, h/CAD.
    pub alpha_3: f64,
    /// Weight of the C_soc reference tracking.
    pub w_soc: f64,
    /// Weight of the C_sot reference tracking.
    pub w_sot: f64,
    /// Diagonal `r_u` of the pull toward the day-ahead inputs (one per plant input).
    pub r_u: Vec<f64>,
}

/// The objective above. Stage data: an [`EconomicData`].
#[derive(Debug, Clone)]
pub struct UpperObjective {
    /// The model the outputs are read from.
    pub model: PlantSubsystem,
    /// Weights.
    pub weights: UpperWeights,
}

impl UpperObjective {
    /// The residuals of a stage at its grid power `p_sl`.
    fn residuals_at<T: Scalar>(&self, p_sl: T, x: &[T], u: &[T], p: &[f64], r: &mut [T]) {
        let w = &self.weights;
        let e = EconomicData::unpack(self.model.extra(p));
        // alpha_1 (P_sl - P)^2 and alpha_3 p_pn / 1000 (P_sl - P)^2 in one residual.
        let weight = (w.alpha_1 + w.alpha_3 * e.stage.p_pn / 1000.0).max(0.0);
        r[0] = (p_sl - e.stage.p_target) * weight.sqrt();
        r[1] = (x[T_BR] - u[Y_SP]) * w.alpha_2.sqrt();
        r[2] = (x[C_SOC] - e.soc_ref) * w.w_soc.sqrt();
        r[3] = (x[C_SOT] - e.sot_ref) * w.w_sot.sqrt();
        for i in 0..NU {
            r[4 + i] = (u[i] - e.u_day[i]) * w.r_u[i].sqrt();
        }
    }

    /// The economic term of a stage at its grid power `p_sl`.
    fn economic_at<T: Scalar>(&self, p_sl: T, u: &[T], p: &[f64]) -> T {
        let e = EconomicData::unpack(self.model.extra(p)).stage;
        let (p_se, p_mg, p_f, c_cm) = (e.p_se, e.p_mg, e.p_f, e.c_cm);
        let w3 = HeldPlant::of(p).p_d();
        let revenue = (p_sl * p_se + p_mg * w3) / 1000.0 + c_cm;
        let fuel = (u[0] + u[1]) * (p_f * 3600.0);
        -(revenue - fuel) * self.weights.alpha_3
    }
}

impl Objective for UpperObjective {
    fn n_residuals(&self) -> usize {
        4 + NU
    }
    fn residuals<T: Scalar>(&self, _k: usize, x: &[T], u: &[T], p: &[f64], r: &mut [T]) {
        let p_sl = self.model.grid_power(x, &u[..NU], p);
        self.residuals_at(p_sl, x, u, p, r);
    }
    fn economic<T: Scalar>(&self, _k: usize, x: &[T], u: &[T], p: &[f64]) -> T {
        let p_sl = self.model.grid_power(x, &u[..NU], p);
        self.economic_at(p_sl, u, p)
    }
    fn stage_terms<T: Scalar>(&self, _k: usize, x: &[T], u: &[T], p: &[f64], r: &mut [T]) -> T {
        // Both terms read P_sl: one evaluation of the unit powers.
        let p_sl = self.model.grid_power(x, &u[..NU], p);
        self.residuals_at(p_sl, x, u, p, r);
        self.economic_at(p_sl, u, p)
    }
    fn n_terminal_residuals(&self) -> usize {
        2
    }
    fn terminal_residuals<T: Scalar>(&self, x: &[T], p: &[f64], r: &mut [T]) {
        let e = EconomicData::unpack(self.model.extra(p));
        r[0] = (x[C_SOC] - e.soc_ref) * self.weights.w_soc.sqrt();
        r[1] = (x[C_SOT] - e.sot_ref) * self.weights.w_sot.sqrt();
    }
}

/// Settings of the upper layer.
#[derive(Debug, Clone, PartialEq)]
pub struct UpperSettings {
    /// Sample time, s (paper: 60).
    pub dt: f64,
    /// Horizon (paper: 12).
    pub horizon: usize,
    /// `alpha_1`, 1/kW^2.
    pub alpha_1: f64,
    /// `alpha_2`, 1/K^2.
    pub alpha_2: f64,
    /// `alpha_3`, h/CAD.
    pub alpha_3: f64,
    /// Storage reference weights (per squared unit of C_soc, C_sot).
    pub w_storage: f64,
    /// Weight of the pull toward the day-ahead inputs, per squared typical magnitude.
    pub r_day_ahead: f64,
    /// Rate limit per sample as a fraction of each input's range.
    pub rate_fraction: f64,
    /// RK4 substeps as a multiple of the stability minimum of the whole plant at the nominal
    /// point.
    pub substep_factor: usize,
}

impl Default for UpperSettings {
    /// The paper's sample time and horizon, and the weights of the global objective that P1's
    /// slow EMPC optimizes too ([`ECONOMIC_WEIGHTS`]): P2 to P4 are compared with P1 on the
    /// same objective (eq. 5).
    fn default() -> Self {
        let [alpha_1, alpha_2, alpha_3] = ECONOMIC_WEIGHTS.alpha;
        Self {
            dt: 60.0,
            horizon: 12,
            alpha_1,
            alpha_2,
            alpha_3,
            w_storage: ECONOMIC_WEIGHTS.r_storage[0],
            r_day_ahead: 1e-3,
            rate_fraction: 0.5,
            substep_factor: 1,
        }
    }
}

/// The upper layer's optimal control problem.
pub type UpperOcp = Ocp<Rk4<UpperModel>, UpperObjective>;

/// Bounds of the set-point decision when no per-stage band is given, degC (the per-stage bounds
/// of every solve are the comfort band).
const Y_SP_NOMINAL: [f64; 2] = [10.0, 40.0];

/// Builds the upper layer's problem: whole-plant RK4 model over `dt`, the objective above,
/// input bounds of the variable table (the per-stage `z_r` scaling is set per solve), rate
/// limits, soft bounds on the states the variable table bounds (except t_br, which J_2 and the
/// comfort band govern).
pub fn upper_ocp(
    plant: &Plant,
    op: &OperatingPoint,
    s: &UpperSettings,
) -> Result<UpperOcp, ProblemError> {
    let model = UpperModel::new(plant.clone())?;
    let substeps = s.substep_factor.max(1) * model.plant.rk4_substeps(op, s.dt);
    let mag = plant.typical_magnitudes(op);
    let objective = UpperObjective {
        model: model.plant.clone(),
        weights: UpperWeights {
            alpha_1: s.alpha_1,
            alpha_2: s.alpha_2,
            alpha_3: s.alpha_3,
            w_soc: s.w_storage,
            w_sot: s.w_storage,
            r_u: (0..NU)
                .map(|i| s.r_day_ahead / (mag[NX + i] * mag[NX + i]))
                .collect(),
        },
    };
    let mut u_min: Vec<f64> = INPUTS.iter().map(|v| v.min.min(0.0)).collect();
    let mut u_max: Vec<f64> = INPUTS.iter().map(|v| v.max).collect();
    u_min.push(Y_SP_NOMINAL[0]);
    u_max.push(Y_SP_NOMINAL[1]);
    let all: Vec<usize> = (0..NU).collect();
    let constraints = Constraints {
        u_min,
        u_max,
        rate_limits: rate_limits(&all, s.rate_fraction),
        state_bounds: bounded_states(&[T_BR]),
        slack_weight: SLACK_WEIGHT,
    };
    // Typical magnitudes at the nominal point; 1 K for y_sp.
    let mut u_scale: Vec<f64> = (0..NU).map(|i| mag[NX + i]).collect();
    u_scale.push(1.0);
    Ocp::new(
        Rk4::new(model, s.dt, substeps)?,
        objective,
        s.horizon,
        constraints,
    )?
    .with_scaling(mag[..NX].to_vec(), u_scale)
}

/// The upper layer's plan on its own time grid: `x_k` at `t0 + k dt` (`N + 1` points), inputs
/// held over `[t0 + k dt, t0 + (k + 1) dt)`.
#[derive(Debug, Clone, PartialEq)]
pub struct UpperPlan {
    /// Time of the first point, s.
    pub t0: f64,
    /// Sample time, s.
    pub dt: f64,
    /// Planned states.
    pub x: Vec<[f64; NX]>,
    /// Planned inputs.
    pub u: Vec<[f64; NU]>,
    /// Planned building set-points, degC.
    pub y_sp: Vec<f64>,
    /// The plan's own prediction every `fine_dt` s from `t0` ([`UpperPlan::refine`]); empty
    /// until refined.
    pub fine: Vec<[f64; NX]>,
    /// Step of `fine`, s.
    pub fine_dt: f64,
}

impl UpperPlan {
    fn position(&self, t: f64) -> (usize, f64) {
        let s = ((t - self.t0) / self.dt).max(0.0);
        let k = (s.floor() as usize).min(self.u.len() - 1);
        (k, (s - k as f64).min(1.0))
    }

    /// The state reference at `t`: the refined prediction where there is one (exact at its
    /// instants, linear between them), else linear between the plan's points; held after the
    /// last point.
    pub fn x_at(&self, t: f64) -> [f64; NX] {
        let (points, step) = if self.fine.len() > 1 {
            (&self.fine, self.fine_dt)
        } else {
            (&self.x, self.dt)
        };
        let s = ((t - self.t0) / step).max(0.0);
        let k = (s.floor() as usize).min(points.len() - 2);
        let f = (s - k as f64).min(1.0);
        let (a, b) = (&points[k], &points[k + 1]);
        // Exact at the points (the blend would round at the last one).
        if f >= 1.0 {
            return *b;
        }
        std::array::from_fn(|i| a[i] + f * (b[i] - a[i]))
    }

    /// Fills [`UpperPlan::fine`]: over each stage interval, the plant integrated from the
    /// planned state under the planned input, the stage's modes and predicted disturbances,
    /// read every `step` s (a divisor of `dt`). The lower layer tracks these states at its own
    /// instants, so that its state and input references are one trajectory of the plant
    /// (states interpolated linearly across the 60 s interval while the input is held are not).
    pub fn refine(
        &mut self,
        plant: &Plant,
        integrator: &mut Integrator,
        stages: &[UpperStage],
        step: f64,
    ) -> Result<(), ModelError> {
        let per = (self.dt / step).round().max(1.0) as usize;
        let mut fine = Vec::with_capacity(self.u.len() * per + 1);
        for (k, u) in self.u.iter().enumerate() {
            let s = &stages[k];
            let mut x = self.x[k];
            fine.push(x);
            for j in 1..per {
                let t = self.t0 + k as f64 * self.dt + (j - 1) as f64 * step;
                integrator.integrate(plant, &mut x, u, &s.z, &s.w, t, t + step)?;
                fine.push(x);
            }
        }
        fine.push(self.x[self.u.len()]);
        self.fine = fine;
        self.fine_dt = self.dt / per as f64;
        Ok(())
    }

    /// The input reference at `t`: the plan's input of the interval holding `t`.
    pub fn u_at(&self, t: f64) -> [f64; NU] {
        self.u[self.position(t).0]
    }

    /// The set-point of the interval holding `t`, degC.
    pub fn y_sp_at(&self, t: f64) -> f64 {
        self.y_sp[self.position(t).0]
    }
}

/// Converts a solver plan of the upper problem into an [`UpperPlan`].
pub fn to_plan(t0: f64, dt: f64, x: &[Vec<f64>], u: &[Vec<f64>]) -> UpperPlan {
    UpperPlan {
        t0,
        dt,
        x: x.iter().map(|v| std::array::from_fn(|i| v[i])).collect(),
        u: u.iter().map(|v| std::array::from_fn(|i| v[i])).collect(),
        y_sp: u.iter().map(|v| v[Y_SP]).collect(),
        fine: Vec::new(),
        fine_dt: dt,
    }
}

/// What one stage of the upper problem needs from the scenario and the schedule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UpperStage {
    /// Integer inputs.
    pub z: [i32; NZ],
    /// Disturbance forecast.
    pub w: [f64; NW],
    /// Objective data: prices, instruction, storage references and day-ahead inputs.
    pub data: EconomicData,
    /// Comfort band `[lo, hi]`, degC.
    pub band: [f64; 2],
}

impl UpperStage {
    /// The stage at time `t` (s since 00:00) with the predicted disturbances `w` and regulation
    /// factor `xi`: modes, storage references and inputs from the day-ahead `schedule`, prices
    /// and comfort band from `scenario`.
    pub fn new(scenario: &Scenario, schedule: &Schedule, t: f64, w: [f64; NW], xi: f64) -> Self {
        Self {
            z: schedule.z_at(t),
            w,
            data: EconomicData {
                stage: power_stage(scenario, schedule.baseline_at(t), t, xi),
                soc_ref: schedule.soc_ref_at(t),
                sot_ref: schedule.sot_ref_at(t),
                u_day: schedule.inputs_at(t),
            },
            band: scenario.comfort.band(t),
        }
    }
}

/// The data of one solve: `stages` has `N + 1` entries (stage `N` for the terminal terms),
/// `x0` the measurement, `u_prev` the full input applied last and `z_prev` its modes (`None`
/// on the first call: the first rate limit is then released, since what was applied before is
/// unknown).
pub fn upper_input(
    model: &UpperModel,
    stages: &[UpperStage],
    x0: &[f64; NX],
    u_prev: &[f64; NU],
    z_prev: Option<[i32; NZ]>,
) -> Result<StageInput, ProblemError> {
    let n = stages.len() - 1;
    let params = stages
        .iter()
        .map(|s| {
            model
                .plant
                .stage_params(x0, u_prev, &s.z, &s.w, &s.data.pack())
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut u_prev_full = u_prev.to_vec();
    u_prev_full.push(stages[0].band[1]);
    let mut input = StageInput::new(x0.to_vec(), u_prev_full, params);
    let mut lo = Vec::with_capacity(n);
    let mut hi = Vec::with_capacity(n);
    for (k, s) in stages[..n].iter().enumerate() {
        let b = input_bounds(&s.z);
        let mut l: Vec<f64> = b.iter().map(|v| v[0]).collect();
        let mut h: Vec<f64> = b.iter().map(|v| v[1]).collect();
        l.push(s.band[0]);
        h.push(s.band[1]);
        lo.push(l);
        hi.push(h);
        let before = if k == 0 {
            z_prev
        } else {
            Some(stages[k - 1].z)
        };
        input.bypass_rate[k] = before != Some(s.z);
    }
    input.u_min = Some(lo);
    input.u_max = Some(hi);
    Ok(input)
}
