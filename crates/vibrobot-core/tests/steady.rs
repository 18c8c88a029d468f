//! The steady-state analysis against independent evidence: periodicity of the orbits it
//! finds, closed-form multipliers, the variational equations against finite differences,
//! a located period doubling, the steady speed against a long run, and a bistable case.

use vibrobot_core::run::RunRequest;
use vibrobot_core::steady::basins::{self, classify, BasinOptions};
use vibrobot_core::steady::continuation::{self, ContinuationOptions, Kind};
use vibrobot_core::steady::diagram::{self, DiagramOptions, Direction};
use vibrobot_core::steady::orbit::{self, repeat_period, scales, Jacobian, Orbit, OrbitOptions};
use vibrobot_core::steady::Section;
use vibrobot_core::{run, simulate, Params, RunOptions};

fn params(model: &str, sets: &[(&str, f64)]) -> Params {
    Params::of(model).unwrap().with_values(sets).unwrap()
}

fn find(p: &Params) -> Orbit {
    orbit::find(p, &OrbitOptions::default()).unwrap()
}

/// `simulate` over `k·T` from the orbit's `start` returns to it: the reduced state within
/// 1e-9 (m, m/s) and the platform `k·advance_per_period` ahead.
fn assert_periodic(p: &Params, o: &Orbit) {
    let q = o.start_params(p);
    let out = run(
        &RunRequest {
            strobe: Some(q.t_end()),
            ..RunRequest::new(q, RunOptions::default())
        },
        None,
    )
    .unwrap();
    let section = Section::new(p, RunOptions::default()).unwrap();
    let (end, x2) = section.reduce(out.strobe.last().unwrap().values());
    for (i, (a, b)) in end.iter().zip(&o.fixed_point).enumerate() {
        assert!((a - b).abs() < 1e-9, "component {i}: {a} returns as {b}");
    }
    let k = f64::from(o.period_multiple);
    assert!((x2 - k * o.advance_per_period).abs() < 1e-12, "{x2}");
}

#[test]
fn found_orbits_are_periodic_on_every_two_mass_robot() {
    // The paper's data at F = 10 N, omega = 25 rad/s settle on a period-1 orbit.
    let p = params("paper", &[("F", 10.0), ("omega", 25.0)]);
    let o = find(&p);
    assert_eq!(o.period_multiple, 1);
    assert!(o.stable);
    assert_eq!(o.impacts_per_period, 1.0);
    assert_periodic(&p, &o);
    for model in ["two-sided", "nonlinear"] {
        let p = params(model, &[]);
        let o = find(&p);
        assert_periodic(&p, &o);
    }
}

#[test]
fn the_base_case_has_a_slowly_attracting_period_one_orbit() {
    // F = 100 N, omega = 30 rad/s: no period up to 8 shows in the samples after the
    // transient (the brute-force view), yet shooting finds a stable period-1 orbit whose
    // leading multipliers have modulus 0.992: a deviation decays by e only every ~130
    // periods, 27 s. That is why 80 s show no period.
    let p = Params::default();
    let settled = orbit::settle(&p, RunOptions::default(), 200, 8).unwrap();
    assert!(repeat_period(&settled.record.states, 8, &settled.scale).is_err());
    let o = find(&p);
    assert_eq!(o.period_multiple, 1);
    assert!(o.stable);
    let r = o.spectral_radius();
    assert!(r > 0.99 && r < 0.995, "{r}");
    assert!((o.steady_speed - 0.0738).abs() < 5e-4, "{}", o.steady_speed);
    assert_periodic(&p, &o);
}

#[test]
fn contact_free_multipliers_are_the_damped_oscillators() {
    // F = 1 N, no friction between body and platform, damping mu = 0.5 N·s/m: the body
    // swings on the main spring (never near the stop) while the platform sticks (the spring
    // force stays under f1·(M + m)·g). Over one period T the relative motion is the damped
    // oscillator's flow, whose multipliers are exp((−ζ·ωn ± i·ωd)·T), ωn = √(c/m) = 20 rad/s,
    // ζ = mu/(2√(c·m)) = 0.05; the platform's velocity, held at 0, gives 0.
    // The same on the two-sided robot, whose rear stop is as far.
    for model in ["paper", "two-sided"] {
        let p = params(model, &[("F", 1.0), ("f2", 0.0), ("mu", 0.5)]);
        let o = find(&p);
        assert_eq!(o.period_multiple, 1);
        assert_eq!(o.impacts_per_period, 0.0);
        let (wn, zeta, t) = (20.0f64, 0.05f64, std::f64::consts::TAU / 30.0);
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        let (modulus, angle) = ((-zeta * wn * t).exp(), wd * t);
        let want = [
            (modulus * angle.cos(), modulus * angle.sin()),
            (modulus * angle.cos(), -modulus * angle.sin()),
        ];
        for w in want {
            assert!(
                o.multipliers
                    .iter()
                    .any(|m| (m.0 - w.0).abs() < 1e-7 && (m.1 - w.1).abs() < 1e-7),
                "{model}: {w:?} in {:?}",
                o.multipliers
            );
        }
        assert!(o.multipliers[2].0.hypot(o.multipliers[2].1) < 1e-6);
    }
}

#[test]
fn variational_multipliers_equal_finite_differences() {
    // At sections where nothing sticks the two Jacobians are the same map's derivative by
    // independent routes: runs from perturbed starts, and the linearised flow composed with
    // the events' saltation matrices.
    for (model, sets) in [
        ("paper", vec![("F", 10.0), ("omega", 25.0)]),
        ("paper", vec![]),
        ("two-sided", vec![]),
        ("anisotropic", vec![]),
        ("jumping", vec![]),
        ("nonlinear", vec![]),
    ] {
        let p = params(model, &sets);
        let fd = find(&p);
        let section = Section::new(&p, RunOptions::default()).unwrap();
        let var = orbit::jacobian(
            &section,
            &fd.fixed_point,
            fd.period_multiple,
            &fd.scale,
            Jacobian::Variational,
        )
        .unwrap();
        let mv = var.eigenvalues().unwrap();
        for (a, b) in fd.multipliers.iter().zip(&mv) {
            assert!(
                (a.0 - b.0).abs() < 1e-6 && (a.1 - b.1).abs() < 1e-6,
                "{model} {sets:?}: {:?} against {mv:?}",
                fd.multipliers
            );
        }
    }
}

/// The brute-force diagram shows period 1 at `above` and period 2 at `below`; the period-1
/// branch followed from `above` down to `end` loses its stability by one period doubling
/// near `at`, between two of its points, a real multiplier through −1 there (reported at the
/// nearer point: within 0.1 of −1 at these steps).
fn assert_period_doubling(p: &Params, above: f64, below: f64, end: f64, at: f64) {
    let base = Section::new(p, RunOptions::default()).unwrap();
    let options = DiagramOptions {
        transient_periods: 1500,
        record_periods: 8,
    };
    let period_at = |omega: f64| {
        let r = diagram::run(
            &base,
            "omega",
            omega,
            None,
            Direction::Independent,
            &options,
        )
        .unwrap();
        let section = base.with("omega", omega).unwrap();
        repeat_period(&r.samples, 4, &scales(&section, &r.samples, &[])).unwrap()
    };
    assert_eq!(period_at(above), 1);
    assert_eq!(period_at(below), 2);
    let options = ContinuationOptions {
        orbit: OrbitOptions {
            transient_periods: 1000,
            ..OrbitOptions::default()
        },
        ..ContinuationOptions::default()
    };
    let branch = continuation::follow(p, "omega", above, end, &options).unwrap();
    let pd: Vec<_> = branch
        .bifurcations
        .iter()
        .filter(|b| b.kind == Kind::PeriodDoubling)
        .collect();
    assert_eq!(pd.len(), 1, "{:?}", branch.bifurcations);
    let pd = pd[0];
    let (a, b) = (&branch.points[pd.between.0], &branch.points[pd.between.1]);
    assert!(pd.value <= a.value.max(b.value) && pd.value >= a.value.min(b.value));
    assert!((pd.value - at).abs() < 1e-3, "{}", pd.value);
    assert!(
        (pd.multiplier.0 + 1.0).abs() < 0.1 && pd.multiplier.1 == 0.0,
        "{:?}",
        pd.multiplier
    );
    // Either side: the real multiplier nearest −1 is above it, then below it.
    let nearest = |m: &[(f64, f64)]| {
        m.iter()
            .filter(|x| x.1 == 0.0)
            .map(|x| x.0)
            .min_by(|x, y| (x + 1.0).abs().total_cmp(&(y + 1.0).abs()))
            .unwrap()
    };
    assert!(nearest(&a.multipliers) > -1.0 && nearest(&b.multipliers) < -1.0);
    assert!(a.stable && !b.stable);
}

#[test]
fn a_period_doubling_is_located_within_the_step() {
    // The paper's robot at omega = 22.748 rad/s, the two-sided one at 42.417 rad/s (both
    // found with `bifurcate` and `continue`).
    assert_period_doubling(&Params::default(), 23.2, 22.6, 22.4, 22.7483);
    assert_period_doubling(&params("two-sided", &[]), 42.8, 42.0, 41.8, 42.4173);
}

#[test]
fn the_steady_speed_is_the_long_run_mean_speed() {
    // 400 periods from the orbit's start: the mean speed is the orbit's steady speed (the
    // run stays on a stable orbit).
    let p = params("paper", &[("F", 10.0), ("omega", 25.0)]);
    let o = find(&p);
    let q = o.start_params(&p).with_t_end(400.0 * o.period);
    let s = simulate(&q, &RunOptions::default()).unwrap();
    assert!(
        (s.mean_speed - o.steady_speed).abs() < 1e-9,
        "{} against {}",
        s.mean_speed,
        o.steady_speed
    );
    // The two-sided robot at omega = 51.5 rad/s, on its orbit moving backwards.
    let p = params(
        "two-sided",
        &[
            ("omega", 51.5),
            ("x1_0", -0.04),
            ("v1_0", -1.4285714285714286),
        ],
    );
    let o = orbit::find(
        &p,
        &OrbitOptions {
            transient_periods: 1000,
            ..OrbitOptions::default()
        },
    )
    .unwrap();
    assert!(o.stable && o.steady_speed < -0.06, "{}", o.steady_speed);
    let q = o.start_params(&p).with_t_end(400.0 * o.period);
    let s = simulate(&q, &RunOptions::default()).unwrap();
    assert!((s.mean_speed - o.steady_speed).abs() < 1e-9);
}

#[test]
fn two_starts_of_a_bistable_case_reach_different_attractors() {
    // At omega = 22.9 rad/s a period-1 orbit (+0.0168 m/s) and a period-2 one (+0.0436 m/s)
    // coexist (a basin map over x1_0 and v1_0 shows both): the default start goes to the
    // second, x1_0 = -3 m with v1_0 = -30 m/s to the first.
    let p = params("paper", &[("omega", 22.9)]);
    let options = BasinOptions {
        transient_periods: 1500,
        ..BasinOptions::default()
    };
    let keys = ["x1_0", "v1_0"];
    let a = basins::cell(&p, keys, [0.0, 0.0], &options).unwrap();
    let b = basins::cell(&p, keys, [-3.0, -30.0], &options).unwrap();
    assert_eq!((a.period, b.period), (Some(2), Some(1)));
    assert!((a.speed - 0.0436).abs() < 5e-4 && (b.speed - 0.0168).abs() < 5e-4);
    let (attractors, of) = classify(&[Some(&a), Some(&b), Some(&a)]);
    assert_eq!(attractors.len(), 2);
    assert_eq!(of, vec![Some(0), Some(1), Some(0)]);
    // The symmetric two-sided robot at omega = 51.5 rad/s: two period-1 orbits, one
    // moving forwards at +0.0605 m/s, its mirror image backwards (`bifurcate --direction
    // both` reached one sweeping up, the other sweeping down; `basins` maps both).
    let mirror = params("two-sided", &[("omega", 51.5)]);
    let fwd = basins::cell(&mirror, keys, [-0.04, 2.0], &options).unwrap();
    let back = basins::cell(&mirror, keys, [-0.04, -1.4285714285714286], &options).unwrap();
    assert_eq!((fwd.period, back.period), (Some(1), Some(1)));
    assert!((fwd.speed - 0.0605).abs() < 5e-4 && (back.speed + 0.0605).abs() < 5e-4);
    let (attractors, _) = classify(&[Some(&fwd), Some(&back)]);
    assert_eq!(attractors.len(), 2);
    // The orbit search from either start finds that start's attractor.
    for (start, k) in [([0.0, 0.0], 2), ([-3.0, -30.0], 1)] {
        let q = p
            .with_values(&[("x1_0", start[0]), ("v1_0", start[1])])
            .unwrap();
        let o = orbit::find(
            &q,
            &OrbitOptions {
                transient_periods: 1500,
                ..OrbitOptions::default()
            },
        )
        .unwrap();
        assert_eq!(o.period_multiple, k);
        assert!(o.stable);
    }
}

#[test]
fn every_robot_of_the_library_has_a_map() {
    // The orbit search runs on every robot: an orbit that returns to its start, or a clear
    // reason why none was found.
    for robot in vibrobot_core::robots::all() {
        let p = Params::new(robot);
        match orbit::find(&p, &OrbitOptions::default()) {
            Ok(o) => assert_periodic(&p, &o),
            Err(e) => {
                let text = e.to_string();
                assert!(text.starts_with("no orbit"), "{}: {text}", robot.name());
            }
        }
    }
}
