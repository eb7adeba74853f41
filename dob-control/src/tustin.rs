//! Bilinear (Tustin) discretisation and the small filter sections built on it.
//!
//! A continuous section `H(s) = num(s)/den(s)` becomes `H_d(z) = H(K (z−1)/(z+1))`
//! with `K = 2/Ts`. On the unit circle this is an exact identity with frequency
//! warping: `H_d(e^{jωTs}) = H(j ω')`, `ω' = (2/Ts)·tan(ωTs/2)` (see [`prewarp`]).
//! The relative frequency error `ω'/ω − 1 ≈ (ωTs/2)²/3` is 0.83 % at 250 Hz and
//! 3.3e-6 at 5 Hz for Ts = 0.2 ms.
//!
//! Every section is realised in transposed direct form II (TDF-II):
//!
//! ```text
//! y(k)      = b0·u(k) + s0(k)
//! s_i(k+1)  = b_{i+1}·u(k) − a_{i+1}·y(k) + s_{i+1}(k)      (s_n ≡ 0)
//! ```
//!
//! so the output at sample k is `b0·u(k)` plus a stored state: direct
//! feedthrough without mutation (`output`), and a separate state update
//! (`advance`) that reuses exactly the same `y(k)`. TDF-II keeps the states of
//! the order of the output, which matters for the band-pass sections whose pole
//! at 0.5 Hz sits at z ≈ 0.99937.
//!
//! **Conditioning.** The DOB's `G_L·N/A_a` has coefficients from 1e-13 to 1e9.
//! In binary floating point every product `c_i·K^i` keeps full relative
//! precision whatever its size, so a non-power-of-two rescaling of `s` would
//! only reassociate the rounding. What [`bilinear`] does is rescale `s` by a
//! power of two near the section's natural frequency, which is exact and keeps
//! the intermediate numbers near 1 (no overflow or underflow for any order of
//! magnitude of the parameters). The accuracy that remains at stake — the
//! cancellation in the sums forming the z-coefficients, and the sensitivity of
//! poles near z = 1 to coefficient rounding — is measured by the tests, which
//! compare each section with its continuous formula at the prewarped
//! frequency (agreement 1e-13 to 2e-12 relative).

use crate::complex::{poly_eval, Complex};
use serde::{Deserialize, Serialize};

/// `2/Ts · tan(ω·Ts/2)`: the continuous frequency at which a Tustin section
/// sampled at `ts` reproduces the continuous response at `omega` exactly.
pub fn prewarp(omega: f64, ts: f64) -> f64 {
    2.0 / ts * libm::tan(omega * ts / 2.0)
}

/// Continuous frequency response `num(jω)/den(jω)`; polynomials in `s`,
/// highest power first.
pub fn continuous_response(num: &[f64], den: &[f64], omega: f64) -> Complex {
    let s = Complex::new(0.0, omega);
    poly_eval(num, s) / poly_eval(den, s)
}

/// Response of a discrete transfer function `b(z⁻¹)/a(z⁻¹)` at `z = e^{jωTs}`.
/// `b = [b0, b1, …]`, `a = [1, a1, …]` in powers of `z⁻¹`.
pub fn discrete_response(b: &[f64], a: &[f64], omega: f64, ts: f64) -> Complex {
    let zinv = Complex::cis(-omega * ts);
    // Polynomials in z⁻¹ with ascending powers: Horner on the reversed order.
    let eval = |c: &[f64]| c.iter().rev().fold(Complex::ZERO, |acc, &x| acc * zinv + Complex::new(x, 0.0));
    eval(b) / eval(a)
}

/// Bilinear transform of `num(s)/den(s)` at sampling period `ts`.
///
/// `num` and `den` are polynomials in `s`, **highest power first**; `den`
/// must have exactly `L` coefficients (order `L−1`) with a non-zero leading
/// one, and `num` at most `L` (a shorter `num` is a lower-degree numerator and
/// is left-padded with zeros). Returns `(b, a)` in ascending powers of `z⁻¹`,
/// normalised so that `a[0] = 1`.
///
/// # Panics
/// On wrong lengths, a zero leading denominator coefficient, a non-positive
/// `ts`, or a pole at `s = 2/ts` (which maps to `z = ∞`). These are programming
/// errors: [`crate::Controller::new`] validates its parameters first.
pub fn bilinear<const L: usize>(num: &[f64], den: &[f64], ts: f64) -> ([f64; L], [f64; L]) {
    assert!(L >= 1, "bilinear: order must be ≥ 0");
    assert!(den.len() == L, "bilinear: den must have {L} coefficients, got {}", den.len());
    assert!(num.len() <= L, "bilinear: num has {} coefficients, more than den's {L}", num.len());
    assert!(den[0] != 0.0, "bilinear: leading denominator coefficient is zero");
    assert!(ts > 0.0 && ts.is_finite(), "bilinear: ts = {ts} must be > 0");
    let n = L - 1;

    // Coefficients in ascending powers of s.
    let mut nu = [0.0; L];
    let mut de = [0.0; L];
    for (i, &c) in num.iter().rev().enumerate() {
        nu[i] = c;
    }
    for (i, &c) in den.iter().rev().enumerate() {
        de[i] = c;
    }

    // Exact power-of-two rescaling s = w·p, w ≈ natural frequency |d0/dn|^(1/n).
    let w = if n > 0 && de[0] != 0.0 {
        let g = libm::pow((de[0] / de[n]).abs(), 1.0 / n as f64);
        libm::exp2(libm::round(libm::log2(g)))
    } else {
        1.0
    };
    let mut wi = 1.0;
    for i in 0..L {
        nu[i] *= wi;
        de[i] *= wi;
        wi *= w;
    }
    let k = 2.0 / ts / w;

    // p^i → k^i (1 − q)^i (1 + q)^(n−i), q = z⁻¹, after multiplying by (1+q)^n.
    let mut b = [0.0; L];
    let mut a = [0.0; L];
    let mut ki = 1.0;
    for i in 0..L {
        let basis = binomial_product::<L>(i, n - i);
        for j in 0..L {
            b[j] += nu[i] * ki * basis[j];
            a[j] += de[i] * ki * basis[j];
        }
        ki *= k;
    }
    assert!(a[0] != 0.0 && a[0].is_finite(), "bilinear: pole at s = 2/Ts (z = ∞) or overflow");
    let a0 = a[0];
    for j in 0..L {
        b[j] /= a0;
        a[j] /= a0;
    }
    a[0] = 1.0;
    (b, a)
}

/// Coefficients (ascending powers of q) of `(1 − q)^m (1 + q)^r`, m + r < L.
fn binomial_product<const L: usize>(m: usize, r: usize) -> [f64; L] {
    let mut c = [0.0; L];
    c[0] = 1.0;
    let signs = core::iter::repeat_n(-1.0, m).chain(core::iter::repeat_n(1.0, r));
    for (len, f) in (1..).zip(signs) {
        // Multiply by (1 + f·q); c has `len` coefficients so far.
        for j in (1..=len).rev() {
            c[j] += f * c[j - 1];
        }
    }
    c
}

macro_rules! tdf_section {
    ($(#[$doc:meta])* $name:ident, $n:literal, $l:literal) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
        pub struct $name {
            /// Numerator `b0 … bn` (powers of z⁻¹).
            b: [f64; $l],
            /// Denominator `a1 … an` (a0 = 1 is implicit).
            a: [f64; $n],
            /// TDF-II states `s0 … s(n−1)`.
            s: [f64; $n],
            /// Sampling period the coefficients were computed for \[s\].
            ts: f64,
        }

        impl $name {
            /// Tustin discretisation of `num(s)/den(s)` at `ts`; polynomials
            /// highest power first, `den` of exactly this section's order + 1
            /// coefficients, `num` of at most as many. States start at zero.
            /// Panics like [`bilinear`].
            pub fn tustin(num: &[f64], den: &[f64], ts: f64) -> Self {
                let (b, a) = bilinear::<$l>(num, den, ts);
                Self::from_coefficients(b, a, ts)
            }

            /// From discrete coefficients `b = [b0…bn]`, `a = [1, a1…an]`
            /// (a0 must be 1), states zero.
            pub fn from_coefficients(b: [f64; $l], a: [f64; $l], ts: f64) -> Self {
                assert!(a[0] == 1.0, "a[0] must be 1");
                let mut a_tail = [0.0; $n];
                a_tail.copy_from_slice(&a[1..]);
                $name { b, a: a_tail, s: [0.0; $n], ts }
            }

            /// Output at the current sample for input `u`; does not change the state.
            #[inline(always)]
            pub fn output(&self, u: f64) -> f64 {
                self.b[0] * u + self.s[0]
            }

            /// Commit the current sample: `u` is its input and `y` must be
            /// [`Self::output`]`(u)` (passed in so the cascade computes it once).
            #[inline(always)]
            pub fn advance(&mut self, u: f64, y: f64) {
                for i in 0..$n {
                    let next = if i + 1 < $n { self.s[i + 1] } else { 0.0 };
                    self.s[i] = self.b[i + 1] * u - self.a[i] * y + next;
                }
            }

            /// `output` then `advance`: one sample.
            #[inline(always)]
            pub fn step(&mut self, u: f64) -> f64 {
                let y = self.output(u);
                self.advance(u, y);
                y
            }

            /// Zero the states.
            pub fn reset(&mut self) {
                self.s = [0.0; $n];
            }

            /// TDF-II states `s0 …`.
            pub fn state(&self) -> [f64; $n] {
                self.s
            }

            /// Numerator `b0 … bn` in powers of z⁻¹.
            pub fn numerator(&self) -> [f64; $l] {
                self.b
            }

            /// Denominator `[1, a1 … an]` in powers of z⁻¹.
            pub fn denominator(&self) -> [f64; $l] {
                let mut a = [1.0; $l];
                a[1..].copy_from_slice(&self.a);
                a
            }

            /// Sampling period \[s\].
            pub fn ts(&self) -> f64 {
                self.ts
            }

            /// Discrete frequency response `H(e^{jωTs})` at `omega` \[rad/s\].
            pub fn response(&self, omega: f64) -> Complex {
                discrete_response(&self.b, &self.denominator(), omega, self.ts)
            }
        }
    };
}

tdf_section!(
    /// First-order Tustin section (one state), e.g. `1/(1 + τ s)`.
    FirstOrder, 1, 2
);
tdf_section!(
    /// Second-order Tustin section (biquad, two states), e.g. one `G_B` factor.
    Biquad, 2, 3
);
tdf_section!(
    /// Third-order Tustin section (three states), used for the proper
    /// `G_L·N(s)/A_a` of the DOB. Its poles (z ≈ 0.73 for ω_l = 2π·250 rad/s
    /// at 5 kHz) are far from z = 1, so one third-order TDF-II is well
    /// conditioned; the tests confirm ~1e-12 agreement with the formula.
    Section3, 3, 4
);

/// A biquad with two inputs sharing one denominator:
/// `y = (Bu(z) u + Bv(z) v)/A(z)`, in TDF-II with two states.
///
/// Used for the DOB's first band-pass section, which takes the "force" input
/// `A_a P_m − (M_a+M_t) Y_ta` through `ω_b s/((s+ω_a)(s+ω_b))` and `−C_af Y_ta`
/// through `ω_b/((s+ω_a)(s+ω_b))` (the `1/s` of the friction term folded in).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DualInputBiquad {
    bu: [f64; 3],
    bv: [f64; 3],
    a: [f64; 2],
    s: [f64; 2],
    ts: f64,
}

impl DualInputBiquad {
    /// Tustin discretisation of `(num_u(s) u + num_v(s) v)/den(s)`;
    /// polynomials highest power first, `den` of 3 coefficients.
    pub fn tustin(num_u: &[f64], num_v: &[f64], den: &[f64], ts: f64) -> Self {
        let (bu, a) = bilinear::<3>(num_u, den, ts);
        let (bv, a2) = bilinear::<3>(num_v, den, ts);
        debug_assert_eq!(a, a2);
        DualInputBiquad { bu, bv, a: [a[1], a[2]], s: [0.0; 2], ts }
    }

    /// Output at the current sample; does not change the state.
    #[inline(always)]
    pub fn output(&self, u: f64, v: f64) -> f64 {
        self.bu[0] * u + self.bv[0] * v + self.s[0]
    }

    /// Commit the current sample (`y` = [`Self::output`]`(u, v)`).
    #[inline(always)]
    pub fn advance(&mut self, u: f64, v: f64, y: f64) {
        self.s[0] = self.bu[1] * u + self.bv[1] * v - self.a[0] * y + self.s[1];
        self.s[1] = self.bu[2] * u + self.bv[2] * v - self.a[1] * y;
    }

    /// `output` then `advance`.
    pub fn step(&mut self, u: f64, v: f64) -> f64 {
        let y = self.output(u, v);
        self.advance(u, v, y);
        y
    }

    /// TDF-II states.
    pub fn state(&self) -> [f64; 2] {
        self.s
    }

    /// Zero the states.
    pub fn reset(&mut self) {
        self.s = [0.0; 2];
    }

    /// Discrete response from input `u` at `omega` \[rad/s\].
    pub fn response_u(&self, omega: f64) -> Complex {
        discrete_response(&self.bu, &[1.0, self.a[0], self.a[1]], omega, self.ts)
    }

    /// Discrete response from input `v` at `omega` \[rad/s\].
    pub fn response_v(&self, omega: f64) -> Complex {
        discrete_response(&self.bv, &[1.0, self.a[0], self.a[1]], omega, self.ts)
    }
}
