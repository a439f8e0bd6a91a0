//! Export of an economic MPC instance as a self-contained JSON document, so that another solver
//! stack (the paper's CasADi + IPOPT, `tests/bench/casadi_ipopt.py`) can rebuild the identical
//! nonlinear program and solve it from the same initial guess.
//!
//! An [`Instance`] is the NLP of one solve call of an [`Ocp`] whose prediction model is an
//! [`ExportModel`]: the [`Rk4`] of a [`PlantSubsystem`] (the fast agents' models of eq. 9,
//! eq. 13), of the supervisory upper layer's [`UpperModel`] (the whole plant, section 5.1), or
//! the slow EMPC's [`SlowModel`] (slow states by RK4, fast states at steady state, eq. 11):
//!
//! - the prediction model *by reference*: the plant's equations are those of `ies.fmu`
//!   (Model Exchange), which wraps the very `plant_model::Plant::evaluate` the engine
//!   differentiates; the instance gives the model's state and input index sets, the held
//!   full-plant vectors, integer inputs and disturbances of every stage, the sample time and the
//!   RK4 substeps ([`Model`]). A consumer integrates only the model's states, each stage with
//!   the other variables held at that stage's vectors;
//! - auxiliary decisions (the building set-point `y_sp,t` of eqs. 5b and 10b): appended to each
//!   stage's decision vector after the model's inputs, absent from the dynamics, bounded per
//!   stage like the inputs (the comfort band, eq. 11i);
//! - the objective as data ([`StageCost`]: weighted squares and linear terms of named plant
//!   signals and auxiliary decisions, one per stage and a terminal one), produced by
//!   [`DescribeObjective`] and checked against the engine's own objective when exporting;
//! - per-stage input bounds, rate limits (with the stages whose limits the paper's `V_r` bypasses),
//!   soft state bounds and their L1 weight;
//! - the engine's initial guess and its converged solution (cost, plan) for checking.
//!
//! Older documents (fast agents only) stay readable: the auxiliary decisions, the second signal
//! of a square and the algebraic states of a trajectory default to none.

use std::time::Instant;

use plant_model::variables::{DISTURBANCES, INPUTS, INTEGER_INPUTS, OUTPUTS, STATES};
use plant_model::{Params, Plant, NU, NW, NX, NY, NZ};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::dempc::slow::{SlowModel, SlowObjective, P_EXTRA_SLOW, Y_SP as SLOW_Y_SP};
use crate::prediction::{PlantSubsystem, PowerObjective, POWER_DATA, P_U, P_W, P_X, P_Z};
use crate::supervisory::upper::{UpperModel, UpperObjective, UPPER_DATA, Y_SP as UPPER_Y_SP};
use mpc::problem::{DiscreteDynamics, Objective, Ocp, ProblemError, Rk4, StageInput};
use mpc::sqp::{Mode, Plan, SolveStatus, Sqp, SqpSettings};

/// Identifier of the document format.
pub const FORMAT: &str = "ies-empc-instance/1";

/// Relative agreement required between the described objective and the engine's own.
const DESCRIPTION_TOL: f64 = 1e-10;

/// Why an instance could not be exported.
#[derive(Debug, Error)]
pub enum ExportError {
    /// The problem or the solve input is malformed.
    #[error(transparent)]
    Problem(#[from] ProblemError),
    /// The plant's parameters differ from those `ies.fmu` publishes by default.
    #[error("the prediction model's plant parameters differ from the defaults of ies.fmu")]
    NonDefaultPlant,
    /// The objective description disagrees with the objective the engine minimizes.
    #[error("objective description disagrees with the engine at {at}: {described} vs {engine}")]
    Description {
        /// Where (initial guess, solution).
        at: &'static str,
        /// Cost from the description.
        described: f64,
        /// Cost from the engine.
        engine: f64,
    },
    /// The slow model's steady state (eq. 11c) was not found at a stage of the guess or the
    /// optimum.
    #[error("no steady state of the fast states at a stage of the trajectory")]
    NoSteadyState,
    /// The reference solve did not converge, so the instance has no optimum to compare with.
    #[error("the engine's reference solve ended with {0}")]
    NotConverged(String),
}

/// Which vector of the plant a [`Signal`] reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SignalKind {
    /// A state `x` (plant index into `STATES`).
    X,
    /// A continuous input `u` (plant index into `INPUTS`).
    U,
    /// A controlled output `y` (plant index into `OUTPUTS`: `P_sl`, `t_br`).
    Y,
    /// An auxiliary decision of the stage (index into the model's `aux`).
    Aux,
}

/// A named plant variable evaluated on the full plant vectors of a stage (the subsystem's own
/// entries from the decisions, the others held at the stage's vectors).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Signal {
    /// Which vector.
    pub kind: SignalKind,
    /// 0-based plant index.
    pub index: usize,
    /// The variable's name in the plant's table and in `ies.fmu`.
    pub name: String,
}

impl Signal {
    /// State `i` of the plant.
    pub fn state(i: usize) -> Self {
        Self {
            kind: SignalKind::X,
            index: i,
            name: STATES[i].name.into(),
        }
    }
    /// Continuous input `i` of the plant.
    pub fn input(i: usize) -> Self {
        Self {
            kind: SignalKind::U,
            index: i,
            name: INPUTS[i].name.into(),
        }
    }
    /// Output `i` of the plant.
    pub fn output(i: usize) -> Self {
        Self {
            kind: SignalKind::Y,
            index: i,
            name: OUTPUTS[i].name.into(),
        }
    }
    /// Auxiliary decision `i` of a stage, named `name`.
    pub fn aux(i: usize, name: &str) -> Self {
        Self {
            kind: SignalKind::Aux,
            index: i,
            name: name.into(),
        }
    }
}

/// The values a [`StageCost`] reads at one stage: full plant vectors, outputs and the auxiliary
/// decisions.
#[derive(Debug, Clone, PartialEq)]
pub struct StageSignals {
    /// Full state vector.
    pub x: [f64; NX],
    /// Full continuous input vector.
    pub u: [f64; NU],
    /// Outputs `P_sl` (kW), `t_br` (degC).
    pub y: [f64; NY],
    /// Auxiliary decisions (none at the terminal stage).
    pub aux: Vec<f64>,
}

impl StageSignals {
    /// The value of `s`; `NaN` for an auxiliary decision the stage does not have.
    pub fn at(&self, s: &Signal) -> f64 {
        match s.kind {
            SignalKind::X => self.x[s.index],
            SignalKind::U => self.u[s.index],
            SignalKind::Y => self.y[s.index],
            SignalKind::Aux => self.aux.get(s.index).copied().unwrap_or(f64::NAN),
        }
    }
}

/// `weight * (signal - minus - target)^2` (`minus` absent: `weight * (signal - target)^2`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Square {
    /// The signal.
    pub signal: Signal,
    /// Weight (per squared unit of the signal).
    pub weight: f64,
    /// Target value.
    pub target: f64,
    /// A second signal subtracted from the first (e.g. `t_br - y_sp,t`, eq. 5b).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub minus: Option<Signal>,
}

impl Square {
    /// `weight * (signal - target)^2`.
    pub fn new(signal: Signal, weight: f64, target: f64) -> Self {
        Self {
            signal,
            weight,
            target,
            minus: None,
        }
    }
}

/// `coef * signal`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Linear {
    /// The signal.
    pub signal: Signal,
    /// Coefficient (per unit of the signal).
    pub coef: f64,
}

/// The cost of one stage as data: `sum squares + sum linear + constant`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct StageCost {
    /// Weighted squares.
    pub squares: Vec<Square>,
    /// Linear terms.
    pub linear: Vec<Linear>,
    /// Constant term.
    pub constant: f64,
}

impl StageCost {
    /// Value at the signals `s` of a stage.
    pub fn value(&self, s: &StageSignals) -> f64 {
        let sq: f64 = self
            .squares
            .iter()
            .map(|t| {
                let minus = t.minus.as_ref().map_or(0.0, |m| s.at(m));
                t.weight * (s.at(&t.signal) - minus - t.target).powi(2)
            })
            .sum();
        let lin: f64 = self.linear.iter().map(|t| t.coef * s.at(&t.signal)).sum();
        sq + lin + self.constant
    }
}

/// An [`Objective`] on a [`PlantSubsystem`] that can state its stage costs as [`StageCost`] data.
/// [`export`] checks the description against the objective itself, so a description that drifts
/// from the code fails loudly.
pub trait DescribeObjective: Objective {
    /// The cost of stage `k` in `0..N` with parameters `p`.
    fn stage_cost(&self, k: usize, p: &[f64]) -> StageCost;
    /// The terminal cost with parameters `p_N` (inputs read from the held vector).
    fn terminal_cost(&self, _p: &[f64]) -> StageCost {
        StageCost::default()
    }
}

impl DescribeObjective for PowerObjective {
    /// Eq. (12): the squared tracking error and fine on `P_sl`, the references, the profit.
    fn stage_cost(&self, _k: usize, p: &[f64]) -> StageCost {
        let e = self.model.extra(p);
        let (p_target, p_se, p_mg, p_pn, p_f, c_cm) = (e[0], e[1], e[2], e[3], e[4], e[5]);
        let (states, inputs) = (self.model.states(), self.model.inputs());
        let mut squares = vec![Square::new(
            Signal::output(0),
            (self.alpha_1 + self.alpha_2 * p_pn / 1000.0).max(0.0),
            p_target,
        )];
        for (i, &s) in states.iter().enumerate() {
            squares.push(Square::new(
                Signal::state(s),
                self.r_x[i],
                e[POWER_DATA + i],
            ));
        }
        for (i, &s) in inputs.iter().enumerate() {
            squares.push(Square::new(
                Signal::input(s),
                self.r_u[i],
                e[POWER_DATA + states.len() + i],
            ));
        }
        let (linear, constant) = profit(self.alpha_2, p_se, p_mg, p_f, c_cm, p[P_W + 2]);
        StageCost {
            squares,
            linear,
            constant,
        }
    }
}

/// The profit term of eqs. (5c), (10c), (12b) without its penalty square:
/// `-alpha ((p_se P_sl + p_mg P_d) / 1000 + c_cm - 3600 p_f (G_ff + G_fm))`, CAD/h, as linear
/// terms and a constant (`p_d` = `P_d`, kW, the stage's third disturbance).
fn profit(alpha: f64, p_se: f64, p_mg: f64, p_f: f64, c_cm: f64, p_d: f64) -> (Vec<Linear>, f64) {
    let fuel = alpha * p_f * 3600.0;
    (
        vec![
            Linear {
                signal: Signal::output(0),
                coef: -alpha * p_se / 1000.0,
            },
            Linear {
                signal: Signal::input(0),
                coef: fuel,
            },
            Linear {
                signal: Signal::input(1),
                coef: fuel,
            },
        ],
        -alpha * (p_mg * p_d / 1000.0 + c_cm),
    )
}

/// Name of the building set-point decision `y_sp,t` (degC) in an instance.
pub const Y_SP_NAME: &str = "y_sp";

/// `weight (t_br - y_sp,t)^2` (eqs. 5b, 10b), `t_br` the plant state of index `t_br`.
fn comfort(t_br: usize, weight: f64) -> Square {
    Square {
        signal: Signal::state(t_br),
        weight,
        target: 0.0,
        minus: Some(Signal::aux(0, Y_SP_NAME)),
    }
}

impl DescribeObjective for UpperObjective {
    /// Eqs. (5a) to (5c), (10d) and the pull toward the day-ahead inputs (see
    /// [`crate::supervisory::upper`]).
    fn stage_cost(&self, _k: usize, p: &[f64]) -> StageCost {
        use crate::supervisory::upper::{C_SOC, C_SOT};
        let w = &self.weights;
        let e = self.model.extra(p);
        let mut squares = vec![
            Square::new(
                Signal::output(0),
                (w.alpha_1 + w.alpha_3 * e[3] / 1000.0).max(0.0),
                e[0],
            ),
            comfort(crate::supervisory::upper::T_BR, w.alpha_2),
            Square::new(Signal::state(C_SOC), w.w_soc, e[6]),
            Square::new(Signal::state(C_SOT), w.w_sot, e[7]),
        ];
        for i in 0..NU {
            squares.push(Square::new(Signal::input(i), w.r_u[i], e[UPPER_DATA + i]));
        }
        let (linear, constant) = profit(w.alpha_3, e[1], e[2], e[4], e[5], p[P_W + 2]);
        StageCost {
            squares,
            linear,
            constant,
        }
    }

    /// The storage references (eq. 10d) on `x_N`.
    fn terminal_cost(&self, p: &[f64]) -> StageCost {
        use crate::supervisory::upper::{C_SOC, C_SOT};
        let e = self.model.extra(p);
        StageCost {
            squares: vec![
                Square::new(Signal::state(C_SOC), self.weights.w_soc, e[6]),
                Square::new(Signal::state(C_SOT), self.weights.w_sot, e[7]),
            ],
            ..StageCost::default()
        }
    }
}

impl SlowObjective {
    /// The storage references (eq. 10d) as squares of plant states.
    fn storage_squares(&self, e: &[f64]) -> [Square; 2] {
        let slow = self.model.slow();
        std::array::from_fn(|j| {
            Square::new(
                Signal::state(slow[self.storage_index[j]]),
                self.r_storage[j],
                e[6 + j],
            )
        })
    }
}

impl DescribeObjective for SlowObjective {
    /// Eqs. (10a) to (10d) and the regularization toward the day-ahead inputs.
    fn stage_cost(&self, _k: usize, p: &[f64]) -> StageCost {
        let e = &p[P_EXTRA_SLOW..];
        let mut squares = vec![
            Square::new(
                Signal::output(0),
                (self.alpha_1 + self.alpha_3 * e[3] / 1000.0).max(0.0),
                e[0],
            ),
            comfort(self.model.slow()[self.t_br_index], self.alpha_2),
        ];
        squares.extend(self.storage_squares(e));
        for i in 0..NU {
            squares.push(Square::new(Signal::input(i), self.r_u[i], e[8 + i]));
        }
        let (linear, constant) = profit(self.alpha_3, e[1], e[2], e[4], e[5], p[P_W + 2]);
        StageCost {
            squares,
            linear,
            constant,
        }
    }

    /// The storage references (eq. 10d) on `x_N`.
    fn terminal_cost(&self, p: &[f64]) -> StageCost {
        StageCost {
            squares: self.storage_squares(&p[P_EXTRA_SLOW..]).into(),
            ..StageCost::default()
        }
    }
}

/// The prediction model of an instance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Model {
    /// The subsystem's states integrated by classical RK4 with `substeps` equal steps over `dt`,
    /// the right-hand side being the plant's derivatives of those states with every other
    /// variable held at the stage's vectors (`crate::prediction::PlantSubsystem`).
    SubsystemRk4 {
        /// Sample time, s.
        dt: f64,
        /// RK4 steps per sample.
        substeps: usize,
        /// Plant indices of the subsystem's states (the decision states, in order).
        states: Vec<usize>,
        /// Plant indices of the subsystem's inputs (the decision inputs, in order).
        inputs: Vec<usize>,
        /// Names of the auxiliary decisions that follow the inputs in each stage's decisions.
        #[serde(default)]
        aux: Vec<String>,
    },
    /// The slow EMPC's model (eqs. 11b, 11c): at each stage `k` the `algebraic` states solve
    /// `0 = f_algebraic(x)` (the plant's derivatives of those states) with the `states` at the
    /// stage's decisions `x_k` and the inputs at `u_k`; then the `states` are integrated by
    /// classical RK4 with `substeps` steps over `dt` with the algebraic states held at that
    /// solution. Every other state (none when `states` and `algebraic` cover the plant) and
    /// input is held at the stage's vectors. The terminal stage has no algebraic states: its
    /// cost reads the states `x_N` (over the held vector) only.
    SteadyStateRk4 {
        /// Sample time, s.
        dt: f64,
        /// RK4 steps per sample.
        substeps: usize,
        /// Plant indices of the dynamic (slow) states, the decision states in order.
        states: Vec<usize>,
        /// Plant indices of the states at steady state (fast), in the order of
        /// [`Trajectory::algebraic`].
        algebraic: Vec<usize>,
        /// Plant indices of the decision inputs, in order.
        inputs: Vec<usize>,
        /// Names of the auxiliary decisions that follow the inputs in each stage's decisions.
        aux: Vec<String>,
    },
}

impl Model {
    /// Number of auxiliary decisions per stage.
    pub fn n_aux(&self) -> usize {
        match self {
            Model::SubsystemRk4 { aux, .. } | Model::SteadyStateRk4 { aux, .. } => aux.len(),
        }
    }
    /// RK4 steps per sample.
    pub fn substeps(&self) -> usize {
        match self {
            Model::SubsystemRk4 { substeps, .. } | Model::SteadyStateRk4 { substeps, .. } => {
                *substeps
            }
        }
    }
}

/// A prediction model whose NLP [`export`] can write: it states what it is ([`Model`]) and
/// evaluates the signals a [`StageCost`] reads at a stage's decisions.
pub trait ExportModel: DiscreteDynamics + Clone {
    /// The plant the model evaluates.
    fn plant(&self) -> &Plant;
    /// The model as instance data.
    fn describe(&self) -> Model;
    /// The signals at the decisions `x`, `v` of a stage with parameters `p`; at the terminal
    /// stage `v` is `None` (inputs held at the stage's vectors). `None` when the model cannot
    /// be evaluated there (no steady state).
    fn signals(&self, x: &[f64], v: Option<&[f64]>, p: &[f64]) -> Option<StageSignals>;
    /// The algebraic states of a stage at decisions `x`, `v` (empty for a model without any).
    fn algebraic(&self, _x: &[f64], _v: &[f64], _p: &[f64]) -> Option<Vec<f64>> {
        Some(Vec::new())
    }
}

fn held(p: &[f64]) -> ([f64; NX], [f64; NU], [i32; NZ], [f64; NW]) {
    (
        std::array::from_fn(|i| p[P_X + i]),
        std::array::from_fn(|i| p[P_U + i]),
        std::array::from_fn(|i| i32::from(p[P_Z + i] >= 0.5)),
        std::array::from_fn(|i| p[P_W + i]),
    )
}

/// The signals of a [`PlantSubsystem`] stage whose decisions are its inputs followed by `aux`.
fn subsystem_signals(
    sub: &PlantSubsystem,
    x: &[f64],
    v: Option<&[f64]>,
    p: &[f64],
) -> StageSignals {
    let (xh, uh, _, _) = held(p);
    let n_in = sub.inputs().len();
    let u_own = v.map_or_else(|| sub.own_inputs(&uh), |v| v[..n_in].to_vec());
    let y = sub.evaluate(x, &u_own, p).y;
    StageSignals {
        x: full(&xh, sub.states(), x),
        u: full(&uh, sub.inputs(), &u_own),
        y,
        aux: v.map_or_else(Vec::new, |v| v[n_in..].to_vec()),
    }
}

impl ExportModel for Rk4<PlantSubsystem> {
    fn plant(&self) -> &Plant {
        self.model().plant()
    }
    fn describe(&self) -> Model {
        let sub = self.model();
        Model::SubsystemRk4 {
            dt: self.dt(),
            substeps: self.substeps(),
            states: sub.states().to_vec(),
            inputs: sub.inputs().to_vec(),
            aux: Vec::new(),
        }
    }
    fn signals(&self, x: &[f64], v: Option<&[f64]>, p: &[f64]) -> Option<StageSignals> {
        Some(subsystem_signals(self.model(), x, v, p))
    }
}

impl ExportModel for Rk4<UpperModel> {
    fn plant(&self) -> &Plant {
        self.model().plant.plant()
    }
    fn describe(&self) -> Model {
        let sub = &self.model().plant;
        debug_assert_eq!(UPPER_Y_SP, sub.inputs().len());
        Model::SubsystemRk4 {
            dt: self.dt(),
            substeps: self.substeps(),
            states: sub.states().to_vec(),
            inputs: sub.inputs().to_vec(),
            aux: vec![Y_SP_NAME.into()],
        }
    }
    fn signals(&self, x: &[f64], v: Option<&[f64]>, p: &[f64]) -> Option<StageSignals> {
        Some(subsystem_signals(&self.model().plant, x, v, p))
    }
}

impl ExportModel for SlowModel {
    fn plant(&self) -> &Plant {
        SlowModel::plant(self)
    }
    fn describe(&self) -> Model {
        Model::SteadyStateRk4 {
            dt: self.dt,
            // SlowModel::step: one classical RK4 step over the sample.
            substeps: 1,
            states: self.slow().to_vec(),
            algebraic: self.fast().to_vec(),
            inputs: (0..SLOW_Y_SP).collect(),
            aux: vec![Y_SP_NAME.into()],
        }
    }
    fn signals(&self, x: &[f64], v: Option<&[f64]>, p: &[f64]) -> Option<StageSignals> {
        let (xh, uh, z, w) = held(p);
        let (xf, uf, aux) = match v {
            Some(v) => {
                let xf = self.full_state(x, v, p)?;
                (xf, SlowModel::inputs(v), v[SLOW_Y_SP..].to_vec())
            }
            None => (full(&xh, self.slow(), x), uh, Vec::new()),
        };
        let xf: [f64; NX] = std::array::from_fn(|i| xf[i]);
        let y = SlowModel::plant(self).evaluate_at(&xf, &uf, &z, &w).y;
        Some(StageSignals {
            x: xf,
            u: uf,
            y,
            aux,
        })
    }
    fn algebraic(&self, x: &[f64], v: &[f64], p: &[f64]) -> Option<Vec<f64>> {
        let xf = self.full_state(x, v, p)?;
        Some(self.fast().iter().map(|&i| xf[i]).collect())
    }
}

/// Names of the plant's variables in the order of the full vectors (`ies.fmu` names).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Variables {
    /// The 23 states.
    pub x: Vec<String>,
    /// The 7 continuous inputs.
    pub u: Vec<String>,
    /// The 4 integer inputs.
    pub z: Vec<String>,
    /// The 4 disturbances.
    pub w: Vec<String>,
    /// The 2 controlled outputs.
    pub y: Vec<String>,
}

impl Variables {
    fn plant() -> Self {
        let names = |t: &[plant_model::VarSpec]| t.iter().map(|v| v.name.to_string()).collect();
        Self {
            x: names(&STATES),
            u: names(&INPUTS),
            z: names(&INTEGER_INPUTS),
            w: names(&DISTURBANCES),
            y: names(&OUTPUTS),
        }
    }
}

/// The held full-plant vectors of one stage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Stage {
    /// Full state vector (the subsystem's entries are replaced by the decisions).
    pub x: Vec<f64>,
    /// Full continuous input vector (likewise).
    pub u: Vec<f64>,
    /// Integer inputs.
    pub z: Vec<i32>,
    /// Disturbances `t_a, S_ra, P_d, Q_o`.
    pub w: Vec<f64>,
}

/// A rate limit `min <= u_k[input] - u_{k-1}[input] <= max` on a subsystem input.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Rate {
    /// Index into the subsystem's inputs.
    pub input: usize,
    /// Most negative change per sample.
    pub min: f64,
    /// Largest change per sample.
    pub max: f64,
}

/// A soft bound `lower_k - s_k <= x_k[state] <= upper_k + s_k`, `s_k >= 0`, stages `1..=N`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SoftBound {
    /// Index into the subsystem's states.
    pub state: usize,
    /// Lower bound per stage `1..=N` (`None`: none).
    pub lower: Vec<Option<f64>>,
    /// Upper bound per stage `1..=N` (`None`: none).
    pub upper: Vec<Option<f64>>,
}

/// A trajectory over the horizon with its cost.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// Subsystem states `x_0..=x_N`.
    pub x: Vec<Vec<f64>>,
    /// Subsystem inputs `u_0..u_{N-1}`.
    pub u: Vec<Vec<f64>>,
    /// Slacks of the soft bounds at stages `1..=N`.
    pub slack: Vec<Vec<f64>>,
    /// Algebraic states of stages `0..N` ([`Model::SteadyStateRk4`]; empty otherwise).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub algebraic: Vec<Vec<f64>>,
    /// Objective value including the slack penalty.
    pub cost: f64,
}

/// The engine's reference solve of the instance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Solution {
    /// How the solve ended (`Converged`).
    pub status: String,
    /// The optimum.
    pub plan: Trajectory,
    /// L1 norm of the dynamics defects at the optimum.
    pub defect: f64,
    /// SQP iterations.
    pub sqp_iterations: usize,
    /// Wall time of the solve, ms (one cold solve; `ies bench` repeats it).
    pub solve_ms: f64,
}

/// A self-contained NLP of one solve call (see the module documentation).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Instance {
    /// [`FORMAT`].
    pub format: String,
    /// Instance kind, e.g. `fast1`.
    pub kind: String,
    /// What the instance is, in words.
    pub description: String,
    /// Time of the run the instance is taken at, s.
    pub time_s: f64,
    /// Plant parameters (those `ies.fmu` publishes by default).
    pub params: Params,
    /// Variable names of the full vectors.
    pub variables: Variables,
    /// The prediction model.
    pub model: Model,
    /// Horizon `N`.
    pub horizon: usize,
    /// Measured subsystem state `x_hat` (`x_0` is fixed to it).
    pub x0: Vec<f64>,
    /// Subsystem input applied last (`u_{-1}` of the first rate limit).
    pub u_prev: Vec<f64>,
    /// Held vectors of stages `0..=N`.
    pub stages: Vec<Stage>,
    /// Costs of stages `0..N` and the terminal cost (`N + 1` entries).
    pub costs: Vec<StageCost>,
    /// Input bounds per stage `0..N`.
    pub u_min: Vec<Vec<f64>>,
    /// Upper input bounds per stage.
    pub u_max: Vec<Vec<f64>>,
    /// Rate limits.
    pub rate_limits: Vec<Rate>,
    /// `bypass_rate[k]`: the rate limits of `u_k - u_{k-1}` are released (the paper's `V_r`,
    /// eq. 11g; the engine's constant makes them inactive for any input within its bounds).
    pub bypass_rate: Vec<bool>,
    /// Soft state bounds.
    pub soft_bounds: Vec<SoftBound>,
    /// L1 weight `rho` of a unit of bound violation per stage.
    pub slack_weight: f64,
    /// The initial guess both solvers start from: inputs held at `u_prev` (clamped into the
    /// bounds), states simulated from `x0`, slacks fitted; or a closed loop's warm start (the
    /// shifted plan, whose states need not satisfy the dynamics), see `guess_kind`.
    pub guess: Trajectory,
    /// `cold` (the guess above) or `warm start` (a closed loop's).
    pub guess_kind: String,
    /// The engine's converged solution.
    pub solution: Solution,
}

/// The full vector `held` with the entries `own` replaced by `v`.
fn full<const N: usize>(held: &[f64; N], own: &[usize], v: &[f64]) -> [f64; N] {
    let mut f = *held;
    for (&i, &x) in own.iter().zip(v) {
        f[i] = x;
    }
    f
}

/// The described cost of a trajectory (stages, terminal, slack penalty); `NaN` where the model
/// cannot be evaluated.
fn described_cost<D: ExportModel>(
    model: &D,
    costs: &[StageCost],
    input: &StageInput,
    traj: &Trajectory,
    rho: f64,
) -> f64 {
    let n = traj.u.len();
    let mut total = 0.0;
    for (k, cost) in costs.iter().enumerate() {
        let v = (k < n).then(|| traj.u[k].as_slice());
        total += model
            .signals(&traj.x[k], v, &input.params[k])
            .map_or(f64::NAN, |s| cost.value(&s));
    }
    total + rho * traj.slack.iter().flatten().sum::<f64>()
}

/// The algebraic states of a trajectory's stages `0..N` (`None`: the model has none).
fn algebraic_of<D: ExportModel>(
    model: &D,
    input: &StageInput,
    x: &[Vec<f64>],
    u: &[Vec<f64>],
) -> Result<Vec<Vec<f64>>, ExportError> {
    let a = (u.iter().enumerate())
        .map(|(k, uk)| model.algebraic(&x[k], uk, &input.params[k]))
        .collect::<Option<Vec<_>>>()
        .ok_or(ExportError::NoSteadyState)?;
    Ok(if a.iter().all(Vec::is_empty) {
        Vec::new()
    } else {
        a
    })
}

/// The engine's objective of a trajectory, from the [`Objective`] itself.
fn engine_cost<D: DiscreteDynamics, O: Objective>(
    ocp: &Ocp<D, O>,
    input: &StageInput,
    traj: &Trajectory,
) -> f64 {
    let o = &ocp.objective;
    let n = ocp.horizon;
    let mut r = vec![0.0; o.n_residuals()];
    let mut cost = 0.0;
    for k in 0..n {
        o.residuals(k, &traj.x[k], &traj.u[k], &input.params[k], &mut r);
        cost += r.iter().map(|v| v * v).sum::<f64>();
        cost += o.economic(k, &traj.x[k], &traj.u[k], &input.params[k]);
    }
    let mut rn = vec![0.0; o.n_terminal_residuals()];
    o.terminal_residuals(&traj.x[n], &input.params[n], &mut rn);
    cost += rn.iter().map(|v| v * v).sum::<f64>();
    cost += o.terminal_economic(&traj.x[n], &input.params[n]);
    cost + ocp.constraints.slack_weight * traj.slack.iter().flatten().sum::<f64>()
}

/// The engine's initial guess of a cold solve: inputs held at `u_prev` clamped into each stage's
/// bounds, states simulated from `x0`, slacks fitted to the soft bounds.
fn cold_guess<D: DiscreteDynamics, O: Objective>(
    ocp: &Ocp<D, O>,
    input: &StageInput,
) -> Trajectory {
    let n = ocp.horizon;
    let u: Vec<Vec<f64>> = (0..n)
        .map(|k| {
            let (lo, hi) = (input.u_lo(ocp, k), input.u_hi(ocp, k));
            (input.u_prev.iter().enumerate())
                .map(|(i, v)| v.clamp(lo[i], hi[i]))
                .collect()
        })
        .collect();
    let mut x = vec![input.x0.clone()];
    for k in 0..n {
        let mut next = vec![0.0; ocp.nx()];
        ocp.dynamics.step(&x[k], &u[k], &input.params[k], &mut next);
        x.push(next);
    }
    let slack = (1..=n)
        .map(|k| {
            (ocp.constraints.state_bounds.iter().enumerate())
                .map(|(j, b)| {
                    let (lo, hi) = input.x_bound(ocp, k, j);
                    (lo - x[k][b.index]).max(x[k][b.index] - hi).max(0.0)
                })
                .collect()
        })
        .collect();
    let mut t = Trajectory {
        x,
        u,
        slack,
        algebraic: Vec::new(),
        cost: 0.0,
    };
    t.cost = engine_cost(ocp, input, &t);
    t
}

fn agree(at: &'static str, described: f64, engine: f64) -> Result<(), ExportError> {
    if (described - engine).abs() <= DESCRIPTION_TOL * (1.0 + engine.abs()) {
        Ok(())
    } else {
        Err(ExportError::Description {
            at,
            described,
            engine,
        })
    }
}

/// Exports the NLP of `ocp` for the solve call `input`: solves it cold with the engine in
/// [`Mode::Converged`] (`settings` otherwise as given) for the reference optimum, and checks the
/// objective description against the engine's objective at the guess and at the optimum.
/// Refuses an instance whose reference solve does not converge.
pub fn export<D: ExportModel, O: DescribeObjective + Clone>(
    kind: &str,
    description: &str,
    time_s: f64,
    ocp: &Ocp<D, O>,
    input: &StageInput,
    settings: SqpSettings,
) -> Result<Instance, ExportError> {
    export_with(kind, description, time_s, ocp, input, None, settings, true)
}

/// [`export`] from a given initial guess, optionally keeping an instance whose reference solve
/// ended otherwise than converged (`solution.status` says how; its plan is then the engine's
/// last iterate or fallback, not an optimum): a benchmark can still hand the NLP to another
/// solver and report that the engine did not converge.
///
/// `start` is the primal point both solvers start from, e.g. a closed loop's warm start
/// ([`mpc::NextCall`]); its states need not satisfy the dynamics (a shifted plan does
/// not). `None` is the engine's cold guess: inputs held at `u_prev`, states simulated.
#[allow(clippy::too_many_arguments)]
pub fn export_with<D: ExportModel, O: DescribeObjective + Clone>(
    kind: &str,
    description: &str,
    time_s: f64,
    ocp: &Ocp<D, O>,
    input: &StageInput,
    start: Option<&Plan>,
    settings: SqpSettings,
    require_converged: bool,
) -> Result<Instance, ExportError> {
    input.validate(ocp)?;
    let model = &ocp.dynamics;
    if model.plant().params != Params::default() {
        return Err(ExportError::NonDefaultPlant);
    }
    let n = ocp.horizon;
    let c = &ocp.constraints;
    let costs: Vec<StageCost> = (0..n)
        .map(|k| ocp.objective.stage_cost(k, &input.params[k]))
        .chain(std::iter::once(
            ocp.objective.terminal_cost(&input.params[n]),
        ))
        .collect();
    let mut guess = match start {
        Some(p) => {
            let mut t = Trajectory {
                x: p.x.clone(),
                u: p.u.clone(),
                slack: p.slack.clone(),
                algebraic: Vec::new(),
                cost: 0.0,
            };
            t.cost = engine_cost(ocp, input, &t);
            t
        }
        None => cold_guess(ocp, input),
    };
    guess.algebraic = algebraic_of(model, input, &guess.x, &guess.u)?;
    agree(
        "initial guess",
        described_cost(model, &costs, input, &guess, c.slack_weight),
        guess.cost,
    )?;

    let mut sqp = Sqp::new(
        ocp.clone(),
        SqpSettings {
            mode: Mode::Converged,
            ..settings
        },
    );
    if let Some(p) = start {
        sqp.set_initial_point(p)?;
    }
    let clock = Instant::now();
    let report = sqp.solve(input)?;
    let solve_ms = 1e3 * clock.elapsed().as_secs_f64();
    if require_converged && report.status != SolveStatus::Converged {
        return Err(ExportError::NotConverged(format!("{:?}", report.status)));
    }
    // The engine's merit at a dynamically consistent start is its objective (a warm start's
    // defects add to it).
    if start.is_none() {
        agree(
            "initial guess (engine merit)",
            guess.cost,
            report.stats.merit.0,
        )?;
    }
    let plan = Trajectory {
        x: report.plan.x.clone(),
        u: report.plan.u.clone(),
        slack: report.plan.slack.clone(),
        algebraic: algebraic_of(model, input, &report.plan.x, &report.plan.u)?,
        cost: report.plan.cost,
    };
    agree(
        "solution",
        described_cost(model, &costs, input, &plan, c.slack_weight),
        plan.cost,
    )?;

    let stages = input
        .params
        .iter()
        .map(|p| Stage {
            x: p[P_X..P_X + NX].to_vec(),
            u: p[P_U..P_U + NU].to_vec(),
            z: p[P_Z..P_W].iter().map(|&v| i32::from(v >= 0.5)).collect(),
            w: p[P_W..P_W + plant_model::NW].to_vec(),
        })
        .collect();
    let finite = |v: f64| v.is_finite().then_some(v);
    let soft_bounds = (c.state_bounds.iter().enumerate())
        .map(|(j, b)| SoftBound {
            state: b.index,
            lower: (1..=n)
                .map(|k| finite(input.x_bound(ocp, k, j).0))
                .collect(),
            upper: (1..=n)
                .map(|k| finite(input.x_bound(ocp, k, j).1))
                .collect(),
        })
        .collect();
    Ok(Instance {
        format: FORMAT.into(),
        kind: kind.into(),
        description: description.into(),
        time_s,
        params: model.plant().params.clone(),
        variables: Variables::plant(),
        model: model.describe(),
        horizon: n,
        x0: input.x0.clone(),
        u_prev: input.u_prev.clone(),
        stages,
        costs,
        u_min: (0..n).map(|k| input.u_lo(ocp, k).to_vec()).collect(),
        u_max: (0..n).map(|k| input.u_hi(ocp, k).to_vec()).collect(),
        rate_limits: c
            .rate_limits
            .iter()
            .map(|r| Rate {
                input: r.index,
                min: r.min,
                max: r.max,
            })
            .collect(),
        bypass_rate: input.bypass_rate.clone(),
        soft_bounds,
        slack_weight: c.slack_weight,
        guess,
        guess_kind: if start.is_some() {
            "warm start"
        } else {
            "cold"
        }
        .into(),
        solution: Solution {
            status: format!("{:?}", report.status),
            plan,
            defect: report.plan.defect,
            sqp_iterations: report.stats.sqp_iterations,
            solve_ms,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::prediction::{power_agent, PowerAgentSpec, PowerStage};
    use mpc::problem::StateBound;
    use plant_model::Plant;

    /// Fast subsystem 1 of Table 3 (x1..x5, x16, x18; u1, u7), a 5 kW step of the instruction,
    /// a soft upper bound on the battery current (inactive: with an active soft bound the engine
    /// converges linearly and hits its iteration limit, which `export` refuses).
    fn instance_input(n: usize) -> (Ocp<Rk4<PlantSubsystem>, PowerObjective>, StageInput) {
        let plant = Plant::default();
        let op = plant.nominal().unwrap();
        let spec = PowerAgentSpec {
            states: vec![0, 1, 2, 3, 4, 15, 17],
            inputs: vec![0, 6],
            dt: 5.0,
            horizon: n,
            alpha_1: 1.0,
            alpha_2: 1.0,
            r_x: 1e-4,
            r_u: 1e-3,
            rate_fraction: 0.1,
            substep_factor: 2,
        };
        let mut ocp = power_agent(&plant, &op, &spec).unwrap();
        ocp.constraints.state_bounds.push(StateBound {
            index: 6,
            min: f64::NEG_INFINITY,
            max: 50.0,
        });
        let sub = ocp.objective.model.clone();
        let y_nom = plant.outputs(&op.x, &op.u, &op.z, &op.w).unwrap()[0];
        let stage = PowerStage {
            p_target: y_nom + 5.0,
            p_se: 20.0,
            p_mg: 80.0,
            p_pn: 30.0,
            p_f: 0.2,
            c_cm: 1.5,
        };
        let extra =
            PowerObjective::stage_data(&stage, &sub.own_states(&op.x), &sub.own_inputs(&op.u));
        let p = sub
            .stage_params(&op.x, &op.u, &op.z, &op.w, &extra)
            .unwrap();
        let mut input =
            StageInput::new(sub.own_states(&op.x), sub.own_inputs(&op.u), vec![p; n + 1]);
        input.bypass_rate[2] = true;
        (ocp, input)
    }

    #[test]
    fn exported_instance_is_consistent_and_round_trips() {
        let (ocp, input) = instance_input(4);
        let inst = export("fast1", "test", 0.0, &ocp, &input, SqpSettings::default()).unwrap();
        assert_eq!(inst.format, FORMAT);
        assert_eq!(inst.stages.len(), 5);
        assert_eq!(inst.costs.len(), 5);
        assert_eq!(inst.guess.u[0], input.u_prev);
        for (a, b) in inst.solution.plan.x[0].iter().zip(&input.x0) {
            assert!((a - b).abs() <= 1e-12 * (1.0 + b.abs()), "{a} vs {b}");
        }
        assert!(inst.solution.plan.cost < inst.guess.cost);
        assert_eq!(inst.bypass_rate, vec![false, false, true, false]);
        assert_eq!(inst.soft_bounds[0].lower, vec![None; 4]);
        assert_eq!(inst.soft_bounds[0].upper, vec![Some(50.0); 4]);
        assert!(matches!(inst.model, Model::SubsystemRk4 { ref aux, .. } if aux.is_empty()));
        assert_eq!(inst.model.substeps(), ocp.dynamics.substeps());
        assert!(inst.guess.algebraic.is_empty());
        // The held vectors are the plant's: z as integers, w as given.
        assert_eq!(inst.stages[0].z, vec![1, 1, 1, 1]);
        let json = serde_json::to_string(&inst).unwrap();
        let back: Instance = serde_json::from_str(&json).unwrap();
        assert_eq!(back, inst);
        // The terminal cost of a power agent is empty; stage costs name P_sl and the fuel inputs.
        assert_eq!(inst.costs[4], StageCost::default());
        assert_eq!(inst.costs[0].squares[0].signal.name, "P_sl");
        assert_eq!(inst.costs[0].linear[1].signal.name, "G_ff");
    }

    /// A document of the first format version (no auxiliary decisions, no second signals, no
    /// algebraic states) still reads.
    #[test]
    fn documents_without_the_new_fields_read() {
        let (ocp, input) = instance_input(4);
        let inst = export("fast1", "old", 0.0, &ocp, &input, SqpSettings::default()).unwrap();
        let mut v = serde_json::to_value(&inst).unwrap();
        v["model"].as_object_mut().unwrap().remove("aux");
        assert!(v["costs"][0]["squares"][0].get("minus").is_none());
        assert!(v["guess"].get("algebraic").is_none());
        let back: Instance = serde_json::from_value(v).unwrap();
        assert_eq!(back, inst);
    }

    /// The supervisory upper layer on the whole plant at its nominal point: a 5 kW step of the
    /// instruction, a C_soc reference above the state, the comfort band 21..23 degC.
    fn upper_instance(
        n: usize,
    ) -> (
        crate::supervisory::upper::UpperOcp,
        StageInput,
        plant_model::OperatingPoint,
    ) {
        use crate::supervisory::upper::{
            upper_input, upper_ocp, UpperSettings, UpperStage, C_SOC, C_SOT,
        };
        let plant = Plant::default();
        let op = plant.nominal().unwrap();
        let settings = UpperSettings {
            horizon: n,
            ..UpperSettings::default()
        };
        let ocp = upper_ocp(&plant, &op, &settings).unwrap();
        let y_nom = plant.outputs(&op.x, &op.u, &op.z, &op.w).unwrap()[0];
        let stage = UpperStage {
            z: op.z,
            w: op.w,
            data: [
                y_nom + 5.0,
                20.0,
                80.0,
                30.0,
                0.2,
                1.5,
                op.x[C_SOC] + 0.05,
                op.x[C_SOT],
            ],
            u_day: op.u,
            band: [21.0, 23.0],
        };
        let input = upper_input(
            ocp.dynamics.model(),
            &vec![stage; n + 1],
            &op.x,
            &op.u,
            Some(op.z),
        )
        .unwrap();
        (ocp, input, op)
    }

    #[test]
    fn upper_layer_exports_its_set_point_as_an_auxiliary_decision() {
        // N = 1: longer horizons need more than the engine's iteration budget from the cold
        // guess (its line search takes steps of 1/64 to 1/256 on this problem).
        let (ocp, input, op) = upper_instance(1);
        // The step tolerance is in the problem's typical magnitudes (1e-6 of each variable).
        let settings = SqpSettings {
            max_iter: 400,
            tol_step: 1e-6,
            ..SqpSettings::default()
        };
        let inst = export("upper", "test", 0.0, &ocp, &input, settings).unwrap();
        let Model::SubsystemRk4 {
            ref states,
            ref inputs,
            ref aux,
            ..
        } = inst.model
        else {
            panic!("{:?}", inst.model);
        };
        assert_eq!(states.len(), NX);
        assert_eq!(inputs.len(), NU);
        assert_eq!(aux, &[Y_SP_NAME.to_string()]);
        // Decisions are the 7 inputs and y_sp, bounded by the comfort band.
        assert_eq!(inst.u_min[0].len(), NU + 1);
        assert_eq!((inst.u_min[0][NU], inst.u_max[0][NU]), (21.0, 23.0));
        assert!(inst.rate_limits.iter().all(|r| r.input < NU));
        for u in &inst.solution.plan.u {
            assert!((21.0 - 1e-6..=23.0 + 1e-6).contains(&u[NU]), "{u:?}");
        }
        // J_2 of eq. (5b): a square of t_br minus the set-point decision.
        let comfort = inst.costs[0]
            .squares
            .iter()
            .find(|s| s.minus.is_some())
            .unwrap();
        assert_eq!(comfort.signal.name, "t_br");
        assert_eq!(comfort.minus.as_ref().unwrap().kind, SignalKind::Aux);
        // The storage references reach the terminal cost; the optimum beats the guess.
        assert_eq!(inst.costs[1].squares.len(), 2);
        assert!(inst.solution.plan.cost < inst.guess.cost);
        assert_eq!(inst.stages[0].x, op.x.to_vec());
        let back: Instance = serde_json::from_str(&serde_json::to_string(&inst).unwrap()).unwrap();
        assert_eq!(back, inst);
    }

    #[test]
    fn an_upper_description_without_the_set_point_is_refused() {
        let (ocp, input, _) = upper_instance(2);
        let bad = redescribed(&ocp, |o, k, p| {
            let mut c = o.stage_cost(k, p);
            for s in &mut c.squares {
                s.minus = None; // (t_br - 0)^2 instead of (t_br - y_sp)^2
            }
            c
        });
        let err = export("x", "", 0.0, &bad, &input, SqpSettings::default()).unwrap_err();
        assert!(matches!(err, ExportError::Description { .. }), "{err}");
    }

    /// The slow EMPC over the Table 3 slow states at the nominal point, N = 1, the weights of
    /// the DEMPC, a C_soc reference above the state, the comfort band 21..23 degC.
    fn slow_instance() -> (Ocp<SlowModel, SlowObjective>, StageInput) {
        use crate::dempc::slow::{slow_stage_params, SLOW_DATA};
        use mpc::Constraints;
        let plant = Plant::default();
        let op = plant.nominal().unwrap();
        let slow = vec![16, 18, 19, 20, 22];
        let mag = plant.typical_magnitudes(&op);
        let model = SlowModel::new(
            plant.clone(),
            slow.clone(),
            std::array::from_fn(|i| mag[i]),
            60.0,
        );
        let range = |i: usize| INPUTS[i].max - INPUTS[i].min;
        let objective = SlowObjective {
            model: model.clone(),
            alpha_1: 1.0,
            alpha_2: 50.0,
            alpha_3: 1.0,
            r_storage: [2000.0, 2000.0],
            r_u: std::array::from_fn(|i| 0.01 / (range(i) * range(i))),
            storage_index: [0, 1],
            t_br_index: 4,
        };
        let mut u_min: Vec<f64> = INPUTS.iter().map(|v| v.min.min(0.0)).collect();
        let mut u_max: Vec<f64> = INPUTS.iter().map(|v| v.max).collect();
        u_min.push(21.0);
        u_max.push(23.0);
        let ocp = Ocp::new(model, objective, 1, Constraints::boxes(u_min, u_max)).unwrap();
        let y_nom = plant.outputs(&op.x, &op.u, &op.z, &op.w).unwrap()[0];
        let mut data = [0.0; SLOW_DATA];
        data[..8].copy_from_slice(&[
            y_nom + 5.0,
            20.0,
            80.0,
            30.0,
            0.2,
            1.5,
            op.x[16] + 0.05,
            op.x[18],
        ]);
        data[8..].copy_from_slice(&op.u);
        let p = slow_stage_params(&op.x, &op.z, &op.w, &data);
        let mut u_prev = op.u.to_vec();
        u_prev.push(22.0);
        let x0 = slow.iter().map(|&i| op.x[i]).collect();
        (ocp, StageInput::new(x0, u_prev, vec![p; 2]))
    }

    #[test]
    fn slow_empc_exports_its_steady_state_as_algebraic_states() {
        let (ocp, input) = slow_instance();
        let settings = SqpSettings {
            max_iter: 30,
            hessian: mpc::HessianOptions {
                economic_exact: false,
                ..Default::default()
            },
            ..SqpSettings::default()
        };
        // The description is checked against the engine inside export, converged or not.
        let inst = export_with("slow", "test", 0.0, &ocp, &input, None, settings, false).unwrap();
        let Model::SteadyStateRk4 {
            ref states,
            ref algebraic,
            ref inputs,
            ref aux,
            substeps,
            dt,
        } = inst.model
        else {
            panic!("{:?}", inst.model);
        };
        assert_eq!(states, &[16, 18, 19, 20, 22]);
        assert_eq!(algebraic.len(), NX - 5);
        assert_eq!((inputs.len(), aux.len(), substeps, dt), (NU, 1, 1, 60.0));
        assert!(inst.solution.plan.cost < inst.guess.cost);
        // The algebraic states of the guess solve (11c): the plant's fast derivatives vanish.
        let plant = Plant::default();
        for (traj, what) in [(&inst.guess, "guess"), (&inst.solution.plan, "plan")] {
            assert_eq!(traj.algebraic.len(), 1, "{what}");
            let mut x = [0.0; NX];
            for (&i, &v) in states.iter().zip(&traj.x[0]) {
                x[i] = v;
            }
            for (&i, &v) in algebraic.iter().zip(&traj.algebraic[0]) {
                x[i] = v;
            }
            let u: [f64; NU] = std::array::from_fn(|i| traj.u[0][i]);
            let st = &inst.stages[0];
            let z: [i32; NZ] = std::array::from_fn(|i| st.z[i]);
            let w: [f64; NW] = std::array::from_fn(|i| st.w[i]);
            let dx = plant.derivatives(&x, &u, &z, &w).unwrap();
            let mag = plant.typical_magnitudes(&plant.nominal().unwrap());
            for &i in algebraic {
                assert!(
                    dx[i].abs() < 1e-6 * mag[i],
                    "{what}: dx{} = {}",
                    i + 1,
                    dx[i]
                );
            }
        }
        // The terminal cost reads slow states only (no steady state at stage N).
        assert!(inst.costs[1]
            .squares
            .iter()
            .all(|s| s.signal.kind == SignalKind::X));
        let back: Instance = serde_json::from_str(&serde_json::to_string(&inst).unwrap()).unwrap();
        assert_eq!(back, inst);
        // A refused description: comfort on the wrong slow state.
        let bad = redescribed(&ocp, |o, k, p| {
            let mut o = o.clone();
            o.t_br_index = 3;
            o.stage_cost(k, p)
        });
        let err = export_with("x", "", 0.0, &bad, &input, None, settings, false).unwrap_err();
        assert!(matches!(err, ExportError::Description { .. }), "{err}");
    }

    /// `O` minimized as it is, described with `edit` applied to its stage costs: a description
    /// that drifts from the objective it describes.
    #[derive(Clone)]
    struct Redescribed<O> {
        inner: O,
        edit: fn(&O, usize, &[f64]) -> StageCost,
    }
    impl<O: Objective> Objective for Redescribed<O> {
        fn n_residuals(&self) -> usize {
            self.inner.n_residuals()
        }
        fn residuals<T: mpc::Scalar>(&self, k: usize, x: &[T], u: &[T], p: &[f64], r: &mut [T]) {
            self.inner.residuals(k, x, u, p, r)
        }
        fn economic<T: mpc::Scalar>(&self, k: usize, x: &[T], u: &[T], p: &[f64]) -> T {
            self.inner.economic(k, x, u, p)
        }
        fn n_terminal_residuals(&self) -> usize {
            self.inner.n_terminal_residuals()
        }
        fn terminal_residuals<T: mpc::Scalar>(&self, x: &[T], p: &[f64], r: &mut [T]) {
            self.inner.terminal_residuals(x, p, r)
        }
        fn terminal_economic<T: mpc::Scalar>(&self, x: &[T], p: &[f64]) -> T {
            self.inner.terminal_economic(x, p)
        }
    }
    impl<O: DescribeObjective> DescribeObjective for Redescribed<O> {
        fn stage_cost(&self, k: usize, p: &[f64]) -> StageCost {
            (self.edit)(&self.inner, k, p)
        }
        fn terminal_cost(&self, p: &[f64]) -> StageCost {
            self.inner.terminal_cost(p)
        }
    }

    /// `ocp` with its description edited by `edit`.
    fn redescribed<D: DiscreteDynamics + Clone, O: DescribeObjective + Clone>(
        ocp: &Ocp<D, O>,
        edit: fn(&O, usize, &[f64]) -> StageCost,
    ) -> Ocp<D, Redescribed<O>> {
        Ocp::new(
            ocp.dynamics.clone(),
            Redescribed {
                inner: ocp.objective.clone(),
                edit,
            },
            ocp.horizon,
            ocp.constraints.clone(),
        )
        .unwrap()
    }

    #[test]
    fn a_wrong_description_is_refused() {
        let (ocp, input) = instance_input(3);
        let drifted = redescribed(&ocp, |o, k, p| {
            let mut c = o.stage_cost(k, p);
            c.linear.pop(); // forgets the fuel of G_fm
            c
        });
        let err = export("x", "", 0.0, &drifted, &input, SqpSettings::default()).unwrap_err();
        assert!(matches!(err, ExportError::Description { .. }), "{err}");
        let mut bad = input.clone();
        bad.params.pop();
        assert!(matches!(
            export("x", "", 0.0, &ocp, &bad, SqpSettings::default()),
            Err(ExportError::Problem(_))
        ));
    }
}
