//! The command line of `ies bench` and the constants of its instances.

use std::path::PathBuf;

/// Relative difference of the optimal costs below which a timing comparison counts.
pub const COST_TOL: f64 = 1e-4;

/// Arguments of `ies bench`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Few repeats, 1 h of FMU steps, no closed-loop runs.
    #[arg(long)]
    pub quick: bool,
    /// Only write the instances (one `<kind>.json` each) into this directory and stop.
    #[arg(long, value_name = "DIR")]
    pub export: Option<PathBuf>,
    /// Instance kinds to run (default: all).
    #[arg(long, value_delimiter = ',')]
    pub kinds: Vec<String>,
    /// Time of day of the instances, s, in [600, 86400): the closed-loop instances are taken
    /// from a run of the 600 s before (default: half past the scenario's design hour).
    #[arg(long, allow_negative_numbers = true)]
    pub time: Option<f64>,
    /// Override every instance's horizon N, at least 1 (small instances for quick
    /// cross-checks).
    #[arg(
        long,
        allow_negative_numbers = true,
        value_parser = crate::count_arg::at_least::<usize>(1),
    )]
    pub horizon: Option<usize>,
    /// Solves per instance and solver, at least 1 (default 30, 5 with --quick).
    #[arg(
        long,
        allow_negative_numbers = true,
        value_parser = crate::count_arg::at_least::<usize>(1),
    )]
    pub repeats: Option<usize>,
    /// ies.fmu (default: $IES_FMU, else <target>/fmu/ies.fmu, built if missing).
    #[arg(long)]
    pub fmu: Option<PathBuf>,
    /// Python with casadi (default: $IES_PYTHON, else <workspace>/.venv/bin/python).
    #[arg(long)]
    pub python: Option<PathBuf>,
    /// The QP path of our timed solves (`sparse`: clarabel, `condensed`: the dense dual
    /// active-set solver; default: each kind's controller's own, condensed); the closed loops
    /// the instances are taken from keep the controllers' default, so both paths time the same
    /// instances.
    #[arg(long)]
    pub qp_path: Option<mpc::QpPath>,
}

/// Instance kinds `ies bench` knows.
pub const KINDS: [&str; 7] = [
    "fast1",
    "fast2",
    "fast3",
    "upper",
    "slow",
    "upper_cold",
    "slow_cold",
];

/// The kinds run when `--kinds` is not given (the cold whole-plant solves take IPOPT minutes).
pub const DEFAULT_KINDS: [&str; 5] = ["fast1", "fast2", "fast3", "upper", "slow"];

/// How long the closed loop runs before the `upper` and `slow` instances are taken from it, s:
/// ten samples of the layer, so that the call starts from the controller's shifted warm start.
pub const RUN_LEAD_S: f64 = 600.0;

/// The `--time` values an instance can be taken at, s: a closed loop of [`RUN_LEAD_S`] must fit
/// before it, and the instance must start within the day.
pub const TIME_RANGE: std::ops::Range<f64> = RUN_LEAD_S..86_400.0;

/// `--time` checked against [`TIME_RANGE`]; the message gives the range.
pub fn check_time(time: Option<f64>) -> Result<(), String> {
    match time {
        Some(t) if !TIME_RANGE.contains(&t) => Err(format!(
            "--time {t} must be in [{}, {}) s",
            TIME_RANGE.start, TIME_RANGE.end
        )),
        _ => Ok(()),
    }
}

/// The time of day of the instances when `--time` is not given: half past the scenario's design
/// hour, s.
pub fn default_time(scenario: &scenario::Scenario) -> f64 {
    scenario.design_hour as f64 * 3600.0 + 1800.0
}

/// Regulation capacity of Case 1 (the instruction's scale).
pub const CASE1_CAPACITY: f64 = 0.25;
