//! The prediction model of an instance ([`Model`]) and the models that can be exported
//! ([`ExportModel`]): the fast agents', the upper layer's and the slow EMPC's.

use plant_model::{Plant, NX};
use serde::{Deserialize, Serialize};

use crate::dempc::slow::{SlowModel, Y_SP as SLOW_Y_SP};
use crate::prediction::{HeldPlant, PlantSubsystem};
use crate::supervisory::upper::{UpperModel, Y_SP as UPPER_Y_SP};
use mpc::problem::DiscreteDynamics;
use mpc::Rk4;

use super::cost::StageSignals;
use super::objectives::Y_SP_NAME;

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

/// The signals of a [`PlantSubsystem`] stage whose decisions are its inputs followed by `aux`.
fn subsystem_signals(
    sub: &PlantSubsystem,
    x: &[f64],
    v: Option<&[f64]>,
    p: &[f64],
) -> StageSignals {
    let held = HeldPlant::of(p);
    let (xh, uh) = (held.x_array(), held.u_array());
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
        let held = HeldPlant::of(p);
        let (xh, uh, z, w) = (held.x_array(), held.u_array(), held.z(), held.w());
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

/// The full vector `held` with the entries `own` replaced by `v`.
pub(super) fn full<const N: usize>(held: &[f64; N], own: &[usize], v: &[f64]) -> [f64; N] {
    let mut f = *held;
    for (&i, &x) in own.iter().zip(v) {
        f[i] = x;
    }
    f
}
