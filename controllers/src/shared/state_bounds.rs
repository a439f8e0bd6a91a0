//! The soft state bounds of every controller's problems (eq. 11h of the slow EMPC, 13f of the
//! fast EMPCs, and the same bounds in the upper and lower layers of P2 to P4): the variable
//! table's bounds (C_soc 0.2-0.9, C_sot 0.1-0.9, t_e >= 0.5 degC, ...), penalized with
//! [`super::SLACK_WEIGHT`] per unit of violation.

use mpc::StateBound;
use plant_model::variables::STATES;

/// Soft bounds on the plant states that the variable table bounds, except `skip`, indexed by
/// plant state.
pub fn bounded_states(skip: &[usize]) -> Vec<StateBound> {
    STATES
        .iter()
        .enumerate()
        .filter(|(i, v)| !skip.contains(i) && (v.min.is_finite() || v.max.is_finite()))
        .map(|(index, v)| StateBound {
            index,
            min: v.min,
            max: v.max,
        })
        .collect()
}

/// [`bounded_states`] of the plant states `states` (except `skip`), re-indexed into a problem
/// whose state vector is `states`.
pub fn own_state_bounds(states: &[usize], skip: &[usize]) -> Vec<StateBound> {
    bounded_states(skip)
        .into_iter()
        .filter_map(|mut b| {
            states.iter().position(|&i| i == b.index).map(|j| {
                b.index = j;
                b
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use plant_model::index::x;

    #[test]
    fn bounds_are_re_indexed_into_the_subsystem() {
        let all = bounded_states(&[]);
        let soc = all.iter().find(|b| b.index == x::C_SOC).unwrap();
        assert_eq!((soc.min, soc.max), (0.2, 0.9));
        // A subsystem of C_sot and C_soc, in that order: C_sot is its state 0, C_soc its state
        // 1 (the bounds come in plant order).
        let own = own_state_bounds(&[x::C_SOT, x::C_SOC], &[]);
        assert_eq!(own.len(), 2);
        assert_eq!((own[0].index, own[0].min, own[0].max), (1, 0.2, 0.9));
        assert_eq!((own[1].index, own[1].min, own[1].max), (0, 0.1, 0.9));
        assert!(own_state_bounds(&[x::C_SOC], &[x::C_SOC]).is_empty());
    }
}
