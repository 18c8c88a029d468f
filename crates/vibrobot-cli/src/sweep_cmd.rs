//! `vibrobot sweep` and `vibrobot merge`: grids evaluated in parallel, journaled as they go,
//! resumable, shardable, merged, plotted.
//!
//! Results never depend on the order of evaluation: every row is computed from its point
//! index alone and the result file is written in index order at the end, from the journal's
//! rows. That is what makes `--threads`, `--resume` and `--shard` + `merge` give the same bytes.

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use anyhow::{anyhow, Context, Result};
use clap::ValueEnum;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use vibrobot_core::robots::library_spec;
use vibrobot_core::run::measure::measurement;
use vibrobot_core::study::sweep::{
    check_steady_periods, measurement_fields, Axis, Grid, Layout, Shard, SweepError, MAX_POINTS,
    STATUS_OK,
};
use vibrobot_core::study::{check_threads, MAX_THREADS};
use vibrobot_core::Params;
use vibrobot_core::RunOptions;

use crate::failure::Failure;
use crate::scenario::{self, ScenarioArgs};
use crate::signals::watch_signals;
use crate::table::{describe, sibling, Format, Journal, JournalError, Row, RunInfo, Table};
use vibrobot_plot::{HeatMap, LinePlot, Series, Style};

/// How shards slice the grid.
#[derive(Clone, Copy, ValueEnum)]
pub enum LayoutArg {
    /// Shard I takes points I, I+N, I+2N, … (balances the cost over the grid).
    Interleaved,
    /// Shard I takes one contiguous run of points.
    Contiguous,
}

/// Arguments of `vibrobot sweep`.
#[derive(clap::Args)]
pub struct SweepArgs {
    /// The robot and the parameters the grid starts from.
    #[command(flatten)]
    scenario: ScenarioArgs,
    /// Grid axis: COUNT values of KEY from START to STOP, both included (repeatable: several
    /// axes make a full factorial, the first varying slowest).
    #[arg(long = "grid", value_name = "KEY=START:STOP:COUNT", required = true)]
    grid: Vec<String>,
    /// Worker threads [default: one per core].
    #[arg(long, value_name = "N", allow_hyphen_values = true, value_parser = crate::count::count::<usize>)]
    threads: Option<usize>,
    /// Compute only the I-th of N slices of the grid (0 <= I < N), for `merge` to join.
    #[arg(long, value_name = "I/N")]
    shard: Option<String>,
    /// How --shard slices the grid.
    #[arg(long, value_enum, default_value = "interleaved", requires = "shard")]
    shard_layout: LayoutArg,
    /// Continue an interrupted sweep from its journal (FILE.journal), computing only the
    /// missing points.
    #[arg(long)]
    resume: bool,
    /// Run grids of more than 10 million points.
    #[arg(long)]
    force: bool,
    /// Result file: .csv or .parquet (a shard's part file with --shard).
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
    #[command(flatten)]
    plot: PlotArgs,
}

/// Arguments of `vibrobot merge`.
#[derive(clap::Args)]
pub struct MergeArgs {
    /// Part files written by `vibrobot sweep --shard` (CSV or Parquet).
    #[arg(value_name = "PART", required = true)]
    parts: Vec<PathBuf>,
    /// Merged result: .csv or .parquet.
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
    #[command(flatten)]
    plot: PlotArgs,
}

/// The plot of a sweep's result.
#[derive(clap::Args)]
pub struct PlotArgs {
    /// Also draw the result: .png or .svg (a line plot for one grid key, a heat map for two).
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
    /// Measurement drawn by --plot.
    #[arg(
        long,
        value_name = "NAME",
        default_value = "mean_speed",
        requires = "plot"
    )]
    plot_field: String,
}

fn input(e: impl Into<anyhow::Error>) -> Failure {
    Failure::Input(e.into())
}

fn run_err(e: impl Into<anyhow::Error>) -> Failure {
    Failure::Run(e.into())
}

/// `vibrobot sweep`.
pub fn sweep(args: SweepArgs) -> Result<(), Failure> {
    let sets = args.scenario.sets();
    let swept: Vec<&str> = args
        .grid
        .iter()
        .filter_map(|g| g.split_once('=').map(|(key, _)| key.trim()))
        .collect();
    scenario::refuse_set_of_varied(&sets, &swept, "`--grid`").map_err(input)?;
    let base = args.scenario.params().map_err(input)?;
    let axes = args
        .grid
        .iter()
        .map(|s| Axis::parse(&base, s))
        .collect::<Result<Vec<_>, _>>()
        .map_err(input)?;
    let limit = if args.force { u64::MAX } else { MAX_POINTS };
    let grid = Grid::new(axes, limit).map_err(input)?;
    let shard = args
        .shard
        .as_deref()
        .map(|s| Shard::parse(s, layout(args.shard_layout)))
        .transpose()
        .map_err(input)?;
    let threads = threads(args.threads)?;
    check_steady_periods(args.scenario.steady_periods)
        .map_err(|e| input(anyhow::Error::new(e).context("`--steady-periods 0`")))?;
    check_out(&args.out)?;
    let info = RunInfo {
        grid,
        base,
        steady_periods: args.scenario.steady_periods,
        shard,
    };
    if let Some(p) = &args.plot.plot {
        if shard.is_some() {
            return Err(input(anyhow!(
                "`--plot` draws a whole grid: plot when merging the parts (`vibrobot merge ... --plot {}`)",
                p.display()
            )));
        }
        check_plot(p, &info.grid, &args.plot.plot_field)?;
    }
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create `{}`", dir.display()))
            .map_err(run_err)?;
    }

    let journal_path = sibling(&args.out, ".journal");
    let (mut journal, done) = if journal_path.exists() {
        if !args.resume {
            return Err(input(anyhow!(
                "`{}` holds the finished points of an interrupted sweep: pass --resume to continue it, or delete it to start over",
                journal_path.display()
            )));
        }
        match Journal::resume(&journal_path, &info) {
            Ok(found) => found,
            Err(e @ JournalError::Mismatch { .. }) => return Err(input(e)),
            Err(e) => return Err(run_err(e)),
        }
    } else {
        if args.resume && already_complete(&args.out, &info) {
            eprintln!(
                "`{}` is already complete: nothing to resume",
                args.out.display()
            );
            return Ok(());
        }
        if args.resume {
            eprintln!(
                "no journal `{}`: nothing to resume, computing every point",
                journal_path.display()
            );
        }
        (
            Journal::create(&journal_path, &info).map_err(run_err)?,
            Vec::new(),
        )
    };
    if info.len() == 0 {
        // A job array larger than the grid: legitimate, but worth saying.
        eprintln!(
            "warning: shard {} holds none of the grid's {} points; its part is empty",
            args.shard.as_deref().unwrap_or(""),
            info.grid.len()
        );
    }
    let finished: HashSet<u64> = done.iter().map(|r| r.index).collect();
    let todo: Vec<u64> = info.indices().filter(|i| !finished.contains(i)).collect();
    if !done.is_empty() {
        eprintln!(
            "resuming: {} of {} points already in `{}`",
            finished.len(),
            info.len(),
            journal_path.display()
        );
    }

    let stop = Arc::new(AtomicBool::new(false));
    watch_signals(&stop).map_err(run_err)?;
    let bar = progress(info.len(), finished.len() as u64);
    let options = RunOptions {
        steady_periods: info.steady_periods,
        ..RunOptions::default()
    };
    let started = Instant::now();
    let mut rows = done;
    let computed = evaluate(
        &info.grid,
        &info.base,
        &options,
        &todo,
        threads,
        &stop,
        |row| {
            journal.append(std::slice::from_ref(&row))?;
            bar.inc(1);
            rows.push(row);
            Ok(())
        },
    );
    let elapsed = started.elapsed().as_secs_f64();
    bar.finish_and_clear();
    let computed = computed.map_err(run_err)?;
    if computed < todo.len() {
        return Err(Failure::Interrupted(anyhow!(
            "interrupted: {} of {} points are in `{}`; run the same command with --resume to finish",
            rows.len(),
            info.len(),
            journal_path.display()
        )));
    }

    rows.sort_by_key(|r| r.index);
    rows.dedup_by_key(|r| r.index);
    let table = Table { info, rows };
    table.write(&args.out).map_err(run_err)?;
    journal.remove().map_err(run_err)?;
    let failed = table.rows.iter().filter(|r| r.status != STATUS_OK).count();
    eprintln!(
        "{} point{} ({} failed) in {elapsed:.2} s: {} computed at {:.0} points/s on {threads} thread{}; wrote {}",
        table.rows.len(),
        if table.rows.len() == 1 { "" } else { "s" },
        failed,
        computed,
        computed as f64 / elapsed.max(1e-9),
        if threads == 1 { "" } else { "s" },
        args.out.display()
    );
    if let Some(first) = table.rows.first().filter(|_| failed == table.rows.len()) {
        // Nothing to plot or use: say so with the status of the first point.
        return Err(run_err(anyhow!(
            "every point failed (the rows are in `{}`); the first: {}",
            args.out.display(),
            first.status
        )));
    }
    if let Some(p) = &args.plot.plot {
        plot_table(&table, p, &args.plot.plot_field).map_err(run_err)?;
        eprintln!("wrote {}", p.display());
    }
    Ok(())
}

/// `vibrobot merge`.
pub fn merge(args: MergeArgs) -> Result<(), Failure> {
    check_out(&args.out)?;
    let mut parts = Vec::with_capacity(args.parts.len());
    for p in &args.parts {
        parts.push(Table::read(p).map_err(input)?);
    }
    let whole = parts[0].info.whole();
    if let Some(p) = &args.plot.plot {
        check_plot(p, &whole.grid, &args.plot.plot_field)?;
    }
    for (t, path) in parts.iter().zip(&args.parts).skip(1) {
        if t.info.whole() != whole {
            return Err(input(anyhow!(
                "`{}` is from a different sweep than `{}`:\n  {}\n  {}",
                path.display(),
                args.parts[0].display(),
                describe(&t.info),
                describe(&parts[0].info)
            )));
        }
    }
    for (t, path) in parts.iter().zip(&args.parts) {
        if t.rows.len() as u64 != t.info.len() {
            return Err(input(anyhow!(
                "`{}` holds {} of the {} points of its shard{}: it is incomplete",
                path.display(),
                t.rows.len(),
                t.info.len(),
                t.info.shard.map(|s| format!(" {s}")).unwrap_or_default()
            )));
        }
    }
    let total = whole.grid.len();
    let mut owner: Vec<Option<usize>> = vec![None; total as usize];
    for (k, t) in parts.iter().enumerate() {
        for r in &t.rows {
            if let Some(other) = owner[r.index as usize] {
                return Err(input(anyhow!(
                    "`{}` and `{}` both hold point {} ({}): the parts overlap{}",
                    args.parts[other].display(),
                    args.parts[k].display(),
                    r.index,
                    point_text(&whole.grid, r.index),
                    shard_pair(&parts[other].info, &t.info)
                )));
            }
            owner[r.index as usize] = Some(k);
        }
    }
    let missing: Vec<u64> = (0..total)
        .filter(|&i| owner[i as usize].is_none())
        .collect();
    if let Some(&first) = missing.first() {
        return Err(input(anyhow!(
            "{} of the {} points are in no part (the first is point {first}, {}){}",
            missing.len(),
            total,
            point_text(&whole.grid, first),
            missing_shards(&parts)
        )));
    }
    let mut rows: Vec<Row> = parts.into_iter().flat_map(|t| t.rows).collect();
    rows.sort_by_key(|r| r.index);
    let table = Table { info: whole, rows };
    table.write(&args.out).map_err(run_err)?;
    eprintln!(
        "merged {} parts, {} points; wrote {}",
        args.parts.len(),
        total,
        args.out.display()
    );
    if let Some(p) = &args.plot.plot {
        plot_table(&table, p, &args.plot.plot_field).map_err(run_err)?;
        eprintln!("wrote {}", p.display());
    }
    Ok(())
}

/// Whether `out` already holds this run's complete result (a part, or a Parquet file, carry
/// their run's description; a plain CSV result does not, and is computed again).
fn already_complete(out: &Path, info: &RunInfo) -> bool {
    let readable = info.shard.is_some() || Format::of(out) == Some(Format::Parquet);
    readable
        && out.exists()
        && Table::read(out).is_ok_and(|t| t.info == *info && t.rows.len() as u64 == info.len())
}

fn point_text(grid: &Grid, index: u64) -> String {
    grid.axes()
        .iter()
        .zip(grid.values(index))
        .map(|(a, v)| format!("{} = {v}", a.key))
        .collect::<Vec<_>>()
        .join(", ")
}

fn shard_pair(a: &RunInfo, b: &RunInfo) -> String {
    let name = |i: &RunInfo| {
        i.shard
            .map_or("the whole grid".to_string(), |s| format!("shard {s}"))
    };
    format!(" ({} and {})", name(a), name(b))
}

/// Which shards are absent, when all parts slice the grid the same way.
fn missing_shards(parts: &[Table]) -> String {
    let Some(first) = parts[0].info.shard else {
        return String::new();
    };
    if parts.iter().any(|t| {
        t.info
            .shard
            .is_none_or(|s| s.count != first.count || s.layout != first.layout)
    }) {
        return String::new();
    }
    let present: HashSet<u64> = parts
        .iter()
        .filter_map(|t| t.info.shard.map(|s| s.index))
        .collect();
    let absent: Vec<String> = (0..first.count)
        .filter(|i| !present.contains(i))
        .map(|i| format!("{i}/{}", first.count))
        .collect();
    format!(
        "; missing shard{}: {}",
        if absent.len() == 1 { "" } else { "s" },
        absent.join(", ")
    )
}

fn layout(l: LayoutArg) -> Layout {
    match l {
        LayoutArg::Interleaved => Layout::Interleaved,
        LayoutArg::Contiguous => Layout::Contiguous,
    }
}

fn threads(requested: Option<usize>) -> Result<usize, Failure> {
    match check_threads(requested) {
        Err(_) => Err(input(anyhow!(
            "`--threads {}`: use 1 to {MAX_THREADS} worker threads",
            requested.unwrap_or(0)
        ))),
        Ok(Some(n)) => Ok(n),
        Ok(None) => Ok(std::thread::available_parallelism().map_or(1, |n| n.get())),
    }
}

fn check_out(out: &Path) -> Result<(), Failure> {
    match Format::of(out) {
        Some(_) => Ok(()),
        None => Err(input(anyhow!(
            "`--out {}`: the result is written as CSV or Parquet; name it FILE.csv or FILE.parquet",
            out.display()
        ))),
    }
}

fn check_plot(plot: &Path, grid: &Grid, field: &str) -> Result<(), Failure> {
    let ext = plot
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if !matches!(ext.as_deref(), Some("png" | "svg")) {
        return Err(input(anyhow!(
            "`--plot {}`: name it FILE.png or FILE.svg",
            plot.display()
        )));
    }
    if grid.axes().len() > 2 {
        return Err(input(anyhow!(
            "`--plot` draws one grid key (a line plot) or two (a heat map); this grid has {}",
            grid.axes().len()
        )));
    }
    if !measurement_fields().iter().any(|(n, _)| *n == field) {
        return Err(input(anyhow!(
            "`--plot-field {field}` is not a measurement; choose one of: {}",
            measurement_fields()
                .iter()
                .map(|(n, _)| *n)
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    Ok(())
}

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
fn progress(len: u64, done: u64) -> ProgressBar {
    let bar = ProgressBar::new(len);
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:40} {pos}/{len} points  {per_sec}  elapsed {elapsed}  ETA {eta}",
        )
        .expect("valid template"),
    );
    bar.set_position(done);
    bar.reset_eta();
    bar
}

/// Meaning and unit of a measurement, for axis labels.
fn field_label(field: &str) -> (&'static str, &'static str) {
    measurement(field).map_or(("", "-"), |m| (m.meaning, m.unit))
}

fn with_unit(text: &str, unit: &str) -> String {
    if unit == "-" {
        text.to_string()
    } else {
        format!("{text}, {unit}")
    }
}

/// Axis label of a grid key: meaning, key and unit.
pub fn key_label(key: &str) -> String {
    let spec = library_spec(key).expect("grid keys are parameters");
    with_unit(&format!("{} {key}", spec.meaning), spec.unit)
}

/// Axis label of a measurement.
pub fn field_axis_label(field: &str) -> String {
    let (meaning, unit) = field_label(field);
    with_unit(&format!("{meaning} ({field})"), unit)
}

/// Draw `field` of a table: a line plot with markers over one grid key, a heat map over two.
pub fn plot_table(table: &Table, path: &Path, field: &str) -> Result<()> {
    let k = measurement_fields()
        .iter()
        .position(|(n, _)| *n == field)
        .ok_or_else(|| anyhow!("unknown measurement `{field}`"))?;
    let value = |r: &Row| r.fields.as_ref().map_or(f64::NAN, |f| f[k].as_f64());
    let axes = table.info.grid.axes();
    let (meaning, _) = field_label(field);
    let mut title = meaning.to_string();
    if let Some(first) = title.get_mut(0..1) {
        first.make_ascii_uppercase();
    }
    match axes {
        [a] => {
            let (x, y): (Vec<f64>, Vec<f64>) = table
                .rows
                .iter()
                .map(|r| (r.grid[0], value(r)))
                .filter(|(_, y)| y.is_finite())
                .unzip();
            if x.is_empty() {
                return Err(anyhow!("no point of the sweep finished: nothing to plot"));
            }
            let title = format!("{title} over {}", a.key);
            let x_label = key_label(a.key);
            let y_label = field_axis_label(field);
            LinePlot {
                title: &title,
                x_label: &x_label,
                y_label: &y_label,
                series: vec![Series {
                    label: field,
                    x: &x,
                    y: &y,
                }],
                points: vec![],
                style: Style::LinesAndMarkers,
            }
            .write(path)?;
        }
        [a, b] => {
            let x: Vec<f64> = a.values().collect();
            let y: Vec<f64> = b.values().collect();
            // Rows are a-major (b fastest); the heat map wants z[j·nx + i] at (x[i], y[j]).
            let (nx, ny) = (x.len(), y.len());
            let mut z = vec![f64::NAN; nx * ny];
            for r in &table.rows {
                let c = table.info.grid.coordinates(r.index);
                z[c[1] as usize * nx + c[0] as usize] = value(r);
            }
            let title = format!("{title} over ({}, {})", a.key, b.key);
            let (x_label, y_label) = (key_label(a.key), key_label(b.key));
            let z_label = field_axis_label(field);
            HeatMap {
                title: &title,
                x_label: &x_label,
                y_label: &y_label,
                z_label: &z_label,
                x: &x,
                y: &y,
                z: &z,
                level: None,
                marks: &[],
            }
            .write(path)?;
        }
        _ => return Err(SweepError::NoAxes.into()),
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use vibrobot_core::simulate;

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

    #[test]
    fn labels_carry_units() {
        assert_eq!(
            key_label("omega"),
            "excitation circular frequency omega, rad/s"
        );
        assert_eq!(key_label("f1"), "friction coefficient platform-ground f1");
        assert_eq!(
            field_axis_label("mean_speed"),
            "mean platform speed (mean_speed), m/s"
        );
        for (name, _) in measurement_fields() {
            assert!(!field_label(name).0.is_empty(), "{name} has no label");
        }
    }
}
