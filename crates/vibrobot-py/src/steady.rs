//! The steady-state analysis ([`vibrobot_core::steady`]) for Python: periodic orbits and
//! their multipliers, orbit diagrams, continuation and basins of attraction.
//!
//! The results cross as the core builds them for every front end ([`tables`]): an orbit's
//! report as a dict, and each [`Frame`] as its columns, `(name, dtype, cells)`, which the
//! pure-Python layer turns into a pandas DataFrame. Everything runs with the GIL released.
//! The independent pieces (the values of an independent diagram, the cells of a basin map)
//! run in parallel, and Ctrl-C stops a diagram or a map before its next piece and a
//! continuation after its next point; an orbit search, one short computation in the core,
//! raises `KeyboardInterrupt` when it ends.

use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};
use rayon::prelude::*;
use vibrobot_core::error::FrontEnd;
use vibrobot_core::steady::basins::{self, BasinOptions, Settled};
use vibrobot_core::steady::continuation::{self, ContinuationOptions};
use vibrobot_core::steady::diagram::{self, DiagramOptions, DiagramRun, Direction, DIRECTIONS};
use vibrobot_core::steady::orbit::{self, Jacobian, OrbitError, OrbitOptions};
use vibrobot_core::steady::tables::{self, Cells, Frame};
use vibrobot_core::steady::Section;
use vibrobot_core::study::sweep::{Axis, MAX_POINTS};
use vibrobot_core::{Params, RunOptions, SimError};

use crate::interrupt::{interruptible, stopped, Stop};
use crate::{
    check_threads, f64_bytes, from_param_error, from_sim_error, from_sweep_error, param_error,
    params_from, report_dict, sweep_grid, SimulationError,
};

/// One column of a [`Frame`] as it crosses: its name, its numpy dtype and its cells
/// (native-endian bytes for `float64` and `int64`, a list of str for `object`).
type Column<'py> = (String, &'static str, Bound<'py, PyAny>);

/// The columns of `frame`, in order.
fn frame_columns<'py>(py: Python<'py>, frame: &Frame) -> PyResult<Vec<Column<'py>>> {
    frame
        .columns
        .iter()
        .map(|(name, cells)| {
            let (dtype, data) = match cells {
                Cells::Real(v) => ("float64", f64_bytes(py, v).into_any()),
                Cells::Count(v) => {
                    let bytes: Vec<u8> = v
                        .iter()
                        .flat_map(|&n| i64::try_from(n).unwrap_or(i64::MAX).to_ne_bytes())
                        .collect();
                    ("int64", PyBytes::new(py, &bytes).into_any())
                }
                Cells::Text(v) => ("object", PyList::new(py, v)?.into_any()),
                Cells::Flag(v) => {
                    let bytes: Vec<u8> = v.iter().map(|&b| u8::from(b)).collect();
                    ("bool", PyBytes::new(py, &bytes).into_any())
                }
            };
            Ok((name.clone(), dtype, data))
        })
        .collect()
}

/// An [`OrbitError`] as an exception: bad input is a `ParameterError` naming the parameter
/// or option; no orbit, or a run that cannot finish, a `SimulationError`.
fn from_orbit_error(py: Python<'_>, e: &OrbitError) -> PyErr {
    match e {
        OrbitError::Sim(s) => from_sim_error(py, s),
        other => SimulationError::new_err(other.to_string()),
    }
}

/// The way of computing `DP^k` called `name` (`ParameterError` on `jacobian`).
fn jacobian_named(py: Python<'_>, name: &str) -> PyResult<Jacobian> {
    [Jacobian::FiniteDifferences, Jacobian::Variational]
        .into_iter()
        .find(|j| j.name() == name)
        .ok_or_else(|| {
            param_error(
                py,
                "jacobian",
                format!("option `jacobian` = {name:?} is not allowed: expected \"finite-differences\" or \"variational\""),
            )
        })
}

/// The options of an orbit search, checked (`ParameterError` on `max_period` or
/// `transient_periods`).
fn orbit_options(
    py: Python<'_>,
    max_period: u32,
    transient_periods: u32,
    jacobian: Jacobian,
) -> PyResult<OrbitOptions> {
    let options = OrbitOptions {
        max_period,
        transient_periods,
        jacobian,
        run: RunOptions::default(),
    };
    options.validate().map_err(|e| from_param_error(py, &e))?;
    Ok(options)
}

/// The stroboscopic map of `base`'s robot (`ParameterError` where it has none).
fn section(py: Python<'_>, base: &Params) -> PyResult<Section> {
    Section::new(base, RunOptions::default()).map_err(|e| from_param_error(py, &e))
}

/// `key` and `values` checked as a parameter of `base`'s robot and values in its domain
/// (`ParameterError` naming the key, or `values` where there are none); the key as the robot
/// spells it.
fn checked_key(py: Python<'_>, base: &Params, key: &str, values: &[f64]) -> PyResult<&'static str> {
    if values.is_empty() {
        return Err(param_error(
            py,
            "values",
            format!("option `values` is empty: give at least one value of `{key}`"),
        ));
    }
    let key = Axis::explicit(base, key, values.to_vec())
        .map(|a| a.key)
        .map_err(|e| from_sweep_error(py, &e))?;
    vibrobot_core::steady::check_axis(base, key, values.len() as u64)
        .map_err(|e| param_error(py, key, e.message(FrontEnd::Python)))?;
    Ok(key)
}

/// `e`'s message in a table's `status`, options spelled for Python.
fn status_of(e: &SimError) -> String {
    e.message(FrontEnd::Python)
}

/// The periodic orbit of `params` (as `vibrobot orbit --json`): the report's fields.
#[pyfunction]
#[pyo3(signature = (model, params, max_period, transient_periods, jacobian))]
fn orbit_find<'py>(
    py: Python<'py>,
    model: &str,
    params: Vec<(String, f64)>,
    max_period: u32,
    transient_periods: u32,
    jacobian: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let base = params_from(py, model, &params)?;
    let jacobian = jacobian_named(py, jacobian)?;
    let options = orbit_options(py, max_period, transient_periods, jacobian)?;
    let found = interruptible(py, None, |_| orbit::find(&base, &options))?
        .map_err(|e| from_orbit_error(py, &e))?;
    report_dict(py, &tables::orbit_report(&found))
}

/// The orbit diagram of `params` over `key = values` in `direction` (as `vibrobot
/// bifurcate`): the columns of [`tables::diagram_frame`]. Independent values run on
/// `threads` worker threads; chained ones in their order.
#[pyfunction]
#[pyo3(signature = (model, params, key, values, transient_periods, record_periods, direction, threads))]
#[allow(clippy::too_many_arguments)]
fn bifurcate_run<'py>(
    py: Python<'py>,
    model: &str,
    params: Vec<(String, f64)>,
    key: &str,
    values: Vec<f64>,
    transient_periods: u32,
    record_periods: u32,
    direction: &str,
    threads: Option<usize>,
) -> PyResult<Vec<Column<'py>>> {
    let base = params_from(py, model, &params)?;
    let key = checked_key(py, &base, key, &values)?;
    let direction = Direction::from_name(direction).ok_or_else(|| {
        param_error(
            py,
            "direction",
            format!(
                "option `direction` = {direction:?} is not allowed: expected one of {}",
                DIRECTIONS.map(|d| format!("{d:?}")).join(", ")
            ),
        )
    })?;
    let options = DiagramOptions {
        transient_periods,
        record_periods,
    };
    options.validate().map_err(|e| from_param_error(py, &e))?;
    check_threads(py, threads)?;
    let section = section(py, &base)?;
    let compute = |stop: &Stop| -> Vec<(f64, Result<DiagramRun, String>)> {
        match direction {
            Direction::Independent => values
                .par_iter()
                .map(|&v| {
                    let run = if stopped(stop) {
                        Err("interrupted".to_string())
                    } else {
                        diagram::run(&section, key, v, None, direction, &options)
                            .map_err(|e| status_of(&e))
                    };
                    (v, run)
                })
                .collect(),
            _ => diagram::runs(
                &section,
                key,
                &values,
                direction,
                &options,
                FrontEnd::Python,
                |_, _| !stopped(stop),
            ),
        }
    };
    let runs = interruptible(py, threads, compute)?;
    frame_columns(py, &tables::diagram_frame(key, &section.names(), &runs))
}

/// The orbit of `params` at `key = start` followed to `key = stop` (as `vibrobot continue`):
/// `points` and `bifurcations` as columns, `period_multiple`, `ended` and the `start`
/// orbit's report.
#[pyfunction]
#[pyo3(signature = (model, params, key, start, stop, max_period, transient_periods))]
#[allow(clippy::too_many_arguments)]
fn continue_run<'py>(
    py: Python<'py>,
    model: &str,
    params: Vec<(String, f64)>,
    key: &str,
    start: f64,
    stop: f64,
    max_period: u32,
    transient_periods: u32,
) -> PyResult<Bound<'py, PyDict>> {
    let base = params_from(py, model, &params)?;
    let key = checked_key(py, &base, key, &[start, stop])?;
    if start == stop {
        return Err(param_error(
            py,
            "stop",
            format!("option `stop` = {stop} is not allowed: expected a value of `{key}` other than start"),
        ));
    }
    let options = ContinuationOptions {
        orbit: orbit_options(py, max_period, transient_periods, Jacobian::default())?,
        ..ContinuationOptions::default()
    };
    let branch = interruptible(py, None, |flag| {
        continuation::follow_watched(&base, key, start, stop, &options, &mut |_| !stopped(flag))
    })?
    .map_err(|e| from_orbit_error(py, &e))?;
    let d = PyDict::new(py);
    d.set_item("points", frame_columns(py, &tables::branch_frame(&branch))?)?;
    d.set_item(
        "bifurcations",
        frame_columns(py, &tables::bifurcations_frame(&branch))?,
    )?;
    d.set_item("period_multiple", branch.period_multiple)?;
    d.set_item("ended", &branch.ended)?;
    d.set_item(
        "start",
        report_dict(py, &tables::orbit_report(&branch.start))?,
    )?;
    Ok(d)
}

/// The basin map of `params` over the two axes `grid` (`(key, values)`, the first slowest;
/// as `vibrobot basins`): `cells` and `attractors` as columns, the cells run on `threads`
/// worker threads.
#[pyfunction]
#[pyo3(signature = (model, params, grid, transient_periods, max_period, threads))]
fn basins_run<'py>(
    py: Python<'py>,
    model: &str,
    params: Vec<(String, f64)>,
    grid: Vec<(String, Vec<f64>)>,
    transient_periods: u32,
    max_period: u32,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let base = params_from(py, model, &params)?;
    if grid.len() != 2 {
        return Err(param_error(
            py,
            "grid",
            format!(
                "a basin map needs a grid of exactly two keys, not {}",
                grid.len()
            ),
        ));
    }
    let grid = sweep_grid(py, &base, grid, u64::MAX)?;
    if grid.len() > MAX_POINTS {
        return Err(param_error(
            py,
            "grid",
            format!(
                "a basin map of {} cells is more than {MAX_POINTS}",
                grid.len()
            ),
        ));
    }
    let keys = [grid.axes()[0].key, grid.axes()[1].key];
    let options = BasinOptions {
        transient_periods,
        max_period,
        run: RunOptions::default(),
    };
    options.validate().map_err(|e| from_param_error(py, &e))?;
    check_threads(py, threads)?;
    let names = section(py, &base)?.names();
    let compute = |stop: &Stop| -> Vec<([f64; 2], Result<Settled, String>)> {
        (0..grid.len())
            .into_par_iter()
            .map(|i| {
                let v = grid.values(i);
                let at = [v[0], v[1]];
                let settled = if stopped(stop) {
                    Err("interrupted".to_string())
                } else {
                    basins::cell(&base, keys, at, &options).map_err(|e| status_of(&e))
                };
                (at, settled)
            })
            .collect()
    };
    let cells = interruptible(py, threads, compute)?;
    let settled: Vec<Option<&Settled>> = cells.iter().map(|(_, c)| c.as_ref().ok()).collect();
    let (attractors, of_cell) = basins::classify(&settled);
    let d = PyDict::new(py);
    let cells_frame = tables::basin_frame(keys, &names, &cells, &of_cell);
    d.set_item("cells", frame_columns(py, &cells_frame)?)?;
    d.set_item(
        "attractors",
        frame_columns(py, &tables::attractors_frame(&attractors, max_period))?,
    )?;
    Ok(d)
}

/// Add the steady-state functions to the module `m`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(orbit_find, m)?)?;
    m.add_function(wrap_pyfunction!(bifurcate_run, m)?)?;
    m.add_function(wrap_pyfunction!(continue_run, m)?)?;
    m.add_function(wrap_pyfunction!(basins_run, m)?)?;
    Ok(())
}
