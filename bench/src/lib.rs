//! What the benchmarks, the bit-identity trace and the profiling binary share:
//! the two packaged FMUs driven through their C ABI, as a Gauss–Seidel master
//! drives them.
//!
//! The FMUs are the archives in `target/fmu/` (packaged first if missing, see
//! [`packaging::import::fmu_path`]), unzipped and opened by the fmi-rs
//! importer, whose `getReal`/`setReal`/`doStep` are direct calls of the
//! exported `fmi2*` functions. Nothing here is shipped.
//!
//! The closed loop is the runner's own master (`runner::master::Stepper`,
//! with the connections of `ssp/ThreeFmu/SystemStructure.ssd`) over ports
//! ([`Raw`]) that call fmi-rs directly. One Gauss–Seidel step at t_n = n·h:
//!
//! ```text
//! plant.fmi2GetReal([piston_displacement, table_acceleration_sensor, cylinder_pressure, specimen_force_sensor])
//! controller.fmi2SetReal([piston_displacement, table_acceleration, cylinder_pressure, specimen_force_measured])
//! controller.fmi2GetReal([valve_command])
//! plant.fmi2SetReal([valve_command])
//! plant.fmi2DoStep(t_n, h)
//! controller.fmi2DoStep(t_n, h)
//! ```
//!
//! i.e. four get/set calls (one per direction and FMU, each with all its value
//! references) and two doSteps. [`ClosedLoop::gauss_seidel_scalar`] makes the
//! same exchange with one value reference per call (ten get/set calls).

use fmi_rs::fmi2::types::{fmi2FMUstate, fmi2Status};
use fmi_rs::fmi2::{CS, FMU2};
use fmi_rs::model_description::fmi2::ModelDescription;
use packaging::import::{Captured, Unpacked};
use runner::master::{MasterKind, Port, Reads, Stepper};
use std::cell::Cell;
use std::path::Path;
use std::rc::Rc;
use std::sync::Arc;

/// The paper's 6.6 Hz specimen, on which the degrading, Bouc–Wen and energy specimens are built.
const SIX: table_physics::LinearSpecimen = table_physics::SPECIMEN_6_6HZ;

/// The controller's sampling period and the closed loop's communication step \[s\].
pub const H: f64 = 2e-4;

/// The profiling loops' arguments after the first: \[SECONDS\] (default
/// `seconds`), \[PASSES\] (default 1) and `random` for [`random_steps`];
/// `usage` on anything else.
pub fn loop_args(
    args: &[String],
    seconds: f64,
    usage: impl Fn() -> String,
) -> Result<(f64, usize, Option<Vec<f64>>), String> {
    let seconds: f64 = args.get(1).map_or(Ok(seconds), |s| s.parse().map_err(|_| usage()))?;
    let passes: usize = args.get(2).map_or(Ok(1), |s| s.parse().map_err(|_| usage()))?;
    let hs = match args.get(3).map(String::as_str) {
        None => None,
        Some("random") => Some(random_steps()),
        Some(_) => return Err(usage()),
    };
    Ok((seconds, passes, hs))
}

/// 4096 step sizes uniform in [0.1, 0.2] ms (xorshift), as a variable-step
/// master's: the same sequence for every benchmark that draws steps.
pub fn random_steps() -> Vec<f64> {
    let mut x = 0x9E37_79B9_7F4A_7C15u64;
    (0..4096)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            1e-4 * (1.0 + (x >> 11) as f64 / (1u64 << 53) as f64)
        })
        .collect()
}

/// Steps in the built-in reference (40 s at 0.2 ms). Long runs are cut into
/// windows of at most this many steps, rewound with fmi2SetFMUstate, so that
/// the reference never runs out and every step is a representative one.
pub const WINDOW: u64 = 200_000;

/// The specimen models of ShakingTable.fmu, with the parameters the benchmarks use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Specimen {
    /// Bare table.
    None,
    /// Table 1 specimen 1 (3.86 Hz).
    Linear3_9,
    /// Table 1 specimen 2 (6.55 Hz).
    Linear6_6,
    /// Table 1 specimen 3 (13.2 Hz).
    Linear13_2,
    /// 6.55 Hz → 3.86 Hz. The drift covers 0.5-39.5 s, nearly the whole
    /// 40 s window (docs/scenarios.md has 8-32 s), so almost every step pays for it.
    Degrading,
    /// Hysteretic Bouc–Wen specimen (6.6 Hz elastic stiffness, the FMU's default law).
    BoucWen,
    /// Stiffness falling with dissipated energy (the `energy` mode of `degrading`,
    /// 6.6 Hz undamaged, the FMU's default damage law).
    EnergyDegrading,
    /// D is the input `specimen_force_external` (held at 0 in the closed loop).
    External,
}

/// Degrading specimen: start and end of the drift used here \[s\].
pub const DEGRADING_WINDOW: (f64, f64) = (0.5, 39.5);

/// A parameter value for an FMU.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
}

impl Specimen {
    pub const ALL: [Specimen; 8] = [
        Specimen::None,
        Specimen::Linear3_9,
        Specimen::Linear6_6,
        Specimen::Linear13_2,
        Specimen::Degrading,
        Specimen::BoucWen,
        Specimen::EnergyDegrading,
        Specimen::External,
    ];

    /// Short name, used in benchmark ids and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Specimen::None => "none",
            Specimen::Linear3_9 => "linear-3.9Hz",
            Specimen::Linear6_6 => "linear-6.6Hz",
            Specimen::Linear13_2 => "linear-13.2Hz",
            Specimen::Degrading => "degrading",
            Specimen::BoucWen => "bouc-wen",
            Specimen::EnergyDegrading => "energy-degrading",
            Specimen::External => "external",
        }
    }

    pub fn from_name(s: &str) -> Option<Specimen> {
        Specimen::ALL.into_iter().find(|x| x.name() == s)
    }

    /// ShakingTable.fmu parameters that select this specimen.
    pub fn plant_params(self) -> Vec<(&'static str, Value)> {
        use Value::*;
        // Values of the SpecimenModel and DegradingMode enumerations (fmu-plant/src/variables.rs).
        let model = |m: i32| ("specimen_model", Integer(m));
        let linear = |s: table_physics::LinearSpecimen| {
            vec![model(2), ("M_b", Real(s.m_b)), ("K_b", Real(s.k_b)), ("C_b", Real(s.c_b))]
        };
        match self {
            Specimen::None => vec![model(1)],
            Specimen::Linear3_9 => linear(table_physics::SPECIMEN_3_9HZ),
            Specimen::Linear6_6 => linear(table_physics::SPECIMEN_6_6HZ),
            Specimen::Linear13_2 => linear(table_physics::SPECIMEN_13_2HZ),
            Specimen::Degrading => vec![
                model(3),
                ("M_b", Real(SIX.m_b)),
                ("K_b", Real(SIX.k_b)),
                ("C_b", Real(SIX.c_b)),
                ("K_b_end", Real(table_physics::SPECIMEN_3_9HZ.k_b)),
                ("degrading_t_start", Real(DEGRADING_WINDOW.0)),
                ("degrading_t_end", Real(DEGRADING_WINDOW.1)),
            ],
            Specimen::BoucWen => vec![model(4), ("M_b", Real(SIX.m_b)), ("K_b", Real(SIX.k_b)), ("C_b", Real(SIX.c_b))],
            Specimen::EnergyDegrading => vec![
                model(3),
                ("degrading_mode", Integer(2)),
                ("M_b", Real(SIX.m_b)),
                ("K_b", Real(SIX.k_b)),
                ("C_b", Real(SIX.c_b)),
            ],
            Specimen::External => vec![model(5)],
        }
    }

    /// The same specimen for the physics crate.
    pub fn physics(self) -> table_physics::Specimen {
        match self {
            Specimen::None => table_physics::Specimen::None,
            Specimen::Linear3_9 => table_physics::SPECIMEN_3_9HZ.specimen(),
            Specimen::Linear6_6 => table_physics::SPECIMEN_6_6HZ.specimen(),
            Specimen::Linear13_2 => table_physics::SPECIMEN_13_2HZ.specimen(),
            Specimen::Degrading => table_physics::Specimen::degrading_from_stiffness(
                SIX.m_b,
                SIX.c_b,
                SIX.k_b,
                table_physics::SPECIMEN_3_9HZ.k_b,
                DEGRADING_WINDOW.0,
                DEGRADING_WINDOW.1,
            ),
            Specimen::BoucWen => table_physics::Specimen::BoucWen {
                m_b: SIX.m_b,
                k_b: SIX.k_b,
                c_b: SIX.c_b,
                law: table_physics::BOUC_WEN_DEFAULT,
            },
            Specimen::EnergyDegrading => table_physics::Specimen::EnergyDegrading {
                m_b: SIX.m_b,
                k_b: SIX.k_b,
                c_b: SIX.c_b,
                damage: table_physics::ENERGY_DAMAGE_DEFAULT,
            },
            Specimen::External => table_physics::Specimen::External,
        }
    }
}

/// One closed-loop configuration.
#[derive(Clone, Debug)]
pub struct Scenario {
    pub specimen: Specimen,
    pub dob: bool,
    /// Further parameters: (FMU "plant" or "controller", name, value).
    pub extra: Vec<(&'static str, &'static str, Value)>,
}

impl Scenario {
    pub fn new(specimen: Specimen, dob: bool) -> Self {
        Scenario { specimen, dob, extra: Vec::new() }
    }

    pub fn name(&self) -> String {
        format!("{}{}", self.specimen.name(), if self.dob { "+dob" } else { "" })
    }
}

/// The packaged ShakingTable.fmu and DobController.fmu, unpacked once per process.
///
/// With `BENCH_FMU_DIR` set, the FMUs already unpacked in
/// `$BENCH_FMU_DIR/ShakingTable` and `$BENCH_FMU_DIR/DobController` instead
/// (to measure another build, e.g. an older one).
pub fn packaged() -> Result<(&'static Unpacked, &'static Unpacked), String> {
    if let Some(dir) = std::env::var_os("BENCH_FMU_DIR") {
        static OTHER: std::sync::OnceLock<(Unpacked, Unpacked)> = std::sync::OnceLock::new();
        if OTHER.get().is_none() {
            let dir = Path::new(&dir);
            let pair = (
                unpacked_at(&dir.join("ShakingTable"), "ShakingTable")?,
                unpacked_at(&dir.join("DobController"), "DobController")?,
            );
            let _ = OTHER.set(pair);
        }
        let (p, c) = OTHER.get().expect("set above");
        return Ok((p, c));
    }
    Ok((packaging::import::unpack("ShakingTable")?, packaging::import::unpack("DobController")?))
}

/// An FMU already unpacked in `dir` (e.g. a saved copy of an older build).
pub fn unpacked_at(dir: &Path, model_identifier: &str) -> Result<Unpacked, String> {
    let description = ModelDescription::from_path(&dir.join("modelDescription.xml"))
        .map_err(|e| format!("cannot read {}/modelDescription.xml: {e:?}", dir.display()))?;
    Ok(Unpacked { dir: dir.to_owned(), description, model_identifier: model_identifier.into() })
}

fn ok(what: &str, s: fmi2Status) -> Result<(), String> {
    match s {
        fmi2Status::Ok => Ok(()),
        s => Err(format!("{what} returned {s:?}")),
    }
}

fn set(fmu: &FMU2<CS>, u: &Unpacked, name: &str, v: Value) -> Result<(), String> {
    let vr = [u.vr(name)];
    let what = format!("setting {}.{name} = {v:?}", u.model_identifier);
    match v {
        Value::Real(x) => ok(&what, fmu.setReal(&vr, &[x])),
        Value::Integer(i) => ok(&what, fmu.setInteger(&vr, &[i])),
        Value::Boolean(b) => ok(&what, fmu.setBoolean(&vr, &[b as i32])),
    }
}

/// One instance's fmi-rs handle as a port of the runner's master
/// (`runner::master::Port`). No status is checked per call (that would be
/// timed): each is OR'ed into a word shared by the loop's ports, which
/// [`ClosedLoop::check`] reads after the timed loop; so no call returns Err.
/// `scalar` makes one call per value reference.
#[derive(Clone)]
pub struct Raw {
    pub fmu: Arc<FMU2<CS>>,
    status: Rc<Cell<i32>>,
    scalar: bool,
}

impl Raw {
    #[inline]
    fn or(&self, s: i32) -> anyhow::Result<()> {
        self.status.set(self.status.get() | s);
        Ok(())
    }
}

impl Port for Raw {
    #[inline]
    fn get_real(&self, vrs: &[u32], values: &mut [f64]) -> anyhow::Result<()> {
        if self.scalar {
            let calls = vrs.chunks(1).zip(values.chunks_mut(1));
            return self.or(calls.fold(0, |s, (v, y)| s | self.fmu.getReal(v, y) as i32));
        }
        self.or(self.fmu.getReal(vrs, values) as i32)
    }

    #[inline]
    fn set_real(&self, vrs: &[u32], values: &[f64]) -> anyhow::Result<()> {
        if self.scalar {
            let calls = vrs.chunks(1).zip(values.chunks(1));
            return self.or(calls.fold(0, |s, (v, y)| s | self.fmu.setReal(v, y) as i32));
        }
        self.or(self.fmu.setReal(vrs, values) as i32)
    }

    #[inline]
    fn do_step(&self, t: f64, h: f64) -> anyhow::Result<()> {
        self.or(self.fmu.doStep(t, h, 0) as i32)
    }
}

/// A status bit no FMI status has: a master call returned Err.
const MASTER_ERR: i32 = 1 << 8;

/// Two instances coupled Gauss–Seidel by the runner's master
/// (`runner::master::Stepper`, the connections of the SSP system structure),
/// at communication step [`H`] (or the `h` of [`trace`]).
pub struct ClosedLoop {
    /// The master exchanging the coupled signals only: the four get/set calls
    /// of the module's table.
    pub coupled: Stepper<'static, Raw>,
    /// The same exchange with one value reference per call.
    pub scalar: Stepper<'static, Raw>,
    /// The same, reading every output the runner records.
    pub recording: Stepper<'static, Raw>,
    /// Messages the instances logged (only warnings and errors reach here).
    pub plant_log: Arc<Captured>,
    pub controller_log: Arc<Captured>,
    /// Index of the current communication point t_n = n·h.
    pub n: u64,
    h: f64,
    /// OR of every status returned in the hot loop (0 = all fmi2OK).
    status: Rc<Cell<i32>>,
    saved: [fmi2FMUstate; 2],
    saved_n: u64,
}

/// A variable's value reference by name, or an error naming both.
fn lookup(u: &Unpacked) -> impl Fn(&str) -> anyhow::Result<u32> + '_ {
    move |name| {
        let v = u.description.variable_by_name(name);
        v.map(|v| v.valueReference).map_err(|_| anyhow::anyhow!("{} has no variable {name}", u.model_identifier))
    }
}

impl ClosedLoop {
    /// Instantiates, parameterises and initialises both FMUs at t = 0, and
    /// saves their state there (see [`Self::rewind`]).
    pub fn new(plant: &Unpacked, controller: &Unpacked, sc: &Scenario) -> Result<ClosedLoop, String> {
        ClosedLoop::with_step(plant, controller, sc, H)
    }

    fn with_step(plant: &Unpacked, controller: &Unpacked, sc: &Scenario, h: f64) -> Result<ClosedLoop, String> {
        let (p, plant_log) = plant.instantiate("plant")?;
        let (c, controller_log) = controller.instantiate("controller")?;
        for (fmu, what) in [(&p, "plant"), (&c, "controller")] {
            ok(&format!("{what}.fmi2SetupExperiment"), fmu.setupExperiment(None, 0.0, None))?;
        }
        for (name, v) in sc.specimen.plant_params() {
            set(&p, plant, name, v)?;
        }
        set(&c, controller, "dob_enabled", Value::Boolean(sc.dob))?;
        for &(which, name, v) in &sc.extra {
            match which {
                "plant" => set(&p, plant, name, v)?,
                _ => set(&c, controller, name, v)?,
            }
        }
        for (fmu, what) in [(&p, "plant"), (&c, "controller")] {
            ok(&format!("{what}.fmi2EnterInitializationMode"), fmu.enterInitializationMode())?;
            ok(&format!("{what}.fmi2ExitInitializationMode"), fmu.exitInitializationMode())?;
        }
        if sc.specimen == Specimen::External {
            // A held force, set as a master connecting a specimen would (an
            // unconnected external force is warned of).
            set(&p, plant, "specimen_force_external", Value::Real(0.0))?;
        }
        let status = Rc::new(Cell::new(0));
        let (p_vr, c_vr) = (lookup(plant), lookup(controller));
        let master = |scalar: bool, reads: Reads| {
            let port = |fmu: &Arc<FMU2<CS>>| Raw { fmu: fmu.clone(), status: status.clone(), scalar };
            Stepper::connect(port(&p), port(&c), [&p_vr, &c_vr], MasterKind::GaussSeidel, h, reads)
                .map_err(|e| format!("{e:#}"))
        };
        let mut lp = ClosedLoop {
            coupled: master(false, Reads::Coupled)?,
            scalar: master(true, Reads::Coupled)?,
            recording: master(false, Reads::Recorded)?,
            plant_log,
            controller_log,
            n: 0,
            h,
            status,
            saved: [std::ptr::null_mut(); 2],
            saved_n: 0,
        };
        lp.save()?;
        Ok(lp)
    }

    /// The packaged FMUs in `scenario`.
    pub fn packaged(sc: &Scenario) -> Result<ClosedLoop, String> {
        let (p, c) = packaged()?;
        ClosedLoop::new(p, c, sc)
    }

    pub fn plant(&self) -> &FMU2<CS> {
        &self.coupled.plant.fmu
    }

    pub fn controller(&self) -> &FMU2<CS> {
        &self.coupled.ctrl.fmu
    }

    fn t(&self) -> f64 {
        self.n as f64 * self.h
    }

    /// Keeps a master call's outcome for [`Self::check`] (a [`Raw`] port never fails).
    #[inline]
    fn keep(&self, r: anyhow::Result<()>) {
        if r.is_err() {
            self.status.set(self.status.get() | MASTER_ERR);
        }
    }

    /// plant.fmi2GetReal of the outputs the controller reads.
    #[inline]
    pub fn plant_get(&mut self) {
        let r = self.coupled.plant_get();
        self.keep(r);
    }

    /// plant.fmi2SetReal of the valve command.
    #[inline]
    pub fn plant_set(&mut self) {
        self.keep(self.coupled.plant_set());
    }

    /// controller.fmi2SetReal of its sensor inputs.
    #[inline]
    pub fn controller_set(&mut self) {
        self.keep(self.coupled.controller_set());
    }

    /// controller.fmi2GetReal of the valve command.
    #[inline]
    pub fn controller_get(&mut self) {
        let r = self.coupled.controller_get();
        self.keep(r);
    }

    #[inline]
    fn step_with(&mut self, which: fn(&mut ClosedLoop) -> &mut Stepper<'static, Raw>) {
        let n = self.n as usize;
        let m = which(self);
        let r = m.exchange(n).and_then(|()| m.do_step(n, n + 1));
        self.keep(r);
        self.n += 1;
    }

    /// One Gauss–Seidel step: four get/set calls, two doSteps.
    #[inline]
    pub fn gauss_seidel(&mut self) {
        self.step_with(|lp| &mut lp.coupled);
    }

    /// The same exchange with one value reference per call.
    #[inline]
    pub fn gauss_seidel_scalar(&mut self) {
        self.step_with(|lp| &mut lp.scalar);
    }

    /// As the runner does: reads every output it records (four get/set
    /// calls, two doSteps).
    #[inline]
    pub fn gauss_seidel_recording(&mut self) {
        self.step_with(|lp| &mut lp.recording);
    }

    /// Only the plant's doStep, its input held.
    #[inline]
    pub fn plant_step(&mut self) {
        self.keep(self.coupled.plant.do_step(self.t(), self.h));
        self.n += 1;
    }

    /// Only the controller's doStep, its inputs held.
    #[inline]
    pub fn controller_step(&mut self) {
        self.keep(self.coupled.ctrl.do_step(self.t(), self.h));
        self.n += 1;
    }

    /// Steps before the end of the window that starts at the saved state.
    pub fn remaining(&self) -> u64 {
        (self.saved_n + WINDOW).saturating_sub(self.n)
    }

    /// Saves both instances' state here (fmi2GetFMUstate).
    pub fn save(&mut self) -> Result<(), String> {
        ok("plant.fmi2GetFMUstate", self.coupled.plant.fmu.getFMUstate(&mut self.saved[0]))?;
        ok("controller.fmi2GetFMUstate", self.coupled.ctrl.fmu.getFMUstate(&mut self.saved[1]))?;
        self.saved_n = self.n;
        Ok(())
    }

    /// Back to the saved state (fmi2SetFMUstate).
    pub fn rewind(&mut self) {
        self.set_state(0);
        self.set_state(1);
        self.n = self.saved_n;
    }

    fn fmu(&self, which: usize) -> &FMU2<CS> {
        if which == 0 {
            self.plant()
        } else {
            self.controller()
        }
    }

    /// fmi2GetFMUstate of instance `which` (0 plant, 1 controller) into its saved handle.
    #[inline]
    pub fn get_state(&mut self, which: usize) {
        let mut state = self.saved[which];
        let s = self.fmu(which).getFMUstate(&mut state) as i32;
        self.saved[which] = state;
        self.status.set(self.status.get() | s);
    }

    /// fmi2SetFMUstate of instance `which` from its saved handle.
    #[inline]
    pub fn set_state(&mut self, which: usize) {
        let s = self.fmu(which).setFMUstate(self.saved[which]) as i32;
        self.status.set(self.status.get() | s);
    }

    /// The serialized size of instance `which`'s saved state, in bytes.
    pub fn serialized_size(&self, which: usize) -> Result<usize, String> {
        let mut n = 0;
        ok("fmi2SerializedFMUstateSize", self.fmu(which).serializedFMUstateSize(self.saved[which], &mut n))?;
        Ok(n)
    }

    /// The plant's doStep alone over `n` steps whose sizes continue through
    /// `hs` from `at` = (index into `hs`, time), which it advances; the saved
    /// state is restored only where 30 s of simulated time have passed since
    /// it (so that chunks of one run see one run's caches). Returns the time
    /// spent stepping.
    pub fn variable_steps_chunk(&mut self, n: u64, hs: &[f64], at: &mut (usize, f64)) -> std::time::Duration {
        let t0 = self.saved_n as f64 * self.h;
        if at.1 < t0 {
            at.1 = t0;
        }
        let began = std::time::Instant::now();
        for _ in 0..n {
            if at.1 - t0 >= 30.0 {
                self.rewind();
                at.1 = t0;
            }
            let h = hs[at.0 % hs.len()];
            self.keep(self.coupled.plant.do_step(at.1, h));
            at.1 += h;
            at.0 += 1;
        }
        began.elapsed()
    }

    /// The plant's doStep alone, `iters` steps whose sizes cycle through `hs`
    /// (a variable-step master), from the saved state, rewound every 30 s of
    /// simulated time; returns the time spent stepping.
    pub fn time_variable_steps(&mut self, iters: u64, hs: &[f64]) -> std::time::Duration {
        self.rewind();
        let t0 = self.saved_n as f64 * self.h;
        let (mut t, mut spent, mut k) = (t0, std::time::Duration::ZERO, 0usize);
        let mut left = iters;
        while left > 0 {
            let began = std::time::Instant::now();
            while left > 0 && t - t0 < 30.0 {
                let h = hs[k % hs.len()];
                self.keep(self.coupled.plant.do_step(t, h));
                t += h;
                k += 1;
                left -= 1;
            }
            spent += began.elapsed();
            self.rewind();
            t = t0;
        }
        spent
    }

    /// Runs the closed loop to step `n` (within the window) and saves the state there.
    pub fn advance_to(&mut self, n: u64) -> Result<(), String> {
        while self.n < n {
            self.gauss_seidel();
        }
        self.check()?;
        self.save()
    }

    /// Err if any call in the hot loop returned anything but fmi2OK.
    pub fn check(&self) -> Result<(), String> {
        match self.status.get() {
            0 => Ok(()),
            s => Err(format!(
                "an FMI call returned status bits {s:#x}; plant said {:?}, controller said {:?}",
                self.plant_log.last(),
                self.controller_log.last()
            )),
        }
    }

    /// Runs `f` `iters` times in windows, rewinding between them, and returns
    /// the time spent in `f` only (for criterion's `iter_custom`).
    pub fn time(&mut self, iters: u64, mut f: impl FnMut(&mut ClosedLoop)) -> std::time::Duration {
        let mut spent = std::time::Duration::ZERO;
        let mut left = iters;
        while left > 0 {
            if self.remaining() == 0 {
                self.rewind();
            }
            let k = left.min(self.remaining());
            let began = std::time::Instant::now();
            for _ in 0..k {
                f(std::hint::black_box(&mut *self));
            }
            spent += began.elapsed();
            left -= k;
        }
        spent
    }
}

impl Drop for ClosedLoop {
    fn drop(&mut self) {
        for which in [0, 1] {
            let mut s = self.saved[which];
            if !s.is_null() {
                self.fmu(which).freeFMUstate(&mut s);
            }
        }
    }
}

/// Plant outputs compared by [`trace`]: the ones of docs/interface.md and `valve_flow`
/// (a fixed list, so that builds with more outputs still compare).
pub const TRACED_PLANT: [&str; 10] = [
    "table_displacement",
    "table_velocity",
    "table_acceleration",
    "table_acceleration_sensor",
    "piston_displacement",
    "piston_velocity",
    "cylinder_pressure",
    "specimen_force",
    "specimen_displacement",
    "valve_flow",
];
/// Controller outputs compared by [`trace`].
pub const TRACED_CONTROLLER: [&str; 6] = [
    "valve_command",
    "displacement_reference",
    "disturbance_estimate",
    "dob_command",
    "acceleration_reference_used",
    "feedback_command",
];

/// The [`TRACED_PLANT`] and [`TRACED_CONTROLLER`] outputs at every
/// communication point of a closed loop of `steps` steps of `h` (one row of 16
/// per point), for bit-for-bit comparisons of two builds. With the external
/// specimen, the master feeds `specimen_force_external` = 2 kN·sin(2π·7 Hz·t).
pub fn trace(plant: &Unpacked, controller: &Unpacked, sc: &Scenario, h: f64, steps: u64) -> Result<Vec<f64>, String> {
    let mut lp = ClosedLoop::with_step(plant, controller, sc, h)?;
    let po: Vec<u32> = TRACED_PLANT.iter().map(|n| plant.vr(n)).collect();
    let co: Vec<u32> = TRACED_CONTROLLER.iter().map(|n| controller.vr(n)).collect();
    let force = [plant.vr("specimen_force_external")];
    let mut yp = vec![0.0; po.len()];
    let mut yc = vec![0.0; co.len()];
    let mut rows = Vec::with_capacity((steps as usize + 1) * (po.len() + co.len()));
    for n in 0..=steps as usize {
        let t = n as f64 * h;
        let mut s = 0;
        if sc.specimen == Specimen::External {
            s |= lp.plant().setReal(&force, &[2e3 * (std::f64::consts::TAU * 7.0 * t).sin()]) as i32;
        }
        let r = lp.coupled.exchange(n);
        lp.keep(r);
        s |= lp.plant().getReal(&po, &mut yp) as i32;
        s |= lp.controller().getReal(&co, &mut yc) as i32;
        rows.extend_from_slice(&yp);
        rows.extend_from_slice(&yc);
        if n < steps as usize {
            lp.keep(lp.coupled.do_step(n, steps as usize));
        }
        if s != 0 || lp.check().is_err() {
            return Err(format!("{}: an FMI call failed at t = {t} s: {}", sc.name(), lp.plant_log.last()));
        }
    }
    Ok(rows)
}

/// A plant without FMI (as `Specimen::physics`), at rest at t = 0.
pub fn plant(s: Specimen) -> table_physics::Plant {
    let cfg = table_physics::PlantConfig { specimen: s.physics(), ..table_physics::PlantConfig::default() };
    table_physics::Plant::new(&cfg, 0.0).expect("valid plant")
}

/// A controller without FMI, tuned preset.
pub fn controller() -> dob_control::Controller {
    dob_control::Controller::new(&dob_control::ControllerParams::from_preset(dob_control::Preset::Tuned))
        .expect("valid controller")
}

/// The valve commands and the controller inputs of a 40 s closed loop of
/// [`plant`] and [`controller`] on the built-in reference, so that a
/// benchmark of one of them alone sees the values of a real run.
pub struct Recording {
    pub commands: Vec<f64>,
    pub inputs: Vec<dob_control::Inputs>,
}

/// Records the closed loop with specimen `s`, DOB on or off.
pub fn record(s: Specimen, dob: bool) -> Recording {
    let reference = dob_control::signal::generate(&dob_control::SignalParams::default()).expect("default signal");
    let (mut p, mut c) = (plant(s), controller());
    let mut rec =
        Recording { commands: Vec::with_capacity(reference.len()), inputs: Vec::with_capacity(reference.len()) };
    for (k, &a) in reference.iter().enumerate() {
        let o = p.outputs(0.0);
        let u = dob_control::Inputs {
            acceleration_reference: a,
            piston_displacement: o.piston_displacement,
            table_acceleration: o.table_acceleration_sensor,
            cylinder_pressure: o.cylinder_pressure,
            specimen_force_measured: o.specimen_force,
        };
        let v = c.step(&u, dob).valve_command;
        p.step(k as f64 * H, H, v, 0.0);
        rec.commands.push(v);
        rec.inputs.push(u);
    }
    rec
}

/// The runner's own master (`runner::master::Stepper`, as `shaketable run`
/// drives the packaged FMUs: every recorded output exchanged, the load cell
/// connected, errors checked at every call), Gauss–Seidel on the built-in
/// reference.
pub struct RunnerMaster {
    plant: runner::fmu::Fmu,
    controller: runner::fmu::Fmu,
    plant_params: Vec<(u32, runner::fmu::Value)>,
    controller_params: Vec<(u32, runner::fmu::Value)>,
}

impl RunnerMaster {
    /// Loads the packaged FMUs and types the scenario's parameters against them.
    pub fn new(sc: &Scenario) -> Result<RunnerMaster, String> {
        use runner::fmu::{Fmu, Value as V};
        let load = |name: &str| Fmu::load(&packaging::import::fmu_path(name)?).map_err(|e| format!("{e:#}"));
        let (plant, controller) = (load("ShakingTable")?, load("DobController")?);
        let typed = |f: &Fmu, name: &str, v: Value| -> Result<(u32, V), String> {
            let v = match v {
                Value::Real(x) => V::Real(x),
                Value::Integer(i) => V::Integer(i),
                Value::Boolean(b) => V::Boolean(b),
            };
            Ok((f.vr(name).map_err(|e| format!("{e:#}"))?, v))
        };
        let mut plant_params = Vec::new();
        let mut controller_params = vec![typed(&controller, "dob_enabled", Value::Boolean(sc.dob))?];
        for (name, v) in sc.specimen.plant_params() {
            plant_params.push(typed(&plant, name, v)?);
        }
        for &(which, name, v) in &sc.extra {
            match which {
                "plant" => plant_params.push(typed(&plant, name, v)?),
                _ => controller_params.push(typed(&controller, name, v)?),
            }
        }
        Ok(RunnerMaster { plant, controller, plant_params, controller_params })
    }

    /// The time of `iters` communication steps (exchange and doSteps), run in
    /// windows of [`WINDOW`] steps from t = 0; starting a window
    /// (instantiation, initialization) is not timed.
    pub fn time(&self, iters: u64) -> Result<std::time::Duration, String> {
        use runner::master::{MasterKind, Setup, Stepper};
        let setup = Setup {
            plant: &self.plant,
            controller: &self.controller,
            plant_params: &self.plant_params,
            controller_params: &self.controller_params,
            specimen: None,
            h: H,
            steps: WINDOW as usize,
            kind: MasterKind::GaussSeidel,
            reference: None,
            trace: false,
            label: "bench",
        };
        let e = |e: anyhow::Error| format!("{e:#}");
        let (mut spent, mut left) = (std::time::Duration::ZERO, iters);
        while left > 0 {
            let mut st = Stepper::new(&setup).map_err(e)?;
            let k = left.min(WINDOW) as usize;
            let began = std::time::Instant::now();
            for n in 0..k {
                st.exchange(n).map_err(e)?;
                st.do_step(n, WINDOW as usize).map_err(e)?;
            }
            spent += began.elapsed();
            std::hint::black_box(&st.y_p);
            st.finish().map_err(e)?;
            left -= k as u64;
        }
        Ok(spent)
    }
}
