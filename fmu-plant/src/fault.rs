//! Fault injection, for testing importers and the harness: a step that fails, NaN outputs, a
//! step that stalls, or a panic, at a chosen simulation time.
//!
//! Only the test build reads a fault: `cargo xtask fmu --fault-injection` builds the cdylib
//! with the cargo feature `fault-injection` and packs `<target>/fmu/ies-fault-injection.fmu`
//! (its own GUID and a description saying so). That binary reads the environment variable
//! [`ENV`] at `fmi2Instantiate`:
//!
//! | `IES_FMU_FAULT` | effect |
//! | --- | --- |
//! | unset or empty | none (the FMU behaves exactly as `ies.fmu`) |
//! | `discard@T` | the `fmi2DoStep` that would pass t = T s returns fmi2Discard (and so does every retry) |
//! | `error@T` | that step returns fmi2Error |
//! | `nan@T` | from t >= T s, `fmi2GetReal` returns NaN for P_sl (vr 200) with fmi2OK |
//! | `stall@T` or `stall@T:S` | that step sleeps S s (default 3600) before it completes normally, once per instance |
//! | `panic@T` | that step panics inside the FMU (reported as fmi2Error through the logger) |
//!
//! Anything else makes `fmi2Instantiate` fail with a logged message. The production build
//! (`ies.fmu`) never reads the variable; in-process tests set a fault with
//! [`crate::instance::PlantInstance::inject_fault`].

use std::time::Duration;

/// The environment variable the fault-injection build reads at `fmi2Instantiate`.
pub const ENV: &str = "IES_FMU_FAULT";

/// Default stall of [`FaultKind::Stall`], s.
pub const DEFAULT_STALL_S: f64 = 3600.0;

/// What goes wrong.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FaultKind {
    /// The step returns fmi2Discard.
    Discard,
    /// The step returns fmi2Error.
    Error,
    /// P_sl reads NaN with fmi2OK.
    Nan,
    /// The step sleeps this long, then completes.
    Stall(Duration),
    /// The step panics.
    Panic,
}

/// A fault and when it strikes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fault {
    /// What goes wrong.
    pub kind: FaultKind,
    /// Simulation time it strikes at, s.
    pub time: f64,
}

/// Why a fault specification was refused.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
#[error("IES_FMU_FAULT={spec:?} is not a fault: expected discard@T, error@T, nan@T, stall@T[:S] or panic@T with T, S finite seconds (S >= 0)")]
pub struct FaultSpecError {
    /// The text given.
    pub spec: String,
}

impl Fault {
    /// Parses `kind@time[:stall]`; `Ok(None)` for an empty text.
    pub fn parse(spec: &str) -> Result<Option<Self>, FaultSpecError> {
        let text = spec.trim();
        if text.is_empty() {
            return Ok(None);
        }
        let err = || FaultSpecError {
            spec: spec.to_owned(),
        };
        let (kind, rest) = text.split_once('@').ok_or_else(err)?;
        let seconds = |s: &str| {
            s.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(err)
        };
        let (time, stall) = match rest.split_once(':') {
            Some((t, s)) => (seconds(t)?, Some(seconds(s)?)),
            None => (seconds(rest)?, None),
        };
        let kind = match (kind.trim(), stall) {
            ("discard", None) => FaultKind::Discard,
            ("error", None) => FaultKind::Error,
            ("nan", None) => FaultKind::Nan,
            ("panic", None) => FaultKind::Panic,
            ("stall", s) => {
                let s = s.unwrap_or(DEFAULT_STALL_S);
                if s < 0.0 {
                    return Err(err());
                }
                FaultKind::Stall(Duration::from_secs_f64(s))
            }
            _ => return Err(err()),
        };
        Ok(Some(Self { kind, time }))
    }

    /// The fault of [`ENV`] in the fault-injection build; always `Ok(None)` otherwise.
    pub fn from_env() -> Result<Option<Self>, FaultSpecError> {
        if cfg!(feature = "fault-injection") {
            std::env::var(ENV).map_or(Ok(None), |spec| Self::parse(&spec))
        } else {
            Ok(None)
        }
    }

    /// Whether a step ending at `t_end` s reaches the fault.
    #[must_use]
    pub fn strikes_step(&self, t_end: f64) -> bool {
        t_end > self.time
    }

    /// Whether outputs read at `time` s are faulty.
    #[must_use]
    pub fn strikes_output(&self, time: f64) -> bool {
        time >= self.time
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specifications_parse_or_are_refused() {
        let f = |s: &str| Fault::parse(s).unwrap().unwrap();
        assert_eq!(
            f("nan@600"),
            Fault {
                kind: FaultKind::Nan,
                time: 600.0
            }
        );
        assert_eq!(f(" discard@5 ").kind, FaultKind::Discard);
        assert_eq!(f("error@0").kind, FaultKind::Error);
        assert_eq!(f("panic@1.5").time, 1.5);
        assert_eq!(
            f("stall@10:2.5").kind,
            FaultKind::Stall(Duration::from_millis(2500))
        );
        assert_eq!(
            f("stall@10").kind,
            FaultKind::Stall(Duration::from_secs(3600))
        );
        assert_eq!(Fault::parse(""), Ok(None));
        for bad in [
            "nan",
            "nan@",
            "nan@x",
            "nan@inf",
            "boom@5",
            "stall@1:-1",
            "nan@1:2",
            "@5",
        ] {
            assert!(Fault::parse(bad).is_err(), "{bad}");
        }
    }
}
