//! Errors of scenario loading, validation and generation.

use std::path::PathBuf;

/// Everything that can go wrong when a scenario is read, checked or realized.
///
/// Every variant that comes from a file names the file; field errors also name the field
/// (a dotted TOML path such as `day_ahead.t_a[3]`) and what was expected there.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{path}: cannot read the file: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating-system error.
        #[source]
        source: std::io::Error,
    },
    /// The file is not valid TOML (a syntax error, before any field is looked at).
    #[error("{path}: not valid TOML: {message}")]
    Syntax {
        /// The file.
        path: PathBuf,
        /// The parser's message (with line and column).
        message: String,
    },
    /// A field is missing, has the wrong type or a value outside its allowed range.
    #[error("{path}: field `{field}`: expected {expected}{found}", found = found_suffix(.found))]
    Field {
        /// The file (or `<inline>` for text that did not come from a file).
        path: PathBuf,
        /// Dotted path of the field inside the file, e.g. `prices.p_se[5]`.
        field: String,
        /// What the field must hold.
        expected: String,
        /// What was found instead, when known.
        found: Option<String>,
    },
    /// A CSV file of real-time curves is malformed.
    #[error("{path}: line {line}: {message}")]
    Csv {
        /// The file.
        path: PathBuf,
        /// 1-based line number (0 when unknown).
        line: u64,
        /// What is wrong.
        message: String,
    },
    /// A setting outside its range ([`crate::GeneratorSettings::validate`]).
    #[error("setting {setting} = {value} must be {rule}")]
    Settings {
        /// The setting, as its field is named.
        setting: &'static str,
        /// The offending value as written.
        value: String,
        /// What the value must be.
        rule: &'static str,
    },
    /// A request that does not fit the scenario (a bad capacity, an unknown case...).
    #[error("invalid request: {0}")]
    Request(String),
}

fn found_suffix(found: &Option<String>) -> String {
    match found {
        Some(f) => format!(", found {f}"),
        None => String::new(),
    }
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, ScenarioError>;
