//! The vector data of one solve: linear cost and bounds.

use crate::error::QpError;
use crate::solution::{ActiveConstraint, Constraint, Side};

/// Linear cost and bounds of one QP (the matrices are given to [`crate::Solver::set_matrices`]).
/// Bounds may be infinite; lower bound equal to upper bound makes an equality.
#[derive(Debug, Clone, Copy)]
pub struct Vectors<'a> {
    /// Linear cost `f`, length `n`.
    pub f: &'a [f64],
    /// Lower bounds of the rows `A x`, length `m`.
    pub row_lower: &'a [f64],
    /// Upper bounds of the rows `A x`, length `m`.
    pub row_upper: &'a [f64],
    /// Lower bounds of `x`, length `n`.
    pub lower: &'a [f64],
    /// Upper bounds of `x`, length `n`.
    pub upper: &'a [f64],
}

impl Vectors<'_> {
    /// Checks lengths against `n` variables and `m` rows, and that `f` is finite and no bound
    /// is NaN.
    pub(crate) fn check(&self, n: usize, m: usize) -> Result<(), QpError> {
        for (what, v, expected) in [
            ("f", self.f, n),
            ("row_lower", self.row_lower, m),
            ("row_upper", self.row_upper, m),
            ("lower", self.lower, n),
            ("upper", self.upper, n),
        ] {
            if v.len() != expected {
                return Err(QpError::Length {
                    what,
                    got: v.len(),
                    expected,
                });
            }
            let bad = |x: f64| {
                if what == "f" {
                    !x.is_finite()
                } else {
                    x.is_nan()
                }
            };
            if let Some((index, &value)) = v.iter().enumerate().find(|(_, &x)| bad(x)) {
                return Err(QpError::NotFinite { what, index, value });
            }
        }
        Ok(())
    }

    /// Lower and upper bound of constraint `c` in the solver's numbering (bounds first, then
    /// rows).
    pub(crate) fn bounds_of(&self, c: usize) -> (f64, f64) {
        let n = self.f.len();
        if c < n {
            (self.lower[c], self.upper[c])
        } else {
            (self.row_lower[c - n], self.row_upper[c - n])
        }
    }

    /// Constraint `act` held at its side: its index in the solver's numbering, the finite bound
    /// it is held at and whether it is an equality; `None` when it is outside a problem of `n`
    /// variables and `m` rows or that bound is infinite.
    pub(crate) fn held(
        &self,
        act: &ActiveConstraint,
        n: usize,
        m: usize,
    ) -> Option<(usize, f64, bool)> {
        let c = match act.constraint {
            Constraint::Bound(j) if j < n => j,
            Constraint::Row(r) if r < m => n + r,
            _ => return None,
        };
        let (lo, up) = self.bounds_of(c);
        let b = match act.side {
            Side::Upper => up,
            Side::Lower => lo,
        };
        b.is_finite().then_some((c, b, lo == up))
    }
}
