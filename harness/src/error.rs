//! The errors of `ies run` and `ies merge`.

use std::error::Error;
use std::path::PathBuf;

use controllers::closed_loop::ControlError;

use crate::outdir::OutError;
use crate::results::UnknownController;

/// Errors of a study.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// A command-line value is unusable.
    #[error("{0}")]
    Usage(String),
    /// A controller name is unknown.
    #[error(transparent)]
    Controller(#[from] UnknownController),
    /// The scenario could not be built or realized.
    #[error("scenario")]
    Scenario(#[from] scenario::ScenarioError),
    /// The day-ahead plan failed.
    #[error("day-ahead plan for capacity {capacity}: {message}")]
    Plan {
        /// Capacity c.
        capacity: f64,
        /// What failed.
        message: String,
    },
    /// The decomposition (or another controller set-up step) failed.
    #[error(transparent)]
    Control(#[from] ControlError),
    /// The FMU could not be found or built.
    #[error("FMU: {0}")]
    Fmu(String),
    /// The FMU could not be opened (its causes follow, each once).
    #[error("cannot open the FMU {}", .path.display())]
    Open {
        /// The FMU file.
        path: PathBuf,
        /// The importer's error.
        #[source]
        source: fmi_import::Error,
    },
    /// The results folder refused or failed.
    #[error(transparent)]
    Out(#[from] OutError),
    /// A result file could not be read back.
    #[error("{path}: {message}")]
    Read {
        /// The file.
        path: PathBuf,
        /// What failed.
        message: String,
    },
    /// Writing a result failed.
    #[error("{path}: {message}")]
    Output {
        /// The file.
        path: PathBuf,
        /// What failed.
        message: String,
    },
    /// Writing a figure failed.
    #[error("{path}: {message}")]
    Plot {
        /// The folder.
        path: PathBuf,
        /// What failed.
        message: String,
    },
    /// Shards that do not make one study.
    #[error("merge: {0}")]
    Merge(String),
    /// Some runs failed or stopped early; everything computed is written.
    #[error("{} run(s) did not complete (results up to the failure are in {}):\n{}", .runs.len(), .out.display(), .runs.join("\n"))]
    Runs {
        /// The study folder.
        out: PathBuf,
        /// One line per run.
        runs: Vec<String>,
    },
    /// A signal stopped the study; everything computed is written.
    #[error("stopped by {signal}: the partial results are in {} (summaries marked incomplete)", .out.display())]
    Interrupted {
        /// `SIGINT` or `SIGTERM`.
        signal: &'static str,
        /// The study folder.
        out: PathBuf,
    },
}

/// `error` and its causes on one line, each cause once (a cause whose text its parent already
/// shows is left out).
pub fn error_chain(error: &dyn Error) -> String {
    let mut text = error.to_string();
    let mut source = error.source();
    while let Some(cause) = source {
        let c = cause.to_string();
        if !text.contains(&c) {
            text.push_str(": ");
            text.push_str(&c);
        }
        source = cause.source();
    }
    text
}
