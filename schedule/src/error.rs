//! The errors of the day-ahead schedule.

use plant_model::ModelError;

/// Errors of the day-ahead schedule.
#[derive(Debug, thiserror::Error)]
pub enum ScheduleError {
    /// The plant model refused a point.
    #[error("plant model: {0}")]
    Model(#[from] ModelError),
    /// A quasi-steady state could not be found.
    #[error("quasi-steady state: {0}")]
    SteadyState(&'static str),
    /// A map could not be fitted or has the wrong curvature for its formulation.
    #[error("steady-state model: {0}")]
    Fit(&'static str),
    /// The scenario is unusable.
    #[error("scenario: {0}")]
    Scenario(#[from] scenario::ScenarioError),
    /// A setting outside its range ([`ScheduleSettings::validate`](crate::ScheduleSettings::validate)).
    #[error("setting {setting} = {value} must be {rule}")]
    Settings {
        /// The setting, as its field is named.
        setting: &'static str,
        /// The offending value.
        value: f64,
        /// What the value must be.
        rule: &'static str,
    },
    /// HiGHS did not return an optimal plan.
    #[error("MILP solver: {0}")]
    Solver(String),
}
