//! The report of `ies bench`: our figures and IPOPT's per instance kind, the whole-run
//! figures, and the table printed without `--json`.

use std::collections::BTreeMap;

use serde::Serialize;
use serde_json::Value;

use super::args::COST_TOL;
use super::error::BenchError;
use super::instances::BenchInstance;
use super::ours::OursFigures;

/// One instance kind's row.
#[derive(Debug, Clone, Serialize)]
pub struct InstanceRow {
    /// Decision variables `(N+1) nx + N nu + N ns`.
    pub variables: usize,
    /// Our median, ms.
    pub ours_median_ms: f64,
    /// Our 95th percentile, ms.
    pub ours_p95_ms: f64,
    /// IPOPT's median, ms (`None` when the script did not run).
    pub ipopt_median_ms: Option<f64>,
    /// IPOPT's 95th percentile, ms.
    pub ipopt_p95_ms: Option<f64>,
    /// `ipopt_median_ms / ours_median_ms`.
    pub speedup_vs_ipopt: Option<f64>,
    /// `|J_ipopt - J_ours| / |J_ours|`.
    pub cost_rel_diff: Option<f64>,
    /// Whether the costs agree within [`COST_TOL`] (only then do the times compare; also when
    /// our solve stopped at its iteration limit, see [`OursFigures::status`]).
    pub comparable: bool,
    /// IPOPT's iterations and return status.
    pub ipopt_iterations: Option<u64>,
    /// IPOPT's return status.
    pub ipopt_status: Option<String>,
    /// IPOPT's Hessian setting in these figures (`exact` or `limited-memory`, see
    /// [`super::IpoptHessian`]).
    pub ipopt_hessian: Option<String>,
    /// Clarabel's time on the sparse QP over the condensed path's (condensing and expansion
    /// included) on the same QP, both solved in this run ([`mpc::compare_qp_paths`]): the median
    /// over the QPs of one of our solves, and of that the median over the run's repeats
    /// ([`BenchInstance::compare_qp_paths_repeated`]); `None` when no QP took the condensed path.
    pub qp_speedup_vs_clarabel: Option<f64>,
    /// Largest relative difference of the two paths' QP steps over those QPs, in the problem's
    /// typical magnitudes ([`mpc::QpComparison::max_rel_diff`]).
    pub qp_max_rel_diff: Option<f64>,
    /// Largest relative difference of the two paths' QP objectives over those QPs.
    pub qp_max_rel_objective_diff: Option<f64>,
    /// Largest relative difference of the two paths' multipliers of the dynamics rows.
    pub qp_max_rel_multiplier_diff: Option<f64>,
    /// QPs of that solve the condensed path did not solve (sent to clarabel).
    pub qp_fallbacks: usize,
    /// Our SQP iterations per solve, median over the repeats.
    pub sqp_iterations: f64,
    /// Our figures in detail.
    pub ours: OursFigures,
}

/// The whole report (`--json`).
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// Per instance kind.
    pub instances: BTreeMap<String, InstanceRow>,
    /// Wall time of a 24 h P1 run through the FMU, s.
    pub p1_day_wall_s: Option<f64>,
    /// Wall time of Case 1 with P1 to P4, s.
    pub case1_wall_s: Option<f64>,
    /// `fmi2DoStep` calls per second at 5 s steps through `fmi-import`.
    pub fmu_steps_per_s: Option<f64>,
    /// Peak resident set size of this process, MB (`VmHWM`; the Python solver runs apart).
    pub peak_rss_mb: Option<f64>,
    /// Why a figure is missing, and other remarks.
    pub notes: Vec<String>,
}

/// One row per instance: our figures over `repeats` solves against IPOPT's (`ipopt`, the
/// script's records, matched by kind); a solve that did not converge is noted in `notes`.
pub fn rows(
    instances: &[BenchInstance],
    ipopt: &[Value],
    repeats: usize,
    notes: &mut Vec<String>,
) -> Result<BTreeMap<String, InstanceRow>, BenchError> {
    let mut rows = BTreeMap::new();
    for inst in instances {
        let ours = inst.time(repeats)?;
        if ours.status != "Converged" {
            notes.push(format!(
                "{}: our solve ended with {} after {} SQP iterations (horizon {}); its time \
                 compares only if its cost agrees with IPOPT's",
                inst.kind,
                ours.status,
                ours.sqp_iterations,
                inst.horizon()
            ));
        }
        let ip = ipopt
            .iter()
            .find(|v| v["kind"].as_str() == Some(inst.kind.as_str()));
        let ipopt_median_ms = ip.and_then(|v| v["median_ms"].as_f64());
        let ipopt_cost = ip.and_then(|v| v["cost"].as_f64());
        let cost_rel_diff = ipopt_cost.map(|c| (c - ours.cost).abs() / ours.cost.abs().max(1e-12));
        let comparable = cost_rel_diff.is_some_and(|d| d < COST_TOL);
        let paths = inst.compare_qp_paths_repeated(repeats)?;
        let measured = paths.qps > 0;
        if paths.fallbacks > 0 {
            notes.push(format!(
                "{}: the condensed path sent {} of its QPs to clarabel: {:?}",
                inst.kind, paths.fallbacks, paths.fallback_reasons
            ));
        }
        rows.insert(
            inst.kind.clone(),
            InstanceRow {
                variables: inst.variables(),
                ours_median_ms: ours.median_ms,
                ours_p95_ms: ours.p95_ms,
                ipopt_median_ms,
                ipopt_p95_ms: ip.and_then(|v| v["p95_ms"].as_f64()),
                speedup_vs_ipopt: ipopt_median_ms.map(|m| m / ours.median_ms),
                cost_rel_diff,
                comparable,
                ipopt_iterations: ip.and_then(|v| v["iterations"].as_u64()),
                ipopt_status: ip.and_then(|v| v["status"].as_str().map(String::from)),
                ipopt_hessian: ip.and_then(|v| v["hessian"].as_str().map(String::from)),
                qp_speedup_vs_clarabel: measured.then_some(paths.speedup),
                qp_max_rel_diff: measured.then_some(paths.max_rel_diff),
                qp_max_rel_objective_diff: measured.then_some(paths.max_rel_objective_diff),
                qp_max_rel_multiplier_diff: measured.then_some(paths.max_rel_multiplier_diff),
                qp_fallbacks: paths.fallbacks,
                sqp_iterations: ours.sqp_iterations_median,
                ours,
            },
        );
    }
    Ok(rows)
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "-".into(), |x| format!("{x:.digits$}"))
}

/// The report as a table on stdout.
pub fn print_table(r: &Report) {
    println!(
        "{:<7} {:>5} {:>10} {:>10} {:>11} {:>7} {:>8} {:>10} {:>5}  {:>17} {:>5} {:>9} {:>8}",
        "kind",
        "vars",
        "ours med",
        "ours p95",
        "IPOPT med",
        "Hessian",
        "speedup",
        "cost diff",
        "ok",
        "ours QP/lin/other",
        "SQP",
        "QP vs cl.",
        "QP diff"
    );
    for (kind, row) in &r.instances {
        let hessian = match row.ipopt_hessian.as_deref() {
            Some("exact") => "exact",
            Some("limited-memory") => "L-BFGS",
            Some(_) | None => "-",
        };
        println!(
            "{:<7} {:>5} {:>8.2}ms {:>8.2}ms {:>9}ms {:>7} {:>7}x {:>10} {:>5}  {:>5.0}%/{:.0}%/{:.0}% {:>5} {:>8}x {:>8}",
            kind,
            row.variables,
            row.ours_median_ms,
            row.ours_p95_ms,
            opt(row.ipopt_median_ms, 1),
            hessian,
            opt(row.speedup_vs_ipopt, 1),
            row.cost_rel_diff
                .map_or_else(|| "-".into(), |d| format!("{d:.1e}")),
            if row.comparable { "yes" } else { "no" },
            100.0 * row.ours.qp_share,
            100.0 * row.ours.linearize_share,
            100.0 * row.ours.other_share,
            row.sqp_iterations,
            opt(row.qp_speedup_vs_clarabel, 1),
            row.qp_max_rel_diff
                .map_or_else(|| "-".into(), |d| format!("{d:.1e}")),
        );
    }
    println!(
        "FMU doStep (5 s steps): {} steps/s",
        opt(r.fmu_steps_per_s, 0)
    );
    println!("24 h P1 run: {} s", opt(r.p1_day_wall_s, 1));
    println!("Case 1, P1-P4: {} s", opt(r.case1_wall_s, 1));
    println!("peak RSS: {} MB", opt(r.peak_rss_mb, 1));
    for n in &r.notes {
        println!("note: {n}");
    }
}
