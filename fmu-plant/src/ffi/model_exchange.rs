//! Model Exchange: modes, time, continuous states, derivatives (the plant has no events).

use super::pointers::{out, slice, slice_mut};
use crate::types::{Fmi2Boolean, Fmi2Real, Status, FMI2_FALSE};

/// `fmi2EventInfo`.
#[repr(C)]
pub struct Fmi2EventInfo {
    /// `newDiscreteStatesNeeded`.
    pub new_discrete_states_needed: Fmi2Boolean,
    /// `terminateSimulation`.
    pub terminate_simulation: Fmi2Boolean,
    /// `nominalsOfContinuousStatesChanged`.
    pub nominals_of_continuous_states_changed: Fmi2Boolean,
    /// `valuesOfContinuousStatesChanged`.
    pub values_of_continuous_states_changed: Fmi2Boolean,
    /// `nextEventTimeDefined`.
    pub next_event_time_defined: Fmi2Boolean,
    /// `nextEventTime`.
    pub next_event_time: Fmi2Real,
}

fmi2_function! {
    /// `fmi2EnterEventMode`.
    fn fmi2EnterEventMode(c) as EnterEventMode,
    |inst| {
        Ok(inst.enter_event_mode())
    }
}

fmi2_function! {
    /// `fmi2NewDiscreteStates`: the plant has no events, so nothing changes.
    fn fmi2NewDiscreteStates(c, info: *mut Fmi2EventInfo) as NewDiscreteStates,
    |inst| {
        *out(inst, F, "fmi2eventInfo", info)? = Fmi2EventInfo {
            new_discrete_states_needed: FMI2_FALSE,
            terminate_simulation: FMI2_FALSE,
            nominals_of_continuous_states_changed: FMI2_FALSE,
            values_of_continuous_states_changed: FMI2_FALSE,
            next_event_time_defined: FMI2_FALSE,
            next_event_time: 0.0,
        };
        Ok(Status::Ok)
    }
}

fmi2_function! {
    /// `fmi2EnterContinuousTimeMode`.
    fn fmi2EnterContinuousTimeMode(c) as EnterContinuousTimeMode,
    |inst| {
        Ok(inst.enter_continuous_time_mode())
    }
}

fmi2_function! {
    /// `fmi2CompletedIntegratorStep`: never requests an event or termination.
    fn fmi2CompletedIntegratorStep(
        c,
        _no_set_fmu_state_prior: Fmi2Boolean,
        enter_event_mode: *mut Fmi2Boolean,
        terminate_simulation: *mut Fmi2Boolean,
    ) as CompletedIntegratorStep,
    |inst| {
        *out(inst, F, "enterEventMode", enter_event_mode)? = FMI2_FALSE;
        *out(inst, F, "terminateSimulation", terminate_simulation)? = FMI2_FALSE;
        Ok(Status::Ok)
    }
}

fmi2_function! {
    /// `fmi2SetTime`.
    fn fmi2SetTime(c, time: Fmi2Real) as SetTime,
    |inst| {
        Ok(inst.set_time(time))
    }
}

fmi2_function! {
    /// `fmi2SetContinuousStates`.
    fn fmi2SetContinuousStates(c, x: *const Fmi2Real, nx: usize) as SetContinuousStates,
    |inst| {
        Ok(inst.set_continuous_states(slice(inst, F, "x", x, nx)?))
    }
}

fmi2_function! {
    /// `fmi2GetDerivatives`.
    fn fmi2GetDerivatives(c, dx: *mut Fmi2Real, nx: usize) as GetDerivatives,
    |inst| {
        Ok(inst.get_derivatives(slice_mut(inst, F, "derivatives", dx, nx)?))
    }
}

fmi2_function! {
    /// `fmi2GetEventIndicators`: the FMU has none (`ni` must be 0).
    fn fmi2GetEventIndicators(c, z: *mut Fmi2Real, ni: usize) as GetEventIndicators,
    |inst| {
        Ok(inst.get_event_indicators(slice_mut(inst, F, "eventIndicators", z, ni)?))
    }
}

fmi2_function! {
    /// `fmi2GetContinuousStates`.
    fn fmi2GetContinuousStates(c, x: *mut Fmi2Real, nx: usize) as GetContinuousStates,
    |inst| {
        Ok(inst.get_continuous_states(slice_mut(inst, F, "x", x, nx)?))
    }
}

fmi2_function! {
    /// `fmi2GetNominalsOfContinuousStates`.
    fn fmi2GetNominalsOfContinuousStates(c, x: *mut Fmi2Real, nx: usize) as GetNominalsOfContinuousStates,
    |inst| {
        Ok(inst.get_nominals(slice_mut(inst, F, "x_nominal", x, nx)?))
    }
}
