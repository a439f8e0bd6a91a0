//! The C ABI: every `fmi2*` symbol of FMI 2.0 (common, Model Exchange and Co-Simulation), and
//! the only `extern "C"` code of the workspace.
//!
//! Each function is a shim made by [`fmi2_function!`]: [`guard`] checks the instance pointer,
//! the interface and the allowed-state mask of [`Function`], catches panics (reported as
//! `fmi2Error` through the logger, see [`crate::panic_hook`]; the instance moves to the error
//! state, the host survives), and maps an `fmi2Error` result to the error state; inside,
//! pointers and lengths are checked and turned into slices and `&str` ([`pointers`]), and one
//! safe method of [`PlantInstance`] does the work. Files by job: [`lifecycle`] (instantiate,
//! set-up, initialization, terminate, reset, logging), [`values`] (get/set, directional
//! derivatives), [`fmu_state`], [`co_simulation`], [`model_exchange`].
//!
//! # Safety (for every function)
//! The caller follows FMI 2.0.5: `c` is NULL or a pointer returned by `fmi2Instantiate` and not
//! yet freed; array arguments point to at least the given number of elements (or are NULL, which
//! is reported as an error when the count is not zero); strings are NUL-terminated; FMU-state
//! pointers come from this FMU. Calls on one instance are not concurrent.

use crate::instance::PlantInstance;
use crate::panic_hook;
use crate::state_machine::{Function, Interface, ModelState};
use crate::types::{Fmi2Component, Fmi2StatusRaw, InterfaceType, Status};

/// Defines one exported FMI function: its doc line, symbol and C parameters after the
/// component, the [`Function`] it is (name and allowed states), and a body on the guarded
/// instance that returns `Result<Status, Status>` (so that pointer checks can use `?`; the
/// constant `F` is the function). The body runs inside the guard's `unsafe` block: it may call
/// the pointer helpers of [`pointers`], whose contracts the module docs state.
macro_rules! fmi2_function {
    (
        $(#[doc = $doc:literal])*
        fn $name:ident($c:ident $(, $arg:ident: $ty:ty)* $(,)?) as $function:ident,
        |$inst:pat_param| $body:block
    ) => {
        $(#[doc = $doc])*
        ///
        /// # Safety
        /// See the module docs of `ffi`.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(
            $c: $crate::types::Fmi2Component
            $(, $arg: $ty)*
        ) -> $crate::types::Fmi2StatusRaw {
            #[allow(dead_code)]
            const F: $crate::state_machine::Function = $crate::state_machine::Function::$function;
            // SAFETY: the module contract; the body checks every pointer before it uses it.
            unsafe {
                super::guard($c, F, |$inst| super::status_of(|| $body))
            }
        }
    };
}

pub mod co_simulation;
pub mod fmu_state;
pub mod lifecycle;
pub mod model_exchange;
mod pointers;
pub mod values;

/// The status of a body whose pointer checks return their error status early.
fn status_of(body: impl FnOnce() -> Result<Status, Status>) -> Status {
    body().unwrap_or_else(|status| status)
}

/// Marks a live instance allocated by this FMU (best-effort detection of foreign or freed
/// pointers; it cannot make a dangling pointer safe).
const INSTANCE_MAGIC: u64 = 0x01E5_F01A_20C0_5E00;

/// What `fmi2Instantiate` allocates: the instance behind a magic number.
struct Boxed {
    magic: u64,
    instance: PlantInstance,
}

/// Runs `body` on the instance behind `c` if `function` may be called now; the boundary
/// policy in one place (see the module docs).
pub fn guard_instance(
    instance: &mut PlantInstance,
    function: Function,
    body: impl FnOnce(&mut PlantInstance) -> Status,
) -> Status {
    let name = function.name();
    let wrong_interface = match (function.interface(), instance.interface()) {
        (Interface::ModelExchange, InterfaceType::CoSimulation) => Some("Co-Simulation"),
        (Interface::CoSimulation, InterfaceType::ModelExchange) => Some("Model Exchange"),
        _ => None,
    };
    if let Some(kind) = wrong_interface {
        instance.report(
            Status::Error,
            &format!("{name}: not available for a {kind} instance (illegal call sequence)"),
        );
        instance.set_state(ModelState::Error);
        return Status::Error;
    }
    let state = instance.state();
    if !function.allowed_in(state) {
        let hint = if function == Function::CancelStep {
            " (fmi2DoStep is synchronous: no step is ever in progress)"
        } else {
            ""
        };
        instance.report(
            Status::Error,
            &format!(
                "{name}: illegal call sequence: not allowed in state {}{hint}",
                state.name()
            ),
        );
        instance.set_state(ModelState::Error);
        return Status::Error;
    }
    let status = match panic_hook::catch(|| body(&mut *instance)) {
        Ok(status) => status,
        Err(panic) => {
            instance.report(
                Status::Error,
                &format!(
                    "{name}: internal error (panic: {panic}); the instance is in the error state, roll back with fmi2SetFMUstate or call fmi2Reset"
                ),
            );
            Status::Error
        }
    };
    if status >= Status::Error && status != Status::Pending {
        instance.set_state(ModelState::Error);
    }
    let getter = matches!(
        function,
        Function::GetReal | Function::GetInteger | Function::GetBoolean | Function::GetString
    );
    if instance.logger().logging_on() && !getter {
        // Only with debug logging on (logEvents): a trace of the calls and their outcome.
        instance.report(
            Status::Ok,
            &format!(
                "{name} -> {status:?} (t = {} s, state {})",
                instance.core().time,
                instance.state().name()
            ),
        );
    }
    status
}

/// # Safety
/// `c` is NULL or a live instance of this FMU.
unsafe fn guard(
    c: Fmi2Component,
    function: Function,
    body: impl FnOnce(&mut PlantInstance) -> Status,
) -> Fmi2StatusRaw {
    if c.is_null() {
        return Status::Error.raw();
    }
    // SAFETY: by the caller contract `c` came from `fmi2Instantiate` (a `Box<Boxed>`), is not
    // freed and is not used concurrently; the magic check catches some misuse.
    let boxed = unsafe { &mut *c.cast::<Boxed>() };
    if boxed.magic != INSTANCE_MAGIC {
        return Status::Error.raw();
    }
    guard_instance(&mut boxed.instance, function, body).raw()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::logger::Logger;

    fn instance() -> PlantInstance {
        let plant = plant_model::Plant::default();
        let op = plant.nominal().expect("nominal");
        let guid = crate::model_description::guid(&crate::variables::table(&op, &plant.params));
        PlantInstance::new("t", InterfaceType::CoSimulation, &guid, Logger::silent("t"))
            .expect("instance")
    }

    #[test]
    fn a_panic_is_caught_and_becomes_fmi2_error() {
        let mut inst = instance();
        let status = guard_instance(&mut inst, Function::SetReal, |_| panic!("deliberate"));
        assert_eq!(status, Status::Error);
        assert_eq!(inst.state(), ModelState::Error);
        // Recovery: fmi2Reset is still allowed and works.
        assert_eq!(
            guard_instance(&mut inst, Function::Reset, PlantInstance::reset),
            Status::Ok
        );
        assert_eq!(inst.state(), ModelState::Instantiated);
    }

    #[test]
    fn illegal_sequence_is_refused_without_running_the_body() {
        let mut inst = instance();
        let mut ran = false;
        let status = guard_instance(&mut inst, Function::DoStep, |_| {
            ran = true;
            Status::Ok
        });
        assert_eq!(status, Status::Error);
        assert!(!ran);
        assert_eq!(inst.state(), ModelState::Error);
    }

    #[test]
    fn functions_of_the_other_interface_are_refused() {
        let mut inst = instance();
        assert_eq!(
            guard_instance(&mut inst, Function::SetTime, |i| i.set_time(1.0)),
            Status::Error
        );
    }
}
