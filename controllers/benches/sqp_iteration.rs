//! Times of the MPC engine on a power agent of the plant: fast subsystem 1 of the paper's
//! Table 3 (fuel cell and battery: 7 states, 2 inputs), 5 s sampling, N = 10.
//!
//! `cargo bench -p controllers --bench sqp_iteration` prints, for the Hessian with and without
//! the exact curvature of the economic term: one converged solve from the nominal point, then
//! the median and maximum of real-time iterations (one SQP iteration each, warm started by the
//! shifted plan) over a closed loop on the prediction model after a 5 kW step of the instruction.

use std::time::Instant;

use controllers::prediction::{example, power_agent};
use mpc::{DiscreteDynamics, SolveStats};
use mpc::{HessianOptions, Mode, Sqp, SqpSettings, StageInput};
use plant_model::Plant;

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let plant = Plant::default();
    let op = match plant.nominal() {
        Ok(op) => op,
        Err(e) => {
            eprintln!("no nominal point: {e}");
            return;
        }
    };
    let spec = example::spec(10);
    let stage = match example::power_step(&plant, &op, 0.0) {
        Ok(stage) => stage,
        Err(e) => {
            eprintln!("no output at the nominal point: {e}");
            return;
        }
    };
    for economic_exact in [true, false] {
        let Ok(ocp) = power_agent(&plant, &op, &spec) else {
            eprintln!("could not build the agent");
            return;
        };
        let sub = ocp.objective.model.clone();
        let rk4 = ocp.dynamics.clone();
        let Ok(p) = example::stage_params(&sub, &op, &stage) else {
            return;
        };
        let settings = SqpSettings {
            hessian: HessianOptions {
                economic_exact,
                ..HessianOptions::default()
            },
            ..SqpSettings::default()
        };
        let Ok(mut sqp) = Sqp::new(ocp, settings) else {
            eprintln!("invalid SQP settings");
            return;
        };
        let mut x = sub.own_states(&op.x);
        let mut u_prev = sub.own_inputs(&op.u);
        let params = vec![p.clone(); spec.horizon + 1];
        let t0 = Instant::now();
        let Ok(first) = sqp.solve(&StageInput::new(x.clone(), u_prev.clone(), params.clone()))
        else {
            return;
        };
        let converged_ms = 1e3 * t0.elapsed().as_secs_f64();
        if sqp
            .set_settings(SqpSettings {
                mode: Mode::RealTime,
                ..settings
            })
            .is_err()
        {
            return;
        }
        let mut stats: Vec<SolveStats> = Vec::new();
        x = first.plan.x[1].clone();
        u_prev = first.plan.u[0].clone();
        for _ in 0..40 {
            let Ok(rep) = sqp.solve(&StageInput::new(x.clone(), u_prev.clone(), params.clone()))
            else {
                return;
            };
            let mut xn = vec![0.0; x.len()];
            rk4.step(&x, rep.u0(), &p, &mut xn);
            x = xn;
            u_prev = rep.u0().to_vec();
            stats.push(rep.stats);
        }
        let mut total: Vec<f64> = stats.iter().map(|s| 1e3 * s.total_time).collect();
        let mut qp: Vec<f64> = stats.iter().map(|s| 1e3 * s.qp_time).collect();
        let mut lin: Vec<f64> = stats.iter().map(|s| 1e3 * s.linearize_time).collect();
        let ipm: f64 = stats
            .iter()
            .map(|s| f64::from(s.qp_iterations))
            .sum::<f64>()
            / 40.0;
        let max = total.iter().copied().fold(0.0, f64::max);
        println!(
            "economic_exact={economic_exact}: converged solve {converged_ms:.2} ms in {} SQP iterations \
             ({:?}); RTI step median {:.3} ms (QP {:.3} ms, linearization+assembly {:.3} ms), max {max:.3} ms, \
             {ipm:.1} interior-point iterations per QP; fallbacks {}",
            first.stats.sqp_iterations,
            first.status,
            median(&mut total),
            median(&mut qp),
            median(&mut lin),
            sqp.fallbacks()
        );
    }
}
