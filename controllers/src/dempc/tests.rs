//! Checks of the DEMPC on the in-process plant (issue 7): the nominal point is held, a step of
//! the instruction is tracked, the slow model's sensitivities are exact, and the distributed
//! solution is close to the centralized one.

use std::sync::Arc;

use plant_model::{OperatingPoint, Plant};
use scenario::{Curve, Realization, Scenario};

use super::*;
use crate::closed_loop::run_on_plant;
use crate::shared::{paper_decomposition, Setup};
use mpc::problem::DiscreteDynamics;
use mpc::SqpSettings;
use schedule::{Schedule, SolveStats};
use slow::{N_DECISIONS, SLOW_DATA};

/// A day with the nominal disturbances held, the plan at the nominal point, and the regulation
/// factor `xi(minute)`; the comfort band is widened around the nominal temperature so that the
/// nominal point is comfortable.
fn nominal_setup(xi: impl Fn(usize) -> f64) -> (Setup, OperatingPoint, f64) {
    let plant = Plant::default();
    let op = plant.nominal().unwrap();
    let y = plant.outputs(&op.x, &op.u, &op.z, &op.w).unwrap()[0];
    let minutes = |v: f64| Curve::per_minute(vec![v; 1440]).unwrap();
    let realization = Realization {
        seed: 0,
        capacity: 0.1,
        t_a: minutes(op.w[0]),
        s_ra: minutes(op.w[1]),
        p_d: minutes(op.w[2]),
        q_o: minutes(op.w[3]),
        xi: Curve::per_minute((0..1440).map(xi).collect()).unwrap(),
        xi_day_ahead: Curve::hourly([0.0; 24]),
    };
    let schedule = Schedule {
        capacity: 0.1,
        baseline_kw: vec![y; 24],
        z: vec![op.z; 24],
        soc_ref: vec![op.x[16]; 24],
        sot_ref: vec![op.x[18]; 24],
        soc_initial: op.x[16],
        sot_initial: op.x[18],
        xi_day_ahead: vec![0.0; 24],
        u: vec![op.u; 24],
        t_br_plan: vec![op.x[22]; 25],
        predicted_p_sl_kw: vec![y; 24],
        steady_p_sl_kw: vec![y; 24],
        headroom_up_kw: vec![0.0; 24],
        headroom_down_kw: vec![0.0; 24],
        profit_cad: 0.0,
        stats: SolveStats {
            sample_ms: 0.0,
            solve_ms: 0.0,
            columns: 0,
            binaries: 0,
            rows: 0,
            status: "constructed".into(),
            mip_gap: 0.0,
            objective: 0.0,
        },
    };
    let mut scenario = Scenario::default_day().unwrap();
    let t = op.x[22];
    scenario.comfort.occupied = [t - 1.0, t + 1.0];
    scenario.comfort.unoccupied = [t - 2.0, t + 2.0];
    // Perfect preview: these tests set the instruction they track through the realization.
    let realization = Arc::new(realization);
    let setup = Setup {
        plant: plant.clone(),
        scenario: Arc::new(scenario),
        predictor: Arc::new(scenario::Predictor::perfect(realization.clone())),
        realization,
        schedule: Arc::new(schedule),
        decomposition: Arc::new(paper_decomposition(&plant).unwrap()),
    };
    (setup, op, y)
}

fn nominal_action(op: &OperatingPoint) -> Action {
    Action { u: op.u, z: op.z }
}

#[test]
fn slow_model_sensitivities_match_finite_differences() {
    let (setup, op, _) = nominal_setup(|_| 0.0);
    let dempc = Dempc::new(&setup).unwrap();
    let model = &dempc.slow.ocp().dynamics;
    let xs: Vec<f64> = model.slow().iter().map(|&i| op.x[i]).collect();
    let mut v = op.u.to_vec();
    v.push(op.x[22]);
    v[5] = 0.3; // some cold-storage flow, so that the storage states move
    v[6] = 5.0; // discharging: away from the battery's charge/discharge kink at P_bar = 0
    let data = [0.0; SLOW_DATA];
    let p = slow_stage_params(&op.x, &op.z, &op.w, &data);
    // The steady fast states solve f_f = 0.
    let full = model.full_state(&xs, &v, &p).unwrap();
    let u: [f64; plant_model::NU] = std::array::from_fn(|i| v[i]);
    let dx = setup.plant.derivatives(&full, &u, &op.z, &op.w).unwrap();
    for &i in model.fast() {
        assert!(
            dx[i].abs() < 1e-8 * op.x[i].abs().max(1.0),
            "f_{} = {}",
            i + 1,
            dx[i]
        );
    }
    // Exact derivative of the step (num-dual through the Newton step) vs central differences.
    use num_dual::Dual64;
    let nx = xs.len();
    for dir in 0..(nx + N_DECISIONS - 1) {
        let xs_d: Vec<Dual64> = (0..nx)
            .map(|i| {
                let e = if i == dir { 1.0 } else { 0.0 };
                Dual64::new(xs[i], e)
            })
            .collect();
        let v_d: Vec<Dual64> = (0..N_DECISIONS)
            .map(|i| {
                let e = if nx + i == dir { 1.0 } else { 0.0 };
                Dual64::new(v[i], e)
            })
            .collect();
        let mut out = vec![Dual64::from(0.0); nx];
        model.step(&xs_d, &v_d, &p, &mut out);
        let h = 1e-6
            * if dir < nx {
                xs[dir].abs().max(1.0)
            } else {
                v[dir - nx].abs().max(1e-3)
            };
        let (mut xp, mut xm) = (xs.clone(), xs.clone());
        let (mut vp, mut vm) = (v.clone(), v.clone());
        if dir < nx {
            xp[dir] += h;
            xm[dir] -= h;
        } else {
            vp[dir - nx] += h;
            vm[dir - nx] -= h;
        }
        let (mut fp, mut fm) = (vec![0.0; nx], vec![0.0; nx]);
        model.step(&xp, &vp, &p, &mut fp);
        model.step(&xm, &vm, &p, &mut fm);
        for i in 0..nx {
            let fd = (fp[i] - fm[i]) / (2.0 * h);
            let ad = out[i].eps;
            let tol = 1e-5 * (fd.abs() + ad.abs()) + 1e-9;
            assert!(
                (fd - ad).abs() <= tol,
                "d x_s{i} / d dir {dir}: AD {ad} vs FD {fd}"
            );
        }
    }
}

#[test]
fn closed_loop_holds_the_nominal_point() {
    let (setup, op, y) = nominal_setup(|_| 0.0);
    let mut dempc = Dempc::new(&setup).unwrap();
    // Two slow samples (2 min) of fast steps.
    let records = run_on_plant(
        &setup.plant,
        &setup.realization,
        op.x,
        nominal_action(&op),
        &mut dempc,
        0.0,
        24,
        5.0,
    )
    .unwrap();
    let solve: f64 = records
        .iter()
        .flat_map(|r| r.decision.solve_times.iter().map(|(_, s)| s))
        .sum();
    let mut per_agent: std::collections::BTreeMap<&str, (f64, usize)> = Default::default();
    for r in &records {
        for (name, t) in &r.decision.solve_times {
            let e = per_agent.entry(name.as_str()).or_default();
            e.0 += t;
            e.1 += 1;
        }
    }
    eprintln!(
        "nominal hold: {:.1} ms of solves per 5-s step; per call (ms): {:?}",
        1e3 * solve / records.len() as f64,
        per_agent
            .iter()
            .map(|(k, (t, n))| (k, 1e3 * t / *n as f64))
            .collect::<Vec<_>>()
    );
    let mut worst: f64 = 0.0;
    for r in &records {
        worst = worst.max((r.y[0] - y).abs() / y);
        assert_eq!(r.decision.fallbacks, 0, "fallback at t = {}", r.t);
    }
    let last = records.last().unwrap();
    let iters: Vec<u32> = records.iter().map(|r| r.decision.iterations).collect();
    eprintln!(
        "nominal hold: worst |P_sl - P_nom| / P_nom = {worst:.2e}, iterations {iters:?}, \
         t_br {:.4} -> {:.4}",
        op.x[22], last.x[22]
    );
    // The slow EMPC re-dispatches the units for profit (different inputs, the same P_sl): the
    // power may dip while the fast agents take over, but stays within 2 % and returns.
    assert!(worst < 0.02, "P_sl left the nominal point by {worst}");
    assert!((last.y[0] - y).abs() < 1e-3 * y, "final P_sl {}", last.y[0]);
    assert!((last.x[22] - op.x[22]).abs() < 0.05);
}

#[test]
fn a_step_of_the_instruction_is_tracked() {
    // xi steps from 0 to +0.1 at minute 1.
    let (setup, op, y) = nominal_setup(|m| if m >= 1 { 0.1 } else { 0.0 });
    let mut dempc = Dempc::new(&setup).unwrap();
    let steps = 36; // 3 min
    let records = run_on_plant(
        &setup.plant,
        &setup.realization,
        op.x,
        nominal_action(&op),
        &mut dempc,
        0.0,
        steps,
        5.0,
    )
    .unwrap();
    let target = 1.1 * y;
    // First time after which P_sl stays within 2 % of the new instruction.
    let mut settled = None;
    for (k, r) in records.iter().enumerate() {
        if r.t < 60.0 {
            continue;
        }
        let inside = records[k..]
            .iter()
            .all(|q| (q.y[0] - target).abs() <= 0.02 * target);
        if inside {
            settled = Some(r.t - 60.0);
            break;
        }
    }
    let trace: Vec<String> = records
        .iter()
        .map(|r| format!("{:.0}:{:.2}/{}", r.t, r.y[0], r.decision.iterations))
        .collect();
    eprintln!("xi step to +0.1 (target {target:.2} kW): settled after {settled:?} s; {trace:?}");
    let settled = settled.expect("P_sl never settled within 2 % of the instruction");
    assert!(settled <= 60.0, "settling took {settled} s");
}

/// The exchange step the agents need (issue 7): plain Jacobi with the iteration bound (13h) at
/// two widths against the convex combination, on the instruction step. Prints iterations,
/// solve time and tracking; run with `cargo test -p controllers --release dempc -- --ignored
/// --nocapture`.
#[test]
#[ignore = "measurement, prints a comparison (about a minute)"]
fn exchange_variants_compared() {
    let variants = [
        ("weighted by move, 13h 10 %", Exchange::WeightedByMove, 0.1),
        (
            "convex combination, 13h 10 %",
            Exchange::ConvexCombination,
            0.1,
        ),
        ("Jacobi, 13h 10 %", Exchange::Jacobi, 0.1),
        ("Jacobi, 13h 2 %", Exchange::Jacobi, 0.02),
        ("Jacobi, 13h 0.5 %", Exchange::Jacobi, 0.005),
    ];
    for (name, exchange, du_c) in variants {
        let (setup, op, y) = nominal_setup(|m| if m >= 1 { 0.1 } else { 0.0 });
        let settings = DempcSettings {
            exchange,
            du_c_fraction: du_c,
            ..DempcSettings::default()
        };
        let mut dempc = Dempc::with_settings(&setup, settings).unwrap();
        let start = std::time::Instant::now();
        let records = run_on_plant(
            &setup.plant,
            &setup.realization,
            op.x,
            nominal_action(&op),
            &mut dempc,
            0.0,
            36,
            5.0,
        )
        .unwrap();
        let wall = start.elapsed().as_secs_f64();
        let iters: Vec<u32> = records.iter().map(|r| r.decision.iterations).collect();
        let mean = iters.iter().sum::<u32>() as f64 / iters.len() as f64;
        let fallbacks: u32 = records.iter().map(|r| r.decision.fallbacks).sum();
        let dev: f64 = records
            .iter()
            .map(|r| {
                let target = if r.t >= 60.0 { 1.1 * y } else { y };
                (r.y[0] - target).abs()
            })
            .sum::<f64>()
            / records.len() as f64;
        eprintln!(
            "{name:<32} iterations mean {mean:.2} min {} max {}, fallbacks {fallbacks}, \
             mean |P_sl - target| {dev:.3} kW, {:.1} ms per step",
            iters.iter().min().unwrap(),
            iters.iter().max().unwrap(),
            1e3 * wall / records.len() as f64
        );
    }
}

#[test]
fn distributed_cost_is_close_to_the_centralized_optimum() {
    // Every 30 s over the five minutes after a +10 % instruction step (t = 60 s). Right after
    // it the prediction bound (13i) holds the agents near the plans they made before the step,
    // which the centralized problem has no counterpart of; later the two problems are the same.
    let checkpoints: Vec<usize> = (13..=73).step_by(6).collect();
    let gaps = distributed_vs_centralized(&checkpoints, DempcSettings::default());
    let mean = gaps.iter().sum::<f64>() / gaps.len() as f64;
    let worst = gaps.iter().fold(0.0f64, |m, &g| m.max(g));
    eprintln!(
        "gaps {:?} %: mean {:.2} %, worst {:.2} %",
        gaps.iter()
            .map(|g| (1e4 * g).round() / 1e2)
            .collect::<Vec<_>>(),
        100.0 * mean,
        100.0 * worst
    );
    // What is left is the slow direction of trading battery energy for gas between agents
    // (one agent alone cannot move along it without missing the instruction), which the
    // iterations stop short of: each agent's cost changes by at most psi = 5 % between the last
    // two iterations, so the plan is within about psi of the optimum on average, and where
    // the iterations happened to stop early, within twice that.
    let psi = DempcSettings::default().psi;
    assert!(
        mean < psi && worst < 2.0 * psi,
        "distributed cost above the centralized optimum: mean gap {mean}, worst {worst}"
    );
}

/// Relative gaps of the distributed plan's cost to the centralized optimum at the calls after
/// each of `checkpoints` steps (increasing) of one closed loop.
fn distributed_vs_centralized(checkpoints: &[usize], settings: DempcSettings) -> Vec<f64> {
    // A +10 % instruction step, equal horizons so that the centralized problem over all fast
    // states and inputs is the same problem.
    let (setup, op, _) = nominal_setup(|m| if m >= 1 { 0.1 } else { 0.0 });
    let settings = DempcSettings {
        fast_horizons: vec![10, 10, 10],
        ..settings
    };
    let mut dempc = Dempc::with_settings(&setup, settings.clone()).unwrap();
    let mut integ = plant_model::Integrator::for_plant(&setup.plant, 1e-8).unwrap();
    let (mut x, mut before, mut t) = (op.x, nominal_action(&op), 0.0);
    let mut done = 0;
    let mut gaps = Vec::with_capacity(checkpoints.len());
    for &steps in checkpoints {
        let records = run_on_plant(
            &setup.plant,
            &setup.realization,
            x,
            before,
            &mut dempc,
            t,
            steps - done,
            5.0,
        )
        .unwrap();
        let last = records.last().unwrap();
        x = last.x;
        let w = setup.realization.disturbance(last.t);
        integ
            .integrate(
                &setup.plant,
                &mut x,
                &last.action.u,
                &last.action.z,
                &w,
                last.t,
                last.t + 5.0,
            )
            .unwrap();
        t = last.t + 5.0;
        let (gap, action) = gap_at(&setup, &op, &settings, &mut dempc, x, &last.action, t);
        gaps.push(gap);
        // The loop goes on with the call just made: its action over the next step.
        let w = setup.realization.disturbance(t);
        integ
            .integrate(&setup.plant, &mut x, &action.u, &action.z, &w, t, t + 5.0)
            .unwrap();
        t += 5.0;
        before = action;
        done = steps + 1;
    }
    gaps
}

/// The DEMPC's call at `(t, x)` (after `last` was applied) against the centralized optimum of
/// the same instance: the relative gap and the call's action.
fn gap_at(
    setup: &Setup,
    op: &plant_model::OperatingPoint,
    settings: &DempcSettings,
    dempc: &mut Dempc,
    x: [f64; plant_model::NX],
    last: &Action,
    t: f64,
) -> (f64, Action) {
    let w = setup.realization.disturbance(t);
    let m = Measurement {
        t,
        x,
        y: setup.plant.outputs(&x, &last.u, &last.z, &w).unwrap(),
        w,
        xi: setup.realization.xi(t),
    };
    let u_before = dempc.last_u.unwrap();
    let (action, decision) = dempc.act(&m).unwrap();
    let slow = dempc.slow_last.clone().unwrap().1;

    // The centralized problem: every fast state and input in one agent, the same objective
    // terms (J_1, J_2 once; J_3, J_4 of every input), no iteration or prediction bounds.
    let mut states: Vec<usize> = dempc.agents.iter().flat_map(|a| a.states.clone()).collect();
    let mut inputs: Vec<usize> = dempc.agents.iter().flat_map(|a| a.inputs.clone()).collect();
    states.sort_unstable();
    inputs.sort_unstable();
    let n = 10;
    let sub = fast::FastSubsystem {
        name: "centralized".into(),
        states,
        inputs: inputs.clone(),
        horizon: n,
    };
    let ocp = fast_ocp(&setup.plant, op, settings, &sub).unwrap();
    let model = ocp.objective.power.model.clone();
    let mut central = Sqp::new(
        ocp,
        SqpSettings {
            max_iter: 200,
            ..SqpSettings::default()
        },
    )
    .unwrap();
    let x_ref = model.own_states(&slow.x);
    let u_ref = model.own_inputs(&slow.u);
    let mut params = Vec::new();
    let (mut lo, mut hi) = (Vec::new(), Vec::new());
    for k in 0..=n {
        let tk = t + 5.0 * k as f64;
        let z = setup.schedule.z_at(tk);
        let wk = if k == 0 {
            m.w
        } else {
            setup.realization.disturbance(tk)
        };
        let extra = PowerObjective::stage_data(&dempc.power_stage(tk, m.xi), &x_ref, &u_ref);
        params.push(
            model
                .stage_params(&slow.x, &slow.u, &z, &wk, &extra)
                .unwrap(),
        );
        if k < n {
            let (gl, gh) = gated_bounds(&z);
            lo.push(inputs.iter().map(|&i| gl[i]).collect());
            hi.push(inputs.iter().map(|&i| gh[i]).collect());
        }
    }
    let mut input = StageInput::new(model.own_states(&m.x), model.own_inputs(&u_before), params);
    input.u_min = Some(lo);
    input.u_max = Some(hi);
    let optimum = central.solve(&input).unwrap();
    assert_eq!(optimum.status, mpc::SolveStatus::Converged);

    // The distributed plan in the centralized problem's input order.
    let u_dist: Vec<Vec<f64>> = (0..n)
        .map(|k| {
            inputs
                .iter()
                .map(|&i| {
                    let (a, s) = dempc
                        .agents
                        .iter()
                        .find_map(|a| a.inputs.iter().position(|&q| q == i).map(|s| (a, s)))
                        .unwrap();
                    a.last_plan.as_ref().unwrap()[k][s]
                })
                .collect()
        })
        .collect();
    let distributed = central.cost_of(&input, &u_dist).unwrap();
    let gap = (distributed - optimum.plan.cost) / optimum.plan.cost.abs();
    eprintln!(
        "distributed vs centralized on a fixed instance: {distributed:.4} vs {:.4} (gap {:.2} %, \
         {} iterations)",
        optimum.plan.cost,
        100.0 * gap,
        decision.iterations
    );
    assert!(gap >= -1e-6, "the centralized solve is not optimal: {gap}");
    (gap, action)
}

/// Ten minutes of the default day (Case 1) from `t0` on the in-process plant, started at the
/// day-ahead plan's quasi-steady state for that hour.
fn default_day_segment(t0: f64) -> (Vec<crate::closed_loop::LoopRecord>, f64) {
    let plant = Plant::default();
    let day = Scenario::default_day().unwrap();
    let realization = day.realize(0.25).unwrap();
    let schedule = schedule::plan_day(
        &plant,
        &day,
        &schedule::ScheduleSettings::for_capacity(0.25),
    )
    .unwrap();
    let setup = Setup::new(plant.clone(), day, realization, schedule).unwrap();
    let u = setup.schedule.inputs_at(t0);
    let z = setup.schedule.z_at(t0);
    let w = setup.realization.disturbance(t0);
    let mut x0 = plant.nominal().unwrap().x;
    x0[16] = setup.schedule.soc_ref_at(t0);
    x0[18] = setup.schedule.sot_ref_at(t0);
    let op = plant.equilibrium(x0, u, z, w).unwrap();
    let mut dempc = Dempc::new(&setup).unwrap();
    let records = run_on_plant(
        &plant,
        &setup.realization,
        op.x,
        Action { u, z },
        &mut dempc,
        t0,
        120,
        5.0,
    )
    .unwrap();
    let dev = records
        .iter()
        .skip(1)
        .map(|r| {
            let target = (1.0 + setup.realization.xi(r.t)) * setup.schedule.baseline_at(r.t);
            (r.y[0] - target).abs()
        })
        .sum::<f64>()
        / (records.len() - 1) as f64;
    (records, dev)
}

#[test]
#[ignore = "ten minutes of the default day at two times of day (about a minute)"]
fn default_day_segments_run_without_fallbacks() {
    for t0 in [2.0 * 3600.0, 14.0 * 3600.0] {
        let (records, dev) = default_day_segment(t0);
        let fallbacks: u32 = records.iter().map(|r| r.decision.fallbacks).sum();
        let iters: Vec<u32> = records.iter().map(|r| r.decision.iterations).collect();
        let mean = iters.iter().sum::<u32>() as f64 / iters.len() as f64;
        eprintln!(
            "default day from {:.0} h: mean |P_sl - instruction| {dev:.3} kW, fallbacks {fallbacks}, \
             iterations mean {mean:.2} max {}",
            t0 / 3600.0,
            iters.iter().max().unwrap()
        );
        assert_eq!(fallbacks, 0);
    }
}

#[test]
fn the_next_slow_call_starts_from_the_shifted_slow_plan() {
    let (setup, op, _) = nominal_setup(|_| 0.0);
    let mut c = Dempc::new(&setup).unwrap();
    let m = |t: f64| Measurement {
        t,
        x: op.x,
        y: [0.0, op.x[22]],
        w: op.w,
        xi: 0.0,
    };
    let cold = c.next_slow_call(&m(0.0)).unwrap();
    let ocp = c.slow_solver().ocp();
    cold.input.validate(ocp).unwrap();
    let slow = ocp.dynamics.slow().to_vec();
    assert_eq!(
        cold.input.x0,
        slow.iter().map(|&i| op.x[i]).collect::<Vec<_>>()
    );
    // Before the first call the inputs are held at the applied ones.
    assert!(cold.warm_start.u.iter().all(|u| *u == cold.input.u_prev));
    c.act(&m(0.0)).unwrap();
    let warm = c.next_slow_call(&m(60.0)).unwrap();
    assert_eq!(warm.warm_start.x[0], warm.input.x0);
    // The slow EMPC has planned since: its shifted plan is not the held input.
    assert_ne!(warm.warm_start.u, cold.warm_start.u);
    assert_eq!(
        c.next_slow_call(&m(60.0)).unwrap().warm_start,
        warm.warm_start
    );
}

#[test]
fn the_steady_state_is_found_at_night_with_only_the_fuel_cell_on() {
    // A call of the slow EMPC at 02:00 of the default day (Case 1, P1 through ies.fmu),
    // recorded: fuel cell on, the other units off, whose inputs the QP leaves at rounding level
    // (1e-8 to 1e-20) instead of zero. J_ff is then close to singular, and Newton took steps of
    // rounding noise amplified by J_ff^-1 until its iteration limit, although the residual was
    // zero to 1e-20; the slow EMPC lost this stage.
    let (setup, _, _) = nominal_setup(|_| 0.0);
    let dempc = Dempc::new(&setup).unwrap();
    let model = &dempc.slow.ocp().dynamics;
    let xs = [0.5, 0.5, 263340.0, 451440.0, 23.99999999983352];
    let u = [
        0.0015749999576836681,
        3.995510697637104e-17,
        -1.3158711940305433e-20,
        0.0,
        4.932667740337314e-20,
        4.277167020691508e-08,
        -20.522466209371387,
    ];
    let z = [1, 0, 0, 0];
    let w = [
        23.304856072992635,
        0.0,
        21.688829482970117,
        20.431427587111482,
    ];
    let guess = [
        300.4656121987454,
        0.28210239493860245,
        0.1251543546340698,
        2.1277954824596716,
        0.12516444014468664,
        0.0,
        1.8711587108124726e-31,
        0.0,
        -2.610393183824442e-10,
        37.086679426464,
        35.00001275961281,
        32.49601275939138,
        3.66666666589975,
        6.166666666031936,
        9.499999999541515,
        0.0,
        0.5,
        0.0,
        0.5,
        263340.0,
        451440.0,
        11.999999999673701,
        23.99999999983352,
    ];
    let (x, _) = model
        .steady_state(&xs, &u, &z, &w, &guess)
        .expect("steady state of the recorded night call");
    // The model's own evaluation (the plant's checked one refuses the rounding-level -1e-20).
    let dx = setup.plant.evaluate_at(&x, &u, &z, &w).dx;
    for &i in model.fast() {
        assert!(
            dx[i].abs() < 1e-12 * guess[i].abs().max(1.0),
            "f_{} = {}",
            i + 1,
            dx[i]
        );
    }
    for (&i, &v) in model.slow().iter().zip(&xs) {
        assert_eq!(x[i], v);
    }
}

#[test]
fn p1_problems_carry_the_baselines_soft_state_bounds() {
    // Eq. (11h) in the slow EMPC and (13f) in the fast agents: the bounds and penalty of the
    // supervisory layers (the variable table's C_soc, C_sot and t_e bounds).
    let (setup, op, _) = nominal_setup(|_| 0.0);
    let d = &setup.decomposition;
    let slow_states = plant_indices(d, &d.slow_subsystem().states, NodeKind::State);
    let settings = DempcSettings::default();
    let ocp = slow_ocp(&setup.plant, &op, &slow_states, &settings).unwrap();
    let bounds = &ocp.constraints.state_bounds;
    let of = |plant_index: usize| {
        let j = slow_states.iter().position(|&i| i == plant_index).unwrap();
        bounds.iter().find(|b| b.index == j).copied()
    };
    let soc = of(plant_model::index::x::C_SOC).expect("C_soc is bounded");
    let sot = of(plant_model::index::x::C_SOT).expect("C_sot is bounded");
    assert_eq!((soc.min, soc.max), (0.2, 0.9));
    assert_eq!((sot.min, sot.max), (0.1, 0.9));
    assert!(
        of(plant_model::index::x::T_BR).is_none(),
        "t_br is governed by the comfort band"
    );
    let upper = crate::supervisory::upper::upper_ocp(
        &setup.plant,
        &op,
        &crate::supervisory::upper::UpperSettings::default(),
    )
    .unwrap();
    assert_eq!(ocp.constraints.slack_weight, upper.constraints.slack_weight);
    // The fast agent that owns the electric chiller's evaporator bounds t_e (x13) at 0.5 degC.
    let mut found = false;
    for sub in fast::fast_subsystems(d, &settings).unwrap() {
        let fast = fast::fast_ocp(&setup.plant, &op, &settings, &sub).unwrap();
        assert_eq!(
            fast.constraints.slack_weight,
            upper.constraints.slack_weight
        );
        if let Some(k) = sub.states.iter().position(|&i| i == 12) {
            let b = fast.constraints.state_bounds.iter().find(|b| b.index == k);
            assert_eq!(b.map(|b| b.min), Some(0.5));
            found = true;
        }
    }
    assert!(found, "some fast agent owns t_e");
}

#[test]
fn p1_soft_state_bounds_are_active_in_its_solves() {
    // A slow EMPC whose storage reference asks for C_soc below its 0.2 bound: the bound holds
    // the plan (up to the slack the exact penalty allows), where without it the plan follows
    // the reference down.
    let (mut setup, op, _) = nominal_setup(|_| 0.0);
    let mut schedule = (*setup.schedule).clone();
    schedule.soc_ref = vec![0.0; 24];
    setup.schedule = Arc::new(schedule);
    let soc_min = |bounded: bool| {
        let settings = DempcSettings {
            slow_sqp_iterations: 30,
            ..DempcSettings::default()
        };
        let mut dempc = Dempc::with_settings(&setup, settings).unwrap();
        if !bounded {
            let mut ocp = dempc.slow.ocp().clone();
            ocp.constraints.state_bounds.clear();
            dempc.slow = Sqp::new(ocp, slow_sqp_settings(&dempc.settings)).unwrap();
        }
        let mut x = op.x;
        x[plant_model::index::x::C_SOC] = 0.22;
        let m = Measurement {
            t: 3.0 * 3600.0,
            x,
            y: [0.0, x[plant_model::index::x::T_BR]],
            w: op.w,
            xi: 0.0,
        };
        let (input, _) = dempc.slow_call(&m);
        let report = dempc.slow.solve(&input).unwrap();
        let j = dempc
            .slow
            .ocp()
            .dynamics
            .slow()
            .iter()
            .position(|&i| i == 16)
            .unwrap();
        report
            .plan
            .x
            .iter()
            .map(|x| x[j])
            .fold(f64::INFINITY, f64::min)
    };
    let (with, without) = (soc_min(true), soc_min(false));
    eprintln!("lowest planned C_soc: {with:.4} with the bound, {without:.4} without");
    assert!(with >= 0.2 - 0.01, "{with}");
    assert!(
        without < with - 0.01,
        "the reference pulls C_soc below 0.2 without the bound"
    );
}

#[test]
fn the_paper_termination_is_the_signed_relative_change() {
    let psi = 0.05;
    // A cost that falls passes the paper's signed test whatever the size of the fall.
    assert!(Termination::PaperSigned.settled(100.0, 50.0, psi));
    assert!(!Termination::Absolute.settled(100.0, 50.0, psi));
    // A rise beyond psi fails both; a change within psi passes both.
    assert!(!Termination::PaperSigned.settled(100.0, 110.0, psi));
    assert!(!Termination::Absolute.settled(100.0, 110.0, psi));
    assert!(Termination::PaperSigned.settled(100.0, 101.0, psi));
    assert!(Termination::Absolute.settled(100.0, 101.0, psi));
    // The first iteration (no previous cost) never passes.
    assert!(!Termination::PaperSigned.settled(f64::NAN, 1.0, psi));
    assert!(!Termination::Absolute.settled(f64::NAN, 1.0, psi));
    let paper = DempcSettings::paper();
    assert_eq!(paper.exchange, Exchange::Jacobi);
    assert_eq!(paper.name, "P1-paper");
    let (setup, _, _) = nominal_setup(|_| 0.0);
    let c = crate::problems::build(crate::shared::Problem::P1Paper, &setup).unwrap();
    assert_eq!(c.name(), "P1-paper");
    assert!(matches!(
        fast::fast_sqp_settings(&paper).mode,
        mpc::Mode::Converged
    ));
    assert!(matches!(
        slow::slow_sqp_settings(&paper).mode,
        mpc::Mode::Converged
    ));
}
