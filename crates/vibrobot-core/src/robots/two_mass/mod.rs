//! The two-mass vibro-impact robots: the paper's, equation (8) of Korendiy (2018) read as the
//! model notes say (`paper`), and the same robot with a second restricting spring behind the
//! body (`two-sided`).
//!
//! # Equations
//!
//! With `u = x1 − x2`, `w = ẋ1 − ẋ2`, `gap = ratio·Δ`, the front restricting spring engaged
//! for `u ≥ gap` and, for `two-sided`, the rear one for `u ≤ −gap2` with `gap2 = ratio2·Δ2`:
//!
//! ```text
//!   Fs = c·u + μ·w + [front]·(c1·(u − gap) + μ1·w)
//!                  + [rear]·(c2·(u + gap2) + μ2·w)            spring + damper force
//!   Fe = F·sin(ω·t + ξ)                                       drive
//!   m·ẍ1 =  Fe − Fs + T12                                     inner body
//!   M·ẍ2 = −Fe + Fs − T12 + T2                                platform
//!   T12 ∈ −b12·Sign(w),   b12 = f2·m·g                        body–platform friction
//!   T2  ∈ −b2·Sign(ẋ2),   b2  = f1·(M + m)·g                  platform–ground friction
//! ```
//!
//! # State and modes
//!
//! The state is `[u, w, x2, v2, W, Dfric, Ddamp]`: the relative coordinates make both stuck
//! manifolds coordinate planes (`w = 0`, `v2 = 0`), so a stuck contact has *exactly* zero
//! relative velocity and its derivative is written as an exact zero — a stuck platform does not
//! creep. The last three components are quadratures of the drive's work `∫Fe·w dt`, the friction
//! loss `∫(b12·|w| + b2·|v2|) dt` (friction is constant while sliding) and the viscous loss
//! `∫(μ + [front]μ1 + [rear]μ2)·w² dt`, for the energy balance.
//!
//! A mode is (ground contact, body contact, stop: open, front or rear engaged). With
//! `gap + gap2 > 0` the stops never hold together, and from either one the body returns to
//! open before it can reach the other. Solving the equations of motion
//! with the stuck contacts' holding forces as unknowns gives, in closed form:
//!
//! | ground | body  | holding forces                                         | accelerations |
//! |--------|-------|--------------------------------------------------------|---------------|
//! | slip   | slip  | —                                                      | ẍ1 = (Fe−Fs+T12)/m, ẍ2 = (−Fe+Fs−T12+T2)/M |
//! | stick  | slip  | T2 = Fe − Fs + T12                                     | ẍ1 = (Fe−Fs+T12)/m, ẍ2 = 0 |
//! | slip   | stick | T12 = Fs − Fe + T2·m/(m+M)                             | ẍ1 = ẍ2 = T2/(m+M) |
//! | stick  | stick | T12 = Fs − Fe, T2 = 0 (only internal forces act)       | 0 |
//!
//! # Guards (fixed indices, `+∞` when inactive)
//!
//! | index | active when      | guard ≥ 0                        |
//! |-------|------------------|----------------------------------|
//! | 0     | platform slides  | s2·v2 (velocity reaches zero)    |
//! | 1, 2  | platform stuck   | b2 ∓ T2 (holding force at bound) |
//! | 3     | body slides      | s12·w                            |
//! | 4, 5  | body stuck       | b12 ∓ T12                        |
//! | 6     | front or open    | gap − u (open) or u − gap (front engaged) |
//! | 7     | rear or open     | u + gap2 (open) or −gap2 − u (rear engaged); `two-sided` only |
//!
//! Every mode is linear with constant coefficients, so every segment has a closed form
//! ([`segment`]); the rear stop is the front one mirrored, with its own stiffness, damping
//! and threshold. A rear stop with `c2 = μ2 = 0` exerts no force: it has no guard at all, so
//! that `two-sided` with `c2 = 0` is `paper` to the bit.
//!
//! At a guard the contacts at rest are re-decided together by the exact Coulomb solver
//! ([`vibrobot_hybrid::friction::solve`]): stick while the holding force is within the bound, else slide
//! in the direction of the net force.

pub mod segment;
pub mod table;

use std::cell::Cell;
use std::fmt;

use crate::error::ParamError;
use crate::params::ParamSpec;
use crate::robot::{Column, Params, Robot, StartKey, PAIR_START};
use crate::run::measure::{Energy, MobileRobot};
use crate::run::schedule::Leg;
use crate::run::RobotModel;
pub use table::Mechanics;
use vibrobot_hybrid::friction::{self, Contact, Law};
use vibrobot_hybrid::model::{Guards, HybridModel};
use vibrobot_hybrid::oscillator::Equation;

/// State component: relative displacement `u = x1 − x2`, m.
pub const U: usize = 0;
/// State component: relative velocity `w = ẋ1 − ẋ2`, m/s.
pub const W: usize = 1;
/// State component: platform position `x2`, m.
pub const X2: usize = 2;
/// State component: platform velocity `ẋ2`, m/s.
pub const V2: usize = 3;
/// State component: work done by the drive, J.
pub const WORK: usize = 4;
/// State component: energy lost to friction, J.
pub const FRICTION_LOSS: usize = 5;
/// State component: energy lost to viscous damping, J.
pub const DAMPING_LOSS: usize = 6;
/// State size.
pub const DIM: usize = 7;

/// Guard index: the sliding platform's velocity reaches zero.
pub const G_GROUND_SLIP: usize = 0;

/// A sliding velocity that is zero to round-off at an event, relative to the velocity scale
/// `Δ·ω`: 1e-13 of it, 450 ulps of the scale, while a located event's own velocity is a few
/// ulps; the contact's own zero is then within `1e-13·Δ·ω/a` s — sub-nanosecond for any
/// acceleration `a` the robot reaches — of the event.
const ROUND_OFF_SPEED: f64 = 1e-13;
/// Guard indices: the stuck platform's holding force reaches −b2 / +b2.
pub const G_GROUND_STICK: [usize; 2] = [1, 2];
/// Guard index: the sliding body's relative velocity reaches zero.
pub const G_BODY_SLIP: usize = 3;
/// Guard indices: the stuck body's holding force reaches −b12 / +b12.
pub const G_BODY_STICK: [usize; 2] = [4, 5];
/// Guard index: the (front) restricting spring engages or releases.
pub const G_SPRING: usize = 6;
/// Guard index: the rear restricting spring engages or releases (`two-sided` only).
pub const G_REAR: usize = 7;

/// Which restricting spring holds the body, if any.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Stop {
    /// Neither: the body is between the stops.
    Open,
    /// The front restricting spring (`u ≥ gap`).
    Front,
    /// The rear restricting spring (`u ≤ −gap2`).
    Rear,
}

impl Stop {
    /// Index of per-stop tables: 0 open, 1 front, 2 rear.
    #[inline]
    pub fn index(self) -> usize {
        self as usize
    }

    /// Word in mode codes: `open`, `engaged` (the front stop, as in the paper), `rear`.
    pub fn label(self) -> &'static str {
        match self {
            Stop::Open => "open",
            Stop::Front => "engaged",
            Stop::Rear => "rear",
        }
    }
}

/// Discrete mode of the two-mass robot.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Mode {
    /// Platform–ground contact.
    pub ground: Contact,
    /// Body–platform contact.
    pub body: Contact,
    /// The stop that holds the body, if any.
    pub stop: Stop,
}

impl fmt::Display for Mode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "ground {}, body {}, stop {}",
            self.ground.label(),
            self.body.label(),
            self.stop.label()
        )
    }
}

impl Mode {
    /// Compact label for tables: `ground/body/stop`, e.g. `stick/slip+/open`.
    pub fn code(&self) -> String {
        format!(
            "{}/{}/{}",
            self.ground.label(),
            self.body.label(),
            self.stop.label()
        )
    }
}

/// Forces acting at one instant, N.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Forces {
    /// Drive force `Fe` on the body (its reaction acts on the platform).
    pub drive: f64,
    /// Spring and damper force `Fs` (pulls the body back, pushes the platform).
    pub spring: f64,
    /// Friction `T12` on the body from the platform.
    pub body_friction: f64,
    /// Friction `T2` on the platform from the ground.
    pub ground_friction: f64,
}

/// The two-mass robot with its parameters and derived constants.
#[derive(Clone, Debug)]
pub struct TwoMass {
    p: Mechanics,
    gap: f64,
    /// Threshold of the rear stop, `ratio2·Δ2` (it engages at `u ≤ −gap2`), m.
    gap2: f64,
    /// Whether there is a rear stop (a spring or a damper behind the body).
    rear: bool,
    /// Friction bound body–platform, N (the forward kinetic one; the closed-form segments,
    /// which exist for plain Coulomb friction only, read it).
    b12: f64,
    /// Friction bound platform–ground, N (as `b12`).
    b2: f64,
    /// Friction laws body–platform and platform–ground (`b12`, `b2` both ways for plain
    /// Coulomb friction).
    laws: [Law; 2],
    /// Whether the characteristics are linear and the friction plain Coulomb
    /// ([`Mechanics::is_linear`]): closed-form segments.
    linear: bool,
    /// Whether the cubic spring or a Hertz contact acts (else the forces are the paper's
    /// expressions, the same bits).
    nonlinear_springs: bool,
    inv_m: f64,
    inv_big_m: f64,
    /// `1/(m + M)`, `κ = m/(m + M)` and the reduced mass `mM/(m + M)`: the platform's share of
    /// a sliding segment's forces, taken by every segment (products, not divisions).
    inv_total: f64,
    kappa: f64,
    reduced_mass: f64,
    /// Largest step with the stops open / the front engaged / the rear engaged, s.
    h_max: [f64; 3],
    /// A drive whose amplitude or frequency changes (a ramp of a schedule), instead of
    /// `F·sin(ωt + ξ)`; such a model has no closed-form segments.
    ramp: Option<Leg>,
    /// The relative motion's equation while the body slides, by stop ([`Stop::index`]) and
    /// platform state (stuck, sliding), built once for all closed-form segments (`None`
    /// where it has no closed form); see [`segment`].
    equations: [[Option<Equation>; 2]; 3],
    /// `(t, sin θ(t), cos θ(t))` of the drive's phase `θ = ω·t + ξ` at the last instant asked
    /// for; see [`TwoMass::phase`]. (A `Cell`: a model serves one run at a time, on one
    /// thread; parallel runs build their own.)
    phase_memo: Cell<(f64, f64, f64)>,
}

impl TwoMass {
    /// Build the model from validated parameters of `paper` or `two-sided`.
    pub fn from_params(p: &Params) -> Self {
        TwoMass::new(&Mechanics::from_params(p))
    }

    /// Build the model from validated values.
    pub fn new(p: &Mechanics) -> Self {
        let gap = p.gap();
        let inv_m = 1.0 / p.m;
        let inv_big_m = 1.0 / p.big_m;
        // Fastest oscillation each spring state can show: the relative motion with both bodies
        // free (reduced mass; a stuck platform oscillates slower), and the drive itself. Eight
        // steps per shortest period, each sampled four times for guards, resolve any guard
        // excursion (see `event`).
        let h_max = |k: f64| {
            let omega_n = (k * (inv_m + inv_big_m)).sqrt();
            let natural = if omega_n > 0.0 {
                std::f64::consts::TAU / omega_n
            } else {
                f64::INFINITY
            };
            p.period().min(natural) / 8.0
        };
        let mut model = TwoMass {
            p: *p,
            gap,
            gap2: p.gap2(),
            rear: p.has_rear_stop(),
            b12: p.f2 * p.m * p.g,
            b2: p.f1 * (p.big_m + p.m) * p.g,
            laws: [p.body_law(), p.ground_law()],
            linear: p.is_linear(),
            nonlinear_springs: p.c3 != 0.0 || p.kh1 != 0.0 || p.kh2 != 0.0,
            inv_m,
            inv_big_m,
            inv_total: 1.0 / (p.m + p.big_m),
            kappa: p.m / (p.m + p.big_m),
            reduced_mass: p.m * p.big_m / (p.m + p.big_m),
            h_max: [Stop::Open, Stop::Front, Stop::Rear].map(|s| h_max(p.tangent_stiffness(s))),
            ramp: None,
            equations: [[None; 2]; 3],
            phase_memo: Cell::new((f64::NAN, f64::NAN, f64::NAN)),
        };
        for stop in [Stop::Open, Stop::Front, Stop::Rear] {
            for ground_slides in [false, true] {
                model.equations[stop.index()][usize::from(ground_slides)] =
                    model.relative_equation(stop, ground_slides);
            }
        }
        model
    }

    /// The model driven over one leg of a drive: a constant leg is the plain model with
    /// the leg's `F`, `ω` and the phase carried in `ξ` (closed-form segments); a changing one
    /// drives with the span itself, its step bounds and error scales set by the span's largest
    /// amplitude and frequency.
    pub fn for_leg(p: &Mechanics, span: &Leg) -> Self {
        let (f, w) = (span.force, span.omega);
        if span.is_constant() {
            return TwoMass::new(&Mechanics {
                force: f.0,
                omega: w.0,
                xi: span.theta0 - w.0 * span.t0,
                ..*p
            });
        }
        let largest = Mechanics {
            force: f.0.max(f.1),
            omega: w.0.max(w.1),
            ..*p
        };
        TwoMass {
            ramp: Some(*span),
            ..TwoMass::new(&largest)
        }
    }

    /// The parameters.
    pub fn params(&self) -> &Mechanics {
        &self.p
    }

    /// Initial state from the parameters (`u = x1_0 − x2_0`, `w = v1_0 − v2_0`).
    pub fn initial_state(&self) -> [f64; DIM] {
        let p = &self.p;
        [
            p.x1_0 - p.x2_0,
            p.v1_0 - p.v2_0,
            p.x2_0,
            p.v2_0,
            0.0,
            0.0,
            0.0,
        ]
    }

    /// Drive force `F·sin(ωt + ξ)` and its rate, N and N/s.
    #[inline]
    fn drive(&self, t: f64) -> (f64, f64) {
        let (s, c) = self.phase(t);
        (self.p.force * s, self.p.force * self.p.omega * c)
    }

    /// `(sin θ, cos θ)` of the drive's phase `θ = ω·t + ξ`, remembered for the last `t` asked
    /// (the same bits). Every drive evaluation goes through it; the transition at an event and
    /// the closed-form segment that starts there ask at the same instant and share one (a
    /// closed-form segment that ends there may have left it, [`TwoMass::remember_phase`]). A
    /// remembered value is the one found for that very `t`.
    #[inline]
    fn phase(&self, t: f64) -> (f64, f64) {
        let (t_memo, s, c) = self.phase_memo.get();
        if t_memo.to_bits() == t.to_bits() {
            return (s, c);
        }
        let (s, c) = vibrobot_hybrid::trig::sin_cos(self.p.omega * t + self.p.xi);
        self.phase_memo.set((t, s, c));
        (s, c)
    }

    /// Remember `(sin θ, cos θ)` at `t`, found without [`TwoMass::phase`] (rotated from a
    /// nearby evaluation), brought back to the unit circle.
    ///
    /// Each segment starts from the phase its predecessor ended with, so without a correction
    /// the rounding of the rotations would accumulate in the modulus from segment to segment
    /// (measured: `|s² + c² − 1|` up to 2,900 ε after 2,000 s). One Newton step for
    /// `1/√(s² + c²)`, `k = (3 − s² − c²)/2`, leaves an error of `3δ²/2` for a modulus
    /// error `δ` — round-off — and keeps `|sin θ| ≤ 1` to a few ulps over any run.
    #[inline]
    fn remember_phase(&self, t: f64, s: f64, c: f64) {
        let k = 1.5 - 0.5 * (s * s + c * c);
        self.phase_memo.set((t, s * k, c * k));
    }

    /// The drive in force, the span's where it changes in time.
    #[inline]
    fn excitation(&self, t: f64) -> (f64, f64) {
        match &self.ramp {
            Some(span) => span.drive(t),
            None => self.drive(t),
        }
    }

    /// Spring and damper force `Fs` with the body at `u`, `w` and `stop` holding it.
    #[inline]
    fn spring_force(&self, u: f64, w: f64, stop: Stop) -> f64 {
        let p = &self.p;
        let fs = p.c * u + p.mu * w;
        let linear = match stop {
            Stop::Open => fs,
            Stop::Front => fs + (p.c1 * (u - self.gap) + p.mu1 * w),
            Stop::Rear => fs + (p.c2 * (u + self.gap2) + p.mu2 * w),
        };
        if self.nonlinear_springs {
            linear + self.nonlinear_force(u, w, stop).0
        } else {
            linear
        }
    }

    /// The nonlinear part of `Fs` (`nonlinear`): `(force, its elastic part)` of the cubic
    /// spring `c3·u³` and the Hertz contact of the engaged stop with Hunt–Crossley damping,
    /// `kh·δ^{3/2}·(1 + 3/2·α·δ̇)` at the penetration `δ` (`u − gap` in front, `−gap2 − u`
    /// behind), never pulling (clipped at 0 where the damping would make it negative late in
    /// the restitution).
    #[inline]
    fn nonlinear_force(&self, u: f64, w: f64, stop: Stop) -> (f64, f64) {
        let p = &self.p;
        let cubic = p.c3 * u * u * u;
        let (hertz, elastic) = match stop {
            Stop::Open => (0.0, 0.0),
            Stop::Front => hunt_crossley(p.kh1, p.alpha, u - self.gap, w),
            Stop::Rear => {
                let (f, e) = hunt_crossley(p.kh2, p.alpha, -self.gap2 - u, -w);
                (-f, -e)
            }
        };
        (cubic + hertz, cubic + elastic)
    }

    /// Stiffness and damping of the relative motion's linear part with `stop` holding the
    /// body: `(k, d)` (the closed-form segments' coefficients).
    #[inline]
    fn stiffness_damping(&self, stop: Stop) -> (f64, f64) {
        let p = &self.p;
        match stop {
            Stop::Open => (p.c, p.mu),
            Stop::Front => (p.c + p.c1, p.mu + p.mu1),
            Stop::Rear => (p.c + p.c2, p.mu + p.mu2),
        }
    }

    /// The rate `dFs/dt` of the spring force at `(u, w)` with the relative acceleration `dw`.
    #[inline]
    fn spring_rate(&self, u: f64, w: f64, dw: f64, stop: Stop) -> f64 {
        let (stiff, damp) = self.stiffness_damping(stop);
        let linear = stiff * w + damp * dw;
        if !self.nonlinear_springs {
            return linear;
        }
        let p = &self.p;
        let hertz = match stop {
            Stop::Open => 0.0,
            Stop::Front => hunt_crossley_rate(p.kh1, p.alpha, u - self.gap, w, dw),
            Stop::Rear => -hunt_crossley_rate(p.kh2, p.alpha, -self.gap2 - u, -w, -dw),
        };
        linear + 3.0 * p.c3 * u * u * w + hertz
    }

    /// The power dissipated in the springs and dampers at `(u, w)`, W: the viscous dampers'
    /// `d·w²` and the Hunt–Crossley damping's `(F_H − kh·δ^{3/2})·δ̇` (≥ 0, also where the
    /// contact force is clipped).
    #[inline]
    fn dissipation(&self, u: f64, w: f64, stop: Stop) -> f64 {
        let (_, damping) = self.stiffness_damping(stop);
        let viscous = damping * w * w;
        if !self.nonlinear_springs {
            return viscous;
        }
        let (force, elastic) = self.nonlinear_force(u, w, stop);
        viscous + (force - elastic) * w
    }

    /// The stop that holds a body at `u` (the state at the start of a run, or a step of
    /// time-stepping).
    #[inline]
    fn stop_at(&self, u: f64) -> Stop {
        if u >= self.gap {
            Stop::Front
        } else if self.rear && u <= -self.gap2 {
            Stop::Rear
        } else {
            Stop::Open
        }
    }

    /// Drive, spring and both friction forces in `mode` (holding forces where stuck).
    #[inline]
    pub fn forces(&self, t: f64, x: &[f64; DIM], mode: Mode) -> Forces {
        self.forces_driven(self.excitation(t).0, x, mode)
    }

    /// [`TwoMass::forces`] with the drive force `fe` on the body.
    #[inline]
    pub fn forces_driven(&self, fe: f64, x: &[f64; DIM], mode: Mode) -> Forces {
        let fs = self.spring_force(x[U], x[W], mode.stop);
        let (t12, t2) = self.friction(fe, fs, mode);
        Forces {
            drive: fe,
            spring: fs,
            body_friction: t12,
            ground_friction: t2,
        }
    }

    #[inline]
    fn friction(&self, fe: f64, fs: f64, mode: Mode) -> (f64, f64) {
        let t12_slip = self.laws[0].sliding_force(mode.body);
        let t2_slip = self.laws[1].sliding_force(mode.ground);
        match (mode.ground, mode.body) {
            (Contact::Stick, Contact::Stick) => (fs - fe, 0.0),
            (Contact::Stick, _) => (t12_slip, fe - fs + t12_slip),
            (_, Contact::Stick) => (fs - fe + t2_slip * self.kappa, t2_slip),
            _ => (t12_slip, t2_slip),
        }
    }

    /// Decide the contacts that are at rest (exactly zero relative velocity) together, given
    /// the spring state and the drive force on the body from `drive` (asked for only where a
    /// contact is at rest); sliding contacts keep the sign of their velocity. `must_break[k]`
    /// forces contact k (0 body, 1 ground) out of sticking because its holding force has just
    /// reached the bound; the other contact is then re-decided against the new sliding force.
    #[inline]
    fn settle_driven(
        &self,
        drive: impl FnOnce() -> f64,
        x: &[f64; DIM],
        stop: Stop,
        must_break: [bool; 2],
    ) -> Mode {
        let vel = [x[W], x[V2]];
        if vel[0] != 0.0 && vel[1] != 0.0 {
            let state = [Contact::slip(vel[0]), Contact::slip(vel[1])];
            // Both contacts slide (a spring event between slips): nothing to decide, and no
            // drive to evaluate.
            return Mode {
                body: state[0],
                ground: state[1],
                stop,
            };
        }
        let fe = drive();
        let fs = self.spring_force(x[U], x[W], stop);
        let (im, ibm) = (self.inv_m, self.inv_big_m);
        // y = (ẇ, ẍ2) = W·(T12, T2) + y_free.
        let w = [[im + ibm, -ibm], [-ibm, ibm]];
        let y_free = [(fe - fs) * (im + ibm), -(fe - fs) * ibm];
        let state = friction::decide(&w, &y_free, &self.laws, vel, must_break);
        Mode {
            body: state[0],
            ground: state[1],
            stop,
        }
    }
}

/// A Hertz contact of stiffness `kh` with Hunt–Crossley damping `alpha` at penetration `d`
/// closing at `dd`: `(F, kh·d^{3/2})` with `F = max(0, kh·d^{3/2}·(1 + 3/2·alpha·dd))`
/// (Hunt & Crossley 1975: the damping `λ = 3/2·α·kh` of a contact whose restitution is
/// `e ≈ 1 − α·v` at impact speed `v`); `(0, 0)` out of contact.
#[inline]
fn hunt_crossley(kh: f64, alpha: f64, d: f64, dd: f64) -> (f64, f64) {
    if kh == 0.0 || d <= 0.0 {
        return (0.0, 0.0);
    }
    let elastic = kh * d * d.sqrt();
    ((elastic * (1.0 + 1.5 * alpha * dd)).max(0.0), elastic)
}

/// The rate of [`hunt_crossley`]'s force, with the penetration's rate `dd` and acceleration
/// `ddd`: 0 where it is clipped or out of contact.
#[inline]
fn hunt_crossley_rate(kh: f64, alpha: f64, d: f64, dd: f64, ddd: f64) -> f64 {
    if kh == 0.0 || d <= 0.0 || 1.0 + 1.5 * alpha * dd <= 0.0 {
        return 0.0;
    }
    let root = d.sqrt();
    kh * (1.5 * root * dd * (1.0 + 1.5 * alpha * dd) + 1.5 * alpha * d * root * ddd)
}

/// The equations with the drive force given: what [`HybridModel`] for [`TwoMass`] runs with
/// its `F·sin(ωt + ξ)` (or a leg's drive), and a drive of another kind (a coil's force) with
/// its own.
impl TwoMass {
    /// The vector field of `mode` with the drive force `fe` on the body.
    #[inline]
    pub fn rhs_driven(&self, fe: f64, x: &[f64; DIM], mode: Mode, dx: &mut [f64; DIM]) {
        let (u, w, v2) = (x[U], x[W], x[V2]);
        let fs = self.spring_force(u, w, mode.stop);
        let (t12, t2) = self.friction(fe, fs, mode);
        let (dw, dv2) = match (mode.ground, mode.body) {
            (Contact::Stick, Contact::Stick) => (0.0, 0.0),
            (Contact::Stick, _) => ((fe - fs + t12) * self.inv_m, 0.0),
            (_, Contact::Stick) => (0.0, t2 * self.inv_total),
            _ => {
                let a1 = (fe - fs + t12) * self.inv_m;
                let a2 = (-fe + fs - t12 + t2) * self.inv_big_m;
                (a1 - a2, a2)
            }
        };
        dx[U] = w;
        dx[W] = dw;
        dx[X2] = v2;
        dx[V2] = dv2;
        dx[WORK] = fe * w;
        dx[FRICTION_LOSS] = self.laws[0].loss_coefficient(mode.body) * w
            + self.laws[1].loss_coefficient(mode.ground) * v2;
        dx[DAMPING_LOSS] = self.dissipation(u, w, mode.stop);
    }

    /// The guards of `mode` with the drive force `fe` and its rate `dfe`.
    #[inline]
    pub fn guards_driven(
        &self,
        (fe, dfe): (f64, f64),
        x: &[f64; DIM],
        dx: &[f64; DIM],
        mode: Mode,
        out: &mut Guards,
    ) {
        const OFF: f64 = f64::INFINITY;
        let fs = self.spring_force(x[U], x[W], mode.stop);
        let dfs = self.spring_rate(x[U], x[W], dx[W], mode.stop);
        let (t12, t2) = self.friction(fe, fs, mode);
        // Holding limits: `s₋ − T ≥ 0` and `s₊ + T ≥ 0` (both the bound for plain Coulomb).
        let [body_limit, ground_limit] = self.laws.map(|l| l.holding);
        out.len = 0;
        // Ground contact (guards 0, 1, 2).
        match mode.ground {
            Contact::Stick => {
                // T2 = Fe − Fs + T12 while the body slides (T12 constant); 0 while it sticks.
                let dt2 = if mode.body == Contact::Stick {
                    0.0
                } else {
                    dfe - dfs
                };
                out.push(OFF, 0.0);
                out.push(ground_limit[1] - t2, -dt2);
                out.push(ground_limit[0] + t2, dt2);
            }
            s => {
                out.push(s.sign() * x[V2], s.sign() * dx[V2]);
                out.push(OFF, 0.0);
                out.push(OFF, 0.0);
            }
        }
        // Body contact (guards 3, 4, 5).
        match mode.body {
            Contact::Stick => {
                // T12 = Fs − Fe + const, and Fs is frozen while w = 0.
                let dt12 = -dfe;
                out.push(OFF, 0.0);
                out.push(body_limit[1] - t12, -dt12);
                out.push(body_limit[0] + t12, dt12);
            }
            s => {
                out.push(s.sign() * x[W], s.sign() * dx[W]);
                out.push(OFF, 0.0);
                out.push(OFF, 0.0);
            }
        }
        // Front restricting spring (guard 6) and, where there is one, the rear (guard 7).
        match mode.stop {
            Stop::Open => out.push(self.gap - x[U], -dx[U]),
            Stop::Front => out.push(x[U] - self.gap, dx[U]),
            Stop::Rear => out.push(OFF, 0.0),
        }
        if self.rear {
            match mode.stop {
                Stop::Open => out.push(x[U] + self.gap2, dx[U]),
                Stop::Rear => out.push(-self.gap2 - x[U], -dx[U]),
                Stop::Front => out.push(OFF, 0.0),
            }
        }
    }

    /// The spring and damper force `Fs` at `(u, w)` with the stop that holds a body at `u`
    /// (time-stepping, where no mode is carried).
    #[inline]
    pub fn spring_force_at(&self, u: f64, w: f64) -> f64 {
        self.spring_force(u, w, self.stop_at(u))
    }

    /// Time-stepping's quadratures over a step whose midpoint is `(q_m, v_m)` with the drive
    /// force `fe` there ([`MoreauJeanModel::accumulate`]).
    #[inline]
    pub fn accumulate_driven(
        &self,
        fe: f64,
        q_m: &[f64; 2],
        v_m: &[f64; 2],
        h: f64,
        friction_power: f64,
        x: &mut [f64; DIM],
    ) {
        x[WORK] += h * fe * v_m[0];
        x[FRICTION_LOSS] -= h * friction_power;
        let stop = self.stop_at(q_m[0]);
        x[DAMPING_LOSS] += if self.nonlinear_springs {
            h * self.dissipation(q_m[0], v_m[0], stop)
        } else {
            let (_, damping) = self.stiffness_damping(stop);
            h * damping * v_m[0] * v_m[0]
        };
    }

    /// The mode consistent with `x` at the start of a run, the drive force from `drive`.
    #[inline]
    pub fn initial_mode_driven(&self, drive: impl FnOnce() -> f64, x: &mut [f64; DIM]) -> Mode {
        self.settle_driven(drive, x, self.stop_at(x[U]), [false, false])
    }

    /// The transition at guard `guard` of `mode`, the drive force from `drive`.
    #[inline]
    pub fn transition_driven(
        &self,
        drive: impl FnOnce() -> f64,
        x: &mut [f64; DIM],
        mode: Mode,
        guard: usize,
    ) -> Mode {
        let mut stop = mode.stop;
        let mut must_break = [false, false];
        match guard {
            G_GROUND_SLIP => x[V2] = 0.0,
            1 | 2 => must_break[1] = true,
            G_BODY_SLIP => x[W] = 0.0,
            4 | 5 => must_break[0] = true,
            G_SPRING if stop == Stop::Open => stop = Stop::Front,
            G_SPRING => stop = Stop::Open,
            G_REAR if stop == Stop::Open => stop = Stop::Rear,
            G_REAR => stop = Stop::Open,
            _ => unreachable!("the two-mass model has 8 guards"),
        }
        // Sliding contacts keep their direction; a contact that was stuck stays at rest and is
        // re-decided (the spring's damping force may jump at engagement). So is one whose
        // velocity is zero to round-off at another contact's event (both change at one
        // instant, as with a drive exactly at breakaway): decided from the forces, as at a
        // true zero, not slid in the direction of its round-off — a body given 4.3e-19 m/s
        // felt friction the wrong way for a probe's 6.9e-9 s.
        let zero = ROUND_OFF_SPEED * self.p.delta * self.p.omega;
        if mode.body == Contact::Stick || x[W].abs() <= zero {
            x[W] = 0.0;
        }
        if mode.ground == Contact::Stick || x[V2].abs() <= zero {
            x[V2] = 0.0;
        }
        self.settle_driven(drive, x, stop, must_break)
    }
}

impl HybridModel<DIM> for TwoMass {
    type Mode = Mode;

    #[inline]
    fn rhs(&self, t: f64, x: &[f64; DIM], mode: Mode, dx: &mut [f64; DIM]) {
        self.rhs_driven(self.excitation(t).0, x, mode, dx)
    }

    #[inline]
    fn guards(&self, t: f64, x: &[f64; DIM], dx: &[f64; DIM], mode: Mode, out: &mut Guards) {
        self.guards_driven(self.excitation(t), x, dx, mode, out)
    }

    fn initial_mode(&self, t: f64, x: &mut [f64; DIM]) -> Mode {
        self.initial_mode_driven(|| self.excitation(t).0, x)
    }

    fn transition(&self, t: f64, x: &mut [f64; DIM], mode: Mode, guard: usize) -> Mode {
        self.transition_driven(|| self.excitation(t).0, x, mode, guard)
    }

    fn max_step(&self, mode: Mode) -> f64 {
        self.h_max[mode.stop.index()]
    }

    fn abs_scale(&self) -> [f64; DIM] {
        let p = &self.p;
        let len = p.delta;
        let vel = p.delta * p.omega;
        // The work of the drive and the main spring over the gap, or, where both are zero
        // (a free body, moving from its initial state), the kinetic energy of the body at the
        // velocity scale: never zero, or the energy quadratures would get no tolerance.
        let energy = ((p.force + p.c * p.delta) * p.delta).max(p.m * vel * vel);
        [len, vel, len, vel, energy, energy, energy]
    }
}

impl MobileRobot<DIM> for TwoMass {
    fn platform_position(&self, x: &[f64; DIM]) -> f64 {
        x[X2]
    }
    fn platform_velocity(&self, x: &[f64; DIM]) -> f64 {
        x[V2]
    }
    fn relative_displacement(&self, x: &[f64; DIM]) -> f64 {
        x[U]
    }
    fn relative_velocity(&self, x: &[f64; DIM]) -> f64 {
        x[W]
    }
    fn platform_stuck(&self, mode: Mode) -> bool {
        mode.ground == Contact::Stick
    }
    fn stop_engaged(&self, mode: Mode) -> bool {
        mode.stop != Stop::Open
    }
    fn energy(&self, _t: f64, x: &[f64; DIM]) -> Energy {
        let p = &self.p;
        let v1 = x[V2] + x[W];
        let over = (x[U] - self.gap).max(0.0);
        let mut elastic = 0.5 * p.c * x[U] * x[U] + 0.5 * p.c1 * over * over;
        if self.rear {
            let under = (x[U] + self.gap2).min(0.0);
            elastic += 0.5 * p.c2 * under * under;
        }
        if self.nonlinear_springs {
            // ∫c3·u³ du = c3·u⁴/4; ∫kh·δ^{3/2} dδ = 2/5·kh·δ^{5/2}.
            let under = (-self.gap2 - x[U]).max(0.0);
            elastic += 0.25 * p.c3 * x[U].powi(4)
                + 0.4 * p.kh1 * over * over * over.sqrt()
                + 0.4 * p.kh2 * under * under * under.sqrt();
        }
        Energy::mechanical(
            0.5 * p.m * v1 * v1 + 0.5 * p.big_m * x[V2] * x[V2],
            elastic,
            x[WORK],
            x[FRICTION_LOSS],
            x[DAMPING_LOSS],
        )
    }
    fn period(&self) -> f64 {
        self.p.period()
    }
}

impl vibrobot_hybrid::integrate::moreau_jean::MoreauJeanModel<DIM, 2> for TwoMass {
    fn split(&self, x: &[f64; DIM]) -> ([f64; 2], [f64; 2]) {
        ([x[U], x[X2]], [x[W], x[V2]])
    }
    fn join(&self, q: &[f64; 2], v: &[f64; 2], x: &mut [f64; DIM]) {
        x[U] = q[0];
        x[X2] = q[1];
        x[W] = v[0];
        x[V2] = v[1];
    }
    fn inverse_mass(&self) -> [[f64; 2]; 2] {
        // Kinetic energy ½m(v2 + w)² + ½M·v2² in (w, v2): M = [[m, m], [m, m + M]].
        let (im, ibm) = (self.inv_m, self.inv_big_m);
        [[im + ibm, -ibm], [-ibm, ibm]]
    }
    fn generalized_force(
        &self,
        t: f64,
        q: &[f64; 2],
        v: &[f64; 2],
        _x: &[f64; DIM],
        _h: f64,
    ) -> [f64; 2] {
        // Virtual work F1·δx1 + F2·δx2 with x1 = x2 + u: Q_u = F1 = Fe − Fs; Q_x2 = F1 + F2 = 0
        // (drive and springs are internal forces).
        let (fe, _) = self.excitation(t);
        [fe - self.spring_force_at(q[0], v[0]), 0.0]
    }
    fn friction_laws(&self, _t: f64) -> [Law; 2] {
        self.laws
    }
    fn accumulate(
        &self,
        t_m: f64,
        q_m: &[f64; 2],
        v_m: &[f64; 2],
        h: f64,
        friction_power: f64,
        x: &mut [f64; DIM],
    ) {
        self.accumulate_driven(self.excitation(t_m).0, q_m, v_m, h, friction_power, x)
    }
    fn mode_from(&self, _t: f64, q: &[f64; 2], contacts: [Contact; 2]) -> Mode {
        Mode {
            body: contacts[0],
            ground: contacts[1],
            stop: self.stop_at(q[0]),
        }
    }
}

/// The columns of a two-mass robot's trajectory (`trajectory.csv`, Python's arrays).
pub static COLUMNS: [Column; 12] = [
    Column::TIME,
    Column::value("x1", "body position", "m"),
    Column::value("v1", "body velocity", "m/s"),
    Column::value("x2", "platform position", "m"),
    Column::value("v2", "platform velocity", "m/s"),
    Column::value("u", "body position relative to the platform, x1 - x2", "m"),
    Column::mode("contacts ground/body and the stop: stick, slip+ or slip-; open, engaged or rear"),
    Column::EVENT,
    Column::value("drive_force", "drive force Fe on the body", "N"),
    Column::value(
        "spring_force",
        "spring and damper force Fs on the body",
        "N",
    ),
    Column::value(
        "body_friction",
        "friction T12 on the body from the platform",
        "N",
    ),
    Column::value(
        "ground_friction",
        "friction T2 on the platform from the ground",
        "N",
    ),
];

/// A two-mass state as the values of [`PAIR_START`]: the body's and the platform's positions
/// and velocities.
pub fn start_values(x: &[f64], out: &mut [f64]) {
    out[..4].copy_from_slice(&[x[X2] + x[U], x[V2] + x[W], x[X2], x[V2]]);
}

impl RobotModel<DIM, 2> for TwoMass {
    fn driven(p: &Params, leg: &Leg) -> Self {
        TwoMass::for_leg(&Mechanics::from_params(p), leg)
    }

    fn initial_state(&self) -> [f64; DIM] {
        TwoMass::initial_state(self)
    }

    fn start_values(&self, x: &[f64; DIM], out: &mut [f64]) {
        start_values(x, out);
    }

    fn mode_code(&self, mode: Mode) -> String {
        mode.code()
    }

    fn row(&self, t: f64, x: &[f64; DIM], mode: Mode, out: &mut Vec<f64>) {
        let f = self.forces(t, x, mode);
        out.extend([
            x[X2] + x[U],
            x[V2] + x[W],
            x[X2],
            x[V2],
            x[U],
            f.drive,
            f.spring,
            f.body_friction,
            f.ground_friction,
        ]);
    }
}

/// A two-mass robot of the library: the model [`TwoMass`] with one of the two tables.
pub struct TwoMassRobot {
    name: &'static str,
    summary: &'static str,
    table: &'static [ParamSpec],
}

/// `paper`: the robot of equation (8), one restricting spring in front of the body.
pub static PAPER: TwoMassRobot = TwoMassRobot {
    name: "paper",
    summary: "the paper's two-mass robot, equation (8): one restricting spring in front of \
              the body (Korendiy 2018)",
    table: &table::PAPER_TABLE,
};

/// `two-sided`: the paper's robot with a second restricting spring behind the body.
pub static TWO_SIDED: TwoMassRobot = TwoMassRobot {
    name: "two-sided",
    summary: "the paper's robot with a second restricting spring behind the body \
              (delta2, ratio2, c2, mu2), which limits the stroke on both sides",
    table: &table::TWO_SIDED_TABLE,
};

/// `nonlinear`: the two-mass robot with a cubic main spring, Hertz contacts at its stops,
/// static and direction-dependent friction; one stop in front, and one behind where `c2`,
/// `mu2` or `kh2` is set.
pub static NONLINEAR: TwoMassRobot = TwoMassRobot {
    name: "nonlinear",
    summary: "the two-mass robot with a cubic main spring (c3), Hertz contacts with \
              Hunt-Crossley damping at the stops (kh1, kh2, alpha), static friction (f1s, \
              f2s) and direction-dependent friction (aniso1, aniso2); a rear stop where c2, \
              mu2 or kh2 is set",
    table: &table::NONLINEAR_TABLE,
};

impl Robot for TwoMassRobot {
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
        let m = Mechanics::from_params(p);
        m.check()
    }

    fn explicit_step_limit(&self, p: &Params) -> Option<crate::StepLimit> {
        Some(Mechanics::from_params(p).explicit_step_limit())
    }

    fn total_weight(&self, p: &Params) -> f64 {
        let p = Mechanics::from_params(p);
        (p.m + p.big_m) * p.g
    }

    fn start_position(&self, p: &Params) -> f64 {
        Mechanics::from_params(p).x2_0
    }

    fn start_keys(&self) -> &'static [StartKey] {
        &PAIR_START
    }

    fn columns(&self) -> &'static [Column] {
        &COLUMNS
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(u: f64, w: f64, v2: f64) -> [f64; DIM] {
        [u, w, 0.0, v2, 0.0, 0.0, 0.0]
    }

    #[test]
    fn a_round_off_sliding_velocity_at_breakaway_is_decided_as_a_true_zero() {
        // The platform breaks away (guard 1) while the body's relative velocity is round-off
        // (±4.3e-19 m/s, the case that slid it the wrong way): the body's contact is decided
        // from the forces, the same as with w exactly 0, whatever the round-off's sign; a
        // real velocity (1e-6 m/s) keeps its direction.
        let p = Mechanics::default();
        let model = TwoMass::new(&p);
        let sliding = |body| Mode {
            ground: Contact::Stick,
            body,
            stop: Stop::Open,
        };
        for (t, u) in [(0.001, 0.0), (0.02, 0.01), (0.3, -0.2), (0.11, 0.03)] {
            let decide = |w: f64, body: Contact| {
                let mut x = state(u, w, 0.0);
                model.transition(t, &mut x, sliding(body), 1)
            };
            let at_zero = decide(0.0, Contact::Stick);
            for w in [4.3e-19, -4.3e-19] {
                let body = Contact::slip(w);
                assert_eq!(decide(w, body), at_zero, "t = {t}, w = {w}");
            }
            assert_eq!(decide(1e-6, Contact::slip(1.0)).body, Contact::slip(1.0));
        }
    }

    #[test]
    fn closed_form_holding_forces_agree_with_the_coulomb_solver() {
        // The table in the module doc against the generic solver, at states where each pattern
        // is the consistent one.
        let p = Mechanics::default();
        let model = TwoMass::new(&p);
        for (t, x) in [
            (0.001, state(0.0, 0.0, 0.0)),
            (0.02, state(0.01, 0.0, 0.0)),
            (0.3, state(-0.2, 0.0, 0.0)),
        ] {
            let mut x = x;
            let mode = model.initial_mode(t, &mut x);
            let f = model.forces(t, &x, mode);
            let mut dx = [0.0; DIM];
            model.rhs(t, &x, mode, &mut dx);
            // Reconstruct accelerations from the forces and check Newton's law for both bodies.
            let a2 = dx[V2];
            let a1 = a2 + dx[W];
            assert!(
                (p.m * a1 - (f.drive - f.spring + f.body_friction)).abs() < 1e-12,
                "{mode}"
            );
            assert!(
                (p.big_m * a2 - (-f.drive + f.spring - f.body_friction + f.ground_friction)).abs()
                    < 1e-12,
                "{mode}"
            );
            assert!(f.body_friction.abs() <= model.b12 * (1.0 + 1e-12), "{mode}");
            assert!(
                f.ground_friction.abs() <= model.b2 * (1.0 + 1e-12),
                "{mode}"
            );
        }
    }

    #[test]
    fn at_rest_with_small_drive_everything_sticks() {
        // Fe(1e-5 s) = 100·sin(3e-4) = 0.03 N < b12 = 0.417 N: both contacts hold.
        let model = TwoMass::new(&Mechanics::default());
        let mut x = state(0.0, 0.0, 0.0);
        let mode = model.initial_mode(1e-5, &mut x);
        assert_eq!(
            (mode.ground, mode.body, mode.stop),
            (Contact::Stick, Contact::Stick, Stop::Open)
        );
        let mut dx = [1.0; DIM];
        model.rhs(1e-5, &x, mode, &mut dx);
        assert_eq!(dx, [0.0; DIM]);
    }

    #[test]
    fn breakaway_follows_the_net_force() {
        // At t = π/(2ω) the drive is +100 N: the body breaks away forwards, and the platform
        // (holding force Fe − b12 ≈ 99.6 N > b2 ≈ 9.59 N) backwards.
        let p = Mechanics::default();
        let model = TwoMass::new(&p);
        let mut x = state(0.0, 0.0, 0.0);
        let mode = model.initial_mode(std::f64::consts::FRAC_PI_2 / p.omega, &mut x);
        assert_eq!(
            (mode.body, mode.ground),
            (Contact::SlipPos, Contact::SlipNeg)
        );
    }
}
