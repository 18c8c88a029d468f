//! The brute-force orbit diagram: for each value of one parameter, a run past the transient
//! and the stroboscopic samples of the reduced state and the platform's advance per period.
//!
//! Values are independent (each run from the scenario's start, in any order, on any worker)
//! or chained: each run starts from the last state of the one before, the values swept up
//! ([`Direction::Up`]), down, or up and then down from where the upward sweep ended — the
//! usual way to see hysteresis, two attractors that coexist over a range of the parameter.

use super::orbit::check_periods;
use super::Section;
use crate::error::{FrontEnd, ParamError, SimError};

/// The order and starts of a diagram's runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Direction {
    /// Every value from the scenario's start (parallel).
    #[default]
    Independent,
    /// Values in increasing order, each from the last state of the one before.
    Up,
    /// Values in decreasing order, each from the last state of the one before.
    Down,
    /// Up, then down from where the upward sweep ended: every value twice.
    Both,
}

/// The directions' names, as the front ends spell them.
pub const DIRECTIONS: [&str; 4] = ["independent", "up", "down", "both"];

impl Direction {
    /// The direction called `name` ([`DIRECTIONS`]).
    pub fn from_name(name: &str) -> Option<Direction> {
        match name {
            "independent" => Some(Direction::Independent),
            "up" => Some(Direction::Up),
            "down" => Some(Direction::Down),
            "both" => Some(Direction::Both),
            _ => None,
        }
    }

    /// Its name.
    pub fn name(self) -> &'static str {
        DIRECTIONS[self as usize]
    }

    /// The runs of a diagram over `count` values: `(value index, the direction of the run)`,
    /// in the order they chain (any order for [`Direction::Independent`]).
    pub fn runs(self, count: usize) -> Vec<(usize, Direction)> {
        let up = (0..count).map(|i| (i, Direction::Up));
        let down = (0..count).rev().map(|i| (i, Direction::Down));
        match self {
            Direction::Independent => (0..count).map(|i| (i, Direction::Independent)).collect(),
            Direction::Up => up.collect(),
            Direction::Down => down.collect(),
            Direction::Both => up.chain(down).collect(),
        }
    }
}

/// How long each run of a diagram is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DiagramOptions {
    /// Periods run before recording.
    pub transient_periods: u32,
    /// Periods recorded.
    pub record_periods: u32,
}

/// The record's length where none is given, periods.
pub const DEFAULT_RECORD: u32 = 50;

impl Default for DiagramOptions {
    fn default() -> Self {
        DiagramOptions {
            transient_periods: super::orbit::DEFAULT_TRANSIENT,
            record_periods: DEFAULT_RECORD,
        }
    }
}

impl DiagramOptions {
    /// Check the options.
    pub fn validate(&self) -> Result<(), ParamError> {
        check_periods("transient_periods", self.transient_periods, 0)?;
        check_periods("record_periods", self.record_periods, 1)
    }
}

/// One value's run of a diagram.
#[derive(Clone, Debug, PartialEq)]
pub struct DiagramRun {
    /// The parameter's value.
    pub value: f64,
    /// The run's direction.
    pub direction: Direction,
    /// The reduced state at the start of each recorded period.
    pub samples: Vec<Vec<f64>>,
    /// The platform's advance over each recorded period, m.
    pub advances: Vec<f64>,
    /// The mean speed over the record, m/s.
    pub mean_speed: f64,
    /// The drive's period, s.
    pub period: f64,
    /// The reduced state at the end (where the next run of a chain starts).
    pub end: Vec<f64>,
}

/// The run at `key = value` of the map `base` from the reduced state `start` (`None`: the
/// parameters' own start).
pub fn run(
    base: &Section,
    key: &str,
    value: f64,
    start: Option<&[f64]>,
    direction: Direction,
    options: &DiagramOptions,
) -> Result<DiagramRun, SimError> {
    let section = base.with(key, value)?;
    let own = section.start();
    let mut s = start.map_or(own, <[f64]>::to_vec);
    if options.transient_periods > 0 {
        s = section
            .run(&s, options.transient_periods, false)?
            .end()
            .to_vec();
    }
    let rec = section.run(&s, options.record_periods, true)?;
    let n = options.record_periods as usize;
    let advances: Vec<f64> = rec.advances.windows(2).map(|w| w[1] - w[0]).collect();
    Ok(DiagramRun {
        value,
        direction,
        samples: rec.states[..n].to_vec(),
        advances,
        mean_speed: rec.advance() / (f64::from(options.record_periods) * section.period()),
        period: section.period(),
        end: rec.end().to_vec(),
    })
}

/// The runs of a diagram over `values` in `direction`, in their order
/// ([`Direction::runs`]): each from the scenario's start ([`Direction::Independent`]) or from
/// the end of the run before (after a failed run, from the scenario's start again). `each`
/// is called after every run with its place and may stop the diagram by returning `false`
/// (the runs so far are returned). A failed run is its error's message, its options
/// spelled as `front` spells them.
pub fn runs(
    base: &Section,
    key: &str,
    values: &[f64],
    direction: Direction,
    options: &DiagramOptions,
    front: FrontEnd,
    mut each: impl FnMut(usize, &Result<DiagramRun, String>) -> bool,
) -> Vec<(f64, Result<DiagramRun, String>)> {
    let mut out = Vec::new();
    let mut last: Option<Vec<f64>> = None;
    for (n, (i, dir)) in direction.runs(values.len()).into_iter().enumerate() {
        let start = match dir {
            Direction::Independent => None,
            _ => last.as_deref(),
        };
        let r = run(base, key, values[i], start, dir, options).map_err(|e| e.message(front));
        last = r.as_ref().ok().map(|r| r.end.clone());
        let go = each(n, &r);
        out.push((values[i], r));
        if !go {
            break;
        }
    }
    out
}
