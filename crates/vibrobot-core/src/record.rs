//! Recording a trajectory for plots and tables.

use crate::observe::{Event, Flow, Observer, Piece};

/// The spacing of a trajectory drawn from a run of `t_end` seconds whose fastest drive has the
/// period `period`: 200 samples per period, and at least 2,000 in all.
pub fn default_spacing(period: f64, t_end: f64) -> f64 {
    (period / 200.0).min(t_end / 2000.0)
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
            rows: Vec::new(),
        }
    }

    fn time(&self, k: u64) -> f64 {
        self.t0 + k as f64 * self.spacing
    }
}

impl<const N: usize, Mo: Copy> Observer<N, Mo> for Recorder<N, Mo> {
    fn start(&mut self, t: f64, x: &[f64; N], mode: Mo) -> Flow {
        self.t0 = t;
        self.next = 1;
        self.rows.push(Sample {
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
            self.rows.push(Sample {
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
        self.rows.push(Sample {
            t: e.t,
            x: e.x,
            mode: e.to,
            event: true,
        });
        Flow::Continue
    }

    fn finish(&mut self, t: f64, x: &[f64; N], mode: Mo) {
        if self.rows.last().is_none_or(|r| r.t < t) {
            self.rows.push(Sample {
                t,
                x: *x,
                mode,
                event: false,
            });
        }
    }
}
