//! The stage parameters `p` of the controllers' problems, packed and unpacked in one place.
//!
//! Every stage's parameters start with the plant's vectors ([`HeldPlant`]); the models read
//! the variables they do not decide from there. A [`PlantSubsystem`](super::PlantSubsystem)
//! stage continues with the PV power of the stage's disturbances and then its objective's
//! data; the slow EMPC's stage (no PV power: its model evaluates the plant itself) continues
//! with its objective's data at once.
//!
//! | slice | content |
//! |---|---|
//! | `p[P_X..P_X + NX]` | full state vector (other subsystems' states, held slow states) |
//! | `p[P_U..P_U + NU]` | full continuous input vector |
//! | `p[P_Z..P_Z + NZ]` | integer inputs as `0.0` / `1.0` |
//! | `p[P_W..P_W + NW]` | disturbances `t_a, S_ra, P_d, Q_o` |
//! | `p[P_PV]` | PV power at the maximum power point under those disturbances, kW (eq. 1) |
//! | `p[P_EXTRA..]` | objective data |
//!
//! The objective data, one struct per kind of problem, each with its `pack` and `unpack`:
//! [`PowerData`] (the fast agents, eq. 12), [`EconomicData`] (the whole-plant economic
//! problems: the supervisory upper layer, eq. 5, and P1's slow EMPC, eq. 10) and
//! [`TrackingData`] (the supervisory lower trackers). Nothing else indexes a stage's
//! parameters.

use plant_model::index::w::P_D;
use plant_model::{NU, NW, NX, NZ};

/// Offset of the full state vector in the stage parameters.
pub const P_X: usize = 0;
/// Offset of the full continuous input vector.
pub const P_U: usize = NX;
/// Offset of the integer inputs.
pub const P_Z: usize = NX + NU;
/// Offset of the disturbances.
pub const P_W: usize = NX + NU + NZ;
/// Offset of the PV power (a function of the disturbances) in a subsystem's stage.
pub const P_PV: usize = NX + NU + NZ + NW;
/// Offset of the objective data in a subsystem's stage.
pub const P_EXTRA: usize = P_PV + 1;
/// Length of the plant vectors at the head of every stage.
pub const HELD_LEN: usize = P_W + NW;

/// The plant vectors at the head of a stage's parameters, read in place.
#[derive(Debug, Clone, Copy)]
pub struct HeldPlant<'a> {
    p: &'a [f64],
}

impl<'a> HeldPlant<'a> {
    /// The plant vectors of the stage parameters `p` (at least [`HELD_LEN`] long).
    pub fn of(p: &'a [f64]) -> Self {
        Self { p }
    }

    /// Appends `x`, `u`, `z` (as `0.0` / `1.0`) and `w` to `out`.
    pub fn pack(x: &[f64; NX], u: &[f64; NU], z: &[i32; NZ], w: &[f64; NW], out: &mut Vec<f64>) {
        out.extend_from_slice(x);
        out.extend_from_slice(u);
        out.extend(z.iter().map(|&v| f64::from(v)));
        out.extend_from_slice(w);
    }

    /// The full state vector.
    pub fn x(&self) -> &'a [f64] {
        &self.p[P_X..P_X + NX]
    }
    /// The full continuous input vector.
    pub fn u(&self) -> &'a [f64] {
        &self.p[P_U..P_U + NU]
    }
    /// The integer inputs.
    pub fn z(&self) -> [i32; NZ] {
        std::array::from_fn(|i| i32::from(self.p[P_Z + i] >= 0.5))
    }
    /// The disturbances.
    pub fn w(&self) -> [f64; NW] {
        std::array::from_fn(|i| self.p[P_W + i])
    }
    /// The microgrid's demand `P_d` (the third disturbance), kW.
    pub fn p_d(&self) -> f64 {
        self.p[P_W + P_D]
    }
    /// The full state vector as an array.
    pub fn x_array(&self) -> [f64; NX] {
        std::array::from_fn(|i| self.p[P_X + i])
    }
    /// The full continuous input vector as an array.
    pub fn u_array(&self) -> [f64; NU] {
        std::array::from_fn(|i| self.p[P_U + i])
    }
}

/// Prices and instruction of one stage: the money terms of eq. (5) that every economic
/// objective reads (eqs. 5, 10, 12).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PowerStage {
    /// Power instruction `(1 + xi) y_e^b`, kW.
    pub p_target: f64,
    /// Wholesale electricity price `p_se`, CAD/MWh.
    pub p_se: f64,
    /// Microgrid electricity price `p_mg`, CAD/MWh.
    pub p_mg: f64,
    /// Fine for missing the instruction `p_pn`, CAD/MWh (per kW of deviation squared).
    pub p_pn: f64,
    /// Natural gas price `p_f`, CAD/kg.
    pub p_f: f64,
    /// Compensation `p_cm xi_as y_e^b`, CAD/h.
    pub c_cm: f64,
}

impl PowerStage {
    /// Number of parameters of a packed stage.
    pub const LEN: usize = 6;

    /// The packed stage: `[p_target, p_se, p_mg, p_pn, p_f, c_cm]`.
    pub fn money(&self) -> [f64; Self::LEN] {
        [
            self.p_target,
            self.p_se,
            self.p_mg,
            self.p_pn,
            self.p_f,
            self.c_cm,
        ]
    }

    /// The stage packed at the head of `e`.
    pub fn unpack(e: &[f64]) -> Self {
        Self {
            p_target: e[0],
            p_se: e[1],
            p_mg: e[2],
            p_pn: e[3],
            p_f: e[4],
            c_cm: e[5],
        }
    }
}

/// Objective data of a fast agent's stage (eq. 12): prices and instruction, then the
/// references of the agent's own states and inputs (eq. 12c).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PowerData<'a> {
    /// Prices and instruction.
    pub stage: PowerStage,
    /// `x_ref`, one per subsystem state.
    pub x_ref: &'a [f64],
    /// `u_ref`, one per subsystem input.
    pub u_ref: &'a [f64],
}

impl<'a> PowerData<'a> {
    /// Number of parameters for a subsystem of `nx` states and `nu` inputs.
    pub fn len(nx: usize, nu: usize) -> usize {
        PowerStage::LEN + nx + nu
    }

    /// The packed data.
    pub fn pack(&self) -> Vec<f64> {
        let mut e = Vec::with_capacity(Self::len(self.x_ref.len(), self.u_ref.len()));
        e.extend_from_slice(&self.stage.money());
        e.extend_from_slice(self.x_ref);
        e.extend_from_slice(self.u_ref);
        e
    }

    /// The data packed in `e` for a subsystem of `nx` states (the rest are the inputs').
    pub fn unpack(e: &'a [f64], nx: usize) -> Self {
        let refs = &e[PowerStage::LEN..];
        Self {
            stage: PowerStage::unpack(e),
            x_ref: &refs[..nx],
            u_ref: &refs[nx..],
        }
    }
}

/// Objective data of a whole-plant economic stage (the supervisory upper layer, eq. 5, and
/// P1's slow EMPC, eq. 10): prices and instruction, the day-ahead storage references `C_soc^d`,
/// `C_sot^d` (eq. 10d) and the day-ahead inputs `u^d`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EconomicData {
    /// Prices and instruction.
    pub stage: PowerStage,
    /// Battery state-of-charge reference `C_soc^d`.
    pub soc_ref: f64,
    /// Cold-storage reference `C_sot^d`.
    pub sot_ref: f64,
    /// Day-ahead inputs `u^d`.
    pub u_day: [f64; NU],
}

impl EconomicData {
    /// Number of parameters of the packed data.
    pub const LEN: usize = PowerStage::LEN + 2 + NU;

    /// The packed data.
    pub fn pack(&self) -> [f64; Self::LEN] {
        const REFS: usize = PowerStage::LEN;
        let mut e = [0.0; Self::LEN];
        e[..REFS].copy_from_slice(&self.stage.money());
        e[REFS] = self.soc_ref;
        e[REFS + 1] = self.sot_ref;
        e[REFS + 2..].copy_from_slice(&self.u_day);
        e
    }

    /// The data packed at the head of `e`.
    pub fn unpack(e: &[f64]) -> Self {
        let refs = &e[PowerStage::LEN..];
        Self {
            stage: PowerStage::unpack(e),
            soc_ref: refs[0],
            sot_ref: refs[1],
            u_day: std::array::from_fn(|i| refs[2 + i]),
        }
    }

    /// The storage references `[C_soc^d, C_sot^d]`.
    pub fn storage_refs(&self) -> [f64; 2] {
        [self.soc_ref, self.sot_ref]
    }
}

/// Objective data of a tracking stage (the supervisory lower MPCs): the references of the
/// subsystem's own states and inputs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingData<'a> {
    /// `x_ref`, one per subsystem state.
    pub x_ref: &'a [f64],
    /// `u_ref`, one per subsystem input.
    pub u_ref: &'a [f64],
}

impl<'a> TrackingData<'a> {
    /// The packed data.
    pub fn pack(&self) -> Vec<f64> {
        let mut e = Vec::with_capacity(self.x_ref.len() + self.u_ref.len());
        e.extend_from_slice(self.x_ref);
        e.extend_from_slice(self.u_ref);
        e
    }

    /// The data packed in `e` for a subsystem of `nx` states (the rest are the inputs').
    pub fn unpack(e: &'a [f64], nx: usize) -> Self {
        Self {
            x_ref: &e[..nx],
            u_ref: &e[nx..],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stage() -> PowerStage {
        PowerStage {
            p_target: 500.0,
            p_se: 20.0,
            p_mg: 80.0,
            p_pn: 30.0,
            p_f: 0.2,
            c_cm: 1.5,
        }
    }

    #[test]
    fn every_kind_of_data_unpacks_to_what_was_packed() {
        let (x_ref, u_ref) = ([1.0, 2.0, 3.0], [4.0, 5.0]);
        let power = PowerData {
            stage: stage(),
            x_ref: &x_ref,
            u_ref: &u_ref,
        };
        let packed = power.pack();
        assert_eq!(packed.len(), PowerData::len(3, 2));
        assert_eq!(PowerData::unpack(&packed, 3), power);

        let economic = EconomicData {
            stage: stage(),
            soc_ref: 0.6,
            sot_ref: 0.4,
            u_day: std::array::from_fn(|i| i as f64 + 0.5),
        };
        assert_eq!(EconomicData::unpack(&economic.pack()), economic);

        let tracking = TrackingData {
            x_ref: &x_ref,
            u_ref: &u_ref,
        };
        assert_eq!(TrackingData::unpack(&tracking.pack(), 3), tracking);
    }

    #[test]
    fn the_plant_vectors_read_back_in_place() {
        let x: [f64; NX] = std::array::from_fn(|i| i as f64);
        let u: [f64; NU] = std::array::from_fn(|i| 100.0 + i as f64);
        let z = [1, 0, 1, 1];
        let w = [25.0, 800.0, 350.0, 40.0];
        let mut p = Vec::new();
        HeldPlant::pack(&x, &u, &z, &w, &mut p);
        assert_eq!(p.len(), HELD_LEN);
        let held = HeldPlant::of(&p);
        assert_eq!(held.x(), x);
        assert_eq!(held.u(), u);
        assert_eq!(held.x_array(), x);
        assert_eq!(held.u_array(), u);
        assert_eq!(held.z(), z);
        assert_eq!(held.w(), w);
        assert_eq!(held.p_d(), 350.0);
    }
}
