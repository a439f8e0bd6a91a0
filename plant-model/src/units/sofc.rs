//! Solid oxide fuel cell, x1..x5 (paper eq. 2; spec section 2.2).
//!
//! Padulles et al. (2000, J. Power Sources 86:495) / Zhu & Tomsovic (2002, EPSR 62:1) stack,
//! fed with natural gas through a first-order fuel processor, scaled from 384 to `n0` cells.

use serde::{Deserialize, Serialize};

use crate::scalar::{floor_at, k, Scalar};

/// Faraday constant, C/mol.
pub const FARADAY: f64 = 96485.0;
/// Universal gas constant, J/(mol K).
pub const R_GAS: f64 = 8.314;

/// SOFC stack parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SofcParams {
    /// Stack temperature, K [lit].
    pub t_stack: f64,
    /// Ideal standard potential per cell, V [lit].
    pub e0: f64,
    /// Number of cells [T1].
    pub n0: f64,
    /// Valve molar constant for H2, mol/(s atm) [lit, scaled].
    pub k_h2: f64,
    /// Valve molar constant for H2O, mol/(s atm) [lit, scaled].
    pub k_h2o: f64,
    /// Valve molar constant for O2, mol/(s atm) [lit, scaled].
    pub k_o2: f64,
    /// Response time of H2 flow, s [lit].
    pub tau_h2: f64,
    /// Response time of H2O flow, s [lit].
    pub tau_h2o: f64,
    /// Response time of O2 flow, s [lit].
    pub tau_o2: f64,
    /// Electrical response time, s [lit].
    pub t_e: f64,
    /// Fuel processor response time, s [lit].
    pub t_f: f64,
    /// Ratio of hydrogen to oxygen [lit].
    pub r_ho: f64,
    /// Optimal fuel utilization [lit].
    pub u_opt: f64,
    /// Ohmic loss of the stack, ohm [lit, scaled].
    pub r_ohm: f64,
    /// Tafel constant a, V.
    pub a_tafel: f64,
    /// Tafel slope b, V.
    pub b_tafel: f64,
    /// Limiting current, A.
    pub i_lim: f64,
    /// Reformer yield, mol H2 per kg natural gas [asm].
    pub k_rf: f64,
}

impl Default for SofcParams {
    fn default() -> Self {
        let s = 154.0 / 384.0;
        Self {
            t_stack: 1273.0,
            e0: 1.18,
            n0: 154.0,
            k_h2: 0.843 * s,
            k_h2o: 0.281 * s,
            k_o2: 2.52 * s,
            tau_h2: 26.1,
            tau_h2o: 78.3,
            tau_o2: 2.91,
            t_e: 0.8,
            t_f: 5.0,
            r_ho: 1.145,
            u_opt: 0.85,
            r_ohm: 0.126 * s,
            a_tafel: 0.05,
            b_tafel: 0.11,
            i_lim: 800.0,
            k_rf: 4.0 / 0.016043 * 0.75,
        }
    }
}

impl SofcParams {
    /// K_r = N0 / (4 F), mol/(s A).
    pub fn k_r(&self) -> f64 {
        self.n0 / (4.0 * FARADAY)
    }
}

/// The five SOFC state derivatives (x1..x5) for feed `g_ff` (kg/s).
pub fn derivatives<T: Scalar>(p: &SofcParams, x: &[T; 5], g_ff: T) -> [T; 5] {
    let [i_f, g_h2, p_o2, p_h2o, p_h2] = *x;
    let k_r = p.k_r();
    [
        (g_h2 * (p.u_opt / (2.0 * k_r)) - i_f) / p.t_e,
        (g_ff * p.k_rf - g_h2) / p.t_f,
        ((g_h2 / p.r_ho - i_f * k_r) / p.k_o2 - p_o2) / p.tau_o2,
        (i_f * (2.0 * k_r / p.k_h2o) - p_h2o) / p.tau_h2o,
        ((g_h2 - i_f * (2.0 * k_r)) / p.k_h2 - p_h2) / p.tau_h2,
    ]
}

/// Stack voltage V_fc (V) and electrical power P_fc (kW) (paper eq. 2).
pub fn power<T: Scalar>(p: &SofcParams, x: &[T; 5], z_fc: i32) -> (T, T) {
    let [i_f, _, p_o2, p_h2o, p_h2] = *x;
    if z_fc == 0 || i_f.re() <= 1e-6 {
        return (k(0.0), k(0.0));
    }
    let rt_2f = R_GAS * p.t_stack / (2.0 * FARADAY);
    let p_o2 = floor_at(p_o2, 1e-9);
    let p_h2o = floor_at(p_h2o, 1e-9);
    let p_h2 = floor_at(p_h2, 1e-9);
    let v_0 = ((p_h2 * p_o2.sqrt() / p_h2o).ln() * rt_2f + p.e0) * p.n0;
    let eta_o = i_f * p.r_ohm;
    let eta_a = floor_at(i_f.ln() * p.b_tafel + p.a_tafel, 0.0);
    let eta_c = -floor_at(-(i_f / p.i_lim) + 1.0, 1e-9).ln() * rt_2f;
    let v_fc = v_0 - eta_a - eta_c - eta_o;
    (v_fc, v_fc * i_f / 1000.0)
}
