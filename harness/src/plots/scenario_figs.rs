//! The scenario's figures (the paper's Figures 10 to 12) over the simulated window: the
//! day-ahead forecast against the realized disturbances, the wholesale price, and the
//! day-ahead against the real-time regulation factor.

use std::path::Path;

use plotters::prelude::*;
use scenario::{Interp, Scenario};

use super::chart::{hours, panel, Line, PlotResult, COLORS, WIDTH};
use crate::closed_loop::RunOutput;

const TIME: &str = "time (h)";

/// Figures 10 to 12 into `dir`, over the window `run` covers (the realized curves are the
/// ones every controller of the capacity ran on).
pub fn figures(dir: &Path, run: &RunOutput, scenario: &Scenario, capacity: f64) -> PlotResult {
    disturbances(&dir.join("fig10_disturbances.png"), run, scenario)?;
    price(&dir.join("fig11_price.png"), run, scenario)?;
    regulation(
        &dir.join("fig12_regulation_factor.png"),
        run,
        scenario,
        capacity,
    )
}

/// Figure 10: t_a, S_ra, P_d, Q_o, day-ahead (linear between the hourly midpoints, as the
/// generator reads it) against realized.
fn disturbances(path: &Path, run: &RunOutput, scenario: &Scenario) -> PlotResult {
    let root = BitMapBackend::new(path, (WIDTH, 1000)).into_drawing_area();
    root.fill(&WHITE)?;
    let names = [
        ("t_a", "ambient temperature t_a", "degC"),
        ("S_ra", "solar irradiance S_ra", "W/m2"),
        ("P_d", "microgrid electric load P_d", "kW"),
        ("Q_o", "other cooling load Q_o", "kW"),
    ];
    for (j, (area, (name, title, unit))) in root.split_evenly((2, 2)).iter().zip(names).enumerate()
    {
        let lines = [
            Line::new(
                format!("{name} real time"),
                COLORS[0],
                hours(run, |r| r.w[j]),
            ),
            Line::new(
                format!("{name} day-ahead"),
                BLACK,
                hours(run, |r| {
                    scenario.day_ahead.disturbance_with(r.time, Interp::Linear)[j]
                }),
            )
            .dashed(),
        ];
        panel(area, title, TIME, unit, &lines, false)?;
    }
    root.present()?;
    Ok(())
}

/// Figure 11: the wholesale price p_se (hourly, held).
fn price(path: &Path, run: &RunOutput, scenario: &Scenario) -> PlotResult {
    let root = BitMapBackend::new(path, (WIDTH, 500)).into_drawing_area();
    root.fill(&WHITE)?;
    let lines = [Line::new(
        "p_se",
        COLORS[1],
        hours(run, |r| scenario.prices.p_se(r.time)),
    )];
    panel(
        &root,
        "Wholesale electricity price p_se",
        TIME,
        "p_se (CAD/MWh)",
        &lines,
        false,
    )?;
    root.present()?;
    Ok(())
}

/// Figure 12: the day-ahead regulation factor (hourly) against the real-time one (per minute).
fn regulation(path: &Path, run: &RunOutput, scenario: &Scenario, capacity: f64) -> PlotResult {
    let root = BitMapBackend::new(path, (WIDTH, 500)).into_drawing_area();
    root.fill(&WHITE)?;
    let lines = [
        Line::new("xi real time", COLORS[0], hours(run, |r| r.xi)),
        Line::new(
            "xi day-ahead",
            BLACK,
            hours(run, |r| scenario.day_ahead.xi(capacity, r.time)),
        )
        .dashed(),
    ];
    panel(
        &root,
        &format!(
            "Regulation factor xi, day-ahead and real time (c = {:.0} %)",
            capacity * 100.0
        ),
        TIME,
        "xi (1)",
        &lines,
        false,
    )?;
    root.present()?;
    Ok(())
}
