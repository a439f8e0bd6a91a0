//! A complete Co-Simulation run, with the semantics of FMPy's `simulate_fmu` for FMI 2.0 CS
//! (fmpy 0.3.32, `fmpy/simulation.py`: `simulate_fmu`, `simulateCS`, `Input`, `Recorder`), so
//! that `ies simulate` and `fmpy simulate` give the same table for the same arguments:
//!
//! - start/stop time from the arguments, else `DefaultExperiment`, else 0 and start + 1;
//! - output interval (= communication step) from the argument, else `DefaultExperiment
//!   stepSize` doubled until at most 1000 steps, else FMPy's `auto_interval`;
//! - communication points `t0 + (n+1)·h`, shortened to the next input event (a repeated time
//!   in the input table, or a change of a discrete/tunable input) if the FMU can handle variable
//!   steps, and to the stop time;
//! - start values set in Instantiated mode when FMPy's `settable_in_instantiated` holds, the
//!   others in Initialization mode when `settable_in_initialization_mode` holds;
//! - inputs: Real continuous variables interpolated linearly, the others (and discrete or
//!   tunable Reals) held at the last sample (step); before the first and after the last sample
//!   the end values are held;
//! - recorded: time, then the Real, Integer and Boolean outputs (in that order), after
//!   initialisation and after every step.
//!
//! Deliberate differences: unknown start-value names and values that cannot be set are
//! errors (FMPy ignores them unless validating); a step that returns fmi2Discard without the FMU
//! asking to terminate is an error (FMPy retries the same step forever).
//!
//! One job per file: this one the run itself (start values, the stepping loop); `options.rs`
//! the options, `inputs.rs` the input table and its interpolation, `recorder.rs` what is
//! recorded and the result, `time_grid.rs` start, stop and step, `python_repr.rs` floats as
//! Python prints and compares them.

mod inputs;
mod options;
mod python_repr;
mod recorder;
mod time_grid;

use crate::error::{Error, Result};
use crate::fmu::Fmu;
use crate::instance::Instance;
use crate::model_description::{Causality, Initial, ScalarVariable, Value, VarType, Variability};

pub use inputs::{check_inputs, InputTable};
pub use options::SimulationOptions;
pub use python_repr::{isclose, python_float_repr};
pub use recorder::SimulationResult;
pub use time_grid::{auto_interval, TimeGrid};

use inputs::Inputs;
use recorder::{recorded_variables, Recorder};

/// Converts a start value given as text, by the variable's type (as FMPy does: `float`, `int`,
/// `true`/`false` in any case, or the text itself).
///
/// # Errors
/// [`Error::InvalidValue`].
pub fn parse_value(variable: &ScalarVariable, text: &str) -> Result<Value> {
    let bad = || {
        Error::InvalidValue(format!(
            "\"{text}\" is not a valid {} value for \"{}\"",
            variable.var_type().name(),
            variable.name
        ))
    };
    Ok(match variable.var_type() {
        VarType::Real => Value::Real(text.trim().parse().map_err(|_| bad())?),
        VarType::Integer => Value::Integer(text.trim().parse().map_err(|_| bad())?),
        VarType::Boolean => match text.trim().to_ascii_lowercase().as_str() {
            "true" => Value::Boolean(true),
            "false" => Value::Boolean(false),
            _ => return Err(bad()),
        },
        VarType::String => Value::String(text.to_owned()),
    })
}

fn settable_in_instantiated(v: &ScalarVariable) -> bool {
    v.causality == Causality::Input
        || (v.variability != Variability::Constant
            && matches!(v.initial(), Some(Initial::Approx | Initial::Exact)))
}

fn settable_in_initialization_mode(v: &ScalarVariable) -> bool {
    v.causality == Causality::Input
        || (v.causality != Causality::Parameter && v.variability == Variability::Tunable)
        || (v.variability != Variability::Constant && v.initial() == Some(Initial::Exact))
}

/// Simulates an FMU as `fmpy simulate` does. `progress(t)` is called after every step.
///
/// # Errors
/// Any [`Error`] of the FMU calls; [`Error::UnknownVariable`] or [`Error::InvalidValue`] for
/// start values that do not exist or cannot be set.
pub fn simulate(
    fmu: &Fmu,
    options: &SimulationOptions,
    progress: &mut dyn FnMut(f64),
) -> Result<SimulationResult> {
    let md = fmu.model_description();
    let grid = TimeGrid::resolve(md, options)?;
    let (start_time, stop_time, h) = (grid.start_time, grid.stop_time, grid.output_interval);
    let mut start_values = options
        .start_values
        .iter()
        .map(|(name, text)| {
            let v = md.variable(name)?;
            Ok((v, parse_value(v, text)?))
        })
        .collect::<Result<Vec<_>>>()?;
    // Refused before anything is instantiated, so that no clean-up call can fail first.
    if let Some((v, _)) = start_values
        .iter()
        .find(|(v, _)| !settable_in_instantiated(v) && !settable_in_initialization_mode(v))
    {
        return Err(Error::InvalidValue(format!(
            "the start value of \"{}\" cannot be set (causality {:?}, variability {:?})",
            v.name, v.causality, v.variability
        )));
    }
    let inputs = Inputs::new(md, options.input.as_ref())?;
    let can_vary = md.co_simulation.can_handle_variable_communication_step_size;

    let mut inst = fmu.instantiate(&md.model_name, options.debug_logging)?;
    inst.setup_experiment(md.default_experiment.tolerance, start_time, Some(stop_time))?;
    let mut apply = |inst: &mut Instance, settable: fn(&ScalarVariable) -> bool| -> Result<()> {
        let mut rest = Vec::new();
        for (v, value) in start_values.drain(..) {
            if settable(v) {
                inst.set(&v.name, &value)?;
            } else {
                rest.push((v, value));
            }
        }
        start_values = rest;
        Ok(())
    };
    apply(&mut inst, settable_in_instantiated)?;
    inst.enter_initialization_mode()?;
    apply(&mut inst, settable_in_initialization_mode)?;
    let mut time = start_time;
    inputs.apply(&mut inst, time, false)?;
    inst.exit_initialization_mode()?;

    let mut recorder = Recorder::new(&recorded_variables(md));
    recorder.sample(&mut inst, time)?;
    let mut n_steps: u64 = 0;
    loop {
        if time > stop_time || isclose(time, stop_time) {
            break;
        }
        // t0 + (n+1)·h, never accumulated.
        let next_regular_point = start_time + (n_steps + 1) as f64 * h;
        let mut next_point = next_regular_point;
        let next_input_event = inputs.next_event(time);
        if can_vary && next_point > next_input_event && !isclose(next_point, next_input_event) {
            next_point = next_input_event;
        }
        if next_point > stop_time && !isclose(next_point, stop_time) {
            if can_vary {
                next_point = stop_time;
            } else {
                break;
            }
        }
        inputs.apply(&mut inst, time, true)?;
        match inst.do_step(time, next_point - time) {
            Ok(_) => time = next_point,
            Err(Error::Call {
                status: crate::Status::Discard,
                last_successful_time,
                last_message,
                function,
            }) => {
                if inst.boolean_status_terminated() == Some(true) {
                    time = last_successful_time.unwrap_or(time);
                    recorder.sample(&mut inst, time)?;
                    break;
                }
                return Err(Error::Call {
                    function,
                    status: crate::Status::Discard,
                    last_successful_time,
                    last_message,
                });
            }
            Err(e) => return Err(e),
        }
        recorder.sample(&mut inst, time)?;
        if isclose(time, next_regular_point) {
            n_steps += 1;
        }
        progress(time);
    }
    inst.terminate()?;
    Ok(recorder.result)
}
