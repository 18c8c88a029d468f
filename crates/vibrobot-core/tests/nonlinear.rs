//! The `nonlinear` two-mass robot: reductions to the linear robots, convergence of the two
//! independent methods, energy balance, static and direction-dependent friction.
//!
//! Every test states the number it expects and where that number comes from.

mod common;

use common::{adaptive, timestep};
use vibrobot_core::hybrid::model::HybridModel;
use vibrobot_core::robots::two_mass::{Mechanics, TwoMass, DIM};
use vibrobot_core::{simulate, Params, RunOptions, Summary};

fn nonlinear(pairs: &[(&str, f64)]) -> Params {
    Params::of("nonlinear").unwrap().with_values(pairs).unwrap()
}

fn run(p: &Params, o: &RunOptions) -> Summary {
    simulate(p, o).unwrap()
}

/// `nonlinear` with its nonlinear parts off: the paper's values.
fn linear_nonlinear() -> Params {
    nonlinear(&[("c3", 0.0)])
}

#[test]
fn with_linear_springs_and_coulomb_friction_it_is_the_paper_robot_to_the_bit() {
    // c3 = kh1 = kh2 = 0, f1s = f1, f2s = f2, aniso = 1 and no rear stop (c2 = 0): the
    // equations are equation (8)'s, and every method computes them with the same arithmetic.
    let p = linear_nonlinear();
    let paper = Params::default();
    for o in [RunOptions::default(), adaptive(1e-10), timestep(1e-5)] {
        assert_eq!(run(&p, &o), run(&paper, &o), "{}", o.method.name());
    }
}

#[test]
fn a_vanishing_cubic_term_converges_to_the_linear_spring() {
    // c3 = 1e-9 N/m³ takes the nonlinear code path (no closed form) and changes the force by
    // at most c3·u³ ≈ 1e-9·5³ ≈ 1e-7 N over the paper's strokes (|u| < 5 m), 1e-9 of the
    // drive: the run must agree with the paper's own adaptive run to 1e-8 m over 1 s
    // (measured: c3 = 1e-6 moves x2 by 1.3e-7 m, so the bound is not loose).
    let o = adaptive(1e-12);
    let p = nonlinear(&[("c3", 1e-9), ("t_end", 1.0)]);
    let paper = Params::default().with_values(&[("t_end", 1.0)]).unwrap();
    let (a, b) = (run(&p, &o), run(&paper, &o));
    assert!(
        (a.x2_end - b.x2_end).abs() < 1e-8,
        "{} vs {}",
        a.x2_end,
        b.x2_end
    );
    assert_eq!(a.impacts, b.impacts);
}

#[test]
fn static_equal_to_kinetic_and_equal_directions_are_plain_coulomb() {
    // f1s → f1 from above and aniso → 1 take the general friction path (no closed form);
    // the limits differ from the plain bound by 1e-12 relative, so the run agrees with the
    // paper's adaptive one to the integration tolerance (1e-7 m over 1 s).
    let o = adaptive(1e-12);
    let paper = run(
        &Params::default().with_values(&[("t_end", 1.0)]).unwrap(),
        &o,
    );
    for pairs in [
        [("f1s", 0.17 * (1.0 + 1e-12)), ("f2s", 0.17 * (1.0 + 1e-12))],
        [("aniso1", 1.0 + 1e-12), ("aniso2", 1.0 + 1e-12)],
    ] {
        let mut all = vec![("c3", 0.0), ("t_end", 1.0)];
        all.extend(pairs);
        let s = run(&nonlinear(&all), &o);
        assert!(
            (s.x2_end - paper.x2_end).abs() < 1e-7,
            "{pairs:?}: {} vs {}",
            s.x2_end,
            paper.x2_end
        );
    }
}

/// The configurations whose convergence and energy balance are checked: the defaults (cubic
/// spring), a Hertz front stop with Hunt–Crossley damping, two Hertz stops with static and
/// direction-dependent friction.
fn configurations() -> Vec<(&'static str, Params)> {
    vec![
        ("cubic", nonlinear(&[("t_end", 1.0)])),
        (
            "hertz front",
            nonlinear(&[("c1", 0.0), ("kh1", 2e5), ("alpha", 0.2), ("t_end", 1.0)]),
        ),
        (
            "hertz both, static, anisotropic",
            nonlinear(&[
                ("c1", 0.0),
                ("kh1", 2e5),
                ("kh2", 2e5),
                ("alpha", 0.2),
                ("f1s", 0.25),
                ("f2s", 0.2),
                ("aniso1", 1.5),
                ("aniso2", 0.8),
                ("t_end", 1.0),
            ]),
        ),
    ]
}

#[test]
fn adaptive_and_time_stepping_converge_to_the_same_platform_position() {
    // The reference is the adaptive run at rtol 1e-12. The adaptive runs at 1e-9 and 1e-11
    // approach it, and Moreau–Jean time-stepping (first order at contact changes) approaches
    // it as dt shrinks, to 1e-4 m at dt = 1e-6 s (measured 2e-6 to 4e-5 m, the table in
    // ARCHITECTURE.md).
    for (name, p) in configurations() {
        let reference = run(&p, &adaptive(1e-12)).x2_end;
        let adaptive_err: Vec<f64> = [1e-9, 1e-11]
            .iter()
            .map(|&r| (run(&p, &adaptive(r)).x2_end - reference).abs())
            .collect();
        let step_err: Vec<f64> = [1e-4, 1e-5, 1e-6]
            .iter()
            .map(|&dt| (run(&p, &timestep(dt)).x2_end - reference).abs())
            .collect();
        eprintln!("{name}: x2 = {reference}, adaptive {adaptive_err:?}, timestep {step_err:?}");
        assert!(adaptive_err[1] < 1e-7, "{name}: {adaptive_err:?}");
        assert!(adaptive_err[0] < 1e-4, "{name}: {adaptive_err:?}");
        assert!(step_err[2] < 1e-4, "{name}: {step_err:?}");
        assert!(step_err[2] < step_err[0], "{name}: {step_err:?}");
    }
}

#[test]
fn the_energy_balance_closes_for_every_configuration() {
    // W − D_friction − D_damping − ΔE over W: the model's work and loss quadratures against
    // its kinetic and elastic energy (cubic u⁴/4, Hertz 2/5·kh·δ^{5/2}), ≤ 1e-6 (the issue's
    // bound); measured below 1e-9 for the event-driven runs.
    for (name, p) in configurations() {
        for o in [RunOptions::default(), adaptive(1e-10)] {
            let s = run(&p, &o);
            assert!(
                s.energy_residual.abs() < 1e-6,
                "{name}: {}",
                s.energy_residual
            );
            assert!(s.damping_loss >= 0.0 && s.friction_loss > 0.0, "{name}");
        }
    }
    // With Hunt–Crossley damping the contacts dissipate; without it they are elastic.
    let hertz = |alpha: f64| {
        run(
            &nonlinear(&[("c1", 0.0), ("kh1", 2e5), ("alpha", alpha), ("t_end", 1.0)]),
            &RunOptions::default(),
        )
    };
    assert_eq!(hertz(0.0).damping_loss, 0.0);
    assert!(hertz(0.2).damping_loss > 0.0);
}

#[test]
fn a_symmetric_drive_moves_the_robot_the_way_friction_is_lower() {
    // No stops (c1 = 0) and a cubic spring: the equations are odd in (x, drive). With
    // backward friction twice the forward one the platform creeps forwards; mirrored
    // (forward friction 0.34, backward 0.17, the drive's phase shifted by π) it must move
    // backwards by the same distance, to the integration tolerance.
    let base = [("c1", 0.0), ("mu", 0.5), ("t_end", 2.0)];
    let with = |extra: &[(&str, f64)]| {
        let mut all = base.to_vec();
        all.extend_from_slice(extra);
        run(&nonlinear(&all), &adaptive(1e-12))
    };
    let forward = with(&[("aniso1", 2.0)]);
    let mirrored = with(&[
        ("f1", 0.34),
        ("f1s", 0.34),
        ("aniso1", 0.5),
        ("xi", std::f64::consts::PI),
    ]);
    let isotropic = with(&[]);
    assert!(forward.x2_end > 0.01, "{}", forward.x2_end);
    assert!(
        (forward.x2_end + mirrored.x2_end).abs() < 1e-6 * forward.x2_end.abs(),
        "{} vs {}",
        forward.x2_end,
        mirrored.x2_end
    );
    assert!(
        forward.x2_end > 5.0 * isotropic.x2_end.abs(),
        "{}",
        isotropic.x2_end
    );
}

#[test]
fn static_friction_holds_the_platform_that_kinetic_friction_would_let_go() {
    // At t = π/(2ω) the drive is +100 N and the body breaks away forwards; the platform's
    // holding force Fe − b12 = 100 − 0.17·0.25·9.81 = 99.58 N exceeds the kinetic bound
    // f1·(M + m)·g = 9.59 N, so with plain Coulomb friction it slides backwards
    // (`breakaway_follows_the_net_force`). With f1s = 2, its static limit is
    // 2·5.75·9.81 = 112.8 N > 99.58 N: it holds.
    let t = std::f64::consts::FRAC_PI_2 / 30.0;
    let decide = |f1s: f64| {
        let model = TwoMass::from_params(&nonlinear(&[("c3", 0.0), ("f1s", f1s)]));
        let mut x = [0.0; DIM];
        model.initial_mode(t, &mut x).code()
    };
    assert_eq!(decide(0.17), "slip-/slip+/open");
    assert_eq!(decide(2.0), "stick/slip+/open");
}

#[test]
fn static_friction_below_kinetic_is_refused_naming_both() {
    let e = Params::of("nonlinear")
        .unwrap()
        .with_values(&[("f1s", 0.1)])
        .unwrap()
        .validate()
        .unwrap_err()
        .to_string();
    assert!(e.contains("`f1s`") && e.contains("f1 = 0.17"), "{e}");
    // The default 0 follows f1: raising f1 alone is plain Coulomb friction at the new value.
    let p = Params::of("nonlinear")
        .unwrap()
        .with_values(&[("f1", 0.3), ("c3", 0.0)])
        .unwrap();
    p.validate().unwrap();
    let paper = Params::default().with_values(&[("f1", 0.3)]).unwrap();
    assert_eq!(
        run(&p, &RunOptions::default()),
        run(&paper, &RunOptions::default())
    );
    assert!(Mechanics::from_params(&Params::default()).is_linear());
}
