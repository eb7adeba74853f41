//! `shaketable`, the command line: parses the arguments and calls the
//! library (`src/lib.rs`), which holds the master, the batch and the reports.

use runner::{batch, calibrate, fmu, master, packaging, pilot, plots, reference, report, scenario, summary};

use anyhow::{Context, Result};
use batch::{Baselines, Batch};
use clap::{Args, Parser, Subcommand, ValueEnum};
use fmu::{FmiVersion, Fmu, Kind};
use master::MasterKind;
use reference::Units;
use scenario::{Assignment, Preset, Scenario, ScenarioFile, Settings, Specimen};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// Co-simulates the shaking table and its DOB controller from their FMUs.
#[derive(Parser)]
#[command(name = "shaketable", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Directory with ShakingTable.fmu and DobController.fmu [default: target/fmu of this workspace,
    /// target/fmu/fmi3 with --fmi 3]
    #[arg(long, global = true, value_name = "DIR")]
    fmu_dir: Option<PathBuf>,
    /// FMI version of the FMUs to run: 2 (target/fmu) or 3 (the FMI 3.0 archives, target/fmu/fmi3);
    /// with --fmu-dir, the archives there must be of this version [default: 2, or with --fmu-dir
    /// the version the archives declare]
    #[arg(long, global = true, value_name = "VERSION", value_parser = clap::value_parser!(u8).range(2..=3))]
    fmi: Option<u8>,
    /// Use the FMUs as they are: do not run packaging when they are missing or stale
    #[arg(long, global = true)]
    no_build: bool,
    /// Print every FMI call and FMU log message to stderr (very verbose)
    #[arg(long, global = true)]
    trace_fmi: bool,
}

#[derive(Subcommand)]
enum Command {
    /// Runs every scenario of docs/scenarios.md and writes CSVs, metrics.json, report.md and figures
    Paper(PaperArgs),
    /// Runs one scenario (or the scenarios of a file) and writes its CSV and metrics.json
    Run(RunArgs),
    /// Identifies the actuator's K_sv, K_a and C_al from one run on the table as configured
    /// (bare or loaded) and writes them as a --nominal file for run and paper
    Calibrate(CalibrateArgs),
    /// Lists the FMUs' variables as their modelDescription.xml declares them
    Info,
}

/// Options shared by `paper` and `run`.
#[derive(Args)]
struct Common {
    /// Feedforward gains A_I, V_I, B (docs/presets.md): tuned = 0.0369, 0.177, 0.025; paper = 0.008, 0.12, 0.25 [default: tuned]
    #[arg(long, value_enum)]
    preset: Option<Preset>,
    /// Seed of the built-in test signal (controller.reference_seed) [default: the FMU's, 1]
    #[arg(long)]
    seed: Option<i32>,
    /// Seconds to simulate; also the built-in signal's length [default: 40, or the record's length]
    #[arg(long, value_name = "SECONDS")]
    duration: Option<f64>,
    /// Co-simulation algorithm [default: gauss-seidel]
    #[arg(long, value_enum)]
    master: Option<MasterKind>,
    /// Communication step h in seconds [default: the controller's Ts, 2e-4]
    #[arg(long, value_name = "SECONDS")]
    step: Option<f64>,
    /// Sets a parameter by name, typed by its declared type (enumerations by item name or value);
    /// applied after everything else. Repeatable: --set plant.K_b=1e6 --set controller.dob_enabled=false
    /// (specimen.VAR with `run --specimen-fmu`)
    #[arg(long = "set", value_name = "FMU.VARIABLE=VALUE")]
    sets: Vec<Assignment>,
    /// Output directory [default: out/paper or out/run]
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Ground-motion record fed as the reference: a PEER record (either header style, recognised by its
    /// content) or a CSV of time, acceleration (resampled to Ts by linear interpolation;
    /// controller.reference_source = external)
    #[arg(long, value_name = "PATH")]
    reference_file: Option<PathBuf>,
    /// Units of the record's accelerations [default: g for a PEER record, m/s2 for CSV]
    #[arg(long, value_enum, requires = "reference_file")]
    units: Option<Units>,
    /// A scenario file (TOML; format in runner/scenarios/paper.toml) instead of the built-in list
    #[arg(long, value_name = "FILE")]
    scenarios: Option<PathBuf>,
    /// Also write every exchanged signal of each scenario as CSV (FMPy's result format; about 44 MB per
    /// scenario at 40 s, so off by default)
    #[arg(long)]
    csv: bool,
    /// No CSV files (the default; kept so older command lines still run)
    #[arg(long, hide = true, conflicts_with = "csv")]
    no_csv: bool,
    /// Scenarios run in parallel [default: the number of cores]
    #[arg(long, value_name = "N")]
    jobs: Option<usize>,
    /// Nominal actuator parameters from `shaketable calibrate` (lines controller.NAME=VALUE),
    /// applied before every --set
    #[arg(long, value_name = "FILE")]
    nominal: Option<PathBuf>,
    /// Before the full-amplitude runs, run each scenario at this fraction of the reference
    /// and refuse if the valve command or specimen force grows in 30-1000 Hz
    #[arg(long, value_name = "FRACTION", default_value_t = 0.01)]
    pilot_amplitude: f64,
    /// Length of the pilot, s (the growth is fitted after the reference's ramp-in)
    #[arg(long, value_name = "SECONDS", default_value_t = 8.0)]
    pilot_seconds: f64,
    /// Skip the low-level pilot (a warning is printed)
    #[arg(long)]
    no_pilot: bool,
}

impl Common {
    /// The --nominal file's assignments, then the --set ones.
    fn all_sets(&self) -> Result<Vec<Assignment>> {
        let mut sets = match &self.nominal {
            Some(p) => calibrate::read_fragment(p)?,
            None => vec![],
        };
        sets.extend(self.sets.iter().cloned());
        Ok(sets)
    }
}

#[derive(Args)]
struct CalibrateArgs {
    /// What stands on the table during the identification run: none, linear, degrading, 3.9, 6.6 or 13.2 (Hz)
    #[arg(long, default_value = "none")]
    specimen: Specimen,
    /// The compensator during the run (controller.dob_enabled)
    #[arg(long, value_enum, default_value = "on")]
    dob: OnOff,
    #[command(flatten)]
    common: Common,
}

#[derive(Args)]
struct PaperArgs {
    /// Also run every scenario with the compensation on under dob_corrected and load_cell
    /// (copies named <scenario>@<compensator>, each compared with the bare table under the
    /// same compensator), beside the paper's DOB and no compensation
    #[arg(long)]
    compensators: bool,
    #[command(flatten)]
    common: Common,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum OnOff {
    On,
    Off,
}

#[derive(Args)]
struct RunArgs {
    /// What stands on the table: none; linear (the plant's own M_b, K_b, C_b); 3.9, 6.6, 13.2 (the
    /// Table 1 specimens); degrading (6.55 → 3.86 Hz over 20–80 % of --duration); degrading-energy
    /// (stiffness falls with dissipated energy); bouc_wen (hysteretic)
    #[arg(long, default_value = "none", conflicts_with = "scenarios")]
    specimen: Specimen,
    /// The disturbance observer (controller.dob_enabled)
    #[arg(long, value_enum, default_value = "on", conflicts_with = "scenarios")]
    dob: OnOff,
    /// Skip the extra run without the specimen that the "vs bare" metrics need
    #[arg(long)]
    no_baseline: bool,
    /// The specimen is a third FMU, Specimen.fmu (from --fmu-dir); the plant gets
    /// specimen_model = external. Its parameters: --set specimen.k_1=2e6 etc.
    /// [default specimen: one linear storey, m_1 = 590 kg, k_1 = 1e6 N/m, c_1 = 48.71 N s/m]
    #[arg(long, conflicts_with_all = ["specimen", "scenarios"])]
    specimen_fmu: bool,
    #[command(flatten)]
    common: Common,
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        // --help and --version print as clap writes them; a usage error is one line.
        Err(e) if !e.use_stderr() => e.exit(),
        Err(e) => {
            eprintln!("shaketable: error: {}", one_line(&e.render().to_string()));
            return ExitCode::from(2);
        }
    };
    match real_main(&cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("shaketable: error: {}", one_line(&format!("{e:#}")));
            ExitCode::FAILURE
        }
    }
}

/// A message on one line: its lines joined, clap's "error:" prefix and its
/// "For more information" hint dropped.
fn one_line(msg: &str) -> String {
    let lines = msg
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with("For more information"))
        .map(|l| l.strip_prefix("error:").unwrap_or(l).trim());
    lines.collect::<Vec<_>>().join("; ")
}

fn real_main(cli: &Cli) -> Result<()> {
    let with_specimen =
        matches!(&cli.command, Command::Run(a) if a.specimen_fmu) || matches!(cli.command, Command::Info);
    let (plant, controller, specimen) = load_fmus(cli, with_specimen)?;
    let specimen = specimen.as_ref();
    match &cli.command {
        Command::Info => {
            print!("{}", info(&plant));
            println!();
            print!("{}", info(&controller));
            if let Some(s) = specimen {
                println!();
                print!("{}", info(s));
            }
            Ok(())
        }
        Command::Paper(a) => batch_command(cli, &plant, &controller, None, &a.common, None, a.compensators),
        Command::Run(a) => batch_command(cli, &plant, &controller, specimen, &a.common, Some(a), false),
        Command::Calibrate(a) => calibrate_command(cli, &plant, &controller, a),
    }
}

fn load_fmus(cli: &Cli, with_specimen: bool) -> Result<(Fmu, Fmu, Option<Fmu>)> {
    let version = if cli.fmi == Some(3) { FmiVersion::V3 } else { FmiVersion::V2 };
    let dir = cli.fmu_dir.clone().unwrap_or_else(|| packaging::default_fmu_dir_for(version));
    if !cli.no_build && cli.fmu_dir.is_none() {
        packaging::ensure_built(&dir, with_specimen)?;
    }
    let load = |name: &str| -> Result<Fmu> {
        let f = Fmu::load(&dir.join(name))?;
        if cli.fmi.is_some() && f.fmi_version() != version {
            anyhow::bail!(
                "{} is an {} archive, but --fmi {} asks for {version}; pass --fmu-dir with the {version} archives \
                 (packaging writes them to {})",
                f.path.display(),
                f.fmi_version(),
                version.major(),
                packaging::default_fmu_dir_for(version).display()
            );
        }
        Ok(f)
    };
    let plant = load(packaging::PLANT_FMU)?;
    let controller = load(packaging::CONTROLLER_FMU)?;
    let specimen = if with_specimen { Some(load(packaging::SPECIMEN_FMU)?) } else { None };
    Ok((plant, controller, specimen))
}

/// The scenarios and their baselines for `paper` (run = None) or `run`.
fn scenario_list(common: &Common, run: Option<&RunArgs>) -> Result<(ScenarioFile, Baselines)> {
    let (file, no_baseline) = if let Some(path) = &common.scenarios {
        let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        (ScenarioFile::parse(&text, &path.display().to_string())?, run.is_some_and(|r| r.no_baseline))
    } else if let Some(run) = run {
        let sc = if run.specimen_fmu {
            Scenario::specimen_fmu(run.dob == OnOff::On)
        } else {
            Scenario::from_flags(run.specimen, run.dob == OnOff::On)
        };
        (ScenarioFile { scenarios: vec![sc], ..Default::default() }, run.no_baseline)
    } else {
        (ScenarioFile::paper(), false)
    };
    let baselines = match (&file.baseline, no_baseline) {
        (_, true) => Baselines::None,
        (Some(name), false) => Baselines::Named(name.clone()),
        (None, false) => Baselines::Derived,
    };
    Ok((file, baselines))
}

fn batch_command(
    cli: &Cli,
    plant: &Fmu,
    controller: &Fmu,
    specimen: Option<&Fmu>,
    common: &Common,
    run: Option<&RunArgs>,
    compensators: bool,
) -> Result<()> {
    let began = Instant::now();
    if specimen.is_none() {
        if let Some(a) = common.sets.iter().find(|a| a.side == scenario::Side::Specimen) {
            anyhow::bail!("--set {a}: the specimen FMU is used only by `run --specimen-fmu`");
        }
    }
    let (mut file, baselines) = scenario_list(common, run)?;
    if compensators {
        file.scenarios = batch::with_compensators(&file.scenarios);
    }
    let (settings, record) = settings(common, &file)?;
    let out_dir =
        common.out.clone().unwrap_or_else(|| PathBuf::from(if run.is_some() { "out/run" } else { "out/paper" }));
    let reference_text = match &record {
        Some(r) => {
            format!("external record {} ({} samples, resampled to Ts by linear interpolation)", r.source, r.time.len())
        }
        None => "built-in test signal (docs/test-signal.md)".into(),
    };
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let b = Batch {
        plant,
        controller,
        specimen,
        settings,
        scenarios: file.scenarios,
        baselines,
        out_dir: out_dir.clone(),
        write_csv: common.csv,
        reference: record,
        jobs: common.jobs.unwrap_or(cores),
        trace: cli.trace_fmi,
    };
    let mut pilot_warning = None;
    if common.no_pilot {
        eprintln!("shaketable: warning: --no-pilot: the runs are not checked for growing oscillation first");
    } else {
        pilot_warning = pilot::check(&b, common.pilot_amplitude, common.pilot_seconds)?;
    }
    let results = batch::run(&b)?;
    if let Some(w) = pilot_warning {
        eprintln!("shaketable: warning: {w}");
    }
    let command =
        std::env::args().map(|a| if a.contains(' ') { format!("{a:?}") } else { a }).collect::<Vec<_>>().join(" ");
    let mut info = report::RunInfo {
        command,
        settings: &b.settings,
        plant,
        controller,
        specimen,
        reference: reference_text,
        wall: began.elapsed(),
        narratives: &file.narratives,
    };
    let sum = summary::Summary::new(&results, plant);
    let figures = if run.is_none() { plots::write_all(&out_dir, &results, &sum)? } else { vec![] };
    info.wall = began.elapsed();
    let json = serde_json::to_string_pretty(&report::metrics_json(&results, &sum, &info))?;
    write_file(&out_dir.join("metrics.json"), &json)?;
    if run.is_none() {
        write_file(&out_dir.join("report.md"), &report::report_md(&results, &sum, &info, &figures))?;
    }
    print!("{}", report::summary(&results, &sum));
    for o in &results.outcomes {
        for w in &o.rec.warnings {
            eprintln!("shaketable: warning: {}: {w}", o.scenario.name);
        }
    }
    let csvs = results.outcomes.iter().filter(|o| o.csv.is_some()).count();
    let sim: f64 = results.outcomes.iter().map(|o| o.rec.wall.as_secs_f64()).sum();
    println!(
        "\n{} scenarios × {} steps ({} master, h = {} s, {}) in {:.2} s wall ({:.2} s of stepping summed over threads).",
        results.outcomes.len(),
        results.steps,
        b.settings.master.name(),
        results.h,
        info.fmi_versions(),
        results.wall.as_secs_f64(),
        sim
    );
    let csv_text = if b.write_csv { format!("{csvs} CSV files") } else { "no CSV (--csv writes every signal)".into() };
    let mut wrote = vec![csv_text, "metrics.json".to_string()];
    if run.is_none() {
        wrote.push("report.md".into());
        wrote.push(format!("{} figures (SVG and PNG)", figures.len()));
    }
    println!("Wrote {} to {}/", wrote.join(", "), out_dir.display());
    Ok(())
}

/// The run settings of `common` over those of `file`, and the external record if any.
fn settings(common: &Common, file: &ScenarioFile) -> Result<(Settings, Option<reference::Record>)> {
    let record = common.reference_file.as_ref().map(|p| reference::read(p, common.units)).transpose()?;
    let duration = common.duration.or(file.duration).or(record.as_ref().map(|r| r.duration())).unwrap_or(40.0);
    let settings = Settings {
        preset: common.preset.or(file.preset).unwrap_or(Preset::Tuned),
        seed: common.seed.or(file.seed),
        duration,
        master: common.master.or(file.master).unwrap_or(MasterKind::GaussSeidel),
        step: common.step.or(file.step),
        external_reference: record.is_some(),
        sets: common.all_sets()?,
    };
    Ok((settings, record))
}

fn calibrate_command(cli: &Cli, plant: &Fmu, controller: &Fmu, a: &CalibrateArgs) -> Result<()> {
    let common = &a.common;
    if common.scenarios.is_some() {
        anyhow::bail!(
            "calibrate runs one record on the table as configured: use --specimen and --set, not --scenarios"
        );
    }
    let file =
        ScenarioFile { scenarios: vec![Scenario::from_flags(a.specimen, a.dob == OnOff::On)], ..Default::default() };
    let (settings, record) = settings(common, &file)?;
    let out_dir = common.out.clone().unwrap_or_else(|| PathBuf::from("out/calibrate"));
    let b = Batch {
        plant,
        controller,
        specimen: None,
        settings,
        scenarios: file.scenarios,
        baselines: batch::Baselines::None,
        out_dir: out_dir.clone(),
        write_csv: false,
        reference: record,
        jobs: 1,
        trace: cli.trace_fmi,
    };
    std::fs::create_dir_all(&out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    let results = batch::run(&b)?;
    let c = calibrate::from_run(controller, &results)?;
    print!("{}", calibrate::table(&c));
    let command = std::env::args().collect::<Vec<_>>().join(" ");
    let path = out_dir.join("nominal.txt");
    write_file(&path, &calibrate::fragment(&c.estimate, &command))?;
    println!(
        "Wrote {} from the {} run (use it with: shaketable run|paper --nominal {})",
        path.display(),
        report::fmi_versions(&[plant, controller]),
        path.display()
    );
    Ok(())
}

fn write_file(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))
}

/// The `info` listing of one FMU.
fn info(f: &Fmu) -> String {
    let md = &f.description;
    let mut s = format!(
        "{} ({}), GUID {}\n  file: {} ({})\n  generated by: {}\n  {}\n\n",
        md.model_name,
        f.model_identifier,
        md.guid,
        f.path.display(),
        md.fmi_version,
        md.generation_tool.as_deref().unwrap_or("?"),
        md.description.as_deref().unwrap_or("")
    );
    let rows: Vec<[String; 6]> = md
        .variables
        .iter()
        .map(|v| {
            let (ty, start, description) = match &v.kind {
                Kind::Enumeration { declared_type } => {
                    let items = f.enum_items(declared_type);
                    let start = v.start.as_deref().map(|s| {
                        let name =
                            items.iter().find(|(_, x)| x.to_string() == s).map(|(n, _)| n.as_str()).unwrap_or("?");
                        format!("{name} ({s})")
                    });
                    let list: Vec<String> = items.iter().map(|(n, x)| format!("{n}={x}")).collect();
                    let d = format!("{} [items: {}]", v.description.as_deref().unwrap_or(""), list.join(", "));
                    (format!("Enumeration({declared_type})"), start, d)
                }
                _ => (v.type_name.to_owned(), v.start.clone(), v.description.clone().unwrap_or_default()),
            };
            [
                v.name.clone(),
                format!("{:?}", v.causality),
                ty,
                v.unit.clone().unwrap_or_default(),
                start.unwrap_or_default(),
                description,
            ]
        })
        .collect();
    let header = ["name", "causality", "type", "unit", "start", "description"];
    let w: Vec<usize> =
        (0..5).map(|c| rows.iter().map(|r| r[c].chars().count()).chain([header[c].len()]).max().unwrap_or(0)).collect();
    let line = |cells: [&str; 6]| {
        let mut l = String::from("  ");
        for (c, w) in cells[..5].iter().zip(&w) {
            l += &format!("{c:<w$}  ");
        }
        l + cells[5] + "\n"
    };
    s += &line(header);
    for r in &rows {
        s += &line([&r[0], &r[1], &r[2], &r[3], &r[4], &r[5]]);
    }
    s
}
