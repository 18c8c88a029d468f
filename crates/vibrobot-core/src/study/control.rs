//! Speed control: the drive amplitude and frequency `(F, ω)` that move the robot at a target
//! speed — the paper's "changing speed through F and ω alone".
//!
//! A [`SpeedMap`] holds the steady speed and the mean power put in (`input_energy / t_end`: the
//! drive's work, or a coil's supply) of
//! every point of a [`Grid`] over `(F, ω)` (values by index, `lo + i·(hi − lo)/(n − 1)`). It
//! is computed once (a front end may compute the runs in parallel and cache the map: its
//! [`SpeedMap::key`] identifies the fixed parameters, the grid and the run options) and then
//! inverted:
//!
//! 1. the target's contour is found on the map's cell edges, where the speed between two
//!    neighbouring grid points crosses the target (linear interpolation along the edge);
//! 2. the crossings are ranked by the preference — least force, or least mean power
//!    (interpolated along the edge the same way);
//! 3. the best one is verified by simulating it. The speed map of a vibro-impact robot is not
//!    smooth (stick–slip and impact patterns change abruptly), so where the run misses the
//!    target by more than the tolerance, the crossing is refined along its edge by regula falsi
//!    (Illinois) on simulated speeds — both ends of the edge are simulated points of the map
//!    on either side of the target — and, failing that, the next crossing is tried.
//!
//! A target outside the map's range of speeds is out of reach: [`ControlError::OutOfReach`]
//! says what the reachable range is.

use thiserror::Error;

use crate::error::{FrontEnd, Num, ParamError, SimError};
use crate::robot::Params;
use crate::robots::simulate_measuring;
use crate::run::measure::MeasureSet;
use crate::run::RunOptions;
use crate::study::optimize::Range;
pub use crate::study::sweep::Axis;

/// Why a target speed cannot be reached.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ControlError {
    /// The target lies outside the speeds the map reaches.
    #[error("target speed {} m/s is out of reach: over F in [{}, {}] N and omega in [{}, {}] rad/s the steady speed ranges from {min:.4} to {max:.4} m/s", Num(*.target), Num(*.f_lo), Num(*.f_hi), Num(*.w_lo), Num(*.w_hi))]
    OutOfReach {
        /// The target, m/s.
        target: f64,
        /// Slowest speed on the map, m/s.
        min: f64,
        /// Fastest speed on the map, m/s.
        max: f64,
        /// Force range, N.
        f_lo: f64,
        /// Force range, N.
        f_hi: f64,
        /// Frequency range, rad/s.
        w_lo: f64,
        /// Frequency range, rad/s.
        w_hi: f64,
    },
    /// No verified run came within the tolerance of the target.
    #[error("no drive on the map was verified within {tolerance} of the target speed {target} m/s: the closest run, F = {force:.4} N, omega = {omega:.4} rad/s, gives {achieved:.4} m/s")]
    NotAchieved {
        /// The target, m/s.
        target: f64,
        /// The relative tolerance.
        tolerance: f64,
        /// Force of the closest run, N.
        force: f64,
        /// Frequency of the closest run, rad/s.
        omega: f64,
        /// Its steady speed, m/s.
        achieved: f64,
    },
    /// The target or the tolerance is not a usable number.
    #[error("{}", FrontEnd::Cli.bad_option(name, *value, expected))]
    BadInput {
        /// What it is (snake case; each front end spells it, [`FrontEnd::name`]).
        name: &'static str,
        /// The offending value.
        value: f64,
        /// What is allowed.
        expected: &'static str,
    },
    /// A range of the map names a parameter other than the drive's.
    #[error("range `{spec}`: control varies only the drive, `F` and `omega` (not `{key}`)")]
    NotADrive {
        /// The range as given.
        spec: String,
        /// The parameter it names.
        key: &'static str,
    },
    /// The same drive parameter is given two ranges.
    #[error("parameter `{key}` is varied twice")]
    RangeTwice {
        /// The key.
        key: &'static str,
    },
    /// A grid that cannot be used (a range outside the domain, too few or too many points).
    #[error(transparent)]
    Grid(ParamError),
    /// The run options do not fit the map's lowest frequency.
    #[error("at the lowest frequency of the map: {0}")]
    LowestFrequency(ParamError),
    /// The map holds no finished run that reaches the target's neighbourhood.
    #[error("the speed map holds no finished runs around the target speed")]
    EmptyMap,
    /// A verifying run failed.
    #[error(transparent)]
    Sim(#[from] SimError),
}

impl ControlError {
    /// The message with options spelled as `front` spells them.
    pub fn message(&self, front: FrontEnd) -> String {
        match self {
            ControlError::BadInput {
                name,
                value,
                expected,
            } => front.bad_option(name, *value, expected),
            ControlError::Grid(p) | ControlError::Sim(SimError::Param(p)) => p.message(front),
            ControlError::LowestFrequency(p) => {
                format!("at the lowest frequency of the map: {}", p.message(front))
            }
            other => other.to_string(),
        }
    }
}

/// The target speed and the tolerance of its verification, checked: a finite speed, a
/// relative tolerance in `(0, 1)`.
fn check_target(target: f64, tolerance: f64) -> Result<(), ControlError> {
    if !target.is_finite() {
        return Err(ControlError::BadInput {
            name: "target_speed",
            value: target,
            expected: "a finite speed in m/s",
        });
    }
    if !(tolerance > 0.0 && tolerance < 1.0) {
        return Err(ControlError::BadInput {
            name: "tolerance",
            value: tolerance,
            expected: "a relative tolerance in (0, 1)",
        });
    }
    Ok(())
}

/// The inputs of [`SpeedMap::control`] checked before the map is computed: the target and the
/// tolerance, and the run options at the map's lowest frequency (where the steady-speed window
/// holds the fewest periods), so that a front end refuses them at once rather than after the
/// map's runs.
pub fn check_inputs(
    base: &Params,
    grid: &Grid,
    options: &RunOptions,
    target: f64,
    tolerance: f64,
) -> Result<(), ControlError> {
    // The map is over the drive's amplitude and frequency: a robot without an amplitude
    // (rotors) has no map.
    if base.spec("F").is_none() {
        return Err(ControlError::Sim(SimError::Param(base.unknown("F"))));
    }
    options
        .validate(&grid.params(base, 0))
        .map_err(ControlError::LowestFrequency)?;
    // F and ω do not change the clock's resolution: the base decides it for the whole map.
    base.robot()
        .check(base)
        .map_err(|e| ControlError::Sim(SimError::Param(e)))?;
    check_target(target, tolerance)
}

/// The drive's ranges of a map where none is given: `F` from 0 to 300 N, `ω` from 10 to
/// 60 rad/s (the paper's Fig. 8 and Tables 1–2 lie inside).
pub const DEFAULT_RANGES: [(&str, f64, f64); 2] = [("F", 0.0, 300.0), ("omega", 10.0, 60.0)];

/// Candidates a front end tries (each verified, and refined along its edge) before giving up
/// ([`SpeedMap::control`]'s `tries`).
pub const TRIES: usize = 5;

/// The grid points per axis a map may have: at least 2, at most 1,000 (a million runs).
pub const POINTS: std::ops::RangeInclusive<usize> = 2..=1000;

/// A grid over the drive amplitude `F` (N) and frequency `ω` (rad/s): two evenly spaced axes
/// of the sweep's kind ([`Axis`]), so that a map's runs are those of `sweep` over the same
/// ranges.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    /// Amplitudes.
    pub force: Axis,
    /// Frequencies.
    pub omega: Axis,
}

impl Grid {
    /// A grid of `(lo, hi, points)` for `F` and for `ω`, checked: ranges inside the
    /// parameters' domains (`F ≥ 0`, `ω > 0`), `lo < hi`, at least 2 points per axis.
    pub fn new(force: (f64, f64, usize), omega: (f64, f64, usize)) -> Result<Grid, ParamError> {
        let axis = |key: &'static str, (lo, hi, points): (f64, f64, usize), lowest: f64| {
            let ok = lo.is_finite() && hi.is_finite() && lo >= lowest;
            if !ok || lo >= hi {
                return Err(ParamError::BadOption {
                    name: if key == "F" { "vary F" } else { "vary omega" },
                    value: lo,
                    expected: format!(
                        "a range LO:HI with {} <= LO < HI (got {lo}:{hi})",
                        if key == "F" { "0" } else { "0 <" },
                    ),
                });
            }
            if points < 2 {
                return Err(ParamError::BadOption {
                    name: "points",
                    value: points as f64,
                    expected: "at least 2 points per axis".to_string(),
                });
            }
            // Inside the domains checked above, which are those of every robot.
            Ok(Axis::new(&Params::default(), key, lo, hi, points as u64)
                .expect("a range checked against the drive's domains"))
        };
        Ok(Grid {
            force: axis("F", force, 0.0)?,
            omega: axis("omega", omega, f64::MIN_POSITIVE)?,
        })
    }

    /// The grid of `points` per axis over the drive's `ranges` (each of `F` and `omega` at
    /// most once; an axis without one keeps its [`DEFAULT_RANGES`] entry), checked as
    /// [`Grid::new`] checks, with `points` in [`POINTS`].
    pub fn of_ranges(ranges: &[Range], points: usize) -> Result<Grid, ControlError> {
        let [(_, f_lo, f_hi), (_, w_lo, w_hi)] = DEFAULT_RANGES;
        let mut force = (f_lo, f_hi, points);
        let mut omega = (w_lo, w_hi, points);
        for (i, r) in ranges.iter().enumerate() {
            if ranges[..i].iter().any(|o| o.key == r.key) {
                return Err(ControlError::RangeTwice { key: r.key });
            }
            let axis = match r.key {
                "F" => &mut force,
                "omega" => &mut omega,
                other => {
                    return Err(ControlError::NotADrive {
                        spec: r.to_string(),
                        key: other,
                    })
                }
            };
            (axis.0, axis.1) = (r.lo, r.hi);
        }
        if !POINTS.contains(&points) {
            return Err(ControlError::Grid(ParamError::BadOption {
                name: "points",
                value: points as f64,
                expected: format!(
                    "{} to {} grid points per axis",
                    POINTS.start(),
                    POINTS.end()
                ),
            }));
        }
        Grid::new(force, omega).map_err(ControlError::Grid)
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        (self.force.len() * self.omega.len()) as usize
    }

    /// Whether the grid has no points (never, for a checked grid).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// `(F, ω)` of point `index` (`index = j·nF + i`: F varies fastest).
    pub fn point(&self, index: usize) -> (f64, f64) {
        let nf = self.force.len() as usize;
        (
            self.force.value((index % nf) as u64),
            self.omega.value((index / nf) as u64),
        )
    }

    /// The parameters of point `index`: `base` with its `F` and `ω`.
    pub fn params(&self, base: &Params, index: usize) -> Params {
        let (force, omega) = self.point(index);
        Grid::drive_params(base, force, omega)
    }

    /// `base` driven with `F = force` and `ω = omega`.
    pub fn drive_params(base: &Params, force: f64, omega: f64) -> Params {
        let p = base.with("F", force).and_then(|p| p.with("omega", omega));
        p.expect("every robot has the drive's keys")
    }
}

/// What one run of the map measured.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapPoint {
    /// Steady speed, m/s (NaN: the run failed).
    pub speed: f64,
    /// Mean power put in, `input_energy / t_end` (the drive's work for a prescribed force, the
    /// supply's energy for a coil), W (NaN: the run failed).
    pub power: f64,
}

impl MapPoint {
    /// A point whose run failed (or was not made).
    pub const FAILED: MapPoint = MapPoint {
        speed: f64::NAN,
        power: f64::NAN,
    };

    /// Simulate one point ([`MapPoint::FAILED`] where the run fails).
    pub fn run(params: &Params, options: &RunOptions) -> MapPoint {
        MapPoint::simulate(params, options).unwrap_or(MapPoint::FAILED)
    }

    /// Simulate one point, taking only the measurements a point reads.
    fn simulate(params: &Params, options: &RunOptions) -> Result<MapPoint, SimError> {
        let set = MeasureSet::reading(["steady_speed", "input_energy", "t_end"]);
        let s = simulate_measuring(params, options, set)?;
        Ok(MapPoint {
            speed: s.steady_speed,
            power: s.input_energy / s.t_end,
        })
    }
}

/// Steady speed and mean power over a grid of `(F, ω)`.
#[derive(Clone, Debug, PartialEq)]
pub struct SpeedMap {
    /// The grid.
    pub grid: Grid,
    /// One entry per grid point, in [`Grid::point`] order.
    pub points: Vec<MapPoint>,
}

/// Which of the drives that reach the target to prefer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Prefer {
    /// The least drive amplitude `F` (then the least power).
    MinForce,
    /// The least mean power put in (then the least force).
    MinPower,
}

impl Prefer {
    /// The preference as a front end spells it: `min-force` or `min-power`.
    pub fn name(self) -> &'static str {
        match self {
            Prefer::MinForce => "min-force",
            Prefer::MinPower => "min-power",
        }
    }
}

/// A drive that the map predicts to reach the target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Candidate {
    /// Amplitude, N.
    pub force: f64,
    /// Frequency, rad/s.
    pub omega: f64,
    /// Interpolated steady speed, m/s.
    pub speed: f64,
    /// Interpolated mean power, W.
    pub power: f64,
    /// The grid points at the ends of its edge (equal for a grid point that is on target).
    pub edge: (usize, usize),
}

/// The drive chosen for a target, verified by a simulation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Solution {
    /// Amplitude, N.
    pub force: f64,
    /// Frequency, rad/s.
    pub omega: f64,
    /// The target, m/s.
    pub target: f64,
    /// The map's (interpolated) speed there, m/s.
    pub predicted_speed: f64,
    /// The steady speed of the verifying run, m/s.
    pub achieved_speed: f64,
    /// The mean power put in over the verifying run, W.
    pub power: f64,
    /// Verifying simulations made.
    pub simulations: usize,
}

impl Solution {
    /// The verifying run's miss, `(achieved − target)/|target|`; NaN for a zero target.
    pub fn relative_error(&self) -> f64 {
        if self.target == 0.0 {
            f64::NAN
        } else {
            (self.achieved_speed - self.target) / self.target.abs()
        }
    }
}

/// 64-bit FNV-1a over a sequence of numbers' bits: a stable key on every platform.
fn fnv1a(values: impl IntoIterator<Item = u64>) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for v in values {
        for b in v.to_le_bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    h
}

/// Version of the map's definition; part of the key, so that caches of an older definition
/// are not read.
const MAP_VERSION: u64 = 3;

impl SpeedMap {
    /// Compute the map, one run after another.
    pub fn compute(base: &Params, grid: Grid, options: &RunOptions) -> SpeedMap {
        SpeedMap::compute_with(base, grid, options, |n, run| (0..n).map(run).collect())
    }

    /// Compute the map with `evaluate`, which is given the number of points and the run of
    /// one point by its index, and returns the points in index order: a front end passes a
    /// parallel evaluator, and may count the points as they finish. The map is the same for
    /// every evaluator (each point is a function of its index).
    ///
    /// # Panics
    /// If `evaluate` returns other than one point per index.
    pub fn compute_with<E>(base: &Params, grid: Grid, options: &RunOptions, evaluate: E) -> SpeedMap
    where
        E: FnOnce(usize, &(dyn Fn(usize) -> MapPoint + Sync)) -> Vec<MapPoint>,
    {
        let run = |i: usize| MapPoint::run(&grid.params(base, i), options);
        let points = evaluate(grid.len(), &run);
        assert_eq!(points.len(), grid.len(), "one map point per grid index");
        SpeedMap { grid, points }
    }

    /// A key that changes with everything the map depends on: the parameters other than `F`
    /// and `ω`, the grid, the steady-speed window and the method.
    pub fn key(base: &Params, grid: &Grid, options: &RunOptions) -> u64 {
        let mut values = vec![MAP_VERSION];
        values.extend(base.robot().name().bytes().map(u64::from));
        for (spec, v) in base.iter() {
            if spec.key != "F" && spec.key != "omega" {
                values.push(v.to_bits());
            }
        }
        for axis in [&grid.force, &grid.omega] {
            values.extend([axis.first().to_bits(), axis.last().to_bits(), axis.len()]);
        }
        values.push(options.steady_periods.map_or(u64::MAX, u64::from));
        // The method's settings, through their debug text (all plain numbers and flags).
        values.extend(format!("{:?}", options.method).bytes().map(u64::from));
        fnv1a(values)
    }

    /// Slowest and fastest speed on the map (finished runs only).
    pub fn range(&self) -> Option<(f64, f64)> {
        let speeds = self
            .points
            .iter()
            .map(|p| p.speed)
            .filter(|s| s.is_finite());
        speeds.fold(None, |r, s| match r {
            None => Some((s, s)),
            Some((lo, hi)) => Some((lo.min(s), hi.max(s))),
        })
    }

    /// Bilinear interpolation of the map at `(F, ω)` inside the grid.
    pub fn interpolate(&self, force: f64, omega: f64) -> MapPoint {
        let g = &self.grid;
        let cell = |axis: &Axis, v: f64| {
            let points = axis.len() as usize;
            let u = (v - axis.first()) / (axis.last() - axis.first()) * (points - 1) as f64;
            let i = (u.floor().max(0.0) as usize).min(points - 2);
            (i, (u - i as f64).clamp(0.0, 1.0))
        };
        let ((i, s), (j, t)) = (cell(&g.force, force), cell(&g.omega, omega));
        let nf = g.force.len() as usize;
        let at = |i: usize, j: usize| self.points[j * nf + i];
        let mix = |f: fn(&MapPoint) -> f64| {
            (1.0 - t) * ((1.0 - s) * f(&at(i, j)) + s * f(&at(i + 1, j)))
                + t * ((1.0 - s) * f(&at(i, j + 1)) + s * f(&at(i + 1, j + 1)))
        };
        MapPoint {
            speed: mix(|p| p.speed),
            power: mix(|p| p.power),
        }
    }

    /// Every grid point whose speed is `target` and every place on the grid's edges where the
    /// speed crosses it, best first by `prefer`.
    pub fn candidates(&self, target: f64, prefer: Prefer) -> Vec<Candidate> {
        let g = &self.grid;
        let (nf, nw) = (g.force.len() as usize, g.omega.len() as usize);
        let usable = |p: &MapPoint| p.speed.is_finite() && p.power.is_finite();
        let mut out = Vec::new();
        // On target at a grid point.
        for (i, p) in self.points.iter().enumerate() {
            if usable(p) && p.speed == target {
                let (force, omega) = g.point(i);
                out.push(Candidate {
                    force,
                    omega,
                    speed: p.speed,
                    power: p.power,
                    edge: (i, i),
                });
            }
        }
        // Crossing an edge between two grid points, along F or along ω.
        for a in 0..self.points.len() {
            let (i, j) = (a % nf, a / nf);
            let along_f = (i + 1 < nf).then_some(a + 1);
            let along_w = (j + 1 < nw).then_some(a + nf);
            for b in [along_f, along_w].into_iter().flatten() {
                let (pa, pb) = (self.points[a], self.points[b]);
                let (da, db) = (pa.speed - target, pb.speed - target);
                if !(usable(&pa) && usable(&pb) && da * db < 0.0) {
                    continue;
                }
                let t = da / (da - db);
                let ((fa, wa), (fb, wb)) = (g.point(a), g.point(b));
                out.push(Candidate {
                    force: fa + t * (fb - fa),
                    omega: wa + t * (wb - wa),
                    speed: pa.speed + t * (pb.speed - pa.speed),
                    power: pa.power + t * (pb.power - pa.power),
                    edge: (a, b),
                });
            }
        }
        let key = |c: &Candidate| match prefer {
            Prefer::MinForce => (c.force, c.power),
            Prefer::MinPower => (c.power, c.force),
        };
        out.sort_by(|x, y| {
            let (kx, ky) = (key(x), key(y));
            kx.0.total_cmp(&ky.0)
                .then(kx.1.total_cmp(&ky.1))
                .then(x.omega.total_cmp(&y.omega))
        });
        out
    }

    /// The drive for `target`, preferring `prefer`, verified by simulation to within
    /// `tolerance` (relative to `|target|`; for a zero target, absolute in m/s). At most
    /// `tries` candidates are tried.
    pub fn control(
        &self,
        base: &Params,
        options: &RunOptions,
        target: f64,
        prefer: Prefer,
        tolerance: f64,
        tries: usize,
    ) -> Result<Solution, ControlError> {
        check_target(target, tolerance)?;
        let (min, max) = self.range().ok_or(ControlError::EmptyMap)?;
        if target < min || target > max {
            let g = &self.grid;
            return Err(ControlError::OutOfReach {
                target,
                min,
                max,
                f_lo: g.force.first(),
                f_hi: g.force.last(),
                w_lo: g.omega.first(),
                w_hi: g.omega.last(),
            });
        }
        let allowed = if target == 0.0 {
            tolerance
        } else {
            tolerance * target.abs()
        };
        let mut simulations = 0;
        let mut run = |force: f64, omega: f64| -> Result<MapPoint, ControlError> {
            simulations += 1;
            let p = Grid::drive_params(base, force, omega);
            Ok(MapPoint::simulate(&p, options)?)
        };
        let mut closest: Option<(f64, f64, MapPoint)> = None;
        for c in self.candidates(target, prefer).into_iter().take(tries) {
            let found = self.verify(&c, target, allowed, &mut run, &mut closest)?;
            if let Some((force, omega, point)) = found {
                return Ok(Solution {
                    force,
                    omega,
                    target,
                    predicted_speed: self.interpolate(force, omega).speed,
                    achieved_speed: point.speed,
                    power: point.power,
                    simulations,
                });
            }
        }
        let Some((force, omega, point)) = closest else {
            return Err(ControlError::EmptyMap);
        };
        Err(ControlError::NotAchieved {
            target,
            tolerance,
            force,
            omega,
            achieved: point.speed,
        })
    }

    /// Simulate candidate `c`; refine it along its edge while it misses the target. Returns
    /// the point that is within `allowed` of the target, if one is found.
    #[allow(clippy::type_complexity)]
    fn verify(
        &self,
        c: &Candidate,
        target: f64,
        allowed: f64,
        run: &mut impl FnMut(f64, f64) -> Result<MapPoint, ControlError>,
        closest: &mut Option<(f64, f64, MapPoint)>,
    ) -> Result<Option<(f64, f64, MapPoint)>, ControlError> {
        /// Simulations spent refining one crossing.
        const REFINE: usize = 12;
        let (a, b) = c.edge;
        let ((fa, wa), (fb, wb)) = (self.grid.point(a), self.grid.point(b));
        let at = |t: f64| (fa + t * (fb - fa), wa + t * (wb - wa));
        let mut note = |f: f64, w: f64, p: MapPoint| {
            let miss = (p.speed - target).abs();
            if closest.is_none_or(|(_, _, q)| miss < (q.speed - target).abs()) {
                *closest = Some((f, w, p));
            }
            miss <= allowed
        };
        let p = run(c.force, c.omega)?;
        if note(c.force, c.omega, p) {
            return Ok(Some((c.force, c.omega, p)));
        }
        if a == b {
            return Ok(None);
        }
        // Illinois regula falsi on t ∈ [0, 1], from the two simulated ends of the edge.
        let t_c = {
            let (dx, dw) = (fb - fa, wb - wa);
            if dx.abs() >= dw.abs() {
                (c.force - fa) / dx
            } else {
                (c.omega - wa) / dw
            }
        };
        let (mut t0, mut g0) = (0.0, self.points[a].speed - target);
        let (mut t1, mut g1) = (1.0, self.points[b].speed - target);
        let gc = p.speed - target;
        if gc * g0 < 0.0 {
            (t1, g1) = (t_c, gc);
        } else {
            (t0, g0) = (t_c, gc);
        }
        let mut side = 0i8;
        for _ in 0..REFINE {
            let t = if g1 != g0 {
                (t0 - g0 * (t1 - t0) / (g1 - g0)).clamp(t0.min(t1), t0.max(t1))
            } else {
                0.5 * (t0 + t1)
            };
            let (f, w) = at(t);
            let p = run(f, w)?;
            if note(f, w, p) {
                return Ok(Some((f, w, p)));
            }
            let g = p.speed - target;
            if g * g0 < 0.0 {
                (t1, g1) = (t, g);
                if side == 1 {
                    g0 *= 0.5;
                }
                side = 1;
            } else {
                (t0, g0) = (t, g);
                if side == -1 {
                    g1 *= 0.5;
                }
                side = -1;
            }
        }
        Ok(None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robots::simulate;

    /// A map of a known function: speed = F·ω/1000, power = F.
    fn plane() -> SpeedMap {
        let grid = Grid::new((0.0, 100.0, 11), (10.0, 50.0, 5)).unwrap();
        let points = (0..grid.len())
            .map(|i| {
                let (f, w) = grid.point(i);
                MapPoint {
                    speed: f * w / 1000.0,
                    power: f,
                }
            })
            .collect();
        SpeedMap { grid, points }
    }

    #[test]
    fn grid_values_are_computed_by_index_as_a_sweep_computes_them() {
        let g = Grid::new((0.1, 0.7, 7), (10.0, 60.0, 100)).unwrap();
        let a = &g.force;
        assert_eq!(a.value(0), 0.1);
        assert_eq!(a.value(6), 0.7);
        assert_eq!(a.value(3), 0.1 + 3.0 * ((0.7 - 0.1) / 6.0));
        // The runs of a map are those of `sweep --grid omega=10:60:100` (the two rules of
        // earlier versions differed in the last bit at 41 of the 98 interior values).
        let sweep = Axis::parse(&Params::default(), "omega=10:60:100").unwrap();
        assert!(g.omega.values().eq(sweep.values()));
        let g = plane().grid;
        assert_eq!(g.point(0), (0.0, 10.0));
        assert_eq!(g.point(12), (10.0, 20.0));
    }

    #[test]
    fn a_base_too_stiff_for_the_clock_is_refused_before_the_map() {
        let base = Params::default().with_values(&[("c1", 1e30)]).unwrap();
        let grid = Grid::of_ranges(&[], 5).unwrap();
        let e = check_inputs(&base, &grid, &RunOptions::default(), 0.02, 0.05).unwrap_err();
        assert!(
            matches!(
                e,
                ControlError::Sim(SimError::Param(ParamError::Combination { key: "c1", .. }))
            ),
            "{e}"
        );
    }

    #[test]
    fn a_map_is_the_same_for_any_order_of_evaluation() {
        // Short runs (0.3 s) of a 3 × 2 grid: the points computed last to first, as a parallel
        // evaluator may finish them, make the same map as one run after another.
        let base = Params::default().with_values(&[("t_end", 0.3)]).unwrap();
        let grid = Grid::new((50.0, 150.0, 3), (20.0, 40.0, 2)).unwrap();
        let options = RunOptions::default();
        let plain = SpeedMap::compute(&base, grid.clone(), &options);
        let reversed = SpeedMap::compute_with(&base, grid, &options, |n, run| {
            let mut points: Vec<MapPoint> = (0..n).rev().map(run).collect();
            points.reverse();
            points
        });
        assert_eq!(plain, reversed);
        assert!(plain.points.iter().all(|p| p.speed.is_finite()));
    }

    #[test]
    fn the_least_force_for_a_speed_is_at_the_highest_frequency() {
        // speed = F·ω/1000 = 1 m/s needs F = 1000/ω: least at ω = 50 (F = 20).
        let map = plane();
        let best = map.candidates(1.0, Prefer::MinForce)[0];
        assert!(
            (best.force - 20.0).abs() < 1e-12 && best.omega == 50.0,
            "{best:?}"
        );
        assert!((best.speed - 1.0).abs() < 1e-12);
        // Every candidate is on the contour F·ω = 1000 where it lies on a grid line.
        for c in map.candidates(1.0, Prefer::MinPower) {
            if c.omega.fract() == 0.0 && (c.omega - 10.0) % 10.0 == 0.0 {
                assert!((c.force * c.omega - 1000.0).abs() < 1e-9, "{c:?}");
            }
        }
        let p = map.interpolate(25.0, 30.0);
        assert!((p.speed - 0.75).abs() < 1e-12 && (p.power - 25.0).abs() < 1e-12);
        assert_eq!(map.range(), Some((0.0, 5.0)));
    }

    #[test]
    fn the_key_changes_with_what_the_map_depends_on() {
        let g = plane().grid;
        let p = Params::default();
        let o = RunOptions::default();
        let k = SpeedMap::key(&p, &g, &o);
        // F and ω are the map's axes: they do not count.
        let q = p.with_values(&[("F", 1.0), ("omega", 2.0)]).unwrap();
        assert_eq!(SpeedMap::key(&q, &g, &o), k);
        let r = p.with_values(&[("m", 0.3)]).unwrap();
        assert_ne!(SpeedMap::key(&r, &g, &o), k);
        let g2 = Grid::new((0.0, 100.0, 12), (10.0, 50.0, 5)).unwrap();
        assert_ne!(SpeedMap::key(&p, &g2, &o), k);
        let o2 = RunOptions {
            steady_periods: Some(3),
            ..o
        };
        assert_ne!(SpeedMap::key(&p, &g, &o2), k);
    }

    #[test]
    fn bad_grids_and_targets_are_refused() {
        let ax = |lo, hi, points| (lo, hi, points);
        assert!(Grid::new(ax(10.0, 5.0, 3), ax(10.0, 20.0, 3)).is_err());
        assert!(Grid::new(ax(-1.0, 5.0, 3), ax(10.0, 20.0, 3)).is_err());
        assert!(Grid::new(ax(0.0, 5.0, 3), ax(0.0, 20.0, 3)).is_err());
        assert!(Grid::new(ax(0.0, 5.0, 1), ax(10.0, 20.0, 3)).is_err());
        let map = plane();
        let p = Params::default();
        let o = RunOptions::default();
        let e = map
            .control(&p, &o, 6.0, Prefer::MinForce, 0.05, 3)
            .unwrap_err();
        assert!(
            matches!(
                e,
                ControlError::OutOfReach {
                    min: 0.0,
                    max: 5.0,
                    ..
                }
            ),
            "{e}"
        );
        assert!(e.to_string().contains("from 0.0000 to 5.0000 m/s"), "{e}");
        let e = map
            .control(&p, &o, f64::NAN, Prefer::MinForce, 0.05, 3)
            .unwrap_err();
        assert!(e.to_string().contains("target-speed"), "{e}");
    }

    /// The paper's robot, 2 s runs, over F in [0, 300] N and ω in [10, 60] rad/s (21 × 21):
    /// the map reaches from −0.551 to +0.957 m/s (measured). Three targets inside are reached
    /// within 5 % by verified runs; one outside is refused with the range.
    #[test]
    fn reaches_targets_inside_the_map_and_refuses_one_outside() {
        let base = Params::default().with_values(&[("t_end", 2.0)]).unwrap();
        let options = RunOptions::default();
        let grid = Grid::new((0.0, 300.0, 21), (10.0, 60.0, 21)).unwrap();
        let map = SpeedMap::compute(&base, grid, &options);
        let (min, max) = map.range().unwrap();
        assert!(
            (min + 0.551).abs() < 1e-3 && (max - 0.957).abs() < 1e-3,
            "{min} {max}"
        );
        for (target, prefer) in [
            (-0.25, Prefer::MinForce),
            (0.05, Prefer::MinForce),
            (0.5, Prefer::MinPower),
        ] {
            let s = map
                .control(&base, &options, target, prefer, 0.05, 5)
                .unwrap();
            assert!(
                (s.achieved_speed - target).abs() <= 0.05 * target.abs(),
                "{target}: {s:?}"
            );
            // The achieved speed is that of a plain run at the chosen point.
            let p = base
                .with_values(&[("F", s.force), ("omega", s.omega)])
                .unwrap();
            let again = simulate(&p, &options).unwrap();
            assert_eq!(again.steady_speed, s.achieved_speed);
        }
        let e = map
            .control(&base, &options, 1.5, Prefer::MinForce, 0.05, 5)
            .unwrap_err();
        assert!(matches!(e, ControlError::OutOfReach { .. }), "{e}");
    }

    #[test]
    fn a_grid_of_ranges_keeps_the_defaults_it_is_not_given_and_refuses_the_rest() {
        let range = |s: &str| Range::parse(&Params::default(), s).unwrap();
        let g = Grid::of_ranges(&[range("omega=20:40")], 5).unwrap();
        assert_eq!(
            (g.force.first(), g.force.last(), g.force.len()),
            (0.0, 300.0, 5)
        );
        assert_eq!(
            (g.omega.first(), g.omega.last(), g.omega.len()),
            (20.0, 40.0, 5)
        );
        let twice = Grid::of_ranges(&[range("F=1:2"), range("F=3:4")], 5).unwrap_err();
        assert_eq!(twice, ControlError::RangeTwice { key: "F" });
        let other = Grid::of_ranges(&[range("m=1:2")], 5).unwrap_err();
        assert!(
            matches!(other, ControlError::NotADrive { key: "m", .. }),
            "{other}"
        );
        for points in [1, 1001] {
            let e = Grid::of_ranges(&[], points).unwrap_err();
            assert!(e.to_string().contains("2 to 1000 grid points"), "{e}");
        }
        // The run options must fit the lowest frequency: 1 s at 10 rad/s holds one period.
        let base = Params::default().with_values(&[("t_end", 1.0)]).unwrap();
        let options = RunOptions {
            steady_periods: Some(4),
            ..RunOptions::default()
        };
        let g = Grid::of_ranges(&[], 5).unwrap();
        let e = check_inputs(&base, &g, &options, 0.05, 0.05).unwrap_err();
        assert!(matches!(e, ControlError::LowestFrequency(_)), "{e}");
        let e = check_inputs(&base, &g, &RunOptions::default(), f64::NAN, 0.05).unwrap_err();
        assert!(
            matches!(
                e,
                ControlError::BadInput {
                    name: "target_speed",
                    ..
                }
            ),
            "{e}"
        );
    }
}
