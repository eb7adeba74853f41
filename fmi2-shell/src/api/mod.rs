//! The FMI 2.0 entry points, generic over the model. All `unsafe` code of the
//! shell that touches the master's pointers is in this module (and in
//! [`crate::logging`], which calls the master's logger): turning those pointers
//! into references and slices, each conversion with the reason it is sound.
//!
//! Every entry point that takes an instance runs through [`guarded`]: null
//! check, the state table, `catch_unwind`, and the Error/Fatal transitions.
//! [`values`] holds get and set, written once for the four base types;
//! [`fmu_state`] the FMU state functions; [`status`] the status functions and
//! the refused ones.

#![allow(non_upper_case_globals)]

mod fmu_state;
mod status;
mod values;

pub use fmu_state::*;
pub use status::*;
pub use values::{get, set, BaseType, Boolean, Integer, Real, Str};

use crate::fmustate;
use crate::instance::{CallResult, Instance};
use crate::logging::Logger;
use crate::model::Model;
use crate::states::{Call, State};
use fmi_raw::fmi2::*;
use std::ffi::{CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// What fmi2Instantiate returns: the instance behind a tag that tells this FMU's
/// instances from anything else a master might pass. `repr(C)` puts the tag
/// first, at the same offset for every FMU, so it can be read before the
/// pointer is trusted to be a `Component<M>`.
#[repr(C)]
pub struct Component<M: Model> {
    pub tag: usize,
    pub inst: Instance<M>,
}

/// Unique per FMU type in a process: the address of its static table.
pub fn tag<M: Model>() -> usize {
    M::info() as *const _ as usize ^ 0x5348_4b54_4142_4c45
}

/// The GUID and the modelDescription.xml of one exported model, built once.
pub struct Statics {
    pub guid: String,
    /// The complete XML, NUL-terminated for `fmi2shell_model_description_xml`.
    pub xml: CString,
}

impl Statics {
    /// Computes both from `M`'s variable table.
    pub fn of<M: Model>() -> Statics {
        let guid = model_description::guid::guid(M::info());
        let xml = model_description::xml::to_xml(M::info(), &guid)
            .unwrap_or_else(|e| format!("<!-- invalid variable table: {e} -->"));
        Statics { guid, xml: CString::new(xml).unwrap_or_default() }
    }
}

/// A model with its [`Statics`]: implemented by [`crate::impl_exported!`] (which
/// [`crate::export_fmu!`] invokes), with the cell in the model's own crate.
pub trait Exported: Model {
    fn statics() -> &'static Statics;
}

/// Implements [`api::Exported`](crate::api::Exported) for a model type: the
/// GUID and XML live in a static of the expansion, one per model.
#[macro_export]
macro_rules! impl_exported {
    ($model:ty) => {
        impl $crate::api::Exported for $model {
            fn statics() -> &'static $crate::api::Statics {
                static STATICS: ::std::sync::OnceLock<$crate::api::Statics> = ::std::sync::OnceLock::new();
                STATICS.get_or_init($crate::api::Statics::of::<$model>)
            }
        }
    };
}

/// The GUID of `M`.
pub fn guid<M: Exported>() -> &'static str {
    &M::statics().guid
}

/// The complete modelDescription.xml of `M`, NUL-terminated.
pub fn model_description_xml<M: Exported>() -> &'static CStr {
    &M::statics().xml
}

/// # Safety
/// `c` is null or a pointer returned by [`instantiate`] (of any FMU of this
/// shell) and not yet freed.
pub unsafe fn component<'a, M: Model>(c: fmi2Component) -> Option<&'a mut Component<M>> {
    if c.is_null() {
        return None;
    }
    // SAFETY: non-null and, by the caller's contract, an instance of some FMU of
    // this shell, all of which start with a `usize` tag (repr(C)); only that word
    // is read before the tag says the pointer is a `Component<M>`.
    let tag_found = unsafe { std::ptr::read(c as *const usize) };
    if tag_found != tag::<M>() {
        return None;
    }
    // SAFETY: the tag matches, so `c` is a live `Component<M>` from `instantiate`,
    // and the master calls an instance from one thread at a time, so this is the
    // only reference to it during the call.
    Some(unsafe { &mut *(c as *mut Component<M>) })
}

pub fn panic_message(p: Box<dyn std::any::Any + Send>) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// The one guarded entry: state check, catch_unwind, and error transitions.
///
/// # Safety
/// `c` is as for [`component`].
unsafe fn guarded<M: Model>(
    c: fmi2Component,
    call: Call,
    f: impl FnOnce(&mut Instance<M>) -> CallResult,
) -> fmi2Status {
    // SAFETY: `c` is null or a live instance of this shell (this function's contract).
    let Some(comp) = (unsafe { component::<M>(c) }) else {
        return fmi2Status::fmi2Error;
    };
    let inst = &mut comp.inst;
    let state = inst.state();
    if !call.allowed_in(state) {
        return refuse_in_state(inst, call, state);
    }
    match catch_unwind(AssertUnwindSafe(|| f(inst))) {
        Ok(Ok(status)) => status,
        Ok(Err(msg)) => failed(inst, &msg),
        Err(p) => panicked(inst, call, p),
    }
}

// The three ways out of `guarded` other than success are out of line: inlined,
// their formatting made every entry point's hot path several times longer, and
// a master that runs Python between calls fetches that code again each step.

/// A call the state table does not allow: logged, and the instance in Error.
#[cold]
#[inline(never)]
fn refuse_in_state<M: Model>(inst: &mut Instance<M>, call: Call, state: State) -> fmi2Status {
    let allowed: Vec<String> = State::ALL.iter().filter(|s| call.allowed_in(**s)).map(|s| format!("{s:?}")).collect();
    record_refusal(inst, call.name(), &format!("{state:?}"), &allowed, state == State::Fatal);
    fmi2Status::fmi2Error
}

/// Logs that `call` is not allowed in `state` (`allowed`: the states it is
/// allowed in) and puts the instance in Error, unless it is Fatal (both shells).
#[cold]
#[inline(never)]
pub fn record_refusal<M: Model>(inst: &mut Instance<M>, call: &str, state: &str, allowed: &[String], fatal: bool) {
    inst.logger.error(&format!("{call} is not allowed in state {state} (allowed in: {})", allowed.join(", ")));
    if !fatal {
        inst.s.state = State::Error;
    }
}

/// A call that returned an error: logged, and the instance in Error.
fn failed<M: Model>(inst: &mut Instance<M>, msg: &str) -> fmi2Status {
    record_error(inst, msg);
    fmi2Status::fmi2Error
}

/// A call that panicked: logged as fatal, and the instance in Fatal.
fn panicked<M: Model>(inst: &mut Instance<M>, call: Call, p: Box<dyn std::any::Any + Send>) -> fmi2Status {
    record_panic(inst, call.name(), p);
    fmi2Status::fmi2Fatal
}

/// Logs `msg` as an error and puts the instance in Error (both shells).
#[cold]
#[inline(never)]
pub fn record_error<M: Model>(inst: &mut Instance<M>, msg: &str) {
    inst.logger.error(msg);
    inst.s.state = State::Error;
}

/// Logs a panic of `call` as fatal and puts the instance in Fatal (both shells).
#[cold]
#[inline(never)]
pub fn record_panic<M: Model>(inst: &mut Instance<M>, call: &str, p: Box<dyn std::any::Any + Send>) {
    let msg = format!("{call}: internal error: {}", panic_message(p));
    let _ = catch_unwind(AssertUnwindSafe(|| inst.logger.fatal(&msg)));
    inst.s.state = State::Fatal;
}

/// The `n` elements at `p`; an error naming `what` if `p` is NULL and `n > 0`.
///
/// # Safety
/// `p` is null or points to `n` elements that stay valid and unwritten for `'a`.
#[inline]
unsafe fn slice<'a, T>(p: *const T, n: usize, call: Call, what: &str) -> Result<&'a [T], String> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(null_array(call, what, n));
    }
    // SAFETY: non-null, and by the contract `n` valid elements during `'a`.
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

#[cold]
#[inline(never)]
fn null_array(call: Call, what: &str, n: usize) -> String {
    format!("{}: {what} is NULL but nvr = {n}", call.name())
}

/// As [`slice`], for an array the call writes.
///
/// # Safety
/// `p` is null or points to `n` writable elements that nothing else accesses for `'a`.
#[inline]
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize, call: Call, what: &str) -> Result<&'a mut [T], String> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(null_array(call, what, n));
    }
    // SAFETY: non-null, and by the contract `n` writable, unaliased elements.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// The master's string, copied; `None` for NULL.
///
/// # Safety
/// `s` is null or a NUL-terminated string valid during the call.
unsafe fn string(s: fmi2String) -> Option<String> {
    // SAFETY: checked non-null; NUL-terminated and live by the contract.
    (!s.is_null()).then(|| unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned())
}

/// Writes `v` through the master's out-pointer `p`; an error naming `what` for NULL.
///
/// # Safety
/// `p` is null or valid for one write of a `T`.
unsafe fn write<T>(p: *mut T, v: T, call: Call, what: &str) -> Result<(), String> {
    if p.is_null() {
        return Err(format!("{}: {what} is NULL", call.name()));
    }
    // SAFETY: non-null, and writable by the contract.
    unsafe { p.write(v) };
    Ok(())
}

pub fn get_types_platform() -> fmi2String {
    fmi2TypesPlatform.as_ptr()
}

pub fn get_version() -> fmi2String {
    fmi2Version.as_ptr()
}

/// # Safety
/// The arguments follow fmi2Instantiate's contract (strings NUL-terminated or null,
/// `callbacks` null or valid for the instance's lifetime).
pub unsafe fn instantiate<M: Exported>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    fmu_guid: fmi2String,
    _resource_location: fmi2String,
    callbacks: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    if callbacks.is_null() {
        return std::ptr::null_mut();
    }
    // SAFETY: non-null, and by the contract a readable fmi2CallbackFunctions; it is
    // copied here, so only its function pointers must outlive the instance.
    let cb = unsafe { *callbacks };
    if cb.logger.is_none() {
        return std::ptr::null_mut();
    }
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: instanceName is null or NUL-terminated (the contract).
        let name = unsafe { string(instance_name) };
        let logger = Logger::new(
            cb,
            CString::new(name.clone().unwrap_or_else(|| "?".into())).unwrap_or_default(),
            logging_on != fmi2False,
        );
        let refuse = |msg: String| {
            logger.error(&format!("fmi2Instantiate: {msg}"));
            std::ptr::null_mut()
        };
        match name.as_deref() {
            None => return refuse("instanceName is NULL".into()),
            Some("") => return refuse("instanceName is empty".into()),
            _ => {}
        }
        if fmu_type != fmi2CoSimulation {
            return refuse(format!(
                "fmuType = {fmu_type} ({}) is not supported: {} is a co-simulation FMU (fmuType = 1)",
                if fmu_type == fmi2ModelExchange { "fmi2ModelExchange" } else { "unknown" },
                M::info().model_identifier
            ));
        }
        let expected = guid::<M>();
        // SAFETY: fmuGUID is null or NUL-terminated (the contract).
        match unsafe { string(fmu_guid) } {
            None => return refuse("fmuGUID is NULL".into()),
            Some(g) if g != expected => {
                return refuse(format!(
                    "fmuGUID = {g} does not match this binary's GUID {expected}; \
                     the modelDescription.xml and the binary come from different builds"
                ))
            }
            _ => {}
        }
        let comp = Box::new(Component { tag: tag::<M>(), inst: Instance::<M>::new(logger) });
        Box::into_raw(comp) as fmi2Component
    }));
    result.unwrap_or(std::ptr::null_mut())
}

/// # Safety
/// `c` is null or a live instance; it is invalid afterwards.
pub unsafe fn free_instance<M: Model>(c: fmi2Component) {
    // SAFETY: `c` is null or a live instance of this shell (this function's contract).
    let Some(comp) = (unsafe { component::<M>(c) }) else { return };
    if !Call::FreeInstance.allowed_in(comp.inst.state()) {
        comp.inst.logger.error("fmi2FreeInstance is not allowed while a step is in progress");
        return;
    }
    for p in fmustate::take_owned_by(c as usize) {
        // SAFETY: registered by this instance's get or deserialize, so a live
        // Box<Handle<M>> that nothing else frees once unregistered.
        drop(unsafe { Box::from_raw(p as *mut fmustate::Handle<M>) });
    }
    comp.tag = 0;
    // SAFETY: `c` came from Box::into_raw in `instantiate` and is freed once (the tag
    // was cleared, so a second free of the same pointer is refused by `component`
    // as long as the memory was not reused).
    drop(unsafe { Box::from_raw(c as *mut Component<M>) });
}

/// # Safety
/// `c` is null or a live instance; `categories` is null or points to `n` strings,
/// each null or NUL-terminated.
pub unsafe fn set_debug_logging<M: Model>(
    c: fmi2Component,
    on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    let call = Call::SetDebugLogging;
    let body = |inst: &mut Instance<M>| {
        // SAFETY: `categories` is null or holds `n` string pointers (the contract).
        let cats = unsafe { slice(categories, n, call, "categories") }?;
        let on = on != fmi2False;
        if cats.is_empty() {
            inst.logger.categories =
                if on { crate::logging::Categories::ALL } else { crate::logging::Categories::NONE };
            return Ok(fmi2Status::fmi2OK);
        }
        let mut new = inst.logger.categories;
        for (i, &p) in cats.iter().enumerate() {
            // SAFETY: each category is null or NUL-terminated (the contract).
            let name = unsafe { string(p) }.ok_or_else(|| format!("{}: categories[{i}] is NULL", call.name()))?;
            let idx = crate::logging::Categories::index(&name).ok_or_else(|| {
                let known: Vec<&str> = model_description::LOG_CATEGORIES.iter().map(|(n, _)| *n).collect();
                format!("{}: unknown log category {name:?} (known: {})", call.name(), known.join(", "))
            })?;
            new.set(idx, on);
        }
        inst.logger.categories = new;
        Ok(fmi2Status::fmi2OK)
    };
    // SAFETY: `c` is null or a live instance (the contract).
    unsafe { guarded::<M>(c, call, body) }
}

/// # Safety
/// `c` is null or a live instance.
pub unsafe fn setup_experiment<M: Model>(
    c: fmi2Component,
    tolerance_defined: fmi2Boolean,
    tolerance: f64,
    start: f64,
    stop_defined: fmi2Boolean,
    stop: f64,
) -> fmi2Status {
    let body = |i: &mut Instance<M>| {
        i.setup_experiment(
            (tolerance_defined != fmi2False).then_some(tolerance),
            start,
            (stop_defined != fmi2False).then_some(stop),
        )
    };
    // SAFETY: `c` is null or a live instance (the contract); the rest are values.
    unsafe { guarded::<M>(c, Call::SetupExperiment, body) }
}

/// The calls whose only argument is the instance.
///
/// # Safety
/// `c` is null or a live instance.
pub unsafe fn simple<M: Model>(c: fmi2Component, call: Call) -> fmi2Status {
    let body = |i: &mut Instance<M>| match call {
        Call::EnterInitializationMode => i.enter_initialization_mode(),
        Call::ExitInitializationMode => i.exit_initialization_mode(),
        Call::Terminate => i.terminate(),
        Call::Reset => i.reset(),
        Call::CancelStep => Err("fmi2CancelStep: no asynchronous step is in progress".into()),
        _ => Err(format!("{}: not a simple call", call.name())),
    };
    // SAFETY: `c` is null or a live instance (the contract).
    unsafe { guarded::<M>(c, call, body) }
}

/// # Safety
/// `c` is null or a live instance.
pub unsafe fn do_step<M: Model>(c: fmi2Component, t: f64, h: f64, _no_prior: fmi2Boolean) -> fmi2Status {
    // SAFETY: `c` is null or a live instance (the contract); the rest are values.
    unsafe { guarded::<M>(c, Call::DoStep, |i| i.do_step(t, h)) }
}
