//! Typed errors of the core library. Every variant carries what a user needs to fix the input:
//! the key or option, the offending value, and what is allowed; or where (t, mode) a run failed.

use thiserror::Error;
pub use vibrobot_hybrid::error::RunError;

/// A number as a message shows it: plainly (`100`, `0.05`), or in scientific notation where
/// plain digits would run long (`1e308`, `1e-20`).
#[derive(Clone, Copy, Debug)]
pub struct Num(pub f64);

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let a = self.0.abs();
        if a != 0.0 && a.is_finite() && !(1e-6..1e16).contains(&a) {
            write!(f, "{:e}", self.0)
        } else {
            write!(f, "{}", self.0)
        }
    }
}

/// A number a message derives (not one the user gave), to four significant digits: `0.2391`,
/// `3.031e21`, `8.882e-16`.
#[derive(Clone, Copy, Debug)]
pub struct Sig(pub f64);

impl std::fmt::Display for Sig {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let a = self.0.abs();
        if a == 0.0 || !a.is_finite() {
            return write!(f, "{}", self.0);
        }
        if !(1e-3..1e6).contains(&a) {
            return write!(f, "{:.3e}", self.0);
        }
        let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
        let text = format!("{:.*}", decimals, self.0);
        let text = if text.contains('.') {
            text.trim_end_matches('0').trim_end_matches('.')
        } else {
            &text
        };
        f.write_str(text)
    }
}

/// A front end, for the spelling of options in messages: the command line writes
/// `--steady-periods 3` and names the option `steady-periods`, Python writes
/// `steady_periods=3`. The core names options in snake case (`steady_periods`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrontEnd {
    /// The `vibrobot` command line.
    Cli,
    /// The Python package (keyword arguments).
    Python,
    /// The browser app (the form's fields, named by their keys).
    Web,
}

impl FrontEnd {
    /// The option `name` (snake case) as this front end names it in a message:
    /// `steady-periods` on the command line, `steady_periods` in Python.
    pub fn name(self, name: &str) -> String {
        match self {
            FrontEnd::Cli => name.replace('_', "-"),
            FrontEnd::Python | FrontEnd::Web => name.to_string(),
        }
    }

    /// The message of an option `name` whose `value` is not allowed, with what is.
    pub fn bad_option(self, name: &str, value: f64, expected: &str) -> String {
        format!(
            "option `{}` = {} is not allowed: expected {expected}",
            self.name(name),
            Num(value)
        )
    }
}

/// A parameter or option that cannot be used.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ParamError {
    /// The key is not one of the model's parameters.
    #[error("unknown parameter `{key}` for the robot `{robot}`; its parameters: {}", known.join(", "))]
    UnknownKey {
        /// The key as given.
        key: String,
        /// The robot's name.
        robot: &'static str,
        /// The robot's keys.
        known: Vec<&'static str>,
    },
    /// No robot of the library has this name.
    #[error("unknown model `{name}`; the models: {}", known.join(", "))]
    UnknownModel {
        /// The name as given.
        name: String,
        /// The library's robots.
        known: Vec<&'static str>,
    },
    /// The value is outside what the parameter allows.
    #[error("parameter `{key}` = {} is not allowed: expected {expected}", Num(*.value))]
    OutOfDomain {
        /// The parameter's key.
        key: &'static str,
        /// The offending value.
        value: f64,
        /// What is allowed.
        expected: &'static str,
    },
    /// The value is allowed alone but not with the others (the message says why).
    #[error("parameter `{key}` = {} is not allowed: expected {expected}", Num(*.value))]
    Combination {
        /// The parameter's key.
        key: &'static str,
        /// The offending value.
        value: f64,
        /// What is allowed with the other parameters, and why.
        expected: String,
    },
    /// An integration method that the robot's model does not support.
    #[error("the method `{method}` does not apply to the robot `{robot}`: {why}")]
    MethodNotApplicable {
        /// The method's name.
        method: &'static str,
        /// The robot's name.
        robot: &'static str,
        /// Why, and what to use instead.
        why: &'static str,
    },
    /// A run option (not a model parameter) is invalid.
    #[error("{}", self.message(FrontEnd::Cli))]
    BadOption {
        /// The option's name, in snake case (each front end spells it: [`FrontEnd::name`]).
        name: &'static str,
        /// The offending value.
        value: f64,
        /// What is allowed.
        expected: String,
    },
}

impl ParamError {
    /// The message with options spelled as `front` spells them (parameters are spelled alike
    /// everywhere).
    pub fn message(&self, front: FrontEnd) -> String {
        match self {
            ParamError::BadOption {
                name,
                value,
                expected,
            } => front.bad_option(name, *value, expected),
            other => other.to_string(),
        }
    }

    /// The parameter's key or the option's name (snake case) the error is about; `model` for
    /// a robot that does not exist.
    pub fn field(&self) -> String {
        match self {
            ParamError::UnknownKey { key, .. } => key.clone(),
            ParamError::UnknownModel { .. } => "model".to_string(),
            ParamError::OutOfDomain { key, .. } | ParamError::Combination { key, .. } => {
                key.to_string()
            }
            ParamError::BadOption { name, .. } => name.to_string(),
            ParamError::MethodNotApplicable { .. } => "method".to_string(),
        }
    }
}

/// A run that could not be completed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SimError {
    /// Invalid input.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// The integrator could not finish the run (Zeno behaviour, step-size underflow, the step
    /// limit, a non-finite state).
    #[error(transparent)]
    Run(#[from] RunError),
}

impl SimError {
    /// The message with options spelled as `front` spells them.
    pub fn message(&self, front: FrontEnd) -> String {
        match self {
            SimError::Param(p) => p.message(front),
            SimError::Run(r) => r.to_string(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derived_numbers_show_four_significant_digits() {
        for (v, text) in [
            (0.2391304347826087, "0.2391"),
            (5.0, "5"),
            (3.031338391850114e21, "3.031e21"),
            (8.881784197001252e-16, "8.882e-16"),
            (-123.456, "-123.5"),
            (1234.5678, "1235"),
            (0.0, "0"),
        ] {
            assert_eq!(Sig(v).to_string(), text, "{v}");
        }
    }
}
