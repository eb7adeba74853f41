//! The misuse suite: every way a master can call the packaged FMUs wrongly, on
//! every FMU (`Fmu::all()`), through their exported C functions. Each case checks
//! 1. the status the standard requires (fmi2Error, or NULL from fmi2Instantiate),
//! 2. a log message that names the call, and the variable and value involved,
//! 3. that the instance then behaves as the standard says: after fmi2Error it is
//!    in the *error* state (FMI 2.0.4 §2.1.3, §4.2.4), where fmi2GetXXX still
//!    answers and fmi2Reset brings it back to *instantiated*; after the reset the
//!    same calls give bit-identical results to a fresh instance.
//!
//! The state table is written below from the standard's text, not from the shell.

use conformance::*;
use fmi_rs::model_description::fmi2::{Causality, Initial, ScalarVariable, Variability, VariableType};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Cases run by the test on this thread (each test runs on its own thread),
/// reported by each test (`cargo test -- --nocapture` shows them).
struct Cases;

impl Cases {
    fn load(&self, _: Ordering) -> usize {
        COUNT.with(|c| c.get())
    }
    fn fetch_add(&self, n: usize, _: Ordering) {
        COUNT.with(|c| c.set(c.get() + n));
    }
}

thread_local! {
    static COUNT: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

static CASES: Cases = Cases;

/// All cases, over all tests of this binary.
static TOTAL: AtomicUsize = AtomicUsize::new(0);

fn case() {
    CASES.fetch_add(1, Ordering::Relaxed);
}

fn report(test: &str, before: usize) {
    let n = CASES.load(Ordering::Relaxed) - before;
    let total = TOTAL.fetch_add(n, Ordering::Relaxed) + n;
    println!("misuse: {test}: {n} cases (all tests so far: {total})");
}

/// `p`, or NULL when not `ok`: an input array of a get/set call.
fn inp<T>(ok: bool, p: *const T) -> *const T {
    if ok {
        p
    } else {
        std::ptr::null()
    }
}

/// `p`, or NULL when not `ok`: an output array of a get call.
fn out<T>(ok: bool, p: *mut T) -> *mut T {
    if ok {
        p
    } else {
        std::ptr::null_mut()
    }
}

/// Runs `check` on every variable of every FMU, and reports the cases it made as `test`'s.
fn for_every_variable(test: &str, mut check: impl FnMut(&'static Fmu, &'static ScalarVariable)) {
    let before = CASES.load(Ordering::Relaxed);
    for fmu in Fmu::all() {
        for v in fmu.variables() {
            check(fmu, v);
        }
    }
    report(test, before);
}

/// Steps taken by the recovery check after each error.
const RECOVERY_STEPS: u64 = 5;

fn reference(fmu: &'static Fmu) -> &'static Vec<u64> {
    use std::sync::OnceLock;
    static R: [OnceLock<Vec<u64>>; 3] = [OnceLock::new(), OnceLock::new(), OnceLock::new()];
    let k = Fmu::all().iter().position(|f| f.model_identifier == fmu.model_identifier).expect("an FMU of Fmu::all()");
    R[k].get_or_init(|| fresh_run(fmu, RECOVERY_STEPS))
}

/// The instance just returned fmi2Error. The standard: it is now in the error
/// state, in which fmi2GetXXX is allowed (for diagnosis), fmi2DoStep is not, and
/// fmi2Reset returns it to instantiated; then it computes as a fresh instance.
fn assert_recovers(i: &mut Instance, what: &str) {
    let out = i.fmu.output_vrs()[0];
    let (s, _) = i.get_real(out);
    assert_eq!(s, OK, "{what}: fmi2GetReal must be allowed in the error state: {}", i.last());
    let n = i.message_count();
    assert_eq!(i.do_step(i.time, H), ERROR, "{what}: fmi2DoStep must be refused in the error state");
    assert!(i.message_count() > n, "{what}: fmi2DoStep in the error state logged nothing");
    let m = &i.last();
    assert!(
        m.contains("fmi2DoStep") && m.contains("Error"),
        "{what}: message does not name the call and the state: {m}"
    );
    assert_eq!(i.reset(), OK, "{what}: fmi2Reset must be allowed in the error state: {}", i.last());
    i.init_quick();
    assert_eq!(
        &i.drive(RECOVERY_STEPS),
        reference(i.fmu),
        "{what}: after fmi2Reset the instance differs from a fresh one"
    );
}

/// Asserts the last call returned fmi2Error and logged one message at status
/// fmi2Error containing every one of `needles`.
fn assert_error(i: &Instance, status: Status, n_before: usize, what: &str, needles: &[&str]) {
    assert_eq!(status, ERROR, "{what}: expected fmi2Error, got {} ({})", status_name(status), i.last());
    assert!(i.message_count() > n_before, "{what}: fmi2Error without a log message");
    let m = i.last_message().unwrap();
    assert_eq!(m.status, ERROR, "{what}: the message is logged with status {}", status_name(m.status));
    for n in needles {
        assert!(m.text.contains(n), "{what}: the message does not contain {n:?}: {}", m.text);
    }
    case();
}

// ---------------------------------------------------------------------------
// The state table, from the standard
// ---------------------------------------------------------------------------

/// FMI 2.0.4 §4.2.4 (co-simulation: "State Machine of Calling Sequence from
/// Master to Slave"), the table of which function may be called in which state,
/// read together with §2.1.3 on fmi2Error ("the simulation cannot be continued
/// ... fmi2SetFMUstate ... Otherwise fmi2FreeInstance or fmi2Reset must be
/// called"; fmi2GetXXX stays allowed in error "for debugging") and fmi2Fatal
/// ("it is not possible to call any other function"). fmi2GetTypesPlatform and
/// fmi2GetVersion need no instance and are legal always (tested separately).
///
/// Columns: instantiated, initializationMode, stepComplete, stepInProgress,
/// stepFailed, stepCanceled, terminated, error, fatal. `x` = allowed.
///
/// Cross-checked against the FMI project's Reference FMUs (fmi2Functions.c,
/// MASK_fmi2*): the same, except that they do not list stepCanceled for the
/// fmi2GetXXXStatus functions — a state this shell can never reach — so that
/// cell follows the Reference FMUs.
const STATE_TABLE: &str = "
fmi2SetDebugLogging           x x x x x x x x .
fmi2FreeInstance              x x x . x x x x .
fmi2SetupExperiment           x . . . . . . . .
fmi2EnterInitializationMode   x . . . . . . . .
fmi2ExitInitializationMode    . x . . . . . . .
fmi2Terminate                 . . x . x . . . .
fmi2Reset                     x x x . x x x x .
fmi2GetReal                   . x x . x x x x .
fmi2GetInteger                . x x . x x x x .
fmi2GetBoolean                . x x . x x x x .
fmi2GetString                 . x x . x x x x .
fmi2SetReal                   x x x . . . . . .
fmi2SetInteger                x x x . . . . . .
fmi2SetBoolean                x x x . . . . . .
fmi2SetString                 x x x . . . . . .
fmi2GetFMUstate               x x x . x x x x .
fmi2SetFMUstate               x x x . x x x x .
fmi2FreeFMUstate              x x x . x x x x .
fmi2SerializedFMUstateSize    x x x . x x x x .
fmi2SerializeFMUstate         x x x . x x x x .
fmi2DeSerializeFMUstate       x x x . x x x x .
fmi2GetDirectionalDerivative  . x x . x x x x .
fmi2SetRealInputDerivatives   x x x . . . . . .
fmi2GetRealOutputDerivatives  . . x . x x x x .
fmi2DoStep                    . . x . . . . . .
fmi2CancelStep                . . . x . . . . .
fmi2GetStatus                 . . x x x . x . .
fmi2GetRealStatus             . . x x x . x . .
fmi2GetIntegerStatus          . . x x x . x . .
fmi2GetBooleanStatus          . . x x x . x . .
fmi2GetStringStatus           . . x x x . x . .
";

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum St {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepInProgress,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
    Fatal,
}

const COLUMNS: [St; 9] = [
    St::Instantiated,
    St::InitializationMode,
    St::StepComplete,
    St::StepInProgress,
    St::StepFailed,
    St::StepCanceled,
    St::Terminated,
    St::Error,
    St::Fatal,
];

/// The states a master can bring these FMUs into with legal calls. The others:
/// stepInProgress and stepCanceled need an asynchronous fmi2DoStep
/// (canRunAsynchronuously = false); stepFailed needs fmi2DoStep to return
/// fmi2Discard, which these FMUs never do; fatal needs a panic inside the model
/// (the shell turns it into fmi2Fatal), which no legal call sequence provokes.
const REACHABLE: [St; 5] = [St::Instantiated, St::InitializationMode, St::StepComplete, St::Terminated, St::Error];

fn table() -> Vec<(&'static str, [bool; 9])> {
    STATE_TABLE
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let mut w = l.split_whitespace();
            let name = w.next().unwrap();
            let cells: Vec<bool> = w.map(|c| c == "x").collect();
            assert_eq!(cells.len(), 9, "{name}: 9 columns");
            (name, cells.try_into().unwrap())
        })
        .collect()
}

fn allowed(name: &str, st: St) -> bool {
    let col = COLUMNS.iter().position(|c| *c == st).unwrap();
    table().iter().find(|(n, _)| *n == name).unwrap_or_else(|| panic!("{name} not in the table")).1[col]
}

/// An instance brought into `st` by legal calls (the error state by an
/// fmi2DoStep at a wrong communication point).
fn reach(fmu: &'static Fmu, st: St, name: &str) -> Instance {
    let mut i = Instance::new(fmu, name);
    match st {
        St::Instantiated => {}
        St::InitializationMode => {
            assert_eq!(i.setup_experiment(None, 0.0, None), OK);
            assert_eq!(i.enter_initialization_mode(), OK);
            assert_eq!(i.set_quick_params(), OK);
        }
        St::StepComplete => {
            i.init_quick();
            i.drive(2);
        }
        St::Terminated => {
            i.init_quick();
            i.drive(2);
            assert_eq!(i.terminate(), OK, "{}", i.last());
        }
        St::Error => {
            i.init_quick();
            i.drive(2);
            let n = i.message_count();
            let s = i.do_step(1.0, H);
            assert_error(&i, s, n, "reaching the error state", &["fmi2DoStep", "currentCommunicationPoint"]);
        }
        _ => panic!("{st:?} is not reachable"),
    }
    i
}

/// A valid FMU state and its serialization, from a helper instance of `fmu`.
struct Aux {
    helper: Instance,
    bytes: Vec<u8>,
}

impl Aux {
    fn new(fmu: &'static Fmu) -> Aux {
        let mut helper = Instance::new(fmu, "aux");
        helper.init_quick();
        helper.drive(3);
        let (s, st) = helper.get_state();
        assert_eq!(s, OK);
        let (s, bytes) = helper.serialize(&st);
        assert_eq!(s, OK);
        st.free_with(&helper);
        Aux { helper, bytes }
    }

    fn state(&self) -> FmuState {
        let (s, st) = self.helper.deserialize(&self.bytes);
        assert_eq!(s, OK, "{}", self.helper.last());
        st
    }
}

/// Calls function `name` on `i` with arguments valid in themselves, so that the
/// state is the only thing that can be wrong. Returns the status and whether
/// the FMU declares the function unsupported (capability flags false).
fn call(name: &str, i: &mut Instance, aux: &Aux) -> (Status, bool) {
    let fmu = i.fmu;
    let input = fmu.variables().find(|v| v.causality == Causality::Input).unwrap().valueReference;
    let out = fmu.output_vrs()[0];
    let enum_param =
        fmu.variables().find(|v| matches!(v.variableType, VariableType::Enumeration { .. })).unwrap().valueReference;
    let bool_tunable = fmu
        .variables()
        .find(|v| matches!(v.variableType, VariableType::Boolean { .. }) && v.variability == Variability::Tunable)
        .map(|v| v.valueReference);
    let s = match name {
        "fmi2SetDebugLogging" => i.set_debug_logging(true, &[]),
        "fmi2FreeInstance" => unreachable!("tested by free_in_every_state"),
        "fmi2SetupExperiment" => i.setup_experiment(None, 0.0, None),
        "fmi2EnterInitializationMode" => i.enter_initialization_mode(),
        "fmi2ExitInitializationMode" => i.exit_initialization_mode(),
        "fmi2Terminate" => i.terminate(),
        "fmi2Reset" => i.reset(),
        "fmi2GetReal" => i.get_reals(&[out]).0,
        "fmi2GetInteger" => i.get_integers(&[enum_param]).0,
        "fmi2GetBoolean" => i.get_booleans(&bool_tunable.into_iter().collect::<Vec<_>>()).0,
        "fmi2GetString" => i.get_strings(&[]).0,
        "fmi2SetReal" => i.set_real(input, 0.0),
        // No Integer variable can be set in every legal state (none is an input or
        // tunable), so these set nothing: only the state is checked.
        "fmi2SetInteger" => i.set_integers(&[], &[]),
        "fmi2SetBoolean" => match bool_tunable {
            Some(vr) => i.set_booleans(&[vr], &[1]),
            None => i.set_booleans(&[], &[]),
        },
        "fmi2SetString" => i.set_strings(&[], &[]),
        "fmi2GetFMUstate" => {
            let (s, st) = i.get_state();
            if s == OK {
                st.free_with(i);
            }
            s
        }
        "fmi2SetFMUstate" => {
            let st = aux.state();
            let s = i.set_state(&st);
            st.free_with(&aux.helper);
            s
        }
        "fmi2FreeFMUstate" => {
            let mut st = aux.state();
            let s = i.free_state(&mut st);
            if !st.is_null() {
                st.free_with(&aux.helper);
            }
            s
        }
        "fmi2SerializedFMUstateSize" => {
            let st = aux.state();
            let (s, _) = i.serialized_size(&st);
            st.free_with(&aux.helper);
            s
        }
        "fmi2SerializeFMUstate" => {
            let st = aux.state();
            let mut buf = vec![0u8; aux.bytes.len()];
            let s = i.serialize_into(&st, &mut buf);
            st.free_with(&aux.helper);
            s
        }
        "fmi2DeSerializeFMUstate" => {
            let (s, st) = i.deserialize(&aux.bytes);
            if !st.is_null() {
                st.free_with(&aux.helper);
            }
            s
        }
        "fmi2GetDirectionalDerivative" => return (i.get_directional_derivative(&[out], &[input]), true),
        "fmi2SetRealInputDerivatives" => return (i.set_real_input_derivatives(&[input]), true),
        "fmi2GetRealOutputDerivatives" => return (i.get_real_output_derivatives(&[out]), true),
        "fmi2DoStep" => i.do_step(i.time, H),
        "fmi2CancelStep" => i.cancel_step(),
        "fmi2GetStatus" => i.get_status(fmi2DoStepStatus).0,
        "fmi2GetRealStatus" => i.get_real_status(fmi2LastSuccessfulTime).0,
        "fmi2GetIntegerStatus" => i.get_integer_status(fmi2DoStepStatus).0,
        "fmi2GetBooleanStatus" => i.get_boolean_status(fmi2Terminated).0,
        "fmi2GetStringStatus" => i.get_string_status(fmi2PendingStatus).0,
        _ => panic!("no call for {name}"),
    };
    (s, false)
}

fn state_word(st: St) -> &'static str {
    match st {
        St::Instantiated => "Instantiated",
        St::InitializationMode => "InitializationMode",
        St::StepComplete => "StepComplete",
        St::Terminated => "Terminated",
        St::Error => "Error",
        _ => unreachable!(),
    }
}

/// Every function in every reachable state: illegal → fmi2Error with a message
/// naming the call and the state, then the error-state behaviour; legal → a
/// status better than fmi2Error (or fmi2Error with "not supported" for the
/// functions the capability flags declare absent).
#[test]
fn every_function_in_every_state() {
    let before = CASES.load(Ordering::Relaxed);
    let mut illegal = 0;
    for fmu in Fmu::all() {
        let aux = Aux::new(fmu);
        for (name, _) in table() {
            if name == "fmi2FreeInstance" {
                continue;
            }
            for st in REACHABLE {
                let what = format!("{}: {name} in {st:?}", fmu.model_identifier);
                let mut i = reach(fmu, st, "state-table");
                let n = i.message_count();
                let (s, unsupported) = call(name, &mut i, &aux);
                assert!((0..=5).contains(&s.0), "{what}: status {s} is not an fmi2Status");
                if !allowed(name, st) {
                    illegal += 1;
                    assert_error(&i, s, n, &what, &[name, "not allowed", state_word(st)]);
                    assert_recovers(&mut i, &what);
                } else if unsupported {
                    assert_error(&i, s, n, &what, &[name, "not supported"]);
                    assert_recovers(&mut i, &what);
                } else {
                    assert!(s <= DISCARD, "{what}: legal call returned {} ({})", status_name(s), i.last());
                    if s == DISCARD {
                        assert!(
                            name.ends_with("Status"),
                            "{what}: fmi2Discard is only defined for fmi2GetXXXStatus here"
                        );
                    }
                    case();
                }
            }
        }
    }
    println!("misuse: {illegal} illegal (function, state) pairs");
    report("every_function_in_every_state", before);
}

/// FMI 2.0.4 §2.1.4: the platform and version strings, callable without an instance.
#[test]
fn types_platform_and_version() {
    for fmu in Fmu::all() {
        assert_eq!(fmu.types_platform(), "default");
        assert_eq!(fmu.version(), "2.0");
        case();
    }
}

/// fmi2FreeInstance in every reachable state, after errors, with live FMU
/// states, and with NULL: never a crash (valgrind.sh checks for leaks).
#[test]
fn free_in_every_state() {
    let before = CASES.load(Ordering::Relaxed);
    for fmu in Fmu::all() {
        for st in REACHABLE {
            reach(fmu, st, "free").free();
            case();
        }
        // After an invalid value, after an illegal call in each state.
        let mut i = Instance::new(fmu, "free-nan");
        i.init_quick();
        assert_eq!(
            i.set_real(fmu.variables().find(|v| v.causality == Causality::Input).unwrap().valueReference, f64::NAN),
            ERROR
        );
        i.free();
        case();
        for st in REACHABLE {
            let i = reach(fmu, st, "free-after-illegal");
            assert_eq!(i.do_step(123.0, -1.0), ERROR);
            i.free();
            case();
        }
        // With an FMU state still allocated: fmi2FreeInstance frees it (FMI
        // 2.0 §2.1.5, all memory the instance allocated), so through another
        // instance it is an unknown handle, refused with a message, not a
        // use after free.
        let mut a = Instance::new(fmu, "free-a");
        a.init_quick();
        a.drive(2);
        let (_, mut st) = a.get_state();
        a.free();
        let b = Instance::new(fmu, "free-b");
        assert_eq!(b.set_state(&st), ERROR, "a freed instance's FMU state was accepted");
        assert!(b.last().contains("not a live FMU state"), "{}", b.last());
        b.free();
        let c = Instance::new(fmu, "free-c");
        assert_eq!(c.free_state(&mut st), ERROR, "a freed instance's FMU state was freed again");
        c.free();
        case();
        // fmi2FreeInstance(NULL) is a no-op.
        // SAFETY: NULL is what the case passes.
        unsafe { (fmu.f.free_instance)(std::ptr::null_mut()) };
        case();
    }
    report("free_in_every_state", before);
}

// ---------------------------------------------------------------------------
// Value references, types, causality and variability
// ---------------------------------------------------------------------------

#[derive(Clone, Copy, Debug)]
enum Ty {
    Real,
    Integer,
    Boolean,
    String,
}

fn ty_of(v: &VariableType) -> Ty {
    match v {
        VariableType::Real { .. } => Ty::Real,
        VariableType::Integer { .. } | VariableType::Enumeration { .. } => Ty::Integer,
        VariableType::Boolean { .. } => Ty::Boolean,
        VariableType::String { .. } => Ty::String,
    }
}

fn get_one(i: &Instance, ty: Ty, vr: u32) -> Status {
    match ty {
        Ty::Real => i.get_reals(&[vr]).0,
        Ty::Integer => i.get_integers(&[vr]).0,
        Ty::Boolean => i.get_booleans(&[vr]).0,
        Ty::String => i.get_strings(&[vr]).0,
    }
}

fn set_one(i: &Instance, ty: Ty, vr: u32) -> Status {
    match ty {
        Ty::Real => i.set_real(vr, REFUSED),
        Ty::Integer => i.set_integer(vr, 1),
        Ty::Boolean => i.set_booleans(&[vr], &[1]),
        Ty::String => i.set_strings(&[vr], &["x"]),
    }
}

fn get_name(ty: Ty) -> &'static str {
    match ty {
        Ty::Real => "fmi2GetReal",
        Ty::Integer => "fmi2GetInteger",
        Ty::Boolean => "fmi2GetBoolean",
        Ty::String => "fmi2GetString",
    }
}

fn set_name(ty: Ty) -> &'static str {
    match ty {
        Ty::Real => "fmi2SetReal",
        Ty::Integer => "fmi2SetInteger",
        Ty::Boolean => "fmi2SetBoolean",
        Ty::String => "fmi2SetString",
    }
}

/// The Real value the refused sets try to store (no variable has it by chance).
const REFUSED: f64 = 12345.678;

const TYPES: [Ty; 4] = [Ty::Real, Ty::Integer, Ty::Boolean, Ty::String];

/// Value references no variable has, for every get and set, in initialization
/// mode and after it.
#[test]
fn value_references_that_do_not_exist() {
    let before = CASES.load(Ordering::Relaxed);
    for fmu in Fmu::all() {
        for vr in [fmu.unused_vr(), 99_999, u32::MAX] {
            for ty in TYPES {
                for st in [St::InitializationMode, St::StepComplete] {
                    for set in [false, true] {
                        let mut i = reach(fmu, st, "vr");
                        let n = i.message_count();
                        let (s, call) =
                            if set { (set_one(&i, ty, vr), set_name(ty)) } else { (get_one(&i, ty, vr), get_name(ty)) };
                        let vr_s = vr.to_string();
                        let what = format!("{}: {call} vr {vr} in {st:?}", fmu.model_identifier);
                        assert_error(&i, s, n, &what, &[call, &vr_s, "does not exist"]);
                        assert_recovers(&mut i, &what);
                    }
                }
            }
        }
    }
    report("value_references_that_do_not_exist", before);
}

/// Every variable through the get and set of every other type.
#[test]
fn wrong_type_get_and_set() {
    for_every_variable("wrong_type_get_and_set", |fmu, v| {
        let own = ty_of(&v.variableType);
        for ty in TYPES {
            if std::mem::discriminant(&ty) == std::mem::discriminant(&own) {
                continue;
            }
            for set in [false, true] {
                let mut i = reach(fmu, St::InitializationMode, "type");
                let n = i.message_count();
                let (s, call) = if set {
                    (set_one(&i, ty, v.valueReference), set_name(ty))
                } else {
                    (get_one(&i, ty, v.valueReference), get_name(ty))
                };
                let what = format!("{}: {call} on {} ({:?})", fmu.model_identifier, v.name, own);
                assert_error(&i, s, n, &what, &[call, &v.name, "is of type"]);
                assert_recovers(&mut i, &what);
            }
        }
    });
}

/// FMI 2.0.4 §2.2.7 (and the fmi2SetXXX rows of §4.2.4): outputs and calculated
/// parameters can never be set; fixed parameters only before
/// fmi2ExitInitializationMode; inputs and tunable parameters also after it.
/// A refused set changes nothing (the value reads back unchanged in the error
/// state).
#[test]
fn setting_what_cannot_be_set() {
    for_every_variable("setting_what_cannot_be_set", |fmu, v| {
        let ty = ty_of(&v.variableType);
        let vr = v.valueReference;
        let cases: Vec<(St, &str)> = match (v.causality, v.variability) {
            (Causality::Output, _) => vec![
                (St::Instantiated, "an output"),
                (St::InitializationMode, "an output"),
                (St::StepComplete, "an output"),
            ],
            (Causality::CalculatedParameter, _) => {
                vec![
                    (St::Instantiated, "calculated"),
                    (St::InitializationMode, "calculated"),
                    (St::StepComplete, "calculated"),
                ]
            }
            (Causality::Parameter, Variability::Fixed) => vec![(St::StepComplete, "fixed parameter")],
            (Causality::Parameter, Variability::Tunable) | (Causality::Input, _) => {
                // Legal after initialization: check it is accepted.
                let mut i = reach(fmu, St::StepComplete, "settable");
                let s = match ty {
                    Ty::Boolean => i.set_booleans(&[vr], &[0]),
                    Ty::Real => i.set_real(vr, 0.0),
                    _ => set_one(&i, ty, vr),
                };
                assert_eq!(s, OK, "{}: {} after initialization: {}", fmu.model_identifier, v.name, i.last());
                i.drive(1);
                case();
                vec![]
            }
            _ => vec![],
        };
        for (st, why) in cases {
            let mut i = reach(fmu, st, "causality");
            let n = i.message_count();
            let s = set_one(&i, ty, vr);
            let what = format!(
                "{}: {} on {} ({:?}, {:?}) in {st:?}",
                fmu.model_identifier,
                set_name(ty),
                v.name,
                v.causality,
                v.variability
            );
            assert_error(&i, s, n, &what, &[set_name(ty), &v.name, why]);
            if st != St::Instantiated && !matches!(ty, Ty::String) {
                // Unchanged: read back in the error state. (Before initialization
                // the value cannot be read at all.)
                if let Ty::Real = ty {
                    let (s, x) = i.get_real(vr);
                    assert_eq!(s, OK);
                    assert_ne!(x, REFUSED, "{what}: the refused value was stored");
                }
            }
            assert_recovers(&mut i, &what);
        }
    });
}

/// NULL arrays with nvr > 0 are refused with a message; with nvr = 0 they are
/// fine (nothing is read or written).
#[test]
fn null_arrays() {
    let before = CASES.load(Ordering::Relaxed);
    for fmu in Fmu::all() {
        let real = fmu.output_vrs()[0];
        let input = fmu.variables().find(|v| v.causality == Causality::Input).unwrap().valueReference;
        let int = fmu
            .variables()
            .find(|v| matches!(v.variableType, VariableType::Enumeration { .. }))
            .unwrap()
            .valueReference;
        let vrs2r = [real, real];
        let vrs2i = [int, int];
        let vrs2in = [input, input];
        let null_u = std::ptr::null::<u32>();
        for call in [
            "fmi2GetReal",
            "fmi2SetReal",
            "fmi2GetInteger",
            "fmi2SetInteger",
            "fmi2GetBoolean",
            "fmi2SetBoolean",
            "fmi2GetString",
            "fmi2SetString",
        ] {
            let xs = std::ffi::CString::new("x").unwrap();
            let vals_s_in = [xs.as_ptr(), xs.as_ptr()];
            // (vr pointer, value pointer, nvr)
            type Args = (bool, bool, usize);
            let run = |i: &Instance, (vr_ok, val_ok, nvr): Args| -> Status {
                let mut vals_r = [0.0f64; 2];
                let mut vals_i = [0i32; 2];
                let mut vals_s = [std::ptr::null::<std::ffi::c_char>(); 2];
                let vr = |vrs: &[u32; 2]| if vr_ok { vrs.as_ptr() } else { null_u };
                // SAFETY: each non-null pointer points to 2 elements and nvr <= 2.
                unsafe {
                    match call {
                        "fmi2GetReal" => i.get_real_raw(vr(&vrs2r), nvr, out(val_ok, vals_r.as_mut_ptr())),
                        "fmi2SetReal" => i.set_real_raw(vr(&vrs2in), nvr, inp(val_ok, vals_r.as_ptr())),
                        "fmi2GetInteger" => i.get_integer_raw(vr(&vrs2i), nvr, out(val_ok, vals_i.as_mut_ptr())),
                        // Enumerations are fixed parameters: set them in initialization mode.
                        "fmi2SetInteger" => i.set_integer_raw(vr(&vrs2i), nvr, inp(val_ok, [1i32, 1].as_ptr())),
                        "fmi2GetBoolean" => i.get_boolean_raw(vr(&vrs2i), nvr, out(val_ok, vals_i.as_mut_ptr())),
                        "fmi2SetBoolean" => i.set_boolean_raw(vr(&vrs2i), nvr, inp(val_ok, vals_i.as_ptr())),
                        "fmi2GetString" => i.get_string_raw(vr(&vrs2i), nvr, out(val_ok, vals_s.as_mut_ptr())),
                        "fmi2SetString" => i.set_string_raw(vr(&vrs2i), nvr, inp(val_ok, vals_s_in.as_ptr())),
                        _ => unreachable!(),
                    }
                }
            };
            // nvr = 0 with both NULL: fmi2OK, nothing happens.
            let i = reach(fmu, St::InitializationMode, "null0");
            assert_eq!(run(&i, (false, false, 0)), OK, "{}: {call}(NULL, 0, NULL): {}", fmu.model_identifier, i.last());
            case();
            for (vr_ok, val_ok, what_null) in [(false, false, "vr"), (false, true, "vr"), (true, false, "value")] {
                let mut i = reach(fmu, St::InitializationMode, "null");
                let n = i.message_count();
                let s = run(&i, (vr_ok, val_ok, 2));
                let what = format!("{}: {call} with {what_null} NULL and nvr = 2", fmu.model_identifier);
                assert_error(&i, s, n, &what, &[call, what_null, "NULL", "nvr = 2"]);
                assert_recovers(&mut i, &what);
            }
        }
    }
    report("null_arrays", before);
}

// ---------------------------------------------------------------------------
// Values
// ---------------------------------------------------------------------------

/// NaN and ±Inf for every Real input and parameter, in every state where the
/// variable may be set: refused with a message naming the variable and the
/// value; the old value stays.
#[test]
fn non_finite_reals_are_refused() {
    for_every_variable("non_finite_reals_are_refused", |fmu, v| {
        if !is_real(v) {
            return;
        }
        let states: &[St] = match (v.causality, v.variability) {
            (Causality::Input, _) | (Causality::Parameter, Variability::Tunable) => {
                &[St::Instantiated, St::InitializationMode, St::StepComplete]
            }
            (Causality::Parameter, _) => &[St::Instantiated, St::InitializationMode],
            _ => &[],
        };
        for &st in states {
            for (x, shown) in
                [(f64::NAN, "NaN"), (f64::INFINITY, "inf"), (f64::NEG_INFINITY, "-inf"), (-f64::NAN, "NaN")]
            {
                let mut i = reach(fmu, st, "nan");
                let old = (st != St::Instantiated).then(|| i.get_real(v.valueReference).1);
                let n = i.message_count();
                let s = i.set_real(v.valueReference, x);
                let what = format!("{}: fmi2SetReal {} = {x} in {st:?}", fmu.model_identifier, v.name);
                assert_error(&i, s, n, &what, &["fmi2SetReal", &v.name, shown, "finite"]);
                let (s, now) = i.get_real(v.valueReference);
                assert_eq!(s, OK);
                match old {
                    Some(old) => assert_eq!(now.to_bits(), old.to_bits(), "{what}: the value changed"),
                    None => {
                        let start = fmu.start_real(&v.name);
                        assert_eq!(now.to_bits(), start.to_bits(), "{what}: the start value changed");
                    }
                }
                assert_recovers(&mut i, &what);
            }
        }
    });
}

/// Enumeration values that are not items (below, above, in a gap, extremes).
#[test]
fn enumeration_values_out_of_range() {
    for_every_variable("enumeration_values_out_of_range", |fmu, v| {
        let VariableType::Enumeration { declaredType, .. } = &v.variableType else { return };
        let items = fmu.enumeration_items(declaredType);
        let values: Vec<i32> = items.iter().map(|(x, _)| *x).collect();
        let (lo, hi) = (*values.iter().min().unwrap(), *values.iter().max().unwrap());
        let mut bad: Vec<i32> = vec![lo - 1, hi + 1, 0, -1, i32::MIN, i32::MAX];
        bad.extend((lo..hi).filter(|x| !values.contains(x))); // the gaps
        bad.retain(|x| !values.contains(x));
        bad.sort_unstable();
        bad.dedup();
        for x in bad {
            for st in [St::Instantiated, St::InitializationMode] {
                let mut i = reach(fmu, st, "enum");
                let n = i.message_count();
                let s = i.set_integer(v.valueReference, x);
                let xs = x.to_string();
                let what = format!("{}: {} = {x} in {st:?}", fmu.model_identifier, v.name);
                assert_error(&i, s, n, &what, &["fmi2SetInteger", &v.name, &xs, "not an item"]);
                let (s, now) = i.get_integers(&[v.valueReference]);
                assert_eq!(s, OK);
                assert!(values.contains(&now[0]), "{what}: the refused value was stored ({})", now[0]);
                assert_recovers(&mut i, &what);
            }
        }
        // Every item is accepted and initializes (or is refused with a message).
        for (x, item) in &items {
            let mut i = reach(fmu, St::InitializationMode, "enum-ok");
            assert_eq!(i.set_integer(v.valueReference, *x), OK, "{}: {} = {x} ({item})", fmu.model_identifier, v.name);
            let s = i.exit_initialization_mode();
            assert!(
                s == OK || s == ERROR,
                "{}: exit with {} = {item}: {}",
                fmu.model_identifier,
                v.name,
                status_name(s)
            );
            if s == OK {
                i.time = 0.0;
                i.drive(3);
            }
            case();
        }
    });
}

/// Negative and huge integers: refused below the minimum with a message; where
/// there is no maximum, a huge value initializes or is refused at
/// fmi2ExitInitializationMode with a message — never fmi2Fatal.
#[test]
fn negative_and_huge_integers() {
    for_every_variable("negative_and_huge_integers", |fmu, v| {
        let VariableType::Integer { min, max, .. } = &v.variableType else { return };
        let min: Option<i32> = min.as_ref().map(|m| m.parse().unwrap());
        let max: Option<i32> = max.as_ref().map(|m| m.parse().unwrap());
        for x in [-1, i32::MIN, i32::MIN + 1, 0, 1, i32::MAX, i32::MAX - 1] {
            let mut i = reach(fmu, St::InitializationMode, "int");
            let n = i.message_count();
            let s = i.set_integer(v.valueReference, x);
            let what = format!("{}: {} = {x}", fmu.model_identifier, v.name);
            let below = min.is_some_and(|m| x < m);
            let above = max.is_some_and(|m| x > m);
            if below || above {
                let xs = x.to_string();
                assert_error(
                    &i,
                    s,
                    n,
                    &what,
                    &["fmi2SetInteger", &v.name, &xs, if below { "minimum" } else { "maximum" }],
                );
                assert_recovers(&mut i, &what);
            } else {
                assert_eq!(s, OK, "{what}: {}", i.last());
                let n = i.message_count();
                let s = i.exit_initialization_mode();
                if s == ERROR {
                    assert_error(&i, s, n, &what, &["fmi2ExitInitializationMode", &v.name]);
                    assert_recovers(&mut i, &what);
                } else {
                    assert_eq!(s, OK, "{what}: {}", status_name(s));
                    i.time = 0.0;
                    i.drive(3);
                    case();
                }
            }
        }
    });
}

/// Extreme finite values for every Real parameter (0, negative, tiny, huge):
/// fmi2ExitInitializationMode accepts them or refuses them with fmi2Error and a
/// message naming the parameter, within a time bound; a few steps then run
/// without fmi2Fatal. Not required by the brief's list, but the same promise:
/// the master gets a status, not a crash or a hang.
/// The extreme values of [`extreme_parameter_values_never_crash_or_hang`].
const EXTREMES: [f64; 7] = [0.0, -1.0, 1e-300, 1e300, -1e300, f64::MIN_POSITIVE, 5e-324];

/// A call that takes longer than this is a hang.
const HANG_SECS: f64 = 5.0;

#[test]
fn extreme_parameter_values_never_crash_or_hang() {
    let before = CASES.load(Ordering::Relaxed);
    let mut failures = vec![];
    for fmu in Fmu::all() {
        let params: Vec<(String, u32)> = fmu
            .variables()
            .filter(|v| is_real(v) && v.causality == Causality::Parameter && v.initial != Some(Initial::Calculated))
            .map(|v| (v.name.clone(), v.valueReference))
            .collect();
        for (name, vr) in params {
            for x in EXTREMES {
                let what = format!("{}: {name} = {x:e}", fmu.model_identifier);
                let w = what.clone();
                let name = name.clone();
                let r = std::panic::catch_unwind(move || {
                    let (s_set, s_exit, msg, steps) = within(HANG_SECS, &what, move || {
                        let mut i = reach(fmu, St::InitializationMode, "extreme");
                        let s_set = i.set_real(vr, x);
                        if s_set != OK {
                            return (s_set, OK, i.last(), vec![]);
                        }
                        let s_exit = i.exit_initialization_mode();
                        let msg = i.last();
                        let mut steps = vec![];
                        if s_exit <= WARNING {
                            i.time = 0.0;
                            for _ in 0..3 {
                                steps.push(i.step(H));
                            }
                        }
                        (s_set, s_exit, msg, steps)
                    });
                    assert!(s_set == OK || s_set == ERROR, "fmi2SetReal returned {}", status_name(s_set));
                    assert!(
                        s_exit <= WARNING || s_exit == ERROR,
                        "fmi2ExitInitializationMode returned {} ({msg})",
                        status_name(s_exit)
                    );
                    if s_set == ERROR || s_exit == ERROR {
                        assert!(msg.contains(&name), "the refusal does not name the parameter: {msg}");
                    }
                    for s in steps {
                        assert!(s <= WARNING || s == ERROR, "fmi2DoStep returned {}", status_name(s));
                    }
                });
                if let Err(p) = r {
                    let m = p
                        .downcast_ref::<String>()
                        .cloned()
                        .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                        .unwrap_or_default();
                    failures.push(if m.starts_with(&w) { m } else { format!("{w}: {m}") });
                }
                case();
            }
        }
    }
    report("extreme_parameter_values_never_crash_or_hang", before);
    assert!(failures.is_empty(), "{} extreme values failed:\n{}", failures.len(), failures.join("\n"));
    report("extreme_parameter_values_never_crash_or_hang", before);
}

/// fmi2SetBoolean with an int other than 0/1 reads back as fmi2True.
#[test]
fn booleans_read_back_as_true_or_false() {
    let fmu = Fmu::controller();
    let vr = fmu.vr("dob_enabled");
    for x in [2, -1, i32::MAX] {
        let i = reach(fmu, St::InitializationMode, "bool");
        assert_eq!(i.set_booleans(&[vr], &[x]), OK);
        assert_eq!(i.get_booleans(&[vr]), (OK, vec![1]), "fmi2GetBoolean must return fmi2True (1)");
        case();
    }
}

// ---------------------------------------------------------------------------
// fmi2DoStep
// ---------------------------------------------------------------------------

/// Step sizes ≤ 0 or not finite, a communication point that is not the last
/// one, a step past the stop time: fmi2Error with a message naming the argument
/// and its value, and no hang.
#[test]
fn do_step_arguments() {
    let before = CASES.load(Ordering::Relaxed);
    for fmu in Fmu::all() {
        // (stop time, t, h, words in the message)
        let cases: Vec<(Option<f64>, f64, f64, Vec<String>)> = vec![
            (None, 0.0, 0.0, vec!["communicationStepSize".into(), "0".into()]),
            (None, 0.0, -0.0, vec!["communicationStepSize".into()]),
            (None, 0.0, -H, vec!["communicationStepSize".into(), "-0.0002".into()]),
            (None, 0.0, f64::NAN, vec!["communicationStepSize".into(), "NaN".into()]),
            (None, 0.0, f64::INFINITY, vec!["communicationStepSize".into(), "inf".into()]),
            (None, 0.0, f64::NEG_INFINITY, vec!["communicationStepSize".into(), "-inf".into()]),
            (None, 0.5, H, vec!["currentCommunicationPoint".into(), "0.5".into()]),
            (None, -H, H, vec!["currentCommunicationPoint".into(), "-0.0002".into()]),
            (None, f64::NAN, H, vec!["currentCommunicationPoint".into(), "NaN".into()]),
            (None, 4.0 * H, H, vec!["currentCommunicationPoint".into()]),
            (Some(1e-3), 0.0, 2e-3, vec!["stop time".into(), "0.001".into()]),
            (Some(0.0), 0.0, H, vec!["stop time".into()]),
        ];
        for (stop, t, h, words) in cases {
            let what = format!("{}: fmi2DoStep(t = {t}, h = {h}) with stop time {stop:?}", fmu.model_identifier);
            let mut i = Instance::new(fmu, "step");
            i.init_with(stop, |i| assert_eq!(i.set_quick_params(), OK));
            if t == 4.0 * H {
                // A step back in time: advance to 5H, then ask for 4H.
                i.drive(5);
            }
            let n = i.message_count();
            let s = i.do_step(t, h);
            let mut needles: Vec<&str> = vec!["fmi2DoStep"];
            needles.extend(words.iter().map(|w| w.as_str()));
            assert_error(&i, s, n, &what, &needles);
            assert_recovers(&mut i, &what);
        }
        // Exactly to the stop time is fine.
        let mut i = Instance::new(fmu, "step-stop");
        i.init_with(Some(5.0 * H), |i| assert_eq!(i.set_quick_params(), OK));
        for _ in 0..5 {
            assert!(i.step(H) <= WARNING, "{}", i.last());
        }
        assert_eq!(i.step(H), ERROR, "one step past the stop time");
        case();
    }
    report("do_step_arguments", before);
}

/// A huge communication step with no stop time (1e30 s, and 1e6 s — 5·10⁹
/// controller samples or plant sub-steps): the FMU must answer within seconds,
/// with fmi2Error and a message naming the step size. It cannot integrate
/// 10³⁰ s, so it must refuse rather than loop.
#[test]
fn huge_step_is_refused_without_hanging() {
    let before = CASES.load(Ordering::Relaxed);
    let mut failures = vec![];
    for fmu in Fmu::all() {
        for h in [1e30, 1e6] {
            let what = format!("{}: fmi2DoStep(0, {h:e}) without a stop time", fmu.model_identifier);
            let w = what.clone();
            let r = std::panic::catch_unwind(move || {
                let (s, msgs) = within(HANG_SECS, &what, move || {
                    let mut i = Instance::new(fmu, "huge");
                    i.init_quick();
                    let n = i.message_count();
                    let s = i.do_step(0.0, h);
                    let m: Vec<String> = i.messages()[n..].iter().map(|m| m.text.clone()).collect();
                    (s, m)
                });
                assert_eq!(s, ERROR, "{} {msgs:?}", status_name(s));
                let m = msgs.last().cloned().unwrap_or_default();
                assert!(m.contains("fmi2DoStep") && m.contains("communicationStepSize"), "{m}");
            });
            if let Err(p) = r {
                let m = p
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_default();
                failures.push(format!("{w}: {m}"));
            }
            case();
        }
    }
    report("huge_step_is_refused_without_hanging", before);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    report("huge_step_is_refused_without_hanging", before);
}

// ---------------------------------------------------------------------------
// fmi2Instantiate
// ---------------------------------------------------------------------------

fn args(fmu: &Fmu) -> InstantiateArgs {
    InstantiateArgs {
        name: "inst".into(),
        fmu_type: fmi2CoSimulation,
        guid: Some(fmu.guid.clone()),
        resource_location: None,
        logging_on: false,
        null_allocator: false,
    }
}

fn refused(fmu: &'static Fmu, a: InstantiateArgs, needles: &[&str]) {
    let what =
        format!("{}: fmi2Instantiate({:?}, type {}, guid {:?})", fmu.model_identifier, a.name, a.fmu_type, a.guid);
    match Instance::with(fmu, a) {
        Ok(_) => panic!("{what}: accepted"),
        Err(msgs) => {
            let m = msgs.last().unwrap_or_else(|| panic!("{what}: NULL without a message"));
            assert_eq!(m.status, ERROR);
            for n in needles {
                assert!(m.text.contains(n), "{what}: the message does not contain {n:?}: {}", m.text);
            }
        }
    }
    case();
}

#[test]
fn instantiate_arguments() {
    let before = CASES.load(Ordering::Relaxed);
    for fmu in Fmu::all() {
        let other = fmu.other();
        let wrong = "{00000000-0000-0000-0000-000000000000}";
        refused(
            fmu,
            InstantiateArgs { guid: Some(wrong.into()), ..args(fmu) },
            &["fmi2Instantiate", "fmuGUID", wrong, &fmu.guid],
        );
        refused(
            fmu,
            InstantiateArgs { guid: Some(other.guid.clone()), ..args(fmu) },
            &["fmi2Instantiate", "fmuGUID", &other.guid],
        );
        refused(fmu, InstantiateArgs { guid: Some(String::new()), ..args(fmu) }, &["fmi2Instantiate", "fmuGUID"]);
        refused(
            fmu,
            InstantiateArgs { fmu_type: fmi2ModelExchange, ..args(fmu) },
            &["fmi2Instantiate", "fmuType", "0"],
        );
        refused(fmu, InstantiateArgs { fmu_type: 7, ..args(fmu) }, &["fmi2Instantiate", "fmuType", "7"]);
        refused(fmu, InstantiateArgs { fmu_type: -1, ..args(fmu) }, &["fmi2Instantiate", "fmuType", "-1"]);
        refused(fmu, InstantiateArgs { name: String::new(), ..args(fmu) }, &["fmi2Instantiate", "instanceName"]);

        // Accepted: NULL or garbage resource locations (the FMU has no resources),
        // NULL allocator callbacks (canNotUseMemoryManagementFunctions="true"),
        // logging on.
        let long = "x".repeat(100_000);
        for res in [
            None,
            Some(""),
            Some("not a URI at all"),
            Some("file:///does/not/exist"),
            Some("::::%%%%\u{7f}"),
            Some(long.as_str()),
        ] {
            let mut i = Instance::with(fmu, InstantiateArgs { resource_location: res.map(str::to_owned), ..args(fmu) })
                .unwrap_or_else(|m| {
                    panic!(
                        "{}: resource location {:?} refused: {m:?}",
                        fmu.model_identifier,
                        res.map(|r| &r[..r.len().min(40)])
                    )
                });
            i.init_quick();
            i.drive(2);
            case();
        }
        let mut i = Instance::with(fmu, InstantiateArgs { null_allocator: true, logging_on: true, ..args(fmu) })
            .expect("NULL allocateMemory/freeMemory");
        i.init_quick();
        i.drive(2);
        case();

        // NULL pointers: NULL back, no crash.
        let name = std::ffi::CString::new("raw").unwrap();
        let guid = std::ffi::CString::new(fmu.guid.clone()).unwrap();
        let sink = LogSink::default();
        let cb = callbacks(&sink);
        let no_logger = CallbackFunctions { logger: None, ..cb };
        // SAFETY: each case passes NULL or valid pointers.
        unsafe {
            assert!(
                !instantiate_raw(fmu, std::ptr::null(), fmi2CoSimulation, guid.as_ptr(), std::ptr::null(), &cb),
                "NULL instanceName accepted"
            );
            case();
            assert!(
                !instantiate_raw(fmu, name.as_ptr(), fmi2CoSimulation, std::ptr::null(), std::ptr::null(), &cb),
                "NULL fmuGUID accepted"
            );
            case();
            assert!(
                !instantiate_raw(
                    fmu,
                    name.as_ptr(),
                    fmi2CoSimulation,
                    guid.as_ptr(),
                    std::ptr::null(),
                    std::ptr::null()
                ),
                "NULL callbacks accepted"
            );
            case();
            assert!(
                !instantiate_raw(fmu, name.as_ptr(), fmi2CoSimulation, guid.as_ptr(), std::ptr::null(), &no_logger),
                "NULL logger accepted"
            );
            case();
            assert!(
                instantiate_raw(fmu, name.as_ptr(), fmi2CoSimulation, guid.as_ptr(), std::ptr::null(), &cb),
                "NULL resource location refused"
            );
            case();
        }
        let msgs = sink.messages.lock().unwrap();
        assert!(msgs.iter().any(|m| m.text.contains("instanceName")), "NULL instanceName: no message");
        assert!(msgs.iter().any(|m| m.text.contains("fmuGUID")), "NULL fmuGUID: no message");
    }
    report("instantiate_arguments", before);
}

/// An instance of another FMU passed to this FMU's functions: fmi2Error, no crash.
/// Every FMU against every other one.
#[test]
fn instance_of_the_other_fmu_is_refused() {
    for fmu in Fmu::all() {
        for other in Fmu::all().into_iter().filter(|o| o.model_identifier != fmu.model_identifier) {
            let mut mine = Instance::new(fmu, "mine");
            mine.init_quick();
            let mut theirs = Instance::new(other, "theirs");
            theirs.init_quick();
            let foreign = theirs.c;
            let what = format!("{}: an instance of {}", fmu.model_identifier, other.model_identifier);
            // SAFETY: `foreign` is a live instance of the other FMU: readable memory
            // the FMU must recognise as not its own.
            unsafe {
                assert_eq!((fmu.f.do_step)(foreign, 0.0, H, 1), ERROR, "{what}: fmi2DoStep");
                assert_eq!((fmu.f.reset)(foreign), ERROR, "{what}: fmi2Reset");
                let mut x = 0.0;
                assert_eq!((fmu.f.get_real)(foreign, &0u32, 1, &mut x), ERROR, "{what}: fmi2GetReal");
                (fmu.f.free_instance)(foreign); // must be a no-op
                assert_eq!((fmu.f.do_step)(std::ptr::null_mut(), 0.0, H, 1), ERROR, "{what}: fmi2DoStep(NULL)");
            }
            case();
            // Both still work.
            assert!(!mine.drive(2).is_empty());
            assert!(!theirs.drive(2).is_empty());
        }
    }
}

// ---------------------------------------------------------------------------
// FMU states
// ---------------------------------------------------------------------------

/// A serialized state of `fmu` after a few steps. The controller uses an
/// external reference so its state is small (the built-in reference is part of
/// the state: 1.6 MB at the default 40 s).
fn serialized(fmu: &'static Fmu) -> (Instance, Vec<u8>) {
    let mut i = Instance::new(fmu, "ser");
    i.init_with(None, |i| {
        if fmu.model_identifier == "DobController" {
            assert_eq!(i.set_integer(fmu.vr("reference_source"), 1), OK);
        }
    });
    i.drive(7);
    let (s, st) = i.get_state();
    assert_eq!(s, OK);
    let (s, bytes) = i.serialize(&st);
    assert_eq!(s, OK);
    st.free_with(&i);
    (i, bytes)
}

fn deserialize_refused(i: &mut Instance, bytes: &[u8], what: &str) {
    let n = i.message_count();
    let (s, st) = i.deserialize(bytes);
    assert!(st.is_null(), "{what}: a state was created");
    assert_error(i, s, n, what, &["fmi2DeSerializeFMUstate"]);
    // Cheap recovery check (the full one runs for the other cases).
    assert_eq!(i.reset(), OK);
    i.clear_messages();
}

/// Every truncation, every single-byte change, a wrong format version, bytes
/// from the other FMU: fmi2Error with a message, nothing created.
#[test]
fn corrupt_serialized_states_are_refused() {
    let before = CASES.load(Ordering::Relaxed);
    for fmu in Fmu::all() {
        let (mut i, bytes) = serialized(fmu);
        let name = fmu.model_identifier;
        // Sanity: the bytes themselves are accepted.
        let (s, st) = i.deserialize(&bytes);
        assert_eq!(s, OK, "{}", i.last());
        st.free_with(&i);
        for len in 0..bytes.len() {
            deserialize_refused(&mut i, &bytes[..len], &format!("{name}: truncated to {len} of {} bytes", bytes.len()));
        }
        let mut longer = bytes.clone();
        longer.push(0);
        deserialize_refused(&mut i, &longer, &format!("{name}: one byte too many"));
        for k in 0..bytes.len() {
            for flip in [0x01u8, 0xff] {
                let mut bad = bytes.clone();
                bad[k] ^= flip;
                deserialize_refused(&mut i, &bad, &format!("{name}: byte {k} ^ {flip:#x}"));
            }
        }
        // Wrong format version (the shell's documented layout, fmustate.rs: magic
        // b"FMI2SHST", then the version as u32 LE), with a valid checksum, so that
        // the version is what is refused.
        // The current version is 3 (2 is the layout before the shell kept the
        // elapsed time and the inputs set after initialization).
        for v in [0u32, 1, 2, 4, 99, u32::MAX] {
            let mut bad = bytes.clone();
            bad[8..12].copy_from_slice(&v.to_le_bytes());
            let body = bad.len() - 4;
            let crc = crc32fast::hash(&bad[..body]);
            bad[body..].copy_from_slice(&crc.to_le_bytes());
            let n = i.message_count();
            let (s, st) = i.deserialize(&bad);
            assert!(st.is_null());
            assert_error(
                &i,
                s,
                n,
                &format!("{name}: version {v}"),
                &["fmi2DeSerializeFMUstate", "version", &v.to_string()],
            );
            assert_recovers(&mut i, "after a wrong version");
        }
        // From the other FMU.
        let other = fmu.other();
        let (_j, their) = serialized(other);
        let n = i.message_count();
        let (s, st) = i.deserialize(&their);
        assert!(st.is_null());
        assert_error(
            &i,
            s,
            n,
            &format!("{name}: a state of {}", other.model_identifier),
            &["fmi2DeSerializeFMUstate", &other.guid],
        );
        assert_recovers(&mut i, "after a foreign state");
        // NULL bytes with size > 0, NULL state pointer.
        // SAFETY: NULL where the case says, valid pointers elsewhere.
        unsafe {
            let mut st: fmi2FMUstate = std::ptr::null_mut();
            assert_eq!((fmu.f.de_serialize_fmu_state)(i.c, std::ptr::null(), 10, &mut st), ERROR);
            assert!(st.is_null());
            assert_eq!(i.reset(), OK);
            assert_eq!(
                (fmu.f.de_serialize_fmu_state)(i.c, bytes.as_ptr() as *const _, bytes.len(), std::ptr::null_mut()),
                ERROR
            );
            assert_eq!(i.reset(), OK);
        }
        case();
        case();
    }
    report("corrupt_serialized_states_are_refused", before);
}

/// Bytes that pass the checksum but carry a changed payload (each payload byte
/// changed, the checksum recomputed: what a buggy or malicious writer produces).
/// The FMU may accept a state whose numbers changed, but it must never crash,
/// hang or return fmi2Fatal, neither when decoding nor when stepping from it.
#[test]
fn altered_payloads_with_valid_checksums_never_crash() {
    let before = CASES.load(Ordering::Relaxed);
    for fmu in Fmu::all() {
        let (i, bytes) = serialized(fmu);
        drop(i);
        let glen = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
        let payload_start = 16 + glen + 8;
        let body = bytes.len() - 4;
        let name = fmu.model_identifier;
        let bytes = std::sync::Arc::new(bytes);
        let stride = if long() { 1 } else { 3 };
        let report_ = within(120.0, &format!("{name}: altered payloads"), {
            let bytes = bytes.clone();
            move || {
                let mut i = Instance::new(fmu, "altered");
                let mut accepted = 0;
                let mut fatal = vec![];
                for k in (payload_start..body).step_by(stride) {
                    for flip in [0x01u8, 0x80, 0xff] {
                        let mut bad = (*bytes).clone();
                        bad[k] ^= flip;
                        let crc = crc32fast::hash(&bad[..body]);
                        bad[body..].copy_from_slice(&crc.to_le_bytes());
                        let (s, st) = i.deserialize(&bad);
                        if s == FATAL {
                            fatal.push(format!("byte {k} ^ {flip:#x}: fmi2DeSerializeFMUstate: {}", i.last()));
                            i = Instance::new(fmu, "altered");
                            continue;
                        }
                        assert!(s == OK || s == ERROR, "byte {k}: {}", status_name(s));
                        if s == OK {
                            accepted += 1;
                            let s = i.set_state(&st);
                            let mut steps = vec![s];
                            if s == OK {
                                for _ in 0..2 {
                                    steps.push(i.do_step(i.get_real_status(fmi2LastSuccessfulTime).1, H));
                                }
                            }
                            if steps.contains(&FATAL) {
                                fatal.push(format!("byte {k} ^ {flip:#x}: set/step: {}", i.last()));
                                i = Instance::new(fmu, "altered");
                                continue;
                            }
                            st.free_with(&i);
                        }
                        let _ = i.reset();
                    }
                }
                (accepted, fatal)
            }
        });
        let (accepted, fatal) = report_;
        println!("misuse: {name}: {accepted} altered payloads accepted, {} gave fmi2Fatal", fatal.len());
        assert!(
            fatal.is_empty(),
            "{name}: altered serialized states made the FMU panic (fmi2Fatal):\n{}",
            fatal[..fatal.len().min(10)].join("\n")
        );
        CASES.fetch_add((body - payload_start) / stride * 3, Ordering::Relaxed);
    }
    report("altered_payloads_with_valid_checksums_never_crash", before);
}

/// fmi2SetFMUstate / fmi2FreeFMUstate / fmi2SerializeFMUstate with pointers that
/// are not live states of this FMU; NULL states; a buffer too small.
#[test]
fn bad_state_handles() {
    let before = CASES.load(Ordering::Relaxed);
    for fmu in Fmu::all() {
        let other = fmu.other();
        let mut i = Instance::new(fmu, "handles");
        i.init_quick();
        i.drive(2);
        let mut o = Instance::new(other, "other");
        o.init_quick();
        let (_, foreign) = o.get_state();
        let mut junk = vec![0u64; 64];
        let (_, st) = i.get_state();
        let stale = st.p;
        st.free_with(&i);
        for (what, p) in [
            ("junk", junk.as_mut_ptr() as fmi2FMUstate),
            ("stale", stale),
            ("foreign", foreign.p),
            ("NULL", std::ptr::null_mut()),
        ] {
            let n = i.message_count();
            // SAFETY: `p` points to readable memory or is a pointer the FMU
            // promises to look up before dereferencing (fmustate.rs registry).
            let s = unsafe { i.set_state_raw(p) };
            assert_error(&i, s, n, &format!("{}: fmi2SetFMUstate({what})", fmu.model_identifier), &["fmi2SetFMUstate"]);
            assert_recovers(&mut i, what);
            i.drive(1);
            let mut h = FmuState { fmu, p };
            if !p.is_null() {
                let n = i.message_count();
                let s = i.free_state(&mut h);
                assert_error(
                    &i,
                    s,
                    n,
                    &format!("{}: fmi2FreeFMUstate({what})", fmu.model_identifier),
                    &["fmi2FreeFMUstate"],
                );
                assert_recovers(&mut i, what);
                i.drive(1);
                let n = i.message_count();
                let s = i.serialized_size(&h).0;
                assert_error(
                    &i,
                    s,
                    n,
                    &format!("{}: fmi2SerializedFMUstateSize({what})", fmu.model_identifier),
                    &["fmi2SerializedFMUstateSize"],
                );
                assert_recovers(&mut i, what);
                i.drive(1);
            }
        }
        // fmi2FreeFMUstate(NULL) and (*state == NULL): ignored (FMI 2.0.4 §2.1.8).
        assert_eq!(i.free_state_null(false), OK, "{}", i.last());
        assert_eq!(i.free_state_null(true), OK, "{}", i.last());
        case();
        // Serialize into a buffer one byte too small.
        let (_, st) = i.get_state();
        let (_, size) = i.serialized_size(&st);
        let mut buf = vec![0u8; size - 1];
        let n = i.message_count();
        let s = i.serialize_into(&st, &mut buf);
        let sz = size.to_string();
        assert_error(&i, s, n, "serialize into a small buffer", &["fmi2SerializeFMUstate", &sz]);
        st.free_with(&i);
        assert_recovers(&mut i, "small buffer");
        foreign.free_with(&o);
        drop(junk);
    }
    report("bad_state_handles", before);
}

/// The fatal state. No legal call sequence reaches it; the only way in is a
/// panic inside the model, which the shell turns into fmi2Fatal. Today one
/// exists: DobController with Ts = 1e-300 panics in its bilinear transform at
/// fmi2ExitInitializationMode (a bug, pinned by
/// `extreme_parameter_values_never_crash_or_hang`). While that path exists, this
/// test checks the standard's rule for the fatal state (FMI 2.0.4 §2.1.3: "it
/// is not possible to call any other function"): every function is refused
/// with fmi2Error or fmi2Fatal — never a crash, never fmi2OK — and
/// fmi2FreeInstance releases the instance. Once the bug is fixed, the path
/// gives fmi2Error and the test says so and checks that instead.
#[test]
fn the_fatal_state_when_a_model_panics() {
    let fmu = Fmu::controller();
    let mut i = reach(fmu, St::InitializationMode, "fatal");
    assert_eq!(i.set_real(fmu.vr("Ts"), 1e-300), OK);
    let s = i.exit_initialization_mode();
    if s != FATAL {
        println!(
            "misuse: the fatal state is not reachable any more (Ts = 1e-300 gave {}): nothing to check",
            status_name(s)
        );
        assert_eq!(s, ERROR, "{}", i.last());
        return;
    }
    let aux = Aux::new(fmu);
    for (name, _) in table() {
        if name == "fmi2FreeInstance" {
            continue;
        }
        let (s, _) = call(name, &mut i, &aux);
        assert!(s == ERROR || s == FATAL, "{name} in the fatal state returned {}", status_name(s));
        case();
    }
    i.free();
    // Other instances are not affected in this implementation.
    let mut j = Instance::new(fmu, "after-fatal");
    j.init_quick();
    assert_eq!(&j.drive(RECOVERY_STEPS), reference(fmu));
    case();
}
