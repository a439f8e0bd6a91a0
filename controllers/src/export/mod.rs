//! Export of an economic MPC instance as a self-contained JSON document, so that another solver
//! stack (the paper's CasADi + IPOPT, `tests/bench/casadi_ipopt.py`) can rebuild the identical
//! nonlinear program and solve it from the same initial guess.
//!
//! An [`Instance`] is the NLP of one solve call of an [`Ocp`] whose prediction model is an
//! [`ExportModel`]: the [`Rk4`] of a [`PlantSubsystem`] (the fast agents' models of eq. 9,
//! eq. 13), of the supervisory upper layer's [`UpperModel`] (the whole plant, section 5.1), or
//! the slow EMPC's [`SlowModel`] (slow states by RK4, fast states at steady state, eq. 11):
//!
//! - the prediction model *by reference*: the plant's equations are those of `ies.fmu`
//!   (Model Exchange), which wraps the very `plant_model::Plant::evaluate` the engine
//!   differentiates; the instance gives the model's state and input index sets, the held
//!   full-plant vectors, integer inputs and disturbances of every stage, the sample time and the
//!   RK4 substeps ([`Model`]). A consumer integrates only the model's states, each stage with
//!   the other variables held at that stage's vectors;
//! - auxiliary decisions (the building set-point `y_sp,t` of eqs. 5b and 10b): appended to each
//!   stage's decision vector after the model's inputs, absent from the dynamics, bounded per
//!   stage like the inputs (the comfort band, eq. 11i);
//! - the objective as data ([`StageCost`]: weighted squares and linear terms of named plant
//!   signals and auxiliary decisions, one per stage and a terminal one), produced by
//!   [`DescribeObjective`] and checked against the engine's own objective when exporting;
//! - per-stage input bounds, rate limits (with the stages whose limits the paper's `V_r` bypasses),
//!   soft state bounds and their L1 weight;
//! - the engine's initial guess and its converged solution (cost, plan) for checking.
//!
//! Older documents (fast agents only) stay readable: the auxiliary decisions, the second signal
//! of a square and the algebraic states of a trajectory default to none.

mod cost;
mod document;
mod error;
mod model;
mod objectives;

pub use cost::{DescribeObjective, Linear, Signal, SignalKind, Square, StageCost, StageSignals};
pub use document::{Instance, Rate, SoftBound, Solution, Stage, Trajectory, Variables};
pub use error::ExportError;
pub use model::{ExportModel, Model};
pub use objectives::Y_SP_NAME;

use std::time::Instant;

use plant_model::Params;

use crate::prediction::HeldPlant;
use mpc::problem::{DiscreteDynamics, Objective, Ocp, StageInput};
use mpc::sqp::{Mode, Plan, SolveStatus, Sqp, SqpSettings};

/// Identifier of the document format.
pub const FORMAT: &str = "ies-empc-instance/1";

/// Relative agreement required between the described objective and the engine's own.
const DESCRIPTION_TOL: f64 = 1e-10;

/// The described cost of a trajectory (stages, terminal, slack penalty); `NaN` where the model
/// cannot be evaluated.
fn described_cost<D: ExportModel>(
    model: &D,
    costs: &[StageCost],
    input: &StageInput,
    traj: &Trajectory,
    rho: f64,
) -> f64 {
    let n = traj.u.len();
    let mut total = 0.0;
    for (k, cost) in costs.iter().enumerate() {
        let v = (k < n).then(|| traj.u[k].as_slice());
        total += model
            .signals(&traj.x[k], v, &input.params[k])
            .map_or(f64::NAN, |s| cost.value(&s));
    }
    total + rho * traj.slack.iter().flatten().sum::<f64>()
}

/// The algebraic states of a trajectory's stages `0..N` (`None`: the model has none).
fn algebraic_of<D: ExportModel>(
    model: &D,
    input: &StageInput,
    x: &[Vec<f64>],
    u: &[Vec<f64>],
) -> Result<Vec<Vec<f64>>, ExportError> {
    let a = (u.iter().enumerate())
        .map(|(k, uk)| model.algebraic(&x[k], uk, &input.params[k]))
        .collect::<Option<Vec<_>>>()
        .ok_or(ExportError::NoSteadyState)?;
    Ok(if a.iter().all(Vec::is_empty) {
        Vec::new()
    } else {
        a
    })
}

/// The engine's objective of a trajectory, from the [`Objective`] itself.
fn engine_cost<D: DiscreteDynamics, O: Objective>(
    ocp: &Ocp<D, O>,
    input: &StageInput,
    traj: &Trajectory,
) -> f64 {
    let o = &ocp.objective;
    let n = ocp.horizon;
    let mut r = vec![0.0; o.n_residuals()];
    let mut cost = 0.0;
    for k in 0..n {
        o.residuals(k, &traj.x[k], &traj.u[k], &input.params[k], &mut r);
        cost += r.iter().map(|v| v * v).sum::<f64>();
        cost += o.economic(k, &traj.x[k], &traj.u[k], &input.params[k]);
    }
    let mut rn = vec![0.0; o.n_terminal_residuals()];
    o.terminal_residuals(&traj.x[n], &input.params[n], &mut rn);
    cost += rn.iter().map(|v| v * v).sum::<f64>();
    cost += o.terminal_economic(&traj.x[n], &input.params[n]);
    cost + ocp.constraints.slack_weight * traj.slack.iter().flatten().sum::<f64>()
}

/// The engine's initial guess of a cold solve: inputs held at `u_prev` clamped into each stage's
/// bounds, states simulated from `x0`, slacks fitted to the soft bounds.
fn cold_guess<D: DiscreteDynamics, O: Objective>(
    ocp: &Ocp<D, O>,
    input: &StageInput,
) -> Trajectory {
    let n = ocp.horizon;
    let u: Vec<Vec<f64>> = (0..n)
        .map(|k| {
            let (lo, hi) = (input.u_lo(ocp, k), input.u_hi(ocp, k));
            (input.u_prev.iter().enumerate())
                .map(|(i, v)| v.clamp(lo[i], hi[i]))
                .collect()
        })
        .collect();
    let mut x = vec![input.x0.clone()];
    for k in 0..n {
        let mut next = vec![0.0; ocp.nx()];
        ocp.dynamics.step(&x[k], &u[k], &input.params[k], &mut next);
        x.push(next);
    }
    let slack = (1..=n)
        .map(|k| {
            (ocp.constraints.state_bounds.iter().enumerate())
                .map(|(j, b)| {
                    let (lo, hi) = input.x_bound(ocp, k, j);
                    (lo - x[k][b.index]).max(x[k][b.index] - hi).max(0.0)
                })
                .collect()
        })
        .collect();
    let mut t = Trajectory {
        x,
        u,
        slack,
        algebraic: Vec::new(),
        cost: 0.0,
    };
    t.cost = engine_cost(ocp, input, &t);
    t
}

fn agree(at: &'static str, described: f64, engine: f64) -> Result<(), ExportError> {
    if (described - engine).abs() <= DESCRIPTION_TOL * (1.0 + engine.abs()) {
        Ok(())
    } else {
        Err(ExportError::Description {
            at,
            described,
            engine,
        })
    }
}

/// Exports the NLP of `ocp` for the solve call `input`: solves it cold with the engine in
/// [`Mode::Converged`] (`settings` otherwise as given) for the reference optimum, and checks the
/// objective description against the engine's objective at the guess and at the optimum.
/// Refuses an instance whose reference solve does not converge.
pub fn export<D: ExportModel, O: DescribeObjective + Clone>(
    kind: &str,
    description: &str,
    time_s: f64,
    ocp: &Ocp<D, O>,
    input: &StageInput,
    settings: SqpSettings,
) -> Result<Instance, ExportError> {
    export_with(kind, description, time_s, ocp, input, None, settings, true)
}

/// [`export`] from a given initial guess, optionally keeping an instance whose reference solve
/// ended otherwise than converged (`solution.status` says how; its plan is then the engine's
/// last iterate or fallback, not an optimum): a benchmark can still hand the NLP to another
/// solver and report that the engine did not converge.
///
/// `start` is the primal point both solvers start from, e.g. a closed loop's warm start
/// ([`mpc::NextCall`]); its states need not satisfy the dynamics (a shifted plan does
/// not). `None` is the engine's cold guess: inputs held at `u_prev`, states simulated.
pub fn export_with<D: ExportModel, O: DescribeObjective + Clone>(
    kind: &str,
    description: &str,
    time_s: f64,
    ocp: &Ocp<D, O>,
    input: &StageInput,
    start: Option<&Plan>,
    settings: SqpSettings,
    require_converged: bool,
) -> Result<Instance, ExportError> {
    input.validate(ocp)?;
    let model = &ocp.dynamics;
    if model.plant().params != Params::default() {
        return Err(ExportError::NonDefaultPlant);
    }
    let n = ocp.horizon;
    let c = &ocp.constraints;
    let costs: Vec<StageCost> = (0..n)
        .map(|k| ocp.objective.stage_cost(k, &input.params[k]))
        .chain(std::iter::once(
            ocp.objective.terminal_cost(&input.params[n]),
        ))
        .collect();
    let mut guess = match start {
        Some(p) => {
            let mut t = Trajectory {
                x: p.x.clone(),
                u: p.u.clone(),
                slack: p.slack.clone(),
                algebraic: Vec::new(),
                cost: 0.0,
            };
            t.cost = engine_cost(ocp, input, &t);
            t
        }
        None => cold_guess(ocp, input),
    };
    guess.algebraic = algebraic_of(model, input, &guess.x, &guess.u)?;
    agree(
        "initial guess",
        described_cost(model, &costs, input, &guess, c.slack_weight),
        guess.cost,
    )?;

    let mut sqp = Sqp::new(
        ocp.clone(),
        SqpSettings {
            mode: Mode::Converged,
            ..settings
        },
    )
    .map_err(mpc::ProblemError::from)?;
    if let Some(p) = start {
        sqp.set_initial_point(p)?;
    }
    let clock = Instant::now();
    let report = sqp.solve(input)?;
    let solve_ms = 1e3 * clock.elapsed().as_secs_f64();
    if require_converged && report.status != SolveStatus::Converged {
        return Err(ExportError::NotConverged(format!("{:?}", report.status)));
    }
    // The engine's merit at a dynamically consistent start is its objective (a warm start's
    // defects add to it).
    if start.is_none() {
        agree(
            "initial guess (engine merit)",
            guess.cost,
            report.stats.merit.0,
        )?;
    }
    let plan = Trajectory {
        x: report.plan.x.clone(),
        u: report.plan.u.clone(),
        slack: report.plan.slack.clone(),
        algebraic: algebraic_of(model, input, &report.plan.x, &report.plan.u)?,
        cost: report.plan.cost,
    };
    agree(
        "solution",
        described_cost(model, &costs, input, &plan, c.slack_weight),
        plan.cost,
    )?;

    let stages = input
        .params
        .iter()
        .map(|p| {
            let held = HeldPlant::of(p);
            Stage {
                x: held.x().to_vec(),
                u: held.u().to_vec(),
                z: held.z().to_vec(),
                w: held.w().to_vec(),
            }
        })
        .collect();
    let finite = |v: f64| v.is_finite().then_some(v);
    let soft_bounds = (c.state_bounds.iter().enumerate())
        .map(|(j, b)| SoftBound {
            state: b.index,
            lower: (1..=n)
                .map(|k| finite(input.x_bound(ocp, k, j).0))
                .collect(),
            upper: (1..=n)
                .map(|k| finite(input.x_bound(ocp, k, j).1))
                .collect(),
        })
        .collect();
    Ok(Instance {
        format: FORMAT.into(),
        kind: kind.into(),
        description: description.into(),
        time_s,
        params: model.plant().params.clone(),
        variables: Variables::plant(),
        model: model.describe(),
        horizon: n,
        x0: input.x0.clone(),
        u_prev: input.u_prev.clone(),
        stages,
        costs,
        u_min: (0..n).map(|k| input.u_lo(ocp, k).to_vec()).collect(),
        u_max: (0..n).map(|k| input.u_hi(ocp, k).to_vec()).collect(),
        rate_limits: c
            .rate_limits
            .iter()
            .map(|r| Rate {
                input: r.index,
                min: r.min,
                max: r.max,
            })
            .collect(),
        bypass_rate: input.bypass_rate.clone(),
        soft_bounds,
        slack_weight: c.slack_weight,
        guess,
        guess_kind: if start.is_some() {
            "warm start"
        } else {
            "cold"
        }
        .into(),
        solution: Solution {
            status: format!("{:?}", report.status),
            plan,
            defect: report.plan.defect,
            sqp_iterations: report.stats.sqp_iterations,
            solve_ms,
        },
    })
}

#[cfg(test)]
mod tests;
