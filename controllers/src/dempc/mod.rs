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
//! Two variants, both with the (13h) iteration bound and the soft state bounds (11h, 13f):
//!
//! - `P1` ([`DempcSettings::default`], the project's default): a convex combination in the
//!   manner of Stewart, Venkat, Rawlings et al. as the exchange step (each agent moves to
//!   `w_j u_new + (1 - w_j) u_prev`, weights summing to one), the weights following the
//!   agents' moves of the round ([`Exchange::WeightedByMove`]: an agent alone in moving takes
//!   its whole step, where equal weights passed a third of it on and kept the others' costs
//!   changing for rounds), one SQP step (a QP) per agent and iteration, two SQP steps per slow
//!   sample, and an absolute termination test ([`Termination::Absolute`], from the second
//!   iteration on).
//! - `P1-paper` ([`DempcSettings::paper`]): section 4.2 as written: plain exchange of the newly
//!   optimized sequences (Jacobi), each agent's NLP solved to convergence at every iteration,
//!   and the paper's signed test ([`Termination::PaperSigned`], or `c_max`).
//!
//! Plain Jacobi exchange can oscillate between coupled agents; the paper damps it with (13h),
//! the convex combination is the other known cure. `cargo test -p controllers dempc --
//! --nocapture` prints how both behave on the plant.

mod call;
mod exchange;
pub mod fast;
pub mod settings;
pub mod slow;
mod steady_cache;
pub mod steps;
pub mod trace;

use decomposition::NodeKind;
use plant_model::{Plant, NU, NX, NZ};
use rayon::prelude::*;

use crate::closed_loop::{
    Action, ControlError, Controller, Decision, Measurement, QP_FALLBACKS_METRIC, SLOW_AGENT,
};
use crate::prediction::{EconomicData, PlantSubsystem, PowerObjective, PowerStage};
use crate::shared::{gated_bounds, input_range, plant_indices, power_stage, Setup};
use call::{stages, CallBuilder, Stage};
use fast::{fast_ocp, fast_sqp_settings, fast_subsystems};
use fast::{stage_bounds, FastObjective};
use mpc::problem::{ProblemError, StageInput};
use mpc::Rk4;
use mpc::{NextCall, Plan, QpPath, Sqp};
pub use settings::{DempcSettings, Exchange, Termination, PAPER_SQP_MAX_ITER};
use slow::{slow_ocp, slow_sqp_settings};
use slow::{slow_stage_params, SlowModel, SlowObjective, Y_SP};
pub use steps::{converged, AgentRound, AgentShape, Iterate, SlowDecision, SlowSolve};
pub use trace::{AgentTrace, RoundTrace};

fn failed(message: impl Into<String>) -> ControlError {
    ControlError::Failed {
        controller: "P1".into(),
        message: message.into(),
    }
}

fn problem_error(what: &str) -> impl Fn(ProblemError) -> ControlError + '_ {
    move |e| ControlError::step("P1", what, e)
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
        settings
            .validate()
            .map_err(|e| ControlError::step("P1", "settings", e))?;
        let plant: &Plant = &setup.plant;
        let op = plant
            .nominal()
            .map_err(|e| ControlError::step("P1", "nominal point", e))?;
        let d = &setup.decomposition;
        let slow_states = plant_indices(d, &d.slow_subsystem().states, NodeKind::State);
        let ocp =
            slow_ocp(plant, &op, &slow_states, &settings).map_err(problem_error("slow EMPC"))?;
        let slow = Sqp::new(ocp, slow_sqp_settings(&settings))
            .map_err(|e| problem_error("slow EMPC")(e.into()))?;

        // Fast agents.
        let subs = fast_subsystems(d, &settings).map_err(problem_error("fast agents"))?;
        let mut agents = Vec::with_capacity(subs.len());
        for sub in subs {
            let ocp = fast_ocp(plant, &op, &settings, &sub).map_err(problem_error(&sub.name))?;
            let sqp = Sqp::new(ocp, fast_sqp_settings(&settings))
                .map_err(|e| problem_error(&sub.name)(e.into()))?;
            agents.push(FastAgent {
                sqp,
                du_c: sub
                    .inputs
                    .iter()
                    .map(|&i| settings.du_c_fraction * input_range(i))
                    .collect(),
                du_p: sub
                    .inputs
                    .iter()
                    .map(|&i| settings.du_p_fraction * input_range(i))
                    .collect(),
                name: sub.name,
                states: sub.states,
                inputs: sub.inputs,
                horizon: sub.horizon,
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

    /// Prices and instruction at time `t` under the predicted instruction factor `xi`.
    fn power_stage(&self, t: f64, xi: f64) -> PowerStage {
        power_stage(
            &self.setup.scenario,
            self.setup.schedule.baseline_at(t),
            t,
            xi,
        )
    }

    /// A solve call of `n` input stages at `m`, after the integer inputs last applied (the
    /// plan's at `m.t` before the first action).
    fn new_call(&self, m: &Measurement, n: usize) -> CallBuilder {
        CallBuilder::new(
            n,
            self.last_z.unwrap_or_else(|| self.setup.schedule.z_at(m.t)),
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
        let mut call = self.new_call(m, n);
        for (stage, guess) in stages(&self.setup, m, n, dt).zip(&guesses) {
            let Stage { k, t, z, w, xi } = stage;
            let data = EconomicData {
                stage: self.power_stage(t, xi),
                soc_ref: self.setup.schedule.soc_ref_at(t),
                sot_ref: self.setup.schedule.sot_ref_at(t),
                u_day: self.setup.schedule.inputs_at(t),
            };
            call.params(slow_stage_params(guess, &z, &w, &data.pack()));
            if k < n {
                let (l, h) = gated_bounds(&z);
                let [b_lo, b_hi] = self.setup.scenario.comfort.band(t);
                let mut l = l.to_vec();
                let mut h = h.to_vec();
                l.push(b_lo);
                h.push(b_hi);
                call.bounds(z, l, h);
            }
        }
        (call.finish(x0, u_prev), guesses)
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
            qp_fallbacks: report.stats.qp_fallbacks as u32,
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

    /// Builds agent `j`'s stage input from the others' current trajectories in `it`.
    fn fast_input(
        &self,
        j: usize,
        m: &Measurement,
        slow: &SlowDecision,
        it: &Iterate,
        iteration: usize,
    ) -> Result<StageInput, ControlError> {
        let plans = &it.plans;
        let a = &self.agents[j];
        let n = a.horizon;
        let dt = self.settings.fast_dt;
        let model = &a.sqp.ocp().objective.power.model;
        let x_ref = model.own_states(&slow.x);
        let u_ref = model.own_inputs(&slow.u);
        let mut call = self.new_call(m, n);
        for Stage { k, t, z, w, xi } in stages(&self.setup, m, n, dt) {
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
            let extra = PowerObjective::stage_data(&self.power_stage(t, xi), &x_ref, &u_ref);
            call.params(
                model
                    .stage_params_with_pv(&x, &u, &z, &w, it.pv_power[k], &extra)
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
                call.bounds(z, l, h);
            }
        }
        let x0 = model.own_states(&m.x);
        let u_prev = model.own_inputs(&self.last_u.unwrap_or(slow.u));
        Ok(call.finish(x0, u_prev))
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
/// ([`Dempc::record_round`]) until [`converged`] or `c_max`, and [`Dempc::finish_sample`].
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
        let longest = self.agents.iter().map(|a| a.horizon).max().unwrap_or(0);
        let plant = &self.setup.plant;
        Iterate {
            plans: self.initial_plans(m, slow),
            pv_power: stages(&self.setup, m, longest, self.settings.fast_dt)
                .map(|s| plant.pv_power(&s.w))
                .collect(),
            costs: vec![f64::NAN; n],
            solve_times: vec![0.0; n],
            fallbacks: 0,
            qp_fallbacks: 0,
            rounds: 0,
        }
    }

    /// Agent `j`'s round `c` alone: its problem from the others' trajectories in `it`, its
    /// solve and step (d); the exchange step follows with every agent's round,
    /// [`Dempc::record_round`].
    pub fn agent_round(
        &mut self,
        j: usize,
        m: &Measurement,
        slow: &SlowDecision,
        it: &Iterate,
        c: usize,
    ) -> Result<AgentRound, ControlError> {
        let input = self.fast_input(j, m, slow, it, c)?;
        let report = self.agents[j].solve_round(&input, c);
        self.absorb(j, report, it)
    }

    /// Step (d) on agent `j`'s solve of a round.
    fn absorb(
        &self,
        j: usize,
        report: Result<mpc::SolveReport, ProblemError>,
        it: &Iterate,
    ) -> Result<AgentRound, ControlError> {
        let r = report.map_err(problem_error(&self.agents[j].name))?;
        let cost = r.plan.cost;
        // Step (d).
        let settled = self
            .settings
            .termination
            .settled(it.costs[j], cost, self.settings.psi);
        let (solve_time, fallback) = (r.stats.total_time, r.is_fallback());
        let qp_fallbacks = r.stats.qp_fallbacks as u32;
        Ok(AgentRound {
            plan: r.plan,
            cost,
            settled,
            solve_time,
            fallback,
            qp_fallbacks,
        })
    }

    /// Records round `c` of every agent into `it` with the exchange step (`None`: an agent's
    /// round did not arrive; its trajectory stays and the round counts as a fallback), the same
    /// in one process and in each federate. Returns the weights the agents' new solutions had.
    pub fn record_round(
        &self,
        it: &mut Iterate,
        c: usize,
        rounds: Vec<Option<AgentRound>>,
    ) -> Vec<f64> {
        let moves: Vec<Option<f64>> = rounds
            .iter()
            .enumerate()
            .map(|(j, r)| {
                let r = r.as_ref()?;
                Some(exchange::input_move(
                    &it.plans[j],
                    &r.plan,
                    &self.agents[j].du_c,
                ))
            })
            .collect();
        let weights = exchange::weights(self.settings.exchange, c, &moves);
        for (j, r) in rounds.into_iter().enumerate() {
            match r {
                Some(r) => {
                    let plan = exchange::combined(&it.plans[j], r.plan, weights[j]);
                    it.record(j, AgentRound { plan, ..r });
                }
                None => it.fallbacks += 1,
            }
        }
        weights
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
        let mut qp_fallbacks = it.qp_fallbacks;
        if let Some(s) = slow_solve {
            decision.solve_times.push((SLOW_AGENT.into(), s.solve_time));
            if s.fallback {
                decision.fallbacks += 1;
            }
            decision.metrics.push(("slow cost".into(), s.cost));
            qp_fallbacks += s.qp_fallbacks;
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
        // The QPs the condensed path sent to clarabel this sample (the slow EMPC's, if it
        // sampled, and every round's of every agent), in one process or in many.
        if self.settings.qp_path == QpPath::Condensed {
            decision
                .metrics
                .push((QP_FALLBACKS_METRIC.into(), f64::from(qp_fallbacks)));
        }
        (action, decision)
    }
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
        &self.settings.name
    }

    fn act(&mut self, m: &Measurement) -> Result<(Action, Decision), ControlError> {
        self.act_traced(m, &mut |_| {})
    }
}

impl Dempc {
    /// [`Controller::act`], handing every coordination round's figures to `trace` (after the
    /// round's exchange, before the next round starts).
    ///
    /// # Errors
    /// As [`Controller::act`].
    pub fn act_traced(
        &mut self,
        m: &Measurement,
        trace: &mut dyn FnMut(RoundTrace<'_>),
    ) -> Result<(Action, Decision), ControlError> {
        let slow_solve = self.slow_sample(m)?;
        let slow = self.held_slow()?;
        // The iterations of section 4.2, steps (a) to (d): the agents' rounds side by side.
        let mut it = self.start_iterate(m, &slow);
        for c in 0..self.settings.c_max as usize {
            let inputs = (0..self.agents.len())
                .map(|j| self.fast_input(j, m, &slow, &it, c))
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
                .map(|(j, r)| self.absorb(j, r, &it))
                .collect::<Result<Vec<_>, _>>()?;
            let done = converged(c, rounds.iter().map(|r| r.settled));
            let mut agents: Vec<AgentTrace> = rounds
                .iter()
                .enumerate()
                .map(|(j, r)| {
                    let before = (&it.plans[j], it.costs[j]);
                    trace::agent(self.settings.termination, before, r, &self.agents[j].du_c)
                })
                .collect();
            let weights = self.record_round(&mut it, c, rounds.into_iter().map(Some).collect());
            for (a, w) in agents.iter_mut().zip(weights) {
                a.exchanged = a.step * w;
            }
            trace(RoundTrace {
                t: m.t,
                round: c,
                agents: &agents,
                last: done || c + 1 == self.settings.c_max as usize,
            });
            if done {
                break;
            }
        }
        Ok(self.finish_sample(m, &slow, slow_solve, it))
    }
}

#[cfg(test)]
mod jacobian_tests;
#[cfg(test)]
mod tests;
