//! The SQP's QP in condensed form, solved by the dense dual active-set solver (`dense_qp`).
//!
//! The multiple-shooting QP of an iteration (see [`super::sqp`]) has the state steps as
//! variables, tied by `d_x0 = x_hat - x_0` and `d_x(k+1) = A_k d_xk + B_k d_uk + c_k` with
//! `c_k = F(x_k, u_k, p_k) - x_{k+1}`. Eliminating them,
//!
//! ```text
//! d_xk = xi_k + Gamma_k d_u,   xi_0 = x_hat - x_0,  xi_(k+1) = A_k xi_k + c_k,
//!                              Gamma_0 = 0,         Gamma_(k+1) = A_k Gamma_k + [0 .. B_k .. 0],
//! ```
//!
//! leaves the inputs and the slacks as the only variables `v = [d_u0 .. d_u(N-1), d_s1 .. d_sN]`:
//! `H_c = sum_k T_k^T H_k T_k + Gamma_N^T H_N Gamma_N` with `T_k = [Gamma_k; E_k]` (`E_k` picks
//! `d_uk`), the linear term likewise, the input bounds and the slack signs as simple bounds, the
//! rate limits as two-sided rows and the soft state bounds as rows through `Gamma_k`. The QP is
//! handed in the problem's typical magnitudes (the sparse path's scaling). The slacks have no
//! curvature; the solver runs proximal-point iterations on them.
//!
//! The solution is expanded back to the sparse QP's step and multipliers (inequality rows by the
//! map from each sparse row to its condensed constraint, dynamics multipliers by the backward
//! recursion of stationarity in the states), so the SQP's merit, line search and warm starts
//! see exactly what the sparse path would give them.

use std::collections::HashMap;

use dense_qp::{ActiveConstraint, Constraint, Solver, Status, Vectors, WarmStart};
use nalgebra::{DMatrix, DVector};

use crate::qp::{QpSolution, QpStatus};

mod cost;

/// Proximal weight of the slacks, in the scaled QP.
const SLACK_PROX: f64 = 1e-2;

/// A column of the sparse decision vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Column {
    /// State `i` of stage `k` (eliminated).
    State(usize, usize),
    /// Condensed variable `v_j` (an input or a slack).
    Var(usize),
}

/// Where a sparse inequality row goes in the condensed QP.
#[derive(Debug, Clone, Copy)]
enum Target {
    /// A simple bound `coef v_j <= rhs` (upper if `coef > 0`, lower otherwise).
    Bound { var: usize, coef: f64 },
    /// Row `row`, as its upper side (`upper`) or as the lower side of the row above it.
    Row { row: usize, upper: bool },
}

/// The dimensions of the sparse QP the condensing needs.
#[derive(Debug, Clone, Copy)]
pub(super) struct Shape {
    pub nx: usize,
    pub nu: usize,
    pub ns: usize,
    pub horizon: usize,
}

impl Shape {
    fn nv(&self) -> usize {
        self.horizon * (self.nu + self.ns)
    }

    /// The column `c` of the sparse layout `[x_0, u_0, .., x_N, s_1 .. s_N]`.
    pub fn column(&self, c: usize) -> Column {
        let m = self.nx + self.nu;
        let n_xu = self.horizon * m + self.nx;
        if c >= n_xu {
            return Column::Var(self.horizon * self.nu + (c - n_xu));
        }
        let (k, off) = (c / m, c % m);
        if off < self.nx {
            Column::State(k, off)
        } else {
            Column::Var(k * self.nu + off - self.nx)
        }
    }

    /// The stage of condensed variable `j` (inputs `0..N`, slacks `1..=N`) and its place in it.
    fn stage_of_var(&self, j: usize) -> (usize, usize) {
        let nuv = self.horizon * self.nu;
        if j < nuv {
            (j / self.nu, j % self.nu)
        } else {
            ((j - nuv) / self.ns + 1, (j - nuv) % self.ns)
        }
    }
}

/// One stage's linearization as the condensing reads it.
pub(super) struct StageData<'a> {
    /// `[A_k B_k]` (`k < N`).
    pub jac: &'a [DMatrix<f64>],
    /// `c_k = F(x_k, u_k) - x_(k+1)`.
    pub defect: Vec<Vec<f64>>,
    /// Hessian blocks `[x_k; u_k]` and the terminal one.
    pub hess: &'a [DMatrix<f64>],
    /// Gradients, likewise.
    pub grad: &'a [Vec<f64>],
    /// `x_hat - x_0`.
    pub x0_step: Vec<f64>,
    /// Cost of every slack.
    pub slack_weight: f64,
    /// Every Hessian block is positive semidefinite (the curvature clipped per stage, or none),
    /// so the condensed QP is convex without a factorization to tell.
    pub convex: bool,
}

/// The condensed QP's structure, buffers, solver and warm start.
pub(super) struct CondensedQp {
    shape: Shape,
    solver: Solver,
    /// The sparse inequality rows (their coefficients; the right-hand sides change with each
    /// QP).
    rows: Vec<Vec<(usize, f64)>>,
    targets: Vec<Target>,
    n_rows: usize,
    /// Stage and ordinal in the stage of every condensed constraint, and back (for the shifted
    /// warm start of the next sample).
    keys: HashMap<Constraint, (usize, usize)>,
    by_key: HashMap<(usize, usize), Constraint>,
    /// Working set of the last solve.
    last: Option<Vec<ActiveConstraint>>,
}

impl std::fmt::Debug for CondensedQp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CondensedQp")
            .field("shape", &self.shape)
            .field("rows", &self.n_rows)
            .finish_non_exhaustive()
    }
}

/// Where the dense solver starts a condensed QP.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum QpStart {
    /// From the empty working set.
    Cold,
    /// From the working set of the QP before (another SQP iteration of the same sample).
    SameSample,
    /// From the last QP's working set shifted one stage earlier (the first QP of a new sample).
    NewSample,
}

/// Why the condensed path did not give a step (the SQP then solves the sparse QP with clarabel).
#[derive(Debug, Clone, PartialEq)]
pub(super) enum CondensedFailure {
    /// The condensed Hessian is not positive definite (the dense solver's Cholesky failed).
    NotConvex,
    /// The dense solver rejected the data.
    Data(String),
    /// The dense solver ended without an optimum, after `iterations` working-set changes with
    /// `working_set` constraints in its last working set.
    Status {
        status: Status,
        iterations: usize,
        working_set: usize,
    },
}

/// Two rows `a^T d <= b` that are each other's negation (the two sides of one constraint).
fn opposite(a: &[(usize, f64)], b: &[(usize, f64)]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(p, q)| p.0 == q.0 && p.1 == -q.1)
}

impl CondensedQp {
    /// The structure for the sparse inequality rows `rows` (in the SQP's fixed order).
    pub fn new(
        shape: Shape,
        rows: &[Vec<(usize, f64)>],
        tol: f64,
        max_iter: usize,
    ) -> Result<Self, String> {
        let settings = dense_qp::Settings {
            primal_tol: tol.min(1e-12),
            max_iter,
            // The slacks' proximal iterations end in finitely many steps once the working set
            // is found; a loose tolerance would stop them short by up to `1 / SLACK_PROX` times
            // it on the slacks.
            proximal_tol: 1e-14,
            ..dense_qp::Settings::default()
        };
        let solver = Solver::new(settings).map_err(|e| e.to_string())?;
        let nv = shape.nv();
        let mut used = vec![[false; 2]; nv];
        let mut targets = Vec::with_capacity(rows.len());
        let mut n_rows = 0;
        let mut keys = HashMap::new();
        let mut count: HashMap<usize, usize> = HashMap::new();
        let mut key_for = |stage: usize, c: Constraint, keys: &mut HashMap<_, _>| {
            let o = count.entry(stage).or_insert(0);
            keys.insert(c, (stage, *o));
            *o += 1;
        };
        let stage_of_row = |row: &[(usize, f64)]| -> usize {
            row.iter()
                .map(|&(c, _)| match shape.column(c) {
                    Column::State(k, _) => k,
                    Column::Var(j) => shape.stage_of_var(j).0,
                })
                .max()
                .unwrap_or(0)
        };
        let mut i = 0;
        while i < rows.len() {
            let row = &rows[i];
            let paired = i + 1 < rows.len() && opposite(row, &rows[i + 1]);
            if let [(c, a)] = row[..] {
                if let Column::Var(j) = shape.column(c) {
                    let side = usize::from(a > 0.0);
                    let free = if paired {
                        !used[j][0] && !used[j][1]
                    } else {
                        !used[j][side]
                    };
                    if free && a != 0.0 {
                        targets.push(Target::Bound { var: j, coef: a });
                        used[j][side] = true;
                        if paired {
                            targets.push(Target::Bound { var: j, coef: -a });
                            used[j][1 - side] = true;
                        }
                        if !keys.contains_key(&Constraint::Bound(j)) {
                            key_for(shape.stage_of_var(j).0, Constraint::Bound(j), &mut keys);
                        }
                        i += if paired { 2 } else { 1 };
                        continue;
                    }
                }
            }
            targets.push(Target::Row {
                row: n_rows,
                upper: true,
            });
            if paired {
                targets.push(Target::Row {
                    row: n_rows,
                    upper: false,
                });
            }
            key_for(stage_of_row(row), Constraint::Row(n_rows), &mut keys);
            n_rows += 1;
            i += if paired { 2 } else { 1 };
        }
        let by_key = keys.iter().map(|(c, k)| (*k, *c)).collect();
        Ok(Self {
            shape,
            solver,
            rows: rows.to_vec(),
            targets,
            n_rows,
            keys,
            by_key,
            last: None,
        })
    }

    /// Forgets the working set (the next solve starts cold).
    pub fn reset(&mut self) {
        self.last = None;
    }

    /// The last working set moved one stage earlier: the warm start of the next sample's first
    /// QP.
    fn shifted(&self) -> Vec<ActiveConstraint> {
        let Some(last) = &self.last else {
            return Vec::new();
        };
        last.iter()
            .filter_map(|a| {
                let &(stage, ord) = self.keys.get(&a.constraint)?;
                let to = self.by_key.get(&(stage.checked_sub(1)?, ord))?;
                Some(ActiveConstraint {
                    constraint: *to,
                    side: a.side,
                })
            })
            .collect()
    }

    /// Condenses, solves and expands one QP.
    ///
    /// `rhs`: the right-hand sides of the sparse inequality rows of [`CondensedQp::new`] in step
    /// form (`a^T d <= rhs - a^T w`, already subtracted); `var_scale` and `row_scale`: the typical
    /// magnitude of every sparse column and row (inequality rows only); `start`: where the dense
    /// solver starts.
    #[allow(clippy::too_many_lines)]
    pub fn solve(
        &mut self,
        data: &StageData<'_>,
        rhs: &[f64],
        var_scale: &[f64],
        row_scale: &[f64],
        start: QpStart,
    ) -> Result<QpSolution, CondensedFailure> {
        let clock = std::time::Instant::now();
        let sh = self.shape;
        let (nx, nu, n) = (sh.nx, sh.nu, sh.horizon);
        let nuv = nu * n;
        let nv = sh.nv();
        // Scale of every condensed variable: the sparse column it came from.
        let mut vscale = vec![1.0; nv];
        for k in 0..n {
            for i in 0..nu {
                vscale[k * nu + i] = var_scale[k * (nx + nu) + nx + i];
            }
        }
        let n_xu = n * (nx + nu) + nx;
        vscale[nuv..].copy_from_slice(&var_scale[n_xu..n_xu + sh.ns * n]);

        // xi_k and Gamma_k.
        let mut xi = Vec::with_capacity(n + 1);
        let mut gam = Vec::with_capacity(n + 1);
        xi.push(DVector::from_column_slice(&data.x0_step));
        gam.push(DMatrix::<f64>::zeros(nx, nuv));
        for k in 0..n {
            let a = data.jac[k].columns(0, nx);
            let b = data.jac[k].columns(nx, nu);
            let next_xi = a * &xi[k] + DVector::from_column_slice(&data.defect[k]);
            let mut g = DMatrix::<f64>::zeros(nx, nuv);
            if k > 0 {
                let cols = k * nu;
                let prev = gam[k].columns(0, cols);
                g.columns_mut(0, cols).copy_from(&(a * prev));
            }
            g.columns_mut(k * nu, nu).copy_from(&b);
            xi.push(next_xi);
            gam.push(g);
        }

        // Hessian and linear term.
        let (h, f) = cost::condensed_cost(data, &xi, &gam, (nx, nu, n, nv));

        // Constraints.
        let inf = f64::INFINITY;
        let mut lower = vec![-inf; nv];
        let mut upper = vec![inf; nv];
        let mut a = DMatrix::<f64>::zeros(self.n_rows, nv);
        let mut row_lower = vec![-inf; self.n_rows];
        let mut row_upper = vec![inf; self.n_rows];
        let mut row_sc = vec![1.0; self.n_rows];
        let mut coef = DVector::<f64>::zeros(nv);
        for (((row, rhs), target), rs) in
            self.rows.iter().zip(rhs).zip(&self.targets).zip(row_scale)
        {
            match *target {
                Target::Bound { var, coef } => {
                    let v = rhs / coef;
                    if coef > 0.0 {
                        upper[var] = v;
                    } else {
                        lower[var] = v;
                    }
                }
                Target::Row { row: r, upper: up } => {
                    let constant: f64 = row
                        .iter()
                        .map(|&(c, v)| match sh.column(c) {
                            Column::Var(_) => 0.0,
                            Column::State(k, i) => v * xi[k][i],
                        })
                        .sum();
                    if up {
                        // The coefficients, scaled: `v_j / s_j` for the variables, the row over
                        // its scale (the lower side of a pair is this row negated).
                        coef.fill(0.0);
                        for &(c, v) in row {
                            match sh.column(c) {
                                Column::Var(j) => coef[j] += v,
                                Column::State(k, i) => {
                                    coef.rows_mut(0, nuv)
                                        .axpy(v, &gam[k].row(i).transpose(), 1.0)
                                }
                            }
                        }
                        let inv = 1.0 / rs;
                        for (j, (v, s)) in coef.iter().zip(&vscale).enumerate() {
                            a[(r, j)] = v * s * inv;
                        }
                        row_upper[r] = rhs - constant;
                        row_sc[r] = *rs;
                    } else {
                        row_lower[r] = -(rhs - constant);
                    }
                }
            }
        }

        // Scaled: e = v / s, rows / their scale (`a` is, already).
        let mut hs = h;
        for (j, mut col) in hs.column_iter_mut().enumerate() {
            let sj = vscale[j];
            for (hij, si) in col.iter_mut().zip(&vscale) {
                *hij *= si * sj;
            }
        }
        let fs: Vec<f64> = f.iter().zip(&vscale).map(|(a, s)| a * s).collect();
        for r in 0..self.n_rows {
            row_lower[r] /= row_sc[r];
            row_upper[r] /= row_sc[r];
        }
        for j in 0..nv {
            lower[j] /= vscale[j];
            upper[j] /= vscale[j];
        }
        let v = Vectors {
            f: &fs,
            row_lower: &row_lower,
            row_upper: &row_upper,
            lower: &lower,
            upper: &upper,
        };
        // The warm start: the working set of the QP before, or shifted by a stage.
        let guess = match (&self.last, start) {
            (Some(last), QpStart::SameSample) => Some(last.clone()),
            (Some(_), QpStart::NewSample) => Some(self.shifted()),
            (None, _) | (_, QpStart::Cold) => None,
        };
        // A convex QP whose warm start is its optimal working set needs one small KKT system
        // (`Solver::solve_on_guess`), neither the Cholesky factorization nor the dual iteration.
        let on_guess = match &guess {
            Some(g) if data.convex && !g.is_empty() => {
                self.solver
                    .solve_on_guess(&hs, &a, &v, g)
                    .map_err(|e| CondensedFailure::Data(e.to_string()))?
            }
            _ => None,
        };
        let sol = match on_guess {
            Some(sol) => sol,
            None => {
                let prox: Vec<f64> = (0..nv)
                    .map(|j| if j < nuv { 0.0 } else { SLACK_PROX })
                    .collect();
                self.solver
                    .set_matrices_proximal(&hs, &a, &prox)
                    .map_err(|e| match e {
                        dense_qp::QpError::NotPositiveDefinite => CondensedFailure::NotConvex,
                        e => CondensedFailure::Data(e.to_string()),
                    })?;
                let warm = guess
                    .as_deref()
                    .map_or(WarmStart::Cold, WarmStart::ActiveSet);
                self.solver
                    .solve(&v, warm)
                    .map_err(|e| CondensedFailure::Data(e.to_string()))?
            }
        };
        if sol.status != Status::Optimal {
            self.last = None;
            return Err(CondensedFailure::Status {
                status: sol.status,
                iterations: sol.iterations,
                working_set: sol.active_set.len(),
            });
        }
        self.last = Some(sol.active_set.clone());

        // Expand: the step.
        let vsol: Vec<f64> = sol.x.iter().zip(&vscale).map(|(e, s)| e * s).collect();
        let l = n_xu + sh.ns * n;
        let mut d = vec![0.0; l];
        // The states by the linearized dynamics themselves, stage by stage (the same as
        // `xi_k + Gamma_k d_u` up to rounding, which it keeps at the level of one stage).
        let mut dx = Vec::with_capacity(n + 1);
        dx.push(DVector::from_column_slice(&data.x0_step));
        for k in 0..n {
            let du_k = DVector::from_column_slice(&vsol[k * nu..(k + 1) * nu]);
            let next = data.jac[k].columns(0, nx) * &dx[k]
                + data.jac[k].columns(nx, nu) * du_k
                + DVector::from_column_slice(&data.defect[k]);
            dx.push(next);
        }
        for (k, x) in dx.iter().enumerate() {
            d[k * (nx + nu)..k * (nx + nu) + nx].copy_from_slice(x.as_slice());
        }
        for k in 0..n {
            d[k * (nx + nu) + nx..(k + 1) * (nx + nu)].copy_from_slice(&vsol[k * nu..(k + 1) * nu]);
        }
        d[n_xu..].copy_from_slice(&vsol[nuv..]);
        // A slack costs `rho > 0` and appears only in its own bound rows and sign row, so at the
        // optimum it is the least value those rows allow given the states: set it so, exactly
        // (the dense solver's value carries the rounding of its transformed variables, in which
        // the slacks' proximal weight makes the Hessian ill-conditioned).
        let mut least = vec![f64::NEG_INFINITY; sh.ns * n];
        for (row, rhs) in self.rows.iter().zip(rhs) {
            let Some(&(cs, a)) = row.iter().find(|&&(c, _)| c >= n_xu) else {
                continue;
            };
            if a < 0.0 {
                let other: f64 = row
                    .iter()
                    .filter(|e| e.0 != cs)
                    .map(|&(c, v)| v * d[c])
                    .sum();
                let bound = (rhs - other) / a;
                least[cs - n_xu] = least[cs - n_xu].max(bound);
            }
        }
        for (ds, lb) in d[n_xu..].iter_mut().zip(&least) {
            if lb.is_finite() {
                *ds = *lb;
            }
        }

        // The inequality multipliers, row by row.
        let mut y_in = vec![0.0; self.rows.len()];
        for (i, target) in self.targets.iter().enumerate() {
            y_in[i] = match *target {
                Target::Bound { var, coef } => {
                    let z = sol.bound_multipliers[var] / vscale[var];
                    if (coef > 0.0) == (z > 0.0) {
                        z / coef
                    } else {
                        0.0
                    }
                }
                Target::Row { row: r, upper: up } => {
                    let y = sol.row_multipliers[r] / row_sc[r];
                    if up {
                        y.max(0.0)
                    } else {
                        (-y).max(0.0)
                    }
                }
            };
        }
        // The dynamics multipliers: stationarity in x_k, backwards.
        let mut gx: Vec<DVector<f64>> = (0..=n)
            .map(|k| {
                let dim = if k < n { nx + nu } else { nx };
                let mut z = DVector::<f64>::zeros(dim);
                z.rows_mut(0, nx).copy_from(&dx[k]);
                if k < n {
                    z.rows_mut(nx, nu)
                        .copy_from_slice(&vsol[k * nu..(k + 1) * nu]);
                }
                let g = &data.hess[k] * z + DVector::from_column_slice(&data.grad[k]);
                g.rows(0, nx).into_owned()
            })
            .collect();
        for (row, y) in self.rows.iter().zip(&y_in) {
            if *y == 0.0 {
                continue;
            }
            for &(c, v) in row {
                if let Column::State(k, i) = sh.column(c) {
                    gx[k][i] += v * y;
                }
            }
        }
        let mut y_dyn = vec![DVector::<f64>::zeros(nx); n];
        y_dyn[n - 1] = gx[n].clone();
        for k in (1..n).rev() {
            let a = data.jac[k].columns(0, nx);
            y_dyn[k - 1] = &gx[k] + a.transpose() * &y_dyn[k];
        }
        let a0 = data.jac[0].columns(0, nx);
        let y_x0 = -(&gx[0] + a0.transpose() * &y_dyn[0]);
        let mut y = Vec::with_capacity((n + 1) * nx + self.rows.len());
        y.extend_from_slice(y_x0.as_slice());
        for yk in &y_dyn {
            y.extend_from_slice(yk.as_slice());
        }
        y.extend_from_slice(&y_in);

        Ok(QpSolution {
            status: QpStatus::Solved,
            x: d,
            y,
            objective: sol.objective,
            iterations: u32::try_from(sol.iterations).unwrap_or(u32::MAX),
            solve_time: clock.elapsed().as_secs_f64(),
        })
    }
}
