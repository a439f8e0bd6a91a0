//! The simulated window of a closed-loop run, as `ies run` and `ies federate` take it
//! (`--hours` from `--start-hour`), declared and checked once for both.

use crate::results::STEP_S;

/// The window arguments of `ies run` and `ies federate`.
#[derive(Debug, Clone, Copy, PartialEq, clap::Args)]
pub struct WindowArgs {
    /// Simulated hours from the start, in (0, 24] and at least one 5 s step (the paper runs
    /// 24).
    #[arg(long, default_value_t = 24.0, allow_negative_numbers = true)]
    pub hours: f64,
    /// Start of the run, hours since 00:00 in [0, 24) (the plant starts from the FMU's initial
    /// state whatever the hour: windows of the day compare controllers from the same state).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub start_hour: f64,
}

impl WindowArgs {
    /// The window's start (since 00:00) and length in seconds.
    ///
    /// # Errors
    /// Why the window cannot run, naming the options: `--hours` outside (0, 24] or shorter
    /// than one communication step, `--start-hour` outside [0, 24), or an end after 24 h.
    pub fn seconds(&self) -> Result<(f64, f64), String> {
        let Self { hours, start_hour } = *self;
        if !(hours > 0.0 && hours <= 24.0) {
            return Err(format!("--hours {hours} must be in (0, 24]"));
        }
        if hours * 3600.0 < STEP_S {
            return Err(format!(
                "--hours {hours} is shorter than one {STEP_S} s step (at least {} h)",
                STEP_S / 3600.0
            ));
        }
        if !(0.0..24.0).contains(&start_hour) {
            return Err(format!("--start-hour {start_hour} must be in [0, 24)"));
        }
        if start_hour + hours > 24.0 {
            return Err(format!(
                "--start-hour {start_hour} with --hours {hours} must stay within the day (end <= 24 h)"
            ));
        }
        Ok((start_hour * 3600.0, hours * 3600.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(clap::Parser)]
    struct Cli {
        #[command(flatten)]
        window: WindowArgs,
    }

    fn seconds(argv: &[&str]) -> Result<(f64, f64), String> {
        use clap::Parser;
        Cli::try_parse_from(std::iter::once("ies").chain(argv.iter().copied()))
            .unwrap()
            .window
            .seconds()
    }

    #[test]
    fn a_window_inside_the_day_is_in_seconds_and_any_other_is_refused_with_its_range() {
        assert_eq!(seconds(&[]), Ok((0.0, 86400.0)));
        assert_eq!(
            seconds(&["--start-hour", "13", "--hours", "0.5"]),
            Ok((46800.0, 1800.0))
        );
        for (argv, says) in [
            (&["--hours", "-1"][..], "--hours -1 must be in (0, 24]"),
            (&["--hours", "25"][..], "--hours 25 must be in (0, 24]"),
            (&["--hours", "1e-9"][..], "shorter than one 5 s step"),
            (
                &["--start-hour", "-2", "--hours", "1"][..],
                "must be in [0, 24)",
            ),
            (
                &["--start-hour", "24", "--hours", "1"][..],
                "must be in [0, 24)",
            ),
            (
                &["--start-hour", "23.5", "--hours", "1"][..],
                "must stay within the day",
            ),
        ] {
            let e = seconds(argv).unwrap_err();
            assert!(e.contains(says), "{argv:?}: {e}");
        }
    }
}
