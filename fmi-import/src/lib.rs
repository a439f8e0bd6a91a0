//! A safe importer for FMI 2.0 Co-Simulation FMUs, on `libloading`.
//!
//! ```no_run
//! use fmi_import::{CommunicationGrid, Fmu};
//! # fn main() -> Result<(), fmi_import::Error> {
//! let fmu = Fmu::open("model.fmu")?;
//! let mut a = fmu.instantiate("a", false)?;
//! a.setup_experiment(None, 0.0, Some(10.0))?;
//! a.enter_initialization_mode()?;
//! a.set_real_by_name("u", 1.0)?;
//! a.exit_initialization_mode()?;
//! let grid = CommunicationGrid::new(0.0, 0.1)?;
//! for k in 0..grid.steps_until(10.0) {
//!     a.do_grid_step(&grid, k)?;
//!     let _x = a.get_real_by_name("x")?;
//! }
//! # Ok(()) }
//! ```
//!
//! Design (see `shared/design/fmi-notes.md`):
//! - [`Fmu::open`] extracts into a fresh temporary folder per call, parses `modelDescription.xml`
//!   into typed structs ([`ModelDescription`]) and loads `binaries/linux64/<modelIdentifier>.so`.
//! - The loaded library lives in an `Arc` shared by the [`Fmu`] and all its [`Instance`]s, so it
//!   is unloaded only after the last instance was freed.
//! - [`Instance`] is `Send`: FMI 2.0.5 §2.1 allows moving an instance between threads.
//! - A program interrupted by SIGINT/SIGTERM runs no destructor: its signal handler calls
//!   [`remove_extraction_folders`] before it exits, so no `fmi-import-*` folder is left behind.
//! - The FMU's variadic logger is a small C shim (`src/logger_shim.c`) that formats with
//!   `vsnprintf` and forwards to the `log` crate, target [`LOG_TARGET`].
//! - Every failure is an [`Error`]; nothing here panics on user input or FMU behaviour.

#![warn(missing_docs)]

#[cfg(feature = "fmi-crate")]
pub mod cross_check;
mod error;
mod extraction;
mod ffi;
mod fmu;
mod instance;
mod logging;
pub mod model_description;
mod shared;
pub mod simulation;
mod status;
mod watchdog;

pub use error::{Error, Result};
pub use extraction::{extraction_folders, remove_extraction_folders};
pub use fmu::Fmu;
pub use instance::{CommunicationGrid, Instance, Phase, StateHandle};
pub use logging::LOG_TARGET;
pub use model_description::{
    Causality, CoSimulation, DefaultExperiment, Initial, ModelDescription, ScalarVariable, Value,
    VarType, Variability,
};
pub use simulation::{simulate, InputTable, SimulationOptions, SimulationResult};
pub use status::Status;
pub use watchdog::abandoned_instances;
