//! One fixed-grid run through this importer and through the `fmi` crate (rust-fmi 0.8), a
//! second, independent FMI 2.0 importer (its own unzip, XML reader, bindgen bindings, logger).
//! Equal trajectories from both show that neither importer distorts the FMU's results.
//!
//! Only with the cargo feature `fmi-crate` (the `fmi` build needs libclang).

use std::path::Path;

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation as _, Common};

use crate::error::{Error, Result};
use crate::instance::CommunicationGrid;
use crate::model_description::VarType;
use crate::Fmu;

/// A run with constant Real inputs on a uniform grid.
#[derive(Debug, Clone)]
pub struct FixedRun {
    /// Start time t0 (s).
    pub start_time: f64,
    /// Communication step h (s).
    pub step: f64,
    /// Number of steps.
    pub steps: u64,
    /// Real inputs set after initialisation and held.
    pub real_inputs: Vec<(String, f64)>,
    /// Real variables recorded at t0 and after each step.
    pub real_outputs: Vec<String>,
}

/// `rows[k][j]`: output j at `t0 + k h`.
pub type Trajectory = Vec<Vec<f64>>;

/// The run through [`Fmu`] (this crate).
///
/// # Errors
/// Any [`Error`] of opening or calling the FMU.
pub fn run_fmi_import(path: &Path, run: &FixedRun) -> Result<Trajectory> {
    let fmu = Fmu::open(path)?;
    let md = fmu.model_description();
    let inputs = value_refs(md, run.real_inputs.iter().map(|(n, _)| n.as_str()))?;
    let values: Vec<f64> = run.real_inputs.iter().map(|(_, v)| *v).collect();
    let outputs = value_refs(md, run.real_outputs.iter().map(String::as_str))?;
    let mut inst = fmu.instantiate("fmi-import", false)?;
    inst.setup_experiment(None, run.start_time, None)?;
    inst.enter_initialization_mode()?;
    inst.exit_initialization_mode()?;
    inst.set_real(&inputs, &values)?;
    let grid = CommunicationGrid::new(run.start_time, run.step)?;
    let mut rows = Vec::with_capacity(run.steps as usize + 1);
    let mut row = vec![0.0; outputs.len()];
    inst.get_real(&outputs, &mut row)?;
    rows.push(row.clone());
    for k in 0..run.steps {
        inst.do_grid_step(&grid, k)?;
        inst.get_real(&outputs, &mut row)?;
        rows.push(row.clone());
    }
    inst.terminate()?;
    Ok(rows)
}

/// The same run through the `fmi` crate. Value references are taken from the `fmi` crate's
/// own model-description reader.
///
/// # Errors
/// [`Error::FmiCrate`] with the `fmi` crate's message.
pub fn run_fmi_crate(path: &Path, run: &FixedRun) -> Result<Trajectory> {
    let e = |err: &dyn std::fmt::Display| Error::FmiCrate(err.to_string());
    let import: Fmi2Import = fmi::import::from_path(path).map_err(|x| e(&x))?;
    let md = fmi::traits::FmiImport::model_description(&import);
    let vr = |name: &str| -> Result<u32> {
        md.model_variables
            .variables
            .iter()
            .find(|v| v.name == name)
            .map(|v| v.value_reference)
            .ok_or_else(|| Error::UnknownVariable {
                name: name.to_owned(),
            })
    };
    let inputs = run
        .real_inputs
        .iter()
        .map(|(n, _)| vr(n))
        .collect::<Result<Vec<_>>>()?;
    let values: Vec<f64> = run.real_inputs.iter().map(|(_, v)| *v).collect();
    let outputs = run
        .real_outputs
        .iter()
        .map(|n| vr(n))
        .collect::<Result<Vec<_>>>()?;
    let mut inst = import
        .instantiate_cs("fmi-crate", false, false)
        .map_err(|x| e(&x))?;
    Common::setup_experiment(&mut inst, None, run.start_time, None).map_err(|x| e(&x))?;
    Common::enter_initialization_mode(&mut inst).map_err(|x| e(&x))?;
    Common::exit_initialization_mode(&mut inst).map_err(|x| e(&x))?;
    Common::set_real(&mut inst, &inputs, &values).map_err(|x| e(&x))?;
    let mut rows = Vec::with_capacity(run.steps as usize + 1);
    let mut row = vec![0.0; outputs.len()];
    Common::get_real(&mut inst, &outputs, &mut row).map_err(|x| e(&x))?;
    rows.push(row.clone());
    for k in 0..run.steps {
        // The same communication points as CommunicationGrid: t0 + k h, never accumulated.
        let t = run.start_time + k as f64 * run.step;
        let t_next = run.start_time + (k + 1) as f64 * run.step;
        inst.do_step(t, t_next - t, true).map_err(|x| e(&x))?;
        Common::get_real(&mut inst, &outputs, &mut row).map_err(|x| e(&x))?;
        rows.push(row.clone());
    }
    Common::terminate(&mut inst).map_err(|x| e(&x))?;
    Ok(rows)
}

fn value_refs<'a>(
    md: &crate::ModelDescription,
    names: impl Iterator<Item = &'a str>,
) -> Result<Vec<u32>> {
    names
        .map(|n| md.value_reference(n, VarType::Real))
        .collect()
}
