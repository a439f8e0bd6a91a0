//! The federation's clock: where in HELICS time each federate acts.
//!
//! HELICS time is seconds since the run's start t0. Sample k of the plant's 5 s grid is at
//! `k h`; inside it the coordination rounds of the DEMPC take sub-sample slots `delta` apart,
//! a documented equivalent of HELICS's iterative time requests that is deterministic and bounds
//! every round by one time grant:
//!
//! ```text
//!  k h            plant: measures, publishes the measurement (and the action applied before)
//!  k h + 1 delta  slow EMPC (only at slow samples, every 60 s: multi-rate): publishes its decision
//!  k h + 2 delta  fast agents: round 0 from the measurement, the slow decision and the
//!                 shifted previous plans; each publishes its trajectory
//!  k h + (2+c) delta   round c from the others' round c-1 trajectories
//!  k h + (3+c) delta   after the last round c: the first fast agent publishes the action
//!  k h + (c_max+3) delta  plant: reads the action, steps the FMU to (k+1) h
//! ```
//!
//! Every federate sets HELICS's uninterruptible flag, so each request is granted exactly.

use fmi_import::CommunicationGrid;

/// Errors of the clock's settings.
#[derive(Debug, thiserror::Error)]
#[error("clock: {0}")]
pub struct ClockError(pub String);

/// Slots of one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clock {
    /// Scenario time of HELICS time 0, s since 00:00.
    pub t0: f64,
    /// Communication step h, s.
    pub step: f64,
    /// Samples of the run (the plant's grid over the duration).
    pub samples: u64,
    /// Slot width inside a sample, s.
    pub delta: f64,
    /// Maximum coordination rounds per sample (`c_max`).
    pub c_max: u32,
}

/// The slot width: 10 ms (HELICS keeps time in nanoseconds).
pub const DELTA_S: f64 = 0.01;

impl Clock {
    /// The clock of a run from `t0` over `duration` s at step `step` with `c_max` rounds.
    pub fn new(t0: f64, duration: f64, step: f64, c_max: u32) -> Result<Self, ClockError> {
        let grid = CommunicationGrid::new(t0, step).map_err(|e| ClockError(e.to_string()))?;
        let samples = grid.steps_until(t0 + duration);
        let c = Self {
            t0,
            step,
            samples,
            delta: DELTA_S,
            c_max,
        };
        if c.action(0) >= step {
            return Err(ClockError(format!(
                "{c_max} rounds of {DELTA_S} s do not fit in a step of {step} s"
            )));
        }
        Ok(c)
    }

    /// Scenario time of sample k, s since 00:00 (as the master computes it: t0 + k h).
    pub fn time(&self, k: u64) -> f64 {
        self.t0 + k as f64 * self.step
    }

    /// The sample whose scenario time is `t`.
    pub fn sample_of(&self, t: f64) -> u64 {
        ((t - self.t0) / self.step).round().max(0.0) as u64
    }

    /// HELICS time of sample k (the plant's measurement).
    pub fn sample(&self, k: u64) -> f64 {
        k as f64 * self.step
    }

    /// HELICS time of the slow EMPC at sample k.
    pub fn slow(&self, k: u64) -> f64 {
        self.sample(k) + self.delta
    }

    /// HELICS time of round c at sample k (and of reading round c - 1).
    pub fn round(&self, k: u64, c: u32) -> f64 {
        self.sample(k) + f64::from(2 + c) * self.delta
    }

    /// HELICS time at which the aggregator reads the sites' offers (sent at time 0) and
    /// publishes its split (many sites: [`crate::grid`]).
    pub fn split(&self) -> f64 {
        0.2 * self.delta
    }

    /// HELICS time at which a site's plant reads its split, before sample 0's measurement.
    pub fn split_read(&self) -> f64 {
        0.4 * self.delta
    }

    /// HELICS time at which a site's plant sends its report: the end of the run.
    pub fn report(&self) -> f64 {
        self.sample(self.samples)
    }

    /// HELICS time at which the aggregator reads the sites' reports.
    pub fn fleet(&self) -> f64 {
        self.report() + self.delta
    }

    /// HELICS time at which the plant reads the action of sample k.
    pub fn action(&self, k: u64) -> f64 {
        self.sample(k) + f64::from(self.c_max + 3) * self.delta
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slots_are_ordered_inside_one_sample() {
        let c = Clock::new(13.0 * 3600.0, 3600.0, 5.0, 12).unwrap();
        assert_eq!(c.samples, 720);
        for k in [0, 1, 719] {
            let mut slots = vec![c.sample(k), c.slow(k)];
            if k == 0 {
                slots = vec![c.sample(0), c.split(), c.split_read(), c.slow(0)];
            }
            slots.extend((0..=c.c_max).map(|r| c.round(k, r)));
            slots.push(c.action(k));
            slots.push(c.sample(k + 1));
            assert!(slots.windows(2).all(|w| w[0] < w[1]), "{slots:?}");
        }
        assert_eq!(c.sample_of(c.time(123)), 123);
        assert!(c.action(719) < c.report() && c.report() < c.fleet());
        assert!(Clock::new(0.0, 60.0, 5.0, 1000).is_err());
    }
}
