//! The browser app's calls into the core, as plain Rust: JSON text in, JSON text and numbers
//! out. The WebAssembly bindings ([`crate::bindings`]) only pass these across; the native tests
//! call them directly and set them beside the command line's output.
//!
//! Every value comes from the core: the robots, their parameter tables (keys, meanings, units,
//! defaults, domains, groups), the checks and their messages, the runs and the files. The
//! files are written by the functions the command line writes its own with, so a trajectory,
//! a map or a scenario saved from the page is byte for byte the one `vibrobot simulate --out`,
//! `vibrobot sweep --out` or a scenario file holds.

use serde_json::{json, Map, Value as Json};
use vibrobot_core::error::FrontEnd;
use vibrobot_core::params::Group;
use vibrobot_core::report::{run_report, Report};
use vibrobot_core::robots;
use vibrobot_core::run::measure::MEASUREMENTS;
use vibrobot_core::run::record::{csv_header, csv_line, Trajectory};
use vibrobot_core::study::sweep::{column_names, csv_record, csv_row, Axis, Grid};
use vibrobot_core::{run, ParamError, Params, RunOptions, RunRequest, SimError};

/// The most points of a map the page computes (a 200 × 200 map; the command line's `sweep`
/// takes more).
pub const MAX_MAP_POINTS: u64 = 40_000;

/// What went wrong, and where: `field` is the key of the form's field (or `model`, `grid`,
/// `run`) next to which the page shows `message`.
#[derive(Clone, Debug, PartialEq)]
pub struct ApiError {
    /// The field the message belongs to.
    pub field: String,
    /// The core's message.
    pub message: String,
}

impl ApiError {
    fn new(field: impl Into<String>, message: impl Into<String>) -> ApiError {
        ApiError {
            field: field.into(),
            message: message.into(),
        }
    }

    /// As a JSON object `{"field": …, "message": …}`.
    pub fn to_json(&self) -> Json {
        json!({"field": self.field, "message": self.message})
    }
}

impl From<ParamError> for ApiError {
    fn from(e: ParamError) -> Self {
        ApiError::new(e.field(), e.message(FrontEnd::Web))
    }
}

impl From<SimError> for ApiError {
    fn from(e: SimError) -> Self {
        match e {
            SimError::Param(p) => p.into(),
            other => ApiError::new("run", other.message(FrontEnd::Web)),
        }
    }
}

/// The robots of the library, the default first: `[{"name", "summary"}]`.
pub fn models() -> Json {
    robots::all()
        .map(|r| json!({"name": r.name(), "summary": r.summary()}))
        .collect()
}

/// Everything the page shows of the robot `model`: its parameters by group (each with key,
/// meaning, unit, default and the domain's description), its trajectory columns, the
/// measurements, and what the animation draws ([`sketch`]).
pub fn model(model: &str) -> Result<Json, ApiError> {
    let p = Params::of(model)?;
    let robot = p.robot();
    let groups: Vec<Json> = Group::ALL
        .iter()
        .filter_map(|&g| {
            let params: Vec<Json> = p
                .table()
                .iter()
                .filter(|s| s.group == g)
                .map(|s| {
                    json!({
                        "key": s.key,
                        "meaning": s.meaning,
                        "unit": s.unit,
                        "default": s.default,
                        "domain": s.domain.describe(),
                    })
                })
                .collect();
            (!params.is_empty()).then(|| json!({"title": g.title(), "params": params}))
        })
        .collect();
    let columns: Vec<Json> = robot
        .columns()
        .iter()
        .map(|c| json!({"name": c.name, "meaning": c.meaning, "unit": c.unit, "kind": c.kind.name()}))
        .collect();
    let measurements: Vec<Json> = MEASUREMENTS
        .iter()
        .map(|m| json!({"name": m.name, "meaning": m.meaning, "unit": m.unit}))
        .collect();
    let words = robot.words();
    Ok(json!({
        "name": robot.name(),
        "summary": robot.summary(),
        "groups": groups,
        "columns": columns,
        "measurements": measurements,
        "words": {"platform": words.platform, "body": words.body, "impacts": words.impacts},
    }))
}

/// The text of one field as a number: a JSON number as it is, a string as Rust reads a float
/// (the command line's `--set`); anything else is refused on its key.
fn number(key: &str, v: &Json) -> Result<f64, ApiError> {
    let text = match v {
        Json::Number(n) => return n.as_f64().ok_or_else(|| not_a_number(key, &n.to_string())),
        Json::String(s) => s.trim(),
        other => return Err(not_a_number(key, &other.to_string())),
    };
    text.parse::<f64>()
        .map_err(|_| not_a_number(key, text))
        .and_then(|x| {
            if x.is_finite() {
                Ok(x)
            } else {
                Err(not_a_number(key, text))
            }
        })
}

fn not_a_number(key: &str, text: &str) -> ApiError {
    ApiError::new(
        key,
        format!("parameter `{key}` = `{text}` is not a number: expected a finite number"),
    )
}

/// The values object `{"key": number or text, …}` as JSON text.
fn values_object(values: &str) -> Result<Map<String, Json>, ApiError> {
    match serde_json::from_str::<Json>(values) {
        Ok(Json::Object(m)) => Ok(m),
        Ok(_) | Err(_) => Err(ApiError::new(
            "values",
            "the values must be a JSON object of keys and numbers",
        )),
    }
}

/// The robot `model`'s defaults with `values` set, every field checked: all the fields'
/// errors at once (an unknown key, a value that is not a number or outside its domain), then,
/// where every field is valid, the robot's checks of the values together.
pub fn params(model: &str, values: &str) -> Result<Params, Vec<ApiError>> {
    let mut p = Params::of(model).map_err(|e| vec![e.into()])?;
    let mut errors = Vec::new();
    for (key, v) in values_object(values).map_err(|e| vec![e])? {
        match number(&key, &v) {
            Ok(x) => {
                if let Err(e) = p.set(&key, x) {
                    errors.push(e.into());
                }
            }
            Err(e) => errors.push(e),
        }
    }
    if errors.is_empty() {
        p.validate().map_err(|e| vec![e.into()])?;
        Ok(p)
    } else {
        Err(errors)
    }
}

/// The checks of [`params`] as `{"errors": [{"field", "message"}]}` (none: the values run).
pub fn check(model: &str, values: &str) -> Json {
    let errors: Vec<Json> = match params(model, values) {
        Ok(_) => Vec::new(),
        Err(errors) => errors.iter().map(ApiError::to_json).collect(),
    };
    json!({ "errors": errors })
}

fn first(errors: Vec<ApiError>) -> ApiError {
    errors.into_iter().next().expect("at least one error")
}

/// One run of the page: its report and, where recorded, its trajectory.
pub struct RunResult {
    report: Report,
    trajectory: Option<Trajectory>,
}

/// Run the robot `model` with `values` as `vibrobot simulate` does (the event-driven method,
/// the default steady window); with `record`, record it as `simulate --out` does (200 samples
/// per drive period, at least 2,000 in all).
pub fn simulate(model: &str, values: &str, record: bool) -> Result<RunResult, ApiError> {
    let p = params(model, values).map_err(first)?;
    let options = RunOptions::default();
    let mut request = RunRequest::new(p, options);
    if record {
        request.record = Some(request.default_spacing());
    }
    let out = run(&request, None)?;
    Ok(RunResult {
        report: run_report(&out.summary, &out.stats, options.method.name()),
        trajectory: out.trajectory,
    })
}

impl RunResult {
    /// The report, the object `vibrobot simulate --json` prints.
    pub fn report(&self) -> &Report {
        &self.report
    }

    /// The report as JSON text, as `vibrobot simulate --json` prints it (without its newline).
    pub fn report_json(&self) -> String {
        serde_json::to_value(&self.report)
            .expect("a report is plain data")
            .to_string()
    }

    fn trajectory(&self) -> Result<&Trajectory, ApiError> {
        self.trajectory
            .as_ref()
            .ok_or_else(|| ApiError::new("run", "the run was not recorded"))
    }

    /// The recorded column `name` (the time `t` or a value column).
    pub fn column(&self, name: &str) -> Result<&[f64], ApiError> {
        let tr = self.trajectory()?;
        tr.column(name)
            .ok_or_else(|| ApiError::new("run", format!("no real column `{name}`")))
    }

    /// Each row's mode, an index into [`RunResult::mode_codes`].
    pub fn mode_indices(&self) -> Result<&[u32], ApiError> {
        Ok(&self.trajectory()?.modes)
    }

    /// The distinct mode codes, in order of first appearance.
    pub fn mode_codes(&self) -> Result<&[String], ApiError> {
        Ok(&self.trajectory()?.mode_codes)
    }

    /// `1` for each row that is a mode switch, `0` otherwise.
    pub fn events(&self) -> Result<Vec<u8>, ApiError> {
        Ok(self
            .trajectory()?
            .events
            .iter()
            .map(|&e| u8::from(e))
            .collect())
    }

    /// The trajectory as `trajectory.csv`: the same header and rows, line for line, that
    /// `vibrobot simulate --out` streams to its file.
    pub fn trajectory_csv(&self) -> Result<String, ApiError> {
        let tr = self.trajectory()?;
        let mut out = csv_header(tr.columns);
        out.push('\n');
        let mut line = String::new();
        let mut values = Vec::with_capacity(tr.values.len());
        for i in 0..tr.len() {
            values.clear();
            values.extend(tr.values.iter().map(|c| c[i]));
            csv_line(
                tr.columns,
                tr.t[i],
                &values,
                tr.mode(i),
                tr.events[i],
                &mut line,
            );
            out.push_str(&line);
            out.push('\n');
        }
        Ok(out)
    }
}

/// A speed map: the robot's values and a grid over two of its keys, each axis spelled as the
/// command line's `--grid KEY=START:STOP:COUNT` (first axis slowest).
pub struct SpeedMap {
    base: Params,
    grid: Grid,
}

/// The map of `model` with `values` over the axes `slow` (the first) and `fast`, checked as
/// `vibrobot sweep` checks its grid (at most [`MAX_MAP_POINTS`] points).
pub fn speed_map(model: &str, values: &str, slow: &str, fast: &str) -> Result<SpeedMap, ApiError> {
    let base = params(model, values).map_err(first)?;
    let axis = |spec: &str| {
        Axis::parse(&base, spec).map_err(|e| ApiError::new(e.field(), e.message(FrontEnd::Web)))
    };
    let axes = vec![axis(slow)?, axis(fast)?];
    if axes[0].key == axes[1].key {
        return Err(ApiError::new(
            "grid",
            format!(
                "both axes vary `{}`: choose two different keys",
                axes[0].key
            ),
        ));
    }
    let grid = Grid::new(axes, MAX_MAP_POINTS)
        .map_err(|e| ApiError::new(e.field(), e.message(FrontEnd::Web)))?;
    Ok(SpeedMap { base, grid })
}

/// One point of a map: its index, values, mean speed (none where the run failed), status and
/// its line of the map's CSV.
#[derive(Clone, Debug, PartialEq)]
pub struct MapPoint {
    /// Index in the grid (first axis slowest).
    pub index: u64,
    /// The two axes' values.
    pub values: Vec<f64>,
    /// The mean speed, m/s.
    pub mean_speed: Option<f64>,
    /// `ok` or the run's error.
    pub status: String,
    /// Its row of the CSV, without the line break.
    pub line: String,
}

impl SpeedMap {
    /// The number of points.
    pub fn len(&self) -> u64 {
        self.grid.len()
    }

    /// Whether it has none (never: an axis has at least one value).
    pub fn is_empty(&self) -> bool {
        self.grid.is_empty()
    }

    /// The CSV header, the one `vibrobot sweep --out FILE.csv` writes for this grid.
    pub fn header(&self) -> String {
        csv_record(&column_names(self.grid.axes().iter().map(|a| a.key)))
    }

    /// Each axis as `{"key", "values"}`.
    pub fn axes(&self) -> Json {
        self.grid
            .axes()
            .iter()
            .map(|a| json!({"key": a.key, "values": a.values().collect::<Vec<_>>()}))
            .collect()
    }

    /// Point `index`, computed as `vibrobot sweep` computes it.
    pub fn point(&self, index: u64) -> MapPoint {
        let values = self.grid.values(index);
        let outcome = self
            .grid
            .evaluate(&self.base, &RunOptions::default(), index);
        MapPoint {
            index,
            mean_speed: outcome.as_ref().ok().map(|s| s.mean_speed),
            line: csv_row(&values, &outcome),
            status: vibrobot_core::study::sweep::status(&outcome),
            values,
        }
    }

    /// Points `start..end` (clipped to the grid) as a JSON list of
    /// `{"index", "values", "mean_speed", "status", "line"}`.
    pub fn points_json(&self, start: u64, end: u64) -> Json {
        (start..end.min(self.len()))
            .map(|i| {
                let p = self.point(i);
                json!({
                    "index": p.index,
                    "values": p.values,
                    "mean_speed": p.mean_speed,
                    "status": p.status,
                    "line": p.line,
                })
            })
            .collect()
    }
}

/// The robot `model` with `values` as the scenario file the command line reads.
pub fn scenario_toml(model: &str, values: &str) -> Result<String, ApiError> {
    Ok(params(model, values).map_err(first)?.scenario_toml())
}

/// What the animation draws of the robot, in metres, from its parameters: `kind` is
/// `platform` (a body inside a platform on the main spring, hitting a front stop at
/// `front_gap` of the body's position relative to the platform, and a rear stop at
/// `-rear_gap` where the robot has one with a spring, else `rear_gap` is null), `pair` (two
/// bodies on the ground joined by the main spring) or `jumper` (a body on inclined legs). The stops' state is read from the run's mode
/// codes, whose last part is `open`, `engaged` (the front stop) or `rear`.
pub fn sketch(model: &str, values: &str) -> Result<Json, ApiError> {
    let p = params(model, values).map_err(first)?;
    let get = |k: &str| p.get(k);
    Ok(match (get("delta"), get("ratio"), get("leg")) {
        (Some(delta), Some(ratio), _) => {
            // A rear stop where the robot has one and it has a spring (linear or Hertz).
            let stiff = |k: &str| get(k).is_some_and(|v| v > 0.0);
            let rear = match (get("delta2"), get("ratio2")) {
                (Some(d2), Some(r2)) if stiff("c2") || stiff("kh2") => json!(d2 * r2),
                _ => Json::Null,
            };
            json!({"kind": "platform", "delta": delta, "front_gap": ratio * delta, "rear_gap": rear})
        }
        (_, _, Some(leg)) => json!({"kind": "jumper", "leg": leg, "phi": get("phi")}),
        _ => json!({"kind": "pair"}),
    })
}
