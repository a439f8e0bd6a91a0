//! The instances of `ies bench`: each one solve call of a controller, its problem built by the
//! controller's own builder or handed out by the controller, with the SQP settings of our
//! solves (the controller's, run to convergence).

use std::path::Path;

use controllers::closed_loop::{Controller, Measurement};
use controllers::dempc::fast::{agent_problem, fast_sqp_settings, fast_subsystems};
use controllers::dempc::slow::{SlowModel, SlowObjective};
use controllers::dempc::{Dempc, DempcSettings};
use controllers::export::{export_with, Instance};
use controllers::prediction::{PlantSubsystem, PowerObjective};
use controllers::problems::{paper_decomposition, Problem, Setup};
use controllers::shared::{input_bounds, power_stage};
use controllers::supervisory::upper::UpperOcp;
use controllers::supervisory::{self, Supervisory, SupervisorySettings};
use fmi_import::Fmu;
use mpc::{Mode, Ocp, Plan, QpComparison, QpPath, Rk4, SolveReport, Sqp, SqpSettings, StageInput};
use plant_model::index::x::{C_SOC, C_SOT, T_BR};
use plant_model::{OperatingPoint, Plant, NU};
use scenario::{Realization, Scenario};
use schedule::{plan_day, Schedule, ScheduleSettings};
use serde::Serialize;

use super::args::{Args, DEFAULT_KINDS, RUN_LEAD_S};
use super::error::BenchError;
use super::ipopt::IpoptHessian;
use super::ours::{median, time_ours, OursFigures};
use crate::closed_loop::{run as run_closed_loop, RunInputs, RunSettings};

/// SQP iteration limit of our converged solves of the upper layer and the slow EMPC: from the
/// cold guess the engine's line search takes steps of 1/64 to 1/256 on these flat whole-plant
/// problems (IPOPT too needs hundreds of iterations on them).
pub const LAYER_MAX_ITER: usize = 500;

/// The problem of an instance kind.
pub(super) enum Nlp {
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
#[cfg(test)]
pub(super) use on_ocp;

/// One EMPC's problem and solve call at time `t`, with the SQP settings of our solves.
pub struct BenchInstance {
    /// The kind (one of [`super::args::KINDS`]).
    pub kind: String,
    description: String,
    pub(super) nlp: Nlp,
    pub(super) input: StageInput,
    /// The primal point both solvers start from (`None`: the engine's cold guess).
    start: Option<Plan>,
    settings: SqpSettings,
}

impl BenchInstance {
    /// The instance as the exchange format of [`controllers::export`].
    pub fn export(&self, t: f64) -> Result<Instance, BenchError> {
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

    /// Our solver's figures over `repeats` solves.
    pub fn time(&self, repeats: usize) -> Result<OursFigures, BenchError> {
        on_ocp!(&self.nlp, o => time_ours(o, &self.input, self.start.as_ref(), self.settings, repeats))
    }

    /// Our solve with the condensed path's QPs also solved on the sparse path (clarabel), the
    /// figures of the pairs ([`mpc::compare_qp_paths`]).
    pub fn compare_qp_paths(&self) -> Result<QpComparison, BenchError> {
        Ok(on_ocp!(&self.nlp, o => mpc::compare_qp_paths(
            o.clone(),
            self.settings,
            &self.input,
            self.start.as_ref(),
        ))?)
    }

    /// [`Self::compare_qp_paths`] over `repeats` solves. Each QP is timed once on each path, so
    /// one solve's ratio is a median of a few single shots (the slow EMPC has 3 QPs); the
    /// returned speed-up is the median over the solves of their medians. The solutions and
    /// their differences do not change between the solves: they are the first solve's.
    pub fn compare_qp_paths_repeated(&self, repeats: usize) -> Result<QpComparison, BenchError> {
        let mut first = self.compare_qp_paths()?;
        let mut speedups = vec![first.speedup];
        for _ in 1..repeats {
            speedups.push(self.compare_qp_paths()?.speedup);
        }
        speedups.retain(|s| s.is_finite());
        if !speedups.is_empty() {
            first.speedup = median(&speedups);
        }
        Ok(first)
    }

    /// One of our solves from the instance's start with the instance's SQP settings changed by
    /// `edit` (e.g. the QP path).
    pub fn solve_with(
        &self,
        edit: impl FnOnce(SqpSettings) -> SqpSettings,
    ) -> Result<SolveReport, BenchError> {
        let settings = edit(self.settings);
        Ok(on_ocp!(&self.nlp, o => {
            let mut sqp = Sqp::new(o.clone(), settings).map_err(mpc::ProblemError::from)?;
            if let Some(p) = &self.start {
                sqp.set_initial_point(p)?;
            }
            sqp.solve(&self.input)?
        }))
    }

    /// Decision variables `(N+1) nx + N nu + N ns`.
    pub fn variables(&self) -> usize {
        on_ocp!(&self.nlp, o => {
            let n = o.horizon;
            (n + 1) * o.nx() + n * (o.nu() + o.constraints.state_bounds.len())
        })
    }

    /// The horizon `N`.
    pub fn horizon(&self) -> usize {
        on_ocp!(&self.nlp, o => o.horizon)
    }

    /// IPOPT's repeats and Hessian setting: about a second (slow EMPC) to a minute (upper
    /// layer, N = 12) per solve of the whole-plant problems, so one solve each, its time the
    /// median and the p95; up to ten of a fast agent.
    pub fn ipopt_setup(&self, repeats: usize) -> (usize, IpoptHessian) {
        match self.nlp {
            Nlp::Fast(_) => (repeats.min(10), IpoptHessian::Fastest),
            Nlp::Upper(_) | Nlp::Slow(_) => (1, IpoptHessian::Auto),
        }
    }
}

/// The DEMPC's fast agents' power problems (its own builder, [`agent_problem`], and SQP
/// settings) at the plant's nominal point with the scenario's forecasts, prices and instruction
/// at `t`.
pub(super) fn fast_instances(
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
    let xi = realization.xi(t);
    let mut out = Vec::new();
    for (j, mut sub) in fast_subsystems(&d, &settings)?.into_iter().enumerate() {
        sub.horizon = horizon.unwrap_or(sub.horizon);
        let n = sub.horizon;
        let ocp = agent_problem(plant, op, &settings, &sub)?;
        let m = &ocp.objective.model;
        let (x_ref, u_ref) = (m.own_states(&op.x), m.own_inputs(&op.u));
        let params = (0..=n)
            .map(|k| {
                let tk = t + k as f64 * settings.fast_dt;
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
                 instruction (xi {xi:.4}, baseline {y_b:.3} kW) of the default day at t = {t} s",
                j + 1,
                sub.name,
                m.states().len(),
                m.inputs().len(),
                settings.fast_dt,
            ),
            nlp: Nlp::Fast(ocp),
            input,
            start: None,
            settings: converged(&fast_sqp_settings(&settings)),
        });
    }
    Ok(out)
}

/// What the instances of the upper layer and the slow EMPC are built from: Case 1 with its
/// day-ahead plan at time `t` (s), the horizon overridden or not.
#[derive(Clone, Copy)]
pub(super) struct Layers<'a> {
    pub(super) plant: &'a Plant,
    pub(super) op: &'a OperatingPoint,
    pub(super) scenario: &'a Scenario,
    pub(super) realization: &'a Realization,
    pub(super) schedule: &'a Schedule,
    pub(super) t: f64,
    pub(super) horizon: Option<usize>,
}

/// The measurement at `t` as the closed loops start: the state at the equilibrium of the
/// day-ahead plan's inputs (within the bounds of its modes) and modes under the forecast at
/// `t`, the storage at its references.
fn start_measurement(
    plant: &Plant,
    op: &OperatingPoint,
    realization: &Realization,
    schedule: &Schedule,
    t: f64,
) -> Result<Measurement, BenchError> {
    let z = schedule.z_at(t);
    let bounds = input_bounds(&z);
    let plan_u = schedule.inputs_at(t);
    let u: [f64; NU] = std::array::from_fn(|i| plan_u[i].clamp(bounds[i][0], bounds[i][1]));
    let mut x = op.x;
    x[C_SOC] = schedule.soc_ref_at(t);
    x[C_SOT] = schedule.sot_ref_at(t);
    let w = realization.disturbance(t);
    let x = plant.equilibrium(x, u, z, w)?.x;
    Ok(Measurement {
        t,
        x,
        y: plant.outputs(&x, &u, &z, &w)?,
        w,
        xi: realization.xi(t),
    })
}

/// Where a layer's call comes from: the first call of a fresh controller at the closed loops'
/// start state, from the engine's cold guess, or the call of a closed loop through the FMU, from
/// the controller's warm start.
#[derive(Clone, Copy)]
enum Origin {
    Cold,
    Run,
}

impl Origin {
    /// The end of an instance's description: where its call at `t` comes from.
    fn describe(self, t: f64, layer: &str) -> String {
        match self {
            Origin::Cold => format!(
                "the first call at t = {t} s of Case 1 (day-ahead plan; state at the \
                 equilibrium of the plan's inputs with the storage at its references)"
            ),
            Origin::Run => format!(
                "the call at t = {t} s of a Case 1 {layer}closed loop through ies.fmu from \
                 t - {RUN_LEAD_S} s, from the controller's warm start (shifted plan)"
            ),
        }
    }
}

/// The slow EMPC's next call of `p1` at `m` as an instance of `kind`: the controller's
/// problem, call and SQP settings.
fn slow_call_instance(
    p1: &Dempc,
    m: &Measurement,
    kind: &str,
    origin: Origin,
) -> Result<BenchInstance, BenchError> {
    let call = p1.next_slow_call(m)?;
    let solver = p1.slow_solver();
    let ocp = solver.ocp().clone();
    Ok(BenchInstance {
        kind: kind.into(),
        description: format!(
            "slow EMPC of the DEMPC (eqs. 10, 11): slow states x17, x19, x20, x21, x23 by one \
             RK4 step, the other 18 at steady state (11c), 7 inputs and y_sp, dt {} s, N {}; \
             {}, xi {:.4}",
            p1.settings().slow_dt,
            ocp.horizon,
            origin.describe(m.t, "P1 "),
            m.xi,
        ),
        nlp: Nlp::Slow(Box::new(ocp)),
        input: call.input,
        start: matches!(origin, Origin::Run).then_some(call.warm_start),
        settings: converged(solver.settings()),
    })
}

/// The upper layer's next call of `p2` at `m` as an instance of `kind`: the controller's
/// problem, call and SQP settings.
fn upper_call_instance(
    p2: &Supervisory,
    m: &Measurement,
    kind: &str,
    origin: Origin,
) -> Result<BenchInstance, BenchError> {
    let call = p2.next_upper_call(m)?;
    let solver = p2.upper_solver();
    let ocp = solver.ocp().clone();
    Ok(BenchInstance {
        kind: kind.into(),
        description: format!(
            "supervisory upper-layer MPC of P2 (section 5.1): whole plant, 23 states, 7 inputs \
             and y_sp, eq. (5) with the day-ahead storage references, dt {} s, N {}, {} RK4 \
             substeps; {}, xi {:.4}",
            ocp.dynamics.dt(),
            ocp.horizon,
            ocp.dynamics.substeps(),
            origin.describe(m.t, ""),
            m.xi,
        ),
        nlp: Nlp::Upper(ocp),
        input: call.input,
        start: matches!(origin, Origin::Run).then_some(call.warm_start),
        settings: converged(solver.settings()),
    })
}

/// The DEMPC's slow EMPC (eqs. 10, 11) and its first solve call at `t` of Case 1 from
/// [`start_measurement`]: the call of a fresh `Dempc` (`Dempc::next_slow_call`), from the
/// engine's cold guess.
pub(super) fn slow_instance(at: &Layers<'_>) -> Result<BenchInstance, BenchError> {
    let m = start_measurement(at.plant, at.op, at.realization, at.schedule, at.t)?;
    slow_call_instance(&slow_controller(at)?, &m, "slow_cold", Origin::Cold)
}

/// The upper layer's problem and its first solve call at `t` of Case 1 from
/// [`start_measurement`]: the call of a fresh P2 (`Supervisory::next_upper_call`), from the
/// engine's cold guess.
pub(super) fn upper_instance(at: &Layers<'_>) -> Result<BenchInstance, BenchError> {
    let m = start_measurement(at.plant, at.op, at.realization, at.schedule, at.t)?;
    upper_call_instance(&upper_controller(at)?, &m, "upper_cold", Origin::Cold)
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
        RunInputs::new(fmu, at.scenario, at.realization, at.schedule),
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
        y: [last.p_sl, last.x[T_BR]],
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

/// P2 on Case 1 with its default settings, the upper layer's horizon overridden or not.
fn upper_controller(at: &Layers<'_>) -> Result<Supervisory, BenchError> {
    let setup = setup_of(at)?;
    let config = supervisory::configuration(Problem::P2, &setup)?;
    let mut settings = SupervisorySettings::default();
    if let Some(n) = at.horizon {
        settings.upper.horizon = n;
    }
    Ok(Supervisory::new(&config, &setup, settings)?)
}

/// P1 on Case 1 with its default settings, the slow EMPC's horizon overridden or not.
fn slow_controller(at: &Layers<'_>) -> Result<Dempc, BenchError> {
    let defaults = DempcSettings::default();
    let settings = DempcSettings {
        slow_horizon: at.horizon.unwrap_or(defaults.slow_horizon),
        ..defaults
    };
    Ok(Dempc::with_settings(&setup_of(at)?, settings)?)
}

/// The upper layer's call at `at.t` of a P2 closed loop (Case 1, through the FMU from
/// `at.t - RUN_LEAD_S`), with the controller's warm start.
fn upper_run_instance(at: &Layers<'_>, fmu: &Fmu) -> Result<BenchInstance, BenchError> {
    let mut p2 = upper_controller(at)?;
    let m = run_to(fmu, at, &mut p2)?;
    upper_call_instance(&p2, &m, "upper", Origin::Run)
}

/// The slow EMPC's call at `at.t` of a P1 closed loop (Case 1, through the FMU from
/// `at.t - RUN_LEAD_S`), with the controller's warm start.
fn slow_run_instance(at: &Layers<'_>, fmu: &Fmu) -> Result<BenchInstance, BenchError> {
    let mut p1 = slow_controller(at)?;
    let m = run_to(fmu, at, &mut p1)?;
    slow_call_instance(&p1, &m, "slow", Origin::Run)
}

/// `value` as JSON into `path`.
pub fn write_json(path: &Path, value: &impl Serialize) -> Result<(), BenchError> {
    let text = serde_json::to_string(value)?;
    std::fs::write(path, text).map_err(|source| BenchError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// The instances `args` asks for (all of [`DEFAULT_KINDS`] without `--kinds`), in the order
/// fast agents, `upper`, `slow`, `upper_cold`, `slow_cold`; our solves on `args.qp_path` (or
/// each controller's own).
pub fn collect_instances(
    args: &Args,
    plant: &Plant,
    scenario: &Scenario,
    realization: &Realization,
    t: f64,
    fmu_path: &Path,
) -> Result<Vec<BenchInstance>, BenchError> {
    let wanted = |k: &str| {
        if args.kinds.is_empty() {
            DEFAULT_KINDS.contains(&k)
        } else {
            args.kinds.iter().any(|w| w == k)
        }
    };
    let op = plant.nominal()?;
    let mut instances: Vec<BenchInstance> =
        fast_instances(plant, &op, scenario, realization, t, args.horizon)?
            .into_iter()
            .filter(|i| wanted(&i.kind))
            .collect();
    if !["upper", "slow", "upper_cold", "slow_cold"]
        .iter()
        .any(|k| wanted(k))
    {
        return Ok(on_qp_path(instances, args.qp_path));
    }
    let schedule = plan_day(
        plant,
        scenario,
        &ScheduleSettings::for_capacity(realization.capacity),
    )?;
    let at = Layers {
        plant,
        op: &op,
        scenario,
        realization,
        schedule: &schedule,
        t,
        horizon: args.horizon,
    };
    if wanted("upper") || wanted("slow") {
        let fmu = Fmu::open(fmu_path)?;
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
    Ok(on_qp_path(instances, args.qp_path))
}

/// `instances` with our solves on `qp_path`, or on the path of the controller each was taken
/// from when `None` (the closed loops ran on the controllers' own paths).
fn on_qp_path(mut instances: Vec<BenchInstance>, qp_path: Option<QpPath>) -> Vec<BenchInstance> {
    if let Some(p) = qp_path {
        for inst in &mut instances {
            inst.settings.qp_path = p;
        }
    }
    instances
}
