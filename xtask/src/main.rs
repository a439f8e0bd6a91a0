//! `cargo xtask`: project automation that needs built artefacts.
//!
//! * `cargo xtask fmu` builds the `fmu-plant` cdylib in release mode and packs
//!   `<target>/fmu/ies.fmu` (`binaries/linux64/ies.so`, `modelDescription.xml`,
//!   `documentation/index.html`); it also writes the committed copy
//!   `modelDescription/modelDescription.xml`. Prints the path of the FMU. With
//!   `--fault-injection` it builds the test binary instead (cargo feature `fault-injection` of
//!   fmu-plant, see `fmu-plant/src/fault.rs`) and packs `<target>/fmu/ies-fault-injection.fmu`.
//!   `--profile NAME` builds in another cargo profile, and so does the environment variable
//!   `IES_FMU_PROFILE` for `ies.fmu` (not for the fault-injection FMU, which stays in release
//!   unless `--profile` says otherwise: in one profile both builds' cdylib is the same file
//!   `deps/libies.so`, and the fmu-plant tests load the test profile's). The test command builds
//!   `ies.fmu` in the `test` profile, so that it shares its compiled dependencies with the test
//!   build instead of compiling them once more at release settings. The model is the same; only
//!   the optimization level differs.
//! * `cargo xtask bench-fmu` builds the FMU, then times a 24 h simulation at 5 s communication
//!   steps driven in-process through the C ABI (libloading) and, if the project's Python
//!   environment exists, driven by fmpy (`tests/fmu/bench_fmpy.py`). Prints the wall times.

use std::path::{Path, PathBuf};
use std::process::Command;

use clap::{Parser, Subcommand};
use ies::model_description::Build;

mod bench;
mod pack;

#[derive(Parser)]
#[command(about = "Project automation for the IES workspace")]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Build the cdylib (release unless --profile) and pack target/fmu/ies.fmu; regenerate modelDescription/.
    Fmu {
        /// Build the fault-injection test FMU target/fmu/ies-fault-injection.fmu instead.
        #[arg(long)]
        fault_injection: bool,
        /// Cargo profile of the build [default: release; for ies.fmu $IES_FMU_PROFILE if set].
        #[arg(long)]
        profile: Option<String>,
    },
    /// Build the FMU and time a 24 h simulation at 5 s steps (Rust in-process and fmpy).
    BenchFmu {
        /// Simulated time, s.
        #[arg(long, default_value_t = 86_400.0)]
        stop_time: f64,
        /// Communication step, s.
        #[arg(long, default_value_t = 5.0)]
        step: f64,
    },
}

/// The environment variable that names the cargo profile of `cargo xtask fmu`.
const PROFILE_VAR: &str = "IES_FMU_PROFILE";
/// The profile of the FMU users build.
const RELEASE: &str = "release";

/// Errors of the xtask commands.
#[derive(Debug, thiserror::Error)]
pub enum XtaskError {
    /// A command failed.
    #[error("`{command}` failed: {detail}")]
    Command {
        /// What was run.
        command: String,
        /// Why it failed.
        detail: String,
    },
    /// File system.
    #[error("{path}: {source}")]
    Io {
        /// Path involved.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// Zip writing.
    #[error("packing the FMU failed: {0}")]
    Zip(#[from] zip::result::ZipError),
    /// Model description.
    #[error(transparent)]
    Description(#[from] ies::model_description::DescriptionError),
    /// Loading the shared library.
    #[error("loading {path}: {source}")]
    Load {
        /// Library path.
        path: PathBuf,
        /// Cause.
        source: libloading::Error,
    },
    /// An FMI call failed during the benchmark.
    #[error("{0}")]
    Fmi(String),
}

/// Attaches a path to an I/O error.
pub fn io_at(path: &Path) -> impl FnOnce(std::io::Error) -> XtaskError + '_ {
    move |source| XtaskError::Io {
        path: path.to_owned(),
        source,
    }
}

/// The workspace root (the parent of this crate's manifest directory).
#[must_use]
pub fn workspace_root() -> PathBuf {
    let here = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    here.parent().map_or(here.clone(), Path::to_path_buf)
}

/// The `cargo` that runs us.
#[must_use]
pub fn cargo() -> Command {
    Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()))
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Cmd::Fmu {
            fault_injection,
            profile,
        } => {
            let build = if fault_injection {
                Build::FaultInjection
            } else {
                Build::Production
            };
            // IES_FMU_PROFILE names the production FMU's profile only. In one profile cargo
            // writes both builds' cdylib to the same unhashed `deps/libies.so`, which the
            // fmu-plant tests load: a fault-injection build in the tests' profile would replace
            // the binary they test.
            let from_env = || match build {
                Build::Production => std::env::var(PROFILE_VAR).ok().filter(|p| !p.is_empty()),
                Build::FaultInjection => None,
            };
            let profile = profile
                .or_else(from_env)
                .unwrap_or_else(|| RELEASE.to_owned());
            pack::build_fmu(build, &profile).map(|fmu| println!("{}", fmu.display()))
        }
        // The benchmark times the FMU as users get it: always the release build.
        Cmd::BenchFmu { stop_time, step } => pack::build_fmu(Build::Production, RELEASE)
            .and_then(|fmu| bench::run(&fmu, stop_time, step)),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}
