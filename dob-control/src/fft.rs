//! A small deterministic discrete Fourier transform of any length.
//!
//! Why not `rustfft`/`realfft` in the signal path: the built-in test signal
//! must be bit-identical on every machine. `rustfft::FftPlanner` picks AVX,
//! SSE or NEON kernels at run time, `realfft` can only be built on that
//! planner, and even `rustfft::FftPlannerScalar` computes its twiddle factors
//! with `f64::cos`/`f64::sin` from the platform maths library (glibc even
//! dispatches those to FMA variants by CPU). Here every twiddle comes from the
//! pure-Rust `libm` crate and every operation is plain IEEE-754 `+ − ×` in a
//! fixed order, so the result depends on nothing but the input.
//! (`rustfft` is still used, in the tests, to check this transform.)
//!
//! Algorithm: recursive mixed-radix Cooley–Tukey (decimation in time) with
//! radix-4, radix-2 and odd-prime butterflies up to 61, all twiddles taken
//! from one table `e^{j2πm/N}` built with octant symmetry. A length with a
//! prime factor above 61 goes through Bluestein's chirp-z algorithm on a
//! power-of-two transform, so every length costs O(N log N).
//! The 40 s default signal (N = 200 000 = 4³·5⁵) is generated in about 17 ms
//! (release build), most of it in this transform.

use crate::complex::Complex;
use core::f64::consts::{PI, TAU};

/// Largest prime done by a direct butterfly; larger ones use Bluestein.
const MAX_PRIME: usize = 61;

/// Unnormalised inverse DFT: `y[n] = Σ_k x[k] e^{+j2πkn/N}`.
pub fn inverse_dft(x: &[Complex]) -> Vec<Complex> {
    let n = x.len();
    if n == 0 {
        return Vec::new();
    }
    let factors = factorize(n);
    if factors.iter().any(|&p| p > MAX_PRIME) {
        return bluestein_inverse(x);
    }
    let tw = twiddles(n);
    let mut out = vec![Complex::ZERO; n];
    recurse(x, 0, 1, &mut out, &factors, &tw, 1);
    out
}

/// Unnormalised forward DFT: `y[n] = Σ_k x[k] e^{−j2πkn/N}`.
pub fn forward_dft(x: &[Complex]) -> Vec<Complex> {
    let conj: Vec<Complex> = x.iter().map(|c| c.conj()).collect();
    let mut y = inverse_dft(&conj);
    for c in &mut y {
        *c = c.conj();
    }
    y
}

/// Radices in order of use: 4s, then a 2, then odd primes ascending.
fn factorize(mut n: usize) -> Vec<usize> {
    let mut f = Vec::new();
    while n.is_multiple_of(4) {
        f.push(4);
        n /= 4;
    }
    if n.is_multiple_of(2) {
        f.push(2);
        n /= 2;
    }
    let mut p = 3;
    while p * p <= n {
        while n.is_multiple_of(p) {
            f.push(p);
            n /= p;
        }
        p += 2;
    }
    if n > 1 {
        f.push(n);
    }
    f
}

/// `w\[m\] = e^{+j2πm/n}` for m in 0..n; libm for the first octant, exact
/// reflections (swaps, sign changes) for the rest where n allows.
fn twiddles(n: usize) -> Vec<Complex> {
    let mut w = vec![Complex::ZERO; n];
    let direct = |m: usize| Complex::cis(TAU * m as f64 / n as f64);
    if n.is_multiple_of(8) {
        let (e, q) = (n / 8, n / 4);
        for (m, x) in w.iter_mut().enumerate().take(e + 1) {
            *x = direct(m);
        }
        // e^{j(π/2 − θ)} = (sin θ, cos θ)
        for m in e + 1..=q {
            let c = w[q - m];
            w[m] = Complex::new(c.im, c.re);
        }
        // e^{j(θ + π/2)} = j·e^{jθ}
        for m in q + 1..=n / 2 {
            w[m] = w[m - q].mul_j();
        }
    } else {
        for (m, x) in w.iter_mut().enumerate().take(n / 2 + 1) {
            *x = direct(m);
        }
    }
    for m in n / 2 + 1..n {
        w[m] = w[n - m].conj();
    }
    w
}

/// Inverse DFT of `inp[off], inp[off+stride], …` (out.len() points) into `out`.
/// `tw` is the table for the full length; `tw_step` = full length / out.len().
fn recurse(
    inp: &[Complex],
    off: usize,
    stride: usize,
    out: &mut [Complex],
    factors: &[usize],
    tw: &[Complex],
    tw_step: usize,
) {
    let n = out.len();
    if n == 1 {
        out[0] = inp[off];
        return;
    }
    let p = factors[0];
    let m = n / p;
    if m == 1 {
        // Last factor: the sub-transforms of length 1 are plain copies.
        for r in 0..p {
            out[r] = inp[off + r * stride];
        }
    } else {
        for r in 0..p {
            recurse(inp, off + r * stride, stride * p, &mut out[r * m..(r + 1) * m], &factors[1..], tw, tw_step * p);
        }
    }
    // out[r·m + q] holds sub-transform r at q; combine in place for each q.
    match p {
        2 => {
            for q in 0..m {
                let a = out[q];
                let b = out[m + q] * tw[q * tw_step];
                out[q] = a + b;
                out[m + q] = a - b;
            }
        }
        4 => {
            for q in 0..m {
                let t0 = out[q];
                let t1 = out[m + q] * tw[q * tw_step];
                let t2 = out[2 * m + q] * tw[2 * q * tw_step];
                let t3 = out[3 * m + q] * tw[3 * q * tw_step];
                let (s02, d02) = (t0 + t2, t0 - t2);
                let (s13, d13) = (t1 + t3, (t1 - t3).mul_j());
                out[q] = s02 + s13;
                out[m + q] = d02 + d13;
                out[2 * m + q] = s02 - s13;
                out[3 * m + q] = d02 - d13;
            }
        }
        3 => {
            let w1 = tw[m * tw_step];
            for q in 0..m {
                let t0 = out[q];
                let t1 = out[m + q] * tw[q * tw_step];
                let t2 = out[2 * m + q] * tw[2 * q * tw_step];
                let (s, d) = (t1 + t2, (t1 - t2).mul_j());
                out[q] = t0 + s;
                out[m + q] = t0 + (s.scale(w1.re) + d.scale(w1.im));
                out[2 * m + q] = t0 + (s.scale(w1.re) + d.scale(-w1.im));
            }
        }
        5 => {
            // Same arithmetic, term for term, as `odd_butterflies` with p = 5:
            // e^{j2π·4/5} = conj(e^{j2π/5}) and e^{j2π·3/5} = conj(e^{j2π·2/5}).
            let (w1, w2) = (tw[m * tw_step], tw[2 * m * tw_step]);
            for q in 0..m {
                let t0 = out[q];
                let t1 = out[m + q] * tw[q * tw_step];
                let t2 = out[2 * m + q] * tw[2 * q * tw_step];
                let t3 = out[3 * m + q] * tw[3 * q * tw_step];
                let t4 = out[4 * m + q] * tw[4 * q * tw_step];
                let (s1, d1) = (t1 + t4, (t1 - t4).mul_j());
                let (s2, d2) = (t2 + t3, (t2 - t3).mul_j());
                let mut x0 = t0;
                x0 += s1;
                x0 += s2;
                out[q] = x0;
                let term = |s: Complex, d: Complex, c: f64, sn: f64| s.scale(c) + d.scale(sn);
                let mut a1 = t0;
                a1 += term(s1, d1, w1.re, w1.im);
                a1 += term(s2, d2, w2.re, w2.im);
                let mut a2 = t0;
                a2 += term(s1, d1, w2.re, w2.im);
                a2 += term(s2, d2, w1.re, -w1.im);
                let mut a3 = t0;
                a3 += term(s1, d1, w2.re, -w2.im);
                a3 += term(s2, d2, w1.re, w1.im);
                let mut a4 = t0;
                a4 += term(s1, d1, w1.re, -w1.im);
                a4 += term(s2, d2, w2.re, -w2.im);
                out[m + q] = a1;
                out[2 * m + q] = a2;
                out[3 * m + q] = a3;
                out[4 * m + q] = a4;
            }
        }
        _ => odd_butterflies(out, p, m, tw, tw_step),
    }
}

/// Radix-p (odd prime) combination, pairing r with p−r:
/// `X[k] = t0 + Σ_{r=1}^{(p−1)/2} (t_r + t_{p−r}) cos θ + j (t_r − t_{p−r}) sin θ`, θ = 2πrk/p.
fn odd_butterflies(out: &mut [Complex], p: usize, m: usize, tw: &[Complex], tw_step: usize) {
    let half = (p - 1) / 2;
    let unit = m * tw_step; // index of e^{j2π/p} in tw
    let mut t = [Complex::ZERO; MAX_PRIME];
    let mut sum = [Complex::ZERO; MAX_PRIME / 2];
    let mut dif = [Complex::ZERO; MAX_PRIME / 2];
    for q in 0..m {
        t[0] = out[q];
        for r in 1..p {
            t[r] = out[r * m + q] * tw[r * q * tw_step];
        }
        let mut x0 = t[0];
        for r in 1..=half {
            sum[r - 1] = t[r] + t[p - r];
            dif[r - 1] = (t[r] - t[p - r]).mul_j();
            x0 += sum[r - 1];
        }
        out[q] = x0;
        // acc[k] = t0 + Σ_r …, summed in increasing r as the formula reads;
        // r·k mod p is stepped by additions (an integer `%` here was the
        // single largest cost of the whole signal generation).
        let mut acc = [t[0]; MAX_PRIME];
        for r in 1..=half {
            let (s, d) = (sum[r - 1], dif[r - 1]);
            let mut idx = 0;
            for a in acc.iter_mut().take(p).skip(1) {
                idx += r;
                if idx >= p {
                    idx -= p;
                }
                let w = tw[idx * unit];
                *a += s.scale(w.re) + d.scale(w.im);
            }
        }
        for k in 1..p {
            out[k * m + q] = acc[k];
        }
    }
}

/// Bluestein: `kn = (k² + n² − (n−k)²)/2` turns the DFT into a circular
/// convolution of length M ≥ 2N−1, M a power of two.
fn bluestein_inverse(x: &[Complex]) -> Vec<Complex> {
    let n = x.len();
    let big = (2 * n - 1).next_power_of_two();
    let two_n = 2 * n as u128;
    // c\[m\] = e^{jπ m²/N}, with m² reduced mod 2N before the float conversion.
    let chirp: Vec<Complex> = (0..n)
        .map(|m| {
            let r = (m as u128 * m as u128) % two_n;
            Complex::cis(PI * r as f64 / n as f64)
        })
        .collect();
    let mut a = vec![Complex::ZERO; big];
    let mut b = vec![Complex::ZERO; big];
    for k in 0..n {
        a[k] = x[k] * chirp[k];
    }
    b[0] = chirp[0].conj();
    for m in 1..n {
        b[m] = chirp[m].conj();
        b[big - m] = chirp[m].conj();
    }
    let fa = forward_dft(&a);
    let fb = forward_dft(&b);
    let prod: Vec<Complex> = fa.iter().zip(&fb).map(|(&u, &v)| u * v).collect();
    let conv = inverse_dft(&prod);
    let inv_m = 1.0 / big as f64;
    (0..n).map(|k| chirp[k] * conv[k].scale(inv_m)).collect()
}
