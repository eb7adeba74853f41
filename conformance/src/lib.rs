//! Test harness: the packaged FMUs (`target/fmu/<id>.fmu`), unzipped and loaded,
//! driven through their exported C functions exactly as an FMI 2.0 master would.
//!
//! Nothing here knows the shell or the models: the function types are declared
//! from the standard's headers (`fmi2FunctionTypes.h`), the variables come from
//! the `modelDescription.xml` inside the archive. All `unsafe` code of the crate
//! is in this file.
//!
//! Call chain of a test: [`Fmu::plant`] / [`Fmu::controller`] / [`Fmu::specimen`] (unzip, dlopen,
//! parse the XML) → [`Instance::new`] (fmi2Instantiate with a logger that records
//! every message) → the methods of [`Instance`], one per C function, each
//! returning the raw status as an `i32` so that a status outside the enum is seen,
//! not undefined behaviour.

#![allow(non_camel_case_types, non_snake_case, non_upper_case_globals)]

#[cfg(not(all(target_arch = "x86_64", target_os = "linux")))]
compile_error!("the conformance harness reads the variadic fmi2 logger as a fixed-arity function, which is checked for x86-64 Linux (System V ABI) only");

use fmi_rs::model_description::fmi2::{Causality, ModelDescription, ScalarVariable, VariableType};
use std::ffi::{c_char, c_int, c_uint, c_void, CStr, CString};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

pub mod closed_loop;

// ---------------------------------------------------------------------------
// The C types of fmi2TypesPlatform.h / fmi2FunctionTypes.h
// ---------------------------------------------------------------------------

pub type fmi2Component = *mut c_void;
pub type fmi2FMUstate = *mut c_void;
pub type fmi2ValueReference = c_uint;
/// `fmi2Status` is a C enum; it is read as a plain `int` so that an out-of-range
/// value from a faulty FMU is observable instead of undefined behaviour.
pub type Status = c_int;

pub const OK: Status = 0;
pub const WARNING: Status = 1;
pub const DISCARD: Status = 2;
pub const ERROR: Status = 3;
pub const FATAL: Status = 4;
pub const PENDING: Status = 5;

pub const fmi2ModelExchange: c_int = 0;
pub const fmi2CoSimulation: c_int = 1;

pub const fmi2DoStepStatus: c_int = 0;
pub const fmi2PendingStatus: c_int = 1;
pub const fmi2LastSuccessfulTime: c_int = 2;
pub const fmi2Terminated: c_int = 3;

/// Name of a status, for messages.
pub fn status_name(s: Status) -> &'static str {
    match s {
        OK => "fmi2OK",
        WARNING => "fmi2Warning",
        DISCARD => "fmi2Discard",
        ERROR => "fmi2Error",
        FATAL => "fmi2Fatal",
        PENDING => "fmi2Pending",
        _ => "<not an fmi2Status>",
    }
}

/// The logger as this harness defines it: the six arguments the FMU passes.
///
/// In C, `fmi2CallbackLogger` is variadic: `(env, instanceName, status, category,
/// message, ...)`. The shell always calls it as `logger(env, name, status,
/// category, "%s", text)`, so exactly one variadic argument (a pointer) follows
/// the format. See [`record_message`] for why reading it with a fixed-arity
/// function is sound here.
pub type Logger = unsafe extern "C" fn(*mut c_void, *const c_char, Status, *const c_char, *const c_char, *const c_char);

/// `fmi2CallbackFunctions`, laid out as in fmi2FunctionTypes.h.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct CallbackFunctions {
    pub logger: Option<Logger>,
    pub allocateMemory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    pub freeMemory: Option<unsafe extern "C" fn(*mut c_void)>,
    pub stepFinished: Option<unsafe extern "C" fn(*mut c_void, Status)>,
    pub componentEnvironment: *mut c_void,
}

extern "C" {
    fn calloc(n: usize, size: usize) -> *mut c_void;
    fn free(p: *mut c_void);
}

type GetTypesPlatformT = unsafe extern "C" fn() -> *const c_char;
type GetVersionT = unsafe extern "C" fn() -> *const c_char;
type SetDebugLoggingT = unsafe extern "C" fn(fmi2Component, c_int, usize, *const *const c_char) -> Status;
type InstantiateT = unsafe extern "C" fn(
    *const c_char,
    c_int,
    *const c_char,
    *const c_char,
    *const CallbackFunctions,
    c_int,
    c_int,
) -> fmi2Component;
type FreeInstanceT = unsafe extern "C" fn(fmi2Component);
type SetupExperimentT = unsafe extern "C" fn(fmi2Component, c_int, f64, f64, c_int, f64) -> Status;
type SimpleT = unsafe extern "C" fn(fmi2Component) -> Status;
type GetRealT = unsafe extern "C" fn(fmi2Component, *const c_uint, usize, *mut f64) -> Status;
type GetIntegerT = unsafe extern "C" fn(fmi2Component, *const c_uint, usize, *mut c_int) -> Status;
type GetStringT = unsafe extern "C" fn(fmi2Component, *const c_uint, usize, *mut *const c_char) -> Status;
type SetRealT = unsafe extern "C" fn(fmi2Component, *const c_uint, usize, *const f64) -> Status;
type SetIntegerT = unsafe extern "C" fn(fmi2Component, *const c_uint, usize, *const c_int) -> Status;
type SetStringT = unsafe extern "C" fn(fmi2Component, *const c_uint, usize, *const *const c_char) -> Status;
type GetFMUstateT = unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> Status;
type SetFMUstateT = unsafe extern "C" fn(fmi2Component, fmi2FMUstate) -> Status;
type FreeFMUstateT = unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> Status;
type SerializedFMUstateSizeT = unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut usize) -> Status;
type SerializeFMUstateT = unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut c_char, usize) -> Status;
type DeSerializeFMUstateT = unsafe extern "C" fn(fmi2Component, *const c_char, usize, *mut fmi2FMUstate) -> Status;
type GetDirectionalDerivativeT =
    unsafe extern "C" fn(fmi2Component, *const c_uint, usize, *const c_uint, usize, *const f64, *mut f64) -> Status;
type SetRealInputDerivativesT =
    unsafe extern "C" fn(fmi2Component, *const c_uint, usize, *const c_int, *const f64) -> Status;
type GetRealOutputDerivativesT =
    unsafe extern "C" fn(fmi2Component, *const c_uint, usize, *const c_int, *mut f64) -> Status;
type DoStepT = unsafe extern "C" fn(fmi2Component, f64, f64, c_int) -> Status;
type GetStatusT = unsafe extern "C" fn(fmi2Component, c_int, *mut Status) -> Status;
type GetRealStatusT = unsafe extern "C" fn(fmi2Component, c_int, *mut f64) -> Status;
type GetIntegerStatusT = unsafe extern "C" fn(fmi2Component, c_int, *mut c_int) -> Status;
type GetStringStatusT = unsafe extern "C" fn(fmi2Component, c_int, *mut *const c_char) -> Status;

/// Every function of an FMI 2.0 co-simulation FMU, resolved from the library.
pub struct Functions {
    pub get_types_platform: GetTypesPlatformT,
    pub get_version: GetVersionT,
    pub set_debug_logging: SetDebugLoggingT,
    pub instantiate: InstantiateT,
    pub free_instance: FreeInstanceT,
    pub setup_experiment: SetupExperimentT,
    pub enter_initialization_mode: SimpleT,
    pub exit_initialization_mode: SimpleT,
    pub terminate: SimpleT,
    pub reset: SimpleT,
    pub get_real: GetRealT,
    pub get_integer: GetIntegerT,
    pub get_boolean: GetIntegerT,
    pub get_string: GetStringT,
    pub set_real: SetRealT,
    pub set_integer: SetIntegerT,
    pub set_boolean: SetIntegerT,
    pub set_string: SetStringT,
    pub get_fmu_state: GetFMUstateT,
    pub set_fmu_state: SetFMUstateT,
    pub free_fmu_state: FreeFMUstateT,
    pub serialized_fmu_state_size: SerializedFMUstateSizeT,
    pub serialize_fmu_state: SerializeFMUstateT,
    pub de_serialize_fmu_state: DeSerializeFMUstateT,
    pub get_directional_derivative: GetDirectionalDerivativeT,
    pub set_real_input_derivatives: SetRealInputDerivativesT,
    pub get_real_output_derivatives: GetRealOutputDerivativesT,
    pub do_step: DoStepT,
    pub cancel_step: SimpleT,
    pub get_status: GetStatusT,
    pub get_real_status: GetRealStatusT,
    pub get_integer_status: GetIntegerStatusT,
    pub get_boolean_status: GetIntegerStatusT,
    pub get_string_status: GetStringStatusT,
}

// ---------------------------------------------------------------------------
// The packaged FMU
// ---------------------------------------------------------------------------

/// A packaged FMU, unzipped and loaded once per test process.
pub struct Fmu {
    pub model_identifier: &'static str,
    /// The `.fmu` archive.
    pub archive: PathBuf,
    /// Where it was unzipped.
    pub dir: PathBuf,
    /// `modelDescription.xml` from the archive.
    pub xml: String,
    pub md: ModelDescription,
    pub guid: String,
    pub f: Functions,
    _lib: libloading::Library,
}

/// The workspace root (this crate sits directly in it).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("conformance/ has a parent").to_owned()
}

/// Cargo's target directory (`CARGO_TARGET_DIR`, else `<workspace>/target`).
pub fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from).unwrap_or_else(|| workspace_root().join("target"))
}

/// `target/fmu/<id>.fmu`. If it is missing, runs `cargo run --release -p
/// packaging` (the cargo that runs the tests, from `CARGO`) to build it.
pub fn packaged_fmu(model_identifier: &str) -> PathBuf {
    static BUILD: Mutex<()> = Mutex::new(());
    let _g = BUILD.lock().unwrap_or_else(|e| e.into_inner());
    let path = target_dir().join("fmu").join(format!("{model_identifier}.fmu"));
    if !path.exists() {
        let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
        eprintln!("conformance: {} is missing; running cargo run --release -p packaging", path.display());
        let status = std::process::Command::new(cargo)
            .current_dir(workspace_root())
            .args(["run", "--release", "-p", "packaging"])
            .status()
            .expect("cannot run cargo run --release -p packaging");
        assert!(status.success(), "cargo run --release -p packaging failed ({status})");
        assert!(path.exists(), "packaging ran but {} is still missing", path.display());
    }
    path
}

fn unzip(archive: &Path, model_identifier: &str) -> PathBuf {
    let bytes = std::fs::read(archive).unwrap_or_else(|e| panic!("{}: {e}", archive.display()));
    // One directory per archive content, so reruns reuse it and concurrent test
    // processes never see a half-written library.
    let hash = crc32fast::hash(&bytes);
    let base = target_dir().join("conformance-unpacked");
    let dir = base.join(format!("{model_identifier}-{hash:08x}-{}", bytes.len()));
    if dir.join("modelDescription.xml").exists() {
        return dir;
    }
    let tmp = base.join(format!("{model_identifier}-{hash:08x}.tmp{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(&tmp).unwrap();
    let mut zip = zip::ZipArchive::new(std::io::Cursor::new(bytes)).expect("the .fmu is a zip archive");
    zip.extract(&tmp).expect("the .fmu unzips");
    if std::fs::rename(&tmp, &dir).is_err() {
        // Another process won the race; its copy is identical.
        let _ = std::fs::remove_dir_all(&tmp);
    }
    dir
}

macro_rules! sym {
    ($lib:expr, $name:literal) => {{
        // SAFETY: the symbol is the FMI function of that name, whose C signature
        // (fmi2FunctionTypes.h) is what the field's type declares; the Library is
        // kept alive in the same `Fmu` as the pointer.
        let s = unsafe { $lib.get(concat!($name, "\0").as_bytes()) }
            .unwrap_or_else(|e| panic!("the FMU does not export {}: {e}", $name));
        *s
    }};
}

impl Fmu {
    fn load(model_identifier: &'static str) -> Fmu {
        let archive = packaged_fmu(model_identifier);
        let dir = unzip(&archive, model_identifier);
        let xml =
            std::fs::read_to_string(dir.join("modelDescription.xml")).expect("modelDescription.xml in the archive");
        let md = ModelDescription::from_string(&xml)
            .unwrap_or_else(|e| panic!("{model_identifier}: the XML does not parse: {e:?}"));
        let so = dir.join("binaries").join("linux64").join(format!("{model_identifier}.so"));
        // SAFETY: loading runs the library's initialisers; it is the FMU under
        // test, built from this workspace, with no initialisers beyond Rust's.
        let lib =
            unsafe { libloading::Library::new(&so) }.unwrap_or_else(|e| panic!("cannot load {}: {e}", so.display()));
        let f = Functions {
            get_types_platform: sym!(lib, "fmi2GetTypesPlatform"),
            get_version: sym!(lib, "fmi2GetVersion"),
            set_debug_logging: sym!(lib, "fmi2SetDebugLogging"),
            instantiate: sym!(lib, "fmi2Instantiate"),
            free_instance: sym!(lib, "fmi2FreeInstance"),
            setup_experiment: sym!(lib, "fmi2SetupExperiment"),
            enter_initialization_mode: sym!(lib, "fmi2EnterInitializationMode"),
            exit_initialization_mode: sym!(lib, "fmi2ExitInitializationMode"),
            terminate: sym!(lib, "fmi2Terminate"),
            reset: sym!(lib, "fmi2Reset"),
            get_real: sym!(lib, "fmi2GetReal"),
            get_integer: sym!(lib, "fmi2GetInteger"),
            get_boolean: sym!(lib, "fmi2GetBoolean"),
            get_string: sym!(lib, "fmi2GetString"),
            set_real: sym!(lib, "fmi2SetReal"),
            set_integer: sym!(lib, "fmi2SetInteger"),
            set_boolean: sym!(lib, "fmi2SetBoolean"),
            set_string: sym!(lib, "fmi2SetString"),
            get_fmu_state: sym!(lib, "fmi2GetFMUstate"),
            set_fmu_state: sym!(lib, "fmi2SetFMUstate"),
            free_fmu_state: sym!(lib, "fmi2FreeFMUstate"),
            serialized_fmu_state_size: sym!(lib, "fmi2SerializedFMUstateSize"),
            serialize_fmu_state: sym!(lib, "fmi2SerializeFMUstate"),
            de_serialize_fmu_state: sym!(lib, "fmi2DeSerializeFMUstate"),
            get_directional_derivative: sym!(lib, "fmi2GetDirectionalDerivative"),
            set_real_input_derivatives: sym!(lib, "fmi2SetRealInputDerivatives"),
            get_real_output_derivatives: sym!(lib, "fmi2GetRealOutputDerivatives"),
            do_step: sym!(lib, "fmi2DoStep"),
            cancel_step: sym!(lib, "fmi2CancelStep"),
            get_status: sym!(lib, "fmi2GetStatus"),
            get_real_status: sym!(lib, "fmi2GetRealStatus"),
            get_integer_status: sym!(lib, "fmi2GetIntegerStatus"),
            get_boolean_status: sym!(lib, "fmi2GetBooleanStatus"),
            get_string_status: sym!(lib, "fmi2GetStringStatus"),
        };
        let guid = md.guid.clone();
        Fmu { model_identifier, archive, dir, xml, md, guid, f, _lib: lib }
    }

    /// ShakingTable.fmu, loaded once.
    pub fn plant() -> &'static Fmu {
        static F: OnceLock<Fmu> = OnceLock::new();
        F.get_or_init(|| Fmu::load("ShakingTable"))
    }

    /// DobController.fmu, loaded once.
    pub fn controller() -> &'static Fmu {
        static F: OnceLock<Fmu> = OnceLock::new();
        F.get_or_init(|| Fmu::load("DobController"))
    }

    /// Specimen.fmu, loaded once.
    pub fn specimen() -> &'static Fmu {
        static F: OnceLock<Fmu> = OnceLock::new();
        F.get_or_init(|| Fmu::load("Specimen"))
    }

    /// The plant and the controller (the closed-loop pair).
    pub fn both() -> [&'static Fmu; 2] {
        [Fmu::plant(), Fmu::controller()]
    }

    /// Every packaged FMU: what each conformance test that iterates the FMUs covers.
    pub fn all() -> [&'static Fmu; 3] {
        [Fmu::plant(), Fmu::controller(), Fmu::specimen()]
    }

    /// Another FMU than this one (the next in [`Fmu::all`]), for the wrong-FMU cases.
    pub fn other(&self) -> &'static Fmu {
        let all = Fmu::all();
        let k = all.iter().position(|f| f.model_identifier == self.model_identifier).expect("an FMU of Fmu::all()");
        all[(k + 1) % all.len()]
    }

    pub fn var(&self, name: &str) -> &ScalarVariable {
        self.md.variable_by_name(name).unwrap_or_else(|_| panic!("{}: no variable {name}", self.model_identifier))
    }

    pub fn vr(&self, name: &str) -> u32 {
        self.var(name).valueReference
    }

    pub fn variables(&self) -> impl Iterator<Item = &ScalarVariable> {
        self.md.modelVariables.iter()
    }

    /// A value reference no variable has.
    pub fn unused_vr(&self) -> u32 {
        let used: std::collections::BTreeSet<u32> = self.variables().map(|v| v.valueReference).collect();
        (0..).find(|vr| !used.contains(vr)).unwrap()
    }

    /// The items of an enumeration type, as (value, name). Read from the XML
    /// itself: fmi-rs 0.3.4 keeps only the first SimpleType of TypeDefinitions.
    pub fn enumeration_items(&self, type_name: &str) -> Vec<(i32, String)> {
        let doc = roxmltree::Document::parse(&self.xml).expect("the archive's XML parses");
        doc.descendants()
            .find(|n| n.has_tag_name("SimpleType") && n.attribute("name") == Some(type_name))
            .map(|t| {
                t.descendants()
                    .filter(|n| n.has_tag_name("Item"))
                    .map(|i| {
                        let value =
                            i.attribute("value").and_then(|v| v.parse().ok()).expect("an Item has an integer value");
                        (value, i.attribute("name").unwrap_or_default().to_owned())
                    })
                    .collect()
            })
            .unwrap_or_else(|| panic!("{}: no enumeration type {type_name}", self.model_identifier))
    }

    /// The outputs, as value references, in XML order.
    pub fn output_vrs(&self) -> Vec<u32> {
        self.variables().filter(|v| v.causality == Causality::Output && is_real(v)).map(|v| v.valueReference).collect()
    }

    /// Every Real variable, as value references, in XML order.
    pub fn real_vrs(&self) -> Vec<u32> {
        self.variables().filter(|v| is_real(v)).map(|v| v.valueReference).collect()
    }

    pub fn types_platform(&self) -> String {
        // SAFETY: fmi2GetTypesPlatform takes nothing and returns a static string.
        unsafe { CStr::from_ptr((self.f.get_types_platform)()) }.to_string_lossy().into_owned()
    }

    pub fn version(&self) -> String {
        // SAFETY: fmi2GetVersion takes nothing and returns a static string.
        unsafe { CStr::from_ptr((self.f.get_version)()) }.to_string_lossy().into_owned()
    }

    /// A second, different value of each start value a "variant" run uses, so
    /// that parallel runs differ (see the isolation test).
    pub fn start_real(&self, name: &str) -> f64 {
        match &self.var(name).variableType {
            VariableType::Real { start: Some(s), .. } => s.parse().unwrap(),
            _ => panic!("{name} has no Real start value"),
        }
    }
}

pub fn is_real(v: &ScalarVariable) -> bool {
    matches!(v.variableType, VariableType::Real { .. })
}

// ---------------------------------------------------------------------------
// The logger
// ---------------------------------------------------------------------------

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
        logger: Some(record_message),
        allocateMemory: Some(calloc),
        freeMemory: Some(free),
        stepFinished: None,
        componentEnvironment: sink as *mut c_void,
    }
}

// ---------------------------------------------------------------------------
// One instance
// ---------------------------------------------------------------------------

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

    pub fn get_reals(&self, vrs: &[u32]) -> (Status, Vec<f64>) {
        let mut out = vec![f64::from_bits(0x7ff8_dead_beef_0000); vrs.len()];
        // SAFETY: `vrs` and `out` have `len` elements.
        let s = unsafe { (self.fmu.f.get_real)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        (s, out)
    }

    pub fn get_real(&self, vr: u32) -> (Status, f64) {
        let (s, v) = self.get_reals(&[vr]);
        (s, v[0])
    }

    pub fn get_integers(&self, vrs: &[u32]) -> (Status, Vec<i32>) {
        let mut out = vec![i32::MIN + 7; vrs.len()];
        // SAFETY: `vrs` and `out` have `len` elements.
        let s = unsafe { (self.fmu.f.get_integer)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        (s, out)
    }

    pub fn get_booleans(&self, vrs: &[u32]) -> (Status, Vec<i32>) {
        let mut out = vec![-7; vrs.len()];
        // SAFETY: `vrs` and `out` have `len` elements.
        let s = unsafe { (self.fmu.f.get_boolean)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        (s, out)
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

    /// fmi2Get/SetXXX with raw pointers (NULL arrays, mismatched counts).
    ///
    /// # Safety
    /// Non-null pointers must point to `nvr` elements of the function's type.
    pub unsafe fn get_real_raw(&self, vr: *const u32, nvr: usize, value: *mut f64) -> Status {
        // SAFETY: forwarded contract.
        unsafe { (self.fmu.f.get_real)(self.c, vr, nvr, value) }
    }

    /// # Safety
    /// As [`Instance::get_real_raw`].
    pub unsafe fn set_real_raw(&self, vr: *const u32, nvr: usize, value: *const f64) -> Status {
        // SAFETY: forwarded contract.
        unsafe { (self.fmu.f.set_real)(self.c, vr, nvr, value) }
    }

    /// # Safety
    /// As [`Instance::get_real_raw`].
    pub unsafe fn get_integer_raw(&self, vr: *const u32, nvr: usize, value: *mut i32) -> Status {
        // SAFETY: forwarded contract.
        unsafe { (self.fmu.f.get_integer)(self.c, vr, nvr, value) }
    }

    /// # Safety
    /// As [`Instance::get_real_raw`].
    pub unsafe fn set_integer_raw(&self, vr: *const u32, nvr: usize, value: *const i32) -> Status {
        // SAFETY: forwarded contract.
        unsafe { (self.fmu.f.set_integer)(self.c, vr, nvr, value) }
    }

    /// # Safety
    /// As [`Instance::get_real_raw`].
    pub unsafe fn get_boolean_raw(&self, vr: *const u32, nvr: usize, value: *mut i32) -> Status {
        // SAFETY: forwarded contract.
        unsafe { (self.fmu.f.get_boolean)(self.c, vr, nvr, value) }
    }

    /// # Safety
    /// As [`Instance::get_real_raw`].
    pub unsafe fn set_boolean_raw(&self, vr: *const u32, nvr: usize, value: *const i32) -> Status {
        // SAFETY: forwarded contract.
        unsafe { (self.fmu.f.set_boolean)(self.c, vr, nvr, value) }
    }

    /// # Safety
    /// As [`Instance::get_real_raw`].
    pub unsafe fn get_string_raw(&self, vr: *const u32, nvr: usize, value: *mut *const c_char) -> Status {
        // SAFETY: forwarded contract.
        unsafe { (self.fmu.f.get_string)(self.c, vr, nvr, value) }
    }

    /// # Safety
    /// As [`Instance::get_real_raw`]; each string non-null and NUL-terminated or NULL.
    pub unsafe fn set_string_raw(&self, vr: *const u32, nvr: usize, value: *const *const c_char) -> Status {
        // SAFETY: forwarded contract.
        unsafe { (self.fmu.f.set_string)(self.c, vr, nvr, value) }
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

    /// fmi2GetFMUstate into a new state.
    pub fn get_state(&self) -> (Status, FmuState) {
        let mut st: fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: a live instance and a writable state pointer.
        let s = unsafe { (self.fmu.f.get_fmu_state)(self.c, &mut st) };
        (s, FmuState { fmu: self.fmu, p: st })
    }

    /// fmi2GetFMUstate into an existing state (overwriting it).
    pub fn get_state_into(&self, st: &mut FmuState) -> Status {
        // SAFETY: a live instance and a writable state pointer.
        unsafe { (self.fmu.f.get_fmu_state)(self.c, &mut st.p) }
    }

    pub fn set_state(&self, st: &FmuState) -> Status {
        // SAFETY: a live instance; the FMU checks the state pointer.
        unsafe { (self.fmu.f.set_fmu_state)(self.c, st.p) }
    }

    /// fmi2SetFMUstate with an arbitrary pointer.
    ///
    /// # Safety
    /// The FMU may dereference `p`; pass a pointer to readable memory or one the
    /// FMU is documented to check.
    pub unsafe fn set_state_raw(&self, p: fmi2FMUstate) -> Status {
        // SAFETY: forwarded contract.
        unsafe { (self.fmu.f.set_fmu_state)(self.c, p) }
    }

    /// fmi2FreeFMUstate through this instance.
    pub fn free_state(&self, st: &mut FmuState) -> Status {
        // SAFETY: a live instance and a writable state pointer.
        unsafe { (self.fmu.f.free_fmu_state)(self.c, &mut st.p) }
    }

    /// fmi2FreeFMUstate with `*state == NULL` or `state == NULL`.
    pub fn free_state_null(&self, outer_null: bool) -> Status {
        let mut p: fmi2FMUstate = std::ptr::null_mut();
        let pp: *mut fmi2FMUstate = if outer_null { std::ptr::null_mut() } else { &mut p };
        // SAFETY: NULL or a writable pointer to NULL.
        unsafe { (self.fmu.f.free_fmu_state)(self.c, pp) }
    }

    pub fn serialized_size(&self, st: &FmuState) -> (Status, usize) {
        let mut n = usize::MAX;
        // SAFETY: a live instance and a writable size.
        let s = unsafe { (self.fmu.f.serialized_fmu_state_size)(self.c, st.p, &mut n) };
        (s, n)
    }

    /// fmi2SerializedFMUstateSize then fmi2SerializeFMUstate.
    pub fn serialize(&self, st: &FmuState) -> (Status, Vec<u8>) {
        let (s, n) = self.serialized_size(st);
        if s != OK {
            return (s, Vec::new());
        }
        let mut buf = vec![0u8; n];
        // SAFETY: `buf` has `n` writable bytes.
        let s = unsafe { (self.fmu.f.serialize_fmu_state)(self.c, st.p, buf.as_mut_ptr() as *mut c_char, n) };
        (s, buf)
    }

    /// fmi2SerializeFMUstate into a buffer of `size` bytes (possibly too small).
    pub fn serialize_into(&self, st: &FmuState, buf: &mut [u8]) -> Status {
        // SAFETY: `buf` has `len` writable bytes (NULL when empty is not passed: a
        // dangling but aligned pointer with size 0 is never written).
        unsafe { (self.fmu.f.serialize_fmu_state)(self.c, st.p, buf.as_mut_ptr() as *mut c_char, buf.len()) }
    }

    /// fmi2DeSerializeFMUstate into a new state.
    pub fn deserialize(&self, bytes: &[u8]) -> (Status, FmuState) {
        let mut st: fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: `bytes` has `len` readable bytes; `st` is writable.
        let s = unsafe {
            (self.fmu.f.de_serialize_fmu_state)(self.c, bytes.as_ptr() as *const c_char, bytes.len(), &mut st)
        };
        (s, FmuState { fmu: self.fmu, p: st })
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
        let mut v: Status = -1;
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

/// An `fmi2FMUstate` handle. Not freed automatically: the standard frees it
/// through an instance (fmi2FreeFMUstate), which [`FmuState::free_with`] does.
pub struct FmuState {
    pub fmu: &'static Fmu,
    pub p: fmi2FMUstate,
}

impl FmuState {
    pub fn null(fmu: &'static Fmu) -> FmuState {
        FmuState { fmu, p: std::ptr::null_mut() }
    }

    pub fn is_null(&self) -> bool {
        self.p.is_null()
    }

    /// Frees the state through `inst` and asserts it was freed.
    pub fn free_with(mut self, inst: &Instance) {
        if !self.p.is_null() {
            assert_eq!(inst.free_state(&mut self), OK, "fmi2FreeFMUstate: {}", inst.last());
            assert!(self.p.is_null(), "fmi2FreeFMUstate did not set the state to NULL");
        }
    }
}

// SAFETY: the handle is an opaque pointer the FMU owns; the FMU's states are not
// tied to a thread.
unsafe impl Send for FmuState {}

/// fmi2Instantiate with raw pointers, for the NULL-argument cases. Frees the
/// instance if one was returned, and reports whether it was.
///
/// # Safety
/// Each pointer is NULL or valid for the call (strings NUL-terminated, callbacks
/// readable).
pub unsafe fn instantiate_raw(
    fmu: &Fmu,
    name: *const c_char,
    fmu_type: c_int,
    guid: *const c_char,
    resource_location: *const c_char,
    callbacks: *const CallbackFunctions,
) -> bool {
    // SAFETY: forwarded contract.
    let c = unsafe { (fmu.f.instantiate)(name, fmu_type, guid, resource_location, callbacks, 0, 0) };
    if c.is_null() {
        false
    } else {
        // SAFETY: a live instance, freed once.
        unsafe { (fmu.f.free_instance)(c) };
        true
    }
}

/// Runs `f` on its own thread and fails if it does not finish within `secs`
/// (the thread is then left running: a hang is a failure, not a wait).
pub fn within<T: Send + 'static>(secs: f64, what: &str, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::Builder::new()
        .name(what.into())
        .spawn(move || {
            let _ = tx.send(std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)));
        })
        .unwrap();
    match rx.recv_timeout(std::time::Duration::from_secs_f64(secs)) {
        Ok(Ok(v)) => v,
        Ok(Err(p)) => std::panic::resume_unwind(p),
        Err(_) => panic!("{what}: did not return within {secs} s (hang)"),
    }
}

/// The process's resident set size in kB, from /proc/self/status.
pub fn vm_rss_kb() -> u64 {
    let s = std::fs::read_to_string("/proc/self/status").expect("/proc/self/status");
    s.lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .expect("VmRSS in /proc/self/status")
}

/// An environment variable that turns on a long budget (`CONFORMANCE_LONG=1`).
pub fn long() -> bool {
    std::env::var("CONFORMANCE_LONG").is_ok_and(|v| !v.is_empty() && v != "0")
}

// ---------------------------------------------------------------------------
// Standard runs shared by the tests
// ---------------------------------------------------------------------------

/// Communication step of the single-FMU runs: the controller's Ts.
pub const H: f64 = 2e-4;

/// The table motion driving Specimen.fmu in the single-FMU runs: one
/// displacement signal Y(t) = A (sin ω₁t + 0.3 sin ω₂t), 2 mm at 2.3 Hz plus a
/// component at 8.51 Hz (across the default storey's 6.6 Hz), and its exact
/// first and second derivatives, so the three inputs describe one motion.
/// Returns (displacement, velocity, acceleration).
pub fn table_motion(t: f64) -> (f64, f64, f64) {
    use std::f64::consts::TAU;
    const A: f64 = 2e-3;
    let (w1, w2) = (TAU * 2.3, TAU * 2.3 * 3.7);
    let y = A * ((w1 * t).sin() + 0.3 * (w2 * t).sin());
    let v = A * (w1 * (w1 * t).cos() + 0.3 * w2 * (w2 * t).cos());
    let a = -A * (w1 * w1 * (w1 * t).sin() + 0.3 * w2 * w2 * (w2 * t).sin());
    (y, v, a)
}

/// The value of input `name` of FMU `model_identifier` at time `t`: the table
/// motion of [`table_motion`] for Specimen.fmu, [`input_signal`] otherwise.
pub fn input_value(model_identifier: &str, name: &str, t: f64) -> f64 {
    if model_identifier == "Specimen" {
        let (y, v, a) = table_motion(t);
        match name {
            "table_displacement" => return y,
            "table_velocity" => return v,
            "table_acceleration" => return a,
            _ => {}
        }
    }
    input_signal(name, t)
}

/// A deterministic value for input `name` at time `t` (a master-side signal of
/// the size the input has in the closed loop).
pub fn input_signal(name: &str, t: f64) -> f64 {
    use std::f64::consts::TAU;
    let (amp, f) = match name {
        "valve_command" => (0.4, 3.1),
        "specimen_force_external" => (50.0, 5.3),
        "acceleration_reference" => (1.0, 4.7),
        "piston_displacement" => (2e-3, 2.3),
        "table_acceleration" => (1.5, 6.1),
        "cylinder_pressure" => (2e5, 1.7),
        "specimen_force_measured" => (5e3, 3.9),
        _ => (1.0, 1.0),
    };
    amp * ((TAU * f * t).sin() + 0.3 * (TAU * 3.7 * f * t + 0.5).sin())
}

impl Instance {
    /// Parameters that keep the controller's initialization cheap: a 1 s built-in
    /// reference (5000 samples) instead of 40 s. Nothing for the plant.
    pub fn set_quick_params(&self) -> Status {
        if self.fmu.model_identifier != "DobController" {
            return OK;
        }
        let vrs = [self.fmu.vr("reference_duration"), self.fmu.vr("reference_ramp")];
        self.set_reals(&vrs, &[1.0, 0.1])
    }

    /// setupExperiment (no stop time) → enter → quick parameters → exit.
    pub fn init_quick(&mut self) {
        self.init_with(None, |i| assert_eq!(i.set_quick_params(), OK, "{}", i.last()));
    }

    /// The inputs at the current communication point, from [`input_value`].
    pub fn set_inputs(&self) -> Status {
        let (vrs, xs): (Vec<u32>, Vec<f64>) = self
            .fmu
            .variables()
            .filter(|v| v.causality == Causality::Input && is_real(v))
            .map(|v| (v.valueReference, input_value(self.fmu.model_identifier, &v.name, self.time)))
            .unzip();
        self.set_reals(&vrs, &xs)
    }

    /// `steps` steps of H with the inputs of [`input_signal`] set before each;
    /// returns every Real variable's value after the last, as bits.
    pub fn drive(&mut self, steps: u64) -> Vec<u64> {
        let n0 = (self.time / H).round() as u64;
        for n in n0..n0 + steps {
            self.time = n as f64 * H;
            assert_eq!(self.set_inputs(), OK, "fmi2SetReal at t = {}: {}", self.time, self.last());
            let s = self.do_step(self.time, H);
            assert!(s <= WARNING, "fmi2DoStep at t = {}: {} {}", self.time, status_name(s), self.last());
        }
        self.time = (n0 + steps) as f64 * H;
        self.real_bits()
    }
}

/// The result of a fresh instance, quick-initialized and driven `steps` steps.
pub fn fresh_run(fmu: &'static Fmu, steps: u64) -> Vec<u64> {
    let mut i = Instance::new(fmu, "fresh");
    i.init_quick();
    i.drive(steps)
}
