//! Co-Simulation: stepping and the status queries.

use super::pointers::out;
use crate::instance::PlantInstance;
use crate::state_machine::{Function, ModelState};
use crate::types::{
    status_kind, Fmi2Boolean, Fmi2Integer, Fmi2Real, Fmi2StatusKindRaw, Fmi2StatusRaw, Fmi2String,
    Fmi2ValueReference, Status, FMI2_FALSE,
};

fn unavailable(inst: &PlantInstance, f: Function, kind: Fmi2StatusKindRaw) -> Status {
    inst.report(
        Status::Error,
        &format!(
            "{}: status kind {kind} is not available from this function",
            f.name()
        ),
    )
}

/// fmi2Error with a message for a capability this FMU does not have, unless nothing is asked.
fn not_supported(inst: &PlantInstance, nvr: usize, message: &str) -> Status {
    if nvr == 0 {
        Status::Ok
    } else {
        inst.report(Status::Error, message)
    }
}

fmi2_function! {
    /// `fmi2SetRealInputDerivatives`: not supported (`canInterpolateInputs=false`).
    fn fmi2SetRealInputDerivatives(
        c,
        _vr: *const Fmi2ValueReference,
        nvr: usize,
        _order: *const Fmi2Integer,
        _value: *const Fmi2Real,
    ) as SetRealInputDerivatives,
    |inst| {
        Ok(not_supported(inst, nvr, "fmi2SetRealInputDerivatives: not supported (canInterpolateInputs=false)"))
    }
}

fmi2_function! {
    /// `fmi2GetRealOutputDerivatives`: not supported (`maxOutputDerivativeOrder=0`).
    fn fmi2GetRealOutputDerivatives(
        c,
        _vr: *const Fmi2ValueReference,
        nvr: usize,
        _order: *const Fmi2Integer,
        _value: *mut Fmi2Real,
    ) as GetRealOutputDerivatives,
    |inst| {
        Ok(not_supported(inst, nvr, "fmi2GetRealOutputDerivatives: not supported (maxOutputDerivativeOrder=0)"))
    }
}

fmi2_function! {
    /// `fmi2DoStep`.
    fn fmi2DoStep(
        c,
        current_communication_point: Fmi2Real,
        communication_step_size: Fmi2Real,
        _no_set_fmu_state_prior: Fmi2Boolean,
    ) as DoStep,
    |inst| {
        Ok(inst.do_step(current_communication_point, communication_step_size))
    }
}

fmi2_function! {
    /// `fmi2CancelStep`: steps are synchronous, so this is always an illegal call.
    fn fmi2CancelStep(c) as CancelStep,
    |_| {
        Ok(Status::Error)
    }
}

fmi2_function! {
    /// `fmi2GetStatus`: no kind applies (steps are never pending).
    fn fmi2GetStatus(c, kind: Fmi2StatusKindRaw, value: *mut Fmi2StatusRaw) as GetStatus,
    |inst| {
        let v = out(inst, F, "value", value)?;
        if kind != status_kind::DO_STEP_STATUS {
            return Ok(unavailable(inst, F, kind));
        }
        let status = if inst.state() == ModelState::StepFailed {
            Status::Discard
        } else {
            Status::Ok
        };
        *v = status.raw();
        Ok(Status::Ok)
    }
}

fmi2_function! {
    /// `fmi2GetRealStatus`: `fmi2LastSuccessfulTime`.
    fn fmi2GetRealStatus(c, kind: Fmi2StatusKindRaw, value: *mut Fmi2Real) as GetRealStatus,
    |inst| {
        let v = out(inst, F, "value", value)?;
        if kind != status_kind::LAST_SUCCESSFUL_TIME {
            return Ok(unavailable(inst, F, kind));
        }
        *v = inst.core().last_successful_time;
        Ok(Status::Ok)
    }
}

fmi2_function! {
    /// `fmi2GetIntegerStatus`: no integer status kind exists in FMI 2.0.
    fn fmi2GetIntegerStatus(c, kind: Fmi2StatusKindRaw, _value: *mut Fmi2Integer) as GetIntegerStatus,
    |inst| {
        Ok(unavailable(inst, F, kind))
    }
}

fmi2_function! {
    /// `fmi2GetBooleanStatus`: `fmi2Terminated` (always false: the plant never ends a simulation).
    fn fmi2GetBooleanStatus(c, kind: Fmi2StatusKindRaw, value: *mut Fmi2Boolean) as GetBooleanStatus,
    |inst| {
        let v = out(inst, F, "value", value)?;
        if kind != status_kind::TERMINATED {
            return Ok(unavailable(inst, F, kind));
        }
        *v = FMI2_FALSE;
        Ok(Status::Ok)
    }
}

fmi2_function! {
    /// `fmi2GetStringStatus`: no kind applies (steps are never pending).
    fn fmi2GetStringStatus(c, kind: Fmi2StatusKindRaw, _value: *mut Fmi2String) as GetStringStatus,
    |inst| {
        Ok(unavailable(inst, F, kind))
    }
}
