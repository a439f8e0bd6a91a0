//! The cooperative distributed economic MPC of section 4 (problem P1).
//!
//! One sequential slow EMPC ([`slow`], eqs. 10 and 11) samples every 60 s: it optimizes the slow
//! inputs `u_s` and, through the steady-state constraint (11c), references `u_f^s`, `x_f^s`
//! for the fast agents, and the temperature setpoint `y_sp,t`. Three iterative fast EMPCs
//! ([`fast`], eqs. 12 and 13) sample every 5 s on the fast subsystems of the decomposition
//! (Table 3). At each fast sample they iterate: every agent solves its problem in parallel given
//! the others' latest input and state sequences, then they exchange; they stop when every
//! agent's relative cost change is at most `psi` or after `c_max` iterations (section 4.2,
//! steps a to d).
//!
//! Exchange step. Plain Jacobi exchange (each agent adopts its new solution) can oscillate
//! between coupled agents; the paper damps it with the iteration bound (13h). The convex
//! combination of Stewart, Venkat, Rawlings et al. (each agent moves to
//! `w_j u_new + (1 - w_j) u_prev`, weights summing to one) is the other known cure.
//! [`Exchange`] selects it; the default is the paper's (13h) with plain adoption, and
//! `cargo test -p controllers dempc -- --nocapture` prints how both behave on the plant.

pub mod fast;
pub mod slow;

use plant_model::variables::INPUTS;
use plant_model::{Plant, NU, NW, NX, NZ};
use rayon::prelude::*;
use scenario::Scenario;
use serde::Serialize;

use crate::closed_loop::{Action, ControlError, Controller, Decision, Measurement};
use crate::prediction::{power_agent, rate_limits, PowerAgentSpec};
use crate::prediction::{PlantSubsystem, PowerObjective, PowerStage};
use crate::problems::{plant_indices, Setup};
use fast::{stage_bounds, FastObjective};
use mpc::problem::{Constraints, Ocp, ProblemError, Rk4, StageInput};
use mpc::{HessianOptions, Mode, NextCall, Plan, Sqp, SqpSettings, CONTROLLER_QP_TOL};
use slow::{slow_stage_params, SlowModel, SlowObjective, SLOW_DATA, Y_SP};

/// How the fast agents combine their new solution with the previous iterate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Exchange {
    /// Each agent adopts its new solution (Jacobi); convergence is helped by (13h).
    Jacobi,
    /// Each agent moves to `w u_new + (1 - w) u_prev` with `w = 1 / (number of agents)`.
    ConvexCombination,
}

/// Tuning of the DEMPC. Defaults: Table 4 (60 s / N 12 slow; 5 s / N 10, 12, 10 fast),
/// `c_max = 12`, `psi = 5 %`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DempcSettings {
    /// Slow sampling time, s.
    pub slow_dt: f64,
    /// Slow horizon.
    pub slow_horizon: usize,
    /// Fast sampling time, s.
    pub fast_dt: f64,
    /// Fast horizons, in the order of the decomposition's fast subsystems.
    pub fast_horizons: Vec<usize>,
    /// Iteration limit `c_max`.
    pub c_max: u32,
    /// Convergence threshold `psi` on every agent's relative cost change.
    pub psi: f64,
    /// Exchange step.
    pub exchange: Exchange,
    /// Slow EMPC weights: power 1/kW^2, comfort 1/K^2, profit h/CAD.
    pub slow_alpha: [f64; 3],
    /// Slow EMPC storage reference weights (C_soc, C_sot).
    pub slow_r_storage: [f64; 2],
    /// Slow EMPC regularization towards the day-ahead inputs, per squared input range.
    pub slow_r_u: f64,
    /// Slow rate limits per sample, fraction of each input's range.
    pub slow_rate_fraction: f64,
    /// Fast agents' power weight alpha_1, 1/kW^2.
    pub fast_alpha_1: f64,
    /// Fast agents' profit weight alpha_2, h/CAD.
    pub fast_alpha_2: f64,
    /// Fast agents' reference weights R_1 relative to squared typical magnitudes (states, inputs).
    pub fast_r_1: (f64, f64),
    /// Weight of the (13g) slack per squared input range, R_2.
    pub fast_r_2: f64,
    /// Half-width of the (13g) neighbourhood, fraction of each input's range.
    pub du_s_fraction: f64,
    /// Half-width of the (13h) iteration bound, fraction of each input's range.
    pub du_c_fraction: f64,
    /// Half-width of the (13i) prediction bound, fraction of each input's range.
    pub du_p_fraction: f64,
    /// Fast rate limits (13e) per sample, fraction of each input's range.
    pub fast_rate_fraction: f64,
    /// SQP iterations per fast solve (1 = real-time iteration).
    pub fast_sqp_iterations: usize,
    /// SQP iterations per slow solve (1 = real-time iteration).
    pub slow_sqp_iterations: usize,
}

impl Default for DempcSettings {
    fn default() -> Self {
        Self {
            slow_dt: 60.0,
            slow_horizon: 12,
            fast_dt: 5.0,
            fast_horizons: vec![10, 12, 10],
            c_max: 12,
            psi: 0.05,
            exchange: Exchange::ConvexCombination,
            slow_alpha: [1.0, 50.0, 1.0],
            slow_r_storage: [2000.0, 2000.0],
            slow_r_u: 0.01,
            slow_rate_fraction: 0.5,
            fast_alpha_1: 1.0,
            fast_alpha_2: 1.0,
            fast_r_1: (1e-2, 50.0),
            fast_r_2: 10.0,
            du_s_fraction: 0.05,
            du_c_fraction: 0.1,
            du_p_fraction: 0.2,
            fast_rate_fraction: 0.1,
            fast_sqp_iterations: 1,
            slow_sqp_iterations: 2,
        }
    }
}

/// z-gated input bounds of eq. (11f)/(13d) as lower and upper vectors: a unit that is off has
/// its inputs at zero ([`crate::supervisory::upper::input_bounds`], the one gating table).
pub fn gated_bounds(z: &[i32; NZ]) -> ([f64; NU], [f64; NU]) {
    let b = crate::supervisory::upper::input_bounds(z);
    (b.map(|r| r[0]), b.map(|r| r[1]))
}

/// The money terms of eq. (5) at time `t` (s since 00:00) on the baseline `y_b` (kW; the
/// day-ahead plan's `y_e^b`) with the instruction factor `xi` held: the instruction
/// `(1 + xi) y_b`, the scenario's prices, and the compensation `p_cm |xi| y_b`
/// (CAD/MWh * kW / 1000 = CAD/h). One construction for the slow and fast EMPCs, the
/// supervisory upper layer and the benchmark instances.
pub fn power_stage(scenario: &Scenario, y_b: f64, t: f64, xi: f64) -> PowerStage {
    let prices = &scenario.prices;
    PowerStage {
        p_target: (1.0 + xi) * y_b,
        p_se: prices.p_se(t),
        p_mg: prices.p_mg,
        p_pn: prices.p_pn(t),
        p_f: prices.p_f,
        c_cm: prices.p_cm(t) * xi.abs() * y_b / 1000.0,
    }
}

/// SQP settings of the DEMPC's agents: `iterations` SQP steps per call (one: real-time
/// iteration), step tolerance 1e-6, no curvature from the economic terms (they are nearly
/// linear in the decisions, and the slow model's implicit steady state has no exact second
/// derivatives), QPs at [`CONTROLLER_QP_TOL`].
pub fn agent_sqp_settings(iterations: usize) -> SqpSettings {
    SqpSettings {
        mode: if iterations <= 1 {
            Mode::RealTime
        } else {
            Mode::Converged
        },
        max_iter: iterations.max(1),
        tol_step: 1e-6,
        hessian: HessianOptions {
            economic_exact: false,
            ..HessianOptions::default()
        },
        qp_tol: CONTROLLER_QP_TOL,
        ..SqpSettings::default()
    }
}

/// [`agent_sqp_settings`] for the whole-plant problems (the slow EMPC and the supervisory upper
/// layer), which run alone: their stages are linearized and evaluated in parallel
/// ([`SqpSettings::parallel_stages`]).
pub fn whole_plant_sqp_settings(iterations: usize) -> SqpSettings {
    SqpSettings {
        parallel_stages: true,
        ..agent_sqp_settings(iterations)
    }
}

/// The slow EMPC's problem (eqs. 10 and 11) over the plant's `slow_states`: the model with the
/// other states at steady state (11c), the objective J1 to J4, all seven inputs and `y_sp,t` as
/// decisions (nominal bounds; the per-stage z gating and comfort band are set per solve), rate
/// limits (11g), and typical magnitudes at `op` (1 K for `y_sp,t`).
pub fn slow_ocp(
    plant: &Plant,
    op: &plant_model::OperatingPoint,
    slow_states: &[usize],
    settings: &DempcSettings,
) -> Result<Ocp<SlowModel, SlowObjective>, ProblemError> {
    let mag = plant.typical_magnitudes(op);
    let scale: [f64; NX] = std::array::from_fn(|i| mag[i]);
    let model = SlowModel::new(plant.clone(), slow_states.to_vec(), scale, settings.slow_dt);
    let pos = |i: usize| {
        slow_states
            .iter()
            .position(|&s| s == i)
            .ok_or_else(|| ProblemError::Invalid {
                what: "slow states",
                why: format!("state x{} is not slow", i + 1),
            })
    };
    let objective = SlowObjective {
        model: model.clone(),
        alpha_1: settings.slow_alpha[0],
        alpha_2: settings.slow_alpha[1],
        alpha_3: settings.slow_alpha[2],
        r_storage: settings.slow_r_storage,
        r_u: std::array::from_fn(|i| settings.slow_r_u / (range(i) * range(i))),
        storage_index: [pos(16)?, pos(18)?],
        t_br_index: pos(22)?,
    };
    let (band_lo, band_hi) = (10.0, 35.0);
    let mut u_min: Vec<f64> = INPUTS.iter().map(|v| v.min.min(0.0)).collect();
    let mut u_max: Vec<f64> = INPUTS.iter().map(|v| v.max).collect();
    u_min.push(band_lo);
    u_max.push(band_hi);
    let all: Vec<usize> = (0..NU).collect();
    let rate_limits = rate_limits(&all, settings.slow_rate_fraction);
    let constraints = Constraints {
        u_min,
        u_max,
        rate_limits,
        state_bounds: Vec::new(),
        slack_weight: 1e3,
    };
    let mut u_scale: Vec<f64> = (0..NU).map(|i| mag[NX + i]).collect();
    u_scale.push(1.0);
    let x_scale = slow_states.iter().map(|&i| mag[i]).collect();
    Ocp::new(model, objective, settings.slow_horizon, constraints)?.with_scaling(x_scale, u_scale)
}

/// The problem of a fast agent over plant `states` and `inputs` (eqs. 12 and 13b to 13g): the
/// power agent of [`power_agent`] with the (13g) slack term of [`FastObjective`].
fn fast_ocp(
    plant: &Plant,
    op: &plant_model::OperatingPoint,
    settings: &DempcSettings,
    states: &[usize],
    inputs: &[usize],
    horizon: usize,
) -> Result<Ocp<Rk4<PlantSubsystem>, FastObjective>, ProblemError> {
    let spec = PowerAgentSpec {
        states: states.to_vec(),
        inputs: inputs.to_vec(),
        dt: settings.fast_dt,
        horizon,
        alpha_1: settings.fast_alpha_1,
        alpha_2: settings.fast_alpha_2,
        r_x: settings.fast_r_1.0,
        r_u: settings.fast_r_1.1,
        rate_fraction: settings.fast_rate_fraction,
        substep_factor: 1,
    };
    let Ocp {
        dynamics,
        objective,
        horizon,
        constraints,
        x_scale,
        u_scale,
    } = power_agent(plant, op, &spec)?;
    let objective = FastObjective {
        power: objective,
        r_2: inputs
            .iter()
            .map(|&i| settings.fast_r_2 / (range(i) * range(i)))
            .collect(),
        du_s: inputs
            .iter()
            .map(|&i| {
                let w = settings.du_s_fraction * range(i);
                (-w, w)
            })
            .collect(),
    };
    Ocp::new(dynamics, objective, horizon, constraints)?.with_scaling(x_scale, u_scale)
}

fn range(i: usize) -> f64 {
    INPUTS[i].max - INPUTS[i].min
}

fn failed(message: impl Into<String>) -> ControlError {
    ControlError::Failed {
        controller: "P1".into(),
        message: message.into(),
    }
}

fn problem_error(what: &str) -> impl Fn(ProblemError) -> ControlError + '_ {
    move |e| failed(format!("{what}: {e}"))
}

/// One fast agent: its problem, its variables and its memory between samples.
struct FastAgent {
    name: String,
    sqp: Sqp<Rk4<PlantSubsystem>, FastObjective>,
    states: Vec<usize>,
    inputs: Vec<usize>,
    horizon: usize,
    du_c: Vec<f64>,
    du_p: Vec<f64>,
    /// The previous sample's final input plan (for 13i), `N` inputs.
    last_plan: Option<Vec<Vec<f64>>>,
    /// z at the previous sample.
    last_z: Option<[i32; NZ]>,
}

/// What the slow EMPC hands to the fast agents (held until its next sample).
#[derive(Debug, Clone, PartialEq)]
pub struct SlowDecision {
    /// Full input vector of the first stage (u_s applied; u_f^s as references).
    pub u: [f64; NU],
    /// Full state with the fast states at steady state (x_f^s), slow states measured.
    pub x: [f64; NX],
    /// y_sp,t of the first stage, degC.
    pub y_sp: f64,
    /// Planned P_sl of the first stage, kW.
    pub p_sl: f64,
}

/// The figures of a slow EMPC solve that the sample's [`Decision`] reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlowSolve {
    /// Solve time, s.
    pub solve_time: f64,
    /// The solve fell back to the shifted previous plan.
    pub fallback: bool,
    /// The plan's cost.
    pub cost: f64,
}

/// One fast agent's outcome of one coordination round (section 4.2, steps b to d): its new
/// trajectory after the exchange step, what the other agents receive.
#[derive(Debug, Clone, PartialEq)]
pub struct AgentRound {
    /// The agent's trajectory after the exchange step (its own states and inputs).
    pub plan: Plan,
    /// The solve's cost.
    pub cost: f64,
    /// The relative cost change is at most `psi` (step d).
    pub settled: bool,
    /// Solve time, s.
    pub solve_time: f64,
    /// The solve fell back to the shifted previous plan.
    pub fallback: bool,
}

/// The fast agents' iterate within one sample: every agent's latest trajectory and cost, and
/// the sample's running figures. Each agent's round reads the others' entries
/// ([`Dempc::agent_round`]) and its result is [`Iterate::record`]ed, in one process or in many.
#[derive(Debug, Clone, PartialEq)]
pub struct Iterate {
    /// Latest trajectory of every agent.
    pub plans: Vec<Plan>,
    /// Latest cost of every agent (NaN before the first round).
    pub costs: Vec<f64>,
    /// Solve time of every agent summed over the rounds, s.
    pub solve_times: Vec<f64>,
    /// Fallbacks of the rounds (solves that fell back, messages that came late).
    pub fallbacks: u32,
    /// Rounds run.
    pub rounds: u32,
}

impl Iterate {
    /// Takes agent `j`'s round.
    pub fn record(&mut self, j: usize, round: AgentRound) {
        self.costs[j] = round.cost;
        self.solve_times[j] += round.solve_time;
        if round.fallback {
            self.fallbacks += 1;
        }
        self.plans[j] = round.plan;
    }
}

/// Shape of a fast agent's trajectories: horizon, own states, own inputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AgentShape {
    /// Horizon N (N + 1 states, N inputs).
    pub horizon: usize,
    /// Own states.
    pub states: usize,
    /// Own inputs.
    pub inputs: usize,
}

/// The DEMPC controller (P1).
pub struct Dempc {
    settings: DempcSettings,
    setup: Setup,
    slow: Sqp<SlowModel, SlowObjective>,
    slow_guess: Vec<[f64; NX]>,
    slow_last: Option<(f64, SlowDecision)>,
    last_y_sp: f64,
    agents: Vec<FastAgent>,
    last_u: Option<[f64; NU]>,
    last_z: Option<[i32; NZ]>,
}

impl std::fmt::Debug for Dempc {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Dempc")
            .field("settings", &self.settings)
            .field(
                "agents",
                &self.agents.iter().map(|a| &a.name).collect::<Vec<_>>(),
            )
            .finish_non_exhaustive()
    }
}

impl Dempc {
    /// The DEMPC with the default settings.
    pub fn new(setup: &Setup) -> Result<Self, ControlError> {
        Self::with_settings(setup, DempcSettings::default())
    }

    /// The DEMPC with `settings`.
    pub fn with_settings(setup: &Setup, settings: DempcSettings) -> Result<Self, ControlError> {
        let plant: &Plant = &setup.plant;
        let op = plant
            .nominal()
            .map_err(|e| failed(format!("nominal point: {e}")))?;
        let d = &setup.decomposition;
        let slow_sub = d.slow_subsystem();
        let slow_states = plant_indices(d, &slow_sub.states, 'x');
        let fast_subs = d.fast_subsystems();
        if fast_subs.len() != settings.fast_horizons.len() {
            return Err(failed(format!(
                "{} fast subsystems but {} fast horizons",
                fast_subs.len(),
                settings.fast_horizons.len()
            )));
        }
        let ocp =
            slow_ocp(plant, &op, &slow_states, &settings).map_err(problem_error("slow EMPC"))?;
        let slow = Sqp::new(ocp, whole_plant_sqp_settings(settings.slow_sqp_iterations));

        // Fast agents.
        let mut agents = Vec::with_capacity(fast_subs.len());
        for (j, sub) in fast_subs.iter().enumerate() {
            let states = plant_indices(d, &sub.states, 'x');
            let inputs = plant_indices(d, &sub.inputs, 'u');
            let ocp = fast_ocp(
                plant,
                &op,
                &settings,
                &states,
                &inputs,
                settings.fast_horizons[j],
            )
            .map_err(problem_error(&sub.name))?;
            let sqp = Sqp::new(ocp, agent_sqp_settings(settings.fast_sqp_iterations));
            agents.push(FastAgent {
                name: sub.name.clone(),
                sqp,
                du_c: inputs
                    .iter()
                    .map(|&i| settings.du_c_fraction * range(i))
                    .collect(),
                du_p: inputs
                    .iter()
                    .map(|&i| settings.du_p_fraction * range(i))
                    .collect(),
                states,
                inputs,
                horizon: settings.fast_horizons[j],
                last_plan: None,
                last_z: None,
            });
        }
        Ok(Self {
            slow_guess: vec![op.x; settings.slow_horizon + 1],
            settings,
            setup: setup.clone(),
            slow,
            slow_last: None,
            last_y_sp: 22.0,
            agents,
            last_u: None,
            last_z: None,
        })
    }

    /// The settings.
    pub fn settings(&self) -> &DempcSettings {
        &self.settings
    }

    /// Prices and instruction at time `t` with the instruction factor `xi` held.
    fn power_stage(&self, t: f64, xi: f64) -> PowerStage {
        power_stage(
            &self.setup.scenario,
            self.setup.schedule.baseline_at(t),
            t,
            xi,
        )
    }

    /// The slow EMPC's solve call at `m` (eq. 11) and the fast-state guesses of its stages.
    fn slow_call(&self, m: &Measurement) -> (StageInput, Vec<[f64; NX]>) {
        let n = self.settings.slow_horizon;
        let dt = self.settings.slow_dt;
        let model_slow = self.slow.ocp().dynamics.slow().to_vec();
        let x0: Vec<f64> = model_slow.iter().map(|&i| m.x[i]).collect();
        let u_applied = self
            .last_u
            .unwrap_or_else(|| self.setup.schedule.inputs_at(m.t));
        let mut u_prev = u_applied.to_vec();
        u_prev.push(self.last_y_sp);
        // Fast-state guesses: the measurement for stage 0, the previous solve's shifted
        // steady states after.
        let mut guesses = Vec::with_capacity(n + 1);
        guesses.push(m.x);
        for k in 1..=n {
            guesses.push(self.slow_guess[(k + 1).min(n)]);
        }
        let mut params = Vec::with_capacity(n + 1);
        let mut lo = Vec::with_capacity(n);
        let mut hi = Vec::with_capacity(n);
        let mut bypass = Vec::with_capacity(n);
        let mut z_prev = self.last_z.unwrap_or_else(|| self.setup.schedule.z_at(m.t));
        for (k, guess) in guesses.iter().enumerate() {
            let t = m.t + k as f64 * dt;
            let z = self.setup.schedule.z_at(t);
            let w: [f64; NW] = if k == 0 {
                m.w
            } else {
                self.setup.realization.disturbance(t)
            };
            let u_plan = self.setup.schedule.inputs_at(t);
            let mut data = [0.0; SLOW_DATA];
            data[..6].copy_from_slice(&self.power_stage(t, m.xi).money());
            data[6] = self.setup.schedule.soc_ref_at(t);
            data[7] = self.setup.schedule.sot_ref_at(t);
            data[8..].copy_from_slice(&u_plan);
            params.push(slow_stage_params(guess, &z, &w, &data));
            if k < n {
                let (l, h) = gated_bounds(&z);
                let [b_lo, b_hi] = self.setup.scenario.comfort.band(t);
                let mut l = l.to_vec();
                let mut h = h.to_vec();
                l.push(b_lo);
                h.push(b_hi);
                lo.push(l);
                hi.push(h);
                bypass.push(z != z_prev);
                z_prev = z;
            }
        }
        let mut input = StageInput::new(x0, u_prev, params);
        input.u_min = Some(lo);
        input.u_max = Some(hi);
        input.bypass_rate = bypass;
        (input, guesses)
    }

    /// The slow EMPC's solver (its problem and settings).
    pub fn slow_solver(&self) -> &Sqp<SlowModel, SlowObjective> {
        &self.slow
    }

    /// The slow EMPC's solve call at `m` as the next [`Controller::act`] would make it (if a
    /// slow sample is due then), with the solver's warm start, without solving: one call of a
    /// closed loop, for handing to another solver (`ies bench`).
    pub fn next_slow_call(&self, m: &Measurement) -> Result<NextCall, ControlError> {
        let (input, _) = self.slow_call(m);
        let warm_start = self
            .slow
            .warm_start(&input)
            .map_err(problem_error("slow EMPC"))?;
        Ok(NextCall { input, warm_start })
    }

    /// The slow EMPC at a slow sample (eq. 11).
    fn solve_slow(&mut self, m: &Measurement) -> Result<(SlowDecision, SlowSolve), ControlError> {
        let n = self.settings.slow_horizon;
        let (input, guesses) = self.slow_call(m);
        let report = self
            .slow
            .solve(&input)
            .map_err(problem_error("slow EMPC"))?;
        let solve = SlowSolve {
            solve_time: report.stats.total_time,
            fallback: report.is_fallback(),
            cost: report.plan.cost,
        };
        let model = &self.slow.ocp().dynamics;
        // Steady states along the plan: references now, guesses for the next solve.
        for (k, (p, guess)) in input.params.iter().zip(&guesses).take(n).enumerate() {
            let (z, w) = SlowModel::modes(p);
            let u: [f64; NU] = std::array::from_fn(|i| report.plan.u[k][i]);
            if let Some((x, _)) = model.steady_state(&report.plan.x[k], &u, &z, &w, guess) {
                self.slow_guess[k] = x;
            }
        }
        self.slow_guess[n] = self.slow_guess[n - 1];
        let u0: [f64; NU] = std::array::from_fn(|i| report.plan.u[0][i]);
        let y = model
            .outputs(&report.plan.x[0], &report.plan.u[0], &input.params[0])
            .unwrap_or([f64::NAN; 2]);
        let y_sp = report.plan.u[0][Y_SP];
        self.last_y_sp = y_sp;
        let mut x = self.slow_guess[0];
        for &i in model.slow() {
            x[i] = m.x[i];
        }
        Ok((
            SlowDecision {
                u: u0,
                x,
                y_sp,
                p_sl: y[0],
            },
            solve,
        ))
    }

    /// Builds agent `j`'s stage input from the others' current trajectories.
    #[allow(clippy::too_many_arguments)]
    fn fast_input(
        &self,
        j: usize,
        m: &Measurement,
        slow: &SlowDecision,
        plans: &[Plan],
        iteration: usize,
    ) -> Result<StageInput, ControlError> {
        let a = &self.agents[j];
        let n = a.horizon;
        let dt = self.settings.fast_dt;
        let model = &a.sqp.ocp().objective.power.model;
        let x_ref = model.own_states(&slow.x);
        let u_ref = model.own_inputs(&slow.u);
        let mut params = Vec::with_capacity(n + 1);
        let mut lo = Vec::with_capacity(n);
        let mut hi = Vec::with_capacity(n);
        let mut bypass = Vec::with_capacity(n);
        let mut z_prev = self.last_z.unwrap_or_else(|| self.setup.schedule.z_at(m.t));
        for k in 0..=n {
            let t = m.t + k as f64 * dt;
            let z = self.setup.schedule.z_at(t);
            let w: [f64; NW] = if k == 0 {
                m.w
            } else {
                self.setup.realization.disturbance(t)
            };
            // Held slow variables, then the other agents' latest trajectories (cut off or
            // extended by zero-order extrapolation to this agent's horizon).
            let mut x = slow.x;
            let mut u = slow.u;
            for (l, other) in self.agents.iter().enumerate() {
                if l == j {
                    continue;
                }
                let plan = &plans[l];
                let kx = k.min(plan.x.len() - 1);
                let ku = k.min(plan.u.len() - 1);
                for (s, &i) in other.states.iter().enumerate() {
                    x[i] = if k == 0 { m.x[i] } else { plan.x[kx][s] };
                }
                for (s, &i) in other.inputs.iter().enumerate() {
                    u[i] = plan.u[ku][s];
                }
            }
            let extra = PowerObjective::stage_data(&self.power_stage(t, m.xi), &x_ref, &u_ref);
            params.push(
                model
                    .stage_params(&x, &u, &z, &w, &extra)
                    .map_err(problem_error(&a.name))?,
            );
            if k < n {
                let (gl, gh) = gated_bounds(&z);
                let pl: Vec<f64> = a.inputs.iter().map(|&i| gl[i]).collect();
                let ph: Vec<f64> = a.inputs.iter().map(|&i| gh[i]).collect();
                let same_z = a.last_z.is_none_or(|zl| zl == z);
                let prediction = a
                    .last_plan
                    .as_ref()
                    .filter(|_| same_z)
                    .map(|p| p[(k + 1).min(p.len() - 1)].as_slice());
                let prev_iter = (iteration > 0).then(|| plans[j].u[k].as_slice());
                let (l, h) = stage_bounds((&pl, &ph), prev_iter, prediction, &a.du_c, &a.du_p);
                lo.push(l);
                hi.push(h);
                bypass.push(z != z_prev);
                z_prev = z;
            }
        }
        let x0 = model.own_states(&m.x);
        let u_prev = model.own_inputs(&self.last_u.unwrap_or(slow.u));
        let mut input = StageInput::new(x0, u_prev, params);
        input.u_min = Some(lo);
        input.u_max = Some(hi);
        input.bypass_rate = bypass;
        Ok(input)
    }

    /// The agents' initial trajectories of a sample: their shifted previous plans, or the
    /// slow EMPC's references held over the horizon.
    fn initial_plans(&self, m: &Measurement, slow: &SlowDecision) -> Vec<Plan> {
        self.agents
            .iter()
            .map(|a| {
                let n = a.horizon;
                let own_x: Vec<f64> = a.states.iter().map(|&i| m.x[i]).collect();
                let u: Vec<Vec<f64>> = match &a.last_plan {
                    Some(p) => (0..n)
                        .map(|k| p[(k + 1).min(p.len() - 1)].clone())
                        .collect(),
                    None => vec![a.inputs.iter().map(|&i| slow.u[i]).collect(); n],
                };
                let x_ref: Vec<f64> = a.states.iter().map(|&i| slow.x[i]).collect();
                let mut x = vec![x_ref; n + 1];
                x[0] = own_x;
                Plan {
                    x,
                    u,
                    slack: Vec::new(),
                    cost: f64::NAN,
                    defect: 0.0,
                }
            })
            .collect()
    }
}

/// The steps of one sample, public so that each agent can run alone (one federate per agent,
/// `federation`) with the same code as [`Controller::act`], which chains them in one process:
/// [`Dempc::slow_sample`] (or [`Dempc::hold_slow`] with the slow EMPC's decision received),
/// [`Dempc::start_iterate`], rounds of [`Dempc::agent_round`] recorded into the [`Iterate`]
/// until [`converged`] or `c_max`, and [`Dempc::finish_sample`].
impl Dempc {
    /// Whether the slow EMPC samples at `t` (every `slow_dt`, and at the first call).
    pub fn slow_due(&self, t: f64) -> bool {
        match &self.slow_last {
            None => true,
            Some((t_last, _)) => t - t_last >= self.settings.slow_dt - 1e-6,
        }
    }

    /// The slow EMPC's step at `m`: solves and holds its decision if it is due
    /// ([`Dempc::slow_due`]); `None` when it is not.
    pub fn slow_sample(&mut self, m: &Measurement) -> Result<Option<SlowSolve>, ControlError> {
        if !self.slow_due(m.t) {
            return Ok(None);
        }
        let (decision, solve) = self.solve_slow(m)?;
        self.slow_last = Some((m.t, decision));
        Ok(Some(solve))
    }

    /// Holds the slow EMPC's decision taken at `t` (received from the slow EMPC's own process).
    pub fn hold_slow(&mut self, t: f64, decision: SlowDecision) {
        self.slow_last = Some((t, decision));
    }

    /// The slow EMPC's decision held now.
    pub fn held_slow(&self) -> Result<SlowDecision, ControlError> {
        match &self.slow_last {
            Some((_, s)) => Ok(s.clone()),
            None => Err(failed("no slow EMPC decision")),
        }
    }

    /// The action applied over the last interval (`u_prev` of the next solves), as
    /// [`Dempc::finish_sample`] records it; a process that does not finish samples itself
    /// (the slow EMPC's) takes it from the plant.
    pub fn record_applied(&mut self, action: &Action) {
        self.last_u = Some(action.u);
        self.last_z = Some(action.z);
    }

    /// Names of the fast agents, in the decomposition's order.
    pub fn agent_names(&self) -> Vec<String> {
        self.agents.iter().map(|a| a.name.clone()).collect()
    }

    /// Shape of fast agent `j`'s trajectories.
    pub fn agent_shape(&self, j: usize) -> AgentShape {
        let a = &self.agents[j];
        AgentShape {
            horizon: a.horizon,
            states: a.states.len(),
            inputs: a.inputs.len(),
        }
    }

    /// The iterate at the start of a sample: every agent's shifted previous plan (or the slow
    /// EMPC's references held), no costs yet.
    pub fn start_iterate(&self, m: &Measurement, slow: &SlowDecision) -> Iterate {
        let n = self.agents.len();
        Iterate {
            plans: self.initial_plans(m, slow),
            costs: vec![f64::NAN; n],
            solve_times: vec![0.0; n],
            fallbacks: 0,
            rounds: 0,
        }
    }

    /// Agent `j`'s round `c` alone: its problem from the others' trajectories in `it`, its
    /// solve and the exchange step.
    pub fn agent_round(
        &mut self,
        j: usize,
        m: &Measurement,
        slow: &SlowDecision,
        it: &Iterate,
        c: usize,
    ) -> Result<AgentRound, ControlError> {
        let input = self.fast_input(j, m, slow, &it.plans, c)?;
        let report = self.agents[j].solve_round(&input, c);
        self.absorb(j, report, it, c)
    }

    /// Step (d) and the exchange step on agent `j`'s solve of round `c`.
    fn absorb(
        &self,
        j: usize,
        report: Result<mpc::SolveReport, ProblemError>,
        it: &Iterate,
        c: usize,
    ) -> Result<AgentRound, ControlError> {
        let r = report.map_err(problem_error(&self.agents[j].name))?;
        let cost = r.plan.cost;
        // Relative change of (d); costs near zero (profit balancing the tracking terms) are
        // compared against a floor of one cost unit.
        let change = (cost - it.costs[j]).abs() / it.costs[j].abs().max(1.0);
        let settled = !(change.is_nan() || change > self.settings.psi);
        let (solve_time, fallback) = (r.stats.total_time, r.is_fallback());
        let prev = &it.plans[j];
        let plan = match self.settings.exchange {
            Exchange::ConvexCombination if c > 0 => {
                let wgt = 1.0 / self.agents.len() as f64;
                let mut p = r.plan;
                for (k, u) in p.u.iter_mut().enumerate() {
                    for (s, v) in u.iter_mut().enumerate() {
                        *v = wgt * *v + (1.0 - wgt) * prev.u[k][s];
                    }
                }
                for (k, x) in p.x.iter_mut().enumerate() {
                    for (s, v) in x.iter_mut().enumerate() {
                        *v = wgt * *v + (1.0 - wgt) * prev.x[k][s];
                    }
                }
                p
            }
            _ => r.plan,
        };
        Ok(AgentRound {
            plan,
            cost,
            settled,
            solve_time,
            fallback,
        })
    }

    /// The sample's action from the slow EMPC's held decision and the agents' final
    /// trajectories, and the sample's [`Decision`]; records what the next sample starts from.
    pub fn finish_sample(
        &mut self,
        m: &Measurement,
        slow: &SlowDecision,
        slow_solve: Option<SlowSolve>,
        it: Iterate,
    ) -> (Action, Decision) {
        let mut decision = Decision::default();
        if let Some(s) = slow_solve {
            decision.solve_times.push(("slow".into(), s.solve_time));
            if s.fallback {
                decision.fallbacks += 1;
            }
            decision.metrics.push(("slow cost".into(), s.cost));
        }
        decision.fallbacks += it.fallbacks;
        let z = self.setup.schedule.z_at(m.t);
        let mut u = slow.u;
        for (a, plan) in self.agents.iter_mut().zip(&it.plans) {
            for (s, &i) in a.inputs.iter().enumerate() {
                u[i] = plan.u[0][s];
            }
            a.last_plan = Some(plan.u.clone());
            a.last_z = Some(z);
        }
        // Every input inside this step's gated bounds: u_s may come from a slow sample before a
        // unit switched, and the QP's interior-point solution sits within rounding of a bound
        // (a unit that is off must see exactly zero flow).
        let (gl, gh) = gated_bounds(&z);
        for i in 0..NU {
            u[i] = u[i].clamp(gl[i], gh[i]);
        }
        let action = Action { u, z };
        self.record_applied(&action);
        decision.iterations = it.rounds;
        for (j, a) in self.agents.iter().enumerate() {
            decision
                .solve_times
                .push((a.name.clone(), it.solve_times[j]));
            decision
                .metrics
                .push((format!("{} cost", a.name), it.costs[j]));
        }
        decision.metrics.push(("y_sp degC".into(), slow.y_sp));
        decision.metrics.push(("slow P_sl kW".into(), slow.p_sl));
        (action, decision)
    }
}

/// Whether the agents stop after round `c` (step d): every agent settled, from the second
/// round on.
pub fn converged(c: usize, mut settled: impl Iterator<Item = bool>) -> bool {
    c > 0 && settled.all(|s| s)
}

impl FastAgent {
    /// The agent's solve of round `c` (a repeated sample after the first round).
    fn solve_round(
        &mut self,
        input: &StageInput,
        c: usize,
    ) -> Result<mpc::SolveReport, ProblemError> {
        if c > 0 {
            self.sqp.repeat_sample();
        }
        self.sqp.solve(input)
    }
}

impl Controller for Dempc {
    fn name(&self) -> &str {
        "P1"
    }

    fn act(&mut self, m: &Measurement) -> Result<(Action, Decision), ControlError> {
        let slow_solve = self.slow_sample(m)?;
        let slow = self.held_slow()?;
        // The iterations of section 4.2, steps (a) to (d): the agents' rounds side by side.
        let mut it = self.start_iterate(m, &slow);
        for c in 0..self.settings.c_max as usize {
            let inputs = (0..self.agents.len())
                .map(|j| self.fast_input(j, m, &slow, &it.plans, c))
                .collect::<Result<Vec<_>, _>>()?;
            let reports: Vec<_> = self
                .agents
                .par_iter_mut()
                .zip(inputs.par_iter())
                .map(|(a, input)| a.solve_round(input, c))
                .collect();
            it.rounds += 1;
            let rounds = reports
                .into_iter()
                .enumerate()
                .map(|(j, r)| self.absorb(j, r, &it, c))
                .collect::<Result<Vec<_>, _>>()?;
            let done = converged(c, rounds.iter().map(|r| r.settled));
            for (j, r) in rounds.into_iter().enumerate() {
                it.record(j, r);
            }
            if done {
                break;
            }
        }
        Ok(self.finish_sample(m, &slow, slow_solve, it))
    }
}

#[cfg(test)]
mod tests;
