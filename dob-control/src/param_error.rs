//! The typed error of a refused controller parameter. Parameters are named by
//! their FMU variable names (`K_ad`, `Ts`, `dob_A_a`, ...), so the message is
//! the user's as it is.

use crate::params::{num, show, MAX_MAGNITUDE, MIN_MAGNITUDE, MIN_RATE_TIMES_TS};
use std::fmt;

/// What a refused parameter breaks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Rule {
    /// Must be finite.
    Finite,
    /// A non-zero magnitude outside [`MIN_MAGNITUDE`] to [`MAX_MAGNITUDE`].
    Magnitude,
    /// Must be > 0.
    Positive,
    /// Must be ≥ 0.
    NonNegative,
    /// Must be at least this (in the parameter's unit).
    AtLeast(f64),
    /// Must be at most this.
    AtMost(f64),
    /// Must be < the parameter `other` (value `value`, unit `unit`).
    Below {
        /// The other parameter's FMU name.
        other: &'static str,
        /// Its value.
        value: f64,
        /// Its unit.
        unit: &'static str,
    },
    /// A rate so slow that its Tustin section loses its precision at `ts`.
    TooSlow {
        /// The sample period \[s\].
        ts: f64,
        /// The rate times `ts`.
        rate_times_ts: f64,
    },
    /// Must be below the Nyquist frequency π/Ts \[rad/s\].
    BelowNyquist {
        /// π/Ts \[rad/s\].
        nyquist: f64,
    },
    /// A corner that must be > 0 and below the Nyquist frequency 1/(2 Ts) \[Hz\].
    InBand {
        /// 1/(2 Ts) \[Hz\].
        nyquist: f64,
    },
    /// Puts the pole of 1/g_c at s = −2/Ts, where Tustin maps it to z = ∞.
    PoleAtInfinity,
    /// Must be ≤ the parameter `other`.
    AtMostOf {
        /// The other parameter's FMU name.
        other: &'static str,
        /// Its value.
        value: f64,
        /// Its unit.
        unit: &'static str,
    },
    /// Must be > `what` (a quantity named in words), whose value is `value`.
    Above {
        /// What the bound is, e.g. `2·reference_ramp`.
        what: &'static str,
        /// Its value, in the parameter's unit.
        value: f64,
    },
    /// Must be ≤ the Nyquist frequency 1/(2 Ts) \[Hz\].
    AtMostNyquist {
        /// 1/(2 Ts) \[Hz\].
        nyquist: f64,
    },
    /// A record of more samples than the signal generator accepts.
    TooManySamples {
        /// round(duration/Ts).
        samples: f64,
        /// The sample period \[s\].
        ts: f64,
        /// The most accepted.
        max: usize,
    },
    /// A record whose line spacing puts no line in the band.
    NoLines {
        /// The line spacing 1/T_p \[Hz\].
        spacing: f64,
        /// The band's lower edge \[Hz\].
        f_low: f64,
        /// The band's upper edge \[Hz\].
        f_high: f64,
    },
}

/// A parameter the controller refuses: which one, its value, and why.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamError {
    /// The FMU variable name.
    pub field: &'static str,
    /// The refused value (where it is not the parameter itself, the rate the rule is about).
    pub value: f64,
    /// Unit of the value in the message ("" for none).
    pub unit: &'static str,
    /// What it breaks.
    pub rule: Rule,
}

impl ParamError {
    pub(crate) fn new(field: &'static str, value: f64, unit: &'static str, rule: Rule) -> Self {
        ParamError { field, value, unit, rule }
    }
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", show(self.field, self.value, self.unit))?;
        match self.rule {
            Rule::Finite => f.write_str(" must be finite"),
            Rule::Magnitude => write!(
                f,
                " is outside the magnitudes {MIN_MAGNITUDE:e} to {MAX_MAGNITUDE:e} the controller can be discretised with"
            ),
            Rule::Positive => f.write_str(" must be > 0"),
            Rule::NonNegative => f.write_str(" must be ≥ 0"),
            Rule::AtLeast(b) => write!(f, " must be at least {b:e} {}", self.unit),
            Rule::AtMost(b) => write!(f, " must be at most {}", num(b)),
            Rule::Below { other, value, unit } => write!(f, " must be < {}", show(other, value, unit)),
            Rule::TooSlow { ts, rate_times_ts } => write!(
                f,
                " is too slow for Ts = {} s: its rate times Ts is {rate_times_ts:e}, below {MIN_RATE_TIMES_TS:e}",
                num(ts)
            ),
            Rule::BelowNyquist { nyquist } => {
                write!(f, " must be below the Nyquist frequency π/Ts = {} rad/s", num(nyquist))
            }
            Rule::InBand { nyquist } => {
                write!(f, " must be > 0 and below the Nyquist frequency 1/(2 Ts) = {} Hz", num(nyquist))
            }
            Rule::PoleAtInfinity => f.write_str(" puts the pole of 1/g_c at s = −2/Ts"),
            Rule::AtMostOf { other, value, unit } => write!(f, " must be ≤ {}", show(other, value, unit)),
            Rule::Above { what, value } => write!(f, " must be > {what} = {} {}", num(value), self.unit),
            Rule::AtMostNyquist { nyquist } => {
                write!(f, " must be ≤ the Nyquist frequency 1/(2 Ts) = {} Hz", num(nyquist))
            }
            Rule::TooManySamples { samples, ts, max } => {
                write!(f, " gives {} samples at Ts = {} s, more than {max}", num(samples), num(ts))
            }
            Rule::NoLines { spacing, f_low, f_high } => write!(
                f,
                " gives lines every {} Hz, none between reference_f_low = {} Hz and reference_f_high = {} Hz",
                num(spacing),
                num(f_low),
                num(f_high)
            ),
        }
    }
}

impl std::error::Error for ParamError {}

impl From<ParamError> for String {
    fn from(e: ParamError) -> String {
        e.to_string()
    }
}
