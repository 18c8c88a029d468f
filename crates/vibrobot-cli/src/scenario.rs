//! Scenario assembly: defaults < TOML file < `--set` overrides, validated once.

use std::path::Path;

use vibrobot_core::params::{self, Params};
use vibrobot_core::ParamError;

/// Why a scenario could not be assembled. All of these are the user's input to fix.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The scenario file could not be read.
    #[error("cannot read scenario file `{path}`: {source}")]
    Read {
        /// File path as given.
        path: String,
        /// Underlying error.
        source: std::io::Error,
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

/// Build the parameters from an optional TOML file and `KEY=VALUE` overrides.
pub fn assemble(file: Option<&Path>, sets: &[String]) -> Result<Params, ScenarioError> {
    let mut p = Params::default();
    if let Some(path) = file {
        let origin = format!("scenario file `{}`", path.display());
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Read {
            path: path.display().to_string(),
            source,
        })?;
        let table: toml::Table =
            text.parse()
                .map_err(|e: toml::de::Error| ScenarioError::Parse {
                    path: path.display().to_string(),
                    message: e.to_string(),
                })?;
        for (key, value) in &table {
            let v = match value {
                toml::Value::Float(f) => *f,
                toml::Value::Integer(i) => *i as f64,
                other => {
                    // An unknown key is the more useful message.
                    if params::spec(key).is_none() {
                        return Err(param_err(
                            &origin,
                            ParamError::UnknownKey { key: key.clone() },
                        ));
                    }
                    return Err(ScenarioError::NotNumber {
                        key: key.clone(),
                        value: other.to_string(),
                        origin,
                    });
                }
            };
            p.set(key, v).map_err(|e| param_err(&origin, e))?;
        }
    }
    let mut seen: Vec<(&'static str, &String)> = Vec::new();
    for s in sets {
        let (key, value) = parse_set(s)?;
        let origin = format!("--set {s}");
        if let Some(spec) = params::spec(key) {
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
            if params::spec(key).is_none() {
                param_err(
                    &origin,
                    ParamError::UnknownKey {
                        key: key.to_string(),
                    },
                )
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

/// The scenario options shared by the commands that run many simulations: a file, `--set`
/// overrides, the simulated time and the steady-speed window.
#[derive(clap::Args, Debug, Clone)]
pub struct ScenarioArgs {
    /// Scenario file (TOML, keys as listed by `vibrobot params`).
    pub scenario: Option<std::path::PathBuf>,
    /// Override a parameter: KEY=VALUE (repeatable; wins over the scenario file).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Simulated time of every run, s (same as --set t_end=S).
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub t_end: Option<f64>,
    /// Whole excitation periods at the end of each run for the steady speed [default: last half].
    #[arg(long, value_name = "N", allow_hyphen_values = true, value_parser = crate::count::count::<u32>)]
    pub steady_periods: Option<u32>,
}

impl ScenarioArgs {
    /// The base parameters (defaults < file < `--set` < `--t-end`).
    pub fn params(&self) -> Result<Params, ScenarioError> {
        assemble(self.scenario.as_deref(), &self.sets())
    }

    /// The `--set` overrides with `--t-end` as `t_end=S`.
    pub fn sets(&self) -> Vec<String> {
        overrides(&self.set, self.t_end)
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

/// Refuses a `--set` (or `--t-end`, given as `t_end=S`) of a key the command varies itself:
/// a key is either varied or set, never silently both. `how` names the varying option.
pub fn refuse_set_of_varied(sets: &[String], varied: &[&str], how: &str) -> anyhow::Result<()> {
    for s in sets {
        let key = parse_set(s)?.0;
        if varied.contains(&key) {
            anyhow::bail!(
                "`--set {s}` (or --t-end): `{key}` is varied by {how}; a key is either varied or set"
            );
        }
    }
    Ok(())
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
        let p = assemble(Some(&f), &["F=150".into()]).unwrap();
        assert_eq!((p.omega, p.force, p.m), (50.0, 150.0, 0.25));
    }

    #[test]
    fn errors_name_the_key() {
        for (set, key) in [
            ("omega=abc", "omega"),
            ("mass=1", "mass"),
            ("m=-1", "m"),
            ("F=nan", "F"),
        ] {
            let e = assemble(None, &[set.into()]).unwrap_err().to_string();
            assert!(e.contains(&format!("`{key}`")), "{e}");
        }
    }

    #[test]
    fn a_key_set_twice_is_refused() {
        let e = assemble(None, &["m=1".into(), "F=10".into(), " m =2".into()])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("`m` is set twice, by `--set m=1` and by `--set  m =2`"),
            "{e}"
        );
        // `--t-end` is `t_end=S` after the `--set`s.
        let sets = overrides(&["t_end=3".into()], Some(5.0));
        let e = assemble(None, &sets).unwrap_err().to_string();
        assert!(e.contains("`t_end` is set twice"), "{e}");
        assemble(None, &overrides(&["m=1".into()], Some(5.0))).unwrap();
    }
}
