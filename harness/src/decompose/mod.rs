//! `ies decompose`: the vertical-horizontal decomposition of the paper's section 3.
//!
//! Builds the directed graph `A_e` (from the plant's exact Jacobians at the nominal point,
//! from a graph file, or from any FMI 2.0 FMU: [`fmu`]), splits it by time scale, runs
//! Algorithm 1 on the fast graph `A_f`, and also runs the other order (horizontal first) for
//! the comparison of the paper's Fig. 6. Prints the result (tables, or one JSON object with
//! `--json`) and writes the exports (JSON, CSV, DOT, SVG adjacency pictures) with `--out DIR`.
//! `--bench` runs the community-detection benchmark instead ([`bench`]).

mod bench;
mod fmu;
mod graph_file;
mod tables;

use std::io::Write;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use harness::count_arg::at_least;

use decomposition::export::{report_json, write_adjacency_svg, write_all};
use decomposition::{
    decompose, plant_system, Algorithm1Params, DecompositionError, DecompositionParams,
    TimeConstantMethod,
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
    /// Seed of Algorithm 1's random node orders (and of the benchmark's graphs).
    #[arg(
        long,
        default_value_t = 0,
        allow_negative_numbers = true,
        value_parser = at_least::<u64>(0),
    )]
    seed: u64,
    /// Upper limit N_c^u on the number of communities (0 = no limit); the paper uses 3.
    #[arg(
        long,
        alias = "max-communities",
        value_name = "N",
        default_value_t = 3,
        allow_negative_numbers = true,
        value_parser = at_least::<usize>(0),
    )]
    communities: usize,
    /// N_l^l: lower limit on the number of main loops of Algorithm 1.
    #[arg(
        long,
        default_value_t = 20,
        allow_negative_numbers = true,
        value_parser = at_least::<usize>(0),
    )]
    min_loops: usize,
    /// N_m^l: lower limit on the recurrences of the best modularity.
    #[arg(
        long,
        default_value_t = 10,
        allow_negative_numbers = true,
        value_parser = at_least::<usize>(0),
    )]
    min_recurrences: usize,
    /// Time constants for the vertical split (plant only): diagonal -1/J_ii or eigen.
    #[arg(long, value_enum, default_value_t = Tau::Diagonal)]
    time_constants: Tau,
    /// Use this graph instead of the plant: JSON (`{"nodes": [{"id", "name"?, "kind"?,
    /// "tau"?}], "edges": [{"from", "to"}]}`, `tau` in s, null = integrator) or an edge list
    /// (`from to` per line). Without time constants every state counts as fast.
    #[arg(long, value_name = "FILE", conflicts_with = "fmu")]
    graph: Option<PathBuf>,
    /// Use the graph of this FMI 2.0 FMU: from its ModelStructure dependencies, or with
    /// `--jacobian` from directional derivatives at the start point.
    #[arg(long, value_name = "FMU")]
    pub(crate) fmu: Option<PathBuf>,
    /// With --fmu: edges from fmi2GetDirectionalDerivative at the start point (through the
    /// plant's sparsity rule) instead of the structural dependencies.
    #[arg(long, requires = "fmu")]
    jacobian: bool,
    /// With --fmu: the inputs that are disturbances (default: those whose description says
    /// "disturbance").
    #[arg(long, value_name = "NAMES", value_delimiter = ',', requires = "fmu")]
    disturbances: Option<Vec<String>>,
    /// With --fmu: the controlled outputs (default: every Real output that is not a state).
    #[arg(long, value_name = "NAMES", value_delimiter = ',', requires = "fmu")]
    outputs: Option<Vec<String>>,
    /// Also draw the adjacency matrix of A_e as SVG here.
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
    /// Run the community-detection benchmark (generated graphs, references) instead.
    #[arg(long, conflicts_with_all = ["graph", "fmu"])]
    bench: bool,
    /// Options of `--bench`.
    #[command(flatten)]
    bench_options: BenchOptions,
}

/// Options of `ies decompose --bench`, refused without it.
#[derive(Debug, clap::Args)]
#[group(requires = "bench", multiple = true)]
struct BenchOptions {
    /// Benchmark graph sizes (nodes).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "1000,100000,1000000",
        allow_negative_numbers = true,
        value_parser = at_least::<usize>(1),
    )]
    sizes: Vec<usize>,
    /// Benchmark references to run beside ours (networkx, leidenalg; empty for none).
    #[arg(long, value_delimiter = ',', default_value = "networkx,leidenalg")]
    references: Vec<String>,
    /// Time limit of each reference run, s (positive).
    #[arg(long, default_value_t = 600.0, allow_negative_numbers = true)]
    reference_timeout: f64,
    /// References are skipped on graphs with more nodes than this.
    #[arg(
        long,
        default_value_t = 100_000,
        allow_negative_numbers = true,
        value_parser = at_least::<usize>(0),
    )]
    reference_max_nodes: usize,
    /// Benchmark folder (edge lists, reference labels, decompose-bench.json).
    #[arg(long, value_name = "DIR", default_value = "results/decompose-bench")]
    bench_dir: PathBuf,
}

/// Time-constant definition.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum Tau {
    Diagonal,
    Eigen,
}

/// Errors of `ies decompose`, each naming the step that failed.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A command-line value is unusable (the message says which and its range).
    #[error("{0}")]
    Usage(String),
    /// Building the plant's graph failed.
    #[error("building the plant's graph")]
    Plant(#[source] DecompositionError),
    /// Reading the graph file failed.
    #[error("reading the graph file {path}")]
    ReadGraph {
        /// The file.
        path: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The graph file is malformed.
    #[error("parsing the graph file {path}")]
    ParseGraph {
        /// The file.
        path: String,
        /// The cause.
        #[source]
        source: DecompositionError,
    },
    /// The graph file's time constants are malformed.
    #[error("reading time constants from the graph file {path}")]
    GraphTau {
        /// The file.
        path: String,
        /// The cause.
        #[source]
        source: serde_json::Error,
    },
    /// Building the FMU's graph failed.
    #[error("building the graph of the FMU {path}")]
    Fmu {
        /// The file.
        path: String,
        /// The cause.
        #[source]
        source: fmu::FmuGraphError,
    },
    /// The decomposition failed.
    #[error("decomposing the graph")]
    Decomposition(#[source] DecompositionError),
    /// Writing the exports or the picture failed.
    #[error("writing the exports")]
    Export(#[source] DecompositionError),
    /// The benchmark failed.
    #[error("running the benchmark")]
    Bench(#[source] bench::BenchError),
    /// Writing to stdout failed.
    #[error("writing the report to stdout")]
    Stdout(#[source] std::io::Error),
}

/// The benchmark, its table (or JSON) on stdout.
fn run_bench(args: &Args) -> Result<(), Error> {
    let options = &args.bench_options;
    let timeout = options.reference_timeout;
    if !(timeout > 0.0 && timeout.is_finite()) {
        return Err(Error::Usage(format!(
            "--reference-timeout {timeout} must be a positive number of seconds"
        )));
    }
    let settings = bench::BenchSettings {
        sizes: options.sizes.clone(),
        seed: args.seed,
        references: options
            .references
            .iter()
            .filter(|r| !r.is_empty())
            .cloned()
            .collect(),
        reference_timeout: Duration::from_secs_f64(timeout),
        reference_max_nodes: options.reference_max_nodes,
        dir: options.bench_dir.clone(),
    };
    let report = bench::run(&settings).map_err(Error::Bench)?;
    let mut out = std::io::stdout().lock();
    if args.json {
        serde_json::to_writer_pretty(&mut out, &report).map_err(|e| Error::Stdout(e.into()))?;
        writeln!(out).map_err(Error::Stdout)
    } else {
        bench::print_table(&mut out, &report).map_err(Error::Stdout)
    }
}

/// Runs `ies decompose`.
pub fn run(args: &Args) -> Result<(), Error> {
    if args.bench {
        return run_bench(args);
    }
    let method = match args.time_constants {
        Tau::Diagonal => TimeConstantMethod::Diagonal,
        Tau::Eigen => TimeConstantMethod::Eigen,
    };
    let start = Instant::now();
    let mut source = serde_json::json!({"kind": "plant"});
    let (graph, tau, other_tau) = match (&args.graph, &args.fmu) {
        (Some(path), _) => {
            let (g, t) = graph_file::read_graph(path)?;
            source = serde_json::json!({"kind": "graph file", "path": path});
            (g, t, None)
        }
        (None, Some(path)) => {
            let roles = fmu::Roles {
                disturbances: args.disturbances.clone(),
                outputs: args.outputs.clone(),
            };
            let f = fmu::fmu_graph(path, &roles, args.jacobian).map_err(|source| Error::Fmu {
                path: path.display().to_string(),
                source,
            })?;
            source = serde_json::json!({
                "kind": "fmu",
                "path": path,
                "model_name": f.model_name,
                "edges_from": if args.jacobian { "directional derivatives" } else { "model structure" },
                "time_constants_from": if f.tau_from_derivatives { "directional derivatives (diagonal)" } else { "none (every state fast)" },
            });
            (f.graph, f.tau, None)
        }
        (None, None) => {
            let sys = plant_system(&plant_model::Plant::default(), None).map_err(Error::Plant)?;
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
    let d = decompose(graph, &tau, &params).map_err(Error::Decomposition)?;
    let mut report = report_json(&d, other_tau.as_ref().map(|(k, t)| (*k, t.as_slice())));
    report["graph_build_seconds"] = serde_json::json!(build_seconds);
    report["params"] = serde_json::json!(params);
    report["source"] = source;
    if let Some(dir) = &args.out {
        write_all(&d, &report, dir).map_err(Error::Export)?;
    }
    if let Some(path) = &args.plot {
        write_adjacency_svg(
            &d.graph,
            Some(&d.vertical.scale),
            "Adjacency matrix A_e (row <- column)",
            path,
        )
        .map_err(Error::Export)?;
    }
    let mut out = std::io::stdout().lock();
    if args.json {
        serde_json::to_writer_pretty(&mut out, &report).map_err(|e| Error::Stdout(e.into()))?;
        writeln!(out).map_err(Error::Stdout)?;
    } else {
        tables::print_tables(&mut out, &d, build_seconds).map_err(Error::Stdout)?;
        if let Some(dir) = &args.out {
            writeln!(out, "exports written to {}", dir.display()).map_err(Error::Stdout)?;
        }
    }
    Ok(())
}
