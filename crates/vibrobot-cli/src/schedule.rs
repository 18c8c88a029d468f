//! `vibrobot simulate --schedule SCHEDULE.toml`: a drive whose amplitude and frequency change in
//! time. The file is a list of stages, each ending at an absolute time:
//!
//! ```toml
//! [[stage]]          # hold F = 100 N, omega = 30 rad/s until 3 s
//! until = 3.0
//! F = 100
//! omega = 30
//!
//! [[stage]]          # ramp omega up to 50 rad/s by 5 s (F unchanged)
//! until = 5.0
//! omega = 50
//! ramp = true
//!
//! [[stage]]          # switch the drive off
//! until = 8.0
//! F = 0
//! ```
//!
//! A stage without `ramp` (or with `ramp = false`) steps to its values and holds them; a key
//! left out keeps the value before; before the first stage the drive is the scenario's, after
//! the last one its values are held to `t_end`.

use std::path::Path;

use vibrobot_core::params::ParamSpec;
use vibrobot_core::run::schedule::{Change, Leg, Schedule, Stage};
use vibrobot_plot::{LinePlot, Series, Stack, Style};

use crate::input_file::{read_small, InputFileError};
use crate::output;

/// Why a schedule file cannot be used. All of these are the user's input to fix.
#[derive(Debug, thiserror::Error)]
pub enum ScheduleFileError {
    /// The file could not be read.
    #[error("cannot read schedule file `{path}`: {source}")]
    Read {
        /// File path as given.
        path: String,
        /// Underlying error.
        source: InputFileError,
    },
    /// Not valid TOML.
    #[error("schedule file `{path}` is not valid TOML: {message}")]
    Parse {
        /// File path as given.
        path: String,
        /// Parser message (with line and column).
        message: String,
    },
    /// Valid TOML, but not a schedule.
    #[error("schedule file `{path}`: {message}")]
    Shape {
        /// File path as given.
        path: String,
        /// What is wrong, naming the stage and key.
        message: String,
    },
    /// A schedule whose stages are out of order or out of their domains.
    #[error("schedule file `{path}`: {source}")]
    Invalid {
        /// File path as given.
        path: String,
        /// The stage and what it breaks.
        source: vibrobot_core::run::schedule::ScheduleError,
    },
}

/// Keys a stage may have.
const KEYS: &str = "until, F, omega, ramp";

/// Read and check a schedule file.
pub fn read(path: &Path) -> Result<Schedule, ScheduleFileError> {
    let shown = path.display().to_string();
    let text = read_small(path).map_err(|source| ScheduleFileError::Read {
        path: shown.clone(),
        source,
    })?;
    parse(&text, &shown)
}

/// Parse the text of a schedule file (`path` names it in messages).
pub fn parse(text: &str, path: &str) -> Result<Schedule, ScheduleFileError> {
    let shape = |message: String| ScheduleFileError::Shape {
        path: path.to_string(),
        message,
    };
    let table: toml::Table =
        text.parse()
            .map_err(|e: toml::de::Error| ScheduleFileError::Parse {
                path: path.to_string(),
                message: e.to_string(),
            })?;
    if let Some(other) = table.keys().find(|k| *k != "stage") {
        return Err(shape(format!(
            "unknown key `{other}`; a schedule is a list of [[stage]] tables"
        )));
    }
    let stages = match table.get("stage") {
        Some(toml::Value::Array(a)) => a,
        Some(_) => return Err(shape("`stage` must be a list of [[stage]] tables".into())),
        None => return Err(shape("no [[stage]] table".into())),
    };
    let mut out = Vec::with_capacity(stages.len());
    for (k, stage) in stages.iter().enumerate() {
        let n = k + 1;
        let toml::Value::Table(stage) = stage else {
            return Err(shape(format!("stage {n} is not a table")));
        };
        if let Some(other) = stage
            .keys()
            .find(|key| !KEYS.split(", ").any(|k| k == *key))
        {
            return Err(shape(format!(
                "stage {n}: unknown key `{other}`; a stage has {KEYS}"
            )));
        }
        let number = |key: &str| -> Result<Option<f64>, ScheduleFileError> {
            match stage.get(key) {
                None => Ok(None),
                Some(toml::Value::Float(f)) => Ok(Some(*f)),
                Some(toml::Value::Integer(i)) => Ok(Some(*i as f64)),
                Some(other) => Err(shape(format!(
                    "stage {n}: `{key}` = {other} is not a number"
                ))),
            }
        };
        let until = number("until")?.ok_or_else(|| {
            shape(format!(
                "stage {n}: `until` (the time the stage ends, s) is missing"
            ))
        })?;
        let change = match stage.get("ramp") {
            None | Some(toml::Value::Boolean(false)) => Change::Hold,
            Some(toml::Value::Boolean(true)) => Change::Ramp,
            Some(other) => {
                return Err(shape(format!(
                    "stage {n}: `ramp` = {other} must be true or false"
                )))
            }
        };
        out.push(Stage {
            until,
            force: number("F")?,
            omega: number("omega")?,
            change,
        });
    }
    Schedule::new(out).map_err(|source| ScheduleFileError::Invalid {
        path: path.to_string(),
        source,
    })
}

/// The schedule figure: the platform's mean speed over each drive cycle (`cycles`: the start
/// of each and the platform's position there; the run ends at `end = (t_end, x2_end)`) above
/// the drive's frequency and amplitude, on one time axis.
/// `amplitude` is the robot's `F` (its unit for the label), `None` where its drive has no
/// amplitude (then the panel is left out).
pub fn draw(
    dir: &Path,
    legs: &[Leg],
    cycles: &[(f64, f64)],
    end: (f64, f64),
    amplitude: Option<&ParamSpec>,
) -> anyhow::Result<Vec<String>> {
    let starts: Vec<f64> = cycles.iter().map(|c| c.0).collect();
    let x2: Vec<f64> = cycles.iter().map(|c| c.1).collect();
    // Mean speed over each cycle, drawn as a step over the cycle. The run's end closes the
    // last interval: a remainder shorter than a quarter of the cycle before it joins that
    // cycle, so that the panel spans the run without a spike from a sliver.
    let (mut ends, mut x) = (starts, x2);
    let n = ends.len();
    if n >= 2 && end.0 - ends[n - 1] < 0.25 * (ends[n - 1] - ends[n - 2]) {
        ends.pop();
        x.pop();
    }
    if end.0 > ends[ends.len() - 1] {
        ends.push(end.0);
        x.push(end.1);
    }
    let (mut t, mut v) = (Vec::new(), Vec::new());
    for k in 1..ends.len() {
        let speed = (x[k] - x[k - 1]) / (ends[k] - ends[k - 1]);
        t.extend([ends[k - 1], ends[k]]);
        v.extend([speed, speed]);
    }
    if t.is_empty() {
        return Ok(Vec::new());
    }
    // The drive: each span's ends (a step shows as a vertical jump).
    let (mut ts, mut omega, mut force) = (Vec::new(), Vec::new(), Vec::new());
    for s in legs {
        ts.extend([s.t0, s.t1]);
        omega.extend([s.omega.0, s.omega.1]);
        force.extend([s.force.0, s.force.1]);
    }
    let panel = |title, x_label, y_label, x, y| LinePlot {
        title,
        x_label,
        y_label,
        series: vec![Series { label: "", x, y }],
        points: vec![],
        style: Style::Lines,
        dashes: vec![],
    };
    let amplitude_label = amplitude.map(|s| format!("drive amplitude F, {}", s.unit));
    let mut panels = vec![
        panel(
            "Platform speed under the schedule (mean over each drive cycle) and the drive",
            "",
            "platform speed, m/s",
            &t,
            &v,
        ),
        panel(
            "",
            if amplitude_label.is_some() {
                ""
            } else {
                "time t, s"
            },
            "drive frequency omega, rad/s",
            &ts,
            &omega,
        ),
    ];
    if let Some(label) = &amplitude_label {
        panels.push(panel("", "time t, s", label, &ts, &force));
    }
    let stack = Stack { panels };
    output::save_figure(dir, "schedule", |path| stack.write(path))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_schedule_file_reads_into_stages() {
        let s = parse(
            "[[stage]]\nuntil = 3\nF = 100\nomega = 30.0\n\n[[stage]]\nuntil = 5.0\nomega = 50\nramp = true\n",
            "s.toml",
        )
        .unwrap();
        assert_eq!(
            s.stages(),
            &[
                Stage {
                    until: 3.0,
                    force: Some(100.0),
                    omega: Some(30.0),
                    change: Change::Hold
                },
                Stage {
                    until: 5.0,
                    force: None,
                    omega: Some(50.0),
                    change: Change::Ramp
                },
            ]
        );
    }

    #[test]
    fn errors_name_the_stage_and_key() {
        for (text, needle) in [
            (
                "[[stage]]\nuntil = 1\nfreq = 3\n",
                "stage 1: unknown key `freq`",
            ),
            ("[[stage]]\nF = 3\n", "stage 1: `until`"),
            ("[[stage]]\nuntil = 1\nF = \"big\"\n", "stage 1: `F`"),
            ("[[stage]]\nuntil = 1\nramp = 1\n", "`ramp`"),
            (
                "[[stage]]\nuntil = 2\n[[stage]]\nuntil = 1\n",
                "stage 2: `until` = 1",
            ),
            ("[[stage]]\nuntil = 2\nomega = 0\n", "`omega`"),
            ("speed = 3\n", "unknown key `speed`"),
            ("", "no [[stage]]"),
            ("[[stage]\n", "not valid TOML"),
        ] {
            let e = parse(text, "s.toml").unwrap_err().to_string();
            assert!(e.contains(needle) && e.contains("s.toml"), "{text:?}: {e}");
        }
    }
}
