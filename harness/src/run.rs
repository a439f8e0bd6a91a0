//! `ies run`: the paper's simulation study (section 5) end to end through the FMU.
//!
//! A study is a set of runs, one per (seed, capacity, controller) ([`crate::layout`]): for each
//! seed (`--seeds N`, drawn from `--seed`) and each capacity of the case it builds the
//! scenario's realization, the day-ahead plan (once per capacity, shared by every controller
//! and seed) and the plant's decomposition (once), then runs every chosen controller through
//! its own instance of `ies.fmu` with [`crate::closed_loop::run_with`], the runs in parallel
//! (rayon). Each run writes its CSV and `<controller>.run.json` as soon as it ends; the study's
//! summaries, tables and figures are then built from those files ([`crate::aggregate`]), as
//! `ies merge` builds them from shards (`--shard K/N`, [`crate::shard`]).
//!
//! Results are never lost ([`crate::outdir`]); SIGINT and SIGTERM stop every run at its next
//! step and the study writes what was computed ([`crate::interrupt`]); a run that fails keeps
//! its records up to the failure and names the time and what failed.
//!
//! Controllers: `P1` .. `P4` ([`controllers::problems`]) and `schedule` (the day-ahead plan
//! played open loop, [`SchedulePlayback`]).

use std::error::Error;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use controllers::closed_loop::{ControlError, Controller, SchedulePlayback};
use controllers::problems::{self, QpPath, Setup};
use fmi_import::Fmu;
use plant_model::Plant;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use scenario::{Case, Preview, Scenario};
use schedule::{plan_day, Schedule, ScheduleSettings};

use crate::aggregate::{aggregate, Aggregate};
use crate::closed_loop::injected::{FailingController, FailureWindow};
use crate::closed_loop::{self, RunEnd, RunInputs, RunOutput, RunSettings};
use crate::interrupt::Interrupt;
use crate::layout::{
    csv_path, read_run_file, read_study, run_file_path, RunFile, RunId, Shard, StudyDef,
};
use crate::outdir::{self, write_atomic_with, write_json};
use crate::progress::{clock, Progress, ProgressMode};
use crate::report;
use crate::window::WindowArgs;

pub use crate::error::{error_chain, StudyError};
pub use crate::locate::{locate_fmu, workspace_root};
pub use crate::results::{Kind, Summary, STEP_S};

/// Arguments of `ies run`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// The paper's case: 1 (25 % capacity), 2 (no grid response), 3 (sweep 0..30 %).
    #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
    pub case: u32,
    /// Comma-separated controllers: P1, P1-paper (the DEMPC as section 4.2 writes it), P2, P3,
    /// P4 and/or schedule (the plan open loop).
    #[arg(long, default_value = "P1,P2,P3,P4")]
    pub problems: String,
    /// Seed of the real-time curves (default: the scenario's own seed); with --seeds N the
    /// first of the N seeds, the others drawn from it.
    #[arg(long, allow_negative_numbers = true, value_parser = crate::count_arg::at_least::<u64>(0))]
    pub seed: Option<u64>,
    /// Independent realizations per case (seeds drawn from --seed, each recorded).
    #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
    pub seeds: i64,
    /// Output folder (default: a new results/case<N>/<UTC timestamp>-<seed>, linked as
    /// results/case<N>/latest). An existing non-empty folder is refused unless --force.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace an earlier study in --out.
    #[arg(long)]
    pub force: bool,
    /// The simulated window.
    #[command(flatten)]
    pub window: WindowArgs,
    /// The plant FMU (default: $IES_FMU, else <target>/fmu/ies.fmu, built if missing).
    #[arg(long)]
    pub fmu: Option<PathBuf>,
    /// Runs in parallel, at least 1 (default: one per core).
    #[arg(long, allow_negative_numbers = true)]
    pub jobs: Option<i64>,
    /// Wall-time limit of one step (the controller's call and fmi2DoStep), s: a step that
    /// takes longer ends its run as failed, with the time it stalled at.
    #[arg(long, default_value_t = 600.0, allow_negative_numbers = true)]
    pub step_timeout: f64,
    /// Run only the K-th of N slices of the study's (seed, capacity, controller) runs, into
    /// --out (required); rerun, it skips the runs already complete. `ies merge` joins the
    /// shards' folders.
    #[arg(long)]
    pub shard: Option<Shard>,
    /// Test fixture, never on by default: every controller call at a simulation time in
    /// [FROM, TO) s (since 00:00) fails as a failing solver's would; the run holds the last
    /// applied input instead and counts each (`controller_fallbacks` in run.json and
    /// summary.json).
    #[arg(long, value_name = "FROM..TO")]
    pub inject_controller_failure: Option<FailureWindow>,
    /// What the controllers predict w and xi from: `forecast` (the day-ahead forecast
    /// corrected by the current measurement) or `perfect` (the realized w, the measured xi
    /// held).
    #[arg(long, default_value = "forecast")]
    pub preview: Preview,
    /// The scenario: a name of `scenarios/` (hot-summer-day, the default;
    /// hot-summer-day-merchant, the same day without the contract) or a TOML file.
    #[arg(long, default_value = scenario::DEFAULT_SCENARIO)]
    pub scenario: String,
    /// The QP path of every MPC of the controllers (P1's slow EMPC and fast agents, P2 to P4's
    /// upper layer and lower trackers): `sparse` (clarabel) or `condensed` (the dense dual
    /// active-set solver, clarabel when it fails: counted as `qp_fallbacks` in run.json and
    /// summary.json). Default: each controller's own, condensed for every one (recorded as
    /// `default`).
    #[arg(long)]
    pub qp_path: Option<QpPath>,
}

/// A whole study, as the library runs it.
#[derive(Debug, Clone)]
pub struct Study {
    /// The paper's case.
    pub case: Case,
    /// Controllers, run at every capacity and seed.
    pub kinds: Vec<Kind>,
    /// Seeds of the real-time curves, one realization each.
    pub seeds: Vec<u64>,
    /// Start of the runs, s since 00:00.
    pub start_s: f64,
    /// Simulated duration from the start, s.
    pub duration_s: f64,
    /// The FMU.
    pub fmu: PathBuf,
    /// The study folder: empty, or a shard's own earlier folder.
    pub out: PathBuf,
    /// Where progress goes.
    pub progress: ProgressMode,
    /// Worker threads (None: rayon's default, one per core).
    pub jobs: Option<usize>,
    /// The slice of the runs to run (None: all, then aggregated).
    pub shard: Option<Shard>,
    /// The stop request every run checks at each step.
    pub interrupt: Interrupt,
    /// Wall-time limit of one step, s.
    pub step_timeout_s: f64,
    /// What the controllers predict w and xi from.
    pub preview: Preview,
    /// The scenario: a name of `scenarios/` or a TOML file ([`Scenario::named_or_load`]).
    pub scenario: String,
    /// The QP path of every MPC of the controllers built in this process; `None`: each
    /// controller's own ([`problems::build`]).
    pub qp_path: Option<QpPath>,
}

impl Study {
    /// A study of `case` with `kinds` over `seeds` into `out`, from 00:00 for `duration_s`,
    /// quiet, every core, the whole study, no signal handling, controllers predicting from the
    /// forecast.
    pub fn new(
        case: Case,
        kinds: Vec<Kind>,
        seeds: Vec<u64>,
        duration_s: f64,
        fmu: PathBuf,
        out: PathBuf,
    ) -> Self {
        Self {
            case,
            kinds,
            seeds,
            start_s: 0.0,
            duration_s,
            fmu,
            out,
            progress: ProgressMode::Hidden,
            jobs: None,
            shard: None,
            interrupt: Interrupt::new(),
            step_timeout_s: 600.0,
            preview: Preview::Forecast,
            scenario: scenario::DEFAULT_SCENARIO.to_string(),
            qp_path: None,
        }
    }
}

/// The outcome of a study that completed.
pub struct StudyOutput {
    /// The study folder.
    pub out: PathBuf,
    /// The aggregate (None for a shard: `ies merge` aggregates).
    pub aggregate: Option<Aggregate>,
}

/// `n` seeds: `first`, then draws of ChaCha8 seeded with `first` (distinct).
pub fn draw_seeds(first: u64, n: usize) -> Vec<u64> {
    let mut rng = ChaCha8Rng::seed_from_u64(first);
    let mut seeds = vec![first];
    while seeds.len() < n {
        let s = rng.next_u64();
        if !seeds.contains(&s) {
            seeds.push(s);
        }
    }
    seeds
}

/// Checks the command line's numbers (before anything is computed).
fn check_args(args: &Args) -> Result<(f64, f64), StudyError> {
    let usage = |m: String| Err(StudyError::Usage(m));
    let (start_s, duration_s) = args.window.seconds().map_err(StudyError::Usage)?;
    if !(1..=10_000).contains(&args.seeds) {
        return usage(format!("--seeds {} must be in [1, 10000]", args.seeds));
    }
    if let Some(j) = args.jobs.filter(|&j| j < 1) {
        return usage(format!("--jobs {j} must be at least 1"));
    }
    if args.step_timeout.is_nan() || args.step_timeout <= 0.0 {
        return usage(format!(
            "--step-timeout {} must be positive (s)",
            args.step_timeout
        ));
    }
    if args.shard.is_some() && args.out.is_none() {
        return usage("--shard needs --out (the shard's own folder, reused when rerun)".into());
    }
    Ok((start_s, duration_s))
}

/// `ies run` from the command line.
pub fn main(args: &Args) -> Result<(), StudyError> {
    let (start_s, duration_s) = check_args(args)?;
    let case = Case::from_number(args.case)?;
    let kinds = parse_kinds(&args.problems)?;
    let scenario = Scenario::named_or_load(&args.scenario)?;
    let first_seed = args.seed.unwrap_or(scenario.generator.seed);
    let fmu = locate_fmu(args.fmu.as_deref())?;
    // The results folder, before anything is computed.
    let out = match &args.out {
        None => outdir::new_timestamped(
            &PathBuf::from(format!("results/case{}", case.number())),
            first_seed,
        )?,
        Some(out) if args.shard.is_some() && read_study(out)?.is_some() => out.clone(),
        Some(out) => {
            outdir::claim(out, args.force)?;
            out.clone()
        }
    };
    let study = Study {
        case,
        kinds,
        seeds: draw_seeds(first_seed, args.seeds as usize),
        start_s,
        duration_s,
        fmu,
        out,
        progress: ProgressMode::Auto,
        jobs: args.jobs.map(|j| j as usize),
        shard: args.shard,
        interrupt: Interrupt::on_signals().map_err(StudyError::Signals)?,
        step_timeout_s: args.step_timeout,
        preview: args.preview,
        scenario: args.scenario.clone(),
        qp_path: args.qp_path,
    };
    let result = match args.inject_controller_failure {
        None => execute(&study)?,
        Some(window) => {
            eprintln!(
                "warning: --inject-controller-failure: every controller call in [{}, {}) s fails \
                 (a test fixture)",
                window.from_s, window.to_s
            );
            let qp_path = study.qp_path;
            execute_with(&study, &move |kind: Kind, setup: &Setup| {
                let inner = build_controller(kind, setup, qp_path)?;
                Ok(Box::new(FailingController::new(inner, window)) as Box<dyn Controller>)
            })?
        }
    };
    eprintln!("results in {}", result.out.display());
    if result.aggregate.is_some() {
        println!("{}", result.out.join("tables.md").display());
    }
    Ok(())
}

/// Parses `P1,P2,schedule`: known names, no repeats, at least one.
pub fn parse_kinds(list: &str) -> Result<Vec<Kind>, StudyError> {
    let mut kinds = Vec::new();
    for s in list.split(',').filter(|s| !s.trim().is_empty()) {
        let k: Kind = s.parse()?;
        if !kinds.contains(&k) {
            kinds.push(k);
        }
    }
    if kinds.is_empty() {
        return Err(StudyError::Usage("--problems names no controller".into()));
    }
    Ok(kinds)
}

/// The definition of `study` run on the FMU of `guid`.
fn definition(study: &Study, guid: &str) -> StudyDef {
    StudyDef {
        case: study.case.number(),
        capacities: study.case.capacities(),
        seeds: study.seeds.clone(),
        controllers: study.kinds.iter().map(|k| k.name().to_string()).collect(),
        start_h: study.start_s / 3600.0,
        hours: study.duration_s / 3600.0,
        step_s: STEP_S,
        preview: study.preview.name().to_string(),
        scenario: study.scenario.clone(),
        qp_path: study
            .qp_path
            .map_or(DEFAULT_QP_PATHS, QpPath::name)
            .to_string(),
        fmu_guid: guid.to_string(),
        shard: study.shard,
    }
}

/// Builds the controller of a kind on a capacity's set-up ([`build_controller`] for `ies run`;
/// `ies federate` hands the plant a proxy of the agents in other processes).
pub type ControllerFactory =
    dyn Fn(Kind, &Setup) -> Result<Box<dyn Controller>, ControlError> + Sync;

/// How a study whose controllers keep their own QP paths records it (`study.json`,
/// `summary.json`).
pub const DEFAULT_QP_PATHS: &str = "default";

/// The controller of `kind` built in this process, its MPCs on `qp_path` (`None`: the
/// controller's own).
pub fn build_controller(
    kind: Kind,
    setup: &Setup,
    qp_path: Option<QpPath>,
) -> Result<Box<dyn Controller>, ControlError> {
    Ok(match kind {
        Kind::Schedule => Box::new(SchedulePlayback::new((*setup.schedule).clone())),
        Kind::Problem(p) => problems::build_on(p, setup, qp_path)?,
    })
}

/// Runs `study` and writes its results.
pub fn execute(study: &Study) -> Result<StudyOutput, StudyError> {
    let qp_path = study.qp_path;
    execute_with(study, &move |kind, setup| {
        build_controller(kind, setup, qp_path)
    })
}

/// [`execute`] with the controllers built by `factory`.
pub fn execute_with(study: &Study, factory: &ControllerFactory) -> Result<StudyOutput, StudyError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(study.jobs.unwrap_or(0))
        .build()
        .map_err(StudyError::ThreadPool)?;
    pool.install(|| execute_in_pool(study, factory))
}

/// A run is complete when its run file says so.
fn is_complete(def: &StudyDef, out: &Path, id: &RunId) -> Result<bool, StudyError> {
    let dir = def.realization_dir(out, id.seed, id.capacity);
    Ok(
        read_run_file(&run_file_path(&dir, id.kind))?.is_some_and(|f| f.complete)
            && csv_path(&dir, id.kind).exists(),
    )
}

fn execute_in_pool(study: &Study, factory: &ControllerFactory) -> Result<StudyOutput, StudyError> {
    let plant = Plant::default();
    let scenario = Arc::new(Scenario::named_or_load(&study.scenario)?);
    let fmu = Fmu::open(&study.fmu).map_err(|source| StudyError::Open {
        path: study.fmu.clone(),
        source,
    })?;
    let md = fmu.model_description().clone();
    drop(fmu);
    let def = definition(study, &md.guid);
    match read_study(&study.out)? {
        // The same shard again: what a killed earlier writer left is completed or removed.
        Some(existing) if existing == def => {
            outdir::recover_tree(&study.out)?;
        }
        Some(_) => {
            return Err(StudyError::Usage(format!(
                "{} holds another study (its study.json differs): choose another --out",
                study.out.display()
            )))
        }
        None => {
            outdir::create_dir(&study.out)?;
            write_json(&study.out.join("study.json"), &def)?;
        }
    }
    let mut todo = Vec::new();
    for id in def.runs()? {
        if !is_complete(&def, &study.out, &id)? {
            todo.push(id);
        }
    }
    let decomposition = Arc::new(problems::paper_decomposition(&plant)?);
    // The day-ahead plans, one per capacity that has runs to do, in parallel.
    let mut capacities: Vec<f64> = todo.iter().map(|r| r.capacity).collect();
    capacities.sort_by(f64::total_cmp);
    capacities.dedup();
    let plans: Vec<(f64, Arc<Schedule>)> = capacities
        .par_iter()
        .map(|&capacity| {
            plan_day(&plant, &scenario, &ScheduleSettings::for_capacity(capacity))
                .map(|s| (capacity, Arc::new(s)))
                .map_err(|source| StudyError::Plan { capacity, source })
        })
        .collect::<Result<_, _>>()?;
    let plan_of = |c: f64| {
        plans
            .iter()
            .find(|(pc, _)| *pc == c)
            .map(|(_, s)| Arc::clone(s))
            .expect("a plan per capacity with runs")
    };
    // Each realization's folder and settings.json, before its runs.
    let mut setups: Vec<(u64, f64, Setup)> = Vec::new();
    for id in &todo {
        if setups
            .iter()
            .any(|(s, c, _)| *s == id.seed && *c == id.capacity)
        {
            continue;
        }
        let realization = Arc::new(scenario::realize(&scenario, id.capacity, id.seed)?);
        let setup = Setup {
            plant: plant.clone(),
            scenario: Arc::clone(&scenario),
            predictor: Arc::new(scenario::Predictor::new(
                study.preview,
                &scenario,
                Arc::clone(&realization),
            )),
            realization,
            schedule: plan_of(id.capacity),
            decomposition: Arc::clone(&decomposition),
        };
        let dir = def.realization_dir(&study.out, id.seed, id.capacity);
        outdir::create_dir(&dir)?;
        crate::settings_file::write(
            &study.fmu,
            study.start_s,
            study.duration_s,
            &def,
            &dir,
            &md,
            id,
            &setup,
        )?;
        setups.push((id.seed, id.capacity, setup));
    }

    let progress = Progress::new(study.progress);
    let settings = RunSettings {
        t0: study.start_s,
        duration: study.duration_s,
        step: STEP_S,
    };
    let outcomes: Vec<Result<RunFile, StudyError>> = todo
        .par_iter()
        .map(|id| {
            let setup = setups
                .iter()
                .find(|(s, c, _)| *s == id.seed && *c == id.capacity)
                .map(|(_, _, setup)| setup)
                .expect("a setup per realization with runs");
            let dir = def.realization_dir(&study.out, id.seed, id.capacity);
            run_and_write(study, setup, id, &settings, &progress, &dir, factory)
        })
        .collect();
    for o in outcomes {
        o?;
    }

    let aggregate = if study.shard.is_some() {
        None
    } else {
        Some(aggregate(&study.out, &def, &scenario)?)
    };
    if let Some(signal) = study.interrupt.requested() {
        return Err(StudyError::Interrupted {
            signal,
            out: study.out.clone(),
        });
    }
    let mut incomplete = Vec::new();
    for id in def.runs()? {
        let dir = def.realization_dir(&study.out, id.seed, id.capacity);
        match read_run_file(&run_file_path(&dir, id.kind))? {
            Some(f) if f.complete => {}
            f => incomplete.push(format!(
                "  {}: {}",
                id.label(),
                f.map_or_else(|| "did not run".to_string(), |f| f.end)
            )),
        }
    }
    if !incomplete.is_empty() {
        return Err(StudyError::Runs {
            out: study.out.clone(),
            runs: incomplete,
        });
    }
    Ok(StudyOutput {
        out: study.out.clone(),
        aggregate,
    })
}

/// One run through its own FMU instance; its CSV and run file are written before it returns.
fn run_and_write(
    study: &Study,
    setup: &Setup,
    id: &RunId,
    settings: &RunSettings,
    progress: &Progress,
    dir: &Path,
    factory: &ControllerFactory,
) -> Result<RunFile, StudyError> {
    if let Some(signal) = study.interrupt.requested() {
        // Still pending when the stop was asked: marked without being set up (opening its FMU
        // and building its controller only to stop before the first step took minutes over
        // many pending runs).
        let end = format!("interrupted by {signal} before its first step");
        let file = run_file(study, id, end, None, 0.0);
        write_json(&run_file_path(dir, id.kind), &file)?;
        return Ok(file);
    }
    let mut bar = progress.run(id.label());
    let start = Instant::now();
    let outcome = run_one(study, setup, id.kind, settings, &mut bar, factory);
    let wall_time_s = start.elapsed().as_secs_f64();
    let (run, end): (Option<RunOutput>, String) = match outcome {
        Err(e) => (
            None,
            format!("failed before the first step: {}", error_chain(e.as_ref())),
        ),
        Ok((run, RunEnd::Complete, _)) => (Some(run), "complete".into()),
        Ok((run, RunEnd::Stopped { time }, Some(stall))) => (
            Some(run),
            format!("failed at {} (t = {time} s): {stall}", clock(time)),
        ),
        Ok((run, RunEnd::Stopped { time }, None)) => {
            let signal = study.interrupt.requested().unwrap_or("a stop request");
            let steps = run.records.len().saturating_sub(1);
            (
                Some(run),
                format!(
                    "interrupted by {signal} at {} (t = {time} s, after {steps} steps)",
                    clock(time)
                ),
            )
        }
        Ok((run, RunEnd::Failed { time, error }, _)) => (
            Some(run),
            format!(
                "failed at {} (t = {time} s): {}",
                clock(time),
                error_chain(&error)
            ),
        ),
    };
    let complete = end == "complete";
    bar.finish(
        &match &run {
            Some(r) if complete => format!(
                "done, E_p {:.0} kW, E_t {:.1} K, E_e {:.2} CAD, E_glb {:.1}",
                r.kpis.e_p, r.kpis.e_t, r.kpis.e_e, r.kpis.e_glb
            ),
            _ => end.clone(),
        },
        complete,
    );
    if let Some(r) = &run {
        write_atomic_with(&csv_path(dir, id.kind), |w| {
            report::write_csv(r, w).map_err(std::io::Error::other)
        })?;
    }
    let file = run_file(study, id, end, run.as_ref(), wall_time_s);
    write_json(&run_file_path(dir, id.kind), &file)?;
    Ok(file)
}

/// The run file of run `id` that ended with `end` (`complete` when it is `"complete"`), after
/// `run` if it started.
fn run_file(
    study: &Study,
    id: &RunId,
    end: String,
    run: Option<&RunOutput>,
    wall_time_s: f64,
) -> RunFile {
    RunFile {
        controller: id.kind.name().to_string(),
        seed: id.seed,
        capacity: id.capacity,
        preview: study.preview.name().to_string(),
        complete: end == "complete",
        end,
        kpis: run.map(|r| r.kpis),
        wall_time_s,
        controller_fallbacks: run.map_or(0, |r| r.fallbacks.count),
        qp_fallbacks: run.map_or(0, crate::results::qp_fallbacks),
        first_controller_failure: run
            .and_then(|r| r.fallbacks.first.as_ref())
            .map(|(t, e)| format!("at {t} s: {e}")),
    }
}

/// One controller through its own FMU instance, stopped at the next step when asked or when a
/// step took longer than the study's limit (then with the stall's description).
fn run_one(
    study: &Study,
    setup: &Setup,
    kind: Kind,
    settings: &RunSettings,
    bar: &mut crate::progress::RunProgress,
    factory: &ControllerFactory,
) -> Result<(RunOutput, RunEnd, Option<String>), Box<dyn Error + Send + Sync>> {
    let fmu = Fmu::open(&study.fmu)?;
    let mut controller = factory(kind, setup)?;
    let mut last = Instant::now();
    let mut stall = None;
    let inputs = RunInputs::new(&fmu, &setup.scenario, &setup.realization, &setup.schedule);
    let (out, end) = closed_loop::run_with(
        inputs,
        controller.as_mut(),
        settings,
        // A step that does not return at all is cut at the limit too (the check below sees
        // only steps that returned).
        Some(std::time::Duration::from_secs_f64(study.step_timeout_s)),
        |k, steps, kpis| {
            // Since the previous call: the controller's call at t_k and the step from t_k
            // (none after the last point).
            let took = last.elapsed().as_secs_f64();
            last = Instant::now();
            let t = settings.t0 + k as f64 * settings.step;
            bar.update(k, steps, t, kpis);
            if k < steps && took > study.step_timeout_s {
                let from = t;
                stall = Some(format!(
                    "the step from t = {from} s ({}) took {took:.1} s (the controller's call and \
                     fmi2DoStep), over the {} s limit (--step-timeout)",
                    clock(from),
                    study.step_timeout_s
                ));
                return ControlFlow::Break(());
            }
            if study.interrupt.requested().is_some() {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        },
    )?;
    Ok((out, end, stall))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_start_at_the_given_one_and_are_distinct() {
        let s = draw_seeds(20210715, 5);
        assert_eq!(s[0], 20210715);
        assert_eq!(s, draw_seeds(20210715, 5), "reproducible");
        let mut d = s.clone();
        d.sort();
        d.dedup();
        assert_eq!(d.len(), 5);
        assert_eq!(draw_seeds(3, 1), vec![3]);
    }

    #[test]
    fn error_chains_name_each_cause_once() {
        #[derive(Debug, thiserror::Error)]
        #[error("outer: {0}")]
        struct Outer(#[source] std::io::Error);
        let e = Outer(std::io::Error::other("disk full"));
        assert_eq!(error_chain(&e), "outer: disk full");
    }
}
