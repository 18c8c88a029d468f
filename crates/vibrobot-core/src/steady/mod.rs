//! Steady-state dynamics: the stroboscopic map of any robot, its periodic orbits and their
//! stability, orbit diagrams, continuation with bifurcations, basins of attraction.
//!
//! # The reduced state and the map
//!
//! No force of a robot of the library depends on where it stands: springs, stops and
//! dampers act on positions relative to each other, friction on velocities, the drive on
//! time. Carried along the ground by `d`, a motion stays a motion. The state that decides
//! the future is therefore the start state ([`crate::robot::Robot::start_keys`]) with that
//! translation taken out: every position relative to the platform's, the platform's own
//! position dropped (`x2_0 = 0`), velocities, heights and internal states (a coil current)
//! as they are. The modes (stick or slip, a stop engaged, a foot in the air) follow from the
//! state: a run started from a sampled state decides the same mode there. With `T` the
//! drive's period ([`crate::robot::Robot::drive_period`]), the stroboscopic map `P` takes the
//! reduced state at `t = 0` to the reduced state at `t = T` (the drive's phase `ξ` is the
//! section: every sample is taken at the same phase), with the platform's advance over that
//! period as an output.
//!
//! A period-`k` orbit is a fixed point `s* = P^k(s*)`; the steady speed is its advance over
//! `k·T` divided by `k·T`. Its stability is that of the fixed point: the eigenvalues of
//! `DP^k(s*)`, the Floquet multipliers ([`orbit`]).
//!
//! # What is here
//!
//! * [`Section`] — the map itself, one run of the robot per application;
//! * [`orbit`] — periodic orbits by shooting, their multipliers and measurements;
//! * [`diagram`] — the brute-force orbit diagram over one parameter;
//! * [`continuation`] — an orbit followed over one parameter by pseudo-arclength, with its
//!   folds, period doublings, Neimark–Sacker points and changes of its event sequence;
//! * [`basins`] — the attractor reached from each cell of a grid of starts;
//! * [`tables`] — their reports and tables, built once for every front end;
//! * [`linalg`] — the small matrices all of them need.
//!
//! Like the rest of the core, nothing here knows threads or files: the front ends evaluate
//! the independent pieces (values of a diagram, cells of a basin map) on their workers.

pub mod basins;
pub mod continuation;
pub mod diagram;
pub mod linalg;
pub mod orbit;
pub mod tables;

use crate::error::{ParamError, SimError};
use crate::robot::{platform_index, Params, StartKey, StartRole};
use crate::robots::run;
use crate::run::measure::{MeasureSet, Summary};
use crate::run::{RunOptions, RunRequest};

/// The most periods one application of the map may hold (`k` of `P^k`, a transient, a
/// record).
pub const MAX_PERIODS: u32 = 10_000_000;

/// The most values of an orbit diagram, and cells of a basin map.
pub const MAX_VALUES: u64 = 1_000_000;

/// A key a diagram or a basin map may vary over `count` values: any of the robot's but
/// `t_end` (the runs are counted in drive periods), at most [`MAX_VALUES`] of them.
pub fn check_axis(base: &Params, key: &str, count: u64) -> Result<(), ParamError> {
    base.spec(key).ok_or_else(|| base.unknown(key))?;
    if key == crate::params::T_END {
        return Err(ParamError::BadOption {
            name: "param",
            value: count as f64,
            expected: "a key other than t_end: the steady-state runs are counted in drive \
                       periods (transient_periods, record_periods), not in time"
                .to_string(),
        });
    }
    if count > MAX_VALUES {
        return Err(ParamError::BadOption {
            name: "param",
            value: count as f64,
            expected: format!("at most {MAX_VALUES} values"),
        });
    }
    Ok(())
}

/// The stroboscopic map of one robot with fixed parameters.
#[derive(Clone, Copy, Debug)]
pub struct Section {
    base: Params,
    period: f64,
    keys: &'static [StartKey],
    platform: usize,
    options: RunOptions,
}

/// The reduced states a run passed through.
#[derive(Clone, Debug, PartialEq)]
pub struct Iterate {
    /// The reduced state at each sample: the start, then every period (or only the end).
    pub states: Vec<Vec<f64>>,
    /// The platform's position at each sample, from the start's, m.
    pub advances: Vec<f64>,
    /// The largest size of each component over the run ([`crate::RunOutput::strobe_sizes`]).
    pub sizes: Vec<f64>,
    /// The run's measurements.
    pub summary: Summary,
    /// Its mode switches.
    pub events: u64,
}

impl Iterate {
    /// The last reduced state.
    pub fn end(&self) -> &[f64] {
        self.states.last().expect("a run has a start and an end")
    }
    /// The periods the run spanned.
    pub fn periods(&self) -> usize {
        self.advances.len() - 1
    }
    /// The platform's advance over the whole run, m.
    pub fn advance(&self) -> f64 {
        *self.advances.last().expect("a run has a start and an end")
    }
}

impl Section {
    /// The map of `base`'s robot with its parameters (the start keys' values aside), run with
    /// `options`. Refused where the robot's drive has no period
    /// ([`crate::robot::Robot::drive_period`]).
    pub fn new(base: &Params, options: RunOptions) -> Result<Section, ParamError> {
        base.validate_fields()?;
        let robot = base.robot();
        let period = robot.drive_period(base)?;
        let keys = robot.start_keys();
        let platform = platform_index(keys);
        Ok(Section {
            base: *base,
            period,
            keys,
            platform,
            options,
        })
    }

    /// The same map with `key` set to `value` (checked).
    pub fn with(&self, key: &str, value: f64) -> Result<Section, ParamError> {
        let mut base = self.base;
        base.set(key, value)?;
        Section::new(&base, self.options)
    }

    /// The parameters (with the start of the base).
    pub fn params(&self) -> &Params {
        &self.base
    }

    /// The drive's period `T`, s.
    pub fn period(&self) -> f64 {
        self.period
    }

    /// How many components a reduced state has.
    pub fn dim(&self) -> usize {
        self.keys.len() - 1
    }

    /// The start keys of the reduced state's components, in order (all but the platform's).
    pub fn keys(&self) -> impl Iterator<Item = &'static StartKey> + '_ {
        let platform = self.platform;
        self.keys
            .iter()
            .enumerate()
            .filter(move |&(i, _)| i != platform)
            .map(|(_, k)| k)
    }

    /// The names of the reduced state's components: a start key's without its `_0`, and
    /// `_rel` for a position relative to the platform's (`x1_rel`, `v1`, `v2`, `i`).
    pub fn names(&self) -> Vec<String> {
        self.keys()
            .map(|k| {
                let stem = k.key.strip_suffix("_0").unwrap_or(k.key);
                match k.role {
                    StartRole::Position => format!("{stem}_rel"),
                    _ => stem.to_string(),
                }
            })
            .collect()
    }

    /// The reduced state of start-key values `start`, and the platform's position.
    pub fn reduce(&self, start: &[f64]) -> (Vec<f64>, f64) {
        let x2 = start[self.platform];
        let s = self
            .keys
            .iter()
            .zip(start)
            .enumerate()
            .filter(|&(i, _)| i != self.platform)
            .map(|(_, (k, &v))| k.relative(v, x2))
            .collect();
        (s, x2)
    }

    /// The reduced state the base parameters start from.
    pub fn start(&self) -> Vec<f64> {
        let start: Vec<f64> = self
            .keys
            .iter()
            .map(|k| self.base.get(k.key).expect("a start key is a parameter"))
            .collect();
        self.reduce(&start).0
    }

    /// The start keys' values that start a run at the reduced state `s`, the platform at 0.
    pub fn start_values(&self, s: &[f64]) -> Vec<(&'static str, f64)> {
        let mut values = s.iter();
        self.keys
            .iter()
            .enumerate()
            .map(|(i, k)| {
                let v = if i == self.platform {
                    0.0
                } else {
                    *values.next().expect("one value per reduced component")
                };
                (k.key, v)
            })
            .collect()
    }

    /// The parameters of a run of `periods` periods from the reduced state `s` (unchecked: a
    /// run checks them, and refuses a state that is not finite naming its key).
    pub fn params_at(&self, s: &[f64], periods: u32) -> Params {
        let mut p = self.base.with_t_end(f64::from(periods) * self.period);
        for (key, v) in self.start_values(s) {
            p = p.with(key, v).expect("a start key is a parameter");
        }
        p
    }

    /// `DP^periods(s)` from the variational equations ([`crate::robots::monodromy`]), in the
    /// reduced state's components.
    pub fn monodromy(&self, s: &[f64], periods: u32) -> Result<linalg::Matrix, SimError> {
        let p = self.params_at(s, periods);
        let full = crate::robots::monodromy(&p, &self.options)?;
        // The start keys' values from a reduced state: the platform at 0, the rest as they
        // are; back: positions less the platform's.
        let d = self.dim();
        let len = self.keys.len();
        let lift = |i: usize| if i < self.platform { i } else { i + 1 };
        let mut m = linalg::Matrix::zeros(d);
        for r in 0..d {
            for c in 0..d {
                let row = lift(r);
                let mut v = full[row][lift(c)];
                if self.keys[row].role == StartRole::Position {
                    v -= full[self.platform][lift(c)];
                }
                m.set(r, c, v);
            }
        }
        debug_assert_eq!(full.len(), len);
        Ok(m)
    }

    /// Run `periods` periods from the reduced state `s`, sampling every period where `every`
    /// is set (else the start and the end only).
    pub fn run(&self, s: &[f64], periods: u32, every: bool) -> Result<Iterate, SimError> {
        if periods == 0 || periods > MAX_PERIODS {
            return Err(ParamError::BadOption {
                name: "periods",
                value: f64::from(periods),
                expected: format!("1 to {MAX_PERIODS} periods of the drive"),
            }
            .into());
        }
        let p = self.params_at(s, periods);
        let request = RunRequest {
            strobe: Some(if every { self.period } else { p.t_end() }),
            // The orbit tools read states, advances and impacts: none of the costly measurements.
            measure: MeasureSet::MOTION,
            ..RunRequest::new(p, self.options)
        };
        let out = run(&request, None)?;
        let mut states = Vec::with_capacity(out.strobe.len());
        let mut advances = Vec::with_capacity(out.strobe.len());
        let mut x0 = None;
        for sample in &out.strobe {
            let (s, x2) = self.reduce(sample.values());
            let x0 = *x0.get_or_insert(x2);
            states.push(s);
            advances.push(x2 - x0);
        }
        let sizes = (0..self.keys.len())
            .filter(|&i| i != self.platform)
            .map(|i| out.strobe_sizes[i])
            .collect();
        Ok(Iterate {
            sizes,
            states,
            advances,
            events: out.stats.events,
            summary: out.summary,
        })
    }
}
