//! The two-body robots' parameters: `anisotropic` (the paper's Fig. 1b) and `rotors`
//! (Fig. 1c), and the typed values the model reads.
//!
//! The keys they share with the two-mass robots (`c`, `mu`, `F`, `omega`, `xi`, `g`, `t_end`)
//! mean what they mean there, and the two tables share their bodies, spring and friction.

use crate::params::{Domain, Group, ParamSpec};
use crate::robot::Params;
use crate::robots::two_mass::table::{PAPER_KEYS, T_END_KEY};

const fn friction(key: &'static str, meaning: &'static str, default: f64) -> ParamSpec {
    ParamSpec::new(
        key,
        meaning,
        default,
        "-",
        Domain::Friction,
        Group::Friction,
    )
}

const M1: ParamSpec = ParamSpec::new(
    "m1",
    "front body mass (with its rotor, if any)",
    0.5,
    "kg",
    Domain::Positive,
    Group::Bodies,
);
const M2: ParamSpec = ParamSpec::new(
    "m2",
    "rear body mass (with its rotor, if any)",
    1.0,
    "kg",
    Domain::Positive,
    Group::Bodies,
);
const FF1: ParamSpec = friction(
    "ff1",
    "friction coefficient of the front body on the ground, sliding forwards",
    0.1,
);
const FB1: ParamSpec = friction(
    "fb1",
    "friction coefficient of the front body on the ground, sliding backwards",
    0.3,
);
const FF2: ParamSpec = friction(
    "ff2",
    "friction coefficient of the rear body on the ground, sliding forwards",
    0.1,
);
const FB2: ParamSpec = friction(
    "fb2",
    "friction coefficient of the rear body on the ground, sliding backwards",
    0.2,
);

/// The pair's start: each body's position and velocity (their spring is free at
/// `x1_0 = x2_0`).
const START: [ParamSpec; 4] = [
    ParamSpec::new(
        "x1_0",
        "initial front body position",
        0.0,
        "m",
        Domain::Position,
        Group::Initial,
    ),
    ParamSpec::new(
        "v1_0",
        "initial front body velocity",
        0.0,
        "m/s",
        Domain::Any,
        Group::Initial,
    ),
    ParamSpec::new(
        "x2_0",
        "initial rear body position",
        0.0,
        "m",
        Domain::Position,
        Group::Initial,
    ),
    ParamSpec::new(
        "v2_0",
        "initial rear body velocity",
        0.0,
        "m/s",
        Domain::Any,
        Group::Initial,
    ),
];

/// The table of `anisotropic`. Defaults: a 0.5 kg front body and a 1 kg rear one on a
/// 200 N/m spring, driven at 5 N, 15 rad/s (below the pair's natural frequency
/// √(c/μ) = 24.5 rad/s), the front body three times harder to push backwards than forwards
/// and the rear one twice.
pub static ANISOTROPIC_TABLE: [ParamSpec; 17] = [
    M1,
    M2,
    PAPER_KEYS[2].with_default(200.0),
    PAPER_KEYS[4].with_default(0.5),
    PAPER_KEYS[8].with_default(5.0),
    PAPER_KEYS[9].with_default(15.0),
    PAPER_KEYS[10].with_default(0.0),
    FF1,
    FB1,
    FF2,
    FB2,
    PAPER_KEYS[13],
    START[0],
    START[1],
    START[2],
    START[3],
    T_END_KEY.with_default(5.0),
];

/// The table of `rotors`. `omega` and `xi` are the front rotor's speed and phase; the rear
/// rotor turns at `n2·omega` (negative: the other way) from the phase `phi2`. The drive has no
/// amplitude key: each rotor's force is its unbalance times the square of its speed.
/// Defaults: two 1 kg bodies on a 400 N/m spring, unbalances of 0.1 kg at 0.05 m turning
/// together at 25 rad/s (3.1 N each, a third of a body's weight: both stay on the ground), the
/// rear one a quarter turn behind; friction 0.2 forwards and 0.4 backwards under both.
pub static ROTORS_TABLE: [ParamSpec; 22] = [
    M1.with_default(1.0),
    M2,
    PAPER_KEYS[2].with_default(400.0),
    PAPER_KEYS[4].with_default(0.5),
    ParamSpec::new(
        "omega",
        "front rotor's speed (the drive's circular frequency)",
        25.0,
        "rad/s",
        Domain::Positive,
        Group::Drive,
    ),
    ParamSpec::new(
        "xi",
        "front rotor's initial angle from the horizontal, forwards",
        0.0,
        "rad",
        Domain::Phase,
        Group::Drive,
    ),
    ParamSpec::new(
        "me1",
        "front rotor's unbalanced mass",
        0.1,
        "kg",
        Domain::NonNegative,
        Group::Drive,
    ),
    ParamSpec::new(
        "r1",
        "front rotor's unbalance radius",
        0.05,
        "m",
        Domain::NonNegative,
        Group::Drive,
    ),
    ParamSpec::new(
        "me2",
        "rear rotor's unbalanced mass",
        0.1,
        "kg",
        Domain::NonNegative,
        Group::Drive,
    ),
    ParamSpec::new(
        "r2",
        "rear rotor's unbalance radius",
        0.05,
        "m",
        Domain::NonNegative,
        Group::Drive,
    ),
    ParamSpec::new(
        "n2",
        "rear rotor's speed over the front one's (negative: turning the other way)",
        1.0,
        "-",
        Domain::Any,
        Group::Drive,
    ),
    ParamSpec::new(
        "phi2",
        "rear rotor's initial angle from the horizontal, forwards",
        -std::f64::consts::FRAC_PI_2,
        "rad",
        Domain::Phase,
        Group::Drive,
    ),
    FF1.with_default(0.2),
    FB1.with_default(0.4),
    FF2.with_default(0.2),
    FB2.with_default(0.4),
    PAPER_KEYS[13],
    START[0],
    START[1],
    START[2],
    START[3],
    T_END_KEY.with_default(5.0),
];

/// What drives the pair.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Drive {
    /// A force `F·sin(ω·t + ξ)` between the bodies, pushing them apart (`anisotropic`).
    Between,
    /// An unbalanced rotor on each body (`rotors`): unbalances `me·r` (kg·m), the rear rotor's
    /// speed ratio and initial angle.
    Rotors {
        /// `me1·r1`, `me2·r2`, kg·m.
        unbalance: [f64; 2],
        /// The rear rotor's speed over the front one's.
        n2: f64,
        /// The rear rotor's initial angle, rad.
        phi2: f64,
    },
}

/// The values of a two-body robot's parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Values {
    /// Front body mass `m1`, kg.
    pub m1: f64,
    /// Rear body mass `m2`, kg.
    pub m2: f64,
    /// Spring stiffness `c`, N/m.
    pub c: f64,
    /// Damping `mu`, N·s/m.
    pub mu: f64,
    /// What drives the pair.
    pub drive: Drive,
    /// The drive's initial phase `xi` (the front rotor's initial angle), rad.
    pub xi: f64,
    /// Friction coefficients forwards and backwards, front body.
    pub f1: [f64; 2],
    /// Friction coefficients forwards and backwards, rear body.
    pub f2: [f64; 2],
    /// Gravitational acceleration, m/s².
    pub g: f64,
    /// The start `[x1_0, v1_0, x2_0, v2_0]`, m and m/s.
    pub start: [f64; 4],
    /// Simulated time, s.
    pub t_end: f64,
}

impl Values {
    /// By position in [`ANISOTROPIC_TABLE`] or [`ROTORS_TABLE`].
    pub fn from_params(p: &Params) -> Values {
        let v = p.values();
        if std::ptr::eq(p.table(), &ROTORS_TABLE[..]) {
            Values {
                m1: v[0],
                m2: v[1],
                c: v[2],
                mu: v[3],
                drive: Drive::Rotors {
                    unbalance: [v[6] * v[7], v[8] * v[9]],
                    n2: v[10],
                    phi2: v[11],
                },
                xi: v[5],
                f1: [v[12], v[13]],
                f2: [v[14], v[15]],
                g: v[16],
                start: [v[17], v[18], v[19], v[20]],
                t_end: v[21],
            }
        } else {
            debug_assert!(std::ptr::eq(p.table(), &ANISOTROPIC_TABLE[..]));
            Values {
                m1: v[0],
                m2: v[1],
                c: v[2],
                mu: v[3],
                drive: Drive::Between,
                xi: v[6],
                f1: [v[7], v[8]],
                f2: [v[9], v[10]],
                g: v[11],
                start: [v[12], v[13], v[14], v[15]],
                t_end: v[16],
            }
        }
    }

    /// The reduced mass `m1·m2/(m1 + m2)`, kg.
    pub fn reduced_mass(&self) -> f64 {
        self.m1 * self.m2 / (self.m1 + self.m2)
    }
}
