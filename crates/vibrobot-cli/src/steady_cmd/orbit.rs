//! `vibrobot orbit`: a periodic orbit by shooting, its multipliers, speed and start; with
//! `--out` its report, time history and the plot of one orbit.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use vibrobot_core::run::RunRequest;
use vibrobot_core::steady::orbit::{self, Orbit};
use vibrobot_core::steady::tables::orbit_report;
use vibrobot_core::{run, Params, RunOptions};
use vibrobot_plot::{LinePlot, Series, Stack, Style};

use super::{orbit_failure, Scenario, Search};
use crate::failure::{check_out_dir, run_err, Failure};
use crate::output::{json, save_figure, write_trajectory};

/// Arguments of `vibrobot orbit`.
#[derive(clap::Args)]
pub struct OrbitArgs {
    #[command(flatten)]
    scenario: Scenario,
    #[command(flatten)]
    search: Search,
    /// Print one JSON object instead of the human summary.
    #[arg(long)]
    json: bool,
    /// Also write orbit.json, the orbit's trajectory.csv and plots (PNG and SVG) into DIR.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
}

/// `vibrobot orbit`.
pub fn orbit(args: OrbitArgs) -> Result<(), Failure> {
    let base = args.scenario.params()?;
    let options = args.search.options()?;
    check_out_dir(args.out.as_deref(), "the orbit's files")?;
    let found = orbit::find(&base, &options).map_err(orbit_failure)?;
    if args.json {
        println!("{}", json(&orbit_report(&found)));
    } else {
        print!("{}", human(&found));
    }
    if let Some(dir) = &args.out {
        let written = write_files(dir, &base, &found).map_err(run_err)?;
        eprintln!("wrote {}", written.join(", "));
    }
    Ok(())
}

/// The human summary.
fn human(o: &Orbit) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "period-{} orbit ({} drive period{} of {:.6} s), {}",
        o.period_multiple,
        o.period_multiple,
        if o.period_multiple == 1 { "" } else { "s" },
        o.period,
        o.stability()
    );
    if o.stability() == "unstable" {
        let _ = writeln!(
            s,
            "(an unstable orbit: runs from near it leave it, and a long simulation shows another \
             attractor's speed)"
        );
    }
    let _ = writeln!(s, "steady speed        {:+.6} m/s", o.steady_speed);
    let _ = writeln!(s, "advance per period  {:+.6e} m", o.advance_per_period);
    let _ = writeln!(s, "impacts per period  {}", o.impacts_per_period);
    let _ = writeln!(s, "Floquet multipliers (|mu|):");
    for (re, im) in &o.multipliers {
        let _ = writeln!(s, "  {re:+.6} {im:+.6}i   ({:.6})", re.hypot(*im));
    }
    let _ = writeln!(
        s,
        "Newton: {} iteration(s), residual {:.2e} of the state's scale; Jacobian by {}",
        o.newton_iterations,
        o.residual,
        o.jacobian.name()
    );
    let sets: Vec<String> = o
        .start
        .iter()
        .map(|(k, v)| format!("--set {k}={v}"))
        .collect();
    let _ = writeln!(
        s,
        "start on it: vibrobot simulate {} --set t_end={}",
        sets.join(" "),
        f64::from(o.period_multiple) * o.period
    );
    s
}

/// `text` with a capital first letter.
fn capitalized(text: &str) -> String {
    let mut c = text.chars();
    c.next()
        .map_or(String::new(), |f| f.to_uppercase().chain(c).collect())
}

/// `orbit.json`, the orbit's trajectory and its plot.
fn write_files(dir: &Path, base: &Params, o: &Orbit) -> Result<Vec<String>> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create output directory `{}`", dir.display()))?;
    let report = dir.join("orbit.json");
    std::fs::write(&report, format!("{}\n", json(&orbit_report(o))))
        .with_context(|| format!("cannot write `{}`", report.display()))?;
    let mut written = vec![report.display().to_string()];
    let p = o.start_params(base);
    let request = RunRequest::new(p, RunOptions::default());
    let request = RunRequest {
        record: Some(request.default_spacing()),
        ..request
    };
    let out = run(&request, None).context("the orbit's run")?;
    let trajectory = out.trajectory.expect("a recording was asked for");
    let words = base.robot().words();
    written.extend(write_trajectory(dir, &trajectory, &words)?);
    let t = trajectory.column("t").context("no `t`")?;
    let x1 = trajectory.column("x1").context("no `x1`")?;
    let x2 = trajectory.column("x2").context("no `x2`")?;
    let v2 = trajectory.column("v2").context("no `v2`")?;
    let rel: Vec<f64> = x1.iter().zip(x2).map(|(a, b)| a - b).collect();
    // The instants where a stop is engaged (the modes that name it).
    let (et, ex): (Vec<f64>, Vec<f64>) = trajectory
        .modes
        .iter()
        .zip(t.iter().zip(&rel))
        .filter(|(&m, _)| {
            let code = &trajectory.mode_codes[m as usize];
            code.contains("engaged") || code.contains("rear")
        })
        .map(|(_, (&t, &x))| (t, x))
        .unzip();
    let title = format!(
        "One period-{} orbit: {} relative to the {}",
        o.period_multiple, words.body, words.platform
    );
    let speed_title = format!("{} speed over the orbit", capitalized(words.platform));
    let engaged = Series {
        label: "stop engaged",
        x: &et,
        y: &ex,
    };
    let stack = Stack {
        panels: vec![
            LinePlot {
                title: &title,
                x_label: "time t, s",
                y_label: "x1 - x2, m",
                series: vec![Series {
                    label: "x1 - x2",
                    x: t,
                    y: &rel,
                }],
                points: if et.is_empty() { vec![] } else { vec![engaged] },
                style: Style::Lines,
                dashes: vec![],
            },
            LinePlot {
                title: &speed_title,
                x_label: "time t, s",
                y_label: "dx2/dt, m/s",
                series: vec![Series {
                    label: "speed dx2/dt",
                    x: t,
                    y: v2,
                }],
                points: vec![],
                style: Style::Lines,
                dashes: vec![],
            },
        ],
    };
    written.extend(save_figure(dir, "orbit", |path| stack.write(path))?);
    Ok(written)
}
