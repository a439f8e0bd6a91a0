//! The FMI 2.0 state machine of one instance, with one allowed-state mask per function, after
//! the Reference FMUs (`src/fmi2Functions.c`, `MASK_fmi2*`) and FMI 2.0.5 §3.2.3 (ME) / §4.2.4 (CS).
//!
//! Besides the states of the standard, `Error` records that a function returned `fmi2Error`:
//! from there only getters, `fmi2SetFMUstate` (roll back), `fmi2Reset` and `fmi2FreeInstance`
//! are allowed (FMI 2.0.5 §2.1.3, "fmi2Error").

/// One state of the machine, as a bit so that masks are plain `u16` sets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u16)]
pub enum ModelState {
    /// After `fmi2Instantiate` (and after `fmi2Reset`).
    Instantiated = 1 << 0,
    /// Between `fmi2EnterInitializationMode` and `fmi2ExitInitializationMode`.
    InitializationMode = 1 << 1,
    /// ME: event mode.
    EventMode = 1 << 2,
    /// ME: continuous-time mode.
    ContinuousTimeMode = 1 << 3,
    /// CS: ready for the next `fmi2DoStep`.
    StepComplete = 1 << 4,
    /// CS: the last `fmi2DoStep` returned `fmi2Discard`.
    StepFailed = 1 << 5,
    /// After `fmi2Terminate`.
    Terminated = 1 << 6,
    /// A function returned `fmi2Error`.
    Error = 1 << 7,
}

impl ModelState {
    /// All states, in declaration order (for serialization and tests).
    pub const ALL: [Self; 8] = [
        Self::Instantiated,
        Self::InitializationMode,
        Self::EventMode,
        Self::ContinuousTimeMode,
        Self::StepComplete,
        Self::StepFailed,
        Self::Terminated,
        Self::Error,
    ];

    /// The bit of this state.
    #[must_use]
    pub const fn bit(self) -> u16 {
        self as u16
    }

    /// Decodes a bit written by [`ModelState::bit`].
    #[must_use]
    pub fn from_bit(bit: u16) -> Option<Self> {
        Self::ALL.into_iter().find(|s| s.bit() == bit)
    }

    /// Human-readable name for log messages.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Instantiated => "Instantiated",
            Self::InitializationMode => "InitializationMode",
            Self::EventMode => "EventMode",
            Self::ContinuousTimeMode => "ContinuousTimeMode",
            Self::StepComplete => "StepComplete",
            Self::StepFailed => "StepFailed",
            Self::Terminated => "Terminated",
            Self::Error => "Error",
        }
    }
}

const INSTANTIATED: u16 = ModelState::Instantiated.bit();
const INIT: u16 = ModelState::InitializationMode.bit();
const EVENT: u16 = ModelState::EventMode.bit();
const CONT: u16 = ModelState::ContinuousTimeMode.bit();
const STEP_COMPLETE: u16 = ModelState::StepComplete.bit();
const STEP_FAILED: u16 = ModelState::StepFailed.bit();
const TERMINATED: u16 = ModelState::Terminated.bit();
const ERROR: u16 = ModelState::Error.bit();
const ANY: u16 =
    INSTANTIATED | INIT | EVENT | CONT | STEP_COMPLETE | STEP_FAILED | TERMINATED | ERROR;

/// Which interface(s) a function belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interface {
    /// Common to ME and CS.
    Common,
    /// Model Exchange only.
    ModelExchange,
    /// Co-Simulation only.
    CoSimulation,
}

/// Every FMI 2.0 function that takes an instance, with its allowed-state mask.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[allow(missing_docs)]
pub enum Function {
    SetDebugLogging,
    FreeInstance,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetFmuState,
    SetFmuState,
    FreeFmuState,
    SerializedFmuStateSize,
    SerializeFmuState,
    DeSerializeFmuState,
    GetDirectionalDerivative,
    // Model Exchange
    EnterEventMode,
    NewDiscreteStates,
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
    SetTime,
    SetContinuousStates,
    GetDerivatives,
    GetEventIndicators,
    GetContinuousStates,
    GetNominalsOfContinuousStates,
    // Co-Simulation
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
}

impl Function {
    /// The C name, for log messages.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::SetDebugLogging => "fmi2SetDebugLogging",
            Self::FreeInstance => "fmi2FreeInstance",
            Self::SetupExperiment => "fmi2SetupExperiment",
            Self::EnterInitializationMode => "fmi2EnterInitializationMode",
            Self::ExitInitializationMode => "fmi2ExitInitializationMode",
            Self::Terminate => "fmi2Terminate",
            Self::Reset => "fmi2Reset",
            Self::GetReal => "fmi2GetReal",
            Self::GetInteger => "fmi2GetInteger",
            Self::GetBoolean => "fmi2GetBoolean",
            Self::GetString => "fmi2GetString",
            Self::SetReal => "fmi2SetReal",
            Self::SetInteger => "fmi2SetInteger",
            Self::SetBoolean => "fmi2SetBoolean",
            Self::SetString => "fmi2SetString",
            Self::GetFmuState => "fmi2GetFMUstate",
            Self::SetFmuState => "fmi2SetFMUstate",
            Self::FreeFmuState => "fmi2FreeFMUstate",
            Self::SerializedFmuStateSize => "fmi2SerializedFMUstateSize",
            Self::SerializeFmuState => "fmi2SerializeFMUstate",
            Self::DeSerializeFmuState => "fmi2DeSerializeFMUstate",
            Self::GetDirectionalDerivative => "fmi2GetDirectionalDerivative",
            Self::EnterEventMode => "fmi2EnterEventMode",
            Self::NewDiscreteStates => "fmi2NewDiscreteStates",
            Self::EnterContinuousTimeMode => "fmi2EnterContinuousTimeMode",
            Self::CompletedIntegratorStep => "fmi2CompletedIntegratorStep",
            Self::SetTime => "fmi2SetTime",
            Self::SetContinuousStates => "fmi2SetContinuousStates",
            Self::GetDerivatives => "fmi2GetDerivatives",
            Self::GetEventIndicators => "fmi2GetEventIndicators",
            Self::GetContinuousStates => "fmi2GetContinuousStates",
            Self::GetNominalsOfContinuousStates => "fmi2GetNominalsOfContinuousStates",
            Self::SetRealInputDerivatives => "fmi2SetRealInputDerivatives",
            Self::GetRealOutputDerivatives => "fmi2GetRealOutputDerivatives",
            Self::DoStep => "fmi2DoStep",
            Self::CancelStep => "fmi2CancelStep",
            Self::GetStatus => "fmi2GetStatus",
            Self::GetRealStatus => "fmi2GetRealStatus",
            Self::GetIntegerStatus => "fmi2GetIntegerStatus",
            Self::GetBooleanStatus => "fmi2GetBooleanStatus",
            Self::GetStringStatus => "fmi2GetStringStatus",
        }
    }

    /// The interface the function belongs to.
    #[must_use]
    pub const fn interface(self) -> Interface {
        match self {
            Self::EnterEventMode
            | Self::NewDiscreteStates
            | Self::EnterContinuousTimeMode
            | Self::CompletedIntegratorStep
            | Self::SetTime
            | Self::SetContinuousStates
            | Self::GetDerivatives
            | Self::GetEventIndicators
            | Self::GetContinuousStates
            | Self::GetNominalsOfContinuousStates => Interface::ModelExchange,
            Self::SetRealInputDerivatives
            | Self::GetRealOutputDerivatives
            | Self::DoStep
            | Self::CancelStep
            | Self::GetStatus
            | Self::GetRealStatus
            | Self::GetIntegerStatus
            | Self::GetBooleanStatus
            | Self::GetStringStatus => Interface::CoSimulation,
            _ => Interface::Common,
        }
    }

    /// The set of states in which the function may be called (Reference FMUs' masks; `Error`
    /// added where FMI 2.0.5 allows recovery or inspection).
    #[must_use]
    pub const fn mask(self) -> u16 {
        match self {
            Self::SetDebugLogging | Self::FreeInstance | Self::Reset => ANY,
            Self::GetFmuState => ANY & !ERROR,
            Self::SetFmuState
            | Self::FreeFmuState
            | Self::SerializedFmuStateSize
            | Self::SerializeFmuState
            | Self::DeSerializeFmuState => ANY,
            Self::SetupExperiment | Self::EnterInitializationMode => INSTANTIATED,
            Self::ExitInitializationMode => INIT,
            Self::Terminate => EVENT | CONT | STEP_COMPLETE | STEP_FAILED,
            Self::GetReal
            | Self::GetInteger
            | Self::GetBoolean
            | Self::GetString
            | Self::GetDirectionalDerivative => {
                INIT | EVENT | CONT | STEP_COMPLETE | STEP_FAILED | TERMINATED | ERROR
            }
            Self::SetReal => INSTANTIATED | INIT | EVENT | CONT | STEP_COMPLETE,
            Self::SetInteger | Self::SetBoolean | Self::SetString => {
                INSTANTIATED | INIT | EVENT | STEP_COMPLETE
            }
            Self::EnterEventMode => EVENT | CONT,
            Self::NewDiscreteStates | Self::EnterContinuousTimeMode => EVENT,
            Self::CompletedIntegratorStep | Self::SetContinuousStates => CONT,
            Self::SetTime => EVENT | CONT,
            Self::GetDerivatives => EVENT | CONT | TERMINATED | ERROR,
            Self::GetEventIndicators | Self::GetContinuousStates => {
                INIT | EVENT | CONT | TERMINATED | ERROR
            }
            Self::GetNominalsOfContinuousStates => INSTANTIATED | EVENT | CONT | TERMINATED | ERROR,
            Self::SetRealInputDerivatives => INSTANTIATED | INIT | STEP_COMPLETE,
            Self::GetRealOutputDerivatives => STEP_COMPLETE | STEP_FAILED | TERMINATED | ERROR,
            Self::DoStep => STEP_COMPLETE,
            // No asynchronous steps: a step is never in progress, so there is nothing to cancel.
            Self::CancelStep => 0,
            Self::GetStatus
            | Self::GetRealStatus
            | Self::GetIntegerStatus
            | Self::GetBooleanStatus
            | Self::GetStringStatus => STEP_COMPLETE | STEP_FAILED | TERMINATED | ERROR,
        }
    }

    /// Whether the function may be called in `state`.
    #[must_use]
    pub const fn allowed_in(self, state: ModelState) -> bool {
        self.mask() & state.bit() != 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn do_step_only_after_initialization() {
        assert!(!Function::DoStep.allowed_in(ModelState::Instantiated));
        assert!(!Function::DoStep.allowed_in(ModelState::InitializationMode));
        assert!(Function::DoStep.allowed_in(ModelState::StepComplete));
        assert!(!Function::DoStep.allowed_in(ModelState::Error));
    }

    #[test]
    fn recovery_is_possible_from_error() {
        for f in [
            Function::SetFmuState,
            Function::Reset,
            Function::FreeInstance,
            Function::GetReal,
        ] {
            assert!(f.allowed_in(ModelState::Error), "{}", f.name());
        }
        for f in [
            Function::SetReal,
            Function::DoStep,
            Function::GetFmuState,
            Function::Terminate,
        ] {
            assert!(!f.allowed_in(ModelState::Error), "{}", f.name());
        }
    }

    #[test]
    fn state_bits_round_trip() {
        for s in ModelState::ALL {
            assert_eq!(ModelState::from_bit(s.bit()), Some(s));
        }
        assert_eq!(ModelState::from_bit(3), None);
    }
}
