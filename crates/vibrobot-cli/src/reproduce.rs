//! `vibrobot reproduce`: the paper's cases run through equation (8) unchanged, with the paper's
//! values beside ours, written as `REPORT.md`, CSV tables and PNG plots.
//!
//! `REPORT.md` is a template, `reproduce/report.md`: its prose is fixed, and its `{{name}}`
//! placeholders (numbers, the speed tables) are filled from the runs; filling refuses a
//! placeholder left unfilled or a value the template has no place for.
//!
//! Besides the literal reading (mean speed over the 5 s runs the paper shows), the report gives
//! other *measures* of the same runs (steady-state speed, first second) and two other *readings*
//! of the paper's input data (small damping, stiffness in N/cm) as clearly labelled columns.
//! They are investigation: the model is never changed or tuned to the paper's numbers.
//!
//! The run holds the lock `DIR/.vibrobot.lock` of its `--out DIR` ([`crate::lock`]): a second
//! command writing into the same folder is refused.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use anyhow::{bail, Context, Result};
use vibrobot_core::report::Real;
use vibrobot_core::robots::two_mass::Mechanics;
use vibrobot_core::study::sweep::{measurement_fields, Axis, Grid, MAX_POINTS, STATUS_OK};
use vibrobot_core::Params;
use vibrobot_core::{run as run_one, RunOptions, RunRequest};

use crate::failure::{check_out_dir, Failure};
use crate::lock::{OutputLock, FOLDER_LOCK};
use crate::output::write_trajectory_plots;
use crate::points::evaluate;
use crate::scenario::ModelArg;
use crate::table::Row;
use crate::table_plot::key_label;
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
    // stop, linear or not.
    if !Mechanics::is_two_mass(&paper) {
        return Err(Failure::Input(anyhow::anyhow!(
            "`--model {}`: reproduce runs the paper's cases on a two-mass robot (paper, two-sided or nonlinear)",
            paper.robot().name()
        )));
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create `{}`", args.out.display()))
        .map_err(Failure::Input)?;
    // The folder is this run's alone until it ends (see `crate::lock`).
    let _lock = OutputLock::acquire_or_refuse(
        &args.out.join(FOLDER_LOCK),
        &format!("`--out {}`", args.out.display()),
        "another command writing into it",
        "wait for it to end, or choose another --out",
    )?;
    run(&args.out, paper).map_err(Failure::Run)
}

fn run(dir: &Path, paper: Params) -> Result<()> {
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
    // The paper's own check, the SolidWorks Motion model, has an open counterpart: the same
    // case as rigid bodies in a physics engine, its platform sized for the equations' stroke.
    let sw_literal = &solidworks.points[0].literal;
    let stroke = [
        field(sw_literal, "min_rel_disp"),
        field(sw_literal, "max_rel_disp"),
    ];
    let spacing = RunRequest::new(solidworks_params, RunOptions::default()).default_spacing();
    let rigid = vibrobot_rigid::simulate(
        &solidworks_params,
        &vibrobot_rigid::Settings::for_params(&solidworks_params),
        stroke,
        spacing,
    )
    .context("the rigid-body run of the SolidWorks case")?;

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
        crate::rigid_cmd::rigid_figures(
            dir,
            "solidworks_rigid_",
            "SolidWorks case as rigid bodies (Rapier)",
            &rigid,
            &["png"],
        )?,
    ]
    .concat();
    written.extend(plots);

    let report = report(
        &table1,
        &table2,
        &fig8a,
        &fig8b,
        (&solidworks, &rigid.measured),
        &paper,
    )?;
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
            Real(v).to_string()
        } else {
            String::new()
        }
    };
    for p in points {
        let mut cells = vec![
            num(p.omega),
            num(p.force),
            p.paper.map(num).unwrap_or_default(),
        ];
        cells.extend(p.speeds().iter().map(|&v| num(v)));
        cells.push(num(field(&p.literal, "min_rel_disp")));
        cells.push(num(field(&p.literal, "max_rel_disp")));
        // A count: a whole number, as the sweep's counts are written.
        let impacts = field(&p.literal, "impacts");
        cells.push(if impacts.is_finite() {
            format!("{impacts}")
        } else {
            String::new()
        });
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
    let x_label = key_label(&Params::default(), key);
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
        dashes: vec![],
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
    let (_, names) = crate::output::figure_words(&p.robot().words());
    write_trajectory_plots(
        dir,
        &format!("{stem}_"),
        [&titles[0], &titles[1], &titles[2]],
        &names,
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

/// The Markdown speed table of `points` along `key` (`ω` or `F`, in `unit`), without a final
/// newline.
fn speed_table(key: &str, unit: &str, points: &[Point]) -> String {
    let mut out = String::new();
    let _ = write!(out, "| {key}, {unit} | paper, m/s |");
    for (h, _) in MEASURES {
        let _ = write!(out, " {h} |");
    }
    let _ = writeln!(out, " x1 − x2 range, m | impacts |");
    let _ = write!(
        out,
        "|---:|---:|{}---:|---:|",
        "---:|".repeat(MEASURES.len())
    );
    for p in points {
        let x = if key == "ω" { p.omega } else { p.force };
        let paper = p.paper.map_or("–".into(), |v| format!("{v:.2}"));
        let _ = write!(out, "\n| {x} | {paper} |");
        for v in p.speeds() {
            let _ = write!(out, " {} |", speed(v));
        }
        let _ = write!(
            out,
            " {:.2} … {:.2} | {} |",
            field(&p.literal, "min_rel_disp"),
            field(&p.literal, "max_rel_disp"),
            field(&p.literal, "impacts")
        );
    }
    out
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

/// The report's prose, with a `{{name}}` placeholder for every value computed from the runs.
const TEMPLATE: &str = include_str!("reproduce/report.md");

/// The text of `REPORT.md`: [`TEMPLATE`] filled with the values of the runs.
fn report(
    table1: &Study,
    table2: &Study,
    fig8a: &Study,
    fig8b: &Study,
    (solidworks, rigid): (&Study, &vibrobot_rigid::Measured),
    paper: &Params,
) -> Result<String> {
    let paper = &Mechanics::from_params(paper);
    let base = &table1.points[2];
    let sw = &solidworks.points[0];
    let period = std::f64::consts::TAU / sw.omega;

    // The discussion: every number in it is computed here.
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
    let agreement_list: Vec<String> = MEASURES
        .iter()
        .zip(&agree)
        .map(|((h, _), (k, max_gap))| {
            format!("- {h}: {k} of {n} (largest difference {max_gap:.3} m/s);")
        })
        .collect();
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

    // Names ending in `_2` are the same quantity as without, rounded to 2 decimals for the prose.
    let values: Vec<(&str, String)> = vec![
        ("version", env!("CARGO_PKG_VERSION").to_string()),
        (
            "damping_ratio",
            format!(
                "{:.2}",
                DAMPING
                    / (2.0 * (paper.c * paper.m * paper.big_m / (paper.m + paper.big_m)).sqrt())
            ),
        ),
        // Base case.
        ("base_mean_5s", speed(base.mean_5s())),
        ("base_steady", speed(base.steady())),
        ("base_mean_1s", speed(base.mean_1s())),
        (
            "base_x2_end",
            format!("{:+.7}", field(&base.literal, "x2_end")),
        ),
        (
            "base_rel_min",
            format!("{:.3}", field(&base.literal, "min_rel_disp")),
        ),
        (
            "base_rel_max",
            format!("{:+.3}", field(&base.literal, "max_rel_disp")),
        ),
        ("base_impacts", field(&base.literal, "impacts").to_string()),
        // Tables 1 and 2.
        ("table1", speed_table("ω", "rad/s", &table1.points)),
        ("table2", speed_table("F", "N", &table2.points)),
        // SolidWorks case.
        ("sw_mean_5s", speed(sw.mean_5s())),
        ("sw_steady", speed(sw.steady())),
        ("sw_mean_1s", speed(sw.mean_1s())),
        (
            "sw_rel_min",
            format!("{:.3}", field(&sw.literal, "min_rel_disp")),
        ),
        (
            "sw_rel_max",
            format!("{:+.3}", field(&sw.literal, "max_rel_disp")),
        ),
        ("sw_period", format!("{period:.4}")),
        ("sw_step", format!("{:+.4}", sw.steady() * period)),
        ("rw_mean_5s", speed(rigid.mean_speed)),
        ("rw_steady", speed(rigid.steady_speed)),
        ("rw_rel_min", format!("{:.3}", rigid.min_rel_disp)),
        ("rw_rel_max", format!("{:+.3}", rigid.max_rel_disp)),
        ("rw_step", format!("{:+.4}", rigid.steady_speed * period)),
        ("rw_dt", format!("{:e}", vibrobot_rigid::DEFAULT_DT)),
        // Fig. 8.
        ("fine", FINE.to_string()),
        // Where ours and the paper's differ.
        ("n", n.to_string()),
        ("close", CLOSE.to_string()),
        ("agreement", agreement_list.join("\n")),
        ("close_points", close.len().to_string()),
        ("close_at_zero", close_at_zero.to_string()),
        ("lo_v", format!("{lo_v:+.4}")),
        ("lo_w", lo_w.to_string()),
        ("hi_v", format!("{hi_v:+.4}")),
        ("hi_w", hi_w.to_string()),
        ("lo_fv", format!("{lo_fv:+.4}")),
        ("lo_f", lo_f.to_string()),
        ("hi_fv", format!("{hi_fv:+.4}")),
        ("hi_f", hi_f.to_string()),
        ("sign_changes_a", sign_changes(&curve_a).to_string()),
        ("sign_changes_b", sign_changes(&curve_b).to_string()),
        ("decreases_b", decreases_b.to_string()),
        ("steps_b", (curve_b.len() - 1).to_string()),
        ("jump_a", format!("{jump_a:.3}")),
        // Why.
        ("static_deflection", format!("{static_deflection:.1}")),
        (
            "deflection_ratio",
            format!("{:.0}", static_deflection / paper.delta),
        ),
        (
            "base_rel_min_2",
            format!("{:.2}", field(&base.literal, "min_rel_disp")),
        ),
        (
            "base_rel_max_2",
            format!("{:+.2}", field(&base.literal, "max_rel_disp")),
        ),
        ("pull", format!("{pull:.0}")),
        ("friction_bound", format!("{friction_bound:.2}")),
        (
            "sw_rel_min_2",
            format!("{:.2}", field(&sw.literal, "min_rel_disp")),
        ),
        // What was tried.
        ("steady_close", agree[1].0.to_string()),
        ("first_1s_close", agree[2].0.to_string()),
        ("mean_5s_close", agree[0].0.to_string()),
        ("damping", DAMPING.to_string()),
        (
            "damped_rel_min_2",
            format!("{:.2}", field(&base.damped, "min_rel_disp")),
        ),
        ("damped_sign_changes_a", sign_changes(&damped_a).to_string()),
        ("damped_negative", damped_negative.to_string()),
        (
            "stiff_rel_min",
            format!("{:.3}", field(&base.stiff, "min_rel_disp")),
        ),
        (
            "stiff_rel_max",
            format!("{:+.3}", field(&base.stiff, "max_rel_disp")),
        ),
        ("stiff_no_impacts", stiff_no_impacts.to_string()),
        ("stiff_max", format!("{stiff_max:.4}")),
    ];
    fill(TEMPLATE, &values).context("the REPORT.md template `reproduce/report.md`")
}

/// `template` with every `{{name}}` replaced by the text that `values` gives for `name`.
///
/// Fails on a placeholder that `values` leaves unfilled, a value for a name the template has no
/// placeholder for, a name given twice and a `{{` without its `}}`, so that a template and the
/// code that fills it cannot drift apart. Filled-in text is not searched for placeholders.
fn fill(template: &str, values: &[(&str, String)]) -> Result<String> {
    for (k, (name, _)) in values.iter().enumerate() {
        if values[..k].iter().any(|(other, _)| other == name) {
            bail!("a value for `{{{{{name}}}}}` is given twice");
        }
    }
    let mut used = vec![false; values.len()];
    let mut out = String::with_capacity(template.len());
    let mut rest = template;
    while let Some(start) = rest.find("{{") {
        out.push_str(&rest[..start]);
        let after = &rest[start + 2..];
        let Some(end) = after.find("}}") else {
            bail!("a `{{{{` without its `}}}}`");
        };
        let name = &after[..end];
        let Some(k) = values.iter().position(|(n, _)| *n == name) else {
            bail!("the placeholder `{{{{{name}}}}}` is left unfilled");
        };
        used[k] = true;
        out.push_str(&values[k].1);
        rest = &after[end + 2..];
    }
    out.push_str(rest);
    if let Some(k) = used.iter().position(|u| !u) {
        bail!(
            "a value is given for `{{{{{}}}}}`, which is not a placeholder of the template",
            values[k].0
        );
    }
    Ok(out)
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

    /// A point whose every run failed: each measure is NaN.
    fn failed_point(omega: f64, force: f64, paper: Option<f64>) -> Point {
        let row = Row {
            index: 0,
            grid: vec![omega],
            fields: None,
            status: "failed".into(),
        };
        Point {
            omega,
            force,
            paper,
            literal: row.clone(),
            first_second: row.clone(),
            damped: row.clone(),
            stiff: row,
        }
    }

    fn failed_study(axis: &str, table: &[(f64, f64)]) -> Study {
        let points = table
            .iter()
            .map(|&(x, v)| match axis {
                "omega" => failed_point(x, 100.0, Some(v)),
                _ => failed_point(50.0, x, Some(v)),
            })
            .collect();
        Study { points }
    }

    fn values(pairs: &[(&'static str, &str)]) -> Vec<(&'static str, String)> {
        pairs.iter().map(|&(n, v)| (n, v.to_string())).collect()
    }

    #[test]
    fn fill_puts_each_value_at_every_placeholder_of_its_name() {
        let filled = fill(
            "speed {{v}} m/s, {{n}} points; again {{v}}.\n{{table}}\nend\n",
            &values(&[("n", "12"), ("v", "+0.0467"), ("table", "| a |\n| b |")]),
        )
        .unwrap();
        assert_eq!(
            filled,
            "speed +0.0467 m/s, 12 points; again +0.0467.\n| a |\n| b |\nend\n"
        );
        // Filled-in text is not searched for placeholders; text without any stays as it is.
        assert_eq!(fill("{{a}}", &values(&[("a", "{{a}}")])).unwrap(), "{{a}}");
        assert_eq!(fill("no placeholder", &[]).unwrap(), "no placeholder");
    }

    #[test]
    fn fill_refuses_a_placeholder_left_unfilled() {
        let e = fill("{{a}} and {{b}}", &values(&[("a", "1")])).unwrap_err();
        assert!(e.to_string().contains("`{{b}}` is left unfilled"), "{e}");
        let e = fill("{{a}} and {{b", &values(&[("a", "1")])).unwrap_err();
        assert!(e.to_string().contains("without its `}}`"), "{e}");
    }

    #[test]
    fn fill_refuses_a_value_the_template_has_no_placeholder_for() {
        let e = fill("{{a}}", &values(&[("a", "1"), ("b", "2")])).unwrap_err();
        assert!(
            e.to_string()
                .contains("`{{b}}`, which is not a placeholder"),
            "{e}"
        );
        let e = fill("{{a}}", &values(&[("a", "1"), ("a", "2")])).unwrap_err();
        assert!(e.to_string().contains("`{{a}}` is given twice"), "{e}");
    }

    #[test]
    fn the_report_template_and_its_values_agree() {
        // Failed runs are enough: `fill` fails on any placeholder or value without its pair.
        let table1 = failed_study("omega", &TABLE1);
        let table2 = failed_study("F", &TABLE2);
        let solidworks = Study {
            points: vec![failed_point(50.0, 300.0, Some(0.18))],
        };
        let params = Params::default();
        let rigid = vibrobot_rigid::Measured {
            mean_speed: f64::NAN,
            steady_speed: f64::NAN,
            ..Default::default()
        };
        let text = report(
            &table1,
            &table2,
            &table1,
            &table2,
            (&solidworks, &rigid),
            &params,
        )
        .unwrap();
        assert!(text.starts_with("# The paper's cases, reproduced side by side\n"));
        assert!(!text.contains("{{") && !text.contains("}}"));
        assert!(text.contains("| 30 | 0.05 | failed | failed | failed | failed | failed |"));
    }
}
