//! The day-ahead plan the MILP returns, and its values at a time of the day.

use plant_model::{NU, NZ};
use scenario::hour_of;
use serde::Serialize;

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
