//! Runs a list of scenarios, each in its own pair of FMU instances, on as many
//! threads as there are cores; writes each CSV as soon as its run ends; then
//! computes the metrics, which need the bare table's run for "vs bare".

use crate::fmu::Fmu;
use crate::master::{self, Recording, Setup};
use crate::metrics::{self, Metrics};
use crate::reference::{resample, Record};
use crate::scenario::{resolve, Assignment, Resolved, Scenario, Settings, Side};
use crate::spectra::Psd;
use anyhow::{anyhow, bail, Context, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// What the batch is asked to do.
pub struct Batch<'a> {
    pub plant: &'a Fmu,
    pub controller: &'a Fmu,
    /// Specimen.fmu, for scenarios with `specimen_fmu`.
    pub specimen: Option<&'a Fmu>,
    pub settings: Settings,
    pub scenarios: Vec<Scenario>,
    /// What "vs bare" compares with.
    pub baselines: Baselines,
    pub out_dir: PathBuf,
    pub write_csv: bool,
    /// An external ground-motion record, or None for the built-in signal.
    pub reference: Option<Record>,
    pub jobs: usize,
    pub trace: bool,
}

/// What each scenario's "vs bare" metrics compare with.
#[derive(Debug, Clone, PartialEq)]
pub enum Baselines {
    /// Nothing (`run --no-baseline`).
    None,
    /// Each scenario's own: the same configuration with the specimen removed
    /// (a scenario of the list when one has exactly that configuration, else an
    /// extra run without CSV).
    Derived,
    /// The named scenario, for every scenario (a scenario file's `baseline`).
    Named(String),
}

/// One finished scenario.
pub struct Outcome {
    pub scenario: Scenario,
    pub resolved: Resolved,
    pub rec: Recording,
    /// The metrics' samples: t_n for n < steps (the reference's own samples).
    pub a_table: Vec<f64>,
    pub a_ref: Vec<f64>,
    pub psd_table: Psd,
    pub psd_ref: Psd,
    pub metrics: Metrics,
    pub csv: Option<PathBuf>,
    /// The outcome its "vs bare" metrics compare with.
    pub baseline: Option<usize>,
}

/// Everything a batch produced.
pub struct Results {
    pub outcomes: Vec<Outcome>,
    /// The first scenario's baseline (the bare table of the figures).
    pub baseline: Option<usize>,
    /// How the baselines were chosen.
    pub baselines: Baselines,
    pub h: f64,
    pub steps: usize,
    /// Welch segment length used by every PSD: 32768 points at h = T_s, or the
    /// whole record when it is shorter.
    pub nperseg: usize,
    pub wall: Duration,
}

/// A finished simulation, the scenario as named from what ran, and its CSV.
type RunResult = Result<(Recording, Scenario, Option<PathBuf>)>;

struct Planned {
    scenario: Scenario,
    resolved: Resolved,
}

fn progress_bar(total: u64) -> ProgressBar {
    // Drawn on stdout only when it is a terminal: a pipe or a log file gets none.
    let target =
        if std::io::stdout().is_terminal() { ProgressDrawTarget::stdout() } else { ProgressDrawTarget::hidden() };
    let bar = ProgressBar::with_draw_target(Some(total), target);
    let style =
        ProgressStyle::with_template("{elapsed:>4} [{bar:40}] {percent:>3}% {human_pos}/{human_len} steps  {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> ");
    bar.set_style(style);
    bar
}

/// Runs every scenario and computes its metrics.
pub fn run(b: &Batch) -> Result<Results> {
    let began = Instant::now();
    // Type everything first: a bad name fails here, before any simulation.
    let plan = |s: &Scenario| -> Result<Planned> {
        Ok(Planned { scenario: s.clone(), resolved: resolve(b.plant, b.controller, b.specimen, s, &b.settings)? })
    };
    let mut planned: Vec<Planned> = b.scenarios.iter().map(plan).collect::<Result<_>>()?;
    let mut base_of: Vec<Option<usize>> = vec![None; planned.len()];
    match &b.baselines {
        Baselines::None => {}
        Baselines::Named(name) => {
            let find = |n: &str| planned.iter().position(|p| p.scenario.name == n);
            let i = find(name).ok_or_else(|| anyhow!("the baseline {name:?} is not one of the scenarios"))?;
            // A copy "X@c" (`paper --compensators`) is compared with "B@c",
            // the bare table under the same compensator.
            for (k, p) in planned.iter().enumerate() {
                base_of[k] = match p.scenario.name.split_once(COMPENSATOR_SUFFIX) {
                    Some((_, c)) => find(&format!("{name}{COMPENSATOR_SUFFIX}{c}")).or(Some(i)),
                    None => Some(i),
                };
            }
        }
        Baselines::Derived => {
            for i in 0..b.scenarios.len() {
                let base = plan(&planned[i].scenario.baseline())?;
                let j = match planned.iter().position(|p| same_configuration(&p.resolved, &base.resolved)) {
                    Some(j) => j,
                    None => {
                        planned.push(base);
                        base_of.push(Some(planned.len() - 1));
                        planned.len() - 1
                    }
                };
                base_of[i] = Some(j);
            }
        }
    }
    let ts = planned[0].resolved.ts;
    if let Some(p) = planned.iter().find(|p| (p.resolved.ts - ts).abs() > 1e-15) {
        bail!(
            "scenario {:?} sets controller.Ts = {} s, the others {ts} s; one batch has one Ts",
            p.scenario.name,
            p.resolved.ts
        );
    }
    let h = b.settings.step.unwrap_or(ts);
    if !(h > 0.0 && h.is_finite()) {
        bail!("--step {h} must be a positive number of seconds");
    }
    let steps = (b.settings.duration / h).round() as usize;
    if steps < 2 {
        bail!("--duration {} s at a step of {h} s gives {steps} steps", b.settings.duration);
    }
    // The record at T_s, one sample past the end so the last point has one.
    let reference = b.reference.as_ref().map(|r| resample(r, ts, (steps as f64 * h / ts).ceil() as usize + 1));
    std::fs::create_dir_all(&b.out_dir).with_context(|| format!("creating {}", b.out_dir.display()))?;

    let bar = progress_bar(((steps + 1) * planned.len()) as u64);
    let next = AtomicUsize::new(0);
    let slots: Vec<Mutex<Option<RunResult>>> = planned.iter().map(|_| Mutex::new(None)).collect();
    let jobs = b.jobs.clamp(1, planned.len());
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(p) = planned.get(i) else { break };
                let r = run_one(b, p, h, steps, reference.as_deref(), &|n| bar.inc(n));
                if r.is_ok() {
                    bar.set_message(format!("{} done", p.scenario.name));
                }
                *slots[i].lock().unwrap_or_else(|e| e.into_inner()) = Some(r);
            });
        }
    });
    bar.finish_and_clear();

    let mut recs = Vec::with_capacity(planned.len());
    for (p, slot) in planned.into_iter().zip(slots) {
        let r = slot.into_inner().unwrap_or_else(|e| e.into_inner());
        let (rec, scenario, csv) = r
            .ok_or_else(|| anyhow!("scenario {:?} did not run", p.scenario.name))?
            .with_context(|| format!("scenario {:?}", p.scenario.name))?;
        recs.push((Planned { scenario, resolved: p.resolved }, rec, csv));
    }
    // The segment Welch actually uses: a record shorter than 32768 points at Ts is one segment.
    let nperseg = metrics::nperseg(h, ts).min(steps);
    let mut r = finish(recs, &base_of, h, steps, nperseg, began)?;
    r.baselines = b.baselines.clone();
    Ok(r)
}

/// Whether two resolved scenarios set the same values on every FMU, in any order.
fn same_configuration(a: &Resolved, b: &Resolved) -> bool {
    let sorted = |l: &[(u32, crate::fmu::Value)]| {
        let mut v = l.to_vec();
        v.sort_by_key(|(vr, _)| *vr);
        v
    };
    sorted(&a.plant) == sorted(&b.plant)
        && sorted(&a.controller) == sorted(&b.controller)
        && sorted(&a.specimen) == sorted(&b.specimen)
}

fn run_one(
    b: &Batch,
    p: &Planned,
    h: f64,
    steps: usize,
    reference: Option<&[f64]>,
    progress: &dyn Fn(u64),
) -> RunResult {
    let setup = Setup {
        plant: b.plant,
        controller: b.controller,
        plant_params: &p.resolved.plant,
        controller_params: &p.resolved.controller,
        specimen: b.specimen.filter(|_| p.scenario.specimen_fmu).map(|f| (f, p.resolved.specimen.as_slice())),
        h,
        steps,
        kind: b.settings.master,
        reference: reference.map(|r| (r, p.resolved.ts)),
        trace: b.trace,
        label: &p.scenario.name,
    };
    let mut rec = master::simulate(&setup, progress)?;
    let mut scenario = p.scenario.clone();
    let (name, title, group) = crate::label::label(b.plant, &rec.settings);
    // A scenario file's name stands unless the FMUs ran something else than it declares (a --set changed it).
    let misnamed = !scenario.auto_name && !crate::label::declares(&scenario, &group, p.resolved.dob);
    if misnamed {
        rec.warnings.push(format!("scenario {:?} is declared otherwise than it ran; it ran as {name}", scenario.name));
    }
    if scenario.auto_name || misnamed {
        (scenario.name, scenario.title) = (name, title);
        if scenario.baseline_only {
            scenario.name = format!("baseline-{}", scenario.name);
            scenario.title = format!("{} (baseline)", scenario.title);
        } else {
            scenario.group = group;
        }
    }
    let csv = if b.write_csv && !scenario.baseline_only {
        let path = b.out_dir.join(format!("{}.csv", scenario.name));
        crate::csv::write(&path, &rec)?;
        Some(path)
    } else {
        None
    };
    Ok((rec, scenario, csv))
}

fn series(rec: &Recording, name: &str, steps: usize) -> Result<Vec<f64>> {
    let c = rec.column(name).ok_or_else(|| anyhow!("the recording has no column {name}"))?;
    Ok(c[..steps].to_vec())
}

fn finish(
    recs: Vec<(Planned, Recording, Option<PathBuf>)>,
    base_of: &[Option<usize>],
    h: f64,
    steps: usize,
    nperseg: usize,
    began: Instant,
) -> Result<Results> {
    let fs = 1.0 / h;
    let tables: Vec<Vec<f64>> =
        recs.iter().map(|(_, rec, _)| series(rec, "plant.table_acceleration", steps)).collect::<Result<_>>()?;
    // One PSD per signal: the baselines' table PSDs serve every "vs bare".
    let psds: Vec<Psd> = tables.iter().map(|a| metrics::psd(a, fs, nperseg)).collect();
    let mut outcomes = Vec::with_capacity(recs.len());
    for (i, (p, rec, csv)) in recs.into_iter().enumerate() {
        let a_table = tables[i].clone();
        let a_ref = series(&rec, "controller.acceleration_reference_used", steps)?;
        let psd_ref = metrics::psd(&a_ref, fs, nperseg);
        let bare = base_of[i].map(|j| (tables[j].as_slice(), &psds[j]));
        let metrics = metrics::compute((&a_table, &psds[i]), (&a_ref, &psd_ref), bare);
        outcomes.push(Outcome {
            psd_table: psds[i].clone(),
            psd_ref,
            scenario: p.scenario,
            resolved: p.resolved,
            rec,
            a_table,
            a_ref,
            metrics,
            csv,
            baseline: base_of[i],
        });
    }
    let baseline = base_of.first().copied().flatten();
    Ok(Results { outcomes, baseline, baselines: Baselines::None, h, steps, nperseg, wall: began.elapsed() })
}

/// Separates a scenario's name from the compensator it was copied for
/// (`paper --compensators`): `13.2Hz-dob@load_cell`.
pub const COMPENSATOR_SUFFIX: &str = "@";

/// The compensators `paper --compensators` adds beside the paper's DOB.
pub const EXTRA_COMPENSATORS: [&str; 2] = ["dob_corrected", "load_cell"];

/// Copies of every scenario with the compensation on (and of the baseline),
/// one per extra compensator, named `<name>@<compensator>`.
pub fn with_compensators(scenarios: &[Scenario]) -> Vec<Scenario> {
    let mut out = scenarios.to_vec();
    for c in EXTRA_COMPENSATORS {
        for s in scenarios.iter().filter(|s| s.dob != Some(false)) {
            let mut x = s.clone();
            x.name = format!("{}{COMPENSATOR_SUFFIX}{c}", s.name);
            x.title = format!("{}, {c}", s.title);
            x.group = format!("{}{COMPENSATOR_SUFFIX}{c}", s.group);
            x.sets.push(Assignment::new(Side::Controller, "compensator", c));
            out.push(x);
        }
    }
    out
}

/// A DOB off/on pair of one group, with its benefit.
pub struct Pair<'a> {
    pub group: &'a str,
    pub off: &'a Outcome,
    pub on: &'a Outcome,
}

impl Pair<'_> {
    /// How much the DOB lowers the worst |deviation vs bare|, dB (positive: better).
    pub fn reduction_db(&self) -> Option<f64> {
        Some(self.off.metrics.vs_bare.as_ref()?.max_abs_db - self.on.metrics.vs_bare.as_ref()?.max_abs_db)
    }
}

/// The groups that have one run without and one with the DOB, except the
/// groups made only of baselines (the bare table's).
pub fn pairs(r: &Results) -> Vec<Pair<'_>> {
    let is_base = |i: usize| r.outcomes.iter().any(|o| o.baseline == Some(i));
    let mut out: Vec<Pair> = Vec::new();
    for o in &r.outcomes {
        let g = o.scenario.group.as_str();
        let only_baselines = r.outcomes.iter().enumerate().all(|(i, x)| x.scenario.group != g || is_base(i));
        if only_baselines || out.iter().any(|p| p.group == g) {
            continue;
        }
        let off = r.outcomes.iter().find(|x| x.scenario.group == g && !x.resolved.dob);
        let on = r.outcomes.iter().find(|x| x.scenario.group == g && x.resolved.dob);
        if let (Some(off), Some(on)) = (off, on) {
            out.push(Pair { group: g, off, on });
        }
    }
    out
}
