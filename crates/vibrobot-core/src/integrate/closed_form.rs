//! Guaranteed root isolation on closed-form segments.
//!
//! On a closed-form segment every guard `g(t)` comes with its rate `g'(t)` and a bound `K(t)`
//! on `|g''|` over the rest of the segment (from the oscillator's decaying envelopes). From a
//! point where `g > 0` the guard cannot reach zero before
//!
//! ```text
//!   δ = (g' + √(g'² + 2·K·g)) / K          (the positive root of g + g'·δ − K·δ²/2)
//! ```
//!
//! so marching by the smallest `δ` of all guards never skips a root — not even a graze whose
//! excursion below zero is far shorter than any sampling grid. Near a transversal root `δ`
//! converges quadratically (it is a Newton step corrected by the curvature bound). To finish
//! faster, a plain Newton step `g/|g'|` (slightly lengthened) is also tried where it is certified:
//! the guard is monotone over it (`|g'| > K·Δ`) and every other guard is provably positive over
//! it. A certified Newton step that lands past the root brackets exactly one root, which is then
//! polished by safeguarded Newton iteration to a few ulps; the event is placed at the first
//! point past the root, as in the numeric path.

use crate::event::Crossing;
use crate::model::{ClosedSegment, GuardBounds};

/// Lengthening of the Newton step so that it lands past a convex root instead of creeping.
const NEWTON_OVERSHOOT: f64 = 1e-3;

/// Guaranteed root-free step of one guard from a point where it is positive.
#[inline]
fn safe_step(g: f64, dg: f64, k: f64) -> f64 {
    if g.is_infinite() {
        return f64::INFINITY;
    }
    if k <= 0.0 {
        return if dg >= 0.0 { f64::INFINITY } else { g / -dg };
    }
    let root = (dg * dg + 2.0 * k * g).sqrt();
    if dg > 0.0 {
        (dg + root) / k
    } else {
        2.0 * g / (root - dg)
    }
}

/// Smallest increment of `t` that changes it.
#[inline]
fn ulp(t: f64) -> f64 {
    f64::EPSILON * t.abs().max(f64::MIN_POSITIVE)
}

/// The first guard crossing of `seg` in `(t0, t_end]`, or `None`. `evals` counts guard
/// evaluations.
///
/// A guard that starts at zero without a positive rate, or whose guaranteed clearance is below
/// `probe`, is a degenerate start — typically a
/// contact that has just broken away with its holding force exactly at the bound, whose sliding
/// velocity grows from zero with zero acceleration, or a start at rest under a drive that is
/// exactly zero. Its sign is then decided by round-off or by higher derivatives; it is left out
/// of the march over the first `probe` seconds (far below any physical time scale) and must be
/// positive at `t0 + probe`, or the mode is left there, where the direction is clear.
pub fn first_crossing<const N: usize, S: ClosedSegment<N>>(
    seg: &S,
    t0: f64,
    t_end: f64,
    probe: f64,
    evals: &mut u64,
) -> Option<Crossing> {
    // Two buffers, swapped by reference as the march advances.
    let (mut buf_a, mut buf_b) = (GuardBounds::default(), GuardBounds::default());
    let (mut gb, mut next) = (&mut buf_a, &mut buf_b);
    seg.guards(t0, gb);
    *evals += 1;
    let t_probe = t0 + probe;
    let mut pending = [false; crate::model::MAX_GUARDS];
    let mut any_pending = false;
    let start = gb.guards;
    // Guards that are off (+∞) stay off for the whole segment.
    let mut active = [0usize; crate::model::MAX_GUARDS];
    let mut n_active = 0;
    for k in 0..gb.guards.len {
        if gb.guards.g[k] != f64::INFINITY {
            active[n_active] = k;
            n_active += 1;
        }
    }
    let active = &active[..n_active];
    for &k in active {
        let (g, dg) = (gb.guards.g[k], gb.guards.dg[k]);
        // Degenerate, or so close to zero that its clearance is below the probe.
        if g <= 0.0 && dg <= 0.0 || safe_step(g.max(0.0), dg, gb.curvature[k]) < probe {
            pending[k] = true;
            any_pending = true;
        }
    }
    let mut t = t0;
    loop {
        if any_pending && t >= t_probe {
            if let Some(&k) = active.iter().find(|&&k| pending[k] && gb.guards.g[k] < 0.0) {
                if start.g[k] > 0.0 {
                    // A genuine crossing soon after the start: locate it.
                    let root = polish(seg, k, t0, start.g[k], t, gb, evals);
                    return Some(Crossing { t: root, guard: k });
                }
                // Leave the mode where the guard's sign is no longer a matter of round-off.
                return Some(Crossing { t, guard: k });
            }
            pending = [false; crate::model::MAX_GUARDS];
            any_pending = false;
        }
        let g = &gb.guards;
        let mut safe = [f64::INFINITY; crate::model::MAX_GUARDS];
        let mut limit = if any_pending {
            t_probe - t
        } else {
            f64::INFINITY
        };
        let mut limiting = usize::MAX;
        // Newton candidate: the guard whose linear extrapolation reaches zero first.
        let mut newton = f64::INFINITY;
        let mut cand = usize::MAX;
        for &k in active {
            if pending[k] {
                continue;
            }
            safe[k] = safe_step(g.g[k], g.dg[k], gb.curvature[k]);
            if safe[k] < limit {
                limit = safe[k];
                limiting = k;
            }
            if g.dg[k] < 0.0 {
                let d = g.g[k] / -g.dg[k];
                if d < newton {
                    newton = d;
                    cand = k;
                }
            }
        }
        if t + limit >= t_end && !any_pending {
            return None;
        }
        if limit <= ulp(t) && limiting != usize::MAX {
            // Within rounding of a root (or a tangency): the mode ends here.
            return Some(Crossing {
                t: t + ulp(t),
                guard: limiting,
            });
        }
        if any_pending {
            cand = usize::MAX; // no Newton shortcuts until the degenerate start is decided
        }
        let mut step = limit;
        if cand != usize::MAX {
            let dn = (newton * (1.0 + NEWTON_OVERSHOOT)).min(t_end - t);
            let monotone = -g.dg[cand] > gb.curvature[cand] * dn;
            let others_clear = active.iter().all(|&j| j == cand || safe[j] >= dn);
            if dn > limit && monotone && others_clear {
                seg.guards(t + dn, next);
                *evals += 1;
                if next.guards.g[cand] < 0.0 {
                    let root = polish(seg, cand, t, g.g[cand], t + dn, next, evals);
                    return Some(Crossing {
                        t: root,
                        guard: cand,
                    });
                }
                // Monotone and positive at both ends: [t, t + dn] is clear for every guard.
                t += dn;
                std::mem::swap(&mut gb, &mut next);
                continue;
            }
        }
        step = step.min(t_end - t).max(0.0);
        if step == 0.0 {
            return None; // t_end reached while a degenerate start was pending
        }
        seg.guards(t + step, next);
        *evals += 1;
        // Round-off can put a guard a hair below zero at the end of a safe step.
        if let Some(&k) = active
            .iter()
            .find(|&&k| !pending[k] && next.guards.g[k] < 0.0)
        {
            let g_start = gb.guards.g[k];
            let root = polish(seg, k, t, g_start, t + step, next, evals);
            return Some(Crossing { t: root, guard: k });
        }
        t += step;
        std::mem::swap(&mut gb, &mut next);
    }
}

/// Root of guard `k` in `[a, b]` with `g(a) ≥ 0 > g(b)` and exactly one root: Newton's method
/// kept inside the bracket (bisection where a Newton step would leave it or stalls), to a few
/// ulps; returns the first point found with `g < 0`. `work` holds the guards at `b` on entry.
fn polish<const N: usize, S: ClosedSegment<N>>(
    seg: &S,
    k: usize,
    mut a: f64,
    ga: f64,
    mut b: f64,
    work: &mut GuardBounds,
    evals: &mut u64,
) -> f64 {
    // Start from the end with the smaller |g|.
    let (mut x, mut g, mut dg) = if ga < -work.guards.g[k] {
        seg.guards(a, work);
        *evals += 1;
        (a, work.guards.g[k], work.guards.dg[k])
    } else {
        (b, work.guards.g[k], work.guards.dg[k])
    };
    let mut dx_old = b - a;
    for _ in 0..100 {
        // Newton if it stays inside and halves the step; otherwise bisect.
        let newton = x - g / dg;
        let x_new = if newton > a && newton < b && (2.0 * g).abs() <= (dx_old * dg).abs() {
            newton
        } else {
            a + 0.5 * (b - a)
        };
        if !(x_new > a && x_new < b) {
            break; // the bracket is down to adjacent floats
        }
        dx_old = (x_new - x).abs();
        x = x_new;
        seg.guards(x, work);
        *evals += 1;
        g = work.guards.g[k];
        dg = work.guards.dg[k];
        if g < 0.0 {
            b = x;
        } else {
            a = x;
        }
        // Converged when the next Newton step is below two ulps: the root is within them.
        if (g / dg).abs() <= 2.0 * ulp(x) || dx_old <= 2.0 * ulp(x) {
            if g < 0.0 {
                return x;
            }
            // Step to the first float past the root.
            let mut s = x;
            for _ in 0..4 {
                s += ulp(s);
                if s >= b {
                    break;
                }
                seg.guards(s, work);
                *evals += 1;
                if work.guards.g[k] < 0.0 {
                    return s;
                }
            }
            break;
        }
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;

    /// g(t) = cos(ω t) − level, one guard; second derivative bounded by ω².
    struct Cosine {
        omega: f64,
        level: f64,
    }
    impl ClosedSegment<1> for Cosine {
        fn state(&self, t: f64, out: &mut [f64; 1]) {
            out[0] = (self.omega * t).cos();
        }
        fn guards(&self, t: f64, out: &mut GuardBounds) {
            out.guards.len = 0;
            let (s, c) = (self.omega * t).sin_cos();
            out.push(c - self.level, -self.omega * s, self.omega * self.omega);
        }
    }

    #[test]
    fn finds_a_transversal_root_to_an_ulp() {
        // cos(2t) = 0.5 first at t = π/6.
        let mut n = 0;
        let c = first_crossing(
            &Cosine {
                omega: 2.0,
                level: 0.5,
            },
            0.0,
            10.0,
            1e-9,
            &mut n,
        )
        .unwrap();
        assert!(
            (c.t - std::f64::consts::PI / 6.0).abs() < 4.0 * f64::EPSILON,
            "{}",
            c.t
        );
        assert!(n < 20, "{n} evaluations");
    }

    #[test]
    fn never_skips_a_graze() {
        // The guard −cos(t) + (1 − ε)... reaches below zero only within ±√(2ε) of t = π.
        for eps in [1e-6, 1e-9, 1e-12] {
            let mut n = 0;
            let seg = Cosine {
                omega: 1.0,
                level: -(1.0 - eps),
            };
            let c = first_crossing(&seg, 0.0, 4.0, 1e-9, &mut n).expect("graze found");
            let expected = std::f64::consts::PI - (2.0 * eps).sqrt();
            // The root is ill-conditioned (slope √(2ε)): allow round-off of 1e-15 in g.
            let tol = 1e-6 * (2.0 * eps).sqrt() + 1e-15 / (2.0 * eps).sqrt();
            assert!(
                (c.t - expected).abs() < tol,
                "ε = {eps}: {} vs {expected}",
                c.t
            );
        }
        // And a near miss (minimum just above zero) is not an event.
        let mut n = 0;
        assert!(first_crossing(
            &Cosine {
                omega: 1.0,
                level: -(1.0 + 1e-9)
            },
            0.0,
            4.0,
            1e-9,
            &mut n
        )
        .is_none());
    }
}
