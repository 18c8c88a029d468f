//! Parameter tables: what a robot's parameters are.
//!
//! Every robot of the library ([`crate::robots`]) publishes a table of [`ParamSpec`]s — each
//! parameter's key (the symbol used by scenario files, `--set`, Python keyword arguments),
//! meaning, default, unit, allowed values and group — so that front ends never repeat it.
//! The values of one robot are a [`crate::robot::Params`], read through its table.
//!
//! Every table ends with `t_end` (the simulated time, a run setting rather than a property of
//! the robot). Every robot's drive has a frequency `omega` and a phase `xi`, and an amplitude
//! `F` where it has one (a force `F·sin(ω·t + ξ)`, or a supply's voltage: `F`'s meaning and
//! unit are the robot's; rotors have none, their force following from their speed), which
//! schedules and the speed map vary.

use crate::error::ParamError;

/// The most parameters a robot may have.
pub const MAX_PARAMS: usize = 32;

/// The key of the simulated time, the last entry of every table.
pub const T_END: &str = "t_end";
/// The keys of the drive `F·sin(ω·t + ξ)`: amplitude, circular frequency, initial phase.
pub const DRIVE_KEYS: [&str; 3] = ["F", "omega", "xi"];

/// The domains of the drive's keys, the same in every robot (tested over the library): what a
/// schedule's stages may set before a robot is known.
pub const DRIVE_DOMAINS: [(&str, Domain); 3] = [
    ("F", Domain::NonNegative),
    ("omega", Domain::Positive),
    ("xi", Domain::Phase),
];

/// The least length of a run's fastest natural time scale, in steps of its clock: the time
/// between two neighbouring doubles at `t_end`. Finer motion than `1/RESOLUTION` of a clock
/// step cannot be followed — an engagement of a stop stiff enough to last a few clock steps
/// turns to round-off (the energy balance fails by 1e-3 at a contact of ≈ 170 steps, and a
/// contact shorter than a step stalls the run), so such parameters are refused.
pub const RESOLUTION: f64 = 1e4;

/// The step of a run's clock at `t_end > 0`: the distance to the next double, one unit of its
/// last place.
pub fn clock_step(t_end: f64) -> f64 {
    f64::from_bits(t_end.to_bits() + 1) - t_end
}

/// The largest phase accepted, rad: at 1e9 rad a double still resolves 1.2e-7 rad.
pub const MAX_PHASE: f64 = 1e9;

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
    /// A friction coefficient: in `[0, MAX_FRICTION]`.
    Friction,
    /// A starting position, m: of magnitude at most [`MAX_POSITION`].
    Position,
    /// A phase, rad: of magnitude at most [`MAX_PHASE`] (a larger one leaves no bits for the
    /// drive's own advance `ω·t` in `ω·t + ξ`).
    Phase,
    /// One of the whole numbers `0..count`, each naming a choice (a waveform), described
    /// for messages and listings by `names` ("one of 0 (sine), 1 (…)").
    Choice {
        /// How many choices.
        count: u8,
        /// The choices by number.
        names: &'static str,
    },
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
                Domain::Friction => (0.0..=MAX_FRICTION).contains(&v),
                Domain::Position => v.abs() <= MAX_POSITION,
                Domain::Phase => v.abs() <= MAX_PHASE,
                Domain::Choice { count, .. } => {
                    v >= 0.0 && v.fract() == 0.0 && v < f64::from(count)
                }
            }
    }

    /// Human description used in error messages.
    pub fn describe(self) -> &'static str {
        match self {
            Domain::Any => "a finite number",
            Domain::Positive => "a finite number > 0",
            Domain::NonNegative => "a finite number >= 0",
            Domain::UnitInterval => "a number in (0, 1]",
            Domain::Position => {
                "a position of magnitude at most 1e6 m (a larger one leaves the motion's \
                 millimetres too few bits: 1e15 m rounds them to 0.125 m)"
            }
            Domain::Friction => {
                "a friction coefficient in [0, 1e6] (a contact held by 1e6 times its load \
                 holds against any force the robot makes; past about 1e13 the holding limit \
                 leaves those forces no bits)"
            }
            Domain::Phase => {
                "a phase of magnitude at most 1e9 rad (a larger one leaves the drive's advance \
                 omega*t no bits; a phase is the same modulo 2*pi)"
            }
            Domain::Choice { names, .. } => names,
        }
    }
}

/// The largest friction coefficient ([`Domain::Friction`]). A contact's holding limit is the
/// coefficient times its load, and the stick decisions compare it with the sum of the robot's
/// forces: at 1e14 the paper's robot, whose forces are tens of newtons, saw them as round-off
/// of a limit of 2e14 N and stopped with Zeno behaviour (1e300: 8.7 million segments and an
/// energy residual of 0.71). At 1e6 that round-off is 1e-10 N, and the platform is as firmly
/// held as at any larger value.
pub const MAX_FRICTION: f64 = 1e6;

/// The largest magnitude of a starting position ([`Domain::Position`]), m. The motion is the
/// same anywhere, but its position carries 53 bits: at 1e6 m a step of the motion resolves to
/// 1e-10 m, while at 1e12 m the paper's mean speed came out 3e-3 of itself off, at 1e15 m as
/// 0.125 m/s, at 1e17 m as 0.
pub const MAX_POSITION: f64 = 1e6;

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
    /// A parameter's description.
    pub const fn new(
        key: &'static str,
        meaning: &'static str,
        default: f64,
        unit: &'static str,
        domain: Domain,
        group: Group,
    ) -> ParamSpec {
        ParamSpec {
            key,
            meaning,
            default,
            unit,
            domain,
            group,
        }
    }

    /// The same parameter with another robot's default (a key means the same everywhere).
    pub const fn with_default(self, default: f64) -> ParamSpec {
        ParamSpec { default, ..self }
    }

    /// Whether `value` is allowed, as the error [`crate::robot::Params::set`] gives where it is
    /// not.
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
