//! A dense dual active-set solver for strictly convex quadratic programs, with warm start.
//!
//! # The problem
//!
//! ```text
//! minimize    1/2 x^T H x + f^T x
//! subject to  row_lower <= A x <= row_upper       (m rows)
//!             lower     <=   x <= upper           (n simple bounds)
//! ```
//!
//! with `H` symmetric positive definite. Infinite bounds are allowed (that side is absent); a row
//! or a variable whose lower and upper bounds are equal is an equality. This is the form of a
//! condensed model predictive control QP: the inputs (and slacks) are the variables, the
//! predicted states are rows.
//!
//! # The method
//!
//! The dual active-set method of Goldfarb and Idnani, in the formulation of Arnström, Bemporad
//! and Axehill (DAQP):
//!
//! 1. `H = L L^T` (Cholesky, once per `H`: [`Solver::set_matrices`]). With `u = L^T x + L^{-1} f`
//!    the problem becomes the least-distance problem `min 1/2 |u|^2` subject to
//!    `lower_c <= n_c^T u - (L^{-1} f)^T n_c <= upper_c`, where `n_c = L^{-1} a_c` is the normal
//!    of constraint `c` in `u`-space (for a simple bound on `x_j`, `a_c = e_j` and `n_c` is the
//!    `j`-th column of `L^{-1}`, zero above entry `j`), found when `c` first enters a working
//!    set and kept while the matrices stay.
//! 2. Its dual is a bound-constrained QP in the multipliers `lambda >= 0` with Gram matrix
//!    `N_W N_W^T`. The solver keeps a working set `W` of linearly independent constraints, a
//!    dual-feasible `lambda_W` and the factorization `N_W N_W^T = L_W D_W L_W^T`. Each iteration
//!    solves the equality-constrained subproblem on `W` for `lambda*`; if some inequality
//!    multiplier of `lambda*` is negative it steps from `lambda` towards `lambda*` until the first
//!    one reaches zero and removes that constraint; otherwise it moves to `lambda*`, computes the
//!    primal point `u = -N_W^T lambda` and adds the most violated constraint, or stops: optimal.
//! 3. Adding a constraint appends one row to `L_W` (two triangular solves); removing one is a
//!    rank-one update of the trailing block (Gill, Golub, Murray and Saunders). A constraint whose
//!    normal depends linearly on the working set (degenerate vertex) is brought in along the null
//!    direction of the Gram matrix, which pushes the blocking multiplier to zero; when no
//!    multiplier blocks, the dual is unbounded along that direction and the QP is primal
//!    infeasible (Goldfarb and Idnani's infeasibility test).
//!
//! The test for a violated constraint allows, on top of [`Settings::primal_tol`], the rounding
//! of the constraint's value, which the transformation makes a difference of two large numbers
//! when `H` is nearly flat along a direction with a linear cost: without it, two constraints of a
//! degenerate vertex that are consistent to rounding only can trade places in the working set
//! without end.
//!
//! Variables without curvature (exact-penalty slacks) take proximal-point iterations on
//! `H + diag(prox)` ([`Solver::set_matrices_proximal`]). Weights far below such a variable's
//! linear cost put the unconstrained minimizer, and with it every constraint's shift in the
//! transformed variables, that many times beyond the solution's scale; at a degenerate vertex
//! the working-set tests then resolve rounding only and can cycle. A solve that ends at its
//! iteration limit is therefore started again with the weights escalated
//! ([`Settings::prox_escalations`]).
//!
//! A solve may start from any working set ([`WarmStart`]): the constraints of the set are
//! brought in (dependent ones skipped) with zero multipliers, and the iteration continues from
//! there; a set close to the optimal one (the previous solve's, or a controller's previous plan
//! shifted by one stage) typically needs one or two iterations.
//!
//! # References
//!
//! - D. Goldfarb and A. Idnani, "A numerically stable dual method for solving strictly convex
//!   quadratic programs", Mathematical Programming 27 (1983) 1-33.
//! - D. Arnström, A. Bemporad and D. Axehill, "A dual active-set solver for embedded quadratic
//!   programming using recursive LDL^T updates", IEEE Transactions on Automatic Control 67 (2022)
//!   4362-4369.
//! - P. E. Gill, G. H. Golub, W. Murray and M. A. Saunders, "Methods for modifying matrix
//!   factorizations", Mathematics of Computation 28 (1974) 505-535.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod error;
mod factor;
mod finish;
mod guess;
mod ldl;
mod normals;
mod settings;
mod solution;
mod solver;
mod vectors;

pub use error::QpError;
pub use settings::{Settings, SettingsError};
pub use solution::{ActiveConstraint, Constraint, Side, Solution, Status};
pub use solver::{Solver, WarmStart};
pub use vectors::Vectors;
