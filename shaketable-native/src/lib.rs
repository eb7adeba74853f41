//! `shaketable_native`: the runner's co-simulation master (`runner::master`)
//! as a Python extension module, so that a sweep's worker steps the FMUs in
//! Rust instead of through ctypes.
//!
//! One function, [`run_closed_loop`]: the plant and the controller FMU, their
//! parameters, a number of steps of h; it returns every recorded signal at
//! t_n = n·h, n = 0..n_steps−1, the rows `shaketable.cosim.run_closed_loop`
//! records, with the same (unprefixed) names. The Python wrapper
//! (`shaketable.native`) turns them into numpy arrays.

use anyhow::{bail, Context, Result};
use pyo3::exceptions::{PyRuntimeError, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyByteArray, PyDict, PyString};
use runner::fmu::{Fmu, Value};
use runner::master::{MasterKind, Setup, Stepper};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Instant, SystemTime};

/// What one run records: the names, their columns, the stepping loop's wall
/// time and the warnings the FMUs logged.
struct Recorded {
    names: Vec<&'static str>,
    columns: Vec<Vec<f64>>,
    wall_s: f64,
    warnings: Vec<String>,
}

/// A parameter value as the FMU's variable type reads it (`Fmu::parse_value`):
/// booleans as true/false, integers in decimal, reals in Rust's shortest
/// round-trip form (so the f64 set is exactly the float Python gave).
fn as_text(call: &str, name: &str, v: &Bound<'_, PyAny>) -> PyResult<String> {
    if v.is_instance_of::<PyBool>() {
        return Ok(v.extract::<bool>()?.to_string());
    }
    if v.is_instance_of::<PyString>() {
        return v.extract::<String>();
    }
    if let Ok(i) = v.extract::<i64>() {
        return Ok(i.to_string());
    }
    if let Ok(x) = v.extract::<f64>() {
        return Ok(format!("{x:?}"));
    }
    Err(PyTypeError::new_err(format!(
        "{call}: parameter {name} = {} is a {}, not a bool, int, float or str",
        v.repr()?,
        v.get_type().name()?
    )))
}

fn settings(call: &str, d: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<(String, String)>> {
    let Some(d) = d else { return Ok(Vec::new()) };
    d.iter()
        .map(|(k, v)| {
            let name: String = k.extract().map_err(|_| {
                PyTypeError::new_err(format!(
                    "{call}: parameter name {} is not a str",
                    k.repr().map(|r| r.to_string()).unwrap_or_default()
                ))
            })?;
            let text = as_text(call, &name, &v)?;
            Ok((name, text))
        })
        .collect()
}

fn typed(fmu: &Fmu, params: &[(String, String)]) -> Result<Vec<(u32, Value)>> {
    params.iter().map(|(name, text)| fmu.parse_value(name, text)).collect()
}

/// An FMU unpacked by this process, known by its file's path, length and
/// modification time (a rebuilt file is unpacked again).
struct Loaded {
    path: PathBuf,
    len: u64,
    modified: SystemTime,
    fmu: Arc<Fmu>,
}

/// Unpacking costs ~6 ms per FMU, a tenth of a 40 s run's CPU: a sweep's
/// worker unpacks each FMU once. `clear_cache` removes the directories.
static LOADED: Mutex<Vec<Loaded>> = Mutex::new(Vec::new());

fn load(what: &str, path: &Path) -> Result<Arc<Fmu>> {
    let meta = std::fs::metadata(path).ok().filter(|m| m.is_file());
    let Some(meta) = meta else { bail!("{what} = {:?} is not a file", path.display().to_string()) };
    let path = path.canonicalize().with_context(|| format!("{what} = {}", path.display()))?;
    let (len, modified) = (meta.len(), meta.modified().with_context(|| format!("{what} = {}", path.display()))?);
    // A panic elsewhere cannot leave the list half-written: it is only pushed to and retained.
    let mut loaded = LOADED.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(l) = loaded.iter().find(|l| l.path == path && l.len == len && l.modified == modified) {
        return Ok(l.fmu.clone());
    }
    let fmu = Arc::new(Fmu::load(&path).with_context(|| format!("loading {what} {}", path.display()))?);
    loaded.retain(|l| l.path != path);
    loaded.push(Loaded { path, len, modified, fmu: fmu.clone() });
    Ok(fmu)
}

/// clear_cache()
///
/// Forgets the FMUs unpacked so far and removes their directories (the
/// Python wrapper calls it when the process exits).
#[pyfunction]
fn clear_cache() {
    LOADED.lock().unwrap_or_else(|e| e.into_inner()).clear();
}

/// The variables the master reads at each exchange (plant's, then
/// controller's), and the positions among them of those `record` asks for,
/// in `record`'s order (all of them for `None`).
fn chosen(record: Option<&[String]>) -> Result<(Vec<&'static str>, Vec<usize>), String> {
    let (p, c, _) = runner::master::recorded(false).map_err(|e| format!("{e:#}"))?;
    let names: Vec<&'static str> = p.into_iter().chain(c).collect();
    let Some(record) = record else {
        let all = (0..names.len()).collect();
        return Ok((names, all));
    };
    let mut at = Vec::with_capacity(record.len());
    for r in record {
        let Some(i) = names.iter().position(|n| n == r) else {
            return Err(format!("record: {r:?} is not a recorded variable (recorded: {})", names.join(", ")));
        };
        if at.contains(&i) {
            return Err(format!("record: {r:?} is named twice"));
        }
        at.push(i);
    }
    Ok((names, at))
}

#[allow(clippy::too_many_arguments)]
fn run(
    plant: &Path,
    controller: &Path,
    plant_start: &[(String, String)],
    ctrl_start: &[(String, String)],
    (all, at): (&[&'static str], &[usize]),
    n_steps: usize,
    h: f64,
    kind: MasterKind,
) -> Result<Recorded> {
    let (pf, cf) = (load("plant", plant)?, load("controller", controller)?);
    let (pp, cp) = (typed(&pf, plant_start)?, typed(&cf, ctrl_start)?);
    let setup = Setup {
        plant: &pf,
        controller: &cf,
        plant_params: &pp,
        controller_params: &cp,
        specimen: None,
        h,
        steps: n_steps,
        kind,
        reference: None,
        trace: false,
        label: "native",
    };
    let mut st = Stepper::new(&setup)?;
    let n_plant = st.y_p.len();
    // One column per variable, filled in step order: only the asked-for ones
    // are kept, so a sweep that uses five signals writes five.
    let mut columns: Vec<Vec<f64>> = at.iter().map(|_| Vec::with_capacity(n_steps)).collect();
    let began = Instant::now();
    for n in 0..n_steps {
        st.exchange(n)?;
        for (c, &i) in columns.iter_mut().zip(at) {
            c.push(if i < n_plant { st.y_p[i] } else { st.y_c[i - n_plant] });
        }
        st.do_step(n, n_steps)?;
    }
    let wall_s = began.elapsed().as_secs_f64();
    let warnings = st.finish()?;
    Ok(Recorded { names: at.iter().map(|&i| all[i]).collect(), columns, wall_s, warnings })
}

/// run_closed_loop(plant, controller, plant_start, ctrl_start, n_steps, h, master="gauss-seidel", record=None)
///
/// Plant + controller for `n_steps` communication steps of `h` s, through
/// the runner's master. `plant`, `controller`: paths of ShakingTable.fmu and
/// DobController.fmu; `plant_start`, `ctrl_start`: name → value (bool, int,
/// float, or str: an enumeration item by name), set after
/// fmi2SetupExperiment; `record`: the variables to keep (a list of names,
/// in the order wanted; None: every one the master reads). Returns a dict:
/// `names` (the recorded variables),
/// `data` (a bytearray of len(names)·n_steps native-endian float64, one
/// column after the other), `wall_s` (the stepping loop's wall time),
/// `warnings` (the FMUs' warnings, one a line). Raises RuntimeError with the
/// master's message when a call fails, ValueError/TypeError for bad arguments.
#[pyfunction]
#[pyo3(signature = (plant, controller, plant_start, ctrl_start, n_steps, h, master = "gauss-seidel", record = None))]
#[allow(clippy::too_many_arguments)]
fn run_closed_loop<'py>(
    py: Python<'py>,
    plant: PathBuf,
    controller: PathBuf,
    plant_start: Option<&Bound<'py, PyDict>>,
    ctrl_start: Option<&Bound<'py, PyDict>>,
    n_steps: i64,
    h: f64,
    master: &str,
    record: Option<Vec<String>>,
) -> PyResult<Bound<'py, PyDict>> {
    const CALL: &str = "shaketable_native.run_closed_loop";
    let value_error = |m: String| pyo3::exceptions::PyValueError::new_err(format!("{CALL}: {m}"));
    let kind = match master {
        "gauss-seidel" => MasterKind::GaussSeidel,
        "jacobi" => MasterKind::Jacobi,
        _ => return Err(value_error(format!("master = {master:?}; expected \"gauss-seidel\" or \"jacobi\""))),
    };
    if n_steps < 1 {
        return Err(value_error(format!("n_steps = {n_steps}; expected at least 1")));
    }
    if !(h > 0.0) || !h.is_finite() {
        return Err(value_error(format!("h = {h:?}; expected a finite step > 0 s")));
    }
    let n_steps = usize::try_from(n_steps).map_err(|e| value_error(format!("n_steps = {n_steps}: {e}")))?;
    let (ps, cs) = (settings(CALL, plant_start)?, settings(CALL, ctrl_start)?);
    let (all, at) = chosen(record.as_deref()).map_err(value_error)?;
    // The GIL is released while the FMUs step: other Python threads (a Dask
    // worker's) go on meanwhile.
    let rec = py
        .detach(|| run(&plant, &controller, &ps, &cs, (&all, &at), n_steps, h, kind))
        .map_err(|e| PyRuntimeError::new_err(format!("{CALL}: {e:#}")))?;
    let out = PyDict::new(py);
    out.set_item("names", rec.names)?;
    // The columns one after the other, as native-endian float64.
    let len = 8 * rec.columns.iter().map(Vec::len).sum::<usize>();
    let data = PyByteArray::new_with(py, len, |bytes| {
        for (chunk, v) in bytes.chunks_exact_mut(8).zip(rec.columns.iter().flatten()) {
            chunk.copy_from_slice(&v.to_ne_bytes());
        }
        Ok(())
    })?;
    out.set_item("data", data)?;
    out.set_item("wall_s", rec.wall_s)?;
    out.set_item("warnings", rec.warnings.join("\n"))?;
    Ok(out)
}

#[pymodule]
fn shaketable_native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(run_closed_loop, m)?)?;
    m.add_function(wrap_pyfunction!(clear_cache, m)?)?;
    m.add("__doc__", "The shaking-table runner's co-simulation master, for Python sweeps.")?;
    Ok(())
}
