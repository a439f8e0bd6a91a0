//! The blocks the plant's evaluation is made of, in the spec's section 3 order: the network
//! algebra, the electric power balance and each unit's state derivatives.
//!
//! [`crate::model::evaluate`] runs all of them; [`crate::partial`] runs only those a subset of
//! the states needs. Both call these functions, so the physics stays written once and a
//! partial evaluation gives the very numbers (bit for bit, values and derivatives) of the
//! whole one.

use crate::params::Params;
use crate::scalar::Scalar;
use crate::units::chiller::Compressor;
use crate::units::{battery, building, chiller, mtab, network, pump, sofc, storage, C_W};
use crate::{NU, NW, NX, NZ};

/// `x[from..from + N]` as an array.
pub(crate) fn slice<T: Copy, const N: usize>(x: &[T], from: usize) -> [T; N] {
    std::array::from_fn(|i| x[from + i])
}

/// The SOFC's states x1..x5.
pub(crate) fn x_fc<T: Copy>(x: &[T; NX]) -> [T; 5] {
    slice(x, 0)
}
/// The MT and AB states x6..x9.
pub(crate) fn x_ma<T: Copy>(x: &[T; NX]) -> [T; 4] {
    slice(x, 5)
}
/// The electric chiller's states x10..x15.
pub(crate) fn x_ec<T: Copy>(x: &[T; NX]) -> [T; 6] {
    slice(x, 9)
}
/// The battery's states x16..x18.
pub(crate) fn x_ba<T: Copy>(x: &[T; NX]) -> [T; 3] {
    slice(x, 15)
}
/// The cold storage's states x19..x21.
pub(crate) fn x_st<T: Copy>(x: &[T; NX]) -> [T; 3] {
    slice(x, 18)
}

/// The chilled-water network's flows and temperatures (steps 3 and 4 of the spec).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Network<T> {
    pub t_ab: T,
    pub g_st: T,
    pub t_stc: T,
    pub t_sth: T,
    pub t_hp: T,
    pub g_sl: T,
    pub t_rec: T,
    pub t_ec: T,
    pub t_slc: T,
    pub t_cp: T,
    pub t_sl: T,
    pub q_sl: T,
}

/// The network at `(x, u, z)`.
pub(crate) fn network<T: Scalar>(
    p: &Params,
    x: &[T; NX],
    u: &[T; NU],
    z: &[i32; NZ],
) -> Network<T> {
    let [_, _, g_ab, _, g_ec, g_stu, _] = *u;
    let z_st = z[3];
    let x_st = x_st(x);
    let t_re = x[21];
    let t_ab = mtab::supply_temperature(&p.mt, &x_ma(x));
    let g_ch = g_ab + g_ec;
    let g_st = storage::signed_flow(&p.st, x_st[0], g_stu, g_ch, z_st);
    let (t_stc, t_sth) = storage::tank_temperatures(&p.st, &x_st);
    let t_hp = if z_st == 1 { t_re } else { t_sth };
    let g_sl = g_ch + g_st;
    let t_rec = network::return_temperature(g_ch, g_sl, g_st, t_re, t_hp);
    let t_ec = chiller::supply_temperature(x[14], t_rec);
    let t_slc = network::chillers_supply(g_ab, t_ab, g_ec, t_ec, t_rec);
    let t_cp = if z_st == 1 { t_stc } else { t_slc };
    let t_sl = network::building_supply(g_ab, t_ab, g_ec, t_ec, g_st, t_cp, t_re);
    let q_sl = g_sl * (t_re - t_sl) * C_W;
    Network {
        t_ab,
        g_st,
        t_stc,
        t_sth,
        t_hp,
        g_sl,
        t_rec,
        t_ec,
        t_slc,
        t_cp,
        t_sl,
        q_sl,
    }
}

/// The electric chiller's compressor at `(x, u, z)`.
pub(crate) fn compressor<T: Scalar>(
    p: &Params,
    x: &[T; NX],
    u: &[T; NU],
    z: &[i32; NZ],
) -> Compressor<T> {
    chiller::compressor(&p.ec, x[12], x[9], u[3], z[2])
}

/// The electric power balance (step 10 of the spec, paper eqs. 12 to 14) and the unit powers
/// it sums.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Power<T> {
    pub v_fc: T,
    pub p_fc: T,
    pub p_mt: T,
    pub v_ba: T,
    pub p_ba: T,
    pub cp: Compressor<T>,
    pub g_all: T,
    pub p_pmp: T,
    /// P_sl, kW.
    pub p_sl: T,
}

/// The power balance at `(x, u, z, w)` with the PV power `p_pv`.
pub(crate) fn power<T: Scalar>(
    p: &Params,
    x: &[T; NX],
    u: &[T; NU],
    z: &[i32; NZ],
    w: &[T; NW],
    p_pv: T,
) -> Power<T> {
    let [_, _, g_ab, _, g_ec, g_stu, _] = *u;
    let p_d = w[2];
    let (v_fc, p_fc) = sofc::power(&p.fc, &x_fc(x), z[0]);
    let p_mt = mtab::power(&p.mt, x[5], z[1]);
    let cp = compressor(p, x, u, z);
    let (v_ba, p_ba) = battery::power(&p.ba, &x_ba(x));
    let g_all = g_ab + g_ec + g_stu;
    let p_pmp = pump::power(&p.pump, g_all);
    let p_sl = p_pv + p_fc + p_mt + p_ba - cp.p_cp - p_pmp - p_d;
    Power {
        v_fc,
        p_fc,
        p_mt,
        v_ba,
        p_ba,
        cp,
        g_all,
        p_pmp,
        p_sl,
    }
}

/// d/dt of the SOFC's states.
pub(crate) fn fc_derivatives<T: Scalar>(p: &Params, x: &[T; NX], u: &[T; NU]) -> [T; 5] {
    sofc::derivatives(&p.fc, &x_fc(x), u[0])
}

/// d/dt of the MT and AB states.
pub(crate) fn ma_derivatives<T: Scalar>(
    p: &Params,
    x: &[T; NX],
    u: &[T; NU],
    net: &Network<T>,
) -> [T; 4] {
    mtab::derivatives(&p.mt, &x_ma(x), u[1], u[2], net.t_rec)
}

/// d/dt of the electric chiller's states under its compressor `cp`.
pub(crate) fn ec_derivatives<T: Scalar>(
    p: &Params,
    x: &[T; NX],
    u: &[T; NU],
    cp: &Compressor<T>,
    net: &Network<T>,
) -> [T; 6] {
    chiller::derivatives(&p.ec, &x_ec(x), cp, u[4], net.t_rec)
}

/// d/dt of the electric chiller's refrigerant and shell states x10..x14 under its compressor.
pub(crate) fn ec_refrigerant_derivatives<T: Scalar>(
    p: &Params,
    x: &[T; NX],
    cp: &Compressor<T>,
) -> [T; 5] {
    chiller::refrigerant_derivatives(&p.ec, &x_ec(x), cp)
}

/// d/dt of the electric chiller's evaporator water temperature x15.
pub(crate) fn ec_water_derivative<T: Scalar>(
    p: &Params,
    x: &[T; NX],
    u: &[T; NU],
    net: &Network<T>,
) -> T {
    chiller::water_derivative(&p.ec, &x_ec(x), u[4], net.t_rec)
}

/// The battery's applied reference and the derivatives of its states (`v_ba` from
/// [`battery::power`]).
pub(crate) fn ba_derivatives<T: Scalar>(
    p: &Params,
    x: &[T; NX],
    u: &[T; NU],
    v_ba: T,
) -> (T, [T; 3]) {
    let x_ba = x_ba(x);
    let p_bar_eff = battery::effective_reference(&p.ba, x_ba[1], u[6]);
    (
        p_bar_eff,
        battery::derivatives(&p.ba, &x_ba, p_bar_eff, v_ba),
    )
}

/// d/dt of the cold storage's states.
pub(crate) fn st_derivatives<T: Scalar>(p: &Params, net: &Network<T>) -> [T; 3] {
    storage::derivatives(&p.st, net.g_st, net.t_cp, net.t_hp)
}

/// d/dt of the fan coil's return temperature and the building's temperature.
pub(crate) fn bld_derivatives<T: Scalar>(
    p: &Params,
    x: &[T; NX],
    w: &[T; NW],
    net: &Network<T>,
) -> [T; 2] {
    building::derivatives(
        &p.bld, x[21], x[22], net.g_sl, net.t_sl, net.q_sl, w[0], w[3],
    )
}
