//! Subsystem objects for the distributed controllers (paper eq. 3 for the slow subsystem,
//! eq. 9 and Table 3 for the fast subsystems), and the comparison of the two decomposition
//! orders (paper Figs. 5 and 6).

use serde::{Deserialize, Serialize};

use super::community::CommunityResult;
use super::graph::{Graph, NodeKind};
use super::vertical::{TimeScale, VerticalSplit};

/// One subsystem: its own variables and the coupling variables it receives from the others.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Subsystem {
    /// "slow", "fast 1", ... (vertical first) or "H2 slow", ... (horizontal first).
    pub name: String,
    /// Time scale of its states.
    pub scale: TimeScale,
    /// Its states `x_{f_j}` (node indices).
    pub states: Vec<usize>,
    /// The manipulated inputs its agent optimizes, `u_{f_j}`.
    pub inputs: Vec<usize>,
    /// Disturbances assigned to it.
    pub disturbances: Vec<usize>,
    /// Its outputs `y_{f_j}` (including outputs shared by Remark 1).
    pub outputs: Vec<usize>,
    /// `x̄_{f_j}`: states of other subsystems that act directly on its states or outputs.
    pub coupled_states: Vec<usize>,
    /// `ū_{f_j}`: inputs of other subsystems that act directly on its states or outputs.
    pub coupled_inputs: Vec<usize>,
    /// Disturbances of other subsystems that act directly on its states or outputs.
    pub coupled_disturbances: Vec<usize>,
    /// Indices (in the same subsystem list) of the subsystems those coupling variables
    /// belong to.
    pub neighbours: Vec<usize>,
}

impl Subsystem {
    /// Ids of a list of node indices ("x1", ...).
    pub fn ids(graph: &Graph, nodes: &[usize]) -> Vec<String> {
        nodes.iter().map(|&i| graph.nodes()[i].id.clone()).collect()
    }
}

/// Builds subsystems from a node-to-subsystem assignment (`owner[i]`, `None` for nodes that
/// belong to none) and fills the coupling variables from the edges of `graph` (the full
/// `A_e`, so that slow states acting on fast ones appear in `x̄`, as in the paper's
/// `x̄_{f_2} ∋ x_s`). `shared_outputs` are added to the outputs of every subsystem listed in
/// `share_with` (the paper's Remark 1).
pub(crate) fn build_subsystems(
    graph: &Graph,
    names: Vec<(String, TimeScale)>,
    owner: &[Option<usize>],
    shared_outputs: &[usize],
    share_with: &[usize],
) -> Vec<Subsystem> {
    let mut subs: Vec<Subsystem> = names
        .into_iter()
        .map(|(name, scale)| Subsystem {
            name,
            scale,
            states: Vec::new(),
            inputs: Vec::new(),
            disturbances: Vec::new(),
            outputs: Vec::new(),
            coupled_states: Vec::new(),
            coupled_inputs: Vec::new(),
            coupled_disturbances: Vec::new(),
            neighbours: Vec::new(),
        })
        .collect();
    for (i, node) in graph.nodes().iter().enumerate() {
        if let Some(s) = owner[i] {
            let list = match node.kind {
                NodeKind::State => &mut subs[s].states,
                NodeKind::Input => &mut subs[s].inputs,
                NodeKind::Disturbance => &mut subs[s].disturbances,
                NodeKind::Output => &mut subs[s].outputs,
            };
            list.push(i);
        }
    }
    for &s in share_with {
        for &y in shared_outputs {
            if !subs[s].outputs.contains(&y) {
                subs[s].outputs.push(y);
            }
        }
        subs[s].outputs.sort_unstable();
    }
    for (s, sub) in subs.iter_mut().enumerate() {
        let own: Vec<usize> = sub.states.iter().chain(&sub.outputs).copied().collect();
        let mut neighbours = Vec::new();
        for e in graph.edges() {
            if !own.contains(&e.to) || owner[e.from] == Some(s) {
                continue;
            }
            let list = match graph.nodes()[e.from].kind {
                NodeKind::State => &mut sub.coupled_states,
                NodeKind::Input => &mut sub.coupled_inputs,
                NodeKind::Disturbance => &mut sub.coupled_disturbances,
                NodeKind::Output => continue,
            };
            if !list.contains(&e.from) {
                list.push(e.from);
            }
            if let Some(o) = owner[e.from] {
                neighbours.push(o);
            }
        }
        sub.coupled_states.sort_unstable();
        sub.coupled_inputs.sort_unstable();
        sub.coupled_disturbances.sort_unstable();
        neighbours.sort_unstable();
        neighbours.dedup();
        sub.neighbours = neighbours;
    }
    subs
}

/// The vertical-first subsystems: subsystem 0 is the slow one (all slow variables), then one
/// fast subsystem per community of `A_f`, holding the community's fast variables. Fast
/// variables isolated in `A_f` become subsystems of their own. With `share_fast_outputs` the
/// fast outputs are given to every fast subsystem (Remark 1).
pub fn vertical_first_subsystems(
    graph: &Graph,
    vertical: &VerticalSplit,
    fast_communities: &CommunityResult,
    share_fast_outputs: bool,
) -> Vec<Subsystem> {
    let n = graph.node_count();
    let mut owner: Vec<Option<usize>> = vec![None; n];
    let mut names = vec![("slow".to_string(), TimeScale::Slow)];
    for (i, o) in owner.iter_mut().enumerate() {
        if vertical.is_slow(i) {
            *o = Some(0);
        }
    }
    for members in &fast_communities.communities {
        let fast: Vec<usize> = members
            .iter()
            .copied()
            .filter(|&i| !vertical.is_slow(i))
            .collect();
        if fast.is_empty() {
            continue;
        }
        let s = names.len();
        names.push((format!("fast {s}"), TimeScale::Fast));
        for i in fast {
            owner[i] = Some(s);
        }
    }
    for &i in &fast_communities.isolated {
        if !vertical.is_slow(i) && graph.nodes()[i].kind == NodeKind::State {
            let s = names.len();
            names.push((format!("fast {s}"), TimeScale::Fast));
            owner[i] = Some(s);
        }
    }
    let fast_subs: Vec<usize> = (1..names.len()).collect();
    let shared = if share_fast_outputs {
        vertical.fast_outputs.clone()
    } else {
        Vec::new()
    };
    build_subsystems(graph, names, &owner, &shared, &fast_subs)
}

/// The horizontal-first subsystems (paper Fig. 5, lower): each community of `A_e` is split
/// by the time scale of its variables into a slow and a fast part (empty parts dropped).
pub fn horizontal_first_subsystems(
    graph: &Graph,
    vertical: &VerticalSplit,
    communities: &CommunityResult,
) -> Vec<Subsystem> {
    let n = graph.node_count();
    let mut owner: Vec<Option<usize>> = vec![None; n];
    let mut names = Vec::new();
    let groups = communities
        .communities
        .iter()
        .cloned()
        .chain(communities.isolated.iter().map(|&i| vec![i]))
        .filter(|c| c.iter().any(|&i| graph.nodes()[i].kind == NodeKind::State));
    for (c, members) in groups.enumerate() {
        for scale in [TimeScale::Slow, TimeScale::Fast] {
            let part: Vec<usize> = members
                .iter()
                .copied()
                .filter(|&i| vertical.scale[i] == scale)
                .collect();
            if part.is_empty() {
                continue;
            }
            let s = names.len();
            let tag = if scale == TimeScale::Slow {
                "slow"
            } else {
                "fast"
            };
            names.push((format!("H{} {tag}", c + 1), scale));
            for i in part {
                owner[i] = Some(s);
            }
        }
    }
    build_subsystems(graph, names, &owner, &[], &[])
}

/// Figures of a set of subsystems for the comparison of the two orders (paper Fig. 6
/// discussion: evenness, slow states spread over several subsystems, communication).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OrderSummary {
    /// Number of subsystems with at least one state.
    pub subsystems: usize,
    /// States per subsystem.
    pub states_per_subsystem: Vec<usize>,
    /// Subsystems holding slow states.
    pub slow_subsystems: usize,
    /// Subsystems holding exactly one state.
    pub single_state_subsystems: usize,
    /// Communities whose states mix both time scales before the split (horizontal first)
    /// or zero (vertical first, where that cannot happen).
    pub mixed_time_scale_communities: usize,
    /// Edges of `A_e` between variables owned by different subsystems.
    pub coupling_edges: usize,
    /// Ordered pairs of subsystems linked by at least one such edge (exchange channels).
    pub coupling_links: usize,
}

/// Summarizes a list of subsystems over `graph`.
pub fn summarize(graph: &Graph, subs: &[Subsystem], mixed: usize) -> OrderSummary {
    let n = graph.node_count();
    let mut owner = vec![None; n];
    for (s, sub) in subs.iter().enumerate() {
        for &i in sub
            .states
            .iter()
            .chain(&sub.inputs)
            .chain(&sub.disturbances)
        {
            owner[i] = Some(s);
        }
        for &y in &sub.outputs {
            owner[y].get_or_insert(s);
        }
    }
    let mut links = std::collections::BTreeSet::new();
    let mut coupling_edges = 0;
    for e in graph.edges() {
        if let (Some(a), Some(b)) = (owner[e.from], owner[e.to]) {
            if a != b {
                coupling_edges += 1;
                links.insert((a, b));
            }
        }
    }
    let with_states: Vec<&Subsystem> = subs.iter().filter(|s| !s.states.is_empty()).collect();
    OrderSummary {
        subsystems: with_states.len(),
        states_per_subsystem: with_states.iter().map(|s| s.states.len()).collect(),
        slow_subsystems: with_states
            .iter()
            .filter(|s| s.scale == TimeScale::Slow)
            .count(),
        single_state_subsystems: with_states.iter().filter(|s| s.states.len() == 1).count(),
        mixed_time_scale_communities: mixed,
        coupling_edges,
        coupling_links: links.len(),
    }
}
