//! The Python module `bimix._bimix` (cargo feature `python`, built by maturin; re-exported by the
//! pure-Python package `python/bimix`).
//!
//! A thin skin over the library: every protocol step is the Rust one the CLI runs (`prepare`,
//! `SweepSpec::run_with`, `crosscheck::run_with`, and `cli::main_with` itself); this file only converts
//! arguments and results. Long runs release the interpreter lock and run on a worker thread while
//! the calling thread polls for Ctrl-C, which cancels the run at its next convergence check
//! (`Monitor::cancelled`) and raises `KeyboardInterrupt`. Errors keep the CLI's messages: bad input
//! is a `ValueError` naming the field, an unstable run `bimix.UnstableError`, and so on.

use crate::error::BimixError;
use crate::io::write_prepared;
use crate::model::ContactType;
use crate::protocol::prepare::prepare as prepare_case;
use crate::record::Prepared;
use crate::protocol::Monitor;
use crate::scene::{CaseOptions, Scene};
use crate::sweep::{curves::mean_curve, SweepSpec};
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::create_exception;
use pyo3::exceptions::{PyKeyboardInterrupt, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

create_exception!(bimix, UnstableError, PyRuntimeError, "The run became unstable (timestep, overlap, NaN, energy); the message says where and what to change.");
create_exception!(bimix, NotConvergedError, PyRuntimeError, "A stage did not reach its criterion within its step budget.");
create_exception!(bimix, ExternalCodeError, PyRuntimeError, "YADE or LIGGGHTS is missing or failed; the message names the code and its log.");

fn to_py(e: BimixError) -> PyErr {
    let msg = e.to_string();
    match e {
        BimixError::SceneParse(_) | BimixError::Invalid { .. } | BimixError::Input { .. } => PyValueError::new_err(msg),
        BimixError::Unstable { .. } => UnstableError::new_err(msg),
        BimixError::NotConverged { .. } => NotConvergedError::new_err(msg),
        BimixError::External { .. } => ExternalCodeError::new_err(msg),
        BimixError::Interrupted { .. } => PyKeyboardInterrupt::new_err(msg),
        BimixError::Io { .. } => PyOSError::new_err(msg),
    }
}

/// Cancellation flag the worker polls; set by the thread that holds the Python side.
struct Cancel(AtomicBool);

impl Monitor for Cancel {
    fn cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

/// Run `work` without the interpreter lock on a worker thread; every 50 ms take the lock back
/// briefly to let Python see signals (only the main thread receives them). Ctrl-C sets the flag.
fn interruptible<T: Send>(py: Python<'_>, work: impl FnOnce(&dyn Monitor) -> crate::Result<T> + Send) -> PyResult<T> {
    let cancel = Cancel(AtomicBool::new(false));
    let mut signal: Option<PyErr> = None;
    let joined = py.detach(|| {
        std::thread::scope(|scope| {
            let handle = scope.spawn(|| work(&cancel));
            while !handle.is_finished() {
                std::thread::sleep(Duration::from_millis(50));
                if signal.is_none() {
                    if let Err(e) = Python::attach(|py| py.check_signals()) {
                        cancel.0.store(true, Ordering::Relaxed);
                        signal = Some(e);
                    }
                }
            }
            handle.join()
        })
    });
    match joined {
        Ok(Ok(v)) => Ok(v),
        // The signal handler's own exception (KeyboardInterrupt) is the one to raise.
        Ok(Err(BimixError::Interrupted { .. })) if signal.is_some() => Err(signal.unwrap()),
        Ok(Err(e)) => Err(to_py(e)),
        Err(_) => Err(PyRuntimeError::new_err("bimix: internal error (a panic in the engine); please report it with the scene")),
    }
}

/// A serde value as a Python object (dict, list, float...) through the json module.
fn to_object<T: serde::Serialize>(py: Python<'_>, v: &T) -> PyResult<Py<PyAny>> {
    let text = serde_json::to_string(v).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    Ok(py.import("json")?.call_method1("loads", (text,))?.unbind())
}

/// A case's full parameter set (every field of `bimix scene`), validated on creation.
#[pyclass(name = "Scene", module = "bimix", frozen)]
#[derive(Clone)]
pub struct PyScene {
    inner: Scene,
}

#[pymethods]
impl PyScene {
    /// `Scene(dim, alpha, p, box_mm=..., kn=..., seed=...)` gives the paper's defaults for the case;
    /// `Scene(toml=text)` or `Scene(file=path)` reads a scene, the keywords then override it.
    #[new]
    #[pyo3(signature = (dim=None, alpha=None, p=None, *, box_mm=None, kn=None, seed=None, toml=None, file=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        dim: Option<u32>,
        alpha: Option<f64>,
        p: Option<f64>,
        box_mm: Option<f64>,
        kn: Option<f64>,
        seed: Option<u64>,
        toml: Option<&str>,
        file: Option<PathBuf>,
    ) -> PyResult<Self> {
        let base = match (toml, file) {
            (Some(_), Some(_)) => return Err(PyValueError::new_err("give either toml= or file=, not both")),
            (Some(t), None) => Some(Scene::from_toml(t).map_err(to_py)?),
            (None, Some(f)) => {
                let t = crate::io::read_text(&f).map_err(to_py)?;
                Some(Scene::from_toml(&t).map_err(to_py)?)
            }
            (None, None) => None,
        };
        let case = CaseOptions { dim, alpha, p_percent: p, box_mm, kn, seed };
        Ok(PyScene { inner: Scene::for_case(base, &case, "").map_err(to_py)? })
    }

    /// A copy with some of the case options replaced (same names as the constructor).
    #[pyo3(signature = (*, alpha=None, p=None, box_mm=None, kn=None, seed=None))]
    fn replace(&self, alpha: Option<f64>, p: Option<f64>, box_mm: Option<f64>, kn: Option<f64>, seed: Option<u64>) -> PyResult<Self> {
        let case = CaseOptions { dim: None, alpha, p_percent: p, box_mm, kn, seed };
        Ok(PyScene { inner: Scene::for_case(Some(self.inner.clone()), &case, "").map_err(to_py)? })
    }

    /// The scene as commented TOML (what `bimix scene` prints; `Scene(toml=...)` reads it back).
    fn to_toml(&self) -> String {
        self.inner.to_toml()
    }

    /// Every field as nested dicts; quantities keep their units as strings ("1 mm"), as in the TOML.
    fn to_dict(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_object(py, &self.inner)
    }

    #[getter]
    fn dim(&self) -> u32 {
        self.inner.dim
    }
    #[getter]
    fn alpha(&self) -> f64 {
        self.inner.mixture.alpha
    }
    /// Large content by mass, percent.
    #[getter]
    fn p(&self) -> f64 {
        self.inner.mixture.p_percent
    }
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.seed
    }
    #[getter]
    fn box_mm(&self) -> f64 {
        self.inner.box_.width.value() * 1e3
    }

    fn __repr__(&self) -> String {
        format!(
            "Scene(dim={}, alpha={}, p={}, box_mm={}, seed={})",
            self.inner.dim,
            self.inner.mixture.alpha,
            self.inner.mixture.p_percent,
            self.inner.box_.width.value() * 1e3,
            self.inner.seed
        )
    }
}

/// A prepared (deposited, compressed, measured) assembly.
#[pyclass(name = "Prepared", module = "bimix", frozen)]
pub struct PyPrepared {
    inner: Prepared,
}

#[pymethods]
impl PyPrepared {
    /// summary.json as a dict: porosity, z, zl, zs, ..., stress_top_pa, steps, wall_seconds.
    #[getter]
    fn summary(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_object(py, &self.inner.summary)
    }

    #[getter]
    fn scene(&self) -> PyScene {
        PyScene { inner: self.inner.scene.clone() }
    }

    /// Particle centres, m, shape (N, dim).
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let a = &self.inner.assembly;
        let flat: Vec<f64> = a.pos.iter().flat_map(|x| x[..a.dim].iter().copied()).collect();
        PyArray1::from_vec(py, flat).reshape([a.pos.len(), a.dim])
    }

    /// Radii, m, shape (N,).
    #[getter]
    fn radii<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.assembly.radius)
    }

    /// 0 = small, 1 = large, shape (N,).
    #[getter]
    fn kinds<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u8>> {
        let k: Vec<u8> = self.inner.assembly.kind.iter().map(|&k| k as u8).collect();
        PyArray1::from_vec(py, k)
    }

    /// The contact list as a dict of arrays of length M: `i`, `j` (particle indices; for a
    /// particle-wall contact `j` is the wall index), `type` (0 SS, 1 LS, 2 LL, 3 PW), `overlap` (m),
    /// `normal_force` and `shear_force` (N; per unit thickness in 2D disks).
    #[getter]
    fn contacts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = &self.inner.assembly.contacts;
        let d = PyDict::new(py);
        d.set_item("i", PyArray1::from_vec(py, c.iter().map(|c| c.i as i64).collect()))?;
        d.set_item("j", PyArray1::from_vec(py, c.iter().map(|c| c.j as i64).collect()))?;
        let code = |t: ContactType| match t {
            ContactType::SS => 0u8,
            ContactType::LS => 1,
            ContactType::LL => 2,
            ContactType::PW => 3,
        };
        d.set_item("type", PyArray1::from_vec(py, c.iter().map(|c| code(c.kind)).collect()))?;
        d.set_item("overlap", PyArray1::from_vec(py, c.iter().map(|c| c.overlap).collect()))?;
        d.set_item("normal_force", PyArray1::from_vec(py, c.iter().map(|c| c.fn_).collect()))?;
        d.set_item("shear_force", PyArray1::from_vec(py, c.iter().map(|c| c.ft).collect()))?;
        Ok(d)
    }

    /// Write the CLI's output folder (summary.json, particles.csv, contacts.csv, scene.toml, VTK).
    fn write(&self, out: PathBuf) -> PyResult<()> {
        write_prepared(&out, &self.inner).map_err(to_py)
    }

    fn __repr__(&self) -> String {
        let m = &self.inner.summary;
        format!(
            "Prepared({}D alpha {} P {}%: N={}, porosity {:.4}, ZL {:.3}, {} steps)",
            m.dim,
            m.alpha,
            m.p_percent,
            m.n_small + m.n_large,
            m.porosity,
            m.zl,
            m.steps
        )
    }
}

/// `bimix prepare`: deposit, compress and measure one case; with `out`, also write its folder.
#[pyfunction]
#[pyo3(signature = (scene, *, threads=0, out=None))]
fn prepare(py: Python<'_>, scene: &PyScene, threads: usize, out: Option<PathBuf>) -> PyResult<PyPrepared> {
    let s = scene.inner.clone();
    let p = interruptible(py, move |m| {
        let p = prepare_case(&s, threads, m)?;
        if let Some(dir) = &out {
            write_prepared(dir, &p)?;
        }
        Ok(p)
    })?;
    Ok(PyPrepared { inner: p })
}

/// `bimix shear`: a direct shear test of a `prepare` folder with Table 2's `case` (1-4).
/// Returns {"summary": dict (phi_max_deg, tau_peak_pa, ...), "series": dict of numpy arrays
/// (displacement_m, tau_pa, tau_upper_pa, sigma_pa, ratio, phi_deg, dilatancy_m, porosity_bulk)};
/// with `out`, also writes shear.csv, summary.json and the charts there.
#[pyfunction]
#[pyo3(signature = (prepared, case, *, displacement_mm=None, threads=0, out=None))]
fn shear(py: Python<'_>, prepared: PathBuf, case: u32, displacement_mm: Option<f64>, threads: usize, out: Option<PathBuf>) -> PyResult<Py<PyAny>> {
    let o = interruptible(py, move |m| {
        let o = crate::protocol::shear::shear_prepared(&prepared, case, displacement_mm.map(|d| d * 1e-3), threads, m)?;
        if let Some(dir) = &out {
            crate::io::write_shear(dir, &o)?;
        }
        Ok(o)
    })?;
    let series = PyDict::new(py);
    let col = |f: fn(&crate::protocol::shear::ShearRow) -> f64| PyArray1::from_vec(py, o.rows.iter().map(f).collect());
    series.set_item("displacement_m", col(|r| r.displacement_m))?;
    series.set_item("tau_pa", col(|r| r.tau_pa))?;
    series.set_item("tau_upper_pa", col(|r| r.tau_upper_pa))?;
    series.set_item("sigma_pa", col(|r| r.sigma_pa))?;
    series.set_item("ratio", col(|r| r.ratio))?;
    series.set_item("phi_deg", col(|r| r.phi_deg))?;
    series.set_item("dilatancy_m", col(|r| r.dilatancy_m))?;
    series.set_item("porosity_bulk", col(|r| r.porosity_bulk))?;
    let d = PyDict::new(py);
    d.set_item("summary", to_object(py, &o.summary)?)?;
    d.set_item("series", series)?;
    Ok(d.into_any().unbind())
}

/// `bimix sweep`: the scene's case over `p` (percent) and `seeds`, resumable in `out`. Returns
/// {"cases": [summary dicts], "curve": [per-P means with seed spread], "out": folder}; `out` also
/// gets curves.csv, curve_mean.csv and the ZL/porosity charts (PNG and SVG).
#[pyfunction]
#[pyo3(signature = (scene, p, *, seeds=1, out=PathBuf::from("out/sweep"), jobs=2, threads=1))]
fn sweep(py: Python<'_>, scene: &PyScene, p: Vec<f64>, seeds: u64, out: PathBuf, jobs: usize, threads: usize) -> PyResult<Py<PyAny>> {
    let spec = SweepSpec::new(scene.inner.clone(), p, seeds).map_err(to_py)?;
    let dir = out.clone();
    let rows = interruptible(py, move |m| spec.run_with(&dir, jobs, threads, "sweep", m))?;
    let d = PyDict::new(py);
    d.set_item("cases", to_object(py, &rows)?)?;
    d.set_item("curve", to_object(py, &mean_curve(&rows))?)?;
    d.set_item("out", out.display().to_string())?;
    Ok(d.into_any().unbind())
}

/// `bimix crosscheck`: the same scenes in bimix, YADE, LIGGGHTS and LAMMPS, compared case by case.
/// Returns {"rows": [...], "verdicts": [...], "report": markdown, "out": folder}.
#[pyfunction]
#[pyo3(signature = (dim, alpha, p, *, box_mm=None, kn=None, seed=1, seeds=2, codes=vec!["yade".to_string(), "liggghts".to_string(), "lammps".to_string()], jobs=2, out=None))]
#[allow(clippy::too_many_arguments)]
fn crosscheck(
    py: Python<'_>,
    dim: u32,
    alpha: f64,
    p: Vec<f64>,
    box_mm: Option<f64>,
    kn: Option<f64>,
    seed: u64,
    seeds: u64,
    codes: Vec<String>,
    jobs: usize,
    out: Option<PathBuf>,
) -> PyResult<Py<PyAny>> {
    let codes = codes.iter().map(|c| crate::code::Code::parse(c, "codes")).collect::<crate::Result<Vec<_>>>().map_err(to_py)?;
    let list = crate::code::Code::peers(&codes);
    let s = crate::crosscheck::scene(dim, alpha, box_mm, kn, seed).map_err(to_py)?;
    let spec = SweepSpec::new(s, p, seeds).map_err(to_py)?;
    let out = out.unwrap_or_else(|| crate::crosscheck::default_out(dim, alpha));
    let dir = out.clone();
    let (rows, verdicts) = interruptible(py, move |m| crate::crosscheck::run_with(&spec, &dir, &list, jobs, m))?;
    let d = PyDict::new(py);
    d.set_item("rows", to_object(py, &rows)?)?;
    d.set_item("verdicts", to_object(py, &verdicts)?)?;
    d.set_item("report", std::fs::read_to_string(out.join("crosscheck.md")).unwrap_or_default())?;
    d.set_item("out", out.display().to_string())?;
    Ok(d.into_any().unbind())
}

/// The command line itself: `cli(["prepare", "--dim", "2", ...])` runs what `bimix ...` runs and
/// returns its exit code. Used by the `bimix` script the package installs.
#[pyfunction]
fn cli(py: Python<'_>, args: Vec<String>) -> i32 {
    let argv: Vec<String> = std::iter::once("bimix".to_string()).chain(args).collect();
    py.detach(move || crate::cli::main_with(argv))
}

#[pymodule]
fn _bimix(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyScene>()?;
    m.add_class::<PyPrepared>()?;
    m.add_function(wrap_pyfunction!(prepare, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(shear, m)?)?;
    m.add_function(wrap_pyfunction!(crosscheck, m)?)?;
    m.add_function(wrap_pyfunction!(cli, m)?)?;
    m.add("UnstableError", m.py().get_type::<UnstableError>())?;
    m.add("NotConvergedError", m.py().get_type::<NotConvergedError>())?;
    m.add("ExternalCodeError", m.py().get_type::<ExternalCodeError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
