//! One FMU instance: the standard's rules in safe Rust.
//!
//! The C entry points in [`crate::api`] turn pointers into slices and call the
//! methods here. A method returns `Err(message)` for fmi2Error; the entry point
//! logs the message and moves the instance to the Error state.

use crate::ffi::fmi2Status;
use crate::logging::{CallLog, Logger};
use crate::model::{Model, Values};
use crate::states::{Call, State};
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
    pub values: Values,
    pub model: Option<M>,
    /// Parameters changed since `model` was built (initialization mode only).
    pub model_stale: bool,
    /// Inputs changed, or a step was taken, since the outputs were computed.
    pub outputs_stale: bool,
}

impl<M: Model> Snapshot<M> {
    pub fn fresh() -> Self {
        Snapshot {
            state: State::Instantiated,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            values: Values::from_start(M::info()),
            model: None,
            model_stale: true,
            outputs_stale: true,
        }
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
        lo: f64::NEG_INFINITY,
        hi: f64::INFINITY,
    };

    fn of(index: usize, var: &Variable) -> Slot {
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
            lo,
            hi,
        }
    }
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

/// Communication points are compared with this relative tolerance, so that a
/// master computing t = n·h and one summing h both match.
const TIME_TOL: f64 = 1e-9;

fn time_eq(a: f64, b: f64) -> bool {
    (a - b).abs() <= TIME_TOL * a.abs().max(b.abs()).max(1.0)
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
            slots[v.vr as usize] = Slot::of(i, v);
        }
        Instance { logger, s: Snapshot::fresh(), slots, strings: Vec::new() }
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
        for (&vr, &x) in vrs.iter().zip(xs) {
            // `&`, not `&&`: one branch for all four conditions.
            let accepted = self.slot(vr, BaseType::Real).is_some_and(|s| {
                parameters |= s.parameter;
                (s.settable_in & state != 0) & x.is_finite() & (x >= s.lo) & (x <= s.hi)
            });
            if !accepted {
                return Err(self.refusal_real(call, vr, x));
            }
        }
        self.s.outputs_stale = true;
        if !parameters {
            // Inputs only (a master's every step): nothing else to do.
            for (&vr, &x) in vrs.iter().zip(xs) {
                self.s.values.real[vr as usize] = x;
            }
            return Ok(fmi2Status::fmi2OK);
        }
        for (&vr, &x) in vrs.iter().zip(xs) {
            let i = vr as usize;
            if !self.slots[i].parameter {
                self.s.values.real[i] = x;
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
            State::InitializationMode => {
                if self.s.model_stale || self.s.model.is_none() {
                    let m = M::new(&self.s.values, self.s.start_time).map_err(|e| format!("{}: {e}", call.name()))?;
                    self.s.model = Some(m);
                    self.s.model_stale = false;
                }
            }
            State::StepComplete => {}
            // Terminated, Error, ...: report the last values computed.
            _ => return Ok(()),
        }
        if let Some(m) = self.s.model.as_mut() {
            m.calculate(&mut self.s.values);
            self.s.outputs_stale = false;
        }
        Ok(())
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
        self.s.stop_time = stop;
        Ok(fmi2Status::fmi2OK)
    }

    pub fn enter_initialization_mode(&mut self) -> CallResult {
        self.s.state = State::InitializationMode;
        self.s.time = self.s.start_time;
        self.s.model_stale = true;
        self.s.outputs_stale = true;
        Ok(fmi2Status::fmi2OK)
    }

    pub fn exit_initialization_mode(&mut self) -> CallResult {
        if self.s.model_stale || self.s.model.is_none() {
            let m = M::new(&self.s.values, self.s.start_time)
                .map_err(|e| format!("{}: {e}", Call::ExitInitializationMode.name()))?;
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
            return Err(format!("{name}: communicationStepSize = {h} s must be a finite number > 0"));
        }
        if !t.is_finite() || !time_eq(t, self.s.time) {
            return Err(format!(
                "{name}: currentCommunicationPoint = {t} s is not the last communication point {} s",
                self.s.time
            ));
        }
        let end = t + h;
        if end == t {
            return Err(format!("{name}: communicationStepSize = {h} s is too small to advance time {t} s"));
        }
        if let Some(stop) = self.s.stop_time {
            if end > stop && !time_eq(end, stop) {
                return Err(format!("{name}: a step from {t} s by {h} s ends at {end} s, past the stop time {stop} s"));
            }
        }
        let model = self.s.model.as_mut().expect("a model exists in StepComplete");
        let mut log = CallLog { logger: &self.logger, warned: false };
        model.do_step(t, h, &self.s.values, &mut log).map_err(|e| format!("{name}: {e}"))?;
        let warned = log.warned;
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
