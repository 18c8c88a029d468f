//! Every robot of the library: defaults that run with every method, a closed energy balance,
//! and the checks of the robots beyond the two-mass family.
//!
//! Every test states the number it expects and where that number comes from.

use vibrobot_core::hybrid::integrate::{EventDriven, MoreauJean};
use vibrobot_core::robots::{self, ROBOTS};
use vibrobot_core::{simulate, Method, Params, RunOptions, Summary};

fn adaptive(rtol: f64) -> RunOptions {
    RunOptions {
        method: Method::EventDriven(EventDriven {
            rtol,
            closed_form: false,
            ..EventDriven::default()
        }),
        steady_periods: None,
    }
}

fn timestep(dt: f64) -> RunOptions {
    RunOptions {
        method: Method::TimeStep(MoreauJean { dt }),
        steady_periods: None,
    }
}

fn finite(s: &Summary) -> bool {
    s.fields().iter().all(|(_, v)| v.as_f64().is_finite())
}

#[test]
fn every_robot_runs_its_defaults_with_every_method_and_balances_its_energy() {
    // Event-driven runs locate every event: their energy balance closes to the integration
    // tolerance (≤ 1e-6 of the work, the bound). Time-stepping is first order at
    // contact changes: its balance closes to O(dt), ≤ 1e-4 at the default step.
    for entry in ROBOTS {
        let p = Params::new(entry.robot);
        let name = entry.robot.name();
        for o in [RunOptions::default(), adaptive(1e-10), timestep(1e-5)] {
            let s = simulate(&p, &o).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert!(finite(&s), "{name} {}: {s:?}", o.method.name());
            let bound = if o.method.name() == "timestep" {
                1e-4
            } else {
                1e-6
            };
            assert!(
                s.energy_residual.abs() <= bound && s.drive_work > 0.0,
                "{name} {}: residual {}",
                o.method.name(),
                s.energy_residual
            );
        }
    }
}

fn anisotropic(pairs: &[(&str, f64)]) -> Params {
    Params::of("anisotropic")
        .unwrap()
        .with_values(pairs)
        .unwrap()
}

#[test]
fn anisotropic_friction_moves_the_pair_the_way_it_slides_more_easily() {
    // The pair's equations are odd under x → −x with the drive's sign flipped (ξ + π) and each
    // body's forward and backward coefficients swapped: the mirrored run must end exactly
    // mirrored, to the integration tolerance. With the defaults (backward friction 3 and 2
    // times the forward one) the pair moves forwards; mirrored, backwards.
    let forward = simulate(&anisotropic(&[("t_end", 2.0)]), &adaptive(1e-12)).unwrap();
    let mirrored = simulate(
        &anisotropic(&[
            ("ff1", 0.3),
            ("fb1", 0.1),
            ("ff2", 0.2),
            ("fb2", 0.1),
            ("xi", std::f64::consts::PI),
            ("t_end", 2.0),
        ]),
        &adaptive(1e-12),
    )
    .unwrap();
    assert!(forward.steady_speed > 0.05, "{}", forward.steady_speed);
    for (a, b) in [
        (forward.x2_end, mirrored.x2_end),
        (forward.x1_end, mirrored.x1_end),
    ] {
        assert!((a + b).abs() < 1e-8, "{a} vs {b}");
    }
    // Equal coefficients both ways and equal bodies: nothing favours a direction, and the
    // pair, driven from rest at phase 0 (the drive first pushes the front body forwards), ends
    // within a fifth of the anisotropic one's travel (measured 0.029 m against 0.261 m: the
    // start's bias, which does not grow with the run).
    let isotropic = simulate(
        &anisotropic(&[("fb1", 0.1), ("fb2", 0.1), ("m1", 1.0), ("t_end", 2.0)]),
        &adaptive(1e-12),
    )
    .unwrap();
    assert!(
        isotropic.x2_end.abs() < 0.2 * forward.x2_end,
        "{} vs {}",
        isotropic.x2_end,
        forward.x2_end
    );
}

#[test]
fn anisotropic_adaptive_and_time_stepping_converge_to_the_same_position() {
    // Reference: adaptive at rtol 1e-12. Moreau–Jean converges at first order where contacts
    // change: the error falls as dt does, below 1e-5 m at dt = 1e-6 s.
    let p = anisotropic(&[("t_end", 1.0)]);
    let reference = simulate(&p, &adaptive(1e-12)).unwrap().x2_end;
    let errs: Vec<f64> = [1e-4, 1e-5, 1e-6]
        .iter()
        .map(|&dt| (simulate(&p, &timestep(dt)).unwrap().x2_end - reference).abs())
        .collect();
    eprintln!("anisotropic: x2 = {reference}, timestep errors {errs:?}");
    assert!(errs[2] < 1e-5 && errs[2] < errs[0], "{errs:?}");
    let loose = simulate(&p, &adaptive(1e-9)).unwrap().x2_end;
    assert!((loose - reference).abs() < 1e-6);
}

#[test]
fn a_spring_too_stiff_for_the_clock_is_refused_naming_c() {
    let e = anisotropic(&[("c", 1e30)])
        .validate()
        .unwrap_err()
        .to_string();
    assert!(e.contains("`c`") && e.contains("at most"), "{e}");
    assert!(robots::by_name("anisotropic").is_ok());
}
