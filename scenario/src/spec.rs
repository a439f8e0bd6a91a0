//! The scenario file (TOML) and the validated [`Scenario`] built from it.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use plant_model::variables::DISTURBANCES;

use crate::bounds::day_ahead_range;
use crate::curve::{hour_of, Curve, Interp, HOURS};
use crate::error::{Result, ScenarioError};

/// A validated scenario: one day of forecasts, prices, comfort band, storage rule and the
/// settings of the real-time generator.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scenario {
    /// Short name (used in result folders).
    pub name: String,
    /// One-paragraph description.
    pub description: String,
    /// The file the scenario was read from, if any.
    pub source: Option<PathBuf>,
    /// The hour (0..24) whose day-ahead values equal the plant's nominal disturbances.
    pub design_hour: usize,
    /// Day-ahead (hourly) forecasts.
    pub day_ahead: DayAhead,
    /// Prices of paper eq. (5c).
    pub prices: Prices,
    /// Comfort band of the building temperature t_br.
    pub comfort: ComfortBand,
    /// Initial storage states and the end-of-day rule for their references.
    pub storage: StorageRule,
    /// Settings of the real-time generator.
    pub generator: GeneratorSettings,
    /// The IES's day-ahead commitment to the grid.
    pub contract: Contract,
}

/// The day-ahead forecasts: hourly samples, sample `h` being the value at `h:30`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DayAhead {
    /// Ambient temperature t_a, degC (w1).
    pub t_a: Curve,
    /// Solar irradiance S_ra, W/m2 (w2).
    pub s_ra: Curve,
    /// Microgrid electric load P_d, kW (w3).
    pub p_d: Curve,
    /// Other cooling load Q_o, kW (w4).
    pub q_o: Curve,
    /// Shape of the day-ahead regulation factor, in [-1, 1]: the day-ahead xi for an
    /// available regulation capacity c is `c * xi_shape` (hourly, held over the hour).
    pub xi_shape: Curve,
}

impl DayAhead {
    /// The forecast disturbance vector w = [t_a, S_ra, P_d, Q_o] (paper order) at `t` (s),
    /// linear between the hourly midpoints.
    pub fn disturbance(&self, t: f64) -> [f64; 4] {
        self.disturbance_with(t, Interp::Linear)
    }

    /// The forecast disturbance vector at `t` (s), read as `interp` says.
    pub fn disturbance_with(&self, t: f64, interp: Interp) -> [f64; 4] {
        [
            self.t_a.at(t, interp),
            self.s_ra.at(t, interp),
            self.p_d.at(t, interp),
            self.q_o.at(t, interp),
        ]
    }

    /// The hourly sample of w for hour `h` (0..24; wraps).
    pub fn hour(&self, h: usize) -> [f64; 4] {
        let h = h % HOURS;
        [
            self.t_a.values()[h],
            self.s_ra.values()[h],
            self.p_d.values()[h],
            self.q_o.values()[h],
        ]
    }

    /// The day-ahead regulation factor for capacity `capacity` (a fraction, 0.25 = 25 %) at
    /// `t` (s): `capacity * xi_shape(hour)`.
    pub fn xi(&self, capacity: f64, t: f64) -> f64 {
        capacity * self.xi_shape.at(t, Interp::Hold)
    }

    /// The 24 hourly day-ahead regulation factors for capacity `capacity`.
    pub fn xi_hourly(&self, capacity: f64) -> [f64; HOURS] {
        std::array::from_fn(|h| capacity * self.xi_shape.values()[h])
    }
}

/// Prices of paper eq. (5c).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Prices {
    /// Wholesale electricity price p_se, CAD/MWh, hourly (held over the hour).
    pub p_se: Curve,
    /// Microgrid electricity price p_mg, CAD/MWh.
    pub p_mg: f64,
    /// Natural gas price p_f, CAD/kg.
    pub p_f: f64,
    /// Compensation for offered regulation: p_cm = p_cm_factor * p_se.
    pub p_cm_factor: f64,
    /// Fine for undelivered regulation: p_pn = p_pn_factor * p_se.
    pub p_pn_factor: f64,
}

impl Prices {
    /// p_se at `t` (s), CAD/MWh.
    pub fn p_se(&self, t: f64) -> f64 {
        self.p_se.at(t, Interp::Hold)
    }

    /// p_cm at `t` (s), CAD/MWh.
    pub fn p_cm(&self, t: f64) -> f64 {
        self.p_cm_factor * self.p_se(t)
    }

    /// p_pn at `t` (s), CAD/MWh.
    pub fn p_pn(&self, t: f64) -> f64 {
        self.p_pn_factor * self.p_se(t)
    }
}

/// Comfort band of the building temperature t_br (degC), occupied and unoccupied hours.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ComfortBand {
    /// First occupied hour (inclusive, 0..24).
    pub occupied_from_h: usize,
    /// End of the occupied period (exclusive, 0..=24).
    pub occupied_to_h: usize,
    /// Band during occupied hours, [min, max] degC.
    pub occupied: [f64; 2],
    /// Band during unoccupied hours, [min, max] degC.
    pub unoccupied: [f64; 2],
}

impl ComfortBand {
    /// Whether hour `h` (0..24) is occupied.
    pub fn is_occupied(&self, h: usize) -> bool {
        (self.occupied_from_h..self.occupied_to_h).contains(&(h % HOURS))
    }

    /// The band [y_sp,t^min, y_sp,t^max] (degC) in force at `t` (s).
    pub fn band(&self, t: f64) -> [f64; 2] {
        self.band_of_hour(hour_of(t))
    }

    /// The band in force during hour `h`.
    pub fn band_of_hour(&self, h: usize) -> [f64; 2] {
        if self.is_occupied(h) {
            self.occupied
        } else {
            self.unoccupied
        }
    }

    /// Distance (K) of `t_br` to the band at `t` (s): 0 inside, as in paper eq. (14).
    pub fn distance(&self, t: f64, t_br: f64) -> f64 {
        let [lo, hi] = self.band(t);
        (lo - t_br).max(t_br - hi).max(0.0)
    }
}

/// How the day-ahead references of the storage states must close the day.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EndOfDay {
    /// Each storage state ends the day at its initial value (within `tolerance`).
    ReturnToInitial,
    /// Each storage state ends the day at or above its initial value (less `tolerance`).
    AtLeastInitial,
}

/// Initial storage states and the end-of-day rule.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StorageRule {
    /// The rule.
    pub rule: EndOfDay,
    /// Battery state of charge C_soc at 00:00 (x17, fraction).
    pub c_soc_initial: f64,
    /// Cold-tank water fraction C_sot at 00:00 (x19, fraction).
    pub c_sot_initial: f64,
    /// Allowed miss of the rule, in state units (fraction).
    pub tolerance: f64,
}

impl StorageRule {
    /// Interval the end-of-day value of a state that started at `initial` must lie in.
    pub fn final_interval(&self, initial: f64) -> [f64; 2] {
        match self.rule {
            EndOfDay::ReturnToInitial => [initial - self.tolerance, initial + self.tolerance],
            EndOfDay::AtLeastInitial => [initial - self.tolerance, f64::INFINITY],
        }
    }
}

/// The IES's day-ahead commitment to the grid: what the plan must offer whatever the prices.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Contract {
    /// Smallest baseline y_e^b the plan may commit in any hour, kW. With a floor at the
    /// plant's nominal export (80 kW, Table 1) the regulation band c y_e^b offered to the grid
    /// is at least c of the nominal export around the clock; 0 lets the plan sell only when
    /// the wholesale price pays (see `scenarios/README.md`).
    pub min_baseline_kw: f64,
}

/// Settings of the real-time generator (see [`crate::generator`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GeneratorSettings {
    /// Default seed.
    pub seed: u64,
    /// Standard deviation of the relative deviation of t_a, S_ra, P_d, Q_o (0.02 = 2 %).
    pub relative_sigma: f64,
    /// Bound of the relative deviation (0.06 = 6 %).
    pub relative_bound: f64,
    /// Correlation time of the deviations, min (0 = independent minutes).
    pub correlation_min: f64,
    /// Standard deviation of real-time xi around the day-ahead xi, as a fraction of c.
    pub xi_sigma: f64,
    /// Minutes over which one real-time xi draw is held (1 = a new request every minute).
    pub xi_hold_min: usize,
}

impl GeneratorSettings {
    /// Checks the ranges the generator is defined on: the deviations' sigma and bound in
    /// `[0, 0.5]`, the correlation time in `[0, 1440]` min, xi's sigma in `[0, 10]` (fractions of
    /// c), its hold time a whole number of minutes in `1..=1440`. A scenario file's `generator`
    /// section is read through it, and [`crate::realize`] draws only with settings that pass.
    ///
    /// # Errors
    /// [`ScenarioError::Settings`] for the first setting outside its range (NaN included).
    pub fn validate(&self) -> Result<()> {
        let ranges = [
            (
                "relative_sigma",
                self.relative_sigma,
                0.5,
                "a number in [0, 0.5]",
            ),
            (
                "relative_bound",
                self.relative_bound,
                0.5,
                "a number in [0, 0.5]",
            ),
            (
                "correlation_min",
                self.correlation_min,
                1440.0,
                "a number in [0, 1440] min",
            ),
            ("xi_sigma", self.xi_sigma, 10.0, "a number in [0, 10]"),
        ];
        let outside = ranges
            .into_iter()
            .find(|&(_, v, hi, _)| !(v.is_finite() && (0.0..=hi).contains(&v)));
        if let Some((setting, value, _, rule)) = outside {
            return Err(ScenarioError::Settings {
                setting,
                value: value.to_string(),
                rule,
            });
        }
        if !(1..=1440).contains(&self.xi_hold_min) {
            return Err(ScenarioError::Settings {
                setting: "xi_hold_min",
                value: self.xi_hold_min.to_string(),
                rule: "a whole number of minutes in 1..=1440",
            });
        }
        Ok(())
    }
}

// ------------------------------------------------------------------------------------------
// The file format.

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileScenario {
    scenario: FileHeader,
    day_ahead: FileDayAhead,
    prices: FilePrices,
    comfort: FileComfort,
    storage: FileStorage,
    generator: FileGenerator,
    contract: FileContract,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileHeader {
    name: String,
    #[serde(default)]
    description: String,
    design_hour: usize,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileDayAhead {
    t_a: Vec<f64>,
    s_ra: Vec<f64>,
    p_d: Vec<f64>,
    q_o: Vec<f64>,
    xi_shape: Vec<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FilePrices {
    p_se: Vec<f64>,
    p_mg: f64,
    p_f: f64,
    p_cm_factor: f64,
    p_pn_factor: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileComfort {
    occupied_hours: [usize; 2],
    occupied: [f64; 2],
    unoccupied: [f64; 2],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileStorage {
    rule: EndOfDay,
    c_soc_initial: f64,
    c_sot_initial: f64,
    tolerance: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileContract {
    min_baseline_kw: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileGenerator {
    seed: u64,
    relative_sigma: f64,
    relative_bound: f64,
    correlation_min: f64,
    xi_sigma: f64,
    xi_hold_min: usize,
}

impl Scenario {
    /// Reads and validates a scenario file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let mut s = Self::parse(&text, path)?;
        s.source = Some(path.to_path_buf());
        Ok(s)
    }

    /// Parses and validates scenario text; `path` is only used to name the origin in errors.
    pub fn parse(text: &str, path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let de = toml::Deserializer::parse(text).map_err(|e| ScenarioError::Syntax {
            path: path.to_path_buf(),
            message: e.to_string().trim_end().to_owned(),
        })?;
        let file: FileScenario = serde_path_to_error::deserialize(de).map_err(|e| {
            let field = e.path().to_string();
            let inner = e.into_inner();
            field_error_from_serde(path, &field, inner.message())
        })?;
        Checker { path }.build(file)
    }
}

/// Turns serde's message into the expected/found form of [`ScenarioError::Field`].
fn field_error_from_serde(path: &Path, field: &str, message: &str) -> ScenarioError {
    let message = message.trim();
    // serde's wording: "invalid type: string \"x\", expected f64", "missing field `t_a`",
    // "unknown field `x`, expected one of ...", "invalid length 2, expected an array of length 3".
    if let Some(rest) = message.strip_prefix("missing field `") {
        let name = rest.trim_end_matches('`');
        let full = if field == "." || field.is_empty() {
            name.to_owned()
        } else {
            format!("{field}.{name}")
        };
        return ScenarioError::Field {
            path: path.to_path_buf(),
            field: full,
            expected: "this field to be present".to_owned(),
            found: Some("nothing".to_owned()),
        };
    }
    if let Some((found, expected)) = message.split_once(", expected ") {
        return ScenarioError::Field {
            path: path.to_path_buf(),
            field: field.to_owned(),
            expected: expected.to_owned(),
            found: Some(found.to_owned()),
        };
    }
    ScenarioError::Field {
        path: path.to_path_buf(),
        field: field.to_owned(),
        expected: "a valid value".to_owned(),
        found: Some(message.to_owned()),
    }
}

struct Checker<'a> {
    path: &'a Path,
}

impl Checker<'_> {
    fn err(
        &self,
        field: &str,
        expected: impl Into<String>,
        found: impl Into<String>,
    ) -> ScenarioError {
        ScenarioError::Field {
            path: self.path.to_path_buf(),
            field: field.to_owned(),
            expected: expected.into(),
            found: Some(found.into()),
        }
    }

    /// 24 finite values, each in `[lo, hi]`.
    fn hourly(&self, field: &str, v: &[f64], lo: f64, hi: f64, unit: &str) -> Result<Curve> {
        if v.len() != HOURS {
            return Err(self.err(
                field,
                format!("an array of {HOURS} hourly values"),
                format!("{} values", v.len()),
            ));
        }
        for (i, &x) in v.iter().enumerate() {
            self.number(&format!("{field}[{i}]"), x, lo, hi, unit)?;
        }
        let mut a = [0.0; HOURS];
        a.copy_from_slice(v);
        Ok(Curve::hourly(a))
    }

    fn number(&self, field: &str, x: f64, lo: f64, hi: f64, unit: &str) -> Result<f64> {
        if !x.is_finite() || x < lo || x > hi {
            return Err(self.err(
                field,
                format!("a number in [{lo}, {hi}] {unit}")
                    .trim_end()
                    .to_owned(),
                format!("{x}"),
            ));
        }
        Ok(x)
    }

    fn band(&self, field: &str, b: [f64; 2]) -> Result<[f64; 2]> {
        self.number(&format!("{field}[0]"), b[0], 0.0, 50.0, "degC")?;
        self.number(&format!("{field}[1]"), b[1], 0.0, 50.0, "degC")?;
        if b[0] >= b[1] {
            return Err(self.err(field, "[min, max] with min < max", format!("{b:?}")));
        }
        Ok(b)
    }

    fn build(&self, f: FileScenario) -> Result<Scenario> {
        if f.scenario.name.trim().is_empty() {
            return Err(self.err("scenario.name", "a non-empty name", "an empty string"));
        }
        if f.scenario.design_hour >= HOURS {
            return Err(self.err(
                "scenario.design_hour",
                "an hour in 0..=23",
                f.scenario.design_hour.to_string(),
            ));
        }
        let d = &f.day_ahead;
        let g = &f.generator;
        let generator = GeneratorSettings {
            seed: g.seed,
            relative_sigma: g.relative_sigma,
            relative_bound: g.relative_bound,
            correlation_min: g.correlation_min,
            xi_sigma: g.xi_sigma,
            xi_hold_min: g.xi_hold_min,
        };
        generator.validate().map_err(|e| match e {
            ScenarioError::Settings {
                setting,
                value,
                rule,
            } => self.err(&format!("generator.{setting}"), rule, value),
            other => other,
        })?;
        let relative_bound = generator.relative_bound;
        let disturbance = |j: usize, field: &str, v: &[f64]| {
            let spec = &DISTURBANCES[j];
            let (lo, hi) = day_ahead_range(j, relative_bound);
            let why = format!(
                "{} (the FMU's physical range [{}, {}] {} over 1 + generator.relative_bound)",
                spec.unit, spec.physical_min, spec.physical_max, spec.unit
            );
            self.hourly(field, v, lo, hi, &why)
        };
        let day_ahead = DayAhead {
            t_a: disturbance(0, "day_ahead.t_a", &d.t_a)?,
            s_ra: disturbance(1, "day_ahead.s_ra", &d.s_ra)?,
            p_d: disturbance(2, "day_ahead.p_d", &d.p_d)?,
            q_o: disturbance(3, "day_ahead.q_o", &d.q_o)?,
            xi_shape: self.hourly("day_ahead.xi_shape", &d.xi_shape, -1.0, 1.0, "")?,
        };
        let p = &f.prices;
        let prices = Prices {
            // Ontario's wholesale price can be negative; bound it only loosely.
            p_se: self.hourly("prices.p_se", &p.p_se, -1000.0, 10_000.0, "CAD/MWh")?,
            p_mg: self.number("prices.p_mg", p.p_mg, 0.0, 10_000.0, "CAD/MWh")?,
            p_f: self.number("prices.p_f", p.p_f, 0.0, 100.0, "CAD/kg")?,
            p_cm_factor: self.number("prices.p_cm_factor", p.p_cm_factor, 0.0, 100.0, "")?,
            p_pn_factor: self.number("prices.p_pn_factor", p.p_pn_factor, 0.0, 100.0, "")?,
        };
        let c = &f.comfort;
        let [from, to] = c.occupied_hours;
        if from > to || to > HOURS {
            return Err(self.err(
                "comfort.occupied_hours",
                "[from, to] with 0 <= from <= to <= 24",
                format!("[{from}, {to}]"),
            ));
        }
        let comfort = ComfortBand {
            occupied_from_h: from,
            occupied_to_h: to,
            occupied: self.band("comfort.occupied", c.occupied)?,
            unoccupied: self.band("comfort.unoccupied", c.unoccupied)?,
        };
        let s = &f.storage;
        let storage = StorageRule {
            rule: s.rule,
            c_soc_initial: self.number("storage.c_soc_initial", s.c_soc_initial, 0.0, 1.0, "")?,
            c_sot_initial: self.number("storage.c_sot_initial", s.c_sot_initial, 0.0, 1.0, "")?,
            tolerance: self.number("storage.tolerance", s.tolerance, 0.0, 0.5, "")?,
        };
        let contract = Contract {
            min_baseline_kw: self.number(
                "contract.min_baseline_kw",
                f.contract.min_baseline_kw,
                0.0,
                1000.0,
                "kW",
            )?,
        };
        Ok(Scenario {
            name: f.scenario.name,
            description: f.scenario.description,
            source: None,
            design_hour: f.scenario.design_hour,
            day_ahead,
            prices,
            comfort,
            storage,
            generator,
            contract,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_generator_is_valid_and_each_bad_setting_is_named_and_refused_by_realize() {
        let day = Scenario::default_day().unwrap();
        assert!(day.generator.validate().is_ok());
        let refused = |change: fn(&mut GeneratorSettings)| {
            let mut s = day.clone();
            change(&mut s.generator);
            let Err(ScenarioError::Settings { setting, .. }) = s.generator.validate() else {
                panic!("{:?} accepted", s.generator);
            };
            // A realization draws only with settings that pass.
            assert!(crate::realize(&s, 0.25, 1).is_err());
            setting
        };
        assert_eq!(refused(|g| g.relative_sigma = -0.1), "relative_sigma");
        assert_eq!(refused(|g| g.relative_sigma = f64::NAN), "relative_sigma");
        assert_eq!(refused(|g| g.relative_bound = 0.6), "relative_bound");
        assert_eq!(refused(|g| g.correlation_min = 2000.0), "correlation_min");
        assert_eq!(refused(|g| g.xi_sigma = f64::INFINITY), "xi_sigma");
        assert_eq!(refused(|g| g.xi_hold_min = 0), "xi_hold_min");
        assert_eq!(refused(|g| g.xi_hold_min = 1441), "xi_hold_min");
        let mut g = day.generator.clone();
        g.xi_sigma = 11.0;
        assert_eq!(
            g.validate().unwrap_err().to_string(),
            "setting xi_sigma = 11 must be a number in [0, 10]"
        );
    }
}
