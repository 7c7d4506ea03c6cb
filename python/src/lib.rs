//! `hwb._hwb`: the native half of the `hwb` Python package (the Python half, `hwb/`, adds the
//! conveniences: dict observations, `to_pandas`, the Hercules controller). Every hwb error
//! becomes an `hwb.HwbError` carrying hwb's own message (file, line, field) and those parts as
//! attributes; nothing here panics on user input.

use numpy::IntoPyArray;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;

// Named in the `hwb` package (importable: pickled errors keep their class and message).
pyo3::create_exception!(
    hwb,
    HwbError,
    PyException,
    "An hwb error: its message names the file, line and field; `kind`, `path`, `line` and `field` hold them."
);

/// An hwb error as a Python `HwbError`, its parts as attributes.
fn py_err(e: hwb::Error) -> PyErr {
    let err = HwbError::new_err(e.to_string());
    Python::attach(|py| {
        let v = err.value(py);
        // Attributes on a fresh exception object cannot fail but for memory; the message
        // carries everything regardless.
        let _ = v.setattr("kind", format!("{:?}", e.kind));
        let _ = v.setattr("path", e.path.as_ref().map(|p| p.display().to_string()));
        let _ = v.setattr("line", e.line);
        let _ = v.setattr("field", e.field.clone());
    });
    err
}

/// A JSON value as the Python object `json.loads` would give.
fn to_py<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value as V;
    Ok(match v {
        V::Null => py.None().into_bound(py),
        V::Bool(b) => b.into_pyobject(py)?.to_owned().into_any(),
        V::Number(n) => match (n.as_i64(), n.as_f64()) {
            (Some(i), _) if !n.is_f64() => i.into_pyobject(py)?.into_any(),
            (_, Some(f)) => f.into_pyobject(py)?.into_any(),
            _ => py.None().into_bound(py),
        },
        V::String(s) => s.into_pyobject(py)?.into_any(),
        V::Array(a) => {
            let items = a
                .iter()
                .map(|x| to_py(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        V::Object(m) => {
            let d = PyDict::new(py);
            for (k, x) in m {
                d.set_item(k, to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// A serializable hwb value as a Python object.
fn ser_to_py<'py, T: serde::Serialize>(py: Python<'py>, v: &T) -> PyResult<Bound<'py, PyAny>> {
    let j = serde_json::to_value(v).map_err(|e| py_err(hwb::Error::internal(e.to_string())))?;
    to_py(py, &j)
}

/// A scenario: plant, weather, demand and supervisors (an hwb TOML file).
#[pyclass(name = "Scenario", module = "hwb._hwb", frozen)]
struct PyScenario {
    sc: hwb::Scenario,
}

#[pymethods]
impl PyScenario {
    /// Loads a scenario file (relative data paths are relative to it).
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        Ok(PyScenario {
            sc: hwb::Scenario::load(&path).map_err(py_err)?,
        })
    }

    /// A scenario from TOML text; `path` says where it would live (relative data paths are
    /// resolved from its folder, errors name it; default `scenario.toml` in the current
    /// folder).
    #[staticmethod]
    #[pyo3(signature = (text, path = None))]
    fn from_toml(text: &str, path: Option<PathBuf>) -> PyResult<Self> {
        // The cap a scenario file has (`load` reads at most this much).
        if u64::try_from(text.len()).unwrap_or(u64::MAX) > hwb::files::DOCUMENT_MAX_BYTES {
            return Err(py_err(hwb::Error::new(
                hwb::ErrorKind::InvalidValue,
                format!(
                    "a scenario of {} bytes; at most {} (a scenario file's cap)",
                    text.len(),
                    hwb::files::DOCUMENT_MAX_BYTES
                ),
            )));
        }
        let path = match path {
            Some(p) => p,
            None => std::env::current_dir()
                .map_err(|e| py_err(hwb::Error::new(hwb::ErrorKind::Io, e.to_string())))?
                .join("scenario.toml"),
        };
        Ok(PyScenario {
            sc: hwb::Scenario::from_text(text, &path).map_err(py_err)?,
        })
    }

    /// The built-in default scenario (`paper_charging`).
    #[staticmethod]
    fn builtin_default() -> PyResult<Self> {
        Ok(PyScenario {
            sc: hwb::Scenario::builtin_default().map_err(py_err)?,
        })
    }

    /// The scenario's name.
    #[getter]
    fn name(&self) -> String {
        self.sc.name.clone()
    }

    /// The file it was read from (or stands for).
    #[getter]
    fn path(&self) -> String {
        self.sc.path.display().to_string()
    }

    /// Its TOML text.
    #[getter]
    fn text(&self) -> String {
        self.sc.text.clone()
    }

    /// The names of its supervisors, in order.
    #[getter]
    fn supervisors(&self) -> Vec<String> {
        self.sc
            .spec
            .supervisor
            .iter()
            .map(|e| e.name.clone())
            .collect()
    }

    /// Run length, s.
    #[getter]
    fn duration_s(&self) -> f64 {
        self.sc.spec.time.duration_s
    }

    /// Plant step, s.
    #[getter]
    fn dt_s(&self) -> f64 {
        self.sc.dt_s()
    }

    /// Plant steps in the run.
    #[getter]
    fn n_steps(&self) -> usize {
        self.sc.n_steps
    }

    /// Start of the run, Unix s.
    #[getter]
    fn t0_unix_s(&self) -> f64 {
        self.sc.t0_unix_s
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario({:?}, {} s at {} s, supervisors {:?})",
            self.sc.name,
            self.sc.spec.time.duration_s,
            self.sc.dt_s(),
            self.supervisors()
        )
    }
}

/// Runs supervisors of `scenario` (all when `supervisors` is None) on the same inputs, as
/// `hwb run` does. Returns per supervisor a dict: `metrics` (dict), `trace` (dict of column
/// name to a NumPy array of float64, or a list of str for labels; None when `trace` is
/// False), `steps`, `decisions`, `wall_s` (the loop's wall time) and `warnings`.
#[pyfunction]
#[pyo3(signature = (scenario, supervisors = None, trace = true))]
fn run<'py>(
    py: Python<'py>,
    scenario: &PyScenario,
    supervisors: Option<Vec<String>>,
    trace: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let names = supervisors.unwrap_or_default();
    let sc = &scenario.sc;
    // The run holds no Python object: other Python threads go on meanwhile.
    let results = py
        .detach(|| hwb::workbench::run_many(sc, &names, None, trace, false))
        .map_err(py_err)?;
    let out = PyDict::new(py);
    for r in results {
        let d = PyDict::new(py);
        d.set_item("metrics", ser_to_py(py, &r.metrics)?)?;
        match &r.trace {
            Some(buf) => {
                let cols = PyDict::new(py);
                for (name, col) in buf.columns() {
                    match col {
                        // The vector becomes the array's buffer: no copy.
                        hwb::sim::Column::Numbers(v) => cols.set_item(name, v.into_pyarray(py))?,
                        hwb::sim::Column::Text(v) => cols.set_item(name, v)?,
                    }
                }
                d.set_item("trace", cols)?;
            }
            None => d.set_item("trace", py.None())?,
        }
        d.set_item("steps", r.outcome.n_steps)?;
        d.set_item("decisions", r.outcome.n_decisions)?;
        d.set_item("wall_s", r.outcome.wall_s)?;
        d.set_item("warnings", r.outcome.warnings.clone())?;
        out.set_item(r.supervisor.clone(), d)?;
    }
    Ok(out)
}

/// Runs every supervisor of `scenario` and writes the report `hwb compare` writes, into
/// `out/<scenario name>/`; returns that folder. `command` is what the summary names as having
/// produced it.
#[pyfunction]
#[pyo3(signature = (scenario, out = PathBuf::from("reports"), no_trace = false, no_figures = false, command = None), text_signature = "(scenario, out='reports', no_trace=False, no_figures=False, command=None)")]
fn compare(
    py: Python<'_>,
    scenario: &PyScenario,
    out: PathBuf,
    no_trace: bool,
    no_figures: bool,
    command: Option<String>,
) -> PyResult<String> {
    let sc = &scenario.sc;
    let command = command.unwrap_or_else(|| format!("hwb.compare({:?})", sc.name));
    let dir = py
        .detach(|| -> hwb::Result<PathBuf> {
            // Confined for this call only: the root goes when the guard does.
            let _root = hwb::files::confine_outputs_to(&out);
            let dir = hwb::files::under(&out, &[&sc.name])?;
            hwb::workbench::compare(sc, &dir, no_trace, no_figures, &command)?;
            Ok(dir)
        })
        .map_err(py_err)?;
    Ok(dir.display().to_string())
}

/// What `Supervisor.step_values` returns: the five set points (paper order), the component set
/// points `(wind, solar, battery)` and the status label.
type StepValues = ([f64; 5], (f64, f64, f64), &'static str);

/// One supervisor of a scenario, reset once and stepped from observations (`hwb decide`'s
/// semantics, its state kept between steps).
#[pyclass(name = "Supervisor", module = "hwb._hwb")]
struct PySupervisor {
    // One caller at a time, from any thread (a Hercules loop may run on another than the one
    // that built the controller).
    st: std::sync::Mutex<hwb::workbench::Stepper>,
    sc: hwb::Scenario,
    name: String,
}

impl PySupervisor {
    /// The stepper, or an error when another thread is stepping it: that thread has released
    /// the GIL and will want it back, so waiting for the lock here, holding the GIL, could
    /// deadlock. A lock poisoned by a panic elsewhere is taken over (the state is whole: a step
    /// either finishes or returns an error before changing it).
    fn lock(&self) -> PyResult<std::sync::MutexGuard<'_, hwb::workbench::Stepper>> {
        match self.st.try_lock() {
            Ok(g) => Ok(g),
            Err(std::sync::TryLockError::Poisoned(p)) => Ok(p.into_inner()),
            Err(std::sync::TryLockError::WouldBlock) => Err(py_err(hwb::Error::new(
                hwb::ErrorKind::InvalidValue,
                "this supervisor is being stepped by another thread: one caller at a time",
            ))),
        }
    }
}

#[pymethods]
impl PySupervisor {
    /// Supervisor `name` of `scenario`, built and reset.
    #[new]
    fn new(py: Python<'_>, scenario: &PyScenario, name: &str) -> PyResult<Self> {
        // A planner solves its horizon here: other Python threads go on meanwhile.
        let st = py
            .detach(|| hwb::workbench::Stepper::new(&scenario.sc, name))
            .map_err(py_err)?;
        Ok(PySupervisor {
            st: std::sync::Mutex::new(st),
            sc: scenario.sc.clone(),
            name: name.to_string(),
        })
    }

    /// The supervisor's name.
    #[getter]
    fn name(&self) -> String {
        self.name.clone()
    }

    /// Back to the start of the run (planners solve their horizon again).
    fn reset(&self, py: Python<'_>) -> PyResult<()> {
        let mut g = self.lock()?;
        let st = &mut *g;
        py.detach(|| st.reset()).map_err(py_err)
    }

    /// One step on an observation given as JSON text (the keys of `hwb decide`'s
    /// observation); returns `{"decision", "components", "state"}`.
    fn step_json<'py>(
        &mut self,
        py: Python<'py>,
        observation: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        let obs = hwb::workbench::parse_observation(&self.sc, observation).map_err(py_err)?;
        let mut g = self.lock()?;
        let st = &mut *g;
        let out = py.detach(|| st.step(&obs)).map_err(py_err)?;
        ser_to_py(py, &out)
    }

    /// One step on an observation given field by field (None = absent: no demand, no dynamic
    /// limit); the fast path for a co-simulation loop. Returns the five set points (paper
    /// order), the component set points `(wind, solar, battery)` (battery + discharging) and
    /// the status label.
    #[pyo3(signature = (**values))]
    fn step_values(
        &self,
        py: Python<'_>,
        values: Option<&Bound<'_, pyo3::types::PyDict>>,
    ) -> PyResult<StepValues> {
        // The keys are the observation's (`observation_keys()`); a missing or unknown one is
        // refused by the observation's own parser below, as `hwb decide` refuses it.
        let mut m = serde_json::Map::new();
        for (k, v) in values.into_iter().flat_map(|d| d.iter()) {
            let key: String = k.extract()?;
            if v.is_none() {
                continue; // absent: no demand, no dynamic limit
            }
            // Numbers only: a bool (an int to Python) or an object with `__float__` is refused,
            // as `step` refuses it.
            let number = !v.is_instance_of::<pyo3::types::PyBool>()
                && (v.is_instance_of::<pyo3::types::PyFloat>()
                    || v.is_instance_of::<pyo3::types::PyInt>());
            let x: Option<f64> = if number { v.extract().ok() } else { None };
            let Some(x) = x else {
                return Err(py_err(
                    hwb::Error::new(hwb::ErrorKind::WrongType, "must be a number").with_field(key),
                ));
            };
            // Non-finite floats have no JSON form.
            let Some(n) = serde_json::Number::from_f64(x) else {
                return Err(py_err(
                    hwb::Error::new(hwb::ErrorKind::NonFinite, "must be a finite number")
                        .with_field(key),
                ));
            };
            m.insert(key, serde_json::Value::Number(n));
        }
        let text = serde_json::Value::Object(m).to_string();
        let obs = hwb::workbench::parse_observation(&self.sc, &text).map_err(py_err)?;
        let mut g = self.lock()?;
        let st = &mut *g;
        let d = py.detach(|| st.step_decision(&obs)).map_err(py_err)?;
        let c = d.set_points.components();
        Ok((
            d.set_points.to_array(),
            (c.wind_kw, c.solar_kw, c.battery_kw),
            d.status.label(),
        ))
    }

    /// The supervisor's state (`hwb decide`'s tagged form), or None for a stateless one.
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        match self.lock()?.state_json() {
            Some(v) => to_py(py, &v),
            None => Ok(py.None().into_bound(py)),
        }
    }

    /// Loads a state (JSON text of `state()`'s or `hwb decide`'s form), checked as `--state`.
    fn load_state_json(&self, text: &str) -> PyResult<()> {
        self.lock()?.load_state(text).map_err(py_err)
    }

    fn __repr__(&self) -> String {
        format!("Supervisor({:?} of {:?})", self.name(), self.sc.name)
    }
}

/// The metric definitions (name, unit, better, format, where shown), as the workbench's tables
/// and reports read them.
#[pyfunction]
fn metric_definitions<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
    ser_to_py(py, &hwb::metrics::defs::METRICS)
}

/// The trace's fixed columns (name, unit, kind, nullable), as the CSV and Parquet writers
/// write them.
#[pyfunction]
fn trace_schema<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
    ser_to_py(py, &hwb::sim::schema::TRACE)
}

/// The keys of an observation (`hwb decide`'s), in their declared order.
#[pyfunction]
fn observation_keys() -> Vec<String> {
    hwb::limits::Doc::Observation
        .ranges()
        .rows()
        .map(|(k, _)| k)
        .collect()
}

/// The workbench version.
#[pyfunction]
fn version() -> &'static str {
    hwb::VERSION
}

#[pymodule]
fn _hwb(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("HwbError", m.py().get_type::<HwbError>())?;
    m.add_class::<PyScenario>()?;
    m.add_class::<PySupervisor>()?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(compare, m)?)?;
    m.add_function(wrap_pyfunction!(version, m)?)?;
    m.add_function(wrap_pyfunction!(metric_definitions, m)?)?;
    m.add_function(wrap_pyfunction!(trace_schema, m)?)?;
    m.add_function(wrap_pyfunction!(observation_keys, m)?)?;
    Ok(())
}
