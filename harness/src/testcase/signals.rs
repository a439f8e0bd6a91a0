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

/// One forecast point: its metadata and how it is read at a time.
pub struct ForecastPoint {
    /// Its name.
    pub name: &'static str,
    /// What it is.
    pub description: &'static str,
    /// Its unit.
    pub unit: &'static str,
    /// Its day-ahead value at `t` (s since 00:00).
    pub at: fn(&Forecasts<'_>, f64) -> f64,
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

/// Every forecast point.
pub const FORECAST_POINTS: [ForecastPoint; 12] = [
    ForecastPoint {
        name: "t_a",
        description: "Ambient temperature, day-ahead forecast",
        unit: "degC",
        at: |f, t| f.scenario.day_ahead.disturbance(t)[0],
    },
    ForecastPoint {
        name: "S_ra",
        description: "Solar radiation, day-ahead forecast",
        unit: "W/m2",
        at: |f, t| f.scenario.day_ahead.disturbance(t)[1],
    },
    ForecastPoint {
        name: "P_d",
        description: "Electric loads in microgrid, day-ahead forecast",
        unit: "kW",
        at: |f, t| f.scenario.day_ahead.disturbance(t)[2],
    },
    ForecastPoint {
        name: "Q_o",
        description: "Other cooling loads, day-ahead forecast",
        unit: "kW",
        at: |f, t| f.scenario.day_ahead.disturbance(t)[3],
    },
    ForecastPoint {
        name: "xi",
        description: "Regulation factor, day-ahead forecast (held over the hour)",
        unit: "1",
        at: |f, t| f.scenario.day_ahead.xi(f.capacity, t),
    },
    ForecastPoint {
        name: "baseline",
        description: "Baseline y_e^b of the day-ahead plan (held over the hour)",
        unit: "kW",
        at: |f, t| f.schedule.baseline_at(t),
    },
    ForecastPoint {
        name: "p_se",
        description: "Wholesale electricity price",
        unit: "CAD/MWh",
        at: |f, t| f.scenario.prices.p_se(t),
    },
    ForecastPoint {
        name: "p_cm",
        description: "Compensation for grid response",
        unit: "CAD/MWh",
        at: |f, t| f.scenario.prices.p_cm(t),
    },
    ForecastPoint {
        name: "p_pn",
        description: "Fine for failing the instruction",
        unit: "CAD/MWh",
        at: |f, t| f.scenario.prices.p_pn(t),
    },
    ForecastPoint {
        name: "p_mg",
        description: "Microgrid electricity price",
        unit: "CAD/MWh",
        at: |f, _| f.scenario.prices.p_mg,
    },
    ForecastPoint {
        name: "LowerSetp",
        description: "Lower bound of the comfort band of t_br",
        unit: "degC",
        at: |f, t| f.scenario.comfort.band(t)[0],
    },
    ForecastPoint {
        name: "UpperSetp",
        description: "Upper bound of the comfort band of t_br",
        unit: "degC",
        at: |f, t| f.scenario.comfort.band(t)[1],
    },
];

/// `/forecast_points`.
pub fn forecast_points() -> Signals {
    FORECAST_POINTS
        .iter()
        .map(|p| (p.name.to_string(), meta(p.description, p.unit, None, None)))
        .collect()
}
