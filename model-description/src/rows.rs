//! Row builders the FMUs' tables are written with, and [`variable_table!`],
//! which declares each variable once: its value reference, its row and, for a
//! Real parameter, the field of the model's settings struct it is read into.

use crate::table::{Causality, Initial, Kind, Variability, Variable};

/// A Real variable. Outputs and calculated parameters get `initial="calculated"`;
/// an empty `unit` means dimensionless (no unit attribute).
pub const fn real(
    vr: u32,
    name: &'static str,
    unit: &'static str,
    start: Option<f64>,
    causality: Causality,
    variability: Variability,
    description: &'static str,
) -> Variable {
    let initial = match causality {
        Causality::Output | Causality::CalculatedParameter => Some(Initial::Calculated),
        _ => None,
    };
    Variable {
        vr,
        name,
        kind: Kind::Real { unit: if unit.is_empty() { None } else { Some(unit) }, start, min: None, max: None },
        causality,
        variability,
        initial,
        description,
        depends_on: None,
    }
}

/// A fixed Real parameter with its start value.
pub const fn param(vr: u32, name: &'static str, unit: &'static str, start: f64, description: &'static str) -> Variable {
    real(vr, name, unit, Some(start), Causality::Parameter, Variability::Fixed, description)
}

/// A continuous Real input, 0 until the master sets it.
pub const fn input(vr: u32, name: &'static str, unit: &'static str, description: &'static str) -> Variable {
    real(vr, name, unit, Some(0.0), Causality::Input, Variability::Continuous, description)
}

/// A continuous Real output that depends directly on the inputs named in `deps`.
pub const fn output(
    vr: u32,
    name: &'static str,
    unit: &'static str,
    deps: &'static [&'static str],
    description: &'static str,
) -> Variable {
    let mut v = real(vr, name, unit, None, Causality::Output, Variability::Continuous, description);
    v.depends_on = Some(deps);
    v
}

/// A fixed Real parameter the model calculates from the others.
pub const fn calculated(vr: u32, name: &'static str, unit: &'static str, description: &'static str) -> Variable {
    real(vr, name, unit, None, Causality::CalculatedParameter, Variability::Fixed, description)
}

/// A fixed Integer parameter; `max = None` leaves it unbounded above.
pub const fn integer(
    vr: u32,
    name: &'static str,
    start: i32,
    min: i32,
    max: Option<i32>,
    description: &'static str,
) -> Variable {
    let mut v = param(vr, name, "", 0.0, description);
    v.kind = Kind::Integer { start: Some(start), min: Some(min), max };
    v
}

/// A fixed parameter of the enumeration type `type_name`.
pub const fn enumeration(
    vr: u32,
    name: &'static str,
    type_name: &'static str,
    start: i32,
    description: &'static str,
) -> Variable {
    let mut v = param(vr, name, "", 0.0, description);
    v.kind = Kind::Enumeration { type_name, start: Some(start) };
    v
}

/// A Boolean parameter.
pub const fn boolean(
    vr: u32,
    name: &'static str,
    start: bool,
    variability: Variability,
    description: &'static str,
) -> Variable {
    let mut v = param(vr, name, "", 0.0, description);
    v.kind = Kind::Boolean { start: Some(start) };
    v.variability = variability;
    v
}

impl Variable {
    /// The same variable, sampled: discrete, held between sample instants.
    pub const fn sampled(mut self) -> Variable {
        self.variability = Variability::Discrete;
        self
    }

    /// The same Real variable with the range `[min, max]` (inclusive, as FMI's);
    /// the shell refuses a value outside it at the set.
    pub const fn bounded(mut self, (min, max): (Option<f64>, Option<f64>)) -> Variable {
        if let Kind::Real { unit, start, .. } = self.kind {
            self.kind = Kind::Real { unit, start, min, max };
        }
        self
    }
}

/// One row of a table declared with [`variable_table!`]: the variable and, for
/// a Real parameter kept in a field of the model's settings struct `S`, how the
/// model reads it and the name the model gives that field in its errors.
pub struct Row<S: 'static> {
    pub var: Variable,
    /// Stores a value of the variable into its field of `S`.
    pub read: Option<fn(&mut S, f64)>,
    /// The field's name in the model's parameter errors (the FMU name if the
    /// model uses it too).
    pub field: &'static str,
}

impl<S> Row<S> {
    /// A row the model reads by value reference.
    pub const fn plain(var: Variable) -> Row<S> {
        Row { var, read: None, field: var.name }
    }
}

/// The variables of `rows`, in order: the `variables` of the table's [`crate::ModelInfo`].
pub const fn variables<S, const N: usize>(rows: &[Row<S>; N]) -> [Variable; N] {
    let mut out = [Variable::PLACEHOLDER; N];
    let mut i = 0;
    while i < N {
        out[i] = rows[i].var;
        i += 1;
    }
    out
}

/// Stores every Real parameter of `rows` that has a field into `settings`;
/// `value(vr)` is its current value.
pub fn read_fields<S>(rows: &[Row<S>], settings: &mut S, value: impl Fn(u32) -> f64) {
    for row in rows {
        if let Some(read) = row.read {
            read(settings, value(row.var.vr));
        }
    }
}

/// The FMU variable whose field the model calls `field` in its errors.
pub fn variable_of_field<S>(rows: &[Row<S>], field: &str) -> Option<&'static str> {
    rows.iter().find(|r| r.field == field).map(|r| r.var.name)
}

impl Variable {
    /// Fills an array before [`variables`] overwrites it; never in a table.
    const PLACEHOLDER: Variable = param(u32::MAX, "", "", 0.0, "");
}

/// Declares an FMU's variable table once. Each row
/// `NAME = vr => builder(args)` declares `pub const NAME: u32 = vr` and the
/// row `builder(NAME, args)` (a `.method(..)` chain after it, e.g.
/// `.sampled()`, applies to the variable); the row
/// `NAME = vr => field("name", "unit", path.to.field, bounds, "description")`
/// declares a fixed Real parameter whose start value is `defaults.path.to.field`,
/// whose `(min, max)` are `bounds`, and which [`read_fields`] stores into
/// `path.to.field` of the settings; `..., "description", as "x")` adds that the
/// model names the field `x` in its errors. Emits `ROWS` and `VARIABLES`.
#[macro_export]
macro_rules! variable_table {
    (settings: $S:ty = $defaults:expr;
     $( $(#[$m:meta])* $name:ident = $vr:literal => $b:ident ( $($a:tt)* ) $(. $f:ident ( $($fa:tt)* ))* ),* $(,)?) => {
        $( $(#[$m])* pub const $name: u32 = $vr; )*
        const ROW_COUNT: usize = [$($vr),*].len();
        /// Every row of the table, in the order of `modelDescription.xml`.
        pub const ROWS: [$crate::Row<$S>; ROW_COUNT] =
            [$( $crate::variable_table!(@row $S, $defaults, $name, $b ( $($a)* ) $(. $f ( $($fa)* ))*) ),*];
        /// Every variable of the table.
        pub static VARIABLES: [$crate::Variable; ROW_COUNT] = $crate::variables(&ROWS);
    };
    (@row $S:ty, $d:expr, $vr:ident,
     field ($n:expr, $u:expr, $($f:ident).+, $bounds:expr, $desc:expr $(, as $alias:expr)?)) => {
        $crate::Row {
            var: $crate::param($vr, $n, $u, $d.$($f).+, $desc).bounded($bounds),
            read: Some(|s: &mut $S, x: f64| s.$($f).+ = x),
            field: $crate::variable_table!(@alias $n $(, $alias)?),
        }
    };
    (@row $S:ty, $d:expr, $vr:ident, $b:ident ( $($a:tt)* ) $(. $f:ident ( $($fa:tt)* ))*) => {
        $crate::Row::plain($b($vr, $($a)*) $(. $f ( $($fa)* ))*)
    };
    (@alias $n:expr) => { $n };
    (@alias $n:expr, $alias:expr) => { $alias };
}
