//! Shared test helpers: dense problems, clarabel as the oracle, and a KKT check.

#![allow(dead_code)]

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use dense_qp::{Solution, Solver, Status, Vectors, WarmStart};
use nalgebra::DMatrix;
use rand::RngExt;
use rand_chacha::ChaCha8Rng;

pub const INF: f64 = f64::INFINITY;

/// A QP in the solver's form.
#[derive(Debug, Clone)]
pub struct Problem {
    pub h: DMatrix<f64>,
    pub a: DMatrix<f64>,
    pub f: Vec<f64>,
    pub row_lower: Vec<f64>,
    pub row_upper: Vec<f64>,
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
}

impl Problem {
    pub fn n(&self) -> usize {
        self.f.len()
    }
    pub fn m(&self) -> usize {
        self.row_lower.len()
    }
    pub fn vectors(&self) -> Vectors<'_> {
        Vectors {
            f: &self.f,
            row_lower: &self.row_lower,
            row_upper: &self.row_upper,
            lower: &self.lower,
            upper: &self.upper,
        }
    }
    /// Solves with a fresh solver (default settings).
    pub fn solve(&self, warm: WarmStart<'_>) -> Solution {
        let mut s = Solver::new(Default::default()).unwrap();
        s.set_matrices(&self.h, &self.a).unwrap();
        s.solve(&self.vectors(), warm).unwrap()
    }
}

/// clarabel's answer in the solver's conventions.
#[derive(Debug, Clone)]
pub struct Oracle {
    pub status: Status,
    pub x: Vec<f64>,
    /// Row multipliers, `y > 0` at the upper bound.
    pub y: Vec<f64>,
    /// Bound multipliers, same sign convention.
    pub z: Vec<f64>,
    pub objective: f64,
}

/// Solves `p` with clarabel: equalities in a zero cone, every finite side of every row and bound
/// a row of the nonnegative cone.
pub fn clarabel(p: &Problem) -> Oracle {
    let (n, m) = (p.n(), p.m());
    // (row of A or unit vector, sign, bound, which multiplier, index)
    let mut eq: Vec<(Vec<f64>, f64, bool, usize)> = Vec::new();
    let mut ineq: Vec<(Vec<f64>, f64, f64, bool, usize)> = Vec::new();
    let rows: Vec<(Vec<f64>, f64, f64, bool, usize)> = (0..n)
        .map(|j| {
            let mut e = vec![0.0; n];
            e[j] = 1.0;
            (e, p.lower[j], p.upper[j], false, j)
        })
        .chain((0..m).map(|r| {
            (
                p.a.row(r).iter().copied().collect(),
                p.row_lower[r],
                p.row_upper[r],
                true,
                r,
            )
        }))
        .collect();
    for (a, l, u, is_row, idx) in rows {
        if l == u {
            eq.push((a, u, is_row, idx));
            continue;
        }
        if u.is_finite() {
            ineq.push((a.clone(), 1.0, u, is_row, idx));
        }
        if l.is_finite() {
            ineq.push((a.iter().map(|v| -v).collect(), -1.0, -l, is_row, idx));
        }
    }
    let mut dense: Vec<Vec<f64>> = eq.iter().map(|e| e.0.clone()).collect();
    dense.extend(ineq.iter().map(|e| e.0.clone()));
    let mut b: Vec<f64> = eq.iter().map(|e| e.1).collect();
    b.extend(ineq.iter().map(|e| e.2));
    let a = if dense.is_empty() {
        CscMatrix::zeros((0, n))
    } else {
        CscMatrix::from(dense.iter())
    };
    let triu: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| if j >= i { p.h[(i, j)] } else { 0.0 })
                .collect()
        })
        .collect();
    let pm = CscMatrix::from(triu.iter());
    let mut cones = Vec::new();
    if !eq.is_empty() {
        cones.push(SupportedConeT::ZeroConeT(eq.len()));
    }
    if !ineq.is_empty() {
        cones.push(SupportedConeT::NonnegativeConeT(ineq.len()));
    }
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-11)
        .tol_gap_rel(1e-11)
        .tol_feas(1e-11)
        .max_iter(300)
        .build()
        .unwrap();
    let mut solver = DefaultSolver::new(&pm, &p.f, &a, &b, &cones, settings).unwrap();
    solver.solve();
    let s = &solver.solution;
    let status = match s.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Status::Optimal,
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            Status::PrimalInfeasible
        }
        other => panic!("clarabel ended with {other:?}"),
    };
    let mut y = vec![0.0; m];
    let mut z = vec![0.0; n];
    for (k, e) in eq.iter().enumerate() {
        let slot = if e.2 { &mut y[e.3] } else { &mut z[e.3] };
        *slot += s.z[k];
    }
    for (k, e) in ineq.iter().enumerate() {
        let slot = if e.3 { &mut y[e.4] } else { &mut z[e.4] };
        *slot += e.1 * s.z[eq.len() + k];
    }
    Oracle {
        status,
        x: s.x.clone(),
        y,
        z,
        objective: s.obj_val,
    }
}

fn amax(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |a, b| a.max(b.abs()))
}

/// Largest difference of two vectors relative to the larger one's magnitude (at least 1).
pub fn rel_diff(a: &[f64], b: &[f64]) -> f64 {
    let d = a
        .iter()
        .zip(b)
        .map(|(p, q)| (p - q).abs())
        .fold(0.0, f64::max);
    d / amax(a).max(amax(b)).max(1.0)
}

/// Asserts that the objectives of `s` and clarabel's `o` differ by less than `tol`, relative to
/// the oracle's (at least 1).
pub fn assert_objective(s: &Solution, o: &Oracle, tol: f64, what: &str) {
    let dj = (s.objective - o.objective).abs() / o.objective.abs().max(1.0);
    assert!(
        dj < tol,
        "{what}: objective {} vs clarabel's {}",
        s.objective,
        o.objective
    );
}

/// Asserts that `s` and clarabel's `o` agree: status, and for optimal problems the KKT
/// conditions of `s`, the objective, the solution (to `x_tol`, relative) and (when
/// `multipliers`) the multipliers.
pub fn assert_agrees(
    p: &Problem,
    s: &Solution,
    o: &Oracle,
    x_tol: f64,
    multipliers: bool,
    what: &str,
) {
    assert_eq!(s.status, o.status, "{what}: status");
    if s.status != Status::Optimal {
        return;
    }
    assert_kkt(p, s, 1e-7, what);
    assert_objective(s, o, 1e-9, what);
    let dx = rel_diff(&s.x, &o.x);
    assert!(
        dx < x_tol,
        "{what}: x differs by {dx:e} (objectives {} {})\n{:?}\n{:?}",
        s.objective,
        o.objective,
        s.x,
        o.x
    );
    if multipliers {
        let dy = rel_diff(&s.row_multipliers, &o.y);
        let dz = rel_diff(&s.bound_multipliers, &o.z);
        assert!(
            dy < 1e-5 && dz < 1e-5,
            "{what}: multipliers differ by {dy:e} / {dz:e}"
        );
    }
}

/// Asserts the KKT conditions of an optimal solution: feasibility, stationarity
/// `H x + f + A^T y + z = 0`, signs and complementarity of the multipliers.
pub fn assert_kkt(p: &Problem, s: &Solution, tol: f64, what: &str) {
    let (n, m) = (p.n(), p.m());
    let x = nalgebra::DVector::from_column_slice(&s.x);
    let ax = &p.a * &x;
    let scale = 1.0 + amax(&s.x) + amax(&s.row_multipliers) + amax(&s.bound_multipliers);
    let mut g = &p.h * &x + nalgebra::DVector::from_column_slice(&p.f);
    g += p.a.transpose() * nalgebra::DVector::from_column_slice(&s.row_multipliers);
    g += nalgebra::DVector::from_column_slice(&s.bound_multipliers);
    assert!(
        g.amax() < tol * scale * 10.0,
        "{what}: stationarity {:e}",
        g.amax()
    );
    let check = |v: f64, l: f64, u: f64, y: f64, name: String| {
        assert!(
            v >= l - tol * (1.0 + l.abs()) && v <= u + tol * (1.0 + u.abs()),
            "{what}: {name} = {v} outside [{l}, {u}]"
        );
        if y > tol * scale {
            assert!(
                (v - u).abs() <= tol * (1.0 + u.abs()) * 10.0,
                "{what}: {name} has y {y} but is not at its upper bound"
            );
        }
        if y < -tol * scale {
            assert!(
                (v - l).abs() <= tol * (1.0 + l.abs()) * 10.0,
                "{what}: {name} has y {y} but is not at its lower bound"
            );
        }
    };
    for r in 0..m {
        check(
            ax[r],
            p.row_lower[r],
            p.row_upper[r],
            s.row_multipliers[r],
            format!("row {r}"),
        );
    }
    for j in 0..n {
        check(
            s.x[j],
            p.lower[j],
            p.upper[j],
            s.bound_multipliers[j],
            format!("x{j}"),
        );
    }
}

/// A random strictly convex QP with `n` variables and `m` rows, feasible by construction (every
/// bound holds at a random point `x0`), with a linear cost large enough to make many
/// constraints active; row and bound kinds drawn from two-sided, one-sided, equality and free.
pub fn random_feasible(rng: &mut ChaCha8Rng, n: usize, m: usize, equalities: bool) -> Problem {
    let b = DMatrix::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
    let h = b.transpose() * &b + DMatrix::identity(n, n) * 0.1;
    let a = DMatrix::from_fn(m, n, |_, _| rng.random_range(-1.0..1.0));
    let x0: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
    let ax0 = &a * nalgebra::DVector::from_column_slice(&x0);
    let f: Vec<f64> = (0..n).map(|_| rng.random_range(-10.0..10.0)).collect();
    let bounds = |v: f64, rng: &mut ChaCha8Rng| -> (f64, f64) {
        let kind = rng.random_range(0..if equalities { 10 } else { 9 });
        let lo = v - rng.random_range(0.0..1.0);
        let hi = v + rng.random_range(0.0..1.0);
        match kind {
            0..=3 => (lo, hi),
            4 | 5 => (-INF, hi),
            6 | 7 => (lo, INF),
            8 => (-INF, INF),
            _ => (v, v),
        }
    };
    let (mut row_lower, mut row_upper) = (Vec::new(), Vec::new());
    for r in 0..m {
        let (l, u) = bounds(ax0[r], rng);
        row_lower.push(l);
        row_upper.push(u);
    }
    let (mut lower, mut upper) = (Vec::new(), Vec::new());
    for &v in &x0 {
        let (l, u) = bounds(v, rng);
        lower.push(l);
        upper.push(u);
    }
    Problem {
        h,
        a,
        f,
        row_lower,
        row_upper,
        lower,
        upper,
    }
}
