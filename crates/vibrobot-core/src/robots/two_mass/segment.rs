//! Closed-form segments of the two-mass robots.
//!
//! In every mode the equations are linear with constant coefficients:
//!
//! * body sliding: `u'' + (d/m_e)·u' + (k/m_e)·u = (F/m_e)·sin θ + (P + T12)/m_e
//!   − [platform sliding]·T2/M`, with `m_e = m` while the platform sticks and the reduced mass
//!   `m_e = mM/(m + M)` while it slides; `k = c`, `d = μ`, `P = 0` with the stops open,
//!   `k = c + c1`, `d = μ + μ1`, `P = c1·gap` with the front one engaged, and
//!   `k = c + c2`, `d = μ + μ2`, `P = −c2·gap2` with the rear one — an [`Oscillator`];
//! * body stuck: `u` frozen, `w = 0`;
//! * platform sliding: momentum `(m + M)·v2' + m·w' = T2` integrates to
//!   `v2 = v2₀ + a·τ − κ·(w − w0)`, `x2 = x2₀ + v2₀·τ + a·τ²/2 − κ·(u − u0 − w0·τ)` with
//!   `a = T2/(m + M)`, `κ = m/(m + M)`;
//! * platform stuck: `x2`, `v2 = 0` frozen.
//!
//! The guards follow: the platform's holding force while it sticks and the body slides is
//! `T2 = m·u''`; the body's holding force while it sticks is `Fs(u0) − F·sin θ + κ·T2`. Each
//! guard's curvature bound comes from the oscillator's derivative envelopes.

use std::cell::Cell;

use super::{Mode, Stop, TwoMass, DAMPING_LOSS, DIM, FRICTION_LOSS, U, V2, W, WORK, X2};
use vibrobot_hybrid::friction::Contact;
use vibrobot_hybrid::model::{ClosedForm, ClosedSegment, GuardBounds, HighBounds};
use vibrobot_hybrid::oscillator::{Equation, Oscillator, ORDERS};

/// One mode interval of the two-mass robot in closed form.
#[derive(Clone, Debug)]
pub struct Segment {
    t0: f64,
    x0: [f64; DIM],
    mode: Mode,
    osc: Oscillator,
    /// Platform acceleration from ground friction while sliding, `T2/(m + M)`.
    accel: f64,
    /// `m/(m + M)` while the platform slides (0 while it sticks).
    kappa: f64,
    /// Body holding force without the drive, `Fs(u0) + κ·T2` (body stuck).
    hold0: f64,
    /// Whether each of the stuck body's guards `b12 ∓ T12` stays positive for all time
    /// ([`body_guards_clear`]): such a lane is reported as a guard that never crosses.
    body_clear: [bool; 2],
    force: f64,
    omega: f64,
    m: f64,
    b12: f64,
    b2: f64,
    gap: f64,
    gap2: f64,
    /// Whether the model has a rear stop (its guard has a lane while the stops are open).
    rear: bool,
    damping: f64,
    /// Mass of the relative motion's equation (the drive's work is `m_e ×` the oscillator's
    /// forcing work per unit mass).
    m_e: f64,
    /// The last guard evaluation (its time NaN before the first): the root search ends within
    /// a few ulps of one, so the end state follows from it by a Taylor polynomial
    /// ([`Segment::near_last`]) and the drive's phase there by a small rotation
    /// ([`Segment::phase_near_last`]), instead of fresh evaluations.
    last: Cell<Last>,
    /// The mode's guards, lane by lane: the platform's (one or two), the body's (one or
    /// two), the stop's.
    ids: [usize; MAX_LANES],
    lanes: usize,
}

/// The most guards of a mode: both contacts stuck (two each) and both stops open.
const MAX_LANES: usize = 6;

/// The lanes of `mode`'s guards: the platform's from lane 0, the body's next, then the
/// stops': the front one's unless the rear holds the body, the rear one's where the model
/// has one and the front does not hold the body; `([ids], count)`.
fn lanes_of(mode: Mode, rear: bool) -> ([usize; MAX_LANES], usize) {
    use super::{G_BODY_SLIP, G_BODY_STICK, G_GROUND_SLIP, G_GROUND_STICK, G_REAR, G_SPRING};
    let mut ids = [0; MAX_LANES];
    let mut n = 0;
    let mut push = |id: usize| {
        ids[n] = id;
        n += 1;
    };
    match mode.ground {
        Contact::Stick => G_GROUND_STICK.into_iter().for_each(&mut push),
        _ => push(G_GROUND_SLIP),
    }
    match mode.body {
        Contact::Stick => G_BODY_STICK.into_iter().for_each(&mut push),
        _ => push(G_BODY_SLIP),
    }
    if mode.stop != Stop::Rear {
        push(G_SPRING);
    }
    if rear && mode.stop != Stop::Front {
        push(G_REAR);
    }
    (ids, n)
}

/// Time, derivatives `u^{(j)}` and drive phase `(sin θ, cos θ)` of a guard evaluation.
#[derive(Clone, Copy, Debug)]
struct Last {
    t: f64,
    d: [f64; ORDERS],
    sin: f64,
    cos: f64,
}

impl Last {
    /// Before the first evaluation.
    const NONE: Last = Last {
        t: f64::NAN,
        d: [0.0; ORDERS],
        sin: 0.0,
        cos: 1.0,
    };
}

impl Default for Segment {
    fn default() -> Self {
        Segment {
            t0: 0.0,
            x0: [0.0; DIM],
            mode: Mode {
                ground: Contact::Stick,
                body: Contact::Stick,
                stop: Stop::Open,
            },
            osc: Oscillator::default(),
            accel: 0.0,
            kappa: 0.0,
            hold0: 0.0,
            body_clear: [false; 2],
            force: 0.0,
            omega: 0.0,
            m: 0.0,
            b12: 0.0,
            b2: 0.0,
            gap: 0.0,
            gap2: 0.0,
            rear: false,
            damping: 0.0,
            m_e: 0.0,
            last: Cell::new(Last::NONE),
            ids: [0; MAX_LANES],
            lanes: 0,
        }
    }
}

impl TwoMass {
    /// Mass of the relative motion's equation: the reduced mass `mM/(m + M)` while the
    /// platform slides, `m` while it sticks.
    #[inline]
    fn relative_mass(&self, ground_slides: bool) -> f64 {
        if ground_slides {
            self.reduced_mass
        } else {
            self.p.m
        }
    }

    /// The sliding body's relative motion `u'' + (d/m_e)·u' + (k/m_e)·u = (F/m_e)·sin θ + …`
    /// (see the module doc), or `None` where it has no closed form.
    pub(super) fn relative_equation(&self, stop: Stop, ground_slides: bool) -> Option<Equation> {
        let p = &self.p;
        let (stiff, damping) = self.stiffness_damping(stop);
        let m_e = self.relative_mass(ground_slides);
        Equation::new(
            damping / (2.0 * m_e),
            (stiff / m_e).sqrt(),
            p.force / m_e,
            p.omega,
        )
    }
}

impl ClosedForm<DIM> for TwoMass {
    type Segment = Segment;

    fn closed_segment(&self, t0: f64, x0: &[f64; DIM], mode: Mode, seg: &mut Segment) -> bool {
        // A drive that changes in time is a chirp, a nonlinear characteristic or a friction
        // law beyond plain Coulomb has no closed form here.
        if self.ramp.is_some() || !self.linear {
            return false;
        }
        let p = &self.p;
        let (_, damping) = self.stiffness_damping(mode.stop);
        let ground_slides = mode.ground != Contact::Stick;
        let t2 = -self.b2 * mode.ground.sign();
        let t12 = -self.b12 * mode.body.sign();
        let m_e = self.relative_mass(ground_slides);
        let phase = self.phase(t0);
        match mode.body {
            Contact::Stick => seg.osc.set_frozen(x0[U], p.omega, phase, t0),
            _ => {
                let Some(eq) = &self.equations[mode.stop.index()][usize::from(ground_slides)]
                else {
                    return false;
                };
                let preload = match mode.stop {
                    Stop::Open => 0.0,
                    Stop::Front => p.c1 * self.gap,
                    Stop::Rear => -(p.c2 * self.gap2),
                };
                let b = (preload + t12) / m_e
                    - if ground_slides {
                        t2 * self.inv_big_m
                    } else {
                        0.0
                    };
                seg.osc.start(eq, phase, b, t0, x0[U], x0[W]);
            }
        }
        let kappa = if ground_slides { self.kappa } else { 0.0 };
        seg.t0 = t0;
        seg.x0 = *x0;
        seg.mode = mode;
        seg.accel = if ground_slides {
            t2 * self.inv_total
        } else {
            0.0
        };
        seg.kappa = kappa;
        seg.hold0 = self.spring_force(x0[U], 0.0, mode.stop) + kappa * t2;
        if mode.body == Contact::Stick {
            seg.body_clear = body_guards_clear(self.b12, seg.hold0, p.force);
        }
        seg.force = p.force;
        seg.omega = p.omega;
        seg.m = p.m;
        seg.b12 = self.b12;
        seg.b2 = self.b2;
        seg.gap = self.gap;
        seg.gap2 = self.gap2;
        seg.rear = self.rear;
        seg.damping = damping;
        seg.m_e = m_e;
        seg.last.set(Last::NONE);
        (seg.ids, seg.lanes) = lanes_of(mode, self.rear);
        true
    }

    /// Remembers the drive's phase at the end of `seg` where its last guard evaluation gives
    /// it ([`Segment::phase_near_last`]): the transition there and the next segment take it
    /// from the memo instead of computing it.
    #[inline]
    fn segment_ended(&self, seg: &Segment, t: f64) {
        if let Some((s, c)) = seg.phase_near_last(t) {
            self.remember_phase(t, s, c);
        }
    }
}

/// Whether the stuck body's guards `b12 − T12` and `b12 + T12`, `T12 = hold0 − F·sin θ`, are
/// positive for all time: each is a constant plus one tone (`hold0` is constant while the body
/// sticks: `u` frozen, `w = 0`, the ground's force constant), so its least value over every
/// phase is `b12 ∓ hold0 − |F|`. Where that is positive by more than the round-off of the
/// guard's evaluation, the guard's computed values are positive too and it cannot end the
/// segment. That round-off is below `8ε·(|b12| + |hold0| + |F|)`: three roundings of the
/// guard's terms, and `|sin θ|` within a few ulps of 1 (the drive's phase is kept on the unit
/// circle from segment to segment, [`TwoMass::remember_phase`]); the margin is eight times it.
/// This spares the root search from following a guard that comes close to zero once per
/// period (a drive just below the body's breakaway force): it would approach each near-touch
/// with short steps, certified but many.
fn body_guards_clear(b12: f64, hold0: f64, force: f64) -> [bool; 2] {
    let margin = 64.0 * f64::EPSILON * (b12.abs() + hold0.abs() + force.abs());
    [
        b12 - hold0 - force.abs() > margin,
        b12 + hold0 - force.abs() > margin,
    ]
}

impl Segment {
    /// Platform velocity and position at `τ` given `u`, `w` there.
    #[inline]
    fn platform(&self, tau: f64, u: f64, w: f64) -> (f64, f64) {
        let x0 = &self.x0;
        if self.mode.ground == Contact::Stick {
            return (x0[V2], x0[X2]);
        }
        let v2 = x0[V2] + self.accel * tau - self.kappa * (w - x0[W]);
        let x2 = x0[X2] + x0[V2] * tau + 0.5 * self.accel * tau * tau
            - self.kappa * (u - x0[U] - x0[W] * tau);
        (v2, x2)
    }

    /// `u` and `u'` at `t` from the last guard evaluation, where `t` is within `1e-4/rate` of
    /// it: its derivatives to the fifth order in a Taylor polynomial of degree 4 for each,
    /// whose remainders (`|u^{(5)}|, |u^{(6)}| ≤ A·rate^{5,6}`) are below `1e-22·A` and
    /// `1e-22·A·rate` for the amplitude sum `A` — far below round-off. `None` farther away.
    #[inline]
    fn near_last(&self, t: f64) -> Option<[f64; 2]> {
        let Last { t: tl, d, .. } = self.last.get();
        let h = t - tl;
        let (h2, h3, h4) = (0.5 * h, h * (1.0 / 3.0), 0.25 * h);
        let taylor =
            |j: usize| d[j] + h * (d[j + 1] + h2 * (d[j + 2] + h3 * (d[j + 3] + h4 * d[j + 4])));
        // False also for NaN (no evaluation yet).
        ((h * self.osc.rate()).abs() <= 1e-4).then(|| [taylor(0), taylor(1)])
    }

    /// The drive's phase `(sin θ, cos θ)` at `t` from the last guard evaluation, where the
    /// drive turns by at most 1e-4 rad in between: the rotation by `a = ω·(t − t_last)` with
    /// `sin a ≈ a − a³/6`, `cos a ≈ 1 − a²/2 + a⁴/24` (truncation below `|a|⁵/120 ≤ 1e-22`).
    /// `None` farther away (or before the first evaluation).
    #[inline]
    pub(super) fn phase_near_last(&self, t: f64) -> Option<(f64, f64)> {
        let Last {
            t: tl, sin, cos, ..
        } = self.last.get();
        let a = self.omega * (t - tl);
        // False also for NaN (no evaluation yet).
        (a.abs() <= 1e-4).then(|| {
            let a2 = a * a;
            let (sa, ca) = (
                a - a * a2 * (1.0 / 6.0),
                1.0 - a2 * (0.5 - a2 * (1.0 / 24.0)),
            );
            (sin * ca + cos * sa, cos * ca - sin * sa)
        })
    }

    /// `u` and `u'` at `t`: [`Segment::near_last`] or the closed form.
    #[inline]
    fn relative(&self, t: f64) -> [f64; 2] {
        self.near_last(t).unwrap_or_else(|| self.osc.motion(t))
    }

    /// Whether viscous damping acts on the relative motion (its loss `∫u'²` is a quadrature
    /// of the state).
    #[inline]
    fn viscous(&self) -> bool {
        self.damping > 0.0 && self.mode.body != Contact::Stick
    }
}

impl ClosedSegment<DIM> for Segment {
    fn state(&self, t: f64, out: &mut [f64; DIM]) {
        // Only u and u' (and ∫u'² where damped): no higher orders, no bounds.
        let ([u, w], square) = if self.viscous() {
            self.osc.motion_with_square(t)
        } else {
            (self.relative(t), 0.0)
        };
        let tau = t - self.t0;
        // The drive's work ∫Fe·w dt from the energy identity of the relative motion; without a
        // drive it is exactly zero, not the identity's round-off (up to 4e-9 J was measured).
        let work = if self.force == 0.0 {
            0.0
        } else {
            self.m_e * self.osc.forcing_work(u, w, square)
        };
        let (v2, x2) = self.platform(tau, u, w);
        let x0 = &self.x0;
        out[U] = u;
        out[W] = w;
        out[X2] = x2;
        out[V2] = v2;
        out[WORK] = x0[WORK] + work;
        // Friction is constant while sliding: loss = bound × distance slid.
        out[FRICTION_LOSS] = x0[FRICTION_LOSS]
            + self.b12 * self.mode.body.sign() * (u - x0[U])
            + self.b2 * self.mode.ground.sign() * (x2 - x0[X2]);
        out[DAMPING_LOSS] = x0[DAMPING_LOSS] + self.damping * square;
    }

    /// The motion of [`Segment::state`], bit for bit: where the relative motion is damped,
    /// `state` takes `u`, `u'` from the closed form (whose rotations `∫u'²` needs), so this
    /// does too rather than from the last evaluation.
    fn motion(&self, t: f64, out: &mut [f64; DIM]) {
        let [u, w] = if self.viscous() {
            self.osc.motion(t)
        } else {
            self.relative(t)
        };
        let (v2, x2) = self.platform(t - self.t0, u, w);
        *out = self.x0;
        out[U] = u;
        out[W] = w;
        out[X2] = x2;
        out[V2] = v2;
    }

    /// The guards are `u`, `u'`, `u''` and the platform's velocity (`u'` and a line) up to
    /// constants and scale, and the drive: their seventh and eighth derivatives are those of
    /// `u` of orders 7–10 ([`Oscillator::high_bounds`]) and `F·ω^{7,8}`.
    fn high_bounds(&self, out: &mut HighBounds) {
        let bounds = self.osc.high_bounds();
        let b = |j: usize| bounds[j - 7];
        let mut set = |k: usize, seventh: f64, eighth: f64| {
            out.seventh[k] = seventh;
            out.eighth[k] = eighth;
        };
        let body = match self.mode.ground {
            // T2 = m·u'' (zero while the body sticks too: u frozen).
            Contact::Stick => {
                let (m7, m8) = (self.m * b(9), self.m * b(10));
                set(0, m7, m8);
                set(1, m7, m8);
                2
            }
            _ => {
                set(0, self.kappa * b(8), self.kappa * b(9));
                1
            }
        };
        let spring = match self.mode.body {
            Contact::Stick => {
                let f7 = self.force * self.omega.powi(7);
                set(body, f7, f7 * self.omega);
                set(body + 1, f7, f7 * self.omega);
                body + 2
            }
            _ => {
                set(body, b(8), b(9));
                body + 1
            }
        };
        let stops = self.lanes - spring;
        for lane in spring..spring + stops {
            set(lane, b(7), b(8));
        }
    }

    fn guard_ids(&self) -> &[usize] {
        &self.ids[..self.lanes]
    }

    /// Sets the lanes of this mode's guards ([`lanes_of`]).
    #[inline]
    fn guards(&self, t: f64, out: &mut GuardBounds) {
        let s = self.osc.eval(t);
        self.last.set(Last {
            t,
            d: s.d,
            sin: s.sin,
            cos: s.cos,
        });
        let (d, env) = (&s.d, &s.bound);
        let body = match self.mode.ground {
            Contact::Stick => {
                let [lo, hi] = [0, 1];
                if self.mode.body == Contact::Stick {
                    // Only internal forces act: no holding force needed.
                    out.set(lo, self.b2, 0.0, 0.0, 0.0, 0.0);
                    out.set(hi, self.b2, 0.0, 0.0, 0.0, 0.0);
                } else {
                    // T2 = m·u''.
                    let m = self.m;
                    let (t2, dt2, ddt2) = (m * d[2], m * d[3], m * d[4]);
                    let (c2, c3) = (m * env[4], m * env[5]);
                    out.set(lo, self.b2 - t2, -dt2, -ddt2, c2, c3);
                    out.set(hi, self.b2 + t2, dt2, ddt2, c2, c3);
                    out.set_d3(lo, -m * d[5]);
                    out.set_d3(hi, m * d[5]);
                }
                2
            }
            g => {
                let sg = g.sign();
                let (v2, _) = self.platform(t - self.t0, d[0], d[1]);
                out.set(
                    0,
                    sg * v2,
                    sg * (self.accel - self.kappa * d[2]),
                    -sg * self.kappa * d[3],
                    self.kappa * env[3],
                    self.kappa * env[4],
                );
                out.set_d3(0, -sg * self.kappa * d[4]);
                1
            }
        };
        let spring = match self.mode.body {
            Contact::Stick => {
                let (f, w) = (self.force, self.omega);
                let t12 = self.hold0 - f * s.sin;
                let dt12 = -f * w * s.cos;
                let ddt12 = f * w * w * s.sin;
                let (c12, c3) = (f * w * w, f * w * w * w);
                let d3t12 = f * w * w * w * s.cos;
                // `b12 ∓ T12` in lanes `body`, `body + 1`; a guard positive for all time is
                // one that never crosses (no root ahead, no rate, no curvature).
                for (lane, sign, clear) in [
                    (body, -1.0, self.body_clear[0]),
                    (body + 1, 1.0, self.body_clear[1]),
                ] {
                    if clear {
                        out.set(lane, f64::INFINITY, 0.0, 0.0, 0.0, 0.0);
                        out.set_d3(lane, 0.0);
                    } else {
                        out.set(
                            lane,
                            self.b12 + sign * t12,
                            sign * dt12,
                            sign * ddt12,
                            c12,
                            c3,
                        );
                        out.set_d3(lane, sign * d3t12);
                    }
                }
                body + 2
            }
            b => {
                let sb = b.sign();
                out.set(body, sb * d[1], sb * d[2], sb * d[3], env[3], env[4]);
                out.set_d3(body, sb * d[4]);
                body + 1
            }
        };
        // The stops' lanes ([`lanes_of`]): `±(u − threshold)`, whose derivatives are `u`'s.
        let mut stop_lane = |lane: usize, sign: f64, threshold: f64| {
            out.set(
                lane,
                sign * (d[0] - threshold),
                sign * d[1],
                sign * d[2],
                env[2],
                env[3],
            );
            out.set_d3(lane, sign * d[3]);
        };
        match self.mode.stop {
            Stop::Open => {
                stop_lane(spring, -1.0, self.gap);
                if self.rear {
                    stop_lane(spring + 1, 1.0, -self.gap2);
                }
            }
            Stop::Front => stop_lane(spring, 1.0, self.gap),
            Stop::Rear => stop_lane(spring, -1.0, -self.gap2),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::Mechanics;
    use super::*;
    use vibrobot_hybrid::model::{Guards, HighBounds, HybridModel};

    /// With the spring preloaded, `hold0 = c·u0 = 0.2 N`, and `F = 0.3 N`, the stuck body's
    /// guard `b12 + T12` never falls below `b12 + 0.2 − 0.3 = 0.317 N` and is reported clear;
    /// `b12 − T12` reaches `b12 − 0.2 − 0.3 < 0` and is evaluated as the model's guard is.
    #[test]
    fn a_clear_lane_hides_only_a_guard_that_stays_positive() {
        use super::super::G_BODY_STICK;
        let model = TwoMass::new(&Mechanics {
            force: 0.3,
            ..Mechanics::default()
        });
        let mode = Mode {
            ground: Contact::Stick,
            body: Contact::Stick,
            stop: Stop::Open,
        };
        let x0 = [0.002, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let mut seg = Segment::default();
        assert!(model.closed_segment(0.0, &x0, mode, &mut seg));
        let lane = |id: usize| seg.guard_ids().iter().position(|&k| k == id).unwrap();
        let [lo, hi] = G_BODY_STICK.map(lane);
        let period = 2.0 * std::f64::consts::PI / model.p.omega;
        let mut least_hi = f64::INFINITY;
        for i in 0..=1000 {
            let t = period * i as f64 / 1000.0;
            let (mut gb, mut g) = (GuardBounds::default(), Guards::default());
            seg.guards(t, &mut gb);
            let (mut x, mut dx) = ([0.0; DIM], [0.0; DIM]);
            seg.state(t, &mut x);
            model.rhs(t, &x, mode, &mut dx);
            model.guards(t, &x, &dx, mode, &mut g);
            assert_eq!(gb.g[hi], f64::INFINITY);
            assert!((gb.g[lo] - g.g[G_BODY_STICK[0]]).abs() < 1e-15, "{t}");
            least_hi = least_hi.min(g.g[G_BODY_STICK[1]]);
        }
        let b12 = model.b12;
        assert!((least_hi - (b12 + 0.2 - 0.3)).abs() < 1e-6, "{least_hi}");
    }

    /// A stuck body's guard is clear for all time only where its least value `b12 ∓ hold0 −
    /// |F|` is positive by more than round-off: not at the bound itself.
    #[test]
    fn stuck_body_guards_are_clear_only_with_a_margin() {
        let b12 = 0.416925;
        assert_eq!(body_guards_clear(b12, 0.0, b12), [false, false]);
        assert_eq!(
            body_guards_clear(b12, 0.0, b12 * (1.0 + 1e-15)),
            [false, false]
        );
        assert_eq!(
            body_guards_clear(b12, 0.0, b12 * (1.0 - 1e-12)),
            [true, true]
        );
        assert_eq!(body_guards_clear(b12, 0.0, -0.3), [true, true]);
        // A preload from the spring shifts the two guards apart: b12 − 0.2 − 0.3 < 0 < b12 + 0.2 − 0.3.
        assert_eq!(body_guards_clear(b12, 0.2, 0.3), [false, true]);
        assert_eq!(body_guards_clear(b12, -0.2, 0.3), [true, false]);
    }

    /// The closed form must solve the same ODE and produce the same guards as the numeric model.
    #[test]
    fn end_state_from_the_last_evaluation_equals_the_closed_form() {
        // Engaged and open, platform stuck and sliding, undamped and damped: u, u' from the
        // Taylor polynomial around the last guard evaluation against the closed form, at
        // offsets up to the 1e-4/rate reach, and none beyond it.
        for (mu, mu1) in [(0.0, 0.0), (0.3, 0.1)] {
            let model = TwoMass::new(&Mechanics {
                mu,
                mu1,
                ..Mechanics::default()
            });
            for ground in [Contact::Stick, Contact::SlipPos] {
                for stop in [Stop::Open, Stop::Front, Stop::Rear] {
                    let mode = Mode {
                        ground,
                        body: Contact::SlipNeg,
                        stop,
                    };
                    let x0 = [
                        0.03,
                        -0.4,
                        0.0,
                        if ground == Contact::Stick { 0.0 } else { 0.2 },
                        0.0,
                        0.0,
                        0.0,
                    ];
                    let mut seg = Segment::default();
                    assert!(model.closed_segment(0.1, &x0, mode, &mut seg));
                    assert!(seg.near_last(0.1).is_none(), "{mode}: no evaluation yet");
                    let t = 0.13;
                    seg.guards(t, &mut GuardBounds::default());
                    let reach = 1e-4 / seg.osc.rate();
                    for h in [0.0, 1e-12, -3e-9, 0.5 * reach, reach] {
                        let [u, w] = seg.near_last(t + h).expect("within reach");
                        let [u0, w0] = seg.osc.motion(t + h);
                        assert!((u - u0).abs() < 1e-15, "{mode}, h = {h}: u {u} vs {u0}");
                        assert!(
                            (w - w0).abs() < 1e-14 * (1.0 + w0.abs()),
                            "{mode}, h = {h}: w {w} vs {w0}"
                        );
                    }
                    assert!(seg.near_last(t + 2.0 * reach).is_none());
                }
            }
        }
    }

    #[test]
    fn closed_form_agrees_with_the_vector_field_and_guards() {
        // The paper's robot (front stop only) and a two-sided one with a softer, damped rear
        // stop: every mode of each.
        let paper = Mechanics {
            mu: 0.3,
            mu1: 0.1,
            ..Mechanics::default()
        };
        let two_sided = Mechanics {
            c2: 2000.0,
            mu2: 0.2,
            ..paper
        };
        for (p, stops) in [
            (paper, &[Stop::Open, Stop::Front][..]),
            (two_sided, &[Stop::Open, Stop::Front, Stop::Rear][..]),
        ] {
            closed_form_agrees_in_every_mode(&p, stops);
        }
    }

    fn closed_form_agrees_in_every_mode(p: &Mechanics, stops: &[Stop]) {
        let model = TwoMass::new(p);
        let grounds = [Contact::Stick, Contact::SlipPos, Contact::SlipNeg];
        let bodies = grounds;
        for ground in grounds {
            for body in bodies {
                for &stop in stops {
                    let mode = Mode { ground, body, stop };
                    let mut x0 = [0.02, 0.4, 0.1, -0.3, 1.0, 2.0, 3.0];
                    if body == Contact::Stick {
                        x0[W] = 0.0;
                    }
                    if ground == Contact::Stick {
                        x0[V2] = 0.0;
                    }
                    let t0 = 0.25;
                    let mut seg = Segment::default();
                    assert!(model.closed_segment(t0, &x0, mode, &mut seg), "linear mode");
                    let mut xs = [0.0; DIM];
                    seg.state(t0, &mut xs);
                    for i in 0..DIM {
                        assert!((xs[i] - x0[i]).abs() < 1e-13, "{mode}: component {i} at t0");
                    }
                    // Derivative of the closed form (central difference) against rhs().
                    let h = 1e-6;
                    for t in [t0 + 0.001, t0 + 0.01, t0 + 0.03] {
                        let (mut xp, mut xm, mut xc) = ([0.0; DIM], [0.0; DIM], [0.0; DIM]);
                        seg.state(t + h, &mut xp);
                        seg.state(t - h, &mut xm);
                        seg.state(t, &mut xc);
                        let mut dx = [0.0; DIM];
                        model.rhs(t, &xc, mode, &mut dx);
                        for i in 0..DIM {
                            let fd = (xp[i] - xm[i]) / (2.0 * h);
                            assert!(
                                (fd - dx[i]).abs() < 1e-6 * (1.0 + dx[i].abs()),
                                "{mode}: d/dt component {i}: {fd} vs {}",
                                dx[i]
                            );
                        }
                        let mut gb = GuardBounds::default();
                        seg.guards(t, &mut gb);
                        let mut g = Guards::default();
                        model.guards(t, &xc, &dx, mode, &mut g);

                        // Lane i holds guard ids[i]; every other guard of the model is off.
                        let ids = seg.guard_ids();
                        for k in (0..g.len).filter(|k| !ids.contains(k)) {
                            assert!(g.g[k].is_infinite(), "{mode}: guard {k} is off");
                        }
                        let mut high = HighBounds::default();
                        seg.high_bounds(&mut high);
                        for (i, &k) in ids.iter().enumerate() {
                            let (a, b) = (gb.g[i], g.g[k]);
                            if a == f64::INFINITY {
                                // A lane reported clear for the whole segment.
                                assert!(b > 0.0, "{mode}: guard {k} reported clear: {b}");
                                continue;
                            }
                            {
                                assert!(
                                    (a - b).abs() < 1e-9 * (1.0 + b.abs()),
                                    "{mode}: guard {k}: {a} vs {b}"
                                );
                                let (da, db) = (gb.dg[i], g.dg[k]);
                                assert!(
                                    (da - db).abs() < 1e-8 * (1.0 + db.abs()),
                                    "{mode}: rate {k}: {da} vs {db}"
                                );
                                // Second derivative against a central difference of the rate,
                                // and within the curvature bound.
                                let (mut gp, mut gm) =
                                    (GuardBounds::default(), GuardBounds::default());
                                seg.guards(t + h, &mut gp);
                                seg.guards(t - h, &mut gm);
                                let fd = (gp.dg[i] - gm.dg[i]) / (2.0 * h);
                                let dd = gb.ddg[i];
                                assert!(
                                    (fd - dd).abs() < 1e-5 * (1.0 + dd.abs()),
                                    "{mode}: second derivative {k}: {fd} vs {dd}"
                                );
                                assert!(
                                    dd.abs() <= gb.curvature[i] * (1.0 + 1e-12),
                                    "{mode}: bound {k}"
                                );
                                // Third derivative within its bound.
                                let d3 = (gp.ddg[i] - gm.ddg[i]) / (2.0 * h);
                                assert!(
                                    d3.abs() <= gb.third[i] * (1.0 + 1e-6) + 1e-6,
                                    "{mode}: third-derivative bound {k}: {d3} vs {}",
                                    gb.third[i]
                                );
                                // And the third derivative itself, where given.
                                let given = gb.d3g[i];
                                assert!(
                                    (d3 - given).abs() < 1e-5 * (1.0 + given.abs()),
                                    "{mode}: third derivative {k}: {d3} vs {given}"
                                );
                                // The seventh derivative, a fourth difference of g''', within
                                // its bound (the difference's error is O(h²) of the eighth).
                                let h4 = 2e-3;
                                let d3_at = |s: f64| {
                                    let mut gs = GuardBounds::default();
                                    seg.guards(s, &mut gs);
                                    gs.d3g[i]
                                };
                                let d7 = (d3_at(t + 2.0 * h4) - 4.0 * d3_at(t + h4)
                                    + 6.0 * d3_at(t)
                                    - 4.0 * d3_at(t - h4)
                                    + d3_at(t - 2.0 * h4))
                                    / h4.powi(4);
                                assert!(
                                    d7.abs() <= high.seventh[i] * 1.01 + 1e-3,
                                    "{mode}: seventh-derivative bound {k}: {d7} vs {}",
                                    high.seventh[i]
                                );
                                assert!(
                                    high.eighth[i] >= 0.0 && high.eighth[i].is_finite(),
                                    "{mode}: eighth-derivative bound {k}"
                                );
                            }
                        }
                    }
                }
            }
        }
    }
}
