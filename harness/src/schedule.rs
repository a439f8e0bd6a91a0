//! `ies schedule --case N`: the day-ahead plan of paper section 4 on its own.
//!
//! Plans the day of the default scenario for the case's regulation capacity (the MILP of
//! the `schedule` crate, solved by HiGHS) and prints the 24 hourly values of the baseline
//! `y_e^b`, the unit modes `z`, the storage references `C_soc`, `C_sot`, with the hourly inputs
//! the plan was made on (day-ahead forecasts, day-ahead regulation factor, prices, comfort
//! band), the realized hourly means of the seed's realization beside them, and the MILP's
//! objective, gap and solve time. `--json` prints one JSON object, `--plot FILE` draws the plan
//! (PNG).

use std::io::Write;
use std::path::{Path, PathBuf};

use ::schedule::{plan_day, Schedule, ScheduleError, ScheduleSettings};
use plotters::prelude::*;
use scenario::{Case, Scenario, HOURS};
use serde::Serialize;

/// Arguments of `ies schedule`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The paper's case: 1 (25 % capacity), 2 (no grid response) or 3 (with --capacity).
    #[arg(long, allow_negative_numbers = true)]
    case: u32,
    /// Regulation capacity c (fraction); required for case 3, whose sweep runs 0 .. 0.30.
    #[arg(long, allow_negative_numbers = true)]
    capacity: Option<f64>,
    /// Seed of the realization whose hourly means are shown beside the forecasts (the plan
    /// itself sees only the day-ahead forecasts); default: the scenario's seed.
    #[arg(
        long,
        allow_negative_numbers = true,
        value_parser = harness::count_arg::at_least::<u64>(0),
    )]
    seed: Option<u64>,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
    /// Draw the plan here (PNG).
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
}

/// Errors of `ies schedule`, each naming the step that failed.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The case or capacity is not one the paper runs.
    #[error("choosing the case's capacity: {0}")]
    Case(String),
    /// The scenario could not be loaded or realized.
    #[error("{step}")]
    Scenario {
        /// What was being done.
        step: &'static str,
        /// The cause.
        #[source]
        source: scenario::ScenarioError,
    },
    /// The MILP failed.
    #[error("planning the day (capacity {capacity})")]
    Plan {
        /// The capacity.
        capacity: f64,
        /// The cause.
        #[source]
        source: ScheduleError,
    },
    /// Drawing the plot failed.
    #[error("drawing the plot {path}: {message}")]
    Plot {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// Writing to stdout failed.
    #[error("writing the plan to stdout")]
    Stdout(#[source] std::io::Error),
}

/// The hourly inputs of the plan.
#[derive(Debug, Serialize)]
struct HourlyInputs {
    /// Day-ahead forecasts: ambient temperature (degC), irradiance (W/m2), electric load (kW),
    /// other cooling load (kW).
    t_a: Vec<f64>,
    s_ra: Vec<f64>,
    p_d: Vec<f64>,
    q_o: Vec<f64>,
    /// Day-ahead regulation factor.
    xi_day_ahead: Vec<f64>,
    /// Electricity selling price and capacity price at the hour's start.
    p_se: Vec<f64>,
    p_cm: Vec<f64>,
    /// Comfort band [low, high] of t_br, degC.
    comfort_band: Vec<[f64; 2]>,
}

/// Hourly means of a realization.
#[derive(Debug, Serialize)]
struct Realized {
    seed: u64,
    t_a: Vec<f64>,
    s_ra: Vec<f64>,
    p_d: Vec<f64>,
    q_o: Vec<f64>,
    xi: Vec<f64>,
}

/// The JSON report.
#[derive(Debug, Serialize)]
struct Report<'a> {
    case: u32,
    capacity: f64,
    scenario: &'a str,
    /// The four integer inputs, in the order of each `z` entry.
    z_names: [&'static str; 4],
    /// MILP objective (CAD), relative gap reached, HiGHS's solve time (ms).
    objective: f64,
    mip_gap: f64,
    solve_ms: f64,
    inputs: HourlyInputs,
    realized: Realized,
    #[serde(flatten)]
    plan: &'a Schedule,
}

fn hourly(f: impl Fn(usize) -> f64) -> Vec<f64> {
    (0..HOURS).map(f).collect()
}

/// Hourly means of a per-minute curve sampled at the minutes of each hour.
fn hourly_mean(f: impl Fn(f64) -> f64) -> Vec<f64> {
    hourly(|h| (0..60).map(|m| f((h * 3600 + m * 60) as f64)).sum::<f64>() / 60.0)
}

fn capacity_of(case: Case, explicit: Option<f64>) -> Result<f64, Error> {
    let allowed = case.capacities();
    match explicit {
        Some(c) if allowed.iter().any(|a| (a - c).abs() < 1e-9) => Ok(c),
        Some(c) => Err(Error::Case(format!(
            "case {} runs capacities {allowed:?}, not {c}",
            case.number()
        ))),
        None if allowed.len() == 1 => Ok(allowed[0]),
        None => Err(Error::Case(format!(
            "case {} sweeps capacities {allowed:?}: choose one with --capacity",
            case.number()
        ))),
    }
}

/// Runs `ies schedule`.
pub fn run(args: &Args) -> Result<(), Error> {
    let case = Case::from_number(args.case).map_err(|source| Error::Scenario {
        step: "choosing the case",
        source,
    })?;
    let capacity = capacity_of(case, args.capacity)?;
    let scenario = Scenario::default_day().map_err(|source| Error::Scenario {
        step: "loading the default scenario",
        source,
    })?;
    let seed = args.seed.unwrap_or(scenario.generator.seed);
    let realization =
        scenario::realize(&scenario, capacity, seed).map_err(|source| Error::Scenario {
            step: "realizing the scenario",
            source,
        })?;
    let plant = plant_model::Plant::default();
    let plan = plan_day(&plant, &scenario, &ScheduleSettings::for_capacity(capacity))
        .map_err(|source| Error::Plan { capacity, source })?;
    let da = &scenario.day_ahead;
    let xi = da.xi_hourly(capacity);
    let inputs = HourlyInputs {
        t_a: hourly(|h| da.hour(h)[0]),
        s_ra: hourly(|h| da.hour(h)[1]),
        p_d: hourly(|h| da.hour(h)[2]),
        q_o: hourly(|h| da.hour(h)[3]),
        xi_day_ahead: xi.to_vec(),
        p_se: hourly(|h| scenario.prices.p_se(h as f64 * 3600.0)),
        p_cm: hourly(|h| scenario.prices.p_cm(h as f64 * 3600.0)),
        comfort_band: (0..HOURS)
            .map(|h| scenario.comfort.band_of_hour(h))
            .collect(),
    };
    let realized = Realized {
        seed,
        t_a: hourly_mean(|t| realization.disturbance(t)[0]),
        s_ra: hourly_mean(|t| realization.disturbance(t)[1]),
        p_d: hourly_mean(|t| realization.disturbance(t)[2]),
        q_o: hourly_mean(|t| realization.disturbance(t)[3]),
        xi: hourly_mean(|t| realization.xi(t)),
    };
    if let Some(path) = &args.plot {
        draw(path, &plan).map_err(|message| Error::Plot {
            path: path.clone(),
            message,
        })?;
    }
    let report = Report {
        case: case.number(),
        capacity,
        scenario: &scenario.name,
        z_names: ["z_fc", "z_ma", "z_ec", "z_st"],
        objective: plan.stats.objective,
        mip_gap: plan.stats.mip_gap,
        solve_ms: plan.stats.solve_ms,
        inputs,
        realized,
        plan: &plan,
    };
    let mut out = std::io::stdout().lock();
    if args.json {
        serde_json::to_writer_pretty(&mut out, &report).map_err(|e| Error::Stdout(e.into()))?;
        writeln!(out).map_err(Error::Stdout)
    } else {
        print_table(&mut out, &report).map_err(Error::Stdout)
    }
}

fn print_table(out: &mut impl Write, r: &Report<'_>) -> std::io::Result<()> {
    let p = r.plan;
    writeln!(
        out,
        "day-ahead plan, case {} (capacity {:.2}), scenario {}: objective {:.3} CAD, gap {:.2e}, HiGHS {:.1} ms ({}), {} columns ({} integer), {} rows",
        r.case, r.capacity, r.scenario, r.objective, r.mip_gap, r.solve_ms, p.stats.status,
        p.stats.columns, p.stats.binaries, p.stats.rows
    )?;
    writeln!(
        out,
        "{:>4} {:>10} {:>9}  {:>7} {:>7} {:>7} {:>8} {:>8} {:>7} {:>7}",
        "hour", "y_b kW", "z", "C_soc", "C_sot", "t_a", "P_d kW", "Q_o kW", "xi_da", "p_se"
    )?;
    for h in 0..HOURS {
        let z: String = p.z[h].iter().map(|v| v.to_string()).collect();
        writeln!(
            out,
            "{h:>4} {:>10.2} {z:>9}  {:>7.3} {:>7.3} {:>7.1} {:>8.1} {:>8.1} {:>7.3} {:>7.4}",
            p.baseline_kw[h],
            p.soc_ref[h],
            p.sot_ref[h],
            r.inputs.t_a[h],
            r.inputs.p_d[h],
            r.inputs.q_o[h],
            r.inputs.xi_day_ahead[h],
            r.inputs.p_se[h]
        )?;
    }
    writeln!(
        out,
        "z = [z_fc, z_ma, z_ec, z_st]; C_soc, C_sot at the end of each hour (from {:.3}, {:.3})",
        p.soc_initial, p.sot_initial
    )
}

/// A panel of [`draw`] over the day's 24 hours, its mesh drawn, `y` its range of values.
fn hourly_panel<'a, DB: DrawingBackend + 'a>(
    area: &'a DrawingArea<DB, plotters::coord::Shift>,
    caption: &str,
    y: std::ops::Range<f64>,
) -> Result<
    ChartContext<
        'a,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    String,
> {
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(50)
        .build_cartesian_2d(0f64..24f64, y)
        .map_err(|x| x.to_string())?;
    chart
        .configure_mesh()
        .x_desc("hour")
        .draw()
        .map_err(|x| x.to_string())?;
    Ok(chart)
}

/// The plan in two panels: baseline power; storage references and unit modes.
fn draw(path: &Path, plan: &Schedule) -> Result<(), String> {
    let e = |e: &dyn std::fmt::Display| e.to_string();
    let root = BitMapBackend::new(path, (1000, 700)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let (top, bottom) = root.split_vertically(330);
    let (lo, hi) = plan
        .baseline_kw
        .iter()
        .fold((0f64, 1f64), |(a, b), &v| (a.min(v), b.max(v)));
    let mut chart = hourly_panel(&top, "Day-ahead baseline y_e^b (kW)", lo..hi * 1.05)?;
    let steps = |v: &[f64]| -> Vec<(f64, f64)> {
        v.iter()
            .enumerate()
            .flat_map(|(h, &y)| [(h as f64, y), (h as f64 + 1.0, y)])
            .collect()
    };
    chart
        .draw_series(LineSeries::new(steps(&plan.baseline_kw), &BLUE))
        .map_err(|x| e(&x))?;
    let mut chart = hourly_panel(&bottom, "Storage references and unit modes", 0.0..1.05)?;
    let ends = |initial: f64, v: &[f64]| -> Vec<(f64, f64)> {
        std::iter::once((0.0, initial))
            .chain(v.iter().enumerate().map(|(h, &y)| (h as f64 + 1.0, y)))
            .collect()
    };
    for (values, initial, colour, label) in [
        (&plan.soc_ref, plan.soc_initial, RED, "C_soc ref"),
        (&plan.sot_ref, plan.sot_initial, GREEN, "C_sot ref"),
    ] {
        chart
            .draw_series(LineSeries::new(ends(initial, values), colour))
            .map_err(|x| e(&x))?
            .label(label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour));
    }
    let palette = [BLACK, MAGENTA, CYAN, BLUE];
    for (k, name) in ["z_fc", "z_ma", "z_ec", "z_st"].iter().enumerate() {
        // Each mode drawn as a band at its own height so the four do not overlap.
        let level: Vec<f64> = plan
            .z
            .iter()
            .map(|z| 0.05 + 0.05 * k as f64 + 0.2 * f64::from(z[k]))
            .collect();
        let colour = palette[k];
        chart
            .draw_series(LineSeries::new(steps(&level), colour))
            .map_err(|x| e(&x))?
            .label(*name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|x| e(&x))?;
    root.present().map_err(|x| e(&x))
}
