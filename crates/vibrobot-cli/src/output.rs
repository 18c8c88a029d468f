//! Formatting results: JSON, the human summary, the trajectory table and its plots.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use vibrobot_core::hybrid::integrate::RunStats;
use vibrobot_core::hybrid::observe::Flow;
use vibrobot_core::report::{run_report, Report};
use vibrobot_core::robot::{Column, ColumnKind};
use vibrobot_core::run::record::{self, RowSink, Trajectory};
use vibrobot_core::{Summary, Words};

use crate::digest::PlotSamples;
use vibrobot_plot::{LinePlot, Series, Style};

/// A report as one line of JSON (keys in the order serde_json's maps keep: sorted).
pub fn json(report: &Report) -> String {
    serde_json::to_value(report)
        .expect("a report is plain data")
        .to_string()
}

/// What `simulate` prints for a run: one JSON object (every measurement, then the method and
/// the integrator's step counts) with `json`, else the human summary.
pub fn report(
    summary: &Summary,
    stats: &RunStats,
    method: &str,
    json: bool,
    words: &Words,
) -> String {
    if json {
        format!("{}\n", self::json(&run_report(summary, stats, method)))
    } else {
        human(summary, words)
    }
}

/// Write a figure as `dir/name.png` and `dir/name.svg` with `write`; returns the paths.
pub fn save_figure<E: std::error::Error + Send + Sync + 'static>(
    dir: &Path,
    name: &str,
    write: impl Fn(&Path) -> std::result::Result<(), E>,
) -> Result<Vec<String>> {
    let names = figure_files(dir, name, &["png", "svg"], write)?;
    Ok(names
        .iter()
        .map(|n| dir.join(n).display().to_string())
        .collect())
}

/// Write a figure as `dir/stem.EXT` for each extension with `write`; returns the file names.
pub fn figure_files<E: std::error::Error + Send + Sync + 'static>(
    dir: &Path,
    stem: &str,
    exts: &[&str],
    write: impl Fn(&Path) -> std::result::Result<(), E>,
) -> Result<Vec<String>> {
    let mut written = Vec::new();
    for ext in exts {
        let file = format!("{stem}.{ext}");
        let path = dir.join(&file);
        write(&path).with_context(|| format!("cannot draw `{}`", path.display()))?;
        written.push(file);
    }
    Ok(written)
}

/// A short summary for people, the robot's parts named by `words`.
pub fn human(summary: &Summary, words: &Words) -> String {
    let s = summary;
    let mut out = String::new();
    let _ = writeln!(out, "simulated {:.6} s", s.t_end);
    let _ = writeln!(
        out,
        "{:<9} x2(t_end) = {:+.7} m, v2 = {:+.6} m/s",
        words.platform, s.x2_end, s.v2_end
    );
    let _ = writeln!(
        out,
        "{:<9} x1(t_end) = {:+.7} m, v1 = {:+.6} m/s",
        words.body, s.x1_end, s.v1_end
    );
    let _ = writeln!(out, "mean speed          = {:+.6} m/s", s.mean_speed);
    let window = if s.steady_periods > 0 {
        format!(
            "last {} period{}",
            s.steady_periods,
            if s.steady_periods == 1 { "" } else { "s" }
        )
    } else {
        "whole run".to_string()
    };
    let _ = writeln!(
        out,
        "steady speed        = {:+.6} m/s ({window})",
        s.steady_speed
    );
    let _ = writeln!(
        out,
        "x1 - x2 range       = [{:+.5}, {:+.5}] m",
        s.min_rel_disp, s.max_rel_disp
    );
    let _ = writeln!(
        out,
        "impacts             = {} ({})",
        s.impacts, words.impacts
    );
    let _ = writeln!(out, "segments            = {}", s.segments);
    let _ = writeln!(
        out,
        "{:<19} = {:.2} % of the time",
        format!("{} stuck", words.platform),
        100.0 * s.stick_fraction
    );
    if s.copper_loss > 0.0 || s.input_energy != s.drive_work {
        // A coil: the supply's energy, its copper loss, and the drive's share.
        let _ = writeln!(
            out,
            "supply: energy in {:.4} J, copper loss {:.4} J, drive efficiency {:.2} %",
            s.input_energy,
            s.copper_loss,
            100.0 * s.drive_efficiency
        );
    }
    let _ = writeln!(
        out,
        "energy: drive work {:.4} J, friction loss {:.4} J, damping loss {:.4} J, residual {:.2e} of the energy put in",
        s.drive_work, s.friction_loss, s.damping_loss, s.energy_residual
    );
    out
}

/// `dir/trajectory.csv` (the robot's columns) written row by row as a run produces them
/// ([`RowSink`]), and the samples its plots are drawn from ([`PlotSamples`]): a recording of
/// any length takes a bounded amount of memory.
pub struct TrajectoryFile {
    path: PathBuf,
    writer: std::io::BufWriter<std::fs::File>,
    columns: &'static [Column],
    /// Where `x1`, `x2`, `v2` are among the values.
    plotted: [usize; 3],
    line: String,
    plot: PlotSamples,
    /// The first write that failed (the run was stopped there).
    error: Option<std::io::Error>,
}

impl TrajectoryFile {
    /// Create `dir/trajectory.csv` for a recording in `columns` from `t0` to `t_end`, expected
    /// to hold about `rows` rows, and write its header.
    pub fn create(
        dir: &Path,
        columns: &'static [Column],
        (t0, t_end): (f64, f64),
        rows: f64,
    ) -> Result<TrajectoryFile> {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create output directory `{}`", dir.display()))?;
        let path = dir.join("trajectory.csv");
        let values: Vec<&str> = columns
            .iter()
            .filter(|c| c.kind == ColumnKind::Value)
            .map(|c| c.name)
            .collect();
        let at = |name: &str| {
            values
                .iter()
                .position(|v| *v == name)
                .with_context(|| format!("the trajectory has no column `{name}`"))
        };
        let plotted = [at("x1")?, at("x2")?, at("v2")?];
        let file = std::fs::File::create(&path)
            .with_context(|| format!("cannot write `{}`", path.display()))?;
        let mut writer = std::io::BufWriter::new(file);
        writeln!(writer, "{}", record::csv_header(columns))
            .with_context(|| format!("cannot write `{}`", path.display()))?;
        Ok(TrajectoryFile {
            path,
            writer,
            columns,
            plotted,
            line: String::new(),
            plot: PlotSamples::new(t0, t_end, rows),
            error: None,
        })
    }

    /// Close the file and draw its plots into `dir`, the parts named by `words`; returns the
    /// paths written.
    pub fn finish(mut self, dir: &Path, words: &Words) -> Result<Vec<String>> {
        let path = self.path.display().to_string();
        if let Some(e) = self.error.take() {
            return Err(e).with_context(|| format!("cannot write `{path}`"));
        }
        self.writer
            .flush()
            .with_context(|| format!("cannot write `{path}`"))?;
        let mut written = vec![path];
        let (titles, names) = figure_words(words);
        let titles = [titles[0].as_str(), titles[1].as_str(), titles[2].as_str()];
        let [t, x1, x2, v2] = self.plot.columns();
        let series = [t.as_slice(), &x1, &x2, &v2];
        let names = write_trajectory_plots(dir, "", titles, &names, series, &["png", "svg"])?;
        written.extend(names.iter().map(|n| dir.join(n).display().to_string()));
        Ok(written)
    }
}

impl RowSink for TrajectoryFile {
    fn row(&mut self, t: f64, values: &[f64], mode: &str, event: bool) -> Flow {
        record::csv_line(self.columns, t, values, mode, event, &mut self.line);
        if let Err(e) = writeln!(self.writer, "{}", self.line) {
            self.error = Some(e);
            return Flow::Stop;
        }
        let [a, b, c] = self.plotted;
        self.plot.push([t, values[a], values[b], values[c]]);
        Flow::Continue
    }
}

/// Write a recorded trajectory as `dir/trajectory.csv` (the robot's columns) and its plots.
pub fn write_trajectory(dir: &Path, trajectory: &Trajectory, words: &Words) -> Result<Vec<String>> {
    let span = match (trajectory.t.first(), trajectory.t.last()) {
        (Some(&a), Some(&b)) => (a, b),
        _ => (0.0, 0.0),
    };
    let mut file = TrajectoryFile::create(dir, trajectory.columns, span, trajectory.len() as f64)?;
    let mut values = Vec::with_capacity(trajectory.values.len());
    for i in 0..trajectory.len() {
        values.clear();
        values.extend(trajectory.values.iter().map(|c| c[i]));
        let _ = file.row(
            trajectory.t[i],
            &values,
            trajectory.mode(i),
            trajectory.events[i],
        );
    }
    file.finish(dir, words)
}

/// The trajectory figures' titles and the legend names of `x1` and `x2`: the paper's figures
/// for the two-mass robots, the robot's own words for the others.
pub fn figure_words(words: &Words) -> ([String; 3], [String; 2]) {
    let (p, b) = (words.platform, words.body);
    let capital = |s: &str| {
        let mut s = s.to_string();
        if let Some(first) = s.get_mut(0..1) {
            first.make_ascii_uppercase();
        }
        s
    };
    let titles = if words.paper_figures {
        [
            "Displacements of the body and the platform (paper's Fig. 4)".to_string(),
            "Platform displacement".to_string(),
            "Platform speed (paper's Fig. 5)".to_string(),
        ]
    } else {
        [
            format!("Displacements of the {b} and the {p}"),
            format!("{} displacement", capital(p)),
            format!("{} speed", capital(p)),
        ]
    };
    (titles, [format!("{b} x1"), format!("{p} x2")])
}

/// Draw the trajectory figures `{prefix}displacements` (body and platform),
/// `{prefix}platform_position` and `{prefix}platform_speed` into `dir`, once per extension in
/// `exts`, from the samples `[t, x1, x2, v2]`; `titles` in that order. Returns the file names.
pub fn write_trajectory_plots(
    dir: &Path,
    prefix: &str,
    titles: [&str; 3],
    names: &[String; 2],
    [t, x1, x2, v2]: [&[f64]; 4],
    exts: &[&str],
) -> Result<Vec<String>> {
    let platform_label = names[1].as_str();
    let speed_label = format!("{} speed", names[1].trim_end_matches(" x2"));
    let y_position = format!("{} displacement x2, m", names[1].trim_end_matches(" x2"));
    let y_speed = format!("{} speed dx2/dt, m/s", names[1].trim_end_matches(" x2"));
    let figures = [
        (
            "displacements",
            LinePlot {
                title: titles[0],
                x_label: "time t, s",
                y_label: "displacement, m",
                series: vec![
                    Series {
                        label: &names[0],
                        x: t,
                        y: x1,
                    },
                    Series {
                        label: platform_label,
                        x: t,
                        y: x2,
                    },
                ],
                points: vec![],
                style: Style::Lines,
                dashes: vec![],
            },
        ),
        (
            "platform_position",
            LinePlot {
                title: titles[1],
                x_label: "time t, s",
                y_label: &y_position,
                series: vec![Series {
                    label: platform_label,
                    x: t,
                    y: x2,
                }],
                points: vec![],
                style: Style::Lines,
                dashes: vec![],
            },
        ),
        (
            "platform_speed",
            LinePlot {
                title: titles[2],
                x_label: "time t, s",
                y_label: &y_speed,
                series: vec![Series {
                    label: &speed_label,
                    x: t,
                    y: v2,
                }],
                points: vec![],
                style: Style::Lines,
                dashes: vec![],
            },
        ),
    ];
    let mut written = Vec::new();
    for (name, fig) in &figures {
        written.extend(figure_files(
            dir,
            &format!("{prefix}{name}"),
            exts,
            |path| fig.write(path),
        )?);
    }
    Ok(written)
}
