//! `ies decompose`: the vertical-horizontal decomposition of the paper's section 3.
//!
//! Builds the directed graph `A_e` (from the plant's exact Jacobians at the nominal point, or
//! from a graph file), splits it by time scale, runs Algorithm 1 on the fast graph `A_f`, and
//! also runs the other order (horizontal first) for the comparison of the paper's Fig. 6.
//! Prints the result (tables, or one JSON object with `--json`) and writes the exports
//! (JSON, CSV, DOT, SVG adjacency pictures) with `--out DIR`.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use decomposition::export::{report_json, write_adjacency_svg, write_all};
use decomposition::{
    decompose, plant_system, Algorithm1Params, Decomposition, DecompositionError,
    DecompositionParams, Graph, NodeKind, Subsystem, TimeConstantMethod,
};

/// Arguments of `ies decompose`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Print one JSON object instead of tables.
    #[arg(long)]
    json: bool,
    /// Write the exports (decomposition.json, graph.json, nodes/edges CSV, DOT, SVG) here.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Seed of Algorithm 1's random node orders.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Upper limit N_c^u on the number of communities (0 = no limit); the paper uses 3.
    #[arg(long, alias = "max-communities", value_name = "N", default_value_t = 3)]
    communities: usize,
    /// N_l^l: lower limit on the number of main loops of Algorithm 1.
    #[arg(long, default_value_t = 20)]
    min_loops: usize,
    /// N_m^l: lower limit on the recurrences of the best modularity.
    #[arg(long, default_value_t = 10)]
    min_recurrences: usize,
    /// Time constants for the vertical split (plant only): diagonal -1/J_ii or eigen.
    #[arg(long, value_enum, default_value_t = Tau::Diagonal)]
    time_constants: Tau,
    /// Use this graph instead of the plant: JSON (`{"nodes": [{"id", "name"?, "kind"?,
    /// "tau"?}], "edges": [{"from", "to"}]}`, `tau` in s, null = integrator) or an edge list
    /// (`from to` per line). Without time constants every state counts as fast.
    #[arg(long, value_name = "FILE")]
    graph: Option<PathBuf>,
    /// Also draw the adjacency matrix of A_e as SVG here.
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
}

/// Time-constant definition.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum Tau {
    Diagonal,
    Eigen,
}

/// Errors of `ies decompose`.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The decomposition failed.
    #[error("decomposition")]
    Decomposition(#[from] DecompositionError),
    /// Reading the graph file or writing the report failed.
    #[error("I/O on {path}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// Writing to stdout failed.
    #[error("writing the report")]
    Stdout(#[from] std::io::Error),
    /// The graph file's JSON is malformed.
    #[error("reading time constants from the graph file")]
    Json(#[from] serde_json::Error),
}

/// Reads a graph file and the states' time constants it may carry.
fn read_graph(path: &Path) -> Result<(Graph, Vec<Option<f64>>), Error> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.display().to_string(),
        source,
    })?;
    let is_json = path.extension().is_some_and(|e| e == "json");
    let graph = if is_json {
        Graph::from_json_str(&text)?
    } else {
        Graph::from_edge_list(&text)?
    };
    let mut tau: Vec<Option<f64>> = vec![Some(1.0); graph.nodes_of(NodeKind::State).len()];
    if is_json {
        let value: serde_json::Value = serde_json::from_str(&text)?;
        let states = graph.nodes_of(NodeKind::State);
        if let Some(nodes) = value.get("nodes").and_then(|n| n.as_array()) {
            for node in nodes {
                let (Some(id), Some(t)) =
                    (node.get("id").and_then(|v| v.as_str()), node.get("tau"))
                else {
                    continue;
                };
                if let Some(k) = graph
                    .find(id)
                    .and_then(|i| states.iter().position(|&s| s == i))
                {
                    tau[k] = t.as_f64();
                }
            }
        }
    }
    Ok((graph, tau))
}

/// Runs `ies decompose`.
pub fn run(args: &Args) -> Result<(), Error> {
    let method = match args.time_constants {
        Tau::Diagonal => TimeConstantMethod::Diagonal,
        Tau::Eigen => TimeConstantMethod::Eigen,
    };
    let start = Instant::now();
    let (graph, tau, other_tau) = match &args.graph {
        Some(path) => {
            let (g, t) = read_graph(path)?;
            (g, t, None)
        }
        None => {
            let sys = plant_system(&plant_model::Plant::default(), None)?;
            let (used, other, key) = match method {
                TimeConstantMethod::Diagonal => (sys.tau_diagonal, sys.tau_eigen, "tau_eigen"),
                TimeConstantMethod::Eigen => (sys.tau_eigen, sys.tau_diagonal, "tau_diagonal"),
            };
            (sys.graph, used, Some((key, other)))
        }
    };
    let build_seconds = start.elapsed().as_secs_f64();
    let params = DecompositionParams {
        community: Algorithm1Params {
            max_communities: (args.communities > 0).then_some(args.communities),
            min_loops: args.min_loops,
            min_recurrences: args.min_recurrences,
            seed: args.seed,
            ..Algorithm1Params::default()
        },
        ..DecompositionParams::default()
    };
    let d = decompose(graph, &tau, &params)?;
    let mut report = report_json(&d, other_tau.as_ref().map(|(k, t)| (*k, t.as_slice())));
    report["graph_build_seconds"] = serde_json::json!(build_seconds);
    report["params"] = serde_json::json!(params);
    if let Some(dir) = &args.out {
        write_all(&d, &report, dir)?;
    }
    if let Some(path) = &args.plot {
        write_adjacency_svg(
            &d.graph,
            Some(&d.vertical.scale),
            "Adjacency matrix A_e (row <- column)",
            path,
        )?;
    }
    let mut out = std::io::stdout().lock();
    if args.json {
        serde_json::to_writer_pretty(&mut out, &report)?;
        writeln!(out)?;
    } else {
        print_tables(&mut out, &d, build_seconds)?;
        if let Some(dir) = &args.out {
            writeln!(out, "exports written to {}", dir.display())?;
        }
    }
    Ok(())
}

fn join(d: &Decomposition, nodes: &[usize]) -> String {
    d.ids(nodes).join(", ")
}

fn print_subsystems(
    out: &mut impl Write,
    d: &Decomposition,
    subs: &[Subsystem],
) -> std::io::Result<()> {
    for s in subs {
        writeln!(out, "  {} ({:?})", s.name, s.scale)?;
        writeln!(out, "    states   {}", join(d, &s.states))?;
        writeln!(out, "    inputs   {}", join(d, &s.inputs))?;
        if !s.disturbances.is_empty() {
            writeln!(out, "    disturb. {}", join(d, &s.disturbances))?;
        }
        writeln!(out, "    outputs  {}", join(d, &s.outputs))?;
        writeln!(out, "    x-bar    {}", join(d, &s.coupled_states))?;
        writeln!(out, "    u-bar    {}", join(d, &s.coupled_inputs))?;
        if !s.coupled_disturbances.is_empty() {
            writeln!(out, "    w-bar    {}", join(d, &s.coupled_disturbances))?;
        }
    }
    Ok(())
}

fn print_tables(
    out: &mut impl Write,
    d: &Decomposition,
    build_seconds: f64,
) -> std::io::Result<()> {
    let g = &d.graph;
    let v = &d.vertical;
    writeln!(
        out,
        "graph A_e: {} nodes, {} edges (built in {:.1} ms); A_f: {} edges",
        g.node_count(),
        g.edge_count(),
        build_seconds * 1e3,
        d.fast_graph.edge_count()
    )?;
    writeln!(out, "\ntime constants (s):")?;
    for t in &v.time_constants {
        let tau = t
            .tau
            .map_or("inf (not decaying)".to_string(), |x| format!("{x:.4}"));
        writeln!(
            out,
            "  {:<5} {:<8} {:>20}  {:?}",
            t.id,
            g.nodes()[t.node].name,
            tau,
            t.scale
        )?;
    }
    if let Some((lo, hi)) = v.gap {
        writeln!(
            out,
            "largest gap: {lo:.4} s .. {hi:.4} s (ratio {:.1})",
            hi / lo
        )?;
    }
    if let (Some((f, tf)), Some((s, ts)), Some(eps)) = (v.tau_fast, v.tau_slow, v.epsilon) {
        writeln!(
            out,
            "epsilon = tau_f / tau_s = {tf:.4} ({}) / {ts:.4} ({}) = {eps:.5}",
            g.nodes()[f].id,
            g.nodes()[s].id
        )?;
    }
    writeln!(out, "x_s = {{{}}}", join(d, &v.slow_states))?;
    writeln!(out, "x_f = {{{}}}", join(d, &v.fast_states))?;
    writeln!(
        out,
        "u_s = {{{}}}, u_f = {{{}}}",
        join(d, &v.slow_inputs),
        join(d, &v.fast_inputs)
    )?;
    writeln!(
        out,
        "y_s = {{{}}}, y_f = {{{}}}",
        join(d, &v.slow_outputs),
        join(d, &v.fast_outputs)
    )?;
    let h = &d.horizontal;
    writeln!(
        out,
        "\nAlgorithm 1 on A_f: M = {:.4} with {} communities ({} loops, {} recurrences, {:.3} ms); Step 2.2 alone: M = {:.4}, {} communities",
        h.modularity,
        h.communities.len(),
        h.loops,
        h.recurrences,
        d.horizontal_seconds * 1e3,
        h.unconstrained_modularity,
        h.unconstrained_communities
    )?;
    for (k, c) in h.communities.iter().enumerate() {
        writeln!(out, "  community {}: {}", k + 1, join(d, c))?;
    }
    writeln!(out, "  isolated: {}", join(d, &h.isolated))?;
    writeln!(
        out,
        "\nsubsystems, vertical first (eq. 3 and eq. 9; fast outputs shared, Remark 1):"
    )?;
    print_subsystems(out, d, &d.subsystems)?;
    let hf = &d.horizontal_first;
    writeln!(
        out,
        "\nhorizontal first: Algorithm 1 on A_e: M = {:.4} with {} communities",
        hf.modularity,
        hf.communities.len()
    )?;
    for (k, c) in hf.communities.iter().enumerate() {
        writeln!(out, "  community {}: {}", k + 1, join(d, c))?;
    }
    writeln!(
        out,
        "subsystems, horizontal first (each community split by time scale):"
    )?;
    print_subsystems(out, d, &d.horizontal_first_subsystems)?;
    let (a, b) = (&d.comparison.vertical_first, &d.comparison.horizontal_first);
    writeln!(
        out,
        "\ncomparison (paper Fig. 6)        vertical first   horizontal first"
    )?;
    writeln!(
        out,
        "  subsystems                     {:>14}   {:>16}",
        a.subsystems, b.subsystems
    )?;
    writeln!(
        out,
        "  states per subsystem           {:>14}   {:>16}",
        format!("{:?}", a.states_per_subsystem),
        format!("{:?}", b.states_per_subsystem)
    )?;
    writeln!(
        out,
        "  subsystems with slow states    {:>14}   {:>16}",
        a.slow_subsystems, b.slow_subsystems
    )?;
    writeln!(
        out,
        "  single-state subsystems        {:>14}   {:>16}",
        a.single_state_subsystems, b.single_state_subsystems
    )?;
    writeln!(
        out,
        "  communities mixing time scales {:>14}   {:>16}",
        a.mixed_time_scale_communities, b.mixed_time_scale_communities
    )?;
    writeln!(
        out,
        "  coupling edges                 {:>14}   {:>16}",
        a.coupling_edges, b.coupling_edges
    )?;
    writeln!(
        out,
        "  coupling links (pairs)         {:>14}   {:>16}",
        a.coupling_links, b.coupling_links
    )?;
    Ok(())
}
