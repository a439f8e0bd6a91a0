//! The plant's vector field f and output map h (paper eq. 1), written once.
//!
//! [`evaluate`] runs the spec's evaluation order (section 3) and returns the state
//! derivatives, the controlled outputs and every unit-level quantity at once, for any
//! [`Scalar`]. Nothing here checks its inputs: [`crate::Plant`] validates before calling.

use crate::blocks;
use crate::params::Params;
use crate::scalar::{k, Scalar};
use crate::units::{pv, C_W};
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
    let g_ab = u[2];
    let g_ec = u[4];
    // 2., 3. and 10.: the unit powers and the power balance (1., the PV, is done by the caller).
    let pw = blocks::power(p, x, u, z, w, p_pv);
    // 3. and 4.: the AB supply temperature, the storage algebra and the pipes.
    let net = blocks::network(p, x, u, z);
    let q_ab = g_ab * (net.t_rec - net.t_ab) * C_W;
    let q_ec = g_ec * (net.t_rec - net.t_ec) * C_W;
    let q_st = net.g_st * (net.t_hp - net.t_cp) * C_W;
    // 2., 5. to 9.: the units' state derivatives.
    let (p_bar_eff, d_ba) = blocks::ba_derivatives(p, x, u, pw.v_ba);
    let mut dx = [k::<T>(0.0); NX];
    dx[0..5].copy_from_slice(&blocks::fc_derivatives(p, x, u));
    dx[5..9].copy_from_slice(&blocks::ma_derivatives(p, x, u, &net));
    dx[9..15].copy_from_slice(&blocks::ec_derivatives(p, x, u, &pw.cp, &net));
    dx[15..18].copy_from_slice(&d_ba);
    dx[18..21].copy_from_slice(&blocks::st_derivatives(p, &net));
    dx[21..23].copy_from_slice(&blocks::bld_derivatives(p, x, w, &net));

    let x_fc = blocks::x_fc(x);
    let u_fc = if x_fc[1].re().abs() > 1e-12 {
        x_fc[0] * (2.0 * p.fc.k_r()) / x_fc[1]
    } else {
        k(0.0)
    };
    Evaluation {
        dx,
        y: [pw.p_sl, x[22]],
        q: Quantities {
            p_pv,
            p_fc: pw.p_fc,
            v_fc: pw.v_fc,
            p_mt: pw.p_mt,
            p_ba: pw.p_ba,
            v_ba: pw.v_ba,
            p_cp: pw.cp.p_cp,
            p_pmp: pw.p_pmp,
            q_ab,
            q_ec,
            q_st,
            q_sl: net.q_sl,
            t_ab: net.t_ab,
            t_ec: net.t_ec,
            t_sl: net.t_sl,
            t_cp: net.t_cp,
            t_hp: net.t_hp,
            t_rec: net.t_rec,
            t_slc: net.t_slc,
            t_stc: net.t_stc,
            t_sth: net.t_sth,
            g_st: net.g_st,
            g_sl: net.g_sl,
            g_all: pw.g_all,
            g_r: pw.cp.g_r,
            eta_cp: pw.cp.eta_cp,
            u_fc,
            p_bar_eff,
        },
    }
}
