//! What the master applies when the controller's call fails, and how often it did.
//!
//! A failed call (any [`ControlError`]: a solver that did not converge, an agent that timed
//! out) does not end the run: the master holds the last applied input and modes over the next
//! interval, and at the first point (nothing applied yet) it applies the day-ahead plan's
//! input of that hour. Holding is preferred to returning to the plan because the plant was
//! just driven by that input from nearly the same state: it keeps every unit's mode (a failure
//! never switches a unit on or off), it is within the bounds the FMU accepted, and it follows
//! the regulation instruction of 5 s ago, whereas the hour's planned input follows only the
//! baseline and may be far from where the controller had taken the plant.
//!
//! Every fallback is counted (per run: [`Fallbacks`] in the run's output, `run.json` and the
//! study's `summary.json`), the first failure is kept with its time, and a controller failing
//! for longer than [`MAX_CONSECUTIVE_S`] ends the run as failed with its last error: an input
//! held for that long is no longer the controller's run.

use controllers::closed_loop::{Action, ControlError};
use schedule::Schedule;
use serde::Serialize;

/// The longest time a controller may fail at every call before the run fails, s.
pub const MAX_CONSECUTIVE_S: f64 = 900.0;

/// The controller's failed calls of one run.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Fallbacks {
    /// Calls that failed and were replaced.
    pub count: u64,
    /// The first failure: its time, s, and its error with its causes.
    pub first: Option<(f64, String)>,
    /// Failed calls in a row up to the last call.
    #[serde(skip)]
    consecutive: u64,
}

impl Fallbacks {
    /// The action for the interval from `t` after the controller's call failed with `error`:
    /// `last` (the action applied over the previous interval) held, or the plan's at `t` when
    /// nothing was applied yet. `Err(error)` when the controller has now failed for longer
    /// than [`MAX_CONSECUTIVE_S`] (`step` s per call).
    pub fn replace(
        &mut self,
        t: f64,
        step: f64,
        error: ControlError,
        last: Option<Action>,
        plan: &Schedule,
    ) -> Result<Action, ControlError> {
        self.consecutive += 1;
        if self.consecutive as f64 * step > MAX_CONSECUTIVE_S {
            return Err(error);
        }
        self.count += 1;
        if self.first.is_none() {
            self.first = Some((t, crate::error::error_chain(&error)));
        }
        Ok(last.unwrap_or_else(|| Action {
            u: plan.inputs_at(t),
            z: plan.z_at(t),
        }))
    }

    /// The controller's call succeeded.
    pub fn succeeded(&mut self) {
        self.consecutive = 0;
    }
}
