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
//! - `upper_cold` (named only): the upper layer's problem from the cold guess, built as
//!   `Supervisory::solve_upper` builds it at the chosen time of Case 1:
//!   the day-ahead plan's modes, inputs and references, the measured state being the
//!   equilibrium of the plan's inputs under the forecast with the storage at its references
//!   (as the closed loops start), the plan's input as the one applied before;
//! - `slow_cold` (named only): the slow EMPC from the cold guess, built as
//!   `Dempc::with_settings` and the first `Dempc::solve_slow` build it, at the same state.
//!
//! Our solves of every kind are converged SQP solves with the controller's own SQP settings
//! otherwise (the DEMPC agents' step tolerance, Hessian and QP tolerance for the fast agents and
//! the slow EMPC, the supervisory controller's for the upper layer), with up to
//! [`LAYER_MAX_ITER`] iterations; whatever their status, the row compares when the
//! costs agree to [`COST_TOL`]. From the cold guess the whole-plant problems need hundreds of
//! line-search-limited iterations of either solver; a closed loop starts there only at its
//! first call.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use controllers::closed_loop::{ControlError, Controller, Measurement};
use controllers::dempc::slow::{slow_stage_params, SlowModel, SlowObjective, SLOW_DATA};
use controllers::dempc::{
    agent_sqp_settings, gated_bounds, power_stage, slow_ocp, Dempc, DempcSettings,
};
use controllers::export::{export_with, DescribeObjective, ExportError, ExportModel, Instance};
use controllers::prediction::{power_agent, PlantSubsystem, PowerAgentSpec, PowerObjective};
use controllers::problems::{build, paper_decomposition, Problem, Setup};
use controllers::supervisory::upper::{
    self, upper_input, upper_ocp, UpperOcp, UpperSettings, UpperStage,
};
use controllers::supervisory::{self, Supervisory, SupervisoryError, SupervisorySettings};
use fmi_import::{CommunicationGrid, Fmu, VarType};
use mpc::{
    HessianOptions, Mode, Ocp, Plan, ProblemError, Rk4, SolveStats, SolveStatus, Sqp, SqpSettings,
    StageInput,
};
use plant_model::variables::DISTURBANCES;
use plant_model::{OperatingPoint, Plant, NU, NX, NZ};
use scenario::{Realization, Scenario, ScenarioError};
use schedule::{plan_day, Schedule, ScheduleError, ScheduleSettings};
use serde::Serialize;
use serde_json::Value;
use thiserror::Error;

use crate::closed_loop::{run as run_closed_loop, RunError, RunSettings};
use crate::run::{locate_fmu, workspace_root};

/// Relative difference of the optimal costs below which a timing comparison counts.
pub const COST_TOL: f64 = 1e-4;

/// Arguments of `ies bench`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Few repeats, 1 h of FMU steps, no closed-loop runs.
    #[arg(long)]
    pub quick: bool,
    /// Only write the instances (one `<kind>.json` each) into this directory and stop.
    #[arg(long, value_name = "DIR")]
    pub export: Option<PathBuf>,
    /// Instance kinds to run (default: all).
    #[arg(long, value_delimiter = ',')]
    pub kinds: Vec<String>,
    /// Time of day of the instances, s (default: the scenario's design hour).
    #[arg(long)]
    pub time: Option<f64>,
    /// Override every instance's horizon N (small instances for quick cross-checks).
    #[arg(long)]
    pub horizon: Option<usize>,
    /// Solves per instance and solver (default 30, 5 with --quick).
    #[arg(long)]
    pub repeats: Option<usize>,
    /// ies.fmu (default: $IES_FMU, else <target>/fmu/ies.fmu, built if missing).
    #[arg(long)]
    pub fmu: Option<PathBuf>,
    /// Python with casadi (default: $IES_PYTHON, else <workspace>/.venv/bin/python).
    #[arg(long)]
    pub python: Option<PathBuf>,
}

/// Why the benchmark could not run.
#[derive(Debug, Error)]
pub enum BenchError {
    /// The scenario could not be loaded or realized.
    #[error("scenario: {0}")]
    Scenario(#[from] ScenarioError),
    /// The plant has no nominal point.
    #[error("plant: {0}")]
    Model(#[from] plant_model::ModelError),
    /// A problem could not be described.
    #[error("problem: {0}")]
    Problem(#[from] ProblemError),
    /// The decomposition failed.
    #[error("decomposition: {0}")]
    Control(#[from] ControlError),
    /// An instance could not be exported.
    #[error("export of {kind}: {source}")]
    Export {
        /// Instance kind.
        kind: String,
        /// Cause.
        source: ExportError,
    },
    /// An unknown instance kind was asked for.
    #[error("unknown instance kind {0:?} (known: {KINDS:?})")]
    UnknownKind(String),
    /// File input or output failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// JSON encoding or decoding failed.
    #[error("json: {0}")]
    Json(#[from] serde_json::Error),
    /// The settings are out of range.
    #[error("{0}")]
    Settings(String),
    /// The day-ahead plan (for the upper layer's instance) failed.
    #[error("day-ahead plan: {0}")]
    Schedule(#[from] ScheduleError),
    /// The supervisory controller could not be built.
    #[error("supervisory controller: {0}")]
    Supervisory(#[from] SupervisoryError),
    /// The closed loop an instance is taken from failed.
    #[error("closed loop: {0}")]
    Run(#[from] RunError),
    /// The FMU could not be opened.
    #[error("FMU: {0}")]
    Fmu(#[from] fmi_import::Error),
    /// The FMU could not be found or built.
    #[error("{0}")]
    NoFmu(String),
}

/// Instance kinds `ies bench` knows.
pub const KINDS: [&str; 7] = [
    "fast1",
    "fast2",
    "fast3",
    "upper",
    "slow",
    "upper_cold",
    "slow_cold",
];

/// The kinds run when `--kinds` is not given (the cold whole-plant solves take IPOPT minutes).
pub const DEFAULT_KINDS: [&str; 5] = ["fast1", "fast2", "fast3", "upper", "slow"];

/// How long the closed loop runs before the `upper` and `slow` instances are taken from it, s:
/// ten samples of the layer, so that the call starts from the controller's shifted warm start.
pub const RUN_LEAD_S: f64 = 600.0;

/// SQP iteration limit of our converged solves of the upper layer and the slow EMPC: from the
/// cold guess the engine's line search takes steps of 1/64 to 1/256 on these flat whole-plant
/// problems (IPOPT too needs hundreds of iterations on them).
const LAYER_MAX_ITER: usize = 500;

/// Regulation capacity of Case 1 (the instruction's scale).
const CASE1_CAPACITY: f64 = 0.25;

/// Our solver's figures on one instance.
#[derive(Debug, Clone, Serialize)]
pub struct OursFigures {
    /// How our solves ended (`Converged`, or why not: then the times are those of the
    /// iteration limit or the failure and the costs do not compare).
    pub status: String,
    /// Solve times, ms.
    pub solve_ms: Vec<f64>,
    /// Median, ms.
    pub median_ms: f64,
    /// 95th percentile, ms.
    pub p95_ms: f64,
    /// SQP iterations of one solve.
    pub sqp_iterations: usize,
    /// Interior-point iterations of one solve, summed over its QPs.
    pub qp_iterations: u32,
    /// Share of the solve time in the QP backend (its own timer), over all repeats.
    pub qp_share: f64,
    /// Share in linearization and assembly (AD through RK4, Hessian blocks).
    pub linearize_share: f64,
    /// Share elsewhere (line search merit evaluations, QP data hand-over, warm start, plan).
    pub other_share: f64,
    /// Optimal cost.
    pub cost: f64,
}

/// One instance kind's row.
#[derive(Debug, Clone, Serialize)]
pub struct InstanceRow {
    /// Decision variables `(N+1) nx + N nu + N ns`.
    pub variables: usize,
    /// Our median, ms.
    pub ours_median_ms: f64,
    /// Our 95th percentile, ms.
    pub ours_p95_ms: f64,
    /// IPOPT's median, ms (`None` when the script did not run).
    pub ipopt_median_ms: Option<f64>,
    /// IPOPT's 95th percentile, ms.
    pub ipopt_p95_ms: Option<f64>,
    /// `ipopt_median_ms / ours_median_ms`.
    pub speedup_vs_ipopt: Option<f64>,
    /// `|J_ipopt - J_ours| / |J_ours|`.
    pub cost_rel_diff: Option<f64>,
    /// Whether the costs agree within [`COST_TOL`] (only then do the times compare; also when
    /// our solve stopped at its iteration limit, see [`OursFigures::status`]).
    pub comparable: bool,
    /// IPOPT's iterations and return status.
    pub ipopt_iterations: Option<u64>,
    /// IPOPT's return status.
    pub ipopt_status: Option<String>,
    /// IPOPT's Hessian setting in these figures (`exact` or `limited-memory`, see
    /// [`IpoptHessian`]).
    pub ipopt_hessian: Option<String>,
    /// Our figures in detail.
    pub ours: OursFigures,
}

/// The whole report (`--json`).
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// Per instance kind.
    pub instances: std::collections::BTreeMap<String, InstanceRow>,
    /// Wall time of a 24 h P1 run through the FMU, s.
    pub p1_day_wall_s: Option<f64>,
    /// Wall time of Case 1 with P1 to P4, s.
    pub case1_wall_s: Option<f64>,
    /// `fmi2DoStep` calls per second at 5 s steps through `fmi-import`.
    pub fmu_steps_per_s: Option<f64>,
    /// Peak resident set size of this process, MB (`VmHWM`; the Python solver runs apart).
    pub peak_rss_mb: Option<f64>,
    /// Why a figure is missing, and other remarks.
    pub notes: Vec<String>,
}

fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    }
}

/// Nearest-rank percentile `q` in (0, 1].
fn percentile(v: &[f64], q: f64) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let rank = ((q * s.len() as f64).ceil() as usize).clamp(1, s.len());
    s[rank - 1]
}

fn default_python() -> PathBuf {
    std::env::var_os("IES_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_root().join(".venv").join("bin").join("python"))
}

/// The problem of an instance kind.
enum Nlp {
    /// A fast agent of the DEMPC.
    Fast(Ocp<Rk4<PlantSubsystem>, PowerObjective>),
    /// The supervisory upper layer.
    Upper(UpperOcp),
    /// The DEMPC's slow EMPC.
    Slow(Box<Ocp<SlowModel, SlowObjective>>),
}

/// `$body` with `$o` bound to the [`Ocp`] of any [`Nlp`] (each arm its own concrete type).
macro_rules! on_ocp {
    ($nlp:expr, $o:ident => $body:expr) => {
        match $nlp {
            Nlp::Fast($o) => $body,
            Nlp::Upper($o) => $body,
            Nlp::Slow(boxed) => {
                let $o = &**boxed;
                $body
            }
        }
    };
}

/// One EMPC's problem and solve call at time `t`, with the SQP settings of our solves.
struct BenchInstance {
    kind: String,
    description: String,
    nlp: Nlp,
    input: StageInput,
    /// The primal point both solvers start from (`None`: the engine's cold guess).
    start: Option<Plan>,
    settings: SqpSettings,
}

impl BenchInstance {
    fn export(&self, t: f64) -> Result<Instance, BenchError> {
        on_ocp!(&self.nlp, o => export_with(
            &self.kind,
            &self.description,
            t,
            o,
            &self.input,
            self.start.as_ref(),
            self.settings,
            false,
        ))
        .map_err(|source| BenchError::Export {
            kind: self.kind.clone(),
            source,
        })
    }

    fn time(&self, repeats: usize) -> Result<OursFigures, BenchError> {
        on_ocp!(&self.nlp, o => time_ours(o, &self.input, self.start.as_ref(), self.settings, repeats))
    }

    /// Decision variables `(N+1) nx + N nu + N ns`.
    fn variables(&self) -> usize {
        on_ocp!(&self.nlp, o => {
            let n = o.horizon;
            (n + 1) * o.nx() + n * (o.nu() + o.constraints.state_bounds.len())
        })
    }

    fn horizon(&self) -> usize {
        on_ocp!(&self.nlp, o => o.horizon)
    }
}

fn fast_instances(
    plant: &Plant,
    op: &OperatingPoint,
    scenario: &Scenario,
    realization: &Realization,
    t: f64,
    horizon: Option<usize>,
) -> Result<Vec<BenchInstance>, BenchError> {
    let d = paper_decomposition(plant)?;
    let settings = DempcSettings::default();
    let y_b = plant.outputs(&op.x, &op.u, &op.z, &op.w)?[0];
    let mut out = Vec::new();
    for (j, sub) in d.fast_subsystems().iter().enumerate() {
        let states = controllers::problems::plant_indices(&d, &sub.states, 'x');
        let inputs = controllers::problems::plant_indices(&d, &sub.inputs, 'u');
        let n = match (horizon, settings.fast_horizons.get(j)) {
            (Some(n), _) | (None, Some(&n)) => n,
            (None, None) => {
                return Err(BenchError::Settings(format!(
                    "{} has no horizon in the DEMPC settings",
                    sub.name
                )))
            }
        };
        // The DEMPC's fast agents (eq. 12 weights, 13e rate limits) without the (13g) slack and
        // the coordination bounds (13h, 13i), which need the other agents' iterates.
        let spec = PowerAgentSpec {
            states,
            inputs,
            dt: settings.fast_dt,
            horizon: n,
            alpha_1: settings.fast_alpha_1,
            alpha_2: settings.fast_alpha_2,
            r_x: settings.fast_r_1.0,
            r_u: settings.fast_r_1.1,
            rate_fraction: settings.fast_rate_fraction,
            substep_factor: 1,
        };
        let ocp = power_agent(plant, op, &spec)?;
        let m = &ocp.objective.model;
        let (x_ref, u_ref) = (m.own_states(&op.x), m.own_inputs(&op.u));
        let params = (0..=n)
            .map(|k| {
                let tk = t + k as f64 * settings.fast_dt;
                let xi = realization.xi(t);
                // On the nominal point's P_sl as the baseline.
                let stage = power_stage(scenario, y_b, tk, xi);
                let extra = PowerObjective::stage_data(&stage, &x_ref, &u_ref);
                m.stage_params(&op.x, &op.u, &op.z, &realization.disturbance(tk), &extra)
            })
            .collect::<Result<Vec<_>, _>>()?;
        let input = StageInput::new(x_ref.clone(), u_ref.clone(), params);
        out.push(BenchInstance {
            kind: format!("fast{}", j + 1),
            description: format!(
                "fast EMPC {} of the DEMPC ({}: {} states, {} inputs), eq. (12)-(13e), \
                 dt {} s, N {n}; nominal operating point, forecasts, prices and \
                 instruction (xi {:.4}, baseline {y_b:.3} kW) of the default day at t = {t} s",
                j + 1,
                sub.name,
                settings.fast_dt,
                m.states().len(),
                m.inputs().len(),
                realization.xi(t),
            ),
            nlp: Nlp::Fast(ocp),
            input,
            start: None,
            // The DEMPC's agents' SQP settings (step tolerance, Hessian, QP backend), run to
            // convergence.
            settings: converged(&agent_sqp_settings(settings.fast_sqp_iterations)),
        });
    }
    Ok(out)
}

/// What the instances of the upper layer and the slow EMPC are built from: Case 1 with its
/// day-ahead plan at time `t` (s), the horizon overridden or not.
#[derive(Clone, Copy)]
struct Layers<'a> {
    plant: &'a Plant,
    op: &'a OperatingPoint,
    scenario: &'a Scenario,
    realization: &'a Realization,
    schedule: &'a Schedule,
    t: f64,
    horizon: Option<usize>,
}

/// Where a closed loop stands at the time of an instance.
struct Start {
    /// Measured state.
    x: [f64; NX],
    /// Input applied before.
    u_prev: [f64; NU],
    /// Its modes.
    z: [i32; NZ],
}

/// The measured state at `t` as the closed loops start (the equilibrium of the day-ahead plan's
/// inputs and modes under the forecast at `t`, the storage at its references), and the applied
/// input before (the plan's, within the bounds of its modes) with its modes.
fn start_state(
    plant: &Plant,
    op: &OperatingPoint,
    realization: &Realization,
    schedule: &Schedule,
    t: f64,
) -> Result<Start, BenchError> {
    let z = schedule.z_at(t);
    let bounds = upper::input_bounds(&z);
    let plan_u = schedule.inputs_at(t);
    let u_prev: [f64; NU] = std::array::from_fn(|i| plan_u[i].clamp(bounds[i][0], bounds[i][1]));
    let mut x = op.x;
    x[upper::C_SOC] = schedule.soc_ref_at(t);
    x[upper::C_SOT] = schedule.sot_ref_at(t);
    let x0 = plant
        .equilibrium(x, u_prev, z, realization.disturbance(t))?
        .x;
    Ok(Start { x: x0, u_prev, z })
}

/// The DEMPC's slow EMPC (eqs. 10, 11) and its first solve call at `t` of Case 1, as
/// `Dempc::with_settings` and `Dempc::solve_slow` build them (default settings; fast-state
/// guesses: the measurement at stage 0, the nominal point after, as on the first call).
fn slow_instance(at: &Layers<'_>) -> Result<BenchInstance, BenchError> {
    let Layers {
        plant,
        op,
        scenario,
        realization,
        schedule,
        t,
        horizon,
    } = *at;
    let defaults = DempcSettings::default();
    let settings = DempcSettings {
        slow_horizon: horizon.unwrap_or(defaults.slow_horizon),
        ..defaults
    };
    let d = paper_decomposition(plant)?;
    let slow_states = controllers::problems::plant_indices(&d, &d.slow_subsystem().states, 'x');
    let n = settings.slow_horizon;
    let ocp = slow_ocp(plant, op, &slow_states, &settings)?;

    let Start {
        x: x_m,
        u_prev: u_applied,
        z: z_m,
    } = start_state(plant, op, realization, schedule, t)?;
    let x0: Vec<f64> = slow_states.iter().map(|&i| x_m[i]).collect();
    let mut u_prev = u_applied.to_vec();
    u_prev.push(22.0); // the DEMPC's set-point before its first solve
    let xi = realization.xi(t);
    let (mut params, mut lo, mut hi, mut bypass) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut z_prev = z_m;
    for k in 0..=n {
        let tk = t + k as f64 * settings.slow_dt;
        let z = schedule.z_at(tk);
        let guess = if k == 0 { &x_m } else { &op.x };
        let mut data = [0.0; SLOW_DATA];
        data[..6].copy_from_slice(&power_stage(scenario, schedule.baseline_at(tk), tk, xi).money());
        data[6] = schedule.soc_ref_at(tk);
        data[7] = schedule.sot_ref_at(tk);
        data[8..].copy_from_slice(&schedule.inputs_at(tk));
        params.push(slow_stage_params(
            guess,
            &z,
            &realization.disturbance(tk),
            &data,
        ));
        if k < n {
            let (l, h) = gated_bounds(&z);
            let band = scenario.comfort.band(tk);
            lo.push(l.iter().copied().chain([band[0]]).collect());
            hi.push(h.iter().copied().chain([band[1]]).collect());
            bypass.push(z != z_prev);
            z_prev = z;
        }
    }
    let mut input = StageInput::new(x0, u_prev, params);
    input.u_min = Some(lo);
    input.u_max = Some(hi);
    input.bypass_rate = bypass;
    Ok(BenchInstance {
        kind: "slow_cold".into(),
        description: format!(
            "slow EMPC of the DEMPC (eqs. 10, 11): slow states x17, x19, x20, x21, x23 by one \
             RK4 step, the other 18 at steady state (11c), 7 inputs and y_sp, dt {} s, N {n}; \
             Case 1 day-ahead plan, state at the equilibrium of the plan's inputs with the \
             storage at its references, xi {xi:.4}, t = {t} s",
            settings.slow_dt
        ),
        nlp: Nlp::Slow(Box::new(ocp)),
        input,
        start: None,
        // Converged solves of the DEMPC's slow problem; as in the DEMPC, no curvature from
        // the economic terms (the implicit steady state has no exact second derivatives).
        settings: SqpSettings {
            max_iter: LAYER_MAX_ITER,
            hessian: HessianOptions {
                economic_exact: false,
                ..HessianOptions::default()
            },
            ..SqpSettings::default()
        },
    })
}

/// The upper layer's problem and solve call at `t` of Case 1 (see the module documentation),
/// stages from `UpperStage::at`, as the supervisory controller builds them.
fn upper_instance(at: &Layers<'_>) -> Result<BenchInstance, BenchError> {
    let Layers {
        plant,
        op,
        scenario,
        realization,
        schedule,
        t,
        horizon,
    } = *at;
    let defaults = UpperSettings::default();
    let settings = UpperSettings {
        horizon: horizon.unwrap_or(defaults.horizon),
        ..defaults
    };
    let ocp = upper_ocp(plant, op, &settings)?;
    let n = settings.horizon;
    let xi = realization.xi(t);
    let stages: Vec<UpperStage> = (0..=n)
        .map(|k| {
            UpperStage::at(
                scenario,
                realization,
                schedule,
                t + k as f64 * settings.dt,
                xi,
            )
        })
        .collect();
    let start = start_state(plant, op, realization, schedule, t)?;
    let input = upper_input(
        ocp.dynamics.model(),
        &stages,
        &start.x,
        &start.u_prev,
        Some(start.z),
    )?;
    Ok(BenchInstance {
        kind: "upper_cold".into(),
        description: format!(
            "supervisory upper-layer MPC (P2-P4, section 5.1): whole plant, 23 states, \
             7 inputs and y_sp, eq. (5) with the day-ahead storage references, dt {} s, N {n}, \
             {} RK4 substeps; Case 1 day-ahead plan, state at the equilibrium of the plan's \
             inputs with the storage at its references, xi {xi:.4}, t = {t} s",
            settings.dt,
            ocp.dynamics.substeps(),
        ),
        nlp: Nlp::Upper(ocp),
        input,
        start: None,
        settings: converged(&SupervisorySettings::default().upper_sqp),
    })
}

/// The closed loop of `controller` through the FMU over the [`RUN_LEAD_S`] before `at.t`, and
/// the measurement at `at.t` (as the loop's next call would read it).
fn run_to(
    fmu: &Fmu,
    at: &Layers<'_>,
    controller: &mut dyn Controller,
) -> Result<Measurement, BenchError> {
    let settings = RunSettings {
        t0: at.t - RUN_LEAD_S,
        duration: RUN_LEAD_S,
        step: 5.0,
    };
    let out = run_closed_loop(
        fmu,
        at.scenario,
        at.realization,
        at.schedule,
        controller,
        &settings,
        |_, _, _| {},
    )?;
    let last = out
        .records
        .last()
        .ok_or_else(|| BenchError::Settings("the closed loop recorded nothing".into()))?;
    Ok(Measurement {
        t: last.time,
        x: last.x,
        y: [last.p_sl, last.x[upper::T_BR]],
        w: last.w,
        xi: last.xi,
    })
}

/// Our converged solves of a layer's call: the controller's SQP settings (Hessian options,
/// tolerances) run to convergence.
fn converged(controller: &SqpSettings) -> SqpSettings {
    SqpSettings {
        mode: Mode::Converged,
        max_iter: LAYER_MAX_ITER,
        ..*controller
    }
}

fn setup_of(at: &Layers<'_>) -> Result<Setup, BenchError> {
    Ok(Setup::new(
        at.plant.clone(),
        at.scenario.clone(),
        at.realization.clone(),
        at.schedule.clone(),
    )?)
}

/// The upper layer's call at `at.t` of a P2 closed loop (Case 1, through the FMU from
/// `at.t - RUN_LEAD_S`), with the controller's warm start.
fn upper_run_instance(at: &Layers<'_>, fmu: &Fmu) -> Result<BenchInstance, BenchError> {
    let setup = setup_of(at)?;
    let config = supervisory::configuration(Problem::P2, &setup)?;
    let mut settings = SupervisorySettings::default();
    if let Some(n) = at.horizon {
        settings.upper.horizon = n;
    }
    let mut p2 = Supervisory::new(&config, &setup, settings)?;
    let m = run_to(fmu, at, &mut p2)?;
    let call = p2.next_upper_call(&m)?;
    let solver = p2.upper_solver();
    let ocp = solver.ocp().clone();
    Ok(BenchInstance {
        kind: "upper".into(),
        description: format!(
            "supervisory upper-layer MPC of P2 (section 5.1): whole plant, 23 states, 7 inputs \
             and y_sp, eq. (5) with the day-ahead storage references, dt {} s, N {}, {} RK4 \
             substeps; the call at t = {} s of a Case 1 closed loop through ies.fmu from \
             t - {RUN_LEAD_S} s, from the controller's warm start (shifted plan), xi {:.4}",
            ocp.dynamics.dt(),
            ocp.horizon,
            ocp.dynamics.substeps(),
            m.t,
            m.xi,
        ),
        nlp: Nlp::Upper(ocp),
        input: call.input,
        start: Some(call.warm_start),
        settings: converged(solver.settings()),
    })
}

/// The slow EMPC's call at `at.t` of a P1 closed loop (Case 1, through the FMU from
/// `at.t - RUN_LEAD_S`), with the controller's warm start.
fn slow_run_instance(at: &Layers<'_>, fmu: &Fmu) -> Result<BenchInstance, BenchError> {
    let setup = setup_of(at)?;
    let defaults = DempcSettings::default();
    let settings = DempcSettings {
        slow_horizon: at.horizon.unwrap_or(defaults.slow_horizon),
        ..defaults
    };
    let dt = settings.slow_dt;
    let mut p1 = Dempc::with_settings(&setup, settings)?;
    let m = run_to(fmu, at, &mut p1)?;
    let call = p1.next_slow_call(&m)?;
    let solver = p1.slow_solver();
    let ocp = solver.ocp().clone();
    Ok(BenchInstance {
        kind: "slow".into(),
        description: format!(
            "slow EMPC of the DEMPC (eqs. 10, 11): slow states x17, x19, x20, x21, x23 by one \
             RK4 step, the other 18 at steady state (11c), 7 inputs and y_sp, dt {} s, N {}; \
             the call at t = {} s of a Case 1 P1 closed loop through ies.fmu from \
             t - {RUN_LEAD_S} s, from the controller's warm start (shifted plan), xi {:.4}",
            dt, ocp.horizon, m.t, m.xi,
        ),
        nlp: Nlp::Slow(Box::new(ocp)),
        input: call.input,
        start: Some(call.warm_start),
        settings: converged(solver.settings()),
    })
}

fn time_ours<D, O>(
    ocp: &Ocp<D, O>,
    input: &StageInput,
    start: Option<&Plan>,
    settings: SqpSettings,
    repeats: usize,
) -> Result<OursFigures, BenchError>
where
    D: ExportModel,
    O: DescribeObjective + Clone,
{
    let mut sqp = Sqp::new(ocp.clone(), settings);
    let begin = |sqp: &mut Sqp<D, O>| -> Result<(), BenchError> {
        sqp.reset();
        if let Some(p) = start {
            sqp.set_initial_point(p)?;
        }
        Ok(())
    };
    // One warm-up solve sets up the QP structure (as IPOPT's first call does its own).
    begin(&mut sqp)?;
    sqp.solve(input)?;
    let mut times = Vec::with_capacity(repeats);
    let mut stats: Vec<SolveStats> = Vec::with_capacity(repeats);
    let mut cost = f64::NAN;
    let mut status = SolveStatus::Converged;
    for _ in 0..repeats {
        begin(&mut sqp)?;
        let start = Instant::now();
        let rep = sqp.solve(input)?;
        times.push(1e3 * start.elapsed().as_secs_f64());
        if rep.status != SolveStatus::Converged {
            status = rep.status.clone();
        }
        cost = rep.plan.cost;
        stats.push(rep.stats);
    }
    let total: f64 = stats.iter().map(|s| s.total_time).sum();
    let share = |f: &dyn Fn(&SolveStats) -> f64| stats.iter().map(f).sum::<f64>() / total;
    Ok(OursFigures {
        status: format!("{status:?}"),
        median_ms: median(&times),
        p95_ms: percentile(&times, 0.95),
        solve_ms: times,
        sqp_iterations: stats[0].sqp_iterations,
        qp_iterations: stats[0].qp_iterations,
        qp_share: share(&|s| s.qp_time),
        linearize_share: share(&|s| s.linearize_time),
        other_share: share(&|s| s.total_time - s.qp_time - s.linearize_time),
        cost,
    })
}

fn write_json(path: &Path, value: &impl Serialize) -> Result<(), BenchError> {
    let text = serde_json::to_string(value)?;
    std::fs::write(path, text).map_err(|source| BenchError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// IPOPT's Hessian setting for an instance kind (the script's `--hessian`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IpoptHessian {
    /// The exact Hessian (finite differences of the FMU's directional derivatives), L-BFGS if
    /// IPOPT does not succeed with it: the whole-plant problems, on which L-BFGS stops at its
    /// iteration limit from the closed loops' warm starts.
    Auto,
    /// Both settings, the faster that succeeds: the fast agents, where L-BFGS converges and is
    /// often the faster.
    Fastest,
}

impl IpoptHessian {
    fn arg(self) -> &'static str {
        match self {
            IpoptHessian::Auto => "auto",
            IpoptHessian::Fastest => "fastest",
        }
    }
}

/// Runs `tests/bench/casadi_ipopt.py` on the instance files; `Err` is a readable reason.
fn run_ipopt(
    python: &Path,
    fmu: &Path,
    files: &[PathBuf],
    repeats: usize,
    hessian: IpoptHessian,
) -> Result<Vec<Value>, String> {
    let script = workspace_root()
        .join("tests")
        .join("bench")
        .join("casadi_ipopt.py");
    if !fmu.is_file() {
        return Err(format!(
            "no FMU at {} (build it with `cargo xtask fmu`)",
            fmu.display()
        ));
    }
    let out = Command::new(python)
        .arg(&script)
        .args(files)
        .arg("--fmu")
        .arg(fmu)
        .arg("--repeats")
        .arg(repeats.to_string())
        .arg("--hessian")
        .arg(hessian.arg())
        .output()
        .map_err(|e| format!("could not start {}: {e}", python.display()))?;
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        let tail: Vec<&str> = err.lines().rev().take(5).collect();
        return Err(format!(
            "{} failed ({}): {}",
            script.display(),
            out.status,
            tail.into_iter().rev().collect::<Vec<_>>().join(" | ")
        ));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let last = text
        .lines()
        .rev()
        .find(|l| !l.trim().is_empty())
        .unwrap_or("");
    serde_json::from_str(last).map_err(|e| format!("unreadable output of the script: {e}"))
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
            &fmu,
            scenario,
            &realization,
            &schedule,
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
    let plant = Plant::default();
    let op = plant.nominal()?;
    let scenario = Scenario::default_day()?;
    let realization = scenario.realize(CASE1_CAPACITY)?;
    let t = args
        .time
        .unwrap_or(scenario.design_hour as f64 * 3600.0 + 1800.0);
    let wanted = |k: &str| {
        if args.kinds.is_empty() {
            DEFAULT_KINDS.contains(&k)
        } else {
            args.kinds.iter().any(|w| w == k)
        }
    };
    // As `ies run` finds it: --fmu, $IES_FMU, else <target>/fmu/ies.fmu, built if missing.
    let fmu_path = locate_fmu(args.fmu.as_deref()).map_err(|e| BenchError::NoFmu(e.to_string()))?;
    let mut instances: Vec<BenchInstance> =
        fast_instances(&plant, &op, &scenario, &realization, t, args.horizon)?
            .into_iter()
            .filter(|i| wanted(&i.kind))
            .collect();
    if ["upper", "slow", "upper_cold", "slow_cold"]
        .iter()
        .any(|k| wanted(k))
    {
        let schedule = plan_day(
            &plant,
            &scenario,
            &ScheduleSettings::for_capacity(realization.capacity),
        )?;
        let at = Layers {
            plant: &plant,
            op: &op,
            scenario: &scenario,
            realization: &realization,
            schedule: &schedule,
            t,
            horizon: args.horizon,
        };
        if wanted("upper") || wanted("slow") {
            let fmu = Fmu::open(&fmu_path)?;
            if wanted("upper") {
                instances.push(upper_run_instance(&at, &fmu)?);
            }
            if wanted("slow") {
                instances.push(slow_run_instance(&at, &fmu)?);
            }
        }
        if wanted("upper_cold") {
            instances.push(upper_instance(&at)?);
        }
        if wanted("slow_cold") {
            instances.push(slow_instance(&at)?);
        }
    }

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
    let fmu = fmu_path;
    let python = args.python.clone().unwrap_or_else(default_python);
    // IPOPT needs about a second (slow EMPC) to a minute (upper layer, N = 12) per solve of
    // the whole-plant problems: one solve each, its time is the median and the p95.
    let ipopt_setup = |inst: &BenchInstance| match inst.nlp {
        Nlp::Fast(_) => (repeats.min(10), IpoptHessian::Fastest),
        Nlp::Upper(_) | Nlp::Slow(_) => (1, IpoptHessian::Auto),
    };
    let mut ipopt = Vec::new();
    for (inst, file) in instances.iter().zip(&files) {
        let (ipopt_repeats, hessian) = ipopt_setup(inst);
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
    let mut rows = std::collections::BTreeMap::new();
    for inst in &instances {
        let ours = inst.time(repeats)?;
        if ours.status != "Converged" {
            notes.push(format!(
                "{}: our solve ended with {} after {} SQP iterations (horizon {}); its time \
                 compares only if its cost agrees with IPOPT's",
                inst.kind,
                ours.status,
                ours.sqp_iterations,
                inst.horizon()
            ));
        }
        let ip = ipopt
            .iter()
            .find(|v| v["kind"].as_str() == Some(inst.kind.as_str()));
        let ipopt_median_ms = ip.and_then(|v| v["median_ms"].as_f64());
        let ipopt_cost = ip.and_then(|v| v["cost"].as_f64());
        let cost_rel_diff = ipopt_cost.map(|c| (c - ours.cost).abs() / ours.cost.abs().max(1e-12));
        let comparable = cost_rel_diff.is_some_and(|d| d < COST_TOL);
        rows.insert(
            inst.kind.clone(),
            InstanceRow {
                variables: inst.variables(),
                ours_median_ms: ours.median_ms,
                ours_p95_ms: ours.p95_ms,
                ipopt_median_ms,
                ipopt_p95_ms: ip.and_then(|v| v["p95_ms"].as_f64()),
                speedup_vs_ipopt: ipopt_median_ms.map(|m| m / ours.median_ms),
                cost_rel_diff,
                comparable,
                ipopt_iterations: ip.and_then(|v| v["iterations"].as_u64()),
                ipopt_status: ip.and_then(|v| v["status"].as_str().map(String::from)),
                ipopt_hessian: ip.and_then(|v| v["hessian"].as_str().map(String::from)),
                ours,
            },
        );
    }
    if args.export.is_none() {
        // Best effort: the files are scratch.
        let _ = std::fs::remove_dir_all(&dir);
    }

    let steps: u64 = if args.quick { 720 } else { 17_280 };
    let fmu_steps_per_s = match fmu_throughput(&fmu, &realization, steps) {
        Ok(v) => Some(v),
        Err(reason) => {
            notes.push(format!("FMU throughput missing: {reason}"));
            None
        }
    };
    let (p1_day_wall_s, case1_wall_s) = if args.quick {
        notes.push("closed-loop runs skipped (--quick)".into());
        (None, None)
    } else {
        let walls = closed_loop_walls(&fmu, &plant, &scenario, &Problem::ALL);
        let mut case1 = Some(0.0);
        let mut p1 = None;
        for (problem, wall) in walls {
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
        (p1, case1)
    };
    let report = Report {
        instances: rows,
        p1_day_wall_s,
        case1_wall_s,
        fmu_steps_per_s,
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

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "-".into(), |x| format!("{x:.digits$}"))
}

fn print_table(r: &Report) {
    println!(
        "{:<7} {:>5} {:>10} {:>10} {:>11} {:>7} {:>8} {:>10} {:>5}  {:>17}",
        "kind",
        "vars",
        "ours med",
        "ours p95",
        "IPOPT med",
        "Hessian",
        "speedup",
        "cost diff",
        "ok",
        "ours QP/lin/other"
    );
    for (kind, row) in &r.instances {
        let hessian = match row.ipopt_hessian.as_deref() {
            Some("exact") => "exact",
            Some("limited-memory") => "L-BFGS",
            Some(_) | None => "-",
        };
        println!(
            "{:<7} {:>5} {:>8.2}ms {:>8.2}ms {:>9}ms {:>7} {:>7}x {:>10} {:>5}  {:>5.0}%/{:.0}%/{:.0}%",
            kind,
            row.variables,
            row.ours_median_ms,
            row.ours_p95_ms,
            opt(row.ipopt_median_ms, 1),
            hessian,
            opt(row.speedup_vs_ipopt, 1),
            row.cost_rel_diff
                .map_or_else(|| "-".into(), |d| format!("{d:.1e}")),
            if row.comparable { "yes" } else { "no" },
            100.0 * row.ours.qp_share,
            100.0 * row.ours.linearize_share,
            100.0 * row.ours.other_share,
        );
    }
    println!(
        "FMU doStep (5 s steps): {} steps/s",
        opt(r.fmu_steps_per_s, 0)
    );
    println!("24 h P1 run: {} s", opt(r.p1_day_wall_s, 1));
    println!("Case 1, P1-P4: {} s", opt(r.case1_wall_s, 1));
    println!("peak RSS: {} MB", opt(r.peak_rss_mb, 1));
    for n in &r.notes {
        println!("note: {n}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_are_nearest_rank() {
        let v: Vec<f64> = (1..=20).map(f64::from).rev().collect();
        assert_eq!(median(&v), 10.5);
        assert_eq!(percentile(&v, 0.95), 19.0);
        assert_eq!(percentile(&v, 1.0), 20.0);
        assert_eq!(percentile(&[3.0], 0.95), 3.0);
    }

    #[test]
    fn fast_instances_follow_the_decomposition() {
        let plant = Plant::default();
        let op = plant.nominal().unwrap();
        let scenario = Scenario::default_day().unwrap();
        let real = scenario.realize(CASE1_CAPACITY).unwrap();
        let inst = fast_instances(&plant, &op, &scenario, &real, 43_200.0, None).unwrap();
        let n: Vec<usize> = inst.iter().map(BenchInstance::horizon).collect();
        assert_eq!(n, [10, 12, 10]);
        // Table 3: fast subsystem 1 is the fuel cell and the battery (x1..x5, x16, x18; u1, u7).
        let Nlp::Fast(ocp) = &inst[0].nlp else {
            panic!("not a fast agent");
        };
        assert_eq!(ocp.objective.model.states(), &[0, 1, 2, 3, 4, 15, 17]);
        assert_eq!(ocp.objective.model.inputs(), &[0, 6]);
        for i in &inst {
            on_ocp!(&i.nlp, o => i.input.validate(o).unwrap());
        }
        assert!(peak_rss_mb().is_some_and(|m| m > 1.0));
    }

    #[test]
    fn upper_and_slow_instances_are_the_controllers_problems() {
        let plant = Plant::default();
        let op = plant.nominal().unwrap();
        let scenario = Scenario::default_day().unwrap();
        let real = scenario.realize(CASE1_CAPACITY).unwrap();
        let schedule = plan_day(
            &plant,
            &scenario,
            &ScheduleSettings::for_capacity(real.capacity),
        )
        .unwrap();
        let t = 13.5 * 3600.0;
        let band = scenario.comfort.band(t);
        let at = Layers {
            plant: &plant,
            op: &op,
            scenario: &scenario,
            realization: &real,
            schedule: &schedule,
            t,
            horizon: None,
        };
        let up = upper_instance(&at).unwrap();
        let slow = slow_instance(&Layers {
            horizon: Some(3),
            ..at
        })
        .unwrap();
        assert_eq!((up.horizon(), slow.horizon()), (12, 3));
        for inst in [&up, &slow] {
            on_ocp!(&inst.nlp, o => inst.input.validate(o).unwrap());
            // Decisions: the 7 inputs and y_sp within the comfort band.
            let (lo, hi) = (
                inst.input.u_min.as_ref().unwrap(),
                inst.input.u_max.as_ref().unwrap(),
            );
            assert_eq!((lo[0][NU], hi[0][NU]), (band[0], band[1]), "{}", inst.kind);
        }
        let Nlp::Upper(ocp) = &up.nlp else { panic!() };
        assert_eq!((ocp.nx(), ocp.nu()), (NX, NU + 1));
        // The measured state holds the storage at the plan's references.
        assert_eq!(up.input.x0[upper::C_SOC], schedule.soc_ref_at(t));
        let Nlp::Slow(ocp) = &slow.nlp else { panic!() };
        assert_eq!(ocp.dynamics.slow(), &[16, 18, 19, 20, 22]);
        assert_eq!(slow.input.x0[0], up.input.x0[upper::C_SOC]);
        assert_eq!(up.variables(), 13 * NX + 12 * (NU + 1 + ocp_bounds(&up)));
    }

    fn ocp_bounds(inst: &BenchInstance) -> usize {
        on_ocp!(&inst.nlp, o => o.constraints.state_bounds.len())
    }
}
