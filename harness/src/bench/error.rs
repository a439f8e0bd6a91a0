//! Why `ies bench` could not run.

use std::path::PathBuf;

use controllers::closed_loop::ControlError;
use controllers::export::ExportError;
use controllers::supervisory::SupervisoryError;
use mpc::ProblemError;
use scenario::ScenarioError;
use schedule::ScheduleError;
use thiserror::Error;

use super::args::KINDS;
use crate::closed_loop::RunError;

/// Why the benchmark could not run.
#[derive(Debug, Error)]
pub enum BenchError {
    /// The scenario could not be loaded or realized.
    #[error("scenario: {0}")]
    Scenario(#[from] ScenarioError),
    /// The plant has no nominal point.
    #[error("plant: {0}")]
    Model(#[from] plant_model::ModelError),
    /// A problem could not be described.
    #[error("problem: {0}")]
    Problem(#[from] ProblemError),
    /// A controller (or the decomposition it is built on) failed.
    #[error("controller: {0}")]
    Control(#[from] ControlError),
    /// An instance could not be exported.
    #[error("export of {kind}: {source}")]
    Export {
        /// Instance kind.
        kind: String,
        /// Cause.
        source: ExportError,
    },
    /// An unknown instance kind was asked for.
    #[error("unknown instance kind {0:?} (known: {KINDS:?})")]
    UnknownKind(String),
    /// File input or output failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// JSON encoding or decoding failed.
    #[error("json: {0}")]
    Json(#[from] serde_json::Error),
    /// The settings are out of range.
    #[error("{0}")]
    Settings(String),
    /// The day-ahead plan (for the upper layer's instance) failed.
    #[error("day-ahead plan: {0}")]
    Schedule(#[from] ScheduleError),
    /// The supervisory controller could not be built.
    #[error("supervisory controller: {0}")]
    Supervisory(#[from] SupervisoryError),
    /// The closed loop an instance is taken from failed.
    #[error("closed loop: {0}")]
    Run(#[from] RunError),
    /// The FMU could not be opened.
    #[error("FMU: {0}")]
    Fmu(#[from] fmi_import::Error),
    /// The FMU could not be found or built.
    #[error("{0}")]
    NoFmu(String),
}
