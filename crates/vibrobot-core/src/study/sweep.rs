//! Parameter studies: grids over any parameter, one run per grid point.
//!
//! A [`Grid`] is the full factorial of one or more [`Axis`] (a parameter key with `count`
//! values from `start` to `stop`, both included). Points are numbered in row-major order: the
//! first axis varies slowest, the last fastest, as in nested loops. Every value is computed
//! from its index (`start + i·(stop − start)/(count − 1)`), never by accumulating a step, so a
//! point's parameters — and therefore its result — depend only on its index: not on the order
//! in which points are evaluated, the number of threads, or how the grid is split into
//! [`Shard`]s.
//!
//! This module knows nothing of threads, files or command lines; front ends evaluate points
//! with [`Grid::evaluate`] in whatever order and on whatever workers they like and store the
//! results by index.
//!
//! ```
//! use vibrobot_core::study::sweep::{Axis, Grid, MAX_POINTS};
//! use vibrobot_core::{Params, RunOptions};
//!
//! let grid = Grid::new(
//!     vec![Axis::parse(&Params::default(), "omega=10:60:6").unwrap(), Axis::parse(&Params::default(), "F=100:300:3").unwrap()],
//!     MAX_POINTS,
//! )
//! .unwrap();
//! assert_eq!(grid.len(), 18);
//! // Point 4 is (omega[1], F[1]) = (20, 200).
//! assert_eq!(grid.values(4), vec![20.0, 200.0]);
//! let base = Params::default().with_values(&[("t_end", 1.0)]).unwrap();
//! let summary = grid.evaluate(&base, &RunOptions::default(), 4).unwrap();
//! assert_eq!(summary.t_end, 1.0);
//! ```

use crate::error::{FrontEnd, Num, ParamError, SimError};
use crate::params::Domain;
use crate::report::Real;
use crate::robot::Params;
use crate::robots::simulate;
use crate::run::measure::{Summary, Value};
use crate::run::RunOptions;

/// A sweep's steady-speed window, `periods`: none given (each run's last half) or at least one
/// excitation period. Whether the periods fit a point's run is that run's own check; zero
/// fits none, so it is refused before any point runs.
pub fn check_steady_periods(periods: Option<u32>) -> Result<(), ParamError> {
    match periods {
        Some(0) => Err(ParamError::BadOption {
            name: "steady_periods",
            value: 0.0,
            expected:
                "at least 1 whole excitation period, or none given (the last half of each run)"
                    .to_string(),
        }),
        _ => Ok(()),
    }
}

/// Largest grid run without an explicit override (`--force` on the command line).
pub const MAX_POINTS: u64 = 10_000_000;

/// The `status` of a point whose run finished.
pub const STATUS_OK: &str = "ok";

/// A grid or shard that cannot be used. Every message names the option to fix, as the front
/// end spells it ([`SweepError::message`]).
#[derive(Debug, Clone, PartialEq)]
pub enum SweepError {
    /// Not of the form `KEY=START:STOP:COUNT`.
    BadSpec {
        /// The argument as given.
        spec: String,
    },
    /// The key is not a parameter.
    UnknownKey {
        /// The argument as given.
        spec: String,
        /// Names the key and the robot, with the robot's keys.
        source: ParamError,
    },
    /// START or STOP is not a number.
    NotNumber {
        /// The argument as given.
        spec: String,
        /// `START` or `STOP`.
        part: &'static str,
        /// The text that did not parse.
        text: String,
    },
    /// START or STOP is NaN or infinite.
    NonFinite {
        /// The argument as given.
        spec: String,
        /// `START` or `STOP`.
        part: &'static str,
        /// The value.
        value: f64,
    },
    /// COUNT is not a whole number of at least 1.
    BadCount {
        /// The argument as given.
        spec: String,
        /// COUNT as given.
        text: String,
    },
    /// START equals STOP but COUNT asks for several (identical) points.
    EmptyRange {
        /// The argument as given.
        spec: String,
        /// COUNT.
        count: u64,
    },
    /// A grid end lies outside the parameter's domain.
    OutOfDomain {
        /// The argument as given.
        spec: String,
        /// Names the key, the value and what is allowed.
        source: ParamError,
    },
    /// The same key on two axes.
    DuplicateKey {
        /// The key.
        key: &'static str,
    },
    /// No axis at all.
    NoAxes,
    /// An axis of listed values with none.
    NoValues {
        /// The key.
        key: &'static str,
    },
    /// More points than the limit.
    TooManyPoints {
        /// The axis counts, `100 x 100`.
        shape: String,
        /// The number of points (`more than 2^64` on overflow).
        points: String,
        /// The limit.
        limit: u64,
    },
    /// Not of the form `I/N`.
    BadShard {
        /// The argument as given.
        spec: String,
    },
    /// The shard index is not below the shard count.
    ShardIndex {
        /// I.
        index: u64,
        /// N.
        count: u64,
    },
}

impl SweepError {
    /// The message, with the options spelled as `front` spells them: `--grid omega=…` and
    /// `--force` on the command line; in Python, where a grid is a dict of values, the key
    /// and `force=True`.
    pub fn message(&self, front: FrontEnd) -> String {
        let cli = front == FrontEnd::Cli;
        // An axis as the command line gives it, or as the browser app's map fields make it.
        let axis = |spec: &str| {
            if front == FrontEnd::Web {
                format!("the map's axis `{spec}`")
            } else {
                format!("`--grid {spec}`")
            }
        };
        match self {
            SweepError::BadSpec { spec } => format!(
                "{} must have the form KEY=START:STOP:COUNT (for example `omega=10:60:51`)",
                axis(spec)
            ),
            SweepError::UnknownKey { spec, source } | SweepError::OutOfDomain { spec, source } => {
                if cli {
                    format!("{}: {source}", axis(spec))
                } else {
                    source.message(front)
                }
            }
            SweepError::NotNumber { spec, part, text } => {
                format!("{}: {part} `{text}` is not a number", axis(spec))
            }
            SweepError::NonFinite { spec, part, value } => format!(
                "{}: {part} = {value} is not allowed: grid ends must be finite numbers",
                axis(spec)
            ),
            SweepError::BadCount { spec, text }
                if text.bytes().all(|b| b.is_ascii_digit()) && !text.trim_start_matches('0').is_empty() =>
            {
                format!(
                    "{}: COUNT `{text}` is more than a sweep can number (at most {})",
                    axis(spec),
                    u64::MAX
                )
            }
            SweepError::BadCount { spec, text } => {
                format!("{}: COUNT `{text}` must be a whole number >= 1", axis(spec))
            }
            SweepError::EmptyRange { spec, count } => format!(
                "{}: START equals STOP, so the {count} points would all be the same; use COUNT 1{}",
                axis(spec),
                if cli { " (or `--set`)" } else { "" }
            ),
            SweepError::DuplicateKey { key } if cli => {
                format!("`--grid {key}=...` is given twice; each parameter can have one axis")
            }
            SweepError::DuplicateKey { key } => format!("grid key `{key}` is given twice"),
            SweepError::NoAxes if cli => {
                "a sweep needs at least one `--grid KEY=START:STOP:COUNT`".to_string()
            }
            SweepError::NoAxes => "a sweep needs at least one grid key".to_string(),
            SweepError::NoValues { key } => format!("grid key `{key}` has no values"),
            // Past the most a sweep can number, no option helps.
            SweepError::TooManyPoints { shape, points, limit } if *limit == u64::MAX => {
                format!("the grid ({shape}) has {points} points, more than a sweep can number")
            }
            SweepError::TooManyPoints {
                shape,
                points,
                limit,
            } => format!(
                "the grid ({shape}) has {points} points, more than {limit}; pass {} to run it anyway",
                if cli { "`--force`" } else { "force=True" }
            ),
            SweepError::BadShard { spec } => format!(
                "`--shard {spec}` must have the form I/N with whole numbers, 0 <= I < N (for example `--shard 0/4`)"
            ),
            SweepError::ShardIndex { index, count } => format!(
                "`--shard {index}/{count}`: the shard index must be below N = {count} (shards are numbered from 0 to N-1)"
            ),
        }
    }

    /// The option or parameter at fault, as `front` names it: the key of an axis, else
    /// `grid` (`shard` for a shard).
    pub fn field(&self) -> String {
        match self {
            SweepError::UnknownKey { source, .. } | SweepError::OutOfDomain { source, .. } => {
                source.field()
            }
            SweepError::DuplicateKey { key } | SweepError::NoValues { key } => key.to_string(),
            SweepError::BadShard { .. } | SweepError::ShardIndex { .. } => "shard".to_string(),
            _ => "grid".to_string(),
        }
    }
}

impl std::fmt::Display for SweepError {
    /// The command line's message ([`SweepError::message`]).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message(FrontEnd::Cli))
    }
}

impl std::error::Error for SweepError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            SweepError::UnknownKey { source, .. } | SweepError::OutOfDomain { source, .. } => {
                Some(source)
            }
            _ => None,
        }
    }
}

/// One axis of a grid: the values of parameter `key`, evenly spaced or listed.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// Parameter key (one of the robot's, [`Params::table`]).
    pub key: &'static str,
    spacing: Spacing,
}

/// The values of an [`Axis`].
#[derive(Clone, Debug, PartialEq)]
pub enum Spacing {
    /// `count` values from `start` to `stop`, both included ([`evenly_spaced`];
    /// `start > stop` gives a descending axis).
    Even {
        /// First value.
        start: f64,
        /// Last value.
        stop: f64,
        /// Number of values, at least 1 (with 1, the axis holds `start` only).
        count: u64,
    },
    /// The values given, in their order (at least one).
    Values(Vec<f64>),
}

impl Axis {
    /// An axis over a parameter of `base`'s robot, checked: known key, finite ends inside the
    /// parameter's domain, `count >= 1`, distinct ends when `count > 1`.
    pub fn new(
        base: &Params,
        key: &str,
        start: f64,
        stop: f64,
        count: u64,
    ) -> Result<Axis, SweepError> {
        let spec = format!("{key}={start}:{stop}:{count}");
        Self::checked(base, &spec, key, start, stop, count)
    }

    /// Parse `KEY=START:STOP:COUNT` (the `--grid` argument) over a parameter of `base`'s robot.
    pub fn parse(base: &Params, spec: &str) -> Result<Axis, SweepError> {
        let bad = || SweepError::BadSpec {
            spec: spec.to_string(),
        };
        let (key, range) = spec.split_once('=').ok_or_else(bad)?;
        let parts: Vec<&str> = range.split(':').map(str::trim).collect();
        let [start, stop, count] = parts[..] else {
            return Err(bad());
        };
        let key = key.trim();
        if key.is_empty() {
            return Err(bad());
        }
        if base.spec(key).is_none() {
            return Err(SweepError::UnknownKey {
                spec: spec.to_string(),
                source: base.unknown(key),
            });
        }
        let number = |part: &'static str, text: &str| {
            text.parse::<f64>().map_err(|_| SweepError::NotNumber {
                spec: spec.to_string(),
                part,
                text: text.to_string(),
            })
        };
        let (start, stop) = (number("START", start)?, number("STOP", stop)?);
        let count = count
            .parse::<u64>()
            .ok()
            .filter(|&n| n >= 1)
            .ok_or_else(|| SweepError::BadCount {
                spec: spec.to_string(),
                text: count.to_string(),
            })?;
        Self::checked(base, spec, key, start, stop, count)
    }

    fn checked(
        base: &Params,
        spec: &str,
        key: &str,
        start: f64,
        stop: f64,
        count: u64,
    ) -> Result<Axis, SweepError> {
        let (_, param) = base.spec(key).ok_or_else(|| SweepError::UnknownKey {
            spec: spec.to_string(),
            source: base.unknown(key),
        })?;
        // An axis whose ends are each allowed but whose values together are not, on STOP.
        let refuse = |expected: String| SweepError::OutOfDomain {
            spec: spec.to_string(),
            source: ParamError::Combination {
                key: param.key,
                value: stop,
                expected,
            },
        };
        for (part, value) in [("START", start), ("STOP", stop)] {
            if !value.is_finite() {
                return Err(SweepError::NonFinite {
                    spec: spec.to_string(),
                    part,
                    value,
                });
            }
        }
        if count == 0 {
            return Err(SweepError::BadCount {
                spec: spec.to_string(),
                text: "0".to_string(),
            });
        }
        if count > 1 && start == stop {
            return Err(SweepError::EmptyRange {
                spec: spec.to_string(),
                count,
            });
        }
        // Every domain but a choice is an interval, so checking the ends checks every value
        // between them ([`evenly_spaced`] keeps each value between the ends)...
        let ends: &[f64] = if count == 1 { &[start] } else { &[start, stop] };
        check_values(base, spec, param.key, ends)?;
        // ...while a choice takes whole numbers only: `wave=1:2:3` ran `wave = 1.5`. More
        // values than choices put fractions between them (`wave=1:2:3900719925047410993`, its
        // first 434 values rounded to 1, had 1.5 in the middle); fewer are each checked.
        if let Domain::Choice {
            count: choices,
            names,
        } = param.domain
        {
            if count > u64::from(choices) {
                return Err(refuse(format!(
                    "COUNT at most {choices} for a choice ({names}); COUNT = {count} \
                     puts fractions between its values"
                )));
            }
            let values: Vec<f64> = (0..count)
                .map(|i| evenly_spaced(start, stop, count, i))
                .collect();
            check_values(base, spec, param.key, &values)?;
        }
        // And where the spacing is a finite number: `v1_0=-1e308:1e308:3` spaced its values by
        // `inf` and ran `x1_0 = inf`.
        if count > 1 && !(stop - start).is_finite() {
            return Err(refuse(format!(
                "STOP - START to be a finite number (START = {}): the values between them are \
                 spaced by a fraction of it",
                Num(start)
            )));
        }
        Ok(Axis {
            key: param.key,
            spacing: Spacing::Even { start, stop, count },
        })
    }

    /// An axis of listed values of a parameter of `base`'s robot, checked: a known key, at
    /// least one value, each inside the parameter's domain (Python's grids, which hold any
    /// values).
    pub fn explicit(base: &Params, key: &str, values: Vec<f64>) -> Result<Axis, SweepError> {
        let spec = format!("{key}=[...]");
        let (_, param) = base.spec(key).ok_or_else(|| SweepError::UnknownKey {
            spec: spec.clone(),
            source: base.unknown(key),
        })?;
        if values.is_empty() {
            return Err(SweepError::NoValues { key: param.key });
        }
        check_values(base, &spec, param.key, &values)?;
        Ok(Axis {
            key: param.key,
            spacing: Spacing::Values(values),
        })
    }

    /// The values' spacing.
    pub fn spacing(&self) -> &Spacing {
        &self.spacing
    }

    /// Number of values.
    pub fn len(&self) -> u64 {
        match &self.spacing {
            Spacing::Even { count, .. } => *count,
            Spacing::Values(v) => v.len() as u64,
        }
    }

    /// Whether the axis has no values (never, for a checked axis).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The first value.
    pub fn first(&self) -> f64 {
        self.value(0)
    }

    /// The last value.
    pub fn last(&self) -> f64 {
        self.value(self.len() - 1)
    }

    /// The `i`-th value: evenly spaced, `start + i·((stop − start)/(count − 1))` with the last
    /// `stop` exactly ([`evenly_spaced`]), or the `i`-th listed value.
    ///
    /// # Panics
    ///
    /// If `i >= len()`.
    pub fn value(&self, i: u64) -> f64 {
        assert!(i < self.len(), "axis `{}` has no value {i}", self.key);
        match &self.spacing {
            Spacing::Even { start, stop, count } => evenly_spaced(*start, *stop, *count, i),
            Spacing::Values(v) => v[i as usize],
        }
    }

    /// All values, in order.
    pub fn values(&self) -> impl Iterator<Item = f64> + '_ {
        (0..self.len()).map(|i| self.value(i))
    }
}

/// Value `i` of `count` evenly spaced values from `start` to `stop`, both included:
/// `start + i·((stop − start)/(count − 1))`, the last `stop` exactly (as `np.linspace`). The
/// one rule of every evenly spaced axis (sweeps, the speed map), so that the same range gives
/// the same runs everywhere.
pub fn evenly_spaced(start: f64, stop: f64, count: u64, i: u64) -> f64 {
    if i == 0 {
        start
    } else if i + 1 == count {
        stop
    } else {
        let v = start + i as f64 * ((stop - start) / (count - 1) as f64);
        // Where the spacing is below the values' resolution (COUNT past about 1/ε, 4.5e15),
        // rounding steps past an end (`omega=1e21:60:1.8e19` reached omega = 0): each value
        // stays between the ends, whose domain the axis checked.
        let (lo, hi) = if start <= stop {
            (start, stop)
        } else {
            (stop, start)
        };
        if v < lo {
            lo
        } else if v > hi {
            hi
        } else {
            v
        }
    }
}

/// Every value of `values` inside the domain of `key` (set into a copy of `base`); the error
/// names the axis `spec`.
fn check_values(base: &Params, spec: &str, key: &str, values: &[f64]) -> Result<(), SweepError> {
    let mut probe = *base;
    for &v in values {
        probe
            .set(key, v)
            .map_err(|source| SweepError::OutOfDomain {
                spec: spec.to_string(),
                source,
            })?;
    }
    Ok(())
}

impl std::fmt::Display for Axis {
    /// The `--grid` form, `KEY=START:STOP:COUNT`; listed values as `KEY=[v, …]`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.spacing {
            Spacing::Even { start, stop, count } => {
                write!(f, "{}={}:{}:{}", self.key, start, stop, count)
            }
            Spacing::Values(v) => {
                let listed: Vec<String> = v.iter().map(|x| x.to_string()).collect();
                write!(f, "{}=[{}]", self.key, listed.join(", "))
            }
        }
    }
}

/// The full factorial of several axes, points numbered row-major (last axis fastest).
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    axes: Vec<Axis>,
    len: u64,
}

impl Grid {
    /// A grid of `axes` (at least one, distinct keys) with at most `max_points` points
    /// (usually [`MAX_POINTS`]; `u64::MAX` lifts the limit).
    pub fn new(axes: Vec<Axis>, max_points: u64) -> Result<Grid, SweepError> {
        if axes.is_empty() {
            return Err(SweepError::NoAxes);
        }
        for (i, a) in axes.iter().enumerate() {
            if axes[..i].iter().any(|b| b.key == a.key) {
                return Err(SweepError::DuplicateKey { key: a.key });
            }
        }
        let len = axes
            .iter()
            .try_fold(1u64, |n, a| n.checked_mul(a.len()))
            .filter(|&n| n <= max_points);
        let Some(len) = len else {
            let exact = axes.iter().try_fold(1u64, |n, a| n.checked_mul(a.len()));
            return Err(SweepError::TooManyPoints {
                shape: axes
                    .iter()
                    .map(|a| a.len().to_string())
                    .collect::<Vec<_>>()
                    .join(" x "),
                points: exact.map_or("more than 2^64".to_string(), |n| n.to_string()),
                limit: max_points,
            });
        };
        Ok(Grid { axes, len })
    }

    /// The axes, slowest first.
    pub fn axes(&self) -> &[Axis] {
        &self.axes
    }

    /// Number of points.
    pub fn len(&self) -> u64 {
        self.len
    }

    /// Whether the grid has no points (never: every axis has at least one value).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Per-axis value indices of point `index`.
    ///
    /// # Panics
    ///
    /// If `index >= len()`.
    pub fn coordinates(&self, index: u64) -> Vec<u64> {
        assert!(index < self.len, "the grid has no point {index}");
        let mut rest = index;
        let mut c = vec![0; self.axes.len()];
        for (k, a) in self.axes.iter().enumerate().rev() {
            c[k] = rest % a.len();
            rest /= a.len();
        }
        c
    }

    /// Point index of per-axis value indices (the inverse of [`Grid::coordinates`]); `None`
    /// when a coordinate is out of range or the count of coordinates is wrong.
    pub fn index_of(&self, coordinates: &[u64]) -> Option<u64> {
        if coordinates.len() != self.axes.len() {
            return None;
        }
        let mut index = 0u64;
        for (a, &c) in self.axes.iter().zip(coordinates) {
            if c >= a.len() {
                return None;
            }
            index = index * a.len() + c;
        }
        Some(index)
    }

    /// Parameter values of point `index`, one per axis.
    pub fn values(&self, index: u64) -> Vec<f64> {
        self.coordinates(index)
            .iter()
            .zip(&self.axes)
            .map(|(&i, a)| a.value(i))
            .collect()
    }

    /// `base` with the axes' keys set to point `index`'s values.
    pub fn params(&self, base: &Params, index: u64) -> Result<Params, ParamError> {
        let mut p = *base;
        for (a, v) in self.axes.iter().zip(self.values(index)) {
            p.set(a.key, v)?;
        }
        Ok(p)
    }

    /// Simulate point `index`: exactly [`simulate`] with [`Grid::params`].
    pub fn evaluate(
        &self,
        base: &Params,
        options: &RunOptions,
        index: u64,
    ) -> Result<Summary, SimError> {
        let p = self.params(base, index)?;
        simulate(&p, options)
    }

    /// Column names of a sweep table: one per axis (the key; `grid_KEY` where the key is also
    /// a measurement's name, as `t_end` is), then every measurement of [`Summary::fields`],
    /// then `status`.
    pub fn column_names(&self) -> Vec<String> {
        column_names(self.axes.iter().map(|a| a.key))
    }
}

/// Column names of a sweep table over the grid keys `keys` (in axis order): each key (or
/// `grid_KEY` where the key is also a measurement's name, as `t_end` is), then every
/// measurement of [`Summary::fields`], then `status`. Shared by every front end, so that their
/// tables have the same columns.
pub fn column_names<'a>(keys: impl IntoIterator<Item = &'a str>) -> Vec<String> {
    let fields = measurement_fields();
    let mut names: Vec<String> = keys
        .into_iter()
        .map(|key| {
            if fields.iter().any(|(n, _)| *n == key) {
                format!("grid_{key}")
            } else {
                key.to_string()
            }
        })
        .collect();
    names.extend(fields.iter().map(|(n, _)| n.to_string()));
    names.push("status".to_string());
    names
}

/// The measurements of a run, in [`Summary::fields`] order, with their kind (a real number or
/// a count) shown by the variant of an example value.
pub fn measurement_fields() -> Vec<(&'static str, Value)> {
    Summary::default().fields().to_vec()
}

/// The text of a point's `status` column: [`STATUS_OK`] or the error.
pub fn status(outcome: &Result<Summary, SimError>) -> String {
    status_spelled(outcome, FrontEnd::Cli)
}

/// [`status`] with options spelled as `front` spells them.
pub fn status_spelled(outcome: &Result<Summary, SimError>, front: FrontEnd) -> String {
    match outcome {
        Ok(_) => STATUS_OK.to_string(),
        Err(e) => e.message(front),
    }
}

/// One cell of a CSV table, quoted as RFC 4180 asks where it holds a comma, a quote or a line
/// break (a status message may).
pub fn csv_cell(s: &str) -> std::borrow::Cow<'_, str> {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\"")).into()
    } else {
        s.into()
    }
}

/// The cells of a CSV record joined into one line (no line break), each quoted as it needs
/// ([`csv_cell`]).
pub fn csv_record<S: AsRef<str>>(cells: &[S]) -> String {
    let cells: Vec<_> = cells.iter().map(|c| csv_cell(c.as_ref())).collect();
    cells.join(",")
}

/// The cells of a sweep table's row ([`column_names`]): the grid values, the measurements
/// (`fields`, in [`Summary::fields`] order; empty cells where the run failed, `None`), then
/// `status`. Numbers are the shortest text that reads back to the same value. Every front
/// end's table is written from these cells, so that the CLI's `sweep` file and a map saved
/// elsewhere are the same bytes.
pub fn row_cells(grid: &[f64], fields: Option<&[Value]>, status: &str) -> Vec<String> {
    let mut cells: Vec<String> = grid.iter().map(|&v| Real(v).to_string()).collect();
    match fields {
        Some(f) => cells.extend(f.iter().map(Value::to_string)),
        None => cells.extend(measurement_fields().iter().map(|_| String::new())),
    }
    cells.push(status.to_string());
    cells
}

/// The CSV line (no line break) of the point with grid values `grid` that ended with
/// `outcome`: [`row_cells`] as [`csv_record`].
pub fn csv_row(grid: &[f64], outcome: &Result<Summary, SimError>) -> String {
    let fields: Option<Vec<Value>> = outcome
        .as_ref()
        .ok()
        .map(|s| s.fields().iter().map(|(_, v)| *v).collect());
    csv_record(&row_cells(grid, fields.as_deref(), &status(outcome)))
}

/// The `status` text of a point whose run panicked, from the panic's payload (a bug, reported
/// per point rather than stopping a sweep).
pub fn panic_status(payload: &(dyn std::any::Any + Send)) -> String {
    let msg = payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_default();
    format!("internal error (panic): {msg}")
}

/// How a grid is split between shards.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Layout {
    /// Shard `I` of `N` takes points `I, I + N, I + 2N, …` (balances cost that varies
    /// smoothly over the grid).
    #[default]
    Interleaved,
    /// Shard `I` of `N` takes one contiguous run, `⌊len·I/N⌋ .. ⌊len·(I+1)/N⌋`.
    Contiguous,
}

impl Layout {
    /// Name as used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Layout::Interleaved => "interleaved",
            Layout::Contiguous => "contiguous",
        }
    }
}

/// The `index`-th of `count` slices of a grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// Which slice, `0 <= index < count`.
    pub index: u64,
    /// Number of slices, at least 1.
    pub count: u64,
    /// How the grid is sliced.
    pub layout: Layout,
}

impl Shard {
    /// The whole grid as one shard.
    pub const WHOLE: Shard = Shard {
        index: 0,
        count: 1,
        layout: Layout::Interleaved,
    };

    /// A checked shard.
    pub fn new(index: u64, count: u64, layout: Layout) -> Result<Shard, SweepError> {
        if count == 0 {
            return Err(SweepError::BadShard {
                spec: format!("{index}/{count}"),
            });
        }
        if index >= count {
            return Err(SweepError::ShardIndex { index, count });
        }
        Ok(Shard {
            index,
            count,
            layout,
        })
    }

    /// Parse `I/N` (the `--shard` argument).
    pub fn parse(spec: &str, layout: Layout) -> Result<Shard, SweepError> {
        let bad = || SweepError::BadShard {
            spec: spec.to_string(),
        };
        let (i, n) = spec.split_once('/').ok_or_else(bad)?;
        let i = i.trim().parse::<u64>().map_err(|_| bad())?;
        let n = n.trim().parse::<u64>().map_err(|_| bad())?;
        Shard::new(i, n, layout)
    }

    /// The shard's point indices in a grid of `total` points, ascending.
    pub fn indices(&self, total: u64) -> impl Iterator<Item = u64> + Clone {
        let (start, end, step) = match self.layout {
            Layout::Interleaved => (self.index, total, self.count),
            Layout::Contiguous => (
                self.bound(total, self.index),
                self.bound(total, self.index + 1),
                1,
            ),
        };
        (start..end).step_by(step as usize)
    }

    /// Number of points of the shard in a grid of `total` points.
    pub fn len(&self, total: u64) -> u64 {
        match self.layout {
            Layout::Interleaved => total.saturating_sub(self.index).div_ceil(self.count),
            Layout::Contiguous => self.bound(total, self.index + 1) - self.bound(total, self.index),
        }
    }

    /// Whether the shard holds no point of a grid of `total` points.
    pub fn is_empty(&self, total: u64) -> bool {
        self.len(total) == 0
    }

    fn bound(&self, total: u64, i: u64) -> u64 {
        (u128::from(total) * u128::from(i) / u128::from(self.count)) as u64
    }
}

impl std::fmt::Display for Shard {
    /// The `--shard` form, `I/N`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(specs: &[&str]) -> Grid {
        Grid::new(
            specs
                .iter()
                .map(|s| Axis::parse(&Params::default(), s).unwrap())
                .collect(),
            MAX_POINTS,
        )
        .unwrap()
    }

    #[test]
    fn a_grid_whose_ends_overflow_their_distance_ran_infinite_values() {
        // Caught by the checks of the fuzz target fuzz/fuzz_targets/grid_arg.rs: both ends
        // finite and inside the domain of `v1_0` (any finite number), but STOP - START = inf,
        // so the middle value was inf and the sweep ran it.
        let e = Axis::parse(&Params::default(), "v1_0=-1e308:1e308:3").unwrap_err();
        let message = e.to_string();
        assert!(
            message.contains("`--grid v1_0=-1e308:1e308:3`")
                && message.contains("STOP - START to be a finite number"),
            "{message}"
        );
        assert_eq!(e.field(), "v1_0");
        // One value needs no spacing; ends a finite distance apart are fine.
        Axis::parse(&Params::default(), "v1_0=-1e308:1e308:1").unwrap();
        let a = Axis::parse(&Params::default(), "v1_0=-8e307:8e307:3").unwrap();
        assert_eq!(a.values().collect::<Vec<_>>(), [-8e307, 0.0, 8e307]);
    }

    #[test]
    fn a_grid_spaced_below_its_resolution_stepped_outside_its_ends() {
        // Found by fuzzing (fuzz/fuzz_targets/grid_arg.rs): 1.8e19 values from 1e21 down to
        // 60 are spaced by 55, far below the resolution of a double near 1e21 (131072), and
        // value n-2 rounded to omega = 0, outside the domain (and below STOP).
        let spec = "omega=1018446744073709551616:60:18432047336854775808";
        let a = Axis::parse(&Params::default(), spec).unwrap();
        let n = a.len();
        for i in [1, n / 2, n - 3, n - 2] {
            let v = a.value(i);
            assert!(
                (60.0..=1.018_446_744_073_709_6e21).contains(&v),
                "value {i}: {v}"
            );
        }
        // An ordinary axis is untouched: the same values as before, np.linspace's.
        let a = Axis::parse(&Params::default(), "F=300:50:6").unwrap();
        assert_eq!(
            a.values().collect::<Vec<_>>(),
            [300.0, 250.0, 200.0, 150.0, 100.0, 50.0]
        );
    }

    #[test]
    fn a_grid_over_a_choice_ran_the_fractions_between_its_whole_ends() {
        // Found by fuzzing (fuzz/fuzz_targets/grid_arg.rs): the ends of `wave` (a choice, one
        // of 0, 1, 2) were checked, but the value between them was 1.5, and the sweep ran it.
        let coil = Params::of("electromagnetic").unwrap();
        let e = Axis::parse(&coil, "wave=1:2:3").unwrap_err().to_string();
        assert!(
            e.contains("`--grid wave=1:2:3`") && e.contains("`wave` = 1.5 is not allowed"),
            "{e}"
        );
        // Found next (grid_arg.rs): more values than choices, the first 434 rounded to 1 and
        // passing the check of the first 257, the middle one 1.5.
        let e = Axis::parse(&coil, "wave=1:2:3900719925047410993")
            .unwrap_err()
            .to_string();
        assert!(e.contains("COUNT at most 3 for a choice"), "{e}");
        let e = Axis::parse(&coil, "wave=0:2:300").unwrap_err().to_string();
        assert!(e.contains("COUNT = 300 puts fractions"), "{e}");
        // Every choice, in either order, is an axis.
        let a = Axis::parse(&coil, "wave=2:0:3").unwrap();
        assert_eq!(a.values().collect::<Vec<_>>(), [2.0, 1.0, 0.0]);
        Axis::parse(&coil, "wave=0:2:2").unwrap();
    }

    #[test]
    fn values_by_index_include_both_ends() {
        let a = Axis::parse(&Params::default(), "omega=10:60:6").unwrap();
        assert_eq!(
            a.values().collect::<Vec<_>>(),
            [10.0, 20.0, 30.0, 40.0, 50.0, 60.0]
        );
        // 0.1 + 9·(0.1/9)·… accumulates error; by index the last value is STOP exactly.
        let a = Axis::parse(&Params::default(), "f1=0.1:0.2:10").unwrap();
        assert_eq!(a.value(9), 0.2);
        assert_eq!(a.value(3), 0.1 + 3.0 * (0.1 / 9.0));
        // A descending axis.
        let a = Axis::parse(&Params::default(), "F=300:50:6").unwrap();
        assert_eq!(
            a.values().collect::<Vec<_>>(),
            [300.0, 250.0, 200.0, 150.0, 100.0, 50.0]
        );
        // COUNT 1: START only (STOP may be anything finite).
        let a = Axis::parse(&Params::default(), "F=120:999:1").unwrap();
        assert_eq!(a.values().collect::<Vec<_>>(), [120.0]);
    }

    #[test]
    fn full_factorial_is_row_major() {
        let g = grid(&["omega=10:30:3", "F=1:2:2", "f1=0.1:0.3:3"]);
        assert_eq!(g.len(), 18);
        // Last axis fastest: index = (i_omega·2 + i_F)·3 + i_f1.
        assert_eq!(g.coordinates(0), [0, 0, 0]);
        assert_eq!(g.coordinates(1), [0, 0, 1]);
        assert_eq!(g.coordinates(3), [0, 1, 0]);
        assert_eq!(g.coordinates(6), [1, 0, 0]);
        assert_eq!(g.coordinates(17), [2, 1, 2]);
        for i in 0..g.len() {
            assert_eq!(g.index_of(&g.coordinates(i)), Some(i));
        }
        assert_eq!(g.index_of(&[3, 0, 0]), None);
        assert_eq!(g.index_of(&[0, 0]), None);
        assert_eq!(g.values(7), vec![20.0, 1.0, 0.2]);
    }

    #[test]
    fn column_names_put_grid_keys_first_and_status_last() {
        let g = grid(&["omega=10:60:2", "t_end=1:2:2"]);
        let names = g.column_names();
        assert_eq!(names[..3], ["omega", "grid_t_end", "t_end"]);
        assert_eq!(names.last().unwrap(), "status");
        // 2 grid columns + 20 measurements of Summary::fields + status.
        assert_eq!(names.len(), 2 + 20 + 1);
    }

    #[test]
    fn a_point_is_exactly_a_simulation() {
        let g = grid(&["omega=10:60:6", "F=50:300:6"]);
        let base = Params::default().with_values(&[("t_end", 1.0)]).unwrap();
        let opts = RunOptions::default();
        // Index 25 = (omega[4], F[1]) = (50, 100).
        let from_grid = g.evaluate(&base, &opts, 25).unwrap();
        let p = base.with_values(&[("omega", 50.0), ("F", 100.0)]).unwrap();
        assert_eq!(from_grid, simulate(&p, &opts).unwrap());
    }

    #[test]
    fn bad_grids_name_the_flag_and_the_problem() {
        for (spec, needle) in [
            ("omega", "KEY=START:STOP:COUNT"),
            ("omega=1:2", "KEY=START:STOP:COUNT"),
            ("omega=1:2:3:4", "KEY=START:STOP:COUNT"),
            ("=1:2:3", "KEY=START:STOP:COUNT"),
            ("mass=1:2:3", "unknown parameter `mass`"),
            ("omega=a:2:3", "START `a` is not a number"),
            ("omega=1:b:3", "STOP `b` is not a number"),
            ("omega=1:2:0", "COUNT `0` must be a whole number >= 1"),
            ("omega=1:2:-3", "COUNT `-3`"),
            ("omega=1:2:2.5", "COUNT `2.5`"),
            ("omega=nan:2:3", "START = NaN"),
            ("omega=1:inf:3", "STOP = inf"),
            ("omega=0:60:7", "`omega` = 0 is not allowed"),
            ("ratio=0.5:1.5:3", "`ratio` = 1.5 is not allowed"),
            ("omega=5:5:3", "START equals STOP"),
        ] {
            let e = Axis::parse(&Params::default(), spec)
                .unwrap_err()
                .to_string();
            assert!(e.contains("--grid"), "{spec}: {e}");
            assert!(e.contains(needle), "{spec}: {e}");
        }
        // A descending grid is allowed, a single point needs only a valid START.
        Axis::parse(&Params::default(), "omega=60:10:6").unwrap();
        Axis::parse(&Params::default(), "omega=5:5:1").unwrap();
    }

    #[test]
    fn grid_size_and_duplicates_are_checked() {
        let a = Axis::parse(&Params::default(), "omega=10:60:5000").unwrap();
        let b = Axis::parse(&Params::default(), "F=50:300:2001").unwrap();
        // 5000 · 2001 = 10 005 000 > 10 000 000.
        let e = Grid::new(vec![a.clone(), b.clone()], MAX_POINTS).unwrap_err();
        assert!(e.to_string().contains("10005000 points") && e.to_string().contains("--force"));
        // Python spells the option its own way.
        assert!(
            e.message(FrontEnd::Python).contains("pass force=True"),
            "{e}"
        );
        assert_eq!(e.field(), "grid");
        assert_eq!(
            Grid::new(vec![a.clone(), b], u64::MAX).unwrap().len(),
            10_005_000
        );
        let huge = Axis::parse(&Params::default(), "F=1:2:18446744073709551615").unwrap();
        let also_huge = Axis {
            key: "omega",
            ..huge.clone()
        };
        let e = Grid::new(vec![huge, also_huge], u64::MAX).unwrap_err();
        assert!(e.to_string().contains("more than 2^64"), "{e}");
        // With --force given, the advice to pass it would mislead.
        assert!(!e.to_string().contains("--force"), "{e}");
        let e = Grid::new(vec![a.clone(), a], MAX_POINTS).unwrap_err();
        assert!(e.to_string().contains("`--grid omega=...` is given twice"));
        assert_eq!(
            e.message(FrontEnd::Python),
            "grid key `omega` is given twice"
        );
        assert_eq!(Grid::new(vec![], MAX_POINTS), Err(SweepError::NoAxes));
    }

    #[test]
    fn an_axis_of_listed_values_is_checked_like_an_evenly_spaced_one() {
        let base = Params::default();
        let a = Axis::explicit(&base, "F", vec![300.0, 10.0, 50.0]).unwrap();
        assert_eq!(a.values().collect::<Vec<_>>(), [300.0, 10.0, 50.0]);
        assert_eq!((a.len(), a.first(), a.last()), (3, 300.0, 50.0));
        assert_eq!(a.to_string(), "F=[300, 10, 50]");
        let e = Axis::explicit(&base, "F", vec![]).unwrap_err();
        assert_eq!(
            (e.field(), e.to_string()),
            ("F".into(), "grid key `F` has no values".into())
        );
        let e = Axis::explicit(&base, "omega", vec![30.0, 0.0]).unwrap_err();
        assert_eq!(e.field(), "omega");
        assert!(
            e.message(FrontEnd::Python)
                .starts_with("parameter `omega` = 0"),
            "{e}"
        );
        let e = Axis::explicit(&base, "c2", vec![1.0]).unwrap_err();
        assert_eq!(e.field(), "c2");
        assert!(e.message(FrontEnd::Python).contains("`paper`"), "{e}");
    }

    #[test]
    fn shards_partition_the_grid() {
        for total in [0u64, 1, 7, 100, 101] {
            for n in 1..=7u64 {
                for layout in [Layout::Interleaved, Layout::Contiguous] {
                    let mut seen = vec![0u32; total as usize];
                    for i in 0..n {
                        let s = Shard::new(i, n, layout).unwrap();
                        let idx: Vec<u64> = s.indices(total).collect();
                        assert_eq!(idx.len() as u64, s.len(total), "{s} {layout:?} of {total}");
                        assert!(idx.windows(2).all(|w| w[0] < w[1]));
                        for j in idx {
                            seen[j as usize] += 1;
                        }
                    }
                    assert!(seen.iter().all(|&c| c == 1), "{n} {layout:?} of {total}");
                }
            }
        }
        let s = Shard::parse("1/3", Layout::Interleaved).unwrap();
        assert_eq!(s.indices(10).collect::<Vec<_>>(), [1, 4, 7]);
        let s = Shard::parse("1/3", Layout::Contiguous).unwrap();
        // ⌊10·1/3⌋ = 3 .. ⌊10·2/3⌋ = 6.
        assert_eq!(s.indices(10).collect::<Vec<_>>(), [3, 4, 5]);
    }

    #[test]
    fn bad_shards_name_the_flag() {
        for (spec, needle) in [
            ("3/3", "must be below N = 3"),
            ("5/2", "must be below N = 2"),
            ("0/0", "I/N"),
            ("1", "I/N"),
            ("a/3", "I/N"),
            ("-1/3", "I/N"),
        ] {
            let e = Shard::parse(spec, Layout::Interleaved)
                .unwrap_err()
                .to_string();
            assert!(e.contains("--shard") && e.contains(needle), "{spec}: {e}");
        }
    }
}
