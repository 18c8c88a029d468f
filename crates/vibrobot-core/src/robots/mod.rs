//! The robots of the library, each in a folder of its own, listed once in [`ROBOTS`].
//!
//! * [`two_mass`] — the paper's two-mass robot (`paper`, the default) and the same robot with
//!   a rear stop (`two-sided`): one model, two parameter tables.
//!
//! A new robot is a folder implementing [`crate::robot::RobotModel`] for its hybrid model and
//! [`crate::robot::Robot`] for its table, plus one line in [`ROBOTS`]; every command reaches it
//! by name.

pub mod two_mass;

use crate::error::ParamError;
use crate::robot::Robot;

/// Every robot of the library, the default first.
pub static ROBOTS: &[&'static dyn Robot] = &[&two_mass::PAPER, &two_mass::TWO_SIDED];

/// The robot of the embedded default scenario: the paper's.
pub fn default_robot() -> &'static dyn Robot {
    ROBOTS[0]
}

/// The robot named `name`.
pub fn by_name(name: &str) -> Result<&'static dyn Robot, ParamError> {
    ROBOTS
        .iter()
        .copied()
        .find(|r| r.name() == name)
        .ok_or_else(|| ParamError::UnknownModel {
            name: name.to_string(),
            known: names(),
        })
}

/// The robots' names, in the order of [`ROBOTS`].
pub fn names() -> Vec<&'static str> {
    ROBOTS.iter().map(|r| r.name()).collect()
}
