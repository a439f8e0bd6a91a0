//! The plant's side of the federation: a [`Controller`] for the closed-loop master that sends
//! each measurement to the agents through HELICS and returns the action they publish, so that
//! the plant federate is the harness's own master (`ies run`'s loop, FMU, KPIs and writers)
//! with the DEMPC in other processes.

use controllers::closed_loop::{Action, ControlError, Controller, Decision, Measurement};

use crate::clock::Clock;
use crate::helics::{Federate, Helics, HelicsError, InputId, PublicationId};
use crate::messages::{ActionMsg, MeasurementMsg};
use crate::role::Role;
use crate::site::Site;

/// The DEMPC (P1) as seen from the plant federate.
#[derive(Debug)]
pub struct RemoteDempc {
    fed: Federate,
    clock: Clock,
    measurement: PublicationId,
    action: InputId,
    applied: Option<Action>,
    failed: bool,
}

impl RemoteDempc {
    /// Joins the federation as `site`'s plant and waits (at most the timeout) for every other
    /// federate to join.
    pub fn connect(
        helics: &Helics,
        site: &Site,
        clock: Clock,
        connect: &crate::helics::FederateConfig,
    ) -> Result<Self, HelicsError> {
        let mut fed = helics.federate(&site.federate_name(&Role::Plant.to_string()), connect)?;
        let measurement = fed.publish(&site.key("measurement"))?;
        let action = fed.subscribe(&site.key("action"))?;
        fed.enter_executing()?;
        Ok(Self {
            fed,
            clock,
            measurement,
            action,
            applied: None,
            failed: false,
        })
    }

    fn exchange(&mut self, m: &Measurement) -> Result<(Action, Decision), String> {
        let k = self.clock.sample_of(m.t);
        if k > 0 {
            self.fed
                .request_time(self.clock.sample(k))
                .map_err(|e| e.to_string())?;
        }
        let msg = MeasurementMsg {
            m: *m,
            applied: self.applied,
        };
        self.fed
            .send(self.measurement, &msg.encode())
            .map_err(|e| e.to_string())?;
        self.fed
            .request_time(self.clock.action(k))
            .map_err(|e| e.to_string())?;
        let bytes = self
            .fed
            .receive(self.action)
            .map_err(|e| e.to_string())?
            .ok_or_else(|| format!("no action from the DEMPC for t = {} s in its slot", m.t))?;
        let a = ActionMsg::decode(&bytes)
            .map_err(|e| format!("malformed action at t = {} s: {e}", m.t))?;
        if a.t != m.t {
            return Err(format!("the action of t = {} s came at t = {} s", a.t, m.t));
        }
        self.applied = Some(a.action);
        Ok((a.action, a.decision))
    }
}

impl Controller for RemoteDempc {
    fn name(&self) -> &str {
        "P1"
    }

    fn act(&mut self, m: &Measurement) -> Result<(Action, Decision), ControlError> {
        if self.failed {
            return Err(ControlError::Failed {
                controller: "P1 (federated)".into(),
                message: "the federation has failed".into(),
            });
        }
        self.exchange(m).map_err(|message| {
            self.failed = true;
            let message = format!("{}: {message}", self.fed.name());
            self.fed.global_error(&message);
            ControlError::Failed {
                controller: "P1 (federated)".into(),
                message,
            }
        })
    }
}
