//! The pages of `ies run`'s folders: one per capacity (the controllers side by side) and, for
//! the Case 3 sweep, one for the case folder (the indices against the capacity).

use std::path::Path;

use scenario::Scenario;
use serde_json::Value;

use super::html::{cell, Figure, Page, Series, Table};
use crate::closed_loop::{Record, RunOutput};
use crate::error::StudyError;
use crate::results::{Kind, Summary};

fn output_error(dir: &Path, source: std::io::Error) -> StudyError {
    StudyError::Output {
        path: dir.join("index.html"),
        source,
    }
}

/// The settings the folder's `settings.json` holds (written before the page), without the
/// day-ahead plan's hourly arrays.
fn settings_of(dir: &Path) -> Value {
    let mut v: Value = std::fs::read_to_string(dir.join("settings.json"))
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or(Value::Null);
    if let Some(m) = v.as_object_mut() {
        if m.remove("day_ahead_plan").is_some() {
            m.insert(
                "day_ahead_plan".into(),
                Value::from("in settings.json beside this page"),
            );
        }
    }
    v
}

/// The closed loops' wall times from the folder's `timings.json` (kept apart from the summary).
fn wall_time_of(dir: &Path, controller: &str) -> Option<f64> {
    let text = std::fs::read_to_string(dir.join("timings.json")).ok()?;
    let v: Value = serde_json::from_str(&text).ok()?;
    v[controller]["wall_time_s"].as_f64()
}

fn kpi_table(dir: &Path, summary: &Summary) -> Table {
    Table {
        title: "Performance indices (paper eq. 14)".into(),
        header: [
            "controller",
            "E_p (kW)",
            "E_t (K)",
            "E_e (CAD)",
            "E_glb",
            "% of P4",
            "steps",
            "fallbacks",
            "wall time (s)",
        ]
        .map(String::from)
        .to_vec(),
        rows: summary
            .problems
            .iter()
            .map(|(name, p)| {
                vec![
                    name.clone(),
                    cell(p.kpis.e_p, 1),
                    cell(p.kpis.e_t, 2),
                    cell(p.kpis.e_e, 2),
                    cell(p.kpis.e_glb, 2),
                    p.percent_of_p4.map_or("-".into(), |x| cell(x, 1)),
                    p.steps.to_string(),
                    p.fallbacks.to_string(),
                    wall_time_of(dir, name).map_or("-".into(), |t| cell(t, 1)),
                ]
            })
            .collect(),
    }
}

fn over_time(
    runs: &[(Kind, RunOutput)],
    title: &str,
    y_title: &str,
    value: impl Fn(&Record) -> f64,
) -> Figure {
    Figure {
        title: title.into(),
        x_title: "time (h)".into(),
        y_title: y_title.into(),
        series: runs
            .iter()
            .map(|(kind, run)| {
                let t: Vec<f64> = run.records.iter().map(|r| r.time).collect();
                let y: Vec<f64> = run.records.iter().map(&value).collect();
                Series::over_time(kind.name(), &t, &y)
            })
            .collect(),
    }
}

/// The reference line of `runs`' first run (the instruction, the plan's references, the band).
fn reference(runs: &[(Kind, RunOutput)], name: &str, value: impl Fn(&Record) -> f64) -> Series {
    let records = runs.first().map_or(&[][..], |(_, r)| &r.records[..]);
    let t: Vec<f64> = records.iter().map(|r| r.time).collect();
    let y: Vec<f64> = records.iter().map(value).collect();
    Series::over_time(name, &t, &y).dashed()
}

/// The page of one capacity's folder.
pub fn capacity_page(
    dir: &Path,
    summary: &Summary,
    runs: &[(Kind, RunOutput)],
    scenario: &Scenario,
) -> Page {
    let state = |name: &str| plant_model::variables::state_index(name).unwrap_or(0);
    let (t_br, soc, sot) = (state("t_br"), state("C_soc"), state("C_sot"));
    let mut power = over_time(runs, "Power delivered to the grid", "P_sl (kW)", |r| r.p_sl);
    power
        .series
        .push(reference(runs, "instruction (1 + xi) y_e^b", |r| {
            r.instruction_kw
        }));
    let mut temperature = over_time(runs, "Building temperature", "t_br (degC)", |r| r.x[t_br]);
    temperature
        .series
        .push(reference(runs, "comfort band, lower", |r| {
            scenario.comfort.band(r.time)[0]
        }));
    temperature
        .series
        .push(reference(runs, "comfort band, upper", |r| {
            scenario.comfort.band(r.time)[1]
        }));
    let mut battery = over_time(runs, "Battery state of charge", "C_soc", |r| r.x[soc]);
    battery
        .series
        .push(reference(runs, "day-ahead reference", |r| r.storage_ref[0]));
    let mut cold = over_time(runs, "Cold storage state", "C_sot", |r| r.x[sot]);
    cold.series
        .push(reference(runs, "day-ahead reference", |r| r.storage_ref[1]));
    let p_bar = plant_model::variables::input_index("P_bar").unwrap_or(6);
    let battery_power = over_time(runs, "Battery power reference", "P_bar (kW)", |r| {
        r.u[p_bar]
    });
    let mut tables = vec![kpi_table(dir, summary)];
    if !summary.errors.is_empty() {
        tables.push(Table {
            title: "Failed runs".into(),
            header: vec!["controller".into(), "error".into()],
            rows: summary
                .errors
                .iter()
                .map(|(k, e)| vec![k.clone(), e.clone()])
                .collect(),
        });
    }
    Page {
        title: format!(
            "Case {}, capacity {:.0} %, seed {}",
            summary.case,
            summary.capacity * 100.0,
            summary.seed
        ),
        intro: format!(
            "{} h from {:02.0}:00 at {} s steps through the FMU (GUID {}); the figures show \
             every sample up to {} points per line. tables.md, summary.json, the CSVs and the \
             PNG figures are beside this page.",
            summary.hours,
            summary.start_h,
            summary.step_s,
            summary.fmu_guid,
            super::html::MAX_POINTS
        ),
        tables,
        figures: vec![power, temperature, battery, cold, battery_power],
        settings: settings_of(dir),
    }
}

/// Writes the page of one capacity's folder (after its other files).
pub fn write_capacity(
    dir: &Path,
    summary: &Summary,
    runs: &[(Kind, RunOutput)],
    scenario: &Scenario,
) -> Result<(), StudyError> {
    let page = capacity_page(dir, summary, runs, scenario);
    super::html::write(dir, &page)
        .map(|_| ())
        .map_err(|e| output_error(dir, e))
}

/// Writes the page of a sweep's case folder: E_glb and the other indices against capacity.
pub fn write_sweep(dir: &Path, summaries: &[&Summary]) -> Result<(), StudyError> {
    let mut controllers: Vec<&String> = summaries.iter().flat_map(|s| s.problems.keys()).collect();
    controllers.sort();
    controllers.dedup();
    let figure = |title: &str, y_title: &str, value: fn(&crate::kpi::FinalKpis) -> f64| Figure {
        title: title.into(),
        x_title: "available regulation capacity c (%)".into(),
        y_title: y_title.into(),
        series: controllers
            .iter()
            .map(|name| {
                let points: Vec<(f64, f64)> = summaries
                    .iter()
                    .filter_map(|s| {
                        s.problems
                            .get(*name)
                            .map(|p| (s.capacity * 100.0, value(&p.kpis)))
                    })
                    .collect();
                Series {
                    name: (*name).clone(),
                    x: points.iter().map(|p| p.0).collect(),
                    y: points.iter().map(|p| p.1).collect(),
                    dashed: false,
                }
            })
            .collect(),
    };
    let table = Table {
        title: "E_glb by capacity".into(),
        header: std::iter::once("capacity (%)".to_string())
            .chain(controllers.iter().map(|c| (*c).clone()))
            .collect(),
        rows: summaries
            .iter()
            .map(|s| {
                std::iter::once(cell(s.capacity * 100.0, 0))
                    .chain(controllers.iter().map(|c| {
                        s.problems
                            .get(*c)
                            .map_or("-".into(), |p| cell(p.kpis.e_glb, 2))
                    }))
                    .collect()
            })
            .collect(),
    };
    let page = Page {
        title: format!(
            "Case {} sweep, seed {}",
            summaries.first().map_or(0, |s| s.case),
            summaries.first().map_or(0, |s| s.seed)
        ),
        intro: "One folder per capacity beside this page, each with its own index.html.".into(),
        tables: vec![table],
        figures: vec![
            figure("E_glb against capacity", "E_glb", |k| k.e_glb),
            figure("E_p against capacity", "E_p (kW)", |k| k.e_p),
            figure("E_t against capacity", "E_t (K)", |k| k.e_t),
            figure("E_e against capacity", "E_e (CAD)", |k| k.e_e),
        ],
        settings: serde_json::json!({
            "capacities": summaries.iter().map(|s| s.capacity).collect::<Vec<_>>(),
        }),
    };
    super::html::write(dir, &page)
        .map(|_| ())
        .map_err(|e| output_error(dir, e))
}
