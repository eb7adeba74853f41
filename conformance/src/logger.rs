//! The logger this harness hands to the FMU, which records every message per
//! instance, and the callbacks struct that carries it.

use crate::{CallbackFunctions, Status};
use std::ffi::{c_char, c_void, CStr};
use std::sync::Mutex;

extern "C" {
    fn calloc(n: usize, size: usize) -> *mut c_void;
    fn free(p: *mut c_void);
}

/// One message the FMU sent to the logger.
#[derive(Debug, Clone)]
pub struct Message {
    pub instance: String,
    pub status: Status,
    pub category: String,
    /// The printf format the FMU passed (always "%s" for this shell).
    pub format: String,
    pub text: String,
}

/// Where an instance's messages go; `componentEnvironment` points at it.
#[derive(Default)]
pub struct LogSink {
    pub messages: Mutex<Vec<Message>>,
}

/// The logger as this harness defines it: the six arguments the FMU passes.
type FixedLogger =
    unsafe extern "C" fn(*mut c_void, *const c_char, Status, *const c_char, *const c_char, *const c_char);
/// `fmi2CallbackLogger` without its `Option`: printf-like, hence variadic.
type VariadicLogger = unsafe extern "C" fn(*mut c_void, *const c_char, Status, *const c_char, *const c_char, ...);

/// The logger this harness hands to the FMU.
///
/// # Safety
/// Called by the FMU with the arguments of `fmi2CallbackLogger`.
///
/// Why a fixed-arity Rust function can read a variadic C call: on x86-64 System
/// V, a call to a variadic function passes its integer/pointer arguments in
/// exactly the registers a call to a non-variadic function with the same
/// argument list uses (rdi, rsi, edx, rcx, r8, r9), and only adds `%al` = the
/// number of vector registers used, which a non-variadic callee ignores. The
/// shell always calls `logger(env, name, status, category, "%s", text)`: six
/// integer-class arguments, the sixth being the one variadic argument, so this
/// function receives it in r9 as its `text` parameter. The format is recorded
/// and every test that reads messages checks that it is "%s" (see
/// [`Instance::messages`]), so a message sent with any other format would fail
/// a test rather than be misread.
unsafe extern "C" fn record_message(
    env: *mut c_void,
    instance: *const c_char,
    status: Status,
    category: *const c_char,
    format: *const c_char,
    text: *const c_char,
) {
    let s = |p: *const c_char| {
        if p.is_null() {
            "<NULL>".to_owned()
        } else {
            // SAFETY: the FMU passes NUL-terminated strings that live during the call.
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    let format = s(format);
    // Read the variadic argument only when the format says there is one string.
    let text = if format == "%s" { s(text) } else { format.clone() };
    let m = Message { instance: s(instance), status, category: s(category), format, text };
    if env.is_null() {
        orphan_messages().lock().unwrap_or_else(|e| e.into_inner()).push(m);
    } else {
        // SAFETY: every componentEnvironment this harness passes is a live `LogSink`
        // (boxed, owned by the `Instance` or by `instantiate_raw`'s caller).
        let sink = unsafe { &*(env as *const LogSink) };
        sink.messages.lock().unwrap_or_else(|e| e.into_inner()).push(m);
    }
}

/// Messages sent with a NULL componentEnvironment.
pub fn orphan_messages() -> &'static Mutex<Vec<Message>> {
    static M: Mutex<Vec<Message>> = Mutex::new(Vec::new());
    &M
}

/// Callbacks with the recording logger and the C allocator.
pub fn callbacks(sink: *const LogSink) -> CallbackFunctions {
    CallbackFunctions {
        // SAFETY: `record_message` reads a variadic call with exactly one variadic
        // argument as a fixed-arity function of six integer-class arguments, which
        // the System V x86-64 ABI passes in the same registers (see its doc; the
        // crate refuses to build for any other target).
        logger: Some(unsafe { std::mem::transmute::<FixedLogger, VariadicLogger>(record_message) }),
        allocateMemory: Some(calloc),
        freeMemory: Some(free),
        stepFinished: None,
        componentEnvironment: sink as *mut c_void,
    }
}
