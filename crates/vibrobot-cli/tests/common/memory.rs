//! A child's own peak resident memory, for the memory tests.

use std::io::Read;
use std::process::{Command, Stdio};

/// Run `vibrobot ARGS` (required to succeed) and return its peak resident memory, KiB — the
/// child's own `ru_maxrss`, read by `wait4` as the child is reaped — and what it printed.
#[allow(clippy::zombie_processes)] // reaped by wait4, which std's wait would preclude
pub fn peak_kib(args: &[&str]) -> (i64, String) {
    let mut child = Command::new(assert_cmd::cargo::cargo_bin("vibrobot"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Read to the end first (the child exits after its last write), then reap it.
    let mut out = String::new();
    child
        .stdout
        .take()
        .unwrap()
        .read_to_string(&mut out)
        .unwrap();
    let mut status = 0;
    // SAFETY: `usage` is a plain C struct that wait4 fills; the pid is our own child, reaped
    // here and nowhere else.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let pid = unsafe { libc::wait4(child.id() as i32, &mut status, 0, &mut usage) };
    assert_eq!(pid, child.id() as i32);
    assert!(
        libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0,
        "{args:?}: {status}"
    );
    (usage.ru_maxrss, out)
}
