//! The built FMU library, loaded and exercised through its C ABI.
//!
//! All of packaging's `unsafe` code is here: it calls the FMU's exported
//! functions exactly as an FMI master would, to check what was built before it is
//! shipped (the exported symbols, the XML it carries, and that every value
//! reference answers).

use fmi_raw::fmi2::{
    fmi2CallbackFunctions, fmi2CoSimulation, fmi2Component, fmi2ComponentEnvironment, fmi2Status, fmi2String,
    Functions, Library,
};
use model_description::xml::{ParsedDescription, ScalarVariable};
use std::ffi::{c_char, c_void, CStr, CString};
use std::path::Path;

/// Every function an FMI 2.0 co-simulation FMU must export (FMI 2.0 §2.1, §4.2),
/// including the ones it may implement as "not supported": the importer's table.
pub const REQUIRED_FUNCTIONS: &[&str] = fmi_raw::fmi2::FUNCTION_NAMES;

/// The project's own export: `const char *fmi2shell_model_description_xml(void)`,
/// the complete modelDescription.xml, NUL-terminated and static.
pub const XML_SYMBOL: &str = "fmi2shell_model_description_xml";

const OK: fmi2Status = fmi2Status::fmi2OK;

extern "C" {
    /// In `logger.c`: formats the message and prints it to stderr.
    fn packaging_logger(
        env: fmi2ComponentEnvironment,
        instance: fmi2String,
        status: fmi2Status,
        category: fmi2String,
        message: fmi2String,
        ...
    );
    /// In `logger.c`: prints nothing, counts the messages in the `i32` at `env`.
    fn packaging_logger_count(
        env: fmi2ComponentEnvironment,
        instance: fmi2String,
        status: fmi2Status,
        category: fmi2String,
        message: fmi2String,
        ...
    );
    fn calloc(n: usize, size: usize) -> *mut c_void;
    fn free(p: *mut c_void);
}

/// A loaded FMU shared library, every FMI 2.0 function resolved.
pub struct FmuLibrary {
    lib: Library,
}

impl FmuLibrary {
    /// Loads the library at `path`; an error names the file, or every required
    /// FMI function it does not export.
    pub fn load(path: &Path) -> Result<Self, String> {
        // SAFETY: loading runs the library's initialisers, and its fmi2 symbols are
        // taken to have the standard's signatures. These are our own FMU crates,
        // built from this workspace moments ago through the shell's export macro.
        let lib = unsafe { Library::load(path) }.map_err(|e| e.to_string())?;
        Ok(FmuLibrary { lib })
    }

    /// The modelDescription.xml the library carries ([`XML_SYMBOL`]).
    pub fn model_description_xml(&self) -> Result<String, String> {
        let path = self.lib.path().display();
        // SAFETY: the shell exports this symbol with this signature; the pointer is
        // called here, while `self.lib` is loaded.
        let f = unsafe { self.lib.symbol::<unsafe extern "C" fn() -> *const c_char>(XML_SYMBOL) }?;
        // SAFETY: takes nothing; returns a static NUL-terminated string or null.
        let p = unsafe { f() };
        if p.is_null() {
            return Err(format!("{path}: {XML_SYMBOL}() returned NULL"));
        }
        // SAFETY: non-null, NUL-terminated and static (it lives as long as the library).
        let s = unsafe { CStr::from_ptr(p) };
        s.to_str().map(str::to_owned).map_err(|e| format!("{path}: the XML is not UTF-8: {e}"))
    }

    /// Runs one instance as a master would: instantiate (and check that a wrong GUID
    /// is refused), set up, enter and exit initialization mode, one `fmi2DoStep` of
    /// the default step size, terminate. At each stage every variable is read with
    /// the fmi2Get function of its type, one at a time, and must answer fmi2OK; in
    /// initialization mode the inputs, parameters and `initial="exact"` variables
    /// must read back their XML start values (reals bit for bit).
    ///
    /// Returns the number of values read, or every problem found.
    pub fn probe(&self, md: &ParsedDescription) -> Result<usize, Vec<String>> {
        let mut p = Probe { api: &self.lib.f, problems: Vec::new(), reads: 0 };
        p.run(md);
        if p.problems.is_empty() {
            Ok(p.reads)
        } else {
            Err(p.problems)
        }
    }
}

/// One value as read through the FMI functions.
#[derive(Debug, PartialEq)]
enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

struct Probe<'a> {
    api: &'a Functions,
    problems: Vec<String>,
    reads: usize,
}

/// Static C strings for the calls.
fn cstr(s: &str) -> CString {
    CString::new(s.replace('\0', " ")).unwrap_or_default()
}

impl Probe<'_> {
    fn status(&mut self, call: &str, s: fmi2Status) -> bool {
        if s != OK {
            self.problems.push(format!("{call} returned status {}, expected fmi2OK (0)", s.0));
        }
        s == OK
    }

    fn run(&mut self, md: &ParsedDescription) {
        let api = self.api;
        // SAFETY: both return static NUL-terminated strings (FMI 2.0 §2.1.4).
        let (platform, version) =
            unsafe { (CStr::from_ptr((api.get_types_platform)()), CStr::from_ptr((api.get_version)())) };
        if platform.to_bytes() != b"default" || version.to_bytes() != b"2.0" {
            self.problems.push(format!(
                "fmi2GetTypesPlatform/fmi2GetVersion = {platform:?}/{version:?}, expected \"default\"/\"2.0\""
            ));
        }
        let callbacks = fmi2CallbackFunctions {
            logger: Some(packaging_logger),
            allocateMemory: Some(calloc),
            freeMemory: Some(free),
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        };
        let name = cstr(md.model_identifier().unwrap_or("fmu"));
        let resources = cstr(&format!("file://{}/", std::env::temp_dir().display()));
        let instantiate = |guid: &CString, callbacks: &fmi2CallbackFunctions| {
            // SAFETY: all pointers are valid NUL-terminated strings or the callbacks
            // struct, and outlive the instance (they live until `run` returns, after
            // fmi2FreeInstance).
            unsafe {
                (api.instantiate)(name.as_ptr(), fmi2CoSimulation, guid.as_ptr(), resources.as_ptr(), callbacks, 0, 0)
            }
        };

        // A wrong GUID must be refused. The FMU's error message is expected, so
        // it is counted rather than printed, and the probe reports in one line.
        let mut refusals: i32 = 0;
        let quiet = fmi2CallbackFunctions {
            logger: Some(packaging_logger_count),
            componentEnvironment: (&mut refusals as *mut i32).cast(),
            ..callbacks
        };
        let wrong = instantiate(&cstr("{00000000-0000-0000-0000-000000000000}"), &quiet);
        if wrong.is_null() {
            eprintln!("    wrong-GUID probe passed: fmi2Instantiate refused it ({refusals} message(s) logged)");
        } else {
            self.problems.push("fmi2Instantiate accepted a wrong GUID".into());
            // SAFETY: a live instance from fmi2Instantiate, freed once.
            unsafe { (api.free_instance)(wrong) };
        }
        let c = instantiate(&cstr(&md.guid), &callbacks);
        if c.is_null() {
            self.problems.push(format!("fmi2Instantiate returned NULL for the XML's own GUID {}", md.guid));
            return;
        }
        let e = md.default_experiment.clone();
        let start = e.as_ref().and_then(|e| e.start_time).unwrap_or(0.0);
        let stop = e.as_ref().and_then(|e| e.stop_time);
        let step = e.as_ref().and_then(|e| e.step_size).unwrap_or(1e-3);
        // SAFETY: `c` is a live instance of this library (non-null, checked above),
        // used from this thread only; the rest are plain values.
        let s = unsafe { (api.setup_experiment)(c, 0, 0.0, start, stop.is_some() as i32, stop.unwrap_or(0.0)) };
        if self.status("fmi2SetupExperiment", s) {
            // SAFETY: `c` is the live instance; it is the only argument.
            let s = unsafe { (api.enter_initialization_mode)(c) };
            if self.status("fmi2EnterInitializationMode", s) {
                self.read_all(c, md, "initialization mode", true);
                // SAFETY: `c` is the live instance; it is the only argument.
                let s = unsafe { (api.exit_initialization_mode)(c) };
                if self.status("fmi2ExitInitializationMode", s) {
                    self.read_all(c, md, "after initialization", false);
                    // SAFETY: `c` is the live instance; the rest are plain values.
                    let s = unsafe { (api.do_step)(c, start, step, 1) };
                    if self.status(&format!("fmi2DoStep(t = {start}, h = {step})"), s) {
                        self.read_all(c, md, "after one step", false);
                    }
                }
            }
            // SAFETY: `c` is the live instance; it is the only argument.
            let s = unsafe { (api.terminate)(c) };
            self.status("fmi2Terminate", s);
        }
        // SAFETY: `c` is the live instance, freed once here and not used afterwards.
        unsafe { (api.free_instance)(c) };
    }

    /// Reads every variable; in initialization mode also compares with the start values.
    fn read_all(&mut self, c: fmi2Component, md: &ParsedDescription, stage: &str, check_starts: bool) {
        for v in &md.model_variables.variables {
            let Some(got) = self.read(c, v, stage) else { continue };
            self.reads += 1;
            if !check_starts || !has_fixed_start(v) {
                continue;
            }
            let want = start_value(v);
            let same = match (&got, &want) {
                (Value::Real(a), Some(Value::Real(b))) => a.to_bits() == b.to_bits(),
                (a, Some(b)) => a == b,
                (_, None) => true,
            };
            if !same {
                self.problems.push(format!("{}: reads {got:?} in {stage}, but the XML start is {want:?}", v.name));
            }
        }
    }

    fn read(&mut self, c: fmi2Component, v: &ScalarVariable, stage: &str) -> Option<Value> {
        let api = self.api;
        let vr = v.value_reference;
        let (s, value, call) = if v.real.is_some() {
            let mut x = 0.0;
            // SAFETY: `c` is live; one value reference in, one f64 out.
            let s = unsafe { (api.get_real)(c, &vr, 1, &mut x) };
            (s, Value::Real(x), "fmi2GetReal")
        } else if v.integer.is_some() || v.enumeration.is_some() {
            let mut x = 0;
            // SAFETY: `c` is live; one value reference in, one fmi2Integer out.
            let s = unsafe { (api.get_integer)(c, &vr, 1, &mut x) };
            (s, Value::Integer(x), "fmi2GetInteger")
        } else if v.boolean.is_some() {
            let mut x = 0;
            // SAFETY: `c` is live; one value reference in, one fmi2Boolean (int) out.
            let s = unsafe { (api.get_boolean)(c, &vr, 1, &mut x) };
            (s, Value::Boolean(x != 0), "fmi2GetBoolean")
        } else if v.string.is_some() {
            let mut p: *const c_char = std::ptr::null();
            // SAFETY: `c` is live; one value reference in, one string pointer out.
            let s = unsafe { (api.get_string)(c, &vr, 1, &mut p) };
            let text = if p.is_null() {
                None
            } else {
                // SAFETY: the FMU returns a NUL-terminated string valid until its next
                // call; it is copied at once.
                Some(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
            };
            if s == OK && text.is_none() {
                self.problems.push(format!("{}: fmi2GetString gave a NULL string in {stage}", v.name));
                return None;
            }
            (s, Value::String(text.unwrap_or_default()), "fmi2GetString")
        } else {
            self.problems.push(format!("{}: no type element in the XML", v.name));
            return None;
        };
        self.status(&format!("{call}({} = value reference {vr}) in {stage}", v.name), s).then_some(value)
    }
}

/// Inputs, parameters, constants and exact variables must start at their XML start value.
fn has_fixed_start(v: &ScalarVariable) -> bool {
    let c = v.causality.as_deref().unwrap_or("local");
    matches!(c, "input" | "parameter")
        || v.initial.as_deref() == Some("exact")
        || v.variability.as_deref() == Some("constant")
}

fn start_value(v: &ScalarVariable) -> Option<Value> {
    if let Some(r) = &v.real {
        r.start.map(Value::Real)
    } else if let Some(i) = &v.integer {
        i.start.map(Value::Integer)
    } else if let Some(e) = &v.enumeration {
        e.start.map(Value::Integer)
    } else if let Some(b) = &v.boolean {
        b.start.map(Value::Boolean)
    } else {
        v.string.as_ref().and_then(|s| s.start.clone()).map(Value::String)
    }
}
