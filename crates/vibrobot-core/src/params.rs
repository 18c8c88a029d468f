//! Parameters: one validated set of values for one robot, read through the robot's table.
//!
//! Every robot of the library ([`crate::robots`]) publishes a table of [`ParamSpec`]s — each
//! parameter's key (the symbol used by scenario files, `--set`, Python keyword arguments),
//! meaning, default, unit, allowed values and group — so that front ends never repeat it.
//! [`Params`] holds one value per entry of its robot's table, in the table's order, and is
//! checked key by key on every [`Params::set`] and as a whole by the robot
//! ([`crate::robot::Robot::check`]).
//!
//! Every table ends with `t_end` (the simulated time, a run setting rather than a property of
//! the robot), and every robot is driven by a force `F·sin(ω·t + ξ)` with the keys `F`,
//! `omega` and `xi`, which schedules and the speed map vary.

use crate::error::ParamError;
use crate::robot::Robot;

/// The most parameters a robot may have.
pub const MAX_PARAMS: usize = 32;

/// The key of the simulated time, the last entry of every table.
pub const T_END: &str = "t_end";
/// The keys of the drive `F·sin(ω·t + ξ)`: amplitude, circular frequency, initial phase.
pub const DRIVE_KEYS: [&str; 3] = ["F", "omega", "xi"];

/// What values a parameter accepts (beyond being finite).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Domain {
    /// Any finite number.
    Any,
    /// Strictly positive.
    Positive,
    /// Zero or positive.
    NonNegative,
    /// In the half-open interval (0, 1].
    UnitInterval,
}

impl Domain {
    /// Whether `v` lies in the domain (NaN and infinities never do).
    pub fn contains(self, v: f64) -> bool {
        v.is_finite()
            && match self {
                Domain::Any => true,
                Domain::Positive => v > 0.0,
                Domain::NonNegative => v >= 0.0,
                Domain::UnitInterval => v > 0.0 && v <= 1.0,
            }
    }

    /// Human description used in error messages.
    pub fn describe(self) -> &'static str {
        match self {
            Domain::Any => "a finite number",
            Domain::Positive => "a finite number > 0",
            Domain::NonNegative => "a finite number >= 0",
            Domain::UnitInterval => "a number in (0, 1]",
        }
    }
}

/// What part of the robot (or of the run) a parameter describes, for grouped listings.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Group {
    /// Masses.
    Bodies,
    /// Springs, dampers and stops.
    Springs,
    /// The drive `F·sin(ω·t + ξ)`.
    Drive,
    /// Friction and gravity.
    Friction,
    /// The initial state.
    Initial,
    /// The run (its length).
    Run,
}

impl Group {
    /// Every group, in the order of a listing.
    pub const ALL: [Group; 6] = [
        Group::Bodies,
        Group::Springs,
        Group::Drive,
        Group::Friction,
        Group::Initial,
        Group::Run,
    ];

    /// Heading of the group.
    pub fn title(self) -> &'static str {
        match self {
            Group::Bodies => "bodies",
            Group::Springs => "springs and stops",
            Group::Drive => "drive",
            Group::Friction => "friction",
            Group::Initial => "initial state",
            Group::Run => "run",
        }
    }
}

/// Description of one parameter: its key, meaning, default, unit and allowed values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamSpec {
    /// Key (the paper's symbol) used in scenario files and `--set`.
    pub key: &'static str,
    /// What it means.
    pub meaning: &'static str,
    /// Default value (for the paper's robot, the paper's input data).
    pub default: f64,
    /// SI unit, `-` for dimensionless.
    pub unit: &'static str,
    /// Allowed values.
    pub domain: Domain,
    /// What it describes.
    pub group: Group,
}

impl ParamSpec {
    /// Whether `value` is allowed, as the error [`Params::set`] gives where it is not.
    pub fn check(&self, value: f64) -> Result<(), ParamError> {
        if self.domain.contains(value) {
            Ok(())
        } else {
            Err(ParamError::OutOfDomain {
                key: self.key,
                value,
                expected: self.domain.describe(),
            })
        }
    }
}

/// The description of `key` in the first robot's table that has it ([`crate::robots::ROBOTS`]).
/// A key means the same, with the same unit and domain, in every robot that has it (a test
/// holds every table to this), so a key can be parsed before the robot is known; whether the
/// chosen robot has it is [`Params::spec`]'s to say.
pub fn library_spec(key: &str) -> Option<&'static ParamSpec> {
    crate::robots::ROBOTS
        .iter()
        .find_map(|r| r.table().iter().find(|s| s.key == key))
}

/// Every key of the library's robots, each once, in the order of their tables.
pub fn library_keys() -> Vec<&'static str> {
    let mut keys: Vec<&'static str> = Vec::new();
    for robot in crate::robots::ROBOTS {
        for s in robot.table() {
            if !keys.contains(&s.key) {
                keys.push(s.key);
            }
        }
    }
    keys
}

/// One robot's parameter values, in the order of its table.
#[derive(Clone, Copy)]
pub struct Params {
    robot: &'static dyn Robot,
    values: [f64; MAX_PARAMS],
}

impl Default for Params {
    /// The default robot (the paper's) with its defaults: the embedded default scenario.
    fn default() -> Self {
        Params::new(crate::robots::default_robot())
    }
}

impl PartialEq for Params {
    fn eq(&self, other: &Self) -> bool {
        self.robot.name() == other.robot.name() && self.values == other.values
    }
}

impl std::fmt::Debug for Params {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut m = f.debug_map();
        m.entry(&"model", &self.robot.name());
        for (spec, v) in self.iter() {
            m.entry(&spec.key, &v);
        }
        m.finish()
    }
}

impl Params {
    /// `robot` with its defaults.
    pub fn new(robot: &'static dyn Robot) -> Params {
        let table = robot.table();
        assert!(
            table.len() <= MAX_PARAMS && table.last().map(|s| s.key) == Some(T_END),
            "a robot's table holds at most {MAX_PARAMS} parameters and ends with `{T_END}`"
        );
        let mut values = [0.0; MAX_PARAMS];
        for (v, spec) in values.iter_mut().zip(table) {
            *v = spec.default;
        }
        Params { robot, values }
    }

    /// The robot named `name` ([`crate::robots::by_name`]) with its defaults.
    pub fn of(name: &str) -> Result<Params, ParamError> {
        crate::robots::by_name(name).map(Params::new)
    }

    /// The robot these values are for.
    pub fn robot(&self) -> &'static dyn Robot {
        self.robot
    }

    /// The robot's table.
    pub fn table(&self) -> &'static [ParamSpec] {
        self.robot.table()
    }

    /// The position and description of `key` in the robot's table.
    pub fn spec(&self, key: &str) -> Option<(usize, &'static ParamSpec)> {
        self.table().iter().enumerate().find(|(_, s)| s.key == key)
    }

    /// The error for a key this robot does not have.
    pub fn unknown(&self, key: &str) -> ParamError {
        ParamError::UnknownKey {
            key: key.to_string(),
            robot: self.robot.name(),
            known: self.table().iter().map(|s| s.key).collect(),
        }
    }

    /// Set one parameter by key, checking the key and the value's domain.
    pub fn set(&mut self, key: &str, value: f64) -> Result<(), ParamError> {
        let (i, spec) = self.spec(key).ok_or_else(|| self.unknown(key))?;
        spec.check(value)?;
        self.values[i] = value;
        Ok(())
    }

    /// Read one parameter by key.
    pub fn get(&self, key: &str) -> Option<f64> {
        self.spec(key).map(|(i, _)| self.values[i])
    }

    /// The values in table order.
    pub fn values(&self) -> &[f64] {
        &self.values[..self.table().len()]
    }

    /// Every parameter with its value, in table order.
    pub fn iter(&self) -> impl Iterator<Item = (&'static ParamSpec, f64)> + '_ {
        self.table().iter().zip(self.values().iter().copied())
    }

    /// The simulated time, s.
    pub fn t_end(&self) -> f64 {
        self.values[self.table().len() - 1]
    }

    /// The same parameters with the simulated time `t_end` (unchecked: see
    /// [`Params::validate`]).
    pub fn with_t_end(mut self, t_end: f64) -> Params {
        self.values[self.table().len() - 1] = t_end;
        self
    }

    /// The same parameters with `key` set to `value`, unchecked (for values a study derives
    /// from checked ones, such as the drive of a schedule's stage); `None` where the robot has
    /// no such key.
    pub fn with(mut self, key: &str, value: f64) -> Option<Params> {
        let (i, _) = self.spec(key)?;
        self.values[i] = value;
        Some(self)
    }

    /// The same parameters with each `(key, value)` set ([`Params::set`]).
    pub fn with_values(mut self, pairs: &[(&str, f64)]) -> Result<Params, ParamError> {
        for &(key, value) in pairs {
            self.set(key, value)?;
        }
        Ok(self)
    }

    /// A drive parameter (`F`, `omega`, `xi`), which every robot has.
    pub fn drive(&self, key: &str) -> f64 {
        debug_assert!(DRIVE_KEYS.contains(&key));
        self.get(key).expect("every robot has the drive's keys")
    }

    /// Excitation period 2π/ω, s.
    pub fn period(&self) -> f64 {
        std::f64::consts::TAU / self.drive("omega")
    }

    /// Check every field ([`Params::validate_fields`]), then the robot's checks of the values
    /// together ([`Robot::check`]).
    pub fn validate(&self) -> Result<(), ParamError> {
        self.validate_fields()?;
        self.robot.check(self)
    }

    /// Check every field's domain.
    pub fn validate_fields(&self) -> Result<(), ParamError> {
        self.iter().try_for_each(|(spec, v)| spec.check(v))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_and_get_round_trip_every_key_of_every_robot() {
        for robot in crate::robots::ROBOTS {
            let mut p = Params::new(*robot);
            let keys: Vec<_> = p.table().iter().map(|s| s.key).collect();
            for (i, key) in keys.iter().enumerate() {
                let v = 0.5 + i as f64 * 0.01;
                p.set(key, v).unwrap();
                assert_eq!(p.get(key), Some(v), "{}: {key}", robot.name());
            }
            assert_eq!(p.t_end(), p.get(T_END).unwrap());
        }
    }

    #[test]
    fn every_table_ends_with_t_end_and_has_the_drive() {
        for robot in crate::robots::ROBOTS {
            let p = Params::new(*robot);
            assert_eq!(p.table().last().unwrap().key, T_END, "{}", robot.name());
            for key in DRIVE_KEYS {
                assert!(p.get(key).is_some(), "{}: {key}", robot.name());
            }
            p.validate().unwrap();
        }
    }

    #[test]
    fn a_key_means_the_same_in_every_robot() {
        for robot in crate::robots::ROBOTS {
            for spec in robot.table() {
                assert_eq!(library_spec(spec.key), Some(spec), "{}", robot.name());
            }
        }
    }

    #[test]
    fn bad_values_name_the_key() {
        let mut p = Params::default();
        for (key, v) in [
            ("m", 0.0),
            ("c", -1.0),
            ("ratio", 1.5),
            ("ratio", 0.0),
            ("omega", f64::NAN),
            ("F", f64::INFINITY),
        ] {
            let e = p.set(key, v).unwrap_err().to_string();
            assert!(e.contains(&format!("`{key}`")), "{e}");
        }
        let e = p.set("mass", 1.0).unwrap_err().to_string();
        assert!(e.contains("mass") && e.contains("omega"), "{e}");
    }

    #[test]
    fn a_key_of_another_robot_names_the_key_and_the_robot() {
        let e = Params::default().set("c2", 10.0).unwrap_err().to_string();
        assert!(e.contains("`c2`") && e.contains("`paper`"), "{e}");
        let mut p = Params::of("two-sided").unwrap();
        p.set("c2", 10.0).unwrap();
        assert_eq!(p.get("c2"), Some(10.0));
    }
}
