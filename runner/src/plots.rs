//! Figures in SVG and PNG, like the paper's: the reference and its spectrum
//! (Fig. 4), each specimen without and with the DOB beside the bare table
//! (the paper shows the 6.6 Hz specimen in Figs 5 and 8, the 3.9 Hz one in
//! Fig. 7), and the PSD deviation with the ±3 dB band.
//!
//! As in a journal: legends sit beside the panels, never over data; the time
//! window is stated; a spectrum below the axis floor is left out, not drawn
//! along the bottom; frequency axes span the 0.5–20 Hz band with ticks at
//! both ends; the right margin keeps the last tick label whole.
//!
//! PNG text is rendered with a bundled DejaVu Sans (assets/, Bitstream Vera
//! licence) through plotters' ab_glyph feature, so no fontconfig or freetype is
//! needed at build or run time.

use crate::batch::{Outcome, Results};
use crate::metrics::{deviation_curve, BAND, TOLERANCE_DB};
use crate::spectra::Psd;
use crate::summary::Summary;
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
/// The bare table when it lies beneath the other runs.
const BARE_WIDE: RGBColor = RGBColor(175, 175, 175);
const BAND_FILL: RGBColor = RGBColor(120, 200, 120);
/// Width of the legend strip beside the panels, px.
const LEGEND_W: u32 = 270;
/// Margin right of a panel, so the last x tick label is not cut.
const RIGHT: u32 = 40;

/// A legend entry: a line (colour, width) or a filled band, and its text.
enum Key<'a> {
    Line(RGBColor, u32, &'a str),
    Band(RGBColor, &'a str),
}

/// Draws `keys` one under the other from the top of `area` (a strip beside the panels).
fn legend<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, top: i32, keys: &[Key]) -> Result<()> {
    let font = ("sans-serif", 19).into_font();
    for (i, k) in keys.iter().enumerate() {
        let y = top + 30 * i as i32;
        let text = match *k {
            Key::Line(col, w, text) => {
                area.draw(&PathElement::new(vec![(10, y), (45, y)], col.stroke_width(w))).map_err(err)?;
                text
            }
            Key::Band(col, text) => {
                area.draw(&Rectangle::new([(10, y - 8), (45, y + 8)], col.mix(0.35).filled())).map_err(err)?;
                text
            }
        };
        area.draw(&Text::new(text.to_owned(), (55, y - 10), font.clone())).map_err(err)?;
    }
    Ok(())
}

/// The runs of consecutive points whose y lies within [lo, hi]: a line is broken
/// where it leaves the axis rather than drawn along its edge.
fn within(points: &[(f64, f64)], lo: f64, hi: f64) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = vec![];
    let mut run = vec![];
    for &(x, y) in points {
        if y.is_finite() && (lo..=hi).contains(&y) {
            run.push((x, y));
        } else if !run.is_empty() {
            out.push(std::mem::take(&mut run));
        }
    }
    if !run.is_empty() {
        out.push(run);
    }
    out
}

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

/// (f, psd) pairs between `lo` and `hi`.
fn spectrum(p: &Psd, lo: f64, hi: f64) -> Vec<(f64, f64)> {
    p.bins_in(lo, hi).filter(|&k| k > 0).map(|k| (p.freq(k), p.psd[k])).collect()
}

/// Draws `points` on a chart as a line broken wherever it leaves [lo, hi].
macro_rules! draw_within {
    ($chart:expr, $points:expr, $lo:expr, $hi:expr, $style:expr) => {{
        for run in within(&$points, $lo, $hi) {
            $chart.draw_series(LineSeries::new(run, $style)).map_err(err)?;
        }
    }};
}

/// Whole decades spanning the spectra's values in the band (at most five), for the log y axis.
fn psd_range(ps: &[&Psd], lo: f64, hi: f64) -> (f64, f64) {
    let vals: Vec<f64> =
        ps.iter().flat_map(|p| p.bins_in(lo, hi).filter(|&k| k > 0).map(|k| p.psd[k])).filter(|v| *v > 0.0).collect();
    let max = vals.iter().copied().fold(f64::MIN_POSITIVE, f64::max);
    let min = vals.iter().copied().fold(max, f64::min);
    let top = 10f64.powf(max.log10().ceil());
    let bottom = 10f64.powf(min.log10().floor()).max(top * 1e-5);
    (bottom, top)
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
        .margin_right(RIGHT)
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
    let (panels, strip) = root.split_horizontally(SIZE.0 - LEGEND_W);
    let (top, bottom) = panels.split_vertically(SIZE.1 / 2);
    let external = o.resolved.applied.iter().any(|a| a.starts_with("controller.reference_source = external"));
    let dur = o.a_ref.len() as f64 * h;
    let title = if external {
        format!("Acceleration reference: external record resampled to Ts, 0–{dur:.0} s")
    } else {
        format!("Acceleration reference: the test signal, 0–{dur:.0} s (cf. paper Fig. 4)")
    };
    let amax = o.a_ref.iter().fold(0.0f64, |m, v| m.max(v.abs())) * 1.1;
    let mut c = ChartBuilder::on(&top)
        .caption(title, ("sans-serif", 26))
        .margin(15)
        .margin_right(RIGHT)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d(0.0..dur, -amax..amax)
        .map_err(err)?;
    c.configure_mesh().x_desc("time [s]").y_desc("a_ref [m/s²]").label_style(("sans-serif", 18)).draw().map_err(err)?;
    c.draw_series(LineSeries::new(trace(&o.a_ref, h, 0.0, dur, 5), ON.stroke_width(1))).map_err(err)?;

    let (lo, hi) = BAND;
    let (ymin, ymax) = psd_range(&[&o.psd_ref], lo, hi);
    let df = 1.0 / (nperseg as f64 * h);
    let caption = format!("Its power spectral density (Welch, {nperseg}-point Hann segments, Δf = {df:.3} Hz)");
    let mut c = psd_chart(&bottom, &caption, (lo, hi), (ymin, ymax))?;
    draw_within!(c, spectrum(&o.psd_ref, lo, hi), ymin, ymax, ON.stroke_width(2));
    let mut keys = vec![Key::Line(ON, 2, "reference")];
    if !external {
        let p = &o.psd_ref;
        let flat = p.bins_in(2.0, 15.0).map(|k| p.psd[k]).sum::<f64>() / p.bins_in(2.0, 15.0).count().max(1) as f64;
        let shape: Vec<(f64, f64)> =
            (0..=400).map(|i| lo * (hi / lo).powf(i as f64 / 400.0)).map(|f| (f, flat * target_shape(f))).collect();
        draw_within!(c, shape, ymin, ymax, BARE.stroke_width(1));
        keys.push(Key::Line(BARE, 1, "target: (f/2)², flat, (15/f)⁸"));
    }
    legend(&strip, (SIZE.1 / 2 + 80) as i32, &keys)
}

/// The paper's figures that show this specimen, for the caption.
fn paper_figures(group: &str) -> &'static str {
    match group {
        "6.6Hz" => " (cf. paper Fig. 5, DOB off, and Fig. 8, DOB on)",
        "3.9Hz" => " (cf. paper Fig. 7, DOB on)",
        _ => "",
    }
}

fn fig_specimen<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    bare: &Outcome,
    off: &Outcome,
    on: &Outcome,
    h: f64,
    title: &str,
) -> Result<()> {
    let (panels, strip) = root.split_horizontally(SIZE.0 - LEGEND_W);
    let (top, bottom) = panels.split_vertically(SIZE.1 * 2 / 5);
    // A 3 s window in the middle of the record: 40 s of 20 Hz content is a blur.
    let dur = bare.a_table.len() as f64 * h;
    let t0 = if dur >= 24.0 { 20.0 } else { 0.4 * dur };
    let t1 = (t0 + 3.0).min(dur);
    // Bare table beneath, widest and light; the DOB-on run on top, thinnest: all three show where they coincide.
    let series: [(&Outcome, RGBColor, u32, &str); 3] =
        [(bare, BARE_WIDE, 7, "bare table"), (off, OFF, 4, "specimen, DOB off"), (on, ON, 2, "specimen, DOB on")];
    let amax = series.iter().flat_map(|s| trace(&s.0.a_table, h, t0, t1, 1)).fold(0.0f64, |m, (_, v)| m.max(v.abs()));
    let mut c = ChartBuilder::on(&top)
        .caption(format!("{title}: table acceleration, {t0:.0}–{t1:.0} s of the {dur:.0} s run"), ("sans-serif", 26))
        .margin(15)
        .margin_right(RIGHT)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d(t0..t1, -amax * 1.1..amax * 1.1)
        .map_err(err)?;
    c.configure_mesh()
        .x_desc("time [s]")
        .y_desc("table acceleration [m/s²]")
        .label_style(("sans-serif", 18))
        .draw()
        .map_err(err)?;
    for (o, col, w, _) in series {
        c.draw_series(LineSeries::new(trace(&o.a_table, h, t0, t1, 2), col.stroke_width(w))).map_err(err)?;
    }

    let (lo, hi) = BAND;
    let (ymin, ymax) = psd_range(&[&bare.psd_table, &off.psd_table, &on.psd_table], lo, hi);
    let mut c = psd_chart(&bottom, "Power spectral density of the table acceleration", (lo, hi), (ymin, ymax))?;
    for (o, col, w, _) in series {
        draw_within!(c, spectrum(&o.psd_table, lo, hi), ymin, ymax, col.stroke_width(w));
    }
    draw_within!(c, spectrum(&bare.psd_ref, lo, hi), ymin, ymax, BARE.stroke_width(1));
    let mut keys: Vec<Key> = series.iter().map(|&(_, col, w, name)| Key::Line(col, w, name)).collect();
    keys.push(Key::Line(BARE, 1, "reference (PSD only)"));
    legend(&strip, 80, &keys)
}

/// One line of a deviation panel: (frequency, dB) points, colour, width, legend.
type Line<'a> = (Vec<(f64, f64)>, RGBColor, u32, &'a str);

/// One panel of a deviation figure.
struct Panel<'a> {
    title: String,
    lines: Vec<Line<'a>>,
}

fn fig_deviation<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, caption: &str, panels: &[Panel]) -> Result<()> {
    let titled = root.margin(12, 0, 0, 0).titled(caption, ("sans-serif", 28)).map_err(err)?;
    let (grid, strip) = titled.split_horizontally(SIZE.0 - LEGEND_W);
    let cols = if panels.len() > 4 { 3 } else { 2.min(panels.len().max(1)) };
    let rows = panels.len().div_ceil(cols).max(1);
    let areas = grid.split_evenly((rows, cols));
    for (panel, area) in panels.iter().zip(areas.iter()) {
        let worst = panel
            .lines
            .iter()
            .flat_map(|(l, ..)| l.iter().map(|p| p.1.abs()))
            .filter(|v| v.is_finite())
            .fold(0.0, f64::max);
        let y = (worst * 1.15).clamp(TOLERANCE_DB * 2.0, 40.0);
        let mut c = ChartBuilder::on(area)
            .caption(&panel.title, ("sans-serif", 21))
            .margin(10)
            .margin_right(RIGHT)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(freq_axis(BAND.0, BAND.1), -y..y)
            .map_err(err)?;
        c.configure_mesh()
            .x_desc("frequency [Hz]")
            .y_desc("deviation [dB]")
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .label_style(("sans-serif", 17))
            .draw()
            .map_err(err)?;
        c.draw_series([Rectangle::new(
            [(BAND.0, -TOLERANCE_DB), (BAND.1, TOLERANCE_DB)],
            BAND_FILL.mix(0.25).filled(),
        )])
        .map_err(err)?;
        c.draw_series(LineSeries::new([(BAND.0, 0.0), (BAND.1, 0.0)], BLACK.mix(0.5).stroke_width(1))).map_err(err)?;
        for (line, col, w, _) in &panel.lines {
            draw_within!(c, line, -y, y, col.stroke_width(*w));
        }
    }
    let mut keys = vec![Key::Band(BAND_FILL, "±3 dB")];
    for (_, col, w, name) in panels.iter().flat_map(|p| &p.lines) {
        if !keys.iter().any(|k| matches!(k, Key::Line(_, _, n) if n == name)) {
            keys.push(Key::Line(*col, *w, name));
        }
    }
    legend(&strip, 60, &keys)
}

/// Writes every figure into `dir`; returns (stem, caption) of each.
pub fn write_all(dir: &Path, r: &Results, sum: &Summary) -> Result<Vec<(String, String)>> {
    register_font()?;
    let h = r.h;
    let mut out = Vec::new();
    let Some(bare) = r.baseline.map(|i| &r.outcomes[i]) else {
        return Ok(out);
    };
    render!(dir, "fig-reference", |root| fig_reference(&root, bare, h, r.nperseg))?;
    out.push(("fig-reference".into(), "Reference waveform and its PSD (cf. paper Fig. 4)".into()));
    let prs = &sum.pairs;
    // Each run against its own baseline (the same configuration without the specimen).
    let base_of = |o: &Outcome| o.baseline.map_or(bare, |i| &r.outcomes[i]);
    for p in prs {
        let stem = format!("fig-specimen-{}", p.group);
        let title = p.off.scenario.specimen.map_or(p.group.to_owned(), |s| s.title());
        render!(dir, stem, |root| fig_specimen(&root, base_of(p.on), p.off, p.on, h, &title))?;
        let cf = paper_figures(p.group);
        out.push((stem, format!("{title}: time response and PSD without and with the DOB, beside the bare table{cf}")));
    }
    // Deviation vs bare: one panel per specimen; the bare table itself vs the reference.
    let mut vs_bare = Vec::new();
    let mut vs_ref = Vec::new();
    let mut bare_group: Vec<&Outcome> = r.outcomes.iter().filter(|o| o.scenario.group == bare.scenario.group).collect();
    // DOB off first and wider, DOB on over it: the legend's order, and both visible where they coincide.
    bare_group.sort_by_key(|o| o.resolved.dob);
    vs_ref.push(Panel {
        title: bare.scenario.specimen.map_or("baseline".into(), |s| s.title()),
        lines: bare_group
            .iter()
            .map(|o| {
                let (col, w, name) = if o.resolved.dob { (ON, 2, "DOB on") } else { (OFF, 4, "DOB off") };
                (deviation_curve(&o.psd_table, &o.psd_ref), col, w, name)
            })
            .collect(),
    });
    for p in prs {
        let title = p.off.scenario.specimen.map_or(p.group.to_owned(), |s| s.title());
        vs_bare.push(Panel {
            title: title.clone(),
            lines: vec![
                (deviation_curve(&p.off.psd_table, &base_of(p.off).psd_table), OFF, 4, "DOB off"),
                (deviation_curve(&p.on.psd_table, &base_of(p.on).psd_table), ON, 2, "DOB on"),
            ],
        });
        vs_ref.push(Panel {
            title,
            lines: vec![
                (deviation_curve(&p.off.psd_table, &p.off.psd_ref), OFF, 4, "DOB off"),
                (deviation_curve(&p.on.psd_table, &p.on.psd_ref), ON, 2, "DOB on"),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_is_broken_where_it_leaves_the_axis_not_drawn_along_its_edge() {
        let pts = [(1.0, 5.0), (2.0, 0.5), (3.0, 4.0), (4.0, 6.0), (5.0, f64::NAN), (6.0, 3.0)];
        let runs = within(&pts, 1.0, 10.0);
        assert_eq!(runs, vec![vec![(1.0, 5.0)], vec![(3.0, 4.0), (4.0, 6.0)], vec![(6.0, 3.0)]]);
    }

    #[test]
    fn captions_cite_only_the_paper_figures_that_show_the_case() {
        // The paper shows the 6.6 Hz specimen in Figs 5 (DOB off) and 8 (DOB on), the 3.9 Hz one in Fig. 7.
        assert!(paper_figures("6.6Hz").contains("Fig. 5") && paper_figures("6.6Hz").contains("Fig. 8"));
        assert!(paper_figures("3.9Hz").contains("Fig. 7") && !paper_figures("3.9Hz").contains("Fig. 5"));
        for group in ["13.2Hz", "degrading", "bouc_wen-dob", "linear-9.27Hz"] {
            assert_eq!(paper_figures(group), "", "{group}");
        }
    }

    #[test]
    fn the_psd_axis_spans_whole_decades_around_the_band_data() {
        let p = Psd { df: 0.5, psd: (0..60).map(|k| if k == 0 { 0.0 } else { 0.004 + 0.001 * k as f64 }).collect() };
        // Band values 0.005 .. 0.044: from 1e-3 to 1e-1.
        let (lo, hi) = psd_range(&[&p], BAND.0, BAND.1);
        assert!((lo - 1e-3).abs() < 1e-15 && (hi - 1e-1).abs() < 1e-15, "{lo} {hi}");
    }
}
