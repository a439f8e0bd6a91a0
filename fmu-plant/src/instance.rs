//! [`PlantInstance`]: the safe owner of one FMU instance's state. Every `fmi2*` function of
//! [`crate::ffi`] checks its pointers, then calls exactly one method here; the methods take
//! slices and `&str`, never raw pointers, and report problems through the instance's logger
//! as a [`Status`].
//!
//! Call flow of a step: `fmi2DoStep` → `ffi::guard` (panic catch, state mask) →
//! [`PlantInstance::do_step`] → [`plant_model::Integrator::integrate`] (Dormand–Prince 5(4),
//! adaptive) → `plant_model::model::evaluate`.
//!
//! This file holds the instance, its construction and the common life-cycle functions; the
//! other FMI functions are one group per file: `values.rs` (get and set of variables, the
//! range policies), `fmu_state.rs` (FMU-state snapshots), `derivatives.rs` (directional
//! derivatives), `step.rs` (Co-Simulation) and `model_exchange.rs`.

mod derivatives;
mod fmu_state;
mod model_exchange;
mod step;
mod values;

use std::collections::BTreeSet;

use plant_model::{Evaluation, Integrator, Plant, NU, NW, NX, NZ};

use crate::fault::Fault;
use crate::logger::Logger;
use crate::model_description;
use crate::state_machine::ModelState;
use crate::types::{InterfaceType, Status};
use crate::variables::{self, FmuVariable};

/// Relative excess over a declared bound that `fmi2SetReal` takes as the bound itself.
pub const ROUNDING_TOL: f64 = 1e-9;

pub use crate::tolerance::DEFAULT_RTOL;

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
}
