//! The figures of whole runs: FMU `doStep` throughput through `fmi-import`, the wall time of
//! 24 h closed loops of P1 to P4 on Case 1, and peak memory.

use std::path::Path;
use std::time::Instant;

use controllers::problems::{build, Problem, Setup};
use fmi_import::{CommunicationGrid, Fmu, VarType};
use plant_model::variables::DISTURBANCES;
use plant_model::Plant;
use scenario::{Realization, Scenario};
use schedule::{plan_day, ScheduleSettings};

use super::args::CASE1_CAPACITY;
use crate::closed_loop::{run as run_closed_loop, RunError, RunInputs, RunSettings};

/// The whole-run figures of the report (`None`: missing, the reason in the notes).
#[derive(Debug, Clone, Copy, Default)]
pub struct WholeRun {
    /// `fmi2DoStep` calls per second at 5 s steps.
    pub fmu_steps_per_s: Option<f64>,
    /// Wall time of a 24 h P1 run, s.
    pub p1_day_wall_s: Option<f64>,
    /// Wall time of Case 1 with P1 to P4, s.
    pub case1_wall_s: Option<f64>,
}

/// The FMU's throughput (1 h of steps with `quick`, else 24 h) and, unless `quick`, the 24 h
/// closed loops of P1 to P4; why a figure is missing goes into `notes`.
pub fn whole_run_figures(
    fmu: &Path,
    plant: &Plant,
    scenario: &Scenario,
    realization: &Realization,
    quick: bool,
    notes: &mut Vec<String>,
) -> WholeRun {
    let steps: u64 = if quick { 720 } else { 17_280 };
    let fmu_steps_per_s = match fmu_throughput(fmu, realization, steps) {
        Ok(v) => Some(v),
        Err(reason) => {
            notes.push(format!("FMU throughput missing: {reason}"));
            None
        }
    };
    if quick {
        notes.push("closed-loop runs skipped (--quick)".into());
        return WholeRun {
            fmu_steps_per_s,
            ..WholeRun::default()
        };
    }
    let mut case1 = Some(0.0);
    let mut p1 = None;
    for (problem, wall) in closed_loop_walls(fmu, plant, scenario, &Problem::ALL) {
        match wall {
            Ok(w) => {
                if problem == Problem::P1 {
                    p1 = Some(w);
                }
                case1 = case1.map(|c| c + w);
            }
            Err(reason) => {
                notes.push(format!("{problem} missing: {reason}"));
                case1 = None;
            }
        }
    }
    WholeRun {
        fmu_steps_per_s,
        p1_day_wall_s: p1,
        case1_wall_s: case1,
    }
}

/// `fmi2DoStep` calls per second over `steps` steps of 5 s from the FMU's start values (the
/// nominal inputs), the disturbances set from `realization` at every step as in a closed loop.
fn fmu_throughput(fmu_path: &Path, realization: &Realization, steps: u64) -> Result<f64, String> {
    let fmu = Fmu::open(fmu_path).map_err(|e| e.to_string())?;
    let md = fmu.model_description();
    let mut w_vr = [0u32; plant_model::NW];
    for (vr, spec) in w_vr.iter_mut().zip(&DISTURBANCES) {
        *vr = md
            .value_reference(spec.name, VarType::Real)
            .map_err(|e| e.to_string())?;
    }
    let mut inst = fmu.instantiate("bench", false).map_err(|e| e.to_string())?;
    let t_end = steps as f64 * 5.0;
    inst.setup_experiment(None, 0.0, Some(t_end))
        .and_then(|_| inst.enter_initialization_mode())
        .and_then(|_| inst.exit_initialization_mode())
        .map_err(|e| e.to_string())?;
    let grid = CommunicationGrid::new(0.0, 5.0).map_err(|e| e.to_string())?;
    let start = Instant::now();
    for k in 0..steps {
        inst.set_real(&w_vr, &realization.disturbance(grid.time(k)))
            .and_then(|_| inst.do_grid_step(&grid, k))
            .map_err(|e| e.to_string())?;
    }
    Ok(steps as f64 / start.elapsed().as_secs_f64())
}

/// Wall time of 24 h closed-loop runs of `problems` on Case 1, each on its own (the day-ahead
/// plan and the controllers' construction not counted); an entry's `Err` is a readable reason.
fn closed_loop_walls(
    fmu_path: &Path,
    plant: &Plant,
    scenario: &Scenario,
    problems: &[Problem],
) -> Vec<(Problem, Result<f64, String>)> {
    let all_fail = |reason: String| problems.iter().map(|&p| (p, Err(reason.clone()))).collect();
    let fmu = match Fmu::open(fmu_path) {
        Ok(f) => f,
        Err(e) => return all_fail(format!("FMU: {e}")),
    };
    let realization = match scenario.realize(CASE1_CAPACITY) {
        Ok(r) => r,
        Err(e) => return all_fail(e.to_string()),
    };
    let settings = ScheduleSettings::for_capacity(realization.capacity);
    let schedule = match plan_day(plant, scenario, &settings) {
        Ok(s) => s,
        Err(e) => return all_fail(format!("day-ahead plan: {e}")),
    };
    let setup = match Setup::new(
        plant.clone(),
        scenario.clone(),
        realization.clone(),
        schedule.clone(),
    ) {
        Ok(s) => s,
        Err(e) => return all_fail(e.to_string()),
    };
    let one = |problem: Problem| -> Result<f64, String> {
        let mut controller = build(problem, &setup).map_err(|e| e.to_string())?;
        let start = Instant::now();
        run_closed_loop(
            RunInputs::new(&fmu, scenario, &realization, &schedule),
            controller.as_mut(),
            &RunSettings::default(),
            |_, _, _| {},
        )
        .map_err(|e: RunError| format!("{problem} run: {e}"))?;
        let wall = start.elapsed().as_secs_f64();
        eprintln!("{problem}: 24 h closed loop in {wall:.1} s");
        Ok(wall)
    };
    problems.iter().map(|&p| (p, one(p))).collect()
}

/// Peak resident set size of this process, MB (Linux `VmHWM`).
pub fn peak_rss_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}
