//! The controllers' agents as federates: the DEMPC's slow EMPC and each fast agent in its own
//! process, each running its part of a sample with the same code as the in-process controller
//! (the public steps of [`Dempc`]), at the slots of [`Clock`]; the supervisory baselines' upper
//! layer and lower trackers likewise ([`crate::supervisory`]).
//!
//! A message missing in its slot (a neighbour's round trajectory, the slow EMPC's decision) is
//! late: a counted fallback ([`crate::late`]); a malformed message, a missing measurement, a
//! sender taken as gone, or a HELICS timeout is an error that is reported to the whole
//! federation and ends it.

use controllers::closed_loop::{ControlError, Measurement};
use controllers::dempc::{
    converged, AgentRound, AgentShape, Dempc, DempcSettings, SlowDecision, SlowSolve,
};
use controllers::problems::{Problem, Setup};
use controllers::supervisory::Supervisory;

use crate::agent_io::{measurement, protocol, send_action, slow_rate_loop, wire, SlowRateAgent};
pub use crate::agent_io::{AgentSummary, FederateError, Run};
use crate::clock::Clock;
use crate::fault::{FaultKind, GARBAGE};
use crate::helics::{Federate, Helics};
use crate::late::SlowRateInput;
use crate::messages::{RoundMsg, SlowMsg};
use crate::role::Role;

/// Runs agent `role` of `run` to the end: the slow EMPC or a fast agent of P1, the upper layer or
/// a lower tracker of P2 to P4 ([`crate::supervisory`]); `ready` is called once its set-up is
/// built, before it joins the federation.
pub fn run_agent(
    helics: &Helics,
    role: Role,
    run: &Run,
    ready: impl FnOnce(),
) -> Result<AgentSummary, FederateError> {
    let setup = run.site.setup(run.plan.as_ref())?;
    let name = run.site.federate_name(&role.to_string());
    let wrong = |what: &str| FederateError::Protocol {
        federate: name.clone(),
        what: format!("the {role} is not an agent of {what}"),
    };
    match (role, run.problem) {
        (Role::Slow | Role::Fast(_), Problem::P1) => {
            let mut dempc = Dempc::new(&setup)?;
            ready();
            let clock = Clock::new(run.t0, run.duration, run.step, dempc.settings().c_max)?;
            joined(helics, &name, run, |fed| match role {
                Role::Fast(j) => fast_loop(fed, &mut dempc, &clock, run, j),
                _ => slow_rate_loop(
                    fed,
                    SlowRateAgent {
                        controller: &mut dempc,
                        due: Dempc::slow_due,
                        record_applied: Dempc::record_applied,
                        sample: slow_message,
                    },
                    &clock,
                    run,
                    "slow",
                ),
            })
        }
        (Role::Upper | Role::Lower(_), Problem::P2 | Problem::P3 | Problem::P4) => {
            let mut sup = Supervisory::for_problem(run.problem, &setup)
                .map_err(|e| ControlError::step(run.problem.name(), "construction", e))?;
            ready();
            let clock = Clock::new(run.t0, run.duration, run.step, rounds(run.problem))?;
            joined(helics, &name, run, |fed| match role {
                Role::Lower(i) => {
                    crate::supervisory::lower_loop(fed, &mut sup, &setup.schedule, &clock, run, i)
                }
                _ => crate::supervisory::upper_loop(fed, &mut sup, &clock, run),
            })
        }
        _ => Err(wrong(run.problem.name())),
    }
}

/// Coordination rounds per sample of `problem`'s agents, the clock's `c_max`: the DEMPC's
/// `c_max` for P1; one for the supervisory baselines (the lower trackers solve once, then the
/// first one gathers their inputs).
pub fn rounds(problem: Problem) -> u32 {
    match problem {
        Problem::P1 | Problem::P1Paper => DempcSettings::default().c_max,
        Problem::P2 | Problem::P3 | Problem::P4 => 1,
    }
}

/// The roles of a site of `problem` (the plant first), as `--local` starts them.
pub fn roles(problem: Problem, setup: &Setup) -> Result<Vec<Role>, FederateError> {
    match problem {
        Problem::P1 | Problem::P1Paper => {
            Ok(Role::all(DempcSettings::default().fast_horizons.len()))
        }
        Problem::P2 | Problem::P3 | Problem::P4 => {
            let config = controllers::supervisory::configuration(problem, setup)
                .map_err(|e| ControlError::step(problem.name(), "configuration", e))?;
            Ok(Role::supervisory(config.subsystems.len()))
        }
    }
}

/// Joins the federation as `name`, runs `body` and leaves: finalized after a run to its end,
/// with the error reported to the whole federation otherwise.
fn joined(
    helics: &Helics,
    name: &str,
    run: &Run,
    body: impl FnOnce(&mut Federate) -> Result<AgentSummary, FederateError>,
) -> Result<AgentSummary, FederateError> {
    let mut fed = helics.federate(name, &run.connect)?;
    match body(&mut fed) {
        Ok(summary) => {
            fed.finalize()?;
            Ok(summary)
        }
        Err(e) => {
            fed.global_error(&format!("{name}: {e}"));
            Err(e)
        }
    }
}

/// The slow EMPC's solve at its sample `t`, as the message of the decision it holds to the fast
/// agents.
fn slow_message(
    dempc: &mut Dempc,
    fed: &Federate,
    m: &Measurement,
    t: f64,
) -> Result<Vec<u8>, FederateError> {
    let solve = dempc
        .slow_sample(m)?
        .ok_or_else(|| protocol(fed, format!("the slow EMPC did not sample at t = {t} s")))?;
    Ok(SlowMsg {
        t,
        decision: dempc.held_slow()?,
        solve,
    }
    .encode())
}

/// The slow EMPC's decisions as a fast agent reads them, and the figures of its last solve.
struct SlowInput {
    input: SlowRateInput<SlowMsg>,
    last: Option<SlowSolve>,
}

/// The slow decision held at sample `t`, the slow solve's figures if it sampled then, and
/// whether its decision came late: then the decision held so far is kept over this sample and
/// the figures are a fallback's ([`crate::late`]).
fn slow_decision(
    fed: &mut Federate,
    dempc: &mut Dempc,
    slow: &mut SlowInput,
    t: f64,
) -> Result<(SlowDecision, Option<SlowSolve>, bool), FederateError> {
    if let Some(msg) = slow.input.overdue(fed, t)? {
        // Late, not lost: held from now on, as the slow EMPC holds it.
        dempc.hold_slow(msg.t, msg.decision);
        slow.last = Some(msg.solve);
    }
    if !dempc.slow_due(t) {
        return Ok((dempc.held_slow()?, None, false));
    }
    if let Some(msg) = slow.input.due(fed, t)? {
        dempc.hold_slow(t, msg.decision.clone());
        slow.last = Some(msg.solve);
        return Ok((msg.decision, Some(msg.solve), false));
    }
    let held = dempc.held_slow().map_err(|_| {
        protocol(
            fed,
            format!(
                "no slow EMPC decision for t = {t} s in its slot, and none held to fall back on"
            ),
        )
    })?;
    let fallback = SlowSolve {
        solve_time: 0.0,
        fallback: true,
        cost: slow.last.map_or(f64::NAN, |s| s.cost),
        qp_fallbacks: 0,
    };
    Ok((held, Some(fallback), true))
}

fn fast_loop(
    fed: &mut Federate,
    dempc: &mut Dempc,
    clock: &Clock,
    run: &Run,
    j: usize,
) -> Result<AgentSummary, FederateError> {
    let n = dempc.agent_names().len();
    if j >= n {
        return Err(protocol(
            fed,
            format!("the DEMPC has {n} fast agents, not {}", j + 1),
        ));
    }
    let shapes: Vec<AgentShape> = (0..n).map(|l| dempc.agent_shape(l)).collect();
    let meas = fed.subscribe(&run.site.key("measurement"))?;
    let mut slow_in = SlowInput {
        input: SlowRateInput::new(
            fed.subscribe(&run.site.key("slow"))?,
            "slow EMPC decision",
            SlowMsg::decode,
            |m| m.t,
        ),
        last: None,
    };
    let mut others = Vec::new();
    for l in (0..n).filter(|&l| l != j) {
        others.push((l, fed.subscribe(&run.site.key(&Role::Fast(l).to_string()))?));
    }
    let mine = fed.publish(&run.site.key(&Role::Fast(j).to_string()))?;
    let action_out = if j == 0 {
        Some(fed.publish(&run.site.key("action"))?)
    } else {
        None
    };
    fed.enter_executing()?;
    let mut summary = AgentSummary::default();
    let c_max = clock.c_max;
    for k in 0..clock.samples {
        let t = clock.time(k);
        let t_rel = t - clock.t0;
        if let Some(f) = &run.fault {
            f.commit_fatal(t_rel, clock.step);
        }
        fed.request_time(clock.round(k, 0))?;
        let m: Measurement = measurement(fed, meas, t)?.m;
        let (slow, slow_solve, slow_late) = slow_decision(fed, dempc, &mut slow_in, t)?;
        summary.late += u64::from(slow_late);
        let mut it = dempc.start_iterate(&m, &slow);
        // Rounds of this sample with a message of each agent: a neighbour silent for a whole
        // sample has died or left (a late one misses a round, not all).
        let mut heard = vec![0u32; n];
        let mut c = 0;
        loop {
            let own = dempc.agent_round(j, &m, &slow, &it, c as usize)?;
            let fault = |kind| {
                run.fault
                    .is_some_and(|f| f.strikes(kind, t_rel, clock.step))
            };
            if fault(FaultKind::Garbage) {
                fed.send(mine, GARBAGE)?;
            } else if !(c == 0 && fault(FaultKind::Late)) {
                let msg = RoundMsg {
                    t,
                    round: c,
                    agent: j as u32,
                    result: own.clone(),
                };
                fed.send(mine, &msg.encode())?;
            }
            it.rounds += 1;
            summary.rounds += 1;
            fed.request_time(clock.round(k, c + 1))?;
            let mut rounds: Vec<Option<AgentRound>> = vec![None; n];
            rounds[j] = Some(own);
            for &(l, input) in &others {
                let Some(bytes) = fed.receive(input)? else {
                    continue;
                };
                let what = format!("round {c} message of {}", Role::Fast(l));
                let msg = RoundMsg::decode(&bytes, l, shapes[l]).map_err(wire(fed, &what, t))?;
                // A message of an earlier round or sample came late: it is not this round's.
                if msg.t == t && msg.round == c {
                    rounds[l] = Some(msg.result);
                    heard[l] += 1;
                }
            }
            // A missing neighbour counts as unsettled: every agent decides alike.
            let done = converged(
                c as usize,
                rounds.iter().map(|r| r.as_ref().is_some_and(|r| r.settled)),
            ) || c + 1 == c_max;
            summary.late += rounds.iter().filter(|r| r.is_none()).count() as u64;
            dempc.record_round(&mut it, c as usize, rounds);
            if done {
                break;
            }
            c += 1;
        }
        if let Some(&(l, _)) = others.iter().find(|&&(l, _)| heard[l] == 0) {
            return Err(protocol(
                fed,
                format!(
                    "no message from {} in any round of the sample at t = {t} s (it died or left the federation)",
                    Role::Fast(l)
                ),
            ));
        }
        let (action, decision) = dempc.finish_sample(&m, &slow, slow_solve, it);
        if let Some(out) = action_out {
            send_action(fed, out, t, action, decision)?;
        }
        summary.samples += 1;
    }
    Ok(summary)
}
