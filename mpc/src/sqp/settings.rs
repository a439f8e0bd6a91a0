//! The settings of the SQP: how much work a call does, the Hessian, the tolerances.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::qp::ENGINE_QP_TOL;

/// The path that solves each QP of the SQP, chosen by name (`condensed`, `sparse`): the engine
/// does the rest.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum QpPath {
    /// The multiple-shooting QP to the sparse backend (clarabel) in the problem's typical
    /// magnitudes.
    #[default]
    Sparse,
    /// The QP in condensed form (states eliminated through the stage linearizations, module
    /// `condensed`) on the dense dual active-set solver `dense_qp`, warm started from the
    /// previous SQP iteration's working set and, at a new sample, from the last one shifted by
    /// a stage; a QP it does not solve (iteration limit, infeasibility, numerical failure) goes
    /// to the sparse backend and is counted.
    Condensed,
}

impl QpPath {
    /// Both paths, the default first.
    pub const ALL: [QpPath; 2] = [QpPath::Sparse, QpPath::Condensed];

    /// `"sparse"` or `"condensed"`.
    pub fn name(self) -> &'static str {
        match self {
            QpPath::Sparse => "sparse",
            QpPath::Condensed => "condensed",
        }
    }
}

impl fmt::Display for QpPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A QP path name that is neither `sparse` nor `condensed`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown QP path {0:?} (expected sparse or condensed)")]
pub struct UnknownQpPath(pub String);

impl FromStr for QpPath {
    type Err = UnknownQpPath;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        QpPath::ALL
            .into_iter()
            .find(|p| p.name().eq_ignore_ascii_case(s.trim()))
            .ok_or_else(|| UnknownQpPath(s.to_string()))
    }
}

/// How much work one call does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// SQP iterations until the step and the constraint violation are below tolerance.
    Converged,
    /// One SQP iteration per call from the shifted previous solution (real-time iteration).
    /// A call without a previous plan (the first one, or after [`Sqp::reset`]) has nothing to
    /// warm start from and iterates to convergence instead.
    RealTime,
}

/// Choice of the QP Hessian.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HessianOptions {
    /// Use the exact (clipped) Hessian of the economic terms; otherwise they contribute no
    /// curvature.
    pub economic_exact: bool,
    /// Add the curvature of the dynamics, `sum_i lambda_i Hess F_i` (needs one hyper-dual pass
    /// of the integrator per Hessian entry: affordable for small subsystems only).
    pub dynamics_exact: bool,
    /// Eigenvalue floor of the clipped non-least-squares part (`>= 0`).
    pub eig_floor: f64,
    /// Diagonal regularization added to every state and input.
    pub regularization: f64,
}

impl Default for HessianOptions {
    fn default() -> Self {
        Self {
            economic_exact: true,
            dynamics_exact: false,
            eig_floor: 0.0,
            regularization: 1e-8,
        }
    }
}

/// Settings of the SQP.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SqpSettings {
    /// Converged or real-time iteration.
    pub mode: Mode,
    /// Iteration limit of [`Mode::Converged`].
    pub max_iter: usize,
    /// Step tolerance: converged when `||d||_inf <= tol_step * (1 + ||w||_inf)`, both in the
    /// problem's typical magnitudes.
    pub tol_step: f64,
    /// Constraint violation tolerance (L1 over the horizon, in typical magnitudes).
    pub tol_feas: f64,
    /// Armijo constant of the line search.
    pub armijo: f64,
    /// Backtracking factor.
    pub backtrack: f64,
    /// Smallest step length tried before the step is rejected.
    pub min_alpha: f64,
    /// Hessian choice.
    pub hessian: HessianOptions,
    /// Tolerance of the QPs (duality gap, absolute and relative, and feasibility) of the
    /// clarabel backend [`Sqp::new`] makes; a backend given to [`Sqp::with_backend`] keeps its
    /// own.
    pub qp_tol: f64,
    /// Hand the backend the QP in the problem's typical magnitudes ([`Ocp::with_scaling`]):
    /// every variable divided by its scale, every row by the scale of its own variable (a
    /// state's defect by the state's, a bound or rate row by its input's or state's). The
    /// solution is mapped back; the QP the SQP sees ([`Sqp::last_qp`]) is unchanged.
    pub scale_qp: bool,
    /// Linearize and evaluate the stages on rayon's threads (results summed in stage order, so
    /// they do not depend on the thread count). Worth it for the whole-plant problems, whose
    /// stages cost a steady-state solve or an RK4 step of 23 states each; for small subsystems
    /// solved side by side (the fast agents) the scheduling costs more than it saves.
    pub parallel_stages: bool,
    /// Which path solves the QPs ([`QpPath`]): condensed on the dense dual active-set solver
    /// (a QP it does not solve goes to the sparse backend and is counted in
    /// [`super::SolveStats::qp_fallbacks`]), or sparse on the backend alone. Default: sparse
    /// (until the condensed path is measured equal on every MPC of the controllers).
    pub qp_path: QpPath,
    /// Warm start the dense solver on the condensed path (from the previous SQP iteration's
    /// working set, and at a new sample from the last one shifted by a stage); off, every
    /// condensed QP starts from the empty working set.
    pub condensed_warm_start: bool,
    /// Iteration limit of the dense solver on the condensed path (one iteration adds or removes
    /// one constraint of the working set).
    pub condensed_max_iter: usize,
}

/// The QP tolerance of the controllers' MPCs. The engine's default [`ENGINE_QP_TOL`] (1e-9) is
/// what tight SQP convergence (step tolerances of 1e-10) needs; a closed loop's MPCs stop at
/// 1e-4 to 1e-6, and at 1e-9 the interior-point method cannot close the gap near a converged iterate or on the
/// whole-plant problems (gas flows of 1e-3 kg/s beside heat contents of 1e5 kJ): it stops at
/// its iteration limit or with a numerical error.
pub const CONTROLLER_QP_TOL: f64 = 1e-7;

impl Default for SqpSettings {
    fn default() -> Self {
        Self {
            mode: Mode::Converged,
            max_iter: 50,
            tol_step: 1e-8,
            tol_feas: 1e-8,
            armijo: 1e-4,
            backtrack: 0.5,
            min_alpha: 1e-6,
            hessian: HessianOptions::default(),
            qp_tol: ENGINE_QP_TOL,
            scale_qp: true,
            parallel_stages: false,
            qp_path: QpPath::Sparse,
            condensed_warm_start: true,
            condensed_max_iter: 2000,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn qp_paths_are_chosen_by_name_and_an_unknown_name_is_refused() {
        for path in QpPath::ALL {
            assert_eq!(path.name().parse::<QpPath>(), Ok(path));
            assert_eq!(path.to_string(), path.name());
        }
        assert_eq!(" Condensed ".parse::<QpPath>(), Ok(QpPath::Condensed));
        let err = "dense".parse::<QpPath>().unwrap_err();
        assert_eq!(err, UnknownQpPath("dense".into()));
        assert!(err.to_string().contains("sparse or condensed"), "{err}");
        assert_eq!(SqpSettings::default().qp_path, QpPath::default());
    }
}
