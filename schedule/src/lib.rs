//! Day-ahead schedule (paper section 4): hourly over 24 h.
//!
//! For each hour the schedule decides the planned baseline power y_e^b sent to the grid, the
//! integer inputs z = [z_fc, z_ma, z_ec, z_st] and the references x_d^d of the battery state of
//! charge C_soc (x17) and the cold-storage state C_sot (x19). It maximizes the day's profit of
//! paper eq. (5c) on the day-ahead forecasts (J1 is zero by construction, since the plan
//! delivers (1 + xi_da) y_e^b; J2 enters as a penalized distance to the comfort band), keeps
//! the headroom to deliver (1 +- c) y_e^b with the units the hour has on, and closes the day
//! as the scenario's storage rule says.
//!
//! The problem is a mixed-integer linear program on a steady-state model sampled from
//! `plant_model` ([`SteadyModel`]: piecewise-linear and affine maps of the units at
//! quasi-steady states, the building's linear dynamics from the plant's Jacobian), with storage
//! and building dynamics at hourly resolution. HiGHS solves it.
//!
//! ```no_run
//! use schedule::{plan_day, ScheduleSettings};
//! let plant = plant_model::Plant::default();
//! let day = scenario::Scenario::default_day().unwrap();
//! let plan = plan_day(&plant, &day, &ScheduleSettings::for_capacity(0.25)).unwrap();
//! let y_b = plan.baseline_at(18_780.0);   // kW
//! let z = plan.z_at(18_780.0);            // [z_fc, z_ma, z_ec, z_st]
//! let soc = plan.soc_ref_at(18_780.0);    // C_soc reference
//! # let _ = (y_b, z, soc);
//! ```

#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod milp;
pub mod steady;

use plant_model::{ModelError, Plant, NU, NZ};
use scenario::{hour_of, Scenario, HOURS};
use serde::Serialize;

pub use milp::plan_with_model;
pub use steady::{quasi_steady, Affine, Pwl, QuasiSteady, SteadyModel};

/// Errors of the day-ahead schedule.
#[derive(Debug, thiserror::Error)]
pub enum ScheduleError {
    /// The plant model refused a point.
    #[error("plant model: {0}")]
    Model(#[from] ModelError),
    /// A quasi-steady state could not be found.
    #[error("quasi-steady state: {0}")]
    SteadyState(&'static str),
    /// A map could not be fitted or has the wrong curvature for its formulation.
    #[error("steady-state model: {0}")]
    Fit(&'static str),
    /// The scenario is unusable.
    #[error("scenario: {0}")]
    Scenario(#[from] scenario::ScenarioError),
    /// A setting outside its range ([`ScheduleSettings::validate`]).
    #[error("setting {setting} = {value} must be {rule}")]
    Settings {
        /// The setting, as its field is named.
        setting: &'static str,
        /// The offending value.
        value: f64,
        /// What the value must be.
        rule: &'static str,
    },
    /// HiGHS did not return an optimal plan.
    #[error("MILP solver: {0}")]
    Solver(String),
}

/// Settings of the day-ahead schedule.
#[derive(Debug, Clone, Serialize)]
pub struct ScheduleSettings {
    /// Available regulation capacity c offered to the grid (fraction, 0.25 = 25 %).
    pub capacity: f64,
    /// Building temperature at 00:00, degC.
    pub t_br_initial: f64,
    /// Penalty on the distance of t_br to the comfort band, CAD per K and hour.
    pub comfort_penalty: f64,
    /// Smallest allowed baseline y_e^b, kW (0: the plan never buys from the grid); the
    /// scenario's contract (`Scenario::contract`) may set a higher floor.
    pub min_baseline_kw: f64,
    /// Relative MIP gap at which HiGHS stops.
    pub mip_rel_gap: f64,
    /// Absolute MIP gap at which HiGHS stops, CAD (the day's objective is only tens of CAD).
    pub mip_abs_gap: f64,
    /// Time limit of the solve, s.
    pub time_limit_s: f64,
}

impl ScheduleSettings {
    /// Defaults for capacity `capacity`.
    pub fn for_capacity(capacity: f64) -> Self {
        Self {
            capacity,
            t_br_initial: 24.0,
            comfort_penalty: 100.0,
            min_baseline_kw: 0.0,
            mip_rel_gap: 1e-4,
            mip_abs_gap: 0.05,
            time_limit_s: 60.0,
        }
    }
}

impl ScheduleSettings {
    /// Checks every setting's range: the capacity in `[0, 1]`, the initial building temperature
    /// inside its physical range (the plant's variable table), the penalty, the smallest baseline
    /// and the gaps finite and not negative, the time limit above zero. The planner plans only
    /// with settings that pass.
    ///
    /// # Errors
    /// [`ScheduleError::Settings`] for the first setting outside its range (NaN included).
    pub fn validate(&self) -> Result<(), ScheduleError> {
        let check = |setting, value: f64, ok: bool, rule| {
            if ok {
                Ok(())
            } else {
                Err(ScheduleError::Settings {
                    setting,
                    value,
                    rule,
                })
            }
        };
        let non_negative = |setting, value: f64| {
            check(
                setting,
                value,
                value.is_finite() && value >= 0.0,
                "finite and at least 0",
            )
        };
        let c = self.capacity;
        check("capacity", c, (0.0..=1.0).contains(&c), "in [0, 1]")?;
        let t = self.t_br_initial;
        let t_br = &plant_model::variables::STATES[plant_model::index::x::T_BR];
        check(
            "t_br_initial",
            t,
            (t_br.physical_min..=t_br.physical_max).contains(&t),
            "inside t_br's physical range in the plant's variable table",
        )?;
        non_negative("comfort_penalty", self.comfort_penalty)?;
        non_negative("min_baseline_kw", self.min_baseline_kw)?;
        non_negative("mip_rel_gap", self.mip_rel_gap)?;
        non_negative("mip_abs_gap", self.mip_abs_gap)?;
        let limit = self.time_limit_s;
        check(
            "time_limit_s",
            limit,
            limit > 0.0 && !limit.is_nan(),
            "above 0 s",
        )
    }
}

/// Facts about one solve.
#[derive(Debug, Clone, Serialize)]
pub struct SolveStats {
    /// Time to sample the steady-state model from the plant, ms.
    pub sample_ms: f64,
    /// Time HiGHS took, ms.
    pub solve_ms: f64,
    /// Columns (variables) of the MILP.
    pub columns: usize,
    /// Integer columns.
    pub binaries: usize,
    /// Rows (constraints).
    pub rows: usize,
    /// HiGHS's model status.
    pub status: String,
    /// The relative MIP gap reached.
    pub mip_gap: f64,
    /// Objective value of the MILP (CAD: profit less the comfort penalty).
    pub objective: f64,
}

/// The day-ahead plan. Hour `h` covers `[h, h + 1)` h; `soc_ref[h]` and `sot_ref[h]` are the
/// references at the end of hour `h`, so `soc_ref[23]` closes the day.
#[derive(Debug, Clone, Serialize)]
pub struct Schedule {
    /// Regulation capacity c the plan offers.
    pub capacity: f64,
    /// Planned baseline y_e^b per hour, kW.
    pub baseline_kw: Vec<f64>,
    /// Integer inputs [z_fc, z_ma, z_ec, z_st] per hour.
    pub z: Vec<[i32; NZ]>,
    /// C_soc reference at the end of each hour.
    pub soc_ref: Vec<f64>,
    /// C_sot reference at the end of each hour.
    pub sot_ref: Vec<f64>,
    /// C_soc at 00:00.
    pub soc_initial: f64,
    /// C_sot at 00:00.
    pub sot_initial: f64,
    /// Day-ahead regulation factor per hour.
    pub xi_day_ahead: Vec<f64>,
    /// Planned continuous inputs u = [G_ff, G_fm, G_ab, N_ec, G_ec, G_stu, P_bar] per hour.
    pub u: Vec<[f64; NU]>,
    /// Planned building temperature at the hour boundaries 0, 1, ..., 24 h, degC.
    pub t_br_plan: Vec<f64>,
    /// P_sl the MILP's model predicts per hour, kW (= (1 + xi_da) y_e^b).
    pub predicted_p_sl_kw: Vec<f64>,
    /// P_sl of the full plant model at each hour's quasi-steady state under the plan's inputs
    /// (storage at the hour's start, t_br at the hour's mean), kW.
    pub steady_p_sl_kw: Vec<f64>,
    /// Upward headroom the hour's units leave, kW (>= (c - xi_da) y_e^b).
    pub headroom_up_kw: Vec<f64>,
    /// Downward headroom, kW (>= (c + xi_da) y_e^b).
    pub headroom_down_kw: Vec<f64>,
    /// Planned profit of the day by eq. (5c) on the MILP's model, CAD (including p_mg P_d).
    pub profit_cad: f64,
    /// Solve facts.
    pub stats: SolveStats,
}

impl Schedule {
    /// y_e^b at `t` (s), kW; held over the hour.
    pub fn baseline_at(&self, t: f64) -> f64 {
        self.baseline_kw[hour_of(t)]
    }

    /// z at `t` (s).
    pub fn z_at(&self, t: f64) -> [i32; NZ] {
        self.z[hour_of(t)]
    }

    /// Planned continuous inputs at `t` (s).
    pub fn inputs_at(&self, t: f64) -> [f64; NU] {
        self.u[hour_of(t)]
    }

    /// C_soc reference at `t` (s): linear between the hour boundaries.
    pub fn soc_ref_at(&self, t: f64) -> f64 {
        boundary_interp(self.soc_initial, &self.soc_ref, t)
    }

    /// C_sot reference at `t` (s): linear between the hour boundaries.
    pub fn sot_ref_at(&self, t: f64) -> f64 {
        boundary_interp(self.sot_initial, &self.sot_ref, t)
    }
}

fn boundary_interp(initial: f64, ends: &[f64], t: f64) -> f64 {
    let t = scenario::curve::wrap(t);
    let h = hour_of(t);
    let start = if h == 0 { initial } else { ends[h - 1] };
    let s = t / 3600.0 - h as f64;
    start + s * (ends[h] - start)
}

/// Samples the steady-state model from `plant` and plans the day of `scenario`.
pub fn plan_day(
    plant: &Plant,
    scenario: &Scenario,
    settings: &ScheduleSettings,
) -> Result<Schedule, ScheduleError> {
    let t0 = std::time::Instant::now();
    let model = SteadyModel::sample(plant)?;
    let sample_ms = t0.elapsed().as_secs_f64() * 1e3;
    let mut plan = plan_with_model(plant, &model, scenario, settings)?;
    plan.stats.sample_ms = sample_ms;
    Ok(plan)
}

/// Profit of the day (paper eq. 5c, CAD) of running the hourly inputs `u`, `z` on the
/// day-ahead forecast, with P_sl from the full plant model at each hour's quasi-steady state
/// (t_br held at `t_br`, storage at its nominal state): revenue p_mg P_d + p_se P_sl +
/// p_cm |xi_da| y_e^b with y_e^b = P_sl / (1 + xi_da), less p_f (G_ff + G_fm).
pub fn steady_profit(
    plant: &Plant,
    scenario: &Scenario,
    capacity: f64,
    u: &[[f64; NU]],
    z: &[[i32; NZ]],
    t_br: &[f64],
) -> Result<f64, ScheduleError> {
    let op = plant.nominal()?;
    let xi = scenario.day_ahead.xi_hourly(capacity);
    let mut profit = 0.0;
    for h in 0..HOURS {
        let w = scenario.day_ahead.hour(h);
        let mut x = op.x;
        x[steady::T_BR] = t_br[h];
        let s = quasi_steady(plant, x, u[h], z[h], w)?;
        let p_sl = s.ev.y[0];
        let t = h as f64 * 3600.0;
        let y_b = p_sl / (1.0 + xi[h]);
        profit += (scenario.prices.p_mg * w[2]
            + scenario.prices.p_se(t) * p_sl
            + scenario.prices.p_cm(t) * xi[h].abs() * y_b)
            / 1000.0
            - scenario.prices.p_f * 3600.0 * (u[h][0] + u[h][1]);
    }
    Ok(profit)
}

#[cfg(test)]
mod tests;
