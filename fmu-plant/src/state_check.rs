//! The checks every simulation state must pass: after each `fmi2DoStep` (the states within
//! their physical range) and whenever a state comes from outside the live calls
//! (`fmi2SetFMUstate`, `fmi2DeSerializeFMUstate`): the same ranges and policies as
//! `fmi2SetReal`, `fmi2SetInteger`, `fmi2SetupExperiment` and the integrator's own
//! [`plant_model::Integrator::check`], so that a restored state cannot carry in what those
//! calls refuse (an input beyond its bound, a zero tolerance, a step size that never
//! advances).

use plant_model::variables::STATES;
use plant_model::{NX, NZ};

use crate::instance::{Core, ROUNDING_TOL, TIME_TOLERANCE};
use crate::state_machine::ModelState;
use crate::types::InterfaceType;
use crate::variables::{FmuVariable, Role, PARAMETERS};

/// How far (relative to the state's typical magnitude) a state may lie beyond its physical
/// range before a step is discarded: integration error near a bound of zero (a current or a
/// pressure decaying to 0 after a unit is switched off) is not a physical violation.
pub const STATE_SLACK: f64 = 1e-3;

/// A state outside its physical range.
#[derive(Debug, Clone, PartialEq)]
pub struct OutOfRange {
    /// State name.
    pub name: &'static str,
    /// Its value.
    pub value: f64,
    /// Physical minimum.
    pub min: f64,
    /// Physical maximum.
    pub max: f64,
}

impl std::fmt::Display for OutOfRange {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "state {} = {} left its physical range [{}, {}]",
            self.name, self.value, self.min, self.max
        )
    }
}

/// The first state of `x` outside its physical range (with [`STATE_SLACK`] times `typical`).
#[must_use]
pub fn state_out_of_range(x: &[f64; NX], typical: &[f64; NX]) -> Option<OutOfRange> {
    STATES
        .iter()
        .zip(x)
        .zip(typical)
        .find_map(|((spec, &value), &t)| {
            (!(value.is_finite() && spec.physically_possible(value, STATE_SLACK * t))).then_some(
                OutOfRange {
                    name: spec.name,
                    value,
                    min: spec.physical_min,
                    max: spec.physical_max,
                },
            )
        })
}

fn within(v: &FmuVariable, value: f64) -> bool {
    let slack = |bound: f64| ROUNDING_TOL * (1.0 + bound.abs());
    value.is_finite() && value >= v.min - slack(v.min) && value <= v.max + slack(v.max)
}

fn states_of(interface: InterfaceType) -> &'static [ModelState] {
    use ModelState::{
        ContinuousTimeMode, Error, EventMode, InitializationMode, Instantiated, StepComplete,
        StepFailed, Terminated,
    };
    match interface {
        InterfaceType::CoSimulation => &[
            Instantiated,
            InitializationMode,
            StepComplete,
            StepFailed,
            Terminated,
            Error,
        ],
        InterfaceType::ModelExchange => &[
            Instantiated,
            InitializationMode,
            EventMode,
            ContinuousTimeMode,
            Terminated,
            Error,
        ],
    }
}

/// Checks a state to be restored into an instance of `interface` with variable `table` and
/// typical state magnitudes `typical`; the message names the first field that fails.
pub fn check_core(
    core: &Core,
    interface: InterfaceType,
    table: &[FmuVariable],
    typical: &[f64; NX],
) -> Result<(), String> {
    if !states_of(interface).contains(&core.state) {
        return Err(format!(
            "state-machine state {} does not exist for a {interface:?} instance",
            core.state.name()
        ));
    }
    check_times(core)?;
    if let Some(tol) = core.tolerance {
        if !(tol > 0.0 && tol < 1.0) {
            return Err(format!("tolerance = {tol} must be in (0, 1)"));
        }
    }
    core.integrator
        .check()
        .map_err(|e| format!("integrator: {e}"))?;
    for v in table {
        let value = match v.role {
            Role::Input(i) => core.u[i],
            Role::Disturbance(i) => core.w[i],
            _ => continue,
        };
        if !within(v, value) {
            return Err(format!(
                "{} = {value} is outside [{}, {}], which fmi2SetReal enforces",
                v.name, v.min, v.max
            ));
        }
    }
    if let Some(i) = (0..NZ).find(|&i| core.z[i] != 0 && core.z[i] != 1) {
        return Err(format!(
            "integer input {} = {} must be 0 or 1",
            crate::variables::name_of(Role::IntegerInput(i)),
            core.z[i]
        ));
    }
    if let Some(e) = state_out_of_range(&core.x, typical) {
        return Err(e.to_string());
    }
    for p in PARAMETERS {
        p.check((p.get)(&core.plant.params))?;
    }
    core.plant
        .validate(&core.x, &core.u, &core.z, &core.w)
        .map_err(|e| e.to_string())
}

fn check_times(core: &Core) -> Result<(), String> {
    let all = [core.time, core.start_time, core.last_successful_time];
    if all.iter().any(|t| !t.is_finite()) {
        return Err(format!(
            "times must be finite, got time = {}, startTime = {}, last successful time = {}",
            core.time, core.start_time, core.last_successful_time
        ));
    }
    let tol = |t: f64| TIME_TOLERANCE * t.abs().max(1.0);
    let ordered = core.start_time <= core.last_successful_time + tol(core.start_time)
        && core.last_successful_time <= core.time + tol(core.time);
    if !ordered {
        return Err(format!(
            "times must satisfy startTime <= last successful time <= time, got {} / {} / {}",
            core.start_time, core.last_successful_time, core.time
        ));
    }
    if let Some(stop) = core.stop_time {
        if !(stop.is_finite() && stop >= core.start_time && core.time <= stop + tol(stop)) {
            return Err(format!(
                "stopTime = {stop} must be finite, not before startTime = {} and not before time = {}",
                core.start_time, core.time
            ));
        }
    }
    Ok(())
}
