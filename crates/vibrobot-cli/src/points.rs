//! Grid points evaluated in parallel, each into its row as soon as it is done: the engine of
//! `sweep` (and of `reproduce`'s grids).
//!
//! Results never depend on the order of evaluation: every row is computed from its point
//! index alone.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;

use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use vibrobot_core::study::sweep::Grid;
use vibrobot_core::{Params, RunOptions};

use crate::table::Row;

/// Evaluate `indices` of `grid` on `threads` workers, handing each finished row to `sink` at
/// once, from the worker that computed it (so in completion order, one row at a time). Points
/// not yet started when `stop` is set are skipped; returns how many were computed. A failed
/// point is a row with its error as status, never an error of the whole evaluation; an error
/// of `sink` stops the evaluation and is returned.
pub fn evaluate(
    grid: &Grid,
    base: &Params,
    options: &RunOptions,
    indices: &[u64],
    threads: usize,
    stop: &AtomicBool,
    sink: impl FnMut(Row) -> Result<()> + Send,
) -> Result<usize> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("cannot start the worker threads")?;
    // The workers hand rows over themselves: no collecting thread to wake, and a row is on
    // its way to disk as soon as it exists.
    let state = Mutex::new((sink, Ok(()), 0usize));
    pool.install(|| {
        indices.par_iter().for_each(|&i| {
            if stop.load(Ordering::Relaxed) {
                return;
            }
            let row = evaluate_point(grid, base, options, i);
            let mut guard = state.lock().unwrap_or_else(|e| e.into_inner());
            let (sink, result, computed) = &mut *guard;
            if result.is_ok() {
                match sink(row) {
                    Ok(()) => *computed += 1,
                    Err(e) => {
                        *result = Err(e);
                        stop.store(true, Ordering::SeqCst);
                    }
                }
            }
        });
    });
    let (_, result, computed) = state.into_inner().unwrap_or_else(|e| e.into_inner());
    result.map(|()| computed)
}

/// One point's row; a panic inside the simulator becomes the point's status.
fn evaluate_point(grid: &Grid, base: &Params, options: &RunOptions, index: u64) -> Row {
    let values = grid.values(index);
    match std::panic::catch_unwind(|| grid.evaluate(base, options, index)) {
        Ok(outcome) => Row::new(index, values, &outcome),
        Err(payload) => Row {
            index,
            grid: values,
            fields: None,
            status: vibrobot_core::study::sweep::panic_status(payload.as_ref()),
        },
    }
}

/// Progress on stderr (points done, rate, ETA); draws nothing when stderr is not a terminal.
pub fn progress(len: u64, done: u64) -> ProgressBar {
    progress_of(len, done, "points")
}

/// Progress on stderr counting `what` (`done` of `len` already), as [`progress`] does points.
pub fn progress_of(len: u64, done: u64, what: &str) -> ProgressBar {
    let bar = ProgressBar::new(len);
    bar.set_style(
        ProgressStyle::with_template(&format!(
            "{{bar:40}} {{pos}}/{{len}} {what}  {{per_sec}}  elapsed {{elapsed}}  ETA {{eta}}"
        ))
        .expect("valid template"),
    );
    bar.set_position(done);
    bar.reset_eta();
    bar
}

#[cfg(test)]
mod tests {
    use super::*;
    use vibrobot_core::simulate;
    use vibrobot_core::study::sweep::{Axis, MAX_POINTS};

    #[test]
    fn evaluation_order_does_not_change_rows() {
        let grid = Grid::new(
            vec![
                Axis::parse(&Params::default(), "omega=20:60:5").unwrap(),
                Axis::parse(&Params::default(), "F=50:300:4").unwrap(),
            ],
            MAX_POINTS,
        )
        .unwrap();
        let base = Params::default().with_values(&[("t_end", 0.5)]).unwrap();
        let opts = RunOptions::default();
        let all: Vec<u64> = (0..grid.len()).collect();
        let collect = |threads| {
            let mut rows = Vec::new();
            let stop = AtomicBool::new(false);
            let n = evaluate(&grid, &base, &opts, &all, threads, &stop, |r| {
                rows.push(r);
                Ok(())
            })
            .unwrap();
            assert_eq!(n, 20);
            rows.sort_by_key(|r| r.index);
            rows
        };
        let one = collect(1);
        assert_eq!(one, collect(3));
        // Row 6 is (omega[1], F[2]) = (30, 216.666…): exactly simulate() there.
        let force = 50.0 + 2.0 * (250.0 / 3.0);
        let p = base.with_values(&[("omega", 30.0), ("F", force)]).unwrap();
        let s = simulate(&p, &opts).unwrap();
        assert_eq!(one[6], Row::new(6, vec![30.0, force], &Ok(s)));
    }

    #[test]
    fn a_stopped_evaluation_skips_the_rest() {
        let grid = Grid::new(
            vec![Axis::parse(&Params::default(), "omega=20:60:50").unwrap()],
            MAX_POINTS,
        )
        .unwrap();
        let all: Vec<u64> = (0..grid.len()).collect();
        let stop = AtomicBool::new(true);
        let base = Params::default().with_values(&[("t_end", 0.1)]).unwrap();
        let n = evaluate(&grid, &base, &RunOptions::default(), &all, 2, &stop, |_| {
            Ok(())
        })
        .unwrap();
        assert_eq!(n, 0);
    }
}
