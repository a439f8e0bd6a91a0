//! The QP of one SQP iteration: on the condensed path ([`super::condensed`]) when it is on,
//! on the sparse backend otherwise or when the condensed path fails (counted).

use super::compare::Observer;
use super::condensed::{CondensedFailure, CondensedQp, QpStart, Shape, StageData};
use super::linearize::Linearization;
use super::settings::{BOUND_CURVATURE_ESCALATIONS, PROXIMAL_ESCALATIONS};
use super::{QpPath, Sqp};
use crate::problem::{DiscreteDynamics, Objective, StageInput};
use crate::qp::{QpError, QpSolution, QpSolver};

impl<D: DiscreteDynamics, O: Objective, S: QpSolver> Sqp<D, O, S> {
    /// The QP of the iteration at `w` (linearization `lin`; its sparse QP assembled, or left for
    /// this to assemble if the condensed path fails): on the condensed path if it is on and
    /// solves it, otherwise (or after its failure, counted) on the sparse backend. A condensed
    /// QP that is not convex with the curvature as it is changes `lin` into the one it was
    /// solved with. With an `observer`, a QP the condensed path solves is solved by the sparse
    /// backend too and both are handed to it.
    pub(super) fn solve_step_qp(
        &mut self,
        w: &[f64],
        input: &StageInput,
        lin: &mut Linearization,
        new_sample: bool,
        stats: &mut super::SolveStats,
        observer: Option<&mut Observer>,
    ) -> Result<QpSolution, QpError> {
        if self.settings.qp_path == QpPath::Condensed {
            let start = std::time::Instant::now();
            let condensed = self.solve_condensed(w, input, lin, new_sample);
            let condensed_time = start.elapsed().as_secs_f64();
            stats.qp_time += condensed_time;
            match condensed {
                Ok(mut sol) => {
                    sol.solve_time = condensed_time;
                    match observer {
                        Some(obs) if !lin.sparse_convex(&self.stage_scales()) => {
                            obs.not_comparable()
                        }
                        Some(obs) => {
                            let start = std::time::Instant::now();
                            let sparse = self.solve_qp()?;
                            let sparse_time = start.elapsed().as_secs_f64();
                            let oracle = self.solve_qp_by(&mut obs.oracle).ok();
                            if let Some(qp) = self.qp.as_ref() {
                                obs.record(qp, &sol, &sparse, sparse_time, oracle);
                            }
                        }
                        None => {}
                    }
                    return Ok(sol);
                }
                Err(CondensedFailure::NotConvex) if lin.convex_hess.is_some() => {
                    // The curvature as it is made the QP non-convex: the QP again with more
                    // curvature on the inputs on their bounds, or without the curvature (its
                    // sparse form too, if it was assembled, for a fallback or observer); the
                    // solve's later iterations keep what worked. A compared solve (`observer`)
                    // goes without it at once: the sparse backend cannot solve a QP whose stage
                    // blocks hold a curvature only the condensed form makes convex.
                    stats.indefinite_qps += 1;
                    let first_proximal = self.settings.hessian.proximal_curvature;
                    let next = if observer.is_some() {
                        self.curvature_dropped = true;
                        lin.without_curvature()
                    } else if lin.has_bound_inputs()
                        && self.bound_escalations < BOUND_CURVATURE_ESCALATIONS
                    {
                        self.bound_escalations += 1;
                        lin.with_bound_curvature(self.bound_curvature())
                    } else if first_proximal > 0.0
                        && self.proximal < first_proximal * 10f64.powi(PROXIMAL_ESCALATIONS)
                    {
                        self.proximal = if self.proximal > 0.0 {
                            self.proximal * 10.0
                        } else {
                            first_proximal
                        };
                        lin.with_proximal(self.proximal, &self.inverse_squared_scales())
                    } else {
                        self.curvature_dropped = true;
                        lin.without_curvature()
                    };
                    *lin = next;
                    if !self.qp_stale {
                        self.assemble(w, input, lin);
                    }
                    return self.solve_step_qp(w, input, lin, new_sample, stats, observer);
                }
                Err(failure) => {
                    // The sparse backend needs each stage block convex: without the curvature
                    // as it is, for this QP and the rest of the solve.
                    if !lin.sparse_convex(&self.stage_scales()) {
                        *lin = lin.without_curvature();
                        self.curvature_dropped = true;
                        self.qp_stale = true;
                    }
                    if self.qp_stale {
                        self.assemble(w, input, lin);
                    }
                    stats.qp_fallbacks += 1;
                    self.qp_fallbacks += 1;
                    if let Some(obs) = observer {
                        obs.fallback(format!("{failure:?}"));
                    }
                }
            }
        }
        let start = std::time::Instant::now();
        let sol = self.solve_qp();
        stats.qp_time += start.elapsed().as_secs_f64();
        sol
    }

    /// The QP of the linearization `lin` at `w` on the condensed path (`shift`: the first QP of
    /// a new sample).
    fn solve_condensed(
        &mut self,
        w: &[f64],
        input: &StageInput,
        lin: &Linearization,
        shift: bool,
    ) -> Result<QpSolution, CondensedFailure> {
        let l = self.layout;
        let n = self.ocp.horizon;
        let mut rhs = Vec::new();
        let mut structure: Option<Vec<Vec<(usize, f64)>>> = self.condensed.is_none().then(Vec::new);
        self.for_each_linear_row(input, |row, b| {
            let lhs: f64 = row.iter().map(|&(c, a)| a * w[c]).sum();
            rhs.push(b - lhs);
            if let Some(s) = structure.as_mut() {
                s.push(row.to_vec());
            }
        });
        if let Some(structure) = structure {
            let shape = Shape {
                nx: l.nx,
                nu: l.nu,
                ns: l.ns,
                horizon: n,
            };
            let c = CondensedQp::new(
                shape,
                &structure,
                self.settings.qp_tol,
                self.settings.condensed_max_iter,
            )
            .map_err(CondensedFailure::Data)?;
            self.condensed = Some(c);
        }
        let data = StageData {
            jac: &lin.jac,
            defect: (0..n)
                .map(|k| {
                    lin.f[k]
                        .iter()
                        .zip(&w[l.ix(k + 1)..l.ix(k + 1) + l.nx])
                        .map(|(f, x)| f - x)
                        .collect()
                })
                .collect(),
            hess: &lin.hess,
            grad: &lin.grad,
            x0_step: input
                .x0
                .iter()
                .zip(&w[..l.nx])
                .map(|(a, b)| a - b)
                .collect(),
            slack_weight: self.ocp.constraints.slack_weight,
            convex: lin.convex_hess.is_none(),
        };
        let n_eq = (n + 1) * l.nx;
        let row_scale = &self.row_scale[n_eq..];
        let start = match (self.settings.condensed_warm_start, shift) {
            (false, _) => QpStart::Cold,
            (true, false) => QpStart::SameSample,
            (true, true) => QpStart::NewSample,
        };
        let mut sol = match self.condensed.as_mut() {
            Some(c) => c.solve(&data, &rhs, &self.w_scale, row_scale, start)?,
            None => return Err(CondensedFailure::Data("condensed QP not set up".into())),
        };
        // The sparse QP's objective when it is this iteration's (reports and comparisons; the
        // iteration itself does not read it).
        if let Some(qp) = self.qp.as_ref().filter(|_| !self.qp_stale) {
            sol.objective = qp.objective(&sol.x);
        }
        Ok(sol)
    }
}
