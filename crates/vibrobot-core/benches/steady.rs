//! The steady-state analysis's costs against one period's simulation: one application of the
//! stroboscopic map, a Newton iteration's Jacobian by finite differences and by the
//! variational equations, a whole orbit search, and the continuation of the base case's orbit
//! over omega in [10, 60] rad/s (one thread). The orbit diagram's and the basin map's
//! benchmarks run the CLI on two threads (BENCHMARKS.md).

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use vibrobot_core::steady::continuation::{follow, ContinuationOptions};
use vibrobot_core::steady::orbit::{self, Jacobian, OrbitOptions};
use vibrobot_core::steady::Section;
use vibrobot_core::{Params, RunOptions};

fn steady(c: &mut Criterion) {
    let p = Params::default()
        .with_values(&[("F", 10.0), ("omega", 25.0)])
        .unwrap();
    let o = orbit::find(&p, &OrbitOptions::default()).unwrap();
    let section = Section::new(&p, RunOptions::default()).unwrap();
    let s = o.fixed_point.clone();
    c.bench_function("steady/one period (P once)", |b| {
        b.iter(|| section.run(black_box(&s), 1, false).unwrap())
    });
    c.bench_function("steady/Jacobian by finite differences", |b| {
        b.iter(|| {
            orbit::jacobian(
                &section,
                black_box(&s),
                1,
                &o.scale,
                Jacobian::FiniteDifferences,
            )
            .unwrap()
        })
    });
    c.bench_function("steady/Jacobian by variational equations", |b| {
        b.iter(|| {
            orbit::jacobian(&section, black_box(&s), 1, &o.scale, Jacobian::Variational).unwrap()
        })
    });
    c.bench_function("steady/orbit search F=10 omega=25", |b| {
        b.iter(|| orbit::find(black_box(&p), &OrbitOptions::default()).unwrap())
    });
    let base = Params::default();
    c.bench_function("steady/continuation of the base case omega 10..60", |b| {
        b.iter(|| {
            follow(
                black_box(&base),
                "omega",
                10.0,
                60.0,
                &ContinuationOptions::default(),
            )
            .unwrap()
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = steady
}
criterion_main!(benches);
