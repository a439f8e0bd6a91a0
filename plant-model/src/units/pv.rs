//! Photovoltaic array with maximum power point tracking (paper eq. 1; spec section 2.1).
//!
//! Single-diode model of the Kyocera KC200GT module (Villalva, Gazoli & Ruppert Filho 2009,
//! IEEE TPEL 24(5)), NOCT cell-temperature model. The array has no state.

use serde::{Deserialize, Serialize};

use crate::scalar::{k, Scalar};

const K_BOLTZMANN: f64 = 1.380649e-23;
const Q_ELECTRON: f64 = 1.602176634e-19;

/// KC200GT module data and array size.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PvParams {
    /// Short-circuit current at STC, A [lit].
    pub i_sc_n: f64,
    /// Open-circuit voltage at STC, V [lit].
    pub v_oc_n: f64,
    /// Photo-generated current at STC, A [lit].
    pub i_pv_n: f64,
    /// Current temperature coefficient, A/K [lit].
    pub k_i: f64,
    /// Voltage temperature coefficient, V/K [lit].
    pub k_v: f64,
    /// Cells in series per module [lit].
    pub n_s: f64,
    /// Diode ideality constant [lit].
    pub a: f64,
    /// Series resistance, ohm [lit].
    pub r_s: f64,
    /// Parallel resistance, ohm [lit].
    pub r_p: f64,
    /// Irradiance at STC, W/m2.
    pub g_n: f64,
    /// Cell temperature at STC, K.
    pub t_n: f64,
    /// Nominal operating cell temperature, degC.
    pub noct: f64,
    /// Modules in series per string [T1].
    pub n_sp: f64,
    /// Parallel strings [T1].
    pub n_pp: f64,
}

impl Default for PvParams {
    fn default() -> Self {
        Self {
            i_sc_n: 8.21,
            v_oc_n: 32.9,
            i_pv_n: 8.214,
            k_i: 0.0032,
            k_v: -0.1230,
            n_s: 54.0,
            a: 1.3,
            r_s: 0.221,
            r_p: 415.405,
            g_n: 1000.0,
            t_n: 298.15,
            noct: 47.0,
            n_sp: 17.0,
            n_pp: 16.0,
        }
    }
}

/// Module electrical constants at given conditions.
struct Cell<T> {
    i_ph: T,
    i_0: T,
    a_vt: T,
}

fn cell<T: Scalar>(p: &PvParams, t_a: T, s_ra: T) -> Cell<T> {
    // NOCT model: T_c = t_a + (NOCT - 20)/800 * S_ra, in K.
    let t_c = t_a + s_ra * ((p.noct - 20.0) / 800.0) + 273.15;
    let d_t = t_c - p.t_n;
    let v_t = t_c * (p.n_s * K_BOLTZMANN / Q_ELECTRON);
    let a_vt = v_t * p.a;
    let i_ph = (d_t * p.k_i + p.i_pv_n) * s_ra / p.g_n;
    let i_0 = (d_t * p.k_i + p.i_sc_n) / (((d_t * p.k_v + p.v_oc_n) / a_vt).exp() - 1.0);
    Cell { i_ph, i_0, a_vt }
}

/// Module current and its derivative with respect to the diode voltage `v_d = V + R_s I`.
fn current<T: Scalar>(p: &PvParams, c: &Cell<T>, v_d: T) -> (T, T) {
    let e = (v_d / c.a_vt).exp();
    let i = c.i_ph - c.i_0 * (e - 1.0) - v_d / p.r_p;
    let di = -(c.i_0 / c.a_vt) * e - 1.0 / p.r_p;
    (i, di)
}

/// Module power at diode voltage `v_d`, W.
fn module_power<T: Scalar>(p: &PvParams, c: &Cell<T>, v_d: T) -> T {
    let (i, _) = current(p, c, v_d);
    (v_d - i * p.r_s) * i
}

/// Array power at the maximum power point, kW (paper eq. 1).
///
/// The maximum is found in `f64` by bisection on dP/dV_d, which is strictly decreasing on
/// `[0, a V_t ln(I_ph/I_0 + 1)]`. The returned value is then evaluated at that fixed voltage
/// with the scalar type `T`: because dP/dV_d = 0 at the optimum (envelope theorem), its first
/// derivatives with respect to `t_a` and `S_ra` are exact.
pub fn array_power<T: Scalar>(p: &PvParams, t_a: T, s_ra: T) -> T {
    if s_ra.re() <= 0.0 {
        return k(0.0);
    }
    let c64 = cell(p, t_a.re(), s_ra.re());
    let dp = |v_d: f64| {
        let (i, di) = current(p, &c64, v_d);
        (1.0 - p.r_s * di) * i + (v_d - p.r_s * i) * di
    };
    let mut lo = 0.0;
    let mut hi = c64.a_vt * (c64.i_ph / c64.i_0 + 1.0).ln();
    if !(hi.is_finite() && hi > 0.0) {
        return k(0.0);
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if dp(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-13 * hi {
            break;
        }
    }
    let v_d_mpp = 0.5 * (lo + hi);
    let c = cell(p, t_a, s_ra);
    let p_module = module_power(p, &c, k(v_d_mpp));
    floor_zero(p_module * (p.n_sp * p.n_pp / 1000.0))
}

fn floor_zero<T: Scalar>(v: T) -> T {
    if v.re() < 0.0 {
        k(0.0)
    } else {
        v
    }
}
