//! From a study folder's run files to its summaries, tables and figures.
//!
//! Everything here reads the runs back from their files (`<controller>.run.json` and the CSV,
//! [`crate::report::read_csv`]), whichever process wrote them: one `ies run`, or the shards that
//! `ies merge` joins, give the same `summary.json` and `tables.md`. Wall-clock measurements go
//! to `timings.json` only.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use scenario::Scenario;
use serde::Serialize;

use crate::closed_loop::RunOutput;
use crate::error::{ReadFileError, StudyError};
use crate::kpi::percent_of;
use crate::layout::{csv_path, read_run_file, run_file_path, StudyDef};
use crate::outdir::{write_atomic, write_json, Staging};
use crate::results::{Kind, ProblemSummary, RunTimings, Summary};
use crate::stats::CapacityStats;
use crate::{plots, report, tables};

/// One realization (seed, capacity) as aggregated.
pub struct Realization {
    /// Seed.
    pub seed: u64,
    /// Capacity c.
    pub capacity: f64,
    /// Its folder.
    pub dir: PathBuf,
    /// Its summary (also in `dir/summary.json`).
    pub summary: Summary,
    /// The runs that produced records, in study order.
    pub runs: Vec<(Kind, RunOutput)>,
}

/// A study as aggregated.
pub struct Aggregate {
    /// Every realization, seeds outer, capacities inner.
    pub realizations: Vec<Realization>,
    /// Statistics per capacity.
    pub stats: Vec<CapacityStats>,
    /// Runs that did not complete, one line each.
    pub incomplete: Vec<String>,
}

/// One run in the study's `summary.json`.
#[derive(Debug, Serialize)]
struct RunEntry {
    seed: u64,
    capacity: f64,
    controller: String,
    preview: String,
    complete: bool,
    end: String,
    /// Controller calls that failed and were replaced by the held input.
    controller_fallbacks: u64,
    /// QPs the condensed path did not solve and sent to clarabel.
    qp_fallbacks: u64,
}

/// The study's `summary.json`.
#[derive(Serialize)]
struct StudySummary<'a> {
    case: u32,
    seeds: &'a [u64],
    controllers: &'a [String],
    preview: &'a str,
    /// The QP path of the controllers' MPCs.
    qp_path: &'a str,
    start_h: f64,
    hours: f64,
    step_s: f64,
    fmu_guid: &'a str,
    /// Whether every run completed (statistics use only completed runs).
    complete: bool,
    /// One capacity: its statistics at the top.
    #[serde(flatten)]
    single: Option<&'a CapacityStats>,
    /// A sweep: the statistics per capacity.
    #[serde(skip_serializing_if = "Option::is_none")]
    capacities: Option<&'a [CapacityStats]>,
    runs: Vec<RunEntry>,
}

/// A capacity's `summary.json` in a sweep.
#[derive(Serialize)]
struct CapacitySummary<'a> {
    case: u32,
    seeds: &'a [u64],
    complete: bool,
    #[serde(flatten)]
    stats: &'a CapacityStats,
}

fn read_err(path: &Path, source: impl Into<ReadFileError>) -> StudyError {
    StudyError::Read {
        path: path.to_path_buf(),
        source: source.into(),
    }
}

fn plot_err(path: &Path, source: Box<dyn std::error::Error + Send + Sync>) -> StudyError {
    StudyError::Plot {
        path: path.to_path_buf(),
        source,
    }
}

/// Reads, summarizes and writes one realization's folder.
fn realization(
    def: &StudyDef,
    out: &Path,
    scenario: &Scenario,
    seed: u64,
    capacity: f64,
    entries: &mut Vec<RunEntry>,
) -> Result<(Realization, BTreeMap<String, RunTimings>), StudyError> {
    let dir = def.realization_dir(out, seed, capacity);
    let mut problems = BTreeMap::new();
    let mut incomplete = BTreeMap::new();
    let mut errors = BTreeMap::new();
    let mut timings = BTreeMap::new();
    let mut runs = Vec::new();
    for kind in def.kinds()? {
        let name = kind.name().to_string();
        let file_path = run_file_path(&dir, kind);
        let Some(file) = read_run_file(&file_path)? else {
            errors.insert(name.clone(), "did not run".to_string());
            entries.push(RunEntry {
                seed,
                capacity,
                controller: name,
                preview: def.preview.clone(),
                complete: false,
                end: "did not run".into(),
                controller_fallbacks: 0,
                qp_fallbacks: 0,
            });
            continue;
        };
        entries.push(RunEntry {
            seed,
            capacity,
            controller: name.clone(),
            preview: file.preview.clone(),
            complete: file.complete,
            end: file.end.clone(),
            controller_fallbacks: file.controller_fallbacks,
            qp_fallbacks: file.qp_fallbacks,
        });
        let Some(kpis) = file.kpis else {
            errors.insert(name, file.end);
            continue;
        };
        let path = csv_path(&dir, kind);
        let csv = std::fs::File::open(&path).map_err(|e| read_err(&path, e))?;
        let run = report::read_csv(&name, kpis, std::io::BufReader::new(csv))
            .map_err(|e| read_err(&path, e))?;
        if !file.complete {
            incomplete.insert(name.clone(), file.end.clone());
        }
        problems.insert(name.clone(), ProblemSummary::of(&run));
        timings.insert(name, RunTimings::of(&run, file.wall_time_s));
        runs.push((kind, run));
    }
    if let Some(p4) = problems.get("P4").map(|s| s.kpis.e_glb) {
        for s in problems.values_mut() {
            s.percent_of_p4 = Some(percent_of(s.kpis.e_glb, p4));
        }
    }
    let summary = Summary {
        case: def.case,
        capacity,
        seed,
        preview: def.preview.clone(),
        fmu_guid: def.fmu_guid.clone(),
        start_h: def.start_h,
        hours: def.hours,
        step_s: def.step_s,
        complete: incomplete.is_empty() && errors.is_empty(),
        problems,
        incomplete,
        errors,
    };
    let staging = Staging::new(&dir)?;
    let s = staging.path();
    write_json(&s.join("summary.json"), &summary)?;
    write_atomic(
        &s.join("tables.md"),
        tables::capacity_tables(&summary).as_bytes(),
    )?;
    write_json(&s.join("timings.json"), &timings)?;
    write_atomic(
        &s.join("timings.md"),
        tables::timing_tables(&summary, &timings).as_bytes(),
    )?;
    if !runs.is_empty() {
        plots::capacity_figures(s, &runs, scenario, &summary).map_err(|e| plot_err(&dir, e))?;
    }
    staging.commit()?;
    // The results page reads the committed folder (settings.json, timings.json).
    crate::page::write_capacity(&dir, &summary, &runs, scenario)?;
    Ok((
        Realization {
            seed,
            capacity,
            dir,
            summary,
            runs,
        },
        timings,
    ))
}

/// Every controller's largest deviation |P_sl - I| (time, kW) in its run of the first seed at
/// c = 30 % (the paper's infeasible instruction, [`tables::claims`]).
fn peaks_at_30(def: &StudyDef, realizations: &[Realization]) -> Vec<tables::claims::Peak> {
    let Some(r) = realizations
        .iter()
        .find(|r| r.seed == def.seeds[0] && (r.capacity - 0.30).abs() < 1e-9)
    else {
        return Vec::new();
    };
    r.runs
        .iter()
        .filter_map(|(kind, run)| {
            run.records
                .iter()
                .skip(1)
                .map(|rec| (rec.time, (rec.p_sl - rec.instruction_kw).abs()))
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(t, d)| (kind.name().to_string(), t, d))
        })
        .collect()
}

/// Aggregates the study in `out` (defined by `def`, whose runs have written their files).
pub fn aggregate(out: &Path, def: &StudyDef, scenario: &Scenario) -> Result<Aggregate, StudyError> {
    let mut entries = Vec::new();
    let mut realizations = Vec::new();
    let mut all_timings = BTreeMap::new();
    for &seed in &def.seeds {
        for &capacity in &def.capacities {
            let (r, t) = realization(def, out, scenario, seed, capacity, &mut entries)?;
            all_timings.insert(
                format!("{}", r.dir.strip_prefix(out).unwrap_or(&r.dir).display()),
                t,
            );
            realizations.push(r);
        }
    }
    let order: Vec<&str> = def.controllers.iter().map(String::as_str).collect();
    let stats: Vec<CapacityStats> = def
        .capacities
        .iter()
        .map(|&c| {
            let per_seed: Vec<BTreeMap<String, &ProblemSummary>> = realizations
                .iter()
                .filter(|r| r.capacity == c)
                .map(|r| {
                    r.summary
                        .problems
                        .iter()
                        .filter(|(name, _)| !r.summary.incomplete.contains_key(*name))
                        .map(|(name, p)| (name.clone(), p))
                        .collect()
                })
                .collect();
            CapacityStats::of(c, &order, &per_seed)
        })
        .collect();
    let incomplete: Vec<String> = entries
        .iter()
        .filter(|e| !e.complete)
        .map(|e| {
            format!(
                "  {} c={:.0}% seed {}: {}",
                e.controller,
                e.capacity * 100.0,
                e.seed,
                e.end
            )
        })
        .collect();
    let complete = incomplete.is_empty();

    let staging = Staging::new(out)?;
    let s = staging.path();
    if def.per_capacity() {
        for cs in &stats {
            let dir = def.capacity_dir(out, cs.capacity);
            let cap_staging = Staging::new(&dir)?;
            let cap_complete = entries
                .iter()
                .filter(|e| e.capacity == cs.capacity)
                .all(|e| e.complete);
            write_json(
                &cap_staging.path().join("summary.json"),
                &CapacitySummary {
                    case: def.case,
                    seeds: &def.seeds,
                    complete: cap_complete,
                    stats: cs,
                },
            )?;
            write_atomic(
                &cap_staging.path().join("tables.md"),
                tables::study_tables(def, std::slice::from_ref(cs), &[]).as_bytes(),
            )?;
            cap_staging.commit()?;
        }
        // Figure 20: means over the seeds with their spread.
        plots::sweep::sweep_figure(&s.join("fig20_kpis_vs_capacity.png"), &stats, &order)
            .map_err(|e| plot_err(out, e))?;
    }
    write_json(
        &s.join("summary.json"),
        &StudySummary {
            case: def.case,
            seeds: &def.seeds,
            controllers: &def.controllers,
            preview: &def.preview,
            qp_path: &def.qp_path,
            start_h: def.start_h,
            hours: def.hours,
            step_s: def.step_s,
            fmu_guid: &def.fmu_guid,
            complete,
            single: (!def.per_capacity()).then(|| &stats[0]),
            capacities: def.per_capacity().then_some(stats.as_slice()),
            runs: entries,
        },
    )?;
    write_atomic(
        &s.join("tables.md"),
        tables::study_tables(def, &stats, &peaks_at_30(def, &realizations)).as_bytes(),
    )?;
    write_json(&s.join("timings.json"), &all_timings)?;
    staging.commit()?;
    if def.per_capacity() {
        let first: Vec<&Summary> = realizations
            .iter()
            .filter(|r| r.seed == def.seeds[0])
            .map(|r| &r.summary)
            .collect();
        crate::page::write_sweep(out, &first)?;
    }
    Ok(Aggregate {
        realizations,
        stats,
        incomplete,
    })
}
