//! Piecewise curves over one day, sampled hourly (day-ahead) or per minute (real time).
//!
//! Time `t` is in seconds from the start of the scenario day (00:00 local standard time).
//! Every curve is periodic with the day, so `t` outside `[0, 86 400)` wraps around: the
//! controller's prediction horizons may look past midnight.

use serde::{Deserialize, Serialize};

/// Seconds in one day.
pub const DAY_S: f64 = 86_400.0;
/// Hours in the day-ahead horizon.
pub const HOURS: usize = 24;
/// Minutes in one day (the real-time resolution).
pub const MINUTES: usize = 1440;

/// How a curve is read between its samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Interp {
    /// Zero-order hold: sample `i` holds over its whole step `[i h, (i + 1) h)`.
    Hold,
    /// Linear between the step midpoints `(i + 1/2) h`, periodic over the day.
    Linear,
}

/// A day sampled on a uniform grid of `step_s` seconds (24 hourly or 1440 minute values).
///
/// Sample `i` describes the step `[i step_s, (i + 1) step_s)`: it is the step's value for a
/// hold reading, and the value at the step's midpoint for a linear reading.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Curve {
    step_s: f64,
    values: Vec<f64>,
}

impl Curve {
    /// A curve of `values` with steps of `step_s` seconds. `values.len() * step_s` must be one
    /// day; this is guaranteed by the two constructors below.
    fn new(step_s: f64, values: Vec<f64>) -> Self {
        Self { step_s, values }
    }

    /// 24 hourly values.
    pub fn hourly(values: [f64; HOURS]) -> Self {
        Self::new(3600.0, values.to_vec())
    }

    /// 1440 one-minute values. Returns `None` when `values` does not have 1440 entries.
    pub fn per_minute(values: Vec<f64>) -> Option<Self> {
        (values.len() == MINUTES).then(|| Self::new(60.0, values))
    }

    /// Step length in s.
    pub fn step_s(&self) -> f64 {
        self.step_s
    }

    /// The samples.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Index of the step that contains `t` (s), after wrapping `t` into the day.
    pub fn index(&self, t: f64) -> usize {
        let n = self.values.len();
        let k = (wrap(t) / self.step_s).floor();
        // `wrap` gives [0, DAY_S); the guard keeps rounding at the very end of the day inside.
        (k as usize).min(n - 1)
    }

    /// The value at `t` (s), read as `interp` says.
    pub fn at(&self, t: f64, interp: Interp) -> f64 {
        match interp {
            Interp::Hold => self.values[self.index(t)],
            Interp::Linear => {
                let n = self.values.len();
                let s = wrap(t) / self.step_s - 0.5;
                let k = s.floor();
                let frac = s - k;
                let i0 = (k as i64).rem_euclid(n as i64) as usize;
                let i1 = (i0 + 1) % n;
                self.values[i0] * (1.0 - frac) + self.values[i1] * frac
            }
        }
    }

    /// Smallest and largest sample.
    pub fn range(&self) -> (f64, f64) {
        self.values
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            })
    }

    /// Mean of the samples.
    pub fn mean(&self) -> f64 {
        self.values.iter().sum::<f64>() / self.values.len() as f64
    }
}

/// `t` (s) wrapped into `[0, DAY_S)`.
pub fn wrap(t: f64) -> f64 {
    let r = t.rem_euclid(DAY_S);
    if r >= DAY_S {
        0.0
    } else {
        r
    }
}

/// The hour (0..24) that contains `t` (s).
pub fn hour_of(t: f64) -> usize {
    ((wrap(t) / 3600.0).floor() as usize).min(HOURS - 1)
}

/// The minute (0..1440) that contains `t` (s).
pub fn minute_of(t: f64) -> usize {
    ((wrap(t) / 60.0).floor() as usize).min(MINUTES - 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp() -> Curve {
        let mut v = [0.0; HOURS];
        for (i, x) in v.iter_mut().enumerate() {
            *x = i as f64;
        }
        Curve::hourly(v)
    }

    #[test]
    fn hold_reads_the_step_that_contains_t() {
        let c = ramp();
        assert_eq!(c.at(0.0, Interp::Hold), 0.0);
        assert_eq!(c.at(3599.9, Interp::Hold), 0.0);
        assert_eq!(c.at(3600.0, Interp::Hold), 1.0);
        assert_eq!(c.at(86_399.0, Interp::Hold), 23.0);
        assert_eq!(
            c.at(86_400.0 + 7200.0, Interp::Hold),
            2.0,
            "wraps into the next day"
        );
        assert_eq!(
            c.at(-1.0, Interp::Hold),
            23.0,
            "wraps back into the previous day"
        );
    }

    #[test]
    fn linear_passes_through_midpoints_and_wraps() {
        let c = ramp();
        assert!((c.at(1800.0, Interp::Linear) - 0.0).abs() < 1e-12);
        assert!((c.at(5400.0, Interp::Linear) - 1.0).abs() < 1e-12);
        assert!((c.at(3600.0, Interp::Linear) - 0.5).abs() < 1e-12);
        // Between 23:30 (23) and 00:30 of the next day (0): midnight is halfway.
        assert!((c.at(0.0, Interp::Linear) - 11.5).abs() < 1e-12);
        assert!((c.at(86_400.0, Interp::Linear) - 11.5).abs() < 1e-12);
    }

    #[test]
    fn minute_curves_need_1440_values() {
        assert!(Curve::per_minute(vec![0.0; 1439]).is_none());
        let c = Curve::per_minute((0..MINUTES).map(|m| m as f64).collect()).unwrap();
        assert_eq!(c.at(60.0 * 313.0 + 5.0, Interp::Hold), 313.0);
        assert_eq!(minute_of(18_780.0), 313);
        assert_eq!(hour_of(18_780.0), 5);
    }
}
