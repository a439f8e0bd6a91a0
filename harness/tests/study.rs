//! The `ies` binary as a user runs it: results folders that are never overwritten, an
//! interrupted run's partial results, shards merged into the study one process writes, and the
//! command line's refusals. Windows of a few minutes (the full day is the main job).

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn fmu() -> PathBuf {
    harness::run::locate_fmu(None).expect("ies.fmu")
}

fn ies(cwd: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ies"))
        .current_dir(cwd)
        .env("TMPDIR", cwd)
        .args(args)
        .output()
        .expect("ies runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Every file under `dir` (relative path -> bytes), links and temporaries included.
fn tree(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut files = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            let meta = std::fs::symlink_metadata(&p).unwrap();
            if meta.is_dir() {
                stack.push(p);
            } else {
                let bytes = if meta.file_type().is_symlink() {
                    std::fs::read_link(&p)
                        .unwrap()
                        .into_os_string()
                        .into_encoded_bytes()
                } else {
                    std::fs::read(&p).unwrap()
                };
                files.insert(p.strip_prefix(dir).unwrap().to_path_buf(), bytes);
            }
        }
    }
    files
}

fn no_import_folders(dir: &Path) {
    let left: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| {
            n.starts_with("fmi-import-") || n.contains(".tmp-") || n.starts_with(".staging")
        })
        .collect();
    assert!(
        left.is_empty(),
        "left behind in {}: {left:?}",
        dir.display()
    );
}

#[test]
fn a_rerun_into_the_default_folder_keeps_the_first_run() {
    let cwd = tempfile::tempdir().unwrap();
    let fmu = fmu();
    let args = [
        "run",
        "--problems",
        "schedule",
        "--hours",
        "0.05",
        "--fmu",
        fmu.to_str().unwrap(),
    ];
    let first = ies(cwd.path(), &args);
    assert!(first.status.success(), "{}", stderr(&first));
    let case = cwd.path().join("results/case1");
    let before = tree(&case);
    let first_dir = std::fs::canonicalize(case.join("latest")).unwrap();
    // Same second or not: the second run gets a folder of its own.
    let second = ies(cwd.path(), &args);
    assert!(second.status.success(), "{}", stderr(&second));
    let after = tree(&case);
    for (path, bytes) in &before {
        if path != Path::new("latest") {
            assert_eq!(after.get(path), Some(bytes), "{} changed", path.display());
        }
    }
    let second_dir = std::fs::canonicalize(case.join("latest")).unwrap();
    assert_ne!(first_dir, second_dir);
    let folders: Vec<_> = std::fs::read_dir(&case)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .filter(|n| n != "latest")
        .collect();
    assert_eq!(folders.len(), 2, "{folders:?}");
    for d in [&first_dir, &second_dir] {
        assert!(d.join("summary.json").is_file() && d.join("study.json").is_file());
        no_import_folders(d);
    }
    no_import_folders(cwd.path());

    // An explicit --out that holds a study is refused before anything runs, and kept.
    let out = first_dir.to_str().unwrap();
    let start = Instant::now();
    let refused = ies(cwd.path(), &[&args[..], &["--out", out]].concat());
    assert!(!refused.status.success());
    assert!(
        stderr(&refused).contains("not empty"),
        "{}",
        stderr(&refused)
    );
    assert!(start.elapsed() < Duration::from_secs(60));
    let kept = tree(&case);
    assert_eq!(kept, after);
    // --force replaces it.
    let forced = ies(
        cwd.path(),
        &[&args[..], &["--out", out, "--force"]].concat(),
    );
    assert!(forced.status.success(), "{}", stderr(&forced));
}

#[test]
fn an_interrupted_run_leaves_a_readable_partial_result_and_no_temporary_folder() {
    interrupted_by("INT");
}

#[test]
fn a_run_stopped_by_sigterm_ends_as_one_stopped_by_sigint() {
    interrupted_by("TERM");
}

/// A P1 day stopped by SIG`signal` at 5 %: non-zero exit, the CSV up to the stop, summaries
/// marked incomplete with the signal's name, no temporary folder.
fn interrupted_by(signal: &str) {
    let (name, flag) = (format!("SIG{signal}"), format!("-{signal}"));
    let cwd = tempfile::tempdir().unwrap();
    let fmu = fmu();
    let out = cwd.path().join("study");
    let child = Command::new(env!("CARGO_BIN_EXE_ies"))
        .current_dir(cwd.path())
        .env("TMPDIR", cwd.path())
        .args([
            "run",
            "--problems",
            "P1",
            "--hours",
            "24",
            "--fmu",
            fmu.to_str().unwrap(),
        ])
        .args(["--out", out.to_str().unwrap()])
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    // Plain progress lines (stderr is a pipe): wait for the run to be under way.
    let (status, _, lines) = common::signal_at_line(child, &["P1 c=25%", "  5 %"], &flag);
    let text = lines.join("\n");
    assert!(
        !status.success(),
        "an interrupted study exits non-zero:\n{text}"
    );
    assert!(text.contains(&format!("stopped by {name}")), "{text}");
    assert!(text.contains("%"), "plain progress lines: {text}");

    let seed_dir = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| {
            p.file_name()
                .unwrap()
                .to_string_lossy()
                .starts_with("seed_")
        })
        .expect("a realization folder");
    let run: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(seed_dir.join("P1.run.json")).unwrap())
            .unwrap();
    assert_eq!(run["complete"], false);
    assert!(
        run["end"]
            .as_str()
            .unwrap()
            .contains(&format!("interrupted by {name}")),
        "{run}"
    );
    let csv = std::fs::read_to_string(seed_dir.join("P1.csv")).unwrap();
    let rows = csv.lines().count() - 1;
    assert!(rows > 17_280 / 20 && rows < 17_280, "{rows} rows");
    for s in [out.join("summary.json"), seed_dir.join("summary.json")] {
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&s).unwrap()).unwrap();
        assert_eq!(v["complete"], false, "{}", s.display());
    }
    let seed: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(seed_dir.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(seed["problems"]["P1"]["steps"], rows as u64 - 1);
    assert!(seed["incomplete"]["P1"].is_string());
    no_import_folders(cwd.path());
    no_import_folders(&out);
    no_import_folders(&seed_dir);
}

/// The files one process and the merged shards must write identically.
fn compared(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    tree(dir)
        .into_iter()
        .filter(|(p, _)| {
            let name = p.file_name().unwrap().to_string_lossy();
            name == "summary.json" || name == "tables.md"
        })
        .collect()
}

#[test]
fn merged_shards_equal_one_run_and_a_rerun_shard_skips_its_runs() {
    let cwd = tempfile::tempdir().unwrap();
    let fmu = fmu();
    let common = [
        "run",
        "--problems",
        "schedule,P1",
        "--seeds",
        "2",
        "--hours",
        "0.05",
        "--fmu",
        fmu.to_str().unwrap(),
    ];
    let whole = cwd.path().join("whole");
    let o = ies(
        cwd.path(),
        &[&common[..], &["--out", whole.to_str().unwrap()]].concat(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let shards: Vec<PathBuf> = (1..=3)
        .map(|k| cwd.path().join(format!("shard{k}")))
        .collect();
    for (k, dir) in shards.iter().enumerate() {
        let spec = format!("{}/3", k + 1);
        let o = ies(
            cwd.path(),
            &[
                &common[..],
                &["--shard", &spec, "--out", dir.to_str().unwrap()],
            ]
            .concat(),
        );
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(
            !dir.join("summary.json").exists(),
            "a shard is not aggregated"
        );
    }
    // A rerun shard skips its complete runs (their files stay as they were).
    let before = tree(&shards[0]);
    let o = ies(
        cwd.path(),
        &[
            &common[..],
            &["--shard", "1/3", "--out", shards[0].to_str().unwrap()],
        ]
        .concat(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let after = tree(&shards[0]);
    for (p, bytes) in &before {
        if p.to_string_lossy().ends_with(".run.json") || p.to_string_lossy().ends_with(".csv") {
            assert_eq!(after.get(p), Some(bytes), "{} was rerun", p.display());
        }
    }
    // A shard of another study is refused.
    let o = ies(
        cwd.path(),
        &[
            "run",
            "--problems",
            "P1",
            "--hours",
            "0.05",
            "--fmu",
            fmu.to_str().unwrap(),
            "--shard",
            "1/3",
            "--out",
            shards[0].to_str().unwrap(),
        ],
    );
    assert!(
        !o.status.success() && stderr(&o).contains("another study"),
        "{}",
        stderr(&o)
    );

    let merged = cwd.path().join("merged");
    let mut args = vec!["merge".to_string()];
    args.extend(shards.iter().map(|s| s.display().to_string()));
    args.extend(["--out".to_string(), merged.display().to_string()]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = ies(cwd.path(), &args);
    assert!(o.status.success(), "{}", stderr(&o));

    let (a, b) = (compared(&whole), compared(&merged));
    assert!(a.len() >= 2 + 2 * 2, "{:?}", a.keys().collect::<Vec<_>>());
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    for (p, bytes) in &a {
        assert!(
            b[p] == *bytes,
            "{} differs between one run and the merged shards",
            p.display()
        );
    }
    // Both seeds' statistics: n = 2 and a confidence interval for every pair.
    let top: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(merged.join("summary.json")).unwrap())
            .unwrap();
    let seeds = top["seeds"].as_array().unwrap();
    assert_eq!(seeds.len(), 2);
    assert_ne!(seeds[0], seeds[1]);
    for (name, indices) in [
        ("schedule", &["E_p", "E_t", "E_e", "E_glb"][..]),
        ("P1", &["E_p", "E_t", "E_e", "E_glb", "iterations"][..]),
    ] {
        for index in indices {
            let s = &top["problems"][name][index];
            assert_eq!(s["n"], 2, "{name}.{index}");
            assert!(s["min"].as_f64().unwrap() <= s["mean"].as_f64().unwrap());
            assert!(s["mean"].as_f64().unwrap() <= s["max"].as_f64().unwrap());
        }
    }
    // The plan open loop has no coordination rounds: no iterations index, and none paired.
    assert!(top["problems"]["schedule"].get("iterations").is_none());
    assert!(top["paired"]["schedule-P1"].get("iterations").is_none());
    assert!(top["problems"]["P1"]["iterations"]["min"].as_f64().unwrap() >= 1.0);
    let p = &top["paired"]["schedule-P1"]["E_p"];
    let (lo, hi) = (
        p["ci95"][0].as_f64().unwrap(),
        p["ci95"][1].as_f64().unwrap(),
    );
    assert!(lo <= p["mean"].as_f64().unwrap() && p["mean"].as_f64().unwrap() <= hi);
    assert_eq!(top["runs"].as_array().unwrap().len(), 4);
}

#[test]
fn the_command_line_refuses_what_cannot_run_with_the_range() {
    let cwd = tempfile::tempdir().unwrap();
    let fmu = fmu();
    let f = fmu.to_str().unwrap();
    for (args, expected) in [
        (vec!["--hours", "-1"], "--hours -1 must be in (0, 24]"),
        (vec!["--hours", "1e-9"], "shorter than one 5 s step"),
        (
            vec!["--start-hour", "-2"],
            "--start-hour -2 must be in [0, 24)",
        ),
        (vec!["--seeds", "0"], "--seeds 0 must be in [1, 10000]"),
        (vec!["--jobs", "-3"], "--jobs -3 must be at least 1"),
        (
            vec!["--shard", "4/3", "--out", "x"],
            "expected K/N with 1 <= K <= N",
        ),
    ] {
        let o = ies(cwd.path(), &[&["run", "--fmu", f][..], &args].concat());
        assert!(!o.status.success(), "{args:?}");
        let e = stderr(&o);
        assert!(e.contains(expected), "{args:?}: {e}");
    }
    assert!(!cwd.path().join("results").exists(), "nothing written");
    // Every cause once.
    let o = ies(cwd.path(), &["run", "--case", "7", "--fmu", f]);
    let e = stderr(&o);
    assert_eq!(e.matches("not 7").count(), 1, "{e}");
}

#[test]
fn bench_refuses_a_time_outside_the_day_with_the_range_before_any_compute() {
    let cwd = tempfile::tempdir().unwrap();
    // No FMU where the command would look: a refusal that came after the set-up would name it.
    let missing = cwd.path().join("no.fmu");
    for (time, expected) in [
        ("-1", "--time -1 must be in [600, 86400) s"),
        ("-3600.5", "--time -3600.5 must be in [600, 86400) s"),
        ("599", "--time 599 must be in [600, 86400) s"),
        ("86400", "--time 86400 must be in [600, 86400) s"),
        ("NaN", "--time NaN must be in [600, 86400) s"),
    ] {
        let o = ies(
            cwd.path(),
            &["bench", "--time", time, "--fmu", missing.to_str().unwrap()],
        );
        assert!(!o.status.success(), "{time}");
        let e = stderr(&o);
        assert!(e.contains(expected), "{time}: {e}");
        assert!(!e.contains("no.fmu"), "{time}: {e}");
    }
    assert_eq!(
        std::fs::read_dir(cwd.path()).unwrap().count(),
        0,
        "nothing written"
    );
}

#[test]
fn whole_number_and_time_options_read_a_sign_and_refuse_it_with_the_range() {
    // Each of these used to end with clap's "unexpected argument '-1' found".
    let cwd = tempfile::tempdir().unwrap();
    let fmu = fmu();
    let f = fmu.to_str().unwrap();
    let range = "9223372036854775807";
    for (args, expected) in [
        (
            vec!["decompose", "--communities", "-1"],
            format!("-1 is not in 0..{range}"),
        ),
        (
            vec!["decompose", "--seed", "-1"],
            format!("-1 is not in 0..{range}"),
        ),
        (
            vec!["decompose", "--min-loops", "-3"],
            format!("-3 is not in 0..{range}"),
        ),
        (
            vec!["decompose", "--bench", "--sizes", "1000,-5"],
            format!("-5 is not in 1..{range}"),
        ),
        (
            vec!["decompose", "--bench", "--reference-timeout", "-1"],
            "--reference-timeout -1 must be a positive number of seconds".to_string(),
        ),
        (
            vec!["bench", "--horizon", "-1"],
            format!("-1 is not in 1..{range}"),
        ),
        (
            vec!["bench", "--repeats", "0"],
            format!("0 is not in 1..{range}"),
        ),
        (
            vec!["simulate", f, "--step", "-1"],
            "the output interval must be positive (got -1)".to_string(),
        ),
        (
            vec!["schedule", "--case", "3", "--capacity", "-0.1"],
            "not -0.1".to_string(),
        ),
        (
            vec!["schedule", "--case", "1", "--seed", "-1"],
            format!("-1 is not in 0..{range}"),
        ),
        (
            vec!["run", "--seed", "-1"],
            format!("-1 is not in 0..{range}"),
        ),
        (
            vec!["federate", "--seed", "-1"],
            format!("-1 is not in 0..{range}"),
        ),
        (
            vec!["federate", "--sites", "-2"],
            format!("-2 is not in 1..{range}"),
        ),
        (
            vec!["federate", "--site", "-1"],
            format!("-1 is not in 0..{range}"),
        ),
        (
            vec!["federate", "--case", "-1"],
            format!("-1 is not in 1..{range}"),
        ),
        (
            vec!["federate", "--bench", "0"],
            format!("0 is not in 1..{range}"),
        ),
        (
            vec!["serve", "--max-sessions", "0"],
            format!("0 is not in 1..{range}"),
        ),
        (
            vec!["serve", "--idle-timeout", "-5"],
            format!("-5 is not in 1..{range}"),
        ),
    ] {
        let o = ies(cwd.path(), &args);
        assert!(!o.status.success(), "{args:?}");
        let e = stderr(&o);
        assert!(e.contains(&expected), "{args:?}: {e}");
        assert!(!e.contains("unexpected argument"), "{args:?}: {e}");
    }
    assert_eq!(std::fs::read_dir(cwd.path()).unwrap().count(), 0);
    // Values in range still run.
    let o = ies(
        cwd.path(),
        &[
            "decompose",
            "--json",
            "--communities",
            "0",
            "--min-loops",
            "0",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
}
