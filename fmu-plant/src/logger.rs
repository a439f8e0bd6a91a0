//! The FMI logger of one instance: the importer's callback, copied at instantiation, and the
//! `fmi2SetDebugLogging` filter.
//!
//! Messages are formatted in Rust and passed as the `message` argument. Importers treat that
//! argument as a printf format (fmpy's C proxy and FMIL both do, `fmi-notes.md` §2.5), so every
//! `%` is escaped as `%%`. OK-status messages are sent only when logging is on (and the category
//! enabled); warnings and errors are always sent. The FMU never writes to stdout or stderr.

use std::ffi::{c_char, CString};

use crate::types::{Fmi2CallbackLogger, Fmi2ComponentEnvironment, Status};

/// The log categories declared in `modelDescription.xml` (`LogCategories`).
pub const CATEGORIES: [(&str, &str); 4] = [
    ("logEvents", "Calls and events (only with debug logging on)"),
    ("logStatusWarning", "Clamped inputs and other warnings"),
    (
        "logStatusError",
        "Rejected calls and values, integration failures",
    ),
    ("logStatusDiscard", "Steps that could not be completed"),
];

/// Escapes `%` as `%%` and drops interior NUL bytes, so the text is a safe printf format.
#[must_use]
pub fn escape_printf(message: &str) -> String {
    let mut out = String::with_capacity(message.len() + 8);
    for ch in message.chars() {
        match ch {
            '%' => out.push_str("%%"),
            '\0' => {}
            c => out.push(c),
        }
    }
    out
}

/// The instance's logger.
#[derive(Clone)]
pub struct Logger {
    callback: Option<Fmi2CallbackLogger>,
    environment: Fmi2ComponentEnvironment,
    instance_name: CString,
    logging_on: bool,
    /// Enabled categories, as flags in the order of [`CATEGORIES`].
    enabled: [bool; CATEGORIES.len()],
}

// SAFETY: the environment pointer is only handed back to the importer's own callback; FMI 2.0.5
// §2.1 allows an instance (and thereby its callbacks) to be used from another thread as long as
// calls are not concurrent, which `&mut` access to the instance guarantees.
unsafe impl Send for Logger {}

impl std::fmt::Debug for Logger {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Logger")
            .field("has_callback", &self.callback.is_some())
            .field("instance_name", &self.instance_name)
            .field("logging_on", &self.logging_on)
            .finish_non_exhaustive()
    }
}

impl Logger {
    /// A logger for `instance_name` (a NUL byte in the name is dropped).
    #[must_use]
    pub fn new(
        callback: Option<Fmi2CallbackLogger>,
        environment: Fmi2ComponentEnvironment,
        instance_name: &str,
        logging_on: bool,
    ) -> Self {
        let name = CString::new(instance_name.replace('\0', "")).unwrap_or_default();
        Self {
            callback,
            environment,
            instance_name: name,
            logging_on,
            enabled: [true; CATEGORIES.len()],
        }
    }

    /// A logger that drops every message (for in-process use without an importer).
    #[must_use]
    pub fn silent(instance_name: &str) -> Self {
        Self::new(None, std::ptr::null_mut(), instance_name, false)
    }

    /// The instance name.
    #[must_use]
    pub fn instance_name(&self) -> &str {
        self.instance_name.to_str().unwrap_or("")
    }

    /// `fmi2SetDebugLogging`: switches logging on/off and, when categories are given, enables
    /// only those. Returns the names that are not categories of this FMU.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Vec<String> {
        self.logging_on = on;
        let mut unknown = Vec::new();
        if categories.is_empty() {
            self.enabled = [true; CATEGORIES.len()];
        } else {
            let mut enabled = [false; CATEGORIES.len()];
            for name in categories {
                match CATEGORIES.iter().position(|(c, _)| c == name) {
                    Some(i) => enabled[i] = true,
                    None => unknown.push((*name).to_owned()),
                }
            }
            if unknown.is_empty() {
                self.enabled = enabled;
            }
        }
        unknown
    }

    /// Whether logging is on.
    #[must_use]
    pub const fn logging_on(&self) -> bool {
        self.logging_on
    }

    /// Sends `message` with `status`; OK messages only when logging is on.
    pub fn log(&self, status: Status, message: &str) {
        let category = status.category();
        let index = CATEGORIES.iter().position(|(c, _)| *c == category);
        let enabled = index.is_none_or(|i| self.enabled[i]);
        let send = match status {
            Status::Ok | Status::Pending => self.logging_on && enabled,
            // Problems are always reported: a silent fmi2Error is useless to the importer.
            _ => true,
        };
        if !send {
            return;
        }
        let Some(callback) = self.callback else {
            return;
        };
        let text = CString::new(escape_printf(message)).unwrap_or_default();
        let category = CString::new(category).unwrap_or_default();
        // SAFETY: the callback was supplied by the importer for exactly this use; all string
        // arguments are valid NUL-terminated strings that outlive the call, and the message has
        // no unescaped `%`, so a printf-style logger reads no variadic arguments.
        unsafe {
            callback(
                self.environment,
                self.instance_name.as_ptr(),
                status.raw(),
                category.as_ptr(),
                text.as_ptr().cast::<c_char>(),
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percent_is_escaped() {
        assert_eq!(escape_printf("100% of %s"), "100%% of %%s");
        assert_eq!(escape_printf("a\0b"), "ab");
    }

    #[test]
    fn unknown_categories_are_reported() {
        let mut logger = Logger::silent("x");
        assert!(logger.set_debug_logging(true, &["logEvents"]).is_empty());
        assert_eq!(
            logger.set_debug_logging(true, &["nope"]),
            vec!["nope".to_owned()]
        );
    }
}
