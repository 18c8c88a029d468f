//! The paper's Fig. 1b (`anisotropic`): two bodies on the ground joined by a spring, a drive
//! force between them, moving by friction that depends on the direction of sliding.
//!
//! # Equations
//!
//! Body 1 (in front, at `x1`) and body 2 (behind, at `x2`), displacements from the spring's
//! free length, the spring's stretch `s = x1 − x2`:
//!
//! ```text
//!   Fs = c·s + μ·ṡ                     spring and damper (tension pulls the bodies together)
//!   Fe = F·sin(ω·t + ξ)                drive, pushing the bodies apart
//!   m1·ẍ1 =  Fe − Fs + T1              T1 ∈ friction law of body 1 on the ground
//!   m2·ẍ2 = −Fe + Fs + T2              T2 ∈ friction law of body 2
//! ```
//!
//! Each body's friction is Coulomb's with its own coefficient each way
//! ([`vibrobot_hybrid::friction::Law`]): `ff·m·g` against sliding forwards, `fb·m·g` against
//! sliding backwards, the same limits at rest. Only internal forces drive the pair, so with
//! equal coefficients both ways the centre of mass moves only while the friction forces fail
//! to cancel; with `fb > ff` each body slips forwards more easily than backwards and the pair
//! creeps forwards (a test pins the mirror image: swapping the coefficients and shifting the
//! drive's phase by π reverses the motion exactly).
//!
//! # State, modes, guards
//!
//! The state is `[x1, v1, x2, v2, W, Dfric, Ddamp]`, the last three the drive's work
//! `∫Fe·ṡ dt`, the friction loss and the viscous loss, for the energy balance. A mode is the
//! pair of contact states. The Delassus matrix is `diag(1/m1, 1/m2)`: the contacts are
//! coupled only through the spring's state, so a stuck body's holding force is minus the rest
//! of its forces (`T1 = Fs − Fe`, `T2 = Fe − Fs`).
//!
//! | index | active when    | guard ≥ 0                         |
//! |-------|----------------|-----------------------------------|
//! | 0     | body 1 slides  | s1·v1 (velocity reaches zero)     |
//! | 1, 2  | body 1 stuck   | limit ∓ T1 (holding force at a limit) |
//! | 3     | body 2 slides  | s2·v2                             |
//! | 4, 5  | body 2 stuck   | limit ∓ T2                        |
//!
//! The modes are linear, but the library's closed forms are the two-mass robot's: every
//! segment is integrated numerically (DOP853, events located by the sampled guards).
//!
//! The measurements' platform is the rear body and their body the front one; the trajectory
//! also has the centre of mass, `(m1·x1 + m2·x2)/(m1 + m2)`.

use std::fmt;

use crate::error::{Num, ParamError, Sig};
use crate::params::{clock_step, Domain, Group, ParamSpec, RESOLUTION};
use crate::robot::{Column, ColumnKind, Params, Robot};
use crate::robots::two_mass::table as two_mass;
use crate::run::measure::{Energy, MobileRobot};
use crate::run::schedule::Leg;
use crate::run::RobotModel;
use vibrobot_hybrid::friction::{self, Contact, Law};
use vibrobot_hybrid::integrate::moreau_jean::MoreauJeanModel;
use vibrobot_hybrid::model::{ClosedForm, Guards, HybridModel, NoClosedForm};

/// State component: body 1's position, m.
pub const X1: usize = 0;
/// State component: body 1's velocity, m/s.
pub const V1: usize = 1;
/// State component: body 2's position, m.
pub const X2: usize = 2;
/// State component: body 2's velocity, m/s.
pub const V2: usize = 3;
/// State component: work done by the drive, J.
pub const WORK: usize = 4;
/// State component: energy lost to friction, J.
pub const FRICTION_LOSS: usize = 5;
/// State component: energy lost to viscous damping, J.
pub const DAMPING_LOSS: usize = 6;
/// State size.
pub const DIM: usize = 7;

const fn spec(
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

/// A key shared with the two-mass robots, with this robot's default.
const fn shared(spec: ParamSpec, default: f64) -> ParamSpec {
    ParamSpec { default, ..spec }
}

/// The table of `anisotropic`, the keys it shares with the two-mass robots meaning what they
/// mean there. Defaults: a 0.5 kg front body and a 1 kg rear one on a 200 N/m spring, driven
/// at 5 N, 15 rad/s (below the pair's natural frequency √(c/μ) = 24.5 rad/s), the front body
/// three times harder to push backwards than forwards and the rear one twice.
pub static TABLE: [ParamSpec; 13] = [
    spec(
        "m1",
        "front body mass",
        0.5,
        "kg",
        Domain::Positive,
        Group::Bodies,
    ),
    spec(
        "m2",
        "rear body mass",
        1.0,
        "kg",
        Domain::Positive,
        Group::Bodies,
    ),
    shared(two_mass::PAPER_KEYS[2], 200.0),
    shared(two_mass::PAPER_KEYS[4], 0.5),
    shared(two_mass::PAPER_KEYS[8], 5.0),
    shared(two_mass::PAPER_KEYS[9], 15.0),
    shared(two_mass::PAPER_KEYS[10], 0.0),
    spec(
        "ff1",
        "friction coefficient of the front body on the ground, sliding forwards",
        0.1,
        "-",
        Domain::NonNegative,
        Group::Friction,
    ),
    spec(
        "fb1",
        "friction coefficient of the front body on the ground, sliding backwards",
        0.3,
        "-",
        Domain::NonNegative,
        Group::Friction,
    ),
    spec(
        "ff2",
        "friction coefficient of the rear body on the ground, sliding forwards",
        0.1,
        "-",
        Domain::NonNegative,
        Group::Friction,
    ),
    spec(
        "fb2",
        "friction coefficient of the rear body on the ground, sliding backwards",
        0.2,
        "-",
        Domain::NonNegative,
        Group::Friction,
    ),
    two_mass::PAPER_KEYS[13],
    shared(two_mass::T_END_KEY, 5.0),
];

/// The values of `anisotropic`'s parameters.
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
    /// Drive amplitude `F`, N.
    pub force: f64,
    /// Drive frequency ω, rad/s.
    pub omega: f64,
    /// Drive phase ξ, rad.
    pub xi: f64,
    /// Friction coefficients forwards and backwards, front body.
    pub f1: [f64; 2],
    /// Friction coefficients forwards and backwards, rear body.
    pub f2: [f64; 2],
    /// Gravitational acceleration, m/s².
    pub g: f64,
    /// Simulated time, s.
    pub t_end: f64,
}

impl Values {
    /// By position in [`TABLE`].
    pub fn from_params(p: &Params) -> Values {
        let v = p.values();
        debug_assert_eq!(v.len(), TABLE.len());
        Values {
            m1: v[0],
            m2: v[1],
            c: v[2],
            mu: v[3],
            force: v[4],
            omega: v[5],
            xi: v[6],
            f1: [v[7], v[8]],
            f2: [v[9], v[10]],
            g: v[11],
            t_end: v[12],
        }
    }

    /// The reduced mass `m1·m2/(m1 + m2)`, kg.
    pub fn reduced_mass(&self) -> f64 {
        self.m1 * self.m2 / (self.m1 + self.m2)
    }
}

/// The discrete mode: each body's contact with the ground.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Mode {
    /// Front body.
    pub front: Contact,
    /// Rear body.
    pub rear: Contact,
}

impl fmt::Display for Mode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "front body {}, rear body {}",
            self.front.label(),
            self.rear.label()
        )
    }
}

/// The model of `anisotropic` over one leg of the drive.
#[derive(Clone, Debug)]
pub struct Anisotropic {
    p: Values,
    laws: [Law; 2],
    inv_m: [f64; 2],
    /// The drive over this leg (constant or changing).
    leg: Leg,
    h_max: f64,
}

impl Anisotropic {
    /// The model with the values of `p` and the drive of `leg`.
    pub fn new(p: &Values, leg: &Leg) -> Anisotropic {
        let law = |f: [f64; 2], m: f64| {
            let n = m * p.g;
            Law {
                kinetic: [f[0] * n, f[1] * n],
                holding: [f[0] * n, f[1] * n],
            }
        };
        let natural = (p.c / p.reduced_mass()).sqrt();
        let fastest = leg.omega.0.max(leg.omega.1).max(natural);
        Anisotropic {
            p: *p,
            laws: [law(p.f1, p.m1), law(p.f2, p.m2)],
            inv_m: [1.0 / p.m1, 1.0 / p.m2],
            leg: *leg,
            // Eight steps per shortest period, each sampled four times for guards.
            h_max: std::f64::consts::TAU / fastest / 8.0,
        }
    }

    /// Drive force and its rate, N and N/s.
    #[inline]
    fn drive(&self, t: f64) -> (f64, f64) {
        self.leg.drive(t)
    }

    /// Spring force and its rate at a state with accelerations `a`.
    #[inline]
    fn spring(&self, x: &[f64; DIM], a: [f64; 2]) -> (f64, f64) {
        let (s, ds) = (x[X1] - x[X2], x[V1] - x[V2]);
        (
            self.p.c * s + self.p.mu * ds,
            self.p.c * ds + self.p.mu * (a[0] - a[1]),
        )
    }

    /// The forces on the bodies besides friction, N.
    #[inline]
    fn applied(&self, t: f64, x: &[f64; DIM]) -> [f64; 2] {
        let (fe, _) = self.drive(t);
        let (fs, _) = self.spring(x, [0.0; 2]);
        [fe - fs, -fe + fs]
    }

    /// Each body's friction in `mode`: the holding force where stuck.
    #[inline]
    fn friction(&self, applied: [f64; 2], mode: Mode) -> [f64; 2] {
        let states = [mode.front, mode.rear];
        let mut r = [0.0; 2];
        for k in 0..2 {
            r[k] = match states[k] {
                Contact::Stick => -applied[k],
                s => self.laws[k].sliding_force(s),
            };
        }
        r
    }

    fn settle(&self, t: f64, x: &[f64; DIM], must_break: [bool; 2]) -> Mode {
        let applied = self.applied(t, x);
        let w = [[self.inv_m[0], 0.0], [0.0, self.inv_m[1]]];
        let y_free = [applied[0] * self.inv_m[0], applied[1] * self.inv_m[1]];
        let [front, rear] = friction::decide(&w, &y_free, &self.laws, [x[V1], x[V2]], must_break);
        Mode { front, rear }
    }
}

impl HybridModel<DIM> for Anisotropic {
    type Mode = Mode;

    fn rhs(&self, t: f64, x: &[f64; DIM], mode: Mode, dx: &mut [f64; DIM]) {
        let (fe, _) = self.drive(t);
        let applied = self.applied(t, x);
        let r = self.friction(applied, mode);
        let states = [mode.front, mode.rear];
        let mut a = [0.0; 2];
        for k in 0..2 {
            if states[k] != Contact::Stick {
                a[k] = (applied[k] + r[k]) * self.inv_m[k];
            }
        }
        let ds = x[V1] - x[V2];
        dx[X1] = x[V1];
        dx[V1] = a[0];
        dx[X2] = x[V2];
        dx[V2] = a[1];
        dx[WORK] = fe * ds;
        dx[FRICTION_LOSS] = self.laws[0].loss_coefficient(mode.front) * x[V1]
            + self.laws[1].loss_coefficient(mode.rear) * x[V2];
        dx[DAMPING_LOSS] = self.p.mu * ds * ds;
    }

    fn guards(&self, t: f64, x: &[f64; DIM], dx: &[f64; DIM], mode: Mode, out: &mut Guards) {
        const OFF: f64 = f64::INFINITY;
        let (_, dfe) = self.drive(t);
        let applied = self.applied(t, x);
        let (_, dfs) = self.spring(x, [dx[V1], dx[V2]]);
        let rates = [dfe - dfs, -dfe + dfs];
        let r = self.friction(applied, mode);
        out.len = 0;
        for (k, state) in [mode.front, mode.rear].into_iter().enumerate() {
            let v = [x[V1], x[V2]][k];
            let dv = [dx[V1], dx[V2]][k];
            match state {
                Contact::Stick => {
                    // T = −applied: its rate is minus the applied force's.
                    let limit = self.laws[k].holding;
                    out.push(OFF, 0.0);
                    out.push(limit[1] - r[k], rates[k]);
                    out.push(limit[0] + r[k], -rates[k]);
                }
                s => {
                    out.push(s.sign() * v, s.sign() * dv);
                    out.push(OFF, 0.0);
                    out.push(OFF, 0.0);
                }
            }
        }
    }

    fn initial_mode(&self, t: f64, x: &mut [f64; DIM]) -> Mode {
        self.settle(t, x, [false, false])
    }

    fn transition(&self, t: f64, x: &mut [f64; DIM], mode: Mode, guard: usize) -> Mode {
        let mut must_break = [false, false];
        match guard {
            0 => x[V1] = 0.0,
            1 | 2 => must_break[0] = true,
            3 => x[V2] = 0.0,
            4 | 5 => must_break[1] = true,
            _ => unreachable!("the anisotropic robot has 6 guards"),
        }
        if mode.front == Contact::Stick {
            x[V1] = 0.0;
        }
        if mode.rear == Contact::Stick {
            x[V2] = 0.0;
        }
        self.settle(t, x, must_break)
    }

    fn max_step(&self, _mode: Mode) -> f64 {
        self.h_max
    }

    fn abs_scale(&self) -> [f64; DIM] {
        let p = &self.p;
        // The relative motion's amplitude under the drive, F/(c + μ_r·ω²): the stiffness or
        // the inertia, whichever dominates.
        let len = (p.force / (p.c + p.reduced_mass() * p.omega * p.omega)).max(1e-9);
        let vel = len * p.omega;
        let energy = (p.force * len).max((p.m1 + p.m2) * vel * vel).max(1e-12);
        [len, vel, len, vel, energy, energy, energy]
    }
}

impl ClosedForm<DIM> for Anisotropic {
    type Segment = NoClosedForm;
    fn closed_segment(&self, _: f64, _: &[f64; DIM], _: Mode, _: &mut NoClosedForm) -> bool {
        false
    }
}

impl MoreauJeanModel<DIM, 2> for Anisotropic {
    fn split(&self, x: &[f64; DIM]) -> ([f64; 2], [f64; 2]) {
        ([x[X1], x[X2]], [x[V1], x[V2]])
    }
    fn join(&self, q: &[f64; 2], v: &[f64; 2], x: &mut [f64; DIM]) {
        x[X1] = q[0];
        x[X2] = q[1];
        x[V1] = v[0];
        x[V2] = v[1];
    }
    fn inverse_mass(&self) -> [[f64; 2]; 2] {
        [[self.inv_m[0], 0.0], [0.0, self.inv_m[1]]]
    }
    fn generalized_force(
        &self,
        t: f64,
        q: &[f64; 2],
        v: &[f64; 2],
        _x: &[f64; DIM],
        _h: f64,
    ) -> [f64; 2] {
        let x = [q[0], v[0], q[1], v[1], 0.0, 0.0, 0.0];
        self.applied(t, &x)
    }
    fn friction_laws(&self) -> [Law; 2] {
        self.laws
    }
    fn accumulate(
        &self,
        t_m: f64,
        _q_m: &[f64; 2],
        v_m: &[f64; 2],
        h: f64,
        friction_power: f64,
        x: &mut [f64; DIM],
    ) {
        let (fe, _) = self.drive(t_m);
        let ds = v_m[0] - v_m[1];
        x[WORK] += h * fe * ds;
        x[FRICTION_LOSS] -= h * friction_power;
        x[DAMPING_LOSS] += h * self.p.mu * ds * ds;
    }
    fn mode_from(&self, _t: f64, _q: &[f64; 2], contacts: [Contact; 2]) -> Mode {
        Mode {
            front: contacts[0],
            rear: contacts[1],
        }
    }
}

impl Anisotropic {
    /// The centre of mass's position, m.
    fn centre(&self, x: &[f64; DIM]) -> f64 {
        (self.p.m1 * x[X1] + self.p.m2 * x[X2]) / (self.p.m1 + self.p.m2)
    }
    /// The centre of mass's velocity, m/s.
    fn centre_velocity(&self, x: &[f64; DIM]) -> f64 {
        (self.p.m1 * x[V1] + self.p.m2 * x[V2]) / (self.p.m1 + self.p.m2)
    }
}

/// The measurements' "platform" is the rear body and their "body" the front one (`x2_end`,
/// `x1_end` are theirs): the spring keeps the bodies together, so over whole periods of a
/// steady motion each body and the centre of mass advance alike.
impl MobileRobot<DIM> for Anisotropic {
    fn platform_position(&self, x: &[f64; DIM]) -> f64 {
        x[X2]
    }
    fn platform_velocity(&self, x: &[f64; DIM]) -> f64 {
        x[V2]
    }
    fn relative_displacement(&self, x: &[f64; DIM]) -> f64 {
        x[X1] - x[X2]
    }
    fn relative_velocity(&self, x: &[f64; DIM]) -> f64 {
        x[V1] - x[V2]
    }
    fn platform_stuck(&self, mode: Mode) -> bool {
        mode.rear == Contact::Stick
    }
    fn stop_engaged(&self, _mode: Mode) -> bool {
        false
    }
    fn energy(&self, _t: f64, x: &[f64; DIM]) -> Energy {
        let p = &self.p;
        let s = x[X1] - x[X2];
        Energy::mechanical(
            0.5 * p.m1 * x[V1] * x[V1] + 0.5 * p.m2 * x[V2] * x[V2],
            0.5 * p.c * s * s,
            x[WORK],
            x[FRICTION_LOSS],
            x[DAMPING_LOSS],
        )
    }
    fn period(&self) -> f64 {
        std::f64::consts::TAU / self.p.omega
    }
}

/// The columns of `anisotropic`'s trajectory.
pub static COLUMNS: [Column; 13] = [
    Column {
        name: "t",
        meaning: "time",
        unit: "s",
        kind: ColumnKind::Time,
    },
    Column::value("x1", "front body position", "m"),
    Column::value("v1", "front body velocity", "m/s"),
    Column::value("x2", "rear body position", "m"),
    Column::value("v2", "rear body velocity", "m/s"),
    Column::value("xc", "centre of mass position", "m"),
    Column::value("vc", "centre of mass velocity", "m/s"),
    Column {
        name: "mode",
        meaning: "contacts front/rear with the ground: stick, slip+ or slip-",
        unit: "-",
        kind: ColumnKind::Mode,
    },
    Column {
        name: "event",
        meaning: "1 where the row is a mode switch",
        unit: "-",
        kind: ColumnKind::Event,
    },
    Column::value(
        "drive_force",
        "drive force Fe pushing the bodies apart",
        "N",
    ),
    Column::value("spring_force", "spring and damper force Fs (tension)", "N"),
    Column::value("front_friction", "friction T1 on the front body", "N"),
    Column::value("rear_friction", "friction T2 on the rear body", "N"),
];

impl RobotModel<DIM, 2> for Anisotropic {
    fn driven(p: &Params, leg: &Leg) -> Self {
        Anisotropic::new(&Values::from_params(p), leg)
    }
    fn initial_state(&self) -> [f64; DIM] {
        [0.0; DIM]
    }
    fn mode_code(&self, mode: Mode) -> String {
        format!("{}/{}", mode.front.label(), mode.rear.label())
    }
    fn row(&self, t: f64, x: &[f64; DIM], mode: Mode, out: &mut Vec<f64>) {
        let (fe, _) = self.drive(t);
        let (fs, _) = self.spring(x, [0.0; 2]);
        let r = self.friction(self.applied(t, x), mode);
        out.extend([
            x[X1],
            x[V1],
            x[X2],
            x[V2],
            self.centre(x),
            self.centre_velocity(x),
            fe,
            fs,
            r[0],
            r[1],
        ]);
    }
}

/// The robot `anisotropic`.
pub struct AnisotropicRobot;

/// `anisotropic` (Fig. 1b).
pub static ANISOTROPIC: AnisotropicRobot = AnisotropicRobot;

impl Robot for AnisotropicRobot {
    fn name(&self) -> &'static str {
        "anisotropic"
    }
    fn summary(&self) -> &'static str {
        "the paper's Fig. 1b: two bodies joined by a spring, a drive force between them, \
         moving by friction that differs forwards and backwards (ff1, fb1, ff2, fb2)"
    }
    fn table(&self) -> &'static [ParamSpec] {
        &TABLE
    }
    fn check(&self, p: &Params) -> Result<(), ParamError> {
        // The spring's vibration, √(c/μ_r), resolved by the clock at t_end.
        let v = Values::from_params(p);
        let step = clock_step(v.t_end);
        let least = RESOLUTION * step;
        let omega = (v.c / v.reduced_mass()).sqrt();
        if 1.0 / omega >= least {
            return Ok(());
        }
        Err(ParamError::Combination {
            key: "c",
            value: v.c,
            expected: format!(
                "at most {} N/m with these masses and t_end: the spring's vibration √(c/μ) \
                 (μ = m1·m2/(m1 + m2) = {} kg) would have a time scale of {} s, shorter than \
                 {RESOLUTION:e} steps of the run's clock at t_end = {} s",
                Sig(v.reduced_mass() / (least * least)),
                Sig(v.reduced_mass()),
                Sig(1.0 / omega),
                Num(v.t_end)
            ),
        })
    }
    fn total_weight(&self, p: &Params) -> f64 {
        let v = Values::from_params(p);
        (v.m1 + v.m2) * v.g
    }
    fn start_position(&self, _p: &Params) -> f64 {
        0.0
    }
    fn columns(&self) -> &'static [Column] {
        &COLUMNS
    }
}
