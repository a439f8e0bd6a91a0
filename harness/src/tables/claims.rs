//! The paper's checkable claims about Case 3 (section 5.3, Fig. 20) as pass/fail lines of the
//! sweep's `tables.md`, each decided from the statistics over seeds:
//!
//! 1. E_p rises with the capacity c for every controller (the mean at each c above the mean at
//!    the c before);
//! 2. P1 below P2 below P3 and P4 at every c (E_glb; each step a paired difference whose 95 %
//!    interval lies below zero);
//! 3. E_t rises above 25 % (the mean at 30 % above the mean at 25 %, every controller);
//! 4. the instruction is infeasible at 30 % near 42,700 s (the largest deviation |P_sl - I| of
//!    every controller's first-seed run at 30 % within half an hour of 42,700 s).
//!
//! A claim that the intervals cannot resolve is "not resolved", not "fail".

use std::fmt::Write;

use crate::stats::CapacityStats;

/// Where the paper places the infeasible instruction at c = 30 %, s since 00:00.
pub const INFEASIBLE_AT_S: f64 = 42_700.0;
/// How near the largest deviation must be to [`INFEASIBLE_AT_S`], s.
pub const INFEASIBLE_WINDOW_S: f64 = 1_800.0;

/// One controller's largest deviation from the instruction in one run: `(controller, time s,
/// |P_sl - I| kW)`.
pub type Peak = (String, f64, f64);

/// The verdict of one claim.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// The data support the claim.
    Pass,
    /// The data contradict it.
    Fail,
    /// The intervals include zero (or a controller or capacity is missing).
    NotResolved,
}

impl Verdict {
    fn word(self) -> &'static str {
        match self {
            Verdict::Pass => "PASS",
            Verdict::Fail => "FAIL",
            Verdict::NotResolved => "not resolved",
        }
    }

    /// Every verdict passes: pass; any fails: fail; else not resolved.
    fn all(vs: impl IntoIterator<Item = Verdict>) -> Verdict {
        let vs: Vec<Verdict> = vs.into_iter().collect();
        if vs.is_empty() {
            Verdict::NotResolved
        } else if vs.contains(&Verdict::Fail) {
            Verdict::Fail
        } else if vs.iter().all(|&v| v == Verdict::Pass) {
            Verdict::Pass
        } else {
            Verdict::NotResolved
        }
    }
}

fn mean(cs: &CapacityStats, name: &str, index: &str) -> Option<f64> {
    Some(cs.problems.get(name)?.get(index)?.mean)
}

fn at(stats: &[CapacityStats], c: f64) -> Option<&CapacityStats> {
    stats.iter().find(|cs| (cs.capacity - c).abs() < 1e-9)
}

/// `a < b` on E_glb with confidence: pass when the paired interval of a - b lies below zero,
/// fail when above, else not resolved.
fn below(cs: &CapacityStats, a: &str, b: &str) -> Verdict {
    let p = cs
        .paired
        .get(&format!("{a}-{b}"))
        .and_then(|m| m.get("E_glb"))
        .map(|p| (p.ci95, 1.0))
        .or_else(|| {
            cs.paired
                .get(&format!("{b}-{a}"))
                .and_then(|m| m.get("E_glb"))
                .map(|p| (p.ci95, -1.0))
        });
    match p {
        Some(([Some(lo), Some(hi)], sign)) => {
            let (lo, hi) = if sign > 0.0 { (lo, hi) } else { (-hi, -lo) };
            if hi < 0.0 {
                Verdict::Pass
            } else if lo > 0.0 {
                Verdict::Fail
            } else {
                Verdict::NotResolved
            }
        }
        _ => Verdict::NotResolved,
    }
}

/// The claims as Markdown: a heading, one line per claim with its verdict and the figures it
/// rests on. `order` is the study's controllers, `peaks` every controller's largest deviation
/// in its first-seed run at c = 30 %.
pub fn case3_claims(order: &[&str], stats: &[CapacityStats], peaks: &[Peak]) -> String {
    let mut md = String::from("## The paper's claims about Case 3 (pass/fail)\n\n");
    // 1. E_p rises with c.
    let mut lines = Vec::new();
    let mut verdicts = Vec::new();
    for name in order {
        let means: Vec<f64> = stats
            .iter()
            .filter_map(|cs| mean(cs, name, "E_p"))
            .collect();
        let v = if means.len() < 2 || means.len() < stats.len() {
            Verdict::NotResolved
        } else if means.windows(2).all(|w| w[1] > w[0]) {
            Verdict::Pass
        } else {
            Verdict::Fail
        };
        verdicts.push(v);
        let shown: Vec<String> = means.iter().map(|m| format!("{m:.0}")).collect();
        lines.push(format!("{name} {} ({})", v.word(), shown.join(", ")));
    }
    let _ = writeln!(
        md,
        "- **{}**: E_p rises with c for every controller (mean E_p at each c): {}.",
        Verdict::all(verdicts).word(),
        lines.join("; ")
    );
    // 2. P1 < P2 < P3, P4 on E_glb at every c.
    let has = |n: &str| order.contains(&n);
    if ["P1", "P2", "P3", "P4"].iter().all(|n| has(n)) {
        let mut verdicts = Vec::new();
        let mut lines = Vec::new();
        for cs in stats {
            let steps = [
                below(cs, "P1", "P2"),
                below(cs, "P2", "P3"),
                below(cs, "P2", "P4"),
            ];
            let v = Verdict::all(steps);
            verdicts.push(v);
            lines.push(format!(
                "{:.0} %: P1<P2 {}, P2<P3 {}, P2<P4 {}",
                cs.capacity * 100.0,
                steps[0].word(),
                steps[1].word(),
                steps[2].word()
            ));
        }
        let _ = writeln!(
            md,
            "- **{}**: P1 below P2 below P3 and P4 at every c (E_glb, paired 95 % intervals): {}.",
            Verdict::all(verdicts).word(),
            lines.join("; ")
        );
    } else {
        md.push_str("- **not resolved**: P1 below P2 below P3 and P4 at every c (the study lacks one of P1 to P4).\n");
    }
    // 3. E_t rises above 25 %.
    match (at(stats, 0.25), at(stats, 0.30)) {
        (Some(a), Some(b)) => {
            let mut verdicts = Vec::new();
            let mut lines = Vec::new();
            for name in order {
                let v = match (mean(a, name, "E_t"), mean(b, name, "E_t")) {
                    (Some(x), Some(y)) => {
                        lines.push(format!("{name} {x:.1} -> {y:.1}"));
                        if y > x {
                            Verdict::Pass
                        } else {
                            Verdict::Fail
                        }
                    }
                    _ => Verdict::NotResolved,
                };
                verdicts.push(v);
            }
            let _ = writeln!(
                md,
                "- **{}**: E_t rises above 25 % (mean E_t at 25 % -> 30 %): {}.",
                Verdict::all(verdicts).word(),
                lines.join("; ")
            );
        }
        _ => md
            .push_str("- **not resolved**: E_t rises above 25 % (the sweep lacks 25 % or 30 %).\n"),
    }
    // 4. The infeasible instruction at 30 %.
    let verdicts: Vec<Verdict> = peaks
        .iter()
        .map(|(_, t, _)| {
            if (t - INFEASIBLE_AT_S).abs() <= INFEASIBLE_WINDOW_S {
                Verdict::Pass
            } else {
                Verdict::Fail
            }
        })
        .collect();
    let lines: Vec<String> = peaks
        .iter()
        .map(|(n, t, d)| format!("{n} {d:.1} kW at {t:.0} s"))
        .collect();
    let _ = writeln!(
        md,
        "- **{}**: the instruction is infeasible at 30 % near {INFEASIBLE_AT_S:.0} s (every \
         controller's largest |P_sl - I| of its first-seed run within {INFEASIBLE_WINDOW_S:.0} s \
         of it): {}.",
        Verdict::all(verdicts).word(),
        if lines.is_empty() {
            "no run at 30 %".to_string()
        } else {
            lines.join("; ")
        }
    );
    md.push('\n');
    md
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use super::*;
    use crate::stats::{Paired, Spread};

    fn spread(mean: f64) -> Spread {
        Spread {
            mean,
            std: 0.0,
            min: mean,
            max: mean,
            n: 3,
        }
    }

    fn cs(c: f64, e_p: [f64; 2], e_t: [f64; 2], glb_ci: [f64; 2]) -> CapacityStats {
        let mut problems = BTreeMap::new();
        for (i, name) in ["P1", "P2"].iter().enumerate() {
            let mut m = BTreeMap::new();
            m.insert("E_p", spread(e_p[i]));
            m.insert("E_t", spread(e_t[i]));
            problems.insert(name.to_string(), m);
        }
        let mut paired = BTreeMap::new();
        let mut m = BTreeMap::new();
        m.insert(
            "E_glb",
            Paired {
                mean: (glb_ci[0] + glb_ci[1]) / 2.0,
                ci95: [Some(glb_ci[0]), Some(glb_ci[1])],
                n: 3,
            },
        );
        paired.insert("P1-P2".to_string(), m);
        CapacityStats {
            capacity: c,
            problems,
            paired,
        }
    }

    #[test]
    fn claims_pass_fail_and_stay_unresolved_as_the_data_say() {
        let stats = vec![
            cs(0.25, [10.0, 20.0], [1.0, 2.0], [-5.0, -1.0]),
            cs(0.30, [12.0, 19.0], [3.0, 2.0], [-1.0, 1.0]),
        ];
        let peaks = vec![
            ("P1".to_string(), 42_000.0, 9.0),
            ("P2".to_string(), 60_000.0, 7.0),
        ];
        let md = case3_claims(&["P1", "P2"], &stats, &peaks);
        // P2's E_p falls from 25 to 30 %.
        assert!(md.contains("- **FAIL**: E_p rises"), "{md}");
        assert!(md.contains("P1 PASS (10, 12)"), "{md}");
        assert!(
            md.contains("- **not resolved**: P1 below P2 below P3"),
            "{md}"
        );
        // P2's E_t does not rise.
        assert!(md.contains("- **FAIL**: E_t rises above 25 %"), "{md}");
        assert!(
            md.contains("- **FAIL**: the instruction is infeasible"),
            "{md}"
        );
        assert_eq!(below(&stats[0], "P1", "P2"), Verdict::Pass);
        assert_eq!(below(&stats[0], "P2", "P1"), Verdict::Fail);
        assert_eq!(below(&stats[1], "P1", "P2"), Verdict::NotResolved);
        let near = vec![("P1".to_string(), 43_000.0, 9.0)];
        assert!(case3_claims(&["P1"], &stats[..1], &near)
            .contains("- **PASS**: the instruction is infeasible"));
    }
}
