//! The SQP settings of the controllers' solves.

use mpc::{HessianOptions, Mode, QpPath, SqpSettings, CONTROLLER_QP_TOL};

/// SQP iterations per sample of the whole-plant problems (P1's slow EMPC and the upper layer of
/// P2 to P4): two from the shifted plan every 60 s.
pub const WHOLE_PLANT_SQP_ITERATIONS: usize = 2;

/// SQP settings of the DEMPC's agents: `iterations` SQP steps per call (one: real-time
/// iteration), step tolerance 1e-6, no curvature from the economic terms (they are nearly
/// linear in the decisions, and the slow model's implicit steady state has no exact second
/// derivatives), QPs at [`CONTROLLER_QP_TOL`] on `qp_path`.
pub fn agent_sqp_settings(iterations: usize, qp_path: QpPath) -> SqpSettings {
    SqpSettings {
        mode: if iterations <= 1 {
            Mode::RealTime
        } else {
            Mode::Converged
        },
        max_iter: iterations.max(1),
        tol_step: 1e-6,
        hessian: HessianOptions {
            economic_exact: false,
            ..HessianOptions::default()
        },
        qp_tol: CONTROLLER_QP_TOL,
        qp_path,
        ..SqpSettings::default()
    }
}

/// [`agent_sqp_settings`] for the whole-plant problems (the slow EMPC and the supervisory upper
/// layer), which run alone: their stages are linearized and evaluated in parallel
/// ([`SqpSettings::parallel_stages`]).
pub fn whole_plant_sqp_settings(iterations: usize, qp_path: QpPath) -> SqpSettings {
    SqpSettings {
        parallel_stages: true,
        ..agent_sqp_settings(iterations, qp_path)
    }
}

/// Exact L1 penalty `rho` per unit of soft state-bound violation per stage
/// ([`mpc::Constraints::slack_weight`]) in every controller's problems.
pub const SLACK_WEIGHT: f64 = 1e3;
