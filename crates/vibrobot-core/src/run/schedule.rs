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
//! A run is a chain of runs, one per [`Leg`] of the drive (a time interval in which `F` and
//! `ω` are constant or linear), each of the robot's model built for its leg
//! ([`crate::run::RobotModel::driven`], in the one pipeline [`crate::run::pipeline`]): a
//! constant leg is the plain model with `ξ` shifted to carry the phase, so it keeps the
//! closed-form segments; a ramp has no closed form (a chirp) and is integrated numerically. A
//! run without a schedule is one constant leg. At a leg's end the state carries over, the contacts at rest are
//! re-decided for the new drive (a step in `F` may break a contact loose), and observers see
//! one run with an event ([`DRIVE_CHANGE`]) at each change. Adjacent stages with the same
//! constant drive are one leg, so a schedule that never changes the drive gives the plain
//! run, bit for bit.

use thiserror::Error;

use crate::error::ParamError;
use crate::params::DRIVE_DOMAINS;
use crate::robot::Params;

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
pub struct Leg {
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

impl Leg {
    /// The parameters' own drive over the whole run, `F·sin(ω·t + ξ)` from 0 to `t_end`
    /// (amplitude 0 for a robot whose drive has none: its rotors' forces follow from their
    /// speed).
    pub fn constant(p: &Params) -> Leg {
        let (f, w) = (p.get("F").unwrap_or(0.0), p.drive("omega"));
        Leg {
            t0: 0.0,
            t1: p.t_end(),
            force: (f, f),
            omega: (w, w),
            theta0: p.drive("xi"),
        }
    }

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
        let (s, c) =
            vibrobot_hybrid::math::sin_cos(self.theta0 + self.omega.0 * tau + 0.5 * dw * tau * tau);
        (f * s, df * s + f * w * c)
    }

    /// The time in the leg at which the phase is `theta` (the phase only grows), if any.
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
    /// Whether a stage sets the drive's amplitude `F` (which a robot without one refuses).
    pub fn sets_amplitude(&self) -> bool {
        self.stages.iter().any(|s| s.force.is_some())
    }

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
                    let (key, domain) = DRIVE_DOMAINS
                        .into_iter()
                        .find(|(k, _)| *k == key)
                        .expect("a drive parameter");
                    if !domain.contains(v) {
                        return Err(ScheduleError::Value {
                            stage,
                            source: ParamError::OutOfDomain {
                                key,
                                value: v,
                                expected: domain.describe(),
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

    /// The drive of a run of `p` (from 0 to `p.t_end()`) as legs, adjacent constant legs with
    /// the same values merged.
    pub fn legs(&self, p: &Params) -> Vec<Leg> {
        let mut legs: Vec<Leg> = Vec::new();
        let (mut t, mut f, mut w, mut theta) = (
            0.0,
            p.get("F").unwrap_or(0.0),
            p.drive("omega"),
            p.drive("xi"),
        );
        let ends = self
            .stages
            .iter()
            .map(Some)
            .chain(std::iter::once(None::<&Stage>));
        for stage in ends {
            if t >= p.t_end() {
                break;
            }
            let (until, f1, w1, change) = match stage {
                Some(s) => (
                    s.until.min(p.t_end()),
                    s.force.unwrap_or(f),
                    s.omega.unwrap_or(w),
                    s.change,
                ),
                None => (p.t_end(), f, w, Change::Hold),
            };
            let mut leg = match change {
                Change::Hold => Leg {
                    t0: t,
                    t1: until,
                    force: (f1, f1),
                    omega: (w1, w1),
                    theta0: theta,
                },
                Change::Ramp => {
                    // A ramp cut short by t_end ends where it has got to.
                    let s = (until - t) / (stage.expect("a ramp is a stage").until - t);
                    Leg {
                        t0: t,
                        t1: until,
                        force: (f, f + s * (f1 - f)),
                        omega: (w, w + s * (w1 - w)),
                        theta0: theta,
                    }
                }
            };
            if let Some(last) = legs.last_mut() {
                if last.is_constant()
                    && leg.is_constant()
                    && (last.force.1, last.omega.1) == (leg.force.0, leg.omega.0)
                {
                    last.t1 = leg.t1;
                    leg = *last;
                    legs.pop();
                }
            }
            (t, f, w, theta) = (leg.t1, leg.force.1, leg.omega.1, leg.phase_at(leg.t1));
            legs.push(leg);
        }
        legs
    }
}

/// The start of every drive cycle in `[0, t_end]` of a run driven by `legs`: the times at
/// which the phase is `ξ + 2πk`.
pub fn cycle_starts(legs: &[Leg]) -> Vec<f64> {
    let Some(first) = legs.first() else {
        return Vec::new();
    };
    let xi = first.theta0;
    let mut out = vec![first.t0];
    let mut k = 1u64;
    for leg in legs {
        loop {
            let theta = xi + std::f64::consts::TAU * k as f64;
            match leg.time_at_phase(theta) {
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

/// The shortest drive period over `legs` (that of the fastest frequency reached), s.
pub fn shortest_period(legs: &[Leg]) -> f64 {
    let fastest = legs
        .iter()
        .map(|s| s.omega.0.max(s.omega.1))
        .fold(0.0, f64::max);
    std::f64::consts::TAU / fastest
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robots::run;
    use crate::run::record::Trajectory;
    use crate::run::{Method, RunOptions, RunOutput, RunRequest};
    use vibrobot_hybrid::integrate::RunStats;

    /// A run of `p` driven by `schedule` (none: the plain drive), recording every `spacing`.
    fn drive(
        p: &Params,
        schedule: Option<&Schedule>,
        o: &RunOptions,
        spacing: Option<f64>,
    ) -> RunOutput {
        let request = RunRequest {
            schedule,
            record: spacing,
            ..RunRequest::new(*p, *o)
        };
        run(&request, None).unwrap()
    }

    fn simulate_schedule(
        p: &Params,
        schedule: &Schedule,
        o: &RunOptions,
        spacing: Option<f64>,
    ) -> (crate::Summary, RunStats, Option<Trajectory>) {
        let out = drive(p, Some(schedule), o, spacing);
        (out.summary, out.stats, out.trajectory)
    }

    /// The x2 of the rows of `trajectory` that pass `keep`.
    fn x2_where(trajectory: &Trajectory, keep: impl Fn(usize) -> bool) -> Vec<f64> {
        let x2 = trajectory.column("x2").unwrap();
        (0..trajectory.len())
            .filter(|&i| keep(i))
            .map(|i| x2[i])
            .collect()
    }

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
        let plain = drive(&p, None, &o, Some(1e-3));
        let (s_plain, st_plain) = (plain.summary, plain.stats);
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
            assert_eq!(schedule.legs(&p).len(), 1);
            let (s, st, rows) = simulate_schedule(&p, &schedule, &o, Some(1e-3));
            assert_eq!(s, s_plain);
            assert_eq!(st, st_plain);
            assert_eq!(rows, plain.trajectory);
        }
    }

    #[test]
    fn stepping_omega_up_then_down_changes_the_speed_and_back() {
        // F = 100 N, damped main spring (μ = 3 N·s/m); ω = 30 rad/s for 3 s, 50 rad/s for
        // 3 s, 30 rad/s again for 3 s.
        let p = Params::default()
            .with_values(&[("t_end", 9.0), ("mu", 3.0)])
            .unwrap();
        let schedule = Schedule::new(vec![
            hold(3.0, None, Some(30.0)),
            hold(6.0, None, Some(50.0)),
            hold(9.0, None, Some(30.0)),
        ])
        .unwrap();
        let (s, st, rec) = simulate_schedule(&p, &schedule, &RunOptions::default(), Some(1e-3));
        let rec = rec.unwrap();
        assert!(s.energy_residual.abs() < 1e-9, "{}", s.energy_residual);
        // The recorded trajectory holds the state at both changes (event rows).
        let x2_at = |t: f64| {
            x2_where(&rec, |i| rec.events[i] && rec.t[i] == t)
                .first()
                .copied()
                .unwrap_or_else(|| panic!("no event row at {t}"))
        };
        let (a, b) = (x2_at(3.0), x2_at(6.0));
        let v = [a / 3.0, (b - a) / 3.0, (s.x2_end - b) / 3.0];
        // Measured: −0.118, −0.013, −0.107 m/s: the step up slows the backward drift by
        // ~0.1 m/s and the step down brings it back.
        assert!(v[1] - v[0] > 0.08 && v[1] - v[2] > 0.08, "{v:?}");
        assert!((v[2] - v[0]).abs() < 0.02, "{v:?}");
        let changes = rec.events.iter().filter(|&&e| e).count() as u64;
        assert_eq!(changes, st.events);
        // The same three pieces one after another by hand: the middle one is the plain model
        // at 50 rad/s with the phase carried over.
        let legs = schedule.legs(&p);
        assert_eq!(legs.len(), 3);
        assert_eq!(legs[1].theta0, 30.0 * 3.0);
        assert_eq!(legs[2].theta0, legs[1].phase_at(6.0));
    }

    #[test]
    fn ramps_keep_the_phase_continuous_and_the_energy_balanced() {
        // Accelerate: ω from 20 to 50 rad/s and F from 50 to 150 N over 2 s, then hold; the
        // chirp has no closed form and is integrated numerically.
        let p = Params::default()
            .with_values(&[("t_end", 3.0), ("F", 50.0), ("omega", 20.0)])
            .unwrap();
        let schedule = Schedule::new(vec![Stage {
            until: 2.0,
            force: Some(150.0),
            omega: Some(50.0),
            change: Change::Ramp,
        }])
        .unwrap();
        let legs = schedule.legs(&p);
        assert_eq!(legs.len(), 2);
        let ramp = legs[0];
        assert!(!ramp.is_constant());
        // θ(2) = 20·2 + ½·15·2² = 70 rad.
        assert!((ramp.phase_at(2.0) - 70.0).abs() < 1e-12);
        assert_eq!(legs[1].theta0, ramp.phase_at(2.0));
        assert!((ramp.omega_at(1.0) - 35.0).abs() < 1e-12);
        assert!((ramp.force_at(1.0) - 100.0).abs() < 1e-12);
        // The drive is continuous across the change.
        let (before, _) = ramp.drive(2.0);
        let (after, _) = legs[1].drive(2.0);
        assert!((before - after).abs() < 1e-9, "{before} {after}");
        // The drive's rate is the derivative of the drive.
        let h = 1e-6;
        let (_, rate) = ramp.drive(1.0);
        let fd = (ramp.drive(1.0 + h).0 - ramp.drive(1.0 - h).0) / (2.0 * h);
        assert!(
            (rate - fd).abs() < 1e-5 * rate.abs().max(1.0),
            "{rate} {fd}"
        );
        let (s, _, _) = simulate_schedule(&p, &schedule, &RunOptions::default(), None);
        assert!(s.energy_residual.abs() < 1e-7, "{}", s.energy_residual);
        // Every cycle start is at a whole turn of the phase.
        let starts = cycle_starts(&legs);
        // θ(3) = 70 + 50 = 120 rad: 19 whole turns after the start.
        assert_eq!(starts.len(), 20);
        for (k, t) in starts.iter().enumerate() {
            let leg = legs.iter().find(|s| s.t0 <= *t && *t <= s.t1).unwrap();
            let theta = leg.phase_at(*t);
            assert!(
                (theta - std::f64::consts::TAU * k as f64).abs() < 1e-9,
                "{k}: {theta}"
            );
        }
    }

    #[test]
    fn a_stepped_schedule_agrees_across_methods() {
        // Closed-form legs against numeric segments only (rtol 1e-12), and Moreau–Jean
        // time-stepping (first order: within 2 % at dt = 1e-5 s), on F stepping 100 → 200 N
        // and ω 30 → 40 rad/s at 1 s, damped (μ = 1 N·s/m).
        use vibrobot_hybrid::integrate::{EventDriven, MoreauJean};
        let p = Params::default()
            .with_values(&[("t_end", 2.0), ("mu", 1.0)])
            .unwrap();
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
            simulate_schedule(&p, &schedule, &o, None).0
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
        let p = Params::default()
            .with_values(&[("t_end", 4.0), ("F", 300.0), ("omega", 50.0), ("mu", 2.0)])
            .unwrap();
        let schedule =
            Schedule::new(vec![hold(2.0, None, None), hold(4.0, Some(0.0), None)]).unwrap();
        let (_, _, rec) = simulate_schedule(&p, &schedule, &RunOptions::default(), Some(1e-3));
        let rec = rec.unwrap();
        let late = x2_where(&rec, |i| rec.t[i] > 3.5);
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
