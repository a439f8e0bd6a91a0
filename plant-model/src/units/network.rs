//! The chilled-water pipe network (paper eqs. 9 to 12; spec section 2.7).
//!
//! Algebraic mixing relations; no algebraic loops. Below `G_MIN` kg/s a mixing node has no
//! flow and takes the upstream temperature.

use crate::scalar::Scalar;

/// Flows below this (kg/s) count as no flow at a mixing node.
pub const G_MIN: f64 = 1e-6;

/// Chiller-side return temperature t_rec = (G_sl t_re - G_st t_hp)/(G_ab + G_ec), degC
/// (paper eq. 10).
pub fn return_temperature<T: Scalar>(g_ch: T, g_sl: T, g_st: T, t_re: T, t_hp: T) -> T {
    if g_ch.re() < G_MIN {
        t_re
    } else {
        (g_sl * t_re - g_st * t_hp) / g_ch
    }
}

/// Chillers' mixed supply temperature t_slc = (G_ab t_ab + G_ec t_ec)/(G_ab + G_ec), degC
/// (paper eq. 11).
pub fn chillers_supply<T: Scalar>(g_ab: T, t_ab: T, g_ec: T, t_ec: T, t_rec: T) -> T {
    let g_ch = g_ab + g_ec;
    if g_ch.re() < G_MIN {
        t_rec
    } else {
        (g_ab * t_ab + g_ec * t_ec) / g_ch
    }
}

/// Building supply temperature t_sl = (G_ab t_ab + G_ec t_ec + G_st t_cp)/G_sl, degC
/// (paper eq. 9).
pub fn building_supply<T: Scalar>(
    g_ab: T,
    t_ab: T,
    g_ec: T,
    t_ec: T,
    g_st: T,
    t_cp: T,
    t_re: T,
) -> T {
    let g_sl = g_ab + g_ec + g_st;
    if g_sl.re() < G_MIN {
        t_re
    } else {
        (g_ab * t_ab + g_ec * t_ec + g_st * t_cp) / g_sl
    }
}
