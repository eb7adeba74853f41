//! A small test model and a logger that records messages, for driving the shell
//! through its C entry points in process.

#![allow(dead_code)]

use fmi2_shell::fmi_raw::fmi2::*;
use fmi2_shell::model_description::{
    Causality::*, DefaultExperiment, EnumItem, EnumType, Initial, Kind, ModelInfo, Variability::*, Variable,
};
use fmi2_shell::{api, Log, Model, StepTime, Values};
use serde::{Deserialize, Serialize};
use std::ffi::{c_char, CStr, CString};
use std::sync::Mutex;

/// x' = -x/tau + u (exact exponential step), y = x + d·u with gain d tunable.
#[derive(Clone, Serialize, Deserialize)]
pub struct Lag {
    x: f64,
    tau: f64,
}

pub const U: u32 = 0;
pub const Y: u32 = 1;
pub const TAU: u32 = 2;
pub const D: u32 = 3;
pub const MODE: u32 = 4;
pub const COUNT: u32 = 5;
pub const FLAG: u32 = 6;
pub const LABEL: u32 = 7;
pub const TAU2: u32 = 8;
pub const PANIC_AT: u32 = 9;
pub const W: u32 = 10;

thread_local! {
    /// Calls of `Lag::calculate` on this thread (each test has its own), to
    /// see when the shell recalculates.
    pub static CALCULATIONS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

static VARS: &[Variable] = &[
    Variable {
        vr: U,
        name: "u",
        kind: Kind::Real { unit: Some("V"), start: Some(0.0), min: None, max: None },
        causality: Input,
        variability: Continuous,
        initial: None,
        description: "input",
        depends_on: None,
    },
    Variable {
        vr: Y,
        name: "y",
        kind: Kind::Real { unit: Some("V"), start: None, min: None, max: None },
        causality: Output,
        variability: Continuous,
        initial: Some(Initial::Calculated),
        description: "output",
        depends_on: Some(&["u"]),
    },
    Variable {
        vr: TAU,
        name: "tau",
        kind: Kind::Real { unit: Some("s"), start: Some(1.0), min: Some(0.0), max: Some(100.0) },
        causality: Parameter,
        variability: Fixed,
        initial: None,
        description: "time constant",
        depends_on: None,
    },
    Variable {
        vr: D,
        name: "d",
        kind: Kind::Real { unit: None, start: Some(0.5), min: None, max: None },
        causality: Parameter,
        variability: Tunable,
        initial: None,
        description: "feedthrough",
        depends_on: None,
    },
    Variable {
        vr: MODE,
        name: "mode",
        kind: Kind::Enumeration { type_name: "Mode", start: Some(1) },
        causality: Parameter,
        variability: Fixed,
        initial: None,
        description: "mode",
        depends_on: None,
    },
    Variable {
        vr: COUNT,
        name: "count",
        kind: Kind::Integer { start: Some(3), min: Some(0), max: Some(10) },
        causality: Parameter,
        variability: Fixed,
        initial: None,
        description: "count",
        depends_on: None,
    },
    Variable {
        vr: FLAG,
        name: "flag",
        kind: Kind::Boolean { start: Some(false) },
        causality: Parameter,
        variability: Tunable,
        initial: None,
        description: "flag",
        depends_on: None,
    },
    Variable {
        vr: LABEL,
        name: "label",
        kind: Kind::String { start: Some("lag") },
        causality: Parameter,
        variability: Fixed,
        initial: None,
        description: "label",
        depends_on: None,
    },
    Variable {
        vr: TAU2,
        name: "tau_doubled",
        kind: Kind::Real { unit: Some("s"), start: None, min: None, max: None },
        causality: CalculatedParameter,
        variability: Fixed,
        initial: Some(Initial::Calculated),
        description: "2 tau",
        depends_on: None,
    },
    Variable {
        vr: PANIC_AT,
        name: "panic_at",
        kind: Kind::Real { unit: Some("s"), start: Some(-1.0), min: None, max: None },
        causality: Parameter,
        variability: Fixed,
        initial: None,
        description: "a step past this time panics (tests the shell's catch_unwind)",
        depends_on: None,
    },
    Variable {
        vr: W,
        name: "w",
        kind: Kind::Real { unit: Some("V"), start: Some(0.0), min: None, max: None },
        causality: Input,
        variability: Continuous,
        initial: None,
        description: "a second input, read by the step only: no output depends on it directly",
        depends_on: None,
    },
];

static ENUMS: &[EnumType] = &[EnumType {
    name: "Mode",
    description: "modes",
    items: &[EnumItem { name: "a", value: 1, description: "" }, EnumItem { name: "b", value: 2, description: "" }],
}];

pub static INFO: ModelInfo = ModelInfo {
    model_name: "Lag",
    model_identifier: "Lag",
    description: "first-order lag",
    author: "test",
    version: "1",
    default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 1.0, step_size: 0.01 },
    enumerations: ENUMS,
    variables: VARS,
};

fmi2_shell::impl_exported!(Lag);

impl Model for Lag {
    fn info() -> &'static ModelInfo {
        &INFO
    }
    fn new(v: &Values) -> Result<Self, String> {
        if v.r(TAU) == 0.0 {
            return Err(format!("tau = {} s must be > 0", v.r(TAU)));
        }
        Ok(Lag { x: 0.0, tau: v.r(TAU) })
    }
    fn calculate(&mut self, v: &mut Values) {
        CALCULATIONS.with(|n| n.set(n.get() + 1));
        v.set_r(Y, self.x + v.r(D) * v.r(U));
        v.set_r(TAU2, 2.0 * self.tau);
    }
    fn do_step(&mut self, at: StepTime, h: f64, v: &Values, log: &mut dyn Log) -> Result<(), String> {
        let t = at.absolute();
        if v.r(PANIC_AT) >= 0.0 && t >= v.r(PANIC_AT) {
            panic!("deliberate panic at t = {t}");
        }
        let a = (-h / self.tau).exp();
        self.x = a * self.x + (1.0 - a) * self.tau * (v.r(U) + v.r(W));
        if v.r(U) > 100.0 {
            log.warning("u is large");
        }
        Ok(())
    }
    fn tune(&mut self, vr: u32, v: &Values) -> Result<(), String> {
        if vr == D && v.r(D) < 0.0 {
            return Err(format!("d = {} must be >= 0", v.r(D)));
        }
        Ok(())
    }
}

pub static MESSAGES: Mutex<Vec<(String, i32, String, String)>> = Mutex::new(Vec::new());

/// Declared with the fixed parameters only: the shell always passes format "%s"
/// and one string, which is what this reads.
unsafe extern "C" fn logger(
    _env: *mut std::ffi::c_void,
    name: *const c_char,
    status: fmi2Status,
    category: *const c_char,
    _fmt: *const c_char,
    msg: *const c_char,
) {
    // SAFETY: the shell passes NUL-terminated strings that live during the call.
    let s = |p: *const c_char| unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned();
    MESSAGES.lock().unwrap().push((s(name), status.0, s(category), s(msg)));
}

pub fn callbacks() -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        // SAFETY: see `logger`: a non-variadic reader of a variadic call with one
        // extra pointer argument, which the System V x86-64 ABI passes in a register.
        logger: Some(unsafe {
            std::mem::transmute::<
                *const (),
                unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...),
            >(logger as *const ())
        }),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    }
}

pub fn messages_for(name: &str) -> Vec<String> {
    MESSAGES.lock().unwrap().iter().filter(|m| m.0 == name).map(|m| m.3.clone()).collect()
}

pub fn last_message(name: &str) -> String {
    messages_for(name).pop().unwrap_or_default()
}

pub struct Inst {
    pub c: fmi2Component,
    pub name: String,
}

impl Inst {
    pub fn new(name: &str) -> Inst {
        let cb = Box::leak(Box::new(callbacks()));
        let n = CString::new(name).unwrap();
        let g = CString::new(api::guid::<Lag>()).unwrap();
        // SAFETY: valid strings and callbacks.
        let c =
            unsafe { api::instantiate::<Lag>(n.as_ptr(), fmi2CoSimulation, g.as_ptr(), std::ptr::null(), cb, 0, 1) };
        assert!(!c.is_null());
        Inst { c, name: name.into() }
    }
    pub fn init(&self, stop: Option<f64>) {
        // SAFETY: live instance.
        unsafe {
            assert_eq!(
                api::setup_experiment::<Lag>(self.c, 0, 0.0, 0.0, stop.is_some() as i32, stop.unwrap_or(0.0)),
                fmi2Status::fmi2OK
            );
            assert_eq!(
                api::simple::<Lag>(self.c, fmi2_shell::states::Call::EnterInitializationMode),
                fmi2Status::fmi2OK
            );
            assert_eq!(
                api::simple::<Lag>(self.c, fmi2_shell::states::Call::ExitInitializationMode),
                fmi2Status::fmi2OK
            );
        }
    }
    pub fn set_real(&self, vr: u32, x: f64) -> fmi2Status {
        // SAFETY: one element each.
        unsafe { api::set::<Lag, api::Real>(self.c, &vr, 1, &x) }
    }
    pub fn get_real(&self, vr: u32) -> (fmi2Status, f64) {
        let mut x = f64::NAN;
        // SAFETY: one element each.
        let s = unsafe { api::get::<Lag, api::Real>(self.c, &vr, 1, &mut x) };
        (s, x)
    }
    pub fn step(&self, t: f64, h: f64) -> fmi2Status {
        // SAFETY: live instance.
        unsafe { api::do_step::<Lag>(self.c, t, h, 0) }
    }
    pub fn call(&self, call: fmi2_shell::states::Call) -> fmi2Status {
        // SAFETY: live instance.
        unsafe { api::simple::<Lag>(self.c, call) }
    }
    pub fn last(&self) -> String {
        last_message(&self.name)
    }
}

impl Drop for Inst {
    fn drop(&mut self) {
        // SAFETY: freed once.
        unsafe { api::free_instance::<Lag>(self.c) }
    }
}
