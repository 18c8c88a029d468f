//! # vibrobot-web
//!
//! The core of vibrobot for the browser app (`web/`), compiled to WebAssembly with
//! wasm-bindgen: the page is a thin front end over the core's requests and reports, as the
//! command line and the Python package are. [`api`] holds the calls as plain Rust (tested
//! natively against the command line); the bindings below pass them to JavaScript:
//!
//! * values cross as JSON text (`{"key": number or text}`), reports and lists come back as
//!   JSON text;
//! * a recorded run's columns come back as `Float64Array`s;
//! * an error is thrown as a JavaScript `Error` whose message is the JSON object
//!   `{"field", "message"}` — the page's wrapper (`web/src/core.js`) turns it into an `Error`
//!   with the core's message and a `field` property, and shows it next to that field.

pub mod api;

use wasm_bindgen::prelude::*;

fn thrown(e: api::ApiError) -> JsError {
    JsError::new(&e.to_json().to_string())
}

fn thrown_all(errors: Vec<api::ApiError>) -> JsError {
    thrown(errors.into_iter().next().expect("at least one error"))
}

/// The robots of the library, the default first: JSON `[{"name", "summary"}]`.
#[wasm_bindgen]
pub fn models() -> String {
    api::models().to_string()
}

/// The robot `model`: its grouped parameter table, columns, measurements and words (JSON).
#[wasm_bindgen]
pub fn model(model: &str) -> Result<String, JsError> {
    api::model(model).map(|j| j.to_string()).map_err(thrown)
}

/// Every check of `values` for `model`: JSON `{"errors": [{"field", "message"}]}`.
#[wasm_bindgen]
pub fn check(model: &str, values: &str) -> String {
    api::check(model, values).to_string()
}

/// What the animation draws of the robot (JSON, [`api::sketch`]).
#[wasm_bindgen]
pub fn sketch(model: &str, values: &str) -> Result<String, JsError> {
    api::sketch(model, values)
        .map(|j| j.to_string())
        .map_err(thrown)
}

/// The scenario file of `values` for `model`, as the command line reads it.
#[wasm_bindgen]
pub fn scenario_toml(model: &str, values: &str) -> Result<String, JsError> {
    api::scenario_toml(model, values).map_err(thrown)
}

/// Check `values` as [`check`] does and throw the first error (for callers that only need
/// to know whether the values run).
#[wasm_bindgen]
pub fn validate(model: &str, values: &str) -> Result<(), JsError> {
    api::params(model, values).map(|_| ()).map_err(thrown_all)
}

/// One run of `model` with `values`, as `vibrobot simulate` runs it; recorded with `record`.
#[wasm_bindgen]
pub fn simulate(model: &str, values: &str, record: bool) -> Result<Run, JsError> {
    api::simulate(model, values, record)
        .map(|inner| Run { inner })
        .map_err(thrown)
}

/// A finished run.
#[wasm_bindgen]
pub struct Run {
    inner: api::RunResult,
}

#[wasm_bindgen]
impl Run {
    /// The report, as `vibrobot simulate --json` prints it.
    pub fn report(&self) -> String {
        self.inner.report_json()
    }

    /// The recorded column `name` (`t` or a value column).
    pub fn column(&self, name: &str) -> Result<Vec<f64>, JsError> {
        self.inner.column(name).map(<[f64]>::to_vec).map_err(thrown)
    }

    /// Each row's mode, an index into [`Run::mode_codes`].
    pub fn mode_indices(&self) -> Result<Vec<u32>, JsError> {
        self.inner
            .mode_indices()
            .map(<[u32]>::to_vec)
            .map_err(thrown)
    }

    /// The distinct mode codes, in order of first appearance.
    pub fn mode_codes(&self) -> Result<Vec<String>, JsError> {
        self.inner
            .mode_codes()
            .map(<[String]>::to_vec)
            .map_err(thrown)
    }

    /// `1` for each row that is a mode switch.
    pub fn events(&self) -> Result<Vec<u8>, JsError> {
        self.inner.events().map_err(thrown)
    }

    /// The trajectory as `vibrobot simulate --out` writes `trajectory.csv`.
    pub fn trajectory_csv(&self) -> Result<String, JsError> {
        self.inner.trajectory_csv().map_err(thrown)
    }
}

/// A speed map of `model` with `values` over two axes, each `KEY=START:STOP:COUNT` as
/// `vibrobot sweep --grid` spells it.
#[wasm_bindgen]
pub fn speed_map(
    model: &str,
    values: &str,
    first: &str,
    second: &str,
) -> Result<SpeedMap, JsError> {
    api::speed_map(model, values, first, second)
        .map(|inner| SpeedMap { inner })
        .map_err(thrown)
}

/// A speed map's grid, whose points any worker computes by index.
#[wasm_bindgen]
pub struct SpeedMap {
    inner: api::SpeedMap,
}

#[wasm_bindgen]
impl SpeedMap {
    /// The number of points.
    pub fn len(&self) -> f64 {
        self.inner.len() as f64
    }

    /// Whether it has no point (never).
    pub fn is_empty(&self) -> bool {
        self.inner.is_empty()
    }

    /// The CSV header of `vibrobot sweep --out FILE.csv` for this grid.
    pub fn header(&self) -> String {
        self.inner.header()
    }

    /// The axes as JSON `[{"key", "values"}]`.
    pub fn axes(&self) -> String {
        self.inner.axes().to_string()
    }

    /// Points `start..end` as JSON `[{"index", "values", "mean_speed", "status", "line"}]`.
    pub fn points(&self, start: f64, end: f64) -> String {
        self.inner.points_json(start as u64, end as u64).to_string()
    }
}
