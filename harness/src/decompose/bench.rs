//! `ies decompose --bench`: the community detection at scale, beside networkx and leidenalg.
//!
//! For each size, an LFR-like directed graph with planted communities (about 13 edges per
//! node, [`planted_graph`]) is generated from the seed; our fast unfolding ([`louvain`], one
//! thread) runs on it, and the references (`tests/bench/community_reference.py`) run on the
//! same graph exported as an edge list, each killed after the time limit. Every partition is
//! scored by the same code: directed modularity (eq. 6) and NMI against the planted partition.
//! Peak memory: ours is the process's peak RSS during the search (Linux `VmHWM`, reset through
//! `/proc/self/clear_refs` before building the search's graph; it includes the generated edge
//! list), a reference's is its Python process's peak RSS. Also times Algorithm 1's full
//! protocol on the plant's 36-node fast graph.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use decomposition::{
    algorithm1, decompose, louvain, normalized_mutual_information, plant_system, planted_graph,
    Algorithm1Params, DecompositionError, DecompositionParams, LouvainParams, PlantedParams,
    WGraph,
};
use serde::Serialize;

/// Errors of the benchmark.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// Generating or searching a graph failed.
    #[error("{step}")]
    Decomposition {
        /// What was being done.
        step: String,
        /// The cause.
        #[source]
        source: DecompositionError,
    },
    /// Writing a file failed.
    #[error("writing {path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
}

/// Settings of the benchmark.
#[derive(Clone, Debug)]
pub struct BenchSettings {
    /// Graph sizes (nodes).
    pub sizes: Vec<usize>,
    /// Seed of the generator and of the node orders.
    pub seed: u64,
    /// Reference methods to run.
    pub references: Vec<String>,
    /// Time limit per reference run.
    pub reference_timeout: Duration,
    /// References are skipped above this many nodes.
    pub reference_max_nodes: usize,
    /// Folder for the edge lists, labels and the report.
    pub dir: PathBuf,
}

/// One method on one graph.
#[derive(Clone, Debug, Serialize)]
pub struct MethodFigures {
    /// Method name.
    pub method: String,
    /// Wall time of the community search, s (`None`: not run or not finished).
    pub seconds: Option<f64>,
    /// Edges per second of the search.
    pub edges_per_second: Option<f64>,
    /// Peak RSS, MB.
    pub peak_rss_mb: Option<f64>,
    /// Directed modularity of its partition.
    pub modularity: Option<f64>,
    /// NMI against the planted partition.
    pub nmi: Option<f64>,
    /// Number of communities.
    pub communities: Option<usize>,
    /// Why there are no figures, or other remarks.
    pub note: Option<String>,
}

impl MethodFigures {
    fn skipped(method: &str, note: String) -> Self {
        Self {
            method: method.into(),
            seconds: None,
            edges_per_second: None,
            peak_rss_mb: None,
            modularity: None,
            nmi: None,
            communities: None,
            note: Some(note),
        }
    }
}

/// One graph size.
#[derive(Clone, Debug, Serialize)]
pub struct SizeReport {
    /// Nodes.
    pub nodes: usize,
    /// Directed edges.
    pub edges: usize,
    /// Planted communities.
    pub planted_communities: usize,
    /// Modularity of the planted partition.
    pub planted_modularity: f64,
    /// Generation time, s.
    pub generate_seconds: f64,
    /// Time to build the search's graph (CSR) from the edge list, s.
    pub build_seconds: f64,
    /// Ours first, then the references.
    pub methods: Vec<MethodFigures>,
}

/// The benchmark's report.
#[derive(Clone, Debug, Serialize)]
pub struct BenchReport {
    /// Per graph size.
    pub sizes: Vec<SizeReport>,
    /// Algorithm 1's full protocol (N_c^u = 3, N_l^l = 20, N_m^l = 10, refinement) on the
    /// plant's fast graph: median wall time over the runs, ms.
    pub algorithm1_plant_ms: f64,
    /// Number of timed runs of it.
    pub algorithm1_plant_runs: usize,
    /// Generator settings of the largest size.
    pub generator: PlantedParams,
}

fn step(step: impl Into<String>) -> impl FnOnce(DecompositionError) -> BenchError {
    let step = step.into();
    move |source| BenchError::Decomposition { step, source }
}

/// Peak RSS of this process since the last reset, MB.
fn peak_rss_mb() -> Option<f64> {
    harness::bench::peak_rss_mb()
}

/// Resets the peak RSS to the current RSS (Linux ≥ 4.0); false where unsupported.
fn reset_peak_rss() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Algorithm 1 with the paper's settings on the plant's `A_f`, median of `runs` wall times.
fn time_algorithm1_on_plant(runs: usize) -> Result<f64, BenchError> {
    let sys = plant_system(&plant_model::Plant::default(), None).map_err(step("plant graph"))?;
    let d = decompose(
        sys.graph,
        &sys.tau_diagonal,
        &DecompositionParams::default(),
    )
    .map_err(step("plant decomposition"))?;
    let params = Algorithm1Params {
        max_communities: Some(3),
        ..Algorithm1Params::default()
    };
    let mut times = Vec::with_capacity(runs);
    for seed in 0..runs as u64 {
        let p = Algorithm1Params {
            seed,
            ..params.clone()
        };
        let start = Instant::now();
        let r = algorithm1(&d.fast_graph, &p).map_err(step("Algorithm 1 on the plant"))?;
        times.push(start.elapsed().as_secs_f64() * 1e3);
        std::hint::black_box(r);
    }
    Ok(median(times))
}

fn write_edge_list(path: &Path, edges: &[(u32, u32)]) -> Result<(), BenchError> {
    let io = |source| BenchError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut w = std::io::BufWriter::new(std::fs::File::create(path).map_err(io)?);
    for &(a, b) in edges {
        writeln!(w, "{a} {b}").map_err(io)?;
    }
    w.flush().map_err(io)
}

fn python() -> PathBuf {
    std::env::var_os("IES_PYTHON").map_or_else(
        || {
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../.venv/bin/python")
                .canonicalize()
                .unwrap_or_else(|_| PathBuf::from("python3"))
        },
        PathBuf::from,
    )
}

/// Runs one reference method; its labels are scored on `g` against `truth`.
fn run_reference(
    method: &str,
    edges_file: &Path,
    g: &WGraph,
    truth: &[usize],
    settings: &BenchSettings,
) -> MethodFigures {
    let script =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/bench/community_reference.py");
    let labels_file = settings
        .dir
        .join(format!("labels-{method}-{}.txt", g.node_count()));
    let child = Command::new(python())
        .arg(&script)
        .arg("--edges")
        .arg(edges_file)
        .arg("--nodes")
        .arg(g.node_count().to_string())
        .arg("--method")
        .arg(method)
        .arg("--labels")
        .arg(&labels_file)
        .arg("--seed")
        .arg(settings.seed.to_string())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn();
    let mut child = match child {
        Ok(c) => c,
        Err(e) => return MethodFigures::skipped(method, format!("could not start Python: {e}")),
    };
    let start = Instant::now();
    loop {
        match child.try_wait() {
            Ok(Some(_)) => break,
            Ok(None) if start.elapsed() > settings.reference_timeout => {
                // Ignoring a failed kill: the child may have exited in between.
                let _ = child.kill();
                let _ = child.wait();
                return MethodFigures::skipped(
                    method,
                    format!(
                        "did not finish within the {:.0} s limit",
                        settings.reference_timeout.as_secs_f64()
                    ),
                );
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(100)),
            Err(e) => return MethodFigures::skipped(method, format!("waiting failed: {e}")),
        }
    }
    let out = match child.wait_with_output() {
        Ok(o) => o,
        Err(e) => return MethodFigures::skipped(method, format!("reading its output failed: {e}")),
    };
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        let last = err.lines().last().unwrap_or("").to_string();
        return MethodFigures::skipped(method, format!("failed ({}): {last}", out.status));
    }
    let parsed: serde_json::Value = match serde_json::from_slice(&out.stdout) {
        Ok(v) => v,
        Err(e) => return MethodFigures::skipped(method, format!("unreadable report: {e}")),
    };
    let labels: Option<Vec<usize>> = std::fs::read_to_string(&labels_file)
        .ok()
        .and_then(|t| t.lines().map(|l| l.trim().parse().ok()).collect());
    let Some(labels) = labels.filter(|l| l.len() == g.node_count()) else {
        return MethodFigures::skipped(method, "labels missing or of the wrong length".into());
    };
    let seconds = parsed["seconds"].as_f64();
    MethodFigures {
        method: method.into(),
        seconds,
        edges_per_second: seconds.map(|s| g.edge_count() as f64 / s),
        peak_rss_mb: parsed["peak_rss_mb"].as_f64(),
        modularity: Some(g.modularity(&labels)),
        nmi: normalized_mutual_information(&labels, truth).ok(),
        communities: labels.iter().max().map(|m| m + 1),
        note: None,
    }
}

/// Our search on one size.
fn bench_size(nodes: usize, settings: &BenchSettings) -> Result<SizeReport, BenchError> {
    let params = PlantedParams::benchmark(nodes, settings.seed);
    let start = Instant::now();
    let planted = planted_graph(&params).map_err(step(format!("generating {nodes} nodes")))?;
    let generate_seconds = start.elapsed().as_secs_f64();
    let truth: Vec<usize> = planted.communities.iter().map(|&c| c as usize).collect();
    let peak_resettable = reset_peak_rss();
    let start = Instant::now();
    let g = WGraph::from_unit_edges(planted.nodes, &planted.edges)
        .map_err(step(format!("building the CSR graph of {nodes} nodes")))?;
    let build_seconds = start.elapsed().as_secs_f64();
    let start = Instant::now();
    let r = louvain(
        &g,
        &LouvainParams {
            seed: settings.seed,
            ..LouvainParams::default()
        },
    );
    let seconds = start.elapsed().as_secs_f64();
    let ours = MethodFigures {
        method: "ours (fast unfolding, 1 thread)".into(),
        seconds: Some(seconds),
        edges_per_second: Some(g.edge_count() as f64 / seconds),
        peak_rss_mb: peak_rss_mb(),
        modularity: Some(r.modularity),
        nmi: normalized_mutual_information(&r.labels, &truth).ok(),
        communities: Some(r.communities),
        note: (!peak_resettable).then(|| "peak RSS of the whole process (no reset)".into()),
    };
    let mut methods = vec![ours];
    if !settings.references.is_empty() {
        if nodes > settings.reference_max_nodes {
            for m in &settings.references {
                methods.push(MethodFigures::skipped(
                    m,
                    format!(
                        "skipped above {} nodes (--reference-max-nodes)",
                        settings.reference_max_nodes
                    ),
                ));
            }
        } else {
            let edges_file = settings.dir.join(format!("edges-{nodes}.txt"));
            write_edge_list(&edges_file, &planted.edges)?;
            for m in &settings.references {
                eprintln!("{nodes} nodes: running {m} ...");
                methods.push(run_reference(m, &edges_file, &g, &truth, settings));
            }
        }
    }
    Ok(SizeReport {
        nodes,
        edges: g.edge_count(),
        planted_communities: planted.community_count,
        planted_modularity: g.modularity(&truth),
        generate_seconds,
        build_seconds,
        methods,
    })
}

/// Runs the benchmark.
pub fn run(settings: &BenchSettings) -> Result<BenchReport, BenchError> {
    std::fs::create_dir_all(&settings.dir).map_err(|source| BenchError::Io {
        path: settings.dir.clone(),
        source,
    })?;
    let runs = 200;
    let algorithm1_plant_ms = time_algorithm1_on_plant(runs)?;
    let mut sizes = Vec::new();
    for &n in &settings.sizes {
        eprintln!("{n} nodes: generating and searching ...");
        sizes.push(bench_size(n, settings)?);
    }
    let report = BenchReport {
        sizes,
        algorithm1_plant_ms,
        algorithm1_plant_runs: runs,
        generator: PlantedParams::benchmark(
            settings.sizes.iter().copied().max().unwrap_or(0),
            settings.seed,
        ),
    };
    let path = settings.dir.join("decompose-bench.json");
    let text = serde_json::to_string_pretty(&report).map_err(|e| BenchError::Io {
        path: path.clone(),
        source: e.into(),
    })?;
    std::fs::write(&path, text).map_err(|source| BenchError::Io { path, source })?;
    Ok(report)
}

fn cell(v: Option<f64>, digits: usize) -> String {
    v.map_or("-".into(), |x| format!("{x:.digits$}"))
}

/// The report as a table.
pub fn print_table(out: &mut impl Write, r: &BenchReport) -> std::io::Result<()> {
    writeln!(
        out,
        "Algorithm 1, full protocol on the plant's A_f (36 nodes): {:.3} ms (median of {} seeds)",
        r.algorithm1_plant_ms, r.algorithm1_plant_runs
    )?;
    for s in &r.sizes {
        writeln!(
            out,
            "\n{} nodes, {} edges, {} planted communities (planted M = {:.4}); generated in {:.2} s, CSR built in {:.2} s",
            s.nodes, s.edges, s.planted_communities, s.planted_modularity, s.generate_seconds, s.build_seconds
        )?;
        writeln!(
            out,
            "  {:<34} {:>9} {:>12} {:>9} {:>9} {:>7} {:>7}",
            "method", "time s", "edges/s", "peak MB", "M", "NMI", "comms"
        )?;
        for m in &s.methods {
            writeln!(
                out,
                "  {:<34} {:>9} {:>12} {:>9} {:>9} {:>7} {:>7}{}",
                m.method,
                cell(m.seconds, 3),
                cell(m.edges_per_second, 0),
                cell(m.peak_rss_mb, 0),
                cell(m.modularity, 5),
                cell(m.nmi, 4),
                m.communities.map_or("-".into(), |c| c.to_string()),
                m.note
                    .as_ref()
                    .map_or(String::new(), |n| format!("  ({n})"))
            )?;
        }
    }
    Ok(())
}
