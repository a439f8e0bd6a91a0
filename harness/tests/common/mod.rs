//! Set-up shared by the harness's integration tests: the `ies` binary in a fresh folder, and
//! the files a study leaves there (its realization's `seed_*` folder, run files, summary).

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
