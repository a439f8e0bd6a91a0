//! The linearization of one SQP iteration: exact sensitivities of the dynamics (forward-mode AD
//! through the integrator), gradients and Hessian blocks of the costs.

use nalgebra::DMatrix;
use num_dual::HyperDual64;
use rayon::prelude::*;

use super::settings::{Convexity, QpPath};
use super::Sqp;
use crate::derivatives::{self, ScalarFn, VectorFn};
use crate::problem::{DiscreteDynamics, Objective, StageInput};
use crate::qp::QpSolver;
use crate::Scalar;

/// Derivatives of one linearization point.
#[derive(Clone)]
pub(super) struct Linearization {
    /// `F(x_k, u_k, p_k)`, per stage.
    pub f: Vec<Vec<f64>>,
    /// `[A_k B_k]`, per stage.
    pub jac: Vec<DMatrix<f64>>,
    /// Gradient of the stage cost w.r.t. `[x_k; u_k]`, and the terminal one w.r.t. `x_N`.
    pub grad: Vec<Vec<f64>>,
    /// Hessian blocks (stages and terminal).
    pub hess: Vec<DMatrix<f64>>,
    /// The Hessian blocks without the curvature of the economic terms and of the dynamics,
    /// when `hess` holds that curvature as it is ([`Convexity::Condensed`]): what a QP whose
    /// Hessian is not positive definite is solved with instead.
    pub convex_hess: Option<Vec<DMatrix<f64>>>,
    /// Per stage, the inputs on one of their bounds at the linearization point, as their
    /// index in `[x_k; u_k]` and `1 / s^2` (`s` the input's typical magnitude), when `hess`
    /// holds the curvature as it is ([`super::HessianOptions::bound_curvature`]).
    pub bound_inputs: Vec<Vec<(usize, f64)>>,
    /// The curvature per squared typical magnitude `hess` holds on those inputs.
    pub bound_curvature: f64,
    /// The proximal curvature per squared typical magnitude `hess` holds on every state and
    /// input ([`super::HessianOptions::proximal_curvature`]).
    pub proximal: f64,
}

impl Linearization {
    /// This linearization with the Hessian blocks without the curvature (itself if it holds
    /// none as it is).
    pub fn without_curvature(&self) -> Linearization {
        Linearization {
            f: self.f.clone(),
            jac: self.jac.clone(),
            grad: self.grad.clone(),
            hess: self
                .convex_hess
                .clone()
                .unwrap_or_else(|| self.hess.clone()),
            convex_hess: None,
            bound_inputs: Vec::new(),
            bound_curvature: 0.0,
            proximal: 0.0,
        }
    }

    /// Whether the sparse QP of this linearization is convex: its Hessian blocks hold no
    /// curvature as it is, or every block is positive definite in the typical magnitudes
    /// `scale` of `[x; u]` (the terminal block: of `x`), as the sparse backend sees it.
    pub fn sparse_convex(&self, scale: &[f64]) -> bool {
        self.convex_hess.is_none()
            || self.hess.iter().all(|h| {
                let scaled =
                    DMatrix::from_fn(h.nrows(), h.ncols(), |r, c| h[(r, c)] * scale[r] * scale[c]);
                nalgebra::Cholesky::new(scaled).is_some()
            })
    }

    /// Whether any input lies on a bound whose curvature [`Self::with_bound_curvature`] can
    /// raise.
    pub fn has_bound_inputs(&self) -> bool {
        self.bound_inputs.iter().any(|b| !b.is_empty())
    }

    /// This linearization with `curvature` per squared typical magnitude on the inputs on
    /// their bounds (in place of what it holds there).
    pub fn with_bound_curvature(&self, curvature: f64) -> Linearization {
        let mut next = self.clone();
        let extra = curvature - self.bound_curvature;
        for (h, inputs) in next.hess.iter_mut().zip(&self.bound_inputs) {
            for &(i, inv_s2) in inputs {
                h[(i, i)] += extra * inv_s2;
            }
        }
        next.bound_curvature = curvature;
        next
    }

    /// This linearization with `proximal` per squared typical magnitude on every state and
    /// input (in place of what it holds), `inv_s2` being `1 / s^2` of `[x; u]`.
    pub fn with_proximal(&self, proximal: f64, inv_s2: &[f64]) -> Linearization {
        let mut next = self.clone();
        add_proximal(&mut next.hess, proximal - self.proximal, inv_s2);
        next.proximal = proximal;
        next
    }
}

/// Adds `delta * inv_s2[i]` to the diagonal entry `i` of every block (the terminal one: its
/// states).
fn add_proximal(hess: &mut [DMatrix<f64>], delta: f64, inv_s2: &[f64]) {
    for h in hess {
        for (i, w) in inv_s2.iter().enumerate().take(h.nrows()) {
            h[(i, i)] += delta * w;
        }
    }
}

/// Stage `k` of an objective, as a function of `v = [x; u]`.
struct StageOf<'a, O> {
    obj: &'a O,
    k: usize,
    p: &'a [f64],
    nx: usize,
}

/// The stage's least-squares residuals, then its economic term ([`Objective::stage_terms`]).
struct StageTermsOf<'a, O>(StageOf<'a, O>);

impl<O: Objective> VectorFn for StageTermsOf<'_, O> {
    fn eval<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        let s = &self.0;
        let (r, e) = out.split_at_mut(out.len() - 1);
        e[0] = s.obj.stage_terms(s.k, &v[..s.nx], &v[s.nx..], s.p, r);
    }
}

/// The stage's economic term ([`Objective::economic`]).
struct EconomicOf<'a, O>(StageOf<'a, O>);

impl<O: Objective> ScalarFn for EconomicOf<'_, O> {
    fn eval<T: Scalar>(&self, v: &[T]) -> T {
        let s = &self.0;
        s.obj.economic(s.k, &v[..s.nx], &v[s.nx..], s.p)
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
pub(super) fn per_stage<T: Send>(
    parallel: bool,
    n: usize,
    f: impl Fn(usize) -> T + Sync + Send,
) -> Vec<T> {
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
    /// `hess` without the curvature, when it holds the curvature as it is.
    convex: Option<DMatrix<f64>>,
    /// The inputs on a bound that `hess` holds the bound curvature on (index, `1 / s^2`).
    bound_inputs: Vec<(usize, f64)>,
}

impl<D: DiscreteDynamics, O: Objective, S: QpSolver> Sqp<D, O, S> {
    /// Sensitivities, gradients and Hessian blocks at `w`; `None` if anything is non-finite.
    pub(super) fn linearize(
        &self,
        w: &[f64],
        input: &StageInput,
        lam: &[f64],
    ) -> Option<Linearization> {
        let l = self.layout;
        let (nx, m) = (l.nx, l.nx + l.nu);
        let n = self.ocp.horizon;
        let dynm = &self.ocp.dynamics;
        let obj = &self.ocp.objective;
        let hopt = self.settings.hessian;
        let nr = obj.n_residuals();
        // The curvature as it is (`Convexity::Condensed` on the condensed path, until a QP of
        // this solve was not convex with it; the sparse path cannot tell and goes without it),
        // or clipped per stage.
        let unclipped = hopt.convexity == Convexity::Condensed;
        let sparse_path = unclipped && self.settings.qp_path == QpPath::Sparse;
        let curvature_on = !(self.curvature_dropped || sparse_path);
        let ocp = &self.ocp;
        let dynamics_on = curvature_on && hopt.dynamics_exact;
        let u_scale = &ocp.u_scale[..];
        let bound_curvature = if unclipped && curvature_on {
            self.bound_curvature()
        } else {
            0.0
        };
        // The diagonal regularization of `[x; u]` (`HessianOptions::scaled_regularization`).
        let reg: Vec<f64> = self
            .ocp
            .x_scale
            .iter()
            .chain(&self.ocp.u_scale)
            .map(|s| {
                if hopt.scaled_regularization {
                    hopt.regularization / (s * s)
                } else {
                    hopt.regularization
                }
            })
            .collect();
        // The stages are independent (see `SqpSettings::parallel_stages`).
        let stages: Vec<StageLinearization> = per_stage(self.settings.parallel_stages, n, |k| {
            let v = &w[l.ix(k)..l.ix(k) + m];
            let p = &input.params[k];
            let mut fk = vec![0.0; nx];
            let mut jk = DMatrix::zeros(nx, m);
            dynm.step_jacobian(&v[..nx], &v[nx..], p, &mut fk, &mut jk);
            let mut g = vec![0.0; m];
            let mut h = DMatrix::zeros(m, m);
            let mut curvature = DMatrix::zeros(m, m);
            let mut need_curv = false;
            if nr > 0 || obj.has_economic() {
                // Residuals and economic term in one pass (one evaluation of what they share).
                let mut val = vec![0.0; nr + 1];
                let mut jac = DMatrix::zeros(nr + 1, m);
                let terms = StageTermsOf(StageOf { obj, k, p, nx });
                derivatives::jacobian_of(v, nr + 1, &terms, &mut val, &mut jac);
                if nr > 0 {
                    add_least_squares(&val[..nr], &jac.rows(0, nr).into_owned(), &mut g, &mut h);
                }
                if obj.has_economic() {
                    g.iter_mut()
                        .zip(jac.row(nr).iter())
                        .for_each(|(a, b)| *a += b);
                }
            }
            if curvature_on && obj.has_economic() && hopt.economic_exact {
                curvature += derivatives::hessian_of(v, &EconomicOf(StageOf { obj, k, p, nx }));
                need_curv = true;
            }
            if dynamics_on {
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
            // With the curvature as it is, the block without it is kept beside, and the inputs
            // on their bounds get the bound curvature.
            let mut convex = None;
            let mut bound_inputs = Vec::new();
            if need_curv {
                if unclipped {
                    convex = Some(h.clone());
                    if hopt.bound_curvature > 0.0 {
                        let (lo, hi) = (input.u_lo(ocp, k), input.u_hi(ocp, k));
                        bound_inputs = inputs_on_bounds(&v[nx..], lo, hi, u_scale, nx);
                        for &(i, inv_s2) in &bound_inputs {
                            curvature[(i, i)] += bound_curvature * inv_s2;
                        }
                    }
                } else {
                    derivatives::clip_eigenvalues(&mut curvature, hopt.eig_floor);
                }
                h += curvature;
            }
            for block in std::iter::once(&mut h).chain(convex.as_mut()) {
                for (i, r) in reg.iter().enumerate() {
                    block[(i, i)] += r;
                }
            }
            StageLinearization {
                f: fk,
                jac: jk,
                grad: g,
                hess: h,
                convex,
                bound_inputs,
            }
        });
        let mut lin = Linearization {
            f: Vec::with_capacity(n),
            jac: Vec::with_capacity(n),
            grad: Vec::with_capacity(n + 1),
            hess: Vec::with_capacity(n + 1),
            convex_hess: None,
            bound_inputs: Vec::with_capacity(n),
            bound_curvature,
            proximal: 0.0,
        };
        // The blocks without the curvature, if any stage holds it as it is.
        let mut convex: Option<Vec<DMatrix<f64>>> = stages
            .iter()
            .any(|st| st.convex.is_some())
            .then(|| Vec::with_capacity(n + 1));
        for st in stages {
            if let Some(c) = convex.as_mut() {
                c.push(st.convex.unwrap_or_else(|| st.hess.clone()));
            }
            lin.f.push(st.f);
            lin.jac.push(st.jac);
            lin.grad.push(st.grad);
            lin.hess.push(st.hess);
            lin.bound_inputs.push(st.bound_inputs);
        }
        // Terminal terms.
        let xn = &w[l.ix(n)..l.ix(n) + nx];
        let p = &input.params[n];
        let mut g = vec![0.0; nx];
        let mut h = DMatrix::zeros(nx, nx);
        let nrt = obj.n_terminal_residuals();
        if nrt > 0 {
            let mut r = vec![0.0; nrt];
            let mut jr = DMatrix::zeros(nrt, nx);
            derivatives::jacobian_of(xn, nrt, &TerminalResidualsOf { obj, p }, &mut r, &mut jr);
            add_least_squares(&r, &jr, &mut g, &mut h);
        }
        if add_gradient(xn, &TerminalEconomicOf { obj, p }, &mut g) && hopt.economic_exact {
            let mut c = derivatives::hessian(xn, |vd| obj.terminal_economic(vd, p));
            derivatives::clip_eigenvalues(&mut c, hopt.eig_floor);
            h += c;
        }
        for (i, r) in reg[..nx].iter().enumerate() {
            h[(i, i)] += r;
        }
        lin.grad.push(g);
        // The terminal curvature stays clipped: the convex blocks share it.
        if let Some(mut c) = convex {
            c.push(h.clone());
            lin.convex_hess = Some(c);
        }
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
        if finite && self.proximal > 0.0 && lin.convex_hess.is_some() {
            let inv_s2 = self.inverse_squared_scales();
            lin = lin.with_proximal(self.proximal, &inv_s2);
        }
        finite.then_some(lin)
    }

    /// The proximal curvature of the next linearization: a tenth of the last one, or none
    /// below the first of [`HessianOptions::proximal_curvature`] (as interior-point methods
    /// lower their inertia correction at each iterate: a proximal term kept for a whole solve
    /// makes its convergence linear).
    ///
    /// [`HessianOptions::proximal_curvature`]: super::HessianOptions::proximal_curvature
    pub(super) fn relax_proximal(&mut self) {
        let next = self.proximal / 10.0;
        self.proximal = if next >= self.settings.hessian.proximal_curvature {
            next
        } else {
            0.0
        };
    }

    /// `1 / s^2` of every state and input (`s` its typical magnitude).
    pub(super) fn inverse_squared_scales(&self) -> Vec<f64> {
        self.stage_scales().iter().map(|s| 1.0 / (s * s)).collect()
    }

    /// The typical magnitude of every state and input.
    pub(super) fn stage_scales(&self) -> Vec<f64> {
        self.ocp
            .x_scale
            .iter()
            .chain(&self.ocp.u_scale)
            .copied()
            .collect()
    }

    /// The bound curvature of this solve's QPs: none until a QP was not convex without it,
    /// then [`HessianOptions::bound_curvature`] times ten for each escalation after the first.
    ///
    /// [`HessianOptions::bound_curvature`]: super::HessianOptions::bound_curvature
    pub(super) fn bound_curvature(&self) -> f64 {
        match self.bound_escalations {
            0 => 0.0,
            e => self.settings.hessian.bound_curvature * 10f64.powi(e as i32 - 1),
        }
    }
}

/// The inputs `u` of a stage on one of their bounds `lo`, `hi`, to a millionth of their
/// typical magnitudes `scale`, as their index in `[x; u]` (`nx` states first) and `1 / s^2`.
fn inputs_on_bounds(
    u: &[f64],
    lo: &[f64],
    hi: &[f64],
    scale: &[f64],
    nx: usize,
) -> Vec<(usize, f64)> {
    u.iter()
        .zip(lo.iter().zip(hi))
        .zip(scale)
        .enumerate()
        .filter(|(_, ((&v, (&a, &b)), &s))| (v - a).min(b - v) <= 1e-6 * s)
        .map(|(i, (_, &s))| (nx + i, 1.0 / (s * s)))
        .collect()
}

/// Adds the gradient `2 J^T r` and the Gauss-Newton Hessian `2 J^T J` of `||r(v)||^2` from
/// the residuals `r` and their Jacobian `jr`.
fn add_least_squares(r: &[f64], jr: &DMatrix<f64>, g: &mut [f64], h: &mut DMatrix<f64>) {
    let gr = jr.transpose() * nalgebra::DVector::from_column_slice(r) * 2.0;
    g.iter_mut().zip(gr.iter()).for_each(|(a, b)| *a += b);
    *h += jr.transpose() * jr * 2.0;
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
