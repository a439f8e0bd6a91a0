//! `cargo xtask bench-fmu`: wall time of a long simulation through the FMU's C ABI (this
//! process, libloading) and through fmpy (a separate Python process).

use std::ffi::{c_char, c_int, c_uint, c_void, CString};
use std::path::Path;
use std::time::Instant;

use ies::model_description::{Interface, MODEL_IDENTIFIER};
use ies::types::Fmi2CallbackFunctions;
use ies::variables::{Role, Start};
use libloading::{Library, Symbol};

use crate::{io_at, workspace_root, XtaskError};

type Instantiate = unsafe extern "C" fn(
    *const c_char,
    c_int,
    *const c_char,
    *const c_char,
    *const Fmi2CallbackFunctions,
    c_int,
    c_int,
) -> *mut c_void;
type Setup = unsafe extern "C" fn(*mut c_void, c_int, f64, f64, c_int, f64) -> c_int;
type Plain = unsafe extern "C" fn(*mut c_void) -> c_int;
type SetReal = unsafe extern "C" fn(*mut c_void, *const c_uint, usize, *const f64) -> c_int;
type GetReal = unsafe extern "C" fn(*mut c_void, *const c_uint, usize, *mut f64) -> c_int;
type DoStep = unsafe extern "C" fn(*mut c_void, f64, f64, c_int) -> c_int;
type Free = unsafe extern "C" fn(*mut c_void);

/// Time-varying inputs shared with `tests/fmu/bench_fmpy.py`: each continuous input and
/// disturbance oscillates around its start value (amplitude 5 %, period 1 h for u, 1 day for w).
#[must_use]
pub fn input_at(start: f64, i: usize, is_disturbance: bool, t: f64) -> f64 {
    let period = if is_disturbance { 86_400.0 } else { 3_600.0 };
    let phase = i as f64;
    let value = start * (1.0 + 0.05 * (2.0 * std::f64::consts::PI * t / period + phase).sin());
    if start == 0.0 {
        // Zero-start inputs (G_stu, P_bar) get a small absolute swing instead.
        0.2 * (2.0 * std::f64::consts::PI * t / period + phase)
            .sin()
            .abs()
            * if i == 6 { 20.0 } else { 1.0 }
    } else {
        value
    }
}

fn sym<'l, T>(lib: &'l Library, name: &str) -> Result<Symbol<'l, T>, XtaskError> {
    // SAFETY: the FMU's symbols have the FMI 2.0 signatures given by the type aliases above.
    unsafe { lib.get(name.as_bytes()) }.map_err(|e| XtaskError::Fmi(format!("symbol {name}: {e}")))
}

fn check(status: c_int, call: &str) -> Result<(), XtaskError> {
    if status == 0 {
        Ok(())
    } else {
        Err(XtaskError::Fmi(format!("{call} returned status {status}")))
    }
}

/// Runs the benchmark on the packed FMU `fmu`.
pub fn run(fmu: &Path, stop_time: f64, step: f64) -> Result<(), XtaskError> {
    let so = fmu
        .parent()
        .and_then(Path::parent)
        .map(|t| t.join("release").join(format!("lib{MODEL_IDENTIFIER}.so")))
        .ok_or_else(|| XtaskError::Fmi("no target directory".to_owned()))?;
    let iface = Interface::default_plant()?;
    let inputs: Vec<(u32, f64, usize, bool)> = iface
        .table
        .iter()
        .filter_map(|v| match (v.role, v.start) {
            (Role::Input(i), Some(Start::Real(s))) => Some((v.vr, s, i, false)),
            (Role::Disturbance(i), Some(Start::Real(s))) => Some((v.vr, s, i, true)),
            _ => None,
        })
        .collect();
    let outputs: Vec<u32> = iface
        .table
        .iter()
        .filter(|v| matches!(v.role, Role::State(_) | Role::Output(_)))
        .map(|v| v.vr)
        .collect();
    let steps = (stop_time / step).round() as u64;

    // SAFETY: loading the FMU's own shared library, which has no initialisers with side effects.
    let lib = unsafe { Library::new(&so) }.map_err(|source| XtaskError::Load {
        path: so.clone(),
        source,
    })?;
    let instantiate: Symbol<'_, Instantiate> = sym(&lib, "fmi2Instantiate")?;
    let setup: Symbol<'_, Setup> = sym(&lib, "fmi2SetupExperiment")?;
    let enter: Symbol<'_, Plain> = sym(&lib, "fmi2EnterInitializationMode")?;
    let exit: Symbol<'_, Plain> = sym(&lib, "fmi2ExitInitializationMode")?;
    let set_real: Symbol<'_, SetReal> = sym(&lib, "fmi2SetReal")?;
    let get_real: Symbol<'_, GetReal> = sym(&lib, "fmi2GetReal")?;
    let do_step: Symbol<'_, DoStep> = sym(&lib, "fmi2DoStep")?;
    let free: Symbol<'_, Free> = sym(&lib, "fmi2FreeInstance")?;
    let callbacks = Fmi2CallbackFunctions {
        logger: None,
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: std::ptr::null_mut(),
    };
    let name = CString::new("bench").map_err(|e| XtaskError::Fmi(e.to_string()))?;
    let guid = CString::new(iface.guid.clone()).map_err(|e| XtaskError::Fmi(e.to_string()))?;
    let started = Instant::now();
    // SAFETY: FMI 2.0 calling sequence with valid arguments; the instance is freed below.
    unsafe {
        let c = instantiate(
            name.as_ptr(),
            1,
            guid.as_ptr(),
            std::ptr::null(),
            &callbacks,
            0,
            0,
        );
        if c.is_null() {
            return Err(XtaskError::Fmi("fmi2Instantiate returned NULL".to_owned()));
        }
        let result = (|| -> Result<Vec<f64>, XtaskError> {
            check(setup(c, 0, 0.0, 0.0, 1, stop_time), "fmi2SetupExperiment")?;
            check(enter(c), "fmi2EnterInitializationMode")?;
            check(exit(c), "fmi2ExitInitializationMode")?;
            let vrs: Vec<u32> = inputs.iter().map(|i| i.0).collect();
            let mut values = vec![0.0; inputs.len()];
            let mut y = vec![0.0; outputs.len()];
            for k in 0..steps {
                let t = k as f64 * step;
                for (v, &(_, start, i, dist)) in values.iter_mut().zip(&inputs) {
                    *v = input_at(start, i, dist, t);
                }
                check(
                    set_real(c, vrs.as_ptr(), vrs.len(), values.as_ptr()),
                    "fmi2SetReal",
                )?;
                check(do_step(c, t, step, 1), &format!("fmi2DoStep at t = {t}"))?;
                check(
                    get_real(c, outputs.as_ptr(), outputs.len(), y.as_mut_ptr()),
                    "fmi2GetReal",
                )?;
            }
            Ok(y)
        })();
        free(c);
        let y = result?;
        let elapsed = started.elapsed().as_secs_f64();
        println!(
            "rust (libloading, in-process): {steps} steps of {step} s ({} h simulated) in {elapsed:.3} s wall; final t_br = {:.4} degC, P_sl = {:.3} kW",
            stop_time / 3600.0,
            y[outputs.len() - 2],
            y[outputs.len() - 1]
        );
    }

    safe_api(&iface, &inputs, stop_time, step)?;

    let python = workspace_root().join(".venv").join("bin").join("python");
    let script = workspace_root()
        .join("tests")
        .join("fmu")
        .join("bench_fmpy.py");
    if python.is_file() && script.is_file() {
        let status = std::process::Command::new(&python)
            .arg(&script)
            .arg(fmu)
            .arg(stop_time.to_string())
            .arg(step.to_string())
            .status()
            .map_err(io_at(&python))?;
        if !status.success() {
            return Err(XtaskError::Fmi(format!(
                "{} failed: {status}",
                script.display()
            )));
        }
    } else {
        println!("fmpy: skipped ({} not found)", python.display());
    }
    Ok(())
}

/// The same run through the safe instance API (no C ABI), to report the integrator's counters.
fn safe_api(
    iface: &Interface,
    inputs: &[(u32, f64, usize, bool)],
    stop_time: f64,
    step: f64,
) -> Result<(), XtaskError> {
    use ies::instance::PlantInstance;
    use ies::logger::Logger;
    use ies::types::{InterfaceType, Status};
    let ok = |s: Status, call: &str| {
        if s == Status::Ok {
            Ok(())
        } else {
            Err(XtaskError::Fmi(format!("{call} returned {s:?}")))
        }
    };
    let mut inst = PlantInstance::new(
        "bench",
        InterfaceType::CoSimulation,
        &iface.guid,
        Logger::silent("bench"),
    )
    .map_err(|e| XtaskError::Fmi(e.to_string()))?;
    ok(inst.setup_experiment(None, 0.0, Some(stop_time)), "setup")?;
    ok(inst.enter_initialization_mode(), "enter init")?;
    ok(inst.exit_initialization_mode(), "exit init")?;
    let vrs: Vec<u32> = inputs.iter().map(|i| i.0).collect();
    let mut values = vec![0.0; inputs.len()];
    let steps = (stop_time / step).round() as u64;
    for k in 0..steps {
        let t = k as f64 * step;
        for (v, &(_, start, i, dist)) in values.iter_mut().zip(inputs) {
            *v = input_at(start, i, dist, t);
        }
        ok(inst.set_real(&vrs, &values), "set_real")?;
        ok(inst.do_step(t, step), "do_step")?;
    }
    let stats = inst.core().integrator.stats;
    // The xtask binary itself is a dev build, so only the counts are meaningful here; the
    // release-build timing is the libloading figure above.
    println!(
        "integrator work for the same run: {} accepted and {} rejected Dormand-Prince steps, {} right-hand-side evaluations ({:.1} per communication step)",
        stats.accepted,
        stats.rejected,
        stats.evaluations,
        stats.evaluations as f64 / steps.max(1) as f64
    );
    Ok(())
}
