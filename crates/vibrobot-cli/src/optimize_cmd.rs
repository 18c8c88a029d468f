//! `vibrobot optimize`: the parameters, inside a box, that maximise (or minimise) a measurement
//! under constraints — the core's search with the batches simulated in parallel.
//!
//! With `--out DIR`, the search holds the lock `DIR/.vibrobot.lock` while it runs
//! ([`crate::lock`]): a second command writing into the same folder is refused.

use std::fmt::Write as _;
use std::io::{IsTerminal, Write as _};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

use anyhow::Context;
use rayon::prelude::*;
use vibrobot_core::error::FrontEnd;
use vibrobot_core::report::{optimize_report, Real};
use vibrobot_core::study::optimize::{
    self, Constraint, Objective, OptimizeError, Outcome, Phase, Problem, Range, Sense, Settings,
};
use vibrobot_core::Params;
use vibrobot_core::{simulate_with_stats, RunOptions};

use crate::failure::{check_out_dir, input, Failure};
use crate::lock::{OutputLock, FOLDER_LOCK};
use crate::output;
use crate::scenario::{self, ScenarioArgs};
use crate::signals::watch_signals;
use vibrobot_plot::{LinePlot, Series, Style};

/// Arguments of `vibrobot optimize`.
#[derive(clap::Args)]
pub struct OptimizeArgs {
    #[command(flatten)]
    scenario: ScenarioArgs,
    /// A varied parameter and its range, KEY=LO:HI (repeatable, at least one).
    #[arg(long = "vary", value_name = "KEY=LO:HI", required = true)]
    vary: Vec<String>,
    /// What to optimize: any measurement of `simulate --json` (steady_speed, mean_speed, …),
    /// efficiency, cost_of_transport, mean_power, or a parameter.
    #[arg(long, value_name = "NAME", default_value = "steady_speed")]
    objective: String,
    /// Maximise the objective [default, except for cost_of_transport].
    #[arg(long, conflicts_with = "minimize")]
    maximize: bool,
    /// Minimise the objective [default for cost_of_transport].
    #[arg(long)]
    minimize: bool,
    /// A constraint KEY<=VALUE or KEY>=VALUE over the same names (repeatable), e.g.
    /// max_rel_disp<=0.05, F<=150, impacts>=1.
    #[arg(long = "constraint", value_name = "EXPR", allow_hyphen_values = true)]
    constraint: Vec<String>,
    /// Most simulations the search may use.
    #[arg(long, value_name = "N", allow_hyphen_values = true, default_value_t = Settings::default().budget, value_parser = crate::count::count::<usize>)]
    budget: usize,
    /// Seed of the starting design (the same seed gives the same search).
    #[arg(long, value_name = "S", allow_hyphen_values = true, default_value_t = Settings::default().seed, value_parser = crate::count::count::<u64>)]
    seed: u64,
    /// Print one JSON object instead of the human report.
    #[arg(long)]
    json: bool,
    /// Also write history.csv and the convergence plot (PNG and SVG) into DIR.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
}

/// Parse the arguments into a problem and settings (bad input: exit code 2).
fn problem(args: &OptimizeArgs) -> Result<(Problem, Settings), Failure> {
    let base = args.scenario.params().map_err(input)?;
    let ranges = Range::parse_all(&base, &args.vary).map_err(input)?;
    let varied: Vec<&str> = ranges.iter().map(|r| r.key).collect();
    scenario::refuse_set_of_varied(&args.scenario.sets(), &varied, "`--vary`").map_err(input)?;
    let sense = match (args.maximize, args.minimize) {
        (true, _) => Some(Sense::Maximize),
        (_, true) => Some(Sense::Minimize),
        _ => None,
    };
    let objective = Objective::parse(&args.objective, sense).map_err(input)?;
    let constraints = args
        .constraint
        .iter()
        .map(|c| c.parse::<Constraint>())
        .collect::<Result<Vec<_>, _>>()
        .map_err(input)?;
    let options = RunOptions {
        steady_periods: args.scenario.steady_periods,
        ..RunOptions::default()
    };
    let problem = Problem::new(base, ranges, objective, constraints, options).map_err(input)?;
    // Every corner of the box must be a valid run (for example, enough periods for
    // --steady-periods at the lowest frequency and the shortest run).
    if let Some((x, e)) = problem.invalid_corner() {
        return Err(input(anyhow::Error::new(e).context(format!(
            "at the corner {} of the search box",
            problem.point_text(&x)
        ))));
    }
    let settings = Settings {
        budget: args.budget,
        seed: args.seed,
        ..Settings::default()
    };
    Ok((problem, settings))
}

/// Run `vibrobot optimize`.
pub fn optimize(args: OptimizeArgs) -> Result<(), Failure> {
    let (problem, settings) = problem(&args)?;
    check_out_dir(args.out.as_deref(), "the search history and its plot")?;
    // The folder is this search's alone until it ends (see `crate::lock`).
    let _lock = match &args.out {
        Some(dir) => Some(lock_folder(dir)?),
        None => None,
    };
    let started = Instant::now();
    let show_progress = std::io::stderr().is_terminal();
    let mut done = 0usize;
    // Ctrl-C (or SIGTERM) ends the search after the runs in flight; what it found is reported
    // and written as usual, and the exit code says it was interrupted.
    let stop = Arc::new(AtomicBool::new(false));
    watch_signals(&stop).map_err(Failure::Run)?;
    let outcome = optimize::search(
        &problem.bounds(),
        problem.objective.sense,
        &settings,
        |xs: &[Vec<f64>]| {
            // A short batch ends the search; chunked, it keeps what was computed.
            let stopped = || stop.load(Ordering::Relaxed);
            let batch = optimize::stoppable_batch(xs, stopped, |chunk| {
                chunk
                    .par_iter()
                    .map(|x| (!stopped()).then(|| problem.evaluate(x)))
                    .collect()
            });
            done += batch.len();
            if show_progress {
                eprint!("\roptimize: {done}/{} simulations", settings.budget);
                let _ = std::io::stderr().flush();
            }
            batch
        },
    );
    if show_progress {
        eprintln!();
    }
    let outcome = match outcome {
        Err(OptimizeError::Interrupted) => {
            return Err(Failure::Interrupted(anyhow::anyhow!(
                "interrupted before any simulation finished"
            )))
        }
        other => other.map_err(input)?,
    };
    let elapsed = started.elapsed().as_secs_f64();
    let best = outcome.best();
    // The report's measurements come from simulating the best point again (with the
    // integrator's statistics, as `simulate --json` prints them); runs are deterministic, so
    // the objective is reproduced exactly.
    let (summary, stats, params, run_error) = {
        let p = problem.params_at(&best.x).map_err(input)?;
        match simulate_with_stats(&p, &problem.options) {
            Ok((s, st)) => (Some(s), Some(st), p, None),
            Err(e) => (None, None, p, Some(e)),
        }
    };
    if let Some(s) = &summary {
        let again = problem.assess(&params, s);
        assert_eq!(
            again.objective.to_bits(),
            best.assessment.objective.to_bits(),
            "a run is deterministic"
        );
    }
    if let Some(dir) = &args.out {
        for f in write_history(dir, &problem, &outcome)
            .context("writing the search history")
            .map_err(Failure::Run)?
        {
            eprintln!("wrote {f}");
        }
    }
    if let Some(message) = run_error
        .and_then(|e| problem.all_failed(&outcome, &e, FrontEnd::Cli))
        .or_else(|| problem.undefined_objective(&outcome))
    {
        return Err(Failure::Run(anyhow::anyhow!(message)));
    }
    let failed = outcome.failed();
    if args.json {
        let rerun = summary.as_ref().zip(stats.as_ref());
        let report = optimize_report(&problem, &outcome, settings.seed, &params, rerun);
        println!("{}", output::json(&report));
    } else {
        print!(
            "{}",
            human(
                &problem,
                &outcome,
                summary.as_ref(),
                &params,
                elapsed,
                failed
            )
        );
    }
    if outcome.interrupted {
        return Err(Failure::Interrupted(anyhow::anyhow!(
            "interrupted after {} of {} simulations: the report above is of the best point so far{}",
            outcome.trials.len(),
            settings.budget,
            args.out.as_ref().map_or(String::new(), |d| format!(
                ", and `{}` holds the search so far",
                d.join("history.csv").display()
            ))
        )));
    }
    if !best.assessment.feasible() {
        return Err(Failure::Run(anyhow::anyhow!(
            "no point of the box satisfies the constraints in {} simulations; the least-violating \
             point found is {} (total violation {:.4})",
            outcome.trials.len(),
            problem.point_text(&best.x),
            best.assessment.violation
        )));
    }
    Ok(())
}

/// Make the `--out` folder and hold its lock, `DIR/.vibrobot.lock`; refused (exit code 2) while
/// another command holds it, or where the folder or its lock cannot be made.
fn lock_folder(dir: &Path) -> Result<OutputLock, Failure> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create output directory `{}`", dir.display()))
        .map_err(Failure::Input)?;
    OutputLock::acquire_or_refuse(
        &dir.join(FOLDER_LOCK),
        &format!("`--out {}`", dir.display()),
        "another command writing into it",
        "wait for it to end, or choose another --out",
    )
}

/// The points of a function that holds each value until the next point, as a line that steps
/// there (the best so far changes at an evaluation, not in between): `(x, y)` columns.
fn staircase(points: impl Iterator<Item = (f64, f64)>) -> (Vec<f64>, Vec<f64>) {
    let (mut x, mut y) = (Vec::new(), Vec::new());
    for (px, py) in points {
        if let Some(&last) = y.last() {
            if last != py {
                x.push(px);
                y.push(last);
            }
        }
        x.push(px);
        y.push(py);
    }
    (x, y)
}

fn human(
    problem: &Problem,
    outcome: &Outcome,
    summary: Option<&vibrobot_core::Summary>,
    params: &Params,
    elapsed: f64,
    failed: usize,
) -> String {
    let best = outcome.best();
    let mut out = String::new();
    let initial = outcome
        .trials
        .iter()
        .filter(|t| t.phase == Phase::Initial)
        .count();
    let _ = writeln!(
        out,
        "{} simulations in {elapsed:.2} s ({initial} Latin-hypercube points, {} Nelder-Mead runs{})",
        outcome.trials.len(),
        outcome.local_runs,
        if failed > 0 {
            format!(", {failed} runs failed")
        } else {
            String::new()
        }
    );
    let heading = if best.assessment.feasible() {
        "best point"
    } else {
        "no feasible point found; least-violating point"
    };
    let _ = writeln!(out, "{heading}:");
    for (r, v) in problem.ranges.iter().zip(&best.x) {
        let unit = problem.base.spec(r.key).map_or("", |(_, s)| s.unit);
        let _ = writeln!(
            out,
            "  {:<8} = {v:<22} {unit}  (range {}..{})",
            r.key, r.lo, r.hi
        );
    }
    let _ = writeln!(
        out,
        "{} ({}d) = {}",
        problem.objective.quantity.name(),
        problem.objective.sense.name(),
        best.assessment.objective
    );
    if let Some(s) = summary {
        for c in &problem.constraints {
            let (v, holds) = c.check(params, s);
            let ok = if holds { "holds" } else { "VIOLATED" };
            let _ = writeln!(out, "constraint {c}: {} = {v} ({ok})", c.quantity.name());
        }
        let _ = writeln!(out, "measurements at the best point:");
        for line in output::human(s, &params.robot().words()).lines() {
            let _ = writeln!(out, "  {line}");
        }
    }
    out
}

/// Write `history.csv` (every simulation, in order) and the convergence plot into `dir`.
fn write_history(dir: &Path, problem: &Problem, outcome: &Outcome) -> anyhow::Result<Vec<String>> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create output directory `{}`", dir.display()))?;
    let path = dir.join("history.csv");
    let mut csv = String::from("simulation,stage");
    for r in &problem.ranges {
        let _ = write!(csv, ",{}", r.key);
    }
    let name = problem.objective.quantity.name();
    let _ = writeln!(csv, ",{name},violation,feasible,best_{name}");
    let best_so_far = outcome.best_so_far();
    for (i, (t, b)) in outcome.trials.iter().zip(&best_so_far).enumerate() {
        let _ = write!(csv, "{},{}", i + 1, t.phase);
        for v in &t.x {
            let _ = write!(csv, ",{}", Real(*v));
        }
        let best = b.map_or(String::new(), |v| Real(v).to_string());
        let _ = writeln!(
            csv,
            ",{},{},{},{best}",
            Real(t.assessment.objective),
            Real(t.assessment.violation),
            u8::from(t.assessment.feasible())
        );
    }
    // Written beside and renamed into place: a kill while it is written leaves the last
    // complete history (and a `.tmp` the next run writes over), never a cut one.
    let tmp = dir.join("history.csv.tmp");
    std::fs::write(&tmp, csv)
        .and_then(|()| std::fs::rename(&tmp, &path))
        .with_context(|| format!("cannot write `{}`", path.display()))?;
    let mut written = vec![path.display().to_string()];
    let (x, y) = staircase(
        best_so_far
            .iter()
            .enumerate()
            .filter_map(|(i, b)| b.map(|v| ((i + 1) as f64, v))),
    );
    if x.is_empty() {
        return Ok(written);
    }
    // Where the Latin hypercube ends and the Nelder-Mead runs begin.
    let initial = outcome
        .trials
        .iter()
        .filter(|t| t.phase == Phase::Initial)
        .count() as f64;
    let split_x = [initial, initial];
    let (lo, hi) = y
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let split_y = [lo, hi];
    let title = format!(
        "Convergence of the search: best feasible {name} ({}d)",
        problem.objective.sense.name()
    );
    let y_label = format!("best {name} so far, {}", problem.objective.quantity.unit());
    let mut series = vec![Series {
        label: "best so far",
        x: &x,
        y: &y,
    }];
    if initial > x[0] && initial < outcome.trials.len() as f64 {
        series.push(Series {
            label: "end of the Latin hypercube",
            x: &split_x,
            y: &split_y,
        });
    }
    let plot = LinePlot {
        title: &title,
        x_label: "simulations",
        y_label: &y_label,
        series,
        points: vec![],
        style: Style::Lines,
        dashes: vec![],
    };
    written.extend(output::save_figure(dir, "convergence", |path| {
        plot.write(path)
    })?);
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_staircase_steps_where_the_value_changes() {
        let (x, y) = staircase([(1.0, 5.0), (2.0, 5.0), (3.0, 7.0), (4.0, 8.0)].into_iter());
        assert_eq!(x, [1.0, 2.0, 3.0, 3.0, 4.0, 4.0]);
        assert_eq!(y, [5.0, 5.0, 5.0, 7.0, 7.0, 8.0]);
    }
}
