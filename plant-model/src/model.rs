//! The plant's vector field f and output map h (paper eq. 1), written once.
//!
//! [`evaluate`] runs the spec's evaluation order (section 3) and returns the state
//! derivatives, the controlled outputs and every unit-level quantity at once, for any
//! [`Scalar`]. Nothing here checks its inputs: [`crate::Plant`] validates before calling.

use crate::params::Params;
use crate::scalar::{k, Scalar};
use crate::units::C_W;
use crate::units::{battery, building, chiller, mtab, network, pump, pv, sofc, storage};
use crate::variables::{
    VarSpec, G_ALL_MAX, G_R_MAX, G_STU_MAX, P_BAR_MAX, P_BA_MAX, P_CP_MAX, P_FC_MAX, P_MT_RANGE,
    P_PMP_MAX, P_PV_MAX, Q_AB_MAX, Q_EC_MAX, Q_SL_MAX, Q_ST_MAX, T_MAX, T_MIN, U_FC_MAX,
    V_BA_RANGE, V_FC_MAX,
};
use crate::{NU, NW, NX, NY, NZ};

macro_rules! quantities {
    ($( $field:ident : $name:literal, $unit:literal, $desc:literal, $range:expr; )*) => {
        /// Unit-level quantities of the plant (the paper's Table 1 and more), for one evaluation.
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub struct Quantities<T> {
            $( #[doc = concat!($desc, ", ", $unit, ".")] pub $field: T, )*
        }

        /// Metadata of the [`Quantities`] fields, in field order.
        pub const QUANTITIES: [VarSpec; [$($name),*].len()] = [
            $( VarSpec::quantity($name, $unit, $desc, $range), )*
        ];

        impl<T: Copy> Quantities<T> {
            /// The values in the order of [`QUANTITIES`].
            pub fn values(&self) -> [T; [$($name),*].len()] {
                [ $( self.$field, )* ]
            }
        }
    };
}

quantities! {
    p_pv: "P_pv", "kW", "PV array power at the maximum power point (paper eq. 1)", [0.0, P_PV_MAX];
    p_fc: "P_fc", "kW", "FC electrical power (paper eq. 2)", [0.0, P_FC_MAX];
    v_fc: "V_fc", "V", "FC stack voltage", [0.0, V_FC_MAX];
    p_mt: "P_mt", "kW", "MT electrical power (paper eq. 3)", P_MT_RANGE;
    p_ba: "P_ba", "kW", "Battery power, positive when discharging (paper eq. 5)", [-P_BA_MAX, P_BA_MAX];
    v_ba: "V_ba", "V", "Battery bank voltage", V_BA_RANGE;
    p_cp: "P_cp", "kW", "EC compressor power (paper eq. 6)", [0.0, P_CP_MAX];
    p_pmp: "P_pmp", "kW", "Pump power (paper eq. 13)", [0.0, P_PMP_MAX];
    q_ab: "Q_ab", "kW", "AB cooling power", [-Q_AB_MAX, Q_AB_MAX];
    q_ec: "Q_ec", "kW", "EC cooling power", [-Q_EC_MAX, Q_EC_MAX];
    q_st: "Q_st", "kW", "CS cooling power, positive when discharging", [-Q_ST_MAX, Q_ST_MAX];
    q_sl: "Q_sl", "kW", "Cooling power supplied to the building", [-Q_SL_MAX, Q_SL_MAX];
    t_ab: "t_ab", "degC", "AB chilled water supply temperature (paper eq. 4)", [T_MIN, T_MAX];
    t_ec: "t_ec", "degC", "EC chilled water supply temperature (paper eq. 7)", [T_MIN, T_MAX];
    t_sl: "t_sl", "degC", "Supply water temperature to the building (paper eq. 9)", [T_MIN, T_MAX];
    t_cp: "t_cp", "degC", "Water temperature in the pipe to the cold tank", [T_MIN, T_MAX];
    t_hp: "t_hp", "degC", "Water temperature in the pipe to the hot tank", [T_MIN, T_MAX];
    t_rec: "t_rec", "degC", "Return water temperature on the chillers side (paper eq. 10)", [T_MIN, T_MAX];
    t_slc: "t_slc", "degC", "Chilled water temperature supplied by the chillers (paper eq. 11)", [T_MIN, T_MAX];
    t_stc: "t_stc", "degC", "Cold tank temperature", [T_MIN, T_MAX];
    t_sth: "t_sth", "degC", "Hot tank temperature", [T_MIN, T_MAX];
    g_st: "G_st", "kg/s", "Signed CS flow, positive when discharging (after plant guards)", [-G_STU_MAX, G_STU_MAX];
    g_sl: "G_sl", "kg/s", "Supply water flow to the building", [0.0, G_ALL_MAX];
    g_all: "G_all", "kg/s", "Circulated water flow (paper eq. 12)", [0.0, G_ALL_MAX];
    g_r: "G_r", "kg/s", "EC refrigerant mass flow", [0.0, G_R_MAX];
    eta_cp: "eta_cp", "1", "EC overall compressor efficiency", [0.0, 1.0];
    u_fc: "U_fc", "1", "FC fuel utilization 2 K_r I_f / G_H2", [0.0, U_FC_MAX];
    p_bar_eff: "P_bar_eff", "kW", "Battery power reference applied after the plant guard", [-P_BAR_MAX, P_BAR_MAX];
}

/// Number of unit-level quantities.
pub const NQ: usize = QUANTITIES.len();

/// One evaluation of the plant.
#[derive(Debug, Clone, Copy)]
pub struct Evaluation<T> {
    /// State derivatives dx/dtau = f(x, u, z, w), paper eq. (1a), units of each state per s.
    pub dx: [T; NX],
    /// Controlled outputs y = h(x, u, z, w) = [P_sl kW, t_br degC].
    pub y: [T; NY],
    /// Unit-level quantities.
    pub q: Quantities<T>,
}

fn slice<T: Copy, const N: usize>(x: &[T], from: usize) -> [T; N] {
    std::array::from_fn(|i| x[from + i])
}

/// Evaluates f and h in the order of the spec's section 3.
pub fn evaluate<T: Scalar>(
    p: &Params,
    x: &[T; NX],
    u: &[T; NU],
    z: &[i32; NZ],
    w: &[T; NW],
) -> Evaluation<T> {
    // 1. PV.
    let p_pv = pv::array_power(&p.pv, w[0], w[1]);
    evaluate_with_pv(p, x, u, z, w, p_pv)
}

/// [`evaluate`] with the PV power already known (it depends on t_a and S_ra only, so an
/// integrator holding w over a step computes its maximum power point once).
pub(crate) fn evaluate_with_pv<T: Scalar>(
    p: &Params,
    x: &[T; NX],
    u: &[T; NU],
    z: &[i32; NZ],
    w: &[T; NW],
    p_pv: T,
) -> Evaluation<T> {
    let [g_ff, g_fm, g_ab, n_ec, g_ec, g_stu, p_bar] = *u;
    let [z_fc, z_ma, z_ec, z_st] = *z;
    let [t_a, _, p_d, q_o] = *w;
    let x_fc: [T; 5] = slice(x, 0);
    let x_ma: [T; 4] = slice(x, 5);
    let x_ec: [T; 6] = slice(x, 9);
    let x_ba: [T; 3] = slice(x, 15);
    let x_st: [T; 3] = slice(x, 18);
    let t_re = x[21];
    let t_br = x[22];

    // 2. SOFC (1., the PV, is done by the caller).
    let d_fc = sofc::derivatives(&p.fc, &x_fc, g_ff);
    let (v_fc, p_fc) = sofc::power(&p.fc, &x_fc, z_fc);
    // 3. MT power and AB supply temperature.
    let p_mt = mtab::power(&p.mt, x_ma[0], z_ma);
    let t_ab = mtab::supply_temperature(&p.mt, &x_ma);
    // 4. Storage algebra and pipes.
    let g_ch = g_ab + g_ec;
    let g_st = storage::signed_flow(&p.st, x_st[0], g_stu, g_ch, z_st);
    let (t_stc, t_sth) = storage::tank_temperatures(&p.st, &x_st);
    let t_hp = if z_st == 1 { t_re } else { t_sth };
    let g_sl = g_ch + g_st;
    let t_rec = network::return_temperature(g_ch, g_sl, g_st, t_re, t_hp);
    let t_ec = chiller::supply_temperature(x_ec[5], t_rec);
    let t_slc = network::chillers_supply(g_ab, t_ab, g_ec, t_ec, t_rec);
    let t_cp = if z_st == 1 { t_stc } else { t_slc };
    let t_sl = network::building_supply(g_ab, t_ab, g_ec, t_ec, g_st, t_cp, t_re);
    let q_ab = g_ab * (t_rec - t_ab) * C_W;
    let q_ec = g_ec * (t_rec - t_ec) * C_W;
    let q_st = g_st * (t_hp - t_cp) * C_W;
    let q_sl = g_sl * (t_re - t_sl) * C_W;
    // 5. AB increments.
    let d_ma = mtab::derivatives(&p.mt, &x_ma, g_fm, g_ab, t_rec);
    // 6. Compressor and chiller.
    let cp = chiller::compressor(&p.ec, x_ec[3], x_ec[0], n_ec, z_ec);
    let d_ec = chiller::derivatives(&p.ec, &x_ec, &cp, g_ec, t_rec);
    // 7. Battery.
    let (v_ba, p_ba) = battery::power(&p.ba, &x_ba);
    let p_bar_eff = battery::effective_reference(&p.ba, x_ba[1], p_bar);
    let d_ba = battery::derivatives(&p.ba, &x_ba, p_bar_eff, v_ba);
    // 8. Storage.
    let d_st = storage::derivatives(&p.st, g_st, t_cp, t_hp);
    // 9. Fan coil and building.
    let d_bld = building::derivatives(&p.bld, t_re, t_br, g_sl, t_sl, q_sl, t_a, q_o);
    // 10. Pump and grid power (paper eqs. 12 to 14).
    let g_all = g_ab + g_ec + g_stu;
    let p_pmp = pump::power(&p.pump, g_all);
    let p_sl = p_pv + p_fc + p_mt + p_ba - cp.p_cp - p_pmp - p_d;

    let mut dx = [k::<T>(0.0); NX];
    dx[0..5].copy_from_slice(&d_fc);
    dx[5..9].copy_from_slice(&d_ma);
    dx[9..15].copy_from_slice(&d_ec);
    dx[15..18].copy_from_slice(&d_ba);
    dx[18..21].copy_from_slice(&d_st);
    dx[21..23].copy_from_slice(&d_bld);

    let u_fc = if x_fc[1].re().abs() > 1e-12 {
        x_fc[0] * (2.0 * p.fc.k_r()) / x_fc[1]
    } else {
        k(0.0)
    };
    Evaluation {
        dx,
        y: [p_sl, t_br],
        q: Quantities {
            p_pv,
            p_fc,
            v_fc,
            p_mt,
            p_ba,
            v_ba,
            p_cp: cp.p_cp,
            p_pmp,
            q_ab,
            q_ec,
            q_st,
            q_sl,
            t_ab,
            t_ec,
            t_sl,
            t_cp,
            t_hp,
            t_rec,
            t_slc,
            t_stc,
            t_sth,
            g_st,
            g_sl,
            g_all,
            g_r: cp.g_r,
            eta_cp: cp.eta_cp,
            u_fc,
            p_bar_eff,
        },
    }
}
