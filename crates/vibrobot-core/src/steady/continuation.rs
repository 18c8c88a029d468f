//! A periodic orbit followed over one parameter by pseudo-arclength continuation, with the
//! bifurcations it passes.
//!
//! # Method
//!
//! The unknowns are `z = (s, λ)`: the fixed point of `P^k` and the parameter, each component
//! divided by its scale (its size at the start, [`super::orbit::magnitudes`], and the range `|stop
//! − start|` for `λ`) so that one arclength measures them all. `G(z) = (P^k(s; λ) − s)/scale`; its
//! Jacobian `A = [∂G/∂s | ∂G/∂λ]` is taken by central differences of the map
//! ([`super::orbit::jacobian_fd_at`], and two runs at `λ ± h`). From an accepted point with unit
//! tangent `t` (the null vector of `A`, oriented as the last one) the predictor steps `h` along
//! `t`; the corrector solves `G(z) = 0, t·(z − z_pred) = 0` by a chord iteration with `A` of the
//! accepted point. A corrector that does not converge in [`MAX_CORRECTOR`] iterations halves the
//! step; one that converges in two or fewer lengthens it by half, up to
//! [`ContinuationOptions::max_step`]. The branch ends where `λ` leaves the range, after
//! [`ContinuationOptions::max_points`] points, where the step falls below
//! [`ContinuationOptions::min_step`], or where `λ` stalls ([`STALL_POINTS`]) or the state runs
//! off ([`RUN_OFF`]): the orbit grows along the branch while `λ` approaches a value it does not
//! pass.
//!
//! # Bifurcations
//!
//! Between two accepted points, with `J = DP^k` at each:
//!
//! * a **fold** where the tangent's `λ` component changes sign (the branch turns back; a
//!   multiplier passes +1 there);
//! * a **period doubling** where `det(J + I)` changes sign: a real multiplier passes −1 (a
//!   complex pair only contributes `|μ + 1|² > 0`); located by linear interpolation of
//!   `det(J + I)`;
//! * a **Neimark–Sacker** point where the number of complex multipliers outside the unit
//!   circle changes;
//! * **grazing** where the impacts per period change (an engagement of a stop appears or
//!   vanishes: the orbit's distance to the stop crossed zero), and a **stick** change where
//!   the mode switches per period change with the same impacts (a stick or slip phase
//!   appeared or vanished). Both are located by bisection along the branch to within
//!   `1/256` of the step.
//!
//! Each is reported with its parameter value and the multiplier that crossed, at the point
//! nearer the crossing (within a step of it: its distance from −1 or +1 shrinks with the
//! step).

use super::linalg::Matrix;
use super::orbit::{self, jacobian_fd_at, Orbit, OrbitError, OrbitOptions};
use super::Section;
use crate::error::{ParamError, SimError};
use crate::robot::Params;

/// [`Branch::ended`] of a branch stopped by its caller.
pub const STOPPED: &str = "stopped";

/// The most corrector iterations per step.
pub const MAX_CORRECTOR: u32 = 8;
/// The corrector has converged where every scaled residual is below this.
pub const CORRECTOR_TOLERANCE: f64 = 1e-9;
/// The branch ends where `λ` moved by less than [`STALL_FRACTION`] of the range over this
/// many points.
pub const STALL_POINTS: usize = 1000;
/// The branch ends where a component of the orbit's state grows to this many times its
/// size over the start's orbit.
pub const RUN_OFF: f64 = 1000.0;
/// See [`STALL_POINTS`].
pub const STALL_FRACTION: f64 = 1e-4;
/// Bisections locating a change of the event sequence.
const BISECTIONS: u32 = 8;

/// How to follow an orbit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContinuationOptions {
    /// How to find the orbit at the start (its period, the transient).
    pub orbit: OrbitOptions,
    /// The first step, as a fraction of the range's scaled length.
    pub step: f64,
    /// The longest step.
    pub max_step: f64,
    /// The shortest step: below it the branch ends.
    pub min_step: f64,
    /// The most points.
    pub max_points: u32,
}

impl Default for ContinuationOptions {
    fn default() -> Self {
        ContinuationOptions {
            orbit: OrbitOptions::default(),
            step: 0.01,
            max_step: 0.04,
            min_step: 1e-6,
            max_points: 5000,
        }
    }
}

impl ContinuationOptions {
    /// Check the options.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.orbit.validate()?;
        for (name, v) in [
            ("step", self.step),
            ("max_step", self.max_step),
            ("min_step", self.min_step),
        ] {
            if !(v > 0.0 && v <= 1.0) {
                return Err(ParamError::BadOption {
                    name,
                    value: v,
                    expected: "a fraction of the range in (0, 1]".to_string(),
                });
            }
        }
        if self.max_points < 2 {
            return Err(ParamError::BadOption {
                name: "max_points",
                value: f64::from(self.max_points),
                expected: "at least 2 points".to_string(),
            });
        }
        Ok(())
    }
}

/// What a bifurcation is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// The branch turns back.
    Fold,
    /// A real multiplier passes −1.
    PeriodDoubling,
    /// A complex pair leaves or enters the unit circle.
    NeimarkSacker,
    /// A stop's engagement appears or vanishes.
    Grazing,
    /// A stick or slip phase appears or vanishes.
    Stick,
}

impl Kind {
    /// Its name, as the outputs write it.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Fold => "fold",
            Kind::PeriodDoubling => "period-doubling",
            Kind::NeimarkSacker => "neimark-sacker",
            Kind::Grazing => "grazing",
            Kind::Stick => "stick",
        }
    }
}

/// A point of the branch.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    /// The parameter's value.
    pub value: f64,
    /// The fixed point.
    pub state: Vec<f64>,
    /// The Floquet multipliers, largest modulus first.
    pub multipliers: Vec<(f64, f64)>,
    /// Whether every multiplier lies inside the unit circle.
    pub stable: bool,
    /// The steady speed, m/s.
    pub steady_speed: f64,
    /// The platform's advance per drive period, m.
    pub advance_per_period: f64,
    /// Impacts per drive period.
    pub impacts_per_period: f64,
    /// Mode switches per drive period.
    pub events_per_period: f64,
    /// Corrector iterations it took.
    pub iterations: u32,
    /// `DP^k` there.
    monodromy: Matrix,
    /// The unit tangent there, scaled.
    tangent: Vec<f64>,
}

/// A bifurcation passed between two points.
#[derive(Clone, Debug, PartialEq)]
pub struct Bifurcation {
    /// What it is.
    pub kind: Kind,
    /// The parameter's value there (interpolated, or bisected).
    pub value: f64,
    /// The points it lies between (indices into [`Branch::points`]).
    pub between: (usize, usize),
    /// The multiplier that crossed, at the nearer point (`NaN` for the event changes).
    pub multiplier: (f64, f64),
}

/// A followed branch.
#[derive(Clone, Debug, PartialEq)]
pub struct Branch {
    /// The parameter.
    pub key: String,
    /// The orbit's period, in drive periods.
    pub period_multiple: u32,
    /// The reduced state's components' names.
    pub names: Vec<String>,
    /// The points, in the order of the branch.
    pub points: Vec<Point>,
    /// The bifurcations, in the order of the branch.
    pub bifurcations: Vec<Bifurcation>,
    /// Why the branch ends.
    pub ended: String,
    /// The orbit at the start.
    pub start: Orbit,
}

/// The branch's state between steps.
struct Follower<'a> {
    names: Vec<String>,
    base: Section,
    key: &'a str,
    k: u32,
    scale: Vec<f64>,
    range: f64,
}

impl Follower<'_> {
    fn unscale(&self, z: &[f64]) -> (Vec<f64>, f64) {
        let d = self.scale.len();
        let s = (0..d).map(|i| z[i] * self.scale[i]).collect();
        (s, z[d] * self.range)
    }

    fn section(&self, lambda: f64) -> Result<Section, ParamError> {
        self.base.with(self.key, lambda)
    }

    /// The scaled residual `G(z)`, and the image's run.
    fn residual(&self, z: &[f64]) -> Result<(Vec<f64>, super::Iterate), SimError> {
        let (s, lambda) = self.unscale(z);
        let section = self.section(lambda)?;
        let image = section.run(&s, self.k, false)?;
        let g = image
            .end()
            .iter()
            .zip(&s)
            .zip(&self.scale)
            .map(|((p, s), sc)| (p - s) / sc)
            .collect();
        Ok((g, image))
    }

    /// `A = ∂G/∂z` (d × (d + 1), row-major) and `DP^k` at `z`.
    fn jacobian(
        &self,
        z: &[f64],
        image: &super::Iterate,
    ) -> Result<(Vec<Vec<f64>>, Matrix), SimError> {
        let d = self.scale.len();
        let (s, lambda) = self.unscale(z);
        let section = self.section(lambda)?;
        let j = jacobian_fd_at(&section, &s, image, self.k, &self.scale)?;
        // A central difference in λ; one-sided where λ ± h leaves the parameter's domain.
        let h = 1e-7 * lambda.abs().max(1e-3 * self.range);
        let at = |l: f64| -> Result<Vec<f64>, SimError> {
            Ok(self.section(l)?.run(&s, self.k, false)?.end().to_vec())
        };
        let (plus, minus, width) = match (at(lambda + h), at(lambda - h)) {
            (Ok(p), Ok(m)) => (p, m, 2.0 * h),
            (Ok(p), Err(_)) => (p, at(lambda)?, h),
            (Err(_), Ok(m)) => (at(lambda)?, m, h),
            (Err(e), Err(_)) => return Err(e),
        };
        let a = (0..d)
            .map(|i| {
                let mut row: Vec<f64> = (0..d)
                    .map(|c| {
                        j.get(i, c) * self.scale[c] / self.scale[i] - f64::from(u8::from(i == c))
                    })
                    .collect();
                row.push((plus[i] - minus[i]) / width * self.range / self.scale[i]);
                row
            })
            .collect();
        Ok((a, j))
    }

    /// Solve the bordered system `[A; t] x = rhs`.
    fn bordered(a: &[Vec<f64>], t: &[f64], rhs: &[f64]) -> Option<Vec<f64>> {
        let mut rows: Vec<Vec<f64>> = a.to_vec();
        rows.push(t.to_vec());
        Matrix::from_rows(&rows).solve(rhs)
    }

    /// The unit tangent at a point with Jacobian `a`, oriented along `previous`.
    fn tangent(a: &[Vec<f64>], previous: &[f64]) -> Option<Vec<f64>> {
        let d = a.len();
        let mut rhs = vec![0.0; d + 1];
        rhs[d] = 1.0;
        let t = Follower::bordered(a, previous, &rhs)?;
        let norm = t.iter().map(|v| v * v).sum::<f64>().sqrt();
        Some(t.iter().map(|v| v / norm).collect())
    }

    /// Correct the prediction `z + h·t` with the chord `a`; the point and its iterations.
    fn correct(
        &self,
        z: &[f64],
        t: &[f64],
        a: &[Vec<f64>],
        h: f64,
    ) -> Option<(Vec<f64>, super::Iterate, u32)> {
        let mut y: Vec<f64> = z.iter().zip(t).map(|(z, t)| z + h * t).collect();
        let predicted = y.clone();
        for it in 1..=MAX_CORRECTOR {
            let (g, image) = self.residual(&y).ok()?;
            let norm = g.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if !norm.is_finite() {
                return None;
            }
            let arc: f64 = t
                .iter()
                .zip(&y)
                .zip(&predicted)
                .map(|((t, y), p)| t * (y - p))
                .sum();
            if norm <= CORRECTOR_TOLERANCE && arc.abs() <= CORRECTOR_TOLERANCE {
                return Some((y, image, it - 1));
            }
            let mut rhs: Vec<f64> = g.iter().map(|v| -v).collect();
            rhs.push(-arc);
            let delta = Follower::bordered(a, t, &rhs)?;
            for (y, d) in y.iter_mut().zip(&delta) {
                *y += d;
            }
        }
        None
    }

    /// The accepted point at `z` with its image's run.
    fn point(
        &self,
        z: &[f64],
        image: &super::Iterate,
        previous: &[f64],
        iterations: u32,
    ) -> Result<(Point, Vec<Vec<f64>>), SimError> {
        let (a, j) = self.jacobian(z, image)?;
        let tangent =
            Follower::tangent(&a, previous).ok_or(SimError::Param(ParamError::BadOption {
                name: "step",
                value: 0.0,
                expected: "a branch with a tangent (the continuation met a singular point)".into(),
            }))?;
        let (s, lambda) = self.unscale(z);
        let multipliers = j
            .eigenvalues()
            .unwrap_or_else(|| vec![(f64::NAN, f64::NAN); s.len()]);
        let kf = f64::from(self.k);
        let period = self.section(lambda)?.period();
        Ok((
            Point {
                value: lambda,
                state: s,
                stable: orbit::inside_unit_circle(&multipliers),
                multipliers,
                steady_speed: image.advance() / (kf * period),
                advance_per_period: image.advance() / kf,
                impacts_per_period: image.summary.impacts as f64 / kf,
                events_per_period: image.events as f64 / kf,
                iterations,
                monodromy: j,
                tangent,
            },
            a,
        ))
    }

    /// The event signature at `z`: impacts and mode switches per orbit.
    fn signature(image: &super::Iterate) -> (u64, u64) {
        (image.summary.impacts, image.events)
    }
}

/// The complex multipliers outside the unit circle.
fn complex_outside(m: &[(f64, f64)]) -> usize {
    m.iter()
        .filter(|(re, im)| im.abs() > 1e-9 && re.hypot(*im) > 1.0)
        .count()
}

/// The multiplier nearest `target` (real).
fn nearest(m: &[(f64, f64)], target: f64) -> (f64, f64) {
    *m.iter()
        .min_by(|a, b| {
            (a.0 - target)
                .hypot(a.1)
                .total_cmp(&(b.0 - target).hypot(b.1))
        })
        .unwrap_or(&(f64::NAN, f64::NAN))
}

/// Whether `key` can be followed from `start` to `stop`: a parameter of the robot (not one of
/// its start keys, nor `t_end`, which no orbit depends on), not a choice among named values,
/// and one whose change keeps the drive's period a continuous function (not the rotors'
/// speed ratio, whose period jumps with its denominator).
pub fn check_parameter(
    section: &Section,
    key: &str,
    start: f64,
    stop: f64,
) -> Result<(), ParamError> {
    let p = section.params();
    let (_, spec) = p.spec(key).ok_or_else(|| p.unknown(key))?;
    let refuse = |why: String| {
        Err(ParamError::BadOption {
            name: "param",
            value: start,
            expected: format!("a parameter that can be followed continuously: `{key}` {why}"),
        })
    };
    if key == crate::params::T_END {
        return refuse("has no effect (the runs are counted in drive periods)".into());
    }
    if p.robot().start_keys().iter().any(|k| k.key == key) {
        return refuse("sets the start, which the orbit does not depend on".into());
    }
    if let crate::params::Domain::Choice { .. } = spec.domain {
        return refuse("is a choice among named values".into());
    }
    let multiple = |v: f64| -> Result<f64, ParamError> {
        let s = section.with(key, v)?;
        Ok(s.period() / s.params().period())
    };
    let (a, b) = (multiple(start)?, multiple(stop)?);
    let near = multiple(start + 1e-6 * (stop - start));
    let same = |x: f64, y: f64| (x - y).abs() <= 1e-9 * x.abs();
    if near.map_or(true, |n| !same(n, a)) || !same(a, b) {
        return refuse(
            "changes the drive's period discontinuously (a speed ratio whose denominator \
             sets the period)"
                .into(),
        );
    }
    Ok(())
}

/// Follow the orbit of `base`'s robot at `key = start` to `key = stop`.
pub fn follow(
    base: &Params,
    key: &str,
    start: f64,
    stop: f64,
    options: &ContinuationOptions,
) -> Result<Branch, OrbitError> {
    follow_watched(base, key, start, stop, options, &mut |_| true)
}

/// [`follow`], calling `go_on` with the number of points after each one: where it returns
/// `false` the branch ends there ("stopped"), its points and bifurcations kept (Ctrl-C).
pub fn follow_watched(
    base: &Params,
    key: &str,
    start: f64,
    stop: f64,
    options: &ContinuationOptions,
    go_on: &mut dyn FnMut(usize) -> bool,
) -> Result<Branch, OrbitError> {
    options.validate()?;
    if !(start.is_finite() && stop.is_finite() && start != stop) {
        return Err(ParamError::BadOption {
            name: "param",
            value: stop,
            expected: format!(
                "a range START:STOP of two different finite values (START = {start})"
            ),
        }
        .into());
    }
    let at_start = base.with_values(&[(key, start)])?;
    let section = Section::new(base, options.orbit.run)?;
    check_parameter(&section, key, start, stop)?;
    let found = orbit::find(&at_start, &options.orbit)?;
    let sizes = section
        .with(key, start)?
        .run(&found.fixed_point, found.period_multiple, false)?
        .sizes;
    let follower = Follower {
        names: section.names(),
        scale: orbit::magnitudes(&section, &found.fixed_point, &sizes),
        base: section,
        key,
        k: found.period_multiple,
        range: (stop - start).abs(),
    };
    let d = found.fixed_point.len();
    let mut z: Vec<f64> = found
        .fixed_point
        .iter()
        .zip(&follower.scale)
        .map(|(s, sc)| s / sc)
        .collect();
    z.push(start / follower.range);
    let sign = (stop - start).signum();
    let mut guess = vec![0.0; d + 1];
    guess[d] = sign;
    // The map's run at the first point as the branch sees it (its scaled coordinates).
    let (_, image) = follower.residual(&z)?;
    let (first, mut a) = follower.point(&z, &image, &guess, found.newton_iterations)?;
    let mut points = vec![first];
    let mut signatures = vec![Follower::signature(&image)];
    let mut zs = vec![z.clone()];
    let mut bifurcations = Vec::new();
    let mut h = options.step;
    let (lo, hi) = (start.min(stop), start.max(stop));
    let ended;
    loop {
        if !go_on(points.len()) {
            ended = STOPPED.to_string();
            break;
        }
        if points.len() as u32 >= options.max_points {
            ended = format!("the most points, {}", options.max_points);
            break;
        }
        let last = points.last().expect("a point");
        let t = last.tangent.clone();
        let Some((y, image, iterations)) = follower.correct(&z, &t, &a, h) else {
            h *= 0.5;
            if h < options.min_step {
                ended = format!(
                    "the step fell below {:e} of the range at {key} = {}: the corrector did not converge (a sharp turn, or an orbit that stops existing)",
                    options.min_step,
                    last.value
                );
                break;
            }
            continue;
        };
        let (point, a_new) = match follower.point(&y, &image, &t, iterations) {
            Ok(p) => p,
            Err(_) => {
                h *= 0.5;
                if h < options.min_step {
                    ended = format!("the step fell below {:e} of the range", options.min_step);
                    break;
                }
                continue;
            }
        };
        let i = points.len();
        let previous = &points[i - 1];
        // Bifurcations between the last point and this one.
        if previous.tangent[d].signum() != point.tangent[d].signum() {
            let value = if sign * (point.value - previous.value) > 0.0 {
                point.value
            } else {
                previous.value
            };
            bifurcations.push(Bifurcation {
                kind: Kind::Fold,
                value,
                between: (i - 1, i),
                multiplier: nearest(&point.multipliers, 1.0),
            });
        }
        let (pa, pb) = (
            previous.monodromy.shifted_det(1.0),
            point.monodromy.shifted_det(1.0),
        );
        if pa.signum() != pb.signum() {
            let f = pa / (pa - pb);
            // The multiplier through −1 at the point nearer the crossing.
            let nearer = if f < 0.5 { previous } else { &point };
            let multiplier = nearest(&nearer.multipliers, -1.0);
            bifurcations.push(Bifurcation {
                kind: Kind::PeriodDoubling,
                value: previous.value + f * (point.value - previous.value),
                between: (i - 1, i),
                multiplier,
            });
        }
        if complex_outside(&previous.multipliers) != complex_outside(&point.multipliers) {
            let m = point
                .multipliers
                .iter()
                .copied()
                .filter(|m| m.1.abs() > 1e-9)
                .min_by(|a, b| {
                    (a.0.hypot(a.1) - 1.0)
                        .abs()
                        .total_cmp(&(b.0.hypot(b.1) - 1.0).abs())
                })
                .unwrap_or((f64::NAN, f64::NAN));
            bifurcations.push(Bifurcation {
                kind: Kind::NeimarkSacker,
                value: 0.5 * (previous.value + point.value),
                between: (i - 1, i),
                multiplier: m,
            });
        }
        let sig = Follower::signature(&image);
        let before = signatures[i - 1];
        if sig != before {
            let kind = if sig.0 != before.0 {
                Kind::Grazing
            } else {
                Kind::Stick
            };
            // Bisect along the step for where the signature changes.
            let (mut lo_h, mut hi_h) = (0.0, h);
            let mut value = 0.5 * (previous.value + point.value);
            for _ in 0..BISECTIONS {
                let mid = 0.5 * (lo_h + hi_h);
                match follower.correct(&zs[i - 1], &previous.tangent, &a, mid) {
                    Some((ym, im, _)) => {
                        value = follower.unscale(&ym).1;
                        if Follower::signature(&im) == before {
                            lo_h = mid;
                        } else {
                            hi_h = mid;
                        }
                    }
                    None => break,
                }
            }
            bifurcations.push(Bifurcation {
                kind,
                value,
                between: (i - 1, i),
                multiplier: (f64::NAN, f64::NAN),
            });
        }
        let outside =
            point.value < lo - 1e-12 * follower.range || point.value > hi + 1e-12 * follower.range;
        z = y;
        a = a_new;
        zs.push(z.clone());
        signatures.push(sig);
        points.push(point);
        if outside {
            ended = format!("{key} left the range [{lo}, {hi}]");
            break;
        }
        if let Some(i) = (0..d).find(|&i| z[i].abs() > RUN_OFF) {
            ended = format!(
                "the orbit's {} grew to {} times its size at the start, at {key} = {}: it grows \
                 without bound as {key} approaches a value it does not pass",
                follower.names[i],
                RUN_OFF,
                points.last().expect("a point").value
            );
            break;
        }
        let n = points.len();
        if n > STALL_POINTS
            && (points[n - 1].value - points[n - 1 - STALL_POINTS].value).abs()
                < STALL_FRACTION * follower.range
        {
            ended = format!(
                "{key} stalls near {}: over the last {STALL_POINTS} points the orbit's state moved \
                 along the branch while {key} changed by less than {STALL_FRACTION:e} of the \
                 range (the orbit grows without bound as {key} approaches that value, or the \
                 branch winds in a tight spiral)",
                points[n - 1].value
            );
            break;
        }
        if iterations <= 2 {
            h = (h * 1.5).min(options.max_step);
        } else if iterations >= 5 {
            h *= 0.7;
        }
    }
    Ok(Branch {
        key: key.to_string(),
        period_multiple: found.period_multiple,
        names: found.names.clone(),
        points,
        bifurcations,
        ended,
        start: found,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shifted_determinants_see_a_multiplier_cross() {
        // diag(-0.9, 0.5) + I has det 0.1·1.5 > 0; diag(-1.1, 0.5) + I has det < 0.
        let a = Matrix::from_rows(&[vec![-0.9, 0.0], vec![0.0, 0.5]]);
        let b = Matrix::from_rows(&[vec![-1.1, 0.0], vec![0.0, 0.5]]);
        assert!(a.shifted_det(1.0) > 0.0 && b.shifted_det(1.0) < 0.0);
        assert!((a.shifted_det(1.0) - 0.15).abs() < 1e-15);
    }
}
