//! The z-gating of the plant's inputs (eq. 11f, 13d): a unit that is off has its inputs at zero.

use plant_model::index::{u, z};
use plant_model::variables::INPUTS;
use plant_model::{NU, NZ};

/// Which mode gates each input: G_ff by z_fc, G_fm and G_ab by z_ma, N_ec and G_ec by z_ec.
/// The cold storage's flow and the battery's power have no on/off switch (`z_st` selects
/// charging or discharging, not whether the storage runs).
const GATE: [Option<usize>; NU] = {
    let mut g = [None; NU];
    g[u::G_FF] = Some(z::Z_FC);
    g[u::G_FM] = Some(z::Z_MA);
    g[u::G_AB] = Some(z::Z_MA);
    g[u::N_EC] = Some(z::Z_EC);
    g[u::G_EC] = Some(z::Z_EC);
    g
};

/// Input bounds `z_r u_min <= u <= z_r u_max` (eq. 11f) of the plant's inputs under modes `z`,
/// as `[min, max]` per input: the variable table's bounds when the gating unit is on, zero when
/// it is off. The one gating table of every controller.
pub fn input_bounds(z: &[i32; NZ]) -> [[f64; 2]; NU] {
    std::array::from_fn(|i| {
        let on = GATE[i].is_none_or(|g| z[g] != 0);
        if on {
            [INPUTS[i].min, INPUTS[i].max]
        } else {
            [0.0, 0.0]
        }
    })
}

/// [`input_bounds`] as lower and upper vectors.
pub fn gated_bounds(z: &[i32; NZ]) -> ([f64; NU], [f64; NU]) {
    let b = input_bounds(z);
    (b.map(|r| r[0]), b.map(|r| r[1]))
}

/// The range `u_max - u_min` of plant input `i` in the variable table (the unit of the
/// controllers' rate limits and input weights).
pub fn input_range(i: usize) -> f64 {
    INPUTS[i].max - INPUTS[i].min
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_off_unit_has_its_inputs_at_zero() {
        let all_on = input_bounds(&[1, 1, 1, 1]);
        for (i, b) in all_on.iter().enumerate() {
            assert_eq!(*b, [INPUTS[i].min, INPUTS[i].max]);
        }
        // Fuel cell off: only G_ff is pinned; microturbine off: G_fm and G_ab.
        let b = input_bounds(&[0, 1, 1, 1]);
        assert_eq!(b[u::G_FF], [0.0, 0.0]);
        assert_eq!(b[u::G_FM], all_on[u::G_FM]);
        let b = input_bounds(&[1, 0, 0, 0]);
        for i in [u::G_FM, u::G_AB, u::N_EC, u::G_EC] {
            assert_eq!(b[i], [0.0, 0.0]);
        }
        // The storage and the battery have no switch.
        assert_eq!(b[u::G_STU], all_on[u::G_STU]);
        assert_eq!(b[u::P_BAR], all_on[u::P_BAR]);
        let (lo, hi) = gated_bounds(&[1, 0, 0, 0]);
        assert_eq!((lo[u::P_BAR], hi[u::P_BAR]), (INPUTS[6].min, INPUTS[6].max));
    }
}
