//! The working form of the community search: a weighted directed graph with self-loops, its
//! out- and in-adjacency in compressed sparse rows (one offset array and flat `u32` index and
//! `f64` weight arrays per direction, rows sorted by neighbour). Aggregated levels of the fast
//! unfolding carry weights and self-loops. Building, aggregating and permuting are O(n + m)
//! (plus sorting each row), so graphs of millions of edges fit in a few hundred MB.

use super::graph::Graph;
use super::DecompositionError;

/// A weighted directed graph in compressed sparse rows.
#[derive(Clone, Debug)]
pub struct WGraph {
    /// Number of nodes.
    pub(crate) n: usize,
    /// `out_start[i]..out_start[i + 1]` indexes the out-edges of `i` in `out_to`/`out_w`.
    out_start: Vec<usize>,
    out_to: Vec<u32>,
    out_w: Vec<f64>,
    /// The same for the in-edges (`in_from[e]` is the source of an edge into `i`).
    in_start: Vec<usize>,
    in_from: Vec<u32>,
    in_w: Vec<f64>,
    /// Self-loop weight of each node.
    pub(crate) self_w: Vec<f64>,
    /// Weighted out- and in-degree (self-loop included).
    pub(crate) k_out: Vec<f64>,
    pub(crate) k_in: Vec<f64>,
    /// Total edge weight `m` (self-loops included).
    pub(crate) m: f64,
}

/// Exclusive prefix sums of `counts` (length `n + 1`).
fn offsets(counts: &[usize]) -> Vec<usize> {
    let mut start = Vec::with_capacity(counts.len() + 1);
    let mut acc = 0;
    start.push(0);
    for &c in counts {
        acc += c;
        start.push(acc);
    }
    start
}

impl WGraph {
    /// Builds from weighted edges `(from, to, w)`; parallel edges add up, `from == to` is a
    /// self-loop.
    pub(crate) fn from_edges(
        n: usize,
        edges: impl IntoIterator<Item = (usize, usize, f64)>,
    ) -> Self {
        let mut self_w = vec![0.0; n];
        let mut pairs: Vec<(usize, usize, f64)> = Vec::new();
        for (a, b, w) in edges {
            if a == b {
                self_w[a] += w;
            } else {
                pairs.push((a, b, w));
            }
        }
        let mut counts = vec![0usize; n];
        for &(a, _, _) in &pairs {
            counts[a] += 1;
        }
        let start = offsets(&counts);
        let mut fill = start.clone();
        let mut row: Vec<(u32, f64)> = vec![(0, 0.0); pairs.len()];
        for (a, b, w) in pairs {
            row[fill[a]] = (b as u32, w);
            fill[a] += 1;
        }
        Self::from_rows(n, &start, row, self_w)
    }

    /// Builds from unit-weight edges `(from, to)` of `n` nodes (duplicates add up, self-loops
    /// become self weights), without an intermediate weighted copy: the form for large
    /// generated graphs.
    ///
    /// # Errors
    /// [`DecompositionError::EdgeOutOfRange`] for an endpoint `>= n`, and
    /// [`DecompositionError::TooLarge`] beyond `u32` node indices.
    pub fn from_unit_edges(n: usize, edges: &[(u32, u32)]) -> Result<Self, DecompositionError> {
        if n > u32::MAX as usize {
            return Err(DecompositionError::TooLarge {
                nodes: n,
                what: "32-bit node indices of the community search",
            });
        }
        let mut self_w = vec![0.0; n];
        let mut counts = vec![0usize; n];
        for &(a, b) in edges {
            if a as usize >= n || b as usize >= n {
                return Err(DecompositionError::EdgeOutOfRange {
                    from: a as usize,
                    to: b as usize,
                    nodes: n,
                });
            }
            if a == b {
                self_w[a as usize] += 1.0;
            } else {
                counts[a as usize] += 1;
            }
        }
        let start = offsets(&counts);
        let mut fill = start.clone();
        let mut to = vec![0u32; start[n]];
        for &(a, b) in edges {
            if a != b {
                to[fill[a as usize]] = b;
                fill[a as usize] += 1;
            }
        }
        drop(fill);
        // Sort each row and merge duplicates in place.
        let mut out_start = Vec::with_capacity(n + 1);
        let mut out_w = Vec::with_capacity(to.len());
        let mut write = 0;
        out_start.push(0);
        for i in 0..n {
            let (lo, hi) = (start[i], start[i + 1]);
            to[lo..hi].sort_unstable();
            let mut r = lo;
            while r < hi {
                let t = to[r];
                let mut w = 0.0;
                while r < hi && to[r] == t {
                    w += 1.0;
                    r += 1;
                }
                to[write] = t;
                out_w.push(w);
                write += 1;
            }
            out_start.push(write);
        }
        to.truncate(write);
        to.shrink_to_fit();
        Ok(Self::finish(n, out_start, to, out_w, self_w))
    }

    /// Rows given as `start` offsets into unsorted `(to, w)` entries: sorts each row by `to`
    /// (stable), merges parallel edges and builds the in-adjacency.
    fn from_rows(n: usize, start: &[usize], mut row: Vec<(u32, f64)>, self_w: Vec<f64>) -> Self {
        let mut out_start = Vec::with_capacity(n + 1);
        let mut out_to = Vec::with_capacity(row.len());
        let mut out_w = Vec::with_capacity(row.len());
        out_start.push(0);
        for i in 0..n {
            let slice = &mut row[start[i]..start[i + 1]];
            slice.sort_by_key(|&(j, _)| j);
            for &(j, w) in slice.iter() {
                if out_to.len() > out_start[i] && out_to.last() == Some(&j) {
                    *out_w.last_mut().expect("parallel to out_to") += w;
                } else {
                    out_to.push(j);
                    out_w.push(w);
                }
            }
            out_start.push(out_to.len());
        }
        Self::finish(n, out_start, out_to, out_w, self_w)
    }

    /// The in-adjacency (rows sorted by source), degrees and `m` from the out-adjacency.
    fn finish(
        n: usize,
        out_start: Vec<usize>,
        out_to: Vec<u32>,
        out_w: Vec<f64>,
        self_w: Vec<f64>,
    ) -> Self {
        let mut counts = vec![0usize; n];
        for &j in &out_to {
            counts[j as usize] += 1;
        }
        let in_start = offsets(&counts);
        drop(counts);
        let mut fill = in_start.clone();
        let mut in_from = vec![0u32; out_to.len()];
        let mut in_w = vec![0.0; out_to.len()];
        let mut k_out = self_w.clone();
        let mut k_in = self_w.clone();
        let mut m: f64 = self_w.iter().sum();
        for i in 0..n {
            for e in out_start[i]..out_start[i + 1] {
                let (j, w) = (out_to[e] as usize, out_w[e]);
                in_from[fill[j]] = i as u32;
                in_w[fill[j]] = w;
                fill[j] += 1;
                k_out[i] += w;
                k_in[j] += w;
                m += w;
            }
        }
        Self {
            n,
            out_start,
            out_to,
            out_w,
            in_start,
            in_from,
            in_w,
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

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.n
    }

    /// Total edge weight `m`.
    pub fn total_weight(&self) -> f64 {
        self.m
    }

    /// Number of stored directed edges between distinct nodes.
    pub fn edge_count(&self) -> usize {
        self.out_to.len()
    }

    /// The out-edges `(j, w)` of `i` (`j != i`), by increasing `j`.
    pub(crate) fn out(&self, i: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let r = self.out_start[i]..self.out_start[i + 1];
        self.out_to[r.clone()]
            .iter()
            .zip(&self.out_w[r])
            .map(|(&j, &w)| (j as usize, w))
    }

    /// The in-edges `(j, w)` of `i` (edges `j -> i`, `j != i`), by increasing `j`.
    pub(crate) fn inc(&self, i: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let r = self.in_start[i]..self.in_start[i + 1];
        self.in_from[r.clone()]
            .iter()
            .zip(&self.in_w[r])
            .map(|(&j, &w)| (j as usize, w))
    }

    /// The graph with node `i` renamed `perm[i]` (`perm` a permutation of `0..n`).
    pub(crate) fn permuted(&self, perm: &[usize]) -> Self {
        let mut inverse = vec![0usize; self.n];
        for (i, &p) in perm.iter().enumerate() {
            inverse[p] = i;
        }
        let mut out_start = Vec::with_capacity(self.n + 1);
        let mut out_to = Vec::with_capacity(self.out_to.len());
        let mut out_w = Vec::with_capacity(self.out_to.len());
        let mut self_w = Vec::with_capacity(self.n);
        let mut row: Vec<(u32, f64)> = Vec::new();
        out_start.push(0);
        for &i in &inverse {
            row.clear();
            row.extend(self.out(i).map(|(j, w)| (perm[j] as u32, w)));
            row.sort_unstable_by_key(|&(j, _)| j);
            for &(j, w) in &row {
                out_to.push(j);
                out_w.push(w);
            }
            out_start.push(out_to.len());
            self_w.push(self.self_w[i]);
        }
        Self::finish(self.n, out_start, out_to, out_w, self_w)
    }

    /// One node per community of `labels` (labels must be `0..k`), edge weights summed,
    /// internal edges becoming self-loops. O(n + m) plus sorting each community's row.
    pub(crate) fn aggregate(&self, labels: &[usize], k: usize) -> Self {
        // Members of each community, by counting sort.
        let mut counts = vec![0usize; k];
        for &l in labels {
            counts[l] += 1;
        }
        let start = offsets(&counts);
        drop(counts);
        let mut fill = start.clone();
        let mut members = vec![0usize; self.n];
        for (i, &l) in labels.iter().enumerate() {
            members[fill[l]] = i;
            fill[l] += 1;
        }
        drop(fill);
        let mut acc = vec![0.0; k];
        let mut seen = vec![false; k];
        let mut touched: Vec<usize> = Vec::new();
        let mut out_start = Vec::with_capacity(k + 1);
        let mut out_to = Vec::new();
        let mut out_w = Vec::new();
        let mut self_w = vec![0.0; k];
        out_start.push(0);
        for c in 0..k {
            for &i in &members[start[c]..start[c + 1]] {
                self_w[c] += self.self_w[i];
                for (j, w) in self.out(i) {
                    let d = labels[j];
                    if d == c {
                        self_w[c] += w;
                    } else {
                        if !seen[d] {
                            seen[d] = true;
                            touched.push(d);
                        }
                        acc[d] += w;
                    }
                }
            }
            touched.sort_unstable();
            for &d in &touched {
                out_to.push(d as u32);
                out_w.push(acc[d]);
                acc[d] = 0.0;
                seen[d] = false;
            }
            touched.clear();
            out_start.push(out_to.len());
        }
        Self::finish(k, out_start, out_to, out_w, self_w)
    }

    /// Modularity (eq. 6) of a labelling (any labels `< n`), by per-community sums.
    pub fn modularity(&self, labels: &[usize]) -> f64 {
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
            for (j, w) in self.out(i) {
                if labels[i] == labels[j] {
                    internal += w;
                }
            }
        }
        let tt: f64 = t_out.iter().zip(&t_in).map(|(a, b)| a * b).sum();
        internal / self.m - tt / (self.m * self.m)
    }
}
