//! Design optimization: the parameters, inside a box, whose run maximises (or minimises) a
//! measurement under constraints.
//!
//! The search ([`search`]) is generic over what it evaluates, so the same code that optimizes
//! the robot is tested on objectives with known optima:
//!
//! 1. a **Latin hypercube** of starting points (one point in each of `n` slices of every
//!    axis, slices paired at random by a small seeded [`SplitMix64`] generator), evaluated as one
//!    batch (a front end may evaluate it in parallel);
//! 2. **Nelder–Mead** runs (adaptive coefficients of Gao & Han 2012, points clamped to the box)
//!    that explore one basin each, to [`Settings::explore_xtol`] of the box, from the design's
//!    *leaders* (after multi-level single linkage, Rinnooy Kan & Timmer 1987): the points that
//!    no design point within two design spacings beats in both objective and violation — the
//!    best point first, then by the sum of their ranks in objective and in violation; a leader
//!    within half a spacing of an earlier run's optimum is skipped;
//! 3. a **polish**: the run that found the best point carried on to [`Settings::xtol`], then
//!    fresh small simplices at the best point while they improve it. A tenth of the budget is
//!    kept for it.
//!
//! The search stops when the budget is spent or the polish brings nothing more.
//!
//! Constraints are handled by the **feasibility-first** comparison of Deb (2000): a point that
//! satisfies every constraint beats one that does not; of two feasible points the better
//! objective wins; of two infeasible points the smaller total violation. Nelder–Mead needs only
//! comparisons, so it follows this order as it is, and a search that never finds a feasible
//! point ends at the least-violating one.
//!
//! [`Problem`] ties this to the simulator: varied parameters ([`Range`], `KEY=LO:HI`), an
//! [`Objective`] and [`Constraint`]s (`KEY<=VALUE`, `KEY>=VALUE`) over any [`Quantity`] of a run
//! (a parameter, a measurement of [`Summary::fields`], or a derived figure: `efficiency`,
//! `cost_of_transport`, `mean_power`).
//!
//! ```
//! use vibrobot_core::study::optimize::{Objective, Problem, Range, Settings};
//! use vibrobot_core::{Params, RunOptions};
//!
//! let base = Params::default().with_t_end(1.0);
//! let problem = Problem::new(
//!     base,
//!     vec![Range::parse(&base, "omega=20:60").unwrap()],
//!     Objective::parse("steady_speed", None).unwrap(),
//!     vec!["max_rel_disp<=0.5".parse().unwrap()],
//!     RunOptions::default(),
//! )
//! .unwrap();
//! let outcome = problem.solve(&Settings { budget: 40, ..Settings::default() }).unwrap();
//! assert!(outcome.trials.len() <= 40);
//! let best = outcome.best();
//! assert!(best.assessment.feasible());
//! ```

use std::fmt;
use std::str::FromStr;

use thiserror::Error;

use crate::error::{FrontEnd, Num, ParamError, SimError};
use crate::params::Domain;
use crate::robot::Params;
use crate::robots::{library_keys, library_spec};
use crate::robots::{simulate, simulate_measuring};
use crate::run::measure::MeasureSet;
use crate::run::measure::{Summary, Value};
use crate::run::RunOptions;

/// Why a search cannot be set up. Every variant names the part of the input to fix.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum OptimizeError {
    /// A range is not `KEY=LO:HI`, or its bounds are not numbers.
    #[error(
        "range `{spec}` must have the form KEY=LO:HI with numbers LO < HI (for example `F=50:300`)"
    )]
    RangeSyntax {
        /// The range as given.
        spec: String,
    },
    /// A range's bounds are equal or in the wrong order.
    #[error("range `{spec}` is {}: LO = {lo} must be below HI = {hi}", if lo == hi { "empty" } else { "inverted" })]
    EmptyRange {
        /// The range as given.
        spec: String,
        /// Lower bound.
        lo: f64,
        /// Upper bound.
        hi: f64,
    },
    /// A range's bound lies outside the parameter's domain.
    #[error("range `{spec}`: {source}")]
    RangeDomain {
        /// The range as given.
        spec: String,
        /// What the parameter allows.
        source: ParamError,
    },
    /// A range names a parameter that is not one of the model's.
    #[error("range `{spec}`: {source}")]
    RangeKey {
        /// The range as given.
        spec: String,
        /// The unknown key.
        source: ParamError,
    },
    /// The same parameter is varied twice.
    #[error("parameter `{key}` is varied twice")]
    DuplicateRange {
        /// The key.
        key: &'static str,
    },
    /// Nothing is varied.
    #[error("nothing to vary: give at least one range KEY=LO:HI")]
    NoRange,
    /// A name is neither a parameter, a measurement nor a derived figure.
    #[error("unknown quantity `{name}`{}; known: {}", context, known_quantities().join(", "))]
    UnknownQuantity {
        /// The name as given.
        name: String,
        /// Where it was used (e.g. " in constraint `x<=1`"), or empty.
        context: String,
    },
    /// The objective or a constraint names a parameter of another robot.
    #[error("{}`{name}` is not a parameter of the robot `{robot}`; its parameters: {}", constraint.as_ref().map_or(String::new(), |c| format!("constraint `{c}`: ")), known.join(", "))]
    NotOfRobot {
        /// The quantity's name.
        name: &'static str,
        /// The constraint that names it, or `None` for the objective.
        constraint: Option<String>,
        /// The robot's name.
        robot: &'static str,
        /// The robot's keys.
        known: Vec<&'static str>,
    },
    /// A constraint is not `KEY<=VALUE` or `KEY>=VALUE`.
    #[error("constraint `{spec}` must have the form KEY<=VALUE or KEY>=VALUE (for example `max_rel_disp<=0.05`)")]
    ConstraintSyntax {
        /// The constraint as given.
        spec: String,
    },
    /// A constraint's bound is not a finite number.
    #[error("constraint `{spec}`: bound `{bound}` is not a finite number")]
    ConstraintBound {
        /// The constraint as given.
        spec: String,
        /// The bound as written.
        bound: String,
    },
    /// The budget cannot pay for the search.
    #[error("budget of {budget} evaluations is too small: at least {least} are needed for {dim} varied parameter(s)")]
    Budget {
        /// The budget asked for.
        budget: usize,
        /// The least budget that works.
        least: usize,
        /// Number of varied parameters.
        dim: usize,
    },
    /// The budget is more than a search keeps.
    #[error("budget of {budget} evaluations is more than the {most} a search takes (its starting design compares every pair of its points)")]
    BudgetTooLarge {
        /// The budget asked for.
        budget: usize,
        /// [`MAX_BUDGET`].
        most: usize,
    },
    /// The evaluator stopped the search before its first evaluation (not an input error: a
    /// front end's interruption, see [`search`]).
    #[error("the search was interrupted before any simulation finished")]
    Interrupted,
    /// The size of the starting design is not usable.
    #[error("starting design of {initial} points is not usable with a budget of {budget}: expected 2..={budget}")]
    Initial {
        /// Points asked for.
        initial: usize,
        /// The budget.
        budget: usize,
    },
}

// ------------------------------------------------------------------------------- randomness

/// SplitMix64 (Steele, Lea & Flood 2014): a tiny, fast generator whose whole state is one
/// `u64`, so a search is reproduced exactly from its seed on every platform.
#[derive(Clone, Debug)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// Generator seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }

    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`, 53 random bits.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in `0..n` (n > 0), without modulo bias.
    pub fn below(&mut self, n: u64) -> u64 {
        let zone = u64::MAX - u64::MAX % n;
        loop {
            let r = self.next_u64();
            if r < zone {
                return r % n;
            }
        }
    }
}

/// `n` points of a Latin hypercube in `[0, 1)^dim`: along every axis, exactly one point in each
/// slice `[k/n, (k+1)/n)`, at a random place inside it.
pub fn latin_hypercube(n: usize, dim: usize, rng: &mut SplitMix64) -> Vec<Vec<f64>> {
    let mut points = vec![vec![0.0; dim]; n];
    let mut slices: Vec<usize> = (0..n).collect();
    for k in 0..dim {
        // Fisher–Yates.
        for i in (1..n).rev() {
            slices.swap(i, rng.below(i as u64 + 1) as usize);
        }
        for (point, &slice) in points.iter_mut().zip(&slices) {
            point[k] = (slice as f64 + rng.next_f64()) / n as f64;
        }
    }
    points
}

// ------------------------------------------------------------------------ the search itself

/// Whether larger or smaller is better.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sense {
    /// Larger is better.
    Maximize,
    /// Smaller is better.
    Minimize,
}

/// How one point fared: its objective and how far it is from satisfying the constraints.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Assessment {
    /// Value of the objective (NaN where undefined, e.g. a run that failed).
    pub objective: f64,
    /// Total constraint violation, `0` when every constraint holds, `+∞` for a run that failed.
    pub violation: f64,
}

impl Assessment {
    /// A point that could not be evaluated (the simulation failed).
    pub const FAILED: Assessment = Assessment {
        objective: f64::NAN,
        violation: f64::INFINITY,
    };

    /// Whether every constraint holds.
    pub fn feasible(&self) -> bool {
        self.violation == 0.0
    }

    /// Objective oriented so that smaller is better; an undefined one (NaN, or an infinite
    /// cost of transport) ranks last in either direction.
    fn score(&self, sense: Sense) -> f64 {
        if !self.objective.is_finite() {
            return f64::INFINITY;
        }
        match sense {
            Sense::Maximize => -self.objective,
            Sense::Minimize => self.objective,
        }
    }

    /// Feasibility first (Deb 2000): smaller violation wins, then the better objective.
    pub fn better_than(&self, other: &Assessment, sense: Sense) -> bool {
        let (va, vb) = (self.violation, other.violation);
        if va != vb {
            return va < vb;
        }
        self.score(sense) < other.score(sense)
    }
}

impl Sense {
    /// The direction as a front end spells it: `maximize` or `minimize`.
    pub fn name(self) -> &'static str {
        match self {
            Sense::Maximize => "maximize",
            Sense::Minimize => "minimize",
        }
    }
}

/// Points of a batch evaluated together by [`stoppable_batch`]: a stop loses at most the
/// unfinished points of one such chunk (a few milliseconds of runs per core).
pub const STOP_CHUNK: usize = 256;

/// A batch for [`search`] that a front end can stop (its Ctrl-C): `xs` evaluated in chunks of
/// [`STOP_CHUNK`] points, each by `evaluate` (a front end's parallel map, which returns `None`
/// for a point it skipped once `stopped()` holds); once stopped, the assessments of the points
/// before the first one left out — a prefix, which ends the search with every trial it made
/// but those of the last chunk's unfinished points.
pub fn stoppable_batch(
    xs: &[Vec<f64>],
    stopped: impl Fn() -> bool,
    mut evaluate: impl FnMut(&[Vec<f64>]) -> Vec<Option<Assessment>>,
) -> Vec<Assessment> {
    let mut out = Vec::with_capacity(xs.len());
    for chunk in xs.chunks(STOP_CHUNK) {
        if stopped() {
            break;
        }
        let assessed = evaluate(chunk);
        let complete = assessed.len() == chunk.len() && assessed.iter().all(Option::is_some);
        out.extend(assessed.into_iter().map_while(|a| a));
        if !complete {
            break;
        }
    }
    out
}

/// The largest budget a search takes: 100,000 evaluations. Its starting design (half the
/// budget by default) chooses the Nelder–Mead starts by comparing every pair of its points
/// (`O(n²)`): 50,000 points take a few seconds, ten times as many would take minutes.
pub const MAX_BUDGET: usize = 100_000;

/// Settings of a search.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// Most evaluations (simulations) the search may use. Default 1000.
    pub budget: usize,
    /// Seed of the starting design; the same seed gives the same search. Default 1.
    pub seed: u64,
    /// Points of the Latin hypercube; `None`: half the budget.
    pub initial: Option<usize>,
    /// Nelder–Mead runs that explore a basin end when their simplex fits in a cube of this
    /// side, as a fraction of each range. Default 1e-2.
    pub explore_xtol: f64,
    /// The run that polishes the best point ends when its simplex fits in a cube of this side,
    /// as a fraction of each range. Default 1e-6.
    pub xtol: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            budget: 1000,
            seed: 1,
            initial: None,
            explore_xtol: 1e-2,
            xtol: 1e-6,
        }
    }
}

/// Which part of the search produced a point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// The Latin-hypercube start.
    Initial,
    /// Nelder–Mead run number `k` (from 0).
    Local(u32),
}

impl fmt::Display for Phase {
    /// `initial`, or `local<k>` for Nelder–Mead run `k` (the `stage` column of a history).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Phase::Initial => write!(f, "initial"),
            Phase::Local(k) => write!(f, "local{k}"),
        }
    }
}

/// One evaluated point.
#[derive(Clone, Debug, PartialEq)]
pub struct Trial {
    /// The point, in the problem's coordinates (one value per range).
    pub x: Vec<f64>,
    /// How it fared.
    pub assessment: Assessment,
    /// Who asked for it.
    pub phase: Phase,
}

/// Everything a search evaluated, in order, and its best point.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// Every evaluation in the order made (its length is the number of evaluations).
    pub trials: Vec<Trial>,
    /// Index of the best trial (feasibility first).
    pub best: usize,
    /// Direction of the objective.
    pub sense: Sense,
    /// Number of Nelder–Mead runs started.
    pub local_runs: u32,
    /// Whether the evaluator stopped the search before its end (see [`search`]): the trials
    /// are those made until then.
    pub interrupted: bool,
}

impl Outcome {
    /// The best trial.
    pub fn best(&self) -> &Trial {
        &self.trials[self.best]
    }

    /// Number of evaluations whose simulation failed.
    pub fn failed(&self) -> usize {
        self.trials
            .iter()
            .filter(|t| t.assessment.violation == f64::INFINITY)
            .count()
    }

    /// After each evaluation, the best objective found so far among feasible points with a
    /// finite objective (`None` until the first): the convergence history.
    pub fn best_so_far(&self) -> Vec<Option<f64>> {
        let mut best: Option<&Assessment> = None;
        self.trials
            .iter()
            .map(|t| {
                let a = &t.assessment;
                // An undefined objective (NaN, or an infinite cost of transport) is no value
                // to report.
                let defined = a.objective.is_finite();
                if a.feasible() && defined && best.is_none_or(|b| a.better_than(b, self.sense)) {
                    best = Some(a);
                }
                best.map(|b| b.objective)
            })
            .collect()
    }
}

/// Search the box `bounds` (one `(lo, hi)` per coordinate) for the best point.
///
/// `evaluate` receives a batch of points and returns one [`Assessment`] per point, in order;
/// the search is deterministic for a given [`Settings::seed`] whatever order or thread the
/// evaluator uses inside a batch. An evaluator that returns fewer (the first ones of the batch)
/// stops the search there, as if its budget were spent: the outcome holds the trials made and
/// is marked [`Outcome::interrupted`] — how a front end ends a search on Ctrl-C without losing
/// what it found. Stopped before the first trial, the search returns
/// [`OptimizeError::Interrupted`].
pub fn search<E>(
    bounds: &[(f64, f64)],
    sense: Sense,
    settings: &Settings,
    mut evaluate: E,
) -> Result<Outcome, OptimizeError>
where
    E: FnMut(&[Vec<f64>]) -> Vec<Assessment>,
{
    let dim = bounds.len();
    if dim == 0 {
        return Err(OptimizeError::NoRange);
    }
    // The starting design plus one simplex.
    let least = 2 * dim + 2;
    if settings.budget < least {
        return Err(OptimizeError::Budget {
            budget: settings.budget,
            least,
            dim,
        });
    }
    if settings.budget > MAX_BUDGET {
        return Err(OptimizeError::BudgetTooLarge {
            budget: settings.budget,
            most: MAX_BUDGET,
        });
    }
    let initial = settings
        .initial
        .unwrap_or((settings.budget / 2).max(dim + 1));
    if initial < 2 || initial > settings.budget {
        return Err(OptimizeError::Initial {
            initial,
            budget: settings.budget,
        });
    }
    let mut s = Search {
        bounds,
        sense,
        budget: settings.budget,
        trials: Vec::new(),
        unit: Vec::new(),
        evaluate: &mut evaluate,
        interrupted: false,
    };
    let mut rng = SplitMix64::new(settings.seed);
    let design = latin_hypercube(initial, dim, &mut rng);
    s.evaluate_unit(&design, Phase::Initial);
    if s.trials.is_empty() {
        return Err(OptimizeError::Interrupted);
    }

    // Starting points (after multi-level single linkage, Rinnooy Kan & Timmer 1987): the
    // design points that no other design point within two spacings beats in both objective and
    // violation. Feasibility alone would pass over a good point just outside a thin feasible
    // region, where the best designs usually are (on the constraint's boundary).
    let spacing = vibrobot_hybrid::math::pow(initial as f64, -1.0 / dim as f64);
    let radius = 2.0 * spacing;
    let mut leaders: Vec<usize> = (0..s.trials.len())
        .filter(|&i| {
            !(0..s.trials.len())
                .any(|j| s.dominates(j, i) && distance(&s.unit[i], &s.unit[j]) < radius)
        })
        .collect();
    // The best point first, then the leaders by the sum of their ranks in objective and in
    // violation (all feasible points share the first violation rank).
    let rank = s.rank_sums();
    let best = s.best_index();
    leaders.retain(|&i| i != best);
    leaders.sort_by_key(|&i| (rank[i], i));
    leaders.insert(0, best);

    // Exploration keeps a tenth of the budget for the polish.
    let polish_reserve = settings.budget / 10;
    let explore_xtol = settings.explore_xtol.max(settings.xtol);
    let mut runs = 0u32;
    let mut simplices: Vec<Vec<usize>> = Vec::new();
    for leader in leaders {
        if s.remaining() <= polish_reserve {
            break;
        }
        // A leader in the basin of a run already made would only find it again.
        if simplices
            .iter()
            .any(|v| distance(&s.unit[v[0]], &s.unit[leader]) < 0.5 * spacing)
        {
            continue;
        }
        let Some(simplex) = s.simplex(leader, 0.5 * spacing, Phase::Local(runs)) else {
            break;
        };
        simplices.push(nelder_mead(
            &mut s,
            simplex,
            explore_xtol,
            Phase::Local(runs),
        ));
        runs += 1;
    }
    // Polish: carry the run that found the best point on to the fine tolerance (its simplex has
    // taken the shape of the valley, which a fresh one would have to learn again), then restart
    // from the best point with fresh simplices while that still improves it.
    let best = s.best_index();
    let mut simplex = simplices.into_iter().find(|v| v[0] == best);
    while s.remaining() > 0 {
        let before = s.best_index();
        let start = match simplex.take() {
            Some(v) => Some(v),
            None => s.simplex(before, 2.0 * explore_xtol, Phase::Local(runs)),
        };
        let Some(start) = start else { break };
        nelder_mead(&mut s, start, settings.xtol, Phase::Local(runs));
        runs += 1;
        if s.best_index() == before {
            break;
        }
    }
    Ok(Outcome {
        best: s.best_index(),
        trials: s.trials,
        sense,
        local_runs: runs,
        interrupted: s.interrupted,
    })
}

/// Largest coordinate difference.
fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// The state of a search: every evaluation, in problem and unit coordinates.
struct Search<'a, E> {
    bounds: &'a [(f64, f64)],
    sense: Sense,
    budget: usize,
    trials: Vec<Trial>,
    /// The trials' points in the unit cube.
    unit: Vec<Vec<f64>>,
    evaluate: &'a mut E,
    /// The evaluator returned a short batch: the budget ends at the trials made.
    interrupted: bool,
}

impl<E: FnMut(&[Vec<f64>]) -> Vec<Assessment>> Search<'_, E> {
    fn to_problem(&self, z: &[f64]) -> Vec<f64> {
        z.iter()
            .zip(self.bounds)
            .map(
                |(&z, &(lo, hi))| {
                    if z >= 1.0 {
                        hi
                    } else {
                        lo + z * (hi - lo)
                    }
                },
            )
            .collect()
    }

    fn remaining(&self) -> usize {
        self.budget - self.trials.len()
    }

    /// Evaluate points of the unit cube (as many as the budget allows); returns the indices
    /// of their trials. A short batch from the evaluator ends the budget there.
    fn evaluate_unit(&mut self, zs: &[Vec<f64>], phase: Phase) -> Vec<usize> {
        let zs = &zs[..zs.len().min(self.remaining())];
        let xs: Vec<Vec<f64>> = zs.iter().map(|z| self.to_problem(z)).collect();
        let assessed = (self.evaluate)(&xs);
        assert!(
            assessed.len() <= xs.len(),
            "at most one assessment per point"
        );
        if assessed.len() < xs.len() {
            self.interrupted = true;
            self.budget = self.trials.len() + assessed.len();
        }
        let first = self.trials.len();
        for ((x, z), assessment) in xs.into_iter().zip(zs).zip(assessed) {
            self.trials.push(Trial {
                x,
                assessment,
                phase,
            });
            self.unit.push(z.clone());
        }
        (first..self.trials.len()).collect()
    }

    fn better(&self, a: usize, b: usize) -> bool {
        self.trials[a]
            .assessment
            .better_than(&self.trials[b].assessment, self.sense)
    }

    fn compare(&self, a: usize, b: usize) -> std::cmp::Ordering {
        if self.better(a, b) {
            std::cmp::Ordering::Less
        } else if self.better(b, a) {
            std::cmp::Ordering::Greater
        } else {
            a.cmp(&b)
        }
    }

    /// Whether trial `a` is at least as good as `b` in both objective and violation, and
    /// better in one.
    fn dominates(&self, a: usize, b: usize) -> bool {
        let (a, b) = (&self.trials[a].assessment, &self.trials[b].assessment);
        let (sa, sb) = (a.score(self.sense), b.score(self.sense));
        sa <= sb && a.violation <= b.violation && (sa < sb || a.violation < b.violation)
    }

    /// For each trial, its rank by objective plus its rank by violation (equal values share
    /// the lower rank).
    fn rank_sums(&self) -> Vec<usize> {
        let n = self.trials.len();
        let sense = self.sense;
        let mut sum = vec![0; n];
        let keys: [fn(&Assessment, Sense) -> f64; 2] = [Assessment::score, |a, _| a.violation];
        for key in keys {
            let value = |i: usize| key(&self.trials[i].assessment, sense);
            let mut order: Vec<usize> = (0..n).collect();
            order.sort_by(|&a, &b| value(a).total_cmp(&value(b)));
            let mut rank = 0;
            for (k, &i) in order.iter().enumerate() {
                if k > 0 && value(i) != value(order[k - 1]) {
                    rank = k;
                }
                sum[i] += rank;
            }
        }
        sum
    }

    /// A first simplex at trial `start`: it and one step of `length` along each axis (turned
    /// round where it would leave the box); `None` when the budget cannot pay for it.
    fn simplex(&mut self, start: usize, length: f64, phase: Phase) -> Option<Vec<usize>> {
        let dim = self.bounds.len();
        let z0 = &self.unit[start];
        let edges: Vec<Vec<f64>> = (0..dim)
            .map(|k| {
                let mut z = z0.clone();
                z[k] += if z[k] + length <= 1.0 {
                    length
                } else {
                    -length
                };
                z
            })
            .collect();
        let mut simplex = vec![start];
        simplex.extend(self.evaluate_unit(&edges, phase));
        (simplex.len() == dim + 1).then_some(simplex)
    }

    /// The best trial; of equals, the earliest.
    fn best_index(&self) -> usize {
        (1..self.trials.len()).fold(0, |best, i| if self.better(i, best) { i } else { best })
    }
}

/// One Nelder–Mead run in the unit cube from `simplex` (`dim + 1` trial indices) until it fits
/// in a cube of side `xtol` or the budget is spent; returns the final simplex, best vertex
/// first.
fn nelder_mead<E: FnMut(&[Vec<f64>]) -> Vec<Assessment>>(
    s: &mut Search<'_, E>,
    mut simplex: Vec<usize>,
    xtol: f64,
    phase: Phase,
) -> Vec<usize> {
    let dim = s.bounds.len();
    let n = dim as f64;
    // Adaptive coefficients (Gao & Han 2012); the classic 1, 2, ½, ½ in two dimensions.
    let (alpha, gamma, rho, sigma) = (1.0, 1.0 + 2.0 / n, 0.75 - 0.5 / n, 1.0 - 1.0 / n);
    let clamp = |z: Vec<f64>| -> Vec<f64> { z.into_iter().map(|v| v.clamp(0.0, 1.0)).collect() };
    let point = |s: &Search<'_, E>, i: usize| s.unit[i].clone();
    loop {
        simplex.sort_by(|&a, &b| s.compare(a, b));
        let best = point(s, simplex[0]);
        let size = simplex[1..]
            .iter()
            .map(|&i| distance(&s.unit[i], &best))
            .fold(0.0, f64::max);
        if size <= xtol || s.remaining() == 0 {
            return simplex;
        }
        let worst = simplex[dim];
        let centroid: Vec<f64> = (0..dim)
            .map(|k| simplex[..dim].iter().map(|&i| s.unit[i][k]).sum::<f64>() / n)
            .collect();
        let toward = |coef: f64, from: &[f64]| -> Vec<f64> {
            centroid
                .iter()
                .zip(from)
                .map(|(c, f)| c + coef * (c - f))
                .collect()
        };
        let zw = point(s, worst);
        let Some(&r) = s.evaluate_unit(&[clamp(toward(alpha, &zw))], phase).first() else {
            return simplex;
        };
        if s.better(r, simplex[0]) {
            // Expand.
            let Some(&e) = s
                .evaluate_unit(&[clamp(toward(alpha * gamma, &zw))], phase)
                .first()
            else {
                return simplex;
            };
            simplex[dim] = if s.better(e, r) { e } else { r };
            continue;
        }
        if s.better(r, simplex[dim - 1]) {
            simplex[dim] = r;
            continue;
        }
        // Contract: outside if the reflection beat the worst, inside otherwise.
        let outside = s.better(r, worst);
        let coef = if outside { alpha * rho } else { -rho };
        let Some(&c) = s.evaluate_unit(&[clamp(toward(coef, &zw))], phase).first() else {
            return simplex;
        };
        let accepted = if outside {
            !s.better(r, c)
        } else {
            s.better(c, worst)
        };
        if accepted {
            simplex[dim] = c;
            continue;
        }
        // Shrink towards the best vertex.
        let shrunk: Vec<Vec<f64>> = simplex[1..]
            .iter()
            .map(|&i| {
                best.iter()
                    .zip(&s.unit[i])
                    .map(|(b, v)| b + sigma * (v - b))
                    .collect()
            })
            .collect();
        let new = s.evaluate_unit(&shrunk, phase);
        if new.len() < dim {
            return simplex;
        }
        simplex[1..].copy_from_slice(&new);
    }
}

// ------------------------------------------------------------------ the robot as a problem

/// One varied parameter and its range, `KEY=LO:HI`.
#[derive(Clone, Debug, PartialEq)]
pub struct Range {
    /// Parameter key (one of the library's, [`library_spec`]).
    pub key: &'static str,
    /// Lower bound.
    pub lo: f64,
    /// Upper bound (> `lo`).
    pub hi: f64,
}

impl Range {
    /// Parse every one of `specs` ([`Range::parse`]) over `base`'s robot; the first bad one
    /// is the error.
    pub fn parse_all<S: AsRef<str>>(
        base: &Params,
        specs: &[S],
    ) -> Result<Vec<Range>, OptimizeError> {
        specs
            .iter()
            .map(|s| Range::parse(base, s.as_ref()))
            .collect()
    }

    /// Parse `KEY=LO:HI` over a parameter of `base`'s robot, checking the key (a key the robot
    /// lacks names the robot), that `LO < HI` and that both lie in the parameter's domain.
    pub fn parse(base: &Params, spec: &str) -> Result<Range, OptimizeError> {
        let syntax = || OptimizeError::RangeSyntax {
            spec: spec.to_string(),
        };
        let (key, bounds) = spec.split_once('=').ok_or_else(syntax)?;
        let key = key.trim();
        let (_, param) = base.spec(key).ok_or_else(|| OptimizeError::RangeKey {
            spec: spec.to_string(),
            source: base.unknown(key),
        })?;
        let (lo, hi) = bounds.split_once(':').ok_or_else(syntax)?;
        let number = |s: &str| s.trim().parse::<f64>().ok().filter(|v| v.is_finite());
        let (Some(lo), Some(hi)) = (number(lo), number(hi)) else {
            return Err(syntax());
        };
        if lo >= hi {
            return Err(OptimizeError::EmptyRange {
                spec: spec.to_string(),
                lo,
                hi,
            });
        }
        for v in [lo, hi] {
            if !param.domain.contains(v) {
                return Err(OptimizeError::RangeDomain {
                    spec: spec.to_string(),
                    source: ParamError::OutOfDomain {
                        key: param.key,
                        value: v,
                        expected: param.domain.describe(),
                    },
                });
            }
        }
        // A search takes every value between the bounds, which a choice (whole numbers
        // only) does not: `wave=0:2` ran `wave = 0.9588`.
        if let Domain::Choice { names, .. } = param.domain {
            return Err(OptimizeError::RangeDomain {
                spec: spec.to_string(),
                source: ParamError::Combination {
                    key: param.key,
                    value: lo,
                    expected: format!(
                        "a parameter that takes every value between LO and HI; `{}` is a \
                         choice, {names}: search each choice on its own",
                        param.key
                    ),
                },
            });
        }
        // `v1_0=-1e308:1e308`: both bounds allowed, but the search steps by fractions of
        // HI - LO = inf and ran `x1_0 = inf`.
        if !(hi - lo).is_finite() {
            return Err(OptimizeError::RangeDomain {
                spec: spec.to_string(),
                source: ParamError::Combination {
                    key: param.key,
                    value: hi,
                    expected: format!(
                        "HI - LO to be a finite number (LO = {}): the search moves by \
                         fractions of it",
                        Num(lo)
                    ),
                },
            });
        }
        Ok(Range {
            key: param.key,
            lo,
            hi,
        })
    }
}

impl fmt::Display for Range {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}={}:{}", self.key, self.lo, self.hi)
    }
}

/// Derived figures of a run, besides the parameters and [`Summary::fields`].
pub const DERIVED: [(&str, &str); 3] = [
    (
        "efficiency",
        "distance travelled forwards per unit of energy put in, (x2_end - x2_0)/input_energy, m/J",
    ),
    (
        "cost_of_transport",
        "energy put in per weight and distance, input_energy/((m + M)*g*(x2_end - x2_0)), - (+inf without forward motion)",
    ),
    ("mean_power", "mean power put in, input_energy/t_end, W"),
];

/// Something a run has a value for: a parameter, a measurement or a derived figure.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// A measurement of [`Summary::fields`], by name.
    Measurement(&'static str),
    /// A parameter, by key.
    Parameter(&'static str),
    /// `(x2_end − x2_0) / input_energy`, m/J (the energy put in: the drive's work for a
    /// prescribed force, the wall-plug energy of a coil); NaN while no energy was put in.
    Efficiency,
    /// `input_energy / (weight·(x2_end − x2_0))`, dimensionless; `+∞` without forward motion
    /// or energy put in.
    CostOfTransport,
    /// `input_energy / t_end`, W.
    MeanPower,
}

/// Every name a [`Quantity`] may have: measurements, derived figures, parameters.
pub fn known_quantities() -> Vec<&'static str> {
    let mut names: Vec<&'static str> = Summary::default().fields().map(|(n, _)| n).to_vec();
    names.extend(DERIVED.iter().map(|(n, _)| *n));
    names.extend(library_keys().into_iter().filter(|k| *k != "t_end"));
    names
}

impl Quantity {
    /// The quantity called `name` (a measurement is preferred where a parameter has the same
    /// name: `t_end` is the time reached).
    pub fn parse(name: &str) -> Result<Quantity, OptimizeError> {
        let name = name.trim();
        if let Some((n, _)) = Summary::default()
            .fields()
            .into_iter()
            .find(|(n, _)| *n == name)
        {
            return Ok(Quantity::Measurement(n));
        }
        match name {
            "efficiency" => return Ok(Quantity::Efficiency),
            "cost_of_transport" => return Ok(Quantity::CostOfTransport),
            "mean_power" => return Ok(Quantity::MeanPower),
            _ => {}
        }
        library_spec(name)
            .map(|s| Quantity::Parameter(s.key))
            .ok_or_else(|| OptimizeError::UnknownQuantity {
                name: name.to_string(),
                context: String::new(),
            })
    }

    /// Its name.
    pub fn name(&self) -> &'static str {
        match self {
            Quantity::Measurement(n) | Quantity::Parameter(n) => n,
            Quantity::Efficiency => "efficiency",
            Quantity::CostOfTransport => "cost_of_transport",
            Quantity::MeanPower => "mean_power",
        }
    }

    /// Its SI unit (`-` for dimensionless quantities and counts).
    pub fn unit(&self) -> &'static str {
        match self {
            Quantity::Parameter(key) => library_spec(key).map_or("-", |s| s.unit),
            Quantity::Measurement(name) => {
                crate::run::measure::measurement(name).map_or("-", |m| m.unit)
            }
            Quantity::Efficiency => "m/J",
            Quantity::CostOfTransport => "-",
            Quantity::MeanPower => "W",
        }
    }

    /// The measurements its [`Quantity::value`] reads.
    pub fn reads(&self) -> MeasureSet {
        match self {
            Quantity::Measurement(name) => MeasureSet::reading([*name]),
            Quantity::Parameter(_) => MeasureSet::MOTION,
            Quantity::Efficiency | Quantity::CostOfTransport | Quantity::MeanPower => {
                MeasureSet::reading(["input_energy"])
            }
        }
    }

    /// Where its [`Quantity::value`] is not a finite number, and why.
    pub fn undefined_where(&self) -> &'static str {
        match self {
            Quantity::Efficiency => "it is undefined where no energy is put in (input_energy = 0)",
            Quantity::CostOfTransport => {
                "it is infinite where the robot does not move forwards or no energy is put in"
            }
            _ => "it is not a finite number there",
        }
    }

    /// Its value for a run of `p` that measured `s`.
    pub fn value(&self, p: &Params, s: &Summary) -> f64 {
        let distance = s.x2_end - p.robot().start_position(p);
        match self {
            Quantity::Measurement(name) => s
                .fields()
                .into_iter()
                .find(|(n, _)| n == name)
                .map_or(f64::NAN, |(_, v)| Value::as_f64(v)),
            Quantity::Parameter(key) => p.get(key).unwrap_or(f64::NAN),
            Quantity::Efficiency => {
                if s.input_energy > 0.0 {
                    distance / s.input_energy
                } else {
                    f64::NAN
                }
            }
            Quantity::CostOfTransport => {
                if s.input_energy > 0.0 && distance > 0.0 {
                    s.input_energy / (p.robot().total_weight(p) * distance)
                } else {
                    f64::INFINITY
                }
            }
            Quantity::MeanPower => s.input_energy / s.t_end,
        }
    }
}

/// What to optimize, and which way.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Objective {
    /// The quantity.
    pub quantity: Quantity,
    /// Larger or smaller is better.
    pub sense: Sense,
}

impl Objective {
    /// The objective `name`, in the direction given, or by default minimised for
    /// `cost_of_transport` and maximised for everything else.
    pub fn parse(name: &str, sense: Option<Sense>) -> Result<Objective, OptimizeError> {
        let quantity = Quantity::parse(name)?;
        let sense = sense.unwrap_or(if quantity == Quantity::CostOfTransport {
            Sense::Minimize
        } else {
            Sense::Maximize
        });
        Ok(Objective { quantity, sense })
    }
}

/// Which side of the bound is allowed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Relation {
    /// `quantity <= bound`.
    AtMost,
    /// `quantity >= bound`.
    AtLeast,
}

/// A constraint `KEY<=VALUE` or `KEY>=VALUE`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Constraint {
    /// The constrained quantity.
    pub quantity: Quantity,
    /// Which side is allowed.
    pub relation: Relation,
    /// The bound.
    pub bound: f64,
}

impl FromStr for Constraint {
    type Err = OptimizeError;

    fn from_str(spec: &str) -> Result<Constraint, OptimizeError> {
        let (name, relation, bound) = if let Some((n, b)) = spec.split_once("<=") {
            (n, Relation::AtMost, b)
        } else if let Some((n, b)) = spec.split_once(">=") {
            (n, Relation::AtLeast, b)
        } else {
            return Err(OptimizeError::ConstraintSyntax {
                spec: spec.to_string(),
            });
        };
        if name.trim().is_empty() || bound.contains(['<', '>', '=']) {
            return Err(OptimizeError::ConstraintSyntax {
                spec: spec.to_string(),
            });
        }
        let quantity = Quantity::parse(name).map_err(|e| match e {
            OptimizeError::UnknownQuantity { name, .. } => OptimizeError::UnknownQuantity {
                name,
                context: format!(" in constraint `{spec}`"),
            },
            other => other,
        })?;
        let bound = bound
            .trim()
            .parse::<f64>()
            .ok()
            .filter(|b| b.is_finite())
            .ok_or_else(|| OptimizeError::ConstraintBound {
                spec: spec.to_string(),
                bound: bound.trim().to_string(),
            })?;
        Ok(Constraint {
            quantity,
            relation,
            bound,
        })
    }
}

impl fmt::Display for Constraint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let op = match self.relation {
            Relation::AtMost => "<=",
            Relation::AtLeast => ">=",
        };
        write!(f, "{}{op}{}", self.quantity.name(), self.bound)
    }
}

impl Constraint {
    /// The constrained quantity's value in the run `s` of `p`, and whether the constraint
    /// holds there (no violation).
    pub fn check(&self, p: &Params, s: &Summary) -> (f64, bool) {
        let value = self.quantity.value(p, s);
        (value, self.violation(value) == 0.0)
    }

    /// How far `value` is on the wrong side of the bound, relative to the bound's size
    /// (`|bound|`, or 1 for a zero bound); `0` when the constraint holds, `+∞` for NaN.
    pub fn violation(&self, value: f64) -> f64 {
        let excess = match self.relation {
            Relation::AtMost => value - self.bound,
            Relation::AtLeast => self.bound - value,
        };
        if excess.is_nan() {
            f64::INFINITY
        } else if excess <= 0.0 {
            0.0
        } else {
            let scale = if self.bound == 0.0 {
                1.0
            } else {
                self.bound.abs()
            };
            excess / scale
        }
    }
}

/// Most varied parameters whose box [`Problem::invalid_corner`] checks corner by corner
/// (4,096 corners).
pub const MAX_CHECKED_CORNERS: usize = 12;

/// The robot as an optimization problem: base parameters, the varied ranges, the objective,
/// the constraints and how each point is simulated.
#[derive(Clone, Debug, PartialEq)]
pub struct Problem {
    /// Parameters of every run, except the varied ones.
    pub base: Params,
    /// The varied parameters.
    pub ranges: Vec<Range>,
    /// What to optimize.
    pub objective: Objective,
    /// What must hold.
    pub constraints: Vec<Constraint>,
    /// How each point is simulated.
    pub options: RunOptions,
}

impl Problem {
    /// A problem, checked: at least one range, no parameter varied twice, the base parameters
    /// valid.
    pub fn new(
        base: Params,
        ranges: Vec<Range>,
        objective: Objective,
        constraints: Vec<Constraint>,
        options: RunOptions,
    ) -> Result<Problem, OptimizeError> {
        if ranges.is_empty() {
            return Err(OptimizeError::NoRange);
        }
        for (i, r) in ranges.iter().enumerate() {
            if base.spec(r.key).is_none() {
                return Err(OptimizeError::RangeKey {
                    spec: r.to_string(),
                    source: base.unknown(r.key),
                });
            }
            if ranges[..i].iter().any(|o| o.key == r.key) {
                return Err(OptimizeError::DuplicateRange { key: r.key });
            }
        }
        let quantities = std::iter::once((&objective.quantity, None)).chain(
            constraints
                .iter()
                .map(|c| (&c.quantity, Some(c.to_string()))),
        );
        for (quantity, constraint) in quantities {
            if let Quantity::Parameter(key) = quantity {
                if base.spec(key).is_none() {
                    return Err(OptimizeError::NotOfRobot {
                        name: key,
                        constraint,
                        robot: base.robot().name(),
                        known: base.table().iter().map(|s| s.key).collect(),
                    });
                }
            }
        }
        Ok(Problem {
            base,
            ranges,
            objective,
            constraints,
            options,
        })
    }

    /// The box of the ranges.
    pub fn bounds(&self) -> Vec<(f64, f64)> {
        self.ranges.iter().map(|r| (r.lo, r.hi)).collect()
    }

    /// `KEY = value, …` for point `x` (one value per range), values in their shortest
    /// round-trip form.
    pub fn point_text(&self, x: &[f64]) -> String {
        self.ranges
            .iter()
            .zip(x)
            .map(|(r, v)| format!("{} = {}", r.key, crate::error::Num(*v)))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The first corner of the box (for up to [`MAX_CHECKED_CORNERS`] varied parameters)
    /// whose run the parameters or the run options refuse, with the reason: for example too few
    /// excitation periods for the steady-speed window at the lowest frequency and the shortest
    /// run. A front end refuses such a box up front instead of finding out point by point.
    pub fn invalid_corner(&self) -> Option<(Vec<f64>, ParamError)> {
        let d = self.ranges.len();
        if d > MAX_CHECKED_CORNERS {
            return None;
        }
        (0..1u32 << d).find_map(|corner| {
            let x: Vec<f64> = self
                .ranges
                .iter()
                .enumerate()
                .map(|(k, r)| if corner >> k & 1 == 0 { r.lo } else { r.hi })
                .collect();
            // The clock's resolution is monotone in every parameter it reads (c, c1, m, M,
            // t_end), so a box whose corners pass passes everywhere.
            let refused = self
                .params_at(&x)
                .and_then(|p| self.options.validate(&p).and(p.robot().check(&p)))
                .err()?;
            Some((x, refused))
        })
    }

    /// The parameters at point `x` (one value per range).
    pub fn params_at(&self, x: &[f64]) -> Result<Params, ParamError> {
        let mut p = self.base;
        for (r, &v) in self.ranges.iter().zip(x) {
            p.set(r.key, v)?;
        }
        Ok(p)
    }

    /// Simulate point `x`.
    pub fn run(&self, x: &[f64]) -> Result<(Params, Summary), SimError> {
        let p = self.params_at(x)?;
        let s = simulate(&p, &self.options)?;
        Ok((p, s))
    }

    /// The objective and total violation of a run.
    pub fn assess(&self, p: &Params, s: &Summary) -> Assessment {
        Assessment {
            objective: self.objective.quantity.value(p, s),
            violation: self
                .constraints
                .iter()
                .map(|c| c.violation(c.quantity.value(p, s)))
                // From +0 (`sum` of no terms is −0, which would print as `-0`).
                .fold(0.0, |total, v| total + v),
        }
    }

    /// The measurements that the objective and the constraints read.
    pub fn reads(&self) -> MeasureSet {
        let quantities = std::iter::once(&self.objective.quantity)
            .chain(self.constraints.iter().map(|c| &c.quantity));
        quantities.fold(MeasureSet::MOTION, |set, q| set.and(q.reads()))
    }

    /// Simulate and assess point `x` ([`Assessment::FAILED`] where the run fails), taking only
    /// the measurements the assessment reads ([`Problem::reads`]): the same assessment as of
    /// [`Problem::run`]'s summary, bit for bit.
    pub fn evaluate(&self, x: &[f64]) -> Assessment {
        let run = self
            .params_at(x)
            .map_err(SimError::from)
            .and_then(|p| Ok((p, simulate_measuring(&p, &self.options, self.reads())?)));
        match run {
            Ok((p, s)) => self.assess(&p, &s),
            Err(_) => Assessment::FAILED,
        }
    }

    /// Where no simulation of a search succeeded, what to report instead of an optimum: every
    /// trial failed, and the best point's run failed with `error`. `None` where some run
    /// succeeded (then a failed best point is a matter of constraints, not of the box).
    pub fn all_failed(
        &self,
        outcome: &Outcome,
        error: &SimError,
        front: FrontEnd,
    ) -> Option<String> {
        (outcome.failed() == outcome.trials.len()).then(|| {
            format!(
                "every one of the {} simulations failed; at {}: {}",
                outcome.trials.len(),
                self.point_text(&outcome.best().x),
                error.message(front)
            )
        })
    }

    /// Where the best point's objective is not a finite number (an undefined objective ranks
    /// last, so no point as good has one), what to report instead of an optimum.
    pub fn undefined_objective(&self, outcome: &Outcome) -> Option<String> {
        let best = outcome.best();
        let value = best.assessment.objective;
        (!value.is_finite()).then(|| {
            let defined = outcome
                .trials
                .iter()
                .filter(|t| t.assessment.objective.is_finite())
                .count();
            let points = if defined == 0 {
                "every simulated point"
            } else if best.assessment.feasible() {
                "every point that satisfies the constraints"
            } else {
                "the least-violating points"
            };
            format!(
                "the objective `{}` is {value} at {points} ({} simulations; the best at {}): {}",
                self.objective.quantity.name(),
                outcome.trials.len(),
                self.point_text(&best.x),
                self.objective.quantity.undefined_where()
            )
        })
    }

    /// Search the box, one simulation after another (a front end may pass its own parallel
    /// evaluator to [`search`] instead; the outcome is the same).
    pub fn solve(&self, settings: &Settings) -> Result<Outcome, OptimizeError> {
        search(&self.bounds(), self.objective.sense, settings, |xs| {
            xs.iter().map(|x| self.evaluate(x)).collect()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An evaluator of `f` without constraints.
    fn unconstrained(f: impl Fn(&[f64]) -> f64) -> impl FnMut(&[Vec<f64>]) -> Vec<Assessment> {
        move |xs| {
            xs.iter()
                .map(|x| Assessment {
                    objective: f(x),
                    violation: 0.0,
                })
                .collect()
        }
    }

    /// Minimum of a smooth bowl at a known point.
    #[test]
    fn finds_the_minimum_of_a_shifted_bowl() {
        // f = (x − 0.3)² + 10·(y + 1.2)² + 2 has its minimum 2 at (0.3, −1.2).
        let f = |x: &[f64]| (x[0] - 0.3).powi(2) + 10.0 * (x[1] + 1.2).powi(2) + 2.0;
        let settings = Settings {
            budget: 300,
            ..Settings::default()
        };
        let out = search(
            &[(-2.0, 2.0), (-3.0, 1.0)],
            Sense::Minimize,
            &settings,
            unconstrained(f),
        )
        .unwrap();
        let b = out.best();
        assert!(
            (b.x[0] - 0.3).abs() < 1e-4 && (b.x[1] + 1.2).abs() < 1e-4,
            "{:?}",
            b.x
        );
        assert!((b.assessment.objective - 2.0).abs() < 1e-8);
        assert!(out.trials.len() <= 300);
    }

    /// The Rosenbrock valley, minimum 0 at (1, 1), in three dimensions (adaptive
    /// coefficients).
    #[test]
    fn finds_the_rosenbrock_minimum_in_three_dimensions() {
        let f = |x: &[f64]| {
            (0..2)
                .map(|i| 100.0 * (x[i + 1] - x[i] * x[i]).powi(2) + (1.0 - x[i]).powi(2))
                .sum::<f64>()
        };
        let settings = Settings {
            budget: 3000,
            initial: Some(100),
            xtol: 1e-9,
            ..Settings::default()
        };
        let out = search(
            &[(-2.0, 2.0); 3],
            Sense::Minimize,
            &settings,
            unconstrained(f),
        )
        .unwrap();
        let b = out.best();
        for v in &b.x {
            assert!((v - 1.0).abs() < 1e-3, "{:?}", b.x);
        }
    }

    /// A constrained maximum on the boundary: max x + y subject to x² + y² ≤ 1 is √2 at
    /// (1/√2, 1/√2); every point reported feasible satisfies the constraint.
    #[test]
    fn finds_a_constrained_maximum_on_the_boundary() {
        let settings = Settings::default();
        let out = search(
            &[(-2.0, 2.0), (-2.0, 2.0)],
            Sense::Maximize,
            &settings,
            |xs| {
                xs.iter()
                    .map(|x| Assessment {
                        objective: x[0] + x[1],
                        violation: (x[0] * x[0] + x[1] * x[1] - 1.0).max(0.0),
                    })
                    .collect()
            },
        )
        .unwrap();
        let b = out.best();
        assert!(b.assessment.feasible());
        assert!(b.x[0] * b.x[0] + b.x[1] * b.x[1] <= 1.0);
        // Measured: 4.7e-6 below √2 with the default budget of 1000 (a simplex creeps along a
        // curved constraint).
        assert!(
            (b.assessment.objective - std::f64::consts::SQRT_2).abs() < 1e-4,
            "{}",
            b.assessment.objective
        );
    }

    #[test]
    fn an_infeasible_problem_ends_at_the_least_violating_point() {
        // x ≥ 3 is impossible in [0, 1]: the least violation, 2, is at x = 1.
        let out = search(&[(0.0, 1.0)], Sense::Maximize, &Settings::default(), |xs| {
            xs.iter()
                .map(|x| Assessment {
                    objective: -x[0],
                    violation: 3.0 - x[0],
                })
                .collect()
        })
        .unwrap();
        let b = out.best();
        assert!(!b.assessment.feasible());
        assert_eq!(b.x[0], 1.0);
        assert!(out.best_so_far().iter().all(Option::is_none));
    }

    #[test]
    fn the_same_seed_gives_the_same_search_and_another_seed_another() {
        let f = |xs: &[Vec<f64>]| {
            xs.iter()
                .map(|x| Assessment {
                    objective: (3.0 * x[0]).sin() * x[1].cos(),
                    violation: 0.0,
                })
                .collect()
        };
        let settings = Settings {
            budget: 120,
            seed: 42,
            ..Settings::default()
        };
        let bounds = [(0.0, 3.0), (-1.0, 1.0)];
        let a = search(&bounds, Sense::Maximize, &settings, f).unwrap();
        let b = search(&bounds, Sense::Maximize, &settings, f).unwrap();
        assert_eq!(a, b);
        let other = Settings {
            seed: 43,
            ..settings
        };
        let c = search(&bounds, Sense::Maximize, &other, f).unwrap();
        assert_ne!(a.trials[0].x, c.trials[0].x);
    }

    #[test]
    fn latin_hypercube_puts_one_point_in_every_slice() {
        let mut rng = SplitMix64::new(3);
        let pts = latin_hypercube(17, 3, &mut rng);
        for k in 0..3 {
            let mut slices: Vec<usize> = pts.iter().map(|p| (p[k] * 17.0) as usize).collect();
            slices.sort_unstable();
            assert_eq!(slices, (0..17).collect::<Vec<_>>());
        }
    }

    #[test]
    fn splitmix_matches_the_reference_sequence() {
        // First outputs of SplitMix64 seeded with 0 (reference implementation by S. Vigna).
        let mut r = SplitMix64::new(0);
        assert_eq!(r.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(r.next_u64(), 0x6E78_9E6A_A1B9_65F4);
    }

    #[test]
    fn the_budget_is_never_exceeded() {
        for budget in [6, 7, 10, 33] {
            let settings = Settings {
                budget,
                ..Settings::default()
            };
            let out = search(
                &[(0.0, 1.0), (0.0, 1.0)],
                Sense::Minimize,
                &settings,
                unconstrained(|x| x[0] + x[1]),
            )
            .unwrap();
            assert!(out.trials.len() <= budget, "{budget}");
        }
        let e = search(
            &[(0.0, 1.0)],
            Sense::Minimize,
            &Settings {
                budget: 3,
                ..Settings::default()
            },
            |_| vec![],
        )
        .unwrap_err();
        assert!(matches!(e, OptimizeError::Budget { least: 4, .. }), "{e}");
    }

    #[test]
    fn a_stopped_batch_keeps_every_chunk_finished_before_the_stop() {
        let xs: Vec<Vec<f64>> = (0..1000).map(|i| vec![i as f64]).collect();
        let assess = |x: &Vec<f64>| Assessment {
            objective: x[0],
            violation: 0.0,
        };
        // Not stopped: every point, in order, in chunks of STOP_CHUNK.
        let mut chunks = Vec::new();
        let all = stoppable_batch(
            &xs,
            || false,
            |c| {
                chunks.push(c.len());
                c.iter().map(|x| Some(assess(x))).collect()
            },
        );
        assert_eq!(all.len(), 1000);
        assert!(all.iter().enumerate().all(|(i, a)| a.objective == i as f64));
        assert_eq!(chunks, [256, 256, 256, 232]);
        // Stopped inside the third chunk, whose later half a parallel map skipped (and a
        // point of its first half too): the two chunks before it, and its prefix.
        let calls = std::cell::Cell::new(0);
        let kept = stoppable_batch(
            &xs,
            || calls.get() >= 3,
            |c| {
                calls.set(calls.get() + 1);
                c.iter()
                    .enumerate()
                    .map(|(k, x)| (calls.get() < 3 || (k < 128 && k != 100)).then(|| assess(x)))
                    .collect()
            },
        );
        assert_eq!(kept.len(), 2 * 256 + 100);
        assert_eq!(calls.get(), 3);
    }

    #[test]
    fn a_budget_beyond_the_most_a_search_keeps_is_refused() {
        let e = search(
            &[(0.0, 1.0)],
            Sense::Minimize,
            &Settings {
                budget: MAX_BUDGET + 1,
                ..Settings::default()
            },
            |_| unreachable!("refused before any evaluation"),
        )
        .unwrap_err();
        assert!(matches!(e, OptimizeError::BudgetTooLarge { .. }), "{e}");
        assert!(e.to_string().contains("100001"), "{e}");
    }

    /// An evaluator that stops after `stop_after` evaluations (a front end's Ctrl-C): the
    /// search ends there with the trials made, which are those of the uninterrupted search.
    #[test]
    fn a_short_batch_ends_the_search_with_the_trials_made() {
        let f = |x: &[f64]| (x[0] - 0.3).powi(2) + (x[1] + 0.2).powi(2);
        let settings = Settings {
            budget: 200,
            ..Settings::default()
        };
        let bounds = [(-1.0, 1.0), (-1.0, 1.0)];
        let whole = search(&bounds, Sense::Minimize, &settings, unconstrained(f)).unwrap();
        assert!(!whole.interrupted);
        // 100 points of starting design, then batches of Nelder–Mead: stopped inside the
        // design (at 37) and inside a local run (at 130).
        for stop_after in [37, 130] {
            let mut done = 0;
            let mut plain = unconstrained(f);
            let out = search(&bounds, Sense::Minimize, &settings, |xs: &[Vec<f64>]| {
                let take = xs.len().min(stop_after - done);
                done += take;
                plain(&xs[..take])
            })
            .unwrap();
            assert!(out.interrupted);
            assert_eq!(out.trials.len(), stop_after);
            assert_eq!(out.trials[..], whole.trials[..stop_after]);
            let best = (0..stop_after)
                .min_by(|&a, &b| {
                    let (a, b) = (&out.trials[a].assessment, &out.trials[b].assessment);
                    a.objective.total_cmp(&b.objective)
                })
                .unwrap();
            assert_eq!(out.best().assessment, out.trials[best].assessment);
        }
        let e = search(&bounds, Sense::Minimize, &settings, |_| vec![]).unwrap_err();
        assert_eq!(e, OptimizeError::Interrupted);
    }

    #[test]
    fn a_range_whose_bounds_overflow_their_distance_searched_infinite_values() {
        // The grid's overflow (found with fuzz/fuzz_targets/grid_arg.rs) in a range, checked by
        // fuzz/fuzz_targets/vary_arg.rs: both bounds finite and inside the domain of `v1_0`
        // (any finite number), but HI - LO = inf, so the search's points `lo + z·(hi - lo)`
        // were inf and every run was refused.
        let e = Range::parse(&Params::default(), "v1_0=-1e308:1e308").unwrap_err();
        let message = e.to_string();
        assert!(
            message.contains("range `v1_0=-1e308:1e308`")
                && message.contains("HI - LO to be a finite number"),
            "{message}"
        );
        Range::parse(&Params::default(), "v1_0=-8e307:8e307").unwrap();
    }

    #[test]
    fn a_range_over_a_choice_searched_the_fractions_between_its_choices() {
        // The grid's fault (found with fuzz/fuzz_targets/grid_arg.rs) in a range, checked by
        // fuzz/fuzz_targets/vary_arg.rs: `wave` is one of 0, 1, 2, but a search over
        // `wave=0:2` drew `wave = 0.9588` and stopped at its first run.
        let coil = Params::of("electromagnetic").unwrap();
        let e = Range::parse(&coil, "wave=0:2").unwrap_err().to_string();
        assert!(
            e.contains("range `wave=0:2`") && e.contains("search each choice on its own"),
            "{e}"
        );
    }

    #[test]
    fn ranges_are_checked_and_errors_name_the_part() {
        assert_eq!(
            Range::parse(&Params::default(), "F=50:300").unwrap(),
            Range {
                key: "F",
                lo: 50.0,
                hi: 300.0
            }
        );
        for (spec, needle) in [
            ("F=300:50", "inverted"),
            ("F=50:50", "empty"),
            ("mass=1:2", "`mass`"),
            ("F=a:3", "KEY=LO:HI"),
            ("F=1", "KEY=LO:HI"),
            ("omega=0:120", "`omega`"),
            ("F=-1:10", "`F`"),
            ("F=1:inf", "KEY=LO:HI"),
        ] {
            let e = Range::parse(&Params::default(), spec)
                .unwrap_err()
                .to_string();
            assert!(e.contains(needle), "{spec}: {e}");
            assert!(e.contains(spec), "{spec}: {e}");
        }
    }

    #[test]
    fn constraints_parse_and_errors_name_the_part() {
        let c: Constraint = "max_rel_disp<=0.05".parse().unwrap();
        assert_eq!(c.quantity, Quantity::Measurement("max_rel_disp"));
        assert_eq!((c.relation, c.bound), (Relation::AtMost, 0.05));
        let c: Constraint = " impacts >= 1 ".parse().unwrap();
        assert_eq!(
            (c.quantity, c.relation, c.bound),
            (Quantity::Measurement("impacts"), Relation::AtLeast, 1.0)
        );
        let c: Constraint = "F<=150".parse().unwrap();
        assert_eq!(c.quantity, Quantity::Parameter("F"));
        assert_eq!(c.to_string(), "F<=150");
        for (spec, needle) in [
            (
                "speed<=1",
                "unknown quantity `speed` in constraint `speed<=1`",
            ),
            ("F<150", "KEY<=VALUE"),
            ("<=3", "KEY<=VALUE"),
            ("F<=abc", "bound `abc`"),
            ("F<=nan", "bound `nan`"),
            ("F<=>=3", "KEY<=VALUE"),
        ] {
            let e = spec.parse::<Constraint>().unwrap_err().to_string();
            assert!(e.contains(needle), "{spec}: {e}");
        }
    }

    #[test]
    fn violations_are_relative_to_the_bound() {
        let c: Constraint = "max_rel_disp<=0.05".parse().unwrap();
        assert_eq!(c.violation(0.04), 0.0);
        assert_eq!(c.violation(0.05), 0.0);
        assert!((c.violation(0.1) - 1.0).abs() < 1e-12);
        assert_eq!(c.violation(f64::NAN), f64::INFINITY);
        let z: Constraint = "mean_speed>=0".parse().unwrap();
        assert_eq!(z.violation(-0.5), 0.5);
    }

    #[test]
    fn derived_quantities_follow_their_definitions() {
        let p = Params::default();
        // The energy put in (10 J), not the drive's work (8 J: a coil's supply also feeds its
        // losses), is what efficiency, cost of transport and power count.
        let s = Summary {
            t_end: 2.0,
            x2_end: 0.5,
            drive_work: 8.0,
            input_energy: 10.0,
            ..Summary::default()
        };
        assert_eq!(Quantity::Efficiency.value(&p, &s), 0.05);
        let w = (0.25 + 5.5) * 9.81;
        assert_eq!(Quantity::CostOfTransport.value(&p, &s), 10.0 / (w * 0.5));
        assert_eq!(Quantity::MeanPower.value(&p, &s), 5.0);
        let backwards = Summary { x2_end: -0.5, ..s };
        assert_eq!(
            Quantity::CostOfTransport.value(&p, &backwards),
            f64::INFINITY
        );
        assert_eq!(Quantity::Parameter("F").value(&p, &s), 100.0);
        assert_eq!(Quantity::Parameter("F").unit(), "N");
        assert_eq!(Quantity::parse("steady_speed").unwrap().unit(), "m/s");
        assert_eq!(Quantity::parse("impacts").unwrap().unit(), "-");
        assert_eq!(
            Objective::parse("cost_of_transport", None).unwrap().sense,
            Sense::Minimize
        );
        assert_eq!(
            Objective::parse("efficiency", None).unwrap().sense,
            Sense::Maximize
        );
        let e = Objective::parse("fast", None).unwrap_err().to_string();
        assert!(e.contains("`fast`") && e.contains("steady_speed"), "{e}");
    }

    fn speed_problem(base: Params, ranges: &[&str], constraints: &[&str]) -> Problem {
        Problem::new(
            base,
            ranges
                .iter()
                .map(|r| Range::parse(&Params::default(), r).unwrap())
                .collect(),
            Objective::parse("steady_speed", None).unwrap(),
            constraints.iter().map(|c| c.parse().unwrap()).collect(),
            RunOptions::default(),
        )
        .unwrap()
    }

    /// The speed over F at ω = 50 rad/s (2 s runs) has one high peak near F = 41 N; a sweep of
    /// 2000 points (step 0.14 N) puts its top at 0.14464 m/s (measured). The optimizer, with
    /// 60 simulations, must do at least as well, at the same place.
    #[test]
    fn finds_the_top_of_a_speed_curve_that_a_fine_sweep_locates() {
        let base = Params::default()
            .with_values(&[("omega", 50.0), ("t_end", 2.0)])
            .unwrap();
        let (lo, hi, n) = (20.0, 300.0, 2000);
        let (mut sweep_best, mut sweep_f) = (f64::NEG_INFINITY, 0.0);
        for i in 0..n {
            let f = lo + (hi - lo) * i as f64 / (n - 1) as f64;
            let p = base.with_values(&[("F", f)]).unwrap();
            let s = simulate(&p, &RunOptions::default()).unwrap();
            if s.steady_speed > sweep_best {
                (sweep_best, sweep_f) = (s.steady_speed, f);
            }
        }
        assert!((sweep_f - 41.15).abs() < 0.1, "{sweep_f}");
        let problem = speed_problem(base, &["F=20:300"], &[]);
        let settings = Settings {
            budget: 60,
            ..Settings::default()
        };
        let out = problem.solve(&settings).unwrap();
        let b = out.best();
        assert!(out.trials.len() <= 60);
        assert!(
            b.assessment.objective >= sweep_best,
            "{} < {sweep_best}",
            b.assessment.objective
        );
        // Within one sweep step of the sweep's best point.
        assert!(
            (b.x[0] - sweep_f).abs() < (hi - lo) / (n - 1) as f64,
            "{:?}",
            b.x
        );
    }

    /// Re-simulating the best point gives its objective to the last bit, and every point the
    /// search calls feasible satisfies every constraint when its run is measured again.
    #[test]
    fn reported_points_reproduce_and_satisfy_the_constraints() {
        let base = Params::default().with_values(&[("t_end", 2.0)]).unwrap();
        let problem = speed_problem(
            base,
            &["F=0:300", "omega=5:120"],
            &["max_rel_disp<=0.1", "F<=150", "impacts>=1"],
        );
        let settings = Settings {
            budget: 150,
            seed: 3,
            ..Settings::default()
        };
        let out = problem.solve(&settings).unwrap();
        let b = out.best();
        assert!(b.assessment.feasible());
        let (p, s) = problem.run(&b.x).unwrap();
        assert_eq!(
            problem.objective.quantity.value(&p, &s).to_bits(),
            b.assessment.objective.to_bits()
        );
        for t in out.trials.iter().filter(|t| t.assessment.feasible()) {
            let (p, s) = problem.run(&t.x).unwrap();
            assert!(
                s.max_rel_disp <= 0.1 && p.drive("F") <= 150.0 && s.impacts >= 1,
                "{t:?}"
            );
        }
        // The history never gets worse.
        let history: Vec<f64> = out.best_so_far().into_iter().flatten().collect();
        assert!(history.windows(2).all(|w| w[1] >= w[0]));
        assert_eq!(history.last(), Some(&b.assessment.objective));
    }

    #[test]
    fn a_parameter_varied_twice_is_refused() {
        let e = Problem::new(
            Params::default(),
            vec![
                Range::parse(&Params::default(), "F=1:2").unwrap(),
                Range::parse(&Params::default(), "F=3:4").unwrap(),
            ],
            Objective::parse("mean_speed", None).unwrap(),
            vec![],
            RunOptions::default(),
        )
        .unwrap_err();
        assert_eq!(e, OptimizeError::DuplicateRange { key: "F" });
    }

    #[test]
    fn an_objective_undefined_everywhere_is_reported_instead_of_an_optimum() {
        // Without a drive (F = 0) nothing moves and the drive does no work: the efficiency
        // distance/drive_work is 0/0 at every point, and the cost of transport infinite.
        let problem = |objective: &str| {
            Problem::new(
                Params::default()
                    .with_values(&[("F", 0.0), ("t_end", 0.5)])
                    .unwrap(),
                vec![Range::parse(&Params::default(), "omega=20:120").unwrap()],
                Objective::parse(objective, None).unwrap(),
                vec![],
                RunOptions::default(),
            )
            .unwrap()
        };
        let settings = Settings {
            budget: 12,
            ..Settings::default()
        };
        for (objective, value) in [("efficiency", "NaN"), ("cost_of_transport", "inf")] {
            let p = problem(objective);
            let out = p.solve(&settings).unwrap();
            assert!(out.best_so_far().iter().all(Option::is_none));
            let text = p.undefined_objective(&out).expect("undefined everywhere");
            assert!(
                text.contains(&format!(
                    "`{objective}` is {value} at every simulated point"
                )),
                "{text}"
            );
        }
        // With a drive, the same search has an optimum.
        let p = Problem {
            base: Params::default().with_values(&[("t_end", 0.5)]).unwrap(),
            ..problem("efficiency")
        };
        assert_eq!(p.undefined_objective(&p.solve(&settings).unwrap()), None);
    }

    #[test]
    fn a_box_too_stiff_for_the_clock_is_found_at_its_corner() {
        // c1 up to 1e30 N/m: at the corner c1 = 1e30 the stop's time scale is below a clock
        // step at t_end = 5 s (the limit is 3.031e21 N/m).
        let p = Problem::new(
            Params::default(),
            vec![Range::parse(&Params::default(), "c1=1000:1e30").unwrap()],
            Objective::parse("steady_speed", None).unwrap(),
            vec![],
            RunOptions::default(),
        )
        .unwrap();
        let (x, e) = p.invalid_corner().unwrap();
        assert_eq!(x, [1e30]);
        assert!(
            matches!(e, ParamError::Combination { key: "c1", .. }),
            "{e}"
        );
    }

    #[test]
    fn an_undefined_objective_ranks_last_in_either_direction() {
        let undefined = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
        for sense in [Sense::Maximize, Sense::Minimize] {
            let finite = Assessment {
                objective: 1.0,
                violation: 0.0,
            };
            for objective in undefined {
                let a = Assessment {
                    objective,
                    violation: 0.0,
                };
                assert!(finite.better_than(&a, sense) && !a.better_than(&finite, sense));
            }
        }
    }

    #[test]
    fn a_box_whose_corner_cannot_run_is_found_before_the_search() {
        // A 5 s run at ω = 1 rad/s holds no whole period (6.28 s): 4 steady periods are
        // impossible there, at the corner ω = 1 (whatever F), and possible everywhere at
        // ω ≥ 6 rad/s (23.9 periods at 30 rad/s, 4.8 at 6).
        let problem = |omega: &str| {
            Problem::new(
                Params::default(),
                vec![
                    Range::parse(&Params::default(), "F=50:300").unwrap(),
                    Range::parse(&Params::default(), omega).unwrap(),
                ],
                Objective::parse("steady_speed", None).unwrap(),
                vec![],
                RunOptions {
                    steady_periods: Some(4),
                    ..RunOptions::default()
                },
            )
            .unwrap()
        };
        let bad = problem("omega=1:30");
        let (x, e) = bad.invalid_corner().unwrap();
        assert_eq!(x, [50.0, 1.0]);
        assert!(
            matches!(
                e,
                ParamError::BadOption {
                    name: "steady_periods",
                    ..
                }
            ),
            "{e}"
        );
        assert_eq!(bad.point_text(&x), "F = 50, omega = 1");
        assert_eq!(problem("omega=6:30").invalid_corner(), None);
    }
}
