//! One timed run of [`louvain`] on a generated planted graph, for profiling the community
//! search without the harness: `cargo run --release -p decomposition --example louvain_scale
//! -- NODES [SEED]`. Prints the search's wall and CPU time (s, CPU time from Linux
//! `/proc/thread-self/stat`, less sensitive to a loaded machine), modularity and NMI.

mod common;

use std::time::Instant;

use common::thread_cpu_seconds;
use decomposition::{
    louvain, normalized_mutual_information, planted_graph, LouvainParams, PlantedParams, WGraph,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let nodes: usize = args.next().map_or(Ok(100_000), |s| s.parse())?;
    let seed: u64 = args.next().map_or(Ok(0), |s| s.parse())?;
    let p = planted_graph(&PlantedParams::benchmark(nodes, seed))?;
    let truth: Vec<usize> = p.communities.iter().map(|&c| c as usize).collect();
    let g = WGraph::from_unit_edges(p.nodes, &p.edges)?;
    drop(p);
    let cpu0 = thread_cpu_seconds();
    let start = Instant::now();
    let r = louvain(
        &g,
        &LouvainParams {
            seed,
            ..LouvainParams::default()
        },
    );
    let seconds = start.elapsed().as_secs_f64();
    let cpu = thread_cpu_seconds().zip(cpu0).map(|(b, a)| b - a);
    let nmi = normalized_mutual_information(&r.labels, &truth)?;
    println!(
        "nodes {nodes} edges {} louvain_s {seconds:.4} cpu_s {} modularity {:.6} nmi {nmi:.4} communities {} levels {}",
        g.edge_count(),
        cpu.map_or("-".into(), |c| format!("{c:.2}")),
        r.modularity,
        r.communities,
        r.levels
    );
    Ok(())
}
