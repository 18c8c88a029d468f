//! The robot interface: what front ends, studies and runs see of a robot, and its values.
//!
//! * [`Robot`] is a robot of the library as front ends and studies see it, chosen by name
//!   ([`crate::robots`]): its parameter table, the checks of its values together, the columns
//!   of its trajectory. It is object-safe, so that a sweep, a search or a front end holds
//!   `&'static dyn Robot` and never names a model type.
//! * [`Params`] is one robot's values, in the order of its table.
//!
//! The run pipeline's view of the concrete hybrid model behind a robot is
//! [`crate::run::RobotModel`]; the library pairs each robot with the pipeline of its model
//! ([`crate::robots::ROBOTS`]). Robot and values live in one file because each names the other
//! (a `Params` holds its robot; a robot checks its `Params`); nothing here knows the run layer,
//! which stands above.

use crate::error::ParamError;
use crate::params::{ParamSpec, DRIVE_KEYS, MAX_PARAMS, T_END};

/// What a column of a recorded trajectory holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColumnKind {
    /// Time, s (the first column).
    Time,
    /// A real value of the state or of the forces at that instant.
    Value,
    /// The mode's code (text).
    Mode,
    /// `1` where the row is a mode switch, `0` otherwise.
    Event,
}

/// The longest stable step of explicit time-stepping on a robot ([`Robot::explicit_step_limit`]),
/// and what sets it. Its `Display` says both, for the message that refuses a longer step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepLimit {
    /// The step, s: a step must be shorter.
    pub dt: f64,
    /// What sets it.
    pub by: Stiffest,
}

/// What sets a robot's [`StepLimit`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stiffest {
    /// A spring–damper state of the motion (`what` names it and its stiffness: `"the front
    /// stop engaged: c + c1"`).
    Spring {
        /// The state and its stiffness's formula.
        what: &'static str,
        /// Stiffness, N/m.
        stiffness: f64,
        /// Viscous damping, N·s/m.
        damping: f64,
        /// The mass it moves, kg.
        mass: f64,
    },
    /// A coil's circuit, at its least inductance.
    Circuit {
        /// Inductance, H.
        inductance: f64,
        /// Resistance, Ω.
        resistance: f64,
    },
}

impl std::fmt::Display for StepLimit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        use crate::error::Sig;
        write!(f, "{} s, set by ", Sig(self.dt))?;
        match self.by {
            Stiffest::Spring {
                what,
                stiffness,
                damping,
                mass,
            } => {
                let omega = (stiffness / mass).sqrt();
                write!(
                    f,
                    "{what} = {} N/m with {} N*s/m of damping on {} kg (omega = {} rad/s)",
                    Sig(stiffness),
                    Sig(damping),
                    Sig(mass),
                    Sig(omega)
                )
            }
            Stiffest::Circuit {
                inductance,
                resistance,
            } => write!(
                f,
                "the coil's circuit: L/R = {} s at its least inductance Linf = {} H, R = {} ohm",
                Sig(inductance / resistance),
                Sig(inductance),
                Sig(resistance)
            ),
        }
    }
}

impl ColumnKind {
    /// Its name in the front ends' listings: `time`, `value`, `mode` or `event`.
    pub fn name(self) -> &'static str {
        match self {
            ColumnKind::Time => "time",
            ColumnKind::Value => "value",
            ColumnKind::Mode => "mode",
            ColumnKind::Event => "event",
        }
    }
}

/// One column of a recorded trajectory: its name (the CSV header, the Python attribute),
/// meaning, unit and kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Column {
    /// Name.
    pub name: &'static str,
    /// What it holds.
    pub meaning: &'static str,
    /// SI unit (`-` for none).
    pub unit: &'static str,
    /// Kind.
    pub kind: ColumnKind,
}

impl Column {
    /// The first column of every trajectory: `t`, the time.
    pub const TIME: Column = Column {
        name: "t",
        meaning: "time",
        unit: "s",
        kind: ColumnKind::Time,
    };

    /// The `event` column of every trajectory.
    pub const EVENT: Column = Column {
        name: "event",
        meaning: "1 where the row is a mode switch",
        unit: "-",
        kind: ColumnKind::Event,
    };

    /// The `mode` column, its codes described by `meaning`.
    pub const fn mode(meaning: &'static str) -> Self {
        Column {
            name: "mode",
            meaning,
            unit: "-",
            kind: ColumnKind::Mode,
        }
    }

    /// A column of real values.
    pub const fn value(name: &'static str, meaning: &'static str, unit: &'static str) -> Self {
        Column {
            name,
            meaning,
            unit,
            kind: ColumnKind::Value,
        }
    }
}

/// What a robot's measurements and plots call its parts: the mobile robot's "platform"
/// (`x2`, whose speed is measured), its "body" (`x1`), and what its impacts count.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Words {
    /// The part whose position and speed are the robot's (`x2`).
    pub platform: &'static str,
    /// The other part (`x1`).
    pub body: &'static str,
    /// What `impacts` counts.
    pub impacts: &'static str,
    /// Whether the plots are the paper's figures (the two-mass robots).
    pub paper_figures: bool,
}

impl Words {
    /// The two-mass robots' words.
    pub const TWO_MASS: Words = Words {
        platform: "platform",
        body: "body",
        impacts: "restricting-spring engagements",
        paper_figures: true,
    };
}

/// How a key of the start state moves when the whole robot is carried along the ground by a
/// distance `d`: the motion of every robot of the library is the same from any position (its
/// forces depend on positions relative to each other, never on where the robot stands), so
/// the steady-state analysis ([`crate::steady`]) works on the state with that translation
/// taken out.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StartRole {
    /// The platform's position (`x2_0`): the translation itself, `+ d`.
    Platform,
    /// Another part's position along the ground: `+ d` too.
    Position,
    /// A velocity, a height or an internal state (a coil current): unchanged.
    Other,
}

/// A key of the parameter table that sets the state a run starts from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StartKey {
    /// The parameter's key.
    pub key: &'static str,
    /// How it moves with the robot.
    pub role: StartRole,
}

impl StartKey {
    /// The platform's position.
    pub const fn platform(key: &'static str) -> StartKey {
        StartKey {
            key,
            role: StartRole::Platform,
        }
    }
    /// Another part's position along the ground.
    pub const fn position(key: &'static str) -> StartKey {
        StartKey {
            key,
            role: StartRole::Position,
        }
    }
    /// A key that does not move with the robot.
    pub const fn other(key: &'static str) -> StartKey {
        StartKey {
            key,
            role: StartRole::Other,
        }
    }

    /// Its value `v` with the translation taken out, the platform at `x2`: a position
    /// relative to the platform's, any other value as it is.
    pub fn relative(&self, v: f64, x2: f64) -> f64 {
        match self.role {
            StartRole::Position => v - x2,
            _ => v,
        }
    }
}

/// The index of the platform's key among a robot's start keys (it has exactly one,
/// [`Robot::start_keys`]).
pub fn platform_index(keys: &[StartKey]) -> usize {
    keys.iter()
        .position(|k| k.role == StartRole::Platform)
        .expect("a robot has one platform key")
}

/// The start keys of a robot of two parts moving along the ground, `x1` and `x2` (the
/// platform): their positions and velocities.
pub static PAIR_START: [StartKey; 4] = [
    StartKey::position("x1_0"),
    StartKey::other("v1_0"),
    StartKey::platform("x2_0"),
    StartKey::other("v2_0"),
];

/// A robot of the library, as front ends and studies see it.
pub trait Robot:
    Send + Sync + std::panic::RefUnwindSafe + std::panic::UnwindSafe + 'static
{
    /// The name it is chosen by (`--model`, `model =`, `model=`).
    fn name(&self) -> &'static str;
    /// One line on what it is.
    fn summary(&self) -> &'static str;
    /// Its parameters, ending with `t_end` ([`crate::params`]).
    fn table(&self) -> &'static [ParamSpec];
    /// Checks of the values together, beyond each key's domain (every field is valid). A robot
    /// must refuse here springs too stiff for the run's clock (the fastest vibration's time
    /// scale under 10⁴ steps of the clock at `t_end`; the two-mass robots' check says which
    /// parameter to change and how far), or such a run crawls to its step limit.
    fn check(&self, p: &Params) -> Result<(), ParamError>;
    /// The weight of the whole robot, N (the cost of transport's denominator per metre).
    fn total_weight(&self, p: &Params) -> f64;
    /// The platform's position at the start of a run, m.
    fn start_position(&self, p: &Params) -> f64;
    /// What its measurements and plots call its parts ([`Words::TWO_MASS`] by default).
    fn words(&self) -> Words {
        Words::TWO_MASS
    }
    /// The columns of its recorded trajectory, in the order of `trajectory.csv`: `t` first;
    /// the mobile robot's plots draw the value columns `x1` (the body), `x2` (the platform)
    /// and `v2` (its speed) against it, so a robot names those three so.
    fn columns(&self) -> &'static [Column];
    /// The keys of its table that set the state a run starts from, together the whole state
    /// of its motion (the modes follow from it), exactly one of them the platform's position
    /// ([`StartRole::Platform`]). A run's state as these keys' values is
    /// [`crate::run::RobotModel::start_values`].
    fn start_keys(&self) -> &'static [StartKey];
    /// The longest step with which time-stepping (`timestep`: Moreau–Jean, whose springs and
    /// dampers are explicit) is stable on these values, and what sets it: the least
    /// [`vibrobot_hybrid::integrate::moreau_jean::stable_step`] over its spring states (and
    /// other explicit rates, a coil's), each linearised. `None` where nothing limits it or the
    /// method does not apply; the run's non-finite check still stands behind it.
    fn explicit_step_limit(&self, _p: &Params) -> Option<StepLimit> {
        None
    }
    /// The period of its drive, s: `2π/ω` ([`Params::period`]) by default. The
    /// stroboscopic map of the steady-state analysis samples the motion once per this period;
    /// a robot whose drive is not periodic with these values says why.
    fn drive_period(&self, p: &Params) -> Result<f64, ParamError> {
        Ok(p.period())
    }
}

/// One robot's parameter values, in the order of its table.
#[derive(Clone, Copy)]
pub struct Params {
    robot: &'static dyn Robot,
    values: [f64; MAX_PARAMS],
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

    /// A drive parameter (`omega`, `xi`, which every robot has, or `F`, which a robot whose
    /// drive has an amplitude has).
    pub fn drive(&self, key: &str) -> f64 {
        debug_assert!(DRIVE_KEYS.contains(&key));
        self.get(key).expect("the drive's keys of the robot")
    }

    /// Excitation period 2π/ω, s.
    pub fn period(&self) -> f64 {
        std::f64::consts::TAU / self.drive("omega")
    }

    /// These values as a scenario file that every front end reads (`vibrobot simulate FILE`):
    /// `model = "NAME"`, then each key in table order with its value and, as a comment, its
    /// meaning and unit. Values are TOML floats in the shortest text that reads back to the
    /// same number (`5.0`, `0.17`, `1e-7`), so a file read back gives these values exactly.
    pub fn scenario_toml(&self) -> String {
        use std::fmt::Write as _;
        let mut out = format!("model = \"{}\"\n", self.robot.name());
        let width = self.table().iter().map(|s| s.key.len()).max().unwrap_or(0);
        for (spec, v) in self.iter() {
            let value = format!("{} = {v:?}", spec.key);
            let _ = writeln!(
                out,
                "{value:<w$}  # {}, {}",
                spec.meaning,
                spec.unit,
                w = width + 24
            );
        }
        out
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
