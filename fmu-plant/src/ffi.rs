//! The C ABI: every `fmi2*` symbol of FMI 2.0 (common, Model Exchange and Co-Simulation), and
//! the only `extern "C"` code of the workspace.
//!
//! Each function is a shim: [`guard`] checks the instance pointer, the interface and the
//! allowed-state mask of [`Function`], catches panics (reported as `fmi2Error`, the instance
//! moves to the error state, the host survives), and maps an `fmi2Error` result to the error
//! state; inside, pointers and lengths are checked and turned into slices and `&str`, and one
//! safe method of [`PlantInstance`] does the work.
//!
//! # Safety (for every function)
//! The caller follows FMI 2.0.5: `c` is NULL or a pointer returned by `fmi2Instantiate` and not
//! yet freed; array arguments point to at least the given number of elements (or are NULL, which
//! is reported as an error when the count is not zero); strings are NUL-terminated; FMU-state
//! pointers come from this FMU. Calls on one instance are not concurrent.

use std::any::Any;
use std::ffi::{c_char, c_void, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};

use crate::instance::PlantInstance;
use crate::logger::Logger;
use crate::snapshot::Snapshot;
use crate::state_machine::{Function, Interface, ModelState};
use crate::types::{
    status_kind, Fmi2Boolean, Fmi2Byte, Fmi2CallbackFunctions, Fmi2Component, Fmi2FmuState,
    Fmi2Integer, Fmi2Real, Fmi2StatusKindRaw, Fmi2StatusRaw, Fmi2String, Fmi2TypeRaw,
    Fmi2ValueReference, InterfaceType, Status, FMI2_FALSE,
};

/// Marks a live instance allocated by this FMU (best-effort detection of foreign or freed
/// pointers; it cannot make a dangling pointer safe).
const INSTANCE_MAGIC: u64 = 0x01E5_F01A_20C0_5E00;

struct Boxed {
    magic: u64,
    instance: PlantInstance,
}

/// `fmi2EventInfo`.
#[repr(C)]
pub struct Fmi2EventInfo {
    /// `newDiscreteStatesNeeded`.
    pub new_discrete_states_needed: Fmi2Boolean,
    /// `terminateSimulation`.
    pub terminate_simulation: Fmi2Boolean,
    /// `nominalsOfContinuousStatesChanged`.
    pub nominals_of_continuous_states_changed: Fmi2Boolean,
    /// `valuesOfContinuousStatesChanged`.
    pub values_of_continuous_states_changed: Fmi2Boolean,
    /// `nextEventTimeDefined`.
    pub next_event_time_defined: Fmi2Boolean,
    /// `nextEventTime`.
    pub next_event_time: Fmi2Real,
}

fn panic_text(payload: &(dyn Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| (*s).to_owned())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic payload".to_owned())
}

/// Runs `body` on the instance behind `c` if `function` may be called now; the boundary
/// policy in one place (see the module docs).
pub fn guard_instance(
    instance: &mut PlantInstance,
    function: Function,
    body: impl FnOnce(&mut PlantInstance) -> Status,
) -> Status {
    let name = function.name();
    let wrong_interface = match (function.interface(), instance.interface()) {
        (Interface::ModelExchange, InterfaceType::CoSimulation) => Some("Co-Simulation"),
        (Interface::CoSimulation, InterfaceType::ModelExchange) => Some("Model Exchange"),
        _ => None,
    };
    if let Some(kind) = wrong_interface {
        instance.report(
            Status::Error,
            &format!("{name}: not available for a {kind} instance (illegal call sequence)"),
        );
        instance.set_state(ModelState::Error);
        return Status::Error;
    }
    let state = instance.state();
    if !function.allowed_in(state) {
        let hint = if function == Function::CancelStep {
            " (fmi2DoStep is synchronous: no step is ever in progress)"
        } else {
            ""
        };
        instance.report(
            Status::Error,
            &format!(
                "{name}: illegal call sequence: not allowed in state {}{hint}",
                state.name()
            ),
        );
        instance.set_state(ModelState::Error);
        return Status::Error;
    }
    let status = match catch_unwind(AssertUnwindSafe(|| body(&mut *instance))) {
        Ok(status) => status,
        Err(payload) => {
            instance.report(
                Status::Error,
                &format!(
                    "{name}: internal error (panic: {}); the instance is in the error state, roll back with fmi2SetFMUstate or call fmi2Reset",
                    panic_text(payload.as_ref())
                ),
            );
            Status::Error
        }
    };
    if status >= Status::Error && status != Status::Pending {
        instance.set_state(ModelState::Error);
    }
    let getter = matches!(
        function,
        Function::GetReal | Function::GetInteger | Function::GetBoolean | Function::GetString
    );
    if instance.logger().logging_on() && !getter {
        // Only with debug logging on (logEvents): a trace of the calls and their outcome.
        instance.report(
            Status::Ok,
            &format!(
                "{name} -> {status:?} (t = {} s, state {})",
                instance.core().time,
                instance.state().name()
            ),
        );
    }
    status
}

/// # Safety
/// `c` is NULL or a live instance of this FMU.
unsafe fn guard(
    c: Fmi2Component,
    function: Function,
    body: impl FnOnce(&mut PlantInstance) -> Status,
) -> Fmi2StatusRaw {
    if c.is_null() {
        return Status::Error.raw();
    }
    // SAFETY: by the caller contract `c` came from `fmi2Instantiate` (a `Box<Boxed>`), is not
    // freed and is not used concurrently; the magic check catches some misuse.
    let boxed = unsafe { &mut *c.cast::<Boxed>() };
    if boxed.magic != INSTANCE_MAGIC {
        return Status::Error.raw();
    }
    guard_instance(&mut boxed.instance, function, body).raw()
}

/// A slice from a C array, or an error naming the argument when it is NULL with `n > 0`.
///
/// # Safety
/// `p` is NULL or points to `n` initialized elements valid for the returned lifetime.
unsafe fn slice<'a, T>(
    inst: &PlantInstance,
    f: Function,
    what: &str,
    p: *const T,
    n: usize,
) -> Result<&'a [T], Status> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(inst.report(
            Status::Error,
            &format!("{}: {what} is NULL but its length is {n}", f.name()),
        ));
    }
    // SAFETY: non-null and, by the caller contract, valid for `n` elements.
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

/// Mutable twin of [`slice`].
///
/// # Safety
/// `p` is NULL or points to `n` writable elements valid for the returned lifetime.
unsafe fn slice_mut<'a, T>(
    inst: &PlantInstance,
    f: Function,
    what: &str,
    p: *mut T,
    n: usize,
) -> Result<&'a mut [T], Status> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(inst.report(
            Status::Error,
            &format!("{}: {what} is NULL but its length is {n}", f.name()),
        ));
    }
    // SAFETY: non-null and, by the caller contract, valid and writable for `n` elements.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// A writable out-parameter, or an error naming it when NULL.
///
/// # Safety
/// `p` is NULL or valid for writes.
unsafe fn out<'a, T>(
    inst: &PlantInstance,
    f: Function,
    what: &str,
    p: *mut T,
) -> Result<&'a mut T, Status> {
    // SAFETY: NULL is handled by `as_mut`; otherwise valid by the caller contract.
    unsafe { p.as_mut() }
        .ok_or_else(|| inst.report(Status::Error, &format!("{}: {what} is NULL", f.name())))
}

/// An FMU state created by this instance, or an error.
///
/// # Safety
/// Every address registered in `inst` is a live `Box<Snapshot>` (the boundary registers only
/// its own allocations and unregisters before freeing), so only registered pointers are
/// dereferenced.
unsafe fn snapshot_ref<'a>(
    inst: &PlantInstance,
    f: Function,
    s: Fmi2FmuState,
) -> Result<&'a mut Snapshot, Status> {
    if s.is_null() {
        return Err(inst.report(Status::Error, &format!("{}: FMUstate is NULL", f.name())));
    }
    if !inst.owns_state(s as usize) {
        return Err(inst.report(
            Status::Error,
            &format!(
                "{}: FMUstate {s:p} was not created by this instance or was already freed",
                f.name()
            ),
        ));
    }
    // SAFETY: registered, hence a live `Box<Snapshot>` allocated by this instance.
    let snap = unsafe { &mut *s.cast::<Snapshot>() };
    if snap.is_live() {
        Ok(snap)
    } else {
        Err(inst.report(
            Status::Error,
            &format!("{}: FMUstate is corrupted", f.name()),
        ))
    }
}

/// Stores `snap` in `*slot`: a new registered allocation when the slot is NULL, otherwise
/// the existing state of this instance is overwritten (FMI 2.0.5: reuse `*FMUstate`).
///
/// # Safety
/// As [`snapshot_ref`].
unsafe fn store_snapshot(
    inst: &mut PlantInstance,
    f: Function,
    slot: &mut Fmi2FmuState,
    snap: Snapshot,
) -> Result<Status, Status> {
    if slot.is_null() {
        let p = Box::into_raw(Box::new(snap));
        inst.register_state(p as usize);
        *slot = p.cast::<c_void>();
    } else {
        // SAFETY: forwarded contract.
        unsafe { snapshot_ref(inst, f, *slot) }?.overwrite(snap);
    }
    Ok(Status::Ok)
}

fn status_of(r: Result<Status, Status>) -> Status {
    r.unwrap_or_else(|s| s)
}

// ===== common functions ====================================================================

/// `fmi2GetTypesPlatform`: `"default"`.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

/// `fmi2GetVersion`: `"2.0"`.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// `fmi2SetDebugLogging`.
///
/// # Safety
/// See the module docs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: Fmi2Component,
    logging_on: Fmi2Boolean,
    n: usize,
    categories: *const Fmi2String,
) -> Fmi2StatusRaw {
    const F: Function = Function::SetDebugLogging;
    // SAFETY: module contract.
    unsafe {
        guard(c, F, |inst| {
            status_of((|| {
                let ptrs = slice(inst, F, "categories", categories, n)?;
                let mut names = Vec::with_capacity(n);
                for &p in ptrs {
                    if p.is_null() {
                        return Err(inst.report(
                            Status::Error,
                            "fmi2SetDebugLogging: a category name is NULL",
                        ));
                    }
                    // SAFETY: non-null NUL-terminated string by contract.
                    let s = CStr::from_ptr(p).to_str().map_err(|_| {
                        inst.report(
                            Status::Error,
                            "fmi2SetDebugLogging: a category name is not UTF-8",
                        )
                    })?;
                    names.push(s);
                }
                Ok(inst.set_debug_logging(logging_on != FMI2_FALSE, &names))
            })())
        })
    }
}

/// `fmi2Instantiate`: NULL (with a logged reason) on an empty name, an unknown `fmuType`, a
/// wrong GUID or a missing callbacks struct.
///
/// # Safety
/// See the module docs; `functions` is NULL or valid for the duration of the call.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: Fmi2String,
    fmu_type: Fmi2TypeRaw,
    fmu_guid: Fmi2String,
    _fmu_resource_location: Fmi2String,
    functions: *const Fmi2CallbackFunctions,
    _visible: Fmi2Boolean,
    logging_on: Fmi2Boolean,
) -> Fmi2Component {
    // SAFETY: `functions` is NULL or valid during this call; it is copied by value.
    let Some(callbacks) = (unsafe { functions.as_ref() }).copied() else {
        return std::ptr::null_mut();
    };
    let text = |p: Fmi2String| -> Option<String> {
        // SAFETY: NULL checked; otherwise a NUL-terminated string by contract.
        (!p.is_null()).then(|| unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
    };
    let name = text(instance_name).unwrap_or_default();
    let logger = Logger::new(
        callbacks.logger,
        callbacks.component_environment,
        &name,
        logging_on != FMI2_FALSE,
    );
    let result = catch_unwind(AssertUnwindSafe(|| -> Result<Box<Boxed>, String> {
        let interface = InterfaceType::from_raw(fmu_type)
            .ok_or_else(|| format!("fmi2Instantiate: fmuType = {fmu_type} is neither fmi2ModelExchange (0) nor fmi2CoSimulation (1)"))?;
        let guid = text(fmu_guid).ok_or_else(|| "fmi2Instantiate: fmuGUID is NULL".to_owned())?;
        if instance_name.is_null() {
            return Err("fmi2Instantiate: instanceName is NULL".to_owned());
        }
        let instance = PlantInstance::new(&name, interface, &guid, logger.clone())
            .map_err(|e| e.to_string())?;
        Ok(Box::new(Boxed {
            magic: INSTANCE_MAGIC,
            instance,
        }))
    }));
    match result {
        Ok(Ok(boxed)) => Box::into_raw(boxed).cast::<c_void>(),
        Ok(Err(message)) => {
            logger.log(Status::Error, &message);
            std::ptr::null_mut()
        }
        Err(payload) => {
            logger.log(
                Status::Error,
                &format!(
                    "fmi2Instantiate: internal error (panic: {})",
                    panic_text(payload.as_ref())
                ),
            );
            std::ptr::null_mut()
        }
    }
}

/// `fmi2FreeInstance`.
///
/// # Safety
/// See the module docs; `c` is not used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeInstance(c: Fmi2Component) {
    if c.is_null() {
        return;
    }
    // SAFETY: a live `Box<Boxed>` by contract; the magic check rejects some misuse.
    let boxed = unsafe { &mut *c.cast::<Boxed>() };
    if boxed.magic != INSTANCE_MAGIC {
        return;
    }
    boxed.magic = 0;
    // SAFETY: allocated by `Box::into_raw` in `fmi2Instantiate`, freed exactly once here.
    let mut owned = unsafe { Box::from_raw(c.cast::<Boxed>()) };
    // FMU states the importer did not free go with the instance (FMI 2.0.5: "frees all the
    // allocated memory ... allocated by the functions of the FMU interface").
    for address in owned.instance.take_states() {
        // SAFETY: registered addresses are live `Box<Snapshot>`s of this instance.
        drop(unsafe { Box::from_raw(address as *mut Snapshot) });
    }
    let _ = catch_unwind(AssertUnwindSafe(move || drop(owned)));
}

/// `fmi2SetupExperiment`.
///
/// # Safety
/// See the module docs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: Fmi2Component,
    tolerance_defined: Fmi2Boolean,
    tolerance: Fmi2Real,
    start_time: Fmi2Real,
    stop_time_defined: Fmi2Boolean,
    stop_time: Fmi2Real,
) -> Fmi2StatusRaw {
    // SAFETY: module contract.
    unsafe {
        guard(c, Function::SetupExperiment, |inst| {
            inst.setup_experiment(
                (tolerance_defined != FMI2_FALSE).then_some(tolerance),
                start_time,
                (stop_time_defined != FMI2_FALSE).then_some(stop_time),
            )
        })
    }
}

/// `fmi2EnterInitializationMode`.
///
/// # Safety
/// See the module docs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: Fmi2Component) -> Fmi2StatusRaw {
    // SAFETY: module contract.
    unsafe {
        guard(
            c,
            Function::EnterInitializationMode,
            PlantInstance::enter_initialization_mode,
        )
    }
}

/// `fmi2ExitInitializationMode`.
///
/// # Safety
/// See the module docs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: Fmi2Component) -> Fmi2StatusRaw {
    // SAFETY: module contract.
    unsafe {
        guard(
            c,
            Function::ExitInitializationMode,
            PlantInstance::exit_initialization_mode,
        )
    }
}

/// `fmi2Terminate`.
///
/// # Safety
/// See the module docs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Terminate(c: Fmi2Component) -> Fmi2StatusRaw {
    // SAFETY: module contract.
    unsafe { guard(c, Function::Terminate, PlantInstance::terminate) }
}

/// `fmi2Reset`.
///
/// # Safety
/// See the module docs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Reset(c: Fmi2Component) -> Fmi2StatusRaw {
    // SAFETY: module contract.
    unsafe { guard(c, Function::Reset, PlantInstance::reset) }
}

/// `fmi2GetReal`.
///
/// # Safety
/// See the module docs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetReal(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *mut Fmi2Real,
) -> Fmi2StatusRaw {
    const F: Function = Function::GetReal;
    // SAFETY: module contract.
    unsafe {
        guard(c, F, |inst| {
            status_of((|| {
                Ok(inst.get_real(
                    slice(inst, F, "vr", vr, nvr)?,
                    slice_mut(inst, F, "value", value, nvr)?,
                ))
            })())
        })
    }
}

/// `fmi2GetInteger`.
///
/// # Safety
/// See the module docs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetInteger(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *mut Fmi2Integer,
) -> Fmi2StatusRaw {
    const F: Function = Function::GetInteger;
    // SAFETY: module contract.
    unsafe {
        guard(c, F, |inst| {
            status_of((|| {
                Ok(inst.get_integer(
                    slice(inst, F, "vr", vr, nvr)?,
                    slice_mut(inst, F, "value", value, nvr)?,
                ))
            })())
        })
    }
}

/// `fmi2GetBoolean`: the FMU has no Boolean variables.
///
/// # Safety
/// See the module docs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    _value: *mut Fmi2Boolean,
) -> Fmi2StatusRaw {
    const F: Function = Function::GetBoolean;
    // SAFETY: module contract.
    unsafe {
        guard(c, F, |inst| {
            status_of((|| {
                Ok(inst.no_such_variables(F.name(), "Boolean", slice(inst, F, "vr", vr, nvr)?))
            })())
        })
    }
}

/// `fmi2GetString`: the FMU has no String variables.
///
/// # Safety
/// See the module docs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetString(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    _value: *mut Fmi2String,
) -> Fmi2StatusRaw {
    const F: Function = Function::GetString;
    // SAFETY: module contract.
    unsafe {
        guard(c, F, |inst| {
            status_of((|| {
                Ok(inst.no_such_variables(F.name(), "String", slice(inst, F, "vr", vr, nvr)?))
            })())
        })
    }
}

/// `fmi2SetReal`.
///
/// # Safety
/// See the module docs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetReal(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *const Fmi2Real,
) -> Fmi2StatusRaw {
    const F: Function = Function::SetReal;
    // SAFETY: module contract.
    unsafe {
        guard(c, F, |inst| {
            status_of((|| {
                Ok(inst.set_real(
                    slice(inst, F, "vr", vr, nvr)?,
                    slice(inst, F, "value", value, nvr)?,
                ))
            })())
        })
    }
}

/// `fmi2SetInteger`.
///
/// # Safety
/// See the module docs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetInteger(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *const Fmi2Integer,
) -> Fmi2StatusRaw {
    const F: Function = Function::SetInteger;
    // SAFETY: module contract.
    unsafe {
        guard(c, F, |inst| {
            status_of((|| {
                Ok(inst.set_integer(
                    slice(inst, F, "vr", vr, nvr)?,
                    slice(inst, F, "value", value, nvr)?,
                ))
            })())
        })
    }
}

/// `fmi2SetBoolean`: the FMU has no Boolean variables.
///
/// # Safety
/// See the module docs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    _value: *const Fmi2Boolean,
) -> Fmi2StatusRaw {
    const F: Function = Function::SetBoolean;
    // SAFETY: module contract.
    unsafe {
        guard(c, F, |inst| {
            status_of((|| {
                Ok(inst.no_such_variables(F.name(), "Boolean", slice(inst, F, "vr", vr, nvr)?))
            })())
        })
    }
}

/// `fmi2SetString`: the FMU has no String variables.
///
/// # Safety
/// See the module docs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetString(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    _value: *const Fmi2String,
) -> Fmi2StatusRaw {
    const F: Function = Function::SetString;
    // SAFETY: module contract.
    unsafe {
        guard(c, F, |inst| {
            status_of((|| {
                Ok(inst.no_such_variables(F.name(), "String", slice(inst, F, "vr", vr, nvr)?))
            })())
        })
    }
}

/// `fmi2GetFMUstate`: reuses `*FMUstate` when it is not NULL.
///
/// # Safety
/// See the module docs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetFMUstate(
    c: Fmi2Component,
    state: *mut Fmi2FmuState,
) -> Fmi2StatusRaw {
    const F: Function = Function::GetFmuState;
    // SAFETY: module contract.
    unsafe {
        guard(c, F, |inst| {
            status_of((|| {
                let slot = out(inst, F, "FMUstate", state)?;
                let snap = inst.snapshot();
                store_snapshot(inst, F, slot, snap)
            })())
        })
    }
}

/// `fmi2SetFMUstate`.
///
/// # Safety
/// See the module docs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetFMUstate(c: Fmi2Component, state: Fmi2FmuState) -> Fmi2StatusRaw {
    const F: Function = Function::SetFmuState;
    // SAFETY: module contract.
    unsafe {
        guard(c, F, |inst| {
            status_of((|| {
                let snap = snapshot_ref(inst, F, state)?.clone();
                Ok(inst.restore(&snap))
            })())
        })
    }
}

/// `fmi2FreeFMUstate`: frees `*FMUstate` and sets it to NULL (NULL: nothing to do).
///
/// # Safety
/// See the module docs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeFMUstate(
    c: Fmi2Component,
    state: *mut Fmi2FmuState,
) -> Fmi2StatusRaw {
    const F: Function = Function::FreeFmuState;
    // SAFETY: module contract.
    unsafe {
        guard(c, F, |inst| {
            status_of((|| {
                let slot = out(inst, F, "FMUstate", state)?;
                if slot.is_null() {
                    return Ok(Status::Ok);
                }
                snapshot_ref(inst, F, *slot)?.kill();
                inst.unregister_state(*slot as usize);
                // SAFETY: allocated by `Box::into_raw` in `fmi2GetFMUstate` or
                // `fmi2DeSerializeFMUstate`, freed once here; the slot is cleared.
                drop(Box::from_raw(slot.cast::<Snapshot>()));
                *slot = std::ptr::null_mut();
                Ok(Status::Ok)
            })())
        })
    }
}

/// `fmi2SerializedFMUstateSize`.
///
/// # Safety
/// See the module docs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: Fmi2Component,
    state: Fmi2FmuState,
    size: *mut usize,
) -> Fmi2StatusRaw {
    const F: Function = Function::SerializedFmuStateSize;
    // SAFETY: module contract.
    unsafe {
        guard(c, F, |inst| {
            status_of((|| {
                snapshot_ref(inst, F, state)?;
                *out(inst, F, "size", size)? = Snapshot::serialized_size();
                Ok(Status::Ok)
            })())
        })
    }
}

/// `fmi2SerializeFMUstate`.
///
/// # Safety
/// See the module docs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: Fmi2Component,
    state: Fmi2FmuState,
    bytes: *mut Fmi2Byte,
    size: usize,
) -> Fmi2StatusRaw {
    const F: Function = Function::SerializeFmuState;
    // SAFETY: module contract.
    unsafe {
        guard(c, F, |inst| {
            status_of((|| {
                let data = snapshot_ref(inst, F, state)?.serialize();
                if size < data.len() {
                    return Err(inst.report(
                        Status::Error,
                        &format!("fmi2SerializeFMUstate: size = {size} is smaller than fmi2SerializedFMUstateSize = {}", data.len()),
                    ));
                }
                let buf = slice_mut(inst, F, "serializedState", bytes.cast::<u8>(), data.len())?;
                buf.copy_from_slice(&data);
                Ok(Status::Ok)
            })())
        })
    }
}

/// `fmi2DeSerializeFMUstate`: reuses `*FMUstate` when it is not NULL.
///
/// # Safety
/// See the module docs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: Fmi2Component,
    bytes: *const Fmi2Byte,
    size: usize,
    state: *mut Fmi2FmuState,
) -> Fmi2StatusRaw {
    const F: Function = Function::DeSerializeFmuState;
    // SAFETY: module contract.
    unsafe {
        guard(c, F, |inst| {
            status_of((|| {
                let data = slice(inst, F, "serializedState", bytes.cast::<u8>(), size)?;
                let slot = out(inst, F, "FMUstate", state)?;
                let snap = inst.deserialize(data)?;
                store_snapshot(inst, F, slot, snap)
            })())
        })
    }
}

/// `fmi2GetDirectionalDerivative`: exact, by forward-mode AD.
///
/// # Safety
/// See the module docs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: Fmi2Component,
    unknown_refs: *const Fmi2ValueReference,
    n_unknown: usize,
    known_refs: *const Fmi2ValueReference,
    n_known: usize,
    dv_known: *const Fmi2Real,
    dv_unknown: *mut Fmi2Real,
) -> Fmi2StatusRaw {
    const F: Function = Function::GetDirectionalDerivative;
    // SAFETY: module contract.
    unsafe {
        guard(c, F, |inst| {
            status_of((|| {
                let unknowns = slice(inst, F, "vUnknown_ref", unknown_refs, n_unknown)?;
                let knowns = slice(inst, F, "vKnown_ref", known_refs, n_known)?;
                let seeds = slice(inst, F, "dvKnown", dv_known, n_known)?;
                let result = slice_mut(inst, F, "dvUnknown", dv_unknown, n_unknown)?;
                Ok(inst.directional_derivative(unknowns, knowns, seeds, result))
            })())
        })
    }
}

// ===== Model Exchange =======================================================================

/// `fmi2EnterEventMode`.
///
/// # Safety
/// See the module docs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterEventMode(c: Fmi2Component) -> Fmi2StatusRaw {
    // SAFETY: module contract.
    unsafe { guard(c, Function::EnterEventMode, PlantInstance::enter_event_mode) }
}

/// `fmi2NewDiscreteStates`: the plant has no events, so nothing changes.
///
/// # Safety
/// See the module docs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2NewDiscreteStates(
    c: Fmi2Component,
    info: *mut Fmi2EventInfo,
) -> Fmi2StatusRaw {
    const F: Function = Function::NewDiscreteStates;
    // SAFETY: module contract.
    unsafe {
        guard(c, F, |inst| {
            status_of((|| {
                *out(inst, F, "fmi2eventInfo", info)? = Fmi2EventInfo {
                    new_discrete_states_needed: FMI2_FALSE,
                    terminate_simulation: FMI2_FALSE,
                    nominals_of_continuous_states_changed: FMI2_FALSE,
                    values_of_continuous_states_changed: FMI2_FALSE,
                    next_event_time_defined: FMI2_FALSE,
                    next_event_time: 0.0,
                };
                Ok(Status::Ok)
            })())
        })
    }
}

/// `fmi2EnterContinuousTimeMode`.
///
/// # Safety
/// See the module docs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(c: Fmi2Component) -> Fmi2StatusRaw {
    // SAFETY: module contract.
    unsafe {
        guard(
            c,
            Function::EnterContinuousTimeMode,
            PlantInstance::enter_continuous_time_mode,
        )
    }
}

/// `fmi2CompletedIntegratorStep`: never requests an event or termination.
///
/// # Safety
/// See the module docs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
    c: Fmi2Component,
    _no_set_fmu_state_prior: Fmi2Boolean,
    enter_event_mode: *mut Fmi2Boolean,
    terminate_simulation: *mut Fmi2Boolean,
) -> Fmi2StatusRaw {
    const F: Function = Function::CompletedIntegratorStep;
    // SAFETY: module contract.
    unsafe {
        guard(c, F, |inst| {
            status_of((|| {
                *out(inst, F, "enterEventMode", enter_event_mode)? = FMI2_FALSE;
                *out(inst, F, "terminateSimulation", terminate_simulation)? = FMI2_FALSE;
                Ok(Status::Ok)
            })())
        })
    }
}

/// `fmi2SetTime`.
///
/// # Safety
/// See the module docs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetTime(c: Fmi2Component, time: Fmi2Real) -> Fmi2StatusRaw {
    // SAFETY: module contract.
    unsafe { guard(c, Function::SetTime, |inst| inst.set_time(time)) }
}

/// `fmi2SetContinuousStates`.
///
/// # Safety
/// See the module docs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetContinuousStates(
    c: Fmi2Component,
    x: *const Fmi2Real,
    nx: usize,
) -> Fmi2StatusRaw {
    const F: Function = Function::SetContinuousStates;
    // SAFETY: module contract.
    unsafe {
        guard(c, F, |inst| {
            status_of((|| {
                Ok(inst.set_continuous_states(slice(inst, F, "x", x, nx)?))
            })())
        })
    }
}

/// `fmi2GetDerivatives`.
///
/// # Safety
/// See the module docs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetDerivatives(
    c: Fmi2Component,
    dx: *mut Fmi2Real,
    nx: usize,
) -> Fmi2StatusRaw {
    const F: Function = Function::GetDerivatives;
    // SAFETY: module contract.
    unsafe {
        guard(c, F, |inst| {
            status_of((|| {
                Ok(inst.get_derivatives(slice_mut(inst, F, "derivatives", dx, nx)?))
            })())
        })
    }
}

/// `fmi2GetEventIndicators`: the FMU has none (`ni` must be 0).
///
/// # Safety
/// See the module docs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetEventIndicators(
    c: Fmi2Component,
    z: *mut Fmi2Real,
    ni: usize,
) -> Fmi2StatusRaw {
    const F: Function = Function::GetEventIndicators;
    // SAFETY: module contract.
    unsafe {
        guard(c, F, |inst| {
            status_of((|| {
                Ok(inst.get_event_indicators(slice_mut(inst, F, "eventIndicators", z, ni)?))
            })())
        })
    }
}

/// `fmi2GetContinuousStates`.
///
/// # Safety
/// See the module docs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetContinuousStates(
    c: Fmi2Component,
    x: *mut Fmi2Real,
    nx: usize,
) -> Fmi2StatusRaw {
    const F: Function = Function::GetContinuousStates;
    // SAFETY: module contract.
    unsafe {
        guard(c, F, |inst| {
            status_of((|| {
                Ok(inst.get_continuous_states(slice_mut(inst, F, "x", x, nx)?))
            })())
        })
    }
}

/// `fmi2GetNominalsOfContinuousStates`.
///
/// # Safety
/// See the module docs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(
    c: Fmi2Component,
    x: *mut Fmi2Real,
    nx: usize,
) -> Fmi2StatusRaw {
    const F: Function = Function::GetNominalsOfContinuousStates;
    // SAFETY: module contract.
    unsafe {
        guard(c, F, |inst| {
            status_of((|| {
                Ok(inst.get_nominals(slice_mut(inst, F, "x_nominal", x, nx)?))
            })())
        })
    }
}

// ===== Co-Simulation ========================================================================

/// `fmi2SetRealInputDerivatives`: not supported (`canInterpolateInputs=false`).
///
/// # Safety
/// See the module docs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: Fmi2Component,
    _vr: *const Fmi2ValueReference,
    nvr: usize,
    _order: *const Fmi2Integer,
    _value: *const Fmi2Real,
) -> Fmi2StatusRaw {
    // SAFETY: module contract.
    unsafe {
        guard(c, Function::SetRealInputDerivatives, |inst| {
            if nvr == 0 {
                Status::Ok
            } else {
                inst.report(
                    Status::Error,
                    "fmi2SetRealInputDerivatives: not supported (canInterpolateInputs=false)",
                )
            }
        })
    }
}

/// `fmi2GetRealOutputDerivatives`: not supported (`maxOutputDerivativeOrder=0`).
///
/// # Safety
/// See the module docs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: Fmi2Component,
    _vr: *const Fmi2ValueReference,
    nvr: usize,
    _order: *const Fmi2Integer,
    _value: *mut Fmi2Real,
) -> Fmi2StatusRaw {
    // SAFETY: module contract.
    unsafe {
        guard(c, Function::GetRealOutputDerivatives, |inst| {
            if nvr == 0 {
                Status::Ok
            } else {
                inst.report(
                    Status::Error,
                    "fmi2GetRealOutputDerivatives: not supported (maxOutputDerivativeOrder=0)",
                )
            }
        })
    }
}

/// `fmi2DoStep`.
///
/// # Safety
/// See the module docs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DoStep(
    c: Fmi2Component,
    current_communication_point: Fmi2Real,
    communication_step_size: Fmi2Real,
    _no_set_fmu_state_prior: Fmi2Boolean,
) -> Fmi2StatusRaw {
    // SAFETY: module contract.
    unsafe {
        guard(c, Function::DoStep, |inst| {
            inst.do_step(current_communication_point, communication_step_size)
        })
    }
}

/// `fmi2CancelStep`: steps are synchronous, so this is always an illegal call.
///
/// # Safety
/// See the module docs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2CancelStep(c: Fmi2Component) -> Fmi2StatusRaw {
    // SAFETY: module contract.
    unsafe { guard(c, Function::CancelStep, |_| Status::Error) }
}

fn unavailable(inst: &PlantInstance, f: Function, kind: Fmi2StatusKindRaw) -> Status {
    inst.report(
        Status::Error,
        &format!(
            "{}: status kind {kind} is not available from this function",
            f.name()
        ),
    )
}

/// `fmi2GetStatus`: no kind applies (steps are never pending).
///
/// # Safety
/// See the module docs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStatus(
    c: Fmi2Component,
    kind: Fmi2StatusKindRaw,
    value: *mut Fmi2StatusRaw,
) -> Fmi2StatusRaw {
    const F: Function = Function::GetStatus;
    // SAFETY: module contract.
    unsafe {
        guard(c, F, |inst| {
            status_of((|| {
                let v = out(inst, F, "value", value)?;
                if kind == status_kind::DO_STEP_STATUS {
                    *v = if inst.state() == ModelState::StepFailed {
                        Status::Discard
                    } else {
                        Status::Ok
                    }
                    .raw();
                    Ok(Status::Ok)
                } else {
                    Ok(unavailable(inst, F, kind))
                }
            })())
        })
    }
}

/// `fmi2GetRealStatus`: `fmi2LastSuccessfulTime`.
///
/// # Safety
/// See the module docs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: Fmi2Component,
    kind: Fmi2StatusKindRaw,
    value: *mut Fmi2Real,
) -> Fmi2StatusRaw {
    const F: Function = Function::GetRealStatus;
    // SAFETY: module contract.
    unsafe {
        guard(c, F, |inst| {
            status_of((|| {
                let v = out(inst, F, "value", value)?;
                if kind == status_kind::LAST_SUCCESSFUL_TIME {
                    *v = inst.core().last_successful_time;
                    Ok(Status::Ok)
                } else {
                    Ok(unavailable(inst, F, kind))
                }
            })())
        })
    }
}

/// `fmi2GetIntegerStatus`: no integer status kind exists in FMI 2.0.
///
/// # Safety
/// See the module docs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: Fmi2Component,
    kind: Fmi2StatusKindRaw,
    _value: *mut Fmi2Integer,
) -> Fmi2StatusRaw {
    // SAFETY: module contract.
    unsafe {
        guard(c, Function::GetIntegerStatus, |inst| {
            unavailable(inst, Function::GetIntegerStatus, kind)
        })
    }
}

/// `fmi2GetBooleanStatus`: `fmi2Terminated` (always false: the plant never ends a simulation).
///
/// # Safety
/// See the module docs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: Fmi2Component,
    kind: Fmi2StatusKindRaw,
    value: *mut Fmi2Boolean,
) -> Fmi2StatusRaw {
    const F: Function = Function::GetBooleanStatus;
    // SAFETY: module contract.
    unsafe {
        guard(c, F, |inst| {
            status_of((|| {
                let v = out(inst, F, "value", value)?;
                if kind == status_kind::TERMINATED {
                    *v = FMI2_FALSE;
                    Ok(Status::Ok)
                } else {
                    Ok(unavailable(inst, F, kind))
                }
            })())
        })
    }
}

/// `fmi2GetStringStatus`: no kind applies (steps are never pending).
///
/// # Safety
/// See the module docs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: Fmi2Component,
    kind: Fmi2StatusKindRaw,
    _value: *mut Fmi2String,
) -> Fmi2StatusRaw {
    // SAFETY: module contract.
    unsafe {
        guard(c, Function::GetStringStatus, |inst| {
            unavailable(inst, Function::GetStringStatus, kind)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn instance() -> PlantInstance {
        let plant = plant_model::Plant::default();
        let op = plant.nominal().expect("nominal");
        let guid = crate::model_description::guid(&crate::variables::table(&op, &plant.params));
        PlantInstance::new("t", InterfaceType::CoSimulation, &guid, Logger::silent("t"))
            .expect("instance")
    }

    #[test]
    fn a_panic_is_caught_and_becomes_fmi2_error() {
        let mut inst = instance();
        let status = guard_instance(&mut inst, Function::SetReal, |_| panic!("deliberate"));
        assert_eq!(status, Status::Error);
        assert_eq!(inst.state(), ModelState::Error);
        // Recovery: fmi2Reset is still allowed and works.
        assert_eq!(
            guard_instance(&mut inst, Function::Reset, PlantInstance::reset),
            Status::Ok
        );
        assert_eq!(inst.state(), ModelState::Instantiated);
    }

    #[test]
    fn illegal_sequence_is_refused_without_running_the_body() {
        let mut inst = instance();
        let mut ran = false;
        let status = guard_instance(&mut inst, Function::DoStep, |_| {
            ran = true;
            Status::Ok
        });
        assert_eq!(status, Status::Error);
        assert!(!ran);
        assert_eq!(inst.state(), ModelState::Error);
    }

    #[test]
    fn functions_of_the_other_interface_are_refused() {
        let mut inst = instance();
        assert_eq!(
            guard_instance(&mut inst, Function::SetTime, |i| i.set_time(1.0)),
            Status::Error
        );
    }
}
