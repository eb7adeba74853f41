//! The FMI 2.0 entry points, generic over the model. All `unsafe` code of the
//! shell is here: turning the master's pointers into references and slices.
//!
//! Every entry point that takes an instance runs through [`guarded`]: null
//! check, the state table, `catch_unwind`, and the Error/Fatal transitions.

#![allow(non_upper_case_globals)]

use crate::ffi::*;
use crate::fmustate::{self, Handle};
use crate::instance::{CallResult, Instance};
use crate::logging::Logger;
use crate::model::Model;
use crate::states::{Call, State};
use std::ffi::{c_char, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::OnceLock;

/// What fmi2Instantiate returns: the instance behind a tag that tells this FMU's
/// instances from anything else a master might pass. `repr(C)` puts the tag
/// first, at the same offset for every FMU, so it can be read before the
/// pointer is trusted to be a `Component<M>`.
#[repr(C)]
struct Component<M: Model> {
    tag: usize,
    inst: Instance<M>,
}

/// Unique per FMU type in a process: the address of its static table.
fn tag<M: Model>() -> usize {
    M::info() as *const _ as usize ^ 0x5348_4b54_4142_4c45
}

/// The GUID of `M`, computed once from its table.
pub fn guid<M: Model>() -> &'static str {
    // One cell per monomorphisation is not possible in a generic fn, so key by tag.
    static GUIDS: OnceLock<std::sync::Mutex<Vec<(usize, &'static str)>>> = OnceLock::new();
    let cell = GUIDS.get_or_init(Default::default);
    let mut g = cell.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((_, s)) = g.iter().find(|(t, _)| *t == tag::<M>()) {
        return s;
    }
    let s: &'static str = Box::leak(model_description::guid::guid(M::info()).into_boxed_str());
    g.push((tag::<M>(), s));
    s
}

/// The complete modelDescription.xml of `M`, NUL-terminated, built once.
pub fn model_description_xml<M: Model>() -> *const c_char {
    static XML: OnceLock<std::sync::Mutex<Vec<(usize, &'static CStr)>>> = OnceLock::new();
    let cell = XML.get_or_init(Default::default);
    let mut g = cell.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((_, s)) = g.iter().find(|(t, _)| *t == tag::<M>()) {
        return s.as_ptr();
    }
    let xml = model_description::xml::to_xml(M::info(), guid::<M>())
        .unwrap_or_else(|e| format!("<!-- invalid variable table: {e} -->"));
    let s: &'static CStr = Box::leak(CString::new(xml).unwrap_or_default().into_boxed_c_str());
    g.push((tag::<M>(), s));
    s.as_ptr()
}

/// # Safety
/// `c` is null or a pointer returned by [`instantiate`] and not yet freed.
unsafe fn component<'a, M: Model>(c: fmi2Component) -> Option<&'a mut Component<M>> {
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
    // SAFETY: the tag matches, so `c` is a live `Component<M>` from `instantiate`.
    Some(unsafe { &mut *(c as *mut Component<M>) })
}

fn panic_message(p: Box<dyn std::any::Any + Send>) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// The one guarded entry: state check, catch_unwind, and error transitions.
///
/// # Safety
/// As for [`component`].
unsafe fn guarded<M: Model>(
    c: fmi2Component,
    call: Call,
    f: impl FnOnce(&mut Instance<M>) -> CallResult,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    let Some(comp) = (unsafe { component::<M>(c) }) else {
        return fmi2Status::fmi2Error;
    };
    let inst = &mut comp.inst;
    let state = inst.state();
    if !call.allowed_in(state) {
        let allowed: Vec<String> =
            State::ALL.iter().filter(|s| call.allowed_in(**s)).map(|s| format!("{s:?}")).collect();
        inst.logger.error(&format!(
            "{} is not allowed in state {state:?} (allowed in: {})",
            call.name(),
            allowed.join(", ")
        ));
        if state != State::Fatal {
            inst.s.state = State::Error;
        }
        return fmi2Status::fmi2Error;
    }
    match catch_unwind(AssertUnwindSafe(|| f(inst))) {
        Ok(Ok(status)) => status,
        Ok(Err(msg)) => {
            inst.logger.error(&msg);
            inst.s.state = State::Error;
            fmi2Status::fmi2Error
        }
        Err(p) => {
            let msg = format!("{}: internal error: {}", call.name(), panic_message(p));
            let _ = catch_unwind(AssertUnwindSafe(|| inst.logger.fatal(&msg)));
            inst.s.state = State::Fatal;
            fmi2Status::fmi2Fatal
        }
    }
}

/// # Safety
/// `p` is null or points to `n` valid elements.
#[inline]
unsafe fn slice<'a, T>(p: *const T, n: usize, call: Call, what: &str) -> Result<&'a [T], String> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(format!("{}: {what} is NULL but nvr = {n}", call.name()));
    }
    // SAFETY: non-null, and the master promises n elements.
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

/// # Safety
/// `p` is null or points to `n` writable elements.
#[inline]
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize, call: Call, what: &str) -> Result<&'a mut [T], String> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(format!("{}: {what} is NULL but nvr = {n}", call.name()));
    }
    // SAFETY: non-null, and the master promises n writable elements.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// # Safety
/// `s` is null or a NUL-terminated string.
unsafe fn string(s: fmi2String) -> Option<String> {
    // SAFETY: non-null, NUL-terminated by the caller's contract.
    (!s.is_null()).then(|| unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned())
}

pub fn get_types_platform() -> fmi2String {
    TYPES_PLATFORM.as_ptr()
}

pub fn get_version() -> fmi2String {
    VERSION.as_ptr()
}

/// # Safety
/// The arguments follow fmi2Instantiate's contract (strings NUL-terminated or null,
/// `callbacks` null or valid for the instance's lifetime).
pub unsafe fn instantiate<M: Model>(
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
    // SAFETY: non-null; the master keeps the struct valid while the instance lives,
    // and it is copied here.
    let cb = unsafe { *callbacks };
    if cb.logger.is_none() {
        return std::ptr::null_mut();
    }
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: strings from the master are NUL-terminated or null.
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
        // SAFETY: as above.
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
    // SAFETY: forwarded contract.
    let Some(comp) = (unsafe { component::<M>(c) }) else { return };
    if !Call::FreeInstance.allowed_in(comp.inst.state()) {
        comp.inst.logger.error("fmi2FreeInstance is not allowed while a step is in progress");
        return;
    }
    for p in fmustate::take_owned_by(c as usize) {
        // SAFETY: registered by this instance's get or deserialize, so a live
        // Box<Handle<M>> that nothing else frees once unregistered.
        drop(unsafe { Box::from_raw(p as *mut Handle<M>) });
    }
    comp.tag = 0;
    // SAFETY: `c` came from Box::into_raw in `instantiate` and is freed once (the tag
    // was cleared, so a second free of the same pointer is refused by `component`
    // as long as the memory was not reused).
    drop(unsafe { Box::from_raw(c as *mut Component<M>) });
}

/// # Safety
/// `categories` is null or points to `n` strings.
pub unsafe fn set_debug_logging<M: Model>(
    c: fmi2Component,
    on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    let call = Call::SetDebugLogging;
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(c, call, |inst| {
            let cats = slice(categories, n, call, "categories")?;
            let on = on != fmi2False;
            if cats.is_empty() {
                inst.logger.categories =
                    if on { crate::logging::Categories::ALL } else { crate::logging::Categories::NONE };
                return Ok(fmi2Status::fmi2OK);
            }
            let mut new = inst.logger.categories;
            for (i, &p) in cats.iter().enumerate() {
                let name = string(p).ok_or_else(|| format!("{}: categories[{i}] is NULL", call.name()))?;
                let idx = crate::logging::Categories::index(&name).ok_or_else(|| {
                    let known: Vec<&str> = model_description::LOG_CATEGORIES.iter().map(|(n, _)| *n).collect();
                    format!("{}: unknown log category {name:?} (known: {})", call.name(), known.join(", "))
                })?;
                new.set(idx, on);
            }
            inst.logger.categories = new;
            Ok(fmi2Status::fmi2OK)
        })
    }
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
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(c, Call::SetupExperiment, |i| {
            i.setup_experiment(
                (tolerance_defined != fmi2False).then_some(tolerance),
                start,
                (stop_defined != fmi2False).then_some(stop),
            )
        })
    }
}

/// # Safety
/// `c` is null or a live instance.
pub unsafe fn simple<M: Model>(c: fmi2Component, call: Call) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(c, call, |i| match call {
            Call::EnterInitializationMode => i.enter_initialization_mode(),
            Call::ExitInitializationMode => i.exit_initialization_mode(),
            Call::Terminate => i.terminate(),
            Call::Reset => i.reset(),
            Call::CancelStep => Err("fmi2CancelStep: no asynchronous step is in progress".into()),
            _ => Err(format!("{}: not a simple call", call.name())),
        })
    }
}

/// # Safety
/// `vr` and `value` are null or point to `nvr` elements.
pub unsafe fn get_real<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    let call = Call::GetReal;
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(c, call, |inst| inst.get_real(slice(vr, nvr, call, "vr")?, slice_mut(value, nvr, call, "value")?))
    }
}

/// # Safety
/// `vr` and `value` are null or point to `nvr` elements.
pub unsafe fn get_integer<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    let call = Call::GetInteger;
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(c, call, |inst| {
            inst.get_integer(slice(vr, nvr, call, "vr")?, slice_mut(value, nvr, call, "value")?)
        })
    }
}

/// # Safety
/// `vr` and `value` are null or point to `nvr` elements.
pub unsafe fn get_boolean<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    let call = Call::GetBoolean;
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(c, call, |inst| {
            let vrs = slice(vr, nvr, call, "vr")?;
            let out = slice_mut(value, nvr, call, "value")?;
            // Through a buffer of `bool`s (on the stack for up to 16 values).
            let mut small = [false; 16];
            let mut large = Vec::new();
            let buf = if nvr <= small.len() {
                &mut small[..nvr]
            } else {
                large.resize(nvr, false);
                &mut large[..]
            };
            let st = inst.get_boolean(vrs, buf)?;
            for (o, &b) in out.iter_mut().zip(buf.iter()) {
                *o = b as fmi2Boolean;
            }
            Ok(st)
        })
    }
}

/// # Safety
/// `vr` and `value` are null or point to `nvr` elements.
pub unsafe fn get_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    let call = Call::GetString;
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(c, call, |inst| {
            let vrs = slice(vr, nvr, call, "vr")?;
            let out = slice_mut(value, nvr, call, "value")?;
            let strings = inst.get_string(vrs)?;
            for (o, s) in out.iter_mut().zip(strings) {
                *o = s.as_ptr();
            }
            Ok(fmi2Status::fmi2OK)
        })
    }
}

/// # Safety
/// `vr` and `value` are null or point to `nvr` elements.
pub unsafe fn set_real<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    let call = Call::SetReal;
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(c, call, |inst| inst.set_real(slice(vr, nvr, call, "vr")?, slice(value, nvr, call, "value")?))
    }
}

/// # Safety
/// `vr` and `value` are null or point to `nvr` elements.
pub unsafe fn set_integer<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    let call = Call::SetInteger;
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(c, call, |inst| inst.set_integer(slice(vr, nvr, call, "vr")?, slice(value, nvr, call, "value")?))
    }
}

/// # Safety
/// `vr` and `value` are null or point to `nvr` elements.
pub unsafe fn set_boolean<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    let call = Call::SetBoolean;
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(c, call, |inst| {
            let vrs = slice(vr, nvr, call, "vr")?;
            let raw = slice(value, nvr, call, "value")?;
            if nvr <= 16 {
                let mut buf = [false; 16];
                for (b, &r) in buf.iter_mut().zip(raw) {
                    *b = r != fmi2False;
                }
                inst.set_boolean(vrs, &buf[..nvr])
            } else {
                let vals: Vec<bool> = raw.iter().map(|&b| b != fmi2False).collect();
                inst.set_boolean(vrs, &vals)
            }
        })
    }
}

/// # Safety
/// `vr` and `value` are null or point to `nvr` elements; each string is null or
/// NUL-terminated.
pub unsafe fn set_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    let call = Call::SetString;
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(c, call, |inst| {
            let ptrs = slice(value, nvr, call, "value")?;
            let mut vals = Vec::with_capacity(nvr);
            for (i, &p) in ptrs.iter().enumerate() {
                vals.push(string(p).ok_or_else(|| format!("{}: value[{i}] is NULL", call.name()))?);
            }
            inst.set_string(slice(vr, nvr, call, "vr")?, &vals)
        })
    }
}

/// # Safety
/// `c` is null or a live instance.
pub unsafe fn do_step<M: Model>(c: fmi2Component, t: f64, h: f64, _no_prior: fmi2Boolean) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { guarded::<M>(c, Call::DoStep, |i| i.do_step(t, h)) }
}

/// # Safety
/// `state` is null or points to a writable `fmi2FMUstate`.
pub unsafe fn get_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    let call = Call::GetFMUstate;
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(c, call, |inst| {
            if state.is_null() {
                return Err(format!("{}: FMUstate is NULL", call.name()));
            }
            let existing = *state;
            let snapshot = inst.snapshot();
            if existing.is_null() {
                let h = Box::new(Handle { guid: guid::<M>(), snapshot });
                let p = Box::into_raw(h);
                fmustate::register(p as usize, c as usize);
                *state = p as fmi2FMUstate;
            } else {
                handle::<M>(existing, call)?.snapshot = snapshot;
            }
            Ok(fmi2Status::fmi2OK)
        })
    }
}

/// Looks a handle up in the registry before dereferencing it.
///
/// # Safety
/// Registered pointers are live `Handle<M>`s of this library.
unsafe fn handle<'a, M: Model>(p: fmi2FMUstate, call: Call) -> Result<&'a mut Handle<M>, String> {
    if p.is_null() || !fmustate::is_live(p as usize) {
        return Err(format!("{}: FMUstate {p:?} is not a live FMU state of this FMU", call.name()));
    }
    // SAFETY: registered, so it is a live Box<Handle<_>> of this library; the GUID
    // check below tells the FMU types of this library apart.
    let h = unsafe { &mut *(p as *mut Handle<M>) };
    if h.guid != guid::<M>() {
        return Err(format!("{}: FMUstate belongs to the FMU with GUID {}", call.name(), h.guid));
    }
    Ok(h)
}

/// # Safety
/// `c` is null or a live instance.
pub unsafe fn set_fmu_state<M: Model>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    let call = Call::SetFMUstate;
    // SAFETY: forwarded contract; `handle` checks the pointer.
    unsafe {
        guarded::<M>(c, call, |inst| {
            let h = handle::<M>(state, call)?;
            inst.restore(&h.snapshot)
        })
    }
}

/// # Safety
/// `state` is null or points to an `fmi2FMUstate`.
pub unsafe fn free_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    let call = Call::FreeFMUstate;
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(c, call, |_inst| {
            // The standard: a NULL FMUstate is ignored.
            if state.is_null() || (*state).is_null() {
                return Ok(fmi2Status::fmi2OK);
            }
            let p = *state;
            handle::<M>(p, call)?;
            fmustate::unregister(p as usize);
            drop(Box::from_raw(p as *mut Handle<M>));
            *state = std::ptr::null_mut();
            Ok(fmi2Status::fmi2OK)
        })
    }
}

/// # Safety
/// `size` is null or writable.
pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    let call = Call::SerializedFMUstateSize;
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(c, call, |_inst| {
            if size.is_null() {
                return Err(format!("{}: size is NULL", call.name()));
            }
            let h = handle::<M>(state, call)?;
            *size = fmustate::serialize(guid::<M>(), &h.snapshot)?.len();
            Ok(fmi2Status::fmi2OK)
        })
    }
}

/// # Safety
/// `bytes` is null or points to `size` writable bytes.
pub unsafe fn serialize_fmu_state<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    bytes: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    let call = Call::SerializeFMUstate;
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(c, call, |_inst| {
            let h = handle::<M>(state, call)?;
            let data = fmustate::serialize(guid::<M>(), &h.snapshot)?;
            if size < data.len() {
                return Err(format!("{}: size = {size} bytes, but the state needs {}", call.name(), data.len()));
            }
            let out = slice_mut(bytes as *mut u8, data.len(), call, "serializedState")?;
            out.copy_from_slice(&data);
            Ok(fmi2Status::fmi2OK)
        })
    }
}

/// # Safety
/// `bytes` is null or points to `size` bytes; `state` is null or writable.
pub unsafe fn deserialize_fmu_state<M: Model>(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    let call = Call::DeSerializeFMUstate;
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(c, call, |_inst| {
            if state.is_null() {
                return Err(format!("{}: FMUstate is NULL", call.name()));
            }
            let data = slice(bytes as *const u8, size, call, "serializedState")?;
            let snapshot =
                fmustate::deserialize::<M>(guid::<M>(), data).map_err(|e| format!("{}: {e}", call.name()))?;
            let existing = *state;
            if existing.is_null() {
                let p = Box::into_raw(Box::new(Handle { guid: guid::<M>(), snapshot }));
                fmustate::register(p as usize, c as usize);
                *state = p as fmi2FMUstate;
            } else {
                handle::<M>(existing, call)?.snapshot = snapshot;
            }
            Ok(fmi2Status::fmi2OK)
        })
    }
}

/// Directional derivatives, input and output derivatives: declared unsupported in
/// modelDescription.xml, refused here with a message.
///
/// # Safety
/// `c` is null or a live instance.
pub unsafe fn unsupported<M: Model>(c: fmi2Component, call: Call, why: &'static str) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { guarded::<M>(c, call, |_| Err(format!("{} is not supported: {why}", call.name()))) }
}

/// # Safety
/// `value` is null or writable.
pub unsafe fn get_status<M: Model>(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2Status) -> fmi2Status {
    let call = Call::GetStatus;
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(c, call, |_| {
            if value.is_null() {
                return Err(format!("{}: value is NULL", call.name()));
            }
            match kind {
                fmi2DoStepStatus => {
                    *value = fmi2Status::fmi2OK;
                    Ok(fmi2Status::fmi2OK)
                }
                _ => Ok(fmi2Status::fmi2Discard),
            }
        })
    }
}

/// # Safety
/// `value` is null or writable.
pub unsafe fn get_real_status<M: Model>(c: fmi2Component, kind: fmi2StatusKind, value: *mut f64) -> fmi2Status {
    let call = Call::GetRealStatus;
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(c, call, |inst| {
            if value.is_null() {
                return Err(format!("{}: value is NULL", call.name()));
            }
            match kind {
                fmi2LastSuccessfulTime => {
                    *value = inst.s.time;
                    Ok(fmi2Status::fmi2OK)
                }
                _ => Ok(fmi2Status::fmi2Discard),
            }
        })
    }
}

/// # Safety
/// `value` is null or writable.
pub unsafe fn get_boolean_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    let call = Call::GetBooleanStatus;
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(c, call, |_| {
            if value.is_null() {
                return Err(format!("{}: value is NULL", call.name()));
            }
            match kind {
                // The slave never ends the simulation by itself.
                fmi2Terminated => {
                    *value = fmi2False;
                    Ok(fmi2Status::fmi2OK)
                }
                _ => Ok(fmi2Status::fmi2Discard),
            }
        })
    }
}

/// fmi2GetIntegerStatus and fmi2GetStringStatus: the standard defines no status
/// they could report for a synchronous slave.
///
/// # Safety
/// `c` is null or a live instance.
pub unsafe fn no_status<M: Model>(c: fmi2Component, call: Call) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { guarded::<M>(c, call, |_| Ok(fmi2Status::fmi2Discard)) }
}
