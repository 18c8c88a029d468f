//! `vibrobot continue`: a periodic orbit followed over one parameter by pseudo-arclength
//! continuation ([`vibrobot_core::steady::continuation`]), with its bifurcations.

use std::path::{Path, PathBuf};

use anyhow::{anyhow, Result};
use vibrobot_core::steady::continuation::{
    follow_watched, Branch, ContinuationOptions, Kind, STOPPED,
};
use vibrobot_core::Params;
use vibrobot_plot::{LinePlot, Series, Style};

use super::{orbit_failure, stop_flag, Scenario, Search};
use crate::failure::{check_out_dir, input, run_err, Failure};
use crate::output::save_figure;
use crate::table_plot::key_label;

/// Arguments of `vibrobot continue`.
#[derive(clap::Args)]
pub struct ContinueArgs {
    #[command(flatten)]
    scenario: Scenario,
    /// The parameter and its range: the orbit found at START is followed towards STOP.
    #[arg(long, value_name = "KEY=START:STOP")]
    param: String,
    #[command(flatten)]
    search: Search,
    /// The most points of the branch.
    #[arg(long, value_name = "N", default_value_t = ContinuationOptions::default().max_points,
          allow_hyphen_values = true, value_parser = crate::count::count::<u32>)]
    max_points: u32,
    /// Write continuation.csv (the points), bifurcations.csv and continuation.png/.svg into
    /// DIR.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
}

/// `KEY=START:STOP`, the key one of the robot's.
fn parse_range(base: &Params, spec: &str) -> Result<(String, f64, f64), Failure> {
    let bad = || {
        input(anyhow!(
            "`--param {spec}` must have the form KEY=START:STOP (for example --param omega=10:60)"
        ))
    };
    let (key, range) = spec.split_once('=').ok_or_else(bad)?;
    let (a, b) = range.split_once(':').ok_or_else(bad)?;
    let key = key.trim();
    base.spec(key).ok_or_else(|| input(base.unknown(key)))?;
    let number = |s: &str| s.trim().parse::<f64>().ok().filter(|v| v.is_finite());
    match (number(a), number(b)) {
        (Some(a), Some(b)) if a != b => Ok((key.to_string(), a, b)),
        _ => Err(bad()),
    }
}

/// `vibrobot continue`.
pub fn continue_orbit(args: ContinueArgs) -> Result<(), Failure> {
    let base = args.scenario.params()?;
    let (key, start, stop) = parse_range(&base, &args.param)?;
    let options = ContinuationOptions {
        orbit: args.search.options()?,
        max_points: args.max_points,
        ..ContinuationOptions::default()
    };
    options.validate().map_err(input)?;
    check_out_dir(args.out.as_deref(), "the branch's files")?;
    let stop_flag = stop_flag()?;
    let bar = indicatif::ProgressBar::new_spinner();
    bar.set_style(
        indicatif::ProgressStyle::with_template("{spinner} {pos} points  elapsed {elapsed}")
            .expect("valid template"),
    );
    let branch = follow_watched(&base, &key, start, stop, &options, &mut |n| {
        bar.set_position(n as u64);
        !stop_flag.load(std::sync::atomic::Ordering::SeqCst)
    })
    .map_err(orbit_failure)?;
    bar.finish_and_clear();
    print!("{}", human(&branch));
    if let Some(dir) = &args.out {
        let written = write_files(dir, &base, &branch).map_err(run_err)?;
        eprintln!("wrote {}", written.join(", "));
    }
    if branch.ended == STOPPED {
        return Err(Failure::Interrupted(anyhow!(
            "interrupted after {} points{}",
            branch.points.len(),
            args.out.as_ref().map_or(String::new(), |d| format!(
                ", written into `{}`",
                d.display()
            ))
        )));
    }
    Ok(())
}

/// The human summary: the branch's extent and its bifurcations.
fn human(b: &Branch) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let values = b.points.iter().map(|p| p.value);
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    let last = b.points.last().expect("a point");
    let _ = writeln!(
        s,
        "period-{} orbit followed from {} = {} over [{lo}, {hi}] to {}: {} points; ended: {}",
        b.period_multiple,
        b.key,
        b.points[0].value,
        last.value,
        b.points.len(),
        b.ended
    );
    if b.bifurcations.is_empty() {
        let _ = writeln!(s, "no bifurcations");
    }
    for x in &b.bifurcations {
        let mu = if x.multiplier.0.is_nan() {
            String::new()
        } else {
            format!(
                ", multiplier {:+.6} {:+.6}i",
                x.multiplier.0, x.multiplier.1
            )
        };
        let _ = writeln!(s, "{:<16} at {} = {:.6}{mu}", x.kind.name(), b.key, x.value);
    }
    s
}

/// The branch's files.
fn write_files(dir: &Path, base: &Params, b: &Branch) -> Result<Vec<String>> {
    use vibrobot_core::steady::tables::{bifurcations_frame, branch_frame};
    let points = dir.join("continuation.csv");
    crate::frame::write(&branch_frame(b), &points)?;
    let bif = dir.join("bifurcations.csv");
    crate::frame::write(&bifurcations_frame(b), &bif)?;
    let mut written = vec![points.display().to_string(), bif.display().to_string()];
    let x: Vec<f64> = b.points.iter().map(|p| p.value).collect();
    let y: Vec<f64> = b.points.iter().map(|p| p.steady_speed).collect();
    let dashed: Vec<bool> = b
        .points
        .windows(2)
        .map(|w| !(w[0].stable && w[1].stable))
        .collect();
    // Each kind of bifurcation as its own markers, at the speed interpolated there.
    let speed_at = |i: usize, v: f64| {
        let (p, q) = (&b.points[i], &b.points[(i + 1).min(b.points.len() - 1)]);
        if q.value == p.value {
            p.steady_speed
        } else {
            p.steady_speed + (v - p.value) / (q.value - p.value) * (q.steady_speed - p.steady_speed)
        }
    };
    let kinds = [
        Kind::Fold,
        Kind::PeriodDoubling,
        Kind::NeimarkSacker,
        Kind::Grazing,
        Kind::Stick,
    ];
    let marks: Vec<(&str, Vec<f64>, Vec<f64>)> = kinds
        .iter()
        .map(|k| {
            let (mx, my) = b
                .bifurcations
                .iter()
                .filter(|x| x.kind == *k)
                .map(|x| (x.value, speed_at(x.between.0, x.value)))
                .unzip();
            (k.name(), mx, my)
        })
        .filter(|(_, mx, _): &(&str, Vec<f64>, Vec<f64>)| !mx.is_empty())
        .collect();
    let label = key_label(base, &b.key);
    let title = format!(
        "Period-{} orbit: steady speed (solid stable, dashed unstable)",
        b.period_multiple
    );
    let plot = LinePlot {
        title: &title,
        x_label: &label,
        y_label: "steady speed, m/s",
        series: vec![Series {
            label: "steady speed",
            x: &x,
            y: &y,
        }],
        points: marks
            .iter()
            .map(|(l, mx, my)| Series {
                label: l,
                x: mx,
                y: my,
            })
            .collect(),
        style: Style::Lines,
        dashes: vec![&dashed],
    };
    written.extend(save_figure(dir, "continuation", |path| plot.write(path))?);
    Ok(written)
}
