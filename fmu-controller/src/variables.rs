//! The variable table of DobController.fmu: the one place its interface is declared.
//!
//! A Real parameter of the controller is one row: its value reference, its start
//! value (dob-control's default, the `tuned` preset), its bounds and the field of
//! [`Settings`] it is read into.

use dob_control::{ControllerParams, Preset, SignalParams, MAX_MAGNITUDE, SIGNAL_DEFAULT};
use fmi2_shell::model_description::{
    boolean, enumeration, input, integer, output, variable_table, EnumItem, EnumType, ModelInfo, Variability,
};

/// Values of the `ReferenceSource` enumeration.
pub const SOURCE_EXTERNAL: i32 = 1;
pub const SOURCE_BUILTIN: i32 = 2;

/// Every Real parameter of the controller, in dob-control's structs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    pub ctrl: ControllerParams,
    /// The built-in signal; its `ts` is the controller's.
    pub signal: SignalParams,
}

/// dob-control's defaults: the start values of the table.
pub const DEFAULTS: Settings = Settings { ctrl: ControllerParams::from_preset(Preset::Tuned), signal: SIGNAL_DEFAULT };

// The ranges dob-control's checks accept for one parameter alone; the
// relations (omega_a < omega_b, below Nyquist, ...) are checked when the
// controller is built. Inclusive, so a strict > 0 shows as min = 0.
const FINITE: (Option<f64>, Option<f64>) = (Some(-MAX_MAGNITUDE), Some(MAX_MAGNITUDE));
const POSITIVE: (Option<f64>, Option<f64>) = (Some(0.0), Some(MAX_MAGNITUDE));
const NON_NEGATIVE: (Option<f64>, Option<f64>) = POSITIVE;
/// The built-in signal's values are checked finite, with no magnitude limit.
const AT_LEAST_0: (Option<f64>, Option<f64>) = (Some(0.0), None);
/// The force compensators' corners: up to the Nyquist frequency of the default Ts.
const CORNER: (Option<f64>, Option<f64>) = (Some(1e-3), Some(2500.0));

const ALL_INPUTS: &[&str] = &[
    "acceleration_reference",
    "piston_displacement",
    "table_acceleration",
    "cylinder_pressure",
    "specimen_force_measured",
];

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

variable_table! {
    settings: Settings = DEFAULTS;
    ACCELERATION_REFERENCE = 0 => input("acceleration_reference", "m/s2",
        "a_ref: desired table acceleration, used when reference_source = external; R_s = a_ref/(K1 K2), eq (8)"),
    PISTON_DISPLACEMENT = 1 => input("piston_displacement", "m", "Y_p: measured piston displacement, eq (10)"),
    TABLE_ACCELERATION = 2 => input("table_acceleration", "m/s2", "Y_ta: measured table acceleration, eqs (10) and (17)"),
    CYLINDER_PRESSURE = 3 => input("cylinder_pressure", "Pa", "P_m: measured cylinder pressure, eqs (9) and (17)"),
    SPECIMEN_FORCE_MEASURED = 4 => input("specimen_force_measured", "N",
        "D_lc: measured base force of the specimen (load cell), positive when it pushes on the table against its motion; used by compensator = load_cell"),
    // Outputs are sampled: discrete, held between sample instants.
    VALVE_COMMAND = 10 => output("valve_command", "V", ALL_INPUTS,
        "V_e = E - K_pr F_pr P_m + dob_command: the command to the servo amplifier, eq (9) with the DOB (docs/paper-reading.md)").sampled(),
    DISPLACEMENT_REFERENCE = 11 => output("displacement_reference", "m", ALL_INPUTS, "R = A_I R_a + V_I R_v + R_d: displacement reference, eq (8)").sampled(),
    DISTURBANCE_ESTIMATE = 12 => output("disturbance_estimate", "N", ALL_INPUTS,
        "G_B D_hat: band-passed estimate of the reaction force, eqs (17) and (19)").sampled(),
    DOB_COMMAND = 13 => output("dob_command", "V", ALL_INPUTS,
        "G_L N(s)/A_a G_B D_hat: the DOB's term in V_e, eqs (18)-(19) as docs/paper-reading.md reads them; 0 when dob_enabled = false").sampled(),
    ACCELERATION_REFERENCE_USED = 14 => output("acceleration_reference_used", "m/s2", ALL_INPUTS,
        "a_ref as used at this sample: the input or the built-in signal").sampled(),
    FEEDBACK_COMMAND = 15 => output("feedback_command", "V", ALL_INPUTS, "E - K_pr F_pr P_m: the state-feedback part of V_e, eqs (9)-(10)").sampled(),
    // Table 2.
    K_AD = 100 => field("K_ad", "V/m", ctrl.k_ad, FINITE, "K_ad: displacement conversion gain, eq (10); Table 2 printed 1.60e-2, read as 1.60e2 (docs/paper-reading.md#k_ad)"),
    K_TA = 101 => field("K_ta", "V.s2/m", ctrl.k_ta, FINITE, "K_ta: acceleration conversion gain, eq (10); Table 2"),
    K_PR = 102 => field("K_pr", "V/Pa", ctrl.k_pr, FINITE, "K_pr: pressure conversion gain, eq (9); Table 2"),
    F_P = 103 => field("F_p", "", ctrl.f_p, FINITE, "F_p: proportional gain, eq (10); Table 2"),
    F_TV = 104 => field("F_tv", "", ctrl.f_tv, FINITE, "F_tv: table-velocity feedback gain, eq (10); Table 2 (sign as printed, docs/paper-reading.md#feedback-signs)"),
    F_TA = 105 => field("F_ta", "", ctrl.f_ta, FINITE, "F_ta: table-acceleration feedback gain, eq (10); Table 2"),
    F_PR = 106 => field("F_pr", "", ctrl.f_pr, FINITE, "F_pr: pressure feedback gain, eq (9); Table 2"),
    TAU_INT = 107 => field("tau_int", "s", ctrl.tau_int, POSITIVE, "tau_int: time constant of the velocity integrator K_ta/(1 + tau_int s), eq (10); Table 2"),
    K1 = 108 => field("K1", "", ctrl.k1, POSITIVE, "K_1: velocity coefficient of the integral compensation, Fig. 3; Table 2"),
    K2 = 109 => field("K2", "", ctrl.k2, POSITIVE, "K_2: displacement coefficient of the integral compensation, Fig. 3; Table 2"),
    C = 110 => field("C", "", ctrl.c, POSITIVE, "C: damping coefficient of the compensator, d(s) = s^2 + K1 C s + K1 K2 B (docs/paper-reading.md#compensator-filter); Table 2"),
    B = 111 => field("B", "", ctrl.b, POSITIVE, "B: stiffness coefficient of the compensator; tuned preset 0.025 (paper preset and Table 2: 0.25), docs/presets.md"),
    A_I = 112 => field("A_I", "", ctrl.a_i, FINITE, "A_I: acceleration gain of eq (8); tuned preset 0.0369 (paper preset and Table 2: 0.008), docs/presets.md"),
    V_I = 113 => field("V_I", "", ctrl.v_i, FINITE, "V_I: velocity gain of eq (8); tuned preset 0.177 (paper preset and Table 2: 0.12), docs/presets.md"),
    TS = 114 => field("Ts", "s", ctrl.ts, POSITIVE, "T_s: sample period of the digital controller; Table 2"),
    // Disturbance observer.
    DOB_ENABLED = 200 => boolean("dob_enabled", true, Variability::Tunable,
        "Add the chosen compensator's term to V_e (eq 19 for dob). Tunable: the compensator's filters always run, so switching causes no jump in their state"),
    OMEGA_L = 201 => field("omega_l", "rad/s", ctrl.dob.omega_l, POSITIVE, "w_l: corner of G_L = (w_l/(s + w_l))^3, eq (19); 2 pi 250"),
    OMEGA_A = 202 => field("omega_a", "rad/s", ctrl.dob.omega_a, POSITIVE, "w_a: lower corner of the band-pass G_B, eq (19); 2 pi 0.5"),
    OMEGA_B = 203 => field("omega_b", "rad/s", ctrl.dob.omega_b, POSITIVE, "w_b: upper corner of the band-pass G_B, eq (19); 2 pi 500"),
    DOB_A_A = 210 => field("dob_A_a", "m2", ctrl.dob.a_a, POSITIVE, "Nominal A_a (g_a) of the DOB's model, eqs (17)-(18); Table 1"),
    DOB_M_A = 211 => field("dob_M_a", "kg", ctrl.dob.m_a, NON_NEGATIVE, "Nominal M_a of g_pm = M_a s^2 + C_af s, eq (17); Table 1"),
    DOB_M_T = 212 => field("dob_M_t", "kg", ctrl.dob.m_t, POSITIVE, "Nominal M_t of g_tm = M_t s^2, eq (17); Table 1"),
    DOB_C_AF = 213 => field("dob_C_af", "N.s/m", ctrl.dob.c_af, NON_NEGATIVE, "Nominal C_af of g_pm, eq (17) as docs/paper-reading.md#g_pm reads Table 3; Table 1"),
    DOB_K_SV = 214 => field("dob_K_sv", "m3/(s.V)", ctrl.dob.k_sv, POSITIVE, "Nominal K_sv of g_sv, eq (18); Table 1"),
    DOB_OMEGA_SV = 215 => field("dob_omega_sv", "rad/s", ctrl.dob.omega_sv, POSITIVE, "Nominal w_sv of g_sv, eq (18); Table 1"),
    DOB_ZETA_SV = 216 => field("dob_zeta_sv", "", ctrl.dob.zeta_sv, NON_NEGATIVE, "Nominal zeta of g_sv, eq (18); Table 1"),
    DOB_K_A = 217 => field("dob_K_a", "m3/Pa", ctrl.dob.k_a, NON_NEGATIVE, "Nominal K_a of g_k = K_a s + C_al, eq (18); Table 1"),
    DOB_C_AL = 218 => field("dob_C_al", "m3/(Pa.s)", ctrl.dob.c_al, NON_NEGATIVE, "Nominal C_al of g_k, eq (18); Table 1"),
    // Force compensators.
    COMPENSATOR = 230 => enumeration("compensator", "Compensator", 1,
        "dob: the paper's DOB; dob_corrected: exact observer through Q F; load_cell: measured base force through Q F"),
    DOB_C_J = 231 => field("dob_C_j", "N.s/m", ctrl.compensator.c_j, (Some(0.0), Some(1e30)),
        "Nominal C_j of the coupling g_c = C_j s + K_j in the force path F (dob_corrected, load_cell); Table 1"),
    DOB_K_J = 232 => field("dob_K_j", "N/m", ctrl.compensator.k_j, (Some(1e-30), Some(1e30)),
        "Nominal K_j of the coupling g_c = C_j s + K_j in the force path F (dob_corrected, load_cell); Table 1"),
    COMPENSATOR_DELAY_SAMPLES = 233 => integer("compensator_delay_samples", 0, 0, Some(10),
        "n_d: samples between sampling the inputs and the command acting on the plant, lead tau_d = (n_d + 1/2) Ts in F; 0 for a Gauss-Seidel master, 1 for a clean one-sample delay"),
    LOAD_CELL_Q_F1 = 234 => field("load_cell_q_f1", "Hz", ctrl.compensator.load_cell_q_f1, CORNER,
        "load_cell: corner of the first Q factor B(f; 7, 2); below the Nyquist frequency 1/(2 Ts)"),
    LOAD_CELL_Q_F2 = 235 => field("load_cell_q_f2", "Hz", ctrl.compensator.load_cell_q_f2, CORNER,
        "load_cell: corner of the second Q factor B(f; 3, 1); below the Nyquist frequency 1/(2 Ts)"),
    DOB_CORRECTED_Q_F = 236 => field("dob_corrected_q_f", "Hz", ctrl.compensator.corrected_q_f, CORNER,
        "dob_corrected: corner of Q = B(f; 9, 4); above about 150 Hz the observer loop goes unstable"),
    DOB_CORRECTED_PISTON_POLE = 237 => field("dob_corrected_piston_pole", "Hz", ctrl.compensator.corrected_piston_pole_hz, CORNER,
        "dob_corrected: double pole on the Y_p channel that makes g_pm = M_a s^2 + C_af s proper"),
    // Reference.
    REFERENCE_SOURCE = 300 => enumeration("reference_source", "ReferenceSource", SOURCE_BUILTIN,
        "external: the input acceleration_reference; builtin: the Fig. 4 test signal of docs/test-signal.md"),
    REFERENCE_SEED = 301 => integer("reference_seed", SIGNAL_DEFAULT.seed, 0, None,
        "Built-in signal: seed of the random phases (ChaCha20); the same seed gives the same signal on every machine"),
    REFERENCE_RMS = 302 => field("reference_rms", "m/s2", signal.rms, AT_LEAST_0, "Built-in signal: RMS before the ramps (docs/test-signal.md: 1.0 m/s2)"),
    REFERENCE_DURATION = 303 => field("reference_duration", "s", signal.duration, AT_LEAST_0, "Built-in signal: duration; the reference is 0 afterwards (docs/test-signal.md: 40 s)"),
    REFERENCE_F_LOW = 304 => field("reference_f_low", "Hz", signal.f_low, AT_LEAST_0, "Built-in signal: lowest frequency; PSD rises as (f/f1)^2 above it (docs/test-signal.md)"),
    REFERENCE_F1 = 305 => field("reference_f1", "Hz", signal.f1, AT_LEAST_0, "Built-in signal: start of the flat part of the PSD (docs/test-signal.md)"),
    REFERENCE_F2 = 306 => field("reference_f2", "Hz", signal.f2, AT_LEAST_0, "Built-in signal: end of the flat part; PSD falls as (f2/f)^8 above it (docs/test-signal.md)"),
    REFERENCE_F_HIGH = 307 => field("reference_f_high", "Hz", signal.f_high, AT_LEAST_0, "Built-in signal: highest frequency (docs/test-signal.md)"),
    REFERENCE_RAMP = 308 => field("reference_ramp", "s", signal.ramp, AT_LEAST_0, "Built-in signal: length of the raised-cosine ramps at both ends (docs/test-signal.md)"),
}

pub static INFO: ModelInfo = ModelInfo::project(
    "DobController",
    "Digital shaking-table controller: integral-compensation feedforward, state feedback and disturbance observer (Iwasaki et al., IFAC 2005, eqs 8-10 and 17-19, Table 2)",
    ENUMERATIONS,
    &VARIABLES,
);
