//! A second command on an output that a running one writes is refused, naming the process
//! that holds it: a sweep's `--out` (its journal), `optimize --out`, `control`'s cache and
//! `reproduce --out`. A sweep used to be told to `--resume` the live journal, and the two then
//! wrote the same files.
#![cfg(unix)]

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output};
use std::time::{Duration, Instant};

use common::{journal_rows, json, start, vibrobot, SWEEP};

fn signal(child: &Child, name: &str) {
    let status = Command::new("kill")
        .args([&format!("-{name}"), &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success(), "kill -{name}");
}

/// Whether the process is stopped (by SIGSTOP), where `/proc` tells; elsewhere after a pause.
fn wait_until_stopped(child: &Child) {
    let stat = PathBuf::from(format!("/proc/{}/stat", child.id()));
    if !stat.exists() {
        std::thread::sleep(Duration::from_millis(200));
        return;
    }
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(10) {
        let text = std::fs::read_to_string(&stat).unwrap_or_default();
        // `PID (NAME) STATE ...`
        if text
            .rsplit_once(") ")
            .is_some_and(|(_, rest)| rest.starts_with('T'))
        {
            return;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    panic!("process {} did not stop", child.id());
}

fn file_named(name: &'static str) -> impl Fn(&Path) -> Option<PathBuf> {
    move |dir: &Path| Some(dir.join(name)).filter(|p| p.exists())
}

/// Start `args` in `dir` and stop it (SIGSTOP) while it holds its output: once the lock file
/// that `lock` finds holds its process id, and `ready` holds of `dir`. Stopped, it holds the
/// lock until continued, however slow the machine. A command that ends before it is caught is
/// started again.
fn start_holding(
    dir: &Path,
    args: &[&str],
    lock: impl Fn(&Path) -> Option<PathBuf>,
    ready: impl Fn(&Path) -> bool,
) -> Child {
    for _ in 0..5 {
        let mut child = start(dir, args);
        let id = format!("{}\n", child.id());
        let holds = |dir: &Path| {
            lock(dir).is_some_and(|p| std::fs::read_to_string(p).is_ok_and(|t| t == id))
        };
        let begun = Instant::now();
        while !(holds(dir) && ready(dir)) && child.try_wait().unwrap().is_none() {
            assert!(begun.elapsed().as_secs() < 60, "no lock after 60 s");
            std::thread::sleep(Duration::from_millis(1));
        }
        if child.try_wait().unwrap().is_none() {
            signal(&child, "STOP");
            wait_until_stopped(&child);
            // The holder deletes its lock file before it lets the lock go: still there, with
            // its id, the lock is held.
            if holds(dir) {
                return child;
            }
            signal(&child, "CONT");
        }
        let out = child.wait_with_output().unwrap();
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    panic!("{args:?} always ended before it was caught holding its output");
}

/// `vibrobot ARGS` in `dir`.
fn run_in(dir: &Path, args: &[&str]) -> Output {
    vibrobot().current_dir(dir).args(args).output().unwrap()
}

/// Assert that `out` is the refusal of an output held by `pid` (exit code 2), and return its
/// message.
fn refused_by(out: &Output, pid: u32) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains(&format!("in use by process {pid}")),
        "{stderr}"
    );
    stderr
}

fn finishes(child: Child) -> Output {
    signal(&child, "CONT");
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// The bytes a sweep of `SWEEP`'s grid writes alone, into `name` in `dir`.
fn clean_sweep(dir: &Path, name: &str) -> Vec<u8> {
    let mut args = SWEEP.to_vec();
    *args.last_mut().unwrap() = name;
    let out = run_in(dir, &args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::read(dir.join(name)).unwrap()
}

#[test]
fn a_second_sweep_on_a_running_sweeps_output_is_refused_not_sent_to_resume_it() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // Caught with rows in its journal: the journal of an interrupted sweep would look the same.
    let first = start_holding(d, SWEEP, file_named("c.csv.lock"), |d| {
        journal_rows(&d.join("c.csv.journal")) >= 20
    });
    let pid = first.id();
    for resume in [false, true] {
        let mut args = SWEEP.to_vec();
        if resume {
            args.push("--resume");
        }
        let err = refused_by(&run_in(d, &args), pid);
        assert!(
            err.contains("`c.csv`") && err.contains("c.csv.lock"),
            "{err}"
        );
        // The advice to resume is for a journal that no one writes.
        assert!(!err.contains("--resume"), "{err}");
    }
    finishes(first);
    for left in ["c.csv.lock", "c.csv.journal", "c.csv.tmp"] {
        assert!(!d.join(left).exists(), "{left}");
    }
    assert_eq!(
        std::fs::read(d.join("c.csv")).unwrap(),
        clean_sweep(d, "clean.csv")
    );
}

#[test]
fn a_killed_sweep_leaves_no_lock_and_resumes() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut child = start(d, SWEEP);
    let begun = Instant::now();
    // Until the journal holds at least 20 rows (its first two lines are its head).
    while journal_rows(&d.join("c.csv.journal")) < 20 {
        assert!(child.try_wait().unwrap().is_none(), "ended before 20 rows");
        assert!(begun.elapsed().as_secs() < 60, "no journal rows after 60 s");
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap(); // SIGKILL: no chance to clean up
    child.wait().unwrap();
    // Its lock file is left, but the system released the lock with the process.
    assert_eq!(
        std::fs::read_to_string(d.join("c.csv.lock")).unwrap(),
        format!("{}\n", child.id())
    );
    // Without --resume the journal is protected, and no one is said to hold it.
    let out = run_in(d, SWEEP);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("pass --resume") && !err.contains("in use"),
        "{err}"
    );
    let out = run_in(d, &[SWEEP, &["--resume"]].concat());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("resuming: "), "{err}");
    assert!(!d.join("c.csv.lock").exists() && !d.join("c.csv.journal").exists());
    assert_eq!(
        std::fs::read(d.join("c.csv")).unwrap(),
        clean_sweep(d, "clean.csv")
    );
}

#[test]
fn a_second_optimize_into_a_running_searchs_folder_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let search = [
        "optimize",
        "--vary",
        "F=50:300",
        "--vary",
        "omega=10:60",
        "--json",
        "--out",
        "search",
    ];
    let first = start_holding(
        d,
        &[&search[..], &["--budget", "1e5"]].concat(),
        file_named("search/.vibrobot.lock"),
        |_| true,
    );
    let err = refused_by(
        &run_in(d, &[&search[..], &["--budget", "20"]].concat()),
        first.id(),
    );
    assert!(err.contains("`--out search`"), "{err}");
    // The first goes on, and ends (on Ctrl-C) with its history as before.
    signal(&first, "CONT");
    std::thread::sleep(Duration::from_millis(1500));
    signal(&first, "INT");
    let out = first.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{stderr}");
    if out.stdout.is_empty() {
        // A machine so slow that no simulation finished in 1.5 s.
        assert!(
            stderr.contains("before any simulation finished"),
            "{stderr}"
        );
    } else {
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let history = std::fs::read_to_string(d.join("search/history.csv")).unwrap();
        assert_eq!(
            history.lines().count() as u64,
            v["simulations"].as_u64().unwrap() + 1
        );
    }
    assert!(!d.join("search/.vibrobot.lock").exists());
}

/// The lock file of a speed map being computed in the cache `dir`.
fn map_lock(dir: &Path) -> Option<PathBuf> {
    std::fs::read_dir(dir.join("cache"))
        .ok()?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .find(|p| p.to_string_lossy().ends_with(".csv.lock"))
}

#[test]
fn a_second_control_computing_the_same_speed_map_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cache = d.join("cache");
    let args = [
        "control",
        "--t-end",
        "2",
        "--points",
        "120",
        "--target-speed",
        "0.05",
        "--json",
        "--cache-dir",
        cache.to_str().unwrap(),
    ];
    let first = start_holding(d, &args, map_lock, |_| true);
    let err = refused_by(&run_in(d, &args), first.id());
    assert!(
        err.contains("speed-map cache") && err.contains("--cache-dir"),
        "{err}"
    );
    let out = finishes(first);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["map"]["cached"], false, "{v}");
    assert!(map_lock(d).is_none());
    // The map it cached is read by the next.
    let again = json(&args);
    assert_eq!(again["map"]["cached"], true, "{again}");
    assert_eq!(again["F"], v["F"]);
}

#[test]
fn a_second_reproduce_into_a_running_ones_folder_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let args = ["reproduce", "--out", "rep"];
    let first = start_holding(d, &args, file_named("rep/.vibrobot.lock"), |_| true);
    let err = refused_by(&run_in(d, &args), first.id());
    assert!(err.contains("`--out rep`"), "{err}");
    finishes(first);
    assert!(d.join("rep/REPORT.md").exists());
    assert!(!d.join("rep/.vibrobot.lock").exists());
    // Free again once it ended.
    let out = run_in(d, &args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn an_output_whose_lock_file_cannot_be_made_is_refused_before_any_work() {
    // `/proc` takes no new files, even from root: neither the lock file beside a sweep's
    // `--out` nor a search's `--out` folder can be made. That was exit code 1, as if the work
    // had failed; nothing has been computed, and the output cannot be written there: bad
    // input, exit 2, naming what could not be made.
    for args in [
        &[
            "sweep",
            "--grid",
            "omega=30:40:3",
            "--t-end",
            "0.5",
            "--out",
            "/proc/vibrobot.csv",
        ][..],
        &[
            "optimize",
            "--vary",
            "omega=20:40",
            "--budget",
            "4",
            "--out",
            "/proc/vibrobot-search",
        ][..],
    ] {
        let out = common::vibrobot().args(args).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(
            stderr.contains("cannot create the lock file `/proc/vibrobot.csv.lock`")
                || stderr.contains("cannot create output directory `/proc/vibrobot-search`"),
            "{stderr}"
        );
    }
}
