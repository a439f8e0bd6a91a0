//! What a controller predicts the disturbances w and the regulation factor xi from.
//!
//! A real controller has the day-ahead forecast and what it measures now. [`Predictor`] in
//! [`Preview::Forecast`] mode predicts from exactly that, with the conditional mean of the
//! real-time generator ([`crate::generator`]) given the current measurement:
//!
//! ```text
//! w_j(t) = w_j^da(t) * (1 + e_j phi^(m(t) - m(now))),   e_j = w_j(now) / w_j^da(now) - 1
//! xi(t)  = xi(now)                 while t is in the hold block of now (the request in force)
//!        = c xi_shape(hour of t)   after it (the day-ahead factor)
//! ```
//!
//! with `w^da` read as the generator reads it (linear between hourly midpoints, at the minute's
//! midpoint), `m(t)` the minute of `t` and `phi = exp(-1 / tau_c)` the generator's own minute
//! correlation: the measured relative deviation decays as the AR(1) process's expectation
//! does, and the next grid request, drawn independently of the present one, is expected at the
//! day-ahead factor. The forecaster holds the scenario only, never a realization, so it cannot
//! read the realized future.
//!
//! [`Preview::Perfect`] keeps the study's earlier behaviour for comparison: the realized
//! 1-minute curve of w over the horizon (perfect preview) and the measured xi held.

use std::str::FromStr;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::curve::{minute_of, Interp};
use crate::error::ScenarioError;
use crate::generator::Realization;
use crate::spec::{DayAhead, Scenario};

/// Where the controllers' predictions of w and xi come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Preview {
    /// The day-ahead forecast corrected by the current measurement (what a real controller
    /// has).
    Forecast,
    /// The realized curve of w (perfect preview) and the measured xi held over the horizon.
    Perfect,
}

impl Preview {
    /// `"forecast"` or `"perfect"`.
    pub fn name(self) -> &'static str {
        match self {
            Preview::Forecast => "forecast",
            Preview::Perfect => "perfect",
        }
    }
}

impl std::fmt::Display for Preview {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Preview {
    type Err = ScenarioError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "forecast" => Ok(Preview::Forecast),
            "perfect" => Ok(Preview::Perfect),
            _ => Err(ScenarioError::Request(format!(
                "unknown preview {s:?} (expected forecast or perfect)"
            ))),
        }
    }
}

/// What the controller measures now: the time, the disturbances and the grid's factor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Now {
    /// Time since 00:00, s.
    pub t: f64,
    /// Measured w = [t_a, S_ra, P_d, Q_o].
    pub w: [f64; 4],
    /// Measured xi.
    pub xi: f64,
}

/// The source of the controllers' predictions of w and xi over their horizons.
#[derive(Debug, Clone)]
pub struct Predictor {
    source: Source,
}

#[derive(Debug, Clone)]
enum Source {
    Forecast(Forecaster),
    Perfect(Arc<Realization>),
}

/// The day-ahead forecast and the generator's statistics, nothing realized.
#[derive(Debug, Clone)]
struct Forecaster {
    day_ahead: DayAhead,
    capacity: f64,
    /// Minute-to-minute correlation of the relative deviations.
    phi: f64,
    /// Minutes one grid request is held.
    xi_hold_min: usize,
}

impl Predictor {
    /// Predictions from the day-ahead forecast of `scenario` for capacity `capacity`,
    /// corrected by the measurement.
    pub fn forecast(scenario: &Scenario, capacity: f64) -> Self {
        let g = &scenario.generator;
        let phi = if g.correlation_min > 0.0 {
            (-1.0 / g.correlation_min).exp()
        } else {
            0.0
        };
        Self {
            source: Source::Forecast(Forecaster {
                day_ahead: scenario.day_ahead.clone(),
                capacity,
                phi,
                xi_hold_min: g.xi_hold_min.max(1),
            }),
        }
    }

    /// Perfect preview of w from `realization`, the measured xi held.
    pub fn perfect(realization: Arc<Realization>) -> Self {
        Self {
            source: Source::Perfect(realization),
        }
    }

    /// The predictor of `preview` for `realization` of `scenario`.
    pub fn new(preview: Preview, scenario: &Scenario, realization: Arc<Realization>) -> Self {
        match preview {
            Preview::Forecast => Self::forecast(scenario, realization.capacity),
            Preview::Perfect => Self::perfect(realization),
        }
    }

    /// Which preview this is.
    pub fn preview(&self) -> Preview {
        match self.source {
            Source::Forecast(_) => Preview::Forecast,
            Source::Perfect(_) => Preview::Perfect,
        }
    }

    /// The predicted w at `t` (s, `t >= now.t`) given the measurement `now`.
    pub fn disturbance(&self, now: &Now, t: f64) -> [f64; 4] {
        match &self.source {
            Source::Perfect(r) => r.disturbance(t),
            Source::Forecast(f) => {
                let decay = f.phi.powf(minutes_between(now.t, t));
                let base_now = f.base(now.t);
                let base_t = f.base(t);
                std::array::from_fn(|j| {
                    let e = if base_now[j].abs() > 1e-9 {
                        now.w[j] / base_now[j] - 1.0
                    } else {
                        0.0
                    };
                    base_t[j] * (1.0 + e * decay)
                })
            }
        }
    }

    /// The predicted xi at `t` (s, `t >= now.t`) given the measurement `now`.
    pub fn xi(&self, now: &Now, t: f64) -> f64 {
        match &self.source {
            Source::Perfect(_) => now.xi,
            Source::Forecast(f) => {
                let hold = f.xi_hold_min as f64;
                let block = |s: f64| (s / 60.0 / hold).floor();
                if block(t) == block(now.t) {
                    now.xi
                } else {
                    f.day_ahead.xi(f.capacity, t)
                }
            }
        }
    }
}

impl Forecaster {
    /// The generator's base value of w for the minute that contains `t`.
    fn base(&self, t: f64) -> [f64; 4] {
        let mid = 60.0 * minute_of(t) as f64 + 30.0;
        self.day_ahead.disturbance_with(mid, Interp::Linear)
    }
}

/// Whole minutes from the minute of `from` to the minute of `to` (s, not wrapped; 0 for `to`
/// before `from`).
fn minutes_between(from: f64, to: f64) -> f64 {
    ((to / 60.0).floor() - (from / 60.0).floor()).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generator::realize;

    fn day() -> Scenario {
        Scenario::default_day().unwrap()
    }

    fn now_of(r: &Realization, t: f64) -> Now {
        Now {
            t,
            w: r.disturbance(t),
            xi: r.xi(t),
        }
    }

    #[test]
    fn forecast_starts_at_the_measurement_and_decays_to_the_day_ahead_curve() {
        let s = day();
        let r = realize(&s, 0.25, 7).unwrap();
        let p = Predictor::forecast(&s, 0.25);
        let t0 = 13.0 * 3600.0 + 125.0;
        let now = now_of(&r, t0);
        // Within the measured minute the prediction is the measurement.
        let w0 = p.disturbance(&now, t0 + 20.0);
        for (p, m) in w0.iter().zip(&now.w) {
            assert!((p - m).abs() < 1e-9 * m.abs().max(1.0));
        }
        // The deviation decays with the correlation time: after 10 min by exp(-1).
        let da = |t: f64| {
            s.day_ahead
                .disturbance_with(60.0 * minute_of(t) as f64 + 30.0, Interp::Linear)
        };
        let e0 = now.w[2] / da(t0)[2] - 1.0;
        let t1 = t0 + 600.0;
        let e1 = p.disturbance(&now, t1)[2] / da(t1)[2] - 1.0;
        assert!(e0.abs() > 1e-4, "the seed's P_d deviates at 13:02");
        assert!((e1 - e0 * (-1.0f64).exp()).abs() < 1e-12, "{e0} {e1}");
        // Hours later the forecast is the day-ahead curve.
        let t2 = t0 + 5.0 * 3600.0;
        let w2 = p.disturbance(&now, t2);
        for (p, d) in w2.iter().zip(&da(t2)) {
            assert!((p - d).abs() < 1e-9 * d.abs().max(1.0));
        }
    }

    #[test]
    fn xi_is_the_request_in_force_then_the_day_ahead_factor() {
        let s = day();
        let r = realize(&s, 0.25, 7).unwrap();
        let p = Predictor::forecast(&s, 0.25);
        let t0 = 5.0 * 3600.0 + 13.0 * 60.0 + 5.0;
        let now = now_of(&r, t0);
        assert_eq!(p.xi(&now, t0 + 50.0), now.xi);
        assert_eq!(p.xi(&now, t0 + 60.0), s.day_ahead.xi(0.25, t0 + 60.0));
        assert_eq!(p.xi(&now, t0 + 3600.0), s.day_ahead.xi(0.25, t0 + 3600.0));
        // Perfect preview: the realized w, the measured xi held.
        let q = Predictor::perfect(Arc::new(r.clone()));
        assert_eq!(q.disturbance(&now, t0 + 300.0), r.disturbance(t0 + 300.0));
        assert_eq!(q.xi(&now, t0 + 300.0), now.xi);
        assert_eq!(q.preview(), Preview::Perfect);
        assert_eq!(p.preview(), Preview::Forecast);
    }

    #[test]
    fn forecast_error_is_smaller_than_the_day_ahead_error_over_a_short_horizon() {
        // The measurement correction must help where it should: one minute ahead, over a day.
        let s = day();
        let r = realize(&s, 0.25, 11).unwrap();
        let p = Predictor::forecast(&s, 0.25);
        let (mut corrected, mut plain) = (0.0, 0.0);
        for m in 0..1439 {
            let t = 60.0 * m as f64;
            let now = now_of(&r, t);
            let truth = r.disturbance(t + 60.0)[3];
            corrected += (p.disturbance(&now, t + 60.0)[3] - truth).powi(2);
            let da = s.day_ahead.disturbance_with(t + 90.0, Interp::Linear)[3];
            plain += (da - truth).powi(2);
        }
        assert!(corrected < 0.3 * plain, "{corrected} vs {plain}");
    }

    #[test]
    fn preview_names_parse() {
        assert_eq!("perfect".parse::<Preview>().unwrap(), Preview::Perfect);
        assert_eq!(" Forecast".parse::<Preview>().unwrap(), Preview::Forecast);
        assert!("oracle".parse::<Preview>().is_err());
        assert_eq!(Preview::Forecast.to_string(), "forecast");
    }
}
