//! `ies federate --sites N`: N IES sites (each a plant and its DEMPC, real-time curves from N
//! seeds) under one grid operator, whose regulation instruction an aggregator federate splits
//! among them ([`federation::grid`]).
//!
//! Results: `<out>/site<i>/P1.csv` (the per-step CSV of `ies run`) and `kpis.json` per site,
//! written by each site's plant federate; `<out>/fleet.json` and `<out>/fleet.md` (every site
//! and the fleet: the sums of E_p, E_t, E_e, E_glb and the grid's tracking error), written by
//! the aggregator.

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

use federation::clock::Clock;
use federation::grid::aggregator::{run_aggregator, Fleet, FleetFigures};
use federation::grid::messages::ReportMsg;
use federation::helics::{FederateConfig, Helics};
use federation::plant::RemoteController;
use federation::site::Site;
use fmi_import::Fmu;
use scenario::Curve;
use schedule::Schedule;
use serde::Serialize;

use super::{ready, FederateCliError};
use crate::closed_loop::{run_with, RunEnd, RunInputs, RunSettings};
use crate::kpi::FinalKpis;
use crate::outdir::{create_dir, write_atomic, write_atomic_with, write_json};
use crate::report::write_csv;
use crate::run::STEP_S;

/// The fleet's output folder (default `results/fleet_case<N>_<sites>`).
pub fn fleet_out(out: Option<&Path>, case: u32, sites: usize) -> PathBuf {
    out.map_or_else(
        || PathBuf::from(format!("results/fleet_case{case}_{sites}")),
        Path::to_path_buf,
    )
}

/// The folder of site i.
pub fn site_dir(out: &Path, site: usize) -> PathBuf {
    out.join(format!("site{site}"))
}

#[derive(Serialize)]
struct SiteKpis {
    site: usize,
    seed: u64,
    capacity: f64,
    kpis: FinalKpis,
    wall_time_s: f64,
}

/// A site's plant federate: joins, receives its split, runs ies.fmu with the DEMPC in the
/// other processes, writes its folder and reports to the aggregator.
pub fn site_plant(
    helics: &Helics,
    site: &Site,
    plan: Option<&Schedule>,
    connect: &FederateConfig,
    clock: Clock,
    fmu: &Path,
    out: &Path,
) -> Result<(), FederateCliError> {
    let fail = |m: String| FederateCliError::Usage(m);
    let setup = site.setup(plan)?;
    let capacity = site.capacity()?;
    let fmu = Fmu::open(fmu).map_err(|e| fail(format!("{}: {e}", fmu.display())))?;
    let dir = site_dir(out, site.index);
    create_dir(&dir)?;
    ready();
    let mut remote = RemoteController::connect_site(helics, site, clock, connect)?;
    let start = std::time::Instant::now();
    let result = (|| {
        let xi = remote.split(capacity).map_err(fail)?;
        let mut realization = (*setup.realization).clone();
        realization.xi = Curve::per_minute(xi)
            .ok_or_else(|| fail("the aggregator's split is not one value per minute".into()))?;
        let settings = RunSettings {
            t0: clock.t0,
            duration: clock.samples as f64 * clock.step,
            step: STEP_S,
        };
        let inputs = RunInputs::new(&fmu, &setup.scenario, &realization, &setup.schedule);
        let (run, end) = run_with(inputs, &mut remote, &settings, None, |_, _, _| {
            ControlFlow::Continue(())
        })
        .map_err(|e| fail(format!("site {}: {e}", site.index)))?;
        if let RunEnd::Failed { time, error } = end {
            return Err(fail(format!(
                "site {} failed at t = {time} s: {}",
                site.index,
                crate::run::error_chain(&error)
            )));
        }
        Ok(run)
    })();
    let run = match result {
        Ok(run) => run,
        Err(e) => {
            remote.fail(&e.to_string());
            return Err(e);
        }
    };
    write_atomic_with(&dir.join("P1.csv"), |w| {
        write_csv(&run, w).map_err(std::io::Error::other)
    })?;
    let k = &run.kpis;
    write_json(
        &dir.join("kpis.json"),
        &SiteKpis {
            site: site.index,
            seed: site.seed,
            capacity,
            kpis: *k,
            wall_time_s: start.elapsed().as_secs_f64(),
        },
    )?;
    let after_first = &run.records[1..];
    remote
        .report(&ReportMsg {
            site: site.index as u32,
            kpis: [k.e_p, k.e_t, k.e_e, k.e_glb],
            delivered: after_first.iter().map(|r| r.p_sl).collect(),
            instructed: after_first.iter().map(|r| r.instruction_kw).collect(),
        })
        .map_err(fail)?;
    Ok(())
}

#[derive(Serialize)]
struct FleetSite {
    site: usize,
    seed: Option<u64>,
    capacity: f64,
    #[serde(rename = "E_p")]
    e_p: f64,
    #[serde(rename = "E_t")]
    e_t: f64,
    #[serde(rename = "E_e")]
    e_e: f64,
    #[serde(rename = "E_glb")]
    e_glb: f64,
}

#[derive(Serialize)]
struct FleetFile {
    rule: &'static str,
    grid_seed: u64,
    samples: usize,
    sites: Vec<FleetSite>,
    fleet: FleetSite,
    grid_tracking_error_kw: f64,
    grid_tracking_error_relative: Option<f64>,
    mean_instruction_kw: f64,
}

const RULE: &str = "xi_i = c_i r: the fleet's request r * sum_j c_j y_j^b kW split in proportion \
                    to each site's offered capacity c_i y_i^b";

fn row(s: &FleetSite, label: &str) -> String {
    format!(
        "| {label} | {} | {:.2} | {:.0} | {:.1} | {:.2} | {:.2} |\n",
        s.seed.map_or_else(|| "-".to_string(), |v| v.to_string()),
        s.capacity,
        s.e_p,
        s.e_t,
        s.e_e,
        s.e_glb
    )
}

/// Writes `fleet.json` and `fleet.md` of `figures` into `out`; returns the markdown.
pub fn write_fleet(
    out: &Path,
    grid_seed: u64,
    f: &FleetFigures,
) -> Result<String, FederateCliError> {
    let site = |s: &federation::grid::aggregator::SiteFigures| FleetSite {
        site: s.site,
        seed: Some(s.seed),
        capacity: s.capacity,
        e_p: s.kpis[0],
        e_t: s.kpis[1],
        e_e: s.kpis[2],
        e_glb: s.kpis[3],
    };
    let file = FleetFile {
        rule: RULE,
        grid_seed,
        samples: f.samples,
        sites: f.sites.iter().map(site).collect(),
        fleet: FleetSite {
            site: f.sites.len(),
            seed: None,
            capacity: f.sites.iter().map(|s| s.capacity).sum::<f64>() / f.sites.len().max(1) as f64,
            e_p: f.sum[0],
            e_t: f.sum[1],
            e_e: f.sum[2],
            e_glb: f.sum[3],
        },
        grid_tracking_error_kw: f.grid_tracking_kw,
        grid_tracking_error_relative: f.grid_tracking_relative,
        mean_instruction_kw: f.mean_instruction_kw,
    };
    create_dir(out)?;
    write_json(&out.join("fleet.json"), &file)?;
    let mut md = format!(
        "# {} sites under one grid instruction (grid seed {grid_seed}, {} samples)\n\n\
         Split: {RULE}.\n\n\
         | site | seed | c | E_p kW | E_t K | E_e CAD | E_glb |\n|---|---|---|---|---|---|---|\n",
        f.sites.len(),
        f.samples
    );
    for s in &file.sites {
        md.push_str(&row(s, &s.site.to_string()));
    }
    md.push_str(&row(&file.fleet, "fleet"));
    let relative = f.grid_tracking_relative.map_or_else(
        || "no relative figure: the fleet's instruction is 0 kW throughout".to_string(),
        |r| format!("{:.2} % of the fleet's instruction", 100.0 * r),
    );
    md.push_str(&format!(
        "\nGrid tracking error sum_k |sum_i y1_i - sum_i (1 + xi_i) y_i^b| = {:.0} kW \
         ({relative}; mean instruction {:.0} kW)\n",
        f.grid_tracking_kw, f.mean_instruction_kw
    ));
    write_atomic(&out.join("fleet.md"), md.as_bytes())?;
    Ok(md)
}

/// The aggregator federate; writes the fleet's files into `out`.
pub fn aggregator(
    helics: &Helics,
    sites: Vec<Site>,
    grid_seed: u64,
    clock: Clock,
    connect: FederateConfig,
    out: &Path,
) -> Result<(), FederateCliError> {
    let fleet = Fleet {
        sites,
        grid_seed,
        clock,
        connect,
    };
    let figures = run_aggregator(helics, &fleet, ready)?;
    let md = write_fleet(out, grid_seed, &figures)?;
    print!("{md}");
    Ok(())
}
