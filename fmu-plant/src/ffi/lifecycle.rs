//! The life cycle: version queries, instantiation and freeing, debug logging, experiment
//! set-up, initialization, terminate and reset.

use std::ffi::{c_char, c_void, CStr};

use super::pointers::slice;
use super::{Boxed, INSTANCE_MAGIC};
use crate::fault::Fault;
use crate::instance::PlantInstance;
use crate::logger::Logger;
use crate::panic_hook;
use crate::snapshot::Snapshot;
use crate::types::{
    Fmi2Boolean, Fmi2CallbackFunctions, Fmi2Component, Fmi2Real, Fmi2String, Fmi2TypeRaw,
    InterfaceType, Status, FMI2_FALSE,
};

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
    let result = panic_hook::catch(|| -> Result<Box<Boxed>, String> {
        let interface = InterfaceType::from_raw(fmu_type)
            .ok_or_else(|| format!("fmi2Instantiate: fmuType = {fmu_type} is neither fmi2ModelExchange (0) nor fmi2CoSimulation (1)"))?;
        let guid = text(fmu_guid).ok_or_else(|| "fmi2Instantiate: fmuGUID is NULL".to_owned())?;
        if instance_name.is_null() {
            return Err("fmi2Instantiate: instanceName is NULL".to_owned());
        }
        let mut instance = PlantInstance::new(&name, interface, &guid, logger.clone())
            .map_err(|e| e.to_string())?;
        // Reads IES_FMU_FAULT in the fault-injection test build only (crate::fault).
        let fault = Fault::from_env().map_err(|e| format!("fmi2Instantiate: {e}"))?;
        instance.inject_fault(fault);
        Ok(Box::new(Boxed {
            magic: INSTANCE_MAGIC,
            instance,
        }))
    });
    match result {
        Ok(Ok(boxed)) => Box::into_raw(boxed).cast::<c_void>(),
        Ok(Err(message)) => {
            logger.log(Status::Error, &message);
            std::ptr::null_mut()
        }
        Err(panic) => {
            logger.log(
                Status::Error,
                &format!("fmi2Instantiate: internal error (panic: {panic})"),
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
    let _ = panic_hook::catch(move || drop(owned));
}

fmi2_function! {
    /// `fmi2SetDebugLogging`.
    fn fmi2SetDebugLogging(c, logging_on: Fmi2Boolean, n: usize, categories: *const Fmi2String) as SetDebugLogging,
    |inst| {
        let ptrs = slice(inst, F, "categories", categories, n)?;
        let mut names = Vec::with_capacity(n);
        for &p in ptrs {
            if p.is_null() {
                return Err(inst.report(Status::Error, "fmi2SetDebugLogging: a category name is NULL"));
            }
            // SAFETY: non-null NUL-terminated string by contract.
            let s = CStr::from_ptr(p).to_str().map_err(|_| {
                inst.report(Status::Error, "fmi2SetDebugLogging: a category name is not UTF-8")
            })?;
            names.push(s);
        }
        Ok(inst.set_debug_logging(logging_on != FMI2_FALSE, &names))
    }
}

fmi2_function! {
    /// `fmi2SetupExperiment`.
    fn fmi2SetupExperiment(
        c,
        tolerance_defined: Fmi2Boolean,
        tolerance: Fmi2Real,
        start_time: Fmi2Real,
        stop_time_defined: Fmi2Boolean,
        stop_time: Fmi2Real,
    ) as SetupExperiment,
    |inst| {
        Ok(inst.setup_experiment(
            (tolerance_defined != FMI2_FALSE).then_some(tolerance),
            start_time,
            (stop_time_defined != FMI2_FALSE).then_some(stop_time),
        ))
    }
}

fmi2_function! {
    /// `fmi2EnterInitializationMode`.
    fn fmi2EnterInitializationMode(c) as EnterInitializationMode,
    |inst| {
        Ok(inst.enter_initialization_mode())
    }
}

fmi2_function! {
    /// `fmi2ExitInitializationMode`.
    fn fmi2ExitInitializationMode(c) as ExitInitializationMode,
    |inst| {
        Ok(inst.exit_initialization_mode())
    }
}

fmi2_function! {
    /// `fmi2Terminate`.
    fn fmi2Terminate(c) as Terminate,
    |inst| {
        Ok(inst.terminate())
    }
}

fmi2_function! {
    /// `fmi2Reset`.
    fn fmi2Reset(c) as Reset,
    |inst| {
        Ok(inst.reset())
    }
}
