//! The FMI 2.0 C types (`fmi2TypesPlatform.h`, `fmi2FunctionTypes.h`), mapped as measured in
//! `fmi-notes.md` §2.2: plain C integers for enumerations (never transmuted into Rust enums),
//! raw pointers for handles.

use std::ffi::{c_char, c_int, c_uint, c_void};

/// `fmi2Component`: the instance handle returned by `fmi2Instantiate`.
pub type Fmi2Component = *mut c_void;
/// `fmi2ComponentEnvironment`: the importer's opaque pointer passed back to its callbacks.
pub type Fmi2ComponentEnvironment = *mut c_void;
/// `fmi2FMUstate`: an opaque snapshot handle.
pub type Fmi2FmuState = *mut c_void;
/// `fmi2ValueReference`.
pub type Fmi2ValueReference = c_uint;
/// `fmi2Real`.
pub type Fmi2Real = f64;
/// `fmi2Integer`.
pub type Fmi2Integer = c_int;
/// `fmi2Boolean` (`fmi2True` = 1, `fmi2False` = 0).
pub type Fmi2Boolean = c_int;
/// `fmi2String`.
pub type Fmi2String = *const c_char;
/// `fmi2Byte`.
pub type Fmi2Byte = c_char;

/// `fmi2True`.
pub const FMI2_TRUE: Fmi2Boolean = 1;
/// `fmi2False`.
pub const FMI2_FALSE: Fmi2Boolean = 0;

/// `fmi2Status` as a C int.
pub type Fmi2StatusRaw = c_int;
/// `fmi2Type` as a C int: 0 = `fmi2ModelExchange`, 1 = `fmi2CoSimulation`.
pub type Fmi2TypeRaw = c_int;
/// `fmi2StatusKind` as a C int.
pub type Fmi2StatusKindRaw = c_int;

/// `fmi2CallbackLogger`: C-variadic; Rust may call it but not define it.
pub type Fmi2CallbackLogger = unsafe extern "C" fn(
    Fmi2ComponentEnvironment,
    Fmi2String,
    Fmi2StatusRaw,
    Fmi2String,
    Fmi2String,
    ...
);
/// `fmi2CallbackAllocateMemory`.
pub type Fmi2CallbackAllocateMemory = unsafe extern "C" fn(usize, usize) -> *mut c_void;
/// `fmi2CallbackFreeMemory`.
pub type Fmi2CallbackFreeMemory = unsafe extern "C" fn(*mut c_void);
/// `fmi2StepFinished`.
pub type Fmi2StepFinished = unsafe extern "C" fn(Fmi2ComponentEnvironment, Fmi2StatusRaw);

/// `fmi2CallbackFunctions`, copied by value at instantiation (FMI 2.0.5 §2.1.5: pointers passed
/// to `fmi2Instantiate` are only valid during the call).
#[repr(C)]
#[derive(Clone, Copy)]
pub struct Fmi2CallbackFunctions {
    /// Logger (may be NULL: the instance then stays silent).
    pub logger: Option<Fmi2CallbackLogger>,
    /// Not used: the FMU allocates with Rust's allocator (`canNotUseMemoryManagementFunctions`).
    pub allocate_memory: Option<Fmi2CallbackAllocateMemory>,
    /// Not used, see `allocate_memory`.
    pub free_memory: Option<Fmi2CallbackFreeMemory>,
    /// Not used: `fmi2DoStep` is synchronous.
    pub step_finished: Option<Fmi2StepFinished>,
    /// Passed back as the first argument of the logger.
    pub component_environment: Fmi2ComponentEnvironment,
}

/// `fmi2Status`, ordered from best to worst so that "the worst status wins" is `max`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Status {
    /// `fmi2OK`.
    Ok = 0,
    /// `fmi2Warning`.
    Warning = 1,
    /// `fmi2Discard`.
    Discard = 2,
    /// `fmi2Error`.
    Error = 3,
    /// `fmi2Fatal`.
    Fatal = 4,
    /// `fmi2Pending` (never produced: no asynchronous steps).
    Pending = 5,
}

impl Status {
    /// The C value.
    #[must_use]
    pub const fn raw(self) -> Fmi2StatusRaw {
        self as Fmi2StatusRaw
    }

    /// The category name used when logging a message of this status.
    #[must_use]
    pub const fn category(self) -> &'static str {
        match self {
            Self::Ok | Self::Pending => "logEvents",
            Self::Warning => "logStatusWarning",
            Self::Discard => "logStatusDiscard",
            Self::Error => "logStatusError",
            Self::Fatal => "logStatusFatal",
        }
    }
}

/// Instance type requested at instantiation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InterfaceType {
    /// `fmi2ModelExchange` (0).
    ModelExchange,
    /// `fmi2CoSimulation` (1).
    CoSimulation,
}

impl InterfaceType {
    /// Decodes the C value; `None` for anything else.
    #[must_use]
    pub const fn from_raw(raw: Fmi2TypeRaw) -> Option<Self> {
        match raw {
            0 => Some(Self::ModelExchange),
            1 => Some(Self::CoSimulation),
            _ => None,
        }
    }
}

/// `fmi2StatusKind` values (FMI 2.0.5 §4.2.3).
pub mod status_kind {
    use super::Fmi2StatusKindRaw;
    /// `fmi2DoStepStatus`.
    pub const DO_STEP_STATUS: Fmi2StatusKindRaw = 0;
    /// `fmi2PendingStatus`.
    pub const PENDING_STATUS: Fmi2StatusKindRaw = 1;
    /// `fmi2LastSuccessfulTime`.
    pub const LAST_SUCCESSFUL_TIME: Fmi2StatusKindRaw = 2;
    /// `fmi2Terminated`.
    pub const TERMINATED: Fmi2StatusKindRaw = 3;
}
