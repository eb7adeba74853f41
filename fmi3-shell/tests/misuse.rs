//! The misuse suite, generated from FMI 3.0's state table
//! ([`fmi3_shell::states`]): for every state an instance can be driven to and
//! every call the table forbids there, the exported function returns
//! fmi3Error and logs "<call> is not allowed in state <state>"; every call
//! the table allows is not refused for its state. Plus the NULL pointers.
//!
//! A toy model (an input, an output, a parameter) stands for the FMUs: the
//! state machine is the shell's, not the model's.

#![allow(non_snake_case)]

use fmi3_shell::fmi_raw::fmi3::*;
use fmi3_shell::states::{Call, State};
use model_description::{param, real, Causality, DefaultExperiment, ModelInfo, Variability, Variable};
use serde::{Deserialize, Serialize};
use std::ffi::{c_char, c_void, CStr};

static VARIABLES: &[Variable] = &[
    real(0, "u", "", Some(0.0), Causality::Input, Variability::Continuous, "input"),
    real(1, "y", "", None, Causality::Output, Variability::Continuous, "output: y = k·∫u"),
    param(2, "k", "", 2.0, "gain"),
];

static INFO: ModelInfo = ModelInfo {
    model_name: "Toy",
    model_identifier: "Toy",
    description: "",
    author: "",
    version: "",
    default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 1.0, step_size: 0.1 },
    enumerations: &[],
    variables: VARIABLES,
};

#[derive(Clone, Serialize, Deserialize)]
struct Toy {
    x: f64,
    k: f64,
}

impl fmi3_shell::fmi2_shell::Model for Toy {
    fn info() -> &'static ModelInfo {
        &INFO
    }
    fn new(v: &fmi3_shell::fmi2_shell::Values) -> Result<Self, String> {
        Ok(Toy { x: 0.0, k: v.r(2) })
    }
    fn calculate(&mut self, v: &mut fmi3_shell::fmi2_shell::Values) {
        v.set_r(1, self.k * self.x);
    }
    fn do_step(
        &mut self,
        _: fmi3_shell::fmi2_shell::StepTime,
        h: f64,
        v: &fmi3_shell::fmi2_shell::Values,
        _: &mut dyn fmi3_shell::fmi2_shell::Log,
    ) -> Result<(), String> {
        self.x += h * v.r(0);
        Ok(())
    }
}

fmi3_shell::export_fmu3!(Toy);

// The macro's functions live in an anonymous const block; the linker finds
// them by their C names, as a master's dlsym would.
extern "C" {
    fn fmi3InstantiateCoSimulation(
        name: fmi3String,
        token: fmi3String,
        resources: fmi3String,
        visible: bool,
        logging_on: bool,
        event_mode_used: bool,
        early_return_allowed: bool,
        required: *const u32,
        n_required: usize,
        env: fmi3InstanceEnvironment,
        log: fmi3LogMessageCallback,
        intermediate: fmi3IntermediateUpdateCallback,
    ) -> fmi3Instance;
    fn fmi3FreeInstance(c: fmi3Instance);
    fn fmi3SetDebugLogging(c: fmi3Instance, on: bool, n: usize, categories: *const fmi3String) -> fmi3Status;
    fn fmi3EnterInitializationMode(c: fmi3Instance, td: bool, tol: f64, start: f64, sd: bool, stop: f64) -> fmi3Status;
    fn fmi3ExitInitializationMode(c: fmi3Instance) -> fmi3Status;
    fn fmi3Terminate(c: fmi3Instance) -> fmi3Status;
    fn fmi3Reset(c: fmi3Instance) -> fmi3Status;
    fn fmi3GetFloat64(c: fmi3Instance, vr: *const u32, nvr: usize, v: *mut f64, n: usize) -> fmi3Status;
    fn fmi3SetFloat64(c: fmi3Instance, vr: *const u32, nvr: usize, v: *const f64, n: usize) -> fmi3Status;
    fn fmi3GetInt32(c: fmi3Instance, vr: *const u32, nvr: usize, v: *mut i32, n: usize) -> fmi3Status;
    fn fmi3SetInt32(c: fmi3Instance, vr: *const u32, nvr: usize, v: *const i32, n: usize) -> fmi3Status;
    fn fmi3GetInt64(c: fmi3Instance, vr: *const u32, nvr: usize, v: *mut i64, n: usize) -> fmi3Status;
    fn fmi3SetInt64(c: fmi3Instance, vr: *const u32, nvr: usize, v: *const i64, n: usize) -> fmi3Status;
    fn fmi3GetBoolean(c: fmi3Instance, vr: *const u32, nvr: usize, v: *mut bool, n: usize) -> fmi3Status;
    fn fmi3SetBoolean(c: fmi3Instance, vr: *const u32, nvr: usize, v: *const bool, n: usize) -> fmi3Status;
    fn fmi3GetString(c: fmi3Instance, vr: *const u32, nvr: usize, v: *mut fmi3String, n: usize) -> fmi3Status;
    fn fmi3SetString(c: fmi3Instance, vr: *const u32, nvr: usize, v: *const fmi3String, n: usize) -> fmi3Status;
    fn fmi3GetFMUState(c: fmi3Instance, s: *mut fmi3FMUState) -> fmi3Status;
    fn fmi3SetFMUState(c: fmi3Instance, s: fmi3FMUState) -> fmi3Status;
    fn fmi3FreeFMUState(c: fmi3Instance, s: *mut fmi3FMUState) -> fmi3Status;
    fn fmi3SerializedFMUStateSize(c: fmi3Instance, s: fmi3FMUState, size: *mut usize) -> fmi3Status;
    fn fmi3SerializeFMUState(c: fmi3Instance, s: fmi3FMUState, b: *mut u8, n: usize) -> fmi3Status;
    fn fmi3DeserializeFMUState(c: fmi3Instance, b: *const u8, n: usize, s: *mut fmi3FMUState) -> fmi3Status;
    #[allow(clippy::too_many_arguments)]
    fn fmi3DoStep(
        c: fmi3Instance,
        t: f64,
        h: f64,
        no_prior: bool,
        event: *mut bool,
        terminate: *mut bool,
        early: *mut bool,
        last: *mut f64,
    ) -> fmi3Status;
    fn fmi3shell_model_description_xml() -> *const c_char;
}

unsafe extern "C" fn log(env: *mut c_void, _status: fmi3Status, _category: fmi3String, message: fmi3String) {
    // SAFETY: `env` is the Vec<String> each test passes at instantiation, alive for the instance;
    // the message is NUL-terminated.
    unsafe { (*(env as *mut Vec<String>)).push(CStr::from_ptr(message).to_string_lossy().into_owned()) };
}

fn token() -> std::ffi::CString {
    std::ffi::CString::new(fmi3_shell::api::token::<Toy>()).unwrap()
}

/// A fresh instance logging into `messages`.
fn instance(messages: &mut Vec<String>) -> fmi3Instance {
    let t = token();
    // SAFETY: valid strings and a logger that outlives the instance.
    let c = unsafe {
        fmi3InstantiateCoSimulation(
            c"toy".as_ptr(),
            t.as_ptr(),
            std::ptr::null(),
            false,
            false,
            false,
            false,
            std::ptr::null(),
            0,
            messages as *mut Vec<String> as *mut c_void,
            Some(log),
            None,
        )
    };
    assert!(!c.is_null());
    c
}

fn drive_to(c: fmi3Instance, state: State) {
    // SAFETY: `c` is a live instance; plain values.
    unsafe {
        match state {
            State::Instantiated => {}
            State::InitializationMode => assert_eq!(fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0).0, 0),
            State::StepMode | State::Terminated => {
                assert_eq!(fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0).0, 0);
                assert_eq!(fmi3ExitInitializationMode(c).0, 0);
                if state == State::Terminated {
                    assert_eq!(fmi3Terminate(c).0, 0);
                }
            }
            // A call out of place is the one way into Error that needs no bad value.
            State::Error => assert_eq!(fmi3ExitInitializationMode(c).0, 3),
            State::Fatal => unreachable!("only a panic reaches Fatal"),
        }
    }
}

/// Calls `call` with well-formed arguments; returns its status.
fn invoke(c: fmi3Instance, call: Call) -> fmi3Status {
    let vr = [1u32];
    let mut f = [0.0f64];
    let mut i32s = [0i32];
    let mut i64s = [0i64];
    let mut b = [false];
    let mut s: [fmi3String; 1] = [c"".as_ptr()];
    let mut state: fmi3FMUState = std::ptr::null_mut();
    let mut size = 0usize;
    let mut bytes = [0u8; 16];
    let (mut e, mut t, mut r, mut last) = (false, false, false, 0.0);
    // SAFETY: every pointer is to a live local of the right type and length.
    unsafe {
        match call {
            Call::SetDebugLogging => fmi3SetDebugLogging(c, true, 0, std::ptr::null()),
            Call::FreeInstance => unreachable!("FreeInstance is allowed in every state"),
            Call::EnterInitializationMode => fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0),
            Call::ExitInitializationMode => fmi3ExitInitializationMode(c),
            Call::Terminate => fmi3Terminate(c),
            Call::Reset => fmi3Reset(c),
            Call::GetFloat64 => fmi3GetFloat64(c, vr.as_ptr(), 1, f.as_mut_ptr(), 1),
            Call::GetInt32 => fmi3GetInt32(c, vr.as_ptr(), 1, i32s.as_mut_ptr(), 1),
            Call::GetInt64 => fmi3GetInt64(c, vr.as_ptr(), 1, i64s.as_mut_ptr(), 1),
            Call::GetBoolean => fmi3GetBoolean(c, vr.as_ptr(), 1, b.as_mut_ptr(), 1),
            Call::GetString => fmi3GetString(c, vr.as_ptr(), 1, s.as_mut_ptr(), 1),
            Call::SetFloat64 => fmi3SetFloat64(c, [0u32].as_ptr(), 1, f.as_ptr(), 1),
            Call::SetInt32 => fmi3SetInt32(c, vr.as_ptr(), 1, i32s.as_ptr(), 1),
            Call::SetInt64 => fmi3SetInt64(c, vr.as_ptr(), 1, i64s.as_ptr(), 1),
            Call::SetBoolean => fmi3SetBoolean(c, vr.as_ptr(), 1, b.as_ptr(), 1),
            Call::SetString => fmi3SetString(c, vr.as_ptr(), 1, s.as_ptr(), 1),
            Call::GetFMUState => fmi3GetFMUState(c, &mut state),
            Call::SetFMUState => fmi3SetFMUState(c, state),
            Call::FreeFMUState => fmi3FreeFMUState(c, &mut state),
            Call::SerializedFMUStateSize => fmi3SerializedFMUStateSize(c, state, &mut size),
            Call::SerializeFMUState => fmi3SerializeFMUState(c, state, bytes.as_mut_ptr(), bytes.len()),
            Call::DeserializeFMUState => fmi3DeserializeFMUState(c, bytes.as_ptr(), bytes.len(), &mut state),
            Call::DoStep => fmi3DoStep(c, 0.0, 0.1, true, &mut e, &mut t, &mut r, &mut last),
        }
    }
}

#[test]
fn every_call_out_of_its_states_is_refused_by_name() {
    let reachable = [State::Instantiated, State::InitializationMode, State::StepMode, State::Terminated, State::Error];
    let mut refused = 0;
    let mut allowed = 0;
    for state in reachable {
        for call in Call::ALL.into_iter().filter(|c| *c != Call::FreeInstance) {
            let mut messages = Vec::new();
            let c = instance(&mut messages);
            drive_to(c, state);
            messages.clear();
            let status = invoke(c, call);
            let refusal = format!("{} is not allowed in state {state:?}", call.name());
            if call.allowed_in(state) {
                allowed += 1;
                assert!(!messages.iter().any(|m| m.contains(&refusal)), "{refusal}: {messages:?}");
            } else {
                refused += 1;
                assert_eq!(status, fmi3Status::fmi3Error, "{refusal}");
                assert!(messages.iter().any(|m| m.starts_with(&refusal)), "{refusal}: {messages:?}");
            }
            // SAFETY: a live instance, freed once.
            unsafe { fmi3FreeInstance(c) };
        }
    }
    // 5 states x 22 calls, split by the table (counted, so the suite cannot shrink unnoticed).
    assert_eq!(refused + allowed, 110);
    assert_eq!(refused, 31, "refused {refused}, allowed {allowed}");
}

#[test]
fn null_pointers_are_refused_with_the_argument_named() {
    let mut messages = Vec::new();
    let c = instance(&mut messages);
    drive_to(c, State::StepMode);
    let vr = [1u32];
    let (mut e, mut t) = (false, false);
    // SAFETY: NULL where the call must refuse it; otherwise live locals.
    unsafe {
        assert_eq!(fmi3GetFloat64(c, vr.as_ptr(), 1, std::ptr::null_mut(), 1), fmi3Status::fmi3Error);
        assert_eq!(fmi3Reset(c).0, 0);
        drive_to(c, State::StepMode);
        assert_eq!(fmi3GetFloat64(c, std::ptr::null(), 1, [0.0].as_mut_ptr(), 1), fmi3Status::fmi3Error);
        assert_eq!(fmi3Reset(c).0, 0);
        drive_to(c, State::StepMode);
        let s = fmi3DoStep(c, 0.0, 0.1, true, &mut e, &mut t, std::ptr::null_mut(), std::ptr::null_mut());
        assert_eq!(s, fmi3Status::fmi3Error);
        // No instance at all: refused without a logger to tell.
        assert_eq!(fmi3Terminate(std::ptr::null_mut()), fmi3Status::fmi3Error);
        fmi3FreeInstance(c);
    }
    let want = [
        "fmi3GetFloat64: values is NULL but nValueReferences = 1",
        "fmi3GetFloat64: valueReferences is NULL but nValueReferences = 1",
        "fmi3DoStep: earlyReturn is NULL",
    ];
    for w in want {
        assert!(messages.iter().any(|m| m == w), "{w}: {messages:?}");
    }
}

#[test]
fn a_step_through_fmi3_reports_its_out_arguments() {
    let mut messages = Vec::new();
    let c = instance(&mut messages);
    drive_to(c, State::StepMode);
    let (mut e, mut t, mut r, mut last) = (true, true, true, -1.0);
    let mut y = [0.0];
    // SAFETY: live locals of the right types.
    unsafe {
        assert_eq!(fmi3SetFloat64(c, [0u32].as_ptr(), 1, [3.0].as_ptr(), 1).0, 0);
        assert_eq!(fmi3DoStep(c, 0.0, 0.5, true, &mut e, &mut t, &mut r, &mut last).0, 0);
        assert_eq!(fmi3GetFloat64(c, [1u32].as_ptr(), 1, y.as_mut_ptr(), 1).0, 0);
        fmi3FreeInstance(c);
    }
    assert_eq!((e, t, r, last), (false, false, false, 0.5));
    // y = k·h·u = 2 · 0.5 · 3, exact in binary.
    assert_eq!(y[0], 3.0);
    // SAFETY: takes nothing, returns the static XML.
    let xml = unsafe { CStr::from_ptr(fmi3shell_model_description_xml()) }.to_str().unwrap();
    assert!(xml.contains("fmiVersion=\"3.0\"") && xml.contains("<Float64 name=\"time\" valueReference=\"3\""));
}
