//! Base case of the paper (5 s simulated, recording off, one thread), with a long run to show
//! that the cost is linear in the simulated time, and the Moreau–Jean cross-check as a
//! baseline measured in the same run.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use vibrobot_core::integrate::MoreauJean;
use vibrobot_core::{simulate, Method, Params, RunOptions};

fn base_case(c: &mut Criterion) {
    let p = Params::default();
    let event = RunOptions::default();
    c.bench_function("base case 5 s, event-driven rtol 1e-10", |b| {
        b.iter(|| simulate(black_box(&p), &event, &mut ()).unwrap())
    });
    let mut long = p;
    long.t_end = 50.0;
    c.bench_function("base case 50 s, event-driven rtol 1e-10", |b| {
        b.iter(|| simulate(black_box(&long), &event, &mut ()).unwrap())
    });
    let timestep = RunOptions {
        method: Method::TimeStep(MoreauJean { dt: 1e-5 }),
        ..RunOptions::default()
    };
    c.bench_function("base case 5 s, Moreau-Jean dt 1e-5", |b| {
        b.iter(|| simulate(black_box(&p), &timestep, &mut ()).unwrap())
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30);
    targets = base_case
}
criterion_main!(benches);
