//! `vibrobot rigid` and `vibrobot compare`: the robot as rigid bodies in a physics engine
//! (`vibrobot-rigid`), alone or set beside the equations.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use vibrobot_core::run::record::default_spacing;
use vibrobot_core::{run, Params, RunOptions, RunRequest, Summary, Value};
use vibrobot_plot::{LinePlot, Series, Style};
use vibrobot_rigid::{Measured, RigidError, Run, Settings, MODELS};

use crate::failure::{bad_option, check_out_dir, Failure};
use crate::output::{figure_files, write_trajectory_plots};
use crate::scenario::{self, ModelArg};

/// Arguments of `vibrobot rigid` and `vibrobot compare`.
#[derive(clap::Args)]
pub struct RigidArgs {
    /// Scenario file (TOML, keys as listed by `vibrobot params`; `model = "NAME"` picks the
    /// robot: `paper` or `two-sided`).
    scenario: Option<PathBuf>,
    #[command(flatten)]
    model: ModelArg,
    /// Override a parameter: KEY=VALUE (repeatable; wins over the scenario file).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Simulated time, s (same as --set t_end=S).
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    t_end: Option<f64>,
    /// The engine's time step, s [default: 1e-4, or a 200th of the robot's fastest period
    /// (the drive's, or the springs' with every stop engaged) where that is shorter]; a step
    /// longer than a 40th of that period is refused.
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    dt: Option<f64>,
    /// Print one JSON object instead of the human summary.
    #[arg(long)]
    json: bool,
    /// Write the files into DIR: `rigid` the trajectory, its plots, the poses and the
    /// animation; `compare` its report with plots.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
}

/// The scenario, the engine's settings and the equations' run of it (whose stroke sizes the
/// platform), or why there is none.
struct Prepared {
    params: Params,
    settings: Settings,
    spacing: f64,
    equations: vibrobot_core::RunOutput,
}

/// The step factors of `compare`'s convergence table: four times, twice, once and half the
/// step asked for (the report's is the third).
const FACTORS: [f64; 4] = [4.0, 2.0, 1.0, 0.5];

fn prepare(args: &RigidArgs, record: bool) -> Result<Prepared, Failure> {
    let sets = scenario::overrides(&args.set, args.t_end);
    let params = scenario::assemble(args.scenario.as_deref(), &sets, args.model.name())
        .map_err(|e| Failure::Input(e.into()))?;
    let name = params.robot().name();
    if !MODELS.contains(&name) {
        return Err(Failure::Input(RigidError::Model(name.to_string()).into()));
    }
    let settings = Settings {
        dt: args.dt.unwrap_or(Settings::for_params(&params).dt),
        ..Settings::default()
    };
    // `compare` runs every step of its table: each is checked before the first run.
    let factors: &[f64] = if record { &FACTORS } else { &[1.0] };
    for factor in factors {
        let run = Settings {
            dt: settings.dt * factor,
            ..settings
        };
        run.check(&params).map_err(|e| match e {
            RigidError::Setting { expected, .. } if *factor != 1.0 => bad_option(
                "dt",
                settings.dt,
                &format!(
                    "a step whose convergence table (4·dt, 2·dt, dt, dt/2) `compare` can run: at {factor}·dt the step must be {expected}"
                ),
            ),
            RigidError::Setting {
                name,
                value,
                expected,
            } => bad_option(name, value, &expected),
            other => Failure::Input(other.into()),
        })?;
    }
    check_out_dir(args.out.as_deref(), "the files")?;
    let spacing = default_spacing(params.period(), params.t_end());
    let request = RunRequest {
        record: record.then_some(spacing),
        ..RunRequest::new(params, RunOptions::default())
    };
    let equations = run(&request, None)?;
    Ok(Prepared {
        params,
        settings,
        spacing,
        equations,
    })
}

/// A rigid-body run of `p` at `settings`, timed; exit 1 where the engine's run fails.
fn rigid_run(prepared: &Prepared, settings: &Settings) -> Result<(Run, f64), Failure> {
    let s = &prepared.equations.summary;
    let start = Instant::now();
    let run = vibrobot_rigid::simulate(
        &prepared.params,
        settings,
        [s.min_rel_disp, s.max_rel_disp],
        prepared.spacing,
    )
    .map_err(|e| match e {
        RigidError::OffPlatform { .. } => Failure::Run(e.into()),
        _ => Failure::Input(e.into()),
    })?;
    Ok((run, start.elapsed().as_secs_f64()))
}

/// `vibrobot rigid`.
pub fn rigid(args: RigidArgs) -> Result<(), Failure> {
    let prepared = prepare(&args, false)?;
    let (run, wall) = rigid_run(&prepared, &prepared.settings)?;
    if let Some(dir) = &args.out {
        let files = write_rigid(dir, &prepared.params, &run)
            .context("writing the rigid-body run")
            .map_err(Failure::Run)?;
        for f in files {
            eprintln!("wrote {f}");
        }
    }
    let model = prepared.params.robot().name();
    if args.json {
        println!("{}", json(&run, model, wall));
    } else {
        print!("{}", human(&run, model, wall));
    }
    Ok(())
}

/// The JSON of a rigid-body run: the measurements of `simulate --json` that apply, under their
/// names, then the engine's settings and the bodies' sizes.
fn json(run: &Run, model: &str, wall: f64) -> String {
    let mut map = serde_json::Map::new();
    for (name, v) in run.measured.fields() {
        let v = match v {
            Value::Real(x) => number(x),
            Value::Count(n) => n.into(),
        };
        map.insert(name.into(), v);
    }
    let g = &run.geometry;
    map.insert("model".into(), model.into());
    map.insert("dt".into(), number(run.settings.dt));
    map.insert("steps".into(), run.steps.into());
    map.insert("wall_seconds".into(), number(wall));
    map.insert(
        "body_size".into(),
        g.body.iter().map(|v| number(*v)).collect(),
    );
    map.insert(
        "platform_size".into(),
        g.platform.iter().map(|v| number(*v)).collect(),
    );
    serde_json::Value::Object(map).to_string()
}

fn number(v: f64) -> serde_json::Value {
    serde_json::Number::from_f64(v).map_or(serde_json::Value::Null, Into::into)
}

fn human(run: &Run, model: &str, wall: f64) -> String {
    let m = &run.measured;
    let g = &run.geometry;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "rigid bodies of `{model}`: steel cube {:.6} m, platform {:.6} x {:.6e} x {:.6} m",
        g.body[0], g.platform[0], g.platform[1], g.platform[2]
    );
    let _ = writeln!(
        s,
        "simulated {:.6} s in {} steps of {:e} s ({wall:.2} s wall)",
        m.t_end, run.steps, run.settings.dt
    );
    let _ = writeln!(
        s,
        "platform  x2(t_end) = {:+.7} m, v2 = {:+.6} m/s",
        m.x2_end, m.v2_end
    );
    let _ = writeln!(s, "mean speed          = {:+.6} m/s", m.mean_speed);
    let _ = writeln!(
        s,
        "steady speed        = {:+.6} m/s (last {} periods)",
        m.steady_speed, m.steady_periods
    );
    let _ = writeln!(
        s,
        "x1 - x2 range       = [{:+.5}, {:+.5}] m",
        m.min_rel_disp, m.max_rel_disp
    );
    let _ = writeln!(s, "impacts             = {}", m.impacts);
    let _ = writeln!(
        s,
        "platform stuck      = {:.2} % of the time (slower than {} m/s)",
        100.0 * m.stick_fraction,
        vibrobot_rigid::STICK_SPEED
    );
    s
}

/// The trajectory (CSV), its plots, the poses (JSON) and the animation (SVG) of a run.
fn write_rigid(dir: &Path, p: &Params, run: &Run) -> Result<Vec<String>> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create output directory `{}`", dir.display()))?;
    let mut csv = String::from("t,x1,v1,x2,v2,u,y1,y2,front,rear\n");
    for s in &run.samples {
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{},{}",
            s.t,
            s.x1,
            s.v1,
            s.x2,
            s.v2,
            s.x1 - s.x2,
            s.y[0],
            s.y[1],
            u8::from(s.engaged[0]),
            u8::from(s.engaged[1])
        );
    }
    let mut written = Vec::new();
    let mut file = |name: &str, text: &str| -> Result<()> {
        let path = dir.join(name);
        std::fs::write(&path, text)
            .with_context(|| format!("cannot write `{}`", path.display()))?;
        written.push(path.display().to_string());
        Ok(())
    };
    file("trajectory.csv", &csv)?;
    file("scene.json", &vibrobot_rigid::scene::poses_json(run))?;
    let title = format!(
        "{} as rigid bodies: F = {} N, omega = {} rad/s",
        p.robot().name(),
        p.get("F").unwrap_or(0.0),
        p.get("omega").unwrap_or(0.0)
    );
    file(
        "robot.svg",
        &vibrobot_rigid::scene::animated_svg(run, &title),
    )?;
    for f in rigid_figures(dir, "", "rigid bodies", run, &["png", "svg"])? {
        written.push(dir.join(f).display().to_string());
    }
    Ok(written)
}

/// The paper's Fig. 10 of a rigid-body run, `what` naming it in the titles: the figures
/// `{prefix}displacements`, `{prefix}platform_position`, `{prefix}platform_speed` in `dir`,
/// once per extension; the file names.
pub fn rigid_figures(
    dir: &Path,
    prefix: &str,
    what: &str,
    run: &Run,
    exts: &[&str],
) -> Result<Vec<String>> {
    let [t, x1, x2, v2] = run.columns();
    let titles = [
        format!("Displacements of the body and the platform, {what} (paper's Fig. 10)"),
        format!("Platform displacement, {what}"),
        format!("Platform speed, {what} (paper's Fig. 10)"),
    ];
    let names = ["body x1".to_string(), "platform x2".to_string()];
    write_trajectory_plots(
        dir,
        prefix,
        [&titles[0], &titles[1], &titles[2]],
        &names,
        [&t, &x1, &x2, &v2],
        exts,
    )
}

/// `vibrobot compare`.
pub fn compare(args: RigidArgs) -> Result<(), Failure> {
    let prepared = prepare(&args, true)?;
    let dt = prepared.settings.dt;
    let mut rows = Vec::new();
    for factor in FACTORS {
        let settings = Settings {
            dt: dt * factor,
            ..prepared.settings
        };
        let (run, wall) = rigid_run(&prepared, &settings)?;
        eprintln!(
            "dt = {:e} s: mean speed {:+.6} m/s ({wall:.2} s wall)",
            run.settings.dt, run.measured.mean_speed
        );
        rows.push((run, wall));
    }
    let report = Report {
        params: &prepared.params,
        equations: &prepared.equations,
        runs: &rows,
        main: 2,
    };
    if let Some(dir) = &args.out {
        let files = report
            .write(dir)
            .context("writing the comparison")
            .map_err(Failure::Run)?;
        for f in files {
            eprintln!("wrote {f}");
        }
    }
    if args.json {
        println!("{}", report.json());
    } else {
        print!("{}", report.tables());
    }
    Ok(())
}

/// The equations and the rigid bodies on one scenario.
struct Report<'a> {
    params: &'a Params,
    equations: &'a vibrobot_core::RunOutput,
    /// The rigid-body runs at each step of the convergence table, with their wall times.
    runs: &'a [(Run, f64)],
    /// Which of them is the report's (the step asked for).
    main: usize,
}

/// Linear interpolation of `(t, y)` at `at` (`t` increasing).
fn interpolate(t: &[f64], y: &[f64], at: f64) -> f64 {
    let i = t.partition_point(|&s| s <= at).clamp(1, t.len() - 1);
    let (t0, t1) = (t[i - 1], t[i]);
    if t1 == t0 {
        return y[i];
    }
    y[i - 1] + (y[i] - y[i - 1]) * (at - t0) / (t1 - t0)
}

impl Report<'_> {
    fn equations_column(&self, name: &str) -> Vec<f64> {
        let tr = self.equations.trajectory.as_ref().expect("recorded");
        tr.column(name).expect("a two-mass column").to_vec()
    }

    /// The largest |x2_rigid − x2_equations| over the run, m.
    fn largest_gap(&self, run: &Run) -> f64 {
        let (t, x2) = (self.equations_column("t"), self.equations_column("x2"));
        run.samples
            .iter()
            .map(|s| (s.x2 - interpolate(&t, &x2, s.t)).abs())
            .fold(0.0, f64::max)
    }

    /// The comparison as one JSON object: both runs' measurements under their names, and the
    /// convergence table's rows.
    fn json(&self) -> String {
        let fields = |fields: &[(&str, Value)]| {
            let mut map = serde_json::Map::new();
            for (name, v) in fields {
                let v = match v {
                    Value::Real(x) => number(*x),
                    Value::Count(n) => (*n).into(),
                };
                map.insert((*name).into(), v);
            }
            serde_json::Value::Object(map)
        };
        let e = &self.equations.summary;
        let (run, _) = &self.runs[self.main];
        let convergence: Vec<serde_json::Value> = self
            .runs
            .iter()
            .map(|(run, wall)| {
                serde_json::json!({
                    "dt": number(run.settings.dt),
                    "mean_speed": number(run.measured.mean_speed),
                    "mean_speed_difference": number(run.measured.mean_speed - e.mean_speed),
                    "largest_x2_difference": number(self.largest_gap(run)),
                    "impacts": run.measured.impacts,
                    "wall_seconds": number(*wall),
                })
            })
            .collect();
        serde_json::json!({
            "model": self.params.robot().name(),
            "dt": number(run.settings.dt),
            "equations": fields(&e.fields()),
            "rigid": fields(&run.measured.fields()),
            "converged": self.converged(),
            "convergence": convergence,
        })
        .to_string()
    }

    /// Whether the report's step has settled: halving it changes the rigid bodies' mean speed
    /// by less than half their difference from the equations' (else the difference is the
    /// step's, not the models').
    fn converged(&self) -> bool {
        let e = self.equations.summary.mean_speed;
        let at = |i: usize| self.runs[i].0.measured.mean_speed;
        let (here, finer) = (at(self.main), at(self.main + 1));
        (here - finer).abs() <= 0.5 * (here - e).abs().max(1e-6)
    }

    /// The parameters that differ from the robot's defaults, `key = value` (none: "the
    /// defaults").
    fn scenario(&self) -> String {
        let p = self.params;
        let changed: Vec<String> = p
            .robot()
            .table()
            .iter()
            .filter_map(|spec| {
                let v = p.get(spec.key)?;
                (v.to_bits() != spec.default.to_bits()).then(|| {
                    format!("{} = {} {}", spec.key, v, spec.unit)
                        .trim_end()
                        .to_string()
                })
            })
            .collect();
        if changed.is_empty() {
            "the defaults".into()
        } else {
            changed.join(", ")
        }
    }

    /// The measurements side by side and the convergence table, Markdown.
    fn tables(&self) -> String {
        let e: &Summary = &self.equations.summary;
        let (run, wall) = &self.runs[self.main];
        let r: &Measured = &run.measured;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "| measurement | equations (`{}`) | rigid bodies (dt = {:e} s) | difference |\n|---|---:|---:|---:|",
            self.params.robot().name(),
            run.settings.dt
        );
        let equations: Vec<(&str, f64)> =
            e.fields().iter().map(|(n, v)| (*n, v.as_f64())).collect();
        for (name, rv) in r.fields().map(|(n, v)| (n, v.as_f64())) {
            let ev = equations
                .iter()
                .find(|(n, _)| *n == name)
                .map_or(f64::NAN, |(_, v)| *v);
            let _ = if matches!(name, "impacts" | "steady_periods") {
                writeln!(s, "| {name} | {ev} | {rv} | {:+} |", rv - ev)
            } else {
                writeln!(s, "| {name} | {ev:.6} | {rv:.6} | {:+.6} |", rv - ev)
            };
        }
        let _ = writeln!(
            s,
            "\n| dt, s | mean speed, m/s | \\|Δ mean speed\\|, m/s | largest \\|Δx2\\| over the run, m | impacts | wall, s | wall per simulated s |\n|---:|---:|---:|---:|---:|---:|---:|"
        );
        for (run, wall) in self.runs {
            let m = &run.measured;
            let _ = writeln!(
                s,
                "| {:e} | {:+.6} | {:.2e} | {:.2e} | {} | {wall:.2} | {:.3} |",
                run.settings.dt,
                m.mean_speed,
                (m.mean_speed - e.mean_speed).abs(),
                self.largest_gap(run),
                m.impacts,
                wall / m.t_end
            );
        }
        let gaps: Vec<f64> = self
            .runs
            .iter()
            .map(|(r, _)| (r.measured.mean_speed - e.mean_speed).abs())
            .collect();
        let ratios: Vec<String> = gaps
            .windows(2)
            .map(|w| format!("{:.2}", w[0] / w[1]))
            .collect();
        let _ = writeln!(
            s,
            "\nThe equations (closed form, every event located): mean speed {:+.6} m/s. The report's step, {:e} s, took {wall:.2} s. \
             Each halving of the step divided the mean speed's difference by {} (2 at first order).",
            e.mean_speed,
            run.settings.dt,
            ratios.join(", ")
        );
        let _ = if self.converged() {
            writeln!(
                s,
                "\n**Settled at the report's step**: halving it changes the rigid bodies' mean speed by less than half their difference from the equations'."
            )
        } else {
            writeln!(
                s,
                "\n**Not settled at the report's step**: halving it changes the rigid bodies' mean speed by more than half their difference from the equations', so that difference is the step's as much as the models'; compare again with a shorter `--dt`."
            )
        };
        s
    }

    /// `report.md` and its plots in `dir`; the paths written.
    fn write(&self, dir: &Path) -> Result<Vec<String>> {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create output directory `{}`", dir.display()))?;
        let (run, _) = &self.runs[self.main];
        let (te, x1e, x2e, v2e) = (
            self.equations_column("t"),
            self.equations_column("x1"),
            self.equations_column("x2"),
            self.equations_column("v2"),
        );
        let [tr, x1r, x2r, v2r] = run.columns();
        let gap: Vec<f64> = run
            .samples
            .iter()
            .map(|s| s.x2 - interpolate(&te, &x2e, s.t))
            .collect();
        let series = |label, x, y| Series { label, x, y };
        let figures = [
            (
                "compare_displacements",
                "Displacements: the equations and the rigid bodies",
                "displacement, m",
                vec![
                    series("body x1, equations", &te[..], &x1e[..]),
                    series("body x1, rigid", &tr, &x1r),
                    series("platform x2, equations", &te, &x2e),
                    series("platform x2, rigid", &tr, &x2r),
                ],
            ),
            (
                "compare_speed",
                "Platform speed: the equations and the rigid bodies",
                "platform speed dx2/dt, m/s",
                vec![
                    series("equations", &te[..], &v2e[..]),
                    series("rigid", &tr, &v2r),
                ],
            ),
            (
                "compare_difference",
                "Platform position, rigid bodies less the equations",
                "x2 rigid - x2 equations, m",
                vec![series("difference", &tr[..], &gap[..])],
            ),
        ];
        let mut written = Vec::new();
        let mut images = Vec::new();
        for (stem, title, y_label, series) in figures {
            let plot = LinePlot {
                title,
                x_label: "time t, s",
                y_label,
                series,
                points: vec![],
                style: Style::Lines,
                dashes: vec![],
            };
            for f in figure_files(dir, stem, &["png", "svg"], |path| plot.write(path))? {
                written.push(dir.join(&f).display().to_string());
            }
            images.push(stem);
        }
        let mut md = String::new();
        let p = self.params;
        let g = &run.geometry;
        let _ = writeln!(
            md,
            "# The equations and the rigid bodies\n\nScenario: `{}` with {} (every other parameter as `vibrobot params --model {}` lists).\n",
            p.robot().name(),
            self.scenario(),
            p.robot().name()
        );
        let _ = writeln!(
            md,
            "The bodies (steel, {} kg/m³): the exciting body a cube of {:.4} m; the platform {:.4} × {:.5} × {:.4} m, \
             long enough for the body's stroke [{:.4}, {:.4}] m with a quarter of it to spare at each end; the support plate a half-space. \
             Rotations are locked as a guide holds them. The geometry is that of `{}`{}.\n",
            vibrobot_rigid::STEEL_DENSITY,
            g.body[0],
            g.platform[0],
            g.platform[1],
            g.platform[2],
            self.equations.summary.min_rel_disp,
            self.equations.summary.max_rel_disp,
            p.robot().name(),
            if g.stops[1].is_some() {
                " (a rear stop: the housing's rear wall)"
            } else {
                " (one stop, in front)"
            }
        );
        md.push_str(&self.tables());
        for stem in images {
            let _ = writeln!(md, "\n![{stem}]({stem}.png)");
        }
        md.push_str(DIFFERENCES);
        let path = dir.join("report.md");
        std::fs::write(&path, md).with_context(|| format!("cannot write `{}`", path.display()))?;
        written.push(path.display().to_string());
        Ok(written)
    }
}

/// What the engine does differently, and what that does to the numbers.
const DIFFERENCES: &str = "
## What the engine does differently

- **Contacts are soft constraints** solved iteratively (projected Gauss–Seidel, 8 iterations a
  step, warm-started): the bodies sink into each other by a fraction of a millimetre and the
  normal forces settle over a few steps instead of being exactly `m·g` and `(M + m)·g`.
- **Friction** is one coefficient per contact (static = kinetic, as in the equations), in the
  engine's simplified model: one Coulomb constraint per contact manifold, bounded by its
  normal impulse. A box sliding to rest on the plate stops within 2e-5 of the closed-form
  distance `v0²/(2·f·g)`. A stuck contact is held by the solver, not exactly: the platform
  creeps where the equations hold `ẋ2 = 0`, and it counts as stuck below 1e-4 m/s.
- **The stops are springs**, as in the equations (no collision, so no restitution enters);
  their force, like the main spring's, is applied over each step at the relative displacement
  predicted for the step's middle, the drive at the step's middle.
- **No event is located**: a stick–slip switch or an engagement falls somewhere inside a step,
  so the motion converges at first order in the step at best (the convergence table above
  shows what this case does). The mean speed, a small residue of the platform's large swings
  back and forth, is the most sensitive figure.
- **The step must resolve the fastest period** (the drive's, or the springs' with every stop
  engaged): the default is at most a 200th of it, and a step longer than a 40th is refused. A
  stop ten times stiffer than the paper's sent the base case backwards at 1e-4 s, where the
  equations go forwards.
";
