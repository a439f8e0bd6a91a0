//! The interface between the closed-loop master (the harness) and every controller of the
//! project (P1 to P4, and the open-loop day-ahead plan).
//!
//! A controller sees only what a real one would: the measured states and outputs the FMU
//! publishes, the measured disturbances and the grid's instruction at the current time, and the
//! forecasts it was built with. It never reaches into the plant.

use plant_model::{NU, NW, NX, NY, NZ};
use serde::Serialize;

use crate::schedule::Schedule;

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
