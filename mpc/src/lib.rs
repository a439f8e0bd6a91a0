//! The economic MPC engine shared by every MPC of the project (paper section 4, eqs. 10 to 13).
//!
//! Layers, each in its own file, from the description of a problem to its solution:
//!
//! - [`problem`]: what an optimal control problem *is*, independent of any solver: a prediction
//!   model (a discrete-time map `x_{k+1} = F(x_k, u_k, p_k)` written once, generic over the
//!   [`Scalar`] type, e.g. [`Rk4`] discretizing a continuous right-hand side), stage and terminal
//!   costs ([`Objective`]: least-squares residuals for Gauss-Newton plus general smooth terms),
//!   input bounds, rate limits with the paper's `V_r` bypass, soft state bounds with an exact L1
//!   penalty, and per-stage parameters (forecasts, references, other agents' trajectories).
//! - [`qp`]: the quadratic programs in a backend-neutral sparse form and the [`QpSolver`] trait;
//!   [`ClarabelQp`] is the interior-point backend (structure once, data updated in place).
//! - [`derivatives`]: exact first derivatives by forward-mode automatic differentiation through the
//!   integrator (`num-dual` vector duals, in chunks) and exact second derivatives by hyper-duals.
//! - [`sqp`]: sequential quadratic programming with multiple shooting, an exact-penalty merit line
//!   search, shifted warm starts, converged and real-time-iteration modes, and a typed outcome that
//!   always carries a plan to apply (the shifted previous one when a solve fails).

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod derivatives;
pub mod problem;
pub mod qp;
mod rk4;
mod sensitivity;
pub mod sqp;

pub use problem::{
    Constraints, ContinuousDynamics, DiscreteDynamics, Objective, Ocp, ProblemError, RateLimit,
    StageInput, StateBound,
};
pub use qp::{ClarabelQp, CscMatrix, QpData, QpError, QpSolution, QpSolver, QpStatus};
pub use rk4::Rk4;
pub use sqp::{
    compare_qp_paths, ConvergenceTest, Convexity, FailureKind, HessianOptions, KktResidual, Mode,
    NextCall, Plan, QpComparison, QpPath, SolveReport, SolveStats, SolveStatus, Sqp, SqpSettings,
    SqpSettingsError, StepCorrection, UnknownQpPath, BOUND_CURVATURE_ESCALATIONS,
    CONTROLLER_QP_TOL, PROXIMAL_ESCALATIONS,
};

/// A real scalar or a (hyper-)dual number over `f64`: every model and cost of the engine is
/// written once for any `T: Scalar` (the plant's own scalar contract, so prediction models can
/// call `plant_model::Plant::evaluate` directly).
pub use plant_model::Scalar;
