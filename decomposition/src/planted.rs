//! Directed benchmark graphs with planted communities, after the LFR benchmark (Lancichinetti,
//! Fortunato & Radicchi 2008, and its directed form, Lancichinetti & Fortunato 2009): power-law
//! out-degrees (exponent `τ1`) and community sizes (exponent `τ2`), each node sending a
//! fraction `1 - μ` of its edges into its own community and `μ` outside, targets drawn with
//! probability proportional to a power-law in-propensity (so in-degrees are heavy-tailed too).
//! Simplified against LFR: degrees are not rewired to match exactly, and an edge that would
//! repeat one already drawn from the same node is drawn again (up to a few times, then dropped).
//! Everything is drawn from one ChaCha8 stream, so a seed gives the same graph everywhere.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::DecompositionError;

/// Parameters of the generator.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlantedParams {
    /// Number of nodes.
    pub nodes: usize,
    /// Target mean out-degree (edges per node).
    pub mean_degree: f64,
    /// Largest out-degree (and in-propensity).
    pub max_degree: f64,
    /// Exponent `τ1` of the degree distribution.
    pub degree_exponent: f64,
    /// Exponent `τ2` of the community-size distribution.
    pub community_exponent: f64,
    /// Smallest community.
    pub min_community: usize,
    /// Largest community.
    pub max_community: usize,
    /// Mixing `μ`: the fraction of each node's out-edges that leave its community.
    pub mixing: f64,
    /// Seed.
    pub seed: u64,
}

impl PlantedParams {
    /// The benchmark's defaults for `nodes` nodes: about 13 edges per node, degrees in
    /// `[k_min, 50]` with `τ1 = 2`, community sizes in `[50, min(1000, n/10)]` with `τ2 = 1`,
    /// `μ = 0.2`.
    pub fn benchmark(nodes: usize, seed: u64) -> Self {
        Self {
            nodes,
            mean_degree: 13.0,
            max_degree: 50.0,
            degree_exponent: 2.0,
            community_exponent: 1.0,
            min_community: 50,
            max_community: (nodes / 10).clamp(50, 1000),
            mixing: 0.2,
            seed,
        }
    }

    fn validate(&self) -> Result<(), DecompositionError> {
        let bad = |what: String| Err(DecompositionError::Parameter(what));
        if self.nodes < self.min_community.max(2) {
            return bad(format!(
                "{} nodes cannot hold a community of {}",
                self.nodes, self.min_community
            ));
        }
        if self.nodes > u32::MAX as usize {
            return bad(format!("{} nodes exceed 32-bit indices", self.nodes));
        }
        if !(1.0..=self.max_degree).contains(&self.mean_degree) {
            return bad(format!(
                "mean degree {} outside [1, max degree {}]",
                self.mean_degree, self.max_degree
            ));
        }
        if self.min_community == 0 || self.min_community > self.max_community {
            return bad(format!(
                "community sizes [{}, {}] are empty",
                self.min_community, self.max_community
            ));
        }
        if (1.0 - self.mixing) * self.max_degree >= self.min_community as f64 {
            return bad(format!(
                "internal degree up to {} does not fit a community of {}",
                (1.0 - self.mixing) * self.max_degree,
                self.min_community
            ));
        }
        if !(0.0..=1.0).contains(&self.mixing) {
            return bad(format!("mixing {} outside [0, 1]", self.mixing));
        }
        if self.degree_exponent <= 1.0 || self.community_exponent < 0.0 {
            return bad("exponents must be τ1 > 1, τ2 >= 0".into());
        }
        Ok(())
    }
}

/// A generated graph with its planted partition.
#[derive(Clone, Debug)]
pub struct PlantedGraph {
    /// Number of nodes.
    pub nodes: usize,
    /// Directed edges `(from, to)`, without self-loops or repeats, sorted by `from`.
    pub edges: Vec<(u32, u32)>,
    /// Planted community of every node.
    pub communities: Vec<u32>,
    /// Number of planted communities.
    pub community_count: usize,
}

/// A draw of the truncated continuous power law `p(x) ∝ x^-τ` on `[lo, hi]`, by inversion.
fn power_law(rng: &mut ChaCha8Rng, tau: f64, lo: f64, hi: f64) -> f64 {
    let u: f64 = rng.random();
    if (tau - 1.0).abs() < 1e-12 {
        lo * (hi / lo).powf(u)
    } else {
        let e = 1.0 - tau;
        (lo.powf(e) + u * (hi.powf(e) - lo.powf(e))).powf(1.0 / e)
    }
}

/// Mean of the truncated power law on `[lo, hi]`.
fn power_law_mean(tau: f64, lo: f64, hi: f64) -> f64 {
    let int = |p: f64| {
        if p.abs() < 1e-12 {
            (hi / lo).ln()
        } else {
            (hi.powf(p) - lo.powf(p)) / p
        }
    };
    int(2.0 - tau) / int(1.0 - tau)
}

/// The lower cut-off giving the wanted mean (bisection; the mean rises with the cut-off).
fn lower_cutoff(tau: f64, mean: f64, hi: f64) -> f64 {
    let (mut a, mut b) = (1e-3_f64.min(mean), mean);
    for _ in 0..100 {
        let mid = 0.5 * (a + b);
        if power_law_mean(tau, mid, hi) < mean {
            a = mid;
        } else {
            b = mid;
        }
    }
    0.5 * (a + b)
}

/// Index `k` in `lo..hi` with `prefix[k] <= x < prefix[k + 1]` (`prefix` is non-decreasing).
fn locate(prefix: &[f64], lo: usize, hi: usize, x: f64) -> usize {
    let k = prefix[lo..=hi].partition_point(|&p| p <= x);
    (lo + k.saturating_sub(1)).min(hi - 1)
}

/// Generates the graph.
///
/// # Errors
/// [`DecompositionError::Parameter`] for parameters that cannot give such a graph.
pub fn planted_graph(params: &PlantedParams) -> Result<PlantedGraph, DecompositionError> {
    params.validate()?;
    let n = params.nodes;
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
    // Community sizes, the last one trimmed (or merged into the previous when too small).
    let mut sizes: Vec<usize> = Vec::new();
    let mut total = 0;
    while total < n {
        let s = power_law(
            &mut rng,
            params.community_exponent,
            params.min_community as f64,
            params.max_community as f64 + 1.0,
        )
        .floor() as usize;
        let s = s.clamp(params.min_community, params.max_community);
        let s = s.min(n - total);
        sizes.push(s);
        total += s;
    }
    if sizes.len() > 1 && *sizes.last().expect("non-empty") < params.min_community {
        let last = sizes.pop().expect("non-empty");
        *sizes.last_mut().expect("non-empty") += last;
    }
    // Members in community order are a random permutation of the nodes.
    let mut members: Vec<u32> = (0..n as u32).collect();
    rand::seq::SliceRandom::shuffle(members.as_mut_slice(), &mut rng);
    let mut community_start = Vec::with_capacity(sizes.len() + 1);
    let mut communities = vec![0u32; n];
    community_start.push(0);
    for (c, &s) in sizes.iter().enumerate() {
        let lo = *community_start.last().expect("non-empty");
        for &v in &members[lo..lo + s] {
            communities[v as usize] = c as u32;
        }
        community_start.push(lo + s);
    }
    // Out-degrees and in-propensities.
    let k_min = lower_cutoff(
        params.degree_exponent,
        params.mean_degree,
        params.max_degree,
    );
    let draw_degree =
        |rng: &mut ChaCha8Rng| power_law(rng, params.degree_exponent, k_min, params.max_degree);
    let out_degree: Vec<f64> = (0..n).map(|_| draw_degree(&mut rng)).collect();
    // Prefix sums of the in-propensity over `members` (community order).
    let mut prefix = Vec::with_capacity(n + 1);
    let mut acc = 0.0;
    prefix.push(0.0);
    for _ in 0..n {
        acc += draw_degree(&mut rng);
        prefix.push(acc);
    }
    let mut edges: Vec<(u32, u32)> = Vec::with_capacity((params.mean_degree * n as f64) as usize);
    let mut row: Vec<u32> = Vec::new();
    for v in 0..n {
        let d = out_degree[v];
        // Stochastic rounding keeps the mean degree.
        let d = (d.floor() + f64::from(u8::from(rng.random::<f64>() < d.fract()))) as usize;
        let c = communities[v] as usize;
        let (lo, hi) = (community_start[c], community_start[c + 1]);
        let internal = ((1.0 - params.mixing) * d as f64).round() as usize;
        row.clear();
        for k in 0..d {
            let inside = k < internal;
            for _attempt in 0..8 {
                let t = if inside {
                    let x = prefix[lo] + rng.random::<f64>() * (prefix[hi] - prefix[lo]);
                    members[locate(&prefix, lo, hi, x)]
                } else {
                    let x = rng.random::<f64>() * prefix[n];
                    members[locate(&prefix, 0, n, x)]
                };
                let outside_ok = inside || communities[t as usize] as usize != c;
                if t as usize != v && outside_ok && !row.contains(&t) {
                    row.push(t);
                    break;
                }
            }
        }
        row.sort_unstable();
        edges.extend(row.iter().map(|&t| (v as u32, t)));
    }
    Ok(PlantedGraph {
        nodes: n,
        edges,
        communities,
        community_count: sizes.len(),
    })
}

/// Normalized mutual information `2 I(A; B) / (H(A) + H(B))` of two partitions of the same
/// nodes (1 for identical partitions up to renaming; 1 when both are a single community).
///
/// # Errors
/// [`DecompositionError::Shape`] when the lengths differ.
pub fn normalized_mutual_information(a: &[usize], b: &[usize]) -> Result<f64, DecompositionError> {
    if a.len() != b.len() {
        return Err(DecompositionError::Shape(format!(
            "partitions of {} and {} nodes",
            a.len(),
            b.len()
        )));
    }
    let n = a.len() as f64;
    if a.is_empty() {
        return Ok(1.0);
    }
    let entropy = |counts: &mut dyn Iterator<Item = usize>| -> f64 {
        counts
            .map(|c| {
                let p = c as f64 / n;
                -p * p.ln()
            })
            .sum()
    };
    let tally = |labels: &[usize]| -> Vec<usize> {
        let mut sorted = labels.to_vec();
        sorted.sort_unstable();
        runs(&sorted)
    };
    let h_a = entropy(&mut tally(a).into_iter());
    let h_b = entropy(&mut tally(b).into_iter());
    let mut joint: Vec<(usize, usize)> = a.iter().copied().zip(b.iter().copied()).collect();
    joint.sort_unstable();
    let h_ab = entropy(&mut runs(&joint).into_iter());
    if h_a + h_b == 0.0 {
        return Ok(1.0);
    }
    let mutual = h_a + h_b - h_ab;
    Ok((2.0 * mutual / (h_a + h_b)).clamp(0.0, 1.0))
}

/// Lengths of the runs of equal items of a sorted slice.
fn runs<T: PartialEq>(sorted: &[T]) -> Vec<usize> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < sorted.len() {
        let mut j = i + 1;
        while j < sorted.len() && sorted[j] == sorted[i] {
            j += 1;
        }
        out.push(j - i);
        i = j;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nmi_of_known_partitions() {
        assert!(
            (normalized_mutual_information(&[0, 0, 1, 1], &[5, 5, 2, 2]).unwrap() - 1.0).abs()
                < 1e-15
        );
        // A = {01}{23}, B = {012}{3}: H(A) = ln 2, H(B) = -(3/4 ln 3/4 + 1/4 ln 1/4),
        // H(A, B) = -(2 · 1/4 ln 1/4 + 1/2 ln 1/2).
        let h_a = 2f64.ln();
        let h_b = -(0.75 * 0.75f64.ln() + 0.25 * 0.25f64.ln());
        let h_ab = -(0.5 * 0.25f64.ln() + 0.5 * 0.5f64.ln());
        let expect = 2.0 * (h_a + h_b - h_ab) / (h_a + h_b);
        let got = normalized_mutual_information(&[0, 0, 1, 1], &[0, 0, 0, 1]).unwrap();
        assert!((got - expect).abs() < 1e-12, "{got} vs {expect}");
        assert!(normalized_mutual_information(&[0, 1], &[0]).is_err());
    }

    #[test]
    fn planted_graph_has_the_asked_shape_and_is_reproducible() {
        let p = PlantedParams::benchmark(5000, 3);
        let g = planted_graph(&p).unwrap();
        let per_node = g.edges.len() as f64 / g.nodes as f64;
        assert!((per_node - 13.0).abs() < 0.6, "{per_node} edges per node");
        assert!(g.edges.iter().all(|&(a, b)| a != b));
        let mut sorted = g.edges.clone();
        sorted.sort_unstable();
        sorted.dedup();
        assert_eq!(sorted.len(), g.edges.len(), "repeated edges");
        let inside = g
            .edges
            .iter()
            .filter(|&&(a, b)| g.communities[a as usize] == g.communities[b as usize])
            .count() as f64
            / g.edges.len() as f64;
        assert!(
            (inside - (1.0 - p.mixing)).abs() < 0.03,
            "inside fraction {inside}"
        );
        assert!(g.community_count >= 5000 / 500 && g.community_count <= 5000 / 50);
        let h = planted_graph(&p).unwrap();
        assert_eq!(g.edges, h.edges);
        assert_eq!(g.communities, h.communities);
        assert!(planted_graph(&PlantedParams {
            mixing: 0.0,
            max_degree: 80.0,
            ..p
        })
        .is_err());
    }
}
