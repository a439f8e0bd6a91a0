//! The plant's side of the federation: a [`Controller`] for the closed-loop master that sends
//! each measurement to the agents through HELICS and returns the action they publish, so that
//! the plant federate is the harness's own master (`ies run`'s loop, FMU, KPIs and writers)
//! with the controller (the DEMPC, or a supervisory baseline) in other processes.

use controllers::closed_loop::{Action, ControlError, Controller, Decision, Measurement};
use controllers::problems::Problem;

use crate::clock::Clock;
use crate::grid::messages::{OfferMsg, ReportMsg, SplitMsg};
use crate::helics::{Federate, Helics, HelicsError, InputId, PublicationId};
use crate::messages::{ActionMsg, MeasurementMsg};
use crate::role::Role;
use crate::site::Site;

/// The federated controller (P1's DEMPC, or a supervisory baseline P2 to P4) as seen from the
/// plant federate.
#[derive(Debug)]
pub struct RemoteController {
    problem: Problem,
    label: String,
    fed: Federate,
    clock: Clock,
    measurement: PublicationId,
    action: InputId,
    applied: Option<Action>,
    failed: bool,
    grid: Option<GridLink>,
}

/// A site plant's publications and inputs with the aggregator.
#[derive(Debug, Clone, Copy)]
struct GridLink {
    site: u32,
    offer: PublicationId,
    split: InputId,
    report: PublicationId,
}

impl RemoteController {
    /// Joins the federation of `problem`'s agents as `site`'s plant and waits (at most the
    /// timeout) for every other federate to join.
    pub fn connect(
        helics: &Helics,
        problem: Problem,
        site: &Site,
        clock: Clock,
        connect: &crate::helics::FederateConfig,
    ) -> Result<Self, HelicsError> {
        Self::join(helics, problem, site, clock, connect, false)
    }

    /// [`RemoteController::connect`] for one site of a fleet under an aggregator
    /// ([`crate::grid`]): the plant also offers its capacity and receives its split.
    pub fn connect_site(
        helics: &Helics,
        site: &Site,
        clock: Clock,
        connect: &crate::helics::FederateConfig,
    ) -> Result<Self, HelicsError> {
        Self::join(helics, Problem::P1, site, clock, connect, true)
    }

    fn join(
        helics: &Helics,
        problem: Problem,
        site: &Site,
        clock: Clock,
        connect: &crate::helics::FederateConfig,
        grid: bool,
    ) -> Result<Self, HelicsError> {
        let mut fed = helics.federate(&site.federate_name(&Role::Plant.to_string()), connect)?;
        let measurement = fed.publish(&site.key("measurement"))?;
        let action = fed.subscribe(&site.key("action"))?;
        let grid = if grid {
            Some(GridLink {
                site: site.index as u32,
                offer: fed.publish(&site.key("offer"))?,
                split: fed.subscribe(&site.key("split"))?,
                report: fed.publish(&site.key("report"))?,
            })
        } else {
            None
        };
        fed.enter_executing()?;
        Ok(Self {
            problem,
            label: format!("{} (federated)", problem.name()),
            fed,
            clock,
            measurement,
            action,
            applied: None,
            failed: false,
            grid,
        })
    }

    fn grid_link(&self) -> Result<GridLink, String> {
        self.grid
            .ok_or_else(|| format!("{}: not a site of a fleet", self.fed.name()))
    }

    /// Offers `capacity` to the aggregator and returns the site's regulation factor xi_i per
    /// minute of the day (before sample 0).
    pub fn split(&mut self, capacity: f64) -> Result<Vec<f64>, String> {
        let g = self.grid_link()?;
        let offer = OfferMsg {
            site: g.site,
            capacity,
        };
        let name = self.fed.name().to_string();
        let fail = |e: HelicsError| format!("{name}: {e}");
        self.fed.send(g.offer, &offer.encode()).map_err(fail)?;
        self.fed
            .request_time(self.clock.split_read())
            .map_err(fail)?;
        let bytes = self
            .fed
            .receive(g.split)
            .map_err(fail)?
            .ok_or_else(|| format!("{name}: no split from the aggregator in its slot"))?;
        let msg = SplitMsg::decode(&bytes)
            .map_err(|e| format!("{name}: malformed split from the aggregator: {e}"))?;
        if msg.site != g.site {
            return Err(format!("{name}: the split names site {}", msg.site));
        }
        Ok(msg.xi)
    }

    /// Sends the site's report to the aggregator at the end of the run and leaves.
    pub fn report(&mut self, report: &ReportMsg) -> Result<(), String> {
        let g = self.grid_link()?;
        let name = self.fed.name().to_string();
        let fail = |e: HelicsError| format!("{name}: {e}");
        let t = self.clock.report();
        self.fed.request_time(t).map_err(fail)?;
        self.fed
            .send(
                g.report,
                &report.encode(self.clock.time(self.clock.samples)),
            )
            .map_err(fail)?;
        self.fed.finalize().map_err(fail)
    }

    /// Reports `message` to the whole federation (a failure of the plant's own side).
    pub fn fail(&mut self, message: &str) {
        if !self.failed {
            self.failed = true;
            self.fed
                .global_error(&format!("{}: {message}", self.fed.name()));
        }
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
            .ok_or_else(|| {
                format!(
                    "no action from {}'s agents for t = {} s in its slot",
                    self.problem.name(),
                    m.t
                )
            })?;
        let a = ActionMsg::decode(&bytes)
            .map_err(|e| format!("malformed action at t = {} s: {e}", m.t))?;
        if a.t != m.t {
            return Err(format!("the action of t = {} s came at t = {} s", a.t, m.t));
        }
        self.applied = Some(a.action);
        Ok((a.action, a.decision))
    }
}

impl Controller for RemoteController {
    fn name(&self) -> &str {
        self.problem.name()
    }

    fn act(&mut self, m: &Measurement) -> Result<(Action, Decision), ControlError> {
        if self.failed {
            return Err(ControlError::Failed {
                controller: self.label.clone(),
                message: "the federation has failed".into(),
            });
        }
        self.exchange(m).map_err(|message| {
            self.failed = true;
            let message = format!("{}: {message}", self.fed.name());
            self.fed.global_error(&message);
            ControlError::Failed {
                controller: self.label.clone(),
                message,
            }
        })
    }
}
