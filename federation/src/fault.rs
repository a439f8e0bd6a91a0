//! Faults a federate can be told to commit, to test that the others notice (`--fault
//! KIND@SECONDS`, seconds after the run's start): `die` (the process exits at once, without
//! leaving the federation), `hang` (it stops answering), `garbage` (it publishes bytes that are
//! no message), `late` (one message after its slot: a fast agent skips its round-0 message, the
//! slow EMPC, the upper layer or a lower tracker sends its message of that sample one slot
//! late; the receivers fall back and count the fallback, [`crate::late`]).

use std::str::FromStr;

/// What goes wrong.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaultKind {
    /// Exit without finalizing.
    Die,
    /// Stop answering (sleep until killed).
    Hang,
    /// Publish bytes that are no message.
    Garbage,
    /// Send one message after its slot.
    Late,
}

/// A fault at a time of the run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fault {
    /// What.
    pub kind: FaultKind,
    /// When, s after the run's start.
    pub after_s: f64,
}

/// An unparsable `--fault`.
#[derive(Debug, thiserror::Error)]
#[error("--fault {0:?}: expected die|hang|garbage|late@SECONDS")]
pub struct BadFault(pub String);

impl FromStr for Fault {
    type Err = BadFault;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || BadFault(s.to_string());
        let (kind, at) = s.split_once('@').ok_or_else(bad)?;
        let kind = match kind.trim() {
            "die" => FaultKind::Die,
            "hang" => FaultKind::Hang,
            "garbage" => FaultKind::Garbage,
            "late" => FaultKind::Late,
            _ => return Err(bad()),
        };
        let after_s: f64 = at.trim().parse().map_err(|_| bad())?;
        if !(after_s >= 0.0 && after_s.is_finite()) {
            return Err(bad());
        }
        Ok(Self { kind, after_s })
    }
}

impl Fault {
    /// Whether the fault strikes at sample time `t_rel` (s after the run's start), `step` apart.
    pub fn strikes(&self, kind: FaultKind, t_rel: f64, step: f64) -> bool {
        self.kind == kind && t_rel >= self.after_s - 1e-9 && t_rel < self.after_s + step - 1e-9
    }

    /// Commits the die and hang faults (garbage and late are the caller's).
    pub fn commit_fatal(&self, t_rel: f64, step: f64) {
        if self.strikes(FaultKind::Die, t_rel, step) {
            std::process::exit(3);
        }
        if self.strikes(FaultKind::Hang, t_rel, step) {
            loop {
                std::thread::sleep(std::time::Duration::from_secs(3600));
            }
        }
    }
}

/// Bytes that are no message of the federation.
pub const GARBAGE: &[u8] = b"\x00not a federation message\xff";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faults_parse_and_strike_once() {
        let f: Fault = "garbage@60".parse().unwrap();
        assert_eq!(f.kind, FaultKind::Garbage);
        assert!(!f.strikes(FaultKind::Garbage, 55.0, 5.0));
        assert!(f.strikes(FaultKind::Garbage, 60.0, 5.0));
        assert!(!f.strikes(FaultKind::Garbage, 65.0, 5.0));
        assert!(!f.strikes(FaultKind::Die, 60.0, 5.0));
        for bad in ["die", "boom@3", "hang@-1", "late@x"] {
            assert!(bad.parse::<Fault>().is_err(), "{bad}");
        }
    }
}
