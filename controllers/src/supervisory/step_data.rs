//! The data of the supervisory controller's public steps (`Supervisory::upper_sample`,
//! `Supervisory::lower_sample`, `Supervisory::finish_sample`): what an upper-layer solve reports
//! and what one lower tracker hands on, so that the steps can run in one process or in many.

/// The figures of an upper-layer solve that the sample's [`crate::closed_loop::Decision`] reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UpperSolve {
    /// Solve time, s.
    pub solve_time: f64,
    /// The solve fell back to the shifted previous plan.
    pub fallback: bool,
    /// SQP iterations.
    pub iterations: u32,
    /// The solve converged to its tolerance.
    pub converged: bool,
    /// The plan was refined at the lower instants (else it is read linearly between its
    /// points).
    pub refined: bool,
    /// QPs of the solve that the condensed path sent to clarabel
    /// ([`mpc::SolveStats::qp_fallbacks`]).
    pub qp_fallbacks: u32,
}

/// One lower tracker's outcome at a sample.
#[derive(Debug, Clone, PartialEq)]
pub struct LowerStep {
    /// The tracker's first inputs, in its subsystem's input order, within the bounds of the
    /// current modes.
    pub inputs: Vec<f64>,
    /// Solve time, s.
    pub solve_time: f64,
    /// The solve fell back to the shifted previous plan.
    pub fallback: bool,
    /// QPs of the solve that the condensed path sent to clarabel
    /// ([`mpc::SolveStats::qp_fallbacks`]).
    pub qp_fallbacks: u32,
}
