//! The variable table of DobController.fmu: the one place its interface is declared.
//!
//! Start values are the `tuned` preset (docs/presets.md); a test checks them against
//! `dob_control::ControllerParams::from_preset(Preset::Tuned)`.

use fmi2_shell::model_description::{
    param, real, Causality::*, DefaultExperiment, EnumItem, EnumType, Kind, ModelInfo, Variability::*, Variable,
};

// Inputs.
pub const ACCELERATION_REFERENCE: u32 = 0;
pub const PISTON_DISPLACEMENT: u32 = 1;
pub const TABLE_ACCELERATION: u32 = 2;
pub const CYLINDER_PRESSURE: u32 = 3;
pub const SPECIMEN_FORCE_MEASURED: u32 = 4;
// Outputs.
pub const VALVE_COMMAND: u32 = 10;
pub const DISPLACEMENT_REFERENCE: u32 = 11;
pub const DISTURBANCE_ESTIMATE: u32 = 12;
pub const DOB_COMMAND: u32 = 13;
pub const ACCELERATION_REFERENCE_USED: u32 = 14;
pub const FEEDBACK_COMMAND: u32 = 15;
// Table 2.
pub const K_AD: u32 = 100;
pub const K_TA: u32 = 101;
pub const K_PR: u32 = 102;
pub const F_P: u32 = 103;
pub const F_TV: u32 = 104;
pub const F_TA: u32 = 105;
pub const F_PR: u32 = 106;
pub const TAU_INT: u32 = 107;
pub const K1: u32 = 108;
pub const K2: u32 = 109;
pub const C: u32 = 110;
pub const B: u32 = 111;
pub const A_I: u32 = 112;
pub const V_I: u32 = 113;
pub const TS: u32 = 114;
// Disturbance observer.
pub const DOB_ENABLED: u32 = 200;
pub const OMEGA_L: u32 = 201;
pub const OMEGA_A: u32 = 202;
pub const OMEGA_B: u32 = 203;
pub const DOB_A_A: u32 = 210;
pub const DOB_M_A: u32 = 211;
pub const DOB_M_T: u32 = 212;
pub const DOB_C_AF: u32 = 213;
pub const DOB_K_SV: u32 = 214;
pub const DOB_OMEGA_SV: u32 = 215;
pub const DOB_ZETA_SV: u32 = 216;
pub const DOB_K_A: u32 = 217;
pub const DOB_C_AL: u32 = 218;
// Force compensators.
pub const COMPENSATOR: u32 = 230;
pub const DOB_C_J: u32 = 231;
pub const DOB_K_J: u32 = 232;
pub const COMPENSATOR_DELAY_SAMPLES: u32 = 233;
pub const LOAD_CELL_Q_F1: u32 = 234;
pub const LOAD_CELL_Q_F2: u32 = 235;
pub const DOB_CORRECTED_Q_F: u32 = 236;
pub const DOB_CORRECTED_PISTON_POLE: u32 = 237;
// Reference.
pub const REFERENCE_SOURCE: u32 = 300;
pub const REFERENCE_SEED: u32 = 301;
pub const REFERENCE_RMS: u32 = 302;
pub const REFERENCE_DURATION: u32 = 303;
pub const REFERENCE_F_LOW: u32 = 304;
pub const REFERENCE_F1: u32 = 305;
pub const REFERENCE_F2: u32 = 306;
pub const REFERENCE_F_HIGH: u32 = 307;
pub const REFERENCE_RAMP: u32 = 308;

/// Values of the `ReferenceSource` enumeration.
pub const SOURCE_EXTERNAL: i32 = 1;
pub const SOURCE_BUILTIN: i32 = 2;

const fn input(vr: u32, name: &'static str, unit: &'static str, description: &'static str) -> Variable {
    real(vr, name, unit, Some(0.0), Input, Continuous, description)
}

/// Outputs are sampled: discrete, held between sample instants.
const fn output(vr: u32, name: &'static str, unit: &'static str, description: &'static str) -> Variable {
    let mut v = real(vr, name, unit, None, Output, Discrete, description);
    v.depends_on = Some(ALL_INPUTS);
    v
}

const ALL_INPUTS: &[&str] = &[
    "acceleration_reference",
    "piston_displacement",
    "table_acceleration",
    "cylinder_pressure",
    "specimen_force_measured",
];

/// A fixed Real parameter with a range.
const fn ranged(
    vr: u32,
    name: &'static str,
    unit: &'static str,
    start: f64,
    min: f64,
    max: f64,
    description: &'static str,
) -> Variable {
    let mut v = param(vr, name, unit, start, description);
    v.kind = Kind::Real { unit: Some(unit), start: Some(start), min: Some(min), max: Some(max) };
    v
}

pub static ENUMERATIONS: &[EnumType] = &[
    EnumType {
    name: "ReferenceSource",
    description: "Where the acceleration reference a_ref comes from",
    items: &[
        EnumItem { name: "external", value: SOURCE_EXTERNAL, description: "The input acceleration_reference" },
        EnumItem {
            name: "builtin",
            value: SOURCE_BUILTIN,
            description: "The paper's Fig. 4 test signal (docs/test-signal.md), generated at initialization from the reference_* parameters",
        },
    ],
    },
    EnumType {
        name: "Compensator",
        description: "What dob_enabled adds to V_e",
        items: &[
            EnumItem { name: "dob", value: 1, description: "The paper's disturbance observer, eqs (17)-(19)" },
            EnumItem {
                name: "dob_corrected",
                value: 2,
                description: "Exact observer D = A_a P_m - g_pm Y_p - M_t Y_ta through Q F (no extra sensor)",
            },
            EnumItem {
                name: "load_cell",
                value: 3,
                description: "Feedforward of specimen_force_measured through Q F (needs a load cell under the specimen)",
            },
        ],
    },
];

pub static VARIABLES: &[Variable] = &[
    input(ACCELERATION_REFERENCE, "acceleration_reference", "m/s2",
        "a_ref: desired table acceleration, used when reference_source = external; R_s = a_ref/(K1 K2), eq (8)"),
    input(PISTON_DISPLACEMENT, "piston_displacement", "m", "Y_p: measured piston displacement, eq (10)"),
    input(TABLE_ACCELERATION, "table_acceleration", "m/s2", "Y_ta: measured table acceleration, eqs (10) and (17)"),
    input(CYLINDER_PRESSURE, "cylinder_pressure", "Pa", "P_m: measured cylinder pressure, eqs (9) and (17)"),
    input(SPECIMEN_FORCE_MEASURED, "specimen_force_measured", "N",
        "D_lc: measured base force of the specimen (load cell), positive when it pushes on the table against its motion; used by compensator = load_cell"),
    output(VALVE_COMMAND, "valve_command", "V",
        "V_e = E - K_pr F_pr P_m + dob_command: the command to the servo amplifier, eq (9) with the DOB (docs/paper-reading.md)"),
    output(DISPLACEMENT_REFERENCE, "displacement_reference", "m", "R = A_I R_a + V_I R_v + R_d: displacement reference, eq (8)"),
    output(DISTURBANCE_ESTIMATE, "disturbance_estimate", "N",
        "G_B D_hat: band-passed estimate of the reaction force, eqs (17) and (19)"),
    output(DOB_COMMAND, "dob_command", "V",
        "G_L N(s)/A_a G_B D_hat: the DOB's term in V_e, eqs (18)-(19) as docs/paper-reading.md reads them; 0 when dob_enabled = false"),
    output(ACCELERATION_REFERENCE_USED, "acceleration_reference_used", "m/s2",
        "a_ref as used at this sample: the input or the built-in signal"),
    output(FEEDBACK_COMMAND, "feedback_command", "V", "E - K_pr F_pr P_m: the state-feedback part of V_e, eqs (9)-(10)"),
    param(K_AD, "K_ad", "V/m", 160.0, "K_ad: displacement conversion gain, eq (10); Table 2 printed 1.60e-2, read as 1.60e2 (docs/paper-reading.md#k_ad)"),
    param(K_TA, "K_ta", "V.s2/m", 0.816, "K_ta: acceleration conversion gain, eq (10); Table 2"),
    param(K_PR, "K_pr", "V/Pa", 4.08e-7, "K_pr: pressure conversion gain, eq (9); Table 2"),
    param(F_P, "F_p", "", 4.0, "F_p: proportional gain, eq (10); Table 2"),
    param(F_TV, "F_tv", "", -0.1, "F_tv: table-velocity feedback gain, eq (10); Table 2 (sign as printed, docs/paper-reading.md#feedback-signs)"),
    param(F_TA, "F_ta", "", 0.035, "F_ta: table-acceleration feedback gain, eq (10); Table 2"),
    param(F_PR, "F_pr", "", 0.09, "F_pr: pressure feedback gain, eq (9); Table 2"),
    param(TAU_INT, "tau_int", "s", 3.18e-2, "tau_int: time constant of the velocity integrator K_ta/(1 + tau_int s), eq (10); Table 2"),
    param(K1, "K1", "", 20.0, "K_1: velocity coefficient of the integral compensation, Fig. 3; Table 2"),
    param(K2, "K2", "", 10.0, "K_2: displacement coefficient of the integral compensation, Fig. 3; Table 2"),
    param(C, "C", "", 0.12, "C: damping coefficient of the compensator, d(s) = s^2 + K1 C s + K1 K2 B (docs/paper-reading.md#compensator-filter); Table 2"),
    param(B, "B", "", 0.025, "B: stiffness coefficient of the compensator; tuned preset 0.025 (paper preset and Table 2: 0.25), docs/presets.md"),
    param(A_I, "A_I", "", 0.0369, "A_I: acceleration gain of eq (8); tuned preset 0.0369 (paper preset and Table 2: 0.008), docs/presets.md"),
    param(V_I, "V_I", "", 0.177, "V_I: velocity gain of eq (8); tuned preset 0.177 (paper preset and Table 2: 0.12), docs/presets.md"),
    param(TS, "Ts", "s", 2e-4, "T_s: sample period of the digital controller; Table 2"),
    Variable {
        vr: DOB_ENABLED,
        name: "dob_enabled",
        kind: Kind::Boolean { start: Some(true) },
        causality: Parameter,
        variability: Tunable,
        initial: None,
        description: "Add the chosen compensator's term to V_e (eq 19 for dob). Tunable: the compensator's filters always run, so switching causes no jump in their state",
        depends_on: None,
    },
    param(OMEGA_L, "omega_l", "rad/s", 2.0 * std::f64::consts::PI * 250.0, "w_l: corner of G_L = (w_l/(s + w_l))^3, eq (19); 2 pi 250"),
    param(OMEGA_A, "omega_a", "rad/s", 2.0 * std::f64::consts::PI * 0.5, "w_a: lower corner of the band-pass G_B, eq (19); 2 pi 0.5"),
    param(OMEGA_B, "omega_b", "rad/s", 2.0 * std::f64::consts::PI * 500.0, "w_b: upper corner of the band-pass G_B, eq (19); 2 pi 500"),
    param(DOB_A_A, "dob_A_a", "m2", 6.18e-3, "Nominal A_a (g_a) of the DOB's model, eqs (17)-(18); Table 1"),
    param(DOB_M_A, "dob_M_a", "kg", 1.90e2, "Nominal M_a of g_pm = M_a s^2 + C_af s, eq (17); Table 1"),
    param(DOB_M_T, "dob_M_t", "kg", 2.70e3, "Nominal M_t of g_tm = M_t s^2, eq (17); Table 1"),
    param(DOB_C_AF, "dob_C_af", "N.s/m", 3.91e3, "Nominal C_af of g_pm, eq (17) as docs/paper-reading.md#g_pm reads Table 3; Table 1"),
    param(DOB_K_SV, "dob_K_sv", "m3/(s.V)", 4.01e-4, "Nominal K_sv of g_sv, eq (18); Table 1"),
    param(DOB_OMEGA_SV, "dob_omega_sv", "rad/s", 3.43e2, "Nominal w_sv of g_sv, eq (18); Table 1"),
    param(DOB_ZETA_SV, "dob_zeta_sv", "", 1.42, "Nominal zeta of g_sv, eq (18); Table 1"),
    param(DOB_K_A, "dob_K_a", "m3/Pa", 1.42e-13, "Nominal K_a of g_k = K_a s + C_al, eq (18); Table 1"),
    param(DOB_C_AL, "dob_C_al", "m3/(Pa.s)", 9.37e-12, "Nominal C_al of g_k, eq (18); Table 1"),
    Variable {
        vr: COMPENSATOR,
        name: "compensator",
        kind: Kind::Enumeration { type_name: "Compensator", start: Some(1) },
        causality: Parameter,
        variability: Fixed,
        initial: None,
        description: "dob: the paper's DOB; dob_corrected: exact observer through Q F; load_cell: measured base force through Q F",
        depends_on: None,
    },
    ranged(DOB_C_J, "dob_C_j", "N.s/m", 5.83e4, 0.0, 1e30,
        "Nominal C_j of the coupling g_c = C_j s + K_j in the force path F (dob_corrected, load_cell); Table 1"),
    ranged(DOB_K_J, "dob_K_j", "N/m", 4.13e8, 1e-30, 1e30,
        "Nominal K_j of the coupling g_c = C_j s + K_j in the force path F (dob_corrected, load_cell); Table 1"),
    Variable {
        vr: COMPENSATOR_DELAY_SAMPLES,
        name: "compensator_delay_samples",
        kind: Kind::Integer { start: Some(0), min: Some(0), max: Some(10) },
        causality: Parameter,
        variability: Fixed,
        initial: None,
        description: "n_d: samples between sampling the inputs and the command acting on the plant, lead tau_d = (n_d + 1/2) Ts in F; 0 for a Gauss-Seidel master, 1 for a clean one-sample delay",
        depends_on: None,
    },
    ranged(LOAD_CELL_Q_F1, "load_cell_q_f1", "Hz", 450.0, 1e-3, 2500.0,
        "load_cell: corner of the first Q factor B(f; 7, 2); below the Nyquist frequency 1/(2 Ts)"),
    ranged(LOAD_CELL_Q_F2, "load_cell_q_f2", "Hz", 700.0, 1e-3, 2500.0,
        "load_cell: corner of the second Q factor B(f; 3, 1); below the Nyquist frequency 1/(2 Ts)"),
    ranged(DOB_CORRECTED_Q_F, "dob_corrected_q_f", "Hz", 120.0, 1e-3, 2500.0,
        "dob_corrected: corner of Q = B(f; 9, 4); above about 150 Hz the observer loop goes unstable"),
    ranged(DOB_CORRECTED_PISTON_POLE, "dob_corrected_piston_pole", "Hz", 1500.0, 1e-3, 2500.0,
        "dob_corrected: double pole on the Y_p channel that makes g_pm = M_a s^2 + C_af s proper"),
    Variable {
        vr: REFERENCE_SOURCE,
        name: "reference_source",
        kind: Kind::Enumeration { type_name: "ReferenceSource", start: Some(SOURCE_BUILTIN) },
        causality: Parameter,
        variability: Fixed,
        initial: None,
        description: "external: the input acceleration_reference; builtin: the Fig. 4 test signal of docs/test-signal.md",
        depends_on: None,
    },
    Variable {
        vr: REFERENCE_SEED,
        name: "reference_seed",
        kind: Kind::Integer { start: Some(1), min: Some(0), max: None },
        causality: Parameter,
        variability: Fixed,
        initial: None,
        description: "Built-in signal: seed of the random phases (ChaCha20); the same seed gives the same signal on every machine",
        depends_on: None,
    },
    param(REFERENCE_RMS, "reference_rms", "m/s2", 1.0, "Built-in signal: RMS before the ramps (docs/test-signal.md: 1.0 m/s2)"),
    param(REFERENCE_DURATION, "reference_duration", "s", 40.0, "Built-in signal: duration; the reference is 0 afterwards (docs/test-signal.md: 40 s)"),
    param(REFERENCE_F_LOW, "reference_f_low", "Hz", 0.5, "Built-in signal: lowest frequency; PSD rises as (f/f1)^2 above it (docs/test-signal.md)"),
    param(REFERENCE_F1, "reference_f1", "Hz", 2.0, "Built-in signal: start of the flat part of the PSD (docs/test-signal.md)"),
    param(REFERENCE_F2, "reference_f2", "Hz", 15.0, "Built-in signal: end of the flat part; PSD falls as (f2/f)^8 above it (docs/test-signal.md)"),
    param(REFERENCE_F_HIGH, "reference_f_high", "Hz", 20.0, "Built-in signal: highest frequency (docs/test-signal.md)"),
    param(REFERENCE_RAMP, "reference_ramp", "s", 2.0, "Built-in signal: length of the raised-cosine ramps at both ends (docs/test-signal.md)"),
];

pub static INFO: ModelInfo = ModelInfo {
    model_name: "DobController",
    model_identifier: "DobController",
    description: "Digital shaking-table controller: integral-compensation feedforward, state feedback and disturbance observer (Iwasaki et al., IFAC 2005, eqs 8-10 and 17-19, Table 2)",
    author: "shaketable project",
    version: env!("CARGO_PKG_VERSION"),
    default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 40.0, step_size: 2e-4 },
    enumerations: ENUMERATIONS,
    variables: VARIABLES,
};
