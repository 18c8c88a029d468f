//! `vibrobot._core`: the Python extension module behind the `vibrobot` package.
//!
//! Thin on purpose: a model's name and keyword arguments become [`Params`] through
//! [`Params::of`] and [`Params::set`] (whose errors name the key and the robot), runs go to
//! [`vibrobot_core::run()`], sweep points to it too, searches to
//! [`vibrobot_core::study::optimize::search`] over an
//! [`vibrobot_core::study::optimize::Problem`] and speed maps to
//! [`vibrobot_core::study::control::SpeedMap::control`], the steady-state analysis to
//! [`vibrobot_core::steady`] (the `steady` module), and the results come back as plain Python
//! objects: dicts of measurements and columns of native-endian `float64` bytes that the
//! pure-Python layer (`python/vibrobot/__init__.py`) wraps in numpy arrays and pandas
//! DataFrames without a copy per element. The GIL is released while the core computes.
//!
//! Errors: bad input raises `vibrobot.ParameterError` (a `ValueError`) whose `field`
//! attribute names the parameter or option; a run that cannot finish (Zeno behaviour, step-size
//! underflow, step limit) raises `vibrobot.SimulationError` (a `RuntimeError`).

mod interrupt;
mod steady;

use interrupt::{interruptible, stopped, StopFlag, Watch};
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};
use rayon::prelude::*;
use vibrobot_core::error::FrontEnd;
use vibrobot_core::report::{
    control_report, optimize_report, run_report, Field, MapSource, Report,
};
use vibrobot_core::robot::ColumnKind;
use vibrobot_core::robots;
use vibrobot_core::run::measure::MEASUREMENTS;
use vibrobot_core::run::schedule::{Change, Schedule, Stage};
use vibrobot_core::run::{MethodError, MethodOption, METHODS};
use vibrobot_core::study::control::{self, ControlError, Grid, MapPoint, Prefer, SpeedMap};
use vibrobot_core::study::optimize::{
    self, Constraint, Objective, OptimizeError, Problem, Range, Sense, Settings,
};
use vibrobot_core::study::sweep::{
    check_steady_periods, panic_status, status, status_spelled, Axis, Grid as SweepGrid,
    SweepError, MAX_POINTS,
};
use vibrobot_core::{
    run, simulate_with_stats, Method, ParamError, Params, RunOptions, RunRequest, SimError,
    Summary, Value,
};

create_exception!(
    vibrobot._core,
    ParameterError,
    PyValueError,
    "A parameter or option that cannot be used; `field` names it."
);
create_exception!(
    vibrobot._core,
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

/// A [`ParamError`] as a `ParameterError` on its key or option, spelled for Python
/// (`steady_periods`, not the command line's `steady-periods`).
fn from_param_error(py: Python<'_>, e: &ParamError) -> PyErr {
    param_error(py, &e.field(), e.message(FrontEnd::Python))
}

fn from_sim_error(py: Python<'_>, e: &SimError) -> PyErr {
    match e {
        SimError::Param(p) => from_param_error(py, p),
        other => SimulationError::new_err(other.to_string()),
    }
}

/// The robot `model`'s defaults (an unknown name raises `ParameterError` on `model`).
fn robot_params(py: Python<'_>, model: &str) -> PyResult<Params> {
    Params::of(model).map_err(|e| from_param_error(py, &e))
}

/// The robot `model`'s defaults with `values` set, key by key (unknown keys and values outside
/// a parameter's domain raise `ParameterError` naming the key).
fn params_from(py: Python<'_>, model: &str, values: &[(String, f64)]) -> PyResult<Params> {
    let mut p = robot_params(py, model)?;
    for (key, v) in values {
        p.set(key, *v).map_err(|e| from_param_error(py, &e))?;
    }
    Ok(p)
}

/// One parameter as it crosses: key, meaning, default, unit, allowed values, group.
type ParamSpecTuple = (
    &'static str,
    &'static str,
    f64,
    &'static str,
    &'static str,
    &'static str,
);

/// Every parameter of the robot `model`, in its table's order.
#[pyfunction]
#[pyo3(signature = (model="paper"))]
fn param_specs(py: Python<'_>, model: &str) -> PyResult<Vec<ParamSpecTuple>> {
    Ok(robot_params(py, model)?
        .table()
        .iter()
        .map(|s| {
            let domain = s.domain.describe();
            (s.key, s.meaning, s.default, s.unit, domain, s.group.title())
        })
        .collect())
}

/// The robots of the library: `(name, summary)`, the default first.
#[pyfunction]
fn models() -> Vec<(&'static str, &'static str)> {
    robots::all().map(|r| (r.name(), r.summary())).collect()
}

/// Every measurement of a run: `(name, meaning, unit)`, in the order of `simulate --json`.
#[pyfunction]
fn measurement_specs() -> Vec<(&'static str, &'static str, &'static str)> {
    MEASUREMENTS
        .iter()
        .map(|m| (m.name, m.meaning, m.unit))
        .collect()
}

/// The names of the integration methods.
#[pyfunction]
fn methods() -> Vec<&'static str> {
    METHODS.to_vec()
}

/// Check one parameter's value for the robot `model`; returns it, or raises `ParameterError`
/// naming the key.
#[pyfunction]
fn check_param(py: Python<'_>, model: &str, key: &str, value: f64) -> PyResult<f64> {
    robot_params(py, model)?
        .set(key, value)
        .map_err(|e| from_param_error(py, &e))?;
    Ok(value)
}

/// A report of the core ([`vibrobot_core::report`]) as Python objects: an object as a dict,
/// a list as a list, numbers, counts, text, flags and `None` as themselves.
fn field_object<'py>(py: Python<'py>, field: &Field) -> PyResult<Bound<'py, PyAny>> {
    Ok(match field {
        Field::Null => py.None().into_bound(py),
        Field::Bool(b) => b.into_pyobject(py)?.to_owned().into_any(),
        Field::Real(x) => x.into_pyobject(py)?.into_any(),
        Field::Count(n) => n.into_pyobject(py)?.into_any(),
        Field::Text(t) => t.into_pyobject(py)?.into_any(),
        Field::List(items) => {
            let list = PyList::empty(py);
            for item in items {
                list.append(field_object(py, item)?)?;
            }
            list.into_any()
        }
        Field::Object(r) => report_dict(py, r)?.into_any(),
    })
}

/// A report as a dict, its fields in order.
fn report_dict<'py>(py: Python<'py>, report: &Report) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, field) in &report.0 {
        d.set_item(name, field_object(py, field)?)?;
    }
    Ok(d)
}

fn f64_bytes<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyBytes> {
    let bytes: Vec<u8> = v.iter().flat_map(|x| x.to_ne_bytes()).collect();
    PyBytes::new(py, &bytes)
}

/// The recorded trajectory: the names of its real columns (`t` first, then the robot's, as
/// in `trajectory.csv`), each as float64 bytes, the mode codes and the event flags as bytes
/// of 0/1.
type Trajectory<'py> = (
    Vec<&'static str>,
    Vec<Bound<'py, PyBytes>>,
    Vec<String>,
    Bound<'py, PyBytes>,
);

/// One stage of a drive schedule as it crosses from Python: `(until, F, omega, ramp)`.
type StageTuple = (f64, Option<f64>, Option<f64>, bool);

/// The schedule of `stages`, or a `ParameterError` on `schedule` saying which stage is wrong.
fn schedule_from(py: Python<'_>, stages: Vec<StageTuple>) -> PyResult<Schedule> {
    let stages = stages
        .into_iter()
        .map(|(until, force, omega, ramp)| Stage {
            until,
            force,
            omega,
            change: if ramp { Change::Ramp } else { Change::Hold },
        })
        .collect();
    Schedule::new(stages).map_err(|e| param_error(py, "schedule", e.to_string()))
}

/// One run. Returns `(measurements and statistics, trajectory or None)`.
#[pyfunction]
#[pyo3(signature = (model, params, method, rtol, dt, max_steps, steady_periods, record, spacing, schedule=None))]
#[allow(clippy::too_many_arguments)]
fn simulate_run<'py>(
    py: Python<'py>,
    model: &str,
    params: Vec<(String, f64)>,
    method: &str,
    rtol: Option<f64>,
    dt: Option<f64>,
    max_steps: Option<u64>,
    steady_periods: Option<u32>,
    record: bool,
    spacing: Option<f64>,
    schedule: Option<Vec<StageTuple>>,
) -> PyResult<(Bound<'py, PyDict>, Option<Trajectory<'py>>)> {
    let p = params_from(py, model, &params)?;
    let schedule = schedule.map(|s| schedule_from(py, s)).transpose()?;
    let method_value = Method::from_name(method, rtol, dt, max_steps).map_err(|e| {
        let (field, message) = match e {
            MethodError::Unused { option, value, .. } => match option {
                MethodOption::Dt => ("dt", format!("option `dt` = {value} is not allowed with method={method:?}: it sets the step of method=\"timestep\"")),
                MethodOption::Rtol => ("rtol", format!("option `rtol` = {value} is not allowed with method=\"timestep\" (use dt)")),
                MethodOption::MaxSteps => ("max_steps", format!("option `max_steps` = {value} is not allowed with method=\"timestep\" (the step count is t_end/dt)")),
            },
            MethodError::Unknown { name } => ("method", format!("option `method` = {name:?} is not allowed: expected \"event\", \"adaptive\" or \"timestep\"")),
        };
        param_error(py, field, message)
    })?;
    let options = RunOptions {
        method: method_value,
        steady_periods,
    };
    if let (false, Some(given)) = (record, spacing) {
        return Err(param_error(
            py,
            "spacing",
            format!("option `spacing` = {given} is not allowed with record=False: it sets the recording's sample spacing"),
        ));
    }
    let mut request = RunRequest {
        schedule: schedule.as_ref(),
        ..RunRequest::new(p, options)
    };
    // As `vibrobot simulate --out`: 200 samples per period of the fastest drive, at least
    // 2000 in all.
    if record {
        request.record = Some(spacing.unwrap_or_else(|| request.default_spacing()));
    }
    // Ctrl-C stops the run (the watch takes the GIL back now and then for the signal handlers).
    let mut watch = Watch::new(py);
    let outcome = py.detach(|| run(&request, Some(&mut watch)));
    watch.result()?;
    let out = outcome.map_err(|e| from_sim_error(py, &e))?;
    let d = report_dict(py, &run_report(&out.summary, &out.stats, method))?;
    let trajectory = out.trajectory.map(|tr| {
        let mut names = Vec::new();
        let mut columns = Vec::new();
        for c in tr.columns {
            if matches!(c.kind, ColumnKind::Time | ColumnKind::Value) {
                names.push(c.name);
                columns.push(f64_bytes(py, tr.column(c.name).expect("a real column")));
            }
        }
        let modes = (0..tr.len()).map(|i| tr.mode(i).to_string()).collect();
        let events: Vec<u8> = tr.events.iter().map(|&e| u8::from(e)).collect();
        (names, columns, modes, PyBytes::new(py, &events))
    });
    Ok((d, trajectory))
}

/// The robot `model`'s trajectory columns: `(name, meaning, unit, kind)` with kind `time`,
/// `value`, `mode` or `event`, in the order of `trajectory.csv`.
#[pyfunction]
#[pyo3(signature = (model="paper"))]
fn trajectory_columns(
    py: Python<'_>,
    model: &str,
) -> PyResult<Vec<(&'static str, &'static str, &'static str, &'static str)>> {
    let robot = robot_params(py, model)?.robot();
    Ok(robot
        .columns()
        .iter()
        .map(|c| (c.name, c.meaning, c.unit, c.kind.name()))
        .collect())
}

/// `threads` as a worker count: 1 to [`vibrobot_core::study::MAX_THREADS`] (`None`: rayon's
/// global pool, one per core).
fn check_threads(py: Python<'_>, threads: Option<usize>) -> PyResult<()> {
    vibrobot_core::study::check_threads(threads)
        .map(|_| ())
        .map_err(|e| from_param_error(py, &e))
}

/// The outcome of one sweep point: its measurements, or the reason it has none.
fn evaluate_point(
    grid: &SweepGrid,
    base: &Params,
    options: &RunOptions,
    index: u64,
    stop: &interrupt::Stop,
) -> Result<Summary, String> {
    let p = grid.params(base, index).map_err(|e| e.to_string())?;
    // A panic inside a run becomes the point's status, as in `vibrobot sweep`.
    // A run stops at its next piece once Ctrl-C is pressed (its row is then dropped).
    let request = RunRequest::new(p, *options);
    let outcome = std::panic::catch_unwind(|| {
        run(&request, Some(&mut StopFlag(stop))).map(|out| out.summary)
    });
    match outcome {
        Ok(Ok(s)) => Ok(s),
        Ok(failed) => Err(status_spelled(&failed, FrontEnd::Python)),
        Err(payload) => Err(panic_status(payload.as_ref())),
    }
}

/// A [`SweepError`] as a `ParameterError` on its key (or `grid`), spelled for Python.
fn from_sweep_error(py: Python<'_>, e: &SweepError) -> PyErr {
    param_error(py, &e.field(), e.message(FrontEnd::Python))
}

/// The core's grid of `axes` (`(key, values)`, first axis slowest) for the robot `model`'s
/// parameters `base`, with at most `limit` points; a bad one raises `ParameterError` on its
/// key (or `grid`).
fn sweep_grid(
    py: Python<'_>,
    base: &Params,
    axes: Vec<(String, Vec<f64>)>,
    limit: u64,
) -> PyResult<SweepGrid> {
    let axes = axes
        .into_iter()
        .map(|(key, values)| Axis::explicit(base, &key, values))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| from_sweep_error(py, &e))?;
    SweepGrid::new(axes, limit).map_err(|e| from_sweep_error(py, &e))
}

/// The number of points of the grid `axes` for the robot `model`, checked as a sweep checks
/// it (every value in its parameter's domain), without the limit on points.
#[pyfunction]
fn grid_size(py: Python<'_>, model: &str, axes: Vec<(String, Vec<f64>)>) -> PyResult<u64> {
    let base = robot_params(py, model)?;
    Ok(sweep_grid(py, &base, axes, u64::MAX)?.len())
}

/// The columns of a sweep table.
type SweepColumns<'py> = (Vec<String>, Vec<Bound<'py, PyBytes>>, Vec<String>);

/// Sweep the full factorial of `axes` (`(key, values)`, first axis slowest) over `base`.
/// Evaluates the points `indices` (default: all, in order) on `threads` worker threads
/// (default: rayon's global pool, one per core) with the GIL released. Returns
/// `(column names, one float64 column per grid key and measurement in column order, with NaN
/// where a point failed, status column)`; rows are in the order of `indices`.
#[pyfunction]
#[pyo3(signature = (model, axes, base, steady_periods=None, threads=None, indices=None, force=false))]
#[allow(clippy::too_many_arguments)]
fn sweep_points<'py>(
    py: Python<'py>,
    model: &str,
    axes: Vec<(String, Vec<f64>)>,
    base: Vec<(String, f64)>,
    steady_periods: Option<u32>,
    threads: Option<usize>,
    indices: Option<Vec<u64>>,
    force: bool,
) -> PyResult<SweepColumns<'py>> {
    let base = params_from(py, model, &base)?;
    let limit = if force { u64::MAX } else { MAX_POINTS };
    let grid = sweep_grid(py, &base, axes, limit)?;
    let total = grid.len();
    check_steady_periods(steady_periods).map_err(|e| from_param_error(py, &e))?;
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
    check_threads(py, threads)?;
    let options = RunOptions {
        steady_periods,
        ..RunOptions::default()
    };
    let run = |stop: &interrupt::Stop| -> Vec<Result<Summary, String>> {
        indices
            .par_iter()
            .map(|&i| {
                if stopped(stop) {
                    Err("interrupted".to_string())
                } else {
                    evaluate_point(&grid, &base, &options, i, stop)
                }
            })
            .collect()
    };
    let outcomes = interruptible(py, threads, run)?;

    let names = grid.column_names();
    let keys = grid.axes().len();
    let n_fields = names.len() - keys - 1;
    let mut columns: Vec<Vec<f64>> = vec![Vec::with_capacity(indices.len()); names.len() - 1];
    let mut statuses = Vec::with_capacity(indices.len());
    for (&i, outcome) in indices.iter().zip(&outcomes) {
        for (k, v) in grid.values(i).into_iter().enumerate() {
            columns[k].push(v);
        }
        match outcome {
            Ok(s) => {
                for (k, (_, v)) in s.fields().iter().enumerate() {
                    columns[keys + k].push(v.as_f64());
                }
                statuses.push(status(&Ok(*s)));
            }
            Err(msg) => {
                for k in 0..n_fields {
                    columns[keys + k].push(f64::NAN);
                }
                statuses.push(msg.clone());
            }
        }
    }
    let columns = columns.iter().map(|c| f64_bytes(py, c)).collect();
    Ok((names, columns, statuses))
}

/// The `KEY=LO:HI` ranges `specs`, parsed; a bad one is a `ParameterError` on `vary`.
fn ranges_from(py: Python<'_>, base: &Params, specs: &[String]) -> PyResult<Vec<Range>> {
    Range::parse_all(base, specs).map_err(|e| from_optimize_error(py, &e))
}

/// The keyword argument an [`OptimizeError`] is about.
fn optimize_field(e: &OptimizeError) -> &'static str {
    match e {
        OptimizeError::RangeSyntax { .. }
        | OptimizeError::EmptyRange { .. }
        | OptimizeError::RangeDomain { .. }
        | OptimizeError::RangeKey { .. }
        | OptimizeError::DuplicateRange { .. }
        | OptimizeError::NoRange => "vary",
        OptimizeError::UnknownQuantity { context, .. } if context.is_empty() => "objective",
        OptimizeError::NotOfRobot {
            constraint: None, ..
        } => "objective",
        OptimizeError::NotOfRobot { .. } => "constraints",
        OptimizeError::UnknownQuantity { .. }
        | OptimizeError::ConstraintSyntax { .. }
        | OptimizeError::ConstraintBound { .. } => "constraints",
        OptimizeError::Budget { .. }
        | OptimizeError::BudgetTooLarge { .. }
        | OptimizeError::Initial { .. } => "budget",
        // Not an input error (a stop before the first run): only ever after Ctrl-C, whose
        // exception is raised instead.
        OptimizeError::Interrupted => "budget",
    }
}

fn from_optimize_error(py: Python<'_>, e: &OptimizeError) -> PyErr {
    param_error(py, optimize_field(e), e.to_string())
}

/// Search the box `vary` (`KEY=LO:HI` ranges) over `base` for the best `objective` under
/// `constraints` (`KEY<=VALUE`, `KEY>=VALUE`), as `vibrobot optimize --json`, the batches
/// simulated on `threads` worker threads with the GIL released. Returns a dict: the best
/// point, its objective, sense, feasibility and violation, the measurements of the best point
/// (`None` where its run fails), each constraint's value there, the counts of simulations,
/// failures and Nelder–Mead runs, and the history (stages, then one float64 column each for
/// the varied parameters, the objective, the violation and the best feasible objective so far,
/// NaN before the first feasible point).
#[pyfunction]
#[pyo3(signature = (model, base, vary, objective, sense, constraints, budget, seed, steady_periods, threads))]
#[allow(clippy::too_many_arguments)]
fn optimize_run<'py>(
    py: Python<'py>,
    model: &str,
    base: Vec<(String, f64)>,
    vary: Vec<String>,
    objective: &str,
    sense: Option<&str>,
    constraints: Vec<String>,
    budget: usize,
    seed: u64,
    steady_periods: Option<u32>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let base = params_from(py, model, &base)?;
    let optimize_err = |e: OptimizeError| from_optimize_error(py, &e);
    let ranges = ranges_from(py, &base, &vary)?;
    let sense = match sense {
        None => None,
        Some(name) => Some(
            [Sense::Maximize, Sense::Minimize]
                .into_iter()
                .find(|s| s.name() == name)
                .ok_or_else(|| {
                    param_error(
                        py,
                        "sense",
                        format!("option `sense` = {name:?} is not allowed: expected \"maximize\" or \"minimize\""),
                    )
                })?,
        ),
    };
    let objective = Objective::parse(objective, sense).map_err(optimize_err)?;
    let constraints = constraints
        .iter()
        .map(|c| c.parse::<Constraint>())
        .collect::<Result<Vec<_>, _>>()
        .map_err(optimize_err)?;
    check_threads(py, threads)?;
    let options = RunOptions {
        steady_periods,
        ..RunOptions::default()
    };
    let problem =
        Problem::new(base, ranges, objective, constraints, options).map_err(optimize_err)?;
    if let Some((x, e)) = problem.invalid_corner() {
        let message = format!(
            "at the corner {} of the search box: {e}",
            problem.point_text(&x)
        );
        return Err(param_error(py, &e.field(), message));
    }
    let settings = Settings {
        budget,
        seed,
        ..Settings::default()
    };
    // Once Ctrl-C is pressed, batches come back short (the search ends) and the exception
    // is raised.
    let solve = |stop: &interrupt::Stop| {
        optimize::search(
            &problem.bounds(),
            problem.objective.sense,
            &settings,
            |xs| {
                optimize::stoppable_batch(
                    xs,
                    || stopped(stop),
                    |chunk| {
                        chunk
                            .par_iter()
                            .map(|x| (!stopped(stop)).then(|| problem.evaluate(x)))
                            .collect()
                    },
                )
            },
        )
    };
    let outcome = interruptible(py, threads, solve)?.map_err(optimize_err)?;
    let best = outcome.best();
    // The best point's measurements from running it again (runs are deterministic), with the
    // integrator's statistics, as `vibrobot optimize --json` reports them.
    let best_params = problem
        .params_at(&best.x)
        .map_err(|e| from_param_error(py, &e))?;
    let rerun = py.detach(|| simulate_with_stats(&best_params, &problem.options));
    if let Some(message) = rerun
        .as_ref()
        .err()
        .and_then(|e| problem.all_failed(&outcome, e, FrontEnd::Python))
        .or_else(|| problem.undefined_objective(&outcome))
    {
        return Err(SimulationError::new_err(message));
    }
    let rerun = rerun.ok();
    let rerun = rerun.as_ref().map(|(s, stats)| (s, stats));
    let d = report_dict(
        py,
        &optimize_report(&problem, &outcome, seed, &best_params, rerun),
    )?;
    let stages: Vec<String> = outcome.trials.iter().map(|t| t.phase.to_string()).collect();
    let mut columns: Vec<Bound<'py, PyBytes>> = (0..problem.ranges.len())
        .map(|k| {
            let xs: Vec<f64> = outcome.trials.iter().map(|t| t.x[k]).collect();
            f64_bytes(py, &xs)
        })
        .collect();
    let trials = &outcome.trials;
    columns.push(f64_bytes(
        py,
        &trials
            .iter()
            .map(|t| t.assessment.objective)
            .collect::<Vec<_>>(),
    ));
    columns.push(f64_bytes(
        py,
        &trials
            .iter()
            .map(|t| t.assessment.violation)
            .collect::<Vec<_>>(),
    ));
    let best_so_far: Vec<f64> = outcome
        .best_so_far()
        .iter()
        .map(|b| b.unwrap_or(f64::NAN))
        .collect();
    columns.push(f64_bytes(py, &best_so_far));
    d.set_item("history", (stages, columns))?;
    Ok(d)
}

/// A [`ControlError`] as the exception `vibrobot.control` raises: bad input and a target out
/// of the map's reach are a `ParameterError` naming the keyword; a target that no verified run
/// reaches, or a failed verifying run, a `SimulationError`.
fn from_control_error(py: Python<'_>, e: &ControlError) -> PyErr {
    let field = match e {
        ControlError::BadInput { name, .. } => name.to_string(),
        ControlError::OutOfReach { .. } => "target_speed".to_string(),
        ControlError::NotADrive { .. } | ControlError::RangeTwice { .. } => "vary".to_string(),
        // `points`; the grid's checks of an axis (`vary F`, `vary omega`) are those of the
        // ranges, which `Range::parse` has made already.
        ControlError::Grid(p) => match p.field() {
            f if f.starts_with("vary") => "vary".to_string(),
            f => f,
        },
        ControlError::LowestFrequency(p) => p.field(),
        ControlError::Sim(SimError::Param(p)) => p.field(),
        ControlError::NotAchieved { .. } | ControlError::EmptyMap | ControlError::Sim(_) => {
            return SimulationError::new_err(e.to_string())
        }
    };
    param_error(py, &field, e.message(FrontEnd::Python))
}

/// The drive `(F, ω)` for the steady speed `target`, as `vibrobot control --json`: a speed map
/// of `points` per axis over the drive's `vary` ranges (`F=LO:HI`, `omega=LO:HI`; the CLI's
/// defaults for those not given) computed on `threads` worker threads with the GIL released,
/// inverted, and the chosen drive verified by simulation. Returns the fields of `--json` (no
/// cache: `map.cached` false, `map.cache_file` None) and the map itself as float64 columns
/// `F, omega, steady_speed, mean_power` (NaN where a run failed).
#[pyfunction]
#[pyo3(signature = (model, base, vary, points, target, prefer, tolerance, steady_periods, threads))]
#[allow(clippy::too_many_arguments)]
fn control_run<'py>(
    py: Python<'py>,
    model: &str,
    base: Vec<(String, f64)>,
    vary: Vec<String>,
    points: usize,
    target: f64,
    prefer: &str,
    tolerance: f64,
    steady_periods: Option<u32>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let base = params_from(py, model, &base)?;
    let control_err = |e: ControlError| from_control_error(py, &e);
    let ranges = ranges_from(py, &base, &vary)?;
    let grid = Grid::of_ranges(&ranges, points).map_err(control_err)?;
    let prefer_value = [Prefer::MinForce, Prefer::MinPower]
        .into_iter()
        .find(|p| p.name() == prefer)
        .ok_or_else(|| {
            param_error(
                py,
                "prefer",
                format!("option `prefer` = {prefer:?} is not allowed: expected \"min-force\" or \"min-power\""),
            )
        })?;
    let options = RunOptions {
        steady_periods,
        ..RunOptions::default()
    };
    control::check_inputs(&base, &grid, &options, target, tolerance).map_err(control_err)?;
    check_threads(py, threads)?;
    // The map, then its inversion and the verifying runs, stopped by Ctrl-C.
    let compute = |stop: &interrupt::Stop| {
        let map = SpeedMap::compute_with(&base, grid, &options, |n, run| {
            (0..n)
                .into_par_iter()
                .map(|i| {
                    if stopped(stop) {
                        MapPoint::FAILED
                    } else {
                        run(i)
                    }
                })
                .collect()
        });
        // Stopped: no verifying runs on a map left unfinished (the signal's exception is
        // raised instead).
        let solution = (!stopped(stop)).then(|| {
            map.control(
                &base,
                &options,
                target,
                prefer_value,
                tolerance,
                control::TRIES,
            )
        });
        (map, solution)
    };
    let (map, solution) = interruptible(py, threads, compute)?;
    let solution = solution
        .expect("verified unless stopped, and a stop raises")
        .map_err(control_err)?;
    // Computed on every call: no cache.
    let source = MapSource {
        cached: false,
        file: None,
        simulations: map.grid.len(),
    };
    let d = report_dict(py, &control_report(&solution, &map, prefer_value, &source))?;
    let (fs, ws): (Vec<f64>, Vec<f64>) = (0..map.grid.len()).map(|i| map.grid.point(i)).unzip();
    let speeds: Vec<f64> = map.points.iter().map(|p| p.speed).collect();
    let powers: Vec<f64> = map.points.iter().map(|p| p.power).collect();
    d.set_item(
        "speed_map",
        [&fs, &ws, &speeds, &powers].map(|c| f64_bytes(py, c)),
    )?;
    Ok(d)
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
    m.add_function(wrap_pyfunction!(models, m)?)?;
    m.add_function(wrap_pyfunction!(measurement_specs, m)?)?;
    m.add_function(wrap_pyfunction!(methods, m)?)?;
    m.add_function(wrap_pyfunction!(trajectory_columns, m)?)?;
    m.add_function(wrap_pyfunction!(check_param, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_run, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_points, m)?)?;
    m.add_function(wrap_pyfunction!(grid_size, m)?)?;
    m.add_function(wrap_pyfunction!(count_fields, m)?)?;
    m.add_function(wrap_pyfunction!(optimize_run, m)?)?;
    m.add_function(wrap_pyfunction!(control_run, m)?)?;
    steady::register(m)?;
    Ok(())
}
