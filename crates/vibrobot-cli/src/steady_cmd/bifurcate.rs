//! `vibrobot bifurcate`: the brute-force orbit diagram over one parameter
//! ([`vibrobot_core::steady::diagram`]), into CSV or Parquet, and its plot.

use std::path::{Path, PathBuf};

use anyhow::Result;
use clap::ValueEnum;
use vibrobot_core::error::FrontEnd;
use vibrobot_core::steady::diagram::{self, DiagramOptions, DiagramRun, Direction};
use vibrobot_core::steady::tables::diagram_frame;
use vibrobot_core::steady::{self, Section};
use vibrobot_core::study::sweep::Axis;
use vibrobot_core::{Params, RunOptions};
use vibrobot_plot::{LinePlot, Series, Stack, Style};

use super::{evaluate, interrupted, stop_flag, Scenario, Threads, Transient};
use crate::failure::{input, run_err, Failure};
use crate::table::check_out;
use crate::table_plot::{check_figure, key_label};

/// The order and starts of the runs.
#[derive(Clone, Copy, ValueEnum)]
enum DirectionArg {
    /// Every value from the scenario's start, in parallel.
    Independent,
    /// Increasing values, each from the last state of the one before.
    Up,
    /// Decreasing values, each from the last state of the one before.
    Down,
    /// Up, then down from where the upward sweep ended.
    Both,
}

/// Arguments of `vibrobot bifurcate`.
#[derive(clap::Args)]
pub struct BifurcateArgs {
    #[command(flatten)]
    scenario: Scenario,
    /// The parameter and its values: COUNT values of KEY from START to STOP, both included.
    #[arg(long, value_name = "KEY=START:STOP:COUNT")]
    param: String,
    #[command(flatten)]
    transient: Transient,
    /// Drive periods recorded after the transient, one sample each.
    #[arg(long, value_name = "N", default_value_t = diagram::DEFAULT_RECORD,
          allow_hyphen_values = true, value_parser = crate::count::count::<u32>)]
    record_periods: u32,
    /// Independent runs, or a sweep up and/or down that continues from state to state.
    #[arg(long, value_enum, default_value = "independent")]
    direction: DirectionArg,
    #[command(flatten)]
    threads: Threads,
    /// Result file: .csv or .parquet.
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
    /// Also draw the diagram (.png or .svg): the samples against the parameter, the mean
    /// speed below.
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
}

/// `vibrobot bifurcate`.
pub fn bifurcate(args: BifurcateArgs) -> Result<(), Failure> {
    let base = args.scenario.params()?;
    let axis = Axis::parse(&base, &args.param).map_err(|e| {
        input(anyhow::anyhow!(e
            .message(FrontEnd::Cli)
            .replace("`--grid ", "`--param ")))
    })?;
    let key = axis.key.to_string();
    steady::check_axis(&base, &key, axis.len()).map_err(|e| {
        input(anyhow::anyhow!(
            "`--param {}`: {}",
            args.param,
            e.message(FrontEnd::Cli)
        ))
    })?;
    let values: Vec<f64> = axis.values().collect();
    let options = DiagramOptions {
        transient_periods: args.transient.transient_periods,
        record_periods: args.record_periods,
    };
    options.validate().map_err(input)?;
    let threads = args.threads.count()?;
    check_out(&args.out).map_err(input)?;
    if let Some(p) = &args.plot {
        check_figure(p)?;
    }
    let section = Section::new(&base, RunOptions::default()).map_err(input)?;
    // The first value's parameters must be valid for any run to be.
    section.with(&key, values[0]).map_err(input)?;
    let direction = match args.direction {
        DirectionArg::Independent => Direction::Independent,
        DirectionArg::Up => Direction::Up,
        DirectionArg::Down => Direction::Down,
        DirectionArg::Both => Direction::Both,
    };
    let total = direction.runs(values.len()).len();
    let (runs, stopped) = match direction {
        Direction::Independent => {
            let (out, stopped) = evaluate(&values, threads, "values", |&v| {
                diagram::run(&section, &key, v, None, Direction::Independent, &options)
                    .map_err(|e| e.message(FrontEnd::Cli))
            })?;
            let runs: Vec<(f64, Result<DiagramRun, String>)> = values
                .iter()
                .zip(out)
                .filter_map(|(&v, r)| r.map(|r| (v, r)))
                .collect();
            (runs, stopped)
        }
        chained => {
            let stop = stop_flag()?;
            let bar = crate::points::progress_of(total as u64, 0, "runs");
            let runs = diagram::runs(
                &section,
                &key,
                &values,
                chained,
                &options,
                FrontEnd::Cli,
                |_, _| {
                    bar.inc(1);
                    !stop.load(std::sync::atomic::Ordering::SeqCst)
                },
            );
            bar.finish_and_clear();
            let stopped = runs.len() < total;
            (runs, stopped)
        }
    };
    let frame = diagram_frame(&key, &section.names(), &runs);
    crate::frame::write(&frame, &args.out).map_err(run_err)?;
    if stopped {
        return Err(interrupted(runs.len(), total, "runs", &args.out));
    }
    let failed = runs.iter().filter(|(_, r)| r.is_err()).count();
    eprintln!(
        "{} run{} ({failed} failed) of {} periods each; wrote {}",
        runs.len(),
        if runs.len() == 1 { "" } else { "s" },
        options.transient_periods + options.record_periods,
        args.out.display()
    );
    if failed == runs.len() {
        let first = runs
            .iter()
            .find_map(|(_, r)| r.as_ref().err())
            .cloned()
            .unwrap_or_default();
        return Err(run_err(anyhow::anyhow!(
            "every run failed; the first: {first}"
        )));
    }
    if let Some(p) = &args.plot {
        plot(&runs, &base, &key, &section.names()[0], p).map_err(run_err)?;
        eprintln!("wrote {}", p.display());
    }
    Ok(())
}

/// The diagram: the samples of the first component against the parameter (a colour per
/// direction), the mean speed of each run below; failed runs are left out.
fn plot(
    runs: &[(f64, Result<DiagramRun, String>)],
    base: &Params,
    key: &str,
    component: &str,
    path: &Path,
) -> Result<()> {
    let done: Vec<(f64, &DiagramRun)> = runs
        .iter()
        .filter_map(|(v, r)| r.as_ref().ok().map(|r| (*v, r)))
        .collect();
    let mut names: Vec<&str> = Vec::new();
    for (_, r) in &done {
        if !names.contains(&r.direction.name()) {
            names.push(r.direction.name());
        }
    }
    let mut clouds = Vec::new();
    let mut means = Vec::new();
    for d in &names {
        let (mut x, mut y, mut mx, mut my) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for (v, r) in done.iter().filter(|(_, r)| r.direction.name() == *d) {
            for s in r.samples.iter().filter(|s| s[0].is_finite()) {
                x.push(*v);
                y.push(s[0]);
            }
            mx.push(*v);
            my.push(r.mean_speed);
        }
        clouds.push((d.to_string(), x, y));
        means.push((d.to_string(), mx, my));
    }
    let label = key_label(base, key);
    let labelled = names.len() > 1;
    fn series(sets: &[(String, Vec<f64>, Vec<f64>)], labelled: bool) -> Vec<Series<'_>> {
        sets.iter()
            .filter(|(_, x, _)| !x.is_empty())
            .map(|(l, x, y)| Series {
                label: if labelled { l.as_str() } else { "" },
                x,
                y,
            })
            .collect()
    }
    let top_title = format!("Orbit diagram: {component} at the section");
    let stack = Stack {
        panels: vec![
            LinePlot {
                title: &top_title,
                x_label: &label,
                y_label: component,
                series: series(&clouds, labelled),
                points: vec![],
                style: Style::Dots,
                dashes: vec![],
            },
            LinePlot {
                title: "Mean speed over the record",
                x_label: &label,
                y_label: "mean speed, m/s",
                series: series(&means, labelled),
                points: vec![],
                style: Style::Lines,
                dashes: vec![],
            },
        ],
    };
    stack.write(path)?;
    Ok(())
}
