//! Start, stop and communication step of a run, resolved as FMPy's `simulate_fmu` does.

use super::options::SimulationOptions;
use crate::error::{Error, Result};
use crate::model_description::ModelDescription;

/// FMPy's `auto_interval(t)`: a round interval giving 500 to 1000 steps over `t` seconds.
pub fn auto_interval(t: f64) -> f64 {
    let mut h = 10f64.powf(t.log10().round_ties_even() - 3.0);
    let n_samples = t / h;
    if n_samples >= 2500.0 {
        h *= 5.0;
    } else if n_samples >= 2000.0 {
        h *= 4.0;
    } else if n_samples >= 1000.0 {
        h *= 2.0;
    } else if n_samples <= 200.0 {
        h /= 5.0;
    } else if n_samples <= 250.0 {
        h /= 4.0;
    } else if n_samples <= 500.0 {
        h /= 2.0;
    }
    h
}

/// The resolved time settings of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeGrid {
    /// Start time (s).
    pub start_time: f64,
    /// Stop time (s).
    pub stop_time: f64,
    /// Communication step / output interval (s).
    pub output_interval: f64,
}

impl TimeGrid {
    /// Resolves start, stop and interval as `simulate_fmu` does.
    ///
    /// # Errors
    /// [`Error::InvalidValue`] for a non-finite time, stop before start or interval ≤ 0.
    pub fn resolve(md: &ModelDescription, options: &SimulationOptions) -> Result<Self> {
        let de = &md.default_experiment;
        let start_time = options.start_time.or(de.start_time).unwrap_or(0.0);
        let stop_time = options
            .stop_time
            .or(de.stop_time)
            .unwrap_or(start_time + 1.0);
        if !(start_time.is_finite() && stop_time.is_finite() && stop_time >= start_time) {
            return Err(Error::InvalidValue(format!(
                "need finite start <= stop (start {start_time}, stop {stop_time})"
            )));
        }
        let output_interval = match (options.output_interval, de.step_size) {
            (Some(h), _) => h,
            (None, Some(mut h)) => {
                while h > 0.0 && (stop_time - start_time) / h > 1000.0 {
                    h *= 2.0;
                }
                h
            }
            (None, None) => auto_interval(stop_time - start_time),
        };
        if !(output_interval.is_finite() && output_interval > 0.0) {
            return Err(Error::InvalidValue(format!(
                "the output interval must be positive (got {output_interval})"
            )));
        }
        Ok(Self {
            start_time,
            stop_time,
            output_interval,
        })
    }

    /// Number of regular communication points after the start.
    pub fn regular_steps(&self) -> u64 {
        ((self.stop_time - self.start_time) / self.output_interval).ceil() as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auto_interval_matches_fmpy() {
        // Values printed by fmpy.util.auto_interval (fmpy 0.3.32).
        for (t, h) in [
            (1.0, 0.002),
            (2.0, 0.004),
            (3.0, 0.005),
            (5.0, 0.005),
            (10.0, 0.02),
            (0.5, 0.0005),
            (7200.0, 10.0),
            (86400.0, 100.0),
        ] {
            assert!(
                (auto_interval(t) - h).abs() < 1e-15 * h.max(1.0),
                "{t}: {}",
                auto_interval(t)
            );
        }
    }
}
