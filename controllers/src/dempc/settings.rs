//! The DEMPC's tuning (Table 4 and the exchange step).

use serde::Serialize;

use crate::shared::{ECONOMIC_WEIGHTS, WHOLE_PLANT_SQP_ITERATIONS};

/// How the fast agents combine their new solution with the previous iterate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Exchange {
    /// Each agent adopts its new solution (Jacobi); convergence is helped by (13h).
    Jacobi,
    /// Each agent moves to `w u_new + (1 - w) u_prev` with `w = 1 / (number of agents)`.
    ConvexCombination,
}

/// Tuning of the DEMPC. Defaults: Table 4 (60 s / N 12 slow; 5 s / N 10, 12, 10 fast),
/// `c_max = 12`, `psi = 5 %`.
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
            exchange: Exchange::ConvexCombination,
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
        }
    }
}
