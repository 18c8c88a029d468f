//! Guard crossings located on dense output, never scanned for.
//!
//! After each accepted step the integrator samples every guard `g_k` (and its rate `ġ_k`) at
//! [`SUBSTEPS`]` + 1` evenly spaced points of the step's dense output. In each sub-interval:
//!
//! * a sign change `g ≥ 0 → g < 0` brackets a crossing;
//! * no sign change but `ġ < 0 → ġ > 0` means a minimum inside: it is located as the root of
//!   `ġ`, and if `g < 0` there the sub-interval holds *two* crossings — a graze — and the first is
//!   bracketed between the sub-interval's start and the minimum.
//!
//! This misses an excursion only if `ġ` changes sign twice within one sub-interval. The models
//! bound the step (`max_step`) to an eighth of the shortest period of their modes, so a
//! sub-interval spans at most 1/32 of any oscillation the equations can produce, and two extrema
//! of a guard cannot fit in it. The bracketed crossing is then polished by the Illinois variant
//! of regula falsi (falling back to bisection) until the bracket is a few ulps wide; the event is
//! placed at the bracket's outer end, the first point at which the old mode is invalid.

use crate::model::Guards;

/// Sub-intervals per step in which the guards are sampled.
pub const SUBSTEPS: usize = 4;

/// A located guard crossing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossing {
    /// Time of the crossing (first point past it), s.
    pub t: f64,
    /// Index of the guard that crossed.
    pub guard: usize,
}

/// Find the earliest crossing among guard samples `samples[j]` taken at `times[j]`.
///
/// `eval(s)` gives the guards at any time inside the step (from the dense output). The first
/// sample is the step's start, where the mode is assumed valid: a guard that is already below
/// zero there is treated as just crossing (the event is placed at once).
pub fn first_sampled_crossing<F: FnMut(f64) -> Guards>(
    times: &[f64],
    samples: &[Guards],
    mut eval: F,
) -> Option<Crossing> {
    debug_assert_eq!(times.len(), samples.len());
    for j in 0..times.len() - 1 {
        let (ta, tb) = (times[j], times[j + 1]);
        let (sa, sb) = (&samples[j], &samples[j + 1]);
        let mut best: Option<Crossing> = None;
        for k in 0..sa.len {
            let (ga, gb) = (sa.g[k], sb.g[k]);
            if !ga.is_finite() && ga > 0.0 {
                continue; // inactive guard
            }
            let bracket = if gb < 0.0 {
                Some(tb)
            } else if ga >= 0.0 && sa.dg[k] < 0.0 && sb.dg[k] > 0.0 {
                // A minimum inside: where is it, and does the guard dip below zero there?
                let t_min = bisect(ta, tb, |s| eval(s).dg[k] > 0.0);
                (eval(t_min).g[k] < 0.0).then_some(t_min)
            } else {
                None
            };
            if let Some(t_out) = bracket {
                let t = locate(ta, ga.max(0.0), t_out, |s| eval(s).g[k]);
                if best.is_none_or(|b| t < b.t) {
                    best = Some(Crossing { t, guard: k });
                }
            }
        }
        if best.is_some() {
            return best;
        }
    }
    None
}

/// Bisection for the first point where `outside(s)` holds, given `!outside(a)` and `outside(b)`.
fn bisect<P: FnMut(f64) -> bool>(mut a: f64, mut b: f64, mut outside: P) -> f64 {
    while let Some(m) = midpoint(a, b) {
        if outside(m) {
            b = m;
        } else {
            a = m;
        }
    }
    b
}

/// Midpoint of `[a, b]`, or `None` when the bracket cannot be split further.
#[inline]
fn midpoint(a: f64, b: f64) -> Option<f64> {
    let m = a + 0.5 * (b - a);
    (m > a && m < b).then_some(m)
}

/// Root of `g` in `[a, b]` with `g(a) = ga ≥ 0 > g(b)`: returns the smallest located point with
/// `g < 0`, within a few ulps of the root (Illinois regula falsi with a bisection safeguard).
pub fn locate<G: FnMut(f64) -> f64>(mut a: f64, mut ga: f64, mut b: f64, mut g: G) -> f64 {
    let mut gb = g(b);
    if gb >= 0.0 {
        // The caller's sample said "outside"; trust a bisection on the sign instead.
        return bisect(a, b, |s| g(s) < 0.0);
    }
    let mut side = 0i8;
    for _ in 0..200 {
        let width = b - a;
        if midpoint(a, b).is_none() {
            break;
        }
        let mut s = if ga - gb > 0.0 {
            b - gb * width / (gb - ga)
        } else {
            a + 0.5 * width
        };
        // Keep strictly inside, and avoid creeping by one end.
        if !(s > a && s < b) {
            s = a + 0.5 * width;
        }
        let gs = g(s);
        if gs < 0.0 {
            b = s;
            gb = gs;
            if side == -1 {
                ga *= 0.5;
            }
            side = -1;
        } else {
            a = s;
            ga = gs;
            if side == 1 {
                gb *= 0.5;
            }
            side = 1;
        }
        // Bisect when regula falsi makes poor progress.
        if b - a > 0.5 * width {
            if let Some(m) = midpoint(a, b) {
                let gm = g(m);
                if gm < 0.0 {
                    b = m;
                    gb = gm;
                } else {
                    a = m;
                    ga = gm;
                }
                side = 0;
            }
        }
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;

    fn guards1(g: f64, dg: f64) -> Guards {
        let mut out = Guards::default();
        out.push(g, dg);
        out
    }

    #[test]
    fn locates_a_simple_root_to_an_ulp() {
        // cos(t) − 0.5 crosses zero at π/3.
        let t = locate(0.0, 0.5, 2.0, |s| s.cos() - 0.5);
        assert!(
            (t - std::f64::consts::FRAC_PI_3).abs() <= 4.0 * f64::EPSILON,
            "{t}"
        );
        assert!(t.cos() - 0.5 < 0.0);
    }

    #[test]
    fn catches_a_graze_between_samples() {
        // g(s) = (s − 0.5)² − 1e-10 dips below zero on (0.5 − 1e-5, 0.5 + 1e-5) only: both
        // sample points are positive, the rate changes sign, the minimum is found.
        let f = |s: f64| guards1((s - 0.5).powi(2) - 1e-10, 2.0 * (s - 0.5));
        let times = [0.0, 1.0];
        let samples = [f(0.0), f(1.0)];
        let c = first_sampled_crossing(&times, &samples, f).expect("graze found");
        assert!((c.t - (0.5 - 1e-5)).abs() < 1e-15, "{}", c.t);
    }

    #[test]
    fn tangency_without_crossing_is_not_an_event() {
        let f = |s: f64| guards1((s - 0.5).powi(2), 2.0 * (s - 0.5));
        assert_eq!(
            first_sampled_crossing(&[0.0, 1.0], &[f(0.0), f(1.0)], f),
            None
        );
    }

    #[test]
    fn earliest_of_several_guards_wins() {
        let f = |s: f64| {
            let mut g = Guards::default();
            g.push(0.7 - s, -1.0);
            g.push(f64::INFINITY, 0.0);
            g.push(0.3 - s, -1.0);
            g
        };
        let c = first_sampled_crossing(&[0.0, 0.5, 1.0], &[f(0.0), f(0.5), f(1.0)], f).unwrap();
        assert_eq!(c.guard, 2);
        assert!((c.t - 0.3).abs() < 1e-15);
    }
}
