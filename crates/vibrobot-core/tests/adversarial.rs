//! Adversarial physics, pinned: grazing contacts, extreme stiffness ratios, friction that
//! holds everything, no friction at all, a drive exactly at breakaway, starts far from rest,
//! stick–slip every few microseconds.
//!
//! Every test states the number it expects and where that number comes from: a closed form,
//! a conservation law or an independent method. The known defects found here are pinned as
//! ignored tests (`-- --ignored` runs them; they fail until the defect is fixed).

mod common;

use std::sync::mpsc;
use std::time::{Duration, Instant};

use common::{adaptive, timestep};
use vibrobot_core::hybrid::observe::{Event, Flow, Observer};
use vibrobot_core::robots::jumping;
use vibrobot_core::run::RunRequest;
use vibrobot_core::{simulate, Params, RunOptions, SimError, Summary};

/// `model`'s defaults with `pairs` set.
fn params(model: &str, pairs: &[(&str, f64)]) -> Params {
    Params::of(model)
        .unwrap()
        .with_values(pairs)
        .unwrap_or_else(|e| panic!("{model}: {e}"))
}

/// A run that must be measured.
fn run(p: &Params, o: &RunOptions) -> Summary {
    simulate(p, o).unwrap_or_else(|e| panic!("{} with {}: {e}", p.robot().name(), o.method.name()))
}

/// The default method (closed-form segments where the robot has them).
fn event() -> RunOptions {
    RunOptions::default()
}

/// The larger of the differences of the end positions of two runs, m.
fn distance(a: &Summary, b: &Summary) -> f64 {
    (a.x1_end - b.x1_end).abs().max((a.x2_end - b.x2_end).abs())
}

/// `f` on a thread of its own, its answer if it comes within `limit`.
fn within<T: Send + 'static>(limit: Duration, f: impl FnOnce() -> T + Send + 'static) -> Option<T> {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(limit).ok()
}

// ---------------------------------------------------------------- grazing

/// The paper robot's masses and main spring: m = 0.25 kg, M = 5.5 kg, c = 100 N/m.
const M_BODY: f64 = 0.25;
const M_PLATFORM: f64 = 5.5;
const C: f64 = 100.0;
/// The amplitude of the free relative oscillation in the grazing tests, m.
const AMPLITUDE: f64 = 0.5;
/// The relative excesses of the grazing tests: the body's extreme excursion is the stop's
/// threshold times `1 + ε`.
const EXCESSES: [f64; 4] = [1e-9, 1e-12, -1e-12, -1e-9];

/// Which stop a grazing test touches.
#[derive(Clone, Copy, PartialEq, Debug)]
enum Stop {
    Front,
    Rear,
}

/// A free relative oscillation `u(t) = ±A·sin(ω0·t)` (no drive, no damping) over three of
/// its periods, the stop's threshold set to `A/(1 + ε)`: a graze of depth `ε·A` at each of
/// the three extremes on that side when `ε > 0`, none when `ε < 0`. With the platform held
/// (`f1 = 100`: its holding force `c·u` never nears `b2`) and the body frictionless, the body
/// alone oscillates, `ω0 = √(c/m)`; with both contacts frictionless (`held = false`) the pair
/// oscillates about its centre of mass at rest, `ω0 = √(c·(m + M)/(m·M))`, both contacts'
/// velocities reaching zero together at every extreme.
fn grazing(stop: Stop, held: bool, excess: f64) -> Params {
    let (reduced, f1) = if held {
        (M_BODY, 100.0)
    } else {
        (M_BODY * M_PLATFORM / (M_BODY + M_PLATFORM), 0.0)
    };
    let omega0 = (C / reduced).sqrt();
    let w0 = AMPLITUDE * omega0 * if stop == Stop::Front { 1.0 } else { -1.0 };
    // The relative velocity split so that the momentum is zero (held: the platform at rest).
    let (v1, v2) = if held {
        (w0, 0.0)
    } else {
        let total = M_BODY + M_PLATFORM;
        (w0 * M_PLATFORM / total, -w0 * M_BODY / total)
    };
    let threshold = AMPLITUDE / (1.0 + excess);
    let mut pairs = vec![
        ("f1", f1),
        ("f2", 0.0),
        ("F", 0.0),
        ("v1_0", v1),
        ("v2_0", v2),
        ("t_end", 3.0 * std::f64::consts::TAU / omega0),
    ];
    // `ratio` = 0.85 by default: the threshold is 0.85·delta.
    match stop {
        Stop::Front => pairs.push(("delta", threshold / 0.85)),
        // The front stop out of reach (at twice the amplitude).
        Stop::Rear => pairs.extend([
            ("delta", 2.0 * AMPLITUDE / 0.85),
            ("delta2", threshold / 0.85),
        ]),
    }
    params(
        if stop == Stop::Front {
            "paper"
        } else {
            "two-sided"
        },
        &pairs,
    )
}

/// The closed form finds every graze down to 1e-12 of the threshold (here 5e-13 m) and
/// invents none: three impacts for `ε > 0`, none for `ε < 0`. The motion ends where the free
/// oscillation does, `u(3 periods) = 0` (a graze of depth `ε·A` on a conservative stop delays
/// it by about `(c1/c)·ε^{3/2}/ω0`, below 1e-13 s), to 1e-11 m. DOP853 at rtol 1e-12 (its
/// sampled guards resolve grazes of 1e-10 m, `tests/core.rs`) finds the same impacts at
/// `|ε| = 1e-9` (5e-10 m either side of the threshold). At `|ε| = 1e-12` the 5e-13 m are
/// below its own tolerance on lengths (rtol·Δ, 6e-13 to 1.2e-12 m here): it may see a graze
/// or miss one (measured: one of the front's three at `ε = 1e-12`; all three rear ones at
/// `ε = ±1e-12`, 5e-13 m short of the stop included) — which moves nothing: its end
/// positions agree with the closed form's to 1e-10 m in every case (measured ≤ 5.9e-12 m).
fn assert_grazes(stop: Stop, held: bool) {
    for excess in EXCESSES {
        let p = grazing(stop, held, excess);
        let what = format!("{stop:?} stop, held {held}, excess {excess:e}");
        let closed = run(&p, &event());
        let expected = if excess > 0.0 { 3 } else { 0 };
        assert_eq!(closed.impacts, expected, "{what}: closed form");
        assert!(
            closed.x1_end.abs() < 1e-11 && closed.x2_end.abs() < 1e-11,
            "{what}: {closed:?}"
        );
        let numeric = run(&p, &adaptive(1e-12));
        if excess.abs() >= 1e-9 {
            assert_eq!(numeric.impacts, expected, "{what}: adaptive");
        }
        assert!(
            distance(&closed, &numeric) < 1e-10,
            "{what}: {} m",
            distance(&closed, &numeric)
        );
    }
}

#[test]
fn grazing_the_front_stop_by_a_billionth_and_a_trillionth_is_neither_missed_nor_invented() {
    assert_grazes(Stop::Front, true);
}

#[test]
fn grazing_the_rear_stop_by_a_billionth_and_a_trillionth_is_neither_missed_nor_invented() {
    assert_grazes(Stop::Rear, true);
}

#[test]
fn grazing_while_both_frictionless_contacts_reverse_at_the_same_instant() {
    // At every extreme of u both relative velocities, w and v2 = −(m/(m + M))·w, reach zero
    // together with the graze: three guards at one instant.
    assert_grazes(Stop::Front, false);
    assert_grazes(Stop::Rear, false);
}

// ---------------------------------------------------------------- stiff stops

#[test]
fn stops_up_to_a_million_times_stiffer_than_the_spring_balance_and_agree_across_paths() {
    // The paper's robot with a soft main spring, c = 10 N/m, and stops 1e2, 1e4 and 1e6 times
    // stiffer (the stiffest's vibration, √(1e7/μ) = 6.5e3 rad/s, is 1.5e-4 s: resolved),
    // undamped and damped (mu1 = mu2 = 1 N·s/m), over 1 s; the two-sided robot with both
    // stops that stiff. The closed form is exact but for round-off: energy residual ≤ 1e-12
    // (measured ≤ 2.7e-13). DOP853 at rtol 1e-12 is an independent solution of the same
    // segments: its own residual ≤ 1e-9 (measured ≤ 1.3e-10), the same impacts and segments,
    // and on `paper` the same end positions to 1e-11 m (measured ≤ 3.4e-12 m). On `two-sided`
    // the body bounces between two stops up to 1e7 N/m, 34 impacts in the second: a run that
    // amplifies its local errors (the base case's, `tests/core.rs`, grows tenfold every half
    // second), so DOP853's difference from the closed form is bounded by 1e-6 m (measured
    // ≤ 6.6e-7 m) and must shrink as its tolerance does: rtol 1e-13 closer than 1e-12
    // (measured 2 to 24 times closer).
    for model in ["paper", "two-sided"] {
        for ratio in [1e2, 1e4, 1e6] {
            for damping in [0.0, 1.0] {
                let mut pairs = vec![
                    ("c", 10.0),
                    ("c1", 10.0 * ratio),
                    ("mu1", damping),
                    ("t_end", 1.0),
                ];
                if model == "two-sided" {
                    pairs.extend([("c2", 10.0 * ratio), ("mu2", damping)]);
                }
                let p = params(model, &pairs);
                let what = format!("{model}, c1/c = {ratio:e}, damping {damping}");
                let (a, b) = (run(&p, &event()), run(&p, &adaptive(1e-12)));
                assert!(a.impacts > 0, "{what}: the stop is reached");
                assert!(a.energy_residual.abs() < 1e-12, "{what}: {a:?}");
                assert!(b.energy_residual.abs() < 1e-9, "{what}: {b:?}");
                assert_eq!((a.impacts, a.segments), (b.impacts, b.segments), "{what}");
                let d = distance(&a, &b);
                if model == "paper" {
                    assert!(d < 1e-11, "{what}: {d:e} m");
                } else {
                    let tighter = distance(&a, &run(&p, &adaptive(1e-13)));
                    assert!(d < 1e-6 && tighter < d, "{what}: {d:e} m, {tighter:e} m");
                }
            }
        }
    }
}

// ---------------------------------------------------------------- friction that holds

/// Every method of a robot: `event`, `adaptive` at rtol 1e-12, and `timestep` at `dt` where it
/// applies.
fn every_method(p: &Params, dt: f64) -> Vec<RunOptions> {
    let mut out = vec![event(), adaptive(1e-12)];
    if p.robot().name() != "jumping" {
        out.push(timestep(dt));
    }
    out
}

#[test]
fn friction_too_high_to_overcome_leaves_the_platform_exactly_where_it_started() {
    // The platform's holding force is bounded by what acts on it: the drive's reaction (the
    // magnet's pull included), the springs and stops, the body's friction — at most about a
    // thousand newtons in these runs, against a friction bound of
    // f·(M + m)·g = 1000·5.75·9.81 = 5.6e4 N. So the platform
    // (the rear body of the two-body robots) must stay stuck: x2 and v2 exactly 0.0 at the end
    // and stuck throughout, on every method (a stuck contact is an exact zero, not a small
    // number), while the body swings by more than a millimetre.
    let cases = [
        params("paper", &[("f1", 1e3), ("t_end", 2.0)]),
        params("two-sided", &[("f1", 1e3), ("mu", 0.5), ("t_end", 2.0)]),
        params(
            "nonlinear",
            &[("f1", 1e3), ("f1s", 1.2e3), ("aniso1", 0.5), ("t_end", 2.0)],
        ),
        params("electromagnetic", &[("f1", 1e3), ("t_end", 2.0)]),
        params("anisotropic", &[("ff2", 1e3), ("fb2", 1e3), ("t_end", 2.0)]),
        // The rear rotor stopped: its body's normal force is its weight.
        params(
            "rotors",
            &[("ff2", 1e3), ("fb2", 1e3), ("me2", 0.0), ("t_end", 2.0)],
        ),
    ];
    for p in cases {
        for o in every_method(&p, 1e-5) {
            let s = run(&p, &o);
            let what = format!("{} with {}", p.robot().name(), o.method.name());
            assert_eq!(s.x2_end.to_bits(), 0.0f64.to_bits(), "{what}: {s:?}");
            assert_eq!(s.v2_end.to_bits(), 0.0f64.to_bits(), "{what}: {s:?}");
            assert_eq!(s.stick_fraction, 1.0, "{what}");
            assert!(s.max_rel_disp - s.min_rel_disp > 1e-3, "{what}: {s:?}");
        }
    }
}

// ---------------------------------------------------------------- no friction

#[test]
fn without_friction_momentum_is_conserved_and_the_centre_of_mass_moves_uniformly() {
    // f = 0 everywhere: no external horizontal force. The drive of the two-mass robots acts
    // between body and platform, the magnet's pull too, and `anisotropic`'s drive pushes its
    // bodies apart: all internal. So P = m·v1 + M·v2 keeps its start value and the centre of
    // mass m·x1 + M·x2 moves by P·t, on every method, to round-off: 1e-12 kg·m/s and
    // 1e-12 kg·m (measured ≤ 1.3e-13 on every robot, stops engaging all along).
    let start = [
        ("x1_0", 0.01),
        ("v1_0", 1.5),
        ("v2_0", -0.3),
        ("t_end", 2.0),
    ];
    let two_mass = [("f1", 0.0), ("f2", 0.0), ("F", 0.0)];
    let cases: Vec<(Params, &str, &str)> = vec![
        (params("paper", &two_mass), "m", "M"),
        (params("two-sided", &two_mass), "m", "M"),
        (
            params("nonlinear", &two_mass)
                .with_values(&[("kh1", 1e5), ("c3", 1e4), ("c2", 2000.0), ("alpha", 0.2)])
                .unwrap(),
            "m",
            "M",
        ),
        (
            params("electromagnetic", &two_mass)
                .with_values(&[("i_0", 2.0)])
                .unwrap(),
            "m",
            "M",
        ),
        (
            params(
                "anisotropic",
                &[("ff1", 0.0), ("fb1", 0.0), ("ff2", 0.0), ("fb2", 0.0)],
            ),
            "m1",
            "m2",
        ),
    ];
    for (p, m1, m2) in cases {
        let p = p.with_values(&start).unwrap();
        let (m1, m2) = (p.get(m1).unwrap(), p.get(m2).unwrap());
        let momentum = m1 * 1.5 + m2 * -0.3;
        let centre = m1 * 0.01 + momentum * 2.0;
        for o in every_method(&p, 1e-5) {
            let s = run(&p, &o);
            let what = format!("{} with {}", p.robot().name(), o.method.name());
            let dp = m1 * s.v1_end + m2 * s.v2_end - momentum;
            let dx = m1 * s.x1_end + m2 * s.x2_end - centre;
            assert!(dp.abs() < 1e-12, "{what}: momentum off by {dp:e}");
            assert!(dx.abs() < 1e-12, "{what}: centre of mass off by {dx:e}");
        }
    }
}

#[test]
fn without_friction_each_body_takes_the_drive_s_impulse_in_closed_form() {
    // The paper's robot with no spring, no stop force (c = c1 = 0), no friction, from rest:
    // the body feels F·sin(ω·t) alone, the platform its reaction. So
    //   m·v1(t) = −M·v2(t) = (F/ω)·(1 − cos ω·t),
    //   m·x1(t) = −M·x2(t) = (F/ω)·(t − sin(ω·t)/ω).
    // With F = 1 N, ω = 30 rad/s over 2 s. Bounds: `event` and `adaptive` are DOP853 here (no
    // spring: no closed-form oscillator) at rtol 1e-10 and 1e-12 — 1e-11 kg·m/s and kg·m
    // (measured ≤ 6.5e-13); Moreau–Jean at dt = 1e-5 s integrates the drive by the midpoint
    // rule, an error O(dt²·ω) per unit time — 1e-8 (measured 2.5e-10).
    let (force, omega, t) = (1.0, 30.0, 2.0);
    let p = params(
        "paper",
        &[
            ("f1", 0.0),
            ("f2", 0.0),
            ("c", 0.0),
            ("c1", 0.0),
            ("F", force),
            ("omega", omega),
            ("t_end", t),
        ],
    );
    let impulse = force / omega * (1.0 - (omega * t).cos());
    let moment = force / omega * (t - (omega * t).sin() / omega);
    for o in every_method(&p, 1e-5) {
        let s = run(&p, &o);
        let bound = if o.method.name() == "timestep" {
            1e-8
        } else {
            1e-11
        };
        let what = o.method.name();
        for (got, want) in [
            (M_BODY * s.v1_end, impulse),
            (-M_PLATFORM * s.v2_end, impulse),
            (M_BODY * s.x1_end, moment),
            (-M_PLATFORM * s.x2_end, moment),
        ] {
            assert!((got - want).abs() < bound, "{what}: {got} vs {want}");
        }
    }
}

#[test]
fn without_friction_the_rotors_impulse_is_the_pair_s_momentum() {
    // `rotors` with no friction: each rotor's horizontal force me·r·ω_i²·cos ψ_i is external
    // (the rotor's reaction on its body), the spring internal. From rest the pair's momentum
    // is the rotors' impulse,
    //   P(t) = me1·r1·ω·(sin(ω·t + ξ) − sin ξ) + me2·r2·n2·ω·(sin(n2·ω·t + φ2) − sin φ2),
    // its defaults (0.1 kg at 0.05 m, 25 rad/s, the rear a quarter turn behind: both bodies
    // stay on the ground) over 2 s. Bounds: 1e-10 kg·m/s for the event-driven methods
    // (measured 1.1e-12 at rtol 1e-10), 1e-9 for Moreau–Jean at dt = 1e-5 s (measured 7.4e-11).
    let p = params(
        "rotors",
        &[
            ("ff1", 0.0),
            ("fb1", 0.0),
            ("ff2", 0.0),
            ("fb2", 0.0),
            ("t_end", 2.0),
        ],
    );
    let g = |k: &str| p.get(k).unwrap();
    let (w, xi, n2, phi2, t) = (g("omega"), g("xi"), g("n2"), g("phi2"), 2.0);
    let impulse = g("me1") * g("r1") * w * ((w * t + xi).sin() - xi.sin())
        + g("me2") * g("r2") * n2 * w * ((n2 * w * t + phi2).sin() - phi2.sin());
    for o in [event(), adaptive(1e-12), timestep(1e-5)] {
        let s = run(&p, &o);
        let momentum = g("m1") * s.v1_end + g("m2") * s.v2_end;
        let bound = if o.method.name() == "timestep" {
            1e-9
        } else {
            1e-10
        };
        assert!(
            (momentum - impulse).abs() < bound,
            "{}: {momentum} vs {impulse}",
            o.method.name()
        );
    }
}

#[test]
fn without_friction_the_jumping_body_s_horizontal_momentum_is_the_drive_s_impulse() {
    // `jumping` with frictionless feet: the ground pushes only normally, in stance and flight
    // alike, so m·ẋ changes by the drive's horizontal impulse alone:
    //   m·(v(t) − v(0)) = F·cos(φ + φ1)/ω·(cos ξ − cos(ω·t + ξ)),
    // its defaults (15 N at 50 rad/s, 30° to the ground) over 2 s, 14 touch-downs. Bounds:
    // 1e-11 m/s for `event` (DOP853 at rtol 1e-10, measured 1.8e-13) and `adaptive` at 1e-12.
    let p = params("jumping", &[("ff", 0.0), ("fb", 0.0), ("t_end", 2.0)]);
    let g = |k: &str| p.get(k).unwrap();
    let (w, xi, t) = (g("omega"), g("xi"), 2.0);
    let dv =
        g("F") * (g("phi") + g("phi1")).cos() / (g("mass") * w) * (xi.cos() - (w * t + xi).cos());
    for o in [event(), adaptive(1e-12)] {
        let s = run(&p, &o);
        assert!(s.impacts > 0, "it lands");
        assert!(
            (s.v2_end - dv).abs() < 1e-11,
            "{}: {} vs {dv}",
            o.method.name(),
            s.v2_end
        );
    }
}

// ---------------------------------------------------------------- breakaway

/// `f` and its neighbours one unit in the last place either way: below, `f`, above.
fn amplitudes(f: f64) -> [f64; 3] {
    [f.next_down(), f, f.next_up()]
}

#[test]
fn a_drive_exactly_at_the_platform_s_breakaway_is_continuous_in_its_amplitude() {
    // Without a main spring or stop force (c = c1 = 0) and with a frictionless body (f2 = 0),
    // the stuck platform's holding force is the drive itself, T2 = F·sin(ω·t): its peaks
    // reach the ground's bound b2 = f1·(M + m)·g exactly at F* = b2 (the same product, in the
    // model's order). At F*, and one ulp below, the platform never moves: x2 is exactly 0. One
    // ulp above, it slides about 3.5e-9 s per peak at an excess force of 1e-15 N: it moves by
    // about 1e-33 m, and nothing else changes — the body's motion (which the platform does not
    // push) changes by ΔF·t²/m ≈ 1e-14 m. Required: x2 within 1e-20 m of 0 (measured 1.5e-26 m,
    // the round-off of the sliding velocity's zero), and the body's end position within
    // 1e-11 m of the run at F* for `event` (DOP853 at rtol 1e-10 here, whose tolerance on
    // lengths is rtol·Δ = 4e-12 m: the extra events change its step sequence; measured
    // 1.2e-12 m) and within 1e-13 m for `adaptive` at rtol 1e-12 (measured 1.1e-14 m).
    let (f1, g) = (0.17, 9.81);
    let threshold = f1 * (M_PLATFORM + M_BODY) * g;
    let p = params(
        "paper",
        &[("c", 0.0), ("c1", 0.0), ("f2", 0.0), ("t_end", 1.0)],
    );
    for (o, bound) in [(event(), 1e-11), (adaptive(1e-12), 1e-13)] {
        let runs = amplitudes(threshold).map(|f| run(&p.with("F", f).unwrap(), &o));
        let what = o.method.name();
        for s in &runs[..2] {
            assert_eq!(s.x2_end.to_bits(), 0.0f64.to_bits(), "{what}: {s:?}");
            assert_eq!(s.stick_fraction, 1.0, "{what}");
        }
        assert!(runs[2].stick_fraction < 1.0, "{what}: it does break away");
        assert!(runs[2].x2_end.abs() < 1e-20, "{what}: {:?}", runs[2]);
        for s in &runs {
            assert!(
                (s.x1_end - runs[1].x1_end).abs() < bound,
                "{what}: {} vs {}",
                s.x1_end,
                runs[1].x1_end
            );
        }
    }
}

#[test]
fn a_drive_at_breakaway_through_the_main_spring_is_continuous_in_its_amplitude() {
    // The paper's robot (c = 100 N/m: closed-form segments) with no stop force and a
    // frictionless body, from rest: while the platform holds, the body is the forced
    // oscillator u(t) = F·U(t), U = (sin ω·t − (ω/ω0)·sin ω0·t)/(m·(ω0² − ω²)), ω0 = √(c/m),
    // and the platform's holding force is T2 = F·sin ω·t − c·u = F·τ(t). Its largest |τ| over
    // the run (by a 1e-6 s grid refined by golden section: to round-off, the peak being
    // quadratic) sets the breakaway amplitude F* = b2/max|τ|. At F* and one ulp either side
    // the closed form must give the same motion — it is computed to about an ulp of the
    // threshold, so these three straddle it or not, and either way the motion is continuous:
    // x2 within 1e-20 m of 0 and the body's end within 1e-15 m of each other (measured: x2
    // exactly 0, the body within 6e-17 m). 1e-12 above F* the platform slides (for 1.6e-7 s of the second) and moves
    // less than 1e-15 m (an excess of 1e-12·F over a slide of 1e-7 s: 1e-30 m; measured
    // 8.9e-19 m), the body by ε·|x1| ≈ 6e-14 m.
    let (f1, g) = (0.17, 9.81);
    let b2 = f1 * (M_PLATFORM + M_BODY) * g;
    let omega = 30.0;
    let omega0 = (C / M_BODY).sqrt();
    let unit = |t: f64| {
        ((omega * t).sin() - omega / omega0 * (omega0 * t).sin())
            / (M_BODY * (omega0 * omega0 - omega * omega))
    };
    let tau = |t: f64| ((omega * t).sin() - C * unit(t)).abs();
    let t_end = 1.0;
    let coarse = (0..=1_000_000)
        .map(|i| i as f64 * 1e-6 * t_end)
        .fold(
            (0.0, 0.0),
            |best, t| if tau(t) > best.1 { (t, tau(t)) } else { best },
        );
    let (mut a, mut b) = (coarse.0 - 1e-6, coarse.0 + 1e-6);
    for _ in 0..200 {
        let (l, r) = (a + 0.382 * (b - a), a + 0.618 * (b - a));
        if tau(l) < tau(r) {
            a = l
        } else {
            b = r
        }
    }
    let threshold = b2 / tau(0.5 * (a + b));
    let p = params(
        "paper",
        &[("c1", 0.0), ("f2", 0.0), ("omega", omega), ("t_end", t_end)],
    );
    let runs = amplitudes(threshold).map(|f| run(&p.with("F", f).unwrap(), &event()));
    for s in &runs {
        assert!(s.x2_end.abs() < 1e-20, "{s:?}");
        assert!((s.x1_end - runs[1].x1_end).abs() < 1e-15, "{s:?}");
    }
    let above = run(&p.with("F", threshold * (1.0 + 1e-12)).unwrap(), &event());
    assert!(above.stick_fraction < 1.0, "it does break away");
    assert!(above.x2_end.abs() < 1e-15, "{above:?}");
    assert!((above.x1_end - runs[1].x1_end).abs() < 1e-12, "{above:?}");
    // DOP853 at rtol 1e-12 agrees: the same stuck motion to 1e-12 m (measured 3e-14 m).
    let numeric = run(&p.with("F", threshold).unwrap(), &adaptive(1e-12));
    assert_eq!(numeric.x2_end, 0.0);
    assert!((numeric.x1_end - runs[1].x1_end).abs() < 1e-12);
}

// ---------------------------------------------------------------- far from rest

#[test]
fn starts_far_from_rest_balance_their_energy() {
    // Launched at 10 m/s, started deep inside a stop, or both against a moving platform, with
    // the energy put in (kinetic and elastic at the start, the drive's work) hundreds of
    // joules: the balance E_in − losses − ΔE must close. Bounds: round-off for closed-form
    // runs, 1e-12 (measured ≤ 5.6e-15); the 1e-6 for numeric `event` runs at rtol
    // 1e-10 (measured ≤ 1.3e-8); 1e-9 for `adaptive` at rtol 1e-12 (measured ≤ 1.8e-11); and,
    // as Moreau–Jean is of first order where contacts change, 1e-2 at dt = 1e-5 s (measured
    // 3.2e-3 on the stiff Hunt–Crossley contact of `nonlinear`, ≤ 1.4e-5 elsewhere).
    let cases = [
        params("paper", &[("v1_0", 10.0)]),
        params("paper", &[("x1_0", 0.2)]),
        params(
            "paper",
            &[
                ("x1_0", 0.2),
                ("v1_0", -10.0),
                ("v2_0", 3.0),
                ("mu", 0.5),
                ("mu1", 2.0),
            ],
        ),
        params("two-sided", &[("x1_0", -0.3), ("v1_0", 10.0)]),
        params(
            "nonlinear",
            &[
                ("v1_0", 10.0),
                ("kh1", 1e6),
                ("alpha", 0.3),
                ("c3", 1e5),
                ("f1s", 0.3),
            ],
        ),
        params(
            "electromagnetic",
            &[("x1_0", -0.1), ("v1_0", -3.0), ("i_0", 3.0)],
        ),
        params("anisotropic", &[("v1_0", 10.0), ("x1_0", 0.2)]),
        params("rotors", &[("v2_0", -10.0), ("x1_0", -0.1)]),
        params("jumping", &[("vy_0", 3.0), ("v2_0", 10.0)]),
        params("jumping", &[("y_0", 0.5)]),
    ];
    for p in cases {
        let p = p.with_t_end(1.0);
        let closed = matches!(p.robot().name(), "paper" | "two-sided");
        for o in every_method(&p, 1e-5) {
            let s = run(&p, &o);
            let bound = match o.method.name() {
                "event" if closed => 1e-12,
                "event" => 1e-6,
                "adaptive" => 1e-9,
                _ => 1e-2,
            };
            assert!(
                s.energy_residual.abs() < bound,
                "{} with {}: {:e} ({p:?})",
                p.robot().name(),
                o.method.name(),
                s.energy_residual
            );
            assert!(s.friction_loss >= 0.0 && s.damping_loss >= 0.0);
        }
    }
}

// ---------------------------------------------------------------- stick-slip

#[test]
fn stick_slip_every_few_microseconds_ends_within_bounded_time() {
    // A drive at ω = 1e6 rad/s (a period of 6.3 µs) over 0.05 s, 7958 periods: the body,
    // held by friction, breaks away and sticks again in every period (F = 1 N against
    // b12 = 0.42 N), or with F = 20 N the platform too (against b2 = 9.6 N), with static
    // friction above kinetic (`nonlinear`), on the two-body robot, and on the magnet's robot,
    // whose mean pull draws the armature onto the magnet (a typed error). Every run must end
    // within 20 s (measured: under 0.7 s each), measured or with a `SimError` naming t and
    // the mode; a measured event-driven run has at least two segments per period (each period
    // a stick and a slip; measured 2.0 with the body alone, 4.0 with the platform too).
    let t_end = 0.05;
    let periods = 1e6 * t_end / std::f64::consts::TAU;
    let fast = [("omega", 1e6), ("t_end", t_end)];
    let cases = [
        params("paper", &[("F", 1.0)]),
        params("paper", &[("F", 20.0)]),
        params("nonlinear", &[("F", 1.0), ("f1s", 0.3), ("f2s", 0.3)]),
        params("nonlinear", &[("F", 20.0), ("f1s", 0.2), ("f2s", 0.3)]),
        params("anisotropic", &[("F", 5.0)]),
        params("electromagnetic", &[("F", 400.0)]),
    ];
    for p in cases {
        let p = p.with_values(&fast).unwrap();
        for o in [event(), adaptive(1e-10), timestep(2.5e-8)] {
            let what = format!("{} with {}", p.robot().name(), o.method.name());
            let start = Instant::now();
            let result = within(Duration::from_secs(20), move || simulate(&p, &o))
                .unwrap_or_else(|| panic!("{what}: no answer within 20 s"));
            let took = start.elapsed();
            match result {
                Ok(s) => {
                    if o.method.name() != "timestep" {
                        assert!(
                            s.segments as f64 >= 2.0 * periods,
                            "{what}: {} segments over {periods} periods",
                            s.segments
                        );
                        assert!(s.energy_residual.abs() < 1e-6, "{what}: {s:?}");
                    }
                }
                Err(SimError::Run(e)) => {
                    let message = e.to_string();
                    assert!(
                        message.contains("at t = ") && message.contains("mode"),
                        "{what}: {message}"
                    );
                }
                Err(e) => panic!("{what}: refused: {e}"),
            }
            assert!(took < Duration::from_secs(20), "{what}: {took:?}");
        }
    }
}

// ---------------------------------------------------------------- a coil held still

/// The coil current of `electromagnetic` with its mechanics held still (so that the air gap,
/// and with it the inductance `L`, is constant and there is no back-EMF): the closed form of
/// `L·i' + R·i = U(t)`, `i(0) = 0`, with the supply `U = F·wave(ω·t)` (`ξ = 0`) switched on
/// and off at the edges of its waveform — a sine throughout (wave 0), its positive half-waves
/// (wave 1), or `F` for the first `duty` of each period (wave 2). On an interval where
/// `U = F·sin ω·t`, `i = I(t) + (i(t0) − I(t0))·e^{−(t − t0)/τ}` with the steady
/// `I = (F/Z)·sin(ω·t − φ)`, `Z = √(R² + (ω·L)²)`, `φ = atan(ω·L/R)`, `τ = L/R`; where `U = F`,
/// `i → F/R` the same way; where `U = 0`, `i` decays.
fn held_coil_current(p: &Params, t_end: f64) -> f64 {
    let g = |k: &str| p.get(k).unwrap();
    assert_eq!(g("xi"), 0.0);
    let (f, w, r) = (g("F"), g("omega"), g("R"));
    let gap = g("s0") - (g("x1_0") - g("x2_0"));
    let l = g("Linf") + g("L0") * g("gap_scale") / (g("gap_scale") + gap);
    let tau = l / r;
    let z = r.hypot(w * l);
    let phi = (w * l).atan2(r);
    let sine = |t: f64| f / z * (w * t - phi).sin();
    let decay = |dt: f64| (-dt / tau).exp();
    // The waveform's pieces: (start, end, the steady current of the piece, if on).
    let pi = std::f64::consts::PI;
    let mut pieces: Vec<Piece> = Vec::new();
    let constant = |_: f64| f / r;
    let wave = g("wave");
    let mut k = 0.0;
    while pieces.last().is_none_or(|piece| piece.1 < t_end) {
        if wave == 0.0 {
            pieces.push((0.0, t_end, Some(&sine)));
        } else if wave == 1.0 {
            let (a, b, c) = (k * pi / w, (k + 1.0) * pi / w, (k + 2.0) * pi / w);
            pieces.push((a, b, Some(&sine)));
            pieces.push((b, c, None));
            k += 2.0;
        } else {
            let (a, c) = (k * 2.0 * pi / w, (k + 1.0) * 2.0 * pi / w);
            let b = a + g("duty") * (c - a);
            pieces.push((a, b, Some(&constant)));
            pieces.push((b, c, None));
            k += 1.0;
        }
    }
    let mut i = 0.0;
    for (a, b, steady) in pieces {
        if a >= t_end {
            break;
        }
        let b = b.min(t_end);
        i = match steady {
            Some(steady) => steady(b) + (i - steady(a)) * decay(b - a),
            None => i * decay(b - a),
        };
    }
    i
}

/// A piece of a supply's waveform: its start and end, s, and the steady current it drives
/// toward, if it is on.
type Piece<'a> = (f64, f64, Option<&'a dyn Fn(f64) -> f64>);

/// The coil current at the end of a run of `p` with `o`.
fn end_current(p: &Params, o: &RunOptions) -> (f64, Summary) {
    let out = vibrobot_core::run(
        &RunRequest {
            record: Some(p.t_end()),
            ..RunRequest::new(*p, *o)
        },
        None,
    )
    .unwrap();
    let current = *out
        .trajectory
        .unwrap()
        .column("current")
        .unwrap()
        .last()
        .unwrap();
    (current, out.summary)
}

/// `electromagnetic` held still by friction (f1 = f2 = 1000: the pull ½·i²·G stays below
/// f2·m·g = 2.5 kN) at 50 rad/s on a 1 Ω coil over 2.88 s.
fn held_coil(wave: f64) -> Params {
    params(
        "electromagnetic",
        &[
            ("f1", 1e3),
            ("f2", 1e3),
            ("omega", 50.0),
            ("R", 1.0),
            ("wave", wave),
            ("t_end", 2.88),
        ],
    )
}

#[test]
fn a_coil_held_still_follows_its_closed_form_current() {
    // Sine and pulse supplies: the current at the end equals the closed form to 1e-9 of it at
    // the default rtol 1e-10 (measured 2.7e-13 for the sine; 8.8e-16 for the pulse, whose
    // edges are events and whose pieces are exponentials), the energy balance to 1e-9
    // (measured 2.5e-12 and 6.5e-15).
    for wave in [0.0, 2.0] {
        let p = held_coil(wave);
        let exact = held_coil_current(&p, p.t_end());
        let (current, s) = end_current(&p, &event());
        assert_eq!((s.x1_end, s.x2_end), (0.0, 0.0), "held still");
        assert!(
            (current - exact).abs() < 1e-9 * exact.abs(),
            "wave {wave}: {current} vs {exact}"
        );
        assert!(s.energy_residual.abs() < 1e-9, "wave {wave}: {s:?}");
    }
}

// ---------------------------------------------------------------- known defects

/// Counts a `jumping` run's lift-offs decided where a foot comes to rest or reaches a holding
/// limit (any guard but the normal force's, 3), and the flights that start with the feet
/// below the ground (the body lower than the legs' free height).
struct LiftOffs {
    free_height: f64,
    at_rest: u32,
    below_ground: u32,
}

impl Observer<{ jumping::DIM }, jumping::Mode> for LiftOffs {
    fn event(&mut self, e: &Event<{ jumping::DIM }, jumping::Mode>) -> Flow {
        if e.to == jumping::Mode::Flight {
            self.at_rest += u32::from(e.guard != 3);
            self.below_ground += u32::from(e.x[jumping::Y] < self.free_height);
        }
        Flow::Continue
    }
}

#[test]
#[ignore = "known defect: a jumping lift-off decided at rest (Jumping::settle returning Flight at \
            the foot-rest or holding-limit guards) leaves the legs compressed: their elastic \
            energy c·δ²/2 is never booked and the flight starts with the feet below the ground"]
fn jumping_lift_off_decided_at_rest_books_the_legs_energy() {
    // The smallest case the property suite found: a 50 g body on frictionless legs leaning
    // back (φ = 1.77 rad). At t = 0.2526 s the sliding foot comes to rest (guard 0); held
    // still it would need a pull from the ground (N < 0), so `settle` returns Flight — with
    // the legs compressed by 1.8e-4 m (P = 0.029 N). The legs' energy c·δ²/2 = 2.6e-6 J
    // vanishes (lift-off at the normal-force guard books it as damping loss) and the energy
    // residual is 6.7e-5 of the energy put in, the same at every rtol from 1e-8 to 1e-14;
    // the flight starts with the feet 1.8e-4·sin φ below the ground. Required: the residual
    // within the 1e-6, and no flight starting below the ground.
    let p = params(
        "jumping",
        &[
            ("mass", 0.05),
            ("c", 164.75577642895854),
            ("leg", 0.0718717466275956),
            ("phi", 1.7693325444489019),
            ("phi1", -0.46109548871927153),
            ("F", 1.4676292278684366),
            ("omega", 60.01558784457936),
            ("xi", 0.0),
            ("ff", 0.0),
            ("fb", 0.0),
            ("y_0", -0.00031593025680934003),
            ("x2_0", -1.0),
            ("v2_0", -0.41649557129983583),
            ("vy_0", -0.2),
            ("t_end", 0.5),
        ],
    );
    let v = jumping::Values::from_params(&p);
    let mut lift_offs = LiftOffs {
        free_height: v.leg * v.phi.sin(),
        at_rest: 0,
        below_ground: 0,
    };
    let out = vibrobot_core::run::observe::<{ jumping::DIM }, 2, jumping::Jumping, _>(
        &RunRequest::new(p, adaptive(1e-12)),
        &mut lift_offs,
    )
    .unwrap();
    assert_eq!(lift_offs.below_ground, 0, "{} at rest", lift_offs.at_rest);
    assert!(
        out.summary.energy_residual.abs() < 1e-6,
        "{:e}",
        out.summary.energy_residual
    );
}

#[test]
fn an_unstable_time_step_ends_with_a_typed_error() {
    // Moreau–Jean treats the springs explicitly: stable while ω·dt < 2, here ω = √((c + c1)/μ)
    // = 114 rad/s with the paper's data and dt = 0.1 s, ω·dt = 11. The run used to be accepted
    // and grow about 1e12 per second (|v1| = 2.2e123 m/s at 10 s, reported as measured; by
    // 15 s an infinite energy residual). Now the step is refused before the run, naming dt and
    // the longest stable step 2/ω (no damping on the paper's data).
    let p = params("paper", &[("t_end", 15.0)]);
    let m = vibrobot_core::robots::two_mass::Mechanics::from_params(&p);
    let omega = ((m.c + m.c1) / m.reduced_mass()).sqrt();
    assert!((omega - 114.0).abs() < 1.0, "{omega}");
    let limit = p.robot().explicit_step_limit(&p).unwrap();
    assert!((limit.dt - 2.0 / omega).abs() <= 1e-15, "{limit:?}");
    match simulate(&p, &timestep(0.1)) {
        Err(SimError::Param(e)) => {
            let text = e.to_string();
            assert!(text.contains("`dt` = 0.1"), "{text}");
            assert!(text.contains("shorter than 0.0175"), "{text}");
            assert!(text.contains("front stop"), "{text}");
        }
        other => panic!("expected the step refused: {other:?}"),
    }
}

#[test]
fn a_time_step_of_half_the_drive_s_period_is_refused() {
    // A fresh-user review: soft springs (c = 1e-9, no stop) set no stability limit, and
    // dt = 0.7 s against the drive's 2π/30 = 0.209 s (ω·dt = 21) moved the platform +6.07 m
    // where `event` gives −0.238 m, exit 0. A step of half the drive's period or more samples
    // it at most twice a period: refused, naming the period; just under it, the run is
    // measured.
    let p = params("paper", &[("c", 1e-9), ("c1", 0.0), ("t_end", 5.0)]);
    let half = 0.5 * std::f64::consts::TAU / 30.0;
    match simulate(&p, &timestep(0.7)) {
        Err(SimError::Param(e)) => assert!(e.to_string().contains("0.2094"), "{e}"),
        other => panic!("expected a refusal: {other:?}"),
    }
    assert!(simulate(&p, &timestep(half)).is_err());
    assert!(simulate(&p, &timestep(0.99 * half)).is_ok());
}

#[test]
fn a_time_step_past_the_stability_limit_is_refused_and_one_within_it_stays_bounded() {
    // Every robot that time-steps, damped and not: a step 1e-4 longer than its limit
    // (`Robot::explicit_step_limit`, from `moreau_jean::stable_step`) is refused; at 0.9 of
    // it the run over 200 of its fastest periods ends finite, with the body and platform
    // within the box a run at a hundredth of the limit reaches, widened tenfold (a stable
    // but coarse step moves the motion, never by orders of magnitude).
    let cases: [(&str, &[(&str, f64)]); 8] = [
        ("paper", &[]),
        ("paper", &[("mu", 20.0), ("mu1", 200.0)]),
        ("two-sided", &[]),
        ("nonlinear", &[]),
        ("anisotropic", &[]),
        ("rotors", &[]),
        ("electromagnetic", &[]),
        ("electromagnetic", &[("R", 1e4), ("Linf", 1e-3)]),
    ];
    for (model, pairs) in cases {
        let p0 = params(model, pairs);
        let limit = p0.robot().explicit_step_limit(&p0).unwrap();
        let t_end = (200.0 * limit.dt).max(0.05);
        let mut all: Vec<(&str, f64)> = pairs.to_vec();
        all.push(("t_end", t_end));
        let p = params(model, &all);
        let limit = p.robot().explicit_step_limit(&p).unwrap();
        match simulate(&p, &timestep(limit.dt * 1.0001)) {
            Err(SimError::Param(e)) => assert!(e.to_string().contains("dt"), "{model}: {e}"),
            other => panic!("{model}: expected a refusal past {limit:?}: {other:?}"),
        }
        let fine = simulate(&p, &timestep(limit.dt / 100.0)).unwrap();
        let coarse = match simulate(&p, &timestep(limit.dt * 0.9)) {
            Ok(s) => s,
            // A cubic spring stiffens past the amplitude its limit is linearised at (the
            // tangent of `Mechanics::tangent_stiffness`): there the run may still blow up, and
            // must then end with a typed error saying where.
            Err(SimError::Run(e)) if model == "nonlinear" => {
                assert!(e.to_string().contains("t = "), "{e}");
                continue;
            }
            Err(e) => panic!("{model} at 0.9 of {limit:?}: {e}"),
        };
        for (name, v) in coarse.fields() {
            assert!(v.as_f64().is_finite(), "{model}: {name} = {v}");
        }
        let size = 1e-3 + fine.x1_end.abs().max(fine.x2_end.abs());
        for v in [coarse.x1_end, coarse.x2_end] {
            assert!(
                v.abs() < 10.0 * size,
                "{model}: {v} against {size}: {limit:?}"
            );
        }
    }
}

#[test]
fn a_half_wave_supply_s_current_follows_its_closed_form() {
    // The coil held still as in `a_coil_held_still_follows_its_closed_form_current`, with the
    // half-wave supply: the current at the end is off the closed form by 5.8e-7 of itself at
    // rtol 1e-10, two million times the sine's 2.7e-13 (the run rejects more steps than it
    // accepts); the error does not follow the tolerance (another held coil, 1.67 Ω at
    // 103 rad/s: 2.4e-4 of itself at rtol 1e-9, 6e-11 at 1e-10).
    // And the case the property suite found (the body moving for 0.87 s, then everything
    // stuck for 2 s): at rtol 1e-10 the current ends 3.1e-3 A (1.3e-3 of itself) off the run
    // at rtol 1e-13, the energy put in 0.020 J (1.6e-3) off, and the energy residual is
    // 1.35e-5 — at rtols 1e-9 and 1e-11 it is 7.7e-9 and 1.5e-10. Required: the current
    // within 1e-8 of the closed form, and the found case's residual within the 1e-6.
    let p = held_coil(1.0);
    let exact = held_coil_current(&p, p.t_end());
    let (current, _) = end_current(&p, &event());
    let found = params(
        "electromagnetic",
        &[
            ("m", 9.553267659179555),
            ("M", 0.6661534965135684),
            ("c", 787.4099810627607),
            ("c1", 17129.49840685963),
            ("mu", 3.303505963733966),
            ("delta", 0.13827927846360435),
            ("ratio", 0.9723777173966593),
            ("F", 7.688112543684628),
            ("omega", 102.99441972550584),
            ("xi", 1.2114589394920703),
            ("f1", 0.435383267820147),
            ("f2", 0.09616348450528069),
            ("x1_0", 0.3472311874728937),
            ("x2_0", 0.14993076371389713),
            ("R", 1.6736825974598335),
            ("L0", 0.10801895841789033),
            ("Linf", 0.03957105337901996),
            ("gap_scale", 0.0034308870857223967),
            ("s0", 0.3819280009638671),
            ("wave", 1.0),
            ("duty", 0.1),
            ("t_end", 2.8836423385926637),
        ],
    );
    let s = run(&found, &event());
    assert!(
        (current - exact).abs() < 1e-8 * exact.abs(),
        "{current} vs {exact}"
    );
    assert!(s.energy_residual.abs() < 1e-6, "{:e}", s.energy_residual);
}

#[test]
fn a_spring_too_soft_for_its_drive_keeps_its_motion() {
    // With c = 1e-30 N/m the relative motion's free frequency is Ω = √(c/μ) ≈ 2e-15 rad/s. The
    // closed form's constant part B/Ω² (≈ 1e30 m) cancelled a free mode of the same size and
    // took the whole motion with it: a stroke of [−4e-13, 0.057] m over 0.3 s, where the
    // adaptive path and c = 0 give [−3.499, 0.107] m. A spring whose Ω is under 1e-3 of the
    // drive's ω (`oscillator::MIN_FREQUENCY_RATIO`) now goes to the numeric path, which has no
    // limit at Ω → 0: the run is the same as c = 0's to 1e-9 m (the force c·u ≤ 4e-30 N is
    // below every tolerance), and so is the adaptive path at rtol 1e-12. A spring just above
    // the ratio (c = 0.01, Ω/ω = 6.8e-3) keeps its closed form, with no cancellation: it
    // agrees with the adaptive path to 1e-9 m.
    let run = |c: f64, o: &RunOptions| {
        let p = params("paper", &[("c", c), ("t_end", 0.3)]);
        simulate(&p, o).unwrap()
    };
    let event = RunOptions::default();
    let soft = run(1e-30, &event);
    let free = run(0.0, &event);
    let reference = run(1e-30, &adaptive(1e-12));
    assert!(soft.min_rel_disp < -3.49, "{soft:?}");
    for s in [&free, &reference] {
        assert!(
            (soft.min_rel_disp - s.min_rel_disp).abs() < 1e-9,
            "{soft:?}\n{s:?}"
        );
        assert!(
            (soft.max_rel_disp - s.max_rel_disp).abs() < 1e-9,
            "{soft:?}\n{s:?}"
        );
        assert!((soft.x2_end - s.x2_end).abs() < 1e-9, "{soft:?}\n{s:?}");
    }
    let closed = run(0.01, &event);
    let numeric = run(0.01, &adaptive(1e-12));
    assert!((closed.min_rel_disp - numeric.min_rel_disp).abs() < 1e-9);
    assert!((closed.x2_end - numeric.x2_end).abs() < 1e-9);
}

#[test]
fn a_friction_coefficient_of_1e300_is_refused_and_the_largest_allowed_holds_exactly() {
    // f1 = 1e300 used to run 8.7 million segments to an energy residual of 0.71, and 1e14
    // stopped with Zeno behaviour: the holding limit f1·(M + m)·g left the robot's forces of
    // tens of newtons as its round-off. Every friction coefficient is now at most 1e6
    // (`params::MAX_FRICTION`); past it, the message names the key and the bound.
    for (model, key) in [
        ("paper", "f1"),
        ("paper", "f2"),
        ("nonlinear", "f1s"),
        ("nonlinear", "f2s"),
        ("rotors", "ff1"),
        ("anisotropic", "fb2"),
        ("jumping", "ff"),
        ("jumping", "fb"),
    ] {
        let err = Params::of(model)
            .unwrap()
            .with_values(&[(key, 1e300)])
            .err()
            .unwrap_or_else(|| panic!("{model}: {key} = 1e300 accepted"));
        let text = err.to_string();
        assert!(text.contains(key) && text.contains("[0, 1e6]"), "{text}");
    }
    // At the bound the platform is held throughout, x2 exactly 0, and the run is the same as
    // at 1e3 (both hold it; the body's motion does not depend on how firmly): the same events,
    // the body's end within round-off (measured 1.1e-16 m: the guards' sums hold the limit).
    let held = |f1: f64| simulate(&params("paper", &[("f1", f1)]), &RunOptions::default());
    let (at_bound, firm) = (held(1e6).unwrap(), held(1e3).unwrap());
    assert_eq!(at_bound.x2_end, 0.0);
    assert_eq!(at_bound.stick_fraction, 1.0);
    assert_eq!(
        (at_bound.impacts, at_bound.segments),
        (firm.impacts, firm.segments)
    );
    assert!(
        (at_bound.x1_end - firm.x1_end).abs() < 1e-14,
        "{at_bound:?}\n{firm:?}"
    );
    assert!((at_bound.min_rel_disp - firm.min_rel_disp).abs() < 1e-14);
    assert!(at_bound.energy_residual.abs() < 1e-12, "{at_bound:?}");
}

#[test]
fn masses_past_a_trillion_apart_and_a_jumper_below_the_ground_are_refused() {
    // A fresh-user review: m = 1e17 kg on M = 5.5 kg ran for minutes to a step limit (the
    // contact decisions in round-off), time-stepping to a negative friction loss; `jumping`
    // with y_0 = -1 m started the body below the ground and reported 40.67 m/s. Both are
    // refused, naming the key; at 1e11 apart the run ends measured and finite.
    for (model, pairs, key) in [
        ("paper", &[("m", 1e17)][..], "`m`"),
        ("electromagnetic", &[("M", 1e13), ("m", 1e-1)][..], "`M`"),
        ("jumping", &[("y_0", -1.0)][..], "`y_0`"),
    ] {
        let p = Params::of(model).unwrap().with_values(pairs).unwrap();
        let err = simulate(&p, &RunOptions::default()).unwrap_err();
        assert!(
            matches!(err, SimError::Param(_)) && err.to_string().contains(key),
            "{model}: {err}"
        );
    }
    let heavy = run(
        &params("paper", &[("m", 5.5e11), ("t_end", 1.0)]),
        &RunOptions::default(),
    );
    for (name, v) in heavy.fields() {
        assert!(v.as_f64().is_finite(), "{name} = {v}");
    }
}

#[test]
fn without_a_drive_its_work_is_exactly_zero() {
    // Issue: with F = 0, `drive_work` came out up to 3.9e-9 J instead of 0. A robot moving from
    // a start (the body launched at 1 m/s, friction and stops acting), damped and not, on
    // every method: the work of a zero force is exactly 0.0, and so is the efficiency.
    for (model, pairs) in [
        ("paper", &[("F", 0.0), ("v1_0", 1.0)][..]),
        (
            "two-sided",
            &[("F", 0.0), ("v1_0", 1.0), ("mu", 5.0), ("mu1", 50.0)][..],
        ),
        ("nonlinear", &[("F", 0.0), ("v1_0", 1.0)][..]),
        ("anisotropic", &[("F", 0.0), ("v1_0", 1.0)][..]),
        ("electromagnetic", &[("F", 0.0), ("v1_0", 1.0)][..]),
    ] {
        let p = params(model, &[pairs, &[("t_end", 2.0)]].concat());
        for o in [RunOptions::default(), adaptive(1e-10), timestep(1e-5)] {
            let s = run(&p, &o);
            assert_eq!(s.drive_work, 0.0, "{model} {}: {s:?}", o.method.name());
            assert!(s.friction_loss > 0.0, "{model}: the robot moved: {s:?}");
        }
    }
}
