//! `simulate --out` streams its trajectory to disk as the run goes and draws its plots from a
//! bounded digest: memory that does not grow with the run's length, and the rows up to a
//! failure kept.

#[allow(dead_code)] // the binary alone
mod common;

use common::memory::peak_kib;

#[test]
fn a_recording_was_held_in_memory() {
    // `simulate --t-end 20000 --out DIR` reached 1.11 GB resident (10.65 M rows); 1,000 s took
    // 126 MB against 4.5 MB without --out. Streamed, 100 s (95,000 rows, kept whole for the
    // plots) and 1,500 s (1.43 M rows, 143 MB of CSV, plotted from a digest) take the same
    // memory: the longer one at most 4 MiB more (measured: 21.6 and 19.6 MB, 100 and
    // 1,000 s, against 26.7 and 156.5 MB before).
    let dir = tempfile::tempdir().unwrap();
    let out = |name: &str| dir.path().join(name).display().to_string();
    let (short, _) = peak_kib(&["simulate", "--t-end", "100", "--out", &out("short")]);
    let (long, _) = peak_kib(&["simulate", "--t-end", "1500", "--out", &out("long")]);
    assert!(
        long <= short + 4096,
        "{long} KiB at 1,500 s against {short} KiB at 100 s"
    );
    // The file holds every row: 200 a period of 2π/30 s over 1,500 s, plus the events.
    let rows = std::fs::read_to_string(dir.path().join("long/trajectory.csv"))
        .unwrap()
        .lines()
        .count();
    assert!(rows > 1_432_000, "{rows}");
}

#[test]
fn a_run_that_ends_outside_its_model_wrote_no_files() {
    // The front rotor lifts its body off the ground at t = asin(9.81/20)/20 = 0.025632 s
    // (`rotors`, me1 = 0.5 kg, r1 = 0.1 m, ω = 20 rad/s; the core's test of the lift-off): the
    // run ends there with exit 1, and the trajectory up to the lift-off is on disk, every
    // 1/200 of a period (2π/20 s) from 0, the last row before 0.025632 s.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("lift");
    let run = common::vibrobot()
        .args([
            "simulate", "--model", "rotors", "--set", "me1=0.5", "--set", "r1=0.1",
        ])
        .args(["--set", "omega=20", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(
        stderr.contains("lifts off") && stderr.contains("(up to the failure)"),
        "{stderr}"
    );
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let last: f64 = csv
        .lines()
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    let spacing = std::f64::consts::TAU / 20.0 / 200.0;
    let lift_off = (9.81f64 / 20.0).asin() / 20.0;
    assert!(last < lift_off && last > lift_off - spacing, "{last}");
    for plot in [
        "displacements.png",
        "platform_position.svg",
        "platform_speed.png",
    ] {
        assert!(out.join(plot).is_file(), "{plot}");
    }
}
