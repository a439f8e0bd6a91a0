//! What a test case gives the server: its signals, its clock, its scenario and its KPIs.
//!
//! The server knows HTTP, sessions and BOPTEST's conventions; a [`TestCase`] knows its plant.
//! One [`TestCase`] value is one session (one emulator instance); a [`Factory`] makes them.

use std::collections::BTreeMap;

use serde::Serialize;
use serde_json::{Map, Value};

/// Metadata of one signal, as BOPTEST's `/inputs`, `/measurements` and `/forecast_points`
/// publish it (`Minimum` and `Maximum` are `null` where unbounded or for forecast points).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SignalMeta {
    /// What the signal is.
    #[serde(rename = "Description")]
    pub description: String,
    /// Its unit.
    #[serde(rename = "Unit")]
    pub unit: Option<String>,
    /// Lowest accepted (inputs) or expected (measurements) value.
    #[serde(rename = "Minimum")]
    pub minimum: Option<f64>,
    /// Highest accepted or expected value.
    #[serde(rename = "Maximum")]
    pub maximum: Option<f64>,
}

/// Signals by name.
pub type Signals = BTreeMap<String, SignalMeta>;

/// Named time series, `time` among them (BOPTEST's `TimeSeries`).
pub type TimeSeries = BTreeMap<String, Vec<f64>>;

/// Point values by name (`/advance`'s and `/initialize`'s payload).
pub type Values = BTreeMap<String, f64>;

/// Validated overwrites of one `/advance`: for each overwritten input `<name>` (without the
/// `_u` suffix), its value; inputs left out keep the test case's baseline controller.
pub type Overwrites = BTreeMap<String, f64>;

/// What one `/advance` gave.
#[derive(Debug, Clone, PartialEq)]
pub enum Advanced {
    /// The step was simulated: the new values of every measurement and input, and `time`.
    Step(Values),
    /// The scenario's end was reached before this call: nothing was simulated.
    End,
}

/// Errors of a test case, each mapped to an HTTP status by the server.
#[derive(Debug, thiserror::Error)]
pub enum CaseError {
    /// The request cannot be carried out as asked (400): the message names the problem.
    #[error("{0}")]
    BadRequest(String),
    /// The session is not in a state for this request (409), e.g. not initialized yet.
    #[error("{0}")]
    Conflict(String),
    /// The emulator or its baseline controller failed (500); the session stays usable only
    /// after a new `/initialize`.
    #[error("{0}")]
    Failed(String),
}

/// Timings of one `/advance`, for the server's statistics.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepTimes {
    /// Time spent inside the emulator's step (the FMU's `doStep` and its reads and writes), s.
    pub simulation_s: f64,
    /// Time spent in the test case's baseline controller, s.
    pub baseline_s: f64,
}

/// One session of a test case.
pub trait TestCase: Send + 'static {
    /// The test case's name (`/name`).
    fn name(&self) -> &str;
    /// Controllable inputs, `<name>_u` and `<name>_activate` (`/inputs`).
    fn inputs(&self) -> &Signals;
    /// Measurements (`/measurements`).
    fn measurements(&self) -> &Signals;
    /// Forecast points (`/forecast_points`).
    fn forecast_points(&self) -> &Signals;
    /// The control step, s (`GET /step`).
    fn step(&self) -> f64;
    /// Sets the control step, s (`PUT /step`).
    fn set_step(&mut self, step: f64) -> Result<(), CaseError>;
    /// Starts the test at `start_time` after `warmup_period` s under the baseline controller;
    /// resets results and KPIs (`PUT /initialize`). Returns the values at `start_time`.
    fn initialize(&mut self, start_time: f64, warmup_period: f64) -> Result<Values, CaseError>;
    /// Advances one control step with `overwrites` (`POST /advance`).
    fn advance(&mut self, overwrites: &Overwrites) -> Result<(Advanced, StepTimes), CaseError>;
    /// Forecast of `points` from now over `horizon` s every `interval` s (`PUT /forecast`).
    fn forecast(
        &self,
        points: &[String],
        horizon: f64,
        interval: f64,
    ) -> Result<TimeSeries, CaseError>;
    /// The scenario (`GET /scenario`).
    fn scenario(&self) -> Map<String, Value>;
    /// Changes the scenario (`PUT /scenario`); returns what was applied.
    fn set_scenario(&mut self, scenario: &Map<String, Value>) -> Result<Value, CaseError>;
    /// Recorded values of `points` between `start_time` and `final_time` (`PUT /results`).
    fn results(
        &self,
        points: &[String],
        start_time: f64,
        final_time: f64,
    ) -> Result<TimeSeries, CaseError>;
    /// The KPIs so far (`GET /kpi`); `null` where a KPI does not apply.
    fn kpis(&self) -> Result<Map<String, Value>, CaseError>;
    /// The results page of this session (an HTML document).
    fn results_page(&self) -> Result<String, CaseError>;
}

/// Makes sessions of one test case.
pub trait Factory: Send + Sync + 'static {
    /// The test case's name (the `{testcase}` of `/testcases/{testcase}/select`).
    fn name(&self) -> &str;
    /// A new, isolated session (its own emulator instance).
    fn create(&self) -> Result<Box<dyn TestCase>, CaseError>;
}
