//! A minimal typed loader for the built `libies.so` (the project's general importer is the
//! fmi-import crate; this one exists so the boundary is tested through real `dlopen`).
#![allow(dead_code, unsafe_code)]

use std::ffi::{c_char, c_int, c_uint, c_void, CStr, CString};
use std::path::PathBuf;
use std::sync::Mutex;

use ies::types::{Fmi2CallbackFunctions, Fmi2CallbackLogger};
use libloading::Library;

pub const OK: c_int = 0;
pub const WARNING: c_int = 1;
pub const DISCARD: c_int = 2;
pub const ERROR: c_int = 3;

/// The shared library cargo built next to this test binary.
pub fn library_path() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    let deps = exe.parent().expect("deps dir").to_path_buf();
    let candidates = [
        deps.join("libies.so"),
        deps.parent().expect("profile dir").join("libies.so"),
    ];
    candidates
        .iter()
        .find(|p| p.is_file())
        .cloned()
        .unwrap_or_else(|| panic!("libies.so not found in {candidates:?}"))
}

/// Messages received by the logger of one instance.
#[derive(Default)]
pub struct Log {
    pub entries: Mutex<Vec<(c_int, String, String)>>,
}

impl Log {
    pub fn contains(&self, status: c_int, needle: &str) -> bool {
        self.entries
            .lock()
            .unwrap()
            .iter()
            .any(|(s, _, m)| *s == status && m.contains(needle))
    }
    pub fn dump(&self) -> String {
        format!("{:?}", self.entries.lock().unwrap())
    }
    pub fn clear(&self) {
        self.entries.lock().unwrap().clear();
    }
}

unsafe extern "C" fn record(
    env: *mut c_void,
    _name: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    // SAFETY: `env` is the `Log` passed at instantiation, strings are from the FMU.
    unsafe {
        let log = &*env.cast::<Log>();
        let category = CStr::from_ptr(category).to_string_lossy().into_owned();
        let message = CStr::from_ptr(message).to_string_lossy().into_owned();
        log.entries
            .lock()
            .unwrap()
            .push((status, category, message));
    }
}

/// A logger callback: the FMU calls it with exactly five arguments and no variadic ones (it
/// escapes every `%`), so a non-variadic function receives them correctly on x86_64 SysV (the
/// variadic convention only adds the vector-register count in %al, which the callee ignores).
pub fn logger() -> Fmi2CallbackLogger {
    // SAFETY: see above; the signatures agree on the five fixed arguments.
    unsafe {
        std::mem::transmute::<
            unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char),
            Fmi2CallbackLogger,
        >(record)
    }
}

macro_rules! fns {
    ($( $field:ident : $sym:literal => fn($($arg:ty),*) $(-> $ret:ty)?; )*) => {
        /// The FMI functions of the library.
        pub struct Fmu {
            _lib: Library,
            $( pub $field: unsafe extern "C" fn($($arg),*) $(-> $ret)?, )*
        }
        impl Fmu {
            pub fn load() -> Self {
                // SAFETY: the FMU's own library, symbols with the FMI 2.0 signatures.
                unsafe {
                    let lib = Library::new(library_path()).expect("dlopen libies.so");
                    $( let $field = *lib.get::<unsafe extern "C" fn($($arg),*) $(-> $ret)?>(concat!($sym, "\0").as_bytes()).expect($sym); )*
                    Self { _lib: lib, $( $field, )* }
                }
            }
        }
    };
}

type C = *mut c_void;
type Vr = *const c_uint;

fns! {
    instantiate: "fmi2Instantiate" => fn(*const c_char, c_int, *const c_char, *const c_char, *const Fmi2CallbackFunctions, c_int, c_int) -> C;
    free_instance: "fmi2FreeInstance" => fn(C);
    set_debug_logging: "fmi2SetDebugLogging" => fn(C, c_int, usize, *const *const c_char) -> c_int;
    setup: "fmi2SetupExperiment" => fn(C, c_int, f64, f64, c_int, f64) -> c_int;
    enter_init: "fmi2EnterInitializationMode" => fn(C) -> c_int;
    exit_init: "fmi2ExitInitializationMode" => fn(C) -> c_int;
    terminate: "fmi2Terminate" => fn(C) -> c_int;
    reset: "fmi2Reset" => fn(C) -> c_int;
    get_real: "fmi2GetReal" => fn(C, Vr, usize, *mut f64) -> c_int;
    set_real: "fmi2SetReal" => fn(C, Vr, usize, *const f64) -> c_int;
    get_integer: "fmi2GetInteger" => fn(C, Vr, usize, *mut c_int) -> c_int;
    set_integer: "fmi2SetInteger" => fn(C, Vr, usize, *const c_int) -> c_int;
    get_boolean: "fmi2GetBoolean" => fn(C, Vr, usize, *mut c_int) -> c_int;
    get_fmu_state: "fmi2GetFMUstate" => fn(C, *mut C) -> c_int;
    set_fmu_state: "fmi2SetFMUstate" => fn(C, C) -> c_int;
    free_fmu_state: "fmi2FreeFMUstate" => fn(C, *mut C) -> c_int;
    serialized_size: "fmi2SerializedFMUstateSize" => fn(C, C, *mut usize) -> c_int;
    serialize: "fmi2SerializeFMUstate" => fn(C, C, *mut c_char, usize) -> c_int;
    deserialize: "fmi2DeSerializeFMUstate" => fn(C, *const c_char, usize, *mut C) -> c_int;
    directional: "fmi2GetDirectionalDerivative" => fn(C, Vr, usize, Vr, usize, *const f64, *mut f64) -> c_int;
    do_step: "fmi2DoStep" => fn(C, f64, f64, c_int) -> c_int;
    cancel_step: "fmi2CancelStep" => fn(C) -> c_int;
    get_real_status: "fmi2GetRealStatus" => fn(C, c_int, *mut f64) -> c_int;
    set_time: "fmi2SetTime" => fn(C, f64) -> c_int;
    set_states: "fmi2SetContinuousStates" => fn(C, *const f64, usize) -> c_int;
    get_states: "fmi2GetContinuousStates" => fn(C, *mut f64, usize) -> c_int;
    get_derivatives: "fmi2GetDerivatives" => fn(C, *mut f64, usize) -> c_int;
    get_nominals: "fmi2GetNominalsOfContinuousStates" => fn(C, *mut f64, usize) -> c_int;
    enter_event_mode: "fmi2EnterEventMode" => fn(C) -> c_int;
    enter_continuous_time_mode: "fmi2EnterContinuousTimeMode" => fn(C) -> c_int;
    completed_integrator_step: "fmi2CompletedIntegratorStep" => fn(C, c_int, *mut c_int, *mut c_int) -> c_int;
}

/// GUID the binary expects (computed the same way as for the XML).
pub fn guid() -> String {
    ies::model_description::Interface::default_plant()
        .expect("interface")
        .guid
}

/// One instance with its own log.
pub struct Instance<'f> {
    pub fmu: &'f Fmu,
    pub c: C,
    pub log: Box<Log>,
    _callbacks: Box<Fmi2CallbackFunctions>,
}

// SAFETY: FMI 2.0.5 section 2.1 allows moving an instance between threads when calls are not
// concurrent; the tests use each instance from one thread at a time.
unsafe impl Send for Instance<'_> {}

impl<'f> Instance<'f> {
    pub fn try_new(
        fmu: &'f Fmu,
        name: &str,
        fmu_type: c_int,
        guid: &str,
    ) -> (Option<Self>, Box<Log>) {
        let log = Box::new(Log::default());
        let callbacks = Box::new(Fmi2CallbackFunctions {
            logger: Some(logger()),
            allocate_memory: None,
            free_memory: None,
            step_finished: None,
            component_environment: std::ptr::from_ref::<Log>(&log).cast_mut().cast(),
        });
        let name = CString::new(name).unwrap();
        let guid = CString::new(guid).unwrap();
        // SAFETY: valid arguments; the log outlives the instance (both live in `Instance`).
        let c = unsafe {
            (fmu.instantiate)(
                name.as_ptr(),
                fmu_type,
                guid.as_ptr(),
                std::ptr::null(),
                &*callbacks,
                0,
                0,
            )
        };
        if c.is_null() {
            (None, log)
        } else {
            let inst = Self {
                fmu,
                c,
                log,
                _callbacks: callbacks,
            };
            let log = Box::new(Log::default());
            (Some(inst), log)
        }
    }

    pub fn cs(fmu: &'f Fmu) -> Self {
        Self::try_new(fmu, "cs", 1, &guid())
            .0
            .expect("instantiate CS")
    }

    pub fn me(fmu: &'f Fmu) -> Self {
        Self::try_new(fmu, "me", 0, &guid())
            .0
            .expect("instantiate ME")
    }

    /// Instantiated -> initialized (StepComplete for CS, EventMode for ME).
    pub fn initialize(&self, stop: Option<f64>) {
        // SAFETY: live instance.
        unsafe {
            assert_eq!(
                (self.fmu.setup)(
                    self.c,
                    0,
                    0.0,
                    0.0,
                    i32::from(stop.is_some()),
                    stop.unwrap_or(0.0)
                ),
                OK
            );
            assert_eq!((self.fmu.enter_init)(self.c), OK);
            assert_eq!((self.fmu.exit_init)(self.c), OK, "{}", self.log.dump());
        }
    }

    pub fn get(&self, vrs: &[u32]) -> (c_int, Vec<f64>) {
        let mut v = vec![f64::NAN; vrs.len()];
        // SAFETY: live instance, matching lengths.
        let s = unsafe { (self.fmu.get_real)(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr()) };
        (s, v)
    }

    pub fn set(&self, vrs: &[u32], values: &[f64]) -> c_int {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: live instance, matching lengths.
        unsafe { (self.fmu.set_real)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    pub fn set_int(&self, vrs: &[u32], values: &[i32]) -> c_int {
        // SAFETY: live instance, matching lengths.
        unsafe { (self.fmu.set_integer)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    pub fn step(&self, t: f64, h: f64) -> c_int {
        // SAFETY: live instance.
        unsafe { (self.fmu.do_step)(self.c, t, h, 0) }
    }
}

impl Drop for Instance<'_> {
    fn drop(&mut self) {
        // SAFETY: freed once.
        unsafe { (self.fmu.free_instance)(self.c) };
    }
}

pub mod vr {
    pub const G_FF: u32 = 0;
    pub const G_FM: u32 = 1;
    pub const G_AB: u32 = 2;
    pub const N_EC: u32 = 3;
    pub const G_EC: u32 = 4;
    pub const G_STU: u32 = 5;
    pub const P_BAR: u32 = 6;
    pub const T_A: u32 = 7;
    pub const S_RA: u32 = 8;
    pub const Z_FC: u32 = 11;
    pub const Z_ST: u32 = 14;
    pub const STATE0: u32 = 100;
    pub const T_BR: u32 = 122;
    pub const P_SL: u32 = 200;
    pub const DER0: u32 = 400;
    pub const PARAM0: u32 = 500;
    pub fn states() -> Vec<u32> {
        (STATE0..STATE0 + 23).collect()
    }
}
