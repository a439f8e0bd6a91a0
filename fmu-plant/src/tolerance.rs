//! The integration tolerance the FMU uses when its importer sets none, and declares in its
//! modelDescription's `DefaultExperiment` (one value for both, so they cannot drift apart).

/// Relative tolerance of `fmi2DoStep` when `fmi2SetupExperiment` defines none.
pub const DEFAULT_RTOL: f64 = 1e-9;
