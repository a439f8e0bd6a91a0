//! Set-up shared by the harness's integration tests: the `ies` binary in a fresh folder, the
//! files a study leaves there (its realization's `seed_*` folder, run files, summary), and a
//! P2 closed loop of Case 1 through `ies.fmu`. Each test binary uses a part of it.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

/// `ies` to be run in `cwd`, with its temporary files (the extracted FMUs) there too.
pub fn ies(cwd: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_ies"));
    c.current_dir(cwd).env("TMPDIR", cwd);
    c
}

/// The realization folder (`seed_*`) of the study in `study`.
pub fn seed_dir(study: &Path) -> PathBuf {
    std::fs::read_dir(study)
        .unwrap_or_else(|e| panic!("{}: {e}", study.display()))
        .map(|e| e.unwrap().path())
        .find(|p| {
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with("seed_"))
        })
        .unwrap_or_else(|| panic!("no seed_* folder in {}", study.display()))
}

/// The JSON file at `path`.
pub fn read_json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// `<controller>.run.json` of the study in `study` (one realization).
pub fn run_file(study: &Path, controller: &str) -> serde_json::Value {
    read_json(&seed_dir(study).join(format!("{controller}.run.json")))
}

/// `summary.json` of the study in `study`.
pub fn summary(study: &Path) -> serde_json::Value {
    read_json(&study.join("summary.json"))
}

/// Fails if an extracted FMU folder (`fmi-import-*`) is left in `dir`.
pub fn no_import_folders(dir: &Path) {
    for e in std::fs::read_dir(dir).unwrap() {
        let name = e.unwrap().file_name();
        assert!(
            !name.to_string_lossy().starts_with("fmi-import-"),
            "{name:?} left"
        );
    }
}

/// P2 of Case 1 (25 % capacity, the default day) with `settings`, through `ies.fmu` (found as
/// `ies run` finds it) for `duration` s from `t0`.
pub fn p2_case1(
    settings: controllers::supervisory::SupervisorySettings,
    t0: f64,
    duration: f64,
) -> harness::closed_loop::RunOutput {
    use controllers::problems::{Problem, Setup};
    let plant = plant_model::Plant::default();
    let scenario = scenario::Scenario::default_day().unwrap();
    let realization = scenario.realize(harness::bench::CASE1_CAPACITY).unwrap();
    let schedule = schedule::plan_day(
        &plant,
        &scenario,
        &schedule::ScheduleSettings::for_capacity(realization.capacity),
    )
    .unwrap();
    let setup = Setup::new(
        plant,
        scenario.clone(),
        realization.clone(),
        schedule.clone(),
    )
    .unwrap();
    let config = controllers::supervisory::configuration(Problem::P2, &setup).unwrap();
    let mut p2 = controllers::supervisory::Supervisory::new(&config, &setup, settings).unwrap();
    let fmu = fmi_import::Fmu::open(harness::locate::locate_fmu(None).expect("ies.fmu")).unwrap();
    let run = harness::closed_loop::RunSettings {
        t0,
        duration,
        step: 5.0,
    };
    harness::closed_loop::run(
        harness::closed_loop::RunInputs::new(&fmu, &scenario, &realization, &schedule),
        &mut p2,
        &run,
        |_, _, _| {},
    )
    .unwrap()
}

/// Waits for `child` to end, sending it `signal` (`-INT`, `-TERM`) at the first line of its
/// piped stderr that contains all of `needles`; its exit status, whether it was signalled and
/// every line of its stderr.
pub fn signal_at_line(
    mut child: std::process::Child,
    needles: &[&str],
    signal: &str,
) -> (std::process::ExitStatus, bool, Vec<String>) {
    use std::io::BufRead;
    let err = child.stderr.take().expect("stderr piped");
    let pid = child.id().to_string();
    let mut lines = Vec::new();
    let mut signalled = false;
    for line in std::io::BufReader::new(err).lines() {
        let line = line.unwrap();
        if !signalled && needles.iter().all(|n| line.contains(n)) {
            let sent = Command::new("kill").args([signal, &pid]).status().unwrap();
            assert!(sent.success(), "kill {signal} {pid}");
            signalled = true;
        }
        lines.push(line);
    }
    (child.wait().unwrap(), signalled, lines)
}
