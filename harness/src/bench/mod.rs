//! `ies bench`: our MPC engine against the paper's solver stack (CasADi + IPOPT) on the same
//! NLPs, and the figures of a whole run (issue 10).
//!
//! For each instance kind the command builds one solve call of that EMPC, exports it
//! ([`controllers::export`]), solves it repeatedly with our SQP from the instance's initial
//! guess (median and 95th percentile wall time) and hands the exported file to
//! `tests/bench/casadi_ipopt.py`, which rebuilds the NLP in CasADi on `ies.fmu` and solves it
//! with IPOPT from the same guess. The optimal costs must agree to [`COST_TOL`] (relative) for
//! the comparison to count. Then: FMU `doStep` throughput through `fmi-import`, the wall time of
//! a 24 h P1 run and of Case 1 (P1 to P4) through [`crate::closed_loop::run`], and peak memory.
//!
//! Instance kinds:
//!
//! - `fast1`..`fast3`: the three fast agents of the DEMPC (Table 3 partitions from the
//!   decomposition, 5 s, N = 10/12/10, the objective of eq. 12), each at the plant's nominal
//!   operating point with the scenario's forecasts, prices and instruction of the chosen time;
//! - `upper`: the supervisory real-time MPC of P2 to P4 (section 5.1: the whole plant, 23 states,
//!   7 inputs and the set-point `y_sp,t`, 60 s, N = 12, eq. 5 with the day-ahead storage
//!   references): the call at the chosen time of a P2 closed loop of Case 1 run through
//!   `ies.fmu` from [`RUN_LEAD_S`] before (`Supervisory::next_upper_call`), started from the
//!   controller's warm start (its shifted plan), as the closed loop starts it;
//! - `slow`: the DEMPC's slow EMPC (eqs. 10, 11: the five slow states by RK4 over 60 s, the
//!   other 18 at steady state, eq. 11c; 7 inputs and `y_sp,t`; N = 12): likewise the call of a
//!   P1 closed loop (`Dempc::next_slow_call`) from its warm start;
//! - `upper_cold` (named only): the first call of a fresh P2 at the chosen time of Case 1
//!   (`Supervisory::next_upper_call`), from the engine's cold guess: the day-ahead plan's modes,
//!   inputs and references, the measured state being the equilibrium of the plan's inputs under
//!   the forecast with the storage at its references (as the closed loops start);
//! - `slow_cold` (named only): likewise the first call of a fresh P1's slow EMPC
//!   (`Dempc::next_slow_call`) at the same state.
//!
//! Every problem and solve call is the controller's own (built by its builder or handed out by
//! the controller); our solves of every kind are converged SQP solves with the controller's own
//! SQP settings otherwise (step tolerance, Hessian and QP tolerance), with up to
//! [`instances::LAYER_MAX_ITER`] iterations; whatever their status, the row compares when the
//! costs agree to [`COST_TOL`]. From the cold guess the whole-plant problems need hundreds of
//! line-search-limited iterations of either solver; a closed loop starts there only at its
//! first call.
//!
//! Files: [`instances`] builds the instances from the controllers, [`ours`] times our SQP on
//! them, [`ipopt`] runs the CasADi + IPOPT script, [`whole_run`] measures the FMU and the
//! closed loops, [`report`] holds the figures and prints them.

pub mod args;
pub mod error;
pub mod instances;
pub mod ipopt;
pub mod ours;
pub mod report;
pub mod whole_run;

use plant_model::Plant;
use scenario::Scenario;

use crate::locate::locate_fmu;
pub use args::{
    check_time, default_time, Args, CASE1_CAPACITY, COST_TOL, DEFAULT_KINDS, KINDS, RUN_LEAD_S,
    TIME_RANGE,
};
pub use error::BenchError;
use instances::{collect_instances, write_json};
pub use ipopt::IpoptHessian;
use ipopt::{default_python, run_ipopt};
pub use ours::OursFigures;
use report::{print_table, rows};
pub use report::{InstanceRow, Report};
pub use whole_run::peak_rss_mb;
use whole_run::whole_run_figures;

/// Runs the benchmark and prints its report.
pub fn run(args: &Args) -> Result<(), BenchError> {
    if let Some(kind) = args.kinds.iter().find(|k| !KINDS.contains(&k.as_str())) {
        return Err(BenchError::UnknownKind(kind.clone()));
    }
    if args.horizon == Some(0) || args.repeats == Some(0) {
        return Err(BenchError::Settings(
            "--horizon and --repeats must be at least 1".into(),
        ));
    }
    check_time(args.time).map_err(BenchError::Settings)?;
    let plant = Plant::default();
    let scenario = Scenario::default_day()?;
    let realization = scenario.realize(CASE1_CAPACITY)?;
    let t = args.time.unwrap_or_else(|| default_time(&scenario));
    // As `ies run` finds it: --fmu, $IES_FMU, else <target>/fmu/ies.fmu, built if missing.
    let fmu = locate_fmu(args.fmu.as_deref()).map_err(|e| BenchError::NoFmu(e.to_string()))?;
    let instances = collect_instances(args, &plant, &scenario, &realization, t, &fmu)?;

    let tmp;
    let dir = match &args.export {
        Some(d) => d.clone(),
        None => {
            tmp = std::env::temp_dir().join(format!("ies-bench-{}", std::process::id()));
            tmp.clone()
        }
    };
    std::fs::create_dir_all(&dir).map_err(|source| BenchError::Io {
        path: dir.clone(),
        source,
    })?;
    let mut files = Vec::new();
    for inst in &instances {
        let doc = inst.export(t)?;
        let path = dir.join(format!("{}.json", inst.kind));
        write_json(&path, &doc)?;
        files.push(path);
    }
    if args.export.is_some() {
        for f in &files {
            println!("{}", f.display());
        }
        return Ok(());
    }

    let repeats = args.repeats.unwrap_or(if args.quick { 5 } else { 30 });
    let mut notes = Vec::new();
    let python = args.python.clone().unwrap_or_else(default_python);
    let mut ipopt = Vec::new();
    for (inst, file) in instances.iter().zip(&files) {
        let (ipopt_repeats, hessian) = inst.ipopt_setup(repeats);
        match run_ipopt(
            &python,
            &fmu,
            std::slice::from_ref(file),
            ipopt_repeats,
            hessian,
        ) {
            Ok(v) => ipopt.extend(v),
            Err(reason) => notes.push(format!("IPOPT figures of {} missing: {reason}", inst.kind)),
        }
    }
    let rows = rows(&instances, &ipopt, repeats, &mut notes)?;
    if args.export.is_none() {
        // Best effort: the files are scratch.
        let _ = std::fs::remove_dir_all(&dir);
    }
    let whole = whole_run_figures(
        &fmu,
        &plant,
        &scenario,
        &realization,
        args.quick,
        &mut notes,
    );
    let report = Report {
        instances: rows,
        p1_day_wall_s: whole.p1_day_wall_s,
        case1_wall_s: whole.case1_wall_s,
        fmu_steps_per_s: whole.fmu_steps_per_s,
        peak_rss_mb: peak_rss_mb(),
        notes,
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print_table(&report);
    }
    Ok(())
}

#[cfg(test)]
mod tests;
