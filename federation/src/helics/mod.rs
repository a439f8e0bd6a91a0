//! A small safe layer over HELICS's C API: a loaded library, a broker, value federates with
//! raw-byte publications and subscriptions, and every blocking call (entering executing mode,
//! time requests, finalizing) made asynchronously and polled against a timeout, so that a dead
//! or hanging peer is an error after a known wait, never a hang. Errors are typed; nothing here
//! panics or prints.
//!
//! Finding the library: `$IES_HELICS_LIB`, else `libhelics.so` of the `helics` Python package
//! (`pip install helics`, 3.6) in the virtual environment of `$IES_PYTHON` or the workspace's
//! `.venv`.

mod ffi;

use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use ffi::{Api, Handle, RawError};

/// Errors of the HELICS layer.
#[derive(Debug, thiserror::Error)]
pub enum HelicsError {
    /// No `libhelics.so` was found.
    #[error("libhelics.so not found (set $IES_HELICS_LIB, or `pip install helics` into the venv of $IES_PYTHON); looked in: {looked}")]
    NotFound {
        /// The places tried.
        looked: String,
    },
    /// The library or one of its functions could not be loaded.
    #[error("loading {what} from {path}")]
    Load {
        /// The library.
        path: PathBuf,
        /// The library or the missing function.
        what: String,
        /// libloading's error.
        #[source]
        source: libloading::Error,
    },
    /// A HELICS call reported an error.
    #[error("{call}: HELICS error {code}: {message}")]
    Call {
        /// The C function.
        call: &'static str,
        /// HELICS's error code.
        code: i32,
        /// HELICS's message.
        message: String,
    },
    /// A blocking operation did not complete in time.
    #[error("{federate}: {what} did not complete within {after:?} (a federate died or hangs, or the broker is unreachable)")]
    Timeout {
        /// The federate that waited.
        federate: String,
        /// The operation.
        what: String,
        /// The timeout.
        after: Duration,
    },
    /// HELICS granted another time than requested, or ended the co-simulation.
    #[error("{federate}: requested time {requested} s, granted {granted} s (the federation ended early)")]
    Granted {
        /// The federate.
        federate: String,
        /// Requested time, s.
        requested: f64,
        /// Granted time, s.
        granted: f64,
    },
    /// A string for HELICS contains a NUL byte.
    #[error("{what} contains a NUL byte")]
    Nul {
        /// Which string.
        what: &'static str,
    },
}

/// The loaded HELICS library (cheap to clone).
#[derive(Clone)]
pub struct Helics {
    api: Arc<Api>,
    path: PathBuf,
}

impl std::fmt::Debug for Helics {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Helics").field("path", &self.path).finish()
    }
}

/// Candidate paths of `libhelics.so`, in search order.
pub fn library_candidates() -> Vec<PathBuf> {
    let mut out = Vec::new();
    if let Some(p) = std::env::var_os("IES_HELICS_LIB") {
        out.push(PathBuf::from(p));
    }
    let mut venvs = Vec::new();
    if let Some(py) = std::env::var_os("IES_PYTHON") {
        // <venv>/bin/python -> <venv>
        if let Some(v) = Path::new(&py).parent().and_then(Path::parent) {
            venvs.push(v.to_path_buf());
        }
    }
    venvs.push(Path::new(env!("CARGO_MANIFEST_DIR")).join("../.venv"));
    for v in venvs {
        let Ok(entries) = std::fs::read_dir(v.join("lib")) else {
            continue;
        };
        for e in entries.flatten() {
            for lib in ["lib64", "lib"] {
                out.push(
                    e.path()
                        .join("site-packages/helics/install")
                        .join(lib)
                        .join("libhelics.so"),
                );
            }
        }
    }
    out
}

/// The `helics_broker` executable next to the library of the `helics` package, if any.
pub fn broker_executable(lib: &Path) -> Option<PathBuf> {
    // <venv>/lib/pythonX/site-packages/helics/install/lib64/libhelics.so -> <venv>/bin
    let venv = lib.ancestors().nth(7)?;
    let exe = venv.join("bin/helics_broker");
    exe.exists().then_some(exe)
}

fn cstring(what: &'static str, s: &str) -> Result<CString, HelicsError> {
    CString::new(s).map_err(|_| HelicsError::Nul { what })
}

impl Helics {
    /// Loads the first library of [`library_candidates`] that exists.
    pub fn load() -> Result<Self, HelicsError> {
        let candidates = library_candidates();
        let path = candidates
            .iter()
            .find(|p| p.exists())
            .cloned()
            .ok_or_else(|| HelicsError::NotFound {
                looked: candidates
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", "),
            })?;
        Self::load_from(&path)
    }

    /// Loads the library at `path`.
    pub fn load_from(path: &Path) -> Result<Self, HelicsError> {
        // SAFETY: the path is a HELICS 3 library by its name and place (the `helics` package's
        // own); the signatures in `ffi` are those of its helics.h.
        let api = unsafe { Api::load(path) }.map_err(|(what, source)| HelicsError::Load {
            path: path.to_path_buf(),
            what,
            source,
        })?;
        Ok(Self {
            api: Arc::new(api),
            path: path.to_path_buf(),
        })
    }

    /// The library's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// HELICS's version string.
    pub fn version(&self) -> String {
        // SAFETY: returns a static NUL-terminated string (or null).
        let p = unsafe { (self.api.get_version)() };
        if p.is_null() {
            return String::new();
        }
        // SAFETY: non-null, NUL-terminated, static.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }

    fn call<T>(
        &self,
        call: &'static str,
        f: impl FnOnce(*mut RawError) -> T,
    ) -> Result<T, HelicsError> {
        // SAFETY: plain constructor of the error struct.
        let mut err = unsafe { (self.api.error_initialize)() };
        let out = f(&mut err);
        if err.error_code != 0 {
            let message = if err.message.is_null() {
                String::new()
            } else {
                // SAFETY: HELICS sets a NUL-terminated message that lives at least until the
                // next call on this thread; it is copied at once.
                unsafe { CStr::from_ptr(err.message) }
                    .to_string_lossy()
                    .into_owned()
            };
            return Err(HelicsError::Call {
                call,
                code: err.error_code,
                message,
            });
        }
        Ok(out)
    }

    /// Starts a broker of `core_type` (`zmq`) in this process with HELICS's broker options
    /// (`--federates=5 --localinterface=127.0.0.1 --port=23405`).
    pub fn broker(&self, core_type: &str, name: &str, init: &str) -> Result<Broker, HelicsError> {
        let (t, n, i) = (
            cstring("core type", core_type)?,
            cstring("broker name", name)?,
            cstring("broker options", init)?,
        );
        let handle = self.call("helicsCreateBroker", |e| {
            // SAFETY: valid C strings; `e` is a valid error struct.
            unsafe { (self.api.create_broker)(t.as_ptr(), n.as_ptr(), i.as_ptr(), e) }
        })?;
        if handle.is_null() {
            return Err(HelicsError::Call {
                call: "helicsCreateBroker",
                code: -1,
                message: "null broker".into(),
            });
        }
        Ok(Broker {
            helics: self.clone(),
            handle,
        })
    }

    /// Creates a value federate `name` with `config` and connects it to its broker.
    pub fn federate(&self, name: &str, config: &FederateConfig) -> Result<Federate, HelicsError> {
        let api = &self.api;
        // SAFETY: plain constructor; freed below.
        let info = unsafe { (api.create_federate_info)() };
        let result = (|| {
            let core = cstring("core type", &config.core_type)?;
            self.call("helicsFederateInfoSetCoreTypeFromString", |e| {
                // SAFETY: valid info handle and C string.
                unsafe { (api.federate_info_set_core_type_from_string)(info, core.as_ptr(), e) }
            })?;
            // A core of its own: without a core name HELICS joins any core of the same type
            // that this process already runs and that still accepts federates, so two
            // federations in one process (the tests, the in-process benchmarks) would mix.
            let core_name = cstring("core name", &own_core_name(name))?;
            self.call("helicsFederateInfoSetCoreName", |e| {
                // SAFETY: valid info handle and C string.
                unsafe { (api.federate_info_set_core_name)(info, core_name.as_ptr(), e) }
            })?;
            let init = cstring("core options", &config.core_init)?;
            self.call("helicsFederateInfoSetCoreInitString", |e| {
                // SAFETY: valid info handle and C string.
                unsafe { (api.federate_info_set_core_init_string)(info, init.as_ptr(), e) }
            })?;
            for flag in [ffi::FLAG_UNINTERRUPTIBLE, ffi::FLAG_TERMINATE_ON_ERROR] {
                self.call("helicsFederateInfoSetFlagOption", |e| {
                    // SAFETY: valid info handle, a flag of helics.h.
                    unsafe { (api.federate_info_set_flag_option)(info, flag, 1, e) }
                })?;
            }
            self.call("helicsFederateInfoSetIntegerProperty", |e| {
                // SAFETY: valid info handle, a property of helics.h.
                unsafe {
                    (api.federate_info_set_integer_property)(
                        info,
                        ffi::PROPERTY_INT_LOG_LEVEL,
                        ffi::LOG_LEVEL_ERROR,
                        e,
                    )
                }
            })?;
            let n = cstring("federate name", name)?;
            self.call("helicsCreateValueFederate", |e| {
                // SAFETY: valid name and info handle; the info is copied by the call.
                unsafe { (api.create_value_federate)(n.as_ptr(), info, e) }
            })
        })();
        // SAFETY: created above, not used after this.
        unsafe { (api.federate_info_free)(info) };
        let handle = result?;
        if handle.is_null() {
            return Err(HelicsError::Call {
                call: "helicsCreateValueFederate",
                code: -1,
                message: "null federate".into(),
            });
        }
        Ok(Federate {
            helics: self.clone(),
            handle,
            name: name.to_string(),
            timeout: config.timeout,
            join_timeout: config.join_timeout,
            publications: Vec::new(),
            inputs: Vec::new(),
            finalized: false,
            pending: false,
        })
    }
}

/// A core name no other core of this machine has: the federate's name, the process and a
/// counter of the cores this process made.
fn own_core_name(federate: &str) -> String {
    static CORES: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = CORES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    format!("{federate}_core_{}_{n}", std::process::id())
}

/// How a federate connects.
#[derive(Debug, Clone)]
pub struct FederateConfig {
    /// HELICS core type (`zmq`: TCP, across machines).
    pub core_type: String,
    /// HELICS core options, e.g. `--broker_address=tcp://10.0.0.1 --localinterface=10.0.0.2`.
    pub core_init: String,
    /// Timeout of every time request and of finalizing.
    pub timeout: Duration,
    /// Timeout of entering executing mode (every federate joins after building its set-up).
    pub join_timeout: Duration,
}

/// A broker running in this process.
pub struct Broker {
    helics: Helics,
    handle: Handle,
}

impl std::fmt::Debug for Broker {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Broker").finish_non_exhaustive()
    }
}

impl Broker {
    /// Whether the broker is connected (running).
    pub fn is_connected(&self) -> bool {
        // SAFETY: valid broker handle.
        unsafe { (self.helics.api.broker_is_connected)(self.handle) != 0 }
    }

    /// Waits up to `wait` for every federate to leave; true when they did.
    pub fn wait_for_disconnect(&self, wait: Duration) -> Result<bool, HelicsError> {
        let ms = c_int::try_from(wait.as_millis()).unwrap_or(c_int::MAX);
        self.helics.call("helicsBrokerWaitForDisconnect", |e| {
            // SAFETY: valid broker handle and error struct.
            unsafe { (self.helics.api.broker_wait_for_disconnect)(self.handle, ms, e) != 0 }
        })
    }
}

impl Drop for Broker {
    fn drop(&mut self) {
        let api = &self.helics.api;
        // Errors on the way out are of no use to anyone: disconnecting a broker whose
        // federates are gone is what is wanted.
        let _ = self.helics.call("helicsBrokerDisconnect", |e| {
            // SAFETY: valid broker handle and error struct.
            unsafe { (api.broker_disconnect)(self.handle, e) }
        });
        // SAFETY: not used after this.
        unsafe { (api.broker_free)(self.handle) };
    }
}

/// A publication of raw bytes registered on a [`Federate`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PublicationId(usize);

/// A subscription registered on a [`Federate`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct InputId(usize);

/// A value federate. Time is HELICS time in seconds; every time request is granted exactly
/// (the uninterruptible flag) or is an error; an error of any federate ends the federation
/// (terminate-on-error).
pub struct Federate {
    helics: Helics,
    handle: Handle,
    name: String,
    timeout: Duration,
    join_timeout: Duration,
    publications: Vec<Handle>,
    inputs: Vec<Handle>,
    finalized: bool,
    /// An asynchronous call is pending (it timed out): the handle is left alone on drop.
    pending: bool,
}

// SAFETY: HELICS's federate handles may be used from any thread (the C API locks inside); the
// `&mut self` methods make each use exclusive.
unsafe impl Send for Federate {}

impl std::fmt::Debug for Federate {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Federate")
            .field("name", &self.name)
            .finish_non_exhaustive()
    }
}

impl Federate {
    /// The federate's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Registers a global publication of raw bytes under `key`.
    pub fn publish(&mut self, key: &str) -> Result<PublicationId, HelicsError> {
        let k = cstring("publication key", key)?;
        let api = &self.helics.api;
        let h = self
            .helics
            .call("helicsFederateRegisterGlobalPublication", |e| {
                // SAFETY: valid federate handle and C strings; units may be empty.
                unsafe {
                    (api.register_global_publication)(
                        self.handle,
                        k.as_ptr(),
                        ffi::DATA_TYPE_RAW,
                        c"".as_ptr(),
                        e,
                    )
                }
            })?;
        self.publications.push(h);
        Ok(PublicationId(self.publications.len() - 1))
    }

    /// Subscribes to the publication `key`.
    pub fn subscribe(&mut self, key: &str) -> Result<InputId, HelicsError> {
        let k = cstring("subscription key", key)?;
        let api = &self.helics.api;
        let h = self
            .helics
            .call("helicsFederateRegisterSubscription", |e| {
                // SAFETY: valid federate handle and C strings.
                unsafe { (api.register_subscription)(self.handle, k.as_ptr(), c"".as_ptr(), e) }
            })?;
        self.inputs.push(h);
        Ok(InputId(self.inputs.len() - 1))
    }

    /// Polls HELICS's pending asynchronous operation until it completes or the timeout (then
    /// [`left_pending`] is true for the rest of the process).
    fn wait_async(
        &mut self,
        timeout: Duration,
        what: impl FnOnce() -> String,
    ) -> Result<(), HelicsError> {
        self.pending = true;
        let start = Instant::now();
        let mut pause = Duration::from_micros(10);
        loop {
            let done = self
                .helics
                .call("helicsFederateIsAsyncOperationCompleted", |e| {
                    // SAFETY: valid federate handle and error struct.
                    unsafe { (self.helics.api.is_async_operation_completed)(self.handle, e) != 0 }
                })?;
            if done {
                self.pending = false;
                return Ok(());
            }
            if start.elapsed() > timeout {
                LEFT_PENDING.store(true, std::sync::atomic::Ordering::SeqCst);
                return Err(HelicsError::Timeout {
                    federate: self.name.clone(),
                    what: what(),
                    after: timeout,
                });
            }
            std::thread::sleep(pause);
            pause = (pause * 2).min(Duration::from_millis(1));
        }
    }

    /// Enters executing mode (time 0), waiting at most the timeout for the other federates.
    pub fn enter_executing(&mut self) -> Result<(), HelicsError> {
        let api = Arc::clone(&self.helics.api);
        self.helics
            .call("helicsFederateEnterExecutingModeAsync", |e| {
                // SAFETY: valid federate handle and error struct.
                unsafe { (api.enter_executing_mode_async)(self.handle, e) }
            })?;
        self.wait_async(self.join_timeout, || {
            "entering executing mode (waiting for every federate)".into()
        })?;
        self.helics
            .call("helicsFederateEnterExecutingModeComplete", |e| {
                // SAFETY: the asynchronous call completed.
                unsafe { (api.enter_executing_mode_complete)(self.handle, e) }
            })
    }

    /// Requests time `t` s and waits at most the timeout for the grant, which must be `t`.
    pub fn request_time(&mut self, t: f64) -> Result<(), HelicsError> {
        let api = Arc::clone(&self.helics.api);
        self.helics.call("helicsFederateRequestTimeAsync", |e| {
            // SAFETY: valid federate handle and error struct.
            unsafe { (api.request_time_async)(self.handle, t, e) }
        })?;
        self.wait_async(self.timeout, || format!("the time request of {t} s"))?;
        let granted = self.helics.call("helicsFederateRequestTimeComplete", |e| {
            // SAFETY: the asynchronous call completed.
            unsafe { (api.request_time_complete)(self.handle, e) }
        })?;
        // HELICS keeps time in integer nanoseconds.
        if (granted - t).abs() > 1e-9 || granted >= ffi::TIME_MAXTIME {
            return Err(HelicsError::Granted {
                federate: self.name.clone(),
                requested: t,
                granted,
            });
        }
        Ok(())
    }

    /// Publishes `bytes` on `publication` at the current time.
    pub fn send(&mut self, publication: PublicationId, bytes: &[u8]) -> Result<(), HelicsError> {
        let h = self.publications[publication.0];
        let len = c_int::try_from(bytes.len()).map_err(|_| HelicsError::Call {
            call: "helicsPublicationPublishBytes",
            code: -1,
            message: format!("{} bytes is too long", bytes.len()),
        })?;
        self.helics.call("helicsPublicationPublishBytes", |e| {
            // SAFETY: valid publication handle; `bytes` is readable for `len` bytes.
            unsafe { (self.helics.api.publish_bytes)(h, bytes.as_ptr().cast::<c_void>(), len, e) }
        })
    }

    /// The value of `input` if it was updated since it was last read.
    pub fn receive(&mut self, input: InputId) -> Result<Option<Vec<u8>>, HelicsError> {
        let h = self.inputs[input.0];
        let api = &self.helics.api;
        // SAFETY: valid input handle.
        if unsafe { (api.input_is_updated)(h) } == 0 {
            return Ok(None);
        }
        // SAFETY: valid input handle.
        let n = unsafe { (api.input_get_byte_count)(h) }.max(0);
        let mut buf = vec![0u8; n as usize];
        let mut actual: c_int = 0;
        self.helics.call("helicsInputGetBytes", |e| {
            // SAFETY: `buf` is writable for `n` bytes; `actual` receives the length written.
            unsafe {
                (api.input_get_bytes)(h, buf.as_mut_ptr().cast::<c_void>(), n, &mut actual, e)
            }
        })?;
        buf.truncate(actual.clamp(0, n) as usize);
        Ok(Some(buf))
    }

    /// Reports `message` to every federate of the federation as an error (the others' next
    /// HELICS call fails with it), then leaves.
    pub fn global_error(&mut self, message: &str) {
        // HELICS's global error first completes a pending asynchronous call (a time request
        // that timed out because a federate hangs) and would block with it: then the others
        // learn of the failure from their own timeouts and this process's exit.
        if self.pending {
            self.finalized = true;
            return;
        }
        let msg = CString::new(message.replace('\0', " ")).unwrap_or_default();
        let api = &self.helics.api;
        // Best effort: the federation may be gone already, which is what the error says.
        let _ = self.helics.call("helicsFederateGlobalError", |e| {
            // SAFETY: valid federate handle and C string.
            unsafe { (api.global_error)(self.handle, 1, msg.as_ptr() as *const c_char, e) }
        });
        self.finalized = true;
    }

    /// Leaves the federation, waiting at most the timeout.
    pub fn finalize(&mut self) -> Result<(), HelicsError> {
        if self.finalized {
            return Ok(());
        }
        self.finalized = true;
        let api = Arc::clone(&self.helics.api);
        self.helics.call("helicsFederateFinalizeAsync", |e| {
            // SAFETY: valid federate handle and error struct.
            unsafe { (api.finalize_async)(self.handle, e) }
        })?;
        self.wait_async(self.timeout, || "finalizing".into())?;
        self.helics.call("helicsFederateFinalizeComplete", |e| {
            // SAFETY: the asynchronous call completed.
            unsafe { (api.finalize_complete)(self.handle, e) }
        })
    }
}

impl Drop for Federate {
    fn drop(&mut self) {
        // A call still pending after its timeout may never return: the handle is leaked
        // (the process is on its way out with the timeout's error).
        if self.pending {
            LEFT_PENDING.store(true, std::sync::atomic::Ordering::SeqCst);
            return;
        }
        // A federate dropped on an error path leaves without waiting for anyone.
        if !self.finalized {
            let _ = self.finalize();
        }
        // SAFETY: not used after this; publications and inputs are owned by the federate.
        unsafe { (self.helics.api.federate_free)(self.handle) };
    }
}

static LEFT_PENDING: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Whether a HELICS call of this process timed out and is still pending. Then the library's own
/// clean-up at exit (its global destructors finalize every federate, which first completes the
/// pending call) would block for ever: leave with [`exit_now`].
pub fn left_pending() -> bool {
    LEFT_PENDING.load(std::sync::atomic::Ordering::SeqCst)
}

/// Ends the process at once with `code`, without the C++ library's exit-time clean-up (after
/// flushing Rust's stdout and stderr).
pub fn exit_now(code: i32) -> ! {
    use std::io::Write;
    let _ = std::io::stdout().flush();
    let _ = std::io::stderr().flush();
    // SAFETY: _exit ends the process without running atexit handlers or destructors; nothing
    // of this process is used after it.
    unsafe { libc::_exit(code) }
}

#[cfg(test)]
mod tests;
