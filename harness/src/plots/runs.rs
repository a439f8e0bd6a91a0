//! The closed-loop figures of one capacity (the paper's Figures 13 to 19): power delivered
//! against the grid's instruction with the building temperature in its comfort band, power and
//! cooling of each unit per controller (with zoomed-in panels around the paper's example at
//! 18,780 s), and the storage states against the day-ahead references.

use std::path::Path;

use plotters::prelude::*;
use scenario::Scenario;

use super::chart::{
    figure_numbers, file_name, hours, panel, quantity, Line, PlotResult, COLORS, WIDTH,
};
use crate::closed_loop::{Record, RunOutput};
use crate::results::{Kind, Summary};
use plant_model::index::x::{C_SOC, C_SOT, T_BR};

/// The zoomed-in window of Figure 14, s: five minutes either side of the paper's example (the
/// request moving from about 65 to 93 kW at 18,780 s).
pub const ZOOM_S: [f64; 2] = [18_480.0, 19_080.0];

const TIME: &str = "time (h)";

/// Every closed-loop figure of one capacity into `dir`.
pub fn figures(
    dir: &Path,
    runs: &[(Kind, RunOutput)],
    scenario: &Scenario,
    summary: &Summary,
) -> PlotResult {
    if runs.is_empty() {
        return Ok(());
    }
    let cap = format!("c = {:.0} %", summary.capacity * 100.0);
    let [power_no, units_no, storage_no] = figure_numbers(summary.case, summary.capacity);
    power_and_temperature(
        &dir.join(file_name(power_no, "power_and_temperature")),
        runs,
        scenario,
        &cap,
    )?;
    power_by_controller(&dir.join("power.png"), runs, &cap)?;
    units(&dir.join(file_name(units_no, "units")), runs, &cap, None)?;
    units(
        &dir.join(file_name(units_no, "units_zoom")),
        runs,
        &cap,
        Some(ZOOM_S),
    )?;
    storage(&dir.join(file_name(storage_no, "storage")), runs, &cap)
}

/// `f` of the records within `window` (s; all records when `None`).
fn within(
    run: &RunOutput,
    window: Option<[f64; 2]>,
    f: impl Fn(&Record) -> f64,
) -> Vec<(f64, f64)> {
    let [lo, hi] = window.unwrap_or([f64::NEG_INFINITY, f64::INFINITY]);
    hours(run, f)
        .into_iter()
        .filter(|(h, _)| (lo..=hi).contains(&(h * 3600.0)))
        .collect()
}

/// Figures 13, 16, 18, 19: every controller's P_sl against the instruction (upper) and the
/// building temperature in its comfort band (lower).
fn power_and_temperature(
    path: &Path,
    runs: &[(Kind, RunOutput)],
    scenario: &Scenario,
    cap: &str,
) -> PlotResult {
    let root = BitMapBackend::new(path, (WIDTH, 1000)).into_drawing_area();
    root.fill(&WHITE)?;
    let areas = root.split_evenly((2, 1));
    let reference = &runs[0].1;
    let mut power = vec![
        Line::new(
            "instruction (1 + xi) y_e^b",
            BLACK,
            hours(reference, |r| r.instruction_kw),
        ),
        Line::new(
            "baseline y_e^b",
            COLORS[6],
            hours(reference, |r| r.baseline_kw),
        )
        .dashed(),
    ];
    let mut temperature = Vec::new();
    for (i, (kind, run)) in runs.iter().enumerate() {
        let color = COLORS[i % (COLORS.len() - 1)];
        power.push(Line::new(
            format!("P_sl ({kind})"),
            color,
            hours(run, |r| r.p_sl),
        ));
        temperature.push(Line::new(
            format!("t_br ({kind})"),
            color,
            hours(run, |r| r.x[T_BR]),
        ));
    }
    for (side, label) in [(0, "comfort band min"), (1, "comfort band max")] {
        temperature.push(
            Line::new(
                label,
                BLACK,
                hours(reference, |r| scenario.comfort.band(r.time)[side]),
            )
            .dashed(),
        );
    }
    panel(
        &areas[0],
        &format!("Power delivered to the grid against the instruction ({cap})"),
        TIME,
        "power (kW)",
        &power,
        false,
    )?;
    panel(
        &areas[1],
        &format!("Building temperature t_br and comfort band ({cap})"),
        TIME,
        "temperature (degC)",
        &temperature,
        false,
    )?;
    root.present()?;
    Ok(())
}

/// P_sl against the instruction, one panel per controller.
fn power_by_controller(path: &Path, runs: &[(Kind, RunOutput)], cap: &str) -> PlotResult {
    let root = BitMapBackend::new(path, (WIDTH, 360 * runs.len() as u32)).into_drawing_area();
    root.fill(&WHITE)?;
    for ((kind, run), area) in runs.iter().zip(root.split_evenly((runs.len(), 1))) {
        let lines = [
            Line::new(
                "instruction (1 + xi) y_e^b",
                BLACK,
                hours(run, |r| r.instruction_kw),
            ),
            Line::new("baseline y_e^b", COLORS[6], hours(run, |r| r.baseline_kw)).dashed(),
            Line::new(format!("P_sl ({kind})"), COLORS[0], hours(run, |r| r.p_sl)),
        ];
        panel(
            &area,
            &format!("{kind}: power delivered to the grid vs instruction ({cap})"),
            TIME,
            "power (kW)",
            &lines,
            false,
        )?;
    }
    root.present()?;
    Ok(())
}

/// Figures 14 and 17: electric (left) and cooling (right) power of each unit, one row per
/// controller (top-down), over the day or over `window` (s; the zoomed-in panels).
fn units(
    path: &Path,
    runs: &[(Kind, RunOutput)],
    cap: &str,
    window: Option<[f64; 2]>,
) -> PlotResult {
    let root = BitMapBackend::new(path, (2 * WIDTH, 420 * runs.len() as u32)).into_drawing_area();
    root.fill(&WHITE)?;
    let areas = root.split_evenly((runs.len(), 2));
    let span = match window {
        Some([a, b]) => format!("{:.0}-{:.0} s, ", a, b),
        None => String::new(),
    };
    for (row, (kind, run)) in runs.iter().enumerate() {
        let pick = |names: &[(&str, &str)]| -> Vec<Line> {
            names
                .iter()
                .enumerate()
                .filter_map(|(i, (name, label))| {
                    quantity(run, name).map(|j| {
                        Line::new(
                            *label,
                            COLORS[i % COLORS.len()],
                            within(run, window, |r| r.q[j]),
                        )
                    })
                })
                .collect()
        };
        let mut power = pick(&[
            ("P_pv", "P_pv PV"),
            ("P_fc", "P_fc fuel cell"),
            ("P_mt", "P_mt microturbine"),
            ("P_ba", "P_ba battery (+ discharging)"),
            ("P_cp", "P_cp EC compressor"),
            ("P_pmp", "P_pmp pumps"),
        ]);
        power.push(Line::new("P_sl to the grid", BLACK, within(run, window, |r| r.p_sl)).dashed());
        panel(
            &areas[2 * row],
            &format!("{kind}: electric power of each unit ({span}{cap})"),
            TIME,
            "power (kW)",
            &power,
            false,
        )?;
        let cooling = pick(&[
            ("Q_ab", "Q_ab absorption chiller"),
            ("Q_ec", "Q_ec electric chiller"),
            ("Q_st", "Q_st cold storage (+ discharging)"),
            ("Q_sl", "Q_sl supplied to the building"),
        ]);
        panel(
            &areas[2 * row + 1],
            &format!("{kind}: cooling power of each unit ({span}{cap})"),
            TIME,
            "cooling power (kW)",
            &cooling,
            false,
        )?;
    }
    root.present()?;
    Ok(())
}

/// Figure 15: the storage states against the day-ahead references.
fn storage(path: &Path, runs: &[(Kind, RunOutput)], cap: &str) -> PlotResult {
    let root = BitMapBackend::new(path, (WIDTH, 900)).into_drawing_area();
    root.fill(&WHITE)?;
    let areas = root.split_evenly((2, 1));
    let reference = &runs[0].1;
    for (area, (state, idx, unit, title)) in areas.iter().zip([
        (
            "C_soc",
            C_SOC,
            0,
            "Battery state of charge C_soc vs reference",
        ),
        (
            "C_sot",
            C_SOT,
            1,
            "Cold storage state C_sot (cold-tank fraction) vs reference",
        ),
    ]) {
        let mut lines: Vec<Line> = runs
            .iter()
            .enumerate()
            .map(|(i, (kind, run))| {
                Line::new(
                    format!("{state} ({kind})"),
                    COLORS[i % COLORS.len()],
                    hours(run, |r| r.x[idx]),
                )
            })
            .collect();
        lines.push(
            Line::new(
                format!("{state} reference (day-ahead plan)"),
                BLACK,
                hours(reference, |r| r.storage_ref[unit]),
            )
            .dashed(),
        );
        panel(
            area,
            &format!("{title} ({cap})"),
            TIME,
            &format!("{state} (fraction, 1)"),
            &lines,
            false,
        )?;
    }
    root.present()?;
    Ok(())
}
