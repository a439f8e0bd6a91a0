//! Microturbine with absorption chiller, x6..x9 (paper eqs. 3, 4; spec section 2.3).
//!
//! Four first-order increments around the design point. The AB capacity follows from its
//! supply temperature: Q_ab = G_ab c_w (t_rec - t_ab).

use serde::{Deserialize, Serialize};

use crate::scalar::Scalar;

/// MT and AB parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MtAbParams {
    /// Nominal MT power P_mt,0, kW [paper, Table 1].
    pub p_mt0: f64,
    /// Nominal MT fuel flow G_fm0, kg/s (eta_mt = 0.28, LHV 50 MJ/kg) [asm].
    pub g_fm0: f64,
    /// Incremental fuel-to-power gain, kW/(kg/s) [asm].
    pub k_mt: f64,
    /// MT power time constant, s [T2].
    pub t_mt: f64,
    /// Exhaust-effect time constant, s [T2].
    pub t_abf: f64,
    /// Flow-effect time constant, s [T2].
    pub t_abw: f64,
    /// Return-temperature-effect time constant, s [T2].
    pub t_abt: f64,
    /// Nominal AB supply temperature t_ab,0, degC [paper].
    pub t_ab0: f64,
    /// Nominal chiller-side return temperature t_rec,0, degC [paper].
    pub t_rec0: f64,
    /// Nominal AB chilled-water flow G_ab0, kg/s [T1].
    pub g_ab0: f64,
    /// Exhaust gain K_abf, K/kW (derived from beta_ab = 0.7).
    pub k_abf: f64,
    /// Flow gain K_abw, K/(kg/s) (fixed capacity).
    pub k_abw: f64,
    /// Return-temperature gain K_abt [asm].
    pub k_abt: f64,
}

impl Default for MtAbParams {
    fn default() -> Self {
        let c_w = super::C_W;
        let g_ab0 = 75.0 / (c_w * 5.0);
        Self {
            p_mt0: 80.0,
            g_fm0: 80.0 / (0.28 * 50_000.0),
            k_mt: 17_500.0,
            t_mt: 20.0,
            t_abf: 130.0,
            t_abw: 80.0,
            t_abt: 70.0,
            t_ab0: 7.0,
            t_rec0: 12.0,
            g_ab0,
            k_abf: 0.70 / (g_ab0 * c_w),
            k_abw: 75.0 / (c_w * g_ab0 * g_ab0),
            k_abt: 0.80,
        }
    }
}

/// Derivatives of [P_mtf, t_abf, t_abw, t_abt] for fuel `g_fm` (kg/s), AB flow `g_ab` (kg/s)
/// and chiller-side return temperature `t_rec` (degC).
pub fn derivatives<T: Scalar>(p: &MtAbParams, x: &[T; 4], g_fm: T, g_ab: T, t_rec: T) -> [T; 4] {
    let [p_mtf, t_abf, t_abw, t_abt] = *x;
    [
        ((g_fm - p.g_fm0) * p.k_mt - p_mtf) / p.t_mt,
        (-(p_mtf * p.k_abf) - t_abf) / p.t_abf,
        ((g_ab - p.g_ab0) * p.k_abw - t_abw) / p.t_abw,
        ((t_rec - p.t_rec0) * p.k_abt - t_abt) / p.t_abt,
    ]
}

/// MT power P_mt = z_ma (P_mt,0 + P_mtf), kW (paper eq. 3).
pub fn power<T: Scalar>(p: &MtAbParams, p_mtf: T, z_ma: i32) -> T {
    (p_mtf + p.p_mt0) * f64::from(z_ma)
}

/// AB supply temperature t_ab = t_ab,0 + t_abf + t_abw + t_abt, degC (paper eq. 4).
pub fn supply_temperature<T: Scalar>(p: &MtAbParams, x: &[T; 4]) -> T {
    x[1] + x[2] + x[3] + p.t_ab0
}
