//! Properties of every robot of the library over its whole parameter box, checked on
//! parameter points drawn from a fixed seed (the same points on every run, on every machine).
//!
//! Each robot has a *box*: a range for each of its parameters, chosen below (each range says
//! why), inside the parameter's domain and physically meaningful. A case is one point of the
//! box. The properties, each a test of its own per robot (`paper::...`, `two_sided::...`):
//!
//! * `runs_end_ok_or_with_a_typed_error` — no run panics: `event`, `adaptive` and (where it
//!   applies) a coarse `timestep` run end with a [`Summary`] or a typed [`SimError`], a run
//!   error saying where (a time within the run, a mode). A point that [`Params::validate`]
//!   refuses is skipped and counted; at least 80 % of the points must be accepted. A point
//!   that `validate` accepts is never refused by the run itself.
//! * `outputs_are_finite` — no NaN or infinity in any field of a run's [`Summary`], on any
//!   method (a non-finite state must end the run with [`RunError::NonFinite`] instead).
//! * `energy_balance_closes` — the relative energy residual of the event-driven methods is at
//!   most [`ENERGY_BOUND`] = 1e-6 (the bound of the issue, `tests/robots.rs`), and of the
//!   closed form (the linear two-mass robots) at most [`CLOSED_FORM_ENERGY_BOUND`] = 1e-9.
//! * `event_agrees_with_adaptive` — the run of `event` (closed-form segments where the robot
//!   has them, DOP853 at rtol 1e-10 elsewhere) against `adaptive` at rtol 1e-12, within
//!   `1e-9 m + 1e-7·L` (`L` the run's size); beyond it, only where the difference shrinks with
//!   the tolerance (numeric segments) or the run is shown to be ill conditioned
//!   ([`agreement`] says how), each counted.
//! * `timestep_converges` — on a few points per robot that supports time-stepping, the
//!   error of Moreau–Jean against the event-driven run at `dt`, `dt/2`, `dt/4` (the largest
//!   difference of the positions over 64 instants) shrinks: the finest is closer than the
//!   coarsest ([`converges`]). For `jumping`, which has none, that the method is refused.
//!
//! One known defect, pinned by an ignored test of `tests/adversarial.rs`, is counted where it
//! shows instead of failing a property: `jumping` runs with a lift-off decided at rest
//! (energy residual, disagreement). Time-stepping runs at steps of `t_end/1000`, or half the
//! robot's longest stable step where that is shorter (a longer one is refused). Energy residuals above the bound on numeric segments that close
//! at rtol 1e-12 are counted as the tolerance's ([`tolerance_limited_residual`]).
//!
//! Each test prints its tally (cases tried, refused, typed run errors by kind, worst
//! residual, worst disagreement, tolerance-limited and ill-conditioned cases, convergence
//! ratios); `-- --nocapture` shows it. The CI tests take [`CI_CASES`] points per robot and
//! property ([`CI_CONVERGENCE_CASES`] for convergence); each robot's ignored `long` test
//! checks every property on [`LONG_CASES`] points (convergence on a twentieth), the CI
//! points being its first ones:
//!
//! ```text
//! cargo test -p vibrobot-core --test properties -- --ignored --nocapture
//! cargo test -p vibrobot-core --test properties -- --ignored --nocapture paper::long
//! ```
//!
//! `VIBROBOT_PROPERTY_CASES=N` changes the count of the long tests (the points are the first
//! `N` of the same sequence).

mod common;

use std::cell::RefCell;
use std::panic::{catch_unwind, AssertUnwindSafe};

use common::{adaptive, timestep};
use proptest::collection::vec;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};
use vibrobot_core::hybrid::error::RunError;
use vibrobot_core::hybrid::observe::{Event, Flow, Observer};
use vibrobot_core::robot::StartRole;
use vibrobot_core::robots::jumping as jumping_model;
use vibrobot_core::robots::two_mass::Mechanics;
use vibrobot_core::run::RunRequest;
use vibrobot_core::{simulate, ParamError, Params, RunOptions, SimError, Summary};

/// The seed of every test's points (32 bytes, ChaCha).
const SEED: [u8; 32] = *b"vibrobot reliability properties!";

/// Points per robot and property in CI.
const CI_CASES: u32 = 200;
/// Points per robot of the timestep convergence property in CI (each costs three
/// time-stepping runs).
const CI_CONVERGENCE_CASES: u32 = 10;
/// Points per robot of the long (ignored) tests, which check every property on each.
const LONG_CASES: u32 = 5_000;

/// The least share of the points of a box that `validate` must accept.
const MIN_ACCEPTED: f64 = 0.8;

/// Bound on `|energy_residual|` of an event-driven run (`event` or `adaptive`): the
/// integration tolerance's effect on the balance, 1e-6 of the energy put in (the bound of
/// the issue, used by `tests/robots.rs` and `tests/nonlinear.rs`).
const ENERGY_BOUND: f64 = 1e-6;
/// Bound on `|energy_residual|` of a run made of closed-form segments only (the linear
/// two-mass robots with `event`): round-off, far below the integration tolerance
/// (`tests/core.rs` holds the base cases to 1e-12).
const CLOSED_FORM_ENERGY_BOUND: f64 = 1e-9;

/// Tolerance of [`agreement`]: `ATOL + RTOL · L`, `L` the run's size ([`size`]).
const AGREE_ATOL: f64 = 1e-9;
/// See [`AGREE_ATOL`]. The closed form is exact to round-off and DOP853 at rtol 1e-12 is
/// within about 1e-11 of `L` per unit of amplification; `event` on numeric segments runs at
/// rtol 1e-10. 1e-7 leaves a factor of 1000 above rtol 1e-10 for the error's growth over a
/// well-conditioned run of a few seconds.
const AGREE_RTOL: f64 = 1e-7;
/// The perturbation of the ill-conditioning test: the drive's phase by this many radians and
/// the start's relative position by this fraction of the run's size.
const PERTURBATION: f64 = 1e-9;

// ---------------------------------------------------------------- drawing points

/// The unit numbers of one point, consumed one by one by a box.
struct Draw<'a> {
    u: &'a [f64],
    next: usize,
}

impl Draw<'_> {
    fn unit(&mut self) -> f64 {
        let u = self.u[self.next];
        self.next += 1;
        u
    }
    /// Uniform in `[a, b]`.
    fn lin(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.unit()
    }
    /// Log-uniform in `[a, b]` (`0 < a < b`): a range of several decades.
    fn log(&mut self, a: f64, b: f64) -> f64 {
        (a.ln() + (b.ln() - a.ln()) * self.unit()).exp()
    }
    /// Whether an event of probability `p` happens.
    fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
    /// 0 with probability `p` (the limiting case of a non-negative parameter), else `then`.
    fn zero_or(&mut self, p: f64, then: impl FnOnce(&mut Self) -> f64) -> f64 {
        if self.chance(p) {
            0.0
        } else {
            then(self)
        }
    }
    /// One of `0..n`.
    fn pick(&mut self, n: usize) -> usize {
        ((self.unit() * n as f64) as usize).min(n - 1)
    }
}

/// Unit numbers a box may consume per point.
const DRAWS: usize = 48;

/// Standard gravity, m/s². Gravity enters every robot only through the friction bounds
/// `f·m·g` and the weight, which the friction coefficients' ranges already span.
const G: f64 = 9.81;

/// Set `key` (inside its domain by construction of the box).
fn set(p: &mut Params, key: &str, v: f64) {
    p.set(key, v)
        .unwrap_or_else(|e| panic!("the box drew {key} = {v}: {e}"));
}

/// A robot's box: its name and how a point's unit numbers become its parameters.
struct RobotBox {
    name: &'static str,
    draw: fn(&mut Draw) -> Params,
    /// Whether time-stepping applies to the robot.
    steps: bool,
    /// The fastest natural rate of its motion, rad/s or 1/s (sets the time step of the
    /// convergence property).
    fastest: fn(&Params) -> f64,
}

/// The keys the two-mass robots share (`paper`'s table), drawn for `p`; returns the
/// engagement threshold of the front stop and the reduced mass.
///
/// * `m`, `M`: 0.05–10 kg each, log-uniform: from a bench model to a heavy platform, mass
///   ratios up to 200 either way.
/// * `c`: 1–1e4 N/m log-uniform; `c1 = c·k` with `k` log-uniform in 1e-2–1e3 (stiffness ratios
///   up to 1e3), or 0 (no stop) in 10 % of the points.
/// * `mu`, `mu1`: damping ratios ζ = mu/(2√(k·μ)) uniform in 0–0.5 (0 in 30 % of the points):
///   from undamped to well damped, never overdamped by an order of magnitude.
/// * `delta`: 5 mm–0.2 m log-uniform; `ratio`: 0.1–1.
/// * `f1`, `f2`: 0–0.5 (0 in 10 % of the points each): frictionless to rubber on steel.
/// * `F`: 0–5 times `F* = f1·(M + m)·g + f2·m·g + c·gap` (both breakaway forces and the spring's
///   force at the stop: below `F*` the platform may never move, well above it the body
///   strikes the stop every period); 0 in 5 % of the points.
/// * `omega`: 0.3–3 times the relative motion's natural frequency √(c/μ), log-uniform:
///   below, through and above resonance.
/// * `xi`: 0–2π.
/// * the start: `x2_0` in ±1 m, the body's offset `x1_0 − x2_0` in ±1.5 gap (a start past
///   the stop included), at rest in half the points, else `v1_0`, `v2_0` in ±0.5 m/s.
/// * `t_end`: 0.5–3 s (a few to hundreds of periods, each run a few milliseconds).
fn draw_paper_keys(p: &mut Params, d: &mut Draw, force_is_voltage: bool) -> (f64, f64) {
    let m = d.log(0.05, 10.0);
    let big_m = d.log(0.05, 10.0);
    let c = d.log(1.0, 1e4);
    let c1 = if force_is_voltage {
        // The stop that keeps the armature off the magnet: 10–1e3 times the spring (the
        // default is 300 times).
        c * d.log(10.0, 1e3)
    } else {
        d.zero_or(0.1, |d| c * d.log(1e-2, 1e3))
    };
    let reduced = m * big_m / (m + big_m);
    let zeta =
        |d: &mut Draw, k: f64| d.zero_or(0.3, |d| 2.0 * d.lin(0.0, 0.5) * (k * reduced).sqrt());
    let mu = zeta(d, c);
    let mu1 = zeta(d, c + c1);
    let delta = d.log(0.005, 0.2);
    let ratio = d.lin(0.1, 1.0);
    let gap = ratio * delta;
    let f1 = d.zero_or(0.1, |d| d.lin(0.0, 0.5));
    let f2 = d.zero_or(0.1, |d| d.lin(0.0, 0.5));
    let force_scale = f1 * (big_m + m) * G + f2 * m * G + c * gap;
    let force = if force_is_voltage {
        // Set with the coil's resistance ([`draw_electromagnetic`]).
        0.0
    } else {
        d.zero_or(0.05, |d| d.lin(0.0, 5.0) * force_scale)
    };
    let omega = (c / reduced).sqrt() * d.log(0.3, 3.0);
    for (k, v) in [
        ("m", m),
        ("M", big_m),
        ("c", c),
        ("c1", c1),
        ("mu", mu),
        ("mu1", mu1),
        ("delta", delta),
        ("ratio", ratio),
        ("F", force),
        ("omega", omega),
        ("xi", d.lin(0.0, std::f64::consts::TAU)),
        ("f1", f1),
        ("f2", f2),
        ("g", G),
    ] {
        set(p, k, v);
    }
    (gap, reduced)
}

/// The start and the run's length of a two-mass robot (see [`draw_paper_keys`]); the body's
/// offset from `-rear` to `front` times 1.5.
fn draw_pair_start(p: &mut Params, d: &mut Draw, front: f64, rear: f64) {
    let x2 = d.lin(-1.0, 1.0);
    let offset = d.lin(-1.5 * rear, 1.5 * front);
    let moving = d.chance(0.5);
    let (v1, v2) = (d.lin(-0.5, 0.5), d.lin(-0.5, 0.5));
    set(p, "x1_0", x2 + offset);
    set(p, "x2_0", x2);
    set(p, "v1_0", if moving { v1 } else { 0.0 });
    set(p, "v2_0", if moving { v2 } else { 0.0 });
    set(p, "t_end", d.lin(0.5, 3.0));
}

/// The rear stop of `two-sided` and `nonlinear`: `delta2` 5 mm–0.2 m, `ratio2` 0.1–1, `c2 = c·k`
/// (`k` as for `c1`; 0 with probability `off`), `mu2` a damping ratio 0–0.5. Returns its
/// threshold.
fn draw_rear(p: &mut Params, d: &mut Draw, reduced: f64, off: f64) -> f64 {
    let c = p.get("c").unwrap();
    let delta2 = d.log(0.005, 0.2);
    let ratio2 = d.lin(0.1, 1.0);
    let c2 = d.zero_or(off, |d| c * d.log(1e-2, 1e3));
    let mu2 = d.zero_or(0.3, |d| 2.0 * d.lin(0.0, 0.5) * ((c + c2) * reduced).sqrt());
    for (k, v) in [
        ("delta2", delta2),
        ("ratio2", ratio2),
        ("c2", c2),
        ("mu2", mu2),
    ] {
        set(p, k, v);
    }
    delta2 * ratio2
}

fn draw_paper(d: &mut Draw) -> Params {
    let mut p = Params::of("paper").unwrap();
    let (gap, _) = draw_paper_keys(&mut p, d, false);
    draw_pair_start(&mut p, d, gap, gap);
    p
}

fn draw_two_sided(d: &mut Draw) -> Params {
    let mut p = Params::of("two-sided").unwrap();
    let (gap, reduced) = draw_paper_keys(&mut p, d, false);
    let gap2 = draw_rear(&mut p, d, reduced, 0.1);
    draw_pair_start(&mut p, d, gap, gap2);
    p
}

/// `nonlinear`: `two-sided`'s keys (the rear stop off in half the points, as by default) and
///
/// * `c3`: the cubic term's force at the gap 0.01–10 times the linear one's
///   (`c3 = k·c/gap²`), 0 in 30 % of the points;
/// * `kh1`, `kh2`: Hertz contacts whose force at a penetration of a tenth of the gap is
///   0.01–1e3 times `c` times it (`kh = k·c/√(gap/10)`), 0 in half the points each;
/// * `alpha`: Hunt–Crossley damping 0–0.5 s/m (measured coefficients of restitution 0.5–1 at
///   impact speeds up to a few m/s), 0 in half the points;
/// * `f1s`, `f2s`: 1–2 times the kinetic coefficients, or 0 (equal to them) in half the points;
/// * `aniso1`, `aniso2`: 0.5–2 log-uniform, 1 in 30 % of the points.
fn draw_nonlinear(d: &mut Draw) -> Params {
    let mut p = Params::of("nonlinear").unwrap();
    let (gap, reduced) = draw_paper_keys(&mut p, d, false);
    let gap2 = draw_rear(&mut p, d, reduced, 0.5);
    let c = p.get("c").unwrap();
    let c3 = d.zero_or(0.3, |d| d.log(0.01, 10.0) * c / (gap * gap));
    let kh = |d: &mut Draw, gap: f64| d.zero_or(0.5, |d| d.log(0.01, 1e3) * c / (0.1 * gap).sqrt());
    let kh1 = kh(d, gap);
    let kh2 = kh(d, gap2);
    let alpha = d.zero_or(0.5, |d| d.lin(0.0, 0.5));
    let f1s = d.zero_or(0.5, |d| d.lin(1.0, 2.0)) * p.get("f1").unwrap();
    let f2s = d.zero_or(0.5, |d| d.lin(1.0, 2.0)) * p.get("f2").unwrap();
    let aniso = |d: &mut Draw| if d.chance(0.3) { 1.0 } else { d.log(0.5, 2.0) };
    let (aniso1, aniso2) = (aniso(d), aniso(d));
    for (k, v) in [
        ("c3", c3),
        ("kh1", kh1),
        ("kh2", kh2),
        ("alpha", alpha),
        ("f1s", f1s),
        ("f2s", f2s),
        ("aniso1", aniso1),
        ("aniso2", aniso2),
    ] {
        set(&mut p, k, v);
    }
    draw_pair_start(&mut p, d, gap, gap2);
    p
}

/// The two-body robots' shared keys: `m1`, `m2` 0.05–10 kg log-uniform, `c` 1–1e4 N/m
/// log-uniform, `mu` a damping ratio 0–0.5, the four friction coefficients 0–0.5 (0 in 10 % of
/// the points each), `omega` 0.3–3 times √(c/μ), `xi` 0–2π; the start: `x2_0` in ±1 m, the
/// spring's stretch `x1_0 − x2_0` in ±1 cm, at rest in half the points, else velocities in
/// ±0.5 m/s; `t_end` 0.5–3 s. Returns `(m1, m2, omega, largest friction force)`.
fn draw_two_body(p: &mut Params, d: &mut Draw) -> (f64, f64, f64, f64) {
    let m1 = d.log(0.05, 10.0);
    let m2 = d.log(0.05, 10.0);
    let c = d.log(1.0, 1e4);
    let reduced = m1 * m2 / (m1 + m2);
    let mu = d.zero_or(0.3, |d| 2.0 * d.lin(0.0, 0.5) * (c * reduced).sqrt());
    let omega = (c / reduced).sqrt() * d.log(0.3, 3.0);
    let mut f = [0.0; 4];
    for v in &mut f {
        *v = d.zero_or(0.1, |d| d.lin(0.0, 0.5));
    }
    for (k, v) in [
        ("m1", m1),
        ("m2", m2),
        ("c", c),
        ("mu", mu),
        ("omega", omega),
        ("xi", d.lin(0.0, std::f64::consts::TAU)),
        ("ff1", f[0]),
        ("fb1", f[1]),
        ("ff2", f[2]),
        ("fb2", f[3]),
        ("g", G),
    ] {
        set(p, k, v);
    }
    let x2 = d.lin(-1.0, 1.0);
    let stretch = d.lin(-0.01, 0.01);
    let moving = d.chance(0.5);
    let (v1, v2) = (d.lin(-0.5, 0.5), d.lin(-0.5, 0.5));
    set(p, "x1_0", x2 + stretch);
    set(p, "x2_0", x2);
    set(p, "v1_0", if moving { v1 } else { 0.0 });
    set(p, "v2_0", if moving { v2 } else { 0.0 });
    set(p, "t_end", d.lin(0.5, 3.0));
    let friction = (f[0].max(f[1]) * m1 + f[2].max(f[3]) * m2) * G;
    (m1, m2, omega, friction)
}

/// `anisotropic`: the two-body keys and `F` 0–5 times the largest friction force of the pair
/// (at least 0.1 N: frictionless pairs are driven too), 0 in 5 % of the points.
fn draw_anisotropic(d: &mut Draw) -> Params {
    let mut p = Params::of("anisotropic").unwrap();
    let (_, _, _, friction) = draw_two_body(&mut p, d);
    let force = d.zero_or(0.05, |d| d.lin(0.0, 5.0) * friction.max(0.1));
    set(&mut p, "F", force);
    p
}

/// `rotors`: the two-body keys and each rotor's radius 5 mm–0.1 m log-uniform with its
/// unbalanced mass set so that the centrifugal force is 0–1.2 times its body's weight
/// (capped at half the body's mass): up to 1 it only unloads the contact; above it the body
/// lifts off, which ends the run with a typed error (`RunError::Outside`). `n2` −3–3 (turning
/// either way, at any speed ratio), `phi2` 0–2π.
fn draw_rotors(d: &mut Draw) -> Params {
    let mut p = Params::of("rotors").unwrap();
    let (m1, m2, omega, _) = draw_two_body(&mut p, d);
    let n2 = d.lin(-3.0, 3.0);
    for (k, mass, speed) in [("1", m1, omega), ("2", m2, omega * n2.abs().max(1e-3))] {
        let r = d.log(0.005, 0.1);
        let me = (d.lin(0.0, 1.2) * mass * G / (r * speed * speed)).min(0.5 * mass);
        set(&mut p, &format!("me{k}"), me);
        set(&mut p, &format!("r{k}"), r);
    }
    set(&mut p, "n2", n2);
    set(&mut p, "phi2", d.lin(0.0, std::f64::consts::TAU));
    p
}

/// `jumping`:
///
/// * `mass` 0.05–10 kg log-uniform; `leg` 1–10 cm log-uniform; `phi` 0.4–2.7 rad (leaning
///   forwards or backwards, from 23° to 155°);
/// * `c` such that the weight compresses the legs by 1/200 to 1/2 of their length (softer
///   legs collapse: `check` refuses them);
/// * `phi1` −π–π; `F` 0–3 times the weight; `omega` 0.3–3 times √(c/m); `xi` 0–2π;
/// * `ff`, `fb` 0–0.5 (0 in 10 % of the points): steep friction with shallow legs locks the
///   feet, which `check` refuses (counted);
/// * the start: `y_0` from half the rest compression below the rest height to twice it above
///   (a drop onto the legs), `x2_0` in ±1 m, `v2_0` in ±0.5 m/s, `vy_0` in ±0.2 m/s;
/// * `t_end` 0.5–3 s.
fn draw_jumping(d: &mut Draw) -> Params {
    let mut p = Params::of("jumping").unwrap();
    let mass = d.log(0.05, 10.0);
    let leg = d.log(0.01, 0.1);
    let phi = d.lin(0.4, 2.7);
    let compression = leg / d.log(2.0, 200.0);
    let c = mass * G * phi.sin() / compression;
    let omega = (c / mass).sqrt() * d.log(0.3, 3.0);
    let y0 = d.lin(-0.5, 2.0) * compression * phi.sin();
    for (k, v) in [
        ("mass", mass),
        ("c", c),
        ("leg", leg),
        ("phi", phi),
        ("phi1", d.lin(-std::f64::consts::PI, std::f64::consts::PI)),
        ("F", d.lin(0.0, 3.0) * mass * G),
        ("omega", omega),
        ("xi", d.lin(0.0, std::f64::consts::TAU)),
        ("ff", d.zero_or(0.1, |d| d.lin(0.0, 0.5))),
        ("fb", d.zero_or(0.1, |d| d.lin(0.0, 0.5))),
        ("g", G),
        ("y_0", y0),
        ("x2_0", d.lin(-1.0, 1.0)),
        ("v2_0", d.lin(-0.5, 0.5)),
        ("vy_0", d.lin(-0.2, 0.2)),
        ("t_end", d.lin(0.5, 3.0)),
    ] {
        set(&mut p, k, v);
    }
    p
}

/// `electromagnetic`: the paper's keys as for `paper` (with `F` the supply's amplitude,
/// the stop always there, `c1` 10–1e3 times `c`) and the coil:
///
/// * `R` 1–50 Ω log-uniform, `L0` 0–1 H, `Linf` 0.01–0.2 H log-uniform, `gap_scale` 1–20 mm
///   log-uniform (small hobby magnets to industrial vibrators);
/// * `F`, the supply's amplitude, `R` times 0–5 A (the default, 40 V on 10 Ω, is 4 A);
/// * `s0` 1.3–3 times the front stop's threshold (the default is 1.32 times: the stop holds
///   the armature off the magnet; a strike ends the run with a typed error,
///   `RunError::Outside`, counted);
/// * `wave` each of the three, `duty` 0.1–0.9, `i_0` 0 in half the points, else in ±1 A.
fn draw_electromagnetic(d: &mut Draw) -> Params {
    let mut p = Params::of("electromagnetic").unwrap();
    let (gap, _) = draw_paper_keys(&mut p, d, true);
    let s0 = gap * d.lin(1.3, 3.0);
    let r = d.log(1.0, 50.0);
    for (k, v) in [
        ("R", r),
        ("F", r * d.lin(0.0, 5.0)),
        ("L0", d.lin(0.0, 1.0)),
        ("Linf", d.log(0.01, 0.2)),
        ("gap_scale", d.log(1e-3, 2e-2)),
        ("s0", s0),
        ("wave", d.pick(3) as f64),
        ("duty", d.lin(0.1, 0.9)),
        ("i_0", d.zero_or(0.5, |d| d.lin(-1.0, 1.0))),
    ] {
        set(&mut p, k, v);
    }
    // The body starts short of the magnet (`check` refuses a start at or past it).
    draw_pair_start(&mut p, d, gap.min(s0 / 1.5 * 0.99), gap);
    p
}

/// The fastest natural frequency of a two-mass robot's relative motion (its own estimate,
/// which also sets its clock's check).
fn two_mass_fastest(p: &Params) -> f64 {
    let n = if p.robot().name() == "electromagnetic" {
        18
    } else {
        p.values().len()
    };
    Mechanics::from_values(&p.values()[..n], p.t_end()).fastest_natural_frequency()
}

/// The electromagnetic robot's fastest rate: its mechanics' (as [`two_mass_fastest`]) or its
/// coil's, `R/Linf` (the current's time constant with the gap open).
fn electromagnetic_fastest(p: &Params) -> f64 {
    two_mass_fastest(p).max(p.get("R").unwrap() / p.get("Linf").unwrap())
}

/// √(c/μ) of a two-body robot's spring.
fn two_body_fastest(p: &Params) -> f64 {
    let (m1, m2, c) = (
        p.get("m1").unwrap(),
        p.get("m2").unwrap(),
        p.get("c").unwrap(),
    );
    (c * (m1 + m2) / (m1 * m2)).sqrt()
}

/// √(c/m) of the jumping robot's legs.
fn jumping_fastest(p: &Params) -> f64 {
    (p.get("c").unwrap() / p.get("mass").unwrap()).sqrt()
}

static BOXES: [RobotBox; 7] = [
    RobotBox {
        name: "paper",
        draw: draw_paper,
        steps: true,
        fastest: two_mass_fastest,
    },
    RobotBox {
        name: "two-sided",
        draw: draw_two_sided,
        steps: true,
        fastest: two_mass_fastest,
    },
    RobotBox {
        name: "nonlinear",
        draw: draw_nonlinear,
        steps: true,
        fastest: two_mass_fastest,
    },
    RobotBox {
        name: "anisotropic",
        draw: draw_anisotropic,
        steps: true,
        fastest: two_body_fastest,
    },
    RobotBox {
        name: "rotors",
        draw: draw_rotors,
        steps: true,
        fastest: two_body_fastest,
    },
    RobotBox {
        name: "jumping",
        draw: draw_jumping,
        steps: false,
        fastest: jumping_fastest,
    },
    RobotBox {
        name: "electromagnetic",
        draw: draw_electromagnetic,
        steps: true,
        fastest: electromagnetic_fastest,
    },
];

fn robot_box(name: &str) -> &'static RobotBox {
    BOXES.iter().find(|b| b.name == name).unwrap()
}

// ---------------------------------------------------------------- one run

/// How a run ended.
enum Outcome {
    /// Measured.
    Ran(Summary),
    /// A typed run error (where, t and mode, and why).
    Failed(RunError),
    /// A typed refusal of the parameters or the options.
    Refused(ParamError),
}

/// `simulate`, a panic caught and reported as the property's failure.
fn attempt(p: &Params, o: &RunOptions) -> Result<Outcome, TestCaseError> {
    match catch_unwind(AssertUnwindSafe(|| simulate(p, o))) {
        Ok(Ok(s)) => Ok(Outcome::Ran(s)),
        Ok(Err(SimError::Run(e))) => Ok(Outcome::Failed(e)),
        Ok(Err(SimError::Param(e))) => Ok(Outcome::Refused(e)),
        Err(panic) => {
            let what = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            Err(TestCaseError::fail(format!(
                "{} with {} panicked: {what}\n{p:?}",
                p.robot().name(),
                o.method.name()
            )))
        }
    }
}

/// Where a run error happened (t, mode) and what kind it is.
fn located(e: &RunError) -> (f64, &str, &'static str) {
    match e {
        RunError::Zeno { t, mode, .. } => (*t, mode, "Zeno"),
        RunError::StepUnderflow { t, mode, .. } => (*t, mode, "step underflow"),
        RunError::StepLimit { t, mode, .. } => (*t, mode, "step limit"),
        RunError::Outside { t, mode, what } => (*t, mode, what),
        RunError::NonFinite { t, mode } => (*t, mode, "non-finite state"),
        RunError::MeasurementNotFinite { t, mode, .. } => (*t, mode, "non-finite measurement"),
    }
}

/// Whether every field of `s` is finite.
fn non_finite(s: &Summary) -> Option<&'static str> {
    s.fields()
        .iter()
        .find(|(_, v)| !v.as_f64().is_finite())
        .map(|(n, _)| *n)
}

/// A run of the default method (`event`) that must be measured; `None` for a typed run error.
fn event_run(p: &Params) -> Result<Option<Summary>, TestCaseError> {
    match attempt(p, &RunOptions::default())? {
        Outcome::Ran(s) => Ok(Some(s)),
        Outcome::Failed(_) => Ok(None),
        Outcome::Refused(e) => Err(TestCaseError::fail(format!(
            "validated parameters refused by the run: {e}\n{p:?}"
        ))),
    }
}

/// The size `L` of a run, m: the body's stroke relative to the platform, the platform's
/// travel, and the body's, whichever is largest (at least 1 µm).
fn size(p: &Params, s: &Summary) -> f64 {
    let x1_0 = p.get("x1_0").unwrap_or(s.x1_end);
    let x2_0 = p.robot().start_position(p);
    (s.max_rel_disp - s.min_rel_disp)
        .max((s.x2_end - x2_0).abs())
        .max((s.x1_end - x1_0).abs())
        .max(1e-6)
}

/// The larger of the differences of the end positions of two runs, m.
fn distance(a: &Summary, b: &Summary) -> f64 {
    (a.x1_end - b.x1_end).abs().max((a.x2_end - b.x2_end).abs())
}

/// Whether the run is made of closed-form segments only: a linear two-mass robot on `event`.
fn closed_form_only(p: &Params) -> bool {
    match p.robot().name() {
        "paper" | "two-sided" => true,
        "nonlinear" => Mechanics::from_params(p).is_linear(),
        _ => false,
    }
}

// ---------------------------------------------------------------- the tally

/// What a test saw, printed at its end.
#[derive(Default)]
struct Tally {
    cases: u32,
    refused: u32,
    run_errors: u32,
    error_kinds: std::collections::BTreeMap<&'static str, u32>,
    runs: u32,
    /// Whether energy balances were checked.
    balanced: bool,
    worst_residual: f64,
    worst_closed_residual: f64,
    agreements: u32,
    both_failed: u32,
    worst_relative_difference: f64,
    worst_difference: f64,
    tolerance_limited: u32,
    worst_tolerance_limited: f64,
    ill_toward_closed_form: u32,
    ill_conditioned: u32,
    worst_ill_conditioned: f64,
    lift_offs_at_rest: u32,
    worst_lift_off_residual: f64,
    lift_off_disagreements: u32,
    tolerance_limited_residuals: u32,
    worst_tolerance_limited_residual: f64,
    convergence_cases: u32,
    convergence_skipped: u32,
    convergence_extended: u32,
    ratios: Vec<f64>,
}

impl Tally {
    fn print(&self, test: &str) {
        let mut line = format!(
            "{test}: {} cases, {} refused by validate ({:.1} %), {} runs, {} typed run errors",
            self.cases,
            self.refused,
            100.0 * f64::from(self.refused) / f64::from(self.cases.max(1)),
            self.runs,
            self.run_errors
        );
        if !self.error_kinds.is_empty() {
            line += &format!(" {:?}", self.error_kinds);
        }
        if self.tolerance_limited_residuals > 0 {
            line += &format!(
                "; {} runs over the energy bound that close it at rtol 1e-12 (largest residual \
                 {:.2e})",
                self.tolerance_limited_residuals, self.worst_tolerance_limited_residual
            );
        }
        if self.lift_off_disagreements > 0 {
            line += &format!(
                "; {} disagreements with a lift-off decided at rest (the known defect)",
                self.lift_off_disagreements
            );
        }
        if self.lift_offs_at_rest > 0 {
            line += &format!(
                "; {} runs over the energy bound with a lift-off decided at rest (the known \
                 defect; largest residual {:.2e})",
                self.lift_offs_at_rest, self.worst_lift_off_residual
            );
        }
        if self.balanced {
            line += &format!(
                "; worst |energy residual| {:.2e} (closed form only: {:.2e})",
                self.worst_residual, self.worst_closed_residual
            );
        }
        if self.agreements > 0 {
            line += &format!(
                "; event vs adaptive: {} compared ({} more failed alike on both), worst \
                 {:.2e} m ({:.2e} of the size) within the tolerance, {} tolerance limited \
                 (largest {:.2e} m), {} ill conditioned (largest \
                 {:.2e} m; on {} of them the reference at rtol 1e-13 is closer to the closed \
                 form than at 1e-12)",
                self.agreements,
                self.both_failed,
                self.worst_difference,
                self.worst_relative_difference,
                self.tolerance_limited,
                self.worst_tolerance_limited,
                self.ill_conditioned,
                self.worst_ill_conditioned,
                self.ill_toward_closed_form
            );
        }
        if self.convergence_cases > 0 || self.convergence_skipped > 0 {
            let mut r = self.ratios.clone();
            r.sort_by(f64::total_cmp);
            let geo = (r.iter().map(|x| x.ln()).sum::<f64>() / r.len().max(1) as f64).exp();
            line += &format!(
                "; timestep: {} converged ({} only below dt/4), {} skipped, error ratio \
                 e(dt)/e(dt/4) min {:.2} median {:.2} geometric mean {:.2} max {:.2}",
                self.convergence_cases,
                self.convergence_extended,
                self.convergence_skipped,
                r.first().copied().unwrap_or(f64::NAN),
                r.get(r.len() / 2).copied().unwrap_or(f64::NAN),
                geo,
                r.last().copied().unwrap_or(f64::NAN)
            );
        }
        println!("{line}");
    }
}

// ---------------------------------------------------------------- the properties

/// The methods of [`typed`] and [`finite`]: `event`, `adaptive` (rtol 1e-10) and, where it
/// applies, `timestep` with a coarse step (a thousandth of the run: unresolved motion is a
/// legitimate input, whose answer may be poor but must be finite or a typed error).
fn methods(p: &Params) -> Vec<RunOptions> {
    let mut out = vec![RunOptions::default(), adaptive(1e-10)];
    if robot_box(p.robot().name()).steps {
        // The coarse step t_end/1000, or half the longest stable one where that is shorter
        // (a longer step is refused: `a_time_step_past_the_stability_limit_is_refused`).
        let limit = p
            .robot()
            .explicit_step_limit(p)
            .map_or(f64::INFINITY, |l| l.dt);
        out.push(timestep((p.t_end() / 1000.0).min(0.5 * limit)));
    }
    out
}

/// One run of `p` with `o`: no panic, measured or a typed run error, never a refusal of
/// validated parameters; where `finite`, every field of its summary finite; where
/// `balance`, its energy residual within its bound ([`balanced`]).
fn examine(
    p: &Params,
    o: &RunOptions,
    t: &mut Tally,
    finite: bool,
    balance: bool,
) -> Result<(), TestCaseError> {
    let name = p.robot().name();
    let method = o.method.name();
    let s = match attempt(p, o)? {
        Outcome::Ran(s) => s,
        Outcome::Failed(e) => {
            t.run_errors += 1;
            let (at, mode, kind) = located(&e);
            if !(0.0..=p.t_end()).contains(&at) || mode.is_empty() {
                return Err(TestCaseError::fail(format!(
                    "{name} with {method}: the error does not say where: {e}\n{p:?}"
                )));
            }
            *t.error_kinds.entry(kind).or_default() += 1;
            return Ok(());
        }
        Outcome::Refused(e) => {
            return Err(TestCaseError::fail(format!(
                "validated parameters refused by the run with {method}: {e}\n{p:?}"
            )))
        }
    };
    t.runs += 1;
    if finite {
        if let Some(field) = non_finite(&s) {
            return Err(TestCaseError::fail(format!(
                "{name} with {method}: {field} is not finite: {s:?}\n{p:?}"
            )));
        }
    }
    if balance {
        t.balanced = true;
        let r = s.energy_residual.abs();
        let closed = method == "event" && closed_form_only(p);
        let bound = if closed {
            t.worst_closed_residual = t.worst_closed_residual.max(r);
            CLOSED_FORM_ENERGY_BOUND
        } else {
            ENERGY_BOUND
        };
        if r <= bound {
            t.worst_residual = t.worst_residual.max(r);
        } else if name == "jumping" && lift_offs_at_rest(p, o) > 0 {
            // The known defect pinned by `adversarial::jumping_lift_off_decided_at_rest_books_
            // the_legs_energy`: counted, not failed.
            t.lift_offs_at_rest += 1;
            t.worst_lift_off_residual = t.worst_lift_off_residual.max(r);
        } else if !closed && tolerance_limited_residual(p, r)? {
            t.tolerance_limited_residuals += 1;
            t.worst_tolerance_limited_residual = t.worst_tolerance_limited_residual.max(r);
        } else {
            return Err(TestCaseError::fail(format!(
                "{name} with {method}: energy residual {:e} above {bound:e}: {s:?}\n{p:?}",
                s.energy_residual
            )));
        }
    }
    Ok(())
}

/// Whether the residual `r` above [`ENERGY_BOUND`] of a run of numeric segments is its
/// tolerance's: the same run at rtol 1e-12 (a hundred times tighter than `adaptive`'s and
/// `event`'s 1e-10 here) is within the bound, or at least ten times closer. A run whose
/// energies are small against its absolute tolerances (`rtol` times the model's energy
/// scale) closes its balance only to that: a robot barely moving from a start with little
/// stored energy.
fn tolerance_limited_residual(p: &Params, r: f64) -> Result<bool, TestCaseError> {
    Ok(match attempt(p, &adaptive(1e-12))? {
        Outcome::Ran(s) => s.energy_residual.abs() <= ENERGY_BOUND.max(r / 10.0),
        _ => false,
    })
}

/// Counts the lift-offs of a `jumping` run that are not its lift-off guard's (3, the normal
/// force reaching zero): a foot that comes to rest or reaches a holding limit where holding
/// it would take a pull from the ground, so that the legs leave it still compressed — and
/// a start in flight with the legs compressed.
struct LiftOffsAtRest {
    free_height: f64,
    count: u32,
}

impl Observer<{ jumping_model::DIM }, jumping_model::Mode> for LiftOffsAtRest {
    fn start(&mut self, _t: f64, x: &[f64; jumping_model::DIM], mode: jumping_model::Mode) -> Flow {
        if mode == jumping_model::Mode::Flight && x[jumping_model::Y] < self.free_height {
            self.count += 1;
        }
        Flow::Continue
    }
    fn event(&mut self, e: &Event<{ jumping_model::DIM }, jumping_model::Mode>) -> Flow {
        if e.to == jumping_model::Mode::Flight && e.guard != 3 {
            self.count += 1;
        }
        Flow::Continue
    }
}

/// How many lift-offs of `p`'s run with `o` [`LiftOffsAtRest`] counts.
fn lift_offs_at_rest(p: &Params, o: &RunOptions) -> u32 {
    let v = jumping_model::Values::from_params(p);
    let mut observer = LiftOffsAtRest {
        free_height: v.leg * v.phi.sin(),
        count: 0,
    };
    let request = RunRequest::new(*p, *o);
    let _ = vibrobot_core::run::observe::<{ jumping_model::DIM }, 2, jumping_model::Jumping, _>(
        &request,
        &mut observer,
    );
    observer.count
}

/// No panic; every run ends measured or with a typed error; a validated point is never
/// refused by the run: on every method of [`methods`].
fn typed(p: &Params, t: &mut Tally) -> Result<(), TestCaseError> {
    for o in methods(p) {
        examine(p, &o, t, false, false)?;
    }
    Ok(())
}

/// Every field of every measured run is finite, on every method of [`methods`].
fn finite(p: &Params, t: &mut Tally) -> Result<(), TestCaseError> {
    for o in methods(p) {
        examine(p, &o, t, true, false)?;
    }
    Ok(())
}

/// The energy residual of `event` and `adaptive` (rtol 1e-10) within [`ENERGY_BOUND`], and of a
/// closed-form-only run within [`CLOSED_FORM_ENERGY_BOUND`].
fn balanced(p: &Params, t: &mut Tally) -> Result<(), TestCaseError> {
    for o in [RunOptions::default(), adaptive(1e-10)] {
        examine(p, &o, t, false, true)?;
    }
    Ok(())
}

/// [`typed`], [`finite`], [`balanced`] and [`agree`] on one point, each run made once.
fn everything(p: &Params, t: &mut Tally) -> Result<(), TestCaseError> {
    for o in methods(p) {
        let event_driven = o.method.name() != "timestep";
        examine(p, &o, t, true, event_driven)?;
    }
    agree(p, t)
}

/// How `event` and `adaptive` at rtol 1e-12 compared on one point.
enum Agreement {
    /// Within `AGREE_ATOL + AGREE_RTOL·L`: the difference, m, and `L`.
    Within(f64, f64),
    /// Beyond it, on a run of numeric segments whose error is the tolerance's: the
    /// difference, m.
    ToleranceLimited(f64),
    /// Beyond it, on a run shown to be ill conditioned: the difference, m, and, where the
    /// reference at rtol 1e-13 showed it, whether that came closer to `event`'s run than rtol
    /// 1e-12's (the numeric solution converging towards the closed form).
    IllConditioned(f64, Option<bool>),
    /// A typed run error on both.
    BothFailed,
    /// Beyond it, on a `jumping` run with a lift-off decided at rest (the known defect pinned
    /// by `adversarial::jumping_lift_off_decided_at_rest_books_the_legs_energy`).
    LiftOffAtRest,
}

/// `event` against `adaptive` at rtol 1e-12 on `p`. The difference `d` of the end positions
/// (`x1_end`, `x2_end`) must be within `AGREE_ATOL + AGREE_RTOL·L`, `L` the run's size
/// ([`size`]). Where it is not, in this order:
///
/// * a `jumping` run with a lift-off decided at rest is counted (the known defect pinned by
///   `adversarial::jumping_lift_off_decided_at_rest_books_the_legs_energy`, whose flights
///   start with the feet below the ground);
/// * on a robot without closed-form segments there (`event` is DOP853 at its default rtol
///   1e-10), `adaptive` at rtols 1e-11 and 1e-9 is run too: if rtol 1e-11 is within `d/1.5`
///   of rtol 1e-12's run (the difference shrinks with the tolerance, as an integration error
///   does), or rtol 1e-9 is at least `d` from it (the event run's error is no outlier among its
///   neighbours'), `event`'s answer is as accurate as its tolerance makes it, and the case is
///   counted as tolerance limited;
/// * the run's conditioning is measured two ways, and the case counted as ill conditioned if
///   either says so: `adaptive` at rtol 1e-13 moves by at least `d/10` from rtol 1e-12's run
///   (the reference is not converged to a tenth of the disagreement); or `event` run again
///   with the drive's phase moved by [`PERTURBATION`] rad, or with the body's start moved by
///   `PERTURBATION·L`, moves by `Δ`, an amplification `K = Δ/1e-9`, and the local errors of
///   either run's `N` steps (each up to its rtol: 1e-10 on the event run's numeric segments,
///   round-off on closed-form ones, 1e-12 on the reference's), amplified,
///   `K·max(N·rtol, 1e-9)`, reach `d/10`;
/// * otherwise the property fails: a well-conditioned run on which the methods disagree.
fn agreement(p: &Params) -> Result<Agreement, TestCaseError> {
    let a = event_run(p)?;
    let b = match attempt(p, &adaptive(1e-12))? {
        Outcome::Ran(s) => Some(s),
        Outcome::Failed(_) => None,
        Outcome::Refused(e) => {
            return Err(TestCaseError::fail(format!(
                "adaptive refused validated parameters: {e}\n{p:?}"
            )))
        }
    };
    let (a, b) = match (a, b) {
        (Some(a), Some(b)) => (a, b),
        (None, None) => return Ok(Agreement::BothFailed),
        (a, b) => {
            // One method failed where the other did not (a lift-off, a strike or an
            // accumulation of impacts grazed): the known defect, or the conditioning tests on
            // the outcome — the reference at rtol 1e-13, or a perturbed event run, ending the
            // other way.
            if p.robot().name() == "jumping"
                && (lift_offs_at_rest(p, &RunOptions::default()) > 0
                    || lift_offs_at_rest(p, &adaptive(1e-12)) > 0)
            {
                return Ok(Agreement::LiftOffAtRest);
            }
            let tighter = matches!(attempt(p, &adaptive(1e-13))?, Outcome::Ran(_));
            let flips = tighter != b.is_some()
                || perturbed(p)
                    .into_iter()
                    .any(|q| matches!(event_run(&q), Ok(s) if s.is_some() != a.is_some()));
            if flips {
                return Ok(Agreement::IllConditioned(f64::INFINITY, None));
            }
            return Err(TestCaseError::fail(format!(
                "event {} but adaptive {}\n{p:?}",
                if a.is_some() { "ran" } else { "failed" },
                if b.is_some() { "ran" } else { "failed" },
            )));
        }
    };
    let l = size(p, &a);
    let d = distance(&a, &b);
    let tolerance = AGREE_ATOL + AGREE_RTOL * l;
    if d <= tolerance {
        return Ok(Agreement::Within(d, l));
    }
    if p.robot().name() == "jumping"
        && (lift_offs_at_rest(p, &RunOptions::default()) > 0
            || lift_offs_at_rest(p, &adaptive(1e-12)) > 0)
    {
        return Ok(Agreement::LiftOffAtRest);
    }
    if !closed_form_only(p) {
        // The tolerance's error: rtol 1e-11 closer to the reference, or rtol 1e-9 at least as
        // far from it (the event run's error is no outlier among its neighbours').
        let off = |rtol: f64| -> Result<f64, TestCaseError> {
            Ok(match attempt(p, &adaptive(rtol))? {
                Outcome::Ran(c) => distance(&c, &b),
                _ => f64::NAN,
            })
        };
        if off(1e-11)? <= d / 1.5 || off(1e-9)? >= d {
            return Ok(Agreement::ToleranceLimited(d));
        }
    }
    if let Outcome::Ran(c) = attempt(p, &adaptive(1e-13))? {
        if distance(&c, &b) >= 0.1 * d {
            // The reference itself moves by a tenth of the disagreement when its tolerance
            // tightens tenfold: it is not converged to what the comparison needs.
            return Ok(Agreement::IllConditioned(d, Some(distance(&c, &a) < d)));
        }
    }
    let mut change: f64 = 0.0;
    for q in perturbed(p) {
        match event_run(&q)? {
            Some(s) => change = change.max(distance(&a, &s)),
            None => change = f64::INFINITY,
        }
    }
    // The run amplifies a perturbation of PERTURBATION into `change`. The event run's steps
    // each leave a local error of up to its rtol (1e-10 on numeric segments; round-off, 1e-16,
    // on closed-form ones), the reference's up to 1e-12: together, before amplification, up
    // to `steps·rtol` of either.
    let steps = |o: &RunOptions| {
        vibrobot_core::simulate_with_stats(p, o)
            .map(|(_, stats)| stats.steps as f64)
            .unwrap_or(1.0)
    };
    let rtol = if closed_form_only(p) { 1e-16 } else { 1e-10 };
    let local = (steps(&RunOptions::default()) * rtol).max(steps(&adaptive(1e-12)) * 1e-12);
    let explained = change * (local / PERTURBATION).max(1.0);
    if explained >= 0.1 * d {
        return Ok(Agreement::IllConditioned(d, None));
    }
    Err(TestCaseError::fail(format!(
        "{}: event and adaptive (rtol 1e-12) differ by {d:e} m (size {l:e} m, tolerance \
         {tolerance:e} m), while perturbations of 1e-9 move the event run by only {change:e} m \
         (the runs' local errors amplified alike: {explained:e} m)\n\
         event    {a:?}\nadaptive {b:?}\n{p:?}",
        p.robot().name(),
    )))
}

/// `p` with the drive's phase moved by [`PERTURBATION`], and with the body's start (the first
/// start key) moved by `PERTURBATION` times the run's scale (the default run's size, or
/// 1 mm).
fn perturbed(p: &Params) -> Vec<Params> {
    let xi = p.get("xi").unwrap();
    let mut out = vec![p.with("xi", xi + PERTURBATION).unwrap()];
    let key = p.robot().start_keys()[0].key;
    let scale = match simulate(p, &RunOptions::default()) {
        Ok(s) => size(p, &s),
        Err(_) => 1e-3,
    };
    let v = p.get(key).unwrap();
    out.push(p.with(key, v + PERTURBATION * scale).unwrap());
    out
}

fn agree(p: &Params, t: &mut Tally) -> Result<(), TestCaseError> {
    match agreement(p)? {
        Agreement::Within(d, l) => {
            t.agreements += 1;
            t.worst_difference = t.worst_difference.max(d);
            t.worst_relative_difference = t.worst_relative_difference.max(d / l);
        }
        Agreement::ToleranceLimited(d) => {
            t.agreements += 1;
            t.tolerance_limited += 1;
            t.worst_tolerance_limited = t.worst_tolerance_limited.max(d);
        }
        Agreement::IllConditioned(d, toward) => {
            t.agreements += 1;
            t.ill_conditioned += 1;
            if closed_form_only(p) && toward == Some(true) {
                t.ill_toward_closed_form += 1;
            }
            if d.is_finite() {
                t.worst_ill_conditioned = t.worst_ill_conditioned.max(d);
            }
        }
        Agreement::BothFailed => t.both_failed += 1,
        Agreement::LiftOffAtRest => {
            t.agreements += 1;
            t.lift_off_disagreements += 1;
        }
    }
    Ok(())
}

/// The longest run of the convergence property, s.
const CONVERGENCE_T_END: f64 = 0.5;
/// Steps per period of the fastest natural vibration (or of the drive, if faster) at the
/// coarsest step of the convergence property.
const STEPS_PER_PERIOD: f64 = 100.0;
/// The least steps of a run of the convergence property at its coarsest step.
const MIN_STEPS: f64 = 500.0;
/// Levels the convergence property may add after `dt/4` where the error has not yet fallen
/// below the coarsest's (to `dt/1024`).
const MAX_EXTRA: u32 = 8;
/// Instants at which the convergence property compares the runs' positions.
const SAMPLES: f64 = 64.0;
/// The steps of one level of the convergence property, as fractions of its nominal step: the
/// error of a level is the largest of theirs. A step's error at a contact change depends on
/// where the change falls between two steps (the grid's phase), which a change of the step by
/// 7 and 14 % moves; their largest is the error's envelope, `C·dt`, which a single step may
/// undershoot many times over.
const ENVELOPE: [f64; 3] = [1.0, 0.93, 0.86];

/// The positions along the ground of a run's parts (its start keys that are positions) at
/// `t = k·t_end/SAMPLES` and at the end; an error's text where it failed.
fn sampled(p: &Params, o: &RunOptions) -> Result<Result<Vec<f64>, String>, TestCaseError> {
    let request = RunRequest {
        strobe: Some(p.t_end() / SAMPLES),
        ..RunRequest::new(*p, *o)
    };
    let keys = p.robot().start_keys();
    match catch_unwind(AssertUnwindSafe(|| vibrobot_core::run(&request, None))) {
        Ok(Ok(out)) => Ok(Ok(out
            .strobe
            .iter()
            .flat_map(|s| {
                s.values()
                    .iter()
                    .zip(keys)
                    .filter(|(_, k)| k.role != StartRole::Other)
                    .map(|(v, _)| *v)
                    .collect::<Vec<_>>()
            })
            .collect())),
        Ok(Err(e)) => Ok(Err(e.to_string())),
        Err(_) => Err(TestCaseError::fail(format!(
            "{} with {} panicked\n{p:?}",
            p.robot().name(),
            o.method.name()
        ))),
    }
}

/// Moreau–Jean converges to the event-driven run: on `p` shortened to at most
/// [`CONVERGENCE_T_END`], with `dt` a hundredth of the shortest natural or drive period (and at
/// most `t_end/`[`MIN_STEPS`]), the error at `dt`, `dt/2`, `dt/4` against `adaptive` at rtol
/// 1e-12 — the largest difference of the parts' positions over [`SAMPLES`] instants of the run
/// (the error at one instant passes through zero as `dt` changes; its largest over the run
/// does not), and the largest over the [`ENVELOPE`] steps of each level — must end smaller
/// than it starts, `e(dt/4) < e(dt)`, noise between allowed. The scheme is of first order
/// where contacts change: `e(dt)/e(dt/4)` is about 4 (reported). Where the error has a
/// plateau instead (a contact phase shorter than the step, which the steps miss until they
/// resolve it), the ladder goes on halving, up to [`MAX_EXTRA`] levels more, and the error
/// must fall below `e(dt)` there (counted). Errors at the round-off of the positions
/// (`1e-12·L + 1e-15 m`) count as zero (a stuck platform is exact at every step). Points whose
/// event-driven runs do not agree ([`agreement`]: ill conditioned, tolerance limited, a known
/// defect) or fail are skipped and counted: there is no reference to converge to.
fn converges(p: &Params, t: &mut Tally) -> Result<(), TestCaseError> {
    let b = robot_box(p.robot().name());
    assert!(b.steps);
    let p = p.with_t_end(p.t_end().min(CONVERGENCE_T_END));
    if p.validate().is_err() {
        t.refused += 1;
        return Ok(());
    }
    let Agreement::Within(_, l) = agreement(&p)? else {
        t.convergence_skipped += 1;
        return Ok(());
    };
    let reference = match sampled(&p, &adaptive(1e-12))? {
        Ok(r) => r,
        Err(e) => return Err(TestCaseError::fail(format!("{e}\n{p:?}"))),
    };
    let omega = (b.fastest)(&p).max(p.drive("omega"));
    let dt0 = (std::f64::consts::TAU / omega / STEPS_PER_PERIOD).min(p.t_end() / MIN_STEPS);
    // Round-off of the positions: of the run's size, and of the positions themselves (1 m).
    let floor = 1e-12 * l + 1e-15;
    let level = |k: u32| -> Result<f64, TestCaseError> {
        let mut envelope: f64 = 0.0;
        for shift in ENVELOPE {
            let dt = dt0 * shift / f64::from(1u32 << k);
            match sampled(&p, &timestep(dt))? {
                Ok(x) if x.len() == reference.len() => {
                    envelope = envelope.max(
                        x.iter()
                            .zip(&reference)
                            .map(|(a, b)| (a - b).abs())
                            .fold(0.0, f64::max),
                    )
                }
                Ok(x) => {
                    return Err(TestCaseError::fail(format!(
                        "timestep at dt = {dt:e}: {} samples, the reference {}\n{p:?}",
                        x.len(),
                        reference.len()
                    )))
                }
                Err(e) => {
                    return Err(TestCaseError::fail(format!(
                        "timestep at dt = {dt:e} failed where the event-driven run did not: \
                         {e}\n{p:?}"
                    )))
                }
            }
        }
        Ok(envelope)
    };
    let mut errors = vec![level(0)?, level(1)?, level(2)?];
    t.convergence_cases += 1;
    let coarse = errors[0];
    if coarse <= floor {
        if errors[2] > floor {
            return Err(TestCaseError::fail(format!(
                "timestep exact at dt = {dt0:e} but not at dt/4: errors {errors:?} m\n{p:?}"
            )));
        }
        return Ok(());
    }
    let mut k = 2;
    while errors[k as usize] >= coarse || errors[k as usize].is_nan() {
        // A plateau: `dt` does not resolve a contact phase shorter than it. Halve on until it
        // does (at most MAX_EXTRA levels more, and 2e7 steps a run).
        k += 1;
        if k > 2 + MAX_EXTRA || p.t_end() / (dt0 / f64::from(1u32 << k)) > 2e7 {
            return Err(TestCaseError::fail(format!(
                "timestep does not converge: errors {errors:?} m at dt = {dt0:e}, dt/2, dt/4, \
                 … (size {l:e} m)\n{p:?}"
            )));
        }
        errors.push(level(k)?);
    }
    if k > 2 {
        t.convergence_extended += 1;
    } else {
        t.ratios.push(coarse / errors[2].max(floor));
    }
    Ok(())
}

// ---------------------------------------------------------------- the runner

/// A property: what it checks of one validated point.
type Property = fn(&Params, &mut Tally) -> Result<(), TestCaseError>;

/// Check `properties` on `cases` points of `robot`'s box from the fixed seed, print the tally
/// and check the share of accepted points.
fn check(robot: &str, cases: u32, test: &str, properties: &[Property]) {
    let b = robot_box(robot);
    let config = Config {
        cases,
        failure_persistence: None,
        rng_algorithm: RngAlgorithm::ChaCha,
        max_shrink_iters: 256,
        ..Config::default()
    };
    let mut runner =
        TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &SEED));
    let tally = RefCell::new(Tally::default());
    let result = runner.run(&vec(0.0..1.0f64, DRAWS), |u| {
        let p = (b.draw)(&mut Draw { u: &u, next: 0 });
        let mut t = tally.borrow_mut();
        t.cases += 1;
        if p.validate().is_err() {
            t.refused += 1;
            return Ok(());
        }
        for property in properties {
            property(&p, &mut t)?;
        }
        Ok(())
    });
    let t = tally.into_inner();
    t.print(test);
    if let Err(e) = result {
        panic!("{test}: {e}");
    }
    let accepted = 1.0 - f64::from(t.refused) / f64::from(t.cases.max(1));
    assert!(
        accepted >= MIN_ACCEPTED,
        "{test}: only {:.1} % of the points were accepted by validate",
        100.0 * accepted
    );
}

/// The count of the long tests: [`LONG_CASES`], or `VIBROBOT_PROPERTY_CASES`.
fn long_cases() -> u32 {
    std::env::var("VIBROBOT_PROPERTY_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(LONG_CASES)
}

/// The CI tests of one robot, and its long test.
macro_rules! properties {
    ($module:ident, $robot:literal) => {
        mod $module {
            use super::*;

            #[test]
            fn runs_end_ok_or_with_a_typed_error() {
                check($robot, CI_CASES, concat!($robot, " typed"), &[typed]);
            }

            #[test]
            fn outputs_are_finite() {
                check($robot, CI_CASES, concat!($robot, " finite"), &[finite]);
            }

            #[test]
            fn energy_balance_closes() {
                check($robot, CI_CASES, concat!($robot, " energy"), &[balanced]);
            }

            #[test]
            fn event_agrees_with_adaptive() {
                check($robot, CI_CASES, concat!($robot, " agreement"), &[agree]);
            }

            #[test]
            fn timestep_converges() {
                if robot_box($robot).steps {
                    check(
                        $robot,
                        CI_CONVERGENCE_CASES,
                        concat!($robot, " convergence"),
                        &[converges],
                    );
                } else {
                    // Refused before it starts, naming the method.
                    let p = Params::of($robot).unwrap();
                    assert!(matches!(
                        simulate(&p, &timestep(1e-5)),
                        Err(SimError::Param(ParamError::MethodNotApplicable { .. }))
                    ));
                }
            }

            #[test]
            #[ignore = "long: every property on thousands of points (minutes)"]
            fn long() {
                let mut properties: Vec<Property> = vec![everything];
                let cases = long_cases();
                check($robot, cases, concat!($robot, " long"), &properties);
                if robot_box($robot).steps {
                    properties = vec![converges];
                    check(
                        $robot,
                        (cases / 20).max(1),
                        concat!($robot, " long convergence"),
                        &properties,
                    );
                }
            }
        }
    };
}

properties!(paper, "paper");
properties!(two_sided, "two-sided");
properties!(nonlinear, "nonlinear");
properties!(anisotropic, "anisotropic");
properties!(rotors, "rotors");
properties!(jumping, "jumping");
properties!(electromagnetic, "electromagnetic");
