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
