//! `vibrobot._core`: the Python extension module behind the `vibrobot` package.
//!
//! Thin on purpose: keyword arguments become [`Params`] through [`Params::set`] (whose errors
//! name the key), runs go to [`vibrobot_core::simulate_with_stats`] and sweep points to
//! [`vibrobot_core::simulate`], and the results come back as plain Python objects: dicts of
//! measurements and columns of native-endian `float64` bytes that the pure-Python layer
//! (`python/vibrobot/__init__.py`) wraps in numpy arrays and pandas DataFrames without a copy
//! per element. The GIL is released while the core computes.
//!
//! Errors: bad input raises `vibrobot.ParameterError` (a `ValueError`) whose `field`
//! attribute names the parameter or option; a run that cannot finish (Zeno behaviour, step-size
//! underflow, step limit) raises `vibrobot.SimulationError` (a `RuntimeError`).

use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use rayon::prelude::*;
use vibrobot_core::integrate::{EventDriven, MoreauJean};
use vibrobot_core::model::two_mass::{Mode, DIM, U, V2, W, X2};
use vibrobot_core::params::{self, PARAMS};
use vibrobot_core::record::Recorder;
use vibrobot_core::sweep::{column_names, panic_status, status};
use vibrobot_core::{
    simulate, simulate_with_stats, Method, ParamError, Params, RunOptions, SimError, Summary, Value,
};

create_exception!(
    _core,
    ParameterError,
    PyValueError,
    "A parameter or option that cannot be used; `field` names it."
);
create_exception!(
    _core,
    SimulationError,
    PyRuntimeError,
    "A run that could not finish (Zeno behaviour, step-size underflow, step limit)."
);

/// A `ParameterError` with its `field` attribute set.
fn param_error(py: Python<'_>, field: &str, message: String) -> PyErr {
    let err = ParameterError::new_err(message);
    // Setting an attribute on a fresh exception instance cannot fail in practice; if it did,
    // the exception would still carry the message, which names the field too.
    let _ = err.value(py).setattr("field", field);
    err
}

fn from_param_error(py: Python<'_>, e: &ParamError) -> PyErr {
    let field = match e {
        ParamError::UnknownKey { key } => key.clone(),
        ParamError::OutOfDomain { key, .. } => key.to_string(),
        // Options are spelled as on the command line (`steady-periods`); Python spells them
        // as keyword arguments.
        ParamError::BadOption { name, .. } => name.replace('-', "_"),
    };
    param_error(py, &field, e.to_string())
}

fn from_sim_error(py: Python<'_>, e: &SimError) -> PyErr {
    match e {
        SimError::Param(p) => from_param_error(py, p),
        other => SimulationError::new_err(other.to_string()),
    }
}

/// The default parameters with `values` set, key by key (unknown keys and values outside a
/// parameter's domain raise `ParameterError` naming the key).
fn params_from(py: Python<'_>, values: &[(String, f64)]) -> PyResult<Params> {
    let mut p = Params::default();
    for (key, v) in values {
        p.set(key, *v).map_err(|e| from_param_error(py, &e))?;
    }
    Ok(p)
}

/// Every parameter: `(key, meaning, default, unit, allowed values)`, in the table's order.
#[pyfunction]
fn param_specs() -> Vec<(&'static str, &'static str, f64, &'static str, &'static str)> {
    PARAMS
        .iter()
        .map(|s| (s.key, s.meaning, s.default, s.unit, s.domain.describe()))
        .collect()
}

/// Check one parameter's value; returns it, or raises `ParameterError` naming the key.
#[pyfunction]
fn check_param(py: Python<'_>, key: &str, value: f64) -> PyResult<f64> {
    Params::default()
        .set(key, value)
        .map_err(|e| from_param_error(py, &e))?;
    Ok(value)
}

fn measurements<'py>(py: Python<'py>, s: &Summary) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, v) in s.fields() {
        match v {
            Value::Real(x) => d.set_item(name, x)?,
            Value::Count(n) => d.set_item(name, n)?,
        }
    }
    Ok(d)
}

fn f64_bytes<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyBytes> {
    let bytes: Vec<u8> = v.iter().flat_map(|x| x.to_ne_bytes()).collect();
    PyBytes::new(py, &bytes)
}

/// The recorded trajectory: `t, x1, v1, x2, v2` as float64 bytes, the mode codes
/// (`ground/body/stop`, as in `trajectory.csv`) and the event flags as bytes of 0/1.
type Trajectory<'py> = ([Bound<'py, PyBytes>; 5], Vec<String>, Bound<'py, PyBytes>);

/// One run. Returns `(measurements and statistics, trajectory or None)`.
#[pyfunction]
#[pyo3(signature = (params, method, rtol, dt, max_steps, steady_periods, record, spacing))]
#[allow(clippy::too_many_arguments)]
fn simulate_run<'py>(
    py: Python<'py>,
    params: Vec<(String, f64)>,
    method: &str,
    rtol: Option<f64>,
    dt: Option<f64>,
    max_steps: Option<u64>,
    steady_periods: Option<u32>,
    record: bool,
    spacing: Option<f64>,
) -> PyResult<(Bound<'py, PyDict>, Option<Trajectory<'py>>)> {
    let p = params_from(py, &params)?;
    let bad = |field: &str, message: &str| Err(param_error(py, field, message.to_string()));
    let method_value = match method {
        "event" | "adaptive" => {
            if let Some(dt) = dt {
                return bad(
                    "dt",
                    &format!("option `dt` = {dt} is not allowed with method={method:?}: it sets the step of method=\"timestep\""),
                );
            }
            let defaults = EventDriven::default();
            Method::EventDriven(EventDriven {
                rtol: rtol.unwrap_or(defaults.rtol),
                closed_form: method == "event",
                max_steps: max_steps.unwrap_or(defaults.max_steps),
                ..defaults
            })
        }
        "timestep" => {
            if let Some(r) = rtol {
                return bad(
                    "rtol",
                    &format!("option `rtol` = {r} is not allowed with method=\"timestep\" (use dt)"),
                );
            }
            if let Some(n) = max_steps {
                return bad(
                    "max_steps",
                    &format!("option `max_steps` = {n} is not allowed with method=\"timestep\" (the step count is t_end/dt)"),
                );
            }
            Method::TimeStep(MoreauJean {
                dt: dt.unwrap_or(1e-5),
            })
        }
        other => {
            return bad(
                "method",
                &format!("option `method` = {other:?} is not allowed: expected \"event\", \"adaptive\" or \"timestep\""),
            )
        }
    };
    let options = RunOptions {
        method: method_value,
        steady_periods,
    };
    // As `vibrobot simulate --out`: 200 samples per excitation period, at least 2000 in all.
    let spacing = spacing.unwrap_or_else(|| (p.period() / 200.0).min(p.t_end / 2000.0));
    if record && !(spacing.is_finite() && spacing > 0.0) {
        return bad(
            "spacing",
            &format!("option `spacing` = {spacing} is not allowed: expected a finite number > 0"),
        );
    }
    let outcome = py.detach(|| {
        if record {
            let mut recorder = Recorder::<DIM, Mode>::new(spacing);
            simulate_with_stats(&p, &options, &mut recorder).map(|r| (r, Some(recorder.rows)))
        } else {
            simulate_with_stats(&p, &options, &mut ()).map(|r| (r, None))
        }
    });
    let ((summary, stats), rows) = outcome.map_err(|e| from_sim_error(py, &e))?;
    let d = measurements(py, &summary)?;
    d.set_item("method", method)?;
    d.set_item("steps", stats.steps)?;
    d.set_item("rejected_steps", stats.rejected)?;
    let trajectory = rows.map(|rows| {
        let n = rows.len();
        let mut cols: [Vec<f64>; 5] = std::array::from_fn(|_| Vec::with_capacity(n));
        let mut modes = Vec::with_capacity(n);
        let mut events = Vec::with_capacity(n);
        for r in &rows {
            cols[0].push(r.t);
            cols[1].push(r.x[X2] + r.x[U]);
            cols[2].push(r.x[V2] + r.x[W]);
            cols[3].push(r.x[X2]);
            cols[4].push(r.x[V2]);
            modes.push(r.mode.code());
            events.push(u8::from(r.event));
        }
        (
            cols.map(|c| f64_bytes(py, &c)),
            modes,
            PyBytes::new(py, &events),
        )
    });
    Ok((d, trajectory))
}

/// The outcome of one sweep point: its measurements, or the reason it has none.
fn evaluate_point(
    axes: &[(&'static str, Vec<f64>)],
    base: &Params,
    options: &RunOptions,
    index: u64,
) -> Result<Summary, String> {
    // Row-major, first axis slowest: the numbering of `vibrobot_core::sweep::Grid`.
    let mut p = *base;
    let mut rest = index;
    for (key, values) in axes.iter().rev() {
        let n = values.len() as u64;
        p.set(key, values[(rest % n) as usize])
            .map_err(|e| e.to_string())?;
        rest /= n;
    }
    // A panic inside a run becomes the point's status, as in `vibrobot sweep`.
    match std::panic::catch_unwind(|| simulate(&p, options, &mut ())) {
        Ok(Ok(s)) => Ok(s),
        Ok(failed) => Err(status(&failed)),
        Err(payload) => Err(panic_status(payload.as_ref())),
    }
}

/// The columns of a sweep table.
type SweepColumns<'py> = (Vec<String>, Vec<Bound<'py, PyBytes>>, Vec<String>);

/// Sweep the full factorial of `axes` (`(key, values)`, first axis slowest) over `base`.
/// Evaluates the points `indices` (default: all, in order) on `threads` worker threads
/// (default: rayon's global pool, one per core) with the GIL released. Returns
/// `(column names, one float64 column per grid key and measurement in column order, with NaN
/// where a point failed, status column)`; rows are in the order of `indices`.
#[pyfunction]
#[pyo3(signature = (axes, base, steady_periods=None, threads=None, indices=None))]
fn sweep_points<'py>(
    py: Python<'py>,
    axes: Vec<(String, Vec<f64>)>,
    base: Vec<(String, f64)>,
    steady_periods: Option<u32>,
    threads: Option<usize>,
    indices: Option<Vec<u64>>,
) -> PyResult<SweepColumns<'py>> {
    let base = params_from(py, &base)?;
    if axes.is_empty() {
        return Err(param_error(
            py,
            "grid",
            "a sweep needs at least one grid key".to_string(),
        ));
    }
    let mut checked: Vec<(&'static str, Vec<f64>)> = Vec::with_capacity(axes.len());
    for (key, values) in axes {
        let spec = params::spec(&key)
            .ok_or_else(|| from_param_error(py, &ParamError::UnknownKey { key: key.clone() }))?;
        if checked.iter().any(|(k, _)| *k == spec.key) {
            return Err(param_error(
                py,
                spec.key,
                format!("grid key `{}` is given twice", spec.key),
            ));
        }
        if values.is_empty() {
            return Err(param_error(
                py,
                spec.key,
                format!("grid key `{}` has no values", spec.key),
            ));
        }
        let mut probe = Params::default();
        for &v in &values {
            probe
                .set(spec.key, v)
                .map_err(|e| from_param_error(py, &e))?;
        }
        checked.push((spec.key, values));
    }
    let total = checked
        .iter()
        .try_fold(1u64, |n, (_, v)| n.checked_mul(v.len() as u64))
        .ok_or_else(|| param_error(py, "grid", "the grid has more than 2^64 points".into()))?;
    let indices: Vec<u64> = match indices {
        Some(ix) => {
            if let Some(&bad) = ix.iter().find(|&&i| i >= total) {
                return Err(param_error(
                    py,
                    "indices",
                    format!("point {bad} is not in the grid of {total} points"),
                ));
            }
            ix
        }
        None => (0..total).collect(),
    };
    if threads == Some(0) {
        return Err(param_error(
            py,
            "threads",
            "option `threads` = 0 is not allowed: use at least 1 thread".to_string(),
        ));
    }
    let options = RunOptions {
        steady_periods,
        ..RunOptions::default()
    };
    let run = || -> Vec<Result<Summary, String>> {
        indices
            .par_iter()
            .map(|&i| evaluate_point(&checked, &base, &options, i))
            .collect()
    };
    let outcomes = py
        .detach(|| match threads {
            None => Ok(run()),
            Some(n) => rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map(|pool| pool.install(run)),
        })
        .map_err(|e| SimulationError::new_err(format!("cannot start the worker threads: {e}")))?;

    let names = column_names(checked.iter().map(|(k, _)| *k));
    let n_fields = names.len() - checked.len() - 1;
    let mut columns: Vec<Vec<f64>> = vec![Vec::with_capacity(indices.len()); names.len() - 1];
    let mut statuses = Vec::with_capacity(indices.len());
    for (&i, outcome) in indices.iter().zip(&outcomes) {
        let mut rest = i;
        for (k, (_, values)) in checked.iter().enumerate().rev() {
            let n = values.len() as u64;
            columns[k].push(values[(rest % n) as usize]);
            rest /= n;
        }
        match outcome {
            Ok(s) => {
                for (k, (_, v)) in s.fields().iter().enumerate() {
                    columns[checked.len() + k].push(v.as_f64());
                }
                statuses.push(status(&Ok(*s)));
            }
            Err(msg) => {
                for k in 0..n_fields {
                    columns[checked.len() + k].push(f64::NAN);
                }
                statuses.push(msg.clone());
            }
        }
    }
    let columns = columns.iter().map(|c| f64_bytes(py, c)).collect();
    Ok((names, columns, statuses))
}

/// Names of the measurements that are counts (integers), in column order.
#[pyfunction]
fn count_fields() -> Vec<&'static str> {
    Summary::default()
        .fields()
        .iter()
        .filter(|(_, v)| matches!(v, Value::Count(_)))
        .map(|(n, _)| *n)
        .collect()
}

/// The extension module.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("ParameterError", py.get_type::<ParameterError>())?;
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(param_specs, m)?)?;
    m.add_function(wrap_pyfunction!(check_param, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_run, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_points, m)?)?;
    m.add_function(wrap_pyfunction!(count_fields, m)?)?;
    Ok(())
}
