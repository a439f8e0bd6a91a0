//! The part of HELICS's C API (`helics.h`, 3.x) the federation uses, loaded at run time from
//! `libhelics.so` with libloading: the handles are opaque pointers, every call that can fail
//! takes a `HelicsError*` (see [`super`] for the safe use).

use std::ffi::{c_char, c_int, c_void};
use std::path::Path;

use libloading::Library;

/// `HelicsFederate`, `HelicsFederateInfo`, `HelicsBroker`, `HelicsInput`, `HelicsPublication`.
pub type Handle = *mut c_void;

/// `HelicsError`: a code (0 = no error) and a message owned by the library.
#[repr(C)]
pub struct RawError {
    pub error_code: i32,
    pub message: *const c_char,
}

/// `HELICS_DATA_TYPE_RAW`.
pub const DATA_TYPE_RAW: c_int = 25;
/// `HELICS_FLAG_UNINTERRUPTIBLE`: a time request is granted exactly.
pub const FLAG_UNINTERRUPTIBLE: c_int = 1;
/// `HELICS_FLAG_TERMINATE_ON_ERROR`: an error of one federate ends the federation.
pub const FLAG_TERMINATE_ON_ERROR: c_int = 72;
/// `HELICS_PROPERTY_INT_LOG_LEVEL`.
pub const PROPERTY_INT_LOG_LEVEL: c_int = 271;
/// `HELICS_LOG_LEVEL_ERROR`.
pub const LOG_LEVEL_ERROR: c_int = 0;
/// `HELICS_TIME_MAXTIME` is `HELICS_BIG_NUMBER` = 9.2234e18: anything at or above this.
pub const TIME_MAXTIME: f64 = 9.223_372_036e18;

macro_rules! api {
    ($($field:ident = $symbol:literal : fn($($arg:ty),*) $(-> $ret:ty)?;)*) => {
        /// The loaded functions. The library is never unloaded: its C++ destructors, run by
        /// dlclose, finalize every federate and wait for pending calls (a hang after a
        /// timeout), and loading it again after unloading crashed (`--bench`).
        pub struct Api {
            $(pub $field: unsafe extern "C" fn($($arg),*) $(-> $ret)?,)*
            _lib: std::mem::ManuallyDrop<Library>,
        }

        impl Api {
            /// Loads `path` and every function the federation uses.
            ///
            /// # Safety
            /// `path` must be HELICS's C shared library (its initialisers run on loading) of a
            /// 3.x version, whose functions have the signatures declared here.
            pub unsafe fn load(path: &Path) -> Result<Self, (String, libloading::Error)> {
                // SAFETY: the caller names a HELICS 3 library; its initialisers are safe to run.
                let lib = unsafe { Library::new(path) }.map_err(|e| (String::from("library"), e))?;
                $(
                    // SAFETY: the symbol has this signature in helics.h (3.x).
                    let $field = unsafe {
                        *lib.get::<unsafe extern "C" fn($($arg),*) $(-> $ret)?>($symbol)
                            .map_err(|e| (String::from_utf8_lossy(&$symbol[..$symbol.len() - 1]).into_owned(), e))?
                    };
                )*
                Ok(Self { $($field,)* _lib: std::mem::ManuallyDrop::new(lib) })
            }
        }
    };
}

api! {
    get_version = b"helicsGetVersion\0": fn() -> *const c_char;
    error_initialize = b"helicsErrorInitialize\0": fn() -> RawError;
    create_broker = b"helicsCreateBroker\0": fn(*const c_char, *const c_char, *const c_char, *mut RawError) -> Handle;
    broker_is_connected = b"helicsBrokerIsConnected\0": fn(Handle) -> c_int;
    broker_wait_for_disconnect = b"helicsBrokerWaitForDisconnect\0": fn(Handle, c_int, *mut RawError) -> c_int;
    broker_disconnect = b"helicsBrokerDisconnect\0": fn(Handle, *mut RawError);
    broker_free = b"helicsBrokerFree\0": fn(Handle);
    create_federate_info = b"helicsCreateFederateInfo\0": fn() -> Handle;
    federate_info_free = b"helicsFederateInfoFree\0": fn(Handle);
    federate_info_set_core_type_from_string = b"helicsFederateInfoSetCoreTypeFromString\0": fn(Handle, *const c_char, *mut RawError);
    federate_info_set_core_init_string = b"helicsFederateInfoSetCoreInitString\0": fn(Handle, *const c_char, *mut RawError);
    federate_info_set_core_name = b"helicsFederateInfoSetCoreName\0": fn(Handle, *const c_char, *mut RawError);
    federate_info_set_flag_option = b"helicsFederateInfoSetFlagOption\0": fn(Handle, c_int, c_int, *mut RawError);
    federate_info_set_integer_property = b"helicsFederateInfoSetIntegerProperty\0": fn(Handle, c_int, c_int, *mut RawError);
    create_value_federate = b"helicsCreateValueFederate\0": fn(*const c_char, Handle, *mut RawError) -> Handle;
    register_global_publication = b"helicsFederateRegisterGlobalPublication\0": fn(Handle, *const c_char, c_int, *const c_char, *mut RawError) -> Handle;
    register_subscription = b"helicsFederateRegisterSubscription\0": fn(Handle, *const c_char, *const c_char, *mut RawError) -> Handle;
    enter_executing_mode_async = b"helicsFederateEnterExecutingModeAsync\0": fn(Handle, *mut RawError);
    enter_executing_mode_complete = b"helicsFederateEnterExecutingModeComplete\0": fn(Handle, *mut RawError);
    is_async_operation_completed = b"helicsFederateIsAsyncOperationCompleted\0": fn(Handle, *mut RawError) -> c_int;
    request_time_async = b"helicsFederateRequestTimeAsync\0": fn(Handle, f64, *mut RawError);
    request_time_complete = b"helicsFederateRequestTimeComplete\0": fn(Handle, *mut RawError) -> f64;
    publish_bytes = b"helicsPublicationPublishBytes\0": fn(Handle, *const c_void, c_int, *mut RawError);
    input_is_updated = b"helicsInputIsUpdated\0": fn(Handle) -> c_int;
    input_get_byte_count = b"helicsInputGetByteCount\0": fn(Handle) -> c_int;
    input_get_bytes = b"helicsInputGetBytes\0": fn(Handle, *mut c_void, c_int, *mut c_int, *mut RawError);
    global_error = b"helicsFederateGlobalError\0": fn(Handle, c_int, *const c_char, *mut RawError);
    finalize_async = b"helicsFederateFinalizeAsync\0": fn(Handle, *mut RawError);
    finalize_complete = b"helicsFederateFinalizeComplete\0": fn(Handle, *mut RawError);
    federate_free = b"helicsFederateFree\0": fn(Handle);
}
