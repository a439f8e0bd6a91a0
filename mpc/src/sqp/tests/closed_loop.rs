//! The reactor in closed loop: real-time iteration against converged solves, fallbacks, errors
//! and warm starts.

use super::super::*;
use crate::qp::QpStatus;

use super::reactor::{converged_settings, ReactorCase};

/// Closed loop on the reactor itself (the model is the plant): sum of stage costs incurred.
fn closed_loop(mode: Mode, steps: usize, dynamics_exact: bool) -> (f64, Vec<SolveStats>, usize) {
    closed_loop_on(mode, steps, dynamics_exact, SqpSettings::default().qp_path)
}

/// The reactor's closed loop on the condensed path (`condensed`) or on clarabel alone.
pub(in crate::sqp) fn closed_loop_on(
    mode: Mode,
    steps: usize,
    dynamics_exact: bool,
    qp_path: QpPath,
) -> (f64, Vec<SolveStats>, usize) {
    let case = ReactorCase::standard();
    let ocp = case.ocp();
    let settings = SqpSettings {
        mode,
        qp_path,
        ..converged_settings(dynamics_exact)
    };
    let mut sqp = Sqp::new(case.ocp(), settings).unwrap();
    let (mut x, mut u_prev) = (case.x0.clone(), case.u_prev);
    let mut cost = 0.0;
    let mut stats = Vec::new();
    let mut r = [0.0];
    for t in 0..steps {
        let rep = sqp.solve(&case.input(&x, u_prev, t)).unwrap();
        assert!(!rep.is_fallback(), "step {t}: {:?}", rep.status);
        let u = rep.u0().to_vec();
        ocp.objective
            .residuals(0, &x, &u, &[ReactorCase::price(t)], &mut r);
        cost += r[0] * r[0] + ocp.objective.economic(0, &x, &u, &[ReactorCase::price(t)]);
        let mut xn = vec![0.0; 2];
        ocp.dynamics.step(&x, &u, &[ReactorCase::price(t)], &mut xn);
        x = xn;
        u_prev = u[0];
        stats.push(rep.stats);
    }
    (cost, stats, sqp.fallbacks())
}

#[test]
fn closed_loop_real_time_iteration_matches_converged() {
    let steps = 40;
    let (c_conv, s_conv, f_conv) = closed_loop(Mode::Converged, steps, false);
    let (c_rti, s_rti, f_rti) = closed_loop(Mode::RealTime, steps, false);
    // With the curvature of the dynamics in the Hessian (clipped per stage block).
    let (c_conv_x, _, _) = closed_loop(Mode::Converged, steps, true);
    let (c_rti_x, _, _) = closed_loop(Mode::RealTime, steps, true);
    eprintln!(
        "with dynamics curvature: converged {c_conv_x:.10}, RTI {c_rti_x:.10}, relative difference {:.2e}",
        ((c_rti_x - c_conv_x) / c_conv_x).abs()
    );
    assert!(
        ((c_conv_x - c_conv) / c_conv).abs() < 1e-8,
        "converged loops differ: {c_conv} vs {c_conv_x}"
    );
    let iters: usize = s_conv.iter().map(|s| s.sqp_iterations).sum();
    let t_conv: f64 = s_conv.iter().map(|s| s.total_time).sum::<f64>() / steps as f64;
    let t_rti: f64 = s_rti.iter().map(|s| s.total_time).sum::<f64>() / steps as f64;
    let rel = ((c_rti - c_conv) / c_conv).abs();
    eprintln!(
        "closed loop over {steps} samples: converged cost {c_conv:.10} ({:.2} SQP it./sample, {:.3} ms/sample), \
         RTI cost {c_rti:.10} ({:.3} ms/sample), relative difference {rel:.2e}",
        iters as f64 / steps as f64,
        1e3 * t_conv,
        1e3 * t_rti
    );
    assert_eq!((f_conv, f_rti), (0, 0));
    // The first RTI call has no plan to warm start from and converges; every later one is one step.
    assert!(s_rti[1..].iter().all(|s| s.sqp_iterations == 1));
    assert!(rel < 1e-5, "converged {c_conv} vs RTI {c_rti}");
}

#[test]
fn infeasible_solve_falls_back_to_the_shifted_plan_and_bypass_releases_rate_limit() {
    let case = ReactorCase::standard();
    let mut sqp = Sqp::new(case.ocp(), converged_settings(false)).unwrap();
    let first = sqp.solve(&case.input(&case.x0, case.u_prev, 0)).unwrap();
    assert_eq!(first.status, SolveStatus::Converged);
    // The integer input switches a unit to a range the rate limit cannot reach from u_prev:
    // u in [2.2, 2.5] at every stage while u_prev = 0.8 and |du| <= 0.3.
    let mut input = case.input(&first.plan.x[1], first.plan.u[0][0], 1);
    input.u_min = Some(vec![vec![2.2]; case.horizon]);
    let rep = sqp.solve(&input).unwrap();
    assert!(
        matches!(
            rep.status,
            SolveStatus::Fallback(FailureKind::Qp(QpStatus::PrimalInfeasible))
        ),
        "{:?}",
        rep.status
    );
    assert_eq!(sqp.fallbacks(), 1);
    // The fallback is the previous plan shifted by one sample, clamped into the new bounds, and
    // re-simulated from the measurement.
    for k in 0..case.horizon {
        let shifted = first.plan.u[(k + 1).min(case.horizon - 1)][0].clamp(2.2, 2.5);
        assert!((rep.plan.u[k][0] - shifted).abs() < 1e-12);
    }
    assert!(rep.plan.defect < 1e-12);
    // With V_r (the switch happens at step 0) the same problem is feasible.
    input.bypass_rate[0] = true;
    let rep = sqp.solve(&input).unwrap();
    assert_eq!(rep.status, SolveStatus::Converged, "{:?}", rep.stats);
    assert!(rep.plan.u.iter().all(|u| u[0] >= 2.2 - 1e-7));
    assert_eq!(sqp.fallbacks(), 1);
    assert_eq!(sqp.calls(), 3);
}

#[test]
fn malformed_input_is_an_error_not_a_fallback() {
    let case = ReactorCase::standard();
    let mut sqp = Sqp::new(case.ocp(), SqpSettings::default()).unwrap();
    let mut input = case.input(&case.x0, case.u_prev, 0);
    input.x0.push(1.0);
    assert!(matches!(
        sqp.solve(&input),
        Err(ProblemError::Dimension { what: "x0", .. })
    ));
    assert_eq!(sqp.calls(), 0);
}

#[test]
fn the_warm_start_handed_to_a_fresh_solver_starts_the_same_solve() {
    // A closed loop's second call: `warm_start` is the shifted plan, and a fresh solver set to
    // that point (`set_initial_point`) takes the same path as the loop's own solver.
    let case = ReactorCase::standard();
    let settings = converged_settings(false);
    let mut looped = Sqp::new(case.ocp(), settings).unwrap();
    let first = looped.solve(&case.input(&case.x0, case.u_prev, 0)).unwrap();
    assert_eq!(first.status, SolveStatus::Converged);
    let x1 = first.plan.x[1].clone();
    let input = case.input(&x1, first.u0()[0], 1);
    let warm = looped.warm_start(&input).unwrap();
    assert_eq!(warm.x[0], x1);
    for k in 0..case.horizon - 1 {
        assert_eq!(warm.u[k], first.plan.u[k + 1], "stage {k}");
        assert_eq!(warm.x[k + 1], first.plan.x[k + 2], "stage {}", k + 1);
    }
    assert_eq!(warm.u[case.horizon - 1], first.plan.u[case.horizon - 1]);
    // The shifted plan is not the cold guess (inputs held at u_prev).
    assert!(warm.u.iter().any(|u| (u[0] - first.u0()[0]).abs() > 1e-3));

    let mut fresh = Sqp::new(case.ocp(), settings).unwrap();
    fresh.set_initial_point(&warm).unwrap();
    assert_eq!(fresh.warm_start(&input).unwrap(), warm);
    let from_fresh = fresh.solve(&input).unwrap();
    let from_loop = looped.solve(&input).unwrap();
    assert_eq!(from_fresh.status, SolveStatus::Converged);
    assert_eq!(from_loop.status, SolveStatus::Converged);
    // Same start and the same optimum; only the loop's shifted multipliers differ.
    assert_eq!(from_fresh.stats.merit.0, from_loop.stats.merit.0);
    let rel = ((from_fresh.plan.cost - from_loop.plan.cost) / from_loop.plan.cost).abs();
    assert!(
        rel < 1e-9,
        "{} vs {}",
        from_fresh.plan.cost,
        from_loop.plan.cost
    );
    // Used once: the next call of the fresh solver warm starts from its own plan.
    assert_ne!(fresh.warm_start(&input).unwrap(), warm);

    let mut short = warm.clone();
    short.u.pop();
    assert!(matches!(
        fresh.set_initial_point(&short),
        Err(ProblemError::Dimension { .. })
    ));
}
