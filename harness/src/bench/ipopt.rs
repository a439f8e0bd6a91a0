//! The paper's solver stack on the exported instances: `tests/bench/casadi_ipopt.py` rebuilds
//! each NLP in CasADi on `ies.fmu` and solves it with IPOPT from the same guess.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

use crate::locate::workspace_root;

/// `$IES_PYTHON`, else `<workspace>/.venv/bin/python`.
pub fn default_python() -> PathBuf {
    std::env::var_os("IES_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_root().join(".venv").join("bin").join("python"))
}

/// IPOPT's Hessian setting for an instance kind (the script's `--hessian`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IpoptHessian {
    /// The exact Hessian (finite differences of the FMU's directional derivatives), L-BFGS if
    /// IPOPT does not succeed with it: the whole-plant problems, on which L-BFGS stops at its
    /// iteration limit from the closed loops' warm starts.
    Auto,
    /// Both settings, the faster that succeeds: the fast agents, where L-BFGS converges and is
    /// often the faster.
    Fastest,
}

impl IpoptHessian {
    fn arg(self) -> &'static str {
        match self {
            IpoptHessian::Auto => "auto",
            IpoptHessian::Fastest => "fastest",
        }
    }
}

/// Runs `tests/bench/casadi_ipopt.py` on the instance files; `Err` is a readable reason.
pub fn run_ipopt(
    python: &Path,
    fmu: &Path,
    files: &[PathBuf],
    repeats: usize,
    hessian: IpoptHessian,
) -> Result<Vec<Value>, String> {
    let script = workspace_root()
        .join("tests")
        .join("bench")
        .join("casadi_ipopt.py");
    if !fmu.is_file() {
        return Err(format!(
            "no FMU at {} (build it with `cargo xtask fmu`)",
            fmu.display()
        ));
    }
    let out = Command::new(python)
        .arg(&script)
        .args(files)
        .arg("--fmu")
        .arg(fmu)
        .arg("--repeats")
        .arg(repeats.to_string())
        .arg("--hessian")
        .arg(hessian.arg())
        .output()
        .map_err(|e| format!("could not start {}: {e}", python.display()))?;
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        let tail: Vec<&str> = err.lines().rev().take(5).collect();
        return Err(format!(
            "{} failed ({}): {}",
            script.display(),
            out.status,
            tail.into_iter().rev().collect::<Vec<_>>().join(" | ")
        ));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let last = text
        .lines()
        .rev()
        .find(|l| !l.trim().is_empty())
        .unwrap_or("");
    serde_json::from_str(last).map_err(|e| format!("unreadable output of the script: {e}"))
}
