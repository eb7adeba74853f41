//! Power spectral density by Welch's method, as docs/metrics.md prescribes and as
//! `scipy.signal.welch(x, fs, window="hann", nperseg, noverlap=nperseg/2,
//! detrend="constant", scaling="density")` computes it, so the numbers can be
//! compared with an independent implementation bin by bin.

use rustfft::{num_complex::Complex, FftPlanner};

/// The segment length of docs/metrics.md: 32768 points, Δf ≈ 0.153 Hz at 5 kHz.
pub const NPERSEG: usize = 32768;

/// A one-sided PSD: `psd[k]` is the density at `k · df`, in (unit of x)²/Hz.
#[derive(Debug, Clone)]
pub struct Psd {
    pub df: f64,
    pub psd: Vec<f64>,
}

impl Psd {
    pub fn freq(&self, k: usize) -> f64 {
        k as f64 * self.df
    }

    /// The bins whose frequency lies in [lo, hi].
    pub fn bins_in(&self, lo: f64, hi: f64) -> std::ops::RangeInclusive<usize> {
        // A small tolerance so a band edge that is exactly a bin frequency counts.
        let first = ((lo / self.df) - 1e-9).ceil().max(0.0) as usize;
        let last = ((hi / self.df) + 1e-9).floor() as usize;
        first..=last.min(self.psd.len().saturating_sub(1))
    }
}

/// The periodic Hann window of length n (scipy's `get_window("hann", n)`):
/// w[i] = 0.5 − 0.5 cos(2π i / n). Periodic, not symmetric, because that is what
/// spectral analysis uses: the segments tile the record.
pub fn hann(n: usize) -> Vec<f64> {
    (0..n).map(|i| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / n as f64).cos()).collect()
}

/// Welch's PSD of `x` sampled at `fs`, with Hann-windowed segments of
/// `nperseg` points (fewer if `x` is shorter, as scipy does), 50 % overlap, each
/// segment's mean removed, the periodograms averaged (mean).
pub fn welch(x: &[f64], fs: f64, nperseg: usize) -> Psd {
    let (df, p) = averaged(x, None, fs, nperseg);
    Psd { df, psd: p.into_iter().map(|c| c.re).collect() }
}

/// Welch's cross-spectral density P_xy = E[conj(X)·Y] (scipy.signal.csd's
/// convention), same segments and scaling as [`welch`]. P_xy / P_xx is the
/// H1 estimate of the transfer function from x to y.
pub fn csd(x: &[f64], y: &[f64], fs: f64, nperseg: usize) -> (f64, Vec<Complex<f64>>) {
    averaged(x, Some(y), fs, nperseg)
}

fn averaged(x: &[f64], y: Option<&[f64]>, fs: f64, nperseg: usize) -> (f64, Vec<Complex<f64>>) {
    let len = y.map_or(x.len(), |y| y.len().min(x.len()));
    let n = nperseg.min(len).max(1);
    let noverlap = n / 2;
    let step = n - noverlap;
    let segments = if len < n { 0 } else { (len - noverlap) / step };
    let window = hann(n);
    // Density scaling: |X|² / (fs Σw²), doubled for the one-sided spectrum.
    let scale = 1.0 / (fs * window.iter().map(|w| w * w).sum::<f64>());
    let fft = FftPlanner::<f64>::new().plan_fft_forward(n);
    let mut scratch = vec![Complex::new(0.0, 0.0); fft.get_inplace_scratch_len()];
    let mut transform = |sig: &[f64], s: usize, buf: &mut Vec<Complex<f64>>| {
        let seg = &sig[s * step..s * step + n];
        let mean = seg.iter().sum::<f64>() / n as f64;
        buf.clear();
        buf.extend(seg.iter().zip(&window).map(|(&v, &w)| Complex::new((v - mean) * w, 0.0)));
        fft.process_with_scratch(buf, &mut scratch);
    };
    let (mut bx, mut by) = (Vec::with_capacity(n), Vec::with_capacity(n));
    let nbins = n / 2 + 1;
    let mut acc = vec![Complex::new(0.0, 0.0); nbins];
    for s in 0..segments {
        transform(x, s, &mut bx);
        match y {
            Some(y) => {
                transform(y, s, &mut by);
                for ((a, u), v) in acc.iter_mut().zip(&bx).zip(&by) {
                    *a += u.conj() * v;
                }
            }
            None => {
                for (a, u) in acc.iter_mut().zip(&bx) {
                    a.re += u.norm_sqr();
                }
            }
        }
    }
    let denom = segments.max(1) as f64;
    for (k, a) in acc.iter_mut().enumerate() {
        // Every bin but DC (and Nyquist when n is even) has a negative-frequency twin.
        let twin = k != 0 && !(n.is_multiple_of(2) && k == n / 2);
        *a *= scale / denom * if twin { 2.0 } else { 1.0 };
    }
    (fs / n as f64, acc)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The test signal of the scipy comparison: an offset (checks the detrend),
    /// tones near 7.3 and 13.1 Hz, an AM tone near 1.2 kHz and a deterministic
    /// saw-like "noise".
    fn signal(n: usize, fs: f64) -> Vec<f64> {
        use std::f64::consts::PI;
        (0..n)
            .map(|i| {
                let t = i as f64 / fs;
                let u = ((i * 7919) % 1013) as f64 / 1013.0 - 0.5;
                0.3 + (2.0 * PI * 7.3 * t).sin()
                    + 0.5 * (2.0 * PI * 13.1 * t + 0.3).cos()
                    + 0.1 * (2.0 * PI * 1234.5 * t).sin() * (2.0 * PI * 0.7 * t).cos()
                    + 0.05 * u
            })
            .collect()
    }

    /// Checks bins and two sums against numbers from scipy 1.17.1:
    /// `welch(x, fs=5000, window="hann", nperseg=m, noverlap=m//2,
    /// detrend="constant", scaling="density")` with m = min(nperseg, n).
    fn check(n: usize, nperseg: usize, nbins: usize, bins: &[(usize, f64, f64)], sum: f64, wsum: f64) {
        let p = welch(&signal(n, 5000.0), 5000.0, nperseg);
        assert_eq!(p.psd.len(), nbins);
        let max = p.psd.iter().cloned().fold(0.0, f64::max);
        for &(k, f, want) in bins {
            assert!((p.freq(k) - f).abs() <= 1e-12 * f.max(1.0), "f[{k}] = {} vs {f}", p.freq(k));
            let got = p.psd[k];
            // 1e-10 relative; bins 17 orders below the peak carry FFT rounding
            // of the peak, so they are held to 1e-15 of the peak instead.
            let tol = (1e-10 * want).max(1e-15 * max);
            assert!((got - want).abs() <= tol, "n={n} bin {k}: {got:e} vs scipy {want:e}");
        }
        let s: f64 = p.psd.iter().sum();
        let ws: f64 = p.psd.iter().enumerate().map(|(k, v)| k as f64 * v).sum();
        assert!((s - sum).abs() <= 1e-10 * sum, "sum {s} vs {sum}");
        assert!((ws - wsum).abs() <= 1e-10 * wsum, "weighted sum {ws} vs {wsum}");
    }

    #[test]
    fn welch_matches_scipy_with_the_spec_segments() {
        check(
            100000,
            NPERSEG,
            16385,
            &[
                (0, 0.0, 2.2706728130117512e-05),
                (1, 0.152587890625, 1.1321873670488549e-05),
                (4, 0.6103515625, 1.1153906594613283e-11),
                (48, 7.32421875, 2.114576219076514),
                (49, 7.476806640625, 0.3211540769076265),
                (86, 13.12255859375, 0.5309329726640588),
                (131, 19.989013671875, 1.6706982242875063e-10),
                (1000, 152.587890625, 1.277601866636022e-12),
                (8090, 1234.43603515625, 3.027908841304422e-08),
                (16384, 2500.0, 1.3648924723361192e-17),
            ],
            4.1137799162764335,
            370.19379967462595,
        );
    }

    #[test]
    fn welch_matches_scipy_with_short_segments() {
        check(
            1000,
            256,
            129,
            &[
                (0, 0.0, 0.0008286440870851226),
                (1, 19.53125, 0.005206925669160845),
                (2, 39.0625, 0.0005425150184922585),
                (50, 976.5625, 7.948737230954865e-09),
                (127, 2480.46875, 2.804217421137852e-09),
                (128, 2500.0, 8.042530452708455e-10),
            ],
            0.006812578826160727,
            0.020367277921727864,
        );
    }

    #[test]
    fn welch_uses_one_segment_when_the_record_is_shorter() {
        check(
            300,
            NPERSEG,
            151,
            &[
                (0, 0.0, 2.2387280876019316e-05),
                (1, 16.666666666666664, 0.0001239790218292986),
                (2, 33.33333333333333, 6.087012665295957e-05),
                (75, 1249.9999999999998, 6.051600557173648e-05),
                (149, 2483.333333333333, 3.56540158765529e-09),
                (150, 2499.9999999999995, 1.2082853830433775e-10),
            ],
            0.000515964343592196,
            0.023052915622613523,
        );
    }

    #[test]
    fn white_noise_density_integrates_to_the_variance() {
        // Parseval: Σ psd · df ≈ variance for a long record (deterministic LCG noise).
        let mut s = 12345u64;
        let x: Vec<f64> = (0..200_000)
            .map(|_| {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
            })
            .collect();
        let p = welch(&x, 5000.0, NPERSEG);
        let power: f64 = p.psd.iter().sum::<f64>() * p.df;
        assert!((power - 1.0 / 12.0).abs() < 0.01 / 12.0, "power {power}");
    }

    #[test]
    fn csd_recovers_a_known_gain_and_delay() {
        // y = 0.5 · x delayed by 3 samples: H1 = 0.5 e^{−j 2π f 3/fs} at every bin.
        let fs = 5000.0;
        let x = signal(100_000, fs);
        let y: Vec<f64> = (0..x.len()).map(|i| if i >= 3 { 0.5 * x[i - 3] } else { 0.0 }).collect();
        let (df, pxy) = csd(&x, &y, fs, NPERSEG);
        let pxx = welch(&x, fs, NPERSEG);
        for k in [48usize, 86] {
            let h = pxy[k] / pxx.psd[k];
            let want = Complex::from_polar(0.5, -2.0 * std::f64::consts::PI * k as f64 * df * 3.0 / fs);
            assert!((h - want).norm() < 1e-3, "bin {k}: {h} vs {want}");
        }
        // P_xx from csd(x, x) is the PSD.
        let (_, pxx2) = csd(&x, &x, fs, NPERSEG);
        assert!((pxx2[48].re - pxx.psd[48]).abs() < 1e-12 * pxx.psd[48]);
    }

    #[test]
    fn band_bins_include_exact_edges() {
        let p = Psd { df: 0.5, psd: vec![0.0; 100] };
        assert_eq!(p.bins_in(0.5, 20.0), 1..=40);
        let p = Psd { df: 5000.0 / 32768.0, psd: vec![0.0; 16385] };
        assert_eq!(p.bins_in(0.5, 20.0), 4..=131);
    }
}
