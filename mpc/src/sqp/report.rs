//! What a solve call returns: its status, the plan to apply and the figures of the call.

use crate::problem::StageInput;
use crate::qp::QpStatus;

/// Why a solve fell back to the shifted previous plan.
#[derive(Debug, Clone, PartialEq)]
pub enum FailureKind {
    /// The QP backend returned an unusable status (infeasible, numerical trouble, limit).
    Qp(QpStatus),
    /// The QP backend reported an error.
    Backend(String),
    /// The model or the cost produced a non-finite value.
    NonFinite,
}

/// How a solve ended.
#[derive(Debug, Clone, PartialEq)]
pub enum SolveStatus {
    /// [`Mode::Converged`] reached the tolerances.
    Converged,
    /// [`Mode::Converged`] hit the iteration limit; the plan is the last accepted iterate.
    IterationLimit,
    /// [`Mode::RealTime`] took its step.
    RealTimeStep,
    /// No step decreased the merit any further; the plan is the last accepted iterate.
    Stalled,
    /// The solve failed; the plan is the shifted previous plan (or the initial guess).
    Fallback(FailureKind),
}

/// Which test ended a converged solve ([`SolveStatus::Converged`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConvergenceTest {
    /// The KKT test: stationarity of the Lagrangian with the last QP's multipliers,
    /// complementarity and feasibility within [`super::SqpSettings::tol_stationarity`],
    /// [`super::SqpSettings::tol_complementarity`] and [`super::SqpSettings::tol_feas`].
    Kkt,
    /// The step test: a QP step within [`super::SqpSettings::tol_step`] at a feasible point.
    Step,
    /// A rejected step along which the QP predicts no decrease beyond rounding, at a feasible
    /// point.
    RoundOff,
}

/// The KKT residual of an iterate, relative to the objective's gradient (see
/// [`super::SqpSettings::tol_stationarity`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KktResidual {
    /// Largest entry of the Lagrangian's gradient in typical magnitudes, relative.
    pub stationarity: f64,
    /// Largest multiplier times slack of an inequality, relative.
    pub complementarity: f64,
    /// L1 constraint violation in typical magnitudes (the merit's).
    pub infeasibility: f64,
}

/// A plan over the horizon.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// States `x_0..=x_N`.
    pub x: Vec<Vec<f64>>,
    /// Inputs `u_0..u_{N-1}`; `u[0]` is the input to apply.
    pub u: Vec<Vec<f64>>,
    /// Slacks of the soft state bounds at stages `1..=N`.
    pub slack: Vec<Vec<f64>>,
    /// Objective value including the slack penalty.
    pub cost: f64,
    /// L1 norm of the dynamics defects `F(x_k,u_k,p_k) - x_{k+1}` and of `x_0 - x_hat`, each
    /// over its state's typical magnitude ([`Ocp::with_scaling`]).
    pub defect: f64,
}

/// Figures of one call.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SolveStats {
    /// SQP iterations that solved a QP.
    pub sqp_iterations: usize,
    /// QP iterations summed over the QPs (interior-point iterations, or working-set changes on
    /// the condensed path).
    pub qp_iterations: u32,
    /// Wall time of the QPs, seconds (on the condensed path with the condensing and the
    /// expansion of the solution; a QP sent to the sparse backend after a failure counts both).
    pub qp_time: f64,
    /// QPs the condensed path did not solve, sent to the sparse backend instead.
    pub qp_fallbacks: usize,
    /// Wall time of linearization and assembly, seconds.
    pub linearize_time: f64,
    /// Wall time of the whole call, seconds.
    pub total_time: f64,
    /// Accepted step length of each iteration (0 for a rejected step).
    pub step_lengths: Vec<f64>,
    /// Merit at the start of the call (penalty parameter 1) and at its end (final penalty
    /// parameter; compare [`Self::merit_steps`] for pairs at one penalty).
    pub merit: (f64, f64),
    /// Merit before and after each iteration's step, at that iteration's penalty parameter.
    pub merit_steps: Vec<(f64, f64)>,
    /// `||d||_inf` of the last step.
    pub last_step: f64,
    /// Rejected full steps whose correction ([`super::StepCorrection`]) the line search
    /// accepted.
    pub corrections: usize,
    /// QPs solved for second-order corrections (in [`Self::qp_time`] and
    /// [`Self::qp_iterations`], not in [`Self::sqp_iterations`]).
    pub correction_qps: usize,
    /// Condensed QPs whose Hessian with the curvature as it is was not positive definite
    /// ([`super::Convexity::Condensed`]), each built again with more bound or proximal
    /// curvature, or without the curvature ([`super::HessianOptions::bound_curvature`]).
    pub indefinite_qps: usize,
    /// The test that ended a converged solve.
    pub converged_by: Option<ConvergenceTest>,
    /// The KKT residual last measured (at the final iterate when the KKT test ended the
    /// solve).
    pub kkt: Option<KktResidual>,
}

/// The result of one call: always a plan to apply, with how it was obtained.
#[derive(Debug, Clone, PartialEq)]
pub struct SolveReport {
    /// How the solve ended.
    pub status: SolveStatus,
    /// The plan (see [`SolveStatus`] for which one).
    pub plan: Plan,
    /// Iterations and times.
    pub stats: SolveStats,
}

impl SolveReport {
    /// The input to apply now.
    pub fn u0(&self) -> &[f64] {
        &self.plan.u[0]
    }
    /// Whether the plan is the fallback.
    pub fn is_fallback(&self) -> bool {
        matches!(self.status, SolveStatus::Fallback(_))
    }
}

/// One solve call of a closed loop's MPC as its controller makes it: the call's data and the
/// solver's warm start (the primal point the call starts from), e.g. for handing the call to
/// another solver with the same start.
#[derive(Debug, Clone)]
pub struct NextCall {
    /// The call's data.
    pub input: StageInput,
    /// The point the solver starts from ([`Sqp::warm_start`]).
    pub warm_start: Plan,
}
