//! Excitation that changes in time: accelerating, decelerating and stopping the robot by
//! changing the drive's amplitude and frequency (the paper's "accelerating and decelerating by
//! means of changing the frequency and the amplitude").
//!
//! A [`Schedule`] is a list of [`Stage`]s, each ending at an absolute time. A *hold* stage sets
//! `F` and `ω` at its start (a step) and keeps them; a *ramp* stage takes them linearly from
//! their values at its start to its own by its end. Before the first stage the drive is the
//! parameters' `F` and `ω`; after the last one its values are held to `t_end`. The phase is
//! kept continuous, `θ(t) = ξ + ∫₀ᵗ ω dt`, and the drive is `F(t)·sin θ(t)`.
//!
//! A run with a schedule is a chain of runs, one per [`Span`] of the drive (a time interval in
//! which `F` and `ω` are constant or linear), each a two-mass model built for its span
//! ([`TwoMass::driven`]): a constant span is the plain model with `ξ` shifted to carry the
//! phase, so it keeps the closed-form segments; a ramp has no closed form (a chirp) and is
//! integrated numerically. At a span's end the state carries over, the contacts at rest are
//! re-decided for the new drive (a step in `F` may break a contact loose), and observers see
//! one run with an event ([`DRIVE_CHANGE`]) at each change. Adjacent stages with the same
//! constant drive are one span, so a schedule that never changes the drive gives the plain
//! run, bit for bit.

use thiserror::Error;

use crate::analysis::{steady_window, Measure, Summary};
use crate::error::{ParamError, SimError};
use crate::integrate::RunStats;
use crate::model::two_mass::{Mode, TwoMass, DIM};
use crate::observe::{Event, Flow, Observer, Piece};
use crate::params::{self, Params};
use crate::simulate::{Method, RunOptions};

/// `Event::guard` of a change of the drive (not a guard of the model).
pub const DRIVE_CHANGE: usize = usize::MAX - 1;

/// How a stage reaches its values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Change {
    /// Step to the values at the stage's start and hold them.
    Hold,
    /// Go linearly from the values at the stage's start to the stage's values at its end.
    Ramp,
}

/// One stage of a schedule.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stage {
    /// End of the stage (absolute time), s.
    pub until: f64,
    /// Drive amplitude, N (`None`: as before).
    pub force: Option<f64>,
    /// Drive frequency, rad/s (`None`: as before).
    pub omega: Option<f64>,
    /// Step and hold, or ramp.
    pub change: Change,
}

/// A schedule that cannot be used.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ScheduleError {
    /// No stage at all.
    #[error("a schedule needs at least one stage")]
    Empty,
    /// A stage does not end after the previous one (or after 0).
    #[error("stage {stage}: `until` = {until} s must be later than {previous} s (stages end in increasing time)")]
    Order {
        /// Stage number, from 1.
        stage: usize,
        /// Its end.
        until: f64,
        /// The previous stage's end (0 for the first).
        previous: f64,
    },
    /// A value outside its parameter's domain.
    #[error("stage {stage}: {source}")]
    Value {
        /// Stage number, from 1.
        stage: usize,
        /// What the parameter allows.
        source: ParamError,
    },
}

/// A validated schedule.
#[derive(Clone, Debug, PartialEq)]
pub struct Schedule {
    stages: Vec<Stage>,
}

/// The drive over `[t0, t1]`: amplitude and frequency linear in time, phase continuous.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Span {
    /// Start, s.
    pub t0: f64,
    /// End, s.
    pub t1: f64,
    /// Amplitude at the start and the end, N.
    pub force: (f64, f64),
    /// Frequency at the start and the end, rad/s.
    pub omega: (f64, f64),
    /// Phase at the start, rad.
    pub theta0: f64,
}

impl Span {
    /// Whether amplitude and frequency are constant.
    pub fn is_constant(&self) -> bool {
        self.force.0 == self.force.1 && self.omega.0 == self.omega.1
    }

    /// Rates of amplitude (N/s) and frequency (rad/s²).
    fn rates(&self) -> (f64, f64) {
        if self.is_constant() {
            return (0.0, 0.0);
        }
        let d = self.t1 - self.t0;
        (
            (self.force.1 - self.force.0) / d,
            (self.omega.1 - self.omega.0) / d,
        )
    }

    /// Amplitude at `t`, N.
    pub fn force_at(&self, t: f64) -> f64 {
        self.force.0 + self.rates().0 * (t - self.t0)
    }

    /// Frequency at `t`, rad/s.
    pub fn omega_at(&self, t: f64) -> f64 {
        self.omega.0 + self.rates().1 * (t - self.t0)
    }

    /// Phase at `t`, rad.
    pub fn phase_at(&self, t: f64) -> f64 {
        let tau = t - self.t0;
        self.theta0 + self.omega.0 * tau + 0.5 * self.rates().1 * tau * tau
    }

    /// Drive force `F(t)·sin θ(t)` and its rate, N and N/s.
    #[inline]
    pub fn drive(&self, t: f64) -> (f64, f64) {
        let (df, dw) = self.rates();
        let tau = t - self.t0;
        let f = self.force.0 + df * tau;
        let w = self.omega.0 + dw * tau;
        let (s, c) = (self.theta0 + self.omega.0 * tau + 0.5 * dw * tau * tau).sin_cos();
        (f * s, df * s + f * w * c)
    }

    /// The time in the span at which the phase is `theta` (the phase only grows), if any.
    pub fn time_at_phase(&self, theta: f64) -> Option<f64> {
        let d = theta - self.theta0;
        if d < 0.0 || theta > self.phase_at(self.t1) {
            return None;
        }
        let (_, a) = self.rates();
        let w0 = self.omega.0;
        // θ0 + w0·τ + a·τ²/2 = θ, in the form that does not cancel.
        let tau = 2.0 * d / (w0 + (w0 * w0 + 2.0 * a * d).max(0.0).sqrt());
        Some((self.t0 + tau).min(self.t1))
    }
}

impl Schedule {
    /// A schedule, checked: stages end in increasing time after 0, amplitudes `≥ 0` and
    /// frequencies `> 0` (the domains of `F` and `omega`).
    pub fn new(stages: Vec<Stage>) -> Result<Schedule, ScheduleError> {
        if stages.is_empty() {
            return Err(ScheduleError::Empty);
        }
        let mut previous = 0.0;
        for (k, s) in stages.iter().enumerate() {
            let stage = k + 1;
            if !(s.until.is_finite() && s.until > previous) {
                return Err(ScheduleError::Order {
                    stage,
                    until: s.until,
                    previous,
                });
            }
            previous = s.until;
            for (key, value) in [("F", s.force), ("omega", s.omega)] {
                if let Some(v) = value {
                    let spec = params::spec(key).expect("drive parameter");
                    if !spec.domain.contains(v) {
                        return Err(ScheduleError::Value {
                            stage,
                            source: ParamError::OutOfDomain {
                                key: spec.key,
                                value: v,
                                expected: spec.domain.describe(),
                            },
                        });
                    }
                }
            }
        }
        Ok(Schedule { stages })
    }

    /// The stages.
    pub fn stages(&self) -> &[Stage] {
        &self.stages
    }

    /// The drive of a run of `p` (from 0 to `p.t_end`) as spans, adjacent constant spans with
    /// the same values merged.
    pub fn spans(&self, p: &Params) -> Vec<Span> {
        let mut spans: Vec<Span> = Vec::new();
        let (mut t, mut f, mut w, mut theta) = (0.0, p.force, p.omega, p.xi);
        let ends = self
            .stages
            .iter()
            .map(Some)
            .chain(std::iter::once(None::<&Stage>));
        for stage in ends {
            if t >= p.t_end {
                break;
            }
            let (until, f1, w1, change) = match stage {
                Some(s) => (
                    s.until.min(p.t_end),
                    s.force.unwrap_or(f),
                    s.omega.unwrap_or(w),
                    s.change,
                ),
                None => (p.t_end, f, w, Change::Hold),
            };
            let mut span = match change {
                Change::Hold => Span {
                    t0: t,
                    t1: until,
                    force: (f1, f1),
                    omega: (w1, w1),
                    theta0: theta,
                },
                Change::Ramp => {
                    // A ramp cut short by t_end ends where it has got to.
                    let s = (until - t) / (stage.expect("a ramp is a stage").until - t);
                    Span {
                        t0: t,
                        t1: until,
                        force: (f, f + s * (f1 - f)),
                        omega: (w, w + s * (w1 - w)),
                        theta0: theta,
                    }
                }
            };
            if let Some(last) = spans.last_mut() {
                if last.is_constant()
                    && span.is_constant()
                    && (last.force.1, last.omega.1) == (span.force.0, span.omega.0)
                {
                    last.t1 = span.t1;
                    span = *last;
                    spans.pop();
                }
            }
            (t, f, w, theta) = (span.t1, span.force.1, span.omega.1, span.phase_at(span.t1));
            spans.push(span);
        }
        spans
    }
}

/// The start of every drive cycle in `[0, t_end]` of a run driven by `spans`: the times at
/// which the phase is `ξ + 2πk`.
pub fn cycle_starts(spans: &[Span]) -> Vec<f64> {
    let Some(first) = spans.first() else {
        return Vec::new();
    };
    let xi = first.theta0;
    let mut out = vec![first.t0];
    let mut k = 1u64;
    for span in spans {
        loop {
            let theta = xi + std::f64::consts::TAU * k as f64;
            match span.time_at_phase(theta) {
                Some(t) => {
                    out.push(t);
                    k += 1;
                }
                None => break,
            }
        }
    }
    out
}

/// Passes one run of a chain to the observer of the whole chain: the first run's start as the
/// start, every later run's start as a [`DRIVE_CHANGE`] event, and no finish (the chain
/// finishes once).
struct Link<'a, O> {
    inner: &'a mut O,
    previous: Option<Mode>,
}

impl<O: Observer<DIM, Mode>> Observer<DIM, Mode> for Link<'_, O> {
    fn start(&mut self, t: f64, x: &[f64; DIM], mode: Mode) -> Flow {
        match self.previous {
            None => self.inner.start(t, x, mode),
            Some(from) => self.inner.event(&Event {
                t,
                x: *x,
                from,
                to: mode,
                guard: DRIVE_CHANGE,
            }),
        }
    }
    fn piece<P: Piece<DIM>>(&mut self, mode: Mode, piece: &P) -> Flow {
        self.inner.piece(mode, piece)
    }
    fn event(&mut self, event: &Event<DIM, Mode>) -> Flow {
        self.inner.event(event)
    }
}

/// The shortest drive period over `spans` (that of the fastest frequency reached), s.
pub fn shortest_period(spans: &[Span]) -> f64 {
    let fastest = spans
        .iter()
        .map(|s| s.omega.0.max(s.omega.1))
        .fold(0.0, f64::max);
    std::f64::consts::TAU / fastest
}

/// Simulate the robot with `params`, its drive following `schedule`, measuring the run and
/// reporting it to `observer`. The steady speed is measured over whole periods of the drive's
/// frequency at `t_end`.
pub fn simulate_schedule<O: Observer<DIM, Mode>>(
    params: &Params,
    schedule: &Schedule,
    options: &RunOptions,
    observer: &mut O,
) -> Result<(Summary, RunStats), SimError> {
    // In the order of `simulate`: the options before the clock's resolution.
    params.validate_fields()?;
    let spans = schedule.spans(params);
    let last = spans.last().expect("t_end > 0 gives a span");
    let at_end = Params {
        omega: last.omega_at(params.t_end),
        ..*params
    };
    options.validate(&at_end)?;
    params.check_resolution()?;
    let (window_start, periods) =
        steady_window(0.0, params.t_end, at_end.period(), options.steady_periods)
            .expect("validated");
    let models: Vec<TwoMass> = spans.iter().map(|s| TwoMass::driven(params, s)).collect();
    let mut measure = Measure::new(&models[0], window_start, periods);
    let mut both = (&mut measure, observer);
    let mut x = models[0].initial_state();
    let mut total = RunStats::default();
    let mut mode = None;
    for (span, model) in spans.iter().zip(&models) {
        let mut link = Link {
            inner: &mut both,
            previous: mode,
        };
        let (stats, x_end, m) = match options.method {
            Method::EventDriven(ed) => ed.run_closed_form(model, span.t0, x, span.t1, &mut link)?,
            Method::TimeStep(mj) => mj.run(model, span.t0, x, span.t1, &mut link)?,
        };
        total.steps += stats.steps;
        total.rejected += stats.rejected;
        total.closed_form_evals += stats.closed_form_evals;
        total.events += stats.events + u64::from(mode.is_some());
        total.t_end = stats.t_end;
        total.stopped = stats.stopped;
        x = x_end;
        mode = Some(m);
        if stats.stopped {
            break;
        }
    }
    total.segments = total.events + 1;
    both.finish(total.t_end, &x, mode.expect("one span at least"));
    Ok((measure.summary().expect("finish was called"), total))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::Recorder;
    use crate::simulate::simulate_with_stats;

    fn hold(until: f64, force: Option<f64>, omega: Option<f64>) -> Stage {
        Stage {
            until,
            force,
            omega,
            change: Change::Hold,
        }
    }

    #[test]
    fn a_schedule_that_never_changes_the_drive_is_the_plain_run_bit_for_bit() {
        let p = Params::default();
        let o = RunOptions::default();
        let mut plain = Recorder::new(1e-3);
        let (s_plain, st_plain) = simulate_with_stats(&p, &o, &mut plain).unwrap();
        // One stage with the parameters' values, and three stages that restate them.
        for stages in [
            vec![hold(10.0, Some(100.0), Some(30.0))],
            vec![
                hold(1.0, None, None),
                hold(2.5, Some(100.0), None),
                hold(4.0, None, Some(30.0)),
            ],
        ] {
            let schedule = Schedule::new(stages).unwrap();
            assert_eq!(schedule.spans(&p).len(), 1);
            let mut rec = Recorder::new(1e-3);
            let (s, st) = simulate_schedule(&p, &schedule, &o, &mut rec).unwrap();
            assert_eq!(s, s_plain);
            assert_eq!(st, st_plain);
            assert_eq!(rec.rows, plain.rows);
        }
    }

    #[test]
    fn stepping_omega_up_then_down_changes_the_speed_and_back() {
        // F = 100 N, damped main spring (μ = 3 N·s/m); ω = 30 rad/s for 3 s, 50 rad/s for
        // 3 s, 30 rad/s again for 3 s.
        let p = Params {
            t_end: 9.0,
            mu: 3.0,
            ..Params::default()
        };
        let schedule = Schedule::new(vec![
            hold(3.0, None, Some(30.0)),
            hold(6.0, None, Some(50.0)),
            hold(9.0, None, Some(30.0)),
        ])
        .unwrap();
        let mut rec = Recorder::new(1e-3);
        let (s, st) = simulate_schedule(&p, &schedule, &RunOptions::default(), &mut rec).unwrap();
        assert!(s.energy_residual.abs() < 1e-9, "{}", s.energy_residual);
        // The recorded trajectory holds the state at both changes (event rows).
        let x2_at = |t: f64| {
            rec.rows
                .iter()
                .find(|r| r.event && r.t == t)
                .map(|r| r.x[crate::model::two_mass::X2])
                .unwrap_or_else(|| panic!("no event row at {t}"))
        };
        let (a, b) = (x2_at(3.0), x2_at(6.0));
        let v = [a / 3.0, (b - a) / 3.0, (s.x2_end - b) / 3.0];
        // Measured: −0.118, −0.013, −0.107 m/s: the step up slows the backward drift by
        // ~0.1 m/s and the step down brings it back.
        assert!(v[1] - v[0] > 0.08 && v[1] - v[2] > 0.08, "{v:?}");
        assert!((v[2] - v[0]).abs() < 0.02, "{v:?}");
        let changes = rec.rows.iter().filter(|r| r.event).count() as u64;
        assert_eq!(changes, st.events);
        // The same three pieces one after another by hand: the middle one is the plain model
        // at 50 rad/s with the phase carried over.
        let spans = schedule.spans(&p);
        assert_eq!(spans.len(), 3);
        assert_eq!(spans[1].theta0, 30.0 * 3.0);
        assert_eq!(spans[2].theta0, spans[1].phase_at(6.0));
    }

    #[test]
    fn ramps_keep_the_phase_continuous_and_the_energy_balanced() {
        // Accelerate: ω from 20 to 50 rad/s and F from 50 to 150 N over 2 s, then hold; the
        // chirp has no closed form and is integrated numerically.
        let p = Params {
            t_end: 3.0,
            force: 50.0,
            omega: 20.0,
            ..Params::default()
        };
        let schedule = Schedule::new(vec![Stage {
            until: 2.0,
            force: Some(150.0),
            omega: Some(50.0),
            change: Change::Ramp,
        }])
        .unwrap();
        let spans = schedule.spans(&p);
        assert_eq!(spans.len(), 2);
        let ramp = spans[0];
        assert!(!ramp.is_constant());
        // θ(2) = 20·2 + ½·15·2² = 70 rad.
        assert!((ramp.phase_at(2.0) - 70.0).abs() < 1e-12);
        assert_eq!(spans[1].theta0, ramp.phase_at(2.0));
        assert!((ramp.omega_at(1.0) - 35.0).abs() < 1e-12);
        assert!((ramp.force_at(1.0) - 100.0).abs() < 1e-12);
        // The drive is continuous across the change.
        let (before, _) = ramp.drive(2.0);
        let (after, _) = spans[1].drive(2.0);
        assert!((before - after).abs() < 1e-9, "{before} {after}");
        // The drive's rate is the derivative of the drive.
        let h = 1e-6;
        let (_, rate) = ramp.drive(1.0);
        let fd = (ramp.drive(1.0 + h).0 - ramp.drive(1.0 - h).0) / (2.0 * h);
        assert!(
            (rate - fd).abs() < 1e-5 * rate.abs().max(1.0),
            "{rate} {fd}"
        );
        let (s, _) = simulate_schedule(&p, &schedule, &RunOptions::default(), &mut ()).unwrap();
        assert!(s.energy_residual.abs() < 1e-7, "{}", s.energy_residual);
        // Every cycle start is at a whole turn of the phase.
        let starts = cycle_starts(&spans);
        // θ(3) = 70 + 50 = 120 rad: 19 whole turns after the start.
        assert_eq!(starts.len(), 20);
        for (k, t) in starts.iter().enumerate() {
            let span = spans.iter().find(|s| s.t0 <= *t && *t <= s.t1).unwrap();
            let theta = span.phase_at(*t);
            assert!(
                (theta - std::f64::consts::TAU * k as f64).abs() < 1e-9,
                "{k}: {theta}"
            );
        }
    }

    #[test]
    fn a_stepped_schedule_agrees_across_methods() {
        // Closed-form spans against numeric segments only (rtol 1e-12), and Moreau–Jean
        // time-stepping (first order: within 2 % at dt = 1e-5 s), on F stepping 100 → 200 N
        // and ω 30 → 40 rad/s at 1 s, damped (μ = 1 N·s/m).
        use crate::integrate::{EventDriven, MoreauJean};
        let p = Params {
            t_end: 2.0,
            mu: 1.0,
            ..Params::default()
        };
        let schedule = Schedule::new(vec![
            hold(1.0, None, None),
            hold(2.0, Some(200.0), Some(40.0)),
        ])
        .unwrap();
        let run = |method| {
            let o = RunOptions {
                method,
                steady_periods: None,
            };
            simulate_schedule(&p, &schedule, &o, &mut ()).unwrap().0
        };
        let closed = run(Method::default());
        let numeric = run(Method::EventDriven(EventDriven {
            rtol: 1e-12,
            closed_form: false,
            ..EventDriven::default()
        }));
        assert!(
            (closed.x2_end - numeric.x2_end).abs() < 1e-9,
            "{closed:?} {numeric:?}"
        );
        assert_eq!(closed.segments, numeric.segments);
        let stepped = run(Method::TimeStep(MoreauJean { dt: 1e-5 }));
        assert!(
            (stepped.x2_end - closed.x2_end).abs() < 0.02 * closed.x2_end.abs(),
            "{} {}",
            stepped.x2_end,
            closed.x2_end
        );
    }

    #[test]
    fn stopping_the_drive_stops_the_robot() {
        // After F drops to 0 at 2 s the damped body (μ = 2 N·s/m) stops pushing the platform,
        // which sticks for good (measured: last motion at 2.80 s).
        let p = Params {
            t_end: 4.0,
            force: 300.0,
            omega: 50.0,
            mu: 2.0,
            ..Params::default()
        };
        let schedule =
            Schedule::new(vec![hold(2.0, None, None), hold(4.0, Some(0.0), None)]).unwrap();
        let mut rec = Recorder::new(1e-3);
        simulate_schedule(&p, &schedule, &RunOptions::default(), &mut rec).unwrap();
        let late: Vec<f64> = rec
            .rows
            .iter()
            .filter(|r| r.t > 3.5)
            .map(|r| r.x[crate::model::two_mass::X2])
            .collect();
        assert!(
            late.windows(2).all(|w| w[0] == w[1]),
            "the platform still moves"
        );
    }

    #[test]
    fn bad_schedules_name_the_stage() {
        assert_eq!(Schedule::new(vec![]).unwrap_err(), ScheduleError::Empty);
        let e = Schedule::new(vec![hold(2.0, None, None), hold(1.0, None, None)]).unwrap_err();
        assert!(e.to_string().starts_with("stage 2: `until` = 1 s"), "{e}");
        let e = Schedule::new(vec![hold(2.0, None, Some(0.0))]).unwrap_err();
        assert!(
            e.to_string().contains("stage 1") && e.to_string().contains("`omega`"),
            "{e}"
        );
        let e = Schedule::new(vec![hold(2.0, Some(-1.0), None)]).unwrap_err();
        assert!(e.to_string().contains("`F`"), "{e}");
    }
}
