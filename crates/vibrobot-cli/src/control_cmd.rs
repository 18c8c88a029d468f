//! `vibrobot control`: the drive `(F, ω)` for a target speed, from a speed map computed once
//! (in parallel) and cached on disk, verified by simulating the chosen drive.
//!
//! The cache is a CSV file `speed-map-KEY.csv` in the cache directory (`--cache-dir`, else
//! `$XDG_CACHE_HOME/vibrobot`, else `~/.cache/vibrobot`); `KEY` is [`SpeedMap::key`] of the
//! fixed parameters, the grid and the run options, and the file repeats the key and the grid
//! so that a stale or foreign file is recomputed, never trusted. Numbers are written in Rust's
//! shortest round-trip form and read back exactly. Each row ends in its checksum (a comma and
//! the CRC-32 of the row before it, as in a sweep's journal: [`crate::table::checked_row`]), so
//! that a changed row is found, named and computed again rather than used.
//!
//! A map is computed under the lock `speed-map-KEY.csv.lock` beside its cache file
//! ([`crate::lock`]): a second `control` that needs the same map while it is computed is
//! refused, naming the process that computes it. Reading a complete cache needs no lock (it is
//! written whole, through `speed-map-KEY.csv.tmp` and a rename); a reader deletes a lock file
//! that a killed process left beside a complete map.

use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use anyhow::Context;
use clap::ValueEnum;
use rayon::prelude::*;
use vibrobot_core::report;
use vibrobot_core::study::control::{
    check_inputs, Axis, Grid, MapPoint, Prefer, Solution, SpeedMap, TRIES,
};
use vibrobot_core::study::optimize::Range;
use vibrobot_core::Params;
use vibrobot_core::RunOptions;

use crate::failure::{check_out_dir, input, Failure};
use crate::lock::{LockError, OutputLock};
use crate::output;
use crate::scenario::{self, ScenarioArgs};
use crate::table::{checked_row, push_checked_line, sibling};
use vibrobot_plot::{HeatMap, Level, Mark};

/// Arguments of `vibrobot control`.
#[derive(clap::Args)]
pub struct ControlArgs {
    #[command(flatten)]
    scenario: ScenarioArgs,
    /// The platform speed to reach (steady speed), m/s.
    #[arg(long, value_name = "V", allow_hyphen_values = true)]
    target_speed: f64,
    /// Range of the drive amplitude or frequency searched: F=LO:HI [default: F=0:300] and/or
    /// omega=LO:HI [default: omega=10:60].
    #[arg(long = "vary", value_name = "KEY=LO:HI")]
    vary: Vec<String>,
    /// Grid points per axis of the speed map.
    #[arg(
        long,
        value_name = "N",
        allow_hyphen_values = true,
        default_value_t = 41,
        value_parser = crate::count::count::<usize>
    )]
    points: usize,
    /// Which drive to choose among those that reach the target.
    #[arg(long, value_enum, default_value = "min-force")]
    prefer: PreferArg,
    /// Largest accepted miss of the verifying run, relative to the target.
    #[arg(
        long,
        value_name = "R",
        allow_hyphen_values = true,
        default_value_t = 0.05
    )]
    tolerance: f64,
    /// Directory of the speed-map cache [default: $XDG_CACHE_HOME/vibrobot or ~/.cache/vibrobot].
    #[arg(long, value_name = "DIR")]
    cache_dir: Option<PathBuf>,
    /// Print one JSON object instead of the human report.
    #[arg(long)]
    json: bool,
    /// Also draw the speed map (PNG and SVG) into DIR.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
}

#[derive(Clone, Copy, ValueEnum)]
enum PreferArg {
    /// The least drive amplitude F.
    MinForce,
    /// The least mean power put in, input_energy / t_end (the drive's work, or a coil's supply).
    MinPower,
}

/// The grid from the `--vary` ranges (only F and omega) and `--points`.
fn grid(args: &ControlArgs, base: &Params) -> Result<Grid, Failure> {
    let ranges = Range::parse_all(base, &args.vary).map_err(input)?;
    scenario::refuse_set_of_varied(
        &args.scenario.sets(),
        &["F", "omega"],
        "control, which chooses `F` and `omega` (give their ranges with `--vary KEY=LO:HI`)",
    )
    .map_err(input)?;
    Grid::of_ranges(&ranges, args.points).map_err(input)
}

/// Where the cache lives, if anywhere.
fn cache_dir(args: &ControlArgs) -> Option<PathBuf> {
    if let Some(d) = &args.cache_dir {
        return Some(d.clone());
    }
    let from = |var: &str| {
        std::env::var_os(var)
            .filter(|v| !v.is_empty())
            .map(PathBuf::from)
    };
    from("XDG_CACHE_HOME")
        .or_else(|| from("HOME").map(|h| h.join(".cache")))
        .map(|d| d.join("vibrobot"))
}

/// How the map was obtained.
struct MapSource {
    /// The cache file, if any.
    file: Option<PathBuf>,
    /// Whether it was read from the cache.
    cached: bool,
    /// Simulations run to compute it (0 when read).
    simulations: usize,
    /// Seconds spent computing or reading it.
    seconds: f64,
}

const HEADER: &str = "# vibrobot speed map 2";
const COLUMNS: &str = "F,omega,steady_speed,mean_power,crc32";
/// Lines before the first point's.
const HEAD_LINES: usize = 5;

/// A map axis's comment line, `# F=0:300:41` (the `--grid` form).
fn axis_text(a: &Axis) -> String {
    format!("# {a}")
}

/// The CSV text of a map.
fn map_text(map: &SpeedMap, key: u64) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{HEADER}");
    let _ = writeln!(s, "# key={key:016x}");
    let _ = writeln!(s, "{}", axis_text(&map.grid.force));
    let _ = writeln!(s, "{}", axis_text(&map.grid.omega));
    let _ = writeln!(s, "{COLUMNS}");
    let mut rows = Vec::new();
    for (i, p) in map.points.iter().enumerate() {
        let (f, w) = map.grid.point(i);
        push_checked_line(
            &mut rows,
            format!("{f},{w},{},{}", p.speed, p.power).as_bytes(),
        );
    }
    s.push_str(std::str::from_utf8(&rows).expect("numbers are ASCII"));
    s
}

/// Why a cached map is not used.
#[derive(Debug, PartialEq)]
enum Unusable {
    /// Another key or grid, an earlier format, or a damaged file.
    Foreign,
    /// A row (of this 1-based line) that fails its checksum.
    Altered { line: usize },
}

/// Read a map written by [`map_text`] for exactly this key and grid.
fn read_map(text: &str, key: u64, grid: &Grid) -> Result<SpeedMap, Unusable> {
    read_checked_map(text, key, grid)?.ok_or(Unusable::Foreign)
}

fn read_checked_map(text: &str, key: u64, grid: &Grid) -> Result<Option<SpeedMap>, Unusable> {
    let mut lines = text.lines();
    let expected = [
        HEADER.to_string(),
        format!("# key={key:016x}"),
        axis_text(&grid.force),
        axis_text(&grid.omega),
        COLUMNS.to_string(),
    ];
    for e in &expected {
        if lines.next() != Some(e.as_str()) {
            return Ok(None);
        }
    }
    let mut points = Vec::with_capacity(grid.len());
    for (i, line) in lines.enumerate() {
        let row = checked_row(line.as_bytes()).ok_or(Unusable::Altered {
            line: HEAD_LINES + i + 1,
        })?;
        let row = std::str::from_utf8(row).expect("a part of a line");
        let Ok(v) = row
            .split(',')
            .map(str::parse)
            .collect::<Result<Vec<f64>, _>>()
        else {
            return Ok(None);
        };
        let (f, w) = grid.point(i);
        if v.len() != 4 || v[0] != f || v[1] != w {
            return Ok(None);
        }
        // A failed run is NaN in both columns, a finished one finite in both: anything else is
        // a damaged file.
        let (speed, power) = (v[2], v[3]);
        if speed.is_nan() != power.is_nan() || speed.is_infinite() || power.is_infinite() {
            return Ok(None);
        }
        points.push(MapPoint { speed, power });
    }
    Ok((points.len() == grid.len()).then_some(SpeedMap {
        grid: grid.clone(),
        points,
    }))
}

/// The map cached at `path`, if it is there and is this key's and grid's; says why a cached
/// file is not used.
fn cached_map(path: &Path, key: u64, grid: &Grid) -> Option<SpeedMap> {
    let text = std::fs::read_to_string(path).ok()?;
    match read_map(&text, key, grid) {
        Ok(map) => Some(map),
        Err(Unusable::Foreign) => {
            eprintln!(
                "warning: the cached speed map `{}` does not match or is damaged; computing it again",
                path.display()
            );
            None
        }
        Err(Unusable::Altered { line }) => {
            eprintln!(
                "warning: the cached speed map `{}`, line {line}, does not match its checksum \
                 (the file was changed or damaged after it was written); computing the map again",
                path.display()
            );
            None
        }
    }
}

/// The speed map, from the cache or computed in parallel (and then cached). Refused while
/// another process computes the same map into the same cache.
fn speed_map(
    args: &ControlArgs,
    base: &Params,
    grid: Grid,
    options: &RunOptions,
) -> Result<(SpeedMap, MapSource), Failure> {
    let started = Instant::now();
    let key = SpeedMap::key(base, &grid, options);
    let mut file = cache_dir(args).map(|d| d.join(format!("speed-map-{key:016x}.csv")));
    let read = |path: &Path, quiet: bool| {
        let map = if quiet {
            let text = std::fs::read_to_string(path).ok()?;
            read_map(&text, key, &grid).ok()
        } else {
            cached_map(path, key, &grid)
        }?;
        let source = MapSource {
            file: Some(path.to_path_buf()),
            cached: true,
            simulations: 0,
            seconds: started.elapsed().as_secs_f64(),
        };
        Some((map, source))
    };
    // A complete map needs no lock: it is written whole, through a rename.
    if let Some(found) = file.as_deref().and_then(|p| read(p, true)) {
        clear_stale_lock(file.as_deref().expect("read from a file"));
        return Ok(found);
    }
    // Held until the map is cached.
    let _lock = match file.clone() {
        Some(path) => match lock_cache(&path)? {
            Some(lock) => {
                // Cached by another process since the first look, or there from the start but
                // not usable: then say why.
                if let Some(found) = read(&path, false) {
                    return Ok(found);
                }
                Some(lock)
            }
            None => {
                file = None;
                None
            }
        },
        None => None,
    };
    let show = std::io::stderr().is_terminal();
    let done = AtomicUsize::new(0);
    let total = grid.len();
    let map = SpeedMap::compute_with(base, grid, options, |n, run| {
        (0..n)
            .into_par_iter()
            .map(|i| {
                let p = run(i);
                let k = done.fetch_add(1, Ordering::Relaxed) + 1;
                if show && (k.is_multiple_of(64) || k == n) {
                    eprint!("\rspeed map: {k}/{n} runs");
                }
                p
            })
            .collect()
    });
    if show {
        eprintln!();
    }
    let mut source = MapSource {
        file: None,
        cached: false,
        simulations: total,
        seconds: started.elapsed().as_secs_f64(),
    };
    if let Some(path) = file {
        match write_atomically(&path, &map_text(&map, key)) {
            Ok(()) => source.file = Some(path),
            Err(e) => eprintln!(
                "warning: speed map not cached: {}",
                crate::failure::cause_chain(&e)
            ),
        }
    }
    Ok((map, source))
}

/// Delete the lock file beside the complete map `path` if no one holds it: one that a process
/// killed between caching the map and deleting its lock left, which no later command would
/// take over (a complete map is read without the lock).
fn clear_stale_lock(path: &Path) {
    let lock = sibling(path, ".lock");
    if lock.exists() {
        // Taken, it is deleted as it is released; held (by a process computing the same map
        // since before it was cached), it is left to its holder.
        drop(OutputLock::acquire(&lock));
    }
}

/// Hold the lock of the cache file `path` (made beside it, with the cache directory): refused
/// (exit code 2) while another process holds it; `None`, with a warning, where the cache cannot
/// be used at all (the map is then computed without it).
fn lock_cache(path: &Path) -> Result<Option<OutputLock>, Failure> {
    let lock = sibling(path, ".lock");
    let taken = match path.parent().map(std::fs::create_dir_all).transpose() {
        Err(e) => Err(LockError::Io(anyhow::Error::new(e).context(format!(
            "cannot create cache directory `{}`",
            path.parent().unwrap_or(Path::new(".")).display()
        )))),
        Ok(_) => OutputLock::acquire(&lock),
    };
    match taken {
        Ok(lock) => Ok(Some(lock)),
        Err(LockError::Busy(b)) => Err(Failure::Input(anyhow::anyhow!(
            "the speed-map cache `{}` is in use by {}, which is computing that map (it holds the \
             lock `{}`): wait for it to end and run again to read the map from the cache, or \
             pass another --cache-dir",
            path.display(),
            b.holder(),
            b.lock.display()
        ))),
        Err(LockError::Io(e)) => {
            eprintln!(
                "warning: speed map not cached: {}",
                crate::failure::cause_chain(&e)
            );
            Ok(None)
        }
    }
}

/// Write through a temporary file and a rename, so that a reader never sees half a map. The
/// temporary file, `FILE.tmp`, is written under the map's lock, so this process's alone; one
/// left by a process killed before its rename is written over, and renamed, by the next
/// computation of the map (one named by its process id used to be left for ever).
fn write_atomically(path: &Path, text: &str) -> anyhow::Result<()> {
    let dir = path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create cache directory `{}`", dir.display()))?;
    let tmp = sibling(path, ".tmp");
    std::fs::write(&tmp, text).with_context(|| format!("cannot write `{}`", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("cannot write `{}`", path.display()))
}

/// Run `vibrobot control`.
pub fn control(args: ControlArgs) -> Result<(), Failure> {
    let base = args.scenario.params().map_err(input)?;
    let grid = grid(&args, &base)?;
    check_out_dir(args.out.as_deref(), "the speed map's plot")?;
    let options = RunOptions {
        steady_periods: args.scenario.steady_periods,
        ..RunOptions::default()
    };
    check_inputs(&base, &grid, &options, args.target_speed, args.tolerance).map_err(input)?;
    let (map, source) = speed_map(&args, &base, grid, &options)?;
    let prefer = match args.prefer {
        PreferArg::MinForce => Prefer::MinForce,
        PreferArg::MinPower => Prefer::MinPower,
    };
    let solution = map.control(
        &base,
        &options,
        args.target_speed,
        prefer,
        args.tolerance,
        TRIES,
    );
    // The map, with the target's iso-line and the chosen drive, also where none was found.
    if let Some(dir) = &args.out {
        for f in draw_map(
            dir,
            &map,
            base.t_end(),
            amplitude_unit(&base),
            args.target_speed,
            solution.as_ref().ok(),
        )
        .context("drawing the speed map")
        .map_err(Failure::Run)?
        {
            eprintln!("wrote {f}");
        }
    }
    let solution = solution.map_err(|e| {
        // A map whose runs failed reaches less than it seems to: say how many, and why the
        // first did (as a sweep's rows do), rather than only the range of the rest.
        let failed = map.points.iter().filter(|p| !p.speed.is_finite()).count();
        if failed == 0 {
            return Failure::Run(e.into());
        }
        let why = map
            .points
            .iter()
            .position(|p| !p.speed.is_finite())
            .map(|i| map.grid.params(&base, i))
            .and_then(|p| vibrobot_core::simulate(&p, &options).err())
            .map_or(String::new(), |err| format!(": the first, {err}"));
        Failure::Run(anyhow::anyhow!(
            "{e}; {failed} of the map's {} runs failed{why}",
            map.points.len()
        ))
    })?;
    let (min, max) = map.range().expect("a solution comes from a map with runs");
    let relative_error = solution.relative_error();
    let g = &map.grid;
    if args.json {
        let origin = report::MapSource {
            cached: source.cached,
            file: source.file.as_ref().map(|f| f.display().to_string()),
            simulations: source.simulations,
        };
        let report = report::control_report(&solution, &map, prefer, &origin);
        println!("{}", output::json(&report));
    } else {
        let preference = match prefer {
            Prefer::MinForce => "the least force",
            Prefer::MinPower => "the least mean power",
        };
        let origin = match (&source.file, source.cached) {
            (Some(f), true) => format!("read from {}", f.display()),
            (Some(f), false) => format!(
                "computed ({} runs, {:.2} s) and cached in {}",
                source.simulations,
                source.seconds,
                f.display()
            ),
            (None, _) => format!(
                "computed ({} runs, {:.2} s), not cached",
                source.simulations, source.seconds
            ),
        };
        let miss = if relative_error.is_finite() {
            format!("{:+.2} % from the target", 100.0 * relative_error)
        } else {
            format!("{:+.2e} m/s from the target", solution.achieved_speed)
        };
        println!(
            "target speed      {:+.6} m/s (preferring {preference})",
            solution.target
        );
        let unit = amplitude_unit(&base);
        println!(
            "drive             F = {:.4} {unit}, omega = {:.4} rad/s",
            solution.force, solution.omega
        );
        println!(
            "predicted speed   {:+.6} m/s (speed map, interpolated)",
            solution.predicted_speed
        );
        println!(
            "achieved speed    {:+.6} m/s (verifying run, {miss})",
            solution.achieved_speed
        );
        println!("mean power in     {:.4} W", solution.power);
        println!(
            "speed map         {} x {} over F {}..{} {unit}, omega {}..{} rad/s: {origin}",
            g.force.len(),
            g.omega.len(),
            g.force.first(),
            g.force.last(),
            g.omega.first(),
            g.omega.last()
        );
        println!("reachable speeds  {min:+.6} .. {max:+.6} m/s");
        println!("verification      {} simulation(s)", solution.simulations);
    }
    Ok(())
}

/// The unit of the robot's drive amplitude `F` (N for a force, V for a coil's supply).
fn amplitude_unit(base: &Params) -> &'static str {
    base.spec("F").map_or("N", |(_, s)| s.unit)
}

/// Draw the map's steady speed as a heat map into `dir`, over ω (across) and F (up) as a
/// sweep over `omega` then `F` draws it, with the target speed's iso-line and the chosen drive.
fn draw_map(
    dir: &Path,
    map: &SpeedMap,
    t_end: f64,
    unit: &str,
    target: f64,
    chosen: Option<&Solution>,
) -> anyhow::Result<Vec<String>> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create output directory `{}`", dir.display()))?;
    let g = &map.grid;
    let (nf, nw) = (g.force.len() as usize, g.omega.len() as usize);
    let x: Vec<f64> = g.omega.values().collect();
    let y: Vec<f64> = g.force.values().collect();
    // The map's points run F fastest (Grid::point); the heat map wants z[j·nx + i] at
    // (ω_i, F_j).
    let z: Vec<f64> = (0..nf)
        .flat_map(|j| (0..nw).map(move |i| map.points[i * nf + j].speed))
        .collect();
    let title =
        format!("Steady platform speed over the drive frequency and amplitude ({t_end} s runs)");
    let level_label = format!("target {target:+} m/s");
    let mark_label = chosen.map(|s| {
        format!(
            "chosen: omega = {:.3} rad/s, F = {:.3} {unit}",
            s.omega, s.force
        )
    });
    let marks: Vec<Mark> = chosen
        .iter()
        .zip(&mark_label)
        .map(|(s, label)| Mark {
            x: s.omega,
            y: s.force,
            label,
        })
        .collect();
    let plot = HeatMap {
        title: &title,
        x_label: "drive frequency omega, rad/s",
        y_label: &format!("drive amplitude F, {unit}"),
        z_label: "steady speed, m/s",
        x: &x,
        y: &y,
        z: &z,
        level: Some(Level {
            value: target,
            label: &level_label,
        }),
        marks: &marks,
    };
    crate::output::save_figure(dir, "speed_map", |path| plot.write(path))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 3 x 2 map with a failed run (NaN) and awkward numbers.
    fn map() -> SpeedMap {
        let grid = Grid::new((0.0, 300.0, 3), (10.0, 60.0, 2)).unwrap();
        let points = (0..grid.len())
            .map(|i| match i {
                4 => MapPoint {
                    speed: f64::NAN,
                    power: f64::NAN,
                },
                _ => MapPoint {
                    speed: (0.1 + 0.2) * i as f64 - 0.25,
                    power: 1e-300 + i as f64,
                },
            })
            .collect();
        SpeedMap { grid, points }
    }

    #[test]
    fn a_cached_map_reads_back_and_a_changed_row_is_named_by_its_line() {
        let map = map();
        let text = map_text(&map, 7);
        let back = read_map(&text, 7, &map.grid).unwrap();
        for (a, b) in back.points.iter().zip(&map.points) {
            assert_eq!(a.speed.to_bits(), b.speed.to_bits());
            assert_eq!(a.power.to_bits(), b.power.to_bits());
        }
        // Another key is another map, not a damaged one.
        assert_eq!(
            read_map(&text, 8, &map.grid).unwrap_err(),
            Unusable::Foreign
        );
        // One digit of a speed changed: still a number, but not the row that was written.
        let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
        let line = HEAD_LINES + 3; // the third point's
        let (row, sum) = lines[line - 1].rsplit_once(',').unwrap();
        let cells: Vec<&str> = row.split(',').collect();
        let speed = cells[2].replacen('3', "4", 1);
        assert_ne!(speed, cells[2]);
        lines[line - 1] = format!("{},{},{speed},{},{sum}", cells[0], cells[1], cells[3]);
        let edited = lines.join("\n") + "\n";
        assert_eq!(
            read_map(&edited, 7, &map.grid).unwrap_err(),
            Unusable::Altered { line }
        );
        // A map of the earlier format, without checksums, is computed again.
        let old = text.replace("speed map 2", "speed map 1");
        assert_eq!(read_map(&old, 7, &map.grid).unwrap_err(), Unusable::Foreign);
    }
}
