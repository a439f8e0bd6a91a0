//! The study's tables as Markdown: the indices of eq. (14) per controller (like the paper's
//! Tables 5 and 6) for one realization and over seeds (mean, standard deviation, min, max, and
//! the paired differences with 95 % confidence intervals), the iteration statistics of the
//! cooperating agents (like Table 7), the Case 3 sweep, and (in `timings.md`, apart from the
//! computed results) solve times per agent against the 5 s and 60 s samples.

use std::collections::BTreeMap;
use std::fmt::Write;

pub mod claims;

use crate::layout::StudyDef;
use crate::results::{RunTimings, Summary};
use crate::stats::{CapacityStats, INDICES};

/// What Table 7 counts for each DEMPC variant.
pub const ITERATIONS_NOTE: &str = "\n\
The iterations are the coordination rounds c of section 4.2 at each 5 s sample, as the paper's \
Table 7 counts them. In P1-paper each round solves every agent's NLP to convergence (the \
paper's algorithm); in P1 each round is one SQP step (one QP) per agent, with the \
convex-combination exchange (weights following the agents' moves) and the absolute \
termination test from the second round on. The supervisory P2 to P4 have no coordination \
rounds, so they have no iterations index (their upper layer's SQP iterations are a table of \
their own).\n";

/// How every index is sampled and in which unit (printed under each table).
pub const SAMPLING_NOTE: &str = "\
How the sums are sampled (eq. 14; `harness::kpi`): one term per 5 s control sample, taken at \
the end of each sample t_(k+1) against the instruction valid then (17,280 terms in 24 h). \
E_p = sum |P_sl - (1 + xi) y_e^b| in kW (a sum of kW values, not an energy); \
E_t = sum of the distance of t_br to the comfort band in K; \
E_e = the profit of eq. (5c) integrated over time in CAD (prices in CAD/MWh times each \
sample's energy, fuel at p_f CAD/kg times kg burnt, minus the fine), plus the end-of-day value of the energy left in the storages (delta_C_es, CAD); \
E_glb = 0.05 E_p + 3.5 E_t - 10 E_e (the paper's normalization). \
E_e's fine is eq. (5c)'s squared deviation (p_pn per kW of deviation squared, as the \
controllers price it); E_e_linear_fine fines the undelivered energy instead (not in E_glb). \
Iterations are counted over the calls at which the cooperating agents iterated; solve times \
are wall-clock seconds per agent call.";

/// One row of the paper's tables: (E_p kW, E_t K, E_e CAD, E_glb, % of P4).
pub type PaperRow = (f64, f64, f64, f64, f64);

/// The paper's Tables 5 (Case 1) and 6 (Case 2), rows P1..P4.
pub fn paper_table(case: u32) -> Option<[PaperRow; 4]> {
    match case {
        1 => Some([
            (10247.0, 380.0, 74.9, 1093.7, 38.5),
            (28908.1, 381.6, 72.4, 2056.9, 72.4),
            (41689.1, 384.0, 71.3, 2715.7, 95.5),
            (41250.6, 427.2, 71.5, 2842.2, 100.0),
        ]),
        2 => Some([
            (6786.1, 346.0, 65.9, 891.4, 44.1),
            (22151.1, 330.3, 64.5, 1618.8, 80.1),
            (27413.4, 395.2, 63.9, 2114.5, 104.6),
            (27121.5, 373.9, 64.3, 2021.4, 100.0),
        ]),
        _ => None,
    }
}

fn pct(p: Option<f64>) -> String {
    p.map_or_else(|| "-".to_string(), |v| format!("{v:.1}"))
}

/// The tables of one realization's runs.
pub fn capacity_tables(s: &Summary) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Case {}: capacity c = {:.0} %, seed {}, {} h at {} s steps, preview {}\n",
        s.case,
        s.capacity * 100.0,
        s.seed,
        s.hours,
        s.step_s,
        s.preview
    );
    let _ = writeln!(md, "FMU GUID `{}`.\n", s.fmu_guid);
    if !s.complete {
        md.push_str("**Incomplete**: these runs stopped early (their indices cover the steps that ran):\n\n");
        for (name, why) in s.incomplete.iter().chain(&s.errors) {
            let _ = writeln!(md, "- {name}: {why}");
        }
        md.push('\n');
    }
    let _ = writeln!(
        md,
        "## Performance indices (like the paper's Table {})\n",
        if s.case == 2 { 6 } else { 5 }
    );
    md.push_str(
        "| Problem | E_p (kW) | E_t (K) | E_e (CAD) | delta_C_es (CAD) | E_glb | % of P4 | E_e_linear_fine (CAD) |\n",
    );
    md.push_str("|---|---:|---:|---:|---:|---:|---:|---:|\n");
    for (name, p) in &s.problems {
        let _ = writeln!(
            md,
            "| {name} | {:.1} | {:.1} | {:.2} | {:.2} | {:.1} | {} | {:.2} |",
            p.kpis.e_p,
            p.kpis.e_t,
            p.kpis.e_e,
            p.kpis.delta_c_es,
            p.kpis.e_glb,
            pct(p.percent_of_p4),
            p.kpis.e_e_linear_fine
        );
    }
    for (name, e) in &s.errors {
        let _ = writeln!(
            md,
            "| {name} | failed: {} | | | | | | |",
            e.replace('|', "/")
        );
    }
    paper_comparison(&mut md, s.case);
    if s.problems.values().any(|p| p.power_split.is_some()) {
        md.push_str(
            "\n## Where the supervisory controllers' power deviation comes from\n\n\
            E_p's terms split at the upper layer's plan of P_sl (each 5 s term \
            |P_sl - I| <= |plan - I| + |P_sl - plan|, I the instruction): the plan against the \
            instruction (the upper layer's 60 s sample-and-hold of a changing instruction and \
            its trade-offs) and the lower layer's tracking of the plan (where the subsystem \
            configurations differ).\n\n",
        );
        md.push_str("| Problem | E_p (kW) | upper plan vs instruction (kW) | lower tracking of the plan (kW) |\n");
        md.push_str("|---|---:|---:|---:|\n");
        for (name, p) in &s.problems {
            if let Some(split) = &p.power_split {
                let _ = writeln!(
                    md,
                    "| {name} | {:.1} | {:.1} | {:.1} |",
                    p.kpis.e_p, split.upper_plan_kw, split.lower_tracking_kw
                );
            }
        }
    }
    md.push_str("\n## Iterations of the cooperating agents (like the paper's Table 7)\n\n");
    md.push_str("| Problem | mean | min | max | iterating calls | fallbacks | steps |\n");
    md.push_str("|---|---:|---:|---:|---:|---:|---:|\n");
    for (name, p) in &s.problems {
        let it = &p.iterations;
        let _ = writeln!(
            md,
            "| {name} | {:.2} | {} | {} | {} | {} | {} |",
            it.mean, it.min, it.max, it.calls, p.fallbacks, p.steps
        );
    }
    md.push_str(ITERATIONS_NOTE);
    if s.problems.values().any(|p| p.upper_layer.is_some()) {
        md.push_str("\n## SQP iterations of the supervisory upper layer (solved to its tolerance every 60 s)\n\n");
        md.push_str("| Problem | solves | mean iterations | max iterations | converged |\n");
        md.push_str("|---|---:|---:|---:|---:|\n");
        for (name, p) in &s.problems {
            if let Some(u) = &p.upper_layer {
                let _ = writeln!(
                    md,
                    "| {name} | {} | {:.2} | {:.0} | {} |",
                    u.solves, u.mean_iterations, u.max_iterations, u.converged
                );
            }
        }
    }
    let _ = writeln!(md, "\n{SAMPLING_NOTE}");
    md
}

fn paper_comparison(md: &mut String, case: u32) {
    if let Some(paper) = paper_table(case) {
        let _ = writeln!(
            md,
            "\nThe paper's Table {} (24 h, one day) for comparison:\n",
            if case == 2 { 6 } else { 5 }
        );
        md.push_str("| Problem | E_p (kW) | E_t (K) | E_e (CAD) | E_glb | % of P4 |\n");
        md.push_str("|---|---:|---:|---:|---:|---:|\n");
        for (i, (e_p, e_t, e_e, e_glb, pct)) in paper.iter().enumerate() {
            let _ = writeln!(
                md,
                "| P{} | {e_p:.1} | {e_t:.1} | {e_e:.1} | {e_glb:.1} | {pct:.1} |",
                i + 1
            );
        }
    }
}

/// Wall-clock facts of one realization's runs (`timings.md`).
pub fn timing_tables(s: &Summary, timings: &BTreeMap<String, RunTimings>) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Case {}: capacity c = {:.0} %, seed {}: wall-clock times\n",
        s.case,
        s.capacity * 100.0,
        s.seed
    );
    md.push_str("## Solve times per agent against their budgets\n\n");
    md.push_str(
        "The budget is the agent's sample: 60 s for the slow EMPC (`slow`) and the upper \
        layer (`upper`), 5 s for every other agent. Runs share the machine's cores, so solve \
        times of parallel runs include waiting for a core.\n\n",
    );
    md.push_str("| Problem | agent | solves | mean (s) | max (s) | budget (s) | over budget |\n");
    md.push_str("|---|---|---:|---:|---:|---:|---:|\n");
    for (name, t) in timings {
        if t.solve_times.is_empty() {
            let _ = writeln!(md, "| {name} | (no optimizer) | 0 | - | - | - | - |");
        }
        for (agent, a) in &t.solve_times {
            let _ = writeln!(
                md,
                "| {name} | {agent} | {} | {:.4} | {:.4} | {:.0} | {} |",
                a.solves, a.mean_s, a.max_s, a.budget_s, a.over_budget
            );
        }
    }
    md.push_str("\n## Wall time of the closed loops\n\n");
    md.push_str("| Problem | steps | wall time (s) |\n|---|---:|---:|\n");
    for (name, t) in timings {
        let steps = s.problems.get(name).map_or(0, |p| p.steps);
        let _ = writeln!(md, "| {name} | {steps} | {:.1} |", t.wall_time_s);
    }
    md
}

/// Significant digits for a statistic's table cell.
fn num(v: f64) -> String {
    if v.abs() >= 100.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.3}")
    }
}

/// The statistics over seeds, per capacity: Tables 5 and 6 as mean, standard deviation, min
/// and max per controller; the paired differences with 95 % intervals and the orderings they
/// support; for a sweep, every index against the capacity.
pub fn study_tables(def: &StudyDef, stats: &[CapacityStats], peaks: &[claims::Peak]) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Case {}: {} seed(s) {:?}, {} h from {} h, preview {}\n",
        def.case,
        def.seeds.len(),
        def.seeds,
        def.hours,
        def.start_h,
        def.preview
    );
    md.push_str(
        "Each index over the seeds whose run completed: mean, sample standard deviation, min, \
        max (n runs). Paired differences A - B over the seeds both completed, with the 95 % \
        Student-t confidence interval of the mean; an ordering is stated only where the \
        interval excludes zero (smaller is better for E_p, E_t, E_glb; larger for E_e).\n\n",
    );
    let order: Vec<&String> = def.controllers.iter().collect();
    if def.case == 3 && stats.len() > 1 {
        let names: Vec<&str> = def.controllers.iter().map(String::as_str).collect();
        md.push_str(&claims::case3_claims(&names, stats, peaks));
    }
    for cs in stats {
        let _ = writeln!(
            md,
            "## c = {:.0} % (like the paper's Table {})\n",
            cs.capacity * 100.0,
            if def.case == 2 { 6 } else { 5 }
        );
        md.push_str("| Problem | index | mean | std | min | max | n |\n");
        md.push_str("|---|---|---:|---:|---:|---:|---:|\n");
        for name in &order {
            let Some(by_index) = cs.problems.get(*name) else {
                let _ = writeln!(md, "| {name} | (no completed run) | | | | | |");
                continue;
            };
            for (index, _) in INDICES {
                if let Some(s) = by_index.get(index) {
                    let _ = writeln!(
                        md,
                        "| {name} | {index} | {} | {} | {} | {} | {} |",
                        num(s.mean),
                        num(s.std),
                        num(s.min),
                        num(s.max),
                        s.n
                    );
                }
            }
        }
        md.push_str("\n### Paired differences\n\n");
        md.push_str("| A - B | index | mean | 95 % CI | n | ordering |\n");
        md.push_str("|---|---|---:|---|---:|---|\n");
        for (i, a) in order.iter().enumerate() {
            for b in &order[i + 1..] {
                let Some(by_index) = cs.paired.get(&format!("{a}-{b}")) else {
                    continue;
                };
                for (index, _) in INDICES {
                    if let Some(p) = by_index.get(index) {
                        let ci = match p.ci95 {
                            [Some(lo), Some(hi)] => format!("[{}, {}]", num(lo), num(hi)),
                            _ => "- (one pair)".to_string(),
                        };
                        let ordering = p
                            .ordering(a, b)
                            .unwrap_or_else(|| "not resolved".to_string());
                        let _ = writeln!(
                            md,
                            "| {a} - {b} | {index} | {} | {ci} | {} | {ordering} |",
                            num(p.mean),
                            p.n
                        );
                    }
                }
            }
        }
        md.push('\n');
    }
    if stats.len() > 1 {
        md.push_str("## Against the available regulation capacity (mean +- std over seeds)\n\n");
        for (index, _) in INDICES {
            let _ = writeln!(md, "### {index}\n");
            md.push_str("| c (%) |");
            for n in &order {
                let _ = write!(md, " {n} |");
            }
            md.push_str("\n|---:|");
            md.push_str(&"---:|".repeat(order.len()));
            md.push('\n');
            for cs in stats {
                let _ = write!(md, "| {:.0} |", cs.capacity * 100.0);
                for n in &order {
                    match cs.problems.get(*n).and_then(|p| p.get(index)) {
                        Some(s) => {
                            let _ = write!(md, " {} +- {} |", num(s.mean), num(s.std));
                        }
                        None => md.push_str(" - |"),
                    }
                }
                md.push('\n');
            }
            md.push('\n');
        }
    }
    if stats.len() == 1 {
        paper_comparison(&mut md, def.case);
    }
    let _ = writeln!(md, "\n{SAMPLING_NOTE}");
    md
}
