//! The backtracking line search on the exact L1 merit (see the module documentation of
//! [`super`]): a step is accepted only when the merit decreases (Armijo). A full step that fails
//! the test may first be corrected ([`StepCorrection`]) before the search backtracks.

use super::linearize::Linearization;
use super::merit::MeritParts;
use super::settings::StepCorrection;
use super::{SolveStats, Sqp};
use crate::problem::{DiscreteDynamics, Objective, StageInput};
use crate::qp::QpSolver;

/// An accepted step.
pub(super) struct Accepted {
    /// The new iterate `w + alpha d` (or the corrected full step).
    pub w: Vec<f64>,
    /// Its merit.
    pub merit: f64,
    /// The merit's parts there.
    pub parts: MeritParts,
    /// The step length.
    pub alpha: f64,
}

/// What the line search needs of the iteration: its point, step, merit and linearization.
pub(super) struct Search<'a> {
    /// The iterate.
    pub w: &'a [f64],
    /// The QP step.
    pub d: &'a [f64],
    /// The linearization at `w` (for the second-order correction's QP).
    pub lin: &'a Linearization,
    /// The penalty parameter.
    pub mu: f64,
    /// The merit at `w` at penalty `mu`.
    pub merit: f64,
    /// The merit's directional derivative along `d`.
    pub slope: f64,
}

impl<D: DiscreteDynamics, O: Objective, S: QpSolver> Sqp<D, O, S> {
    /// The point `w + alpha d` with its inputs kept inside their bounds (a step onto an input
    /// bound lands on it up to rounding), its merit's parts and its merit at `mu`.
    fn trial(&self, s: &Search<'_>, input: &StageInput, alpha: f64) -> (Vec<f64>, MeritParts, f64) {
        let mut trial: Vec<f64> = s.w.iter().zip(s.d).map(|(a, b)| a + alpha * b).collect();
        self.clamp_inputs(&mut trial, input);
        let parts = self.merit_parts(&trial, input);
        (trial, parts, parts.merit(s.mu))
    }

    /// Whether merit `m` after a step of length `alpha` passes the Armijo test.
    fn sufficient(&self, s: &Search<'_>, alpha: f64, m: f64) -> bool {
        m <= s.merit + self.settings.armijo * alpha * s.slope.min(0.0)
    }

    /// Tries the full step `d` at `w`, then (if it fails the Armijo test) its correction
    /// ([`SqpSettings::correction`](super::SqpSettings::correction)), then backtracks along
    /// `d` until the Armijo test holds; `None` below the smallest step length. A correction's
    /// QP is counted in `stats`.
    pub(super) fn line_search(
        &mut self,
        s: &Search<'_>,
        input: &StageInput,
        stats: &mut SolveStats,
    ) -> Option<Accepted> {
        let (full, parts, m) = self.trial(s, input, 1.0);
        if self.sufficient(s, 1.0, m) {
            return Some(Accepted {
                w: full,
                merit: m,
                parts,
                alpha: 1.0,
            });
        }
        if let Some(corrected) = self.corrected(s, &full, input, stats) {
            let parts = self.merit_parts(&corrected, input);
            let m = parts.merit(s.mu);
            if self.sufficient(s, 1.0, m) {
                stats.corrections += 1;
                return Some(Accepted {
                    w: corrected,
                    merit: m,
                    parts,
                    alpha: 1.0,
                });
            }
        }
        let mut alpha = self.settings.backtrack;
        while alpha >= self.settings.min_alpha {
            let (trial, parts, m) = self.trial(s, input, alpha);
            if self.sufficient(s, alpha, m) {
                return Some(Accepted {
                    w: trial,
                    merit: m,
                    parts,
                    alpha,
                });
            }
            alpha *= self.settings.backtrack;
        }
        None
    }

    /// The correction of the full step's point `full` (`None` without one, or when its QP
    /// fails). The second-order correction solves the QP of `w` again with its dynamics rows
    /// moved by the defects at `full` ([`Self::moved_dynamics`]) and returns `w + d_c` with its
    /// inputs kept inside their bounds; the QP at `w` is assembled again afterwards, so that
    /// what follows (the KKT test of a rejected step) sees it.
    fn corrected(
        &mut self,
        s: &Search<'_>,
        full: &[f64],
        input: &StageInput,
        stats: &mut SolveStats,
    ) -> Option<Vec<f64>> {
        match self.settings.correction {
            StepCorrection::None => None,
            StepCorrection::SimulatedStates => Some(self.simulate_from(full, input)),
            StepCorrection::SecondOrder => {
                let mut moved = self.moved_dynamics(s.lin, full, input);
                self.assemble(s.w, input, &moved);
                let sol = self.solve_step_qp(s.w, input, &mut moved, false, stats, None);
                self.assemble(s.w, input, s.lin);
                stats.correction_qps += 1;
                let sol = sol.ok().filter(|q| q.status.is_usable())?;
                let mut w: Vec<f64> = s.w.iter().zip(&sol.x).map(|(a, b)| a + b).collect();
                self.clamp_inputs(&mut w, input);
                w.iter().all(|v| v.is_finite()).then_some(w)
            }
        }
    }

    /// The linearization `lin` with its `F` moved by the defects `c(w + d)` at the full step's
    /// point `full`: its QP's dynamics rows then ask the step to meet the constraints to second
    /// order at `w + d` (the second-order correction).
    fn moved_dynamics(
        &self,
        lin: &Linearization,
        full: &[f64],
        input: &StageInput,
    ) -> Linearization {
        let l = self.layout;
        let mut moved = lin.clone();
        for (k, fk) in moved.f.iter_mut().enumerate() {
            let mut xn = vec![0.0; l.nx];
            self.ocp.dynamics.step(
                &full[l.ix(k)..l.ix(k) + l.nx],
                &full[l.iu(k)..l.iu(k) + l.nu],
                &input.params[k],
                &mut xn,
            );
            for ((v, a), b) in fk.iter_mut().zip(&xn).zip(&full[l.ix(k + 1)..]) {
                *v += a - b;
            }
        }
        moved
    }
}
