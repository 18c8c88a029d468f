//! Guaranteed root isolation on closed-form segments.
//!
//! On a closed-form segment every guard `g(t)` comes with its first two derivatives `g'`, `g''`
//! and bounds `K ≥ |g''|`, `K3 ≥ |g'''|` over the rest of the segment (from the oscillator's
//! decaying envelopes), so that ahead of a point `t` the guard lies between two parabolas, and
//! above a cubic:
//!
//! ```text
//!   g + g'·δ − K·δ²/2  ≤  g(t + δ)  ≤  g + g'·δ + K·δ²/2,
//!   g + g'·δ + min(g'', 0)·δ²/2 − K3·δ³/6  ≤  g(t + δ).
//! ```
//!
//! Both lower bounds are concave in `δ` and non-negative at 0, so one of them being positive at
//! `d` clears the guard over all of `(t, t + d]`.
//!
//! * The first root of the lower parabola,
//!   `δ_lo = (g' + √(g'² + 2·K·g)) / K`, is a **safe step**: the guard cannot reach zero before
//!   it. Marching by the smallest `δ_lo` of all guards never skips a root — not even a graze
//!   whose excursion below zero is far shorter than any sampling grid.
//! * The first root of the upper parabola, `δ_hi = 2·g / (−g' + √(g'² − 2·K·g))` (when `g' < 0`
//!   and the root exists), is a **certain crossing**: the guard is `≤ 0` there. If the guard is
//!   monotone up to it and every other guard is clear beyond it, the first event of the segment
//!   is this guard's single root in `[t + δ_lo, t + δ_hi]`. Monotone means a positive least
//!   slope over the step: `−g' − K·d`, or `−(g' + g''·d + K3·d²/2)` (the upper bound of `g'`, a
//!   convex parabola in the step, largest at an end).
//! * Inside the bracket the next evaluation is at **Householder's third-order step**
//!   `−g·(6g'² − 3g·g'')/(6g'³ − 6g·g'·g'' + g²·g''')` (error `O(δ⁴)`, one division and no
//!   square root), taken where it lies in the bracket on a predicted branch rather than clamped
//!   to it, so that the next evaluation need not wait for the bracket's ends: from one side it
//!   stays ahead of the root, from the other it lands past it and brackets it. The **Taylor
//!   root** `δ_T` of `g + g'·δ + g''·δ²/2` (error `O(δ³)`) serves the stops below.
//! * The march **stops without evaluating again** once the root is certified within a few
//!   ulps of `t`: the bracket is that narrow (its width is `≈ K·g²/|g'|³`), or the Taylor root's
//!   error, at most the remainder `K3·δ_T³/6` over the least slope, is.
//! * Far from any root the upper parabola has no root; a Taylor (or Newton) step, slightly
//!   lengthened, is still taken where it is certified — the guard monotone over it and every
//!   other guard clear over it.
//! * Where neither is certified ahead, a **speculative step** goes further than the safe step
//!   — to just short of the earliest root the guards' Taylor polynomials predict, at most a few
//!   times the fastest time scale — and is **certified from its two ends**: with `g … g'''` at
//!   both ends and a bound `K8 ≥ |g⁽⁸⁾|` over the segment, the guard lies above its septic
//!   Hermite interpolant less `K8·s⁴(h − s)⁴/8!`, a polynomial whose Bernstein coefficients
//!   (all positive) prove it positive over the step ([`septic_positive`]); a guard negative at
//!   the end is a single bracketed root where `−g'` is proved positive the same way from
//!   `g' … g'''` and `K7` ([`quintic_positive`]). A step its ends do not certify is not taken
//!   (the safe step is, and later speculative steps are shorter): a graze costs an evaluation,
//!   never a missed event. The remainder vanishes at both ends, so a step may start at the
//!   root a guard has just crossed.
//!
//! A bracketed root is polished by safeguarded Taylor–Newton iteration with the same certified
//! stops: past the root (an evaluated point with `g < 0` within a Newton step of it) or ahead of
//! it (the certain crossing, or the Taylor root with its error bound, within a few ulps). The
//! event is placed just past the root.

use crate::event::Crossing;
use crate::model::{ClosedSegment, GuardBounds, HighBounds, MAX_LANES};

/// Lengthening of a Newton step taken far from a root, so that it lands past a convex root
/// instead of creeping.
const NEWTON_OVERSHOOT: f64 = 1e-3;

/// A speculative step aims at this fraction of the earliest predicted root (the step after it
/// is then a certain crossing).
const SHORT_OF_ROOT: f64 = 0.95;

/// The longest speculative step, in the guards' fastest time scale.
const REACH: f64 = 2.5;

/// A speculative step is tried where it is at least this many times the safe step.
const SPECULATE_BEYOND: f64 = 1.2;

/// Root location tolerance, in ulps of the time.
const ULPS: f64 = 4.0;

/// Guaranteed root-free step of one guard from a point where it is positive: the first root of
/// the lower parabola.
///
/// The formula also covers `K = 0` (the line's root `g/−g'`, bit for bit, or `+∞`); a guard
/// that is exactly zero and constant, or one the model reports as never crossing (`g = +∞`,
/// no rate, no curvature: `0·∞`), gives NaN, which no comparison takes for a step.
#[inline]
fn safe_step(g: f64, dg: f64, k: f64) -> f64 {
    let root = (dg * dg + 2.0 * k * g).sqrt();
    if dg > 0.0 {
        (dg + root) / k
    } else {
        2.0 * g / (root - dg)
    }
}

/// Certain crossing of one guard from a point where it is `g ≥ 0`: the first root of the
/// upper parabola, or `+∞` where it has none.
#[inline]
fn certain_step(g: f64, dg: f64, k: f64) -> f64 {
    if dg >= 0.0 {
        return f64::INFINITY;
    }
    let disc = dg * dg - 2.0 * k * g;
    if disc < 0.0 {
        return f64::INFINITY;
    }
    2.0 * g / (disc.sqrt() - dg)
}

/// Step to the root nearest to the point of the guard's second-order Taylor polynomial
/// `g + g'·δ + g''·δ²/2` (a Newton step corrected for curvature: the error is third order in
/// the distance), or the plain Newton step `−g/g'` where the polynomial has no real root.
#[inline]
fn taylor_step(g: f64, dg: f64, ddg: f64) -> f64 {
    let disc = dg * dg - 2.0 * g * ddg;
    if disc < 0.0 {
        return -g / dg;
    }
    let q = dg + disc.sqrt().copysign(dg);
    if q == 0.0 {
        -g / dg
    } else {
        -2.0 * g / q
    }
}

/// The first positive root of the guard's second-order Taylor polynomial
/// `g + g'·δ + g''·δ²/2` (past its turning point where it still rises), or `+∞`.
#[inline]
fn predicted_root(g: f64, dg: f64, ddg: f64) -> f64 {
    let disc = dg * dg - 2.0 * g * ddg;
    if disc.is_nan() || disc < 0.0 {
        return f64::INFINITY;
    }
    // Roots q/(g''/2) and g/q with q = −(g' + sign(g')·√disc)/2, without cancellation.
    let q = -0.5 * (dg + disc.sqrt().copysign(dg));
    let (r1, r2) = (2.0 * q / ddg, g / q);
    let positive = |r: f64| if r > 0.0 { r } else { f64::INFINITY };
    lesser(positive(r1), positive(r2))
}

/// The Taylor root `est` (of the second-order polynomial) refined by one Newton step on the
/// third-order one `g + g'·δ + g''·δ²/2 + g'''·δ³/6`, whose value there is just `g'''·est³/6`:
/// an aim with error `O(δ⁴)` for the next evaluation (the stops keep their own bounds).
#[inline]
fn aim(est: f64, dg: f64, ddg: f64, d3g: f64) -> f64 {
    let e2 = est * est;
    let slope = dg + ddg * est + 0.5 * d3g * e2;
    let refined = est - d3g * e2 * est / (6.0 * slope);
    if refined.is_finite() {
        refined
    } else {
        est
    }
}

/// Householder's third-order step from `g … g'''`: `−g·(6g'² − 3g·g'')/(6g'³ − 6g·g'·g'' +
/// g²·g''')`, error `O(δ⁴)` like [`aim`], with one division and no square root (a shorter
/// chain to the next evaluation).
#[inline]
fn householder(g: f64, dg: f64, ddg: f64, d3g: f64) -> f64 {
    let dg2 = dg * dg;
    let num = g * (6.0 * dg2 - 3.0 * g * ddg);
    let den = 6.0 * dg2 * dg - 6.0 * g * dg * ddg + g * g * d3g;
    -num / den
}

/// `x` clamped to `[lo, hi]` (`lo` where `x` is NaN): out of line, for the rare aim outside
/// its bracket.
#[cold]
#[inline(never)]
fn clamp_cold(x: f64, lo: f64, hi: f64) -> f64 {
    lesser(greater(x, lo), hi)
}

/// Whether guard `k` is certainly positive over `(t, t + d]`: one of its two lower bounds,
/// both concave in the step and non-negative at 0, is positive at `d` — the parabola
/// `g + g'·d − K·d²/2`, or the cubic `g + g'·d + min(g'', 0)·d²/2 − K3·d³/6`.
#[inline]
fn positive_over(gb: &GuardBounds, k: usize, d: f64) -> bool {
    let (g, dg) = (gb.g[k], gb.dg[k]);
    g + d * (dg - 0.5 * gb.curvature[k] * d) > 0.0
        || g + d * (dg + d * (0.5 * lesser(gb.ddg[k], 0.0) - gb.third[k] * d / 6.0)) > 0.0
}

/// Lower bound on `−g'` over `[t, t + d]` for a guard with `g' < 0` at `t` (positive: the
/// guard decreases strictly there, so it has at most one root): the better of the first-order
/// bound `−g' − K·d` and the second-order one `−(g' + g''·d + K3·d²/2)` (the upper bound of
/// `g'` is a convex parabola in the step, largest at an end).
#[inline]
fn least_slope(dg: f64, ddg: f64, k: f64, k3: f64, d: f64) -> f64 {
    let first = -dg - k * d;
    let second = -greater(dg + d * (ddg + 0.5 * k3 * d), dg);
    greater(first, second)
}

/// Bound on the distance from the Taylor root `est` to the guard's root: the remainder of the
/// second-order Taylor polynomial, `K3·|est|³/6` with `K3` the bound on `|g'''|`, over the
/// least slope; `+∞` where the slope is not bounded away from zero.
#[inline]
fn third_order_error(est: f64, third: f64, least_slope: f64) -> f64 {
    if least_slope > 0.0 {
        third * (est * est * est).abs() / (6.0 * least_slope)
    } else {
        f64::INFINITY
    }
}

/// The smaller of `a` and `b` (one instruction where `f64::min`'s NaN handling takes
/// several; the values here are never NaN where it matters).
#[inline(always)]
fn lesser(a: f64, b: f64) -> f64 {
    if a < b {
        a
    } else {
        b
    }
}

/// The larger of `a` and `b` (see [`lesser`]).
#[inline(always)]
fn greater(a: f64, b: f64) -> f64 {
    if a > b {
        a
    } else {
        b
    }
}

/// The remainders' constants `1/(6!·20)` and `1/(8!·70)` of [`quintic_positive`] and
/// [`septic_positive`], rounded up (products where a division would take the divider).
const REMAINDER_6: f64 = (1.0 / 14_400.0) * (1.0 + f64::EPSILON);
const REMAINDER_8: f64 = (1.0 / 2_822_400.0) * (1.0 + f64::EPSILON);

/// Whether a function `f` is certainly positive over `(0, h]` given `f, f', f''` at both
/// ends (`a` at 0, `b` at `h`) and `k ≥ |f⁽⁶⁾|` over the step.
///
/// `f` lies above its quintic Hermite interpolant `p` less the remainder
/// `k·s³·(h − s)³/6!`, and `s³·(h − s)³ = h⁶·B₃⁶(s/h)/C(6, 3)` is a single Bernstein
/// polynomial of degree 6. So `p − remainder`, written in that basis (`p`'s coefficients
/// `b_i = Σ_{j ≤ i} C(i, j)/C(5, j) · h^j·f^{(j)}(0)/j!` from the left, mirrored from the
/// right, raised one degree), differs from `p` in the middle coefficient alone, and it is
/// positive on `(0, h]` where its coefficients are — the first may be zero: a guard that
/// starts at the root it has just crossed. The remainder vanishes at both ends, so a step may
/// start or end close to zero.
#[inline]
fn quintic_positive(a: [f64; 3], b: [f64; 3], h: f64, k: f64) -> bool {
    let (d1, d2) = (h * (1.0 / 5.0), h * h * (1.0 / 20.0));
    let c = [
        a[0],
        a[0] + d1 * a[1],
        a[0] + 2.0 * d1 * a[1] + d2 * a[2],
        b[0] - 2.0 * d1 * b[1] + d2 * b[2],
        b[0] - d1 * b[1],
        b[0],
    ];
    let h3 = h * h * h;
    raised_positive(&c, k * (h3 * h3) * REMAINDER_6)
}

/// [`quintic_positive`] of degree 7: from `f, …, f'''` at both ends and `k ≥ |f⁽⁸⁾|`, with
/// the remainder `k·s⁴·(h − s)⁴/8! = k·h⁸·B₄⁸(s/h)/(8!·70)`.
#[inline]
fn septic_positive(a: [f64; 4], b: [f64; 4], h: f64, k: f64) -> bool {
    let (d1, d2, d3) = (
        h * (1.0 / 7.0),
        h * h * (1.0 / 42.0),
        h * h * h * (1.0 / 210.0),
    );
    let c = [
        a[0],
        a[0] + d1 * a[1],
        a[0] + 2.0 * d1 * a[1] + d2 * a[2],
        a[0] + 3.0 * d1 * a[1] + 3.0 * d2 * a[2] + d3 * a[3],
        b[0] - 3.0 * d1 * b[1] + 3.0 * d2 * b[2] - d3 * b[3],
        b[0] - 2.0 * d1 * b[1] + d2 * b[2],
        b[0] - d1 * b[1],
        b[0],
    ];
    let h4 = (h * h) * (h * h);
    raised_positive(&c, k * (h4 * h4) * REMAINDER_8)
}

/// Whether the Bernstein polynomial with coefficients `c` (degree `D − 1`), raised one degree
/// and less `remainder` times the middle basis polynomial, has positive coefficients — the
/// first one non-negative.
#[inline(always)]
fn raised_positive<const D: usize>(c: &[f64; D], remainder: f64) -> bool {
    // D·e_i = i·c_{i−1} + (D − i)·c_i for 0 < i < D; e_0 = c_0, e_D = c_{D−1}.
    let mut ok = c[0] >= 0.0 && c[D - 1] > 0.0;
    for i in 1..D {
        let e = i as f64 * c[i - 1] + (D - i) as f64 * c[i];
        let floor = if 2 * i == D {
            D as f64 * remainder
        } else {
            0.0
        };
        ok &= e > floor;
    }
    ok
}

/// What the guards at both ends of a speculative step `[t, t + h]` prove.
enum Certificate {
    /// Every guard positive over the step.
    Clear,
    /// Guard `k` crosses once in the step (negative at its end, decreasing over it) and every
    /// other guard is positive over it.
    Root(usize),
    /// Nothing: the step is not taken.
    Unproved,
}

/// The [`Certificate`] of the step `[t, t + h]` from the guards at its ends, `a` and `b`.
fn certify<const L: usize>(
    a: &GuardBounds,
    b: &GuardBounds,
    high: &HighBounds,
    h: f64,
) -> Certificate {
    let mut crossing = None;
    for k in 0..L {
        if b.g[k] < 0.0 {
            // Decreasing over the step: −g' positive, from −g', −g'', −g''' at both ends.
            let slope = quintic_positive(
                [-a.dg[k], -a.ddg[k], -a.d3g[k]],
                [-b.dg[k], -b.ddg[k], -b.d3g[k]],
                h,
                high.seventh[k],
            );
            if !slope || crossing.is_some() {
                return Certificate::Unproved;
            }
            crossing = Some(k);
        } else if !septic_positive(
            [a.g[k], a.dg[k], a.ddg[k], a.d3g[k]],
            [b.g[k], b.dg[k], b.ddg[k], b.d3g[k]],
            h,
            high.eighth[k],
        ) {
            return Certificate::Unproved;
        }
    }
    crossing.map_or(Certificate::Clear, Certificate::Root)
}

/// Smallest increment of `t` that changes it.
#[inline]
fn ulp(t: f64) -> f64 {
    f64::EPSILON * greater(t.abs(), f64::MIN_POSITIVE)
}

/// The first float after `t`.
#[inline]
fn next_up(t: f64) -> f64 {
    let n = t + 0.5 * ulp(t);
    if n > t {
        n
    } else {
        t + ulp(t)
    }
}

/// How a segment's start is decided (see [`first_certified_crossing`]).
#[derive(Clone, Copy, Debug)]
pub struct Start {
    /// The probe time over which degenerate starts are decided, s.
    pub probe: f64,
    /// Whether a guard crossing at the start may end the segment there (false where the
    /// previous segment already did so at this instant).
    pub may_end_at_start: bool,
}

impl Start {
    /// Degenerate starts decided over `probe`; a crossing at the start may end the segment.
    pub fn probe(probe: f64) -> Self {
        Start {
            probe,
            may_end_at_start: true,
        }
    }
}

/// The first guard crossing of `seg` in `(t0, t_end]`, or `None`. `evals` counts guard
/// evaluations; `work` holds the guards as the march advances (a workspace kept across
/// segments).
///
/// A guard that starts at zero without a positive rate, or whose guaranteed clearance is below
/// `probe`, is a degenerate start — typically a
/// contact that has just broken away with its holding force exactly at the bound, whose sliding
/// velocity grows from zero with zero acceleration, or a start at rest under a drive that is
/// exactly zero. Its sign is then decided by round-off or by higher derivatives; it is left out
/// of the march over the first `probe` seconds (far below any physical time scale) and must be
/// positive at `t0 + probe`, or the mode is left there, where the direction is clear. A guard
/// that is not positive and whose rate stays negative over the whole probe (`g' + K·probe < 0`)
/// is no such case: it is crossing at `t0` itself (two contacts' velocities reaching zero at
/// the same instant), and the mode ends at `t0`.
pub fn first_certified_crossing<const N: usize, S: ClosedSegment<N>>(
    seg: &S,
    t0: f64,
    t_end: f64,
    start: Start,
    work: &mut [GuardBounds; 2],
    evals: &mut u64,
) -> Option<Crossing> {
    // One monomorphised search per number of lanes, so that every loop over them is
    // straight-line code on values the compiler keeps at hand.
    let ids = seg.guard_ids();
    let lane = match ids.len() {
        0 => return None,
        1 => lanes::<1, N, S>(seg, t0, t_end, start, work, evals),
        2 => lanes::<2, N, S>(seg, t0, t_end, start, work, evals),
        3 => lanes::<3, N, S>(seg, t0, t_end, start, work, evals),
        4 => lanes::<4, N, S>(seg, t0, t_end, start, work, evals),
        5 => lanes::<5, N, S>(seg, t0, t_end, start, work, evals),
        _ => lanes::<MAX_LANES, N, S>(seg, t0, t_end, start, work, evals),
    };
    lane.map(|c| Crossing {
        t: c.t,
        guard: ids[c.guard],
    })
}

/// [`first_certified_crossing`] over `L` lanes; the crossing's `guard` is its lane.
fn lanes<const L: usize, const N: usize, S: ClosedSegment<N>>(
    seg: &S,
    t0: f64,
    t_end: f64,
    start: Start,
    work: &mut [GuardBounds; 2],
    evals: &mut u64,
) -> Option<Crossing> {
    let probe = start.probe;
    // Two buffers, swapped by reference as the march advances.
    let [mut gb, mut next] = work.each_mut();
    seg.guards(t0, gb);
    *evals += 1;
    let mut pending = [false; L];
    let mut any_pending = false;
    for k in 0..L {
        let (g, dg) = (gb.g[k], gb.dg[k]);
        // Degenerate, or so close to zero that its clearance is below the probe (its safe
        // step is shorter than the probe: the lower parabola is negative there). Tested
        // without short-circuits: the values are at hand, the jumps would not be.
        let clearance = greater(g, 0.0) + probe * (dg - 0.5 * gb.curvature[k] * probe);
        let degenerate = (g <= 0.0) & (dg <= 0.0) | (clearance < 0.0);
        pending[k] = degenerate;
        any_pending |= degenerate;
    }
    let mut t = t0;
    if any_pending {
        // Not positive and certainly falling over the whole probe (its rate stays below
        // g' + K·probe < 0): not a degenerate start but a guard crossing at the start itself —
        // another contact's velocity reaching zero at the same instant as the event that began
        // the segment. The mode ends here, with no probe over which the state would drift in
        // the wrong mode. Once per instant: a segment that begins where the last one ended at
        // its own start takes the probe, so that a transition that leaves the mode as it was
        // cannot loop.
        if start.may_end_at_start {
            let falling = |k: usize| gb.g[k] <= 0.0 && gb.dg[k] + gb.curvature[k] * probe < 0.0;
            if let Some(guard) = (0..L).find(|&k| falling(k)) {
                return Some(Crossing { t: t0, guard });
            }
        }
        // Safe steps over the other guards up to t0 + probe, then decide the pending ones.
        let g_start = gb.g;
        let t_probe = t0 + probe;
        while t < t_probe {
            let (limit, _) = smallest_safe_step::<L>(gb, &pending);
            let step = lesser(lesser(limit, t_probe - t), t_end - t);
            if step <= 0.0 {
                return None; // t_end reached while a degenerate start was pending
            }
            seg.guards(t + step, next);
            *evals += 1;
            if let Some(k) = (0..L).find(|&k| !pending[k] && next.g[k] < 0.0) {
                let root = polish(seg, k, t, gb.g[k], t + step, next, evals);
                return Some(Crossing { t: root, guard: k });
            }
            t += step;
            std::mem::swap(&mut gb, &mut next);
        }
        if let Some(k) = (0..L).find(|&k| pending[k] && gb.g[k] < 0.0) {
            if g_start[k] > 0.0 {
                // A genuine crossing soon after the start: locate it.
                let root = polish(seg, k, t0, g_start[k], t, gb, evals);
                return Some(Crossing { t: root, guard: k });
            }
            // Leave the mode where the guard's sign is no longer a matter of round-off.
            return Some(Crossing { t, guard: k });
        }
    }
    march::<L, N, S>(seg, t, t_end, gb, next, evals)
}

/// The smallest safe step of the lanes not marked `skip`, and its lane.
#[inline]
fn smallest_safe_step<const L: usize>(gb: &GuardBounds, skip: &[bool; L]) -> (f64, usize) {
    let (mut limit, mut limiting) = (f64::INFINITY, usize::MAX);
    for k in 0..L {
        let s = safe_step(gb.g[k], gb.dg[k], gb.curvature[k]);
        if !skip[k] && s < limit {
            limit = s;
            limiting = k;
        }
    }
    (limit, limiting)
}

/// The march from `t`, where every guard is positive (`gb` holds them), to the first crossing
/// of the `L` lanes.
fn march<'a, const L: usize, const N: usize, S: ClosedSegment<N>>(
    seg: &S,
    mut t: f64,
    t_end: f64,
    mut gb: &'a mut GuardBounds,
    mut next: &'a mut GuardBounds,
    evals: &mut u64,
) -> Option<Crossing> {
    // The high bounds, asked for at the first speculative step, and the longest such step: a
    // few times the fastest time scale they show (`K7/K8` ≈ 1/rate), shortened after a step
    // that its two ends do not certify.
    let mut high = HighBounds::default();
    let mut reach = f64::NAN;
    loop {
        // Newton candidate: the guard whose linear extrapolation reaches zero first.
        let mut newton = f64::INFINITY;
        let mut cand = usize::MAX;
        for k in 0..L {
            if gb.dg[k] < 0.0 {
                let d = gb.g[k] / -gb.dg[k];
                if d < newton {
                    newton = d;
                    cand = k;
                }
            }
        }
        if cand != usize::MAX {
            let (gc, dgc, ddgc, kc) = (gb.g[cand], gb.dg[cand], gb.ddg[cand], gb.curvature[cand]);
            // Every other guard positive over [t, t + d].
            let others_clear = |d: f64| (0..L).all(|j| j == cand || positive_over(gb, j, d));
            let (hi, lo) = (certain_step(gc, dgc, kc), safe_step(gc, dgc, kc));
            let k3 = gb.third[cand];
            let est = taylor_step(gc, dgc, ddgc);
            // Exactly one root of this guard in [t + lo, t + hi], and no other event: aim at
            // the curvature-corrected Newton estimate inside, or stop where the root is known
            // to a few ulps. Far from the root (no certain crossing): a curvature-corrected
            // Newton step where it is certified.
            let slope = least_slope(dgc, ddgc, kc, k3, hi);
            let step = if t + hi <= t_end && slope > 0.0 && others_clear(hi) {
                let tol = ULPS * ulp(t);
                if hi - lo <= tol {
                    return Some(Crossing {
                        t: next_up(t + hi),
                        guard: cand,
                    });
                }
                // The Taylor root is within K3·δ³/6 / (least slope) of the root.
                let err = third_order_error(est, k3, slope);
                if err <= tol && est >= lo && est <= hi {
                    return Some(Crossing {
                        t: next_up(t + lesser(est + err, hi)),
                        guard: cand,
                    });
                }
                // Inside the bracket as a rule: a branch (predicted) rather than a clamp, so
                // that the next evaluation need not wait for the bracket's ends.
                let aimed = householder(gc, dgc, ddgc, gb.d3g[cand]);
                Some(if aimed >= lo && aimed <= hi {
                    aimed
                } else {
                    clamp_cold(aimed, lo, hi)
                })
            } else {
                let far = if est > 0.0 { est } else { newton } * (1.0 + NEWTON_OVERSHOOT);
                let step = lesser(far, t_end - t);
                (least_slope(dgc, ddgc, kc, k3, step) > 0.0 && step > lo && others_clear(step))
                    .then_some(step)
            };
            if let Some(step) = step {
                // Over [t, t + step] the candidate is monotone and every other guard clear.
                seg.guards(t + step, next);
                *evals += 1;
                if next.g[cand] < 0.0 {
                    let root = polish(seg, cand, t, gc, t + step, next, evals);
                    return Some(Crossing {
                        t: root,
                        guard: cand,
                    });
                }
                // Positive at both ends: [t, t + step] is clear for every guard.
                t += step;
                std::mem::swap(&mut gb, &mut next);
                continue;
            }
        }
        // A safe step: the smallest of all guards' parabolic ones.
        let (limit, limiting) = smallest_safe_step::<L>(gb, &[false; L]);
        if t + limit >= t_end {
            return None;
        }
        // Longer than that where the guards at both ends certify it: up to the earliest root
        // the guards' Taylor polynomials predict, short of it (the next step is then a certain
        // crossing), or the reach.
        if reach.is_nan() {
            seg.high_bounds(&mut high);
            reach = REACH
                * (0..L)
                    .map(|k| high.seventh[k] / high.eighth[k])
                    .fold(f64::INFINITY, lesser);
        }
        let mut target = lesser(reach, t_end - t);
        for k in 0..L {
            let est = predicted_root(gb.g[k], gb.dg[k], gb.ddg[k]);
            target = lesser(target, SHORT_OF_ROOT * est);
        }
        if target > SPECULATE_BEYOND * limit {
            seg.guards(t + target, next);
            *evals += 1;
            match certify::<L>(gb, next, &high, target) {
                Certificate::Clear => {
                    if t + target >= t_end {
                        return None;
                    }
                    t += target;
                    std::mem::swap(&mut gb, &mut next);
                    continue;
                }
                Certificate::Root(k) => {
                    let root = polish(seg, k, t, gb.g[k], t + target, next, evals);
                    return Some(Crossing { t: root, guard: k });
                }
                Certificate::Unproved => reach = 0.25 * target,
            }
        }
        if limit <= ulp(t) {
            // Within rounding of a root (or a tangency): the mode ends here.
            return Some(Crossing {
                t: t + ulp(t),
                guard: limiting,
            });
        }
        seg.guards(t + limit, next);
        *evals += 1;
        // Round-off can put a guard a hair below zero at the end of a safe step.
        if let Some(k) = (0..L).find(|&k| next.g[k] < 0.0) {
            let root = polish(seg, k, t, gb.g[k], t + limit, next, evals);
            return Some(Crossing { t: root, guard: k });
        }
        t += limit;
        std::mem::swap(&mut gb, &mut next);
    }
}

/// Root of guard `k` in `[a, b]` with `g(a) ≥ 0 > g(b)` and exactly one root: Newton's method
/// kept inside the bracket (bisection where a Newton step would leave it or stalls), until the
/// root is certified within a few ulps (see the module doc). Returns a point past the root, at
/// most a few ulps from it. `work` holds the guards at `b` on entry.
fn polish<const N: usize, S: ClosedSegment<N>>(
    seg: &S,
    k: usize,
    mut a: f64,
    ga: f64,
    mut b: f64,
    work: &mut GuardBounds,
    evals: &mut u64,
) -> f64 {
    // Start from the end with the smaller |g| (decided before `work` moves to `a`).
    let from_a = ga < -work.g[k];
    if from_a {
        seg.guards(a, work);
        *evals += 1;
    }
    let mut x = if from_a { a } else { b };
    let mut dx_old = b - a;
    for _ in 0..100 {
        let (g, dg, ddg, kk) = (work.g[k], work.dg[k], work.ddg[k], work.curvature[k]);
        let tol = ULPS * ulp(x);
        let est = taylor_step(g, dg, ddg);
        // The root is within `err` of the Taylor root, the slope bounded away from zero over
        // the bracket.
        let err = third_order_error(est, work.third[k], dg.abs() - kk * (b - a));
        if g < 0.0 {
            // Past the root; done when the root is within a few ulps behind.
            if (g / dg).abs() <= tol {
                return x;
            }
            if err <= tol && x + est > a {
                return next_up(x + est + err).min(x);
            }
        } else {
            // Ahead of the root; done when its certain crossing is within a few ulps.
            let hi = certain_step(g, dg, kk);
            if hi - safe_step(g, dg, kk) <= tol && x + hi < b {
                return next_up(x + hi).min(b);
            }
            if err <= tol && x + est + err < b {
                return next_up(x + est + err);
            }
        }
        if b - a <= tol {
            return b;
        }
        // Newton (curvature-corrected) if it stays inside and halves the step; otherwise bisect.
        let newton = x + aim(est, dg, ddg, work.d3g[k]);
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
        if work.g[k] < 0.0 {
            b = x;
        } else {
            a = x;
        }
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;

    /// g(t) = cos(ω t) − level, one guard; second derivative bounded by ω².
    #[derive(Default)]
    struct Cosine {
        omega: f64,
        level: f64,
    }
    impl ClosedSegment<1> for Cosine {
        fn state(&self, t: f64, out: &mut [f64; 1]) {
            out[0] = (self.omega * t).cos();
        }
        fn guard_ids(&self) -> &[usize] {
            &[0]
        }
        fn high_bounds(&self, out: &mut HighBounds) {
            out.seventh[0] = self.omega.powi(7);
            out.eighth[0] = self.omega.powi(8);
        }
        fn guards(&self, t: f64, out: &mut GuardBounds) {
            let (s, c) = (self.omega * t).sin_cos();
            let w2 = self.omega * self.omega;
            out.set(
                0,
                c - self.level,
                -self.omega * s,
                -w2 * c,
                w2,
                w2 * self.omega,
            );
        }
    }

    /// Up to three guards `c + b·t + A·cos(ω1·t + φ) + B·cos(ω2·t + ψ)`: two tones and a drift,
    /// the shape of every guard of the linear robot models, with exact derivative bounds.
    #[derive(Default)]
    struct TwoTone {
        guards: Vec<[f64; 6]>, // c, b, A, φ, B, ψ
        omega: [f64; 2],
    }

    impl TwoTone {
        /// Guard `k` and its first three derivatives at `t`.
        fn derivatives(&self, k: usize, t: f64) -> [f64; 4] {
            let [c, b, a, phi, bb, psi] = self.guards[k];
            let [w1, w2] = self.omega;
            let (s1, c1) = (w1 * t + phi).sin_cos();
            let (s2, c2) = (w2 * t + psi).sin_cos();
            [
                c + b * t + a * c1 + bb * c2,
                b - a * w1 * s1 - bb * w2 * s2,
                -a * w1 * w1 * c1 - bb * w2 * w2 * c2,
                a * w1.powi(3) * s1 + bb * w2.powi(3) * s2,
            ]
        }
    }

    impl ClosedSegment<1> for TwoTone {
        fn state(&self, t: f64, out: &mut [f64; 1]) {
            out[0] = t;
        }
        fn guard_ids(&self) -> &[usize] {
            &[0, 1, 2][..self.guards.len()]
        }
        fn high_bounds(&self, out: &mut HighBounds) {
            let [w1, w2] = self.omega;
            for (k, guard) in self.guards.iter().enumerate() {
                let (a, b) = (guard[2].abs(), guard[4].abs());
                out.seventh[k] = a * w1.powi(7) + b * w2.powi(7);
                out.eighth[k] = a * w1.powi(8) + b * w2.powi(8);
            }
        }
        fn guards(&self, t: f64, out: &mut GuardBounds) {
            let [w1, w2] = self.omega;
            for k in 0..self.guards.len() {
                let [g, dg, ddg, d3g] = self.derivatives(k, t);
                let (a, b) = (self.guards[k][2].abs(), self.guards[k][4].abs());
                let (k2, k3) = (a * w1 * w1 + b * w2 * w2, a * w1.powi(3) + b * w2.powi(3));
                out.set(k, g, dg, ddg, k2, k3);
                out.set_d3(k, d3g);
            }
        }
    }

    /// The first root of any guard by brute force: a grid far finer than the fastest tone,
    /// a sign change of `g` or a minimum below zero (a sign change of `g'` from − to +, located
    /// by bisection) in a cell, then bisection to machine precision.
    fn first_root_by_grid(seg: &TwoTone, t_end: f64) -> Option<(f64, usize)> {
        let cells = 400_000;
        let h = t_end / cells as f64;
        let bisect = |mut a: f64, mut b: f64, f: &dyn Fn(f64) -> f64| {
            for _ in 0..200 {
                let m = 0.5 * (a + b);
                if m <= a || m >= b {
                    break;
                }
                if f(m) < 0.0 {
                    b = m;
                } else {
                    a = m;
                }
            }
            b
        };
        let mut best: Option<(f64, usize)> = None;
        for k in 0..seg.guards.len() {
            let g = |t: f64| seg.derivatives(k, t)[0];
            let dg = |t: f64| seg.derivatives(k, t)[1];
            for i in 0..cells {
                let (a, b) = (i as f64 * h, (i + 1) as f64 * h);
                let root = if g(b) < 0.0 {
                    Some(bisect(a, b, &g))
                } else if dg(a) < 0.0 && dg(b) > 0.0 {
                    // The minimum inside: where g' = 0 (g' increasing there).
                    let m = bisect(a, b, &|t| -dg(t));
                    (g(m) < 0.0).then(|| bisect(a, m, &g))
                } else {
                    None
                };
                if let Some(r) = root {
                    if best.is_none_or(|(t, _)| r < t) {
                        best = Some((r, k));
                    }
                    break;
                }
            }
        }
        best
    }

    #[test]
    fn random_two_tone_guards_agree_with_a_fine_grid() {
        // Random guards, some tuned to graze zero within 1e-9 of their minimum (found on a
        // grid), others crossing transversally; the root isolation must report the same first
        // event as the brute-force search.
        let mut rng = crate::test_rng::XorShift::new(0x2545_f491_4f6c_dd1d);
        let mut uniform = || rng.unit();
        let t_end = 1.0;
        let (mut grazes, mut events) = (0, 0);
        for case in 0..60 {
            let omega = [5.0 + 40.0 * uniform(), 60.0 + 100.0 * uniform()];
            let mut seg = TwoTone {
                guards: Vec::new(),
                omega,
            };
            for _ in 0..1 + case % 3 {
                let (a, b) = (0.2 + uniform(), 0.5 * uniform());
                let guard = [
                    0.0,
                    0.4 * (uniform() - 0.5),
                    a,
                    std::f64::consts::TAU * uniform(),
                    b,
                    std::f64::consts::TAU * uniform(),
                ];
                seg.guards.push(guard);
            }
            // Level each guard so that it starts positive; on every third case put the first
            // guard's minimum over the run a hair below (or above) zero.
            for k in 0..seg.guards.len() {
                // The minimum over the run: the best of a grid, refined where g' = 0.
                let n = 20_000;
                let at = |i: usize| t_end * i as f64 / n as f64;
                let i = (0..=n)
                    .min_by(|&i, &j| {
                        let (a, b) = (seg.derivatives(k, at(i))[0], seg.derivatives(k, at(j))[0]);
                        a.total_cmp(&b)
                    })
                    .unwrap();
                let (mut a, mut b) = (at(i.saturating_sub(1)), at((i + 1).min(n)));
                for _ in 0..100 {
                    let m = 0.5 * (a + b);
                    if seg.derivatives(k, m)[1] < 0.0 {
                        a = m;
                    } else {
                        b = m;
                    }
                }
                let min = seg.derivatives(k, a)[0].min(seg.derivatives(k, at(i))[0]);
                let start = seg.derivatives(k, 0.0)[0];
                seg.guards[k][0] = if k == 0 && case % 3 == 0 {
                    let sign = if case % 2 == 0 { 1.0 } else { -1.0 };
                    -min + sign * 1e-9
                } else {
                    -start + 0.05 + 0.5 * uniform() * (start - min)
                };
            }
            let expected = first_root_by_grid(&seg, t_end);
            let mut n = 0;
            let found = first_certified_crossing(
                &seg,
                0.0,
                t_end,
                Start::probe(1e-9),
                &mut Default::default(),
                &mut n,
            );
            match (expected, found) {
                (None, None) => {}
                (Some((t, k)), Some(c)) => {
                    events += 1;
                    if case % 3 == 0 && k == 0 {
                        grazes += 1;
                    }
                    assert_eq!(c.guard, k, "case {case}: guard");
                    // A graze 1e-9 below zero has its roots ≈ √(2ε/g'') from the minimum, where
                    // the slope is only √(2ε·g''): round-off in g moves them by ~1e-13.
                    let tol = if case % 3 == 0 { 1e-10 } else { 1e-12 };
                    assert!((c.t - t).abs() < tol, "case {case}: {} against {t}", c.t);
                }
                (e, f) => panic!("case {case}: grid {e:?}, root isolation {f:?}"),
            }
        }
        assert!(
            events > 30 && grazes > 5,
            "{events} events, {grazes} grazes"
        );
    }

    #[test]
    fn two_point_certificates_are_sound_and_not_vacuous() {
        // Random two-tone functions on random steps: wherever the septic certificate says
        // "positive over (0, h]" the function is positive on a fine grid, and wherever the
        // quintic one says "decreasing", its rate is negative there. Both must pass often where
        // the margin allows, or the speculative step would never be taken.
        let mut rng = crate::test_rng::XorShift::new(0x9e37_79b9_7f4a_7c15);
        let (mut positive, mut decreasing, mut clear_cases) = (0, 0, 0);
        for case in 0..400 {
            let omega = [5.0 + 40.0 * rng.unit(), 60.0 + 100.0 * rng.unit()];
            let guard = [
                0.0,
                0.4 * (rng.unit() - 0.5),
                0.2 + rng.unit(),
                std::f64::consts::TAU * rng.unit(),
                0.5 * rng.unit(),
                std::f64::consts::TAU * rng.unit(),
            ];
            let mut seg = TwoTone {
                guards: vec![guard],
                omega,
            };
            // Level it so that it starts anywhere from zero to well above.
            let start = seg.derivatives(0, 0.0)[0];
            seg.guards[0][0] = -start + if case % 4 == 0 { 0.0 } else { rng.unit() };
            let mut high = HighBounds::default();
            seg.high_bounds(&mut high);
            let h = (0.02 + 0.3 * rng.unit()) * 2.0 / omega[1];
            let a = seg.derivatives(0, 0.0);
            let b = seg.derivatives(0, h);
            let grid = (1..=2000).map(|i| seg.derivatives(0, h * i as f64 / 2000.0));
            let (min_g, max_dg) = grid.fold((f64::INFINITY, f64::NEG_INFINITY), |(m, d), x| {
                (m.min(x[0]), d.max(x[1]))
            });
            if min_g > 0.05 && a[0] > 0.05 {
                clear_cases += 1;
            }
            if septic_positive(a, b, h, high.eighth[0]) {
                positive += 1;
                assert!(min_g > 0.0, "case {case}: certified positive, min {min_g}");
            }
            let neg = |x: [f64; 4]| [-x[1], -x[2], -x[3]];
            if quintic_positive(neg(a), neg(b), h, high.seventh[0]) {
                decreasing += 1;
                assert!(
                    max_dg < 0.0,
                    "case {case}: certified decreasing, max rate {max_dg}"
                );
            }
        }
        assert!(
            positive > clear_cases / 2 && decreasing > 20,
            "{positive} positive of {clear_cases} clear cases, {decreasing} decreasing"
        );
    }

    #[test]
    fn a_guard_starting_at_its_root_is_certified_clear_after_it() {
        // g(s) = sin(s) on (0, 1]: zero at the start, positive after; the remainder of the
        // interpolant vanishes at the ends, so the certificate holds.
        let (a, b) = ([0.0, 1.0, 0.0, -1.0], {
            let (s, c) = 1.0f64.sin_cos();
            [s, c, -s, -c]
        });
        assert!(septic_positive(a, b, 1.0, 1.0));
        // And not where it dips below zero inside: −sin on (0, 1].
        let neg = |x: [f64; 4]| x.map(|v| -v);
        assert!(!septic_positive(neg(a), neg(b), 1.0, 1.0));
    }

    #[test]
    fn polish_starts_from_the_end_nearer_the_root() {
        // cos t = 0.5 at π/3, bracketed by [1.04, 3.0]: g(1.04) ≈ 0.006 against g(3) ≈ −1.49,
        // so Newton starts from the left end and converges in a few evaluations.
        let seg = Cosine {
            omega: 1.0,
            level: 0.5,
        };
        let (a, b) = (1.04f64, 3.0);
        let mut work = GuardBounds::default();
        seg.guards(b, &mut work);
        let ga = a.cos() - 0.5;
        let mut n = 0;
        let root = polish(&seg, 0, a, ga, b, &mut work, &mut n);
        let exact = std::f64::consts::FRAC_PI_3;
        assert!(
            root >= exact && root - exact <= 8.0 * f64::EPSILON,
            "{root} vs {exact}"
        );
        assert!(n <= 4, "{n} evaluations");
    }

    #[test]
    fn finds_a_transversal_root_to_an_ulp() {
        // cos(2t) = 0.5 first at t = π/6.
        let mut n = 0;
        let c = first_certified_crossing(
            &Cosine {
                omega: 2.0,
                level: 0.5,
            },
            0.0,
            10.0,
            Start::probe(1e-9),
            &mut Default::default(),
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
            let c = first_certified_crossing(
                &seg,
                0.0,
                4.0,
                Start::probe(1e-9),
                &mut Default::default(),
                &mut n,
            )
            .expect("graze found");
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
        assert!(first_certified_crossing(
            &Cosine {
                omega: 1.0,
                level: -(1.0 + 1e-9)
            },
            0.0,
            4.0,
            Start::probe(1e-9),
            &mut Default::default(),
            &mut n
        )
        .is_none());
    }
}
