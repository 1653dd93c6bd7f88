//! The FMI 2.0 Co-Simulation state machine as one table: per function, the states it may be
//! called in (after the Reference FMUs' `MASK_fmi2<Function>`; FMI 2.0 section 4.2.4). The guard
//! of every entry point and the hostile-importer tests read the same table.

/// The states an instance can be in. There is no Error state: a call refused for bad input
/// changes nothing (the instance stays where it was), a diverged step is rolled back with
/// fmi2Discard, and only a panic ends in Fatal. The numbers are the codes of the serialised
/// format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FmiState {
    Instantiated = 0,
    InitializationMode = 1,
    StepComplete = 2,
    Terminated = 3,
    Fatal = 5,
}

impl FmiState {
    /// The states an instance can be saved in (Fatal refuses fmi2GetFMUstate).
    pub const LIVE: [FmiState; 4] = [
        FmiState::Instantiated,
        FmiState::InitializationMode,
        FmiState::StepComplete,
        FmiState::Terminated,
    ];

    pub fn name(self) -> &'static str {
        match self {
            FmiState::Instantiated => "Instantiated",
            FmiState::InitializationMode => "InitializationMode",
            FmiState::StepComplete => "StepComplete",
            FmiState::Terminated => "Terminated",
            FmiState::Fatal => "Fatal",
        }
    }

    pub fn code(self) -> u8 {
        self as u8
    }

    pub fn from_code(c: u8) -> Option<Self> {
        Self::LIVE.into_iter().find(|s| s.code() == c)
    }
}

use FmiState::*;

const GETTABLE: &[FmiState] = &[InitializationMode, StepComplete, Terminated];
const SETTABLE: &[FmiState] = &[Instantiated, InitializationMode, StepComplete];
const LIVE: &[FmiState] = &FmiState::LIVE;
const STATUS: &[FmiState] = &[StepComplete, Terminated];
const STEPPING: &[FmiState] = &[StepComplete];
/// fmi2CancelStep needs a step in progress, which a synchronous FMU never has.
const NONE: &[FmiState] = &[];

macro_rules! functions {
    ($($f:ident = $name:literal, $allowed:expr;)+) => {
        /// Every FMI 2.0 common and Co-Simulation function that takes an instance.
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub enum Function {
            $($f,)+
        }

        impl Function {
            pub const ALL: &'static [Function] = &[$(Function::$f,)+];

            /// The C name, as it appears in log messages.
            pub fn name(self) -> &'static str {
                match self {
                    $(Function::$f => $name,)+
                }
            }

            /// The states in which the standard allows this function.
            pub fn allowed(self) -> &'static [FmiState] {
                match self {
                    $(Function::$f => $allowed,)+
                }
            }
        }
    };
}

functions! {
    SetDebugLogging = "fmi2SetDebugLogging", LIVE;
    SetupExperiment = "fmi2SetupExperiment", &[Instantiated];
    EnterInitializationMode = "fmi2EnterInitializationMode", &[Instantiated];
    ExitInitializationMode = "fmi2ExitInitializationMode", &[InitializationMode];
    Terminate = "fmi2Terminate", STEPPING;
    Reset = "fmi2Reset", LIVE;
    GetReal = "fmi2GetReal", GETTABLE;
    GetInteger = "fmi2GetInteger", GETTABLE;
    GetBoolean = "fmi2GetBoolean", GETTABLE;
    GetString = "fmi2GetString", GETTABLE;
    SetReal = "fmi2SetReal", SETTABLE;
    SetInteger = "fmi2SetInteger", SETTABLE;
    SetBoolean = "fmi2SetBoolean", SETTABLE;
    SetString = "fmi2SetString", SETTABLE;
    GetFMUstate = "fmi2GetFMUstate", LIVE;
    SetFMUstate = "fmi2SetFMUstate", LIVE;
    FreeFMUstate = "fmi2FreeFMUstate", LIVE;
    SerializedFMUstateSize = "fmi2SerializedFMUstateSize", LIVE;
    SerializeFMUstate = "fmi2SerializeFMUstate", LIVE;
    DeSerializeFMUstate = "fmi2DeSerializeFMUstate", LIVE;
    GetDirectionalDerivative = "fmi2GetDirectionalDerivative", GETTABLE;
    SetRealInputDerivatives = "fmi2SetRealInputDerivatives", SETTABLE;
    GetRealOutputDerivatives = "fmi2GetRealOutputDerivatives", STATUS;
    DoStep = "fmi2DoStep", STEPPING;
    CancelStep = "fmi2CancelStep", NONE;
    GetStatus = "fmi2GetStatus", STATUS;
    GetRealStatus = "fmi2GetRealStatus", STATUS;
    GetIntegerStatus = "fmi2GetIntegerStatus", STATUS;
    GetBooleanStatus = "fmi2GetBooleanStatus", STATUS;
    GetStringStatus = "fmi2GetStringStatus", STATUS;
}

impl Function {
    /// The function called `name` (for tests and tools that hold C names).
    pub fn by_name(name: &str) -> Option<Function> {
        Self::ALL.iter().copied().find(|f| f.name() == name)
    }
}
