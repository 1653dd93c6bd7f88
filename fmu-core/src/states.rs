//! The state machines of FMI 2.0 and FMI 3.0, Co-Simulation and Model Exchange, as one table:
//! per function, its C name and the states it may be called in, for each version, each row
//! resting on its own standard's text (FMI 2.0.5 section 4.2.4, "State Machine of Calling
//! Sequence from Master to Slave", and section 3.2.3 for Model Exchange; FMI 3.0.2 sections 2.3,
//! 3.2, 4.2 and 5.2, restricted to the states an FMU with one periodic input clock and without
//! structural parameters, early return or a Co-Simulation event mode has). An instance of one
//! interface never enters another's states (StepComplete is Co-Simulation's, EventMode and
//! ContinuousTimeMode are Model Exchange's, ClockActivationMode is Scheduled Execution's), so
//! one list per function serves both; a function of one interface called on an instance of the
//! other is refused by [`Function::interface`] first. Where the two texts differ the row has two
//! rules; where they agree it names one. What an error does to the state is [`Version::state_after_error`]. The
//! guard of every entry point and the hostile-importer tests read the same table.

/// The interface an instance was instantiated for (FMI 2.0's fmuType).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Interface {
    #[default]
    CoSimulation,
    ModelExchange,
    /// FMI 3.0 only: the importer's scheduler activates the model's sampled partition at each
    /// tick of its clock (FMI 3.0 chapter 5).
    ScheduledExecution,
}

impl Interface {
    pub fn name(self) -> &'static str {
        match self {
            Interface::CoSimulation => "Co-Simulation",
            Interface::ModelExchange => "Model Exchange",
            Interface::ScheduledExecution => "Scheduled Execution",
        }
    }

    /// The state fmi2ExitInitializationMode leaves an instance in: StepComplete (FMI 2.0
    /// section 4.2.4) or EventMode (section 3.2.3: "the FMU is in Event Mode"), and for
    /// Scheduled Execution Clock Activation Mode (FMI 3.0 section 5.2.1).
    pub fn initialized(self) -> FmiState {
        match self {
            Interface::CoSimulation => FmiState::StepComplete,
            Interface::ModelExchange => FmiState::EventMode,
            Interface::ScheduledExecution => FmiState::ClockActivationMode,
        }
    }

    /// Whether an instance of this interface can be in state `s`.
    pub fn has(self, s: FmiState) -> bool {
        match s {
            FmiState::StepComplete => self == Interface::CoSimulation,
            FmiState::EventMode | FmiState::ContinuousTimeMode => self == Interface::ModelExchange,
            FmiState::ClockActivationMode => self == Interface::ScheduledExecution,
            _ => true,
        }
    }
}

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

    /// The state a call that returns Error leaves the instance in, if the version names one.
    ///
    /// FMI 3.0 section 2.3.1: "If any function called in super state FMU State Settable returns
    /// fmi3Error, the FMU enters state Terminated" (where getters, the FMU-state functions,
    /// fmi3Reset and fmi3FreeInstance remain). FMI 2.0 (section 2.1.3, fmi2Error) says only that
    /// "the simulation cannot be continued with this FMU instance" and that the master may go
    /// back to a stored FMU state or reset; it names no state, and this layer's FMI 2.0 build
    /// stays where it was (`None`), which every call sequence FMI 2.0 allows after an error
    /// (fmi2SetFMUstate, fmi2Reset, fmi2FreeInstance) finds as it expects.
    pub fn state_after_error(self) -> Option<FmiState> {
        match self {
            Version::Fmi2 => None,
            Version::Fmi3 => Some(FmiState::Terminated),
        }
    }

    /// The status of a Model Exchange call with values the model refuses or cannot evaluate
    /// (continuous states it rejects, derivatives that come out not finite). FMI 3.0 says
    /// fmi3Discard should be returned (section 3.2.1, fmi3SetContinuousStates and
    /// fmi3GetContinuousStateDerivatives): the solver may retry with a shorter step. FMI 2.0 has
    /// no such sentence; its build answers fmi2Error, as it always has.
    pub fn rejected_evaluation(self) -> crate::status::Status {
        match self {
            Version::Fmi2 => crate::status::Status::Error,
            Version::Fmi3 => crate::status::Status::Discard,
        }
    }
}

/// The states an instance can be in. There is no Error state: a call refused for bad input
/// changes no value (under FMI 2.0 the instance stays where it was, under FMI 3.0 it enters
/// Terminated, [`Version::state_after_error`]), a diverged step is rolled back with Discard, and
/// only a panic ends in Fatal. The numbers are the codes of the serialised format. FMI 3.0 calls
/// StepComplete "Step Mode".
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FmiState {
    Instantiated = 0,
    InitializationMode = 1,
    StepComplete = 2,
    Terminated = 3,
    Fatal = 5,
    /// Model Exchange (FMI 2.0 section 3.2.3): after initialisation and at events.
    EventMode = 6,
    /// Model Exchange: while the importer's solver integrates the continuous states.
    ContinuousTimeMode = 7,
    /// Scheduled Execution (FMI 3.0 section 5.2.1): after initialisation, while the importer's
    /// scheduler activates the model partition at the ticks of its clock.
    ClockActivationMode = 8,
}

impl FmiState {
    /// The states an instance can be saved in (Fatal refuses fmi2GetFMUstate).
    pub const LIVE: [FmiState; 7] = [
        FmiState::Instantiated,
        FmiState::InitializationMode,
        FmiState::StepComplete,
        FmiState::Terminated,
        FmiState::EventMode,
        FmiState::ContinuousTimeMode,
        FmiState::ClockActivationMode,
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
            (FmiState::EventMode, _) => "EventMode",
            (FmiState::ContinuousTimeMode, _) => "ContinuousTimeMode",
            (FmiState::ClockActivationMode, _) => "ClockActivationMode",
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

// The rules of more than one function. A comment names the text each rests on.

/// FMI 2.0, fmi2Get*: initializationMode, stepComplete, terminated (section 4.2.4; its error and
/// stepFailed states do not occur here), and Model Exchange's eventMode and continuousTimeMode
/// (section 3.2.3). Not in instantiated. Also fmi3GetDirectionalDerivative (FMI 3.0 sections
/// 2.3.3, 4.2.1, 2.3.5, 3.2.1 and 2.3.8).
const GET_FMI2: &[FmiState] = &[
    InitializationMode,
    StepComplete,
    Terminated,
    EventMode,
    ContinuousTimeMode,
];
/// FMI 3.0, fmi3Get*: also in Instantiated, for variables with a start value (section 2.3.2's
/// table: "Get variable start values as defined in modelDescription.xml"; which variables have
/// one is the getters' check), then Initialization Mode (2.3.3), Step Mode (4.2.1), Event Mode
/// (2.3.5), Continuous-Time Mode (3.2.1), Clock Activation Mode (5.2.1; not after a set without
/// an activation in between: the getters' check) and Terminated (2.3.8).
const GET_FMI3: &[FmiState] = &[
    Instantiated,
    InitializationMode,
    StepComplete,
    Terminated,
    EventMode,
    ContinuousTimeMode,
    ClockActivationMode,
];
/// fmi2Set* of a Co-Simulation instance (FMI 2.0 section 4.2.4: instantiated,
/// initializationMode, stepComplete), as for fmi3Set* (FMI 3.0 sections 2.3.2, 2.3.3 and 4.2.1):
/// the two texts agree; fmi2SetRealInputDerivatives. Terminated is not among them
/// in either: FMI 3.0 section 2.3.8 allows only getters there (fmi3Get{VariableType},
/// fmi3GetOutputDerivatives, fmi3GetDirectionalDerivative and the derivative queries of other
/// interfaces), besides what the super state FMU State Settable allows in all its states.
/// Which variables each state accepts (fixed parameters before initialisation only) is
/// the setters' check.
const SETTABLE: &[FmiState] = &[Instantiated, InitializationMode, StepComplete];
/// fmi2Set* of a Model Exchange instance (FMI 2.0 section 3.2.3): instantiated,
/// initializationMode, eventMode (inputs and tunable parameters) and continuousTimeMode
/// (continuous Real inputs only: the setters' check). A Co-Simulation instance is never in the
/// last two, so this one list serves both interfaces. FMI 3.0 allows the same states (sections
/// 2.3.5 and 3.2.1), and continuous states among what may be set in the last two, and
/// Scheduled Execution's Clock Activation Mode (FMI 3.0 section 5.2.1: inputs and tunable
/// parameters, before the activation of the partition that reads them).
const SETTABLE_ME: &[FmiState] = &[
    Instantiated,
    InitializationMode,
    StepComplete,
    EventMode,
    ContinuousTimeMode,
    ClockActivationMode,
];
/// The super state FMU State Settable: every live state (FMI 2.0 section 4.2.4 lists
/// fmi2SetDebugLogging, fmi2Reset and the FMU-state functions in each of its states; FMI 3.0
/// section 2.3.1 allows fmi3SetDebugLogging, fmi3Reset and the FMU-state functions in the super
/// state).
const LIVE: &[FmiState] = &FmiState::LIVE;
/// FMI 2.0's status queries and fmi2GetRealOutputDerivatives (section 4.2.4: stepComplete,
/// terminated, besides the error states), and fmi3GetOutputDerivatives (FMI 3.0 sections 4.2.1
/// and 2.3.8).
const STATUS: &[FmiState] = &[StepComplete, Terminated];
/// fmi2DoStep in stepComplete (FMI 2.0 section 4.2.4); fmi3DoStep in Step Mode (FMI 3.0 section
/// 4.2.1).
const STEPPING: &[FmiState] = &[StepComplete];
/// fmi2Terminate: stepComplete (Co-Simulation, section 4.2.4), eventMode and continuousTimeMode
/// (Model Exchange, section 3.2.3); fmi3Terminate: the super state Initialized (FMI 3.0 section
/// 2.3.4), which is Step Mode, Event Mode, Continuous-Time Mode and Clock Activation Mode here.
const INITIALIZED: &[FmiState] = &[
    StepComplete,
    EventMode,
    ContinuousTimeMode,
    ClockActivationMode,
];
/// Model Exchange, FMI 2.0 section 3.2.3: fmi2EnterEventMode and fmi2SetTime in eventMode and
/// continuousTimeMode.
const EVENT_OR_CONTINUOUS: &[FmiState] = &[EventMode, ContinuousTimeMode];
/// fmi2NewDiscreteStates and fmi2EnterContinuousTimeMode in eventMode.
const EVENT: &[FmiState] = &[EventMode];
/// fmi2CompletedIntegratorStep and fmi2SetContinuousStates in continuousTimeMode; under FMI 3.0
/// (section 3.2.1) also fmi3EnterEventMode and fmi3SetTime, which FMI 3.0 lists in
/// Continuous-Time Mode only (FMI 2.0 also allows them in eventMode).
const CONTINUOUS: &[FmiState] = &[ContinuousTimeMode];
/// fmi2GetEventIndicators and fmi2GetContinuousStates: initializationMode, eventMode,
/// continuousTimeMode, terminated. FMI 3.0 allows its counterparts in the same states (sections
/// 2.3.3, 2.3.5, 3.2.1 and 2.3.8), and fmi3GetContinuousStateDerivatives too (FMI 2.0's
/// fmi2GetDerivatives is not allowed in initializationMode), and
/// fmi3GetNominalsOfContinuousStates (Initialization Mode, the super state Initialized and
/// Terminated; not Instantiated, where FMI 2.0 allows it).
const STATES_READABLE: &[FmiState] = &[
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    Terminated,
];
/// fmi2GetDerivatives: eventMode, continuousTimeMode, terminated (not initializationMode).
const DERIVATIVES: &[FmiState] = &[EventMode, ContinuousTimeMode, Terminated];
/// fmi2GetNominalsOfContinuousStates: instantiated, eventMode, continuousTimeMode, terminated.
const NOMINALS: &[FmiState] = &[Instantiated, EventMode, ContinuousTimeMode, Terminated];
/// FMI 3.0: fmi3GetNumberOfContinuousStates and fmi3GetNumberOfEventIndicators, listed in
/// Instantiated (section 2.3.2) and Event Mode (2.3.5).
const COUNTS_FMI3: &[FmiState] = &[Instantiated, EventMode];
/// fmi3ActivateModelPartition: Clock Activation Mode (FMI 3.0 section 5.2.1).
const CLOCK_ACTIVATION: &[FmiState] = &[ClockActivationMode];
/// fmi3SetIntervalDecimal of a `fixed` periodic clock with an `intervalDecimal`: Initialization
/// Mode (FMI 3.0 section 2.2.9, the table of clock types).
const INITIALIZATION: &[FmiState] = &[InitializationMode];
/// fmi2CancelStep needs a step in progress, which a synchronous FMU never has; a function the
/// version does not have.
const NONE: &[FmiState] = &[];

macro_rules! functions {
    ($($f:ident = $name2:literal $allowed2:expr, $name3:literal $allowed3:expr;)+) => {
        /// Every FMI 2.0 and FMI 3.0 function that takes an instance and that this layer
        /// implements (a name "" is a function the version does not have).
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
    Terminate = "fmi2Terminate" INITIALIZED, "fmi3Terminate" INITIALIZED;
    Reset = "fmi2Reset" LIVE, "fmi3Reset" LIVE;
    GetReal = "fmi2GetReal" GET_FMI2, "fmi3GetFloat64" GET_FMI3;
    GetInteger = "fmi2GetInteger" GET_FMI2, "fmi3GetInt32" GET_FMI3;
    GetBoolean = "fmi2GetBoolean" GET_FMI2, "fmi3GetBoolean" GET_FMI3;
    GetString = "fmi2GetString" GET_FMI2, "fmi3GetString" GET_FMI3;
    SetReal = "fmi2SetReal" SETTABLE_ME, "fmi3SetFloat64" SETTABLE_ME;
    SetInteger = "fmi2SetInteger" SETTABLE_ME, "fmi3SetInt32" SETTABLE_ME;
    SetBoolean = "fmi2SetBoolean" SETTABLE_ME, "fmi3SetBoolean" SETTABLE_ME;
    SetString = "fmi2SetString" SETTABLE_ME, "fmi3SetString" SETTABLE_ME;
    GetFMUstate = "fmi2GetFMUstate" LIVE, "fmi3GetFMUState" LIVE;
    SetFMUstate = "fmi2SetFMUstate" LIVE, "fmi3SetFMUState" LIVE;
    FreeFMUstate = "fmi2FreeFMUstate" LIVE, "fmi3FreeFMUState" LIVE;
    SerializedFMUstateSize = "fmi2SerializedFMUstateSize" LIVE, "fmi3SerializedFMUStateSize" LIVE;
    SerializeFMUstate = "fmi2SerializeFMUstate" LIVE, "fmi3SerializeFMUState" LIVE;
    DeSerializeFMUstate = "fmi2DeSerializeFMUstate" LIVE, "fmi3DeserializeFMUState" LIVE;
    // Not provided by these FMUs (refused with that reason where the table allows the call):
    // FMI 2.0 sections 4.2.4 and 3.2.3, FMI 3.0 sections 2.3.3, 2.3.5, 3.2.1, 4.2.1 and 2.3.8 (not
    // Instantiated).
    GetDirectionalDerivative = "fmi2GetDirectionalDerivative" GET_FMI2, "fmi3GetDirectionalDerivative" GET_FMI2;
    SetRealInputDerivatives = "fmi2SetRealInputDerivatives" SETTABLE, "" NONE;
    GetRealOutputDerivatives = "fmi2GetRealOutputDerivatives" STATUS, "fmi3GetOutputDerivatives" STATUS;
    DoStep = "fmi2DoStep" STEPPING, "fmi3DoStep" STEPPING;
    CancelStep = "fmi2CancelStep" NONE, "" NONE;
    GetStatus = "fmi2GetStatus" STATUS, "" NONE;
    GetRealStatus = "fmi2GetRealStatus" STATUS, "" NONE;
    GetIntegerStatus = "fmi2GetIntegerStatus" STATUS, "" NONE;
    GetBooleanStatus = "fmi2GetBooleanStatus" STATUS, "" NONE;
    GetStringStatus = "fmi2GetStringStatus" STATUS, "" NONE;
    // Model Exchange (FMI 2.0 section 3.2.3; FMI 3.0 sections 2.3 and 3.2). fmi3UpdateDiscreteStates
    // ends an event iteration as fmi2NewDiscreteStates does.
    EnterEventMode = "fmi2EnterEventMode" EVENT_OR_CONTINUOUS, "fmi3EnterEventMode" CONTINUOUS;
    NewDiscreteStates = "fmi2NewDiscreteStates" EVENT, "fmi3UpdateDiscreteStates" EVENT;
    EnterContinuousTimeMode = "fmi2EnterContinuousTimeMode" EVENT, "fmi3EnterContinuousTimeMode" EVENT;
    CompletedIntegratorStep = "fmi2CompletedIntegratorStep" CONTINUOUS, "fmi3CompletedIntegratorStep" CONTINUOUS;
    SetTime = "fmi2SetTime" EVENT_OR_CONTINUOUS, "fmi3SetTime" CONTINUOUS;
    SetContinuousStates = "fmi2SetContinuousStates" CONTINUOUS, "fmi3SetContinuousStates" CONTINUOUS;
    GetEventIndicators = "fmi2GetEventIndicators" STATES_READABLE, "fmi3GetEventIndicators" STATES_READABLE;
    GetContinuousStates = "fmi2GetContinuousStates" STATES_READABLE, "fmi3GetContinuousStates" STATES_READABLE;
    GetDerivatives = "fmi2GetDerivatives" DERIVATIVES, "fmi3GetContinuousStateDerivatives" STATES_READABLE;
    GetNominalsOfContinuousStates = "fmi2GetNominalsOfContinuousStates" NOMINALS, "fmi3GetNominalsOfContinuousStates" STATES_READABLE;
    GetNumberOfContinuousStates = "" NONE, "fmi3GetNumberOfContinuousStates" COUNTS_FMI3;
    GetNumberOfEventIndicators = "" NONE, "fmi3GetNumberOfEventIndicators" COUNTS_FMI3;
    // Scheduled Execution (FMI 3.0 chapter 5) and its clock (section 2.2.9).
    ActivateModelPartition = "" NONE, "fmi3ActivateModelPartition" CLOCK_ACTIVATION;
    SetIntervalDecimal = "" NONE, "fmi3SetIntervalDecimal" INITIALIZATION;
}

impl Function {
    /// The interface the function belongs to; `None` for the functions both have.
    pub fn interface(self) -> Option<Interface> {
        use Function::*;
        match self {
            DoStep
            | CancelStep
            | GetStatus
            | GetRealStatus
            | GetIntegerStatus
            | GetBooleanStatus
            | GetStringStatus
            | SetRealInputDerivatives
            | GetRealOutputDerivatives => Some(Interface::CoSimulation),
            EnterEventMode
            | NewDiscreteStates
            | EnterContinuousTimeMode
            | CompletedIntegratorStep
            | SetTime
            | SetContinuousStates
            | GetEventIndicators
            | GetContinuousStates
            | GetDerivatives
            | GetNominalsOfContinuousStates
            | GetNumberOfContinuousStates
            | GetNumberOfEventIndicators => Some(Interface::ModelExchange),
            ActivateModelPartition | SetIntervalDecimal => Some(Interface::ScheduledExecution),
            _ => None,
        }
    }

    /// The function called `name` in either version (for tests and tools that hold C names).
    pub fn by_name(name: &str) -> Option<Function> {
        Self::ALL
            .iter()
            .copied()
            .find(|f| !name.is_empty() && (f.name() == name || f.name_in(Version::Fmi3) == name))
    }
}
