//! Every robot of the library: defaults that run with every method, a closed energy balance,
//! and the checks of the robots beyond the two-mass family.
//!
//! Every test states the number it expects and where that number comes from.

mod common;

use common::{adaptive, timestep};
use vibrobot_core::hybrid::observe::Flow;
use vibrobot_core::robots::{self, ROBOTS};
use vibrobot_core::run::record::{self, RowSink};
use vibrobot_core::run::schedule::{Change, Schedule, Stage};
use vibrobot_core::run::RunRequest;
use vibrobot_core::{simulate, simulate_measuring, MeasureSet, Params, RunOptions, Summary};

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
            let s = match simulate(&p, &o) {
                // A method that does not apply is refused before the run, naming the method.
                Err(vibrobot_core::SimError::Param(
                    vibrobot_core::ParamError::MethodNotApplicable { method, .. },
                )) => {
                    assert_eq!((name, method), ("jumping", "timestep"));
                    continue;
                }
                other => other.unwrap_or_else(|e| panic!("{name}: {e}")),
            };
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

#[test]
fn a_run_that_skips_measurements_takes_the_others_bit_for_bit() {
    // Skipping the extremes and the energy balance leaves the motion as it is, so every
    // measurement taken equals the full run's to the bit, and every one skipped is NaN. On
    // every robot's defaults (closed-form and numeric segments), on a damped paper robot
    // (whose segments carry the costly ∫u'² quadrature) and with the adaptive path.
    let damped = Params::default()
        .with("mu", 20.0)
        .and_then(|p| p.with("mu1", 20.0))
        .unwrap();
    let mut cases: Vec<(Params, RunOptions)> = ROBOTS
        .iter()
        .map(|e| (Params::new(e.robot), RunOptions::default()))
        .collect();
    cases.push((damped, RunOptions::default()));
    cases.push((damped, adaptive(1e-10)));
    let sets = [
        MeasureSet::MOTION,
        MeasureSet::reading(["input_energy"]),
        MeasureSet::reading(["max_rel_disp"]),
    ];
    for (p, o) in cases {
        let name = p.robot().name();
        let full = simulate(&p, &o).unwrap();
        for set in sets {
            let part = simulate_measuring(&p, &o, set).unwrap();
            for ((field, a), (_, b)) in full.fields().iter().zip(part.fields()) {
                if set.takes(field) {
                    assert_eq!(
                        a.as_f64().to_bits(),
                        b.as_f64().to_bits(),
                        "{name} {set:?}: {field} {a} against {b}"
                    );
                } else {
                    assert!(b.as_f64().is_nan(), "{name} {set:?}: {field} = {b}");
                }
            }
        }
    }
}

/// The CSV lines of a streamed recording, and at most `limit` of them.
struct Lines {
    columns: &'static [vibrobot_core::robot::Column],
    lines: Vec<String>,
    limit: usize,
}

impl RowSink for Lines {
    fn row(&mut self, t: f64, values: &[f64], mode: &str, event: bool) -> Flow {
        let mut line = String::new();
        record::csv_line(self.columns, t, values, mode, event, &mut line);
        self.lines.push(line);
        if self.lines.len() < self.limit {
            Flow::Continue
        } else {
            Flow::Stop
        }
    }
}

#[test]
fn a_streamed_recording_holds_the_rows_of_a_kept_one() {
    // Streaming draws each row by its leg's model as the run goes; the kept trajectory draws
    // them at the end. The lines must be the same, byte for byte, on every robot and under a
    // schedule (three legs: a step, a ramp, a hold), and the measurements too.
    let schedule = Schedule::new(vec![
        Stage {
            until: 1.0,
            force: Some(60.0),
            omega: None,
            change: Change::Hold,
        },
        Stage {
            until: 2.0,
            force: None,
            omega: Some(35.0),
            change: Change::Ramp,
        },
        Stage {
            until: 5.0,
            force: None,
            omega: None,
            change: Change::Hold,
        },
    ])
    .unwrap();
    let mut cases: Vec<(Params, Option<&Schedule>)> = ROBOTS
        .iter()
        .map(|e| (Params::new(e.robot).with_t_end(0.5), None))
        .collect();
    cases.push((Params::default(), Some(&schedule)));
    for (p, schedule) in cases {
        let name = p.robot().name();
        let request = RunRequest {
            schedule,
            record: Some(1e-3),
            ..RunRequest::new(p, RunOptions::default())
        };
        let kept = robots::run(&request, None).unwrap();
        let trajectory = kept.trajectory.as_ref().unwrap();
        let mut sink = Lines {
            columns: p.robot().columns(),
            lines: Vec::new(),
            limit: usize::MAX,
        };
        let streamed = robots::run_streaming(&request, &mut sink, None).unwrap();
        assert!(streamed.trajectory.is_none(), "{name}");
        assert_eq!(streamed.summary, kept.summary, "{name}");
        assert_eq!(sink.lines.len(), trajectory.len(), "{name}");
        let mut line = String::new();
        for (i, streamed_line) in sink.lines.iter().enumerate() {
            trajectory.csv_row(i, &mut line);
            assert_eq!(*streamed_line, line, "{name}: row {i}");
        }
        // A sink that refuses a row stops the run there.
        let mut short = Lines {
            limit: 10,
            lines: Vec::new(),
            ..sink
        };
        let stopped = robots::run_streaming(&request, &mut short, None).unwrap();
        assert!(stopped.stats.stopped, "{name}");
        assert!(stopped.summary.t_end < p.t_end(), "{name}");
        assert!(short.lines.len() <= 12, "{name}: {}", short.lines.len());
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

fn electromagnetic(pairs: &[(&str, f64)]) -> Params {
    Params::of("electromagnetic")
        .unwrap()
        .with_values(pairs)
        .unwrap()
}

/// A run of `p` recorded every `spacing` seconds.
fn recorded(p: &Params, o: &RunOptions, spacing: f64) -> vibrobot_core::run::RunOutput {
    let request = vibrobot_core::run::RunRequest {
        record: Some(spacing),
        ..vibrobot_core::run::RunRequest::new(*p, *o)
    };
    vibrobot_core::run(&request, None).unwrap()
}

#[test]
fn a_stiff_current_source_gives_the_prescribed_pull() {
    // R = 1e4 ohm and F = R·2 A: the coil's time constant L/R ≤ 0.55 H / 1e4 ohm = 5.5e-5 s is
    // 1.6e-3 of a radian at ω = 30 rad/s, and the back-EMF G·w·i is below 1e-3 of R·i, so the
    // current follows U/R = 2·max(0, sin θ) A and the pull is ½·(U/R)²·G(s), G = L0·a/(a + s)²,
    // to 1e-2 of its peak (measured 3.8e-4).
    let p = electromagnetic(&[("R", 1e4), ("F", 2e4), ("t_end", 0.5)]);
    let out = recorded(&p, &RunOptions::default(), 1e-4);
    let tr = out.trajectory.unwrap();
    let (u, fe, s) = (
        tr.column("u").unwrap(),
        tr.column("drive_force").unwrap(),
        tr.column("gap").unwrap(),
    );
    let (t, voltage) = (tr.column("t").unwrap(), tr.column("voltage").unwrap());
    let (l0, a) = (0.5, 0.005);
    let mut worst: f64 = 0.0;
    let mut peak: f64 = 0.0;
    for k in 0..tr.len() {
        let g = l0 * a / ((a + s[k]) * (a + s[k]));
        let prescribed = 0.5 * (voltage[k] / 1e4).powi(2) * g;
        worst = worst.max((fe[k] - prescribed).abs());
        peak = peak.max(prescribed);
        assert!((s[k] - (0.045 - u[k])).abs() < 1e-15);
        let theta = 30.0 * t[k];
        assert!((voltage[k] - 2e4 * theta.sin().max(0.0)).abs() < 1e-9 * 2e4);
    }
    eprintln!("pull: worst {worst} N of a peak {peak} N");
    assert!(peak > 1.0 && worst < 1e-2 * peak, "{worst} of {peak}");
}

#[test]
fn the_coils_energy_closes_the_balance_for_every_waveform() {
    // E_in = D_copper + Δ(½·L·i²) + drive work, and the drive work feeds the mechanics: the
    // whole balance over the energy put in is ≤ 1e-6 (measured ≤ 1e-9) for the event-driven
    // runs; the copper loss is below the energy put in and the efficiency in (0, 1).
    for wave in [0.0, 1.0, 2.0] {
        let s = simulate(
            &electromagnetic(&[("wave", wave), ("t_end", 2.0)]),
            &RunOptions::default(),
        )
        .unwrap();
        assert!(
            s.energy_residual.abs() < 1e-6,
            "wave {wave}: {}",
            s.energy_residual
        );
        assert!(
            s.copper_loss > 0.0 && s.copper_loss < s.input_energy,
            "wave {wave}"
        );
        assert!(
            s.drive_efficiency > 0.0 && s.drive_efficiency < 1.0,
            "wave {wave}"
        );
        assert!(s.drive_work > 0.0 && s.impacts > 0, "wave {wave}: {s:?}");
    }
    // Without a coil (a prescribed force) the energy put in is the drive's work.
    let paper = simulate(&Params::default(), &RunOptions::default()).unwrap();
    assert_eq!(
        (
            paper.input_energy,
            paper.copper_loss,
            paper.drive_efficiency
        ),
        (paper.drive_work, 0.0, 1.0)
    );
}

#[test]
fn electromagnetic_event_driven_and_time_stepping_converge() {
    // Reference: adaptive at rtol 1e-12 (the event method is numeric here too). Time-stepping
    // advances the current by a midpoint step inside Moreau–Jean's: first order at contact
    // changes, below 1e-5 m at dt = 1e-6 s over 1 s.
    for wave in [1.0, 2.0] {
        let p = electromagnetic(&[("wave", wave), ("t_end", 1.0)]);
        let reference = simulate(&p, &adaptive(1e-12)).unwrap().x2_end;
        let errs: Vec<f64> = [1e-4, 1e-5, 1e-6]
            .iter()
            .map(|&dt| (simulate(&p, &timestep(dt)).unwrap().x2_end - reference).abs())
            .collect();
        eprintln!("electromagnetic wave {wave}: x2 = {reference}, timestep errors {errs:?}");
        assert!(errs[2] < 1e-5 && errs[2] < errs[0], "wave {wave}: {errs:?}");
        let loose = simulate(&p, &adaptive(1e-9)).unwrap().x2_end;
        assert!((loose - reference).abs() < 1e-6, "wave {wave}");
    }
}

#[test]
fn an_armature_that_strikes_its_magnet_ends_the_run_with_t_and_mode() {
    // At 60 V the pull, growing as 1/(a + s)² while the gap closes, beats the front stop:
    // the air gap s0 − u closes at t = 0.068358 s. Both methods report it, with the time and
    // the mode, as an error (never a run through the magnet); time-stepping to within dt.
    let p = electromagnetic(&[("F", 60.0)]);
    let strike =
        |o: &RunOptions| match simulate(&p, o) {
            Err(vibrobot_core::SimError::Run(
                vibrobot_core::hybrid::error::RunError::Outside { t, mode, what },
            )) => (t, mode, what),
            other => panic!("{other:?}"),
        };
    let (t, mode, what) = strike(&RunOptions::default());
    assert!((t - 0.068358).abs() < 1e-5, "{t}");
    assert!(what.contains("armature struck the magnet") && mode.contains("stop engaged"));
    let (t_step, _, _) = strike(&timestep(1e-5));
    assert!((t_step - t).abs() < 2e-5, "{t_step} vs {t}");
}

fn rotors(pairs: &[(&str, f64)]) -> Params {
    Params::of("rotors").unwrap().with_values(pairs).unwrap()
}

#[test]
fn a_body_lifts_off_where_its_rotor_outweighs_it() {
    // The front rotor's vertical force me1·r1·ω²·sin(ω·t) = 0.5·0.1·20²·sin(20·t) = 20·sin(20·t)
    // N reaches the body's weight m1·g = 9.81 N at t = asin(9.81/20)/20 = 0.025632 s: the
    // normal force reaches 0 there. The run ends with that time, naming the body; time-
    // stepping finds it within one step.
    let p = rotors(&[("me1", 0.5), ("r1", 0.1), ("omega", 20.0)]);
    let expected = (9.81f64 / 20.0).asin() / 20.0;
    let lift =
        |o: &RunOptions| match simulate(&p, o) {
            Err(vibrobot_core::SimError::Run(
                vibrobot_core::hybrid::error::RunError::Outside { t, what, .. },
            )) => (t, what),
            other => panic!("{other:?}"),
        };
    let (t, what) = lift(&RunOptions::default());
    assert!((t - expected).abs() < 1e-9, "{t} vs {expected}");
    assert!(what.contains("front body lifts off"), "{what}");
    let (t_step, _) = lift(&timestep(1e-5));
    assert!((t_step - expected).abs() <= 1e-5, "{t_step} vs {expected}");
}

#[test]
fn rotors_adaptive_and_time_stepping_converge() {
    // Reference: adaptive at rtol 1e-12; the normal forces, and so the friction limits, change
    // in time. Time-stepping converges at first order where contacts change.
    for n2 in [1.0, -1.0] {
        let p = rotors(&[("n2", n2), ("t_end", 1.0)]);
        let reference = simulate(&p, &adaptive(1e-12)).unwrap();
        let errs: Vec<f64> = [1e-4, 1e-5, 1e-6]
            .iter()
            .map(|&dt| (simulate(&p, &timestep(dt)).unwrap().x2_end - reference.x2_end).abs())
            .collect();
        eprintln!(
            "rotors n2 = {n2}: x2 = {}, timestep errors {errs:?}",
            reference.x2_end
        );
        assert!(reference.x2_end > 0.001, "n2 = {n2}: {}", reference.x2_end);
        assert!(errs[2] < 1e-5 && errs[2] < errs[0], "n2 = {n2}: {errs:?}");
    }
}

/// `two-sided` with damped stops (the direction-reversal study's robot, `docs/direction-reversal.md`).
fn damped_two_sided(pairs: &[(&str, f64)]) -> Params {
    Params::of("two-sided")
        .unwrap()
        .with_values(&[
            ("mu", 1.0),
            ("mu1", 10.0),
            ("mu2", 10.0),
            ("t_end", 10.0),
            ("omega", 43.0),
        ])
        .unwrap()
        .with_values(pairs)
        .unwrap()
}

#[test]
fn the_two_sided_robot_reverses_when_the_rear_stop_is_the_farther_one() {
    // At ω = 43 rad/s (F = 100 N) the damped two-sided robot moves forwards with its rear stop
    // the nearer (delta2 = 0.03 m < delta = 0.04 m) and backwards with it the farther
    // (delta2 = 0.05 m). The values are this study's (the map over omega and delta2,
    // docs/direction-reversal.md, at these points): +0.035408 m/s and −0.038285 m/s, pinned
    // to 1e-6 m/s (a change of the model or the integrator shows here). Independent evidence for the
    // sign: the equations are odd under x → −x with the stops swapped and the drive's phase
    // shifted by π, so the mirrored robot (front clearance 0.03 m, rear 0.04 m, ξ = π) must
    // move at exactly minus the first speed. With equal clearances the robot is its own
    // mirror: both directions are attractors, and the drive's initial phase picks one — from
    // rest at ξ = 0 it moves forwards (+0.040552 m/s, the map's value), at ξ = π backwards at
    // exactly that speed.
    let steady = |p: Params| simulate(&p, &RunOptions::default()).unwrap().steady_speed;
    let nearer = steady(damped_two_sided(&[("delta2", 0.03)]));
    let farther = steady(damped_two_sided(&[("delta2", 0.05)]));
    eprintln!("reversal: nearer rear stop {nearer} m/s, farther {farther} m/s");
    assert!((nearer - 0.035408).abs() < 1e-6, "{nearer}");
    assert!((farther + 0.038285).abs() < 1e-6, "{farther}");
    let mirrored = steady(damped_two_sided(&[
        ("delta", 0.03),
        ("delta2", 0.04),
        ("xi", std::f64::consts::PI),
    ]));
    assert!((mirrored + nearer).abs() < 1e-6, "{mirrored} vs {nearer}");
    let equal = steady(damped_two_sided(&[("delta2", 0.04)]));
    let equal_mirrored = steady(damped_two_sided(&[
        ("delta2", 0.04),
        ("xi", std::f64::consts::PI),
    ]));
    assert!((equal - 0.040552).abs() < 1e-6, "{equal}");
    assert!(
        (equal + equal_mirrored).abs() < 1e-6,
        "{equal} vs {equal_mirrored}"
    );
}

fn jumping(pairs: &[(&str, f64)]) -> Params {
    Params::of("jumping").unwrap().with_values(pairs).unwrap()
}

/// The first mode switch of a recorded run: its time and the modes before and after.
fn first_switch(p: &Params) -> (f64, String, String) {
    let tr = recorded(p, &adaptive(1e-12), 1e-3).trajectory.unwrap();
    let t = tr.column("t").unwrap();
    let k = (1..tr.len())
        .find(|&k| tr.modes[k] != tr.modes[k - 1])
        .unwrap();
    let code = |k: usize| tr.mode_codes[tr.modes[k] as usize].clone();
    (t[k], code(k - 1), code(k))
}

#[test]
fn a_body_dropped_on_its_legs_touches_down_after_the_free_fall_time() {
    // No drive, the body raised so that its feet are 0.02 m above the ground: it falls freely
    // and touches down at √(2·0.02/9.81) = 0.063855 s, to the event's location (1e-9 s).
    let v = jumping(&[("F", 0.0)]);
    let (s, _) = std::f64::consts::FRAC_PI_3.sin_cos();
    let rest_delta = 1.0 * 9.81 * s / 5000.0;
    let p = jumping(&[("F", 0.0), ("y_0", 0.02 + rest_delta * s), ("t_end", 0.1)]);
    assert!(v.validate().is_ok());
    let (t, from, _) = first_switch(&p);
    assert_eq!(from, "flight");
    let expected = (2.0 * 0.02 / 9.81f64).sqrt();
    assert!((t - expected).abs() < 1e-9, "{t} vs {expected}");
}

#[test]
fn on_stuck_feet_the_body_oscillates_along_the_legs_at_their_natural_frequency() {
    // No drive, the body raised z = 0.2 mm above its rest on the legs. Along the legs
    // z'' = −(c/m)·z; the feet's holding force T = −c·z·cot φ (at most 0.58 N) stays within
    // ff·N = 0.2·(m·g − c·z) ≥ 1.76 N forwards and fb·N backwards, so they hold, and
    // y = y_rest + 0.0002·cos(√(c/m)·t), √(c/m) = 70.71 rad/s. (At 1 mm the feet slide.)
    let p = jumping(&[("F", 0.0), ("y_0", 0.0002), ("t_end", 0.5)]);
    let out = recorded(&p, &adaptive(1e-12), 1e-3);
    let tr = out.trajectory.unwrap();
    let (t, y, x2) = (
        tr.column("t").unwrap(),
        tr.column("y").unwrap(),
        tr.column("x2").unwrap(),
    );
    let s = std::f64::consts::FRAC_PI_3.sin();
    let rest = (0.05 - 9.81 * s / 5000.0) * s;
    let w = 5000f64.sqrt();
    for k in 0..tr.len() {
        assert!(
            (y[k] - (rest + 0.0002 * (w * t[k]).cos())).abs() < 1e-10,
            "t = {}",
            t[k]
        );
        // Along the legs: x = y·cot φ − y(0)·cot φ.
        let cot = std::f64::consts::FRAC_PI_3.cos() / s;
        assert!((x2[k] - (y[k] - y[0]) * cot).abs() < 1e-12, "t = {}", t[k]);
    }
    assert_eq!(tr.mode_codes, ["stick"]);
}

#[test]
fn jumping_moves_forwards_and_converges_as_the_tolerance_tightens() {
    // The defaults jump forwards (touch-downs counted as impacts), and the adaptive runs at
    // rtol 1e-9 and 1e-11 approach the run at 1e-12 (measured below 1e-8 m).
    let p = jumping(&[("t_end", 1.0)]);
    let reference = simulate(&p, &adaptive(1e-12)).unwrap();
    assert!(
        reference.x2_end > 0.05 && reference.impacts > 3,
        "{reference:?}"
    );
    for rtol in [1e-9, 1e-11] {
        let s = simulate(&p, &adaptive(rtol)).unwrap();
        eprintln!(
            "jumping rtol {rtol}: |dx2| = {}",
            (s.x2_end - reference.x2_end).abs()
        );
        assert!((s.x2_end - reference.x2_end).abs() < 1e-6, "rtol {rtol}");
    }
    assert!(reference.energy_residual.abs() < 1e-9);
}
