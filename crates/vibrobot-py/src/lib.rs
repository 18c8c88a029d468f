//! `vibrobot._core`: the Python extension module behind the `vibrobot` package.
//!
//! Thin on purpose: keyword arguments become [`Params`] through [`Params::set`] (whose errors
//! name the key), runs go to [`vibrobot_core::simulate_with_stats`], sweep points to
//! [`vibrobot_core::simulate`], searches to [`vibrobot_core::optimise::search`] over an
//! [`vibrobot_core::optimise::Problem`] and speed maps to
//! [`vibrobot_core::control::SpeedMap::control`], and the results come back as plain Python
//! objects: dicts of measurements and columns of native-endian `float64` bytes that the
//! pure-Python layer (`python/vibrobot/__init__.py`) wraps in numpy arrays and pandas
//! DataFrames without a copy per element. The GIL is released while the core computes.
//!
//! Errors: bad input raises `vibrobot.ParameterError` (a `ValueError`) whose `field`
//! attribute names the parameter or option; a run that cannot finish (Zeno behaviour, step-size
//! underflow, step limit) raises `vibrobot.SimulationError` (a `RuntimeError`).

mod interrupt;

use interrupt::{interruptible, stopped, StopFlag, Watch};
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use rayon::prelude::*;
use vibrobot_core::control::{self, ControlError, Grid, MapPoint, Prefer, SpeedMap};
use vibrobot_core::error::Num;
use vibrobot_core::integrate::{EventDriven, MoreauJean, RunStats};
use vibrobot_core::model::two_mass::{Mode, DIM, U, V2, W, X2};
use vibrobot_core::observe::Observer;
use vibrobot_core::optimise::{
    self, Constraint, Objective, OptimiseError, Problem, Range, Sense, Settings,
};
use vibrobot_core::params::{self, PARAMS};
use vibrobot_core::record::{check_spacing, default_spacing, Recorder};
use vibrobot_core::schedule::{shortest_period, simulate_schedule, Change, Schedule, Stage};
use vibrobot_core::sweep::{check_steady_periods, column_names, panic_status, status, MAX_POINTS};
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

/// The parameter key or keyword argument a [`ParamError`] is about.
fn param_field(e: &ParamError) -> String {
    match e {
        ParamError::UnknownKey { key } => key.clone(),
        ParamError::OutOfDomain { key, .. } | ParamError::Combination { key, .. } => {
            key.to_string()
        }
        // Options are spelled as on the command line (`steady-periods`); Python spells them
        // as keyword arguments.
        ParamError::BadOption { name, .. } => name.replace('-', "_"),
    }
}

fn from_param_error(py: Python<'_>, e: &ParamError) -> PyErr {
    let field = param_field(e);
    let message = match e {
        // The option as the keyword argument it is here (`steady_periods`, not the command
        // line's `steady-periods`).
        ParamError::BadOption {
            name,
            value,
            expected,
        } => format!(
            "option `{field}` = {} is not allowed: expected {}",
            Num(*value),
            expected.replace(&format!("--{name}"), &format!("{field}="))
        ),
        _ => e.to_string(),
    };
    param_error(py, &field, message)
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

/// A run's measurements with the integrator's `method`, `steps` and `rejected_steps`: the
/// object `vibrobot simulate --json` prints.
fn report<'py>(
    py: Python<'py>,
    s: &Summary,
    stats: &RunStats,
    method: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let d = measurements(py, s)?;
    d.set_item("method", method)?;
    d.set_item("steps", stats.steps)?;
    d.set_item("rejected_steps", stats.rejected)?;
    Ok(d)
}

fn f64_bytes<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyBytes> {
    let bytes: Vec<u8> = v.iter().flat_map(|x| x.to_ne_bytes()).collect();
    PyBytes::new(py, &bytes)
}

/// The recorded trajectory: `t, x1, v1, x2, v2` as float64 bytes, the mode codes
/// (`ground/body/stop`, as in `trajectory.csv`) and the event flags as bytes of 0/1.
type Trajectory<'py> = ([Bound<'py, PyBytes>; 5], Vec<String>, Bound<'py, PyBytes>);

/// One run of `p`, its drive following `schedule` where there is one (the core checks the
/// schedule against the run), reported to `observer`.
fn run_with<O: Observer<DIM, Mode>>(
    p: &Params,
    schedule: Option<&Schedule>,
    options: &RunOptions,
    observer: &mut O,
) -> Result<(Summary, RunStats), SimError> {
    match schedule {
        Some(s) => simulate_schedule(p, s, options, observer),
        None => simulate_with_stats(p, options, observer),
    }
}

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
#[pyo3(signature = (params, method, rtol, dt, max_steps, steady_periods, record, spacing, schedule=None))]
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
    schedule: Option<Vec<StageTuple>>,
) -> PyResult<(Bound<'py, PyDict>, Option<Trajectory<'py>>)> {
    let p = params_from(py, &params)?;
    let schedule = schedule.map(|s| schedule_from(py, s)).transpose()?;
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
    // As `vibrobot simulate --out`: 200 samples per period of the fastest drive, at least
    // 2000 in all.
    let given_spacing = spacing;
    let spacing = spacing.unwrap_or_else(|| {
        let period = schedule
            .as_ref()
            .map_or(p.period(), |s| shortest_period(&s.spans(&p)));
        default_spacing(period, p.t_end)
    });
    if let (false, Some(given)) = (record, given_spacing) {
        return bad(
            "spacing",
            &format!("option `spacing` = {given} is not allowed with record=False: it sets the recording's sample spacing"),
        );
    }
    if record {
        check_spacing(spacing, p.t_end).map_err(|e| from_param_error(py, &e))?;
    }
    let schedule = schedule.as_ref();
    // Ctrl-C stops the run (the watch takes the GIL back now and then for the signal handlers).
    let mut watch = Watch::new(py);
    let outcome = py.detach(|| {
        if record {
            let mut recorder = Recorder::<DIM, Mode>::new(spacing);
            run_with(&p, schedule, &options, &mut (&mut watch, &mut recorder))
                .map(|r| (r, Some(recorder.rows)))
        } else {
            run_with(&p, schedule, &options, &mut watch).map(|r| (r, None))
        }
    });
    watch.result()?;
    let ((summary, stats), rows) = outcome.map_err(|e| from_sim_error(py, &e))?;
    let d = report(py, &summary, &stats, method)?;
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

/// The most worker threads a call may ask for, as `vibrobot sweep --threads`.
const MAX_THREADS: usize = 1024;

/// `threads` as a worker count: 1 to [`MAX_THREADS`] (`None`: rayon's global pool, one per
/// core).
fn check_threads(py: Python<'_>, threads: Option<usize>) -> PyResult<()> {
    match threads {
        Some(n) if n == 0 || n > MAX_THREADS => Err(param_error(
            py,
            "threads",
            format!(
                "option `threads` = {n} is not allowed: expected 1 to {MAX_THREADS} worker threads"
            ),
        )),
        _ => Ok(()),
    }
}

/// The outcome of one sweep point: its measurements, or the reason it has none.
fn evaluate_point(
    axes: &[(&'static str, Vec<f64>)],
    base: &Params,
    options: &RunOptions,
    index: u64,
    stop: &interrupt::Stop,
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
    // A run stops at its next piece once Ctrl-C is pressed (its row is then dropped).
    match std::panic::catch_unwind(|| simulate(&p, options, &mut StopFlag(stop))) {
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
#[pyo3(signature = (axes, base, steady_periods=None, threads=None, indices=None, force=false))]
fn sweep_points<'py>(
    py: Python<'py>,
    axes: Vec<(String, Vec<f64>)>,
    base: Vec<(String, f64)>,
    steady_periods: Option<u32>,
    threads: Option<usize>,
    indices: Option<Vec<u64>>,
    force: bool,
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
    if total > MAX_POINTS && !force {
        return Err(param_error(
            py,
            "grid",
            format!("the grid has {total} points, more than {MAX_POINTS} (its table would take gigabytes); pass force=True to run it anyway"),
        ));
    }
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
                    evaluate_point(&checked, &base, &options, i, stop)
                }
            })
            .collect()
    };
    let outcomes = interruptible(py, threads, run)?;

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

/// The `KEY=LO:HI` ranges `specs`, parsed; a bad one is a `ParameterError` on `vary`.
fn ranges_from(py: Python<'_>, specs: &[String]) -> PyResult<Vec<Range>> {
    Range::parse_all(specs).map_err(|e| from_optimise_error(py, &e))
}

/// The keyword argument an [`OptimiseError`] is about.
fn optimise_field(e: &OptimiseError) -> &'static str {
    match e {
        OptimiseError::RangeSyntax { .. }
        | OptimiseError::EmptyRange { .. }
        | OptimiseError::RangeDomain { .. }
        | OptimiseError::RangeKey { .. }
        | OptimiseError::DuplicateRange { .. }
        | OptimiseError::NoRange => "vary",
        OptimiseError::UnknownQuantity { context, .. } if context.is_empty() => "objective",
        OptimiseError::UnknownQuantity { .. }
        | OptimiseError::ConstraintSyntax { .. }
        | OptimiseError::ConstraintBound { .. } => "constraints",
        OptimiseError::Budget { .. }
        | OptimiseError::BudgetTooLarge { .. }
        | OptimiseError::Initial { .. } => "budget",
        // Not an input error (a stop before the first run): only ever after Ctrl-C, whose
        // exception is raised instead.
        OptimiseError::Interrupted => "budget",
    }
}

fn from_optimise_error(py: Python<'_>, e: &OptimiseError) -> PyErr {
    param_error(py, optimise_field(e), e.to_string())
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
#[pyo3(signature = (base, vary, objective, sense, constraints, budget, seed, steady_periods, threads))]
#[allow(clippy::too_many_arguments)]
fn optimize_run<'py>(
    py: Python<'py>,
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
    let base = params_from(py, &base)?;
    let optimise_err = |e: OptimiseError| from_optimise_error(py, &e);
    let ranges = ranges_from(py, &vary)?;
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
    let objective = Objective::parse(objective, sense).map_err(optimise_err)?;
    let constraints = constraints
        .iter()
        .map(|c| c.parse::<Constraint>())
        .collect::<Result<Vec<_>, _>>()
        .map_err(optimise_err)?;
    check_threads(py, threads)?;
    let options = RunOptions {
        steady_periods,
        ..RunOptions::default()
    };
    let problem =
        Problem::new(base, ranges, objective, constraints, options).map_err(optimise_err)?;
    if let Some((x, e)) = problem.invalid_corner() {
        let message = format!(
            "at the corner {} of the search box: {e}",
            problem.point_text(&x)
        );
        return Err(param_error(py, &param_field(&e), message));
    }
    let settings = Settings {
        budget,
        seed,
        ..Settings::default()
    };
    // Once Ctrl-C is pressed, batches come back short (the search ends) and the exception
    // is raised.
    let solve = |stop: &interrupt::Stop| {
        optimise::search(
            &problem.bounds(),
            problem.objective.sense,
            &settings,
            |xs| {
                optimise::stoppable_batch(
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
    let outcome = interruptible(py, threads, solve)?.map_err(optimise_err)?;
    let best = outcome.best();
    // The best point's measurements from running it again (runs are deterministic), with the
    // integrator's statistics, as `vibrobot optimize --json` reports them.
    let best_params = problem
        .params_at(&best.x)
        .map_err(|e| from_param_error(py, &e))?;
    let rerun = py.detach(|| simulate_with_stats(&best_params, &problem.options, &mut ()));
    if let Some(message) = rerun
        .as_ref()
        .err()
        .and_then(|e| problem.all_failed(&outcome, e))
        .or_else(|| problem.undefined_objective(&outcome))
    {
        return Err(SimulationError::new_err(message));
    }
    let failed = outcome.failed();
    let d = PyDict::new(py);
    let point = PyDict::new(py);
    for (r, v) in problem.ranges.iter().zip(&best.x) {
        point.set_item(r.key, v)?;
    }
    d.set_item("best", point)?;
    d.set_item("objective", best.assessment.objective)?;
    d.set_item("objective_name", problem.objective.quantity.name())?;
    d.set_item("sense", problem.objective.sense.name())?;
    d.set_item("feasible", best.assessment.feasible())?;
    d.set_item("violation", best.assessment.violation)?;
    let summary = rerun.ok();
    match &summary {
        Some((s, stats)) => d.set_item("measurements", report(py, s, stats, "event")?)?,
        None => d.set_item("measurements", py.None())?,
    }
    let constraint_rows: Vec<(String, Option<f64>, bool)> = problem
        .constraints
        .iter()
        .map(|c| {
            let checked = summary.as_ref().map(|(s, _)| c.check(&best_params, s));
            (
                c.to_string(),
                checked.map(|(v, _)| v),
                checked.is_some_and(|(_, holds)| holds),
            )
        })
        .collect();
    d.set_item("constraints", constraint_rows)?;
    d.set_item("simulations", outcome.trials.len())?;
    d.set_item("failed_simulations", failed)?;
    d.set_item("local_runs", outcome.local_runs)?;
    d.set_item("seed", seed)?;
    let stages: Vec<String> = outcome.trials.iter().map(|t| t.stage.to_string()).collect();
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
        ControlError::BadInput { name, .. } => name.replace('-', "_"),
        ControlError::OutOfReach { .. } => "target_speed".to_string(),
        ControlError::NotADrive { .. } | ControlError::RangeTwice { .. } => "vary".to_string(),
        // `points`; the grid's checks of an axis (`vary F`, `vary omega`) are those of the
        // ranges, which `Range::parse` has made already.
        ControlError::Grid(p) => match param_field(p) {
            f if f.starts_with("vary") => "vary".to_string(),
            f => f,
        },
        ControlError::LowestFrequency(p) => param_field(p),
        ControlError::Sim(SimError::Param(p)) => param_field(p),
        ControlError::NotAchieved { .. } | ControlError::EmptyMap | ControlError::Sim(_) => {
            return SimulationError::new_err(e.to_string())
        }
    };
    param_error(py, &field, e.to_string())
}

/// The drive `(F, ω)` for the steady speed `target`, as `vibrobot control --json`: a speed map
/// of `points` per axis over the drive's `vary` ranges (`F=LO:HI`, `omega=LO:HI`; the CLI's
/// defaults for those not given) computed on `threads` worker threads with the GIL released,
/// inverted, and the chosen drive verified by simulation. Returns the fields of `--json` (no
/// cache: `map.cached` false, `map.cache_file` None) and the map itself as float64 columns
/// `F, omega, steady_speed, mean_power` (NaN where a run failed).
#[pyfunction]
#[pyo3(signature = (base, vary, points, target, prefer, tolerance, steady_periods, threads))]
#[allow(clippy::too_many_arguments)]
fn control_run<'py>(
    py: Python<'py>,
    base: Vec<(String, f64)>,
    vary: Vec<String>,
    points: usize,
    target: f64,
    prefer: &str,
    tolerance: f64,
    steady_periods: Option<u32>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let base = params_from(py, &base)?;
    let control_err = |e: ControlError| from_control_error(py, &e);
    let ranges = ranges_from(py, &vary)?;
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
    let (min, max) = map.range().expect("a solution comes from a map with runs");
    let d = PyDict::new(py);
    d.set_item("F", solution.force)?;
    d.set_item("omega", solution.omega)?;
    d.set_item("target_speed", solution.target)?;
    d.set_item("predicted_speed", solution.predicted_speed)?;
    d.set_item("achieved_speed", solution.achieved_speed)?;
    d.set_item("relative_error", solution.relative_error())?;
    d.set_item("mean_power", solution.power)?;
    d.set_item("prefer", prefer_value.name())?;
    d.set_item("verifying_simulations", solution.simulations)?;
    let m = PyDict::new(py);
    let axis = |a: &control::Axis| (a.lo, a.hi, a.points);
    m.set_item("F", axis(&map.grid.force))?;
    m.set_item("omega", axis(&map.grid.omega))?;
    m.set_item("reachable", (min, max))?;
    m.set_item("cached", false)?;
    m.set_item("cache_file", py.None())?;
    m.set_item("simulations", map.grid.len())?;
    d.set_item("map", m)?;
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
    m.add_function(wrap_pyfunction!(check_param, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_run, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_points, m)?)?;
    m.add_function(wrap_pyfunction!(count_fields, m)?)?;
    m.add_function(wrap_pyfunction!(optimize_run, m)?)?;
    m.add_function(wrap_pyfunction!(control_run, m)?)?;
    Ok(())
}
