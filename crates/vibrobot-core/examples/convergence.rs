//! Convergence study of the base case: closed-form segments, numeric segments at tightening
//! tolerances, and Moreau–Jean at shrinking steps.
//! `cargo run --release -p vibrobot-core --example convergence`

use std::time::Instant;

use vibrobot_core::hybrid::integrate::{EventDriven, MoreauJean};
use vibrobot_core::{simulate_with_stats, Method, Params, RunOptions};

fn main() {
    let p = Params::default();
    println!(
        "{:<26} {:>16} {:>9} {:>8} {:>8} {:>11} {:>10}",
        "method", "x2(5 s), m", "segments", "impacts", "steps", "energy res", "time"
    );
    let mut methods: Vec<(String, Method)> = vec![(
        "closed form".into(),
        Method::EventDriven(EventDriven::default()),
    )];
    methods.extend([1e-8, 1e-10, 1e-12].iter().map(|&rtol| {
        let ed = EventDriven {
            rtol,
            closed_form: false,
            ..EventDriven::default()
        };
        (format!("numeric rtol {rtol:e}"), Method::EventDriven(ed))
    }));
    methods.extend([1e-4, 1e-5, 1e-6].iter().map(|&dt| {
        (
            format!("timestep dt {dt:e}"),
            Method::TimeStep(MoreauJean { dt }),
        )
    }));
    for (name, method) in methods {
        let options = RunOptions {
            method,
            steady_periods: None,
        };
        let start = Instant::now();
        let (s, stats) = simulate_with_stats(&p, &options).expect("base case runs");
        println!(
            "{name:<26} {:>16.12} {:>9} {:>8} {:>8} {:>11.2e} {:>10.2?}",
            s.x2_end,
            s.segments,
            s.impacts,
            stats.steps,
            s.energy_residual,
            start.elapsed()
        );
    }
}
