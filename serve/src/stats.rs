//! Timings of the server's `/advance` calls, for the benchmark: the whole request inside the
//! server beside the emulator's step and the baseline controller it contains.

use std::sync::Mutex;

use crate::testcase::StepTimes;

/// Timings kept at most (the oldest are dropped past this).
const KEEP: usize = 200_000;

/// One `/advance` as the server saw it.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct AdvanceTiming {
    /// From the request's body read to its reply built, s (locking, validation, the step,
    /// the reply's JSON).
    pub handler_s: f64,
    /// What the test case reported of it.
    pub step: StepTimes,
}

/// The server's timings.
#[derive(Debug, Default)]
pub struct Stats {
    advances: Mutex<Vec<AdvanceTiming>>,
}

impl Stats {
    /// Records one `/advance`.
    pub fn record(&self, t: AdvanceTiming) {
        let mut v = self.advances.lock().unwrap_or_else(|p| p.into_inner());
        if v.len() >= KEEP {
            v.drain(..KEEP / 2);
        }
        v.push(t);
    }

    /// Takes the timings recorded so far (the record starts afresh).
    pub fn take(&self) -> Vec<AdvanceTiming> {
        std::mem::take(&mut *self.advances.lock().unwrap_or_else(|p| p.into_inner()))
    }
}
