//! Sweeps too large for one process are refused before anything is computed or written.

#[allow(dead_code)] // the binary alone
mod common;

#[test]
fn a_forced_grid_larger_than_memory_was_allocated_until_the_process_died() {
    // 10¹¹ points with --force used to abort allocating the list of points to do (4 GB and
    // more), 1.8e19 to be killed by the system. Every row is held until the result is written
    // (600 bytes a point), so such a grid is refused at once, exit 2, with the way out:
    // shards. Nothing is written.
    let dir = tempfile::tempdir().unwrap();
    for count in ["100000000000", "18446744073709551615"] {
        let run = common::vibrobot()
            .current_dir(dir.path())
            .args(["sweep", "--force", "--out", "g.csv", "--grid"])
            .arg(format!("omega=10:60:{count}"))
            .output()
            .unwrap();
        assert_eq!(run.status.code(), Some(2), "{count}");
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert!(
            stderr.contains(&format!("{count} points would hold about"))
                && stderr.contains("--shard I/N")
                && !stderr.contains("pass `--force`"),
            "{stderr}"
        );
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "{count}");
    }
}

#[test]
fn a_negative_thread_count_was_told_zero_is_allowed() {
    // `--threads -1` said "expected a whole number >= 0", and then 0 was refused.
    for bad in ["-1", "0", "1025"] {
        let run = common::vibrobot()
            .args([
                "sweep",
                "--grid",
                "omega=10:60:3",
                "--out",
                "x.csv",
                "--threads",
                bad,
            ])
            .output()
            .unwrap();
        assert_eq!(run.status.code(), Some(2), "{bad}");
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert!(
            stderr.contains("expected 1 to 1024 worker threads"),
            "{bad}: {stderr}"
        );
    }
}
