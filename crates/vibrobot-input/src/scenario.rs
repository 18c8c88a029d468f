//! Scenario assembly: the robot (`--model` < the file's `model`, default `paper`), then its
//! defaults < TOML file < `--set` overrides, validated once.

use std::path::Path;

use vibrobot_core::ParamError;
use vibrobot_core::Params;

use crate::input_file::{read_small, InputFileError};

/// Why a scenario could not be assembled. All of these are the user's input to fix.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The scenario file could not be read.
    #[error("cannot read scenario file `{path}`: {source}")]
    Read {
        /// File path as given.
        path: String,
        /// Underlying error.
        source: InputFileError,
    },
    /// The scenario file is not valid TOML.
    #[error("scenario file `{path}` is not valid TOML: {message}")]
    Parse {
        /// File path as given.
        path: String,
        /// Parser message (with line and column).
        message: String,
    },
    /// A key's value is not a number.
    #[error("parameter `{key}` = {value} in {origin} is not a number")]
    NotNumber {
        /// Parameter key.
        key: String,
        /// The value as written.
        value: String,
        /// Where it came from (file or `--set`).
        origin: String,
    },
    /// A parameter is set twice on the command line.
    #[error("`{key}` is set twice, by `{first}` and by `{second}`{}; set each parameter once", if *.key == "t_end" { " (`--t-end S` sets t_end=S)" } else { "" })]
    Twice {
        /// Parameter key.
        key: &'static str,
        /// The first setting.
        first: String,
        /// The second.
        second: String,
    },
    /// The file's `model` is not a robot's name.
    #[error("`model` = {value} in {origin} must be the name of a robot (a string, as listed by `vibrobot models`)")]
    NotModel {
        /// The value as written.
        value: String,
        /// The file.
        origin: String,
    },
    /// A `--set` argument is not `KEY=VALUE`.
    #[error("`--set {0}` must have the form KEY=VALUE (for example `--set omega=50`)")]
    BadSet(String),
    /// A parameter is unknown or out of its domain.
    #[error("{origin}: {source}")]
    Param {
        /// Where it came from.
        origin: String,
        /// The parameter error (names the key, the value and what is allowed).
        source: ParamError,
    },
}

/// The key of a scenario file that names the robot.
pub const MODEL_KEY: &str = "model";

/// Parse the text of a scenario file as a TOML table (`path` names the file in messages).
fn parse_table(text: &str, path: &str) -> Result<toml::Table, ScenarioError> {
    text.parse()
        .map_err(|e: toml::de::Error| ScenarioError::Parse {
            path: path.to_string(),
            message: e.to_string(),
        })
}

/// The robot's defaults: `model` (`--model`) where given, else the file's `model = "NAME"`,
/// else the default robot.
fn robot_defaults(
    table: Option<&toml::Table>,
    origin: &str,
    model: Option<&str>,
) -> Result<Params, ScenarioError> {
    if let Some(name) = model {
        return Params::of(name).map_err(|e| param_err(&format!("--model {name}"), e));
    }
    match table.and_then(|t| t.get(MODEL_KEY)) {
        None => Ok(Params::default()),
        Some(toml::Value::String(name)) => Params::of(name).map_err(|e| param_err(origin, e)),
        Some(other) => Err(ScenarioError::NotModel {
            value: other.to_string(),
            origin: origin.to_string(),
        }),
    }
}

/// Build the parameters of the robot `model` (or the file's, or the default) from an optional
/// TOML file and `KEY=VALUE` overrides.
pub fn assemble(
    file: Option<&Path>,
    sets: &[String],
    model: Option<&str>,
) -> Result<Params, ScenarioError> {
    let Some(path) = file else {
        return assemble_table(None, "", sets, model);
    };
    let shown = path.display().to_string();
    let text = read_small(path).map_err(|source| ScenarioError::Read {
        path: shown.clone(),
        source,
    })?;
    assemble_text(&text, &shown, sets, model)
}

/// [`assemble`] from the text of a scenario file, without the file system: `path` names the
/// file in messages, as [`assemble`] names the file it read.
pub fn assemble_text(
    text: &str,
    path: &str,
    sets: &[String],
    model: Option<&str>,
) -> Result<Params, ScenarioError> {
    let table = parse_table(text, path)?;
    let origin = format!("scenario file `{path}`");
    assemble_table(Some(&table), &origin, sets, model)
}

/// [`assemble`] from the file's table, if any (`origin` names the file in messages).
fn assemble_table(
    table: Option<&toml::Table>,
    origin: &str,
    sets: &[String],
    model: Option<&str>,
) -> Result<Params, ScenarioError> {
    let mut p = robot_defaults(table, origin, model)?;
    if let Some(table) = table {
        for (key, value) in table.iter().filter(|(k, _)| *k != MODEL_KEY) {
            let v = match value {
                toml::Value::Float(f) => *f,
                toml::Value::Integer(i) => *i as f64,
                other => {
                    // An unknown key is the more useful message.
                    if p.spec(key).is_none() {
                        return Err(param_err(origin, p.unknown(key)));
                    }
                    return Err(ScenarioError::NotNumber {
                        key: key.clone(),
                        value: other.to_string(),
                        origin: origin.to_string(),
                    });
                }
            };
            p.set(key, v).map_err(|e| param_err(origin, e))?;
        }
    }
    let mut seen: Vec<(&'static str, &String)> = Vec::new();
    for s in sets {
        let (key, value) = parse_set(s)?;
        let origin = format!("--set {s}");
        if let Some((_, spec)) = p.spec(key) {
            if let Some((_, first)) = seen.iter().find(|(k, _)| *k == spec.key) {
                return Err(ScenarioError::Twice {
                    key: spec.key,
                    first: format!("--set {first}"),
                    second: origin,
                });
            }
            seen.push((spec.key, s));
        }
        let v: f64 = value.trim().parse().map_err(|_| {
            if p.spec(key).is_none() {
                param_err(&origin, p.unknown(key))
            } else {
                ScenarioError::NotNumber {
                    key: key.to_string(),
                    value: value.to_string(),
                    origin: origin.clone(),
                }
            }
        })?;
        p.set(key.trim(), v).map_err(|e| param_err(&origin, e))?;
    }
    Ok(p)
}

fn param_err(origin: &str, source: ParamError) -> ScenarioError {
    ScenarioError::Param {
        origin: origin.to_string(),
        source,
    }
}

/// Split `KEY=VALUE`.
pub fn parse_set(s: &str) -> Result<(&str, &str), ScenarioError> {
    match s.split_once('=') {
        Some((k, v)) if !k.trim().is_empty() => Ok((k.trim(), v)),
        _ => Err(ScenarioError::BadSet(s.to_string())),
    }
}

/// `--set` overrides followed by `--t-end S` as `t_end=S` ([`assemble`] refuses a key set
/// twice).
pub fn overrides(set: &[String], t_end: Option<f64>) -> Vec<String> {
    let mut sets = set.to_vec();
    if let Some(t) = t_end {
        sets.push(format!("t_end={t}"));
    }
    sets
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_overrides_file_overrides_defaults() {
        let dir = std::env::temp_dir().join(format!("vibrobot-scn-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("s.toml");
        std::fs::write(&f, "omega = 50\nF = 300.0\n").unwrap();
        let p = assemble(Some(&f), &["F=150".into()], None).unwrap();
        let get = |k| p.get(k).unwrap();
        assert_eq!((get("omega"), get("F"), get("m")), (50.0, 150.0, 0.25));
    }

    #[test]
    fn a_scenario_text_assembles_as_its_file_does() {
        let p =
            assemble_text("omega = 50\nF = 300.0\n", "s.toml", &["F=150".into()], None).unwrap();
        let get = |k| p.get(k).unwrap();
        assert_eq!((get("omega"), get("F"), get("m")), (50.0, 150.0, 0.25));
        let e = assemble_text("omega = \"fast\"\n", "s.toml", &[], None)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("`omega`") && e.contains("scenario file `s.toml`"),
            "{e}"
        );
        let e = assemble_text("omega = [\n", "s.toml", &[], None)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("scenario file `s.toml` is not valid TOML"),
            "{e}"
        );
    }

    #[test]
    fn errors_name_the_key() {
        for (set, key) in [
            ("omega=abc", "omega"),
            ("mass=1", "mass"),
            ("m=-1", "m"),
            ("F=nan", "F"),
        ] {
            let e = assemble(None, &[set.into()], None).unwrap_err().to_string();
            assert!(e.contains(&format!("`{key}`")), "{e}");
        }
    }

    #[test]
    fn a_key_set_twice_is_refused() {
        let e = assemble(None, &["m=1".into(), "F=10".into(), " m =2".into()], None)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("`m` is set twice, by `--set m=1` and by `--set  m =2`"),
            "{e}"
        );
        // `--t-end` is `t_end=S` after the `--set`s.
        let sets = overrides(&["t_end=3".into()], Some(5.0));
        let e = assemble(None, &sets, None).unwrap_err().to_string();
        assert!(e.contains("`t_end` is set twice"), "{e}");
        assemble(None, &overrides(&["m=1".into()], Some(5.0)), None).unwrap();
    }

    #[test]
    fn the_model_comes_from_the_flag_then_the_file() {
        let dir = std::env::temp_dir().join(format!("vibrobot-model-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("s.toml");
        std::fs::write(&f, "model = \"two-sided\"\nc2 = 500\n").unwrap();
        let p = assemble(Some(&f), &[], None).unwrap();
        assert_eq!((p.robot().name(), p.get("c2")), ("two-sided", Some(500.0)));
        // A key of another robot names the key and the robot.
        let e = assemble(Some(&f), &[], Some("paper"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("`c2`") && e.contains("`paper`"), "{e}");
        let e = assemble(None, &[], Some("three-sided"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("three-sided") && e.contains("two-sided"), "{e}");
    }
}
