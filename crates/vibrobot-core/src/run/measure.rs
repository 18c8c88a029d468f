//! Measurements of a run: speeds, step and stroke, sticking, impacts, energy balance.
//!
//! [`Measure`] is an observer: it reads every piece and event as the integrator produces them
//! and keeps only a few numbers, so it costs no allocation and its memory does not grow with the
//! simulated time.

use vibrobot_hybrid::model::HybridModel;
use vibrobot_hybrid::observe::{Event, Flow, Observer, Piece};

/// Budget of the energy over a run, J.
///
/// A prescribed force is its own source: its work is the energy put in. An electromagnetic
/// drive is fed by its supply: the energy put in is electrical, part of it is lost in the
/// coil's resistance, part stored in its magnetic field, and the rest is the drive's work on
/// the bodies.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Energy {
    /// Kinetic energy.
    pub kinetic: f64,
    /// Energy stored in the springs and, for a coil, its magnetic field.
    pub elastic: f64,
    /// Work done by the drive on the bodies since the start.
    pub drive_work: f64,
    /// Energy put in since the start: the drive's work for a prescribed force, the supply's
    /// electrical energy for a coil.
    pub input: f64,
    /// Energy dissipated by friction since the start.
    pub friction_loss: f64,
    /// Energy dissipated by viscous damping since the start.
    pub damping_loss: f64,
    /// Energy dissipated in the coil's resistance since the start (0 without a coil).
    pub copper_loss: f64,
}

impl Energy {
    /// A budget whose drive is a prescribed force: the energy put in is the drive's work, and
    /// there is no coil.
    pub fn mechanical(
        kinetic: f64,
        elastic: f64,
        drive_work: f64,
        friction_loss: f64,
        damping_loss: f64,
    ) -> Energy {
        Energy {
            kinetic,
            elastic,
            drive_work,
            input: drive_work,
            friction_loss,
            damping_loss,
            copper_loss: 0.0,
        }
    }
}

/// What the measurements need to know of a mobile robot model.
pub trait MobileRobot<const N: usize>: HybridModel<N> {
    /// Platform (robot body) position, m.
    fn platform_position(&self, x: &[f64; N]) -> f64;
    /// Platform velocity, m/s.
    fn platform_velocity(&self, x: &[f64; N]) -> f64;
    /// Displacement of the exciting body relative to the platform, m.
    fn relative_displacement(&self, x: &[f64; N]) -> f64;
    /// Velocity of the exciting body relative to the platform, m/s.
    fn relative_velocity(&self, x: &[f64; N]) -> f64;
    /// Whether the platform is stuck to the ground in `mode`.
    fn platform_stuck(&self, mode: Self::Mode) -> bool;
    /// Whether the restricting spring (the impact stop) is engaged in `mode`.
    fn stop_engaged(&self, mode: Self::Mode) -> bool;
    /// Energy budget at a state.
    fn energy(&self, t: f64, x: &[f64; N]) -> Energy;
    /// Excitation period, s.
    fn period(&self) -> f64;
}

/// What a run measured (SI units).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Summary {
    /// Simulated time reached, s.
    pub t_end: f64,
    /// Final body position, m.
    pub x1_end: f64,
    /// Final body velocity, m/s.
    pub v1_end: f64,
    /// Final platform position, m.
    pub x2_end: f64,
    /// Final platform velocity, m/s.
    pub v2_end: f64,
    /// Mean platform speed `(x2(t_end) − x2(t0)) / (t_end − t0)`, m/s.
    pub mean_speed: f64,
    /// Mean platform speed over the last `steady_periods` whole excitation periods, m/s.
    pub steady_speed: f64,
    /// Number of excitation periods in the steady-speed window (0: the whole run was used).
    pub steady_periods: u32,
    /// Number of restricting-spring engagements (open → engaged, either stop).
    pub impacts: u64,
    /// Number of integration segments (mode intervals).
    pub segments: u64,
    /// Smallest relative displacement `x1 − x2`, m.
    pub min_rel_disp: f64,
    /// Largest relative displacement `x1 − x2`, m.
    pub max_rel_disp: f64,
    /// Fraction of the run during which the platform sticks to the ground.
    pub stick_fraction: f64,
    /// Work done by the drive, J.
    pub drive_work: f64,
    /// Energy lost to friction, J.
    pub friction_loss: f64,
    /// Energy lost to viscous damping, J.
    pub damping_loss: f64,
    /// Energy balance `(E_in − D_friction − D_damping − D_copper − ΔE) / |E_in|`, –.
    pub energy_residual: f64,
    /// Energy put in `E_in`: the drive's work for a prescribed force, the supply's electrical
    /// energy for a coil, J.
    pub input_energy: f64,
    /// Energy lost in a coil's resistance, J (0 without a coil).
    pub copper_loss: f64,
    /// The drive's share of the energy put in, `drive_work / input_energy` (1 for a prescribed
    /// force that does positive work, 0 where no energy was put in), –.
    pub drive_efficiency: f64,
}

impl Summary {
    /// Every measurement as `(name, value)`, in the order of [`MEASUREMENTS`]: the columns of
    /// sweep tables and the fields of JSON output.
    pub fn fields(&self) -> [(&'static str, Value); 20] {
        use Value::{Count, Real};
        [
            ("t_end", Real(self.t_end)),
            ("x1_end", Real(self.x1_end)),
            ("v1_end", Real(self.v1_end)),
            ("x2_end", Real(self.x2_end)),
            ("v2_end", Real(self.v2_end)),
            ("mean_speed", Real(self.mean_speed)),
            ("steady_speed", Real(self.steady_speed)),
            ("steady_periods", Count(self.steady_periods as u64)),
            ("impacts", Count(self.impacts)),
            ("segments", Count(self.segments)),
            ("min_rel_disp", Real(self.min_rel_disp)),
            ("max_rel_disp", Real(self.max_rel_disp)),
            ("stick_fraction", Real(self.stick_fraction)),
            ("drive_work", Real(self.drive_work)),
            ("friction_loss", Real(self.friction_loss)),
            ("damping_loss", Real(self.damping_loss)),
            ("energy_residual", Real(self.energy_residual)),
            ("input_energy", Real(self.input_energy)),
            ("copper_loss", Real(self.copper_loss)),
            ("drive_efficiency", Real(self.drive_efficiency)),
        ]
    }
}

/// Which of a run's measurements to take. The speeds, positions, counts and the stick fraction
/// are read off the run at no cost and always taken; two groups cost work of their own, and a
/// study that reads neither skips them (the motion, and so every measurement taken, is the
/// same bit for bit):
///
/// * the **extremes** `min_rel_disp`, `max_rel_disp`: each piece's interior extremum of the
///   relative displacement is located where its velocity changes sign;
/// * the **energy** balance (`drive_work`, `friction_loss`, `damping_loss`, `energy_residual`,
///   `input_energy`, `copper_loss`, `drive_efficiency`): its quadratures are carried through
///   every closed-form segment (a damped segment's `∫u'² dt` is the costly one: a third of a
///   damped run of the paper's robot).
///
/// A measurement not taken is NaN in the [`Summary`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MeasureSet {
    /// Take the extremes of the relative displacement.
    pub extremes: bool,
    /// Take the energy balance.
    pub energy: bool,
}

/// The measurements of the extremes group ([`MeasureSet::extremes`]).
const EXTREMES: [&str; 2] = ["min_rel_disp", "max_rel_disp"];

/// The measurements of the energy group ([`MeasureSet::energy`]).
const ENERGY: [&str; 7] = [
    "drive_work",
    "friction_loss",
    "damping_loss",
    "energy_residual",
    "input_energy",
    "copper_loss",
    "drive_efficiency",
];

impl MeasureSet {
    /// Every measurement (what a run reports to a user).
    pub const ALL: MeasureSet = MeasureSet {
        extremes: true,
        energy: true,
    };

    /// The measurements that cost nothing: speeds, positions, counts, the stick fraction.
    pub const MOTION: MeasureSet = MeasureSet {
        extremes: false,
        energy: false,
    };

    /// What it takes to read the measurements named `names` ([`MEASUREMENTS`]' names; other
    /// names need nothing).
    pub fn reading<'a>(names: impl IntoIterator<Item = &'a str>) -> MeasureSet {
        names.into_iter().fold(MeasureSet::MOTION, |set, name| {
            set.and(MeasureSet {
                extremes: EXTREMES.contains(&name),
                energy: ENERGY.contains(&name),
            })
        })
    }

    /// The measurements of both sets.
    pub fn and(self, other: MeasureSet) -> MeasureSet {
        MeasureSet {
            extremes: self.extremes || other.extremes,
            energy: self.energy || other.energy,
        }
    }

    /// Whether the measurement `name` is taken.
    pub fn takes(&self, name: &str) -> bool {
        (self.extremes || !EXTREMES.contains(&name)) && (self.energy || !ENERGY.contains(&name))
    }
}

impl Default for MeasureSet {
    fn default() -> Self {
        MeasureSet::ALL
    }
}

/// One measurement of a run: its name (the JSON field, the sweep column, the Python
/// attribute), meaning and unit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MeasurementSpec {
    /// Name.
    pub name: &'static str,
    /// What it measures.
    pub meaning: &'static str,
    /// SI unit, `-` for ratios and counts.
    pub unit: &'static str,
}

const fn m(name: &'static str, meaning: &'static str, unit: &'static str) -> MeasurementSpec {
    MeasurementSpec {
        name,
        meaning,
        unit,
    }
}

/// Every measurement, in the order of [`Summary::fields`]: the one table of their names and
/// units that every front end reads.
pub static MEASUREMENTS: [MeasurementSpec; 20] = [
    m("t_end", "simulated time", "s"),
    m("x1_end", "final body position", "m"),
    m("v1_end", "final body velocity", "m/s"),
    m("x2_end", "final platform position", "m"),
    m("v2_end", "final platform velocity", "m/s"),
    m("mean_speed", "mean platform speed", "m/s"),
    m("steady_speed", "steady platform speed", "m/s"),
    m("steady_periods", "periods in the steady window", "-"),
    m("impacts", "restricting-spring engagements", "-"),
    m("segments", "integration segments", "-"),
    m("min_rel_disp", "smallest x1 - x2", "m"),
    m("max_rel_disp", "largest x1 - x2", "m"),
    m(
        "stick_fraction",
        "fraction of time the platform sticks",
        "-",
    ),
    m("drive_work", "work of the drive", "J"),
    m("friction_loss", "friction loss", "J"),
    m("damping_loss", "damping loss", "J"),
    m("energy_residual", "energy balance residual", "-"),
    m(
        "input_energy",
        "energy put in (drive work, or a coil's electrical energy)",
        "J",
    ),
    m("copper_loss", "loss in a coil's resistance", "J"),
    m(
        "drive_efficiency",
        "drive work per energy put in (electrical to mechanical)",
        "-",
    ),
];

/// The measurement called `name`.
pub fn measurement(name: &str) -> Option<&'static MeasurementSpec> {
    MEASUREMENTS.iter().find(|m| m.name == name)
}

/// One measured value: a real number or a count.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    /// A real number (SI units).
    Real(f64),
    /// A count.
    Count(u64),
}

impl Value {
    /// The value as `f64`.
    pub fn as_f64(self) -> f64 {
        match self {
            Value::Real(v) => v,
            Value::Count(n) => n as f64,
        }
    }
}

impl std::fmt::Display for Value {
    /// Shortest text that reads back to the same number, a real as a float
    /// ([`crate::report::Real`]).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::Real(v) => write!(f, "{}", crate::report::Real(*v)),
            Value::Count(n) => write!(f, "{n}"),
        }
    }
}

/// Steady-speed window: the last `periods` excitation periods before `t_end`.
pub fn steady_window(
    t0: f64,
    t_end: f64,
    period: f64,
    periods: Option<u32>,
) -> Result<(f64, u32), u32> {
    let available = ((t_end - t0) / period + 1e-9).floor().max(0.0) as u32;
    let n = match periods {
        Some(n) if n > available || n == 0 => return Err(available),
        Some(n) => n,
        None => available / 2,
    };
    if n == 0 {
        return Ok((t0, 0));
    }
    Ok((t_end - n as f64 * period, n))
}

/// Observer that measures a run of a [`MobileRobot`].
pub struct Measure<'m, const N: usize, M> {
    model: &'m M,
    t0: f64,
    x2_start: f64,
    energy_start: f64,
    window_start: f64,
    window_periods: u32,
    x2_window: Option<f64>,
    impacts: u64,
    segments: u64,
    min_u: f64,
    max_u: f64,
    stuck_time: f64,
    set: MeasureSet,
    summary: Option<Summary>,
}

impl<'m, const N: usize, M: MobileRobot<N>> Measure<'m, N, M> {
    /// Measure a run whose steady-speed window starts at `window_start` and spans
    /// `window_periods` periods (from [`steady_window`]), taking the measurements of `set`.
    pub fn new(model: &'m M, window_start: f64, window_periods: u32, set: MeasureSet) -> Self {
        Measure {
            model,
            t0: 0.0,
            x2_start: 0.0,
            energy_start: 0.0,
            window_start,
            window_periods,
            x2_window: None,
            impacts: 0,
            segments: 0,
            min_u: f64::INFINITY,
            max_u: f64::NEG_INFINITY,
            stuck_time: 0.0,
            set,
            summary: None,
        }
    }

    /// The measurements, once the run has finished.
    pub fn summary(&self) -> Option<Summary> {
        self.summary
    }

    fn see_u(&mut self, x: &[f64; N]) {
        if !self.set.extremes {
            return;
        }
        let u = self.model.relative_displacement(x);
        self.min_u = self.min_u.min(u);
        self.max_u = self.max_u.max(u);
    }
}

impl<const N: usize, M: MobileRobot<N>> Observer<N, M::Mode> for Measure<'_, N, M> {
    fn start(&mut self, t: f64, x: &[f64; N], _mode: M::Mode) -> Flow {
        self.t0 = t;
        self.x2_start = self.model.platform_position(x);
        if self.set.energy {
            let e = self.model.energy(t, x);
            self.energy_start = e.kinetic + e.elastic;
        }
        self.segments = 1;
        if self.window_start <= t {
            self.x2_window = Some(self.x2_start);
        }
        self.see_u(x);
        Flow::Continue
    }

    fn piece<P: Piece<N>>(&mut self, mode: M::Mode, piece: &P) -> Flow {
        let (t0, t1) = (piece.t0(), piece.t1());
        if self.model.platform_stuck(mode) {
            self.stuck_time += t1 - t0;
        }
        if self.x2_window.is_none() && self.window_start <= t1 {
            let mut xw = [0.0; N];
            piece.eval_motion(self.window_start, &mut xw);
            self.x2_window = Some(self.model.platform_position(&xw));
        }
        self.see_u(piece.x1());
        // An extremum of u inside the piece is where the relative velocity changes sign. A piece
        // cut at a guard on w ends just past w = 0: that extremum is the end point, already seen.
        let (w0, w1) = (
            self.model.relative_velocity(piece.x0()),
            self.model.relative_velocity(piece.x1()),
        );
        // A piece that ends where w has just crossed zero (|w1| at round-off level, a piece cut
        // at the relative-velocity guard) has its extremum at the end, already seen: u there
        // differs from the extremum by w1²/(2|ẇ|), far below any resolution.
        if self.set.extremes && w0 * w1 < 0.0 && w1.abs() > 1e-9 * w0.abs() {
            let mut xs = [0.0; N];
            let w = |t: f64, xs: &mut [f64; N]| {
                piece.eval_motion(t, xs);
                self.model.relative_velocity(xs) * w0.signum()
            };
            let near_end = t1 - 1e-9 * (t1 - t0);
            if w(near_end, &mut xs) < 0.0 {
                let t_ext =
                    vibrobot_hybrid::event::locate(t0, w0.abs(), near_end, |t| w(t, &mut xs));
                piece.eval_motion(t_ext, &mut xs);
                self.see_u(&xs);
            }
        }
        Flow::Continue
    }

    fn event(&mut self, e: &Event<N, M::Mode>) -> Flow {
        self.segments += 1;
        if !self.model.stop_engaged(e.from) && self.model.stop_engaged(e.to) {
            self.impacts += 1;
        }
        Flow::Continue
    }

    fn finish(&mut self, t: f64, x: &[f64; N], _mode: M::Mode) {
        let m = self.model;
        let x2 = m.platform_position(x);
        let v2 = m.platform_velocity(x);
        let e = if self.set.energy {
            m.energy(t, x)
        } else {
            Energy::default()
        };
        let duration = t - self.t0;
        let mean_speed = if duration > 0.0 {
            (x2 - self.x2_start) / duration
        } else {
            0.0
        };
        let steady_speed = match self.x2_window {
            Some(xw) if self.window_periods > 0 && t > self.window_start => {
                (x2 - xw) / (t - self.window_start)
            }
            _ => mean_speed,
        };
        let balance = e.input
            - e.friction_loss
            - e.damping_loss
            - e.copper_loss
            - (e.kinetic + e.elastic - self.energy_start);
        let reference = e
            .input
            .abs()
            .max(self.energy_start.abs())
            .max(f64::MIN_POSITIVE);
        self.summary = Some(Summary {
            t_end: t,
            x1_end: x2 + m.relative_displacement(x),
            v1_end: v2 + m.relative_velocity(x),
            x2_end: x2,
            v2_end: v2,
            mean_speed,
            steady_speed,
            steady_periods: self.window_periods,
            impacts: self.impacts,
            segments: self.segments,
            min_rel_disp: self.min_u,
            max_rel_disp: self.max_u,
            stick_fraction: if duration > 0.0 {
                self.stuck_time / duration
            } else {
                0.0
            },
            drive_work: e.drive_work,
            friction_loss: e.friction_loss,
            damping_loss: e.damping_loss,
            energy_residual: balance / reference,
            input_energy: e.input,
            copper_loss: e.copper_loss,
            drive_efficiency: if e.input > 0.0 {
                e.drive_work / e.input
            } else {
                0.0
            },
        });
        let s = self.summary.as_mut().expect("just set");
        if !self.set.extremes {
            (s.min_rel_disp, s.max_rel_disp) = (f64::NAN, f64::NAN);
        }
        if !self.set.energy {
            for v in [
                &mut s.drive_work,
                &mut s.friction_loss,
                &mut s.damping_loss,
                &mut s.energy_residual,
                &mut s.input_energy,
                &mut s.copper_loss,
                &mut s.drive_efficiency,
            ] {
                *v = f64::NAN;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_set_reads_its_groups_and_takes_the_rest() {
        let names = MEASUREMENTS.map(|m| m.name);
        assert_eq!(MeasureSet::reading(names), MeasureSet::ALL);
        assert_eq!(
            MeasureSet::reading(["mean_speed", "steady_speed", "impacts"]),
            MeasureSet::MOTION
        );
        let energy = MeasureSet::reading(["input_energy"]);
        assert!(energy.energy && !energy.extremes);
        // Every group's names are measurements, and only ALL takes them all.
        for name in EXTREMES.iter().chain(&ENERGY) {
            assert!(names.contains(name), "{name}");
            assert!(!MeasureSet::MOTION.takes(name));
        }
        assert!(names.iter().all(|n| MeasureSet::ALL.takes(n)));
    }

    #[test]
    fn the_table_names_every_field_in_order() {
        let names: Vec<_> = Summary::default().fields().map(|(n, _)| n).to_vec();
        let table: Vec<_> = MEASUREMENTS.iter().map(|m| m.name).collect();
        assert_eq!(names, table);
    }
}
