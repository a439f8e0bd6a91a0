//! The description of an optimal control problem, kept apart from any solver.
//!
//! An [`Ocp`] over a horizon of `N` steps is
//!
//! ```text
//! min  sum_{k=0}^{N-1} ( ||r_k(x_k,u_k,p_k)||^2 + e_k(x_k,u_k,p_k) )
//!        + ||r_N(x_N,p_N)||^2 + e_N(x_N,p_N) + rho * sum_{k=1}^{N} sum_j s_{k,j}
//! s.t. x_0 = x_hat                                       (measured state)
//!      x_{k+1} = F(x_k, u_k, p_k)                       (prediction model, eqs. 11b / 13b)
//!      u_min_k <= u_k <= u_max_k                          (input bounds, eqs. 11f / 13d)
//!      du_min - V_k <= u_k - u_{k-1} <= du_max + V_k      (rate limits, eqs. 11g / 13e)
//!      x_min - s_k <= x_k <= x_max + s_k,  s_k >= 0       (soft state bounds, eqs. 11h / 13f)
//! ```
//!
//! where `r` are least-squares residuals (Gauss-Newton Hessian), `e` general smooth (economic)
//! terms, `u_{-1}` the input applied last, and `V_k` the paper's bypass `|z(k) - z(k-1)| C_n`: when
//! an integer input switches at step `k` the caller sets [`StageInput::bypass_rate`]`[k]` and the
//! engine releases that step's rate limit by a constant large enough to make it inactive.
//! Rate limits and state bounds of the paper are hard; the engine keeps the rate limits hard and
//! makes the state bounds soft with an exact L1 penalty, so a disturbance that pushes a state out of
//! its band never makes the problem infeasible (a large enough `rho` keeps the bound exact whenever
//! it can be met).

use thiserror::Error;

use nalgebra::DMatrix;

use super::Scalar;
use crate::derivatives::{jacobian_of, VectorFn};

/// Errors in the description of a problem or in the data of one solve call (caller bugs: a failed
/// *solve* is not an error, see [`super::SolveReport`]).
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ProblemError {
    /// A vector has the wrong length.
    #[error("{what}: expected length {expected}, got {got}")]
    Dimension {
        /// Which vector.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// A numeric setting or datum is out of its domain.
    #[error("{what}: {why}")]
    Invalid {
        /// Which setting or datum.
        what: &'static str,
        /// What is wrong with it.
        why: String,
    },
    /// A setting of the SQP outside its range.
    #[error(transparent)]
    Settings(#[from] crate::sqp::SqpSettingsError),
}

fn check_len(what: &'static str, expected: usize, got: usize) -> Result<(), ProblemError> {
    if expected == got {
        Ok(())
    } else {
        Err(ProblemError::Dimension {
            what,
            expected,
            got,
        })
    }
}

pub(crate) fn invalid(what: &'static str, why: impl Into<String>) -> ProblemError {
    ProblemError::Invalid {
        what,
        why: why.into(),
    }
}

/// The first of `indices` that is not below `n` or repeats an earlier one.
pub fn bad_index(indices: impl IntoIterator<Item = usize>, n: usize) -> Option<usize> {
    let mut seen = vec![false; n];
    indices
        .into_iter()
        .find(|&i| i >= n || std::mem::replace(&mut seen[i], true))
}

/// A continuous-time model `dx/dt = f(x, u, p)`, written once for every [`Scalar`].
pub trait ContinuousDynamics: Send + Sync {
    /// Number of states.
    fn nx(&self) -> usize;
    /// Number of decision inputs.
    fn nu(&self) -> usize;
    /// Number of parameters (forecasts, held inputs of other agents, ...).
    fn np(&self) -> usize;
    /// Writes `f(x, u, p)` (state units per second) into `dx`.
    fn rhs<T: Scalar>(&self, x: &[T], u: &[T], p: &[f64], dx: &mut [T]);
    /// The structural sparsity of `df/d[x; u]`, if known: for each state, the columns
    /// (`0..nx` states, `nx..nx + nu` inputs) its derivative may depend on at any point and
    /// parameters (a superset of the non-zeros). [`Rk4`](crate::Rk4) then finds its sensitivities from
    /// compressed Jacobians of `f` ([`crate::derivatives::Compression`]). `None`: dense.
    fn jacobian_pattern(&self) -> Option<Vec<Vec<usize>>> {
        None
    }
}

/// A discrete-time prediction model `x_{k+1} = F(x_k, u_k, p_k)`, written once for every [`Scalar`]
/// so that exact sensitivities come from forward-mode AD through it.
pub trait DiscreteDynamics: Send + Sync {
    /// Number of states.
    fn nx(&self) -> usize;
    /// Number of decision inputs.
    fn nu(&self) -> usize;
    /// Number of parameters per stage.
    fn np(&self) -> usize;
    /// Writes `F(x, u, p)` into `x_next`.
    fn step<T: Scalar>(&self, x: &[T], u: &[T], p: &[f64], x_next: &mut [T]);
    /// Writes `F(x, u, p)` into `value` and `[dF/dx dF/du]` (`nx x (nx + nu)`) into `jac`.
    /// Default: forward-mode AD through [`DiscreteDynamics::step`]
    /// ([`forward_step_jacobian`]).
    fn step_jacobian(
        &self,
        x: &[f64],
        u: &[f64],
        p: &[f64],
        value: &mut [f64],
        jac: &mut DMatrix<f64>,
    ) where
        Self: Sized,
    {
        forward_step_jacobian(self, x, u, p, value, jac);
    }
}

/// `F(x, u; p)` into `value` and `[dF/dx dF/du]` into `jac` by [`jacobian_of`] through the
/// whole step (the default [`DiscreteDynamics::step_jacobian`]).
pub fn forward_step_jacobian<D: DiscreteDynamics>(
    dynm: &D,
    x: &[f64],
    u: &[f64],
    p: &[f64],
    value: &mut [f64],
    jac: &mut DMatrix<f64>,
) {
    let v: Vec<f64> = x.iter().chain(u).copied().collect();
    let step = StepOf {
        dynm,
        p,
        nx: x.len(),
    };
    jacobian_of(&v, x.len(), &step, value, jac);
}

/// One stage's discrete dynamics `F(x, u; p)` as a function of `v = [x; u]`.
pub struct StepOf<'a, D> {
    /// The dynamics.
    pub dynm: &'a D,
    /// The stage's parameters.
    pub p: &'a [f64],
    /// Number of states (`v[..nx]` is `x`).
    pub nx: usize,
}

impl<D: DiscreteDynamics> VectorFn for StepOf<'_, D> {
    fn eval<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        self.dynm.step(&v[..self.nx], &v[self.nx..], self.p, out);
    }
}

/// Stage and terminal costs: `||r||^2` of least-squares residuals (their Hessian is approximated
/// by Gauss-Newton, `2 J^T J`) plus general smooth terms `e` (their exact Hessian is used, made
/// positive semidefinite by eigenvalue clipping). Weights are folded into the residuals
/// (`r = sqrt(alpha) (y - y_ref)`). Stage `k` runs over `0..N`; the terminal terms see `p_N`.
pub trait Objective: Send + Sync {
    /// Number of least-squares residuals of every stage.
    fn n_residuals(&self) -> usize {
        0
    }
    /// Writes the residuals of stage `k` into `r` (length [`Self::n_residuals`]).
    fn residuals<T: Scalar>(&self, _k: usize, _x: &[T], _u: &[T], _p: &[f64], _r: &mut [T]) {}
    /// Whether [`Self::economic`] is non-zero (skips its derivatives when not).
    fn has_economic(&self) -> bool {
        true
    }
    /// General smooth stage term `e_k(x, u, p)` (e.g. the negative profit of eq. 10c).
    fn economic<T: Scalar>(&self, _k: usize, _x: &[T], _u: &[T], _p: &[f64]) -> T {
        T::zero()
    }
    /// The residuals of stage `k` (into `r`) and its economic term (zero when
    /// [`Self::has_economic`] is false) together: the engine evaluates a stage's costs through
    /// here, so an objective whose two parts share an evaluation (a plant's output) can do it
    /// once. Must equal [`Self::residuals`] and [`Self::economic`]; the default calls them.
    fn stage_terms<T: Scalar>(&self, k: usize, x: &[T], u: &[T], p: &[f64], r: &mut [T]) -> T {
        self.residuals(k, x, u, p, r);
        if self.has_economic() {
            self.economic(k, x, u, p)
        } else {
            T::zero()
        }
    }
    /// Number of terminal least-squares residuals.
    fn n_terminal_residuals(&self) -> usize {
        0
    }
    /// Writes the terminal residuals into `r`.
    fn terminal_residuals<T: Scalar>(&self, _x: &[T], _p: &[f64], _r: &mut [T]) {}
    /// General smooth terminal term.
    fn terminal_economic<T: Scalar>(&self, _x: &[T], _p: &[f64]) -> T {
        T::zero()
    }
}

/// A soft bound on one state, imposed at stages `1..=N` (the initial state is measured).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateBound {
    /// Index of the state.
    pub index: usize,
    /// Lower bound (`-inf` for none).
    pub min: f64,
    /// Upper bound (`+inf` for none).
    pub max: f64,
}

/// Limits on `u_k - u_{k-1}` of one input (units of the input per sample).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateLimit {
    /// Index of the input.
    pub index: usize,
    /// Most negative change per sample (`du_min <= 0`).
    pub min: f64,
    /// Largest change per sample (`du_max >= 0`).
    pub max: f64,
}

/// Constraints of the problem whose *structure* is fixed when the solver is built; the bound
/// values of each solve can be overridden per stage in [`StageInput`].
#[derive(Debug, Clone, PartialEq)]
pub struct Constraints {
    /// Nominal lower input bounds (finite), one per input.
    pub u_min: Vec<f64>,
    /// Nominal upper input bounds (finite), one per input.
    pub u_max: Vec<f64>,
    /// Rate limits of the inputs that have one.
    pub rate_limits: Vec<RateLimit>,
    /// Soft state bounds.
    pub state_bounds: Vec<StateBound>,
    /// Exact L1 penalty weight `rho` per unit of state-bound violation per stage.
    pub slack_weight: f64,
}

impl Constraints {
    /// Input bounds only: no rate limits, no state bounds.
    pub fn boxes(u_min: Vec<f64>, u_max: Vec<f64>) -> Self {
        Self {
            u_min,
            u_max,
            rate_limits: Vec::new(),
            state_bounds: Vec::new(),
            slack_weight: 1e3,
        }
    }
}

/// An optimal control problem: prediction model, objective, horizon and constraints.
#[derive(Debug, Clone)]
pub struct Ocp<D, O> {
    /// The prediction model.
    pub dynamics: D,
    /// The stage and terminal costs.
    pub objective: O,
    /// Number of steps `N`.
    pub horizon: usize,
    /// Input bounds, rate limits, soft state bounds.
    pub constraints: Constraints,
    /// Typical magnitude of each state (all `1` unless set by [`Self::with_scaling`]).
    pub x_scale: Vec<f64>,
    /// Typical magnitude of each input.
    pub u_scale: Vec<f64>,
}

impl<D: DiscreteDynamics, O: Objective> Ocp<D, O> {
    /// Checks the description for consistency.
    pub fn new(
        dynamics: D,
        objective: O,
        horizon: usize,
        constraints: Constraints,
    ) -> Result<Self, ProblemError> {
        let (nx, nu) = (dynamics.nx(), dynamics.nu());
        if horizon == 0 {
            return Err(invalid("horizon", "must be at least 1"));
        }
        if nx == 0 || nu == 0 {
            return Err(invalid(
                "dimensions",
                "need at least one state and one input",
            ));
        }
        let c = &constraints;
        check_len("u_min", nu, c.u_min.len())?;
        check_len("u_max", nu, c.u_max.len())?;
        for i in 0..nu {
            if !(c.u_min[i].is_finite() && c.u_max[i].is_finite() && c.u_min[i] <= c.u_max[i]) {
                return Err(invalid(
                    "input bounds",
                    format!(
                        "input {i}: need finite u_min <= u_max, got {} and {}",
                        c.u_min[i], c.u_max[i]
                    ),
                ));
            }
        }
        if let Some(i) = bad_index(c.rate_limits.iter().map(|r| r.index), nu) {
            return Err(invalid(
                "rate limit",
                format!("input index {i} out of range or repeated"),
            ));
        }
        for r in &c.rate_limits {
            if !(r.min <= 0.0 && r.max >= 0.0 && r.min.is_finite() && r.max.is_finite()) {
                return Err(invalid(
                    "rate limit",
                    format!("input {}: need finite min <= 0 <= max", r.index),
                ));
            }
        }
        if let Some(i) = bad_index(c.state_bounds.iter().map(|b| b.index), nx) {
            return Err(invalid(
                "state bound",
                format!("state index {i} out of range or repeated"),
            ));
        }
        for b in &c.state_bounds {
            if b.min.is_nan()
                || b.max.is_nan()
                || b.min > b.max
                || (b.min == f64::NEG_INFINITY && b.max == f64::INFINITY)
            {
                return Err(invalid(
                    "state bound",
                    format!("state {}: need min <= max, one of them finite", b.index),
                ));
            }
        }
        if !(c.slack_weight.is_finite() && c.slack_weight > 0.0) {
            return Err(invalid("slack_weight", "must be positive and finite"));
        }
        Ok(Self {
            dynamics,
            objective,
            horizon,
            constraints,
            x_scale: vec![1.0; nx],
            u_scale: vec![1.0; nu],
        })
    }

    /// The problem with typical magnitudes of its states and inputs. The solver measures
    /// constraint violations, the exact penalty's multipliers and its step in these units, so
    /// that variables of very different sizes (a cold-tank heat content of 1e5 J/K beside a
    /// state of charge of 0.5) weigh alike in its line search and convergence tests. The
    /// optimum itself does not depend on them.
    pub fn with_scaling(mut self, x: Vec<f64>, u: Vec<f64>) -> Result<Self, ProblemError> {
        check_len("x_scale", self.nx(), x.len())?;
        check_len("u_scale", self.nu(), u.len())?;
        if let Some(v) = x.iter().chain(&u).find(|v| !(v.is_finite() && **v > 0.0)) {
            return Err(invalid(
                "scaling",
                format!("typical magnitudes must be positive and finite, got {v}"),
            ));
        }
        self.x_scale = x;
        self.u_scale = u;
        Ok(self)
    }

    /// Number of states.
    pub fn nx(&self) -> usize {
        self.dynamics.nx()
    }
    /// Number of inputs.
    pub fn nu(&self) -> usize {
        self.dynamics.nu()
    }
    /// Number of parameters per stage.
    pub fn np(&self) -> usize {
        self.dynamics.np()
    }
}

/// The data of one solve call: measurement, last input, parameters and per-stage overrides.
#[derive(Debug, Clone, PartialEq)]
pub struct StageInput {
    /// Measured (or estimated) state `x_hat` at the current sample.
    pub x0: Vec<f64>,
    /// The input applied over the previous sample, `u_{-1}` of the first rate limit.
    pub u_prev: Vec<f64>,
    /// Parameters of stages `0..=N` (`N + 1` vectors of length `np`): disturbance forecasts,
    /// references, prices, other agents' trajectories.
    pub params: Vec<Vec<f64>>,
    /// Per-stage input bounds `0..N` (e.g. `z_r u_min` of eq. 11f); `None` keeps the nominal ones.
    pub u_min: Option<Vec<Vec<f64>>>,
    /// Per-stage upper input bounds, as [`Self::u_min`].
    pub u_max: Option<Vec<Vec<f64>>>,
    /// `bypass_rate[k]` releases the rate limit on `u_k - u_{k-1}` (the paper's `V_r`, set when an
    /// integer input switches at step `k`); `N` entries.
    pub bypass_rate: Vec<bool>,
    /// Per-stage state bounds for stages `1..=N` (`N` vectors, one `(min, max)` per entry of
    /// [`Constraints::state_bounds`]); `None` keeps the nominal ones. Infinite sides must stay
    /// infinite and finite ones finite (the structure of the QP is fixed).
    pub x_bounds: Option<Vec<Vec<(f64, f64)>>>,
}

impl StageInput {
    /// Input with nominal bounds and no bypass.
    pub fn new(x0: Vec<f64>, u_prev: Vec<f64>, params: Vec<Vec<f64>>) -> Self {
        let n = params.len().saturating_sub(1);
        Self {
            x0,
            u_prev,
            params,
            u_min: None,
            u_max: None,
            bypass_rate: vec![false; n],
            x_bounds: None,
        }
    }

    /// Checks the lengths against a problem.
    pub fn validate<D: DiscreteDynamics, O: Objective>(
        &self,
        ocp: &Ocp<D, O>,
    ) -> Result<(), ProblemError> {
        let (nx, nu, np, n) = (ocp.nx(), ocp.nu(), ocp.np(), ocp.horizon);
        check_len("x0", nx, self.x0.len())?;
        check_len("u_prev", nu, self.u_prev.len())?;
        check_len("params (stages 0..=N)", n + 1, self.params.len())?;
        for p in &self.params {
            check_len("params of a stage", np, p.len())?;
        }
        check_len("bypass_rate", n, self.bypass_rate.len())?;
        if self.x0.iter().chain(&self.u_prev).any(|v| !v.is_finite()) {
            return Err(invalid("x0 / u_prev", "must be finite"));
        }
        for (what, b) in [("u_min", &self.u_min), ("u_max", &self.u_max)] {
            if let Some(b) = b {
                check_len(what, n, b.len())?;
                for s in b {
                    check_len(what, nu, s.len())?;
                    if s.iter().any(|v| !v.is_finite()) {
                        return Err(invalid(what, "must be finite"));
                    }
                }
            }
        }
        for k in 0..n {
            let (lo, hi) = (self.u_lo(ocp, k), self.u_hi(ocp, k));
            if lo.iter().zip(hi).any(|(l, h)| l > h) {
                return Err(invalid(
                    "input bounds",
                    format!("u_min > u_max at stage {k}"),
                ));
            }
        }
        if let Some(xb) = &self.x_bounds {
            let sb = &ocp.constraints.state_bounds;
            check_len("x_bounds (stages 1..=N)", n, xb.len())?;
            for s in xb {
                check_len("x_bounds of a stage", sb.len(), s.len())?;
                for (b, &(lo, hi)) in sb.iter().zip(s) {
                    if lo.is_finite() != b.min.is_finite()
                        || hi.is_finite() != b.max.is_finite()
                        || lo > hi
                    {
                        return Err(invalid(
                            "x_bounds",
                            format!(
                                "state {}: finiteness must match the nominal bound and min <= max",
                                b.index
                            ),
                        ));
                    }
                }
            }
        }
        Ok(())
    }

    /// Lower input bounds of stage `k`: this call's, else the problem's.
    pub fn u_lo<'a, D: DiscreteDynamics, O: Objective>(
        &'a self,
        ocp: &'a Ocp<D, O>,
        k: usize,
    ) -> &'a [f64] {
        self.u_min
            .as_ref()
            .map_or(&ocp.constraints.u_min[..], |b| &b[k][..])
    }

    /// Upper input bounds of stage `k`: this call's, else the problem's.
    pub fn u_hi<'a, D: DiscreteDynamics, O: Objective>(
        &'a self,
        ocp: &'a Ocp<D, O>,
        k: usize,
    ) -> &'a [f64] {
        self.u_max
            .as_ref()
            .map_or(&ocp.constraints.u_max[..], |b| &b[k][..])
    }

    /// Bounds of state-bound entry `j` at stage `k` in `1..=N`.
    pub fn x_bound<D: DiscreteDynamics, O: Objective>(
        &self,
        ocp: &Ocp<D, O>,
        k: usize,
        j: usize,
    ) -> (f64, f64) {
        match &self.x_bounds {
            Some(xb) => xb[k - 1][j],
            None => {
                let b = &ocp.constraints.state_bounds[j];
                (b.min, b.max)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Rk4;

    /// dx/dt = a x + b u: RK4 of a linear system equals the 4th-order Taylor polynomial of exp(a h).
    struct Linear {
        a: f64,
        b: f64,
    }
    impl ContinuousDynamics for Linear {
        fn nx(&self) -> usize {
            1
        }
        fn nu(&self) -> usize {
            1
        }
        fn np(&self) -> usize {
            0
        }
        fn rhs<T: Scalar>(&self, x: &[T], u: &[T], _p: &[f64], dx: &mut [T]) {
            dx[0] = x[0] * self.a + u[0] * self.b;
        }
    }

    #[test]
    fn rk4_matches_taylor_polynomial_and_converges_to_exact() {
        let (a, b, dt) = (-0.7, 2.0, 0.5);
        let rk = Rk4::new(Linear { a, b }, dt, 1).unwrap();
        let mut xn = [0.0];
        rk.step(&[1.0], &[0.0], &[], &mut xn);
        let ah = a * dt;
        let taylor = 1.0 + ah + ah * ah / 2.0 + ah.powi(3) / 6.0 + ah.powi(4) / 24.0;
        assert!((xn[0] - taylor).abs() < 1e-15, "{} vs {taylor}", xn[0]);
        // With substeps the error against exp(a dt) shrinks like h^4.
        let exact = (a * dt).exp() + b / a * ((a * dt).exp() - 1.0) * 0.3;
        let err = |m| {
            let rk = Rk4::new(Linear { a, b }, dt, m).unwrap();
            let mut xn = [0.0];
            rk.step(&[1.0], &[0.3], &[], &mut xn);
            (xn[0] - exact).abs()
        };
        let (e2, e4) = (err(2), err(4));
        assert!(
            e4 > 0.0 && (e2 / e4) > 14.0 && (e2 / e4) < 18.0,
            "ratio {}",
            e2 / e4
        );
    }

    #[test]
    fn rejects_bad_descriptions() {
        assert!(Rk4::new(Linear { a: 1.0, b: 1.0 }, 0.0, 1).is_err());
        assert!(Rk4::new(Linear { a: 1.0, b: 1.0 }, 1.0, 0).is_err());
        struct NoCost;
        impl Objective for NoCost {}
        let rk = || Rk4::new(Linear { a: 1.0, b: 1.0 }, 1.0, 1).unwrap();
        let bad_u = Constraints::boxes(vec![1.0], vec![0.0]);
        assert!(Ocp::new(rk(), NoCost, 3, bad_u).is_err());
        let mut c = Constraints::boxes(vec![0.0], vec![1.0]);
        c.state_bounds.push(StateBound {
            index: 1,
            min: 0.0,
            max: 1.0,
        });
        assert!(Ocp::new(rk(), NoCost, 3, c).is_err());
        let ocp = Ocp::new(rk(), NoCost, 3, Constraints::boxes(vec![0.0], vec![1.0])).unwrap();
        let mut input = StageInput::new(vec![0.0], vec![0.0], vec![vec![]; 4]);
        assert!(input.validate(&ocp).is_ok());
        input.params.pop();
        assert!(matches!(
            input.validate(&ocp),
            Err(ProblemError::Dimension { .. })
        ));
    }
}
