//! The rigid-body model against closed forms and against the equations. Every test states the
//! number it expects and where that number comes from; the engine's own errors (creep, the
//! first-order step) are measured and bounded, not assumed away.

use vibrobot_core::{simulate, Params, RunOptions, Summary};
use vibrobot_rigid::{Run, Settings, DEFAULT_DT};

fn params(model: &str, pairs: &[(&str, f64)]) -> Params {
    Params::of(model).unwrap().with_values(pairs).unwrap()
}

/// The equations' run of `p` and the rigid bodies' at `dt`, the platform sized for the
/// equations' stroke.
fn both(p: &Params, dt: f64) -> (Summary, Run) {
    let s = simulate(p, &RunOptions::default()).unwrap();
    let settings = Settings {
        dt,
        ..Settings::default()
    };
    let run =
        vibrobot_rigid::simulate(p, &settings, [s.min_rel_disp, s.max_rel_disp], 1e-3).unwrap();
    (s, run)
}

#[test]
fn a_robot_sliding_on_the_plate_stops_at_the_closed_form_distance() {
    // Body and platform launched together at v0 with the drive off: the pair slides as one
    // body of mass M + m against f1·(M + m)·g and stops after v0²/(2·f1·g): 0.29981 m for
    // 1 m/s at f1 = 0.17, 0.67958 m for 2 m/s at f1 = 0.3. The engine gives it within
    // 2·v0·dt, two steps' travel (measured: 6e-6 m and 2.9e-4 m short, against 2e-4 and
    // 4e-4 m).
    for (v0, f1) in [(1.0, 0.17), (2.0, 0.3)] {
        let p = params(
            "paper",
            &[
                ("F", 0.0),
                ("v1_0", v0),
                ("v2_0", v0),
                ("f1", f1),
                ("t_end", 1.5),
            ],
        );
        let (_, run) = both(&p, DEFAULT_DT);
        let expected = v0 * v0 / (2.0 * f1 * 9.81);
        let x2 = run.measured.x2_end;
        assert!(
            (x2 - expected).abs() <= 2.0 * v0 * DEFAULT_DT,
            "v0 = {v0}, f1 = {f1}: {x2} against {expected}"
        );
        assert!(run.measured.v2_end.abs() < 1e-6, "{}", run.measured.v2_end);
    }
}

#[test]
fn with_the_drive_off_the_robot_stays_at_rest() {
    // No force but gravity and the contacts' reactions: over 10 s neither body moves along the
    // track by more than 1e-9 m (the equations: exactly 0).
    let p = params("paper", &[("F", 0.0), ("t_end", 10.0)]);
    let (s, run) = both(&p, DEFAULT_DT);
    assert_eq!((s.x2_end, s.x1_end), (0.0, 0.0));
    let m = &run.measured;
    assert!(m.x2_end.abs() < 1e-9 && m.x1_end.abs() < 1e-9, "{m:?}");
    // The bodies rest on their supports: the platform's centre at half its height, the body's
    // above it, each within the contacts' give of a tenth of a millimetre.
    let [body_y, platform_y] = run.samples.last().unwrap().y;
    let (a, h) = (run.geometry.body[0], run.geometry.platform[1]);
    assert!((platform_y - 0.5 * h).abs() < 1e-4, "{platform_y}");
    assert!((body_y - (h + 0.5 * a)).abs() < 2e-4, "{body_y}");
}

#[test]
fn below_breakaway_the_platform_does_not_move() {
    // F = 2 N at 30 rad/s: the body oscillates on the platform with u within ±0.027 m (the
    // forced response F/|c − m·ω²| = 0.016 m plus the free one), and the largest force on the
    // platform, |Fe| + c·|u| + f2·m·g ≤ 2 + 2.7 + 0.42 N, stays below its breakaway force
    // f1·(M + m)·g = 9.59 N: the equations keep it exactly at rest. The engine's platform
    // creeps by less than 1e-6 m over 5 s.
    let p = params("paper", &[("F", 2.0)]);
    let (s, run) = both(&p, DEFAULT_DT);
    assert_eq!(s.x2_end, 0.0);
    assert!(s.max_rel_disp < 0.03 && s.min_rel_disp > -0.03, "{s:?}");
    let creep = run.samples.iter().map(|x| x.x2.abs()).fold(0.0, f64::max);
    assert!(creep < 1e-6, "{creep}");
    // The body's motion is the equations' to a fraction of its stroke.
    let m = &run.measured;
    assert!((m.max_rel_disp - s.max_rel_disp).abs() < 1e-3, "{m:?}");
}

#[test]
fn the_rigid_bodies_move_at_the_equations_mean_speed() {
    // The base case (F = 100 N, ω = 30 rad/s) and the paper's Table 1 case at ω = 50 rad/s,
    // both impacting (27 and 28 engagements in 5 s): at the recommended step the mean speeds
    // agree within 1e-3 m/s (measured: 5.5e-4 and 2.0e-4 m/s), with the same number of
    // impacts to within two, and the difference shrinks as the step is halved (the base case:
    // 8.7e-4, 5.5e-4, 3.3e-4 m/s at 2e-4, 1e-4, 5e-5 s).
    for (pairs, impacts) in [(vec![], 27), (vec![("omega", 50.0)], 28)] {
        let p = params("paper", &pairs);
        let (s, run) = both(&p, DEFAULT_DT);
        let m = &run.measured;
        assert_eq!(s.impacts, impacts);
        assert!(
            (m.mean_speed - s.mean_speed).abs() < 1e-3,
            "{pairs:?}: {} against {}",
            m.mean_speed,
            s.mean_speed
        );
        assert!(
            m.impacts.abs_diff(s.impacts) <= 2,
            "{pairs:?}: {}",
            m.impacts
        );
    }
    let p = Params::default();
    let gap = |dt: f64| {
        let (s, run) = both(&p, dt);
        (run.measured.mean_speed - s.mean_speed).abs()
    };
    let (coarse, fine) = (gap(2e-4), gap(5e-5));
    assert!(fine < 0.6 * coarse, "{fine} against {coarse}");
}

#[test]
fn a_model_without_these_bodies_is_refused_by_name() {
    let p = Params::of("jumping").unwrap();
    let e = vibrobot_rigid::simulate(&p, &Settings::default(), [0.0, 0.0], 1e-3).unwrap_err();
    assert!(e.to_string().contains("`jumping`"), "{e}");
    let bad = Settings {
        dt: 0.0,
        ..Settings::default()
    };
    let e = vibrobot_rigid::simulate(&Params::default(), &bad, [0.0, 0.0], 1e-3).unwrap_err();
    assert!(e.to_string().contains("`dt` = 0"), "{e}");
}

#[test]
fn a_step_too_long_for_a_stiff_stop_is_refused_and_the_default_follows_it() {
    // c1 = 3e6 N/m (a thousand times the paper's): with every spring engaged the relative
    // motion's period is 2π/√((c + c1)/m_r) = 1.77e-3 s for m_r = 0.25·5.5/5.75 kg. At 1e-4 s
    // the base case went backwards where the equations go forwards; the step must be at most
    // a 40th of that period (4.4e-5 s), and the default is a 200th (8.9e-6 s).
    let p = params("paper", &[("c1", 3e6)]);
    let (period, what) = vibrobot_rigid::fastest_period(&p);
    let expected = std::f64::consts::TAU / (3.0001e6_f64 / (0.25 * 5.5 / 5.75)).sqrt();
    assert!((period - expected).abs() < 1e-12 * expected, "{period}");
    assert!(what.contains("springs"), "{what}");
    let e = Settings {
        dt: 1e-4,
        ..Settings::default()
    }
    .check(&p)
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("at most 4.43") && e.contains("fastest period"),
        "{e}"
    );
    let default = Settings::for_params(&p).dt;
    assert!((default - expected / 200.0).abs() < 1e-15, "{default}");
    // The paper's own stop leaves the default at 1e-4 s (its period is 0.0552 s).
    assert_eq!(Settings::for_params(&Params::default()).dt, DEFAULT_DT);
}
