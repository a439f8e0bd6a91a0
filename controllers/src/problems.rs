//! The paper's four control problems (section 5.1) behind one constructor, so that the harness
//! runs them alike: [`build`] makes P1 or P1-paper ([`crate::dempc`]) or one of P2 to P4
//! ([`crate::supervisory`]) from a [`Setup`]. It sits above both controllers; what they share
//! ([`Problem`], [`Setup`], the paper's decomposition) is one level below them, in
//! [`crate::shared`], and re-exported here.

pub use crate::shared::setup::{paper_decomposition, Problem, Setup, UnknownProblem};

pub use mpc::QpPath;

use crate::closed_loop::{ControlError, Controller};

/// Builds the controller of `problem` with its default settings, the QP path included (every
/// controller's MPCs on the condensed path).
pub fn build(problem: Problem, setup: &Setup) -> Result<Box<dyn Controller>, ControlError> {
    build_on(problem, setup, None)
}

/// Builds the controller of `problem` with every one of its MPCs on the QP path `qp_path` (P1:
/// the slow EMPC and the fast agents; P2 to P4: the upper layer and the lower trackers), or on
/// the controller's default path when `None`.
pub fn build_on(
    problem: Problem,
    setup: &Setup,
    qp_path: Option<QpPath>,
) -> Result<Box<dyn Controller>, ControlError> {
    use crate::dempc::{Dempc, DempcSettings};
    let dempc = |settings: DempcSettings| -> Result<Box<dyn Controller>, ControlError> {
        Ok(Box::new(Dempc::with_settings(
            setup,
            DempcSettings {
                qp_path: qp_path.unwrap_or(settings.qp_path),
                ..settings
            },
        )?))
    };
    match problem {
        Problem::P2 | Problem::P3 | Problem::P4 => {
            crate::supervisory::build(problem, setup, qp_path)
        }
        Problem::P1 => dempc(DempcSettings::default()),
        Problem::P1Paper => dempc(DempcSettings::paper()),
    }
}
