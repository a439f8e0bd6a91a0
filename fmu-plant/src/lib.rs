//! The FMI 2.0 boundary of the integrated energy system plant: `ies.fmu`.
//!
//! The cdylib `ies.so` exports every FMI 2.0 function (common, Co-Simulation, Model Exchange);
//! the physics is plant-model's, never copied here. Layers, outermost first:
//!
//! 1. [`ffi`]: the `extern "C"` shims (the only unsafe code besides the logger call): pointer and
//!    length checks, panics caught and logged ([`panic_hook`]), the state-machine guard
//!    ([`state_machine`]).
//! 2. [`instance::PlantInstance`]: safe methods, one per FMI function, with the bad-input policy
//!    (clamp with `fmi2Warning` or reject with `fmi2Error`, per variable; see
//!    `documentation/index.html`) and FMU state snapshots ([`snapshot`]).
//! 3. `plant_model`: evaluation, validation, the adaptive integrator and AD Jacobians.
//!
//! [`variables`] is the FMU's variable table (built from plant-model's), and
//! [`model_description`] turns it into `modelDescription.xml`, the documentation page and the
//! GUID, which the binary recomputes at `fmi2Instantiate`.
#![deny(unsafe_code)]
#![warn(missing_docs)]

pub mod fault;
#[allow(unsafe_code)]
pub mod ffi;
pub mod instance;
#[allow(unsafe_code)]
pub mod logger;
pub mod model_description;
pub mod panic_hook;
pub mod snapshot;
pub mod state_check;
pub mod state_machine;
pub mod tolerance;
pub mod types;
pub mod variables;
