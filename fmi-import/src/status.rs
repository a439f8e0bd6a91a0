//! `fmi2Status`, converted from the C value every FMI function returns.

use std::ffi::c_int;

/// `fmi2Status`, the result of every FMI function.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Status {
    /// `fmi2OK`.
    Ok,
    /// `fmi2Warning`.
    Warning,
    /// `fmi2Discard`: the call could not be completed (e.g. a step was rejected).
    Discard,
    /// `fmi2Error`: the instance is unusable except for a few calls.
    Error,
    /// `fmi2Fatal`: all instances of the model are corrupted.
    Fatal,
    /// `fmi2Pending`: an asynchronous step is still running.
    Pending,
    /// A value outside the enumeration.
    Invalid(i32),
}

impl Status {
    pub(crate) fn from_raw(raw: c_int) -> Self {
        match raw {
            0 => Self::Ok,
            1 => Self::Warning,
            2 => Self::Discard,
            3 => Self::Error,
            4 => Self::Fatal,
            5 => Self::Pending,
            other => Self::Invalid(other),
        }
    }

    /// `fmi2OK` and `fmi2Warning` mean the call succeeded.
    pub fn is_success(self) -> bool {
        matches!(self, Self::Ok | Self::Warning)
    }
}
