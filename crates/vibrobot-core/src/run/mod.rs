//! One run of any robot, from parameters to measurements: the run layer.
//!
//! A [`RunRequest`] (parameters, options, an optional drive schedule, what to record) goes
//! through [`checked`], which checks it and cuts the drive into [`Leg`]s, to the one generic
//! [`pipeline`] of the robot's model type ([`crate::robots::run`] picks it by robot): a
//! chain of integrator runs, one per leg, observed as one run by the measurements
//! ([`measure`]), the recorder ([`record`]) and a front end's [`Watch`]. A plain run is a
//! drive of one constant leg; a scheduled one has more ([`schedule`]) — the same code path.
//!
//! ```
//! use vibrobot_core::{simulate, Params, RunOptions};
//! let summary = simulate(&Params::default(), &RunOptions::default()).unwrap();
//! // Equation (8) with the paper's input data: the platform drifts backwards (model notes).
//! assert!((summary.x2_end - (-0.0320523)).abs() < 1e-6);
//! ```

pub mod measure;
pub mod record;
pub mod schedule;
pub mod variational;

use vibrobot_hybrid::integrate::moreau_jean::MoreauJeanModel;
use vibrobot_hybrid::integrate::{EventDriven, MoreauJean, RunStats};
use vibrobot_hybrid::model::{ClosedForm, HybridModel};
use vibrobot_hybrid::observe::{Event, Flow, Observer, Piece};

use crate::error::{Num, ParamError, Sig, SimError};
use crate::robot::Params;
use measure::{steady_window, Measure, MeasureSet, MobileRobot, Summary};
use record::{Recorder, RowSink, Trajectory};
use schedule::{Leg, Schedule, DRIVE_CHANGE};

/// How to integrate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    /// Event-driven: every mode switch located (the reference method).
    EventDriven(EventDriven),
    /// Moreau–Jean time-stepping with a fixed step.
    TimeStep(MoreauJean),
}

impl Default for Method {
    fn default() -> Self {
        Method::EventDriven(EventDriven::default())
    }
}

/// The integration methods by name, as every front end spells them.
pub const METHODS: [&str; 3] = ["event", "adaptive", "timestep"];

/// The step of `timestep` where none is given, s.
pub const DEFAULT_DT: f64 = 1e-5;

/// An option of a method: the relative tolerance, the step, the step limit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MethodOption {
    /// `rtol`.
    Rtol,
    /// `dt`.
    Dt,
    /// `max_steps`.
    MaxSteps,
}

/// A method and options that do not go together, or a method that does not exist. Front ends
/// spell the options their own way (`--max-steps`, `max_steps=`).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MethodError {
    /// Not one of [`METHODS`].
    #[error("unknown method `{name}`: expected one of event, adaptive, timestep")]
    Unknown {
        /// The name as given.
        name: String,
    },
    /// An option the method does not take.
    #[error("{option:?} = {value} is not an option of the method `{method}`")]
    Unused {
        /// The option.
        option: MethodOption,
        /// Its value.
        value: f64,
        /// The method's name.
        method: &'static str,
    },
}

impl Method {
    /// The method called `name` ([`METHODS`]) with its options where given, their defaults
    /// elsewhere: `event` (closed-form segments where the modes have them) and `adaptive`
    /// (DOP853 segments only) take `rtol` and `max_steps`, `timestep` takes `dt`
    /// ([`DEFAULT_DT`]).
    pub fn from_name(
        name: &str,
        rtol: Option<f64>,
        dt: Option<f64>,
        max_steps: Option<u64>,
    ) -> Result<Method, MethodError> {
        let unused = |option, value, method| {
            Err(MethodError::Unused {
                option,
                value,
                method,
            })
        };
        match name {
            "event" | "adaptive" => {
                let method = if name == "event" { "event" } else { "adaptive" };
                if let Some(dt) = dt {
                    return unused(MethodOption::Dt, dt, method);
                }
                let defaults = EventDriven::default();
                Ok(Method::EventDriven(EventDriven {
                    rtol: rtol.unwrap_or(defaults.rtol),
                    closed_form: name == "event",
                    max_steps: max_steps.unwrap_or(defaults.max_steps),
                    ..defaults
                }))
            }
            "timestep" => {
                if let Some(r) = rtol {
                    return unused(MethodOption::Rtol, r, "timestep");
                }
                if let Some(n) = max_steps {
                    return unused(MethodOption::MaxSteps, n as f64, "timestep");
                }
                Ok(Method::TimeStep(MoreauJean {
                    dt: dt.unwrap_or(DEFAULT_DT),
                }))
            }
            other => Err(MethodError::Unknown {
                name: other.to_string(),
            }),
        }
    }

    /// Its name in [`METHODS`].
    pub fn name(&self) -> &'static str {
        match self {
            Method::EventDriven(ed) if ed.closed_form => "event",
            Method::EventDriven(_) => "adaptive",
            Method::TimeStep(_) => "timestep",
        }
    }
}

/// Options of a run (besides the model parameters).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RunOptions {
    /// Integration method.
    pub method: Method,
    /// Whole excitation periods at the end of the run over which the steady speed is measured;
    /// `None`: the last half of the run.
    pub steady_periods: Option<u32>,
}

/// A count for a message: whole below a billion, in scientific notation above.
fn count(x: f64) -> String {
    if x < 1e9 {
        format!("{}", x.ceil())
    } else {
        format!("{x:.3e}")
    }
}

/// The most steps a time-stepping run may take (`t_end/dt`).
pub const MAX_TIME_STEPS: f64 = 1e10;

/// Smallest and largest relative tolerance accepted.
pub const RTOL_RANGE: (f64, f64) = (1e-14, 1e-3);

impl RunOptions {
    /// Check the options against the parameters.
    pub fn validate(&self, p: &Params) -> Result<(), ParamError> {
        match self.method {
            Method::EventDriven(ed) => {
                if !(ed.rtol >= RTOL_RANGE.0 && ed.rtol <= RTOL_RANGE.1) {
                    return Err(ParamError::BadOption {
                        name: "rtol",
                        value: ed.rtol,
                        expected: format!("a number in [{:e}, {:e}]", RTOL_RANGE.0, RTOL_RANGE.1),
                    });
                }
                // Every excitation period takes at least one step (a mode switch, or the step
                // bound of an eighth of a period): a run that cannot fit is refused up front
                // instead of failing at its step limit after minutes.
                let periods = p.t_end() / p.period();
                let default_limit = EventDriven::default().max_steps;
                if ed.max_steps == default_limit && periods > ed.max_steps as f64 {
                    // The limit was not chosen: the run's length is what is out of reach.
                    return Err(ParamError::Combination {
                        key: "t_end",
                        value: p.t_end(),
                        expected: format!(
                            "at most {} s: the run would hold {} excitation periods (of {} s, \
                             omega = {} rad/s at t_end), more than the default step limit of {} \
                             steps (one per period at the very least; the option max-steps \
                             raises it)",
                            Sig(ed.max_steps as f64 * p.period()),
                            count(periods),
                            Sig(p.period()),
                            Num(p.drive("omega")),
                            count(ed.max_steps as f64)
                        ),
                    });
                }
                if ed.max_steps == 0 || periods > ed.max_steps as f64 {
                    return Err(ParamError::BadOption {
                        name: "max_steps",
                        value: ed.max_steps as f64,
                        expected: format!(
                            "at least 1, and at least the {} excitation periods of \
                             t_end = {} s (one step each at the very least)",
                            count(periods),
                            Num(p.t_end())
                        ),
                    });
                }
            }
            Method::TimeStep(ts) => {
                if !(ts.dt > 0.0 && ts.dt <= p.t_end()) {
                    return Err(ParamError::BadOption {
                        name: "dt",
                        value: ts.dt,
                        expected: format!("a step size in (0, t_end = {}] s", p.t_end()),
                    });
                }
                let steps = p.t_end() / ts.dt;
                if steps > MAX_TIME_STEPS {
                    return Err(ParamError::BadOption {
                        name: "dt",
                        value: ts.dt,
                        expected: format!(
                            "a step size of at least t_end/{MAX_TIME_STEPS:e} = {} s \
                             (this one takes {} steps)",
                            Num(p.t_end() / MAX_TIME_STEPS),
                            count(steps)
                        ),
                    });
                }
                // Half the drive's period: a longer step samples the drive at most twice a
                // period, and the motion it computes is the aliased drive's (ω·dt = 21 moved
                // a soft-sprung platform +6.07 m where it goes −0.24 m).
                if ts.dt >= 0.5 * p.period() {
                    return Err(ParamError::BadOption {
                        name: "dt",
                        value: ts.dt,
                        expected: format!(
                            "a step shorter than half the drive's period 2*pi/omega = {} s: a \
                             longer one samples the drive at most twice a period and computes \
                             the motion of an aliased drive",
                            Sig(p.period())
                        ),
                    });
                }
                if let Some(limit) = p.robot().explicit_step_limit(p) {
                    if ts.dt >= limit.dt {
                        return Err(ParamError::BadOption {
                            name: "dt",
                            value: ts.dt,
                            expected: format!(
                                "a step shorter than {limit}: time-stepping treats the \
                                 springs and dampers explicitly and grows without bound at \
                                 longer steps"
                            ),
                        });
                    }
                }
            }
        }
        if let Err(available) = steady_window(0.0, p.t_end(), p.period(), self.steady_periods) {
            let expected = if available == 0 {
                format!(
                    "none: the run (t_end = {} s) holds no whole excitation period ({:.6} s); \
                     lengthen t_end or leave it out",
                    Num(p.t_end()),
                    p.period()
                )
            } else {
                format!("a whole number of periods in 1..={available} (the run holds {available} excitation periods)")
            };
            return Err(ParamError::BadOption {
                name: "steady_periods",
                value: self.steady_periods.unwrap_or(0) as f64,
                expected,
            });
        }
        Ok(())
    }
}

/// A front end's hook into a run: called once per piece of trajectory, it may stop the run
/// (Ctrl-C, a stop flag). A stopped run ends without error, its measurements taken where it
/// stopped ([`RunStats::stopped`]).
pub trait Watch {
    /// Whether to go on.
    fn poll(&mut self) -> Flow;
}

impl<F: FnMut() -> Flow> Watch for F {
    fn poll(&mut self) -> Flow {
        self()
    }
}

/// One run to make.
#[derive(Clone, Copy, Debug)]
pub struct RunRequest<'a> {
    /// The robot and its parameters.
    pub params: Params,
    /// How to integrate and measure.
    pub options: RunOptions,
    /// A drive that changes in time; `None`: the parameters' `F·sin(ω·t + ξ)` throughout.
    pub schedule: Option<&'a Schedule>,
    /// Record the trajectory every `spacing` seconds (and at every mode switch); `None`:
    /// record nothing.
    pub record: Option<f64>,
    /// Sample the platform's position at the start of every drive cycle
    /// ([`RunOutput::cycles`]).
    pub cycles: bool,
    /// Sample the state every `period` seconds from the start, and at the end
    /// ([`RunOutput::strobe`]); `None`: sample nothing.
    pub strobe: Option<f64>,
    /// The measurements to take ([`MeasureSet::ALL`] by default; a study that reads only some
    /// asks for those, and the others are NaN).
    pub measure: MeasureSet,
}

impl<'a> RunRequest<'a> {
    /// A run of `params` with `options`, recording nothing.
    pub fn new(params: Params, options: RunOptions) -> Self {
        RunRequest {
            params,
            options,
            schedule: None,
            record: None,
            cycles: false,
            strobe: None,
            measure: MeasureSet::ALL,
        }
    }

    /// The drive of this run as legs ([`Schedule::legs`], or one constant leg).
    pub fn legs(&self) -> Vec<Leg> {
        match self.schedule {
            Some(s) => s.legs(&self.params),
            None => vec![Leg::constant(&self.params)],
        }
    }

    /// The spacing of a recording dense enough to draw this run: 200 samples per period of its
    /// fastest drive, at least 2,000 in all, at most [`record::MAX_SAMPLES`].
    pub fn default_spacing(&self) -> f64 {
        record::default_spacing(schedule::shortest_period(&self.legs()), self.params.t_end())
    }
}

/// What a run produced.
#[derive(Clone, Debug, PartialEq)]
pub struct RunOutput {
    /// The measurements.
    pub summary: Summary,
    /// The integrator's statistics.
    pub stats: RunStats,
    /// The recorded trajectory, where one was asked for.
    pub trajectory: Option<Trajectory>,
    /// `(t, platform position)` at the start of every drive cycle reached, where asked for.
    pub cycles: Vec<(f64, f64)>,
    /// The state at `t = 0, s, 2s, …` before the end, and at the end, where asked for
    /// ([`RunRequest::strobe`]).
    pub strobe: Vec<Sample>,
    /// Where `strobe` was asked for: the largest size each start key's value took over the
    /// run (at the ends of its pieces), a position along the ground taken relative to the
    /// platform's — the scale of each component of the motion, not only of its samples.
    pub strobe_sizes: Vec<f64>,
}

/// The most start keys a robot may have ([`crate::robot::Robot::start_keys`]).
pub const MAX_START: usize = 8;

/// A state of a run at an instant, as the values of its robot's start keys
/// ([`RobotModel::start_values`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Time, s.
    pub t: f64,
    /// How many start keys.
    pub len: usize,
    /// Their values, the first `len`.
    pub start: [f64; MAX_START],
}

impl Sample {
    fn of<const N: usize>(
        values: &impl Fn(&[f64; N], &mut [f64]),
        t: f64,
        x: &[f64; N],
        len: usize,
    ) -> Sample {
        let mut start = [0.0; MAX_START];
        values(x, &mut start[..len]);
        Sample { t, len, start }
    }

    /// The start keys' values.
    pub fn values(&self) -> &[f64] {
        &self.start[..self.len]
    }
}

/// Samples the state every `period` seconds from the start, before `t_end`
/// ([`RunRequest::strobe`]).
struct Strobe<F> {
    values: F,
    period: f64,
    next: u64,
    t_end: f64,
    len: usize,
    samples: Vec<Sample>,
    /// The robot's start keys, and the platform's among them.
    keys: &'static [crate::robot::StartKey],
    platform: usize,
    /// The largest size of each start key's value at the pieces' ends, positions relative
    /// to the platform's.
    sizes: [f64; MAX_START],
}

impl<F> Strobe<F> {
    fn time(&self) -> f64 {
        self.next as f64 * self.period
    }
}

impl<const N: usize, Mo: Copy, F: Fn(&[f64; N], &mut [f64])> Observer<N, Mo> for Strobe<F> {
    fn start(&mut self, t: f64, x: &[f64; N], _mode: Mo) -> Flow {
        self.samples.push(Sample::of(&self.values, t, x, self.len));
        self.next = 1;
        Flow::Continue
    }

    fn piece<P: Piece<N>>(&mut self, _mode: Mo, piece: &P) -> Flow {
        let mut x = [0.0; N];
        // The end's sample is the run's end state itself; a sample time within round-off of
        // it is that one.
        let last = self.t_end - 1e-9 * self.period;
        loop {
            let t = self.time();
            if t > piece.t1() || t >= last {
                break;
            }
            piece.eval(t, &mut x);
            self.samples.push(Sample::of(&self.values, t, &x, self.len));
            self.next += 1;
        }
        let mut v = [0.0; MAX_START];
        (self.values)(piece.x1(), &mut v[..self.len]);
        let x2 = v[self.platform];
        for (size, (key, &v)) in self.sizes.iter_mut().zip(self.keys.iter().zip(&v)) {
            *size = size.max(key.relative(v, x2).abs());
        }
        Flow::Continue
    }
}

/// Check `request` and hand its drive's legs to `go`: the options before the clock's
/// resolution, so that a run far too long for its step budget is refused for that
/// (`max-steps`, `dt`), not for springs its clock cannot resolve.
pub fn checked<R>(
    request: &RunRequest,
    go: impl FnOnce(&[Leg]) -> Result<R, SimError>,
) -> Result<R, SimError> {
    let p = &request.params;
    p.validate_fields()?;
    if let Some(s) = request.schedule {
        if s.sets_amplitude() && p.spec("F").is_none() {
            // The robot's drive has no amplitude (rotors: their speed sets their force).
            return Err(p.unknown("F").into());
        }
    }
    // A plain run's one leg on the stack: a run that records nothing allocates nothing.
    let (one, many);
    let legs: &[Leg] = match request.schedule {
        Some(s) => {
            many = s.legs(p);
            &many
        }
        None => {
            one = [Leg::constant(p)];
            &one
        }
    };
    request.options.validate(&at_end(p, legs))?;
    p.robot().check(p)?;
    if let Some(spacing) = request.record {
        record::check_spacing(spacing, p.t_end())?;
    }
    go(legs)
}

/// The parameters with the drive's frequency at `t_end` (the steady speed is measured over
/// whole periods of it).
fn at_end(p: &Params, legs: &[Leg]) -> Params {
    let last = legs.last().expect("t_end > 0 gives a leg");
    p.with("omega", last.omega_at(p.t_end()))
        .expect("every robot has the drive's keys")
}

/// What the run pipeline needs of a robot's hybrid model: `N` state components, `K`
/// generalised coordinates for time-stepping.
pub trait RobotModel<const N: usize, const K: usize>:
    MobileRobot<N> + ClosedForm<N> + MoreauJeanModel<N, K> + Sized
{
    /// Why Moreau–Jean time-stepping does not apply to this model, where it does not (a
    /// contact whose normal force is not fixed: feet that leave the ground); `None` (it
    /// applies) by default. A time-stepping run of such a model is refused before it starts.
    const NO_TIME_STEPPING: Option<&'static str> = None;
    /// The model for one leg of the drive: a constant leg is the plain model (`F`, `ω` of the
    /// leg, its phase carried in `ξ`); a changing one drives with the leg itself.
    fn driven(p: &Params, leg: &Leg) -> Self;
    /// The state at the start of a run, from the parameters.
    fn initial_state(&self) -> [f64; N];
    /// The state `x` as the values of the robot's start keys
    /// ([`crate::robot::Robot::start_keys`], in their order): a run whose parameters hold
    /// them starts from `x` (up to round-off, and but for the energy accounts, which start
    /// at 0).
    fn start_values(&self, x: &[f64; N], out: &mut [f64]);
    /// The mode's code in a trajectory's `mode` column.
    fn mode_code(&self, mode: <Self as HybridModel<N>>::Mode) -> String;
    /// The [`crate::robot::ColumnKind::Value`] columns of a recorded instant, in the order of
    /// [`crate::robot::Robot::columns`].
    fn row(&self, t: f64, x: &[f64; N], mode: <Self as HybridModel<N>>::Mode, out: &mut Vec<f64>);
}

/// Passes one run of a chain to the observer of the whole chain: the first run's start as the
/// start, every later run's start as a [`DRIVE_CHANGE`] event, and no finish (the chain
/// finishes once).
struct Link<'a, O, Mo> {
    inner: &'a mut O,
    previous: Option<Mo>,
}

impl<const N: usize, Mo: Copy, O: Observer<N, Mo>> Observer<N, Mo> for Link<'_, O, Mo> {
    fn start(&mut self, t: f64, x: &[f64; N], mode: Mo) -> Flow {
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
    fn piece<P: Piece<N>>(&mut self, mode: Mo, piece: &P) -> Flow {
        self.inner.piece(mode, piece)
    }
    fn event(&mut self, event: &Event<N, Mo>) -> Flow {
        self.inner.event(event)
    }
}

/// A [`Watch`] as an observer: polled once per piece.
struct Watched<'a, 'w>(Option<&'a mut (dyn Watch + 'w)>);

impl<const N: usize, Mo: Copy> Observer<N, Mo> for Watched<'_, '_> {
    #[inline]
    fn piece<P: Piece<N>>(&mut self, _mode: Mo, _piece: &P) -> Flow {
        match &mut self.0 {
            Some(w) => w.poll(),
            None => Flow::Continue,
        }
    }
}

/// Run a checked `request` with the model type `M` over `legs`: the one pipeline of every
/// robot (paired with each in [`crate::robots::ROBOTS`]). Each leg is one integrator run of
/// the model built for it ([`RobotModel::driven`]); the state carries over, the contacts at rest are
/// re-decided for the new drive, and observers see one run with a [`DRIVE_CHANGE`] event at
/// each change.
///
/// With a `sink`, a recording is streamed into it row by row (each row drawn by the model of
/// its leg) instead of kept: [`RunOutput::trajectory`] is then `None`.
pub fn pipeline<const N: usize, const K: usize, M: RobotModel<N, K>>(
    request: &RunRequest,
    legs: &[Leg],
    watch: Option<&mut dyn Watch>,
    sink: Option<&mut dyn RowSink>,
) -> Result<RunOutput, SimError> {
    pipeline_with::<N, K, M, ()>(request, legs, watch, sink, &mut ())
}

/// Check `request` as [`checked`] does and run it with the model type `M` (which must be the
/// robot's), reporting it also to `observer`: for tests and studies that need the model's
/// own states, modes and events.
pub fn observe<const N: usize, const K: usize, M: RobotModel<N, K>, O: Observer<N, M::Mode>>(
    request: &RunRequest,
    observer: &mut O,
) -> Result<RunOutput, SimError> {
    checked(request, |legs| {
        pipeline_with::<N, K, M, O>(request, legs, None, None, observer)
    })
}

/// [`pipeline`] with an extra observer.
fn pipeline_with<const N: usize, const K: usize, M: RobotModel<N, K>, O: Observer<N, M::Mode>>(
    request: &RunRequest,
    legs: &[Leg],
    mut watch: Option<&mut dyn Watch>,
    mut sink: Option<&mut dyn RowSink>,
    observer: &mut O,
) -> Result<RunOutput, SimError> {
    let p = &request.params;
    let options = &request.options;
    if let (Method::TimeStep(_), Some(why)) = (options.method, M::NO_TIME_STEPPING) {
        return Err(ParamError::MethodNotApplicable {
            method: "timestep",
            robot: p.robot().name(),
            why,
        }
        .into());
    }
    let t_end = p.t_end();
    let (window_start, periods) =
        steady_window(0.0, t_end, at_end(p, legs).period(), options.steady_periods)
            .expect("validated");
    // The first leg's model measures the whole run (the measurements read the state and the
    // energy, which no drive changes); later legs build theirs as they start. Nothing is
    // allocated unless a recording or the cycles are asked for.
    let first = M::driven(p, &legs[0]);
    let mut measure = Measure::new(&first, window_start, periods, request.measure);
    let mut recorder = request.record.map(Recorder::<N, M::Mode>::new);
    // Where each leg's rows start in the recording: a row is drawn by the model in force.
    let mut first_rows = Vec::new();
    let mut cycles: Vec<(f64, f64)> = Vec::new();
    let cycle_times = if request.cycles {
        schedule::cycle_starts(legs)
    } else {
        Vec::new()
    };
    let mut sampler = request.cycles.then(|| {
        let model = &first;
        let cycles = &mut cycles;
        let times = &cycle_times;
        AtTimes::new(times, move |t, x: &[f64; N]| {
            cycles.push((t, model.platform_position(x)))
        })
    });
    let values = |x: &[f64; N], out: &mut [f64]| first.start_values(x, out);
    let mut strobe = request.strobe.map(|period| {
        let keys = p.robot().start_keys();
        assert!(
            keys.len() <= MAX_START,
            "a robot has at most {MAX_START} start keys"
        );
        Strobe {
            values,
            period,
            next: 0,
            t_end,
            len: keys.len(),
            samples: Vec::new(),
            keys,
            platform: crate::robot::platform_index(keys),
            sizes: [0.0; MAX_START],
        }
    });
    let mut x = first.initial_state();
    let mut drawer: Option<M> = None;
    let mut total = RunStats::default();
    let mut mode = None;
    for (k, leg) in legs.iter().enumerate() {
        let later;
        let model = if k == 0 {
            &first
        } else {
            later = M::driven(p, leg);
            &later
        };
        if let Some(r) = &recorder {
            first_rows.push(r.rows.len());
        }
        // A streamed recording's rows are drawn by a model of their own, as a kept one's are
        // at the end: drawing a row may touch a model's memo (the drive's phase), which must
        // not change the run.
        if sink.is_some() {
            drawer = Some(M::driven(p, leg));
        }
        let mut watched = Watched(watch.as_deref_mut());
        let mut rows = Rows::<N, K, M> {
            recorder: recorder.as_mut(),
            stream: sink
                .as_deref_mut()
                .zip(drawer.as_ref())
                .map(|(s, m)| (m, s)),
            values: Vec::new(),
        };
        let mut observers = (
            &mut measure,
            (
                &mut rows,
                (
                    sampler.as_mut(),
                    (strobe.as_mut(), (&mut watched, &mut *observer)),
                ),
            ),
        );
        let mut link = Link {
            inner: &mut observers,
            previous: mode,
        };
        let (stats, x_end, m) = match options.method {
            Method::EventDriven(ed) => EventDriven {
                quadratures: request.measure.energy,
                ..ed
            }
            .run_closed_form(model, leg.t0, x, leg.t1, &mut link)?,
            Method::TimeStep(mj) => mj.run(model, leg.t0, x, leg.t1, &mut link)?,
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
    let mode = mode.expect("one leg at least");
    let (strobe, strobe_sizes) = strobe.map_or_else(
        || (Vec::new(), Vec::new()),
        |mut s| {
            s.samples.push(Sample::of(&values, total.t_end, &x, s.len));
            (s.samples, s.sizes[..s.len].to_vec())
        },
    );
    measure.finish(total.t_end, &x, mode);
    observer.finish(total.t_end, &x, mode);
    if let (Some(rec), Some(sink)) = (recorder.as_mut(), sink) {
        // The last row, drawn by the last leg's model; nothing is kept.
        rec.finish(total.t_end, &x, mode);
        let last = drawer.as_ref().expect("a drawer per leg");
        stream_rows(&mut rec.rows, last, sink, &mut Vec::new());
        recorder = None;
    }
    let trajectory = recorder.map(|mut rec| {
        rec.finish(total.t_end, &x, mode);
        let robot = p.robot();
        let mut out = Trajectory::new(robot.columns());
        let mut values = Vec::with_capacity(out.values.len());
        let mut leg = 0;
        let mut model = M::driven(p, &legs[0]);
        for (i, row) in rec.rows.iter().enumerate() {
            while leg + 1 < first_rows.len() && i >= first_rows[leg + 1] {
                leg += 1;
                model = M::driven(p, &legs[leg]);
            }
            values.clear();
            model.row(row.t, &row.x, row.mode, &mut values);
            out.push(row.t, &values, model.mode_code(row.mode), row.event);
        }
        out
    });
    let summary = measure.summary().expect("finish was called");
    // A state can stay finite while the measurements' squares and sums overflow (an unstable
    // motion caught at its end): never report one of them as measured.
    if let Some((name, _)) = summary
        .fields()
        .into_iter()
        .find(|(name, v)| request.measure.takes(name) && !v.as_f64().is_finite())
    {
        return Err(vibrobot_hybrid::error::RunError::MeasurementNotFinite {
            name,
            t: total.t_end,
            mode: mode.to_string(),
        }
        .into());
    }
    Ok(RunOutput {
        summary,
        stats: total,
        trajectory,
        cycles,
        strobe,
        strobe_sizes,
    })
}

/// The recorder of a leg, and where its rows go: kept for the trajectory, or streamed into a
/// sink as they come, drawn by the leg's model (then the recorder holds at most the rows of
/// one piece).
struct Rows<'a, 'r, const N: usize, const K: usize, M: RobotModel<N, K>> {
    recorder: Option<&'a mut Recorder<N, M::Mode>>,
    stream: Option<(&'a M, &'a mut (dyn RowSink + 'r))>,
    values: Vec<f64>,
}

/// Draw `rows` by `model` into `sink`, leaving `rows` empty; [`Flow::Stop`] where the sink
/// refused one.
fn stream_rows<const N: usize, const K: usize, M: RobotModel<N, K>>(
    rows: &mut Vec<record::Sample<N, M::Mode>>,
    model: &M,
    sink: &mut dyn RowSink,
    values: &mut Vec<f64>,
) -> Flow {
    let mut flow = Flow::Continue;
    for row in rows.drain(..) {
        if flow == Flow::Continue {
            values.clear();
            model.row(row.t, &row.x, row.mode, values);
            flow = sink.row(row.t, values, &model.mode_code(row.mode), row.event);
        }
    }
    flow
}

impl<const N: usize, const K: usize, M: RobotModel<N, K>> Rows<'_, '_, N, K, M> {
    /// After the recorder has seen `flow`'s call: stream what it took.
    fn flushed(&mut self, flow: Flow) -> Flow {
        match (&mut self.recorder, &mut self.stream) {
            (Some(rec), Some((model, sink))) => {
                let streamed = stream_rows(&mut rec.rows, *model, &mut **sink, &mut self.values);
                if streamed == Flow::Stop {
                    Flow::Stop
                } else {
                    flow
                }
            }
            _ => flow,
        }
    }
}

impl<const N: usize, const K: usize, M: RobotModel<N, K>> Observer<N, M::Mode>
    for Rows<'_, '_, N, K, M>
{
    fn start(&mut self, t: f64, x: &[f64; N], mode: M::Mode) -> Flow {
        let flow = self.recorder.start(t, x, mode);
        self.flushed(flow)
    }
    fn piece<P: Piece<N>>(&mut self, mode: M::Mode, piece: &P) -> Flow {
        let flow = self.recorder.piece(mode, piece);
        self.flushed(flow)
    }
    fn event(&mut self, event: &Event<N, M::Mode>) -> Flow {
        let flow = self.recorder.event(event);
        self.flushed(flow)
    }
}

/// Calls `sink(t, x)` at given times (in increasing order) as the run passes them.
struct AtTimes<'a, F> {
    times: &'a [f64],
    next: usize,
    sink: F,
}

impl<'a, F> AtTimes<'a, F> {
    fn new(times: &'a [f64], sink: F) -> Self {
        AtTimes {
            times,
            next: 0,
            sink,
        }
    }
}

impl<const N: usize, Mo: Copy, F: FnMut(f64, &[f64; N])> Observer<N, Mo> for AtTimes<'_, F> {
    fn start(&mut self, t: f64, x: &[f64; N], _mode: Mo) -> Flow {
        if self.times.first() == Some(&t) {
            (self.sink)(t, x);
            self.next = 1;
        }
        Flow::Continue
    }

    fn piece<P: Piece<N>>(&mut self, _mode: Mo, piece: &P) -> Flow {
        let mut x = [0.0; N];
        while let Some(&t) = self.times.get(self.next) {
            if t > piece.t1() {
                break;
            }
            piece.eval(t, &mut x);
            (self.sink)(t, &x);
            self.next += 1;
        }
        Flow::Continue
    }
}
