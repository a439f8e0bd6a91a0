//! The convergence tests and the step corrections on the reactor: each test ends a solve at the
//! same optimum, the KKT test where the step test would iterate on, and the settings are
//! checked where the solver is made.

use super::super::*;
use super::reactor::{converged_settings, ReactorCase};

/// The reactor's first call solved with `settings`.
fn solve_with(settings: SqpSettings) -> SolveReport {
    let case = ReactorCase::standard();
    let input = case.input(&case.x0, case.u_prev, 0);
    Sqp::new(case.ocp(), settings)
        .unwrap()
        .solve(&input)
        .unwrap()
}

fn assert_same_optimum(a: &SolveReport, b: &SolveReport) {
    let rel = ((a.plan.cost - b.plan.cost) / b.plan.cost).abs();
    assert!(rel < 1e-9, "costs {} and {}", a.plan.cost, b.plan.cost);
    for (k, (ua, ub)) in a.plan.u.iter().zip(&b.plan.u).enumerate() {
        assert!((ua[0] - ub[0]).abs() < 1e-5, "u[{k}]: {ua:?} vs {ub:?}");
    }
}

#[test]
fn the_kkt_test_and_the_step_test_end_the_solve_at_the_same_optimum() {
    // Only the KKT test can end it: a step tolerance no step meets.
    let kkt_only = solve_with(SqpSettings {
        tol_step: f64::MIN_POSITIVE,
        tol_stationarity: 1e-9,
        tol_complementarity: 1e-9,
        ..converged_settings(false)
    });
    // Only the step test can end it: a stationarity no iterate meets.
    let step_only = solve_with(SqpSettings {
        tol_stationarity: f64::MIN_POSITIVE,
        tol_complementarity: f64::MIN_POSITIVE,
        ..converged_settings(false)
    });
    eprintln!(
        "KKT test: {} SQP iterations, residual {:?}; step test: {} SQP iterations",
        kkt_only.stats.sqp_iterations, kkt_only.stats.kkt, step_only.stats.sqp_iterations
    );
    assert_eq!(
        kkt_only.status,
        SolveStatus::Converged,
        "{:?}",
        kkt_only.stats
    );
    assert_eq!(kkt_only.stats.converged_by, Some(ConvergenceTest::Kkt));
    let kkt = kkt_only.stats.kkt.unwrap();
    assert!(
        kkt.stationarity <= 1e-9 && kkt.complementarity <= 1e-9,
        "{kkt:?}"
    );
    assert!(kkt.infeasibility <= 1e-10, "{kkt:?}");
    assert_eq!(
        step_only.status,
        SolveStatus::Converged,
        "{:?}",
        step_only.stats
    );
    assert!(matches!(
        step_only.stats.converged_by,
        Some(ConvergenceTest::Step | ConvergenceTest::RoundOff)
    ));
    assert_same_optimum(&kkt_only, &step_only);
    // The KKT test needs no QP at the final iterate: it ends the solve no later.
    assert!(kkt_only.stats.sqp_iterations <= step_only.stats.sqp_iterations);
}

#[test]
fn a_looser_stationarity_tolerance_ends_the_solve_earlier_near_the_same_optimum() {
    let tight = solve_with(converged_settings(false));
    let loose = solve_with(SqpSettings {
        tol_step: f64::MIN_POSITIVE,
        tol_stationarity: 1e-4,
        tol_complementarity: 1e-4,
        ..converged_settings(false)
    });
    assert_eq!(loose.stats.converged_by, Some(ConvergenceTest::Kkt));
    assert!(loose.stats.sqp_iterations < tight.stats.sqp_iterations);
    let rel = ((loose.plan.cost - tight.plan.cost) / tight.plan.cost).abs();
    assert!(rel < 1e-4, "{} vs {}", loose.plan.cost, tight.plan.cost);
}

#[test]
fn both_step_corrections_reach_the_same_optimum_with_a_monotone_merit() {
    let plain = solve_with(converged_settings(false));
    for correction in [StepCorrection::SecondOrder, StepCorrection::SimulatedStates] {
        let corrected = solve_with(SqpSettings {
            correction,
            ..converged_settings(false)
        });
        eprintln!(
            "{correction:?}: {} SQP iterations ({} corrections, {} correction QPs), without: {}",
            corrected.stats.sqp_iterations,
            corrected.stats.corrections,
            corrected.stats.correction_qps,
            plain.stats.sqp_iterations
        );
        assert_eq!(
            corrected.status,
            SolveStatus::Converged,
            "{:?}",
            corrected.stats
        );
        for (a, b) in &corrected.stats.merit_steps {
            assert!(b <= a, "{correction:?}: merit grew: {a} -> {b}");
        }
        assert_same_optimum(&corrected, &plain);
        if correction == StepCorrection::SimulatedStates {
            assert_eq!(corrected.stats.correction_qps, 0);
        }
    }
}

#[test]
fn the_solver_is_made_only_from_settings_in_range() {
    let case = ReactorCase::standard();
    let bad = SqpSettings {
        hessian: HessianOptions {
            regularization: -1.0,
            ..HessianOptions::default()
        },
        ..SqpSettings::default()
    };
    let err = Sqp::new(case.ocp(), bad).unwrap_err();
    assert_eq!(err.setting, "hessian.regularization");
    let mut sqp = Sqp::new(case.ocp(), SqpSettings::default()).unwrap();
    let e = sqp
        .set_settings(SqpSettings {
            tol_feas: 0.0,
            ..SqpSettings::default()
        })
        .unwrap_err();
    assert_eq!(e.setting, "tol_feas");
    assert_eq!(sqp.settings(), &SqpSettings::default());
    // A QP backend limited to one interior-point iteration solves no QP: the call falls back.
    let starved = Sqp::new(
        case.ocp(),
        SqpSettings {
            qp_max_iter: 1,
            ..SqpSettings::default()
        },
    )
    .unwrap()
    .solve(&case.input(&case.x0, case.u_prev, 0))
    .unwrap();
    assert_eq!(
        starved.status,
        SolveStatus::Fallback(FailureKind::Qp(crate::qp::QpStatus::Limit))
    );
}
