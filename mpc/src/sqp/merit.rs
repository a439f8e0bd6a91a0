//! The exact L1 merit of the line search and what it is made of: the objective, the dynamics
//! defects and linear violations in typical magnitudes, and the penalty's multiplier bound.

use super::linearize::per_stage;
use super::report::Plan;
use super::Sqp;
use crate::problem::{DiscreteDynamics, Objective, StageInput};
use crate::qp::QpSolver;

impl<D: DiscreteDynamics, O: Objective, S: QpSolver> Sqp<D, O, S> {
    /// Objective value at `w` (stage, terminal, slack penalty).
    pub(super) fn objective(&self, w: &[f64], input: &StageInput) -> f64 {
        let l = self.layout;
        let o = &self.ocp.objective;
        let n = self.ocp.horizon;
        // Summed in stage order (the result does not depend on threads).
        let stage_costs: Vec<f64> = per_stage(self.settings.parallel_stages, n, |k| {
            let (x, u) = (&w[l.ix(k)..l.ix(k) + l.nx], &w[l.iu(k)..l.iu(k) + l.nu]);
            let mut cost = 0.0;
            if o.n_residuals() > 0 || o.has_economic() {
                let mut r = vec![0.0; o.n_residuals()];
                let e = o.stage_terms(k, x, u, &input.params[k], &mut r);
                cost += r.iter().map(|v| v * v).sum::<f64>();
                if o.has_economic() {
                    cost += e;
                }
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
    pub(super) fn largest_multiplier(&self, input: &StageInput, y: &[f64]) -> f64 {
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
    pub(super) fn defect(&self, w: &[f64], input: &StageInput) -> f64 {
        let l = self.layout;
        let ocp = &self.ocp;
        self.defect_with(w, input, |k, xn| {
            ocp.dynamics.step(
                &w[l.ix(k)..l.ix(k) + l.nx],
                &w[l.iu(k)..l.iu(k) + l.nu],
                &input.params[k],
                xn,
            );
        })
    }

    /// [`Self::defect`] with `F(x_k, u_k, p_k)` of stage `k` written by `next(k, out)`.
    fn defect_with(
        &self,
        w: &[f64],
        input: &StageInput,
        next: impl Fn(usize, &mut [f64]) + Sync + Send,
    ) -> f64 {
        let l = self.layout;
        let xs = &self.ocp.x_scale;
        let mut sum: f64 = w[..l.nx]
            .iter()
            .zip(&input.x0)
            .zip(xs)
            .map(|((a, b), s)| (a - b).abs() / s)
            .sum();
        let stage_defects: Vec<f64> =
            per_stage(self.settings.parallel_stages, self.ocp.horizon, |k| {
                let mut xn = vec![0.0; l.nx];
                next(k, &mut xn);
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

    /// L1 violation of the linear rows (bounds, rate limits, soft bounds) at `w`, in typical
    /// magnitudes.
    fn linear_violation(&self, w: &[f64], input: &StageInput) -> f64 {
        let mut lin = 0.0;
        self.for_each_linear_row(input, |row, rhs| {
            let lhs: f64 = row.iter().map(|&(c, a)| a * w[c]).sum();
            lin += (lhs - rhs).max(0.0) / self.w_scale[row[0].0];
        });
        lin
    }

    /// The merit's parts at `w`: one simulation of the stages, reused at every penalty.
    pub(super) fn merit_parts(&self, w: &[f64], input: &StageInput) -> MeritParts {
        MeritParts {
            objective: self.objective(w, input),
            defect: self.defect(w, input),
            linear: self.linear_violation(w, input),
        }
    }

    /// [`Self::merit_parts`] at a point whose stages' `F(x_k, u_k, p_k)` are known (`f`, the
    /// values of its linearization): no simulation.
    pub(super) fn merit_parts_linearized(
        &self,
        w: &[f64],
        input: &StageInput,
        f: &[Vec<f64>],
    ) -> MeritParts {
        MeritParts {
            objective: self.objective(w, input),
            defect: self.defect_with(w, input, |k, xn| xn.copy_from_slice(&f[k])),
            linear: self.linear_violation(w, input),
        }
    }

    pub(super) fn plan(&self, w: &[f64], input: &StageInput) -> Plan {
        self.plan_with(w, &self.merit_parts(w, input))
    }

    /// The plan at `w` with the cost and defect already known there.
    pub(super) fn plan_with(&self, w: &[f64], parts: &MeritParts) -> Plan {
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
            cost: parts.objective,
            defect: parts.defect,
        }
    }
}

/// What the merit of one point is made of, so that a new penalty, the infeasibility of the
/// convergence tests and the plan's cost and defect need no second simulation of its stages.
#[derive(Debug, Clone, Copy)]
pub(super) struct MeritParts {
    /// The objective ([`Sqp::objective`]).
    pub objective: f64,
    /// The dynamics defects ([`Sqp::defect`]).
    pub defect: f64,
    /// The linear rows' violation.
    pub linear: f64,
}

impl MeritParts {
    /// The L1 violation of all constraints, in typical magnitudes.
    pub fn infeasibility(&self) -> f64 {
        self.defect + self.linear
    }

    /// The merit at penalty `mu` (infinite where it is not a number).
    pub fn merit(&self, mu: f64) -> f64 {
        let m = self.objective + mu * self.infeasibility();
        if m.is_nan() {
            f64::INFINITY
        } else {
            m
        }
    }
}
