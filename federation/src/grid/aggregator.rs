//! The aggregator federate: receives every site's offer, publishes each site's share of the
//! grid instruction ([`super::split`]), keeps time with the fleet over the run (every wait
//! bounded by the timeout) and, at the end, adds up the sites' reports into the fleet's
//! figures.

use scenario::Scenario;

use super::messages::{OfferMsg, ReportMsg, SplitMsg};
use super::{grid_signal, split};
use crate::agent_io::{protocol, FederateError};
use crate::clock::Clock;
use crate::helics::{Federate, FederateConfig, Helics, InputId, PublicationId};
use crate::site::Site;

/// What the aggregator needs.
#[derive(Debug, Clone)]
pub struct Fleet {
    /// The sites (index i at position i).
    pub sites: Vec<Site>,
    /// Seed of the grid's regulation signal.
    pub grid_seed: u64,
    /// The clock of the run.
    pub clock: Clock,
    /// HELICS connection.
    pub connect: FederateConfig,
}

/// One site's figures as the aggregator received them.
#[derive(Debug, Clone, PartialEq)]
pub struct SiteFigures {
    /// The site.
    pub site: usize,
    /// Seed of its real-time curves.
    pub seed: u64,
    /// Its offered capacity c_i.
    pub capacity: f64,
    /// E_p, E_t, E_e, E_glb (paper eq. 14).
    pub kpis: [f64; 4],
}

/// The fleet's figures.
#[derive(Debug, Clone, PartialEq)]
pub struct FleetFigures {
    /// Per site.
    pub sites: Vec<SiteFigures>,
    /// Sum over the sites of E_p, E_t, E_e, E_glb.
    pub sum: [f64; 4],
    /// Control samples per site.
    pub samples: usize,
    /// The grid's tracking error: sum over samples of |sum_i y1_i - sum_i (1 + xi_i) y_i^b|, kW
    /// (E_p of the fleet as one; at most the sum of the sites' E_p, deviations may cancel).
    pub grid_tracking_kw: f64,
    /// The same relative to the fleet's instruction summed over the samples; `None` when that
    /// sum is 0 kW (no sale to track, as in Case 2's hours without a baseline).
    pub grid_tracking_relative: Option<f64>,
    /// The fleet's mean instruction, kW.
    pub mean_instruction_kw: f64,
}

/// Adds up the sites' reports.
pub fn fleet_figures(sites: &[Site], capacities: &[f64], reports: &[ReportMsg]) -> FleetFigures {
    let samples = reports.iter().map(|r| r.delivered.len()).min().unwrap_or(0);
    let mut sum = [0.0; 4];
    for r in reports {
        for (s, v) in sum.iter_mut().zip(r.kpis) {
            *s += v;
        }
    }
    let (mut tracking, mut instruction) = (0.0, 0.0);
    for k in 0..samples {
        let delivered: f64 = reports.iter().map(|r| r.delivered[k]).sum();
        let instructed: f64 = reports.iter().map(|r| r.instructed[k]).sum();
        tracking += (delivered - instructed).abs();
        instruction += instructed;
    }
    let n = samples.max(1) as f64;
    FleetFigures {
        sites: sites
            .iter()
            .zip(capacities)
            .zip(reports)
            .map(|((s, &c), r)| SiteFigures {
                site: s.index,
                seed: s.seed,
                capacity: c,
                kpis: r.kpis,
            })
            .collect(),
        sum,
        samples,
        grid_tracking_kw: tracking,
        grid_tracking_relative: (instruction != 0.0).then(|| tracking / instruction.abs()),
        mean_instruction_kw: instruction / n,
    }
}

struct SiteLink {
    offer: InputId,
    split: PublicationId,
    report: InputId,
}

/// The aggregator's HELICS name.
pub const AGGREGATOR: &str = "aggregator";

fn wire_err(fed: &Federate, what: &str, source: crate::wire::WireError) -> FederateError {
    FederateError::Wire {
        federate: fed.name().to_string(),
        what: what.to_string(),
        t: 0.0,
        source,
    }
}

/// Runs the aggregator to the end of the run; `ready` is called before it joins.
pub fn run_aggregator(
    helics: &Helics,
    fleet: &Fleet,
    ready: impl FnOnce(),
) -> Result<FleetFigures, FederateError> {
    let scenario = Scenario::default_day().map_err(crate::site::SiteError::from)?;
    let capacity = fleet
        .sites
        .first()
        .map(Site::capacity)
        .transpose()?
        .unwrap_or(0.0);
    let signal =
        grid_signal(&scenario, capacity, fleet.grid_seed).map_err(crate::site::SiteError::from)?;
    ready();
    let mut fed = helics.federate(AGGREGATOR, &fleet.connect)?;
    let result = aggregate(&mut fed, fleet, &signal);
    match result {
        Ok(f) => {
            fed.finalize()?;
            Ok(f)
        }
        Err(e) => {
            fed.global_error(&format!("{AGGREGATOR}: {e}"));
            Err(e)
        }
    }
}

fn aggregate(
    fed: &mut Federate,
    fleet: &Fleet,
    signal: &[f64],
) -> Result<FleetFigures, FederateError> {
    let mut links = Vec::new();
    for s in &fleet.sites {
        links.push(SiteLink {
            offer: fed.subscribe(&s.key("offer"))?,
            split: fed.publish(&s.key("split"))?,
            report: fed.subscribe(&s.key("report"))?,
        });
    }
    fed.enter_executing()?;
    let clock = &fleet.clock;
    fed.request_time(clock.split())?;
    let mut capacities = Vec::new();
    for (s, l) in fleet.sites.iter().zip(&links) {
        let bytes = fed
            .receive(l.offer)?
            .ok_or_else(|| protocol(fed, format!("no offer from site {}", s.index)))?;
        let offer = OfferMsg::decode(&bytes).map_err(|e| wire_err(fed, "offer", e))?;
        if offer.site as usize != s.index {
            return Err(protocol(
                fed,
                format!("site {}'s offer names site {}", s.index, offer.site),
            ));
        }
        capacities.push(offer.capacity);
    }
    for ((s, l), &c) in fleet.sites.iter().zip(&links).zip(&capacities) {
        let msg = SplitMsg {
            site: s.index as u32,
            xi: split(signal, c),
        };
        fed.send(l.split, &msg.encode())?;
    }
    // Keeps time with the fleet, one sample at a time: every wait is bounded by the timeout.
    for k in 1..=clock.samples {
        fed.request_time(clock.sample(k))?;
    }
    fed.request_time(clock.fleet())?;
    let mut reports = Vec::new();
    for (s, l) in fleet.sites.iter().zip(&links) {
        let bytes = fed
            .receive(l.report)?
            .ok_or_else(|| protocol(fed, format!("no report from site {}", s.index)))?;
        let r = ReportMsg::decode(&bytes).map_err(|e| wire_err(fed, "report", e))?;
        if r.site as usize != s.index {
            return Err(protocol(
                fed,
                format!("site {}'s report names site {}", s.index, r.site),
            ));
        }
        reports.push(r);
    }
    Ok(fleet_figures(&fleet.sites, &capacities, &reports))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fleet_adds_up_and_deviations_cancel() {
        let sites: Vec<Site> = (0..2)
            .map(|i| Site {
                index: i,
                case: 1,
                seed: i as u64,
            })
            .collect();
        let reports = vec![
            ReportMsg {
                site: 0,
                kpis: [10.0, 1.0, 5.0, 2.0],
                delivered: vec![105.0, 100.0],
                instructed: vec![100.0, 100.0],
            },
            ReportMsg {
                site: 1,
                kpis: [20.0, 0.5, 4.0, 3.0],
                delivered: vec![45.0, 52.0],
                instructed: vec![50.0, 50.0],
            },
        ];
        let f = fleet_figures(&sites, &[0.25, 0.25], &reports);
        assert_eq!(f.sum, [30.0, 1.5, 9.0, 5.0]);
        assert_eq!(f.samples, 2);
        // Sample 0 cancels (+5, -5); sample 1 is +2.
        assert_eq!(f.grid_tracking_kw, 2.0);
        assert_eq!(f.mean_instruction_kw, 150.0);
        assert_eq!(f.grid_tracking_relative, Some(2.0 / 300.0));
        assert_eq!(f.sites[1].seed, 1);
    }

    #[test]
    fn no_instruction_has_no_relative_tracking_error() {
        // Case 2 (capacity 0) in hours without a baseline: 0 kW instructed, power delivered.
        let sites: Vec<Site> = (0..2)
            .map(|i| Site {
                index: i,
                case: 2,
                seed: i as u64,
            })
            .collect();
        let reports: Vec<ReportMsg> = (0..2)
            .map(|i| ReportMsg {
                site: i,
                kpis: [5.0, 0.0, 0.0, 1.0],
                delivered: vec![2.5, -2.5],
                instructed: vec![0.0, 0.0],
            })
            .collect();
        let f = fleet_figures(&sites, &[0.0, 0.0], &reports);
        assert_eq!(f.grid_tracking_kw, 10.0);
        assert_eq!(f.mean_instruction_kw, 0.0);
        assert_eq!(f.grid_tracking_relative, None);
    }
}
