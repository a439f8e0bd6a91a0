//! Co-Simulation: `fmi2DoStep` (the adaptive integrator between communication points, the
//! state ranges after each step) and the injected faults of test builds.

use super::{PlantInstance, MAX_COMMUNICATION_STEP, TIME_TOLERANCE};
use crate::fault::FaultKind;
use crate::state_check;
use crate::state_machine::ModelState;
use crate::types::Status;

fn fmt_value(v: f64) -> String {
    format!("{v}")
}

impl PlantInstance {
    /// `fmi2DoStep`: integrates from the current time to `t_c + h` with the inputs held.
    ///
    /// `t_c` must equal the FMU's time to a relative [`TIME_TOLERANCE`]; `h` must be positive,
    /// at most [`MAX_COMMUNICATION_STEP`], and the step must not pass `stopTime` (else
    /// fmi2Error). If the integrator fails (the state leaves the model's domain, the step size
    /// collapses, the step needs more than `plant_model::integrate::MAX_STEPS_PER_CALL`
    /// integrator steps) or a state ends outside its physical range, the state is left at `t_c`
    /// and the call returns `fmi2Discard` with a message naming the cause.
    pub fn do_step(&mut self, t_c: f64, h: f64) -> Status {
        const F: &str = "fmi2DoStep";
        let time = self.core.time;
        if !t_c.is_finite() || !h.is_finite() || h <= 0.0 {
            return self.error(&format!(
                "{F}: currentCommunicationPoint = {t_c} and communicationStepSize = {h} must be finite with a positive step"
            ));
        }
        if h > MAX_COMMUNICATION_STEP {
            return self.error(&format!(
                "{F}: communicationStepSize = {h} s is longer than this FMU's limit of {MAX_COMMUNICATION_STEP} s; split it into shorter steps"
            ));
        }
        let tol = TIME_TOLERANCE * time.abs().max(1.0);
        if (t_c - time).abs() > tol {
            return self.error(&format!(
                "{F}: currentCommunicationPoint = {} does not match the FMU's time {} s",
                fmt_value(t_c),
                fmt_value(time)
            ));
        }
        let t_end = t_c + h;
        if let Some(stop) = self.core.stop_time {
            if t_end > stop + TIME_TOLERANCE * stop.abs().max(1.0) {
                return self.error(&format!(
                    "{F}: the step to t = {t_end} s would pass stopTime = {stop} s"
                ));
            }
        }
        if let Some(status) = self.inject_step_fault(time, t_end) {
            return status;
        }
        let c = &mut self.core;
        let before = c.x;
        let result = c
            .integrator
            .integrate(&c.plant, &mut c.x, &c.u, &c.z, &c.w, time, t_end)
            .map_err(|e| e.to_string())
            .and_then(
                |_| match state_check::state_out_of_range(&c.x, &self.nominals) {
                    None => Ok(()),
                    Some(bad) => {
                        c.x = before;
                        Err(format!("{bad} at t = {t_end} s"))
                    }
                },
            );
        self.cache = None;
        match result {
            Ok(_) => {
                self.core.time = t_end;
                self.core.last_successful_time = t_end;
                self.core.state = ModelState::StepComplete;
                Status::Ok
            }
            Err(e) => {
                self.core.state = ModelState::StepFailed;
                self.report(
                    Status::Discard,
                    &format!(
                        "{F}: the step from t = {time} s to {t_end} s could not be completed: {e}"
                    ),
                )
            }
        }
    }

    /// The injected fault of a step from `time` to `t_end`: `Some(status)` ends the step.
    fn inject_step_fault(&mut self, time: f64, t_end: f64) -> Option<Status> {
        let fault = self.fault.filter(|f| f.strikes_step(t_end))?;
        let what = format!(
            "fmi2DoStep: injected fault {:?} at t = {} s (step from {time} s to {t_end} s)",
            fault.kind, fault.time
        );
        match fault.kind {
            FaultKind::Discard => {
                self.core.state = ModelState::StepFailed;
                Some(self.report(Status::Discard, &what))
            }
            FaultKind::Error => Some(self.error(&what)),
            FaultKind::Panic => std::panic::panic_any(what),
            FaultKind::Stall(pause) if !self.stalled => {
                self.stalled = true;
                std::thread::sleep(pause);
                None
            }
            FaultKind::Stall(_) | FaultKind::Nan => None,
        }
    }
}
