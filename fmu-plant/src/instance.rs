//! [`PlantInstance`]: the safe owner of one FMU instance's state. Every `fmi2*` function of
//! [`crate::ffi`] checks its pointers, then calls exactly one method here; the methods take
//! slices and `&str`, never raw pointers, and report problems through the instance's logger
//! as a [`Status`].
//!
//! Call flow of a step: `fmi2DoStep` → `ffi::guard` (panic catch, state mask) →
//! [`PlantInstance::do_step`] → [`plant_model::Integrator::integrate`] (Dormand–Prince 5(4),
//! adaptive) → `plant_model::model::evaluate`.

use std::collections::BTreeSet;

use num_dual::Dual64;
use plant_model::{Evaluation, Integrator, Plant, NU, NW, NX, NZ};

use crate::fault::{Fault, FaultKind};
use crate::logger::Logger;
use crate::model_description;
use crate::snapshot::{self, Snapshot};
use crate::state_check;
use crate::state_machine::ModelState;
use crate::types::{InterfaceType, Status};
use crate::variables::{self, name_of, role_of, FmuVariable, RangePolicy, Role, PARAMETERS};

/// Relative excess over a declared bound that `fmi2SetReal` takes as the bound itself.
pub const ROUNDING_TOL: f64 = 1e-9;

/// Relative tolerance of `fmi2DoStep` when `fmi2SetupExperiment` defines none.
pub const DEFAULT_RTOL: f64 = 1e-9;

/// Longest communication step `fmi2DoStep` accepts, s (one hour; longer steps are refused with
/// fmi2Error). The explicit integrator's steps are held to about 2.5 s by the plant's fastest
/// eigenvalue (-1.32 1/s), so an hour is about 1500 integrator steps, well inside
/// `plant_model::integrate::MAX_STEPS_PER_CALL`, and takes milliseconds.
pub const MAX_COMMUNICATION_STEP: f64 = 3600.0;

/// Relative tolerance used to compare a communication point with the FMU's time
/// (`fmi-notes.md` §2.5: fmpy sends `0.30000000000000004` for 0.3).
pub const TIME_TOLERANCE: f64 = 1e-9;

/// Everything that changes during a simulation: what an FMU state snapshot holds.
#[derive(Debug, Clone, PartialEq)]
pub struct Core {
    /// State of the FMI state machine.
    pub state: ModelState,
    /// The plant with its (possibly user-set) parameters.
    pub plant: Plant,
    /// Integrator tolerances and step-size memory (solver state, restored with the snapshot).
    pub integrator: Integrator,
    /// Current time, s.
    pub time: f64,
    /// `startTime` of `fmi2SetupExperiment`, s.
    pub start_time: f64,
    /// `stopTime`, if defined, s.
    pub stop_time: Option<f64>,
    /// `tolerance`, if defined.
    pub tolerance: Option<f64>,
    /// End of the last completed step, s.
    pub last_successful_time: f64,
    /// States x1..x23.
    pub x: [f64; NX],
    /// Continuous inputs u1..u7.
    pub u: [f64; NU],
    /// Integer inputs z1..z4.
    pub z: [i32; NZ],
    /// Disturbances w1..w4.
    pub w: [f64; NW],
}

/// One FMU instance.
#[derive(Debug)]
pub struct PlantInstance {
    logger: Logger,
    interface: InterfaceType,
    /// Values at instantiation (nominal equilibrium of the default parameters); `fmi2Reset`
    /// returns here.
    initial: Core,
    core: Core,
    /// Nominal |x| for `fmi2GetNominalsOfContinuousStates`.
    nominals: [f64; NX],
    /// The variable table (names, bounds, range policies).
    table: Vec<FmuVariable>,
    /// Evaluation at the current (x, u, z, w), recomputed when dirty.
    cache: Option<Evaluation<f64>>,
    /// Addresses of the FMU states this instance handed out and has not yet freed: the
    /// boundary checks membership before it dereferences an `fmi2FMUstate`, and
    /// `fmi2FreeInstance` frees whatever is left.
    owned_states: BTreeSet<usize>,
    /// A fault to inject (test builds and in-process tests only; see [`crate::fault`]).
    fault: Option<Fault>,
    /// Whether a [`FaultKind::Stall`] already stalled a step (it stalls once).
    stalled: bool,
}

/// Why instantiation was refused.
#[derive(Debug, thiserror::Error)]
pub enum InstantiateError {
    /// Empty instance name.
    #[error("fmi2Instantiate: instanceName must not be empty")]
    EmptyName,
    /// GUID mismatch.
    #[error("fmi2Instantiate: fmuGUID {given} does not match this binary's GUID {expected}")]
    WrongGuid {
        /// What the importer passed.
        given: String,
        /// Compiled-in interface hash.
        expected: String,
    },
    /// The plant could not be set up.
    #[error("fmi2Instantiate: the plant model could not be set up: {0}")]
    Model(#[from] plant_model::ModelError),
}

fn fmt_value(v: f64) -> String {
    format!("{v}")
}

impl PlantInstance {
    /// Creates an instance after checking the name and the GUID.
    pub fn new(
        name: &str,
        interface: InterfaceType,
        guid: &str,
        logger: Logger,
    ) -> Result<Self, InstantiateError> {
        if name.is_empty() {
            return Err(InstantiateError::EmptyName);
        }
        let plant = Plant::default();
        let op = plant.nominal()?;
        let table = variables::table(&op, &plant.params);
        let expected = model_description::guid(&table);
        if guid != expected {
            return Err(InstantiateError::WrongGuid {
                given: guid.to_owned(),
                expected,
            });
        }
        let integrator = Integrator::for_plant(&plant, DEFAULT_RTOL)?;
        let typical = plant.typical_magnitudes(&op);
        let nominals = std::array::from_fn(|i| typical.get(i).copied().unwrap_or(1.0).max(1e-12));
        let core = Core {
            state: ModelState::Instantiated,
            plant,
            integrator,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            tolerance: None,
            last_successful_time: 0.0,
            x: op.x,
            u: op.u,
            z: op.z,
            w: op.w,
        };
        Ok(Self {
            logger,
            interface,
            initial: core.clone(),
            core,
            nominals,
            table,
            cache: None,
            owned_states: BTreeSet::new(),
            fault: None,
            stalled: false,
        })
    }

    /// Injects `fault` (for tests of importers; see [`crate::fault`]). It survives
    /// `fmi2Reset` and FMU-state restores.
    pub fn inject_fault(&mut self, fault: Option<Fault>) {
        self.fault = fault;
        self.stalled = false;
    }

    /// The injected fault, if any.
    #[must_use]
    pub const fn fault(&self) -> Option<Fault> {
        self.fault
    }

    /// The logger.
    #[must_use]
    pub fn logger(&self) -> &Logger {
        &self.logger
    }

    /// Instance type.
    #[must_use]
    pub const fn interface(&self) -> InterfaceType {
        self.interface
    }

    /// State of the machine.
    #[must_use]
    pub const fn state(&self) -> ModelState {
        self.core.state
    }

    /// Read access to the simulation state.
    #[must_use]
    pub const fn core(&self) -> &Core {
        &self.core
    }

    /// Moves the machine to `state` (used by the boundary after an `fmi2Error`).
    pub fn set_state(&mut self, state: ModelState) {
        self.core.state = state;
    }

    /// Logs `message` with `status` and returns `status`.
    pub fn report(&self, status: Status, message: &str) -> Status {
        self.logger.log(status, message);
        status
    }

    fn error(&self, message: &str) -> Status {
        self.report(Status::Error, message)
    }

    fn evaluation(&mut self) -> Evaluation<f64> {
        let c = &self.core;
        *self
            .cache
            .get_or_insert_with(|| c.plant.evaluate(&c.x, &c.u, &c.z, &c.w))
    }

    // ----- common functions -------------------------------------------------------------

    /// `fmi2SetDebugLogging`.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Status {
        let unknown = self.logger.set_debug_logging(on, categories);
        if unknown.is_empty() {
            Status::Ok
        } else {
            self.error(&format!(
                "fmi2SetDebugLogging: unknown log categor{} {}",
                if unknown.len() == 1 { "y" } else { "ies" },
                unknown.join(", ")
            ))
        }
    }

    /// `fmi2SetupExperiment`.
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Status {
        if !start_time.is_finite() {
            return self.error(&format!(
                "fmi2SetupExperiment: startTime = {start_time} is not finite"
            ));
        }
        if let Some(stop) = stop_time {
            if !(stop.is_finite() && stop >= start_time) {
                return self.error(&format!(
                    "fmi2SetupExperiment: stopTime = {stop} must be finite and not before startTime = {start_time}"
                ));
            }
        }
        if let Some(tol) = tolerance {
            if !(tol > 0.0 && tol < 1.0) {
                return self.error(&format!(
                    "fmi2SetupExperiment: tolerance = {tol} must be in (0, 1)"
                ));
            }
        }
        self.core.tolerance = tolerance;
        self.core.start_time = start_time;
        self.core.stop_time = stop_time;
        self.core.time = start_time;
        self.core.last_successful_time = start_time;
        Status::Ok
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&mut self) -> Status {
        self.core.state = ModelState::InitializationMode;
        Status::Ok
    }

    /// `fmi2ExitInitializationMode`: builds the integrator for the final parameters and checks
    /// that the initial point is inside the model's domain.
    pub fn exit_initialization_mode(&mut self) -> Status {
        let c = &self.core;
        if let Err(e) = c.plant.validate(&c.x, &c.u, &c.z, &c.w) {
            return self.error(&format!(
                "fmi2ExitInitializationMode: invalid initial point: {e}"
            ));
        }
        let rtol = c.tolerance.unwrap_or(DEFAULT_RTOL);
        match Integrator::for_plant(&c.plant, rtol) {
            Ok(integrator) => self.core.integrator = integrator,
            Err(e) => {
                return self.error(&format!(
                    "fmi2ExitInitializationMode: the integrator could not be set up with these parameters: {e}"
                ))
            }
        }
        self.core.state = match self.interface {
            InterfaceType::CoSimulation => ModelState::StepComplete,
            InterfaceType::ModelExchange => ModelState::EventMode,
        };
        self.cache = None;
        Status::Ok
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Status {
        self.core.state = ModelState::Terminated;
        Status::Ok
    }

    /// `fmi2Reset`: back to the values right after instantiation.
    pub fn reset(&mut self) -> Status {
        self.core = self.initial.clone();
        self.cache = None;
        Status::Ok
    }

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
                    if !(value.is_finite() && value > 0.0) {
                        return self.error(&format!(
                            "{F}: parameter {} = {value} must be finite and positive; value rejected",
                            spec.name
                        ));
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

    // ----- FMU state ----------------------------------------------------------------------

    /// `fmi2GetFMUstate`: a snapshot of the current simulation state.
    #[must_use]
    pub fn snapshot(&self) -> Snapshot {
        Snapshot::new(self.interface, self.core.clone())
    }

    /// Records an FMU state handed out at `address`.
    pub fn register_state(&mut self, address: usize) {
        self.owned_states.insert(address);
    }

    /// Whether `address` is a live FMU state of this instance.
    #[must_use]
    pub fn owns_state(&self, address: usize) -> bool {
        self.owned_states.contains(&address)
    }

    /// Forgets the FMU state at `address`; false if it was not ours.
    pub fn unregister_state(&mut self, address: usize) -> bool {
        self.owned_states.remove(&address)
    }

    /// Takes all remaining FMU state addresses (at `fmi2FreeInstance`).
    pub fn take_states(&mut self) -> Vec<usize> {
        std::mem::take(&mut self.owned_states).into_iter().collect()
    }

    /// `fmi2SetFMUstate`.
    pub fn restore(&mut self, snapshot: &Snapshot) -> Status {
        if snapshot.interface() != self.interface {
            return self.error(&format!(
                "fmi2SetFMUstate: the FMU state belongs to a {:?} instance, this one is {:?}",
                snapshot.interface(),
                self.interface
            ));
        }
        if let Err(e) =
            state_check::check_core(snapshot.core(), self.interface, &self.table, &self.nominals)
        {
            return self.error(&format!("fmi2SetFMUstate: invalid FMU state: {e}"));
        }
        self.core = snapshot.core().clone();
        self.cache = None;
        Status::Ok
    }

    /// `fmi2DeSerializeFMUstate`: parses the bytes, re-derives the integrator and checks the
    /// result as `fmi2SetFMUstate` does.
    pub fn deserialize(&self, bytes: &[u8]) -> Result<Snapshot, Status> {
        const F: &str = "fmi2DeSerializeFMUstate";
        let snap = snapshot::deserialize(bytes, &self.initial, &self.core)
            .map_err(|e| self.error(&format!("{F}: {e}")))?;
        state_check::check_core(snap.core(), snap.interface(), &self.table, &self.nominals)
            .map_err(|e| self.error(&format!("{F}: invalid FMU state: {e}")))?;
        Ok(snap)
    }

    // ----- directional derivatives -------------------------------------------------------

    /// `fmi2GetDirectionalDerivative`: the exact directional derivative by one forward-mode AD
    /// evaluation of the model (`Dual64`). Knowns: states, continuous inputs, disturbances;
    /// unknowns: derivatives, states, P_sl and the unit quantities.
    pub fn directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Status {
        const F: &str = "fmi2GetDirectionalDerivative";
        let c = &self.core;
        let mut x: [Dual64; NX] = std::array::from_fn(|i| Dual64::from_re(c.x[i]));
        let mut u: [Dual64; NU] = std::array::from_fn(|i| Dual64::from_re(c.u[i]));
        let mut w: [Dual64; NW] = std::array::from_fn(|i| Dual64::from_re(c.w[i]));
        for (&vr, &dv) in knowns.iter().zip(dv_known) {
            if !dv.is_finite() {
                return self.error(&format!(
                    "{F}: seed {dv} for value reference {vr} is not finite"
                ));
            }
            match role_of(vr) {
                Some(Role::State(i)) => x[i].eps += dv,
                Some(Role::Input(i)) => u[i].eps += dv,
                Some(Role::Disturbance(i)) => w[i].eps += dv,
                Some(role) => {
                    return self.error(&format!(
                        "{F}: {} (vr {vr}) cannot be a known (only states, inputs and disturbances can)",
                        name_of(role)
                    ))
                }
                None => return self.error(&format!("{F}: unknown value reference {vr}")),
            }
        }
        let ev = c.plant.evaluate(&x, &u, &c.z, &w);
        let q = ev.q.values();
        for (&vr, out) in unknowns.iter().zip(dv_unknown.iter_mut()) {
            let d = match role_of(vr) {
                Some(Role::Derivative(i)) => ev.dx[i].eps,
                Some(Role::State(i)) => x[i].eps,
                Some(Role::Output(i)) => ev.y[i].eps,
                Some(Role::Quantity(i)) => q[i].eps,
                Some(role) => {
                    return self.error(&format!(
                        "{F}: {} (vr {vr}) cannot be an unknown (only derivatives and outputs can)",
                        name_of(role)
                    ))
                }
                None => return self.error(&format!("{F}: unknown value reference {vr}")),
            };
            if !d.is_finite() {
                return self.error(&format!(
                    "{F}: the derivative of {} is not finite at t = {} s",
                    name_of(role_of(vr).unwrap_or(Role::Output(0))),
                    c.time
                ));
            }
            *out = d;
        }
        Status::Ok
    }

    // ----- Co-Simulation -----------------------------------------------------------------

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

    // ----- Model Exchange ----------------------------------------------------------------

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
