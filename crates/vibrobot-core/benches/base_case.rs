//! Base case of the paper (5 s simulated, recording off, one thread): closed-form segments
//! against numeric (adaptive DOP853) segments and Moreau–Jean, measured in the same run, plus a
//! long steady run (1000 excitation periods) to show the cost per period.

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use vibrobot_core::integrate::{EventDriven, MoreauJean};
use vibrobot_core::{simulate, Method, Params, RunOptions};

fn options(method: Method) -> RunOptions {
    RunOptions {
        method,
        steady_periods: None,
    }
}

fn base_case(c: &mut Criterion) {
    let p = Params::default();
    let closed = options(Method::EventDriven(EventDriven::default()));
    let numeric = options(Method::EventDriven(EventDriven {
        closed_form: false,
        ..EventDriven::default()
    }));
    let timestep = options(Method::TimeStep(MoreauJean { dt: 1e-5 }));
    c.bench_function("base 5 s/closed form", |b| {
        b.iter(|| simulate(black_box(&p), &closed, &mut ()).unwrap())
    });
    c.bench_function("base 5 s/numeric rtol 1e-10", |b| {
        b.iter(|| simulate(black_box(&p), &numeric, &mut ()).unwrap())
    });
    c.bench_function("base 5 s/Moreau-Jean dt 1e-5", |b| {
        b.iter(|| simulate(black_box(&p), &timestep, &mut ()).unwrap())
    });
}

/// Cost against simulated time: excitation periods per second, for 10, 100 and 1000 periods.
fn periods(c: &mut Criterion) {
    let p = Params::default();
    let mut group = c.benchmark_group("periods");
    for (name, closed_form) in [("closed form", true), ("numeric", false)] {
        let o = options(Method::EventDriven(EventDriven {
            closed_form,
            ..EventDriven::default()
        }));
        for n in [10u64, 100, 1000] {
            let mut run = p;
            run.t_end = n as f64 * p.period();
            group.throughput(Throughput::Elements(n));
            group.bench_with_input(BenchmarkId::new(name, n), &run, |b, run| {
                b.iter(|| simulate(black_box(run), &o, &mut ()).unwrap())
            });
        }
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(3));
    targets = base_case, periods
}
criterion_main!(benches);
