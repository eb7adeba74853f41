//! In-process test support for models behind the shell (cargo feature `testing`,
//! for dev-dependencies only; never in a shipped FMU).
//!
//! - [`Driver`]: one instance driven through the generic entry points of
//!   [`crate::api`], the very functions the exported `fmi2*` symbols forward to,
//!   without loading a library.
//! - [`CountingAllocator`]: a global allocator that counts the allocations
//!   made by the current thread, for tests that pin "no heap allocation in
//!   doStep, get or set". Install it in the test crate with
//!   `#[global_allocator] static A: CountingAllocator = CountingAllocator;`
//!   and measure with [`allocations_in`]. Counting per thread keeps the tests
//!   that the harness runs in parallel apart.

use crate::api;
use crate::api::{BaseType, Boolean, Exported, Integer, Real};
use crate::states::Call;
use fmi_raw::fmi2::*;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::ffi::{c_char, CStr, CString};
use std::marker::PhantomData;
use std::sync::Mutex;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
    static BYTES: Cell<u64> = const { Cell::new(0) };
}

/// The system allocator, counting `alloc`, `alloc_zeroed` and `realloc` calls
/// and the bytes they ask for, per thread.
pub struct CountingAllocator;

fn count(bytes: usize) {
    // try_with: the thread-locals may already be gone while a thread exits.
    let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
    let _ = BYTES.try_with(|n| n.set(n.get() + bytes as u64));
}

// SAFETY: every call is forwarded unchanged to `System`, which upholds the
// GlobalAlloc contract; counting touches only a const-initialised thread-local
// Cell, which neither allocates nor unwinds.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count(layout.size());
        // SAFETY: the caller upholds GlobalAlloc::alloc's contract, which is all
        // `System.alloc` asks for; the arguments are passed on unchanged.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count(layout.size());
        // SAFETY: the caller upholds GlobalAlloc::alloc_zeroed's contract, which is all
        // `System.alloc_zeroed` asks for; the arguments are passed on unchanged.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count(new_size.saturating_sub(layout.size()));
        // SAFETY: the caller upholds GlobalAlloc::realloc's contract, which is all
        // `System.realloc` asks for; the arguments are passed on unchanged.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: the caller upholds GlobalAlloc::dealloc's contract, which is all
        // `System.dealloc` asks for; the arguments are passed on unchanged.
        unsafe { System.dealloc(ptr, layout) }
    }
}

/// Allocations made by this thread while `f` ran (0 unless [`CountingAllocator`]
/// is the global allocator).
pub fn allocations_in<R>(f: impl FnOnce() -> R) -> (R, u64) {
    let before = ALLOCATIONS.with(Cell::get);
    let r = f();
    (r, ALLOCATIONS.with(Cell::get) - before)
}

/// Bytes this thread asked the heap for while `f` ran (a `realloc` counts its
/// growth), freed or not (0 unless [`CountingAllocator`] is the global
/// allocator).
pub fn bytes_allocated_in<R>(f: impl FnOnce() -> R) -> (R, u64) {
    let before = BYTES.with(Cell::get);
    let r = f();
    (r, BYTES.with(Cell::get) - before)
}

/// Every message logged by any [`Driver`] instance: (instance name, status, message).
pub static MESSAGES: Mutex<Vec<(String, i32, String)>> = Mutex::new(Vec::new());

/// Reads the shell's logger calls, which always pass the format `"%s"` and the
/// finished message as the one variadic argument.
unsafe extern "C" fn record(
    _env: fmi2ComponentEnvironment,
    name: fmi2String,
    status: fmi2Status,
    _category: fmi2String,
    _format: fmi2String,
    message: fmi2String,
) {
    // SAFETY: the shell passes NUL-terminated strings that live during the call.
    let s = |p: *const c_char| unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned();
    MESSAGES.lock().unwrap_or_else(|e| e.into_inner()).push((s(name), status.0, s(message)));
}

/// One instance of `M`, driven in process. Calls return the fmi2Status.
pub struct Driver<M: Exported> {
    c: fmi2Component,
    name: String,
    _model: PhantomData<M>,
}

/// The callbacks every [`Driver`] passes to fmi2Instantiate.
struct Callbacks(fmi2CallbackFunctions);

// SAFETY: the struct is never written, and its only pointer (the component
// environment) is null, so sharing it between threads shares no data.
unsafe impl Sync for Callbacks {}

static CALLBACKS: Callbacks = Callbacks(fmi2CallbackFunctions {
    // SAFETY: `record` reads the fixed arguments and the one string the shell passes
    // after the format; the System V x86-64 ABI passes it in a register either way.
    logger: Some(unsafe {
        std::mem::transmute::<
            unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, fmi2String),
            unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...),
        >(record)
    }),
    allocateMemory: None,
    freeMemory: None,
    stepFinished: None,
    componentEnvironment: std::ptr::null_mut(),
});

impl<M: Exported> Driver<M> {
    /// fmi2Instantiate for co-simulation with the right GUID; panics if refused.
    pub fn new(name: &str, logging_on: bool) -> Self {
        let n = CString::new(name).expect("no NUL in the name");
        let g = CString::new(api::guid::<M>()).expect("no NUL in a GUID");
        // SAFETY: valid NUL-terminated strings and callbacks that live forever.
        let c = unsafe {
            api::instantiate::<M>(
                n.as_ptr(),
                fmi2CoSimulation,
                g.as_ptr(),
                std::ptr::null(),
                &CALLBACKS.0,
                0,
                logging_on as fmi2Boolean,
            )
        };
        assert!(!c.is_null(), "fmi2Instantiate of {name} failed");
        Driver { c, name: name.into(), _model: PhantomData }
    }

    /// Messages this instance logged so far.
    pub fn messages(&self) -> Vec<String> {
        let m = MESSAGES.lock().unwrap_or_else(|e| e.into_inner());
        m.iter().filter(|m| m.0 == self.name).map(|m| m.2.clone()).collect()
    }

    pub fn setup_experiment(&self, start: f64, stop: Option<f64>) -> fmi2Status {
        // SAFETY: live instance.
        unsafe { api::setup_experiment::<M>(self.c, 0, 0.0, start, stop.is_some() as fmi2Boolean, stop.unwrap_or(0.0)) }
    }

    /// fmi2EnterInitializationMode, fmi2ExitInitializationMode, fmi2Terminate, fmi2Reset.
    pub fn call(&self, call: Call) -> fmi2Status {
        // SAFETY: live instance.
        unsafe { api::simple::<M>(self.c, call) }
    }

    /// fmi2Set<T> of `x` at `vr`, through the generic entry point.
    pub fn set<T: BaseType>(&self, vr: &[u32], x: &[T::C]) -> fmi2Status {
        assert_eq!(vr.len(), x.len());
        // SAFETY: `self.c` is live, and both slices have vr.len() elements.
        unsafe { api::set::<M, T>(self.c, vr.as_ptr(), vr.len(), x.as_ptr()) }
    }

    /// fmi2Get<T> of `vr` into `out`, through the generic entry point.
    pub fn get<T: BaseType>(&self, vr: &[u32], out: &mut [T::C]) -> fmi2Status {
        assert_eq!(vr.len(), out.len());
        // SAFETY: `self.c` is live, and both slices have vr.len() writable elements.
        unsafe { api::get::<M, T>(self.c, vr.as_ptr(), vr.len(), out.as_mut_ptr()) }
    }

    pub fn set_real(&self, vr: &[u32], x: &[f64]) -> fmi2Status {
        self.set::<Real>(vr, x)
    }

    pub fn get_real(&self, vr: &[u32], out: &mut [f64]) -> fmi2Status {
        self.get::<Real>(vr, out)
    }

    pub fn set_integer(&self, vr: &[u32], x: &[i32]) -> fmi2Status {
        self.set::<Integer>(vr, x)
    }

    pub fn get_integer(&self, vr: &[u32], out: &mut [i32]) -> fmi2Status {
        self.get::<Integer>(vr, out)
    }

    pub fn set_boolean(&self, vr: &[u32], x: &[bool]) -> fmi2Status {
        let raw: Vec<fmi2Boolean> = x.iter().map(|&b| b as fmi2Boolean).collect();
        self.set_boolean_raw(vr, &raw)
    }

    /// fmi2SetBoolean with the values as the master passes them (no conversion here).
    pub fn set_boolean_raw(&self, vr: &[u32], x: &[fmi2Boolean]) -> fmi2Status {
        self.set::<Boolean>(vr, x)
    }

    pub fn get_boolean(&self, vr: &[u32], out: &mut [fmi2Boolean]) -> fmi2Status {
        self.get::<Boolean>(vr, out)
    }

    pub fn do_step(&self, t: f64, h: f64) -> fmi2Status {
        // SAFETY: live instance.
        unsafe { api::do_step::<M>(self.c, t, h, fmi2False) }
    }
}

impl<M: Exported> Drop for Driver<M> {
    fn drop(&mut self) {
        // SAFETY: the instance is live and freed once, here.
        unsafe { api::free_instance::<M>(self.c) }
    }
}
