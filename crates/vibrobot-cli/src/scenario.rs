//! The scenario options of the command line: `--model`, a scenario file, `--set`, `--t-end`
//! and `--steady-periods` as clap arguments. The scenario is assembled by
//! [`vibrobot_input::scenario`] (the robot, its defaults < file < `--set`).

use vibrobot_core::Params;

pub use vibrobot_input::scenario::{assemble, overrides, parse_set, ScenarioError};

/// The scenario options shared by the commands that run many simulations: a file, `--set`
/// overrides, the simulated time and the steady-speed window.
#[derive(clap::Args, Debug, Clone)]
pub struct ScenarioArgs {
    /// Scenario file (TOML, keys as listed by `vibrobot params`; `model = "NAME"` picks the
    /// robot).
    pub scenario: Option<std::path::PathBuf>,
    #[command(flatten)]
    pub model: ModelArg,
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
        assemble(self.scenario.as_deref(), &self.sets(), self.model.name())
    }

    /// The `--set` overrides with `--t-end` as `t_end=S`.
    pub fn sets(&self) -> Vec<String> {
        overrides(&self.set, self.t_end)
    }
}

/// The robot of every command that simulates.
#[derive(clap::Args, Debug, Clone)]
pub struct ModelArg {
    /// Robot to simulate (as listed by `vibrobot models`) [default: the scenario's `model`,
    /// else paper].
    #[arg(long = "model", value_name = "NAME")]
    pub model: Option<String>,
}

impl ModelArg {
    /// The name given, if any.
    pub fn name(&self) -> Option<&str> {
        self.model.as_deref()
    }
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
