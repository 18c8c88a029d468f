//! Models as hybrid dynamical systems.
//!
//! A model is a piecewise-smooth ODE `ẋ = f(t, x, mode)` on a fixed-size state `[f64; N]`,
//! together with, for each discrete mode, a small set of *guards* `g_k(t, x) ≥ 0` that hold
//! while the mode is valid, and a transition rule applied when a guard reaches zero. The
//! event-driven integrator ([`crate::integrate`]) knows nothing else about the physics: a model
//! implements [`HybridModel`], and [`ClosedForm`] where some of its modes have closed-form
//! solutions (a model with none says so with [`NoClosedForm`]).

use std::fmt::Display;

/// Most guards a mode may have.
pub const MAX_GUARDS: usize = 12;

/// Most guards a closed-form segment may have: the lanes of [`GuardBounds`] that the certified
/// root search runs over.
pub const MAX_LANES: usize = 8;

/// Guard values of one mode at one instant.
#[derive(Clone, Copy, Debug)]
pub struct Guards {
    /// Number of guards in use.
    pub len: usize,
    /// Guard values; the mode is valid while all are ≥ 0.
    pub g: [f64; MAX_GUARDS],
    /// Time derivatives of the guard values along the flow (used to catch grazing).
    pub dg: [f64; MAX_GUARDS],
}

impl Default for Guards {
    fn default() -> Self {
        Guards {
            len: 0,
            g: [0.0; MAX_GUARDS],
            dg: [0.0; MAX_GUARDS],
        }
    }
}

impl Guards {
    /// Append one guard value and its time derivative.
    #[inline]
    pub fn push(&mut self, g: f64, dg: f64) {
        self.g[self.len] = g;
        self.dg[self.len] = dg;
        self.len += 1;
    }
}

/// A piecewise-smooth dynamical system with guarded mode switches.
pub trait HybridModel<const N: usize> {
    /// Discrete mode (e.g. the contacts' stick/slip states and whether a stop is engaged).
    type Mode: Copy + PartialEq + std::fmt::Debug + Display;

    /// The vector field `ẋ = f(t, x)` of `mode`.
    fn rhs(&self, t: f64, x: &[f64; N], mode: Self::Mode, dx: &mut [f64; N]);

    /// The guards of `mode` at `(t, x)`; `dx` is `ẋ` there (for the guards' rates).
    fn guards(&self, t: f64, x: &[f64; N], dx: &[f64; N], mode: Self::Mode, out: &mut Guards);

    /// The mode consistent with a state (used at the start of a run). May project the state
    /// onto the mode's manifold (e.g. set a velocity that is zero to round-off to exactly zero).
    fn initial_mode(&self, t: f64, x: &mut [f64; N]) -> Self::Mode;

    /// Guard `guard` of `mode` has reached zero at `(t, x)`: return the new mode, projecting the
    /// state where the new mode requires it.
    fn transition(&self, t: f64, x: &mut [f64; N], mode: Self::Mode, guard: usize) -> Self::Mode;

    /// Largest step the integrator may take in `mode`, s. Guards are sampled a few times per
    /// step, so this bounds how short a guard excursion can be and still be seen (see
    /// [`crate::event`]).
    fn max_step(&self, mode: Self::Mode) -> f64;

    /// Absolute error scale of each state component (added to the relative tolerance).
    fn abs_scale(&self) -> [f64; N];

    /// `Some(what happened)` where `mode` lies outside what the model describes (a body lifting
    /// off the ground, an armature striking its magnet): a run that enters it — by a guard, or
    /// from its start — ends there with [`crate::error::RunError::Outside`]. `None` (every
    /// mode inside) by default.
    fn outside(&self, _mode: Self::Mode) -> Option<&'static str> {
        None
    }
}

/// Guard values with what guaranteed root isolation needs: rates, second derivatives, and a
/// bound on the second derivative over the rest of the segment.
///
/// A closed-form segment fills the first lanes with the guards of its mode, in the order of
/// its [`ClosedSegment::guard_ids`]: root isolation runs over exactly those lanes.
#[derive(Clone, Copy, Debug)]
pub struct GuardBounds {
    /// Values `g(t)`; the mode is valid while all are ≥ 0.
    pub g: [f64; MAX_LANES],
    /// Rates `g'(t)`.
    pub dg: [f64; MAX_LANES],
    /// Second derivatives `g''(t)`.
    pub ddg: [f64; MAX_LANES],
    /// `max |g''(t')|` over all `t' ≥ t` in the segment.
    pub curvature: [f64; MAX_LANES],
    /// `max |g'''(t')|` over all `t' ≥ t` in the segment.
    pub third: [f64; MAX_LANES],
    /// `g'''(t)` where the model provides it (0 otherwise): it sharpens the aim of the root
    /// search, never its guarantees.
    pub d3g: [f64; MAX_LANES],
}

impl Default for GuardBounds {
    fn default() -> Self {
        GuardBounds {
            g: [f64::INFINITY; MAX_LANES],
            dg: [0.0; MAX_LANES],
            ddg: [0.0; MAX_LANES],
            curvature: [0.0; MAX_LANES],
            third: [0.0; MAX_LANES],
            d3g: [0.0; MAX_LANES],
        }
    }
}

impl GuardBounds {
    /// Set slot `k`: value, rate, second derivative, and bounds on the second and third
    /// derivatives.
    #[inline(always)]
    pub fn set(&mut self, k: usize, g: f64, dg: f64, ddg: f64, curvature: f64, third: f64) {
        self.g[k] = g;
        self.dg[k] = dg;
        self.ddg[k] = ddg;
        self.curvature[k] = curvature;
        self.third[k] = third;
    }

    /// Set the third derivative `g'''(t)` of slot `k`.
    #[inline(always)]
    pub fn set_d3(&mut self, k: usize, d3g: f64) {
        self.d3g[k] = d3g;
    }
}

/// Bounds on the seventh and eighth derivatives of each guard over a whole segment,
/// `max |g⁽⁷⁾|` and `max |g⁽⁸⁾|` over `t ≥ t0`, in the lanes of [`GuardBounds`]: with them the
/// root search certifies a long step from the guards at its two ends (see
/// [`crate::integrate::certified`]). `+∞` where a segment gives none.
#[derive(Clone, Copy, Debug)]
pub struct HighBounds {
    /// `max |g⁽⁷⁾|` per lane.
    pub seventh: [f64; MAX_LANES],
    /// `max |g⁽⁸⁾|` per lane.
    pub eighth: [f64; MAX_LANES],
}

impl Default for HighBounds {
    fn default() -> Self {
        HighBounds {
            seventh: [f64::INFINITY; MAX_LANES],
            eighth: [f64::INFINITY; MAX_LANES],
        }
    }
}

/// One mode interval solved in closed form.
///
/// `Default` gives a placeholder that the integrator overwrites in place
/// ([`ClosedForm::closed_segment`]): a segment is built once per mode interval into a workspace
/// kept for the whole run, never copied.
pub trait ClosedSegment<const N: usize>: Default {
    /// State at `t ≥ t0`.
    fn state(&self, t: f64, out: &mut [f64; N]);
    /// The state at `t ≥ t0` where only the motion is needed: components that are quadratures
    /// (energy accumulators) may be left as they were at the start. Defaults to
    /// [`ClosedSegment::state`].
    fn motion(&self, t: f64, out: &mut [f64; N]) {
        self.state(t, out)
    }
    /// The model's guard indices of this segment's mode, one per lane (at most
    /// [`MAX_GUARDS`]): lane `i` of [`ClosedSegment::guards`] is guard `guard_ids()[i]`.
    fn guard_ids(&self) -> &[usize];
    /// Guards at `t ≥ t0` with their rates and curvature bounds, in the lanes
    /// `0..guard_ids().len()` (the other lanes are not read).
    fn guards(&self, t: f64, out: &mut GuardBounds);
    /// Bounds on the guards' seventh and eighth derivatives over the whole segment, in the
    /// lanes of [`ClosedSegment::guards`]. `out` starts at `+∞` (no bound), which the default
    /// leaves.
    fn high_bounds(&self, _out: &mut HighBounds) {}
}

/// A model whose modes (all or some) have closed-form solutions.
pub trait ClosedForm<const N: usize>: HybridModel<N> {
    /// The closed-form solution of one mode interval.
    type Segment: ClosedSegment<N>;
    /// Set `segment` to the closed-form solution from `(t0, x0)` in `mode` and return `true`,
    /// or return `false` where the mode has no closed form (the integrator then integrates
    /// that interval numerically; `segment` is then unspecified).
    fn closed_segment(
        &self,
        t0: f64,
        x0: &[f64; N],
        mode: Self::Mode,
        segment: &mut Self::Segment,
    ) -> bool;
    /// Called when `segment` ends at `t` (before the transition there): the model may keep
    /// what the segment knows of that instant. Does nothing by default.
    fn segment_ended(&self, _segment: &Self::Segment, _t: f64) {}
}

/// The segment type of a model without closed-form modes: its `ClosedForm` impl is
/// `type Segment = NoClosedForm;` with a [`ClosedForm::closed_segment`] that returns `false`
/// for every mode, so the integrator never evaluates a segment and integrates every one
/// numerically (DOP853 with sampled guard location).
#[derive(Clone, Copy, Debug, Default)]
pub struct NoClosedForm;

impl<const N: usize> ClosedSegment<N> for NoClosedForm {
    fn state(&self, _t: f64, _out: &mut [f64; N]) {
        unreachable!("a model without closed forms builds no segment")
    }
    fn guard_ids(&self) -> &[usize] {
        &[]
    }
    fn guards(&self, _t: f64, _out: &mut GuardBounds) {
        unreachable!("a model without closed forms builds no segment")
    }
}

/// Implement [`ClosedForm`] for a model none of whose modes has a closed form:
/// `no_closed_form!(Model, N)` gives it `type Segment = NoClosedForm` and a
/// [`ClosedForm::closed_segment`] that always returns `false`.
#[macro_export]
macro_rules! no_closed_form {
    ($model:ty, $n:expr) => {
        impl $crate::model::ClosedForm<$n> for $model {
            type Segment = $crate::model::NoClosedForm;
            fn closed_segment(
                &self,
                _t0: f64,
                _x0: &[f64; $n],
                _mode: <Self as $crate::model::HybridModel<$n>>::Mode,
                _segment: &mut $crate::model::NoClosedForm,
            ) -> bool {
                false
            }
        }
    };
}
