//! `fmi2Get*` and `fmi2Set*` of the variables: value references to roles, the range
//! policies (clamp with fmi2Warning or reject with fmi2Error) and the fixed parameters.

use super::{PlantInstance, ROUNDING_TOL};
use crate::fault::FaultKind;
use crate::state_machine::ModelState;
use crate::types::{InterfaceType, Status};
use crate::variables::{self, name_of, role_of, FmuVariable, RangePolicy, Role, PARAMETERS};

impl PlantInstance {
    /// `fmi2GetReal`.
    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Status {
        let ev = self.evaluation();
        let q = ev.q.values();
        let nan_fault = self
            .fault
            .is_some_and(|f| f.kind == FaultKind::Nan && f.strikes_output(self.core.time));
        for (&vr, out) in vrs.iter().zip(values.iter_mut()) {
            if nan_fault && vr == variables::vr::P_SL {
                // Injected fault: a NaN with fmi2OK, as a broken FMU would return it.
                *out = f64::NAN;
                continue;
            }
            let value = match role_of(vr) {
                None => return self.error(&format!("fmi2GetReal: unknown value reference {vr}")),
                Some(Role::IntegerInput(i)) => {
                    return self.error(&format!(
                        "fmi2GetReal: value reference {vr} ({}) is an Integer variable",
                        name_of(Role::IntegerInput(i))
                    ))
                }
                Some(Role::Input(i)) => self.core.u[i],
                Some(Role::Disturbance(i)) => self.core.w[i],
                Some(Role::State(i)) => self.core.x[i],
                Some(Role::Output(i)) => ev.y[i],
                Some(Role::Quantity(i)) => q[i],
                Some(Role::Derivative(i)) => ev.dx[i],
                Some(Role::Parameter(i)) => (PARAMETERS[i].get)(&self.core.plant.params),
            };
            if !value.is_finite() {
                let name = role_of(vr).map(name_of).unwrap_or_default();
                return self.error(&format!(
                    "fmi2GetReal: {name} (vr {vr}) evaluates to {value} at t = {} s; the state or inputs left the model's domain",
                    self.core.time
                ));
            }
            *out = value;
        }
        Status::Ok
    }

    /// `fmi2GetInteger`.
    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Status {
        for (&vr, out) in vrs.iter().zip(values.iter_mut()) {
            match role_of(vr) {
                Some(Role::IntegerInput(i)) => *out = self.core.z[i],
                Some(role) => {
                    return self.error(&format!(
                        "fmi2GetInteger: value reference {vr} ({}) is a Real variable",
                        name_of(role)
                    ))
                }
                None => {
                    return self.error(&format!("fmi2GetInteger: unknown value reference {vr}"))
                }
            }
        }
        Status::Ok
    }

    /// `fmi2GetBoolean` / `fmi2GetString` / `fmi2SetBoolean` / `fmi2SetString`: the FMU has
    /// no such variables, so every value reference is wrong.
    pub fn no_such_variables(&self, function: &str, kind: &str, vrs: &[u32]) -> Status {
        match vrs.first() {
            None => Status::Ok,
            Some(vr) => self.error(&format!(
                "{function}: value reference {vr} is not a {kind} variable (this FMU has none)"
            )),
        }
    }

    fn check_range(
        &self,
        function: &str,
        var: &FmuVariable,
        value: f64,
    ) -> Result<(f64, Status), Status> {
        if !value.is_finite() {
            return Err(self.error(&format!(
                "{function}: {} = {value} is not a finite number; value rejected",
                var.name
            )));
        }
        let (bound, side) = if value < var.min {
            (var.min, "below the minimum")
        } else if value > var.max {
            (var.max, "above the maximum")
        } else {
            return Ok((value, Status::Ok));
        };
        // A rounding-level excess (an importer's arithmetic at an active bound, e.g. -40 kW
        // computed as -40.00000000007) is the bound itself, without a warning: some importers
        // treat any status but fmi2OK of fmi2SetReal as a failed evaluation.
        if (value - bound).abs() <= ROUNDING_TOL * (1.0 + bound.abs()) {
            return Ok((bound, Status::Ok));
        }
        match var.range_policy {
            RangePolicy::Clamp => {
                let status = self.report(
                    Status::Warning,
                    &format!(
                        "{function}: {} = {value} is {side} {bound}; clamped to {bound}",
                        var.name
                    ),
                );
                Ok((bound, status))
            }
            RangePolicy::Reject => Err(self.error(&format!(
                "{function}: {} = {value} is {side} {bound}; value rejected",
                var.name
            ))),
        }
    }

    fn before_initialization_end(&self) -> bool {
        matches!(
            self.core.state,
            ModelState::Instantiated | ModelState::InitializationMode
        )
    }

    /// `fmi2SetReal`. Policy (documented in `documentation/index.html`): non-finite values are
    /// rejected with `fmi2Error`; inputs and disturbances outside their declared range are
    /// clamped with `fmi2Warning` (within [`ROUNDING_TOL`] of a bound: silently to the bound);
    /// states (before the end of initialization, and in Model Exchange also in event and
    /// continuous-time mode) and parameters (fixed: before the end of initialization only,
    /// finite and > 0) are rejected when invalid.
    /// Values are applied in order; the first error stops the call.
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Status {
        const F: &str = "fmi2SetReal";
        let mut worst = Status::Ok;
        for (&vr, &value) in vrs.iter().zip(values) {
            let Some(role) = role_of(vr) else {
                return self.error(&format!("{F}: unknown value reference {vr}"));
            };
            let spec = self.spec_of(role);
            match role {
                Role::Input(i) | Role::Disturbance(i) => {
                    let (v, s) = match self.check_range(F, &spec, value) {
                        Ok(r) => r,
                        Err(s) => return s,
                    };
                    worst = worst.max(s);
                    if matches!(role, Role::Input(_)) {
                        self.core.u[i] = v;
                    } else {
                        self.core.w[i] = v;
                    }
                }
                Role::State(i) => {
                    // Model Exchange importers that address states by value reference (CasADi's
                    // FMU import does) may also set them in event and continuous-time mode, as
                    // fmi2SetContinuousStates would.
                    let me_running = self.interface == InterfaceType::ModelExchange
                        && matches!(
                            self.core.state,
                            ModelState::EventMode | ModelState::ContinuousTimeMode
                        );
                    if !self.before_initialization_end() && !me_running {
                        return self.error(&format!(
                            "{F}: state {} can only be set before fmi2ExitInitializationMode (use fmi2SetFMUstate to restore a state, or fmi2SetContinuousStates in Model Exchange)",
                            spec.name
                        ));
                    }
                    if let Err(s) = self.check_range(F, &spec, value) {
                        return s;
                    }
                    self.core.x[i] = value;
                }
                Role::Parameter(i) => {
                    if !self.before_initialization_end() {
                        return self.error(&format!(
                            "{F}: parameter {} is fixed and can only be set before fmi2ExitInitializationMode",
                            spec.name
                        ));
                    }
                    if let Err(e) = PARAMETERS[i].check(value) {
                        return self.error(&format!("{F}: {e}; value rejected"));
                    }
                    (PARAMETERS[i].set)(&mut self.core.plant.params, value);
                }
                Role::IntegerInput(_) => {
                    return self.error(&format!(
                        "{F}: value reference {vr} ({}) is an Integer variable",
                        spec.name
                    ))
                }
                Role::Output(_) | Role::Quantity(_) | Role::Derivative(_) => {
                    return self.error(&format!(
                        "{F}: {} (vr {vr}) is calculated by the FMU and cannot be set",
                        spec.name
                    ))
                }
            }
            self.cache = None;
        }
        worst
    }

    /// `fmi2SetInteger`: z must be 0 or 1 (else `fmi2Error`, value rejected). A new z acts from
    /// the current communication point on (zero-order hold).
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        for (&vr, &value) in vrs.iter().zip(values) {
            match role_of(vr) {
                Some(Role::IntegerInput(i)) => {
                    if value != 0 && value != 1 {
                        return self.error(&format!(
                            "fmi2SetInteger: {} = {value} must be 0 or 1; value rejected",
                            name_of(Role::IntegerInput(i))
                        ));
                    }
                    self.core.z[i] = value;
                    self.cache = None;
                }
                Some(role) => {
                    return self.error(&format!(
                        "fmi2SetInteger: value reference {vr} ({}) is a Real variable",
                        name_of(role)
                    ))
                }
                None => {
                    return self.error(&format!("fmi2SetInteger: unknown value reference {vr}"))
                }
            }
        }
        Status::Ok
    }

    fn spec_of(&self, role: Role) -> FmuVariable {
        self.table
            .iter()
            .find(|v| v.role == role)
            .cloned()
            .unwrap_or_else(|| unreachable_variable(role))
    }
}

#[cold]
fn unreachable_variable(role: Role) -> FmuVariable {
    // Every role produced by `role_of` is in the table (tested in `variables`); this fallback
    // keeps the boundary panic-free even if that invariant were broken.
    FmuVariable {
        name: name_of(role),
        vr: u32::MAX,
        role,
        causality: variables::Causality::Local,
        variability: variables::Variability::Continuous,
        initial: None,
        unit: None,
        description: String::new(),
        min: f64::NEG_INFINITY,
        max: f64::INFINITY,
        range_policy: RangePolicy::Reject,
        start: None,
    }
}
