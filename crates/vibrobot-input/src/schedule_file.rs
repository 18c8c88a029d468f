//! Schedule files (`vibrobot simulate --schedule SCHEDULE.toml`): a drive whose amplitude and
//! frequency change in time, read into a [`Schedule`]. The file is a list of stages, each
//! ending at an absolute time:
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

use vibrobot_core::run::schedule::{Change, Schedule, Stage};

use crate::input_file::{read_small, InputFileError};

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
