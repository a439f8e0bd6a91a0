//! Opening an `.fmu`: unzip into a fresh temporary folder, parse the model description, load the
//! binary of this platform.
//!
//! Every extraction folder is also listed in a process-wide registry while its FMU is open, so
//! that a program that is interrupted (SIGINT, SIGTERM: no destructor runs) can remove them
//! all first with [`remove_extraction_folders`].

use std::collections::BTreeSet;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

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
/// that read their `resources/` folder afterwards fail. Dropping an [`Fmu`] afterwards is fine.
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
    fn new() -> std::io::Result<Self> {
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

use crate::error::{Error, Result};
use crate::ffi::Api;
use crate::instance::Instance;
use crate::model_description::ModelDescription;

/// `binaries/<platform>` folder name and shared-library suffix of FMI 2.0.5 section 2.3.
#[cfg(all(target_os = "linux", target_pointer_width = "64"))]
const PLATFORM: (&str, &str) = ("linux64", "so");
#[cfg(all(target_os = "linux", target_pointer_width = "32"))]
const PLATFORM: (&str, &str) = ("linux32", "so");
#[cfg(target_os = "macos")]
const PLATFORM: (&str, &str) = ("darwin64", "dylib");
#[cfg(all(target_os = "windows", target_pointer_width = "64"))]
const PLATFORM: (&str, &str) = ("win64", "dll");
#[cfg(all(target_os = "windows", target_pointer_width = "32"))]
const PLATFORM: (&str, &str) = ("win32", "dll");

/// What every instance of one loaded FMU shares. Field order is drop order: the library is
/// unloaded before the extracted folder is deleted.
pub(crate) struct Shared {
    pub api: Api,
    pub model_description: ModelDescription,
    pub resource_uri: String,
    pub dir: ExtractionDir,
}

/// An opened FMU: extracted, described and loaded. Cheap to clone (shared by `Arc`); the binary
/// stays loaded and the folder stays on disk while this or any [`Instance`] lives.
#[derive(Clone)]
pub struct Fmu {
    shared: Arc<Shared>,
}

impl std::fmt::Debug for Fmu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fmu")
            .field("model_name", &self.shared.model_description.model_name)
            .field("dir", &self.shared.dir.path())
            .finish_non_exhaustive()
    }
}

impl Fmu {
    /// Opens an FMI 2.0 Co-Simulation FMU. Every call extracts into its own new temporary
    /// folder (removed when the last user is dropped), so the same file opened twice gives two
    /// independent copies of the binary.
    ///
    /// # Errors
    /// [`Error::FileNotFound`], [`Error::NotAZip`], [`Error::NoModelDescription`],
    /// [`Error::MalformedXml`], [`Error::UnsupportedVersion`], [`Error::NoCoSimulation`],
    /// [`Error::NoBinary`], [`Error::Load`], [`Error::MissingSymbol`], [`Error::Io`].
    pub fn open(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        if !path.exists() {
            return Err(Error::FileNotFound {
                path: path.to_path_buf(),
            });
        }
        let io = |source| Error::Io {
            path: path.to_path_buf(),
            source,
        };
        let file = File::open(path).map_err(io)?;
        let mut archive = zip::ZipArchive::new(file).map_err(|source| Error::NotAZip {
            path: path.to_path_buf(),
            source,
        })?;
        if archive.index_for_name("modelDescription.xml").is_none() {
            return Err(Error::NoModelDescription {
                path: path.to_path_buf(),
            });
        }
        let dir = ExtractionDir::new().map_err(io)?;
        archive
            .extract(dir.path())
            .map_err(|source| Error::NotAZip {
                path: path.to_path_buf(),
                source,
            })?;
        let md_path = dir.path().join("modelDescription.xml");
        let xml = std::fs::read_to_string(&md_path).map_err(|source| Error::Io {
            path: md_path.clone(),
            source,
        })?;
        let model_description = ModelDescription::parse(&xml)?;
        let binary = binary_path(
            dir.path(),
            &model_description.co_simulation.model_identifier,
        );
        if !binary.is_file() {
            return Err(Error::NoBinary { expected: binary });
        }
        let api = Api::load(&binary)?;
        let resource_uri = file_uri(&dir.path().join("resources"));
        log::debug!(
            "opened {} ({}) in {}",
            path.display(),
            model_description.model_name,
            dir.path().display()
        );
        Ok(Self {
            shared: Arc::new(Shared {
                api,
                model_description,
                resource_uri,
                dir,
            }),
        })
    }

    /// Reads and parses an FMU's `modelDescription.xml` without extracting the archive or
    /// loading its binary (for tools that need only the description).
    ///
    /// # Errors
    /// [`Error::FileNotFound`], [`Error::NotAZip`], [`Error::NoModelDescription`],
    /// [`Error::Io`], and the errors of [`ModelDescription::parse`].
    pub fn read_model_description(path: impl AsRef<Path>) -> Result<ModelDescription> {
        let path = path.as_ref();
        if !path.exists() {
            return Err(Error::FileNotFound {
                path: path.to_path_buf(),
            });
        }
        let file = File::open(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let mut archive = zip::ZipArchive::new(file).map_err(|source| Error::NotAZip {
            path: path.to_path_buf(),
            source,
        })?;
        let mut entry =
            archive
                .by_name("modelDescription.xml")
                .map_err(|_| Error::NoModelDescription {
                    path: path.to_path_buf(),
                })?;
        let mut xml = String::new();
        std::io::Read::read_to_string(&mut entry, &mut xml).map_err(|source| Error::Io {
            path: path.join("modelDescription.xml"),
            source,
        })?;
        ModelDescription::parse(&xml)
    }

    /// The parsed model description.
    pub fn model_description(&self) -> &ModelDescription {
        &self.shared.model_description
    }

    /// The folder the FMU was extracted to.
    pub fn unpacked_dir(&self) -> &Path {
        self.shared.dir.path()
    }

    /// `fmi2GetVersion()` of the binary (should be `"2.0"`).
    pub fn binary_version(&self) -> String {
        // SAFETY: fmi2GetVersion takes no argument and returns a static C string (or NULL).
        let p = unsafe { (self.shared.api.get_version)() };
        c_str_lossy(p)
    }

    /// `fmi2GetTypesPlatform()` of the binary (`"default"` for standard FMUs).
    pub fn types_platform(&self) -> String {
        // SAFETY: as for fmi2GetVersion.
        let p = unsafe { (self.shared.api.get_types_platform)() };
        c_str_lossy(p)
    }

    /// Creates a Co-Simulation instance (`fmi2Instantiate`). Several instances may coexist.
    ///
    /// # Errors
    /// [`Error::InstantiationFailed`] if the FMU returns NULL (e.g. GUID mismatch),
    /// [`Error::InvalidValue`] for a name with a NUL byte.
    pub fn instantiate(&self, instance_name: &str, logging_on: bool) -> Result<Instance> {
        Instance::new(Arc::clone(&self.shared), instance_name, logging_on)
    }
}

fn c_str_lossy(p: *const std::ffi::c_char) -> String {
    if p.is_null() {
        return String::new();
    }
    // SAFETY: non-null strings returned by FMI functions are NUL-terminated and static.
    unsafe { std::ffi::CStr::from_ptr(p) }
        .to_string_lossy()
        .into_owned()
}

/// `binaries/<platform>/<modelIdentifier>.<ext>` under the extraction folder.
pub(crate) fn binary_path(root: &Path, model_identifier: &str) -> PathBuf {
    let (platform, ext) = PLATFORM;
    root.join("binaries")
        .join(platform)
        .join(format!("{model_identifier}.{ext}"))
}

/// A `file:` URI for a local absolute path (RFC 8089), percent-encoding what is not
/// unreserved or a path separator.
fn file_uri(path: &Path) -> String {
    let mut uri = String::from("file://");
    for byte in path.to_string_lossy().bytes() {
        match byte {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'-' | b'.' | b'_' | b'~' | b'/' => {
                uri.push(byte as char);
            }
            b'\\' => uri.push('/'),
            other => uri.push_str(&format!("%{other:02X}")),
        }
    }
    if !uri.starts_with("file:///") {
        // Windows drive paths ("C:/...") need the third slash.
        uri.insert(7, '/');
    }
    uri
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_uri_encodes_reserved_bytes() {
        assert_eq!(
            file_uri(Path::new("/tmp/a b/résources")),
            "file:///tmp/a%20b/r%C3%A9sources"
        );
    }
}
