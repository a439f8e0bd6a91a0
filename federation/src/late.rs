//! Late messages. An agent's message that is missing in the slot where its receiver reads it is
//! late, not an error: the receiver falls back as the in-process controller falls back when a
//! solve fails, counts the fallback in the sample's decision, and goes on.
//!
//! | late message | the receiver's fallback for that sample | the sender is taken as gone when |
//! |---|---|---|
//! | fast agent l's round c trajectory | l's previous trajectory (at round 0 its shifted previous plan) | nothing of it came in any round of a sample |
//! | the slow EMPC's decision | the slow decision held so far (the references of the last slow sample, as between two slow samples) | its decision has not come by the next sample's slot |
//! | the upper layer's plan | the plan held so far, read at the sample's time (the shifted previous plan) | its plan has not come by the next sample's slot |
//! | lower tracker i's step | tracker i's inputs of its last step, within the current modes' bounds | it sent nothing at two samples in a row |
//!
//! A late message that comes afterwards is taken from then on (the slow decision and the upper
//! plan: held as if it had come in time; a round trajectory or a step of an earlier sample is
//! only a sign of life). Malformed messages and senders taken as gone are errors that name the
//! federate. The plant's measurement and the action stay errors when missing: the plant is the
//! master, which in-process waits for its controller, and no agent can act without the
//! measurement.
//!
//! The `late` fault ([`crate::fault`]) makes a federate send one message after its slot: a fast
//! agent skips its round-0 trajectory; the slow EMPC, the upper layer and a lower tracker send
//! theirs one slot after the receivers read it ([`crate::agent_io::late_slot`]).

use crate::agent_io::{of_sample, protocol, wire, FederateError};
use crate::helics::{Federate, InputId};
use crate::wire::WireError;

/// The messages of a sender at its own, slower rate (P1's slow EMPC, the baselines' upper
/// layer), as each receiver reads them at the samples where one is due, and the one that was
/// late.
pub(crate) struct SlowRateInput<M> {
    input: InputId,
    what: &'static str,
    decode: fn(&[u8]) -> Result<M, WireError>,
    time: fn(&M) -> f64,
    overdue: Option<f64>,
}

impl<M> SlowRateInput<M> {
    /// Reads `input`'s messages, `what` in reports, decoded by `decode`, of the sample time
    /// `time`.
    pub(crate) fn new(
        input: InputId,
        what: &'static str,
        decode: fn(&[u8]) -> Result<M, WireError>,
        time: fn(&M) -> f64,
    ) -> Self {
        Self {
            input,
            what,
            decode,
            time,
            overdue: None,
        }
    }

    /// The message of an earlier sample that missed its slot, at the slot of sample `t`: it
    /// must have come by now, else its sender died or left the federation.
    pub(crate) fn overdue(
        &mut self,
        fed: &mut Federate,
        t: f64,
    ) -> Result<Option<M>, FederateError> {
        let Some(of) = self.overdue else {
            return Ok(None);
        };
        let Some(bytes) = fed.receive(self.input)? else {
            return Err(protocol(
                fed,
                format!(
                    "no {} of t = {of} s by the next sample, t = {t} s (its sender died or left the federation)",
                    self.what
                ),
            ));
        };
        let msg = (self.decode)(&bytes).map_err(wire(fed, self.what, t))?;
        of_sample(fed, self.what, (self.time)(&msg), of)?;
        self.overdue = None;
        Ok(Some(msg))
    }

    /// The message of sample `t`, due now: `None` when it missed its slot (late; the caller
    /// falls back, and [`SlowRateInput::overdue`] takes it at the next sample).
    pub(crate) fn due(&mut self, fed: &mut Federate, t: f64) -> Result<Option<M>, FederateError> {
        let Some(bytes) = fed.receive(self.input)? else {
            self.overdue = Some(t);
            return Ok(None);
        };
        let msg = (self.decode)(&bytes).map_err(wire(fed, self.what, t))?;
        of_sample(fed, self.what, (self.time)(&msg), t)?;
        Ok(Some(msg))
    }
}
