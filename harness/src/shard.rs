//! `ies merge`: joins the folders of a study's shards (`ies run --shard K/N`) into the study
//! one process would have written: the shards' run files are copied into a new folder and
//! aggregated there exactly as `ies run` aggregates its own ([`crate::aggregate`]).

use std::path::{Path, PathBuf};

use scenario::Scenario;

use crate::aggregate::{aggregate, Aggregate};
use crate::error::{MergeError, StudyError};
use crate::layout::{csv_path, read_run_file, read_study, run_file_path, RunId, StudyDef};
use crate::outdir::{self, write_atomic, write_json};

/// Arguments of `ies merge`.
#[derive(Debug, Clone, clap::Args)]
pub struct MergeArgs {
    /// The shards' folders (each written by `ies run --shard K/N --out DIR`).
    #[arg(required = true, num_args = 1..)]
    pub dirs: Vec<PathBuf>,
    /// The merged study's folder (must be missing or empty unless --force).
    #[arg(long)]
    pub out: PathBuf,
    /// Replace an earlier study in --out.
    #[arg(long)]
    pub force: bool,
}

/// `ies merge` from the command line.
pub fn main(args: &MergeArgs) -> Result<(), StudyError> {
    let result = merge(&args.dirs, &args.out, args.force);
    // A merge of incomplete runs writes its folder and then reports them.
    let aggregate = result?;
    if !aggregate.incomplete.is_empty() {
        return Err(StudyError::Runs {
            out: args.out.clone(),
            runs: aggregate.incomplete,
        });
    }
    println!("{}", args.out.join("tables.md").display());
    Ok(())
}

fn copy_atomic(from: &Path, to: &Path) -> Result<(), StudyError> {
    let bytes = std::fs::read(from).map_err(|e| StudyError::Read {
        path: from.to_path_buf(),
        source: e.into(),
    })?;
    write_atomic(to, &bytes)?;
    Ok(())
}

/// The shard folder that holds `id`, preferring one where it completed.
fn holder<'a>(
    shards: &'a [(PathBuf, StudyDef)],
    id: &RunId,
) -> Result<Option<&'a (PathBuf, StudyDef)>, StudyError> {
    let mut found = None;
    for s in shards {
        let dir = s.1.realization_dir(&s.0, id.seed, id.capacity);
        match read_run_file(&run_file_path(&dir, id.kind))? {
            Some(f) if f.complete => return Ok(Some(s)),
            Some(_) => found = found.or(Some(s)),
            None => {}
        }
    }
    Ok(found)
}

/// Merges the shards in `dirs` into `out`.
pub fn merge(dirs: &[PathBuf], out: &Path, force: bool) -> Result<Aggregate, StudyError> {
    let mut shards = Vec::new();
    for d in dirs {
        let def = read_study(d)?.ok_or_else(|| MergeError::NotAShard(d.clone()))?;
        shards.push((d.clone(), def));
    }
    let whole = shards[0].1.whole();
    for (d, def) in &shards {
        if def.whole() != whole {
            return Err(MergeError::OtherStudy {
                shard: d.clone(),
                first: shards[0].0.clone(),
            }
            .into());
        }
    }
    let mut missing = Vec::new();
    let mut sources = Vec::new();
    for id in whole.all_runs()? {
        match holder(&shards, &id)? {
            Some(s) => sources.push((id, s)),
            None => missing.push(format!("  {}", id.label())),
        }
    }
    if !missing.is_empty() {
        return Err(MergeError::Missing { runs: missing }.into());
    }
    outdir::claim(out, force)?;
    write_json(&out.join("study.json"), &whole)?;
    for (id, (dir, def)) in &sources {
        let from = def.realization_dir(dir, id.seed, id.capacity);
        let to = whole.realization_dir(out, id.seed, id.capacity);
        outdir::create_dir(&to)?;
        let settings = to.join("settings.json");
        if !settings.exists() {
            copy_atomic(&from.join("settings.json"), &settings)?;
        }
        let csv = csv_path(&from, id.kind);
        if csv.exists() {
            copy_atomic(&csv, &csv_path(&to, id.kind))?;
        }
        // The run file last: a run is complete when its run file says so.
        copy_atomic(&run_file_path(&from, id.kind), &run_file_path(&to, id.kind))?;
    }
    aggregate(out, &whole, &Scenario::named_or_load(&whole.scenario)?)
}
