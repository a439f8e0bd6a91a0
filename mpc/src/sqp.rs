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
//! A converged solve ends at the first iterate that passes the KKT test (the Lagrangian's
//! gradient with the last QP's multipliers, complementarity and feasibility, module
//! `convergence`) or after a small step at a feasible point (the step test).
//!
//! Violations, multipliers and steps are measured in the problem's typical magnitudes
//! ([`Ocp::with_scaling`]): a defect of state `i` counts as `|c_i| / s_i`, a bound or rate row
//! of a variable as its violation over that variable's magnitude, and `mu` is compared with
//! `|y_i| s_i`. Without it, on the plant's states (a cold-tank heat content near 3e5 beside a
//! state of charge near 0.5) the penalty is set by the largest unscaled multiplier and the merit
//! by the largest unscaled defect, and the line search crawls.

mod assemble;
mod compare;
mod condensed;
mod convergence;
mod entries;
mod layout;
mod line_search;
mod linearize;
mod merit;
mod qp_step;
mod report;
mod settings;
mod warm_start;

use std::time::Instant;

use super::problem::{DiscreteDynamics, Objective, Ocp, ProblemError, StageInput};
use super::qp::{ClarabelQp, QpData, QpSolver};
use compare::{Observer, ORACLE_QP_TOL};
use condensed::CondensedQp;
use entries::Entries;
use layout::Layout;

pub use compare::QpComparison;
pub use report::{
    ConvergenceTest, FailureKind, KktResidual, NextCall, Plan, SolveReport, SolveStats, SolveStatus,
};
pub use settings::{
    Convexity, HessianOptions, Mode, QpPath, SqpSettings, SqpSettingsError, StepCorrection,
    UnknownQpPath, BOUND_CURVATURE_ESCALATIONS, CONTROLLER_QP_TOL, PROXIMAL_ESCALATIONS,
};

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
    /// `qp` is not this iteration's: the condensed path took the step without it (a real-time
    /// iteration needs the sparse QP only when the condensed one fails).
    qp_stale: bool,
    /// Scale of each QP row (see [`SqpSettings::scale_qp`]), fixed when the structure is
    /// recorded.
    row_scale: Vec<f64>,
    /// The QP as handed to the backend when it is scaled.
    scaled: Option<QpData>,
    backend_ready: bool,
    /// The condensed path ([`SqpSettings::condensed`]), made at its first QP.
    condensed: Option<CondensedQp>,
    /// Last plan (primal) and dynamics multipliers, for the shifted warm start.
    w: Option<Vec<f64>>,
    lam: Vec<f64>,
    guess: Option<Guess>,
    /// The next call solves the same sample again: warm start from the last plan unshifted.
    same_sample: bool,
    calls: usize,
    fallbacks: usize,
    /// QPs the condensed path did not solve (sent to the sparse backend), over every call.
    qp_fallbacks: usize,
    /// This solve's QPs go without the curvature: one was not convex with it as it is
    /// ([`Convexity::Condensed`]), even with the bound curvature raised.
    curvature_dropped: bool,
    /// Times this solve raised the bound curvature ([`HessianOptions::bound_curvature`]).
    bound_escalations: u32,
    /// The proximal curvature of this solve's QPs ([`HessianOptions::proximal_curvature`]).
    proximal: f64,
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
    /// A solver on the clarabel backend at the tolerance `settings.qp_tol` and iteration limit
    /// `settings.qp_max_iter`.
    ///
    /// # Errors
    /// A setting outside its range ([`SqpSettings::validate`]).
    pub fn new(ocp: Ocp<D, O>, settings: SqpSettings) -> Result<Self, SqpSettingsError> {
        let backend = ClarabelQp::with_limits(settings.qp_tol, settings.qp_max_iter);
        Self::with_backend(ocp, settings, backend)
    }
}

impl<D: DiscreteDynamics, O: Objective, S: QpSolver> Sqp<D, O, S> {
    /// A solver on any QP backend.
    ///
    /// # Errors
    /// A setting outside its range ([`SqpSettings::validate`]).
    pub fn with_backend(
        ocp: Ocp<D, O>,
        settings: SqpSettings,
        backend: S,
    ) -> Result<Self, SqpSettingsError> {
        settings.validate()?;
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
        Ok(Self {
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
            qp_stale: false,
            row_scale: Vec::new(),
            scaled: None,
            backend_ready: false,
            condensed: None,
            w: None,
            lam: vec![0.0; n * nx],
            guess: None,
            same_sample: false,
            calls: 0,
            fallbacks: 0,
            qp_fallbacks: 0,
            curvature_dropped: false,
            bound_escalations: 0,
            proximal: 0.0,
        })
    }

    /// The problem.
    pub fn ocp(&self) -> &Ocp<D, O> {
        &self.ocp
    }
    /// The settings.
    pub fn settings(&self) -> &SqpSettings {
        &self.settings
    }
    /// Changes the settings (e.g. the mode) between calls (the QP tolerance and iteration
    /// limit of a backend already made stay as they were).
    ///
    /// # Errors
    /// A setting outside its range ([`SqpSettings::validate`]); the settings are then unchanged.
    pub fn set_settings(&mut self, settings: SqpSettings) -> Result<(), SqpSettingsError> {
        settings.validate()?;
        self.settings = settings;
        Ok(())
    }
    /// Number of solve calls so far.
    pub fn calls(&self) -> usize {
        self.calls
    }
    /// Number of calls that fell back to the shifted previous plan.
    pub fn fallbacks(&self) -> usize {
        self.fallbacks
    }
    /// Number of QPs over every call so far that the condensed path ([`QpPath::Condensed`]) did
    /// not solve and sent to the sparse backend (each call's own in
    /// [`SolveStats::qp_fallbacks`]).
    pub fn qp_fallbacks(&self) -> usize {
        self.qp_fallbacks
    }
    /// The sparse QP of the last iteration that assembled it (for diagnostics and tests; a
    /// real-time iteration on the condensed path assembles it only when its condensed QP fails).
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
        if let Some(c) = self.condensed.as_mut() {
            c.reset();
        }
        self.w = None;
        self.lam.iter_mut().for_each(|l| *l = 0.0);
    }

    /// Solves the problem for one sample. Errors only on malformed input; a failed solve returns
    /// `Ok` with [`SolveStatus::Fallback`] and the shifted previous plan.
    pub fn solve(&mut self, input: &StageInput) -> Result<SolveReport, ProblemError> {
        self.solve_observed(input, None)
    }

    /// [`Sqp::solve`], with every QP of the condensed path also solved by the sparse backend
    /// and the pair handed to `observer` (the step taken is the condensed one).
    fn solve_observed(
        &mut self,
        input: &StageInput,
        mut observer: Option<&mut Observer>,
    ) -> Result<SolveReport, ProblemError> {
        input.validate(&self.ocp)?;
        let start = Instant::now();
        self.calls += 1;
        self.curvature_dropped = false;
        self.bound_escalations = 0;
        self.proximal = 0.0;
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
        // The start point's linearization, made before the loop so that its merit reads the
        // stages' F(x_k, u_k) from it rather than simulating them again.
        let t_lin = Instant::now();
        let mut first_lin = self.linearize(&w, input, &lam);
        stats.linearize_time += t_lin.elapsed().as_secs_f64();
        // The merit's parts at the iterate, kept with it (one simulation of the stages per point).
        let mut parts = match &first_lin {
            Some(lin) => self.merit_parts_linearized(&w, input, &lin.f),
            None => self.merit_parts(&w, input),
        };
        let mut merit = parts.merit(mu);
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
        // The multipliers of the last QP's rows, for the KKT test at the next iterate.
        let mut qp_y: Option<Vec<f64>> = None;
        for iteration in 0..iterations {
            let t_lin = Instant::now();
            let lin = match first_lin.take() {
                Some(lin) => Some(lin),
                None if iteration == 0 => None,
                None => {
                    self.relax_proximal();
                    self.linearize(&w, input, &lam)
                }
            };
            let Some(mut lin) = lin else {
                status = SolveStatus::Fallback(FailureKind::NonFinite);
                break;
            };
            // The sparse QP: for the sparse path, the KKT test, an observer and the first
            // iteration ever (its structure); otherwise only if the condensed QP fails.
            let sparse_needed = self.settings.qp_path != QpPath::Condensed
                || self.qp.is_none()
                || mode == Mode::Converged
                || observer.is_some();
            if sparse_needed {
                self.assemble(&w, input, &lin);
            } else {
                self.qp_stale = true;
            }
            stats.linearize_time += t_lin.elapsed().as_secs_f64();
            // The KKT test at the new iterate, on its linearization, before its QP.
            if let (Mode::Converged, Some(y)) = (mode, qp_y.as_deref()) {
                stats.kkt = self.kkt_residual(y);
                if stats.kkt.is_some_and(|k| self.kkt_holds(&k)) {
                    status = SolveStatus::Converged;
                    stats.converged_by = Some(ConvergenceTest::Kkt);
                    break;
                }
            }
            // The first QP of a new sample warm starts from the last sample's working set.
            let new_sample = iteration == 0 && !same_sample;
            // (`lin` becomes the linearization the QP was solved with.)
            let sol = match self.solve_step_qp(
                &w,
                input,
                &mut lin,
                new_sample,
                &mut stats,
                observer.as_deref_mut(),
            ) {
                Ok(s) => s,
                Err(e) => {
                    status = SolveStatus::Fallback(FailureKind::Backend(e.to_string()));
                    break;
                }
            };
            stats.sqp_iterations += 1;
            stats.qp_iterations += sol.iterations;
            if !sol.status.is_usable() {
                status = SolveStatus::Fallback(FailureKind::Qp(sol.status));
                break;
            }
            let d = &sol.x;
            let step = self.scaled_norm(d);
            stats.last_step = step;
            if !step.is_finite() {
                status = SolveStatus::Fallback(FailureKind::NonFinite);
                break;
            }
            // Exact-penalty parameter above the largest multiplier (of the scaled rows).
            let ymax = self.largest_multiplier(input, &sol.y);
            if mu < 1.1 * ymax {
                mu = 2.0 * ymax;
                merit = parts.merit(mu);
            }
            let infeas = parts.infeasibility();
            let qd: f64 = self
                .qp_gradient(&lin)
                .iter()
                .zip(d)
                .map(|(a, b)| a * b)
                .sum();
            let slope = qd - mu * infeas;
            let small = self.step_is_small(step, &w);
            let search = line_search::Search {
                w: &w,
                d,
                lin: &lin,
                mu,
                merit,
                slope,
            };
            match self.line_search(&search, input, &mut stats) {
                Some(accepted) => {
                    stats.merit_steps.push((merit, accepted.merit));
                    w = accepted.w;
                    merit = accepted.merit;
                    parts = accepted.parts;
                    let (nl, ny) = (lam.len(), self.layout.nx);
                    for (l, y) in lam.iter_mut().zip(&sol.y[ny..ny + nl]) {
                        *l += accepted.alpha * (y - *l);
                    }
                    stats.step_lengths.push(accepted.alpha);
                }
                None => {
                    stats.merit_steps.push((merit, merit));
                    stats.step_lengths.push(0.0);
                    if mode == Mode::Converged {
                        // The KKT test at this point with this QP's multipliers.
                        let kkt = self.kkt_residual(&sol.y);
                        stats.kkt = kkt.or(stats.kkt);
                        (status, stats.converged_by) =
                            self.rejected_step_status(kkt.as_ref(), small, slope, merit, infeas);
                        break;
                    }
                }
            }
            if mode == Mode::Converged && self.converged(small, parts.infeasibility()) {
                status = SolveStatus::Converged;
                stats.converged_by = Some(ConvergenceTest::Step);
                break;
            }
            qp_y = Some(sol.y);
        }
        let w_out = if let SolveStatus::Fallback(_) = status {
            self.fallbacks += 1;
            // The shifted previous plan, re-simulated from the measurement so it is consistent.
            lam = self.shifted_multipliers();
            let w_fb = self.simulate_from(&fallback_w, input);
            parts = self.merit_parts(&w_fb, input);
            merit = parts.merit(mu);
            if let Some(c) = self.condensed.as_mut() {
                c.reset();
            }
            w_fb
        } else {
            w
        };
        stats.merit = (merit_start, merit);
        let plan = self.plan_with(&w_out, &parts);
        self.w = Some(w_out);
        self.lam = lam;
        stats.total_time = start.elapsed().as_secs_f64();
        Ok(SolveReport {
            status,
            plan,
            stats,
        })
    }
}

/// Solves one call of `ocp` (data `input`, starting from `start` or the engine's cold guess) to
/// the end with `settings` on the condensed path, every QP also solved by the sparse backend,
/// and returns the figures of the pairs.
pub fn compare_qp_paths<D: DiscreteDynamics, O: Objective>(
    ocp: Ocp<D, O>,
    settings: SqpSettings,
    input: &StageInput,
    start: Option<&Plan>,
) -> Result<QpComparison, ProblemError> {
    let mut sqp = Sqp::new(
        ocp,
        SqpSettings {
            qp_path: QpPath::Condensed,
            ..settings
        },
    )?;
    if let Some(p) = start {
        sqp.set_initial_point(p)?;
    }
    let mut observer = Observer::new(
        sqp.w_scale.clone(),
        (0..=sqp.ocp.horizon)
            .flat_map(|_| sqp.ocp.x_scale.iter().copied())
            .collect(),
        settings.qp_tol.min(ORACLE_QP_TOL),
    );
    let report = sqp.solve_observed(input, Some(&mut observer))?;
    Ok(observer.finish(&report))
}

#[cfg(test)]
mod condensed_tests;
#[cfg(test)]
mod tests;
