//! A minimal complex number, enough for frequency responses and the FFT.
//!
//! Kept in-crate (rather than pulling in `num-complex`) so that every
//! operation is plain IEEE-754 arithmetic written out here: no fused
//! multiply-add, no platform maths library. That is what makes the built-in
//! test signal bit-identical across machines (see [`crate::fft`]).

use core::ops::{Add, AddAssign, Div, Mul, Neg, Sub};

/// A complex number `re + j·im` in double precision.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Complex {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

impl Complex {
    /// Zero.
    pub const ZERO: Complex = Complex { re: 0.0, im: 0.0 };
    /// One.
    pub const ONE: Complex = Complex { re: 1.0, im: 0.0 };

    /// `re + j·im`.
    pub const fn new(re: f64, im: f64) -> Self {
        Complex { re, im }
    }

    /// `cos θ + j sin θ`, evaluated with the portable `libm` crate.
    pub fn cis(theta: f64) -> Self {
        let (s, c) = libm::sincos(theta);
        Complex { re: c, im: s }
    }

    /// Complex conjugate.
    pub fn conj(self) -> Self {
        Complex { re: self.re, im: -self.im }
    }

    /// Modulus |z| (overflow-safe `hypot`).
    pub fn abs(self) -> f64 {
        libm::hypot(self.re, self.im)
    }

    /// Argument in (−π, π].
    pub fn arg(self) -> f64 {
        libm::atan2(self.im, self.re)
    }

    /// Multiply by a real number.
    pub fn scale(self, k: f64) -> Self {
        Complex { re: self.re * k, im: self.im * k }
    }

    /// Multiply by `j` (exact: a swap and a sign change).
    pub fn mul_j(self) -> Self {
        Complex { re: -self.im, im: self.re }
    }
}

impl Add for Complex {
    type Output = Complex;
    fn add(self, o: Complex) -> Complex {
        Complex { re: self.re + o.re, im: self.im + o.im }
    }
}

impl AddAssign for Complex {
    fn add_assign(&mut self, o: Complex) {
        self.re += o.re;
        self.im += o.im;
    }
}

impl Sub for Complex {
    type Output = Complex;
    fn sub(self, o: Complex) -> Complex {
        Complex { re: self.re - o.re, im: self.im - o.im }
    }
}

impl Neg for Complex {
    type Output = Complex;
    fn neg(self) -> Complex {
        Complex { re: -self.re, im: -self.im }
    }
}

impl Mul for Complex {
    type Output = Complex;
    fn mul(self, o: Complex) -> Complex {
        Complex { re: self.re * o.re - self.im * o.im, im: self.re * o.im + self.im * o.re }
    }
}

impl Mul<f64> for Complex {
    type Output = Complex;
    fn mul(self, k: f64) -> Complex {
        self.scale(k)
    }
}

impl Div for Complex {
    type Output = Complex;
    /// Smith's algorithm, which avoids overflow and keeps full relative
    /// accuracy when the divisor's parts differ greatly in size.
    fn div(self, o: Complex) -> Complex {
        if o.re.abs() >= o.im.abs() {
            let r = o.im / o.re;
            let d = o.re + o.im * r;
            Complex { re: (self.re + self.im * r) / d, im: (self.im - self.re * r) / d }
        } else {
            let r = o.re / o.im;
            let d = o.re * r + o.im;
            Complex { re: (self.re * r + self.im) / d, im: (self.im * r - self.re) / d }
        }
    }
}

/// Evaluate a real polynomial at a complex point by Horner's rule.
///
/// `coeffs` are ordered highest power first: `[c_n, …, c_1, c_0]` means
/// `c_n x^n + … + c_1 x + c_0`. An empty slice is the zero polynomial.
pub fn poly_eval(coeffs: &[f64], x: Complex) -> Complex {
    coeffs.iter().fold(Complex::ZERO, |acc, &c| acc * x + Complex::new(c, 0.0))
}

/// Evaluate the derivative of a real polynomial (highest power first) at `x`.
pub fn poly_eval_derivative(coeffs: &[f64], x: Complex) -> Complex {
    let n = coeffs.len();
    if n < 2 {
        return Complex::ZERO;
    }
    coeffs[..n - 1]
        .iter()
        .enumerate()
        .fold(Complex::ZERO, |acc, (i, &c)| acc * x + Complex::new(c * (n - 1 - i) as f64, 0.0))
}
