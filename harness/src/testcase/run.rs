//! One initialized test of a session: its FMU instance on the 5 s grid, its baseline
//! controller, the paper's indices and the recorded results.
//!
//! The loop is the closed loop of [`crate::closed_loop`], one base sample at a time: at t_k
//! the baseline controller acts on the measurement, the client's overwrites replace the inputs
//! it activated, the FMU steps to t_{k+1}, and the indices of eq. (14) are sampled at t_{k+1}
//! against the instruction valid then.

use std::time::Instant;

use controllers::closed_loop::{Action, Controller, Measurement};
use controllers::problems::Setup;
use fmi_import::{CommunicationGrid, Instance};
use plant_model::variables::{input_index, state_index, INTEGER_INPUTS};
use plant_model::{Params, NU, NZ};
use serve::testcase::{CaseError, Overwrites, StepTimes};

use super::columns::{Columns, Row};
use super::kpis::CoreSums;
use crate::closed_loop::{storage_correction, PlantIo};
use crate::kpi::{FinalKpis, Kpis, Normalization, Sample};

/// The base sample of the loop and of the indices, s (the paper's fast sample).
pub const BASE_S: f64 = 5.0;

/// A running test.
pub struct Run {
    pub(super) inst: Instance,
    grid: CommunicationGrid,
    k: u64,
    pub(super) setup: Setup,
    baseline: Box<dyn Controller>,
    /// Start of the test (after the warmup), s.
    pub(super) start: f64,
    /// End of the scenario, s.
    pub(super) end: f64,
    pub(super) kpis: Kpis,
    pub(super) core: CoreSums,
    x_start: [f64; plant_model::NX],
    pub(super) columns: Columns,
    /// When the last `/advance` replied (for the computational time ratio).
    pub(super) last_reply: Option<Instant>,
}

/// Where one base sample fails.
fn failed(t: f64, what: &str, e: impl std::fmt::Display) -> CaseError {
    CaseError::Failed(format!("{what} at t = {t} s: {e}"))
}

impl Run {
    /// Instantiates the FMU at `start - warmup`, runs the baseline over the warmup and records
    /// the first row at `start`.
    #[allow(clippy::too_many_arguments)]
    pub fn start(
        mut inst: Instance,
        io: &PlantIo,
        setup: Setup,
        baseline: Box<dyn Controller>,
        columns: Columns,
        start: f64,
        warmup: f64,
        end: f64,
    ) -> Result<Self, CaseError> {
        let t0 = start - warmup;
        let grid = CommunicationGrid::new(t0, BASE_S).map_err(|e| failed(t0, "grid", e))?;
        inst.setup_experiment(None, t0, Some(end))
            .and_then(|()| inst.enter_initialization_mode())
            .and_then(|()| inst.exit_initialization_mode())
            .map_err(|e| failed(t0, "FMU initialization", e))?;
        let mut run = Self {
            inst,
            grid,
            k: 0,
            setup,
            baseline,
            start,
            end,
            kpis: Kpis::default(),
            core: CoreSums::default(),
            x_start: [0.0; plant_model::NX],
            columns,
            last_reply: None,
        };
        let warmup_steps = (warmup / BASE_S).round() as u64;
        let mut applied = None;
        for _ in 0..warmup_steps {
            applied = Some(run.sample(io, &Overwrites::new(), false)?.0);
        }
        let (x, _, _) = io
            .measure(&mut run.inst)
            .map_err(|e| failed(start, "FMU read", e))?;
        run.x_start = x;
        let applied = match applied {
            Some(a) => a,
            None => run.fmu_inputs().map_err(|e| failed(start, "FMU read", e))?,
        };
        run.record(start, &applied, &Overwrites::new())?;
        Ok(run)
    }

    /// The inputs the FMU holds now (before any step: their start values).
    fn fmu_inputs(&mut self) -> Result<Action, fmi_import::Error> {
        let mut a = Action {
            u: [0.0; NU],
            z: [0; NZ],
        };
        for (u, spec) in a.u.iter_mut().zip(&plant_model::variables::INPUTS) {
            *u = self.inst.get_real_by_name(spec.name)?;
        }
        for (z, spec) in a.z.iter_mut().zip(&INTEGER_INPUTS) {
            *z = self.inst.get_integer_by_name(spec.name)?;
        }
        Ok(a)
    }

    /// Simulated time now, s.
    pub fn time(&self) -> f64 {
        self.grid.time(self.k)
    }

    /// One base sample from t_k to t_{k+1}: the baseline's action with `overwrites` applied,
    /// then (when `record`) the indices and the row at t_{k+1}.
    pub fn sample(
        &mut self,
        io: &PlantIo,
        overwrites: &Overwrites,
        record: bool,
    ) -> Result<(Action, StepTimes), CaseError> {
        let t = self.time();
        let mut times = StepTimes::default();
        let clock = Instant::now();
        let (x, p_sl, _) = io
            .measure(&mut self.inst)
            .map_err(|e| failed(t, "FMU read", e))?;
        let r = &self.setup.realization;
        let w = r.disturbance(t);
        let t_br = x[state_index("t_br").unwrap_or(22)];
        let m = Measurement {
            t,
            x,
            y: [p_sl, t_br],
            w,
            xi: r.xi(t),
        };
        times.simulation_s += clock.elapsed().as_secs_f64();
        let clock = Instant::now();
        let (mut action, _) = self
            .baseline
            .act(&m)
            .map_err(|e| failed(t, "baseline controller", e))?;
        times.baseline_s = clock.elapsed().as_secs_f64();
        overwrite(&mut action, overwrites);
        let clock = Instant::now();
        io.apply(&mut self.inst, &action, &w)
            .map_err(|e| failed(t, "FMU inputs", e))?;
        self.inst
            .do_grid_step(&self.grid, self.k)
            .map_err(|e| failed(t, "FMU step", e))?;
        self.k += 1;
        times.simulation_s += clock.elapsed().as_secs_f64();
        if record {
            let t1 = self.time();
            let clock = Instant::now();
            let row = self.record(t1, &action, overwrites)?;
            times.simulation_s += clock.elapsed().as_secs_f64();
            let scenario = &self.setup.scenario;
            let [lo, hi] = scenario.comfort.band(t1);
            let fuel = action.u[0] + action.u[1];
            self.kpis.add(&Sample {
                dt_s: BASE_S,
                p_sl_kw: row.p_sl,
                t_br_degc: row.t_br,
                xi: row.xi,
                baseline_kw: self.setup.schedule.baseline_at(t1),
                comfort_degc: (lo, hi),
                p_d_kw: row.w[2],
                fuel_kg_s: fuel,
                p_mg: scenario.prices.p_mg,
                p_se: scenario.prices.p_se(t1),
                p_cm: scenario.prices.p_cm(t1),
                p_pn: scenario.prices.p_pn(t1),
                p_f: scenario.prices.p_f,
            });
            self.core.gas_kg += fuel * BASE_S;
        }
        Ok((action, times))
    }

    /// Reads the FMU and records the row at `t` (the grid's instruction and disturbances of
    /// the realization at `t`, the inputs applied up to `t`).
    fn record(
        &mut self,
        t: f64,
        applied: &Action,
        overwrites: &Overwrites,
    ) -> Result<Row, CaseError> {
        let r = &self.setup.realization;
        let xi = r.xi(t);
        let instruction = (1.0 + xi) * self.setup.schedule.baseline_at(t);
        self.columns
            .push(
                &mut self.inst,
                t,
                r.disturbance(t),
                xi,
                instruction,
                applied,
                overwrites,
            )
            .map_err(|e| failed(t, "FMU read", e))
    }

    /// The indices of eq. (14) so far, with the storage correction from the start to now.
    pub fn final_kpis(&self) -> FinalKpis {
        let now = self.columns.last_states();
        let (soc, sot) = (
            state_index("C_soc").unwrap_or(16),
            state_index("C_sot").unwrap_or(18),
        );
        let delta = storage_correction(
            &Params::default(),
            &self.setup.scenario,
            (self.x_start[soc], now[soc]),
            (self.x_start[sot], now[sot]),
        );
        self.kpis.finish(delta, &Normalization::default())
    }
}

/// Replaces the inputs named in `overwrites` (u by value, z rounded: validated integral).
fn overwrite(action: &mut Action, overwrites: &Overwrites) {
    for (name, &v) in overwrites {
        if let Some(i) = input_index(name) {
            action.u[i] = v;
        } else if let Some(i) = INTEGER_INPUTS.iter().position(|s| s.name == name) {
            action.z[i] = v.round() as i32;
        }
    }
}
