//! `ies run`: the paper's simulation study (section 5) end to end through the FMU.
//!
//! For each available regulation capacity of the chosen case the study builds the scenario's
//! realization (one seed), the day-ahead plan (once per capacity, shared by every controller)
//! and the plant's decomposition (once), then runs every chosen controller through its own
//! instance of `ies.fmu` with [`crate::closed_loop::run`], the runs in parallel (rayon), one
//! progress bar each (indicatif). Each capacity's folder receives `summary.json`,
//! `settings.json`, `tables.md`, one time-series CSV per controller and the PNG figures; Case 3
//! adds the sweep's summary, table and figure in the case folder.
//!
//! Controllers: `P1` .. `P4` ([`controllers::problems`]) and `schedule` (the day-ahead plan
//! played open loop, [`SchedulePlayback`]).

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::str::FromStr;
use std::sync::Arc;
use std::time::{Duration, Instant};

use controllers::closed_loop::{ControlError, Controller, SchedulePlayback};
use controllers::problems::{self, Problem, Setup};
use fmi_import::Fmu;
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use plant_model::Plant;
use rayon::prelude::*;
use scenario::{Case, Realization, Scenario};
use schedule::{plan_day, Schedule, ScheduleSettings};
use serde::Serialize;

use crate::closed_loop::{self, Record, RunError, RunOutput, RunSettings};
use crate::kpi::{percent_of, FinalKpis, Normalization};
use crate::{plots, report, tables};

/// Communication step of every run, s (the paper's fast sample).
pub const STEP_S: f64 = 5.0;

/// Errors of `ies run`.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// A command-line value is unusable.
    #[error("{0}")]
    Usage(String),
    /// The scenario could not be built or realized.
    #[error("scenario: {0}")]
    Scenario(#[from] scenario::ScenarioError),
    /// The day-ahead plan failed.
    #[error("day-ahead plan for capacity {capacity}: {message}")]
    Plan {
        /// Capacity c.
        capacity: f64,
        /// What failed.
        message: String,
    },
    /// The decomposition (or another controller set-up step) failed.
    #[error(transparent)]
    Control(#[from] ControlError),
    /// The FMU could not be found, built or opened.
    #[error("FMU: {0}")]
    Fmu(String),
    /// Writing a result failed.
    #[error("{path}: {message}")]
    Output {
        /// The file.
        path: PathBuf,
        /// What failed.
        message: String,
    },
    /// Some runs failed; the others' results are written.
    #[error("{} run(s) failed:\n{}", .0.len(), .0.join("\n"))]
    Runs(Vec<String>),
}

/// A controller the study can run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub enum Kind {
    /// One of the paper's problems P1 .. P4.
    Problem(Problem),
    /// The day-ahead plan applied open loop.
    Schedule,
}

impl Kind {
    /// `P1` .. `P4` or `schedule`.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Problem(p) => p.name(),
            Kind::Schedule => "schedule",
        }
    }
}

impl fmt::Display for Kind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Kind {
    type Err = StudyError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if s.trim().eq_ignore_ascii_case("schedule") {
            return Ok(Kind::Schedule);
        }
        s.parse::<Problem>().map(Kind::Problem).map_err(|_| {
            StudyError::Usage(format!(
                "unknown controller {s:?} (expected P1, P2, P3, P4 or schedule)"
            ))
        })
    }
}

/// Arguments of `ies run`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// The paper's case: 1 (25 % capacity), 2 (no grid response), 3 (sweep 0..30 %).
    #[arg(long, default_value_t = 1)]
    pub case: u32,
    /// Comma-separated controllers: P1, P2, P3, P4 and/or schedule (the plan open loop).
    #[arg(long, default_value = "P1,P2,P3,P4")]
    pub problems: String,
    /// Seed of the real-time curves (default: the scenario's own seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Output folder (default: results/case<N>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Simulated hours from the start (the paper runs 24).
    #[arg(long, default_value_t = 24.0)]
    pub hours: f64,
    /// Start of the run, hours since 00:00 (the plant starts from the FMU's initial state
    /// whatever the hour: windows of the day compare controllers from the same state).
    #[arg(long, default_value_t = 0.0)]
    pub start_hour: f64,
    /// The plant FMU (default: $IES_FMU, else <target>/fmu/ies.fmu, built if missing).
    #[arg(long)]
    pub fmu: Option<PathBuf>,
    /// Runs in parallel (default: one per core).
    #[arg(long)]
    pub jobs: Option<usize>,
}

/// A whole study, as the library runs it.
#[derive(Debug, Clone)]
pub struct Study {
    /// The paper's case.
    pub case: Case,
    /// Controllers, run at every capacity.
    pub kinds: Vec<Kind>,
    /// Seed of the real-time curves.
    pub seed: u64,
    /// Start of the runs, s since 00:00.
    pub start_s: f64,
    /// Simulated duration from the start, s.
    pub duration_s: f64,
    /// The FMU.
    pub fmu: PathBuf,
    /// Output folder of the case.
    pub out: PathBuf,
    /// Show progress bars.
    pub progress: bool,
    /// Worker threads (None: rayon's default, one per core).
    pub jobs: Option<usize>,
}

/// Solve-time statistics of one agent.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct SolveTimeStats {
    /// Solves reported.
    pub solves: u64,
    /// Mean solve time, s.
    pub mean_s: f64,
    /// Longest solve time, s.
    pub max_s: f64,
    /// The agent's budget, s: its sample time ([`budget_s`]).
    pub budget_s: f64,
    /// Solves longer than the budget.
    pub over_budget: u64,
}

/// The solve-time budget of an agent, s: its sample time. The agents that plan at the slow
/// sample (P1's slow EMPC `slow`, the supervisory upper layer `upper` of P2 to P4) have 60 s;
/// every other agent (P1's fast agents, the supervisory lower layers) acts every 5 s.
pub fn budget_s(agent: &str) -> f64 {
    if matches!(agent, "slow" | "upper") {
        60.0
    } else {
        STEP_S
    }
}

/// Iteration statistics of the cooperating agents (the paper's Table 7), over the calls that
/// iterated (`Decision.iterations > 0`).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct IterationStats {
    /// Mean iterations per iterating call.
    pub mean: f64,
    /// Fewest.
    pub min: u32,
    /// Most.
    pub max: u32,
    /// Calls that iterated.
    pub calls: u64,
}

/// Where a supervisory controller's power deviation comes from: E_p's terms split at the upper
/// layer's plan (`upper P_sl plan kW`, the plan's P_sl at each 5 s sample), by the triangle
/// inequality `|P_sl - I| <= |plan - I| + |P_sl - plan|` with `I` the instruction.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct PowerSplit {
    /// Sum of `|plan - I|`, kW: the upper layer's plan against the instruction (its 60 s
    /// sample-and-hold of a changing instruction and its trade-offs).
    pub upper_plan_kw: f64,
    /// Sum of `|P_sl - plan|`, kW: the lower layer's tracking of the plan.
    pub lower_tracking_kw: f64,
}

impl PowerSplit {
    /// The split over `records` (terms sampled as E_p's: every record after the first), or
    /// `None` when the controller reports no upper plan.
    pub fn of(records: &[Record]) -> Option<Self> {
        let mut split = Self::default();
        let mut terms = 0;
        for r in records.iter().skip(1) {
            let plan = r
                .decision
                .metrics
                .iter()
                .find(|(name, _)| name == UPPER_PLAN_METRIC)
                .map(|(_, v)| *v);
            if let Some(plan) = plan {
                split.upper_plan_kw += (plan - r.instruction_kw).abs();
                split.lower_tracking_kw += (r.p_sl - plan).abs();
                terms += 1;
            }
        }
        (terms > 0).then_some(split)
    }
}

/// The metric the supervisory controllers report their upper plan's P_sl under.
const UPPER_PLAN_METRIC: &str = "upper P_sl plan kW";

/// The results of one controller at one capacity.
#[derive(Debug, Clone, Serialize)]
pub struct ProblemSummary {
    /// The indices of eq. (14) (`E_p`, `E_t`, `E_e`, `E_glb`, `delta_c_es`).
    #[serde(flatten)]
    pub kpis: FinalKpis,
    /// E_glb as a percentage of P4's (when P4 ran).
    pub percent_of_p4: Option<f64>,
    /// Iteration statistics (P1's fast cooperating agents).
    pub iterations: IterationStats,
    /// Fallbacks to the shifted previous plan, summed over the run.
    pub fallbacks: u64,
    /// E_p split at the upper layer's plan (supervisory controllers only).
    pub power_split: Option<PowerSplit>,
    /// Solve times per agent.
    pub solve_times: BTreeMap<String, SolveTimeStats>,
    /// Control steps.
    pub steps: u64,
    /// Wall time of the closed loop, s.
    pub wall_time_s: f64,
}

impl ProblemSummary {
    /// Summarizes `out`.
    pub fn of(out: &RunOutput, wall: Duration) -> Self {
        let calls = &out.records[..out.records.len().saturating_sub(1)];
        let iterating: Vec<u32> = calls
            .iter()
            .map(|r| r.decision.iterations)
            .filter(|&i| i > 0)
            .collect();
        let iterations = if iterating.is_empty() {
            IterationStats::default()
        } else {
            IterationStats {
                mean: iterating.iter().map(|&i| f64::from(i)).sum::<f64>() / iterating.len() as f64,
                min: iterating.iter().copied().min().unwrap_or(0),
                max: iterating.iter().copied().max().unwrap_or(0),
                calls: iterating.len() as u64,
            }
        };
        let mut solve_times: BTreeMap<String, SolveTimeStats> = BTreeMap::new();
        for (agent, s) in calls.iter().flat_map(|r| &r.decision.solve_times) {
            let e = solve_times
                .entry(agent.clone())
                .or_insert_with(|| SolveTimeStats {
                    budget_s: budget_s(agent),
                    ..SolveTimeStats::default()
                });
            e.solves += 1;
            e.mean_s += s;
            e.max_s = e.max_s.max(*s);
            e.over_budget += u64::from(*s > e.budget_s);
        }
        for e in solve_times.values_mut() {
            e.mean_s /= e.solves as f64;
        }
        Self {
            kpis: out.kpis,
            percent_of_p4: None,
            iterations,
            fallbacks: calls.iter().map(|r| u64::from(r.decision.fallbacks)).sum(),
            power_split: PowerSplit::of(&out.records),
            solve_times,
            steps: calls.len() as u64,
            wall_time_s: wall.as_secs_f64(),
        }
    }
}

/// `summary.json` of one capacity.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// The paper's case number.
    pub case: u32,
    /// Available regulation capacity c (fraction).
    pub capacity: f64,
    /// Seed of the real-time curves.
    pub seed: u64,
    /// GUID of the FMU that ran.
    pub fmu_guid: String,
    /// Start, hours since 00:00.
    pub start_h: f64,
    /// Simulated hours.
    pub hours: f64,
    /// Communication step, s.
    pub step_s: f64,
    /// Results per controller (`P1` .. `P4`, `schedule`).
    pub problems: BTreeMap<String, ProblemSummary>,
    /// Controllers that failed, with the error.
    pub errors: BTreeMap<String, String>,
}

/// The outcome of one capacity's runs.
pub struct CapacityResult {
    /// Capacity c.
    pub capacity: f64,
    /// The folder its files went to.
    pub dir: PathBuf,
    /// The summary written.
    pub summary: Summary,
    /// The runs, in study order (failed runs left out).
    pub runs: Vec<(Kind, RunOutput)>,
}

/// The outcome of a study.
pub struct StudyOutput {
    /// One entry per capacity of the case.
    pub capacities: Vec<CapacityResult>,
}

/// A run's output and wall time, or its error.
type JobResult = Result<(RunOutput, Duration), String>;

/// Everything one capacity's runs share.
struct CapacitySetup {
    capacity: f64,
    setup: Setup,
}

/// Finds the plant FMU: `explicit`, else `$IES_FMU`, else `<target>/fmu/ies.fmu`; if that is
/// missing, builds it with `cargo xtask fmu` in this workspace (same target dir).
pub fn locate_fmu(explicit: Option<&Path>) -> Result<PathBuf, StudyError> {
    if let Some(p) = explicit {
        return existing(p.to_path_buf());
    }
    if let Some(p) = std::env::var_os("IES_FMU") {
        return existing(PathBuf::from(p));
    }
    let target = target_dir();
    let path = target.join("fmu").join("ies.fmu");
    if path.is_file() {
        return Ok(path);
    }
    let root = workspace_root();
    eprintln!(
        "{} is missing: building it with `cargo xtask fmu` in {}",
        path.display(),
        root.display()
    );
    let status = Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()))
        .args(["xtask", "fmu"])
        .current_dir(&root)
        .env("CARGO_TARGET_DIR", &target)
        .stdout(std::process::Stdio::null())
        .status()
        .map_err(|e| StudyError::Fmu(format!("cannot start cargo xtask fmu: {e}")))?;
    if !status.success() {
        return Err(StudyError::Fmu(format!(
            "cargo xtask fmu failed ({status})"
        )));
    }
    existing(path)
}

fn existing(p: PathBuf) -> Result<PathBuf, StudyError> {
    if p.is_file() {
        Ok(p)
    } else {
        Err(StudyError::Fmu(format!("{} does not exist", p.display())))
    }
}

/// The source tree this binary was built from.
pub(crate) fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf)
}

/// `$CARGO_TARGET_DIR`, else the target dir this binary sits in (`<target>/<profile>/ies`),
/// else the workspace's `target`.
fn target_dir() -> PathBuf {
    if let Some(t) = std::env::var_os("CARGO_TARGET_DIR") {
        return PathBuf::from(t);
    }
    std::env::current_exe()
        .ok()
        .and_then(|exe| {
            let profile_dir = exe.parent()?;
            let target = profile_dir.parent()?;
            target
                .join("fmu")
                .exists()
                .then(|| target.to_path_buf())
                .or_else(|| {
                    // <target>/debug/deps/<test binary>
                    let t = target.parent()?;
                    t.join("fmu").exists().then(|| t.to_path_buf())
                })
        })
        .unwrap_or_else(|| workspace_root().join("target"))
}

/// `ies run` from the command line.
pub fn main(args: &Args) -> Result<(), StudyError> {
    let case = Case::from_number(args.case)?;
    let kinds = parse_kinds(&args.problems)?;
    if !(args.hours > 0.0 && args.hours <= 24.0) {
        return Err(StudyError::Usage(format!(
            "--hours {} must be in (0, 24]",
            args.hours
        )));
    }
    if !(args.start_hour >= 0.0 && args.start_hour + args.hours <= 24.0) {
        return Err(StudyError::Usage(format!(
            "--start-hour {} with --hours {} must stay within the day",
            args.start_hour, args.hours
        )));
    }
    let scenario = Scenario::default_day()?;
    let study = Study {
        case,
        kinds,
        seed: args.seed.unwrap_or(scenario.generator.seed),
        start_s: args.start_hour * 3600.0,
        duration_s: args.hours * 3600.0,
        fmu: locate_fmu(args.fmu.as_deref())?,
        out: args
            .out
            .clone()
            .unwrap_or_else(|| PathBuf::from(format!("results/case{}", case.number()))),
        progress: true,
        jobs: args.jobs,
    };
    let out = execute(&study)?;
    for c in &out.capacities {
        println!("{}", c.dir.join("tables.md").display());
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

/// Builds the controller of a kind on a capacity's set-up ([`build_controller`] for `ies run`;
/// `ies federate` hands the plant a proxy of the agents in other processes).
pub type ControllerFactory =
    dyn Fn(Kind, &Setup) -> Result<Box<dyn Controller>, ControlError> + Sync;

/// The controller of `kind` built in this process.
pub fn build_controller(kind: Kind, setup: &Setup) -> Result<Box<dyn Controller>, ControlError> {
    Ok(match kind {
        Kind::Schedule => Box::new(SchedulePlayback::new((*setup.schedule).clone())),
        Kind::Problem(p) => problems::build(p, setup)?,
    })
}

/// Runs `study` and writes its results.
pub fn execute(study: &Study) -> Result<StudyOutput, StudyError> {
    execute_with(study, &build_controller)
}

/// [`execute`] with the controllers built by `factory`.
pub fn execute_with(study: &Study, factory: &ControllerFactory) -> Result<StudyOutput, StudyError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(study.jobs.unwrap_or(0))
        .build()
        .map_err(|e| StudyError::Usage(format!("thread pool: {e}")))?;
    pool.install(|| execute_in_pool(study, factory))
}

fn execute_in_pool(study: &Study, factory: &ControllerFactory) -> Result<StudyOutput, StudyError> {
    let plant = Plant::default();
    let scenario = Arc::new(Scenario::default_day()?);
    let guid = Fmu::open(&study.fmu)
        .map_err(|e| StudyError::Fmu(format!("{}: {e}", study.fmu.display())))?
        .model_description()
        .guid
        .clone();
    let decomposition = Arc::new(problems::paper_decomposition(&plant)?);
    let capacities = study.case.capacities();

    // The day-ahead plans, one per capacity, in parallel.
    let setups: Vec<CapacitySetup> = capacities
        .par_iter()
        .map(|&capacity| -> Result<CapacitySetup, StudyError> {
            let realization: Realization = scenario::realize(&scenario, capacity, study.seed)?;
            let schedule: Schedule =
                plan_day(&plant, &scenario, &ScheduleSettings::for_capacity(capacity)).map_err(
                    |e| StudyError::Plan {
                        capacity,
                        message: e.to_string(),
                    },
                )?;
            Ok(CapacitySetup {
                capacity,
                setup: Setup {
                    plant: plant.clone(),
                    scenario: Arc::clone(&scenario),
                    realization: Arc::new(realization),
                    schedule: Arc::new(schedule),
                    decomposition: Arc::clone(&decomposition),
                },
            })
        })
        .collect::<Result<_, _>>()?;

    let bars = MultiProgress::with_draw_target(if study.progress {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    });
    let style = ProgressStyle::with_template(
        "{prefix:>14} [{bar:30}] {pos:>5}/{len} {msg} ({elapsed}, eta {eta})",
    )
    .map_err(|e| StudyError::Usage(format!("progress style: {e}")))?
    .progress_chars("=> ");
    let jobs: Vec<(usize, Kind, ProgressBar)> = setups
        .iter()
        .enumerate()
        .flat_map(|(i, s)| study.kinds.iter().map(move |&k| (i, k, s.capacity)))
        .map(|(i, k, c)| {
            let bar = bars.add(ProgressBar::new(0).with_style(style.clone()));
            bar.set_prefix(format!("{k} c={:.0}%", c * 100.0));
            (i, k, bar)
        })
        .collect();
    let settings = RunSettings {
        t0: study.start_s,
        duration: study.duration_s,
        step: STEP_S,
    };
    let results: Vec<(usize, Kind, JobResult)> = jobs
        .into_par_iter()
        .map(|(i, kind, bar)| {
            let r = run_one(&study.fmu, &setups[i].setup, kind, &settings, &bar, factory);
            match &r {
                Ok((o, _)) => bar.finish_with_message(format!("done, {}", kpi_text(o))),
                Err(e) => bar.abandon_with_message(format!("failed: {e}")),
            }
            (i, kind, r.map_err(|e| e.to_string()))
        })
        .collect();

    let mut failures = Vec::new();
    let mut out = Vec::new();
    let per_capacity = setups.len() > 1;
    for (i, cs) in setups.iter().enumerate() {
        let dir = if per_capacity {
            study
                .out
                .join(format!("capacity_{:02.0}", cs.capacity * 100.0))
        } else {
            study.out.clone()
        };
        let mut runs = Vec::new();
        let mut problems = BTreeMap::new();
        let mut errors = BTreeMap::new();
        for (_, kind, r) in results.iter().filter(|(j, ..)| *j == i) {
            match r {
                Ok((o, wall)) => {
                    problems.insert(kind.name().to_string(), ProblemSummary::of(o, *wall));
                    runs.push((*kind, o.clone()));
                }
                Err(e) => {
                    failures.push(format!("  {kind} at c = {}: {e}", cs.capacity));
                    errors.insert(kind.name().to_string(), e.clone());
                }
            }
        }
        if let Some(p4) = problems.get("P4").map(|s| s.kpis.e_glb) {
            for s in problems.values_mut() {
                s.percent_of_p4 = Some(percent_of(s.kpis.e_glb, p4));
            }
        }
        let summary = Summary {
            case: study.case.number(),
            capacity: cs.capacity,
            seed: study.seed,
            fmu_guid: guid.clone(),
            start_h: study.start_s / 3600.0,
            hours: study.duration_s / 3600.0,
            step_s: STEP_S,
            problems,
            errors,
        };
        write_capacity(study, &dir, cs, &summary, &runs, &settings)?;
        out.push(CapacityResult {
            capacity: cs.capacity,
            dir,
            summary,
            runs,
        });
    }
    if per_capacity {
        write_sweep(study, &out)?;
    }
    if failures.is_empty() {
        Ok(StudyOutput { capacities: out })
    } else {
        Err(StudyError::Runs(failures))
    }
}

fn kpi_text(o: &RunOutput) -> String {
    format!(
        "E_p {:.0} kW, E_t {:.1} K, E_e {:.2} CAD, E_glb {:.1}",
        o.kpis.e_p, o.kpis.e_t, o.kpis.e_e, o.kpis.e_glb
    )
}

/// One controller through its own FMU instance.
fn run_one(
    fmu_path: &Path,
    setup: &Setup,
    kind: Kind,
    settings: &RunSettings,
    bar: &ProgressBar,
    factory: &ControllerFactory,
) -> Result<(RunOutput, Duration), RunError> {
    let fmu = Fmu::open(fmu_path)?;
    let mut controller = factory(kind, setup)?;
    let start = Instant::now();
    let out = closed_loop::run(
        &fmu,
        &setup.scenario,
        &setup.realization,
        &setup.schedule,
        controller.as_mut(),
        settings,
        |k, steps, kpis| {
            if k == 0 {
                bar.set_length(steps);
            }
            // Every simulated minute (12 steps) and at the end.
            if k % 12 == 0 || k == steps {
                bar.set_position(k);
                let t = settings.t0 + k as f64 * settings.step;
                bar.set_message(format!(
                    "{:02}:{:02} E_p {:.0} kW E_t {:.1} K profit {:.2} CAD",
                    (t / 3600.0) as u32,
                    ((t % 3600.0) / 60.0) as u32,
                    kpis.e_p,
                    kpis.e_t,
                    kpis.profit_cad
                ));
            }
        },
    )?;
    Ok((out, start.elapsed()))
}

/// Settings, git revision and versions of a run (`settings.json`).
#[derive(Debug, Serialize)]
struct SettingsFile<'a> {
    command_line: Vec<String>,
    case: u32,
    capacity: f64,
    seed: u64,
    controllers: Vec<&'static str>,
    run: &'a RunSettings,
    schedule: ScheduleSettings,
    normalization: Normalization,
    scenario: Option<String>,
    fmu: FmuInfo,
    git: GitInfo,
    versions: BTreeMap<&'static str, String>,
    day_ahead_plan: &'a Schedule,
}

#[derive(Debug, Serialize)]
struct FmuInfo {
    path: String,
    guid: String,
    fmi_version: String,
    generation_tool: Option<String>,
}

#[derive(Debug, Serialize)]
struct GitInfo {
    revision: Option<String>,
    dirty: Option<bool>,
}

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git")
        .args(args)
        .current_dir(workspace_root())
        .output()
        .ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn write_file(path: &Path, bytes: &[u8]) -> Result<(), StudyError> {
    std::fs::write(path, bytes).map_err(|e| StudyError::Output {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

fn json<T: Serialize>(path: &Path, value: &T) -> Result<(), StudyError> {
    let text = serde_json::to_string_pretty(value).map_err(|e| StudyError::Output {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    write_file(path, format!("{text}\n").as_bytes())
}

fn write_capacity(
    study: &Study,
    dir: &Path,
    cs: &CapacitySetup,
    summary: &Summary,
    runs: &[(Kind, RunOutput)],
    settings: &RunSettings,
) -> Result<(), StudyError> {
    let out_err = |message: String| StudyError::Output {
        path: dir.to_path_buf(),
        message,
    };
    std::fs::create_dir_all(dir).map_err(|e| out_err(e.to_string()))?;
    json(&dir.join("summary.json"), summary)?;

    let md = Fmu::open(&study.fmu)
        .map_err(|e| StudyError::Fmu(e.to_string()))?
        .model_description()
        .clone();
    let mut versions = BTreeMap::new();
    versions.insert("ies", env!("CARGO_PKG_VERSION").to_string());
    versions.insert(
        "fmu-plant (FMU generation tool)",
        md.generation_tool.clone().unwrap_or_default(),
    );
    let revision = git(&["rev-parse", "HEAD"]);
    let dirty = revision
        .as_ref()
        .and_then(|_| git(&["status", "--porcelain", "--untracked-files=no"]))
        .map(|s| !s.is_empty());
    json(
        &dir.join("settings.json"),
        &SettingsFile {
            command_line: std::env::args().collect(),
            case: study.case.number(),
            capacity: cs.capacity,
            seed: study.seed,
            controllers: study.kinds.iter().map(|k| k.name()).collect(),
            run: settings,
            schedule: ScheduleSettings::for_capacity(cs.capacity),
            normalization: Normalization::default(),
            scenario: cs
                .setup
                .scenario
                .source
                .as_ref()
                .map(|p| p.display().to_string()),
            fmu: FmuInfo {
                path: study.fmu.display().to_string(),
                guid: md.guid.clone(),
                fmi_version: md.fmi_version.clone(),
                generation_tool: md.generation_tool.clone(),
            },
            git: GitInfo { revision, dirty },
            versions,
            day_ahead_plan: &cs.setup.schedule,
        },
    )?;

    for (kind, run) in runs {
        let path = dir.join(format!("{}.csv", kind.name()));
        let file = std::fs::File::create(&path).map_err(|e| StudyError::Output {
            path: path.clone(),
            message: e.to_string(),
        })?;
        report::write_csv(run, std::io::BufWriter::new(file)).map_err(|e| StudyError::Output {
            path: path.clone(),
            message: e.to_string(),
        })?;
    }
    write_file(
        &dir.join("tables.md"),
        tables::capacity_tables(summary).as_bytes(),
    )?;
    if !runs.is_empty() {
        plots::capacity_figures(dir, runs, &cs.setup.scenario, summary).map_err(|e| {
            StudyError::Output {
                path: dir.to_path_buf(),
                message: format!("plot: {e}"),
            }
        })?;
    }
    crate::page::write_capacity(dir, summary, runs, &cs.setup.scenario)?;
    Ok(())
}

/// The sweep's summary (Case 3): one entry per capacity.
#[derive(Debug, Serialize)]
struct SweepSummary<'a> {
    case: u32,
    seed: u64,
    capacities: Vec<&'a Summary>,
}

fn write_sweep(study: &Study, out: &[CapacityResult]) -> Result<(), StudyError> {
    std::fs::create_dir_all(&study.out).map_err(|e| StudyError::Output {
        path: study.out.clone(),
        message: e.to_string(),
    })?;
    let summaries: Vec<&Summary> = out.iter().map(|c| &c.summary).collect();
    json(
        &study.out.join("summary.json"),
        &SweepSummary {
            case: study.case.number(),
            seed: study.seed,
            capacities: summaries.clone(),
        },
    )?;
    write_file(
        &study.out.join("tables.md"),
        tables::sweep_table(&summaries).as_bytes(),
    )?;
    crate::page::write_sweep(&study.out, &summaries)?;
    plots::sweep_figure(&study.out.join("kpis_vs_capacity.png"), &summaries).map_err(|e| {
        StudyError::Output {
            path: study.out.clone(),
            message: format!("plot: {e}"),
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use controllers::closed_loop::Decision;

    fn record(p_sl: f64, instruction: f64, plan: Option<f64>) -> Record {
        let mut decision = Decision::default();
        if let Some(v) = plan {
            decision.metrics.push(("track_err slow".into(), 0.5));
            decision.metrics.push((UPPER_PLAN_METRIC.into(), v));
        }
        Record {
            time: 0.0,
            u: [0.0; plant_model::NU],
            z: [0; plant_model::NZ],
            w: [0.0; plant_model::NW],
            x: [0.0; plant_model::NX],
            p_sl,
            q: Vec::new(),
            xi: 0.0,
            baseline_kw: instruction,
            instruction_kw: instruction,
            storage_ref: [0.5, 0.5],
            kpis: Default::default(),
            decision,
        }
    }

    #[test]
    fn the_power_split_bounds_each_term_of_e_p() {
        // The first record is the initial point (no E_p term); the last has no decision.
        let records = [
            record(50.0, 80.0, Some(60.0)),
            record(70.0, 80.0, Some(75.0)),
            record(90.0, 80.0, Some(82.0)),
            record(80.0, 80.0, None),
        ];
        let split = PowerSplit::of(&records).unwrap();
        assert_eq!(split.upper_plan_kw, 5.0 + 2.0);
        assert_eq!(split.lower_tracking_kw, 5.0 + 8.0);
        let e_p: f64 = records[1..3]
            .iter()
            .map(|r| (r.p_sl - r.instruction_kw).abs())
            .sum();
        assert!(e_p <= split.upper_plan_kw + split.lower_tracking_kw);
        // P1 reports no upper plan.
        let p1 = [record(50.0, 80.0, None), record(70.0, 80.0, None)];
        assert_eq!(PowerSplit::of(&p1), None);
    }
}
