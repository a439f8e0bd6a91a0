//! The DEMPC's tuning (Table 4 and the exchange step).

use mpc::QpPath;
use serde::Serialize;

use crate::shared::settings_check::{at_least_one, check_fields, each, multiple_of, non_negative};
use crate::shared::{SettingsError, ECONOMIC_WEIGHTS, WHOLE_PLANT_SQP_ITERATIONS};

/// How the fast agents combine their new solution with the previous iterate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Exchange {
    /// Each agent adopts its new solution (Jacobi); convergence is helped by (13h).
    Jacobi,
    /// Each agent moves to `w u_new + (1 - w) u_prev` with `w = 1 / (number of agents)`.
    ConvexCombination,
    /// A convex combination whose weights follow the agents' moves: each agent's weight is its
    /// largest input change of the round (in 13h half-widths) over the sum of every agent's,
    /// so an agent that did not move leaves its weight to those that did (equal weights when
    /// none moved).
    WeightedByMove,
}

/// When the fast agents' iterations stop (besides `c_max`), step (d) of section 4.2.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Termination {
    /// Every agent's `|J^(c) - J^(c-1)| / max(|J^(c-1)|, 1) <= psi`, from the second
    /// iteration on (costs near zero, profit balancing the tracking terms, are compared against
    /// a floor of one cost unit).
    Absolute,
    /// The paper's step (d): every agent's `(J^(c) - J^(c-1)) / J^(c-1) <= psi`.
    PaperSigned,
}

impl Termination {
    /// Whether an agent whose cost went from `before` (NaN at the first iteration) to `after`
    /// has settled. NaN never passes.
    pub fn settled(self, before: f64, after: f64, psi: f64) -> bool {
        self.change(before, after) <= psi
    }

    /// The measure that [`Termination::settled`] compares with `psi` (NaN at the first
    /// iteration).
    pub fn change(self, before: f64, after: f64) -> f64 {
        match self {
            Termination::Absolute => (after - before).abs() / before.abs().max(1.0),
            Termination::PaperSigned => (after - before) / before,
        }
    }
}

/// Tuning of the DEMPC. Defaults: Table 4 (60 s / N 12 slow; 5 s / N 10, 12, 10 fast),
/// `c_max = 12`, `psi = 5 %`; the exchange weighted by the agents' moves.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DempcSettings {
    /// Slow sampling time, s.
    pub slow_dt: f64,
    /// Slow horizon.
    pub slow_horizon: usize,
    /// Fast sampling time, s.
    pub fast_dt: f64,
    /// Fast horizons, in the order of the decomposition's fast subsystems.
    pub fast_horizons: Vec<usize>,
    /// Iteration limit `c_max`.
    pub c_max: u32,
    /// Convergence threshold `psi` on every agent's relative cost change.
    pub psi: f64,
    /// Exchange step.
    pub exchange: Exchange,
    /// Termination test of the iterations.
    pub termination: Termination,
    /// The controller's name in reports (`P1`, `P1-paper`).
    pub name: String,
    /// Slow EMPC weights: power 1/kW^2, comfort 1/K^2, profit h/CAD.
    pub slow_alpha: [f64; 3],
    /// Slow EMPC storage reference weights (C_soc, C_sot).
    pub slow_r_storage: [f64; 2],
    /// Slow EMPC regularization towards the day-ahead inputs, per squared input range.
    pub slow_r_u: f64,
    /// Slow rate limits per sample, fraction of each input's range.
    pub slow_rate_fraction: f64,
    /// Fast agents' power weight alpha_1, 1/kW^2.
    pub fast_alpha_1: f64,
    /// Fast agents' profit weight alpha_2, h/CAD.
    pub fast_alpha_2: f64,
    /// Fast agents' reference weights R_1 relative to squared typical magnitudes (states, inputs).
    pub fast_r_1: (f64, f64),
    /// Weight of the (13g) slack per squared input range, R_2.
    pub fast_r_2: f64,
    /// Half-width of the (13g) neighbourhood, fraction of each input's range.
    pub du_s_fraction: f64,
    /// Half-width of the (13h) iteration bound, fraction of each input's range.
    pub du_c_fraction: f64,
    /// Half-width of the (13i) prediction bound, fraction of each input's range.
    pub du_p_fraction: f64,
    /// Fast rate limits (13e) per sample, fraction of each input's range.
    pub fast_rate_fraction: f64,
    /// SQP iterations per fast solve (1 = real-time iteration).
    pub fast_sqp_iterations: usize,
    /// SQP iterations per slow solve (1 = real-time iteration).
    pub slow_sqp_iterations: usize,
    /// The QP path of every MPC of the DEMPC (the slow EMPC and the fast agents). Default:
    /// [`QpPath::Condensed`], the dense dual active-set solver with clarabel as its fallback:
    /// the path whose closed loop agrees with clarabel at a tight tolerance (1e-9), where
    /// clarabel at its controllers' tolerance turns the termination test of the rounds once in a
    /// day and the loop then follows another trajectory (ARCHITECTURE.md, `mpc`).
    pub qp_path: QpPath,
}

impl Default for DempcSettings {
    fn default() -> Self {
        Self {
            slow_dt: 60.0,
            slow_horizon: 12,
            fast_dt: 5.0,
            fast_horizons: vec![10, 12, 10],
            c_max: 12,
            psi: 0.05,
            exchange: Exchange::WeightedByMove,
            termination: Termination::Absolute,
            name: "P1".into(),
            slow_alpha: ECONOMIC_WEIGHTS.alpha,
            slow_r_storage: ECONOMIC_WEIGHTS.r_storage,
            slow_r_u: 0.01,
            slow_rate_fraction: 0.5,
            fast_alpha_1: 1.0,
            fast_alpha_2: 1.0,
            fast_r_1: (1e-2, 50.0),
            fast_r_2: 10.0,
            du_s_fraction: 0.05,
            du_c_fraction: 0.1,
            du_p_fraction: 0.2,
            fast_rate_fraction: 0.1,
            fast_sqp_iterations: 1,
            slow_sqp_iterations: WHOLE_PLANT_SQP_ITERATIONS,
            qp_path: QpPath::Condensed,
        }
    }
}

impl DempcSettings {
    /// Checks every setting's range: sample times positive and the slow one a whole multiple
    /// of the fast one, horizons, `c_max` and SQP iterations at least 1, `psi` and the weights
    /// finite and not negative, the fractions of an input's range in `(0, 1]`.
    /// [`Dempc::with_settings`](super::Dempc::with_settings) builds only from settings that
    /// pass.
    ///
    /// # Errors
    /// The first setting outside its range.
    pub fn validate(&self) -> Result<(), SettingsError> {
        check_fields!(self;
            positive: [slow_dt, fast_dt],
            at_least_one: [slow_horizon, fast_sqp_iterations, slow_sqp_iterations],
            non_negative: [
                psi, slow_r_u, fast_alpha_1, fast_alpha_2, fast_r_1.0, fast_r_1.1, fast_r_2
            ],
            fraction: [
                slow_rate_fraction, du_s_fraction, du_c_fraction, du_p_fraction,
                fast_rate_fraction
            ],
        )?;
        multiple_of("slow_dt", self.slow_dt, self.fast_dt)?;
        at_least_one("fast_horizons.len()", self.fast_horizons.len())?;
        each("fast_horizons", &self.fast_horizons, at_least_one)?;
        at_least_one("c_max", self.c_max as usize)?;
        each("slow_alpha", &self.slow_alpha, non_negative)?;
        each("slow_r_storage", &self.slow_r_storage, non_negative)
    }
}

/// SQP iteration limit of one agent's solve in [`DempcSettings::paper`]: a safety net (the step
/// tolerance stops converged solves first).
pub const PAPER_SQP_MAX_ITER: usize = 30;

impl DempcSettings {
    /// The paper's algorithm (`P1-paper`), section 4.2 as written: plain exchange of the newly
    /// optimized sequences (Jacobi, with 13h), every agent's NLP (the fast agents' and the slow
    /// EMPC's) solved to convergence at every iteration, and the signed termination test of
    /// step (d); everything else as [`Default`].
    pub fn paper() -> Self {
        Self {
            exchange: Exchange::Jacobi,
            termination: Termination::PaperSigned,
            fast_sqp_iterations: PAPER_SQP_MAX_ITER,
            slow_sqp_iterations: PAPER_SQP_MAX_ITER,
            name: "P1-paper".into(),
            ..Self::default()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shared::settings_check::first_refused;

    #[test]
    fn the_defaults_are_valid_and_a_bad_setting_is_named() {
        assert_eq!(DempcSettings::default().validate(), Ok(()));
        let bad = |change: fn(&mut DempcSettings)| first_refused(DempcSettings::validate, change);
        assert_eq!(bad(|s| s.fast_dt = 0.0), "fast_dt");
        assert_eq!(bad(|s| s.slow_dt = 62.0), "slow_dt");
        assert_eq!(bad(|s| s.fast_horizons[1] = 0), "fast_horizons[1]");
        assert_eq!(bad(|s| s.fast_horizons.clear()), "fast_horizons.len()");
        assert_eq!(bad(|s| s.c_max = 0), "c_max");
        assert_eq!(bad(|s| s.psi = f64::NAN), "psi");
        assert_eq!(bad(|s| s.slow_alpha[2] = -1.0), "slow_alpha[2]");
        assert_eq!(bad(|s| s.du_c_fraction = 0.0), "du_c_fraction");
        assert_eq!(bad(|s| s.fast_sqp_iterations = 0), "fast_sqp_iterations");
    }
}
