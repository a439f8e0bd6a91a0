//! The fast unfolding of Blondel et al. (2008) with the directed modularity of eq. 6: Step 2.2
//! of Algorithm 1, and [`louvain`], one run of it on a graph of any size.
//!
//! Local moving takes each node to the neighbouring community of largest gain, in O(degree)
//! per node (the gain and the symmetric working graph: [`super::search`]); a level ends when
//! no node gains by moving, then the communities are aggregated (O(n + m)) and the next level
//! starts, until a level gains nothing. Algorithm 1 sweeps over all nodes until a sweep moves
//! none; [`louvain`] revisits only the neighbours of nodes that moved.

use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::csr::WGraph;
use super::search::{unfold, Moving, SearchState, SymGraph};

/// Settings of one [`louvain`] run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LouvainParams {
    /// Seed of the random node order of the first level (ChaCha8).
    pub seed: u64,
    /// End with local moving of the original nodes between the final communities (the
    /// node-level polishing of Algorithm 1's refinement, without Kernighan–Lin).
    pub refine: bool,
}

impl Default for LouvainParams {
    fn default() -> Self {
        Self {
            seed: 0,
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
/// node order, without the community cap), with the fast local moving (a queue of nodes to
/// revisit) at every level; O(m) per sweep, for graphs far beyond the size at which Algorithm
/// 1's restarts and enumerations are affordable.
pub fn louvain(g: &WGraph, params: &LouvainParams) -> LouvainResult {
    let sg = SymGraph::from_directed(g);
    let mut order: Vec<u32> = (0..g.n as u32).collect();
    order.shuffle(&mut ChaCha8Rng::seed_from_u64(params.seed));
    let (mut labels, mut k, levels) = unfold(&sg, Some(&order), Moving::Queue);
    if params.refine && levels > 1 {
        let mut st = SearchState::new(&sg, labels);
        st.queue_moving(Some(&order));
        let (l, count) = super::search::compact(&st.into_labels());
        labels = l;
        k = count;
    }
    drop(sg);
    let labels: Vec<usize> = labels.into_iter().map(|l| l as usize).collect();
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
