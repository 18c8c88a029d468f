//! Times one scenario for side-by-side comparisons with other tools (`bench/peers/`).
//!
//! `cargo run --release -p vibrobot-core --example timing -- [--set KEY=VALUE]... [--path closed|numeric] [--runs N]`
//!
//! Prints one JSON object: the scenario's `x2_end`, `segments`, the path, the number of runs,
//! and the mean wall time per run in seconds (single thread, recording off).

use std::time::Instant;

use vibrobot_core::hybrid::integrate::EventDriven;
use vibrobot_core::{simulate, Method, Params, RunOptions};

fn main() {
    let mut p = Params::default();
    let mut runs = 200usize;
    let mut closed_form = true;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let value = args.next().unwrap_or_else(|| panic!("{a} needs a value"));
        match a.as_str() {
            "--set" => {
                let (k, v) = value.split_once('=').expect("--set KEY=VALUE");
                p.set(k, v.parse().expect("numeric value"))
                    .expect("valid parameter");
            }
            "--runs" => runs = value.parse().expect("--runs N"),
            "--path" => closed_form = value == "closed",
            other => panic!("unknown argument {other}"),
        }
    }
    let options = RunOptions {
        method: Method::EventDriven(EventDriven {
            closed_form,
            ..EventDriven::default()
        }),
        steady_periods: None,
    };
    let first = simulate(&p, &options).expect("scenario runs");
    let start = Instant::now();
    for _ in 0..runs {
        std::hint::black_box(simulate(std::hint::black_box(&p), &options).unwrap());
    }
    let per_run = start.elapsed().as_secs_f64() / runs as f64;
    println!(
        "{{\"x2_end\": {}, \"segments\": {}, \"path\": \"{}\", \"runs\": {runs}, \"seconds_per_run\": {per_run:e}}}",
        first.x2_end,
        first.segments,
        if closed_form { "closed" } else { "numeric" }
    );
}
