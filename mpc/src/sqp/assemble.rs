//! The sparse QP of one iteration: its structure recorded once, its values rewritten each
//! iteration, and its solution by the sparse backend (scaled to the problem's magnitudes).

use super::linearize::Linearization;
use super::Sqp;
use crate::problem::{DiscreteDynamics, Objective, StageInput};
use crate::qp::{CscMatrix, QpData, QpError, QpSolution, QpSolver};

impl<D: DiscreteDynamics, O: Objective, S: QpSolver> Sqp<D, O, S> {
    /// Writes the QP of the linearization `lin` at `w`; the first call records the structure.
    pub(super) fn assemble(&mut self, w: &[f64], input: &StageInput, lin: &Linearization) {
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
        let q = self.qp_gradient(lin);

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
        self.qp_stale = false;
    }

    /// The linear term of the QP of `lin`: the stages' gradients, the slacks' weight.
    pub(super) fn qp_gradient(&self, lin: &Linearization) -> Vec<f64> {
        let l = self.layout;
        let mut q = vec![0.0; l.n];
        for (k, g) in lin.grad.iter().enumerate() {
            q[l.ix(k)..l.ix(k) + g.len()].copy_from_slice(g);
        }
        for v in &mut q[l.n_states_inputs()..] {
            *v = self.ocp.constraints.slack_weight;
        }
        q
    }

    pub(super) fn solve_qp(&mut self) -> Result<QpSolution, QpError> {
        self.solve_qp_on(None)
    }

    /// The last QP solved by `oracle`, set up afresh (as [`Self::solve_qp`] hands it to the
    /// backend).
    pub(super) fn solve_qp_by(
        &mut self,
        oracle: &mut impl QpSolver,
    ) -> Result<QpSolution, QpError> {
        self.solve_qp_on(Some(oracle))
    }

    /// The last QP on the SQP's backend (`None`; set up once, then updated) or on `oracle` (set
    /// up afresh), handed in the QP's scaling.
    fn solve_qp_on(&mut self, oracle: Option<&mut dyn QpSolver>) -> Result<QpSolution, QpError> {
        let qp = self.qp.as_ref().ok_or(QpError::NotSetUp)?;
        let handed = if self.settings.scale_qp {
            let scaled = self.scaled.get_or_insert_with(|| qp.clone());
            scale_into(qp, &self.w_scale, &self.row_scale, scaled);
            &*scaled
        } else {
            qp
        };
        let sol = match oracle {
            Some(o) => {
                o.setup(handed)?;
                o.solve()?
            }
            None => {
                if self.backend_ready {
                    self.backend.update(handed)?;
                } else {
                    self.backend.setup(handed)?;
                    self.backend_ready = true;
                }
                self.backend.solve()?
            }
        };
        Ok(self.unscaled(sol))
    }

    /// A backend's solution of the handed QP in the SQP's variables: `d = S e`, `y = R^-1 y~`
    /// for the rows divided by `R` (when the QP is scaled).
    fn unscaled(&self, mut sol: QpSolution) -> QpSolution {
        if self.settings.scale_qp {
            for (x, s) in sol.x.iter_mut().zip(&self.w_scale) {
                *x *= s;
            }
            for (y, r) in sol.y.iter_mut().zip(&self.row_scale) {
                *y /= r;
            }
        }
        sol
    }

    /// Rate-limit bypass constant `V` of stage `k`: larger than any change the input bounds allow.
    pub(super) fn bypass(&self, input: &StageInput, k: usize, i: usize, du: (f64, f64)) -> f64 {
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
    pub(super) fn for_each_linear_row(
        &self,
        input: &StageInput,
        mut f: impl FnMut(&[(usize, f64)], f64),
    ) {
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
