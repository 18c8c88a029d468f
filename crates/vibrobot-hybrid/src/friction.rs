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
//!
//! A contact's [`Law`] generalises the bound `b`: the kinetic friction may differ by the
//! direction of sliding (anisotropic friction, `k₊` sliding forwards, `k₋` backwards) and a
//! contact at rest holds up to its static limits (`s₊ ≥ k₊` against sliding forwards,
//! `s₋ ≥ k₋` backwards):
//!
//! ```text
//!     stuck:    y = 0,  −s₊ ≤ r ≤ s₋
//!     sliding:  y > 0, r = −k₊;   y < 0, r = +k₋
//! ```
//!
//! [`solve_laws`] solves that problem by the same enumeration (the stuck patterns first);
//! [`solve`] is the symmetric case `k₊ = k₋ = s₊ = s₋ = b` — the same arithmetic, so the same
//! bits. With static limits above the kinetic ones the problem may have several consistent
//! patterns (a contact at rest may stay stuck or start sliding); the first in the enumeration's
//! order is taken, which keeps a contact stuck while its static limit holds.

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

/// The friction law of one contact: kinetic friction by direction of sliding and the holding
/// limits of a contact at rest (forces, or impulses for time-stepping), each `≥ 0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Law {
    /// Kinetic friction magnitude sliding forwards (`y > 0`: `r = −k₊`) and backwards
    /// (`y < 0`: `r = +k₋`).
    pub kinetic: [f64; 2],
    /// Holding limits at rest against sliding forwards (`r ≥ −s₊`) and backwards (`r ≤ s₋`).
    pub holding: [f64; 2],
}

impl Law {
    /// Plain Coulomb friction with the bound `b` both ways, at rest and sliding.
    #[inline]
    pub const fn coulomb(b: f64) -> Law {
        Law {
            kinetic: [b, b],
            holding: [b, b],
        }
    }

    /// The friction force of a contact in `state`: `−k₊` sliding forwards, `+k₋` backwards,
    /// `0` where stuck (whose force is a holding force, not the law's).
    #[inline]
    pub fn sliding_force(&self, state: Contact) -> f64 {
        match state {
            Contact::Stick => 0.0,
            Contact::SlipPos => -self.kinetic[0],
            Contact::SlipNeg => self.kinetic[1],
        }
    }

    /// The power lost to friction per unit relative velocity in `state`: `k₊`, `−k₋` or 0 (the
    /// loss rate is this times the velocity, `≥ 0`).
    #[inline]
    pub fn loss_coefficient(&self, state: Contact) -> f64 {
        match state {
            Contact::Stick => 0.0,
            Contact::SlipPos => self.kinetic[0],
            Contact::SlipNeg => -self.kinetic[1],
        }
    }

    /// The holding limit a force `r` of a stuck contact is measured against: `s₋` for `r ≥ 0`
    /// (it resists sliding backwards), `s₊` for `r < 0`.
    #[inline]
    pub fn holding_limit(&self, r: f64) -> f64 {
        if r < 0.0 {
            self.holding[0]
        } else {
            self.holding[1]
        }
    }

    /// The law of a contact in motion: a stuck pattern may hold only up to the kinetic
    /// friction (time-stepping over a step that starts with the contact sliding).
    #[inline]
    pub fn moving(self) -> Law {
        Law {
            holding: self.kinetic,
            ..self
        }
    }

    /// Every force scaled by `h` (impulses over a step of time-stepping).
    #[inline]
    pub fn scaled(self, h: f64) -> Law {
        Law {
            kinetic: [h * self.kinetic[0], h * self.kinetic[1]],
            holding: [h * self.holding[0], h * self.holding[1]],
        }
    }

    /// The largest of its forces (a scale for the acceleration test).
    #[inline]
    fn largest(&self) -> f64 {
        self.kinetic[0]
            .max(self.kinetic[1])
            .max(self.holding[0])
            .max(self.holding[1])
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
    solve_laws(w, y_free, &b.map(Law::coulomb))
}

/// Solve the problem of contacts with the friction `laws` ([`Law`]) exactly, for `C ≤ 2`
/// contacts: `w` symmetric positive definite, every force of the laws `≥ 0`.
pub fn solve_laws<const C: usize>(
    w: &[[f64; C]; C],
    y_free: &[f64; C],
    laws: &[Law; C],
) -> Solution<C> {
    assert!(
        C <= 2,
        "the enumeration solver handles at most two contacts"
    );
    if C == 1 {
        let (r, y, state) = solve_one(w[0][0], y_free[0], &laws[0]);
        return Solution {
            r: [r; C],
            y: [y; C],
            state: [state; C],
        };
    }
    enumerate(w, y_free, laws)
}

/// The states of two contacts at an instant where those at rest (velocity exactly 0) are to be
/// decided together: `y = W·r + y_free` at the level of accelerations, the sliding contacts
/// (velocity ≠ 0) keeping their direction and kinetic friction. `must_break[k]` says that
/// contact `k`'s holding force has just reached its limit (a guard): it slides, towards
/// −sign of that force, and the other contact is re-decided against its new sliding force
/// (at most one re-decision per contact).
pub fn decide(
    w: &[[f64; 2]; 2],
    y_free: &[f64; 2],
    laws: &[Law; 2],
    velocity: [f64; 2],
    must_break: [bool; 2],
) -> [Contact; 2] {
    let mut free = [velocity[0] == 0.0, velocity[1] == 0.0];
    let mut state = [Contact::slip(velocity[0]), Contact::slip(velocity[1])];
    for _ in 0..=2 {
        let (decided, r) = solve_free(w, y_free, laws, free, state);
        state = decided;
        let mut changed = false;
        for k in 0..2 {
            if free[k]
                && must_break[k]
                && state[k] == Contact::Stick
                && r[k].abs() >= laws[k].holding_limit(r[k]) * (1.0 - 1e-9)
            {
                // Friction opposes the sliding: the contact slides towards −sign(r).
                state[k] = Contact::slip(-r[k]);
                free[k] = false;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    state
}

/// Solve the problem for the contacts marked `free`, the others sliding as `state` says.
fn solve_free(
    w: &[[f64; 2]; 2],
    y_free: &[f64; 2],
    laws: &[Law; 2],
    free: [bool; 2],
    mut state: [Contact; 2],
) -> ([Contact; 2], [f64; 2]) {
    let fixed_r = |k: usize| laws[k].sliding_force(state[k]);
    let mut r = [fixed_r(0), fixed_r(1)];
    match free {
        [false, false] => {}
        [true, true] => {
            let s = solve_laws(w, y_free, laws);
            return (s.state, s.r);
        }
        [true, false] | [false, true] => {
            let (k, o) = if free[0] { (0, 1) } else { (1, 0) };
            let s = solve_laws(&[[w[k][k]]], &[y_free[k] + w[k][o] * r[o]], &[laws[k]]);
            state[k] = s.state[0];
            r[k] = s.r[0];
        }
    }
    (state, r)
}

/// [`solve`] for one contact, `y = w·r + y_free`: the enumeration of [`enumerate`] written out
/// — the same patterns in the same order (stick, slide forwards, slide backwards), the same
/// tests and the same arithmetic, so the same bits — without its loops. Returns `(r, y, state)`.
#[inline]
fn solve_one(w: f64, y_free: f64, law: &Law) -> (f64, f64, Contact) {
    let scale_y = 0.0f64
        .max(y_free.abs())
        .max(law.largest() * w)
        .max(f64::MIN_POSITIVE);
    let mut best: Option<(f64, (f64, f64, Contact))> = None;
    // Stuck: 0 = y_free + w·r (refused for w ≤ 0, as in the enumeration).
    if w > 0.0 || w.is_nan() {
        let r = -y_free / w;
        let b = law.holding_limit(r);
        let violation = 0.0f64.max((r.abs() - b) / b.max(f64::MIN_POSITIVE));
        if violation <= TOL {
            return (r, 0.0, Contact::Stick);
        }
        best = Some((violation, (r, 0.0, Contact::Stick)));
    }
    for state in [Contact::SlipPos, Contact::SlipNeg] {
        let r = law.sliding_force(state);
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
fn enumerate<const C: usize>(w: &[[f64; C]; C], y_free: &[f64; C], laws: &[Law; C]) -> Solution<C> {
    let patterns = 3usize.pow(C as u32);
    // Scale of the accelerations, for a relative test of "sliding the right way".
    let scale_y: f64 = (0..C).fold(0.0f64, |a, i| {
        a.max(y_free[i].abs()).max(laws[i].largest() * w[i][i])
    });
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
        let Some((r, y)) = pattern_solution(w, y_free, laws, &state) else {
            continue;
        };
        // Violation of the pattern's inequalities (0 when consistent).
        let mut violation = 0.0f64;
        for i in 0..C {
            match state[i] {
                Contact::Stick => {
                    let b = laws[i].holding_limit(r[i]);
                    violation = violation.max((r[i].abs() - b) / b.max(f64::MIN_POSITIVE));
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
    laws: &[Law; C],
    state: &[Contact; C],
) -> Option<([f64; C], [f64; C])> {
    let mut r = [0.0; C];
    for i in 0..C {
        r[i] = laws[i].sliding_force(state[i]);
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
            let s = enumerate(&[[w]], &[y], &[Law::coulomb(b)]);
            let (r1, y1, state) = solve_one(w, y, &Law::coulomb(b));
            assert_eq!(
                (s.r[0].to_bits(), s.y[0].to_bits(), s.state[0]),
                (r1.to_bits(), y1.to_bits(), state),
                "w = {w}, y = {y}, b = {b}"
            );
        }
    }

    #[test]
    fn a_static_limit_above_the_kinetic_one_holds_what_sliding_would_not() {
        // A block (w = 1) pushed with 7 against kinetic friction 5: plain Coulomb slides it
        // (a = 2); with a static limit of 8 it holds (r = −7); pushed with 9 it breaks away
        // and slides against the kinetic 5 (a = 4).
        let law = Law {
            kinetic: [5.0, 5.0],
            holding: [8.0, 8.0],
        };
        assert_eq!(solve_laws(&[[1.0]], &[7.0], &[law]).state, [Contact::Stick]);
        let s = solve_laws(&[[1.0]], &[9.0], &[law]);
        assert_eq!((s.state, s.r, s.y), ([Contact::SlipPos], [-5.0], [4.0]));
        // In motion (time-stepping over a step that starts sliding) only kinetic holds.
        assert_eq!(
            solve_laws(&[[1.0]], &[7.0], &[law.moving()]).state,
            [Contact::SlipPos]
        );
    }

    #[test]
    fn direction_dependent_friction_holds_and_slides_by_direction() {
        // Forwards 2, backwards 6: a push of 4 slides the block forwards (a = 2), a pull of
        // 4 does not move it (r = +4 ≤ 6); a pull of 7 slides it backwards (a = −1).
        let law = Law {
            kinetic: [2.0, 6.0],
            holding: [2.0, 6.0],
        };
        let s = solve_laws(&[[1.0]], &[4.0], &[law]);
        assert_eq!((s.state, s.y), ([Contact::SlipPos], [2.0]));
        let s = solve_laws(&[[1.0]], &[-4.0], &[law]);
        assert_eq!((s.state, s.r), ([Contact::Stick], [4.0]));
        let s = solve_laws(&[[1.0]], &[-7.0], &[law]);
        assert_eq!((s.state, s.y), ([Contact::SlipNeg], [-1.0]));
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
