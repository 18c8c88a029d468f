//! Moreau–Jean time-stepping with set-valued friction: the independent cross-check.
//!
//! No events are located. Each step of size `h` from `(t, q, v)` is Moreau's midpoint scheme:
//!
//! ```text
//!   q_m   = q + h/2 · v,   t_m = t + h/2
//!   y     = v + h · W · Q(t_m, q_m, v) + W · P        (W = M⁻¹, contact velocities = v)
//!   P_i   ∈ −h · b_i · Sign(y_i)                      (Coulomb, solved exactly)
//!   v⁺    = y,   q⁺ = q_m + h/2 · v⁺
//! ```
//!
//! The friction impulses `P` come from the same exact complementarity solver as the
//! event-driven modes ([`crate::friction::solve_laws`]), so a contact that sticks over a step has
//! exactly zero velocity. A contact at rest at a step's start holds up to its static limits,
//! a sliding one up to its kinetic friction. The model's generalised coordinates are chosen so that every contact
//! velocity is a generalised velocity (for the two-mass robot: `q = (u, x2)`, `v = (w, v2)`).
//! The scheme is of first order where the contact state changes and of second order between;
//! its agreement with the event-driven integrator as `h → 0` is a test.

use crate::error::RunError;
use crate::friction::{self, Contact};
use crate::integrate::RunStats;
use crate::model::HybridModel;
use crate::observe::{Event, Flow, Observer, Stretch};

/// What Moreau–Jean time-stepping needs of a model with `D` degrees of freedom, each carrying
/// one frictional contact.
pub trait MoreauJeanModel<const N: usize, const D: usize>: HybridModel<N> {
    /// Generalised positions and velocities (the contact velocities) of a state.
    fn split(&self, x: &[f64; N]) -> ([f64; D], [f64; D]);
    /// Write positions and velocities back into a state (other components untouched).
    fn join(&self, q: &[f64; D], v: &[f64; D], x: &mut [f64; N]);
    /// Inverse of the (constant) generalised mass matrix.
    fn inverse_mass(&self) -> [[f64; D]; D];
    /// Generalised non-friction forces at the step's midpoint `(t, q)` with the velocities `v`
    /// at its start; `x` is the state at the step's start and `h` the step (for a force that
    /// depends on other state components, such as a coil's current).
    fn generalized_force(
        &self,
        t: f64,
        q: &[f64; D],
        v: &[f64; D],
        x: &[f64; N],
        h: f64,
    ) -> [f64; D];
    /// Friction laws of the contacts at time `t` (a step's midpoint), forces in N
    /// ([`friction::Law`]; normal forces may change in time): a step that starts with a
    /// contact at rest holds it up to its static limits, one that starts with it sliding up to
    /// its kinetic friction ([`friction::Law::moving`]).
    fn friction_laws(&self, t: f64) -> [friction::Law; D];
    /// Advance the model's quadratures (work, losses) over a step of size `h` whose midpoint
    /// is `(t_m, q_m, v_m)`, given the friction power (≤ 0) over the step.
    fn accumulate(
        &self,
        t_m: f64,
        q_m: &[f64; D],
        v_m: &[f64; D],
        h: f64,
        friction_power: f64,
        x: &mut [f64; N],
    );
    /// The discrete mode at time `t` of a state with the given contact states (a mode outside
    /// the model, [`HybridModel::outside`], ends the run).
    fn mode_from(&self, t: f64, q: &[f64; D], contacts: [Contact; D]) -> Self::Mode;
}

/// Settings of Moreau–Jean time-stepping.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MoreauJean {
    /// Step size, s.
    pub dt: f64,
}

/// The longest step with which the scheme is stable on a linear spring–damper: `u'' = −ω²·u −
/// β·u'` (β the damping coefficient over the mass, 2ζω), s; infinite with neither.
///
/// One step maps `(u, u')` linearly: `u_m = u + h/2·u'`, `u'⁺ = u' − h·(ω²·u_m + β·u')` (the
/// damping explicit, with the step's starting velocity), `u⁺ = u_m + h/2·u'⁺`. Its matrix has
/// determinant `1 − βh` and trace `2 − ω²h² − βh`, and both eigenvalues lie inside the unit
/// circle (Jury's conditions: `|det| < 1`, `1 + det > |trace|`) exactly when
/// `ω²h² + 2βh < 4`, whose positive root is
///
/// ```text
///   h* = (√(β² + 4ω²) − β)/ω²     (2/ω undamped; 2/β without a spring)
/// ```
///
/// Longer steps grow the state geometrically (the paper's robot at ω·h = 11: by 10¹² a
/// second). The robots bound their stiffest spring state with it
/// (`Robot::explicit_step_limit` in vibrobot-core).
pub fn stable_step(omega: f64, beta: f64) -> f64 {
    if omega > 0.0 {
        ((beta * beta + 4.0 * omega * omega).sqrt() - beta) / (omega * omega)
    } else if beta > 0.0 {
        2.0 / beta
    } else {
        f64::INFINITY
    }
}

impl MoreauJean {
    /// Integrate from `(t0, x0)` to `t_end` with steps of `dt` (the last one shortened),
    /// reporting each step as a piece and each change of contact state as an event.
    pub fn run<const N: usize, const D: usize, M, O>(
        &self,
        model: &M,
        t0: f64,
        x0: [f64; N],
        t_end: f64,
        observer: &mut O,
    ) -> Result<(RunStats, [f64; N], M::Mode), RunError>
    where
        M: MoreauJeanModel<N, D>,
        O: Observer<N, M::Mode>,
    {
        let w = model.inverse_mass();
        let mut x = x0;
        let mut mode = model.initial_mode(t0, &mut x);
        let mut stats = RunStats {
            segments: 1,
            ..RunStats::default()
        };
        let mut t = t0;
        if observer.start(t, &x, mode) == Flow::Stop {
            stats.stopped = true;
            observer.finish(t, &x, mode);
            return Ok((stats, x, mode));
        }
        let n_steps = ((t_end - t0) / self.dt).ceil().max(1.0) as u64;
        let mut hb = [friction::Law::coulomb(0.0); D];
        for k in 0..n_steps {
            // Step times by index, the last one landing exactly on t_end.
            let t_next = if k + 1 == n_steps {
                t_end
            } else {
                t0 + (k + 1) as f64 * self.dt
            };
            let h = t_next - t;
            let (q, v) = model.split(&x);
            let t_m = t + 0.5 * h;
            let laws = model.friction_laws(t_m);
            let mut q_m = [0.0; D];
            for i in 0..D {
                q_m[i] = q[i] + 0.5 * h * v[i];
                let law = if v[i] == 0.0 {
                    laws[i]
                } else {
                    laws[i].moving()
                };
                hb[i] = law.scaled(h);
            }
            let force = model.generalized_force(t_m, &q_m, &v, &x, h);
            let mut y_free = v;
            for i in 0..D {
                for j in 0..D {
                    y_free[i] += h * w[i][j] * force[j];
                }
            }
            let sol = friction::solve_laws(&w, &y_free, &hb);
            let v_new = sol.y;
            let mut q_new = [0.0; D];
            let mut v_m = [0.0; D];
            let mut friction_power = 0.0;
            for i in 0..D {
                q_new[i] = q_m[i] + 0.5 * h * v_new[i];
                v_m[i] = 0.5 * (v[i] + v_new[i]);
                friction_power += sol.r[i] * v_new[i] / h;
            }
            let mut x_new = x;
            model.join(&q_new, &v_new, &mut x_new);
            model.accumulate(t_m, &q_m, &v_m, h, friction_power, &mut x_new);
            if !x_new.iter().all(|c| c.is_finite()) {
                return Err(RunError::NonFinite {
                    t: t_next,
                    mode: mode.to_string(),
                });
            }
            let new_mode = model.mode_from(t_next, &q_new, sol.state);
            if let Some(what) = model.outside(new_mode) {
                return Err(RunError::Outside {
                    t: t_next,
                    mode: mode.to_string(),
                    what,
                });
            }
            stats.steps += 1;
            let (x_old, h_step) = (&x, t_next - t);
            let t_old = t;
            let mut flow = observer.piece(
                mode,
                &Stretch {
                    t0: t,
                    t1: t_next,
                    x0: &x,
                    x1: &x_new,
                    // Linear interpolation between the two time steps.
                    interp: |s: f64, out: &mut [f64; N]| {
                        let theta = if h_step > 0.0 {
                            (s - t_old) / h_step
                        } else {
                            1.0
                        };
                        for i in 0..N {
                            out[i] = x_old[i] + theta * (x_new[i] - x_old[i]);
                        }
                    },
                },
            );
            t = t_next;
            x = x_new;
            if new_mode != mode {
                stats.events += 1;
                stats.segments += 1;
                flow = flow.and(observer.event(&Event {
                    t,
                    x,
                    from: mode,
                    to: new_mode,
                    guard: usize::MAX,
                }));
                mode = new_mode;
            }
            if flow == Flow::Stop {
                stats.stopped = true;
                break;
            }
        }
        stats.t_end = t;
        observer.finish(t, &x, mode);
        Ok((stats, x, mode))
    }
}

#[cfg(test)]
mod tests {
    use super::stable_step;

    /// The largest magnitude reached in `n` steps of the scheme's linear map from `(1, 0)`.
    fn largest(omega: f64, beta: f64, h: f64, n: usize) -> f64 {
        let (mut u, mut w) = (1.0f64, 0.0f64);
        let mut most = 0.0f64;
        for _ in 0..n {
            let um = u + 0.5 * h * w;
            w -= h * (omega * omega * um + beta * w);
            u = um + 0.5 * h * w;
            most = most.max(u.abs()).max(w.abs() / omega.max(1.0));
        }
        most
    }

    #[test]
    fn the_stable_step_separates_bounded_from_growing_motion() {
        // Undamped, 2/ω (the leapfrog's bound); with ζ = 0.5, β = ω: (√5 − 1)/ω = 1.236/ω.
        assert_eq!(stable_step(10.0, 0.0), 0.2);
        assert!((stable_step(10.0, 10.0) - (5f64.sqrt() - 1.0) / 10.0).abs() < 1e-15);
        assert_eq!(stable_step(0.0, 4.0), 0.5);
        assert_eq!(stable_step(0.0, 0.0), f64::INFINITY);
        for (omega, beta) in [(114.0, 0.0), (114.0, 30.0), (114.0, 400.0), (1.0, 3.0)] {
            let h = stable_step(omega, beta);
            // Inside, the motion stays within a few times its start over 20,000 steps; 1 %
            // outside, it has grown by orders of magnitude.
            assert!(
                largest(omega, beta, 0.99 * h, 20_000) < 50.0,
                "{omega} {beta}"
            );
            assert!(
                largest(omega, beta, 1.01 * h, 20_000) > 1e6,
                "{omega} {beta}"
            );
        }
    }
}
