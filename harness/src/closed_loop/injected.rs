//! A test fixture: a controller whose calls fail inside a chosen time window, as a solver that
//! fails every call would (`ies run --inject-controller-failure FROM..TO`). Never on by
//! default; the real controller is still called at every point (its internal state advances
//! as in a run where its solver failed) and its answer is thrown away inside the window.

use std::str::FromStr;

use controllers::closed_loop::{Action, ControlError, Controller, Decision, Measurement};

/// The window `[from, to)` of simulation time, s since 00:00, in which every call fails.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FailureWindow {
    /// First failing time, s.
    pub from_s: f64,
    /// End of the window (excluded), s.
    pub to_s: f64,
}

impl FailureWindow {
    /// Whether a call at `t` fails.
    pub fn contains(&self, t: f64) -> bool {
        t >= self.from_s && t < self.to_s
    }
}

impl FromStr for FailureWindow {
    type Err = String;

    /// `FROM..TO` in seconds since 00:00, finite, FROM < TO.
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("{s:?} is not a window FROM..TO in seconds with FROM < TO");
        let (a, b) = s.split_once("..").ok_or_else(bad)?;
        let num = |x: &str| x.trim().parse::<f64>().ok().filter(|v| v.is_finite());
        match (num(a), num(b)) {
            (Some(from_s), Some(to_s)) if from_s < to_s => Ok(Self { from_s, to_s }),
            _ => Err(bad()),
        }
    }
}

/// `inner` with every call inside `window` failed.
pub struct FailingController {
    inner: Box<dyn Controller>,
    window: FailureWindow,
}

impl FailingController {
    /// Wraps `inner`.
    pub fn new(inner: Box<dyn Controller>, window: FailureWindow) -> Self {
        Self { inner, window }
    }
}

impl Controller for FailingController {
    fn name(&self) -> &str {
        self.inner.name()
    }

    fn act(&mut self, m: &Measurement) -> Result<(Action, Decision), ControlError> {
        let answer = self.inner.act(m)?;
        if self.window.contains(m.t) {
            return Err(ControlError::Failed {
                controller: self.inner.name().to_string(),
                message: format!(
                    "injected solver failure at t = {} s (--inject-controller-failure {}..{})",
                    m.t, self.window.from_s, self.window.to_s
                ),
            });
        }
        Ok(answer)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn windows_parse_or_are_refused() {
        let w: FailureWindow = "600..660".parse().unwrap();
        assert_eq!(
            w,
            FailureWindow {
                from_s: 600.0,
                to_s: 660.0
            }
        );
        assert!(w.contains(600.0) && w.contains(655.0) && !w.contains(660.0));
        for bad in ["600", "660..600", "5..5", "a..b", "0..inf"] {
            assert!(bad.parse::<FailureWindow>().is_err(), "{bad}");
        }
    }
}
