//! The condensed path against the sparse one on the QPs of one solve: the figures `ies bench`
//! reports per instance kind (speed-up, largest difference of the solutions, SQP iterations).

use super::report::{SolveReport, SolveStatus};
use crate::qp::{ClarabelQp, QpData, QpSolution, QpStatus};

/// What [`compare_qp_paths`](super::compare_qp_paths) measured.
#[derive(Debug, Clone, PartialEq)]
pub struct QpComparison {
    /// QPs solved both ways.
    pub qps: usize,
    /// QPs the condensed path did not solve (sent to the sparse backend).
    pub fallbacks: usize,
    /// Why the condensed path failed on each of them (the typed failure, printed).
    pub fallback_reasons: Vec<String>,
    /// Median over the QPs of the sparse backend's wall time over the condensed path's
    /// (condensing and expansion included).
    pub speedup: f64,
    /// Wall time of the QPs on the condensed path and on the sparse backend, seconds (sums).
    pub condensed_time: f64,
    /// See [`Self::condensed_time`].
    pub sparse_time: f64,
    /// Largest difference of the two steps over the QPs, `||d_c - d_s||_inf / (1 +
    /// ||d_s||_inf)` in the problem's typical magnitudes. The differences are taken against
    /// clarabel at [`ORACLE_QP_TOL`] (or the SQP's tolerance, if tighter), the oracle, and
    /// against the timed solve at the SQP's own tolerance where the oracle does not solve a QP.
    /// Along the nearly flat directions of the Gauss-Newton Hessians (an input with curvature
    /// from the regularization only) an interior point stopped at 1e-9 leaves step errors far
    /// above its tolerance, at the same objective to 1e-10.
    pub max_rel_diff: f64,
    /// Largest relative difference of the two QP objectives.
    pub max_rel_objective_diff: f64,
    /// Largest difference of the multipliers of the initial-state and dynamics rows (the ones
    /// the SQP carries between iterations), `||y_c - y_s||_inf / (1 + ||y_s||_inf)`, each in its
    /// state's typical magnitude.
    pub max_rel_multiplier_diff: f64,
    /// QPs the oracle did not solve (compared with the timed sparse solve instead).
    pub oracle_failures: usize,
    /// QPs convex only in condensed form (a stage block holding the curvature as it is not
    /// positive definite, [`Convexity::Condensed`](super::Convexity::Condensed)), which the
    /// sparse backend cannot solve: solved on the condensed path alone, not in the figures.
    pub not_comparable: usize,
    /// SQP iterations of the solve (on the condensed steps).
    pub sqp_iterations: usize,
    /// How the solve ended.
    pub status: SolveStatus,
}

/// The tolerance of the oracle the condensed steps are compared with: a decade below the
/// engine's [`ENGINE_QP_TOL`](crate::qp::ENGINE_QP_TOL). At 1e-9 clarabel's own error was the
/// difference: `ies bench --kinds fast1` 3.1e-7 against the oracle at 1e-9, 3.1e-9 at 1e-10,
/// 3.1e-11 at 1e-12, the condensed QP's objective the lower one (by 1.2e-10 relative).
pub const ORACLE_QP_TOL: f64 = 1e-10;

/// Collects the pairs of solutions of one solve.
#[derive(Debug)]
pub(super) struct Observer {
    scale: Vec<f64>,
    /// Typical magnitude of each equality row's state.
    eq_scale: Vec<f64>,
    ratios: Vec<f64>,
    condensed_time: f64,
    sparse_time: f64,
    max_rel_diff: f64,
    max_rel_objective_diff: f64,
    max_rel_multiplier_diff: f64,
    fallbacks: usize,
    fallback_reasons: Vec<String>,
    /// The accurate sparse solve the differences are taken against.
    pub oracle: ClarabelQp,
    oracle_failures: usize,
    not_comparable: usize,
}

impl Observer {
    /// An observer of a solve whose decision vector has the typical magnitudes `scale` and whose
    /// initial-state and dynamics rows those of `eq_scale`, with the oracle at `oracle_tol`.
    pub fn new(scale: Vec<f64>, eq_scale: Vec<f64>, oracle_tol: f64) -> Self {
        Self {
            scale,
            eq_scale,
            ratios: Vec::new(),
            condensed_time: 0.0,
            sparse_time: 0.0,
            max_rel_diff: 0.0,
            max_rel_objective_diff: 0.0,
            max_rel_multiplier_diff: 0.0,
            fallbacks: 0,
            fallback_reasons: Vec::new(),
            oracle: ClarabelQp::with_tolerance(oracle_tol),
            oracle_failures: 0,
            not_comparable: 0,
        }
    }

    /// A QP solved both ways (the condensed solution's `solve_time` is its wall time), with the
    /// oracle's solution of it if it solved it.
    pub fn record(
        &mut self,
        qp: &QpData,
        condensed: &QpSolution,
        timed: &QpSolution,
        sparse_time: f64,
        oracle: Option<QpSolution>,
    ) {
        let oracle = oracle.filter(|s| s.status == QpStatus::Solved);
        if oracle.is_none() {
            self.oracle_failures += 1;
        }
        let sparse = oracle.as_ref().unwrap_or(timed);
        self.ratios
            .push(sparse_time / condensed.solve_time.max(1e-12));
        self.condensed_time += condensed.solve_time;
        self.sparse_time += sparse_time;
        let (mut diff, mut size) = (0.0f64, 0.0f64);
        for ((c, s), sc) in condensed.x.iter().zip(&sparse.x).zip(&self.scale) {
            diff = diff.max((c - s).abs() / sc);
            size = size.max(s.abs() / sc);
        }
        self.max_rel_diff = self.max_rel_diff.max(diff / (1.0 + size));
        let (mut diff, mut size) = (0.0f64, 0.0f64);
        for ((c, s), sc) in condensed.y.iter().zip(&sparse.y).zip(&self.eq_scale) {
            diff = diff.max((c - s).abs() * sc);
            size = size.max(s.abs() * sc);
        }
        self.max_rel_multiplier_diff = self.max_rel_multiplier_diff.max(diff / (1.0 + size));
        let (oc, os) = (qp.objective(&condensed.x), qp.objective(&sparse.x));
        self.max_rel_objective_diff = self
            .max_rel_objective_diff
            .max((oc - os).abs() / (1.0 + os.abs()));
    }

    /// A QP convex only in condensed form, which the sparse backend cannot solve.
    pub fn not_comparable(&mut self) {
        self.not_comparable += 1;
    }

    /// A QP the condensed path did not solve.
    pub fn fallback(&mut self, reason: String) {
        self.fallbacks += 1;
        self.fallback_reasons.push(reason);
    }

    /// The figures of the pairs recorded in a solve that ended with `report`.
    pub fn finish(self, report: &SolveReport) -> QpComparison {
        let mut ratios = self.ratios;
        ratios.sort_by(f64::total_cmp);
        let speedup = match ratios.len() {
            0 => f64::NAN,
            n if n % 2 == 1 => ratios[n / 2],
            n => 0.5 * (ratios[n / 2 - 1] + ratios[n / 2]),
        };
        QpComparison {
            qps: ratios.len(),
            fallbacks: self.fallbacks,
            fallback_reasons: self.fallback_reasons,
            speedup,
            condensed_time: self.condensed_time,
            sparse_time: self.sparse_time,
            max_rel_diff: self.max_rel_diff,
            max_rel_objective_diff: self.max_rel_objective_diff,
            max_rel_multiplier_diff: self.max_rel_multiplier_diff,
            oracle_failures: self.oracle_failures,
            not_comparable: self.not_comparable,
            sqp_iterations: report.stats.sqp_iterations,
            status: report.status.clone(),
        }
    }
}
