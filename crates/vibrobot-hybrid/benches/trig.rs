//! `sin` and `cos` of two arguments: two scalar `trig::sin_cos` against one `trig::sin_cos2`,
//! with the platform's `f64::sin_cos` for scale, on 512 pairs of arguments in [0, 30] (the
//! moderate phases of the closed forms' hot loop).
//!
//! "throughput": independent pairs, summed. "latency": each pair's arguments shifted by a
//! negligible multiple of the previous pair's results, so that the evaluations run one after
//! another as in a root search.
//!
//! `cargo bench -p vibrobot-core --bench trig` (under a minute).

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use vibrobot_hybrid::trig::{sin_cos, sin_cos2};

const PAIRS: usize = 512;

fn arguments() -> Vec<[f64; 2]> {
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 30.0
    };
    (0..PAIRS).map(|_| [next(), next()]).collect()
}

fn scalar(x: [f64; 2]) -> ([f64; 2], [f64; 2]) {
    let (s0, c0) = sin_cos(x[0]);
    let (s1, c1) = sin_cos(x[1]);
    ([s0, s1], [c0, c1])
}

fn platform(x: [f64; 2]) -> ([f64; 2], [f64; 2]) {
    let (s0, c0) = x[0].sin_cos();
    let (s1, c1) = x[1].sin_cos();
    ([s0, s1], [c0, c1])
}

#[inline(always)]
fn throughput(args: &[[f64; 2]], f: impl Fn([f64; 2]) -> ([f64; 2], [f64; 2])) -> f64 {
    args.iter()
        .map(|&x| {
            let (s, c) = f(x);
            (s[0] + c[1]) * (s[1] + c[0])
        })
        .sum()
}

#[inline(always)]
fn latency(args: &[[f64; 2]], f: impl Fn([f64; 2]) -> ([f64; 2], [f64; 2])) -> f64 {
    let mut r = 0.0;
    for &[a, b] in args {
        let (s, c) = f([a + r, b + r]);
        r = (s[0] + c[1]) * (s[1] + c[0]) * 1e-300;
    }
    r
}

fn pairs(c: &mut Criterion) {
    let args = arguments();
    for (name, chained) in [("throughput", false), ("latency", true)] {
        let mut group = c.benchmark_group(format!("sin_cos pairs in [0, 30]/{name}"));
        group.throughput(Throughput::Elements(PAIRS as u64));
        macro_rules! bench {
            ($label:expr, $f:expr) => {
                group.bench_function($label, |b| {
                    if chained {
                        b.iter(|| latency(black_box(&args), $f))
                    } else {
                        b.iter(|| throughput(black_box(&args), $f))
                    }
                })
            };
        }
        bench!("2x trig::sin_cos", scalar);
        bench!("trig::sin_cos2", sin_cos2);
        bench!("2x f64::sin_cos", platform);
        group.finish();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(2));
    targets = pairs
}
criterion_main!(benches);
