//! The two-body robots: two bodies on the ground joined by a spring, moving by friction —
//! the paper's Fig. 1b (`anisotropic`: a drive force between the bodies, friction that
//! depends on the direction of sliding) and Fig. 1c (`rotors`: an unbalanced rotor on each
//! body).
//!
//! # Equations
//!
//! Body 1 (in front, at `x1`) and body 2 (behind, at `x2`), displacements from the spring's
//! free length, the spring's stretch `s = x1 − x2`:
//!
//! ```text
//!   Fs = c·s + μ·ṡ                     spring and damper (tension pulls the bodies together)
//!   m1·ẍ1 = D1 − Fs + T1               T1 ∈ friction law of body 1, normal force N1
//!   m2·ẍ2 = D2 + Fs + T2               T2 ∈ friction law of body 2, normal force N2
//!   anisotropic:  D1 = −D2 = F·sin(ω·t + ξ),       Ni = mi·g
//!   rotors:       Di = me_i·r_i·ω_i²·cos ψ_i,       Ni = mi·g − me_i·r_i·ω_i²·sin ψ_i
//!                 ψ1 = ω·t + ξ, ψ2 = n2·ω·t + phi2, ω1 = ω, ω2 = n2·ω
//! ```
//!
//! Each body's friction is Coulomb's with its own coefficient each way
//! ([`vibrobot_hybrid::friction::Law`]): `ff·N` against sliding forwards, `fb·N` against
//! sliding backwards, the same limits at rest. A rotor's unbalance `me·r` turning at `ω_i`
//! (prescribed: a motor holding its speed) pushes its body with the centrifugal force
//! `me·r·ω_i²` along the unbalance's direction: its horizontal part drives the body, its
//! vertical part (up for `sin ψ > 0`) unloads the ground contact, so the friction limits
//! change in time. The bodies do not leave the ground in this model: where a normal force
//! reaches zero (guards 6 and 7) the run ends with an error naming the body, t and the mode —
//! the flight that would follow is not described.
//!
//! With `fb > ff` each body slips forwards more easily than backwards and the pair creeps
//! forwards (a test pins the mirror image of `anisotropic`: swapping the coefficients and
//! shifting the drive's phase by π reverses the motion exactly).
//!
//! # State, modes, guards
//!
//! The state is `[x1, v1, x2, v2, W, Dfric, Ddamp]`, the last three the drive's work
//! `∫(D1·v1 + D2·v2) dt`, the friction loss and the viscous loss, for the energy balance. A
//! mode is the pair of contact states. The Delassus matrix is `diag(1/m1, 1/m2)`: the
//! contacts are coupled only through the spring's state, so a stuck body's holding force is
//! minus the rest of its forces.
//!
//! | index | active when    | guard ≥ 0                         |
//! |-------|----------------|-----------------------------------|
//! | 0     | body 1 slides  | s1·v1 (velocity reaches zero)     |
//! | 1, 2  | body 1 stuck   | limit ∓ T1 (holding force at a limit) |
//! | 3     | body 2 slides  | s2·v2                             |
//! | 4, 5  | body 2 stuck   | limit ∓ T2                        |
//! | 6, 7  | rotors         | N1, N2 (a body about to lift off) |
//!
//! The library's closed forms are the two-mass robot's: every segment is integrated
//! numerically (DOP853, events located by the sampled guards). The measurements' platform is
//! the rear body and their body the front one; the trajectory also has the centre of mass,
//! `(m1·x1 + m2·x2)/(m1 + m2)`.

pub mod table;

use std::fmt;

use crate::error::{Num, ParamError, Sig};
use crate::params::{clock_step, ParamSpec, RESOLUTION};
use crate::robot::{Column, Params, Robot, StartKey, PAIR_START};
use crate::run::measure::{Energy, MobileRobot};
use crate::run::schedule::Leg;
use crate::run::RobotModel;
pub use table::{Drive, Values, ANISOTROPIC_TABLE, ROTORS_TABLE};
use vibrobot_hybrid::friction::{self, Contact, Law};
use vibrobot_hybrid::integrate::moreau_jean::MoreauJeanModel;
use vibrobot_hybrid::model::{Guards, HybridModel};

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

/// The discrete mode: each body's contact with the ground, and whether one has lifted off.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Mode {
    /// Front body.
    pub front: Contact,
    /// Rear body.
    pub rear: Contact,
    /// The body (0 front, 1 rear) whose normal force reached zero, if any (outside the model).
    pub lifted: Option<u8>,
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

/// The model of a two-body robot over one leg of the drive.
#[derive(Clone, Debug)]
pub struct TwoBody {
    p: Values,
    inv_m: [f64; 2],
    /// The drive over this leg (constant or changing): the force's amplitude and phase, or
    /// the front rotor's speed and angle.
    leg: Leg,
    h_max: f64,
}

/// The largest denominator `q` of the rotors' speed ratio `n2 = k/q` whose drive has a
/// period (`q` front turns).
pub const MAX_SPEED_RATIO_DENOMINATOR: u32 = 16;

/// Guard index: the front body's normal force reaches zero (`rotors`).
pub const G_LIFT: [usize; 2] = [6, 7];

impl TwoBody {
    /// The model with the values of `p` and the drive of `leg`.
    pub fn new(p: &Values, leg: &Leg) -> TwoBody {
        let natural = (p.c / p.reduced_mass()).sqrt();
        let rotor2 = match p.drive {
            Drive::Rotors { n2, .. } => n2.abs(),
            Drive::Between => 0.0,
        };
        let fastest_drive = leg.omega.0.max(leg.omega.1) * rotor2.max(1.0);
        TwoBody {
            p: *p,
            inv_m: [1.0 / p.m1, 1.0 / p.m2],
            leg: *leg,
            // Eight steps per shortest period, each sampled four times for guards.
            h_max: std::f64::consts::TAU / fastest_drive.max(natural) / 8.0,
        }
    }

    /// The drive on each body at `t` and its rate, N and N/s.
    #[inline]
    fn drive(&self, t: f64) -> ([f64; 2], [f64; 2]) {
        match self.p.drive {
            Drive::Between => {
                let (f, df) = self.leg.drive(t);
                ([f, -f], [df, -df])
            }
            Drive::Rotors { unbalance, .. } => {
                let mut d = [0.0; 2];
                let mut dd = [0.0; 2];
                for k in 0..2 {
                    let (w, psi, dw) = self.rotor(t, k);
                    let (s, c) = vibrobot_hybrid::math::sin_cos(psi);
                    let f = unbalance[k] * w * w;
                    d[k] = f * c;
                    dd[k] = 2.0 * unbalance[k] * w * dw * c - f * w * s;
                }
                (d, dd)
            }
        }
    }

    /// Rotor `k`'s speed, angle and angular acceleration at `t`.
    #[inline]
    fn rotor(&self, t: f64, k: usize) -> (f64, f64, f64) {
        let (w, psi) = (self.leg.omega_at(t), self.leg.phase_at(t));
        let accel = if self.leg.is_constant() {
            0.0
        } else {
            (self.leg.omega.1 - self.leg.omega.0) / (self.leg.t1 - self.leg.t0)
        };
        match (self.p.drive, k) {
            // ψ2 = n2·(θ − ξ) + phi2: the rear rotor turns n2 times as far as the front one.
            (Drive::Rotors { n2, phi2, .. }, 1) => {
                (n2 * w, n2 * (psi - self.p.xi) + phi2, n2 * accel)
            }
            _ => (w, psi, accel),
        }
    }

    /// Each body's normal force and its rate at `t`, N and N/s.
    #[inline]
    fn normal(&self, t: f64) -> ([f64; 2], [f64; 2]) {
        let weight = [self.p.m1 * self.p.g, self.p.m2 * self.p.g];
        match self.p.drive {
            Drive::Between => (weight, [0.0; 2]),
            Drive::Rotors { unbalance, .. } => {
                let mut n = weight;
                let mut dn = [0.0; 2];
                for k in 0..2 {
                    let (w, psi, dw) = self.rotor(t, k);
                    let (s, c) = vibrobot_hybrid::math::sin_cos(psi);
                    let f = unbalance[k] * w * w;
                    n[k] -= f * s;
                    dn[k] = -(2.0 * unbalance[k] * w * dw * s + f * w * c);
                }
                (n, dn)
            }
        }
    }

    /// The friction laws at `t` (the normal forces times the coefficients) and their rates.
    #[inline]
    fn laws(&self, t: f64) -> ([Law; 2], [Law; 2]) {
        let (n, dn) = self.normal(t);
        self.laws_at(n, dn)
    }

    /// The friction laws under the normal forces `n` (changing at `dn`), and their rates.
    #[inline]
    fn laws_at(&self, n: [f64; 2], dn: [f64; 2]) -> ([Law; 2], [Law; 2]) {
        let law = |f: [f64; 2], n: f64| Law {
            kinetic: [f[0] * n, f[1] * n],
            holding: [f[0] * n, f[1] * n],
        };
        (
            [law(self.p.f1, n[0]), law(self.p.f2, n[1])],
            [law(self.p.f1, dn[0]), law(self.p.f2, dn[1])],
        )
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

    /// The forces on the bodies besides friction with the drive `d`, N.
    #[inline]
    fn applied(&self, d: [f64; 2], x: &[f64; DIM]) -> [f64; 2] {
        let (fs, _) = self.spring(x, [0.0; 2]);
        [d[0] - fs, d[1] + fs]
    }

    /// Each body's friction in `mode` with the laws `laws`: the holding force where stuck.
    #[inline]
    fn friction(&self, laws: &[Law; 2], applied: [f64; 2], mode: Mode) -> [f64; 2] {
        let states = [mode.front, mode.rear];
        let mut r = [0.0; 2];
        for k in 0..2 {
            r[k] = match states[k] {
                Contact::Stick => -applied[k],
                s => laws[k].sliding_force(s),
            };
        }
        r
    }

    fn settle(&self, t: f64, x: &[f64; DIM], must_break: [bool; 2]) -> Mode {
        let applied = self.applied(self.drive(t).0, x);
        let (laws, _) = self.laws(t);
        let w = [[self.inv_m[0], 0.0], [0.0, self.inv_m[1]]];
        let y_free = [applied[0] * self.inv_m[0], applied[1] * self.inv_m[1]];
        let [front, rear] = friction::decide(&w, &y_free, &laws, [x[V1], x[V2]], must_break);
        Mode {
            front,
            rear,
            lifted: self.lifted(t),
        }
    }

    /// The body whose normal force is not positive at `t`, if any: only rotors unload the
    /// ground (with `g = 0` a pair pushed along the ground feels no friction at all).
    #[inline]
    fn lifted(&self, t: f64) -> Option<u8> {
        if self.p.drive == Drive::Between {
            return None;
        }
        let (n, _) = self.normal(t);
        (0..2u8).find(|&k| n[usize::from(k)] <= 0.0)
    }

    /// The centre of mass's position, m.
    fn centre(&self, x: &[f64; DIM]) -> f64 {
        (self.p.m1 * x[X1] + self.p.m2 * x[X2]) / (self.p.m1 + self.p.m2)
    }

    /// The centre of mass's velocity, m/s.
    fn centre_velocity(&self, x: &[f64; DIM]) -> f64 {
        (self.p.m1 * x[V1] + self.p.m2 * x[V2]) / (self.p.m1 + self.p.m2)
    }
}

impl HybridModel<DIM> for TwoBody {
    type Mode = Mode;

    fn rhs(&self, t: f64, x: &[f64; DIM], mode: Mode, dx: &mut [f64; DIM]) {
        let (d, _) = self.drive(t);
        let (laws, _) = self.laws(t);
        let applied = self.applied(d, x);
        let r = self.friction(&laws, applied, mode);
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
        dx[WORK] = d[0] * x[V1] + d[1] * x[V2];
        dx[FRICTION_LOSS] = laws[0].loss_coefficient(mode.front) * x[V1]
            + laws[1].loss_coefficient(mode.rear) * x[V2];
        dx[DAMPING_LOSS] = self.p.mu * ds * ds;
    }

    fn guards(&self, t: f64, x: &[f64; DIM], dx: &[f64; DIM], mode: Mode, out: &mut Guards) {
        const OFF: f64 = f64::INFINITY;
        let (d, dd) = self.drive(t);
        let (n, dn) = self.normal(t);
        let (laws, law_rates) = self.laws_at(n, dn);
        let applied = self.applied(d, x);
        let (_, dfs) = self.spring(x, [dx[V1], dx[V2]]);
        let rates = [dd[0] - dfs, dd[1] + dfs];
        let r = self.friction(&laws, applied, mode);
        out.len = 0;
        for (k, state) in [mode.front, mode.rear].into_iter().enumerate() {
            let v = [x[V1], x[V2]][k];
            let dv = [dx[V1], dx[V2]][k];
            match state {
                Contact::Stick => {
                    // T = −applied: its rate is minus the applied force's; the limits move
                    // with the normal force.
                    let (limit, limit_rate) = (laws[k].holding, law_rates[k].holding);
                    out.push(OFF, 0.0);
                    out.push(limit[1] - r[k], limit_rate[1] + rates[k]);
                    out.push(limit[0] + r[k], limit_rate[0] - rates[k]);
                }
                s => {
                    out.push(s.sign() * v, s.sign() * dv);
                    out.push(OFF, 0.0);
                    out.push(OFF, 0.0);
                }
            }
        }
        if let Drive::Rotors { .. } = self.p.drive {
            out.push(n[0], dn[0]);
            out.push(n[1], dn[1]);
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
            6 | 7 => {
                return Mode {
                    lifted: Some((guard - 6) as u8),
                    ..mode
                }
            }
            _ => unreachable!("the two-body robots have 8 guards"),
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
        // The relative motion's amplitude under the drive, D/(c + μ_r·ω²): the stiffness or
        // the inertia, whichever dominates.
        let omega = self.leg.omega.0.max(self.leg.omega.1);
        let force = match p.drive {
            Drive::Between => self.leg.force.0.max(self.leg.force.1),
            Drive::Rotors { unbalance, n2, .. } => {
                (unbalance[0] + unbalance[1] * n2 * n2) * omega * omega
            }
        };
        let len = (force / (p.c + p.reduced_mass() * omega * omega)).max(1e-9);
        let vel = len * omega;
        let energy = (force * len).max((p.m1 + p.m2) * vel * vel).max(1e-12);
        [len, vel, len, vel, energy, energy, energy]
    }

    fn outside(&self, mode: Mode) -> Option<&'static str> {
        match mode.lifted {
            Some(0) => Some("the front body lifts off the ground (its normal force reached 0)"),
            Some(_) => Some("the rear body lifts off the ground (its normal force reached 0)"),
            None => None,
        }
    }
}

vibrobot_hybrid::no_closed_form!(TwoBody, DIM);

impl MoreauJeanModel<DIM, 2> for TwoBody {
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
        self.applied(self.drive(t).0, &x)
    }
    fn friction_laws(&self, t: f64) -> [Law; 2] {
        self.laws(t).0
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
        let (d, _) = self.drive(t_m);
        let ds = v_m[0] - v_m[1];
        x[WORK] += h * (d[0] * v_m[0] + d[1] * v_m[1]);
        x[FRICTION_LOSS] -= h * friction_power;
        x[DAMPING_LOSS] += h * self.p.mu * ds * ds;
    }
    fn mode_from(&self, t: f64, _q: &[f64; 2], contacts: [Contact; 2]) -> Mode {
        Mode {
            front: contacts[0],
            rear: contacts[1],
            lifted: self.lifted(t),
        }
    }
}

/// The measurements' "platform" is the rear body and their "body" the front one (`x2_end`,
/// `x1_end` are theirs): the spring keeps the bodies together, so over whole periods of a
/// steady motion each body and the centre of mass advance alike.
impl MobileRobot<DIM> for TwoBody {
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
        std::f64::consts::TAU / self.leg.omega.0
    }
}

/// The columns of a two-body robot's trajectory.
pub static COLUMNS: [Column; 16] = [
    Column::TIME,
    Column::value("x1", "front body position", "m"),
    Column::value("v1", "front body velocity", "m/s"),
    Column::value("x2", "rear body position", "m"),
    Column::value("v2", "rear body velocity", "m/s"),
    Column::value("xc", "centre of mass position", "m"),
    Column::value("vc", "centre of mass velocity", "m/s"),
    Column::mode("contacts front/rear with the ground: stick, slip+ or slip-"),
    Column::EVENT,
    Column::value("front_drive", "drive force D1 on the front body", "N"),
    Column::value("rear_drive", "drive force D2 on the rear body", "N"),
    Column::value("spring_force", "spring and damper force Fs (tension)", "N"),
    Column::value("front_friction", "friction T1 on the front body", "N"),
    Column::value("rear_friction", "friction T2 on the rear body", "N"),
    Column::value("front_normal", "normal force N1 on the front body", "N"),
    Column::value("rear_normal", "normal force N2 on the rear body", "N"),
];

impl RobotModel<DIM, 2> for TwoBody {
    fn driven(p: &Params, leg: &Leg) -> Self {
        TwoBody::new(&Values::from_params(p), leg)
    }
    fn initial_state(&self) -> [f64; DIM] {
        let [x1, v1, x2, v2] = self.p.start;
        [x1, v1, x2, v2, 0.0, 0.0, 0.0]
    }
    fn start_values(&self, x: &[f64; DIM], out: &mut [f64]) {
        out[..4].copy_from_slice(&x[..4]);
    }
    fn mode_code(&self, mode: Mode) -> String {
        format!("{}/{}", mode.front.label(), mode.rear.label())
    }
    fn row(&self, t: f64, x: &[f64; DIM], mode: Mode, out: &mut Vec<f64>) {
        let (d, _) = self.drive(t);
        let (fs, _) = self.spring(x, [0.0; 2]);
        let (n, dn) = self.normal(t);
        let (laws, _) = self.laws_at(n, dn);
        let r = self.friction(&laws, self.applied(d, x), mode);
        out.extend([
            x[X1],
            x[V1],
            x[X2],
            x[V2],
            self.centre(x),
            self.centre_velocity(x),
            d[0],
            d[1],
            fs,
            r[0],
            r[1],
            n[0],
            n[1],
        ]);
    }
}

/// A two-body robot of the library: the model [`TwoBody`] with one of the two tables.
pub struct TwoBodyRobot {
    name: &'static str,
    summary: &'static str,
    table: &'static [ParamSpec],
}

/// `anisotropic` (Fig. 1b).
pub static ANISOTROPIC: TwoBodyRobot = TwoBodyRobot {
    name: "anisotropic",
    summary: "the paper's Fig. 1b: two bodies joined by a spring, a drive force between them, \
              moving by friction that differs forwards and backwards (ff1, fb1, ff2, fb2)",
    table: &ANISOTROPIC_TABLE,
};

/// `rotors` (Fig. 1c).
pub static ROTORS: TwoBodyRobot = TwoBodyRobot {
    name: "rotors",
    summary: "the paper's Fig. 1c: two bodies joined by a spring, each driven by an \
              unbalanced rotor (me1, r1, me2, r2, the rear one at n2*omega from phi2) whose \
              vertical force unloads the ground; a body lifting off ends the run",
    table: &ROTORS_TABLE,
};

impl Robot for TwoBodyRobot {
    fn name(&self) -> &'static str {
        self.name
    }
    fn summary(&self) -> &'static str {
        self.summary
    }
    fn table(&self) -> &'static [ParamSpec] {
        self.table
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
    fn explicit_step_limit(&self, p: &Params) -> Option<crate::StepLimit> {
        // The spring–damper between the bodies on their reduced mass (both sliding: the
        // highest frequency and damping rate a mode shows).
        let v = Values::from_params(p);
        let mass = v.reduced_mass();
        Some(crate::StepLimit {
            dt: vibrobot_hybrid::integrate::moreau_jean::stable_step(
                (v.c / mass).sqrt(),
                v.mu / mass,
            ),
            by: crate::Stiffest::Spring {
                what: "the spring between the bodies: c",
                stiffness: v.c,
                damping: v.mu,
                mass,
            },
        })
    }
    fn total_weight(&self, p: &Params) -> f64 {
        let v = Values::from_params(p);
        (v.m1 + v.m2) * v.g
    }
    fn start_position(&self, p: &Params) -> f64 {
        Values::from_params(p).start[2]
    }
    fn start_keys(&self) -> &'static [StartKey] {
        &PAIR_START
    }
    fn drive_period(&self, p: &Params) -> Result<f64, ParamError> {
        let v = Values::from_params(p);
        let Drive::Rotors { n2, .. } = v.drive else {
            return Ok(p.period());
        };
        // The rotors turn together through whole turns after q front turns where
        // n2 = k/q: the drive's period is q·2π/ω.
        (1..=MAX_SPEED_RATIO_DENOMINATOR)
            .find(|&q| {
                let turns = n2 * f64::from(q);
                (turns - turns.round()).abs() <= 1e-9 * turns.abs().max(1.0)
            })
            .map(|q| f64::from(q) * p.period())
            .ok_or_else(|| ParamError::Combination {
                key: "n2",
                value: n2,
                expected: format!(
                    "a ratio k/q of whole numbers with q at most \
                     {MAX_SPEED_RATIO_DENOMINATOR} for a periodic drive (the rotors' \
                     speeds in a ratio that is not such a fraction drive the robot \
                     quasi-periodically: it has no stroboscopic map)"
                ),
            })
    }
    fn columns(&self) -> &'static [Column] {
        &COLUMNS
    }
    fn words(&self) -> crate::robot::Words {
        crate::robot::Words {
            platform: "rear body",
            body: "front body",
            impacts: "none: no stops",
            paper_figures: false,
        }
    }
}
