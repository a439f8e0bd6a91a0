//! The study folder's layout and the files that make it restartable and mergeable.
//!
//! ```text
//! <study>/study.json                 what the study is (case, capacities, seeds, controllers,
//!                                    window, preview, FMU GUID; a shard adds `shard`)
//! <study>/summary.json, tables.md    statistics over seeds (Case 3: per capacity in
//!                                    `capacities`, and in capacity_XX/summary.json)
//! <study>/[capacity_XX/]seed_<seed>/ one realization: <controller>.csv (time series),
//!                                    <controller>.run.json (how the run ended, its indices,
//!                                    wall time), settings.json, and the aggregate files
//!                                    summary.json, tables.md, timings.json, figures
//! ```
//!
//! A run is one (seed, capacity, controller); its `.run.json` is written last, after its CSV,
//! so a run is complete exactly when its `.run.json` says so.

use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::error::{ReadFileError, StudyError};
use crate::kpi::FinalKpis;
use crate::results::Kind;

/// `--shard K/N`: the K-th (1-based) of N slices of a study's runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This slice, 1 ..= count.
    pub index: usize,
    /// Number of slices.
    pub count: usize,
}

impl FromStr for Shard {
    type Err = StudyError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || StudyError::Usage(format!("--shard {s}: expected K/N with 1 <= K <= N"));
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if !(1..=count).contains(&index) {
            return Err(bad());
        }
        Ok(Self { index, count })
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// `study.json`: everything that decides a study's results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudyDef {
    /// The paper's case.
    pub case: u32,
    /// Capacities c (fractions).
    pub capacities: Vec<f64>,
    /// Seeds of the realizations (the first is `--seed`).
    pub seeds: Vec<u64>,
    /// Controllers, in study order.
    pub controllers: Vec<String>,
    /// Start, hours since 00:00.
    pub start_h: f64,
    /// Simulated hours.
    pub hours: f64,
    /// Communication step, s.
    pub step_s: f64,
    /// What the controllers predict the disturbances with.
    pub preview: String,
    /// The scenario: a name of `scenarios/` or a file.
    #[serde(default = "default_scenario")]
    pub scenario: String,
    /// The QP path of the controllers' MPCs (`sparse` or `condensed` for every one, `default`
    /// for each controller's own: condensed for every controller since P2 to P4 joined P1 on
    /// it; absent before it was selectable: `sparse`).
    #[serde(default = "default_qp_path")]
    pub qp_path: String,
    /// GUID of the FMU.
    pub fmu_guid: String,
    /// The slice a shard runs (absent for a whole study).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<Shard>,
}

fn default_scenario() -> String {
    scenario::DEFAULT_SCENARIO.to_string()
}

fn default_qp_path() -> String {
    controllers::problems::QpPath::default().name().to_string()
}

/// One run of a study.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunId {
    /// Seed of the realization.
    pub seed: u64,
    /// Capacity c.
    pub capacity: f64,
    /// Controller.
    pub kind: Kind,
}

impl RunId {
    /// `P1 c=25% seed 20210715`.
    pub fn label(&self) -> String {
        format!(
            "{} c={:.0}% seed {}",
            self.kind,
            self.capacity * 100.0,
            self.seed
        )
    }
}

impl StudyDef {
    /// The controllers, parsed.
    pub fn kinds(&self) -> Result<Vec<Kind>, StudyError> {
        self.controllers
            .iter()
            .map(|c| c.parse().map_err(StudyError::from))
            .collect()
    }

    /// Every run of the whole study, in the canonical order (seed, capacity, controller).
    pub fn all_runs(&self) -> Result<Vec<RunId>, StudyError> {
        let kinds = self.kinds()?;
        let mut runs = Vec::new();
        for &seed in &self.seeds {
            for &capacity in &self.capacities {
                for &kind in &kinds {
                    runs.push(RunId {
                        seed,
                        capacity,
                        kind,
                    });
                }
            }
        }
        Ok(runs)
    }

    /// The runs of this study's shard (all of them without one): every `count`-th run of
    /// [`StudyDef::all_runs`] from the `index`-th on.
    pub fn runs(&self) -> Result<Vec<RunId>, StudyError> {
        let all = self.all_runs()?;
        Ok(match self.shard {
            None => all,
            Some(s) => all
                .into_iter()
                .enumerate()
                .filter(|(i, _)| i % s.count == s.index - 1)
                .map(|(_, r)| r)
                .collect(),
        })
    }

    /// Whether the study sweeps capacities (one folder per capacity).
    pub fn per_capacity(&self) -> bool {
        self.capacities.len() > 1
    }

    /// The folder of a capacity's statistics (the study folder unless it sweeps).
    pub fn capacity_dir(&self, out: &Path, capacity: f64) -> PathBuf {
        if self.per_capacity() {
            out.join(format!("capacity_{:02.0}", capacity * 100.0))
        } else {
            out.to_path_buf()
        }
    }

    /// The folder of one realization.
    pub fn realization_dir(&self, out: &Path, seed: u64, capacity: f64) -> PathBuf {
        self.capacity_dir(out, capacity)
            .join(format!("seed_{seed}"))
    }

    /// The same study without its shard.
    pub fn whole(&self) -> Self {
        Self {
            shard: None,
            ..self.clone()
        }
    }
}

/// `<controller>.run.json`: how one run ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunFile {
    /// Controller.
    pub controller: String,
    /// Seed of the realization.
    pub seed: u64,
    /// Capacity c.
    pub capacity: f64,
    /// What the controller predicted the disturbances with.
    pub preview: String,
    /// Whether every step ran.
    pub complete: bool,
    /// `complete`, `interrupted by SIGINT at ...` or `failed at ...: <error>`.
    pub end: String,
    /// The indices over the steps that ran (absent when no step ran: then there is no CSV).
    pub kpis: Option<FinalKpis>,
    /// Wall time of the closed loop, s.
    pub wall_time_s: f64,
    /// Controller calls that failed and were replaced (`closed_loop::fallback`).
    #[serde(default)]
    pub controller_fallbacks: u64,
    /// QPs of the controller's MPCs that the condensed path did not solve and sent to clarabel
    /// (the `qp_fallbacks` metric summed over the run; 0 on the sparse path).
    #[serde(default)]
    pub qp_fallbacks: u64,
    /// The first of them: `at <time> s: <error>`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub first_controller_failure: Option<String>,
}

/// The time series of a run.
pub fn csv_path(dir: &Path, kind: Kind) -> PathBuf {
    dir.join(format!("{}.csv", kind.name()))
}

/// How a run ended.
pub fn run_file_path(dir: &Path, kind: Kind) -> PathBuf {
    dir.join(format!("{}.run.json", kind.name()))
}

/// The JSON file at `path` as a `T`, if there is one.
fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<Option<T>, StudyError> {
    let err = |source: ReadFileError| StudyError::Read {
        path: path.to_path_buf(),
        source,
    };
    match std::fs::read_to_string(path) {
        Ok(text) => serde_json::from_str(&text)
            .map(Some)
            .map_err(|e| err(e.into())),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(err(e.into())),
    }
}

/// The run file at `path`, if there is one.
pub fn read_run_file(path: &Path) -> Result<Option<RunFile>, StudyError> {
    read_json(path)
}

/// `study.json` of `dir`, if there is one.
pub fn read_study(dir: &Path) -> Result<Option<StudyDef>, StudyError> {
    read_json(&dir.join("study.json"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn def(shard: Option<Shard>) -> StudyDef {
        StudyDef {
            case: 3,
            capacities: vec![0.0, 0.05, 0.1],
            seeds: vec![1, 2],
            controllers: vec!["P1".into(), "P2".into()],
            start_h: 0.0,
            hours: 1.0,
            step_s: 5.0,
            preview: "perfect".into(),
            scenario: "hot-summer-day".into(),
            qp_path: "sparse".into(),
            fmu_guid: "g".into(),
            shard,
        }
    }

    #[test]
    fn shards_partition_the_runs() {
        let all = def(None).all_runs().unwrap();
        assert_eq!(all.len(), 2 * 3 * 2);
        let mut seen = Vec::new();
        for index in 1..=5 {
            let part = def(Some(Shard { index, count: 5 })).runs().unwrap();
            assert!(part.len() >= 2);
            seen.extend(part.iter().map(|r| r.label()));
        }
        seen.sort();
        let mut expected: Vec<String> = all.iter().map(RunId::label).collect();
        expected.sort();
        assert_eq!(seen, expected);
    }

    #[test]
    fn shard_specs_are_checked() {
        assert_eq!(
            "2/3".parse::<Shard>().unwrap(),
            Shard { index: 2, count: 3 }
        );
        for bad in ["0/3", "4/3", "3", "a/b", "1/0"] {
            let err = bad.parse::<Shard>().unwrap_err().to_string();
            assert!(err.contains("1 <= K <= N"), "{bad}: {err}");
        }
    }

    #[test]
    fn folders_per_capacity_only_for_a_sweep() {
        let out = Path::new("/r");
        let sweep = def(None);
        assert_eq!(
            sweep.realization_dir(out, 2, 0.05),
            Path::new("/r/capacity_05/seed_2")
        );
        let one = StudyDef {
            capacities: vec![0.25],
            ..sweep
        };
        assert_eq!(one.realization_dir(out, 2, 0.25), Path::new("/r/seed_2"));
    }
}
