//! The options of a run, as `fmpy simulate` takes them.

use super::inputs::InputTable;

/// Options of [`simulate`](super::simulate), as `fmpy simulate` takes them.
#[derive(Debug, Clone, Default)]
pub struct SimulationOptions {
    /// `--start-time` (s).
    pub start_time: Option<f64>,
    /// `--stop-time` (s).
    pub stop_time: Option<f64>,
    /// `--output-interval` (s): the communication step size.
    pub output_interval: Option<f64>,
    /// `--start-values`: name and value text, converted by the variable's type.
    pub start_values: Vec<(String, String)>,
    /// `--input-file`, already read.
    pub input: Option<InputTable>,
    /// Enable the FMU's debug logging (`loggingOn`).
    pub debug_logging: bool,
}
