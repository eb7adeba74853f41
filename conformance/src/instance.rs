//! One live FMU instance, with one method per FMI 2.0 C function.

use crate::logger::{callbacks, LogSink, Message};
use crate::{fmi2CoSimulation, fmi2Component, fmi2Status, status_name, CallbackFunctions, Fmu, Status, OK, WARNING};
use std::ffi::{c_char, c_int, CStr, CString};

/// fmi2GetReal, fmi2GetInteger, fmi2GetBoolean: the same shape, element type `T`.
type GetFn<T> = unsafe extern "C" fn(fmi2Component, *const u32, usize, *mut T) -> Status;

/// Options of [`Instance::with`].
#[derive(Clone)]
pub struct InstantiateArgs {
    pub name: String,
    pub fmu_type: c_int,
    pub guid: Option<String>,
    pub resource_location: Option<String>,
    pub logging_on: bool,
    pub null_allocator: bool,
}

/// One live FMU instance. Freed when dropped (unless [`Instance::free`] was called).
pub struct Instance {
    pub fmu: &'static Fmu,
    pub c: fmi2Component,
    pub name: String,
    sink: Box<LogSink>,
    _callbacks: Box<CallbackFunctions>,
    freed: bool,
    /// Current communication point, as the master counts it (t = n·h).
    pub time: f64,
}

// SAFETY: an FMI instance may be used from any one thread at a time (the standard
// requires no thread affinity); `Instance` is not `Sync`, so it is used from one
// thread at a time.
unsafe impl Send for Instance {}

impl Instance {
    pub fn new(fmu: &'static Fmu, name: &str) -> Instance {
        Instance::with(
            fmu,
            InstantiateArgs {
                name: name.into(),
                fmu_type: fmi2CoSimulation,
                guid: None,
                resource_location: Some(format!("file://{}/resources", fmu.dir.display())),
                logging_on: false,
                null_allocator: false,
            },
        )
        .unwrap_or_else(|msgs| panic!("{}: fmi2Instantiate returned NULL: {msgs:?}", fmu.model_identifier))
    }

    /// fmi2Instantiate with the given arguments; `Err` holds the messages logged
    /// when it returned NULL.
    pub fn with(fmu: &'static Fmu, a: InstantiateArgs) -> Result<Instance, Vec<Message>> {
        let sink = Box::<LogSink>::default();
        let mut cb = callbacks(&*sink);
        if a.null_allocator {
            cb.allocateMemory = None;
            cb.freeMemory = None;
        }
        let cb = Box::new(cb);
        let name = CString::new(a.name.clone()).unwrap();
        let guid = CString::new(a.guid.clone().unwrap_or_else(|| fmu.guid.clone())).unwrap();
        let res = a.resource_location.as_ref().map(|r| CString::new(r.clone()).unwrap());
        // SAFETY: valid NUL-terminated strings (or NULL for the resource location),
        // and callbacks that outlive the instance (boxed in it).
        let c = unsafe {
            (fmu.f.instantiate)(
                name.as_ptr(),
                a.fmu_type,
                guid.as_ptr(),
                res.as_ref().map_or(std::ptr::null(), |r| r.as_ptr()),
                &*cb,
                0,
                a.logging_on as c_int,
            )
        };
        if c.is_null() {
            let msgs = sink.messages.lock().unwrap().clone();
            return Err(msgs);
        }
        Ok(Instance { fmu, c, name: a.name, sink, _callbacks: cb, freed: false, time: 0.0 })
    }

    /// Every message logged so far. Asserts the shell's "%s" calling convention,
    /// which [`record_message`] relies on.
    pub fn messages(&self) -> Vec<Message> {
        let m = self.sink.messages.lock().unwrap().clone();
        for x in &m {
            assert_eq!(
                x.format, "%s",
                "the FMU logged with format {:?}: the harness reads one string argument",
                x.format
            );
            assert_eq!(x.instance, self.name, "the message names instance {:?}, not {:?}", x.instance, self.name);
        }
        m
    }

    /// The last message, if any, checked as [`Instance::messages`] checks all.
    pub fn last_message(&self) -> Option<Message> {
        let m = self.sink.messages.lock().unwrap().last().cloned()?;
        assert_eq!(m.format, "%s", "the FMU logged with format {:?}: the harness reads one string argument", m.format);
        assert_eq!(m.instance, self.name, "the message names instance {:?}, not {:?}", m.instance, self.name);
        Some(m)
    }

    /// The text of the last message ("" if none).
    pub fn last(&self) -> String {
        self.last_message().map(|m| m.text).unwrap_or_default()
    }

    pub fn clear_messages(&self) {
        self.sink.messages.lock().unwrap().clear();
    }

    pub fn message_count(&self) -> usize {
        self.sink.messages.lock().unwrap().len()
    }

    pub fn free(mut self) {
        self.free_now();
    }

    fn free_now(&mut self) {
        if !self.freed {
            // SAFETY: a live instance, freed once.
            unsafe { (self.fmu.f.free_instance)(self.c) };
            self.freed = true;
        }
    }

    // --- One method per C function -------------------------------------------------

    pub fn set_debug_logging(&self, on: bool, categories: &[&str]) -> Status {
        let cs: Vec<CString> = categories.iter().map(|c| CString::new(*c).unwrap()).collect();
        let ptrs: Vec<*const c_char> = cs.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: `ptrs` holds `len` valid strings (NULL array when empty).
        unsafe {
            (self.fmu.f.set_debug_logging)(
                self.c,
                on as c_int,
                ptrs.len(),
                if ptrs.is_empty() { std::ptr::null() } else { ptrs.as_ptr() },
            )
        }
    }

    pub fn setup_experiment(&self, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> Status {
        // SAFETY: a live instance; plain values.
        unsafe {
            (self.fmu.f.setup_experiment)(
                self.c,
                tolerance.is_some() as c_int,
                tolerance.unwrap_or(0.0),
                start,
                stop.is_some() as c_int,
                stop.unwrap_or(0.0),
            )
        }
    }

    pub fn enter_initialization_mode(&self) -> Status {
        // SAFETY: a live instance.
        unsafe { (self.fmu.f.enter_initialization_mode)(self.c) }
    }

    pub fn exit_initialization_mode(&self) -> Status {
        // SAFETY: a live instance.
        unsafe { (self.fmu.f.exit_initialization_mode)(self.c) }
    }

    pub fn terminate(&self) -> Status {
        // SAFETY: a live instance.
        unsafe { (self.fmu.f.terminate)(self.c) }
    }

    pub fn reset(&mut self) -> Status {
        self.time = 0.0;
        // SAFETY: a live instance.
        unsafe { (self.fmu.f.reset)(self.c) }
    }

    pub fn cancel_step(&self) -> Status {
        // SAFETY: a live instance.
        unsafe { (self.fmu.f.cancel_step)(self.c) }
    }

    /// One fmi2Get* call for `vrs`, into values pre-set to `fill` (a sentinel, so a
    /// value the FMU did not write is seen).
    fn get_n<T: Copy>(&self, f: GetFn<T>, vrs: &[u32], fill: T) -> (Status, Vec<T>) {
        let mut out = vec![fill; vrs.len()];
        // SAFETY: `f` is this FMU's fmi2Get* of element type T; `vrs` and `out` have
        // `len` elements.
        let s = unsafe { f(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        (s, out)
    }

    pub fn get_reals(&self, vrs: &[u32]) -> (Status, Vec<f64>) {
        self.get_n(self.fmu.f.get_real, vrs, f64::from_bits(0x7ff8_dead_beef_0000))
    }

    pub fn get_real(&self, vr: u32) -> (Status, f64) {
        let (s, v) = self.get_reals(&[vr]);
        (s, v[0])
    }

    pub fn get_integers(&self, vrs: &[u32]) -> (Status, Vec<i32>) {
        self.get_n(self.fmu.f.get_integer, vrs, i32::MIN + 7)
    }

    pub fn get_booleans(&self, vrs: &[u32]) -> (Status, Vec<i32>) {
        self.get_n(self.fmu.f.get_boolean, vrs, -7)
    }

    /// fmi2GetString; the strings are copied before the next call can invalidate them.
    pub fn get_strings(&self, vrs: &[u32]) -> (Status, Vec<Option<String>>) {
        let mut out = vec![std::ptr::null::<c_char>(); vrs.len()];
        // SAFETY: `vrs` and `out` have `len` elements.
        let s = unsafe { (self.fmu.f.get_string)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        let strings = out
            .iter()
            .map(|&p| {
                // SAFETY: on success the FMU wrote NUL-terminated strings valid until
                // its next call; on failure the pointers are still NULL.
                (!p.is_null()).then(|| unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
            })
            .collect();
        (s, strings)
    }

    pub fn set_reals(&self, vrs: &[u32], xs: &[f64]) -> Status {
        assert_eq!(vrs.len(), xs.len());
        // SAFETY: both arrays have `len` elements.
        unsafe { (self.fmu.f.set_real)(self.c, vrs.as_ptr(), vrs.len(), xs.as_ptr()) }
    }

    pub fn set_real(&self, vr: u32, x: f64) -> Status {
        self.set_reals(&[vr], &[x])
    }

    pub fn set_integers(&self, vrs: &[u32], xs: &[i32]) -> Status {
        assert_eq!(vrs.len(), xs.len());
        // SAFETY: both arrays have `len` elements.
        unsafe { (self.fmu.f.set_integer)(self.c, vrs.as_ptr(), vrs.len(), xs.as_ptr()) }
    }

    pub fn set_integer(&self, vr: u32, x: i32) -> Status {
        self.set_integers(&[vr], &[x])
    }

    pub fn set_booleans(&self, vrs: &[u32], xs: &[i32]) -> Status {
        assert_eq!(vrs.len(), xs.len());
        // SAFETY: both arrays have `len` elements.
        unsafe { (self.fmu.f.set_boolean)(self.c, vrs.as_ptr(), vrs.len(), xs.as_ptr()) }
    }

    pub fn set_strings(&self, vrs: &[u32], xs: &[&str]) -> Status {
        assert_eq!(vrs.len(), xs.len());
        let cs: Vec<CString> = xs.iter().map(|s| CString::new(*s).unwrap()).collect();
        let ptrs: Vec<*const c_char> = cs.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: both arrays have `len` elements; the strings are NUL-terminated.
        unsafe { (self.fmu.f.set_string)(self.c, vrs.as_ptr(), vrs.len(), ptrs.as_ptr()) }
    }

    pub fn do_step(&self, t: f64, h: f64) -> Status {
        // SAFETY: a live instance; plain values.
        unsafe { (self.fmu.f.do_step)(self.c, t, h, 1) }
    }

    /// One step from the master's clock, advancing it when the step succeeds.
    pub fn step(&mut self, h: f64) -> Status {
        let s = self.do_step(self.time, h);
        if s <= WARNING {
            self.time += h;
        }
        s
    }

    pub fn get_directional_derivative(&self, unknown: &[u32], known: &[u32]) -> Status {
        let dv_known = vec![1.0; known.len()];
        let mut dv_unknown = vec![0.0; unknown.len()];
        // SAFETY: each array has the length passed with it.
        unsafe {
            (self.fmu.f.get_directional_derivative)(
                self.c,
                unknown.as_ptr(),
                unknown.len(),
                known.as_ptr(),
                known.len(),
                dv_known.as_ptr(),
                dv_unknown.as_mut_ptr(),
            )
        }
    }

    pub fn set_real_input_derivatives(&self, vrs: &[u32]) -> Status {
        let order = vec![1; vrs.len()];
        let value = vec![0.0; vrs.len()];
        // SAFETY: each array has `len` elements.
        unsafe {
            (self.fmu.f.set_real_input_derivatives)(self.c, vrs.as_ptr(), vrs.len(), order.as_ptr(), value.as_ptr())
        }
    }

    pub fn get_real_output_derivatives(&self, vrs: &[u32]) -> Status {
        let order = vec![1; vrs.len()];
        let mut value = vec![0.0; vrs.len()];
        // SAFETY: each array has `len` elements.
        unsafe {
            (self.fmu.f.get_real_output_derivatives)(
                self.c,
                vrs.as_ptr(),
                vrs.len(),
                order.as_ptr(),
                value.as_mut_ptr(),
            )
        }
    }

    pub fn get_status(&self, kind: c_int) -> (Status, Status) {
        let mut v = fmi2Status(-1);
        // SAFETY: a writable status.
        let s = unsafe { (self.fmu.f.get_status)(self.c, kind, &mut v) };
        (s, v)
    }

    pub fn get_real_status(&self, kind: c_int) -> (Status, f64) {
        let mut v = f64::NAN;
        // SAFETY: a writable real.
        let s = unsafe { (self.fmu.f.get_real_status)(self.c, kind, &mut v) };
        (s, v)
    }

    pub fn get_integer_status(&self, kind: c_int) -> (Status, i32) {
        let mut v = -1;
        // SAFETY: a writable integer.
        let s = unsafe { (self.fmu.f.get_integer_status)(self.c, kind, &mut v) };
        (s, v)
    }

    pub fn get_boolean_status(&self, kind: c_int) -> (Status, i32) {
        let mut v = -1;
        // SAFETY: a writable boolean.
        let s = unsafe { (self.fmu.f.get_boolean_status)(self.c, kind, &mut v) };
        (s, v)
    }

    pub fn get_string_status(&self, kind: c_int) -> (Status, Option<String>) {
        let mut v: *const c_char = std::ptr::null();
        // SAFETY: a writable string pointer.
        let s = unsafe { (self.fmu.f.get_string_status)(self.c, kind, &mut v) };
        // SAFETY: NULL or a NUL-terminated string the FMU wrote.
        (s, (!v.is_null()).then(|| unsafe { CStr::from_ptr(v) }.to_string_lossy().into_owned()))
    }

    // --- Convenience ---------------------------------------------------------------

    /// setupExperiment(start 0, stop `stop`) → enter → exit initialization mode.
    pub fn init(&mut self, stop: Option<f64>) {
        self.init_with(stop, |_| {});
    }

    /// As [`Instance::init`], with `set` run in initialization mode.
    pub fn init_with(&mut self, stop: Option<f64>, set: impl FnOnce(&Instance)) {
        assert_eq!(self.setup_experiment(None, 0.0, stop), OK, "{}", self.last());
        assert_eq!(self.enter_initialization_mode(), OK, "{}", self.last());
        set(self);
        assert_eq!(self.exit_initialization_mode(), OK, "{}", self.last());
        self.time = 0.0;
    }

    /// Every Real variable's value, as bits (for bit-identity checks).
    pub fn real_bits(&self) -> Vec<u64> {
        let (s, v) = self.get_reals(&self.fmu.real_vrs());
        assert!(s <= WARNING, "fmi2GetReal: {} ({})", status_name(s), self.last());
        v.iter().map(|x| x.to_bits()).collect()
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        self.free_now();
    }
}
