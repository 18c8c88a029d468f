//! Periodic orbits of the stroboscopic map by shooting, their Floquet multipliers and what
//! they move the robot by.
//!
//! # Finding an orbit
//!
//! From the base parameters' start the robot runs a transient of `transient_periods`
//! periods, then `4·max_period` periods more whose samples show the period: the smallest
//! `k ≤ max_period` over which the samples repeat to within [`REPEAT`] of their spread.
//! Newton's method on `G(s) = P^k(s) − s` then converges on the fixed point from the last
//! sample (the residual of every component under [`TOLERANCE`] of its scale, or, where no
//! step lowers it further, under [`STALL_TOLERANCE`]: the accuracy of a map whose segments
//! are numeric). A fixed point of `P^k` that `P^d` returns for a divisor `d` of `k` is
//! reported at its smallest period `d`. Where no `k`
//! repeats, shooting is tried from the last sample for every `k ≤ max_period` in turn, which
//! finds an unstable orbit where the transient only wanders near one. Where none
//! converges, the error says why: the samples repeat with a period above `max_period`, or
//! do not repeat at all (chaotic-looking), or Newton's method failed on a period they show.
//!
//! # The Jacobian: finite differences of the map
//!
//! `DP^k` is taken by central differences of the map, each column from two runs of `k` periods from
//! `s ± h·e_j` (`h` a millionth of the size of the components of its unit). The map is smooth where
//! the orbit's event sequence does not change under the perturbation — every impact, stick and slip
//! event moves smoothly with the start — and finite differences take in the events without any
//! saltation algebra of their own. They are also right where the variational equations need care: a
//! sample taken while a contact sticks lies on the stick manifold, and a perturbation off it (a
//! velocity mismatch of the contact) is undone within `O(h)` by the sticking friction, conserving
//! momentum, so the map's derivative there is that of the projection onto the manifold followed by
//! the flow — what the runs from `s ± h·e_j` do by themselves. Such a map is not invertible (the
//! projection has a zero eigenvalue): a multiplier of 0 for each sticking contact at the section.
//! The variational Jacobian (the linearised flow of each segment composed with the saltation
//! matrices of the events, [`crate::robots::monodromy`]) is the independent check of these columns
//! at sections where nothing sticks; see [`Jacobian`].
//!
//! # Stability
//!
//! The multipliers are the eigenvalues of `DP^k` at the fixed point; the orbit is stable
//! where every one lies inside the unit circle.

use super::linalg::Matrix;
use super::{Iterate, Section, MAX_PERIODS};
use crate::error::{ParamError, SimError};
use crate::robot::Params;
use crate::run::RunOptions;

/// The longest period sought where none is given, in drive periods.
pub const DEFAULT_MAX_PERIOD: u32 = 8;
/// The longest period that may be asked for.
pub const MAX_MAX_PERIOD: u32 = 256;
/// The transient's length where none is given, in drive periods.
pub const DEFAULT_TRANSIENT: u32 = 200;
/// Newton's method has converged where every component of `P^k(s) − s` is within this
/// fraction of its scale.
pub const TOLERANCE: f64 = 1e-10;
/// The most Newton iterations.
pub const MAX_NEWTON: u32 = 30;
/// The finite differences' step, as a fraction of the size of the components of a unit.
pub const FD_STEP: f64 = 1e-6;
/// The smallest scale of a component, m, m/s, A: below anything these robots resolve.
pub const SCALE_FLOOR: f64 = 1e-9;
/// Newton's method that stalls (no step lowers the residual) under this fraction of the
/// scales has reached the map's own accuracy: the numeric segments' tolerance (`rtol`
/// 1e-10 of each component's size over the run) makes the map noisy at about that level.
pub const STALL_TOLERANCE: f64 = 1e-6;
/// The samples after the transient repeat with period `k` where every one is within this
/// fraction of the components' scales of the one `k` periods before.
pub const REPEAT: f64 = 1e-3;

/// How `DP^k` is computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Jacobian {
    /// Central differences of the map (the default; see the module's notes).
    #[default]
    FiniteDifferences,
    /// The variational equations along each segment with the saltation matrices of the
    /// events ([`crate::robots::monodromy`]).
    Variational,
}

impl Jacobian {
    /// Its name, as the front ends spell it.
    pub fn name(self) -> &'static str {
        match self {
            Jacobian::FiniteDifferences => "finite-differences",
            Jacobian::Variational => "variational",
        }
    }
}

/// How to look for an orbit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitOptions {
    /// The longest period sought, in drive periods (`K`).
    pub max_period: u32,
    /// The periods run before the period is looked for.
    pub transient_periods: u32,
    /// How `DP^k` is computed.
    pub jacobian: Jacobian,
    /// How each run is integrated.
    pub run: RunOptions,
}

impl Default for OrbitOptions {
    fn default() -> Self {
        OrbitOptions {
            max_period: DEFAULT_MAX_PERIOD,
            transient_periods: DEFAULT_TRANSIENT,
            jacobian: Jacobian::default(),
            run: RunOptions::default(),
        }
    }
}

/// Check a count of periods: `name` in `least..=MAX_PERIODS`.
pub fn check_periods(name: &'static str, value: u32, least: u32) -> Result<(), ParamError> {
    if value < least || value > MAX_PERIODS {
        return Err(ParamError::BadOption {
            name,
            value: f64::from(value),
            expected: format!("a whole number of drive periods in {least}..={MAX_PERIODS}"),
        });
    }
    Ok(())
}

impl OrbitOptions {
    /// Check the options.
    pub fn validate(&self) -> Result<(), ParamError> {
        if self.max_period == 0 || self.max_period > MAX_MAX_PERIOD {
            return Err(ParamError::BadOption {
                name: "max_period",
                value: f64::from(self.max_period),
                expected: format!("a whole number of drive periods in 1..={MAX_MAX_PERIOD}"),
            });
        }
        check_periods("transient_periods", self.transient_periods, 0)
    }
}

/// A periodic orbit of the stroboscopic map.
#[derive(Clone, Debug, PartialEq)]
pub struct Orbit {
    /// `k`: the orbit repeats every `k` drive periods.
    pub period_multiple: u32,
    /// The drive's period `T`, s.
    pub period: f64,
    /// The reduced state's components' names ([`Section::names`]).
    pub names: Vec<String>,
    /// The fixed point: the reduced state at the section.
    pub fixed_point: Vec<f64>,
    /// The start keys' values (the platform at 0) and `xi` that start a run on the orbit.
    pub start: Vec<(&'static str, f64)>,
    /// The Floquet multipliers `(re, im)`, largest modulus first.
    pub multipliers: Vec<(f64, f64)>,
    /// Whether every multiplier lies inside the unit circle.
    pub stable: bool,
    /// The platform's advance per drive period, m.
    pub advance_per_period: f64,
    /// The steady speed: the advance over `k·T` over `k·T`, m/s.
    pub steady_speed: f64,
    /// Impacts per drive period ([`crate::Summary::impacts`] over `k`).
    pub impacts_per_period: f64,
    /// Mode switches per drive period.
    pub events_per_period: f64,
    /// Newton iterations taken.
    pub newton_iterations: u32,
    /// The largest component of `P^k(s) − s` over its scale at the fixed point.
    pub residual: f64,
    /// How `DP^k` was computed.
    pub jacobian: Jacobian,
    /// `DP^k` at the fixed point.
    pub monodromy: Matrix,
    /// The scales the residual was measured against, per component.
    pub scale: Vec<f64>,
}

/// A multiplier within this of the unit circle is on it: the orbit is neutral (a family of
/// equilibria that friction holds, a robot stuck with a free direction).
pub const NEUTRAL: f64 = 1e-6;

/// `stable`, `unstable`, or `neutral` (the largest multiplier's modulus within [`NEUTRAL`]
/// of 1) for a spectral radius `r`.
pub fn stability(r: f64) -> &'static str {
    if (r - 1.0).abs() <= NEUTRAL {
        "neutral"
    } else if r < 1.0 {
        "stable"
    } else {
        "unstable"
    }
}

/// The largest modulus among `multipliers` (`(re, im)` pairs).
pub fn spectral_radius(multipliers: &[(f64, f64)]) -> f64 {
    multipliers
        .iter()
        .map(|m| m.0.hypot(m.1))
        .fold(0.0, f64::max)
}

/// Whether every one of `multipliers` lies inside the unit circle (none that is not a
/// number: a failed eigenvalue computation is not stable).
pub fn inside_unit_circle(multipliers: &[(f64, f64)]) -> bool {
    multipliers.iter().all(|m| m.0.hypot(m.1) < 1.0)
}

impl Orbit {
    /// `stable`, `unstable` or `neutral` ([`stability`]).
    pub fn stability(&self) -> &'static str {
        stability(self.spectral_radius())
    }

    /// The largest multiplier's modulus.
    pub fn spectral_radius(&self) -> f64 {
        spectral_radius(&self.multipliers)
    }

    /// The parameters that start a run of `k·T` on the orbit.
    pub fn start_params(&self, base: &Params) -> Params {
        let mut p = base.with_t_end(f64::from(self.period_multiple) * self.period);
        for &(key, v) in &self.start {
            p = p.with(key, v).expect("a start key is a parameter");
        }
        p
    }
}

/// Why no orbit was found.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum OrbitError {
    /// A run of the robot failed (or its parameters were refused).
    #[error(transparent)]
    Sim(#[from] SimError),
    /// Newton's method did not converge on the period the samples show.
    #[error(
        "no orbit found: the samples after the transient repeat every {period} period(s), but \
         Newton's method on P^{period}(s) - s did not converge ({why}; residual {residual:.3e} \
         of the state's scale after {iterations} iteration(s))"
    )]
    NotConverged {
        /// The period the samples show.
        period: u32,
        /// What stopped it.
        why: &'static str,
        /// The residual reached.
        residual: f64,
        /// Iterations taken.
        iterations: u32,
    },
    /// The samples repeat, with a period above the maximum.
    #[error(
        "no orbit of period up to {max_period} found: the samples after the transient repeat \
         every {period} periods (raise the maximum period to {period} or more)"
    )]
    PeriodExceeded {
        /// The period they repeat with.
        period: u32,
        /// The maximum asked for.
        max_period: u32,
    },
    /// The samples do not repeat, and shooting converged for no period.
    #[error(
        "no orbit of period up to {max_period} found: the {periods} samples after the \
         transient do not repeat (their closest return within {max_period} periods is \
         {closest:.3e} of their spread: chaotic-looking, or a long transient), and Newton's \
         method from the last one converged for no period up to {max_period}"
    )]
    Aperiodic {
        /// The maximum asked for.
        max_period: u32,
        /// Samples looked at.
        periods: u32,
        /// The closest return, as a fraction of the components' scales.
        closest: f64,
    },
}

impl From<ParamError> for OrbitError {
    fn from(e: ParamError) -> Self {
        OrbitError::Sim(e.into())
    }
}

/// Each component's scale from the samples and the run's sizes: its spread over the
/// samples, and at least a thousandth of the largest size among the components of its unit
/// over the whole run (`sizes`, [`Iterate::sizes`]: a converged transient has no spread, a
/// sample may fall where a component is near 0, a contact may stick at the section), and
/// [`SCALE_FLOOR`] at the very least (a robot at rest). The residual is measured against
/// these.
pub fn scales(section: &Section, samples: &[Vec<f64>], sizes: &[f64]) -> Vec<f64> {
    let d = section.dim();
    let units = units(section);
    let mut spread = vec![0.0f64; d];
    let mut size = vec![0.0f64; d];
    for i in 0..d {
        let (lo, hi, big) = samples.iter().fold(
            (f64::INFINITY, f64::NEG_INFINITY, 0.0f64),
            |(lo, hi, big), s| (lo.min(s[i]), hi.max(s[i]), big.max(s[i].abs())),
        );
        spread[i] = hi - lo;
        size[i] = big.max(sizes.get(i).copied().unwrap_or(0.0));
    }
    (0..d)
        .map(|i| {
            let same_unit = (0..d)
                .filter(|&j| units[j] == units[i])
                .map(|j| size[j].max(spread[j]))
                .fold(0.0, f64::max);
            spread[i].max(1e-3 * same_unit).max(SCALE_FLOOR)
        })
        .collect()
}

/// Each component's scale from its size: `|s_i|` or its largest over the orbit (`sizes`,
/// [`Iterate::sizes`]), at least a thousandth of the largest among the components of the same
/// unit, and [`SCALE_FLOOR`] at the very least. The continuation measures its arclength in
/// these ([`super::continuation`]).
pub fn magnitudes(section: &Section, s: &[f64], sizes: &[f64]) -> Vec<f64> {
    let units = units(section);
    let size: Vec<f64> = s.iter().zip(sizes).map(|(v, m)| v.abs().max(*m)).collect();
    size.iter()
        .zip(&units)
        .map(|(v, unit)| {
            let same = size
                .iter()
                .zip(&units)
                .filter(|(_, u)| u == &unit)
                .map(|(v, _)| *v)
                .fold(0.0, f64::max);
            v.max(1e-3 * same).max(SCALE_FLOOR)
        })
        .collect()
}

/// The units of the reduced state's components.
fn units(section: &Section) -> Vec<&'static str> {
    section
        .keys()
        .map(|k| {
            section
                .params()
                .spec(k.key)
                .map_or("-", |(_, spec)| spec.unit)
        })
        .collect()
}

/// `max |a_i − b_i| / scale_i`.
pub fn distance(a: &[f64], b: &[f64], scale: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .zip(scale)
        .map(|((a, b), s)| (a - b).abs() / s)
        .fold(0.0, f64::max)
}

/// `max over n of distance(samples[n + k], samples[n])`.
fn return_distance(samples: &[Vec<f64>], k: usize, scale: &[f64]) -> f64 {
    (0..samples.len().saturating_sub(k))
        .map(|n| distance(&samples[n + k], &samples[n], scale))
        .fold(0.0, f64::max)
}

/// `DP^k(s)` by central differences (see the module's notes), each step [`FD_STEP`] of the
/// largest size among the components of its unit over a run of `k` periods from `s`. Where
/// one of the two runs fails (a start off the model's domain), the other side's one-sided
/// difference stands in.
pub fn jacobian_fd(
    section: &Section,
    s: &[f64],
    k: u32,
    scale: &[f64],
) -> Result<Matrix, SimError> {
    jacobian_fd_at(section, s, &section.run(s, k, false)?, k, scale)
}

/// [`jacobian_fd`] with the run of `P^k(s)` already made (`image`: its end and sizes).
pub fn jacobian_fd_at(
    section: &Section,
    s: &[f64],
    image: &Iterate,
    k: u32,
    scale: &[f64],
) -> Result<Matrix, SimError> {
    let d = s.len();
    let units = units(section);
    let sizes = &image.sizes;
    let mut j = Matrix::zeros(d);
    for c in 0..d {
        // A millionth of the size of the components of this unit over the orbit: small
        // against the state, large against its round-off and the numeric segments' error.
        let size = (0..d)
            .filter(|&i| units[i] == units[c])
            .map(|i| s[i].abs().max(scale[i]).max(sizes[i]))
            .fold(0.0, f64::max);
        let h = FD_STEP * size;
        let mut plus = s.to_vec();
        plus[c] += h;
        let mut minus = s.to_vec();
        minus[c] -= h;
        let (p, m) = match (section.run(&plus, k, false), section.run(&minus, k, false)) {
            (Ok(p), Ok(m)) => (p.end().to_vec(), m.end().to_vec()),
            (Ok(p), Err(_)) => {
                minus = s.to_vec();
                (p.end().to_vec(), image.end().to_vec())
            }
            (Err(_), Ok(m)) => {
                plus = s.to_vec();
                (image.end().to_vec(), m.end().to_vec())
            }
            (Err(e), Err(_)) => return Err(e),
        };
        let column: Vec<f64> = p
            .iter()
            .zip(&m)
            .map(|(a, b)| (a - b) / (plus[c] - minus[c]))
            .collect();
        j.set_column(c, &column);
    }
    Ok(j)
}

/// `DP^k(s)` by `method`.
pub fn jacobian(
    section: &Section,
    s: &[f64],
    k: u32,
    scale: &[f64],
    method: Jacobian,
) -> Result<Matrix, SimError> {
    match method {
        Jacobian::FiniteDifferences => jacobian_fd(section, s, k, scale),
        Jacobian::Variational => section.monodromy(s, k),
    }
}

/// [`jacobian`] with the run of `P^k(s)` already made (`image`).
fn jacobian_at(
    section: &Section,
    s: &[f64],
    image: &Iterate,
    k: u32,
    scale: &[f64],
    method: Jacobian,
) -> Result<Matrix, SimError> {
    match method {
        Jacobian::FiniteDifferences => jacobian_fd_at(section, s, image, k, scale),
        Jacobian::Variational => section.monodromy(s, k),
    }
}

/// A converged shot: the fixed point and what Newton's method found there.
#[derive(Clone, Debug)]
pub struct Shot {
    /// The fixed point.
    pub s: Vec<f64>,
    /// Iterations taken.
    pub iterations: u32,
    /// The residual at the fixed point.
    pub residual: f64,
    /// `DP^k` at the fixed point.
    pub jacobian: Matrix,
}

/// Why a shot failed.
#[derive(Clone, Debug, PartialEq)]
pub enum Miss {
    /// A run failed.
    Sim(SimError),
    /// Newton's method stopped: what stopped it, the residual, the iterations.
    Stalled(&'static str, f64, u32),
}

impl From<SimError> for Miss {
    fn from(e: SimError) -> Self {
        Miss::Sim(e)
    }
}

/// Newton's method on `P^k(s) − s = 0` from `s0`, each step halved until the residual falls
/// (down to a 64th).
pub fn shoot(
    section: &Section,
    s0: &[f64],
    k: u32,
    scale: &[f64],
    method: Jacobian,
) -> Result<Shot, Miss> {
    let d = s0.len();
    let mut s = s0.to_vec();
    let mut image = section.run(&s, k, false)?;
    let mut r = distance(image.end(), &s, scale);
    // The shot at `s` (whose map's run is `image`), converged after `iterations`.
    let converged = |s: Vec<f64>, image: &Iterate, iterations: u32, residual: f64| {
        let jacobian = jacobian_at(section, &s, image, k, scale, method)?;
        Ok(Shot {
            s,
            iterations,
            residual,
            jacobian,
        })
    };
    for iteration in 0..=MAX_NEWTON {
        if r <= TOLERANCE {
            return converged(s, &image, iteration, r);
        }
        if iteration == MAX_NEWTON {
            break;
        }
        let mut a = jacobian_fd_at(section, &s, &image, k, scale)?;
        for i in 0..d {
            a.set(i, i, a.get(i, i) - 1.0);
        }
        let rhs: Vec<f64> = image.end().iter().zip(&s).map(|(p, s)| s - p).collect();
        let Some(delta) = a.solve(&rhs) else {
            return Err(Miss::Stalled(
                "DP - I is singular: a multiplier at 1",
                r,
                iteration,
            ));
        };
        let mut lambda = 1.0;
        loop {
            let trial: Vec<f64> = s.iter().zip(&delta).map(|(s, d)| s + lambda * d).collect();
            if let Ok(next) = section.run(&trial, k, false) {
                let rt = distance(next.end(), &trial, scale);
                if rt < r {
                    s = trial;
                    image = next;
                    r = rt;
                    break;
                }
            }
            lambda *= 0.5;
            if lambda < 1.0 / 64.0 {
                if r <= STALL_TOLERANCE {
                    // The map's own accuracy: converged.
                    return converged(s, &image, iteration + 1, r);
                }
                return Err(Miss::Stalled(
                    "no step along Newton's direction lowers the residual",
                    r,
                    iteration + 1,
                ));
            }
        }
    }
    Err(Miss::Stalled("the iteration limit", r, MAX_NEWTON))
}

/// The orbit through the converged `shot` of period `k`, at its smallest period: a fixed
/// point of `P^k` that `P^d` already returns (`d` a divisor of `k`, within
/// [`STALL_TOLERANCE`]) is the period-`d` orbit, shot again at `d`.
pub fn describe(
    section: &Section,
    shot: Shot,
    k: u32,
    scale: &[f64],
    method: Jacobian,
) -> Result<Orbit, SimError> {
    for d in (1..k).filter(|d| k.is_multiple_of(*d)) {
        let image = section.run(&shot.s, d, false)?;
        if distance(image.end(), &shot.s, scale) <= STALL_TOLERANCE {
            if let Ok(short) = shoot(section, &shot.s, d, scale, method) {
                return describe(section, short, d, scale, method);
            }
        }
    }
    let image = section.run(&shot.s, k, true)?;
    Ok(orbit_of(section, shot, k, scale, method, &image))
}

fn orbit_of(
    section: &Section,
    shot: Shot,
    k: u32,
    scale: &[f64],
    method: Jacobian,
    image: &Iterate,
) -> Orbit {
    let kf = f64::from(k);
    let multipliers = shot
        .jacobian
        .eigenvalues()
        .unwrap_or_else(|| vec![(f64::NAN, f64::NAN); shot.s.len()]);
    let stable = inside_unit_circle(&multipliers);
    let mut start = section.start_values(&shot.s);
    start.push(("xi", section.params().drive("xi")));
    Orbit {
        period_multiple: k,
        period: section.period(),
        names: section.names(),
        fixed_point: shot.s,
        start,
        multipliers,
        stable,
        advance_per_period: image.advance() / kf,
        steady_speed: image.advance() / (kf * section.period()),
        impacts_per_period: image.summary.impacts as f64 / kf,
        events_per_period: image.events as f64 / kf,
        newton_iterations: shot.iterations,
        residual: shot.residual,
        jacobian: method,
        monodromy: shot.jacobian,
        scale: scale.to_vec(),
    }
}

/// A run past its transient, sampled: the map, the record's run and the components' scales.
#[derive(Clone, Debug)]
pub struct Settled {
    /// The map.
    pub section: Section,
    /// The record: `4·max_period` periods after the transient, sampled every period.
    pub record: Iterate,
    /// The components' scales from the record ([`scales`]).
    pub scale: Vec<f64>,
}

/// Run `base` for `transient` periods from its start, then record `4·max_period` periods:
/// what the orbit search and a basin cell read the period from.
pub fn settle(
    base: &Params,
    run: RunOptions,
    transient: u32,
    max_period: u32,
) -> Result<Settled, SimError> {
    let section = Section::new(base, run)?;
    let mut s = section.start();
    if transient > 0 {
        s = section.run(&s, transient, false)?.end().to_vec();
    }
    let record = section.run(&s, 4 * max_period, true)?;
    let scale = scales(&section, &record.states, &record.sizes);
    Ok(Settled {
        section,
        record,
        scale,
    })
}

/// The smallest `k ≤ max` over which `samples` repeat within [`REPEAT`], and the closest
/// return over `1..=max` otherwise.
pub fn repeat_period(samples: &[Vec<f64>], max: u32, scale: &[f64]) -> Result<u32, f64> {
    let mut closest = f64::INFINITY;
    for k in 1..=max {
        if k as usize >= samples.len() {
            break;
        }
        let d = return_distance(samples, k as usize, scale);
        if d <= REPEAT {
            return Ok(k);
        }
        closest = closest.min(d);
    }
    Err(closest)
}

/// Find a periodic orbit of `base`'s robot (see the module's notes).
pub fn find(base: &Params, options: &OrbitOptions) -> Result<Orbit, OrbitError> {
    options.validate()?;
    let max = options.max_period;
    let Settled {
        section,
        record: rec,
        scale,
    } = settle(base, options.run, options.transient_periods, max)?;
    let samples = &rec.states;
    let last = samples.last().expect("a record has samples").clone();
    let try_period = |k: u32| shoot(&section, &last, k, &scale, options.jacobian);
    match repeat_period(samples, max, &scale) {
        Ok(k) => match try_period(k) {
            Ok(shot) => Ok(describe(&section, shot, k, &scale, options.jacobian)?),
            Err(Miss::Sim(e)) => Err(e.into()),
            Err(Miss::Stalled(why, residual, iterations)) => Err(OrbitError::NotConverged {
                period: k,
                why,
                residual,
                iterations,
            }),
        },
        Err(closest) => {
            for k in 1..=max {
                match try_period(k) {
                    Ok(shot) => return Ok(describe(&section, shot, k, &scale, options.jacobian)?),
                    Err(Miss::Sim(SimError::Param(e))) => return Err(e.into()),
                    Err(_) => {}
                }
            }
            // A period above the maximum, within the record?
            let longer = repeat_period(samples, 2 * max, &scale);
            match longer {
                Ok(period) => Err(OrbitError::PeriodExceeded {
                    period,
                    max_period: max,
                }),
                Err(_) => Err(OrbitError::Aperiodic {
                    max_period: max,
                    periods: rec.periods() as u32,
                    closest,
                }),
            }
        }
    }
}
