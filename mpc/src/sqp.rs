//! Sequential quadratic programming with multiple shooting on a [`QpSolver`].
//!
//! # The QP of one iteration
//!
//! The decision vector is `w = [x_0, u_0, x_1, u_1, ..., x_{N-1}, u_{N-1}, x_N, s_1, ..., s_N]`
//! (`s_k`: one slack per soft state bound at stage `k`). Each iteration solves, for the step `d`,
//!
//! ```text
//! min 1/2 d^T H d + grad^T d
//! s.t. d_x0 = x_hat - x_0                                          (rows 0..nx)
//!      A_k d_xk + B_k d_uk - d_x(k+1) = -(F(x_k,u_k,p_k) - x_{k+1})   (nx rows per stage)
//!      then, per stage k = 0..N-1: input bounds (upper, lower for each input), rate limits
//!      (upper, lower for each limited input); then per stage k = 1..N: soft state bounds
//!      (upper if finite, lower if finite, for each bound) and slack signs (-d_s <= s)
//! ```
//!
//! with `A_k, B_k` the exact sensitivities of `F` (forward-mode AD through the integrator) and `H`
//! block diagonal per stage: `2 J^T J` of the least-squares residuals (Gauss-Newton), plus the
//! exact Hessian of the economic terms and, optionally, of `lambda^T F` (the dynamics' curvature),
//! that sum clipped to positive semidefinite per block, plus a small diagonal regularization. The
//! structure is built once when the solver is created; each iteration rewrites the values.
//!
//! # Globalization
//!
//! A backtracking line search on the exact L1 merit `phi(w) = J(w) + mu * (||c(w)||_1 +
//! sum max(0, linear violations))`, with `mu` raised above the largest QP multiplier, accepts
//! a step only when `phi` decreases (Armijo); a step that cannot decrease `phi` is rejected, so an
//! iteration never makes the merit worse.
//!
//! Violations, multipliers and steps are measured in the problem's typical magnitudes
//! ([`Ocp::with_scaling`]): a defect of state `i` counts as `|c_i| / s_i`, a bound or rate row
//! of a variable as its violation over that variable's magnitude, and `mu` is compared with
//! `|y_i| s_i`. Without it, on the plant's states (a cold-tank heat content near 3e5 beside a
//! state of charge near 0.5) the penalty is set by the largest unscaled multiplier and the merit
//! by the largest unscaled defect, and the line search crawls.

use std::time::Instant;

use nalgebra::DMatrix;
use num_dual::HyperDual64;
use rayon::prelude::*;

use super::derivatives::{self, VectorFn};
use super::problem::{DiscreteDynamics, Objective, Ocp, ProblemError, StageInput};
use super::qp::{ClarabelQp, CscMatrix, QpData, QpError, QpSolver, QpStatus, ENGINE_QP_TOL};
use super::Scalar;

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
        }
    }
}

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
    /// Interior-point iterations summed over the QPs.
    pub qp_iterations: u32,
    /// Wall time in the QP backend, seconds.
    pub qp_time: f64,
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

/// Index arithmetic of the decision vector.
#[derive(Debug, Clone, Copy)]
struct Layout {
    nx: usize,
    nu: usize,
    ns: usize,
    horizon: usize,
    n: usize,
}

impl Layout {
    fn ix(&self, k: usize) -> usize {
        k * (self.nx + self.nu)
    }
    fn iu(&self, k: usize) -> usize {
        k * (self.nx + self.nu) + self.nx
    }
    /// Slacks of stage `k` in `1..=N`.
    fn is(&self, k: usize) -> usize {
        self.n_states_inputs() + (k - 1) * self.ns
    }
    fn n_states_inputs(&self) -> usize {
        self.horizon * (self.nx + self.nu) + self.nx
    }
}

/// Derivatives of one linearization point.
struct Linearization {
    /// `F(x_k, u_k, p_k)`, per stage.
    f: Vec<Vec<f64>>,
    /// `[A_k B_k]`, per stage.
    jac: Vec<DMatrix<f64>>,
    /// Gradient of the stage cost w.r.t. `[x_k; u_k]`, and the terminal one w.r.t. `x_N`.
    grad: Vec<Vec<f64>>,
    /// Hessian blocks (stages and terminal).
    hess: Vec<DMatrix<f64>>,
}

/// One stage's discrete dynamics `F(x, u; p)` of `v = [x; u]`.
struct StepOf<'a, D> {
    dynm: &'a D,
    p: &'a [f64],
    nx: usize,
}

impl<D: DiscreteDynamics> VectorFn for StepOf<'_, D> {
    fn eval<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        self.dynm.step(&v[..self.nx], &v[self.nx..], self.p, out);
    }
}

/// Stage `k` of an objective, as a function of `v = [x; u]`.
struct StageOf<'a, O> {
    obj: &'a O,
    k: usize,
    p: &'a [f64],
    nx: usize,
}

/// The stage's least-squares residuals.
struct ResidualsOf<'a, O>(StageOf<'a, O>);

impl<O: Objective> VectorFn for ResidualsOf<'_, O> {
    fn eval<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        let s = &self.0;
        s.obj.residuals(s.k, &v[..s.nx], &v[s.nx..], s.p, out);
    }
}

/// The stage's economic term.
struct EconomicOf<'a, O>(StageOf<'a, O>);

impl<O: Objective> VectorFn for EconomicOf<'_, O> {
    fn eval<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        let s = &self.0;
        out[0] = s.obj.economic(s.k, &v[..s.nx], &v[s.nx..], s.p);
    }
}

/// The terminal residuals of `x_N`.
struct TerminalResidualsOf<'a, O> {
    obj: &'a O,
    p: &'a [f64],
}

impl<O: Objective> VectorFn for TerminalResidualsOf<'_, O> {
    fn eval<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        self.obj.terminal_residuals(v, self.p, out);
    }
}

/// The terminal economic term of `x_N`.
struct TerminalEconomicOf<'a, O> {
    obj: &'a O,
    p: &'a [f64],
}

impl<O: Objective> VectorFn for TerminalEconomicOf<'_, O> {
    fn eval<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        out[0] = self.obj.terminal_economic(v, self.p);
    }
}

/// `f(0), .., f(n - 1)` in order, on rayon's threads if `parallel`.
fn per_stage<T: Send>(parallel: bool, n: usize, f: impl Fn(usize) -> T + Sync + Send) -> Vec<T> {
    if parallel {
        (0..n).into_par_iter().map(f).collect()
    } else {
        (0..n).map(f).collect()
    }
}

/// Derivatives of one stage (the parts of a [`Linearization`]).
struct StageLinearization {
    f: Vec<f64>,
    jac: DMatrix<f64>,
    grad: Vec<f64>,
    hess: DMatrix<f64>,
}

/// Collects matrix entries in a fixed order: the first pass records the pattern, later passes
/// only overwrite values in the same order.
#[derive(Debug, Default)]
struct Entries {
    at: Vec<(usize, usize)>,
    val: Vec<f64>,
    cursor: usize,
    recording: bool,
}

impl Entries {
    fn put(&mut self, r: usize, c: usize, v: f64) {
        if self.recording {
            self.at.push((r, c));
            self.val.push(v);
        } else {
            self.val[self.cursor] = v;
        }
        self.cursor += 1;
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

/// An initial guess set by the caller for the next call.
#[derive(Debug, Clone)]
enum Guess {
    /// Input sequence; states simulated from the measurement.
    Inputs(Vec<Vec<f64>>),
    /// Whole primal point in the decision-vector layout.
    Point(Vec<f64>),
}

/// The SQP solver of one agent: the problem, its QP structure, the backend and the warm start.
pub struct Sqp<D, O, S = ClarabelQp> {
    ocp: Ocp<D, O>,
    settings: SqpSettings,
    backend: S,
    layout: Layout,
    /// Typical magnitude of every entry of the decision vector `w` (slacks: the bounded state's).
    w_scale: Vec<f64>,
    p_entries: Entries,
    a_entries: Entries,
    p_slot: Vec<usize>,
    a_slot: Vec<usize>,
    qp: Option<QpData>,
    /// Scale of each QP row (see [`SqpSettings::scale_qp`]), fixed when the structure is
    /// recorded.
    row_scale: Vec<f64>,
    /// The QP as handed to the backend when it is scaled.
    scaled: Option<QpData>,
    backend_ready: bool,
    /// Last plan (primal) and dynamics multipliers, for the shifted warm start.
    w: Option<Vec<f64>>,
    lam: Vec<f64>,
    guess: Option<Guess>,
    /// The next call solves the same sample again: warm start from the last plan unshifted.
    same_sample: bool,
    calls: usize,
    fallbacks: usize,
}

impl<D, O, S> std::fmt::Debug for Sqp<D, O, S> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Sqp")
            .field("settings", &self.settings)
            .field("layout", &self.layout)
            .field("calls", &self.calls)
            .field("fallbacks", &self.fallbacks)
            .finish_non_exhaustive()
    }
}

impl<D: DiscreteDynamics, O: Objective> Sqp<D, O, ClarabelQp> {
    /// A solver on the clarabel backend at the tolerance `settings.qp_tol`.
    pub fn new(ocp: Ocp<D, O>, settings: SqpSettings) -> Self {
        Self::with_backend(ocp, settings, ClarabelQp::with_tolerance(settings.qp_tol))
    }
}

impl<D: DiscreteDynamics, O: Objective, S: QpSolver> Sqp<D, O, S> {
    /// A solver on any QP backend.
    pub fn with_backend(ocp: Ocp<D, O>, settings: SqpSettings, backend: S) -> Self {
        let (nx, nu, ns, n) = (
            ocp.nx(),
            ocp.nu(),
            ocp.constraints.state_bounds.len(),
            ocp.horizon,
        );
        let layout = Layout {
            nx,
            nu,
            ns,
            horizon: n,
            n: n * (nx + nu + ns) + nx,
        };
        let mut w_scale = Vec::with_capacity(layout.n);
        for _ in 0..n {
            w_scale.extend_from_slice(&ocp.x_scale);
            w_scale.extend_from_slice(&ocp.u_scale);
        }
        w_scale.extend_from_slice(&ocp.x_scale);
        for _ in 0..n {
            w_scale.extend(
                ocp.constraints
                    .state_bounds
                    .iter()
                    .map(|b| ocp.x_scale[b.index]),
            );
        }
        Self {
            ocp,
            settings,
            backend,
            layout,
            w_scale,
            p_entries: Entries::default(),
            a_entries: Entries::default(),
            p_slot: Vec::new(),
            a_slot: Vec::new(),
            qp: None,
            row_scale: Vec::new(),
            scaled: None,
            backend_ready: false,
            w: None,
            lam: vec![0.0; n * nx],
            guess: None,
            same_sample: false,
            calls: 0,
            fallbacks: 0,
        }
    }

    /// The problem.
    pub fn ocp(&self) -> &Ocp<D, O> {
        &self.ocp
    }
    /// The settings.
    pub fn settings(&self) -> &SqpSettings {
        &self.settings
    }
    /// Changes the settings (e.g. the mode) between calls.
    pub fn set_settings(&mut self, settings: SqpSettings) {
        self.settings = settings;
    }
    /// Number of solve calls so far.
    pub fn calls(&self) -> usize {
        self.calls
    }
    /// Number of calls that fell back to the shifted previous plan.
    pub fn fallbacks(&self) -> usize {
        self.fallbacks
    }
    /// The QP of the last iteration (for diagnostics and tests).
    pub fn last_qp(&self) -> Option<&QpData> {
        self.qp.as_ref()
    }

    /// Sets the input sequence (`N` vectors) of the next call's initial guess; states are then
    /// simulated from the measurement. Replaces the shifted warm start once.
    pub fn set_initial_guess(&mut self, u: Vec<Vec<f64>>) -> Result<(), ProblemError> {
        if u.len() != self.ocp.horizon || u.iter().any(|v| v.len() != self.layout.nu) {
            return Err(ProblemError::Dimension {
                what: "initial guess (N inputs)",
                expected: self.ocp.horizon * self.layout.nu,
                got: u.iter().map(Vec::len).sum(),
            });
        }
        self.guess = Some(Guess::Inputs(u));
        Ok(())
    }

    /// Sets the whole primal point (states, inputs, slacks of `plan`; its cost and defect are
    /// not read) the next call starts from, e.g. a warm start taken from another solver with
    /// [`Sqp::warm_start`]. The stage-0 state is replaced by the measurement, the inputs are
    /// clamped into the call's bounds and the slacks fitted, as for the shifted warm start.
    /// Replaces the shifted warm start once; dynamics multipliers start at zero.
    pub fn set_initial_point(&mut self, plan: &Plan) -> Result<(), ProblemError> {
        let l = self.layout;
        let n = self.ocp.horizon;
        let shape_ok = plan.x.len() == n + 1
            && plan.x.iter().all(|v| v.len() == l.nx)
            && plan.u.len() == n
            && plan.u.iter().all(|v| v.len() == l.nu)
            && plan.slack.len() == n
            && plan.slack.iter().all(|v| v.len() == l.ns);
        if !shape_ok {
            return Err(ProblemError::Dimension {
                what: "initial point ((N+1) states, N inputs, N slacks)",
                expected: l.n,
                got: plan
                    .x
                    .iter()
                    .chain(&plan.u)
                    .chain(&plan.slack)
                    .map(Vec::len)
                    .sum(),
            });
        }
        let mut w = vec![0.0; l.n];
        for k in 0..=n {
            w[l.ix(k)..l.ix(k) + l.nx].copy_from_slice(&plan.x[k]);
        }
        for k in 0..n {
            w[l.iu(k)..l.iu(k) + l.nu].copy_from_slice(&plan.u[k]);
            w[l.is(k + 1)..l.is(k + 1) + l.ns].copy_from_slice(&plan.slack[k]);
        }
        self.guess = Some(Guess::Point(w));
        Ok(())
    }

    /// The primal point the next call with `input` starts from (the shifted previous plan, or
    /// the input held at `u_prev` before the first call), without solving: the warm start of a
    /// closed loop, for handing one of its calls to another solver. Its cost is this call's
    /// objective at that point.
    pub fn warm_start(&self, input: &StageInput) -> Result<Plan, ProblemError> {
        input.validate(&self.ocp)?;
        let w = match &self.guess {
            Some(g) => self.guess_point(g, input),
            None => self.start_point(input, self.same_sample),
        };
        Ok(self.plan(&w, input))
    }

    /// The objective of the input sequence `u` (`N` inputs, clamped into this input's bounds)
    /// with its states simulated from `input.x0`: the cost a plan found elsewhere (e.g. by
    /// cooperating agents) has in this problem.
    pub fn cost_of(&self, input: &StageInput, u: &[Vec<f64>]) -> Result<f64, ProblemError> {
        input.validate(&self.ocp)?;
        let l = self.layout;
        if u.len() != self.ocp.horizon || u.iter().any(|v| v.len() != l.nu) {
            return Err(ProblemError::Dimension {
                what: "input sequence (N inputs)",
                expected: self.ocp.horizon * l.nu,
                got: u.iter().map(Vec::len).sum(),
            });
        }
        let mut w = vec![0.0; l.n];
        for (k, uk) in u.iter().enumerate() {
            w[l.iu(k)..l.iu(k) + l.nu].copy_from_slice(uk);
        }
        let w = self.simulate_from(&w, input);
        Ok(self.objective(&w, input))
    }

    /// Marks the next call as a re-solve of the same sample (another iteration of cooperating
    /// agents with updated neighbour trajectories): it warm starts from the last plan and
    /// multipliers as they are, not shifted by one stage. Applies to one call.
    pub fn repeat_sample(&mut self) {
        self.same_sample = true;
    }

    /// Forgets the previous plan (the next call starts from the input held constant).
    pub fn reset(&mut self) {
        self.w = None;
        self.lam.iter_mut().for_each(|l| *l = 0.0);
    }

    /// Solves the problem for one sample. Errors only on malformed input; a failed solve returns
    /// `Ok` with [`SolveStatus::Fallback`] and the shifted previous plan.
    pub fn solve(&mut self, input: &StageInput) -> Result<SolveReport, ProblemError> {
        input.validate(&self.ocp)?;
        let start = Instant::now();
        self.calls += 1;
        let mut stats = SolveStats::default();
        let mut w = self.initial_point(input, self.same_sample);
        let same_sample = std::mem::take(&mut self.same_sample);
        let mut lam = if same_sample {
            self.lam.clone()
        } else {
            self.shifted_multipliers()
        };
        let fallback_w = w.clone();
        let mut mu = 1.0;
        let mut merit = self.merit(&w, input, mu);
        let merit_start = merit;
        // Real-time iteration needs a previous plan to warm start from; without one, converge.
        let mode = match self.settings.mode {
            Mode::RealTime if self.w.is_none() => Mode::Converged,
            m => m,
        };
        let iterations = match mode {
            Mode::Converged => self.settings.max_iter.max(1),
            Mode::RealTime => 1,
        };
        let mut status = match mode {
            Mode::Converged => SolveStatus::IterationLimit,
            Mode::RealTime => SolveStatus::RealTimeStep,
        };
        for _ in 0..iterations {
            let t_lin = Instant::now();
            let lin = match self.linearize(&w, input, &lam) {
                Some(l) => l,
                None => {
                    status = SolveStatus::Fallback(FailureKind::NonFinite);
                    break;
                }
            };
            self.assemble(&w, input, &lin);
            stats.linearize_time += t_lin.elapsed().as_secs_f64();
            let sol = match self.solve_qp() {
                Ok(s) => s,
                Err(e) => {
                    status = SolveStatus::Fallback(FailureKind::Backend(e.to_string()));
                    break;
                }
            };
            stats.sqp_iterations += 1;
            stats.qp_iterations += sol.iterations;
            stats.qp_time += sol.solve_time;
            if !sol.status.is_usable() {
                status = SolveStatus::Fallback(FailureKind::Qp(sol.status));
                break;
            }
            let d = &sol.x;
            let step = d
                .iter()
                .zip(&self.w_scale)
                .fold(0.0f64, |m, (v, s)| m.max(v.abs() / s));
            stats.last_step = step;
            if !step.is_finite() {
                status = SolveStatus::Fallback(FailureKind::NonFinite);
                break;
            }
            // Exact-penalty parameter above the largest multiplier (of the scaled rows).
            let ymax = self.largest_multiplier(input, &sol.y);
            if mu < 1.1 * ymax {
                mu = 2.0 * ymax;
                merit = self.merit(&w, input, mu);
            }
            let infeas = self.infeasibility(&w, input);
            let qd: f64 = self
                .qp
                .as_ref()
                .map_or(0.0, |qp| qp.q.iter().zip(d).map(|(a, b)| a * b).sum());
            let slope = qd - mu * infeas;
            let wnorm = w
                .iter()
                .zip(&self.w_scale)
                .fold(0.0f64, |m, (v, s)| m.max(v.abs() / s));
            let small = step <= self.settings.tol_step * (1.0 + wnorm);
            let mut alpha = 1.0;
            let mut accepted = None;
            while alpha >= self.settings.min_alpha {
                let trial: Vec<f64> = w.iter().zip(d).map(|(a, b)| a + alpha * b).collect();
                let m = self.merit(&trial, input, mu);
                if m <= merit + self.settings.armijo * alpha * slope.min(0.0) {
                    accepted = Some((trial, m));
                    break;
                }
                alpha *= self.settings.backtrack;
            }
            match accepted {
                Some((trial, m)) => {
                    stats.merit_steps.push((merit, m));
                    w = trial;
                    merit = m;
                    let (nl, ny) = (lam.len(), self.layout.nx);
                    for (l, y) in lam.iter_mut().zip(&sol.y[ny..ny + nl]) {
                        *l += alpha * (y - *l);
                    }
                    stats.step_lengths.push(alpha);
                }
                None => {
                    stats.merit_steps.push((merit, merit));
                    stats.step_lengths.push(0.0);
                    if mode == Mode::Converged {
                        // No decrease is possible when the predicted one is at rounding level.
                        let at_roundoff = slope.abs() <= 1e3 * f64::EPSILON * (1.0 + merit.abs());
                        let feasible = infeas <= self.settings.tol_feas;
                        status = if small || (at_roundoff && feasible) {
                            SolveStatus::Converged
                        } else {
                            SolveStatus::Stalled
                        };
                        break;
                    }
                }
            }
            if mode == Mode::Converged
                && small
                && self.infeasibility(&w, input) <= self.settings.tol_feas
            {
                status = SolveStatus::Converged;
                break;
            }
        }
        let w_out = if let SolveStatus::Fallback(_) = status {
            self.fallbacks += 1;
            // The shifted previous plan, re-simulated from the measurement so it is consistent.
            lam = self.shifted_multipliers();
            let w_fb = self.simulate_from(&fallback_w, input);
            merit = self.merit(&w_fb, input, mu);
            w_fb
        } else {
            w
        };
        stats.merit = (merit_start, merit);
        let plan = self.plan(&w_out, input);
        self.w = Some(w_out);
        self.lam = lam;
        stats.total_time = start.elapsed().as_secs_f64();
        Ok(SolveReport {
            status,
            plan,
            stats,
        })
    }

    fn solve_qp(&mut self) -> Result<super::qp::QpSolution, QpError> {
        let qp = self.qp.as_ref().ok_or(QpError::NotSetUp)?;
        let scale = self.settings.scale_qp;
        let handed = if scale {
            let scaled = self.scaled.get_or_insert_with(|| qp.clone());
            scale_into(qp, &self.w_scale, &self.row_scale, scaled);
            &*scaled
        } else {
            qp
        };
        if self.backend_ready {
            self.backend.update(handed)?;
        } else {
            self.backend.setup(handed)?;
            self.backend_ready = true;
        }
        let mut sol = self.backend.solve()?;
        if scale {
            // d = S e; y = R^-1 y~ for the rows divided by R.
            for (x, s) in sol.x.iter_mut().zip(&self.w_scale) {
                *x *= s;
            }
            for (y, r) in sol.y.iter_mut().zip(&self.row_scale) {
                *y /= r;
            }
        }
        Ok(sol)
    }

    /// The warm start: the previous plan shifted by one stage (last input held, last state
    /// predicted), the measured initial state, inputs clamped into this call's bounds; or, on the
    /// first call, the held input and its simulated trajectory.
    fn initial_point(&mut self, input: &StageInput, same_sample: bool) -> Vec<f64> {
        match self.guess.take() {
            Some(g) => self.guess_point(&g, input),
            None => self.start_point(input, same_sample),
        }
    }

    /// The primal point of a guess set by the caller.
    fn guess_point(&self, guess: &Guess, input: &StageInput) -> Vec<f64> {
        let l = self.layout;
        match guess {
            Guess::Inputs(u) => {
                let mut w = vec![0.0; l.n];
                for (k, u) in u.iter().enumerate() {
                    w[l.iu(k)..l.iu(k) + l.nu].copy_from_slice(u);
                }
                self.simulate_from(&w, input)
            }
            Guess::Point(point) => self.anchored(point.clone(), input),
        }
    }

    /// The warm start: the previous plan (shifted by one stage unless `same_sample`), or the
    /// input held at `u_prev` with its simulated states before the first call.
    fn start_point(&self, input: &StageInput, same_sample: bool) -> Vec<f64> {
        let l = self.layout;
        let n = self.ocp.horizon;
        let mut w = vec![0.0; l.n];
        match &self.w {
            Some(prev) if same_sample => self.anchored(prev.clone(), input),
            Some(prev) => {
                for k in 0..n {
                    let src = (k + 1).min(n - 1);
                    w[l.iu(k)..l.iu(k) + l.nu].copy_from_slice(&prev[l.iu(src)..l.iu(src) + l.nu]);
                    w[l.ix(k)..l.ix(k) + l.nx]
                        .copy_from_slice(&prev[l.ix(k + 1)..l.ix(k + 1) + l.nx]);
                }
                let mut xn = vec![0.0; l.nx];
                self.ocp.dynamics.step(
                    &prev[l.ix(n)..l.ix(n) + l.nx],
                    &prev[l.iu(n - 1)..l.iu(n - 1) + l.nu],
                    &input.params[n],
                    &mut xn,
                );
                if xn.iter().all(|v| v.is_finite()) {
                    w[l.ix(n)..l.ix(n) + l.nx].copy_from_slice(&xn);
                } else {
                    w[l.ix(n)..l.ix(n) + l.nx].copy_from_slice(&prev[l.ix(n)..l.ix(n) + l.nx]);
                }
                self.anchored(w, input)
            }
            None => {
                for k in 0..n {
                    w[l.iu(k)..l.iu(k) + l.nu].copy_from_slice(&input.u_prev);
                }
                self.simulate_from(&w, input)
            }
        }
    }

    /// A primal point made a start of this call: the measured stage-0 state, the inputs
    /// clamped into the call's bounds, the slacks fitted to the soft bounds.
    fn anchored(&self, mut w: Vec<f64>, input: &StageInput) -> Vec<f64> {
        w[..self.layout.nx].copy_from_slice(&input.x0);
        self.clamp_inputs(&mut w, input);
        self.fit_slacks(&mut w, input);
        w
    }

    fn shifted_multipliers(&self) -> Vec<f64> {
        let nx = self.layout.nx;
        let n = self.ocp.horizon;
        let mut lam = vec![0.0; n * nx];
        for k in 0..n {
            let src = (k + 1).min(n - 1);
            lam[k * nx..(k + 1) * nx].copy_from_slice(&self.lam[src * nx..(src + 1) * nx]);
        }
        lam
    }

    /// Clamps inputs into bounds, simulates the states from `x_hat`, and sets the slacks.
    fn simulate_from(&self, w: &[f64], input: &StageInput) -> Vec<f64> {
        let l = self.layout;
        let mut w = w.to_vec();
        self.clamp_inputs(&mut w, input);
        w[..l.nx].copy_from_slice(&input.x0);
        let mut xn = vec![0.0; l.nx];
        for k in 0..self.ocp.horizon {
            self.ocp.dynamics.step(
                &w[l.ix(k)..l.ix(k) + l.nx],
                &w[l.iu(k)..l.iu(k) + l.nu],
                &input.params[k],
                &mut xn,
            );
            if xn.iter().any(|v| !v.is_finite()) {
                // Keep the previous state: the solve will report the non-finite model.
                let prev = w[l.ix(k)..l.ix(k) + l.nx].to_vec();
                w[l.ix(k + 1)..l.ix(k + 1) + l.nx].copy_from_slice(&prev);
            } else {
                w[l.ix(k + 1)..l.ix(k + 1) + l.nx].copy_from_slice(&xn);
            }
        }
        self.fit_slacks(&mut w, input);
        w
    }

    fn clamp_inputs(&self, w: &mut [f64], input: &StageInput) {
        let l = self.layout;
        for k in 0..self.ocp.horizon {
            let (lo, hi) = (input.u_lo(&self.ocp, k), input.u_hi(&self.ocp, k));
            for i in 0..l.nu {
                let v = &mut w[l.iu(k) + i];
                *v = v.clamp(lo[i], hi[i]);
            }
        }
    }

    fn fit_slacks(&self, w: &mut [f64], input: &StageInput) {
        let l = self.layout;
        for k in 1..=self.ocp.horizon {
            for (j, b) in self.ocp.constraints.state_bounds.iter().enumerate() {
                let (lo, hi) = input.x_bound(&self.ocp, k, j);
                let x = w[l.ix(k) + b.index];
                w[l.is(k) + j] = (lo - x).max(x - hi).max(0.0);
            }
        }
    }

    /// Rate-limit bypass constant `V` of stage `k`: larger than any change the input bounds allow.
    fn bypass(&self, input: &StageInput, k: usize, i: usize, du: (f64, f64)) -> f64 {
        let (lo, hi) = (input.u_lo(&self.ocp, k)[i], input.u_hi(&self.ocp, k)[i]);
        let (plo, phi) = if k == 0 {
            (input.u_prev[i], input.u_prev[i])
        } else {
            (
                input.u_lo(&self.ocp, k - 1)[i],
                input.u_hi(&self.ocp, k - 1)[i],
            )
        };
        hi.max(phi) - lo.min(plo) + (du.1 - du.0) + 1.0
    }

    /// Visits the linear inequality rows `sum coef * w[col] <= rhs` in the fixed QP row order.
    fn for_each_linear_row(&self, input: &StageInput, mut f: impl FnMut(&[(usize, f64)], f64)) {
        let l = self.layout;
        let n = self.ocp.horizon;
        let c = &self.ocp.constraints;
        for k in 0..n {
            let (lo, hi) = (input.u_lo(&self.ocp, k), input.u_hi(&self.ocp, k));
            for i in 0..l.nu {
                f(&[(l.iu(k) + i, 1.0)], hi[i]);
                f(&[(l.iu(k) + i, -1.0)], -lo[i]);
            }
            for r in &c.rate_limits {
                let i = r.index;
                let v = if input.bypass_rate[k] {
                    self.bypass(input, k, i, (r.min, r.max))
                } else {
                    0.0
                };
                if k == 0 {
                    f(&[(l.iu(0) + i, 1.0)], r.max + v + input.u_prev[i]);
                    f(&[(l.iu(0) + i, -1.0)], v - r.min - input.u_prev[i]);
                } else {
                    f(&[(l.iu(k) + i, 1.0), (l.iu(k - 1) + i, -1.0)], r.max + v);
                    f(&[(l.iu(k) + i, -1.0), (l.iu(k - 1) + i, 1.0)], v - r.min);
                }
            }
        }
        for k in 1..=n {
            for (j, b) in c.state_bounds.iter().enumerate() {
                let (lo, hi) = input.x_bound(&self.ocp, k, j);
                let (x, s) = (l.ix(k) + b.index, l.is(k) + j);
                if b.max.is_finite() {
                    f(&[(x, 1.0), (s, -1.0)], hi);
                }
                if b.min.is_finite() {
                    f(&[(x, -1.0), (s, -1.0)], -lo);
                }
            }
            for j in 0..l.ns {
                f(&[(l.is(k) + j, -1.0)], 0.0);
            }
        }
    }

    /// Objective value at `w` (stage, terminal, slack penalty).
    fn objective(&self, w: &[f64], input: &StageInput) -> f64 {
        let l = self.layout;
        let o = &self.ocp.objective;
        let n = self.ocp.horizon;
        // Summed in stage order (the result does not depend on threads).
        let stage_costs: Vec<f64> = per_stage(self.settings.parallel_stages, n, |k| {
            let (x, u) = (&w[l.ix(k)..l.ix(k) + l.nx], &w[l.iu(k)..l.iu(k) + l.nu]);
            let mut cost = 0.0;
            if o.n_residuals() > 0 {
                let mut r = vec![0.0; o.n_residuals()];
                o.residuals(k, x, u, &input.params[k], &mut r);
                cost += r.iter().map(|v| v * v).sum::<f64>();
            }
            if o.has_economic() {
                cost += o.economic(k, x, u, &input.params[k]);
            }
            cost
        });
        let mut cost: f64 = stage_costs.iter().sum();
        let xn = &w[l.ix(n)..l.ix(n) + l.nx];
        let mut rn = vec![0.0; o.n_terminal_residuals()];
        if !rn.is_empty() {
            o.terminal_residuals(xn, &input.params[n], &mut rn);
            cost += rn.iter().map(|v| v * v).sum::<f64>();
        }
        cost += o.terminal_economic(xn, &input.params[n]);
        let rho = self.ocp.constraints.slack_weight;
        cost + rho * w[l.n_states_inputs()..].iter().sum::<f64>()
    }

    /// The largest multiplier of the QP's rows in typical magnitudes (`|y_i| s_i`, with `s_i`
    /// the state's for `x_0` and the dynamics, the first variable's for a linear row).
    ///
    /// An upper and a lower row of the same expression (an input's bounds, a rate limit) count
    /// as one constraint with multiplier `y_upper - y_lower`: when a unit is off its input is
    /// pinned by `0 <= u <= 0`, both rows are active, and an interior-point method returns two
    /// large multipliers of which only the difference is determined. Their size would set the
    /// penalty, and the merit would then weigh rounding-level defects above the objective.
    fn largest_multiplier(&self, input: &StageInput, y: &[f64]) -> f64 {
        let l = self.layout;
        let n_eq = (self.ocp.horizon + 1) * l.nx;
        let mut ymax = y[..n_eq].iter().enumerate().fold(0.0f64, |m, (r, v)| {
            m.max(v.abs() * self.ocp.x_scale[r % l.nx])
        });
        let mut rows: Vec<Vec<(usize, f64)>> = Vec::new();
        self.for_each_linear_row(input, |row, _| rows.push(row.to_vec()));
        let y_in = &y[n_eq..];
        let opposite = |a: &[(usize, f64)], b: &[(usize, f64)]| {
            a.len() == b.len() && a.iter().zip(b).all(|(p, q)| p.0 == q.0 && p.1 == -q.1)
        };
        let mut r = 0;
        while r < rows.len() {
            let s = self.w_scale[rows[r][0].0];
            if r + 1 < rows.len() && opposite(&rows[r], &rows[r + 1]) {
                ymax = ymax.max((y_in[r] - y_in[r + 1]).abs() * s);
                r += 2;
            } else {
                ymax = ymax.max(y_in[r].abs() * s);
                r += 1;
            }
        }
        ymax
    }

    /// L1 norm of the dynamics defects and of `x_0 - x_hat`, in typical magnitudes.
    fn defect(&self, w: &[f64], input: &StageInput) -> f64 {
        let l = self.layout;
        let xs = &self.ocp.x_scale;
        let mut sum: f64 = w[..l.nx]
            .iter()
            .zip(&input.x0)
            .zip(xs)
            .map(|((a, b), s)| (a - b).abs() / s)
            .sum();
        let ocp = &self.ocp;
        let stage_defects: Vec<f64> = per_stage(self.settings.parallel_stages, ocp.horizon, |k| {
            let mut xn = vec![0.0; l.nx];
            ocp.dynamics.step(
                &w[l.ix(k)..l.ix(k) + l.nx],
                &w[l.iu(k)..l.iu(k) + l.nu],
                &input.params[k],
                &mut xn,
            );
            xn.iter()
                .zip(&w[l.ix(k + 1)..l.ix(k + 1) + l.nx])
                .zip(xs)
                .map(|((a, b), s)| (a - b).abs() / s)
                .sum::<f64>()
        });
        for d in stage_defects {
            sum += d;
        }
        sum
    }

    /// L1 violation of all constraints at `w`, in typical magnitudes.
    fn infeasibility(&self, w: &[f64], input: &StageInput) -> f64 {
        let mut lin = 0.0;
        self.for_each_linear_row(input, |row, rhs| {
            let lhs: f64 = row.iter().map(|&(c, a)| a * w[c]).sum();
            lin += (lhs - rhs).max(0.0) / self.w_scale[row[0].0];
        });
        self.defect(w, input) + lin
    }

    fn merit(&self, w: &[f64], input: &StageInput, mu: f64) -> f64 {
        let m = self.objective(w, input) + mu * self.infeasibility(w, input);
        if m.is_nan() {
            f64::INFINITY
        } else {
            m
        }
    }

    fn plan(&self, w: &[f64], input: &StageInput) -> Plan {
        let l = self.layout;
        let n = self.ocp.horizon;
        Plan {
            x: (0..=n)
                .map(|k| w[l.ix(k)..l.ix(k) + l.nx].to_vec())
                .collect(),
            u: (0..n)
                .map(|k| w[l.iu(k)..l.iu(k) + l.nu].to_vec())
                .collect(),
            slack: (1..=n)
                .map(|k| w[l.is(k)..l.is(k) + l.ns].to_vec())
                .collect(),
            cost: self.objective(w, input),
            defect: self.defect(w, input),
        }
    }

    /// Sensitivities, gradients and Hessian blocks at `w`; `None` if anything is non-finite.
    fn linearize(&self, w: &[f64], input: &StageInput, lam: &[f64]) -> Option<Linearization> {
        let l = self.layout;
        let (nx, m) = (l.nx, l.nx + l.nu);
        let n = self.ocp.horizon;
        let dynm = &self.ocp.dynamics;
        let obj = &self.ocp.objective;
        let hopt = self.settings.hessian;
        let nr = obj.n_residuals();
        // The stages are independent (see `SqpSettings::parallel_stages`).
        let stages: Vec<StageLinearization> = per_stage(self.settings.parallel_stages, n, |k| {
            let v = &w[l.ix(k)..l.ix(k) + m];
            let p = &input.params[k];
            let mut fk = vec![0.0; nx];
            let mut jk = DMatrix::zeros(nx, m);
            derivatives::jacobian_of(v, nx, &StepOf { dynm, p, nx }, &mut fk, &mut jk);
            let mut g = vec![0.0; m];
            let mut h = DMatrix::zeros(m, m);
            let mut curvature = DMatrix::zeros(m, m);
            let mut need_curv = false;
            if nr > 0 {
                add_least_squares(
                    v,
                    nr,
                    &ResidualsOf(StageOf { obj, k, p, nx }),
                    &mut g,
                    &mut h,
                );
            }
            if obj.has_economic() {
                add_gradient(v, &EconomicOf(StageOf { obj, k, p, nx }), &mut g);
                if hopt.economic_exact {
                    curvature +=
                        derivatives::hessian(v, |vd| obj.economic(k, &vd[..nx], &vd[nx..], p));
                    need_curv = true;
                }
            }
            if hopt.dynamics_exact {
                let lk = &lam[k * nx..(k + 1) * nx];
                if lk.iter().any(|&x| x != 0.0) {
                    curvature += derivatives::hessian(v, |vd| {
                        let mut out = vec![HyperDual64::from(0.0); nx];
                        dynm.step(&vd[..nx], &vd[nx..], p, &mut out);
                        out.iter().zip(lk).map(|(o, &y)| *o * y).sum()
                    });
                    need_curv = true;
                }
            }
            if need_curv {
                derivatives::clip_eigenvalues(&mut curvature, hopt.eig_floor);
                h += curvature;
            }
            for i in 0..m {
                h[(i, i)] += hopt.regularization;
            }
            StageLinearization {
                f: fk,
                jac: jk,
                grad: g,
                hess: h,
            }
        });
        let mut lin = Linearization {
            f: Vec::with_capacity(n),
            jac: Vec::with_capacity(n),
            grad: Vec::with_capacity(n + 1),
            hess: Vec::with_capacity(n + 1),
        };
        for st in stages {
            lin.f.push(st.f);
            lin.jac.push(st.jac);
            lin.grad.push(st.grad);
            lin.hess.push(st.hess);
        }
        // Terminal terms.
        let xn = &w[l.ix(n)..l.ix(n) + nx];
        let p = &input.params[n];
        let mut g = vec![0.0; nx];
        let mut h = DMatrix::zeros(nx, nx);
        let nrt = obj.n_terminal_residuals();
        if nrt > 0 {
            add_least_squares(xn, nrt, &TerminalResidualsOf { obj, p }, &mut g, &mut h);
        }
        if add_gradient(xn, &TerminalEconomicOf { obj, p }, &mut g) && hopt.economic_exact {
            let mut c = derivatives::hessian(xn, |vd| obj.terminal_economic(vd, p));
            derivatives::clip_eigenvalues(&mut c, hopt.eig_floor);
            h += c;
        }
        for i in 0..nx {
            h[(i, i)] += hopt.regularization;
        }
        lin.grad.push(g);
        lin.hess.push(h);
        let finite = lin
            .f
            .iter()
            .flatten()
            .chain(lin.grad.iter().flatten())
            .all(|v| v.is_finite())
            && lin
                .jac
                .iter()
                .chain(&lin.hess)
                .all(|m| m.iter().all(|v| v.is_finite()));
        finite.then_some(lin)
    }

    /// Writes the QP of the linearization `lin` at `w`; the first call records the structure.
    fn assemble(&mut self, w: &[f64], input: &StageInput, lin: &Linearization) {
        let l = self.layout;
        let (nx, m) = (l.nx, l.nx + l.nu);
        let n = self.ocp.horizon;
        let recording = self.qp.is_none();
        let mut pe = std::mem::take(&mut self.p_entries);
        let mut ae = std::mem::take(&mut self.a_entries);
        pe.recording = recording;
        ae.recording = recording;
        pe.cursor = 0;
        ae.cursor = 0;

        // Hessian: upper triangles of the stage blocks [x_k, u_k] and of the terminal block.
        for (k, h) in lin.hess.iter().enumerate() {
            let off = l.ix(k);
            let dim = if k < n { m } else { nx };
            for j in 0..dim {
                for i in 0..=j {
                    pe.put(off + i, off + j, h[(i, j)]);
                }
            }
        }
        let mut q = vec![0.0; l.n];
        for (k, g) in lin.grad.iter().enumerate() {
            q[l.ix(k)..l.ix(k) + g.len()].copy_from_slice(g);
        }
        for v in &mut q[l.n_states_inputs()..] {
            *v = self.ocp.constraints.slack_weight;
        }

        // Equalities: initial state, then the linearized dynamics.
        let mut b = Vec::new();
        for (i, (x_hat, x0)) in input.x0.iter().zip(&w[..nx]).enumerate() {
            ae.put(i, l.ix(0) + i, 1.0);
            b.push(x_hat - x0);
        }
        for k in 0..n {
            for i in 0..nx {
                let row = nx + k * nx + i;
                for c in 0..m {
                    ae.put(row, l.ix(k) + c, lin.jac[k][(i, c)]);
                }
                ae.put(row, l.ix(k + 1) + i, -1.0);
                b.push(-(lin.f[k][i] - w[l.ix(k + 1) + i]));
            }
        }
        let n_eq = b.len();
        // Inequalities (step form: coef . d <= rhs - coef . w).
        let mut rows = Vec::new();
        self.for_each_linear_row(input, |row, rhs| rows.push((row.to_vec(), rhs)));
        if recording {
            // Equalities in their state's magnitude; an inequality in its first variable's
            // (the bounded input, state or slack).
            self.row_scale = (0..n_eq)
                .map(|r| self.ocp.x_scale[r % nx])
                .chain(rows.iter().map(|(row, _)| self.w_scale[row[0].0]))
                .collect();
        }
        for (row, rhs) in rows {
            let r = b.len();
            let mut lhs = 0.0;
            for (c, a) in row {
                ae.put(r, c, a);
                lhs += a * w[c];
            }
            b.push(rhs - lhs);
        }

        if recording {
            let (p, ps) = CscMatrix::pattern(l.n, l.n, &pe.at);
            let (a, as_) = CscMatrix::pattern(b.len(), l.n, &ae.at);
            self.p_slot = ps;
            self.a_slot = as_;
            self.qp = Some(QpData {
                p,
                q: vec![0.0; l.n],
                a,
                b: vec![0.0; b.len()],
                n_eq,
            });
        }
        if let Some(qp) = self.qp.as_mut() {
            qp.p.nzval.iter_mut().for_each(|v| *v = 0.0);
            for (s, v) in self.p_slot.iter().zip(&pe.val) {
                qp.p.nzval[*s] += v;
            }
            qp.a.nzval.iter_mut().for_each(|v| *v = 0.0);
            for (s, v) in self.a_slot.iter().zip(&ae.val) {
                qp.a.nzval[*s] += v;
            }
            qp.q = q;
            qp.b = b;
        }
        self.p_entries = pe;
        self.a_entries = ae;
    }
}

/// Writes into `out` (same structure as `qp`) the QP in the variables `e = d / col` with every
/// row divided by `row`: `P~ = S P S`, `q~ = S q`, `A~ = R^-1 A S`, `b~ = R^-1 b`.
fn scale_into(qp: &QpData, col: &[f64], row: &[f64], out: &mut QpData) {
    for (span, &sc) in qp.p.colptr.windows(2).zip(col) {
        for e in span[0]..span[1] {
            out.p.nzval[e] = qp.p.nzval[e] * col[qp.p.rowval[e]] * sc;
        }
    }
    for (o, (q, s)) in out.q.iter_mut().zip(qp.q.iter().zip(col)) {
        *o = q * s;
    }
    for (span, &sc) in qp.a.colptr.windows(2).zip(col) {
        for e in span[0]..span[1] {
            out.a.nzval[e] = qp.a.nzval[e] * sc / row[qp.a.rowval[e]];
        }
    }
    for (o, (b, r)) in out.b.iter_mut().zip(qp.b.iter().zip(row)) {
        *o = b / r;
    }
}

/// Adds the gradient `2 J^T r` and the Gauss-Newton Hessian `2 J^T J` of `||r(v)||^2`.
fn add_least_squares(
    v: &[f64],
    nr: usize,
    residuals: &impl VectorFn,
    g: &mut [f64],
    h: &mut DMatrix<f64>,
) {
    let mut r = vec![0.0; nr];
    let mut jr = DMatrix::zeros(nr, v.len());
    derivatives::jacobian_of(v, nr, residuals, &mut r, &mut jr);
    let gr = jr.transpose() * nalgebra::DVector::from_column_slice(&r) * 2.0;
    g.iter_mut().zip(gr.iter()).for_each(|(a, b)| *a += b);
    *h += jr.transpose() * &jr * 2.0;
}

/// Adds the gradient of a scalar term (a [`VectorFn`] with one output); returns whether it is
/// non-zero.
fn add_gradient(v: &[f64], term: &impl VectorFn, g: &mut [f64]) -> bool {
    let mut e = [0.0];
    let mut je = DMatrix::zeros(1, v.len());
    derivatives::jacobian_of(v, 1, term, &mut e, &mut je);
    g.iter_mut().zip(je.iter()).for_each(|(a, b)| *a += b);
    je.iter().any(|&d| d != 0.0)
}

#[cfg(test)]
mod tests;
