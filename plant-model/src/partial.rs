//! Evaluations of part of the plant: the state derivatives of some units only, or the grid
//! power alone.
//!
//! A prediction model of a subsystem needs the derivatives of its own states and, for its
//! objective, `P_sl`; the whole [`crate::model::evaluate`] computes every unit, the network
//! and the unit quantities besides. In the dual numbers of an MPC's sensitivities that is most
//! of the cost. These evaluations run only the blocks ([`crate::blocks`]) that what is asked
//! for depends on, and give the very numbers of the whole evaluation (bit for bit).

use crate::blocks;
use crate::params::Params;
use crate::scalar::{k, Scalar};
use crate::{NU, NW, NX, NZ};

/// A set of the plant's units, by the states they own: which state derivatives
/// [`derivatives_of`] computes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Units {
    /// The SOFC, x1..x5.
    pub fc: bool,
    /// The MT and AB, x6..x9.
    pub ma: bool,
    /// The electric chiller's refrigerant side and shells, x10..x14 (with its compressor).
    pub ec: bool,
    /// The electric chiller's evaporator water, x15.
    pub ec_water: bool,
    /// The battery, x16..x18.
    pub ba: bool,
    /// The cold storage, x19..x21.
    pub st: bool,
    /// The fan coil and the building, x22 and x23.
    pub bld: bool,
}

impl Units {
    /// Every unit: [`derivatives_of`] gives the whole `f`.
    pub const ALL: Units = Units {
        fc: true,
        ma: true,
        ec: true,
        ec_water: true,
        ba: true,
        st: true,
        bld: true,
    };

    /// The units that own the states `states` (0-based plant indices; indices from `NX` on are
    /// ignored).
    pub fn owning(states: &[usize]) -> Units {
        let mut set = Units::default();
        for &i in states {
            match i {
                0..=4 => set.fc = true,
                5..=8 => set.ma = true,
                9..=13 => set.ec = true,
                14 => set.ec_water = true,
                15..=17 => set.ba = true,
                18..=20 => set.st = true,
                21..=22 => set.bld = true,
                _ => {}
            }
        }
        set
    }

    fn needs_network(&self) -> bool {
        self.ma || self.ec_water || self.st || self.bld
    }
}

/// The state derivatives `f(x, u, z, w)` of the states of `units`; the other entries are zero.
/// Each computed entry equals [`crate::model::evaluate`]'s.
pub fn derivatives_of<T: Scalar>(
    p: &Params,
    x: &[T; NX],
    u: &[T; NU],
    z: &[i32; NZ],
    w: &[T; NW],
    units: Units,
) -> [T; NX] {
    let mut dx = [k::<T>(0.0); NX];
    let net = units.needs_network().then(|| blocks::network(p, x, u, z));
    if units.fc {
        dx[0..5].copy_from_slice(&blocks::fc_derivatives(p, x, u));
    }
    if let (true, Some(net)) = (units.ma, &net) {
        dx[5..9].copy_from_slice(&blocks::ma_derivatives(p, x, u, net));
    }
    if units.ec {
        let cp = blocks::compressor(p, x, u, z);
        dx[9..14].copy_from_slice(&blocks::ec_refrigerant_derivatives(p, x, &cp));
    }
    if let (true, Some(net)) = (units.ec_water, &net) {
        dx[14] = blocks::ec_water_derivative(p, x, u, net);
    }
    if units.ba {
        let (v_ba, _) = crate::units::battery::power(&p.ba, &blocks::x_ba(x));
        dx[15..18].copy_from_slice(&blocks::ba_derivatives(p, x, u, v_ba).1);
    }
    if let (true, Some(net)) = (units.st, &net) {
        dx[18..21].copy_from_slice(&blocks::st_derivatives(p, net));
    }
    if let (true, Some(net)) = (units.bld, &net) {
        dx[21..23].copy_from_slice(&blocks::bld_derivatives(p, x, w, net));
    }
    dx
}

/// The grid power `P_sl` (kW, the first output of `h`) with the PV power `p_pv`: the unit
/// powers and the pump only. Equals [`crate::model::evaluate`]'s `y[0]`.
pub fn grid_power<T: Scalar>(
    p: &Params,
    x: &[T; NX],
    u: &[T; NU],
    z: &[i32; NZ],
    w: &[T; NW],
    p_pv: T,
) -> T {
    blocks::power(p, x, u, z, w, p_pv).p_sl
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::evaluate;
    use crate::{OperatingPoint, Plant};
    use num_dual::DualSVec64;

    /// Points around the nominal one: the storage on and off, the battery charging and
    /// discharging, every state and input moved.
    fn points() -> Vec<OperatingPoint> {
        let op = Plant::default().nominal().unwrap();
        let mut out = Vec::new();
        for (case, z_st) in [(0, 0), (1, 1), (2, 0)] {
            let mut x = op.x;
            let mut u = op.u;
            let mut z = op.z;
            z[3] = z_st;
            for (i, v) in x.iter_mut().enumerate() {
                *v *= 1.0 + 0.002 * ((i + case) % 5) as f64;
            }
            u[5] = 0.2 + 0.1 * case as f64;
            u[6] = [5.0, -4.0, 0.5][case];
            out.push(OperatingPoint { x, u, z, w: op.w });
        }
        out
    }

    #[test]
    fn every_unit_set_gives_the_whole_evaluations_numbers() {
        let plant = Plant::default();
        let p = &plant.params;
        let sets = [
            Units::ALL,
            Units::owning(&[0, 1, 2, 3, 4, 15, 17]),
            Units::owning(&[5, 6, 7, 8, 14, 21]),
            Units::owning(&[9, 10, 11, 12, 13]),
            Units::owning(&[18, 19, 20, 22]),
            Units::owning(&[14]),
        ];
        for OperatingPoint { x, u, z, w } in points() {
            // Dual numbers seeded on a few states and inputs of every unit.
            let seed = [0, 3, 5, 9, 12, 14, 16, 18, 21, NX, NX + 3, NX + 6];
            let d = |v: f64, i: usize| {
                let a = DualSVec64::<12>::from_re(v);
                match seed.iter().position(|&s| s == i) {
                    Some(j) => a.derivative(j),
                    None => a,
                }
            };
            let xd: [DualSVec64<12>; NX] = std::array::from_fn(|i| d(x[i], i));
            let ud: [DualSVec64<12>; NU] = std::array::from_fn(|i| d(u[i], NX + i));
            let wd = w.map(DualSVec64::<12>::from);
            let p_pv = plant.pv_power(&w);
            let whole = evaluate(p, &xd, &ud, &z, &wd);
            for set in sets {
                let part = derivatives_of(p, &xd, &ud, &z, &wd, set);
                for (i, (got, want)) in part.iter().zip(&whole.dx).enumerate() {
                    if owns(set, i) {
                        assert_eq!(got.re, want.re, "x{}", i + 1);
                        assert_eq!(got.eps, want.eps, "x{}", i + 1);
                    } else {
                        assert_eq!(got.re, 0.0);
                    }
                }
            }
            let pw = grid_power(p, &xd, &ud, &z, &wd, DualSVec64::from(p_pv));
            let ev = plant.evaluate_at(&xd, &ud, &z, &w);
            assert_eq!(pw.re, ev.y[0].re);
            assert_eq!(pw.eps, ev.y[0].eps);
            // And in plain numbers through the plant's methods.
            let f = plant.derivatives_of(&x, &u, &z, &w, Units::ALL);
            assert_eq!(f, plant.evaluate_at(&x, &u, &z, &w).dx);
            let y0: f64 = plant.grid_power(&x, &u, &z, &w, p_pv);
            assert_eq!(y0, plant.evaluate_at(&x, &u, &z, &w).y[0]);
        }
    }

    /// Whether `set` has the unit of state `i`.
    fn owns(set: Units, i: usize) -> bool {
        let own = Units::owning(&[i]);
        (own.fc && set.fc)
            || (own.ma && set.ma)
            || (own.ec && set.ec)
            || (own.ec_water && set.ec_water)
            || (own.ba && set.ba)
            || (own.st && set.st)
            || (own.bld && set.bld)
    }

    #[test]
    fn units_own_their_states() {
        assert_eq!(Units::owning(&(0..NX).collect::<Vec<_>>()), Units::ALL);
        let fc_ba = Units::owning(&[0, 4, 16]);
        assert!(fc_ba.fc && fc_ba.ba && !fc_ba.needs_network());
        assert!(Units::owning(&[22]).needs_network());
        // The chiller's refrigerant side needs its compressor, not the network; its
        // evaporator water the network's return temperature.
        assert!(!Units::owning(&[9, 10, 11, 12, 13]).needs_network());
        assert!(Units::owning(&[14]).needs_network());
        assert_eq!(Units::owning(&[NX]), Units::default());
    }
}
