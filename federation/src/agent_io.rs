//! What every agent federate shares, whichever controller it runs (the DEMPC's agents in
//! [`crate::agents`], the supervisory baselines' in [`crate::supervisory`]): its errors, its run's
//! arguments and figures, and reading the messages every agent reads.

use controllers::closed_loop::{Action, ControlError, Decision, Measurement};
use controllers::problems::Problem;

use crate::clock::{Clock, ClockError};
use crate::fault::{Fault, FaultKind, GARBAGE};
use crate::helics::{Federate, FederateConfig, HelicsError, InputId, PublicationId};
use crate::messages::{ActionMsg, MeasurementMsg};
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
    /// The controller whose agents the federation runs (P1, P2, P3 or P4).
    pub problem: Problem,
}

/// Figures of an agent's run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct AgentSummary {
    /// Samples run.
    pub samples: u64,
    /// Coordination rounds run (fast agents).
    pub rounds: u64,
    /// Fallbacks counted for late messages (module `late`).
    pub late: u64,
}

/// Reads `input`'s message of the sample at `t`, which must have been updated.
pub(crate) fn need(
    fed: &mut Federate,
    input: InputId,
    what: &str,
    t: f64,
) -> Result<Vec<u8>, FederateError> {
    fed.receive(input)?
        .ok_or_else(|| protocol(fed, format!("no {what} for t = {t} s in its slot")))
}

/// A protocol error of `fed`: what was missing or out of place among its messages.
pub(crate) fn protocol(fed: &Federate, what: String) -> FederateError {
    FederateError::Protocol {
        federate: fed.name().to_string(),
        what,
    }
}

/// Refuses the `what` of sample `sent` when it came in the slot of sample `t`.
pub(crate) fn of_sample(
    fed: &Federate,
    what: &str,
    sent: f64,
    t: f64,
) -> Result<(), FederateError> {
    if sent == t {
        Ok(())
    } else {
        Err(protocol(
            fed,
            format!("the {what} of t = {sent} s came at t = {t} s"),
        ))
    }
}

pub(crate) fn wire(fed: &Federate, what: &str, t: f64) -> impl FnOnce(WireError) -> FederateError {
    let (federate, what) = (fed.name().to_string(), what.to_string());
    move |source| FederateError::Wire {
        federate,
        what,
        t,
        source,
    }
}

pub(crate) fn measurement(
    fed: &mut Federate,
    input: InputId,
    t: f64,
) -> Result<MeasurementMsg, FederateError> {
    let bytes = need(fed, input, "measurement", t)?;
    let msg = MeasurementMsg::decode(&bytes).map_err(wire(fed, "measurement", t))?;
    of_sample(fed, "measurement", msg.m.t, t)?;
    Ok(msg)
}

/// Whether `run`'s fault turns the message of the sample at `t` into garbage.
pub(crate) fn garbage(run: &Run, clock: &Clock, t: f64) -> bool {
    run.fault
        .is_some_and(|f| f.strikes(FaultKind::Garbage, t - clock.t0, clock.step))
}
/// Whether `run`'s fault makes its message of the sample at `t` late.
pub(crate) fn late(run: &Run, clock: &Clock, t: f64) -> bool {
    run.fault
        .is_some_and(|f| f.strikes(FaultKind::Late, t - clock.t0, clock.step))
}

/// The HELICS time at which a late message of sample `k` is sent: after the slot of round 0,
/// where the fast agents read the slow EMPC's decision and the trackers the upper plan, and
/// after the slot of round 1, where the first tracker reads the others' steps.
pub(crate) fn late_slot(clock: &Clock, k: u64) -> f64 {
    clock.round(k, 2)
}

/// A slow-rate agent's solve at `t` on the measurement, encoded as the message it publishes (the
/// receiving federate names a protocol error).
pub(crate) type SampleFn<C> =
    fn(&mut C, &Federate, &Measurement, f64) -> Result<Vec<u8>, FederateError>;

/// An agent that acts at its own samples only, each on the sample's measurement, and publishes
/// one message then (P1's slow EMPC, the supervisory baselines' upper layer): the controller
/// and the three things the loop asks of it.
pub(crate) struct SlowRateAgent<'a, C> {
    /// The controller.
    pub controller: &'a mut C,
    /// Whether it samples at `t`.
    pub due: fn(&C, f64) -> bool,
    /// Records the action the plant applied over the last 5 s sample.
    pub record_applied: fn(&mut C, &Action),
    /// Its solve and message.
    pub sample: SampleFn<C>,
}

/// Runs `agent` as a federate: at each of its samples, the measurement (subscribed at the
/// site's `measurement` key), the solve and its message (published at the site's `out` key),
/// at the slow slot of the sample (multi-rate time: no time request between its samples).
pub(crate) fn slow_rate_loop<C>(
    fed: &mut Federate,
    agent: SlowRateAgent<'_, C>,
    clock: &Clock,
    run: &Run,
    out: &str,
) -> Result<AgentSummary, FederateError> {
    let meas = fed.subscribe(&run.site.key("measurement"))?;
    let out = fed.publish(&run.site.key(out))?;
    fed.enter_executing()?;
    let mut summary = AgentSummary::default();
    for k in 0..clock.samples {
        let t = clock.time(k);
        if !(agent.due)(agent.controller, t) {
            continue;
        }
        if let Some(f) = &run.fault {
            f.commit_fatal(t - clock.t0, clock.step);
        }
        fed.request_time(clock.slow(k))?;
        let msg = measurement(fed, meas, t)?;
        if let Some(a) = &msg.applied {
            (agent.record_applied)(agent.controller, a);
        }
        let bytes = (agent.sample)(agent.controller, fed, &msg.m, t)?;
        let bytes = if garbage(run, clock, t) {
            GARBAGE.to_vec()
        } else {
            bytes
        };
        if late(run, clock, t) {
            fed.request_time(late_slot(clock, k))?;
        }
        fed.send(out, &bytes)?;
        summary.samples += 1;
    }
    Ok(summary)
}

/// Sends the plant the action of the sample at `t` and what the controller reports for it.
pub(crate) fn send_action(
    fed: &mut Federate,
    out: PublicationId,
    t: f64,
    action: Action,
    decision: Decision,
) -> Result<(), FederateError> {
    let msg = ActionMsg {
        t,
        action,
        decision,
    };
    Ok(fed.send(out, &msg.encode())?)
}
