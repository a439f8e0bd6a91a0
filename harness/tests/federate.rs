//! `ies federate --local` end to end: a broker on 127.0.0.1 and the plant, the slow EMPC and
//! the three fast agents as five processes give the same per-step CSV as the in-process P1
//! (every column but the solve times, bit for bit: the exchanged f64 travel as their bytes and
//! every agent runs the same code on the same data), and so do the plant, the upper layer and
//! the lower trackers of the supervisory baseline P2; a federate that sends garbage or dies
//! ends the federation with a clear error (HELICS drops a dead federate from the time
//! negotiation: its neighbours notice its silence over a whole sample).
//!
//! Needs ies.fmu (as `ies run`) and libhelics.so (`pip install helics`, tests/requirements.txt).

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use harness::run::{execute, parse_kinds, Study};
use scenario::{Case, Scenario};

/// The federations of these tests run one at a time, for the machine's cores (the fault tests'
/// timeouts are short), not for their ports: every federation has ports of its own
/// (`federation::ports`), as [`two_federations_at_once_keep_to_their_own_ports`] checks.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

const START_HOUR: f64 = 13.0;
/// Six simulated minutes: 72 fast samples, 6 slow samples.
const HOURS: f64 = 0.1;

fn ies() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_ies"));
    c.env("RAYON_NUM_THREADS", "1");
    c
}

fn federate(out: &Path, extra: &[&str]) -> std::process::Output {
    federate_problem("P1", out, extra)
}

fn federate_problem(problem: &str, out: &Path, extra: &[&str]) -> std::process::Output {
    let _one_at_a_time = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    local_federation(problem, HOURS, out, extra)
        .output()
        .expect("ies runs")
}

/// `ies federate --local` of `problem` over `hours` from the test's start into `out`.
fn local_federation(problem: &str, hours: f64, out: &Path, extra: &[&str]) -> Command {
    let mut c = ies();
    c.args(["federate", "--local", "--case", "1", "--problems", problem])
        .args(["--start-hour", &START_HOUR.to_string()])
        .args(["--hours", &hours.to_string()])
        .args(["--out", out.to_str().unwrap()])
        .args(extra);
    c
}

fn rows(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut rd = csv::Reader::from_path(path).unwrap();
    let header = rd.headers().unwrap().iter().map(str::to_string).collect();
    let rows = rd
        .records()
        .map(|r| r.unwrap().iter().map(str::to_string).collect())
        .collect();
    (header, rows)
}

/// Runs `problems` federated and in-process over the test's window and checks that the
/// per-step CSVs are equal as text in every column but the solve times (bit for bit: the CSV
/// writes shortest round-trip f64); returns the first one's header and federated rows.
fn federated_equals_in_process(problems: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let fed_dir = tempfile::tempdir().unwrap();
    // A timeout far above the upper layer's cold first solve: on a machine shared with other
    // builds (load 10 to 20 on 2 cores) it took over 30 s, HELICS's wait in the default.
    let out = federate_problem(problems, fed_dir.path(), &["--timeout", "180"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "ies federate --local --problems {problems} failed:\n{stderr}"
    );

    let local_dir = tempfile::tempdir().unwrap();
    let scenario = Scenario::default_day().unwrap();
    let seed = scenario.generator.seed;
    execute(&Study {
        start_s: START_HOUR * 3600.0,
        ..Study::new(
            Case::One,
            parse_kinds(problems).unwrap(),
            vec![seed],
            HOURS * 3600.0,
            harness::run::locate_fmu(None).unwrap(),
            local_dir.path().to_path_buf(),
        )
    })
    .unwrap();
    // Each realization's files are in <out>/seed_<seed>.
    let fed_path = fed_dir.path().join(format!("seed_{seed}"));
    let local_path = local_dir.path().join(format!("seed_{seed}"));

    // The same results folder, and every controller's CSV the same.
    let mut first = None;
    for problem in problems.split(',') {
        for f in [
            "summary.json",
            "settings.json",
            "tables.md",
            &format!("{problem}.csv"),
            "power.png",
        ] {
            assert!(fed_path.join(f).exists(), "federated run lacks {f}");
        }
        let (h_fed, r_fed) = rows(&fed_path.join(format!("{problem}.csv")));
        let (h_in, r_in) = rows(&local_path.join(format!("{problem}.csv")));
        assert_eq!(h_fed, h_in);
        assert_eq!(r_fed.len(), r_in.len());
        assert_eq!(r_in.len(), 73);
        let timed: Vec<bool> = h_in
            .iter()
            .map(|h| h.starts_with("solve_time_s:"))
            .collect();
        assert!(timed.iter().filter(|&&t| t).count() >= 3, "{h_in:?}");
        let mut compared = 0;
        for (k, (a, b)) in r_fed.iter().zip(&r_in).enumerate() {
            for (c, (x, y)) in a.iter().zip(b).enumerate() {
                if !timed[c] {
                    assert_eq!(x, y, "row {k}, column {}", h_in[c]);
                    compared += 1;
                }
            }
        }
        assert!(compared > 73 * 40, "{compared} values compared");
        first.get_or_insert((h_fed, r_fed));
    }
    first.unwrap()
}

#[test]
fn five_federates_give_the_in_process_csv() {
    let (h_in, r_fed) = federated_equals_in_process("P1");
    // P1's default QP path is the condensed one: the federation reports its fallbacks to
    // clarabel per sample as the in-process run does (the slow EMPC's and every agent's;
    // none in this window).
    let qp = h_in
        .iter()
        .position(|h| h == controllers::closed_loop::QP_FALLBACKS_METRIC)
        .expect("a qp_fallbacks column");
    assert!(r_fed[..72].iter().all(|r| r[qp].parse::<f64>() == Ok(0.0)));
    // P1 iterated: the rounds went through HELICS.
    let iterations = h_in.iter().position(|h| h == "iterations").unwrap();
    assert!(r_fed[..72]
        .iter()
        .all(|r| r[iterations].parse::<u32>().unwrap() >= 1));
    assert!(r_fed[..72]
        .iter()
        .any(|r| r[iterations].parse::<u32>().unwrap() >= 2));
}

#[test]
fn the_upper_layer_and_the_lower_trackers_of_p2_give_the_in_process_csv() {
    let (h, r) = federated_equals_in_process("P2");
    // The upper layer re-planned every 60 s (multi-rate) and its plans reached the trackers:
    // it solved at 6 of the 72 samples, and there is a tracker per subsystem.
    let col = |name: &str| h.iter().position(|c| c == name).unwrap();
    let iterations = col("upper sqp_iterations");
    let solved = r[..72]
        .iter()
        .filter(|row| row[iterations].parse::<f64>().unwrap() > 0.0)
        .count();
    assert_eq!(solved, 6, "upper solves in 6 minutes");
    assert!(
        h.iter().filter(|c| c.starts_with("track_err ")).count() >= 2,
        "{h:?}"
    );
}

#[test]
fn a_study_of_two_baselines_runs_one_federation_after_the_other() {
    // One plant process, the P3 federation then the P4 one: both CSVs as in-process.
    let (h, _) = federated_equals_in_process("P3,P4");
    assert!(h.iter().any(|c| c.starts_with("track_err ")), "{h:?}");
}

#[test]
fn garbage_from_a_lower_tracker_ends_the_federation_with_its_name() {
    let dir = tempfile::tempdir().unwrap();
    // The upper layer's first solve is cold (5.1 s at most measured): a timeout above it.
    let out = federate_problem(
        "P2",
        dir.path(),
        &["--timeout", "60", "--fault", "lower2:garbage@30"],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "the federation succeeded");
    for e in ["malformed step of lower2", "t = 46830"] {
        assert!(stderr.contains(e), "stderr lacks {e:?}:\n{stderr}");
    }
}

fn assert_fails_clearly(fault: &str, expect: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let start = Instant::now();
    let out = federate(dir.path(), &["--timeout", "5", "--fault", fault]);
    let took = start.elapsed();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{fault}: the federation succeeded");
    for e in expect {
        assert!(stderr.contains(e), "{fault}: stderr lacks {e:?}:\n{stderr}");
    }
    // Set-up (each process plans the day) plus a few timeouts, never a hang.
    assert!(took < Duration::from_secs(240), "{fault}: took {took:?}");
    assert!(
        !dir.path().join("P1.csv").exists(),
        "{fault}: a result was written"
    );
}

#[test]
fn garbage_from_a_fast_agent_ends_the_federation_with_its_name() {
    assert_fails_clearly(
        "fast2:garbage@60",
        &["malformed round 0 message of fast2", "t = 46860"],
    );
}

#[test]
fn a_dead_fast_agent_is_noticed_by_the_others() {
    assert_fails_clearly("fast3:die@30", &["fast3 exited", "no message from fast3"]);
}

#[test]
fn a_hanging_fast_agent_times_the_others_out_and_is_killed() {
    assert_fails_clearly(
        "fast2:hang@30",
        &["did not complete within 5s", "fast2 was killed"],
    );
}

/// Runs `problem` federated with `fault` (`ROLE:late@SECONDS`), which must succeed, and returns
/// the CSV's header, rows and the row of the late sample; the late sample counts more
/// fallbacks than any sample before it, where every message came in its slot.
fn late_run(problem: &str, fault: &str) -> (Vec<String>, Vec<Vec<String>>, usize) {
    let dir = tempfile::tempdir().unwrap();
    let out = federate_problem(problem, dir.path(), &["--timeout", "180", "--fault", fault]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "{fault}: the federation failed:\n{stderr}"
    );
    let seed = Scenario::default_day().unwrap().generator.seed;
    let (h, r) = rows(
        &dir.path()
            .join(format!("seed_{seed}"))
            .join(format!("{problem}.csv")),
    );
    assert_eq!(r.len(), 73);
    let col = |name: &str| h.iter().position(|c| c == name).unwrap();
    let (time, fallbacks) = (col("time"), col("fallbacks"));
    let after: f64 = fault.rsplit_once('@').unwrap().1.parse().unwrap();
    let late_t = START_HOUR * 3600.0 + after;
    let count = |row: &Vec<String>| row[fallbacks].parse::<u32>().unwrap();
    let late_row = r
        .iter()
        .position(|row| row[time].parse::<f64>().unwrap() == late_t)
        .expect("a row at the late sample");
    let before = r[..late_row].iter().map(count).max().unwrap();
    assert!(
        count(&r[late_row]) > before,
        "{fault}: fallbacks at the late sample {} vs {before} before",
        count(&r[late_row])
    );
    (h, r, late_row)
}

#[test]
fn a_late_round_message_is_a_counted_fallback_and_the_run_goes_on() {
    // fast1 (which publishes the action) missed fast2's round-0 trajectory.
    late_run("P1", "fast2:late@30");
}

#[test]
fn a_late_slow_decision_is_a_counted_fallback_and_the_run_goes_on() {
    // The fast agents kept the slow decision of 13:00 over the sample of 13:01 and took the
    // late one from the next sample on.
    late_run("P1", "slow:late@60");
}

#[test]
fn a_late_tracker_step_and_a_late_upper_plan_are_counted_fallbacks() {
    // Tracker 1 held lower2's inputs of the sample before.
    let (h, r, k) = late_run("P2", "lower2:late@30");
    let flag = |row: &Vec<String>, name: &str| {
        let c = h.iter().position(|c| c.starts_with(name)).unwrap();
        row[c].parse::<f64>().unwrap()
    };
    let lower2 = h
        .iter()
        .filter(|c| c.starts_with("fallback ") && *c != "fallback upper")
        .nth(1)
        .expect("a fallback column of the second tracker")
        .clone();
    assert_eq!(flag(&r[k], &lower2), 1.0, "{lower2}");
    // The trackers kept the plan of 13:00 over the sample of 13:01 (a fallback of the upper
    // layer) and took the late one from the next sample on.
    let (h, r, k) = late_run("P2", "upper:late@60");
    let flag = |row: &Vec<String>, name: &str| {
        let c = h.iter().position(|c| c == name).unwrap();
        row[c].parse::<f64>().unwrap()
    };
    assert_eq!(flag(&r[k], "fallback upper"), 1.0);
    assert_eq!(flag(&r[k], "upper sqp_iterations"), 0.0);
}

#[test]
fn two_federations_at_once_keep_to_their_own_ports() {
    // Two local federations side by side, each a broker and five federates: every port of one
    // is its own (federation::ports), so both run to the end, and alike.
    let _one_at_a_time = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dirs = [tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap()];
    let hours = 0.02;
    let children: Vec<_> = dirs
        .iter()
        .map(|d| {
            local_federation("P1", hours, d.path(), &["--timeout", "180"])
                .stdout(std::process::Stdio::piped())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .expect("ies runs")
        })
        .collect();
    let outs: Vec<_> = children
        .into_iter()
        .map(|c| c.wait_with_output().unwrap())
        .collect();
    for o in &outs {
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "a federation failed:\n{stderr}");
    }
    let seed = Scenario::default_day().unwrap().generator.seed;
    let csv = |d: &tempfile::TempDir| rows(&d.path().join(format!("seed_{seed}")).join("P1.csv"));
    let ((h, a), (_, b)) = (csv(&dirs[0]), csv(&dirs[1]));
    assert_eq!(a.len(), b.len());
    assert!(a.len() > 10, "{} rows", a.len());
    for (k, (x, y)) in a.iter().zip(&b).enumerate() {
        for (c, (u, v)) in x.iter().zip(y).enumerate() {
            if !h[c].starts_with("solve_time_s:") {
                assert_eq!(u, v, "row {k}, column {}", h[c]);
            }
        }
    }
}
