//! What every agent federate shares, whichever controller it runs (the DEMPC's agents in
//! [`crate::agents`], the supervisory baselines' in [`crate::supervisory`]): its errors, its run's
//! arguments and figures, and reading the messages every agent reads.

use controllers::closed_loop::ControlError;
use controllers::problems::Problem;

use crate::clock::ClockError;
use crate::fault::Fault;
use crate::helics::{Federate, FederateConfig, HelicsError, InputId};
use crate::messages::MeasurementMsg;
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
    /// Fallbacks counted for late neighbours' messages.
    pub late: u64,
}

/// Reads `input`'s message of the sample at `t`, which must have been updated.
pub(crate) fn need(
    fed: &mut Federate,
    input: InputId,
    what: &str,
    t: f64,
) -> Result<Vec<u8>, FederateError> {
    fed.receive(input)?.ok_or_else(|| FederateError::Protocol {
        federate: fed.name().to_string(),
        what: format!("no {what} for t = {t} s in its slot"),
    })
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
    if msg.m.t != t {
        return Err(FederateError::Protocol {
            federate: fed.name().to_string(),
            what: format!("the measurement of t = {} s came at t = {t} s", msg.m.t),
        });
    }
    Ok(msg)
}
