//! `shaketable calibrate`: run one record on the table as configured, identify
//! the actuator's K_sv, K_a and C_al from its own signals (see [`identify`]),
//! print them with their confidence, and write them as a fragment that `run`
//! and `paper` read with `--nominal FILE`.

use crate::batch::Results;
use crate::fmu::{Fmu, Value};
use crate::identify::{identify, Estimate, Known};
use anyhow::{bail, Context, Result};
use std::path::Path;

/// The controller's nominal parameters the identification replaces, in the
/// order of [`Estimate::value`], with their units.
pub const IDENTIFIED: [(&str, &str); 3] = [("dob_K_sv", "m3/(s.V)"), ("dob_K_a", "m3/Pa"), ("dob_C_al", "m3/(Pa.s)")];

/// Corner of the identification's low-pass \[Hz\].
pub const FILTER_HZ: f64 = 100.0;

/// A Real controller parameter as the run used it: the value applied, else the start value.
fn controller_real(ctrl: &Fmu, applied: &[(u32, Value)], name: &str) -> Result<f64> {
    let vr = ctrl.vr(name)?;
    let v = applied.iter().rev().find(|(r, _)| *r == vr).map(|(_, v)| *v).map_or_else(|| ctrl.start_value(name), Ok)?;
    match v {
        Value::Real(x) => Ok(x),
        other => bail!("controller.{name} = {other} is not a Real"),
    }
}

/// What `calibrate` found: the estimate over the whole record, and the
/// relative spread between the estimates of its two halves, a confidence that
/// also covers what the residual's statistics miss (model and sampling errors).
pub struct Calibration {
    pub estimate: Estimate,
    /// |θ(first half) − θ(second half)| / |θ|.
    pub half_spread: [f64; 3],
    /// The nominal values the estimate replaces.
    pub nominal: [f64; 3],
}

/// Identify from the (single) run of `results`.
pub fn from_run(ctrl: &Fmu, results: &Results) -> Result<Calibration> {
    let o = results.outcomes.first().context("calibrate: no run")?;
    let col = |n: &str| o.rec.column(n).with_context(|| format!("calibrate: the run recorded no {n}"));
    let (v, y, p) =
        (col("controller.valve_command")?, col("plant.piston_displacement")?, col("plant.cylinder_pressure")?);
    let applied = &o.resolved.controller;
    let known = Known {
        ts: results.h,
        a_a: controller_real(ctrl, applied, "dob_A_a")?,
        omega_sv: controller_real(ctrl, applied, "dob_omega_sv")?,
        zeta_sv: controller_real(ctrl, applied, "dob_zeta_sv")?,
        filter_hz: FILTER_HZ,
    };
    let n = v.len();
    let fit = |r| identify(v, y, p, &known, r).map_err(anyhow::Error::msg);
    let estimate = fit(0..n)?;
    let (a, b) = (fit(0..n / 2)?, fit(n / 2..n)?);
    let mut half_spread = [0.0; 3];
    let mut nominal = [0.0; 3];
    for i in 0..3 {
        half_spread[i] = ((a.value[i] - b.value[i]) / estimate.value[i]).abs();
        nominal[i] = controller_real(ctrl, applied, IDENTIFIED[i].0)?;
    }
    Ok(Calibration { estimate, half_spread, nominal })
}

/// The printed table, one row per parameter: nominal, identified, change,
/// 2σ from the residual (white-noise assumption) and the two halves' spread.
pub fn table(c: &Calibration) -> String {
    let est = &c.estimate;
    let mut s = format!("Identified from {} samples (residual {:.2e} of A_a s L Y_p):\n", est.samples, est.residual);
    s += &format!(
        "  {:<10} {:>12} {:>12} {:>10} {:>10} {:>12}\n",
        "parameter", "nominal", "identified", "change", "2σ", "halves differ"
    );
    for (i, (name, unit)) in IDENTIFIED.iter().enumerate() {
        let v = est.value[i];
        s += &format!(
            "  {:<10} {:>12.5e} {:>12.5e} {:>+9.3}% {:>9.1e}% {:>11.1e}%  {unit}\n",
            name,
            c.nominal[i],
            v,
            100.0 * (v / c.nominal[i] - 1.0),
            200.0 * est.std_error[i] / v.abs(),
            100.0 * c.half_spread[i]
        );
    }
    s
}

/// The `--nominal` fragment: one `controller.NAME=VALUE` per line.
pub fn fragment(est: &Estimate, command: &str) -> String {
    let mut s = format!(
        "# Actuator parameters identified by `shaketable calibrate`\n# ({command}).\n# Read by `shaketable run|paper --nominal FILE`; one FMU.VARIABLE=VALUE per line.\n"
    );
    for (i, (name, _)) in IDENTIFIED.iter().enumerate() {
        s += &format!("controller.{name}={:e}\n", est.value[i]);
    }
    s
}

/// Reads a `--nominal` fragment into assignments (comments and blank lines skipped).
pub fn read_fragment(path: &Path) -> Result<Vec<crate::scenario::Assignment>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading --nominal {}", path.display()))?;
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
        .map(|(i, l)| {
            l.trim().parse().map_err(|e: String| anyhow::anyhow!("--nominal {}, line {}: {e}", path.display(), i + 1))
        })
        .collect()
}
