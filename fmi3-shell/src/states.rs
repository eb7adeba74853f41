//! The FMI 3.0 co-simulation state machine (standard §5.3 and §4.2), for an
//! FMU without event mode, clocks or configuration mode, as one table.
//!
//! The states map one to one onto the FMI 2.0 shell's, whose instance this
//! shell drives: StepMode is FMI 2.0's StepComplete.

use fmi2_shell::states::State as State2;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum State {
    Instantiated,
    InitializationMode,
    StepMode,
    Terminated,
    /// After an fmi3Error: only get (for diagnosis), reset and free are allowed.
    Error,
    /// After an fmi3Fatal: only free is allowed.
    Fatal,
}

impl State {
    pub const ALL: [State; 6] = [
        State::Instantiated,
        State::InitializationMode,
        State::StepMode,
        State::Terminated,
        State::Error,
        State::Fatal,
    ];

    /// The FMI 3.0 state of an FMI 2.0 shell instance. The 2.0 states this
    /// shell never reaches (a step in progress, failed or canceled) are errors.
    pub fn of(s: State2) -> State {
        match s {
            State2::Instantiated => State::Instantiated,
            State2::InitializationMode => State::InitializationMode,
            State2::StepComplete => State::StepMode,
            State2::Terminated => State::Terminated,
            State2::Fatal => State::Fatal,
            State2::Error | State2::StepInProgress | State2::StepFailed | State2::StepCanceled => State::Error,
        }
    }

    const fn bit(self) -> u8 {
        1 << self as u8
    }
}

/// Every implemented FMI 3.0 function that takes an instance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Call {
    SetDebugLogging,
    FreeInstance,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetFloat64,
    GetInt32,
    GetInt64,
    GetBoolean,
    GetString,
    SetFloat64,
    SetInt32,
    SetInt64,
    SetBoolean,
    SetString,
    GetFMUState,
    SetFMUState,
    FreeFMUState,
    SerializedFMUStateSize,
    SerializeFMUState,
    DeserializeFMUState,
    DoStep,
}

use State::*;

const fn mask(states: &[State]) -> u8 {
    let mut m = 0;
    let mut i = 0;
    while i < states.len() {
        m |= states[i].bit();
        i += 1;
    }
    m
}

const ANY_BUT_FATAL: u8 = mask(&[Instantiated, InitializationMode, StepMode, Terminated, Error]);
const GETTABLE: u8 = mask(&[InitializationMode, StepMode, Terminated, Error]);
const SETTABLE: u8 = mask(&[Instantiated, InitializationMode, StepMode]);

impl Call {
    pub const ALL: [Call; 23] = [
        Call::SetDebugLogging,
        Call::FreeInstance,
        Call::EnterInitializationMode,
        Call::ExitInitializationMode,
        Call::Terminate,
        Call::Reset,
        Call::GetFloat64,
        Call::GetInt32,
        Call::GetInt64,
        Call::GetBoolean,
        Call::GetString,
        Call::SetFloat64,
        Call::SetInt32,
        Call::SetInt64,
        Call::SetBoolean,
        Call::SetString,
        Call::GetFMUState,
        Call::SetFMUState,
        Call::FreeFMUState,
        Call::SerializedFMUStateSize,
        Call::SerializeFMUState,
        Call::DeserializeFMUState,
        Call::DoStep,
    ];

    /// The states in which the standard allows this call.
    pub const fn allowed_mask(self) -> u8 {
        match self {
            Call::SetDebugLogging | Call::Reset => ANY_BUT_FATAL,
            Call::FreeInstance => ANY_BUT_FATAL | Fatal.bit(),
            Call::EnterInitializationMode => Instantiated.bit(),
            Call::ExitInitializationMode => InitializationMode.bit(),
            Call::Terminate => StepMode.bit(),
            Call::GetFloat64 | Call::GetInt32 | Call::GetInt64 | Call::GetBoolean | Call::GetString => GETTABLE,
            Call::SetFloat64 | Call::SetInt32 | Call::SetInt64 | Call::SetBoolean | Call::SetString => SETTABLE,
            Call::GetFMUState
            | Call::SetFMUState
            | Call::FreeFMUState
            | Call::SerializedFMUStateSize
            | Call::SerializeFMUState
            | Call::DeserializeFMUState => ANY_BUT_FATAL,
            Call::DoStep => StepMode.bit(),
        }
    }

    pub const fn allowed_in(self, state: State) -> bool {
        self.allowed_mask() & state.bit() != 0
    }

    /// The C name of the function.
    pub const fn name(self) -> &'static str {
        match self {
            Call::SetDebugLogging => "fmi3SetDebugLogging",
            Call::FreeInstance => "fmi3FreeInstance",
            Call::EnterInitializationMode => "fmi3EnterInitializationMode",
            Call::ExitInitializationMode => "fmi3ExitInitializationMode",
            Call::Terminate => "fmi3Terminate",
            Call::Reset => "fmi3Reset",
            Call::GetFloat64 => "fmi3GetFloat64",
            Call::GetInt32 => "fmi3GetInt32",
            Call::GetInt64 => "fmi3GetInt64",
            Call::GetBoolean => "fmi3GetBoolean",
            Call::GetString => "fmi3GetString",
            Call::SetFloat64 => "fmi3SetFloat64",
            Call::SetInt32 => "fmi3SetInt32",
            Call::SetInt64 => "fmi3SetInt64",
            Call::SetBoolean => "fmi3SetBoolean",
            Call::SetString => "fmi3SetString",
            Call::GetFMUState => "fmi3GetFMUState",
            Call::SetFMUState => "fmi3SetFMUState",
            Call::FreeFMUState => "fmi3FreeFMUState",
            Call::SerializedFMUStateSize => "fmi3SerializedFMUStateSize",
            Call::SerializeFMUState => "fmi3SerializeFMUState",
            Call::DeserializeFMUState => "fmi3DeserializeFMUState",
            Call::DoStep => "fmi3DoStep",
        }
    }
}

/// The FMI 2.0 function names the shared instance writes into its messages,
/// with their FMI 3.0 counterparts (longest first, so that no name is a
/// prefix of one replaced before it).
const RENAMES: &[(&str, &str)] = &[
    ("fmi2SerializedFMUstateSize", "fmi3SerializedFMUStateSize"),
    ("fmi2DeSerializeFMUstate", "fmi3DeserializeFMUState"),
    ("fmi2SerializeFMUstate", "fmi3SerializeFMUState"),
    ("fmi2EnterInitializationMode", "fmi3EnterInitializationMode"),
    ("fmi2ExitInitializationMode", "fmi3ExitInitializationMode"),
    ("fmi2SetupExperiment", "fmi3EnterInitializationMode"),
    ("fmi2GetFMUstate", "fmi3GetFMUState"),
    ("fmi2SetFMUstate", "fmi3SetFMUState"),
    ("fmi2FreeFMUstate", "fmi3FreeFMUState"),
    ("fmi2FreeInstance", "fmi3FreeInstance"),
    ("fmi2SetDebugLogging", "fmi3SetDebugLogging"),
    ("fmi2GetInteger", "fmi3GetInt32"),
    ("fmi2SetInteger", "fmi3SetInt32"),
    ("fmi2GetBoolean", "fmi3GetBoolean"),
    ("fmi2SetBoolean", "fmi3SetBoolean"),
    ("fmi2GetString", "fmi3GetString"),
    ("fmi2SetString", "fmi3SetString"),
    ("fmi2Terminate", "fmi3Terminate"),
    ("fmi2GetReal", "fmi3GetFloat64"),
    ("fmi2SetReal", "fmi3SetFloat64"),
    ("fmi2DoStep", "fmi3DoStep"),
    ("fmi2Reset", "fmi3Reset"),
    ("fmi2Warning", "fmi3Warning"),
    ("fmi2Error", "fmi3Error"),
    ("fmi2Fatal", "fmi3Fatal"),
    ("StepComplete", "StepMode"),
    ("of type Real", "of type Float64"),
    ("not Real", "not Float64"),
    ("of type Integer", "of type Int32"),
    ("not Integer", "not Int32"),
];

/// A message of the shared instance, in FMI 3.0's names.
pub fn rename(msg: &str) -> String {
    let mut s = msg.to_string();
    for (from, to) in RENAMES {
        if s.contains(from) {
            s = s.replace(from, to);
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The FMI 3.0 table, spot-checked against the standard's state diagram:
    /// doStep only in Step Mode, setters before and after initialization,
    /// nothing but free after a fatal error.
    #[test]
    fn table_matches_the_standard() {
        assert!(Call::DoStep.allowed_in(StepMode));
        assert!(!Call::DoStep.allowed_in(InitializationMode));
        assert!(Call::SetFloat64.allowed_in(Instantiated));
        assert!(!Call::GetFloat64.allowed_in(Instantiated));
        assert!(!Call::SetFloat64.allowed_in(Terminated));
        for c in Call::ALL {
            assert_eq!(c.allowed_in(Fatal), c == Call::FreeInstance, "{}", c.name());
        }
        assert_eq!(State::of(State2::StepComplete), StepMode);
    }

    #[test]
    fn messages_use_fmi3_names() {
        assert_eq!(
            rename("fmi2SetReal: x is of type Real, not Integer; fmi2DeSerializeFMUstate"),
            "fmi3SetFloat64: x is of type Float64, not Int32; fmi3DeserializeFMUState"
        );
    }
}
