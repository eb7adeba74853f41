//! The variable table of ShakingTable.fmu: the one place its interface is declared.
//!
//! Value references are explicit and stable: a new variable takes a new number,
//! a removed one leaves a hole.

use fmi2_shell::model_description::{
    param, real, Causality::*, DefaultExperiment, EnumItem, EnumType, Kind, ModelInfo, Variability::*, Variable,
};
use table_physics::{BOUC_WEN_DEFAULT, ENERGY_DAMAGE_DEFAULT, TABLE1};

// Inputs.
pub const VALVE_COMMAND: u32 = 0;
pub const SPECIMEN_FORCE_EXTERNAL: u32 = 1;
// Outputs.
pub const TABLE_DISPLACEMENT: u32 = 10;
pub const TABLE_VELOCITY: u32 = 11;
pub const TABLE_ACCELERATION: u32 = 12;
pub const TABLE_ACCELERATION_SENSOR: u32 = 13;
pub const PISTON_DISPLACEMENT: u32 = 14;
pub const PISTON_VELOCITY: u32 = 15;
pub const CYLINDER_PRESSURE: u32 = 16;
pub const SPECIMEN_FORCE: u32 = 17;
pub const SPECIMEN_DISPLACEMENT: u32 = 18;
pub const VALVE_FLOW: u32 = 19;
pub const SPECIMEN_STIFFNESS: u32 = 20;
pub const SPECIMEN_HYSTERESIS: u32 = 21;
pub const SPECIMEN_DISSIPATED_ENERGY: u32 = 22;
pub const SPECIMEN_DAMAGE: u32 = 23;
pub const SPECIMEN_FORCE_SENSOR: u32 = 24;
// Table 1.
pub const K_SV: u32 = 100;
pub const OMEGA_SV: u32 = 101;
pub const ZETA_SV: u32 = 102;
pub const C_AL: u32 = 103;
pub const A_A: u32 = 104;
pub const K_A: u32 = 105;
pub const M_T: u32 = 106;
pub const M_A: u32 = 107;
pub const C_AF: u32 = 108;
pub const C_J: u32 = 109;
pub const K_J: u32 = 110;
// Specimen.
pub const SPECIMEN_MODEL: u32 = 200;
pub const M_B: u32 = 201;
pub const K_B: u32 = 202;
pub const C_B: u32 = 203;
pub const DEGRADING_T_START: u32 = 210;
pub const DEGRADING_T_END: u32 = 211;
pub const K_B_END: u32 = 212;
// Limits.
pub const VALVE_COMMAND_MAX: u32 = 220;
pub const STROKE_MAX: u32 = 221;
// Accelerometer.
pub const NOISE_STD: u32 = 230;
pub const NOISE_SAMPLE_PERIOD: u32 = 231;
pub const NOISE_SEED: u32 = 232;
pub const DRIFT_OFFSET: u32 = 233;
pub const DRIFT_RATE: u32 = 234;
// Load cell under the specimen.
pub const LOAD_CELL_GAIN_ERROR: u32 = 235;
pub const LOAD_CELL_NOISE_STD: u32 = 236;
pub const LOAD_CELL_SEED: u32 = 237;
// Bouc–Wen specimen.
pub const BOUC_WEN_ALPHA: u32 = 240;
pub const BOUC_WEN_YIELD_DISPLACEMENT: u32 = 241;
pub const BOUC_WEN_BETA: u32 = 242;
pub const BOUC_WEN_GAMMA: u32 = 243;
pub const BOUC_WEN_N: u32 = 244;
// Degrading specimen driven by dissipated energy.
pub const DEGRADING_MODE: u32 = 245;
pub const DAMAGE_ENERGY_REF: u32 = 246;
pub const DAMAGE_MAX: u32 = 247;
// Calculated parameters.
pub const SPECIMEN_FREQUENCY: u32 = 300;
pub const OIL_COLUMN_FREQUENCY: u32 = 301;

/// Values of the `SpecimenModel` enumeration.
pub const SPECIMEN_NONE: i32 = 1;
pub const SPECIMEN_LINEAR: i32 = 2;
pub const SPECIMEN_DEGRADING: i32 = 3;
pub const SPECIMEN_BOUC_WEN: i32 = 4;
pub const SPECIMEN_EXTERNAL: i32 = 5;

/// Values of the `DegradingMode` enumeration.
pub const DEGRADING_TIME: i32 = 1;
pub const DEGRADING_ENERGY: i32 = 2;

const fn output(
    vr: u32,
    name: &'static str,
    unit: &'static str,
    deps: &'static [&'static str],
    description: &'static str,
) -> Variable {
    let mut v = real(vr, name, unit, None, Output, Continuous, description);
    v.depends_on = Some(deps);
    v
}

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

pub static VARIABLES: &[Variable] = &[
    real(VALVE_COMMAND, "valve_command", "V", Some(0.0), Input, Continuous,
        "V_e: controller output driving the servo amplifier, eq (1); held over each step"),
    real(SPECIMEN_FORCE_EXTERNAL, "specimen_force_external", "N", Some(0.0), Input, Continuous,
        "D from outside, eq (5), used when specimen_model = external; positive opposes the table's motion"),
    output(TABLE_DISPLACEMENT, "table_displacement", "m", &[], "Y_t: table displacement, eq (5)"),
    output(TABLE_VELOCITY, "table_velocity", "m/s", &[], "sY_t: table velocity (Y_tv in eq 9)"),
    output(TABLE_ACCELERATION, "table_acceleration", "m/s2", FORCE_IN,
        "s^2 Y_t: true table acceleration (Y_ta), eq (5): (N_t - D)/M_t"),
    output(TABLE_ACCELERATION_SENSOR, "table_acceleration_sensor", "m/s2", FORCE_IN,
        "Accelerometer signal: Y_ta plus the optional noise and drift (equal to table_acceleration by default)"),
    output(PISTON_DISPLACEMENT, "piston_displacement", "m", &[], "Y_p: piston displacement, eq (3)"),
    output(PISTON_VELOCITY, "piston_velocity", "m/s", &[], "sY_p: piston velocity, eq (3)"),
    output(CYLINDER_PRESSURE, "cylinder_pressure", "Pa", &[], "P_m: differential pressure in the cylinder, eq (2)"),
    output(SPECIMEN_FORCE, "specimen_force", "N", FORCE_IN,
        "D: reaction force of the specimen on the table, eq (7); positive opposes the table's motion"),
    output(SPECIMEN_FORCE_SENSOR, "specimen_force_sensor", "N", FORCE_IN,
        "Load-cell reading of D (specimen_force, or specimen_force_external for an external specimen): (1 + load_cell_gain_error) D plus the optional noise; equal to D by default"),
    output(SPECIMEN_DISPLACEMENT, "specimen_displacement", "m", &[], "Y_z: specimen (top mass) displacement, eq (6)"),
    output(VALVE_FLOW, "valve_flow", "m3/s", &[], "Q_m = K_sv w_sv^2/(s^2 + 2 zeta w_sv s + w_sv^2) V_e - C_al P_m: flow into the cylinder, eq (1)"),
    output(SPECIMEN_STIFFNESS, "specimen_stiffness", "N/m", &[],
        "Current specimen stiffness in eq (7): K_b; K_b(t) (degrading, time); K_b (1 - d) (degrading, energy); the tangent dD/du (bouc_wen); 0 for none/external"),
    output(SPECIMEN_HYSTERESIS, "specimen_hysteresis", "", &[], "z: Bouc-Wen hysteretic variable, |z| <= (bouc_wen_beta + bouc_wen_gamma)^(-1/bouc_wen_n) (0 unless bouc_wen)"),
    output(SPECIMEN_DISSIPATED_ENERGY, "specimen_dissipated_energy", "J", &[],
        "E: energy dissipated by the specimen's damper, integral of C_b (du/dt)^2 dt, that drives the damage (0 unless degrading_mode = energy)"),
    output(SPECIMEN_DAMAGE, "specimen_damage", "", &[], "d = damage_max (1 - exp(-E/damage_energy_ref)): stiffness lost, K_b (1 - d) (0 unless degrading_mode = energy)"),
    param(K_SV, "K_sv", "m3/(s.V)", TABLE1.k_sv, "K_sv: gain of the power amplifier and servo valve, eq (1); Table 1"),
    param(OMEGA_SV, "omega_sv", "rad/s", TABLE1.omega_sv, "w_sv: natural frequency of the servo valve, eq (1); Table 1"),
    param(ZETA_SV, "zeta_sv", "", TABLE1.zeta_sv, "zeta: damping ratio of the servo valve, eq (1); Table 1"),
    param(C_AL, "C_al", "m3/(Pa.s)", TABLE1.c_al, "C_al: oil leakage coefficient of the cylinder, eq (1); Table 1 (unit read as m3/(Pa s))"),
    param(A_A, "A_a", "m2", TABLE1.a_a, "A_a: piston area, eqs (2)-(3); Table 1"),
    param(K_A, "K_a", "m3/Pa", TABLE1.k_a, "K_a: oil compliance ('stiffness of piston'), eq (2); Table 1"),
    param(M_T, "M_t", "kg", TABLE1.m_t, "M_t: table mass, eq (5); Table 1"),
    param(M_A, "M_a", "kg", TABLE1.m_a, "M_a: effective piston mass, eq (3); Table 1"),
    param(C_AF, "C_af", "N.s/m", TABLE1.c_af, "C_af: viscous friction of the piston, eq (3); Table 1"),
    param(C_J, "C_j", "N.s/m", TABLE1.c_j, "C_j: damping of the hydrostatic coupling, eq (4); Table 1"),
    param(K_J, "K_j", "N/m", TABLE1.k_j, "K_j: stiffness of the hydrostatic coupling, eq (4); Table 1"),
    Variable {
        vr: SPECIMEN_MODEL,
        name: "specimen_model",
        kind: Kind::Enumeration { type_name: "SpecimenModel", start: Some(SPECIMEN_NONE) },
        causality: Parameter,
        variability: Fixed,
        initial: None,
        description: "Specimen model: none (bare table), linear (eqs 6-7), degrading (in time or with energy), bouc_wen (hysteretic), or external (input specimen_force_external)",
        depends_on: None,
    },
    param(M_B, "M_b", "kg", 590.0, "M_b: specimen mass, eq (6); Table 1 (M_b1 = M_b2 = M_b3 = 590 kg)"),
    param(K_B, "K_b", "N/m", 1.00e6,
        "K_b: specimen stiffness, eq (7); Table 1 K_b2 read as 1.00e6 (docs/paper-reading.md#k_b): the 6.6 Hz specimen. K_b1 = 3.47e5 (3.9 Hz), K_b3 = 4.06e6 (13.2 Hz). For degrading: the undamaged stiffness (before degrading_t_start, or at E = 0); for bouc_wen: the initial (elastic) stiffness"),
    param(C_B, "C_b", "N.s/m", 48.71, "C_b: specimen damping, eq (7); Table 1 C_b2 (C_b1 = 28.61, C_b3 = 97.86)"),
    param(DEGRADING_T_START, "degrading_t_start", "s", 8.0, "Degrading specimen: time since the start time at which the natural frequency starts to fall (docs/scenarios.md#the-degrading-specimen)"),
    param(DEGRADING_T_END, "degrading_t_end", "s", 32.0, "Degrading specimen: time since the start time at which it reaches sqrt(K_b_end/M_b)/2pi (docs/scenarios.md#the-degrading-specimen)"),
    param(K_B_END, "K_b_end", "N/m", 3.47e5,
        "Degrading specimen: stiffness from degrading_t_end on; the frequency falls linearly in time in between, K_b(t) = M_b (2 pi f_n(t))^2 (docs/scenarios.md#the-degrading-specimen). Default: Table 1 K_b1"),
    param(BOUC_WEN_ALPHA, "bouc_wen_alpha", "", BOUC_WEN_DEFAULT.alpha,
        "Bouc-Wen specimen: alpha, post-yield to elastic stiffness ratio in [0, 1] (1 = linear)"),
    param(BOUC_WEN_YIELD_DISPLACEMENT, "bouc_wen_yield_displacement", "m", BOUC_WEN_DEFAULT.yield_displacement,
        "Bouc-Wen specimen: u_y, yield displacement; the hysteretic force saturates at (1 - alpha) K_b u_y z_max. Default 2 mm: the 6.6 Hz specimen yields under the docs/test-signal.md test (linear deflection 3.3 mm RMS, 10 mm peak)"),
    param(BOUC_WEN_BETA, "bouc_wen_beta", "", BOUC_WEN_DEFAULT.beta,
        "Bouc-Wen specimen: beta in u_y dz/dt = du/dt - beta |du/dt| |z|^(n-1) z - gamma du/dt |z|^n; beta + gamma > 0, beta >= gamma"),
    param(BOUC_WEN_GAMMA, "bouc_wen_gamma", "", BOUC_WEN_DEFAULT.gamma,
        "Bouc-Wen specimen: gamma (see bouc_wen_beta); beta = gamma = 0.5 unloads along the elastic slope"),
    param(BOUC_WEN_N, "bouc_wen_n", "", BOUC_WEN_DEFAULT.n,
        "Bouc-Wen specimen: n >= 1, sharpness of the transition to yield (large n: bilinear)"),
    Variable {
        vr: DEGRADING_MODE,
        name: "degrading_mode",
        kind: Kind::Enumeration { type_name: "DegradingMode", start: Some(DEGRADING_TIME) },
        causality: Parameter,
        variability: Fixed,
        initial: None,
        description: "Degrading specimen: time (frequency falls linearly between degrading_t_start and degrading_t_end, docs/scenarios.md#the-degrading-specimen) or energy (stiffness falls with the energy its damper dissipated)",
        depends_on: None,
    },
    param(DAMAGE_ENERGY_REF, "damage_energy_ref", "J", ENERGY_DAMAGE_DEFAULT.energy_ref,
        "Degrading specimen, energy mode: E_ref in d = damage_max (1 - exp(-E/E_ref)); the 6.6 Hz specimen's damper dissipates about 35 J (no DOB) to 96 J (DOB) over the docs/test-signal.md test"),
    param(DAMAGE_MAX, "damage_max", "", ENERGY_DAMAGE_DEFAULT.damage_max,
        "Degrading specimen, energy mode: damage reached as E grows without bound, in [0, 1); 0.653 = 1 - K_b1/K_b2 ends the 6.55 Hz specimen at 3.86 Hz as in docs/scenarios.md#the-degrading-specimen"),
    param(VALVE_COMMAND_MAX, "valve_command_max", "V", 10.0,
        "Servo-amplifier saturation |V_e|; crossing it is logged as a warning. The paper's test needs about 2.5 V peak"),
    param(STROKE_MAX, "stroke_max", "m", 0.25,
        "Piston stroke end |Y_p|; crossing it is logged as a warning (the model has no end-stop physics)"),
    param(NOISE_STD, "accelerometer_noise_std", "m/s2", 0.0, "Accelerometer: standard deviation of its white noise, held over accelerometer_noise_period (0 = off)"),
    param(NOISE_SAMPLE_PERIOD, "accelerometer_noise_period", "s", 2e-4, "Accelerometer: period of its noise samples"),
    Variable {
        vr: NOISE_SEED,
        name: "accelerometer_seed",
        kind: Kind::Integer { start: Some(1), min: Some(0), max: None },
        causality: Parameter,
        variability: Fixed,
        initial: None,
        description: "Accelerometer: seed of its noise (ChaCha8), so a run is reproducible",
        depends_on: None,
    },
    param(DRIFT_OFFSET, "accelerometer_drift_offset", "m/s2", 0.0, "Accelerometer: constant offset of its signal"),
    param(DRIFT_RATE, "accelerometer_drift_rate", "m/s3", 0.0, "Accelerometer: drift of its signal per second since the start time"),
    Variable {
        vr: LOAD_CELL_GAIN_ERROR,
        name: "load_cell_gain_error",
        kind: Kind::Real { unit: None, start: Some(0.0), min: Some(-0.5), max: Some(0.5) },
        causality: Parameter,
        variability: Fixed,
        initial: None,
        description: "Load cell: relative scale error, the reading is (1 + this) D (0 = exact)",
        depends_on: None,
    },
    Variable {
        vr: LOAD_CELL_NOISE_STD,
        name: "load_cell_noise_std",
        kind: Kind::Real { unit: Some("N"), start: Some(0.0), min: Some(0.0), max: None },
        causality: Parameter,
        variability: Fixed,
        initial: None,
        description: "Load cell: standard deviation of its white noise, held over accelerometer_noise_period (0 = off)",
        depends_on: None,
    },
    Variable {
        vr: LOAD_CELL_SEED,
        name: "load_cell_seed",
        kind: Kind::Integer { start: Some(1), min: Some(0), max: None },
        causality: Parameter,
        variability: Fixed,
        initial: None,
        description: "Load cell: seed of its noise, a stream separate from the accelerometer's",
        depends_on: None,
    },
    real(SPECIMEN_FREQUENCY, "specimen_frequency", "Hz", None, CalculatedParameter, Fixed,
        "sqrt(K_b/M_b)/2pi: natural frequency of the specimen on a fixed base (0 for none/external)"),
    real(OIL_COLUMN_FREQUENCY, "oil_column_frequency", "Hz", None, CalculatedParameter, Fixed,
        "Natural frequency of the actuator's oil-column mode (oil stiffness A_a^2/K_a in series with the coupling K_j, eqs 1-7 with the valve flow held)"),
];

pub static INFO: ModelInfo = ModelInfo {
    model_name: "ShakingTable",
    model_identifier: "ShakingTable",
    description:
        "Electro-hydraulic uni-axial shaking table with specimen (Iwasaki et al., IFAC 2005, eqs 1-7, Table 1)",
    author: "shaketable project",
    version: env!("CARGO_PKG_VERSION"),
    default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 40.0, step_size: 2e-4 },
    enumerations: ENUMERATIONS,
    variables: VARIABLES,
};
