//! Export of an economic MPC instance as a self-contained JSON document, so that another solver
//! stack (the paper's CasADi + IPOPT, `tests/bench/casadi_ipopt.py`) can rebuild the identical
//! nonlinear program and solve it from the same initial guess.
//!
//! An [`Instance`] is the NLP of one solve call of an [`Ocp`] over a [`Rk4`] of a
//! [`PlantSubsystem`] (paper eq. 13; the agents' models of eq. 9):
//!
//! - the prediction model *by reference*: the plant's equations are those of `ies.fmu`
//!   (Model Exchange), which wraps the very `plant_model::Plant::evaluate` the engine
//!   differentiates; the instance gives the subsystem's state and input index sets, the held
//!   full-plant vectors, integer inputs and disturbances of every stage, the sample time and the
//!   RK4 substeps. A consumer integrates only the subsystem's states, each stage with the other
//!   variables held at that stage's vectors;
//! - the objective as data ([`StageCost`]: weighted squares and linear terms of named plant
//!   signals, one per stage and a terminal one), produced by [`DescribeObjective`] and checked
//!   against the engine's own objective when exporting;
//! - per-stage input bounds, rate limits (with the stages whose limits the paper's `V_r` bypasses),
//!   soft state bounds and their L1 weight;
//! - the engine's initial guess and its converged solution (cost, plan) for checking.
//!
//! Further instance kinds (the slow EMPC, the supervisory real-time MPC) export through the same
//! [`export`] as soon as their objective implements [`DescribeObjective`]; a prediction model that
//! is not a plain subsystem (the slow EMPC's steady-state fast states, eq. 11c) needs a new
//! [`Model`] variant.

use std::time::Instant;

use plant_model::variables::{DISTURBANCES, INPUTS, INTEGER_INPUTS, OUTPUTS, STATES};
use plant_model::{Params, NU, NX};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::plant::{PlantSubsystem, PowerObjective, POWER_DATA, P_U, P_W, P_X, P_Z};
use super::problem::{DiscreteDynamics, Objective, Ocp, ProblemError, Rk4, StageInput};
use super::sqp::{Mode, SolveStatus, Sqp, SqpSettings};

/// Identifier of the document format.
pub const FORMAT: &str = "ies-empc-instance/1";

/// Relative agreement required between the described objective and the engine's own.
const DESCRIPTION_TOL: f64 = 1e-10;

/// Why an instance could not be exported.
#[derive(Debug, Error)]
pub enum ExportError {
    /// The problem or the solve input is malformed.
    #[error(transparent)]
    Problem(#[from] ProblemError),
    /// The plant's parameters differ from those `ies.fmu` publishes by default.
    #[error("the prediction model's plant parameters differ from the defaults of ies.fmu")]
    NonDefaultPlant,
    /// The objective description disagrees with the objective the engine minimizes.
    #[error("objective description disagrees with the engine at {at}: {described} vs {engine}")]
    Description {
        /// Where (initial guess, solution).
        at: &'static str,
        /// Cost from the description.
        described: f64,
        /// Cost from the engine.
        engine: f64,
    },
    /// The reference solve did not converge, so the instance has no optimum to compare with.
    #[error("the engine's reference solve ended with {0}")]
    NotConverged(String),
}

/// Which vector of the plant a [`Signal`] reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SignalKind {
    /// A state `x` (plant index into `STATES`).
    X,
    /// A continuous input `u` (plant index into `INPUTS`).
    U,
    /// A controlled output `y` (plant index into `OUTPUTS`: `P_sl`, `t_br`).
    Y,
}

/// A named plant variable evaluated on the full plant vectors of a stage (the subsystem's own
/// entries from the decisions, the others held at the stage's vectors).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Signal {
    /// Which vector.
    pub kind: SignalKind,
    /// 0-based plant index.
    pub index: usize,
    /// The variable's name in the plant's table and in `ies.fmu`.
    pub name: String,
}

impl Signal {
    /// State `i` of the plant.
    pub fn state(i: usize) -> Self {
        Self {
            kind: SignalKind::X,
            index: i,
            name: STATES[i].name.into(),
        }
    }
    /// Continuous input `i` of the plant.
    pub fn input(i: usize) -> Self {
        Self {
            kind: SignalKind::U,
            index: i,
            name: INPUTS[i].name.into(),
        }
    }
    /// Output `i` of the plant.
    pub fn output(i: usize) -> Self {
        Self {
            kind: SignalKind::Y,
            index: i,
            name: OUTPUTS[i].name.into(),
        }
    }
}

/// `weight * (signal - target)^2`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Square {
    /// The signal.
    pub signal: Signal,
    /// Weight (per squared unit of the signal).
    pub weight: f64,
    /// Target value.
    pub target: f64,
}

/// `coef * signal`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Linear {
    /// The signal.
    pub signal: Signal,
    /// Coefficient (per unit of the signal).
    pub coef: f64,
}

/// The cost of one stage as data: `sum squares + sum linear + constant`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct StageCost {
    /// Weighted squares.
    pub squares: Vec<Square>,
    /// Linear terms.
    pub linear: Vec<Linear>,
    /// Constant term.
    pub constant: f64,
}

impl StageCost {
    /// Value on the full plant vectors `x`, `u` and outputs `y`.
    pub fn value(&self, x: &[f64], u: &[f64], y: &[f64]) -> f64 {
        let at = |s: &Signal| match s.kind {
            SignalKind::X => x[s.index],
            SignalKind::U => u[s.index],
            SignalKind::Y => y[s.index],
        };
        let sq: f64 = self
            .squares
            .iter()
            .map(|t| t.weight * (at(&t.signal) - t.target).powi(2))
            .sum();
        let lin: f64 = self.linear.iter().map(|t| t.coef * at(&t.signal)).sum();
        sq + lin + self.constant
    }
}

/// An [`Objective`] on a [`PlantSubsystem`] that can state its stage costs as [`StageCost`] data.
/// [`export`] checks the description against the objective itself, so a description that drifts
/// from the code fails loudly.
pub trait DescribeObjective: Objective {
    /// The cost of stage `k` in `0..N` with parameters `p`.
    fn stage_cost(&self, k: usize, p: &[f64]) -> StageCost;
    /// The terminal cost with parameters `p_N` (inputs read from the held vector).
    fn terminal_cost(&self, _p: &[f64]) -> StageCost {
        StageCost::default()
    }
}

impl DescribeObjective for PowerObjective {
    /// Eq. (12): the squared tracking error and fine on `P_sl`, the references, the profit.
    fn stage_cost(&self, _k: usize, p: &[f64]) -> StageCost {
        let e = self.model.extra(p);
        let (p_target, p_se, p_mg, p_pn, p_f, c_cm) = (e[0], e[1], e[2], e[3], e[4], e[5]);
        let (states, inputs) = (self.model.states(), self.model.inputs());
        let mut squares = vec![Square {
            signal: Signal::output(0),
            weight: (self.alpha_1 + self.alpha_2 * p_pn / 1000.0).max(0.0),
            target: p_target,
        }];
        for (i, &s) in states.iter().enumerate() {
            squares.push(Square {
                signal: Signal::state(s),
                weight: self.r_x[i],
                target: e[POWER_DATA + i],
            });
        }
        for (i, &s) in inputs.iter().enumerate() {
            squares.push(Square {
                signal: Signal::input(s),
                weight: self.r_u[i],
                target: e[POWER_DATA + states.len() + i],
            });
        }
        // -alpha_2 ((p_se P_sl + p_mg P_d) / 1000 + c_cm - 3600 p_f (G_ff + G_fm)), CAD/h.
        let fuel = self.alpha_2 * p_f * 3600.0;
        StageCost {
            squares,
            linear: vec![
                Linear {
                    signal: Signal::output(0),
                    coef: -self.alpha_2 * p_se / 1000.0,
                },
                Linear {
                    signal: Signal::input(0),
                    coef: fuel,
                },
                Linear {
                    signal: Signal::input(1),
                    coef: fuel,
                },
            ],
            constant: -self.alpha_2 * (p_mg * p[P_W + 2] / 1000.0 + c_cm),
        }
    }
}

/// The prediction model of an instance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Model {
    /// The subsystem's states integrated by classical RK4 with `substeps` equal steps over `dt`,
    /// the right-hand side being the plant's derivatives of those states with every other
    /// variable held at the stage's vectors (`controller::mpc::PlantSubsystem`).
    SubsystemRk4 {
        /// Sample time, s.
        dt: f64,
        /// RK4 steps per sample.
        substeps: usize,
        /// Plant indices of the subsystem's states (the decision states, in order).
        states: Vec<usize>,
        /// Plant indices of the subsystem's inputs (the decision inputs, in order).
        inputs: Vec<usize>,
    },
}

/// Names of the plant's variables in the order of the full vectors (`ies.fmu` names).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Variables {
    /// The 23 states.
    pub x: Vec<String>,
    /// The 7 continuous inputs.
    pub u: Vec<String>,
    /// The 4 integer inputs.
    pub z: Vec<String>,
    /// The 4 disturbances.
    pub w: Vec<String>,
    /// The 2 controlled outputs.
    pub y: Vec<String>,
}

impl Variables {
    fn plant() -> Self {
        let names = |t: &[plant_model::VarSpec]| t.iter().map(|v| v.name.to_string()).collect();
        Self {
            x: names(&STATES),
            u: names(&INPUTS),
            z: names(&INTEGER_INPUTS),
            w: names(&DISTURBANCES),
            y: names(&OUTPUTS),
        }
    }
}

/// The held full-plant vectors of one stage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Stage {
    /// Full state vector (the subsystem's entries are replaced by the decisions).
    pub x: Vec<f64>,
    /// Full continuous input vector (likewise).
    pub u: Vec<f64>,
    /// Integer inputs.
    pub z: Vec<i32>,
    /// Disturbances `t_a, S_ra, P_d, Q_o`.
    pub w: Vec<f64>,
}

/// A rate limit `min <= u_k[input] - u_{k-1}[input] <= max` on a subsystem input.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Rate {
    /// Index into the subsystem's inputs.
    pub input: usize,
    /// Most negative change per sample.
    pub min: f64,
    /// Largest change per sample.
    pub max: f64,
}

/// A soft bound `lower_k - s_k <= x_k[state] <= upper_k + s_k`, `s_k >= 0`, stages `1..=N`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SoftBound {
    /// Index into the subsystem's states.
    pub state: usize,
    /// Lower bound per stage `1..=N` (`None`: none).
    pub lower: Vec<Option<f64>>,
    /// Upper bound per stage `1..=N` (`None`: none).
    pub upper: Vec<Option<f64>>,
}

/// A trajectory over the horizon with its cost.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// Subsystem states `x_0..=x_N`.
    pub x: Vec<Vec<f64>>,
    /// Subsystem inputs `u_0..u_{N-1}`.
    pub u: Vec<Vec<f64>>,
    /// Slacks of the soft bounds at stages `1..=N`.
    pub slack: Vec<Vec<f64>>,
    /// Objective value including the slack penalty.
    pub cost: f64,
}

/// The engine's reference solve of the instance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Solution {
    /// How the solve ended (`Converged`).
    pub status: String,
    /// The optimum.
    pub plan: Trajectory,
    /// L1 norm of the dynamics defects at the optimum.
    pub defect: f64,
    /// SQP iterations.
    pub sqp_iterations: usize,
    /// Wall time of the solve, ms (one cold solve; `ies bench` repeats it).
    pub solve_ms: f64,
}

/// A self-contained NLP of one solve call (see the module documentation).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Instance {
    /// [`FORMAT`].
    pub format: String,
    /// Instance kind, e.g. `fast1`.
    pub kind: String,
    /// What the instance is, in words.
    pub description: String,
    /// Time of the run the instance is taken at, s.
    pub time_s: f64,
    /// Plant parameters (those `ies.fmu` publishes by default).
    pub params: Params,
    /// Variable names of the full vectors.
    pub variables: Variables,
    /// The prediction model.
    pub model: Model,
    /// Horizon `N`.
    pub horizon: usize,
    /// Measured subsystem state `x_hat` (`x_0` is fixed to it).
    pub x0: Vec<f64>,
    /// Subsystem input applied last (`u_{-1}` of the first rate limit).
    pub u_prev: Vec<f64>,
    /// Held vectors of stages `0..=N`.
    pub stages: Vec<Stage>,
    /// Costs of stages `0..N` and the terminal cost (`N + 1` entries).
    pub costs: Vec<StageCost>,
    /// Input bounds per stage `0..N`.
    pub u_min: Vec<Vec<f64>>,
    /// Upper input bounds per stage.
    pub u_max: Vec<Vec<f64>>,
    /// Rate limits.
    pub rate_limits: Vec<Rate>,
    /// `bypass_rate[k]`: the rate limits of `u_k - u_{k-1}` are released (the paper's `V_r`,
    /// eq. 11g; the engine's constant makes them inactive for any input within its bounds).
    pub bypass_rate: Vec<bool>,
    /// Soft state bounds.
    pub soft_bounds: Vec<SoftBound>,
    /// L1 weight `rho` of a unit of bound violation per stage.
    pub slack_weight: f64,
    /// The initial guess both solvers start from: inputs held at `u_prev` (clamped into the
    /// bounds), states simulated from `x0`, slacks fitted.
    pub guess: Trajectory,
    /// The engine's converged solution.
    pub solution: Solution,
}

fn full(held: &[f64], own: &[usize], v: &[f64]) -> Vec<f64> {
    let mut f = held.to_vec();
    for (&i, &x) in own.iter().zip(v) {
        f[i] = x;
    }
    f
}

/// The described cost of a trajectory (stages, terminal, slack penalty).
fn described_cost(
    sub: &PlantSubsystem,
    costs: &[StageCost],
    input: &StageInput,
    traj: &Trajectory,
    rho: f64,
) -> f64 {
    let n = traj.u.len();
    let mut total = 0.0;
    for (k, cost) in costs.iter().enumerate() {
        let p = &input.params[k];
        let held_u = sub.own_inputs(&std::array::from_fn(|i| p[P_U + i]));
        let u = if k < n { &traj.u[k] } else { &held_u };
        let y = sub.evaluate(&traj.x[k], u, p).y;
        let xf = full(&p[P_X..P_X + NX], sub.states(), &traj.x[k]);
        let uf = full(&p[P_U..P_U + NU], sub.inputs(), u);
        total += cost.value(&xf, &uf, &y);
    }
    total + rho * traj.slack.iter().flatten().sum::<f64>()
}

/// The engine's objective of a trajectory, from the [`Objective`] itself.
fn engine_cost<O: Objective>(
    ocp: &Ocp<Rk4<PlantSubsystem>, O>,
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
fn cold_guess<O: Objective>(ocp: &Ocp<Rk4<PlantSubsystem>, O>, input: &StageInput) -> Trajectory {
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
pub fn export<O: DescribeObjective + Clone>(
    kind: &str,
    description: &str,
    time_s: f64,
    ocp: &Ocp<Rk4<PlantSubsystem>, O>,
    input: &StageInput,
    settings: SqpSettings,
) -> Result<Instance, ExportError> {
    input.validate(ocp)?;
    let sub = ocp.dynamics.model();
    if sub.plant().params != Params::default() {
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
    let guess = cold_guess(ocp, input);
    agree(
        "initial guess",
        described_cost(sub, &costs, input, &guess, c.slack_weight),
        guess.cost,
    )?;

    let mut sqp = Sqp::new(
        ocp.clone(),
        SqpSettings {
            mode: Mode::Converged,
            ..settings
        },
    );
    let start = Instant::now();
    let report = sqp.solve(input)?;
    let solve_ms = 1e3 * start.elapsed().as_secs_f64();
    if report.status != SolveStatus::Converged {
        return Err(ExportError::NotConverged(format!("{:?}", report.status)));
    }
    agree(
        "initial guess (engine merit)",
        guess.cost,
        report.stats.merit.0,
    )?;
    let plan = Trajectory {
        x: report.plan.x.clone(),
        u: report.plan.u.clone(),
        slack: report.plan.slack.clone(),
        cost: report.plan.cost,
    };
    agree(
        "solution",
        described_cost(sub, &costs, input, &plan, c.slack_weight),
        plan.cost,
    )?;

    let stages = input
        .params
        .iter()
        .map(|p| Stage {
            x: p[P_X..P_X + NX].to_vec(),
            u: p[P_U..P_U + NU].to_vec(),
            z: p[P_Z..P_W].iter().map(|&v| i32::from(v >= 0.5)).collect(),
            w: p[P_W..P_W + plant_model::NW].to_vec(),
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
        params: sub.plant().params.clone(),
        variables: Variables::plant(),
        model: Model::SubsystemRk4 {
            dt: ocp.dynamics.dt(),
            substeps: ocp.dynamics.substeps(),
            states: sub.states().to_vec(),
            inputs: sub.inputs().to_vec(),
        },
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
mod tests {
    use super::*;
    use crate::mpc::plant::{power_agent, PowerAgentSpec, PowerStage};
    use crate::mpc::problem::StateBound;
    use plant_model::Plant;

    /// Fast subsystem 1 of Table 3 (x1..x5, x16, x18; u1, u7), a 5 kW step of the instruction,
    /// a soft upper bound on the battery current (inactive: with an active soft bound the engine
    /// converges linearly and hits its iteration limit, which `export` refuses).
    fn instance_input(n: usize) -> (Ocp<Rk4<PlantSubsystem>, PowerObjective>, StageInput) {
        let plant = Plant::default();
        let op = plant.nominal().unwrap();
        let spec = PowerAgentSpec {
            states: vec![0, 1, 2, 3, 4, 15, 17],
            inputs: vec![0, 6],
            dt: 5.0,
            horizon: n,
            alpha_1: 1.0,
            alpha_2: 1.0,
            r_x: 1e-4,
            r_u: 1e-3,
            rate_fraction: 0.1,
            substep_factor: 2,
        };
        let mut ocp = power_agent(&plant, &op, &spec).unwrap();
        ocp.constraints.state_bounds.push(StateBound {
            index: 6,
            min: f64::NEG_INFINITY,
            max: 50.0,
        });
        let sub = ocp.objective.model.clone();
        let y_nom = plant.outputs(&op.x, &op.u, &op.z, &op.w).unwrap()[0];
        let stage = PowerStage {
            p_target: y_nom + 5.0,
            p_se: 20.0,
            p_mg: 80.0,
            p_pn: 30.0,
            p_f: 0.2,
            c_cm: 1.5,
        };
        let extra =
            PowerObjective::stage_data(&stage, &sub.own_states(&op.x), &sub.own_inputs(&op.u));
        let p = sub
            .stage_params(&op.x, &op.u, &op.z, &op.w, &extra)
            .unwrap();
        let mut input =
            StageInput::new(sub.own_states(&op.x), sub.own_inputs(&op.u), vec![p; n + 1]);
        input.bypass_rate[2] = true;
        (ocp, input)
    }

    #[test]
    fn exported_instance_is_consistent_and_round_trips() {
        let (ocp, input) = instance_input(4);
        let inst = export("fast1", "test", 0.0, &ocp, &input, SqpSettings::default()).unwrap();
        assert_eq!(inst.format, FORMAT);
        assert_eq!(inst.stages.len(), 5);
        assert_eq!(inst.costs.len(), 5);
        assert_eq!(inst.guess.u[0], input.u_prev);
        for (a, b) in inst.solution.plan.x[0].iter().zip(&input.x0) {
            assert!((a - b).abs() <= 1e-12 * (1.0 + b.abs()), "{a} vs {b}");
        }
        assert!(inst.solution.plan.cost < inst.guess.cost);
        assert_eq!(inst.bypass_rate, vec![false, false, true, false]);
        assert_eq!(inst.soft_bounds[0].lower, vec![None; 4]);
        assert_eq!(inst.soft_bounds[0].upper, vec![Some(50.0); 4]);
        let Model::SubsystemRk4 { substeps, .. } = inst.model;
        assert_eq!(substeps, ocp.dynamics.substeps());
        // The held vectors are the plant's: z as integers, w as given.
        assert_eq!(inst.stages[0].z, vec![1, 1, 1, 1]);
        let json = serde_json::to_string(&inst).unwrap();
        let back: Instance = serde_json::from_str(&json).unwrap();
        assert_eq!(back, inst);
        // The terminal cost of a power agent is empty; stage costs name P_sl and the fuel inputs.
        assert_eq!(inst.costs[4], StageCost::default());
        assert_eq!(inst.costs[0].squares[0].signal.name, "P_sl");
        assert_eq!(inst.costs[0].linear[1].signal.name, "G_ff");
    }

    /// A description that drifts from the objective it describes is refused.
    #[derive(Clone)]
    struct Drifted(PowerObjective);
    impl Objective for Drifted {
        fn n_residuals(&self) -> usize {
            self.0.n_residuals()
        }
        fn residuals<T: crate::mpc::Scalar>(
            &self,
            k: usize,
            x: &[T],
            u: &[T],
            p: &[f64],
            r: &mut [T],
        ) {
            self.0.residuals(k, x, u, p, r)
        }
        fn economic<T: crate::mpc::Scalar>(&self, k: usize, x: &[T], u: &[T], p: &[f64]) -> T {
            self.0.economic(k, x, u, p)
        }
    }
    impl DescribeObjective for Drifted {
        fn stage_cost(&self, k: usize, p: &[f64]) -> StageCost {
            let mut c = self.0.stage_cost(k, p);
            c.linear.pop(); // forgets the fuel of G_fm
            c
        }
    }

    #[test]
    fn a_wrong_description_is_refused() {
        let (ocp, input) = instance_input(3);
        let drifted = Ocp::new(
            ocp.dynamics.clone(),
            Drifted(ocp.objective.clone()),
            ocp.horizon,
            ocp.constraints.clone(),
        )
        .unwrap();
        let err = export("x", "", 0.0, &drifted, &input, SqpSettings::default()).unwrap_err();
        assert!(matches!(err, ExportError::Description { .. }), "{err}");
        let mut bad = input.clone();
        bad.params.pop();
        assert!(matches!(
            export("x", "", 0.0, &ocp, &bad, SqpSettings::default()),
            Err(ExportError::Problem(_))
        ));
    }
}
