//! What a trajectory's plots are drawn from, in bounded memory: every row of a recording short
//! enough to keep, or else the envelope of a long one.
//!
//! A line plot of a long run draws many rows into each pixel column; what shows of them is
//! their range. So past [`KEEP_ALL`] rows the time axis is cut into [`BUCKETS`] equal spans
//! (several per pixel column of any figure the CLI draws), and of each span only the rows that
//! set its look are kept: the first and the last (the line enters and leaves there) and, for
//! each plotted series, the row of its least and of its greatest value — at most eight rows a
//! span, whatever the run's length. A run of the README (5 s, about 5,000 rows) keeps every
//! row, so its plots are those of the whole recording.

/// Rows kept as they are: a recording expected to hold at most this many is drawn whole.
pub const KEEP_ALL: f64 = 100_000.0;

/// Spans of the time axis of a long recording.
pub const BUCKETS: f64 = 4_000.0;

/// The series of a trajectory's figures: time, then `x1`, `x2`, `v2`.
pub type Row = [f64; 4];

/// The rows a trajectory's plots are drawn from, taken one at a time as a run produces them.
pub struct PlotSamples {
    /// Duration of a span; `None`: every row is kept.
    span: Option<(f64, f64)>,
    /// The span being filled and its rows that count.
    current: Option<(i64, Extremes)>,
    rows: Vec<Row>,
}

/// The rows of one span that set its look.
#[derive(Clone, Copy)]
struct Extremes {
    first: Row,
    last: Row,
    low: [Row; 3],
    high: [Row; 3],
}

impl Extremes {
    fn new(row: Row) -> Self {
        Extremes {
            first: row,
            last: row,
            low: [row; 3],
            high: [row; 3],
        }
    }

    fn take(&mut self, row: Row) {
        self.last = row;
        for s in 0..3 {
            if row[s + 1] < self.low[s][s + 1] {
                self.low[s] = row;
            }
            if row[s + 1] > self.high[s][s + 1] {
                self.high[s] = row;
            }
        }
    }

    /// Its rows in time order, each once.
    fn rows(&self) -> Vec<Row> {
        let mut rows = vec![self.first, self.last];
        rows.extend(self.low);
        rows.extend(self.high);
        rows.sort_by(|a, b| a[0].total_cmp(&b[0]));
        rows.dedup_by(|a, b| a[0].to_bits() == b[0].to_bits());
        rows
    }
}

impl PlotSamples {
    /// For a recording from `t0` to `t_end` expected to hold about `rows` rows.
    pub fn new(t0: f64, t_end: f64, rows: f64) -> Self {
        let span = (rows > KEEP_ALL).then(|| (t0, (t_end - t0) / BUCKETS));
        PlotSamples {
            span,
            current: None,
            rows: Vec::new(),
        }
    }

    /// The next row (rows come in time order).
    pub fn push(&mut self, row: Row) {
        let Some((t0, width)) = self.span else {
            self.rows.push(row);
            return;
        };
        let bucket = ((row[0] - t0) / width).floor() as i64;
        match &mut self.current {
            Some((b, extremes)) if *b == bucket => extremes.take(row),
            _ => {
                self.close();
                self.current = Some((bucket, Extremes::new(row)));
            }
        }
    }

    fn close(&mut self) {
        if let Some((_, extremes)) = self.current.take() {
            self.rows.extend(extremes.rows());
        }
    }

    /// The rows kept, as the columns `[t, x1, x2, v2]`.
    pub fn columns(mut self) -> [Vec<f64>; 4] {
        self.close();
        let mut out: [Vec<f64>; 4] = Default::default();
        for row in &self.rows {
            for (column, v) in out.iter_mut().zip(row) {
                column.push(*v);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wave(n: usize, t_end: f64) -> Vec<Row> {
        (0..n)
            .map(|i| {
                let t = t_end * i as f64 / (n - 1) as f64;
                [t, (7.0 * t).sin(), 0.01 * t, (31.0 * t).cos()]
            })
            .collect()
    }

    #[test]
    fn a_short_recording_keeps_every_row() {
        let rows = wave(5_000, 5.0);
        let mut d = PlotSamples::new(0.0, 5.0, rows.len() as f64);
        rows.iter().for_each(|r| d.push(*r));
        let [t, x1, x2, v2] = d.columns();
        assert_eq!(t.len(), rows.len());
        for (i, r) in rows.iter().enumerate() {
            assert_eq!([t[i], x1[i], x2[i], v2[i]], *r);
        }
    }

    #[test]
    fn a_long_recording_keeps_each_spans_range_in_bounded_rows() {
        // 10⁶ rows into 4,000 spans: at most 8 rows a span, and each span's least and
        // greatest value of every series, its first and its last row, are among them.
        let n = 1_000_000;
        let rows = wave(n, 1_000.0);
        let mut d = PlotSamples::new(0.0, 1_000.0, n as f64);
        rows.iter().for_each(|r| d.push(*r));
        let [t, x1, x2, v2] = d.columns();
        assert!(t.len() <= 8 * BUCKETS as usize, "{}", t.len());
        assert!(t.windows(2).all(|w| w[0] < w[1]), "time order");
        let kept: Vec<Row> = (0..t.len()).map(|i| [t[i], x1[i], x2[i], v2[i]]).collect();
        let width = 1_000.0 / BUCKETS;
        for span in [0usize, 1, 1234, 3999] {
            let inside = |r: &&Row| ((r[0] / width).floor() as usize).min(3999) == span;
            let all: Vec<&Row> = rows.iter().filter(inside).collect();
            let some: Vec<&Row> = kept.iter().filter(inside).collect();
            assert_eq!(some.first(), all.first(), "span {span}");
            assert_eq!(some.last(), all.last(), "span {span}");
            for s in 1..4 {
                let range = |rs: &[&Row]| {
                    rs.iter()
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), r| {
                            (lo.min(r[s]), hi.max(r[s]))
                        })
                };
                assert_eq!(range(&some), range(&all), "span {span}, series {s}");
            }
        }
    }
}
