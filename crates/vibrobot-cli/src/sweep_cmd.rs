//! `vibrobot sweep`: a grid evaluated in parallel ([`crate::points`]), journaled as it goes,
//! resumable, shardable (for `vibrobot merge`), plotted.
//!
//! Results never depend on the order of evaluation: every row is computed from its point
//! index alone and the result file is written in index order at the end, from the journal's
//! rows. That is what makes `--threads`, `--resume` and `--shard` + `merge` give the same bytes.
//!
//! A sweep holds the lock `FILE.lock` of its `--out FILE` while it runs ([`crate::lock`]): a
//! second sweep on the same output is refused, naming the process that holds it.

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Instant;

use anyhow::{anyhow, Context};
use clap::ValueEnum;
use vibrobot_core::study::sweep::{
    check_steady_periods, Axis, Grid, Layout, Shard, MAX_POINTS, STATUS_OK,
};
use vibrobot_core::study::{check_threads, MAX_THREADS};
use vibrobot_core::RunOptions;

use crate::failure::{input, run_err, Failure};
use crate::lock::OutputLock;
use crate::points::{evaluate, progress};
use crate::scenario::{self, ScenarioArgs};
use crate::signals::watch_signals;
use crate::table::{check_out, sibling, Format, Journal, JournalError, RunInfo, Table};
use crate::table_plot::{check_plot, plot_table, PlotArgs};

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
    /// Worker threads, 1 to 1024 [default: one per core].
    #[arg(long, value_name = "N", allow_hyphen_values = true, value_parser = crate::count::threads)]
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
    check_out(&args.out).map_err(input)?;
    let info = RunInfo {
        grid,
        base,
        steady_periods: args.scenario.steady_periods,
        shard,
    };
    check_memory(info.len(), args.shard.is_some()).map_err(input)?;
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

    // Held until the sweep ends: the journal, the temporary file and the result are this
    // sweep's alone (see `crate::lock`).
    let _lock = OutputLock::acquire_or_refuse(
        &sibling(&args.out, ".lock"),
        &format!("`{}`", args.out.display()),
        "another sweep writing it",
        "wait for it to end, or write to another --out",
    )?;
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

/// Whether `out` already holds this run's complete result (a part, or a Parquet file, carry
/// their run's description; a plain CSV result does not, and is computed again).
fn already_complete(out: &Path, info: &RunInfo) -> bool {
    let readable = info.shard.is_some() || Format::of(out) == Some(Format::Parquet);
    readable
        && out.exists()
        && Table::read(out).is_ok_and(|t| t.info == *info && t.rows.len() as u64 == info.len())
}

/// Memory a sweep holds per point until it writes its result in index order: the row
/// (measured: 580 MB resident for 10⁶ points) and its index in the list of points to do.
const BYTES_PER_POINT: u64 = 600;

/// The memory this system has available, bytes (`MemAvailable` of `/proc/meminfo`; `None`
/// where that cannot be read).
fn available_memory() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Refuse, before anything is computed, a sweep of `points` whose rows would not fit in the
/// memory available (`--force` lifts the limit on the count, not this one): a grid of 10¹¹
/// points with `--force` used to abort allocating its list of points, a 1.8e19-point one to be
/// killed by the system.
fn check_memory(points: u64, sharded: bool) -> anyhow::Result<()> {
    let Some(available) = available_memory() else {
        return Ok(());
    };
    let needed = points.saturating_mul(BYTES_PER_POINT);
    if needed <= available {
        return Ok(());
    }
    let gb = |b: u64| b as f64 / 1e9;
    let shards = needed.div_ceil(available / 2).max(2);
    Err(anyhow!(
        "{} points{} would hold about {:.3e} GB of rows in memory ({BYTES_PER_POINT} bytes a point until the result is written), and {:.1} GB is available: cut the grid into shards with --shard I/N (N = {shards} or more) and join them with `vibrobot merge`",
        points,
        if sharded { " in this shard" } else { "" },
        gb(needed),
        gb(available)
    ))
}

fn layout(l: LayoutArg) -> Layout {
    match l {
        LayoutArg::Interleaved => Layout::Interleaved,
        LayoutArg::Contiguous => Layout::Contiguous,
    }
}

pub fn threads(requested: Option<usize>) -> Result<usize, Failure> {
    match check_threads(requested) {
        Err(_) => Err(input(anyhow!(
            "`--threads {}`: use 1 to {MAX_THREADS} worker threads",
            requested.unwrap_or(0)
        ))),
        Ok(Some(n)) => Ok(n),
        Ok(None) => Ok(std::thread::available_parallelism().map_or(1, |n| n.get())),
    }
}
