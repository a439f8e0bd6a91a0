//! The IES test case's signals as BOPTEST names them.
//!
//! - Inputs: each controllable FMU input `<name>` (the plant's u and z) as `<name>_u` with its
//!   FMU range and `<name>_activate`.
//! - Measurements: every FMU output, the measured disturbances at the current time (the FMU's
//!   disturbance inputs as the emulator sets them) and the grid's real-time instruction.
//! - Forecast points: the scenario's day-ahead forecasts of the disturbances and of the
//!   regulation factor, the prices, the comfort band and the day-ahead plan's baseline; never
//!   the realized future.

use fmi_import::model_description::TypeAttributes;
use fmi_import::{ModelDescription, VarType};
use plant_model::variables::{DISTURBANCES, INPUTS, INTEGER_INPUTS};
use scenario::Scenario;
use schedule::Schedule;
use serve::testcase::{SignalMeta, Signals};

use serve::inputs::{ACTIVATE_SUFFIX, VALUE_SUFFIX};

/// The grid's real-time regulation factor, a measurement.
pub const XI: &str = "xi";
/// The grid's instruction (1 + xi) y_e^b, kW, a measurement.
pub const INSTRUCTION: &str = "instruction";

fn meta(description: &str, unit: &str, minimum: Option<f64>, maximum: Option<f64>) -> SignalMeta {
    SignalMeta {
        description: description.to_string(),
        unit: Some(unit.to_string()),
        minimum,
        maximum,
    }
}

/// The FMU's declared range of input `name` (`None` where it declares none).
fn fmu_range(md: &ModelDescription, name: &str) -> (Option<f64>, Option<f64>) {
    match md.variable(name).map(|v| &v.ty) {
        Ok(TypeAttributes::Real(a)) => (a.min, a.max),
        Ok(TypeAttributes::Integer(a)) => (a.min.map(f64::from), a.max.map(f64::from)),
        _ => (None, None),
    }
}

/// `/inputs`: u and z of the plant, by the FMU's names and ranges.
pub fn inputs(md: &ModelDescription) -> Signals {
    let mut s = Signals::new();
    for spec in INPUTS.iter().chain(INTEGER_INPUTS.iter()) {
        let (lo, hi) = fmu_range(md, spec.name);
        s.insert(
            format!("{}{VALUE_SUFFIX}", spec.name),
            meta(spec.description, spec.unit, lo, hi),
        );
        s.insert(
            format!("{}{ACTIVATE_SUFFIX}", spec.name),
            meta(
                &format!(
                    "Activation of {}{VALUE_SUFFIX} (1: applied, 0: the baseline controller keeps it)",
                    spec.name
                ),
                "1",
                Some(0.0),
                Some(1.0),
            ),
        );
    }
    s
}

/// `/measurements`: the FMU's outputs, the measured disturbances and the instruction.
pub fn measurements(md: &ModelDescription) -> Signals {
    let mut s = Signals::new();
    for v in md.outputs().filter(|v| v.var_type() == VarType::Real) {
        let (lo, hi) = match &v.ty {
            TypeAttributes::Real(a) => (a.min, a.max),
            _ => (None, None),
        };
        s.insert(
            v.name.clone(),
            SignalMeta {
                description: v.description.clone().unwrap_or_default(),
                unit: v.unit().map(str::to_string),
                minimum: lo,
                maximum: hi,
            },
        );
    }
    for d in &DISTURBANCES {
        s.insert(
            d.name.to_string(),
            meta(
                &format!("{} (measured now)", d.description),
                d.unit,
                None,
                None,
            ),
        );
    }
    s.insert(
        XI.into(),
        meta("Real-time regulation factor of the grid", "1", None, None),
    );
    s.insert(
        INSTRUCTION.into(),
        meta(
            "The grid's instruction (1 + xi) y_e^b for P_sl",
            "kW",
            None,
            None,
        ),
    );
    s
}

/// What the forecasts are read from: the scenario and the day-ahead plan of one capacity.
pub struct Forecasts<'a> {
    /// The scenario.
    pub scenario: &'a Scenario,
    /// The day-ahead plan.
    pub schedule: &'a Schedule,
    /// The available regulation capacity c.
    pub capacity: f64,
}

/// One forecast point: its metadata and how it is read at a time.
#[derive(Debug, Clone, Copy)]
pub enum ForecastPoint {
    /// The day-ahead forecast of disturbance `w[i]`, named, described and in the unit of the
    /// plant's variable table ([`DISTURBANCES`]).
    Disturbance(usize),
    /// Any other point.
    Other {
        /// Its name.
        name: &'static str,
        /// What it is.
        description: &'static str,
        /// Its unit.
        unit: &'static str,
        /// Its day-ahead value at `t` (s since 00:00).
        at: fn(&Forecasts<'_>, f64) -> f64,
    },
}

impl ForecastPoint {
    /// Its name.
    pub fn name(&self) -> &'static str {
        match *self {
            Self::Disturbance(i) => DISTURBANCES[i].name,
            Self::Other { name, .. } => name,
        }
    }

    /// What it is.
    pub fn description(&self) -> String {
        match *self {
            Self::Disturbance(i) => format!("{}, day-ahead forecast", DISTURBANCES[i].description),
            Self::Other { description, .. } => description.to_string(),
        }
    }

    /// Its unit.
    pub fn unit(&self) -> &'static str {
        match *self {
            Self::Disturbance(i) => DISTURBANCES[i].unit,
            Self::Other { unit, .. } => unit,
        }
    }

    /// Its day-ahead value at `t` (s since 00:00).
    pub fn at(&self, f: &Forecasts<'_>, t: f64) -> f64 {
        match *self {
            Self::Disturbance(i) => f.scenario.day_ahead.disturbance(t)[i],
            Self::Other { at, .. } => at(f, t),
        }
    }
}

/// Every forecast point: the disturbances in the plant's order, then the others.
pub fn forecast_point_table() -> impl Iterator<Item = ForecastPoint> {
    (0..DISTURBANCES.len())
        .map(ForecastPoint::Disturbance)
        .chain(OTHER_POINTS)
}

/// The forecast point named `name`.
pub fn forecast_point(name: &str) -> Option<ForecastPoint> {
    forecast_point_table().find(|p| p.name() == name)
}

/// The forecast points besides the disturbances'.
const OTHER_POINTS: [ForecastPoint; 8] = [
    ForecastPoint::Other {
        name: "xi",
        description: "Regulation factor, day-ahead forecast (held over the hour)",
        unit: "1",
        at: |f, t| f.scenario.day_ahead.xi(f.capacity, t),
    },
    ForecastPoint::Other {
        name: "baseline",
        description: "Baseline y_e^b of the day-ahead plan (held over the hour)",
        unit: "kW",
        at: |f, t| f.schedule.baseline_at(t),
    },
    ForecastPoint::Other {
        name: "p_se",
        description: "Wholesale electricity price",
        unit: "CAD/MWh",
        at: |f, t| f.scenario.prices.p_se(t),
    },
    ForecastPoint::Other {
        name: "p_cm",
        description: "Compensation for grid response",
        unit: "CAD/MWh",
        at: |f, t| f.scenario.prices.p_cm(t),
    },
    ForecastPoint::Other {
        name: "p_pn",
        description: "Fine for failing the instruction",
        unit: "CAD/MWh",
        at: |f, t| f.scenario.prices.p_pn(t),
    },
    ForecastPoint::Other {
        name: "p_mg",
        description: "Microgrid electricity price",
        unit: "CAD/MWh",
        at: |f, _| f.scenario.prices.p_mg,
    },
    ForecastPoint::Other {
        name: "LowerSetp",
        description: "Lower bound of the comfort band of t_br",
        unit: "degC",
        at: |f, t| f.scenario.comfort.band(t)[0],
    },
    ForecastPoint::Other {
        name: "UpperSetp",
        description: "Upper bound of the comfort band of t_br",
        unit: "degC",
        at: |f, t| f.scenario.comfort.band(t)[1],
    },
];

/// `/forecast_points`.
pub fn forecast_points() -> Signals {
    forecast_point_table()
        .map(|p| {
            let m = meta(&p.description(), p.unit(), None, None);
            (p.name().to_string(), m)
        })
        .collect()
}
