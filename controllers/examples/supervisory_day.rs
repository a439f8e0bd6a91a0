//! A closed loop of the supervisory MPC (P2, P3 or P4) on the in-process plant model, Case 1 of
//! the default day (c = 0.25), with the figures of issue 8: solve times of the upper layer and
//! of each lower MPC, fallbacks, wall time, and rough KPIs (power deviation, comfort).
//!
//! ```text
//! cargo run --release -p controllers --example supervisory_day -- P2 [start_h] [hours]
//! ```
//!
//! Defaults: the whole day (start 0 h, 24 h). Progress is printed once per simulated hour; a
//! fourth argument `trace` prints each minute's P_sl, instruction, the upper layer's planned
//! P_sl, t_br and the tracking errors.

mod common;

use std::process::ExitCode;
use std::time::Instant;

use common::{default_day, DayStart};
use controllers::closed_loop::{run_on_plant, LoopRecord};
use controllers::problems::Problem;
use controllers::supervisory::Supervisory;

fn percentile(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let problem: Problem = args.first().map_or("P2", String::as_str).parse()?;
    let start_h: f64 = args.get(1).map_or(Ok(0.0), |s| s.parse())?;
    let hours: f64 = args.get(2).map_or(Ok(24.0), |s| s.parse())?;
    let trace = args.get(3).is_some_and(|s| s == "trace");

    let DayStart {
        plant,
        setup,
        x0,
        before,
        t0,
        step,
        steps,
    } = default_day(start_h, hours, false)?;

    let baseline: Vec<String> = setup
        .schedule
        .baseline_kw
        .iter()
        .map(|b| format!("{b:.0}"))
        .collect();
    println!("y_e^b per hour, kW: {}", baseline.join(" "));
    let mut controller = Supervisory::for_problem(problem, &setup)?;
    let (up_sub, low_sub) = controller.substeps();
    let names: Vec<String> = controller.subsystems().map(|s| s.name.clone()).collect();
    println!(
        "{problem}: {} lower MPCs {names:?}; RK4 substeps per sample: upper {up_sub}, lower {low_sub:?}",
        names.len()
    );

    let wall = Instant::now();
    let mut records: Vec<LoopRecord> = Vec::with_capacity(steps);
    // One hour at a time, so that progress shows; the controller keeps its state.
    let per_hour = (3600.0 / step) as usize;
    let mut x_now = x0;
    let mut prev = before;
    let mut done = 0;
    while done < steps {
        let n = per_hour.min(steps - done);
        let t = t0 + done as f64 * step;
        let mut chunk = run_on_plant(
            &plant,
            &setup.realization,
            x_now,
            prev,
            &mut controller,
            t,
            n,
            step,
        )?;
        let last = chunk.last().ok_or("empty chunk")?;
        prev = last.action;
        // The state at the end of the chunk: integrate the last interval once more.
        let mut integ = plant_model::Integrator::for_plant(&plant, 1e-8)?;
        let mut xe = last.x;
        let w = setup.realization.disturbance(last.t);
        integ.integrate(&plant, &mut xe, &prev.u, &prev.z, &w, last.t, last.t + step)?;
        x_now = xe;
        done += n;
        if trace {
            for r in chunk.iter().step_by(12) {
                let target = (1.0 + setup.realization.xi(r.t)) * setup.schedule.baseline_at(r.t);
                let metrics: Vec<String> = r
                    .decision
                    .metrics
                    .iter()
                    .map(|(n, v)| format!("{n} {v:.3}"))
                    .collect();
                println!(
                    "t {:7.0} P_sl {:7.2} target {:7.2} t_br {:6.3} z {:?} | {}",
                    r.t,
                    r.y[0],
                    target,
                    r.y[1],
                    r.action.z,
                    metrics.join(", ")
                );
            }
        }
        records.append(&mut chunk);
        let fb: u32 = records.iter().map(|r| r.decision.fallbacks).sum();
        eprintln!(
            "  {:5.2} h simulated, wall {:7.1} s, fallbacks so far {fb}",
            (t + n as f64 * step) / 3600.0,
            wall.elapsed().as_secs_f64()
        );
    }
    let wall_s = wall.elapsed().as_secs_f64();

    let mut upper_times = Vec::new();
    let mut lower_times: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    let mut step_times = Vec::new();
    for r in &records {
        let mut total = 0.0;
        for (n, t) in &r.decision.solve_times {
            total += t;
            if n == "upper" {
                upper_times.push(*t);
            } else if let Some(j) = names.iter().position(|s| n == &format!("lower {s}")) {
                lower_times[j].push(*t);
            }
        }
        step_times.push(total);
    }
    let fallbacks: u32 = records.iter().map(|r| r.decision.fallbacks).sum();
    let mut by_agent: Vec<(String, f64)> = Vec::new();
    for r in &records {
        for (n, v) in &r.decision.metrics {
            if let Some(agent) = n.strip_prefix("fallback ") {
                match by_agent.iter_mut().find(|(a, _)| a == agent) {
                    Some((_, c)) => *c += v,
                    None => by_agent.push((agent.to_string(), *v)),
                }
            }
        }
    }
    // Rough KPIs over the samples after the first: power deviation from the instruction and
    // the building temperature's distance to the comfort band.
    let mut dev = Vec::new();
    let mut comfort = Vec::new();
    for r in &records[1..] {
        let target = (1.0 + setup.realization.xi(r.t)) * setup.schedule.baseline_at(r.t);
        dev.push((r.y[0] - target).abs());
        comfort.push(setup.scenario.comfort.distance(r.t, r.y[1]));
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let max = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
    println!(
        "{problem}: {:.2} h from {start_h} h in {wall_s:.1} s wall ({:.1} ms per 5 s step); \
         fallbacks {fallbacks}",
        hours,
        1e3 * wall_s / records.len() as f64
    );
    println!("  fallbacks by agent: {by_agent:?}");
    println!(
        "  upper: {} solves, median {:.1} ms, p95 {:.1} ms, max {:.1} ms",
        upper_times.len(),
        1e3 * percentile(&mut upper_times.clone(), 0.5),
        1e3 * percentile(&mut upper_times.clone(), 0.95),
        1e3 * percentile(&mut upper_times, 1.0)
    );
    for (name, t) in names.iter().zip(lower_times.iter_mut()) {
        println!(
            "  lower {name}: median {:.2} ms, p95 {:.2} ms, max {:.2} ms",
            1e3 * percentile(&mut t.clone(), 0.5),
            1e3 * percentile(&mut t.clone(), 0.95),
            1e3 * percentile(t, 1.0)
        );
    }
    println!(
        "  solve time per step: median {:.1} ms, max {:.1} ms",
        1e3 * percentile(&mut step_times.clone(), 0.5),
        1e3 * percentile(&mut step_times, 1.0)
    );
    println!(
        "  |P_sl - instruction|: mean {:.3} kW, max {:.3} kW, sum*h {:.2} kWh; \
         comfort distance: mean {:.4} K, max {:.3} K, sum*h {:.3} K h",
        mean(&dev),
        max(&dev),
        dev.iter().sum::<f64>() * step / 3600.0,
        mean(&comfort),
        max(&comfort),
        comfort.iter().sum::<f64>() * step / 3600.0
    );
    Ok(())
}
