//! One Co-Simulation instance: the FMI 2.0 calling sequence behind a safe API.
//!
//! Life cycle (FMI 2.0.5 section 4.2.4): [`Instance::setup_experiment`] →
//! [`Instance::enter_initialization_mode`] → [`Instance::exit_initialization_mode`] →
//! [`Instance::do_step`]… → [`Instance::terminate`]; `Drop` terminates if needed, frees the
//! FMU states still held and calls `fmi2FreeInstance`.

use std::ffi::{c_char, c_int, CStr, CString};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use crate::error::{Error, Result};
use crate::ffi::{
    self, CallbackFunctions, Component, FmuStatePtr, Status, FMI2_CO_SIMULATION,
    FMI2_LAST_SUCCESSFUL_TIME, FMI2_TERMINATED,
};
use crate::fmu::Shared;
use crate::logging::{self, LogEnv};
use crate::model_description::{ModelDescription, Value, VarType};
use crate::watchdog;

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

/// A uniform time grid `t_k = t0 + k·h` for communication points. Times are always computed
/// from `k`, never accumulated, so rounding does not drift (after 10⁶ steps of 0.1 s an
/// accumulated sum is off by about 1e-6 s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CommunicationGrid {
    /// Start time t0 (s).
    pub t0: f64,
    /// Step h (s), positive.
    pub h: f64,
}

impl CommunicationGrid {
    /// A grid from `t0` with step `h`.
    ///
    /// # Errors
    /// [`Error::InvalidValue`] if `h` is not positive and finite or `t0` is not finite.
    pub fn new(t0: f64, h: f64) -> Result<Self> {
        if !(h.is_finite() && h > 0.0 && t0.is_finite()) {
            return Err(Error::InvalidValue(format!(
                "communication grid needs finite t0 and h > 0 (t0 = {t0}, h = {h})"
            )));
        }
        Ok(Self { t0, h })
    }

    /// Communication point k: `t0 + k·h` (s).
    pub fn time(&self, k: u64) -> f64 {
        self.t0 + k as f64 * self.h
    }

    /// The number of whole steps that fit in `[t0, t_end]`, with a relative tolerance of 1e-9
    /// step so that `0.3 / 0.1` counts as 3 steps.
    pub fn steps_until(&self, t_end: f64) -> u64 {
        let n = (t_end - self.t0) / self.h;
        if n <= 0.0 {
            0
        } else {
            (n + 1e-9).floor() as u64
        }
    }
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
        let t = grid.time(k);
        let t_next = grid.time(k + 1);
        self.do_step(t, t_next - t)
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

    fn check_lengths(references: usize, values: usize) -> Result<()> {
        if references == values {
            Ok(())
        } else {
            Err(Error::LengthMismatch { references, values })
        }
    }

    /// `fmi2GetReal` into `values`.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`], [`Error::Call`].
    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<()> {
        Self::check_lengths(vrs.len(), values.len())?;
        self.guard(true)?;
        // SAFETY: both arrays hold `vrs.len()` elements.
        let raw = unsafe {
            (self.shared.api.get_real)(self.component, vrs.as_ptr(), vrs.len(), values.as_mut_ptr())
        };
        self.check("fmi2GetReal", raw).map(drop)
    }

    /// `fmi2SetReal`.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`], [`Error::Call`].
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<()> {
        Self::check_lengths(vrs.len(), values.len())?;
        self.guard(false)?;
        self.log_env.clear();
        // SAFETY: both arrays hold `vrs.len()` elements.
        let raw = unsafe {
            (self.shared.api.set_real)(self.component, vrs.as_ptr(), vrs.len(), values.as_ptr())
        };
        self.check("fmi2SetReal", raw).map(drop)
    }

    /// `fmi2GetDirectionalDerivative`: `dv_unknown = (∂unknowns/∂knowns) · dv_known` at the
    /// current point (FMI 2.0.5 section 2.1.9).
    ///
    /// # Errors
    /// [`Error::NotSupported`] without `providesDirectionalDerivative`,
    /// [`Error::MissingSymbol`], [`Error::LengthMismatch`], [`Error::Call`].
    pub fn get_directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Result<()> {
        if !self
            .shared
            .model_description
            .co_simulation
            .provides_directional_derivative
        {
            return Err(Error::NotSupported {
                capability: "providesDirectionalDerivative",
            });
        }
        Self::check_lengths(knowns.len(), dv_known.len())?;
        Self::check_lengths(unknowns.len(), dv_unknown.len())?;
        self.guard(false)?;
        let f = self
            .shared
            .api
            .get_directional_derivative
            .ok_or(Error::MissingSymbol {
                symbol: "fmi2GetDirectionalDerivative",
            })?;
        self.log_env.clear();
        // SAFETY: each array holds as many elements as the count passed with it.
        let raw = unsafe {
            f(
                self.component,
                unknowns.as_ptr(),
                unknowns.len(),
                knowns.as_ptr(),
                knowns.len(),
                dv_known.as_ptr(),
                dv_unknown.as_mut_ptr(),
            )
        };
        self.check("fmi2GetDirectionalDerivative", raw).map(drop)
    }

    /// `fmi2GetInteger` into `values`.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`], [`Error::Call`].
    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<()> {
        Self::check_lengths(vrs.len(), values.len())?;
        self.guard(true)?;
        // SAFETY: both arrays hold `vrs.len()` elements; i32 is c_int here.
        let raw = unsafe {
            (self.shared.api.get_integer)(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                values.as_mut_ptr(),
            )
        };
        self.check("fmi2GetInteger", raw).map(drop)
    }

    /// `fmi2SetInteger`.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`], [`Error::Call`].
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<()> {
        Self::check_lengths(vrs.len(), values.len())?;
        self.guard(false)?;
        self.log_env.clear();
        // SAFETY: both arrays hold `vrs.len()` elements.
        let raw = unsafe {
            (self.shared.api.set_integer)(self.component, vrs.as_ptr(), vrs.len(), values.as_ptr())
        };
        self.check("fmi2SetInteger", raw).map(drop)
    }

    /// `fmi2GetBoolean` into `values`.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`], [`Error::Call`].
    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> Result<()> {
        Self::check_lengths(vrs.len(), values.len())?;
        self.guard(true)?;
        let mut raw_values = vec![0 as c_int; vrs.len()];
        // SAFETY: both arrays hold `vrs.len()` elements.
        let raw = unsafe {
            (self.shared.api.get_boolean)(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                raw_values.as_mut_ptr(),
            )
        };
        self.check("fmi2GetBoolean", raw)?;
        for (v, r) in values.iter_mut().zip(raw_values) {
            *v = r != 0;
        }
        Ok(())
    }

    /// `fmi2SetBoolean`.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`], [`Error::Call`].
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<()> {
        Self::check_lengths(vrs.len(), values.len())?;
        self.guard(false)?;
        self.log_env.clear();
        let raw_values: Vec<c_int> = values.iter().map(|&b| c_int::from(b)).collect();
        // SAFETY: both arrays hold `vrs.len()` elements.
        let raw = unsafe {
            (self.shared.api.set_boolean)(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                raw_values.as_ptr(),
            )
        };
        self.check("fmi2SetBoolean", raw).map(drop)
    }

    /// `fmi2GetString`; the strings are copied out (the FMU's buffers are only valid until the
    /// next call).
    ///
    /// # Errors
    /// [`Error::Call`].
    pub fn get_string(&mut self, vrs: &[u32]) -> Result<Vec<String>> {
        self.guard(true)?;
        let mut ptrs: Vec<*const c_char> = vec![std::ptr::null(); vrs.len()];
        // SAFETY: both arrays hold `vrs.len()` elements.
        let raw = unsafe {
            (self.shared.api.get_string)(self.component, vrs.as_ptr(), vrs.len(), ptrs.as_mut_ptr())
        };
        self.check("fmi2GetString", raw)?;
        Ok(ptrs
            .into_iter()
            .map(|p| {
                if p.is_null() {
                    String::new()
                } else {
                    // SAFETY: the FMU returned NUL-terminated strings valid until its next call.
                    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
                }
            })
            .collect())
    }

    /// `fmi2SetString`.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`], [`Error::InvalidValue`] (interior NUL), [`Error::Call`].
    pub fn set_string<S: AsRef<str>>(&mut self, vrs: &[u32], values: &[S]) -> Result<()> {
        Self::check_lengths(vrs.len(), values.len())?;
        self.guard(false)?;
        self.log_env.clear();
        self.string_buf.clear();
        for s in values {
            let c = CString::new(s.as_ref()).map_err(|_| {
                Error::InvalidValue(format!("string {:?} contains NUL", s.as_ref()))
            })?;
            self.string_buf.push(c);
        }
        let ptrs: Vec<*const c_char> = self.string_buf.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: both arrays hold `vrs.len()` elements of valid C strings.
        let raw = unsafe {
            (self.shared.api.set_string)(self.component, vrs.as_ptr(), vrs.len(), ptrs.as_ptr())
        };
        self.check("fmi2SetString", raw).map(drop)
    }

    fn vr(&self, name: &str, ty: VarType) -> Result<u32> {
        self.shared.model_description.value_reference(name, ty)
    }

    /// Reads one Real variable by name.
    ///
    /// # Errors
    /// [`Error::UnknownVariable`], [`Error::TypeMismatch`], [`Error::Call`].
    pub fn get_real_by_name(&mut self, name: &str) -> Result<f64> {
        let vr = self.vr(name, VarType::Real)?;
        let mut v = [0.0];
        self.get_real(&[vr], &mut v)?;
        Ok(v[0])
    }

    /// Writes one Real variable by name.
    ///
    /// # Errors
    /// [`Error::UnknownVariable`], [`Error::TypeMismatch`], [`Error::Call`].
    pub fn set_real_by_name(&mut self, name: &str, value: f64) -> Result<()> {
        let vr = self.vr(name, VarType::Real)?;
        self.set_real(&[vr], &[value])
    }

    /// Reads one Integer variable by name.
    ///
    /// # Errors
    /// As [`Instance::get_real_by_name`].
    pub fn get_integer_by_name(&mut self, name: &str) -> Result<i32> {
        let vr = self.vr(name, VarType::Integer)?;
        let mut v = [0];
        self.get_integer(&[vr], &mut v)?;
        Ok(v[0])
    }

    /// Writes one Integer variable by name.
    ///
    /// # Errors
    /// As [`Instance::set_real_by_name`].
    pub fn set_integer_by_name(&mut self, name: &str, value: i32) -> Result<()> {
        let vr = self.vr(name, VarType::Integer)?;
        self.set_integer(&[vr], &[value])
    }

    /// Reads one Boolean variable by name.
    ///
    /// # Errors
    /// As [`Instance::get_real_by_name`].
    pub fn get_boolean_by_name(&mut self, name: &str) -> Result<bool> {
        let vr = self.vr(name, VarType::Boolean)?;
        let mut v = [false];
        self.get_boolean(&[vr], &mut v)?;
        Ok(v[0])
    }

    /// Writes one Boolean variable by name.
    ///
    /// # Errors
    /// As [`Instance::set_real_by_name`].
    pub fn set_boolean_by_name(&mut self, name: &str, value: bool) -> Result<()> {
        let vr = self.vr(name, VarType::Boolean)?;
        self.set_boolean(&[vr], &[value])
    }

    /// Reads one String variable by name.
    ///
    /// # Errors
    /// As [`Instance::get_real_by_name`].
    pub fn get_string_by_name(&mut self, name: &str) -> Result<String> {
        let vr = self.vr(name, VarType::String)?;
        let mut v = self.get_string(&[vr])?;
        v.pop()
            .ok_or_else(|| Error::InvalidValue("fmi2GetString returned no value".into()))
    }

    /// Writes one String variable by name.
    ///
    /// # Errors
    /// As [`Instance::set_real_by_name`], and [`Error::InvalidValue`].
    pub fn set_string_by_name(&mut self, name: &str, value: &str) -> Result<()> {
        let vr = self.vr(name, VarType::String)?;
        self.set_string(&[vr], &[value])
    }

    /// Reads any variable by name, typed by the model description.
    ///
    /// # Errors
    /// [`Error::UnknownVariable`], [`Error::Call`].
    pub fn get(&mut self, name: &str) -> Result<Value> {
        let ty = self.shared.model_description.variable(name)?.var_type();
        Ok(match ty {
            VarType::Real => Value::Real(self.get_real_by_name(name)?),
            VarType::Integer => Value::Integer(self.get_integer_by_name(name)?),
            VarType::Boolean => Value::Boolean(self.get_boolean_by_name(name)?),
            VarType::String => Value::String(self.get_string_by_name(name)?),
        })
    }

    /// Writes any variable by name; the value's type must match the variable's.
    ///
    /// # Errors
    /// [`Error::UnknownVariable`], [`Error::TypeMismatch`], [`Error::Call`].
    pub fn set(&mut self, name: &str, value: &Value) -> Result<()> {
        match value {
            Value::Real(v) => self.set_real_by_name(name, *v),
            Value::Integer(v) => self.set_integer_by_name(name, *v),
            Value::Boolean(v) => self.set_boolean_by_name(name, *v),
            Value::String(v) => self.set_string_by_name(name, v),
        }
    }

    fn require_state_capability(&self) -> Result<()> {
        if self
            .shared
            .model_description
            .co_simulation
            .can_get_and_set_fmu_state
        {
            Ok(())
        } else {
            Err(Error::NotSupported {
                capability: "canGetAndSetFMUstate",
            })
        }
    }

    fn slot_of(&self, handle: &StateHandle) -> Result<usize> {
        let live = handle.instance_id == self.id
            && handle.slot < self.states.len()
            && !self.states[handle.slot].is_null();
        if live {
            Ok(handle.slot)
        } else {
            Err(Error::InvalidState)
        }
    }

    fn store_state(&mut self, ptr: FmuStatePtr) -> StateHandle {
        let slot = if let Some(slot) = self.free_slots.pop() {
            self.states[slot] = ptr;
            slot
        } else {
            self.states.push(ptr);
            self.states.len() - 1
        };
        StateHandle {
            instance_id: self.id,
            slot,
        }
    }

    /// `fmi2GetFMUstate` into a new state.
    ///
    /// # Errors
    /// [`Error::NotSupported`], [`Error::MissingSymbol`], [`Error::Call`].
    pub fn save_state(&mut self) -> Result<StateHandle> {
        self.require_state_capability()?;
        self.guard(false)?;
        let f = self.shared.api.get_fmu_state.ok_or(Error::MissingSymbol {
            symbol: "fmi2GetFMUstate",
        })?;
        let mut ptr: FmuStatePtr = std::ptr::null_mut();
        // SAFETY: valid component; `ptr` is NULL so the FMU allocates a new state.
        let raw = unsafe { f(self.component, &mut ptr) };
        self.check("fmi2GetFMUstate", raw)?;
        if ptr.is_null() {
            return Err(Error::Call {
                function: "fmi2GetFMUstate",
                status: Status::Error,
                last_successful_time: None,
                last_message: Some("returned OK but no state".into()),
            });
        }
        Ok(self.store_state(ptr))
    }

    /// `fmi2GetFMUstate` into an existing state, which the FMU overwrites in place (no new
    /// allocation: the way to save and restore many times without growing memory).
    ///
    /// # Errors
    /// [`Error::InvalidState`], and as [`Instance::save_state`].
    pub fn update_state(&mut self, handle: &StateHandle) -> Result<()> {
        self.require_state_capability()?;
        self.guard(false)?;
        let slot = self.slot_of(handle)?;
        let f = self.shared.api.get_fmu_state.ok_or(Error::MissingSymbol {
            symbol: "fmi2GetFMUstate",
        })?;
        let mut ptr = self.states[slot];
        // SAFETY: valid component; `ptr` is a state this FMU returned, to be reused.
        let raw = unsafe { f(self.component, &mut ptr) };
        // Whatever the status, the FMU owns `ptr` now; keep what it gave back.
        if !ptr.is_null() {
            self.states[slot] = ptr;
        }
        self.check("fmi2GetFMUstate", raw).map(drop)
    }

    /// `fmi2SetFMUstate`: restores a saved state (also allowed after fmi2Error, to roll back).
    ///
    /// # Errors
    /// [`Error::InvalidState`], [`Error::NotSupported`], [`Error::MissingSymbol`],
    /// [`Error::Call`].
    pub fn restore_state(&mut self, handle: &StateHandle) -> Result<()> {
        self.require_state_capability()?;
        self.guard(true)?;
        let slot = self.slot_of(handle)?;
        let f = self.shared.api.set_fmu_state.ok_or(Error::MissingSymbol {
            symbol: "fmi2SetFMUstate",
        })?;
        // SAFETY: valid component and a live state of this instance.
        let raw = unsafe { f(self.component, self.states[slot]) };
        let was_error = self.phase == Phase::Error;
        self.check("fmi2SetFMUstate", raw)?;
        if was_error {
            // A successful restore makes the instance usable again (FMI 2.0.5 §2.1.3).
            self.phase = Phase::StepComplete;
        }
        Ok(())
    }

    /// `fmi2FreeFMUstate`.
    ///
    /// # Errors
    /// [`Error::InvalidState`], [`Error::MissingSymbol`], [`Error::Call`].
    pub fn free_state(&mut self, handle: StateHandle) -> Result<()> {
        let slot = self.slot_of(&handle)?;
        self.guard(true)?;
        let f = self.shared.api.free_fmu_state.ok_or(Error::MissingSymbol {
            symbol: "fmi2FreeFMUstate",
        })?;
        let mut ptr = self.states[slot];
        // SAFETY: valid component and a live state of this instance.
        let raw = unsafe { f(self.component, &mut ptr) };
        self.states[slot] = std::ptr::null_mut();
        self.free_slots.push(slot);
        self.check("fmi2FreeFMUstate", raw).map(drop)
    }

    fn require_serialize(&self) -> Result<()> {
        self.require_state_capability()?;
        if self
            .shared
            .model_description
            .co_simulation
            .can_serialize_fmu_state
        {
            Ok(())
        } else {
            Err(Error::NotSupported {
                capability: "canSerializeFMUstate",
            })
        }
    }

    /// `fmi2SerializedFMUstateSize` + `fmi2SerializeFMUstate`.
    ///
    /// # Errors
    /// [`Error::InvalidState`], [`Error::NotSupported`], [`Error::MissingSymbol`],
    /// [`Error::Call`].
    pub fn serialize_state(&mut self, handle: &StateHandle) -> Result<Vec<u8>> {
        self.require_serialize()?;
        self.guard(true)?;
        let slot = self.slot_of(handle)?;
        let size_fn = self
            .shared
            .api
            .serialized_fmu_state_size
            .ok_or(Error::MissingSymbol {
                symbol: "fmi2SerializedFMUstateSize",
            })?;
        let ser_fn = self
            .shared
            .api
            .serialize_fmu_state
            .ok_or(Error::MissingSymbol {
                symbol: "fmi2SerializeFMUstate",
            })?;
        let mut size = 0usize;
        // SAFETY: valid component, live state, out pointer.
        let raw = unsafe { size_fn(self.component, self.states[slot], &mut size) };
        self.check("fmi2SerializedFMUstateSize", raw)?;
        let mut bytes = vec![0u8; size];
        // SAFETY: the buffer holds `size` bytes as the FMU asked.
        let raw = unsafe {
            ser_fn(
                self.component,
                self.states[slot],
                bytes.as_mut_ptr().cast(),
                size,
            )
        };
        self.check("fmi2SerializeFMUstate", raw)?;
        Ok(bytes)
    }

    /// `fmi2DeSerializeFMUstate` into a new state of this instance.
    ///
    /// # Errors
    /// [`Error::NotSupported`], [`Error::MissingSymbol`], [`Error::Call`].
    pub fn deserialize_state(&mut self, bytes: &[u8]) -> Result<StateHandle> {
        self.require_serialize()?;
        self.guard(true)?;
        let f = self
            .shared
            .api
            .deserialize_fmu_state
            .ok_or(Error::MissingSymbol {
                symbol: "fmi2DeSerializeFMUstate",
            })?;
        let mut ptr: FmuStatePtr = std::ptr::null_mut();
        // SAFETY: the buffer holds `bytes.len()` bytes; `ptr` NULL asks for a new state.
        let raw = unsafe { f(self.component, bytes.as_ptr().cast(), bytes.len(), &mut ptr) };
        self.check("fmi2DeSerializeFMUstate", raw)?;
        if ptr.is_null() {
            return Err(Error::Call {
                function: "fmi2DeSerializeFMUstate",
                status: Status::Error,
                last_successful_time: None,
                last_message: Some("returned OK but no state".into()),
            });
        }
        Ok(self.store_state(ptr))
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
