//! The seeded real-time generator (paper section 5.2, Figures 10 and 12).
//!
//! For each disturbance w_j (t_a, S_ra, P_d, Q_o) the real-time value of minute m is
//!
//! ```text
//! w_j(m) = w_j^da(60 m + 30 s) * (1 + clamp(e_j(m), -b, b))
//! e_j(0) = sigma n_0,   e_j(m) = phi e_j(m-1) + sqrt(1 - phi^2) sigma n_m,   phi = exp(-1 / tau_c)
//! ```
//!
//! with w^da the day-ahead curve read linearly between hourly midpoints, n_m independent standard
//! normal draws, sigma = `relative_sigma`, b = `relative_bound` and tau_c = `correlation_min`
//! (an AR(1) process whose marginal is N(0, sigma^2); tau_c = 0 gives independent minutes).
//! Night-time irradiance stays 0 because the deviation is relative.
//!
//! The real-time regulation factor for an available capacity c (a fraction) is piecewise
//! constant over blocks of `xi_hold_min` minutes:
//!
//! ```text
//! xi(m) = clamp(c xi_shape(hour of m) + xi_sigma c n_block, -c, c)
//! ```
//!
//! Each variable draws from its own ChaCha8 stream (stream 0..3 for w, 4 for xi) of a generator
//! seeded with [`rand::SeedableRng::seed_from_u64`]. ChaCha8 and the ziggurat normal sampler of
//! `rand_distr` are defined bit for bit, so a seed gives the same curves on every machine; and
//! since the streams are separate, the weather of a seed is the same for every capacity c.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::curve::{hour_of, Curve, Interp, MINUTES};
use crate::error::{Result, ScenarioError};
use crate::spec::Scenario;

/// Name of the random-number algorithm recorded with every realization.
pub const RNG_NAME: &str = "ChaCha8Rng (rand_chacha 0.10), seed_from_u64, one stream per curve";

/// Stream numbers of the curves.
const STREAM_XI: u64 = 4;

/// One realization of the real-time day: 1-minute curves of w and xi, with what made them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Realization {
    /// The seed.
    pub seed: u64,
    /// The available regulation capacity c (fraction; 0.25 = 25 %).
    pub capacity: f64,
    /// Ambient temperature t_a, degC, per minute.
    pub t_a: Curve,
    /// Solar irradiance S_ra, W/m2, per minute.
    pub s_ra: Curve,
    /// Microgrid electric load P_d, kW, per minute.
    pub p_d: Curve,
    /// Other cooling load Q_o, kW, per minute.
    pub q_o: Curve,
    /// Real-time regulation factor xi, per minute (piecewise constant).
    pub xi: Curve,
    /// Day-ahead regulation factor c * xi_shape, hourly.
    pub xi_day_ahead: Curve,
}

impl Realization {
    /// The real-time disturbance w = [t_a, S_ra, P_d, Q_o] at `t` (s): the minute's value,
    /// held over the minute.
    pub fn disturbance(&self, t: f64) -> [f64; 4] {
        self.disturbance_with(t, Interp::Hold)
    }

    /// The real-time disturbance at `t` (s), read as `interp` says (linear is between minute
    /// midpoints).
    pub fn disturbance_with(&self, t: f64, interp: Interp) -> [f64; 4] {
        [
            self.t_a.at(t, interp),
            self.s_ra.at(t, interp),
            self.p_d.at(t, interp),
            self.q_o.at(t, interp),
        ]
    }

    /// The real-time regulation factor xi at `t` (s), piecewise constant per minute.
    pub fn xi(&self, t: f64) -> f64 {
        self.xi.at(t, Interp::Hold)
    }

    /// The day-ahead regulation factor at `t` (s), piecewise constant per hour.
    pub fn xi_day_ahead(&self, t: f64) -> f64 {
        self.xi_day_ahead.at(t, Interp::Hold)
    }

    /// The curves as CSV text: `minute,t_s,t_a,s_ra,p_d,q_o,xi`, preceded by `#` lines with
    /// the seed, the capacity and the generator.
    pub fn to_csv(&self) -> Result<String> {
        let mut out = format!(
            "# seed = {}\n# capacity = {}\n# rng = {RNG_NAME}\n",
            self.seed, self.capacity
        );
        let mut w = csv::Writer::from_writer(Vec::new());
        let io = |e: csv::Error| ScenarioError::Request(format!("cannot write CSV: {e}"));
        w.write_record(["minute", "t_s", "t_a", "s_ra", "p_d", "q_o", "xi"])
            .map_err(io)?;
        for m in 0..MINUTES {
            let row = [
                m.to_string(),
                (60 * m).to_string(),
                format!("{}", self.t_a.values()[m]),
                format!("{}", self.s_ra.values()[m]),
                format!("{}", self.p_d.values()[m]),
                format!("{}", self.q_o.values()[m]),
                format!("{}", self.xi.values()[m]),
            ];
            w.write_record(&row).map_err(io)?;
        }
        let bytes = w
            .into_inner()
            .map_err(|e| ScenarioError::Request(format!("cannot write CSV: {e}")))?;
        out.push_str(&String::from_utf8_lossy(&bytes));
        Ok(out)
    }
}

/// Generates the real-time day of `scenario` for capacity `capacity` and seed `seed`.
pub fn realize(scenario: &Scenario, capacity: f64, seed: u64) -> Result<Realization> {
    if !(0.0..=1.0).contains(&capacity) {
        return Err(ScenarioError::Request(format!(
            "regulation capacity must be a fraction in [0, 1], got {capacity}"
        )));
    }
    scenario.generator.validate()?;
    let g = &scenario.generator;
    let da = &scenario.day_ahead;
    let phi = if g.correlation_min > 0.0 {
        (-1.0 / g.correlation_min).exp()
    } else {
        0.0
    };
    let curve = |stream: u64, base: &Curve| -> Curve {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(stream);
        let innovation = (1.0 - phi * phi).sqrt() * g.relative_sigma;
        let mut e = 0.0;
        let values = (0..MINUTES)
            .map(|m| {
                let n: f64 = StandardNormal.sample(&mut rng);
                e = if m == 0 {
                    g.relative_sigma * n
                } else {
                    phi * e + innovation * n
                };
                let delta = e.clamp(-g.relative_bound, g.relative_bound);
                base.at(60.0 * m as f64 + 30.0, Interp::Linear) * (1.0 + delta)
            })
            .collect();
        per_minute(values)
    };
    let xi_day_ahead = Curve::hourly(da.xi_hourly(capacity));
    let xi = {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(STREAM_XI);
        let mut n = 0.0;
        let values = (0..MINUTES)
            .map(|m| {
                if m % g.xi_hold_min == 0 {
                    n = StandardNormal.sample(&mut rng);
                }
                let mean = xi_day_ahead.values()[hour_of(60.0 * m as f64)];
                (mean + g.xi_sigma * capacity * n).clamp(-capacity, capacity)
            })
            .collect();
        per_minute(values)
    };
    let [t_a, s_ra, p_d, q_o] = [&da.t_a, &da.s_ra, &da.p_d, &da.q_o]
        .into_iter()
        .enumerate()
        .map(|(j, base)| {
            let c = curve(j as u64, base);
            crate::bounds::check_realized(j, c.values()).map(|()| c)
        })
        .collect::<Result<Vec<_>>>()?
        .try_into()
        .expect("four disturbances");
    Ok(Realization {
        seed,
        capacity,
        t_a,
        s_ra,
        p_d,
        q_o,
        xi,
        xi_day_ahead,
    })
}

fn per_minute(values: Vec<f64>) -> Curve {
    // `values` comes from `(0..MINUTES).map(..)`, so the length always fits.
    Curve::per_minute(values).unwrap_or_else(|| unreachable!("a day has {MINUTES} minutes"))
}
