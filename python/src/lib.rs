//! `tst._tst`: the Python extension module of the tethered space-tug (PyO3).
//!
//! A thin layer over the `tst-sim` and `tst-controller` public API: every result is the
//! one the `tst-sim` command line computes for the same scenario, seed and policy. Every
//! Rust error becomes a Python exception; nothing here unwraps user input.

use std::cell::RefCell;
use std::path::PathBuf;
use std::rc::Rc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyTuple};
use pythonize::{pythonize, Depythonizer};
use serde::de::DeserializeOwned;
use serde::Serialize;

use tst_controller::{Config, Controller as RsController, Inputs, Outputs, WriteReport};
use tst_sim::devices::{Bench, Devices, TruthSample};
use tst_sim::flight::{controller_config, ctl_devices, Policy, SimCtlDevices};
use tst_sim::montecarlo::{run_campaign, Campaign, CampaignSummary, Progress, RunRecord};
use tst_sim::precheck_plan::{verdict, Planner, PlantSet, VerdictJson};
use tst_sim::scenario::{IntegratorKind, Scenario as RsScenario, ScenarioError as RsScenarioError};
use tst_sim::sim::{RunOptions, RunOutput, Simulation};
use tst_sim::telemetry::{self, Row};

create_exception!(
    _tst,
    ScenarioError,
    PyValueError,
    "A scenario was refused: `field` names the offending field (dotted path), `reason` says why."
);
create_exception!(
    _tst,
    ConfigError,
    PyValueError,
    "A controller configuration was refused: `field` names the field, `reason` says why."
);
create_exception!(
    _tst,
    SimulationError,
    PyRuntimeError,
    "A run or a campaign stopped with an error."
);

fn scenario_err(py: Python<'_>, e: &RsScenarioError) -> PyErr {
    let err = ScenarioError::new_err(e.to_string());
    let v = err.value(py);
    let _ = v.setattr("field", e.field.clone());
    let _ = v.setattr("reason", e.reason.clone());
    err
}

fn config_err(py: Python<'_>, field: &str, reason: &str) -> PyErr {
    let err = ConfigError::new_err(format!(
        "controller configuration field `{field}`: {reason}"
    ));
    let v = err.value(py);
    let _ = v.setattr("field", field.to_string());
    let _ = v.setattr("reason", reason.to_string());
    err
}

fn sim_err(e: impl std::fmt::Display) -> PyErr {
    SimulationError::new_err(e.to_string())
}

fn to_py<T: Serialize + ?Sized>(py: Python<'_>, v: &T) -> PyResult<Py<PyAny>> {
    pythonize(py, v)
        .map(|b| b.unbind())
        .map_err(|e| PyValueError::new_err(format!("cannot convert to Python: {e}")))
}

/// `v` as `json.loads` reads its JSON text: what the command line writes in its `.json`
/// files (arrays as lists, `f32` fields as their shortest decimal, NaN as None).
fn to_py_json<T: Serialize + ?Sized>(py: Python<'_>, v: &T) -> PyResult<Py<PyAny>> {
    let text = serde_json::to_string(v).map_err(sim_err)?;
    Ok(py.import("json")?.call_method1("loads", (text,))?.unbind())
}

/// Deserialise a Python object into `T`, naming the offending field in the error
/// (`what.field.sub: reason`). Wrong types and missing keys are `TypeError`s, values
/// out of the type's range `ValueError`s.
fn from_py<T: DeserializeOwned>(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<T> {
    let mut de = Depythonizer::from_object(obj);
    serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        let msg = e.inner().to_string();
        let at = if path.is_empty() || path == "." {
            what.to_string()
        } else {
            format!("{what}.{path}")
        };
        let text = format!("{at}: {msg}");
        if msg.contains("out of range") || msg.contains("unknown variant") {
            PyValueError::new_err(text)
        } else {
            PyTypeError::new_err(text)
        }
    })
}

/// Python's own truthiness would read `"yes"` as a bool and `True` as a number: check that
/// every bool of `template` (a serialised default of the type) is given as a Python bool
/// and every number as a Python int or float, at the same path.
fn check_kinds(obj: &Bound<'_, PyAny>, template: &serde_json::Value, at: &str) -> PyResult<()> {
    use serde_json::Value;
    match template {
        Value::Bool(_) => {
            if !obj.is_instance_of::<PyBool>() {
                return Err(PyTypeError::new_err(format!(
                    "{at}: expected a bool, got {}",
                    obj.get_type().name()?
                )));
            }
        }
        Value::Number(_) => {
            if obj.is_instance_of::<PyBool>()
                || !(obj.is_instance_of::<PyInt>() || obj.is_instance_of::<PyFloat>())
            {
                return Err(PyTypeError::new_err(format!(
                    "{at}: expected a number, got {}",
                    obj.get_type().name()?
                )));
            }
        }
        Value::Object(fields) => {
            if let Ok(d) = obj.cast::<PyDict>() {
                for (k, t) in fields {
                    if let Some(v) = d.get_item(k)? {
                        check_kinds(&v, t, &format!("{at}.{k}"))?;
                    }
                }
            }
        }
        Value::Array(items) => {
            if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
                for (i, (v, t)) in obj.try_iter()?.zip(items).enumerate() {
                    check_kinds(&v?, t, &format!("{at}[{i}]"))?;
                }
            }
        }
        Value::Null | Value::String(_) => {}
    }
    Ok(())
}

fn parse_policy(p: &str) -> PyResult<Policy> {
    match p {
        "hold" => Ok(Policy::Hold),
        "reel-only" => Ok(Policy::ReelOnly),
        "offset-reel" => Ok(Policy::OffsetReel),
        "offset-reel-truth" => Ok(Policy::OffsetReelTruth),
        other => Err(PyValueError::new_err(format!(
            "policy `{other}`: expected one of hold, reel-only, offset-reel, offset-reel-truth"
        ))),
    }
}

fn parse_integrator(i: &str) -> PyResult<IntegratorKind> {
    match i {
        "rk4" => Ok(IntegratorKind::Rk4),
        "adaptive" => Ok(IntegratorKind::Adaptive),
        other => Err(PyValueError::new_err(format!(
            "integrator `{other}`: expected rk4 or adaptive"
        ))),
    }
}

/// A CSV text (header row) as columns: numbers as float64 NumPy arrays (empty cells NaN),
/// `true`/`false` as bool arrays, anything else as arrays of str. Column order is the
/// CSV's.
fn csv_columns(py: Python<'_>, text: &[u8]) -> PyResult<Py<PyDict>> {
    let mut rd = csv::Reader::from_reader(text);
    let header: Vec<String> = rd
        .headers()
        .map_err(sim_err)?
        .iter()
        .map(str::to_string)
        .collect();
    let mut cols: Vec<Vec<String>> = vec![Vec::new(); header.len()];
    for rec in rd.records() {
        let rec = rec.map_err(sim_err)?;
        for (c, v) in cols.iter_mut().zip(rec.iter()) {
            c.push(v.to_string());
        }
    }
    let np = py.import("numpy")?;
    let d = PyDict::new(py);
    for (name, vals) in header.iter().zip(cols) {
        let non_empty = || vals.iter().filter(|v| !v.is_empty());
        let any = non_empty().next().is_some();
        let arr = if any && non_empty().all(|v| v == "true" || v == "false") {
            let b: Vec<bool> = vals.iter().map(|v| v == "true").collect();
            np.call_method1("array", (PyList::new(py, b)?, "bool"))?
        } else if any && non_empty().all(|v| v.parse::<f64>().is_ok()) {
            let f: Vec<f64> = vals
                .iter()
                .map(|v| v.parse::<f64>().unwrap_or(f64::NAN))
                .collect();
            np.call_method1("array", (PyList::new(py, f)?, "float64"))?
        } else {
            np.call_method1("array", (PyList::new(py, &vals)?, "str"))?
        };
        d.set_item(name, arr)?;
    }
    Ok(d.unbind())
}

fn rows_csv(rows: &[Row]) -> PyResult<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r).map_err(sim_err)?;
    }
    w.into_inner().map_err(sim_err)
}

/// A validated scenario (a `tst-sim` scenario file). Build it with `Scenario.load(path)` or
/// `Scenario.from_toml(text)`; a bad file raises `ScenarioError` naming the field.
#[pyclass(module = "tst._tst", frozen)]
#[derive(Clone)]
struct Scenario {
    inner: RsScenario,
}

#[pymethods]
impl Scenario {
    /// Load and validate a scenario file (TOML). Raises `ScenarioError` naming the field.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        RsScenario::load(&path)
            .map(|inner| Scenario { inner })
            .map_err(|e| scenario_err(py, &e))
    }

    /// Parse and validate scenario text (TOML). Raises `ScenarioError` naming the field.
    #[staticmethod]
    fn from_toml(py: Python<'_>, text: &str) -> PyResult<Self> {
        RsScenario::from_toml_str(text)
            .map(|inner| Scenario { inner })
            .map_err(|e| scenario_err(py, &e))
    }

    /// Scenario name.
    #[getter]
    fn name(&self) -> String {
        self.inner.name().to_string()
    }

    /// [s] control tick.
    #[getter]
    fn tick_s(&self) -> f64 {
        self.inner.tick_s()
    }

    /// [s] run duration.
    #[getter]
    fn duration_s(&self) -> f64 {
        self.inner.file.duration_s
    }

    /// [N] steady towing tension `F m2/(m1+m2)` of the nominal thrust.
    #[getter]
    fn nominal_tension_n(&self) -> f64 {
        self.inner.nominal_tension_n()
    }

    /// The scenario file as a dict (every section, as validated).
    fn to_dict(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_py_json(py, &self.inner.file)
    }

    /// The flight controller's configuration for this scenario (what `tst-sim run` flies),
    /// a dict of `tst_controller::Config` fields. `offset_enabled=False` is reel-only.
    #[pyo3(signature = (offset_enabled = true))]
    fn controller_config(&self, py: Python<'_>, offset_enabled: bool) -> PyResult<Py<PyAny>> {
        to_py_json(py, &controller_config(&self.inner, offset_enabled))
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(name={:?}, duration_s={})",
            self.inner.name(),
            self.inner.file.duration_s
        )
    }
}

/// One finished run: `.telemetry` (dict column -> NumPy array, the columns of
/// `telemetry.csv`), `.summary` (dict, the fields of `summary.json`), `.to_csv(path)`.
#[pyclass(module = "tst._tst", frozen)]
struct RunResult {
    output: RunOutput,
    telemetry: Mutex<Option<Py<PyDict>>>,
}

#[pymethods]
impl RunResult {
    /// dict column name -> NumPy array, one entry per control tick (SI units, SPEC §6):
    /// numbers as float64, `mode`, `faults`, `command`, `command_result` as str.
    #[getter]
    fn telemetry(&self, py: Python<'_>) -> PyResult<Py<PyDict>> {
        let mut cache = self
            .telemetry
            .lock()
            .map_err(|_| PyRuntimeError::new_err("telemetry cache poisoned"))?;
        if let Some(d) = cache.as_ref() {
            return Ok(d.clone_ref(py));
        }
        let d = csv_columns(py, &rows_csv(&self.output.rows)?)?;
        *cache = Some(d.clone_ref(py));
        Ok(d)
    }

    /// The run's summary: the fields of `summary.json`, as a dict.
    #[getter]
    fn summary(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_py_json(py, &self.output.summary)
    }

    /// [-] number of telemetry rows.
    fn __len__(&self) -> usize {
        self.output.rows.len()
    }

    /// Write `telemetry.csv` exactly as `tst-sim run` writes it.
    fn to_csv(&self, path: PathBuf) -> PyResult<()> {
        telemetry::write_csv(&path, &self.output.rows)
            .map_err(|e| sim_err(format!("cannot write {}: {e}", path.display())))
    }

    /// Write `summary.json` exactly as `tst-sim run` writes it.
    fn write_summary(&self, path: PathBuf) -> PyResult<()> {
        let json = serde_json::to_string_pretty(&self.output.summary).map_err(sim_err)?;
        std::fs::write(&path, json + "\n")
            .map_err(|e| sim_err(format!("cannot write {}: {e}", path.display())))
    }

    fn __repr__(&self) -> String {
        let s = &self.output.summary;
        format!(
            "RunResult(scenario={:?}, policy={:?}, seed={}, stabilized={}, stabilization_time_s={:?})",
            s.scenario,
            s.policy.as_str(),
            s.seed,
            s.stabilized,
            s.stabilization_time_s
        )
    }
}

/// Run a scenario once, as `tst-sim run SCENARIO --seed SEED --policy POLICY
/// [--integrator I]` does (same rows, same summary). The GIL is released while it runs.
#[pyfunction]
#[pyo3(signature = (scenario, policy = "offset-reel", seed = 1, integrator = None))]
fn run(
    py: Python<'_>,
    scenario: &Scenario,
    policy: &str,
    seed: u64,
    integrator: Option<&str>,
) -> PyResult<RunResult> {
    let policy = parse_policy(policy)?;
    let mut s = scenario.inner.clone();
    if let Some(i) = integrator {
        s.file.integrator.kind = parse_integrator(i)?;
    }
    let out = py.detach(move || -> Result<RunOutput, String> {
        let sim = Simulation::new(&s, RunOptions { seed, policy }).map_err(|e| e.to_string())?;
        sim.run(|_, _| {}).map_err(|e| e.to_string())
    });
    let output = out.map_err(sim_err)?;
    Ok(RunResult {
        output,
        telemetry: Mutex::new(None),
    })
}

/// Calls a Python `progress(done, total)` from the campaign's worker threads.
struct PyProgress {
    callback: Option<Py<PyAny>>,
    total: AtomicU64,
    done: AtomicU64,
    error: Mutex<Option<PyErr>>,
}

impl Progress for PyProgress {
    fn start(&self, runs: u64) {
        self.total.store(runs, Ordering::Relaxed);
    }
    fn run_done(&self, _r: &RunRecord) {
        let done = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        let Some(cb) = &self.callback else {
            return;
        };
        let total = self.total.load(Ordering::Relaxed);
        Python::attach(|py| {
            if let Err(e) = cb.call1(py, (done, total)) {
                if let Ok(mut slot) = self.error.lock() {
                    if slot.is_none() {
                        *slot = Some(e);
                    }
                }
            }
        });
    }
}

static CAMPAIGN_COUNTER: AtomicU64 = AtomicU64::new(0);

/// A Monte Carlo campaign, as `tst-sim montecarlo SCENARIO --runs RUNS --seed SEED
/// [--jobs J] --policy P` runs it. Returns `(runs, summary)`: the runs table (`runs.csv`
/// as a dict column -> NumPy array) and the campaign summary (`summary.json` as a dict).
/// `progress(done, total)` is called after each run (from worker threads, holding the
/// GIL); an exception it raises is re-raised when the campaign ends. The campaign's files
/// go to `out` (kept) or to a temporary folder (removed).
#[pyfunction]
#[pyo3(signature = (scenario, runs, seed, jobs = None, policy = "offset-reel", progress = None, out = None))]
#[allow(clippy::too_many_arguments)]
fn montecarlo(
    py: Python<'_>,
    scenario: &Scenario,
    runs: u64,
    seed: u64,
    jobs: Option<usize>,
    policy: &str,
    progress: Option<Py<PyAny>>,
    out: Option<PathBuf>,
) -> PyResult<(Py<PyDict>, Py<PyAny>)> {
    let policy = parse_policy(policy)?;
    if jobs == Some(0) {
        return Err(PyValueError::new_err("jobs: must be at least 1"));
    }
    let (dir, temporary) = match out {
        Some(d) => (d, false),
        None => (
            std::env::temp_dir().join(format!(
                "tst-py-campaign-{}-{}",
                std::process::id(),
                CAMPAIGN_COUNTER.fetch_add(1, Ordering::Relaxed)
            )),
            true,
        ),
    };
    let c = Campaign {
        scenario: scenario.inner.clone(),
        policy,
        runs,
        seed,
        jobs,
        shard: None,
        out: dir.clone(),
        plots: false,
    };
    let meta = c.meta().map_err(sim_err)?;
    let prog = PyProgress {
        callback: progress,
        total: AtomicU64::new(0),
        done: AtomicU64::new(0),
        error: Mutex::new(None),
    };
    let recs = py.detach(|| run_campaign(&c, &prog));
    if temporary {
        let _ = std::fs::remove_dir_all(&dir);
    }
    let recs = recs.map_err(sim_err)?;
    if let Some(e) = prog.error.lock().ok().and_then(|mut s| s.take()) {
        return Err(e);
    }
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in &recs {
        w.serialize(r).map_err(sim_err)?;
    }
    let table = csv_columns(py, &w.into_inner().map_err(sim_err)?)?;
    let summary = to_py_json(py, &CampaignSummary::of(&meta, &recs))?;
    Ok((table, summary))
}

/// The capability pre-check's verdict for the scenario's initial state, as `tst-sim
/// precheck SCENARIO --json [--corners | --samples N] [--budget S]` prints it: the belief's
/// verdict and, with `robust`, the verdict over the scenario's `[dispersions]` under
/// `"robust"` (by default over `samples` = 59 plants drawn from the box; `corners=True`:
/// the worst case over its corners).
#[pyfunction]
#[pyo3(signature = (scenario, policy = "offset-reel", budget_s = None, robust = true, corners = false, samples = 59))]
fn precheck(
    py: Python<'_>,
    scenario: &Scenario,
    policy: &str,
    budget_s: Option<f64>,
    robust: bool,
    corners: bool,
    samples: u32,
) -> PyResult<Py<PyAny>> {
    let policy = parse_policy(policy)?;
    let s = &scenario.inner;
    let text = if robust {
        let set = if corners {
            PlantSet::Corners
        } else {
            PlantSet::Sampled { plants: samples }
        };
        let r = Planner::with_set(s, policy, budget_s, set)
            .map_err(sim_err)?
            .robust_verdict(s);
        serde_json::to_string(&VerdictJson::robust(s.name(), &r)).map_err(sim_err)?
    } else {
        let v = verdict(s, policy, budget_s).map_err(sim_err)?;
        serde_json::to_string(&VerdictJson::belief(s.name(), &v)).map_err(sim_err)?
    };
    Ok(py.import("json")?.call_method1("loads", (text,))?.unbind())
}

fn field_of(e: &tst_controller::ConfigError) -> (String, String) {
    (e.field.to_string(), e.reason.to_string())
}

/// The configuration a `Controller` is made from: a `Scenario` (the configuration `tst-sim
/// run` flies for it) or a dict of `Config` fields over the scenario-of-record defaults.
fn config_from(
    py: Python<'_>,
    config: &Bound<'_, PyAny>,
    offset_enabled: bool,
) -> PyResult<Config> {
    if let Ok(s) = config.cast::<Scenario>() {
        return Ok(controller_config(&s.get().inner, offset_enabled));
    }
    if config.is_none() {
        let mut c = Config::scenario_of_record();
        c.offset_enabled = offset_enabled;
        return Ok(c);
    }
    let Ok(d) = config.cast::<PyDict>() else {
        return Err(PyTypeError::new_err(
            "config: expected a tst.Scenario, a dict of Config fields or None",
        ));
    };
    let base = serde_json::to_value(Config::scenario_of_record()).map_err(sim_err)?;
    let serde_json::Value::Object(mut base) = base else {
        return Err(PyRuntimeError::new_err("config: default is not a record"));
    };
    base.insert("offset_enabled".into(), offset_enabled.into());
    for (k, v) in d.iter() {
        let key: String = k
            .extract()
            .map_err(|_| PyTypeError::new_err("config: keys must be str"))?;
        if !base.contains_key(&key) {
            return Err(config_err(py, &key, "unknown field"));
        }
        let value: serde_json::Value = from_py(&v, &format!("config.{key}"))?;
        base.insert(key, value);
    }
    serde_json::from_value::<Config>(serde_json::Value::Object(base))
        .map_err(|e| PyTypeError::new_err(format!("config: {e}")))
}

/// The flight controller (`tst_controller::Controller`): `step(inputs) -> outputs` on
/// plain dicts whose keys are the Rust field names (`Controller.default_inputs()` is a
/// template). `config` is a `tst.Scenario` (the configuration `tst-sim run` flies), a dict
/// of `Config` fields over the scenario-of-record defaults, or None (those defaults).
/// Malformed inputs (missing keys, wrong types, out-of-range integers) raise `TypeError`
/// or `ValueError` and leave the controller unchanged; non-finite sensor values are the
/// controller's to handle (its sensor gate rejects them; every output stays finite).
#[pyclass(module = "tst._tst")]
struct Controller {
    inner: RsController,
    config: Config,
}

#[pymethods]
impl Controller {
    #[new]
    #[pyo3(signature = (config = None, offset_enabled = true))]
    fn new(
        py: Python<'_>,
        config: Option<&Bound<'_, PyAny>>,
        offset_enabled: bool,
    ) -> PyResult<Self> {
        let cfg = match config {
            Some(c) => config_from(py, c, offset_enabled)?,
            None => {
                let mut c = Config::scenario_of_record();
                c.offset_enabled = offset_enabled;
                c
            }
        };
        let inner = RsController::new(cfg).map_err(|e| {
            let (f, r) = field_of(&e);
            config_err(py, &f, &r)
        })?;
        Ok(Controller { inner, config: cfg })
    }

    /// Advance one tick: `inputs` is a dict of `tst_controller::Inputs` fields (every key
    /// required; see `default_inputs()`); returns the `Outputs` as a dict
    /// (`reel_rate_cmd_m_s`, `offset_cmd_u_m`, `offset_cmd_v_m`, `mode`, `telemetry`).
    fn step(&mut self, py: Python<'_>, inputs: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        let template = serde_json::to_value(Inputs::default()).map_err(sim_err)?;
        check_kinds(inputs, &template, "inputs")?;
        let inp: Inputs = from_py(inputs, "inputs")?;
        let out: Outputs = self.inner.step(&inp);
        to_py(py, &out)
    }

    /// Back to the state right after construction.
    fn reset(&mut self) {
        self.inner.reset();
    }

    /// The configuration in force, as a dict of `Config` fields.
    #[getter]
    fn config(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_py_json(py, &self.config)
    }

    /// A template of `step`'s inputs: every key, with the default (zero, invalid) samples.
    #[staticmethod]
    fn default_inputs(py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_py(py, &Inputs::default())
    }
}

/// The simulated sensors and drives of a scenario (`tst-sim`'s devices, with the
/// scenario's `[sensors]` noise, bias, quantisation, rates, latency and dropouts, seeded),
/// for a foreign truth model: `sample(truth)` turns the true state of one control tick into
/// the controller's `inputs` dict; `write(outputs)` hands the controller's commands to the
/// simulated drives and returns what they accepted (within their limits).
#[pyclass(module = "tst._tst", unsendable)]
struct Sensors {
    bench: Rc<RefCell<Bench>>,
    devices: SimCtlDevices,
    last: Inputs,
    last_write: WriteReport,
}

fn vec3(v: [f64; 3]) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

fn unit_q(q: [f64; 4], what: &str) -> PyResult<UnitQuaternion<f64>> {
    let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
    if !(n.is_finite() && n > 0.5 && n < 1.5) {
        return Err(PyValueError::new_err(format!(
            "truth.{what}: not a unit quaternion (norm {n})"
        )));
    }
    Ok(UnitQuaternion::from_quaternion(Quaternion::new(
        q[0], q[1], q[2], q[3],
    )))
}

/// The true state of one control tick (the fields of `tst_sim::devices::TruthSample`).
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct TruthIn {
    t_s: f64,
    q_nb1: [f64; 4],
    omega_b1_rad_s: [f64; 3],
    omega_on_n_rad_s: [f64; 3],
    q_nb2: [f64; 4],
    r21_n_m: [f64; 3],
    e_n: [f64; 3],
    tension_n: f64,
    len_m: f64,
    len_rate_m_s: f64,
    offset_m: [f64; 2],
    #[serde(default)]
    at_min_stop: bool,
    #[serde(default)]
    at_max_stop: bool,
}

#[pymethods]
impl Sensors {
    #[new]
    #[pyo3(signature = (scenario, seed = 1))]
    fn new(scenario: &Scenario, seed: u64) -> Self {
        let bench = scenario.inner.bench(seed).shared();
        let devices = ctl_devices(&Devices::new(&bench));
        Sensors {
            bench,
            devices,
            last: Inputs::default(),
            last_write: WriteReport {
                held_known: true,
                ..WriteReport::default()
            },
        }
    }

    /// Sample every sensor due at `truth["t_s"]` and return the controller's inputs for
    /// this tick. `truth` keys: `t_s`, `q_nb1` (w, x, y, z), `omega_b1_rad_s`,
    /// `omega_on_n_rad_s` (orbital-frame rate in N), `q_nb2`, `r21_n_m` (debris CM minus
    /// tug CM in N), `e_n` (unit vector debris anchor -> tug exit, N), `tension_n`,
    /// `len_m`, `len_rate_m_s`, `offset_m` ([u, v]), optional `at_min_stop`,
    /// `at_max_stop`.
    fn sample(&mut self, py: Python<'_>, truth: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        let t: TruthIn = from_py(truth, "truth")?;
        let finite = [t.t_s, t.tension_n, t.len_m, t.len_rate_m_s]
            .iter()
            .chain(t.omega_b1_rad_s.iter())
            .chain(t.omega_on_n_rad_s.iter())
            .chain(t.r21_n_m.iter())
            .chain(t.e_n.iter())
            .chain(t.offset_m.iter())
            .all(|x| x.is_finite());
        if !finite || t.t_s < 0.0 {
            return Err(PyValueError::new_err(
                "truth: every value must be finite (t_s >= 0)",
            ));
        }
        let sample = TruthSample {
            t_s: t.t_s,
            q_nb1: unit_q(t.q_nb1, "q_nb1")?,
            omega_b1_rad_s: vec3(t.omega_b1_rad_s),
            omega_on_n_rad_s: vec3(t.omega_on_n_rad_s),
            q_nb2: unit_q(t.q_nb2, "q_nb2")?,
            r21_n_m: vec3(t.r21_n_m),
            e_n: vec3(t.e_n),
            tension_n: t.tension_n,
            len_m: t.len_m,
            len_rate_m_s: t.len_rate_m_s,
            offset_m: t.offset_m,
            at_min_stop: t.at_min_stop,
            at_max_stop: t.at_max_stop,
        };
        self.bench.borrow_mut().sample(&sample);
        let mut inp = self.devices.read_inputs(&self.last);
        inp.last_write = self.last_write;
        self.last = inp;
        to_py(py, &inp)
    }

    /// Hand the controller's `outputs` (the dict `Controller.step` returned) to the
    /// simulated drives. Returns what they hold: `{"reel_rate_m_s", "offset_m": [u, v]}`.
    fn write(&mut self, py: Python<'_>, outputs: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        let out: Outputs = from_py(outputs, "outputs")?;
        self.last_write = self.devices.write(&out, &self.last_write);
        let c = self.bench.borrow().commands;
        let d = PyDict::new(py);
        d.set_item("reel_rate_m_s", c.reel_rate_m_s)?;
        d.set_item("offset_m", PyList::new(py, c.offset_m)?)?;
        Ok(d.into_any().unbind())
    }
}

/// The tethered space-tug's simulator and flight controller (Rust, via PyO3).
#[pymodule]
fn _tst(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_class::<Scenario>()?;
    m.add_class::<RunResult>()?;
    m.add_class::<Controller>()?;
    m.add_class::<Sensors>()?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(montecarlo, m)?)?;
    m.add_function(wrap_pyfunction!(precheck, m)?)?;
    m.add("ScenarioError", py.get_type::<ScenarioError>())?;
    m.add("ConfigError", py.get_type::<ConfigError>())?;
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    Ok(())
}
