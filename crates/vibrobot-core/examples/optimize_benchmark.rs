//! The optimizer against a grid sweep on the same box: maximise the steady speed over
//! (F, ω) ∈ [0, 300] N × [1, 120] rad/s with max_rel_disp ≤ 0.1 m (the paper's input data
//! otherwise, 5 s runs).
//!
//! `cargo run --release -p vibrobot-core --example optimize_benchmark -- [--grid N] [--budget N] [--seeds K]`
//!
//! Prints the best point of an N × N grid (default 200 × 200) and of the optimizer (default
//! budget 1000, seed 1), with the simulations and the wall time of each (one thread), then, with
//! `--seeds K`, how many of the seeds 1..=K reach the grid's best.

use std::time::Instant;

use vibrobot_core::study::optimize::{Objective, Problem, Range, Settings};
use vibrobot_core::{simulate, Params, RunOptions};

fn main() {
    let (mut n, mut budget, mut seeds) = (200usize, Settings::default().budget, 0u64);
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let value: u64 = args
            .next()
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("{a} needs a whole number"));
        match a.as_str() {
            "--grid" => n = value as usize,
            "--budget" => budget = value as usize,
            "--seeds" => seeds = value,
            other => panic!("unknown argument {other}"),
        }
    }
    let (f_lo, f_hi, w_lo, w_hi, stroke) = (0.0, 300.0, 1.0, 120.0, 0.1);
    let base = Params::default();
    let options = RunOptions::default();

    // The grid, values by index.
    let started = Instant::now();
    let mut grid_best = (f64::NEG_INFINITY, 0.0, 0.0);
    for i in 0..n {
        for j in 0..n {
            let force = f_lo + (f_hi - f_lo) * i as f64 / (n - 1) as f64;
            let omega = w_lo + (w_hi - w_lo) * j as f64 / (n - 1) as f64;
            let p = base.with_values(&[("F", force), ("omega", omega)]).unwrap();
            if let Ok(s) = simulate(&p, &options) {
                if s.max_rel_disp <= stroke && s.steady_speed > grid_best.0 {
                    grid_best = (s.steady_speed, force, omega);
                }
            }
        }
    }
    let grid_seconds = started.elapsed().as_secs_f64();

    let problem = Problem::new(
        base,
        vec![
            Range::parse(&base, &format!("F={f_lo}:{f_hi}")).unwrap(),
            Range::parse(&base, &format!("omega={w_lo}:{w_hi}")).unwrap(),
        ],
        Objective::parse("steady_speed", None).unwrap(),
        vec![format!("max_rel_disp<={stroke}").parse().unwrap()],
        options,
    )
    .unwrap();
    let solve = |seed| {
        let settings = Settings {
            budget,
            seed,
            ..Settings::default()
        };
        problem.solve(&settings).unwrap()
    };
    let started = Instant::now();
    let outcome = solve(Settings::default().seed);
    let opt_seconds = started.elapsed().as_secs_f64();
    let best = outcome.best();
    let sims = outcome.trials.len();
    println!(
        "grid      {n} x {n} = {} simulations, {grid_seconds:.2} s: steady_speed {:.6} m/s at F = {:.4} N, omega = {:.4} rad/s",
        n * n,
        grid_best.0,
        grid_best.1,
        grid_best.2
    );
    println!(
        "optimizer {sims} simulations, {opt_seconds:.3} s (seed 1): steady_speed {:.6} m/s at F = {:.4} N, omega = {:.4} rad/s, feasible {}",
        best.assessment.objective,
        best.x[0],
        best.x[1],
        best.assessment.feasible()
    );
    println!(
        "ratio     {:.1}x fewer simulations, {:.1}x less time; optimum - grid best = {:+.6} m/s",
        (n * n) as f64 / sims as f64,
        grid_seconds / opt_seconds,
        best.assessment.objective - grid_best.0
    );
    if seeds > 0 {
        let reached = (1..=seeds)
            .filter(|&seed| {
                let o = solve(seed);
                o.best().assessment.feasible() && o.best().assessment.objective >= grid_best.0
            })
            .count();
        println!("seeds     {reached} of {seeds} reach the grid's best");
    }
}
