//! The MPC engine's two QP paths on the problems of every MPC kind of the project: the condensed
//! QP on the dense dual active-set solver (`dense-qp`, `QpPath::Condensed`) against the sparse
//! QP on clarabel (the fallback and the oracle). The problems are the instances of `ies bench`,
//! the controllers' own: the DEMPC's three fast agents, and its slow EMPC and the supervisory
//! upper layer at their call of a Case 1 closed loop through `ies.fmu` (from the controller's
//! warm start); the supervisory lower trackers through a P2 closed loop on each path.
//!
//! Needs the packed FMU, found as `ies run` finds it: `$IES_FMU`, else
//! `<target dir>/fmu/ies.fmu` (`cargo xtask fmu`; `tests/run-all.sh` builds it first).

mod common;

use std::sync::OnceLock;

use controllers::supervisory::SupervisorySettings;
use harness::bench::instances::{collect_instances, BenchInstance};
use harness::bench::{default_time, Args, CASE1_CAPACITY};
use harness::closed_loop::RunOutput;
use harness::locate::locate_fmu;
use mpc::{QpComparison, QpPath, SolveReport, SolveStatus, SqpSettings};
use plant_model::Plant;
use scenario::Scenario;

/// The kinds compared: every MPC of the controllers but the lower trackers (closed loop below).
const KINDS: [&str; 5] = ["fast1", "fast2", "fast3", "upper", "slow"];

/// The instances, built once per test binary (two closed loops through the FMU).
fn instances() -> &'static [BenchInstance] {
    static CELL: OnceLock<Vec<BenchInstance>> = OnceLock::new();
    CELL.get_or_init(|| {
        let plant = Plant::default();
        let scenario = Scenario::default_day().unwrap();
        let realization = scenario.realize(CASE1_CAPACITY).unwrap();
        let args = Args {
            json: false,
            quick: true,
            export: None,
            kinds: KINDS.iter().map(|k| (*k).to_string()).collect(),
            time: None,
            horizon: None,
            repeats: None,
            fmu: None,
            python: None,
            qp_path: None,
        };
        let fmu = locate_fmu(None).expect("ies.fmu");
        let t = default_time(&scenario);
        collect_instances(&args, &plant, &scenario, &realization, t, &fmu).expect("instances")
    })
}

/// `|a - b| / (1 + |b|)`.
fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / (1.0 + b.abs())
}

/// Largest [`rel`] difference of the inputs of two plans (the decisions a controller applies).
fn input_diff(a: &SolveReport, b: &SolveReport) -> f64 {
    a.plan
        .u
        .iter()
        .flatten()
        .zip(b.plan.u.iter().flatten())
        .map(|(x, y)| rel(*x, *y))
        .fold(0.0, f64::max)
}

/// How far the two paths' QP steps may differ (relative, in typical magnitudes): the oracle
/// (clarabel at 1e-9) is the limit. On the upper layer's QPs an input has curvature from the
/// Hessian's regularization only, and along it the interior point stops up to 5e-3 away from
/// the active-set solution at the same objective to 1e-10 (measured: 1.7e-3 at 3e-10).
fn step_tol(kind: &str) -> f64 {
    if kind == "upper" {
        1e-2
    } else {
        1e-6
    }
}

/// What is wrong with `cmp` (empty: the two paths agree).
fn disagreements(kind: &str, cmp: &QpComparison) -> Vec<String> {
    eprintln!(
        "{kind}: {} QPs, {} fallbacks, QP speed-up {:.1}x (median), max rel diff {:.2e} \
         (objective {:.2e}, dynamics multipliers {:.2e}, oracle failures {}), {} SQP \
         iterations, {:?}, fallbacks: {:?}",
        cmp.qps,
        cmp.fallbacks,
        cmp.speedup,
        cmp.max_rel_diff,
        cmp.max_rel_objective_diff,
        cmp.max_rel_multiplier_diff,
        cmp.oracle_failures,
        cmp.sqp_iterations,
        cmp.status,
        cmp.fallback_reasons
    );
    let checks = [
        (cmp.qps > 0, "no QP on the condensed path"),
        (cmp.fallbacks == 0, "fallbacks"),
        (cmp.status == SolveStatus::Converged, "not converged"),
        (cmp.max_rel_diff < step_tol(kind), "steps differ"),
        (cmp.max_rel_objective_diff < 1e-8, "objectives differ"),
        (cmp.max_rel_multiplier_diff < 1e-5, "multipliers differ"),
    ];
    checks
        .iter()
        .filter(|c| !c.0)
        .map(|c| format!("{kind}: {}: {cmp:?}", c.1))
        .collect()
}

#[test]
fn every_kinds_qps_agree_on_both_paths() {
    let wrong: Vec<String> = instances()
        .iter()
        .flat_map(|i| disagreements(&i.kind, &i.compare_qp_paths().unwrap()))
        .collect();
    assert!(wrong.is_empty(), "{wrong:#?}");
}

#[test]
fn every_kinds_solve_is_the_same_on_both_paths_and_warm_equals_cold() {
    for inst in instances() {
        let warm = inst
            .solve_with(|s| SqpSettings {
                qp_path: QpPath::Condensed,
                ..s
            })
            .unwrap();
        let cold = inst
            .solve_with(|s| SqpSettings {
                qp_path: QpPath::Condensed,
                condensed_warm_start: false,
                ..s
            })
            .unwrap();
        let sparse = inst
            .solve_with(|s| SqpSettings {
                qp_path: QpPath::Sparse,
                ..s
            })
            .unwrap();
        let kind = &inst.kind;
        eprintln!(
            "{kind}: SQP iterations {} / {} / {} (warm / cold / clarabel), QP iterations warm {} \
             cold {}, inputs warm-cold {:.2e}, condensed-clarabel {:.2e}, cost {:.2e}",
            warm.stats.sqp_iterations,
            cold.stats.sqp_iterations,
            sparse.stats.sqp_iterations,
            warm.stats.qp_iterations,
            cold.stats.qp_iterations,
            input_diff(&warm, &cold),
            input_diff(&warm, &sparse),
            rel(warm.plan.cost, sparse.plan.cost),
        );
        for rep in [&warm, &cold, &sparse] {
            assert_eq!(
                rep.status,
                SolveStatus::Converged,
                "{kind}: {:?}",
                rep.stats
            );
        }
        assert_eq!(
            warm.stats.qp_fallbacks + cold.stats.qp_fallbacks,
            0,
            "{kind}"
        );
        assert_eq!(
            warm.stats.sqp_iterations, cold.stats.sqp_iterations,
            "{kind}"
        );
        // Equal to rounding: warm and cold dense solves take different active-set paths, and the
        // SQP stops at the first iterate that meets its KKT test (the upper layer's at 1e-6), so
        // those roundings stay in the returned plan (upper: 1.3e-9 at this test's instance).
        assert!(input_diff(&warm, &cold) < 1e-8, "{kind}");
        assert!(
            warm.stats.qp_iterations <= cold.stats.qp_iterations,
            "{kind}"
        );
        // The upper layer's condensed solve keeps curvature the sparse path cannot take (the
        // economic terms' as it is, with the bound curvature, `mpc::HessianOptions`): the two
        // take different steps and stop at their KKT test (1e-6) at points apart along the
        // objective's flat directions (this test's instance: inputs 2.5e-4, cost 1.5e-12).
        let inputs_tol = if kind == "upper" { 1e-3 } else { 1e-5 };
        assert!(input_diff(&warm, &sparse) < inputs_tol, "{kind}");
        assert!(rel(warm.plan.cost, sparse.plan.cost) < 1e-7, "{kind}");
    }
}

#[test]
fn a_forced_failure_falls_back_to_clarabel_and_is_counted() {
    for inst in instances() {
        let sparse = inst
            .solve_with(|s| SqpSettings {
                qp_path: QpPath::Sparse,
                ..s
            })
            .unwrap();
        // One working-set change cannot solve these QPs: each one goes to clarabel.
        let starved = inst
            .solve_with(|s| SqpSettings {
                qp_path: QpPath::Condensed,
                condensed_max_iter: 1,
                ..s
            })
            .unwrap();
        let kind = &inst.kind;
        assert!(starved.stats.qp_fallbacks >= 1, "{kind}");
        assert_eq!(
            starved.stats.qp_fallbacks, starved.stats.sqp_iterations,
            "{kind}"
        );
        assert_eq!(starved.plan, sparse.plan, "{kind}");
    }
}

/// P2 of Case 1 with its default settings on one QP path, through the FMU for `duration` s
/// from `t0`.
fn supervisory_loop(qp_path: QpPath, t0: f64, duration: f64) -> RunOutput {
    let settings = SupervisorySettings::default().on_qp_path(qp_path);
    common::p2_case1(settings, t0, duration)
}

#[test]
fn the_supervisory_closed_loop_with_its_lower_trackers_is_the_same_on_both_paths() {
    let scenario = Scenario::default_day().unwrap();
    let (t0, duration) = (default_time(&scenario) - 600.0, 300.0);
    let dense = supervisory_loop(QpPath::Condensed, t0, duration);
    let sparse = supervisory_loop(QpPath::Sparse, t0, duration);
    let (a, b) = (&dense.kpis, &sparse.kpis);
    eprintln!("P2 {duration} s: condensed {a:?}, clarabel {b:?}");
    for (name, x, y) in [
        ("E_p", a.e_p, b.e_p),
        ("E_t", a.e_t, b.e_t),
        ("E_e", a.e_e, b.e_e),
        ("E_glb", a.e_glb, b.e_glb),
    ] {
        assert!(rel(x, y) < 1e-4, "{name}: condensed {x} vs clarabel {y}");
    }
    let worst = dense
        .records
        .iter()
        .zip(&sparse.records)
        .flat_map(|(p, q)| p.x.iter().zip(&q.x).map(|(u, v)| rel(*u, *v)))
        .fold(0.0f64, f64::max);
    eprintln!("largest relative state difference over the loop {worst:.2e}");
    assert!(worst < 1e-4);
    assert_eq!(dense.fallbacks.count, sparse.fallbacks.count);
}

/// `ies bench --json` reports, per kind, the QP speed-up of the condensed path against clarabel
/// on the same QPs, their largest step difference and our SQP iterations, from one real (small)
/// run of the command. IPOPT is left out (no Python): its figures are not what is checked here.
#[test]
fn bench_json_has_the_qp_path_figures_of_every_kind() {
    let fmu = locate_fmu(None).expect("ies.fmu");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_ies"))
        .args([
            "bench",
            "--json",
            "--quick",
            "--kinds",
            "fast1,upper",
            "--horizon",
            "4",
            "--repeats",
            "2",
            "--python",
            "/nonexistent/python",
        ])
        .arg("--fmu")
        .arg(&fmu)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for kind in ["fast1", "upper"] {
        let row = &report["instances"][kind];
        let speedup = row["qp_speedup_vs_clarabel"].as_f64();
        let diff = row["qp_max_rel_diff"].as_f64();
        let iterations = row["sqp_iterations"].as_f64();
        eprintln!(
            "{kind}: QP speed-up {speedup:?}, max rel diff {diff:?}, SQP iterations {iterations:?}"
        );
        assert!(
            speedup.is_some_and(|s| s.is_finite() && s > 0.0),
            "{kind}: {row}"
        );
        assert!(
            diff.is_some_and(|d| d.is_finite() && d < step_tol(kind)),
            "{kind}: {row}"
        );
        assert!(
            iterations.is_some_and(|i| i.is_finite() && i >= 1.0),
            "{kind}: {row}"
        );
        assert_eq!(row["qp_fallbacks"].as_u64(), Some(0), "{kind}: {row}");
    }
}

/// A condensed path that cannot solve the lower trackers' QPs (one working-set change) sends
/// every one of them to clarabel: the controller reports each in its `qp_fallbacks` metric, the
/// run's count adds them up, and the run is the sparse path's.
#[test]
fn condensed_path_fallbacks_reach_the_runs_statistics() {
    let scenario = Scenario::default_day().unwrap();
    let (t0, duration) = (default_time(&scenario), 15.0);
    let mut starved = SupervisorySettings::default().on_qp_path(QpPath::Condensed);
    starved.lower_sqp.condensed_max_iter = 1;
    let run = common::p2_case1(starved, t0, duration);
    let per_call: Vec<f64> = run.records[..run.records.len() - 1]
        .iter()
        .map(|r| {
            r.decision
                .metrics
                .iter()
                .find(|(n, _)| n == controllers::closed_loop::QP_FALLBACKS_METRIC)
                .map(|&(_, v)| v)
                .expect("every call reports its QP fallbacks")
        })
        .collect();
    eprintln!("QP fallbacks per call: {per_call:?}");
    assert_eq!(per_call.len(), 3);
    assert!(per_call.iter().all(|&n| n >= 1.0), "{per_call:?}");
    let total = harness::results::qp_fallbacks(&run);
    assert_eq!(total as f64, per_call.iter().sum::<f64>());
    assert_eq!(run.fallbacks.count, 0);
    let sparse = common::p2_case1(
        SupervisorySettings::default().on_qp_path(QpPath::Sparse),
        t0,
        duration,
    );
    assert_eq!(harness::results::qp_fallbacks(&sparse), 0);
    // On the sparse path the metric is absent (the CSV keeps the federation's columns).
    assert!(sparse.records.iter().all(|r| r
        .decision
        .metrics
        .iter()
        .all(|(n, _)| n != controllers::closed_loop::QP_FALLBACKS_METRIC)));
}

/// `ies run --qp-path condensed` records the path in study.json (and so in settings.json) and
/// in summary.json, and the QP fallbacks of each run in its run.json and in summary.json; a
/// name that is not a path is refused with the two names.
#[test]
fn ies_run_takes_the_qp_path_and_records_it() {
    let cwd = tempfile::tempdir().unwrap();
    let out = cwd.path().join("study");
    let o = common::ies(cwd.path())
        .args([
            "run",
            "--problems",
            "P1",
            "--start-hour",
            "13",
            "--hours",
            "0.005",
        ])
        .args(["--qp-path", "condensed", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let study = common::read_json(&out.join("study.json"));
    assert_eq!(study["qp_path"], "condensed");
    let settings = common::read_json(&common::seed_dir(&out).join("settings.json"));
    assert_eq!(settings["study"]["qp_path"], "condensed");
    let run = common::run_file(&out, "P1");
    let summary = common::summary(&out);
    assert_eq!(summary["qp_path"], "condensed");
    assert!(run["qp_fallbacks"].is_u64(), "{run}");
    assert_eq!(summary["runs"][0]["qp_fallbacks"], run["qp_fallbacks"]);
    let realization = common::read_json(&common::seed_dir(&out).join("summary.json"));
    assert_eq!(
        realization["problems"]["P1"]["qp_fallbacks"],
        run["qp_fallbacks"]
    );
    let o = common::ies(cwd.path())
        .args([
            "run",
            "--problems",
            "P1",
            "--hours",
            "0.005",
            "--qp-path",
            "dense",
        ])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("sparse") && err.contains("condensed"), "{err}");
}
