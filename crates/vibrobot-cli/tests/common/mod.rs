//! What the command-line tests share: the binary, and its JSON output.

use assert_cmd::Command;

#[allow(dead_code)] // read by the memory tests only
pub mod memory;

/// The `vibrobot` binary of this build.
pub fn vibrobot() -> Command {
    Command::cargo_bin("vibrobot").unwrap()
}

/// The JSON object `vibrobot ARGS` prints, the command required to succeed.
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
