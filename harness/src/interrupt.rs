//! SIGINT and SIGTERM as a request to stop: the closed loops check it at every step, stop, and
//! the study writes what was computed (each run's CSV up to its last step, summaries marked
//! incomplete); every FMU instance and its extracted folder (`fmi-import-*`) is dropped on the
//! way out as after a normal end. A second signal ends the process at once (exit status 130).

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;

use signal_hook::consts::{SIGINT, SIGTERM};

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

    /// Routes SIGINT and SIGTERM to this request; a second one exits with status 130.
    pub fn on_signals() -> std::io::Result<Self> {
        let this = Self::new();
        for sig in [SIGINT, SIGTERM] {
            // signal-hook's documented pattern: the shutdown is registered before the flag, so
            // it sees the flag unset on the first signal and set on the second.
            signal_hook::flag::register_conditional_shutdown(sig, 130, Arc::clone(&this.seen))?;
            signal_hook::flag::register(sig, Arc::clone(&this.seen))?;
            signal_hook::flag::register_usize(sig, Arc::clone(&this.signal), sig as usize)?;
        }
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
