//! The paper's Fig. 1a (`jumping`): a single body on thin rods, attached to it by elastic
//! elements of stiffness `c` inclined to the support at `φ`, driven by a force inclined to the
//! rods at `φ1`; the body "jumps" along the support.
//!
//! # Model
//!
//! A planar point body of mass `m` at `(x, y)`. The rods are one massless leg along the fixed
//! direction `e = (cos φ, sin φ)` (from the foot up to the body; `φ < π/2` leans the leg
//! forwards), axially elastic (the elastic element: stiffness `c`, free length `L0` from the
//! foot to the body; undamped, so that a massless leg leaves the ground exactly at its free
//! length) and laterally rigid (clamped to the body, which keeps its
//! orientation). The foot touches the ground `y_foot = 0` with Coulomb friction, `ff` against
//! sliding forwards and `fb` backwards (the same limits at rest). The drive is
//! `F·sin(ω·t + ξ)` along `a = (cos(φ + φ1), sin(φ + φ1))`.
//!
//! **Stance** (foot on the ground): the leg's length is `ℓ = y/sin φ`, its compression
//! `δ = L0 − ℓ`, its force `P = c·δ`, the foot at `x_f = x − y·cot φ`. The ground's force
//! `R = (T, N)` reaches the body through the leg; its axial part is the spring's,
//! `T·cos φ + N·sin φ = P`, and its lateral part is carried by the clamp. With the drive `D`:
//!
//! ```text
//!   m·ẍ = D_x + T,   m·ÿ = D_y − m·g + N
//!   foot stuck (ẋ_f = 0):  ℓ̈ = (P + D·e − m·g·sin φ)/m along e,
//!                          T = cos φ·(P + D·e − m·g·sin φ) − D_x,
//!                          N = sin φ·(P + D·e − m·g·sin φ) − D_y + m·g,
//!                          held while −ff·N ≤ T ≤ fb·N
//!   foot sliding (σ = sign ẋ_f):  T = −σ·f_σ·N,  N = P/(sin φ − σ·f_σ·cos φ)
//! ```
//!
//! The denominator is positive when `|tan φ|` exceeds the friction coefficient that opposes the
//! slide (`check` refuses legs inclined so steeply that they would lock: a massless rod whose
//! foot can neither hold nor slide is Painlevé's paradox, not a robot).
//!
//! **Flight** (`N` reached 0: a sliding foot's `N` is `P` over a positive number, so the leg
//! is at its free length; a stuck foot reaches a holding limit before `N` reaches 0): the leg is
//! massless and carries no force; the body is a projectile, `m·ẍ = D_x`, `m·ÿ = D_y − m·g`.
//! Whatever elastic energy `c·δ²/2` a leg still holds at lift-off (round-off) is counted with
//! the damping loss, so the balance closes. **Touch-down**: the foot's height `y − L0·sin φ` reaches 0; the leg takes up the
//! motion without an impulse (its spring starts from zero force), the foot sliding with
//! `ẋ_f = ẋ − ẏ·cot φ` or at rest.
//!
//! # State, modes, guards
//!
//! State `[x, ẋ, y, ẏ, W, D_fric, D_damp]`; modes: stance with the foot stuck or sliding, or
//! flight. Guards: 0 the sliding foot's velocity `σ·ẋ_f ≥ 0`; 1, 2 the stuck foot's holding
//! limits `fb·N − T ≥ 0`, `ff·N + T ≥ 0`; 3 the normal force `N ≥ 0` (lift-off); 4 in flight
//! the foot's height `y − L0·sin φ ≥ 0` (touch-down). Every segment is numeric. Moreau–Jean
//! time-stepping does not apply (its contacts have fixed normal forces). The measurements'
//! platform is the body (`x2_end`, its speed), their body the foot (`x1_end`; `x1 − x2` is the
//! foot's offset, `−y·cot φ` on the ground and `−L0·cos φ` in the air), and their impacts the
//! touch-downs.

use std::fmt;

use crate::error::{Num, ParamError, Sig};
use crate::params::{clock_step, Domain, Group, ParamSpec, RESOLUTION};
use crate::robot::{Column, Params, Robot, StartKey};
use crate::robots::two_mass::table::{PAPER_KEYS, T_END_KEY};
use crate::run::measure::{Energy, MobileRobot};
use crate::run::schedule::Leg;
use crate::run::RobotModel;
use vibrobot_hybrid::friction::{Contact, Law};
use vibrobot_hybrid::integrate::moreau_jean::MoreauJeanModel;
use vibrobot_hybrid::model::{Guards, HybridModel};

/// State component: the body's horizontal position, m.
pub const X: usize = 0;
/// State component: its horizontal velocity, m/s.
pub const VX: usize = 1;
/// State component: its height (of the leg's attachment above the ground), m.
pub const Y: usize = 2;
/// State component: its vertical velocity, m/s.
pub const VY: usize = 3;
/// State component: work done by the drive, J.
pub const WORK: usize = 4;
/// State component: energy lost to friction, J.
pub const FRICTION_LOSS: usize = 5;
/// State component: the legs' elastic energy lost at lift-offs (zero but for round-off: the
/// feet leave the ground with the legs at their free length), J.
pub const DAMPING_LOSS: usize = 6;
/// State size.
pub const DIM: usize = 7;

/// The table of `jumping`. Defaults: a 1 kg body on legs of 5 cm at 60° with an undamped
/// 5000 N/m elastic element (its vibration on the stuck foot √(c/m) = 71 rad/s), driven at 15 N (1.5
/// times its weight), 50 rad/s, 30° behind the legs (drive at 30° to the ground), the feet
/// sliding forwards at 0.2 and backwards at 0.6.
pub static TABLE: [ParamSpec; 16] = [
    ParamSpec::new(
        "mass",
        "body mass",
        1.0,
        "kg",
        Domain::Positive,
        Group::Bodies,
    ),
    PAPER_KEYS[2].with_default(5000.0),
    ParamSpec::new(
        "leg",
        "free length of the legs' elastic elements, foot to body along the legs",
        0.05,
        "m",
        Domain::Positive,
        Group::Springs,
    ),
    ParamSpec::new(
        "phi",
        "inclination of the legs to the support (below pi/2: leaning forwards)",
        std::f64::consts::FRAC_PI_3,
        "rad",
        Domain::Positive,
        Group::Springs,
    ),
    ParamSpec::new(
        "phi1",
        "inclination of the drive's line of action to the legs",
        -std::f64::consts::FRAC_PI_6,
        "rad",
        Domain::Any,
        Group::Drive,
    ),
    PAPER_KEYS[8].with_default(15.0),
    PAPER_KEYS[9].with_default(50.0),
    PAPER_KEYS[10].with_default(0.0),
    ParamSpec::new(
        "ff",
        "friction coefficient of the feet on the ground, sliding forwards",
        0.2,
        "-",
        Domain::Friction,
        Group::Friction,
    ),
    ParamSpec::new(
        "fb",
        "friction coefficient of the feet on the ground, sliding backwards",
        0.6,
        "-",
        Domain::Friction,
        Group::Friction,
    ),
    PAPER_KEYS[13],
    ParamSpec::new(
        "y_0",
        "initial height above the rest height on the legs (0: at rest, loaded by its weight)",
        0.0,
        "m",
        Domain::Position,
        Group::Initial,
    ),
    ParamSpec::new(
        "x2_0",
        "initial body position along the support",
        0.0,
        "m",
        Domain::Position,
        Group::Initial,
    ),
    ParamSpec::new(
        "v2_0",
        "initial body velocity along the support",
        0.0,
        "m/s",
        Domain::Any,
        Group::Initial,
    ),
    ParamSpec::new(
        "vy_0",
        "initial vertical body velocity",
        0.0,
        "m/s",
        Domain::Any,
        Group::Initial,
    ),
    T_END_KEY.with_default(2.0),
];

/// The start: the body's position and velocity along the support, its height and vertical
/// velocity.
static START_KEYS: [StartKey; 4] = [
    StartKey::platform("x2_0"),
    StartKey::other("v2_0"),
    StartKey::other("y_0"),
    StartKey::other("vy_0"),
];

/// The values of `jumping`'s parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Values {
    /// Body mass, kg.
    pub m: f64,
    /// Stiffness of the legs' elastic elements, N/m.
    pub c: f64,
    /// Free length `L0`, m.
    pub leg: f64,
    /// Inclination of the legs `φ`, rad.
    pub phi: f64,
    /// Inclination of the drive to the legs `φ1`, rad.
    pub phi1: f64,
    /// Friction coefficients forwards and backwards.
    pub f: [f64; 2],
    /// Gravitational acceleration, m/s².
    pub g: f64,
    /// Initial height above the rest height, m.
    pub y_0: f64,
    /// Initial position and velocity along the support, m and m/s.
    pub x_0: [f64; 2],
    /// Initial vertical velocity, m/s.
    pub vy_0: f64,
    /// Simulated time, s.
    pub t_end: f64,
}

impl Values {
    /// By position in [`TABLE`].
    pub fn from_params(p: &Params) -> Values {
        let v = p.values();
        Values {
            m: v[0],
            c: v[1],
            leg: v[2],
            phi: v[3],
            phi1: v[4],
            f: [v[8], v[9]],
            g: v[10],
            y_0: v[11],
            x_0: [v[12], v[13]],
            vy_0: v[14],
            t_end: v[15],
        }
    }

    /// The height of the body at rest on its legs, loaded by its weight: `P = m·g·sin φ`.
    pub fn rest_height(&self) -> f64 {
        let s = vibrobot_hybrid::math::sin(self.phi);
        (self.leg - self.m * self.g * s / self.c) * s
    }
}

/// The discrete mode of `jumping`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Mode {
    /// The foot on the ground: stuck or sliding.
    Stance(Contact),
    /// The foot off the ground.
    Flight,
}

impl fmt::Display for Mode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Mode::Stance(c) => write!(f, "stance, foot {}", c.label()),
            Mode::Flight => write!(f, "flight"),
        }
    }
}

/// The model of `jumping` over one leg of the drive.
#[derive(Clone, Debug)]
pub struct Jumping {
    p: Values,
    leg: Leg,
    /// `sin φ`, `cos φ`, `cot φ`.
    s: f64,
    c: f64,
    cot: f64,
    /// The drive's direction.
    a: [f64; 2],
    h_max: f64,
}

/// The forces of stance: the leg's `P` and its rate, the ground's `(T, N)` and their rates.
#[derive(Clone, Copy, Debug)]
struct Stance {
    p: f64,
    t: f64,
    n: f64,
    dt: f64,
    dn: f64,
}

impl Jumping {
    /// The model with the values of `p` and the drive of `leg`.
    pub fn new(p: &Values, leg: &Leg) -> Jumping {
        let (s, c) = vibrobot_hybrid::math::sin_cos(p.phi);
        let natural = (p.c / p.m).sqrt();
        let fastest = leg.omega.0.max(leg.omega.1).max(natural);
        Jumping {
            p: *p,
            leg: *leg,
            s,
            c,
            cot: c / s,
            a: [
                vibrobot_hybrid::math::cos(p.phi + p.phi1),
                vibrobot_hybrid::math::sin(p.phi + p.phi1),
            ],
            h_max: std::f64::consts::TAU / fastest / 8.0,
        }
    }

    /// The drive's force and its rate, N and N/s.
    #[inline]
    fn drive(&self, t: f64) -> ([f64; 2], [f64; 2]) {
        let (f, df) = self.leg.drive(t);
        (
            [f * self.a[0], f * self.a[1]],
            [df * self.a[0], df * self.a[1]],
        )
    }

    /// The leg's compression and its rate.
    #[inline]
    fn compression(&self, x: &[f64; DIM]) -> (f64, f64) {
        (self.p.leg - x[Y] / self.s, -x[VY] / self.s)
    }

    /// The foot's horizontal velocity in stance.
    #[inline]
    fn foot_velocity(&self, x: &[f64; DIM]) -> f64 {
        x[VX] - x[VY] * self.cot
    }

    /// The friction law of the foot for a normal force `n`.
    #[inline]
    fn law(&self, n: f64) -> Law {
        let k = [self.p.f[0] * n, self.p.f[1] * n];
        Law {
            kinetic: k,
            holding: k,
        }
    }

    /// The forces of stance with the foot in `contact` (stuck, or sliding `σ`).
    fn stance(&self, t: f64, x: &[f64; DIM], contact: Contact) -> Stance {
        let p = &self.p;
        let (d, dd) = self.drive(t);
        let (delta, ddelta) = self.compression(x);
        let force = p.c * delta;
        let along = |d: [f64; 2]| d[0] * self.c + d[1] * self.s;
        match contact {
            Contact::Stick => {
                let q = force + along(d) - p.m * p.g * self.s;
                let dp = p.c * ddelta;
                let dq = dp + along(dd);
                Stance {
                    p: force,
                    t: self.c * q - d[0],
                    n: self.s * q - d[1] + p.m * p.g,
                    dt: self.c * dq - dd[0],
                    dn: self.s * dq - dd[1],
                }
            }
            slide => {
                let sigma = slide.sign();
                let k = if sigma > 0.0 { p.f[0] } else { p.f[1] };
                let den = self.s - sigma * k * self.c;
                let n = force / den;
                let dn = p.c * ddelta / den;
                Stance {
                    p: force,
                    t: -sigma * k * n,
                    n,
                    dt: -sigma * k * dn,
                    dn,
                }
            }
        }
    }

    /// The stance mode of a foot at rest (ẋ_f = 0): stuck while its holding force is within the
    /// limits, else sliding against the limit it exceeds; `must_slide` forces the slide
    /// (`σ`) whose limit a guard has just reached; flight where the ground would have to pull.
    fn settle(&self, t: f64, x: &[f64; DIM], must_slide: Option<Contact>) -> Mode {
        let stuck = self.stance(t, x, Contact::Stick);
        let slide = match must_slide {
            Some(s) => Some(s),
            None if stuck.n < 0.0 => return Mode::Flight,
            None => {
                let law = self.law(stuck.n);
                if stuck.t < -law.holding[0] {
                    Some(Contact::SlipPos)
                } else if stuck.t > law.holding[1] {
                    Some(Contact::SlipNeg)
                } else {
                    None
                }
            }
        };
        match slide {
            None => Mode::Stance(Contact::Stick),
            Some(s) if self.stance(t, x, s).n < 0.0 => Mode::Flight,
            Some(s) => Mode::Stance(s),
        }
    }

    /// The start: the rest state on the legs, raised by `y_0`, moved and moving as the start keys say.
    fn rest(&self) -> [f64; DIM] {
        [
            self.p.x_0[0],
            self.p.x_0[1],
            self.p.rest_height() + self.p.y_0,
            self.p.vy_0,
            0.0,
            0.0,
            0.0,
        ]
    }
}

impl HybridModel<DIM> for Jumping {
    type Mode = Mode;

    fn rhs(&self, t: f64, x: &[f64; DIM], mode: Mode, dx: &mut [f64; DIM]) {
        let p = &self.p;
        let (d, _) = self.drive(t);
        let (ax, ay, fric) = match mode {
            Mode::Flight => (d[0] / p.m, d[1] / p.m - p.g, 0.0),
            Mode::Stance(contact) => {
                let f = self.stance(t, x, contact);
                let (ax, ay) = match contact {
                    Contact::Stick => {
                        let ay = (d[1] - p.m * p.g + f.n) / p.m;
                        (ay * self.cot, ay)
                    }
                    _ => ((d[0] + f.t) / p.m, (d[1] - p.m * p.g + f.n) / p.m),
                };
                (ax, ay, -f.t * self.foot_velocity(x))
            }
        };
        dx[X] = x[VX];
        dx[VX] = ax;
        dx[Y] = x[VY];
        dx[VY] = ay;
        dx[WORK] = d[0] * x[VX] + d[1] * x[VY];
        dx[FRICTION_LOSS] = if matches!(mode, Mode::Stance(Contact::Stick)) {
            0.0
        } else {
            fric
        };
        dx[DAMPING_LOSS] = 0.0;
    }

    fn guards(&self, t: f64, x: &[f64; DIM], dx: &[f64; DIM], mode: Mode, out: &mut Guards) {
        const OFF: f64 = f64::INFINITY;
        out.len = 0;
        match mode {
            Mode::Flight => {
                for _ in 0..4 {
                    out.push(OFF, 0.0);
                }
                out.push(x[Y] - self.p.leg * self.s, x[VY]);
            }
            Mode::Stance(contact) => {
                let f = self.stance(t, x, contact);
                match contact {
                    Contact::Stick => {
                        let [ff, fb] = self.p.f;
                        out.push(OFF, 0.0);
                        out.push(fb * f.n - f.t, fb * f.dn - f.dt);
                        out.push(ff * f.n + f.t, ff * f.dn + f.dt);
                    }
                    s => {
                        let sigma = s.sign();
                        let dvf = dx[VX] - dx[VY] * self.cot;
                        out.push(sigma * self.foot_velocity(x), sigma * dvf);
                        out.push(OFF, 0.0);
                        out.push(OFF, 0.0);
                    }
                }
                out.push(f.n, f.dn);
                out.push(OFF, 0.0);
            }
        }
    }

    fn initial_mode(&self, t: f64, x: &mut [f64; DIM]) -> Mode {
        if x[Y] > self.p.leg * self.s {
            return Mode::Flight;
        }
        let vf = self.foot_velocity(x);
        if vf != 0.0 {
            return self.settle(t, x, Some(Contact::slip(vf)));
        }
        self.settle(t, x, None)
    }

    fn transition(&self, t: f64, x: &mut [f64; DIM], mode: Mode, guard: usize) -> Mode {
        match guard {
            0 => {
                // The foot comes to rest: its velocity exactly 0.
                x[VX] = x[VY] * self.cot;
                self.settle(t, x, None)
            }
            1 => self.settle(t, x, Some(Contact::SlipNeg)),
            2 => self.settle(t, x, Some(Contact::SlipPos)),
            3 => {
                // Lift-off: the massless leg springs to its free length, its energy lost.
                let (delta, _) = self.compression(x);
                x[DAMPING_LOSS] += 0.5 * self.p.c * delta * delta;
                Mode::Flight
            }
            4 => {
                let vf = self.foot_velocity(x);
                if vf != 0.0 {
                    self.settle(t, x, Some(Contact::slip(vf)))
                } else {
                    self.settle(t, x, None)
                }
            }
            _ => unreachable!("jumping has 5 guards, {mode}"),
        }
    }

    fn max_step(&self, _mode: Mode) -> f64 {
        self.h_max
    }

    fn abs_scale(&self) -> [f64; DIM] {
        let p = &self.p;
        let omega = self.leg.omega.0.max(self.leg.omega.1);
        let force = self.leg.force.0.max(self.leg.force.1).max(p.m * p.g);
        let len = (force / (p.c + p.m * omega * omega)).max(1e-9);
        let vel = len * omega.max((p.c / p.m).sqrt());
        let energy = (force * len).max(p.m * vel * vel).max(1e-12);
        [len, vel, len, vel, energy, energy, energy]
    }
}

vibrobot_hybrid::no_closed_form!(Jumping, DIM);

/// Never run: [`RobotModel::NO_TIME_STEPPING`] refuses time-stepping first.
impl MoreauJeanModel<DIM, 2> for Jumping {
    fn split(&self, x: &[f64; DIM]) -> ([f64; 2], [f64; 2]) {
        ([x[X], x[Y]], [x[VX], x[VY]])
    }
    fn join(&self, q: &[f64; 2], v: &[f64; 2], x: &mut [f64; DIM]) {
        (x[X], x[Y], x[VX], x[VY]) = (q[0], q[1], v[0], v[1]);
    }
    fn inverse_mass(&self) -> [[f64; 2]; 2] {
        [[1.0 / self.p.m, 0.0], [0.0, 1.0 / self.p.m]]
    }
    fn generalized_force(
        &self,
        _: f64,
        _: &[f64; 2],
        _: &[f64; 2],
        _: &[f64; DIM],
        _: f64,
    ) -> [f64; 2] {
        unreachable!("time-stepping is refused for jumping")
    }
    fn friction_laws(&self, _t: f64) -> [Law; 2] {
        unreachable!("time-stepping is refused for jumping")
    }
    fn accumulate(&self, _: f64, _: &[f64; 2], _: &[f64; 2], _: f64, _: f64, _: &mut [f64; DIM]) {
        unreachable!("time-stepping is refused for jumping")
    }
    fn mode_from(&self, _: f64, _: &[f64; 2], _: [Contact; 2]) -> Mode {
        unreachable!("time-stepping is refused for jumping")
    }
}

impl MobileRobot<DIM> for Jumping {
    fn platform_position(&self, x: &[f64; DIM]) -> f64 {
        x[X]
    }
    fn platform_velocity(&self, x: &[f64; DIM]) -> f64 {
        x[VX]
    }
    fn relative_displacement(&self, x: &[f64; DIM]) -> f64 {
        // The foot's offset from the body: −y·cot φ on the ground, −L0·cos φ in the air.
        -x[Y].min(self.p.leg * self.s) * self.cot
    }
    fn relative_velocity(&self, x: &[f64; DIM]) -> f64 {
        if x[Y] < self.p.leg * self.s {
            -x[VY] * self.cot
        } else {
            0.0
        }
    }
    fn platform_stuck(&self, mode: Mode) -> bool {
        mode == Mode::Stance(Contact::Stick)
    }
    fn stop_engaged(&self, mode: Mode) -> bool {
        mode != Mode::Flight
    }
    fn energy(&self, _t: f64, x: &[f64; DIM]) -> Energy {
        let p = &self.p;
        // The leg's elastic energy only while it carries load (stance: the foot below its
        // free height); gravity's potential from the ground.
        let (delta, _) = self.compression(x);
        let elastic = if x[Y] <= p.leg * self.s {
            0.5 * p.c * delta * delta
        } else {
            0.0
        };
        Energy::mechanical(
            0.5 * p.m * (x[VX] * x[VX] + x[VY] * x[VY]),
            elastic + p.m * p.g * x[Y],
            x[WORK],
            x[FRICTION_LOSS],
            x[DAMPING_LOSS],
        )
    }
    fn period(&self) -> f64 {
        std::f64::consts::TAU / self.leg.omega.0
    }
}

/// The columns of `jumping`'s trajectory.
pub static COLUMNS: [Column; 14] = [
    Column::TIME,
    Column::value(
        "x1",
        "foot position (in flight where it would touch down)",
        "m",
    ),
    Column::value("v1", "foot velocity", "m/s"),
    Column::value("x2", "body position", "m"),
    Column::value("v2", "body velocity, horizontal", "m/s"),
    Column::value("y", "body height (of the legs' attachment)", "m"),
    Column::value("vy", "body velocity, vertical", "m/s"),
    Column::value("compression", "the legs' compression L0 - y/sin(phi)", "m"),
    Column::mode("stance with the foot stick, slip+ or slip-, or flight"),
    Column::EVENT,
    Column::value("drive_force", "drive force F*sin(omega*t + xi)", "N"),
    Column::value("leg_force", "the legs' axial force P", "N"),
    Column::value("normal", "the ground's normal force N", "N"),
    Column::value("friction", "the ground's friction T", "N"),
];

impl RobotModel<DIM, 2> for Jumping {
    const NO_TIME_STEPPING: Option<&'static str> = Some(
        "its feet leave the ground, and time-stepping here holds contacts with fixed normal \
         forces; use the methods event or adaptive",
    );
    fn driven(p: &Params, leg: &Leg) -> Self {
        Jumping::new(&Values::from_params(p), leg)
    }
    fn initial_state(&self) -> [f64; DIM] {
        self.rest()
    }
    fn start_values(&self, x: &[f64; DIM], out: &mut [f64]) {
        out[..4].copy_from_slice(&[x[X], x[VX], x[Y] - self.p.rest_height(), x[VY]]);
    }
    fn mode_code(&self, mode: Mode) -> String {
        match mode {
            Mode::Stance(c) => c.label().to_string(),
            Mode::Flight => "flight".to_string(),
        }
    }
    fn row(&self, t: f64, x: &[f64; DIM], mode: Mode, out: &mut Vec<f64>) {
        let (f, _) = self.leg.drive(t);
        let (p, n, tf) = match mode {
            Mode::Stance(c) => {
                let s = self.stance(t, x, c);
                (s.p, s.n, s.t)
            }
            Mode::Flight => (0.0, 0.0, 0.0),
        };
        let (foot_x, foot_v) = match mode {
            Mode::Stance(_) => (x[X] - x[Y] * self.cot, self.foot_velocity(x)),
            Mode::Flight => (x[X] - self.p.leg * self.c, x[VX]),
        };
        out.extend([
            foot_x,
            foot_v,
            x[X],
            x[VX],
            x[Y],
            x[VY],
            self.compression(x).0,
            f,
            p,
            n,
            tf,
        ]);
    }
}

/// The robot `jumping`.
pub struct JumpingRobot;

/// `jumping` (Fig. 1a).
pub static JUMPING: JumpingRobot = JumpingRobot;

impl Robot for JumpingRobot {
    fn name(&self) -> &'static str {
        "jumping"
    }
    fn summary(&self) -> &'static str {
        "the paper's Fig. 1a: a body on elastic legs inclined at phi, driven at phi1 to them, \
         jumping along the support: stance (the feet stuck or sliding) and flight phases"
    }
    fn table(&self) -> &'static [ParamSpec] {
        &TABLE
    }
    fn check(&self, p: &Params) -> Result<(), ParamError> {
        let v = Values::from_params(p);
        let (s, c) = vibrobot_hybrid::math::sin_cos(v.phi);
        if v.phi >= std::f64::consts::PI {
            return Err(ParamError::Combination {
                key: "phi",
                value: v.phi,
                expected: "an inclination in (0, pi) rad: the legs stand on the support"
                    .to_string(),
            });
        }
        // Sliding forwards takes sin φ > ff·cos φ, backwards sin φ > −fb·cos φ: else the foot
        // locks that way.
        for (key, f, sigma) in [("ff", v.f[0], 1.0), ("fb", v.f[1], -1.0)] {
            if s - sigma * f * c <= 0.0 {
                return Err(ParamError::Combination {
                    key,
                    value: f,
                    expected: format!(
                        "less than |tan phi| = {} with the legs at phi = {} rad: a steeper \
                         friction locks the massless legs' feet (neither holding nor sliding)",
                        Sig((s / c).abs()),
                        Num(v.phi)
                    ),
                });
            }
        }
        let least = RESOLUTION * clock_step(v.t_end);
        let omega = (v.c / v.m).sqrt();
        if 1.0 / omega < least {
            return Err(ParamError::Combination {
                key: "c",
                value: v.c,
                expected: format!(
                    "at most {} N/m with this mass and t_end: the legs' vibration √(c/m) would \
                     have a time scale shorter than {RESOLUTION:e} steps of the run's clock",
                    Sig(v.m / (least * least))
                ),
            });
        }
        if v.rest_height() <= 0.0 {
            return Err(ParamError::Combination {
                key: "c",
                value: v.c,
                expected: format!(
                    "more than m·g·sin(phi)/leg = {} N/m: the legs collapse under the body's \
                     weight",
                    Sig(v.m * v.g * s / v.leg)
                ),
            });
        }
        // The body starts above the ground: a start below it (y_0 = -1 gave a mean speed of
        // 40 m/s, the feet ahead of the body) describes no robot.
        if v.rest_height() + v.y_0 <= 0.0 {
            return Err(ParamError::Combination {
                key: "y_0",
                value: v.y_0,
                expected: format!(
                    "more than -{} m, the body's rest height on its legs: the body would start \
                     at or below the ground",
                    Sig(v.rest_height())
                ),
            });
        }
        Ok(())
    }
    fn total_weight(&self, p: &Params) -> f64 {
        let v = Values::from_params(p);
        v.m * v.g
    }
    fn start_position(&self, p: &Params) -> f64 {
        Values::from_params(p).x_0[0]
    }
    fn start_keys(&self) -> &'static [StartKey] {
        &START_KEYS
    }
    fn columns(&self) -> &'static [Column] {
        &COLUMNS
    }
    fn words(&self) -> crate::robot::Words {
        crate::robot::Words {
            platform: "body",
            body: "foot",
            impacts: "touch-downs",
            paper_figures: false,
        }
    }
}
