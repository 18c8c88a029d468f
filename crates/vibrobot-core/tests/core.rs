//! Reference problems with known answers, cross-method agreement and convergence.
//!
//! Every test states the number it expects and where that number comes from.

mod common;

/// Event-driven with numeric (DOP853) segments only.
use common::adaptive as event;
use common::timestep;

use vibrobot_core::hybrid::friction::Contact;
use vibrobot_core::hybrid::integrate::EventDriven;
use vibrobot_core::hybrid::model::{Guards, HybridModel};
use vibrobot_core::hybrid::observe::{Event, Flow, Observer, Piece};
use vibrobot_core::robots::two_mass::{Mechanics, TwoMass, DIM};
use vibrobot_core::robots::two_mass::{Mode, G_REAR, G_SPRING, V2, X2};
use vibrobot_core::run::RunRequest;
use vibrobot_core::{Method, Params, RunOptions, SimError, Summary};

/// The typed values of a two-mass robot's parameters.
fn mech(p: &Params) -> Mechanics {
    Mechanics::from_params(p)
}

/// A run of a two-mass robot, observed by `observer` (the model's states and events).
fn simulate<O: Observer<DIM, Mode>>(
    p: &Params,
    o: &RunOptions,
    observer: &mut O,
) -> Result<Summary, SimError> {
    simulate_with_stats(p, o, observer).map(|(s, _)| s)
}

/// As [`simulate`], with the integrator's statistics.
fn simulate_with_stats<O: Observer<DIM, Mode>>(
    p: &Params,
    o: &RunOptions,
    observer: &mut O,
) -> Result<(Summary, vibrobot_core::hybrid::integrate::RunStats), SimError> {
    let request = RunRequest::new(*p, *o);
    vibrobot_core::run::observe::<DIM, 2, TwoMass, O>(&request, observer)
        .map(|out| (out.summary, out.stats))
}

/// Event-driven with closed-form segments (the default).
fn closed() -> RunOptions {
    RunOptions::default()
}

/// Both event-driven paths, named, for tests that must hold for each.
fn both_paths() -> [(&'static str, RunOptions); 2] {
    [("closed form", closed()), ("numeric", event(1e-12))]
}

fn params(pairs: &[(&str, f64)]) -> Params {
    let mut p = Params::default();
    for (k, v) in pairs {
        p.set(k, *v).unwrap();
    }
    p
}

fn run(p: &Params, o: &RunOptions) -> Summary {
    simulate(p, o, &mut ()).unwrap()
}

/// Collects every event.
#[derive(Default)]
struct Events(Vec<Event<7, Mode>>);
impl Observer<7, Mode> for Events {
    fn event(&mut self, e: &Event<7, Mode>) -> Flow {
        self.0.push(*e);
        Flow::Continue
    }
}

// ---------------------------------------------------------------- the paper's base case

#[test]
fn base_case_matches_the_independent_reference() {
    for (path, o) in both_paths() {
        // MODEL-NOTES.md: three independent methods give x2(5 s) = −0.0320523 m for equation (8)
        // with the paper's input data, and x1 − x2 between about −4.56 m and +0.90 m.
        let s = run(&Params::default(), &o);
        assert!(
            (s.x2_end - (-0.0320523)).abs() < 1e-6,
            "{path}: x2(5) = {}",
            s.x2_end
        );
        assert!(
            (s.min_rel_disp - (-4.56)).abs() < 0.01,
            "{}",
            s.min_rel_disp
        );
        assert!((s.max_rel_disp - 0.90).abs() < 0.01, "{}", s.max_rel_disp);
        // Mean speed x2(5)/5 = −0.0064 m/s (model notes).
        assert!((s.mean_speed - (-0.0064)).abs() < 5e-5);
    }
}

#[test]
fn base_case_energy_balances() {
    for (path, o) in both_paths() {
        // Work of the drive = friction + damping losses + change of mechanical energy, to the
        // integration tolerance: residual below 1e-6 of the drive's work at the default rtol.
        let s = run(&Params::default(), &o);
        assert!(s.drive_work > 1.0, "{}", s.drive_work);
        assert!(
            s.energy_residual.abs() < 1e-6,
            "{path}: {}",
            s.energy_residual
        );
    }
}

#[test]
fn base_case_event_counts_are_pinned() {
    for (path, o) in both_paths() {
        // Snapshot of the event structure of the base case (robust to round-off: counts only).
        let (s, stats) = simulate_with_stats(&Params::default(), &o, &mut ()).unwrap();
        assert_eq!(
            (s.impacts, s.segments, stats.events + 1),
            (27, 167, 167),
            "{path}"
        );
    }
}

#[test]
fn tightening_rtol_converges_as_the_tolerance_implies() {
    // A tolerance-proportional method: the global error is C·rtol with C of the order of the
    // state's scale (|x1 − x2| reaches 4.6 m). Tightening rtol by 100 must change x2(5 s) by
    // less than 10·rtol·4.6 m, and the changes must shrink with rtol.
    let p = Params::default();
    let x = |r: f64| run(&p, &event(r)).x2_end;
    let (a, b, c) = (x(1e-8), x(1e-10), x(1e-12));
    assert!((a - b).abs() < 10.0 * 1e-8 * 4.6, "{}", (a - b).abs());
    assert!((b - c).abs() < 10.0 * 1e-10 * 4.6, "{}", (b - c).abs());
    assert!((b - c).abs() < (a - b).abs());
}

#[test]
fn event_driven_and_time_stepping_agree() {
    // Moreau–Jean is of first order across contact transitions: each transition inside a step
    // leaves an O(dt) error whose sign depends on where in the step it falls, so the error is
    // bounded by C·dt but not monotone in dt (measured here: 8.1e-5, 2.1e-4, 4.8e-5 relative at
    // dt = 4e-6, 1e-6, 2.5e-7 s, i.e. at most 210·dt). Required: inside the first-order envelope
    // 1000·dt at every dt, and better than 1e-4 relative at the finest dt = 2.5e-7 s.
    let p = Params::default();
    let reference = run(&p, &event(1e-12)).x2_end;
    for dt in [4e-6, 1e-6, 2.5e-7] {
        let e = ((run(&p, &timestep(dt)).x2_end - reference) / reference).abs();
        assert!(e < 1000.0 * dt, "relative difference {e:e} at dt = {dt:e}");
        if dt == 2.5e-7 {
            assert!(e < 1e-4, "relative difference {e:e} at dt = {dt:e}");
        }
    }
}

#[test]
fn time_stepping_keeps_stuck_contacts_exactly_at_rest() {
    // The held-platform case under Moreau–Jean: the exact impulse solver gives v2 = 0 exactly.
    let (p, _) = held_platform(&[("delta", 1.0), ("t_end", 0.5)]);
    let s = run(&p, &timestep(1e-4));
    assert_eq!((s.x2_end, s.v2_end, s.stick_fraction), (0.0, 0.0, 1.0));
}

// ---------------------------------------------------------------- closed-form problems

#[test]
fn free_two_body_oscillation_matches_closed_form() {
    for (path, o) in both_paths() {
        // No friction, no drive, no stop reached: the relative coordinate oscillates at
        // Ω = √(c·(1/m + 1/M)) and the centre of mass stays put:
        //   u(t) = u0·cos(Ωt),  x2(t) = −m/(m + M)·(u(t) − u0).
        let (u0, t_end) = (0.01, 3.0);
        let p = params(&[
            ("f1", 0.0),
            ("f2", 0.0),
            ("F", 0.0),
            ("x1_0", u0),
            ("delta", 1.0),
            ("t_end", t_end),
        ]);
        let s = run(&p, &o);
        let omega = (mech(&p).c * (1.0 / mech(&p).m + 1.0 / mech(&p).big_m)).sqrt();
        let u = u0 * (omega * t_end).cos();
        let x2 = -mech(&p).m / (mech(&p).m + mech(&p).big_m) * (u - u0);
        // Tolerance: rtol = 1e-12 with the absolute scale Δ = 1 m over about ten oscillations; the
        // global error stays within 100 local tolerances (measured: 1.3e-11 m in u and in x2).
        let du = s.x1_end - s.x2_end - u;
        assert!(du.abs() < 1e-10, "{path}: {du}");
        assert!((s.x2_end - x2).abs() < 1e-10, "{}", s.x2_end - x2);
        assert_eq!(s.impacts, 0);
    }
}

/// Body on a platform held by strong ground friction, no body friction, drive F·sin(ωt) from
/// rest: m·ü = −c·u + F·sin(ωt), u(0) = u̇(0) = 0, so
/// u(t) = A·(sin ωt − (ω/ω0)·sin ω0·t), A = F/(m·(ω0² − ω²)), ω0 = √(c/m).
fn held_platform(extra: &[(&str, f64)]) -> (Params, impl Fn(f64) -> f64) {
    let mut pairs = vec![("f1", 100.0), ("f2", 0.0), ("F", 1.0), ("omega", 10.0)];
    pairs.extend_from_slice(extra);
    let p = params(&pairs);
    let (w, w0) = (p.drive("omega"), (mech(&p).c / mech(&p).m).sqrt());
    let a = p.drive("F") / (mech(&p).m * (w0 * w0 - w * w));
    (p, move |t: f64| {
        a * ((w * t).sin() - w / w0 * (w0 * t).sin())
    })
}

#[test]
fn held_platform_oscillator_matches_closed_form_and_never_moves() {
    for (path, o) in both_paths() {
        // Closed form above; the platform's holding force stays below b2 = 100·5.75·9.81 N, so it
        // must stay at exactly x2 = 0 with exactly zero velocity, at every recorded instant.
        let (p, u) = held_platform(&[("delta", 1.0), ("t_end", 2.0)]);
        struct Still(bool);
        impl Observer<7, Mode> for Still {
            fn piece<P: Piece<7>>(&mut self, mode: Mode, piece: &P) -> Flow {
                let mut x = [0.0; 7];
                piece.eval(0.5 * (piece.t0() + piece.t1()), &mut x);
                self.0 &= mode.ground == Contact::Stick
                    && x[X2] == 0.0
                    && x[V2] == 0.0
                    && piece.x1()[X2] == 0.0;
                Flow::Continue
            }
        }
        let mut still = Still(true);
        let s = simulate(&p, &o, &mut still).unwrap();
        assert!(still.0, "{path}: the platform crept");
        assert_eq!((s.x2_end, s.v2_end, s.stick_fraction), (0.0, 0.0, 1.0));
        assert!((s.x1_end - u(2.0)).abs() < 1e-11, "{}", s.x1_end - u(2.0));
    }
}

#[test]
fn stuck_platform_under_a_drive_below_the_friction_bound_stays_at_zero() {
    for (path, o) in both_paths() {
        // Paper's robot with F = 2 N: the platform's holding force (about m·ω²·|u| + b12 ≈ 4 N) stays
        // below b2 = 0.17·5.75·9.81 = 9.59 N, so x2 is exactly 0 throughout and at the end.
        let p = params(&[("F", 2.0)]);
        let s = run(&p, &o);
        assert_eq!(
            (s.x2_end, s.v2_end, s.stick_fraction, s.mean_speed),
            (0.0, 0.0, 1.0, 0.0),
            "{path}"
        );
        assert!(
            s.max_rel_disp > 0.005,
            "the body did move: {}",
            s.max_rel_disp
        );
    }
}

#[test]
fn a_drive_below_the_body_breakaway_force_moves_nothing_and_costs_one_evaluation() {
    // The body is held by friction up to b12 = f2·m·g = 0.17·0.25·9.81 = 0.416925 N; at rest
    // with u = 0 its holding force is the drive alone, F·sin θ. Below that bound nothing ever
    // moves, on both paths. The stuck body's guards b12 ∓ F·sin θ never come closer to zero
    // than b12 − F, which the closed form sees from the start: its one segment ends at t_end
    // after the single evaluation at its start, however close F is to the bound.
    for f in [0.1, 0.41, 0.4169] {
        let p = params(&[("F", f)]);
        for (path, o) in both_paths() {
            let (s, stats) = simulate_with_stats(&p, &o, &mut ()).unwrap();
            assert_eq!(
                (s.x1_end, s.x2_end, s.segments, s.max_rel_disp),
                (0.0, 0.0, 1, 0.0),
                "{path}, F = {f}"
            );
            if path == "closed form" {
                assert_eq!(stats.closed_form_evals, 1, "F = {f}");
            }
        }
    }
    // Just above the bound the body breaks away once per period: 97 segments, the same on
    // both paths.
    let p = params(&[("F", 0.416926)]);
    let [on_closed, on_numeric] = both_paths().map(|(_, o)| run(&p, &o));
    assert_eq!((on_closed.segments, on_numeric.segments), (97, 97));
    assert!((on_closed.max_rel_disp - on_numeric.max_rel_disp).abs() < 1e-12);
    // With the spring preloaded (u0 = x1_0 = 2 mm, c·u0 = 0.2 N) the holding force
    // T12 = 0.2 − F·sin θ is no longer centred on zero. For F = 0.1 N it stays inside ±b12:
    // nothing moves, one evaluation. For F = 0.3 N it reaches +b12 = 0.417 N where
    // sin θ = −0.72, in the first period, and the body breaks away, while the other guard,
    // b12 + T12 ≥ b12 + 0.2 − 0.3 > 0, is never followed. Both paths agree on all that follows.
    let held = params(&[("F", 0.1), ("x1_0", 0.002)]);
    let (s, stats) = simulate_with_stats(&held, &closed(), &mut ()).unwrap();
    assert_eq!((s.x1_end, s.x2_end, s.segments), (0.002, 0.0, 1));
    assert_eq!(stats.closed_form_evals, 1);
    let p = params(&[("F", 0.3), ("x1_0", 0.002)]);
    let [on_closed, on_numeric] = both_paths().map(|(_, o)| run(&p, &o));
    assert!(
        on_closed.segments > 10,
        "the body moves: {}",
        on_closed.segments
    );
    assert_eq!(on_closed.segments, on_numeric.segments);
    assert!((on_closed.x1_end - on_numeric.x1_end).abs() < 1e-9);
    assert!((on_closed.x2_end - on_numeric.x2_end).abs() < 1e-9);
}

#[test]
fn block_slides_to_rest_exactly() {
    for (path, o) in both_paths() {
        // Platform and body launched together at v0 = 1 m/s, no drive, the body held by f2 = 0.5:
        // the pair decelerates at f1·g, stops at t* = v0/(f1·g) = 0.599640... s after
        // d = v0²/(2·f1·g) = 0.299820... m, and stays there exactly.
        let p = params(&[
            ("F", 0.0),
            ("f2", 0.5),
            ("v1_0", 1.0),
            ("v2_0", 1.0),
            ("t_end", 1.0),
        ]);
        let mut events = Events::default();
        let s = simulate(&p, &o, &mut events).unwrap();
        let a = mech(&p).f1 * mech(&p).g;
        let (t_stop, d) = (1.0 / a, 1.0 / (2.0 * a));
        assert!((s.x2_end - d).abs() < 1e-12, "{path}: {}", s.x2_end - d);
        assert_eq!(s.v2_end, 0.0);
        assert_eq!(events.0.len(), 1, "{path}");
        assert!(
            (events.0[0].t - t_stop).abs() < 1e-12,
            "{}",
            events.0[0].t - t_stop
        );
        assert_eq!(events.0[0].to.ground, Contact::Stick);
    }
}

// ---------------------------------------------------------------- event location

/// First root of `g` after `t_from`: scan a grid of `1e-5 s`, then bisect to the last bit.
fn grid_bisection(g: impl Fn(f64) -> f64, t_from: f64, t_to: f64) -> f64 {
    let n = ((t_to - t_from) / 1e-5) as usize;
    for i in 0..n {
        let (a, b) = (t_from + i as f64 * 1e-5, t_from + (i + 1) as f64 * 1e-5);
        if g(a) < 0.0 && g(b) >= 0.0 {
            let (mut a, mut b) = (a, b);
            for _ in 0..200 {
                let m = 0.5 * (a + b);
                if m <= a || m >= b {
                    break;
                }
                if g(m) >= 0.0 {
                    b = m
                } else {
                    a = m
                }
            }
            return b;
        }
    }
    panic!("no root on the grid");
}

#[test]
fn engagement_time_matches_bisection_on_the_closed_form() {
    for (path, o) in both_paths() {
        // Held-platform oscillator with the stop at gap = 0.5·0.02 = 0.01 m: the first engagement
        // is the first root of u(t) − gap, found here by a 1e-5 s grid and bisection on the closed
        // form. The integrator must place it within 1e-12 s.
        let (p, u) = held_platform(&[("delta", 0.02), ("ratio", 0.5), ("t_end", 1.0)]);
        let gap = mech(&p).gap();
        let expected = grid_bisection(|t| u(t) - gap, 0.0, 1.0);
        let mut events = Events::default();
        simulate(&p, &o, &mut events).unwrap();
        let first = events
            .0
            .iter()
            .find(|e| e.guard == G_SPRING)
            .expect("an engagement");
        assert!(first.to.stop != vibrobot_core::robots::two_mass::Stop::Open);
        assert!(
            (first.t - expected).abs() < 1e-12,
            "{path}: located {} expected {} diff {:e}",
            first.t,
            expected,
            first.t - expected
        );
    }
}

/// Bisection for a sign change of `g` in `[a, b]` (`g(a)` and `g(b)` of opposite signs).
fn bisect(g: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let ga_neg = g(a) < 0.0;
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        if (g(m) < 0.0) == ga_neg {
            a = m
        } else {
            b = m
        }
    }
    b
}

/// The stop positions of a grazing test beyond (> 0) and short of (< 0) the body's extremum,
/// m, and the tolerance on the switches' times, s, for each path: the closed form resolves
/// grazes down to 1e-12 m within 1e-9 s, DOP853 to 1e-10 m within 1e-6 s.
fn grazes(path: &str) -> (&'static [f64], f64) {
    if path == "closed form" {
        (&[1e-9, 1e-10, 1e-12, -1e-12, -1e-10, -1e-9], 1e-9)
    } else {
        (&[1e-9, 1e-10, -1e-10, -1e-9], 1e-6)
    }
}

/// A stop `excess` beyond the extremum at `t_peak` of a guard `g` (`g(t_peak)` = `excess`
/// past the stop) gives two `switches` at the roots of `g` around `t_peak` that bisection on
/// the closed form finds (within `tol`); a stop short of the extremum gives none. The body is
/// beyond the stop for about 2·√(2·excess/|ü|).
fn assert_graze(
    path: &str,
    excess: f64,
    tol: f64,
    switches: &[f64],
    g: impl Fn(f64) -> f64,
    t_peak: f64,
) {
    if excess < 0.0 {
        assert!(
            switches.is_empty(),
            "{path}, excess {excess:e}: {switches:?}"
        );
        return;
    }
    let half = 10.0 * (2.0 * excess / 2.0f64).sqrt().max(1e-7);
    let expected = [
        bisect(&g, t_peak - half, t_peak),
        bisect(&g, t_peak, t_peak + half),
    ];
    assert_eq!(switches.len(), 2, "{path}, excess {excess:e}: {switches:?}");
    for (got, want) in switches.iter().zip(expected) {
        assert!(
            (got - want).abs() < tol,
            "{path}, excess {excess:e}: {got} vs {want}"
        );
    }
}

#[test]
fn grazing_contacts_are_caught_by_both_paths() {
    // Put the stop `excess` below the first maximum of u(t): the body is beyond the gap for only
    // about 2·√(2·excess/|ü|) (6e-5 s at 1e-9 m, 2e-6 s at 1e-12 m). Both crossings must be
    // found at the roots of u(t) − gap that bisection on the closed form gives, and a stop
    // `excess` above the maximum must give no event.
    let (p0, u) = held_platform(&[("delta", 1.0), ("t_end", 1.0)]);
    // First maximum: first root of u̇, by bisection on a difference quotient of the closed form.
    let du = |t: f64| -(u(t + 1e-7) - u(t - 1e-7));
    let t_max = grid_bisection(du, 0.01, 1.0);
    let u_max = u(t_max);
    for (path, o) in both_paths() {
        let (excesses, tol) = grazes(path);
        for &excess in excesses {
            let mut p = p0;
            let ratio = mech(&p).ratio;
            p.set("delta", (u_max - excess) / ratio).unwrap();
            p = p.with_t_end(t_max + 0.01);
            let gap = mech(&p).gap();
            let mut events = Events::default();
            simulate(&p, &o, &mut events).unwrap();
            let spring: Vec<f64> = events
                .0
                .iter()
                .filter(|e| e.guard == G_SPRING)
                .map(|e| e.t)
                .collect();
            assert_graze(path, excess, tol, &spring, |t| u(t) - gap, t_max);
        }
    }
}

#[test]
fn closed_form_and_numeric_agree_on_the_base_case() {
    // Two independent solutions of the same segments: the closed form, and DOP853 at rtol 1e-12
    // (itself within 3e-12 m of rtol 1e-10's answer). Required: 1e-9 m on x2(5 s).
    paths_agree(&Params::default());
}

/// The closed form and DOP853 at rtol 1e-12 on `p`: 1e-9 m on x2 at `t_end`, the same impacts
/// and segments, and the closed form's energy balance exact up to round-off (1e-12 of the
/// drive's work).
fn paths_agree(p: &Params) {
    let (a, b) = (run(p, &closed()), run(p, &event(1e-12)));
    assert!(
        (a.x2_end - b.x2_end).abs() < 1e-9,
        "{} vs {}",
        a.x2_end,
        b.x2_end
    );
    assert_eq!((a.impacts, a.segments), (b.impacts, b.segments));
    assert!(a.energy_residual.abs() < 1e-12, "{}", a.energy_residual);
}

/// A property-test runner of `cases` cases from a fixed seed: the same points on every run.
fn deterministic_runner(cases: u32) -> proptest::test_runner::TestRunner {
    use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
    TestRunner::new_with_rng(
        Config {
            cases,
            ..Config::default()
        },
        TestRng::deterministic_rng(RngAlgorithm::ChaCha),
    )
}

#[test]
fn closed_form_and_numeric_agree_on_random_parameters() {
    // Property test with a fixed seed: 24 parameter points across the design space, 1 s each,
    // damping included; the two paths must agree to 1e-9 m on x2 and find the same events.
    use proptest::prelude::*;
    let mut runner = deterministic_runner(24);
    let point = (
        20.0..300.0f64,
        10.0..60.0f64,
        0.0..2.0f64,
        0.0..2.0f64,
        0.05..0.5f64,
        0.05..0.5f64,
        50.0..500.0f64,
        500.0..5000.0f64,
    );
    runner
        .run(&point, |(force, omega, mu, mu1, f1, f2, c, c1)| {
            let p = params(&[
                ("F", force),
                ("omega", omega),
                ("mu", mu),
                ("mu1", mu1),
                ("f1", f1),
                ("f2", f2),
                ("c", c),
                ("c1", c1),
                ("t_end", 1.0),
            ]);
            let (a, b) = (run(&p, &closed()), run(&p, &event(1e-12)));
            prop_assert!(
                (a.x2_end - b.x2_end).abs() < 1e-9,
                "{:?}: {} vs {}",
                p,
                a.x2_end,
                b.x2_end
            );
            prop_assert_eq!(a.segments, b.segments);
            Ok(())
        })
        .unwrap();
}

#[test]
fn near_resonance_the_closed_form_gives_way_to_numeric_segments() {
    // The base case's platform-sliding, disengaged mode is undamped with
    // Ω² = c(m + M)/(mM) = 100·5.75/1.375 = 418.18 rad²/s². Driven within a relative detuning
    // of 10⁻³ of it, its closed form would cancel terms up to Q = Ω²/|Ω² − ω²| times the motion
    // (at 10⁻⁶, a million): the sign of a contact breaking away, decided at the probe time,
    // becomes round-off, and the run fired up to 15 events that are not there (x2 off by up to
    // 4.5e-7 m over 6.1 s). Those modes are now integrated numerically. Reference: DOP853 at
    // rtol 1e-14; the event path at rtol 1e-13 must find the same events and x2 within 1e-9 m
    // (the two numeric tolerances agree to 7e-11 m here). Outside the band the closed form
    // runs every mode (one step per segment) and agrees as well.
    let w2 = 100.0 * 5.75 / (0.25 * 5.5);
    for (detune, numeric_inside) in [
        (-1.22e-6, true),
        (1.22e-6, true),
        (-1e-5, true),
        (1e-4, true),
        (-3e-4, true),
        (3e-3, false),
        (-3e-3, false),
    ] {
        let omega = f64::sqrt(w2 * (1.0 - detune));
        let p = params(&[("omega", omega), ("t_end", 6.145072804773001)]);
        let mut tight = event(1e-13);
        if let Method::EventDriven(e) = &mut tight.method {
            e.closed_form = true;
        }
        let (a, stats) = simulate_with_stats(&p, &tight, &mut ()).unwrap();
        let b = run(&p, &event(1e-14));
        assert_eq!(a.segments, b.segments, "detuning {detune}");
        assert!(
            (a.x2_end - b.x2_end).abs() < 1e-9,
            "detuning {detune}: {} vs {}",
            a.x2_end,
            b.x2_end
        );
        assert_eq!(
            stats.steps > stats.segments,
            numeric_inside,
            "detuning {detune}: {} steps over {} segments",
            stats.steps,
            stats.segments
        );
    }
}

#[test]
fn without_ground_friction_the_centre_of_mass_stays_put() {
    // f1 = 0: no external horizontal force, so from rest m·x1 + M·x2 = 0 for all time. The
    // platform's and the body's sliding velocities are then proportional and reach zero at the
    // same instant; the closed form once took the second as a degenerate start, left the mode
    // a probe later and snapped a velocity that had drifted, losing momentum at every
    // reversal (m·x1 + M·x2 = 4e-9 kg·m after 0.62 s here, 1.7e-6 m of x2 after 3 s
    // elsewhere). Required: the invariant to 1e-12 kg·m on both paths, and x2 to 1e-9 m.
    let p = params(&[
        ("m", 0.3072344338447921),
        ("M", 1.0627096610032445),
        ("c", 1578.9913721525281),
        ("c1", 0.0),
        ("delta", 0.18265868277346442),
        ("ratio", 0.33610430779496325),
        ("F", 95.03499197136887),
        ("omega", 3.070983462995235),
        ("f1", 0.0),
        ("f2", 0.038501921176264935),
        ("t_end", 0.6230200340058571),
    ]);
    // Both contacts frictionless too (f2 = 0), over 48.6 s: a contact whose transition leaves
    // the mode as it was must not end segment after segment at the same instant (it once
    // stopped at t = 0 with "Zeno behaviour").
    let frictionless = params(&[
        ("m", 1.3823034250566313),
        ("M", 0.7209163479475816),
        ("c", 7.681371459496018),
        ("c1", 140.95135400020905),
        ("mu1", 0.005994678012194162),
        ("delta", 0.0195804041905712),
        ("ratio", 0.8344452246611238),
        ("F", 0.06772718230151785),
        ("omega", 16.004052786252682),
        ("f1", 0.0),
        ("f2", 0.0),
        ("t_end", 48.59428914896923),
    ]);
    for p in [p, frictionless] {
        let runs = both_paths().map(|(name, o)| (name, run(&p, &o)));
        for (name, s) in &runs {
            let centre = mech(&p).m * s.x1_end + mech(&p).big_m * s.x2_end;
            assert!(centre.abs() < 1e-12, "{name}: m·x1 + M·x2 = {centre:e}");
        }
        let (a, b) = (&runs[0].1, &runs[1].1);
        assert!(
            (a.x2_end - b.x2_end).abs() < 1e-9,
            "{} vs {}",
            a.x2_end,
            b.x2_end
        );
    }
}

#[test]
fn a_free_body_with_no_drive_and_no_spring_slides_to_rest() {
    // F = 0, c = 0: the body, started at 1 m/s, slides on the platform, hits the stop and
    // comes to rest with the platform; the stop is conservative and undamped, so friction
    // takes all of the initial kinetic energy m·v²/2 = 0.125 J. The energy quadratures once
    // had a tolerance scale of F + c·Δ = 0, and the numeric path failed at t = 0.
    let p = params(&[("F", 0.0), ("c", 0.0), ("v1_0", 1.0)]);
    for (name, o) in both_paths() {
        let s = run(&p, &o);
        assert!(
            (s.friction_loss - 0.125).abs() < 1e-9,
            "{name}: friction loss {}",
            s.friction_loss
        );
    }
}

// ---------------------------------------------------------------- failures are reported

/// A ball dropped from height 1 m bouncing with restitution e: impact times form a geometric
/// series, t1 = √(2/g), t_{k+1} − t_k = 2·e^k·t1, accumulating at t∞ = t1·(1 + 2e/(1 − e)).
struct Ball {
    e: f64,
}
impl HybridModel<2> for Ball {
    type Mode = Flight;
    fn rhs(&self, _t: f64, x: &[f64; 2], _m: Flight, dx: &mut [f64; 2]) {
        *dx = [x[1], -9.81];
    }
    fn guards(&self, _t: f64, x: &[f64; 2], dx: &[f64; 2], _m: Flight, out: &mut Guards) {
        out.len = 0;
        out.push(x[0], dx[0]);
    }
    fn initial_mode(&self, _t: f64, _x: &mut [f64; 2]) -> Flight {
        Flight
    }
    fn transition(&self, _t: f64, x: &mut [f64; 2], _m: Flight, _g: usize) -> Flight {
        x[0] = 0.0;
        x[1] *= -self.e;
        Flight
    }
    fn max_step(&self, _m: Flight) -> f64 {
        0.05
    }
    fn abs_scale(&self) -> [f64; 2] {
        [1.0, 1.0]
    }
}
#[derive(Clone, Copy, Debug, PartialEq)]
struct Flight;
impl std::fmt::Display for Flight {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("flight")
    }
}

#[test]
fn bouncing_ball_impacts_form_a_geometric_series_then_zeno_is_reported() {
    let e = 0.5;
    let t1 = (2.0 / 9.81f64).sqrt();
    let t_inf = t1 * (1.0 + 2.0 * e / (1.0 - e));
    #[derive(Default)]
    struct Times(Vec<f64>);
    impl Observer<2, Flight> for Times {
        fn event(&mut self, ev: &Event<2, Flight>) -> Flow {
            self.0.push(ev.t);
            Flow::Continue
        }
    }
    let mut times = Times::default();
    let ed = EventDriven {
        rtol: 1e-12,
        ..EventDriven::default()
    };
    let result = ed.run(&Ball { e }, 0.0, [1.0, 0.0], 2.0 * t_inf, &mut times);
    // The first impacts: t_k = t1·(1 + 2·Σ_{j<k} e^j).
    let mut expected = t1;
    for (k, t) in times.0.iter().take(10).enumerate() {
        assert!(
            (t - expected).abs() < 1e-11,
            "impact {k}: {t} vs {expected}"
        );
        expected += 2.0 * t1 * e.powi(k as i32 + 1);
    }
    match result {
        Err(vibrobot_core::error::RunError::Zeno { t, .. }) => {
            assert!((t - t_inf).abs() < 1e-9, "Zeno at {t}, expected {t_inf}")
        }
        other => panic!("expected a Zeno error, got {other:?}"),
    }
}

#[test]
fn invalid_options_are_rejected_with_their_name() {
    let p = Params::default();
    for (o, name) in [
        (event(0.0), "rtol"),
        (event(f64::NAN), "rtol"),
        (timestep(-1.0), "dt"),
        (timestep(10.0), "dt"),
    ] {
        let e = simulate(&p, &o, &mut ()).unwrap_err().to_string();
        assert!(e.contains(&format!("`{name}`")), "{e}");
    }
    let o = RunOptions {
        steady_periods: Some(1000),
        ..RunOptions::default()
    };
    let e = simulate(&p, &o, &mut ()).unwrap_err().to_string();
    assert!(e.contains("steady-periods"), "{e}");
}

#[test]
fn steady_speed_uses_the_last_whole_periods() {
    // With N periods requested, steady speed = (x2(t_end) − x2(t_end − N·T)) / (N·T); check it
    // against two runs: one to t_end − N·T and one to t_end.
    let p = Params::default();
    let n = 4;
    let o = RunOptions {
        steady_periods: Some(n),
        ..RunOptions::default()
    };
    let s = run(&p, &o);
    let mut early = p;
    early = early.with_t_end(p.t_end() - n as f64 * p.period());
    let x_early = run(&early, &RunOptions::default()).x2_end;
    let expected = (s.x2_end - x_early) / (n as f64 * p.period());
    assert!(
        (s.steady_speed - expected).abs() < 1e-9,
        "{} vs {}",
        s.steady_speed,
        expected
    );
}

// ---------------------------------------------------------------- no allocation per run

mod counting {
    use std::alloc::{GlobalAlloc, Layout, System};
    use std::cell::Cell;

    thread_local! {
        static COUNT: Cell<Option<u64>> = const { Cell::new(None) };
    }

    /// Counts the allocations of the current thread while counting is on.
    pub struct Counting;

    unsafe impl GlobalAlloc for Counting {
        unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
            let _ = COUNT.try_with(|c| c.set(c.get().map(|n| n + 1)));
            unsafe { System.alloc(layout) }
        }
        unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
            unsafe { System.dealloc(ptr, layout) }
        }
    }

    /// Allocations made by `f` on this thread.
    pub fn allocations(f: impl FnOnce()) -> u64 {
        COUNT.with(|c| c.set(Some(0)));
        f();
        COUNT.with(|c| c.replace(None)).unwrap()
    }
}

#[global_allocator]
static ALLOCATOR: counting::Counting = counting::Counting;

#[test]
fn a_run_that_records_nothing_allocates_nothing() {
    // Memory must not grow with t_end when nothing is recorded: zero heap allocations for a
    // 5 s and a 50 s run alike, with either method. (The counter itself sees a Vec.)
    let one = counting::allocations(|| {
        std::hint::black_box(Vec::<u8>::with_capacity(8));
    });
    assert_eq!(one, 1);
    for t_end in [5.0, 50.0] {
        let p = params(&[("t_end", t_end)]);
        let n = counting::allocations(|| {
            run(&p, &RunOptions::default());
        });
        assert_eq!(n, 0, "event-driven, t_end = {t_end}");
    }
    let n = counting::allocations(|| {
        run(&params(&[("t_end", 1.0)]), &timestep(1e-4));
    });
    assert_eq!(n, 0, "time-stepping");
}

#[test]
fn stroboscopic_samples_equal_runs_to_those_times() {
    // observe::Sampler samples the state once per excitation period from the dense output of
    // the pieces; the sample at t = k·T must equal a run that ends at k·T (same segments up to
    // there), to round-off of the closed form: 1e-12 m.
    use vibrobot_core::hybrid::observe::Sampler;
    let p = Params::default();
    let period = p.period();
    let mut samples: Vec<(u64, f64, f64)> = Vec::new();
    let mut sampler = Sampler::new(0.0, period, |k: u64, t: f64, x: &[f64; 7]| {
        samples.push((k, t, x[X2]));
        Flow::Continue
    });
    simulate(&p, &closed(), &mut sampler).unwrap();
    // 5 s holds 23 whole periods (T = 0.2094 s): samples k = 0..=23, at k·T by index.
    assert_eq!(samples.len(), 24);
    for (i, &(k, t, _)) in samples.iter().enumerate() {
        assert_eq!(k, i as u64);
        assert_eq!(t, k as f64 * period);
    }
    for k in [3usize, 11, 23] {
        let mut q = p;
        q = q.with_t_end(samples[k].1);
        let x2 = run(&q, &closed()).x2_end;
        assert!(
            (samples[k].2 - x2).abs() < 1e-12,
            "k = {k}: {} vs {x2}",
            samples[k].2
        );
    }
}

// ---------------------------------------------------------------- the two-sided robot

/// The two-sided robot's parameters: its defaults with `pairs` set.
fn two_sided(pairs: &[(&str, f64)]) -> Params {
    Params::of("two-sided").unwrap().with_values(pairs).unwrap()
}

/// The events of a run, with the times of the front and the rear stop's switches.
fn stop_events(p: &Params, o: &RunOptions) -> (Summary, Vec<f64>, Vec<f64>) {
    let mut events = Events::default();
    let s = simulate(p, o, &mut events).unwrap();
    let times = |guard| {
        events
            .0
            .iter()
            .filter(|e| e.guard == guard)
            .map(|e| e.t)
            .collect::<Vec<_>>()
    };
    (s, times(G_SPRING), times(G_REAR))
}

#[test]
fn two_sided_without_a_rear_spring_is_the_paper_robot_bit_for_bit() {
    // A rear stop with c2 = mu2 = 0 exerts no force, so it has no guard: the same segments,
    // the same arithmetic, the same bits — on every path, and in a recorded trajectory.
    use vibrobot_core::run::RunRequest;
    for (pairs, o) in [
        (&[][..], closed()),
        (&[][..], event(1e-12)),
        (&[("t_end", 0.5)][..], timestep(1e-5)),
        (&[("omega", 50.0), ("F", 300.0), ("mu", 0.5)][..], closed()),
    ] {
        let paper = params(pairs);
        let rear_off = two_sided(pairs).with_values(&[("c2", 0.0)]).unwrap();
        let (a, b) = (
            simulate_with_stats(&paper, &o, &mut ()).unwrap(),
            simulate_with_stats(&rear_off, &o, &mut ()).unwrap(),
        );
        assert_eq!(a, b, "{pairs:?}");
        let recorded = |p: &Params| {
            let request = RunRequest {
                record: Some(1e-3),
                ..RunRequest::new(*p, o)
            };
            vibrobot_core::run(&request, None).unwrap().trajectory
        };
        assert_eq!(recorded(&paper), recorded(&rear_off), "{pairs:?}");
    }
}

#[test]
fn two_sided_base_case_agrees_across_paths_and_limits_the_stroke() {
    // The paper's data with the rear stop of the front's values (gap2 = 0.034 m, c2 = 3000
    // N/m): both stops engage, so x1 − x2 no longer swings to −4.56 m. The closed form and
    // DOP853 at rtol 1e-12 are independent solutions of the same segments, with the same
    // events. Undamped, the body's bouncing between the stops is sensitive to its state: the
    // paths' difference grows about tenfold every 0.5 s (measured: 8e-12 m at 1 s, 1.4e-8 m at
    // 2 s, 3e-5 m at 5 s), so 1e-9 m holds over the first second; over 5 s, tightening DOP853
    // to 1e-13 must bring it closer to the closed form (measured: 1.6e-7 m against 3e-5 m).
    let p = two_sided(&[]);
    let (a, front, rear) = stop_events(&p, &closed());
    let (b, front_b, rear_b) = stop_events(&p, &event(1e-12));
    let c = run(&p, &event(1e-13));
    assert!(!front.is_empty() && !rear.is_empty(), "{front:?} {rear:?}");
    assert_eq!((front.len(), rear.len()), (front_b.len(), rear_b.len()));
    assert_eq!((a.impacts, a.segments), (b.impacts, b.segments));
    assert!(
        (c.x2_end - a.x2_end).abs() < 0.1 * (b.x2_end - a.x2_end).abs(),
        "{} {} {}",
        a.x2_end,
        b.x2_end,
        c.x2_end
    );
    paths_agree(&p.with_t_end(1.0));
    // Impacts count engagements of either stop: every second switch of each is an engagement.
    assert_eq!(
        a.impacts as usize,
        front.len().div_ceil(2) + rear.len().div_ceil(2)
    );
    // The closed form's energy balance is exact up to round-off.
    assert!(a.energy_residual.abs() < 1e-12, "{}", a.energy_residual);
    assert!(b.energy_residual.abs() < 1e-6, "{}", b.energy_residual);
    // The stroke: x1 − x2 within ±0.15 m (measured −0.140 to +0.140 m), far inside the
    // one-sided robot's −4.56 m behind the platform.
    assert!(a.min_rel_disp > -0.15 && a.max_rel_disp < 0.15, "{a:?}");
}

#[test]
fn two_sided_damped_base_case_agrees_across_paths_over_the_whole_run() {
    // With the paper's "small damping" reading of the main spring (mu = 0.5 N·s/m) the motion
    // settles and the paths stay together: 1e-9 m on x2(5 s) (measured 7e-13 m).
    paths_agree(&two_sided(&[("mu", 0.5)]));
}

#[test]
fn two_sided_closed_form_and_numeric_agree_where_both_stops_engage() {
    // 24 random points with both stops within reach (clearances 2–6 cm, soft to stiff stops,
    // damping), 1 s each: the paths agree to 1e-9 m on x2 and find the same segments; at least
    // half of the points engage both stops.
    use proptest::prelude::*;
    let mut runner = deterministic_runner(24);
    let point = (
        (50.0..300.0f64, 20.0..60.0f64, 0.0..1.0f64, 0.0..1.0f64),
        (
            0.02..0.06f64,
            0.02..0.06f64,
            500.0..5000.0f64,
            500.0..5000.0f64,
        ),
    );
    let both = std::cell::Cell::new(0);
    runner
        .run(
            &point,
            |((force, omega, mu, mu2), (delta, delta2, c1, c2))| {
                let p = two_sided(&[
                    ("F", force),
                    ("omega", omega),
                    ("mu", mu),
                    ("mu2", mu2),
                    ("delta", delta),
                    ("delta2", delta2),
                    ("c1", c1),
                    ("c2", c2),
                    ("t_end", 1.0),
                ]);
                let (a, front, rear) = stop_events(&p, &closed());
                let (b, front_b, rear_b) = stop_events(&p, &event(1e-12));
                prop_assert!(
                    (a.x2_end - b.x2_end).abs() < 1e-9,
                    "{:?}: {} vs {}",
                    p,
                    a.x2_end,
                    b.x2_end
                );
                prop_assert_eq!(a.segments, b.segments);
                prop_assert_eq!((front.len(), rear.len()), (front_b.len(), rear_b.len()));
                if !front.is_empty() && !rear.is_empty() {
                    both.set(both.get() + 1);
                }
                Ok(())
            },
        )
        .unwrap();
    assert!(both.get() >= 12, "{} of 24 engage both stops", both.get());
}

#[test]
fn two_sided_time_stepping_converges_to_the_event_driven_run() {
    // Moreau–Jean is of first order across contact transitions (see
    // event_driven_and_time_stepping_agree): within the envelope 1000·dt at every dt, and
    // better than 1e-5 relative at dt = 6.25e-8 s (measured: 4.3e-5, 3.5e-5, 2.3e-7 at
    // dt = 1e-6, 2.5e-7, 6.25e-8 s). The damped base case over 1 s, where both stops engage.
    let p = two_sided(&[("mu", 0.5), ("t_end", 1.0)]);
    let (reference, front, rear) = stop_events(&p, &event(1e-12));
    assert!(!front.is_empty() && !rear.is_empty());
    let errors: Vec<f64> = [1e-6, 2.5e-7, 6.25e-8]
        .iter()
        .map(|&dt| ((run(&p, &timestep(dt)).x2_end - reference.x2_end) / reference.x2_end).abs())
        .collect();
    for (e, dt) in errors.iter().zip([1e-6, 2.5e-7, 6.25e-8]) {
        assert!(*e < 1000.0 * dt, "relative difference {e:e} at dt = {dt:e}");
    }
    assert!(errors[2] < 1e-5, "{errors:?}");
}

#[test]
fn grazing_on_the_rear_stop_is_caught_by_both_paths() {
    // The held-platform oscillator of the paper robot's grazing test, on the two-sided robot:
    // the front stop far away (gap 0.85 m), the rear one `excess` above the first minimum of
    // u(t), so that the body is beyond −gap2 for only about 2·√(2·excess/|ü|). Both switches
    // must be found at the roots of u(t) + gap2 that bisection on the closed form gives, and a
    // stop `excess` below the minimum must give no event.
    let pairs = [
        ("f1", 100.0),
        ("f2", 0.0),
        ("F", 1.0),
        ("omega", 10.0),
        ("delta", 1.0),
        ("t_end", 1.0),
    ];
    let (paper, u) = held_platform(&pairs[4..]);
    assert_eq!(paper.get("F"), Some(1.0));
    let p0 = two_sided(&pairs);
    // First minimum: the first root of −u̇ (a difference quotient of the closed form) after the
    // first maximum.
    let du = |t: f64| -(u(t + 1e-7) - u(t - 1e-7));
    let t_max = grid_bisection(du, 0.01, 1.0);
    let t_min = grid_bisection(|t| -du(t), t_max + 0.01, 1.0);
    let u_min = u(t_min);
    assert!(u_min < 0.0, "{u_min}");
    for (path, o) in both_paths() {
        let (excesses, tol) = grazes(path);
        for &excess in excesses {
            let gap2 = -u_min - excess;
            let p = p0
                .with_values(&[("delta2", gap2 / 0.85), ("t_end", t_min + 0.01)])
                .unwrap();
            let gap2 = mech(&p).gap2();
            let (_, front, rear) = stop_events(&p, &o);
            assert!(front.is_empty(), "{path}: {front:?}");
            assert_graze(path, excess, tol, &rear, |t| u(t) + gap2, t_min);
        }
    }
}

#[test]
fn without_a_drive_the_drive_does_no_work_at_all() {
    // With F = 0 the closed form took the drive's work from the energy identity, which left
    // its round-off (up to 3.9e-9 J): the work is now exactly zero, on every path, and the
    // energy still balances to round-off. Starts far from rest, with and without damping,
    // on both robots.
    for p in [
        params(&[("F", 0.0), ("v1_0", 2.0)]),
        params(&[("F", 0.0), ("v1_0", 2.0), ("mu", 1.0)]),
        two_sided(&[("F", 0.0), ("x1_0", 0.5)]),
    ] {
        for (path, o) in both_paths() {
            let s = run(&p, &o);
            assert_eq!(s.drive_work, 0.0, "{path}: {p:?}");
            assert!(
                s.energy_residual.abs() < 1e-9,
                "{path}: {}",
                s.energy_residual
            );
        }
    }
}
