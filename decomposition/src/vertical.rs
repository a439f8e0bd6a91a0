//! Vertical decomposition by time-scale separation (paper section 3.2).
//!
//! The states are split at the largest gap of their dominant time constants (states whose
//! linearization does not decay, integrators included, count as slow); then the inputs,
//! disturbances and outputs are classified by the adjacency of the graph: an input that acts
//! directly on a slow state is slow (`u_s`), one that acts only on fast states is fast
//! (`u_f`); an output that depends on a fast state is fast (`y_f`), one that depends on slow
//! states only is slow (`y_s`). The fast graph `A_f` (section 3.3.2) is `A_e` with the rows
//! of the slow variables zeroed. The time constants come from
//! [`plant_model::analysis`] (diagonal `-1/J_ii` or eigen/participation based), which works
//! on any square Jacobian.

use serde::{Deserialize, Serialize};

use super::graph::{Graph, NodeKind};
use super::DecompositionError;

/// Time scale of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TimeScale {
    /// Slow subsystem (eq. 3).
    Slow,
    /// Fast subsystem (eq. 4).
    Fast,
}

/// Parameters of the slow/fast split.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VerticalParams {
    /// The largest gap between consecutive sorted finite time constants separates slow from
    /// fast only when the ratio across it is at least this; otherwise only the non-decaying
    /// states are slow.
    pub min_gap_ratio: f64,
}

impl Default for VerticalParams {
    fn default() -> Self {
        Self {
            min_gap_ratio: 10.0,
        }
    }
}

/// A state with its time constant, as reported.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StateTimeConstant {
    /// Node index.
    pub node: usize,
    /// Node id ("x5").
    pub id: String,
    /// Time constant in s; `None` = not decaying (integrator).
    pub tau: Option<f64>,
    /// Its time scale.
    pub scale: TimeScale,
}

/// The result of the vertical decomposition.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VerticalSplit {
    /// Time scale of every node of the graph, indexed like the graph's nodes.
    pub scale: Vec<TimeScale>,
    /// The states with their time constants.
    pub time_constants: Vec<StateTimeConstant>,
    /// `x_s`, `x_f` (node indices).
    pub slow_states: Vec<usize>,
    /// `x_f`.
    pub fast_states: Vec<usize>,
    /// `u_s`.
    pub slow_inputs: Vec<usize>,
    /// `u_f`.
    pub fast_inputs: Vec<usize>,
    /// Disturbances acting on slow states.
    pub slow_disturbances: Vec<usize>,
    /// The other disturbances.
    pub fast_disturbances: Vec<usize>,
    /// `y_s`.
    pub slow_outputs: Vec<usize>,
    /// `y_f`.
    pub fast_outputs: Vec<usize>,
    /// The time constants on both sides of the largest gap (s), when it separates.
    pub gap: Option<(f64, f64)>,
    /// `τ^f_tc`: the fast state whose time constant is closest to the mean of the fast
    /// time constants (the paper takes x5, 26 s), as `(node, τ)`.
    pub tau_fast: Option<(usize, f64)>,
    /// `τ^s_tc`: the smallest finite slow time constant (the paper's x23, 12652 s).
    pub tau_slow: Option<(usize, f64)>,
    /// `ε = τ^f_tc / τ^s_tc` (paper: 26/12652 = 0.00206).
    pub epsilon: Option<f64>,
}

impl VerticalSplit {
    /// Whether node `i` is slow.
    pub fn is_slow(&self, i: usize) -> bool {
        self.scale[i] == TimeScale::Slow
    }

    /// The fast graph `A_f`: `A_e` without the edges into slow variables (their rows zeroed).
    pub fn fast_graph(&self, graph: &Graph) -> Graph {
        graph.retain_edges(|e| !self.is_slow(e.to))
    }
}

/// Splits the states of `graph` by their time constants (`tau[k]` for the k-th state node,
/// in s, `None` = not decaying) and classifies the other variables by adjacency.
pub fn vertical_split(
    graph: &Graph,
    tau: &[Option<f64>],
    params: &VerticalParams,
) -> Result<VerticalSplit, DecompositionError> {
    let states = graph.nodes_of(NodeKind::State);
    if tau.len() != states.len() {
        return Err(DecompositionError::Shape(format!(
            "{} time constants for {} states",
            tau.len(),
            states.len()
        )));
    }
    if let Some(bad) = tau.iter().flatten().find(|t| !(t.is_finite() && **t > 0.0)) {
        return Err(DecompositionError::Parameter(format!(
            "time constant {bad} is not a positive number"
        )));
    }
    // The largest gap (as a ratio) between consecutive finite time constants.
    let mut finite: Vec<f64> = tau.iter().flatten().copied().collect();
    finite.sort_by(f64::total_cmp);
    let gap = finite
        .windows(2)
        .map(|w| (w[0], w[1]))
        .max_by(|a, b| (a.1 / a.0).total_cmp(&(b.1 / b.0)))
        .filter(|(lo, hi)| hi / lo >= params.min_gap_ratio);
    let n = graph.node_count();
    let mut scale = vec![TimeScale::Fast; n];
    for (k, &i) in states.iter().enumerate() {
        let slow = match (tau[k], gap) {
            (None, _) => true,
            (Some(t), Some((_, hi))) => t >= hi,
            (Some(_), None) => false,
        };
        if slow {
            scale[i] = TimeScale::Slow;
        }
    }
    let state_scale = scale.clone();
    let is_state = |i: usize| graph.nodes()[i].kind == NodeKind::State;
    // Outputs: fast if any fast state feeds them, slow if only slow states do.
    for i in graph.nodes_of(NodeKind::Output) {
        let preds: Vec<usize> = graph
            .predecessors(i)
            .into_iter()
            .filter(|&j| is_state(j))
            .collect();
        if !preds.is_empty() && preds.iter().all(|&j| state_scale[j] == TimeScale::Slow) {
            scale[i] = TimeScale::Slow;
        }
    }
    // Inputs and disturbances: slow if they act on a slow state, fast if they act on fast
    // states only; without state successors, by the outputs they act on.
    for i in graph
        .nodes_of(NodeKind::Input)
        .into_iter()
        .chain(graph.nodes_of(NodeKind::Disturbance))
    {
        let succ = graph.successors(i);
        let to_states: Vec<usize> = succ.iter().copied().filter(|&j| is_state(j)).collect();
        let slow = if to_states.is_empty() {
            !succ.is_empty() && succ.iter().all(|&j| scale[j] == TimeScale::Slow)
        } else {
            to_states.iter().any(|&j| state_scale[j] == TimeScale::Slow)
        };
        if slow {
            scale[i] = TimeScale::Slow;
        }
    }
    let pick = |kind: NodeKind, s: TimeScale| -> Vec<usize> {
        graph
            .nodes_of(kind)
            .into_iter()
            .filter(|&i| scale[i] == s)
            .collect()
    };
    let time_constants: Vec<StateTimeConstant> = states
        .iter()
        .enumerate()
        .map(|(k, &i)| StateTimeConstant {
            node: i,
            id: graph.nodes()[i].id.clone(),
            tau: tau[k],
            scale: scale[i],
        })
        .collect();
    let fast_tau: Vec<(usize, f64)> = time_constants
        .iter()
        .filter(|t| t.scale == TimeScale::Fast)
        .filter_map(|t| t.tau.map(|v| (t.node, v)))
        .collect();
    let tau_fast = if fast_tau.is_empty() {
        None
    } else {
        let mean = fast_tau.iter().map(|t| t.1).sum::<f64>() / fast_tau.len() as f64;
        fast_tau
            .iter()
            .copied()
            .min_by(|a, b| (a.1 - mean).abs().total_cmp(&(b.1 - mean).abs()))
    };
    let tau_slow = time_constants
        .iter()
        .filter(|t| t.scale == TimeScale::Slow)
        .filter_map(|t| t.tau.map(|v| (t.node, v)))
        .min_by(|a, b| a.1.total_cmp(&b.1));
    let epsilon = match (tau_fast, tau_slow) {
        (Some(f), Some(s)) => Some(f.1 / s.1),
        _ => None,
    };
    Ok(VerticalSplit {
        slow_states: pick(NodeKind::State, TimeScale::Slow),
        fast_states: pick(NodeKind::State, TimeScale::Fast),
        slow_inputs: pick(NodeKind::Input, TimeScale::Slow),
        fast_inputs: pick(NodeKind::Input, TimeScale::Fast),
        slow_disturbances: pick(NodeKind::Disturbance, TimeScale::Slow),
        fast_disturbances: pick(NodeKind::Disturbance, TimeScale::Fast),
        slow_outputs: pick(NodeKind::Output, TimeScale::Slow),
        fast_outputs: pick(NodeKind::Output, TimeScale::Fast),
        scale,
        time_constants,
        gap,
        tau_fast,
        tau_slow,
        epsilon,
    })
}
