//! `vrp_guidance._core`: the Python-facing layer over `vrp-guidance` and `vrp-study`.
//!
//! Only conversions live here (Python objects ⇄ TOML/JSON values, samples → column buffers, step
//! reports → dicts) and the release of the GIL around the work. Everything else — scenario parsing and
//! validation, the run and its summary, the grid, the campaign runner, the metrics row, the OCP tool —
//! is the code the `vrpg` command line runs (`vrp_study`). The public, documented API is the pure
//! Python package `vrp_guidance` (`vrp_guidance/__init__.py`) over this module.

use pyo3::exceptions::{PyOSError, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyByteArray, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::sync::Mutex;
use vrp_guidance::control::{InnerLoop as CoreInnerLoop, InnerLoopContext};
use vrp_guidance::metrics::MetricsSettings;
use vrp_guidance::navigation::{
    HeadingFilter as CoreHeadingFilter, HeadingFilterParams as CoreHeadingFilterParams,
    PositionFilter as CorePositionFilter, PositionFilterParams as CorePositionFilterParams,
};
use vrp_guidance::scenario::Scenario as CoreScenario;
use vrp_guidance::system::{
    GuidanceSystem as CoreSystem, Measurement, MeasurementStatus, Output, VelocitySource,
};
use vrp_study::campaign::{self, CampaignJob, Override};
use vrp_study::StudyError;

/// The Python exception of a study error: bad input is `ValueError` (the CLI's one-line message), an
/// unreadable file `OSError`, a failed run `RuntimeError`.
fn to_py_err(e: StudyError) -> PyErr {
    match e {
        StudyError::Invalid(m) => PyValueError::new_err(m),
        e @ StudyError::Read { .. } => PyOSError::new_err(e.to_string()),
        e => PyRuntimeError::new_err(e.to_string()),
    }
}

fn value_err(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(vrp_study::config::one_line(&e.to_string()))
}

// ---------------------------------------------------------------------------------------------
// Conversions

/// A Python value as a TOML value (`at` names it in errors): bool, int, float, str, list/tuple,
/// dict with str keys; numpy scalars through `__index__` / `__float__`. `None` has no TOML form.
fn py_to_toml(obj: &Bound<'_, PyAny>, at: &str) -> PyResult<toml::Value> {
    use toml::Value as V;
    if obj.is_instance_of::<PyBool>() {
        return Ok(V::Boolean(obj.extract()?));
    }
    if obj.is_instance_of::<PyString>() {
        return Ok(V::String(obj.extract()?));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut t = toml::map::Map::new();
        for (k, v) in d.iter() {
            let key: String = k.extract().map_err(|_| {
                PyValueError::new_err(format!("{at}: keys must be str, not {}", type_name(&k)))
            })?;
            let here = if at.is_empty() {
                key.clone()
            } else {
                format!("{at}.{key}")
            };
            if v.is_none() {
                // An absent key takes its default, as in a TOML file.
                continue;
            }
            t.insert(key, py_to_toml(&v, &here)?);
        }
        return Ok(V::Table(t));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let mut a = Vec::new();
        for (i, v) in obj.try_iter()?.enumerate() {
            a.push(py_to_toml(&v?, &format!("{at}[{i}]"))?);
        }
        return Ok(V::Array(a));
    }
    if obj.is_instance_of::<PyInt>() {
        return obj.extract::<i64>().map(V::Integer).map_err(|_| {
            PyValueError::new_err(format!("{at}: {obj} does not fit a 64-bit integer"))
        });
    }
    if obj.is_instance_of::<PyFloat>() {
        return Ok(V::Float(obj.extract()?));
    }
    if obj.is_none() {
        return Err(PyValueError::new_err(format!(
            "{at}: None is not a value (leave the key out for its default)"
        )));
    }
    if obj.hasattr("tolist")? {
        // numpy scalars and arrays: their Python value or list.
        let plain = obj.call_method0("tolist")?;
        if plain.get_type().is(obj.get_type()) {
            return Err(PyTypeError::new_err(format!(
                "{at}: cannot convert a {}",
                type_name(obj)
            )));
        }
        return py_to_toml(&plain, at);
    }
    // Other number types.
    if obj.hasattr("__index__")? {
        if let Ok(i) = obj.extract::<i64>() {
            return Ok(V::Integer(i));
        }
    }
    if obj.hasattr("__float__")? {
        if let Ok(x) = obj.extract::<f64>() {
            return Ok(V::Float(x));
        }
    }
    Err(PyTypeError::new_err(format!(
        "{at}: a {} is not a scenario value (bool, int, float, str, list or dict)",
        type_name(obj)
    )))
}

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into())
}

fn toml_to_py<'py>(py: Python<'py>, v: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
    use toml::Value as V;
    Ok(match v {
        V::String(s) => PyString::new(py, s).into_any(),
        V::Integer(i) => i.into_pyobject(py)?.into_any(),
        V::Float(x) => PyFloat::new(py, *x).into_any(),
        V::Boolean(b) => PyBool::new(py, *b).to_owned().into_any(),
        V::Datetime(d) => PyString::new(py, &d.to_string()).into_any(),
        V::Array(a) => {
            let items = a
                .iter()
                .map(|x| toml_to_py(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        V::Table(t) => {
            let d = PyDict::new(py);
            for (k, x) in t {
                d.set_item(k, toml_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

fn json_to_py<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value as J;
    Ok(match v {
        J::Null => py.None().into_bound(py),
        J::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        J::Number(n) => {
            if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any()
            } else if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any()
            } else {
                PyFloat::new(py, n.as_f64().unwrap_or(f64::NAN)).into_any()
            }
        }
        J::String(s) => PyString::new(py, s).into_any(),
        J::Array(a) => {
            let items = a
                .iter()
                .map(|x| json_to_py(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        J::Object(o) => {
            let d = PyDict::new(py);
            for (k, x) in o {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// A metrics row (field → value, in order) as a dict.
fn row_to_py<'py>(
    py: Python<'py>,
    row: &[(String, serde_json::Value)],
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in row {
        d.set_item(k, json_to_py(py, v)?)?;
    }
    Ok(d)
}

// ---------------------------------------------------------------------------------------------
// Scenario

/// A validated scenario (the schema of the TOML files; `vrpg show` prints it commented).
#[pyclass(
    module = "vrp_guidance._core",
    name = "Scenario",
    frozen,
    eq,
    from_py_object
)]
#[derive(Clone, PartialEq)]
struct Scenario {
    inner: CoreScenario,
}

#[pymethods]
impl Scenario {
    /// `Scenario(toml=None)`: from TOML text (as `from_toml`), or the default scenario.
    #[new]
    #[pyo3(signature = (toml=None))]
    fn new(toml: Option<&str>) -> PyResult<Self> {
        match toml {
            Some(t) => Self::from_toml(t, "<string>"),
            None => Ok(Self {
                inner: CoreScenario::default(),
            }),
        }
    }

    /// A built-in preset by name (`presets()`).
    #[staticmethod]
    fn preset(name: &str) -> PyResult<Self> {
        CoreScenario::preset(name)
            .map(|inner| Self { inner })
            .map_err(value_err)
    }

    /// Parse and validate TOML text; `origin` prefixes the error messages as the file name does in
    /// the CLI's.
    #[staticmethod]
    #[pyo3(signature = (text, origin="<string>"))]
    fn from_toml(text: &str, origin: &str) -> PyResult<Self> {
        vrp_study::config::parse_scenario(text, origin)
            .map(|inner| Self { inner })
            .map_err(to_py_err)
    }

    /// A preset name or a TOML file path, as `vrpg run SCENARIO` takes it.
    #[staticmethod]
    fn load(spec: &str) -> PyResult<Self> {
        vrp_study::config::load_scenario(spec)
            .map(|inner| Self { inner })
            .map_err(to_py_err)
    }

    /// A nested dict with the TOML file's sections and keys, validated as a file is.
    #[staticmethod]
    #[pyo3(signature = (d, origin="<dict>"))]
    fn from_dict(d: &Bound<'_, PyAny>, origin: &str) -> PyResult<Self> {
        if !d.is_instance_of::<PyDict>() {
            return Err(PyTypeError::new_err(format!(
                "from_dict takes a dict, not a {}",
                type_name(d)
            )));
        }
        let doc = py_to_toml(d, "")?;
        vrp_study::config::scenario_from_value(doc, origin, std::path::Path::new("."))
            .map(|inner| Self { inner })
            .map_err(to_py_err)
    }

    /// The scenario as TOML text (`from_toml` gives it back).
    fn to_toml(&self) -> PyResult<String> {
        toml::to_string(&self.inner).map_err(value_err)
    }

    /// The scenario as a nested dict (`from_dict` gives it back).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = toml::Value::try_from(&self.inner).map_err(value_err)?;
        toml_to_py(py, &v)
    }

    /// This scenario with the field at a dotted path set (`"current.speed"`, `"guidance.law"`,
    /// `"seed"`), validated as a file is; the error names the field and the value.
    fn with_field(&self, field: &str, value: &Bound<'_, PyAny>) -> PyResult<Self> {
        let v = py_to_toml(value, field)?;
        campaign::set_field(&self.inner, field, &v)
            .map(|inner| Self { inner })
            .map_err(to_py_err)
    }

    /// The scenario with the vehicle's coefficients written out (what `vrpg show` prints).
    fn resolved(&self) -> PyResult<Self> {
        self.inner
            .resolved()
            .map(|inner| Self { inner })
            .map_err(value_err)
    }

    /// The plant's coefficients (SI units; `vrpg show` documents each), as a dict.
    fn vehicle_params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let p = self.inner.plant_params().map_err(value_err)?;
        json_to_py(py, &serde_json::to_value(p).map_err(value_err)?)
    }

    /// Physically doubtful settings (the CLI's warnings), one line each.
    fn warnings(&self) -> Vec<String> {
        self.inner
            .warnings()
            .iter()
            .map(|w| w.to_string())
            .collect()
    }

    /// Run name.
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// Simulated duration (s).
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration
    }

    /// Seed of every random element.
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.seed
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(name={:?}, duration={}, seed={}, guidance={:?}, inner_loop={:?}, observer={:?})",
            self.inner.name,
            self.inner.duration,
            self.inner.seed,
            self.inner.guidance.law,
            self.inner.inner_loop.kind,
            self.inner.observer.kind
        )
    }

    /// Pickled as its TOML text (for process pools and Dask workers).
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let text = slf.get().to_toml()?;
        Ok((slf.get_type().into_any(), (text,)))
    }
}

/// The preset names, in `vrpg presets` order.
#[pyfunction]
fn presets() -> Vec<&'static str> {
    vrp_guidance::scenario::PRESETS
        .iter()
        .map(|(n, _)| *n)
        .collect()
}

/// The preset names with their one-line descriptions.
#[pyfunction]
fn preset_descriptions() -> Vec<(&'static str, &'static str)> {
    vrp_guidance::scenario::PRESETS.to_vec()
}

/// The registries: guidance laws, inner loops, observers, vehicles (name → description).
#[pyfunction]
fn components<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
    use vrp_guidance::scenario::{GUIDANCE_LAWS, INNER_LOOPS, OBSERVERS};
    let d = PyDict::new(py);
    let put = |key: &str, list: Vec<(String, String)>| -> PyResult<()> {
        let sub = PyDict::new(py);
        for (n, h) in list {
            sub.set_item(n, h)?;
        }
        d.set_item(key, sub)
    };
    let own = |l: &[(&str, &str)]| {
        l.iter()
            .map(|(n, h)| (n.to_string(), h.to_string()))
            .collect::<Vec<_>>()
    };
    put("guidance", own(GUIDANCE_LAWS))?;
    put("inner_loop", own(INNER_LOOPS))?;
    put("observer", own(OBSERVERS))?;
    put(
        "vehicle",
        vrp_guidance::model::VehicleParams::REGISTRY
            .iter()
            .map(|(n, make)| (n.to_string(), make().provenance))
            .collect(),
    )?;
    Ok(d)
}

// ---------------------------------------------------------------------------------------------
// One run

/// What [`run`] returns: the scenario that ran, the column names, one buffer per column, the summary,
/// and the LNMPC's predictions (`horizon.csv`'s columns, one buffer each).
type RunOutput<'py> = (
    Scenario,
    Vec<&'static str>,
    Vec<Bound<'py, PyByteArray>>,
    Bound<'py, PyAny>,
    Vec<Bound<'py, PyByteArray>>,
);

/// Native-endian float64 bytes (numpy's `frombuffer(…, float64)`).
fn f64_bytes(c: &[f64]) -> Vec<u8> {
    c.iter().flat_map(|x| x.to_ne_bytes()).collect()
}

/// A job's overrides as Python values, `[(field, value), …]`.
type Overrides<'py> = Vec<(String, Bound<'py, PyAny>)>;

/// Run `scenario` as `vrpg run` does (overrides as its flags), in memory, without the GIL. Returns
/// `(scenario, columns, buffers, summary, horizon)`: the scenario that ran (overrides applied), the
/// time-series column names, one native-endian float64 buffer per column (NaN for an empty CSV cell),
/// the `summary.json` document and the `horizon.csv` columns (`t`, `stage`, `x`, `y`, `psi`).
#[pyfunction]
#[pyo3(signature = (scenario, guidance=None, inner_loop=None, observer=None, vehicle=None, duration=None, seed=None, allow_large=false))]
#[allow(clippy::too_many_arguments)]
fn run<'py>(
    py: Python<'py>,
    scenario: &Scenario,
    guidance: Option<String>,
    inner_loop: Option<String>,
    observer: Option<String>,
    vehicle: Option<String>,
    duration: Option<f64>,
    seed: Option<u64>,
    allow_large: bool,
) -> PyResult<RunOutput<'py>> {
    let overrides = vrp_study::single::RunOverrides {
        guidance,
        inner_loop,
        observer,
        vehicle,
        duration,
        seed,
    };
    let base = scenario.inner.clone();
    let (ran, cols, summary, horizon) = py
        .detach(move || -> Result<_, StudyError> {
            let scn = overrides.apply(base)?;
            let r = vrp_study::single::run_in_memory(&scn, allow_large, "allow_large=True")?;
            let cols: Vec<Vec<u8>> = vrp_study::single::columns(&r.samples)
                .iter()
                .map(|c| f64_bytes(c))
                .collect();
            let horizon: Vec<Vec<u8>> = vrp_study::horizon::columns(&r.horizon)
                .iter()
                .map(|c| f64_bytes(c))
                .collect();
            Ok((r.scenario, cols, r.summary, horizon))
        })
        .map_err(to_py_err)?;
    let buffers = cols.iter().map(|b| PyByteArray::new(py, b)).collect();
    Ok((
        Scenario { inner: ran },
        vrp_study::output::CSV_COLUMNS.to_vec(),
        buffers,
        json_to_py(py, &summary)?,
        horizon.iter().map(|b| PyByteArray::new(py, b)).collect(),
    ))
}

/// `vrpg ocp` on an input document (a dict `{"settings", "psid_dot", "states"}`), without the GIL:
/// the same output document.
#[pyfunction]
fn solve_ocp_document<'py>(
    py: Python<'py>,
    input: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let doc = serde_json::to_value(py_to_toml(input, "")?).map_err(value_err)?;
    let out = py
        .detach(move || vrp_study::ocp::run_value(doc))
        .map_err(to_py_err)?;
    json_to_py(py, &out)
}

// ---------------------------------------------------------------------------------------------
// Campaigns

/// One job of a campaign: the overrides (dotted field, value) applied to a base scenario.
#[pyclass(module = "vrp_guidance._core", name = "Job", frozen, from_py_object)]
#[derive(Clone)]
struct Job {
    inner: CampaignJob,
}

#[pymethods]
impl Job {
    /// `Job(base, overrides)`: `base` with `overrides` (a list of `(field, value)`) applied in order,
    /// validated (the error names the override).
    #[new]
    #[pyo3(signature = (base, overrides=Vec::new()))]
    fn new(base: &Scenario, overrides: Vec<(String, Bound<'_, PyAny>)>) -> PyResult<Self> {
        let overrides = overrides
            .iter()
            .map(|(f, v)| {
                Ok(Override {
                    field: f.clone(),
                    value: py_to_toml(v, f)?,
                })
            })
            .collect::<PyResult<Vec<_>>>()?;
        let scenario = campaign::apply(&base.inner, &overrides).map_err(to_py_err)?;
        Ok(Self {
            inner: CampaignJob {
                overrides,
                scenario,
            },
        })
    }

    /// The overrides, `[(field, value), …]`.
    #[getter]
    fn overrides<'py>(&self, py: Python<'py>) -> PyResult<Overrides<'py>> {
        self.inner
            .overrides
            .iter()
            .map(|o| Ok((o.field.clone(), toml_to_py(py, &o.value)?)))
            .collect()
    }

    /// The scenario the job runs (overrides applied).
    #[getter]
    fn scenario(&self) -> Scenario {
        Scenario {
            inner: self.inner.scenario.clone(),
        }
    }

    fn __repr__(&self) -> String {
        let o: Vec<String> = self
            .inner
            .overrides
            .iter()
            .map(|o| format!("{} = {}", o.field, o.value))
            .collect();
        format!("Job({:?}: {})", self.inner.scenario.name, o.join(", "))
    }

    /// Pickled as (scenario, overrides): re-applying the overrides to the resolved scenario gives it
    /// back unchanged.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, (Scenario, Overrides<'py>))> {
        let me = slf.get();
        Ok((
            slf.get_type().into_any(),
            (me.scenario(), me.overrides(slf.py())?),
        ))
    }
}

/// The Cartesian product of `axes` (`[(field, [values…])]`, the last varying fastest) over `base`;
/// every job validated before anything runs.
#[pyfunction]
fn grid(base: &Scenario, axes: Vec<(String, Bound<'_, PyAny>)>) -> PyResult<Vec<Job>> {
    let axes = axes
        .iter()
        .map(|(f, vals)| {
            let values = match py_to_toml(vals, f)? {
                toml::Value::Array(a) => a,
                _ => {
                    return Err(PyValueError::new_err(format!(
                        "grid axis {f}: give a list of values"
                    )))
                }
            };
            Ok((f.clone(), values))
        })
        .collect::<PyResult<Vec<_>>>()?;
    let jobs = campaign::grid(&base.inner, &axes).map_err(to_py_err)?;
    Ok(jobs.into_iter().map(|inner| Job { inner }).collect())
}

/// Run one job without the GIL: its metrics row (the override columns, then the core's indices).
#[pyfunction]
fn run_job<'py>(py: Python<'py>, job: &Job) -> PyResult<Bound<'py, PyDict>> {
    let j = job.inner.clone();
    let row = py
        .detach(move || {
            campaign::run_job(&j, &MetricsSettings::default()).map(|m| campaign::row(&j, &m))
        })
        .map_err(to_py_err)?;
    row_to_py(py, &row)
}

/// Run every job on `threads` threads without the GIL (the campaign runner of `vrp_study`); rows
/// in job order.
#[pyfunction]
fn run_jobs<'py>(
    py: Python<'py>,
    jobs: Vec<Job>,
    threads: usize,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let jobs: Vec<CampaignJob> = jobs.into_iter().map(|j| j.inner).collect();
    let rows = py
        .detach(move || {
            campaign::run(&jobs, threads, &MetricsSettings::default()).map(|ms| {
                jobs.iter()
                    .zip(&ms)
                    .map(|(j, m)| campaign::row(j, m))
                    .collect::<Vec<_>>()
            })
        })
        .map_err(to_py_err)?;
    rows.iter().map(|r| row_to_py(py, r)).collect()
}

// ---------------------------------------------------------------------------------------------
// The embeddable guidance system and the inner loop

/// The guidance chain of a scenario (path, ζ, observer, law, bad-data handling): measurements in,
/// references out (docs/guidance-system.md).
#[pyclass(module = "vrp_guidance._core", name = "GuidanceSystem")]
struct GuidanceSystem {
    inner: Mutex<CoreSystem>,
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

fn source_name(s: VelocitySource) -> &'static str {
    match s {
        VelocitySource::Measured => "measured",
        VelocitySource::Held => "held",
        VelocitySource::Commanded => "commanded",
    }
}

fn output_to_py<'py>(py: Python<'py>, out: &Output) -> PyResult<(f64, f64, Bound<'py, PyDict>)> {
    let r = &out.report;
    let d = PyDict::new(py);
    let (status, rejection) = match r.measurement {
        MeasurementStatus::Accepted => ("accepted", None),
        MeasurementStatus::Missing => ("missing", None),
        MeasurementStatus::Rejected(why) => ("rejected", Some(why.to_string())),
    };
    d.set_item("t", r.t)?;
    d.set_item("measurement", status)?;
    d.set_item("rejection", rejection)?;
    d.set_item("law_ran", r.law_ran)?;
    d.set_item("dt", r.dt)?;
    d.set_item("dt_clamped", r.dt_clamped)?;
    d.set_item("measurement_age", r.measurement_age)?;
    d.set_item("safe_command", r.safe_command)?;
    d.set_item("zeta", r.zeta)?;
    d.set_item("x_d", r.pd[0])?;
    d.set_item("y_d", r.pd[1])?;
    d.set_item("x_e", r.errors.x_e)?;
    d.set_item("y_e", r.errors.y_e)?;
    d.set_item("psi_e", r.errors.psi_e)?;
    d.set_item("gamma_d", r.errors.gamma_d)?;
    d.set_item("beta_hat", r.beta_hat)?;
    d.set_item("nu", r.nu.to_vec())?;
    d.set_item("velocity_source", source_name(r.velocity_source))?;
    d.set_item("yaw_rate_source", source_name(r.yaw_rate_source))?;
    let g = &r.guidance;
    d.set_item("iterations", g.iterations)?;
    d.set_item("status", g.status)?;
    d.set_item("cost", g.cost)?;
    d.set_item("clf_active", g.clf_active)?;
    d.set_item("fallback", g.fallback)?;
    d.set_item("beta_law", g.beta_estimate)?;
    d.set_item("solve_time_us", g.solve_time_us)?;
    match &r.observer {
        Some(o) => {
            d.set_item("s_eps", vec![o.s_eps[0].to_vec(), o.s_eps[1].to_vec()])?;
            d.set_item("s_beta", o.s_beta)?;
            d.set_item("lambda", o.lambda.to_vec())?;
        }
        None => {
            d.set_item("s_eps", py.None())?;
            d.set_item("s_beta", py.None())?;
            d.set_item("lambda", py.None())?;
        }
    }
    Ok((out.command.u_ref, out.command.r_ref, d))
}

#[pymethods]
impl GuidanceSystem {
    /// The guidance system of `scenario` (its path, reference, input box, observer, law; settings for
    /// its `rates.guidance_dt`).
    #[new]
    fn new(scenario: &Scenario) -> PyResult<Self> {
        let gs = scenario.inner.build_guidance_system().map_err(value_err)?;
        Ok(Self {
            inner: Mutex::new(gs),
        })
    }

    /// One step with a measurement at time `t` (s): `pose = (x, y, psi)` (m North, m East, rad,
    /// NED), optional `velocity = (u, v)` over ground in body axes (m/s) and `yaw_rate` (rad/s).
    /// Returns `(u_ref, r_ref, report)`. Bad data is rejected and reported, never raised.
    #[pyo3(signature = (t, pose, velocity=None, yaw_rate=None))]
    fn step<'py>(
        &self,
        py: Python<'py>,
        t: f64,
        pose: (f64, f64, f64),
        velocity: Option<(f64, f64)>,
        yaw_rate: Option<f64>,
    ) -> PyResult<(f64, f64, Bound<'py, PyDict>)> {
        let mut m = Measurement::pose(t, pose.0, pose.1, pose.2);
        if let Some((u, v)) = velocity {
            m = m.with_ground_velocity(u, v);
        }
        if let Some(r) = yaw_rate {
            m = m.with_yaw_rate(r);
        }
        let out = {
            let mut gs = lock(&self.inner);
            let gs = &mut *gs;
            py.detach(move || gs.step(&m))
        }
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        output_to_py(py, &out)
    }

    /// A step without a measurement at time `now` (s): the last command is held (or the safe
    /// command once the newest measurement is stale).
    fn hold<'py>(&self, py: Python<'py>, now: f64) -> PyResult<(f64, f64, Bound<'py, PyDict>)> {
        let out = lock(&self.inner)
            .hold(now)
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        output_to_py(py, &out)
    }

    /// Back to the initial state (ζ(0), observer and law reset).
    fn reset(&self) {
        lock(&self.inner).reset();
    }

    /// Path parameter ζ of the reference point (Eq. 8).
    #[getter]
    fn zeta(&self) -> f64 {
        lock(&self.inner).zeta()
    }

    /// Nominal period δ (s) the law and observer are designed for.
    #[getter]
    fn nominal_period(&self) -> f64 {
        lock(&self.inner).settings().nominal_period
    }
}

/// The inner loop of a scenario (its `inner_loop` section), with the vehicle's actuator limits.
#[pyclass(module = "vrp_guidance._core", name = "InnerLoop")]
struct InnerLoop {
    inner: Mutex<Box<dyn CoreInnerLoop>>,
    limits: (f64, f64, f64),
    dt: f64,
}

#[pymethods]
impl InnerLoop {
    /// The inner loop of `scenario`, run every `rates.inner_dt`.
    #[new]
    fn new(scenario: &Scenario) -> PyResult<Self> {
        let s = &scenario.inner;
        let p = s.plant_params().map_err(value_err)?;
        let il = s.build_inner_loop().map_err(value_err)?;
        Ok(Self {
            inner: Mutex::new(il),
            limits: (
                p.surge_force_max,
                p.surge_force_reverse_max,
                p.yaw_torque_max,
            ),
            dt: s.rates.inner_dt,
        })
    }

    /// One inner-loop step at time `t` (s) with the ground velocity `nu = (u, v, r)` (m/s, m/s,
    /// rad/s) and the references `u_ref` (m/s), `r_ref` (rad/s): the commanded `(tau_x, tau_n)`
    /// (N, N·m), before the plant's actuator saturation.
    fn step(&self, t: f64, nu: (f64, f64, f64), u_ref: f64, r_ref: f64) -> (f64, f64) {
        let tau = lock(&self.inner).step(&InnerLoopContext {
            t,
            dt: self.dt,
            nu: [nu.0, nu.1, nu.2],
            u_ref,
            r_ref,
            surge_max: self.limits.0,
            surge_reverse_max: self.limits.1,
            yaw_max: self.limits.2,
        });
        (tau.surge, tau.yaw)
    }

    /// Back to the initial state.
    fn reset(&self) {
        lock(&self.inner).reset();
    }

    /// The period (s), `rates.inner_dt`.
    #[getter]
    fn dt(&self) -> f64 {
        self.dt
    }
}

/// The navigation filter (docs/sensors.md, "Navigation filter"): the horizontal position by dead
/// reckoning on the measured ground velocity, corrected by position fixes that may arrive late.
#[pyclass(module = "vrp_guidance._core", name = "PositionFilter")]
struct PositionFilter {
    inner: Mutex<CorePositionFilter>,
}

#[pymethods]
impl PositionFilter {
    /// A filter for fixes of standard deviation `fix_sigma` (m per axis) and a ground velocity of
    /// standard deviation `velocity_sigma` (m/s per axis) sampled every `velocity_period` (s),
    /// rotated into NED by a heading of standard deviation `heading_sigma` (rad); `history_len`
    /// past propagation times are kept for late fixes.
    #[new]
    #[pyo3(signature = (fix_sigma, velocity_sigma, heading_sigma, velocity_period, history_len=16))]
    fn new(
        fix_sigma: f64,
        velocity_sigma: f64,
        heading_sigma: f64,
        velocity_period: f64,
        history_len: usize,
    ) -> PyResult<Self> {
        let f = CorePositionFilter::new(
            CorePositionFilterParams {
                fix_sigma,
                velocity_sigma,
                heading_sigma,
                velocity_period,
            },
            history_len,
        )
        .map_err(value_err)?;
        Ok(Self {
            inner: Mutex::new(f),
        })
    }

    /// The filter `[sensors] navigation = "kalman"` runs for `scenario`'s sensor channels.
    #[staticmethod]
    fn from_scenario(scenario: &Scenario) -> PyResult<Self> {
        let s = &scenario.inner;
        let f = s
            .sensors
            .models()
            .position_filter(s.rates.plant_dt)
            .map_err(value_err)?;
        Ok(Self {
            inner: Mutex::new(f),
        })
    }

    /// Dead-reckon to time `t` (s), where the NED ground velocity is `velocity_ned = (v_N, v_E)`
    /// (m/s; trapezoidal rule since the previous call). `ValueError` for a value that is not
    /// finite (the state is left as it was).
    fn propagate(&self, t: f64, velocity_ned: (f64, f64)) -> PyResult<()> {
        lock(&self.inner)
            .propagate(t, [velocity_ned.0, velocity_ned.1])
            .map_err(value_err)
    }

    /// Blend in the fix `z = (x, y)` (m, NED) taken at `t_fix` (s).
    fn correct(&self, t_fix: f64, z: (f64, f64)) -> PyResult<()> {
        lock(&self.inner)
            .correct(t_fix, [z.0, z.1])
            .map_err(value_err)
    }

    /// The estimate `(x, y)` (m) at the newest propagation time, `None` before the first fix.
    fn estimate(&self) -> Option<(f64, f64)> {
        lock(&self.inner).estimate().map(|p| (p[0], p[1]))
    }

    /// The estimate extrapolated to time `t` (s) on the newest velocity, `None` before the first fix.
    fn estimate_at(&self, t: f64) -> Option<(f64, f64)> {
        lock(&self.inner).estimate_at(t).map(|p| (p[0], p[1]))
    }

    /// The estimate's variance per axis (m²), `None` before the first fix.
    fn variance(&self) -> Option<f64> {
        lock(&self.inner).variance()
    }

    /// Forget everything: the next fix becomes the estimate.
    fn reset(&self) {
        lock(&self.inner).reset();
    }
}

/// The gyro-aided heading filter (docs/sensors.md, "Navigation filter"): a rate gyro integrated, a
/// compass blended in, the gyro's constant bias estimated.
#[pyclass(module = "vrp_guidance._core", name = "HeadingFilter")]
struct HeadingFilter {
    inner: Mutex<CoreHeadingFilter>,
}

#[pymethods]
impl HeadingFilter {
    /// A filter for a compass of standard deviation `heading_sigma` (rad) and a rate gyro of
    /// standard deviation `rate_sigma` (rad/s) sampled every `rate_period` (s), whose bias is
    /// within `initial_bias_sigma` (rad/s) of zero.
    #[new]
    #[pyo3(signature = (heading_sigma, rate_sigma, rate_period, initial_bias_sigma=0.01))]
    fn new(
        heading_sigma: f64,
        rate_sigma: f64,
        rate_period: f64,
        initial_bias_sigma: f64,
    ) -> PyResult<Self> {
        let f = CoreHeadingFilter::new(CoreHeadingFilterParams {
            heading_sigma,
            rate_sigma,
            rate_period,
            initial_bias_sigma,
        })
        .map_err(value_err)?;
        Ok(Self {
            inner: Mutex::new(f),
        })
    }

    /// The filter `[sensors] navigation = "kalman"` runs for `scenario`'s sensor channels.
    #[staticmethod]
    fn from_scenario(scenario: &Scenario) -> PyResult<Self> {
        let f = scenario
            .inner
            .sensors
            .models()
            .heading_filter()
            .map_err(value_err)?;
        Ok(Self {
            inner: Mutex::new(f),
        })
    }

    /// Integrate the gyro to time `t` (s), where it reads `rate` (rad/s).
    fn propagate(&self, t: f64, rate: f64) -> PyResult<()> {
        lock(&self.inner).propagate(t, rate).map_err(value_err)
    }

    /// Blend in the compass heading `psi` (rad) read at time `t` (s).
    fn correct(&self, t: f64, psi: f64) -> PyResult<()> {
        let mut f = lock(&self.inner);
        f.advance(t)
            .and_then(|()| f.correct(t, psi))
            .map_err(value_err)
    }

    /// The heading estimate (rad, wrapped), `None` before the first compass reading.
    fn estimate(&self) -> Option<f64> {
        lock(&self.inner).estimate()
    }

    /// The heading at time `t` (s) on the newest bias-corrected rate.
    fn estimate_at(&self, t: f64) -> Option<f64> {
        lock(&self.inner).estimate_at(t)
    }

    /// The estimated gyro bias (rad/s).
    fn bias(&self) -> Option<f64> {
        lock(&self.inner).bias()
    }

    /// The heading's variance (rad²).
    fn variance(&self) -> Option<f64> {
        lock(&self.inner).variance()
    }

    /// Forget everything: the next compass reading becomes the estimate.
    fn reset(&self) {
        lock(&self.inner).reset();
    }
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Scenario>()?;
    m.add_class::<Job>()?;
    m.add_class::<GuidanceSystem>()?;
    m.add_class::<InnerLoop>()?;
    m.add_class::<PositionFilter>()?;
    m.add_class::<HeadingFilter>()?;
    m.add_function(wrap_pyfunction!(presets, m)?)?;
    m.add_function(wrap_pyfunction!(preset_descriptions, m)?)?;
    m.add_function(wrap_pyfunction!(components, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(solve_ocp_document, m)?)?;
    m.add_function(wrap_pyfunction!(grid, m)?)?;
    m.add_function(wrap_pyfunction!(run_job, m)?)?;
    m.add_function(wrap_pyfunction!(run_jobs, m)?)?;
    m.add("CSV_COLUMNS", vrp_study::output::CSV_COLUMNS.to_vec())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
