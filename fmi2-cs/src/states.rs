//! The Co-Simulation state machines of FMI 2.0 and FMI 3.0 as one table: per function, its C
//! name and the states it may be called in, for each version (FMI 2.0 section 4.2.4, after the
//! Reference FMUs' `MASK_fmi2<Function>`; FMI 3.0 section 4.2, after their `MASK_fmi3<Function>`,
//! restricted to the states an FMU without event mode, clocks or early return has). The guard of
//! every entry point and the hostile-importer tests read the same table.

/// The FMI version an instance was created through: it names the functions and states in
/// messages and chooses the column of the table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Version {
    Fmi2,
    Fmi3,
}

impl Version {
    /// "fmi2" or "fmi3", the prefix of every C name.
    pub fn prefix(self) -> &'static str {
        match self {
            Version::Fmi2 => "fmi2",
            Version::Fmi3 => "fmi3",
        }
    }
}

/// The states an instance can be in. There is no Error state: a call refused for bad input
/// changes nothing (the instance stays where it was), a diverged step is rolled back with
/// Discard, and only a panic ends in Fatal. The numbers are the codes of the serialised
/// format. FMI 3.0 calls StepComplete "Step Mode".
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

    /// The FMI 2.0 name.
    pub fn name(self) -> &'static str {
        self.name_in(Version::Fmi2)
    }

    pub fn name_in(self, v: Version) -> &'static str {
        match (self, v) {
            (FmiState::Instantiated, _) => "Instantiated",
            (FmiState::InitializationMode, _) => "InitializationMode",
            (FmiState::StepComplete, Version::Fmi2) => "StepComplete",
            (FmiState::StepComplete, Version::Fmi3) => "StepMode",
            (FmiState::Terminated, _) => "Terminated",
            (FmiState::Fatal, _) => "Fatal",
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

/// FMI 3.0 allows setting inputs and tunable values in Terminated too.
const SETTABLE3: &[FmiState] = &[Instantiated, InitializationMode, StepComplete, Terminated];

macro_rules! functions {
    ($($f:ident = $name2:literal $allowed2:expr, $name3:literal $allowed3:expr;)+) => {
        /// Every FMI 2.0 and FMI 3.0 Co-Simulation function that takes an instance and that
        /// this layer implements (a name "" is a function the version does not have).
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub enum Function {
            $($f,)+
        }

        impl Function {
            pub const ALL: &'static [Function] = &[$(Function::$f,)+];

            /// The FMI 2.0 C name, as it appears in log messages.
            pub fn name(self) -> &'static str {
                self.name_in(Version::Fmi2)
            }

            /// The C name in version `v` ("" if `v` has no such function).
            pub fn name_in(self, v: Version) -> &'static str {
                match (self, v) {
                    $((Function::$f, Version::Fmi2) => $name2,
                      (Function::$f, Version::Fmi3) => $name3,)+
                }
            }

            /// The states in which FMI 2.0 allows this function.
            pub fn allowed(self) -> &'static [FmiState] {
                self.allowed_in(Version::Fmi2)
            }

            /// The states in which version `v` allows this function.
            pub fn allowed_in(self, v: Version) -> &'static [FmiState] {
                match (self, v) {
                    $((Function::$f, Version::Fmi2) => $allowed2,
                      (Function::$f, Version::Fmi3) => $allowed3,)+
                }
            }
        }
    };
}

// FMI 3.0 has no fmi2SetupExperiment: fmi3EnterInitializationMode carries its arguments
// (Instance::enter_initialization_mode_with). fmi3GetOutputDerivatives replaces
// fmi2GetRealOutputDerivatives; the status functions and fmi2CancelStep have no counterpart.
functions! {
    SetDebugLogging = "fmi2SetDebugLogging" LIVE, "fmi3SetDebugLogging" LIVE;
    SetupExperiment = "fmi2SetupExperiment" &[Instantiated], "" NONE;
    EnterInitializationMode = "fmi2EnterInitializationMode" &[Instantiated], "fmi3EnterInitializationMode" &[Instantiated];
    ExitInitializationMode = "fmi2ExitInitializationMode" &[InitializationMode], "fmi3ExitInitializationMode" &[InitializationMode];
    Terminate = "fmi2Terminate" STEPPING, "fmi3Terminate" STEPPING;
    Reset = "fmi2Reset" LIVE, "fmi3Reset" LIVE;
    GetReal = "fmi2GetReal" GETTABLE, "fmi3GetFloat64" GETTABLE;
    GetInteger = "fmi2GetInteger" GETTABLE, "fmi3GetInt32" GETTABLE;
    GetBoolean = "fmi2GetBoolean" GETTABLE, "fmi3GetBoolean" GETTABLE;
    GetString = "fmi2GetString" GETTABLE, "fmi3GetString" GETTABLE;
    SetReal = "fmi2SetReal" SETTABLE, "fmi3SetFloat64" SETTABLE3;
    SetInteger = "fmi2SetInteger" SETTABLE, "fmi3SetInt32" SETTABLE3;
    SetBoolean = "fmi2SetBoolean" SETTABLE, "fmi3SetBoolean" SETTABLE3;
    SetString = "fmi2SetString" SETTABLE, "fmi3SetString" SETTABLE3;
    GetFMUstate = "fmi2GetFMUstate" LIVE, "fmi3GetFMUState" LIVE;
    SetFMUstate = "fmi2SetFMUstate" LIVE, "fmi3SetFMUState" LIVE;
    FreeFMUstate = "fmi2FreeFMUstate" LIVE, "fmi3FreeFMUState" LIVE;
    SerializedFMUstateSize = "fmi2SerializedFMUstateSize" LIVE, "fmi3SerializedFMUStateSize" LIVE;
    SerializeFMUstate = "fmi2SerializeFMUstate" LIVE, "fmi3SerializeFMUState" LIVE;
    DeSerializeFMUstate = "fmi2DeSerializeFMUstate" LIVE, "fmi3DeserializeFMUState" LIVE;
    GetDirectionalDerivative = "fmi2GetDirectionalDerivative" GETTABLE, "fmi3GetDirectionalDerivative" GETTABLE;
    SetRealInputDerivatives = "fmi2SetRealInputDerivatives" SETTABLE, "" NONE;
    GetRealOutputDerivatives = "fmi2GetRealOutputDerivatives" STATUS, "fmi3GetOutputDerivatives" STATUS;
    DoStep = "fmi2DoStep" STEPPING, "fmi3DoStep" STEPPING;
    CancelStep = "fmi2CancelStep" NONE, "" NONE;
    GetStatus = "fmi2GetStatus" STATUS, "" NONE;
    GetRealStatus = "fmi2GetRealStatus" STATUS, "" NONE;
    GetIntegerStatus = "fmi2GetIntegerStatus" STATUS, "" NONE;
    GetBooleanStatus = "fmi2GetBooleanStatus" STATUS, "" NONE;
    GetStringStatus = "fmi2GetStringStatus" STATUS, "" NONE;
}

impl Function {
    /// The function called `name` in either version (for tests and tools that hold C names).
    pub fn by_name(name: &str) -> Option<Function> {
        Self::ALL
            .iter()
            .copied()
            .find(|f| !name.is_empty() && (f.name() == name || f.name_in(Version::Fmi3) == name))
    }
}
