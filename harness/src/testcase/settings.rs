//! A session's scenario (`GET`/`PUT /scenario`): the paper's case, the available regulation
//! capacity, the seed of the real-time curves, the baseline controller of the inputs a client
//! does not overwrite, and BOPTEST's `time_period` (here the one day of the scenario).

use serde::Serialize;
use serde_json::{Map, Value};
use serve::testcase::CaseError;

use crate::run::Kind;

/// Largest available regulation capacity the scenarios are made for (the paper's Case 3
/// sweeps 0 to 0.30).
pub const MAX_CAPACITY: f64 = 0.30;

/// The one `time_period` of the scenario: the whole day from 00:00.
pub const DAY: &str = "day";

/// A session's scenario.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaseSettings {
    /// The paper's case the capacity comes from, when it was chosen by case.
    pub case: Option<u32>,
    /// Available regulation capacity c.
    pub capacity: f64,
    /// Seed of the real-time curves.
    pub seed: u64,
    /// Controller of the inputs not overwritten: `schedule` (the day-ahead plan) or P1..P4.
    pub baseline: Kind,
}

impl CaseSettings {
    /// Case 1 (capacity 0.25), the scenario's seed, the day-ahead plan as baseline.
    pub fn new(seed: u64) -> Self {
        Self {
            case: Some(1),
            capacity: scenario::Case::One.capacities()[0],
            seed,
            baseline: Kind::Schedule,
        }
    }

    /// As `GET /scenario` shows it.
    pub fn to_map(&self) -> Map<String, Value> {
        let mut m = Map::new();
        m.insert("case".into(), self.case.map_or(Value::Null, Value::from));
        m.insert("capacity".into(), Value::from(self.capacity));
        m.insert("seed".into(), Value::from(self.seed));
        m.insert("baseline".into(), Value::from(self.baseline.name()));
        m.insert("time_period".into(), Value::from(DAY));
        m
    }

    /// These settings changed by `body`; also whether `body` asks for `time_period` (which
    /// initializes the test at 00:00).
    pub fn with(&self, body: &Map<String, Value>) -> Result<(Self, bool), CaseError> {
        let bad = |m: String| CaseError::BadRequest(m);
        let mut s = self.clone();
        let mut time_period = false;
        if let Some(v) = body.get("case").filter(|v| !v.is_null()) {
            let n = integer("case", v)?;
            let case = scenario::Case::from_number(n as u32)
                .ok()
                .filter(|_| n <= 2)
                .ok_or_else(|| {
                    bad(format!(
                        "case: {n} is not a case a session runs (1: capacity 0.25, 2: no grid \
                         response; the paper's Case 3 sweep is one session per capacity)"
                    ))
                })?;
            s.case = Some(case.number());
            s.capacity = case.capacities()[0];
        }
        if let Some(v) = body.get("capacity").filter(|v| !v.is_null()) {
            let c = number("capacity", v)?;
            if !(0.0..=MAX_CAPACITY).contains(&c) {
                return Err(bad(format!("capacity: {c} is outside [0, {MAX_CAPACITY}]")));
            }
            if s.case.is_some_and(|n| {
                scenario::Case::from_number(n).map_or(true, |k| k.capacities()[0] != c)
            }) {
                s.case = None;
            }
            s.capacity = c;
        }
        if let Some(v) = body.get("seed").filter(|v| !v.is_null()) {
            s.seed = integer("seed", v)?;
        }
        if let Some(v) = body.get("baseline").filter(|v| !v.is_null()) {
            let name = v
                .as_str()
                .ok_or_else(|| bad(format!("baseline: expected a name, got {v}")))?;
            s.baseline = name
                .parse()
                .map_err(|e: crate::results::UnknownController| bad(format!("baseline: {e}")))?;
        }
        if let Some(v) = body.get("time_period").filter(|v| !v.is_null()) {
            if v.as_str() != Some(DAY) {
                return Err(bad(format!(
                    "time_period: {v} is not a time period of this test case (only {DAY:?}: \
                     the scenario's one day from 00:00)"
                )));
            }
            time_period = true;
        }
        const KEYS: [&str; 5] = ["case", "capacity", "seed", "baseline", "time_period"];
        if let Some(k) = body.keys().find(|k| !KEYS.contains(&k.as_str())) {
            return Err(bad(format!(
                "unknown scenario key {k:?} (expected {})",
                KEYS.join(", ")
            )));
        }
        Ok((s, time_period))
    }
}

fn number(field: &str, v: &Value) -> Result<f64, CaseError> {
    serve::body::number(field, v, true).map_err(|e| CaseError::BadRequest(e.message))
}

fn integer(field: &str, v: &Value) -> Result<u64, CaseError> {
    let x = number(field, v)?;
    if x < 0.0 || x.fract() != 0.0 || x > u64::MAX as f64 {
        return Err(CaseError::BadRequest(format!(
            "{field}: {x} is not a non-negative integer"
        )));
    }
    Ok(x as u64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn body(v: Value) -> Map<String, Value> {
        v.as_object().unwrap().clone()
    }

    #[test]
    fn scenario_keys_change_the_settings() {
        let s = CaseSettings::new(7);
        assert_eq!(s.capacity, 0.25);
        let (t, period) = s
            .with(&body(json!({"case": 2, "seed": "11", "baseline": "p1"})))
            .unwrap();
        assert_eq!((t.case, t.capacity, t.seed), (Some(2), 0.0, 11));
        assert_eq!(t.baseline.name(), "P1");
        assert!(!period);
        let (t, period) = s
            .with(&body(json!({"capacity": 0.1, "time_period": "day"})))
            .unwrap();
        assert_eq!((t.case, t.capacity), (None, 0.1));
        assert!(period);
    }

    #[test]
    fn bad_scenarios_are_named() {
        let s = CaseSettings::new(7);
        for (b, expected) in [
            (json!({"case": 3}), "one session per capacity"),
            (json!({"capacity": 0.5}), "outside"),
            (json!({"seed": -1}), "non-negative integer"),
            (json!({"baseline": "P9"}), "unknown controller"),
            (json!({"time_period": "peak_heat_day"}), "not a time period"),
            (
                json!({"electricity_price": "dynamic"}),
                "unknown scenario key",
            ),
        ] {
            let e = s.with(&body(b.clone())).unwrap_err().to_string();
            assert!(e.contains(expected), "{b}: {e}");
        }
    }
}
