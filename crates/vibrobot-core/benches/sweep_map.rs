//! The speed map of the sweep issue: a 100 × 100 grid of (ω ∈ [10, 60] rad/s, F ∈ [50, 300] N)
//! at t_end = 5 s, every point a full `simulate` run, on 1 and on 2 threads. Criterion reports
//! points per second (throughput); the 2-thread figure over the 1-thread one, measured in the
//! same run, is the scaling ratio.
//!
//! `cargo bench -p vibrobot-core --bench sweep_map` (about 3 minutes on 2 cores).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use rayon::prelude::*;
use vibrobot_core::study::sweep::{Axis, Grid, MAX_POINTS};
use vibrobot_core::{Params, RunOptions};

fn speed_map(c: &mut Criterion) {
    let grid = Grid::new(
        vec![
            Axis::new(&Params::default(), "omega", 10.0, 60.0, 100).unwrap(),
            Axis::new(&Params::default(), "F", 50.0, 300.0, 100).unwrap(),
        ],
        MAX_POINTS,
    )
    .unwrap();
    let base = Params::default(); // t_end = 5 s
    let options = RunOptions::default();
    let mut group = c.benchmark_group("speed map 100x100, t_end 5 s");
    group.sample_size(10);
    group.throughput(Throughput::Elements(grid.len()));
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        group.bench_with_input(BenchmarkId::new("threads", threads), &threads, |b, _| {
            b.iter(|| {
                pool.install(|| {
                    (0..grid.len())
                        .into_par_iter()
                        .map(|i| {
                            grid.evaluate(&base, &options, i)
                                .map_or(0.0, |s| s.mean_speed)
                        })
                        .sum::<f64>()
                })
            })
        });
    }
    group.finish();
}

criterion_group!(benches, speed_map);
criterion_main!(benches);
