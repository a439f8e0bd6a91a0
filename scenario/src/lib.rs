//! Scenario data and the seeded real-time curve generator.
//!
//! A scenario is one operating day of the grid-connected IES (paper section 5.2): the day-ahead
//! hourly forecasts of the disturbances w = [t_a, S_ra, P_d, Q_o], the hourly wholesale price
//! p_se and the other prices of paper eq. (5c), the shape of the day-ahead regulation factor xi,
//! the comfort band of the building temperature t_br, and the storage references' end-of-day
//! rule. [`Scenario::load`] reads it from TOML (see `scenarios/README.md`); [`realize`] turns it
//! into the 1-minute real-time curves for one available regulation capacity c and one seed;
//! [`Case`] gives the paper's three cases.
//!
//! Time is always seconds from 00:00 of the scenario day (local standard time); curves are
//! periodic with the day.
//!
//! ```
//! let day = scenario::Scenario::default_day().unwrap();
//! let run = scenario::Case::One.realize(&day).unwrap().remove(0);
//! let w = run.disturbance(18_780.0);          // [t_a degC, S_ra W/m2, P_d kW, Q_o kW]
//! let xi = run.xi(18_780.0);                  // within +-0.25
//! let p_se = day.prices.p_se(18_780.0);       // CAD/MWh
//! let [lo, hi] = day.comfort.band(18_780.0);  // degC
//! assert!(xi.abs() <= 0.25 && lo < hi && p_se > 0.0 && w[0] > 0.0);
//! ```

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod bounds;
pub mod curve;
pub mod error;
pub mod forecast;
pub mod generator;
pub mod preset;
pub mod spec;

pub use curve::{hour_of, minute_of, Curve, Interp, DAY_S, HOURS, MINUTES};
pub use error::{Result, ScenarioError};
pub use forecast::{Now, Predictor, Preview};
pub use generator::{realize, Realization, RNG_NAME};
pub use preset::Case;
pub use spec::{
    ComfortBand, Contract, DayAhead, EndOfDay, GeneratorSettings, Prices, Scenario, StorageRule,
};

/// The name of the default scenario ([`Scenario::named_or_load`]).
pub const DEFAULT_SCENARIO: &str = "hot-summer-day";

/// The text of the default scenario, `scenarios/hot-summer-day.toml`, compiled in.
pub const DEFAULT_SCENARIO_TOML: &str = include_str!("../../scenarios/hot-summer-day.toml");

/// The scenarios of `scenarios/`, compiled in, by name: the default day and the same day
/// without a contract (the study's earlier day, kept for comparison).
pub const NAMED_SCENARIOS: [(&str, &str); 2] = [
    ("hot-summer-day", DEFAULT_SCENARIO_TOML),
    (
        "hot-summer-day-merchant",
        include_str!("../../scenarios/hot-summer-day-merchant.toml"),
    ),
];

/// Path of the default scenario file in the source tree.
pub const DEFAULT_SCENARIO_PATH: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../scenarios/hot-summer-day.toml"
);

impl Scenario {
    /// The default scenario (a hot summer day for a commercial site; see `scenarios/README.md`).
    pub fn default_day() -> Result<Self> {
        let mut s = Self::parse(DEFAULT_SCENARIO_TOML, "scenarios/hot-summer-day.toml")?;
        s.source = Some(std::path::PathBuf::from("scenarios/hot-summer-day.toml"));
        Ok(s)
    }

    /// The compiled-in scenario `name` ([`NAMED_SCENARIOS`]), or else the file at path `name`.
    pub fn named_or_load(name: &str) -> Result<Self> {
        match NAMED_SCENARIOS.iter().find(|(n, _)| *n == name) {
            Some((n, text)) => {
                let origin = format!("scenarios/{n}.toml");
                let mut s = Self::parse(text, &origin)?;
                s.source = Some(std::path::PathBuf::from(origin));
                Ok(s)
            }
            None => Self::load(name),
        }
    }

    /// This scenario's realization for capacity `capacity` with the scenario's seed.
    pub fn realize(&self, capacity: f64) -> Result<Realization> {
        realize(self, capacity, self.generator.seed)
    }
}
