//! The importer's error type: every way opening, loading or calling an FMU can fail.
//!
//! A variant with a `#[source]` does not repeat the source in its own message: a caller that
//! prints the error and then its chain of causes shows each once.

use std::path::PathBuf;

use crate::status::Status;

/// Everything that can go wrong between a `.fmu` path and a finished simulation.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The FMU path does not exist.
    #[error("FMU file not found: {path}")]
    FileNotFound {
        /// The path that was given.
        path: PathBuf,
    },
    /// Reading a file or creating the extraction folder failed.
    #[error("I/O error on {path}")]
    Io {
        /// The file or folder concerned.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The file is not a readable zip archive.
    #[error("{path} is not a valid FMU archive (zip)")]
    NotAZip {
        /// The FMU path.
        path: PathBuf,
        /// What the zip reader reported.
        #[source]
        source: zip::result::ZipError,
    },
    /// The archive has no `modelDescription.xml` at its root.
    #[error("{path} has no modelDescription.xml at the root of the archive")]
    NoModelDescription {
        /// The FMU path.
        path: PathBuf,
    },
    /// `modelDescription.xml` is not well-formed or does not follow the FMI 2.0 schema.
    #[error("malformed modelDescription.xml: {0}")]
    MalformedXml(String),
    /// The model description declares an FMI version other than 2.0.
    #[error("unsupported FMI version \"{found}\" (this importer reads FMI 2.0 only)")]
    UnsupportedVersion {
        /// The `fmiVersion` attribute found.
        found: String,
    },
    /// The model description has no `<CoSimulation>` element (a Model-Exchange-only FMU).
    #[error("the FMU does not support Co-Simulation (no <CoSimulation> element)")]
    NoCoSimulation,
    /// No shared library for this platform under `binaries/`.
    #[error("the FMU has no binary for this platform: {expected} is missing")]
    NoBinary {
        /// The path the FMI 2.0 standard prescribes for this platform.
        expected: PathBuf,
    },
    /// The shared library exists but the dynamic loader refused it.
    #[error("cannot load {path}")]
    Load {
        /// The shared library.
        path: PathBuf,
        /// The loader's message.
        #[source]
        source: libloading::Error,
    },
    /// A function the FMI 2.0 standard requires is not exported by the binary.
    #[error("the FMU binary does not export {symbol}")]
    MissingSymbol {
        /// The C symbol name, e.g. `fmi2DoStep`.
        symbol: &'static str,
    },
    /// `fmi2Instantiate` returned NULL (often a GUID mismatch between XML and binary).
    #[error("fmi2Instantiate returned NULL for instance \"{instance}\" (GUID {guid}){}", last_message_suffix(.last_message))]
    InstantiationFailed {
        /// The instance name passed.
        instance: String,
        /// The GUID from modelDescription.xml passed to the binary.
        guid: String,
        /// The last message the FMU logged, if any.
        last_message: Option<String>,
    },
    /// An FMI function returned fmi2Discard, fmi2Error, fmi2Fatal or fmi2Pending.
    #[error("{function} returned {status:?}{}{}", time_suffix(.last_successful_time), last_message_suffix(.last_message))]
    Call {
        /// The FMI function, e.g. `fmi2DoStep`.
        function: &'static str,
        /// The status it returned.
        status: Status,
        /// For `fmi2DoStep`: `fmi2GetRealStatus(fmi2LastSuccessfulTime)`, when the FMU answers it.
        last_successful_time: Option<f64>,
        /// The last message the FMU logged, if any.
        last_message: Option<String>,
    },
    /// No variable of that name in the model description.
    #[error("unknown variable \"{name}\"")]
    UnknownVariable {
        /// The name asked for.
        name: String,
    },
    /// The variable exists but has another type than the accessor used.
    #[error("variable \"{name}\" is of type {actual}, not {requested}")]
    TypeMismatch {
        /// The variable name.
        name: String,
        /// Its declared type.
        actual: &'static str,
        /// The type the caller used.
        requested: &'static str,
    },
    /// A value could not be converted for the FMU (e.g. a string with an interior NUL byte).
    #[error("invalid value: {0}")]
    InvalidValue(String),
    /// An input column drives an Integer or Boolean variable with a value that is not a whole
    /// number (FMPy would truncate it; this importer refuses).
    #[error("input column \"{name}\" (an {kind} variable), row {row} (t = {time} s): {value} is not a whole number")]
    FractionalInput {
        /// The variable.
        name: String,
        /// `Integer` or `Boolean`.
        kind: &'static str,
        /// Row of the input table, 0-based.
        row: usize,
        /// Time of that row, s.
        time: f64,
        /// The value.
        value: f64,
    },
    /// The value references and values given have different lengths.
    #[error("{references} value references but {values} values")]
    LengthMismatch {
        /// Number of value references.
        references: usize,
        /// Number of values.
        values: usize,
    },
    /// The FMU does not declare the capability the call needs.
    #[error("the FMU does not declare {capability}=\"true\"")]
    NotSupported {
        /// The capability flag of `<CoSimulation>`.
        capability: &'static str,
    },
    /// An FMU state handle that was freed or belongs to another instance.
    #[error("FMU state handle is not valid for this instance")]
    InvalidState,
    /// The `fmi` crate (second importer, feature `fmi-crate`) reported an error.
    #[cfg(feature = "fmi-crate")]
    #[error("fmi crate: {0}")]
    FmiCrate(String),
    /// The instance returned fmi2Error or fmi2Fatal earlier; only a few calls remain allowed.
    #[error("the instance is unusable after an earlier {0:?}")]
    Unusable(Status),
    /// `fmi2DoStep` did not return within its limit ([`crate::Instance::do_step_within`]): the
    /// instance is abandoned, no FMI function is called on it again.
    #[error("fmi2DoStep from t = {time} s (step {step} s) did not return within {limit_s} s; the instance \"{instance}\" is abandoned")]
    StepTimedOut {
        /// The instance name.
        instance: String,
        /// The step's communication point, s.
        time: f64,
        /// The step size, s.
        step: f64,
        /// The limit, s.
        limit_s: f64,
    },
    /// An earlier step did not return within its limit: nothing may be called any more.
    #[error("the instance \"{instance}\" was abandoned: an earlier step did not return within its limit")]
    Abandoned {
        /// The instance name.
        instance: String,
    },
    /// The thread that makes a step with a limit could not be started.
    #[error("starting the thread of fmi2DoStep")]
    StepThread(#[source] std::io::Error),
}

fn time_suffix(t: &Option<f64>) -> String {
    t.map(|t| format!(" (last successful time {t})"))
        .unwrap_or_default()
}

fn last_message_suffix(m: &Option<String>) -> String {
    m.as_ref()
        .map(|m| format!("; FMU said: {m}"))
        .unwrap_or_default()
}

/// The importer's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
