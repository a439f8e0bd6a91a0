//! Opening an `.fmu`: unzip into a fresh temporary folder, parse the model description, load the
//! binary of this platform. The folder is an [`ExtractionDir`], removed when the last user is
//! dropped.

use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::error::{Error, Result};
use crate::extraction::ExtractionDir;
use crate::ffi::Api;
use crate::instance::Instance;
use crate::model_description::ModelDescription;
use crate::shared::Shared;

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
