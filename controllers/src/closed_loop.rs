//! The interface between the closed-loop master (the harness) and every controller of the
//! project (P1 to P4, and the open-loop day-ahead plan).
//!
//! A controller sees only what a real one would: the measured states and outputs the FMU
//! publishes, the measured disturbances and the grid's instruction at the current time, and the
//! forecasts it was built with. It never reaches into the plant.

use plant_model::{Integrator, ModelError, Plant, NU, NW, NX, NY, NZ};
use scenario::Realization;
use serde::Serialize;

use schedule::Schedule;

/// What the master measures at a communication point and hands to the controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// Time since 00:00 of the scenario day, s.
    pub t: f64,
    /// Measured states x1..x23 (FMU outputs).
    pub x: [f64; NX],
    /// Measured outputs y = [P_sl kW, t_br degC].
    pub y: [f64; NY],
    /// Measured disturbances w = [t_a, S_ra, P_d, Q_o] at `t`.
    pub w: [f64; NW],
    /// The grid's real-time regulation factor xi at `t`.
    pub xi: f64,
}

impl Measurement {
    /// What a predictor of w and xi starts from ([`scenario::Predictor`]).
    pub fn now(&self) -> scenario::Now {
        scenario::Now {
            t: self.t,
            w: self.w,
            xi: self.xi,
        }
    }
}

/// What the controller applies until the next communication point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Action {
    /// Continuous inputs u = [G_ff, G_fm, G_ab, N_ec, G_ec, G_stu, P_bar].
    pub u: [f64; NU],
    /// Integer inputs z = [z_fc, z_ma, z_ec, z_st].
    pub z: [i32; NZ],
}

/// Per-call facts a controller reports (for the iteration and solve-time statistics).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Decision {
    /// Iterations of the cooperating agents at this call (0 when the controller does not
    /// iterate).
    pub iterations: u32,
    /// Solve time per agent that ran at this call, s, with the agent's name.
    pub solve_times: Vec<(String, f64)>,
    /// Agents that fell back to their shifted previous plan at this call.
    pub fallbacks: u32,
    /// Named scalar facts of this call, stable per controller: agents' costs, the upper
    /// layer's planned P_sl, lower layers' tracking errors, ... (units in the name).
    pub metrics: Vec<(String, f64)>,
}

/// Name of P1's slow EMPC in [`Decision::solve_times`].
pub const SLOW_AGENT: &str = "slow";
/// Name of the supervisory upper layer of P2 to P4 in [`Decision::solve_times`].
pub const UPPER_AGENT: &str = "upper";
/// The [`Decision::metrics`] entry under which the supervisory controllers report their upper
/// layer's planned P_sl at the current sample, kW.
pub const UPPER_PLAN_METRIC: &str = "upper P_sl plan kW";
/// The [`Decision::metrics`] entry with the SQP iterations of the supervisory upper layer's
/// solve at this call (0 when it did not solve).
pub const UPPER_ITERATIONS_METRIC: &str = "upper sqp_iterations";
/// The [`Decision::metrics`] entry that is 1 when the supervisory upper layer solved at this
/// call and converged to its tolerance, 0 otherwise (not due, iteration limit, stalled or
/// fallback).
pub const UPPER_CONVERGED_METRIC: &str = "upper converged";

/// The [`Decision::metrics`] entry with the QPs of this call, over every MPC of the controller,
/// that the engine's condensed path did not solve and sent to clarabel. Reported by the
/// controllers' own [`Controller::act`] when an MPC of theirs is on the condensed path (absent
/// on the sparse path, so that its CSV columns stay those of the federation, whose public steps
/// do not report it).
pub const QP_FALLBACKS_METRIC: &str = "qp_fallbacks";

/// Whether `agent` (a name in [`Decision::solve_times`]) plans at the slow sample: P1's slow
/// EMPC and the supervisory upper layer.
pub fn plans_at_slow_sample(agent: &str) -> bool {
    agent == SLOW_AGENT || agent == UPPER_AGENT
}

/// Errors a controller may return; the master records them and stops the run.
#[derive(Debug, thiserror::Error)]
pub enum ControlError {
    /// The controller cannot act on this measurement.
    #[error("{controller}: {message}")]
    Failed {
        /// Controller name.
        controller: String,
        /// What went wrong.
        message: String,
    },
    /// A step of the controller failed; the cause is kept as the error's source.
    #[error("{controller}: {step}: {source}")]
    Step {
        /// Controller name.
        controller: String,
        /// The step that failed (which problem, which solve).
        step: String,
        /// The cause.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// The in-process plant could not be stepped ([`run_on_plant`]).
    #[error("plant model at t = {t} s: {source}")]
    Plant {
        /// Time of the failed step, s.
        t: f64,
        /// The model's error.
        #[source]
        source: ModelError,
    },
}

impl ControlError {
    /// The failure of `step` of `controller`, caused by `source`.
    pub fn step(
        controller: impl Into<String>,
        step: impl Into<String>,
        source: impl Into<Box<dyn std::error::Error + Send + Sync>>,
    ) -> Self {
        ControlError::Step {
            controller: controller.into(),
            step: step.into(),
            source: source.into(),
        }
    }
}

/// A controller of the plant, called at every communication point.
pub trait Controller: Send {
    /// Short name used in reports (`P1`, `P2`, ..., `schedule`).
    fn name(&self) -> &str;

    /// The action for the interval starting at `m.t`, and the facts of this call.
    fn act(&mut self, m: &Measurement) -> Result<(Action, Decision), ControlError>;
}

/// The day-ahead plan applied open loop: each hour's planned inputs and modes, held over the
/// hour, whatever the measurements say. It is the reference the real-time controllers improve
/// on, and the simplest controller that exercises the closed-loop machinery.
#[derive(Debug, Clone)]
pub struct SchedulePlayback {
    schedule: Schedule,
}

impl SchedulePlayback {
    /// Plays back `schedule`.
    pub fn new(schedule: Schedule) -> Self {
        Self { schedule }
    }
}

impl Controller for SchedulePlayback {
    fn name(&self) -> &str {
        "schedule"
    }

    fn act(&mut self, m: &Measurement) -> Result<(Action, Decision), ControlError> {
        Ok((
            Action {
                u: self.schedule.inputs_at(m.t),
                z: self.schedule.z_at(m.t),
            },
            Decision::default(),
        ))
    }
}

/// One communication point of [`run_on_plant`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LoopRecord {
    /// Time, s.
    pub t: f64,
    /// States at `t`.
    pub x: [f64; NX],
    /// Outputs at `t` (with the action applied over the previous interval).
    pub y: [f64; NY],
    /// The action applied from `t` on.
    pub action: Action,
    /// What the controller reported.
    pub decision: Decision,
}

/// Closes the loop around the in-process plant model (no FMU): at `t0 + k step` the
/// controller measures the states, outputs, disturbances and instruction of `realization`,
/// and its action is held while the plant is integrated to the next point (Dormand-Prince at
/// `rtol` 1e-8). `before` is the action assumed applied up to `t0` (it sets the first output
/// reading). The controllers' own tests use it; the harness closes the loop through the FMU.
pub fn run_on_plant(
    plant: &Plant,
    realization: &Realization,
    x0: [f64; NX],
    before: Action,
    controller: &mut dyn Controller,
    t0: f64,
    steps: usize,
    step: f64,
) -> Result<Vec<LoopRecord>, ControlError> {
    let mut integrator = Integrator::for_plant(plant, 1e-8)
        .map_err(|source| ControlError::Plant { t: t0, source })?;
    let mut x = x0;
    let mut prev = before;
    let mut records = Vec::with_capacity(steps);
    for k in 0..steps {
        let t = t0 + k as f64 * step;
        let w = realization.disturbance(t);
        let y = plant
            .outputs(&x, &prev.u, &prev.z, &w)
            .map_err(|source| ControlError::Plant { t, source })?;
        let m = Measurement {
            t,
            x,
            y,
            w,
            xi: realization.xi(t),
        };
        let (action, decision) = controller.act(&m)?;
        integrator
            .integrate(plant, &mut x, &action.u, &action.z, &w, t, t + step)
            .map_err(|source| ControlError::Plant { t, source })?;
        prev = action;
        records.push(LoopRecord {
            t,
            x: m.x,
            y,
            action,
            decision,
        });
    }
    Ok(records)
}
