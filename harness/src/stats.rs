//! Statistics over seeds (issue #19 item 5): each index's mean, sample standard deviation,
//! min and max per controller over the independent realizations, and the paired differences
//! between controllers (the same seed run by both) with Student-t 95 % confidence intervals.
//! An ordering is stated only where its interval excludes zero.

use std::collections::BTreeMap;

use serde::Serialize;
use statrs::distribution::{ContinuousCDF, StudentsT};

use crate::results::ProblemSummary;

/// How an index is read from a run's summary: `None` where the controller has no such index.
pub type Pick = fn(&ProblemSummary) -> Option<f64>;

/// The indices summarized over seeds, with how each is read from a run's summary.
///
/// `iterations` are the coordination rounds of the cooperating agents (the paper's Table 7).
/// A controller without such rounds (the supervisory P2 to P4) has no value: not a mean of 0
/// rounds, which would enter the statistics and the paired differences as a measurement.
pub const INDICES: [(&str, Pick); 6] = [
    ("E_p", |p| Some(p.kpis.e_p)),
    ("E_t", |p| Some(p.kpis.e_t)),
    ("E_e", |p| Some(p.kpis.e_e)),
    ("E_glb", |p| Some(p.kpis.e_glb)),
    ("iterations", |p| {
        (p.iterations.calls > 0).then_some(p.iterations.mean)
    }),
    ("E_e_linear_fine", |p| Some(p.kpis.e_e_linear_fine)),
];

/// Mean, sample standard deviation (n - 1), min and max of a sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Spread {
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (0 for one value).
    pub std: f64,
    /// Smallest.
    pub min: f64,
    /// Largest.
    pub max: f64,
    /// Number of values.
    pub n: usize,
}

impl Spread {
    /// The spread of `values` (`None` when empty).
    pub fn of(values: &[f64]) -> Option<Self> {
        let n = values.len();
        if n == 0 {
            return None;
        }
        let mean = values.iter().sum::<f64>() / n as f64;
        let var = if n > 1 {
            values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64
        } else {
            0.0
        };
        Some(Self {
            mean,
            std: var.sqrt(),
            min: values.iter().copied().fold(f64::INFINITY, f64::min),
            max: values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            n,
        })
    }
}

/// A paired difference A - B over the seeds both ran.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Paired {
    /// Mean difference.
    pub mean: f64,
    /// 95 % confidence interval of the mean difference (Student t with n - 1 degrees of
    /// freedom); `[null, null]` below two pairs.
    pub ci95: [Option<f64>; 2],
    /// Number of pairs.
    pub n: usize,
}

impl Paired {
    /// The difference of `a` and `b`, paired by position.
    pub fn of(a: &[f64], b: &[f64]) -> Option<Self> {
        let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
        let s = Spread::of(&d)?;
        let ci95 = if s.n > 1 {
            let t = StudentsT::new(0.0, 1.0, (s.n - 1) as f64)
                .map(|t| t.inverse_cdf(0.975))
                .unwrap_or(f64::NAN);
            let half = t * s.std / (s.n as f64).sqrt();
            [Some(s.mean - half), Some(s.mean + half)]
        } else {
            [None, None]
        };
        Some(Self {
            mean: s.mean,
            ci95,
            n: s.n,
        })
    }

    /// `A < B` or `A > B` where the interval excludes zero, else `None`.
    pub fn ordering(&self, a: &str, b: &str) -> Option<String> {
        match self.ci95 {
            [_, Some(hi)] if hi < 0.0 => Some(format!("{a} < {b}")),
            [Some(lo), _] if lo > 0.0 => Some(format!("{a} > {b}")),
            _ => None,
        }
    }
}

/// The statistics of one capacity over seeds.
#[derive(Debug, Clone, Serialize)]
pub struct CapacityStats {
    /// Available regulation capacity c (fraction).
    pub capacity: f64,
    /// `problems.<controller>.<index>`: the spread over the seeds whose run completed.
    pub problems: BTreeMap<String, BTreeMap<&'static str, Spread>>,
    /// `paired."<A>-<B>".<index>`: A - B over the seeds both completed, for every pair of the
    /// study's controllers in study order.
    pub paired: BTreeMap<String, BTreeMap<&'static str, Paired>>,
}

impl CapacityStats {
    /// The statistics of `runs`: per seed (in seed order), each controller's summary if its run
    /// completed. `order` is the study's controller order.
    pub fn of(capacity: f64, order: &[&str], runs: &[BTreeMap<String, &ProblemSummary>]) -> Self {
        let mut problems = BTreeMap::new();
        for name in order {
            let mut by_index = BTreeMap::new();
            for (index, pick) in INDICES {
                let values: Vec<f64> = runs
                    .iter()
                    .filter_map(|r| r.get(*name))
                    .filter_map(|p| pick(p))
                    .collect();
                if let Some(s) = Spread::of(&values) {
                    by_index.insert(index, s);
                }
            }
            if !by_index.is_empty() {
                problems.insert(name.to_string(), by_index);
            }
        }
        let mut paired = BTreeMap::new();
        for (i, a) in order.iter().enumerate() {
            for b in &order[i + 1..] {
                let both: Vec<(&ProblemSummary, &ProblemSummary)> = runs
                    .iter()
                    .filter_map(|r| Some((*r.get(*a)?, *r.get(*b)?)))
                    .collect();
                let mut by_index = BTreeMap::new();
                for (index, pick) in INDICES {
                    let (va, vb): (Vec<f64>, Vec<f64>) = both
                        .iter()
                        .filter_map(|(pa, pb)| Some((pick(pa)?, pick(pb)?)))
                        .unzip();
                    if let Some(p) = Paired::of(&va, &vb) {
                        by_index.insert(index, p);
                    }
                }
                if !by_index.is_empty() {
                    paired.insert(format!("{a}-{b}"), by_index);
                }
            }
        }
        Self {
            capacity,
            problems,
            paired,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_and_paired_interval_by_hand() {
        let s = Spread::of(&[1.0, 2.0, 3.0, 6.0]).unwrap();
        assert_eq!((s.mean, s.min, s.max, s.n), (3.0, 1.0, 6.0, 4));
        assert!((s.std - (14.0f64 / 3.0).sqrt()).abs() < 1e-12);
        let one = Spread::of(&[5.0]).unwrap();
        assert_eq!((one.mean, one.std, one.n), (5.0, 0.0, 1));
        assert_eq!(Spread::of(&[]), None);

        // d = (2, 2.5, 3): mean 2.5, sd 0.5, t(0.975, 2) = 4.302653 (tables).
        let p = Paired::of(&[3.0, 4.5, 6.0], &[1.0, 2.0, 3.0]).unwrap();
        let half = 4.302_652_729_7 * 0.5 / 3f64.sqrt();
        assert!((p.ci95[0].unwrap() - (2.5 - half)).abs() < 1e-6);
        assert!((p.ci95[1].unwrap() - (2.5 + half)).abs() < 1e-6);
        assert_eq!(p.ordering("A", "B"), Some("A > B".into()));
        assert_eq!(
            Paired::of(&[1.0, 2.0, 3.0], &[3.0, 4.5, 6.0])
                .unwrap()
                .ordering("A", "B"),
            Some("A < B".into())
        );
        // d = (1, 2, 3): the interval [-0.48, 4.48] contains zero.
        assert_eq!(
            Paired::of(&[2.0, 4.0, 6.0], &[1.0, 2.0, 3.0])
                .unwrap()
                .ordering("A", "B"),
            None
        );
        // An interval that contains zero states no ordering; one pair has no interval.
        let q = Paired::of(&[1.0, 3.0], &[2.0, 1.0]).unwrap();
        assert_eq!(q.ordering("A", "B"), None);
        let single = Paired::of(&[1.0], &[2.0]).unwrap();
        assert_eq!(single.ci95, [None, None]);
        assert_eq!(single.ordering("A", "B"), None);
    }

    fn summary(e_p: f64, rounds: &[u32]) -> ProblemSummary {
        let calls = rounds.len() as u64;
        ProblemSummary {
            kpis: crate::kpi::FinalKpis {
                e_p,
                e_t: 0.0,
                e_e: 0.0,
                e_glb: 0.0,
                delta_c_es: 0.0,
                e_e_linear_fine: 0.0,
            },
            percent_of_p4: None,
            iterations: crate::results::IterationStats {
                mean: rounds.iter().map(|&r| f64::from(r)).sum::<f64>() / calls.max(1) as f64,
                min: rounds.iter().copied().min().unwrap_or(0),
                max: rounds.iter().copied().max().unwrap_or(0),
                calls,
            },
            upper_layer: None,
            fallbacks: 0,
            qp_fallbacks: 0,
            power_split: None,
            steps: 10,
        }
    }

    #[test]
    fn a_controller_without_coordination_rounds_has_no_iterations_index() {
        // Two seeds: P1 iterates (3 and 5 rounds a call), P2 never does.
        let (p1a, p1b) = (summary(10.0, &[3, 3]), summary(12.0, &[5, 5]));
        let (p2a, p2b) = (summary(30.0, &[]), summary(31.0, &[]));
        let runs: Vec<BTreeMap<String, &ProblemSummary>> = vec![
            [("P1".to_string(), &p1a), ("P2".to_string(), &p2a)].into(),
            [("P1".to_string(), &p1b), ("P2".to_string(), &p2b)].into(),
        ];
        let stats = CapacityStats::of(0.25, &["P1", "P2"], &runs);
        let p1 = &stats.problems["P1"]["iterations"];
        assert_eq!((p1.mean, p1.min, p1.max, p1.n), (4.0, 3.0, 5.0, 2));
        assert!(!stats.problems["P2"].contains_key("iterations"));
        assert_eq!(stats.problems["P2"]["E_p"].n, 2);
        let pair = &stats.paired["P1-P2"];
        assert!(!pair.contains_key("iterations"), "{pair:?}");
        assert_eq!(pair["E_p"].mean, -19.5);
    }
}
