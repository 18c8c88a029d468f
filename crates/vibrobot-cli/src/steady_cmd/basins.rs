//! `vibrobot basins`: the attractor reached from each cell of a grid over two keys
//! ([`vibrobot_core::steady::basins`]), into CSV or Parquet, and its map.

use std::path::{Path, PathBuf};

use anyhow::{anyhow, Result};
use vibrobot_core::error::FrontEnd;
use vibrobot_core::steady::basins::{cell, classify, Attractor, BasinOptions, Settled};
use vibrobot_core::steady::tables::{attractors_frame, basin_frame};
use vibrobot_core::steady::{self, Section};
use vibrobot_core::study::sweep::{Axis, Grid};
use vibrobot_core::{Params, RunOptions};
use vibrobot_plot::{HeatMap, Mark};

use super::{evaluate, interrupted, MaxPeriod, Scenario, Threads, Transient};
use crate::failure::{input, run_err, Failure};
use crate::table::{check_out, check_writable, sibling};
use crate::table_plot::{check_figure, key_label};

/// Arguments of `vibrobot basins`.
#[derive(clap::Args)]
pub struct BasinsArgs {
    #[command(flatten)]
    scenario: Scenario,
    /// A grid axis: N values of KEY from START to STOP (twice: the first varies slowest).
    /// Start keys (x1_0, v1_0, ...) map the basins of the initial state; any parameter may be
    /// an axis.
    #[arg(long = "grid", value_name = "KEY=START:STOP:N", required = true)]
    grid: Vec<String>,
    #[command(flatten)]
    transient: Transient,
    #[command(flatten)]
    max_period: MaxPeriod,
    #[command(flatten)]
    threads: Threads,
    /// Result file: .csv or .parquet (the attractors beside it, FILE.attractors.csv).
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
    /// Also draw the map (.png or .svg): each cell in its attractor's speed, each attractor
    /// marked (in its basin) with its period and speed.
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
}

/// `vibrobot basins`.
pub fn basins(args: BasinsArgs) -> Result<(), Failure> {
    let base = args.scenario.params()?;
    if args.grid.len() != 2 {
        return Err(input(anyhow!(
            "`--grid` is given {} time(s): a basin map has two axes (for example --grid x1_0=-0.02:0.02:50 --grid v1_0=-1:1:50)",
            args.grid.len()
        )));
    }
    let axes = args
        .grid
        .iter()
        .map(|s| Axis::parse(&base, s).map_err(|e| input(anyhow!(e.message(FrontEnd::Cli)))))
        .collect::<Result<Vec<_>, _>>()?;
    if axes[0].key == axes[1].key {
        return Err(input(anyhow!(
            "both `--grid` axes are `{}`: name two different keys",
            axes[0].key
        )));
    }
    let keys = [axes[0].key, axes[1].key];
    for (axis, spec) in axes.iter().zip(&args.grid) {
        steady::check_axis(&base, axis.key, axis.len())
            .map_err(|e| input(anyhow!("`--grid {spec}`: {}", e.message(FrontEnd::Cli))))?;
    }
    let grid = Grid::new(axes, steady::MAX_VALUES).map_err(|e| {
        input(anyhow!(e
            .message(FrontEnd::Cli)
            .replace("; pass `--force` to run it anyway", "")))
    })?;
    let options = BasinOptions {
        transient_periods: args.transient.transient_periods,
        max_period: args.max_period.max_period,
        run: RunOptions::default(),
    };
    options.validate().map_err(input)?;
    let threads = args.threads.count()?;
    check_out(&args.out).map_err(input)?;
    check_writable("--out", &attractors_path(&args.out)).map_err(input)?;
    if let Some(p) = &args.plot {
        check_figure(p)?;
    }
    let section = Section::new(&base, RunOptions::default()).map_err(input)?;
    let cells: Vec<[f64; 2]> = (0..grid.len())
        .map(|i| {
            let v = grid.values(i);
            [v[0], v[1]]
        })
        .collect();
    // The first cell's parameters must be valid for any to be.
    base.with_values(&[(keys[0], cells[0][0]), (keys[1], cells[0][1])])
        .map_err(input)?;
    let (out, stopped) = evaluate(&cells, threads, "cells", |&v| {
        cell(&base, keys, v, &options).map_err(|e| e.message(FrontEnd::Cli))
    })?;
    let done: Vec<([f64; 2], Result<Settled, String>)> = cells
        .iter()
        .zip(out)
        .filter_map(|(&v, r)| r.map(|r| (v, r)))
        .collect();
    let settled: Vec<Option<&Settled>> = done.iter().map(|(_, r)| r.as_ref().ok()).collect();
    let (attractors, of_cell) = classify(&settled);
    let names = section.names();
    let frame = basin_frame(keys, &names, &done, &of_cell);
    crate::frame::write(&frame, &args.out).map_err(run_err)?;
    let legend = attractors_path(&args.out);
    crate::frame::write(
        &attractors_frame(&attractors, args.max_period.max_period),
        &legend,
    )
    .map_err(run_err)?;
    if stopped {
        return Err(interrupted(done.len(), cells.len(), "cells", &args.out));
    }
    let failed = done.iter().filter(|(_, r)| r.is_err()).count();
    eprintln!(
        "{} cells ({failed} failed), {} attractor(s):",
        done.len(),
        attractors.len()
    );
    for (i, a) in attractors.iter().enumerate() {
        eprintln!(
            "  {i}: {} ({} cells)",
            a.label(args.max_period.max_period),
            a.cells
        );
    }
    eprintln!("wrote {} and {}", args.out.display(), legend.display());
    if let Some(p) = &args.plot {
        plot(
            &base,
            keys,
            &grid,
            &done,
            &of_cell,
            &attractors,
            args.max_period.max_period,
            p,
        )
        .map_err(run_err)?;
        eprintln!("wrote {}", p.display());
    }
    Ok(())
}

/// `FILE.attractors.EXT` beside `FILE.EXT`.
fn attractors_path(out: &Path) -> PathBuf {
    let ext = out.extension().and_then(|e| e.to_str()).unwrap_or("csv");
    sibling(&out.with_extension(""), &format!(".attractors.{ext}"))
}

/// The map: each cell in its attractor's speed (diverging about 0: the direction of motion),
/// each attractor marked with its label at its cell nearest the mean of its cells.
#[allow(clippy::too_many_arguments)]
fn plot(
    base: &Params,
    keys: [&str; 2],
    grid: &Grid,
    done: &[([f64; 2], Result<Settled, String>)],
    of_cell: &[Option<usize>],
    attractors: &[Attractor],
    max_period: u32,
    path: &Path,
) -> Result<()> {
    let x: Vec<f64> = grid.axes()[1].values().collect();
    let y: Vec<f64> = grid.axes()[0].values().collect();
    let mut z = vec![f64::NAN; x.len() * y.len()];
    // Each attractor is marked at its cell nearest the mean grid position of its cells.
    let mut cells_of: Vec<Vec<(usize, usize)>> = vec![Vec::new(); attractors.len()];
    for ((v, _), id) in done.iter().zip(of_cell) {
        let (Some(i), Some(j)) = (
            x.iter().position(|&a| a == v[1]),
            y.iter().position(|&a| a == v[0]),
        ) else {
            continue;
        };
        if let Some(id) = *id {
            z[j * x.len() + i] = attractors[id].speed;
            cells_of[id].push((i, j));
        }
    }
    let first: Vec<Option<(f64, f64)>> = cells_of
        .iter()
        .map(|cells| {
            let n = cells.len() as f64;
            let (mi, mj) = cells.iter().fold((0.0, 0.0), |(a, b), &(i, j)| {
                (a + i as f64 / n, b + j as f64 / n)
            });
            cells
                .iter()
                .min_by(|p, q| {
                    let d = |&(i, j): &(usize, usize)| (i as f64 - mi).hypot(j as f64 - mj);
                    d(p).total_cmp(&d(q))
                })
                .map(|&(i, j)| (x[i], y[j]))
        })
        .collect();
    let labels: Vec<String> = attractors
        .iter()
        .enumerate()
        .map(|(i, a)| format!("{i}: {}", a.label(max_period)))
        .collect();
    let marks: Vec<Mark> = first
        .iter()
        .zip(&labels)
        .filter_map(|(p, label)| p.map(|(x, y)| Mark { x, y, label }))
        .collect();
    let title = format!("Basins of attraction over {} and {}", keys[0], keys[1]);
    let (xl, yl) = (key_label(base, keys[1]), key_label(base, keys[0]));
    HeatMap {
        title: &title,
        x_label: &xl,
        y_label: &yl,
        z_label: "attractor's speed, m/s",
        x: &x,
        y: &y,
        z: &z,
        level: None,
        marks: &marks,
    }
    .write(path)?;
    Ok(())
}
