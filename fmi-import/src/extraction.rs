//! The folders FMUs are extracted into. Every extraction folder is listed in a process-wide
//! registry while its FMU is open, so that a program that is interrupted (SIGINT, SIGTERM: no
//! destructor runs) can remove them all first with [`remove_extraction_folders`].

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The extraction folders of the FMUs open in this process.
static OPEN_FOLDERS: Mutex<BTreeSet<PathBuf>> = Mutex::new(BTreeSet::new());

fn registry() -> std::sync::MutexGuard<'static, BTreeSet<PathBuf>> {
    // A panic while the lock was held leaves a valid set: keep using it.
    OPEN_FOLDERS
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// The extraction folders of the FMUs currently open in this process.
pub fn extraction_folders() -> Vec<PathBuf> {
    registry().iter().cloned().collect()
}

/// Removes the extraction folder of every FMU open in this process and returns the folders
/// removed. For a program that is about to exit without running destructors: call it from a
/// SIGINT/SIGTERM handler that runs on an ordinary thread (the `ctrlc` crate's, or
/// `signal-hook`'s iterator; it takes a lock and does file I/O, so not from a raw signal
/// handler), then exit. The loaded binaries stay mapped, so calls still running finish; FMUs
/// that read their `resources/` folder afterwards fail. Dropping an [`Fmu`](crate::Fmu) afterwards is fine.
pub fn remove_extraction_folders() -> Vec<PathBuf> {
    let folders: Vec<PathBuf> = std::mem::take(&mut *registry()).into_iter().collect();
    folders
        .into_iter()
        .filter(|dir| std::fs::remove_dir_all(dir).is_ok())
        .collect()
}

/// Owns an extraction folder: listed in the registry while alive, removed on drop.
pub(crate) struct ExtractionDir(tempfile::TempDir);

impl ExtractionDir {
    pub(crate) fn new() -> std::io::Result<Self> {
        let dir = tempfile::Builder::new().prefix("fmi-import-").tempdir()?;
        registry().insert(dir.path().to_path_buf());
        Ok(Self(dir))
    }

    pub(crate) fn path(&self) -> &Path {
        self.0.path()
    }
}

impl Drop for ExtractionDir {
    fn drop(&mut self) {
        registry().remove(self.0.path());
        // `TempDir`'s own drop removes the folder (and ignores that it may be gone already).
    }
}
