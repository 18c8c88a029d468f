//! Observers: what a run reports, as it runs.
//!
//! An integrator hands each accepted piece of trajectory (one mode, with its dense output) and
//! each mode switch to an [`Observer`]; the observer may stop the run. Measurements, trajectory
//! recording, stroboscopic sampling — all are observers, so nothing is stored unless asked for,
//! and a run that records nothing allocates nothing. Observers compose as tuples.

/// Whether the producer should go on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Flow {
    /// Keep integrating.
    Continue,
    /// Stop the run now (the run reports that it was stopped).
    Stop,
}

impl Flow {
    /// `Stop` if either is `Stop`.
    #[inline]
    pub fn and(self, other: Flow) -> Flow {
        if self == Flow::Stop || other == Flow::Stop {
            Flow::Stop
        } else {
            Flow::Continue
        }
    }
}

/// A piece of trajectory inside one mode, `[t0, t1]`, that can be evaluated anywhere inside.
pub trait Piece<const N: usize> {
    /// Start time, s.
    fn t0(&self) -> f64;
    /// End time, s.
    fn t1(&self) -> f64;
    /// State at the start.
    fn x0(&self) -> &[f64; N];
    /// State at the end.
    fn x1(&self) -> &[f64; N];
    /// State at `t ∈ [t0, t1]` (interpolated to the integrator's order).
    fn eval(&self, t: f64, out: &mut [f64; N]);
    /// As [`Piece::eval`] where only the motion is needed: components that are quadratures
    /// (energy accumulators) may be left as they were at `t0` when that is cheaper.
    fn eval_motion(&self, t: f64, out: &mut [f64; N]) {
        self.eval(t, out)
    }
}

/// How a [`Stretch`] is evaluated inside: any `Fn(t, out)` (dense output, linear interpolation),
/// or a type that also has a cheaper motion-only evaluation (a closed-form segment).
pub trait Interpolant<const N: usize> {
    /// State at `t`.
    fn at(&self, t: f64, out: &mut [f64; N]);
    /// State at `t` where only the motion is needed (see [`Piece::eval_motion`]).
    fn motion_at(&self, t: f64, out: &mut [f64; N]) {
        self.at(t, out)
    }
}

impl<const N: usize, F: Fn(f64, &mut [f64; N])> Interpolant<N> for F {
    fn at(&self, t: f64, out: &mut [f64; N]) {
        self(t, out)
    }
}

/// A piece given by its two ends and an interpolant (the integrators' pieces: dense output,
/// closed form, linear interpolation).
pub struct Stretch<'a, const N: usize, F> {
    /// Start time, s.
    pub t0: f64,
    /// End time, s.
    pub t1: f64,
    /// State at the start.
    pub x0: &'a [f64; N],
    /// State at the end.
    pub x1: &'a [f64; N],
    /// State at any `t ∈ [t0, t1]`.
    pub interp: F,
}

impl<const N: usize, F: Interpolant<N>> Piece<N> for Stretch<'_, N, F> {
    fn t0(&self) -> f64 {
        self.t0
    }
    fn t1(&self) -> f64 {
        self.t1
    }
    fn x0(&self) -> &[f64; N] {
        self.x0
    }
    fn x1(&self) -> &[f64; N] {
        self.x1
    }
    fn eval(&self, t: f64, out: &mut [f64; N]) {
        self.interp.at(t, out)
    }
    fn eval_motion(&self, t: f64, out: &mut [f64; N]) {
        self.interp.motion_at(t, out)
    }
}

/// A mode switch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Event<const N: usize, Mo> {
    /// Time, s.
    pub t: f64,
    /// State after the switch (velocities of contacts that came to rest are exactly zero).
    pub x: [f64; N],
    /// Mode before.
    pub from: Mo,
    /// Mode after.
    pub to: Mo,
    /// Which guard triggered it (the model documents the indices).
    pub guard: usize,
}

/// Receives a run as it is produced.
pub trait Observer<const N: usize, Mo: Copy> {
    /// The run starts at `(t, x)` in `mode`.
    fn start(&mut self, _t: f64, _x: &[f64; N], _mode: Mo) -> Flow {
        Flow::Continue
    }
    /// One accepted piece of trajectory in `mode`.
    fn piece<P: Piece<N>>(&mut self, _mode: Mo, _piece: &P) -> Flow {
        Flow::Continue
    }
    /// A mode switch.
    fn event(&mut self, _event: &Event<N, Mo>) -> Flow {
        Flow::Continue
    }
    /// The run ends at `(t, x)` in `mode` (also after a stop).
    fn finish(&mut self, _t: f64, _x: &[f64; N], _mode: Mo) {}
}

/// Observes nothing.
impl<const N: usize, Mo: Copy> Observer<N, Mo> for () {}

impl<const N: usize, Mo: Copy, A: Observer<N, Mo>, B: Observer<N, Mo>> Observer<N, Mo> for (A, B) {
    fn start(&mut self, t: f64, x: &[f64; N], mode: Mo) -> Flow {
        self.0.start(t, x, mode).and(self.1.start(t, x, mode))
    }
    fn piece<P: Piece<N>>(&mut self, mode: Mo, piece: &P) -> Flow {
        self.0.piece(mode, piece).and(self.1.piece(mode, piece))
    }
    fn event(&mut self, event: &Event<N, Mo>) -> Flow {
        self.0.event(event).and(self.1.event(event))
    }
    fn finish(&mut self, t: f64, x: &[f64; N], mode: Mo) {
        self.0.finish(t, x, mode);
        self.1.finish(t, x, mode);
    }
}

impl<const N: usize, Mo: Copy, A: Observer<N, Mo> + ?Sized> Observer<N, Mo> for &mut A {
    fn start(&mut self, t: f64, x: &[f64; N], mode: Mo) -> Flow {
        (**self).start(t, x, mode)
    }
    fn piece<P: Piece<N>>(&mut self, mode: Mo, piece: &P) -> Flow {
        (**self).piece(mode, piece)
    }
    fn event(&mut self, event: &Event<N, Mo>) -> Flow {
        (**self).event(event)
    }
    fn finish(&mut self, t: f64, x: &[f64; N], mode: Mo) {
        (**self).finish(t, x, mode)
    }
}

/// An observer that may be absent (`None` observes nothing).
impl<const N: usize, Mo: Copy, A: Observer<N, Mo>> Observer<N, Mo> for Option<A> {
    #[inline]
    fn start(&mut self, t: f64, x: &[f64; N], mode: Mo) -> Flow {
        self.as_mut()
            .map_or(Flow::Continue, |o| o.start(t, x, mode))
    }
    #[inline]
    fn piece<P: Piece<N>>(&mut self, mode: Mo, piece: &P) -> Flow {
        self.as_mut()
            .map_or(Flow::Continue, |o| o.piece(mode, piece))
    }
    #[inline]
    fn event(&mut self, event: &Event<N, Mo>) -> Flow {
        self.as_mut().map_or(Flow::Continue, |o| o.event(event))
    }
    #[inline]
    fn finish(&mut self, t: f64, x: &[f64; N], mode: Mo) {
        if let Some(o) = self {
            o.finish(t, x, mode)
        }
    }
}

/// Samples the state at evenly spaced times `t_first + k·spacing` (computed by index), e.g.
/// once per excitation period for a stroboscopic map, calling `sink(k, t, x)` for each.
pub struct Sampler<F> {
    t_first: f64,
    spacing: f64,
    next: u64,
    sink: F,
}

impl<F> Sampler<F> {
    /// Sample at `t_first + k·spacing`, k = 0, 1, …
    pub fn new(t_first: f64, spacing: f64, sink: F) -> Self {
        Sampler {
            t_first,
            spacing,
            next: 0,
            sink,
        }
    }

    fn time(&self, k: u64) -> f64 {
        self.t_first + k as f64 * self.spacing
    }
}

impl<const N: usize, Mo: Copy, F: FnMut(u64, f64, &[f64; N]) -> Flow> Observer<N, Mo>
    for Sampler<F>
{
    fn start(&mut self, t: f64, x: &[f64; N], _mode: Mo) -> Flow {
        // Skip sample times before the start; take one that falls exactly on it.
        while self.time(self.next) < t {
            self.next += 1;
        }
        if self.time(self.next) == t {
            self.next += 1;
            return (self.sink)(self.next - 1, t, x);
        }
        Flow::Continue
    }

    fn piece<P: Piece<N>>(&mut self, _mode: Mo, piece: &P) -> Flow {
        let mut x = [0.0; N];
        loop {
            let ts = self.time(self.next);
            if ts > piece.t1() {
                return Flow::Continue;
            }
            if ts == piece.t1() {
                x = *piece.x1();
            } else {
                piece.eval(ts, &mut x);
            }
            self.next += 1;
            if (self.sink)(self.next - 1, ts, &x) == Flow::Stop {
                return Flow::Stop;
            }
        }
    }
}
