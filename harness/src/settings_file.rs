//! `settings.json` of a realization: the study, the run's settings, the day-ahead plan, the
//! FMU, the git revision and the versions that produced it.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

use controllers::problems::Setup;
use schedule::{Schedule, ScheduleSettings};
use serde::Serialize;

use crate::closed_loop::RunSettings;
use crate::error::StudyError;
use crate::kpi::Normalization;
use crate::layout::{RunId, StudyDef};
use crate::locate::workspace_root;
use crate::outdir::write_json;
use crate::results::STEP_S;

/// Settings, git revision and versions of a realization (`settings.json`).
#[derive(Debug, Serialize)]
struct SettingsFile<'a> {
    command_line: Vec<String>,
    study: &'a StudyDef,
    case: u32,
    capacity: f64,
    seed: u64,
    run: RunSettings,
    schedule: ScheduleSettings,
    normalization: Normalization,
    scenario: Option<String>,
    fmu: FmuInfo,
    git: GitInfo,
    versions: BTreeMap<&'static str, String>,
    day_ahead_plan: &'a Schedule,
}

#[derive(Debug, Serialize)]
struct FmuInfo {
    path: String,
    guid: String,
    fmi_version: String,
    generation_tool: Option<String>,
}

#[derive(Debug, Serialize)]
struct GitInfo {
    revision: Option<String>,
    dirty: Option<bool>,
}

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git")
        .args(args)
        .current_dir(workspace_root())
        .output()
        .ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

/// `settings.json` of realization `id` of study `def` into `dir`: runs of `duration_s` from
/// `start_s` through the FMU at `fmu` (described by `md`), built from `setup`.
pub(crate) fn write(
    fmu: &Path,
    start_s: f64,
    duration_s: f64,
    def: &StudyDef,
    dir: &Path,
    md: &fmi_import::ModelDescription,
    id: &RunId,
    setup: &Setup,
) -> Result<(), StudyError> {
    let mut versions = BTreeMap::new();
    versions.insert("ies", env!("CARGO_PKG_VERSION").to_string());
    versions.insert(
        "fmu-plant (FMU generation tool)",
        md.generation_tool.clone().unwrap_or_default(),
    );
    let revision = git(&["rev-parse", "HEAD"]);
    let dirty = revision
        .as_ref()
        .and_then(|_| git(&["status", "--porcelain", "--untracked-files=no"]))
        .map(|s| !s.is_empty());
    write_json(
        &dir.join("settings.json"),
        &SettingsFile {
            command_line: std::env::args().collect(),
            study: def,
            case: def.case,
            capacity: id.capacity,
            seed: id.seed,
            run: RunSettings {
                t0: start_s,
                duration: duration_s,
                step: STEP_S,
            },
            schedule: ScheduleSettings::for_capacity(id.capacity),
            normalization: Normalization::default(),
            scenario: setup
                .scenario
                .source
                .as_ref()
                .map(|p| p.display().to_string()),
            fmu: FmuInfo {
                path: fmu.display().to_string(),
                guid: md.guid.clone(),
                fmi_version: md.fmi_version.clone(),
                generation_tool: md.generation_tool.clone(),
            },
            git: GitInfo { revision, dirty },
            versions,
            day_ahead_plan: &setup.schedule,
        },
    )?;
    Ok(())
}
