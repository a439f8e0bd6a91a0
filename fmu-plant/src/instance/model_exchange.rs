//! Model Exchange: time, continuous states, derivatives, nominals, event indicators and the
//! mode changes.

use plant_model::NX;

use super::PlantInstance;
use crate::state_check;
use crate::state_machine::ModelState;
use crate::types::Status;
use crate::variables::{name_of, Role};

impl PlantInstance {
    /// `fmi2SetTime`.
    pub fn set_time(&mut self, t: f64) -> Status {
        if !t.is_finite() {
            return self.error(&format!("fmi2SetTime: time = {t} is not finite"));
        }
        self.core.time = t;
        Status::Ok
    }

    fn check_len(
        &self,
        function: &str,
        what: &str,
        n: usize,
        expected: usize,
    ) -> Result<(), Status> {
        if n == expected {
            Ok(())
        } else {
            Err(self.error(&format!(
                "{function}: {what} = {n}, but the FMU has {expected}"
            )))
        }
    }

    /// `fmi2SetContinuousStates`.
    pub fn set_continuous_states(&mut self, x: &[f64]) -> Status {
        const F: &str = "fmi2SetContinuousStates";
        if let Err(s) = self.check_len(F, "nx", x.len(), NX) {
            return s;
        }
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return self.error(&format!(
                "{F}: {} = {} is not a finite number; states rejected",
                name_of(Role::State(i)),
                x[i]
            ));
        }
        // The same physical ranges as the states after a Co-Simulation step and restored
        // states (`state_check`): an importer's integrator cannot carry the plant out of them.
        let mut states = [0.0; NX];
        states.copy_from_slice(x);
        if let Some(r) = state_check::state_out_of_range(&states, &self.nominals) {
            return self.error(&format!("{F}: {r}; states rejected"));
        }
        self.core.x = states;
        self.cache = None;
        Status::Ok
    }

    /// `fmi2GetContinuousStates`.
    pub fn get_continuous_states(&self, out: &mut [f64]) -> Status {
        if let Err(s) = self.check_len("fmi2GetContinuousStates", "nx", out.len(), NX) {
            return s;
        }
        out.copy_from_slice(&self.core.x);
        Status::Ok
    }

    /// `fmi2GetDerivatives`: validated f(x, u, z, w).
    pub fn get_derivatives(&mut self, out: &mut [f64]) -> Status {
        const F: &str = "fmi2GetDerivatives";
        if let Err(s) = self.check_len(F, "nx", out.len(), NX) {
            return s;
        }
        let c = &self.core;
        match c.plant.derivatives(&c.x, &c.u, &c.z, &c.w) {
            Ok(dx) => {
                out.copy_from_slice(&dx);
                Status::Ok
            }
            Err(e) => self.error(&format!("{F}: at t = {} s: {e}", c.time)),
        }
    }

    /// `fmi2GetNominalsOfContinuousStates`.
    pub fn get_nominals(&self, out: &mut [f64]) -> Status {
        if let Err(s) = self.check_len("fmi2GetNominalsOfContinuousStates", "nx", out.len(), NX) {
            return s;
        }
        out.copy_from_slice(&self.nominals);
        Status::Ok
    }

    /// `fmi2GetEventIndicators`: the FMU has none.
    pub fn get_event_indicators(&self, out: &[f64]) -> Status {
        match self.check_len("fmi2GetEventIndicators", "ni", out.len(), 0) {
            Ok(()) => Status::Ok,
            Err(s) => s,
        }
    }

    /// `fmi2EnterEventMode`.
    pub fn enter_event_mode(&mut self) -> Status {
        self.core.state = ModelState::EventMode;
        Status::Ok
    }

    /// `fmi2EnterContinuousTimeMode`.
    pub fn enter_continuous_time_mode(&mut self) -> Status {
        self.core.state = ModelState::ContinuousTimeMode;
        Status::Ok
    }
}
