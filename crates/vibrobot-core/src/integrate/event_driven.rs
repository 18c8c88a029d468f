//! The event-driven hybrid integrator.
//!
//! Within a mode the flow is smooth and integrated by [`Dop853`] (8th order, adaptive, 7th-order
//! dense output). After every accepted step the mode's guards are checked on the dense output
//! ([`crate::event::first_crossing`]); at the first crossing the step is cut there, the model's
//! transition picks the new mode (projecting the state: a contact that comes to rest gets an
//! exactly zero relative velocity), and integration restarts from the event. Each step therefore
//! lies in one mode, and every mode switch is a located event.
//!
//! A run fails with a typed error that says where (t, mode) if the events accumulate (Zeno: many
//! events in a vanishing time span), if the step size underflows, or if a step budget runs out.

use crate::error::SimError;
use crate::event::{first_crossing, SUBSTEPS};
use crate::integrate::dop853::{initial_step, next_step_size, Dop853, Tolerance};
use crate::integrate::RunStats;
use crate::model::{Guards, HybridModel};
use crate::observe::{Event, Flow, Observer, Piece};

/// Settings of the event-driven integrator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EventDriven {
    /// Relative tolerance of the local error; the absolute tolerance of each component is
    /// `rtol · abs_scale` of the model. Default 1e-10.
    pub rtol: f64,
    /// Most steps (accepted and rejected) per run. Default 10⁸.
    pub max_steps: u64,
    /// This many consecutive events within [`EventDriven::zeno_span`] count as Zeno. Default 64.
    pub zeno_events: usize,
    /// Time span (relative to max(1, |t|)) within which `zeno_events` events are Zeno. Default 1e-10.
    pub zeno_span: f64,
}

impl Default for EventDriven {
    fn default() -> Self {
        EventDriven {
            rtol: 1e-10,
            max_steps: 100_000_000,
            zeno_events: 64,
            zeno_span: 1e-10,
        }
    }
}

/// A DOP853 step seen through its dense output, cut at `t1`.
struct DensePiece<'a, const N: usize> {
    stepper: &'a Dop853<N>,
    t0: f64,
    t1: f64,
    x0: &'a [f64; N],
    x1: &'a [f64; N],
}

impl<const N: usize> Piece<N> for DensePiece<'_, N> {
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
        self.stepper.dense(t, out);
    }
}

/// Ring of the last few event times, for the Zeno test.
struct Recent {
    times: [f64; 64],
    count: usize,
}

impl EventDriven {
    /// Integrate `model` from `(t0, x0)` to `t_end`, reporting to `observer`.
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
    ) -> Result<(RunStats, [f64; N], M::Mode), SimError>
    where
        M: HybridModel<N>,
        O: Observer<N, M::Mode>,
    {
        let scale = model.abs_scale();
        let mut atol = [0.0; N];
        for i in 0..N {
            atol[i] = self.rtol * scale[i];
        }
        let tol = Tolerance {
            rtol: self.rtol,
            atol,
        };
        let f = |t: f64, x: &[f64; N], mode: M::Mode, dx: &mut [f64; N]| model.rhs(t, x, mode, dx);

        let mut stats = RunStats::default();
        let mut t = t0;
        let mut x = x0;
        let mut mode = model.initial_mode(t, &mut x);
        let mut dx = [0.0; N];
        f(t, &x, mode, &mut dx);
        stats.segments = 1;
        let mut stepper = Dop853::<N>::new();
        let mut h = {
            let mut fm = |t: f64, x: &[f64; N], d: &mut [f64; N]| f(t, x, mode, d);
            initial_step(&mut fm, t, &x, &dx, &tol, model.max_step(mode))
        };
        let mut recent = Recent {
            times: [f64::NEG_INFINITY; 64],
            count: 0,
        };
        let zeno_n = self.zeno_events.clamp(2, 64);

        if observer.start(t, &x, mode) == Flow::Stop {
            stats.stopped = true;
            observer.finish(t, &x, mode);
            return Ok((stats, x, mode));
        }

        let mut x_new = [0.0; N];
        let mut dx_new = [0.0; N];
        let mut times = [0.0; SUBSTEPS + 1];
        let mut samples = [Guards::default(); SUBSTEPS + 1];
        // Whether samples[0] holds the guards at (t, x) already (the previous step's end).
        let mut start_guards_valid = false;
        while t < t_end {
            if stats.steps + stats.rejected >= self.max_steps {
                return Err(SimError::StepLimit {
                    t,
                    limit: self.max_steps,
                    mode: mode.to_string(),
                });
            }
            h = h.min(model.max_step(mode));
            let last = t + h >= t_end * (1.0 - 4.0 * f64::EPSILON);
            if last {
                h = t_end - t;
            }
            let min_h = 16.0 * f64::EPSILON * t.abs().max(1e-3);
            if h < min_h && !last {
                return Err(SimError::StepUnderflow {
                    t,
                    h,
                    mode: mode.to_string(),
                });
            }
            let err = {
                let mut fm = |t: f64, x: &[f64; N], d: &mut [f64; N]| f(t, x, mode, d);
                stepper.step(&mut fm, t, &x, &dx, h, &tol, &mut x_new, &mut dx_new)
            };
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
            let t_new = if last { t_end } else { t + h };
            let h_next = next_step_size(h, err);
            {
                let mut fm = |t: f64, x: &[f64; N], d: &mut [f64; N]| f(t, x, mode, d);
                stepper.prepare_dense(&mut fm);
            }
            if !x_new.iter().all(|v| v.is_finite()) {
                return Err(SimError::NonFinite {
                    t: t_new,
                    mode: mode.to_string(),
                });
            }

            // Guards on the dense output.
            let guards_at = |s: f64, xs: &[f64; N], dxs: &[f64; N]| {
                let mut g = Guards::default();
                model.guards(s, xs, dxs, mode, &mut g);
                g
            };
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
                    t + (t_new - t) * j as f64 / SUBSTEPS as f64
                };
            }
            if !start_guards_valid {
                samples[0] = guards_at(t, &x, &dx);
            }
            samples[SUBSTEPS] = guards_at(t_new, &x_new, &dx_new);
            for j in 1..SUBSTEPS {
                samples[j] = eval(times[j]);
            }
            let crossing = first_crossing(&times, &samples, eval);

            let Some(c) = crossing else {
                let flow = observer.piece(
                    mode,
                    &DensePiece {
                        stepper: &stepper,
                        t0: t,
                        t1: t_new,
                        x0: &x,
                        x1: &x_new,
                    },
                );
                t = t_new;
                x = x_new;
                dx = dx_new;
                h = h_next;
                samples[0] = samples[SUBSTEPS];
                start_guards_valid = true;
                if flow == Flow::Stop {
                    stats.stopped = true;
                    break;
                }
                continue;
            };

            // Cut the step at the event and switch mode.
            let mut x_event = [0.0; N];
            stepper.dense(c.t, &mut x_event);
            let flow = observer.piece(
                mode,
                &DensePiece {
                    stepper: &stepper,
                    t0: t,
                    t1: c.t,
                    x0: &x,
                    x1: &x_event,
                },
            );
            let from = mode;
            mode = model.transition(c.t, &mut x_event, mode, c.guard);
            t = c.t;
            x = x_event;
            f(t, &x, mode, &mut dx);
            start_guards_valid = false;
            stats.events += 1;
            stats.segments += 1;
            h = h_next.min(h);

            recent.times[recent.count % 64] = t;
            recent.count += 1;
            if recent.count >= zeno_n {
                let oldest = recent.times[(recent.count - zeno_n) % 64];
                let span = t - oldest;
                if span <= self.zeno_span * t.abs().max(1.0) {
                    return Err(SimError::Zeno {
                        t,
                        mode: mode.to_string(),
                        count: zeno_n,
                        span,
                    });
                }
            }
            let flow = flow.and(observer.event(&Event {
                t,
                x,
                from,
                to: mode,
                guard: c.guard,
            }));
            if flow == Flow::Stop {
                stats.stopped = true;
                break;
            }
        }
        stats.t_end = t;
        observer.finish(t, &x, mode);
        Ok((stats, x, mode))
    }
}
