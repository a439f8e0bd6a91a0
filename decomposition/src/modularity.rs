//! Directed (Leicht–Newman) modularity, paper eq. 6:
//! `M = (1/m) Σ_i Σ_j (a_ij − k^in_i k^out_j / m) δ(c_i, c_j)`, with `a_ij = 1` for an edge
//! `j -> i`. Three ways to compute it, which the tests hold against each other:
//! [`modularity_eq6`] (the double sum, O(n²)), [`modularity`] (per-community sums, O(n + m))
//! and [`ModularityState`] (incremental, O(deg) per node move).

use super::graph::Graph;

/// A weighted directed graph with self-loops, the working form of the community search
/// (aggregated levels of the fast unfolding carry weights and self-loops).
#[derive(Clone, Debug)]
pub(crate) struct WGraph {
    pub(crate) n: usize,
    /// `out[i]`: `(j, w)` for the edges `i -> j`, `j != i`.
    pub(crate) out: Vec<Vec<(usize, f64)>>,
    /// `inc[i]`: `(j, w)` for the edges `j -> i`, `j != i`.
    pub(crate) inc: Vec<Vec<(usize, f64)>>,
    /// Self-loop weight of each node.
    pub(crate) self_w: Vec<f64>,
    /// Weighted out- and in-degree (self-loop included).
    pub(crate) k_out: Vec<f64>,
    pub(crate) k_in: Vec<f64>,
    /// Total edge weight `m`.
    pub(crate) m: f64,
}

impl WGraph {
    /// Builds from weighted edges `(from, to, w)`; parallel edges add up.
    pub(crate) fn from_edges(
        n: usize,
        edges: impl IntoIterator<Item = (usize, usize, f64)>,
    ) -> Self {
        let mut out: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
        let mut self_w = vec![0.0; n];
        for (a, b, w) in edges {
            if a == b {
                self_w[a] += w;
            } else {
                out[a].push((b, w));
            }
        }
        for list in &mut out {
            list.sort_unstable_by_key(|&(j, _)| j);
            let mut merged: Vec<(usize, f64)> = Vec::with_capacity(list.len());
            for &(j, w) in list.iter() {
                match merged.last_mut() {
                    Some((lj, lw)) if *lj == j => *lw += w,
                    _ => merged.push((j, w)),
                }
            }
            *list = merged;
        }
        let mut inc: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
        for (a, list) in out.iter().enumerate() {
            for &(b, w) in list {
                inc[b].push((a, w));
            }
        }
        let mut k_out = self_w.clone();
        let mut k_in = self_w.clone();
        let mut m: f64 = self_w.iter().sum();
        for (a, list) in out.iter().enumerate() {
            for &(b, w) in list {
                k_out[a] += w;
                k_in[b] += w;
                m += w;
            }
        }
        Self {
            n,
            out,
            inc,
            self_w,
            k_out,
            k_in,
            m,
        }
    }

    /// The unweighted graph's working form restricted to `members` (new index = position).
    pub(crate) fn from_graph(graph: &Graph, members: &[usize]) -> Self {
        let mut pos = vec![usize::MAX; graph.node_count()];
        for (k, &i) in members.iter().enumerate() {
            pos[i] = k;
        }
        let edges = graph
            .edges()
            .iter()
            .filter(|e| pos[e.from] != usize::MAX && pos[e.to] != usize::MAX)
            .map(|e| (pos[e.from], pos[e.to], 1.0));
        Self::from_edges(members.len(), edges)
    }

    /// The graph with node `i` renamed `perm[i]`.
    pub(crate) fn permuted(&self, perm: &[usize]) -> Self {
        let edges = (0..self.n).flat_map(|i| {
            self.out[i]
                .iter()
                .map(move |&(j, w)| (perm[i], perm[j], w))
                .chain(std::iter::once((perm[i], perm[i], self.self_w[i])).filter(|e| e.2 != 0.0))
        });
        Self::from_edges(self.n, edges)
    }

    /// One node per community of `labels` (labels must be `0..k`), edge weights summed,
    /// internal edges becoming self-loops.
    pub(crate) fn aggregate(&self, labels: &[usize], k: usize) -> Self {
        let edges = (0..self.n).flat_map(|i| {
            self.out[i]
                .iter()
                .map(move |&(j, w)| (labels[i], labels[j], w))
                .chain(
                    std::iter::once((labels[i], labels[i], self.self_w[i])).filter(|e| e.2 != 0.0),
                )
        });
        Self::from_edges(k, edges)
    }

    /// Modularity of a labelling (any labels `< n`), by per-community sums.
    pub(crate) fn modularity(&self, labels: &[usize]) -> f64 {
        if self.m == 0.0 {
            return 0.0;
        }
        let k = labels.iter().copied().max().map_or(0, |l| l + 1);
        let mut t_out = vec![0.0; k];
        let mut t_in = vec![0.0; k];
        let mut internal = 0.0;
        for i in 0..self.n {
            t_out[labels[i]] += self.k_out[i];
            t_in[labels[i]] += self.k_in[i];
            internal += self.self_w[i];
            for &(j, w) in &self.out[i] {
                if labels[i] == labels[j] {
                    internal += w;
                }
            }
        }
        let tt: f64 = t_out.iter().zip(&t_in).map(|(a, b)| a * b).sum();
        internal / self.m - tt / (self.m * self.m)
    }
}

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
            for &(j, w) in &g.out[i] {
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
        for &(j, w) in &self.g.out[i] {
            let c = self.labels[j];
            if !self.mark[c] {
                self.mark[c] = true;
                self.touched.push(c);
            }
            self.w_to[c] += w;
        }
        for &(j, w) in &self.g.inc[i] {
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
