//! Where the plant FMU is: `--fmu`, `$IES_FMU`, or `<target>/fmu/ies.fmu` (built if missing).

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::error::StudyError;

/// Finds the plant FMU: `explicit`, else `$IES_FMU`, else `<target>/fmu/ies.fmu`; if that is
/// missing, builds it with `cargo xtask fmu` in this workspace (same target dir).
pub fn locate_fmu(explicit: Option<&Path>) -> Result<PathBuf, StudyError> {
    if let Some(p) = explicit {
        return existing(p.to_path_buf());
    }
    if let Some(p) = std::env::var_os("IES_FMU") {
        return existing(PathBuf::from(p));
    }
    let target = target_dir();
    let path = target.join("fmu").join("ies.fmu");
    if path.is_file() {
        return Ok(path);
    }
    let root = workspace_root();
    eprintln!(
        "{} is missing: building it with `cargo xtask fmu` in {}",
        path.display(),
        root.display()
    );
    let status = Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()))
        .args(["xtask", "fmu"])
        .current_dir(&root)
        .env("CARGO_TARGET_DIR", &target)
        .stdout(std::process::Stdio::null())
        .status()
        .map_err(StudyError::FmuBuildStart)?;
    if !status.success() {
        return Err(StudyError::FmuBuild(status));
    }
    existing(path)
}

fn existing(p: PathBuf) -> Result<PathBuf, StudyError> {
    if p.is_file() {
        Ok(p)
    } else {
        Err(StudyError::FmuMissing(p))
    }
}

/// The source tree this binary was built from.
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf)
}

/// `$CARGO_TARGET_DIR`, else the target dir this binary sits in (`<target>/<profile>/ies`),
/// else the workspace's `target`.
fn target_dir() -> PathBuf {
    if let Some(t) = std::env::var_os("CARGO_TARGET_DIR") {
        return PathBuf::from(t);
    }
    std::env::current_exe()
        .ok()
        .and_then(|exe| {
            let profile_dir = exe.parent()?;
            let target = profile_dir.parent()?;
            target
                .join("fmu")
                .exists()
                .then(|| target.to_path_buf())
                .or_else(|| {
                    // <target>/debug/deps/<test binary>
                    let t = target.parent()?;
                    t.join("fmu").exists().then(|| t.to_path_buf())
                })
        })
        .unwrap_or_else(|| workspace_root().join("target"))
}
