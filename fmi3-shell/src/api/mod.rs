//! The FMI 3.0 entry points, generic over the model.
//!
//! An FMI 3.0 instance is the FMI 2.0 shell's instance ([`Component`]), so
//! that the value checks, the model calls and the FMU states are the same
//! code in both standards; what is FMI 3.0's own is the state table
//! ([`crate::states`]), the C signatures, and the logger (which renames the
//! shell's messages into FMI 3.0's function names). Every call that takes an
//! instance first passes [`check_state`], then runs through [`guarded`] or a
//! call into the FMI 2.0 shell's `api`, which catches panics.

mod values;

pub use values::*;

use crate::states::{rename, Call, State};
use fmi2_shell::api::{component, record_error, record_panic, record_refusal, tag, Component, Exported};
use fmi2_shell::instance::{CallResult, Instance};
use fmi2_shell::logging::{Fmi3Log, Logger};
use fmi2_shell::Model;
use fmi_raw::fmi2::fmi2Status;
use fmi_raw::fmi3::*;
use std::ffi::{CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::OnceLock;

/// The FMI 2.0 status as FMI 3.0's: the standards number them alike
/// (OK 0, Warning 1, Discard 2, Error 3, Fatal 4).
pub fn status(s: fmi2Status) -> fmi3Status {
    fmi3Status(s.0)
}

/// The FMI 3.0 modelDescription.xml of `M`, NUL-terminated, built once per model
/// type (the FMI 2.0 shell's statics hold the GUID, which is the token here).
pub trait Exported3: Exported {
    fn xml3() -> &'static OnceLock<CString>;
}

/// The instantiationToken of `M`: its GUID, the hash of its variable table.
pub fn token<M: Exported>() -> &'static str {
    fmi2_shell::api::guid::<M>()
}

/// The complete FMI 3.0 modelDescription.xml of `M`.
pub fn model_description_xml3<M: Exported3>() -> &'static CStr {
    M::xml3().get_or_init(|| {
        let xml = model_description::xml3::to_xml3(M::info(), token::<M>())
            .unwrap_or_else(|e| format!("<!-- invalid variable table: {e} -->"));
        CString::new(xml).unwrap_or_default()
    })
}

/// The value reference under which the FMI 3.0 description declares `time`.
///
/// Every fmi3Get/SetFloat64 asks for it, and finding it scans the whole table
/// (kilobytes), so it is kept for the first table asked about, the only one
/// in an FMU's library; another table (a test's) is scanned each time.
pub fn time_vr<M: Model>() -> u32 {
    static FIRST: OnceLock<(usize, u32)> = OnceLock::new();
    let info = M::info();
    let key = info as *const model_description::ModelInfo as usize;
    match FIRST.get_or_init(|| (key, model_description::xml3::time_vr(info))) {
        &(k, vr) if k == key => vr,
        _ => model_description::xml3::time_vr(info),
    }
}

/// The state check of the FMI 3.0 table: a call out of place is logged and
/// moves the instance to the Error state (Fatal stays Fatal).
///
/// # Safety
/// `c` is null or a live instance of this shell.
pub unsafe fn check_state<'a, M: Model>(c: fmi3Instance, call: Call) -> Result<&'a mut Component<M>, fmi3Status> {
    // SAFETY: `c` is null or a live instance (the contract); the FMI 2.0 shell checks its tag.
    let Some(comp) = (unsafe { component::<M>(c) }) else {
        return Err(fmi3Status::fmi3Error);
    };
    let state = State::of(comp.inst.state());
    if !call.allowed_in(state) {
        return Err(refuse_in_state(&mut comp.inst, call, state));
    }
    Ok(comp)
}

// Out of line, as the FMI 2.0 shell's record_* functions it calls, so that
// the entry points' hot paths stay short: inlined, the formatting of the
// refusals made them several times longer.

/// A call the state table does not allow: logged, and the instance in Error.
#[cold]
#[inline(never)]
fn refuse_in_state<M: Model>(inst: &mut Instance<M>, call: Call, state: State) -> fmi3Status {
    let allowed: Vec<String> = State::ALL.iter().filter(|s| call.allowed_in(**s)).map(|s| format!("{s:?}")).collect();
    record_refusal(inst, call.name(), &format!("{state:?}"), &allowed, state == State::Fatal);
    fmi3Status::fmi3Error
}

/// The state check, then `f` with panics caught: an `Err` is logged and
/// moves the instance to Error, a panic to Fatal.
///
/// # Safety
/// `c` is null or a live instance of this shell.
pub unsafe fn guarded<M: Model>(
    c: fmi3Instance,
    call: Call,
    f: impl FnOnce(&mut Instance<M>) -> CallResult,
) -> fmi3Status {
    // SAFETY: `c` is null or a live instance (the contract).
    let comp = match unsafe { check_state::<M>(c, call) } {
        Ok(comp) => comp,
        Err(s) => return s,
    };
    let inst = &mut comp.inst;
    match catch_unwind(AssertUnwindSafe(|| f(inst))) {
        Ok(Ok(s)) => status(s),
        Ok(Err(msg)) => {
            record_error(inst, &msg);
            fmi3Status::fmi3Error
        }
        Err(p) => {
            record_panic(inst, call.name(), p);
            fmi3Status::fmi3Fatal
        }
    }
}

/// Runs a call of the FMI 2.0 shell's `api` after the FMI 3.0 state check.
///
/// # Safety
/// `c` is null or a live instance; `f` is sound for it.
pub unsafe fn via_fmi2<M: Model>(c: fmi3Instance, call: Call, f: impl FnOnce() -> fmi2Status) -> fmi3Status {
    // SAFETY: `c` is null or a live instance (the contract).
    match unsafe { check_state::<M>(c, call) } {
        Ok(_) => catch_unwind(AssertUnwindSafe(f)).map(status).unwrap_or(fmi3Status::fmi3Fatal),
        Err(s) => s,
    }
}

/// A function the FMU exports because the standard lists it, but does not
/// support (its capability flag is false, or it belongs to Model Exchange,
/// Scheduled Execution, event mode or clocks): fmi3Error with a message
/// naming it. Its arguments are never read.
///
/// # Safety
/// `c` is null or a live instance of this shell.
pub unsafe fn unsupported<M: Model>(c: fmi3Instance, name: &str, why: &str) -> fmi3Status {
    // SAFETY: `c` is null or a live instance (the contract).
    if let Some(comp) = unsafe { component::<M>(c) } {
        comp.inst.logger.error(&format!("{name} is not supported by {}: {why}", M::info().model_identifier));
        if comp.inst.state() != fmi2_shell::states::State::Fatal {
            comp.inst.s.state = fmi2_shell::states::State::Error;
        }
    }
    fmi3Status::fmi3Error
}

/// fmi3InstantiateModelExchange and fmi3InstantiateScheduledExecution: NULL,
/// with the reason sent to the master's logger.
///
/// # Safety
/// `env` and `log` are what the master passed to the call.
pub unsafe fn refuse_instantiate<M: Model>(
    name: &str,
    env: fmi3InstanceEnvironment,
    log: fmi3LogMessageCallback,
) -> fmi3Instance {
    if let Some(log) = log {
        let msg = CString::new(format!(
            "{name}: {} is a co-simulation FMU; use fmi3InstantiateCoSimulation",
            M::info().model_identifier
        ))
        .unwrap_or_default();
        // SAFETY: the master's logger, called with NUL-terminated strings that outlive the call.
        unsafe { log(env, fmi3Status::fmi3Error, c"logStatusError".as_ptr(), msg.as_ptr()) };
    }
    std::ptr::null_mut()
}

/// The master's string, copied; `None` for NULL.
///
/// # Safety
/// `s` is null or a NUL-terminated string valid during the call.
pub(crate) unsafe fn string(s: fmi3String) -> Option<String> {
    // SAFETY: checked non-null; NUL-terminated and live by the contract.
    (!s.is_null()).then(|| unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned())
}

/// # Safety
/// The arguments follow fmi3InstantiateCoSimulation's contract (strings
/// NUL-terminated or null, `log` callable for the instance's lifetime).
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate<M: Exported3>(
    instance_name: fmi3String,
    instantiation_token: fmi3String,
    event_mode_used: bool,
    n_required_intermediate: usize,
    env: fmi3InstanceEnvironment,
    log: fmi3LogMessageCallback,
    logging_on: bool,
) -> fmi3Instance {
    let Some(log) = log else { return std::ptr::null_mut() };
    // SAFETY: fmi3Status and fmi2Status are both `repr(transparent)` over a C int,
    // so the two function pointer types have one ABI; the shell's logger passes
    // FMI 3.0's status numbers, which FMI 2.0's equal.
    let log: Fmi3Log = unsafe { std::mem::transmute::<_, Fmi3Log>(log) };
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: instanceName is null or NUL-terminated (the contract).
        let name = unsafe { string(instance_name) };
        let c_name = CString::new(name.clone().unwrap_or_else(|| "?".into())).unwrap_or_default();
        let logger = Logger::new_fmi3(env, log, rename, c_name, logging_on);
        let refuse = |msg: String| {
            logger.error(&format!("fmi3InstantiateCoSimulation: {msg}"));
            std::ptr::null_mut()
        };
        match name.as_deref() {
            None => return refuse("instanceName is NULL".into()),
            Some("") => return refuse("instanceName is empty".into()),
            _ => {}
        }
        let expected = token::<M>();
        // SAFETY: instantiationToken is null or NUL-terminated (the contract).
        match unsafe { string(instantiation_token) } {
            None => return refuse("instantiationToken is NULL".into()),
            Some(t) if t != expected => {
                return refuse(format!(
                    "instantiationToken = {t} does not match this binary's {expected}; \
                     the modelDescription.xml and the binary come from different builds"
                ))
            }
            _ => {}
        }
        if event_mode_used {
            return refuse("eventModeUsed = true, but this FMU declares hasEventMode=\"false\"".into());
        }
        if n_required_intermediate != 0 {
            return refuse(format!(
                "nRequiredIntermediateVariables = {n_required_intermediate}, but this FMU declares \
                 providesIntermediateUpdate=\"false\""
            ));
        }
        let comp = Box::new(Component { tag: tag::<M>(), inst: Instance::<M>::new(logger) });
        Box::into_raw(comp) as fmi3Instance
    }));
    result.unwrap_or(std::ptr::null_mut())
}

/// # Safety
/// `c` is null or a live instance.
pub unsafe fn enter_initialization_mode<M: Model>(
    c: fmi3Instance,
    tolerance_defined: bool,
    tolerance: f64,
    start: f64,
    stop_defined: bool,
    stop: f64,
) -> fmi3Status {
    let body = |i: &mut Instance<M>| {
        i.setup_experiment(tolerance_defined.then_some(tolerance), start, stop_defined.then_some(stop))?;
        i.enter_initialization_mode()
    };
    // SAFETY: `c` is null or a live instance (the contract).
    unsafe { guarded::<M>(c, Call::EnterInitializationMode, body) }
}

/// The calls whose only argument is the instance.
///
/// # Safety
/// `c` is null or a live instance.
pub unsafe fn simple<M: Model>(c: fmi3Instance, call: Call) -> fmi3Status {
    let body = |i: &mut Instance<M>| match call {
        Call::ExitInitializationMode => i.exit_initialization_mode(),
        Call::Terminate => i.terminate(),
        Call::Reset => i.reset(),
        _ => Err(format!("{}: not a call without arguments", call.name())),
    };
    // SAFETY: `c` is null or a live instance (the contract).
    unsafe { guarded::<M>(c, call, body) }
}

/// fmi3DoStep: the step, then its out-arguments. This FMU has no events, never
/// asks to terminate and never returns early, so `lastSuccessfulTime` is the
/// end of the step (or, for a refused step, the point it started from).
///
/// # Safety
/// `c` is null or a live instance; each out-pointer is null or writable.
#[allow(clippy::too_many_arguments)]
pub unsafe fn do_step<M: Model>(
    c: fmi3Instance,
    t: f64,
    h: f64,
    event_handling_needed: *mut bool,
    terminate_simulation: *mut bool,
    early_return: *mut bool,
    last_successful_time: *mut f64,
) -> fmi3Status {
    let call = Call::DoStep;
    let body = |i: &mut Instance<M>| {
        let outs = [
            ("eventHandlingNeeded", event_handling_needed.is_null()),
            ("terminateSimulation", terminate_simulation.is_null()),
            ("earlyReturn", early_return.is_null()),
            ("lastSuccessfulTime", last_successful_time.is_null()),
        ];
        if let Some((name, _)) = outs.iter().find(|(_, null)| *null) {
            return Err(format!("{}: {name} is NULL", call.name()));
        }
        let result = i.do_step(t, h);
        // SAFETY: all four are non-null (checked above) and writable (the contract).
        unsafe {
            event_handling_needed.write(false);
            terminate_simulation.write(false);
            early_return.write(false);
            last_successful_time.write(i.s.time);
        }
        result
    };
    // SAFETY: `c` is null or a live instance (the contract).
    unsafe { guarded::<M>(c, call, body) }
}
