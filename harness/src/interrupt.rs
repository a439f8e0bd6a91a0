//! SIGINT and SIGTERM as a request to stop: the closed loops check it at every step, stop, and
//! the study writes what was computed (each run's CSV up to its last step, summaries marked
//! incomplete); every FMU instance and its extracted folder (`fmi-import-*`) is dropped on the
//! way out as after a normal end. A second signal ends the process at once (exit status 130),
//! after removing every extracted folder ([`fmi_import::remove_extraction_folders`]): the
//! signals are handled on a thread of their own, not in a signal handler, so it may.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;

use signal_hook::consts::{SIGINT, SIGTERM};
use signal_hook::iterator::Signals;

/// The stop request shared by every run of a study.
#[derive(Debug, Clone, Default)]
pub struct Interrupt {
    /// The signal number that asked, 0 before.
    signal: Arc<AtomicUsize>,
    /// Whether a signal arrived (the condition of the second signal's exit).
    seen: Arc<AtomicBool>,
}

impl Interrupt {
    /// A request nobody has made yet and no signal can make (for library callers and tests).
    pub fn new() -> Self {
        Self::default()
    }

    /// Routes SIGINT and SIGTERM to this request; a second one removes the extracted FMU
    /// folders and exits with status 130.
    pub fn on_signals() -> std::io::Result<Self> {
        let this = Self::new();
        let mut signals = Signals::new([SIGINT, SIGTERM])?;
        let seen = this.clone();
        std::thread::Builder::new()
            .name("ies-signals".into())
            .spawn(move || {
                for sig in signals.forever() {
                    if seen.seen.swap(true, Ordering::SeqCst) {
                        let removed = fmi_import::remove_extraction_folders();
                        eprintln!(
                            "stopped by a second signal: exiting now without writing (removed \
                             {} extracted FMU folder(s))",
                            removed.len()
                        );
                        std::process::exit(130);
                    }
                    seen.signal.store(sig as usize, Ordering::SeqCst);
                }
            })?;
        Ok(this)
    }

    /// Asks every run to stop (as SIGINT would).
    pub fn request(&self) {
        self.signal.store(SIGINT as usize, Ordering::SeqCst);
        self.seen.store(true, Ordering::SeqCst);
    }

    /// The signal that asked to stop, if any (`SIGINT`, `SIGTERM`).
    pub fn requested(&self) -> Option<&'static str> {
        match self.signal.load(Ordering::SeqCst) {
            0 => None,
            s if s == SIGTERM as usize => Some("SIGTERM"),
            _ => Some("SIGINT"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_request_is_seen_by_every_clone() {
        let a = Interrupt::new();
        let b = a.clone();
        assert_eq!(b.requested(), None);
        a.request();
        assert_eq!(b.requested(), Some("SIGINT"));
    }
}
