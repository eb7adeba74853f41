//! The variable table: the one source of truth for an FMU's interface.
//!
//! Each FMU declares a `static` [`ModelInfo`] whose [`Variable`]s carry explicit,
//! stable value references. The runtime get/set, start values, reset, the
//! `modelDescription.xml` and the GUID are all derived from it.

/// FMI 2.0 causality.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
    Independent,
}

/// FMI 2.0 variability.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

/// FMI 2.0 `initial` attribute.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

/// Type and type-specific attributes of a variable, with its start value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kind {
    Real {
        /// Unit name; must be listed in [`crate::units::UNITS`].
        unit: Option<&'static str>,
        start: Option<f64>,
        min: Option<f64>,
        max: Option<f64>,
    },
    Integer {
        start: Option<i32>,
        min: Option<i32>,
        max: Option<i32>,
    },
    Boolean {
        start: Option<bool>,
    },
    String {
        start: Option<&'static str>,
    },
    /// An enumeration, declared in [`ModelInfo::enumerations`] under `type_name`.
    /// Accessed through the Integer functions, as FMI 2.0 prescribes.
    Enumeration {
        type_name: &'static str,
        start: Option<i32>,
    },
}

/// The four FMI 2.0 base types a value reference is accessed with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BaseType {
    Real,
    Integer,
    Boolean,
    String,
}

impl Kind {
    /// The fmi2Get/Set family this kind is accessed through.
    pub fn base_type(&self) -> BaseType {
        match self {
            Kind::Real { .. } => BaseType::Real,
            Kind::Integer { .. } | Kind::Enumeration { .. } => BaseType::Integer,
            Kind::Boolean { .. } => BaseType::Boolean,
            Kind::String { .. } => BaseType::String,
        }
    }
}

/// One scalar variable of an FMU.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Variable {
    /// Value reference, unique across all types of one FMU, never reused.
    pub vr: u32,
    pub name: &'static str,
    pub kind: Kind,
    pub causality: Causality,
    pub variability: Variability,
    /// `None` leaves the attribute out (the standard's default for the combination).
    pub initial: Option<Initial>,
    /// Names the paper's symbol and equation.
    pub description: &'static str,
    /// For outputs: the names of the inputs this output depends on directly
    /// (ModelStructure/Outputs). `None` omits the attribute (depends on everything).
    pub depends_on: Option<&'static [&'static str]>,
}

/// One item of an enumeration type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EnumItem {
    pub name: &'static str,
    pub value: i32,
    pub description: &'static str,
}

/// An enumeration type (TypeDefinitions/SimpleType/Enumeration).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EnumType {
    pub name: &'static str,
    pub description: &'static str,
    pub items: &'static [EnumItem],
}

impl EnumType {
    pub fn item(&self, value: i32) -> Option<&EnumItem> {
        self.items.iter().find(|i| i.value == value)
    }
}

/// DefaultExperiment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DefaultExperiment {
    pub start_time: f64,
    pub stop_time: f64,
    pub step_size: f64,
}

/// Everything an FMU declares about itself.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelInfo {
    pub model_name: &'static str,
    pub model_identifier: &'static str,
    pub description: &'static str,
    pub author: &'static str,
    pub version: &'static str,
    pub default_experiment: DefaultExperiment,
    pub enumerations: &'static [EnumType],
    pub variables: &'static [Variable],
}

impl ModelInfo {
    /// One of the project's FMUs, named `name` (its model identifier too). They
    /// share the author, the version (the workspace's) and the default
    /// experiment: the paper's 40 s test at the controller's 0.2 ms period.
    pub const fn project(
        name: &'static str,
        description: &'static str,
        enumerations: &'static [EnumType],
        variables: &'static [Variable],
    ) -> ModelInfo {
        ModelInfo {
            model_name: name,
            model_identifier: name,
            description,
            author: "shaketable project",
            version: env!("CARGO_PKG_VERSION"),
            default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 40.0, step_size: 2e-4 },
            enumerations,
            variables,
        }
    }

    pub fn variable(&self, name: &str) -> Option<&Variable> {
        self.variables.iter().find(|v| v.name == name)
    }

    pub fn by_vr(&self, vr: u32) -> Option<&Variable> {
        self.variables.iter().find(|v| v.vr == vr)
    }

    pub fn enumeration(&self, type_name: &str) -> Option<&EnumType> {
        self.enumerations.iter().find(|e| e.name == type_name)
    }
}

/// Log categories every FMU of the project declares, in the names common practice
/// (the Reference FMUs, FMPy) uses.
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    ("logEvents", "Log events and tunable-parameter changes"),
    ("logStatusWarning", "Log messages with status fmi2Warning"),
    ("logStatusDiscard", "Log messages with status fmi2Discard"),
    ("logStatusError", "Log messages with status fmi2Error"),
    ("logStatusFatal", "Log messages with status fmi2Fatal"),
    ("logStatusPending", "Log messages with status fmi2Pending"),
    ("logAll", "Log all messages"),
];
