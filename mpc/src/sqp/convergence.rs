//! The convergence test of [`super::Mode::Converged`]: a step that is small in the problem's
//! typical magnitudes at a point that satisfies the constraints.

use super::report::SolveStatus;
use super::Sqp;
use crate::problem::{DiscreteDynamics, Objective, StageInput};
use crate::qp::QpSolver;

impl<D: DiscreteDynamics, O: Objective, S: QpSolver> Sqp<D, O, S> {
    /// `||v||_inf` in typical magnitudes (each entry over its variable's scale).
    pub(super) fn scaled_norm(&self, v: &[f64]) -> f64 {
        v.iter()
            .zip(&self.w_scale)
            .fold(0.0f64, |m, (v, s)| m.max(v.abs() / s))
    }

    /// Whether the step of scaled norm `step` at `w` is below the step tolerance:
    /// `step <= tol_step (1 + ||w||)`.
    pub(super) fn step_is_small(&self, step: f64, w: &[f64]) -> bool {
        step <= self.settings.tol_step * (1.0 + self.scaled_norm(w))
    }

    /// Converged: a small step and constraints met to `tol_feas` at `w`.
    pub(super) fn converged(&self, small: bool, w: &[f64], input: &StageInput) -> bool {
        small && self.infeasibility(w, input) <= self.settings.tol_feas
    }

    /// The status of a call whose step the line search rejected: converged when the step was
    /// small, or when the QP predicts no decrease beyond rounding at a feasible point (a
    /// directional derivative of the merit above `-1e3 eps (1 + |merit|)`: the point is
    /// stationary to the QP's accuracy, e.g. along a direction in which the QP is flat);
    /// otherwise stalled.
    pub(super) fn rejected_step_status(
        &self,
        small: bool,
        slope: f64,
        merit: f64,
        infeas: f64,
    ) -> SolveStatus {
        let at_roundoff = slope >= -1e3 * f64::EPSILON * (1.0 + merit.abs());
        let feasible = infeas <= self.settings.tol_feas;
        if small || (at_roundoff && feasible) {
            SolveStatus::Converged
        } else {
            SolveStatus::Stalled
        }
    }
}
