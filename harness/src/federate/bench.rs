//! `ies federate --bench N` and `--bench-sites LIST`: what the federation costs against the
//! in-process closed loop, and what a site costs.

use std::path::{Path, PathBuf};

use federation::site::SiteError;
use scenario::Case;

use super::local::local;
use super::{site, window, Args, FederateCliError};
use crate::interrupt::Interrupt;
use crate::progress::ProgressMode;
use crate::run::{self, Kind, Study};

/// The closed loop of `problem` in a results folder: its wall time (s), coordination rounds
/// (0 for a controller that does not iterate) and samples.
fn loop_figures(dir: &Path, problem: &str) -> Result<(f64, f64, u64), FederateCliError> {
    // The one realization's folder, <dir>/seed_<seed>.
    let realization = std::fs::read_dir(dir)
        .ok()
        .and_then(|entries| {
            entries.filter_map(Result::ok).map(|e| e.path()).find(|p| {
                p.file_name()
                    .is_some_and(|n| n.to_string_lossy().starts_with("seed_"))
            })
        })
        .unwrap_or_else(|| dir.to_path_buf());
    let path = realization.join("summary.json");
    let bad = |e: String| FederateCliError::Usage(format!("{}: {e}", path.display()));
    let read = |p: PathBuf| -> Result<serde_json::Value, FederateCliError> {
        let text = std::fs::read_to_string(&p).map_err(|e| bad(e.to_string()))?;
        serde_json::from_str(&text).map_err(|e| bad(e.to_string()))
    };
    let v = read(path.clone())?;
    let timings = read(realization.join("timings.json"))?;
    let p = &v["problems"][problem];
    let num = |x: &serde_json::Value| {
        x.as_f64()
            .ok_or_else(|| bad(format!("{problem} figures missing")))
    };
    let wall = num(&timings[problem]["wall_time_s"])?;
    let iterations = &p["iterations"];
    let rounds = match (iterations["mean"].as_f64(), iterations["calls"].as_f64()) {
        (Some(mean), Some(calls)) => mean * calls,
        _ => 0.0,
    };
    Ok((wall, rounds, p["steps"].as_u64().unwrap_or(0)))
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// `--bench`: the federation's overhead against the in-process controller (`--problems`, P1 by
/// default) on the same window.
pub fn overhead(args: &Args, repeats: usize) -> Result<(), FederateCliError> {
    let problem = super::federated_problem(args)?;
    let name = problem.name();
    let root = args.out.clone().unwrap_or_else(|| {
        std::env::temp_dir().join(format!("ies-federate-bench-{}", std::process::id()))
    });
    let (t0, duration) = window(args)?;
    let site = site(args)?;
    // Fails before the in-process runs when HELICS is missing.
    federation::helics::Helics::load()?;
    let (mut in_walls, mut fed_walls, mut rounds, mut samples) = (Vec::new(), Vec::new(), 0.0, 0);
    let mut peaks = Vec::new();
    for rep in 0..repeats.max(1) {
        let in_dir = root.join(format!("inprocess_{rep}"));
        run::execute(&Study {
            case: Case::from_number(args.case).map_err(SiteError::from)?,
            kinds: vec![Kind::Problem(problem)],
            seeds: vec![site.seed],
            start_s: t0,
            duration_s: duration,
            fmu: run::locate_fmu(args.fmu.as_deref())?,
            out: in_dir.clone(),
            progress: ProgressMode::Hidden,
            jobs: None,
            shard: None,
            interrupt: Interrupt::new(),
            step_timeout_s: 600.0,
            preview: scenario::Preview::Forecast,
            scenario: scenario::DEFAULT_SCENARIO.into(),
            qp_path: None,
        })?;
        let fed_dir = root.join(format!("federated_{rep}"));
        let fed_args = Args {
            out: Some(fed_dir.clone()),
            local: true,
            bench: None,
            ..args.clone()
        };
        let reports = local(&fed_args)?.children;
        let (w_in, r_in, n) = loop_figures(&in_dir, name)?;
        let (w_fed, r_fed, _) = loop_figures(&fed_dir, name)?;
        if r_in != r_fed {
            return Err(FederateCliError::Usage(format!(
                "the runs differ: {r_in} rounds in-process, {r_fed} federated"
            )));
        }
        in_walls.push(w_in);
        fed_walls.push(w_fed);
        rounds = r_fed;
        samples = n;
        peaks = reports;
    }
    let (w_in, w_fed) = (median(in_walls), median(fed_walls));
    let n = samples.max(1) as f64;
    println!(
        "{name} {:.2} h from {:.2} h, {samples} samples, {rounds:.0} coordination rounds, median of {} runs:",
        duration / 3600.0,
        t0 / 3600.0,
        repeats.max(1)
    );
    println!(
        "  in-process closed loop {w_in:.2} s ({:.2} ms per sample)",
        1e3 * w_in / n
    );
    println!(
        "  federated closed loop  {w_fed:.2} s ({:.2} ms per sample)",
        1e3 * w_fed / n
    );
    if rounds > 0.0 {
        println!(
            "  federation overhead    {:.2} ms per sample, {:.3} ms per coordination round",
            1e3 * (w_fed - w_in) / n,
            1e3 * (w_fed - w_in) / rounds
        );
    } else {
        println!(
            "  federation overhead    {:.2} ms per sample",
            1e3 * (w_fed - w_in) / n
        );
    }
    for r in &peaks {
        println!(
            "  {:>6} peak memory {:.0} MB",
            r.label,
            r.peak_rss_kb as f64 / 1024.0
        );
    }
    println!("(results in {})", root.display());
    Ok(())
}

/// The closed loop's wall time of a site's plant (its `kpis.json`).
fn site_loop_s(dir: &Path) -> Result<f64, FederateCliError> {
    let path = dir.join("kpis.json");
    let bad = |e: String| FederateCliError::Usage(format!("{}: {e}", path.display()));
    let text = std::fs::read_to_string(&path).map_err(|e| bad(e.to_string()))?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
    v["wall_time_s"]
        .as_f64()
        .ok_or_else(|| bad("no wall_time_s".into()))
}

/// `--bench-sites LIST`: `--local --sites N` for each N; wall time per simulated hour and the
/// peak memory of the whole process tree.
pub fn sites(args: &Args, list: &str) -> Result<(), FederateCliError> {
    let counts: Vec<usize> = list
        .split(',')
        .map(|s| s.trim().parse::<usize>().ok().filter(|&n| n >= 1))
        .collect::<Option<_>>()
        .ok_or_else(|| {
            FederateCliError::Usage(format!("--bench-sites {list}: expected N,N,..."))
        })?;
    let root = args.out.clone().unwrap_or_else(|| {
        std::env::temp_dir().join(format!("ies-federate-sites-{}", std::process::id()))
    });
    let (t0, duration) = window(args)?;
    let hours = duration / 3600.0;
    federation::helics::Helics::load()?;
    let mut rows = Vec::new();
    for &n in &counts {
        let out = root.join(format!("sites_{n}"));
        let run = local(&Args {
            out: Some(out.clone()),
            local: true,
            sites: Some(n),
            bench: None,
            bench_sites: None,
            ..args.clone()
        })?;
        let mut loops = Vec::new();
        for i in 0..n {
            loops.push(site_loop_s(&super::sites::site_dir(&out, i))?);
        }
        let loop_s = loops.iter().copied().fold(0.0, f64::max);
        let wall = run.wall.as_secs_f64();
        let mb = run.peak_tree_rss_kb as f64 / 1024.0;
        let line = format!(
            "| {n} | {} | {wall:.1} | {:.1} | {loop_s:.1} | {:.1} | {mb:.0} | {:.0} |",
            run.children.len(),
            wall / hours,
            loop_s / hours,
            mb / n as f64
        );
        eprintln!("{line}");
        rows.push(line);
    }
    println!(
        "P1 sites under one aggregator, {hours:.3} h from {:.2} h each, every federate its own \
         process, broker on 127.0.0.1:",
        t0 / 3600.0
    );
    println!(
        "| sites | processes | wall s | wall s per simulated h | closed loop s | closed loop s \
         per simulated h | peak memory of the tree MB | MB per site |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for r in rows {
        println!("{r}");
    }
    println!("(wall: broker start to the last exit, with every process's set-up; closed loop: the slowest site's plant from joining to its report; results in {})", root.display());
    Ok(())
}
