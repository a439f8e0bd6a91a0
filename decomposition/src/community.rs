//! Community detection for the horizontal decomposition: the paper's Algorithm 1 (fast
//! unfolding of Blondel et al. 2008 with the directed modularity of eq. 6, random node
//! orders, an upper limit `N_c^u` on the number of communities, and the restart counters
//! `N_l^l`, `N_m^l`), plus a refinement where greedy merging stalls.
//!
//! Refinement (our addition, see plant-model.md section 6.3, which shows that the greedy
//! pairwise merge of Step 2.3 misses the best 3-community partition of the plant): when
//! Step 2.3 has to merge, all groupings of the Step-2.2 communities into at most `N_c^u`
//! groups are also enumerated when their number is small, and every candidate is then
//! polished at node level by greedy moves between existing communities followed by
//! Kernighan–Lin passes (each node moved once to its best other community, even at a loss,
//! and the best prefix of the move sequence kept).
//!
//! Isolated nodes (no edge in or out) do not change the modularity; they are left out of the
//! search, do not count towards `N_c^u`, and are reported apart.

use std::collections::HashSet;

use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::csr::WGraph;
use super::graph::Graph;
use super::modularity::compact_labels;
use super::search::{unfold, Moving, SearchState, SymGraph};
use super::DecompositionError;

/// A modularity gain below this is treated as no gain (the paper's `M(k) = M(k-1)`).
const TOL: f64 = 1e-12;

/// Parameters of Algorithm 1 (Step 1) and of the refinement.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Algorithm1Params {
    /// `N_c^u`: upper limit on the number of communities (isolated nodes not counted);
    /// `None` for no limit.
    pub max_communities: Option<usize>,
    /// `N_l^l`: lower limit on the number of main loops (random restarts).
    pub min_loops: usize,
    /// `N_m^l`: lower limit on the number of recurrences of the best modularity after the
    /// first `N_l^l` loops.
    pub min_recurrences: usize,
    /// Safety cap on the number of loops (the paper's loop need not terminate when the best
    /// value is found only rarely); reaching it is reported.
    pub max_loops: usize,
    /// Seed of the random node orders (ChaCha8).
    pub seed: u64,
    /// Run the refinement (block-merge enumeration and node-level Kernighan–Lin).
    pub refine: bool,
    /// Largest number of groupings the block-merge enumeration may visit.
    pub enumeration_limit: u64,
    /// Kernighan–Lin passes only on graphs with at most this many nodes (each pass costs
    /// O(n² · degree)); larger graphs get the greedy node moves only.
    pub kl_max_nodes: usize,
}

impl Default for Algorithm1Params {
    fn default() -> Self {
        Self {
            max_communities: None,
            min_loops: 20,
            min_recurrences: 10,
            max_loops: 2000,
            seed: 0,
            refine: true,
            enumeration_limit: 200_000,
            kl_max_nodes: 400,
        }
    }
}

/// A partition found by the community search.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CommunityResult {
    /// Communities as sorted node indices, ordered by their smallest member; together with
    /// `isolated` they cover every node exactly once.
    pub communities: Vec<Vec<usize>>,
    /// Nodes without edges, reported apart.
    pub isolated: Vec<usize>,
    /// Modularity (eq. 6) of the partition.
    pub modularity: f64,
    /// Number of main loops run (`N_l` at exit).
    pub loops: usize,
    /// `N_m` at exit.
    pub recurrences: usize,
    /// Whether `max_loops` stopped the search before the paper's condition did.
    pub hit_loop_cap: bool,
    /// Best modularity of Step 2.2 alone (before the community reduction), and its number
    /// of communities.
    pub unconstrained_modularity: f64,
    /// Number of communities of that Step-2.2 result.
    pub unconstrained_communities: usize,
}

impl CommunityResult {
    /// A label per node of the graph (`n` nodes): communities `0..k`, then each isolated
    /// node its own label.
    pub fn labels(&self, n: usize) -> Vec<usize> {
        let mut labels = vec![usize::MAX; n];
        for (c, members) in self.communities.iter().enumerate() {
            for &i in members {
                labels[i] = c;
            }
        }
        let unassigned = labels.iter_mut().filter(|l| **l == usize::MAX);
        for (next, l) in (self.communities.len()..).zip(unassigned) {
            *l = next;
        }
        labels
    }

    /// The community index of node `i`, `None` for an isolated node.
    pub fn community_of(&self, i: usize) -> Option<usize> {
        self.communities.iter().position(|c| c.contains(&i))
    }
}

/// The paper's Algorithm 1 on `graph`.
pub fn algorithm1(
    graph: &Graph,
    params: &Algorithm1Params,
) -> Result<CommunityResult, DecompositionError> {
    if params.max_communities == Some(0) {
        return Err(DecompositionError::Parameter(
            "N_c^u must be at least 1".into(),
        ));
    }
    let isolated = graph.isolated();
    let members: Vec<usize> = (0..graph.node_count())
        .filter(|i| isolated.binary_search(i).is_err())
        .collect();
    let g = WGraph::from_graph(graph, &members);
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
    let mut best: Option<(Vec<usize>, f64)> = None;
    let mut unconstrained: Option<(usize, f64)> = None;
    let (mut n_l, mut n_m) = (0usize, 0usize);
    let mut hit_loop_cap = false;
    if g.n > 0 {
        let mut kl_fixed_points = HashSet::new();
        // Step 2: main program.
        while n_l < params.min_loops || n_m < params.min_recurrences {
            if n_l >= params.max_loops {
                hit_loop_cap = true;
                break;
            }
            // Step 2.1: a random node order; `perm[i]` is the new index of node i, and every
            // sweep of the run (also the refinement's) goes in the new index order.
            let mut perm: Vec<usize> = (0..g.n).collect();
            perm.shuffle(&mut rng);
            let gp = g.permuted(&perm);
            let sg = SymGraph::from_directed(&gp);
            let mut kl = KlFixedPoints {
                perm: &perm,
                seen: &mut kl_fixed_points,
            };
            let run = one_run(&gp, &sg, params, &mut kl);
            if unconstrained.is_none_or(|(_, m)| run.louvain_modularity > m + TOL) {
                unconstrained = Some((run.louvain_communities, run.louvain_modularity));
            }
            let labels = compact_labels(&(0..g.n).map(|i| run.labels[perm[i]]).collect::<Vec<_>>());
            let m = g.modularity(&labels);
            // Step 2.4: community configuration update.
            match &mut best {
                None => best = Some((labels, m)),
                Some((best_labels, m_max)) => {
                    if m > *m_max + TOL {
                        *best_labels = labels;
                        *m_max = m;
                        n_m = 0;
                    } else if (m - *m_max).abs() <= TOL {
                        if n_l >= params.min_loops {
                            n_m += 1;
                        }
                        // Ties: keep the lexicographically smallest labelling, so the result
                        // does not depend on the order in which equal optima were met.
                        if labels < *best_labels {
                            *best_labels = labels;
                        }
                    }
                }
            }
            n_l += 1;
        }
    }
    // Step 3: end results.
    let (labels, modularity) = best.unwrap_or_default();
    let (unconstrained_communities, unconstrained_modularity) = unconstrained.unwrap_or_default();
    Ok(CommunityResult {
        communities: group(&members, &labels),
        isolated,
        modularity,
        loops: n_l,
        recurrences: n_m,
        hit_loop_cap,
        unconstrained_modularity,
        unconstrained_communities,
    })
}

/// The partition of maximum modularity (with at most `max_communities` communities) by
/// enumeration of all partitions of the non-isolated nodes; for small graphs (the number of
/// partitions grows like the Bell numbers: 13 nodes give 27.6 million).
pub fn exhaustive_partition(
    graph: &Graph,
    max_communities: Option<usize>,
) -> Result<CommunityResult, DecompositionError> {
    const LIMIT: u64 = 30_000_000;
    let isolated = graph.isolated();
    let members: Vec<usize> = (0..graph.node_count())
        .filter(|i| isolated.binary_search(i).is_err())
        .collect();
    let g = WGraph::from_graph(graph, &members);
    let (labels, modularity) = if g.n == 0 {
        (Vec::new(), 0.0)
    } else {
        best_grouping(&g, max_communities, LIMIT).ok_or(DecompositionError::TooLarge {
            nodes: g.n,
            what: "exhaustive partition enumeration",
        })?
    };
    let k = labels.iter().copied().max().map_or(0, |l| l + 1);
    Ok(CommunityResult {
        communities: group(&members, &labels),
        isolated,
        modularity,
        loops: 1,
        recurrences: 0,
        hit_loop_cap: false,
        unconstrained_modularity: modularity,
        unconstrained_communities: k,
    })
}

/// Communities of `members` (graph indices) from labels over positions, canonical order.
fn group(members: &[usize], labels: &[usize]) -> Vec<Vec<usize>> {
    let k = labels.iter().copied().max().map_or(0, |l| l + 1);
    let mut out = vec![Vec::new(); k];
    for (pos, &l) in labels.iter().enumerate() {
        out[l].push(members[pos]);
    }
    out.retain(|c| !c.is_empty());
    for c in &mut out {
        c.sort_unstable();
    }
    out.sort();
    out
}

struct RunResult {
    labels: Vec<usize>,
    louvain_modularity: f64,
    louvain_communities: usize,
}

/// Steps 2.2 and 2.3 (and the refinement) in index order of `g` (`sg` is its search form).
fn one_run(
    g: &WGraph,
    sg: &SymGraph,
    params: &Algorithm1Params,
    kl: &mut KlFixedPoints<'_>,
) -> RunResult {
    let (labels0, k, _) = unfold(sg, None, Moving::Sweeps);
    let labels0: Vec<usize> = labels0.into_iter().map(|l| l as usize).collect();
    let louvain_modularity = g.modularity(&labels0);
    let labels = reduce_and_refine(g, sg, &labels0, k, params, kl);
    RunResult {
        labels,
        louvain_modularity,
        louvain_communities: k,
    }
}

/// Step 2.3 and the refinement of the Step-2.2 partition `labels0` (`k` compact labels).
fn reduce_and_refine(
    g: &WGraph,
    sg: &SymGraph,
    labels0: &[usize],
    k: usize,
    params: &Algorithm1Params,
    kl: &mut KlFixedPoints<'_>,
) -> Vec<usize> {
    let mut candidates = Vec::new();
    match params.max_communities {
        Some(cap) if k > cap => {
            let blocks = g.aggregate(labels0, k);
            let merged = greedy_reduction(&blocks, cap);
            candidates.push(labels0.iter().map(|&l| merged[l]).collect::<Vec<_>>());
            if params.refine {
                if let Some((grouping, _)) =
                    best_grouping(&blocks, Some(cap), params.enumeration_limit)
                {
                    candidates.push(labels0.iter().map(|&l| grouping[l]).collect());
                }
            }
        }
        _ => candidates.push(labels0.to_vec()),
    }
    let mut best: Option<(Vec<usize>, f64)> = None;
    for cand in candidates {
        let labels = if params.refine {
            refine(sg, &cand, (g.n <= params.kl_max_nodes).then_some(&mut *kl))
        } else {
            cand
        };
        let m = g.modularity(&labels);
        if best.as_ref().is_none_or(|(_, b)| m > *b + TOL) {
            best = Some((labels, m));
        }
    }
    best.map(|(l, _)| l).unwrap_or_default()
}

/// Step 2.3: while there are more than `cap` communities, merge the pair (neighbouring
/// where possible) whose merge changes the modularity most favourably. `blocks` has one
/// node per community; returns a compact label per block.
fn greedy_reduction(blocks: &WGraph, cap: usize) -> Vec<usize> {
    let mut labels: Vec<usize> = (0..blocks.n).collect();
    let mut count = blocks.n;
    let m = blocks.m;
    while count > cap {
        let agg = blocks.aggregate(&labels, count);
        let gain = |a: usize, b: usize, w: f64| {
            w / m - (agg.k_out[a] * agg.k_in[b] + agg.k_out[b] * agg.k_in[a]) / (m * m)
        };
        let mut best: Option<(usize, usize, f64)> = None;
        for a in 0..count {
            // Weight between a and each neighbour, both directions.
            let mut w_ab: Vec<(usize, f64)> = agg.out(a).chain(agg.inc(a)).collect();
            w_ab.sort_unstable_by_key(|&(b, _)| b);
            let mut i = 0;
            while i < w_ab.len() {
                let b = w_ab[i].0;
                let mut w = 0.0;
                while i < w_ab.len() && w_ab[i].0 == b {
                    w += w_ab[i].1;
                    i += 1;
                }
                if b > a {
                    let d = gain(a, b, w);
                    if best.is_none_or(|(_, _, bd)| d > bd + TOL) {
                        best = Some((a, b, d));
                    }
                }
            }
        }
        if best.is_none() {
            // No neighbouring pair left (several components): merge the least harmful pair.
            for a in 0..count {
                for b in a + 1..count {
                    let d = gain(a, b, 0.0);
                    if best.is_none_or(|(_, _, bd)| d > bd + TOL) {
                        best = Some((a, b, d));
                    }
                }
            }
        }
        let Some((a, b, _)) = best else { break };
        for l in &mut labels {
            if *l == b {
                *l = a;
            }
        }
        labels = compact_labels(&labels);
        count -= 1;
    }
    labels
}

/// Node-level polishing without creating communities: greedy sweeps, then (with `kl`)
/// Kernighan–Lin passes while they gain. `labels` are compact.
fn refine(sg: &SymGraph, labels: &[usize], mut kl: Option<&mut KlFixedPoints<'_>>) -> Vec<usize> {
    let mut st = SearchState::new(sg, labels.iter().map(|&l| l as u32).collect());
    loop {
        st.sweep_moving(None);
        st.resync();
        let Some(kl) = kl.as_deref_mut() else { break };
        // The partition in the original node indices, compact.
        let key = compact_labels(
            &(0..sg.n)
                .map(|i| st.labels()[kl.perm[i]] as usize)
                .collect::<Vec<_>>(),
        );
        if kl.seen.contains(&key) {
            break;
        }
        if !kl_pass(&mut st, sg.n) {
            kl.seen.insert(key);
            break;
        }
    }
    let labels: Vec<usize> = st.labels().iter().map(|&l| l as usize).collect();
    compact_labels(&labels)
}

/// The partitions (of the original nodes, compact labels) from which a Kernighan–Lin pass
/// found no gain in an earlier loop: the random restarts reach the same few local optima
/// again and again, and the pass is not repeated there.
struct KlFixedPoints<'a> {
    /// `perm[i]`: index in this loop's permuted graph of original node `i`.
    perm: &'a [usize],
    seen: &'a mut HashSet<Vec<usize>>,
}

/// One Kernighan–Lin pass; true when it improved the modularity.
fn kl_pass(st: &mut SearchState<'_>, n: usize) -> bool {
    let start = st.value();
    let mut best = start;
    let mut best_len = 0;
    let mut moves: Vec<(usize, usize)> = Vec::new();
    let mut locked = vec![false; n];
    for _ in 0..n {
        let mut cand: Option<(usize, usize, f64)> = None;
        for i in (0..n).filter(|&i| !locked[i]) {
            if let Some((c, d)) = st.best_move(i) {
                if cand.is_none_or(|(_, _, bd)| d > bd + TOL) {
                    cand = Some((i, c, d));
                }
            }
        }
        let Some((i, c, _)) = cand else { break };
        let from = st.labels()[i] as usize;
        st.move_node(i, c);
        locked[i] = true;
        moves.push((i, from));
        if st.value() > best + TOL {
            best = st.value();
            best_len = moves.len();
        }
    }
    for &(i, from) in moves[best_len..].iter().rev() {
        st.move_node(i, from);
    }
    st.resync();
    best_len > 0
}

/// Number of partitions of `n` items into at most `cap` non-empty groups (sum of Stirling
/// numbers of the second kind), saturating.
fn count_groupings(n: usize, cap: usize) -> u128 {
    // s[k] = S(i, k) for the current i.
    let mut s = vec![0u128; cap + 1];
    s[0] = 1;
    for _ in 0..n {
        for k in (1..=cap).rev() {
            s[k] = (k as u128).saturating_mul(s[k]).saturating_add(s[k - 1]);
        }
        s[0] = 0;
    }
    s[1..].iter().fold(0u128, |a, &b| a.saturating_add(b))
}

/// The best grouping of the nodes of `g` into at most `cap` groups by depth-first
/// enumeration of restricted-growth strings, with incremental community sums. `None` when
/// there are more than `limit` groupings. Among equal optima the first in lexicographic
/// order is kept.
fn best_grouping(g: &WGraph, cap: Option<usize>, limit: u64) -> Option<(Vec<usize>, f64)> {
    let n = g.n;
    let cap = cap.unwrap_or(n).clamp(1, n.max(1));
    if count_groupings(n, cap) > u128::from(limit) {
        return None;
    }
    let mut w = vec![0.0; n * n];
    for a in 0..n {
        for (b, x) in g.out(a) {
            w[a * n + b] += x;
        }
    }
    struct Search<'a> {
        g: &'a WGraph,
        w: Vec<f64>,
        cap: usize,
        labels: Vec<usize>,
        t_out: Vec<f64>,
        t_in: Vec<f64>,
        internal: f64,
        best: Option<(Vec<usize>, f64)>,
    }
    impl Search<'_> {
        fn go(&mut self, k: usize, used: usize) {
            let n = self.g.n;
            if k == n {
                let m = self.g.m;
                let tt: f64 = self.t_out[..used]
                    .iter()
                    .zip(&self.t_in[..used])
                    .map(|(a, b)| a * b)
                    .sum();
                let q = if m == 0.0 {
                    0.0
                } else {
                    self.internal / m - tt / (m * m)
                };
                if self.best.as_ref().is_none_or(|(_, b)| q > *b + TOL) {
                    self.best = Some((self.labels.clone(), q));
                }
                return;
            }
            for l in 0..(used + 1).min(self.cap) {
                let mut add = self.g.self_w[k];
                for j in 0..k {
                    if self.labels[j] == l {
                        add += self.w[k * n + j] + self.w[j * n + k];
                    }
                }
                self.labels[k] = l;
                self.internal += add;
                self.t_out[l] += self.g.k_out[k];
                self.t_in[l] += self.g.k_in[k];
                self.go(k + 1, used.max(l + 1));
                self.internal -= add;
                self.t_out[l] -= self.g.k_out[k];
                self.t_in[l] -= self.g.k_in[k];
            }
        }
    }
    let mut s = Search {
        g,
        w,
        cap,
        labels: vec![0; n],
        t_out: vec![0.0; cap],
        t_in: vec![0.0; cap],
        internal: 0.0,
        best: None,
    };
    s.go(0, 0);
    s.best
}
