//! The FMI 2.0 C ABI (fmi2FunctionTypes.h, fmi2TypesPlatform.h) and the table of function
//! pointers loaded from an FMU binary.
//!
//! C enums are kept as `c_int` at the boundary and converted with [`Status::from_raw`](crate::Status), so an FMU
//! returning an out-of-range value cannot create an invalid Rust enum.

use std::ffi::{c_char, c_int, c_uint, c_void};
use std::path::Path;

use libloading::Library;

use crate::error::{Error, Result};

pub(crate) type Component = *mut c_void;
pub(crate) type FmuStatePtr = *mut c_void;
pub(crate) type ValueReference = c_uint;

/// `fmi2CoSimulation` in `fmi2Type`.
pub(crate) const FMI2_CO_SIMULATION: c_int = 1;
/// `fmi2LastSuccessfulTime` in `fmi2StatusKind`.
pub(crate) const FMI2_LAST_SUCCESSFUL_TIME: c_int = 2;
/// `fmi2Terminated` in `fmi2StatusKind`.
pub(crate) const FMI2_TERMINATED: c_int = 3;

/// `fmi2CallbackLogger`: C-variadic (printf-style).
pub(crate) type Logger = unsafe extern "C" fn(
    env: *mut c_void,
    instance_name: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
    ...
);
pub(crate) type AllocateMemory = unsafe extern "C" fn(n: usize, size: usize) -> *mut c_void;
pub(crate) type FreeMemory = unsafe extern "C" fn(ptr: *mut c_void);
pub(crate) type StepFinished = unsafe extern "C" fn(env: *mut c_void, status: c_int);

/// `fmi2CallbackFunctions`.
#[repr(C)]
pub(crate) struct CallbackFunctions {
    pub logger: Option<Logger>,
    pub allocate_memory: Option<AllocateMemory>,
    pub free_memory: Option<FreeMemory>,
    pub step_finished: Option<StepFinished>,
    pub component_environment: *mut c_void,
}

// SAFETY: function pointers and an opaque environment pointer, never written after
// `fmi2Instantiate` and read only by the FMU; the environment is the instance's `LogEnv`, which
// is thread-safe (a mutex). Shared with a step that runs on another thread (`watchdog`).
unsafe impl Send for CallbackFunctions {}
unsafe impl Sync for CallbackFunctions {}

unsafe extern "C" {
    // The C allocator, handed to the FMU as allocateMemory/freeMemory (FMI 2.0 requires both).
    pub(crate) fn calloc(n: usize, size: usize) -> *mut c_void;
    pub(crate) fn free(ptr: *mut c_void);
}

type FnInstantiate = unsafe extern "C" fn(
    *const c_char,
    c_int,
    *const c_char,
    *const c_char,
    *const CallbackFunctions,
    c_int,
    c_int,
) -> Component;
type FnComponent = unsafe extern "C" fn(Component) -> c_int;
type FnFree = unsafe extern "C" fn(Component);
type FnSetDebugLogging =
    unsafe extern "C" fn(Component, c_int, usize, *const *const c_char) -> c_int;
type FnSetupExperiment = unsafe extern "C" fn(Component, c_int, f64, f64, c_int, f64) -> c_int;
type FnGetReal = unsafe extern "C" fn(Component, *const ValueReference, usize, *mut f64) -> c_int;
type FnSetReal = unsafe extern "C" fn(Component, *const ValueReference, usize, *const f64) -> c_int;
type FnGetInt = unsafe extern "C" fn(Component, *const ValueReference, usize, *mut c_int) -> c_int;
type FnSetInt =
    unsafe extern "C" fn(Component, *const ValueReference, usize, *const c_int) -> c_int;
type FnGetString =
    unsafe extern "C" fn(Component, *const ValueReference, usize, *mut *const c_char) -> c_int;
type FnSetString =
    unsafe extern "C" fn(Component, *const ValueReference, usize, *const *const c_char) -> c_int;
type FnGetState = unsafe extern "C" fn(Component, *mut FmuStatePtr) -> c_int;
type FnSetState = unsafe extern "C" fn(Component, FmuStatePtr) -> c_int;
type FnSerializedSize = unsafe extern "C" fn(Component, FmuStatePtr, *mut usize) -> c_int;
type FnSerialize = unsafe extern "C" fn(Component, FmuStatePtr, *mut c_char, usize) -> c_int;
type FnDeserialize =
    unsafe extern "C" fn(Component, *const c_char, usize, *mut FmuStatePtr) -> c_int;
type FnDoStep = unsafe extern "C" fn(Component, f64, f64, c_int) -> c_int;
type FnGetRealStatus = unsafe extern "C" fn(Component, c_int, *mut f64) -> c_int;
type FnGetBooleanStatus = unsafe extern "C" fn(Component, c_int, *mut c_int) -> c_int;
type FnGetStringPtr = unsafe extern "C" fn() -> *const c_char;
type FnGetDirectionalDerivative = unsafe extern "C" fn(
    Component,
    *const ValueReference,
    usize,
    *const ValueReference,
    usize,
    *const f64,
    *mut f64,
) -> c_int;

/// Function pointers of one loaded FMU binary. The pointers stay valid while `_library` lives,
/// which this struct guarantees by owning it (and the struct lives in an `Arc` shared by all
/// instances).
pub(crate) struct Api {
    pub get_version: FnGetStringPtr,
    pub get_types_platform: FnGetStringPtr,
    pub set_debug_logging: FnSetDebugLogging,
    pub instantiate: FnInstantiate,
    pub free_instance: FnFree,
    pub setup_experiment: FnSetupExperiment,
    pub enter_initialization_mode: FnComponent,
    pub exit_initialization_mode: FnComponent,
    pub terminate: FnComponent,
    pub reset: FnComponent,
    pub get_real: FnGetReal,
    pub get_integer: FnGetInt,
    pub get_boolean: FnGetInt,
    pub get_string: FnGetString,
    pub set_real: FnSetReal,
    pub set_integer: FnSetInt,
    pub set_boolean: FnSetInt,
    pub set_string: FnSetString,
    pub do_step: FnDoStep,
    // Optional: an FMU without the capability may still omit them; a call then reports
    // `Error::MissingSymbol`.
    pub get_fmu_state: Option<FnGetState>,
    pub set_fmu_state: Option<FnSetState>,
    pub free_fmu_state: Option<FnGetState>,
    pub serialized_fmu_state_size: Option<FnSerializedSize>,
    pub serialize_fmu_state: Option<FnSerialize>,
    pub deserialize_fmu_state: Option<FnDeserialize>,
    pub get_real_status: Option<FnGetRealStatus>,
    pub get_boolean_status: Option<FnGetBooleanStatus>,
    pub cancel_step: Option<FnComponent>,
    pub get_directional_derivative: Option<FnGetDirectionalDerivative>,
    _library: Library,
}

/// Copies a symbol's value (a function pointer) out of the library.
///
/// # Safety
/// `T` must be the function pointer type the FMI 2.0 headers give for `name`.
unsafe fn required<T: Copy>(lib: &Library, name: &'static str) -> Result<T> {
    // SAFETY: forwarded from the caller.
    unsafe { optional(lib, name) }.ok_or(Error::MissingSymbol { symbol: name })
}

/// # Safety
/// As for [`required`].
unsafe fn optional<T: Copy>(lib: &Library, name: &'static str) -> Option<T> {
    // SAFETY: the caller guarantees the type; the pointer is copied and used only while the
    // library is alive (it is moved into the same `Api`).
    unsafe { lib.get::<T>(name.as_bytes()).ok().map(|s| *s) }
}

impl Api {
    /// Loads the shared library and resolves the FMI 2.0 Co-Simulation functions.
    pub(crate) fn load(path: &Path) -> Result<Self> {
        // SAFETY: loading a library runs its initialisers; an FMU binary is trusted code by the
        // nature of FMI (the user chose to run it).
        let library = unsafe { Library::new(path) }.map_err(|source| Error::Load {
            path: path.to_path_buf(),
            source,
        })?;
        // SAFETY: each type below is the one of fmi2FunctionTypes.h for that name.
        unsafe {
            Ok(Self {
                get_version: required(&library, "fmi2GetVersion")?,
                get_types_platform: required(&library, "fmi2GetTypesPlatform")?,
                set_debug_logging: required(&library, "fmi2SetDebugLogging")?,
                instantiate: required(&library, "fmi2Instantiate")?,
                free_instance: required(&library, "fmi2FreeInstance")?,
                setup_experiment: required(&library, "fmi2SetupExperiment")?,
                enter_initialization_mode: required(&library, "fmi2EnterInitializationMode")?,
                exit_initialization_mode: required(&library, "fmi2ExitInitializationMode")?,
                terminate: required(&library, "fmi2Terminate")?,
                reset: required(&library, "fmi2Reset")?,
                get_real: required(&library, "fmi2GetReal")?,
                get_integer: required(&library, "fmi2GetInteger")?,
                get_boolean: required(&library, "fmi2GetBoolean")?,
                get_string: required(&library, "fmi2GetString")?,
                set_real: required(&library, "fmi2SetReal")?,
                set_integer: required(&library, "fmi2SetInteger")?,
                set_boolean: required(&library, "fmi2SetBoolean")?,
                set_string: required(&library, "fmi2SetString")?,
                do_step: required(&library, "fmi2DoStep")?,
                get_fmu_state: optional(&library, "fmi2GetFMUstate"),
                set_fmu_state: optional(&library, "fmi2SetFMUstate"),
                free_fmu_state: optional(&library, "fmi2FreeFMUstate"),
                serialized_fmu_state_size: optional(&library, "fmi2SerializedFMUstateSize"),
                serialize_fmu_state: optional(&library, "fmi2SerializeFMUstate"),
                deserialize_fmu_state: optional(&library, "fmi2DeSerializeFMUstate"),
                get_real_status: optional(&library, "fmi2GetRealStatus"),
                get_boolean_status: optional(&library, "fmi2GetBooleanStatus"),
                cancel_step: optional(&library, "fmi2CancelStep"),
                get_directional_derivative: optional(&library, "fmi2GetDirectionalDerivative"),
                _library: library,
            })
        }
    }
}
