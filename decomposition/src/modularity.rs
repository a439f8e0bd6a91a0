//! Directed (Leicht–Newman) modularity, paper eq. 6:
//! `M = (1/m) Σ_i Σ_j (a_ij − k^in_i k^out_j / m) δ(c_i, c_j)`, with `a_ij = 1` for an edge
//! `j -> i`. Three ways to compute it, which the tests hold against each other:
//! [`modularity_eq6`] (the double sum, O(n²)), [`modularity`] (per-community sums, O(n + m))
//! and [`ModularityState`] (incremental, O(deg) per node move).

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

/// Incremental directed modularity: community sums `T^out_c`, `T^in_c` and the internal
/// weight are updated on each node move, so a move costs O(deg(i)).
#[derive(Clone, Debug)]
pub(crate) struct ModularityState<'g> {
    g: &'g WGraph,
    labels: Vec<usize>,
    t_out: Vec<f64>,
    t_in: Vec<f64>,
    internal: f64,
    sum_tt: f64,
    /// Scratch: weight from i to each community and from each community to i.
    w_to: Vec<f64>,
    w_from: Vec<f64>,
    touched: Vec<usize>,
    mark: Vec<bool>,
}

impl<'g> ModularityState<'g> {
    /// State for `labels` (values `< g.n`).
    pub(crate) fn new(g: &'g WGraph, labels: Vec<usize>) -> Self {
        let n = g.n.max(1);
        let mut t_out = vec![0.0; n];
        let mut t_in = vec![0.0; n];
        let mut internal = 0.0;
        for i in 0..g.n {
            t_out[labels[i]] += g.k_out[i];
            t_in[labels[i]] += g.k_in[i];
            internal += g.self_w[i];
            for (j, w) in g.out(i) {
                if labels[i] == labels[j] {
                    internal += w;
                }
            }
        }
        let sum_tt = t_out.iter().zip(&t_in).map(|(a, b)| a * b).sum();
        Self {
            g,
            labels,
            t_out,
            t_in,
            internal,
            sum_tt,
            w_to: vec![0.0; n],
            w_from: vec![0.0; n],
            touched: Vec::new(),
            mark: vec![false; n],
        }
    }

    /// The current modularity.
    pub(crate) fn value(&self) -> f64 {
        let m = self.g.m;
        if m == 0.0 {
            0.0
        } else {
            self.internal / m - self.sum_tt / (m * m)
        }
    }

    /// The current labels.
    pub(crate) fn labels(&self) -> &[usize] {
        &self.labels
    }

    /// Fills the scratch with the weights between node `i` and each neighbouring community;
    /// `self.touched` then lists those communities, its own first.
    fn scan(&mut self, i: usize) {
        for &c in &self.touched {
            self.w_to[c] = 0.0;
            self.w_from[c] = 0.0;
            self.mark[c] = false;
        }
        self.touched.clear();
        let own = self.labels[i];
        self.mark[own] = true;
        self.touched.push(own);
        for (j, w) in self.g.out(i) {
            let c = self.labels[j];
            if !self.mark[c] {
                self.mark[c] = true;
                self.touched.push(c);
            }
            self.w_to[c] += w;
        }
        for (j, w) in self.g.inc(i) {
            let c = self.labels[j];
            if !self.mark[c] {
                self.mark[c] = true;
                self.touched.push(c);
            }
            self.w_from[c] += w;
        }
    }

    /// Change of modularity if `i` moved from its community to `c`, given the scratch of
    /// [`Self::scan`] for `i`.
    fn delta_scanned(&self, i: usize, c: usize) -> f64 {
        let d = self.labels[i];
        if c == d || self.g.m == 0.0 {
            return 0.0;
        }
        let m = self.g.m;
        let (ko, ki) = (self.g.k_out[i], self.g.k_in[i]);
        let d_l = (self.w_to[c] + self.w_from[c]) - (self.w_to[d] + self.w_from[d]);
        let before = self.t_out[d] * self.t_in[d] + self.t_out[c] * self.t_in[c];
        let after =
            (self.t_out[d] - ko) * (self.t_in[d] - ki) + (self.t_out[c] + ko) * (self.t_in[c] + ki);
        d_l / m - (after - before) / (m * m)
    }

    /// The best move of `i` to a neighbouring community, as `(community, delta)`; `None` when it has no neighbouring community but its own.
    pub(crate) fn best_move(&mut self, i: usize) -> Option<(usize, f64)> {
        self.scan(i);
        let own = self.labels[i];
        let mut best: Option<(usize, f64)> = None;
        for k in 1..self.touched.len() {
            let c = self.touched[k];
            if c == own {
                continue;
            }
            let d = self.delta_scanned(i, c);
            if best.is_none_or(|(_, b)| d > b) {
                best = Some((c, d));
            }
        }
        best
    }

    /// Moves node `i` to community `c`, returning the change of modularity.
    pub(crate) fn move_node(&mut self, i: usize, c: usize) -> f64 {
        self.scan(i);
        let delta = self.delta_scanned(i, c);
        let d = self.labels[i];
        if c == d {
            return 0.0;
        }
        let (ko, ki) = (self.g.k_out[i], self.g.k_in[i]);
        self.internal += (self.w_to[c] + self.w_from[c]) - (self.w_to[d] + self.w_from[d]);
        self.sum_tt -= self.t_out[d] * self.t_in[d] + self.t_out[c] * self.t_in[c];
        self.t_out[d] -= ko;
        self.t_in[d] -= ki;
        self.t_out[c] += ko;
        self.t_in[c] += ki;
        self.sum_tt += self.t_out[d] * self.t_in[d] + self.t_out[c] * self.t_in[c];
        self.labels[i] = c;
        delta
    }

    /// Recomputes the sums from scratch (removes accumulated rounding).
    pub(crate) fn resync(&mut self) {
        let labels = std::mem::take(&mut self.labels);
        *self = ModularityState::new(self.g, labels);
    }
}
