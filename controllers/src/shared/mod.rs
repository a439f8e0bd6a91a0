//! What P1 ([`crate::dempc`]) and P2 to P4 ([`crate::supervisory`]) share, one level below
//! both, so that neither imports the other: the z-gating of the inputs ([`gating`]), the money
//! terms of eq. (5) and the global objective's weights ([`economics`]), the SQP settings of the
//! controllers' solves ([`solver`]), the range checks of their settings ([`settings_check`]),
//! the soft state bounds of every problem ([`state_bounds`]), and what every controller is
//! built from ([`setup`]: [`Problem`], [`Setup`], the paper's decomposition).

pub mod economics;
pub mod gating;
pub mod settings_check;
pub mod setup;
pub mod solver;
pub mod state_bounds;

pub use economics::{power_stage, EconomicWeights, ECONOMIC_WEIGHTS};
pub use gating::{gated_bounds, input_bounds, input_range};
pub use settings_check::SettingsError;
pub use setup::{paper_decomposition, plant_indices, Problem, Setup, UnknownProblem};
pub use solver::{
    agent_sqp_settings, whole_plant_sqp_settings, SLACK_WEIGHT, WHOLE_PLANT_SQP_ITERATIONS,
};
pub use state_bounds::{bounded_states, own_state_bounds};
