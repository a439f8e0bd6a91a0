//! Writers for the results of closed-loop runs: the per-step time series as CSV.
//!
//! Columns are named as the FMU's variables (`G_ff` ... `P_bar`, `z_fc` ... `z_st`, `t_a` ...
//! `Q_o`, the 23 states, `P_sl`, the unit quantities), followed by the grid instruction, the
//! storage references and the running sums of the indices (units in [`crate::kpi`]), the
//! controller's iterations and fallbacks, its named metrics (`Decision::metrics`, units in the
//! names) and each agent's solve time (`solve_time_s:<agent>`, s). A metric or agent that did
//! not report at a point leaves its cell empty.

use std::io::Write;

use plant_model::variables::{DISTURBANCES, INPUTS, INTEGER_INPUTS, STATES};

use crate::closed_loop::RunOutput;

/// Column names of [`write_csv`], in order.
pub fn csv_header(out: &RunOutput) -> Vec<String> {
    let mut h = vec!["time".to_string()];
    let names = INPUTS
        .iter()
        .chain(&INTEGER_INPUTS)
        .chain(&DISTURBANCES)
        .chain(&STATES)
        .map(|s| s.name);
    h.extend(names.map(str::to_string));
    h.push("P_sl".into());
    h.extend(out.quantity_names.iter().map(|n| n.to_string()));
    h.extend(
        [
            "xi",
            "y_e_b",
            "instruction",
            "C_soc_ref",
            "C_sot_ref",
            "E_p",
            "E_t",
            "profit_CAD",
            "iterations",
            "fallbacks",
        ]
        .map(str::to_string),
    );
    let (metrics, agents) = decision_columns(out);
    h.extend(metrics);
    h.extend(agents.iter().map(|a| format!("solve_time_s:{a}")));
    h
}

/// Names of the controller's metrics and of its agents, in the order they first appear.
fn decision_columns(out: &RunOutput) -> (Vec<String>, Vec<String>) {
    let (mut metrics, mut agents): (Vec<String>, Vec<String>) = (Vec::new(), Vec::new());
    for d in out.records.iter().map(|r| &r.decision) {
        for (name, _) in &d.metrics {
            if !metrics.contains(name) {
                metrics.push(name.clone());
            }
        }
        for (name, _) in &d.solve_times {
            if !agents.contains(name) {
                agents.push(name.clone());
            }
        }
    }
    (metrics, agents)
}

/// The value named `name` in `pairs` as a CSV cell (empty when absent).
fn cell(pairs: &[(String, f64)], name: &str) -> String {
    pairs
        .iter()
        .find(|(n, _)| n == name)
        .map_or_else(String::new, |(_, v)| v.to_string())
}

/// Writes the time series of `out` as CSV.
pub fn write_csv(out: &RunOutput, w: impl Write) -> Result<(), csv::Error> {
    let mut wr = csv::Writer::from_writer(w);
    wr.write_record(csv_header(out))?;
    let (metrics, agents) = decision_columns(out);
    for r in &out.records {
        let mut row: Vec<String> = vec![r.time.to_string()];
        row.extend(r.u.iter().map(f64::to_string));
        row.extend(r.z.iter().map(i32::to_string));
        row.extend(r.w.iter().map(f64::to_string));
        row.extend(r.x.iter().map(f64::to_string));
        row.push(r.p_sl.to_string());
        row.extend(r.q.iter().map(f64::to_string));
        row.extend(
            [
                r.xi,
                r.baseline_kw,
                r.instruction_kw,
                r.storage_ref[0],
                r.storage_ref[1],
                r.kpis.e_p,
                r.kpis.e_t,
                r.kpis.profit_cad,
            ]
            .iter()
            .map(f64::to_string),
        );
        row.push(r.decision.iterations.to_string());
        row.push(r.decision.fallbacks.to_string());
        row.extend(metrics.iter().map(|m| cell(&r.decision.metrics, m)));
        row.extend(agents.iter().map(|a| cell(&r.decision.solve_times, a)));
        wr.write_record(&row)?;
    }
    wr.flush()?;
    Ok(())
}
