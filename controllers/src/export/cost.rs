//! The objective as data: named plant signals, weighted squares and linear terms per stage
//! ([`StageCost`]), and the trait of the objectives that can state theirs
//! ([`DescribeObjective`]).

use plant_model::variables::{INPUTS, OUTPUTS, STATES};
use plant_model::{NU, NX, NY};
use serde::{Deserialize, Serialize};

use mpc::problem::Objective;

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
