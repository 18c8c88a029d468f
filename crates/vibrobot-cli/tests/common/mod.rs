//! What the command-line tests share: the binary, its JSON output, running commands and
//! sweeps' journals.

use std::path::Path;
use std::process::{Child, Stdio};

use assert_cmd::Command;

#[allow(dead_code)] // read by the memory tests only
pub mod memory;

/// The `vibrobot` binary of this build.
pub fn vibrobot() -> Command {
    Command::cargo_bin("vibrobot").unwrap()
}

/// The JSON object `vibrobot ARGS` prints, the command required to succeed.
#[allow(dead_code)] // not read by the tests of interrupted commands
pub fn json(args: &[&str]) -> serde_json::Value {
    let out = vibrobot().args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// A sweep of 40,000 points, a few seconds on one thread: long enough to be caught running.
#[allow(dead_code)] // read by the tests of running sweeps only
pub const SWEEP: &[&str] = &[
    "sweep",
    "--grid",
    "omega=10:60:200",
    "--grid",
    "F=50:300:200",
    "--threads",
    "1",
    "--out",
    "c.csv",
];

/// Start `vibrobot ARGS` in `dir` (one worker thread where the command takes its threads from
/// the environment), its output piped: a report and a few lines, which never fill a pipe.
#[allow(dead_code)] // read by the tests of running commands only
pub fn start(dir: &Path, args: &[&str]) -> Child {
    std::process::Command::new(assert_cmd::cargo::cargo_bin("vibrobot"))
        .current_dir(dir)
        .args(args)
        .env("RAYON_NUM_THREADS", "1")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Rows in the journal at `path` (its first two lines are its head), 0 while there is none.
#[allow(dead_code)] // read by the tests of running sweeps only
pub fn journal_rows(path: &Path) -> usize {
    std::fs::read_to_string(path).map_or(0, |t| t.lines().count().saturating_sub(2))
}
