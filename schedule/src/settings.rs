//! The settings of the day-ahead schedule and their range checks.

use serde::Serialize;

use crate::error::ScheduleError;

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
