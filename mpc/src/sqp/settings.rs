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

/// How the line search corrects a full step that fails the merit test, before it backtracks
/// (the Maratos effect: near a solution, a full step that would converge fast can raise the
/// exact-penalty merit through the constraints' curvature alone).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepCorrection {
    /// No correction: backtrack at once.
    None,
    /// The second-order correction: the iteration's QP again, its dynamics rows moved by the
    /// defects at the full step's point (one more QP per rejected full step).
    SecondOrder,
    /// The full step's inputs with the states simulated through them from the measurement (no
    /// defects; one more simulation per rejected full step).
    SimulatedStates,
}

/// How the QP Hessian is kept convex when the curvature of the economic terms or of the
/// dynamics ([`HessianOptions::economic_exact`], [`HessianOptions::dynamics_exact`]) is
/// indefinite.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Convexity {
    /// Each stage's curvature clipped to positive semidefinite (its eigenvalues raised to
    /// [`HessianOptions::eig_floor`]) before it is added: every QP is convex, but a saddle of a
    /// stage (a product of a state and an input, such as a power read from a voltage and a
    /// current) gains, in its negative direction, the curvature of its positive one, and the
    /// steps crawl.
    ClipPerStage,
    /// The curvature as it is on the condensed path ([`QpPath::Condensed`]), whose QP is convex
    /// when its Hessian in the inputs (the states eliminated through the dynamics) is positive
    /// definite, which the stage blocks need not be. A condensed QP whose Hessian is not (the
    /// dense solver's Cholesky fails) is built again with curvature on the inputs on their
    /// bounds ([`HessianOptions::bound_curvature`]), then with a proximal curvature on every
    /// variable ([`HessianOptions::proximal_curvature`]), each raised tenfold while the QP is
    /// still not convex, and finally without the curvature (Gauss-Newton and regularization
    /// only) for the rest of the solve; every refusal is counted in
    /// [`super::SolveStats::indefinite_qps`]. The sparse path cannot tell and goes without it,
    /// and so does a condensed QP that falls back to it with a stage block not positive
    /// definite.
    Condensed,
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
    /// Read [`Self::regularization`] per squared typical magnitude ([`Ocp::with_scaling`]):
    /// variable `j` gets `regularization / s_j^2`, the same weight on every variable in the
    /// magnitudes the QP is solved in. Off, every variable gets `regularization` itself, which
    /// on the whole plant is a proximal term of `1e-8 (3e5)^2 = 900` per squared magnitude on
    /// the heat contents (far above the objective's own curvature) and next to nothing on the
    /// gas flows.
    ///
    /// [`Ocp::with_scaling`]: crate::Ocp::with_scaling
    pub scaled_regularization: bool,
    /// How an indefinite curvature is kept convex.
    pub convexity: Convexity,
    /// With the curvature as it is ([`Convexity::Condensed`]), the curvature per squared
    /// typical magnitude on the diagonal of every input that lies on one of its bounds at the
    /// iterate, once a condensed QP of the solve was not convex without it (0: none). A QP step
    /// that keeps such an input on its bound does not move it, so the term changes neither
    /// that step nor its multipliers; it gives the condensed Hessian curvature along the
    /// bounds where the objective's own is negative (a saddle whose negative direction leans
    /// on an input held at its bound). A QP still not convex is built again with ten times as
    /// much, up to [`BOUND_CURVATURE_ESCALATIONS`] amounts in all (the solve's later iterations
    /// keep the amount that worked), then with the proximal curvature
    /// ([`Self::proximal_curvature`]), before it goes without the curvature. Not from the
    /// start: on an input that leaves its bound the term acts as a proximal one and slows the
    /// solve (a 24 h P2's 03:30 call: 11 SQP iterations without, 34 with 1 from the start).
    pub bound_curvature: f64,
    /// With the curvature as it is, the proximal curvature per squared typical magnitude on
    /// every state and input that a condensed QP still not convex with the bound curvature at
    /// its largest ([`HessianOptions::bound_curvature`]) is built again with, ten times as much
    /// each time, up to [`PROXIMAL_ESCALATIONS`] times, before it goes without the curvature
    /// (0: none; the inertia correction of interior-point methods, on the condensed QP). The
    /// next iteration starts from a tenth of the amount that worked (none below this one): a
    /// proximal term kept for a whole solve makes its convergence linear.
    pub proximal_curvature: f64,
}

/// How many times a condensed QP that is not convex is built again with ten times the
/// proximal curvature ([`HessianOptions::proximal_curvature`]).
pub const PROXIMAL_ESCALATIONS: i32 = 3;

/// How many amounts of [`HessianOptions::bound_curvature`] (each ten times the last) a
/// condensed QP that is not convex is built again with before the proximal curvature.
pub const BOUND_CURVATURE_ESCALATIONS: u32 = 4;

impl Default for HessianOptions {
    fn default() -> Self {
        Self {
            economic_exact: true,
            dynamics_exact: false,
            eig_floor: 0.0,
            regularization: 1e-8,
            scaled_regularization: false,
            convexity: Convexity::ClipPerStage,
            bound_curvature: 0.0,
            proximal_curvature: 0.0,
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
    /// problem's typical magnitudes, at a point within `tol_feas` (the step test).
    pub tol_step: f64,
    /// Constraint violation tolerance (L1 over the horizon, in typical magnitudes): the primal
    /// feasibility of both convergence tests.
    pub tol_feas: f64,
    /// Stationarity tolerance of the KKT test: converged when the gradient of the Lagrangian
    /// (objective gradient plus the constraint Jacobian's transpose times the last QP's
    /// multipliers), each entry times its variable's typical magnitude, is at most
    /// `tol_stationarity` times `1 + ` the largest such entry of the objective gradient alone,
    /// at a point within `tol_feas` whose complementarity is within `tol_complementarity`.
    pub tol_stationarity: f64,
    /// Complementarity tolerance of the KKT test: every inequality's multiplier times its slack
    /// (an objective quantity, independent of the row's scaling) at most `tol_complementarity`
    /// times the stationarity test's `1 + ` largest scaled gradient entry.
    pub tol_complementarity: f64,
    /// Armijo constant of the line search.
    pub armijo: f64,
    /// Backtracking factor.
    pub backtrack: f64,
    /// Smallest step length tried before the step is rejected.
    pub min_alpha: f64,
    /// Hessian choice.
    pub hessian: HessianOptions,
    /// The correction of a rejected full step.
    pub correction: StepCorrection,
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
    /// Iteration limit of the interior-point QPs of the clarabel backend [`Sqp::new`] makes
    /// (a QP that reaches it is unusable: the call falls back).
    pub qp_max_iter: u32,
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
            tol_stationarity: 1e-8,
            tol_complementarity: 1e-8,
            armijo: 1e-4,
            backtrack: 0.5,
            min_alpha: 1e-6,
            hessian: HessianOptions::default(),
            correction: StepCorrection::None,
            qp_tol: ENGINE_QP_TOL,
            scale_qp: true,
            parallel_stages: false,
            qp_path: QpPath::Sparse,
            condensed_warm_start: true,
            condensed_max_iter: 2000,
            qp_max_iter: 100,
        }
    }
}

/// A setting of the SQP outside its range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("SQP setting {setting} = {value} must be {rule}")]
pub struct SqpSettingsError {
    /// The setting, as its field is named (`hessian.regularization`).
    pub setting: &'static str,
    /// The offending value as written.
    pub value: String,
    /// What the value must be.
    pub rule: &'static str,
}

fn refuse(setting: &'static str, value: impl ToString, rule: &'static str) -> SqpSettingsError {
    SqpSettingsError {
        setting,
        value: value.to_string(),
        rule,
    }
}

/// `value` finite and above zero (tolerances).
fn positive(setting: &'static str, value: f64) -> Result<(), SqpSettingsError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(refuse(setting, value, "finite and above 0"))
    }
}

/// `value` finite and not below zero (regularization, eigenvalue floor).
fn non_negative(setting: &'static str, value: f64) -> Result<(), SqpSettingsError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(refuse(setting, value, "finite and at least 0"))
    }
}

/// `value` in `(0, 1)` (line-search constants); `(0, 1]` with `one_allowed`.
fn in_unit(setting: &'static str, value: f64, one_allowed: bool) -> Result<(), SqpSettingsError> {
    let below_one = value < 1.0 || (one_allowed && value == 1.0);
    if value > 0.0 && below_one {
        Ok(())
    } else {
        let rule = if one_allowed {
            "in (0, 1]"
        } else {
            "in (0, 1)"
        };
        Err(refuse(setting, value, rule))
    }
}

/// `value` at least 1 (iteration limits).
fn at_least_one(setting: &'static str, value: u64) -> Result<(), SqpSettingsError> {
    if value >= 1 {
        Ok(())
    } else {
        Err(refuse(setting, value, "at least 1"))
    }
}

impl SqpSettings {
    /// Checks every setting's range: iteration limits at least 1, tolerances finite and above
    /// 0, the Armijo constant and the backtracking factor in `(0, 1)`, the smallest step length
    /// in `(0, 1]`, the Hessian's eigenvalue floor, regularization and bound curvature finite and
    /// at least 0.
    /// [`Sqp::new`], [`Sqp::with_backend`] and [`Sqp::set_settings`] take only settings that
    /// pass.
    ///
    /// # Errors
    /// The first setting outside its range, by its field's name.
    pub fn validate(&self) -> Result<(), SqpSettingsError> {
        let wide = |v: usize| u64::try_from(v).unwrap_or(u64::MAX);
        at_least_one("max_iter", wide(self.max_iter))?;
        at_least_one("condensed_max_iter", wide(self.condensed_max_iter))?;
        at_least_one("qp_max_iter", u64::from(self.qp_max_iter))?;
        positive("tol_step", self.tol_step)?;
        positive("tol_feas", self.tol_feas)?;
        positive("tol_stationarity", self.tol_stationarity)?;
        positive("tol_complementarity", self.tol_complementarity)?;
        positive("qp_tol", self.qp_tol)?;
        in_unit("armijo", self.armijo, false)?;
        in_unit("backtrack", self.backtrack, false)?;
        in_unit("min_alpha", self.min_alpha, true)?;
        non_negative("hessian.eig_floor", self.hessian.eig_floor)?;
        non_negative("hessian.regularization", self.hessian.regularization)?;
        non_negative("hessian.bound_curvature", self.hessian.bound_curvature)?;
        non_negative(
            "hessian.proximal_curvature",
            self.hessian.proximal_curvature,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn refused(change: impl FnOnce(&mut SqpSettings)) -> &'static str {
        let mut s = SqpSettings::default();
        change(&mut s);
        s.validate()
            .expect_err("the changed settings are refused")
            .setting
    }

    #[test]
    fn the_defaults_pass_and_every_setting_out_of_range_is_named() {
        assert_eq!(SqpSettings::default().validate(), Ok(()));
        assert_eq!(refused(|s| s.max_iter = 0), "max_iter");
        assert_eq!(refused(|s| s.condensed_max_iter = 0), "condensed_max_iter");
        assert_eq!(refused(|s| s.qp_max_iter = 0), "qp_max_iter");
        assert_eq!(refused(|s| s.tol_step = 0.0), "tol_step");
        assert_eq!(refused(|s| s.tol_feas = -1e-8), "tol_feas");
        assert_eq!(
            refused(|s| s.tol_stationarity = f64::NAN),
            "tol_stationarity"
        );
        assert_eq!(
            refused(|s| s.tol_complementarity = f64::INFINITY),
            "tol_complementarity"
        );
        assert_eq!(refused(|s| s.qp_tol = 0.0), "qp_tol");
        assert_eq!(refused(|s| s.armijo = 1.0), "armijo");
        assert_eq!(refused(|s| s.backtrack = 0.0), "backtrack");
        assert_eq!(refused(|s| s.min_alpha = 1.5), "min_alpha");
        assert_eq!(refused(|s| s.hessian.eig_floor = -1.0), "hessian.eig_floor");
        assert_eq!(
            refused(|s| s.hessian.regularization = -1.0),
            "hessian.regularization"
        );
        assert_eq!(
            refused(|s| s.hessian.bound_curvature = f64::NAN),
            "hessian.bound_curvature"
        );
        // The edges of the ranges that are allowed.
        let edges = SqpSettings {
            min_alpha: 1.0,
            hessian: HessianOptions {
                eig_floor: 0.0,
                regularization: 0.0,
                ..HessianOptions::default()
            },
            ..SqpSettings::default()
        };
        assert_eq!(edges.validate(), Ok(()));
        let e = SqpSettings {
            hessian: HessianOptions {
                regularization: -1.0,
                ..HessianOptions::default()
            },
            ..SqpSettings::default()
        }
        .validate()
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "SQP setting hessian.regularization = -1 must be finite and at least 0"
        );
    }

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
