//! A co-simulation instance of an FMI 2.0 or FMI 3.0 FMU behind one API (the
//! master does not know which it drives). Both go through `fmi-rs`: `FMU2<CS>`
//! and `FMU3`. Every call checks its status: anything worse than Warning is an
//! error that names the call and the instance and carries the FMU's messages.

use crate::description::FmiVersion;
use crate::fmu::Value;
use anyhow::{anyhow, bail, Result};
use fmi_rs::fmi2::types::{fmi2False, fmi2Status, fmi2True, fmi2ValueReference};
use fmi_rs::fmi2::{CS, FMU2};
use fmi_rs::fmi3::types::fmi3Status;
use fmi_rs::fmi3::FMU3;
use std::cell::Cell;
use std::path::Path;
use std::sync::{Arc, Mutex};

enum Backend {
    V2(Arc<FMU2<CS>>),
    /// FMI 3.0 has no fmi3SetupExperiment: its (start, stop) go to fmi3EnterInitializationMode.
    V3(Arc<FMU3>, Cell<(f64, f64)>),
}

/// A co-simulation instance, made by [`crate::fmu::Fmu::instantiate`].
pub struct Instance {
    fmu: Backend,
    log: Arc<Collector>,
    pub name: String,
}

impl Instance {
    /// Loads the binary of `model_identifier` unpacked in `dir` and instantiates it for co-simulation.
    pub(crate) fn new(
        version: FmiVersion,
        dir: &Path,
        model_identifier: &str,
        guid: &str,
        instance_name: &str,
        trace_calls: bool,
    ) -> Result<Instance> {
        let log = Arc::new(Collector::new(instance_name, trace_calls));
        let fmu = match version {
            FmiVersion::V2 => Backend::V2(
                FMU2::<CS>::new(
                    dir,
                    model_identifier,
                    instance_name,
                    guid,
                    false,
                    true,
                    trace_calls,
                    log.clone(),
                    false,
                )
                .map_err(|e| anyhow!("{e}{}", log.tail()))?,
            ),
            FmiVersion::V3 => {
                use fmi_rs::fmi3::native::{NativeLibrary, PLATFORM_TUPLE};
                let file = dir
                    .join("binaries")
                    .join(PLATFORM_TUPLE)
                    .join(format!("{model_identifier}.{}", std::env::consts::DLL_EXTENSION));
                let lib = NativeLibrary::load(&file).map_err(|e| anyhow!("loading {}: {e}", file.display()))?;
                let resources = dir.join("resources");
                // No event mode, no early return: this master steps on a fixed grid and
                // handles neither (doStep's out-arguments are checked all the same).
                let fmu = FMU3::instantiateCoSimulation(
                    Box::new(lib),
                    resources.is_dir().then_some(resources.as_path()),
                    instance_name,
                    guid,
                    false, // visible
                    true,  // loggingOn: the messages go into the errors
                    false, // eventModeUsed
                    false, // earlyReturnAllowed
                    log.clone(),
                    trace_calls,
                    None, // no intermediate update
                )
                .map_err(|e| anyhow!("fmi3InstantiateCoSimulation failed: {e}{}", log.tail()))?;
                Backend::V3(fmu, Cell::new((0.0, 0.0)))
            }
        };
        Ok(Instance { fmu, log, name: instance_name.to_owned() })
    }

    /// The FMI version this instance implements.
    pub fn fmi_version(&self) -> FmiVersion {
        match self.fmu {
            Backend::V2(_) => FmiVersion::V2,
            Backend::V3(..) => FmiVersion::V3,
        }
    }

    fn fail(&self, status: impl std::fmt::Debug, call: impl FnOnce() -> String) -> anyhow::Error {
        anyhow!("{}: {} returned {status:?}{}", self.name, call(), self.log.tail())
    }

    /// Err when the status is worse than fmi2Warning.
    fn check2(&self, s: fmi2Status, call: impl FnOnce() -> String) -> Result<()> {
        if s > fmi2Status::Warning {
            return Err(self.fail(s, call));
        }
        Ok(())
    }

    /// Err when the status is worse than fmi3Warning.
    fn check3(&self, s: fmi3Status, call: impl FnOnce() -> String) -> Result<()> {
        if s > fmi3Status::Warning {
            return Err(self.fail(s, call));
        }
        Ok(())
    }

    pub fn setup_experiment(&self, start: f64, stop: f64) -> Result<()> {
        match &self.fmu {
            Backend::V2(f) => self.check2(f.setupExperiment(None, start, Some(stop)), || {
                format!("fmi2SetupExperiment(startTime={start}, stopTime={stop})")
            }),
            Backend::V3(_, times) => {
                times.set((start, stop));
                Ok(())
            }
        }
    }

    pub fn enter_initialization_mode(&self) -> Result<()> {
        match &self.fmu {
            Backend::V2(f) => self.check2(f.enterInitializationMode(), || "fmi2EnterInitializationMode".into()),
            Backend::V3(f, times) => {
                let (start, stop) = times.get();
                self.check3(f.enterInitializationMode(None, start, Some(stop)), || {
                    format!("fmi3EnterInitializationMode(startTime={start}, stopTime={stop})")
                })
            }
        }
    }

    pub fn exit_initialization_mode(&self) -> Result<()> {
        match &self.fmu {
            Backend::V2(f) => self.check2(f.exitInitializationMode(), || "fmi2ExitInitializationMode".into()),
            Backend::V3(f, _) => self.check3(f.exitInitializationMode(), || "fmi3ExitInitializationMode".into()),
        }
    }

    pub fn terminate(&self) -> Result<()> {
        match &self.fmu {
            Backend::V2(f) => self.check2(f.terminate(), || "fmi2Terminate".into()),
            Backend::V3(f, _) => self.check3(f.terminate(), || "fmi3Terminate".into()),
        }
    }

    /// Sets one typed value: Integer through fmi2SetInteger / fmi3SetInt32, an
    /// enumeration through fmi2SetInteger / fmi3SetInt64 (its FMI 3.0 type).
    pub fn set(&self, vr: fmi2ValueReference, value: Value) -> Result<()> {
        let call = || format!("setting value reference {vr} to {value}");
        match &self.fmu {
            Backend::V2(f) => self.check2(
                match value {
                    Value::Real(x) => f.setReal(&[vr], &[x]),
                    Value::Integer(i) | Value::Enumeration(i) => f.setInteger(&[vr], &[i]),
                    Value::Boolean(b) => f.setBoolean(&[vr], &[if b { fmi2True } else { fmi2False }]),
                },
                call,
            ),
            Backend::V3(f, _) => self.check3(
                match value {
                    Value::Real(x) => f.setFloat64(&[vr], &[x]),
                    Value::Integer(i) => f.setInt32(&[vr], &[i]),
                    Value::Enumeration(i) => f.setInt64(&[vr], &[i64::from(i)]),
                    Value::Boolean(b) => f.setBoolean(&[vr], &[b]),
                },
                call,
            ),
        }
    }

    /// Reads one value back, typed like `like` (the type the variable was set with).
    pub fn get(&self, vr: fmi2ValueReference, like: Value) -> Result<Value> {
        let call = || format!("reading value reference {vr} back");
        let (mut x, mut i, mut b) = ([0.0], [0i32], [false]);
        match (&self.fmu, like) {
            (Backend::V2(f), Value::Real(_)) => self.check2(f.getReal(&[vr], &mut x), call)?,
            (Backend::V2(f), Value::Integer(_) | Value::Enumeration(_)) => {
                self.check2(f.getInteger(&[vr], &mut i), call)?
            }
            (Backend::V2(f), Value::Boolean(_)) => {
                let mut raw = [fmi2False];
                self.check2(f.getBoolean(&[vr], &mut raw), call)?;
                b[0] = raw[0] != fmi2False;
            }
            (Backend::V3(f, _), Value::Real(_)) => self.check3(f.getFloat64(&[vr], &mut x), call)?,
            (Backend::V3(f, _), Value::Integer(_)) => self.check3(f.getInt32(&[vr], &mut i), call)?,
            (Backend::V3(f, _), Value::Enumeration(_)) => {
                let mut wide = [0i64];
                self.check3(f.getInt64(&[vr], &mut wide), call)?;
                i[0] = i32::try_from(wide[0]).map_err(|_| {
                    anyhow!("{}: enumeration value reference {vr} read back as {}, beyond 32 bits", self.name, wide[0])
                })?;
            }
            (Backend::V3(f, _), Value::Boolean(_)) => self.check3(f.getBoolean(&[vr], &mut b), call)?,
        }
        Ok(match like {
            Value::Real(_) => Value::Real(x[0]),
            Value::Integer(_) => Value::Integer(i[0]),
            Value::Enumeration(_) => Value::Enumeration(i[0]),
            Value::Boolean(_) => Value::Boolean(b[0]),
        })
    }

    /// fmi2SetReal / fmi3SetFloat64; `vrs` and `values` have the same length (the master's buffers).
    #[inline]
    pub fn set_real(&self, vrs: &[fmi2ValueReference], values: &[f64]) -> Result<()> {
        match &self.fmu {
            Backend::V2(f) => {
                self.check2(f.setReal(vrs, values), || format!("fmi2SetReal(vr={vrs:?}, values={values:?})"))
            }
            Backend::V3(f, _) => {
                self.check3(f.setFloat64(vrs, values), || format!("fmi3SetFloat64(vr={vrs:?}, values={values:?})"))
            }
        }
    }

    /// fmi2GetReal / fmi3GetFloat64 into a preallocated buffer.
    #[inline]
    pub fn get_real(&self, vrs: &[fmi2ValueReference], values: &mut [f64]) -> Result<()> {
        match &self.fmu {
            Backend::V2(f) => self.check2(f.getReal(vrs, values), || format!("fmi2GetReal(vr={vrs:?})")),
            Backend::V3(f, _) => self.check3(f.getFloat64(vrs, values), || format!("fmi3GetFloat64(vr={vrs:?})")),
        }
    }

    /// One communication step from `t` to `t + h`. With FMI 3.0, an FMU that
    /// asks to terminate, returns early or needs event handling is an error:
    /// this master can only go on to `t + h`.
    #[inline]
    pub fn do_step(&self, t: f64, h: f64) -> Result<()> {
        match &self.fmu {
            Backend::V2(f) => self.check2(f.doStep(t, h, fmi2True), || {
                format!("fmi2DoStep(currentCommunicationPoint={t}, communicationStepSize={h})")
            }),
            Backend::V3(f, _) => {
                let (mut event, mut terminate, mut early, mut last) = (false, false, false, t);
                let s = f.doStep(t, h, true, &mut event, &mut terminate, &mut early, &mut last);
                let call = || format!("fmi3DoStep(currentCommunicationPoint={t}, communicationStepSize={h})");
                self.check3(s, call)?;
                match refused_step(terminate, early, event) {
                    None => Ok(()),
                    Some(why) => bail!(
                        "{}: {} {why}, at t = {t} s (lastSuccessfulTime = {last} s){}",
                        self.name,
                        call(),
                        self.log.tail()
                    ),
                }
            }
        }
    }

    /// The warnings the FMU logged, for the run's summary.
    pub fn warnings(&self) -> Vec<String> {
        self.log.warnings()
    }
}

/// Why this master cannot go on after an fmi3DoStep whose status was fine but
/// whose out-arguments were (terminateSimulation, earlyReturn,
/// eventHandlingNeeded); None when it can.
fn refused_step(terminate: bool, early: bool, event: bool) -> Option<&'static str> {
    match (terminate, early, event) {
        (true, ..) => Some("asked to terminate the simulation (terminateSimulation = true)"),
        (_, true, _) => Some("returned early (earlyReturn = true), which this master did not allow"),
        (.., true) => Some("needs event handling (eventHandlingNeeded = true), which this master does not do"),
        _ => None,
    }
}

/// Keeps the FMU's log messages (the last few, and every warning up to a cap),
/// so errors can show them; optionally traces every FMI call to stderr.
struct Collector {
    instance: String,
    trace: bool,
    inner: Mutex<CollectorState>,
}

#[derive(Default)]
struct CollectorState {
    recent: std::collections::VecDeque<String>,
    warnings: Vec<String>,
    dropped_warnings: usize,
}

const RECENT: usize = 8;
const MAX_WARNINGS: usize = 20;

impl Collector {
    fn new(instance: &str, trace: bool) -> Self {
        Collector { instance: instance.to_owned(), trace, inner: Mutex::new(CollectorState::default()) }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, CollectorState> {
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The recent messages, formatted to follow an error line.
    fn tail(&self) -> String {
        let st = self.lock();
        let lines: Vec<String> = st.recent.iter().map(|m| format!("\n  FMU log: {m}")).collect();
        lines.concat()
    }

    fn warnings(&self) -> Vec<String> {
        let st = self.lock();
        let mut w = st.warnings.clone();
        if st.dropped_warnings > 0 {
            w.push(format!("... and {} more warnings", st.dropped_warnings));
        }
        w
    }

    fn call(&self, message: &str) {
        if self.trace {
            eprintln!("[FMI {}] {message}", self.instance);
        }
    }

    /// One message; `status` is the FMU's, printed as fmi-rs prints it ("Warning", ...).
    fn message(&self, status: &str, warning: bool, category: &str, message: &str) {
        let line = format!("[{status}] [{category}] {}", message.trim_end());
        if self.trace {
            eprintln!("[FMI {}] {line}", self.instance);
        }
        let mut st = self.lock();
        if st.recent.len() == RECENT {
            st.recent.pop_front();
        }
        st.recent.push_back(line.clone());
        if warning {
            if st.warnings.len() < MAX_WARNINGS {
                st.warnings.push(line);
            } else {
                st.dropped_warnings += 1;
            }
        }
    }
}

impl fmi_rs::fmi2::log::Logger for Collector {
    fn log_call(&self, _status: fmi2Status, message: &str) {
        self.call(message);
    }

    fn log_message(&self, status: fmi2Status, category: &str, message: &str) {
        self.message(&format!("{status:?}"), status == fmi2Status::Warning, category, message);
    }
}

impl fmi_rs::fmi3::log::Logger for Collector {
    fn log_call(&self, _status: fmi3Status, message: &str) {
        self.call(message);
    }

    fn log_message(&self, status: fmi3Status, category: &str, message: &str) {
        self.message(&format!("{status:?}"), status == fmi3Status::Warning, category, message);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmi_rs::fmi3::log::Logger as _;

    #[test]
    fn a_step_that_asks_to_stop_is_refused_and_says_why() {
        assert_eq!(refused_step(false, false, false), None);
        assert!(refused_step(true, false, false).unwrap().contains("terminateSimulation = true"));
        // Terminating wins over the other two: it is the FMU's own reason to stop.
        assert!(refused_step(true, true, true).unwrap().contains("terminate"));
        assert!(refused_step(false, true, false).unwrap().contains("earlyReturn = true"));
        assert!(refused_step(false, false, true).unwrap().contains("eventHandlingNeeded = true"));
    }

    #[test]
    fn fmi3_messages_reach_the_errors_and_warnings() {
        let c = Collector::new("plant[x]", false);
        c.log_message(fmi3Status::Warning, "logStatusWarning", "K_b is small\n");
        c.log_message(fmi3Status::Error, "logStatusError", "state is not finite");
        assert_eq!(c.warnings(), vec!["[fmi3Warning] [logStatusWarning] K_b is small".to_owned()]);
        let tail = c.tail();
        assert!(tail.contains("FMU log: [fmi3Error] [logStatusError] state is not finite"), "{tail}");
    }
}
