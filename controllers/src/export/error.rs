//! Why an instance could not be exported.

use mpc::problem::ProblemError;
use thiserror::Error;

/// Why an instance could not be exported.
#[derive(Debug, Error)]
pub enum ExportError {
    /// The problem or the solve input is malformed.
    #[error(transparent)]
    Problem(#[from] ProblemError),
    /// The plant's parameters differ from those `ies.fmu` publishes by default.
    #[error("the prediction model's plant parameters differ from the defaults of ies.fmu")]
    NonDefaultPlant,
    /// The objective description disagrees with the objective the engine minimizes.
    #[error("objective description disagrees with the engine at {at}: {described} vs {engine}")]
    Description {
        /// Where (initial guess, solution).
        at: &'static str,
        /// Cost from the description.
        described: f64,
        /// Cost from the engine.
        engine: f64,
    },
    /// The slow model's steady state (eq. 11c) was not found at a stage of the guess or the
    /// optimum.
    #[error("no steady state of the fast states at a stage of the trajectory")]
    NoSteadyState,
    /// The reference solve did not converge, so the instance has no optimum to compare with.
    #[error("the engine's reference solve ended with {0}")]
    NotConverged(String),
}
