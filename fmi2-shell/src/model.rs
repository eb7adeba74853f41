//! The safe trait a model implements, and the value store the shell keeps for it.

use model_description::ModelInfo;
use serde::{de::DeserializeOwned, Deserialize, Serialize};

/// Current values of every variable, indexed by value reference.
///
/// Value references are unique across types, so each vector is as long as the
/// largest value reference plus one; slots of other types are unused.
/// Enumerations live in `integer`, as FMI 2.0 accesses them through fmi2GetInteger.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Values {
    pub real: Vec<f64>,
    pub integer: Vec<i32>,
    pub boolean: Vec<bool>,
    pub string: Vec<String>,
    /// Inputs the master has set since initialization ended, by value
    /// reference (e.g. a force input left unconnected is worth a warning).
    pub set_after_init: Vec<bool>,
}

impl Values {
    /// The start values of the table.
    pub fn from_start(info: &ModelInfo) -> Self {
        use model_description::Kind;
        // Each table reaches the largest value reference of its own kind
        // only: an FMU state copies them all, and a table without strings
        // would otherwise hold a few hundred empty ones.
        let upto = |of: fn(&Kind) -> bool| {
            info.variables.iter().filter(|v| of(&v.kind)).map(|v| v.vr as usize + 1).max().unwrap_or(0)
        };
        let n = upto(|_| true);
        let mut v = Values {
            real: vec![0.0; upto(|k| matches!(k, Kind::Real { .. }))],
            integer: vec![0; upto(|k| matches!(k, Kind::Integer { .. } | Kind::Enumeration { .. }))],
            boolean: vec![false; upto(|k| matches!(k, Kind::Boolean { .. }))],
            string: vec![String::new(); upto(|k| matches!(k, Kind::String { .. }))],
            set_after_init: vec![false; n],
        };
        for var in info.variables {
            let i = var.vr as usize;
            match var.kind {
                Kind::Real { start, .. } => v.real[i] = start.unwrap_or(0.0),
                Kind::Integer { start, .. } | Kind::Enumeration { start, .. } => v.integer[i] = start.unwrap_or(0),
                Kind::Boolean { start } => v.boolean[i] = start.unwrap_or(false),
                Kind::String { start } => v.string[i] = start.unwrap_or("").to_owned(),
            }
        }
        v
    }

    #[inline]
    pub fn r(&self, vr: u32) -> f64 {
        self.real[vr as usize]
    }
    #[inline]
    pub fn i(&self, vr: u32) -> i32 {
        self.integer[vr as usize]
    }
    #[inline]
    pub fn b(&self, vr: u32) -> bool {
        self.boolean[vr as usize]
    }
    #[inline]
    pub fn set_r(&mut self, vr: u32, x: f64) {
        self.real[vr as usize] = x;
    }
    /// True once the master has set input `vr` after initialization.
    #[inline]
    pub fn was_set_after_init(&self, vr: u32) -> bool {
        self.set_after_init.get(vr as usize).copied().unwrap_or(false)
    }
}

/// When a step starts. Every model defines its time-dependent behaviour
/// (sample clocks, windows, drift) on `elapsed`, the time since the start,
/// so that a run does not depend on the start time: `elapsed` is the exact
/// sum of the step sizes taken (rounded once), not `t − startTime`, which
/// loses the low bits of t when t is large.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepTime {
    /// The `startTime` of fmi2SetupExperiment \[s\].
    pub start: f64,
    /// Time since the start at the beginning of the step \[s\].
    pub elapsed: f64,
}

impl StepTime {
    /// The absolute time, for messages.
    pub fn absolute(&self) -> f64 {
        self.start + self.elapsed
    }
}

/// Where a model sends the messages it has for the user.
pub trait Log {
    /// Something the user should know, that does not stop the simulation
    /// (reported with fmi2Warning under `logStatusWarning`).
    fn warning(&mut self, msg: &str);
    /// An event worth logging (under `logEvents`), e.g. a tunable parameter taking effect.
    fn event(&mut self, msg: &str);
}

/// A model the generic FMI 2.0 co-simulation shell can export.
///
/// The shell owns the [`Values`] and enforces the standard (state machine, value
/// references, types, causality and variability, finite reals, min/max and
/// enumeration ranges). The model sees only validated values.
///
/// Error strings are shown to the user as they are, so they name the variable
/// and the value, e.g. `"Ts = -0.0002 s must be > 0"`.
pub trait Model: Sized + Send + Clone + Serialize + DeserializeOwned + 'static {
    /// The variable table and the FMU's metadata.
    fn info() -> &'static ModelInfo;

    /// Build the model from its parameters (and initial inputs), at time 0
    /// since the start. Called when the initial outputs are needed in
    /// initialization mode and at fmi2ExitInitializationMode. Refuses
    /// parameters that are out of range or inconsistent.
    fn new(values: &Values) -> Result<Self, String>;

    /// Write the outputs (and calculated parameters) into `values`, from the state
    /// and the inputs now in `values`. Called by the shell whenever an output is
    /// read after an input changed, or after a step. Must not change the state.
    fn calculate(&mut self, values: &mut Values);

    /// Advance from the communication point `at` by `h`, with the inputs in
    /// `values`. A step that leaves the state non-finite is an `Err` naming
    /// what diverged; the shell never reports fmi2OK for it.
    fn do_step(&mut self, at: StepTime, h: f64, values: &Values, log: &mut dyn Log) -> Result<(), String>;

    /// A tunable parameter (value reference `vr`) was set after initialization; its
    /// new value is in `values`. Refuse it with a message, and the shell restores
    /// the old value.
    fn tune(&mut self, _vr: u32, _values: &Values) -> Result<(), String> {
        Ok(())
    }

    /// The model was decoded from a serialized FMU state, whose `values` the
    /// shell has already checked against the table. Refuse a state the
    /// parameters could not have produced (other parameters, a non-finite
    /// state), and rebuild what the serialized form leaves out.
    fn restored(&mut self, _values: &Values) -> Result<(), String> {
        Ok(())
    }
}

/// Runs `f` out of line and marked cold: for building the message of an error
/// or warning on a hot path, whose formatting, inlined, would lengthen the
/// path that runs every step (`return Err(cold(|| format!(...)))`).
#[cold]
#[inline(never)]
pub fn cold<T>(f: impl FnOnce() -> T) -> T {
    f()
}
