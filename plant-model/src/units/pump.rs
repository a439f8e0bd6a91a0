//! Circulation pump (paper eq. 13; spec section 2.9).

use serde::{Deserialize, Serialize};

use crate::scalar::{floor_at, Scalar};

/// Gravitational acceleration g_e, m/s2 [paper].
pub const G_E: f64 = 9.81;

/// Pump curve parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PumpParams {
    /// Best-efficiency-point efficiency [asm].
    pub eta_bep: f64,
    /// Best-efficiency-point flow, kg/s [asm].
    pub g_bep: f64,
    /// Shut-off head, m [asm].
    pub h_0: f64,
    /// Head curve constant, m/(kg/s)^2 [T1].
    pub k_h: f64,
}

impl Default for PumpParams {
    fn default() -> Self {
        Self {
            eta_bep: 0.75,
            g_bep: 6.5,
            h_0: 210.0,
            k_h: 0.9351632058,
        }
    }
}

/// Pump power P_pmp = G_all g_e H_pmp / (1000 eta_pmp), kW, for the circulated flow `g_all`
/// (kg/s) (paper eqs. 12, 13).
pub fn power<T: Scalar>(p: &PumpParams, g_all: T) -> T {
    let d = (g_all - p.g_bep) / p.g_bep;
    let eta = floor_at((-(d * d) + 1.0) * p.eta_bep, 0.05);
    let head = floor_at(-(g_all * g_all) * p.k_h + p.h_0, 0.0);
    g_all * head * G_E / (eta * 1000.0)
}
