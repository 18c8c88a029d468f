//! Recording a trajectory for plots and tables: samples of the state while the run goes
//! ([`Recorder`]), turned into the robot's columns ([`Trajectory`]) by the run pipeline.

use crate::error::{Num, ParamError};
use crate::report::Real;
use crate::robot::{Column, ColumnKind};
use vibrobot_hybrid::observe::{Event, Flow, Observer, Piece};

/// The most evenly spaced samples a recording takes: ten million rows (about a gigabyte with
/// the columns a front end makes of them). Every mode switch adds a row besides.
pub const MAX_SAMPLES: f64 = 1e7;

/// The spacing of a trajectory drawn from a run of `t_end` seconds whose fastest drive has the
/// period `period`: 200 samples per period, and at least 2,000 in all — but no more than
/// [`MAX_SAMPLES`].
pub fn default_spacing(period: f64, t_end: f64) -> f64 {
    (period / 200.0)
        .min(t_end / 2000.0)
        .max(t_end / MAX_SAMPLES)
}

/// Whether `spacing` (s) can record a run of `t_end` seconds: a finite time > 0 that gives at
/// most [`MAX_SAMPLES`] samples. The error names the option `spacing`.
pub fn check_spacing(spacing: f64, t_end: f64) -> Result<(), ParamError> {
    let least = t_end / MAX_SAMPLES;
    if spacing.is_finite() && spacing > 0.0 && spacing >= least {
        return Ok(());
    }
    Err(ParamError::BadOption {
        name: "spacing",
        value: spacing,
        expected: format!(
            "a finite time of at least t_end/{MAX_SAMPLES:e} = {} s (at most {MAX_SAMPLES:e} samples)",
            Num(least)
        ),
    })
}

/// One recorded instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample<const N: usize, Mo> {
    /// Time, s.
    pub t: f64,
    /// State.
    pub x: [f64; N],
    /// Mode in force from this instant on.
    pub mode: Mo,
    /// Whether this row is a mode switch.
    pub event: bool,
}

/// Records the state at evenly spaced times (by index: `t0 + k·spacing`), at every event and at
/// the start and end of the run.
pub struct Recorder<const N: usize, Mo> {
    spacing: f64,
    t0: f64,
    next: u64,
    /// The time of the last row taken (the rows may have been streamed away since).
    last: f64,
    /// The recorded rows, in time order.
    pub rows: Vec<Sample<N, Mo>>,
}

impl<const N: usize, Mo> Recorder<N, Mo> {
    /// Record every `spacing` seconds (and at every event).
    pub fn new(spacing: f64) -> Self {
        Recorder {
            spacing,
            t0: 0.0,
            next: 1,
            last: f64::NEG_INFINITY,
            rows: Vec::new(),
        }
    }

    fn take(&mut self, sample: Sample<N, Mo>) {
        self.last = sample.t;
        self.rows.push(sample);
    }

    fn time(&self, k: u64) -> f64 {
        self.t0 + k as f64 * self.spacing
    }
}

impl<const N: usize, Mo: Copy> Observer<N, Mo> for Recorder<N, Mo> {
    fn start(&mut self, t: f64, x: &[f64; N], mode: Mo) -> Flow {
        self.t0 = t;
        self.next = 1;
        self.take(Sample {
            t,
            x: *x,
            mode,
            event: false,
        });
        Flow::Continue
    }

    fn piece<P: Piece<N>>(&mut self, mode: Mo, piece: &P) -> Flow {
        let mut x = [0.0; N];
        while self.time(self.next) <= piece.t1() {
            let t = self.time(self.next);
            piece.eval(t, &mut x);
            self.take(Sample {
                t,
                x,
                mode,
                event: false,
            });
            self.next += 1;
        }
        Flow::Continue
    }

    fn event(&mut self, e: &Event<N, Mo>) -> Flow {
        self.take(Sample {
            t: e.t,
            x: e.x,
            mode: e.to,
            event: true,
        });
        Flow::Continue
    }

    fn finish(&mut self, t: f64, x: &[f64; N], mode: Mo) {
        if self.last < t {
            self.take(Sample {
                t,
                x: *x,
                mode,
                event: false,
            });
        }
    }
}

/// Where a streamed recording goes ([`crate::robots::run_streaming`]): each row in the robot's
/// columns as the run produces it, so that a recording of any length takes no memory of its
/// own. A sink that cannot take a row (a full disk) returns [`Flow::Stop`], which ends the run
/// there, and keeps its error to report.
pub trait RowSink {
    /// One row: its time, values (in the order of the value columns), mode code and whether it
    /// is a mode switch.
    fn row(&mut self, t: f64, values: &[f64], mode: &str, event: bool) -> Flow;
}

/// One row of a trajectory in `columns` as CSV fields (numbers as the shortest text that reads
/// back to the same value, [`Real`]): the line of `trajectory.csv`, whether the rows were kept
/// ([`Trajectory::csv_row`]) or streamed.
pub fn csv_line(
    columns: &[Column],
    t: f64,
    values: &[f64],
    mode: &str,
    event: bool,
    out: &mut String,
) {
    use std::fmt::Write as _;
    out.clear();
    let mut value = values.iter();
    for (k, c) in columns.iter().enumerate() {
        if k > 0 {
            out.push(',');
        }
        let _ = match c.kind {
            ColumnKind::Time => write!(out, "{}", Real(t)),
            ColumnKind::Value => {
                write!(out, "{}", Real(*value.next().expect("a value per column")))
            }
            ColumnKind::Mode => write!(out, "{mode}"),
            ColumnKind::Event => write!(out, "{}", u8::from(event)),
        };
    }
}

/// The CSV header of a trajectory in `columns`: their names joined by commas.
pub fn csv_header(columns: &[Column]) -> String {
    columns.iter().map(|c| c.name).collect::<Vec<_>>().join(",")
}

/// A recorded trajectory in its robot's columns ([`crate::robot::Robot::columns`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    /// The columns, in the order of `trajectory.csv`.
    pub columns: &'static [Column],
    /// Time of each row, s.
    pub t: Vec<f64>,
    /// The [`ColumnKind::Value`] columns, one vector each, in the order of `columns`.
    pub values: Vec<Vec<f64>>,
    /// Each row's mode, an index into `mode_codes`.
    pub modes: Vec<u32>,
    /// The distinct mode codes, in order of first appearance.
    pub mode_codes: Vec<String>,
    /// Whether each row is a mode switch.
    pub events: Vec<bool>,
}

impl Trajectory {
    /// An empty trajectory with these columns.
    pub fn new(columns: &'static [Column]) -> Self {
        let n = columns
            .iter()
            .filter(|c| c.kind == ColumnKind::Value)
            .count();
        Trajectory {
            columns,
            t: Vec::new(),
            values: vec![Vec::new(); n],
            modes: Vec::new(),
            mode_codes: Vec::new(),
            events: Vec::new(),
        }
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether there is no row.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Append a row: its time, values (in the order of the value columns), mode code and
    /// whether it is a mode switch.
    pub fn push(&mut self, t: f64, values: &[f64], mode: String, event: bool) {
        debug_assert_eq!(values.len(), self.values.len());
        self.t.push(t);
        for (column, &v) in self.values.iter_mut().zip(values) {
            column.push(v);
        }
        let index = match self.mode_codes.iter().position(|c| *c == mode) {
            Some(i) => i,
            None => {
                self.mode_codes.push(mode);
                self.mode_codes.len() - 1
            }
        };
        self.modes.push(index as u32);
        self.events.push(event);
    }

    /// The values of the column `name` (`t` or a value column).
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        if name == "t" {
            return Some(&self.t);
        }
        self.columns
            .iter()
            .filter(|c| c.kind == ColumnKind::Value)
            .position(|c| c.name == name)
            .map(|i| self.values[i].as_slice())
    }

    /// The mode code of row `i`.
    pub fn mode(&self, i: usize) -> &str {
        &self.mode_codes[self.modes[i] as usize]
    }

    /// The CSV header: the column names joined by commas ([`csv_header`]).
    pub fn header(&self) -> String {
        csv_header(self.columns)
    }

    /// Row `i` as CSV fields, in the order of the columns ([`csv_line`]).
    pub fn csv_row(&self, i: usize, out: &mut String) {
        let values: Vec<f64> = self.values.iter().map(|c| c[i]).collect();
        csv_line(
            self.columns,
            self.t[i],
            &values,
            self.mode(i),
            self.events[i],
            out,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_spacing_gives_at_most_the_most_samples() {
        // 200 per period of 2π/30 s over 5 s: 4,775 samples.
        let p = std::f64::consts::TAU / 30.0;
        assert_eq!(default_spacing(p, 5.0), p / 200.0);
        // At least 2,000 over a run shorter than ten periods.
        assert_eq!(default_spacing(p, 0.5), 0.5 / 2000.0);
        // A fast drive over a long run would take 3e9 samples: capped at 1e7.
        let fast = std::f64::consts::TAU / 1e4;
        assert_eq!(default_spacing(fast, 1000.0), 1000.0 / MAX_SAMPLES);
        check_spacing(default_spacing(fast, 1000.0), 1000.0).unwrap();
    }

    #[test]
    fn a_spacing_that_takes_too_many_samples_is_refused_by_name() {
        check_spacing(5e-7, 5.0).unwrap(); // exactly 1e7 samples
        for bad in [4.9e-7, 1e-12, 0.0, -1.0, f64::NAN, f64::INFINITY] {
            let e = check_spacing(bad, 5.0).unwrap_err().to_string();
            assert!(e.contains("`spacing`") && e.contains("5e-7 s"), "{e}");
        }
    }
}
