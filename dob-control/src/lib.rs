//! # dob-control
//!
//! The digital controller of an electro-hydraulic shaking table with a
//! disturbance observer, after Iwasaki et al., "Disturbance observer-based
//! practical control of shaking tables with nonlinear specimen", IFAC 2005,
//! read as docs/paper-reading.md corrects the OCR'd paper. This crate knows nothing of
//! FMI; the `fmu-controller` crate wraps it.
//!
//! ## Control law (continuous design, Tustin at T_s = 0.2 ms)
//!
//! ```text
//! R_s = a_ref/(K1 K2),  d(s) = s² + K1 C s + K1 K2 B
//! R   = A_I R_a + V_I R_v + R_d = (A_I s² + V_I K1 s + K1 K2)/d(s) · R_s            eq. (8), Fig. 3
//! E   = F_p K_ad (R − Y_p) − F_tv K_ta/(1 + τ_int s) · Y_ta − F_ta K_ta Y_ta        eq. (10)
//! D̂   = A_a P_m − (M_a + M_t) Y_ta − C_af ∫Y_ta                                      eq. (17)
//! V_e = E − K_pr F_pr P_m + [DOB on] · G_L(s) · N(s)/A_a · G_B(s) · D̂                eqs. (9), (18), (19)
//! N(s) = (s² + 2ζ_sv ω_sv s + ω_sv²)(K_a s + C_al)/(K_sv ω_sv²) + K_pr F_pr
//! G_B = (ω_b s/((s+ω_a)(s+ω_b)))⁶,  G_L = (ω_l/(s+ω_l))³
//! ```
//!
//! The `+` sign of the DOB term, K_ad = 160 V/m, the single denominator d(s)
//! and g_pm = M_a s² + C_af s are docs/paper-reading.md#g_pm readings. The two parameter
//! presets (`paper`, `tuned` = default) are [`Preset`].
//!
//! ## Modules
//! - [`params`]: [`ControllerParams`], [`DobParams`], [`Preset`], validation.
//! - [`tustin`]: bilinear transform and the sections [`FirstOrder`],
//!   [`Biquad`], [`Section3`], [`DualInputBiquad`], with discrete and
//!   continuous frequency responses.
//! - [`feedforward`]: the integral compensator (R, R_a, R_v, R_d).
//! - [`dob`]: the disturbance observer.
//! - [`compensator`]: the force compensators `dob_corrected` and `load_cell`
//!   (V_c = Q·F·D, the force-to-command path F and binomial low-pass Q).
//! - [`controller`]: [`Controller`] with `output` (pure) / `advance`.
//!   With the feature `plant`, `Inputs::from_plant` builds its inputs from the
//!   `table-physics` plant model's outputs (closed loops without FMI).
//! - [`signal`]: the built-in random-phase multisine of docs/test-signal.md.
//! - [`fft`]: the deterministic DFT behind it; [`complex`]: its number type.
//!
//! ## Example
//! ```
//! use dob_control::{Controller, ControllerParams, Inputs};
//! let mut c = Controller::new(&ControllerParams::default()).unwrap();
//! let u = Inputs { acceleration_reference: 1.0, ..Inputs::default() };
//! let y = c.output(&u, true);      // V_e(k), R(k), … — no state change
//! assert_eq!(y, c.output(&u, true));
//! c.advance(&u, true);             // commit sample k
//! ```

#![warn(missing_docs)]

pub mod compensator;
pub mod complex;
pub mod controller;
pub mod dob;
pub mod feedforward;
pub mod fft;
pub mod param_error;
pub mod params;
pub mod signal;
pub mod tustin;

pub use compensator::{CompensatorKind, CompensatorParams, ForceCompensator, COMPENSATOR_DEFAULT};
pub use complex::Complex;
pub use controller::{Controller, Inputs, Outputs, Sample};
pub use dob::Dob;
pub use feedforward::IntegralCompensator;
pub use param_error::{ParamError, Rule};
pub use params::{ControllerParams, DobParams, Preset, DOB_DEFAULT, MAX_MAGNITUDE};
pub use signal::{SignalParams, SIGNAL_DEFAULT};
pub use tustin::{Biquad, DualInputBiquad, FirstOrder, Section3};
