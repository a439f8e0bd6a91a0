//! Errors of the solver: data it cannot work with (an unsuccessful solve is a
//! [`crate::Status`], not an error).

use thiserror::Error;

use crate::settings::SettingsError;
use crate::solution::Constraint;

/// Why a problem could not be set up or solved.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum QpError {
    /// The settings are out of range.
    #[error("invalid settings")]
    Settings(#[source] SettingsError),
    /// `H` is not square, or `A` has a different number of columns.
    #[error("{what} is {rows}x{cols}, expected {expected_rows}x{expected_cols}")]
    Shape {
        /// Which matrix.
        what: &'static str,
        /// Its rows.
        rows: usize,
        /// Its columns.
        cols: usize,
        /// Rows expected.
        expected_rows: usize,
        /// Columns expected.
        expected_cols: usize,
    },
    /// A vector of the wrong length.
    #[error("{what} has {got} entries, expected {expected}")]
    Length {
        /// Which vector.
        what: &'static str,
        /// Its length.
        got: usize,
        /// The length expected.
        expected: usize,
    },
    /// A NaN anywhere, or an infinite entry where only finite ones are allowed (`H`, `A`, `f`).
    #[error("{what}[{index}] is {value}, expected a finite number")]
    NotFinite {
        /// Which data.
        what: &'static str,
        /// Index of the entry (column-major for matrices).
        index: usize,
        /// The value.
        value: f64,
    },
    /// The Cholesky factorization of `H` failed.
    #[error("the Hessian is not positive definite (its Cholesky factorization failed)")]
    NotPositiveDefinite,
    /// [`crate::Solver::solve`] before [`crate::Solver::set_matrices`].
    #[error("solve called before set_matrices")]
    NotSetUp,
    /// A warm-start constraint outside the problem.
    #[error(
        "warm-start constraint {constraint:?} is not in a problem with {n} variables and {m} rows"
    )]
    UnknownConstraint {
        /// The constraint.
        constraint: Constraint,
        /// Variables of the problem.
        n: usize,
        /// Rows of the problem.
        m: usize,
    },
}
