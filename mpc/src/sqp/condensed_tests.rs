//! The condensed path against the sparse one (clarabel) on the reactor of [`super::tests`].

use super::tests::{closed_loop_on, ReactorCase};
use super::*;
use crate::qp::QpStatus;

/// The reactor's converged settings on the condensed path.
fn converged_settings(dynamics_exact: bool) -> SqpSettings {
    SqpSettings {
        qp_path: QpPath::Condensed,
        ..super::tests::converged_settings(dynamics_exact)
    }
}

#[test]
fn condensed_qps_equal_the_sparse_ones_cold_and_warm() {
    let case = ReactorCase::standard();
    let settings = converged_settings(false);
    let input = case.input(&case.x0, case.u_prev, 0);
    let cold = compare_qp_paths(case.ocp(), settings, &input, None).unwrap();
    eprintln!("cold: {cold:?}");
    assert_eq!(cold.status, SolveStatus::Converged);
    assert_eq!(cold.fallbacks, 0);
    assert!(cold.qps >= 3);
    assert!(cold.max_rel_diff < 1e-7, "{cold:?}");
    assert!(cold.max_rel_objective_diff < 1e-7, "{cold:?}");
    // From the converged plan of the first sample, shifted: the closed loop's warm start.
    let mut sqp = Sqp::new(case.ocp(), settings).unwrap();
    let first = sqp.solve(&input).unwrap();
    let next = case.input(&first.plan.x[1], first.u0()[0], 1);
    let warm = sqp.warm_start(&next).unwrap();
    let warm_cmp = compare_qp_paths(case.ocp(), settings, &next, Some(&warm)).unwrap();
    eprintln!("warm: {warm_cmp:?}");
    assert_eq!(warm_cmp.status, SolveStatus::Converged);
    assert!(warm_cmp.max_rel_diff < 1e-7, "{warm_cmp:?}");
}

#[test]
fn condensed_path_equals_the_sparse_one_in_closed_loop() {
    let steps = 30;
    for mode in [Mode::Converged, Mode::RealTime] {
        let (c_dense, s_dense, f_dense) = closed_loop_on(mode, steps, false, QpPath::Condensed);
        let (c_sparse, s_sparse, f_sparse) = closed_loop_on(mode, steps, false, QpPath::Sparse);
        let rel = ((c_dense - c_sparse) / c_sparse).abs();
        assert!(rel < 1e-8, "{mode:?}: cost {c_dense} vs {c_sparse}");
        assert_eq!((f_dense, f_sparse), (0, 0));
        // No QP left the condensed path, and none of the sparse loop's took it.
        assert_eq!(s_dense.iter().map(|s| s.qp_fallbacks).sum::<usize>(), 0);
        assert_eq!(s_sparse.iter().map(|s| s.qp_fallbacks).sum::<usize>(), 0);
        let it = |s: &[SolveStats]| s.iter().map(|s| s.sqp_iterations).sum::<usize>();
        let qp = |s: &[SolveStats]| s.iter().map(|s| s.qp_time).sum::<f64>();
        eprintln!(
            "{mode:?}: SQP iterations {} vs {}, QP time {:.3} ms vs {:.3} ms",
            it(&s_dense),
            it(&s_sparse),
            1e3 * qp(&s_dense),
            1e3 * qp(&s_sparse)
        );
        // Exact QP steps (an active-set solution against an interior point's) never need
        // more SQP iterations.
        assert!(
            it(&s_dense) <= it(&s_sparse) + steps / 10,
            "{} vs {}",
            it(&s_dense),
            it(&s_sparse)
        );
    }
}

#[test]
fn a_warm_started_condensed_solve_equals_a_cold_one() {
    // The second sample of a closed loop: the loop's solver warm starts the dense solver from
    // the first sample's working set shifted by a stage; a fresh solver from the same primal
    // point starts it cold. Same QPs, so the same iterates to rounding.
    let case = ReactorCase::standard();
    let settings = converged_settings(false);
    let mut looped = Sqp::new(case.ocp(), settings).unwrap();
    let first = looped.solve(&case.input(&case.x0, case.u_prev, 0)).unwrap();
    let next = case.input(&first.plan.x[1], first.u0()[0], 1);
    let warm = looped.warm_start(&next).unwrap();
    let mut fresh = Sqp::new(case.ocp(), settings).unwrap();
    fresh.set_initial_point(&warm).unwrap();
    let a = looped.solve(&next).unwrap();
    let b = fresh.solve(&next).unwrap();
    assert_eq!(a.status, SolveStatus::Converged);
    assert_eq!(b.status, SolveStatus::Converged);
    for (ua, ub) in a.plan.u.iter().zip(&b.plan.u) {
        assert!(
            (ua[0] - ub[0]).abs() < 1e-8,
            "{:?} vs {:?}",
            a.plan.u,
            b.plan.u
        );
    }
    // The warm-started QPs needed fewer working-set changes.
    assert!(
        a.stats.qp_iterations <= b.stats.qp_iterations,
        "warm {} vs cold {}",
        a.stats.qp_iterations,
        b.stats.qp_iterations
    );
}

#[test]
fn a_forced_failure_falls_back_to_clarabel_and_is_counted() {
    let case = ReactorCase::standard();
    let input = case.input(&case.x0, case.u_prev, 0);
    let reference = Sqp::new(
        case.ocp(),
        SqpSettings {
            qp_path: QpPath::Sparse,
            ..converged_settings(false)
        },
    )
    .unwrap()
    .solve(&input)
    .unwrap();
    // One working-set change is not enough for the reactor's QPs: every QP goes to clarabel.
    let starved = SqpSettings {
        condensed_max_iter: 1,
        ..converged_settings(false)
    };
    let mut sqp = Sqp::new(case.ocp(), starved).unwrap();
    let rep = sqp.solve(&input).unwrap();
    assert_eq!(rep.status, SolveStatus::Converged);
    assert!(rep.stats.qp_fallbacks >= 1, "{:?}", rep.stats);
    assert_eq!(rep.stats.qp_fallbacks, rep.stats.sqp_iterations);
    // The solver's count over its calls adds each call's.
    assert_eq!(sqp.qp_fallbacks(), rep.stats.qp_fallbacks);
    let again = sqp.solve(&input).unwrap();
    assert_eq!(
        sqp.qp_fallbacks(),
        rep.stats.qp_fallbacks + again.stats.qp_fallbacks
    );
    assert_eq!(rep.plan, reference.plan);
    let cmp = compare_qp_paths(case.ocp(), starved, &input, None).unwrap();
    assert_eq!(cmp.fallbacks, rep.stats.qp_fallbacks);
    assert_eq!(cmp.qps, 0);
}

#[test]
fn an_infeasible_qp_goes_to_clarabel_which_agrees() {
    let case = ReactorCase::standard();
    let mut sqp = Sqp::new(case.ocp(), converged_settings(false)).unwrap();
    let first = sqp.solve(&case.input(&case.x0, case.u_prev, 0)).unwrap();
    // u in [2.2, 2.5] while u_prev = 0.8 and |du| <= 0.3: no input sequence meets the rate limit.
    let mut input = case.input(&first.plan.x[1], first.plan.u[0][0], 1);
    input.u_min = Some(vec![vec![2.2]; case.horizon]);
    let rep = sqp.solve(&input).unwrap();
    assert_eq!(rep.stats.qp_fallbacks, 1);
    assert_eq!(sqp.qp_fallbacks(), first.stats.qp_fallbacks + 1);
    assert_eq!(
        rep.status,
        SolveStatus::Fallback(FailureKind::Qp(QpStatus::PrimalInfeasible))
    );
}

#[test]
fn a_real_time_iteration_assembles_the_sparse_qp_only_for_a_fallback() {
    let case = ReactorCase::standard();
    let real_time = |qp_path, condensed_max_iter| SqpSettings {
        mode: Mode::RealTime,
        qp_path,
        condensed_max_iter,
        ..converged_settings(false)
    };
    // Two samples each: the first call converges (no plan to warm start from), the second is
    // one real-time iteration.
    let run = |settings: SqpSettings| {
        let mut sqp = Sqp::new(case.ocp(), settings).unwrap();
        let first = sqp.solve(&case.input(&case.x0, case.u_prev, 0)).unwrap();
        let assembled = sqp.last_qp().cloned();
        let input = case.input(&first.plan.x[1], first.plan.u[0][0], 1);
        let second = sqp.solve(&input).unwrap();
        (second, assembled, sqp.last_qp().cloned())
    };
    let (sparse, _, sparse_qp) = run(real_time(QpPath::Sparse, 200));
    // The condensed QP solves: the step is taken without assembling the sparse QP again.
    let (fast, before, after) = run(real_time(QpPath::Condensed, 200));
    assert_eq!(fast.stats.qp_fallbacks, 0);
    assert_eq!(before, after);
    assert_ne!(after, sparse_qp);
    // It fails: the sparse QP is assembled then, and clarabel gives the sparse path's step.
    let (starved, _, starved_qp) = run(real_time(QpPath::Condensed, 1));
    assert_eq!(starved.stats.qp_fallbacks, 1);
    assert_eq!(starved_qp, sparse_qp);
    assert_eq!(starved.plan, sparse.plan);
}
