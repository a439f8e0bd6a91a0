//! The structural sparsity of the state derivatives: which states and inputs each `dx_i/dt`
//! may depend on, in any mode and on every branch of the equations.
//!
//! An MPC's sensitivities need `df/d[x; u]` at many points; knowing which entries can be
//! non-zero lets them be found by column compression (columns that share no row evaluated in
//! one direction), a third of the directions of the dense Jacobian on the whole plant. The
//! sets below follow the blocks of [`crate::blocks`] (what each block reads), written from the
//! network's algebra up; the test checks that every non-zero of the exact Jacobian lies inside
//! them at points in every mode and on both sides of the equations' branches.

use crate::index::{u, x};
use crate::{NU, NX};

/// Columns of `[x; u]` as indices `0..NX + NU` (inputs after the states).
const fn ui(i: usize) -> usize {
    NX + i
}

/// The return temperature to the chillers `t_rec` (the storage's signed flow, the hot pipe:
/// `t_re` with the storage on, the hot tank otherwise, and the chillers' flows).
const T_REC: [usize; 6] = [
    x::C_SOT,
    x::C_STH,
    x::T_RE,
    ui(u::G_AB),
    ui(u::G_EC),
    ui(u::G_STU),
];

/// What the building side of the network reads (`g_sl`, `t_sl`, `q_sl`, and the storage's
/// `t_cp`, `t_hp`): [`T_REC`], the absorption chiller's supply (`t_abf`, `t_abw`, `t_abt`), the
/// electric chiller's (`t_ewm` with `t_rec`) and the cold tank.
const NETWORK: [usize; 11] = [
    x::T_ABF,
    x::T_ABW,
    x::T_ABT,
    x::T_EWM,
    x::C_SOT,
    x::C_STC,
    x::C_STH,
    x::T_RE,
    ui(u::G_AB),
    ui(u::G_EC),
    ui(u::G_STU),
];

/// For each state `i`, the sorted columns of `[x; u]` (`0..NX` states, `NX..NX + NU` inputs)
/// that `dx_i/dt` may depend on: a superset of the non-zeros of `df/d[x; u]` at every point.
pub fn derivative_pattern() -> Vec<Vec<usize>> {
    let span = |r: std::ops::RangeInclusive<usize>| r.collect::<Vec<_>>();
    let mut rows = vec![Vec::new(); NX];
    let mut set = |states: std::ops::RangeInclusive<usize>, cols: Vec<usize>| {
        for i in states {
            rows[i].extend_from_slice(&cols);
        }
    };
    // The SOFC: its own states and its gas feed.
    set(
        x::I_F..=x::P_H2,
        [span(x::I_F..=x::P_H2), vec![ui(u::G_FF)]].concat(),
    );
    // The MT and AB: their states, gas and chilled-water flow, and the return temperature.
    set(
        x::P_MTF..=x::T_ABT,
        [
            span(x::P_MTF..=x::T_ABT),
            vec![ui(u::G_FM), ui(u::G_AB)],
            T_REC.to_vec(),
        ]
        .concat(),
    );
    // The electric chiller's refrigerant and shells: its states (the evaporator water's
    // included) and the compressor speed.
    set(
        x::T_C..=x::T_ES,
        [span(x::T_C..=x::T_EWM), vec![ui(u::N_EC)]].concat(),
    );
    // Its evaporator water: the chiller's states, its flow and the return temperature.
    set(
        x::T_EWM..=x::T_EWM,
        [span(x::T_C..=x::T_EWM), vec![ui(u::G_EC)], T_REC.to_vec()].concat(),
    );
    // The battery: its states and its power reference.
    set(
        x::V_CAP..=x::I_BA,
        [span(x::V_CAP..=x::I_BA), vec![ui(u::P_BAR)]].concat(),
    );
    // The cold storage: its signed flow and the pipes' temperatures.
    set(x::C_SOT..=x::C_STH, NETWORK.to_vec());
    // The fan coil and the building: their states and the building side of the network.
    set(
        x::T_RE..=x::T_BR,
        [span(x::T_RE..=x::T_BR), NETWORK.to_vec()].concat(),
    );
    for r in &mut rows {
        r.sort_unstable();
        r.dedup();
    }
    debug_assert!(rows.iter().flatten().all(|&c| c < NX + NU));
    rows
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::variables::INPUTS;
    use crate::{OperatingPoint, Plant};

    /// A small deterministic generator of numbers in [0, 1).
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// Every non-zero of the exact Jacobian lies inside the pattern: at points in every one of
    /// the 16 modes, states moved around the nominal point, the storage's state of charge near
    /// both guards and between, the inputs across their ranges, zero flows among them (the
    /// network's no-flow branches), the battery at its guards charging and discharging.
    #[test]
    fn every_non_zero_of_the_jacobian_is_in_the_pattern() {
        let plant = Plant::default();
        let op = plant.nominal().unwrap();
        let pattern = derivative_pattern();
        let mut rng = Lcg(20_210_715);
        let mut seen = vec![vec![false; NX + NU]; NX];
        let mut points = 0;
        for mode in 0..16 {
            let z: [i32; 4] = std::array::from_fn(|i| (mode >> i) & 1);
            for trial in 0..40 {
                let mut xs = op.x;
                for v in xs.iter_mut() {
                    *v = if *v == 0.0 {
                        0.2 * (rng.next() - 0.5)
                    } else {
                        *v * (0.8 + 0.4 * rng.next())
                    };
                }
                xs[x::C_SOC] = [0.05, 0.5, 0.95][trial % 3];
                xs[x::C_SOT] = [0.02, 0.3, 0.7, 0.98][trial % 4];
                let mut us = op.u;
                for (i, v) in us.iter_mut().enumerate() {
                    let (lo, hi) = (INPUTS[i].min, INPUTS[i].max);
                    *v = if trial % 7 == i {
                        0.0
                    } else if lo.is_finite() && hi.is_finite() {
                        lo + (hi - lo) * rng.next()
                    } else {
                        *v * (0.5 + rng.next())
                    };
                }
                let point = OperatingPoint {
                    x: xs,
                    u: us,
                    z,
                    w: op.w,
                };
                let j = plant.jacobians(&point);
                if j.a.iter().chain(j.b.iter()).any(|v| !v.is_finite()) {
                    continue;
                }
                points += 1;
                for (r, (cols, seen)) in pattern.iter().zip(&mut seen).enumerate() {
                    for (c, seen) in seen.iter_mut().enumerate() {
                        let v = if c < NX {
                            j.a[(r, c)]
                        } else {
                            j.b[(r, c - NX)]
                        };
                        if v != 0.0 {
                            *seen = true;
                            assert!(
                                cols.contains(&c),
                                "d f_{r} / d col {c} = {v} outside the pattern in mode {z:?}"
                            );
                        }
                    }
                }
            }
        }
        assert!(points > 500, "{points} points");
        // Every row was exercised, and the densest row has 12 columns (the compression's
        // least number of directions).
        assert!(seen.iter().all(|r| r.iter().any(|&b| b)));
        assert_eq!(pattern.iter().map(Vec::len).max(), Some(12));
    }
}
