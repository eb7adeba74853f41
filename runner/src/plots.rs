//! Figures in SVG and PNG, like the paper's: the reference and its spectrum
//! (Fig. 4), each specimen without and with the DOB beside the bare table
//! (Figs 5, 7, 8), and the PSD deviation with the ±3 dB band.
//!
//! PNG text is rendered with a bundled DejaVu Sans (assets/, Bitstream Vera
//! licence) through plotters' ab_glyph feature, so no fontconfig or freetype is
//! needed at build or run time.

use crate::batch::{pairs, Outcome, Results};
use crate::metrics::{deviation_curve, BAND, TOLERANCE_DB};
use crate::spectra::Psd;
use anyhow::{anyhow, Result};
use plotters::coord::combinators::{LogCoord, WithKeyPoints};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

const SIZE: (u32, u32) = (1400, 900);
const BARE: RGBColor = RGBColor(0, 0, 0);
const OFF: RGBColor = RGBColor(214, 39, 40);
const ON: RGBColor = RGBColor(31, 119, 180);
const REF: RGBColor = RGBColor(150, 150, 150);

fn register_font() -> Result<()> {
    static ONCE: Once = Once::new();
    let mut ok = true;
    ONCE.call_once(|| ok = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).is_ok());
    if ok {
        Ok(())
    } else {
        Err(anyhow!("the bundled DejaVu Sans font does not load"))
    }
}

fn err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("drawing a figure: {e:?}")
}

/// Draws the same figure into `<stem>.svg` and `<stem>.png`.
macro_rules! render {
    ($dir:expr, $stem:expr, |$root:ident| $body:expr) => {{
        let svg = $dir.join(format!("{}.svg", $stem));
        {
            let $root = SVGBackend::new(&svg, SIZE).into_drawing_area();
            $root.fill(&WHITE).map_err(err)?;
            $body?;
            $root.present().map_err(err)?;
        }
        let png = $dir.join(format!("{}.png", $stem));
        {
            let $root = BitMapBackend::new(&png, SIZE).into_drawing_area();
            $root.fill(&WHITE).map_err(err)?;
            $body?;
            $root.present().map_err(err)?;
        }
        Ok::<(), anyhow::Error>(())
    }};
}

/// (t, x) pairs of `x` sampled every `h`, between `t0` and `t1`, every `every`-th sample.
fn trace(x: &[f64], h: f64, t0: f64, t1: f64, every: usize) -> Vec<(f64, f64)> {
    let a = (t0 / h).round() as usize;
    let b = ((t1 / h).round() as usize).min(x.len());
    (a..b).step_by(every.max(1)).map(|i| (i as f64 * h, x[i])).collect()
}

/// (f, psd) pairs between `lo` and `hi`, floored at `floor` for the log axis.
fn spectrum(p: &Psd, lo: f64, hi: f64, floor: f64) -> Vec<(f64, f64)> {
    p.bins_in(lo, hi).filter(|&k| k > 0).map(|k| (p.freq(k), p.psd[k].max(floor))).collect()
}

/// Decades spanning the spectrum's values in the band, for the log y axis.
fn psd_range(ps: &[&Psd], lo: f64, hi: f64) -> (f64, f64) {
    let vals = ps.iter().flat_map(|p| p.bins_in(lo, hi).filter(|&k| k > 0).map(|k| p.psd[k]));
    let max = vals.fold(f64::MIN_POSITIVE, f64::max);
    let top = 10f64.powf(max.log10().ceil());
    (top * 1e-5, top)
}

/// The test signal's target PSD shape (docs/test-signal.md), 1 on the flat part.
fn target_shape(f: f64) -> f64 {
    match f {
        f if !(0.5..=20.0).contains(&f) => 0.0,
        f if f < 2.0 => (f / 2.0).powi(2),
        f if f <= 15.0 => 1.0,
        f => (15.0 / f).powi(8),
    }
}

/// A PSD panel: log frequency axis over `x`, log PSD axis over `y`, labelled mesh.
#[allow(clippy::type_complexity)]
fn psd_chart<'a, DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    caption: &str,
    x: (f64, f64),
    y: (f64, f64),
) -> Result<ChartContext<'a, DB, Cartesian2d<WithKeyPoints<LogCoord<f64>>, WithKeyPoints<LogCoord<f64>>>>> {
    let mut c = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 26))
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d(freq_axis(x.0, x.1), log_axis(y.0, y.1, &[1.0]))
        .map_err(err)?;
    c.configure_mesh()
        .x_desc("frequency [Hz]")
        .y_desc("PSD [(m/s²)²/Hz]")
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .label_style(("sans-serif", 18))
        .draw()
        .map_err(err)?;
    Ok(c)
}

/// A log frequency axis over [lo, hi] with ticks at 1-2-5 steps and light lines at every integer multiple.
fn freq_axis(lo: f64, hi: f64) -> WithKeyPoints<LogCoord<f64>> {
    log_axis(lo, hi, &[1.0, 2.0, 5.0])
}

/// A log axis with labelled ticks at `marks` × 10^k and light lines at 1..9 × 10^k.
fn log_axis(lo: f64, hi: f64, marks: &[f64]) -> WithKeyPoints<LogCoord<f64>> {
    let decades = (lo.log10().floor() as i32)..=(hi.log10().ceil() as i32);
    let inside = |v: &f64| *v >= lo * (1.0 - 1e-9) && *v <= hi * (1.0 + 1e-9);
    let bold: Vec<f64> =
        decades.clone().flat_map(|d| marks.iter().map(move |m| m * 10f64.powi(d))).filter(inside).collect();
    let light: Vec<f64> = decades.flat_map(|d| (1..10).map(move |m| m as f64 * 10f64.powi(d))).filter(inside).collect();
    (lo..hi).log_scale().with_key_points(bold).with_light_points(light)
}

/// Tick text: "0.5", "2", "20", and "1e-5" for small or large values.
fn tick(v: &f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e4).contains(&a) {
        format!("{v:.0e}")
    } else if (v - v.round()).abs() < 1e-9 {
        format!("{v:.0}")
    } else {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    }
}

fn fig_reference<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, o: &Outcome, h: f64, nperseg: usize) -> Result<()> {
    let (top, bottom) = root.split_vertically(SIZE.1 / 2);
    let external = o.resolved.applied.iter().any(|a| a.starts_with("controller.reference_source = external"));
    let title = if external {
        "Acceleration reference (external record, resampled to Ts)"
    } else {
        "Acceleration reference (test signal, docs/test-signal.md; cf. paper Fig. 4)"
    };
    let dur = o.a_ref.len() as f64 * h;
    let amax = o.a_ref.iter().fold(0.0f64, |m, v| m.max(v.abs())) * 1.1;
    let mut c = ChartBuilder::on(&top)
        .caption(title, ("sans-serif", 26))
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d(0.0..dur, -amax..amax)
        .map_err(err)?;
    c.configure_mesh().x_desc("time [s]").y_desc("a_ref [m/s²]").label_style(("sans-serif", 18)).draw().map_err(err)?;
    c.draw_series(LineSeries::new(trace(&o.a_ref, h, 0.0, dur, 5), ON.stroke_width(1))).map_err(err)?;

    let (lo, hi) = (0.2, 50.0);
    let (ymin, ymax) = psd_range(&[&o.psd_ref], lo, hi);
    let mut c = psd_chart(
        &bottom,
        &format!("Its power spectral density (Welch, {}-point Hann segments)", nperseg),
        (lo, hi),
        (ymin, ymax),
    )?;
    c.draw_series(LineSeries::new(spectrum(&o.psd_ref, lo, hi, ymin), ON.stroke_width(2)))
        .map_err(err)?
        .label("reference")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], ON.stroke_width(2)));
    if !external {
        let p = &o.psd_ref;
        let flat = p.bins_in(2.0, 15.0).map(|k| p.psd[k]).sum::<f64>() / p.bins_in(2.0, 15.0).count().max(1) as f64;
        let shape: Vec<(f64, f64)> = (0..=400)
            .map(|i| 0.5 * (40.0f64).powf(i as f64 / 400.0))
            .map(|f| (f, (flat * target_shape(f)).max(ymin)))
            .collect();
        c.draw_series(LineSeries::new(shape, BARE.stroke_width(1)))
            .map_err(err)?
            .label("target shape: (f/2)², flat, (15/f)⁸")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BARE.stroke_width(1)));
    }
    c.configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE.mix(0.8))
        .label_font(("sans-serif", 18))
        .draw()
        .map_err(err)?;
    Ok(())
}

fn fig_specimen<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    bare: &Outcome,
    off: &Outcome,
    on: &Outcome,
    h: f64,
    title: &str,
) -> Result<()> {
    let (top, bottom) = root.split_vertically(SIZE.1 * 2 / 5);
    // A 3 s window in the middle of the record: 40 s of 20 Hz content is a blur.
    let dur = bare.a_table.len() as f64 * h;
    let t0 = if dur >= 24.0 { 20.0 } else { 0.4 * dur };
    let t1 = (t0 + 3.0).min(dur);
    let all = [bare, off, on];
    let amax = all.iter().flat_map(|o| trace(&o.a_table, h, t0, t1, 1)).fold(0.0f64, |m, (_, v)| m.max(v.abs())) * 1.1;
    let series: [(&Outcome, RGBColor, &str); 3] =
        [(bare, BARE, "bare table"), (off, OFF, "specimen, DOB off"), (on, ON, "specimen, DOB on")];
    let mut c = ChartBuilder::on(&top)
        .caption(format!("{title}: table acceleration (cf. paper Figs 5, 7, 8)"), ("sans-serif", 26))
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d(t0..t1, -amax..amax)
        .map_err(err)?;
    c.configure_mesh()
        .x_desc("time [s]")
        .y_desc("table acceleration [m/s²]")
        .label_style(("sans-serif", 18))
        .draw()
        .map_err(err)?;
    for (o, col, name) in series {
        c.draw_series(LineSeries::new(trace(&o.a_table, h, t0, t1, 2), col.stroke_width(2)))
            .map_err(err)?
            .label(name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(2)));
    }
    c.configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE.mix(0.8))
        .label_font(("sans-serif", 18))
        .draw()
        .map_err(err)?;

    let (lo, hi) = (0.3, 30.0);
    let (ymin, ymax) = psd_range(&[&bare.psd_table, &off.psd_table, &on.psd_table], lo, hi);
    let ymin = ymin.max(ymax * 1e-4);
    let mut c = psd_chart(&bottom, "Power spectral density of the table acceleration", (lo, hi), (ymin, ymax))?;
    c.draw_series(LineSeries::new(spectrum(&bare.psd_ref, lo, hi, ymin), REF.stroke_width(1)))
        .map_err(err)?
        .label("reference")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], REF.stroke_width(1)));
    for (o, col, name) in series {
        c.draw_series(LineSeries::new(spectrum(&o.psd_table, lo, hi, ymin), col.stroke_width(2)))
            .map_err(err)?
            .label(name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(2)));
    }
    c.configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .border_style(BLACK)
        .background_style(WHITE.mix(0.8))
        .label_font(("sans-serif", 18))
        .draw()
        .map_err(err)?;
    Ok(())
}

/// One line of a deviation panel: (frequency, dB) points, colour, legend.
type Line<'a> = (Vec<(f64, f64)>, RGBColor, &'a str);

/// One panel of a deviation figure.
struct Panel<'a> {
    title: String,
    lines: Vec<Line<'a>>,
}

fn fig_deviation<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, caption: &str, panels: &[Panel]) -> Result<()> {
    let titled = root.titled(caption, ("sans-serif", 28)).map_err(err)?;
    let cols = if panels.len() > 4 { 3 } else { 2.min(panels.len().max(1)) };
    let rows = panels.len().div_ceil(cols).max(1);
    let areas = titled.split_evenly((rows, cols));
    for (panel, area) in panels.iter().zip(areas.iter()) {
        let worst = panel
            .lines
            .iter()
            .flat_map(|(l, ..)| l.iter().map(|p| p.1.abs()))
            .filter(|v| v.is_finite())
            .fold(0.0, f64::max);
        let y = (worst * 1.15).clamp(TOLERANCE_DB * 2.0, 40.0);
        let mut c = ChartBuilder::on(area)
            .caption(&panel.title, ("sans-serif", 22))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(freq_axis(BAND.0, BAND.1), -y..y)
            .map_err(err)?;
        c.configure_mesh()
            .x_desc("frequency [Hz]")
            .y_desc("deviation [dB]")
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .label_style(("sans-serif", 16))
            .draw()
            .map_err(err)?;
        c.draw_series([Rectangle::new(
            [(BAND.0, -TOLERANCE_DB), (BAND.1, TOLERANCE_DB)],
            RGBColor(120, 200, 120).mix(0.25).filled(),
        )])
        .map_err(err)?
        .label("±3 dB")
        .legend(|(x, y)| Rectangle::new([(x, y - 6), (x + 20, y + 6)], RGBColor(120, 200, 120).mix(0.4).filled()));
        c.draw_series(LineSeries::new([(BAND.0, 0.0), (BAND.1, 0.0)], BLACK.mix(0.5).stroke_width(1))).map_err(err)?;
        for (line, col, name) in &panel.lines {
            let col = *col;
            let pts: Vec<(f64, f64)> = line.iter().map(|&(f, d)| (f, d.clamp(-y, y))).collect();
            c.draw_series(LineSeries::new(pts, col.stroke_width(2)))
                .map_err(err)?
                .label(*name)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(2)));
        }
        c.configure_series_labels()
            .position(SeriesLabelPosition::LowerLeft)
            .border_style(BLACK)
            .background_style(WHITE.mix(0.8))
            .label_font(("sans-serif", 15))
            .draw()
            .map_err(err)?;
    }
    Ok(())
}

/// Writes every figure into `dir`; returns (stem, caption) of each.
pub fn write_all(dir: &Path, r: &Results) -> Result<Vec<(String, String)>> {
    register_font()?;
    let h = r.h;
    let mut out = Vec::new();
    let Some(bare) = r.baseline.map(|i| &r.outcomes[i]) else {
        return Ok(out);
    };
    render!(dir, "fig-reference", |root| fig_reference(&root, bare, h, r.nperseg))?;
    out.push(("fig-reference".into(), "Reference waveform and its PSD (cf. Fig. 4)".into()));
    let prs = pairs(r);
    for p in &prs {
        let stem = format!("fig-specimen-{}", p.group);
        let title = p.off.scenario.specimen.map_or(p.group.to_owned(), |s| s.title());
        render!(dir, stem, |root| fig_specimen(&root, bare, p.off, p.on, h, &title))?;
        out.push((stem, format!("{title}: time response and PSD without and with the DOB, beside the bare table")));
    }
    // Deviation vs bare: one panel per specimen; the bare table itself vs the reference.
    let mut vs_bare = Vec::new();
    let mut vs_ref = Vec::new();
    let bare_group: Vec<&Outcome> = r.outcomes.iter().filter(|o| o.scenario.group == bare.scenario.group).collect();
    vs_ref.push(Panel {
        title: format!("{} vs reference", bare.scenario.specimen.map_or("baseline".into(), |s| s.title())),
        lines: bare_group
            .iter()
            .map(|o| {
                (
                    deviation_curve(&o.psd_table, &o.psd_ref),
                    if o.resolved.dob { ON } else { OFF },
                    if o.resolved.dob { "DOB on" } else { "DOB off" },
                )
            })
            .collect(),
    });
    // Each run against its own baseline (the same configuration without the specimen).
    let base_of = |o: &Outcome| o.baseline.map_or(bare, |i| &r.outcomes[i]);
    for p in &prs {
        let title = p.off.scenario.specimen.map_or(p.group.to_owned(), |s| s.title());
        vs_bare.push(Panel {
            title: format!("{title} vs bare table"),
            lines: vec![
                (deviation_curve(&p.off.psd_table, &base_of(p.off).psd_table), OFF, "DOB off"),
                (deviation_curve(&p.on.psd_table, &base_of(p.on).psd_table), ON, "DOB on"),
            ],
        });
        vs_ref.push(Panel {
            title: format!("{title} vs reference"),
            lines: vec![
                (deviation_curve(&p.off.psd_table, &p.off.psd_ref), OFF, "DOB off"),
                (deviation_curve(&p.on.psd_table, &p.on.psd_ref), ON, "DOB on"),
            ],
        });
    }
    if !vs_bare.is_empty() {
        render!(dir, "fig-deviation-vs-bare", |root| fig_deviation(
            &root,
            "PSD deviation from the bare table, 10 log10(P/P_bare)",
            &vs_bare
        ))?;
        out.push((
            "fig-deviation-vs-bare".into(),
            "PSD deviation from the bare table per specimen, with the ±3 dB band".into(),
        ));
    }
    render!(dir, "fig-deviation-vs-reference", |root| fig_deviation(
        &root,
        "PSD deviation from the reference, 10 log10(P/P_ref)",
        &vs_ref
    ))?;
    out.push((
        "fig-deviation-vs-reference".into(),
        "PSD deviation from the reference per scenario, with the ±3 dB band".into(),
    ));
    Ok(out)
}
