//! The paper's robot driven by an electromagnet (`electromagnetic`): the force on the body is
//! the magnet's pull, from a coil whose current is a state, fed by a voltage supply.
//!
//! # Equations
//!
//! The mechanics are the two-mass robot's ([`super::two_mass`], the paper's keys) with the
//! drive force `Fe` on the body (its reaction on the platform) replaced by the magnet's. The
//! magnet sits on the platform in front of the body, the armature on the body: the air gap is
//! `s = s0 − u` (`s0` with the body at `u = 0`), and it closes as the body swings forwards.
//! The coil's inductance follows the reluctance of a magnetic circuit with an air gap
//! (Woodson & Melcher, *Electromechanical Dynamics* I, 1968, §2.1: `L = L0/(1 + s/a)` for a
//! core with a gap; here with the leakage inductance `Linf` that remains with the gap wide
//! open):
//!
//! ```text
//!   L(s)  = Linf + L0·a/(a + s)               a = gap_scale
//!   G(s)  = −dL/ds = L0·a/(a + s)²            (> 0: L rises as the gap closes)
//!   L(s)·di/dt + R·i + (dL/ds)·ṡ·i = U(t)     ṡ = −w, so (dL/ds)·ṡ·i = G·w·i
//!   Fe    = ½·i²·G(s)                        on the body, forwards (towards the magnet)
//! ```
//!
//! The force is the coenergy's derivative `∂(½·L·i²)/∂u` at constant current. The supply is
//! `U(t) = F·wave(θ)` with the drive's amplitude `F` (V here), phase `θ = ω·t + ξ` and
//! `wave` 0: `sin θ`; 1: `max(0, sin θ)` (half-wave rectified, the usual mains-fed vibratory
//! drive: one pull per period); 2: a pulse train, 1 for the first `duty` of every period and 0
//! for the rest. The magnet only pulls: with a sine supply it pulls twice per period.
//!
//! # Energy
//!
//! `d/dt(½·L·i²) = U·i − R·i² − Fe·w`: the supply's energy `∫U·i` goes into the copper loss
//! `∫R·i²`, the magnetic field `½·L·i²` and the drive's work on the bodies `∫Fe·w`, which the
//! two-mass robot's balance takes from there. The state is the two-mass robot's seven
//! components and `[i, E_in, D_copper]`; the measurements' `input_energy` is `E_in`, the
//! stored energy includes the field's.
//!
//! # Modes and guards
//!
//! A mode is the two-mass robot's, the supply's state for a pulse train or a half-wave supply
//! (on until the phase reaches the pulse's or the half-wave's end, off until the next one:
//! guard 9, `θ_edge − θ ≥ 0`, an event at each edge; the half-wave is a pulse train of duty
//! ½ whose on-value is `sin θ`, so that its kinks at the zeros of `sin θ` are segment ends, not
//! corners an integrator steps across), and whether the armature has struck the magnet (guard 8, `s ≥ 0`): a run that
//! reaches `s = 0` ends there with an error naming t and the mode — the model does not
//! describe an armature pressed against its core. The segments are numeric (the force is not
//! a sine): `event` and `adaptive` are the same method here; time-stepping advances the
//! current by a midpoint step within each Moreau–Jean step.

use std::fmt;

use crate::error::ParamError;
use crate::params::{Domain, Group, ParamSpec};
use crate::robot::{Column, Params, Robot, StartKey, PAIR_START};
use crate::robots::two_mass::table::{Mechanics, PAPER_KEYS, T_END_KEY};
use crate::robots::two_mass::{self, TwoMass};
use crate::run::measure::{Energy, MobileRobot};
use crate::run::schedule::Leg;
use crate::run::RobotModel;
use vibrobot_hybrid::friction::{Contact, Law};
use vibrobot_hybrid::integrate::moreau_jean::MoreauJeanModel;
use vibrobot_hybrid::model::{Guards, HybridModel};

/// The two-mass robot's state size: its components come first.
const MECH: usize = two_mass::DIM;
/// State component: the coil's current, A.
pub const I: usize = MECH;
/// State component: the supply's electrical energy `∫U·i dt`, J.
pub const E_IN: usize = MECH + 1;
/// State component: the copper loss `∫R·i² dt`, J.
pub const COPPER: usize = MECH + 2;
/// State size.
pub const DIM: usize = MECH + 3;

/// Guard index: the air gap closes (the armature strikes the magnet).
pub const G_STRIKE: usize = 8;
/// Guard index: a pulse's edge.
pub const G_EDGE: usize = 9;

/// The supply's waveform.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wave {
    /// `sin θ`.
    Sine,
    /// `max(0, sin θ)`.
    HalfWave,
    /// 1 for the first `duty` of every period, 0 for the rest.
    Pulse,
}

const WAVES: &str = "one of 0 (sine), 1 (half-wave rectified sine), 2 (pulse train)";

/// The paper's keys with this robot's defaults and the amplitude `F` as a voltage.
const fn paper_keys() -> [ParamSpec; 18] {
    let mut out = [T_END_KEY; 18];
    let mut i = 0;
    while i < 18 {
        out[i] = PAPER_KEYS[i];
        i += 1;
    }
    // A stiffer stop than the paper's (its 3000 N/m lets the body swing 0.9 m past the gap,
    // through any magnet), and the supply's amplitude and frequency.
    out[3].default = 3e4;
    out[8] = ParamSpec::new(
        "F",
        "supply voltage amplitude",
        40.0,
        "V",
        Domain::NonNegative,
        Group::Drive,
    );
    out[9].default = 30.0;
    out
}

const PAPER_PART: [ParamSpec; 18] = paper_keys();

/// The coil's keys.
const COIL: [ParamSpec; 8] = [
    ParamSpec::new(
        "R",
        "coil resistance",
        10.0,
        "ohm",
        Domain::NonNegative,
        Group::Drive,
    ),
    ParamSpec::new(
        "L0",
        "coil inductance the air gap adds when closed (L = Linf + L0*a/(a + s))",
        0.5,
        "H",
        Domain::NonNegative,
        Group::Drive,
    ),
    ParamSpec::new(
        "Linf",
        "coil inductance with the air gap wide open (leakage)",
        0.05,
        "H",
        Domain::Positive,
        Group::Drive,
    ),
    ParamSpec::new(
        "gap_scale",
        "air-gap length a over which the inductance falls by half",
        0.005,
        "m",
        Domain::Positive,
        Group::Drive,
    ),
    ParamSpec::new(
        "s0",
        "air gap between armature and magnet with the body at u = 0",
        0.045,
        "m",
        Domain::Positive,
        Group::Drive,
    ),
    ParamSpec::new(
        "wave",
        "supply waveform: 0 sine, 1 half-wave rectified sine, 2 pulse train",
        1.0,
        "-",
        Domain::Choice {
            count: 3,
            names: WAVES,
        },
        Group::Drive,
    ),
    ParamSpec::new(
        "duty",
        "on fraction of each period of the pulse train",
        0.3,
        "-",
        Domain::UnitInterval,
        Group::Drive,
    ),
    ParamSpec::new(
        "i_0",
        "initial coil current",
        0.0,
        "A",
        Domain::Any,
        Group::Initial,
    ),
];

/// The start: the two-mass robot's, and the coil's current.
static START_KEYS: [StartKey; 5] = [
    PAIR_START[0],
    PAIR_START[1],
    PAIR_START[2],
    PAIR_START[3],
    StartKey::other("i_0"),
];

/// The table of `electromagnetic`.
pub static TABLE: [ParamSpec; 27] = table();

const fn table() -> [ParamSpec; 27] {
    let mut out = [T_END_KEY; 27];
    let mut i = 0;
    while i < 18 {
        out[i] = PAPER_PART[i];
        i += 1;
    }
    while i < 26 {
        out[i] = COIL[i - 18];
        i += 1;
    }
    out
}

/// The mechanics' values: the paper's keys only, the first 18 of [`TABLE`] (the coil's keys
/// follow them, and must not be read as a rear stop's).
fn mechanics(p: &Params) -> Mechanics {
    Mechanics::from_values(&p.values()[..PAPER_PART.len()], p.t_end())
}

/// The coil's values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coil {
    /// Resistance `R`, Ω.
    pub r: f64,
    /// Gap inductance `L0`, H.
    pub l0: f64,
    /// Leakage inductance `Linf`, H.
    pub l_inf: f64,
    /// Gap scale `a`, m.
    pub a: f64,
    /// Air gap at `u = 0`, m.
    pub s0: f64,
    /// Waveform.
    pub wave: Wave,
    /// Duty of the pulse train.
    pub duty: f64,
    /// The current at the start, A.
    pub i_0: f64,
}

impl Coil {
    /// By position in [`TABLE`].
    pub fn from_params(p: &Params) -> Coil {
        let v = p.values();
        debug_assert_eq!(v.len(), TABLE.len());
        Coil {
            r: v[18],
            l0: v[19],
            l_inf: v[20],
            a: v[21],
            s0: v[22],
            wave: match v[23] as u8 {
                0 => Wave::Sine,
                1 => Wave::HalfWave,
                _ => Wave::Pulse,
            },
            duty: v[24],
            i_0: v[25],
        }
    }

    /// Inductance at the gap `s`, H.
    #[inline]
    pub fn inductance(&self, s: f64) -> f64 {
        self.l_inf + self.l0 * self.a / (self.a + s)
    }

    /// `G = −dL/ds` at the gap `s`, H/m, and its derivative `dG/ds`.
    #[inline]
    pub fn pull(&self, s: f64) -> (f64, f64) {
        let d = self.a + s;
        let g = self.l0 * self.a / (d * d);
        (g, -2.0 * g / d)
    }
}

/// The supply's state in a mode: always on (sine, half-wave), or a pulse train on or off until
/// the drive's phase reaches `edge`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Supply {
    /// The waveform is continuous: no edges.
    Continuous,
    /// A pulse, until the phase reaches `edge`.
    On {
        /// The phase of the pulse's end, rad.
        edge: f64,
    },
    /// Between pulses, until the phase reaches `edge`.
    Off {
        /// The phase of the next pulse's start, rad.
        edge: f64,
    },
}

/// The discrete mode of `electromagnetic`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mode {
    /// The mechanics' mode.
    pub mech: two_mass::Mode,
    /// The supply's.
    pub supply: Supply,
    /// Whether the armature has struck the magnet (outside the model).
    pub struck: bool,
}

impl fmt::Display for Mode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.mech)?;
        match self.supply {
            Supply::Continuous => Ok(()),
            Supply::On { .. } => write!(f, ", supply on"),
            Supply::Off { .. } => write!(f, ", supply off"),
        }
    }
}

/// The model of `electromagnetic` over one leg of the drive (the supply's amplitude and
/// frequency).
#[derive(Clone, Debug)]
pub struct Electromagnetic {
    mech: TwoMass,
    coil: Coil,
    leg: Leg,
    period: f64,
    x0: [f64; MECH],
}

/// The mechanical part of a state.
#[inline]
fn mech_part(x: &[f64; DIM]) -> [f64; MECH] {
    let mut m = [0.0; MECH];
    m.copy_from_slice(&x[..MECH]);
    m
}

impl Electromagnetic {
    /// The model with the parameters `p` (of [`TABLE`]) and the supply over `leg`.
    pub fn new(p: &Params, leg: &Leg) -> Electromagnetic {
        let coil = Coil::from_params(p);
        let mech = mechanics(p);
        // The step bounds and error scales of the mechanics take the force scale of the
        // current F/(R + ω·L) at the gap s0, at twice the supply's frequency (i² pulls twice
        // per period of a sine).
        let omega = leg.omega.0.max(leg.omega.1);
        let amplitude = leg.force.0.max(leg.force.1);
        let current = amplitude / (coil.r + omega * coil.inductance(coil.s0));
        let force = 0.5 * current * current * coil.pull(coil.s0).0;
        let scale = Mechanics {
            force: force.max(1e-12),
            omega: 2.0 * omega,
            ..mech
        };
        Electromagnetic {
            mech: TwoMass::new(&scale),
            coil,
            leg: *leg,
            period: std::f64::consts::TAU / mech.omega,
            x0: TwoMass::new(&mech).initial_state(),
        }
    }

    /// The supply's voltage at `t` in `supply`, V.
    #[inline]
    pub fn voltage(&self, t: f64, supply: Supply) -> f64 {
        let amplitude = self.leg.force_at(t);
        let theta = self.leg.phase_at(t);
        amplitude
            * match (self.coil.wave, supply) {
                (Wave::Sine, _) => vibrobot_hybrid::math::sin(theta),
                // Within a half-wave `sin θ ≥ 0` up to its edges' round-off, a smooth segment.
                (Wave::HalfWave, Supply::On { .. }) => vibrobot_hybrid::math::sin(theta),
                (Wave::HalfWave, Supply::Continuous) => vibrobot_hybrid::math::sin(theta).max(0.0),
                (Wave::Pulse, Supply::On { .. }) => 1.0,
                (_, Supply::Off { .. }) => 0.0,
                (Wave::Pulse, Supply::Continuous) => f64::from(u8::from(self.pulse_on(theta))),
            }
    }

    /// Whether a pulse train is on at the phase `theta`.
    #[inline]
    fn pulse_on(&self, theta: f64) -> bool {
        let cycles = theta / std::f64::consts::TAU;
        cycles - cycles.floor() < self.duty()
    }

    /// The share of each period the supply is on: `duty` for a pulse train, ½ for a half-wave
    /// (on while `sin θ ≥ 0`).
    #[inline]
    fn duty(&self) -> f64 {
        if self.coil.wave == Wave::HalfWave {
            0.5
        } else {
            self.coil.duty
        }
    }

    /// The supply's state at `t` from the phase (a run's start).
    fn supply_at(&self, t: f64) -> Supply {
        if self.coil.wave == Wave::Sine {
            return Supply::Continuous;
        }
        let tau = std::f64::consts::TAU;
        let theta = self.leg.phase_at(t);
        let k = (theta / tau).floor();
        if self.pulse_on(theta) {
            Supply::On {
                edge: tau * (k + self.duty()),
            }
        } else {
            Supply::Off {
                edge: tau * (k + 1.0),
            }
        }
    }

    /// The air gap at `u`, m.
    #[inline]
    fn gap(&self, u: f64) -> f64 {
        self.coil.s0 - u
    }

    /// The current's rate at `(t, x)` with the relative velocity `w`, A/s.
    #[inline]
    fn current_rate(&self, voltage: f64, i: f64, u: f64, w: f64) -> f64 {
        let s = self.gap(u);
        let (g, _) = self.coil.pull(s);
        (voltage - self.coil.r * i - g * w * i) / self.coil.inductance(s)
    }

    /// The magnet's pull on the body, N.
    #[inline]
    fn pull_force(&self, i: f64, u: f64) -> f64 {
        0.5 * i * i * self.coil.pull(self.gap(u)).0
    }
}

impl HybridModel<DIM> for Electromagnetic {
    type Mode = Mode;

    fn rhs(&self, t: f64, x: &[f64; DIM], mode: Mode, dx: &mut [f64; DIM]) {
        let (i, u, w) = (x[I], x[two_mass::U], x[two_mass::W]);
        let fe = self.pull_force(i, u);
        let mut dm = [0.0; MECH];
        self.mech.rhs_driven(fe, &mech_part(x), mode.mech, &mut dm);
        dx[..MECH].copy_from_slice(&dm);
        let voltage = self.voltage(t, mode.supply);
        dx[I] = self.current_rate(voltage, i, u, w);
        dx[E_IN] = voltage * i;
        dx[COPPER] = self.coil.r * i * i;
    }

    fn guards(&self, t: f64, x: &[f64; DIM], dx: &[f64; DIM], mode: Mode, out: &mut Guards) {
        const OFF: f64 = f64::INFINITY;
        let (i, u, w) = (x[I], x[two_mass::U], x[two_mass::W]);
        let s = self.gap(u);
        let (g, dg) = self.coil.pull(s);
        // d/dt(½·i²·G(s)) with ṡ = −w.
        let fe = 0.5 * i * i * g;
        let dfe = i * dx[I] * g - 0.5 * i * i * dg * w;
        self.mech
            .guards_driven((fe, dfe), &mech_part(x), &mech_part(dx), mode.mech, out);
        while out.len < G_STRIKE {
            out.push(OFF, 0.0);
        }
        out.push(s, -w);
        let rate = -self.leg.omega_at(t);
        match mode.supply {
            Supply::Continuous => out.push(OFF, 0.0),
            Supply::On { edge } | Supply::Off { edge } => {
                out.push(edge - self.leg.phase_at(t), rate)
            }
        }
    }

    fn initial_mode(&self, t: f64, x: &mut [f64; DIM]) -> Mode {
        let fe = self.pull_force(x[I], x[two_mass::U]);
        let mut m = mech_part(x);
        let mech = self.mech.initial_mode_driven(|| fe, &mut m);
        x[..MECH].copy_from_slice(&m);
        Mode {
            mech,
            supply: self.supply_at(t),
            struck: self.gap(x[two_mass::U]) <= 0.0,
        }
    }

    fn transition(&self, _t: f64, x: &mut [f64; DIM], mode: Mode, guard: usize) -> Mode {
        match guard {
            G_STRIKE => Mode {
                struck: true,
                ..mode
            },
            G_EDGE => {
                let tau = std::f64::consts::TAU;
                let supply = match mode.supply {
                    Supply::On { edge } => Supply::Off {
                        edge: edge + tau * (1.0 - self.duty()),
                    },
                    Supply::Off { edge } => Supply::On {
                        edge: edge + tau * self.duty(),
                    },
                    Supply::Continuous => Supply::Continuous,
                };
                Mode { supply, ..mode }
            }
            mech_guard => {
                let fe = self.pull_force(x[I], x[two_mass::U]);
                let mut m = mech_part(x);
                let mech = self
                    .mech
                    .transition_driven(|| fe, &mut m, mode.mech, mech_guard);
                x[..MECH].copy_from_slice(&m);
                Mode { mech, ..mode }
            }
        }
    }

    fn max_step(&self, mode: Mode) -> f64 {
        self.mech.max_step(mode.mech)
    }

    fn abs_scale(&self) -> [f64; DIM] {
        let m = self.mech.abs_scale();
        let amplitude = self.leg.force.0.max(self.leg.force.1);
        let current = (amplitude / (self.coil.r + self.coil.inductance(self.coil.s0))).max(1e-9);
        let energy = m[two_mass::WORK].max(amplitude * current * self.period);
        let mut out = [0.0; DIM];
        out[..MECH].copy_from_slice(&m);
        out[I] = current;
        out[E_IN] = energy;
        out[COPPER] = energy;
        out
    }

    fn outside(&self, mode: Mode) -> Option<&'static str> {
        mode.struck
            .then_some("the armature struck the magnet (the air gap s0 - u closed)")
    }
}

vibrobot_hybrid::no_closed_form!(Electromagnetic, DIM);

impl MoreauJeanModel<DIM, 2> for Electromagnetic {
    fn split(&self, x: &[f64; DIM]) -> ([f64; 2], [f64; 2]) {
        self.mech.split(&mech_part(x))
    }
    fn join(&self, q: &[f64; 2], v: &[f64; 2], x: &mut [f64; DIM]) {
        let mut m = mech_part(x);
        self.mech.join(q, v, &mut m);
        x[..MECH].copy_from_slice(&m);
    }
    fn inverse_mass(&self) -> [[f64; 2]; 2] {
        self.mech.inverse_mass()
    }
    fn generalized_force(
        &self,
        t: f64,
        q: &[f64; 2],
        v: &[f64; 2],
        x: &[f64; DIM],
        h: f64,
    ) -> [f64; 2] {
        // Q_u = Fe − Fs, Q_x2 = 0 (the magnet and the springs are internal), as the two-mass
        // robot's with the magnet's pull at the midpoint current.
        let i_m = self.midpoint_current(t, q, v, x, h);
        [
            self.pull_force(i_m, q[0]) - self.mech.spring_force_at(q[0], v[0]),
            0.0,
        ]
    }
    fn friction_laws(&self, _t: f64) -> [Law; 2] {
        self.mech.friction_laws(_t)
    }
    fn accumulate(
        &self,
        t_m: f64,
        q_m: &[f64; 2],
        v_m: &[f64; 2],
        h: f64,
        friction_power: f64,
        x: &mut [f64; DIM],
    ) {
        // The same midpoint current as the step's force; the current advances by the midpoint
        // rule with the mechanics' midpoint values.
        let i_m = self.midpoint_current(t_m, q_m, v_m, x, h);
        let fe = self.pull_force(i_m, q_m[0]);
        let mut m = mech_part(x);
        self.mech
            .accumulate_driven(fe, q_m, v_m, h, friction_power, &mut m);
        x[..MECH].copy_from_slice(&m);
        let voltage = self.voltage(t_m, Supply::Continuous);
        x[I] += h * self.current_rate(voltage, i_m, q_m[0], v_m[0]);
        x[E_IN] += h * voltage * i_m;
        x[COPPER] += h * self.coil.r * i_m * i_m;
    }
    fn mode_from(&self, t: f64, q: &[f64; 2], contacts: [Contact; 2]) -> Mode {
        Mode {
            mech: self.mech.mode_from(t, q, contacts),
            supply: Supply::Continuous,
            struck: self.gap(q[0]) <= 0.0,
        }
    }
}

impl Electromagnetic {
    /// The current at a time-step's midpoint `t` (the step `h` from the state `x`), by a half
    /// Euler step with the midpoint's gap `q[0]` and the start's velocity `v[0]`.
    fn midpoint_current(&self, t: f64, q: &[f64; 2], v: &[f64; 2], x: &[f64; DIM], h: f64) -> f64 {
        let voltage = self.voltage(t, Supply::Continuous);
        x[I] + 0.5 * h * self.current_rate(voltage, x[I], q[0], v[0])
    }
}

impl MobileRobot<DIM> for Electromagnetic {
    fn platform_position(&self, x: &[f64; DIM]) -> f64 {
        self.mech.platform_position(&mech_part(x))
    }
    fn platform_velocity(&self, x: &[f64; DIM]) -> f64 {
        self.mech.platform_velocity(&mech_part(x))
    }
    fn relative_displacement(&self, x: &[f64; DIM]) -> f64 {
        x[two_mass::U]
    }
    fn relative_velocity(&self, x: &[f64; DIM]) -> f64 {
        x[two_mass::W]
    }
    fn platform_stuck(&self, mode: Mode) -> bool {
        self.mech.platform_stuck(mode.mech)
    }
    fn stop_engaged(&self, mode: Mode) -> bool {
        self.mech.stop_engaged(mode.mech)
    }
    fn energy(&self, t: f64, x: &[f64; DIM]) -> Energy {
        let e = self.mech.energy(t, &mech_part(x));
        let i = x[I];
        let magnetic = 0.5 * self.coil.inductance(self.gap(x[two_mass::U])) * i * i;
        Energy {
            elastic: e.elastic + magnetic,
            input: x[E_IN],
            copper_loss: x[COPPER],
            ..e
        }
    }
    fn period(&self) -> f64 {
        self.period
    }
}

/// The columns of `electromagnetic`'s trajectory: the two-mass robot's and the coil's.
pub static COLUMNS: [Column; 17] = {
    let mut out = [two_mass::COLUMNS[0]; 17];
    let mut k = 0;
    while k < 12 {
        out[k] = two_mass::COLUMNS[k];
        k += 1;
    }
    out[8] = Column::value("drive_force", "the magnet's pull Fe on the body", "N");
    out[12] = Column::value("voltage", "supply voltage U", "V");
    out[13] = Column::value("current", "coil current i", "A");
    out[14] = Column::value("gap", "air gap s = s0 - u", "m");
    out[15] = Column::value("inductance", "coil inductance L(s)", "H");
    out[16] = Column::value("input_power", "electrical power U*i from the supply", "W");
    out
};

impl RobotModel<DIM, 2> for Electromagnetic {
    fn driven(p: &Params, leg: &Leg) -> Self {
        Electromagnetic::new(p, leg)
    }
    fn initial_state(&self) -> [f64; DIM] {
        let mut x = [0.0; DIM];
        x[..MECH].copy_from_slice(&self.x0);
        x[I] = self.coil.i_0;
        x
    }
    fn start_values(&self, x: &[f64; DIM], out: &mut [f64]) {
        two_mass::start_values(x, out);
        out[4] = x[I];
    }
    fn mode_code(&self, mode: Mode) -> String {
        let code = mode.mech.code();
        match mode.supply {
            Supply::Continuous => code,
            Supply::On { .. } => code + "/on",
            Supply::Off { .. } => code + "/off",
        }
    }
    fn row(&self, t: f64, x: &[f64; DIM], mode: Mode, out: &mut Vec<f64>) {
        let fe = self.pull_force(x[I], x[two_mass::U]);
        let m = mech_part(x);
        let f = self.mech.forces_driven(fe, &m, mode.mech);
        let (u, i) = (x[two_mass::U], x[I]);
        let voltage = self.voltage(t, mode.supply);
        out.extend([
            m[two_mass::X2] + u,
            m[two_mass::V2] + m[two_mass::W],
            m[two_mass::X2],
            m[two_mass::V2],
            u,
            f.drive,
            f.spring,
            f.body_friction,
            f.ground_friction,
            voltage,
            i,
            self.gap(u),
            self.coil.inductance(self.gap(u)),
            voltage * i,
        ]);
    }
}

/// The robot `electromagnetic`.
pub struct ElectromagneticRobot;

/// `electromagnetic`.
pub static ELECTROMAGNETIC: ElectromagneticRobot = ElectromagneticRobot;

impl Robot for ElectromagneticRobot {
    fn name(&self) -> &'static str {
        "electromagnetic"
    }
    fn summary(&self) -> &'static str {
        "the paper's robot driven by an electromagnet: the coil's current is a state, fed by \
         a sine, half-wave rectified or pulsed supply of amplitude F volts (R, L0, Linf, \
         gap_scale, s0, wave, duty)"
    }
    fn table(&self) -> &'static [ParamSpec] {
        &TABLE
    }
    fn check(&self, p: &Params) -> Result<(), ParamError> {
        let m = mechanics(p);
        let coil = Coil::from_params(p);
        if m.x1_0 - m.x2_0 >= coil.s0 {
            return Err(ParamError::Combination {
                key: "s0",
                value: coil.s0,
                expected: format!(
                    "more than the body's initial offset x1_0 - x2_0 = {}: the armature \
                     would start at or past the magnet",
                    crate::error::Num(m.x1_0 - m.x2_0)
                ),
            });
        }
        // A pulse must span the clock's resolution at t_end, or its edges merge.
        let least = crate::params::RESOLUTION * crate::params::clock_step(p.t_end());
        let period = std::f64::consts::TAU / m.omega;
        if coil.wave == Wave::Pulse && coil.duty * period < least {
            return Err(ParamError::Combination {
                key: "duty",
                value: coil.duty,
                expected: format!(
                    "at least {}: a pulse of duty·2π/omega = {} s is shorter than \
                     {:e} steps of the run's clock at t_end",
                    crate::error::Sig(least / period),
                    crate::error::Sig(coil.duty * period),
                    crate::params::RESOLUTION
                ),
            });
        }
        m.check()
    }
    fn explicit_step_limit(&self, p: &Params) -> Option<crate::StepLimit> {
        // The mechanics' as the paper robot's, and the coil's current, advanced by the explicit
        // midpoint rule: on `L·i' = −R·i` that is stable while R·h/L < 2, at the least
        // inductance Linf (the gap wide open) the shortest.
        let mechanical = mechanics(p).explicit_step_limit();
        let coil = Coil::from_params(p);
        let electrical = 2.0 * coil.l_inf / coil.r; // infinite without resistance
        Some(if electrical < mechanical.dt {
            crate::StepLimit {
                dt: electrical,
                by: crate::Stiffest::Circuit {
                    inductance: coil.l_inf,
                    resistance: coil.r,
                },
            }
        } else {
            mechanical
        })
    }

    fn total_weight(&self, p: &Params) -> f64 {
        let m = mechanics(p);
        (m.m + m.big_m) * m.g
    }
    fn start_position(&self, p: &Params) -> f64 {
        mechanics(p).x2_0
    }
    fn columns(&self) -> &'static [Column] {
        &COLUMNS
    }
    fn start_keys(&self) -> &'static [StartKey] {
        &START_KEYS
    }
    fn words(&self) -> crate::robot::Words {
        crate::robot::Words {
            paper_figures: false,
            ..crate::robot::Words::TWO_MASS
        }
    }
}
