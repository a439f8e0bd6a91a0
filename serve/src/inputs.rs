//! The body of `/advance` checked against the test case's inputs: BOPTEST's `<name>_u` value
//! and `<name>_activate` flag pairs, every name known, every value finite, each flag 0 or 1,
//! each activated value within its `Minimum` and `Maximum`.

use serde_json::{Map, Value};

use crate::body::number;
use crate::reply::ApiError;
use crate::testcase::{Overwrites, Signals};

/// Suffix of an input's value.
pub const VALUE_SUFFIX: &str = "_u";
/// Suffix of an input's activation flag.
pub const ACTIVATE_SUFFIX: &str = "_activate";

/// The overwrites `body` asks for; inputs whose `_activate` is 0 or absent are left to the
/// baseline controller (their `_u`, if given, is checked for being a number and ignored).
pub fn overwrites(inputs: &Signals, body: &Map<String, Value>) -> Result<Overwrites, ApiError> {
    let mut values = Overwrites::new();
    let mut active = Vec::new();
    for (key, v) in body {
        if !inputs.contains_key(key) {
            return Err(ApiError::bad_request(format!(
                "unknown input {key:?} (GET /inputs lists the {} inputs: <name>_u with \
                 <name>_activate)",
                inputs.len()
            )));
        }
        let x = number(key, v, true)?;
        if let Some(name) = key.strip_suffix(ACTIVATE_SUFFIX) {
            if x != 0.0 && x != 1.0 {
                return Err(ApiError::bad_request(format!(
                    "{key}: {x} is not an activation flag (0 or 1)"
                )));
            }
            if x == 1.0 {
                active.push(name.to_string());
            }
        } else if let Some(name) = key.strip_suffix(VALUE_SUFFIX) {
            values.insert(name.to_string(), x);
        }
    }
    let mut out = Overwrites::new();
    for name in active {
        let key = format!("{name}{VALUE_SUFFIX}");
        let x = *values.get(&name).ok_or_else(|| {
            ApiError::bad_request(format!(
                "{name}{ACTIVATE_SUFFIX} is 1 but {key} is missing: an activated input needs \
                 its value"
            ))
        })?;
        if let Some(meta) = inputs.get(&key) {
            let (lo, hi) = (
                meta.minimum.unwrap_or(f64::NEG_INFINITY),
                meta.maximum.unwrap_or(f64::INFINITY),
            );
            if !(lo..=hi).contains(&x) {
                return Err(ApiError::bad_request(format!(
                    "{key}: {x} is outside its range [{lo}, {hi}]{}",
                    meta.unit
                        .as_deref()
                        .map(|u| format!(" {u}"))
                        .unwrap_or_default()
                )));
            }
        }
        out.insert(name, x);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testcase::SignalMeta;
    use serde_json::json;

    fn inputs() -> Signals {
        let meta = |min, max| SignalMeta {
            description: "d".into(),
            unit: Some("kW".into()),
            minimum: min,
            maximum: max,
        };
        let mut s = Signals::new();
        s.insert("P_bar_u".into(), meta(Some(-40.0), Some(40.0)));
        s.insert("P_bar_activate".into(), meta(Some(0.0), Some(1.0)));
        s.insert("G_ff_u".into(), meta(Some(0.0), Some(2e-3)));
        s.insert("G_ff_activate".into(), meta(Some(0.0), Some(1.0)));
        s
    }

    fn body(v: serde_json::Value) -> Map<String, Value> {
        v.as_object().unwrap().clone()
    }

    #[test]
    fn activated_values_are_taken_and_others_left_to_the_baseline() {
        let o = overwrites(
            &inputs(),
            &body(json!({"P_bar_u": 10, "P_bar_activate": 1, "G_ff_u": 1e-3, "G_ff_activate": 0})),
        )
        .unwrap();
        assert_eq!(o.len(), 1);
        assert_eq!(o["P_bar"], 10.0);
        // Form bodies carry strings.
        let o = overwrites(
            &inputs(),
            &body(json!({"P_bar_u": "-5.5", "P_bar_activate": "1"})),
        )
        .unwrap();
        assert_eq!(o["P_bar"], -5.5);
        assert!(overwrites(&inputs(), &Map::new()).unwrap().is_empty());
    }

    #[test]
    fn each_bad_input_is_named() {
        let cases = [
            (json!({"P_bat_u": 1}), "unknown input \"P_bat_u\""),
            (
                json!({"P_bar_u": 50, "P_bar_activate": 1}),
                "outside its range",
            ),
            (
                json!({"P_bar_u": "nan", "P_bar_activate": 1}),
                "not a finite",
            ),
            (
                json!({"P_bar_u": 1, "P_bar_activate": 2}),
                "not an activation flag",
            ),
            (json!({"P_bar_activate": 1}), "P_bar_u is missing"),
            (
                json!({"P_bar_u": [1], "P_bar_activate": 1}),
                "expected a number",
            ),
        ];
        for (b, expected) in cases {
            let e = overwrites(&inputs(), &body(b.clone())).unwrap_err();
            assert_eq!(e.status, axum::http::StatusCode::BAD_REQUEST);
            assert!(e.message.contains(expected), "{b}: {}", e.message);
        }
    }
}
