//! What the command-line tests share: the binary, and its JSON output.

use assert_cmd::Command;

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
