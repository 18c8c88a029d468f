//! The two-mass robots' parameters: the tables of `paper` and `two-sided`, and the typed
//! values the model reads.
//!
//! `paper`'s defaults are the paper's input data (Korendiy 2018, "Numerical solving…"
//! section), the embedded default scenario. `two-sided` has the same keys and four more, for
//! the rear stop, whose defaults are the front stop's (`delta`, `ratio`, `c1`, `mu1`).
//! Both tables list the keys in the order of the model notes' table, the rear stop's before
//! `t_end`; the model reads them by position ([`Mechanics::from_params`]).

use super::Stop;
use crate::error::{Num, ParamError, Sig};
use crate::params::{Domain, Group, ParamSpec};
use crate::robot::Params;
use vibrobot_hybrid::friction::Law;

/// A contact's law from its kinetic and static bounds forwards and the backward ratio. The
/// backward bounds are the forward ones times `ratio` (the same product, so `ratio = 1` gives
/// the forward bits).
fn law(kinetic: f64, holding: f64, ratio: f64) -> Law {
    Law {
        kinetic: [kinetic, kinetic * ratio],
        holding: [holding, holding * ratio],
    }
}

pub use crate::params::{clock_step, RESOLUTION};

/// The paper's keys before `t_end`: bodies, springs and the front stop, drive, friction,
/// initial state. Other robots take the keys they share from here (a key means the same in
/// every robot), by position.
pub const PAPER_KEYS: &[ParamSpec] = PAPER;

const PAPER: &[ParamSpec] = &[
    ParamSpec {
        key: "m",
        meaning: "exciting (inner) body mass",
        default: 0.25,
        unit: "kg",
        domain: Domain::Positive,
        group: Group::Bodies,
    },
    ParamSpec {
        key: "M",
        meaning: "platform mass (without the inner body)",
        default: 5.5,
        unit: "kg",
        domain: Domain::Positive,
        group: Group::Bodies,
    },
    ParamSpec {
        key: "c",
        meaning: "main spring stiffness",
        default: 100.0,
        unit: "N/m",
        domain: Domain::NonNegative,
        group: Group::Springs,
    },
    ParamSpec {
        key: "c1",
        meaning: "restricting spring stiffness",
        default: 3000.0,
        unit: "N/m",
        domain: Domain::NonNegative,
        group: Group::Springs,
    },
    ParamSpec {
        key: "mu",
        meaning: "viscous damping of the main spring",
        default: 0.0,
        unit: "N*s/m",
        domain: Domain::NonNegative,
        group: Group::Springs,
    },
    ParamSpec {
        key: "mu1",
        meaning: "viscous damping of the restricting spring",
        default: 0.0,
        unit: "N*s/m",
        domain: Domain::NonNegative,
        group: Group::Springs,
    },
    ParamSpec {
        key: "delta",
        meaning: "clearance (free length of the main spring)",
        default: 0.04,
        unit: "m",
        domain: Domain::Positive,
        group: Group::Springs,
    },
    ParamSpec {
        key: "ratio",
        meaning: "fraction of delta at which the restricting spring engages",
        default: 0.85,
        unit: "-",
        domain: Domain::UnitInterval,
        group: Group::Springs,
    },
    ParamSpec {
        key: "F",
        meaning: "excitation amplitude",
        default: 100.0,
        unit: "N",
        domain: Domain::NonNegative,
        group: Group::Drive,
    },
    ParamSpec {
        key: "omega",
        meaning: "excitation circular frequency",
        default: 30.0,
        unit: "rad/s",
        domain: Domain::Positive,
        group: Group::Drive,
    },
    ParamSpec {
        key: "xi",
        meaning: "excitation initial phase",
        default: 0.0,
        unit: "rad",
        domain: Domain::Phase,
        group: Group::Drive,
    },
    ParamSpec {
        key: "f1",
        meaning: "friction coefficient platform-ground",
        default: 0.17,
        unit: "-",
        domain: Domain::Friction,
        group: Group::Friction,
    },
    ParamSpec {
        key: "f2",
        meaning: "friction coefficient body-platform",
        default: 0.17,
        unit: "-",
        domain: Domain::Friction,
        group: Group::Friction,
    },
    ParamSpec {
        key: "g",
        meaning: "gravitational acceleration",
        default: 9.81,
        unit: "m/s^2",
        domain: Domain::NonNegative,
        group: Group::Friction,
    },
    ParamSpec {
        key: "x1_0",
        meaning: "initial body position",
        default: 0.0,
        unit: "m",
        domain: Domain::Position,
        group: Group::Initial,
    },
    ParamSpec {
        key: "v1_0",
        meaning: "initial body velocity",
        default: 0.0,
        unit: "m/s",
        domain: Domain::Any,
        group: Group::Initial,
    },
    ParamSpec {
        key: "x2_0",
        meaning: "initial platform position",
        default: 0.0,
        unit: "m",
        domain: Domain::Position,
        group: Group::Initial,
    },
    ParamSpec {
        key: "v2_0",
        meaning: "initial platform velocity",
        default: 0.0,
        unit: "m/s",
        domain: Domain::Any,
        group: Group::Initial,
    },
];

/// The rear stop's keys.
const REAR: &[ParamSpec] = &[
    ParamSpec {
        key: "delta2",
        meaning: "rear clearance (behind the body)",
        default: 0.04,
        unit: "m",
        domain: Domain::Positive,
        group: Group::Springs,
    },
    ParamSpec {
        key: "ratio2",
        meaning: "fraction of delta2 at which the rear spring engages",
        default: 0.85,
        unit: "-",
        domain: Domain::UnitInterval,
        group: Group::Springs,
    },
    ParamSpec {
        key: "c2",
        meaning: "rear restricting spring stiffness",
        default: 3000.0,
        unit: "N/m",
        domain: Domain::NonNegative,
        group: Group::Springs,
    },
    ParamSpec {
        key: "mu2",
        meaning: "viscous damping of the rear restricting spring",
        default: 0.0,
        unit: "N*s/m",
        domain: Domain::NonNegative,
        group: Group::Springs,
    },
];

/// `nonlinear`'s keys beyond `two-sided`'s: the cubic main spring, the Hertz contacts at
/// the stops, static and direction-dependent friction.
const NONLINEAR: &[ParamSpec] = &[
    ParamSpec {
        key: "c3",
        meaning: "cubic stiffness of the main spring (force c*u + c3*u^3)",
        default: 1e4,
        unit: "N/m^3",
        domain: Domain::NonNegative,
        group: Group::Springs,
    },
    ParamSpec {
        key: "kh1",
        meaning: "Hertz stiffness of the front stop (force kh1*d^1.5 at penetration d)",
        default: 0.0,
        unit: "N/m^1.5",
        domain: Domain::NonNegative,
        group: Group::Springs,
    },
    ParamSpec {
        key: "kh2",
        meaning: "Hertz stiffness of the rear stop",
        default: 0.0,
        unit: "N/m^1.5",
        domain: Domain::NonNegative,
        group: Group::Springs,
    },
    ParamSpec {
        key: "alpha",
        meaning: "Hunt-Crossley damping of the Hertz contacts (kh*d^1.5*(1 + 1.5*alpha*d'))",
        default: 0.0,
        unit: "s/m",
        domain: Domain::NonNegative,
        group: Group::Springs,
    },
    ParamSpec {
        key: "f1s",
        meaning: "static friction coefficient platform-ground, at least f1 (0: equal to f1, plain Coulomb friction)",
        default: 0.0,
        unit: "-",
        domain: Domain::Friction,
        group: Group::Friction,
    },
    ParamSpec {
        key: "f2s",
        meaning: "static friction coefficient body-platform, at least f2 (0: equal to f2, plain Coulomb friction)",
        default: 0.0,
        unit: "-",
        domain: Domain::Friction,
        group: Group::Friction,
    },
    ParamSpec {
        key: "aniso1",
        meaning: "backward-to-forward ratio of the platform-ground friction (static and kinetic)",
        default: 1.0,
        unit: "-",
        domain: Domain::Positive,
        group: Group::Friction,
    },
    ParamSpec {
        key: "aniso2",
        meaning: "backward-to-forward ratio of the body-platform friction (the body sliding \
                  backwards on the platform)",
        default: 1.0,
        unit: "-",
        domain: Domain::Positive,
        group: Group::Friction,
    },
];

/// The largest ratio of the two masses ([`Mechanics::check_masses`]).
pub const MAX_MASS_RATIO: f64 = 1e12;

/// The simulated time, the last key of every table.
pub const T_END_KEY: ParamSpec = T_END;

const T_END: ParamSpec = ParamSpec {
    key: "t_end",
    meaning: "simulated time",
    default: 5.0,
    unit: "s",
    domain: Domain::Positive,
    group: Group::Run,
};

/// `paper`'s table: equation (8), one stop in front of the body.
pub static PAPER_TABLE: [ParamSpec; 19] = table::<19>(PAPER, &[]);

/// `two-sided`'s table: `paper`'s keys and the rear stop's.
pub static TWO_SIDED_TABLE: [ParamSpec; 23] = table::<23>(PAPER, &[REAR]);

/// `nonlinear`'s table: `two-sided`'s keys (its rear stop off: `c2 = 0`) and the
/// nonlinear characteristics and friction laws.
pub static NONLINEAR_TABLE: [ParamSpec; 31] = table::<31>(PAPER, &[REAR_OFF, NONLINEAR]);

/// The rear stop's keys with no rear spring by default (`nonlinear` is one-sided unless
/// `c2`, `mu2` or `kh2` is set).
const REAR_OFF: &[ParamSpec] = &rear_off();

const fn rear_off() -> [ParamSpec; 4] {
    let mut out = [REAR[0], REAR[1], REAR[2], REAR[3]];
    out[2].default = 0.0;
    out
}

/// `head`, then each of `more`, then `t_end`.
const fn table<const L: usize>(head: &[ParamSpec], more: &[&[ParamSpec]]) -> [ParamSpec; L] {
    let mut out = [T_END; L];
    let mut i = 0;
    while i < head.len() {
        out[i] = head[i];
        i += 1;
    }
    let mut k = 0;
    while k < more.len() {
        let mut j = 0;
        while j < more[k].len() {
            out[i] = more[k][j];
            i += 1;
            j += 1;
        }
        k += 1;
    }
    assert!(i + 1 == L, "the table's length");
    out
}

/// Physical and run parameters of a two-mass vibro-impact robot, in SI units: equation (8) of
/// the paper and, for `two-sided`, the rear stop (`c2 = mu2 = 0` where there is none).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mechanics {
    /// Exciting (inner) body mass `m`, kg.
    pub m: f64,
    /// Platform mass `M` (without the inner body), kg.
    pub big_m: f64,
    /// Main spring stiffness `c`, N/m.
    pub c: f64,
    /// Front restricting ("impact") spring stiffness `c1`, N/m.
    pub c1: f64,
    /// Viscous damping of the main spring `mu`, N·s/m.
    pub mu: f64,
    /// Viscous damping of the front restricting spring `mu1`, N·s/m.
    pub mu1: f64,
    /// Clearance Δ (free length of the main spring), m.
    pub delta: f64,
    /// Fraction of Δ at which the front restricting spring engages, –.
    pub ratio: f64,
    /// Excitation amplitude `F`, N.
    pub force: f64,
    /// Excitation circular frequency ω, rad/s.
    pub omega: f64,
    /// Excitation initial phase ξ, rad.
    pub xi: f64,
    /// Friction coefficient platform–ground `f1`, –.
    pub f1: f64,
    /// Friction coefficient body–platform `f2`, –.
    pub f2: f64,
    /// Gravitational acceleration `g`, m/s².
    pub g: f64,
    /// Initial body position `x1(0)`, m.
    pub x1_0: f64,
    /// Initial body velocity `ẋ1(0)`, m/s.
    pub v1_0: f64,
    /// Initial platform position `x2(0)`, m.
    pub x2_0: f64,
    /// Initial platform velocity `ẋ2(0)`, m/s.
    pub v2_0: f64,
    /// Rear clearance Δ2, m.
    pub delta2: f64,
    /// Fraction of Δ2 at which the rear restricting spring engages (`u ≤ −ratio2·Δ2`), –.
    pub ratio2: f64,
    /// Rear restricting spring stiffness `c2`, N/m (0 with `mu2 = 0`: no rear stop).
    pub c2: f64,
    /// Viscous damping of the rear restricting spring `mu2`, N·s/m.
    pub mu2: f64,
    /// Cubic stiffness of the main spring `c3`, N/m³ (`nonlinear`; 0 elsewhere).
    pub c3: f64,
    /// Hertz stiffness of the front stop `kh1`, N/m^1.5.
    pub kh1: f64,
    /// Hertz stiffness of the rear stop `kh2`, N/m^1.5.
    pub kh2: f64,
    /// Hunt–Crossley damping factor of the Hertz contacts `alpha`, s/m.
    pub alpha: f64,
    /// Static friction coefficient platform–ground: `f1s`, or `f1` where `f1s` is 0 or the
    /// table has none, –.
    pub f1s: f64,
    /// Static friction coefficient body–platform: `f2s`, or `f2` where `f2s` is 0 or the
    /// table has none, –.
    pub f2s: f64,
    /// Backward-to-forward ratio of the platform–ground friction, –.
    pub aniso1: f64,
    /// Backward-to-forward ratio of the body–platform friction, –.
    pub aniso2: f64,
    /// Simulated time, s.
    pub t_end: f64,
}

impl Default for Mechanics {
    /// The paper's input data.
    fn default() -> Self {
        Mechanics::from_params(&Params::default())
    }
}

impl Mechanics {
    /// The values of a two-mass robot's parameters (`paper`, `two-sided` or `nonlinear`), by
    /// position in their tables: each table extends the one before.
    pub fn from_params(p: &Params) -> Self {
        debug_assert!(Mechanics::is_two_mass(p), "a two-mass robot's parameters");
        Mechanics::from_values(p.values(), p.t_end())
    }

    /// The values of a table that starts with the paper's keys ([`PAPER_KEYS`], in their
    /// order), then has `two-sided`'s rear stop where it holds at least `two-sided`'s keys and
    /// `nonlinear`'s keys where it is `nonlinear`'s; `t_end` given. A robot with its own keys
    /// after the paper's (`electromagnetic`) passes only the paper's.
    pub fn from_values(v: &[f64], t_end: f64) -> Self {
        let rear = if v.len() >= TWO_SIDED_TABLE.len() {
            [v[18], v[19], v[20], v[21]]
        } else {
            [0.04, 0.85, 0.0, 0.0]
        };
        // c3, kh1, kh2, alpha, f1s, f2s, aniso1, aniso2: linear springs and plain Coulomb
        // friction where the table has none; a static coefficient of 0 is the kinetic one.
        let static_or = |fs: f64, f: f64| if fs == 0.0 { f } else { fs };
        let more = if v.len() == NONLINEAR_TABLE.len() {
            [
                v[22],
                v[23],
                v[24],
                v[25],
                static_or(v[26], v[11]),
                static_or(v[27], v[12]),
                v[28],
                v[29],
            ]
        } else {
            [0.0, 0.0, 0.0, 0.0, v[11], v[12], 1.0, 1.0]
        };
        Mechanics {
            m: v[0],
            big_m: v[1],
            c: v[2],
            c1: v[3],
            mu: v[4],
            mu1: v[5],
            delta: v[6],
            ratio: v[7],
            force: v[8],
            omega: v[9],
            xi: v[10],
            f1: v[11],
            f2: v[12],
            g: v[13],
            x1_0: v[14],
            v1_0: v[15],
            x2_0: v[16],
            v2_0: v[17],
            delta2: rear[0],
            ratio2: rear[1],
            c2: rear[2],
            mu2: rear[3],
            c3: more[0],
            kh1: more[1],
            kh2: more[2],
            alpha: more[3],
            f1s: more[4],
            f2s: more[5],
            aniso1: more[6],
            aniso2: more[7],
            t_end,
        }
    }

    /// Whether `p` are a two-mass robot's parameters (`paper`'s or `two-sided`'s table).
    pub fn is_two_mass(p: &Params) -> bool {
        let t = p.table();
        [&PAPER_TABLE[..], &TWO_SIDED_TABLE[..], &NONLINEAR_TABLE[..]]
            .iter()
            .any(|table| std::ptr::eq(t, *table))
    }

    /// Whether there is a rear stop: a spring, a damper or a Hertz contact behind the body.
    pub fn has_rear_stop(&self) -> bool {
        self.c2 != 0.0 || self.mu2 != 0.0 || self.kh2 != 0.0
    }

    /// Whether every characteristic is linear and the friction plain Coulomb: then every mode
    /// has a closed form ([`super::segment`]).
    pub fn is_linear(&self) -> bool {
        self.c3 == 0.0
            && self.kh1 == 0.0
            && self.kh2 == 0.0
            && self.f1s == self.f1
            && self.f2s == self.f2
            && self.aniso1 == 1.0
            && self.aniso2 == 1.0
    }

    /// The friction law platform–ground: `f1·(M + m)·g` forwards, `aniso1` times that
    /// backwards; static limits with `f1s` in place of `f1`.
    pub fn ground_law(&self) -> Law {
        // Products in the paper's order, (f1·(M + m))·g: the bits of the plain bound.
        let total = self.big_m + self.m;
        law(
            self.f1 * total * self.g,
            self.f1s * total * self.g,
            self.aniso1,
        )
    }

    /// The friction law body–platform: `f2·m·g` with the body sliding forwards on the
    /// platform, `aniso2` times that backwards; static limits with `f2s`.
    pub fn body_law(&self) -> Law {
        law(
            self.f2 * self.m * self.g,
            self.f2s * self.m * self.g,
            self.aniso2,
        )
    }

    /// Every check of the values together: the masses, the friction, the clock's resolution
    /// (the two-mass robots' and the electromagnetic robot's mechanics).
    pub fn check(&self) -> Result<(), ParamError> {
        self.check_masses()?;
        self.check_friction()?;
        self.check_resolution()
    }

    /// The masses within [`MAX_MASS_RATIO`] of each other. The contacts are decided from the
    /// inverse mass matrix `[[1/m + 1/M, −1/M], [−1/M, 1/M]]`; with `m = 1e17 kg` on
    /// `M = 5.5 kg` its entries are 1e16 apart, the decisions round-off, and the run crawled
    /// (a step limit after minutes, time-stepping a negative friction loss).
    pub fn check_masses(&self) -> Result<(), ParamError> {
        let ratio = self.m / self.big_m;
        if !(1.0 / MAX_MASS_RATIO..=MAX_MASS_RATIO).contains(&ratio) {
            let (key, value, other, other_value) = if ratio > 1.0 {
                ("m", self.m, "M", self.big_m)
            } else {
                ("M", self.big_m, "m", self.m)
            };
            return Err(ParamError::Combination {
                key,
                value,
                expected: format!(
                    "at most {:e} times {other} = {} kg: the contact decisions lose the \
                     lighter body to round-off past that ratio",
                    MAX_MASS_RATIO,
                    Num(other_value)
                ),
            });
        }
        Ok(())
    }

    /// Static friction below kinetic is refused: `f1s ≥ f1`, `f2s ≥ f2` (a static coefficient
    /// given as 0 is the kinetic one).
    pub fn check_friction(&self) -> Result<(), ParamError> {
        for (key, fs, kinetic, f) in [
            ("f1s", self.f1s, "f1", self.f1),
            ("f2s", self.f2s, "f2", self.f2),
        ] {
            if fs < f {
                return Err(ParamError::Combination {
                    key,
                    value: fs,
                    expected: format!(
                        "at least {kinetic} = {}, or 0 for the kinetic one: the static \
                         friction coefficient is never below the kinetic one",
                        Num(f)
                    ),
                });
            }
        }
        // The backward coefficients are the forward ones times the ratios: within the same
        // bound as every coefficient.
        for (key, ratio, forward, f) in [
            ("aniso1", self.aniso1, "f1", self.f1.max(self.f1s)),
            ("aniso2", self.aniso2, "f2", self.f2.max(self.f2s)),
        ] {
            if f * ratio > crate::params::MAX_FRICTION {
                return Err(ParamError::Combination {
                    key,
                    value: ratio,
                    expected: format!(
                        "at most {}: the backward friction coefficient, {forward} times the \
                         ratio, would pass the largest a coefficient may be, {:e}",
                        Sig(crate::params::MAX_FRICTION / f),
                        crate::params::MAX_FRICTION
                    ),
                });
            }
        }
        Ok(())
    }

    /// The stiffer stop's key and stiffness: `c1`, or `c2` where the rear one is stiffer.
    fn stiffer_stop(&self) -> (&'static str, f64) {
        if self.c2 > self.c1 {
            ("c2", self.c2)
        } else {
            ("c1", self.c1)
        }
    }

    /// The reduced mass `mM/(m + M)` of the relative motion, kg: the least mass any mode's
    /// relative motion has (the body on a sliding platform).
    pub fn reduced_mass(&self) -> f64 {
        self.m * self.big_m / (self.m + self.big_m)
    }

    /// The fastest natural angular frequency of the relative motion, `√((c + c1)/μ)` with the
    /// reduced mass μ and the stiffer stop (engaged, the platform sliding), rad/s; with the
    /// nonlinear characteristics, their tangent stiffness at the reference amplitudes of
    /// [`Mechanics::tangent_stiffness`].
    pub fn fastest_natural_frequency(&self) -> f64 {
        (self.stiffest() / self.reduced_mass()).sqrt()
    }

    /// The largest [`Mechanics::tangent_stiffness`] of the stops' states, N/m.
    fn stiffest(&self) -> f64 {
        [Stop::Open, Stop::Front, Stop::Rear]
            .map(|s| self.tangent_stiffness(s))
            .into_iter()
            .fold(0.0, f64::max)
    }

    /// The nonlinear characteristic whose tangent stiffness (see
    /// [`Mechanics::tangent_stiffness`]) exceeds the linear springs' in the stiffest state, if
    /// any: its key, value and tangent stiffness.
    fn dominant_nonlinearity(&self) -> Option<(&'static str, f64, f64)> {
        let stops = [
            (Stop::Open, self.c, ("c3", self.c3)),
            (Stop::Front, self.c + self.c1, ("kh1", self.kh1)),
            (Stop::Rear, self.c + self.c2, ("kh2", self.kh2)),
        ];
        let (stop, linear, hertz) = stops.into_iter().max_by(|a, b| {
            self.tangent_stiffness(a.0)
                .total_cmp(&self.tangent_stiffness(b.0))
        })?;
        let extra = self.tangent_stiffness(stop) - linear;
        if extra <= linear {
            return None;
        }
        let open = self.tangent_stiffness(Stop::Open) - self.c;
        if stop == Stop::Open || open >= extra - open {
            Some(("c3", self.c3, open))
        } else {
            Some((hertz.0, hertz.1, extra - open))
        }
    }

    /// The stiffness of the relative motion with `stop` holding the body, N/m: `c`, `c + c1`
    /// or `c + c2` for linear springs. A cubic spring adds its tangent `3·c3·u*²` at the
    /// amplitude `u* = max(gap, gap2, ∛(F*/c3))` where it alone would balance the force scale
    /// `F* = F + c·Δ` (the drive and the main spring at the clearance); a Hertz contact adds
    /// its tangent `3/2·kh·√δ*` at the penetration `δ* = (F*/kh)^{2/3}` where it balances
    /// `F*`. These set the step bounds and the clock's check, never the motion.
    pub fn tangent_stiffness(&self, stop: Stop) -> f64 {
        let linear = match stop {
            Stop::Open => self.c,
            Stop::Front => self.c + self.c1,
            Stop::Rear => self.c + self.c2,
        };
        if self.c3 == 0.0 && self.kh1 == 0.0 && self.kh2 == 0.0 {
            return linear;
        }
        let scale = self.force + self.c * self.delta;
        let cubic = if self.c3 > 0.0 {
            let u = self
                .gap()
                .max(self.gap2())
                .max(vibrobot_hybrid::math::cbrt(scale / self.c3));
            3.0 * self.c3 * u * u
        } else {
            0.0
        };
        let hertz = |kh: f64| {
            if kh > 0.0 {
                1.5 * kh * vibrobot_hybrid::math::pow(scale / kh, 2.0 / 3.0).sqrt()
            } else {
                0.0
            }
        };
        linear
            + cubic
            + match stop {
                Stop::Open => 0.0,
                Stop::Front => hertz(self.kh1),
                Stop::Rear => hertz(self.kh2),
            }
    }

    /// The longest stable step of time-stepping ([`crate::Robot::explicit_step_limit`]): the
    /// least [`stable_step`] of the relative motion in each spring state (the main spring; with
    /// each stop engaged), on the reduced mass, where both its frequency and its damping rate
    /// are the highest a mode shows, with the tangent stiffnesses of
    /// [`Mechanics::tangent_stiffness`] and the viscous dampers `mu`, `mu + mu1`, `mu + mu2`.
    ///
    /// [`stable_step`]: vibrobot_hybrid::integrate::moreau_jean::stable_step
    pub fn explicit_step_limit(&self) -> crate::StepLimit {
        use vibrobot_hybrid::integrate::moreau_jean::stable_step;
        let mass = self.reduced_mass();
        let rear = self.has_rear_stop();
        [
            (Stop::Open, self.mu, "the main spring alone: c", true),
            (
                Stop::Front,
                self.mu + self.mu1,
                "the front stop engaged: c + c1",
                true,
            ),
            (
                Stop::Rear,
                self.mu + self.mu2,
                "the rear stop engaged: c + c2",
                rear,
            ),
        ]
        .into_iter()
        .filter(|state| state.3)
        .map(|(stop, damping, what, _)| {
            let stiffness = self.tangent_stiffness(stop);
            crate::StepLimit {
                dt: stable_step((stiffness / mass).sqrt(), damping / mass),
                by: crate::Stiffest::Spring {
                    what,
                    stiffness,
                    damping,
                    mass,
                },
            }
        })
        .min_by(|a, b| a.dt.total_cmp(&b.dt))
        .expect("the main spring's state")
    }

    /// Whether the fastest natural time scale `1/Ω` ([`Mechanics::fastest_natural_frequency`])
    /// spans at least [`RESOLUTION`] steps of the clock at `t_end`. The error names the stiffer
    /// spring and the most it may be with these masses. Assumes valid fields.
    pub fn check_resolution(&self) -> Result<(), ParamError> {
        let step = clock_step(self.t_end);
        let least = RESOLUTION * step;
        let omega = self.fastest_natural_frequency();
        if 1.0 / omega >= least {
            return Ok(());
        }
        let mu = self.reduced_mass();
        let (stop, stop_c) = self.stiffer_stop();
        let stiffness = self.stiffest();
        if let Some((key, value, tangent)) = self.dominant_nonlinearity() {
            // A cubic spring or a Hertz contact stiffer than the linear springs: name it.
            return Err(ParamError::Combination {
                key,
                value,
                expected: format!(
                    "a softer characteristic: its tangent stiffness {} N/m (at the amplitude \
                     where it alone balances F + c·delta = {} N) makes the fastest vibration's \
                     time scale {} s with the reduced mass μ = {} kg, shorter than \
                     {RESOLUTION:e} steps of the run's clock at t_end = {} s; the stiffness \
                     may be at most {} N/m with these masses",
                    Sig(tangent),
                    Sig(self.force + self.c * self.delta),
                    Sig(1.0 / omega),
                    Sig(mu),
                    Num(self.t_end),
                    Sig(mu / (least * least))
                ),
            });
        }
        let (key, value, bound) = match self.furthest_towards_unresolved() {
            "t_end" => {
                // The clock's step at t is 2^(e − 52) for t in [2^e, 2^(e+1)): the longest
                // run keeps it at most 1/(RESOLUTION·Ω).
                let e = vibrobot_hybrid::math::log2(1.0 / (RESOLUTION * omega)).floor() + 52.0;
                let longest = vibrobot_hybrid::math::exp2(e) * 2.0;
                (
                    "t_end",
                    self.t_end,
                    format!("less than {} s with these springs and masses", Sig(longest)),
                )
            }
            mass @ ("m" | "M") => {
                // μ = mM/(m + M) at least stiffness·least²: for m, m ≥ μ_min·M/(M − μ_min).
                let mu_min = stiffness * least * least;
                let (value, other) = if mass == "m" {
                    (self.m, self.big_m)
                } else {
                    (self.big_m, self.m)
                };
                let bound = if other > mu_min {
                    format!(
                        "at least {} kg with these springs and t_end",
                        Sig(mu_min * other / (other - mu_min))
                    )
                } else {
                    "softer springs, heavier masses or a shorter run".to_string()
                };
                (mass, value, bound)
            }
            spring => {
                let (value, other) = if spring == stop {
                    (stop_c, self.c)
                } else {
                    (self.c, stop_c)
                };
                let most = mu / (least * least) - other;
                let bound = if most > 0.0 {
                    format!("at most {} N/m with these masses and t_end", Sig(most))
                } else {
                    "softer springs, heavier masses or a shorter run".to_string()
                };
                (spring, value, bound)
            }
        };
        Err(ParamError::Combination {
            key,
            value,
            expected: format!(
                "{bound}: the fastest vibration, √((c + {stop})/μ) with the reduced mass \
                 μ = mM/(m + M) = {} kg, would have a time scale of {} s, shorter than \
                 {RESOLUTION:e} steps of the run's clock at t_end = {} s ({} s each)",
                Sig(mu),
                Sig(1.0 / omega),
                Num(self.t_end),
                Sig(step)
            ),
        })
    }

    /// The parameter whose departure from the paper's data most shortens the fastest time
    /// scale against the clock's step: by the factor each contributes to `RESOLUTION·step·Ω`
    /// (`√` of a stiffness's ratio, `√` of a mass's inverse ratio, t_end's ratio).
    fn furthest_towards_unresolved(&self) -> &'static str {
        let default = |key: &str| {
            TWO_SIDED_TABLE
                .iter()
                .find(|s| s.key == key)
                .expect("a key of the table")
                .default
        };
        let (stop, stop_c) = self.stiffer_stop();
        let factors = [
            (stop, (stop_c / default(stop)).sqrt()),
            ("c", (self.c / default("c")).sqrt()),
            ("m", (default("m") / self.m).sqrt()),
            ("M", (default("M") / self.big_m).sqrt()),
            ("t_end", self.t_end / default("t_end")),
        ];
        factors
            .iter()
            .fold(factors[0], |best, &f| if f.1 > best.1 { f } else { best })
            .0
    }

    /// Excitation period 2π/ω, s.
    pub fn period(&self) -> f64 {
        std::f64::consts::TAU / self.omega
    }

    /// Engagement threshold of the front restricting spring, `ratio·Δ`, m.
    pub fn gap(&self) -> f64 {
        self.ratio * self.delta
    }

    /// Engagement threshold of the rear restricting spring, `ratio2·Δ2`, m (it engages at
    /// `u ≤ −gap2`).
    pub fn gap2(&self) -> f64 {
        self.ratio2 * self.delta2
    }
}
