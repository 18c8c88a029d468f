//! Each row of a sweep's journal, and of `control`'s cached speed map, carries a checksum: a
//! measurement changed in a journal used to be carried silently into the result of
//! `--resume`, and one changed in a cached map into the drive that `control` chose.
#![cfg(unix)]

mod common;

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::{journal_rows, json, vibrobot, SWEEP};

/// Interrupt (SIGINT) a sweep of `SWEEP` in `dir` once its journal holds 50 rows: the
/// journal's lines.
fn interrupted_journal(dir: &Path) -> Vec<String> {
    let mut child = Command::new(assert_cmd::cargo::cargo_bin("vibrobot"))
        .current_dir(dir)
        .args(SWEEP)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let journal = dir.join("c.csv.journal");
    let begun = Instant::now();
    while journal_rows(&journal) < 50 {
        assert!(child.try_wait().unwrap().is_none(), "ended before 50 rows");
        assert!(begun.elapsed().as_secs() < 60, "no journal rows after 60 s");
        std::thread::sleep(Duration::from_millis(2));
    }
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let out = child.wait_with_output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::read_to_string(&journal)
        .unwrap()
        .lines()
        .map(str::to_string)
        .collect()
}

/// `line` with one digit of one of its measurements changed: still a number, another value.
fn one_digit_changed(line: &str) -> String {
    let mut cells: Vec<String> = line.split(',').map(str::to_string).collect();
    // index, omega, F, t_end, then x1_end: a measurement with many digits.
    let cell = &mut cells[4];
    let at = cell.find(|c: char| ('1'..='8').contains(&c)).unwrap();
    let digit = cell.as_bytes()[at];
    cell.replace_range(at..=at, &char::from(digit + 1).to_string());
    cells.join(",")
}

fn write_lines(path: &Path, lines: &[String]) {
    std::fs::write(path, lines.join("\n") + "\n").unwrap();
}

/// The bytes a sweep of `SWEEP`'s grid writes without interruption, into `clean.csv`.
fn clean_sweep(dir: &Path) -> Vec<u8> {
    let mut args = SWEEP.to_vec();
    *args.last_mut().unwrap() = "clean.csv";
    let out = vibrobot().current_dir(dir).args(&args).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::read(dir.join("clean.csv")).unwrap()
}

#[test]
fn a_measurement_edited_in_a_journal_is_refused_on_resume_naming_its_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let lines = interrupted_journal(d);
    let journal = d.join("c.csv.journal");
    // Line 5: the third row (after the metadata and the header).
    let mut edited = lines.clone();
    edited[4] = one_digit_changed(&lines[4]);
    assert_ne!(edited[4], lines[4]);
    write_lines(&journal, &edited);
    let resumed = [SWEEP, &["--resume"]].concat();
    let out = vibrobot().current_dir(d).args(&resumed).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("journal `c.csv.journal`, line 5") && err.contains("checksum"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    // Nothing was written, and the journal is kept as it was found.
    assert!(!d.join("c.csv").exists());
    assert_eq!(
        std::fs::read_to_string(&journal).unwrap(),
        edited.join("\n") + "\n"
    );

    // The journal as the sweep left it resumes to the bytes of an uninterrupted sweep.
    write_lines(&journal, &lines);
    let out = vibrobot().current_dir(d).args(&resumed).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains(&format!("resuming: {} of 40000 points", lines.len() - 2)),
        "{err}"
    );
    assert!(!journal.exists());
    assert_eq!(std::fs::read(d.join("c.csv")).unwrap(), clean_sweep(d));
}

#[test]
fn a_journal_row_cut_short_by_a_kill_is_still_dropped_quietly() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let lines = interrupted_journal(d);
    // The last row half written, without its newline (and so without its checksum).
    let mut text = lines.join("\n") + "\n";
    let last = &lines[lines.len() - 1];
    text.push_str(&last[..last.len() / 2]);
    std::fs::write(d.join("c.csv.journal"), text).unwrap();
    let out = vibrobot()
        .current_dir(d)
        .args([SWEEP, &["--resume"]].concat())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        !err.contains("warning") && !err.contains("checksum"),
        "{err}"
    );
    assert_eq!(std::fs::read(d.join("c.csv")).unwrap(), clean_sweep(d));
}

#[test]
fn a_speed_edited_in_a_cached_map_is_computed_again_naming_its_line() {
    let cache = tempfile::tempdir().unwrap();
    let args = [
        "control",
        "--t-end",
        "2",
        "--points",
        "11",
        "--target-speed",
        "0.05",
        "--json",
        "--cache-dir",
        cache.path().to_str().unwrap(),
    ];
    let first = json(&args);
    assert_eq!(first["map"]["cached"], false, "{first}");
    let file = std::fs::read_dir(cache.path())
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|x| x == "csv"))
        .unwrap();
    let lines: Vec<String> = std::fs::read_to_string(&file)
        .unwrap()
        .lines()
        .map(str::to_string)
        .collect();
    // A point's row `F,omega,steady_speed,mean_power,crc32` (after 5 lines of head) with a
    // speed other than 0: one of its digits changed.
    let digit_at = |speed: &str| speed.find(|c: char| ('1'..='8').contains(&c));
    let (k, mut cells, at) = lines
        .iter()
        .enumerate()
        .skip(5)
        .find_map(|(k, l)| {
            let cells: Vec<String> = l.split(',').map(str::to_string).collect();
            digit_at(&cells[2]).map(|at| (k, cells, at))
        })
        .unwrap();
    let digit = cells[2].as_bytes()[at];
    cells[2].replace_range(at..=at, &char::from(digit + 1).to_string());
    let mut edited = lines.clone();
    edited[k] = cells.join(",");
    write_lines(&file, &edited);
    let out = vibrobot().args(args).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains(&format!("`{}`, line {}", file.display(), k + 1)) && err.contains("checksum"),
        "{err}"
    );
    let again: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(again["map"]["cached"], false, "{again}");
    assert_eq!(again["F"], first["F"]);
    assert_eq!(again["omega"], first["omega"]);
    // Computed again, the map is cached as it was first written.
    assert_eq!(
        std::fs::read_to_string(&file).unwrap(),
        lines.join("\n") + "\n"
    );
}
