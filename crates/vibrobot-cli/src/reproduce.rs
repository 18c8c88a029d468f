//! `vibrobot reproduce`: the paper's cases run through equation (8) unchanged, with the paper's
//! values beside ours, written as `REPORT.md`, CSV tables and PNG plots.
//!
//! Besides the literal reading (mean speed over the 5 s runs the paper shows), the report gives
//! other *measures* of the same runs (steady-state speed, first second) and two other *readings*
//! of the paper's input data (small damping, stiffness in N/cm) as clearly labelled columns.
//! They are investigation: the model is never changed or tuned to the paper's numbers.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use anyhow::{Context, Result};
use vibrobot_core::Params;
use vibrobot_core::robots::two_mass::Mechanics;
use vibrobot_core::study::sweep::{measurement_fields, Axis, Grid, MAX_POINTS, STATUS_OK};
use vibrobot_core::{run as run_one, RunOptions, RunRequest};

use crate::output::write_trajectory_plots;
use crate::scenario::ModelArg;
use crate::sweep_cmd::{evaluate, key_label};
use crate::table::Row;
use crate::{check_out_dir, Failure};
use vibrobot_plot::{LinePlot, Series, Style};

/// Arguments of `vibrobot reproduce`.
#[derive(clap::Args)]
pub struct ReproduceArgs {
    /// Folder for REPORT.md, its tables (CSV) and plots (PNG).
    #[arg(long, value_name = "DIR", default_value = "out/reproduce")]
    out: PathBuf,
    /// The robot that runs the paper's cases (one with the paper's keys, as listed by
    /// `vibrobot models`) [default: paper].
    #[command(flatten)]
    model: ModelArg,
}

/// Points of the fine Fig. 8 curves: steps of 0.25 rad/s and 1.25 N, so that the paper's table
/// points lie on the grid.
const FINE: u64 = 201;
/// Damping of the "small damping" reading, N·s/m (both springs).
const DAMPING: f64 = 1.0;
/// Stiffnesses of the "N/cm" reading, N/m.
const STIFF_C: f64 = 100.0 * 100.0;
const STIFF_C1: f64 = 3000.0 * 100.0;
/// Ours is "close" to the paper within this, m/s.
const CLOSE: f64 = 0.01;

/// Table 1 of the paper: F = 100 N, speed at each ω (rad/s, m/s).
const TABLE1: [(f64, f64); 6] = [
    (10.0, 0.0),
    (20.0, 0.0),
    (30.0, 0.05),
    (40.0, 0.06),
    (50.0, 0.08),
    (60.0, 0.04),
];
/// Table 2 of the paper: ω = 50 rad/s, speed at each F (N, m/s).
const TABLE2: [(f64, f64); 6] = [
    (50.0, 0.0),
    (100.0, 0.08),
    (150.0, 0.12),
    (200.0, 0.15),
    (250.0, 0.17),
    (300.0, 0.18),
];

/// One grid point under every measure and reading.
struct Point {
    omega: f64,
    force: f64,
    paper: Option<f64>,
    /// Literal reading, 5 s run.
    literal: Row,
    /// Literal reading, 1 s run.
    first_second: Row,
    /// μ = μ1 = DAMPING.
    damped: Row,
    /// c, c1 in N/cm.
    stiff: Row,
}

fn field(row: &Row, name: &str) -> f64 {
    let k = measurement_fields()
        .iter()
        .position(|(n, _)| *n == name)
        .expect("a measurement");
    row.fields.as_ref().map_or(f64::NAN, |f| f[k].as_f64())
}

impl Point {
    fn mean_5s(&self) -> f64 {
        field(&self.literal, "mean_speed")
    }
    fn steady(&self) -> f64 {
        field(&self.literal, "steady_speed")
    }
    fn mean_1s(&self) -> f64 {
        field(&self.first_second, "mean_speed")
    }
    fn damped(&self) -> f64 {
        field(&self.damped, "mean_speed")
    }
    fn stiff(&self) -> f64 {
        field(&self.stiff, "mean_speed")
    }
    /// Every measure and reading of the speed, in column order.
    fn speeds(&self) -> [f64; 5] {
        [
            self.mean_5s(),
            self.steady(),
            self.mean_1s(),
            self.damped(),
            self.stiff(),
        ]
    }
}

/// Column headings of the speed measures, in `Point::speeds` order (Markdown, CSV).
const MEASURES: [(&str, &str); 5] = [
    ("5 s mean", "mean_speed_5s"),
    ("steady", "steady_speed"),
    ("first 1 s", "mean_speed_1s"),
    ("μ = μ1 = 1 N·s/m", "mean_speed_damped"),
    ("c, c1 in N/cm", "mean_speed_stiff_ncm"),
];

/// A paper's case study: one axis over a base, every reading.
struct Study {
    points: Vec<Point>,
}

fn run_rows(grid: &Grid, base: &Params, threads: usize) -> Result<Vec<Row>> {
    let all: Vec<u64> = (0..grid.len()).collect();
    let mut rows = Vec::with_capacity(all.len());
    let never = AtomicBool::new(false);
    evaluate(
        grid,
        base,
        &RunOptions::default(),
        &all,
        threads,
        &never,
        |r| {
            rows.push(r);
            Ok(())
        },
    )?;
    rows.sort_by_key(|r| r.index);
    Ok(rows)
}

fn study(axis: Axis, base: Params, paper: &[(f64, f64)], threads: usize) -> Result<Study> {
    let grid = Grid::new(vec![axis], MAX_POINTS)?;
    let literal = run_rows(&grid, &base, threads)?;
    let first_second = run_rows(
        &grid,
        &base.with_values(&[("t_end", 1.0)]).unwrap(),
        threads,
    )?;
    let damped = run_rows(
        &grid,
        &base
            .with_values(&[("mu", DAMPING), ("mu1", DAMPING)])
            .unwrap(),
        threads,
    )?;
    let stiff = run_rows(
        &grid,
        &base
            .with_values(&[("c", STIFF_C), ("c1", STIFF_C1)])
            .unwrap(),
        threads,
    )?;
    let points = literal
        .into_iter()
        .zip(first_second)
        .zip(damped)
        .zip(stiff)
        .map(|(((literal, first_second), damped), stiff)| {
            let p = grid.params(&base, literal.index).expect("validated grid");
            let x = literal.grid[0];
            Point {
                omega: p.drive("omega"),
                force: p.drive("F"),
                paper: paper.iter().find(|(k, _)| *k == x).map(|(_, v)| *v),
                literal,
                first_second,
                damped,
                stiff,
            }
        })
        .collect();
    Ok(Study { points })
}

/// `vibrobot reproduce`.
pub fn reproduce(args: ReproduceArgs) -> Result<(), Failure> {
    check_out_dir(Some(&args.out), "the report, its tables and figures")?;
    let paper = match args.model.name() {
        Some(name) => Params::of(name).map_err(|e| Failure::Input(e.into()))?,
        None => Params::default(),
    };
    // The cases and the report are the paper's: its two-mass robot, with or without a rear
    // stop.
    if !Mechanics::is_two_mass(&paper) {
        return Err(Failure::Input(anyhow::anyhow!(
            "`--model {}`: reproduce runs the paper's cases on a two-mass robot (paper or two-sided)",
            paper.robot().name()
        )));
    }
    run(&args.out, paper).map_err(Failure::Run)
}

fn run(dir: &Path, paper: Params) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create `{}`", dir.display()))?;
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let at_f100 = paper.with_values(&[("F", 100.0)]).unwrap();
    let at_w50 = paper.with_values(&[("omega", 50.0)]).unwrap();
    let table1 = study(
        Axis::new(&paper, "omega", 10.0, 60.0, 6)?,
        at_f100,
        &TABLE1,
        threads,
    )?;
    let table2 = study(
        Axis::new(&paper, "F", 50.0, 300.0, 6)?,
        at_w50,
        &TABLE2,
        threads,
    )?;
    let fig8a = study(
        Axis::new(&paper, "omega", 10.0, 60.0, FINE)?,
        at_f100,
        &TABLE1,
        threads,
    )?;
    let fig8b = study(
        Axis::new(&paper, "F", 50.0, 300.0, FINE)?,
        at_w50,
        &TABLE2,
        threads,
    )?;
    let solidworks_params = paper
        .with_values(&[
            ("F", 300.0),
            ("omega", 50.0),
            ("f2", 0.0),
            ("mu", 0.0),
            ("mu1", 0.0),
        ])
        .unwrap();
    let solidworks = study(
        Axis::new(&paper, "F", 300.0, 300.0, 1)?,
        solidworks_params,
        &[(300.0, 0.18)],
        threads,
    )?;
    let base = &table1.points[2];
    debug_assert_eq!((base.omega, base.force), (30.0, 100.0));

    let mut written = Vec::new();
    for (name, s) in [
        ("table1.csv", &table1),
        ("table2.csv", &table2),
        ("solidworks.csv", &solidworks),
        ("fig8a_omega.csv", &fig8a),
        ("fig8b_force.csv", &fig8b),
    ] {
        write_csv(&dir.join(name), &s.points)?;
        written.push(name.to_string());
    }
    write_csv(&dir.join("base_case.csv"), std::slice::from_ref(base))?;
    written.push("base_case.csv".into());

    let plots = [
        fig8_plot(dir, "fig8a_omega.png", &fig8a, "omega", false)?,
        fig8_plot(dir, "fig8a_omega_readings.png", &fig8a, "omega", true)?,
        fig8_plot(dir, "fig8b_force.png", &fig8b, "F", false)?,
        fig8_plot(dir, "fig8b_force_readings.png", &fig8b, "F", true)?,
        trajectory_plots(dir, "base_case", &paper, "base case", ("4", "5"))?,
        trajectory_plots(
            dir,
            "solidworks",
            &solidworks_params,
            "SolidWorks case, F = 300 N, ω = 50 rad/s, f2 = 0",
            ("10", "10"),
        )?,
    ]
    .concat();
    written.extend(plots);

    let report = report(&table1, &table2, &fig8a, &fig8b, &solidworks, &paper);
    let path = dir.join("REPORT.md");
    std::fs::write(&path, report).with_context(|| format!("cannot write `{}`", path.display()))?;
    written.push("REPORT.md".into());
    for f in written {
        eprintln!("wrote {}", dir.join(f).display());
    }
    Ok(())
}

fn write_csv(path: &Path, points: &[Point]) -> Result<()> {
    let mut w = csv::Writer::from_path(path)
        .with_context(|| format!("cannot write `{}`", path.display()))?;
    let mut header = vec!["omega", "F", "paper_speed"];
    header.extend(MEASURES.iter().map(|(_, c)| *c));
    header.extend(["min_rel_disp", "max_rel_disp", "impacts", "status"]);
    w.write_record(&header)?;
    let num = |v: f64| {
        if v.is_finite() {
            v.to_string()
        } else {
            String::new()
        }
    };
    for p in points {
        let mut cells = vec![
            p.omega.to_string(),
            p.force.to_string(),
            p.paper.map(|v| v.to_string()).unwrap_or_default(),
        ];
        cells.extend(p.speeds().iter().map(|&v| num(v)));
        cells.push(num(field(&p.literal, "min_rel_disp")));
        cells.push(num(field(&p.literal, "max_rel_disp")));
        cells.push(num(field(&p.literal, "impacts")));
        let failed: Vec<&str> = [&p.literal, &p.first_second, &p.damped, &p.stiff]
            .iter()
            .filter(|r| r.status != STATUS_OK)
            .map(|r| r.status.as_str())
            .collect();
        cells.push(if failed.is_empty() {
            STATUS_OK.to_string()
        } else {
            failed.join("; ")
        });
        w.write_record(&cells)?;
    }
    w.flush()?;
    Ok(())
}

/// A Fig. 8 panel: our measures (or readings) as curves, the paper's table values as points.
fn fig8_plot(dir: &Path, name: &str, s: &Study, key: &str, readings: bool) -> Result<Vec<String>> {
    let x: Vec<f64> = s
        .points
        .iter()
        .map(|p| if key == "omega" { p.omega } else { p.force })
        .collect();
    let columns: &[usize] = if readings { &[0, 3, 4] } else { &[0, 1, 2] };
    let labels = [
        "ours, 5 s mean",
        "ours, steady (last half)",
        "ours, first 1 s",
        "μ = μ1 = 1 N·s/m, 5 s mean",
        "c, c1 in N/cm, 5 s mean",
    ];
    let curves: Vec<(Vec<f64>, Vec<f64>)> = columns
        .iter()
        .map(|&k| {
            x.iter()
                .zip(&s.points)
                .map(|(&x, p)| (x, p.speeds()[k]))
                .filter(|(_, y)| y.is_finite())
                .unzip()
        })
        .collect();
    let (px, py): (Vec<f64>, Vec<f64>) = x
        .iter()
        .zip(&s.points)
        .filter_map(|(&x, p)| p.paper.map(|v| (x, v)))
        .unzip();
    let (panel, fixed, table) = if key == "omega" {
        ("a", "F = 100 N", "paper, Table 1")
    } else {
        ("b", "ω = 50 rad/s", "paper, Table 2")
    };
    let what = if readings {
        "other readings"
    } else {
        "measures"
    };
    let title =
        format!("Fig. 8{panel}: platform speed, {fixed} ({what}; paper's table values as points)");
    let x_label = key_label(key);
    let series = columns
        .iter()
        .zip(&curves)
        .map(|(&k, (x, y))| Series {
            label: labels[k],
            x,
            y,
        })
        .collect();
    let plot = LinePlot {
        title: &title,
        x_label: &x_label,
        y_label: "platform speed, m/s",
        series,
        points: vec![Series {
            label: table,
            x: &px,
            y: &py,
        }],
        style: Style::Lines,
    };
    plot.write(&dir.join(name))?;
    Ok(vec![name.to_string()])
}

/// Figs. 4–5 style: displacements of body and platform, and the platform's speed, over 5 s.
fn trajectory_plots(
    dir: &Path,
    stem: &str,
    p: &Params,
    what: &str,
    (fig_x, fig_v): (&str, &str),
) -> Result<Vec<String>> {
    let mut request = RunRequest::new(*p, RunOptions::default());
    request.record = Some(request.default_spacing());
    let out = run_one(&request, None)?;
    let rec = out.trajectory.expect("recorded");
    let column = |name: &str| rec.column(name).expect("a two-mass trajectory's column");
    let (t, x1, x2, v2) = (column("t"), column("x1"), column("x2"), column("v2"));
    let titles = [
        format!("Displacements, {what} (paper's Fig. {fig_x})"),
        format!("Platform displacement, {what}"),
        format!("Platform speed, {what} (paper's Fig. {fig_v})"),
    ];
    write_trajectory_plots(
        dir,
        &format!("{stem}_"),
        [&titles[0], &titles[1], &titles[2]],
        [t, x1, x2, v2],
        &["png"],
    )
}

/// `+0.0467`, or `failed`.
fn speed(v: f64) -> String {
    if v.is_finite() {
        format!("{v:+.4}")
    } else {
        "failed".into()
    }
}

fn speed_table(out: &mut String, key: &str, unit: &str, points: &[Point]) {
    let _ = write!(out, "| {key}, {unit} | paper, m/s |");
    for (h, _) in MEASURES {
        let _ = write!(out, " {h} |");
    }
    let _ = writeln!(out, " x1 − x2 range, m | impacts |");
    let _ = writeln!(
        out,
        "|---:|---:|{}---:|---:|",
        "---:|".repeat(MEASURES.len())
    );
    for p in points {
        let x = if key == "ω" { p.omega } else { p.force };
        let paper = p.paper.map_or("–".into(), |v| format!("{v:.2}"));
        let _ = write!(out, "| {x} | {paper} |");
        for v in p.speeds() {
            let _ = write!(out, " {} |", speed(v));
        }
        let _ = writeln!(
            out,
            " {:.2} … {:.2} | {} |",
            field(&p.literal, "min_rel_disp"),
            field(&p.literal, "max_rel_disp"),
            field(&p.literal, "impacts")
        );
    }
}

/// How many table points each measure puts within CLOSE of the paper, and the largest gap.
fn agreement(points: &[&Point]) -> Vec<(usize, f64)> {
    (0..MEASURES.len())
        .map(|k| {
            let gaps: Vec<f64> = points
                .iter()
                .map(|p| (p.speeds()[k] - p.paper.expect("table point")).abs())
                .collect();
            (
                gaps.iter().filter(|g| **g <= CLOSE).count(),
                gaps.iter().cloned().fold(0.0, f64::max),
            )
        })
        .collect()
}

fn sign_changes(v: &[f64]) -> usize {
    v.windows(2).filter(|w| w[0] * w[1] < 0.0).count()
}

fn extremes(s: &Study, key: &str) -> ((f64, f64), (f64, f64)) {
    let mut lo = (f64::NAN, f64::INFINITY);
    let mut hi = (f64::NAN, f64::NEG_INFINITY);
    for p in &s.points {
        let x = if key == "omega" { p.omega } else { p.force };
        let v = p.mean_5s();
        if v < lo.1 {
            lo = (x, v);
        }
        if v > hi.1 {
            hi = (x, v);
        }
    }
    (lo, hi)
}

fn report(
    table1: &Study,
    table2: &Study,
    fig8a: &Study,
    fig8b: &Study,
    solidworks: &Study,
    paper: &Params,
) -> String {
    let paper = &Mechanics::from_params(paper);
    let base = &table1.points[2];
    let sw = &solidworks.points[0];
    let mut r = String::new();
    let w = &mut r;
    let _ = writeln!(w, "# The paper's cases, reproduced side by side\n");
    let _ = writeln!(
        w,
        "Generated by `vibrobot reproduce` (vibrobot {}). Every value marked *ours* is computed by \
         the simulator from the paper's equation (8) with its input data, read as \
         the model notes (`docs/model-notes.md`) say (event-driven integration with exact stick–slip, \
         every mode interval solved in closed form); the paper's values are quoted from its text (Korendiy 2018). \
         The model is not tuned to the paper: where the numbers differ, this report says so and \
         says what was tried to explain it.\n",
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(
        w,
        "The same tables are in `base_case.csv`, `table1.csv`, `table2.csv`, `solidworks.csv`, \
         and the fine Fig. 8 curves in `fig8a_omega.csv` and `fig8b_force.csv` (numbers in full \
         precision; `paper_speed` is empty where the paper gives no value).\n"
    );
    let _ = writeln!(w, "## What the columns mean\n");
    let _ = writeln!(
        w,
        "The paper reports one \"average speed\" per case without saying over which interval. \
         Three measures of the **same runs**, and two other **readings of the input data**, are \
         shown side by side; none changes equation (8).\n\n\
         - **5 s mean** — `(x2(5 s) − x2(0)) / 5 s`, over the 5 s the paper simulates (its \
         Figs. 4b, 6, 7). This is the main comparison.\n\
         - **steady** — the mean speed over the last half (whole excitation periods) of the 5 s \
         run, after the start-up transient.\n\
         - **first 1 s** — `x2(1 s) / 1 s` from a 1 s run (the paper's Figs. 4a and 5a show the \
         first second).\n\
         - **μ = μ1 = 1 N·s/m** (a reading): the paper writes `μ ≈ μ1 ≈ 0`; here read as small \
         but nonzero damping of both springs (a damping ratio of about {:.2} for the main spring \
         with the reduced mass), 5 s mean.\n\
         - **c, c1 in N/cm** (a reading): the stiffnesses read as 100 N/cm and 3000 N/cm \
         (10⁴ N/m and 3·10⁵ N/m), 5 s mean.\n",
        DAMPING / (2.0 * (paper.c * paper.m * paper.big_m / (paper.m + paper.big_m)).sqrt())
    );

    let _ = writeln!(w, "## Base case (Figs. 4–5): F = 100 N, ω = 30 rad/s\n");
    let _ = writeln!(w, "| quantity | paper | ours |");
    let _ = writeln!(w, "|---|---:|---:|");
    let _ = writeln!(
        w,
        "| mean platform speed, m/s | 0.05 | {} (5 s mean); {} (steady); {} (first 1 s) |",
        speed(base.mean_5s()),
        speed(base.steady()),
        speed(base.mean_1s())
    );
    let _ = writeln!(
        w,
        "| platform position x2(5 s), m | ≈ 0.25 (implied: 0.05 m/s · 5 s) | {:+.7} |",
        field(&base.literal, "x2_end")
    );
    let _ = writeln!(
        w,
        "| body amplitude from equilibrium, m | ≈ 0.05 | x1 − x2 from {:.3} to {:+.3} |",
        field(&base.literal, "min_rel_disp"),
        field(&base.literal, "max_rel_disp")
    );
    let _ = writeln!(
        w,
        "| impacts (restricting-spring engagements) in 5 s | one per period, implied by the stepwise motion (≈ 24) | {} |\n",
        field(&base.literal, "impacts")
    );
    let _ = writeln!(
        w,
        "![displacements](base_case_displacements.png)\n\n\
         ![platform displacement](base_case_platform_position.png)\n\n\
         ![platform speed](base_case_platform_speed.png)\n"
    );

    let _ = writeln!(w, "## Table 1: F = 100 N, ω from 10 to 60 rad/s\n");
    speed_table(w, "ω", "rad/s", &table1.points);
    let _ = writeln!(w, "\n## Table 2: ω = 50 rad/s, F from 50 to 300 N\n");
    speed_table(w, "F", "N", &table2.points);

    let _ = writeln!(w, "\n## SolidWorks case: F = 300 N, ω = 50 rad/s\n");
    let _ = writeln!(
        w,
        "The paper's SolidWorks Motion model neglects the friction between body and platform \
         (f2 = 0) and the springs' damping (μ = μ1 = 0), and keeps f1 = 0.17; so does this run \
         (equation (8) with f2 = 0).\n"
    );
    let period = std::f64::consts::TAU / sw.omega;
    let _ = writeln!(w, "| quantity | paper | ours |");
    let _ = writeln!(w, "|---|---:|---:|");
    let _ = writeln!(
        w,
        "| mean platform speed, m/s | ≈ 0.18 | {} (5 s mean); {} (steady); {} (first 1 s) |",
        speed(sw.mean_5s()),
        speed(sw.steady()),
        speed(sw.mean_1s())
    );
    let _ = writeln!(
        w,
        "| body deflection from equilibrium, m | up to 0.12 | x1 − x2 from {:.3} to {:+.3} |",
        field(&sw.literal, "min_rel_disp"),
        field(&sw.literal, "max_rel_disp")
    );
    let _ = writeln!(
        w,
        "| platform travel per step (period {:.4} s), m | ≈ 0.025 | {:+.4} (steady speed × period) |\n",
        period,
        sw.steady() * period
    );
    let _ = writeln!(
        w,
        "![displacements](solidworks_displacements.png)\n\n\
         ![platform displacement](solidworks_platform_position.png)\n\n\
         ![platform speed](solidworks_platform_speed.png)\n"
    );

    let _ = writeln!(
        w,
        "## Fig. 8, fine: {FINE} points each\n\n\
         (a) ω from 10 to 60 rad/s at F = 100 N; (b) F from 50 to 300 N at ω = 50 rad/s. The \
         paper's table values are drawn as points.\n"
    );
    let _ = writeln!(
        w,
        "![Fig. 8a, measures](fig8a_omega.png)\n\n\
         ![Fig. 8a, readings](fig8a_omega_readings.png)\n\n\
         ![Fig. 8b, measures](fig8b_force.png)\n\n\
         ![Fig. 8b, readings](fig8b_force_readings.png)\n"
    );

    // The discussion: every number in it is computed above.
    let table_points: Vec<&Point> = table1.points.iter().chain(&table2.points).collect();
    let agree = agreement(&table_points);
    let n = table_points.len();
    let ((lo_w, lo_v), (hi_w, hi_v)) = extremes(fig8a, "omega");
    let ((lo_f, lo_fv), (hi_f, hi_fv)) = extremes(fig8b, "F");
    let curve_a: Vec<f64> = fig8a.points.iter().map(Point::mean_5s).collect();
    let curve_b: Vec<f64> = fig8b.points.iter().map(Point::mean_5s).collect();
    let decreases_b = curve_b.windows(2).filter(|w| w[1] < w[0]).count();
    let static_deflection = paper.force / paper.c;
    let friction_bound = paper.f1 * (paper.m + paper.big_m) * paper.g;
    let pull = paper.c * field(&base.literal, "min_rel_disp").abs();
    let damped_negative = table_points.iter().filter(|p| p.damped() < 0.0).count();
    let stiff_no_impacts = table_points
        .iter()
        .filter(|p| field(&p.stiff, "impacts") == 0.0)
        .count();
    let stiff_max = table_points
        .iter()
        .map(|p| p.stiff().abs())
        .fold(0.0, f64::max);

    let _ = writeln!(
        w,
        "## Where ours and the paper's differ, and what was tried\n"
    );
    let _ = writeln!(
        w,
        "**The speeds do not match, under any measure.** The paper's values vary smoothly and \
         are never negative (Table 1 peaks at 0.08 m/s at ω = 50 rad/s, Table 2 grows with F to \
         0.18 m/s). Of the {n} table points, ours is within {CLOSE} m/s of the paper's value at:\n"
    );
    for ((h, _), (k, max_gap)) in MEASURES.iter().zip(&agree) {
        let _ = writeln!(
            w,
            "- {h}: {k} of {n} (largest difference {max_gap:.3} m/s);"
        );
    }
    let close: Vec<&&Point> = table_points
        .iter()
        .filter(|p| {
            p.speeds()
                .iter()
                .any(|v| (v - p.paper.expect("table point")).abs() <= CLOSE)
        })
        .collect();
    let close_at_zero = close.iter().filter(|p| p.paper == Some(0.0)).count();
    let jump_a = curve_a
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .fold(0.0, f64::max);
    let damped_a: Vec<f64> = fig8a.points.iter().map(Point::damped).collect();
    let _ = writeln!(
        w,
        "\nOf the {} table points where some column comes that close, {close_at_zero} are where \
         the paper reports 0 (the platform at rest). On the fine curves, our 5 s mean \
         ranges from {lo_v:+.4} m/s (ω = {lo_w}) to {hi_v:+.4} m/s (ω = {hi_w}) over ω and from \
         {lo_fv:+.4} m/s (F = {lo_f}) to {hi_fv:+.4} m/s (F = {hi_f}) over F; it changes sign \
         {} times along the ω curve and {} times along the F curve, and decreases at {} of the \
         {} steps in F where the paper's Fig. 8b only increases. Along ω, neighbouring points \
         0.25 rad/s apart differ by up to {jump_a:.3} m/s, more than the paper's whole range \
         (0 to 0.08 m/s): the response of equation (8) with these data is irregular, not the \
         smooth curves of Fig. 8.\n",
        close.len(),
        sign_changes(&curve_a),
        sign_changes(&curve_b),
        decreases_b,
        curve_b.len() - 1
    );
    let _ = writeln!(
        w,
        "**Why: the body swings metres behind the platform.** The paper describes a body \
         amplitude of about 0.05 m, just past the restricting spring's gap (0.85 Δ = 0.034 m). \
         With the stated data the main spring is far too soft for the drive: the static \
         deflection alone is F/c = {static_deflection:.1} m, {:.0} times the clearance Δ. In the \
         base case x1 − x2 runs from {:.2} m to {:+.2} m. Equation (8) has no stop on the far \
         side (the spring's free length is only Δ = 0.04 m; see the model notes, \"A limit the \
         equations do not have\"), so on the backswing the spring pulls the platform back with \
         up to c·|x1 − x2| ≈ {pull:.0} N, against a ground friction bound of only \
         f1·(M + m)·g = {friction_bound:.2} N. The forward pushes of the restricting spring and \
         these backward pulls nearly cancel, and the platform drifts either way by a few cm/s. \
         The SolidWorks case shows the same (x1 − x2 down to {:.2} m against the paper's 0.12 m \
         deflection).\n",
        static_deflection / paper.delta,
        field(&base.literal, "min_rel_disp"),
        field(&base.literal, "max_rel_disp"),
        field(&sw.literal, "min_rel_disp")
    );
    let _ = writeln!(
        w,
        "**What was tried, without changing the model:**\n\n\
         - *Which speed the paper means.* The steady-state speed brings {} and the first \
         second's mean {} of the {n} table points within {CLOSE} m/s, against {} for the 5 s \
         mean: the disagreement is not a matter of the averaging window.\n\
         - *Small damping* (μ = μ1 = {DAMPING} N·s/m, for \"μ ≈ μ1 ≈ 0\"). The swings are \
         shorter (base case x1 − x2 down to {:.2} m instead of {:.2} m) and the ω curve changes \
         sign {} times instead of {}; the 5 s mean is negative at {damped_negative} of the \
         {n} table points.\n\
         - *Stiffness in N/cm* (c = 10⁴ N/m, c1 = 3·10⁵ N/m). The body's swing shrinks to \
         centimetres (base case x1 − x2 within {:.3} … {:+.3} m), the scale the paper \
         describes, but then mostly stays inside the gap: {stiff_no_impacts} of the {n} table \
         points have no impact at all, and no speed exceeds {stiff_max:.4} m/s in magnitude.\n\
         - *Not tried:* the paper's literal sign function (\"takes the value 0\" for negative \
         speed, i.e. no friction on backward motion) and a stop on the far side are changes of \
         the model, not readings of its data; they belong to a separate model, not to this \
         reproduction.\n",
        agree[1].0,
        agree[2].0,
        agree[0].0,
        field(&base.damped, "min_rel_disp"),
        field(&base.literal, "min_rel_disp"),
        sign_changes(&damped_a),
        sign_changes(&curve_a),
        field(&base.stiff, "min_rel_disp"),
        field(&base.stiff, "max_rel_disp"),
    );
    let _ = writeln!(
        w,
        "**Conclusion.** Equation (8) with the paper's stated input data does not produce the \
         paper's Tables 1–2, Fig. 8 or the SolidWorks result, under any of the measures or \
         readings above. The independent check in the model notes (three integration methods \
         agreeing on x2(5 s) = −0.0320523 m for the base case; ours: {:+.7} m) rules out the \
         integration as the cause. The paper's numbers most likely come from a model or data \
         that differ from what it prints — a far-side stop, other stiffness or force values, or \
         a different friction law — which its text does not let us recover.",
        field(&base.literal, "x2_end")
    );
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_points_are_on_the_fine_grids() {
        // Steps of 0.25 rad/s and 1.25 N: 10 + 40·0.25 = 20, …, 50 + 40·1.25 = 100, …
        let a = Axis::new(&Params::default(), "omega", 10.0, 60.0, FINE).unwrap();
        let b = Axis::new(&Params::default(), "F", 50.0, 300.0, FINE).unwrap();
        for k in 0..6 {
            assert_eq!(a.value(40 * k), TABLE1[k as usize].0);
            assert_eq!(b.value(40 * k), TABLE2[k as usize].0);
        }
    }
}
