//! The study's tables as Markdown: the indices of eq. (14) per controller (like the paper's
//! Tables 5 and 6), the iteration statistics of the cooperating agents (like Table 7), solve
//! times per agent against the 5 s and 60 s samples, and the Case 3 sweep.

use std::fmt::Write;

use crate::run::Summary;

/// How every index is sampled and in which unit (printed under each table).
pub const SAMPLING_NOTE: &str = "\
How the sums are sampled (eq. 14; `harness::kpi`): one term per 5 s control sample, taken at \
the end of each sample t_(k+1) against the instruction valid then (17,280 terms in 24 h). \
E_p = sum |P_sl - (1 + xi) y_e^b| in kW (a sum of kW values, not an energy); \
E_t = sum of the distance of t_br to the comfort band in K; \
E_e = the profit of eq. (5c) integrated over time in CAD (prices in CAD/MWh times each \
sample's energy, fuel at p_f CAD/kg times kg burnt, the fine p_pn on the energy not delivered \
as instructed), plus the end-of-day value of the energy left in the storages (delta_C_es, CAD); \
E_glb = 0.05 E_p + 3.5 E_t - 10 E_e (the paper's normalization). \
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

/// The tables of one capacity's runs.
pub fn capacity_tables(s: &Summary) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Case {}: capacity c = {:.0} %, seed {}, {} h at {} s steps\n",
        s.case,
        s.capacity * 100.0,
        s.seed,
        s.hours,
        s.step_s
    );
    let _ = writeln!(md, "FMU GUID `{}`.\n", s.fmu_guid);
    let _ = writeln!(
        md,
        "## Performance indices (like the paper's Table {})\n",
        if s.case == 2 { 6 } else { 5 }
    );
    md.push_str(
        "| Problem | E_p (kW) | E_t (K) | E_e (CAD) | delta_C_es (CAD) | E_glb | % of P4 |\n",
    );
    md.push_str("|---|---:|---:|---:|---:|---:|---:|\n");
    for (name, p) in &s.problems {
        let _ = writeln!(
            md,
            "| {name} | {:.1} | {:.1} | {:.2} | {:.2} | {:.1} | {} |",
            p.kpis.e_p,
            p.kpis.e_t,
            p.kpis.e_e,
            p.kpis.delta_c_es,
            p.kpis.e_glb,
            pct(p.percent_of_p4)
        );
    }
    for (name, e) in &s.errors {
        let _ = writeln!(md, "| {name} | failed: {} | | | | | |", e.replace('|', "/"));
    }
    if let Some(paper) = paper_table(s.case) {
        let _ = writeln!(
            md,
            "\nThe paper's Table {} (24 h) for comparison:\n",
            if s.case == 2 { 6 } else { 5 }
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
    md.push_str("| Problem | mean | min | max | iterating calls | fallbacks |\n");
    md.push_str("|---|---:|---:|---:|---:|---:|\n");
    for (name, p) in &s.problems {
        let it = &p.iterations;
        let _ = writeln!(
            md,
            "| {name} | {:.2} | {} | {} | {} | {} |",
            it.mean, it.min, it.max, it.calls, p.fallbacks
        );
    }
    md.push_str("\n## Solve times per agent against their budgets\n\n");
    md.push_str(
        "The budget is the agent's sample: 60 s for the slow EMPC (`slow`) and the upper \
        layer (`upper`), 5 s for every other agent. Runs share the machine's cores, so solve \
        times of parallel runs include waiting for a core.\n\n",
    );
    md.push_str("| Problem | agent | solves | mean (s) | max (s) | budget (s) | over budget |\n");
    md.push_str("|---|---|---:|---:|---:|---:|---:|\n");
    for (name, p) in &s.problems {
        if p.solve_times.is_empty() {
            let _ = writeln!(md, "| {name} | (no optimizer) | 0 | - | - | - | - |");
        }
        for (agent, t) in &p.solve_times {
            let _ = writeln!(
                md,
                "| {name} | {agent} | {} | {:.4} | {:.4} | {:.0} | {} |",
                t.solves, t.mean_s, t.max_s, t.budget_s, t.over_budget
            );
        }
    }
    md.push_str("\n## Wall time of the closed loops\n\n");
    md.push_str("| Problem | steps | wall time (s) |\n|---|---:|---:|\n");
    for (name, p) in &s.problems {
        let _ = writeln!(md, "| {name} | {} | {:.1} |", p.steps, p.wall_time_s);
    }
    let _ = writeln!(md, "\n{SAMPLING_NOTE}");
    md
}

/// The Case 3 sweep: every index of every controller against the capacity.
pub fn sweep_table(summaries: &[&Summary]) -> String {
    let mut names: Vec<&String> = summaries.iter().flat_map(|s| s.problems.keys()).collect();
    names.sort();
    names.dedup();
    let mut md = String::new();
    if let Some(first) = summaries.first() {
        let _ = writeln!(
            md,
            "# Case {}: indices against the available regulation capacity (seed {}, {} h)\n",
            first.case, first.seed, first.hours
        );
    }
    type Pick = fn(&crate::run::ProblemSummary) -> f64;
    let indices: [(&str, Pick); 4] = [
        ("E_glb", |p| p.kpis.e_glb),
        ("E_p (kW)", |p| p.kpis.e_p),
        ("E_t (K)", |p| p.kpis.e_t),
        ("E_e (CAD)", |p| p.kpis.e_e),
    ];
    for (title, pick) in indices {
        let _ = writeln!(md, "## {title}\n");
        md.push_str("| c (%) |");
        for n in &names {
            let _ = write!(md, " {n} |");
        }
        md.push_str("\n|---:|");
        md.push_str(&"---:|".repeat(names.len()));
        md.push('\n');
        for s in summaries {
            let _ = write!(md, "| {:.0} |", s.capacity * 100.0);
            for n in &names {
                match s.problems.get(*n) {
                    Some(p) => {
                        let _ = write!(md, " {:.2} |", pick(p));
                    }
                    None => md.push_str(" failed |"),
                }
            }
            md.push('\n');
        }
        md.push('\n');
    }
    let _ = writeln!(md, "{SAMPLING_NOTE}");
    md
}
