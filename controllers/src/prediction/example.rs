//! A reference power agent on the plant, the one the engine's tests, the export checks and the
//! `sqp_iteration` benchmark solve: fast subsystem 1 of the paper's Table 3 (fuel cell and
//! battery: x1..x5, x16, x18; u1, u7), 5 s sampling, at the nominal point, after a 5 kW step of
//! the instruction. (The DEMPC takes its partition from the decomposition tool; these need
//! one fixed instance.)

use mpc::problem::ProblemError;
use plant_model::index::{u, x, y::P_SL};
use plant_model::{ModelError, OperatingPoint, Plant};

use super::{PlantSubsystem, PowerAgentSpec, PowerObjective, PowerStage};

/// The states of fast subsystem 1.
pub const STATES: [usize; 7] = [
    x::I_F,
    x::G_H2,
    x::P_O2,
    x::P_H2O,
    x::P_H2,
    x::V_CAP,
    x::I_BA,
];
/// Its inputs.
pub const INPUTS: [usize; 2] = [u::G_FF, u::P_BAR];

/// The agent over `horizon` stages of 5 s, with the DEMPC's fast weights.
pub fn spec(horizon: usize) -> PowerAgentSpec {
    PowerAgentSpec {
        states: STATES.to_vec(),
        inputs: INPUTS.to_vec(),
        dt: 5.0,
        horizon,
        alpha_1: 1.0,
        alpha_2: 1.0,
        r_x: 1e-4,
        r_u: 1e-3,
        rate_fraction: 0.1,
        substep_factor: 2,
    }
}

/// The stage's prices and an instruction 5 kW above P_sl at `op`, with the compensation
/// `c_cm` (CAD/h).
///
/// # Errors
/// The plant's, if it cannot evaluate `op`.
pub fn power_step(plant: &Plant, op: &OperatingPoint, c_cm: f64) -> Result<PowerStage, ModelError> {
    let y_nominal = plant.outputs(&op.x, &op.u, &op.z, &op.w)?[P_SL];
    Ok(PowerStage {
        p_target: y_nominal + 5.0,
        p_se: 20.0,
        p_mg: 80.0,
        p_pn: 30.0,
        p_f: 0.2,
        c_cm,
    })
}

/// The parameters of a stage of `sub` at `op` under `stage` (the references at `op`).
///
/// # Errors
/// [`PlantSubsystem::stage_params`]'.
pub fn stage_params(
    sub: &PlantSubsystem,
    op: &OperatingPoint,
    stage: &PowerStage,
) -> Result<Vec<f64>, ProblemError> {
    let extra = PowerObjective::stage_data(stage, &sub.own_states(&op.x), &sub.own_inputs(&op.u));
    sub.stage_params(&op.x, &op.u, &op.z, &op.w, &extra)
}
