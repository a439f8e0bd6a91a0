//! The convergence tests of [`super::Mode::Converged`], both at a point that satisfies the
//! constraints to `tol_feas`:
//!
//! - the KKT test: the first-order optimality conditions of the NLP at the iterate, with the
//!   last QP's multipliers (stationarity of the Lagrangian and complementarity, in the
//!   problem's typical magnitudes);
//! - the step test: a QP step that is small in the problem's typical magnitudes.
//!
//! The KKT test ends a solve whose step stays large along directions in which the objective
//! is flat (inputs the economic terms do not price, a QP without curvature there), where the
//! step test would iterate on.

use super::report::{ConvergenceTest, KktResidual, SolveStatus};
use super::Sqp;
use crate::problem::{DiscreteDynamics, Objective};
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

    /// The KKT residual at the point the QP was last assembled at ([`Self::assemble`]: its
    /// `q` is the objective's gradient there, its `A` the constraints' Jacobian and its `b`
    /// the inequalities' slacks), with the multipliers `y` of the QP's rows (the QP's sign
    /// convention, `P d + q + A^T y = 0`, inequality multipliers `>= 0`).
    ///
    /// Stationarity is `max_j s_j |(q + A^T y)_j|` over the variables (`s_j` the variable's
    /// typical magnitude: the gradient in the variables the QP is scaled to), complementarity
    /// `max_i |y_i b_i|` over the inequality rows (an objective quantity whatever the row's
    /// scale); both over `1 + max_j s_j |q_j|`, the objective's gradient in the same
    /// magnitudes, states and inputs only (a slack's gradient is the penalty weight, which
    /// says nothing of the objective's size). The infeasibility is the merit's
    /// ([`MeritParts::infeasibility`](super::merit::MeritParts::infeasibility)), read from the QP's right-hand side (the defects and the
    /// inequalities' slacks over their rows' scales) rather than simulated again. `None` before
    /// the first assembly.
    pub(super) fn kkt_residual(&self, y: &[f64]) -> Option<KktResidual> {
        let qp = self.qp.as_ref()?;
        let mut gradient = qp.q.clone();
        qp.a.mul_add(y, &mut gradient, true);
        let scaled_max = |v: &[f64]| {
            v.iter()
                .zip(&self.w_scale)
                .fold(0.0f64, |m, (g, s)| m.max((g * s).abs()))
        };
        let reference = 1.0 + scaled_max(&qp.q[..self.layout.n_states_inputs()]);
        let stationarity = scaled_max(&gradient);
        let complementarity = y[qp.n_eq..]
            .iter()
            .zip(&qp.b[qp.n_eq..])
            .fold(0.0f64, |m, (y, b)| m.max((y * b).abs()));
        let (defects, slacks) = qp.b.split_at(qp.n_eq);
        let (eq_scale, in_scale) = self.row_scale.split_at(qp.n_eq);
        let infeasibility = defects
            .iter()
            .zip(eq_scale)
            .map(|(b, s)| b.abs() / s)
            .chain(slacks.iter().zip(in_scale).map(|(b, s)| (-b).max(0.0) / s))
            .sum();
        Some(KktResidual {
            stationarity: stationarity / reference,
            complementarity: complementarity / reference,
            infeasibility,
        })
    }

    /// Whether `kkt` meets the KKT test's tolerances.
    pub(super) fn kkt_holds(&self, kkt: &KktResidual) -> bool {
        let s = &self.settings;
        kkt.stationarity <= s.tol_stationarity
            && kkt.complementarity <= s.tol_complementarity
            && kkt.infeasibility <= s.tol_feas
    }

    /// Converged by the step test: a small step and constraints met to `tol_feas` at the
    /// point (whose infeasibility is `infeas`).
    pub(super) fn converged(&self, small: bool, infeas: f64) -> bool {
        small && infeas <= self.settings.tol_feas
    }

    /// The status of a call whose step the line search rejected, and the test that ended it
    /// if it converged: the KKT test at the point with this QP's multipliers (`kkt`), a small
    /// step, or a QP that predicts no decrease beyond rounding at a feasible point (a
    /// directional derivative of the merit above `-1e3 eps (1 + |merit|)`: the point is
    /// stationary to the QP's accuracy, e.g. along a direction in which the QP is flat);
    /// otherwise stalled.
    pub(super) fn rejected_step_status(
        &self,
        kkt: Option<&KktResidual>,
        small: bool,
        slope: f64,
        merit: f64,
        infeas: f64,
    ) -> (SolveStatus, Option<ConvergenceTest>) {
        let at_roundoff = slope >= -1e3 * f64::EPSILON * (1.0 + merit.abs());
        let feasible = infeas <= self.settings.tol_feas;
        let test = if kkt.is_some_and(|k| self.kkt_holds(k)) {
            Some(ConvergenceTest::Kkt)
        } else if small {
            Some(ConvergenceTest::Step)
        } else if at_roundoff && feasible {
            Some(ConvergenceTest::RoundOff)
        } else {
            None
        };
        match test {
            Some(t) => (SolveStatus::Converged, Some(t)),
            None => (SolveStatus::Stalled, None),
        }
    }
}
