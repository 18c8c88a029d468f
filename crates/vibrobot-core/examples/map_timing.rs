//! Times the speed map of the sweep issue in-process, for side-by-side comparisons with other
//! tools (`bench/peers/`): a grid of (ω ∈ [10, 60] rad/s, F ∈ [50, 300] N), 100 × 100 by
//! default, every point a full `simulate` run (closed-form path, the defaults otherwise), on
//! `--threads` threads (rayon), one untimed warm-up map, then `--repeat` timed maps.
//!
//! `cargo run --release -p vibrobot-core --example map_timing -- [--threads N] [--repeat R]
//! [--t-end S] [--omega-points N] [--force-points N] [--dump FILE]`
//!
//! Prints one JSON object: the number of points, the threads, the best and median wall time
//! of the whole map in seconds, every repetition's time, the points that failed and the total
//! number of segments. `--dump FILE` writes one line per point, `index omega F x2_end
//! segments evals` (points numbered as `Grid` does: ω slowest; `evals` the closed-form guard
//! evaluations, from a separate untimed pass), x2_end NaN where a point failed.

use std::io::Write;
use std::time::Instant;

use rayon::prelude::*;
use vibrobot_core::study::sweep::{Axis, Grid, MAX_POINTS};
use vibrobot_core::{simulate_with_stats, Params, RunOptions};

fn main() {
    let mut threads = 2usize;
    let mut repeat = 5usize;
    let mut t_end = 5.0f64;
    let (mut n_omega, mut n_force) = (100u64, 100u64);
    let mut dump: Option<String> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let value = args.next().unwrap_or_else(|| panic!("{a} needs a value"));
        match a.as_str() {
            "--threads" => threads = value.parse().expect("--threads N"),
            "--repeat" => repeat = value.parse().expect("--repeat R"),
            "--t-end" => t_end = value.parse().expect("--t-end S"),
            "--omega-points" => n_omega = value.parse().expect("--omega-points N"),
            "--force-points" => n_force = value.parse().expect("--force-points N"),
            "--dump" => dump = Some(value),
            other => panic!("unknown argument {other}"),
        }
    }
    let mut base = Params::default();
    base.set("t_end", t_end).expect("valid t_end");
    let grid = Grid::new(
        vec![
            Axis::new(&base, "omega", 10.0, 60.0, n_omega).unwrap(),
            Axis::new(&base, "F", 50.0, 300.0, n_force).unwrap(),
        ],
        MAX_POINTS,
    )
    .unwrap();
    let options = RunOptions::default();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let map = || -> Vec<(f64, u64)> {
        pool.install(|| {
            (0..grid.len())
                .into_par_iter()
                .map(|i| {
                    grid.evaluate(&base, &options, i)
                        .map_or((f64::NAN, 0), |s| (s.x2_end, s.segments))
                })
                .collect()
        })
    };
    let mut points = map(); // warm-up: threads started, pages touched
    let mut seconds = Vec::with_capacity(repeat);
    for _ in 0..repeat {
        let start = Instant::now();
        points = std::hint::black_box(map());
        seconds.push(start.elapsed().as_secs_f64());
    }
    let mut sorted = seconds.clone();
    sorted.sort_by(f64::total_cmp);
    let best = sorted.first().copied().unwrap_or(f64::NAN);
    let median = if sorted.is_empty() {
        f64::NAN
    } else if sorted.len() % 2 == 1 {
        sorted[sorted.len() / 2]
    } else {
        0.5 * (sorted[sorted.len() / 2 - 1] + sorted[sorted.len() / 2])
    };
    if let Some(path) = &dump {
        let evals: Vec<u64> = pool.install(|| {
            (0..grid.len())
                .into_par_iter()
                .map(|i| {
                    grid.params(&base, i)
                        .ok()
                        .and_then(|p| simulate_with_stats(&p, &options).ok())
                        .map_or(0, |(_, stats)| stats.closed_form_evals)
                })
                .collect()
        });
        let mut out = std::io::BufWriter::new(std::fs::File::create(path).expect("dump file"));
        for (i, (x2, segments)) in points.iter().enumerate() {
            let v = grid.values(i as u64);
            writeln!(
                out,
                "{i} {:?} {:?} {x2:?} {segments} {}",
                v[0], v[1], evals[i]
            )
            .expect("dump write");
        }
    }
    let failed = points.iter().filter(|p| p.0.is_nan()).count();
    let segments: u64 = points.iter().map(|p| p.1).sum();
    let listed: Vec<String> = seconds.iter().map(|s| format!("{s:e}")).collect();
    println!(
        "{{\"points\": {}, \"threads\": {threads}, \"repeat\": {repeat}, \"t_end\": {t_end}, \
         \"best_s\": {best:e}, \"median_s\": {median:e}, \"seconds\": [{}], \
         \"failed_points\": {failed}, \"segments_total\": {segments}}}",
        grid.len(),
        listed.join(", ")
    );
}
