//! Adaptive integration of the plant in `f64` (for the FMU's `fmi2DoStep` and for tests).
//!
//! Dormand–Prince 5(4) with an embedded error estimate and PI-free standard step control
//! (Hairer, Norsett & Wanner, *Solving ODEs I*, section II.4). The plant's fastest eigenvalue is
//! about -1.32 1/s, so the explicit method is stable at steps of about 2.5 s, and its accuracy,
//! not stability, sets the step. Inputs are held constant over a call (zero-order hold, as at
//! FMI communication points).

use crate::error::ModelError;
use crate::plant::Plant;
use crate::{NU, NW, NX, NZ};

// Dormand–Prince 5(4) tableau (the plant is autonomous, so the nodes c_i are not needed).
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
// Error coefficients: b - b_hat.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

/// Most steps (accepted plus rejected) one [`Integrator::integrate`] call may take; then it
/// fails with [`ModelError::TooManySteps`]. Stability holds the plant's steps to about 2.5 s
/// (fastest eigenvalue -1.32 1/s), so an hour takes about 1500 steps; a call that needs this
/// many is stuck (a collapsing step size), and the limit keeps it to well under a second.
pub const MAX_STEPS_PER_CALL: u64 = 20_000;

/// Largest step size an integrator accepts, s (the plant's slowest time constants are hours,
/// its fastest about a second).
pub const MAX_STEP: f64 = 60.0;

/// Smallest `min_step` an integrator accepts, s: a step below it cannot make progress against
/// the rounding of any time the FMU reaches.
pub const MIN_STEP_FLOOR: f64 = 1e-12;

/// Counters of one or more integration calls.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// Accepted steps.
    pub accepted: u64,
    /// Rejected steps.
    pub rejected: u64,
    /// Right-hand-side evaluations.
    pub evaluations: u64,
}

/// Tolerances and step-size memory of the integrator.
///
/// The step-size memory (`step_hint`) is part of the integrator's state: an FMU that saves and
/// restores its state must save it too, so that a restored run repeats itself exactly.
#[derive(Debug, Clone, PartialEq)]
pub struct Integrator {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance per state, in the state's unit.
    pub atol: [f64; NX],
    /// Largest step, s.
    pub max_step: f64,
    /// Smallest step before giving up, s.
    pub min_step: f64,
    /// The step size the next call starts with, s.
    pub step_hint: f64,
    /// Counters since construction.
    pub stats: Stats,
}

impl Integrator {
    /// An integrator with relative tolerance `rtol` and absolute tolerances `rtol` times the
    /// typical magnitude of each state at the plant's nominal point.
    pub fn for_plant(plant: &Plant, rtol: f64) -> Result<Self, ModelError> {
        if !(rtol > 0.0 && rtol < 1.0) {
            return Err(ModelError::InvalidArgument(format!(
                "relative tolerance must be in (0, 1), got {rtol}"
            )));
        }
        let op = plant.nominal()?;
        let typical = plant.typical_magnitudes(&op);
        Ok(Self {
            rtol,
            atol: std::array::from_fn(|i| rtol * typical[i]),
            max_step: MAX_STEP,
            min_step: 1e-9,
            step_hint: 0.5,
            stats: Stats::default(),
        })
    }

    /// Checks the settings and the step-size memory: `rtol` in (0, 1), every `atol` finite and
    /// positive, [`MIN_STEP_FLOOR`] <= `min_step` <= `max_step` <= [`MAX_STEP`] and `step_hint`
    /// finite and positive. [`Self::integrate`] refuses to run otherwise, so that no setting
    /// (restored from an FMU state, say) can make it loop without progress.
    pub fn check(&self) -> Result<(), ModelError> {
        let bad = |what: String| Err(ModelError::InvalidArgument(what));
        if !(self.rtol > 0.0 && self.rtol < 1.0) {
            return bad(format!(
                "relative tolerance must be in (0, 1), got {}",
                self.rtol
            ));
        }
        if let Some(i) = self.atol.iter().position(|a| !(a.is_finite() && *a > 0.0)) {
            return bad(format!(
                "absolute tolerance of {} must be finite and positive, got {}",
                crate::variables::STATES[i].name,
                self.atol[i]
            ));
        }
        let ordered = MIN_STEP_FLOOR <= self.min_step
            && self.min_step <= self.max_step
            && self.max_step <= MAX_STEP;
        if !ordered {
            return bad(format!(
                "step limits must satisfy {MIN_STEP_FLOOR:e} <= min_step <= max_step <= {MAX_STEP} s, got min_step = {:e} s, max_step = {} s",
                self.min_step, self.max_step
            ));
        }
        if !(self.step_hint.is_finite() && self.step_hint > 0.0) {
            return bad(format!(
                "step-size memory must be finite and positive, got {}",
                self.step_hint
            ));
        }
        Ok(())
    }

    /// Integrates x from `t0` to `t1` with inputs held constant; on error `x` is unchanged.
    ///
    /// Fails (never loops) when the settings do not pass [`Self::check`], when the step size
    /// falls below `min_step` or no longer advances the time, and after
    /// [`MAX_STEPS_PER_CALL`] steps.
    pub fn integrate(
        &mut self,
        plant: &Plant,
        x: &mut [f64; NX],
        u: &[f64; NU],
        z: &[i32; NZ],
        w: &[f64; NW],
        t0: f64,
        t1: f64,
    ) -> Result<Stats, ModelError> {
        if !(t0.is_finite() && t1.is_finite() && t1 >= t0) {
            return Err(ModelError::InvalidArgument(format!(
                "integration interval [{t0}, {t1}] is not a finite forward interval"
            )));
        }
        self.check()?;
        plant.validate(x, u, z, w)?;
        let mut stats = Stats::default();
        let p = &plant.params;
        let p_pv = crate::units::pv::array_power(&p.pv, w[0], w[1]);
        let rhs = |x: &[f64; NX], stats: &mut Stats| -> Option<[f64; NX]> {
            stats.evaluations += 1;
            let c_sot = x[18];
            if !(c_sot > 0.0 && c_sot < 1.0) {
                return None;
            }
            let dx = crate::model::evaluate_with_pv(p, x, u, z, w, p_pv).dx;
            dx.iter().all(|v| v.is_finite()).then_some(dx)
        };
        let mut t = t0;
        let mut y = *x;
        let Some(mut k1) = rhs(&y, &mut stats) else {
            return Err(ModelError::NonFiniteResult {
                name: "state derivative",
            });
        };
        let mut h = self.step_hint.clamp(self.min_step, self.max_step);
        let span = t1 - t0;
        while t1 - t > 1e-12 * span.max(1.0) {
            if stats.accepted + stats.rejected >= MAX_STEPS_PER_CALL {
                self.add(stats);
                return Err(ModelError::TooManySteps {
                    limit: MAX_STEPS_PER_CALL,
                    from: t0,
                    to: t1,
                    time: t,
                });
            }
            if h < self.min_step || t + h <= t {
                self.add(stats);
                return Err(ModelError::StepSizeTooSmall { time: t, step: h });
            }
            let last = t + h >= t1;
            if last {
                h = t1 - t;
            }
            let trial = self.dopri_step(&y, &k1, h, &rhs, &mut stats);
            let (err, y_new, k7) = match trial {
                Some((y_new, k7, err)) => (err, y_new, k7),
                None => (f64::INFINITY, y, k1),
            };
            if err <= 1.0 {
                stats.accepted += 1;
                t = if last { t1 } else { t + h };
                y = y_new;
                k1 = k7;
                let factor = if err == 0.0 {
                    5.0
                } else {
                    (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
                };
                // Remember the step the error allows, not the shortened last one.
                if !last || factor < 1.0 {
                    self.step_hint = (h * factor).min(self.max_step);
                }
                h = (h * factor).min(self.max_step);
            } else {
                stats.rejected += 1;
                let factor = if err.is_finite() {
                    (0.9 * err.powf(-0.2)).clamp(0.1, 0.9)
                } else {
                    0.1
                };
                h *= factor;
            }
        }
        *x = y;
        self.add(stats);
        Ok(stats)
    }

    fn add(&mut self, s: Stats) {
        self.stats.accepted += s.accepted;
        self.stats.rejected += s.rejected;
        self.stats.evaluations += s.evaluations;
    }

    /// One Dormand–Prince step: the 5th-order solution, its derivative (FSAL) and the scaled
    /// error norm; `None` if a stage leaves the model's domain.
    fn dopri_step(
        &self,
        y: &[f64; NX],
        k1: &[f64; NX],
        h: f64,
        rhs: &impl Fn(&[f64; NX], &mut Stats) -> Option<[f64; NX]>,
        stats: &mut Stats,
    ) -> Option<([f64; NX], [f64; NX], f64)> {
        let combo = |terms: &[(f64, &[f64; NX])]| -> [f64; NX] {
            std::array::from_fn(|i| y[i] + h * terms.iter().map(|(a, k)| a * k[i]).sum::<f64>())
        };
        let k2 = rhs(&combo(&[(A21, k1)]), stats)?;
        let k3 = rhs(&combo(&[(A31, k1), (A32, &k2)]), stats)?;
        let k4 = rhs(&combo(&[(A41, k1), (A42, &k2), (A43, &k3)]), stats)?;
        let k5 = rhs(
            &combo(&[(A51, k1), (A52, &k2), (A53, &k3), (A54, &k4)]),
            stats,
        )?;
        let k6 = rhs(
            &combo(&[(A61, k1), (A62, &k2), (A63, &k3), (A64, &k4), (A65, &k5)]),
            stats,
        )?;
        let y_new = combo(&[(B1, k1), (B3, &k3), (B4, &k4), (B5, &k5), (B6, &k6)]);
        let k7 = rhs(&y_new, stats)?;
        let mut sum = 0.0;
        for i in 0..NX {
            let e =
                h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
            let sc = self.atol[i] + self.rtol * y[i].abs().max(y_new[i].abs());
            sum += (e / sc).powi(2);
        }
        Some((y_new, k7, (sum / NX as f64).sqrt()))
    }
}
