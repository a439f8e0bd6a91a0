//! Our SQP on an instance: repeated solves from the instance's initial guess, their median and
//! 95th percentile wall time and where the time went.

use std::time::Instant;

use controllers::export::{DescribeObjective, ExportModel};
use mpc::{Ocp, Plan, SolveStats, SolveStatus, Sqp, SqpSettings, StageInput};

use serde::Serialize;

use super::error::BenchError;

/// Our solver's figures on one instance.
#[derive(Debug, Clone, Serialize)]
pub struct OursFigures {
    /// How our solves ended (`Converged`, or why not: then the times are those of the
    /// iteration limit or the failure and the costs do not compare).
    pub status: String,
    /// The QP path of these solves (`sparse` or `condensed`, `ies bench --qp-path`).
    pub qp_path: &'static str,
    /// Solve times, ms.
    pub solve_ms: Vec<f64>,
    /// Median, ms.
    pub median_ms: f64,
    /// 95th percentile, ms.
    pub p95_ms: f64,
    /// SQP iterations of one solve.
    pub sqp_iterations: usize,
    /// SQP iterations per solve, median over the repeats.
    pub sqp_iterations_median: f64,
    /// QPs of one solve the condensed path did not solve (sent to clarabel).
    pub qp_fallbacks: usize,
    /// QP iterations of one solve (the dense solver's working-set changes, or clarabel's
    /// interior-point iterations), summed over its QPs.
    pub qp_iterations: u32,
    /// Share of the solve time in the QP backend (its own timer), over all repeats.
    pub qp_share: f64,
    /// Share in linearization and assembly (AD through RK4, Hessian blocks).
    pub linearize_share: f64,
    /// Share elsewhere (line search merit evaluations, QP data hand-over, warm start, plan).
    pub other_share: f64,
    /// Optimal cost.
    pub cost: f64,
}

/// Median of `v` (the mean of the middle two for an even count).
pub fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    }
}

/// Nearest-rank percentile `q` in (0, 1].
pub fn percentile(v: &[f64], q: f64) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let rank = ((q * s.len() as f64).ceil() as usize).clamp(1, s.len());
    s[rank - 1]
}

/// `repeats` solves of `ocp` on `input` after one warm-up solve (which sets up the QP
/// structure, as IPOPT's first call does its own), each from `start` or the cold guess.
pub fn time_ours<D, O>(
    ocp: &Ocp<D, O>,
    input: &StageInput,
    start: Option<&Plan>,
    settings: SqpSettings,
    repeats: usize,
) -> Result<OursFigures, BenchError>
where
    D: ExportModel,
    O: DescribeObjective + Clone,
{
    let mut sqp = Sqp::new(ocp.clone(), settings).map_err(mpc::ProblemError::from)?;
    let begin = |sqp: &mut Sqp<D, O>| -> Result<(), BenchError> {
        sqp.reset();
        if let Some(p) = start {
            sqp.set_initial_point(p)?;
        }
        Ok(())
    };
    begin(&mut sqp)?;
    sqp.solve(input)?;
    let mut times = Vec::with_capacity(repeats);
    let mut stats: Vec<SolveStats> = Vec::with_capacity(repeats);
    let mut cost = f64::NAN;
    let mut status = SolveStatus::Converged;
    for _ in 0..repeats {
        begin(&mut sqp)?;
        let start = Instant::now();
        let rep = sqp.solve(input)?;
        times.push(1e3 * start.elapsed().as_secs_f64());
        if rep.status != SolveStatus::Converged {
            status = rep.status.clone();
        }
        cost = rep.plan.cost;
        stats.push(rep.stats);
    }
    let total: f64 = stats.iter().map(|s| s.total_time).sum();
    let share = |f: &dyn Fn(&SolveStats) -> f64| stats.iter().map(f).sum::<f64>() / total;
    Ok(OursFigures {
        status: format!("{status:?}"),
        qp_path: settings.qp_path.name(),
        median_ms: median(&times),
        p95_ms: percentile(&times, 0.95),
        solve_ms: times,
        sqp_iterations: stats[0].sqp_iterations,
        sqp_iterations_median: median(
            &stats
                .iter()
                .map(|s| s.sqp_iterations as f64)
                .collect::<Vec<_>>(),
        ),
        qp_fallbacks: stats[0].qp_fallbacks,
        qp_iterations: stats[0].qp_iterations,
        qp_share: share(&|s| s.qp_time),
        linearize_share: share(&|s| s.linearize_time),
        other_share: share(&|s| s.total_time - s.qp_time - s.linearize_time),
        cost,
    })
}
