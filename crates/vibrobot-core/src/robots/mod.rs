//! The robots of the library, each in a folder of its own, listed once in [`ROBOTS`], and the
//! runs of any of them by name.
//!
//! * [`two_mass`] — the paper's two-mass robot (`paper`, the default), the same robot with
//!   a rear stop (`two-sided`), and with nonlinear springs and contacts and static and
//!   direction-dependent friction (`nonlinear`): one model, three parameter tables.
//! * [`two_body`] — two bodies on the ground joined by a spring: the paper's Fig. 1b
//!   (`anisotropic`: a drive force between them, friction that differs forwards and
//!   backwards) and Fig. 1c (`rotors`: an unbalanced rotor on each body).
//! * [`jumping`] — the paper's Fig. 1a: a body on inclined elastic legs, jumping along the
//!   support in stance and flight phases.
//! * [`electromagnetic`] — the paper's robot driven by an electromagnet whose coil current is
//!   a state, fed by a voltage supply.
//!
//! A new robot is a folder implementing [`crate::run::RobotModel`] for its hybrid model and
//! [`Robot`] for its table, plus its `pub mod` line and its [`Entry`] in [`ROBOTS`], which
//! pairs it with the pipeline of its model; every command reaches it by name. [`run`] is the one entry of every run: it
//! checks the request ([`crate::run::checked`]) and hands it to the robot's pipeline.

pub mod electromagnetic;
pub mod jumping;
pub mod two_body;
pub mod two_mass;

use crate::error::{ParamError, SimError};
use crate::params::ParamSpec;
use crate::robot::{Params, Robot};
use crate::run::measure::{MeasureSet, Summary};
use crate::run::record::RowSink;
use crate::run::schedule::Leg;
use crate::run::{checked, pipeline, RunOptions, RunOutput, RunRequest, Watch};
use vibrobot_hybrid::integrate::RunStats;

/// A run of a checked request over its drive's legs: a robot's pipeline
/// ([`crate::run::pipeline`] over its model type).
pub type Runner = fn(
    &RunRequest,
    &[Leg],
    Option<&mut dyn Watch>,
    Option<&mut dyn RowSink>,
) -> Result<RunOutput, SimError>;

/// The monodromy of a checked request over its drive's legs
/// ([`crate::run::variational::monodromy`] over a model type).
pub type Monodromy = fn(&RunRequest, &[Leg]) -> Result<Vec<Vec<f64>>, SimError>;

/// A robot of the library and the pipeline of its model.
pub struct Entry {
    /// The robot.
    pub robot: &'static dyn Robot,
    /// Its runs.
    pub run: Runner,
    /// Its runs' monodromy matrices.
    pub monodromy: Monodromy,
}

/// An [`Entry`] of `$robot` whose model is `$model` with `$dim` state components.
macro_rules! entry {
    ($robot:expr, $model:ty, $dim:expr) => {
        Entry {
            robot: &$robot,
            run: pipeline::<{ $dim }, 2, $model>,
            monodromy: monodromy_of::<{ $dim }, 2, $model>,
        }
    };
}

/// Every robot of the library, the default first.
pub static ROBOTS: &[Entry] = &[
    entry!(two_mass::PAPER, two_mass::TwoMass, two_mass::DIM),
    entry!(two_mass::TWO_SIDED, two_mass::TwoMass, two_mass::DIM),
    entry!(two_mass::NONLINEAR, two_mass::TwoMass, two_mass::DIM),
    entry!(two_body::ANISOTROPIC, two_body::TwoBody, two_body::DIM),
    entry!(two_body::ROTORS, two_body::TwoBody, two_body::DIM),
    entry!(jumping::JUMPING, jumping::Jumping, jumping::DIM),
    entry!(
        electromagnetic::ELECTROMAGNETIC,
        electromagnetic::Electromagnetic,
        electromagnetic::DIM
    ),
];

/// The library's robots, in the order of [`ROBOTS`].
pub fn all() -> impl Iterator<Item = &'static dyn Robot> {
    ROBOTS.iter().map(|e| e.robot)
}

/// The robot of the embedded default scenario: the paper's.
pub fn default_robot() -> &'static dyn Robot {
    ROBOTS[0].robot
}

/// The robot named `name`.
pub fn by_name(name: &str) -> Result<&'static dyn Robot, ParamError> {
    all()
        .find(|r| r.name() == name)
        .ok_or_else(|| ParamError::UnknownModel {
            name: name.to_string(),
            known: names(),
        })
}

/// The robots' names, in the order of [`ROBOTS`].
pub fn names() -> Vec<&'static str> {
    all().map(|r| r.name()).collect()
}

impl Default for Params {
    /// The default robot (the paper's) with its defaults: the embedded default scenario.
    fn default() -> Self {
        Params::new(default_robot())
    }
}

impl Params {
    /// The robot named `name` ([`by_name`]) with its defaults.
    pub fn of(name: &str) -> Result<Params, ParamError> {
        by_name(name).map(Params::new)
    }
}

/// The library's entry of `robot`.
fn entry_of(robot: &dyn Robot) -> &'static Entry {
    ROBOTS
        .iter()
        // By name, which is unique in the library (tested): robots without data are
        // zero-sized statics, which may share an address.
        .find(|e| e.robot.name() == robot.name())
        .expect("a robot of the library")
}

/// Check `request` and run it on its robot's pipeline; `watch` may stop the run.
pub fn run(request: &RunRequest, watch: Option<&mut dyn Watch>) -> Result<RunOutput, SimError> {
    let entry = entry_of(request.params.robot());
    checked(request, |legs| (entry.run)(request, legs, watch, None))
}

/// As [`run`], with the recording that `request.record` asks for streamed into `sink` row by
/// row ([`RowSink`]) instead of kept: memory does not grow with the run's length, and
/// [`RunOutput::trajectory`] is `None`. Where the run fails, the sink holds the rows up to the
/// failure.
pub fn run_streaming(
    request: &RunRequest,
    sink: &mut dyn RowSink,
    watch: Option<&mut dyn Watch>,
) -> Result<RunOutput, SimError> {
    let entry = entry_of(request.params.robot());
    checked(request, |legs| {
        (entry.run)(request, legs, watch, Some(sink))
    })
}

/// The monodromy of a run of `params` with `options` from the variational equations
/// ([`crate::run::variational`]): `∂(start keys at t_end)/∂(start keys at 0)`, one row per
/// start key ([`Robot::start_keys`]).
pub fn monodromy(params: &Params, options: &RunOptions) -> Result<Vec<Vec<f64>>, SimError> {
    let request = RunRequest::new(*params, *options);
    let entry = entry_of(params.robot());
    checked(&request, |legs| (entry.monodromy)(&request, legs))
}

fn monodromy_of<const N: usize, const K: usize, M: crate::run::RobotModel<N, K>>(
    request: &RunRequest,
    legs: &[Leg],
) -> Result<Vec<Vec<f64>>, SimError> {
    crate::run::variational::monodromy::<N, K, M>(request, legs)
}

/// Simulate the robot with `params`, measuring the run.
pub fn simulate(params: &Params, options: &RunOptions) -> Result<Summary, SimError> {
    simulate_with_stats(params, options).map(|(s, _)| s)
}

/// As [`simulate`], taking only the measurements of `set` (the others are NaN): for studies
/// that read only some. The measurements taken are those of [`simulate`], bit for bit.
pub fn simulate_measuring(
    params: &Params,
    options: &RunOptions,
    set: MeasureSet,
) -> Result<Summary, SimError> {
    let request = RunRequest {
        measure: set,
        ..RunRequest::new(*params, *options)
    };
    run(&request, None).map(|o| o.summary)
}

/// As [`simulate`], also returning the integrator's statistics.
pub fn simulate_with_stats(
    params: &Params,
    options: &RunOptions,
) -> Result<(Summary, RunStats), SimError> {
    run(&RunRequest::new(*params, *options), None).map(|o| (o.summary, o.stats))
}

/// The description of `key` in the first robot's table that has it ([`ROBOTS`]).
/// A key means the same, with the same unit and domain, in every robot that has it (a test
/// holds every table to this), so a key can be parsed before the robot is known; whether the
/// chosen robot has it is [`Params::spec`]'s to say.
pub fn library_spec(key: &str) -> Option<&'static ParamSpec> {
    all().find_map(|r| r.table().iter().find(|s| s.key == key))
}

/// Every key of the library's robots, each once, in the order of their tables.
pub fn library_keys() -> Vec<&'static str> {
    let mut keys: Vec<&'static str> = Vec::new();
    for robot in all() {
        for s in robot.table() {
            if !keys.contains(&s.key) {
                keys.push(s.key);
            }
        }
    }
    keys
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::{DRIVE_DOMAINS, DRIVE_KEYS, T_END};

    #[test]
    fn names_are_unique_and_each_robot_runs_its_own_model() {
        let names = names();
        for (i, n) in names.iter().enumerate() {
            assert!(!names[..i].contains(n), "{n} twice");
        }
        // Each robot's defaults run on its own pipeline: the columns of its trajectory.
        for robot in all() {
            let request = RunRequest {
                record: Some(0.01),
                ..RunRequest::new(Params::new(robot).with_t_end(0.05), RunOptions::default())
            };
            let out = run(&request, None).unwrap();
            assert_eq!(
                out.trajectory.unwrap().columns.as_ptr(),
                robot.columns().as_ptr(),
                "{}",
                robot.name()
            );
        }
    }

    #[test]
    fn set_and_get_round_trip_every_key_of_every_robot() {
        for robot in all() {
            let mut p = Params::new(robot);
            let keys: Vec<_> = p.table().iter().map(|s| s.key).collect();
            for (i, key) in keys.iter().enumerate() {
                // A value in every domain; a choice takes its last one.
                let v = match p.spec(key).unwrap().1.domain {
                    crate::params::Domain::Choice { count, .. } => f64::from(count - 1),
                    _ => 0.5 + i as f64 * 0.01,
                };
                p.set(key, v).unwrap();
                assert_eq!(p.get(key), Some(v), "{}: {key}", robot.name());
            }
            assert_eq!(p.t_end(), p.get(T_END).unwrap());
        }
    }

    #[test]
    fn every_table_ends_with_t_end_and_has_the_drive() {
        for robot in all() {
            let p = Params::new(robot);
            assert_eq!(p.table().last().unwrap().key, T_END, "{}", robot.name());
            // Every drive has a frequency and a phase; an amplitude `F` where its force is not
            // set by its speed (rotors).
            for key in DRIVE_KEYS {
                assert!(
                    p.get(key).is_some() || (key == "F" && robot.name() == "rotors"),
                    "{}: {key}",
                    robot.name()
                );
            }
            for (key, domain) in DRIVE_DOMAINS {
                if let Some((_, spec)) = p.spec(key) {
                    assert_eq!(spec.domain, domain, "{}: {key}", robot.name());
                }
            }
            p.validate().unwrap();
        }
    }

    #[test]
    fn a_key_means_the_same_in_every_robot() {
        // Meaning, unit, domain and group; a robot may have its own default. The drive's keys
        // say what they drive in each robot (a force, a supply, a rotor): their domain, group
        // and — but for the amplitude `F`, a force or a voltage — unit are the library's. The
        // start keys name the robot's own parts (`x2_0` is a platform, a rear body or a
        // jumping body).
        for robot in all() {
            for spec in robot.table() {
                let first = library_spec(spec.key).unwrap();
                let what = |s: &ParamSpec| match s.key {
                    "F" => (s.key, "", "", s.domain, s.group),
                    "omega" | "xi" => (s.key, "", s.unit, s.domain, s.group),
                    _ if s.group == crate::params::Group::Initial => {
                        (s.key, "", s.unit, s.domain, s.group)
                    }
                    _ => (s.key, s.meaning, s.unit, s.domain, s.group),
                };
                assert_eq!(what(first), what(spec), "{}", robot.name());
            }
        }
    }

    #[test]
    fn every_robot_starts_where_its_start_keys_say() {
        // Each start key, set alone, moves the start state's value of that key and no other:
        // `start_values` inverts `initial_state` (up to round-off).
        for robot in all() {
            let keys = robot.start_keys();
            let platforms = keys
                .iter()
                .filter(|k| k.role == crate::robot::StartRole::Platform)
                .count();
            assert_eq!(platforms, 1, "{}", robot.name());
            for key in keys {
                let mut p = Params::new(robot).with_t_end(0.01);
                let v0 = p.get(key.key).expect("a start key is a parameter");
                // Small enough to stay inside every robot's domain (the gap, the legs).
                p.set(key.key, v0 + 1e-4).unwrap();
                let request = RunRequest {
                    strobe: Some(1.0),
                    ..RunRequest::new(p, RunOptions::default())
                };
                let out = run(&request, None).unwrap();
                let start = out.strobe[0];
                assert_eq!(start.t, 0.0);
                for (i, k) in keys.iter().enumerate() {
                    let want = p.get(k.key).unwrap();
                    assert!(
                        (start.values()[i] - want).abs() < 1e-15,
                        "{}: {} set, {} = {} not {want}",
                        robot.name(),
                        key.key,
                        k.key,
                        start.values()[i]
                    );
                }
                assert_eq!(
                    out.strobe.len(),
                    2,
                    "{}: the start and the end",
                    robot.name()
                );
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
