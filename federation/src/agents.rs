//! The DEMPC's agents as federates: the slow EMPC and each fast agent in its own process, each
//! running its part of a sample with the same code as the in-process controller (the public
//! steps of [`Dempc`]), at the slots of [`Clock`].
//!
//! A fast agent whose neighbour's round message is missing in its slot (late) keeps that
//! neighbour's previous trajectory (at round 0 its shifted previous plan) and counts a
//! fallback; a malformed message, a missing measurement or slow decision, or a HELICS timeout
//! is an error that is reported to the whole federation and ends it.

use controllers::closed_loop::{ControlError, Measurement};
use controllers::dempc::{converged, AgentRound, AgentShape, Dempc, SlowDecision, SlowSolve};

use crate::clock::{Clock, ClockError};
use crate::fault::{Fault, FaultKind, GARBAGE};
use crate::helics::{Federate, FederateConfig, Helics, HelicsError, InputId};
use crate::messages::{ActionMsg, MeasurementMsg, RoundMsg, SlowMsg};
use crate::role::Role;
use crate::site::{Site, SiteError};
use crate::wire::WireError;

/// Errors of a federate.
#[derive(Debug, thiserror::Error)]
pub enum FederateError {
    /// HELICS failed or timed out.
    #[error(transparent)]
    Helics(#[from] HelicsError),
    /// The site could not be built.
    #[error(transparent)]
    Site(#[from] SiteError),
    /// The clock's settings.
    #[error(transparent)]
    Clock(#[from] ClockError),
    /// The controller failed.
    #[error(transparent)]
    Control(#[from] ControlError),
    /// A malformed message.
    #[error("{federate}: malformed {what} at t = {t} s")]
    Wire {
        /// The receiving federate.
        federate: String,
        /// The message.
        what: String,
        /// Sample time, s since 00:00.
        t: f64,
        /// What was wrong.
        #[source]
        source: WireError,
    },
    /// An expected message did not come in its slot.
    #[error("{federate}: {what}")]
    Protocol {
        /// The federate.
        federate: String,
        /// What was missing.
        what: String,
    },
}

/// What a federate needs besides its role.
#[derive(Debug, Clone)]
pub struct Run {
    /// The site.
    pub site: Site,
    /// Start of the run, s since 00:00.
    pub t0: f64,
    /// Duration, s.
    pub duration: f64,
    /// Communication step, s.
    pub step: f64,
    /// HELICS connection.
    pub connect: FederateConfig,
    /// A fault to commit (tests).
    pub fault: Option<Fault>,
    /// The day-ahead plan computed once for the federation (none: planned here).
    pub plan: Option<schedule::Schedule>,
}

/// Figures of an agent's run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct AgentSummary {
    /// Samples run.
    pub samples: u64,
    /// Coordination rounds run (fast agents).
    pub rounds: u64,
    /// Fallbacks counted for late neighbours' messages.
    pub late: u64,
}

/// Runs agent `role` (slow or fast) of `run` to the end; `ready` is called once its set-up
/// is built, before it joins the federation.
pub fn run_agent(
    helics: &Helics,
    role: Role,
    run: &Run,
    ready: impl FnOnce(),
) -> Result<AgentSummary, FederateError> {
    let setup = run.site.setup(run.plan.as_ref())?;
    let mut dempc = Dempc::new(&setup)?;
    ready();
    let clock = Clock::new(run.t0, run.duration, run.step, dempc.settings().c_max)?;
    let name = run.site.federate_name(&role.to_string());
    let mut fed = helics.federate(&name, &run.connect)?;
    let result = match role {
        Role::Slow => slow_loop(&mut fed, &mut dempc, &clock, run),
        Role::Fast(j) => fast_loop(&mut fed, &mut dempc, &clock, run, j),
        Role::Plant | Role::Aggregator => Err(FederateError::Protocol {
            federate: name.clone(),
            what: format!("the {role} is not an agent of the DEMPC"),
        }),
    };
    match result {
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

/// Reads `input`'s message of the sample at `t`, which must have been updated.
fn need(fed: &mut Federate, input: InputId, what: &str, t: f64) -> Result<Vec<u8>, FederateError> {
    fed.receive(input)?.ok_or_else(|| FederateError::Protocol {
        federate: fed.name().to_string(),
        what: format!("no {what} for t = {t} s in its slot"),
    })
}

fn wire(fed: &Federate, what: &str, t: f64) -> impl FnOnce(WireError) -> FederateError {
    let (federate, what) = (fed.name().to_string(), what.to_string());
    move |source| FederateError::Wire {
        federate,
        what,
        t,
        source,
    }
}

fn measurement(
    fed: &mut Federate,
    input: InputId,
    t: f64,
) -> Result<MeasurementMsg, FederateError> {
    let bytes = need(fed, input, "measurement", t)?;
    let msg = MeasurementMsg::decode(&bytes).map_err(wire(fed, "measurement", t))?;
    if msg.m.t != t {
        return Err(FederateError::Protocol {
            federate: fed.name().to_string(),
            what: format!("the measurement of t = {} s came at t = {t} s", msg.m.t),
        });
    }
    Ok(msg)
}

fn slow_loop(
    fed: &mut Federate,
    dempc: &mut Dempc,
    clock: &Clock,
    run: &Run,
) -> Result<AgentSummary, FederateError> {
    let meas = fed.subscribe(&run.site.key("measurement"))?;
    let out = fed.publish(&run.site.key("slow"))?;
    fed.enter_executing()?;
    let mut summary = AgentSummary::default();
    for k in 0..clock.samples {
        let t = clock.time(k);
        if !dempc.slow_due(t) {
            continue;
        }
        if let Some(f) = &run.fault {
            f.commit_fatal(t - clock.t0, clock.step);
        }
        fed.request_time(clock.slow(k))?;
        let msg = measurement(fed, meas, t)?;
        if let Some(a) = &msg.applied {
            dempc.record_applied(a);
        }
        let solve = dempc
            .slow_sample(&msg.m)?
            .ok_or_else(|| FederateError::Protocol {
                federate: fed.name().to_string(),
                what: format!("the slow EMPC did not sample at t = {t} s"),
            })?;
        let bytes = if run
            .fault
            .is_some_and(|f| f.strikes(FaultKind::Garbage, t - clock.t0, clock.step))
        {
            GARBAGE.to_vec()
        } else {
            SlowMsg {
                t,
                decision: dempc.held_slow()?,
                solve,
            }
            .encode()
        };
        fed.send(out, &bytes)?;
        summary.samples += 1;
    }
    Ok(summary)
}

/// The slow decision held at sample `t` and the slow solve's figures if it sampled then.
fn slow_decision(
    fed: &mut Federate,
    dempc: &mut Dempc,
    input: InputId,
    t: f64,
) -> Result<(SlowDecision, Option<SlowSolve>), FederateError> {
    if !dempc.slow_due(t) {
        return Ok((dempc.held_slow()?, None));
    }
    let bytes = need(fed, input, "slow EMPC decision", t)?;
    let msg = SlowMsg::decode(&bytes).map_err(wire(fed, "slow EMPC decision", t))?;
    if msg.t != t {
        return Err(FederateError::Protocol {
            federate: fed.name().to_string(),
            what: format!(
                "the slow EMPC's decision of t = {} s came at t = {t} s",
                msg.t
            ),
        });
    }
    dempc.hold_slow(t, msg.decision.clone());
    Ok((msg.decision, Some(msg.solve)))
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
        return Err(FederateError::Protocol {
            federate: fed.name().to_string(),
            what: format!("the DEMPC has {n} fast agents, not {}", j + 1),
        });
    }
    let shapes: Vec<AgentShape> = (0..n).map(|l| dempc.agent_shape(l)).collect();
    let meas = fed.subscribe(&run.site.key("measurement"))?;
    let slow_in = fed.subscribe(&run.site.key("slow"))?;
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
        let (slow, slow_solve) = slow_decision(fed, dempc, slow_in, t)?;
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
            for (l, r) in rounds.into_iter().enumerate() {
                match r {
                    Some(r) => it.record(l, r),
                    None => {
                        it.fallbacks += 1;
                        summary.late += 1;
                    }
                }
            }
            if done {
                break;
            }
            c += 1;
        }
        if let Some(&(l, _)) = others.iter().find(|&&(l, _)| heard[l] == 0) {
            return Err(FederateError::Protocol {
                federate: fed.name().to_string(),
                what: format!(
                    "no message from {} in any round of the sample at t = {t} s (it died or left the federation)",
                    Role::Fast(l)
                ),
            });
        }
        let (action, decision) = dempc.finish_sample(&m, &slow, slow_solve, it);
        if let Some(out) = action_out {
            fed.send(
                out,
                &ActionMsg {
                    t,
                    action,
                    decision,
                }
                .encode(),
            )?;
        }
        summary.samples += 1;
    }
    Ok(summary)
}
