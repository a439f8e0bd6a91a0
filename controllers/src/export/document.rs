//! The exchange document: the plant's variable names, the held vectors of every stage, rate
//! limits, soft bounds, trajectories and the [`Instance`] itself.

use plant_model::variables::{DISTURBANCES, INPUTS, INTEGER_INPUTS, OUTPUTS, STATES};
use plant_model::Params;
use serde::{Deserialize, Serialize};

use super::cost::StageCost;
use super::model::Model;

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
    pub(super) fn plant() -> Self {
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
