//! What a solve returns: status, primal point, multipliers and the final working set.

/// A constraint of the problem.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Constraint {
    /// The simple bound of variable `j`.
    Bound(usize),
    /// Row `r` of `A`.
    Row(usize),
}

/// Which side of a two-sided constraint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Side {
    /// `a^T x >= lower`.
    Lower,
    /// `a^T x <= upper` (also the side recorded for an equality).
    Upper,
}

impl Side {
    /// `+1` for the upper side, `-1` for the lower: the sign that turns the side into a `<=`
    /// constraint.
    pub fn sign(self) -> f64 {
        match self {
            Side::Lower => -1.0,
            Side::Upper => 1.0,
        }
    }
}

/// A constraint held at one of its bounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ActiveConstraint {
    /// The constraint.
    pub constraint: Constraint,
    /// The bound it is held at.
    pub side: Side,
}

/// How a solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Optimal: primal feasible to `primal_tol`, multipliers of the right sign.
    Optimal,
    /// No point satisfies the constraints (crossed bounds, or the dual is unbounded).
    PrimalInfeasible,
    /// The iteration limit was reached; the point is the last dual iterate's.
    IterationLimit,
}

/// The result of a solve.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// How the solve ended.
    pub status: Status,
    /// The primal point (meaningful when [`Status::Optimal`]).
    pub x: Vec<f64>,
    /// Multipliers of the rows: `H x + f + A^T y + z = 0`, with `y_r > 0` when row `r` is at its
    /// upper bound and `y_r < 0` at its lower one.
    pub row_multipliers: Vec<f64>,
    /// Multipliers `z` of the simple bounds, signed in the same way.
    pub bound_multipliers: Vec<f64>,
    /// The final working set (equalities included), ready to warm start a related problem.
    pub active_set: Vec<ActiveConstraint>,
    /// `1/2 x^T H x + f^T x`.
    pub objective: f64,
    /// Iterations (constraints added or removed).
    pub iterations: usize,
}

impl Solution {
    /// An optimal solution on the working set `active_set`.
    pub(crate) fn optimal(
        x: Vec<f64>,
        row_multipliers: Vec<f64>,
        bound_multipliers: Vec<f64>,
        active_set: &[ActiveConstraint],
        objective: f64,
        iterations: usize,
    ) -> Self {
        Self {
            status: Status::Optimal,
            x,
            row_multipliers,
            bound_multipliers,
            active_set: active_set.to_vec(),
            objective,
            iterations,
        }
    }
}
