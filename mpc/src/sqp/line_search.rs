//! The backtracking line search on the exact L1 merit (see the module documentation of
//! [`super`]): a step is accepted only when the merit decreases (Armijo).

use super::Sqp;
use crate::problem::{DiscreteDynamics, Objective, StageInput};
use crate::qp::QpSolver;

/// An accepted step.
pub(super) struct Accepted {
    /// The new iterate `w + alpha d`.
    pub w: Vec<f64>,
    /// Its merit.
    pub merit: f64,
    /// The step length.
    pub alpha: f64,
}

impl<D: DiscreteDynamics, O: Objective, S: QpSolver> Sqp<D, O, S> {
    /// Backtracks from the full step `d` at `w` (merit `merit` at penalty `mu`, directional
    /// derivative `slope`) until the Armijo condition holds; `None` below the smallest step
    /// length.
    pub(super) fn line_search(
        &self,
        w: &[f64],
        d: &[f64],
        input: &StageInput,
        mu: f64,
        merit: f64,
        slope: f64,
    ) -> Option<Accepted> {
        let s = &self.settings;
        let mut alpha = 1.0;
        while alpha >= s.min_alpha {
            let mut trial: Vec<f64> = w.iter().zip(d).map(|(a, b)| a + alpha * b).collect();
            // A step onto an input bound lands on it up to rounding: kept inside.
            self.clamp_inputs(&mut trial, input);
            let m = self.merit(&trial, input, mu);
            if m <= merit + s.armijo * alpha * slope.min(0.0) {
                return Some(Accepted {
                    w: trial,
                    merit: m,
                    alpha,
                });
            }
            alpha *= s.backtrack;
        }
        None
    }
}
