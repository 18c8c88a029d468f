//! The monodromy matrix of a run from the variational equations, with the saltation matrix
//! of every event: the independent check of the steady-state analysis's finite differences
//! ([`crate::steady::orbit`]).
//!
//! # Equations
//!
//! Inside a mode the state follows `ẋ = f(t, x)`; a small deviation `δx` follows the
//! variational equation `δẋ = ∂f/∂x · δx`, so the segment's transition matrix `Φ` solves
//! `Φ̇ = ∂f/∂x · Φ`, `Φ(t0) = I`, integrated here with the state by an adaptive
//! Dormand–Prince 5(4) pair (relative tolerance 1e-11) on the `N + N²` components, `∂f/∂x`
//! by central differences of the model's vector field. At an event where the guard `g`
//! reaches zero and the transition maps `x⁻` to `x⁺ = R(x⁻)`, a deviation is carried over
//! by the saltation matrix (Aizerman & Gantmacher 1958; di Bernardo et al., *Piecewise-smooth
//! Dynamical Systems*, 2008, §2.5):
//!
//! ```text
//!   S = ∂R/∂x + (f⁺ − ∂R/∂x · f⁻) · (∂g/∂x)ᵀ / ġ⁻        ġ⁻ = ∂g/∂x · f⁻ + ∂g/∂t
//! ```
//!
//! the event's time shift `δt = −∂g/∂x · δx / ġ⁻` folded in. `∂R/∂x` (identity, or the
//! projection of a contact that comes to rest) and `∂g/∂x` are central differences of the
//! model's transition and guard; `ġ⁻` is the guard's own rate. The run's monodromy is the
//! product of the segments' `Φ` and the events' `S` in order, taken to the start keys'
//! values by the chain rule through [`RobotModel::initial_state`] and
//! [`RobotModel::start_values`].
//!
//! A start inside a stick mode is taken as it is: a deviation off the stick manifold (a
//! velocity mismatch of a sticking contact) is carried by the stick mode's vector field,
//! which holds the contact, rather than undone by friction as a run from the deviated
//! start would. Compare the two Jacobians at sections where nothing sticks.

use vibrobot_hybrid::model::{Guards, HybridModel};
use vibrobot_hybrid::observe::{Event, Flow, Observer, Piece};

use super::schedule::Leg;
use super::{pipeline_with, RobotModel, RunRequest};
use crate::error::SimError;

/// The variational equations' relative tolerance.
const RTOL: f64 = 1e-11;
/// Central differences of the vector field, guards and transitions: this fraction of each
/// component's error scale ([`HybridModel::abs_scale`]) or of its size.
const STEP: f64 = 1e-7;

/// One mode interval of a run.
struct Segment<const N: usize, Mo> {
    mode: Mo,
    t0: f64,
    x0: [f64; N],
    t1: f64,
    x1: [f64; N],
}

/// Records the mode intervals and events of a run.
struct Trace<const N: usize, Mo> {
    start: [f64; N],
    segments: Vec<Segment<N, Mo>>,
    events: Vec<(Event<N, Mo>, usize)>,
    open: bool,
}

impl<const N: usize, Mo: Copy + PartialEq> Observer<N, Mo> for Trace<N, Mo> {
    fn start(&mut self, _t: f64, x: &[f64; N], _mode: Mo) -> Flow {
        self.start = *x;
        Flow::Continue
    }
    fn piece<P: Piece<N>>(&mut self, mode: Mo, piece: &P) -> Flow {
        match self.segments.last_mut() {
            Some(s) if self.open && s.mode == mode => {
                s.t1 = piece.t1();
                s.x1 = *piece.x1();
            }
            _ => {
                self.segments.push(Segment {
                    mode,
                    t0: piece.t0(),
                    x0: *piece.x0(),
                    t1: piece.t1(),
                    x1: *piece.x1(),
                });
                self.open = true;
            }
        }
        Flow::Continue
    }
    fn event(&mut self, event: &Event<N, Mo>) -> Flow {
        // The segment before it ends here; the index says how many segments precede it.
        self.events.push((*event, self.segments.len()));
        self.open = false;
        Flow::Continue
    }
}

/// An `N × N` matrix, row-major.
type Square = Vec<f64>;

fn identity(n: usize) -> Square {
    let mut m = vec![0.0; n * n];
    for i in 0..n {
        m[i * n + i] = 1.0;
    }
    m
}

fn mul(n: usize, a: &[f64], b: &[f64]) -> Square {
    let mut c = vec![0.0; n * n];
    for i in 0..n {
        for k in 0..n {
            let aik = a[i * n + k];
            if aik != 0.0 {
                for j in 0..n {
                    c[i * n + j] += aik * b[k * n + j];
                }
            }
        }
    }
    c
}

/// The central-difference step of component `j` at `x`.
fn step<const N: usize>(scale: &[f64; N], x: &[f64; N], j: usize) -> f64 {
    STEP * scale[j].max(x[j].abs()).max(1e-300)
}

/// `∂f/∂x` at `(t, x)` in `mode`.
fn field_jacobian<const N: usize, M: HybridModel<N>>(
    model: &M,
    t: f64,
    x: &[f64; N],
    mode: M::Mode,
    scale: &[f64; N],
) -> Square {
    let mut jac = vec![0.0; N * N];
    let (mut fp, mut fm) = ([0.0; N], [0.0; N]);
    for j in 0..N {
        let h = step(scale, x, j);
        let (mut xp, mut xm) = (*x, *x);
        xp[j] += h;
        xm[j] -= h;
        model.rhs(t, &xp, mode, &mut fp);
        model.rhs(t, &xm, mode, &mut fm);
        for i in 0..N {
            jac[i * N + j] = (fp[i] - fm[i]) / (xp[j] - xm[j]);
        }
    }
    jac
}

/// The transition matrix of `mode`'s flow from `(t0, x0)` to `t1`: the state and `Φ`
/// integrated together by Dormand–Prince 5(4).
fn segment_matrix<const N: usize, M: HybridModel<N>>(
    model: &M,
    mode: M::Mode,
    t0: f64,
    x0: &[f64; N],
    t1: f64,
) -> Result<Square, SimError> {
    let scale = model.abs_scale();
    let len = N + N * N;
    let f = |t: f64, y: &[f64], dy: &mut [f64]| {
        let mut x = [0.0; N];
        x.copy_from_slice(&y[..N]);
        let mut dx = [0.0; N];
        model.rhs(t, &x, mode, &mut dx);
        dy[..N].copy_from_slice(&dx);
        let jac = field_jacobian(model, t, &x, mode, &scale);
        let phi = &y[N..];
        let dphi = mul(N, &jac, phi);
        dy[N..].copy_from_slice(&dphi);
    };
    let mut y = vec![0.0; len];
    y[..N].copy_from_slice(x0);
    y[N..].copy_from_slice(&identity(N));
    let span = t1 - t0;
    if span <= 0.0 {
        return Ok(identity(N));
    }
    // Error scales: the state's, and 1 for Φ's entries.
    let mut sc = vec![1.0; len];
    sc[..N].copy_from_slice(&scale);
    let mut t = t0;
    let mut h = (span / 16.0).min(model.max_step(mode));
    let mut steps = 0u32;
    let mut k: [Vec<f64>; 7] = std::array::from_fn(|_| vec![0.0; len]);
    let mut tmp = vec![0.0; len];
    let mut y5 = vec![0.0; len];
    while t < t1 {
        steps += 1;
        if steps > 1_000_000 {
            return Err(SimError::Run(vibrobot_hybrid::error::RunError::StepLimit {
                t,
                limit: 1_000_000,
                mode: mode.to_string(),
            }));
        }
        h = h.min(t1 - t);
        f(t, &y, &mut k[0]);
        for s in 1..7 {
            for i in 0..len {
                tmp[i] = y[i] + h * (0..s).map(|j| DP_A[s][j] * k[j][i]).sum::<f64>();
            }
            f(t + DP_C[s] * h, &tmp, &mut k[s]);
        }
        let mut err = 0.0f64;
        for i in 0..len {
            y5[i] = y[i] + h * (0..7).map(|j| DP_B[j] * k[j][i]).sum::<f64>();
            let e = h * (0..7).map(|j| (DP_B[j] - DP_E[j]) * k[j][i]).sum::<f64>();
            let tol = RTOL * (sc[i] + y[i].abs().max(y5[i].abs()));
            err = err.max((e / tol).abs());
        }
        if err <= 1.0 || h <= 1e-15 * span {
            t += h;
            std::mem::swap(&mut y, &mut y5);
        }
        let factor = if err == 0.0 {
            5.0
        } else {
            (0.9 * vibrobot_hybrid::math::pow(err, -0.2)).clamp(0.2, 5.0)
        };
        h = (h * factor).min(model.max_step(mode));
    }
    Ok(y[N..].to_vec())
}

/// Dormand–Prince 5(4): nodes, stages, fifth-order weights, fourth-order weights.
const DP_C: [f64; 7] = [0.0, 0.2, 0.3, 0.8, 8.0 / 9.0, 1.0, 1.0];
const DP_A: [[f64; 6]; 7] = [
    [0.0; 6],
    [0.2, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
const DP_B: [f64; 7] = [
    35.0 / 384.0,
    0.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
    0.0,
];
const DP_E: [f64; 7] = [
    5179.0 / 57600.0,
    0.0,
    7571.0 / 16695.0,
    393.0 / 640.0,
    -92097.0 / 339200.0,
    187.0 / 2100.0,
    1.0 / 40.0,
];

/// The saltation matrix of `event`, the state just before it `x_minus`.
fn saltation<const N: usize, M: HybridModel<N>>(
    model: &M,
    event: &Event<N, M::Mode>,
    x_minus: &[f64; N],
) -> Square {
    let t = event.t;
    let scale = model.abs_scale();
    let (from, to, guard) = (event.from, event.to, event.guard);
    if guard >= vibrobot_hybrid::model::MAX_GUARDS {
        // A change of the drive between legs: the state carries over.
        return identity(N);
    }
    let mut f_minus = [0.0; N];
    model.rhs(t, x_minus, from, &mut f_minus);
    let mut f_plus = [0.0; N];
    model.rhs(t, &event.x, to, &mut f_plus);
    let guard_at = |x: &[f64; N]| {
        let mut dx = [0.0; N];
        model.rhs(t, x, from, &mut dx);
        let mut g = Guards::default();
        model.guards(t, x, &dx, from, &mut g);
        (g.g[guard], g.dg[guard])
    };
    let (_, g_dot) = guard_at(x_minus);
    let mut grad = [0.0; N];
    let mut dr = vec![0.0; N * N];
    for j in 0..N {
        let h = step(&scale, x_minus, j);
        let (mut xp, mut xm) = (*x_minus, *x_minus);
        xp[j] += h;
        xm[j] -= h;
        let width = xp[j] - xm[j];
        grad[j] = (guard_at(&xp).0 - guard_at(&xm).0) / width;
        let (mut rp, mut rm) = (xp, xm);
        model.transition(t, &mut rp, from, guard);
        model.transition(t, &mut rm, from, guard);
        for i in 0..N {
            dr[i * N + j] = (rp[i] - rm[i]) / width;
        }
    }
    let mut s = dr.clone();
    if g_dot != 0.0 {
        for i in 0..N {
            let dr_f: f64 = (0..N).map(|k| dr[i * N + k] * f_minus[k]).sum();
            let jump = f_plus[i] - dr_f;
            for j in 0..N {
                s[i * N + j] += jump * grad[j] / g_dot;
            }
        }
    }
    s
}

/// The monodromy of a checked `request` over `legs` with the model type `M`: `∂(start
/// values at t_end)/∂(start values at 0)`, row by row.
pub fn monodromy<const N: usize, const K: usize, M: RobotModel<N, K>>(
    request: &RunRequest,
    legs: &[Leg],
) -> Result<Vec<Vec<f64>>, SimError> {
    let mut trace = Trace {
        start: [0.0; N],
        segments: Vec::new(),
        events: Vec::new(),
        open: false,
    };
    pipeline_with::<N, K, M, _>(request, legs, None, None, &mut trace)?;
    let p = &request.params;
    let mut phi = identity(N);
    let mut events = trace.events.iter().peekable();
    // Carry `phi` over one event: its saltation matrix, with the model of the leg in force.
    let carry = |phi: &Square, (event, before): &(Event<N, M::Mode>, usize)| {
        let model = M::driven(p, leg_at(legs, event.t));
        let x_minus = before
            .checked_sub(1)
            .map_or(trace.start, |b| trace.segments[b].x1);
        mul(N, &saltation(&model, event, &x_minus), phi)
    };
    for (k, seg) in trace.segments.iter().enumerate() {
        // The events before this segment.
        while let Some(e) = events.next_if(|e| e.1 <= k) {
            phi = carry(&phi, e);
        }
        let model = M::driven(p, leg_at(legs, seg.t0));
        let m = segment_matrix(&model, seg.mode, seg.t0, &seg.x0, seg.t1)?;
        phi = mul(N, &m, &phi);
    }
    for e in events {
        phi = carry(&phi, e);
    }
    // To the start keys: x0 = L·v (affine), v_end = R·x_end (affine).
    let keys = p.robot().start_keys();
    let len = keys.len();
    let first = M::driven(p, &legs[0]);
    let x_base = first.initial_state();
    let mut lift = vec![0.0; N * len];
    for (j, key) in keys.iter().enumerate() {
        let v = p.get(key.key).expect("a start key is a parameter");
        let q = p
            .with(key.key, v + 1.0)
            .expect("a start key is a parameter");
        let x = M::driven(&q, &legs[0]).initial_state();
        for i in 0..N {
            lift[i * len + j] = x[i] - x_base[i];
        }
    }
    let mut reduce = vec![0.0; len * N];
    let zero = [0.0; N];
    let mut v0 = vec![0.0; len];
    first.start_values(&zero, &mut v0);
    for j in 0..N {
        let mut e = [0.0; N];
        e[j] = 1.0;
        let mut v = vec![0.0; len];
        first.start_values(&e, &mut v);
        for i in 0..len {
            reduce[i * N + j] = v[i] - v0[i];
        }
    }
    Ok((0..len)
        .map(|r| {
            (0..len)
                .map(|c| {
                    (0..N)
                        .map(|a| {
                            reduce[r * N + a]
                                * (0..N)
                                    .map(|b| phi[a * N + b] * lift[b * len + c])
                                    .sum::<f64>()
                        })
                        .sum()
                })
                .collect()
        })
        .collect())
}

/// The leg in force at `t`.
fn leg_at(legs: &[Leg], t: f64) -> &Leg {
    legs.iter().rev().find(|l| l.t0 <= t).unwrap_or(&legs[0])
}
