//! The study's result types: which controller ran, what one run's summary holds, and the
//! summary of one (seed, capacity) realization. `run` fills them, `tables`, `plots` and
//! `aggregate` read them; none of those modules imports another for its types.
//!
//! Everything measured in wall-clock time (closed-loop wall times, solve times per agent) is kept
//! apart in [`RunTimings`] and written to `timings.json`, so that `summary.json` and `tables.md`
//! depend only on the computation (two processes that ran the same runs write them
//! byte-for-byte equal: the property `ies merge` is tested on).

use std::collections::BTreeMap;
use std::fmt;
use std::str::FromStr;

use controllers::closed_loop::{
    plans_at_slow_sample, QP_FALLBACKS_METRIC, UPPER_CONVERGED_METRIC, UPPER_ITERATIONS_METRIC,
    UPPER_PLAN_METRIC,
};
use controllers::problems::Problem;
use serde::{Deserialize, Serialize};

use crate::closed_loop::{Record, RunOutput};
use crate::kpi::FinalKpis;

/// Communication step of every run, s (the paper's fast sample).
pub const STEP_S: f64 = 5.0;

pub use crate::controller_name::UnknownController;

/// A controller the study can run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub enum Kind {
    /// One of the paper's problems P1 .. P4.
    Problem(Problem),
    /// The day-ahead plan applied open loop.
    Schedule,
}

impl Kind {
    /// `P1` .. `P4` or `schedule`.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Problem(p) => p.name(),
            Kind::Schedule => "schedule",
        }
    }
}

impl fmt::Display for Kind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Kind {
    type Err = UnknownController;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if s.trim().eq_ignore_ascii_case("schedule") {
            return Ok(Kind::Schedule);
        }
        s.parse::<Problem>()
            .map(Kind::Problem)
            .map_err(|_| UnknownController(s.to_string()))
    }
}

/// Solve-time statistics of one agent.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SolveTimeStats {
    /// Solves reported.
    pub solves: u64,
    /// Mean solve time, s.
    pub mean_s: f64,
    /// Longest solve time, s.
    pub max_s: f64,
    /// The agent's budget, s: its sample time ([`budget_s`]).
    pub budget_s: f64,
    /// Solves longer than the budget.
    pub over_budget: u64,
}

/// The solve-time budget of an agent, s: its sample time. The agents that plan at the slow
/// sample (P1's slow EMPC `slow`, the supervisory upper layer `upper` of P2 to P4) have 60 s;
/// every other agent (P1's fast agents, the supervisory lower layers) acts every 5 s.
pub fn budget_s(agent: &str) -> f64 {
    if plans_at_slow_sample(agent) {
        60.0
    } else {
        STEP_S
    }
}

/// Iteration statistics of the cooperating agents (the paper's Table 7), over the calls that
/// iterated (`Decision.iterations > 0`).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct IterationStats {
    /// Mean iterations per iterating call.
    pub mean: f64,
    /// Fewest.
    pub min: u32,
    /// Most.
    pub max: u32,
    /// Calls that iterated.
    pub calls: u64,
}

/// SQP iterations of the supervisory upper layer over the samples at which it solved (every
/// 60 s), and how many of those solves converged to the SQP's tolerance.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct UpperLayerStats {
    /// Samples at which the upper layer solved.
    pub solves: u64,
    /// Mean SQP iterations per solve.
    pub mean_iterations: f64,
    /// Most SQP iterations of one solve.
    pub max_iterations: f64,
    /// Solves that converged.
    pub converged: u64,
}

impl UpperLayerStats {
    /// The statistics over `records`, or `None` when the controller reports no upper layer.
    pub fn of(records: &[Record]) -> Option<Self> {
        let metric = |r: &Record, name: &str| {
            r.decision
                .metrics
                .iter()
                .find(|(n, _)| n == name)
                .map(|(_, v)| *v)
        };
        let mut s = Self::default();
        let mut reported = false;
        let mut total = 0.0;
        for r in records {
            let Some(it) = metric(r, UPPER_ITERATIONS_METRIC) else {
                continue;
            };
            reported = true;
            if it > 0.0 {
                s.solves += 1;
                total += it;
                s.max_iterations = s.max_iterations.max(it);
                if metric(r, UPPER_CONVERGED_METRIC) == Some(1.0) {
                    s.converged += 1;
                }
            }
        }
        if s.solves > 0 {
            s.mean_iterations = total / s.solves as f64;
        }
        reported.then_some(s)
    }
}

/// Where a supervisory controller's power deviation comes from: E_p's terms split at the upper
/// layer's plan (`upper P_sl plan kW`, the plan's P_sl at each 5 s sample), by the triangle
/// inequality `|P_sl - I| <= |plan - I| + |P_sl - plan|` with `I` the instruction.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct PowerSplit {
    /// Sum of `|plan - I|`, kW: the upper layer's plan against the instruction (its 60 s
    /// sample-and-hold of a changing instruction and its trade-offs).
    pub upper_plan_kw: f64,
    /// Sum of `|P_sl - plan|`, kW: the lower layer's tracking of the plan.
    pub lower_tracking_kw: f64,
}

impl PowerSplit {
    /// The split over `records` (terms sampled as E_p's: every record after the first), or
    /// `None` when the controller reports no upper plan.
    pub fn of(records: &[Record]) -> Option<Self> {
        let mut split = Self::default();
        let mut terms = 0;
        for r in records.iter().skip(1) {
            let plan = r
                .decision
                .metrics
                .iter()
                .find(|(name, _)| name == UPPER_PLAN_METRIC)
                .map(|(_, v)| *v);
            if let Some(plan) = plan {
                split.upper_plan_kw += (plan - r.instruction_kw).abs();
                split.lower_tracking_kw += (r.p_sl - plan).abs();
                terms += 1;
            }
        }
        (terms > 0).then_some(split)
    }
}

/// The records that carry a controller call (every one but the last, which has no action).
fn calls(out: &RunOutput) -> &[Record] {
    &out.records[..out.records.len().saturating_sub(1)]
}

/// QPs of `out`'s controller calls that the condensed path sent to clarabel (its
/// [`QP_FALLBACKS_METRIC`] summed; 0 when the controller does not report it).
pub fn qp_fallbacks(out: &RunOutput) -> u64 {
    calls(out)
        .iter()
        .flat_map(|r| &r.decision.metrics)
        .filter(|(name, _)| name == QP_FALLBACKS_METRIC)
        .map(|&(_, v)| v as u64)
        .sum()
}

/// The results of one controller at one capacity.
#[derive(Debug, Clone, Serialize)]
pub struct ProblemSummary {
    /// The indices of eq. (14) (`E_p`, `E_t`, `E_e`, `E_glb`, `delta_c_es`) and the extra
    /// `E_e_linear_fine`.
    #[serde(flatten)]
    pub kpis: FinalKpis,
    /// E_glb as a percentage of P4's (when P4 ran).
    pub percent_of_p4: Option<f64>,
    /// Iteration statistics (P1's fast cooperating agents: coordination rounds, the paper's c).
    pub iterations: IterationStats,
    /// SQP iterations of the upper layer (supervisory controllers only).
    pub upper_layer: Option<UpperLayerStats>,
    /// Fallbacks to the shifted previous plan, summed over the run.
    pub fallbacks: u64,
    /// QPs the condensed path did not solve and sent to clarabel, summed over the run.
    pub qp_fallbacks: u64,
    /// E_p split at the upper layer's plan (supervisory controllers only).
    pub power_split: Option<PowerSplit>,
    /// Control steps.
    pub steps: u64,
}

impl ProblemSummary {
    /// Summarizes `out`.
    pub fn of(out: &RunOutput) -> Self {
        let calls = calls(out);
        let iterating: Vec<u32> = calls
            .iter()
            .map(|r| r.decision.iterations)
            .filter(|&i| i > 0)
            .collect();
        let iterations = if iterating.is_empty() {
            IterationStats::default()
        } else {
            IterationStats {
                mean: iterating.iter().map(|&i| f64::from(i)).sum::<f64>() / iterating.len() as f64,
                min: iterating.iter().copied().min().unwrap_or(0),
                max: iterating.iter().copied().max().unwrap_or(0),
                calls: iterating.len() as u64,
            }
        };
        Self {
            kpis: out.kpis,
            percent_of_p4: None,
            iterations,
            upper_layer: UpperLayerStats::of(calls),
            fallbacks: calls.iter().map(|r| u64::from(r.decision.fallbacks)).sum(),
            qp_fallbacks: qp_fallbacks(out),
            power_split: PowerSplit::of(&out.records),
            steps: calls.len() as u64,
        }
    }
}

/// What one run measured in wall-clock time (`timings.json`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RunTimings {
    /// Wall time of the closed loop, s.
    pub wall_time_s: f64,
    /// Solve times per agent.
    pub solve_times: BTreeMap<String, SolveTimeStats>,
}

impl RunTimings {
    /// The solve times of `out`'s calls and the loop's wall time.
    pub fn of(out: &RunOutput, wall_time_s: f64) -> Self {
        let mut solve_times: BTreeMap<String, SolveTimeStats> = BTreeMap::new();
        for (agent, s) in calls(out).iter().flat_map(|r| &r.decision.solve_times) {
            let e = solve_times
                .entry(agent.clone())
                .or_insert_with(|| SolveTimeStats {
                    budget_s: budget_s(agent),
                    ..SolveTimeStats::default()
                });
            e.solves += 1;
            e.mean_s += s;
            e.max_s = e.max_s.max(*s);
            e.over_budget += u64::from(*s > e.budget_s);
        }
        for e in solve_times.values_mut() {
            e.mean_s /= e.solves as f64;
        }
        Self {
            wall_time_s,
            solve_times,
        }
    }
}

/// `summary.json` of one realization (one seed at one capacity).
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// The paper's case number.
    pub case: u32,
    /// Available regulation capacity c (fraction).
    pub capacity: f64,
    /// Seed of the real-time curves.
    pub seed: u64,
    /// What the controllers predicted the disturbances with (`perfect`: the realized curves).
    pub preview: String,
    /// GUID of the FMU that ran.
    pub fmu_guid: String,
    /// Start, hours since 00:00.
    pub start_h: f64,
    /// Simulated hours.
    pub hours: f64,
    /// Communication step, s.
    pub step_s: f64,
    /// Whether every run of this realization ran to the end.
    pub complete: bool,
    /// Results per controller (`P1` .. `P4`, `schedule`), partial runs included.
    pub problems: BTreeMap<String, ProblemSummary>,
    /// Runs that stopped early: how (interrupted, or the failure with its time).
    pub incomplete: BTreeMap<String, String>,
    /// Controllers that produced no result at all, with the error.
    pub errors: BTreeMap<String, String>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use controllers::closed_loop::Decision;

    fn record(p_sl: f64, instruction: f64, plan: Option<f64>) -> Record {
        let mut decision = Decision::default();
        if let Some(v) = plan {
            decision.metrics.push(("track_err slow".into(), 0.5));
            decision.metrics.push((UPPER_PLAN_METRIC.into(), v));
        }
        Record {
            time: 0.0,
            u: [0.0; plant_model::NU],
            z: [0; plant_model::NZ],
            w: [0.0; plant_model::NW],
            x: [0.0; plant_model::NX],
            p_sl,
            q: Vec::new(),
            xi: 0.0,
            baseline_kw: instruction,
            instruction_kw: instruction,
            storage_ref: [0.5, 0.5],
            kpis: Default::default(),
            decision,
        }
    }

    #[test]
    fn the_power_split_bounds_each_term_of_e_p() {
        // The first record is the initial point (no E_p term); the last has no decision.
        let records = [
            record(50.0, 80.0, Some(60.0)),
            record(70.0, 80.0, Some(75.0)),
            record(90.0, 80.0, Some(82.0)),
            record(80.0, 80.0, None),
        ];
        let split = PowerSplit::of(&records).unwrap();
        assert_eq!(split.upper_plan_kw, 5.0 + 2.0);
        assert_eq!(split.lower_tracking_kw, 5.0 + 8.0);
        let e_p: f64 = records[1..3]
            .iter()
            .map(|r| (r.p_sl - r.instruction_kw).abs())
            .sum();
        assert!(e_p <= split.upper_plan_kw + split.lower_tracking_kw);
        // P1 reports no upper plan.
        let p1 = [record(50.0, 80.0, None), record(70.0, 80.0, None)];
        assert_eq!(PowerSplit::of(&p1), None);
    }

    #[test]
    fn controller_names_parse() {
        assert_eq!("schedule".parse::<Kind>().unwrap(), Kind::Schedule);
        assert_eq!(" p2".parse::<Kind>().unwrap().name(), "P2");
        let err = "P5".parse::<Kind>().unwrap_err().to_string();
        assert!(err.contains("\"P5\"") && err.contains("expected"), "{err}");
    }
}
