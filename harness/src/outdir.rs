//! The results folder: results are never overwritten, mixed or half-written.
//!
//! - A study without `--out` gets a new folder `results/case<N>/<UTC timestamp>-<seed>` and the
//!   link `results/case<N>/latest` to it. An explicit `--out` must be missing or empty; an
//!   existing study there is refused unless `--force` (which removes it first), and the check
//!   comes before any computation. A shard (`--shard K/N`) reuses its own folder when it holds
//!   the same shard of the same study: the runs already complete are skipped.
//! - Every file is written under a temporary name in its folder and renamed when complete
//!   ([`write_atomic`]); the aggregate files of a folder are written into a staging folder and
//!   renamed one by one ([`Staging`]), so a crash leaves complete files only.

use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use serde::Serialize;

/// Errors of the results folder.
#[derive(Debug, thiserror::Error)]
pub enum OutError {
    /// The folder holds something and `--force` was not given.
    #[error(
        "{0} exists and is not empty: choose another --out, leave --out away for a new \
         timestamped folder, or add --force to replace it"
    )]
    NotEmpty(PathBuf),
    /// `--force` on a folder that is not a study's.
    #[error("{0} is not a study folder (no study.json or summary.json): not removing it")]
    NotAStudy(PathBuf),
    /// A file operation failed.
    #[error("{path}: {source}")]
    Io {
        /// The path.
        path: PathBuf,
        /// The error.
        #[source]
        source: io::Error,
    },
}

fn io_err(path: &Path) -> impl FnOnce(io::Error) -> OutError + '_ {
    move |source| OutError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Name of the link to the newest study in a case's default folder.
pub const LATEST: &str = "latest";

/// The temporary name `path` is written under: `.<name>.tmp-<pid>` in the same folder.
fn temporary(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// Writes `path` through a temporary file renamed into place when complete.
pub fn write_atomic_with(
    path: &Path,
    write: impl FnOnce(&mut io::BufWriter<fs::File>) -> io::Result<()>,
) -> Result<(), OutError> {
    let tmp = temporary(path);
    let result = (|| {
        let mut w = io::BufWriter::new(fs::File::create(&tmp)?);
        write(&mut w)?;
        w.into_inner()
            .map_err(io::IntoInnerError::into_error)?
            .sync_all()?;
        fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result.map_err(io_err(path))
}

/// Writes `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutError> {
    write_atomic_with(path, |w| w.write_all(bytes))
}

/// Writes `value` as pretty JSON (with a final newline) to `path` atomically.
pub fn write_json(path: &Path, value: &impl Serialize) -> Result<(), OutError> {
    let text = serde_json::to_string_pretty(value).map_err(|e| OutError::Io {
        path: path.to_path_buf(),
        source: io::Error::other(e),
    })?;
    write_atomic(path, format!("{text}\n").as_bytes())
}

/// Creates `dir` and its parents.
pub fn create_dir(dir: &Path) -> Result<(), OutError> {
    fs::create_dir_all(dir).map_err(io_err(dir))
}

/// Whether `dir` is missing or an empty folder.
fn is_empty(dir: &Path) -> Result<bool, OutError> {
    match fs::read_dir(dir) {
        Ok(mut entries) => Ok(entries.next().is_none()),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(true),
        Err(e) => Err(io_err(dir)(e)),
    }
}

/// An explicit `--out`: created if missing, refused if it holds anything (unless `force`: then
/// an earlier study there is removed first).
pub fn claim(out: &Path, force: bool) -> Result<(), OutError> {
    if !is_empty(out)? {
        if !force {
            return Err(OutError::NotEmpty(out.to_path_buf()));
        }
        if !(out.join("study.json").exists() || out.join("summary.json").exists()) {
            return Err(OutError::NotAStudy(out.to_path_buf()));
        }
        fs::remove_dir_all(out).map_err(io_err(out))?;
    }
    create_dir(out)
}

/// A new folder `<parent>/<UTC timestamp>-<seed>` (`-2`, `-3` ... appended if a study of the
/// same second and seed exists), and `<parent>/latest` pointing to it.
pub fn new_timestamped(parent: &Path, seed: u64) -> Result<PathBuf, OutError> {
    create_dir(parent)?;
    let stamp = chrono::Utc::now().format("%Y%m%dT%H%M%SZ");
    for n in 1.. {
        let name = if n == 1 {
            format!("{stamp}-{seed}")
        } else {
            format!("{stamp}-{seed}-{n}")
        };
        let dir = parent.join(&name);
        match fs::create_dir(&dir) {
            Ok(()) => {
                link_latest(parent, &name)?;
                return Ok(dir);
            }
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(io_err(&dir)(e)),
        }
    }
    unreachable!("the loop returns")
}

/// Points `<parent>/latest` at `name` (a relative link, replaced atomically).
fn link_latest(parent: &Path, name: &str) -> Result<(), OutError> {
    let link = parent.join(LATEST);
    let tmp = temporary(&link);
    let _ = fs::remove_file(&tmp);
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(name, &tmp).map_err(io_err(&tmp))?;
        fs::rename(&tmp, &link).map_err(io_err(&link))?;
    }
    #[cfg(not(unix))]
    {
        // No symbolic links without privileges: the name of the newest study instead.
        write_atomic(&link, format!("{name}\n").as_bytes())?;
    }
    Ok(())
}

/// A staging folder inside `dir` for files that appear together: written there, then renamed
/// into `dir` one by one by [`Staging::commit`]; dropped uncommitted, it is removed.
pub struct Staging {
    dir: PathBuf,
    staging: PathBuf,
    committed: bool,
}

impl Staging {
    /// A new staging folder in `dir` (created with it).
    pub fn new(dir: &Path) -> Result<Self, OutError> {
        let staging = dir.join(format!(".staging-{}", std::process::id()));
        let _ = fs::remove_dir_all(&staging);
        create_dir(&staging)?;
        Ok(Self {
            dir: dir.to_path_buf(),
            staging,
            committed: false,
        })
    }

    /// Where to write.
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// Moves every file into the folder (replacing files of the same names).
    pub fn commit(mut self) -> Result<(), OutError> {
        let entries = fs::read_dir(&self.staging).map_err(io_err(&self.staging))?;
        let mut names: Vec<_> = entries
            .map(|e| e.map(|e| e.file_name()))
            .collect::<Result<_, _>>()
            .map_err(io_err(&self.staging))?;
        names.sort();
        for name in names {
            let to = self.dir.join(&name);
            fs::rename(self.staging.join(&name), &to).map_err(io_err(&to))?;
        }
        self.committed = true;
        fs::remove_dir(&self.staging).map_err(io_err(&self.staging))
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_dir_all(&self.staging);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_existing_study_is_refused_without_force_and_replaced_with_it() {
        let root = tempfile::tempdir().unwrap();
        let out = root.path().join("study");
        claim(&out, false).unwrap();
        write_atomic(&out.join("summary.json"), b"{}\n").unwrap();
        let err = claim(&out, false).unwrap_err().to_string();
        assert!(
            err.contains("not empty") && err.contains("--force"),
            "{err}"
        );
        assert_eq!(fs::read(out.join("summary.json")).unwrap(), b"{}\n");
        claim(&out, true).unwrap();
        assert!(is_empty(&out).unwrap());
        // Not a study: --force does not remove it.
        let other = root.path().join("other");
        create_dir(&other).unwrap();
        fs::write(other.join("notes.txt"), "keep").unwrap();
        assert!(matches!(claim(&other, true), Err(OutError::NotAStudy(_))));
        assert!(other.join("notes.txt").exists());
    }

    #[test]
    fn timestamped_folders_are_new_and_latest_follows() {
        let root = tempfile::tempdir().unwrap();
        let a = new_timestamped(root.path(), 7).unwrap();
        let b = new_timestamped(root.path(), 7).unwrap();
        assert_ne!(a, b);
        assert!(a.file_name().unwrap().to_string_lossy().ends_with("-7"));
        let latest = fs::canonicalize(root.path().join(LATEST)).unwrap();
        assert_eq!(latest, fs::canonicalize(&b).unwrap());
    }

    #[test]
    fn atomic_writes_leave_no_temporary_and_staging_commits_together() {
        let root = tempfile::tempdir().unwrap();
        let f = root.path().join("a.json");
        write_json(&f, &[1, 2]).unwrap();
        assert_eq!(fs::read_to_string(&f).unwrap(), "[\n  1,\n  2\n]\n");
        let failed = write_atomic_with(&root.path().join("b.csv"), |_| {
            Err(io::Error::other("disk full"))
        });
        assert!(failed.is_err());
        let names: Vec<_> = fs::read_dir(root.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("a.json")]);

        let s = Staging::new(root.path()).unwrap();
        write_atomic(&s.path().join("x.md"), b"x").unwrap();
        assert!(!root.path().join("x.md").exists());
        s.commit().unwrap();
        assert!(root.path().join("x.md").exists());
        let dropped = Staging::new(root.path()).unwrap();
        let staging = dropped.path().to_path_buf();
        drop(dropped);
        assert!(!staging.exists());
    }
}
