//! The results folder: results are never overwritten, mixed or half-written.
//!
//! - A study without `--out` gets a new folder `results/case<N>/<UTC timestamp>-<seed>` and the
//!   link `results/case<N>/latest` to it. An explicit `--out` must be missing or empty; an
//!   existing study there is refused unless `--force` (which removes it first), and the check
//!   comes before any computation. A shard (`--shard K/N`) reuses its own folder when it holds
//!   the same shard of the same study: the runs already complete are skipped.
//! - Every file is written under a temporary name in its folder and renamed when complete
//!   ([`write_atomic`]); the aggregate files of a folder are written into a staging folder and
//!   moved in together ([`Staging`]): a journal written before the first rename is the commit
//!   point, so a writer killed between two renames leaves a folder that [`recover`] completes,
//!   and one killed before it leaves the folder as it was. [`recover`] also removes the
//!   temporaries of writers that are no longer running; it runs before a folder is written
//!   again.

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

/// Infix of a temporary file's name: `.<name>.tmp-<pid>`.
const TMP_INFIX: &str = ".tmp-";

/// Prefix of a staging folder's name: `.staging-<pid>`.
const STAGING_PREFIX: &str = ".staging-";

/// The journal of a committing staging folder: the names it moves, one per line. Written
/// (atomically) before the first rename, it is the commit point.
const JOURNAL: &str = ".commit";

/// The temporary name `path` is written under: `.<name>.tmp-<pid>` in the same folder.
fn temporary(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    path.with_file_name(format!(".{name}{TMP_INFIX}{}", std::process::id()))
}

/// The writer's process id of a temporary file or staging folder of this module, by its name.
fn writer_of(name: &str) -> Option<u32> {
    let pid = if let Some(rest) = name.strip_prefix(STAGING_PREFIX) {
        rest
    } else if name.starts_with('.') {
        &name[name.rfind(TMP_INFIX)? + TMP_INFIX.len()..]
    } else {
        return None;
    };
    pid.parse().ok()
}

/// Whether process `pid` is running (this one always is). Where that cannot be known (no
/// `/proc`), every writer counts as running and nothing of it is touched.
fn is_running(pid: u32) -> bool {
    pid == std::process::id()
        || !Path::new("/proc/self").exists()
        || Path::new(&format!("/proc/{pid}")).exists()
}

/// The entries of `dir`; none when it does not exist.
fn entries_of(dir: &Path) -> Result<Vec<fs::DirEntry>, OutError> {
    match fs::read_dir(dir) {
        Ok(entries) => entries.collect::<Result<_, _>>().map_err(io_err(dir)),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(Vec::new()),
        Err(e) => Err(io_err(dir)(e)),
    }
}

/// What [`recover`] did in one folder.
#[derive(Debug, Default, PartialEq, Eq)]
pub struct Recovered {
    /// Staging folders whose commit had begun, completed.
    pub completed: usize,
    /// Staging folders whose commit had not begun, removed (the folder keeps its earlier files).
    pub discarded: usize,
    /// Temporaries of writers no longer running, removed.
    pub temporaries: usize,
}

/// Brings `dir` back to a consistent state after a writer was killed: each staging folder of a
/// writer no longer running is completed if its journal exists (the commit had begun: the files
/// not yet moved are moved) and removed otherwise, and the temporaries of writers no longer
/// running are removed. Folders of running writers are left alone. A missing `dir` has nothing
/// to recover.
pub fn recover(dir: &Path) -> Result<Recovered, OutError> {
    let mut done = Recovered::default();
    for entry in entries_of(dir)? {
        let name = entry.file_name().to_string_lossy().into_owned();
        if writer_of(&name).is_none_or(is_running) {
            continue;
        }
        let path = entry.path();
        if name.starts_with(STAGING_PREFIX) {
            let journal = path.join(JOURNAL);
            if journal.exists() {
                let listed = fs::read_to_string(&journal).map_err(io_err(&journal))?;
                let left: Vec<String> = listed
                    .lines()
                    .filter(|n| path.join(n).exists())
                    .map(str::to_owned)
                    .collect();
                move_in(&path, dir, &left)?;
                done.completed += 1;
            } else {
                done.discarded += 1;
            }
            fs::remove_dir_all(&path).map_err(io_err(&path))?;
        } else {
            fs::remove_file(&path).map_err(io_err(&path))?;
            done.temporaries += 1;
        }
    }
    Ok(done)
}

/// [`recover`] in `root` and in every folder below it.
pub fn recover_tree(root: &Path) -> Result<Recovered, OutError> {
    let mut done = recover(root)?;
    for entry in entries_of(root)? {
        let is_dir = entry.file_type().map_err(io_err(root))?.is_dir();
        if is_dir && !entry.file_name().to_string_lossy().starts_with('.') {
            let below = recover_tree(&entry.path())?;
            done.completed += below.completed;
            done.discarded += below.discarded;
            done.temporaries += below.temporaries;
        }
    }
    Ok(done)
}

/// Moves the files `names` of `from` into `to` (replacing files of the same names).
fn move_in(from: &Path, to: &Path, names: &[String]) -> Result<(), OutError> {
    for name in names {
        let target = to.join(name);
        fs::rename(from.join(name), &target).map_err(io_err(&target))?;
    }
    Ok(())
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
    Ok(entries_of(dir)?.is_empty())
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

/// A staging folder inside `dir` for files that appear together: written there, then moved
/// into `dir` by [`Staging::commit`]; dropped uncommitted, it is removed.
pub struct Staging {
    dir: PathBuf,
    staging: PathBuf,
    committed: bool,
}

impl Staging {
    /// A new staging folder in `dir` (created with it), after [`recover`] has completed or
    /// removed what killed writers left there.
    pub fn new(dir: &Path) -> Result<Self, OutError> {
        create_dir(dir)?;
        recover(dir)?;
        let staging = dir.join(format!("{STAGING_PREFIX}{}", std::process::id()));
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

    /// The names of the files written, sorted.
    fn names(&self) -> Result<Vec<String>, OutError> {
        let entries = fs::read_dir(&self.staging).map_err(io_err(&self.staging))?;
        let mut names: Vec<String> = entries
            .map(|e| e.map(|e| e.file_name().to_string_lossy().into_owned()))
            .collect::<Result<_, _>>()
            .map_err(io_err(&self.staging))?;
        names.retain(|n| n != JOURNAL);
        names.sort();
        Ok(names)
    }

    /// Writes the journal: from here on the commit is decided, and [`recover`] completes it if
    /// this process is killed before [`Staging::commit`] has moved every file.
    fn begin_commit(&mut self) -> Result<Vec<String>, OutError> {
        let names = self.names()?;
        write_atomic(&self.staging.join(JOURNAL), names.join("\n").as_bytes())?;
        self.committed = true;
        Ok(names)
    }

    /// Moves every file into the folder (replacing files of the same names).
    pub fn commit(mut self) -> Result<(), OutError> {
        let names = self.begin_commit()?;
        move_in(&self.staging, &self.dir, &names)?;
        fs::remove_dir_all(&self.staging).map_err(io_err(&self.staging))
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

    /// The id of a process that has ended.
    #[cfg(target_os = "linux")]
    fn ended_pid() -> u32 {
        let mut child = std::process::Command::new("true").spawn().unwrap();
        child.wait().unwrap();
        child.id()
    }

    #[test]
    #[cfg(target_os = "linux")]
    fn recover_completes_a_begun_commit_and_discards_an_unbegun_one() {
        let root = tempfile::tempdir().unwrap();
        let dir = root.path();
        let read = |name: &str| fs::read_to_string(dir.join(name)).unwrap();
        write_atomic(&dir.join("summary.json"), b"old summary").unwrap();
        write_atomic(&dir.join("tables.md"), b"old tables").unwrap();
        // A writer killed between two renames of its commit: the journal written, one of the
        // two files moved. Its folder then holds the new summary beside the old tables.
        let mut cut = Staging::new(dir).unwrap();
        write_atomic(&cut.path().join("summary.json"), b"new summary").unwrap();
        write_atomic(&cut.path().join("tables.md"), b"new tables").unwrap();
        let names = cut.begin_commit().unwrap();
        assert_eq!(names, ["summary.json", "tables.md"]);
        move_in(&cut.staging, dir, &names[..1]).unwrap();
        let killed = ended_pid();
        fs::rename(&cut.staging, dir.join(format!("{STAGING_PREFIX}{killed}"))).unwrap();
        std::mem::forget(cut);
        assert_eq!(
            (read("summary.json"), read("tables.md")),
            ("new summary".into(), "old tables".into())
        );
        // A writer killed before its commit began, and a killed writer's temporary.
        let early = ended_pid();
        let unbegun = dir.join(format!("{STAGING_PREFIX}{early}"));
        create_dir(&unbegun).unwrap();
        fs::write(unbegun.join("summary.json"), "never committed").unwrap();
        fs::write(
            dir.join(format!(".timings.json{TMP_INFIX}{killed}")),
            "half",
        )
        .unwrap();
        // A running writer (this process) is left alone.
        // (Made by hand: `Staging::new` would itself recover the folder first.)
        let running = dir.join(format!("{STAGING_PREFIX}{}", std::process::id()));
        create_dir(&running).unwrap();
        fs::write(
            dir.join(format!(".x.csv{TMP_INFIX}{}", std::process::id())),
            "",
        )
        .unwrap();

        let done = recover(dir).unwrap();
        assert_eq!(
            done,
            Recovered {
                completed: 1,
                discarded: 1,
                temporaries: 1
            }
        );
        assert_eq!(
            (read("summary.json"), read("tables.md")),
            ("new summary".into(), "new tables".into())
        );
        let mut left: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        let ours = format!("{STAGING_PREFIX}{}", std::process::id());
        let mut expected = vec![
            format!(".x.csv{TMP_INFIX}{}", std::process::id()),
            ours,
            "summary.json".into(),
            "tables.md".into(),
        ];
        expected.sort();
        assert_eq!(left, expected);
        // Nothing more to do the second time; in a tree, the folders below are recovered too.
        assert_eq!(recover(dir).unwrap(), Recovered::default());
        let below = dir.join("seed-1");
        create_dir(&below).unwrap();
        fs::write(below.join(format!(".P1.csv{TMP_INFIX}{killed}")), "half").unwrap();
        assert_eq!(recover_tree(dir).unwrap().temporaries, 1);
        assert!(fs::read_dir(&below).unwrap().next().is_none());
        // A new staging folder recovers its folder first.
        let stale = below.join(format!(".summary.json{TMP_INFIX}{killed}"));
        fs::write(&stale, "half").unwrap();
        let staging = Staging::new(&below).unwrap();
        assert!(!stale.exists());
        drop(staging);
    }

    #[test]
    fn only_this_modules_temporaries_name_a_writer() {
        assert_eq!(writer_of(".summary.json.tmp-42"), Some(42));
        assert_eq!(writer_of(".staging-7"), Some(7));
        assert_eq!(writer_of("P1.csv"), None);
        assert_eq!(writer_of("notes.tmp-3"), None);
        assert_eq!(writer_of(".hidden"), None);
        assert_eq!(writer_of(".a.tmp-x"), None);
    }
}
