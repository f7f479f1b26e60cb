//! The FMI 2.0 co-simulation state machine: the phases of an instance and which call each
//! phase allows (FMI 2.0.4, section 4.2.4, "State Machine of Calling Sequence from Master to
//! Slave").

use serde::{Deserialize, Serialize};

/// The phase of an instance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Phase {
    /// After `fmi2Instantiate` (or `fmi2Reset`).
    Instantiated,
    /// Between `fmi2EnterInitializationMode` and `fmi2ExitInitializationMode`.
    InitializationMode,
    /// Ready for `fmi2DoStep`.
    StepComplete,
    /// A step returned `fmi2Discard`.
    StepFailed,
    /// After `fmi2Terminate`.
    Terminated,
    /// A call failed inside the model; only reset, free, get and FMU-state calls remain.
    Error,
}

impl Phase {
    /// Every phase, in the standard's order.
    pub const ALL: [Phase; 6] = [
        Phase::Instantiated,
        Phase::InitializationMode,
        Phase::StepComplete,
        Phase::StepFailed,
        Phase::Terminated,
        Phase::Error,
    ];

    /// The name the standard uses.
    pub fn name(self) -> &'static str {
        match self {
            Phase::Instantiated => "instantiated",
            Phase::InitializationMode => "initializationMode",
            Phase::StepComplete => "stepComplete",
            Phase::StepFailed => "stepFailed",
            Phase::Terminated => "terminated",
            Phase::Error => "error",
        }
    }

    /// Whether the model has been built (initialization finished).
    pub(crate) fn initialized(self) -> bool {
        !matches!(self, Phase::Instantiated | Phase::InitializationMode)
    }
}

/// An fmi2 function, as named in errors and log messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
#[allow(missing_docs)]
pub enum Call {
    Instantiate,
    FreeInstance,
    SetDebugLogging,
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
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
    /// A Model Exchange function, which a co-simulation FMU does not provide.
    ModelExchange(&'static str),
}

use Phase::*;

impl Call {
    /// The C function name, e.g. `"fmi2DoStep"`.
    pub fn name(self) -> &'static str {
        match self {
            Call::Instantiate => "fmi2Instantiate",
            Call::FreeInstance => "fmi2FreeInstance",
            Call::SetDebugLogging => "fmi2SetDebugLogging",
            Call::SetupExperiment => "fmi2SetupExperiment",
            Call::EnterInitializationMode => "fmi2EnterInitializationMode",
            Call::ExitInitializationMode => "fmi2ExitInitializationMode",
            Call::Terminate => "fmi2Terminate",
            Call::Reset => "fmi2Reset",
            Call::GetReal => "fmi2GetReal",
            Call::GetInteger => "fmi2GetInteger",
            Call::GetBoolean => "fmi2GetBoolean",
            Call::GetString => "fmi2GetString",
            Call::SetReal => "fmi2SetReal",
            Call::SetInteger => "fmi2SetInteger",
            Call::SetBoolean => "fmi2SetBoolean",
            Call::SetString => "fmi2SetString",
            Call::GetFmuState => "fmi2GetFMUstate",
            Call::SetFmuState => "fmi2SetFMUstate",
            Call::FreeFmuState => "fmi2FreeFMUstate",
            Call::SerializedFmuStateSize => "fmi2SerializedFMUstateSize",
            Call::SerializeFmuState => "fmi2SerializeFMUstate",
            Call::DeSerializeFmuState => "fmi2DeSerializeFMUstate",
            Call::GetDirectionalDerivative => "fmi2GetDirectionalDerivative",
            Call::SetRealInputDerivatives => "fmi2SetRealInputDerivatives",
            Call::GetRealOutputDerivatives => "fmi2GetRealOutputDerivatives",
            Call::DoStep => "fmi2DoStep",
            Call::CancelStep => "fmi2CancelStep",
            Call::GetStatus => "fmi2GetStatus",
            Call::GetRealStatus => "fmi2GetRealStatus",
            Call::GetIntegerStatus => "fmi2GetIntegerStatus",
            Call::GetBooleanStatus => "fmi2GetBooleanStatus",
            Call::GetStringStatus => "fmi2GetStringStatus",
            Call::ModelExchange(name) => name,
        }
    }

    /// Whether the standard allows this call in `phase`.
    pub fn allowed_in(self, phase: Phase) -> bool {
        match self {
            Call::SetDebugLogging
            | Call::FreeInstance
            | Call::Reset
            | Call::GetFmuState
            | Call::SetFmuState
            | Call::FreeFmuState
            | Call::SerializedFmuStateSize
            | Call::SerializeFmuState
            | Call::DeSerializeFmuState => true,
            Call::Instantiate => false,
            Call::SetupExperiment | Call::EnterInitializationMode => phase == Instantiated,
            Call::ExitInitializationMode => phase == InitializationMode,
            Call::Terminate => matches!(phase, StepComplete | StepFailed),
            Call::GetReal | Call::GetInteger | Call::GetBoolean | Call::GetString => {
                phase != Instantiated
            }
            Call::SetReal | Call::SetInteger | Call::SetBoolean | Call::SetString => {
                matches!(phase, Instantiated | InitializationMode | StepComplete)
            }
            Call::GetDirectionalDerivative => phase != Instantiated,
            Call::SetRealInputDerivatives => {
                matches!(phase, Instantiated | InitializationMode | StepComplete)
            }
            Call::GetRealOutputDerivatives => {
                matches!(phase, StepComplete | StepFailed | Terminated | Error)
            }
            Call::DoStep => phase == StepComplete,
            Call::CancelStep => false,
            Call::GetStatus
            | Call::GetRealStatus
            | Call::GetIntegerStatus
            | Call::GetBooleanStatus
            | Call::GetStringStatus => matches!(phase, StepComplete | StepFailed | Terminated),
            Call::ModelExchange(_) => false,
        }
    }
}

impl std::fmt::Display for Call {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_standard_call_sequence_is_allowed_and_its_misuse_is_not() {
        assert!(Call::SetupExperiment.allowed_in(Instantiated));
        assert!(Call::SetReal.allowed_in(Instantiated));
        assert!(!Call::GetReal.allowed_in(Instantiated));
        assert!(!Call::DoStep.allowed_in(Instantiated));
        assert!(!Call::DoStep.allowed_in(InitializationMode));
        assert!(Call::ExitInitializationMode.allowed_in(InitializationMode));
        assert!(Call::DoStep.allowed_in(StepComplete));
        assert!(!Call::SetReal.allowed_in(StepFailed));
        assert!(!Call::DoStep.allowed_in(Terminated));
        assert!(Call::Reset.allowed_in(Error));
        assert!(!Call::Terminate.allowed_in(Error));
        for p in Phase::ALL {
            assert!(!Call::CancelStep.allowed_in(p));
        }
    }
}
