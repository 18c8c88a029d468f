//! Closed-form solution of a forced, damped linear oscillator — the relative motion in every
//! mode of the linear robot models.
//!
//! ```text
//!   u'' + 2ζ·u' + Ω²·u = A·sin(ω·t + φ) + B,     u(t0) = u0,  u'(t0) = w0
//! ```
//!
//! The solution is written as a sum of complex exponentials,
//!
//! ```text
//!   u(t) = Σ_k Re(Y_k·e^{λ_k·τ}) + Re(Z·e^{iθ}) + B/Ω²,    τ = t − t0,  θ = ω·t + φ,
//! ```
//!
//! with one complex mode `λ = −ζ + i·√(Ω² − ζ²)` when underdamped (ζ < Ω) or two real modes
//! `λ = −ζ ± √(ζ² − Ω²)` when overdamped, and the steady response
//! `Z = Q − i·P`, `P = A·(Ω² − ω²)/D`, `Q = −A·2ζω/D`, `D = (Ω² − ω²)² + (2ζω)²`.
//! Every derivative is the same sum with `Y_k·λ_k^j` and `Z·(iω)^j`, and since `Re λ ≤ 0`,
//! `|u^{(j)}(t')| ≤ Σ_k |Y_k|·|λ_k|^j·e^{Re λ_k·τ} + |Z|·ω^j` for every `t' ≥ t`: the bounds the
//! guaranteed root isolation of [`crate::integrate::certified`] needs.
//!
//! Products of two such sums integrate in closed form (`∫₀^τ e^{qs} ds = (e^{qτ} − 1)/q`), which
//! gives the viscous loss `∫ u'^2 dt` and the drive's work `∫ A'·sin θ · u' dt` exactly. The
//! runs take the work from the equation's energy identity instead
//! ([`Oscillator::forcing_work`], a few flops), which a test holds to the product integral.
//!
//! Degenerate cases — no stiffness (Ω = 0) or a spring too soft for the drive (Ω below
//! [`MIN_FREQUENCY_RATIO`] of ω), damping within 1e-6 of critical, a drive within
//! [`MAX_AMPLIFICATION`] of resonance — are refused (`None`): the caller integrates those
//! segments numerically.

use std::ops::{Add, Mul, Sub};

/// The largest dynamic amplification `Q = Ω²/|Ω² − ω² + 2iζω|` of the steady response that the
/// closed form accepts. Near resonance the motion is the difference of a steady response of
/// amplitude `Q·a/Ω²` and a free oscillation that nearly cancels it, so its round-off is
/// `≈ ε·Q·a/Ω²`: with `Q ≤ 10³` that is `≈ 2e-13` of the static deflection `a/Ω²`. Beyond it
/// the sign of a guard that starts at zero (a contact breaking away, decided at the probe time)
/// becomes round-off, and the run fires events that are not there; such segments are integrated
/// numerically.
pub const MAX_AMPLIFICATION: f64 = 1e3;

/// The slowest free frequency `Ω`, relative to the drive's `ω`, that the closed form accepts.
/// The constant forcing's response is `B/Ω²`, and a free mode of the same size cancels it at
/// the start of every segment, so the motion's round-off is `≈ ε·|B|/Ω²` while the motion
/// itself grows as `B·τ²/2`: with `Ω = 10⁻³·ω` the round-off is `≈ 2e-10·|B|/ω²`, a
/// ten-billionth of the drive's own scale; a spring of `c = 1e-30` N/m (`Ω ≈ 1e-15` rad/s)
/// lost the whole motion to it (a stroke of 4e-13 m against 3.5 m). Slower springs are
/// integrated numerically, where `Ω → 0` is no limit at all.
pub const MIN_FREQUENCY_RATIO: f64 = 1e-3;

/// A complex number (just what the closed forms need).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct C64 {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

impl C64 {
    /// `re + i·im`.
    pub const fn new(re: f64, im: f64) -> Self {
        C64 { re, im }
    }
    /// A real number.
    pub const fn real(re: f64) -> Self {
        C64 { re, im: 0.0 }
    }
    /// Complex conjugate.
    pub fn conj(self) -> Self {
        C64::new(self.re, -self.im)
    }
    /// Modulus (the magnitudes here are far from overflow, so no `hypot`).
    pub fn abs(self) -> f64 {
        (self.re * self.re + self.im * self.im).sqrt()
    }
    /// `self · s` for real `s`.
    pub fn scale(self, s: f64) -> Self {
        C64::new(self.re * s, self.im * s)
    }
    /// `self · i·w` for real `w`: a quarter turn and a scaling, two products instead of the
    /// four of a full complex product (and the same values, up to the sign of a zero part).
    #[inline]
    pub fn times_i(self, w: f64) -> Self {
        C64::new(-w * self.im, w * self.re)
    }
    /// `self / other`.
    pub fn divide(self, other: C64) -> Self {
        let d = other.re * other.re + other.im * other.im;
        C64::new(
            (self.re * other.re + self.im * other.im) / d,
            (self.im * other.re - self.re * other.im) / d,
        )
    }
    /// `e^{self}`.
    pub fn exp(self) -> Self {
        let m = crate::math::exp(self.re);
        let (s, c) = crate::trig::sin_cos(self.im);
        C64::new(m * c, m * s)
    }
}

impl Add for C64 {
    type Output = C64;
    fn add(self, o: C64) -> C64 {
        C64::new(self.re + o.re, self.im + o.im)
    }
}

impl Sub for C64 {
    type Output = C64;
    fn sub(self, o: C64) -> C64 {
        C64::new(self.re - o.re, self.im - o.im)
    }
}

impl Mul for C64 {
    type Output = C64;
    fn mul(self, o: C64) -> C64 {
        C64::new(
            self.re * o.re - self.im * o.im,
            self.re * o.im + self.im * o.re,
        )
    }
}

/// `∫₀^τ e^{q·s} ds`, accurate also for `|q·τ| → 0`.
pub fn exp_integral(q: C64, tau: f64) -> C64 {
    exp_integral_with(q, q.scale(tau).exp(), tau)
}

/// `∫₀^τ e^{q·s} ds` given `e^{q·τ}` already computed.
#[inline]
fn exp_integral_with(q: C64, e_q_tau: C64, tau: f64) -> C64 {
    let z = q.scale(tau);
    if z.re * z.re + z.im * z.im < 1e-6 {
        // τ·(1 + z/2 + z²/6 + z³/24 + z⁴/120): truncation below 1e-16 relative.
        let mut term = C64::real(1.0);
        let mut sum = C64::real(1.0);
        for k in 2..=6 {
            term = term * z.scale(1.0 / k as f64);
            sum = sum + term;
        }
        sum.scale(tau)
    } else {
        (e_q_tau - C64::real(1.0)).divide(q)
    }
}

/// Derivative orders tracked (u up to its fifth derivative).
pub const ORDERS: usize = 6;

/// The oscillator's state at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OscState {
    /// `u^{(j)}(t)` for j = 0..=5.
    pub d: [f64; ORDERS],
    /// Bound on `|u^{(j)}(t')|` for all `t' ≥ t`, j = 0..=5 (without the constant part for j = 0).
    pub bound: [f64; ORDERS],
    /// `sin θ` of the drive at `t`.
    pub sin: f64,
    /// `cos θ` of the drive at `t`.
    pub cos: f64,
}

/// The free modes of the homogeneous solution.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
enum Modes {
    /// No free motion: a frozen coordinate (a stuck contact).
    #[default]
    None,
    /// One complex mode `λ = −ζ + i·ω_d` (underdamped; `ζ = 0` needs no exponential).
    Complex,
    /// Two real modes (overdamped).
    Real,
}

/// The rotations of one evaluation: `e^{iωτ}`, `e^{λ_k·τ}` and `|e^{λ_k·τ}|`.
#[derive(Clone, Copy, Debug)]
struct Rotations {
    drive: C64,
    modes: [C64; 2],
    decay: [f64; 2],
}

/// The part of the solution that depends on the equation alone, not on the start: the free
/// modes and the steady response `Z = Q − i·P` (see the module doc). A model whose segments
/// share an equation builds it once ([`Equation::new`]) and starts each segment's
/// [`Oscillator`] from it ([`Oscillator::start`]), leaving the square root, the divisions and
/// the refusal tests out of the per-segment work.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Equation {
    zeta: f64,
    omega: f64,
    w2: f64,
    modes: Modes,
    lambda: [C64; 2],
    /// `|λ_k|` (`Ω` for the complex mode).
    lambda_abs: [f64; 2],
    /// `Q − i·P`.
    z: C64,
    /// The drive's [`quarter_turns`] in `ω`.
    drive_turns: [f64; ORDERS],
    /// The free mode's [`quarter_turns`] in `Ω` where it does not decay (`ζ = 0`), zero
    /// otherwise.
    mode_turns: [f64; ORDERS],
    /// The fastest rate of the solution's terms, `max(ω, |λ_k|)`.
    rate: f64,
    /// `1/Ω²` and, for the complex mode, `1/Im λ`: the start's divisions as products.
    inv_w2: f64,
    inv_wd: f64,
    /// `|Z|·ω^j` (a rotation keeps the modulus) and `|λ_k|^j`: the envelopes but for the
    /// free modes' moduli, which depend on the start.
    z_env: [f64; ORDERS],
    lambda_pows: [[f64; ORDERS]; 2],
}

/// `Re(Y·(iw)^j·R) = s_j·Re(i^j·Y·R)` with the signed powers `s = [1, −w, −w², w³, w⁴, −w⁵]`:
/// `i^j·P` has the real part `P.re`, `−P.im`, `−P.re`, `P.im`, … in turn, so every derivative
/// of a term that only rotates is one product with the real or the imaginary part of `Y·R`.
fn quarter_turns(w: f64) -> [f64; ORDERS] {
    let mut s = [0.0; ORDERS];
    let mut p = 1.0;
    for (j, sj) in s.iter_mut().enumerate() {
        *sj = if j % 4 == 1 || j % 4 == 2 { -p } else { p };
        p *= w;
    }
    s
}

/// `a·r^j` for `j < ORDERS`.
fn powers(a: f64, r: f64) -> [f64; ORDERS] {
    let mut out = [a; ORDERS];
    for j in 1..ORDERS {
        out[j] = out[j - 1] * r;
    }
    out
}

/// `Re(i^j·P)` up to its sign (the sign is in [`quarter_turns`]): `P.re` for even `j`, `P.im`
/// for odd.
#[inline(always)]
fn turned_part(p: C64, j: usize) -> f64 {
    if j.is_multiple_of(2) {
        p.re
    } else {
        p.im
    }
}

impl Equation {
    /// The equation `u'' + 2ζu' + Ω²u = A·sin(ωt + φ) + B` (any `φ`, `B`); `None` for the
    /// degenerate cases listed in the module doc.
    pub fn new(zeta: f64, big_omega: f64, a: f64, omega: f64) -> Option<Self> {
        let w2 = big_omega * big_omega;
        // Also refuses NaN.
        if big_omega.is_nan() || big_omega <= 0.0 || zeta.is_nan() || zeta < 0.0 {
            return None;
        }
        if big_omega < MIN_FREQUENCY_RATIO * omega {
            return None; // a spring too soft for its drive: the constant part B/Ω² cancels
        }
        let disc = zeta * zeta - w2;
        if disc.abs() < 1e-6 * w2 {
            return None; // near-critical damping: the two modes merge
        }
        let detune = w2 - omega * omega;
        let d = detune * detune + (2.0 * zeta * omega).powi(2);
        if d * MAX_AMPLIFICATION * MAX_AMPLIFICATION < w2 * w2 {
            return None; // near resonance: the closed form would cancel huge terms
        }
        let p = a * detune / d;
        let q = -a * 2.0 * zeta * omega / d;
        let (modes, lambda, lambda_abs) = if disc < 0.0 {
            let wd = (-disc).sqrt();
            (
                Modes::Complex,
                [C64::new(-zeta, wd), C64::default()],
                [big_omega, 0.0],
            )
        } else {
            let s = disc.sqrt();
            // r1 = −ζ + s computed without cancellation.
            let r1 = -w2 / (zeta + s);
            let r2 = -zeta - s;
            (
                Modes::Real,
                [C64::real(r1), C64::real(r2)],
                [r1.abs(), r2.abs()],
            )
        };
        let mode_turns = if modes == Modes::Complex && zeta == 0.0 {
            quarter_turns(lambda[0].im)
        } else {
            [0.0; ORDERS]
        };
        Some(Equation {
            zeta,
            omega,
            w2,
            modes,
            lambda,
            lambda_abs,
            z: C64::new(q, -p),
            drive_turns: quarter_turns(omega),
            mode_turns,
            rate: omega.max(lambda_abs[0]).max(lambda_abs[1]),
            inv_w2: 1.0 / w2,
            inv_wd: if modes == Modes::Complex {
                1.0 / lambda[0].im
            } else {
                0.0
            },
            z_env: powers(C64::new(q, -p).abs(), omega),
            lambda_pows: lambda_abs.map(|r| powers(1.0, r)),
        })
    }
}

/// Closed-form forced, damped linear oscillator on `t ≥ t0` (see the module doc).
///
/// The drive's phase at the start is folded into the steady response, so that an evaluation
/// needs only the rotations `e^{iωτ}` and `e^{iω_d·τ}` of the time `τ = t − t0` since the
/// segment began: both arguments are moderate (a segment lasts a fraction of a period), and
/// they are computed together ([`crate::trig::sin_cos2`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Oscillator {
    t0: f64,
    omega: f64,
    /// `e^{iθ(t0)}`.
    e_theta0: C64,
    modes: Modes,
    lambda: [C64; 2],
    /// `Y_k·λ_k^j`; of an undamped mode only `j = 0, 1` (its other orders come from
    /// `mode_turns`, and the rest of the row is not read).
    y_pow: [[C64; ORDERS]; 2],
    /// `|Y_k|·|λ_k|^j`.
    y_env: [[f64; ORDERS]; 2],
    /// `Z·e^{iθ(t0)}·(iω)^j` for `j = 0, 1`: the steady response in the rotation `e^{iωτ}`
    /// (its other orders come from `drive_turns`).
    z_pow: [C64; 2],
    /// [`Equation`]'s `drive_turns` and `mode_turns`: the derivatives of the terms that only
    /// rotate, from their values alone.
    drive_turns: [f64; ORDERS],
    mode_turns: [f64; ORDERS],
    /// `|Z|·ω^j`.
    z_env: [f64; ORDERS],
    /// The derivative bounds `|Z|·ω^j + |Y|·Ω^j` where no mode decays: the same at all times.
    /// (`y_env`, `z_env` are set only where a mode decays, `rest_bound` only where none does.)
    rest_bound: [f64; ORDERS],
    /// The moduli `|Z|`, `|Y_0|`, `|Y_1|` of the terms at the start and their rates `ω`,
    /// `|λ_0|`, `|λ_1|`: the high orders' bounds ([`Oscillator::high_bounds`]).
    moduli: [f64; 3],
    rates: [f64; 3],
    /// No mode decays (a frozen coordinate, or the complex mode with `ζ = 0`).
    undamped: bool,
    /// The fastest rate of the solution's terms, `max(ω, |λ_k|)` (0 when frozen).
    rate: f64,
    uc: f64,
    /// `Ω²`, `2ζ`, `B` and the initial state, for the energy identity.
    w2: f64,
    two_zeta: f64,
    b: f64,
    u0: f64,
    w0: f64,
}

impl Oscillator {
    /// The solution of `u'' + 2ζu' + Ω²u = A·sin(ωt + φ) + B` from `u(t0) = u0`,
    /// `u'(t0) = w0`; `None` for the degenerate cases listed in the module doc.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        zeta: f64,
        big_omega: f64,
        a: f64,
        omega: f64,
        phi: f64,
        b: f64,
        t0: f64,
        u0: f64,
        w0: f64,
    ) -> Option<Self> {
        let eq = Equation::new(zeta, big_omega, a, omega)?;
        let mut osc = Oscillator::default();
        osc.start(&eq, crate::trig::sin_cos(omega * t0 + phi), b, t0, u0, w0);
        Some(osc)
    }

    /// The solution of `eq` with the constant forcing `b` from `u(t0) = u0`, `u'(t0) = w0`, in
    /// place (no copy of the solution); `phase` is `(sin θ(t0), cos θ(t0))` of the drive's phase
    /// `θ = ω·t + φ` at the start.
    #[inline]
    pub fn start(&mut self, eq: &Equation, phase: (f64, f64), b: f64, t0: f64, u0: f64, w0: f64) {
        let (omega, zeta, w2) = (eq.omega, eq.zeta, eq.w2);
        let (s0, c0) = phase;
        let e_theta0 = C64::new(c0, s0);
        // u_p = Re(Z·e^{iθ}) with Z = Q − i·P, here in the rotation e^{iωτ}.
        let z = eq.z * e_theta0;
        let uc = b * eq.inv_w2;
        let (y0, dy0) = (u0 - z.re - uc, w0 + omega * z.im);
        let lambda = eq.lambda;
        let y = match eq.modes {
            Modes::Complex => [C64::new(y0, -(dy0 + zeta * y0) * eq.inv_wd), C64::default()],
            _ => {
                let (r1, r2) = (lambda[0].re, lambda[1].re);
                let c1 = (dy0 - r2 * y0) / (r1 - r2);
                [C64::real(c1), C64::real(y0 - c1)]
            }
        };
        self.t0 = t0;
        self.omega = omega;
        self.e_theta0 = e_theta0;
        self.modes = eq.modes;
        self.lambda = lambda;
        self.uc = uc;
        self.w2 = w2;
        self.two_zeta = 2.0 * zeta;
        self.b = b;
        self.u0 = u0;
        self.w0 = w0;
        // The powers `Y_k·λ_k^j`, `Z·(iω)^j` and their moduli; the moduli are kept as the
        // envelopes of the decaying modes or, where none decays, summed once into the bounds.
        // Of the terms that only rotate (the drive's; an undamped mode's, λ = iΩ) the powers
        // beyond the first are quarter turns, which `drive_turns` and `mode_turns` apply.
        self.undamped = eq.modes == Modes::Complex && lambda[0].re == 0.0;
        self.rate = eq.rate;
        self.drive_turns = eq.drive_turns;
        self.mode_turns = eq.mode_turns;
        let mut y_env = [[0.0; ORDERS]; 2];
        self.moduli = [eq.z_env[0], 0.0, 0.0];
        self.rates = [omega, eq.lambda_abs[0], eq.lambda_abs[1]];
        for k in 0..self.mode_count() {
            let lam = lambda[k];
            let modulus = y[k].abs();
            self.moduli[1 + k] = modulus;
            for (e, p) in y_env[k].iter_mut().zip(&eq.lambda_pows[k]) {
                *e = modulus * p;
            }
            if self.undamped {
                self.y_pow[k][0] = y[k];
                self.y_pow[k][1] = y[k].times_i(lam.im);
            } else {
                let mut yp = y[k];
                for p in &mut self.y_pow[k] {
                    *p = yp;
                    yp = yp * lam;
                }
            }
        }
        self.z_pow = [z, z.times_i(omega)];
        let z_env = eq.z_env;
        if self.undamped {
            self.rest_bound = z_env;
            for j in 0..ORDERS {
                self.rest_bound[j] += y_env[0][j];
            }
        } else {
            self.z_env = z_env;
            self.y_env = y_env;
        }
    }

    /// A relative coordinate frozen at `u0` (a stuck contact), keeping the drive's phase.
    pub fn frozen(u0: f64, omega: f64, phi: f64, t0: f64) -> Self {
        let mut osc = Oscillator::default();
        osc.set_frozen(u0, omega, crate::trig::sin_cos(omega * t0 + phi), t0);
        osc
    }

    /// [`Oscillator::frozen`] in place, given `phase = (sin θ(t0), cos θ(t0))` as in
    /// [`Oscillator::start`].
    #[inline]
    pub fn set_frozen(&mut self, u0: f64, omega: f64, phase: (f64, f64), t0: f64) {
        let (s0, c0) = phase;
        self.t0 = t0;
        self.omega = omega;
        self.e_theta0 = C64::new(c0, s0);
        self.modes = Modes::None;
        self.lambda = [C64::default(); 2];
        self.y_pow = [[C64::default(); ORDERS]; 2];
        self.y_env = [[0.0; ORDERS]; 2];
        self.z_pow = [C64::default(); 2];
        self.drive_turns = [0.0; ORDERS];
        self.mode_turns = [0.0; ORDERS];
        self.z_env = [0.0; ORDERS];
        self.rest_bound = [0.0; ORDERS];
        self.moduli = [0.0; 3];
        self.rates = [0.0; 3];
        self.undamped = true;
        self.rate = 0.0;
        self.uc = u0;
        self.w2 = 0.0;
        self.two_zeta = 0.0;
        self.b = 0.0;
        self.u0 = u0;
        self.w0 = 0.0;
    }

    /// Start time.
    pub fn t0(&self) -> f64 {
        self.t0
    }

    /// The fastest rate of the solution's terms, `max(ω, |λ_k|)` in s⁻¹ (0 for a frozen
    /// coordinate): `|u^{(j)}| ≤ A·rate^j` with `A` the sum of the terms' amplitudes, the scale
    /// of Taylor remainders.
    pub fn rate(&self) -> f64 {
        self.rate
    }

    /// Bounds on `|u^{(j)}(t)|` for every `t ≥ t0` and the orders `j = 7..=10`:
    /// `|Z|·ω^j + Σ_k |Y_k|·|λ_k|^j`, since no mode grows (0 for a frozen coordinate).
    pub fn high_bounds(&self) -> [f64; 4] {
        let mut out = [0.0; 4];
        for (&a, &r) in self.moduli.iter().zip(&self.rates) {
            let r2 = r * r;
            let mut term = a * (r2 * r2) * (r2 * r);
            for o in &mut out {
                *o += term;
                term *= r;
            }
        }
        out
    }

    /// `e^{iωτ}`, `e^{λ_k·τ}` and `|e^{λ_k·τ}|`: the only transcendental functions any
    /// evaluation needs.
    #[inline(always)]
    fn rotations(&self, t: f64) -> Rotations {
        let tau = t - self.t0;
        let mut r = Rotations {
            drive: C64::real(1.0),
            modes: [C64::real(1.0); 2],
            decay: [1.0; 2],
        };
        if tau == 0.0 {
            return r;
        }
        match self.modes {
            Modes::None => {
                let (s, c) = crate::trig::sin_cos(self.omega * tau);
                r.drive = C64::new(c, s);
            }
            Modes::Complex => {
                let lam = self.lambda[0];
                let ([s, sd], [c, cd]) = crate::trig::sin_cos2([self.omega * tau, lam.im * tau]);
                r.drive = C64::new(c, s);
                // Undamped modes (the paper's μ = μ1 = 0) need no exponential.
                let decay = if lam.re == 0.0 {
                    1.0
                } else {
                    crate::math::exp(lam.re * tau)
                };
                r.decay[0] = decay;
                r.modes[0] = C64::new(decay * cd, decay * sd);
            }
            Modes::Real => {
                let (s, c) = crate::trig::sin_cos(self.omega * tau);
                r.drive = C64::new(c, s);
                for k in 0..2 {
                    r.decay[k] = crate::math::exp(self.lambda[k].re * tau);
                    r.modes[k] = C64::real(r.decay[k]);
                }
            }
        }
        r
    }

    /// Derivatives, their bounds and the drive's phase at `t ≥ t0`.
    #[inline]
    pub fn eval(&self, t: f64) -> OscState {
        self.state_from(&self.rotations(t))
    }

    #[inline]
    fn state_from(&self, r: &Rotations) -> OscState {
        let d = self.derivatives::<ORDERS>(r);
        let bound = if self.undamped {
            // Every |e^{λτ}| is 1: the bounds are those at the start.
            self.rest_bound
        } else {
            let mut bound = self.z_env;
            for k in 0..self.mode_count() {
                for j in 0..ORDERS {
                    bound[j] += self.y_env[k][j] * r.decay[k];
                }
            }
            bound
        };
        let e_theta = self.e_theta0 * r.drive;
        OscState {
            d,
            bound,
            sin: e_theta.im,
            cos: e_theta.re,
        }
    }

    /// Number of free modes.
    #[inline]
    fn mode_count(&self) -> usize {
        match self.modes {
            Modes::None => 0,
            Modes::Complex => 1,
            Modes::Real => 2,
        }
    }

    /// `u^{(j)}` for `j < J` (J ≤ [`ORDERS`]): the steady part, then each mode's, then the
    /// constant. Of the terms that only rotate (the drive's, an undamped mode's), every order
    /// comes from the product for `u` ([`quarter_turns`]) — except `u'` where it is the highest
    /// order asked for ([`Oscillator::motion`]), which takes its own product, as cheap and
    /// equal to round-off.
    #[inline(always)]
    fn derivatives<const J: usize>(&self, r: &Rotations) -> [f64; J] {
        let mut d = [0.0; J];
        let p = self.z_pow[0] * r.drive;
        for j in 0..J {
            d[j] = match j {
                0 => p.re,
                1 if J <= 2 => (self.z_pow[1] * r.drive).re,
                _ => self.drive_turns[j] * turned_part(p, j),
            };
        }
        let mut add_mode = |k: usize| {
            for j in 0..J {
                d[j] += (self.y_pow[k][j] * r.modes[k]).re;
            }
        };
        // One arm per mode count, so that each is straight-line code.
        match self.modes {
            Modes::None => {}
            Modes::Complex if self.undamped => {
                let q = self.y_pow[0][0] * r.modes[0];
                for j in 0..J {
                    d[j] += match j {
                        0 => q.re,
                        1 if J <= 2 => (self.y_pow[0][1] * r.modes[0]).re,
                        _ => self.mode_turns[j] * turned_part(q, j),
                    };
                }
            }
            Modes::Complex => add_mode(0),
            Modes::Real => {
                add_mode(0);
                add_mode(1);
            }
        }
        d[0] += self.uc;
        d
    }

    /// `u(t)` and `u'(t)` alone (no bounds, no drive phase): [`Oscillator::eval`]'s first two
    /// numbers, `u` the same, `u'` equal to round-off.
    #[inline]
    pub fn motion(&self, t: f64) -> [f64; 2] {
        self.derivatives(&self.rotations(t))
    }

    /// The state at `t` with the drive's work `∫ amplitude·sin θ · u' dt` and, if asked,
    /// `∫ u'² dt` since `t0`, sharing one set of rotations.
    pub fn eval_with_integrals(
        &self,
        t: f64,
        amplitude: f64,
        square: bool,
    ) -> (OscState, f64, f64) {
        let r = self.rotations(t);
        let (work, sq) = self.integrals(&r, t - self.t0, amplitude, square);
        (self.state_from(&r), work, sq)
    }

    /// The integrals of [`Oscillator::eval_with_integrals`] over `τ` given the rotations there.
    fn integrals(&self, r: &Rotations, tau: f64, amplitude: f64, square: bool) -> (f64, f64) {
        let terms = self.velocity_terms(r);
        let n = 1 + self.mode_count();
        // amplitude·sin θ = Re(−i·amplitude·e^{iθ0}·e^{iωτ}): the same rotation as term 0.
        let drive = (
            C64::new(0.0, -amplitude) * self.e_theta0,
            terms[0].1,
            terms[0].2,
        );
        let work = terms[..n]
            .iter()
            .map(|&term| product_integral(drive, term, tau))
            .sum();
        let mut sq = 0.0;
        if square {
            // The double sum is symmetric: the diagonal once, each pair twice.
            for i in 0..n {
                sq += product_integral(terms[i], terms[i], tau);
                for j in i + 1..n {
                    sq += 2.0 * product_integral(terms[i], terms[j], tau);
                }
            }
        }
        (work, sq)
    }

    /// [`Oscillator::motion`] at `t` and `∫ u'² dt` since `t0`, sharing one set of rotations.
    #[inline]
    pub fn motion_with_square(&self, t: f64) -> ([f64; 2], f64) {
        let r = self.rotations(t);
        let (_, sq) = self.integrals(&r, t - self.t0, 0.0, true);
        (self.derivatives(&r), sq)
    }

    /// The forcing's work per unit mass, `∫_{t0}^{t} A·sin θ·u' dt`, from the energy
    /// identity of the equation (multiply it by `u'` and integrate):
    ///
    /// ```text
    ///   ∫ A·sin θ·u' dt = [u'²/2 + Ω²·u²/2 − B·u]_{t0}^{t} + 2ζ·∫ u'² dt
    /// ```
    ///
    /// given `u(t)`, `u'(t)` and `∫ u'² dt` (needed only when damped). Exact for the closed
    /// form, and a few flops instead of the product integrals of
    /// [`Oscillator::drive_work`] (which a test checks it against).
    #[inline]
    pub fn forcing_work(&self, u: f64, w: f64, square: f64) -> f64 {
        let (u0, w0) = (self.u0, self.w0);
        0.5 * (w - w0) * (w + w0)
            + (u - u0) * (0.5 * self.w2 * (u + u0) - self.b)
            + self.two_zeta * square
    }

    /// The terms of `u'(t)` as `(amplitude, exponent, e^{exponent·τ})` in `τ = t − t0`:
    /// `u' = Σ Re(a·e^{s·τ})`.
    fn velocity_terms(&self, r: &Rotations) -> [(C64, C64, C64); 3] {
        let mut terms = [(C64::default(), C64::default(), C64::default()); 3];
        terms[0] = (self.z_pow[1], C64::new(0.0, self.omega), r.drive);
        for k in 0..2 {
            terms[k + 1] = (self.y_pow[k][1], self.lambda[k], r.modes[k]);
        }
        terms
    }

    /// `∫_{t0}^{t} amplitude·sin(ωs + φ) · u'(s) ds` (the work of a drive in phase with the forcing).
    pub fn drive_work(&self, t: f64, amplitude: f64) -> f64 {
        self.eval_with_integrals(t, amplitude, false).1
    }

    /// `∫_{t0}^{t} u'(s)² ds`.
    pub fn velocity_square_integral(&self, t: f64) -> f64 {
        self.eval_with_integrals(t, 0.0, true).2
    }
}

/// `∫₀^τ Re(α·e^{p·s})·Re(β·e^{q·s}) ds = ½·Re(αβ·E(p + q)) + ½·Re(αβ̄·E(p + q̄))`, each
/// term given as `(amplitude, exponent, e^{exponent·τ})` (`e^{q̄τ}` is the conjugate of `e^{qτ}`).
fn product_integral(
    (alpha, p, ep): (C64, C64, C64),
    (beta, q, eq): (C64, C64, C64),
    tau: f64,
) -> f64 {
    let same = (alpha * beta) * exp_integral_with(p + q, ep * eq, tau);
    let cross = (alpha * beta.conj()) * exp_integral_with(p + q.conj(), ep * eq.conj(), tau);
    0.5 * (same.re + cross.re)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Residual of the ODE and the initial conditions at a few times.
    fn check(zeta: f64, big: f64, a: f64, omega: f64, phi: f64, b: f64) {
        let (t0, u0, w0) = (0.3, 0.02, -0.5);
        let osc = Oscillator::new(zeta, big, a, omega, phi, b, t0, u0, w0).unwrap();
        let s = osc.eval(t0);
        assert!(
            (s.d[0] - u0).abs() < 1e-14 && (s.d[1] - w0).abs() < 1e-13,
            "{:?}",
            s.d
        );
        for k in 0..20 {
            let t = t0 + 0.037 * k as f64;
            let s = osc.eval(t);
            let forcing = a * (omega * t + phi).sin() + b;
            let res = s.d[2] + 2.0 * zeta * s.d[1] + big * big * s.d[0] - forcing;
            let scale = forcing.abs() + big * big * s.d[0].abs() + s.d[2].abs();
            assert!(
                res.abs() < 1e-12 * scale.max(1.0),
                "t = {t}: residual {res}"
            );
            // u''' from the differentiated ODE.
            let res3 = s.d[3] + 2.0 * zeta * s.d[2] + big * big * s.d[1]
                - a * omega * (omega * t + phi).cos();
            assert!(
                res3.abs() < 1e-11 * (scale * big).max(1.0),
                "t = {t}: residual {res3}"
            );
            for j in 1..ORDERS {
                assert!(s.d[j].abs() <= s.bound[j] * (1.0 + 1e-12), "bound {j}");
            }
        }
    }

    #[test]
    fn closed_form_satisfies_the_ode() {
        check(0.0, 20.0, 400.0, 30.0, 0.2, 1.6); // undamped, the paper's open mode
        check(0.5, 111.0, 4000.0, 30.0, 0.0, -3.0); // lightly damped, engaged
        check(30.0, 20.0, 400.0, 30.0, 1.0, 2.0); // overdamped
        check(3000.0, 20.0, 400.0, 30.0, 1.0, 2.0); // strongly overdamped (r1 → 0)
    }

    #[test]
    fn degenerate_cases_are_refused() {
        assert!(Oscillator::new(0.0, 0.0, 1.0, 3.0, 0.0, 0.0, 0.0, 0.0, 0.0).is_none());
        assert!(Oscillator::new(20.0, 20.0, 1.0, 3.0, 0.0, 0.0, 0.0, 0.0, 0.0).is_none());
        assert!(Oscillator::new(0.0, 20.0, 1.0, 20.0, 0.0, 0.0, 0.0, 0.0, 0.0).is_none());
        // Near resonance: refused within an amplification Ω²/|Ω² − ω² + 2iζω| of 10³, that is
        // |Ω² − ω²| < 10⁻³·Ω² undamped, and accepted beyond it; damping widens the margin.
        let w2 = 400.0;
        let drive = |detune: f64| (w2 * (1.0 - detune)).sqrt();
        for (zeta, detune, accepted) in [
            (0.0, 1.2e-6, false),
            (0.0, -9e-4, false),
            (0.0, 9e-4, false),
            (0.0, 1.1e-3, true),
            (0.0, -1.1e-3, true),
            (0.02, 0.0, true), // 2ζω = 0.8 > 0.4 = 10⁻³·Ω²
            (0.005, 0.0, false),
        ] {
            let eq = Equation::new(zeta, w2.sqrt(), 1.0, drive(detune));
            assert_eq!(eq.is_some(), accepted, "ζ = {zeta}, detuning {detune}");
        }
    }

    #[test]
    fn energy_identity_matches_the_product_integrals() {
        // Undamped, underdamped, overdamped; the forcing's work per unit mass both ways.
        for (zeta, big) in [(0.0, 20.0), (0.7, 40.0), (0.5, 111.0), (50.0, 20.0)] {
            let (a, b) = (400.0, -3.0);
            let osc = Oscillator::new(zeta, big, a, 30.0, 0.4, b, 0.1, 0.01, 0.3).unwrap();
            for t in [0.1, 0.1 + 1e-7, 0.13, 0.35, 0.9] {
                let ([u, w], sq) = osc.motion_with_square(t);
                let by_identity = osc.forcing_work(u, w, sq);
                let by_integral = osc.drive_work(t, a);
                assert!(
                    (by_identity - by_integral).abs() < 1e-12 * by_integral.abs().max(1.0),
                    "ζ = {zeta}, t = {t}: {by_identity} vs {by_integral}"
                );
            }
        }
        let frozen = Oscillator::frozen(0.02, 30.0, 0.0, 0.0);
        let s = frozen.eval(0.5);
        assert_eq!(frozen.forcing_work(s.d[0], s.d[1], 0.0), 0.0);
    }

    #[test]
    fn energy_integrals_match_quadrature() {
        // Composite Simpson on a fine grid of the closed form itself.
        for (zeta, big) in [(0.0, 20.0), (0.7, 40.0), (50.0, 20.0)] {
            let osc = Oscillator::new(zeta, big, 300.0, 30.0, 0.4, 5.0, 0.1, 0.01, 0.3).unwrap();
            let (t1, n) = (0.9, 20_000);
            let h = (t1 - 0.1) / n as f64;
            let (mut work, mut sq) = (0.0, 0.0);
            for i in 0..=n {
                let t = 0.1 + i as f64 * h;
                let s = osc.eval(t);
                let wgt = if i == 0 || i == n {
                    1.0
                } else if i % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                work += wgt * 7.0 * s.sin * s.d[1];
                sq += wgt * s.d[1] * s.d[1];
            }
            work *= h / 3.0;
            sq *= h / 3.0;
            assert!(
                (osc.drive_work(t1, 7.0) - work).abs() < 1e-9 * work.abs().max(1.0),
                "{zeta}"
            );
            assert!(
                (osc.velocity_square_integral(t1) - sq).abs() < 1e-9 * sq.max(1.0),
                "{zeta}"
            );
        }
    }
}
