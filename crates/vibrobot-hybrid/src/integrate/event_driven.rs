//! The event-driven hybrid integrator.
//!
//! A run is a chain of *segments*, one per mode interval. Each segment is advanced either in
//! closed form (where the model provides it: [`ClosedForm`], root isolation by
//! [`super::certified::first_certified_crossing`]) or numerically: [`Dop853`] (8th order, adaptive,
//! 7th-order dense output) with the guards checked on the dense output after every step
//! ([`crate::event::first_sampled_crossing`]). At the first crossing the segment is cut there, the
//! model's transition picks the new mode (projecting the state: a contact that comes to rest gets
//! an exactly zero relative velocity), and the next segment starts from the event. Every mode
//! switch is a located event.
//!
//! A run fails with a typed error that says where (t, mode) if the events accumulate (Zeno: many
//! events in a vanishing time span), if the step size underflows, or if a step budget runs out.

use crate::error::RunError;
use crate::event::{first_sampled_crossing, Crossing, SUBSTEPS};
use crate::integrate::certified;
use crate::integrate::dop853::{initial_step, next_step_size, Dop853, Tolerance};
use crate::integrate::RunStats;
use crate::model::{ClosedForm, ClosedSegment, GuardBounds, Guards, HybridModel, MAX_GUARDS};
use crate::observe::{Event, Flow, Interpolant, Observer, Stretch};

/// Degenerate starts of a segment are decided over this fraction of the mode's step bound (an
/// eighth of its shortest period): far below any physical time scale, far above round-off.
pub const PROBE: f64 = 1e-6;

/// Settings of the event-driven integrator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EventDriven {
    /// Relative tolerance of the local error of numeric segments; the absolute tolerance of
    /// each component is `rtol · abs_scale` of the model. Default 1e-10.
    pub rtol: f64,
    /// Use closed-form segments where the model has them (default `true`); `false` integrates
    /// every segment numerically (the cross-check).
    pub closed_form: bool,
    /// Most steps (accepted and rejected, plus closed-form segments) per run. Default 10⁸.
    pub max_steps: u64,
    /// This many consecutive events within [`EventDriven::zeno_span`] count as Zeno. Default 64.
    pub zeno_events: usize,
    /// Time span (relative to max(1, |t|)) within which `zeno_events` events are Zeno. Default 1e-10.
    pub zeno_span: f64,
    /// Carry the state's quadratures (energy accumulators) through closed-form segments
    /// (default `true`); `false` ends each one by [`ClosedSegment::motion`], which leaves them
    /// as they were at the segment's start: for runs that read only the motion. The motion is
    /// the same either way (the model's `motion` and `state` agree on it).
    pub quadratures: bool,
}

impl Default for EventDriven {
    fn default() -> Self {
        EventDriven {
            rtol: 1e-10,
            closed_form: true,
            max_steps: 100_000_000,
            zeno_events: 64,
            zeno_span: 1e-10,
            quadratures: true,
        }
    }
}

/// How a segment ended.
enum SegmentEnd {
    /// A guard crossed; the state is at the crossing, still in the old mode.
    Crossing(Crossing),
    /// `t_end` reached.
    Reached,
    /// The observer asked to stop.
    Stopped,
}

/// Advances one segment from `(t, x)` in `mode`, reporting pieces to the observer and leaving
/// `(t, x)` at the segment's end.
trait Segments<const N: usize, M: HybridModel<N>> {
    #[allow(clippy::too_many_arguments)]
    fn advance<O: Observer<N, M::Mode>>(
        &mut self,
        model: &M,
        t: &mut f64,
        x: &mut [f64; N],
        mode: M::Mode,
        t_end: f64,
        observer: &mut O,
        stats: &mut RunStats,
    ) -> Result<SegmentEnd, RunError>;
}

/// Numeric segments: DOP853 with guards checked on the dense output.
struct Numeric<const N: usize> {
    stepper: Dop853<N>,
    tol: Tolerance<N>,
    max_steps: u64,
    /// Proposed next step size (`None`: choose afresh).
    h: Option<f64>,
}

impl<const N: usize> Numeric<N> {
    fn new<M: HybridModel<N>>(model: &M, settings: &EventDriven) -> Self {
        let scale = model.abs_scale();
        let mut atol = [0.0; N];
        for i in 0..N {
            atol[i] = settings.rtol * scale[i];
        }
        Numeric {
            stepper: Dop853::new(),
            tol: Tolerance {
                rtol: settings.rtol,
                atol,
            },
            max_steps: settings.max_steps,
            h: None,
        }
    }
}

impl<const N: usize, M: HybridModel<N>> Segments<N, M> for Numeric<N> {
    fn advance<O: Observer<N, M::Mode>>(
        &mut self,
        model: &M,
        t: &mut f64,
        x: &mut [f64; N],
        mode: M::Mode,
        t_end: f64,
        observer: &mut O,
        stats: &mut RunStats,
    ) -> Result<SegmentEnd, RunError> {
        let mut f = |t: f64, x: &[f64; N], dx: &mut [f64; N]| model.rhs(t, x, mode, dx);
        let mut dx = [0.0; N];
        f(*t, x, &mut dx);
        let h_max = model.max_step(mode);
        let mut h = match self.h {
            Some(h) => h,
            None => initial_step(&mut f, *t, x, &dx, &self.tol, h_max),
        };
        let mut x_new = [0.0; N];
        let mut dx_new = [0.0; N];
        let mut times = [0.0; SUBSTEPS + 1];
        let mut samples = [Guards::default(); SUBSTEPS + 1];
        let guards_at = |s: f64, xs: &[f64; N], dxs: &[f64; N]| {
            let mut g = Guards::default();
            model.guards(s, xs, dxs, mode, &mut g);
            g
        };
        samples[0] = guards_at(*t, x, &dx);
        // A guard that starts at zero or below without rising — a contact just broken away
        // with its holding force at the bound, whose sliding velocity starts at zero with a
        // rate that is round-off — is decided at `t0 + probe`, as on closed-form segments: the
        // first step ends there, with those guards out of the search, and the mode is left
        // there if one of them is still negative. Without it a round-off dip at the start is
        // an event, and the contact sticks again at once. (A guard below zero but rising, as
        // after an impact placed just past its root, is left to the search as before.)
        let probe = PROBE * h_max;
        let mut pending = [false; MAX_GUARDS];
        for k in 0..samples[0].len {
            pending[k] = samples[0].g[k] <= 0.0 && samples[0].dg[k] <= 0.0;
        }
        let mut resume_h = pending
            .contains(&true)
            .then(|| std::mem::replace(&mut h, probe));
        while *t < t_end {
            if stats.steps + stats.rejected >= self.max_steps {
                return Err(RunError::StepLimit {
                    t: *t,
                    limit: self.max_steps,
                    mode: mode.to_string(),
                });
            }
            h = h.min(h_max);
            let last = *t + h >= t_end * (1.0 - 4.0 * f64::EPSILON);
            if last {
                h = t_end - *t;
            }
            if h < 16.0 * f64::EPSILON * t.abs().max(1e-3) && !last {
                return Err(RunError::StepUnderflow {
                    t: *t,
                    h,
                    mode: mode.to_string(),
                });
            }
            let err = self
                .stepper
                .step(&mut f, *t, x, &dx, h, &self.tol, &mut x_new, &mut dx_new);
            // NaN counts as a rejection.
            if err.is_nan() || err > 1.0 {
                stats.rejected += 1;
                h = if err.is_finite() {
                    next_step_size(h, err)
                } else {
                    0.1 * h
                };
                continue;
            }
            stats.steps += 1;
            let t_new = if last { t_end } else { *t + h };
            let h_next = next_step_size(h, err);
            self.stepper.prepare_dense(&mut f);
            if !x_new.iter().all(|v| v.is_finite()) {
                return Err(RunError::NonFinite {
                    t: t_new,
                    mode: mode.to_string(),
                });
            }
            // Guards on the dense output.
            let stepper = &self.stepper;
            let eval = |s: f64| {
                let mut xs = [0.0; N];
                let mut dxs = [0.0; N];
                stepper.dense(s, &mut xs);
                stepper.dense_derivative(s, &mut dxs);
                guards_at(s, &xs, &dxs)
            };
            for j in 0..=SUBSTEPS {
                times[j] = if j == SUBSTEPS {
                    t_new
                } else {
                    *t + (t_new - *t) * j as f64 / SUBSTEPS as f64
                };
            }
            samples[SUBSTEPS] = guards_at(t_new, &x_new, &dx_new);
            for j in 1..SUBSTEPS {
                samples[j] = eval(times[j]);
            }
            let crossing = if let Some(h_resume) = resume_h.take() {
                // The probe step: the pending guards out of the search, then decided at its end.
                let mut masked = samples;
                for sample in &mut masked {
                    for k in (0..sample.len).filter(|&k| pending[k]) {
                        sample.g[k] = f64::INFINITY;
                    }
                }
                h = h_resume;
                first_sampled_crossing(&times, &masked, eval).or_else(|| {
                    (0..samples[SUBSTEPS].len)
                        .find(|&k| pending[k] && samples[SUBSTEPS].g[k] < 0.0)
                        .map(|guard| Crossing { t: t_new, guard })
                })
            } else {
                first_sampled_crossing(&times, &samples, eval)
            };
            let (t_cut, x_cut) = match crossing {
                Some(c) => {
                    let mut xe = [0.0; N];
                    stepper.dense(c.t, &mut xe);
                    (c.t, xe)
                }
                None => (t_new, x_new),
            };
            let flow = observer.piece(
                mode,
                &Stretch {
                    t0: *t,
                    t1: t_cut,
                    x0: x,
                    x1: &x_cut,
                    interp: |s: f64, out: &mut [f64; N]| stepper.dense(s, out),
                },
            );
            *t = t_cut;
            *x = x_cut;
            dx = dx_new;
            self.h = Some(if crossing.is_some() {
                h_next.min(h)
            } else {
                h_next
            });
            h = h_next;
            if let Some(c) = crossing {
                return Ok(if flow == Flow::Stop {
                    SegmentEnd::Stopped
                } else {
                    SegmentEnd::Crossing(c)
                });
            }
            if flow == Flow::Stop {
                return Ok(SegmentEnd::Stopped);
            }
            samples[0] = samples[SUBSTEPS];
        }
        Ok(SegmentEnd::Reached)
    }
}

/// Closed-form segments where the model has them, numeric ones elsewhere.
struct Closed<const N: usize, S> {
    numeric: Numeric<N>,
    /// The current segment, rebuilt in place at every mode switch.
    segment: S,
    /// The root search's guard buffers, kept for the whole run.
    guards: [GuardBounds; 2],
    /// The instant at which the last closed-form segment ended at its own start, if it did.
    ended_at_start: Option<f64>,
    /// [`EventDriven::quadratures`].
    quadratures: bool,
}

/// A closed-form segment as the interpolant of a [`Stretch`]: its state, or just its motion.
struct ClosedInterp<'a, S>(&'a S);

impl<const N: usize, S: ClosedSegment<N>> Interpolant<N> for ClosedInterp<'_, S> {
    fn at(&self, t: f64, out: &mut [f64; N]) {
        self.0.state(t, out)
    }
    fn motion_at(&self, t: f64, out: &mut [f64; N]) {
        self.0.motion(t, out)
    }
}

impl<const N: usize, M: ClosedForm<N>> Segments<N, M> for Closed<N, M::Segment> {
    fn advance<O: Observer<N, M::Mode>>(
        &mut self,
        model: &M,
        t: &mut f64,
        x: &mut [f64; N],
        mode: M::Mode,
        t_end: f64,
        observer: &mut O,
        stats: &mut RunStats,
    ) -> Result<SegmentEnd, RunError> {
        if !model.closed_segment(*t, x, mode, &mut self.segment) {
            return self
                .numeric
                .advance(model, t, x, mode, t_end, observer, stats);
        }
        let segment = &self.segment;
        if stats.steps >= self.numeric.max_steps {
            return Err(RunError::StepLimit {
                t: *t,
                limit: self.numeric.max_steps,
                mode: mode.to_string(),
            });
        }
        let start = certified::Start {
            probe: PROBE * model.max_step(mode),
            may_end_at_start: self.ended_at_start != Some(*t),
        };
        let crossing = certified::first_certified_crossing(
            segment,
            *t,
            t_end,
            start,
            &mut self.guards,
            &mut stats.closed_form_evals,
        );
        self.ended_at_start = crossing.filter(|c| c.t == *t).map(|c| c.t);
        stats.steps += 1;
        let t_cut = crossing.map_or(t_end, |c| c.t);
        let mut x_cut = [0.0; N];
        if self.quadratures {
            segment.state(t_cut, &mut x_cut);
        } else {
            segment.motion(t_cut, &mut x_cut);
        }
        model.segment_ended(segment, t_cut);
        if !x_cut.iter().all(|v| v.is_finite()) {
            return Err(RunError::NonFinite {
                t: t_cut,
                mode: mode.to_string(),
            });
        }
        let flow = observer.piece(
            mode,
            &Stretch {
                t0: *t,
                t1: t_cut,
                x0: x,
                x1: &x_cut,
                interp: ClosedInterp(segment),
            },
        );
        *t = t_cut;
        *x = x_cut;
        Ok(match (flow, crossing) {
            (Flow::Stop, _) => SegmentEnd::Stopped,
            (_, Some(c)) => SegmentEnd::Crossing(c),
            (_, None) => SegmentEnd::Reached,
        })
    }
}

impl EventDriven {
    /// Integrate `model` from `(t0, x0)` to `t_end` numerically, reporting to `observer`.
    ///
    /// Returns the statistics, the final state and the final mode. A stop requested by the
    /// observer ends the run early without error (`RunStats::stopped`).
    pub fn run<const N: usize, M, O>(
        &self,
        model: &M,
        t0: f64,
        x0: [f64; N],
        t_end: f64,
        observer: &mut O,
    ) -> Result<(RunStats, [f64; N], M::Mode), RunError>
    where
        M: HybridModel<N>,
        O: Observer<N, M::Mode>,
    {
        self.drive(
            &mut Numeric::new(model, self),
            model,
            t0,
            x0,
            t_end,
            observer,
        )
    }

    /// As [`EventDriven::run`], with closed-form segments wherever the model has them (unless
    /// [`EventDriven::closed_form`] is off).
    pub fn run_closed_form<const N: usize, M, O>(
        &self,
        model: &M,
        t0: f64,
        x0: [f64; N],
        t_end: f64,
        observer: &mut O,
    ) -> Result<(RunStats, [f64; N], M::Mode), RunError>
    where
        M: ClosedForm<N>,
        O: Observer<N, M::Mode>,
    {
        if !self.closed_form {
            return self.run(model, t0, x0, t_end, observer);
        }
        let mut closed = Closed {
            numeric: Numeric::new(model, self),
            segment: M::Segment::default(),
            guards: Default::default(),
            ended_at_start: None,
            quadratures: self.quadratures,
        };
        self.drive(&mut closed, model, t0, x0, t_end, observer)
    }

    /// The chain of segments and mode switches.
    fn drive<const N: usize, M, O, S>(
        &self,
        segments: &mut S,
        model: &M,
        t0: f64,
        x0: [f64; N],
        t_end: f64,
        observer: &mut O,
    ) -> Result<(RunStats, [f64; N], M::Mode), RunError>
    where
        M: HybridModel<N>,
        O: Observer<N, M::Mode>,
        S: Segments<N, M>,
    {
        let mut stats = RunStats {
            segments: 1,
            ..RunStats::default()
        };
        let mut t = t0;
        let mut x = x0;
        let mut mode = model.initial_mode(t, &mut x);
        if let Some(what) = model.outside(mode) {
            return Err(RunError::Outside {
                t,
                mode: mode.to_string(),
                what,
            });
        }
        let zeno_n = self.zeno_events.clamp(2, 64);
        let mut recent = [f64::NEG_INFINITY; 64];
        let mut stopped = observer.start(t, &x, mode) == Flow::Stop;
        while !stopped && t < t_end {
            match segments.advance(model, &mut t, &mut x, mode, t_end, observer, &mut stats)? {
                SegmentEnd::Reached => break,
                SegmentEnd::Stopped => stopped = true,
                SegmentEnd::Crossing(c) => {
                    let from = mode;
                    mode = model.transition(t, &mut x, mode, c.guard);
                    if let Some(what) = model.outside(mode) {
                        return Err(RunError::Outside {
                            t,
                            mode: from.to_string(),
                            what,
                        });
                    }
                    stats.events += 1;
                    stats.segments += 1;
                    let k = stats.events as usize;
                    recent[k % 64] = t;
                    if k >= zeno_n {
                        let span = t - recent[(k - zeno_n + 1) % 64];
                        if span <= self.zeno_span * t.abs().max(1.0) {
                            return Err(RunError::Zeno {
                                t,
                                mode: mode.to_string(),
                                count: zeno_n,
                                span,
                            });
                        }
                    }
                    let event = Event {
                        t,
                        x,
                        from,
                        to: mode,
                        guard: c.guard,
                    };
                    stopped = observer.event(&event) == Flow::Stop;
                }
            }
        }
        stats.stopped = stopped;
        stats.t_end = t;
        observer.finish(t, &x, mode);
        Ok((stats, x, mode))
    }
}
