//! Directed (Leicht–Newman) modularity, paper eq. 6:
//! `M = (1/m) Σ_i Σ_j (a_ij − k^in_i k^out_j / m) δ(c_i, c_j)`, with `a_ij = 1` for an edge
//! `j -> i`. Three ways to compute it, which the tests hold against each other:
//! [`modularity_eq6`] (the double sum, O(n²)), [`modularity`] (per-community sums, O(n + m))
//! and the search's incremental state (`search::SearchState`, O(deg) per node move).

use super::csr::WGraph;
use super::graph::Graph;

/// Modularity of eq. 6 for a labelling of every node of `graph` (`labels[i]` = community
/// tag `c_i`, any `usize`), by per-community sums. Zero for a graph without edges.
pub fn modularity(graph: &Graph, labels: &[usize]) -> f64 {
    let members: Vec<usize> = (0..graph.node_count()).collect();
    let wg = WGraph::from_graph(graph, &members);
    let compact = compact_labels(labels);
    wg.modularity(&compact)
}

/// Eq. 6 exactly as printed: the double sum over the adjacency matrix. O(n²); for tests
/// and small graphs.
pub fn modularity_eq6(graph: &Graph, labels: &[usize]) -> f64 {
    let m = graph.edge_count() as f64;
    if m == 0.0 {
        return 0.0;
    }
    let a = graph.adjacency_matrix();
    let (k_in, k_out) = graph.degrees();
    let n = graph.node_count();
    let mut sum = 0.0;
    for i in 0..n {
        for j in 0..n {
            if labels[i] == labels[j] {
                sum += f64::from(a[(i, j)]) - (k_in[i] * k_out[j]) as f64 / m;
            }
        }
    }
    sum / m
}

/// Relabels to `0..k` in order of first appearance.
pub(crate) fn compact_labels(labels: &[usize]) -> Vec<usize> {
    let max = labels.iter().copied().max().unwrap_or(0);
    if max <= 4 * labels.len() {
        let mut map = vec![usize::MAX; max + 1];
        let mut next = 0;
        return labels
            .iter()
            .map(|&l| {
                if map[l] == usize::MAX {
                    map[l] = next;
                    next += 1;
                }
                map[l]
            })
            .collect();
    }
    let mut map = std::collections::HashMap::new();
    labels
        .iter()
        .map(|&l| {
            let next = map.len();
            *map.entry(l).or_insert(next)
        })
        .collect()
}
