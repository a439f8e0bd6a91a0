//! A record of the coordination rounds of one sample, round by round and agent by agent, for
//! studying how the rounds converge ([`super::Dempc::act_traced`]); the closed loop itself
//! records only the number of rounds.

use super::exchange::input_move;
use super::settings::Termination;
use super::steps::AgentRound;
use mpc::Plan;

/// One agent's figures of one coordination round.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AgentTrace {
    /// The agent's cost in the previous round (NaN at the first).
    pub cost_before: f64,
    /// The agent's cost in this round.
    pub cost: f64,
    /// The termination test's measure of the change ([`Termination::change`]).
    pub change: f64,
    /// The change passed the test.
    pub settled: bool,
    /// The agent's own move this round, before the exchange step: the largest change of an
    /// input of its new solution against its previous iterate, over the stages, in half-widths
    /// of the (13h) iteration bound (1: the bound holds the move).
    pub step: f64,
    /// The largest change of the trajectory the others receive, over the stages, in the same
    /// half-widths (the exchange residual: `step` times the exchange weight).
    pub exchanged: f64,
    /// The dynamics' defect of the agent's new solution (the SQP step's).
    pub defect: f64,
}

/// What [`super::Dempc::act_traced`] hands over after each round.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoundTrace<'a> {
    /// The sample's time, s.
    pub t: f64,
    /// The round, from 0.
    pub round: usize,
    /// Every agent's figures, in the decomposition's order.
    pub agents: &'a [AgentTrace],
    /// The rounds stop after this one (every agent settled, or `c_max`).
    pub last: bool,
}

/// Agent's figures of a round from its previous iterate and cost `before` and its round (its
/// new solution, before the exchange step); `du_c` are its (13h) half-widths. `exchanged` is
/// left at `step`, for the caller to scale by the exchange weight.
pub(super) fn agent(
    termination: Termination,
    before: (&Plan, f64),
    round: &AgentRound,
    du_c: &[f64],
) -> AgentTrace {
    let (prev, cost_before) = before;
    let step = input_move(prev, &round.plan, du_c);
    AgentTrace {
        cost_before,
        cost: round.cost,
        change: termination.change(cost_before, round.cost),
        settled: round.settled,
        step,
        exchanged: step,
        defect: round.plan.defect,
    }
}
