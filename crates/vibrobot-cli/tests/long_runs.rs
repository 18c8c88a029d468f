//! Long runs of the base case (the paper's data, ω = 30 rad/s): up to a million excitation
//! periods, with and without a recording. What must hold: resident memory that does not grow
//! with the number of periods, and an energy balance whose drift stays at round-off.
//!
//! A recording's `trajectory.csv` is a link to `/dev/null` here (the writer follows it): a
//! million periods are 2·10⁸ rows, about 40 GB of text, which the test has no disk for; what is
//! measured is the process, not the file system. `tests/recording.rs` checks the rows on disk.

#[allow(dead_code)] // the binary alone
mod common;

use common::memory::peak_kib;

/// `t_end` of `periods` excitation periods of the base case, `periods·2π/30` s.
fn t_end(periods: f64) -> String {
    format!("{:?}", periods * std::f64::consts::TAU / 30.0)
}

/// `simulate --json` of `periods` periods, optionally recorded into `out`: its peak resident
/// memory, KiB, and its energy residual.
fn run(periods: f64, out: Option<&std::path::Path>) -> (i64, f64) {
    let t = t_end(periods);
    let mut args = vec!["simulate", "--t-end", &t, "--json"];
    let dir;
    if let Some(out) = out {
        dir = out.display().to_string();
        args.extend(["--out", &dir]);
    }
    let (kib, stdout) = peak_kib(&args);
    let json: serde_json::Value = serde_json::from_str(
        stdout
            .lines()
            .next()
            .unwrap_or_else(|| panic!("no output: {args:?}")),
    )
    .unwrap();
    (kib, json["energy_residual"].as_f64().unwrap())
}

/// A folder whose `trajectory.csv` is a link to `/dev/null`.
fn discarding(parent: &std::path::Path, name: &str) -> std::path::PathBuf {
    let dir = parent.join(name);
    std::fs::create_dir(&dir).unwrap();
    std::os::unix::fs::symlink("/dev/null", dir.join("trajectory.csv")).unwrap();
    dir
}

/// The drift bound on the energy residual after `periods` periods: 1e-16 a period, round-off
/// accumulating over the run's segments (about 7 a period), never below 1e-12.
fn drift_bound(periods: f64) -> f64 {
    (1e-16 * periods).max(1e-12)
}

#[test]
fn a_million_periods_run_in_the_memory_of_ten_thousand() {
    // 10⁴ and 10⁶ periods (2,094 s and 209,440 s; 68,250 and 6.86 million segments, 5 s of
    // wall time): a run keeps nothing per segment, so both peak at the same few MiB (measured
    // 5,292 and 5,404 KiB; allowed: 1 MiB more). The energy residual drifts as round-off does
    // (measured 6.3e-14, 4.5e-12 and 3.6e-11 at 10⁴, 10⁵, 10⁶ periods; allowed 1e-16 a
    // period).
    let (short, r4) = run(1e4, None);
    let (long, r6) = run(1e6, None);
    assert!(
        long <= short + 1024,
        "{long} KiB at 10^6 periods, {short} KiB at 10^4"
    );
    assert!(r4.abs() <= drift_bound(1e4), "{r4:e} at 10^4 periods");
    assert!(r6.abs() <= drift_bound(1e6), "{r6:e} at 10^6 periods");
}

#[test]
fn a_recording_s_memory_does_not_grow_with_its_periods() {
    // 10³ and 10⁴ periods recorded (200 rows a period: 2·10⁵ and 2·10⁶ rows, 1 and 3 s): the
    // rows are streamed and the plots drawn from a bounded digest, so both peak alike
    // (measured 19,724 and 19,728 KiB; allowed: 2 MiB more).
    let dir = tempfile::tempdir().unwrap();
    let (short, r3) = run(1e3, Some(&discarding(dir.path(), "short")));
    let (long, r4) = run(1e4, Some(&discarding(dir.path(), "long")));
    assert!(
        long <= short + 2048,
        "{long} KiB at 10^4 periods, {short} KiB at 10^3"
    );
    for (r, periods) in [(r3, 1e3), (r4, 1e4)] {
        assert!(
            r.abs() <= drift_bound(periods),
            "{r:e} at {periods} periods"
        );
    }
}

#[test]
#[ignore = "about 5 minutes: a million periods recorded, 2e8 rows"]
fn a_million_period_recording_runs_in_the_memory_of_ten_thousand() {
    // The same at 10⁴ and 10⁶ periods: 2·10⁶ and 2·10⁸ rows.
    let dir = tempfile::tempdir().unwrap();
    let (short, _) = run(1e4, Some(&discarding(dir.path(), "short")));
    let (long, r6) = run(1e6, Some(&discarding(dir.path(), "long")));
    assert!(
        long <= short + 2048,
        "{long} KiB at 10^6 periods, {short} KiB at 10^4"
    );
    assert!(r6.abs() <= drift_bound(1e6), "{r6:e} at 10^6 periods");
}
