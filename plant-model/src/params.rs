//! All plant parameters in one serializable struct (spec sections 1 and 2).
//!
//! `Params::default()` is the calibrated plant: it reproduces the paper's Table 1 at the
//! nominal point and its Table 2 time constants. Sources are tagged on each field as in the
//! spec: [lit] literature, [paper], [T1]/[T2] calibrated to Table 1/2, [asm] assumption.

use serde::{Deserialize, Serialize};

use crate::units::{
    battery::BatteryParams, building::BuildingParams, chiller::ChillerParams, mtab::MtAbParams,
    pump::PumpParams, pv::PvParams, sofc::SofcParams, storage::StorageParams,
};

/// Specific heat capacity of water c_w, kJ/(kg K) [asm].
pub const C_W: f64 = 4.18;

/// The nominal operating point's free choices: inputs, disturbances and the integrating
/// states, whose equilibrium value is not fixed by f = 0 (spec section 1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NominalSettings {
    /// Nominal continuous inputs u0 = [G_ff, G_fm, G_ab, N_ec, G_ec, G_stu, P_bar] [T1].
    pub u: [f64; crate::NU],
    /// Nominal integer inputs z0 = [z_fc, z_ma, z_ec, z_st].
    pub z: [i32; crate::NZ],
    /// Nominal disturbances w0 = [t_a degC, S_ra W/m2, P_d kW, Q_o kW].
    pub w: [f64; crate::NW],
    /// Nominal battery state of charge [asm].
    pub c_soc: f64,
    /// Nominal cold-tank water fraction [asm].
    pub c_sot: f64,
    /// Nominal cold-tank temperature, degC (= t_sl at the nominal point).
    pub t_stc: f64,
    /// Nominal hot-tank temperature, degC (= t_re at the nominal point).
    pub t_sth: f64,
}

impl Default for NominalSettings {
    fn default() -> Self {
        Self {
            u: [
                1.508589574e-3,
                80.0 / (0.28 * 50_000.0),
                75.0 / (C_W * 5.0),
                2900.0,
                50.0 / (C_W * 5.0),
                0.0,
                0.0,
            ],
            z: [1, 1, 1, 1],
            w: [30.0, 995.2, 57.5, 65.0],
            c_soc: 0.5,
            c_sot: 0.5,
            t_stc: 7.0,
            t_sth: 12.0,
        }
    }
}

/// Every parameter of the plant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct Params {
    /// Photovoltaic array.
    pub pv: PvParams,
    /// Solid oxide fuel cell.
    pub fc: SofcParams,
    /// Microturbine and absorption chiller.
    pub mt: MtAbParams,
    /// Electric chiller.
    pub ec: ChillerParams,
    /// Battery bank.
    pub ba: BatteryParams,
    /// Cold water storage.
    pub st: StorageParams,
    /// Fan coil and building.
    pub bld: BuildingParams,
    /// Circulation pump.
    pub pump: PumpParams,
    /// The nominal operating point's free choices.
    pub nominal: NominalSettings,
}
