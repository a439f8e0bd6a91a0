//! Getting and setting variables, and directional derivatives.

use super::pointers::{slice, slice_mut};
use crate::types::{Fmi2Boolean, Fmi2Integer, Fmi2Real, Fmi2String, Fmi2ValueReference};

fmi2_function! {
    /// `fmi2GetReal`.
    fn fmi2GetReal(c, vr: *const Fmi2ValueReference, nvr: usize, value: *mut Fmi2Real) as GetReal,
    |inst| {
        Ok(inst.get_real(slice(inst, F, "vr", vr, nvr)?, slice_mut(inst, F, "value", value, nvr)?))
    }
}

fmi2_function! {
    /// `fmi2GetInteger`.
    fn fmi2GetInteger(c, vr: *const Fmi2ValueReference, nvr: usize, value: *mut Fmi2Integer) as GetInteger,
    |inst| {
        Ok(inst.get_integer(slice(inst, F, "vr", vr, nvr)?, slice_mut(inst, F, "value", value, nvr)?))
    }
}

fmi2_function! {
    /// `fmi2GetBoolean`: the FMU has no Boolean variables.
    fn fmi2GetBoolean(c, vr: *const Fmi2ValueReference, nvr: usize, _value: *mut Fmi2Boolean) as GetBoolean,
    |inst| {
        Ok(inst.no_such_variables(F.name(), "Boolean", slice(inst, F, "vr", vr, nvr)?))
    }
}

fmi2_function! {
    /// `fmi2GetString`: the FMU has no String variables.
    fn fmi2GetString(c, vr: *const Fmi2ValueReference, nvr: usize, _value: *mut Fmi2String) as GetString,
    |inst| {
        Ok(inst.no_such_variables(F.name(), "String", slice(inst, F, "vr", vr, nvr)?))
    }
}

fmi2_function! {
    /// `fmi2SetReal`.
    fn fmi2SetReal(c, vr: *const Fmi2ValueReference, nvr: usize, value: *const Fmi2Real) as SetReal,
    |inst| {
        Ok(inst.set_real(slice(inst, F, "vr", vr, nvr)?, slice(inst, F, "value", value, nvr)?))
    }
}

fmi2_function! {
    /// `fmi2SetInteger`.
    fn fmi2SetInteger(c, vr: *const Fmi2ValueReference, nvr: usize, value: *const Fmi2Integer) as SetInteger,
    |inst| {
        Ok(inst.set_integer(slice(inst, F, "vr", vr, nvr)?, slice(inst, F, "value", value, nvr)?))
    }
}

fmi2_function! {
    /// `fmi2SetBoolean`: the FMU has no Boolean variables.
    fn fmi2SetBoolean(c, vr: *const Fmi2ValueReference, nvr: usize, _value: *const Fmi2Boolean) as SetBoolean,
    |inst| {
        Ok(inst.no_such_variables(F.name(), "Boolean", slice(inst, F, "vr", vr, nvr)?))
    }
}

fmi2_function! {
    /// `fmi2SetString`: the FMU has no String variables.
    fn fmi2SetString(c, vr: *const Fmi2ValueReference, nvr: usize, _value: *const Fmi2String) as SetString,
    |inst| {
        Ok(inst.no_such_variables(F.name(), "String", slice(inst, F, "vr", vr, nvr)?))
    }
}

fmi2_function! {
    /// `fmi2GetDirectionalDerivative`: exact, by forward-mode AD.
    fn fmi2GetDirectionalDerivative(
        c,
        unknown_refs: *const Fmi2ValueReference,
        n_unknown: usize,
        known_refs: *const Fmi2ValueReference,
        n_known: usize,
        dv_known: *const Fmi2Real,
        dv_unknown: *mut Fmi2Real,
    ) as GetDirectionalDerivative,
    |inst| {
        let unknowns = slice(inst, F, "vUnknown_ref", unknown_refs, n_unknown)?;
        let knowns = slice(inst, F, "vKnown_ref", known_refs, n_known)?;
        let seeds = slice(inst, F, "dvKnown", dv_known, n_known)?;
        let result = slice_mut(inst, F, "dvUnknown", dv_unknown, n_unknown)?;
        Ok(inst.directional_derivative(unknowns, knowns, seeds, result))
    }
}
