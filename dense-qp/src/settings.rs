//! Settings of the solver, validated when a [`crate::Solver`] is made.

use thiserror::Error;

/// Tolerances and limits of a solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// A constraint counts as violated when it exceeds its bound by more than this (absolute, in
    /// the units of the constraint) plus the rounding level of the test itself,
    /// `eps |a_c|_1 max(|x_t|_inf, |x_w|_inf)` in the solver's transformed variables (see the
    /// crate documentation).
    pub primal_tol: f64,
    /// A working-set multiplier of the equality-constrained subproblem counts as negative below
    /// `-dual_tol`.
    pub dual_tol: f64,
    /// A constraint whose new pivot in the working set's factorization is below `pivot_tol`
    /// times its squared normal is linearly dependent on the working set.
    pub pivot_tol: f64,
    /// Iteration limit (one iteration adds or removes one constraint), over all proximal
    /// iterations of a solve.
    pub max_iter: usize,
    /// With proximal weights ([`crate::Solver::set_matrices_proximal`]): the proximal iterations
    /// stop when `max_j prox_j |x_j - c_j|` (the stationarity error the proximal term leaves,
    /// `c` the previous iterate) is at most `proximal_tol (1 + |f|_inf)`.
    pub proximal_tol: f64,
    /// Limit of proximal iterations per solve.
    pub max_proximal: usize,
    /// With proximal weights: once the working set of two proximal iterations in a row is the
    /// same (once per solve), and again when a limit is reached, the QP itself is solved on that
    /// working set (its KKT system); the point is accepted as the optimum when every constraint
    /// holds to `finish_tol (1 + |a^T x|)` and every inequality multiplier has its side's sign to
    /// `finish_tol (1 + max |y|)`.
    pub finish_tol: f64,
    /// With proximal weights: how many times a solve that ends at an iteration limit is
    /// started again, each time with the weights [`Settings::prox_escalation_factor`] times
    /// stronger (a new factorization of the same `H` and `A`; the limits apply to each attempt).
    /// Weights far below a variable's linear cost leave the transformed problem's shifts that
    /// many times the solution's scale, and the working-set tests of a degenerate vertex then
    /// cycle on rounding. The stronger weights stay with the factorization: later solves on the
    /// same matrices (until the next [`crate::Solver::set_matrices_proximal`]) start with them.
    /// The weights change the path of the proximal iterations, not the optimum they reach.
    pub prox_escalations: usize,
    /// The factor of each escalation of the proximal weights.
    pub prox_escalation_factor: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            primal_tol: 1e-9,
            dual_tol: 1e-12,
            pivot_tol: 1e-11,
            max_iter: 2000,
            proximal_tol: 1e-11,
            max_proximal: 200,
            finish_tol: 1e-9,
            prox_escalations: 2,
            prox_escalation_factor: 100.0,
        }
    }
}

/// A setting out of its range.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SettingsError {
    /// A tolerance that is not finite and positive.
    #[error("setting {name} must be finite and positive, got {value}")]
    NotPositive {
        /// Which setting.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// `pivot_tol` must be below one (a pivot is at most the squared normal).
    #[error("setting pivot_tol must be below 1, got {0}")]
    PivotTolTooLarge(f64),
    /// `prox_escalation_factor` must exceed one (and be finite).
    #[error("setting prox_escalation_factor must be finite and above 1, got {0}")]
    EscalationFactor(f64),
    /// `max_iter` or `max_proximal` of zero.
    #[error("settings max_iter and max_proximal must be at least 1")]
    NoIterations,
}

impl Settings {
    /// Checks every setting's range.
    pub fn validate(&self) -> Result<(), SettingsError> {
        for (name, value) in [
            ("primal_tol", self.primal_tol),
            ("dual_tol", self.dual_tol),
            ("pivot_tol", self.pivot_tol),
            ("proximal_tol", self.proximal_tol),
            ("finish_tol", self.finish_tol),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(SettingsError::NotPositive { name, value });
            }
        }
        if self.pivot_tol >= 1.0 {
            return Err(SettingsError::PivotTolTooLarge(self.pivot_tol));
        }
        if !(self.prox_escalation_factor.is_finite() && self.prox_escalation_factor > 1.0) {
            return Err(SettingsError::EscalationFactor(self.prox_escalation_factor));
        }
        if self.max_iter == 0 || self.max_proximal == 0 {
            return Err(SettingsError::NoIterations);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_bad_values_are_named() {
        assert_eq!(Settings::default().validate(), Ok(()));
        let bad = Settings {
            dual_tol: f64::NAN,
            ..Settings::default()
        };
        assert!(matches!(
            bad.validate(),
            Err(SettingsError::NotPositive {
                name: "dual_tol",
                ..
            })
        ));
        let bad = Settings {
            primal_tol: -1.0,
            ..Settings::default()
        };
        assert!(matches!(
            bad.validate(),
            Err(SettingsError::NotPositive {
                name: "primal_tol",
                ..
            })
        ));
        let bad = Settings {
            pivot_tol: 1.0,
            ..Settings::default()
        };
        assert_eq!(bad.validate(), Err(SettingsError::PivotTolTooLarge(1.0)));
        let bad = Settings {
            max_iter: 0,
            ..Settings::default()
        };
        assert_eq!(bad.validate(), Err(SettingsError::NoIterations));
        let bad = Settings {
            prox_escalation_factor: 1.0,
            ..Settings::default()
        };
        assert_eq!(bad.validate(), Err(SettingsError::EscalationFactor(1.0)));
    }
}
