//! The co-simulation master: two FMUs, five connections, a fixed
//! communication step h, and t = n·h at every point (never accumulated).
//!
//! The connections are those of the SSP system structure
//! `ssp/ThreeFmu/SystemStructure.ssd` ([`crate::coupling`]): today
//! plant.piston_displacement, table_acceleration_sensor, cylinder_pressure
//! and specimen_force_sensor → the controller's sensor inputs, and
//! controller.valve_command → plant.valve_command.
//!
//! The load cell's reading is always connected; only `compensator = load_cell`
//! uses it, so the other compensators run exactly as without it.
//!
//! Gauss–Seidel (default): at t_n read the plant's outputs, set them on the
//! controller, read the controller's outputs (direct feedthrough: they already
//! reflect the inputs just set), set the valve command on the plant, then step
//! both. Zero delay, as the real digital controller samples and acts at t_k.
//!
//! Jacobi: at t_n read both FMUs' outputs as they stand (the controller's still
//! computed from the inputs of t_{n−1}), then set both sides' inputs, then step
//! both. The controller's command reaches the plant one sample late.
//!
//! With an external reference, the master sets `acceleration_reference` first at
//! every point: it is the test's input, known at t_n, not a coupling signal.
//!
//! Optionally a third FMU, the specimen (`Specimen.fmu`; the plant then has
//! `specimen_model = external`), with the SSD's four more connections: the
//! table's displacement, velocity and acceleration to the specimen, its
//! `base_force` to plant.specimen_force_external. `base_force` depends only
//! on the table's displacement and velocity, while the plant outputs whose
//! ModelStructure says they depend directly on `specimen_force_external`
//! (the acceleration, its sensor, the force and the load cell) are read again
//! once it is set. Gauss–Seidel
//! at t_n: plant outputs → specimen displacement, velocity → specimen
//! base_force → plant force; plant acceleration, sensors and force again →
//! specimen acceleration; then the controller as above; step plant,
//! controller, specimen. Jacobi: all three FMUs' outputs as they stand, then
//! every input, then step all three. The force is held over each step either
//! way (explicit coupling: a splitting error of order h).

use crate::coupling::{self, Side};
use crate::fmu::{Fmu, Instance, Value};
use anyhow::{anyhow, Context, Result};
use clap::ValueEnum;
use serde::{Deserialize, Serialize};
use std::time::{Duration, Instant};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MasterKind {
    GaussSeidel,
    Jacobi,
}

impl MasterKind {
    pub fn name(self) -> &'static str {
        match self {
            MasterKind::GaussSeidel => "gauss-seidel",
            MasterKind::Jacobi => "jacobi",
        }
    }
}

/// Plant outputs recorded besides those the other FMUs take (the sensors,
/// and with a specimen FMU its table motion), in the recorded order.
pub const PLANT_RECORDED: [&str; 3] = ["table_acceleration", "specimen_force", "table_displacement"];
/// Controller outputs recorded besides the command the plant takes.
pub const CONTROLLER_RECORDED: [&str; 4] =
    ["displacement_reference", "disturbance_estimate", "dob_command", "acceleration_reference_used"];

/// What an exchange reads besides the connections.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reads {
    /// Every recorded output ([`recorded`]): what [`simulate`] records.
    Recorded,
    /// Only the outputs the connections take (the benchmarks' bare exchange).
    Coupled,
}

/// The recorded names, in column order: `(plant, controller, specimen)`.
/// The plant's sensors come first (in the order of the connections, so one
/// slice feeds the controller), the controller's command first; with a
/// specimen, the plant outputs it takes that are not yet recorded follow.
pub fn recorded(with_specimen: bool) -> Result<(Vec<&'static str>, Vec<&'static str>, Vec<&'static str>)> {
    exchanged(with_specimen, Reads::Recorded)
}

/// The names an exchange reads, as [`recorded`] orders them.
fn exchanged(with_specimen: bool, reads: Reads) -> Result<(Vec<&'static str>, Vec<&'static str>, Vec<&'static str>)> {
    let mut plant: Vec<&str> = coupling::sensors()?.into_iter().map(|(o, _)| o).collect();
    let mut controller = vec![coupling::command()?.0];
    if reads == Reads::Recorded {
        plant.extend(PLANT_RECORDED);
        controller.extend(CONTROLLER_RECORDED);
    }
    let mut specimen = Vec::new();
    if with_specimen {
        for (o, _) in coupling::between(Side::Plant, Side::Specimen)? {
            if !plant.contains(&o) {
                plant.push(o);
            }
        }
        specimen = coupling::between(Side::Specimen, Side::Plant)?.into_iter().map(|(o, _)| o).collect();
    }
    Ok((plant, controller, specimen))
}

/// What one run needs: the FMUs, the typed parameter values to set before
/// initialization, and the time grid.
pub struct Setup<'a> {
    pub plant: &'a Fmu,
    pub controller: &'a Fmu,
    pub plant_params: &'a [(u32, Value)],
    pub controller_params: &'a [(u32, Value)],
    /// A third FMU, the specimen, and its parameters; the plant must have
    /// `specimen_model = external`.
    pub specimen: Option<(&'a Fmu, &'a [(u32, Value)])>,
    /// Communication step, s.
    pub h: f64,
    /// Number of steps: the run ends at steps·h.
    pub steps: usize,
    pub kind: MasterKind,
    /// An external reference sampled every `.1` seconds (zero after its end);
    /// the master feeds it at each point from its nearest sample.
    pub reference: Option<(&'a [f64], f64)>,
    /// Print every FMI call to stderr.
    pub trace: bool,
    /// Distinguishes the instances of parallel runs in messages.
    pub label: &'a str,
}

/// One recorded signal.
pub struct Column {
    /// `plant.<variable>`, `controller.<variable>` or `specimen.<variable>`.
    pub name: String,
    pub values: Vec<f64>,
}

/// Every recorded signal at every communication point t_n = n·h, n = 0..=steps.
pub struct Recording {
    pub time: Vec<f64>,
    pub columns: Vec<Column>,
    /// Warnings the FMUs logged.
    pub warnings: Vec<String>,
    /// Wall time of the stepping loop.
    pub wall: Duration,
    /// What the FMUs report, after initialization, for the settings the run
    /// is named by ([`READ_BACK`]): ("plant.K_b", value), ...
    pub settings: Vec<(String, Value)>,
}

/// The settings read back from the FMUs after initialization: the run's name
/// and title are made from these, not from what the command line asked for.
pub const READ_BACK: [(&str, &str); 12] = [
    ("plant", "specimen_model"),
    ("plant", "M_b"),
    ("plant", "K_b"),
    ("plant", "C_b"),
    ("plant", "K_b_end"),
    ("plant", "degrading_mode"),
    ("plant", "degrading_t_start"),
    ("plant", "degrading_t_end"),
    ("controller", "dob_enabled"),
    ("controller", "A_I"),
    ("controller", "V_I"),
    ("controller", "B"),
];

fn read_back(plant: (&Fmu, &Instance), ctrl: (&Fmu, &Instance)) -> Result<Vec<(String, Value)>> {
    READ_BACK
        .iter()
        .map(|&(side, name)| {
            let (f, inst) = if side == "plant" { plant } else { ctrl };
            let like = f.start_value(name)?;
            Ok((format!("{side}.{name}"), inst.get(f.vr(name)?, like)?))
        })
        .collect()
}

impl Recording {
    /// The column called `name` (e.g. "plant.table_acceleration").
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.columns.iter().find(|c| c.name == name).map(|c| c.values.as_slice())
    }
}

fn start(fmu: &Fmu, name: &str, params: &[(u32, Value)], stop: f64, trace: bool) -> Result<Instance> {
    let inst = fmu.instantiate(name, trace)?;
    inst.setup_experiment(0.0, stop)?;
    for &(vr, v) in params {
        let var = fmu.name_of(vr).unwrap_or("?");
        inst.set(vr, v).with_context(|| format!("setting {}.{var} = {v}", fmu.model_identifier))?;
    }
    inst.enter_initialization_mode()?;
    inst.exit_initialization_mode()?;
    Ok(inst)
}

/// The specimen FMU's connections, resolved once: the plant outputs it takes
/// (`early` before its force is known, `late` after: those that depend
/// directly on the force), the plant inputs its outputs feed, and the plant
/// outputs read again once the force is set. Indices are into the plant's
/// recorded outputs.
#[derive(Default)]
struct SpecimenWiring {
    early: Vec<usize>,
    early_vrs: Vec<u32>,
    late: Vec<usize>,
    late_vrs: Vec<u32>,
    s_out: Vec<u32>,
    force_vrs: Vec<u32>,
    again: Vec<usize>,
    again_vrs: Vec<u32>,
}

impl SpecimenWiring {
    fn new(plant: &Fmu, specimen: &Fmu, plant_names: &[&str]) -> Result<SpecimenWiring> {
        let from_specimen = coupling::between(Side::Specimen, Side::Plant)?;
        let fed = |output: &str| -> Result<bool> {
            for &(_, input) in &from_specimen {
                if plant.depends_on(output, input)? {
                    return Ok(true);
                }
            }
            Ok(false)
        };
        let index = |name: &str| {
            plant_names.iter().position(|&n| n == name).ok_or_else(|| anyhow!("master: plant.{name} is not recorded"))
        };
        let mut w = SpecimenWiring::default();
        for (output, input) in coupling::between(Side::Plant, Side::Specimen)? {
            let (at, vrs) =
                if fed(output)? { (&mut w.late, &mut w.late_vrs) } else { (&mut w.early, &mut w.early_vrs) };
            at.push(index(output)?);
            vrs.push(specimen.vr(input)?);
        }
        for &(output, input) in &from_specimen {
            w.s_out.push(specimen.vr(output)?);
            w.force_vrs.push(plant.vr(input)?);
        }
        for (i, &name) in plant_names.iter().enumerate() {
            if fed(name)? {
                w.again.push(i);
                w.again_vrs.push(plant.vr(name)?);
            }
        }
        Ok(w)
    }
}

/// The calls the master makes on one started instance. The runner's
/// [`Instance`] checks every status; the benchmarks implement it on raw
/// handles, to time the master's own exchange call by call.
pub trait Port {
    fn get_real(&self, vrs: &[u32], values: &mut [f64]) -> Result<()>;
    fn set_real(&self, vrs: &[u32], values: &[f64]) -> Result<()>;
    fn do_step(&self, t: f64, h: f64) -> Result<()>;
}

impl Port for Instance {
    #[inline]
    fn get_real(&self, vrs: &[u32], values: &mut [f64]) -> Result<()> {
        Instance::get_real(self, vrs, values)
    }
    #[inline]
    fn set_real(&self, vrs: &[u32], values: &[f64]) -> Result<()> {
        Instance::set_real(self, vrs, values)
    }
    #[inline]
    fn do_step(&self, t: f64, h: f64) -> Result<()> {
        Instance::do_step(self, t, h)
    }
}

/// A variable's value reference by name, in one FMU.
pub type Lookup<'l> = &'l dyn Fn(&str) -> Result<u32>;

/// The master's state between communication points: the started instances,
/// their value references and the buffers of one exchange (nothing is
/// allocated per step). [`simulate`] records with it; the benchmarks time it.
pub struct Stepper<'a, P: Port = Instance> {
    pub plant: P,
    pub ctrl: P,
    pub spec: Option<P>,
    kind: MasterKind,
    h: f64,
    reference: Option<(&'a [f64], f64)>,
    n_sens: usize,
    p_out: Vec<u32>,
    p_in: [u32; 1],
    c_in: Vec<u32>,
    c_ref: [u32; 1],
    c_out: Vec<u32>,
    wiring: SpecimenWiring,
    /// The outputs read at the last exchange: plant, controller, specimen.
    pub y_p: Vec<f64>,
    pub y_c: Vec<f64>,
    pub y_s: Vec<f64>,
    early: Vec<f64>,
    late: Vec<f64>,
    again: Vec<f64>,
    /// The names read, as [`recorded`] orders them.
    pub names: (Vec<&'static str>, Vec<&'static str>, Vec<&'static str>),
}

fn gather(from: &[f64], at: &[usize], to: &mut [f64]) {
    at.iter().zip(to.iter_mut()).for_each(|(&i, y)| *y = from[i]);
}

impl<'a> Stepper<'a, Instance> {
    /// Instantiates and initializes the FMUs of `s` (parameters set), ready for the exchange at t_0.
    pub fn new(s: &Setup<'a>) -> Result<Stepper<'a, Instance>> {
        let stop = s.steps as f64 * s.h;
        let plant = start(s.plant, &format!("plant[{}]", s.label), s.plant_params, stop, s.trace)?;
        let ctrl = start(s.controller, &format!("controller[{}]", s.label), s.controller_params, stop, s.trace)?;
        let spec = match s.specimen {
            Some((f, params)) => Some(start(f, &format!("specimen[{}]", s.label), params, stop, s.trace)?),
            None => None,
        };
        let wiring = match s.specimen {
            Some((f, _)) => SpecimenWiring::new(s.plant, f, &recorded(true)?.0)?,
            None => SpecimenWiring::default(),
        };
        let vr: [Lookup; 2] = [&|n| s.plant.vr(n), &|n| s.controller.vr(n)];
        let mut st = Stepper::build(plant, ctrl, vr, s.kind, s.h, Reads::Recorded, (spec, wiring))?;
        st.reference = s.reference;
        Ok(st)
    }

    /// Terminates the instances and returns the warnings they logged.
    pub fn finish(self) -> Result<Vec<String>> {
        self.plant.terminate()?;
        self.ctrl.terminate()?;
        if let Some(sp) = &self.spec {
            sp.terminate()?;
        }
        let spec = self.spec.iter().flat_map(|sp| sp.warnings());
        Ok(self.plant.warnings().into_iter().chain(self.ctrl.warnings()).chain(spec).collect())
    }
}

impl<'a, P: Port> Stepper<'a, P> {
    /// The plant and the controller, started elsewhere (parameters set,
    /// initialized), coupled by the connections without a specimen FMU and
    /// without an external reference; `vr` looks up the plant's and the
    /// controller's value references by name.
    pub fn connect(plant: P, ctrl: P, vr: [Lookup; 2], kind: MasterKind, h: f64, reads: Reads) -> Result<Self> {
        Stepper::build(plant, ctrl, vr, kind, h, reads, (None, SpecimenWiring::default()))
    }

    fn build(
        plant: P,
        ctrl: P,
        [p_vr, c_vr]: [Lookup; 2],
        kind: MasterKind,
        h: f64,
        reads: Reads,
        (spec, wiring): (Option<P>, SpecimenWiring),
    ) -> Result<Self> {
        let names = exchanged(spec.is_some(), reads)?;
        let vrs = |vr: Lookup, names: &[&str]| names.iter().map(|n| vr(n)).collect::<Result<Vec<u32>>>();
        let sensors = coupling::sensors()?;
        Ok(Stepper {
            kind,
            h,
            reference: None,
            n_sens: sensors.len(),
            p_out: vrs(p_vr, &names.0)?,
            p_in: [p_vr(coupling::command()?.1)?],
            c_in: vrs(c_vr, &sensors.iter().map(|&(_, i)| i).collect::<Vec<_>>())?,
            c_ref: [c_vr("acceleration_reference")?],
            c_out: vrs(c_vr, &names.1)?,
            y_p: vec![0.0; names.0.len()],
            y_c: vec![0.0; names.1.len()],
            y_s: vec![0.0; names.2.len()],
            early: vec![0.0; wiring.early.len()],
            late: vec![0.0; wiring.late.len()],
            again: vec![0.0; wiring.again.len()],
            wiring,
            names,
            plant,
            ctrl,
            spec,
        })
    }

    // The four calls of the two-FMU exchange, one by one (the benchmarks
    // time each); Gauss–Seidel makes them in this order.

    /// The plant's outputs into `y_p`.
    #[inline]
    pub fn plant_get(&mut self) -> Result<()> {
        self.plant.get_real(&self.p_out, &mut self.y_p)
    }

    /// The plant's sensors (from `y_p`) on the controller.
    #[inline]
    pub fn controller_set(&self) -> Result<()> {
        self.ctrl.set_real(&self.c_in, &self.y_p[..self.n_sens])
    }

    /// The controller's outputs into `y_c`.
    #[inline]
    pub fn controller_get(&mut self) -> Result<()> {
        self.ctrl.get_real(&self.c_out, &mut self.y_c)
    }

    /// The controller's command (from `y_c`) on the plant.
    #[inline]
    pub fn plant_set(&self) -> Result<()> {
        self.plant.set_real(&self.p_in, &self.y_c[..1])
    }

    /// The exchange at t_n = n·h: every connection made, the outputs read in `y_*`.
    pub fn exchange(&mut self, n: usize) -> Result<()> {
        let t = n as f64 * self.h;
        if let Some((r, ts)) = self.reference {
            let a = r.get((t / ts).round() as usize).copied().unwrap_or(0.0);
            self.ctrl.set_real(&self.c_ref, &[a])?;
        }
        let Some(sp) = &self.spec else {
            self.plant_get()?;
            if self.kind == MasterKind::GaussSeidel {
                self.controller_set()?;
                self.controller_get()?;
            } else {
                self.controller_get()?;
                self.controller_set()?;
            }
            return self.plant_set();
        };
        let (plant, w) = (&self.plant, &self.wiring);
        let (y_p, y_s) = (&mut self.y_p, &mut self.y_s);
        plant.get_real(&self.p_out, y_p)?;
        match self.kind {
            MasterKind::GaussSeidel => {
                gather(y_p, &w.early, &mut self.early);
                sp.set_real(&w.early_vrs, &self.early)?;
                sp.get_real(&w.s_out, y_s)?;
                plant.set_real(&w.force_vrs, y_s)?;
                // These depend directly on the force just set.
                plant.get_real(&w.again_vrs, &mut self.again)?;
                w.again.iter().zip(&self.again).for_each(|(&i, &y)| y_p[i] = y);
                gather(y_p, &w.late, &mut self.late);
                sp.set_real(&w.late_vrs, &self.late)?;
                self.controller_set()?;
                self.controller_get()?;
            }
            MasterKind::Jacobi => {
                self.ctrl.get_real(&self.c_out, &mut self.y_c)?;
                sp.get_real(&w.s_out, y_s)?;
                gather(y_p, &w.early, &mut self.early);
                gather(y_p, &w.late, &mut self.late);
                sp.set_real(&w.early_vrs, &self.early)?;
                sp.set_real(&w.late_vrs, &self.late)?;
                plant.set_real(&w.force_vrs, y_s)?;
                self.controller_set()?;
            }
        }
        self.plant_set()
    }

    /// Every FMU's doStep from t_n = n·h to t_{n+1} (plant, controller,
    /// specimen); `of` is the run's number of steps, for the messages.
    pub fn do_step(&self, n: usize, of: usize) -> Result<()> {
        let t = n as f64 * self.h;
        self.plant.do_step(t, self.h).with_context(|| format!("step {n} of {of}"))?;
        self.ctrl.do_step(t, self.h).with_context(|| format!("step {n} of {of}"))?;
        if let Some(sp) = &self.spec {
            sp.do_step(t, self.h).with_context(|| format!("specimen, step {n} of {of}"))?;
        }
        Ok(())
    }
}

/// Runs the co-simulation. `progress` is told how many steps were done, in chunks.
pub fn simulate(s: &Setup, progress: &dyn Fn(u64)) -> Result<Recording> {
    let mut st = Stepper::new(s)?;
    let settings = read_back((s.plant, &st.plant), (s.controller, &st.ctrl))?;
    let rows = s.steps + 1;
    let mut time = Vec::with_capacity(rows);
    let (plant_names, ctrl_names, spec_names) = &st.names;
    let mut columns: Vec<Column> = plant_names
        .iter()
        .map(|n| format!("plant.{n}"))
        .chain(ctrl_names.iter().map(|n| format!("controller.{n}")))
        .chain(spec_names.iter().map(|n| format!("specimen.{n}")))
        .map(|name| Column { name, values: Vec::with_capacity(rows) })
        .collect();

    const CHUNK: usize = 4096;
    let began = Instant::now();
    for n in 0..=s.steps {
        st.exchange(n)?;
        time.push(n as f64 * s.h);
        for (c, &v) in columns.iter_mut().zip(st.y_p.iter().chain(st.y_c.iter()).chain(st.y_s.iter())) {
            c.values.push(v);
        }
        if n < s.steps {
            st.do_step(n, s.steps)?;
        }
        if n % CHUNK == CHUNK - 1 {
            progress(CHUNK as u64);
        }
    }
    progress((rows % CHUNK) as u64);
    let wall = began.elapsed();
    let warnings = st.finish()?;
    Ok(Recording { time, columns, warnings, wall, settings })
}
