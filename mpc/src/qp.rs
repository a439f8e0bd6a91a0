//! Quadratic programs in a backend-neutral sparse form, and the backends that solve them.
//!
//! A [`QpData`] is
//!
//! ```text
//! min 1/2 d^T P d + q^T d   s.t.   A_eq d = b_eq,   A_in d <= b_in
//! ```
//!
//! with `P` stored as its upper triangle in compressed sparse columns and `A = [A_eq; A_in]`
//! (the first `n_eq` rows are equalities). The sparsity pattern is fixed when a backend is set
//! up; afterwards only values change ([`QpSolver::update`]), the way an SQP re-linearizes the same
//! problem each iteration.

use std::time::Instant;

use clarabel::algebra::CscMatrix as ClarabelCsc;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use thiserror::Error;

/// A sparse matrix in compressed sparse column form (0-based, sorted row indices per column).
#[derive(Debug, Clone, PartialEq)]
pub struct CscMatrix {
    /// Rows.
    pub m: usize,
    /// Columns.
    pub n: usize,
    /// Column pointers (`n + 1`).
    pub colptr: Vec<usize>,
    /// Row index of each stored entry.
    pub rowval: Vec<usize>,
    /// Value of each stored entry.
    pub nzval: Vec<f64>,
}

impl CscMatrix {
    /// Builds the pattern of a matrix from `(row, col)` pairs (duplicates merged) and returns it
    /// with, for each input pair, the index of its stored entry; values start at zero.
    pub fn pattern(m: usize, n: usize, entries: &[(usize, usize)]) -> (Self, Vec<usize>) {
        let mut order: Vec<usize> = (0..entries.len()).collect();
        order.sort_by_key(|&t| (entries[t].1, entries[t].0));
        let mut colptr = vec![0; n + 1];
        let mut rowval = Vec::with_capacity(entries.len());
        let mut slot = vec![0; entries.len()];
        let mut last: Option<(usize, usize)> = None;
        for &t in &order {
            let (r, c) = entries[t];
            if last != Some((r, c)) {
                rowval.push(r);
                colptr[c + 1] += 1;
                last = Some((r, c));
            }
            slot[t] = rowval.len() - 1;
        }
        for c in 0..n {
            colptr[c + 1] += colptr[c];
        }
        let nnz = rowval.len();
        (
            Self {
                m,
                n,
                colptr,
                rowval,
                nzval: vec![0.0; nnz],
            },
            slot,
        )
    }

    /// The matrix as a dense row-major array (for tests and diagnostics).
    pub fn to_dense(&self) -> Vec<Vec<f64>> {
        let mut d = vec![vec![0.0; self.n]; self.m];
        for (c, span) in self.colptr.windows(2).enumerate() {
            for e in span[0]..span[1] {
                d[self.rowval[e]][c] += self.nzval[e];
            }
        }
        d
    }

    /// `y += M x` (or `M^T x` with `transpose`).
    pub fn mul_add(&self, x: &[f64], y: &mut [f64], transpose: bool) {
        for c in 0..self.n {
            for e in self.colptr[c]..self.colptr[c + 1] {
                let r = self.rowval[e];
                if transpose {
                    y[c] += self.nzval[e] * x[r];
                } else {
                    y[r] += self.nzval[e] * x[c];
                }
            }
        }
    }

    fn to_clarabel(&self) -> ClarabelCsc<f64> {
        ClarabelCsc::new(
            self.m,
            self.n,
            self.colptr.clone(),
            self.rowval.clone(),
            self.nzval.clone(),
        )
    }
}

/// The data of one QP (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct QpData {
    /// Upper triangle of the Hessian, `n x n`.
    pub p: CscMatrix,
    /// Linear cost, length `n`.
    pub q: Vec<f64>,
    /// Constraint matrix `[A_eq; A_in]`, `(n_eq + n_in) x n`.
    pub a: CscMatrix,
    /// Right-hand side `[b_eq; b_in]`.
    pub b: Vec<f64>,
    /// Number of leading equality rows.
    pub n_eq: usize,
}

impl QpData {
    /// The objective `1/2 d^T P d + q^T d` at `d` (`P` stored as its upper triangle).
    pub fn objective(&self, d: &[f64]) -> f64 {
        let mut value: f64 = self.q.iter().zip(d).map(|(q, d)| q * d).sum();
        for (c, span) in self.p.colptr.windows(2).enumerate() {
            for e in span[0]..span[1] {
                let r = self.p.rowval[e];
                let p = self.p.nzval[e] * d[r] * d[c];
                value += if r == c { 0.5 * p } else { p };
            }
        }
        value
    }

    /// Number of variables.
    pub fn n(&self) -> usize {
        self.q.len()
    }
    /// Number of inequality rows.
    pub fn n_in(&self) -> usize {
        self.b.len() - self.n_eq
    }
}

/// How a QP solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QpStatus {
    /// Solved to the backend's tolerances.
    Solved,
    /// Solved to reduced accuracy.
    AlmostSolved,
    /// Certified primal infeasible.
    PrimalInfeasible,
    /// Certified dual infeasible (unbounded below).
    DualInfeasible,
    /// Iteration or time limit reached.
    Limit,
    /// Numerical failure or no progress.
    NumericalError,
}

impl QpStatus {
    /// Whether the primal solution can be used as a step.
    pub fn is_usable(self) -> bool {
        matches!(self, QpStatus::Solved | QpStatus::AlmostSolved)
    }
}

/// A QP solution.
#[derive(Debug, Clone, PartialEq)]
pub struct QpSolution {
    /// How the solve ended.
    pub status: QpStatus,
    /// Primal solution `d`.
    pub x: Vec<f64>,
    /// Multipliers of the rows of `A` (for equalities: `P d + q + A^T y = 0` convention).
    pub y: Vec<f64>,
    /// Objective value.
    pub objective: f64,
    /// Interior-point (or other) iterations.
    pub iterations: u32,
    /// Wall time of the solve in seconds.
    pub solve_time: f64,
}

/// Errors of a QP backend (distinct from an unsuccessful solve, which is a [`QpStatus`]).
#[derive(Debug, Error)]
pub enum QpError {
    /// Data does not match the structure the backend was set up with.
    #[error("QP data does not match the set-up structure: {0}")]
    Structure(String),
    /// The backend refused the problem or the update.
    #[error("QP backend error: {0}")]
    Backend(String),
    /// [`QpSolver::update`] or [`QpSolver::solve`] called before [`QpSolver::setup`].
    #[error("QP backend used before setup")]
    NotSetUp,
}

/// A QP backend: set up once with a structure, then updated and solved repeatedly.
pub trait QpSolver: Send {
    /// Sets up the backend for the structure (and initial values) of `qp`.
    fn setup(&mut self, qp: &QpData) -> Result<(), QpError>;
    /// Replaces the values of `P`, `q`, `A`, `b` (same sparsity pattern as at setup).
    fn update(&mut self, qp: &QpData) -> Result<(), QpError>;
    /// Solves the current QP.
    fn solve(&mut self) -> Result<QpSolution, QpError>;
}

/// The clarabel interior-point backend (presolve off, structural zeros kept, so that the data can
/// be updated in place with `update_P`, `update_q`, `update_A`, `update_b`).
pub struct ClarabelQp {
    settings: DefaultSettings<f64>,
    solver: Option<DefaultSolver<f64>>,
    shape: Option<(usize, usize, usize, usize, usize)>,
}

impl std::fmt::Debug for ClarabelQp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ClarabelQp")
            .field("set_up", &self.solver.is_some())
            .field("shape", &self.shape)
            .finish()
    }
}

impl Default for ClarabelQp {
    fn default() -> Self {
        Self::new()
    }
}

/// The engine's default QP tolerance (what SQP step tolerances of 1e-10 need).
pub const ENGINE_QP_TOL: f64 = 1e-9;

impl ClarabelQp {
    /// The backend with the engine's settings: quiet, presolve off, tolerances
    /// [`ENGINE_QP_TOL`].
    pub fn new() -> Self {
        Self::with_tolerance(ENGINE_QP_TOL)
    }

    /// The engine's settings at tolerance `tol` (duality gap, absolute and relative, and
    /// feasibility).
    pub fn with_tolerance(tol: f64) -> Self {
        Self::with_limits(tol, 100)
    }

    /// The engine's settings at tolerance `tol` and at most `max_iter` interior-point
    /// iterations per QP (a QP that reaches it ends with [`QpStatus::Limit`]).
    pub fn with_limits(tol: f64, max_iter: u32) -> Self {
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .presolve_enable(false)
            .input_sparse_dropzeros(false)
            .tol_gap_abs(tol)
            .tol_gap_rel(tol)
            .tol_feas(tol)
            .max_iter(max_iter)
            .build();
        // The builder fails only on invalid settings (a tolerance that is not positive): then
        // clarabel's own defaults.
        let settings = settings.unwrap_or_default();
        Self::with_settings(settings)
    }

    /// The backend with caller-chosen clarabel settings (presolve and zero dropping are forced
    /// off: data updates need the structure untouched).
    pub fn with_settings(mut settings: DefaultSettings<f64>) -> Self {
        settings.presolve_enable = false;
        settings.input_sparse_dropzeros = false;
        Self {
            settings,
            solver: None,
            shape: None,
        }
    }

    fn shape(qp: &QpData) -> (usize, usize, usize, usize, usize) {
        (
            qp.n(),
            qp.b.len(),
            qp.n_eq,
            qp.p.nzval.len(),
            qp.a.nzval.len(),
        )
    }
}

fn backend_err(e: impl std::fmt::Display) -> QpError {
    QpError::Backend(e.to_string())
}

impl QpSolver for ClarabelQp {
    fn setup(&mut self, qp: &QpData) -> Result<(), QpError> {
        let mut cones = Vec::with_capacity(2);
        if qp.n_eq > 0 {
            cones.push(SupportedConeT::ZeroConeT(qp.n_eq));
        }
        if qp.n_in() > 0 {
            cones.push(SupportedConeT::NonnegativeConeT(qp.n_in()));
        }
        let solver = DefaultSolver::new(
            &qp.p.to_clarabel(),
            &qp.q,
            &qp.a.to_clarabel(),
            &qp.b,
            &cones,
            self.settings.clone(),
        )
        .map_err(backend_err)?;
        self.solver = Some(solver);
        self.shape = Some(Self::shape(qp));
        Ok(())
    }

    fn update(&mut self, qp: &QpData) -> Result<(), QpError> {
        let shape = self.shape.ok_or(QpError::NotSetUp)?;
        if shape != Self::shape(qp) {
            return Err(QpError::Structure(format!(
                "(n, m, n_eq, nnz P, nnz A) was {shape:?}, now {:?}",
                Self::shape(qp)
            )));
        }
        let solver = self.solver.as_mut().ok_or(QpError::NotSetUp)?;
        solver.update_P(&qp.p.nzval).map_err(backend_err)?;
        solver.update_q(&qp.q).map_err(backend_err)?;
        solver.update_A(&qp.a.nzval).map_err(backend_err)?;
        solver.update_b(&qp.b).map_err(backend_err)?;
        Ok(())
    }

    fn solve(&mut self) -> Result<QpSolution, QpError> {
        let solver = self.solver.as_mut().ok_or(QpError::NotSetUp)?;
        let start = Instant::now();
        solver.solve();
        let elapsed = start.elapsed().as_secs_f64();
        let s = &solver.solution;
        let status = match s.status {
            SolverStatus::Solved => QpStatus::Solved,
            SolverStatus::AlmostSolved => QpStatus::AlmostSolved,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                QpStatus::PrimalInfeasible
            }
            SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => {
                QpStatus::DualInfeasible
            }
            SolverStatus::MaxIterations | SolverStatus::MaxTime => QpStatus::Limit,
            SolverStatus::Unsolved
            | SolverStatus::NumericalError
            | SolverStatus::InsufficientProgress
            | SolverStatus::CallbackTerminated => QpStatus::NumericalError,
        };
        Ok(QpSolution {
            status,
            x: s.x.clone(),
            y: s.z.clone(),
            objective: s.obj_val,
            iterations: s.iterations,
            solve_time: elapsed,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// min 1/2 (d0^2 + 2 d1^2) + q^T d  s.t. d0 + d1 = b0, d0 <= b1.
    fn small(q: [f64; 2], b: [f64; 2], p11: f64) -> QpData {
        let (mut p, sp) = CscMatrix::pattern(2, 2, &[(0, 0), (0, 1), (1, 1)]);
        for (s, v) in sp.iter().zip([1.0, 0.0, p11]) {
            p.nzval[*s] = v;
        }
        let (mut a, sa) = CscMatrix::pattern(2, 2, &[(0, 0), (0, 1), (1, 0)]);
        for (s, v) in sa.iter().zip([1.0, 1.0, 1.0]) {
            a.nzval[*s] = v;
        }
        QpData {
            p,
            q: q.to_vec(),
            a,
            b: b.to_vec(),
            n_eq: 1,
        }
    }

    #[test]
    fn pattern_merges_duplicates_and_sorts() {
        let (m, slot) = CscMatrix::pattern(3, 2, &[(2, 1), (0, 0), (1, 1), (2, 1)]);
        assert_eq!(m.colptr, vec![0, 1, 3]);
        assert_eq!(m.rowval, vec![0, 1, 2]);
        assert_eq!(slot, vec![2, 0, 1, 2]);
    }

    #[test]
    fn solves_known_qp_with_active_inequality() {
        // Without the inequality: d = (2/3, 1/3) b0 for q = 0. With d0 <= 0.5 and b0 = 1:
        // d0 = 0.5, d1 = 0.5.
        let mut be = ClarabelQp::new();
        be.setup(&small([0.0, 0.0], [1.0, 0.5], 2.0)).unwrap();
        let s = be.solve().unwrap();
        assert_eq!(s.status, QpStatus::Solved);
        assert!(
            (s.x[0] - 0.5).abs() < 1e-7 && (s.x[1] - 0.5).abs() < 1e-7,
            "{:?}",
            s.x
        );
        // Stationarity P d + q + A^T y = 0 gives the multipliers.
        let mut r = vec![s.x[0], 2.0 * s.x[1]];
        be.solve().unwrap();
        let a = small([0.0, 0.0], [1.0, 0.5], 2.0).a;
        a.mul_add(&s.y, &mut r, true);
        assert!(r.iter().all(|v| v.abs() < 1e-7), "{r:?}");
    }

    #[test]
    fn update_then_solve_equals_fresh_solve() {
        let first = small([0.3, -1.0], [1.0, 0.5], 2.0);
        let second = small([-0.7, 0.2], [2.0, 0.4], 5.0);
        let mut updated = ClarabelQp::new();
        updated.setup(&first).unwrap();
        updated.solve().unwrap();
        updated.update(&second).unwrap();
        let a = updated.solve().unwrap();
        let mut fresh = ClarabelQp::new();
        fresh.setup(&second).unwrap();
        let b = fresh.solve().unwrap();
        assert_eq!(a.status, QpStatus::Solved);
        for (u, v) in a.x.iter().zip(&b.x) {
            assert!((u - v).abs() < 1e-7, "{:?} vs {:?}", a.x, b.x);
        }
        assert!((a.objective - b.objective).abs() < 1e-7);
        let mut other = small([0.0; 2], [1.0, 1.0], 1.0);
        other.n_eq = 2;
        assert!(matches!(updated.update(&other), Err(QpError::Structure(_))));
    }

    #[test]
    fn reports_infeasibility() {
        // d0 + d1 = 1 and d0 <= 0.5 together with the extra row -d0 <= -1 (d0 >= 1): infeasible.
        let mut qp = small([0.0, 0.0], [1.0, 0.5], 1.0);
        let (mut a, sa) = CscMatrix::pattern(3, 2, &[(0, 0), (0, 1), (1, 0), (2, 0)]);
        for (s, v) in sa.iter().zip([1.0, 1.0, 1.0, -1.0]) {
            a.nzval[*s] = v;
        }
        qp.a = a;
        qp.b = vec![1.0, 0.5, -1.0];
        let mut be = ClarabelQp::new();
        be.setup(&qp).unwrap();
        assert_eq!(be.solve().unwrap().status, QpStatus::PrimalInfeasible);
    }
}
