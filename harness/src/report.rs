//! Writers for the results of closed-loop runs: the per-step time series as CSV.
//!
//! Columns are named as the FMU's variables (`G_ff` ... `P_bar`, `z_fc` ... `z_st`, `t_a` ...
//! `Q_o`, the 23 states, `P_sl`, the unit quantities), followed by the grid instruction, the
//! storage references and the running sums of the indices (units in [`crate::kpi`]), the
//! controller's iterations and fallbacks, its named metrics (`Decision::metrics`, units in the
//! names) and each agent's solve time (`solve_time_s:<agent>`, s). A metric or agent that did
//! not report at a point leaves its cell empty.
//!
//! [`read_csv`] reads such a file back into the records it was written from (every number is
//! written in Rust's shortest round-trip form, so the records come back bit for bit): `ies
//! merge` and the study's aggregation build their summaries, tables and figures from the files,
//! whichever process ran them.

use std::io::{Read, Write};

use controllers::closed_loop::Decision;
use plant_model::variables::{DISTURBANCES, INPUTS, INTEGER_INPUTS, STATES};
use plant_model::{NU, NW, NX, NZ, QUANTITIES};

use crate::closed_loop::{Record, RunOutput};
use crate::kpi::{FinalKpis, Kpis};

/// The fixed columns after the unit quantities, in order.
const TRAILER: [&str; 11] = [
    "xi",
    "y_e_b",
    "instruction",
    "C_soc_ref",
    "C_sot_ref",
    "E_p",
    "E_t",
    "profit_CAD",
    "profit_linear_fine_CAD",
    "iterations",
    "fallbacks",
];

/// Errors of [`read_csv`].
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The CSV could not be read.
    #[error(transparent)]
    Csv(#[from] csv::Error),
    /// The file is not one [`write_csv`] wrote.
    #[error("line {line}: {message}")]
    Format {
        /// 1-based line.
        line: u64,
        /// What is wrong.
        message: String,
    },
}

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
    h.extend(TRAILER.map(str::to_string));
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
                r.kpis.profit_linear_fine_cad,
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

/// Reads a file of [`write_csv`] back into a run of `controller` with final indices `kpis`
/// (kept beside the CSV: the end-of-day correction is not a column).
pub fn read_csv(controller: &str, kpis: FinalKpis, r: impl Read) -> Result<RunOutput, ReadError> {
    let mut rd = csv::Reader::from_reader(r);
    let header: Vec<String> = rd.headers()?.iter().map(str::to_string).collect();
    let fixed = 1 + NU + NZ + NW + NX + 1;
    let bad = |line: u64, message: String| ReadError::Format { line, message };
    let trailer_at = header
        .iter()
        .position(|h| h == TRAILER[0])
        .filter(|&i| i >= fixed)
        .ok_or_else(|| bad(1, "not a run's time series (no xi column)".into()))?;
    let quantity_names = header[fixed..trailer_at]
        .iter()
        .map(|h| {
            QUANTITIES
                .iter()
                .find(|q| q.name == h)
                .map(|q| q.name)
                .ok_or_else(|| bad(1, format!("unknown unit quantity {h:?}")))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let extra_at = trailer_at + TRAILER.len();
    if header.len() < extra_at || header[trailer_at..extra_at] != TRAILER.map(str::to_string) {
        return Err(bad(
            1,
            format!("columns after the quantities are not {TRAILER:?}"),
        ));
    }
    let (mut metrics, mut agents) = (Vec::new(), Vec::new());
    for (i, h) in header.iter().enumerate().skip(extra_at) {
        match h.strip_prefix("solve_time_s:") {
            Some(agent) => agents.push((i, agent.to_string())),
            None => metrics.push((i, h.clone())),
        }
    }
    let mut records = Vec::new();
    for (k, row) in rd.records().enumerate() {
        let row = row?;
        let line = k as u64 + 2;
        let num = |i: usize| -> Result<f64, ReadError> {
            row.get(i)
                .and_then(|c| c.parse::<f64>().ok())
                .ok_or_else(|| bad(line, format!("column {:?} is not a number", header[i])))
        };
        let int = |i: usize| -> Result<i64, ReadError> {
            row.get(i)
                .and_then(|c| c.parse::<i64>().ok())
                .ok_or_else(|| bad(line, format!("column {:?} is not an integer", header[i])))
        };
        let mut u = [0.0; NU];
        let mut z = [0; NZ];
        let mut w = [0.0; NW];
        let mut x = [0.0; NX];
        let mut col = 1;
        for v in &mut u {
            *v = num(col)?;
            col += 1;
        }
        for v in &mut z {
            *v = i32::try_from(int(col)?).map_err(|e| bad(line, e.to_string()))?;
            col += 1;
        }
        for v in &mut w {
            *v = num(col)?;
            col += 1;
        }
        for v in &mut x {
            *v = num(col)?;
            col += 1;
        }
        let p_sl = num(col)?;
        let q = (fixed..trailer_at)
            .map(num)
            .collect::<Result<Vec<_>, _>>()?;
        let t = trailer_at;
        let present = |pairs: &[(usize, String)]| -> Result<Vec<(String, f64)>, ReadError> {
            let mut out = Vec::new();
            for (i, name) in pairs {
                if row.get(*i).is_some_and(|c| !c.is_empty()) {
                    out.push((name.clone(), num(*i)?));
                }
            }
            Ok(out)
        };
        records.push(Record {
            time: num(0)?,
            u,
            z,
            w,
            x,
            p_sl,
            q,
            xi: num(t)?,
            baseline_kw: num(t + 1)?,
            instruction_kw: num(t + 2)?,
            storage_ref: [num(t + 3)?, num(t + 4)?],
            kpis: Kpis {
                e_p: num(t + 5)?,
                e_t: num(t + 6)?,
                profit_cad: num(t + 7)?,
                profit_linear_fine_cad: num(t + 8)?,
                samples: k as u64,
            },
            decision: Decision {
                iterations: u32::try_from(int(t + 9)?).map_err(|e| bad(line, e.to_string()))?,
                fallbacks: u32::try_from(int(t + 10)?).map_err(|e| bad(line, e.to_string()))?,
                metrics: present(&metrics)?,
                solve_times: present(&agents)?,
            },
        });
    }
    if records.is_empty() {
        return Err(bad(2, "no records".into()));
    }
    Ok(RunOutput {
        controller: controller.to_string(),
        records,
        kpis,
        quantity_names,
        // Not in the CSV: the run file counts them.
        fallbacks: Default::default(),
    })
}
