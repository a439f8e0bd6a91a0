//! The communication points of a run: `t_k = t0 + k h`, never accumulated.

use crate::error::{Error, Result};

/// A uniform time grid `t_k = t0 + k·h` for communication points. Times are always computed
/// from `k`, never accumulated, so rounding does not drift (after 10⁶ steps of 0.1 s an
/// accumulated sum is off by about 1e-6 s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CommunicationGrid {
    /// Start time t0 (s).
    pub t0: f64,
    /// Step h (s), positive.
    pub h: f64,
}

impl CommunicationGrid {
    /// A grid from `t0` with step `h`.
    ///
    /// # Errors
    /// [`Error::InvalidValue`] if `h` is not positive and finite or `t0` is not finite.
    pub fn new(t0: f64, h: f64) -> Result<Self> {
        if !(h.is_finite() && h > 0.0 && t0.is_finite()) {
            return Err(Error::InvalidValue(format!(
                "communication grid needs finite t0 and h > 0 (t0 = {t0}, h = {h})"
            )));
        }
        Ok(Self { t0, h })
    }

    /// Communication point k: `t0 + k·h` (s).
    pub fn time(&self, k: u64) -> f64 {
        self.t0 + k as f64 * self.h
    }

    /// The step from point k: `(t_k, t_{k+1} - t_k)` (s), both computed from `k`.
    pub fn step(&self, k: u64) -> (f64, f64) {
        let t = self.time(k);
        (t, self.time(k + 1) - t)
    }

    /// The number of whole steps that fit in `[t0, t_end]`, with a relative tolerance of 1e-9
    /// step so that `0.3 / 0.1` counts as 3 steps.
    pub fn steps_until(&self, t_end: f64) -> u64 {
        let n = (t_end - self.t0) / self.h;
        if n <= 0.0 {
            0
        } else {
            (n + 1e-9).floor() as u64
        }
    }
}
