//! The data of the DEMPC's public steps (`Dempc::slow_sample`, `Dempc::agent_round`,
//! `Dempc::finish_sample`): what the slow EMPC hands to the fast agents, one agent's round, the
//! agents' iterate within a sample and the stopping test (section 4.2, steps a to d), so that
//! the steps can run in one process or in many (the federation).

use mpc::Plan;
use plant_model::{NU, NX};

/// What the slow EMPC hands to the fast agents (held until its next sample).
#[derive(Debug, Clone, PartialEq)]
pub struct SlowDecision {
    /// Full input vector of the first stage (u_s applied; u_f^s as references).
    pub u: [f64; NU],
    /// Full state with the fast states at steady state (x_f^s), slow states measured.
    pub x: [f64; NX],
    /// y_sp,t of the first stage, degC.
    pub y_sp: f64,
    /// Planned P_sl of the first stage, kW.
    pub p_sl: f64,
}

/// The figures of a slow EMPC solve that the sample's [`crate::closed_loop::Decision`] reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlowSolve {
    /// Solve time, s.
    pub solve_time: f64,
    /// The solve fell back to the shifted previous plan.
    pub fallback: bool,
    /// The plan's cost.
    pub cost: f64,
    /// QPs of the solve that the condensed path sent to clarabel
    /// ([`mpc::SolveStats::qp_fallbacks`]).
    pub qp_fallbacks: u32,
}

/// One fast agent's outcome of one coordination round (section 4.2, steps b to d): its new
/// solution, what the other agents receive; the exchange step is taken when the round is
/// recorded ([`super::Dempc::record_round`]).
#[derive(Debug, Clone, PartialEq)]
pub struct AgentRound {
    /// The agent's new solution (its own states and inputs), before the exchange step.
    pub plan: Plan,
    /// The solve's cost.
    pub cost: f64,
    /// The relative cost change is at most `psi` (step d).
    pub settled: bool,
    /// Solve time, s.
    pub solve_time: f64,
    /// The solve fell back to the shifted previous plan.
    pub fallback: bool,
    /// QPs of the solve that the condensed path sent to clarabel
    /// ([`mpc::SolveStats::qp_fallbacks`]).
    pub qp_fallbacks: u32,
}

/// The fast agents' iterate within one sample: every agent's latest trajectory and cost, and
/// the sample's running figures. Each agent's round reads the others' entries
/// ([`super::Dempc::agent_round`]) and every agent's result is recorded with the exchange step
/// ([`super::Dempc::record_round`]), in one process or in many.
#[derive(Debug, Clone, PartialEq)]
pub struct Iterate {
    /// Latest trajectory of every agent.
    pub plans: Vec<Plan>,
    /// The PV power (kW) of the sample's stages `0..=N` of the longest horizon: a function of
    /// the stage's disturbances only ([`plant_model::Plant::pv_power`]), found once per sample
    /// for every round and agent.
    pub pv_power: Vec<f64>,
    /// Latest cost of every agent (NaN before the first round).
    pub costs: Vec<f64>,
    /// Solve time of every agent summed over the rounds, s.
    pub solve_times: Vec<f64>,
    /// Fallbacks of the rounds (solves that fell back, messages that came late).
    pub fallbacks: u32,
    /// QPs of the rounds' solves that the condensed path sent to clarabel.
    pub qp_fallbacks: u32,
    /// Rounds run.
    pub rounds: u32,
}

impl Iterate {
    /// Takes agent `j`'s round (after the exchange step).
    pub(super) fn record(&mut self, j: usize, round: AgentRound) {
        self.costs[j] = round.cost;
        self.solve_times[j] += round.solve_time;
        if round.fallback {
            self.fallbacks += 1;
        }
        self.qp_fallbacks += round.qp_fallbacks;
        self.plans[j] = round.plan;
    }
}

/// Shape of a fast agent's trajectories: horizon, own states, own inputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AgentShape {
    /// Horizon N (N + 1 states, N inputs).
    pub horizon: usize,
    /// Own states.
    pub states: usize,
    /// Own inputs.
    pub inputs: usize,
}

/// Whether the agents stop after round `c` (step d): every agent settled, from the second
/// round on.
pub fn converged(c: usize, mut settled: impl Iterator<Item = bool>) -> bool {
    c > 0 && settled.all(|s| s)
}
