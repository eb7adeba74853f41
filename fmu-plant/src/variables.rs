//! The variable table of ShakingTable.fmu: the one place its interface is declared.
//!
//! Value references are explicit and stable: a new variable takes a new number,
//! a removed one leaves a hole. A Real parameter of the physics is one row: its
//! value reference, its start value (the physics default), its bounds (the
//! physics requirement) and the field of [`Settings`] it is read into.

use fmi2_shell::model_description::{
    calculated, enumeration, input, integer, output, variable_table, EnumItem, EnumType, ModelInfo,
};
use table_physics::{
    Accelerometer, BoucWen, EnergyDamage, Limits, LinearSpecimen, LoadCell, PlantParams, Requirement, Specimen,
    ACCELEROMETER_DEFAULT, BOUC_WEN_DEFAULT, DEGRADING_SCENARIO, ENERGY_DAMAGE_DEFAULT, LIMITS_DEFAULT,
    LOAD_CELL_DEFAULT, SPECIMEN_3_9HZ, SPECIMEN_6_6HZ, TABLE1,
};

/// Values of the `SpecimenModel` enumeration.
pub const SPECIMEN_NONE: i32 = 1;
pub const SPECIMEN_LINEAR: i32 = 2;
pub const SPECIMEN_DEGRADING: i32 = 3;
pub const SPECIMEN_BOUC_WEN: i32 = 4;
pub const SPECIMEN_EXTERNAL: i32 = 5;

/// Values of the `DegradingMode` enumeration.
pub const DEGRADING_TIME: i32 = 1;
pub const DEGRADING_ENERGY: i32 = 2;

/// Every Real parameter of the physics, in the physics' own structs, plus the
/// specimen's values that [`crate::config`] assembles into a [`Specimen`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    pub table: PlantParams,
    pub limits: Limits,
    pub sensor: Accelerometer,
    pub load_cell: LoadCell,
    pub bouc_wen: BoucWen,
    pub damage: EnergyDamage,
    /// M_b, K_b, C_b of every specimen model.
    pub specimen: LinearSpecimen,
    pub k_b_end: f64,
    pub t_start: f64,
    pub t_end: f64,
}

/// The degrading scenario's window.
const WINDOW: (f64, f64) = match DEGRADING_SCENARIO {
    Specimen::Degrading { t_start, t_end, .. } => (t_start, t_end),
    _ => panic!("DEGRADING_SCENARIO is a degrading specimen"),
};

/// The physics defaults: the start values of the table.
pub const DEFAULTS: Settings = Settings {
    table: TABLE1,
    limits: LIMITS_DEFAULT,
    sensor: ACCELEROMETER_DEFAULT,
    load_cell: LOAD_CELL_DEFAULT,
    bouc_wen: BOUC_WEN_DEFAULT,
    damage: ENERGY_DAMAGE_DEFAULT,
    specimen: SPECIMEN_6_6HZ,
    k_b_end: SPECIMEN_3_9HZ.k_b,
    t_start: WINDOW.0,
    t_end: WINDOW.1,
};

const POSITIVE: (Option<f64>, Option<f64>) = Requirement::Positive.bounds();
const NON_NEGATIVE: (Option<f64>, Option<f64>) = Requirement::NonNegative.bounds();
const FINITE: (Option<f64>, Option<f64>) = Requirement::Finite.bounds();

const FORCE_IN: &[&str] = &["specimen_force_external"];

pub static ENUMERATIONS: &[EnumType] = &[
EnumType {
    name: "SpecimenModel",
    description: "What stands on the table and pushes back on it (the reaction force D of eqs 5-7)",
    items: &[
        EnumItem { name: "none", value: SPECIMEN_NONE, description: "Bare table, D = 0" },
        EnumItem { name: "linear", value: SPECIMEN_LINEAR, description: "SDOF specimen of eqs (6)-(7) with M_b, K_b, C_b" },
        EnumItem {
            name: "degrading",
            value: SPECIMEN_DEGRADING,
            description: "SDOF specimen that loses stiffness: in time (degrading_mode = time: the natural frequency falls linearly from sqrt(K_b/M_b)/2pi to sqrt(K_b_end/M_b)/2pi between degrading_t_start and degrading_t_end) or with dissipated energy (degrading_mode = energy)",
        },
        EnumItem {
            name: "bouc_wen",
            value: SPECIMEN_BOUC_WEN,
            description: "Hysteretic SDOF specimen: D = alpha K_b u + (1 - alpha) K_b u_y z + C_b du/dt, u = Y_t - Y_z, Bouc-Wen z (Wen 1976; Ismail et al. 2009)",
        },
        EnumItem { name: "external", value: SPECIMEN_EXTERNAL, description: "D is the input specimen_force_external (another FMU is the specimen)" },
    ],
},
EnumType {
    name: "DegradingMode",
    description: "What drives the stiffness loss of the degrading specimen",
    items: &[
        EnumItem { name: "time", value: DEGRADING_TIME, description: "Natural frequency falls linearly in time (docs/scenarios.md#the-degrading-specimen)" },
        EnumItem {
            name: "energy",
            value: DEGRADING_ENERGY,
            description: "K_b(E) = K_b (1 - damage_max (1 - exp(-E/damage_energy_ref))), E = integral of C_b (du/dt)^2 dt, the energy the specimen's damper dissipated",
        },
    ],
},
];

variable_table! {
    settings: Settings = DEFAULTS;
    VALVE_COMMAND = 0 => input("valve_command", "V",
        "V_e: controller output driving the servo amplifier, eq (1); held over each step"),
    SPECIMEN_FORCE_EXTERNAL = 1 => input("specimen_force_external", "N",
        "D from outside, eq (5), used when specimen_model = external; positive opposes the table's motion"),
    TABLE_DISPLACEMENT = 10 => output("table_displacement", "m", &[], "Y_t: table displacement, eq (5)"),
    TABLE_VELOCITY = 11 => output("table_velocity", "m/s", &[], "sY_t: table velocity (Y_tv in eq 9)"),
    TABLE_ACCELERATION = 12 => output("table_acceleration", "m/s2", FORCE_IN,
        "s^2 Y_t: true table acceleration (Y_ta), eq (5): (N_t - D)/M_t"),
    TABLE_ACCELERATION_SENSOR = 13 => output("table_acceleration_sensor", "m/s2", FORCE_IN,
        "Accelerometer signal: Y_ta plus the optional noise and drift (equal to table_acceleration by default)"),
    PISTON_DISPLACEMENT = 14 => output("piston_displacement", "m", &[], "Y_p: piston displacement, eq (3)"),
    PISTON_VELOCITY = 15 => output("piston_velocity", "m/s", &[], "sY_p: piston velocity, eq (3)"),
    CYLINDER_PRESSURE = 16 => output("cylinder_pressure", "Pa", &[], "P_m: differential pressure in the cylinder, eq (2)"),
    SPECIMEN_FORCE = 17 => output("specimen_force", "N", FORCE_IN,
        "D: reaction force of the specimen on the table, eq (7); positive opposes the table's motion"),
    SPECIMEN_FORCE_SENSOR = 24 => output("specimen_force_sensor", "N", FORCE_IN,
        "Load-cell reading of D (specimen_force, or specimen_force_external for an external specimen): (1 + load_cell_gain_error) D plus the optional noise; equal to D by default"),
    SPECIMEN_DISPLACEMENT = 18 => output("specimen_displacement", "m", &[], "Y_z: specimen (top mass) displacement, eq (6)"),
    VALVE_FLOW = 19 => output("valve_flow", "m3/s", &[], "Q_m = K_sv w_sv^2/(s^2 + 2 zeta w_sv s + w_sv^2) V_e - C_al P_m: flow into the cylinder, eq (1)"),
    SPECIMEN_STIFFNESS = 20 => output("specimen_stiffness", "N/m", &[],
        "Current specimen stiffness in eq (7): K_b; K_b(t) (degrading, time); K_b (1 - d) (degrading, energy); the tangent dD/du (bouc_wen); 0 for none/external"),
    SPECIMEN_HYSTERESIS = 21 => output("specimen_hysteresis", "", &[], "z: Bouc-Wen hysteretic variable, |z| <= (bouc_wen_beta + bouc_wen_gamma)^(-1/bouc_wen_n) (0 unless bouc_wen)"),
    SPECIMEN_DISSIPATED_ENERGY = 22 => output("specimen_dissipated_energy", "J", &[],
        "E: energy dissipated by the specimen's damper, integral of C_b (du/dt)^2 dt, that drives the damage (0 unless degrading_mode = energy)"),
    SPECIMEN_DAMAGE = 23 => output("specimen_damage", "", &[], "d = damage_max (1 - exp(-E/damage_energy_ref)): stiffness lost, K_b (1 - d) (0 unless degrading_mode = energy)"),
    // Table 1.
    K_SV = 100 => field("K_sv", "m3/(s.V)", table.k_sv, POSITIVE, "K_sv: gain of the power amplifier and servo valve, eq (1); Table 1"),
    OMEGA_SV = 101 => field("omega_sv", "rad/s", table.omega_sv, POSITIVE, "w_sv: natural frequency of the servo valve, eq (1); Table 1"),
    ZETA_SV = 102 => field("zeta_sv", "", table.zeta_sv, POSITIVE, "zeta: damping ratio of the servo valve, eq (1); Table 1"),
    C_AL = 103 => field("C_al", "m3/(Pa.s)", table.c_al, NON_NEGATIVE, "C_al: oil leakage coefficient of the cylinder, eq (1); Table 1 (unit read as m3/(Pa s))"),
    A_A = 104 => field("A_a", "m2", table.a_a, POSITIVE, "A_a: piston area, eqs (2)-(3); Table 1"),
    K_A = 105 => field("K_a", "m3/Pa", table.k_a, POSITIVE, "K_a: oil compliance ('stiffness of piston'), eq (2); Table 1"),
    M_T = 106 => field("M_t", "kg", table.m_t, POSITIVE, "M_t: table mass, eq (5); Table 1"),
    M_A = 107 => field("M_a", "kg", table.m_a, POSITIVE, "M_a: effective piston mass, eq (3); Table 1"),
    C_AF = 108 => field("C_af", "N.s/m", table.c_af, NON_NEGATIVE, "C_af: viscous friction of the piston, eq (3); Table 1"),
    C_J = 109 => field("C_j", "N.s/m", table.c_j, NON_NEGATIVE, "C_j: damping of the hydrostatic coupling, eq (4); Table 1"),
    K_J = 110 => field("K_j", "N/m", table.k_j, POSITIVE, "K_j: stiffness of the hydrostatic coupling, eq (4); Table 1"),
    // Specimen.
    SPECIMEN_MODEL = 200 => enumeration("specimen_model", "SpecimenModel", SPECIMEN_NONE,
        "Specimen model: none (bare table), linear (eqs 6-7), degrading (in time or with energy), bouc_wen (hysteretic), or external (input specimen_force_external)"),
    M_B = 201 => field("M_b", "kg", specimen.m_b, POSITIVE, "M_b: specimen mass, eq (6); Table 1 (M_b1 = M_b2 = M_b3 = 590 kg)"),
    K_B = 202 => field("K_b", "N/m", specimen.k_b, POSITIVE,
        "K_b: specimen stiffness, eq (7); Table 1 K_b2 read as 1.00e6 (docs/paper-reading.md#k_b): the 6.6 Hz specimen. K_b1 = 3.47e5 (3.9 Hz), K_b3 = 4.06e6 (13.2 Hz). For degrading: the undamaged stiffness (before degrading_t_start, or at E = 0); for bouc_wen: the initial (elastic) stiffness"),
    C_B = 203 => field("C_b", "N.s/m", specimen.c_b, NON_NEGATIVE, "C_b: specimen damping, eq (7); Table 1 C_b2 (C_b1 = 28.61, C_b3 = 97.86)"),
    DEGRADING_T_START = 210 => field("degrading_t_start", "s", t_start, FINITE, "Degrading specimen: time since the start time at which the natural frequency starts to fall (docs/scenarios.md#the-degrading-specimen)", as "t_start"),
    DEGRADING_T_END = 211 => field("degrading_t_end", "s", t_end, FINITE, "Degrading specimen: time since the start time at which it reaches sqrt(K_b_end/M_b)/2pi (docs/scenarios.md#the-degrading-specimen)", as "t_end"),
    // Only the end frequency sqrt(K_b_end/M_b)/2pi is checked by the physics: no upper bound.
    K_B_END = 212 => field("K_b_end", "N/m", k_b_end, (Some(0.0), None),
        "Degrading specimen: stiffness from degrading_t_end on; the frequency falls linearly in time in between, K_b(t) = M_b (2 pi f_n(t))^2 (docs/scenarios.md#the-degrading-specimen). Default: Table 1 K_b1"),
    // Bouc-Wen specimen.
    BOUC_WEN_ALPHA = 240 => field("bouc_wen_alpha", "", bouc_wen.alpha, Requirement::Closed(0.0, 1.0).bounds(),
        "Bouc-Wen specimen: alpha, post-yield to elastic stiffness ratio in [0, 1] (1 = linear)"),
    BOUC_WEN_YIELD_DISPLACEMENT = 241 => field("bouc_wen_yield_displacement", "m", bouc_wen.yield_displacement, POSITIVE,
        "Bouc-Wen specimen: u_y, yield displacement; the hysteretic force saturates at (1 - alpha) K_b u_y z_max. Default 2 mm: the 6.6 Hz specimen yields under the docs/test-signal.md test (linear deflection 3.3 mm RMS, 10 mm peak)"),
    BOUC_WEN_BETA = 242 => field("bouc_wen_beta", "", bouc_wen.beta, FINITE,
        "Bouc-Wen specimen: beta in u_y dz/dt = du/dt - beta |du/dt| |z|^(n-1) z - gamma du/dt |z|^n; beta + gamma > 0, beta >= gamma"),
    BOUC_WEN_GAMMA = 243 => field("bouc_wen_gamma", "", bouc_wen.gamma, FINITE,
        "Bouc-Wen specimen: gamma (see bouc_wen_beta); beta = gamma = 0.5 unloads along the elastic slope"),
    BOUC_WEN_N = 244 => field("bouc_wen_n", "", bouc_wen.n, Requirement::Closed(1.0, 100.0).bounds(),
        "Bouc-Wen specimen: n >= 1, sharpness of the transition to yield (large n: bilinear)"),
    // Degrading specimen driven by dissipated energy.
    DEGRADING_MODE = 245 => enumeration("degrading_mode", "DegradingMode", DEGRADING_TIME,
        "Degrading specimen: time (frequency falls linearly between degrading_t_start and degrading_t_end, docs/scenarios.md#the-degrading-specimen) or energy (stiffness falls with the energy its damper dissipated)"),
    // An infinite E_ref (no damage) is allowed: no upper bound.
    DAMAGE_ENERGY_REF = 246 => field("damage_energy_ref", "J", damage.energy_ref, (Some(0.0), None),
        "Degrading specimen, energy mode: E_ref in d = damage_max (1 - exp(-E/E_ref)); the 6.6 Hz specimen's damper dissipates about 35 J (no DOB) to 96 J (DOB) over the docs/test-signal.md test"),
    DAMAGE_MAX = 247 => field("damage_max", "", damage.damage_max, Requirement::HalfOpen(0.0, 1.0).bounds(),
        "Degrading specimen, energy mode: damage reached as E grows without bound, in [0, 1); 0.653 = 1 - K_b1/K_b2 ends the 6.55 Hz specimen at 3.86 Hz as in docs/scenarios.md#the-degrading-specimen"),
    // Limits.
    VALVE_COMMAND_MAX = 220 => field("valve_command_max", "V", limits.valve_command_max, POSITIVE,
        "Servo-amplifier saturation |V_e|; crossing it is logged as a warning. The paper's test needs about 2.5 V peak"),
    STROKE_MAX = 221 => field("stroke_max", "m", limits.stroke_max, POSITIVE,
        "Piston stroke end |Y_p|; crossing it is logged as a warning (the model has no end-stop physics)"),
    // Accelerometer.
    NOISE_STD = 230 => field("accelerometer_noise_std", "m/s2", sensor.noise_std, NON_NEGATIVE, "Accelerometer: standard deviation of its white noise, held over accelerometer_noise_period (0 = off)", as "noise_std"),
    NOISE_SAMPLE_PERIOD = 231 => field("accelerometer_noise_period", "s", sensor.noise_sample_period, POSITIVE, "Accelerometer: period of its noise samples", as "noise_sample_period"),
    NOISE_SEED = 232 => integer("accelerometer_seed", 1, 0, None, "Accelerometer: seed of its noise (ChaCha8), so a run is reproducible"),
    DRIFT_OFFSET = 233 => field("accelerometer_drift_offset", "m/s2", sensor.drift_offset, FINITE, "Accelerometer: constant offset of its signal", as "drift_offset"),
    DRIFT_RATE = 234 => field("accelerometer_drift_rate", "m/s3", sensor.drift_rate, FINITE, "Accelerometer: drift of its signal per second since the start time", as "drift_rate"),
    // Load cell under the specimen; its scale error is kept well inside the physics' > -1.
    LOAD_CELL_GAIN_ERROR = 235 => field("load_cell_gain_error", "", load_cell.gain_error, (Some(-0.5), Some(0.5)),
        "Load cell: relative scale error, the reading is (1 + this) D (0 = exact)"),
    LOAD_CELL_NOISE_STD = 236 => field("load_cell_noise_std", "N", load_cell.noise_std, NON_NEGATIVE,
        "Load cell: standard deviation of its white noise, held over accelerometer_noise_period (0 = off)"),
    LOAD_CELL_SEED = 237 => integer("load_cell_seed", 1, 0, None, "Load cell: seed of its noise, a stream separate from the accelerometer's"),
    // Calculated parameters.
    SPECIMEN_FREQUENCY = 300 => calculated("specimen_frequency", "Hz",
        "sqrt(K_b/M_b)/2pi: natural frequency of the specimen on a fixed base (0 for none/external)"),
    OIL_COLUMN_FREQUENCY = 301 => calculated("oil_column_frequency", "Hz",
        "Natural frequency of the actuator's oil-column mode (oil stiffness A_a^2/K_a in series with the coupling K_j, eqs 1-7 with the valve flow held)"),
}

pub static INFO: ModelInfo = ModelInfo::project(
    "ShakingTable",
    "Electro-hydraulic uni-axial shaking table with specimen (Iwasaki et al., IFAC 2005, eqs 1-7, Table 1)",
    ENUMERATIONS,
    &VARIABLES,
);
