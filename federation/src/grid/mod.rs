//! Many IES sites under one grid operator: an aggregator federate splits one grid regulation
//! instruction among the sites and reports the fleet.
//!
//! The grid's instruction is a normalized regulation signal `r(t)` in [-1, 1] (per minute, held,
//! as the paper's xi): the realization of xi at the grid's seed divided by the case's capacity
//! c. The fleet's regulation request is `D(t) = r(t) sum_j c_j y_j^b(t)` kW (every site offers
//! its capacity `c_j` times its day-ahead baseline `y_j^b`). The aggregator splits `D` in
//! proportion to the offered capacities: site i gets `D_i = D c_i y_i^b / sum_j c_j y_j^b =
//! r c_i y_i^b` kW, that is the regulation factor
//!
//! ```text
//!     xi_i(t) = c_i r(t)           (site i's instruction (1 + xi_i) y_i^b, paper eq. 14a)
//! ```
//!
//! so the sites' instructions add up to the fleet's `sum_i y_i^b + D`. With one site the split
//! is the site's own xi: `--sites 1` is the single-site study.
//!
//! - [`messages`]: the offer, the split and the site's report as bytes;
//! - [`aggregator`]: the aggregator federate and the fleet's figures.

pub mod aggregator;
pub mod messages;

use scenario::{Scenario, ScenarioError};

/// The grid operator's normalized regulation signal r, per minute of the day.
pub fn grid_signal(
    scenario: &Scenario,
    capacity: f64,
    seed: u64,
) -> Result<Vec<f64>, ScenarioError> {
    let xi = scenario::realize(scenario, capacity, seed)?.xi;
    Ok(xi
        .values()
        .iter()
        .map(|&v| if capacity > 0.0 { v / capacity } else { 0.0 })
        .collect())
}

/// Site i's regulation factor per minute for its offered capacity `capacity` (the rule of
/// this module: in proportion to the offered capacity).
pub fn split(signal: &[f64], capacity: f64) -> Vec<f64> {
    signal.iter().map(|&r| capacity * r).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_site_gets_its_own_xi_and_shares_add_up() {
        let scenario = Scenario::default_day().unwrap();
        let c = 0.25;
        let seed = scenario.generator.seed;
        let r = grid_signal(&scenario, c, seed).unwrap();
        assert!(r.iter().all(|v| (-1.0..=1.0).contains(v)));
        assert!(r.iter().any(|&v| v != 0.0));
        let own = scenario::realize(&scenario, c, seed).unwrap().xi;
        let xi = split(&r, c);
        let same = xi
            .iter()
            .zip(own.values())
            .filter(|(a, b)| (*a - *b).abs() <= 1e-15)
            .count();
        assert_eq!(same, own.values().len());
        // Two sites offering c1 y1 and c2 y2: their deviations add up to D.
        let (y1, y2, c2) = (800.0, 300.0, 0.1);
        for &rt in &r[..60] {
            let d = rt * (c * y1 + c2 * y2);
            let sum = split(&[rt], c)[0] * y1 + split(&[rt], c2)[0] * y2;
            assert!((sum - d).abs() <= 1e-9 * (1.0 + d.abs()));
        }
        assert!(grid_signal(&scenario, 0.0, seed)
            .unwrap()
            .iter()
            .all(|&v| v == 0.0));
    }
}
