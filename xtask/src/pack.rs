//! Building the cdylib and packing `ies.fmu`.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use ies::model_description::{
    documentation_html, model_description_xml, Build, Interface, MODEL_IDENTIFIER,
};
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime, ZipWriter};

use crate::{cargo, io_at, workspace_root, XtaskError};

/// Builds `fmu-plant` in release mode (with the feature `fault-injection` for that build)
/// and returns the path of the shared library.
pub fn build_cdylib(build: Build) -> Result<PathBuf, XtaskError> {
    let mut args = vec![
        "build",
        "--release",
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

/// `<target>/fmu`, next to `<target>/release` of the shared library.
fn fmu_dir(so: &Path) -> PathBuf {
    so.parent()
        .and_then(Path::parent)
        .map_or_else(|| workspace_root().join("target"), Path::to_path_buf)
        .join("fmu")
}

/// `cargo xtask fmu [--fault-injection]`: packs `<target>/fmu/ies.fmu` (and regenerates the
/// committed `modelDescription/`), or the test build `<target>/fmu/ies-fault-injection.fmu`.
pub fn build_fmu(build: Build) -> Result<PathBuf, XtaskError> {
    let so = build_cdylib(build)?;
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
        std::fs::write(&committed, &xml).map_err(io_at(&committed))?;
    }

    let binary = std::fs::read(&so).map_err(io_at(&so))?;
    let dir = fmu_dir(&so);
    std::fs::create_dir_all(&dir).map_err(io_at(&dir))?;
    let fmu = dir.join(format!("{}.fmu", build.fmu_stem()));
    let file = std::fs::File::create(&fmu).map_err(io_at(&fmu))?;
    let mut zip = ZipWriter::new(file);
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
    zip.finish()?;
    Ok(fmu)
}
