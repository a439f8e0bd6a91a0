//! The integrated energy system as a BOPTEST test case (`ies serve`): each session is its own
//! instance of `ies.fmu` driven on the 5 s grid, under a baseline controller (the day-ahead
//! plan, or P1..P4 as the scenario says) for every input the client does not overwrite.
//!
//! The day-ahead plans (one per capacity) and the plant's decomposition are made once and
//! shared by every session; everything else (the FMU instance, the realization, the baseline
//! controller, the indices and the results) belongs to one session and goes with it.

pub mod columns;
pub mod kpis;
pub mod run;
pub mod settings;
pub mod signals;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::Instant;

use controllers::closed_loop::{Controller, SchedulePlayback};
use controllers::problems::{self, Setup};
use fmi_import::Fmu;
use plant_model::variables::INTEGER_INPUTS;
use plant_model::Plant;
use scenario::{Scenario, DAY_S};
use schedule::{plan_day, Schedule, ScheduleSettings};
use serde_json::{Map, Value};
use serve::testcase::{
    Advanced, CaseError, Factory, Overwrites, Signals, StepTimes, TestCase, TimeSeries, Values,
};

use crate::closed_loop::PlantIo;
use crate::run::Kind;
use columns::Columns;
use run::{Run, BASE_S};
use settings::CaseSettings;
use signals::{forecast_point, Forecasts};

/// The test case's name.
pub const NAME: &str = "ies";

/// Longest control step, s.
pub const MAX_STEP_S: f64 = 3600.0;

/// Forecast values at most in one reply.
const MAX_FORECAST_POINTS: f64 = 100_000.0;

type Decomposition = Arc<decomposition::Decomposition>;

/// What every session shares.
struct Shared {
    fmu_path: PathBuf,
    plant: Plant,
    scenario: Arc<Scenario>,
    decomposition: OnceLock<Result<Decomposition, String>>,
    plans: Mutex<HashMap<u64, Arc<Schedule>>>,
    inputs: Signals,
    measurements: Signals,
    forecast_points: Signals,
}

impl Shared {
    fn decomposition(&self) -> Result<Decomposition, CaseError> {
        self.decomposition
            .get_or_init(|| {
                problems::paper_decomposition(&self.plant)
                    .map(Arc::new)
                    .map_err(|e| e.to_string())
            })
            .clone()
            .map_err(|e| CaseError::Failed(format!("decomposition: {e}")))
    }

    /// The day-ahead plan of `capacity`, planned on first use.
    fn plan(&self, capacity: f64) -> Result<Arc<Schedule>, CaseError> {
        let mut plans = self.plans.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(p) = plans.get(&capacity.to_bits()) {
            return Ok(Arc::clone(p));
        }
        let plan = plan_day(
            &self.plant,
            &self.scenario,
            &ScheduleSettings::for_capacity(capacity),
        )
        .map_err(|e| CaseError::Failed(format!("day-ahead plan for capacity {capacity}: {e}")))?;
        let plan = Arc::new(plan);
        plans.insert(capacity.to_bits(), Arc::clone(&plan));
        Ok(plan)
    }
}

/// Makes IES sessions.
pub struct IesFactory {
    shared: Arc<Shared>,
}

impl IesFactory {
    /// A factory over the FMU at `fmu_path` and the default scenario.
    pub fn new(fmu_path: &Path) -> Result<Self, CaseError> {
        let fmu = Fmu::open(fmu_path)
            .map_err(|e| CaseError::Failed(format!("{}: {e}", fmu_path.display())))?;
        let md = fmu.model_description();
        let scenario = Scenario::default_day().map_err(|e| CaseError::Failed(e.to_string()))?;
        Ok(Self {
            shared: Arc::new(Shared {
                fmu_path: fmu_path.to_path_buf(),
                plant: Plant::default(),
                scenario: Arc::new(scenario),
                decomposition: OnceLock::new(),
                plans: Mutex::new(HashMap::new()),
                inputs: signals::inputs(md),
                measurements: signals::measurements(md),
                forecast_points: signals::forecast_points(),
            }),
        })
    }
}

impl Factory for IesFactory {
    fn name(&self) -> &str {
        NAME
    }

    fn create(&self) -> Result<Box<dyn TestCase>, CaseError> {
        let fmu = Fmu::open(&self.shared.fmu_path)
            .map_err(|e| CaseError::Failed(format!("{}: {e}", self.shared.fmu_path.display())))?;
        let io = PlantIo::resolve(fmu.model_description())
            .map_err(|e| CaseError::Failed(e.to_string()))?;
        let seed = self.shared.scenario.generator.seed;
        Ok(Box::new(IesCase {
            shared: Arc::clone(&self.shared),
            fmu,
            io,
            settings: CaseSettings::new(seed),
            step: BASE_S,
            run: None,
            failed: None,
        }))
    }
}

/// One session.
pub struct IesCase {
    shared: Arc<Shared>,
    fmu: Fmu,
    io: PlantIo,
    settings: CaseSettings,
    step: f64,
    run: Option<Run>,
    failed: Option<String>,
}

impl IesCase {
    fn run(&self) -> Result<&Run, CaseError> {
        self.run.as_ref().ok_or_else(|| self.not_running())
    }

    fn not_running(&self) -> CaseError {
        CaseError::Conflict(match &self.failed {
            Some(f) => format!("the test stopped when {f}: PUT /initialize starts it again"),
            None => "the test is not initialized: PUT /initialize with start_time (and \
                     warmup_period) first, or PUT /scenario with time_period"
                .to_string(),
        })
    }

    /// The session's settings, timings and controller, as the results page shows them.
    fn settings_json(&self) -> Value {
        let mut m = self.settings.to_map();
        m.insert("step_s".into(), Value::from(self.step));
        m.insert(
            "fmu".into(),
            Value::from(self.shared.fmu_path.display().to_string()),
        );
        m.insert(
            "fmu_guid".into(),
            Value::from(self.fmu.model_description().guid.clone()),
        );
        if let Some(r) = &self.run {
            m.insert("start_time_s".into(), Value::from(r.start));
            m.insert("time_s".into(), Value::from(r.time()));
        }
        Value::Object(m)
    }

    fn baseline(&self, setup: &Setup) -> Result<Box<dyn Controller>, CaseError> {
        match self.settings.baseline {
            Kind::Schedule => Ok(Box::new(SchedulePlayback::new((*setup.schedule).clone()))),
            Kind::Problem(p) => problems::build(p, setup)
                .map_err(|e| CaseError::Failed(format!("baseline {p}: {e}"))),
        }
    }
}

impl TestCase for IesCase {
    fn name(&self) -> &str {
        NAME
    }

    fn inputs(&self) -> &Signals {
        &self.shared.inputs
    }

    fn measurements(&self) -> &Signals {
        &self.shared.measurements
    }

    fn forecast_points(&self) -> &Signals {
        &self.shared.forecast_points
    }

    fn step(&self) -> f64 {
        self.step
    }

    fn set_step(&mut self, step: f64) -> Result<(), CaseError> {
        let n = (step / BASE_S).round();
        if !(n >= 1.0 && (n * BASE_S - step).abs() < 1e-9 && step <= MAX_STEP_S) {
            return Err(CaseError::BadRequest(format!(
                "step: {step} s is not a positive multiple of the {BASE_S} s base sample up to \
                 {MAX_STEP_S} s"
            )));
        }
        self.step = n * BASE_S;
        Ok(())
    }

    fn initialize(&mut self, start_time: f64, warmup_period: f64) -> Result<Values, CaseError> {
        let on_grid = |t: f64| ((t / BASE_S).round() * BASE_S - t).abs() < 1e-9;
        if !(0.0..DAY_S).contains(&start_time) || !on_grid(start_time) {
            return Err(CaseError::BadRequest(format!(
                "start_time: {start_time} s is not a multiple of {BASE_S} s within the \
                 scenario's day [0, {DAY_S})"
            )));
        }
        if !(0.0..=start_time).contains(&warmup_period) || !on_grid(warmup_period) {
            return Err(CaseError::BadRequest(format!(
                "warmup_period: {warmup_period} s is not a multiple of {BASE_S} s between 0 \
                 and start_time ({start_time} s): the scenario's day starts at 00:00"
            )));
        }
        // The old test (and its FMU instance) ends first, whatever happens next.
        self.run = None;
        self.failed = None;
        let s = &self.settings;
        let realization = scenario::realize(&self.shared.scenario, s.capacity, s.seed)
            .map_err(|e| CaseError::Failed(format!("realization: {e}")))?;
        let setup = Setup {
            plant: self.shared.plant.clone(),
            scenario: Arc::clone(&self.shared.scenario),
            predictor: Arc::new(scenario::Predictor::forecast(
                &self.shared.scenario,
                s.capacity,
            )),
            realization: Arc::new(realization),
            schedule: self.shared.plan(s.capacity)?,
            decomposition: self.shared.decomposition()?,
        };
        let baseline = self.baseline(&setup)?;
        let inst = self
            .fmu
            .instantiate(NAME, false)
            .map_err(|e| CaseError::Failed(format!("FMU instantiation: {e}")))?;
        let columns = Columns::new(
            self.fmu.model_description(),
            &self.shared.measurements,
            &self.shared.inputs,
        )?;
        let run = Run::start(
            inst,
            &self.io,
            setup,
            baseline,
            columns,
            start_time,
            warmup_period,
            DAY_S,
        )
        .inspect_err(|e| self.failed = Some(e.to_string()))?;
        let values = run.columns.last();
        self.run = Some(run);
        Ok(values)
    }

    fn advance(&mut self, overwrites: &Overwrites) -> Result<(Advanced, StepTimes), CaseError> {
        for (name, v) in overwrites {
            if INTEGER_INPUTS.iter().any(|s| s.name == name) && v.fract() != 0.0 {
                return Err(CaseError::BadRequest(format!(
                    "{name}_u: {v} is not an integer (a mode is 0 or 1)"
                )));
            }
        }
        let step = self.step;
        let io = self.io.clone();
        let Some(run) = self.run.as_mut() else {
            return Err(self.not_running());
        };
        let t = run.time();
        if t >= run.end - 1e-9 {
            return Ok((Advanced::End, StepTimes::default()));
        }
        let arrived = Instant::now();
        let samples = (step.min(run.end - t) / BASE_S).round() as u64;
        if let Some(last) = run.last_reply {
            run.core.client_wall_s += arrived.duration_since(last).as_secs_f64();
            run.core.client_sim_s += samples as f64 * BASE_S;
        }
        let mut times = StepTimes::default();
        for _ in 0..samples {
            match run.sample(&io, overwrites, true) {
                Ok((_, st)) => {
                    times.simulation_s += st.simulation_s;
                    times.baseline_s += st.baseline_s;
                }
                Err(e) => {
                    self.failed = Some(e.to_string());
                    self.run = None;
                    return Err(e);
                }
            }
        }
        let values = run.columns.last();
        run.last_reply = Some(Instant::now());
        Ok((Advanced::Step(values), times))
    }

    fn forecast(
        &self,
        points: &[String],
        horizon: f64,
        interval: f64,
    ) -> Result<TimeSeries, CaseError> {
        let run = self.run()?;
        if !(horizon >= 0.0 && interval > 0.0 && horizon / interval <= MAX_FORECAST_POINTS) {
            return Err(CaseError::BadRequest(format!(
                "horizon {horizon} s and interval {interval} s: the horizon must be \
                 non-negative, the interval positive, at most {MAX_FORECAST_POINTS} values"
            )));
        }
        let chosen = points
            .iter()
            .filter(|p| *p != "time")
            .map(|p| {
                forecast_point(p).ok_or_else(|| {
                    CaseError::BadRequest(format!(
                        "unknown forecast point {p:?} (GET /forecast_points lists them)"
                    ))
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let f = Forecasts {
            scenario: &run.setup.scenario,
            schedule: &run.setup.schedule,
            capacity: self.settings.capacity,
        };
        let now = run.time();
        let n = (horizon / interval).floor() as usize;
        let times: Vec<f64> = (0..=n).map(|i| now + i as f64 * interval).collect();
        let mut out = TimeSeries::new();
        for p in chosen {
            out.insert(
                p.name().to_string(),
                times.iter().map(|&t| p.at(&f, t)).collect(),
            );
        }
        out.insert("time".into(), times);
        Ok(out)
    }

    fn scenario(&self) -> Map<String, Value> {
        self.settings.to_map()
    }

    fn set_scenario(&mut self, body: &Map<String, Value>) -> Result<Value, CaseError> {
        let (settings, time_period) = self.settings.with(body)?;
        let changed = settings != self.settings;
        self.settings = settings;
        let mut reply = self.settings.to_map();
        if time_period {
            let values = self.initialize(0.0, 0.0)?;
            reply.insert(
                "time_period".into(),
                serde_json::to_value(values).unwrap_or_default(),
            );
        } else if changed && self.run.is_some() {
            // A test under way keeps running under the scenario it started with until the
            // next initialization; say so.
            reply.insert(
                "note".into(),
                Value::from("applies from the next PUT /initialize"),
            );
        }
        Ok(Value::Object(reply))
    }

    fn results(
        &self,
        points: &[String],
        start_time: f64,
        final_time: f64,
    ) -> Result<TimeSeries, CaseError> {
        self.run()?.columns.series(points, start_time, final_time)
    }

    fn kpis(&self) -> Result<Map<String, Value>, CaseError> {
        let run = self.run()?;
        Ok(kpis::payload(&run.final_kpis(), BASE_S, &run.core))
    }

    fn results_page(&self) -> Result<String, CaseError> {
        let run = self.run()?;
        let kpis = self.kpis()?;
        Ok(crate::page::session_page(
            &run.columns,
            &kpis,
            &self.settings_json(),
        ))
    }
}
