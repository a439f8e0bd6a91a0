//! The working form of the fast unfolding (Blondel et al. 2008) with the directed modularity
//! of eq. 6: the gain of a move only needs, per neighbour, the weight both ways
//! `w_ij + w_ji`, so the search runs on one symmetric adjacency ([`SymGraph`]: one offset
//! array, `u32` neighbours and `f32` weights, summed in `f64`) beside the directed degrees.
//!
//! Moving node `i` out of its community `d` and into `c` changes the modularity by
//! `(g_c - g_d)/m` with `g_c = w_ic - (k^out_i T^in_c + k^in_i T^out_c)/m`, the community sums
//! `T` taken without `i` (the directed form of Blondel's gain); [`SearchState`] keeps the sums,
//! so a node costs O(degree). Local moving either sweeps all nodes until a sweep moves none
//! (Algorithm 1, Step 2.2) or works through a queue of nodes to revisit: every node once, then
//! the neighbours of each node that moved, outside its new community (the fast local moving of
//! Traag, Waltman & van Eck 2019, section "Fast local moving").

use std::collections::VecDeque;

use super::csr::WGraph;

/// A gain below this is treated as no gain (the paper's `M(k) = M(k-1)`).
const TOL: f64 = 1e-12;

/// A weighted graph for the search: symmetric adjacency with `w_ij + w_ji` per neighbour
/// pair (no self entries), self-loop weights, directed degrees and `m`.
#[derive(Clone, Debug)]
pub(crate) struct SymGraph {
    pub(crate) n: usize,
    start: Vec<usize>,
    nbr: Vec<u32>,
    w: Vec<f32>,
    self_w: Vec<f64>,
    /// Weighted out- and in-degree, interleaved per node `[k_out, k_in]`.
    k: Vec<[f64; 2]>,
    m: f64,
}

impl SymGraph {
    /// From a directed working graph: each row merges the sorted out- and in-rows.
    pub(crate) fn from_directed(g: &WGraph) -> Self {
        let n = g.n;
        let mut start = Vec::with_capacity(n + 1);
        let mut nbr = Vec::with_capacity(2 * g.edge_count());
        let mut w = Vec::with_capacity(2 * g.edge_count());
        start.push(0);
        for i in 0..n {
            let mut out = g.out(i).peekable();
            let mut inc = g.inc(i).peekable();
            loop {
                let next = match (out.peek(), inc.peek()) {
                    (Some(&(a, wa)), Some(&(b, wb))) => {
                        if a == b {
                            out.next();
                            inc.next();
                            (a, wa + wb)
                        } else if a < b {
                            out.next();
                            (a, wa)
                        } else {
                            inc.next();
                            (b, wb)
                        }
                    }
                    (Some(&e), None) => {
                        out.next();
                        e
                    }
                    (None, Some(&e)) => {
                        inc.next();
                        e
                    }
                    (None, None) => break,
                };
                nbr.push(next.0 as u32);
                w.push(next.1 as f32);
            }
            start.push(nbr.len());
        }
        nbr.shrink_to_fit();
        w.shrink_to_fit();
        Self {
            n,
            start,
            nbr,
            w,
            self_w: g.self_w.clone(),
            k: g.k_out.iter().zip(&g.k_in).map(|(&o, &i)| [o, i]).collect(),
            m: g.m,
        }
    }

    /// The neighbours `(j, w_ij + w_ji)` of `i`.
    #[inline]
    fn row(&self, i: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let r = self.start[i]..self.start[i + 1];
        self.nbr[r.clone()]
            .iter()
            .zip(&self.w[r])
            .map(|(&j, &w)| (j as usize, f64::from(w)))
    }

    /// One node per community of `labels` (compact, `0..k`): weights between communities
    /// summed, internal weight (half the symmetric sum) into the self-loop.
    fn aggregate(&self, labels: &[u32], k: usize) -> Self {
        let mut count = vec![0usize; k + 1];
        for &l in labels {
            count[l as usize + 1] += 1;
        }
        for c in 0..k {
            count[c + 1] += count[c];
        }
        let mut fill = count.clone();
        let mut members = vec![0u32; self.n];
        for (i, &l) in labels.iter().enumerate() {
            members[fill[l as usize]] = i as u32;
            fill[l as usize] += 1;
        }
        drop(fill);
        let mut acc = vec![0.0f64; k];
        let mut touched: Vec<u32> = Vec::new();
        let mut start = Vec::with_capacity(k + 1);
        let mut nbr = Vec::new();
        let mut w = Vec::new();
        let mut self_w = vec![0.0; k];
        let mut kk = vec![[0.0; 2]; k];
        start.push(0);
        for c in 0..k {
            let mut internal = 0.0;
            for &i in &members[count[c]..count[c + 1]] {
                let i = i as usize;
                self_w[c] += self.self_w[i];
                kk[c][0] += self.k[i][0];
                kk[c][1] += self.k[i][1];
                for (j, x) in self.row(i) {
                    let d = labels[j] as usize;
                    if d == c {
                        internal += x;
                    } else {
                        if acc[d] == 0.0 {
                            touched.push(d as u32);
                        }
                        acc[d] += x;
                    }
                }
            }
            self_w[c] += internal / 2.0;
            touched.sort_unstable();
            for &d in &touched {
                nbr.push(d);
                w.push(acc[d as usize] as f32);
                acc[d as usize] = 0.0;
            }
            touched.clear();
            start.push(nbr.len());
        }
        Self {
            n: k,
            start,
            nbr,
            w,
            self_w,
            k: kk,
            m: self.m,
        }
    }
}

/// Community sums of a labelling and the scratch of one node's scan.
pub(crate) struct SearchState<'g> {
    g: &'g SymGraph,
    labels: Vec<u32>,
    /// `[T^out_c, T^in_c]` per community.
    tot: Vec<[f64; 2]>,
    internal: f64,
    sum_tt: f64,
    /// `1/m` (0 without edges).
    inv_m: f64,
    /// Scratch: `w_ic + w_ci` per community touched by the scan.
    acc: Vec<f64>,
    touched: Vec<u32>,
}

impl<'g> SearchState<'g> {
    /// State for `labels` (values `< g.n`).
    pub(crate) fn new(g: &'g SymGraph, labels: Vec<u32>) -> Self {
        let n = g.n.max(1);
        let mut tot = vec![[0.0; 2]; n];
        let mut internal = 0.0;
        for i in 0..g.n {
            let c = labels[i] as usize;
            tot[c][0] += g.k[i][0];
            tot[c][1] += g.k[i][1];
            internal += g.self_w[i];
            for (j, w) in g.row(i) {
                if labels[j] as usize == c {
                    internal += w / 2.0;
                }
            }
        }
        let sum_tt = tot.iter().map(|t| t[0] * t[1]).sum();
        Self {
            g,
            labels,
            tot,
            internal,
            sum_tt,
            inv_m: if g.m == 0.0 { 0.0 } else { 1.0 / g.m },
            acc: vec![0.0; n],
            touched: Vec::new(),
        }
    }

    /// The current modularity (eq. 6).
    pub(crate) fn value(&self) -> f64 {
        let m = self.g.m;
        if m == 0.0 {
            0.0
        } else {
            self.internal / m - self.sum_tt / (m * m)
        }
    }

    /// The current labels.
    pub(crate) fn labels(&self) -> &[u32] {
        &self.labels
    }

    /// Fills the scratch with `w_ic + w_ci` for each community `c` next to node `i`.
    #[inline]
    fn scan(&mut self, i: usize) {
        for &c in &self.touched {
            self.acc[c as usize] = 0.0;
        }
        self.touched.clear();
        for (j, w) in self.g.row(i) {
            let c = self.labels[j] as usize;
            if self.acc[c] == 0.0 {
                self.touched.push(c as u32);
            }
            self.acc[c] += w;
        }
    }

    /// `m`-scaled gain of putting the (removed) node `i` into a community of sums `t` with
    /// `acc` weight to it.
    #[inline]
    fn gain(&self, i: usize, acc: f64, t: [f64; 2]) -> f64 {
        let [ko, ki] = self.g.k[i];
        acc - (ko * t[1] + ki * t[0]) * self.inv_m
    }

    /// The sums of `i`'s own community without `i`, and its gain of staying.
    #[inline]
    fn own(&self, i: usize) -> ([f64; 2], f64) {
        let d = self.labels[i] as usize;
        let [ko, ki] = self.g.k[i];
        let td = [self.tot[d][0] - ko, self.tot[d][1] - ki];
        (td, self.gain(i, self.acc[d], td))
    }

    /// The best community next to `i` other than its own, with the modularity change of the
    /// move (negative when every move loses), from the scratch of [`Self::scan`].
    #[inline]
    fn best_scanned(&self, i: usize) -> Option<(usize, f64)> {
        let d = self.labels[i] as usize;
        let (_, stay) = self.own(i);
        let mut best: Option<(usize, f64)> = None;
        for &c in &self.touched {
            let c = c as usize;
            if c != d {
                let x = self.gain(i, self.acc[c], self.tot[c]);
                if best.is_none_or(|(_, b)| x > b) {
                    best = Some((c, x));
                }
            }
        }
        best.map(|(c, x)| (c, (x - stay) * self.inv_m))
    }

    /// Moves `i` to `c` from the scratch of [`Self::scan`]; returns the modularity change.
    #[inline]
    fn move_scanned(&mut self, i: usize, c: usize) -> f64 {
        let d = self.labels[i] as usize;
        if c == d || self.g.m == 0.0 {
            return 0.0;
        }
        let (td, stay) = self.own(i);
        let delta = (self.gain(i, self.acc[c], self.tot[c]) - stay) * self.inv_m;
        let [ko, ki] = self.g.k[i];
        self.internal += self.acc[c] - self.acc[d];
        self.sum_tt -= self.tot[d][0] * self.tot[d][1] + self.tot[c][0] * self.tot[c][1];
        self.tot[d] = td;
        self.tot[c][0] += ko;
        self.tot[c][1] += ki;
        self.sum_tt += self.tot[d][0] * self.tot[d][1] + self.tot[c][0] * self.tot[c][1];
        self.labels[i] = c as u32;
        delta
    }

    /// Moves node `i` to community `c` (any label `< n`); returns the modularity change.
    pub(crate) fn move_node(&mut self, i: usize, c: usize) -> f64 {
        self.scan(i);
        self.move_scanned(i, c)
    }

    /// The best move of `i` to a neighbouring community other than its own, as
    /// `(community, modularity change)`, the change possibly negative.
    pub(crate) fn best_move(&mut self, i: usize) -> Option<(usize, f64)> {
        self.scan(i);
        self.best_scanned(i)
    }

    /// Takes node `i` to the neighbouring community of largest gain when that gains more
    /// than the tolerance; returns the new community.
    fn try_move(&mut self, i: usize) -> Option<usize> {
        if self.g.m == 0.0 {
            return None;
        }
        self.scan(i);
        let (c, delta) = self.best_scanned(i)?;
        if delta <= TOL {
            return None;
        }
        self.move_scanned(i, c);
        Some(c)
    }

    /// Recomputes the sums from scratch (removes accumulated rounding).
    pub(crate) fn resync(&mut self) {
        let labels = std::mem::take(&mut self.labels);
        *self = SearchState::new(self.g, labels);
    }

    /// Sweeps over the nodes (in `order`, else index order) until a sweep moves none. True
    /// when some node moved.
    pub(crate) fn sweep_moving(&mut self, order: Option<&[u32]>) -> bool {
        let n = self.g.n;
        let mut moved_any = false;
        loop {
            let mut moved = false;
            match order {
                Some(order) => {
                    for &i in order {
                        moved |= self.try_move(i as usize).is_some();
                    }
                }
                None => {
                    for i in 0..n {
                        moved |= self.try_move(i).is_some();
                    }
                }
            }
            if !moved {
                break;
            }
            moved_any = true;
        }
        moved_any
    }

    /// Fast local moving: every node once in `order` (index order without one), then the
    /// neighbours of each moved node that are outside its new community, until the queue is
    /// empty. True when some node moved.
    pub(crate) fn queue_moving(&mut self, order: Option<&[u32]>) -> bool {
        let g = self.g;
        let mut queue: VecDeque<u32> = match order {
            Some(o) => o.iter().copied().collect(),
            None => (0..g.n as u32).collect(),
        };
        let mut queued = vec![true; g.n];
        let mut moved_any = false;
        while let Some(i) = queue.pop_front() {
            let i = i as usize;
            queued[i] = false;
            if let Some(c) = self.try_move(i) {
                moved_any = true;
                for &j in &g.nbr[g.start[i]..g.start[i + 1]] {
                    if !queued[j as usize] && self.labels[j as usize] as usize != c {
                        queued[j as usize] = true;
                        queue.push_back(j);
                    }
                }
            }
        }
        moved_any
    }

    pub(crate) fn into_labels(self) -> Vec<u32> {
        self.labels
    }
}

/// Relabels to `0..k` in order of first appearance; returns the labels and `k`.
pub(crate) fn compact(labels: &[u32]) -> (Vec<u32>, usize) {
    let mut map = vec![u32::MAX; labels.len().max(1)];
    let mut next = 0u32;
    let out = labels
        .iter()
        .map(|&l| {
            let slot = &mut map[l as usize];
            if *slot == u32::MAX {
                *slot = next;
                next += 1;
            }
            *slot
        })
        .collect();
    (out, next as usize)
}

/// How local moving proceeds at each level.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Moving {
    /// Full sweeps until one moves nothing (Algorithm 1).
    Sweeps,
    /// The queue of nodes to revisit.
    Queue,
}

/// The fast unfolding of `g` with the first level's nodes visited in `order` (index order
/// at aggregated levels). Returns compact labels of the nodes of `g`, their number and the
/// number of levels that gained.
pub(crate) fn unfold(
    g: &SymGraph,
    order: Option<&[u32]>,
    moving: Moving,
) -> (Vec<u32>, usize, usize) {
    let mut node_labels: Vec<u32> = (0..g.n as u32).collect();
    let mut k = g.n;
    let mut levels = 0;
    let mut level: Option<SymGraph> = None;
    loop {
        let current = level.as_ref().unwrap_or(g);
        let mut st = SearchState::new(current, (0..current.n as u32).collect());
        let first_order = if levels == 0 { order } else { None };
        let moved = match moving {
            Moving::Sweeps => st.sweep_moving(first_order),
            Moving::Queue => st.queue_moving(first_order),
        };
        if !moved {
            break;
        }
        levels += 1;
        let (labels, count) = compact(&st.into_labels());
        k = count;
        for l in &mut node_labels {
            *l = labels[*l as usize];
        }
        let next = current.aggregate(&labels, k);
        level = Some(next);
    }
    (node_labels, k, levels)
}
