//! Typed errors of the plant model.

use thiserror::Error;

/// What can go wrong when the plant model is evaluated, solved or integrated.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ModelError {
    /// An input, disturbance or state is NaN or infinite.
    #[error("{name} is not a finite number ({value})")]
    NonFinite {
        /// Variable name.
        name: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A flow, speed or irradiance is negative.
    #[error("{name} must not be negative (got {value})")]
    Negative {
        /// Variable name.
        name: &'static str,
        /// The offending value.
        value: f64,
    },
    /// An integer input is not 0 or 1.
    #[error("{name} must be 0 or 1 (got {value})")]
    InvalidMode {
        /// Variable name.
        name: &'static str,
        /// The offending value.
        value: i32,
    },
    /// A state is outside the domain where the model is defined.
    #[error("{name} = {value} is outside the model's domain ({expected})")]
    OutOfDomain {
        /// Variable name.
        name: &'static str,
        /// The offending value.
        value: f64,
        /// The domain, in words.
        expected: &'static str,
    },
    /// The model produced a NaN or infinite value from valid inputs.
    #[error("the model produced a non-finite {name}")]
    NonFiniteResult {
        /// Name of the derivative or output.
        name: &'static str,
    },
    /// An iterative solve did not converge.
    #[error("{what} did not converge in {iterations} iterations (residual {residual:e})")]
    NoConvergence {
        /// What was being solved.
        what: &'static str,
        /// Iterations done.
        iterations: usize,
        /// Final residual.
        residual: f64,
    },
    /// The integrator's step size fell below its minimum.
    #[error("integration step size fell to {step:e} s at t = {time} s")]
    StepSizeTooSmall {
        /// Time reached, s.
        time: f64,
        /// Step size, s.
        step: f64,
    },
    /// The integrator needed more steps than one call may take.
    #[error("integration took more than {limit} steps between t = {from} s and {to} s (reached t = {time} s)")]
    TooManySteps {
        /// The limit, accepted plus rejected steps.
        limit: u64,
        /// Start of the interval, s.
        from: f64,
        /// End of the interval, s.
        to: f64,
        /// Time reached, s.
        time: f64,
    },
    /// A setting (of the nominal point) outside the range where the model is defined.
    #[error("setting {name} = {value} is outside [{min}, {max}]")]
    Setting {
        /// The setting, named after its variable.
        name: &'static str,
        /// The offending value.
        value: f64,
        /// Lowest allowed value.
        min: f64,
        /// Highest allowed value.
        max: f64,
    },
    /// An argument to an integrator or solver is invalid.
    #[error("invalid argument: {0}")]
    InvalidArgument(String),
}
