//! All plant parameters in one serializable struct (spec sections 1 and 2).
//!
//! `Params::default()` is the calibrated plant: it reproduces the paper's Table 1 at the
//! nominal point and its Table 2 time constants. Sources are tagged on each field as in the
//! spec: [lit] literature, [paper], [T1]/[T2] calibrated to Table 1/2, [asm] assumption.

use serde::{Deserialize, Serialize};

use crate::index::x;
use crate::variables::{DISTURBANCES, INPUTS, INTEGER_INPUTS, STATES, T_MAX, T_MIN};
use crate::{ModelError, VarSpec};

use crate::units::{
    battery::BatteryParams, building::BuildingParams, chiller::ChillerParams, mtab::MtAbParams,
    pump::PumpParams, pv::PvParams, sofc::SofcParams, storage::StorageParams,
};

/// Specific heat capacity of water c_w, kJ/(kg K): [`crate::units::C_W`], also here beside the
/// parameters that use it.
pub use crate::units::C_W;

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

impl NominalSettings {
    /// Checks every setting against the variable table: the inputs and disturbances inside
    /// their physical ranges (the ranges the FMU accepts), the modes 0 or 1, the state of
    /// charge and the cold-tank fraction inside their physical ranges, the tank temperatures
    /// inside the temperatures the model represents. [`crate::Plant::nominal`] solves only
    /// settings that pass.
    ///
    /// # Errors
    /// [`ModelError::Setting`] for the first value outside its range (NaN included),
    /// [`ModelError::InvalidMode`] for a mode that is not 0 or 1.
    pub fn validate(&self) -> Result<(), ModelError> {
        let within = |spec: &VarSpec, value: f64| {
            in_range(spec.name, value, spec.physical_min, spec.physical_max)
        };
        for (spec, &value) in INPUTS.iter().zip(&self.u) {
            within(spec, value)?;
        }
        for (spec, &value) in DISTURBANCES.iter().zip(&self.w) {
            within(spec, value)?;
        }
        for (spec, &value) in INTEGER_INPUTS.iter().zip(&self.z) {
            if value != 0 && value != 1 {
                return Err(ModelError::InvalidMode {
                    name: spec.name,
                    value,
                });
            }
        }
        within(&STATES[x::C_SOC], self.c_soc)?;
        within(&STATES[x::C_SOT], self.c_sot)?;
        in_range("t_stc", self.t_stc, T_MIN, T_MAX)?;
        in_range("t_sth", self.t_sth, T_MIN, T_MAX)
    }
}

/// `value` inside `[min, max]` (so not NaN), else [`ModelError::Setting`].
fn in_range(name: &'static str, value: f64, min: f64, max: f64) -> Result<(), ModelError> {
    if (min..=max).contains(&value) {
        Ok(())
    } else {
        Err(ModelError::Setting {
            name,
            value,
            min,
            max,
        })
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::index::u;

    #[test]
    fn the_default_settings_are_valid_and_each_kind_of_bad_one_is_named() {
        assert_eq!(NominalSettings::default().validate(), Ok(()));
        let bad = |change: fn(&mut NominalSettings)| {
            let mut s = NominalSettings::default();
            change(&mut s);
            s.validate().unwrap_err()
        };
        let name = |e: ModelError| match e {
            ModelError::Setting { name, .. } | ModelError::InvalidMode { name, .. } => name,
            other => panic!("{other}"),
        };
        assert_eq!(name(bad(|s| s.u[u::G_AB] = -1.0)), INPUTS[u::G_AB].name);
        assert_eq!(name(bad(|s| s.u[0] = f64::NAN)), INPUTS[0].name);
        assert_eq!(name(bad(|s| s.w[2] = -5.0)), DISTURBANCES[2].name);
        assert_eq!(name(bad(|s| s.z[1] = 2)), INTEGER_INPUTS[1].name);
        assert_eq!(name(bad(|s| s.c_soc = 1.5)), "C_soc");
        assert_eq!(name(bad(|s| s.c_sot = -0.1)), "C_sot");
        assert_eq!(name(bad(|s| s.t_sth = 400.0)), "t_sth");
        assert!(bad(|s| s.t_stc = f64::INFINITY)
            .to_string()
            .contains("t_stc = inf is outside"));
    }
}
