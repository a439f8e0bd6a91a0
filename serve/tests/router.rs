//! The server's paths, replies and sessions over its router (no socket), with a small test
//! case of its own: a tank whose level follows its inflow input (`dx/dt = q`), exact on any
//! step, and which counts its live instances so that stopped and expired sessions can be seen
//! to be freed.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Duration;

use axum::body::Body;
use axum::http::{Request, StatusCode};
use http_body_util::BodyExt;
use serde_json::{json, Map, Value};
use serve::api::{router, App};
use serve::sessions::Sessions;
use serve::testcase::{
    Advanced, CaseError, Factory, Overwrites, SignalMeta, Signals, StepTimes, TestCase, TimeSeries,
    Values,
};
use serve::{Limits, Stats};
use tower::ServiceExt;

static LIVE: AtomicUsize = AtomicUsize::new(0);

struct Tank {
    inputs: Signals,
    measurements: Signals,
    step: f64,
    t: Option<f64>,
    level: f64,
    history: Vec<(f64, f64)>,
}

impl Drop for Tank {
    fn drop(&mut self) {
        LIVE.fetch_sub(1, Ordering::SeqCst);
    }
}

fn meta(min: f64, max: f64) -> SignalMeta {
    SignalMeta {
        description: "d".into(),
        unit: Some("1".into()),
        minimum: Some(min),
        maximum: Some(max),
    }
}

impl TestCase for Tank {
    fn name(&self) -> &str {
        "tank"
    }
    fn inputs(&self) -> &Signals {
        &self.inputs
    }
    fn measurements(&self) -> &Signals {
        &self.measurements
    }
    fn forecast_points(&self) -> &Signals {
        &self.measurements
    }
    fn step(&self) -> f64 {
        self.step
    }
    fn set_step(&mut self, step: f64) -> Result<(), CaseError> {
        if step <= 0.0 {
            return Err(CaseError::BadRequest(format!(
                "step {step} must be positive"
            )));
        }
        self.step = step;
        Ok(())
    }
    fn initialize(&mut self, start: f64, _warmup: f64) -> Result<Values, CaseError> {
        self.t = Some(start);
        self.level = 0.0;
        self.history = vec![(start, 0.0)];
        Ok(BTreeMap::from([
            ("time".into(), start),
            ("level".into(), 0.0),
        ]))
    }
    fn advance(&mut self, o: &Overwrites) -> Result<(Advanced, StepTimes), CaseError> {
        let t = self
            .t
            .ok_or_else(|| CaseError::Conflict("not initialized".into()))?;
        if t >= 100.0 {
            return Ok((Advanced::End, StepTimes::default()));
        }
        // The baseline inflow is 1.
        let q = o.get("q").copied().unwrap_or(1.0);
        self.level += q * self.step;
        let t = t + self.step;
        self.t = Some(t);
        self.history.push((t, self.level));
        Ok((
            Advanced::Step(BTreeMap::from([
                ("time".into(), t),
                ("level".into(), self.level),
                ("q_u".into(), q),
            ])),
            StepTimes::default(),
        ))
    }
    fn forecast(&self, _: &[String], _: f64, _: f64) -> Result<TimeSeries, CaseError> {
        Ok(TimeSeries::new())
    }
    fn scenario(&self) -> Map<String, Value> {
        Map::new()
    }
    fn set_scenario(&mut self, _: &Map<String, Value>) -> Result<Value, CaseError> {
        Ok(Value::Null)
    }
    fn results(&self, _: &[String], start: f64, end: f64) -> Result<TimeSeries, CaseError> {
        let rows: Vec<_> = self
            .history
            .iter()
            .filter(|(t, _)| (start..=end).contains(t))
            .collect();
        Ok(BTreeMap::from([
            ("time".into(), rows.iter().map(|r| r.0).collect()),
            ("level".into(), rows.iter().map(|r| r.1).collect()),
        ]))
    }
    fn kpis(&self) -> Result<Map<String, Value>, CaseError> {
        Ok(json!({"level": self.level})
            .as_object()
            .cloned()
            .unwrap_or_default())
    }
    fn results_page(&self) -> Result<String, CaseError> {
        Ok(format!("<p>{}</p>", self.level))
    }
}

struct Tanks;

impl Factory for Tanks {
    fn name(&self) -> &str {
        "tank"
    }
    fn create(&self) -> Result<Box<dyn TestCase>, CaseError> {
        LIVE.fetch_add(1, Ordering::SeqCst);
        let mut inputs = Signals::new();
        inputs.insert("q_u".into(), meta(0.0, 2.0));
        inputs.insert("q_activate".into(), meta(0.0, 1.0));
        let mut measurements = Signals::new();
        measurements.insert("level".into(), meta(0.0, 1e3));
        Ok(Box::new(Tank {
            inputs,
            measurements,
            step: 10.0,
            t: None,
            level: 0.0,
            history: Vec::new(),
        }))
    }
}

struct Client {
    app: App,
}

impl Client {
    fn new(limits: Limits) -> Self {
        Self {
            app: App {
                sessions: Arc::new(Sessions::new(Arc::new(Tanks), limits)),
                stats: Arc::new(Stats::default()),
            },
        }
    }

    async fn call(&self, method: &str, path: &str, body: Option<&str>) -> (StatusCode, Value) {
        let req = Request::builder()
            .method(method)
            .uri(path)
            .header("content-type", "application/json")
            .body(Body::from(body.unwrap_or("").to_string()))
            .unwrap();
        let res = router(self.app.clone()).oneshot(req).await.unwrap();
        let status = res.status();
        let bytes = res.into_body().collect().await.unwrap().to_bytes();
        let v = serde_json::from_slice(&bytes)
            .unwrap_or(Value::String(String::from_utf8_lossy(&bytes).into_owned()));
        (status, v)
    }
}

// One test: the instance counter is shared by everything in this binary.
#[tokio::test(flavor = "multi_thread")]
async fn paths_errors_and_sessions() {
    let c = Client::new(Limits {
        idle: Duration::from_millis(300),
        max_sessions: 3,
    });
    let (s, v) = c.call("POST", "/testcases/tank/select", None).await;
    assert_eq!(s, StatusCode::OK);
    let id = v["testid"].as_str().unwrap().to_string();
    let p = |path: &str| format!("/{path}/{id}");

    let (s, v) = c.call("GET", &p("name"), None).await;
    assert_eq!(
        (s, v["payload"]["name"].clone()),
        (StatusCode::OK, json!("tank"))
    );
    assert_eq!(v["status"], json!(200));
    let (s, v) = c.call("POST", &p("advance"), Some("{}")).await;
    assert_eq!(s, StatusCode::CONFLICT, "{v}");
    c.call("PUT", &p("initialize"), Some(r#"{"start_time": 0}"#))
        .await;
    let (s, v) = c
        .call(
            "POST",
            &p("advance"),
            Some(r#"{"q_u": 2, "q_activate": 1}"#),
        )
        .await;
    assert_eq!(s, StatusCode::OK);
    assert_eq!(v["payload"]["level"], json!(20.0));
    for (body, status, words) in [
        (r#"{"q_u": 2,"#, StatusCode::BAD_REQUEST, "malformed JSON"),
        (r#"{"r_u": 1}"#, StatusCode::BAD_REQUEST, "unknown input"),
        (
            r#"{"q_u": 3, "q_activate": 1}"#,
            StatusCode::BAD_REQUEST,
            "outside",
        ),
    ] {
        let (s, v) = c.call("POST", &p("advance"), Some(body)).await;
        assert_eq!(s, status, "{body}");
        assert!(v["message"].as_str().unwrap().contains(words), "{v}");
        assert!(v["payload"].is_null());
    }
    // Unharmed: the baseline inflow 1 adds 10.
    let (_, v) = c.call("POST", &p("advance"), Some("{}")).await;
    assert_eq!(v["payload"]["level"], json!(30.0));
    let (s, v) = c
        .call("PUT", &p("results"), Some(r#"{"point_names": ["level"]}"#))
        .await;
    assert_eq!(s, StatusCode::OK);
    assert_eq!(v["payload"]["level"], json!([0.0, 20.0, 30.0]));

    // The single-test-case paths use their own default session.
    let (_, v) = c.call("GET", "/step", None).await;
    assert_eq!(v["payload"], json!(10.0));
    assert_eq!(c.app.sessions.len(), 2);

    // The session limit, then stop and expiry free the instances.
    c.call("POST", "/testcases/tank/select", None).await;
    let (s, v) = c.call("POST", "/testcases/tank/select", None).await;
    assert_eq!(s, StatusCode::SERVICE_UNAVAILABLE, "{v}");
    assert_eq!(LIVE.load(Ordering::SeqCst), 3);
    let (s, _) = c.call("PUT", &format!("/stop/{id}"), None).await;
    assert_eq!(s, StatusCode::OK);
    assert_eq!(LIVE.load(Ordering::SeqCst), 2);
    let (s, v) = c.call("GET", &p("name"), None).await;
    assert_eq!(s, StatusCode::NOT_FOUND);
    assert!(v["message"].as_str().unwrap().contains(&id));
    tokio::time::sleep(Duration::from_millis(400)).await;
    assert_eq!(c.app.sessions.expire(), 2);
    assert_eq!(LIVE.load(Ordering::SeqCst), 0);
    assert!(c.app.sessions.is_empty());

    // Many sessions started and stopped leave nothing behind.
    for _ in 0..50 {
        let (_, v) = c.call("POST", "/testcases/tank/select", None).await;
        let id = v["testid"].as_str().unwrap().to_string();
        c.call(
            "PUT",
            &format!("/initialize/{id}"),
            Some(r#"{"start_time": 0}"#),
        )
        .await;
        c.call("POST", &format!("/advance/{id}"), Some("{}")).await;
        c.call("PUT", &format!("/stop/{id}"), None).await;
    }
    assert_eq!(LIVE.load(Ordering::SeqCst), 0);
    assert!(c.app.sessions.is_empty());

    let (s, v) = c.call("GET", "/nowhere", None).await;
    assert_eq!(s, StatusCode::NOT_FOUND);
    assert!(v["message"].as_str().unwrap().contains("openapi"));
    let (s, v) = c.call("GET", "/openapi.json", None).await;
    assert_eq!(s, StatusCode::OK);
    assert_eq!(v["openapi"], json!("3.0.3"));
}
