//! The errors of `ies run` and `ies merge`. Every variant keeps its cause as a typed
//! `#[source]` (never its text), so that [`error_chain`] and a caller matching on the cause
//! both see it.

mod chain;

use std::error::Error;
use std::io;
use std::path::PathBuf;
use std::process::ExitStatus;

use controllers::closed_loop::ControlError;

use crate::controller_name::UnknownController;
use crate::outdir::OutError;
use crate::report::ReadError;

pub use chain::error_chain;

/// Errors of a study.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// A command-line value is unusable (the message says which and why; there is no cause).
    #[error("{0}")]
    Usage(String),
    /// The SIGINT/SIGTERM handler could not be installed.
    #[error("cannot handle SIGINT/SIGTERM")]
    Signals(#[source] io::Error),
    /// The study's thread pool could not be built.
    #[error("cannot build the thread pool")]
    ThreadPool(#[source] rayon::ThreadPoolBuildError),
    /// A controller name is unknown.
    #[error(transparent)]
    Controller(#[from] UnknownController),
    /// The scenario could not be built or realized.
    #[error("scenario")]
    Scenario(#[from] scenario::ScenarioError),
    /// The day-ahead plan failed.
    #[error("day-ahead plan for capacity {capacity}")]
    Plan {
        /// Capacity c.
        capacity: f64,
        /// The planner's error.
        #[source]
        source: schedule::ScheduleError,
    },
    /// The decomposition (or another controller set-up step) failed.
    #[error(transparent)]
    Control(#[from] ControlError),
    /// The FMU named (by `--fmu`, `$IES_FMU` or the default path) is not a file.
    #[error("FMU: {} does not exist", .0.display())]
    FmuMissing(PathBuf),
    /// `cargo xtask fmu` could not be started.
    #[error("FMU: cannot start cargo xtask fmu")]
    FmuBuildStart(#[source] io::Error),
    /// `cargo xtask fmu` ran and failed.
    #[error("FMU: cargo xtask fmu failed ({0})")]
    FmuBuild(ExitStatus),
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
    #[error("cannot read {}", .path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// What failed.
        #[source]
        source: ReadFileError,
    },
    /// Writing a result failed.
    #[error("cannot write {}", .path.display())]
    Output {
        /// The file.
        path: PathBuf,
        /// The file system's error.
        #[source]
        source: io::Error,
    },
    /// Drawing a figure failed.
    #[error("cannot draw the figures in {}", .path.display())]
    Plot {
        /// The folder.
        path: PathBuf,
        /// The plotting library's error.
        #[source]
        source: Box<dyn Error + Send + Sync>,
    },
    /// Shards that do not make one study.
    #[error("merge")]
    Merge(#[from] MergeError),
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

/// Why a result file could not be read back (the cause of [`StudyError::Read`]).
#[derive(Debug, thiserror::Error)]
pub enum ReadFileError {
    /// The file system's error.
    #[error(transparent)]
    Io(#[from] io::Error),
    /// A JSON file that does not parse as what the study wrote.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    /// A run's CSV that is not one the study wrote.
    #[error(transparent)]
    Csv(#[from] ReadError),
}

/// Why `ies merge` refused its folders.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    /// A folder without `study.json`.
    #[error("{} has no study.json: not a shard's folder", .0.display())]
    NotAShard(PathBuf),
    /// Two folders whose studies differ beyond the shard.
    #[error("{} is a shard of another study than {} (their study.json differ beyond the shard)", .shard.display(), .first.display())]
    OtherStudy {
        /// The folder that differs.
        shard: PathBuf,
        /// The first folder named.
        first: PathBuf,
    },
    /// Runs that no folder holds.
    #[error("{} run(s) are in none of the folders (run their shards first):\n{}", .runs.len(), .runs.join("\n"))]
    Missing {
        /// One line per missing run.
        runs: Vec<String>,
    },
}
