//! The typed error of a refused parameter, and the requirements it can break.
//!
//! A parameter is named by the field name the physics gives it (the FMU
//! variable name where the two agree, e.g. `K_sv`, `M_b`, `bouc_wen_alpha`;
//! `noise_std`, `t_start`, ... where they do not), so that a front end can
//! rename it to its own variable without reading the message.

use std::fmt;

/// No parameter of a real table comes near this; beyond it products of
/// parameters overflow and the matrix exponential cannot be computed.
pub const MAX_MAGNITUDE: f64 = 1e30;

/// What a parameter's value must satisfy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Requirement {
    /// Finite and within ±[`MAX_MAGNITUDE`].
    Finite,
    /// Finite and > 0.
    Positive,
    /// Finite and ≥ 0.
    NonNegative,
    /// > `bound`; `why` is appended to the message.
    Above { bound: f64, why: &'static str },
    /// In [lo, hi].
    Closed(f64, f64),
    /// In [lo, hi).
    HalfOpen(f64, f64),
    /// A count in lo..=hi.
    Count(usize, usize),
    /// < the parameter `other`, whose value is `value` (same unit).
    Below { other: &'static str, value: f64 },
    /// Together with `other` (value `value`, no unit), satisfies `rule`.
    Together { other: &'static str, value: f64, rule: &'static str },
}

impl Requirement {
    /// The inclusive `(min, max)` an interface can declare for a single
    /// parameter with this requirement: every value it refuses, this
    /// requirement refuses too (a strict bound like > 0 is declared as
    /// min = 0, and 0 is refused when the model is built). `None` for a
    /// relation between parameters.
    pub const fn bounds(self) -> (Option<f64>, Option<f64>) {
        match self {
            Requirement::Finite => (Some(-MAX_MAGNITUDE), Some(MAX_MAGNITUDE)),
            Requirement::Positive | Requirement::NonNegative => (Some(0.0), Some(MAX_MAGNITUDE)),
            Requirement::Above { bound, .. } => (Some(bound), Some(MAX_MAGNITUDE)),
            Requirement::Closed(lo, hi) | Requirement::HalfOpen(lo, hi) => (Some(lo), Some(hi)),
            Requirement::Count(lo, hi) => (Some(lo as f64), Some(hi as f64)),
            Requirement::Below { .. } | Requirement::Together { .. } => (None, None),
        }
    }
}

/// A parameter the physics refuses: which one, its value, and why.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamError {
    /// The field's name (see the module docs).
    pub field: &'static str,
    /// For a per-storey parameter, the storey (1-based): the name is `field_index`.
    pub index: Option<usize>,
    pub value: f64,
    /// Unit of the value in the message ("" for none).
    pub unit: &'static str,
    pub requirement: Requirement,
    /// The value breaks ±[`MAX_MAGNITUDE`] rather than the requirement itself.
    pub too_large: bool,
}

impl ParamError {
    pub(crate) fn new(field: &'static str, value: f64, unit: &'static str, requirement: Requirement) -> Self {
        ParamError { field, index: None, value, unit, requirement, too_large: false }
    }

    /// The message, with every parameter it names renamed by `rename`.
    pub fn message_with(&self, rename: &dyn Fn(&'static str) -> String) -> String {
        Shown { e: self, rename }.to_string()
    }
}

struct Shown<'a> {
    e: &'a ParamError,
    rename: &'a dyn Fn(&'static str) -> String,
}

impl fmt::Display for Shown<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let e = self.e;
        let name = (self.rename)(e.field);
        match e.index {
            Some(i) => write!(f, "{name}_{i} = {}", e.value)?,
            None => write!(f, "{name} = {}", e.value)?,
        }
        let unit = |f: &mut fmt::Formatter<'_>| if e.unit.is_empty() { Ok(()) } else { write!(f, " {}", e.unit) };
        unit(f)?;
        if !e.value.is_finite() {
            return f.write_str(" must be finite");
        }
        if e.too_large {
            return write!(f, " is beyond ±{MAX_MAGNITUDE:e}, outside what the model can integrate");
        }
        match e.requirement {
            Requirement::Finite => f.write_str(" must be finite"),
            Requirement::Positive => f.write_str(" must be > 0"),
            Requirement::NonNegative => f.write_str(" must be >= 0"),
            Requirement::Above { bound, why } => write!(f, " must be > {bound}{why}"),
            Requirement::Closed(lo, hi) => write!(f, " must be in [{lo}, {hi}]"),
            Requirement::HalfOpen(lo, hi) => write!(f, " must be in [{lo}, {hi})"),
            Requirement::Count(lo, hi) => write!(f, " must be in {lo}..={hi}"),
            Requirement::Below { other, value } => {
                write!(f, " must be < {} = {value}", (self.rename)(other))?;
                unit(f)
            }
            Requirement::Together { other, value, rule } => {
                write!(f, " and {} = {value} must satisfy {rule}", (self.rename)(other))
            }
        }
    }
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        Shown { e: self, rename: &|n| n.to_string() }.fmt(f)
    }
}

impl std::error::Error for ParamError {}

impl From<ParamError> for String {
    fn from(e: ParamError) -> String {
        e.to_string()
    }
}

/// Checks `value` against `requirement` (finite and within ±[`MAX_MAGNITUDE`]
/// first, for every requirement but a relation).
pub(crate) fn check(
    field: &'static str,
    value: f64,
    unit: &'static str,
    requirement: Requirement,
) -> Result<(), ParamError> {
    let err = ParamError::new(field, value, unit, requirement);
    if !value.is_finite() {
        return Err(err);
    }
    if value.abs() > MAX_MAGNITUDE {
        return Err(ParamError { too_large: true, ..err });
    }
    let ok = match requirement {
        Requirement::Finite => true,
        Requirement::Positive => value > 0.0,
        Requirement::NonNegative => value >= 0.0,
        Requirement::Above { bound, .. } => value > bound,
        Requirement::Closed(lo, hi) => (lo..=hi).contains(&value),
        Requirement::HalfOpen(lo, hi) => (lo..hi).contains(&value),
        Requirement::Count(lo, hi) => (lo as f64..=hi as f64).contains(&value),
        Requirement::Below { value: other, .. } => value < other,
        Requirement::Together { .. } => true,
    };
    if ok {
        Ok(())
    } else {
        Err(err)
    }
}
