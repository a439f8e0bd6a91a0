//! The paper's four control problems (section 5.1) behind one constructor, so that the harness
//! runs them alike: [`build`] makes P1 or P1-paper ([`crate::dempc`]) or one of P2 to P4
//! ([`crate::supervisory`]) from a [`Setup`]. It sits above both controllers; what they share
//! ([`Problem`], [`Setup`], the paper's decomposition) is one level below them, in
//! [`crate::shared`], and re-exported here.

pub use crate::shared::setup::{paper_decomposition, Problem, Setup, UnknownProblem};

use crate::closed_loop::{ControlError, Controller};

/// Builds the controller of `problem`.
pub fn build(problem: Problem, setup: &Setup) -> Result<Box<dyn Controller>, ControlError> {
    match problem {
        Problem::P2 | Problem::P3 | Problem::P4 => crate::supervisory::build(problem, setup),
        Problem::P1 => Ok(Box::new(crate::dempc::Dempc::new(setup)?)),
        Problem::P1Paper => Ok(Box::new(crate::dempc::Dempc::with_settings(
            setup,
            crate::dempc::DempcSettings::paper(),
        )?)),
    }
}
