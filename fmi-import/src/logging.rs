//! The FMU's log messages, routed to the `log` crate (target `fmi_import::fmu`).
//!
//! Call flow: FMU → `fmi_import_logger` (C, variadic, formats with vsnprintf, src/logger_shim.c)
//! → [`log_sink`] (Rust) → `log::log!`. The last warning or error is also kept so that errors can
//! quote what the FMU said.

use std::ffi::{c_char, c_int, c_void, CStr};
use std::sync::Mutex;

use crate::ffi::Logger;
use crate::status::Status;

/// The `log` target of messages coming from FMUs.
pub const LOG_TARGET: &str = "fmi_import::fmu";

type Sink = unsafe extern "C" fn(
    env: *mut c_void,
    instance_name: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
);

unsafe extern "C" {
    fn fmi_import_logger(
        env: *mut c_void,
        instance_name: *const c_char,
        status: c_int,
        category: *const c_char,
        message: *const c_char,
        ...
    );
}

/// The variadic logger to hand to the FMU.
pub(crate) fn c_logger() -> Logger {
    fmi_import_logger
}

/// The `componentEnvironment` of one instance. `#[repr(C)]` with the sink first: the C shim
/// reads only that field.
#[repr(C)]
pub(crate) struct LogEnv {
    sink: Sink,
    last_message: Mutex<Option<String>>,
}

impl LogEnv {
    pub(crate) fn new() -> Self {
        Self {
            sink: log_sink,
            last_message: Mutex::new(None),
        }
    }

    /// Takes the last message logged since the previous call.
    pub(crate) fn take_last_message(&self) -> Option<String> {
        self.last_message.lock().ok().and_then(|mut m| m.take())
    }

    pub(crate) fn clear(&self) {
        if let Ok(mut m) = self.last_message.lock() {
            *m = None;
        }
    }
}

fn text(p: *const c_char) -> String {
    if p.is_null() {
        String::new()
    } else {
        // SAFETY: non-null C strings from the FMU (or the shim) are NUL-terminated and valid for
        // the duration of the callback.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

unsafe extern "C" fn log_sink(
    env: *mut c_void,
    instance_name: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    let status = Status::from_raw(status);
    let level = match status {
        Status::Ok => log::Level::Info,
        Status::Warning | Status::Discard | Status::Pending => log::Level::Warn,
        Status::Error | Status::Fatal | Status::Invalid(_) => log::Level::Error,
    };
    let (instance, category, message) = (text(instance_name), text(category), text(message));
    log::log!(target: LOG_TARGET, level, "[{instance}] {category}: {message}");
    if env.is_null() || status == Status::Ok {
        return;
    }
    // SAFETY: the shim only calls us with the environment pointer we gave to fmi2Instantiate,
    // which points to a live `LogEnv` owned by the instance.
    let env = unsafe { &*(env as *const LogEnv) };
    if let Ok(mut last) = env.last_message.lock() {
        *last = Some(format!("{category}: {message}"));
    }
}
