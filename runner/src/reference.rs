//! Ground-motion records as the table's acceleration reference: PEER NGA
//! `.AT2` files and two-column CSV files, resampled to the controller's T_s.
//!
//! # Why linear interpolation
//! Records come at 50–200 Hz; the controller wants a sample every 0.2 ms. Linear
//! interpolation keeps every recorded sample exactly, cannot overshoot or ring
//! (band-limited sinc interpolation rings around every sharp pulse and needs the
//! whole record), and is what the record's own piecewise-linear plot shows. Its
//! in-band loss is sinc²(f/f_rec): −0.14 dB at 20 Hz for a 200 Hz record, but
//! −0.6 dB for 100 Hz and −4.8 dB for 50 Hz, where 20 Hz is already near the
//! record's Nyquist frequency and holds little energy. The "vs reference"
//! metrics compare against the resampled signal the controller was fed, so the
//! choice does not bias them.

use anyhow::{bail, Context, Result};
use clap::ValueEnum;
use std::path::Path;

/// Standard gravity, m/s² per g.
pub const G: f64 = 9.80665;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Units {
    /// Multiples of standard gravity (9.80665 m/s²).
    G,
    /// Metres per second squared.
    #[value(name = "m/s2")]
    Ms2,
}

impl Units {
    fn factor(self) -> f64 {
        match self {
            Units::G => G,
            Units::Ms2 => 1.0,
        }
    }
}

/// A record: sample times (s, increasing) and accelerations (m/s²).
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    pub time: Vec<f64>,
    pub accel: Vec<f64>,
    /// What it was read from, for the report.
    pub source: String,
}

impl Record {
    pub fn duration(&self) -> f64 {
        self.time.last().copied().unwrap_or(0.0)
    }
}

/// Reads `path`: a PEER record (recognised by its content, whatever the
/// extension, or by an `.AT2` extension) or else a two-column CSV.
/// `units` defaults to g for AT2 and m/s² for CSV.
pub fn read(path: &Path, units: Option<Units>) -> Result<Record> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let is_at2 = looks_like_at2(&text) || path.extension().is_some_and(|e| e.eq_ignore_ascii_case("at2"));
    let name = path.display().to_string();
    let rec = if is_at2 {
        parse_at2(&text, units.unwrap_or(Units::G), &name)
    } else {
        parse_csv(&text, units.unwrap_or(Units::Ms2), &name)
    };
    rec.with_context(|| format!("reading the ground-motion record {name}"))
}

/// Whether `text` is a PEER record: its fourth line names both NPTS and DT
/// (a CSV's fourth line is two numbers).
pub fn looks_like_at2(text: &str) -> bool {
    text.lines().nth(3).is_some_and(|l| {
        let u = l.to_ascii_uppercase();
        u.contains("NPTS") && u.contains("DT")
    })
}

/// The number after `key` on `line` (skipping '=', ':' and spaces), as text.
fn field<'a>(line: &'a str, key: &str) -> Option<&'a str> {
    let upper = line.to_ascii_uppercase();
    let at = upper.find(key)? + key.len();
    let rest = line[at..].trim_start_matches(|c: char| c == '=' || c == ':' || c.is_whitespace());
    let end =
        rest.find(|c: char| !(c.is_ascii_digit() || matches!(c, '.' | '-' | '+' | 'e' | 'E'))).unwrap_or(rest.len());
    Some(&rest[..end])
}

/// A PEER record: three header lines, then the count and the step in either
/// style, the NGA one (`NPTS= 2000, DT= .0050 SEC`) or the older one
/// (`   2000    0.0050    NPTS, DT`), then the values, any number per line,
/// sample i at t = i·DT.
pub fn parse_at2(text: &str, units: Units, source: &str) -> Result<Record> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.by_ref().take(4).collect();
    if header.len() < 4 {
        bail!("an AT2 file has 4 header lines; this has {}", header.len());
    }
    let h = header[3];
    let (npts, dt) = match leading_pair(h) {
        Some(pair) => pair,
        None => (
            field(h, "NPTS").and_then(|s| s.parse().ok()).with_context(|| format!("line 4 gives no NPTS: {h:?}"))?,
            field(h, "DT").and_then(|s| s.parse().ok()).with_context(|| format!("line 4 gives no DT: {h:?}"))?,
        ),
    };
    if !(dt > 0.0 && dt.is_finite()) {
        bail!("line 4 gives no positive DT: {h:?}");
    }
    let mut accel = Vec::with_capacity(npts);
    for (i, line) in lines.enumerate() {
        for tok in line.split_whitespace() {
            // Fortran writers sometimes use D for the exponent.
            let v: f64 = tok
                .replace(['D', 'd'], "E")
                .parse()
                .with_context(|| format!("line {}: {tok:?} is not a number", i + 5))?;
            accel.push(v * units.factor());
        }
    }
    if accel.len() != npts {
        bail!("the header says NPTS = {npts} but the file has {} values", accel.len());
    }
    let time = (0..npts).map(|i| i as f64 * dt).collect();
    Ok(Record { time, accel, source: source.to_owned() })
}

/// The older PEER header: a count and a step, then the words NPTS and DT.
fn leading_pair(line: &str) -> Option<(usize, f64)> {
    let mut t = line.split(|c: char| c == ',' || c.is_whitespace()).filter(|t| !t.is_empty());
    let npts = t.next()?.parse().ok()?;
    let dt = t.next()?.parse().ok()?;
    t.next().filter(|w| w.eq_ignore_ascii_case("NPTS"))?;
    Some((npts, dt))
}

/// Two columns, time (s) and acceleration, separated by a comma, semicolon,
/// tab or spaces. Lines that do not start with a number (a header) are skipped.
pub fn parse_csv(text: &str, units: Units, source: &str) -> Result<Record> {
    let (mut time, mut accel) = (Vec::new(), Vec::new());
    for (i, line) in text.lines().enumerate() {
        let fields: Vec<&str> =
            line.split(|c: char| c == ',' || c == ';' || c.is_whitespace()).filter(|f| !f.is_empty()).collect();
        let Some(first) = fields.first() else { continue };
        let Ok(t) = first.trim_matches('"').parse::<f64>() else {
            if time.is_empty() {
                continue; // header
            }
            bail!("line {}: {first:?} is not a time", i + 1);
        };
        let a: f64 = fields
            .get(1)
            .and_then(|s| s.trim_matches('"').parse().ok())
            .with_context(|| format!("line {}: needs a second column, the acceleration", i + 1))?;
        if let Some(&last) = time.last() {
            if t <= last {
                bail!("line {}: time {t} s does not increase (previous {last} s)", i + 1);
            }
        }
        time.push(t);
        accel.push(a * units.factor());
    }
    if time.len() < 2 {
        bail!("needs at least two samples, found {}", time.len());
    }
    Ok(Record { time, accel, source: source.to_owned() })
}

/// The record at t_k = k·ts for k = 0..n, by linear interpolation between the
/// neighbouring samples; zero before the first and after the last sample.
pub fn resample(rec: &Record, ts: f64, n: usize) -> Vec<f64> {
    let (t, a) = (&rec.time, &rec.accel);
    let mut out = Vec::with_capacity(n);
    let mut j = 0; // t[j] <= tk < t[j+1]
    for k in 0..n {
        let tk = k as f64 * ts;
        if tk < t[0] || tk > t[t.len() - 1] {
            out.push(0.0);
            continue;
        }
        while j + 2 < t.len() && t[j + 1] <= tk {
            j += 1;
        }
        let w = (tk - t[j]) / (t[j + 1] - t[j]);
        out.push(a[j] + w * (a[j + 1] - a[j]));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 0.02; // 50 Hz
    const N: usize = 101; // 2 s

    /// A decaying 3 Hz sine sampled at 50 Hz, in g.
    fn record_values() -> Vec<f64> {
        (0..N)
            .map(|i| {
                let t = i as f64 * DT;
                0.3 * (-t / 0.8).exp() * (2.0 * std::f64::consts::PI * 3.0 * t).sin()
            })
            .collect()
    }

    fn at2_text(per_line: usize) -> String {
        let mut s = String::from(
            "PEER NGA STRONG MOTION DATABASE RECORD\nTEST, DECAYING SINE, 3 HZ\nACCELERATION TIME SERIES IN UNITS OF G\n",
        );
        s += &format!("NPTS=  {N}, DT=   .0200 SEC\n");
        for chunk in record_values().chunks(per_line) {
            let line: Vec<String> = chunk.iter().map(|v| format!("{v:e}")).collect();
            s += &format!("  {}\n", line.join("  "));
        }
        s
    }

    /// Expected value at t: linear interpolation written out by hand.
    fn expected(t: f64, scale: f64) -> f64 {
        let x = record_values();
        let i = ((t / DT) + 1e-9).floor() as usize;
        if i >= N - 1 {
            return if (t - (N - 1) as f64 * DT).abs() < 1e-12 { x[N - 1] * scale } else { 0.0 };
        }
        let frac = (t - i as f64 * DT) / DT;
        scale * ((1.0 - frac) * x[i] + frac * x[i + 1])
    }

    fn check_resampled(rec: &Record, scale: f64) {
        let ts = 2e-4;
        let n = 12_000; // 2.4 s: past the record's end
        let r = resample(rec, ts, n);
        assert_eq!(r.len(), n);
        for (k, &v) in r.iter().enumerate() {
            let want = expected(k as f64 * ts, scale);
            assert!((v - want).abs() <= 1e-12 * scale, "k={k}: {v} vs {want}");
        }
        // Exactly the record's samples at its own instants (k = 100·i).
        let x = record_values();
        for i in 0..N {
            assert!((r[100 * i] - scale * x[i]).abs() <= 1e-13 * scale, "sample {i}");
        }
        assert!(r[10_001..].iter().all(|&v| v == 0.0));
    }

    #[test]
    fn at2_is_read_in_g_and_resampled_linearly() {
        for per_line in [5, 4, 1] {
            let rec = parse_at2(&at2_text(per_line), Units::G, "test.AT2").unwrap();
            assert_eq!(rec.time.len(), N);
            assert!((rec.duration() - 2.0).abs() < 1e-12);
            check_resampled(&rec, G);
        }
    }

    #[test]
    fn at2_header_variants_and_errors() {
        let text = at2_text(5).replace("NPTS=  101, DT=   .0200 SEC", "101    0.0200    NPTS, DT");
        check_resampled(&parse_at2(&text, Units::G, "x").unwrap(), G);
        let text = at2_text(5).replace("NPTS=  101, DT=   .0200 SEC", "101  NPTS, DT");
        assert!(parse_at2(&text, Units::G, "x").unwrap_err().to_string().contains("no NPTS"));
        let text = at2_text(5).replace("NPTS=  101, DT=   .0200 SEC", "NPTS=101 DT=0.02");
        assert_eq!(parse_at2(&text, Units::G, "x").unwrap().time.len(), N);
        let text = at2_text(5).replace("NPTS=  101", "NPTS=  102");
        let e = parse_at2(&text, Units::G, "x").unwrap_err();
        assert!(e.to_string().contains("NPTS = 102"), "{e}");
        let text = at2_text(5).replacen("e", "D", 1);
        assert_eq!(parse_at2(&text, Units::G, "x").unwrap().time.len(), N);
    }

    #[test]
    fn csv_is_read_in_metres_per_second_squared() {
        let mut text = String::from("time,acceleration\n");
        for (i, v) in record_values().iter().enumerate() {
            text += &format!("{:?},{v:e}\n", i as f64 * DT);
        }
        let rec = parse_csv(&text, Units::Ms2, "test.csv").unwrap();
        check_resampled(&rec, 1.0);
        let rec_g = parse_csv(&text, Units::G, "test.csv").unwrap();
        assert!((rec_g.accel[5] - G * rec.accel[5]).abs() < 1e-15);
    }

    #[test]
    fn csv_errors_name_the_line() {
        let e = parse_csv("0,1\n0.1,2\n0.05,3\n", Units::Ms2, "x").unwrap_err();
        assert!(e.to_string().contains("line 3"), "{e}");
        let e = parse_csv("0,1\n0.1\n", Units::Ms2, "x").unwrap_err();
        assert!(e.to_string().contains("line 2"), "{e}");
        assert!(parse_csv("t,a\n0,1\n", Units::Ms2, "x").is_err());
    }

    /// The two header styles, as files: recognised by content whatever the
    /// extension, read in g. The fixtures hold 8 values at DT = 5 ms, written
    /// with 5 significant digits, so they must come back to 1e-15 relative.
    #[test]
    fn peer_files_of_both_header_styles_are_read_by_content() {
        let want = [1e-3, 2e-3, -3e-3, 4e-3, 5e-3, -6e-3, 7e-3, 8e-3];
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
        for file in ["peer-old-header.txt", "peer-nga-header.AT2"] {
            let text = std::fs::read_to_string(dir.join(file)).unwrap();
            assert!(looks_like_at2(&text), "{file}");
            let rec = read(&dir.join(file), None).unwrap();
            assert_eq!(rec.accel.len(), want.len(), "{file}");
            for (i, (&a, &w)) in rec.accel.iter().zip(&want).enumerate() {
                assert!((a - w * G).abs() <= 1e-15 * G, "{file} sample {i}: {a}");
                assert!((rec.time[i] - 0.005 * i as f64).abs() < 1e-15);
            }
        }
        // A CSV whose fourth line is numbers stays a CSV.
        assert!(!looks_like_at2("t,a\n0,1\n0.1,2\n0.2,3\n"));
    }
}
