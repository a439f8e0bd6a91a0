//! Fan coil and building, x22 and x23 (paper eq. 8; spec section 2.8).

use serde::{Deserialize, Serialize};

use crate::scalar::Scalar;

/// Fan coil and building parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BuildingParams {
    /// Fan-coil conductance to the room air, kW/K [T1].
    pub ua_fc: f64,
    /// Fan-coil water capacitance, kJ/K [T2].
    pub c_fc: f64,
    /// Building envelope conductance U_br, kW/K [asm].
    pub u_br: f64,
    /// Building heat capacity C_br, kJ/K [T2].
    pub c_br: f64,
}

impl Default for BuildingParams {
    fn default() -> Self {
        Self {
            ua_fc: 125.0 / (24.0 - 12.0),
            c_fc: 908.333_333_4,
            u_br: 10.0,
            c_br: 126_520.0,
        }
    }
}

/// Derivatives of [t_re, t_br] for the supply flow `g_sl` (kg/s) at `t_sl` (degC), the cooling
/// delivered `q_sl` (kW), the ambient temperature `t_a` (degC) and other loads `q_o` (kW).
pub fn derivatives<T: Scalar>(
    p: &BuildingParams,
    t_re: T,
    t_br: T,
    g_sl: T,
    t_sl: T,
    q_sl: T,
    t_a: T,
    q_o: T,
) -> [T; 2] {
    let c_w = super::C_W;
    [
        (g_sl * (t_sl - t_re) * c_w + (t_br - t_re) * p.ua_fc) / p.c_fc,
        ((t_a - t_br) * p.u_br - q_sl + q_o) / p.c_br,
    ]
}
