//! What every federate of one IES site builds alike from the same arguments: the case's
//! scenario realization, the day-ahead plan and the decomposition (deterministic, so each
//! process computes them itself and they agree bit for bit), and the site's publication keys.

use controllers::closed_loop::ControlError;
use controllers::problems::Setup;
use plant_model::Plant;
use scenario::{Case, Scenario, ScenarioError};
use schedule::{plan_day, Schedule, ScheduleSettings};

/// Errors of building a site.
#[derive(Debug, thiserror::Error)]
pub enum SiteError {
    /// The scenario or case.
    #[error("scenario: {0}")]
    Scenario(#[from] ScenarioError),
    /// The case has several capacities (Case 3's sweep): one federation runs one.
    #[error("case {case} sweeps {n} capacities; a federation runs one (cases 1 and 2)")]
    Sweep {
        /// The case.
        case: u32,
        /// Its capacities.
        n: usize,
    },
    /// The day-ahead plan.
    #[error("day-ahead plan: {0}")]
    Plan(String),
    /// The decomposition.
    #[error(transparent)]
    Control(#[from] ControlError),
}

/// One IES site of a federation.
#[derive(Debug, Clone, PartialEq)]
pub struct Site {
    /// Site index (0 for a single site).
    pub index: usize,
    /// The paper's case.
    pub case: u32,
    /// Seed of the real-time curves.
    pub seed: u64,
}

impl Site {
    /// The case's single regulation capacity.
    pub fn capacity(&self) -> Result<f64, SiteError> {
        let caps = Case::from_number(self.case)?.capacities();
        match caps.as_slice() {
            [c] => Ok(*c),
            _ => Err(SiteError::Sweep {
                case: self.case,
                n: caps.len(),
            }),
        }
    }

    /// The day-ahead plan of this case (the same for every site and seed: it is made from the
    /// day-ahead forecast), as `ies run` plans it.
    pub fn plan(&self) -> Result<Schedule, SiteError> {
        let capacity = self.capacity()?;
        plan_day(
            &Plant::default(),
            &Scenario::default_day()?,
            &ScheduleSettings::for_capacity(capacity),
        )
        .map_err(|e| SiteError::Plan(e.to_string()))
    }

    /// The controllers' set-up, as `ies run` builds it for this case and seed, with `plan`
    /// (planned here when none is given).
    pub fn setup(&self, plan: Option<&Schedule>) -> Result<Setup, SiteError> {
        let capacity = self.capacity()?;
        let schedule = match plan {
            Some(p) if p.capacity == capacity => p.clone(),
            Some(p) => {
                return Err(SiteError::Plan(format!(
                    "the plan given offers capacity {}, the case {capacity}",
                    p.capacity
                )))
            }
            None => self.plan()?,
        };
        let scenario = Scenario::default_day()?;
        let realization = scenario::realize(&scenario, capacity, self.seed)?;
        Ok(Setup::new(
            Plant::default(),
            scenario,
            realization,
            schedule,
        )?)
    }

    /// The publication key of `what` (`measurement`, `slow`, `fast1`, `action`) at this site.
    pub fn key(&self, what: &str) -> String {
        format!("ies/site{}/{what}", self.index)
    }

    /// The HELICS federate name of `role` at this site.
    pub fn federate_name(&self, role: &str) -> String {
        format!("site{}_{role}", self.index)
    }
}
