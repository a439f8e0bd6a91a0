//! The error of a name that is no controller of the study, apart from the result types so that
//! the study's errors ([`crate::error`]) need not import them.

/// A name that is no controller of the study.
#[derive(Debug, Clone, thiserror::Error)]
#[error("unknown controller {0:?} (expected P1, P1-paper, P2, P3, P4 or schedule)")]
pub struct UnknownController(pub String);
