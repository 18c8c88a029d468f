//! The `vibrobot` binary as a user runs it: output formats, files, and exit codes.

mod common;

use common::{json, vibrobot};
use predicates::prelude::*;

#[test]
fn simulate_json_has_every_documented_field() {
    let v = json(&["simulate", "--json"]);
    for key in [
        "t_end",
        "x1_end",
        "v1_end",
        "x2_end",
        "v2_end",
        "mean_speed",
        "steady_speed",
        "impacts",
        "segments",
        "min_rel_disp",
        "max_rel_disp",
        "stick_fraction",
        "energy_residual",
    ] {
        assert!(v.get(key).is_some(), "missing {key} in {v}");
    }
    // The model notes' reference for the default scenario.
    assert!((v["x2_end"].as_f64().unwrap() + 0.0320523).abs() < 1e-6);
    assert_eq!(v["impacts"].as_u64(), Some(27));
}

#[test]
fn set_overrides_the_scenario_file() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("s.toml");
    std::fs::write(&f, "omega = 50\nt_end = 1.0\n").unwrap();
    let from_file = json(&["simulate", f.to_str().unwrap(), "--json"]);
    let direct = json(&["simulate", "--set", "omega=50", "--t-end", "1", "--json"]);
    assert_eq!(from_file["x2_end"], direct["x2_end"]);
    let overridden = json(&[
        "simulate",
        f.to_str().unwrap(),
        "--set",
        "omega=30",
        "--json",
    ]);
    let base_1s = json(&["simulate", "--t-end", "1", "--json"]);
    assert_eq!(overridden["x2_end"], base_1s["x2_end"]);
}

#[test]
fn adaptive_method_agrees_with_the_closed_form() {
    // Two independent solutions of the same segments agree to 1e-9 m on x2(5 s) (core tests).
    let closed = json(&["simulate", "--json"]);
    let adaptive = json(&[
        "simulate", "--method", "adaptive", "--rtol", "1e-12", "--json",
    ]);
    assert_eq!(adaptive["method"], "adaptive");
    let d = closed["x2_end"].as_f64().unwrap() - adaptive["x2_end"].as_f64().unwrap();
    assert!(d.abs() < 1e-9, "{d}");
    assert_eq!(closed["segments"], adaptive["segments"]);
}

#[test]
fn human_summary_is_printed_without_json() {
    vibrobot()
        .args(["simulate", "--t-end", "1"])
        .assert()
        .success()
        .stdout(predicate::str::contains("mean speed").and(predicate::str::contains("impacts")));
}

#[test]
fn timestep_method_agrees_roughly_and_reports_itself() {
    let v = json(&["simulate", "--method", "timestep", "--dt", "1e-5", "--json"]);
    assert_eq!(v["method"], "timestep");
    // First-order method: the core tests bound its relative error by 1000·dt, i.e. 1 % of
    // the reference −0.0320523 m at dt = 1e-5 s (measured: 0.18 %).
    assert!((v["x2_end"].as_f64().unwrap() + 0.0320523).abs() < 0.01 * 0.0320523);
}

#[test]
fn out_writes_the_trajectory_and_plots() {
    let dir = tempfile::tempdir().unwrap();
    vibrobot()
        .args(["simulate", "--out", dir.path().to_str().unwrap()])
        .assert()
        .success();
    for f in [
        "trajectory.csv",
        "displacements.png",
        "displacements.svg",
        "platform_speed.png",
        "platform_speed.svg",
        "platform_position.png",
        "platform_position.svg",
    ] {
        let p = dir.path().join(f);
        assert!(
            p.metadata().map(|m| m.len() > 1000).unwrap_or(false),
            "{f} missing or empty"
        );
    }
    let csv = std::fs::read_to_string(dir.path().join("trajectory.csv")).unwrap();
    let mut lines = csv.lines();
    assert!(lines.next().unwrap().starts_with("t,x1,v1,x2,v2,u,mode"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    // Dense (200 per period over 5 s ≈ 4800) plus one row per event (166), in time order.
    assert!(rows.len() > 4800, "{}", rows.len());
    let events = rows.iter().filter(|r| r[7] == "1").count();
    assert_eq!(events, 166);
    let t: Vec<f64> = rows.iter().map(|r| r[0].parse().unwrap()).collect();
    assert!(t.windows(2).all(|w| w[0] <= w[1]));
    assert_eq!(*t.last().unwrap(), 5.0);
}

#[test]
fn params_lists_every_key_with_unit() {
    vibrobot().arg("params").assert().success().stdout(
        predicate::str::contains("omega")
            .and(predicate::str::contains("rad/s"))
            .and(predicate::str::contains("t_end")),
    );
}

/// Each bad input: exit code 2 and a message naming what to fix.
#[test]
fn bad_input_exits_2_and_names_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let bad_toml = dir.path().join("bad.toml");
    std::fs::write(&bad_toml, "omega = = 3\n").unwrap();
    let string_value = dir.path().join("str.toml");
    std::fs::write(&string_value, "omega = \"fast\"\n").unwrap();
    let missing = dir.path().join("missing.toml");
    let cases: Vec<(Vec<String>, &str)> = vec![
        (vec!["--set".into(), "mass=1".into()], "mass"),
        (vec!["--set".into(), "omega=fast".into()], "omega"),
        (vec!["--set".into(), "omega=nan".into()], "omega"),
        (vec!["--set".into(), "F=inf".into()], "F"),
        (vec!["--set".into(), "m=0".into()], "`m`"),
        (vec!["--set".into(), "M=-5".into()], "`M`"),
        (vec!["--set".into(), "c=-1".into()], "`c`"),
        (vec!["--set".into(), "c1=-1".into()], "`c1`"),
        (vec!["--set".into(), "mu=-0.1".into()], "`mu`"),
        (vec!["--set".into(), "mu1=-0.1".into()], "`mu1`"),
        (vec!["--set".into(), "f1=-0.1".into()], "`f1`"),
        (vec!["--set".into(), "f2=-0.1".into()], "`f2`"),
        (vec!["--set".into(), "ratio=0".into()], "`ratio`"),
        (vec!["--set".into(), "ratio=1.2".into()], "`ratio`"),
        (vec!["--set".into(), "delta=0".into()], "`delta`"),
        (vec!["--set".into(), "omega=0".into()], "`omega`"),
        (vec!["--set".into(), "t_end=0".into()], "`t_end`"),
        (vec!["--t-end".into(), "-1".into()], "`t_end`"),
        (vec!["--rtol".into(), "-1e-8".into()], "`rtol`"),
        (
            vec![
                "--method".into(),
                "timestep".into(),
                "--dt".into(),
                "-1".into(),
            ],
            "`dt`",
        ),
        (vec!["--dt".into(), "1e-5".into()], "`dt`"),
        (
            vec!["--steady-periods".into(), "1000".into()],
            "steady-periods",
        ),
        (vec!["--set".into(), "omega".into()], "KEY=VALUE"),
        (
            vec![
                "--method".into(),
                "timestep".into(),
                "--dt".into(),
                "0".into(),
            ],
            "`dt`",
        ),
        (
            vec![
                "--method".into(),
                "timestep".into(),
                "--dt".into(),
                "10".into(),
            ],
            "`dt`",
        ),
        (vec!["--rtol".into(), "0".into()], "`rtol`"),
        // A stop so stiff that its contact lasts less than a clock step at t_end = 5 s.
        (vec!["--set".into(), "c1=1e30".into()], "`c1` = 1e30"),
        // Runs that cannot fit their step budget are refused up front, not after minutes:
        // 1e300 s holds 4.8e300 excitation periods against 10⁸ steps; 5 s at dt = 1e-12 s is
        // 5e12 time steps against at most 1e10.
        // The step limit was not set: the run's length is named, with the limit.
        (vec!["--t-end".into(), "1e300".into()], "`t_end` = 1e300"),
        (vec!["--max-steps".into(), "0".into()], "`max-steps`"),
        (vec!["--max-steps".into(), "-1".into()], "--max-steps"),
        (
            vec!["--steady-periods".into(), "-1".into()],
            "--steady-periods",
        ),
        (
            vec![
                "--method".into(),
                "timestep".into(),
                "--dt".into(),
                "1e-12".into(),
            ],
            "`dt`",
        ),
        (vec![bad_toml.display().to_string()], "not valid TOML"),
        (vec![string_value.display().to_string()], "omega"),
        (vec![missing.display().to_string()], "cannot read"),
        // --out names a folder: an existing file is refused before the run.
        (
            vec!["--out".into(), bad_toml.display().to_string()],
            "a file of that name exists",
        ),
    ];
    for (args, needle) in cases {
        let out = vibrobot().arg("simulate").args(&args).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
}

#[test]
fn a_run_that_cannot_finish_exits_1_and_says_where() {
    // A step budget of 50 is exhausted long before 5 s: the error names t and the mode.
    let out = vibrobot()
        .args(["simulate", "--max-steps", "50"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("step limit of 50")
            && stderr.contains("t = ")
            && stderr.contains("mode ground"),
        "{stderr}"
    );
}

// ---------------------------------------------------------------- parameter sweeps

/// Run `vibrobot` with `args` in `dir`, expecting success.
fn ok_in(dir: &std::path::Path, args: &[&str]) {
    let out = vibrobot().current_dir(dir).args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Run `vibrobot` with `args` in `dir`, expecting bad input (exit code 2); its stderr.
fn refused_in(dir: &std::path::Path, args: &[&str]) -> String {
    let out = vibrobot().current_dir(dir).args(args).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    err
}

/// Rows of a CSV result, header first (split on commas: these rows have no quoted cells).
fn csv_rows(path: &std::path::Path) -> Vec<Vec<String>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

/// A small 2-D grid, short runs: 3 × 4 points of 0.5 s.
const SMALL: [&str; 7] = [
    "sweep",
    "--grid",
    "omega=20:50:3",
    "--grid",
    "F=50:300:4",
    "--t-end",
    "0.5",
];

#[test]
fn a_sweep_point_equals_simulate_json_field_for_field() {
    let dir = tempfile::tempdir().unwrap();
    let out = vibrobot()
        .current_dir(dir.path())
        .args(SMALL)
        .args(["--out", "s.csv"])
        .output()
        .unwrap();
    assert!(out.status.success());
    // stderr is not a terminal here: no progress bar, only the closing summary line.
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !stderr.contains("ETA") && stderr.lines().count() == 1,
        "{stderr}"
    );
    let rows = csv_rows(&dir.path().join("s.csv"));
    let header = &rows[0];
    assert_eq!(header[..2], ["omega", "F"]);
    assert_eq!(header.last().unwrap(), "status");
    // 3 × 4 points, grid order: omega slowest. Row 1 + 7 is (omega[1], F[3]) = (35, 300).
    assert_eq!(rows.len(), 1 + 12);
    let row = &rows[1 + 7];
    assert_eq!((row[0].as_str(), row[1].as_str()), ("35.0", "300.0"));
    assert_eq!(row.last().unwrap(), "ok");
    let v = json(&[
        "simulate", "--set", "omega=35", "--set", "F=300", "--t-end", "0.5", "--json",
    ]);
    // Every column between the grid keys and status is a field of `simulate --json`, with
    // the identical number.
    for (name, cell) in header[2..header.len() - 1].iter().zip(&row[2..]) {
        let expected = v[name.as_str()]
            .as_f64()
            .unwrap_or_else(|| panic!("{name}"));
        assert_eq!(cell.parse::<f64>().unwrap(), expected, "{name}");
    }
    assert_eq!(
        header.len() - 3,
        vibrobot_core::run::measure::MEASUREMENTS.len()
    );
}

#[test]
fn threads_and_shards_do_not_change_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for ext in ["csv", "parquet"] {
        let one = format!("one.{ext}");
        let two = format!("two.{ext}");
        ok_in(
            d,
            &[&SMALL[..], &["--threads", "1", "--out", &one]].concat(),
        );
        ok_in(
            d,
            &[&SMALL[..], &["--threads", "2", "--out", &two]].concat(),
        );
        let reference = std::fs::read(d.join(&one)).unwrap();
        assert_eq!(std::fs::read(d.join(&two)).unwrap(), reference, "{ext}");
        for layout in ["interleaved", "contiguous"] {
            let mut parts = Vec::new();
            for i in 0..3 {
                let part = format!("part-{layout}-{i}.{ext}");
                let shard = format!("{i}/3");
                ok_in(
                    d,
                    &[
                        &SMALL[..],
                        &["--shard", &shard, "--shard-layout", layout, "--out", &part],
                    ]
                    .concat(),
                );
                parts.push(part);
            }
            // Parts in any order give the single run's file.
            let merged = format!("merged-{layout}.{ext}");
            let args: Vec<&str> =
                ["merge", &parts[2], &parts[0], &parts[1], "--out", &merged].into();
            ok_in(d, &args);
            assert_eq!(
                std::fs::read(d.join(&merged)).unwrap(),
                reference,
                "{ext} {layout}"
            );
        }
    }
    // The Parquet file holds the CSV's values: merged back to CSV it is the same file.
    ok_in(d, &["merge", "one.parquet", "--out", "from-parquet.csv"]);
    assert_eq!(
        std::fs::read(d.join("from-parquet.csv")).unwrap(),
        std::fs::read(d.join("one.csv")).unwrap()
    );
}

#[test]
fn a_shard_beyond_the_grid_writes_an_empty_part_and_says_so() {
    // A 10-task job array over 3 points: tasks past the grid have nothing to do.
    let dir = tempfile::tempdir().unwrap();
    let out = vibrobot()
        .current_dir(dir.path())
        .args(["sweep", "--grid", "omega=10:20:3", "--shard", "5/10"])
        .args(["--out", "part.csv"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("holds none of the grid's 3 points"),
        "{stderr}"
    );
    assert_eq!(csv_rows(&dir.path().join("part.csv")).len(), 2); // the metadata and header lines only
}

#[test]
fn merge_refuses_overlapping_missing_and_foreign_parts() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for i in 0..3 {
        let (part, shard) = (format!("p{i}.csv"), format!("{i}/3"));
        ok_in(
            d,
            &[&SMALL[..], &["--shard", &shard, "--out", &part]].concat(),
        );
    }
    ok_in(
        d,
        &[&SMALL[..], &["--shard", "0/2", "--out", "q0.csv"]].concat(),
    );
    ok_in(
        d,
        &[
            "sweep",
            "--grid",
            "omega=20:50:3",
            "--t-end",
            "0.5",
            "--shard",
            "0/1",
            "--out",
            "other.csv",
        ],
    );
    ok_in(d, &[&SMALL[..], &["--out", "plain.csv"]].concat());
    let cases: [(&[&str], &str); 5] = [
        (&["p0.csv", "p1.csv"], "missing shard: 2/3"),
        (
            &["p0.csv", "p1.csv", "p2.csv", "q0.csv"],
            "both hold point 0",
        ),
        (
            &["p0.csv", "p1.csv", "p1.csv", "p2.csv"],
            "the parts overlap",
        ),
        (&["p0.csv", "other.csv"], "is from a different sweep"),
        (&["plain.csv"], "not a sweep part"),
    ];
    for (parts, needle) in cases {
        let out = vibrobot()
            .current_dir(d)
            .arg("merge")
            .args(parts)
            .args(["--out", "m.csv"])
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{parts:?}: {stderr}");
        assert!(stderr.contains(needle), "{parts:?}: {stderr}");
        assert!(!d.join("m.csv").exists());
    }
}

/// A sweep long enough to be caught running: 1500 points of 1 s (about 0.3 ms each).
fn long_sweep(out: &str) -> Vec<String> {
    [
        "sweep",
        "--grid",
        "omega=20:60:50",
        "--grid",
        "F=50:300:30",
        "--t-end",
        "1",
        "--out",
        out,
    ]
    .map(String::from)
    .to_vec()
}

/// Start a sweep, wait until its journal holds at least `rows` rows, return the child.
fn start_and_wait_for_rows(
    dir: &std::path::Path,
    args: &[String],
    journal: &str,
    rows: usize,
) -> std::process::Child {
    let bin = assert_cmd::cargo::cargo_bin("vibrobot");
    let mut child = std::process::Command::new(bin)
        .current_dir(dir)
        .args(args)
        .args(["--threads", "1"])
        .stderr(std::process::Stdio::piped()) // a few lines: never fills the pipe
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    loop {
        let n = std::fs::read_to_string(dir.join(journal))
            .map(|t| t.lines().count().saturating_sub(2))
            .unwrap_or(0);
        if n >= rows {
            return child;
        }
        assert!(
            child.try_wait().unwrap().is_none(),
            "finished before {rows} rows were seen"
        );
        assert!(start.elapsed().as_secs() < 60, "no journal rows after 60 s");
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
}

fn journal_rows(path: &std::path::Path) -> usize {
    std::fs::read_to_string(path).unwrap().lines().count() - 2
}

#[test]
fn a_killed_sweep_resumes_to_the_uninterrupted_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut child = start_and_wait_for_rows(d, &long_sweep("map.csv"), "map.csv.journal", 20);
    child.kill().unwrap(); // SIGKILL: no chance to clean up
    child.wait().unwrap();
    assert!(!d.join("map.csv").exists());
    let kept = journal_rows(&d.join("map.csv.journal"));
    assert!((20..1500).contains(&kept), "{kept} rows kept");

    // Without --resume the journal is protected.
    let out = vibrobot()
        .current_dir(d)
        .args(long_sweep("map.csv"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--resume"));

    let out = vibrobot()
        .current_dir(d)
        .args(long_sweep("map.csv"))
        .args(["--resume", "--threads", "2"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains(&format!("resuming: {kept} of 1500 points")),
        "{stderr}"
    );
    assert!(!d.join("map.csv.journal").exists());

    ok_in(
        d,
        &long_sweep("fresh.csv")
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>(),
    );
    assert_eq!(
        std::fs::read(d.join("map.csv")).unwrap(),
        std::fs::read(d.join("fresh.csv")).unwrap()
    );
}

/// Sends SIGINT (Ctrl-C) to `child`.
#[cfg(unix)]
fn interrupt(child: &std::process::Child) {
    let status = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
}

#[cfg(unix)]
#[test]
fn ctrl_c_stops_cleanly_and_resumes() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let args = long_sweep("map.parquet");
    let child = start_and_wait_for_rows(d, &args, "map.parquet.journal", 20);
    // Twice at once, as GNU timeout delivers it (to the command, then to its process group):
    // one request, so the sweep still stops cleanly and says how to resume.
    for _ in 0..2 {
        interrupt(&child);
    }
    let out = child.wait_with_output().unwrap();
    // 130 = 128 + SIGINT: stopped on request, finished points kept.
    assert_eq!(out.status.code(), Some(130));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("interrupted") && stderr.contains("--resume"),
        "{stderr}"
    );
    let kept = journal_rows(&d.join("map.parquet.journal"));
    assert!((20..1500).contains(&kept), "{kept} rows kept");
    let resumed: Vec<&str> = args
        .iter()
        .map(String::as_str)
        .chain(["--resume"])
        .collect();
    ok_in(d, &resumed);
    ok_in(
        d,
        &long_sweep("fresh.parquet")
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>(),
    );
    assert_eq!(
        std::fs::read(d.join("map.parquet")).unwrap(),
        std::fs::read(d.join("fresh.parquet")).unwrap()
    );
}

#[test]
fn a_failed_point_is_a_row_not_the_end_of_the_sweep() {
    let dir = tempfile::tempdir().unwrap();
    // At omega = 30 a period is 0.209 s: 0.2 s holds no whole period for --steady-periods 1,
    // 0.5 s and 0.8 s do.
    ok_in(
        dir.path(),
        &[
            "sweep",
            "--grid",
            "t_end=0.2:0.8:3",
            "--steady-periods",
            "1",
            "--out",
            "t.csv",
        ],
    );
    let text = std::fs::read_to_string(dir.path().join("t.csv")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines[0].starts_with("grid_t_end,t_end,"), "{}", lines[0]);
    assert!(
        lines[1].starts_with("0.2,,,") && lines[1].contains("steady-periods"),
        "{}",
        lines[1]
    );
    assert!(
        lines[2].starts_with("0.5,0.5,") && lines[2].ends_with(",ok"),
        "{}",
        lines[2]
    );
    assert!(lines[3].ends_with(",ok"));
    // A sweep whose every point fails writes its rows and exits 1, saying why.
    let out = vibrobot()
        .current_dir(dir.path())
        .args([
            "sweep",
            "--grid",
            "t_end=0.1:0.2:2",
            "--steady-periods",
            "1",
        ])
        .args(["--out", "all.csv"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("every point failed") && stderr.contains("steady-periods"));
    assert_eq!(csv_rows(&dir.path().join("all.csv")).len(), 3); // header and two rows
}

#[test]
fn sweeps_plot_lines_for_one_key_and_heat_maps_for_two() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok_in(
        d,
        &[&SMALL[..], &["--out", "s.csv", "--plot", "map.png"]].concat(),
    );
    ok_in(
        d,
        &[
            "sweep",
            "--grid",
            "F=50:300:6",
            "--t-end",
            "0.5",
            "--out",
            "l.csv",
            "--plot",
            "line.svg",
            "--plot-field",
            "impacts",
        ],
    );
    assert!(std::fs::metadata(d.join("map.png")).unwrap().len() > 10_000);
    let svg = std::fs::read_to_string(d.join("line.svg")).unwrap();
    assert!(svg.contains("excitation amplitude F, N") && svg.contains("impacts"));
}

/// Each bad sweep: exit code 2 and a message naming the flag, before anything is computed.
#[test]
fn bad_sweeps_exit_2_and_name_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&[&str], &str); 16] = [
        (&["--grid", "mass=1:2:3"], "unknown parameter `mass`"),
        (&["--grid", "omega=10:60:0"], "COUNT `0`"),
        (
            &["--grid", "omega=10:sixty:5"],
            "STOP `sixty` is not a number",
        ),
        (&["--grid", "omega=nan:60:5"], "START = NaN"),
        (&["--grid", "omega=10:60"], "KEY=START:STOP:COUNT"),
        (&["--grid", "omega=0:60:5"], "`omega` = 0"),
        (
            &["--grid", "omega=10:60:5000", "--grid", "F=1:300:2001"],
            "--force",
        ),
        (
            &["--grid", "omega=10:60:5", "--shard", "3/3"],
            "must be below N = 3",
        ),
        (
            &["--grid", "omega=10:60:5", "--shard", "1-3"],
            "`--shard 1-3`",
        ),
        (
            &["--grid", "omega=10:60:5", "--set", "omega=3"],
            "`omega` is varied by `--grid`",
        ),
        (&["--grid", "omega=10:60:5", "--threads", "0"], "--threads"),
        // Each worker is an operating-system thread: a runaway count is refused, not started.
        (
            &["--grid", "omega=10:60:5", "--threads", "100000"],
            "1 to 1024",
        ),
        (&["--grid", "omega=10:60:5", "--threads", "-2"], "--threads"),
        (
            &["--grid", "omega=10:60:5", "--steady-periods", "0"],
            "--steady-periods 0",
        ),
        (
            &[
                "--grid",
                "omega=10:60:5",
                "--grid",
                "F=1:2:2",
                "--grid",
                "f1=0.1:0.2:2",
                "--plot",
                "p.png",
            ],
            "--plot",
        ),
        (
            &[
                "--grid",
                "omega=10:60:5",
                "--plot",
                "p.png",
                "--plot-field",
                "speed",
            ],
            "--plot-field speed",
        ),
    ];
    for (args, needle) in cases {
        let out = vibrobot()
            .current_dir(dir.path())
            .arg("sweep")
            .args(args)
            .args(["--out", "s.csv"])
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
        assert!(!dir.path().join("s.csv.journal").exists(), "{args:?}");
    }
    let out = vibrobot()
        .args(["sweep", "--grid", "omega=10:60:5", "--out", "s.txt"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("`--out s.txt`"));
}

// ---------------------------------------------------------------- reproducing the paper

/// A reproduce table as header → cell maps.
fn table(path: &std::path::Path) -> Vec<std::collections::HashMap<String, String>> {
    let rows = csv_rows(path);
    rows[1..]
        .iter()
        .map(|r| rows[0].iter().cloned().zip(r.iter().cloned()).collect())
        .collect()
}

fn number(row: &std::collections::HashMap<String, String>, key: &str) -> f64 {
    row[key]
        .parse()
        .unwrap_or_else(|_| panic!("{key} = {:?}", row[key]))
}

#[test]
fn reproduce_writes_every_table_and_plot_from_the_simulator() {
    let dir = tempfile::tempdir().unwrap();
    ok_in(dir.path(), &["reproduce", "--out", "rep"]);
    let rep = dir.path().join("rep");
    let report = std::fs::read_to_string(rep.join("REPORT.md")).unwrap();
    for heading in [
        "## Base case",
        "## Table 1",
        "## Table 2",
        "## SolidWorks case",
        "## Fig. 8",
        "## Where ours",
    ] {
        assert!(report.contains(heading), "{heading}");
    }
    // Every image the report shows exists.
    let images: Vec<&str> = report
        .split("](")
        .skip(1)
        .filter_map(|s| s.split(')').next())
        .filter(|s| s.ends_with(".png"))
        .collect();
    // Figs. 4–5 and 10 (three each), Fig. 10 of the rigid bodies (two), Fig. 8a and 8b (two
    // each).
    assert_eq!(images.len(), 12, "{images:?}");
    for img in images {
        assert!(
            std::fs::metadata(rep.join(img)).unwrap().len() > 10_000,
            "{img}"
        );
    }

    // Table 1 (paper: F = 100 N, ω = 10 … 60 rad/s) at ω = 40: each measure is `simulate`.
    let t1 = table(&rep.join("table1.csv"));
    assert_eq!(t1.len(), 6);
    let row = &t1[3];
    assert_eq!(
        (
            number(row, "omega"),
            number(row, "F"),
            number(row, "paper_speed")
        ),
        (40.0, 100.0, 0.06)
    );
    let run =
        |extra: &[&str]| json(&[&["simulate", "--set", "omega=40", "--json"], extra].concat());
    let five = run(&[]);
    assert_eq!(
        number(row, "mean_speed_5s"),
        five["mean_speed"].as_f64().unwrap()
    );
    assert_eq!(
        number(row, "steady_speed"),
        five["steady_speed"].as_f64().unwrap()
    );
    assert_eq!(
        number(row, "min_rel_disp"),
        five["min_rel_disp"].as_f64().unwrap()
    );
    assert_eq!(number(row, "impacts"), five["impacts"].as_f64().unwrap());
    let first = run(&["--t-end", "1"]);
    assert_eq!(
        number(row, "mean_speed_1s"),
        first["mean_speed"].as_f64().unwrap()
    );
    let damped = run(&["--set", "mu=1", "--set", "mu1=1"]);
    assert_eq!(
        number(row, "mean_speed_damped"),
        damped["mean_speed"].as_f64().unwrap()
    );
    let stiff = run(&["--set", "c=10000", "--set", "c1=300000"]);
    assert_eq!(
        number(row, "mean_speed_stiff_ncm"),
        stiff["mean_speed"].as_f64().unwrap()
    );

    // The base case is the model notes' reference run: x2(5 s) = −0.0320523 m.
    let base = table(&rep.join("base_case.csv"));
    assert!((number(&base[0], "mean_speed_5s") * 5.0 + 0.0320523).abs() < 1e-6);
    // Table 2 (ω = 50 rad/s, F = 50 … 300 N) and the SolidWorks case (F = 300 N, f2 = 0).
    let t2 = table(&rep.join("table2.csv"));
    assert_eq!(
        t2.iter().map(|r| number(r, "F")).collect::<Vec<_>>(),
        [50.0, 100.0, 150.0, 200.0, 250.0, 300.0]
    );
    let sw = &table(&rep.join("solidworks.csv"))[0];
    let v = json(&[
        "simulate", "--set", "F=300", "--set", "omega=50", "--set", "f2=0", "--json",
    ]);
    assert_eq!(
        number(sw, "mean_speed_5s"),
        v["mean_speed"].as_f64().unwrap()
    );
    assert_eq!(number(sw, "paper_speed"), 0.18);
    // The fine Fig. 8 curves: 201 points each, the table points on them.
    for name in ["fig8a_omega.csv", "fig8b_force.csv"] {
        let t = table(&rep.join(name));
        assert_eq!(t.len(), 201, "{name}");
        assert_eq!(
            t.iter().filter(|r| !r["paper_speed"].is_empty()).count(),
            6,
            "{name}"
        );
        assert!(t.iter().all(|r| r["status"] == "ok"), "{name}");
    }
    assert_eq!(
        number(&table(&rep.join("fig8a_omega.csv"))[120], "mean_speed_5s"),
        number(row, "mean_speed_5s")
    );
}

// ---------------------------------------------------------------- optimize

/// Runs `vibrobot` and returns (exit code, stdout, stderr).
fn outcome(args: &[&str]) -> (Option<i32>, String, String) {
    let out = vibrobot().args(args).output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Maximise the steady speed over (F, ω) of 2 s runs under a stroke limit, a force limit and at
/// least one impact, with 80 simulations.
const OPTIMIZE: &[&str] = &[
    "optimize",
    "--t-end",
    "2",
    "--vary",
    "F=0:300",
    "--vary",
    "omega=5:120",
    "--constraint",
    "max_rel_disp<=0.1",
    "--constraint",
    "F<=150",
    "--constraint",
    "impacts>=1",
    "--budget",
    "80",
    "--json",
];

#[test]
fn optimize_reports_a_best_point_that_reproduces_and_satisfies_the_constraints() {
    let v = json(OPTIMIZE);
    let best = &v["best"];
    let (f, omega) = (best["F"].as_f64().unwrap(), best["omega"].as_f64().unwrap());
    assert!(
        (0.0..=150.0).contains(&f) && (5.0..=120.0).contains(&omega),
        "{v}"
    );
    assert_eq!(v["feasible"], true);
    let sims = v["simulations"].as_u64().unwrap();
    assert!(sims > 0 && sims <= 80, "{sims}");
    // `measurements` holds every field of `simulate --json` at the best point, and the
    // objective is its steady speed.
    let m = &v["measurements"];
    let plain = json(&[
        "simulate",
        "--t-end",
        "2",
        "--set",
        &format!("F={f}"),
        "--set",
        &format!("omega={omega}"),
        "--json",
    ]);
    assert_eq!(m, &plain, "re-simulating the best point gives the same run");
    assert_eq!(v["objective"], plain["steady_speed"]);
    assert!(plain["max_rel_disp"].as_f64().unwrap() <= 0.1);
    assert!(plain["impacts"].as_u64().unwrap() >= 1);
    for c in v["constraints"].as_array().unwrap() {
        assert_eq!(c["satisfied"], true, "{c}");
    }
    // Deterministic for a given seed (the default, 1), whatever the thread count.
    let again = vibrobot()
        .args(OPTIMIZE)
        .env("RAYON_NUM_THREADS", "1")
        .output()
        .unwrap();
    let again: serde_json::Value = serde_json::from_slice(&again.stdout).unwrap();
    assert_eq!(again, v);
}

#[test]
fn optimize_writes_its_history_and_convergence_plot() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let mut args: Vec<&str> = OPTIMIZE.to_vec();
    args.pop(); // no --json: the human report
    args.extend(["--out", d]);
    let (code, stdout, stderr) = outcome(&args);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(
        stdout.contains("best point") && stdout.contains("simulations"),
        "{stdout}"
    );
    let csv = std::fs::read_to_string(dir.path().join("history.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "simulation,stage,F,omega,steady_speed,violation,feasible,best_steady_speed"
    );
    let rows = lines.count();
    assert!(rows > 0 && rows <= 80, "{rows}");
    for f in ["convergence.png", "convergence.svg"] {
        assert!(dir.path().join(f).metadata().unwrap().len() > 1000, "{f}");
    }
}

#[test]
fn an_infeasible_optimization_says_so_with_the_least_violating_point() {
    // F >= 400 N cannot hold for F in [0, 300] N: the least violation is at F = 300 N.
    let (code, stdout, stderr) = outcome(&[
        "optimize",
        "--t-end",
        "1",
        "--vary",
        "F=0:300",
        "--constraint",
        "F>=400",
        "--budget",
        "20",
        "--json",
    ]);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(
        stderr.contains("least-violating") && stderr.contains("F = 300"),
        "{stderr}"
    );
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["feasible"], false);
    assert_eq!(v["best"]["F"], 300.0);
}

#[test]
fn an_optimization_whose_every_run_fails_says_why_not_infeasible() {
    // Forces of 1e300 N and more overflow the state within the first step: the error is the
    // simulations', not the (absent) constraints'.
    let (code, stdout, stderr) = outcome(&[
        "optimize",
        "--vary",
        "F=1e300:1e308",
        "--budget",
        "20",
        "--t-end",
        "0.5",
    ]);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(
        stderr.contains("every one of the") && stderr.contains("non-finite"),
        "{stderr}"
    );
    assert!(!stdout.contains("NaN"), "{stdout}");
}

#[test]
fn an_objective_undefined_at_every_point_is_an_error_not_an_optimum() {
    // Without a drive (F = 0) the drive does no work: the efficiency distance/drive_work is
    // 0/0 everywhere and the cost of transport infinite. Neither is printed as an optimum.
    for (objective, value) in [("efficiency", "NaN"), ("cost_of_transport", "inf")] {
        for json in [false, true] {
            let mut args = vec![
                "optimize",
                "--vary",
                "omega=1:120",
                "--set",
                "F=0",
                "--objective",
                objective,
                "--budget",
                "20",
                "--t-end",
                "0.5",
            ];
            if json {
                args.push("--json");
            }
            let (code, stdout, stderr) = outcome(&args);
            assert_eq!(code, Some(1), "{stderr}");
            assert!(
                stderr.contains(&format!(
                    "`{objective}` is {value} at every simulated point"
                )),
                "{stderr}"
            );
            assert!(stdout.is_empty(), "{stdout}");
        }
    }
}

#[test]
fn optimize_bad_input_exits_2_and_names_the_part() {
    let base = ["optimize", "--t-end", "1", "--budget", "20"];
    for (extra, needle) in [
        (vec!["--vary", "F=300:0"], "inverted"),
        (vec!["--vary", "F=50:50"], "empty"),
        (vec!["--vary", "omega=0:50"], "`omega`"),
        (vec!["--vary", "mass=1:2"], "`mass`"),
        (vec!["--vary", "F=1"], "KEY=LO:HI"),
        (vec!["--vary", "F=1:2", "--vary", "F=3:4"], "varied twice"),
        (vec!["--vary", "F=1:2", "--objective", "fast"], "`fast`"),
        (
            vec!["--vary", "F=1:2", "--constraint", "speed<=1"],
            "`speed`",
        ),
        (vec!["--vary", "F=1:2", "--constraint", "F<1"], "KEY<=VALUE"),
        (vec!["--vary", "F=1:2", "--constraint", "F<=x"], "bound `x`"),
        (vec!["--vary", "F=1:2", "--budget", "3"], "budget"),
        (
            vec!["--vary", "omega=1:50", "--steady-periods", "3"],
            "steady-periods",
        ),
        (vec!["--vary", "F=1:2", "--set", "m=0"], "`m`"),
        (
            vec!["--vary", "F=1:2", "--set", "F=5"],
            "`F` is varied by `--vary`",
        ),
        (vec!["--vary", "F=1:2", "--budget", "-5"], "--budget"),
        (vec![], "--vary"),
    ] {
        let mut args: Vec<&str> = base.to_vec();
        args.extend(&extra);
        let (code, _, stderr) = outcome(&args);
        assert_eq!(code, Some(2), "{extra:?}: {stderr}");
        assert!(stderr.contains(needle), "{extra:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{extra:?}: {stderr}");
    }
}

// ---------------------------------------------------------------- control

#[test]
fn control_reaches_three_targets_within_5_percent_and_refuses_one_out_of_reach() {
    // 2 s runs over F in [0, 300] N and omega in [10, 60] rad/s, 21 x 21: the map reaches from
    // -0.551 to +0.957 m/s (the core's control test measures the same map).
    let cache = tempfile::tempdir().unwrap();
    let dir = cache.path().to_str().unwrap();
    let args = |target: &str, prefer: &str| -> Vec<String> {
        [
            "control",
            "--t-end",
            "2",
            "--points",
            "21",
            "--target-speed",
            target,
            "--prefer",
            prefer,
            "--cache-dir",
            dir,
            "--json",
        ]
        .map(String::from)
        .to_vec()
    };
    let run = |a: Vec<String>| {
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        json(&a)
    };
    let mut first = true;
    for (target, prefer) in [
        (-0.25, "min-force"),
        (0.05, "min-force"),
        (0.5, "min-power"),
    ] {
        let v = run(args(&target.to_string(), prefer));
        let achieved = v["achieved_speed"].as_f64().unwrap();
        assert!((achieved - target).abs() <= 0.05 * target.abs(), "{v}");
        assert!(v["predicted_speed"].as_f64().is_some(), "{v}");
        // The map is computed once, then read from the cache.
        assert_eq!(v["map"]["cached"], !first, "{v}");
        first = false;
        let reachable = v["map"]["reachable"].as_array().unwrap();
        assert!((reachable[0].as_f64().unwrap() + 0.551).abs() < 1e-3, "{v}");
        // The achieved speed is that of a plain run at the chosen drive.
        let plain = json(&[
            "simulate",
            "--t-end",
            "2",
            "--set",
            &format!("F={}", v["F"]),
            "--set",
            &format!("omega={}", v["omega"]),
            "--json",
        ]);
        assert_eq!(plain["steady_speed"], v["achieved_speed"]);
    }
    // A damaged cache (a finite speed with a NaN power) is not trusted: computed again.
    let file = std::fs::read_dir(cache.path())
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|x| x == "csv"))
        .unwrap();
    let text = std::fs::read_to_string(&file).unwrap();
    let (head, last) = text.trim_end().rsplit_once('\n').unwrap();
    let (row, _) = last.rsplit_once(',').unwrap();
    std::fs::write(&file, format!("{head}\n{row},nan\n")).unwrap();
    let a = args("0.05", "min-force");
    let a: Vec<&str> = a.iter().map(String::as_str).collect();
    let (code, stdout, stderr) = outcome(&a);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(stderr.contains("damaged"), "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["map"]["cached"], false, "{v}");
    let a = args("1.5", "min-force");
    let a: Vec<&str> = a.iter().map(String::as_str).collect();
    let (code, _, stderr) = outcome(&a);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(
        stderr.contains("out of reach") && stderr.contains("-0.5508 to 0.9565 m/s"),
        "{stderr}"
    );
}

#[test]
fn control_bad_input_exits_2() {
    for (extra, needle) in [
        (vec!["--vary", "m=1:2"], "`m`"),
        (vec!["--vary", "F=10:5"], "inverted"),
        (vec!["--vary", "omega=-1:5"], "`omega`"),
        (vec!["--points", "1"], "points"),
        (vec!["--tolerance", "0"], "tolerance"),
        (vec!["--tolerance", "-1"], "tolerance"),
        (vec!["--vary", "F=1:2", "--vary", "F=3:4"], "varied twice"),
        // 1 s at the lowest frequency, 10 rad/s, holds one whole period.
        (vec!["--steady-periods", "4"], "lowest frequency"),
        // Control chooses the drive: a fixed F or omega would be silently ignored.
        (vec!["--set", "F=50"], "`F` is varied by control"),
        (vec!["--set", "omega=50"], "`omega` is varied by control"),
    ] {
        let mut args = vec!["control", "--t-end", "1", "--target-speed", "0.01"];
        args.extend(&extra);
        let (code, _, stderr) = outcome(&args);
        assert_eq!(code, Some(2), "{extra:?}: {stderr}");
        assert!(stderr.contains(needle), "{extra:?}: {stderr}");
    }
}

// ---------------------------------------------------------------- schedule

#[test]
fn a_constant_schedule_equals_the_plain_simulation_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("constant.toml");
    // Restates the default drive (F = 100 N, omega = 30 rad/s) in two stages.
    std::fs::write(
        &f,
        "[[stage]]\nuntil = 2\nF = 100\nomega = 30\n\n[[stage]]\nuntil = 5\nomega = 30\n",
    )
    .unwrap();
    let scheduled = json(&["simulate", "--schedule", f.to_str().unwrap(), "--json"]);
    let plain = json(&["simulate", "--json"]);
    assert_eq!(scheduled, plain);
}

#[test]
fn a_schedule_that_steps_omega_up_then_down_shows_in_the_trajectory() {
    // mu = 3 N*s/m, F = 100 N; omega 30 -> 50 -> 30 rad/s at 3 s and 6 s. The core's schedule
    // test measures the mean speeds of the three stages: -0.118, -0.013, -0.107 m/s.
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("steps.toml");
    std::fs::write(
        &f,
        "[[stage]]\nuntil = 3\nomega = 30\n[[stage]]\nuntil = 6\nomega = 50\n[[stage]]\nuntil = 9\nomega = 30\n",
    )
    .unwrap();
    let out = dir.path().join("out");
    let (code, _, stderr) = outcome(&[
        "simulate",
        "--set",
        "mu=3",
        "--t-end",
        "9",
        "--schedule",
        f.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            vec![
                c[0].parse().unwrap(),
                c[3].parse().unwrap(),
                c[7].parse().unwrap(),
            ]
        })
        .collect();
    // x2 at the two changes: the event rows at 3 s and 6 s.
    let at = |t: f64| rows.iter().find(|r| r[0] == t && r[2] == 1.0).unwrap()[1];
    let end = rows.last().unwrap();
    assert_eq!(end[0], 9.0);
    let v = [
        at(3.0) / 3.0,
        (at(6.0) - at(3.0)) / 3.0,
        (end[1] - at(6.0)) / 3.0,
    ];
    assert!(v[1] - v[0] > 0.08 && v[1] - v[2] > 0.08, "{v:?}");
    assert!((v[2] - v[0]).abs() < 0.02, "{v:?}");
    for f in ["schedule.png", "schedule.svg", "platform_speed.png"] {
        assert!(out.join(f).metadata().unwrap().len() > 1000, "{f}");
    }
}

#[test]
fn a_bad_schedule_exits_2_and_names_the_stage() {
    let dir = tempfile::tempdir().unwrap();
    for (text, needle) in [
        ("[[stage]]\nuntil = 1\nfreq = 3\n", "unknown key `freq`"),
        ("[[stage]]\nuntil = 2\n[[stage]]\nuntil = 1\n", "stage 2"),
        ("[[stage]]\nuntil = 1\nF = -5\n", "`F`"),
        ("[[stage]]\nomega = 3\n", "`until`"),
    ] {
        let f = dir.path().join("bad.toml");
        std::fs::write(&f, text).unwrap();
        let (code, _, stderr) = outcome(&["simulate", "--schedule", f.to_str().unwrap()]);
        assert_eq!(code, Some(2), "{text}: {stderr}");
        assert!(stderr.contains(needle), "{text}: {stderr}");
    }
    let (code, _, stderr) = outcome(&["simulate", "--schedule", "/nonexistent/s.toml"]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stderr.contains("cannot read schedule"), "{stderr}");
}

#[test]
fn an_error_message_names_its_cause_once() {
    // The library errors carry their source in their own text; the CLI must not repeat it.
    let out = vibrobot()
        .args(["simulate", "--set", "m=0"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(stderr.matches("is not allowed").count(), 1, "{stderr}");
    let out = vibrobot()
        .args(["sweep", "--grid", "m=0:1:3", "--out", "x.csv"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.matches("is not allowed").count(), 1, "{stderr}");
}

#[test]
fn counts_are_read_as_the_help_writes_them() {
    // `--max-steps` shows its default as 1e8: the same spelling is accepted, and gives the
    // same run as the digits.
    let digits = json(&[
        "simulate",
        "--t-end",
        "0.5",
        "--max-steps",
        "100000000",
        "--json",
    ]);
    let short = json(&["simulate", "--t-end", "0.5", "--max-steps", "1e8", "--json"]);
    assert_eq!(digits, short);
    let (code, _, stderr) = outcome(&["simulate", "--steady-periods", "2.5"]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stderr.contains("a whole number >= 0"), "{stderr}");
}

#[test]
fn an_out_folder_that_is_a_file_is_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("taken");
    std::fs::write(&file, "").unwrap();
    let file = file.to_str().unwrap();
    for args in [
        vec!["simulate", "--out", file],
        vec![
            "optimize", "--vary", "F=50:300", "--budget", "20", "--out", file,
        ],
        vec![
            "control",
            "--target-speed",
            "0.02",
            "--points",
            "5",
            "--out",
            file,
        ],
        vec!["reproduce", "--out", file],
    ] {
        // Exit 2 (input), not 1 (a failure to write after the runs).
        let (code, _, stderr) = outcome(&args);
        assert_eq!(code, Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains("a file of that name exists"), "{stderr}");
    }
}

#[cfg(unix)]
#[test]
fn ctrl_c_ends_a_search_with_its_best_point_so_far() {
    // 100,000 simulations of 5 s take about a minute on two cores; Ctrl-C after 1.5 s ends
    // the search inside its starting design, reports the best point so far and writes the
    // history of the simulations made.
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("search");
    let child = std::process::Command::new(assert_cmd::cargo::cargo_bin("vibrobot"))
        .args(["optimize", "--vary", "F=50:300", "--vary", "omega=10:60"])
        .args(["--budget", "1e5", "--json", "--out"])
        .arg(&out_dir)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    interrupt(&child);
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("interrupted after"), "{stderr}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let made = v["simulations"].as_u64().unwrap();
    assert!((1..100_000).contains(&made), "{made}");
    let history = std::fs::read_to_string(out_dir.join("history.csv")).unwrap();
    assert_eq!(history.lines().count() as u64, made + 1);
}

#[test]
fn springs_too_stiff_for_the_clock_are_refused_before_a_search_or_a_map() {
    for args in [
        vec![
            "optimize", "--vary", "F=50:300", "--set", "c1=1e30", "--budget", "20",
        ],
        vec!["optimize", "--vary", "c1=1e3:1e30", "--budget", "20"],
        vec![
            "control",
            "--target-speed",
            "0.02",
            "--set",
            "c1=1e30",
            "--points",
            "5",
        ],
    ] {
        let (code, _, stderr) = outcome(&args);
        assert_eq!(code, Some(2), "{args:?}: {stderr}");
        assert!(
            stderr.contains("`c1` = 1e30") && stderr.contains("at most 3.031e21 N/m"),
            "{stderr}"
        );
    }
}

// ---------------------------------------------------------------- robots by name

#[test]
fn models_lists_the_robots_and_params_their_keys() {
    let v = json(&["models", "--json"]);
    let names: Vec<&str> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["name"].as_str().unwrap())
        .collect();
    // The library's robots, the default first (a robot added later joins the list).
    assert_eq!(names[..2], ["paper", "two-sided"]);
    assert!(v[1]["summary"]
        .as_str()
        .unwrap()
        .contains("behind the body"));
    vibrobot()
        .args(["models"])
        .assert()
        .success()
        .stdout(predicate::str::contains("two-sided"));
    // The rear stop's four keys, and none of them for the paper's robot.
    let listing = |args: &[&str]| {
        let out = vibrobot().args(args).output().unwrap();
        assert!(out.status.success());
        String::from_utf8(out.stdout).unwrap()
    };
    let two_sided = listing(&["params", "--model", "two-sided"]);
    let paper = listing(&["params"]);
    for key in ["delta2", "ratio2", "c2", "mu2"] {
        assert!(
            two_sided.lines().any(|l| l.starts_with(&format!("{key} "))),
            "{key}"
        );
        assert!(
            !paper.lines().any(|l| l.starts_with(&format!("{key} "))),
            "{key}"
        );
    }
    assert_eq!(paper, listing(&["params", "--model", "paper"]));
}

#[test]
fn every_robot_listed_runs_its_defaults_with_a_finite_closed_result() {
    // `vibrobot models --json` lists every robot; each one's defaults simulate to finite
    // measurements whose energy balance closes (residual ≤ 1e-6 of the drive's work).
    let v = json(&["models", "--json"]);
    let robots = v.as_array().unwrap();
    assert!(robots.len() >= 4, "{v}");
    for robot in robots {
        let name = robot["name"].as_str().unwrap();
        let s = json(&["simulate", "--model", name, "--json"]);
        for (field, value) in s.as_object().unwrap() {
            if let Some(x) = value.as_f64() {
                assert!(x.is_finite(), "{name}: {field} = {x}");
            }
        }
        let residual = s["energy_residual"].as_f64().unwrap();
        assert!(residual.abs() <= 1e-6, "{name}: residual {residual}");
        assert!(s["drive_work"].as_f64().unwrap() > 0.0, "{name}");
    }
}

#[test]
fn a_key_or_a_model_that_does_not_exist_exits_2_naming_it() {
    for (args, needles) in [
        (
            &["simulate", "--set", "c2=10"][..],
            &["`c2`", "`paper`"][..],
        ),
        (
            &["simulate", "--model", "three-sided"],
            &["three-sided", "two-sided"],
        ),
        (
            &["sweep", "--grid", "c2=0:10:3", "--out", "x.csv"],
            &["`c2`", "`paper`"],
        ),
        (&["optimize", "--vary", "c2=0:10"], &["`c2`", "`paper`"]),
        (&["params", "--model", "nope"], &["nope", "paper"]),
        (&["reproduce", "--model", "nope", "--out", "r"], &["nope"]),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let err = refused_in(dir.path(), args);
        for n in needles {
            assert!(err.contains(n), "{args:?}: {err}");
        }
    }
}

#[test]
fn a_scenario_file_picks_the_model_and_the_flag_wins() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("s.toml");
    std::fs::write(&f, "model = \"two-sided\"\nt_end = 1.0\nc2 = 0\n").unwrap();
    let file = f.to_str().unwrap();
    // c2 = 0 with mu2 = 0: no rear stop, the paper's robot to the bit.
    let from_file = json(&["simulate", file, "--json"]);
    let paper = json(&["simulate", "--t-end", "1", "--json"]);
    assert_eq!(from_file, paper);
    let rear = json(&["simulate", file, "--set", "c2=3000", "--json"]);
    assert_ne!(rear["x2_end"], paper["x2_end"]);
    let out = vibrobot()
        .args(["simulate", file, "--model", "paper"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("`c2`"));
    std::fs::write(&f, "model = 2\n").unwrap();
    let out = vibrobot().args(["simulate", file]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("`model`"));
}

#[test]
fn two_sided_runs_through_simulate_sweep_merge_and_its_trajectory() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let t = ["--model", "two-sided", "--t-end", "1"];
    let v = json(&[&["simulate", "--json"][..], &t].concat());
    // Both stops hold the body: the stroke stays within ±0.15 m.
    assert!(v["min_rel_disp"].as_f64().unwrap() > -0.15, "{v}");
    assert!(v["min_rel_disp"].as_f64().unwrap() < -0.034, "{v}");
    // The adaptive path and time-stepping run on it too.
    let adaptive = json(
        &[
            &[
                "simulate", "--method", "adaptive", "--rtol", "1e-12", "--json",
            ][..],
            &t,
        ]
        .concat(),
    );
    let d_adaptive = v["x2_end"].as_f64().unwrap() - adaptive["x2_end"].as_f64().unwrap();
    assert!(d_adaptive.abs() < 1e-9, "{d_adaptive}");
    let stepped = json(
        &[
            &["simulate", "--method", "timestep", "--dt", "1e-6", "--json"][..],
            &t,
        ]
        .concat(),
    );
    assert_eq!(stepped["method"], "timestep");
    // The trajectory shows the rear stop engaged.
    ok_in(d, &[&["simulate", "--out", "run"][..], &t].concat());
    let text = std::fs::read_to_string(d.join("run/trajectory.csv")).unwrap();
    assert!(text
        .lines()
        .next()
        .unwrap()
        .starts_with("t,x1,v1,x2,v2,u,mode,event"));
    assert!(text.contains("/rear,"), "no row with the rear stop engaged");
    // A sweep point is exactly simulate's; shards merge into the single run's file.
    let grid = [
        "sweep",
        "--model",
        "two-sided",
        "--grid",
        "omega=20:50:3",
        "--grid",
        "c2=1000:4000:2",
        "--t-end",
        "0.5",
    ];
    ok_in(d, &[&grid[..], &["--out", "whole.csv"]].concat());
    let rows = csv_rows(&d.join("whole.csv"));
    assert_eq!(rows[0][..2], ["omega", "c2"]);
    let one = json(&[
        "simulate",
        "--model",
        "two-sided",
        "--set",
        "omega=35",
        "--set",
        "c2=4000",
        "--t-end",
        "0.5",
        "--json",
    ]);
    let row = &rows[1 + 3];
    assert_eq!((row[0].as_str(), row[1].as_str()), ("35.0", "4000.0"));
    assert_eq!(
        row[2 + 3].parse::<f64>().unwrap(),
        one["x2_end"].as_f64().unwrap()
    );
    for i in 0..2 {
        ok_in(
            d,
            &[
                &grid[..],
                &[
                    "--shard",
                    &format!("{i}/2"),
                    "--out",
                    &format!("p{i}.parquet"),
                ],
            ]
            .concat(),
        );
    }
    ok_in(
        d,
        &["merge", "p0.parquet", "p1.parquet", "--out", "merged.csv"],
    );
    assert_eq!(
        std::fs::read(d.join("merged.csv")).unwrap(),
        std::fs::read(d.join("whole.csv")).unwrap()
    );
    // A part of the paper's robot does not merge with these.
    ok_in(
        d,
        &[
            "sweep",
            "--grid",
            "omega=20:50:3",
            "--grid",
            "F=50:300:2",
            "--t-end",
            "0.5",
            "--shard",
            "1/2",
            "--out",
            "paper1.parquet",
        ],
    );
    let out = vibrobot()
        .current_dir(d)
        .args(["merge", "p0.parquet", "paper1.parquet", "--out", "m.csv"])
        .output()
        .unwrap();
    assert_ne!(out.status.code(), Some(0));
}

#[test]
fn two_sided_runs_through_optimize_control_schedule_and_reproduce() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // optimize: the best point re-simulates to its reported measurements.
    let v = json(&[
        "optimize",
        "--model",
        "two-sided",
        "--t-end",
        "1",
        "--vary",
        "F=50:300",
        "--vary",
        "c2=500:5000",
        "--budget",
        "40",
        "--json",
    ]);
    let (f, c2) = (
        v["best"]["F"].as_f64().unwrap(),
        v["best"]["c2"].as_f64().unwrap(),
    );
    let again = json(&[
        "simulate",
        "--model",
        "two-sided",
        "--t-end",
        "1",
        "--set",
        &format!("F={f}"),
        "--set",
        &format!("c2={c2}"),
        "--json",
    ]);
    assert_eq!(v["measurements"]["steady_speed"], again["steady_speed"]);
    // control: the drive found reaches a target inside the map's range within 5 %.
    let cache = d.join("cache");
    let c = json(&[
        "control",
        "--model",
        "two-sided",
        "--t-end",
        "2",
        "--points",
        "11",
        "--target-speed",
        "0.01",
        "--cache-dir",
        cache.to_str().unwrap(),
        "--json",
    ]);
    let achieved = c["achieved_speed"].as_f64().unwrap();
    assert!((achieved - 0.01).abs() <= 0.05 * 0.01, "{c}");
    // A schedule that never changes the drive is the plain run, bit for bit.
    let s = d.join("hold.toml");
    std::fs::write(&s, "[[stage]]\nuntil = 1.0\nF = 100\n").unwrap();
    let scheduled = json(&[
        "simulate",
        "--model",
        "two-sided",
        "--t-end",
        "1",
        "--schedule",
        s.to_str().unwrap(),
        "--json",
    ]);
    let plain = json(&["simulate", "--model", "two-sided", "--t-end", "1", "--json"]);
    assert_eq!(scheduled, plain);
    // reproduce: the paper's cases on the two-sided robot.
    ok_in(d, &["reproduce", "--model", "two-sided", "--out", "rep"]);
    assert!(d.join("rep/REPORT.md").exists() && d.join("rep/table1.csv").exists());
}

#[test]
fn a_scenario_or_schedule_that_is_not_a_small_regular_file_exits_2_at_once() {
    // `simulate --json /dev/zero` used to read until memory ran out.
    let dir = tempfile::tempdir().unwrap();
    let big = dir.path().join("big.toml");
    std::fs::write(&big, format!("omega = 30\n{}", "#".repeat(70_000))).unwrap();
    let big = big.to_str().unwrap();
    for (args, needle) in [
        (
            &["simulate", "--json", "/dev/zero"][..],
            "not a regular file",
        ),
        (&["simulate", "--json", big], "more than 65536 bytes"),
        (
            &["simulate", "--schedule", "/dev/zero"],
            "not a regular file",
        ),
        (
            &["sweep", "/dev/zero", "--grid", "F=1:2:2", "--out", "x.csv"],
            "not a regular file",
        ),
    ] {
        let err = refused_in(dir.path(), args);
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}

#[test]
fn a_sweep_output_that_cannot_be_written_was_found_only_after_the_work() {
    // `sweep --out dir.csv` with a folder `dir.csv` computed every point and then failed,
    // leaving its journal; now every output path is checked before the first run (exit 2).
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir(d.join("dir.csv")).unwrap();
    std::fs::write(d.join("afile.csv"), "").unwrap();
    for (extra, needle) in [
        (&["--out", "dir.csv"][..], "a folder of that name exists"),
        (
            &["--out", "afile.csv/x.csv"],
            "`afile.csv` is a file, not a folder",
        ),
        (
            &["--out", "ok.csv", "--plot", "afile.csv/p.png"],
            "`afile.csv` is a file",
        ),
    ] {
        let sweep = ["sweep", "--grid", "F=50:300:3", "--t-end", "0.2"];
        let err = refused_in(d, &[&sweep[..], extra].concat());
        assert!(err.contains(needle), "{extra:?}: {err}");
        assert!(!d.join("dir.csv.journal").exists() && !d.join("ok.csv.journal").exists());
    }
    // A plot's folder is made as the result's is.
    ok_in(
        d,
        &[
            "sweep",
            "--grid",
            "F=50:300:3",
            "--t-end",
            "0.2",
            "--out",
            "r/s.csv",
            "--plot",
            "p/s.png",
        ],
    );
    assert!(d.join("p/s.png").exists() && d.join("r/s.csv").exists());
    // A COUNT past what a sweep can number says so.
    let out = vibrobot()
        .args([
            "sweep",
            "--grid",
            "F=1:2:18446744073709551617",
            "--out",
            "x.csv",
        ])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("more than a sweep can number"));
}

#[test]
fn a_closed_pipe_ends_the_command_quietly_by_sigpipe() {
    // `vibrobot simulate | true`: the reader is gone before the summary is written (here
    // before the command starts, so that the test does not race it). A Unix tool is ended by
    // SIGPIPE there, without a word; before, the failed write panicked (exit 101 and a
    // backtrace on stderr).
    use std::os::unix::process::ExitStatusExt;
    use std::process::Stdio;
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let out = std::process::Command::new(assert_cmd::cargo::cargo_bin("vibrobot"))
        .args(["simulate", "--t-end", "2"])
        .stdout(writer)
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    assert_eq!(out.status.signal(), Some(13), "{:?}", out.status);
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn an_output_stream_that_cannot_be_written_exits_1_not_with_a_panic() {
    // `vibrobot simulate --json > /dev/full` (a full disk under a log): the failed print
    // panicked, exit 101 with a backtrace. It is an I/O failure: exit 1 and a message. The same
    // for stderr (`sweep … 2> /dev/full`, whose table is written before its last lines): exit 1
    // with the table in place.
    use std::process::Stdio;
    let full = || {
        std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap()
    };
    let bin = assert_cmd::cargo::cargo_bin("vibrobot");
    let out = std::process::Command::new(&bin)
        .args(["simulate", "--t-end", "1", "--json"])
        .stdout(full())
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("error: failed printing to stdout"),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    let dir = tempfile::tempdir().unwrap();
    let table = dir.path().join("s.csv");
    let out = std::process::Command::new(&bin)
        .args([
            "sweep",
            "--grid",
            "omega=10:60:3",
            "--t-end",
            "0.5",
            "--out",
        ])
        .arg(&table)
        .stderr(full())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(std::fs::read_to_string(&table).unwrap().lines().count(), 4);
}

#[test]
fn a_merge_refuses_a_fifo_part_and_an_output_that_is_one_of_its_parts() {
    // A FIFO among the parts blocked the merge for ever; `--out p0.csv` with p0.csv a part
    // wrote the merge over it ("wrote p0.csv", exit 0), and the part was lost. Both are
    // refused before anything is read or written, exit 2, and the part is untouched.
    let dir = tempfile::tempdir().unwrap();
    for k in 0..2 {
        let shard = format!("{k}/2");
        let out = format!("p{k}.csv");
        ok_in(
            dir.path(),
            &["sweep", "--grid", "omega=10:60:4", "--t-end", "0.5"][..]
                .iter()
                .copied()
                .chain(["--shard", &shard, "--out", &out])
                .collect::<Vec<_>>(),
        );
    }
    let part = std::fs::read(dir.path().join("p0.csv")).unwrap();
    let err = refused_in(
        dir.path(),
        &["merge", "p0.csv", "p1.csv", "--out", "p0.csv"],
    );
    assert!(err.contains("is the part `p0.csv`"), "{err}");
    assert_eq!(std::fs::read(dir.path().join("p0.csv")).unwrap(), part);
    let fifo = dir.path().join("ff.csv");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(made.success());
    let err = refused_in(dir.path(), &["merge", "p0.csv", "ff.csv", "--out", "m.csv"]);
    assert!(err.contains("`ff.csv` is not a regular file"), "{err}");
}

#[test]
fn a_target_out_of_reach_says_how_many_of_the_map_s_runs_failed_and_why() {
    // A fresh-user review: on `electromagnetic` 20 of a 5 × 5 map's runs end with the armature
    // striking its magnet, and the refusal said only that "the steady speed ranges from 0.0000
    // to 0.0000 m/s". It now says how many runs failed, and why the first did.
    let dir = tempfile::tempdir().unwrap();
    let out = vibrobot()
        .current_dir(dir.path())
        .args([
            "control",
            "--model",
            "electromagnetic",
            "--target-speed",
            "0.05",
        ])
        .args(["--points", "5", "--t-end", "1", "--cache-dir", "cache"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("is out of reach")
            && stderr.contains("20 of the map's 25 runs failed: the first, the armature struck"),
        "{stderr}"
    );
}
