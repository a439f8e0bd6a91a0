//! Algorithm 1's full protocol (N_c^u = 3, N_l^l = 20, N_m^l = 10, refinement) on the plant's
//! fast graph `A_f`, for profiling without the harness: `cargo run --release -p decomposition
//! --example algorithm1_plant -- [RUNS]`. Prints the median wall time over the seeds
//! `0..RUNS` and the thread's CPU time per run (Linux), and the communities found.

mod common;

use std::time::Instant;

use common::thread_cpu_seconds;
use decomposition::{algorithm1, decompose, plant_system, Algorithm1Params, DecompositionParams};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let runs: usize = std::env::args().nth(1).map_or(Ok(200), |s| s.parse())?;
    let sys = plant_system(&plant_model::Plant::default(), None)?;
    let d = decompose(
        sys.graph,
        &sys.tau_diagonal,
        &DecompositionParams::default(),
    )?;
    let mut times = Vec::with_capacity(runs);
    let mut modularity = Vec::with_capacity(runs);
    let cpu0 = thread_cpu_seconds();
    for seed in 0..runs as u64 {
        let p = Algorithm1Params {
            max_communities: Some(3),
            seed,
            ..Algorithm1Params::default()
        };
        let start = Instant::now();
        let r = algorithm1(&d.fast_graph, &p)?;
        times.push(start.elapsed().as_secs_f64() * 1e3);
        modularity.push(r.modularity);
    }
    let cpu = thread_cpu_seconds()
        .zip(cpu0)
        .map(|(b, a)| (b - a) * 1e3 / runs as f64);
    times.sort_by(f64::total_cmp);
    let best = modularity.iter().copied().fold(f64::MIN, f64::max);
    let at_best = modularity
        .iter()
        .filter(|&&m| (m - best).abs() < 1e-12)
        .count();
    println!(
        "median_ms {:.4} cpu_ms_per_run {} best_modularity {best:.6} runs_at_best {at_best}/{runs}",
        times[times.len() / 2],
        cpu.map_or("-".into(), |c| format!("{c:.4}"))
    );
    Ok(())
}
