//! The money terms of the global objective, eq. (5), and the weights with which P1's slow EMPC
//! and the supervisory upper layer optimize it.

use scenario::Scenario;

use crate::prediction::PowerStage;

/// The weights of eq. (5) and of the storage references (eq. 10d), the same for P1's slow EMPC
/// and for the upper layer of P2 to P4, so that all four optimize one global objective.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EconomicWeights {
    /// `alpha_1` (power, 1/kW^2), `alpha_2` (comfort, 1/K^2), `alpha_3` (profit, h/CAD).
    pub alpha: [f64; 3],
    /// Weights of the C_soc and C_sot reference tracking (per squared unit).
    pub r_storage: [f64; 2],
}

/// The weights of the paper's study (Case 1 to 3).
pub const ECONOMIC_WEIGHTS: EconomicWeights = EconomicWeights {
    alpha: [1.0, 50.0, 1.0],
    r_storage: [2000.0, 2000.0],
};

/// The money terms of eq. (5) at time `t` (s since 00:00) on the baseline `y_b` (kW; the
/// day-ahead plan's `y_e^b`) with the instruction factor `xi` held: the instruction
/// `(1 + xi) y_b`, the scenario's prices, and the compensation `p_cm |xi| y_b`
/// (CAD/MWh * kW / 1000 = CAD/h). One construction for the slow and fast EMPCs, the
/// supervisory upper layer and the benchmark instances.
pub fn power_stage(scenario: &Scenario, y_b: f64, t: f64, xi: f64) -> PowerStage {
    let prices = &scenario.prices;
    PowerStage {
        p_target: (1.0 + xi) * y_b,
        p_se: prices.p_se(t),
        p_mg: prices.p_mg,
        p_pn: prices.p_pn(t),
        p_f: prices.p_f,
        c_cm: prices.p_cm(t) * xi.abs() * y_b / 1000.0,
    }
}
