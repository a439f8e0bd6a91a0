//! The dual active-set iteration (see the crate documentation for the method).

use nalgebra::{DMatrix, DVector};

use crate::error::QpError;
use crate::factor::Factorization;
use crate::ldl::Ldl;
use crate::normals::Normals;
use crate::settings::Settings;
use crate::solution::{ActiveConstraint, Constraint, Side, Solution, Status};
use crate::vectors::Vectors;

mod proximal;

/// Where a solve starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WarmStart<'a> {
    /// From the empty working set (the unconstrained minimizer), equalities aside.
    Cold,
    /// From the final working set of this solver's previous solve (cold if there was none, or
    /// if [`Solver::set_matrices`] changed the dimensions since).
    Previous,
    /// From the given constraints (those whose bound is infinite, and those linearly dependent
    /// on the ones before them, are skipped).
    ActiveSet(&'a [ActiveConstraint]),
}

/// One constraint of the working set.
#[derive(Debug, Clone, Copy)]
struct Entry {
    /// Constraint index: bounds `0..n`, rows `n..n + m`.
    c: usize,
    /// `+1` upper side (and equalities), `-1` lower side.
    sign: f64,
    /// Equalities stay in the working set and their multiplier has no sign.
    equality: bool,
}

/// Buffers of a solve, kept between solves to avoid allocation.
#[derive(Debug, Clone, Default)]
struct Work {
    /// The normals of the constraints that entered a working set since the matrices were set.
    normals: Normals,
    ldl: Ldl,
    entries: Vec<Entry>,
    /// Dual iterate of the working set (same order as `entries`).
    lambda: Vec<f64>,
    /// Multipliers of the equality-constrained subproblem.
    star: Vec<f64>,
    /// Gram column of a candidate constraint, then the new row of `L`.
    g: Vec<f64>,
    r: Vec<f64>,
    /// Transformed primal point.
    u: Vec<f64>,
    /// `L^{-T} u`, and every constraint's value `n_c^T u` at it.
    xt: DVector<f64>,
    values: Vec<f64>,
    /// Bounds of every constraint in the transformed variables.
    lo: Vec<f64>,
    up: Vec<f64>,
    /// `|x_w|_inf` of the shift `x_w = L^{-T} L^{-1} f` (the rounding scale of the bounds).
    shift_scale: f64,
    equality: Vec<bool>,
    /// In the working set, or a redundant equality (never a candidate).
    member: Vec<bool>,
}

/// A dense dual active-set QP solver (see the crate documentation).
///
/// ```
/// use dense_qp::{Settings, Solver, Status, Vectors, WarmStart};
/// use nalgebra::DMatrix;
///
/// // min 1/2 (x0^2 + x1^2) - x0 - x1  s.t.  x0 + x1 <= 1,  x0 <= 0.25.
/// let mut solver = Solver::new(Settings::default()).unwrap();
/// solver
///     .set_matrices(&DMatrix::identity(2, 2), &DMatrix::from_row_slice(1, 2, &[1.0, 1.0]))
///     .unwrap();
/// let inf = f64::INFINITY;
/// let v = Vectors {
///     f: &[-1.0, -1.0],
///     row_lower: &[-inf],
///     row_upper: &[1.0],
///     lower: &[-inf, -inf],
///     upper: &[0.25, inf],
/// };
/// let s = solver.solve(&v, WarmStart::Cold).unwrap();
/// assert_eq!(s.status, Status::Optimal);
/// assert!((s.x[0] - 0.25).abs() < 1e-12 && (s.x[1] - 0.75).abs() < 1e-12);
/// // Stationarity: H x + f + A^T y + z = 0.
/// assert!((s.x[1] - 1.0 + s.row_multipliers[0]).abs() < 1e-12);
/// ```
#[derive(Debug, Clone)]
pub struct Solver {
    settings: Settings,
    factor: Option<Factorization>,
    previous: Vec<ActiveConstraint>,
    work: Work,
}

impl Solver {
    /// A solver with validated settings.
    pub fn new(settings: Settings) -> Result<Self, QpError> {
        settings.validate().map_err(QpError::Settings)?;
        Ok(Self {
            settings,
            factor: None,
            previous: Vec::new(),
            work: Work::default(),
        })
    }

    /// The settings.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// Sets `H` (`n x n`, symmetric positive definite; its lower triangle is read) and `A`
    /// (`m x n`): factors `H` and transforms the rows, once for every later solve.
    pub fn set_matrices(&mut self, h: &DMatrix<f64>, a: &DMatrix<f64>) -> Result<(), QpError> {
        self.set_matrices_proximal(h, a, &vec![0.0; h.nrows()])
    }

    /// As [`Solver::set_matrices`] for an `H` that is only positive semidefinite, e.g. zero on
    /// the slack variables of an exact penalty: `H + diag(prox)` must be positive definite.
    /// Every solve then runs proximal-point iterations, `min 1/2 x^T H x + f^T x +
    /// 1/2 sum_j prox_j (x_j - c_j)^2` with the centre `c` moved to each solution (each warm
    /// started from the one before, all on the one factorization), and returns the solution of
    /// the QP with `H` itself.
    pub fn set_matrices_proximal(
        &mut self,
        h: &DMatrix<f64>,
        a: &DMatrix<f64>,
        prox: &[f64],
    ) -> Result<(), QpError> {
        let fz = Factorization::new(h, a, prox)?;
        if self
            .factor
            .as_ref()
            .is_none_or(|old| (old.n, old.m) != (fz.n, fz.m))
        {
            self.previous.clear();
        }
        self.work.normals.reset(&fz);
        self.factor = Some(fz);
        Ok(())
    }

    /// The optimum of the QP `(h, a, v)` if the working set `guess` is optimal for it, found by
    /// one KKT system in the variables the guess leaves free (`guess.rs`), without
    /// factoring `h`; `None` when the guess is not optimal (then [`Solver::set_matrices`] and
    /// [`Solver::solve`], warm started from the guess, solve it). The solver's matrices and
    /// working set are left as they are.
    ///
    /// `h` must be positive semidefinite (its lower triangle is read): this is not checked, and
    /// on a non-convex QP a guess that passes is a KKT point only.
    pub fn solve_on_guess(
        &self,
        h: &DMatrix<f64>,
        a: &DMatrix<f64>,
        v: &Vectors<'_>,
        guess: &[ActiveConstraint],
    ) -> Result<Option<Solution>, QpError> {
        let n = crate::factor::check_shapes(h, a)?;
        v.check(n, a.nrows())?;
        Ok(crate::guess::on_guess(h, a, v, guess, &self.settings))
    }

    /// Variables and rows of the matrices set, if any.
    pub fn dimensions(&self) -> Option<(usize, usize)> {
        self.factor.as_ref().map(|f| (f.n, f.m))
    }

    /// Solves the QP with the matrices of [`Solver::set_matrices`] and the vectors `v`.
    pub fn solve(&mut self, v: &Vectors<'_>, warm: WarmStart<'_>) -> Result<Solution, QpError> {
        let fz = self.factor.as_ref().ok_or(QpError::NotSetUp)?;
        let (n, m) = (fz.n, fz.m);
        v.check(n, m)?;
        let start: Vec<ActiveConstraint> = match warm {
            WarmStart::Cold => Vec::new(),
            WarmStart::Previous => std::mem::take(&mut self.previous),
            WarmStart::ActiveSet(set) => {
                if let Some(bad) = set.iter().find(|a| index_of(a.constraint, n, m).is_none()) {
                    return Err(QpError::UnknownConstraint {
                        constraint: bad.constraint,
                        n,
                        m,
                    });
                }
                set.to_vec()
            }
        };
        let settings = self.settings;
        let work = &mut self.work;
        let solution = match &fz.prox {
            None => work.solve_once(fz, &settings, v, v.f, Start::Set(&start), settings.max_iter),
            Some(_) => {
                let mut solution = work.proximal(fz, &settings, v, &start);
                let mut iterations = solution.iterations;
                // A stalled solve again with stronger proximal weights ([`Settings::
                // prox_escalations`]), on the same H and A, from the same start.
                for _ in 0..settings.prox_escalations {
                    if solution.status != Status::IterationLimit {
                        break;
                    }
                    let Some(fz) = self.factor.as_ref() else {
                        break;
                    };
                    let stronger = fz.with_stronger_prox(settings.prox_escalation_factor)?;
                    work.normals.reset(&stronger);
                    let fz = self.factor.insert(stronger);
                    solution = work.proximal(fz, &settings, v, &start);
                    iterations += solution.iterations;
                }
                solution.iterations = iterations;
                solution
            }
        };
        self.previous.clone_from(&solution.active_set);
        Ok(solution)
    }
}

/// A working set in a canonical order (constraint, upper side), to compare two of them.
fn sorted_set(set: &[ActiveConstraint]) -> Vec<(Constraint, bool)> {
    let mut v: Vec<(Constraint, bool)> = set
        .iter()
        .map(|a| (a.constraint, a.side == Side::Upper))
        .collect();
    v.sort_unstable();
    v
}

/// The index of a constraint in the solver's numbering (bounds first, then rows).
fn index_of(c: Constraint, n: usize, m: usize) -> Option<usize> {
    match c {
        Constraint::Bound(j) if j < n => Some(j),
        Constraint::Row(r) if r < m => Some(n + r),
        _ => None,
    }
}

/// A constraint whose lower bound exceeds its upper one.
struct Crossed;

/// Where one dual active-set solve starts.
#[derive(Clone, Copy)]
enum Start<'a> {
    /// Equalities and then the given constraints enter an empty working set.
    Set(&'a [ActiveConstraint]),
    /// The working set, factorization and multipliers of the solve before (the same matrices and
    /// bounds, another linear cost: a proximal iteration).
    Resume,
}

impl Work {
    /// One dual active-set solve with linear cost `f` (the vectors' own, or a proximal shift of
    /// it) from the working set `start`.
    fn solve_once(
        &mut self,
        fz: &Factorization,
        settings: &Settings,
        v: &Vectors<'_>,
        f: &[f64],
        start: Start<'_>,
        max_iter: usize,
    ) -> Solution {
        let w = fz.forward(f);
        let (status, iterations) = match start {
            Start::Set(set) => match self.prepare(fz, v, &w) {
                Err(Crossed) => (Status::PrimalInfeasible, 0),
                Ok(()) => match self.enter(fz, settings, set) {
                    Ok(()) => iterate(fz, settings, max_iter, self),
                    Err(status) => (status, 0),
                },
            },
            Start::Resume => {
                self.set_bounds(fz, v, &w);
                iterate(fz, settings, max_iter, self)
            }
        };
        self.solution(fz, v, &w, status, iterations)
    }

    /// Sizes the buffers and computes every constraint's bounds in the transformed variables:
    /// `a_c^T x = n_c^T u - n_c^T w`, so a bound `b` on `a_c^T x` is `b + n_c^T w` on
    /// `n_c^T u`.
    fn prepare(
        &mut self,
        fz: &Factorization,
        v: &Vectors<'_>,
        w: &DVector<f64>,
    ) -> Result<(), Crossed> {
        let (n, total) = (fz.n, fz.n + fz.m);
        self.ldl.reset(n);
        self.entries.clear();
        self.lambda.clear();
        for buf in [&mut self.star, &mut self.g, &mut self.r, &mut self.u] {
            buf.clear();
            buf.resize(n, 0.0);
        }
        self.xt = DVector::zeros(n);
        self.values.resize(total, 0.0);
        self.equality.resize(total, false);
        self.member.clear();
        self.member.resize(total, false);
        let mut crossed = false;
        for c in 0..total {
            let (l, u) = v.bounds_of(c);
            crossed |= l > u;
            self.equality[c] = l == u && l.is_finite();
        }
        self.set_bounds(fz, v, w);
        if crossed {
            Err(Crossed)
        } else {
            Ok(())
        }
    }

    /// The bounds in the transformed variables for linear cost `f` (`w = L^{-1} f`): the
    /// shift `n_c^T w = a_c^T L^{-T} w` of every constraint.
    fn set_bounds(&mut self, fz: &Factorization, v: &Vectors<'_>, w: &DVector<f64>) {
        let total = fz.n + fz.m;
        self.lo.resize(total, 0.0);
        self.up.resize(total, 0.0);
        fz.back(w.as_slice(), &mut self.xt);
        fz.values(self.xt.as_slice(), &mut self.values);
        self.shift_scale = self.xt.amax();
        for c in 0..total {
            let (l, u) = v.bounds_of(c);
            self.lo[c] = l + self.values[c];
            self.up[c] = u + self.values[c];
        }
    }

    /// The right-hand side `e` of working-set entry `e` as a `<=` constraint `sign n^T u <= e`.
    fn rhs(&self, e: &Entry) -> f64 {
        if e.sign > 0.0 {
            self.up[e.c]
        } else {
            -self.lo[e.c]
        }
    }

    /// Tries to bring constraint `c` (side `sign`) into the working set with multiplier `lambda`.
    /// When its normal depends linearly on the working set (or the set is full), it is not
    /// added and `r` holds the coefficients `N_W n_c = G r` of that dependence, signed as the
    /// entries.
    fn try_add(
        &mut self,
        fz: &Factorization,
        c: usize,
        sign: f64,
        equality: bool,
        lambda: f64,
        pivot_tol: f64,
    ) -> bool {
        let k = self.entries.len();
        self.normals.ensure(fz, c);
        for (g, e) in self.g.iter_mut().zip(&self.entries) {
            *g = sign * e.sign * self.normals.gram(fz, e.c, c);
        }
        let schur = self.ldl.new_row(&self.g[..k], &mut self.r);
        let norm2 = self.normals.norm2(c);
        let pivot = norm2 - schur;
        if self.ldl.is_full() || pivot <= pivot_tol * norm2 {
            self.ldl.back(&mut self.r[..k]);
            return false;
        }
        self.ldl.push(&self.r, pivot);
        self.entries.push(Entry { c, sign, equality });
        self.lambda.push(lambda);
        self.member[c] = true;
        true
    }

    /// Removes working-set entry `p`.
    fn remove(&mut self, p: usize) {
        self.ldl.remove(p);
        self.member[self.entries[p].c] = false;
        self.entries.remove(p);
        self.lambda.remove(p);
    }

    /// `u = -sum_i lambda_i sign_i n_i`.
    fn primal_point(&mut self, fz: &Factorization) {
        self.u.fill(0.0);
        for (e, &l) in self.entries.iter().zip(&self.lambda) {
            let s = fz.start(e.c);
            let coef = -l * e.sign;
            for (u, a) in self.u[s..].iter_mut().zip(&self.normals.normal(e.c)[s..]) {
                *u += coef * a;
            }
        }
    }

    /// The most violated constraint outside the working set, if any exceeds `tol` plus the
    /// rounding of its own test.
    ///
    /// A constraint's violation is `a_c^T x_t - (b_c + a_c^T x_w)` with `x_t = L^{-T} u` and
    /// `x_w = L^{-T} L^{-1} f`: a difference of two sums whose terms reach
    /// `|a_c|_1 max(|x_t|_inf, |x_w|_inf)`. When `H` is nearly flat along a direction with a
    /// linear cost (an input with curvature from a regularization only), `x_w` is far out
    /// (1e5 on the supervisory upper layer's QPs) and that difference carries a rounding error
    /// far above an absolute `tol`. A violation below that level is no violation: at a
    /// degenerate vertex whose dependent constraints are consistent to rounding only, counting
    /// it made two of them trade places along the null direction without end (`u` unchanged,
    /// each showing 1e-12 when the other was in the working set).
    fn most_violated(&mut self, fz: &Factorization, tol: f64) -> Option<(usize, Side)> {
        let mut best = None;
        let mut worst = 0.0;
        fz.back(&self.u, &mut self.xt);
        fz.values(self.xt.as_slice(), &mut self.values);
        let rounding = f64::EPSILON * self.xt.amax().max(self.shift_scale);
        for c in 0..self.lo.len() {
            if self.member[c] {
                continue;
            }
            let s = self.values[c];
            let floor = tol + rounding * fz.norm1[c];
            let (over, under) = (s - self.up[c], self.lo[c] - s);
            if over > floor && over > worst {
                worst = over;
                best = Some((c, Side::Upper));
            }
            if under > floor && under > worst {
                worst = under;
                best = Some((c, Side::Lower));
            }
        }
        best
    }

    /// The solution of the current working set and dual iterate.
    fn solution(
        &mut self,
        fz: &Factorization,
        v: &Vectors<'_>,
        w: &DVector<f64>,
        status: Status,
        iterations: usize,
    ) -> Solution {
        let n = fz.n;
        self.primal_point(fz);
        let x = fz.primal(&self.u, w);
        let mut bound_multipliers = vec![0.0; n];
        let mut row_multipliers = vec![0.0; fz.m];
        let mut active_set = Vec::with_capacity(self.entries.len());
        for (e, &l) in self.entries.iter().zip(&self.lambda) {
            let l = if e.equality { l } else { l.max(0.0) };
            let (constraint, slot) = if e.c < n {
                (Constraint::Bound(e.c), &mut bound_multipliers[e.c])
            } else {
                (Constraint::Row(e.c - n), &mut row_multipliers[e.c - n])
            };
            *slot = e.sign * l;
            let side = if e.sign > 0.0 {
                Side::Upper
            } else {
                Side::Lower
            };
            active_set.push(ActiveConstraint { constraint, side });
        }
        let objective = fz.objective(&x, v.f);
        Solution {
            status,
            x,
            row_multipliers,
            bound_multipliers,
            active_set,
            objective,
            iterations,
        }
    }
}

impl Work {
    /// Equalities and the warm-start set into the working set (zero multipliers); an inconsistent
    /// equality makes the problem infeasible.
    fn enter(
        &mut self,
        fz: &Factorization,
        settings: &Settings,
        start: &[ActiveConstraint],
    ) -> Result<(), Status> {
        let work = self;
        let (n, m) = (fz.n, fz.m);
        let pivot_tol = settings.pivot_tol;
        // Equalities first: they never leave. A dependent one is redundant when consistent with the
        // ones before it, otherwise the problem is infeasible.
        for c in 0..n + m {
            if !work.equality[c] || work.try_add(fz, c, 1.0, true, 0.0, pivot_tol) {
                continue;
            }
            let k = work.entries.len();
            let combined: f64 = (0..k).map(|i| work.r[i] * work.rhs(&work.entries[i])).sum();
            if (work.up[c] - combined).abs() > settings.primal_tol {
                return Err(Status::PrimalInfeasible);
            }
            work.member[c] = true;
        }
        for a in start {
            let Some(c) = index_of(a.constraint, n, m) else {
                continue;
            };
            let bound = match a.side {
                Side::Upper => work.up[c],
                Side::Lower => work.lo[c],
            };
            if work.member[c] || work.equality[c] || !bound.is_finite() {
                continue;
            }
            work.try_add(fz, c, a.side.sign(), false, 0.0, pivot_tol);
        }
        Ok(())
    }
}

/// Dual active-set steps until optimal, infeasible or out of iterations.
fn iterate(
    fz: &Factorization,
    settings: &Settings,
    max_iter: usize,
    work: &mut Work,
) -> (Status, usize) {
    let pivot_tol = settings.pivot_tol;
    let mut iterations = 0;
    loop {
        if iterations >= max_iter {
            return (Status::IterationLimit, iterations);
        }
        iterations += 1;
        let k = work.entries.len();
        // The equality-constrained subproblem on the working set: G lambda* = -e.
        for i in 0..k {
            work.star[i] = -work.rhs(&work.entries[i]);
        }
        work.ldl.solve(&mut work.star[..k]);
        // Dual infeasible: step towards lambda* until the first multiplier reaches zero.
        let mut block: Option<(usize, f64)> = None;
        for i in 0..k {
            let (l, s) = (work.lambda[i], work.star[i]);
            if work.entries[i].equality || s >= -settings.dual_tol {
                continue;
            }
            let t = l / (l - s);
            if block.is_none_or(|(_, b)| t < b) {
                block = Some((i, t));
            }
        }
        if let Some((p, t)) = block {
            for i in 0..k {
                work.lambda[i] += t * (work.star[i] - work.lambda[i]);
            }
            work.remove(p);
            continue;
        }
        for i in 0..k {
            let s = work.star[i];
            work.lambda[i] = if work.entries[i].equality {
                s
            } else {
                s.max(0.0)
            };
        }
        work.primal_point(fz);
        let Some((j, side)) = work.most_violated(fz, settings.primal_tol) else {
            return (Status::Optimal, iterations);
        };
        // Bring j in; while its normal depends on the working set, move along the null
        // direction (lambda_j up, lambda_W down by the dependence coefficients, u unchanged)
        // until a multiplier reaches zero and drop that constraint.
        let mut lambda_j = 0.0;
        while !work.try_add(fz, j, side.sign(), false, lambda_j, pivot_tol) {
            let k = work.entries.len();
            let mut block: Option<(usize, f64)> = None;
            for i in 0..k {
                let r = work.r[i];
                if work.entries[i].equality || r <= settings.dual_tol {
                    continue;
                }
                let t = work.lambda[i] / r;
                if block.is_none_or(|(_, b)| t < b) {
                    block = Some((i, t));
                }
            }
            // No multiplier blocks: the dual is unbounded, no point satisfies W and j.
            let Some((p, t)) = block else {
                return (Status::PrimalInfeasible, iterations);
            };
            for i in 0..k {
                work.lambda[i] -= t * work.r[i];
            }
            lambda_j += t;
            work.remove(p);
        }
    }
}
