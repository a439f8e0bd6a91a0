//! One Co-Simulation instance: the FMI 2.0 calling sequence behind a safe API.
//!
//! Life cycle (FMI 2.0.5 section 4.2.4): [`Instance::setup_experiment`] →
//! [`Instance::enter_initialization_mode`] → [`Instance::exit_initialization_mode`] →
//! [`Instance::do_step`]… → [`Instance::terminate`]; `Drop` terminates if needed, frees the
//! FMU states still held and calls `fmi2FreeInstance`.
//!
//! This file holds the instance, its life cycle and `Drop`; `values.rs` the get and set calls
//! by value reference (and directional derivatives), `by_name.rs` the same by variable name,
//! `fmu_state.rs` the FMU states (get, set, free, serialize), `grid.rs` the communication grid.

mod by_name;
mod fmu_state;
mod grid;
mod values;

use std::ffi::{c_char, c_int, CString};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use crate::error::{Error, Result};
use crate::ffi::{
    self, CallbackFunctions, Component, FmuStatePtr, FMI2_CO_SIMULATION, FMI2_LAST_SUCCESSFUL_TIME,
    FMI2_TERMINATED,
};
use crate::logging::{self, LogEnv};
use crate::model_description::ModelDescription;
use crate::shared::Shared;
use crate::status::Status;
use crate::watchdog;

pub use grid::CommunicationGrid;

static NEXT_INSTANCE_ID: AtomicU64 = AtomicU64::new(1);

/// Where the instance is in the FMI 2.0 Co-Simulation state machine (as far as the importer
/// needs to know for a correct `Drop`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// After `fmi2Instantiate` or `fmi2Reset`.
    Instantiated,
    /// Between `fmi2EnterInitializationMode` and `fmi2ExitInitializationMode`.
    Initialization,
    /// Stepping.
    StepComplete,
    /// After `fmi2Terminate`.
    Terminated,
    /// After a call returned `fmi2Error` (only get, reset, set/free FMU state and free remain).
    Error,
    /// After a call returned `fmi2Fatal` (nothing may be called any more).
    Fatal,
    /// After a step did not return within its limit ([`Instance::do_step_within`]): the call
    /// may still be running, nothing may be called any more, the instance is never freed.
    Abandoned,
}

/// A handle to an FMU state held by an [`Instance`] (`fmi2FMUstate`). The instance owns the
/// memory: it is freed by [`Instance::free_state`] or when the instance is dropped.
#[derive(Debug, PartialEq, Eq, Hash)]
pub struct StateHandle {
    instance_id: u64,
    slot: usize,
}

/// One instance of a Co-Simulation FMU.
///
/// `Send` but not `Sync`: FMI 2.0.5 section 2.1 allows calling an instance from different
/// threads as long as calls are not concurrent, which `&mut self` on every FMI call ensures.
pub struct Instance {
    shared: Arc<Shared>,
    component: Component,
    // Kept alive for the life of the component: pre-2.0.2 FMUs may keep these pointers.
    // Shared with a step running on another thread (`watchdog`), which keeps them alive.
    callbacks: Arc<CallbackFunctions>,
    log_env: Arc<LogEnv>,
    _name: CString,
    name: String,
    id: u64,
    phase: Phase,
    states: Vec<FmuStatePtr>,
    free_slots: Vec<usize>,
    string_buf: Vec<CString>,
}

// SAFETY: FMI 2.0.5 §2.1: "the FMU may be called from different threads, as long as calls are
// not concurrent". All FMI calls take `&mut self`, and `Instance` is not `Sync`. The raw
// pointers are owned exclusively by this instance.
unsafe impl Send for Instance {}

impl std::fmt::Debug for Instance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Instance")
            .field("name", &self.name)
            .field("phase", &self.phase)
            .field("states", &(self.states.len() - self.free_slots.len()))
            .finish_non_exhaustive()
    }
}

impl Instance {
    pub(crate) fn new(shared: Arc<Shared>, instance_name: &str, logging_on: bool) -> Result<Self> {
        let name = CString::new(instance_name).map_err(|_| {
            Error::InvalidValue(format!("instance name {instance_name:?} contains NUL"))
        })?;
        let md = &shared.model_description;
        let guid = CString::new(md.guid.as_str())
            .map_err(|_| Error::InvalidValue("GUID contains NUL".into()))?;
        let resources = CString::new(shared.resource_uri.as_str())
            .map_err(|_| Error::InvalidValue("resource path contains NUL".into()))?;
        let log_env = Arc::new(LogEnv::new());
        let callbacks = Arc::new(CallbackFunctions {
            logger: Some(logging::c_logger()),
            allocate_memory: Some(ffi::calloc),
            free_memory: Some(ffi::free),
            step_finished: None,
            component_environment: (&*log_env as *const LogEnv).cast_mut().cast(),
        });
        // SAFETY: all pointers are valid NUL-terminated strings or live boxes for the whole
        // call (and beyond: the boxes are stored in the instance).
        let component = unsafe {
            (shared.api.instantiate)(
                name.as_ptr(),
                FMI2_CO_SIMULATION,
                guid.as_ptr(),
                resources.as_ptr(),
                &*callbacks,
                0,
                c_int::from(logging_on),
            )
        };
        if component.is_null() {
            return Err(Error::InstantiationFailed {
                instance: instance_name.to_owned(),
                guid: md.guid.clone(),
                last_message: log_env.take_last_message(),
            });
        }
        Ok(Self {
            shared,
            component,
            callbacks,
            log_env,
            _name: name,
            name: instance_name.to_owned(),
            id: NEXT_INSTANCE_ID.fetch_add(1, Ordering::Relaxed),
            phase: Phase::Instantiated,
            states: Vec::new(),
            free_slots: Vec::new(),
            string_buf: Vec::new(),
        })
    }

    /// The model description of the FMU this instance belongs to.
    pub fn model_description(&self) -> &ModelDescription {
        &self.shared.model_description
    }

    /// The instance name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The current phase of the FMI state machine as the importer tracks it.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// Maps a raw status to `Ok(status)` for OK/Warning, else records the phase change and
    /// returns [`Error::Call`].
    fn check(&mut self, function: &'static str, raw: c_int) -> Result<Status> {
        let status = Status::from_raw(raw);
        if status.is_success() {
            return Ok(status);
        }
        match status {
            Status::Error | Status::Invalid(_) => self.phase = Phase::Error,
            Status::Fatal => self.phase = Phase::Fatal,
            _ => {}
        }
        Err(Error::Call {
            function,
            status,
            last_successful_time: None,
            last_message: self.log_env.take_last_message(),
        })
    }

    /// Refuses calls after fmi2Fatal (nothing is allowed) and, unless `allowed_after_error`,
    /// after fmi2Error.
    fn guard(&self, allowed_after_error: bool) -> Result<()> {
        match self.phase {
            Phase::Fatal => Err(Error::Unusable(Status::Fatal)),
            Phase::Abandoned => Err(Error::Abandoned {
                instance: self.name.clone(),
            }),
            Phase::Error if !allowed_after_error => Err(Error::Unusable(Status::Error)),
            _ => Ok(()),
        }
    }

    /// `fmi2SetDebugLogging` for the given categories (empty = all).
    ///
    /// # Errors
    /// [`Error::Call`], [`Error::InvalidValue`].
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Result<()> {
        self.guard(false)?;
        let cats: Vec<CString> = categories
            .iter()
            .map(|c| CString::new(*c).map_err(|_| Error::InvalidValue(format!("{c:?}"))))
            .collect::<Result<_>>()?;
        let ptrs: Vec<*const c_char> = cats.iter().map(|c| c.as_ptr()).collect();
        self.log_env.clear();
        // SAFETY: valid component and an array of `ptrs.len()` C strings.
        let raw = unsafe {
            (self.shared.api.set_debug_logging)(
                self.component,
                c_int::from(on),
                ptrs.len(),
                ptrs.as_ptr(),
            )
        };
        self.check("fmi2SetDebugLogging", raw).map(drop)
    }

    /// `fmi2SetupExperiment(tolerance, startTime, stopTime)`.
    ///
    /// # Errors
    /// [`Error::Call`].
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Result<()> {
        self.guard(false)?;
        self.log_env.clear();
        // SAFETY: valid component; plain values.
        let raw = unsafe {
            (self.shared.api.setup_experiment)(
                self.component,
                c_int::from(tolerance.is_some()),
                tolerance.unwrap_or(0.0),
                start_time,
                c_int::from(stop_time.is_some()),
                stop_time.unwrap_or(0.0),
            )
        };
        self.check("fmi2SetupExperiment", raw).map(drop)
    }

    /// `fmi2EnterInitializationMode`.
    ///
    /// # Errors
    /// [`Error::Call`].
    pub fn enter_initialization_mode(&mut self) -> Result<()> {
        self.guard(false)?;
        self.log_env.clear();
        // SAFETY: valid component.
        let raw = unsafe { (self.shared.api.enter_initialization_mode)(self.component) };
        self.check("fmi2EnterInitializationMode", raw)?;
        self.phase = Phase::Initialization;
        Ok(())
    }

    /// `fmi2ExitInitializationMode`.
    ///
    /// # Errors
    /// [`Error::Call`].
    pub fn exit_initialization_mode(&mut self) -> Result<()> {
        self.guard(false)?;
        self.log_env.clear();
        // SAFETY: valid component.
        let raw = unsafe { (self.shared.api.exit_initialization_mode)(self.component) };
        self.check("fmi2ExitInitializationMode", raw)?;
        self.phase = Phase::StepComplete;
        Ok(())
    }

    /// `fmi2DoStep(t, h, noSetFMUStatePriorToCurrentPoint = false)`.
    ///
    /// On fmi2Discard or fmi2Error the error carries `fmi2GetRealStatus(fmi2LastSuccessfulTime)`
    /// when the FMU answers it.
    ///
    /// # Errors
    /// [`Error::Call`].
    pub fn do_step(&mut self, current_communication_point: f64, step_size: f64) -> Result<Status> {
        self.guard(false)?;
        self.log_env.clear();
        // SAFETY: valid component; plain values.
        let raw = unsafe {
            (self.shared.api.do_step)(self.component, current_communication_point, step_size, 0)
        };
        self.step_outcome(raw)
    }

    /// [`Instance::do_step`] that waits at most `limit` for the step to return.
    ///
    /// The step runs on a thread of its own. When it has not returned at the limit, the instance
    /// is abandoned ([`Phase::Abandoned`], see [`crate::abandoned_instances`]): the call goes on
    /// running, every later call on the instance is refused, and the instance is never freed
    /// (nothing may be called while the step runs, and it may never end).
    ///
    /// # Errors
    /// As [`Instance::do_step`]; [`Error::StepTimedOut`] at the limit; [`Error::StepThread`]
    /// when no thread could be started (the step was not made).
    pub fn do_step_within(
        &mut self,
        current_communication_point: f64,
        step_size: f64,
        limit: std::time::Duration,
    ) -> Result<Status> {
        self.guard(false)?;
        self.log_env.clear();
        let call = watchdog::StepCall {
            shared: self.shared.clone(),
            callbacks: self.callbacks.clone(),
            log_env: self.log_env.clone(),
            component: self.component,
            time: current_communication_point,
            step: step_size,
        };
        match watchdog::do_step(call, limit).map_err(Error::StepThread)? {
            watchdog::Outcome::Returned(raw) => self.step_outcome(raw),
            watchdog::Outcome::StillRunning => {
                self.phase = Phase::Abandoned;
                Err(Error::StepTimedOut {
                    instance: self.name.clone(),
                    time: current_communication_point,
                    step: step_size,
                    limit_s: limit.as_secs_f64(),
                })
            }
        }
    }

    /// The result of `fmi2DoStep`'s raw status: on fmi2Discard or fmi2Error with the FMU's last
    /// successful time.
    fn step_outcome(&mut self, raw: c_int) -> Result<Status> {
        match self.check("fmi2DoStep", raw) {
            Ok(s) => Ok(s),
            Err(Error::Call {
                function,
                status,
                last_message,
                ..
            }) => {
                let last_successful_time = if status == Status::Fatal {
                    None
                } else {
                    self.real_status_last_successful_time()
                };
                Err(Error::Call {
                    function,
                    status,
                    last_successful_time,
                    last_message,
                })
            }
            Err(e) => Err(e),
        }
    }

    /// Steps from grid point `k` to `k + 1`: `fmi2DoStep(t_k, t_{k+1} - t_k)`.
    ///
    /// # Errors
    /// As [`Instance::do_step`].
    pub fn do_grid_step(&mut self, grid: &CommunicationGrid, k: u64) -> Result<Status> {
        let (t, h) = grid.step(k);
        self.do_step(t, h)
    }

    /// `fmi2GetRealStatus(fmi2LastSuccessfulTime)`, or `None` if unavailable.
    pub fn real_status_last_successful_time(&mut self) -> Option<f64> {
        let f = self.shared.api.get_real_status?;
        let mut t = f64::NAN;
        // SAFETY: valid component, out pointer to a live f64.
        let raw = unsafe { f(self.component, FMI2_LAST_SUCCESSFUL_TIME, &mut t) };
        Status::from_raw(raw).is_success().then_some(t)
    }

    /// `fmi2GetBooleanStatus(fmi2Terminated)`: whether the FMU asks to end the simulation.
    /// `None` if unavailable.
    pub fn boolean_status_terminated(&mut self) -> Option<bool> {
        let f = self.shared.api.get_boolean_status?;
        let mut b: c_int = 0;
        // SAFETY: valid component, out pointer to a live int.
        let raw = unsafe { f(self.component, FMI2_TERMINATED, &mut b) };
        Status::from_raw(raw).is_success().then_some(b != 0)
    }

    /// `fmi2CancelStep`.
    ///
    /// # Errors
    /// [`Error::MissingSymbol`], [`Error::Call`].
    pub fn cancel_step(&mut self) -> Result<()> {
        self.guard(false)?;
        let f = self.shared.api.cancel_step.ok_or(Error::MissingSymbol {
            symbol: "fmi2CancelStep",
        })?;
        // SAFETY: valid component.
        let raw = unsafe { f(self.component) };
        self.check("fmi2CancelStep", raw).map(drop)
    }

    /// `fmi2Terminate`.
    ///
    /// # Errors
    /// [`Error::Call`].
    pub fn terminate(&mut self) -> Result<()> {
        self.guard(false)?;
        self.log_env.clear();
        // SAFETY: valid component.
        let raw = unsafe { (self.shared.api.terminate)(self.component) };
        self.check("fmi2Terminate", raw)?;
        self.phase = Phase::Terminated;
        Ok(())
    }

    /// `fmi2Reset`: back to the Instantiated state (also allowed after fmi2Error).
    ///
    /// # Errors
    /// [`Error::Call`].
    pub fn reset(&mut self) -> Result<()> {
        self.guard(true)?;
        self.log_env.clear();
        // SAFETY: valid component.
        let raw = unsafe { (self.shared.api.reset)(self.component) };
        self.check("fmi2Reset", raw)?;
        self.phase = Phase::Instantiated;
        Ok(())
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        if self.phase == Phase::Abandoned {
            // The step may still be running: nothing may be called, and the memory it uses is
            // kept by its thread (`watchdog`).
            log::warn!(
                "instance {} dropped while a step may be running: not freed",
                self.name
            );
            return;
        }
        if self.phase == Phase::Fatal {
            // FMI 2.0.5 §2.1.3: after fmi2Fatal no function may be called; the memory is lost.
            log::warn!("instance {} dropped after fmi2Fatal: not freed", self.name);
            return;
        }
        // FMI 2.0.5 §4.2.4: fmi2Terminate is allowed while stepping, not in initialization
        // mode (calling it there only produced an "illegal call sequence" error).
        if self.phase == Phase::StepComplete {
            if let Err(e) = self.terminate() {
                log::warn!("instance {}: {e}", self.name);
            }
        }
        if let Some(free_fn) = self.shared.api.free_fmu_state {
            for ptr in &mut self.states {
                if !ptr.is_null() {
                    // SAFETY: a live state of this (still allocated) component.
                    unsafe { free_fn(self.component, ptr) };
                }
            }
        }
        // SAFETY: the component is valid and freed exactly once, here.
        unsafe { (self.shared.api.free_instance)(self.component) };
    }
}
