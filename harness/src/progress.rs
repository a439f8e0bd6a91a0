//! Progress of a study's runs: one indicatif bar per run on a terminal, and a plain line per
//! run every few percent otherwise (logs, CI, Slurm: indicatif draws nothing when stderr is not
//! a terminal, and a 24 h run takes half an hour).

use std::io::IsTerminal;
use std::time::Instant;

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::kpi::Kpis;

/// Percent of a run between two plain progress lines.
pub const LINE_EVERY_PERCENT: u64 = 5;

/// Where progress goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ProgressMode {
    /// Bars on a terminal, plain lines otherwise.
    Auto,
    /// Plain lines on stderr.
    Lines,
    /// Nothing.
    Hidden,
}

/// The progress display of a study.
pub struct Progress {
    bars: Option<(MultiProgress, ProgressStyle)>,
    lines: bool,
}

impl Progress {
    /// The display for `mode`.
    pub fn new(mode: ProgressMode) -> Self {
        let terminal = std::io::stderr().is_terminal();
        let style = ProgressStyle::with_template(
            "{prefix:>22} [{bar:30}] {pos:>5}/{len} {msg} ({elapsed}, eta {eta})",
        )
        .map(|s| s.progress_chars("=> "));
        match (mode, style) {
            (ProgressMode::Auto, Ok(style)) if terminal => Self {
                bars: Some((
                    MultiProgress::with_draw_target(ProgressDrawTarget::stderr()),
                    style,
                )),
                lines: false,
            },
            (ProgressMode::Hidden, _) => Self {
                bars: None,
                lines: false,
            },
            _ => Self {
                bars: None,
                lines: true,
            },
        }
    }

    /// The progress of one run, labelled `label`.
    pub fn run(&self, label: String) -> RunProgress {
        let bar = self.bars.as_ref().map(|(m, style)| {
            let bar = m.add(ProgressBar::new(0).with_style(style.clone()));
            bar.set_prefix(label.clone());
            bar
        });
        RunProgress {
            bar,
            lines: self.lines,
            label,
            next_percent: 0,
            start: Instant::now(),
        }
    }
}

/// The progress of one run.
pub struct RunProgress {
    bar: Option<ProgressBar>,
    lines: bool,
    label: String,
    next_percent: u64,
    start: Instant,
}

/// `hh:mm` of a time of day in s.
pub fn clock(t: f64) -> String {
    format!(
        "{:02}:{:02}",
        (t / 3600.0) as u32,
        ((t % 3600.0) / 60.0) as u32
    )
}

impl RunProgress {
    /// Step `k` of `steps` done, the run at time `t` (s since 00:00) with running indices
    /// `kpis`.
    pub fn update(&mut self, k: u64, steps: u64, t: f64, kpis: &Kpis) {
        let text = || {
            format!(
                "{} E_p {:.0} kW E_t {:.1} K profit {:.2} CAD",
                clock(t),
                kpis.e_p,
                kpis.e_t,
                kpis.profit_cad
            )
        };
        if let Some(bar) = &self.bar {
            if k == 0 {
                bar.set_length(steps);
            }
            // Every simulated minute (12 steps) and at the end.
            if k % 12 == 0 || k == steps {
                bar.set_position(k);
                bar.set_message(text());
            }
        }
        if self.lines {
            let percent = (100 * k).checked_div(steps).unwrap_or(100);
            if percent >= self.next_percent {
                eprintln!(
                    "{}: {percent:>3} % ({k}/{steps} steps) {}, {:.0} s elapsed",
                    self.label,
                    text(),
                    self.start.elapsed().as_secs_f64()
                );
                self.next_percent = (percent / LINE_EVERY_PERCENT + 1) * LINE_EVERY_PERCENT;
            }
        }
    }

    /// The run ended with `message` (`ok`: as planned).
    pub fn finish(&self, message: &str, ok: bool) {
        if let Some(bar) = &self.bar {
            if ok {
                bar.finish_with_message(message.to_string());
            } else {
                bar.abandon_with_message(message.to_string());
            }
        }
        if self.lines {
            eprintln!("{}: {message}", self.label);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clock_reads_hours_and_minutes() {
        assert_eq!(clock(0.0), "00:00");
        assert_eq!(clock(5.0 * 3600.0 + 13.0 * 60.0 + 59.0), "05:13");
    }
}
