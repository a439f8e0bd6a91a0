//! Electric chiller, x10..x15 (paper eqs. 6, 7; spec section 2.4).
//!
//! Lumped six-capacitance vapour-compression chiller with R134a (structure after Wang, Wang &
//! Burnett 2000, BSERT 21:73, and Zhao & Zaheeruddin 2005, Appl. Therm. Eng. 25:2258).
//! Refrigerant properties are fits to CoolProp R134a data (spec section 2.4).

use serde::{Deserialize, Serialize};

use crate::scalar::{floor_at, Scalar};

/// Electric chiller parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChillerParams {
    /// Nominal compressor speed, r/min [asm].
    pub n_ec0: f64,
    /// Evaporator water-to-shell conductance, kW/K [asm].
    pub ua_ew: f64,
    /// Evaporator shell-to-refrigerant conductance, kW/K [asm].
    pub ua_es: f64,
    /// Condenser shell-to-water conductance, kW/K [asm].
    pub ua_cw: f64,
    /// Condenser refrigerant-to-shell conductance, kW/K [asm].
    pub ua_cs: f64,
    /// Cooling-water flow through the condenser, kg/s [asm].
    pub g_cw: f64,
    /// Cooling-water inlet temperature, degC [asm].
    pub t_cwi: f64,
    /// Clearance ratio [asm].
    pub c_cl: f64,
    /// Polytropic exponent (fitted to CoolProp isentropic work).
    pub k_poly: f64,
    /// Displacement, m3/rev [T1].
    pub v_d: f64,
    /// Peak overall compressor efficiency [T1].
    pub eta_cp0: f64,
    /// Design pressure ratio [T1].
    pub pi_0: f64,
    /// Off-design efficiency penalty on pressure ratio [asm].
    pub a_pi: f64,
    /// Off-design efficiency penalty on speed [asm].
    pub a_n: f64,
    /// Condensing refrigerant capacitance, kJ/K [T2].
    pub c_rc: f64,
    /// Condenser shell capacitance, kJ/K [T2].
    pub c_cs: f64,
    /// Condenser water capacitance, kJ/K [T2].
    pub c_cw: f64,
    /// Evaporating refrigerant capacitance, kJ/K [T2].
    pub c_re: f64,
    /// Evaporator shell capacitance, kJ/K [T2].
    pub c_es: f64,
    /// Evaporator water capacitance, kJ/K [T2].
    pub c_ew: f64,
}

impl Default for ChillerParams {
    fn default() -> Self {
        Self {
            n_ec0: 2900.0,
            ua_ew: 15.0,
            ua_es: 20.0,
            ua_cw: 25.0,
            ua_cs: 30.0,
            g_cw: 3.0,
            t_cwi: 30.0,
            c_cl: 0.05,
            k_poly: 1.033772061,
            v_d: 4.651369476e-4,
            eta_cp0: 0.5730996803,
            pi_0: 2.817966112,
            a_pi: 0.05,
            a_n: 0.10,
            c_rc: 36.48848896,
            c_cs: 82.5,
            c_cw: 1166.864,
            c_re: 26.5851019,
            c_es: 52.5,
            c_ew: 686.0,
        }
    }
}

/// R134a saturation pressure, kPa (fit valid for -10..60 degC).
pub fn p_sat<T: Scalar>(t: T) -> T {
    (-(t + 248.15220505).recip() * 2226.67379264 + 14.65222249).exp()
}

/// R134a saturated vapour density, kg/m3 (fit valid for -10..20 degC).
pub fn rho_g<T: Scalar>(t: T) -> T {
    (t * 3.49899387e-2 - t * t * 1.12730927e-4 + 2.66875864).exp()
}

/// R134a saturated vapour enthalpy, kJ/kg (fit valid for -10..20 degC).
pub fn h_g<T: Scalar>(t: T) -> T {
    t * 0.582956659 - t * t * 1.26869504e-3 + 398.609457
}

/// R134a saturated liquid enthalpy, kJ/kg (fit valid for 20..60 degC).
pub fn h_f<T: Scalar>(t: T) -> T {
    t * 1.28325159 + t * t * 2.68426522e-3 + 200.781506
}

/// Compressor and refrigerant-side quantities.
#[derive(Debug, Clone, Copy)]
pub struct Compressor<T> {
    /// Refrigerant mass flow G_r, kg/s.
    pub g_r: T,
    /// Specific polytropic work w_i, kJ/kg.
    pub w_i: T,
    /// Overall compressor efficiency eta_cp.
    pub eta_cp: T,
    /// Compressor power P_cp, kW (paper eq. 6).
    pub p_cp: T,
    /// Refrigerating effect Q_er, kW.
    pub q_er: T,
    /// Heat rejected by the refrigerant Q_cr, kW.
    pub q_cr: T,
}

/// Compressor model at evaporating `t_e` and condensing `t_c` temperatures (degC) and speed
/// `n_ec` (r/min).
pub fn compressor<T: Scalar>(
    p: &ChillerParams,
    t_e: T,
    t_c: T,
    n_ec: T,
    z_ec: i32,
) -> Compressor<T> {
    let z = f64::from(z_ec);
    let p_e = p_sat(t_e);
    let p_c = p_sat(t_c);
    let pi = p_c / p_e;
    let k = p.k_poly;
    let eta_v = -(pi.powf(1.0 / k) - 1.0) * p.c_cl + 1.0;
    let rho = rho_g(t_e);
    let g_r = rho * eta_v * n_ec * (z * p.v_d / 60.0);
    let w_i = p_e / rho * (pi.powf((k - 1.0) / k) - 1.0) * (k / (k - 1.0));
    let d_pi = pi / p.pi_0 - 1.0;
    let d_n = n_ec / p.n_ec0 - 1.0;
    let eta_cp = floor_at(
        (-(d_pi * d_pi) * p.a_pi - d_n * d_n * p.a_n + 1.0) * p.eta_cp0,
        0.05,
    );
    let p_cp = g_r * w_i / eta_cp * z;
    let dh = h_g(t_e) - h_f(t_c);
    let q_er = g_r * dh;
    let q_cr = g_r * (dh + w_i / eta_cp);
    Compressor {
        g_r,
        w_i,
        eta_cp,
        p_cp,
        q_er,
        q_cr,
    }
}

/// Derivatives of [t_c, t_cs, t_cwm, t_e, t_es, t_ewm] given the compressor heat flows, the
/// chilled-water flow `g_ec` (kg/s) and the chiller-side return temperature `t_rec` (degC).
pub fn derivatives<T: Scalar>(
    p: &ChillerParams,
    x: &[T; 6],
    cp: &Compressor<T>,
    g_ec: T,
    t_rec: T,
) -> [T; 6] {
    let [d_c, d_cs, d_cwm, d_e, d_es] = refrigerant_derivatives(p, x, cp);
    [
        d_c,
        d_cs,
        d_cwm,
        d_e,
        d_es,
        water_derivative(p, x, g_ec, t_rec),
    ]
}

/// Derivatives of the refrigerant and shell states [t_c, t_cs, t_cwm, t_e, t_es] given the
/// compressor heat flows (the first five of [`derivatives`]).
pub fn refrigerant_derivatives<T: Scalar>(
    p: &ChillerParams,
    x: &[T; 6],
    cp: &Compressor<T>,
) -> [T; 5] {
    let c_w = super::C_W;
    let [t_c, t_cs, t_cwm, t_e, t_es, t_ewm] = *x;
    let q_cs = (t_c - t_cs) * p.ua_cs;
    let q_cw = (t_cs - t_cwm) * p.ua_cw;
    let q_es = (t_es - t_e) * p.ua_es;
    let q_ew = (t_ewm - t_es) * p.ua_ew;
    [
        (cp.q_cr - q_cs) / p.c_rc,
        (q_cs - q_cw) / p.c_cs,
        (q_cw - (t_cwm - p.t_cwi) * (2.0 * p.g_cw * c_w)) / p.c_cw,
        (q_es - cp.q_er) / p.c_re,
        (q_ew - q_es) / p.c_es,
    ]
}

/// Derivative of the evaporator water temperature t_ewm under the chilled-water flow `g_ec`
/// (kg/s) from the return temperature `t_rec` (degC): the last of [`derivatives`], without the
/// compressor.
pub fn water_derivative<T: Scalar>(p: &ChillerParams, x: &[T; 6], g_ec: T, t_rec: T) -> T {
    let c_w = super::C_W;
    let (t_es, t_ewm) = (x[4], x[5]);
    let q_ew = (t_ewm - t_es) * p.ua_ew;
    (g_ec * (t_rec - t_ewm) * (2.0 * c_w) - q_ew) / p.c_ew
}

/// EC supply temperature t_ec = 2 t_ewm - t_rec, degC (paper eq. 7).
pub fn supply_temperature<T: Scalar>(t_ewm: T, t_rec: T) -> T {
    t_ewm * 2.0 - t_rec
}
