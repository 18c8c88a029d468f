//! Base case of the paper (5 s simulated, recording off, one thread): closed-form segments
//! against numeric (adaptive DOP853) segments and Moreau–Jean, measured in the same run, and the
//! same data on the two-sided robot; plus a long steady run (1000 excitation periods) to show
//! the cost per period, and the floor of the closed-form path: its segments built and their
//! guards evaluated with no search at all; and every robot of the library with its defaults.

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use vibrobot_core::hybrid::integrate::certified::{first_certified_crossing, Start};
use vibrobot_core::hybrid::integrate::event_driven::PROBE;
use vibrobot_core::hybrid::integrate::{EventDriven, MoreauJean};
use vibrobot_core::hybrid::model::{ClosedForm, ClosedSegment, GuardBounds, HybridModel};
use vibrobot_core::hybrid::observe::{Flow, Observer, Piece};
use vibrobot_core::robots::two_mass::{Mode, TwoMass, DIM};
use vibrobot_core::{simulate, Method, Params, RunOptions, RunRequest};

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
        b.iter(|| simulate(black_box(&p), &closed).unwrap())
    });
    c.bench_function("base 5 s/numeric rtol 1e-10", |b| {
        b.iter(|| simulate(black_box(&p), &numeric).unwrap())
    });
    c.bench_function("base 5 s/Moreau-Jean dt 1e-5", |b| {
        b.iter(|| simulate(black_box(&p), &timestep).unwrap())
    });
    // The same data on the robot with a rear stop: both stops engage (88 impacts and 460
    // segments in 5 s, against the paper robot's 27 and 167).
    let two_sided = Params::of("two-sided").unwrap();
    c.bench_function("two-sided 5 s/closed form", |b| {
        b.iter(|| simulate(black_box(&two_sided), &closed).unwrap())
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
            let run = p.with_t_end(n as f64 * p.period());
            group.throughput(Throughput::Elements(n));
            group.bench_with_input(BenchmarkId::new(name, n), &run, |b, run| {
                b.iter(|| simulate(black_box(run), &o).unwrap())
            });
        }
    }
    group.finish();
}

/// The base case's segments as the run produced them: start, end, start state and mode.
#[derive(Default)]
struct Segments(Vec<(f64, f64, [f64; DIM], Mode)>);

impl Observer<DIM, Mode> for Segments {
    fn piece<P: Piece<DIM>>(&mut self, mode: Mode, piece: &P) -> Flow {
        self.0.push((piece.t0(), piece.t1(), *piece.x0(), mode));
        Flow::Continue
    }
}

/// Replays `pieces` (recorded from a run of `p`): each segment built from its recorded start
/// state and its first crossing found, as the run does; returns the number of guard
/// evaluations and each segment's end.
fn search_segments(
    model: &TwoMass,
    p: &Params,
    pieces: &[(f64, f64, [f64; DIM], Mode)],
    seg: &mut <TwoMass as ClosedForm<DIM>>::Segment,
    work: &mut [GuardBounds; 2],
    ends: &mut Vec<f64>,
) -> u64 {
    ends.clear();
    // As the run: a segment may end at its own start unless the last one did so at that
    // instant.
    let (mut evals, mut ended_at_start) = (0, None);
    for (t0, _, x0, mode) in pieces {
        let t0 = black_box(*t0);
        assert!(model.closed_segment(t0, x0, *mode, seg));
        let start = Start {
            probe: PROBE * model.max_step(*mode),
            may_end_at_start: ended_at_start != Some(t0),
        };
        let crossing = first_certified_crossing(&*seg, t0, p.t_end(), start, work, &mut evals);
        ended_at_start = crossing.filter(|c| c.t == t0).map(|c| c.t);
        let end = crossing.map_or(p.t_end(), |c| c.t);
        model.segment_ended(seg, end);
        ends.push(end);
    }
    evals
}

/// Where a closed-form run's time goes, in tiers measured side by side on the base case's own
/// 167 segments (recorded once from a run):
///
/// * `whole run`: [`simulate`];
/// * `segments built and searched`: [`search_segments`], checked to make the run's 514
///   evaluations and to end every segment where the run did, but without the transitions, end
///   states and measurements;
/// * `segments built, evaluations past the start/k`: each segment built and its guards
///   evaluated at its start, then `k` more times inside it — the last at its end, which keeps
///   the drive's phase for the next segment as the run does — each evaluation after the last
///   one's values, as in a search, but with no search between them. A certified search needs at
///   least one evaluation past a segment's start (`k = 1`, the floor of any search on these
///   closed forms); the run makes 2.08 on the mean.
fn floor(c: &mut Criterion) {
    let p = Params::default();
    let model = TwoMass::from_params(&p);
    let mut recorded = Segments::default();
    let request = RunRequest::new(p, RunOptions::default());
    let stats = vibrobot_core::run::observe::<DIM, 2, TwoMass, _>(&request, &mut recorded)
        .unwrap()
        .stats;
    let pieces = recorded.0;
    let mut seg = <TwoMass as ClosedForm<DIM>>::Segment::default();
    let mut work: [GuardBounds; 2] = Default::default();
    let mut ends = Vec::with_capacity(pieces.len());
    let evals = search_segments(&model, &p, &pieces, &mut seg, &mut work, &mut ends);
    assert_eq!(
        evals, stats.closed_form_evals,
        "the replay makes the run's evaluations"
    );
    for ((_, t1, _, _), end) in pieces.iter().zip(&ends) {
        assert_eq!(
            t1.to_bits(),
            end.to_bits(),
            "the replay ends each segment where the run did"
        );
    }
    let mut group = c.benchmark_group("floor");
    let closed = options(Method::EventDriven(EventDriven::default()));
    group.bench_function("whole run", |b| {
        b.iter(|| simulate(black_box(&p), &closed).unwrap())
    });
    group.bench_function("segments built and searched", |b| {
        b.iter(|| search_segments(&model, &p, &pieces, &mut seg, &mut work, &mut ends))
    });
    for evals in [1usize, 2] {
        let mut gb = GuardBounds::default();
        group.bench_function(
            BenchmarkId::new("segments built, evaluations past the start", evals),
            |b| {
                b.iter(|| {
                    let mut acc = 0.0;
                    for (t0, t1, x0, mode) in &pieces {
                        // Each segment after the last one's values, as in a run.
                        let t0 = *t0 + acc * 1e-300;
                        assert!(model.closed_segment(t0, x0, *mode, &mut seg));
                        seg.guards(t0, &mut gb);
                        acc += gb.g[0];
                        for e in (0..evals).rev() {
                            let t = t1 - (t1 - t0) * 0.3 * e as f64 + acc * 1e-300;
                            seg.guards(t, &mut gb);
                            acc += gb.g[0];
                        }
                        model.segment_ended(&seg, *t1);
                    }
                    acc
                })
            },
        );
    }
    group.finish();
}

/// Every robot of the library with its defaults (5 s simulated but where a table says
/// otherwise), by the default method (`event`: closed-form segments where the model has them),
/// next to the paper's: `models/NAME`.
fn models(c: &mut Criterion) {
    let mut group = c.benchmark_group("models");
    for entry in vibrobot_core::robots::ROBOTS {
        let p = Params::new(entry.robot);
        let o = RunOptions::default();
        group.bench_function(entry.robot.name(), |b| {
            b.iter(|| simulate(black_box(&p), &o).unwrap())
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(3));
    targets = base_case, periods, floor, models
}
criterion_main!(benches);
