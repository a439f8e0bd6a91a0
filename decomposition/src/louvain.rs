//! The fast unfolding of Blondel et al. (2008) with the directed modularity of eq. 6: Step 2.2
//! of Algorithm 1, and [`louvain`], one run of it on a graph of any size.
//!
//! Local moving takes each node to the neighbouring community of largest gain, in O(degree)
//! per node ([`ModularityState`]: the gain of moving `i` from `d` to `c` is
//! `(w_ic + w_ci - w_id - w_di)/m - ΔΣ_c T^out_c T^in_c / m²` from the community sums); a level
//! ends when a full pass moves nothing (or gains less than `min_pass_gain`), then the
//! communities are aggregated (O(n + m)) and the next level starts, until a level gains nothing.

use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::csr::WGraph;
use super::modularity::{compact_labels, ModularityState};

/// A modularity gain below this is treated as no gain (the paper's `M(k) = M(k-1)`).
const TOL: f64 = 1e-12;

/// Local moving: each node (in `order`, else in index order) to its best neighbouring
/// community while that gains, until a full pass moves nothing or gains less than
/// `min_pass_gain`. True when some node moved.
fn local_moving(
    st: &mut ModularityState<'_>,
    n: usize,
    order: Option<&[u32]>,
    min_pass_gain: f64,
) -> bool {
    let mut moved_any = false;
    loop {
        let before = st.value();
        let mut moved = false;
        let mut visit = |i: usize| {
            if let Some((c, d)) = st.best_move(i) {
                if d > TOL {
                    st.move_node(i, c);
                    moved = true;
                }
            }
        };
        match order {
            Some(order) => order.iter().for_each(|&i| visit(i as usize)),
            None => (0..n).for_each(visit),
        }
        if !moved {
            break;
        }
        moved_any = true;
        if st.value() - before < min_pass_gain {
            break;
        }
    }
    st.resync();
    moved_any
}

/// Local moving in index order until a full pass moves nothing. True when some node moved.
pub(crate) fn greedy_moves(st: &mut ModularityState<'_>, n: usize) -> bool {
    local_moving(st, n, None, 0.0)
}

/// Step 2.2 in index order: compact labels of the nodes of `g` and their number.
pub(crate) fn fast_unfolding(g: &WGraph) -> (Vec<usize>, usize) {
    let (labels, k, _) = unfold(g, None, 0.0);
    (labels, k)
}

/// The fast unfolding with the first level's nodes visited in `order` (index order at the
/// aggregated levels). Returns compact labels, their number and the number of levels.
fn unfold(g: &WGraph, order: Option<&[u32]>, min_pass_gain: f64) -> (Vec<usize>, usize, usize) {
    let mut node_labels: Vec<usize> = (0..g.n).collect();
    let mut k = g.n;
    let mut levels = 0;
    let mut level: Option<WGraph> = None;
    loop {
        let current = level.as_ref().unwrap_or(g);
        let mut st = ModularityState::new(current, (0..current.n).collect());
        let first_order = if levels == 0 { order } else { None };
        if !local_moving(&mut st, current.n, first_order, min_pass_gain) {
            break;
        }
        levels += 1;
        let compact = compact_labels(st.labels());
        drop(st);
        k = compact.iter().copied().max().map_or(0, |l| l + 1);
        for l in &mut node_labels {
            *l = compact[*l];
        }
        let next = current.aggregate(&compact, k);
        level = Some(next);
    }
    (node_labels, k, levels)
}

/// Settings of one [`louvain`] run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LouvainParams {
    /// Seed of the random node order of the first level (ChaCha8).
    pub seed: u64,
    /// A level's local moving stops once a full pass gains less modularity than this (0: only
    /// when a pass moves nothing, as Algorithm 1 does).
    pub min_pass_gain: f64,
    /// End with local moving of the original nodes between the final communities (the
    /// node-level polishing of Algorithm 1's refinement, without Kernighan–Lin).
    pub refine: bool,
}

impl Default for LouvainParams {
    fn default() -> Self {
        Self {
            seed: 0,
            min_pass_gain: 0.0,
            refine: true,
        }
    }
}

/// The partition found by [`louvain`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LouvainResult {
    /// Compact community label of every node (`0..communities`).
    pub labels: Vec<usize>,
    /// Number of communities.
    pub communities: usize,
    /// Directed modularity (eq. 6) of the partition.
    pub modularity: f64,
    /// Number of aggregation levels that gained.
    pub levels: usize,
}

/// One run of the fast unfolding on `g` (Steps 2.1 and 2.2 of Algorithm 1 for one random
/// node order, without the community cap), O(m) per pass; for graphs far beyond the size at
/// which Algorithm 1's restarts and enumerations are affordable.
pub fn louvain(g: &WGraph, params: &LouvainParams) -> LouvainResult {
    let mut order: Vec<u32> = (0..g.n as u32).collect();
    order.shuffle(&mut ChaCha8Rng::seed_from_u64(params.seed));
    let (mut labels, mut k, levels) = unfold(g, Some(&order), params.min_pass_gain);
    if params.refine && levels > 1 {
        let mut st = ModularityState::new(g, labels);
        local_moving(&mut st, g.n, Some(&order), params.min_pass_gain);
        labels = compact_labels(st.labels());
        k = labels.iter().copied().max().map_or(0, |l| l + 1);
    }
    LouvainResult {
        modularity: g.modularity(&labels),
        communities: k,
        labels,
        levels,
    }
}

#[cfg(test)]
mod tests {
    use super::super::planted::{normalized_mutual_information, planted_graph, PlantedParams};
    use super::*;

    fn planted(n: usize, seed: u64) -> (WGraph, Vec<usize>) {
        let p = planted_graph(&PlantedParams::benchmark(n, seed)).unwrap();
        let g = WGraph::from_unit_edges(p.nodes, &p.edges).unwrap();
        (g, p.communities.iter().map(|&c| c as usize).collect())
    }

    #[test]
    fn aggregation_keeps_the_modularity_of_every_coarser_partition() {
        let (g, truth) = planted(2000, 1);
        let k = truth.iter().max().unwrap() + 1;
        let agg = g.aggregate(&truth, k);
        assert!((agg.total_weight() - g.total_weight()).abs() < 1e-9);
        let identity: Vec<usize> = (0..k).collect();
        assert!((agg.modularity(&identity) - g.modularity(&truth)).abs() < 1e-12);
        let halves: Vec<usize> = (0..k).map(|c| c % 2).collect();
        let coarse: Vec<usize> = truth.iter().map(|&c| c % 2).collect();
        assert!((agg.modularity(&halves) - g.modularity(&coarse)).abs() < 1e-12);
        // The weighted constructor agrees with the unit-edge one.
        let p = planted_graph(&PlantedParams::benchmark(2000, 1)).unwrap();
        let h = WGraph::from_edges(
            p.nodes,
            p.edges.iter().map(|&(a, b)| (a as usize, b as usize, 1.0)),
        );
        assert_eq!(h.edge_count(), g.edge_count());
        assert!((h.modularity(&truth) - g.modularity(&truth)).abs() < 1e-15);
    }

    #[test]
    fn louvain_recovers_planted_communities() {
        let (g, truth) = planted(20_000, 7);
        let r = louvain(&g, &LouvainParams::default());
        assert!((r.modularity - g.modularity(&r.labels)).abs() < 1e-12);
        let nmi = normalized_mutual_information(&r.labels, &truth).unwrap();
        assert!(nmi > 0.9, "NMI {nmi}");
        // At least as modular as the planted partition, up to a small shortfall.
        assert!(r.modularity > g.modularity(&truth) - 0.01);
        assert_eq!(
            louvain(&g, &LouvainParams::default()),
            r,
            "seeded runs repeat"
        );
    }
}
