//! The Python edge: the only module that knows pyo3. It reads the spec dicts built by
//! `hevtorsion/_spec.py` into the structs of rust/spec.rs (`read.rs`), runs the model with the
//! GIL released, and hands the columnar results to numpy without copying. Core errors map to
//! Python exceptions in `errors.rs` and nowhere else; a panic becomes a `SolverError`, never
//! a crash.

mod errors;
mod problem;
mod read;
mod windows;

use std::panic::{catch_unwind, AssertUnwindSafe};

use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

use crate::analysis::batch::{run_batch, Case, Failure, Outcome};
use crate::error::Error;
use crate::output::result::Trajectory;
use crate::solver::simulate::simulate as run;
use crate::sources::engine::{EngineParams, FourStrokeEngine};
use crate::spec::{road, DamperSpec, MetricsSpec, ModalSpec, RunSpec, Spec};
use errors::{core_exception, model_error, panic_error};
use read::read;

/// The preset engine's parameters (`EngineParams::diesel_2p3`) as a dict, by the names an
/// "engine" source is read with, so the Python layer states each default once, here.
#[pyfunction]
fn engine_defaults<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
    Ok(pythonize::pythonize(py, &EngineParams::diesel_2p3())?)
}

/// Indicated work and torque figures of an engine spec, for checks and reports.
#[pyfunction]
fn engine_info<'py>(py: Python<'py>, source: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
    let el = "engine";
    let e = FourStrokeEngine::new(el, read(source, el, false)?)?;
    let d = PyDict::new(py);
    d.set_item("indicated_torque_per_load", e.indicated_torque_per_load())?;
    d.set_item("mean_reciprocating_inertia", e.mean_reciprocating_inertia())?;
    Ok(d)
}

/// The road load's resisting force [N] and its derivative [N s/m] at a vehicle speed [m/s]:
/// the core's law, so Python's steady-state operating points use the law the run uses.
#[pyfunction]
fn road_force(source: &Bound<'_, PyAny>, speed: f64) -> PyResult<(f64, f64)> {
    Ok(road("road", &read(source, "road", false)?)?.force(speed))
}

fn model_from(spec: &Bound<'_, PyAny>) -> PyResult<crate::driveline::model::Model> {
    Ok(read::<Spec>(spec, "spec", true)?.model()?)
}

fn options_from(options: &Bound<'_, PyAny>) -> PyResult<crate::solver::simulate::Options> {
    Ok(read::<RunSpec>(options, "options", false)?.options()?)
}

/// A row-major column group as a (rows, cols) array; a group not recorded is empty, (0, cols).
fn matrix<'py, T: numpy::Element>(py: Python<'py>, data: Vec<T>, rows: usize, cols: usize) -> PyResult<Bound<'py, PyAny>> {
    let rows = if data.is_empty() && cols > 0 { 0 } else { rows };
    Ok(PyArray1::from_vec(py, data).reshape([rows, cols])?.into_any())
}

fn to_dict<'py>(py: Python<'py>, tr: Trajectory) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    let n = tr.t.len();
    let (nn, nd, nc) = (tr.node_names.len(), tr.damper_names.len(), tr.friction_names.len());
    out.set_item("outputs", tr.recorded.names())?;
    out.set_item("node_names", tr.node_names)?;
    out.set_item("damper_names", tr.damper_names)?;
    out.set_item("friction_names", tr.friction_names)?;
    out.set_item("t", PyArray1::from_vec(py, tr.t))?;
    out.set_item("angle", matrix(py, tr.angle, n, nn)?)?;
    out.set_item("speed", matrix(py, tr.speed, n, nn)?)?;
    out.set_item("accel", matrix(py, tr.accel, n, nn)?)?;
    out.set_item("damper_angle", matrix(py, tr.damper_angle, n, nd)?)?;
    out.set_item("damper_torque", matrix(py, tr.damper_torque, n, nd)?)?;
    out.set_item("limiter_slip", matrix(py, tr.limiter_slip, n, nd)?)?;
    out.set_item("friction_state", matrix(py, tr.friction_state, n, nc)?)?;
    out.set_item("friction_torque", matrix(py, tr.friction_torque, n, nc)?)?;
    out.set_item("source_torque", matrix(py, tr.source_torque, n, nn)?)?;
    let ne = tr.torque_names.len();
    out.set_item("torque_names", tr.torque_names)?;
    out.set_item("torque", matrix(py, tr.torque, n, ne)?)?;
    let events = PyList::empty(py);
    for e in tr.events {
        events.append(PyTuple::new(py, [e.t.into_pyobject(py)?.into_any(), e.element.into_pyobject(py)?.into_any(), e.before.into_pyobject(py)?.into_any(), e.after.into_pyobject(py)?.into_any()])?)?;
    }
    out.set_item("events", events)?;
    let stats = stats_dict(py, &tr.stats)?;
    out.set_item("stats", stats)?;
    let en = tr.energy;
    let energy = PyDict::new(py);
    energy.set_item("kinetic", PyArray1::from_vec(py, en.kinetic))?;
    energy.set_item("potential", PyArray1::from_vec(py, en.potential))?;
    energy.set_item("viscous", PyArray1::from_vec(py, en.viscous))?;
    energy.set_item("friction", PyArray1::from_vec(py, en.friction))?;
    energy.set_item("source", PyArray1::from_vec(py, en.source))?;
    energy.set_item("residual", PyArray1::from_vec(py, en.residual))?;
    out.set_item("energy", energy)?;
    Ok(out)
}

/// Check the parameters of a (partial) spec as the builder calls do, without compiling it.
#[pyfunction]
fn check(spec: &Bound<'_, PyAny>) -> PyResult<()> {
    Ok(model_from(spec)?.check()?)
}

/// Run one simulation of the model described by `spec` (see `_core.pyi`).
#[pyfunction]
fn simulate<'py>(py: Python<'py>, spec: &Bound<'py, PyAny>, options: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
    let model = model_from(spec)?;
    let opts = options_from(options)?;
    let outcome = py.allow_threads(|| {
        catch_unwind(AssertUnwindSafe(|| -> Result<Trajectory, Error> {
            let sys = model.compile()?;
            run(&sys, &opts)
        }))
    });
    match outcome {
        Ok(result) => to_dict(py, result?),
        Err(panic) => {
            let msg = panic.downcast_ref::<String>().cloned().or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string())).unwrap_or_default();
            Err(panic_error(py, &msg))
        }
    }
}

fn stats_dict<'py>(py: Python<'py>, s: &crate::output::result::Stats) -> PyResult<Bound<'py, PyDict>> {
    let stats = PyDict::new(py);
    stats.set_item("steps", s.steps)?;
    stats.set_item("rejected_steps", s.rejected_steps)?;
    stats.set_item("rhs_evaluations", s.rhs_evaluations)?;
    stats.set_item("jacobian_evaluations", s.jacobian_evaluations)?;
    stats.set_item("factorizations", s.factorizations)?;
    stats.set_item("newton_iterations", s.newton_iterations)?;
    stats.set_item("events", s.events)?;
    stats.set_item("wall_time", s.wall_time)?;
    Ok(stats)
}

fn outcome_dict<'py>(py: Python<'py>, o: Outcome) -> PyResult<Bound<'py, PyDict>> {
    let signals = o.windows.first().map_or(0, |w| w.signals.len());
    let out = windows::metrics_dict(py, &o.windows, signals)?;
    out.set_item("error", py.None())?;
    out.set_item("stats", stats_dict(py, &o.stats)?)?;
    match o.trajectory {
        Some(tr) => out.set_item("trajectory", to_dict(py, tr)?)?,
        None => out.set_item("trajectory", py.None())?,
    }
    Ok(out)
}

/// A failed case: its exception (type and fields kept), and its kind and message as text.
fn failure_dict<'py>(py: Python<'py>, err: PyErr) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    let exc = err.into_value(py).into_bound(py);
    out.set_item("error", exc.str()?)?;
    out.set_item("error_kind", exc.get_type().name()?)?;
    out.set_item("exception", exc)?;
    Ok(out)
}

/// Run a batch of cases on a pool of `threads` workers with the GIL released once for the
/// whole batch (see `_core.pyi`). A case whose spec does not convert fails alone.
#[pyfunction]
#[pyo3(signature = (specs, options, metrics, threads=None, keep_trajectories=false))]
fn simulate_batch<'py>(
    py: Python<'py>,
    specs: Vec<Bound<'py, PyAny>>,
    options: Vec<Bound<'py, PyAny>>,
    metrics: Vec<Bound<'py, PyAny>>,
    threads: Option<usize>,
    keep_trajectories: bool,
) -> PyResult<Bound<'py, PyList>> {
    if options.len() != specs.len() || metrics.len() != specs.len() {
        return Err(model_error(format!("simulate_batch: {} specs, {} options and {} metric specs must be as many", specs.len(), options.len(), metrics.len())));
    }
    let mut cases = Vec::with_capacity(specs.len());
    let mut converted: Vec<Result<usize, PyErr>> = Vec::with_capacity(specs.len());
    for ((s, o), m) in specs.iter().zip(&options).zip(&metrics) {
        let case = (|| -> PyResult<Case> { Ok(Case { model: model_from(s)?, options: options_from(o)?, metrics: read::<MetricsSpec>(m, "metrics", true)?.metrics() }) })();
        converted.push(case.map(|c| {
            cases.push(c);
            cases.len() - 1
        }));
    }
    let results = py.allow_threads(|| run_batch(&cases, threads, keep_trajectories)).map_err(Error::from)?;
    let mut results: Vec<Option<Result<Outcome, Failure>>> = results.into_iter().map(Some).collect();
    let out = PyList::empty(py);
    for c in converted {
        let item = match c {
            Err(e) => failure_dict(py, e)?,
            Ok(i) => match results[i].take().expect("each case taken once") {
                Ok(o) => outcome_dict(py, o)?,
                Err(Failure::Error(e)) => failure_dict(py, core_exception(py, &e))?,
                Err(Failure::Panic(msg)) => failure_dict(py, panic_error(py, &msg))?,
            },
        };
        out.append(item)?;
    }
    Ok(out)
}

/// Modal analysis of the model linearized about `state` (see `_core.pyi`).
#[pyfunction]
fn modal<'py>(py: Python<'py>, spec: &Bound<'py, PyAny>, state: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
    let sys = model_from(spec)?.compile().map_err(Error::from)?;
    let ms = read::<ModalSpec>(state, "modal", false)?.state(&sys)?;
    let res = crate::analysis::modal::modal(&sys, &ms).map_err(Error::from)?;
    let out = PyDict::new(py);
    let (rows, cols) = res.shapes.shape();
    let row_major: Vec<f64> = (0..rows).flat_map(|i| (0..cols).map(move |j| (i, j))).map(|(i, j)| res.shapes[(i, j)]).collect();
    out.set_item("node_names", sys.node_names.clone())?;
    out.set_item("frequencies_hz", PyArray1::from_vec(py, res.frequencies_hz))?;
    out.set_item("damping_ratios", PyArray1::from_vec(py, res.damping_ratios))?;
    out.set_item("shapes", matrix(py, row_major, rows, cols)?)?;
    Ok(out)
}

/// The quasi-static torsion test of one damper (see `_core.pyi`).
#[pyfunction]
fn torsion_test<'py>(py: Python<'py>, damper: &Bound<'py, PyAny>, amplitude: f64, offset: f64, cycles: usize, max_step: f64) -> PyResult<Bound<'py, PyDict>> {
    let protocol = crate::analysis::quasi_static::Protocol { amplitude, offset, cycles, max_step };
    let path = crate::analysis::quasi_static::torsion_test(&read::<DamperSpec>(damper, "specimen", false)?.damper(), &protocol).map_err(Error::from)?;
    let out = PyDict::new(py);
    out.set_item("angle", PyArray1::from_vec(py, path.angle))?;
    out.set_item("torque", PyArray1::from_vec(py, path.torque))?;
    out.set_item("wind_up", PyArray1::from_vec(py, path.wind_up))?;
    out.set_item("leg", PyArray1::from_vec(py, path.leg))?;
    out.set_item("breakaways", path.breakaways)?;
    Ok(out)
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let errors = m.py().import("hevtorsion.errors")?;
    m.add("ModelError", errors.getattr("ModelError")?)?;
    m.add("SolverError", errors.getattr("SolverError")?)?;
    m.add("MAX_OUTPUT_VALUES", crate::output::sink::MAX_OUTPUT_VALUES)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(check, m)?)?;
    m.add_function(wrap_pyfunction!(modal, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_batch, m)?)?;
    m.add_function(wrap_pyfunction!(engine_defaults, m)?)?;
    m.add_function(wrap_pyfunction!(engine_info, m)?)?;
    m.add_function(wrap_pyfunction!(torsion_test, m)?)?;
    m.add_function(wrap_pyfunction!(road_force, m)?)?;
    m.add_class::<problem::Problem>()?;
    windows::register(m)?;
    Ok(())
}
