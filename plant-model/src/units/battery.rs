//! Lithium-ion battery bank, x16..x18 (paper eq. 5; spec section 2.5).
//!
//! Thevenin 1-RC cell model with the OCV polynomial of Chen & Rincon-Mora (2006, IEEE TEC
//! 21:504); `n_sb` cells in series, `n_pb` strings in parallel; the bank current follows the
//! power reference through a first-order converter lag.

use serde::{Deserialize, Serialize};

use crate::scalar::Scalar;

/// Battery bank parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BatteryParams {
    /// Cells in series [asm].
    pub n_sb: f64,
    /// Strings in parallel [asm].
    pub n_pb: f64,
    /// Series resistance per cell, ohm [asm].
    pub r_0b: f64,
    /// RC-branch resistance per cell, ohm [T2].
    pub r_1: f64,
    /// RC-branch capacitance per cell, F [T2].
    pub c_1: f64,
    /// Converter time constant, s [T2].
    pub t_ba: f64,
    /// Cell capacity, Ah [T2].
    pub q_cell: f64,
    /// Rated bank power, kW [paper, Table 1].
    pub p_rated: f64,
    /// The plant refuses further discharge below this state of charge (guard) [asm].
    pub soc_min_guard: f64,
    /// The plant refuses further charge above this state of charge (guard) [asm].
    pub soc_max_guard: f64,
}

impl Default for BatteryParams {
    fn default() -> Self {
        Self {
            n_sb: 100.0,
            n_pb: 4.0,
            r_0b: 1.2e-3,
            r_1: 1.0e-3,
            c_1: 6200.0,
            t_ba: 0.8,
            q_cell: 108.5662146,
            p_rated: 40.0,
            soc_min_guard: 0.02,
            soc_max_guard: 0.98,
        }
    }
}

/// Open-circuit voltage per cell E_m(C_soc), V (Chen & Rincon-Mora 2006).
pub fn e_m<T: Scalar>(c_soc: T) -> T {
    (c_soc * -35.0).exp() * -1.031 + c_soc * 0.2156 - c_soc * c_soc * 0.1178
        + c_soc * c_soc * c_soc * 0.3201
        + 3.685
}

impl BatteryParams {
    /// Characteristic time of C_soc: full range at rated current, s (spec section 5 (c)).
    pub fn soc_characteristic_time(&self) -> f64 {
        let i_rated = self.p_rated * 1000.0 / (self.n_sb * e_m(0.5));
        3600.0 * self.q_cell * self.n_pb / i_rated
    }
}

/// Bank voltage V_ba (V) and power P_ba (kW, > 0 when discharging) (paper eq. 5).
pub fn power<T: Scalar>(p: &BatteryParams, x: &[T; 3]) -> (T, T) {
    let [v_cap, c_soc, i_ba] = *x;
    let i_cell = i_ba / p.n_pb;
    let v_ba = (e_m(c_soc) - v_cap - i_cell * p.r_0b) * p.n_sb;
    (v_ba, v_ba * i_ba / 1000.0)
}

/// The power reference the plant applies: zero where it would push C_soc past its guards.
pub fn effective_reference<T: Scalar>(p: &BatteryParams, c_soc: T, p_bar: T) -> T {
    let discharge_blocked = p_bar.re() > 0.0 && c_soc.re() <= p.soc_min_guard;
    let charge_blocked = p_bar.re() < 0.0 && c_soc.re() >= p.soc_max_guard;
    if discharge_blocked || charge_blocked {
        T::from(0.0)
    } else {
        p_bar
    }
}

/// Derivatives of [v_cap, C_soc, I_ba] for the applied power reference `p_bar` (kW) and the
/// bank voltage `v_ba` (V).
pub fn derivatives<T: Scalar>(p: &BatteryParams, x: &[T; 3], p_bar: T, v_ba: T) -> [T; 3] {
    let [v_cap, _, i_ba] = *x;
    let i_cell = i_ba / p.n_pb;
    [
        i_cell / p.c_1 - v_cap / (p.r_1 * p.c_1),
        -i_cell / (3600.0 * p.q_cell),
        (p_bar * 1000.0 / v_ba - i_ba) / p.t_ba,
    ]
}
