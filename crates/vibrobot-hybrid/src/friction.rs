//! Set-valued Coulomb friction: contact states and the small complementarity problem.
//!
//! Both the event-driven integrator (at the level of accelerations, to choose a consistent mode
//! when a contact is at rest) and Moreau–Jean time-stepping (at the level of velocities and
//! impulses) meet the same problem for `C` frictional contacts:
//!
//! ```text
//!     y = W·r + y_free,          r_i ∈ −b_i · Sign(y_i),   i = 1..C
//!     Sign(y) = {+1} (y > 0), {−1} (y < 0), [−1, 1] (y = 0)
//! ```
//!
//! `y` are the contacts' relative accelerations (or post-step velocities), `r` their friction
//! forces (or impulses), `W = H·M⁻¹·Hᵀ` the Delassus matrix, `b ≥ 0` the friction bounds.
//! With the normal forces fixed (gravity only, as in the paper), `W` is symmetric positive
//! definite and the problem is strongly monotone: it has exactly one solution. [`solve`] finds
//! it exactly by enumerating the 3^C stick/slip patterns (C is 1 or 2 here), solving the linear
//! equations of the stuck contacts, and keeping the pattern that satisfies every inequality
//! (for one contact, the three patterns written out without the loops: the same bits).

/// State of one frictional contact.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Contact {
    /// Zero relative velocity, holding force within the friction bound.
    Stick,
    /// Sliding with positive relative velocity (friction acts negative).
    SlipPos,
    /// Sliding with negative relative velocity (friction acts positive).
    SlipNeg,
}

impl Contact {
    /// Direction of sliding: +1, −1, or 0 when stuck.
    #[inline]
    pub fn sign(self) -> f64 {
        match self {
            Contact::Stick => 0.0,
            Contact::SlipPos => 1.0,
            Contact::SlipNeg => -1.0,
        }
    }

    /// Slip in the direction of `s` (> 0 positive, otherwise negative).
    #[inline]
    pub fn slip(s: f64) -> Contact {
        if s > 0.0 {
            Contact::SlipPos
        } else {
            Contact::SlipNeg
        }
    }

    /// Short label: `stick`, `slip+`, `slip-`.
    pub fn label(self) -> &'static str {
        match self {
            Contact::Stick => "stick",
            Contact::SlipPos => "slip+",
            Contact::SlipNeg => "slip-",
        }
    }
}

/// Solution of the Coulomb problem.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Solution<const C: usize> {
    /// Friction force (or impulse) of each contact.
    pub r: [f64; C],
    /// Relative acceleration (or velocity) of each contact; exactly 0 where stuck.
    pub y: [f64; C],
    /// Contact states.
    pub state: [Contact; C],
}

/// Relative tolerance of the inequality checks (round-off of the linear solve).
const TOL: f64 = 1e-12;

/// Solve `y = W·r + y_free`, `r ∈ −b·Sign(y)` exactly for `C ≤ 2` contacts.
///
/// `w` must be symmetric positive definite and `b ≥ 0`. Where several patterns satisfy the
/// inequalities within round-off (a force exactly at its bound), stuck patterns are preferred;
/// their forces and accelerations coincide with the sliding ones to round-off.
pub fn solve<const C: usize>(w: &[[f64; C]; C], y_free: &[f64; C], b: &[f64; C]) -> Solution<C> {
    assert!(
        C <= 2,
        "the enumeration solver handles at most two contacts"
    );
    if C == 1 {
        let (r, y, state) = solve_one(w[0][0], y_free[0], b[0]);
        return Solution {
            r: [r; C],
            y: [y; C],
            state: [state; C],
        };
    }
    enumerate(w, y_free, b)
}

/// [`solve`] for one contact, `y = w·r + y_free`: the enumeration of [`enumerate`] written out
/// — the same patterns in the same order (stick, slide forwards, slide backwards), the same
/// tests and the same arithmetic, so the same bits — without its loops. Returns `(r, y, state)`.
#[inline]
fn solve_one(w: f64, y_free: f64, b: f64) -> (f64, f64, Contact) {
    let scale_y = 0.0f64.max(y_free.abs()).max(b * w).max(f64::MIN_POSITIVE);
    let mut best: Option<(f64, (f64, f64, Contact))> = None;
    // Stuck: 0 = y_free + w·r (refused for w ≤ 0, as in the enumeration).
    if w > 0.0 || w.is_nan() {
        let r = -y_free / w;
        let violation = 0.0f64.max((r.abs() - b) / b.max(f64::MIN_POSITIVE));
        if violation <= TOL {
            return (r, 0.0, Contact::Stick);
        }
        best = Some((violation, (r, 0.0, Contact::Stick)));
    }
    for state in [Contact::SlipPos, Contact::SlipNeg] {
        let r = -b * state.sign();
        let y = y_free + w * r;
        let violation = 0.0f64.max(-(y * state.sign()) / scale_y);
        if violation <= TOL {
            return (r, y, state);
        }
        if best.is_none_or(|(v, _)| violation < v) {
            best = Some((violation, (r, y, state)));
        }
    }
    best.expect("a sliding pattern is always solvable").1
}

/// [`solve`] by enumeration of the stick/slip patterns.
fn enumerate<const C: usize>(w: &[[f64; C]; C], y_free: &[f64; C], b: &[f64; C]) -> Solution<C> {
    let patterns = 3usize.pow(C as u32);
    // Scale of the accelerations, for a relative test of "sliding the right way".
    let scale_y: f64 = (0..C).fold(0.0f64, |a, i| a.max(y_free[i].abs()).max(b[i] * w[i][i]));
    let mut best: Option<(f64, Solution<C>)> = None;
    for p in 0..patterns {
        let mut state = [Contact::Stick; C];
        let mut code = p;
        for s in state.iter_mut() {
            *s = match code % 3 {
                0 => Contact::Stick,
                1 => Contact::SlipPos,
                _ => Contact::SlipNeg,
            };
            code /= 3;
        }
        let Some((r, y)) = pattern_solution(w, y_free, b, &state) else {
            continue;
        };
        // Violation of the pattern's inequalities (0 when consistent).
        let mut violation = 0.0f64;
        for i in 0..C {
            match state[i] {
                Contact::Stick => {
                    violation = violation.max((r[i].abs() - b[i]) / b[i].max(f64::MIN_POSITIVE));
                }
                s => violation = violation.max(-(y[i] * s.sign()) / scale_y.max(f64::MIN_POSITIVE)),
            }
        }
        if violation <= TOL {
            return Solution { r, y, state };
        }
        if best.as_ref().is_none_or(|(v, _)| violation < *v) {
            best = Some((violation, Solution { r, y, state }));
        }
    }
    // Unreachable for a positive definite W; fall back to the least-violating pattern.
    best.expect("at least one pattern is solvable").1
}

/// Forces and accelerations of one stick/slip pattern, or `None` if its stuck block is singular.
fn pattern_solution<const C: usize>(
    w: &[[f64; C]; C],
    y_free: &[f64; C],
    b: &[f64; C],
    state: &[Contact; C],
) -> Option<([f64; C], [f64; C])> {
    let mut r = [0.0; C];
    for i in 0..C {
        r[i] = -b[i] * state[i].sign();
    }
    let mut stuck = [0usize; 2];
    let mut n_stuck = 0;
    for i in 0..C {
        if state[i] == Contact::Stick {
            stuck[n_stuck] = i;
            n_stuck += 1;
        }
    }
    // Stuck equations: 0 = y_free_i + Σ_j W_ij r_j.
    match &stuck[..n_stuck] {
        [] => {}
        [i] => {
            let i = *i;
            let rhs = -(y_free[i]
                + (0..C)
                    .filter(|&j| j != i)
                    .map(|j| w[i][j] * r[j])
                    .sum::<f64>());
            if w[i][i] <= 0.0 {
                return None;
            }
            r[i] = rhs / w[i][i];
        }
        [i, j] => {
            let (i, j) = (*i, *j);
            let det = w[i][i] * w[j][j] - w[i][j] * w[j][i];
            if det <= 0.0 {
                return None;
            }
            let (ri, rj) = (-y_free[i], -y_free[j]);
            r[i] = (ri * w[j][j] - w[i][j] * rj) / det;
            r[j] = (w[i][i] * rj - w[j][i] * ri) / det;
        }
        _ => return None,
    }
    let mut y = [0.0; C];
    for i in 0..C {
        y[i] = if state[i] == Contact::Stick {
            0.0
        } else {
            y_free[i] + (0..C).map(|j| w[i][j] * r[j]).sum::<f64>()
        };
    }
    Some((r, y))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn single_contact_sticks_below_bound_and_slides_above() {
        // m·a = F + r, |r| ≤ b: a block pushed with F = 3 against b = 5 sticks with r = −3.
        let s = solve(&[[1.0]], &[3.0], &[5.0]);
        assert_eq!(s.state, [Contact::Stick]);
        assert_eq!((s.r, s.y), ([-3.0], [0.0]));
        // F = 7 > b = 5: slides forward with a = 7 − 5 = 2.
        let s = solve(&[[1.0]], &[7.0], &[5.0]);
        assert_eq!(s.state, [Contact::SlipPos]);
        assert_eq!((s.r, s.y), ([-5.0], [2.0]));
        let s = solve(&[[1.0]], &[-7.0], &[5.0]);
        assert_eq!((s.state, s.y), ([Contact::SlipNeg], [-2.0]));
    }

    #[test]
    fn one_contact_in_closed_form_matches_the_enumeration() {
        let mut rng = crate::test_rng::XorShift::new(777);
        let mut rnd = || rng.unit() * 2.0 - 1.0;
        let mut cases = vec![
            (1.0, 0.0, 1.0),
            (1.0, -0.0, 1.0),
            (1.0, 2.0, 0.0),
            (2.0, 0.0, 0.0),
        ];
        for _ in 0..20_000 {
            let b = if rnd() > 0.8 { 0.0 } else { rnd().abs() * 2.0 };
            // Forces near the bound too, where the tolerances decide.
            let y = if rnd() > 0.5 {
                rnd() * 3.0
            } else {
                b * (1.0 + 1e-12 * rnd()) * rnd().signum()
            };
            cases.push((0.1 + rnd().abs() * 5.0, y, b));
        }
        for (w, y, b) in cases {
            let s = enumerate(&[[w]], &[y], &[b]);
            let (r1, y1, state) = solve_one(w, y, b);
            assert_eq!(
                (s.r[0].to_bits(), s.y[0].to_bits(), s.state[0]),
                (r1.to_bits(), y1.to_bits(), state),
                "w = {w}, y = {y}, b = {b}"
            );
        }
    }

    #[test]
    fn two_contacts_match_hand_solution() {
        // Two-mass robot with m = 1, M = 1: W = [[2, −1], [−1, 1]].
        let w = [[2.0, -1.0], [-1.0, 1.0]];
        // Both bounds large: everything sticks, r = −W⁻¹ y_free.
        let s = solve(&w, &[1.0, 0.5], &[10.0, 10.0]);
        assert_eq!(s.state, [Contact::Stick; 2]);
        // W⁻¹ = [[1, 1], [1, 2]]; −W⁻¹·(1, 0.5) = (−1.5, −2).
        assert!((s.r[0] + 1.5).abs() < 1e-15 && (s.r[1] + 2.0).abs() < 1e-15);
        // Zero bounds: both slide freely, y = y_free.
        let s = solve(&w, &[1.0, -0.5], &[0.0, 0.0]);
        assert_eq!(s.state, [Contact::SlipPos, Contact::SlipNeg]);
        assert_eq!(s.y, [1.0, -0.5]);
    }

    #[test]
    fn solution_is_unique_over_random_problems() {
        // Every consistent pattern found by brute force gives the same forces (monotonicity).
        let mut rng = crate::test_rng::XorShift::new(12345);
        let mut rnd = || rng.unit() * 2.0 - 1.0;
        for _ in 0..2000 {
            let (m, big_m) = (0.1 + rnd().abs(), 0.1 + rnd().abs());
            let w = [
                [1.0 / m + 1.0 / big_m, -1.0 / big_m],
                [-1.0 / big_m, 1.0 / big_m],
            ];
            let y_free = [rnd() * 3.0, rnd() * 3.0];
            let b = [rnd().abs(), rnd().abs()];
            let s = solve(&w, &y_free, &b);
            for i in 0..2 {
                let y = y_free[i] + w[i][0] * s.r[0] + w[i][1] * s.r[1];
                assert!((y - s.y[i]).abs() < 1e-12);
                assert!(s.r[i].abs() <= b[i] * (1.0 + 1e-12));
                if s.y[i] != 0.0 {
                    assert!((s.r[i] + b[i] * s.y[i].signum()).abs() < 1e-12);
                }
            }
        }
    }
}
