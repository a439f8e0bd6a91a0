//! The whole vertical-horizontal decomposition (paper section 3, Fig. 7), and the other
//! order (horizontal first, then vertical) for the comparison of Figs. 5 and 6.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::community::{algorithm1, Algorithm1Params, CommunityResult};
use super::graph::{Graph, NodeKind};
use super::subsystem::{
    horizontal_first_subsystems, summarize, vertical_first_subsystems, OrderSummary, Subsystem,
};
use super::vertical::{vertical_split, TimeScale, VerticalParams, VerticalSplit};
use super::DecompositionError;

/// Parameters of the whole decomposition.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DecompositionParams {
    /// Algorithm 1 on `A_f` (vertical first).
    pub community: Algorithm1Params,
    /// Algorithm 1 on `A_e` (horizontal first); by default the same as `community`.
    pub community_horizontal_first: Option<Algorithm1Params>,
    /// The slow/fast split.
    pub vertical: VerticalParams,
    /// Give the fast outputs to every fast subsystem (the paper's Remark 1).
    pub share_fast_outputs: bool,
}

impl Default for DecompositionParams {
    fn default() -> Self {
        Self {
            community: Algorithm1Params::default(),
            community_horizontal_first: None,
            vertical: VerticalParams::default(),
            share_fast_outputs: true,
        }
    }
}

/// The vertical-first result (the paper's recommended order) and the horizontal-first one.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Decomposition {
    /// `A_e`.
    pub graph: Graph,
    /// The vertical split.
    pub vertical: VerticalSplit,
    /// `A_f`: `A_e` with the rows of the slow variables zeroed.
    pub fast_graph: Graph,
    /// Algorithm 1 on `A_f`.
    pub horizontal: CommunityResult,
    /// Subsystem 0 = slow, then the fast subsystems (eq. 9).
    pub subsystems: Vec<Subsystem>,
    /// Algorithm 1 on `A_e` (horizontal first).
    pub horizontal_first: CommunityResult,
    /// Its communities split by time scale.
    pub horizontal_first_subsystems: Vec<Subsystem>,
    /// Figures of both orders.
    pub comparison: Comparison,
    /// Wall time of Algorithm 1 on `A_f`, s.
    pub horizontal_seconds: f64,
}

/// The two orders side by side.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    /// Vertical first, then horizontal.
    pub vertical_first: OrderSummary,
    /// Horizontal first, then vertical.
    pub horizontal_first: OrderSummary,
}

impl Decomposition {
    /// The fast subsystems (without the slow one).
    pub fn fast_subsystems(&self) -> &[Subsystem] {
        &self.subsystems[1..]
    }

    /// The slow subsystem.
    pub fn slow_subsystem(&self) -> &Subsystem {
        &self.subsystems[0]
    }

    /// Ids of nodes.
    pub fn ids(&self, nodes: &[usize]) -> Vec<String> {
        Subsystem::ids(&self.graph, nodes)
    }

    /// The fast communities restricted to fast states and fast inputs (the content of the
    /// paper's Table 3 before Remark 1), as ids.
    pub fn fast_groups(&self) -> Vec<Vec<String>> {
        self.fast_subsystems()
            .iter()
            .map(|s| {
                let mut v = self.ids(&s.states);
                v.extend(self.ids(&s.inputs));
                v
            })
            .collect()
    }
}

/// Runs the decomposition on `graph` with the state time constants `tau` (s, `None` = not
/// decaying; one per state node in order).
pub fn decompose(
    graph: Graph,
    tau: &[Option<f64>],
    params: &DecompositionParams,
) -> Result<Decomposition, DecompositionError> {
    let vertical = vertical_split(&graph, tau, &params.vertical)?;
    let fast_graph = vertical.fast_graph(&graph);
    let start = Instant::now();
    let horizontal = algorithm1(&fast_graph, &params.community)?;
    let horizontal_seconds = start.elapsed().as_secs_f64();
    let subsystems =
        vertical_first_subsystems(&graph, &vertical, &horizontal, params.share_fast_outputs);
    let hf_params = params
        .community_horizontal_first
        .as_ref()
        .unwrap_or(&params.community);
    let horizontal_first = algorithm1(&graph, hf_params)?;
    let hf_subsystems = horizontal_first_subsystems(&graph, &vertical, &horizontal_first);
    let mixed = horizontal_first
        .communities
        .iter()
        .filter(|c| {
            let scales: Vec<TimeScale> = c
                .iter()
                .filter(|&&i| graph.nodes()[i].kind == NodeKind::State)
                .map(|&i| vertical.scale[i])
                .collect();
            scales.contains(&TimeScale::Slow) && scales.contains(&TimeScale::Fast)
        })
        .count();
    let comparison = Comparison {
        vertical_first: summarize(&graph, &subsystems, 0),
        horizontal_first: summarize(&graph, &hf_subsystems, mixed),
    };
    Ok(Decomposition {
        graph,
        vertical,
        fast_graph,
        horizontal,
        subsystems,
        horizontal_first,
        horizontal_first_subsystems: hf_subsystems,
        comparison,
        horizontal_seconds,
    })
}
