//! Faults injected on purpose (`ies-fault-injection.fmu`, `IES_FMU_FAULT`, see
//! `fmu-plant/src/fault.rs`): the harness reports each with its time and what failed, keeps the
//! results up to it and exits non-zero.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

use common::{ies, no_import_folders, run_file, seed_dir, summary};

/// `<target>/fmu/ies-fault-injection.fmu` beside `ies.fmu`, (re)built once per test binary by
/// `cargo xtask fmu --fault-injection` (incremental: seconds when it is up to date), so that a
/// stale fault FMU is never tested.
fn fault_fmu() -> PathBuf {
    static BUILT: OnceLock<PathBuf> = OnceLock::new();
    BUILT
        .get_or_init(|| {
            let fmu = harness::run::locate_fmu(None).expect("ies.fmu");
            let path = fmu.with_file_name("ies-fault-injection.fmu");
            let target = fmu.parent().and_then(Path::parent).expect("<target>/fmu");
            let status = Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()))
                .args(["xtask", "fmu", "--fault-injection"])
                .current_dir(harness::run::workspace_root())
                .env("CARGO_TARGET_DIR", target)
                .stdout(std::process::Stdio::null())
                .status()
                .expect("cargo xtask");
            assert!(status.success(), "cargo xtask fmu --fault-injection");
            assert!(path.is_file(), "{} was not built", path.display());
            path
        })
        .clone()
}

fn run(fault: &str, extra: &[&str]) -> (Output, tempfile::TempDir) {
    let cwd = tempfile::tempdir().unwrap();
    let fmu = fault_fmu();
    let o = ies(cwd.path())
        .env("IES_FMU_FAULT", fault)
        .args([
            "run",
            "--problems",
            "schedule",
            "--hours",
            "0.05",
            "--out",
            "study",
        ])
        .args(["--fmu", fmu.to_str().unwrap()])
        .args(extra)
        .output()
        .unwrap();
    (o, cwd)
}

/// The run file and the number of CSV rows of the schedule's run.
fn kept(cwd: &Path) -> (serde_json::Value, usize) {
    let study = cwd.join("study");
    let rows = std::fs::read_to_string(seed_dir(&study).join("schedule.csv"))
        .unwrap()
        .lines()
        .count()
        - 1;
    assert_eq!(summary(&study)["complete"], false);
    (run_file(&study, "schedule"), rows)
}

#[test]
fn nan_outputs_are_reported_with_the_time_and_the_variable() {
    let (o, cwd) = run("nan@60", &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("failed at 00:01 (t = 60 s): the FMU's P_sl is NaN"),
        "{err}"
    );
    let (run, rows) = kept(cwd.path());
    assert_eq!(run["complete"], false);
    // The records before t = 60 s: t = 0, 5, ..., 55.
    assert_eq!(rows, 12);
    no_import_folders(cwd.path());
}

#[test]
fn a_failed_step_is_reported_with_its_time() {
    for (fault, status) in [("discard@60", "Discard"), ("error@60", "Error")] {
        let (o, cwd) = run(fault, &[]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{fault}");
        // The step from 60 s to 65 s fails: the records up to t = 60 s are kept.
        assert!(err.contains("failed at 00:01 (t = 60 s)"), "{fault}: {err}");
        assert!(
            err.contains(&format!("fmi2DoStep returned {status}")),
            "{fault}: {err}"
        );
        let (_, rows) = kept(cwd.path());
        assert_eq!(rows, 13, "{fault}");
        no_import_folders(cwd.path());
    }
}

#[test]
fn a_stalled_step_ends_its_run_over_the_step_timeout() {
    // The step from 60 s to 65 s sleeps ten minutes, a step that in practice never returns: it
    // is cut at the 1 s limit (it runs on a thread of its own, its instance is abandoned), the
    // records up to t = 60 s kept (as for a failed step), and `ies` exits without waiting for
    // it.
    let start = std::time::Instant::now();
    let (o, cwd) = run("stall@60:600", &["--step-timeout", "1"]);
    let took = start.elapsed();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        took < std::time::Duration::from_secs(300),
        "ies waited for the stalled step ({took:?})"
    );
    assert!(err.contains("failed at 00:01 (t = 60 s)"), "{err}");
    assert!(
        err.contains("fmi2DoStep from t = 60 s (step 5 s) did not return within 1 s"),
        "{err}"
    );
    let (run, rows) = kept(cwd.path());
    assert_eq!(run["complete"], false);
    assert_eq!(rows, 13);
    no_import_folders(cwd.path());
}

/// `ies run` of the schedule on the production FMU with `extra`, in a fresh folder.
fn run_plain(extra: &[&str]) -> (Output, tempfile::TempDir) {
    let cwd = tempfile::tempdir().unwrap();
    let fmu = harness::run::locate_fmu(None).expect("ies.fmu");
    let o = ies(cwd.path())
        .args(["run", "--problems", "schedule", "--out", "study"])
        .args(["--fmu", fmu.to_str().unwrap()])
        .args(extra)
        .output()
        .unwrap();
    (o, cwd)
}

#[test]
fn a_controller_failing_for_a_minute_holds_its_last_input_and_the_run_completes() {
    // 12:57 to 13:03; every call in [46770, 46830) s fails: 12 calls of 5 s, across 13:00,
    // where the day-ahead plan changes its inputs and switches the cold storage off.
    let (o, cwd) = run_plain(&[
        "--start-hour",
        "12.95",
        "--hours",
        "0.1",
        "--inject-controller-failure",
        "46770..46830",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("--inject-controller-failure"), "{err}");
    let study = cwd.path().join("study");
    let summary = summary(&study);
    assert_eq!(summary["complete"], true);
    assert_eq!(summary["runs"][0]["controller_fallbacks"], 12, "{summary}");
    let run = run_file(&study, "schedule");
    assert_eq!(run["complete"], true);
    assert_eq!(run["controller_fallbacks"], 12);
    let first = run["first_controller_failure"].as_str().unwrap();
    assert!(
        first.starts_with("at 46770 s: schedule: injected solver failure"),
        "{first}"
    );

    // The inputs and modes applied from 46770 s to 46825 s are those of 46765 s, though the
    // plan changes at 46800 s; from 46830 s on the plan's again.
    let csv = std::fs::read_to_string(seed_dir(&study).join("schedule.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let names = plant_model::variables::INPUTS
        .iter()
        .chain(&plant_model::variables::INTEGER_INPUTS)
        .map(|v| v.name);
    let cols: Vec<usize> = names
        .map(|n| header.iter().position(|h| *h == n).unwrap())
        .collect();
    let rows: Vec<(f64, Vec<String>)> = lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let u = cols.iter().map(|&c| f[c].to_string()).collect();
            (f[0].parse().unwrap(), u)
        })
        .collect();
    let at = |t: f64| &rows.iter().find(|(rt, _)| *rt == t).unwrap().1;
    let before = at(46765.0);
    assert_eq!(before, at(46740.0), "the plan's input before the window");
    for k in 0..12 {
        assert_eq!(at(46770.0 + 5.0 * k as f64), before, "held at call {k}");
    }
    assert_eq!(
        at(46830.0),
        at(46900.0),
        "the plan's input after the window"
    );
    assert_ne!(at(46830.0), before, "the plan changes at 13:00");
}

#[test]
fn a_controller_failing_for_longer_than_the_limit_fails_its_run() {
    // 16 minutes of failures from 00:00: over the 15 minute limit.
    let (o, cwd) = run_plain(&["--hours", "0.3", "--inject-controller-failure", "0..960"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("failed at 00:15 (t = 900 s)"), "{err}");
    assert!(
        err.contains("injected solver failure at t = 900 s"),
        "{err}"
    );
    let run = run_file(&cwd.path().join("study"), "schedule");
    assert_eq!(run["complete"], false);
    assert_eq!(run["controller_fallbacks"], 180);
}

#[test]
fn a_second_sigint_exits_at_once_and_leaves_no_extracted_folder() {
    let cwd = tempfile::tempdir().unwrap();
    let fmu = fault_fmu();
    // The step from 60 s stalls for a minute: the first SIGINT cannot stop the run before it
    // returns, the second ends the process.
    let child = ies(cwd.path())
        .env("IES_FMU_FAULT", "stall@60:60")
        .args([
            "run",
            "--problems",
            "schedule",
            "--hours",
            "0.05",
            "--out",
            "study",
        ])
        .args(["--fmu", fmu.to_str().unwrap()])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let extracted = || {
        std::fs::read_dir(cwd.path())
            .unwrap()
            .filter(|e| {
                let name = e.as_ref().unwrap().file_name();
                name.to_string_lossy().starts_with("fmi-import-")
            })
            .count()
    };
    let start = std::time::Instant::now();
    // The realization's settings.json is written after the day-ahead plan, before the run
    // opens its FMU.
    let settings = || {
        std::fs::read_dir(cwd.path().join("study"))
            .into_iter()
            .flatten()
            .any(|e| e.unwrap().path().join("settings.json").is_file())
    };
    while !(settings() && extracted() == 1) {
        assert!(
            start.elapsed().as_secs() < 120,
            "the run never opened its FMU"
        );
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    // The run reaches its stalled step within a fraction of this; its FMU stays open.
    std::thread::sleep(std::time::Duration::from_secs(3));
    assert_eq!(extracted(), 1, "the stalled run's extracted FMU");
    let kill = |sig: &str| {
        let ok = Command::new("kill")
            .args([sig, &child.id().to_string()])
            .status()
            .unwrap();
        assert!(ok.success());
    };
    kill("-INT");
    std::thread::sleep(std::time::Duration::from_millis(300));
    kill("-INT");
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert!(
        start.elapsed().as_secs() < 60,
        "exited before the stalled step returned"
    );
    assert!(err.contains("stopped by a second signal"), "{err}");
    no_import_folders(cwd.path());
}

#[test]
fn an_fmu_that_cannot_be_opened_is_reported_with_every_cause_once() {
    let cwd = tempfile::tempdir().unwrap();
    std::fs::write(cwd.path().join("bad.fmu"), b"not a zip archive").unwrap();
    let o = ies(cwd.path())
        .args([
            "run",
            "--problems",
            "schedule",
            "--hours",
            "0.05",
            "--out",
            "study",
        ])
        .args(["--fmu", "bad.fmu"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines[0], "error: cannot open the FMU bad.fmu", "{err}");
    assert_eq!(
        lines[1], "  caused by: bad.fmu is not a valid FMU archive (zip)",
        "{err}"
    );
    // The zip reader's own reason, the cause the message used to lose.
    assert!(
        lines.len() == 3 && lines[2].starts_with("  caused by: ") && lines[2].len() > 15,
        "{err}"
    );
}

/// Environment variable that makes [`a_results_writer_killed_mid_write`] the writer child of
/// [`a_result_killed_mid_write_keeps_the_previous_complete_file`]: the folder to write in and
/// whether a first complete version is written before the slow one (`DIR:previous` or `DIR`).
const WRITER_ENV: &str = "IES_TEST_KILLED_WRITER";

/// Rows of the slowly written result (5 ms each: the write takes about 2 s).
const SLOW_ROWS: usize = 400;

fn result_text(version: &str, rows: usize) -> String {
    let mut text = String::from("time,P_sl\n");
    for k in 0..rows {
        text.push_str(&format!("{},{version}.{k}\n", 5 * k));
    }
    text
}

/// The writer child: run only by the test below, in a process of its own that the test kills.
#[test]
#[ignore = "the writer child of a_result_killed_mid_write_keeps_the_previous_complete_file"]
fn a_results_writer_killed_mid_write() {
    use std::io::Write as _;
    let Ok(arg) = std::env::var(WRITER_ENV) else {
        return;
    };
    let (dir, previous) = match arg.strip_suffix(":previous") {
        Some(dir) => (PathBuf::from(dir), true),
        None => (PathBuf::from(arg), false),
    };
    let path = dir.join("schedule.csv");
    if previous {
        harness::outdir::write_atomic(&path, result_text("v1", 50).as_bytes()).unwrap();
    }
    // The result every run writes goes through this writer: one row at a time, flushed, so
    // that the file under its temporary name grows while the parent watches.
    harness::outdir::write_atomic_with(&path, |w| {
        for line in result_text("v2", SLOW_ROWS).lines() {
            writeln!(w, "{line}")?;
            w.flush()?;
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        Ok(())
    })
    .unwrap();
}

#[test]
fn a_result_killed_mid_write_keeps_the_previous_complete_file() {
    for previous in [true, false] {
        let dir = tempfile::tempdir().unwrap();
        let arg = format!(
            "{}{}",
            dir.path().display(),
            if previous { ":previous" } else { "" }
        );
        let mut child = Command::new(std::env::current_exe().unwrap())
            .args(["--ignored", "--exact", "a_results_writer_killed_mid_write"])
            .env(WRITER_ENV, &arg)
            .stdout(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let temporary = dir.path().join(format!(".schedule.csv.tmp-{}", child.id()));
        // Kill it (SIGKILL: no destructor, no clean-up) once a part of the new version is on
        // disk under the temporary name: in the middle of the write.
        let start = std::time::Instant::now();
        let result = dir.path().join("schedule.csv");
        // The slow version's temporary (the first, complete version is renamed into place
        // before it starts; it is shorter than this).
        let partial = |p: &Path| std::fs::metadata(p).is_ok_and(|m| m.len() > 1000);
        while !(partial(&temporary) && (result.exists() || !previous)) {
            assert!(start.elapsed().as_secs() < 60, "the writer never started");
            assert!(
                child.try_wait().unwrap().is_none(),
                "the writer ended early"
            );
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
        child.kill().unwrap();
        let status = child.wait().unwrap();
        assert!(!status.success(), "killed before it finished");

        if previous {
            // The previous version, complete, byte for byte.
            assert_eq!(
                std::fs::read_to_string(&result).unwrap(),
                result_text("v1", 50)
            );
        } else {
            assert!(!result.exists(), "no result rather than half of one");
        }
        // The killed write is left only under its temporary name, and it was half-written:
        // a writer that wrote in place would have left this half as the result.
        let left = std::fs::read_to_string(&temporary).unwrap();
        let full = result_text("v2", SLOW_ROWS);
        assert!(left.len() < full.len() && full.starts_with(&left));
        let mut names: Vec<String> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        let mut expected = vec![temporary
            .file_name()
            .unwrap()
            .to_string_lossy()
            .into_owned()];
        if previous {
            expected.push("schedule.csv".into());
        }
        assert_eq!(names, expected);
        // No reader takes the temporary for a result: results are read by their exact names
        // (`layout::csv_path`, `layout::run_file_path`), and the temporary's name is hidden
        // and ends in neither `.csv` nor `.json`.
        let name = &expected[0];
        assert!(name.starts_with('.') && !name.ends_with(".csv") && !name.ends_with(".json"));
        // A later run writes its result over the killed one's without touching its temporary.
        harness::outdir::write_atomic(&result, result_text("v3", 10).as_bytes()).unwrap();
        assert_eq!(
            std::fs::read_to_string(&result).unwrap(),
            result_text("v3", 10)
        );
        assert_eq!(std::fs::read_to_string(&temporary).unwrap(), left);
        // Before a folder is written again (a rerun shard, an aggregation), the temporaries of
        // writers no longer running are removed; the results stay.
        let done = harness::outdir::recover(dir.path()).unwrap();
        assert_eq!(done.temporaries, 1);
        assert!(!temporary.exists());
        assert_eq!(
            std::fs::read_to_string(&result).unwrap(),
            result_text("v3", 10)
        );
    }
}

/// P2 through ies.fmu from 12:00 for `minutes` with its settings edited by `edit`.
fn p2_with(
    edit: impl FnOnce(&mut controllers::supervisory::SupervisorySettings),
    minutes: f64,
) -> harness::closed_loop::RunOutput {
    let mut settings = controllers::supervisory::SupervisorySettings::default();
    edit(&mut settings);
    common::p2_case1(settings, 12.0 * 3600.0, minutes * 60.0)
}

#[test]
fn a_real_mpc_whose_qps_fail_falls_back_at_each_failing_call_and_the_run_completes() {
    // The upper layer's SQP with its interior-point QPs limited to one iteration: no QP is
    // solved within it, and the backend ends each without a usable solution (the SQP's status
    // Fallback). No wrapper: the failure comes from the engine, at the controller's real calls
    // through ies.fmu. (A Hessian made indefinite by a negative regularization did this before;
    // such settings are refused now, `SqpSettings::validate`.) On the sparse path, where the
    // QPs are clarabel's: P2's default, the condensed path, sends a QP to clarabel only when the
    // dense solver fails, and that hand-over is mpc's own test.
    let out = p2_with(
        |s| {
            s.upper_sqp.qp_path = controllers::problems::QpPath::Sparse;
            s.upper_sqp.qp_max_iter = 1;
        },
        4.0,
    );
    // The run completes: 4 minutes of 5 s steps.
    assert_eq!(out.records.len(), 49);
    let metric = |r: &harness::closed_loop::Record, name: &str| {
        r.decision
            .metrics
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| *v)
    };
    let upper_calls: Vec<&harness::closed_loop::Record> = out
        .records
        .iter()
        .filter(|r| {
            r.decision
                .solve_times
                .iter()
                .any(|(a, _)| a == controllers::closed_loop::UPPER_AGENT)
        })
        .collect();
    // The upper layer runs every 60 s: at 0, 60, 120 and 180 s.
    assert_eq!(upper_calls.len(), 4);
    for r in &upper_calls {
        // Each call fell back (the engine's shifted previous plan, or its initial guess at
        // the first call) and was counted at that call.
        assert_eq!(metric(r, "fallback upper"), Some(1.0), "t = {}", r.time);
        assert!(r.decision.fallbacks >= 1, "t = {}", r.time);
        // The plant got inputs within the bounds of their modes and ran on.
        let b = controllers::shared::input_bounds(&r.z);
        for (&u, [lo, hi]) in r.u.iter().zip(b) {
            assert!(
                lo <= u && u <= hi,
                "t = {}: {u} outside [{lo}, {hi}]",
                r.time
            );
        }
    }
    // Counted per run: the run's fallback figure (summary.json, tables.md) has every failed
    // upper call.
    let summary = harness::results::ProblemSummary::of(&out);
    assert!(
        summary.fallbacks >= upper_calls.len() as u64,
        "{}",
        summary.fallbacks
    );
    // The controller itself handled them: none reached the master's own fallback.
    assert_eq!(out.fallbacks.count, 0);

    // The same run with the default settings does not fall back: the failure above is the
    // settings', not the scenario's.
    let normal = p2_with(|_| {}, 1.0);
    assert!(normal
        .records
        .iter()
        .all(|r| metric(r, "fallback upper") != Some(1.0)));
}

#[test]
fn runs_still_pending_at_a_sigint_are_marked_without_being_set_up() {
    let cwd = tempfile::tempdir().unwrap();
    let fmu = harness::run::locate_fmu(None).expect("ies.fmu");
    // Three realizations of P1 one after another (one job): interrupted in the first.
    let child = ies(cwd.path())
        .args(["run", "--problems", "P1", "--seeds", "3", "--jobs", "1"])
        .args(["--hours", "0.5", "--out", "study"])
        .args(["--fmu", fmu.to_str().unwrap()])
        .stderr(std::process::Stdio::piped())
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let (status, signalled, lines) = common::signal_at_line(child, &["P1", "  5 %"], "-INT");
    let text = lines.join("\n");
    assert!(signalled, "the first run never reached 5 %: {text}");
    assert!(!status.success(), "{text}");
    assert!(text.contains("stopped by SIGINT"), "{text}");

    let study = cwd.path().join("study");
    let mut ends = Vec::new();
    for e in std::fs::read_dir(&study).unwrap() {
        let dir = e.unwrap().path();
        if !dir.join("settings.json").is_file() {
            continue;
        }
        let run = common::read_json(&dir.join("P1.run.json"));
        assert_eq!(run["complete"], false, "{run}");
        let end = run["end"].as_str().unwrap().to_owned();
        // A run set up and stopped has its rows; a pending one has none, and no CSV.
        assert_eq!(
            dir.join("P1.csv").exists(),
            run["kpis"].is_object(),
            "{}: {run}",
            dir.display()
        );
        ends.push(end);
    }
    ends.sort();
    assert_eq!(ends.len(), 3, "{ends:?}");
    let pending = "interrupted by SIGINT before its first step";
    assert_eq!(ends.iter().filter(|e| *e == pending).count(), 2, "{ends:?}");
    assert!(
        ends.iter()
            .any(|e| e.starts_with("interrupted by SIGINT at") && e.contains("steps)")),
        "{ends:?}"
    );
    assert_eq!(summary(&study)["complete"], false);
    no_import_folders(cwd.path());
}

/// `ies simulate` of ies.fmu from 0 to 15 s in 5 s steps driven by the input file `csv`.
fn simulate_with_inputs(cwd: &Path, csv: &Path) -> Output {
    let fmu = harness::run::locate_fmu(None).expect("ies.fmu");
    ies(cwd)
        .args(["simulate", fmu.to_str().unwrap(), "--input"])
        .arg(csv)
        .args(["--stop", "15", "--step", "5"])
        .output()
        .unwrap()
}

#[test]
fn a_fractional_integer_input_is_refused_with_its_line_of_the_csv_file() {
    let cwd = tempfile::tempdir().unwrap();
    // z_fc is an Integer input; 0.5 stands on line 5 (row 2: the blank line is skipped, so
    // the line is not the row plus a header).
    let csv = cwd.path().join("inputs.csv");
    std::fs::write(&csv, "time,z_fc\n0,1\n\n5,1\n10,0.5\n15,1\n").unwrap();
    let o = simulate_with_inputs(cwd.path(), &csv);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    assert!(
        err.contains("line 5: column \"z_fc\": 0.5 is not a whole number"),
        "{err}"
    );
    assert!(err.contains("inputs.csv"), "{err}");
    assert_eq!(err.matches("0.5 is not a whole number").count(), 1, "{err}");
    assert!(o.stdout.is_empty(), "nothing simulated");
    // A whole number there is accepted: the same file runs.
    std::fs::write(&csv, "time,z_fc\n0,1\n\n5,1\n10,0\n15,1\n").unwrap();
    let o = simulate_with_inputs(cwd.path(), &csv);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    no_import_folders(cwd.path());
}
