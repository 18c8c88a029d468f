//! Reports: what a run or a study tells its caller, built once for every front end.
//!
//! A [`Report`] is an ordered list of named [`Field`]s — numbers, counts, text, lists and nested
//! reports — the shape of a JSON object and of a Python dict alike. The CLI prints it as JSON
//! (with the `serde` feature, [`Report`] is `serde::Serialize`), Python turns it into a dict,
//! a browser front end into a JavaScript object; none of them assembles the fields itself, so
//! the object `vibrobot optimize --json` prints and the dict `vibrobot.optimize` returns are one
//! construction, not two kept equal by tests.
//!
//! Non-finite numbers (an infinite cost of transport, a relative error of a zero target) are
//! kept as they are in the report; JSON, which has no such numbers, writes them as `null`.

use vibrobot_hybrid::integrate::RunStats;

use crate::robot::Params;
use crate::run::measure::{Summary, Value};
use crate::study::control::{Axis, Prefer, Solution, SpeedMap};
use crate::study::optimize::{Outcome, Problem};

/// A real number as every file of the library writes it (CSV tables, trajectories, scenario
/// files): the shortest text that reads back to the same double, always as a float (`5.0`,
/// never `5`, so that a reader such as pandas types the column as floating point), in
/// scientific notation below 1e-4 and from 1e16 (`1e300`, `-1.4351804285481146e-16`, not 301
/// digits or sixteen zeros). This is Rust's `{:?}` of an `f64`.
#[derive(Clone, Copy, Debug)]
pub struct Real(pub f64);

impl std::fmt::Display for Real {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:?}", self.0)
    }
}

/// One value of a report.
#[derive(Clone, Debug, PartialEq)]
pub enum Field {
    /// No value (a measurement of a run that failed, a file that was not written).
    Null,
    /// A flag.
    Bool(bool),
    /// A real number (SI units).
    Real(f64),
    /// A count.
    Count(u64),
    /// Text.
    Text(String),
    /// A list.
    List(Vec<Field>),
    /// A nested report.
    Object(Report),
}

impl From<f64> for Field {
    fn from(v: f64) -> Self {
        Field::Real(v)
    }
}

impl From<u64> for Field {
    fn from(n: u64) -> Self {
        Field::Count(n)
    }
}

impl From<u32> for Field {
    fn from(n: u32) -> Self {
        Field::Count(u64::from(n))
    }
}

impl From<usize> for Field {
    fn from(n: usize) -> Self {
        Field::Count(n as u64)
    }
}

impl From<bool> for Field {
    fn from(b: bool) -> Self {
        Field::Bool(b)
    }
}

impl From<&str> for Field {
    fn from(s: &str) -> Self {
        Field::Text(s.to_string())
    }
}

impl From<String> for Field {
    fn from(s: String) -> Self {
        Field::Text(s)
    }
}

impl From<Value> for Field {
    fn from(v: Value) -> Self {
        match v {
            Value::Real(x) => Field::Real(x),
            Value::Count(n) => Field::Count(n),
        }
    }
}

impl From<Report> for Field {
    fn from(r: Report) -> Self {
        Field::Object(r)
    }
}

impl<T: Into<Field>> From<Option<T>> for Field {
    fn from(v: Option<T>) -> Self {
        v.map_or(Field::Null, Into::into)
    }
}

/// Named fields in order: a JSON object, a Python dict.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Report(pub Vec<(String, Field)>);

impl Report {
    /// An empty report.
    pub fn new() -> Self {
        Report::default()
    }

    /// Append the field `name`.
    pub fn push(&mut self, name: impl Into<String>, value: impl Into<Field>) {
        self.0.push((name.into(), value.into()));
    }

    /// The field `name`, if there is one.
    pub fn get(&self, name: &str) -> Option<&Field> {
        self.0.iter().find(|(n, _)| n == name).map(|(_, f)| f)
    }
}

/// The report of one run, the object `vibrobot simulate --json` prints: every measurement
/// ([`Summary::fields`]), then the method's name and the integrator's accepted and rejected
/// steps.
pub fn run_report(summary: &Summary, stats: &RunStats, method: &str) -> Report {
    let mut r = Report::new();
    for (name, v) in summary.fields() {
        r.push(name, v);
    }
    r.push("method", method);
    r.push("steps", stats.steps);
    r.push("rejected_steps", stats.rejected);
    r
}

/// The report of a search, the object `vibrobot optimize --json` prints: the best point (the
/// varied parameters by key), its objective, the objective's name and sense, feasibility and
/// total violation, the best point's run (`rerun`: its measurements, as [`run_report`]; `None`
/// where it fails), each constraint's value there and whether it holds, and the counts of
/// simulations, failed simulations and Nelder–Mead runs, and the seed.
pub fn optimize_report(
    problem: &Problem,
    outcome: &Outcome,
    seed: u64,
    params: &Params,
    rerun: Option<(&Summary, &RunStats)>,
) -> Report {
    let best = outcome.best();
    let mut point = Report::new();
    for (range, v) in problem.ranges.iter().zip(&best.x) {
        point.push(range.key, *v);
    }
    let mut r = Report::new();
    r.push("best", point);
    r.push("objective", best.assessment.objective);
    r.push("objective_name", problem.objective.quantity.name());
    r.push("sense", problem.objective.sense.name());
    r.push("feasible", best.assessment.feasible());
    r.push("violation", best.assessment.violation);
    r.push(
        "measurements",
        rerun.map(|(s, stats)| run_report(s, stats, problem.options.method.name())),
    );
    let constraints = problem
        .constraints
        .iter()
        .map(|c| {
            let checked = rerun.map(|(s, _)| c.check(params, s));
            let mut row = Report::new();
            row.push("constraint", c.to_string());
            row.push("value", checked.map(|(v, _)| v));
            row.push("satisfied", checked.is_some_and(|(_, holds)| holds));
            Field::Object(row)
        })
        .collect();
    r.push("constraints", Field::List(constraints));
    r.push("simulations", outcome.trials.len());
    r.push("failed_simulations", outcome.failed());
    r.push("local_runs", outcome.local_runs);
    r.push("seed", seed);
    r
}

/// Where a speed map came from, for [`control_report`].
#[derive(Clone, Debug, PartialEq)]
pub struct MapSource {
    /// Whether it was read from a cache rather than computed.
    pub cached: bool,
    /// The cache file, where there is one.
    pub file: Option<String>,
    /// Simulations made for it (0 when read from the cache).
    pub simulations: usize,
}

/// The report of a speed control, the object `vibrobot control --json` prints: the drive
/// found (`F`, `omega`), the target, predicted and achieved speeds, the relative error, the
/// mean power, the preference, the verifying simulations, and the map (its axes as
/// `[lo, hi, points]`, the reachable range of speeds, where it came from).
pub fn control_report(
    solution: &Solution,
    map: &SpeedMap,
    prefer: Prefer,
    source: &MapSource,
) -> Report {
    let (min, max) = map.range().expect("a solution comes from a map with runs");
    let axis = |a: &Axis| {
        Field::List(vec![
            Field::Real(a.first()),
            Field::Real(a.last()),
            Field::from(a.len()),
        ])
    };
    let mut m = Report::new();
    m.push("F", axis(&map.grid.force));
    m.push("omega", axis(&map.grid.omega));
    m.push(
        "reachable",
        Field::List(vec![Field::Real(min), Field::Real(max)]),
    );
    m.push("cached", source.cached);
    m.push("cache_file", source.file.clone());
    m.push("simulations", source.simulations);
    let mut r = Report::new();
    r.push("F", solution.force);
    r.push("omega", solution.omega);
    r.push("target_speed", solution.target);
    r.push("predicted_speed", solution.predicted_speed);
    r.push("achieved_speed", solution.achieved_speed);
    r.push("relative_error", solution.relative_error());
    r.push("mean_power", solution.power);
    r.push("prefer", prefer.name());
    r.push("verifying_simulations", solution.simulations);
    r.push("map", m);
    r
}

#[cfg(feature = "serde")]
mod serialize {
    use serde::ser::{Serialize, SerializeMap, SerializeSeq, Serializer};

    use super::{Field, Report};

    impl Serialize for Field {
        /// Non-finite numbers as `null` (JSON has none).
        fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            match self {
                Field::Null => s.serialize_none(),
                Field::Bool(b) => s.serialize_bool(*b),
                Field::Real(x) if x.is_finite() => s.serialize_f64(*x),
                Field::Real(_) => s.serialize_none(),
                Field::Count(n) => s.serialize_u64(*n),
                Field::Text(t) => s.serialize_str(t),
                Field::List(items) => {
                    let mut seq = s.serialize_seq(Some(items.len()))?;
                    for item in items {
                        seq.serialize_element(item)?;
                    }
                    seq.end()
                }
                Field::Object(r) => r.serialize(s),
            }
        }
    }

    impl Serialize for Report {
        fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            let mut map = s.serialize_map(Some(self.0.len()))?;
            for (name, field) in &self.0 {
                map.serialize_entry(name, field)?;
            }
            map.end()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::RunOptions;

    /// Files write reals as floats in their shortest round-trip text: whole numbers with a
    /// decimal point, the huge and the tiny in scientific notation, every one reading back to
    /// the same double.
    #[test]
    fn csv_numbers_are_floats_without_runs_of_digits() {
        for (v, text) in [
            (5.0, "5.0"),
            (0.17, "0.17"),
            (1e300, "1e300"),
            (-1.4351804285481146e-16, "-1.4351804285481146e-16"),
            (2.065498337981351e-10, "2.065498337981351e-10"),
            (-0.0, "-0.0"),
            (123456.5, "123456.5"),
        ] {
            assert_eq!(Real(v).to_string(), text);
            assert_eq!(text.parse::<f64>().unwrap().to_bits(), v.to_bits());
        }
    }

    #[test]
    fn a_run_report_has_every_measurement_then_the_statistics() {
        let (s, stats) =
            crate::simulate_with_stats(&Params::default(), &RunOptions::default()).unwrap();
        let r = run_report(&s, &stats, "event");
        let names: Vec<&str> = r.0.iter().map(|(n, _)| n.as_str()).collect();
        // The 20 measurements of `MEASUREMENTS`, then the statistics.
        assert_eq!(names.len(), 20 + 3);
        assert_eq!(names[..3], ["t_end", "x1_end", "v1_end"]);
        assert_eq!(names[20..], ["method", "steps", "rejected_steps"]);
        assert_eq!(r.get("impacts"), Some(&Field::Count(27)));
        assert_eq!(r.get("x2_end"), Some(&Field::Real(s.x2_end)));
    }
}
