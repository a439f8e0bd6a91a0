//! Request bodies as BOPTEST's clients send them: JSON (`requests.put(url, json=...)`) or an
//! HTML form (`requests.put(url, data=...)`, the older clients' way, with repeated keys for
//! lists), turned into one JSON object, and the typed fields read from it with messages that
//! name the field and the problem.

use axum::http::{header, HeaderMap};
use serde_json::{Map, Value};

use crate::reply::ApiError;

/// Parses `bytes` by the request's content type; an empty body is an empty object.
pub fn object(headers: &HeaderMap, bytes: &[u8]) -> Result<Map<String, Value>, ApiError> {
    if bytes.iter().all(u8::is_ascii_whitespace) {
        return Ok(Map::new());
    }
    let content_type = headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .unwrap_or("");
    if content_type.starts_with("application/x-www-form-urlencoded") {
        return form(bytes);
    }
    match serde_json::from_slice::<Value>(bytes) {
        Ok(Value::Object(map)) => Ok(map),
        Ok(other) => Err(ApiError::bad_request(format!(
            "the body must be a JSON object, not {}",
            kind(&other)
        ))),
        Err(e) => Err(ApiError::bad_request(format!(
            "malformed JSON body: {e} (NaN and Infinity are not JSON numbers)"
        ))),
    }
}

fn form(bytes: &[u8]) -> Result<Map<String, Value>, ApiError> {
    let pairs: Vec<(String, String)> = serde_urlencoded::from_bytes(bytes)
        .map_err(|e| ApiError::bad_request(format!("malformed form body: {e}")))?;
    let mut map = Map::new();
    for (key, value) in pairs {
        match map.get_mut(&key) {
            None => {
                map.insert(key, Value::String(value));
            }
            Some(Value::Array(list)) => list.push(Value::String(value)),
            Some(first) => {
                let first = first.take();
                map.insert(key, Value::Array(vec![first, Value::String(value)]));
            }
        }
    }
    Ok(map)
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

/// A number: a JSON number, a boolean (1 or 0) or a string holding a number (a form's value;
/// `inf` and `-inf` are read, `nan` is refused). `finite` refuses infinities too.
pub fn number(field: &str, v: &Value, finite: bool) -> Result<f64, ApiError> {
    let x = match v {
        Value::Number(n) => n.as_f64(),
        Value::Bool(b) => Some(f64::from(u8::from(*b))),
        Value::String(s) => s.trim().parse::<f64>().ok(),
        _ => None,
    }
    .ok_or_else(|| ApiError::bad_request(format!("{field}: expected a number, got {}", show(v))))?;
    if x.is_nan() || (finite && x.is_infinite()) {
        return Err(ApiError::bad_request(format!(
            "{field}: {x} is not a finite number"
        )));
    }
    Ok(x)
}

/// A required number field of `body`.
pub fn required(body: &Map<String, Value>, field: &str, finite: bool) -> Result<f64, ApiError> {
    let v = body
        .get(field)
        .ok_or_else(|| ApiError::bad_request(format!("missing field {field:?}")))?;
    number(field, v, finite)
}

/// An optional number field of `body` (absent or `null`: `None`).
pub fn optional(
    body: &Map<String, Value>,
    field: &str,
    finite: bool,
) -> Result<Option<f64>, ApiError> {
    match body.get(field) {
        None | Some(Value::Null) => Ok(None),
        Some(v) => number(field, v, finite).map(Some),
    }
}

/// A list of names: a JSON array of strings, or a single string (a form with one value).
pub fn names(body: &Map<String, Value>, field: &str) -> Result<Vec<String>, ApiError> {
    let bad = |v: &Value| {
        ApiError::bad_request(format!(
            "{field}: expected a list of point names, got {}",
            show(v)
        ))
    };
    match body.get(field) {
        None => Err(ApiError::bad_request(format!("missing field {field:?}"))),
        Some(Value::String(s)) => Ok(vec![s.clone()]),
        Some(Value::Array(list)) => list
            .iter()
            .map(|v| v.as_str().map(str::to_string).ok_or_else(|| bad(v)))
            .collect(),
        Some(v) => Err(bad(v)),
    }
}

/// Refuses fields of `body` outside `allowed`.
pub fn only(body: &Map<String, Value>, allowed: &[&str]) -> Result<(), ApiError> {
    match body.keys().find(|k| !allowed.contains(&k.as_str())) {
        Some(k) => Err(ApiError::bad_request(format!(
            "unknown field {k:?} (expected {})",
            allowed.join(", ")
        ))),
        None => Ok(()),
    }
}

fn show(v: &Value) -> String {
    let text = v.to_string();
    if text.chars().count() > 60 {
        format!("{}...", text.chars().take(60).collect::<String>())
    } else {
        text
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use axum::http::HeaderValue;

    fn headers(ct: &str) -> HeaderMap {
        let mut h = HeaderMap::new();
        h.insert(header::CONTENT_TYPE, HeaderValue::from_str(ct).unwrap());
        h
    }

    #[test]
    fn json_and_form_bodies_give_the_same_object() {
        let j = object(
            &headers("application/json"),
            br#"{"point_names": ["a", "b"], "horizon": 60}"#,
        )
        .unwrap();
        let f = object(
            &headers("application/x-www-form-urlencoded"),
            b"point_names=a&point_names=b&horizon=60",
        )
        .unwrap();
        assert_eq!(names(&j, "point_names").unwrap(), ["a", "b"]);
        assert_eq!(names(&f, "point_names").unwrap(), ["a", "b"]);
        assert_eq!(required(&j, "horizon", true).unwrap(), 60.0);
        assert_eq!(required(&f, "horizon", true).unwrap(), 60.0);
        assert!(object(&headers("application/json"), b"  ")
            .unwrap()
            .is_empty());
    }

    #[test]
    fn bad_bodies_name_the_problem() {
        let e = object(&headers("application/json"), b"{\"step\": NaN}").unwrap_err();
        assert!(e.message.contains("malformed JSON"), "{}", e.message);
        let e = object(&headers("application/json"), b"[1, 2]").unwrap_err();
        assert!(e.message.contains("an array"), "{}", e.message);
        let m = object(&headers("application/x-www-form-urlencoded"), b"step=nan").unwrap();
        let e = required(&m, "step", true).unwrap_err();
        assert!(e.message.contains("step") && e.message.contains("finite"));
        let m = object(&headers("application/x-www-form-urlencoded"), b"t=-inf").unwrap();
        assert_eq!(required(&m, "t", false).unwrap(), f64::NEG_INFINITY);
        assert!(required(&m, "t", true).is_err());
        let e = required(&m, "missing", true).unwrap_err();
        assert!(e.message.contains("missing"));
        let e = only(&m, &["x"]).unwrap_err();
        assert!(e.message.contains("\"t\""));
    }
}
