//! Cold water storage, two fully mixed tanks, x19..x21 (spec section 2.6).
//!
//! x19 (C_sot) is the fraction of the stored water in the cold tank; x20 and x21 (C_stc,
//! C_sth) are the tank enthalpies relative to 0 degC. z_st = 1 discharges (G_st = +G_stu).

use serde::{Deserialize, Serialize};

use crate::scalar::{floor_at, k, Scalar};

/// Cold storage parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StorageParams {
    /// Total stored water, kg [T2].
    pub m_st: f64,
    /// Rated absolute storage flow G_stu,max, kg/s [T1].
    pub g_stu_max: f64,
    /// Discharging stops at or below this C_sot (plant guard) [asm].
    pub sot_min_guard: f64,
    /// Charging stops at or above this C_sot (plant guard) [asm].
    pub sot_max_guard: f64,
}

impl Default for StorageParams {
    fn default() -> Self {
        Self {
            m_st: 18_000.0,
            g_stu_max: 1.0,
            sot_min_guard: 0.02,
            sot_max_guard: 0.98,
        }
    }
}

impl StorageParams {
    /// Characteristic time of the storage states: the tank emptied at rated flow, s.
    pub fn characteristic_time(&self) -> f64 {
        self.m_st / self.g_stu_max
    }
}

/// Signed storage flow G_st = z_st G_stu + (z_st - 1) G_stu, kg/s (paper, section 2.1),
/// after the plant guards: no flow past the C_sot guards, and a charging flow never larger than
/// the chillers' flow `g_ch` (the pipe network cannot draw more than it is fed).
pub fn signed_flow<T: Scalar>(p: &StorageParams, c_sot: T, g_stu: T, g_ch: T, z_st: i32) -> T {
    if z_st == 1 {
        if c_sot.re() <= p.sot_min_guard {
            k(0.0)
        } else {
            g_stu
        }
    } else if c_sot.re() >= p.sot_max_guard {
        k(0.0)
    } else if g_stu.re() > g_ch.re() {
        -g_ch
    } else {
        -g_stu
    }
}

/// Cold- and hot-tank temperatures t_stc, t_sth, degC.
pub fn tank_temperatures<T: Scalar>(p: &StorageParams, x: &[T; 3]) -> (T, T) {
    let c_w = super::C_W;
    let [c_sot, c_stc, c_sth] = *x;
    let cold = floor_at(c_sot, 1e-6);
    let hot = floor_at(-c_sot + 1.0, 1e-6);
    (
        c_stc / (cold * (c_w * p.m_st)),
        c_sth / (hot * (c_w * p.m_st)),
    )
}

/// Derivatives of [C_sot, C_stc, C_sth] for the signed flow `g_st` (kg/s) and the pipe
/// temperatures `t_cp`, `t_hp` (degC).
pub fn derivatives<T: Scalar>(p: &StorageParams, g_st: T, t_cp: T, t_hp: T) -> [T; 3] {
    let c_w = super::C_W;
    [-g_st / p.m_st, -g_st * t_cp * c_w, g_st * t_hp * c_w]
}
