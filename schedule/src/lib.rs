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

mod error;
mod milp;
mod plan;
mod settings;
pub mod steady;

use plant_model::index::x::T_BR;
use plant_model::{Plant, NU, NZ};
use scenario::{Scenario, HOURS};

pub use error::ScheduleError;
pub use milp::plan_with_model;
pub use plan::{Schedule, SolveStats};
pub use settings::ScheduleSettings;
pub use steady::{quasi_steady, Affine, Pwl, QuasiSteady, SteadyModel};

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
        x[T_BR] = t_br[h];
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
