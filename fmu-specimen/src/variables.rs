//! The variable table of Specimen.fmu: the one place its interface is declared.
//!
//! FMI 2.0 has no arrays, so every storey quantity is one variable per storey
//! up to [`MAX_STOREYS`]: `m_3`, `k_3`, `storey_drift_3`, … Storey k (1-based)
//! has value reference `BASE + k − 1` for each block below; only storeys
//! 1..`storeys` are simulated, the others' parameters are ignored and their
//! outputs are 0. Value references are explicit and stable. A Real
//! parameter's row also says which field of [`Settings`] the model reads it
//! into (the storey's own for the per-storey ones), as `variable_table!` rows do.

use fmi2_shell::model_description::{
    calculated, enumeration, input, integer, output, param, variables, EnumItem, EnumType, ModelInfo, Row, Variable,
};
pub use table_physics::MAX_STOREYS;
use table_physics::{BoucWen, Requirement, Storey, BOUC_WEN_DEFAULT, STOREY_6_6HZ};

/// The bounds of the physics' requirements ([`table_physics::Building::validate`]).
const POSITIVE: (Option<f64>, Option<f64>) = Requirement::Positive.bounds();
const NON_NEGATIVE: (Option<f64>, Option<f64>) = Requirement::NonNegative.bounds();
const FINITE: (Option<f64>, Option<f64>) = Requirement::Finite.bounds();

// Inputs.
/// Input `table_displacement` \[m\].
pub const TABLE_DISPLACEMENT: u32 = 0;
/// Input `table_velocity` \[m/s\].
pub const TABLE_VELOCITY: u32 = 1;
/// Input `table_acceleration` \[m/s²\].
pub const TABLE_ACCELERATION: u32 = 2;
// Outputs.
/// Output `base_force` \[N\].
pub const BASE_FORCE: u32 = 10;
/// First of `storey_drift_1..10` \[m\]: `storey_drift_k` = STOREY_DRIFT + k − 1,
/// and so on for each per-storey block.
pub const STOREY_DRIFT: u32 = 20;
/// First of `storey_force_1..10` \[N\].
pub const STOREY_FORCE: u32 = 30;
/// First of `floor_displacement_1..10` \[m\].
pub const FLOOR_DISPLACEMENT: u32 = 40;
/// First of `floor_acceleration_1..10` \[m/s²\].
pub const FLOOR_ACCELERATION: u32 = 50;
/// First of `storey_hysteresis_1..10` \[-\].
pub const STOREY_HYSTERESIS: u32 = 60;
// Parameters.
/// Parameter `storeys` (Integer, 1..10).
pub const STOREYS: u32 = 100;
/// Parameter `storey_model` (enumeration `StoreyModel`).
pub const STOREY_MODEL: u32 = 101;
/// Parameter `bouc_wen_alpha`.
pub const BOUC_WEN_ALPHA: u32 = 102;
/// Parameter `bouc_wen_beta`.
pub const BOUC_WEN_BETA: u32 = 103;
/// Parameter `bouc_wen_gamma`.
pub const BOUC_WEN_GAMMA: u32 = 104;
/// Parameter `bouc_wen_n`.
pub const BOUC_WEN_N: u32 = 105;
/// First of `m_1..10` \[kg\].
pub const MASS: u32 = 110;
/// First of `k_1..10` \[N/m\].
pub const STIFFNESS: u32 = 120;
/// First of `c_1..10` \[N·s/m\].
pub const DAMPING: u32 = 130;
/// First of `yield_drift_1..10` \[m\].
pub const YIELD_DRIFT: u32 = 140;
// Calculated parameters.
/// First of the calculated `mode_frequency_1..10` \[Hz\].
pub const MODE_FREQUENCY: u32 = 300;

/// Values of the `StoreyModel` enumeration.
/// `StoreyModel.linear`.
pub const STOREY_LINEAR: i32 = 1;
/// `StoreyModel.bouc_wen`.
pub const STOREY_BOUC_WEN: i32 = 2;

/// The storey-1 outputs see the table directly (its drift is x_1 − Y_t);
/// no output depends on `table_acceleration`, which only drives the step.
const TABLE_DV: &[&str] = &["table_displacement", "table_velocity"];
const TABLE_D: &[&str] = &["table_displacement"];
const fn first(k: u32, deps: &'static [&'static str]) -> &'static [&'static str] {
    if k == 0 {
        deps
    } else {
        &[]
    }
}

/// The enumeration types of the table.
pub static ENUMERATIONS: &[EnumType] = &[EnumType {
    name: "StoreyModel",
    description: "Constitutive law of every storey's columns",
    items: &[
        EnumItem { name: "linear", value: STOREY_LINEAR, description: "V_k = k_k drift + c_k d(drift)/dt" },
        EnumItem {
            name: "bouc_wen",
            value: STOREY_BOUC_WEN,
            description: "V_k = alpha k_k drift + (1 - alpha) k_k yield_drift_k z_k + c_k d(drift)/dt, Bouc-Wen z_k (Wen 1976; Ismail et al. 2009)",
        },
    ],
}];

/// Every Real parameter of the building, in the physics' own structs: the
/// storeys' (their `hysteresis` unused) and their yield drifts, and the
/// Bouc–Wen shape all storeys share (its `yield_displacement` unused).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    pub storeys: [Storey; MAX_STOREYS],
    pub yield_drift: [f64; MAX_STOREYS],
    pub bouc_wen: BoucWen,
}

/// The physics defaults: the start values of the table.
pub const DEFAULTS: Settings = Settings {
    storeys: [STOREY_6_6HZ; MAX_STOREYS],
    yield_drift: [BOUC_WEN_DEFAULT.yield_displacement; MAX_STOREYS],
    bouc_wen: BOUC_WEN_DEFAULT,
};

/// A Real parameter read into the field `[path]` of [`Settings`], its start
/// value the default there.
macro_rules! field {
    ($vr:expr, $name:expr, $unit:expr, [$($path:tt)+], $bounds:expr, $desc:expr) => {
        Row {
            var: param($vr, $name, $unit, DEFAULTS.$($path)+, $desc).bounded($bounds),
            read: Some(|s: &mut Settings, x: f64| s.$($path)+ = x),
            field: $name,
        }
    };
}

/// Rows 10 + 10 per storey.
const ROW_COUNT: usize = 10 + 10 * MAX_STOREYS;

/// Every row; the per-storey ones come from one macro arm per storey.
macro_rules! table {
    ($($s:literal => $k:literal),* $(,)?) => {
        [
            Row::plain(input(TABLE_DISPLACEMENT, "table_displacement", "m", "Y_t: table displacement (ShakingTable.table_displacement); the base of storey 1")),
            Row::plain(input(TABLE_VELOCITY, "table_velocity", "m/s", "dY_t/dt: table velocity (ShakingTable.table_velocity)")),
            Row::plain(input(TABLE_ACCELERATION, "table_acceleration", "m/s2",
                "d2Y_t/dt2: table acceleration (ShakingTable.table_acceleration); over a step the table moves as Y + dY/dt tau + d2Y/dt2 tau^2/2 from the inputs at its start")),
            Row::plain(output(BASE_FORCE, "base_force", "N", TABLE_DV,
                "D = -V_1: force of the building on the table, positive opposing its motion (the sign of ShakingTable.specimen_force, eq 7); connect to ShakingTable.specimen_force_external")),
            Row::plain(integer(STOREYS, "storeys", 1, 1, Some(MAX_STOREYS as i32), "N: number of storeys (floors above the table), 1..10; storeys above N are ignored")),
            Row::plain(enumeration(STOREY_MODEL, "storey_model", "StoreyModel", STOREY_LINEAR,
                "Law of every storey: linear (spring and damper) or bouc_wen (hysteretic spring with yield_drift_k and the bouc_wen_* shape)")),
            field!(BOUC_WEN_ALPHA, "bouc_wen_alpha", "", [bouc_wen.alpha], Requirement::Closed(0.0, 1.0).bounds(),
                "Bouc-Wen storeys: alpha, post-yield to elastic stiffness ratio in [0, 1]"),
            field!(BOUC_WEN_BETA, "bouc_wen_beta", "", [bouc_wen.beta], FINITE,
                "Bouc-Wen storeys: beta in yield_drift dz/dt = d(drift)/dt - beta |d(drift)/dt| |z|^(n-1) z - gamma d(drift)/dt |z|^n; beta + gamma > 0, beta >= gamma"),
            field!(BOUC_WEN_GAMMA, "bouc_wen_gamma", "", [bouc_wen.gamma], FINITE, "Bouc-Wen storeys: gamma (see bouc_wen_beta)"),
            field!(BOUC_WEN_N, "bouc_wen_n", "", [bouc_wen.n], Requirement::Closed(1.0, 100.0).bounds(),
                "Bouc-Wen storeys: n >= 1, sharpness of the transition to yield"),
            $(
                field!(MASS + $k, concat!("m_", $s), "kg", [storeys[$k].mass], POSITIVE,
                    concat!("m_", $s, ": mass of floor ", $s, " (on top of storey ", $s, "); default M_b of Table 1")),
                field!(STIFFNESS + $k, concat!("k_", $s), "N/m", [storeys[$k].stiffness], POSITIVE,
                    concat!("k_", $s, ": stiffness of storey ", $s, " (initial, for bouc_wen); default K_b2 of Table 1 read as 1.00e6 (docs/paper-reading.md#k_b)")),
                field!(DAMPING + $k, concat!("c_", $s), "N.s/m", [storeys[$k].damping], NON_NEGATIVE,
                    concat!("c_", $s, ": damping of storey ", $s, "; default C_b2 of Table 1")),
                field!(YIELD_DRIFT + $k, concat!("yield_drift_", $s), "m", [yield_drift[$k]], POSITIVE,
                    concat!("u_y of storey ", $s, " (bouc_wen): drift at which it yields; its shear saturates at (1 - alpha) k_", $s, " u_y")),
                Row::plain(output(STOREY_DRIFT + $k, concat!("storey_drift_", $s), "m", first($k, TABLE_D),
                    concat!("x_", $s, " - x_(", $s, "-1): drift of storey ", $s, " (x_0 = Y_t)"))),
                Row::plain(output(STOREY_FORCE + $k, concat!("storey_force_", $s), "N", first($k, TABLE_DV),
                    concat!("V_", $s, ": shear of storey ", $s, ", positive when it pulls floor ", $s, " back"))),
                Row::plain(output(FLOOR_DISPLACEMENT + $k, concat!("floor_displacement_", $s), "m", &[],
                    concat!("x_", $s, ": absolute displacement of floor ", $s))),
                Row::plain(output(FLOOR_ACCELERATION + $k, concat!("floor_acceleration_", $s), "m/s2", first($k, TABLE_DV),
                    concat!("d2x_", $s, "/dt2 = (V_(", $s, "+1) - V_", $s, ")/m_", $s, ": absolute acceleration of floor ", $s))),
                Row::plain(output(STOREY_HYSTERESIS + $k, concat!("storey_hysteresis_", $s), "", first($k, TABLE_D),
                    concat!("z_", $s, ": Bouc-Wen variable of storey ", $s, " (0 for linear storeys)"))),
                Row::plain(calculated(MODE_FREQUENCY + $k, concat!("mode_frequency_", $s), "Hz",
                    concat!("Undamped natural frequency ", $s, " of the building on a fixed base (0 beyond N)"))),
            )*
        ]
    };
}

/// Every row of Specimen.fmu, in the order of `modelDescription.xml`.
pub const ROWS: [Row<Settings>; ROW_COUNT] =
    table!(1 => 0, 2 => 1, 3 => 2, 4 => 3, 5 => 4, 6 => 5, 7 => 6, 8 => 7, 9 => 8, 10 => 9);

/// Every variable of Specimen.fmu.
pub static VARIABLES: [Variable; ROW_COUNT] = variables(&ROWS);

/// Specimen.fmu's description: what the shell and the XML are built from.
pub static INFO: ModelInfo = ModelInfo::project(
    "Specimen",
    "Specimen on the shaking table: an N-storey shear building (linear or Bouc-Wen storeys) driven by the table's motion; base_force is the reaction D on the table (Iwasaki et al., IFAC 2005, eqs 5-7, generalised)",
    ENUMERATIONS,
    &VARIABLES,
);
