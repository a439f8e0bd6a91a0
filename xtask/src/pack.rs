//! Building the cdylib and packing `ies.fmu`.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use ies::model_description::{
    documentation_html, model_description_xml, Build, Interface, MODEL_IDENTIFIER,
};
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime, ZipWriter};

use crate::{cargo, io_at, workspace_root, XtaskError};

/// Builds `fmu-plant` in the cargo profile `profile` (with the feature `fault-injection` for
/// that build) and returns the path of the shared library.
pub fn build_cdylib(build: Build, profile: &str) -> Result<PathBuf, XtaskError> {
    let mut args = vec![
        "build",
        "--profile",
        profile,
        "-p",
        "fmu-plant",
        "--lib",
        "--message-format=json-render-diagnostics",
    ];
    if build == Build::FaultInjection {
        args.extend(["--features", "fault-injection"]);
    }
    let command = format!("cargo {}", args.join(" "));
    let output = cargo()
        .args(&args)
        .current_dir(workspace_root())
        .stderr(std::process::Stdio::inherit())
        .output()
        .map_err(|e| XtaskError::Command {
            command: command.clone(),
            detail: e.to_string(),
        })?;
    if !output.status.success() {
        return Err(XtaskError::Command {
            command: command.clone(),
            detail: format!("exit status {}", output.status),
        });
    }
    // The compiler-artifact message of the fmu-plant library lists the .so it produced.
    let stdout = String::from_utf8_lossy(&output.stdout);
    for line in stdout.lines() {
        let Ok(msg) = serde_json::from_str::<serde_json::Value>(line) else {
            continue;
        };
        if msg["reason"] != "compiler-artifact" {
            continue;
        }
        let is_cdylib = msg["target"]["crate_types"]
            .as_array()
            .is_some_and(|kinds| kinds.iter().any(|k| k == "cdylib"));
        if !is_cdylib {
            continue;
        }
        if let Some(files) = msg["filenames"].as_array() {
            for f in files.iter().filter_map(|f| f.as_str()) {
                if f.ends_with(".so") {
                    return Ok(PathBuf::from(f));
                }
            }
        }
    }
    Err(XtaskError::Command {
        command,
        detail: "cargo reported no cdylib (.so) artifact".to_owned(),
    })
}

/// `<target>/fmu`, next to the profile's folder (`<target>/release`, `<target>/debug`) of the
/// shared library.
fn fmu_dir(so: &Path) -> PathBuf {
    so.parent()
        .and_then(Path::parent)
        .map_or_else(|| workspace_root().join("target"), Path::to_path_buf)
        .join("fmu")
}

/// `cargo xtask fmu [--fault-injection]`: packs `<target>/fmu/ies.fmu` (and regenerates the
/// committed `modelDescription/`), or the test build `<target>/fmu/ies-fault-injection.fmu`.
pub fn build_fmu(build: Build, profile: &str) -> Result<PathBuf, XtaskError> {
    let so = build_cdylib(build, profile)?;
    let iface = Interface::for_build(build)?;
    let xml = model_description_xml(&iface)?;
    let html = documentation_html(&iface);

    if build == Build::Production {
        let committed = workspace_root()
            .join("modelDescription")
            .join("modelDescription.xml");
        if let Some(dir) = committed.parent() {
            std::fs::create_dir_all(dir).map_err(io_at(dir))?;
        }
        replace_file(&committed, xml.as_bytes())?;
    }

    let binary = std::fs::read(&so).map_err(io_at(&so))?;
    let dir = fmu_dir(&so);
    std::fs::create_dir_all(&dir).map_err(io_at(&dir))?;
    let fmu = dir.join(format!("{}.fmu", build.fmu_stem()));
    let mut zip = ZipWriter::new(std::io::Cursor::new(Vec::new()));
    // Fixed timestamps: the archive depends only on its contents.
    let options = SimpleFileOptions::default()
        .compression_method(CompressionMethod::Deflated)
        .last_modified_time(DateTime::default())
        .unix_permissions(0o644);
    let entries: [(String, &[u8]); 3] = [
        ("modelDescription.xml".to_owned(), xml.as_bytes()),
        (format!("binaries/linux64/{MODEL_IDENTIFIER}.so"), &binary),
        ("documentation/index.html".to_owned(), html.as_bytes()),
    ];
    for (name, bytes) in entries {
        zip.start_file(name, options)?;
        zip.write_all(bytes).map_err(io_at(&fmu))?;
    }
    let archive = zip.finish()?.into_inner();
    replace_file(&fmu, &archive)?;
    Ok(fmu)
}

/// Writes `bytes` to `path` through a temporary file in the same folder and a rename, so that
/// a program reading `path` meanwhile (a test of a concurrent run, an importer) sees the old
/// file or the new one, never a part; a file that already holds `bytes` is left alone.
fn replace_file(path: &Path, bytes: &[u8]) -> Result<(), XtaskError> {
    if std::fs::read(path).is_ok_and(|old| old == bytes) {
        return Ok(());
    }
    let name = path
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    let tmp = path.with_file_name(format!(".{name}.tmp-{}", std::process::id()));
    std::fs::write(&tmp, bytes).map_err(io_at(&tmp))?;
    std::fs::rename(&tmp, path).map_err(|source| {
        let _ = std::fs::remove_file(&tmp);
        XtaskError::Io {
            path: path.to_owned(),
            source,
        }
    })
}
