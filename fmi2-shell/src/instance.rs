//! One FMU instance: the standard's rules in safe Rust.
//!
//! The C entry points in [`crate::api`] turn pointers into slices and call the
//! methods here. A method returns `Err(message)` for fmi2Error; the entry point
//! logs the message and moves the instance to the Error state.

use crate::logging::{CallLog, Logger};
use crate::model::{cold, Model, StepTime, Values};
use crate::states::{Call, State};
use fmi_raw::fmi2::fmi2Status;
use model_description::{BaseType, Causality, Initial, Kind, Variability, Variable};
use serde::{Deserialize, Serialize};
use std::ffi::CString;

pub type CallResult = Result<fmi2Status, String>;

/// Everything that fmi2GetFMUstate saves and fmi2SetFMUstate restores.
#[derive(Clone, Serialize, Deserialize)]
#[serde(bound = "M: Model")]
pub struct Snapshot<M: Model> {
    pub state: State,
    pub time: f64,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    /// Time since the start, the exact sum of the step sizes taken.
    pub elapsed: Elapsed,
    /// The last communication step size (0 before the first step).
    pub last_step: f64,
    pub values: Values,
    pub model: Option<M>,
    /// Parameters changed since `model` was built (initialization mode only).
    pub model_stale: bool,
    /// Inputs changed, or a step was taken, since the outputs were computed.
    pub outputs_stale: bool,
}

impl<M: Model> Snapshot<M> {
    /// A snapshot decoded from bytes is checked as set values are: times
    /// finite, every value finite and in its range, enumerations valid; then
    /// the model checks its own state against the parameters.
    pub fn validate(&mut self) -> Result<(), String> {
        let what = "the serialized FMU state";
        for (name, t) in [("time", self.time), ("startTime", self.start_time), ("stepSize", self.last_step)] {
            if !t.is_finite() {
                return Err(format!("{what} has {name} = {t}, not a finite number"));
            }
        }
        if let Some(stop) = self.stop_time.filter(|s| !(s.is_finite() && *s >= self.start_time)) {
            return Err(format!("{what} has stopTime = {stop}, not finite and >= startTime = {}", self.start_time));
        }
        if !self.elapsed.is_finite() {
            return Err(format!("{what} has an elapsed time {:?}, not a finite number >= 0", self.elapsed));
        }
        let call = Call::DeSerializeFMUstate;
        let v = &self.values;
        for var in M::info().variables {
            let i = var.vr as usize;
            let settable = matches!(var.causality, Causality::Parameter | Causality::Input);
            let checked = match var.kind.base_type() {
                BaseType::Real if settable => Instance::<M>::check_real(call, var, v.real[i]),
                BaseType::Real if !v.real[i].is_finite() => {
                    Err(format!("{}: {} = {} is not a finite number", call.name(), var.name, v.real[i]))
                }
                BaseType::Integer => Instance::<M>::check_integer(call, var, v.integer[i]),
                _ => Ok(()),
            };
            checked.map_err(|e| format!("{what} is refused: {e}"))?;
        }
        if let Some(m) = self.model.as_mut() {
            m.restored(&self.values).map_err(|e| format!("{what} is refused: {e}"))?;
        }
        Ok(())
    }

    pub fn fresh() -> Self {
        Snapshot {
            state: State::Instantiated,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            elapsed: Elapsed::ZERO,
            last_step: 0.0,
            values: Values::from_start(M::info()),
            model: None,
            model_stale: true,
            outputs_stale: true,
        }
    }
}

/// A sum of step sizes kept as an unevaluated pair hi + lo (Knuth's
/// two-sum), so that n steps of h sum to n·h rounded once: the same bits as a
/// master's t = n·h when the start is 0, and independent of the start time.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Elapsed {
    hi: f64,
    lo: f64,
}

impl Elapsed {
    pub const ZERO: Elapsed = Elapsed { hi: 0.0, lo: 0.0 };

    pub fn value(self) -> f64 {
        self.hi
    }

    pub fn add(&mut self, h: f64) {
        let s = self.hi + h;
        let b = s - self.hi;
        let err = (self.hi - (s - b)) + (h - b);
        let lo = self.lo + err;
        self.hi = s + lo;
        self.lo = lo - (self.hi - s);
    }

    fn is_finite(self) -> bool {
        self.hi.is_finite() && self.lo.is_finite() && self.hi >= 0.0
    }
}

pub struct Instance<M: Model> {
    pub logger: Logger,
    pub s: Snapshot<M>,
    /// What get and set need to know, by value reference (value references are
    /// unique across types); computed once from the table.
    slots: Vec<Slot>,
    /// Keeps the strings handed out by fmi2GetString alive until the next call.
    strings: Vec<CString>,
    /// Value references of the Reals the model calculates (outputs,
    /// calculated parameters, locals), checked finite after each calculation.
    calculated_reals: Vec<u32>,
    /// The same, as runs of consecutive value references `lo..hi`, so that the
    /// check after each calculation is one pass over contiguous values.
    calculated_runs: Vec<(usize, usize)>,
}

/// One value reference, digested from its [`Variable`] so that a get or set that
/// is allowed costs a few comparisons. The rules themselves live in
/// [`settable`] and [`Instance::check_real`]; a refused call runs them again
/// for the message.
#[derive(Clone, Copy, Debug)]
struct Slot {
    /// Index into `M::info().variables` (meaningless when `base` is `None`).
    index: u16,
    /// The variable's type; `None` for an unused value reference.
    base: Option<BaseType>,
    /// Bit per [`State`] in which the variable may be set ([`settable`]).
    settable_in: u16,
    /// An output, calculated parameter or local: a get brings it up to date first.
    calculated: bool,
    /// A parameter: setting it rebuilds or tunes the model ([`Instance::after_set`]).
    parameter: bool,
    /// Setting it after initialization makes the outputs stale: false only for
    /// an input that no output depends on directly (ModelStructure/Outputs), as
    /// the plant's valve_command, read by the step only.
    feeds_outputs: bool,
    /// A Real's accepted range: [min, max], ±∞ where the table gives none.
    lo: f64,
    hi: f64,
}

impl Slot {
    const UNUSED: Slot = Slot {
        index: 0,
        base: None,
        settable_in: 0,
        calculated: false,
        parameter: false,
        feeds_outputs: true,
        lo: f64::NEG_INFINITY,
        hi: f64::INFINITY,
    };

    fn of(index: usize, var: &Variable, all: &[Variable]) -> Slot {
        let (lo, hi) = match var.kind {
            Kind::Real { min, max, .. } => (min.unwrap_or(f64::NEG_INFINITY), max.unwrap_or(f64::INFINITY)),
            _ => (f64::NEG_INFINITY, f64::INFINITY),
        };
        let settable_in = State::ALL
            .iter()
            .filter(|&&state| settable(Call::SetReal, var, state).is_ok())
            .fold(0, |mask, s| mask | s.bit());
        Slot {
            index: index as u16,
            base: Some(var.kind.base_type()),
            settable_in,
            calculated: matches!(var.causality, Causality::Output | Causality::CalculatedParameter | Causality::Local),
            parameter: var.causality == Causality::Parameter,
            feeds_outputs: var.causality != Causality::Input || feeds_outputs(var, all),
            lo,
            hi,
        }
    }
}

/// Whether an output or a local depends on input `input` directly; one that
/// declares no dependencies depends on every input.
fn feeds_outputs(input: &Variable, all: &[Variable]) -> bool {
    all.iter().any(|v| match v.causality {
        Causality::Output | Causality::Local => v.depends_on.is_none_or(|d| d.contains(&input.name)),
        _ => false,
    })
}

/// The standard's rules on which variable may be set in which state (§2.2.7).
fn settable(call: Call, var: &Variable, state: State) -> Result<(), String> {
    let who = || format!("{}: {} (value reference {})", call.name(), var.name, var.vr);
    match var.causality {
        Causality::Parameter | Causality::Input => {}
        c => return Err(format!("{} is {} and cannot be set", who(), causality_name(c))),
    }
    if var.variability == Variability::Constant {
        return Err(format!("{} is a constant and cannot be set", who()));
    }
    match state {
        State::Instantiated | State::InitializationMode => {
            let initial_ok = matches!(var.initial, None | Some(Initial::Exact) | Some(Initial::Approx));
            if var.causality == Causality::Input || initial_ok {
                Ok(())
            } else {
                Err(format!("{} has initial=calculated and cannot be set", who()))
            }
        }
        State::StepComplete => match (var.causality, var.variability) {
            (Causality::Input, _) | (Causality::Parameter, Variability::Tunable) => Ok(()),
            _ => Err(format!("{} is a fixed parameter and cannot be set after initialization", who())),
        },
        _ => Err(format!("{} cannot be set in state {state:?}", who())),
    }
}

/// Communication points that differ by at most this many units in the last
/// place of the larger are the same point: a master computing t = n·h, one
/// summing h and one converting integer nanoseconds differ by one or two.
/// The tolerance scales with t's own resolution, not with t, so that no
/// magnitude of t lets a gap of many steps pass.
const TIME_ULPS: f64 = 16.0;
/// ... and a gap this small a fraction of the step (a master's decimal h).
const TIME_STEP_TOL: f64 = 1e-9;

fn ulp(x: f64) -> f64 {
    let x = x.abs();
    if x == 0.0 {
        f64::from_bits(1)
    } else {
        f64::from_bits(x.to_bits() + 1) - x
    }
}

fn time_eq(a: f64, b: f64, step: f64) -> bool {
    (a - b).abs() <= TIME_ULPS * ulp(a.abs().max(b.abs())) + TIME_STEP_TOL * step
}

fn causality_name(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "a parameter",
        Causality::CalculatedParameter => "a calculated parameter",
        Causality::Input => "an input",
        Causality::Output => "an output",
        Causality::Local => "a local variable",
        Causality::Independent => "the independent variable",
    }
}

fn type_name(t: BaseType) -> &'static str {
    match t {
        BaseType::Real => "Real",
        BaseType::Integer => "Integer",
        BaseType::Boolean => "Boolean",
        BaseType::String => "String",
    }
}

impl<M: Model> Instance<M> {
    pub fn new(logger: Logger) -> Self {
        let info = M::info();
        let n = info.variables.iter().map(|v| v.vr as usize + 1).max().unwrap_or(0);
        let mut slots = vec![Slot::UNUSED; n];
        for (i, v) in info.variables.iter().enumerate() {
            slots[v.vr as usize] = Slot::of(i, v, info.variables);
        }
        let calculated_reals: Vec<u32> = info
            .variables
            .iter()
            .filter(|v| v.kind.base_type() == BaseType::Real && slots[v.vr as usize].calculated)
            .map(|v| v.vr)
            .collect();
        let mut sorted: Vec<usize> = calculated_reals.iter().map(|&vr| vr as usize).collect();
        sorted.sort_unstable();
        let mut calculated_runs: Vec<(usize, usize)> = Vec::new();
        for i in sorted {
            match calculated_runs.last_mut() {
                Some(run) if run.1 == i => run.1 = i + 1,
                _ => calculated_runs.push((i, i + 1)),
            }
        }
        Instance { logger, s: Snapshot::fresh(), slots, strings: Vec::new(), calculated_reals, calculated_runs }
    }

    pub fn state(&self) -> State {
        self.s.state
    }

    /// The slot of `vr` if it names a variable of `base` type (the fast check).
    #[inline]
    fn slot(&self, vr: u32, base: BaseType) -> Option<Slot> {
        self.slots.get(vr as usize).copied().filter(|s| s.base == Some(base))
    }

    /// The variable behind `vr`, if it exists and is of `base` type.
    fn variable(&self, call: Call, vr: u32, base: BaseType) -> Result<&'static Variable, String> {
        let var = self
            .slots
            .get(vr as usize)
            .filter(|s| s.base.is_some())
            .map(|s| s.index)
            .map(|i| &M::info().variables[i as usize])
            .ok_or_else(|| format!("{}: value reference {vr} does not exist", call.name()))?;
        let actual = var.kind.base_type();
        if actual != base {
            return Err(format!(
                "{}: variable {} (value reference {vr}) is of type {}, not {}",
                call.name(),
                var.name,
                type_name(actual),
                type_name(base)
            ));
        }
        Ok(var)
    }

    fn check_settable(&self, call: Call, var: &Variable) -> Result<(), String> {
        settable(call, var, self.s.state)
    }

    fn check_real(call: Call, var: &Variable, x: f64) -> Result<(), String> {
        let Kind::Real { min, max, unit, .. } = var.kind else { unreachable!() };
        // The unit is formatted only for a message: a set that passes allocates nothing.
        let u = || unit.map(|u| format!(" {u}")).unwrap_or_default();
        if !x.is_finite() {
            return Err(format!("{}: {} = {x}{} is not a finite number", call.name(), var.name, u()));
        }
        if let Some(lo) = min.filter(|lo| x < *lo) {
            let u = u();
            return Err(format!("{}: {} = {x}{u} is below its minimum {lo}{u}", call.name(), var.name));
        }
        if let Some(hi) = max.filter(|hi| x > *hi) {
            let u = u();
            return Err(format!("{}: {} = {x}{u} is above its maximum {hi}{u}", call.name(), var.name));
        }
        Ok(())
    }

    fn check_integer(call: Call, var: &Variable, x: i32) -> Result<(), String> {
        match var.kind {
            Kind::Integer { min, max, .. } => {
                if let Some(lo) = min.filter(|lo| x < *lo) {
                    return Err(format!("{}: {} = {x} is below its minimum {lo}", call.name(), var.name));
                }
                if let Some(hi) = max.filter(|hi| x > *hi) {
                    return Err(format!("{}: {} = {x} is above its maximum {hi}", call.name(), var.name));
                }
                Ok(())
            }
            Kind::Enumeration { type_name, .. } => {
                let e = M::info().enumeration(type_name).expect("table declares its enumerations");
                if e.item(x).is_some() {
                    Ok(())
                } else {
                    let items: Vec<String> = e.items.iter().map(|i| format!("{}={}", i.value, i.name)).collect();
                    Err(format!(
                        "{}: {} = {x} is not an item of enumeration {} ({})",
                        call.name(),
                        var.name,
                        type_name,
                        items.join(", ")
                    ))
                }
            }
            _ => unreachable!(),
        }
    }

    /// A value was set: decide what must be recomputed, and tell the model of a
    /// tunable parameter.
    fn after_set(&mut self, var: &Variable) -> Result<(), String> {
        self.s.outputs_stale = true;
        if var.causality == Causality::Parameter {
            if self.s.state == State::StepComplete {
                if let Some(model) = self.s.model.as_mut() {
                    model.tune(var.vr, &self.s.values)?;
                    self.logger.event_with(|| format!("tunable parameter {} changed", var.name));
                }
            } else {
                self.s.model_stale = true;
            }
        }
        Ok(())
    }

    /// Validates all values first, so a refused call changes nothing; no allocation.
    pub fn set_real(&mut self, vrs: &[u32], xs: &[f64]) -> CallResult {
        let call = Call::SetReal;
        let state = self.s.state.bit();
        let mut parameters = false;
        let mut feeds_outputs = false;
        for (&vr, &x) in vrs.iter().zip(xs) {
            // `&`, not `&&`: one branch for all four conditions.
            let accepted = self.slot(vr, BaseType::Real).is_some_and(|s| {
                parameters |= s.parameter;
                feeds_outputs |= s.feeds_outputs;
                (s.settable_in & state != 0) & x.is_finite() & (x >= s.lo) & (x <= s.hi)
            });
            if !accepted {
                return Err(self.refusal_real(call, vr, x));
            }
        }
        let after_init = self.s.state == State::StepComplete;
        // Before initialization ends the model itself may be rebuilt from the inputs.
        self.s.outputs_stale |= feeds_outputs | !after_init;
        if !parameters {
            // Inputs only (a master's every step): nothing else to do.
            for (&vr, &x) in vrs.iter().zip(xs) {
                self.s.values.real[vr as usize] = x;
                if after_init {
                    self.s.values.set_after_init[vr as usize] = true;
                }
            }
            return Ok(fmi2Status::fmi2OK);
        }
        for (&vr, &x) in vrs.iter().zip(xs) {
            let i = vr as usize;
            if !self.slots[i].parameter {
                self.s.values.real[i] = x;
                self.s.values.set_after_init[i] |= after_init;
                continue;
            }
            let var = self.variable(call, vr, BaseType::Real)?;
            let old = self.s.values.real[i];
            self.s.values.real[i] = x;
            if let Err(e) = self.after_set(var) {
                self.s.values.real[i] = old;
                return Err(format!("{}: {} = {x} refused: {e}", call.name(), var.name));
            }
        }
        Ok(fmi2Status::fmi2OK)
    }

    /// Why `vr = x` was refused, from the rules themselves.
    #[cold]
    fn refusal_real(&self, call: Call, vr: u32, x: f64) -> String {
        let check = || -> Result<(), String> {
            let var = self.variable(call, vr, BaseType::Real)?;
            self.check_settable(call, var)?;
            Self::check_real(call, var, x)
        };
        check().err().unwrap_or_else(|| format!("{}: value reference {vr} = {x} refused", call.name()))
    }

    pub fn set_integer(&mut self, vrs: &[u32], xs: &[i32]) -> CallResult {
        let call = Call::SetInteger;
        for (&vr, &x) in vrs.iter().zip(xs) {
            let var = self.variable(call, vr, BaseType::Integer)?;
            self.check_settable(call, var)?;
            Self::check_integer(call, var, x)?;
        }
        for (&vr, &x) in vrs.iter().zip(xs) {
            let var = self.variable(call, vr, BaseType::Integer)?;
            let i = var.vr as usize;
            let old = self.s.values.integer[i];
            self.s.values.integer[i] = x;
            if let Err(e) = self.after_set(var) {
                self.s.values.integer[i] = old;
                return Err(format!("{}: {} = {x} refused: {e}", call.name(), var.name));
            }
        }
        Ok(fmi2Status::fmi2OK)
    }

    pub fn set_boolean(&mut self, vrs: &[u32], xs: &[bool]) -> CallResult {
        let call = Call::SetBoolean;
        for &vr in vrs {
            let var = self.variable(call, vr, BaseType::Boolean)?;
            self.check_settable(call, var)?;
        }
        for (&vr, &x) in vrs.iter().zip(xs) {
            let var = self.variable(call, vr, BaseType::Boolean)?;
            let i = var.vr as usize;
            let old = self.s.values.boolean[i];
            self.s.values.boolean[i] = x;
            if let Err(e) = self.after_set(var) {
                self.s.values.boolean[i] = old;
                return Err(format!("{}: {} = {x} refused: {e}", call.name(), var.name));
            }
        }
        Ok(fmi2Status::fmi2OK)
    }

    pub fn set_string(&mut self, vrs: &[u32], xs: &[String]) -> CallResult {
        let call = Call::SetString;
        for &vr in vrs {
            let var = self.variable(call, vr, BaseType::String)?;
            self.check_settable(call, var)?;
        }
        for (&vr, x) in vrs.iter().zip(xs) {
            let var = self.variable(call, vr, BaseType::String)?;
            let i = var.vr as usize;
            let old = std::mem::replace(&mut self.s.values.string[i], x.clone());
            if let Err(e) = self.after_set(var) {
                self.s.values.string[i] = old;
                return Err(format!("{}: {} = {x:?} refused: {e}", call.name(), var.name));
            }
        }
        Ok(fmi2Status::fmi2OK)
    }

    /// Brings outputs and calculated parameters up to date before a get.
    fn refresh(&mut self, call: Call) -> Result<(), String> {
        if !self.s.outputs_stale {
            return Ok(());
        }
        match self.s.state {
            State::InitializationMode => self.build_for_initialization(call)?,
            State::StepComplete => {}
            // Terminated, Error, ...: report the last values computed.
            _ => return Ok(()),
        }
        if let Some(m) = self.s.model.as_mut() {
            m.calculate(&mut self.s.values);
            self.check_outputs_finite(call)?;
            self.s.outputs_stale = false;
        }
        Ok(())
    }

    /// The model for the outputs of initialization mode, if the parameters
    /// changed. Out of line: a model is large (the plant's is 16 kB), and a
    /// frame that holds one would be set up on every get after a step.
    #[cold]
    #[inline(never)]
    fn build_for_initialization(&mut self, call: Call) -> Result<(), String> {
        if self.s.model_stale || self.s.model.is_none() {
            let m = M::new(&self.s.values).map_err(|e| format!("{}: {e}", call.name()))?;
            self.s.model = Some(m);
            self.s.model_stale = false;
        }
        Ok(())
    }

    /// No output is ever handed out non-finite: the step that produced it is
    /// an error, with the inputs that led there.
    #[inline]
    fn check_outputs_finite(&self, call: Call) -> Result<(), String> {
        let v = &self.s.values;
        if self.calculated_runs.iter().all(|&(lo, hi)| all_finite(&v.real[lo..hi])) {
            return Ok(());
        }
        self.non_finite_output(call)
    }

    /// The error for the first non-finite output, naming it and the inputs.
    #[cold]
    #[inline(never)]
    fn non_finite_output(&self, call: Call) -> Result<(), String> {
        let v = &self.s.values;
        let Some(&bad) = self.calculated_reals.iter().find(|&&vr| !v.real[vr as usize].is_finite()) else {
            return Ok(());
        };
        let info = M::info();
        let name = |vr: u32| info.by_vr(vr).map_or("?", |v| v.name);
        let inputs: Vec<String> = info
            .variables
            .iter()
            .filter(|x| x.causality == Causality::Input && x.kind.base_type() == BaseType::Real)
            .map(|x| format!("{} = {:e}", x.name, v.real[x.vr as usize]))
            .collect();
        Err(format!(
            "{}: at t = {} s the output {} = {} is not a finite number (inputs: {}); the model diverged",
            call.name(),
            self.s.time,
            name(bad),
            v.real[bad as usize],
            inputs.join(", ")
        ))
    }

    /// Checks every value reference of a get first, so a refused call writes
    /// nothing, then brings the outputs up to date if any is calculated.
    fn prepare_get(&mut self, call: Call, vrs: &[u32], base: BaseType) -> Result<(), String> {
        let mut calculated = false;
        for &vr in vrs {
            match self.slot(vr, base) {
                Some(s) => calculated |= s.calculated,
                None => return Err(self.variable(call, vr, base).err().unwrap_or_default()),
            }
        }
        if calculated && self.s.outputs_stale {
            self.refresh(call)?;
        }
        Ok(())
    }

    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> CallResult {
        self.prepare_get(Call::GetReal, vrs, BaseType::Real)?;
        for (&vr, o) in vrs.iter().zip(out.iter_mut()) {
            *o = self.s.values.real[vr as usize];
        }
        Ok(fmi2Status::fmi2OK)
    }

    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> CallResult {
        self.prepare_get(Call::GetInteger, vrs, BaseType::Integer)?;
        for (&vr, o) in vrs.iter().zip(out.iter_mut()) {
            *o = self.s.values.integer[vr as usize];
        }
        Ok(fmi2Status::fmi2OK)
    }

    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> CallResult {
        self.prepare_get(Call::GetBoolean, vrs, BaseType::Boolean)?;
        for (&vr, o) in vrs.iter().zip(out.iter_mut()) {
            *o = self.s.values.boolean[vr as usize];
        }
        Ok(fmi2Status::fmi2OK)
    }

    /// The returned pointers stay valid until the next fmi2GetString on this instance.
    pub fn get_string(&mut self, vrs: &[u32]) -> Result<&[CString], String> {
        self.prepare_get(Call::GetString, vrs, BaseType::String)?;
        let mut strings = Vec::with_capacity(vrs.len());
        for &vr in vrs {
            let s = &self.s.values.string[vr as usize];
            strings.push(CString::new(s.replace('\0', " ")).unwrap_or_default());
        }
        self.strings = strings;
        Ok(&self.strings)
    }

    pub fn setup_experiment(&mut self, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> CallResult {
        let name = Call::SetupExperiment.name();
        if let Some(tol) = tolerance.filter(|t| !(t.is_finite() && *t > 0.0)) {
            return Err(format!("{name}: tolerance = {tol} must be a finite number > 0"));
        }
        if !start.is_finite() {
            return Err(format!("{name}: startTime = {start} is not a finite number"));
        }
        if let Some(stop) = stop {
            if !stop.is_finite() || stop < start {
                return Err(format!("{name}: stopTime = {stop} must be finite and >= startTime = {start}"));
            }
        }
        self.s.start_time = start;
        self.s.time = start;
        self.s.elapsed = Elapsed::ZERO;
        self.s.stop_time = stop;
        Ok(fmi2Status::fmi2OK)
    }

    pub fn enter_initialization_mode(&mut self) -> CallResult {
        self.s.state = State::InitializationMode;
        self.s.time = self.s.start_time;
        self.s.elapsed = Elapsed::ZERO;
        self.s.last_step = 0.0;
        self.s.model_stale = true;
        self.s.outputs_stale = true;
        Ok(fmi2Status::fmi2OK)
    }

    pub fn exit_initialization_mode(&mut self) -> CallResult {
        if self.s.model_stale || self.s.model.is_none() {
            let m = M::new(&self.s.values).map_err(|e| format!("{}: {e}", Call::ExitInitializationMode.name()))?;
            self.s.model = Some(m);
            self.s.model_stale = false;
        }
        self.s.state = State::StepComplete;
        self.s.outputs_stale = true;
        Ok(fmi2Status::fmi2OK)
    }

    pub fn do_step(&mut self, t: f64, h: f64) -> CallResult {
        let name = Call::DoStep.name();
        if !(h.is_finite() && h > 0.0) {
            return Err(cold(|| format!("{name}: communicationStepSize = {h} s must be a finite number > 0")));
        }
        if !t.is_finite() || !time_eq(t, self.s.time, self.s.last_step) {
            return Err(cold(|| {
                format!(
                    "{name}: currentCommunicationPoint = {t} s is not the last communication point {} s",
                    self.s.time
                )
            }));
        }
        let end = t + h;
        if end == t {
            return Err(cold(|| format!("{name}: communicationStepSize = {h} s is too small to advance time {t} s")));
        }
        if let Some(stop) = self.s.stop_time {
            if end > stop && !time_eq(end, stop, h) {
                return Err(cold(|| {
                    format!("{name}: a step from {t} s by {h} s ends at {end} s, past the stop time {stop} s")
                }));
            }
        }
        let model = self.s.model.as_mut().expect("a model exists in StepComplete");
        let mut log = CallLog { logger: &self.logger, warned: false };
        let at = StepTime { start: self.s.start_time, elapsed: self.s.elapsed.value() };
        model.do_step(at, h, &self.s.values, &mut log).map_err(|e| cold(|| format!("{name}: {e}")))?;
        let warned = log.warned;
        self.s.elapsed.add(h);
        self.s.last_step = h;
        self.s.time = end;
        self.s.outputs_stale = true;
        Ok(if warned { fmi2Status::fmi2Warning } else { fmi2Status::fmi2OK })
    }

    pub fn terminate(&mut self) -> CallResult {
        self.refresh(Call::Terminate)?;
        self.s.state = State::Terminated;
        Ok(fmi2Status::fmi2OK)
    }

    pub fn reset(&mut self) -> CallResult {
        self.s = Snapshot::fresh();
        self.strings.clear();
        Ok(fmi2Status::fmi2OK)
    }

    pub fn snapshot(&self) -> Snapshot<M> {
        self.s.clone()
    }

    pub fn restore(&mut self, s: &Snapshot<M>) -> CallResult {
        self.s = s.clone();
        Ok(fmi2Status::fmi2OK)
    }
}

/// Whether every value is finite: x · 0 is ±0 for a finite x and NaN for an
/// infinite or NaN one, and a NaN makes the sum NaN. Four sums, so that the
/// compiler packs them (SSE2): the check runs after every calculation.
#[inline]
fn all_finite(xs: &[f64]) -> bool {
    let mut acc = [0.0f64; 4];
    let mut chunks = xs.chunks_exact(4);
    for c in &mut chunks {
        for (a, x) in acc.iter_mut().zip(c) {
            *a += x * 0.0;
        }
    }
    let tail: f64 = chunks.remainder().iter().map(|x| x * 0.0).sum();
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail == 0.0
}

#[cfg(test)]
mod tests {
    use super::all_finite;

    #[test]
    fn all_finite_finds_any_non_finite_value_at_any_position() {
        let finite = [0.0, -0.0, 1.0, -1e308, f64::MAX, f64::MIN_POSITIVE, 5e-324, 3.5, -2.25];
        for n in 0..=finite.len() {
            assert!(all_finite(&finite[..n]), "{n} finite values");
            for at in 0..n {
                for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                    let mut xs = finite[..n].to_vec();
                    xs[at] = bad;
                    assert!(!all_finite(&xs), "{bad} at {at} of {n}");
                }
            }
        }
    }
}
