//! The disturbances' ranges, from the plant's variable table (`plant_model::variables`): the
//! FMU refuses a disturbance outside its physical range, so a scenario may only give day-ahead
//! values whose real-time curves, w^da (1 + delta) with |delta| <= `relative_bound`
//! ([`crate::generator`]), stay inside it. One source of truth: change the range in the
//! variable table and the scenario's bounds follow.

use plant_model::variables::DISTURBANCES;

use crate::error::{Result, ScenarioError};

/// The day-ahead range of disturbance `j` (the order of [`DISTURBANCES`]: t_a, S_ra, P_d, Q_o)
/// such that every real-time value with a relative deviation up to `relative_bound` (in
/// [0, 1)) lies in the physical range.
pub fn day_ahead_range(j: usize, relative_bound: f64) -> (f64, f64) {
    let spec = &DISTURBANCES[j];
    let b = relative_bound;
    // v (1 + delta), |delta| <= b: the extreme of a positive bound is v (1 + b), of a negative
    // one v (1 - b) when v > 0 (and the other way round below zero).
    let lo = spec.physical_min;
    let hi = spec.physical_max;
    let (f_lo, f_hi) = (
        if lo <= 0.0 { 1.0 + b } else { 1.0 - b },
        if hi >= 0.0 { 1.0 + b } else { 1.0 - b },
    );
    // A relative margin of 1e-9 inwards: the generator's interpolation and product round by a
    // few units in the last place, and the FMU refuses a value even that far outside.
    let inward = 1.0 - 1e-9;
    (lo / f_lo * inward, hi / f_hi * inward)
}

/// Checks that every value of the real-time curve of disturbance `j` lies in its physical
/// range (a scenario built in code, past [`crate::Scenario::parse`]'s checks, may not).
pub fn check_realized(j: usize, values: &[f64]) -> Result<()> {
    let spec = &DISTURBANCES[j];
    match values
        .iter()
        .enumerate()
        .find(|(_, v)| !spec.physically_possible(**v, 0.0))
    {
        None => Ok(()),
        Some((m, v)) => Err(ScenarioError::Request(format!(
            "the real-time {} of minute {m} is {v} {}, outside the FMU's physical range \
             [{}, {}] {}: lower the day-ahead values or generator.relative_bound",
            spec.name, spec.unit, spec.physical_min, spec.physical_max, spec.unit
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_extreme_day_ahead_values_realize_inside_the_physical_range() {
        for b in [0.0, 0.06, 0.5] {
            for (j, spec) in DISTURBANCES.iter().enumerate() {
                let (lo, hi) = day_ahead_range(j, b);
                assert!(lo < hi, "{}", spec.name);
                for v in [lo, hi] {
                    for delta in [-b, b] {
                        let w = v * (1.0 + delta);
                        assert!(spec.physically_possible(w, 0.0), "{} {w}", spec.name);
                    }
                }
                // Tight: just past the range, the extreme deviation leaves it.
                let w = hi * 1.001 * (1.0 + b);
                assert!(!spec.physically_possible(w, 0.0), "{} {w}", spec.name);
            }
        }
    }
}
